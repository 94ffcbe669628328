// The timeline under the 3D view: the replay's controls (live, previous / next event, a frame
// back / forward, play / pause, speed), a track over the source's time range with the events
// as marks (touch green, push yellow, fault red) and the cursor, which a click or a drag moves,
// and the replayed time. It only reads and moves the ReplayClock; replaydriver.ts makes the view
// and the plots follow.

import { markerKind, type MarkerKind, type ReplayClock, replaySpeeds, sourceRange } from './replay';

/// The menu value that opens the file dialog.
const DISK = '\u0000disk';

export const markerColors: Record<MarkerKind, string> = { touch: '#06d6a0', push: '#ffd166', fault: '#ef476f' };

/// The x (px) of time `t_s` on a track `width_px` wide over [from, to]; the inverse below.
export function timeToX(t_s: number, from: number, to: number, width_px: number): number {
  return to > from ? ((t_s - from) / (to - from)) * width_px : width_px;
}
export function xToTime(x_px: number, from: number, to: number, width_px: number): number {
  return from + (Math.max(0, Math.min(width_px, x_px)) / Math.max(1, width_px)) * (to - from);
}

export interface TimelineHooks {
  /// A file picked in the "open" dialog.
  openFile?: (file: File) => void;
  /// The server's recordings (for the list), and one picked from it.
  listRecordings?: () => Promise<string[]>;
  openRecording?: (name: string) => void;
}

export class Timeline {
  private canvas: HTMLCanvasElement;
  private label: HTMLElement;
  private playButton: HTMLButtonElement;
  private liveButton: HTMLButtonElement;
  private speed: HTMLSelectElement;
  private recordings: HTMLSelectElement;
  private lastDraw_ms = -Infinity;
  private lastKey = '';

  constructor(private host: HTMLElement, private clock: ReplayClock, hooks: TimelineHooks = {}) {
    host.innerHTML = '';
    const button = (id: string, text: string, title: string, action: () => void) => {
      const b = document.createElement('button');
      b.id = id;
      b.textContent = text;
      b.title = title;
      b.onclick = () => {
        action();
        b.blur();
        this.update(performance.now(), true);
      };
      host.appendChild(b);
      return b;
    };
    this.liveButton = button('tl-live', 'live', 'back to live (L or End)', () => clock.goLive());
    button('tl-prev', '«', 'previous event: touch, push or fault ([)', () => void clock.jumpToEvent(-1));
    button('tl-back', '‹', 'one frame back (←; Shift+←: 1 s)', () => clock.stepFrames(-1));
    this.playButton = button('tl-play', '▶', 'play / pause the replay (K; Space while replaying)', () => clock.togglePlay());
    button('tl-fwd', '›', 'one frame forward (→ while replaying; Shift+→: 1 s)', () => clock.stepFrames(1));
    button('tl-next', '»', 'next event: touch, push or fault (])', () => void clock.jumpToEvent(1));
    this.speed = document.createElement('select');
    this.speed.id = 'tl-speed';
    this.speed.title = 'replay speed';
    for (const s of replaySpeeds) this.speed.add(new Option(`${s}×`, String(s), s === 1, s === 1));
    this.speed.onchange = () => {
      clock.setSpeed(Number(this.speed.value));
      this.speed.blur();
    };
    host.appendChild(this.speed);

    this.canvas = document.createElement('canvas');
    this.canvas.id = 'tl-track';
    host.appendChild(this.canvas);
    this.installScrub();

    this.label = document.createElement('span');
    this.label.id = 'tl-time';
    host.appendChild(this.label);

    // One menu opens a file from disk or one of the server's recordings (listed when it opens).
    const file = document.createElement('input');
    file.type = 'file';
    file.accept = '.mcap';
    file.hidden = true;
    file.onchange = () => {
      const f = file.files?.[0];
      if (f && hooks.openFile) hooks.openFile(f);
      file.value = '';
    };
    host.appendChild(file);
    this.recordings = document.createElement('select');
    this.recordings.id = 'tl-recordings';
    this.recordings.title = "replay an MCAP recording: a file on disk, or one of the server's (serve --data-dir)";
    this.recordings.add(new Option('open…', ''));
    if (hooks.openFile) this.recordings.add(new Option('a file on disk…', DISK));
    this.recordings.onfocus = () => void this.fillRecordings(hooks);
    this.recordings.onpointerdown = () => void this.fillRecordings(hooks);
    this.recordings.onchange = () => {
      const name = this.recordings.value;
      this.recordings.value = '';
      this.recordings.blur();
      if (name === DISK) file.click();
      else if (name && hooks.openRecording) hooks.openRecording(name);
    };
    host.appendChild(this.recordings);
    this.update(0, true);
  }

