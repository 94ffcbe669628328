import { describe, expect, it } from 'vitest';
import { RateMeter, RollingBuffer } from './plotbuffer';

describe('RollingBuffer', () => {
  it('returns the last window of rows, oldest first', () => {
    const b = new RollingBuffer(2, 100);
    for (let i = 0; i <= 30; ++i) b.push(i * 0.5, [i, -i]);
    const [t, a, c] = b.data(10);
    expect(t[0]).toBe(5);
    expect(t[t.length - 1]).toBe(15);
    expect(t).toHaveLength(21);
    expect(a[0]).toBe(10);
    expect(c[c.length - 1]).toBe(-30);
  });
  it('wraps around its capacity and keeps the newest rows', () => {
    const b = new RollingBuffer(1, 8);
    for (let i = 0; i < 20; ++i) b.push(i, [i * 10]);
    expect(b.size).toBe(8);
    const [t, v] = b.data(Infinity);
    expect(t).toEqual([12, 13, 14, 15, 16, 17, 18, 19]);
    expect(v).toEqual([120, 130, 140, 150, 160, 170, 180, 190]);
  });
  it('turns non-finite values into gaps, and non-positive ones on a log axis', () => {
    const lin = new RollingBuffer(1, 8);
    lin.push(0, [NaN]);
    lin.push(1, [null]);
    lin.push(2, [-1]);
    expect(lin.data(10)[1]).toEqual([null, null, -1]);
    const log = new RollingBuffer(1, 8, true);
    log.push(0, [0]);
    log.push(1, [-1e-3]);
    log.push(2, [1e-6]);
    expect(log.data(10)[1]).toEqual([null, null, 1e-6]);
  });
  it('clears when the time goes back (a reset) and skips a repeated time (paused)', () => {
    const b = new RollingBuffer(1, 8);
    b.push(1, [1]);
    b.push(2, [2]);
    expect(b.push(2, [99])).toBe(false);
    expect(b.data(10)[1]).toEqual([1, 2]);
    b.push(0.001, [5]);
    expect(b.data(10)).toEqual([[0.001], [5]]);
    expect(b.push(Infinity, [1])).toBe(false);
  });
  it('freezes what it shows while pushes go on', () => {
    const b = new RollingBuffer(1, 64);
    for (let i = 0; i < 5; ++i) b.push(i, [i]);
    b.freeze(10);
    for (let i = 5; i < 10; ++i) b.push(i, [i]);
    expect(b.data(10)[0]).toEqual([0, 1, 2, 3, 4]);
    b.unfreeze();
    expect(b.data(10)[0]).toHaveLength(10);
  });
  it('writes CSV with a header and empty cells for gaps', () => {
    const b = new RollingBuffer(2, 8);
    b.push(0.5, [1, NaN]);
    b.push(1, [2, 3]);
    expect(b.toCsv(['a', 'b'])).toBe('t,a,b\n0.5,1,\n1,2,3\n');
  });
  it('refuses a buffer that cannot hold a line', () => {
    expect(() => new RollingBuffer(0, 8)).toThrow();
    expect(() => new RollingBuffer(1, 1)).toThrow();
  });
});

describe('RateMeter', () => {
  it('counts events per second over its span', () => {
    const m = new RateMeter(1000);
    for (let t = 0; t < 2000; t += 1000 / 60) m.tick(t);
    expect(m.rate(2000)).toBeGreaterThan(58);
    expect(m.rate(2000)).toBeLessThan(62);
    expect(m.rate(5000)).toBe(0);
  });
});
