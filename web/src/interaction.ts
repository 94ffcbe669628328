// What the user does to the session: the disturbance buttons (push, random, move object, scaled
// to the object's mass), the emergency stop, and the mouse in the 3D view: Ctrl+drag pulls the
// object with the drag spring, Shift+click applies an impulse at the clicked point.

import * as THREE from 'three';
import type { App } from './app';
import { pushVector, randomVector } from './disturbances';
import { commands, type Vec3 } from './protocol';

export class Interaction {
  dragging = false;
  /// The newest pointer target of a drag, sent once per animation frame (frameloop.ts).
  pendingDragTarget: Vec3 | null = null;
  private dragPlanePoint: THREE.Vector3 | null = null;

  constructor(private app: App) {}

  private mass_kg(): number | null {
    return this.app.object?.mass_kg ?? null;
  }

  /// The push button: mass × Δv sideways (+y) at the object's centre.
  push(): void {
    const p = this.app.objectPoint(), m = this.mass_kg();
    if (!p || m === null) return;
    const dv = this.app.panel.interaction.push_dv_mps;
    this.app.fire(() => commands.impulse(pushVector(m, dv), p, this.app.hello?.session.object));
  }

  randomDisturbance(): void {
    const p = this.app.objectPoint(), m = this.mass_kg();
    if (!p || m === null) return;
    this.app.fire(() => commands.impulse(randomVector(m, this.app.panel.interaction.random_dv_mps), p, this.app.hello?.session.object));
  }

  moveObject(): void {
    const p = this.app.objectPoint();
    if (!p) return;
    const i = this.app.panel.interaction;
    this.app.fire(() => commands.moveObject([p[0] + i.move_dx_m, p[1] + i.move_dy_m, p[2] + i.move_dz_m], undefined, this.app.hello?.session.object));
  }

  togglePause(): void {
    this.app.fire(this.app.lastTelemetry?.paused ? commands.resume() : commands.pause());
  }

  /// Esc: the emergency stop. A session with a driver (physical) gets `estop`: its safety layer
  /// holds the robot and goes to FAULT until `recover`. A kinematic session has no driver: Esc
  /// ends any drag and pauses it.
  emergencyStop(): void {
    if (this.dragging) this.endDrag();
    if (this.app.lastTelemetry?.safety) {
      this.app.fire(commands.estop());
      this.app.message('Esc: emergency stop sent (the safety layer holds the robot; "recover" resumes)', 'error');
    } else {
      this.app.fire(commands.pause());
      this.app.message('Esc: paused (this session has no driver, so no emergency stop)', 'error');
    }
  }

  /// The mouse in the 3D view (its element).
  installPointer(viewEl: HTMLElement): void {
    const view = this.app.view;
    viewEl.addEventListener(
      'pointerdown',
      (ev) => {
        if (!(ev.ctrlKey || ev.metaKey || ev.shiftKey) || ev.button !== 0 || !this.app.hello) return;
        // The view shows the past while replaying: a pull or a push there would act on where the
        // object was, not where it is.
        if (!this.app.replay.isLive) {
          this.app.message('replaying: L or End for live, then pull or push the object');
          return;
        }
        const hit = view.pick(ev.clientX, ev.clientY);
        if (!hit) return; // not on the object: the orbit camera pans as usual
        ev.stopPropagation();
        ev.preventDefault();
        if (ev.shiftKey && !(ev.ctrlKey || ev.metaKey)) {
          const m = this.mass_kg();
          if (m === null) return;
          const size = this.app.panel.impulse_Ns(this.app.panel.interaction.click_dv_mps);
          const dir = view.rayAt(ev.clientX, ev.clientY).ray.direction.clone().normalize().multiplyScalar(size);
          this.app.fire(() => commands.impulse([dir.x, dir.y, dir.z], hit.point, hit.object));
          return;
        }
        this.dragging = true;
        this.dragPlanePoint = new THREE.Vector3(...hit.point);
        view.setDragGrab(hit.point);
        view.controls.enabled = false;
        viewEl.setPointerCapture(ev.pointerId);
        this.app.fire(() => commands.dragStart(hit.point, hit.point, hit.object));
      },
      { capture: true },
    );
    viewEl.addEventListener('pointermove', (ev) => {
      if (!this.dragging || !this.dragPlanePoint) return;
      const p = view.pointOnViewPlane(ev.clientX, ev.clientY, this.dragPlanePoint);
      if (p) this.pendingDragTarget = [p.x, p.y, p.z];
    });
    viewEl.addEventListener('pointerup', () => this.endDrag());
    viewEl.addEventListener('pointercancel', () => this.endDrag());
  }

  endDrag(): void {
    if (!this.dragging) return;
    this.dragging = false;
    this.pendingDragTarget = null;
    this.app.view.controls.enabled = true;
    this.app.fire(commands.dragEnd());
    setTimeout(() => this.app.view.setDragGrab(null), 300);
  }

  /// Sends the newest drag target (once per animation frame: no flood of drag_move).
  flushDrag(): void {
    if (!this.pendingDragTarget || !this.dragging) return;
    try {
      this.app.conn.sendNoReply(commands.dragMove(this.pendingDragTarget));
    } catch (e) {
      this.app.message((e as Error).message, 'error');
    }
    this.pendingDragTarget = null;
  }
}
