// Replay: going back in time over a recorded window and forward again, then back to live.
//
// A `ReplaySource` is a time-ordered list of full telemetry frames (the same `Telemetry` the
// WebSocket delivers, so the 3D view and the plots draw a replayed frame with the code that draws
// a live one), the timing frames and the events. Two sources exist:
//   - `LiveWindow`: what this page received from the session over the last 60 s (the length of
//     the server's recording window), frame by frame at the subscribed rate (60 Hz), with every
//     event; a reset of the session (time going back) starts it anew.
//   - an MCAP recording (mcap.ts), opened from disk or from the server's recordings.
// `ReplayClock` is the cursor over a source: play, pause, speed, step by frames or seconds, jump
// to the previous or next event of a kind, and whether it is live. No DOM here (timeline.ts
// draws it; unit tests in replay.test.ts).

import type { EventMessage, Hello, Telemetry, Timing } from './protocol';

/// The length of the live window (s): the server's recording window.
export const LIVE_WINDOW_S = 60;

/// The events the timeline marks and jumps to, by kind.
export const markerKinds = {
  touch: ['touch'],
  push: ['impulse', 'push_applied', 'force_started', 'object_jump'],
  fault: ['numerical_fault', 'watchdog_trip', 'estop', 'object_lost'],
} as const;
export type MarkerKind = keyof typeof markerKinds;

/// The marker kind of an event type, or null when the timeline does not mark it.
export function markerKind(type: string): MarkerKind | null {
  for (const [k, types] of Object.entries(markerKinds)) if ((types as readonly string[]).includes(type)) return k as MarkerKind;
  return null;
}

export interface ReplaySource {
  /// What it is, for the timeline ("live window", "file lift.mcap").
  readonly label: string;
  readonly telemetry: readonly Telemetry[];
  readonly timing: readonly Timing[];
  readonly events: readonly EventMessage[];
  /// A file's own scene (the session's hello is used when absent).
  readonly hello?: Hello;
}

/// The first and last frame time (s), or null when empty.
export function sourceRange(s: ReplaySource): { from: number; to: number } | null {
  const n = s.telemetry.length;
  return n ? { from: s.telemetry[0].t_s, to: s.telemetry[n - 1].t_s } : null;
}

/// Index of the last element whose t_s <= t (0 when t lies before the first), -1 when empty.
export function indexAt(items: readonly { t_s: number }[], t_s: number): number {
  if (!items.length) return -1;
  let lo = 0, hi = items.length - 1;
  if (t_s < items[0].t_s) return 0;
  while (lo < hi) {
    const mid = (lo + hi + 1) >> 1;
    if (items[mid].t_s <= t_s) lo = mid;
    else hi = mid - 1;
  }
  return lo;
}

/// A time-ordered list bounded to the last `span_s` seconds; a time that goes back clears it (a
/// reset), a repeated time is skipped (a paused session repeats its frame).
class Ring<T extends { t_s: number }> {
  items: T[] = [];
  constructor(private span_s: number) {}
  push(x: T): boolean {
    if (!Number.isFinite(x.t_s)) return false;
    const last = this.items.at(-1);
    if (last && x.t_s < last.t_s) this.items = [];
    else if (last && x.t_s === last.t_s) return false;
    this.items.push(x);
    // Drop the old in batches (one copy per 256 frames, not a shift per frame).
    const cut = indexAt(this.items, x.t_s - this.span_s);
    if (cut > 256) this.items = this.items.slice(cut);
    return true;
  }
}

/// The live window: the frames and events this page received, the last LIVE_WINDOW_S seconds.
export class LiveWindow implements ReplaySource {
  readonly label = 'live window';
  private frames: Ring<Telemetry>;
  private timings: Ring<Timing>;
  private eventList: EventMessage[] = [];
  /// Increases whenever the window starts anew (a reset, another session).
  generation = 0;

  constructor(private span_s = LIVE_WINDOW_S) {
    this.frames = new Ring(span_s);
    this.timings = new Ring(span_s);
  }

  get telemetry(): readonly Telemetry[] {
    return this.frames.items;
  }
  get timing(): readonly Timing[] {
    return this.timings.items;
  }
  /// The events within the frames' range (older ones dropped).
  get events(): readonly EventMessage[] {
    const first = this.frames.items[0]?.t_s ?? Infinity;
    if (this.eventList.length && this.eventList[0].t_s < first) this.eventList = this.eventList.filter((e) => e.t_s >= first);
    return this.eventList;
  }

  addTelemetry(t: Telemetry): void {
    const before = this.frames.items.length ? this.frames.items[0] : null;
    this.frames.push(t);
    if (before && this.frames.items[0] !== before && this.frames.items.length === 1) this.startAnew();
  }
  addTiming(t: Timing): void {
    this.timings.push(t);
  }
  /// An event (from the stream or the hello's recent events), once per seq; one earlier than the
  /// last (a reset) starts the list anew.
  addEvent(e: EventMessage): void {
    const last = this.eventList.at(-1);
    if (last && e.seq <= last.seq) return;
    if (last && e.t_s < last.t_s) this.eventList = [];
    this.eventList.push(e);
  }
  /// Another session (or a reconnect that starts over): nothing of the old one is kept.
  clear(): void {
    this.frames = new Ring(this.span_s);
    this.timings = new Ring(this.span_s);
    this.eventList = [];
    ++this.generation;
  }
  private startAnew(): void {
    // The reset cleared the frames; the timing and events of the old run go too.
    this.timings = new Ring(this.span_s);
    this.eventList = [];
    ++this.generation;
  }
}

