import { describe, expect, it } from 'vitest';
import type { App } from './app';
import type { Hello, Telemetry, Timing } from './protocol';
import { LiveWindow, ReplayClock } from './replay';
import { ReplayDriver } from './replaydriver';

const frame = (t_s: number): Telemetry => ({ op: 'telemetry', t_s, seq: Math.round(t_s * 60), object: { p: [t_s, 0, 0], q: [1, 0, 0, 0] } }) as unknown as Telemetry;
const timing = (t_s: number): Timing => ({ op: 'timing', t_s }) as unknown as Timing;

/// An App with the live window and the clock, and plots and a view that record what they get.
function fakeApp() {
  const hello = { op: 'hello' } as unknown as Hello;
  const pushed: number[] = [];
  const timings: number[] = [];
  const calls: string[] = [];
  const window = new LiveWindow(60);
  const plots = {
    paused: false,
    clear: () => {
      pushed.length = 0;
      timings.length = 0;
      calls.push('clear');
    },
    prefill: () => calls.push('prefill'),
    addTelemetry: (t: Telemetry) => pushed.push(t.t_s),
    addTiming: (t: Timing) => timings.push(t.t_s),
    build: () => calls.push('plots.build'),
    setPaused: (p: boolean) => (plots.paused = p),
  };
  const view = { build: () => calls.push('view.build') };
  const app = { hello, builtFor: hello, window, replay: new ReplayClock(window), plots, view, lastTelemetry: null as Telemetry | null } as unknown as App;
  for (let i = 0; i <= 1200; ++i) {
    const f = frame(i / 60);
    window.addTelemetry(f);
    (app as { lastTelemetry: Telemetry | null }).lastTelemetry = f;
    if (i % 6 === 0) window.addTiming(timing(i / 60));
  }
  return { app, pushed, timings, calls };
}

describe('ReplayDriver', () => {
  it('draws the newest frame live and leaves the plots to the live path', () => {
    const { app, pushed, calls } = fakeApp();
    const d = new ReplayDriver(app);
    expect(d.frame(16)!.t_s).toBe(20);
    expect(pushed).toEqual([]);
    expect(calls).toEqual([]);
  });

  it('refills the plots with the 10 s before the cursor, then pushes only the new frames while playing', () => {
    const { app, pushed, timings, calls } = fakeApp();
    const d = new ReplayDriver(app);
    app.replay.seek(15);
    expect(d.frame(0)!.t_s).toBe(15);
    expect(calls).toEqual(['clear']);
    expect(pushed[0]).toBeCloseTo(5, 12);
    expect(pushed.at(-1)).toBe(15);
    expect(pushed).toHaveLength(601);
    expect(timings[0]).toBeCloseTo(5, 12);
    expect(timings.at(-1)).toBe(15);
    app.replay.togglePlay();
    const n = pushed.length;
    d.frame(100); // 0.1 s of wall time at 1x: 6 frames
    expect(pushed.length - n).toBe(6);
    expect(pushed.at(-1)).toBeCloseTo(15.1, 12);
    expect(calls).toEqual(['clear']);
  });

  it('a step back refills; going live refills from the live window', () => {
    const { app, pushed, calls } = fakeApp();
    const d = new ReplayDriver(app);
    app.replay.seek(15);
    d.frame(0);
    app.replay.stepFrames(-1);
    d.frame(0);
    expect(calls).toEqual(['clear', 'clear']);
    expect(pushed.at(-1)).toBeCloseTo(15 - 1 / 60, 12);
    app.replay.goLive();
    expect(d.frame(0)!.t_s).toBe(20);
    expect(calls).toEqual(['clear', 'clear', 'clear']);
    expect(pushed[0]).toBeCloseTo(10, 12);
    expect(pushed.at(-1)).toBe(20);
  });

  it('goes live when the live window starts anew under the replay (a reset)', () => {
    const { app } = fakeApp();
    const d = new ReplayDriver(app);
    app.replay.seek(15);
    d.frame(0);
    app.window.addTelemetry(frame(0.5));
    (app as { lastTelemetry: Telemetry | null }).lastTelemetry = frame(0.5);
    expect(d.frame(0)!.t_s).toBe(0.5);
    expect(app.replay.isLive).toBe(true);
  });

  it("builds the view and the plots for a file's own scene, and the session's again when live", () => {
    const { app, calls } = fakeApp();
    const d = new ReplayDriver(app);
    const fileHello = { op: 'hello' } as unknown as Hello;
    app.replay.open({ label: 'f.mcap', hello: fileHello, telemetry: [frame(0), frame(1)], timing: [], events: [] });
    expect(d.frame(0)!.t_s).toBe(0);
    expect(calls.slice(0, 2)).toEqual(['view.build', 'plots.build']);
    expect(app.builtFor).toBe(fileHello);
    app.replay.goLive();
    expect(d.frame(0)!.t_s).toBe(20);
    expect(app.builtFor).toBe(app.hello);
  });
});
