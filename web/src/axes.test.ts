import { describe, expect, it } from 'vitest';
import { rangeWithMinSpan, tickLabels } from './axes';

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
});
