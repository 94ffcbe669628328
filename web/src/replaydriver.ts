// What the replay cursor changes on the page, once per animation frame: the frame the 3D view
// draws and the plots' buffers. Both take the replayed frames through the live path (the view's
// update, the plots' addTelemetry and addTiming): a step forward pushes the new frames, a step
// back or a jump refills the plots' 10 s window ending at the cursor, and going live refills them
// from the live window (and the hello's history before it), so the live plots go on as before.

import type { App } from './app';
import { WINDOW_S } from './plots';
import type { Hello, Telemetry } from './protocol';
import { indexAt, plotFeed, type ReplaySource } from './replay';

export class ReplayDriver {
  /// The time of the frame the plots end at in replay (NaN: they show live).
  private shown_s = NaN;
  private shownSource: ReplaySource | null = null;
  private shownGeneration = -1;

  constructor(private app: App) {}

  /// Advances a playing cursor by `elapsed_ms` and returns the frame to draw (the newest live
  /// one when live).
  frame(elapsed_ms: number): Telemetry | null {
    const app = this.app;
    const clock = app.replay;
    clock.advance(elapsed_ms);
    this.buildFor(clock.current.hello ?? app.hello);
    if (clock.isLive) {
      if (!Number.isNaN(this.shown_s)) this.backToLive();
      return app.lastTelemetry;
    }
    const src = clock.current;
    // The live window started anew under the replay (a reset, another session): live again.
    if (src === app.window && this.shownSource === src && app.window.generation !== this.shownGeneration) {
      clock.goLive();
      return this.frame(0);
    }
    const frames = src.telemetry;
    if (!frames.length) return null;
    if (Number.isNaN(this.shown_s) && app.plots.paused) app.plots.setPaused(false);
    const target = indexAt(frames, clock.time);
    let shown = -1;
    if (src === this.shownSource && app.window.generation === this.shownGeneration && !Number.isNaN(this.shown_s)) {
      const i = indexAt(frames, this.shown_s);
      if (frames[i].t_s === this.shown_s) shown = i;
    }
    if (shown !== target) this.feed(src, shown, target);
    return frames[target];
  }

  /// The view and the plots for the scene of what is shown (a file's own scene, or the session's).
  private buildFor(hello: Hello | null): void {
    const app = this.app;
    if (!hello || hello === app.builtFor) return;
    app.view.build(hello);
    app.plots.build(hello);
    app.builtFor = hello;
    this.shown_s = NaN;
    this.shownSource = null;
    if (hello === app.hello) this.backToLive();
  }

  private feed(src: ReplaySource, shown: number, target: number): void {
    const plots = this.app.plots;
    const frames = src.telemetry;
    const { clear, first } = plotFeed(frames, shown, target, WINDOW_S);
    const t0 = clear ? frames[first].t_s : frames[shown].t_s, t1 = frames[target].t_s;
    if (clear) plots.clear();
    for (let i = first; i <= target; ++i) plots.addTelemetry(frames[i]);
    // The timing frames of the same span: [t0, t1] when refilled, (t0, t1] when pushed on.
    for (const t of src.timing) if ((clear ? t.t_s >= t0 : t.t_s > t0) && t.t_s <= t1) plots.addTiming(t);
    this.shown_s = t1;
    this.shownSource = src;
    this.shownGeneration = this.app.window.generation;
  }

  /// The live plots again: the hello's history, then the live window's last 10 s.
  private backToLive(): void {
    const app = this.app;
    const frames = app.window.telemetry;
    this.shown_s = NaN;
    this.shownSource = null;
    app.plots.clear();
    const last = frames.at(-1);
    const from = last ? last.t_s - WINDOW_S : Infinity;
    if (app.hello && (!last || frames[0].t_s > from)) app.plots.prefill(app.hello);
    if (!last) return;
    for (let i = indexAt(frames, from); i < frames.length; ++i) if (frames[i].t_s >= from) app.plots.addTelemetry(frames[i]);
    for (const t of app.window.timing) if (t.t_s >= from) app.plots.addTiming(t);
  }
}
