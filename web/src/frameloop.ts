// The frame loop (requestAnimationFrame): sends the drag target, moves the 3D view to the newest
// telemetry (or the replayed frame: replaydriver.ts), redraws the plots that changed, renders, and
// refreshes the header and the timeline at 10 Hz.

import type { App } from './app';
import type { Interaction } from './interaction';
import { ReplayDriver } from './replaydriver';
import type { Timeline } from './timeline';

/// Smoothed cost of one frame's plot redraws and 3D render (ms), for automation and the report.
export interface FrameCost {
  plots_ms: number;
  view_ms: number;
}

export function startFrameLoop(app: App, interaction: Interaction, timeline: Timeline): FrameCost {
  const cost: FrameCost = { plots_ms: 0, view_ms: 0 };
  let appliedSeq = -1;
  let appliedHello = app.builtFor;
  const replay = new ReplayDriver(app);
  let lastHeader = 0;
  let lastFrame_ms = 0;
  let frameInterval_ms = 16;
  const frame = (now: number) => {
    ++app.frames;
    const elapsed_ms = lastFrame_ms && now > lastFrame_ms ? now - lastFrame_ms : 0;
    if (lastFrame_ms) frameInterval_ms = 0.8 * frameInterval_ms + 0.2 * (now - lastFrame_ms);
    lastFrame_ms = now;
    app.view.adaptResolution(frameInterval_ms, now);
    interaction.flushDrag();
    const t = replay.frame(elapsed_ms);
    // A new hello rebuilds the view: apply the newest frame to it even if its seq was seen.
    if (app.builtFor !== appliedHello) {
      appliedHello = app.builtFor;
      appliedSeq = -1;
    }
    if (t && t.seq !== appliedSeq) {
      appliedSeq = t.seq;
      app.view.update(t, now);
    }
    const t0 = performance.now();
    // Slow frames (software GL on a busy machine): two plots per frame, round robin.
    app.plots.draw(frameInterval_ms > 50 ? 2 : Infinity);
    const t1 = performance.now();
    app.view.render();
    const t2 = performance.now();
    cost.plots_ms = 0.9 * cost.plots_ms + 0.1 * (t1 - t0);
    cost.view_ms = 0.9 * cost.view_ms + 0.1 * (t2 - t1);
    if (now - lastHeader > 100 && t) {
      lastHeader = now;
      app.hud.update(t, app.lastTiming);
    }
    timeline.update(now);
    requestAnimationFrame(frame);
  };
  requestAnimationFrame(frame);
  return cost;
}
