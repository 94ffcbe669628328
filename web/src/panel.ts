// The parameter panel (lil-gui): session (scenario, object, physics), gains, the weights of
// eps_grasp, sensor settings, interaction settings, overlays, and every other parameter in a
// closed folder. A change goes to the server as `set_params`; what the panel shows is what the
// server reports back (GET /sessions/{id} after the ack and after every params_changed event),
// so two tabs on one session show the same values.

import GUI, { type Controller } from 'lil-gui';
import { defaultDisturbances, impulseFor } from './disturbances';
import type { ParamSpec } from './protocol';
import { overlayNames, type OverlayName } from './scene';

export const paramGroups: { title: string; keys: string[] }[] = [
  {
    title: 'Gains',
    keys: [
      'planner.gamma_c', 'planner.gamma_g', 'planner.damping_mu', 'grip.force_N', 'grip.force_gain',
      'control.arm_kp_per_effort', 'control.arm_kd_per_effort', 'control.finger_kp_per_effort',
      'control.finger_kd_per_effort', 'drag.stiffness_per_kg',
    ],
  },
  {
    title: 'eps_grasp weights',
    keys: [
      'eval.weight_velocity_1', 'eval.weight_velocity_2', 'eval.weight_force_1', 'eval.weight_force_2',
      'eval.weight_passive_1', 'eval.weight_passive_2', 'eval.weight_active_1', 'eval.weight_active_2',
    ],
  },
  {
    title: 'Sensors',
    keys: [
      'vision.rate_hz', 'vision.latency_ms', 'vision.noise_m', 'vision.noise_rad', 'vision.occlusion_limit',
      'tactile.threshold_N', 'tactile.noise_N', 'encoder.noise_rad', 'encoder.resolution_rad',
    ],
  },
];

export interface PanelActions {
  setParam(key: string, value: number): void;
  reset(scenario: string): void;
  newSession(opts: { object: string; physics: string; scenario: string; profile?: string }): void;
  overlay(name: OverlayName, on: boolean): void;
  /// The whole panel was closed (true) or opened.
  collapsed?(closed: boolean): void;
}

/// The disturbances as velocity changes of the object (m/s; the impulse sent is mass × Δv) and
/// the offset of "move object".
export interface InteractionSettings {
  click_dv_mps: number;
  push_dv_mps: number;
  random_dv_mps: number;
  move_dx_m: number;
  move_dy_m: number;
  move_dz_m: number;
}

export class Panel {
  readonly gui: GUI;
  readonly values: Record<string, number> = {};
  readonly session = { scenario: '', object: '', physics: 'ode', profile: 'graspd' };
  readonly interaction: InteractionSettings = { ...defaultDisturbances, move_dx_m: 0, move_dy_m: 0.03, move_dz_m: 0 };
  /// What the push of the set Δv is on this session's object (the panel shows it).
  readonly pushInfo = { push_Ns: '' };
  private object = { name: '', mass_kg: 0 };
  private pushInfoController: Controller | null = null;
  readonly overlays: Record<string, boolean> = Object.fromEntries(overlayNames.map((n) => [n, true]));
  private controllers = new Map<string, Controller>();
  private sessionFolder: GUI | null = null;
  private built = false;

  constructor(container: HTMLElement, private actions: PanelActions) {
    this.gui = new GUI({ container, title: 'controls', width: 268 });
    this.gui.domElement.id = 'panel';
    // The whole panel collapses (its title): the dock shrinks to a strip and the view widens.
    this.gui.onOpenClose((g) => {
      if (g === this.gui) actions.collapsed?.(this.gui._closed);
    });
  }

