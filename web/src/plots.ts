// The live plots (uPlot), each over a rolling 10 s window of session time: Fig. 12
// (eps_grasp and eps_contact), the eight evaluation components, the contact distances, the
// finger and arm joints (Fig. 11), and the loop's timing with its missed ticks. Buffers fill
// from telemetry (and, at connect, from the hello's 10 s history); the plots redraw at display
// rate when something new came in. Pausing freezes what is shown while the buffers keep filling.
// Each plot has labelled axes with units, ticks formatted to their spacing, a legend whose
// entries hide and show their series (click), and a note where a figure needs one; a plot that
// does not apply to the session (the arm joints of a kinematic session) is left out. The plots
// share the column's height.

import uPlot from 'uplot';
import 'uplot/dist/uPlot.min.css';
import { armJointValues, armJoints } from './kinematics';
import { logRangeWithFloor, rangeWithMinSpan, tickLabels } from './axes';
import { RollingBuffer } from './plotbuffer';
import { recordingColumnOf, type Hello, type SceneJoint, type Telemetry, type Timing } from './protocol';

export const WINDOW_S = 10;
const CAPACITY = 2048; // > 10 s at 120 Hz

const palette = ['#4cc9f0', '#f72585', '#ffd166', '#06d6a0', '#f77f00', '#9b5de5', '#e9ecef', '#90be6d', '#ef476f', '#118ab2'];

export interface PlotSpec {
  id: string;
  title: string;
  unit: string;
  /// The y axis label (with the unit).
  yLabel: string;
  log: boolean;
  /// How to read the plot: the title's tooltip; `noteShort`, if given, is shown under the title.
  note?: string;
  noteShort?: string;
  /// The smallest span of the y axis (in the plot's unit): a flat series still gets readable ticks.
  minSpan?: number;
  /// Whether the plot applies to a session (default: yes).
  applies?: (hello: Hello) => boolean;
  names: string[];
  /// A row of values from one telemetry frame (or timing frame for the timing plot).
  fromTelemetry?: (t: Telemetry) => (number | null)[];
  fromTiming?: (t: Timing) => (number | null)[];
  /// Columns of the hello history that hold the same series (for the prefill), or null: found by
  /// the telemetry member they mirror (the scene's recording_columns), not named here.
  historyColumns?: (string | null)[];
  /// Series drawn on a second (right) axis.
  rightAxis?: number[];
  rightUnit?: string;
}