export const replaySpeeds = [0.1, 0.25, 0.5, 1, 2, 4] as const;

/// The cursor over a source: live (following the newest frame) or at a time, playing or not.
export class ReplayClock {
  /// null: live.
  private cursor: number | null = null;
  playing = false;
  speed = 1;
  private source: ReplaySource;

  constructor(readonly live: ReplaySource) {
    this.source = live;
  }

  get isLive(): boolean {
    return this.cursor === null;
  }
  get current(): ReplaySource {
    return this.source;
  }
  /// The replayed time (s), or the newest frame's when live; NaN when there is no frame.
  get time(): number {
    return this.cursor ?? sourceRange(this.source)?.to ?? NaN;
  }

  /// Replays another source (an MCAP file) from its start; `null` replays the live window again.
  open(source: ReplaySource | null): void {
    this.source = source ?? this.live;
    this.playing = false;
    const r = sourceRange(this.source);
    this.cursor = r ? (source ? r.from : r.to) : null;
  }

  /// Moves the cursor to `t_s` (clamped to the source's range); from live, replay starts there.
  seek(t_s: number): void {
    const r = sourceRange(this.source);
    if (!r || !Number.isFinite(t_s)) return;
    this.cursor = Math.min(r.to, Math.max(r.from, t_s));
  }

  /// Back to live: the live window, following the newest frame.
  goLive(): void {
    this.source = this.live;
    this.cursor = null;
    this.playing = false;
  }

  /// Play / pause; playing at the end starts again from the start.
  togglePlay(): void {
    if (this.isLive) this.seek(this.time);
    const r = sourceRange(this.source);
    if (!this.playing && r && this.cursor !== null && this.cursor >= r.to) this.cursor = r.from;
    this.playing = !this.playing && !!r;
  }

  setSpeed(speed: number): void {
    if (Number.isFinite(speed) && speed > 0) this.speed = speed;
  }

  /// `n` frames forward (n > 0) or back (n < 0) from the frame shown; pauses.
  stepFrames(n: number): void {
    const frames = this.source.telemetry;
    if (!frames.length) return;
    const i = indexAt(frames, this.time);
    this.playing = false;
    this.cursor = frames[Math.max(0, Math.min(frames.length - 1, i + n))].t_s;
  }

  /// `dt_s` seconds forward or back; pauses.
  stepSeconds(dt_s: number): void {
    this.playing = false;
    this.seek(this.time + dt_s);
  }

  /// The next (dir > 0) or previous (dir < 0) event of the kinds asked (all marked kinds by
  /// default): the cursor goes to the first frame at or after it (the event shows there). An
  /// event belongs to that frame, so "previous" skips the events of the frame shown. False when
  /// there is none.
  jumpToEvent(dir: 1 | -1, kinds: MarkerKind[] = ['touch', 'push', 'fault']): boolean {
    const frames = this.source.telemetry;
    if (!frames.length) return false;
    const i = indexAt(frames, this.time);
    const shown = frames[i].t_s, before = i > 0 ? frames[i - 1].t_s : -Infinity;
    const marked = this.source.events.filter((e) => {
      const k = markerKind(e.type);
      return k !== null && kinds.includes(k);
    });
    const e = dir > 0 ? marked.find((x) => x.t_s > shown) : marked.filter((x) => x.t_s <= before).at(-1);
    if (!e) return false;
    const j = Math.min(frames.length - 1, indexAt(frames, e.t_s) + (frames[indexAt(frames, e.t_s)].t_s < e.t_s ? 1 : 0));
    this.playing = false;
    this.cursor = frames[j].t_s;
    return true;
  }

  /// Advances a playing cursor by `elapsed_ms` of wall time; at the end it stops.
  advance(elapsed_ms: number): void {
    if (!this.playing || this.cursor === null) return;
    const r = sourceRange(this.source);
    if (!r) return;
    this.cursor = Math.min(r.to, this.cursor + (elapsed_ms / 1000) * this.speed);
    if (this.cursor >= r.to) this.playing = false;
  }

  /// The frame to draw: the last one at or before the cursor (the newest when live).
  frame(): Telemetry | null {
    const frames = this.source.telemetry;
    if (!frames.length) return null;
    return this.isLive ? frames[frames.length - 1] : frames[indexAt(frames, this.time)];
  }
}

/// What the plots need to show the `window_s` before frame `target` when they show the window
/// before frame `shown` (-1: something else, e.g. live): the frames from `first` to `target` pushed
/// in order, after emptying them when `clear`. A step forward within the window pushes only the
/// new frames; a step back or a jump beyond the window refills.
export function plotFeed(frames: readonly { t_s: number }[], shown: number, target: number, window_s: number): { clear: boolean; first: number } {
  if (shown >= 0 && shown < frames.length && target >= shown && frames[target].t_s - frames[shown].t_s < window_s)
    return { clear: false, first: shown + 1 };
  let first = indexAt(frames, frames[target].t_s - window_s);
  if (frames[first].t_s < frames[target].t_s - window_s) ++first;
  return { clear: true, first: Math.min(first, target) };
}
