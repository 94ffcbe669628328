import { describe, expect, it } from 'vitest';
import type { EventMessage, Telemetry, Timing } from './protocol';
import { indexAt, LiveWindow, markerKind, plotFeed, ReplayClock, type ReplaySource, sourceRange } from './replay';

// Frames at 60 Hz from t0 (only what the replay reads: time, seq, the object's position).
const frame = (t_s: number, seq = Math.round(t_s * 60)): Telemetry => ({ op: 'telemetry', t_s, seq, object: { p: [t_s, 0, 0], q: [1, 0, 0, 0] } }) as unknown as Telemetry;
const frames = (from: number, to: number, hz = 60) => Array.from({ length: Math.round((to - from) * hz) + 1 }, (_, i) => frame(from + i / hz));
const event = (t_s: number, type: string, seq: number): EventMessage => ({ op: 'event', t_s, type, seq, values: [] }) as EventMessage;
const source = (telemetry: Telemetry[], events: EventMessage[] = [], timing: Timing[] = []): ReplaySource => ({ label: 'test', telemetry, events, timing });

describe('indexAt', () => {
  const xs = [0, 1, 2, 3].map((t_s) => ({ t_s }));
  it('finds the last item at or before a time', () => {
    expect(indexAt(xs, 2)).toBe(2);
    expect(indexAt(xs, 2.5)).toBe(2);
    expect(indexAt(xs, 99)).toBe(3);
    expect(indexAt(xs, -1)).toBe(0);
    expect(indexAt([], 1)).toBe(-1);
  });
});

describe('markerKind', () => {
  it('marks touches, pushes and faults, and nothing else', () => {
    expect(markerKind('touch')).toBe('touch');
    expect(markerKind('impulse')).toBe('push');
    expect(markerKind('push_applied')).toBe('push');
    expect(markerKind('numerical_fault')).toBe('fault');
    expect(markerKind('estop')).toBe('fault');
    expect(markerKind('release')).toBeNull();
    expect(markerKind('params_changed')).toBeNull();
  });
});

describe('LiveWindow', () => {
  it('keeps the last 60 s of frames, skips repeated ones and starts anew on a reset', () => {
    const w = new LiveWindow(60);
    for (const f of frames(0, 100)) w.addTelemetry(f);
    w.addTelemetry(frame(100)); // a paused session repeats its frame
    const r = sourceRange(w)!;
    expect(r.to).toBe(100);
    // Trimmed in batches of at most 256 frames (4.3 s at 60 Hz) beyond the 60 s.
    expect(r.from).toBeGreaterThanOrEqual(100 - 60 - 256 / 60);
    expect(r.from).toBeLessThanOrEqual(40);
    expect(w.telemetry.filter((f) => f.t_s === 100)).toHaveLength(1);
    w.addEvent(event(50, 'touch', 7));
    w.addEvent(event(50, 'touch', 7)); // again (a hello's recent events after the stream's)
    w.addEvent(event(10, 'touch', 3)); // older than the last: seen before
    expect(w.events.map((e) => e.seq)).toEqual([7]);
    const g = w.generation;
    w.addTelemetry(frame(0.5)); // time went back: a reset
    expect(w.telemetry.map((f) => f.t_s)).toEqual([0.5]);
    expect(w.events).toEqual([]);
    expect(w.generation).toBe(g + 1);
  });

  it('drops the events older than its frames', () => {
    const w = new LiveWindow(10);
    w.addEvent(event(1, 'touch', 1));
    w.addEvent(event(30, 'impulse', 2));
    for (const f of frames(0, 40)) w.addTelemetry(f);
    expect(w.events.map((e) => e.seq)).toEqual([2]);
  });
});