/// The plot specifications for one session's scene (pads, joints) from its hello.
export function plotSpecs(hello: Hello): PlotSpec[] {
  const scene = hello.scene;
  const evalNames = scene.evaluation_names;
  const pads = scene.pads.map((p) => p.name);
  const fingerJoints = scene.finger_joints;
  const arm: SceneJoint[] = armJoints(scene.robot.joints, fingerJoints);
  const mm = (x: number | null | undefined) => (typeof x === 'number' ? x * 1000 : null);
  return [
    {
      id: 'fig12',
      title: 'Fig. 12: ε_grasp and ε_contact',
      unit: '',
      yLabel: 'ε (1, log)',
      log: true,
      names: ['eps_grasp', 'eps_contact', 'eps_contact (true pose)'],
      fromTelemetry: (t) => [t.eps.grasp, t.eps.contact, t.eps.contact_true],
      historyColumns: ['/eps/grasp', '/eps/contact', '/eps/contact_true'].map((p) => recordingColumnOf(scene, p)),
    },
    {
      id: 'components',
      title: 'evaluation components',
      unit: '',
      yLabel: 'ε_i (1, log)',
      log: true,
      names: evalNames,
      fromTelemetry: (t) => evalNames.map((n) => t.eps[n] ?? null),
      historyColumns: evalNames.map((n) => recordingColumnOf(scene, `/eps/${n}`)),
    },
    {
      id: 'distances',
      title: 'contact distances l_k',
      unit: 'mm',
      yLabel: 'l_k (mm)',
      log: false,
      minSpan: 2,
      note:
        'l_k = n_k·(x_k − o_k): from each pad point x_k to the nearest point o_k of the estimated object surface; ' +
        '> 0 apart, 0 at contact. A touching pad of the default hand reads about 5 mm in a physical session: the ' +
        'fingertip meets the object where the pad senses it, about 5 mm from the pad point x_k. In a kinematic hold ' +
        'every pad sits on the surface, so all four lines lie at 0.',
      noteShort: '≈ 5 mm on a touching pad: the pad point x_k lies 5 mm from where the fingertip touches (hover the title)',
      names: pads,
      fromTelemetry: (t) => pads.map((_, k) => mm(t.contact_distance_m[k])),
      historyColumns: pads.map(() => null), // the history is in metres: converted in prefill
    },
    {
      id: 'fingers',
      title: 'finger joints θ',
      unit: 'rad',
      yLabel: 'θ (rad)',
      log: false,
      minSpan: 0.02,
      names: fingerJoints,
      fromTelemetry: (t) => fingerJoints.map((_, i) => t.theta_rad[i] ?? null),
      historyColumns: fingerJoints.map((j) => `q_${j}`),
    },
    {
      id: 'arm',
      title: 'arm joints',
      unit: 'rad',
      yLabel: 'q (rad)',
      log: false,
      minSpan: 0.02,
      // A kinematic session moves the hand alone: no arm joint angles.
      applies: (h) => h.session.physics !== 'none' && arm.length > 0,
      names: arm.map((j) => j.name),
      fromTelemetry: (t) => armJointValues(arm, t.links),
    },
    {
      id: 'timing',
      title: 'loop timing',
      unit: 'µs',
      yLabel: 'time (µs)',
      log: false,
      minSpan: 10,
      note: 'per 1 ms tick: the mean cost, the lateness of its start (p50, p99), and the missed ticks so far (right axis, ticks)',
      names: ['tick cost (mean)', 'lateness p50', 'lateness p99', 'missed ticks'],
      fromTiming: (t) => [t.loop.tick_cost_mean_s * 1e6, t.loop.lateness_p50_s * 1e6, t.loop.lateness_p99_s * 1e6, t.loop.missed_ticks],
      rightAxis: [3],
      rightUnit: 'ticks',
    },
  ];
}

interface LivePlot {
  spec: PlotSpec;
  buffer: RollingBuffer;
  plot: uPlot;
  dirty: boolean;
  el: HTMLElement;
  redraws: number;
}

export class Plots {
  private plots: LivePlot[] = [];
  paused = false;
  /// Redraws per plot since the page loaded (automation reads it: plots advance).
  redraws = 0;
  private resizeObserver: ResizeObserver;

  constructor(private container: HTMLElement) {
    this.resizeObserver = new ResizeObserver(() => this.resize());
    this.resizeObserver.observe(container);
  }

  build(hello: Hello): void {
    for (const p of this.plots) p.plot.destroy();
    this.container.innerHTML = '';
    this.plots = [];
    const specs = plotSpecs(hello).filter((spec) => !spec.applies || spec.applies(hello));
    for (const [i, spec] of specs.entries()) {
      const el = document.createElement('div');
      el.className = 'plot';
      el.dataset.plot = spec.id;
      this.container.appendChild(el);
      const buffer = new RollingBuffer(spec.names.length, CAPACITY, spec.log);
      // Every plot shares the time axis: its label "t (s)" under the last one only.
      const plot = new uPlot(plotOptions(spec, this.width(), i === specs.length - 1), [[], ...spec.names.map(() => [])] as uPlot.AlignedData, el);
      if (spec.note) {
        const title = el.querySelector('.u-title') as HTMLElement | null;
        if (title) title.title = spec.note;
        if (spec.noteShort) {
          const note = document.createElement('div');
          note.className = 'plot-note';
          note.textContent = spec.noteShort;
          note.title = spec.note;
          title?.after(note);
        }
      }
      this.plots.push({ spec, buffer, plot, dirty: false, el, redraws: 0 });
    }
    this.prefill(hello);
    this.resize();
  }

  /// The ids of the plots shown (automation).
  ids(): string[] {
    return this.plots.map((p) => p.spec.id);
  }

