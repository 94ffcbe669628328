// The session's life cycle: which session the page shows (the URL's, or a new one made from the
// URL's query), switching to a new one from the panel, starting a new one when the old is gone
// (deleted, expired, a restarted server), and what each server message changes on the page.

import type { App } from './app';
import { commands, describeEvent, type EventMessage, type Hello, searchWithSession, type ServerMessage, sessionIdFromSearch } from './protocol';
import type { SessionRequest } from './rest';
import type { MessageKind } from './messagelog';

/// Events that come many times a second while grasping: listed under "contacts".
const contactEvents = new Set(['touch', 'release', 'drag_started', 'drag_ended']);
/// Events that need the user's attention.
const alarmEvents = new Set(['object_lost', 'grasp_refused', 'numerical_fault', 'watchdog_trip', 'estop']);

export function eventKind(type: string): MessageKind {
  return contactEvents.has(type) ? 'contact' : alarmEvents.has(type) ? 'error' : 'event';
}

export class SessionLife {
  constructor(private app: App) {}

  /// The URL's query as a session request: physical by default (a lift), or what it names.
  private request(opts: SessionRequest = {}): SessionRequest {
    const q = this.app.query;
    const physics = opts.physics ?? q.get('physics') ?? 'ode';
    const scenario = opts.scenario ?? q.get('scenario') ?? (physics === 'ode' ? 'lift' : 'fig12');
    const object = opts.object ?? q.get('object') ?? undefined;
    return { physics, scenario, object };
  }

  private nameInUrl(id: string, push: boolean): void {
    const url = location.pathname + searchWithSession(location.search, id);
    if (push) history.pushState(null, '', url);
    else history.replaceState(null, '', url);
  }

  /// The session of the URL if it still exists, or a new one; the URL then names it.
  async resolve(): Promise<string> {
    const id = this.app.sessionId;
    if (id) {
      const exists = await this.app.rest.sessionExists(id);
      if (exists) return id;
      if (exists === null) throw new Error('the server does not answer');
      this.app.message(`session ${id} does not exist (any more): starting a new one`, 'error');
    }
    const created = await this.app.rest.createSession(this.request());
    this.nameInUrl(created, false);
    return created;
  }

  /// At page load: the scenario list, then the session (retried while the server is away), then the socket.
  async start(): Promise<void> {
    this.app.sessionId = sessionIdFromSearch(location.search);
    try {
      this.app.scenarioNames = await this.app.rest.scenarioNames();
    } catch (e) {
      this.app.message((e as Error).message, 'error');
    }
    for (let attempt = 0; ; ++attempt) {
      try {
        this.app.sessionId = await this.resolve();
        break;
      } catch (e) {
        if (attempt === 0) this.app.message(`cannot open a session: ${(e as Error).message}; retrying`, 'error');
        this.app.hud.showState('reconnecting', (e as Error).message);
        await new Promise((r) => setTimeout(r, Math.min(5000, 500 * 2 ** attempt)));
      }
    }
    this.app.conn.start();
    window.addEventListener('popstate', () => {
      const id = sessionIdFromSearch(location.search);
      if (id && id !== this.app.sessionId) {
        this.app.sessionId = id;
        this.app.conn.reconnectNow();
      }
    });
  }

  /// A new session (from the panel: another object or physics); the URL names it.
  async switchTo(opts: { object: string; physics: string; scenario: string; profile?: string }): Promise<void> {
    try {
      const { profile, ...rest } = opts;
      const id = await this.app.rest.createSession(profile && profile !== 'graspd' ? { ...rest, profile } : rest);
      this.app.sessionId = id;
      this.nameInUrl(id, true);
      this.app.message(`new session ${id}: ${opts.object}, physics ${opts.physics}, scenario ${opts.scenario}`);
      this.app.conn.reconnectNow();
    } catch (e) {
      this.app.message((e as Error).message, 'error');
    }
  }

  /// The socket closed: if the session no longer exists, start a new one like it.
  async onClosed(code: number, reason: string, attempt: number): Promise<void> {
    const app = this.app;
    if (attempt === 1 && app.hello) app.message(`connection lost (${code}${reason ? ': ' + reason : ''}); reconnecting`, 'error');
    if (!app.sessionId || (attempt < 2 && !/deleted/.test(reason))) return;
    if ((await app.rest.sessionExists(app.sessionId)) !== false) return; // there, or the server is down: keep retrying
    try {
      app.message(`session ${app.sessionId} is gone: starting a new one`, 'error');
      const s = app.hello?.session;
      app.sessionId = await app.rest.createSession(this.request({ physics: s?.physics, scenario: s?.scenario, object: s?.object }));
      this.nameInUrl(app.sessionId, false);
      app.conn.reconnectNow();
    } catch {
      /* the server went away again: the connection keeps retrying */
    }
  }