  /// Builds the folders for a session's parameters (once per hello: the keys do not change).
  build(specs: ParamSpec[], scenarios: string[], objects: string[], current: { scenario: string; object: string; physics: string }): void {
    Object.assign(this.session, current);
    if (this.built) {
      this.rebuildSession(scenarios, objects);
      this.applyServerValues(Object.fromEntries(specs.map((s) => [s.key, s.value ?? NaN])));
      return;
    }
    this.built = true;
    this.rebuildSession(scenarios, objects);
    const bySpec = new Map(specs.map((s) => [s.key, s]));
    const used = new Set<string>();
    for (const group of paramGroups) {
      const folder = this.gui.addFolder(group.title);
      folder.close(); // titles only at first: the view stays visible
      for (const key of group.keys) {
        const s = bySpec.get(key);
        if (!s) continue;
        used.add(key);
        this.addParam(folder, s);
      }
    }
    const inter = this.gui.addFolder('Interaction');
    const dv = (key: 'push_dv_mps' | 'random_dv_mps' | 'click_dv_mps', name: string, help: string) => {
      const c = inter.add(this.interaction, key, 0.01, 3, 0.01).name(name).onChange(() => this.updatePushInfo());
      c.domElement.title = help;
    };
    dv('push_dv_mps', 'push Δv (m/s)', 'the push button (P): an impulse of mass × Δv sideways (+y). On the held sphere of the lift (0.1 kg, measured at 6 s, one run each): 0.3, 0.5 and 1 m/s leave it in the hand (it moves 2-7 mm in the grip); 2 m/s knocks it out onto the table; 4 m/s (the old fixed 0.4 N s) throws it off the table. The lift scenario itself pushes 0.04 N s (0.4 m/s) at 3.5 s.');
    dv('random_dv_mps', 'random Δv (m/s)', 'the random disturbance (R): mass × Δv in a random direction');
    dv('click_dv_mps', 'Shift+click Δv (m/s)', 'Shift+click on the object: mass × Δv along the view ray at the clicked point');
    this.pushInfoController = inter.add(this.pushInfo, 'push_Ns').name('push is').disable();
    this.pushInfoController.domElement.title = 'the impulse the push button sends to this session\'s object (N s = mass × Δv)';
    this.updatePushInfo();
    inter.add(this.interaction, 'move_dx_m', -0.2, 0.2, 0.005).name('move object dx (m)');
    inter.add(this.interaction, 'move_dy_m', -0.2, 0.2, 0.005).name('move object dy (m)');
    inter.add(this.interaction, 'move_dz_m', -0.2, 0.2, 0.005).name('move object dz (m)');
    inter.close();
    const ov = this.gui.addFolder('Overlays');
    for (const name of overlayNames) ov.add(this.overlays, name).onChange((on: boolean) => this.actions.overlay(name, on));
    ov.close();
    const all = this.gui.addFolder('All parameters');
    const byPrefix = new Map<string, ParamSpec[]>();
    for (const s of specs) {
      if (used.has(s.key)) continue;
      const prefix = s.key.split('.')[0];
      if (!byPrefix.has(prefix)) byPrefix.set(prefix, []);
      byPrefix.get(prefix)!.push(s);
    }
    for (const [prefix, list] of byPrefix) {
      const f = all.addFolder(prefix);
      for (const s of list) this.addParam(f, s);
      f.close();
    }
    all.close();
  }

  /// The session's object (its mass scales the disturbances).
  setObject(name: string, mass_kg: number): void {
    this.object = { name, mass_kg };
    this.updatePushInfo();
  }

  /// The impulse (N s) of a disturbance with velocity change `dv_mps` on the session's object.
  impulse_Ns(dv_mps: number): number {
    return impulseFor(this.object.mass_kg, dv_mps);
  }

  private updatePushInfo(): void {
    const m = this.object.mass_kg;
    this.pushInfo.push_Ns = m > 0 ? `${impulseFor(m, this.interaction.push_dv_mps).toFixed(3)} N s (${m} kg)` : '–';
    this.pushInfoController?.updateDisplay();
  }

  private rebuildSession(scenarios: string[], objects: string[]): void {
    // The session folder comes first; its choices are rebuilt for every hello.
    if (!this.sessionFolder) this.sessionFolder = this.gui.addFolder('Session');
    const f = this.sessionFolder;
    for (const c of [...f.controllers]) c.destroy();
    f.add(this.session, 'scenario', scenarios).name('scenario (reset)').onFinishChange((v: string) => this.actions.reset(v));
    f.add(this.session, 'object', objects)
      .name('object (new session)')
      .onFinishChange((v: string) => this.actions.newSession({ ...this.session, object: v }));
    f.add(this.session, 'physics', ['ode', 'none'])
      .name('physics (new session)')
      .onFinishChange((v: string) => this.actions.newSession({ ...this.session, physics: v }));
    // paper: Eqns (18)-(29) with every departure of graspd off (docs/grasp-math.md).
    f.add(this.session, 'profile', ['graspd', 'paper'])
      .name('profile (new session)')
      .onFinishChange((v: string) => this.actions.newSession({ ...this.session, profile: v }));
  }

  private addParam(folder: GUI, s: ParamSpec): void {
    this.values[s.key] = s.value ?? s.default ?? 0;
    const label = s.key.split('.').slice(1).join('.') + (s.unit && s.unit !== '1' ? ` (${s.unit})` : '');
    const finite = s.min !== null && s.max !== null && Number.isFinite(s.min) && Number.isFinite(s.max);
    const slider = finite && (s.max as number) - (s.min as number) <= 1000;
    const c = slider
      ? folder.add(this.values, s.key, s.min as number, s.max as number, ((s.max as number) - (s.min as number)) / 1000)
      : folder.add(this.values, s.key);
    c.name(label);
    c.domElement.title = `${s.key}: ${s.help} [${s.min ?? '-inf'}, ${s.max ?? 'inf'}] ${s.unit}`;
    c.domElement.dataset.key = s.key;
    c.onFinishChange((v: number) => this.actions.setParam(s.key, v));
    this.controllers.set(s.key, c);
  }

  /// Shows the values the server reports (the reflection of set_params, also from other tabs).
  applyServerValues(values: Record<string, number>): void {
    for (const [k, v] of Object.entries(values)) {
      if (!Number.isFinite(v)) continue;
      const c = this.controllers.get(k);
      this.values[k] = v;
      c?.updateDisplay();
    }
  }
}