  /// Which series of a plot are shown (automation: the legend hides series).
  seriesShown(id: string): Record<string, boolean> {
    const p = this.plots.find((x) => x.spec.id === id);
    return p ? Object.fromEntries(p.spec.names.map((n, i) => [n, p.plot.series[i + 1].show !== false])) : {};
  }

  private width(): number {
    return Math.max(200, this.container.clientWidth - 8);
  }

  /// Empties every plot (a replay refills them through addTelemetry and addTiming).
  clear(): void {
    for (const p of this.plots) {
      p.buffer.clear();
      p.dirty = true;
    }
  }

  /// Fills the buffers from the hello's history (the last 10 s at 50 Hz), so that a tab that
  /// joins a running session shows the recent past at once.
  prefill(hello: Hello): void {
    const cols = hello.history.columns;
    const index = new Map(cols.map((c, i) => [c, i]));
    const tcol = index.get('t');
    if (tcol === undefined) return;
    const pads = hello.scene.pads.map((p) => p.name);
    for (const p of this.plots) {
      let columnOf: ((row: (number | null)[]) => (number | null)[]) | null = null;
      if (p.spec.id === 'distances') {
        const ix = pads.map((_, k) => index.get(recordingColumnOf(hello.scene, `/contact_distance_m/${k}`) ?? ''));
        columnOf = (row) => ix.map((i) => (i === undefined || row[i] === null ? null : (row[i] as number) * 1000));
      } else if (p.spec.historyColumns) {
        const ix = p.spec.historyColumns.map((c) => (c === null ? undefined : index.get(c)));
        if (ix.every((i) => i === undefined)) continue;
        columnOf = (row) => ix.map((i) => (i === undefined ? null : row[i]));
      }
      if (!columnOf) continue;
      for (const row of hello.history.rows) {
        const t = row[tcol];
        if (typeof t === 'number') p.buffer.push(t, columnOf(row));
      }
      p.dirty = true;
    }
  }

  addTelemetry(t: Telemetry): void {
    for (const p of this.plots)
      if (p.spec.fromTelemetry && p.buffer.push(t.t_s, p.spec.fromTelemetry(t))) p.dirty = true;
  }

  addTiming(t: Timing): void {
    for (const p of this.plots) if (p.spec.fromTiming && p.buffer.push(t.t_s, p.spec.fromTiming(t))) p.dirty = true;
  }

  setPaused(paused: boolean): void {
    this.paused = paused;
    for (const p of this.plots) {
      if (paused) p.buffer.freeze(WINDOW_S);
      else p.buffer.unfreeze();
      p.dirty = true;
    }
  }

  private next = 0;
  /// Redraws the plots that changed (called once per animation frame); at most `budget` of them
  /// per call, round robin (slow frames: each frame redraws a few plots, not all six).
  draw(budget = Infinity): void {
    const n = this.plots.length;
    const start = this.next;
    let drawn = 0;
    for (let k = 0; k < n && drawn < budget; ++k) {
      const p = this.plots[(start + k) % n];
      if (!p.dirty) continue;
      ++drawn;
      this.next = (start + k + 1) % n;
      p.dirty = false;
      if (this.paused && !p.buffer.isFrozen) continue;
      const data = p.buffer.data(WINDOW_S);
      p.plot.setData(data as uPlot.AlignedData, false);
      const xs = data[0];
      const end = xs.length ? xs[xs.length - 1] : 0;
      // A 10 s wide window; during the first 10 s of a session it starts at 0.
      const min = Math.max(0, end - WINDOW_S);
      p.plot.setScale('x', { min, max: min + WINDOW_S });
      // Without the cursor on the plot, the legend shows the newest values.
      if (xs.length && (p.plot.cursor.left ?? -1) < 0) p.plot.setLegend({ idx: xs.length - 1 });
      ++this.redraws;
      ++p.redraws;
    }
  }

  /// Redraws of each plot since it was built (automation: every plot is drawn).
  redrawCounts(): Record<string, number> {
    return Object.fromEntries(this.plots.map((p) => [p.spec.id, p.redraws]));
  }

