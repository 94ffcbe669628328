// Axis helpers of the plots: tick labels with the decimals their spacing needs, a y range that
// keeps a minimum span (a flat series at 0 still gets readable ticks), and a log range with a
// floor. Pure: tested in node.

/// Tick labels with as many decimals as the tick spacing needs (no "0 0 0 0" on a narrow range).
export function tickLabels(values: number[], log: boolean): string[] {
  if (log) return values.map((v) => (v === null || v === undefined ? '' : v.toExponential(0)));
  const finite = values.filter((v) => Number.isFinite(v));
  let step = Infinity;
  for (let i = 1; i < finite.length; ++i) step = Math.min(step, Math.abs(finite[i] - finite[i - 1]));
  const decimals = Number.isFinite(step) && step > 0 ? Math.max(0, Math.min(6, -Math.floor(Math.log10(step) + 1e-9))) : 0;
  return values.map((v) => (v === null || v === undefined ? '' : v.toFixed(decimals)));
}

/// A y range with at least `minSpan` around the data; a wider one padded by 5 % each side.
export function rangeWithMinSpan(minSpan: number): (u: unknown, min: number | null, max: number | null) => [number, number] {
  return (_u, min, max) => {
    if (min === null || max === null || !Number.isFinite(min) || !Number.isFinite(max)) return [-minSpan / 2, minSpan / 2];
    if (max - min >= minSpan) {
      const pad = 0.05 * (max - min);
      return [min - pad, max + pad];
    }
    const mid = (min + max) / 2;
    return [mid - minSpan / 2, mid + minSpan / 2];
  };
}


/// The lowest value a log axis shows. uPlot 1.6's log tick splits count up from the scale's
/// minimum in steps of its decade and round each step to that decade's decimals; below about
/// 1e-25 the rounding falls out of its table of steps, rounds to 0 and never reaches the maximum,
/// so the split array grows until the page throws "Invalid array length". A converged
/// eps_contact reaches 1e-25 and less. What lies below the floor is drawn at the axis' bottom
/// edge; the legend still shows the value.
export const LOG_AXIS_MIN = 1e-20;

/// A log-10 range over whole decades around the data, never below `floor` (a power of ten).
export function logRangeWithFloor(floor = LOG_AXIS_MIN): (u: unknown, min: number | null, max: number | null) => [number | null, number | null] {
  const decade = (e: number) => Number(`1e${e}`); // exact, unlike 10 ** e for e < 0
  return (_u, min, max) => {
    if (min === null || max === null || !(min > 0) || !(max > 0)) return [null, null];
    const lo = Math.floor(Math.log10(Math.max(min, floor)) + 1e-12);
    let hi = Math.ceil(Math.log10(Math.max(max, floor)) - 1e-12);
    if (hi <= lo) hi = lo + 1;
    return [decade(lo), decade(hi)];
  };
}
