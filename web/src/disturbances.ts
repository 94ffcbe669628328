// Disturbances scaled to the scene: the panel sets a velocity change of the object (m/s), and the
// impulse sent is that times the object's mass (N s = kg m/s), so one setting means the same on a
// 0.08 kg capsule and a 0.2 kg bottle. Pure logic: interaction.ts sends them.

import type { Vec3 } from './protocol';

/// Velocity changes (m/s) of the object, per action.
export interface DisturbanceSettings {
  /// The push button: sideways (+y), one the default grasp survives.
  push_dv_mps: number;
  /// The random-disturbance button: the same size in a random direction.
  random_dv_mps: number;
  /// Shift+click: along the view ray at the clicked point.
  click_dv_mps: number;
}

/// The defaults. The held 0.1 kg sphere of the lift (pushed sideways at 6 s, one run each) stays in
/// the hand after 0.3, 0.5 and 1 m/s (its place in the grip moves 2-7 mm), falls onto the table
/// after 2 m/s and off it after 4 m/s (the old fixed 0.4 N s). The lift scenario's own push at
/// 3.5 s is 0.04 N s (0.4 m/s on the sphere).
export const defaultDisturbances: DisturbanceSettings = { push_dv_mps: 0.3, random_dv_mps: 0.3, click_dv_mps: 0.3 };

/// The impulse (N s) that changes the velocity of an object of `mass_kg` by `dv_mps`.
export function impulseFor(mass_kg: number, dv_mps: number): number {
  if (!(mass_kg > 0) || !Number.isFinite(mass_kg)) throw new Error(`the object's mass must be positive (got ${mass_kg} kg)`);
  return mass_kg * dv_mps;
}

/// The push: +y (sideways to the hand), magnitude mass × dv.
export function pushVector(mass_kg: number, dv_mps: number): Vec3 {
  return [0, impulseFor(mass_kg, dv_mps), 0];
}

/// A uniformly random direction on the sphere times mass × dv; `random` in [0, 1).
export function randomVector(mass_kg: number, dv_mps: number, random: () => number = Math.random): Vec3 {
  const phi = random() * 2 * Math.PI, z = 2 * random() - 1;
  const r = Math.sqrt(1 - z * z), m = impulseFor(mass_kg, dv_mps);
  return [m * r * Math.cos(phi), m * r * Math.sin(phi), m * z];
}

/// What a disturbance of this size is, for the panel: "0.030 N s on sphere (0.10 kg): 0.30 m/s".
export function describeDisturbance(object: string, mass_kg: number, dv_mps: number): string {
  return `${impulseFor(mass_kg, dv_mps).toFixed(3)} N s on ${object} (${mass_kg.toFixed(2)} kg): Δv ${dv_mps.toFixed(2)} m/s`;
}