  /// The time range shown (session time, s): what the CSV export of a paused plot covers.
  shownRange(): { from: number; to: number } | null {
    const p = this.plots[0];
    if (!p) return null;
    const xs = p.buffer.data(WINDOW_S)[0];
    return xs.length ? { from: xs[0], to: xs[xs.length - 1] } : null;
  }

  /// The newest time in each plot (automation: plots advance).
  lastTimes(): Record<string, number> {
    return Object.fromEntries(this.plots.map((p) => [p.spec.id, p.buffer.lastTime]));
  }

  /// The series as shown now, for automation: { plotId: { name: lastValue } }.
  latestValues(): Record<string, Record<string, number | null>> {
    const out: Record<string, Record<string, number | null>> = {};
    for (const p of this.plots) {
      const [, ...ys] = p.buffer.data(WINDOW_S);
      out[p.spec.id] = Object.fromEntries(p.spec.names.map((n, i) => [n, ys[i].length ? ys[i][ys[i].length - 1] : null]));
    }
    return out;
  }

  /// Shares the column's height between the plots (each at least MIN_PLOT_PX high).
  private resize(): void {
    const w = this.width();
    const n = Math.max(1, this.plots.length);
    const per = Math.floor(this.container.clientHeight / n);
    for (const p of this.plots) {
      // What the title, note and legend take besides the canvas.
      const extra = Math.max(0, p.el.offsetHeight - p.plot.height);
      const h = Math.max(MIN_PLOT_PX, per - extra - 6);
      if (h !== p.plot.height || w !== p.plot.width) p.plot.setSize({ width: w, height: h });
    }
  }
}

const MIN_PLOT_PX = 72;

const axisStyle = { stroke: '#aab', grid: { stroke: '#2c3138' }, ticks: { stroke: '#2c3138' }, labelFont: '11px system-ui, sans-serif', font: '10px system-ui, sans-serif' };

/// The uPlot options of one plot: axes with labels and units, legend entries that toggle series.
export function plotOptions(spec: PlotSpec, width: number, timeLabel = true): uPlot.Options {
  const right = new Set(spec.rightAxis ?? []);
  const fmt = (v: number | null | undefined) =>
    v === null || v === undefined ? '–' : spec.log ? v.toExponential(2) : Math.abs(v) >= 100 ? v.toFixed(0) : v.toFixed(3);
  return {
    title: spec.unit ? `${spec.title} (${spec.unit})` : spec.title,
    width,
    height: 120,
    pxAlign: 0,
    cursor: { drag: { x: false, y: false }, points: { size: 5 } },
    legend: { show: true, live: true },
    scales: {
      x: { time: false },
      y: spec.log ? { distr: 3, log: 10, range: logRangeWithFloor() } : spec.minSpan ? { range: rangeWithMinSpan(spec.minSpan) } : { auto: true },
      ...(right.size ? { r: { range: rangeWithMinSpan(2) } } : {}),
    },
    axes: [
      { ...axisStyle, ...(timeLabel ? { label: 'session time t (s)', labelSize: 14 } : { labelSize: 0 }), size: 26, space: 50, values: (_u, vals) => tickLabels(vals, false) },
      { ...axisStyle, label: spec.yLabel, labelSize: 16, size: 48, space: 24, values: (_u, vals) => tickLabels(vals, spec.log) },
      ...(right.size
        ? [{ ...axisStyle, scale: 'r', side: 1, grid: { show: false }, size: 40, label: spec.rightUnit ?? '', labelSize: 16, values: (_u: uPlot, vals: number[]) => tickLabels(vals, false) } as uPlot.Axis]
        : []),
    ],
    series: [
      { label: 't (s)', value: (_u, v) => (v === null || v === undefined ? '' : v.toFixed(3)) },
      ...spec.names.map(
        (name, i): uPlot.Series => ({
          label: name,
          stroke: palette[i % palette.length],
          width: 1.4,
          scale: right.has(i) ? 'r' : 'y',
          spanGaps: false,
          points: { show: false },
          value: (_u, v) => fmt(v),
        }),
      ),
    ],
  };
}