describe('ReplayClock', () => {
  const src = source(frames(0, 10), [event(2.01, 'touch', 1), event(2.02, 'release', 2), event(5, 'impulse', 3), event(8.5, 'numerical_fault', 4)]);

  it('is live until moved, and shows the newest frame then', () => {
    const c = new ReplayClock(src);
    expect(c.isLive).toBe(true);
    expect(c.time).toBe(10);
    expect(c.frame()!.t_s).toBe(10);
    c.seek(3.31);
    expect(c.isLive).toBe(false);
    expect(c.frame()!.t_s).toBeCloseTo(198 / 60, 12); // the frame before 3.31 s
    c.goLive();
    expect(c.isLive).toBe(true);
  });

  it('seeks within the range only', () => {
    const c = new ReplayClock(src);
    c.seek(-5);
    expect(c.time).toBe(0);
    c.seek(50);
    expect(c.time).toBe(10);
    c.seek(NaN);
    expect(c.time).toBe(10);
  });

  it('plays at its speed and stops at the end', () => {
    const c = new ReplayClock(src);
    c.seek(1);
    c.togglePlay();
    expect(c.playing).toBe(true);
    c.advance(500);
    expect(c.time).toBeCloseTo(1.5, 12);
    c.setSpeed(4);
    c.advance(500);
    expect(c.time).toBeCloseTo(3.5, 12);
    c.advance(60000);
    expect(c.time).toBe(10);
    expect(c.playing).toBe(false);
    // Play at the end starts from the beginning.
    c.togglePlay();
    expect(c.time).toBe(0);
    expect(c.playing).toBe(true);
  });

  it('steps by frames and by seconds, and pauses', () => {
    const c = new ReplayClock(src);
    c.stepFrames(-1);
    expect(c.frame()!.t_s).toBeCloseTo(10 - 1 / 60, 12);
    c.stepFrames(-60);
    expect(c.frame()!.t_s).toBeCloseTo(9 - 1 / 60, 9);
    c.togglePlay();
    c.stepSeconds(-2);
    expect(c.playing).toBe(false);
    expect(c.time).toBeCloseTo(7 - 1 / 60, 9);
    c.stepFrames(1e6);
    expect(c.frame()!.t_s).toBe(10);
  });

  it('jumps to the first frame at or after each marked event, forward and back', () => {
    const c = new ReplayClock(src);
    c.seek(0);
    expect(c.jumpToEvent(1)).toBe(true);
    // touch at 2.01 s: the frame at 121/60 = 2.0167 s shows it (the release is not marked).
    expect(c.frame()!.t_s).toBeCloseTo(121 / 60, 12);
    expect(c.jumpToEvent(1)).toBe(true);
    expect(c.time).toBeCloseTo(5, 12);
    expect(c.jumpToEvent(1)).toBe(true);
    expect(c.time).toBeCloseTo(510 / 60, 12);
    expect(c.jumpToEvent(1)).toBe(false);
    expect(c.jumpToEvent(-1)).toBe(true);
    expect(c.time).toBeCloseTo(5, 12);
    expect(c.jumpToEvent(-1)).toBe(true);
    expect(c.frame()!.t_s).toBeCloseTo(121 / 60, 12);
    expect(c.jumpToEvent(-1)).toBe(false);
    // Only pushes, from live.
    c.goLive();
    expect(c.jumpToEvent(-1, ['push'])).toBe(true);
    expect(c.time).toBeCloseTo(5, 12);
  });

  it('replays another source from its start and comes back to the live one', () => {
    const live = source(frames(100, 160));
    const c = new ReplayClock(live);
    c.open(src);
    expect(c.current).toBe(src);
    expect(c.time).toBe(0);
    c.goLive();
    expect(c.current).toBe(live);
    expect(c.time).toBe(160);
  });
});

describe('plotFeed', () => {
  const fs = frames(0, 30);
  it('pushes only the new frames for a step forward within the window', () => {
    expect(plotFeed(fs, 600, 660, 10)).toEqual({ clear: false, first: 601 });
  });
  it('refills the window before the target for a step back, a long jump or from live', () => {
    expect(plotFeed(fs, 660, 600, 10)).toEqual({ clear: true, first: 0 });
    expect(plotFeed(fs, 60, 1500, 10)).toEqual({ clear: true, first: 900 });
    expect(plotFeed(fs, -1, 1200, 10)).toEqual({ clear: true, first: 600 });
    expect(plotFeed(fs, -1, 3, 10)).toEqual({ clear: true, first: 0 });
  });
});