  onHello(h: Hello): void {
    const app = this.app;
    const first = !app.hello;
    const sameSession = app.hello?.session.id === h.session.id;
    // Another session, or the same one gone back in time (a reset, a restarted server): the live
    // window starts anew.
    const last = app.window.telemetry.at(-1);
    if (!sameSession || (last && h.session.t_s < last.t_s)) {
      app.window.clear();
      if (!app.replay.current.hello) app.replay.goLive();
    }
    for (const e of h.recent_events) app.window.addEvent(e);
    app.hello = h;
    app.sessionId = h.session.id;
    app.hud.showHello(h);
    // While a file is replayed, the view and plots keep its scene (the session's comes back live).
    if (!app.replay.current.hello) {
      app.view.build(h);
      app.plots.build(h);
      app.builtFor = h;
      if (app.plots.paused) app.plots.setPaused(true);
    }
    app.serverParams = Object.fromEntries(h.params.map((s) => [s.key, s.value ?? NaN]));
    app.panel.build(h.params, app.scenarioNames.length ? app.scenarioNames : [h.session.scenario], h.scene.objects.map((o) => o.name), {
      scenario: h.session.scenario,
      object: h.session.object,
      physics: h.session.physics,
    });
    const obj = app.object;
    if (obj) app.panel.setObject(obj.name, obj.mass_kg);
    for (const name of Object.keys(app.panel.overlays)) app.view.setOverlay(name as any, app.panel.overlays[name]);
    if (first)
      app.message(`joined session ${h.session.id} (${h.session.scenario}, ${h.session.object}, physics ${h.session.physics}); open this URL in another tab to watch it too; ? lists the keys`);
    else if (!sameSession) app.message(`now on session ${h.session.id}`);
    else app.message('reconnected');
    for (const e of h.recent_events.slice(-3)) app.message(`${e.t_s.toFixed(2)} s: ${describeEvent(e, h.scene.pads)}`, eventKind(e.type));
  }

  onMessage(m: ServerMessage): void {
    const app = this.app;
    switch (m.op) {
      // Into the live window always; into the plots while they show live (a replay feeds them).
      case 'telemetry':
        app.lastTelemetry = m;
        app.window.addTelemetry(m);
        if (app.replay.isLive) app.plots.addTelemetry(m);
        break;
      case 'timing':
        app.lastTiming = m;
        app.window.addTiming(m);
        if (app.replay.isLive) app.plots.addTiming(m);
        break;
      case 'event':
        this.onEvent(m);
        break;
      case 'error':
        // Replies to tracked commands are shown where they are awaited; the rest here.
        if (typeof m.id !== 'number') app.message(`server: ${m.error.code}: ${m.error.message}`, 'error');
        break;
      default:
        break;
    }
  }

  private onEvent(e: EventMessage): void {
    const app = this.app;
    app.window.addEvent(e);
    const v = e.values.map((x) => x ?? 0);
    // The arrows belong to the live view (a replay draws its own frames).
    if (!app.replay.isLive) {
      if (e.type === 'params_changed') void this.refreshParams();
      app.message(`${e.t_s.toFixed(2)} s: ${describeEvent(e, app.hello?.scene.pads)}`, eventKind(e.type));
      return;
    }
    if (e.type === 'impulse') app.view.showImpulse([v[0], v[1], v[2]], [v[3], v[4], v[5]], performance.now());
    if (e.type === 'push_applied' && app.lastTelemetry) app.view.showImpulse([v[0], v[1], v[2]], app.objectPoint()!, performance.now());
    if (e.type === 'params_changed') void this.refreshParams();
    app.message(`${e.t_s.toFixed(2)} s: ${describeEvent(e, app.hello?.scene.pads)}`, eventKind(e.type));
  }

  /// The panel shows what the server has (after a change from here or from anywhere else).
  async refreshParams(): Promise<void> {
    const app = this.app;
    if (!app.sessionId) return;
    try {
      const detail = await app.rest.session(app.sessionId);
      app.panel.applyServerValues(detail.params);
      app.panel.session.scenario = detail.scenario;
      app.serverParams = detail.params;
    } catch (e) {
      app.message(`parameters: ${(e as Error).message}`, 'error');
    }
  }

  /// set_params from the panel (split into commands of at most the server's size).
  setParam(key: string, value: number): void {
    const app = this.app;
    if (!app.hello) return;
    try {
      for (const c of commands.setParams({ [key]: value }, app.hello.params))
        app.send(c).then(() => this.refreshParams(), () => this.refreshParams());
    } catch (e) {
      app.message((e as Error).message, 'error');
      void this.refreshParams();
    }
  }
}
