// Axis helpers of the plots: tick labels with the decimals their spacing needs, and a y range
// that keeps a minimum span (a flat series at 0 still gets readable ticks). Pure: tested in node.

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

