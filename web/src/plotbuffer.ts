// Rolling plot buffers: a fixed-capacity ring of rows (time + N series) that hands uPlot the
// last `window_s` seconds as aligned arrays. No allocation per push; one copy per drawn frame.
// A time that goes backwards (a reset of the session) clears the buffer. Non-finite values and
// values that a log axis cannot show become null (a gap), not a zero.

export type AlignedData = [number[], ...(number | null)[][]];

export class RollingBuffer {
  readonly series: number;
  readonly capacity: number;
  private t: Float64Array;
  private v: Float64Array[];
  private head = 0; // index of the next write
  private count = 0;
  private frozen: AlignedData | null = null;

  constructor(series: number, capacity: number, readonly logScale = false) {
    if (!(series >= 1) || !(capacity >= 2)) throw new Error('RollingBuffer: series >= 1 and capacity >= 2');
    this.series = series;
    this.capacity = capacity;
    this.t = new Float64Array(capacity);
    this.v = Array.from({ length: series }, () => new Float64Array(capacity));
  }

  get size(): number {
    return this.count;
  }

  /// The newest time, or NaN when empty.
  get lastTime(): number {
    return this.count ? this.t[(this.head - 1 + this.capacity) % this.capacity] : NaN;
  }

  /// Appends one row. A time earlier than the last clears the buffer first (session reset); the
  /// same time again replaces nothing and is skipped (a repeated frame while paused).
  push(t_s: number, values: ArrayLike<number | null | undefined>): boolean {
    if (!Number.isFinite(t_s)) return false;
    const last = this.lastTime;
    if (this.count && t_s < last) this.clear();
    else if (this.count && t_s === last) return false;
    this.t[this.head] = t_s;
    for (let i = 0; i < this.series; ++i) {
      const x = values[i];
      this.v[i][this.head] = typeof x === 'number' && Number.isFinite(x) && (!this.logScale || x > 0) ? x : NaN;
    }
    this.head = (this.head + 1) % this.capacity;
    if (this.count < this.capacity) ++this.count;
    return true;
  }

  clear(): void {
    this.head = 0;
    this.count = 0;
  }

  /// Keeps what `data()` returns fixed (the plot is paused) while pushes go on underneath.
  freeze(window_s: number): void {
    this.frozen = this.window(window_s);
  }
  unfreeze(): void {
    this.frozen = null;
  }
  get isFrozen(): boolean {
    return this.frozen !== null;
  }

  /// The rows of the last `window_s` seconds (before the newest time), oldest first, as uPlot's
  /// aligned data; the frozen copy while frozen.
  data(window_s: number): AlignedData {
    return this.frozen ?? this.window(window_s);
  }

  private window(window_s: number): AlignedData {
    const end = this.lastTime;
    // First row inside the window: walk back from the newest.
    let n = 0;
    while (n < this.count) {
      const idx = (this.head - 1 - n + this.capacity) % this.capacity;
      if (this.t[idx] < end - window_s) break;
      ++n;
    }
    const start = (this.head - n + this.capacity) % this.capacity;
    const xs = new Array<number>(n);
    const ys: (number | null)[][] = this.v.map(() => new Array<number | null>(n));
    for (let k = 0; k < n; ++k) {
      const idx = (start + k) % this.capacity;
      xs[k] = this.t[idx];
      for (let i = 0; i < this.series; ++i) {
        const y = this.v[i][idx];
        ys[i][k] = Number.isNaN(y) ? null : y;
      }
    }
    return [xs, ...ys];
  }

  /// Rows as CSV (header `t,<names>`), what is in the buffer now, oldest first.
  toCsv(names: string[]): string {
    const [xs, ...ys] = this.window(Infinity);
    const lines = [['t', ...names].join(',')];
    for (let k = 0; k < xs.length; ++k) lines.push([xs[k], ...ys.map((y) => (y[k] === null ? '' : y[k]))].join(','));
    return lines.join('\n') + '\n';
  }
}

/// Counts the frames that reach a plot and how often the plot was redrawn, per second.
export class RateMeter {
  private times: number[] = [];
  constructor(private span_ms = 2000) {}
  tick(now_ms: number): void {
    this.times.push(now_ms);
    while (this.times.length && this.times[0] < now_ms - this.span_ms) this.times.shift();
  }
  rate(now_ms: number): number {
    while (this.times.length && this.times[0] < now_ms - this.span_ms) this.times.shift();
    return (this.times.length * 1000) / this.span_ms;
  }
}
