import { describe, expect, it } from 'vitest';
import { LOG_AXIS_MIN, logRangeWithFloor, rangeWithMinSpan, tickLabels } from './axes';

describe('plot axes', () => {
  it('tick labels carry the decimals their spacing needs', () => {
    expect(tickLabels([0, 0.0005, 0.001, 0.0015], false)).toEqual(['0.0000', '0.0005', '0.0010', '0.0015']);
    expect(tickLabels([-1, -0.5, 0, 0.5, 1], false)).toEqual(['-1.0', '-0.5', '0.0', '0.5', '1.0']);
    expect(tickLabels([0, 200, 400], false)).toEqual(['0', '200', '400']);
    expect(tickLabels([1e-6, 1e-4, 1e-2], true)).toEqual(['1e-6', '1e-4', '1e-2']);
  });

  it('a flat series gets the minimum span around it', () => {
    const r = rangeWithMinSpan(2);
    expect(r(null, 0, 0)).toEqual([-1, 1]);
    expect(r(null, 5, 5.5)).toEqual([4.25, 6.25]);
    const wide = r(null, 0, 10);
    expect(wide[0]).toBeCloseTo(-0.5);
    expect(wide[1]).toBeCloseTo(10.5);
    expect(r(null, null, null)).toEqual([-1, 1]);
  });

  it('a log range spans whole decades and never goes below the floor', () => {
    const r = logRangeWithFloor();
    expect(r(null, 2e-3, 5)).toEqual([1e-3, 10]);
    expect(r(null, 1e-2, 1)).toEqual([1e-2, 1]);
    expect(r(null, 3, 3)).toEqual([1, 10]);
    // a converged eps_contact: the axis stops at the floor
    expect(r(null, 8.7e-25, 1.6e-18)).toEqual([LOG_AXIS_MIN, 1e-17]);
    expect(r(null, 5e-324, 1e-300)).toEqual([LOG_AXIS_MIN, 1e-19]);
    expect(r(null, null, null)).toEqual([null, null]);
    for (let e = -30; e <= 20; ++e) {
      const [lo, hi] = r(null, 3 * 10 ** e, 7 * 10 ** (e + 2)) as [number, number];
      expect(lo).toBeGreaterThanOrEqual(LOG_AXIS_MIN);
      expect(Number.isInteger(Math.log10(lo)) && Number.isInteger(Math.log10(hi))).toBe(true);
      expect(hi).toBeGreaterThan(lo);
    }
  });
});