  /// The server's recordings under the menu's first entries (none listed when it keeps none).
  private async fillRecordings(hooks: TimelineHooks): Promise<void> {
    if (!hooks.listRecordings) return;
    let names: string[] = [];
    try {
      names = await hooks.listRecordings();
    } catch {
      /* the server keeps no recordings (no --data-dir) */
    }
    const fixed = hooks.openFile ? 2 : 1;
    while (this.recordings.options.length > fixed) this.recordings.remove(fixed);
    for (const n of names) this.recordings.add(new Option(`server: ${n}`, n));
  }

  /// Click or drag on the track: the cursor goes there (replay starts from live).
  private installScrub(): void {
    let dragging = false;
    const seek = (ev: PointerEvent) => {
      const r = sourceRange(this.clock.current);
      if (!r) return;
      const rect = this.canvas.getBoundingClientRect();
      this.clock.playing = false;
      this.clock.seek(xToTime(ev.clientX - rect.left, r.from, r.to, rect.width));
      this.update(performance.now(), true);
    };
    this.canvas.addEventListener('pointerdown', (ev) => {
      dragging = true;
      this.canvas.setPointerCapture(ev.pointerId);
      seek(ev);
    });
    this.canvas.addEventListener('pointermove', (ev) => {
      if (dragging) seek(ev);
      else this.hover(ev);
    });
    const end = () => (dragging = false);
    this.canvas.addEventListener('pointerup', end);
    this.canvas.addEventListener('pointercancel', end);
  }

  /// The tooltip: the nearest event under the pointer, else the time there.
  private hover(ev: PointerEvent): void {
    const r = sourceRange(this.clock.current);
    if (!r) return;
    const rect = this.canvas.getBoundingClientRect();
    const x = ev.clientX - rect.left;
    let best: string | null = null, bestDx = 5;
    for (const e of this.clock.current.events) {
      const dx = Math.abs(timeToX(e.t_s, r.from, r.to, rect.width) - x);
      if (markerKind(e.type) && dx < bestDx) (bestDx = dx), (best = `${e.type.replace(/_/g, ' ')} at ${e.t_s.toFixed(3)} s`);
    }
    this.canvas.title = best ?? `${xToTime(x, r.from, r.to, rect.width).toFixed(2)} s: click or drag to replay from here`;
  }

  /// Redraws when something changed (at most 20 times a second while live, every change in replay).
  update(now_ms: number, force = false): void {
    const c = this.clock;
    const r = sourceRange(c.current);
    const key = `${c.isLive}|${c.time}|${c.playing}|${c.current.events.length}|${r?.from}|${this.canvas.clientWidth}`;
    if (!force && (key === this.lastKey || (c.isLive && now_ms - this.lastDraw_ms < 50))) return;
    this.lastKey = key;
    this.lastDraw_ms = now_ms;
    this.host.classList.toggle('replaying', !c.isLive);
    this.liveButton.classList.toggle('on', c.isLive);
    this.playButton.textContent = c.playing ? 'II' : '▶';
    if (this.speed.value !== String(c.speed)) this.speed.value = String(c.speed);
    // Short (the row is shared with the track): a file's name is in the tooltip.
    if (!r) this.label.textContent = 'no frames yet';
    else if (c.isLive) this.label.textContent = `live · ${(r.to - r.from).toFixed(1)} s back`;
    else if (c.current.hello) this.label.textContent = `file ${c.time.toFixed(3)} / ${r.to.toFixed(1)} s`;
    else this.label.textContent = `t ${c.time.toFixed(3)} s (${(c.time - r.to).toFixed(1)} s)`;
    this.label.title = c.isLive ? 'the live window: what this page received of the session, the last 60 s' : `replaying ${c.current.label} (behind the newest frame): L or End for live`;
    this.draw(r);
  }

  private draw(r: { from: number; to: number } | null): void {
    const cv = this.canvas;
    const w = Math.max(1, cv.clientWidth), h = Math.max(1, cv.clientHeight);
    const dpr = window.devicePixelRatio || 1;
    if (cv.width !== Math.round(w * dpr) || cv.height !== Math.round(h * dpr)) {
      cv.width = Math.round(w * dpr);
      cv.height = Math.round(h * dpr);
    }
    const g = cv.getContext('2d');
    if (!g) return;
    g.setTransform(dpr, 0, 0, dpr, 0, 0);
    g.clearRect(0, 0, w, h);
    g.fillStyle = '#262b32';
    g.fillRect(0, h / 2 - 3, w, 6);
    if (!r) return;
    for (const e of this.clock.current.events) {
      const k = markerKind(e.type);
      if (!k) continue;
      g.fillStyle = markerColors[k];
      const x = timeToX(e.t_s, r.from, r.to, w);
      g.fillRect(Math.round(x) - 1, k === 'touch' ? h / 2 - 6 : 2, 2, k === 'touch' ? 12 : h - 4);
    }
    const x = timeToX(this.clock.time, r.from, r.to, w);
    g.fillStyle = this.clock.isLive ? '#4cc9f0' : '#ffffff';
    g.fillRect(Math.round(x) - 1.5, 0, 3, h);
  }
}
