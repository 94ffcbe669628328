// window.graspd: for tests and scripts. The session, the connection, the latest frames, the
// messages (and their groups as listed), the plots, where things are drawn, and the camera.

import type { App } from './app';
import type { FrameCost } from './frameloop';
import type { HelpOverlay } from './help';
import type { Command } from './protocol';
import { type MarkerKind, sourceRange } from './replay';
import type { CameraPreset } from './scene';

export function installAutomation(app: App, frameCost: FrameCost, help: HelpOverlay): void {
  const { view, plots, panel } = app;
  const conn = app.conn;
  const automation = {
    get sessionId() {
      return app.sessionId;
    },
    get connected() {
      return conn.connected;
    },
    get lastTelemetry() {
      return app.lastTelemetry;
    },
    get lastTiming() {
      return app.lastTiming;
    },
    get hello() {
      return app.hello;
    },
    get frames() {
      return app.frames;
    },
    get reconnects() {
      return conn.reconnects;
    },
    get params() {
      return { ...panel.values };
    },
    get serverParams() {
      return { ...app.serverParams };
    },
    /// Every message, newest last: { t (wall ms), kind, text }.
    messages: app.hud.log.all,
    /// The message list as shown: one entry per repeated text, with its count, newest first.
    messageGroups: () => app.hud.log.visible().map((g) => ({ kind: g.kind, text: g.text, key: g.key, count: g.count })),
    frameCost,
    get glRenderer() {
      return view.glRenderer;
    },
    /// The 3D view's resolution relative to CSS pixels (lowered on slow software GL).
    get resolutionScale() {
      return view.resolutionScale;
    },
    /// The page pixel position of a part of the scene: 'object' (the session's object, also by its
    /// name), 'hand' (the palm), 'table', or a robot link by name; null if it is not drawn.
    screenPositionOf: (name: string) => view.screenPositionOf(name),
    /// The page pixel rectangle of a part's bounding box (names as for screenPositionOf).
    screenBoxOf: (name: string) => view.screenBoxOf(name),
    send: (c: Command) => conn.send(c),
    plots: {
      ids: () => plots.ids(),
      lastTimes: () => plots.lastTimes(),
      redrawCounts: () => plots.redrawCounts(),
      latestValues: () => plots.latestValues(),
      seriesShown: (id: string) => plots.seriesShown(id),
      get redraws() {
        return plots.redraws;
      },
      get paused() {
        return plots.paused;
      },
    },
    /// The disturbance sizes of the panel (Δv, m/s) and the impulse (N s) a push sends now.
    get disturbances() {
      return { ...panel.interaction, push_Ns: panel.impulse_Ns(panel.interaction.push_dv_mps) };
    },
    /// RGBA of the 3D view at page points, from a fresh render (for pixel checks).
    pixelsAt(points: { x: number; y: number }[]): number[][] {
      view.render();
      const c = view.renderer.domElement;
      const rect = c.getBoundingClientRect();
      const tmp = document.createElement('canvas');
      tmp.width = c.width;
      tmp.height = c.height;
      const ctx = tmp.getContext('2d')!;
      ctx.drawImage(c, 0, 0);
      const sx = c.width / rect.width, sy = c.height / rect.height;
      return points.map((p) => Array.from(ctx.getImageData(Math.round((p.x - rect.left) * sx), Math.round((p.y - rect.top) * sy), 1, 1).data));
    },
    overlays: (name: string, on: boolean) => view.setOverlay(name as any, on),
    /// Puts the camera at `position` looking at `target` (world frame, metres), e.g. for close-ups.
    setCamera(position: [number, number, number], target: [number, number, number]) {
      view.camera.position.set(...position);
      view.controls.target.set(...target);
      view.controls.update();
      view.render();
    },
    /// A camera preset: 'default', 'front', 'side', 'top'.
    cameraPreset: (p: CameraPreset) => view.setCameraPreset(p),
    get help() {
      return help.isOpen;
    },
    /// The replay: where the cursor is, what it replays, and the moves the timeline makes.
    replay: {
      get live() {
        return app.replay.isLive;
      },
      get time() {
        return app.replay.time;
      },
      get playing() {
        return app.replay.playing;
      },
      get source() {
        return app.replay.current.label;
      },
      range: () => sourceRange(app.replay.current),
      events: () => app.replay.current.events.map((e) => ({ t_s: e.t_s, type: e.type, seq: e.seq })),
      /// The frame drawn now (its time, tick and object pose).
      frame: () => {
        const f = app.replay.frame();
        return f ? { t_s: f.t_s, tick: f.tick, object: f.object } : null;
      },
      seek: (t_s: number) => app.replay.seek(t_s),
      jumpToEvent: (dir: 1 | -1, kinds?: MarkerKind[]) => app.replay.jumpToEvent(dir, kinds),
      togglePlay: () => app.replay.togglePlay(),
      setSpeed: (x: number) => app.replay.setSpeed(x),
      goLive: () => app.replay.goLive(),
    },
    /// The session's object as the 3D view draws it now: position (m) and quaternion (w, x, y, z).
    drawnObjectPose: () => view.objectPose(),
  };
  (window as any).graspd = automation;
}
