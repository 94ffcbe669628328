import { describe, expect, it } from 'vitest';
import { defaultDisturbances, describeDisturbance, impulseFor, pushVector, randomVector } from './disturbances';

describe('disturbances scaled to the object', () => {
  it('an impulse is mass times the velocity change', () => {
    expect(impulseFor(0.1, 0.3)).toBeCloseTo(0.03, 12);
    expect(impulseFor(0.2, 0.3)).toBeCloseTo(0.06, 12);
    expect(pushVector(0.1, defaultDisturbances.push_dv_mps)).toEqual([0, impulseFor(0.1, defaultDisturbances.push_dv_mps), 0]);
  });

  it('the default push is far below the old fixed 0.4 N s on the 0.1 kg sphere', () => {
    expect(pushVector(0.1, defaultDisturbances.push_dv_mps)[1]).toBeLessThanOrEqual(0.04);
  });

  it('a random disturbance has the size asked for', () => {
    let s = 0.123;
    const rnd = () => (s = (s * 9301 + 49297) % 1);
    for (let i = 0; i < 20; ++i) {
      const v = randomVector(0.15, 0.5, rnd);
      expect(Math.hypot(...v)).toBeCloseTo(0.075, 10);
    }
  });

  it('refuses a mass that is not positive', () => {
    expect(() => impulseFor(0, 1)).toThrow(/mass must be positive/);
    expect(() => impulseFor(NaN, 1)).toThrow(/mass/);
  });

  it('says what a push does', () => {
    expect(describeDisturbance('sphere', 0.1, 0.3)).toBe('0.030 N s on sphere (0.10 kg): Δv 0.30 m/s');
  });
});
