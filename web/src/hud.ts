// The header and the HUD: the connection state, the session (its URL, scenario, object, physics),
// session time and state, safety, eps and the loop's timing; and the message list in the dock,
// grouped (a repeat counts up its entry: "limit hit ×8") and filtered by kind.

import type { ConnectionState } from './connection';
import { groupLabel, type MessageGroup, type MessageKind, MessageLog, messageKinds } from './messagelog';
import { type Hello, searchWithSession, type Telemetry, type Timing } from './protocol';

const $ = <T extends HTMLElement>(id: string) => document.getElementById(id) as T;
const fmt = (x: number | null) => (x === null ? '–' : x.toExponential(2));
const kindLabels: Record<MessageKind, string> = { info: 'info', event: 'events', contact: 'contacts', error: 'errors' };

export class Hud {
  readonly log = new MessageLog();
  private list = $('messages');
  private filters = $('message-filters');
  private items = new Map<MessageGroup, { li: HTMLLIElement; revision: number }>();
  private renderQueued = false;

  constructor() {
    for (const kind of messageKinds) {
      const b = document.createElement('button');
      b.dataset.kind = kind;
      b.title = `show or hide the ${kindLabels[kind]}`;
      b.onclick = () => {
        this.log.setShown(kind, !this.log.shown.has(kind));
        this.render();
      };
      this.filters.appendChild(b);
    }
    const clear = document.createElement('button');
    clear.textContent = 'clear';
    clear.title = 'empty the list';
    clear.onclick = () => {
      this.log.clear();
      this.render();
    };
    this.filters.appendChild(clear);
    this.render();
  }

  message(text: string, kind: MessageKind = 'info'): void {
    this.log.add(text, kind, Date.now());
    // Many events can come in one frame: draw the list once per animation frame.
    if (!this.renderQueued) {
      this.renderQueued = true;
      requestAnimationFrame(() => {
        this.renderQueued = false;
        this.render();
      });
    }
  }

  /// Redraws the list: only entries that changed get new text.
  render(): void {
    const counts = this.log.counts();
    for (const b of this.filters.querySelectorAll<HTMLButtonElement>('button[data-kind]')) {
      const kind = b.dataset.kind as MessageKind;
      b.textContent = `${kindLabels[kind]} ${counts[kind]}`;
      b.classList.toggle('on', this.log.shown.has(kind));
    }
    const visible = this.log.visible().slice(0, 60);
    const keep = new Set(visible);
    for (const [g, item] of this.items)
      if (!keep.has(g)) {
        item.li.remove();
        this.items.delete(g);
      }
    let prev: HTMLLIElement | null = null;
    for (const g of visible) {
      let item = this.items.get(g);
      if (!item) {
        item = { li: document.createElement('li'), revision: -1 };
        item.li.className = g.kind;
        this.items.set(g, item);
      }
      if (item.revision !== g.revision) {
        item.li.textContent = groupLabel(g);
        item.li.dataset.count = String(g.count);
        item.li.title = g.count > 1 ? `${g.count} times; the last: ${g.text}` : g.text;
        item.revision = g.revision;
      }
      const want: ChildNode | null = prev ? prev.nextSibling : this.list.firstChild;
      if (want !== item.li) this.list.insertBefore(item.li, want);
      prev = item.li;
    }
  }

  showState(s: ConnectionState, detail: string): void {
    const el = $('conn');
    el.className = `conn ${s}`;
    el.textContent = s === 'open' ? 'connected' : s;
    el.title = detail;
    $('conn-detail').textContent = s === 'open' ? '' : detail;
  }

  showHello(h: Hello): void {
    const link = $('session') as HTMLAnchorElement;
    link.textContent = h.session.id;
    link.href = location.pathname + searchWithSession(location.search, h.session.id);
    const role = $('role');
    role.textContent = h.role === 'control' ? '' : 'watch only';
    role.title = h.role === 'control' ? '' : 'no token (or a wrong one): this page shows the session but cannot change it; open it with ?token=T';
    const scenario = $('scenario');
    scenario.textContent = `${h.session.scenario} · ${h.session.object} · ${h.session.physics === 'none' ? 'kinematic' : 'physics ' + h.session.physics}`;
    scenario.title = `scenario ${h.session.scenario}, object ${h.session.object}, physics ${h.session.physics}`;
    // Panels that do not apply: no recover without a driver's safety layer.
    ($('btn-recover') as HTMLButtonElement).hidden = h.session.physics === 'none';
  }

  /// The header and HUD figures from the latest frames (called at 10 Hz).
  update(t: Telemetry, timing: Timing | null): void {
    $('time').textContent = `t = ${t.t_s.toFixed(2)} s`;
    $('btn-pause').textContent = t.paused ? 'resume' : 'pause';
    $('state').textContent = t.paused ? 'paused' : t.time_scale < 1 ? `×${t.time_scale}` : 'running';
    const sel = $('speed') as HTMLSelectElement;
    if (document.activeElement !== sel) sel.value = String(t.time_scale);
    const safety = $('safety');
    safety.textContent = t.safety ? `${t.safety.state}${t.safety.state === 'FAULT' ? ` (${t.safety.fault})` : ''}` : '';
    safety.title = t.safety ? `the driver's safety layer: ${t.safety.state}; trips ${t.safety.trips}` : '';
    safety.className = t.safety?.state === 'FAULT' ? 'warn' : '';
    ($('btn-recover') as HTMLButtonElement).disabled = t.safety?.state !== 'FAULT';
    $('eps').textContent = `ε_grasp ${fmt(t.eps.grasp)} · ε_contact ${fmt(t.eps.contact)}`;
    if (timing) {
      const l = timing.loop;
      $('loop').textContent = `loop ${(l.tick_cost_mean_s * 1e6).toFixed(0)} µs/tick · missed ${l.missed_ticks} of ${l.ticks}`;
    }
  }
}
