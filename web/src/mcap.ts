// graspd's MCAP recordings (docs/recordings.md) as a replay source: read with the reference
// reader, @mcap/core (its streaming reader, so a live or cut file reads up to its last whole
// chunk), zstd chunks through fzstd (pure JavaScript: no wasm file for the bundle to serve).
// The scene channel gives the view its robot, object and pads; every state row becomes a
// telemetry frame (decimated to one per `frame_dt_s`), so the view and the plots draw it with
// the code that draws live frames. What a row does not hold is left out of its frame: the state
// channel has positions, not orientations, and no link poses, so the object, its estimate and the
// target are drawn at their recorded positions, unrotated, and the robot's links
// (other than its base) are not drawn.

import { McapStreamReader, type TypedMcapRecord } from '@mcap/core';
import { decompress } from 'fzstd';
import type { EventMessage, Hello, Num, Pose, Scene, Telemetry, Vec3 } from './protocol';
import type { ReplaySource } from './replay';

export interface McapRecording extends ReplaySource {
  readonly hello: Hello;
  /// State rows in the file (before decimation) and the frames kept.
  readonly rows: number;
}

const decompressHandlers = {
  zstd: (data: Uint8Array, size: bigint) => {
    // Without an output buffer: fzstd 0.1.1 is 7x slower given one (5.0 s against 0.67 s for a
    // 36 MB hold recording here; @foxglove/wasm-zstd: 0.57 s).
    const out = decompress(data);
    if (out.byteLength !== Number(size)) throw new Error(`zstd chunk: ${out.byteLength} bytes, ${size} expected`);
    return out;
  },
};

type Row = Record<string, number | null | undefined>;

/// Every message of the file by topic (its bytes), in file order; a cut file ends at its last
/// whole record. It gives the page back every `slice_ms` of work (a large file takes seconds:
/// the WebSocket and the frames go on meanwhile).
export async function readMcapMessages(bytes: Uint8Array, slice_ms = 30): Promise<{ topics: Map<string, Uint8Array[]>; metadata: Record<string, string> }> {
  const reader = new McapStreamReader({ decompressHandlers, validateCrcs: true });
  reader.append(bytes);
  const channels = new Map<number, string>();
  const topics = new Map<string, Uint8Array[]>();
  const metadata: Record<string, string> = {};
  let sliceStart = performance.now();
  for (;;) {
    if (performance.now() - sliceStart > slice_ms) {
      await new Promise((r) => setTimeout(r, 0));
      sliceStart = performance.now();
    }
    let r: TypedMcapRecord | undefined;
    try {
      r = reader.nextRecord();
    } catch (e) {
      if (!topics.size) throw e;
      break; // a damaged tail: what came before is kept
    }
    if (!r) break;
    if (r.type === 'Channel') channels.set(r.id, r.topic);
    else if (r.type === 'Metadata' && r.name === 'graspd') for (const [k, v] of r.metadata) metadata[k] = v;
    else if (r.type === 'Message') {
      const topic = channels.get(r.channelId);
      if (!topic) continue;
      let list = topics.get(topic);
      if (!list) topics.set(topic, (list = []));
      list.push(r.data);
    }
  }
  return { topics, metadata };
}

const text = new TextDecoder();
const parse = (b: Uint8Array): unknown => JSON.parse(text.decode(b));
/// The time of a state row from its first bytes (`{"t":1.234,...`: the first column), without
/// parsing the row; NaN when it does not start so.
export function rowTime(b: Uint8Array): number {
  const m = /^\{"t":(-?[0-9.eE+-]+)[,}]/.exec(text.decode(b.subarray(0, 40)));
  return m ? Number(m[1]) : NaN;
}

const identity = (): Pose => ({ p: [0, 0, 0], q: [1, 0, 0, 0] });

/// One telemetry frame from one state row of the recording (columns as in recording_schema.cpp).
export function frameFromRow(row: Row, scene: Scene, seq: number): Telemetry {
  const num = (k: string): Num => (typeof row[k] === 'number' && Number.isFinite(row[k]) ? (row[k] as number) : null);
  const xyz = (prefix: string): Vec3 => [num(prefix + 'x') ?? 0, num(prefix + 'y') ?? 0, num(prefix + 'z') ?? 0];
  const pads = scene.pads.map((p) => p.name);
  const eps: Telemetry['eps'] = { grasp: num('eps_grasp'), contact: num('eps_contact'), contact_true: num('eps_contact_true') };
  for (const n of scene.evaluation_names) eps[n] = num(n);
  const force = pads.map((p) => num('f_' + p));
  const t_s = num('t') ?? 0;
  return {
    op: 'telemetry',
    seq,
    t_s,
    tick: seq,
    wall_ns: 0,
    paused: false,
    time_scale: 1,
    eps,
    approach_active: num('approach') === 1,
    contact_distance_m: pads.map((p) => num('l_' + p)),
    contact_distance_true_m: pads.map((p) => num('ltrue_' + p)),
    theta_rad: scene.finger_joints.map((j) => num('q_' + j)),
    palm: { p: xyz('palm_meas_'), q: [1, 0, 0, 0] },
    object: { p: xyz('obj_'), q: [1, 0, 0, 0] },
    object_estimate: { p: xyz('est_'), q: [1, 0, 0, 0] },
    grasp_target: { p: xyz('target_'), q: [1, 0, 0, 0] },
    // No link poses in the state channel: the base at the origin, the others not drawn.
    links: scene.robot.links.map(identity),
    pads: { touching: force.map((f) => (f !== null && f > 0 ? 1 : 0)), force_N: force, provided: force.some((f) => f !== null) },
    drag: { active: false, target_world_m: [0, 0, 0], force_N: [0, 0, 0] },
    disturbance: { force_N: [0, 0, 0], count: 0 },
    safety: null,
  };
}

/// A graspd recording as a replay source; frames at most one per `frame_dt_s` of session time.
export async function recordingFromMcap(bytes: Uint8Array, label: string, frame_dt_s = 0.005, slice_ms = 30): Promise<McapRecording> {
  const { topics, metadata } = await readMcapMessages(bytes, slice_ms);
  const sceneBytes = topics.get('/graspd/scene')?.[0];
  const sceneMsg = (sceneBytes ? parse(sceneBytes) : undefined) as { scene?: Scene; scenario?: string; object?: string } | undefined;
  const scene = sceneMsg?.scene;
  if (!scene || !scene.robot) throw new Error(`${label}: no /graspd/scene message (not a graspd recording?)`);
  const rows = topics.get('/graspd/state') ?? [];
  if (!rows.length) throw new Error(`${label}: no /graspd/state message`);
  // Only the rows kept are parsed (one in five at 1 kHz): their time is read from their start.
  const telemetry: Telemetry[] = [];
  let next = -Infinity;
  let sliceStart = performance.now();
  for (let i = 0; i < rows.length; ++i) {
    if (performance.now() - sliceStart > slice_ms) {
      await new Promise((r) => setTimeout(r, 0));
      sliceStart = performance.now();
    }
    const t = rowTime(rows[i]);
    // Skipped: a row within frame_dt_s after the last kept (not the last row, not a reset's).
    if (t < next && t >= next - frame_dt_s && i !== rows.length - 1) continue;
    const f = frameFromRow(parse(rows[i]) as Row, scene, i);
    if (telemetry.length && f.t_s < telemetry[telemetry.length - 1].t_s) telemetry.length = 0; // a reset: the file's last run
    telemetry.push(f);
    next = f.t_s + frame_dt_s - 1e-9;
  }
  const first = telemetry[0]?.t_s ?? 0;
  const events = (topics.get('/graspd/events') ?? []).map((b) => parse(b) as EventMessage).filter((e) => typeof e.t_s === 'number' && e.t_s >= first);
  const physics = metadata.physics === 'none' ? 'none' : 'ode';
  const hello: Hello = {
    op: 'hello',
    protocol: 'graspd.v1',
    session: {
      id: metadata.session ?? label,
      scenario: sceneMsg?.scenario ?? metadata.scenario ?? '',
      object: sceneMsg?.object ?? metadata.object ?? scene.object,
      physics,
      t_s: telemetry.at(-1)?.t_s ?? 0,
      tick: rows.length,
      paused: true,
      time_scale: 1,
      clients: 0,
      age_s: 0,
      idle_s: 0,
    },
    role: 'watch',
    scene,
    params: [],
    topics: [],
    max_rate_hz: 0,
    max_message_bytes: 0,
    history: { columns: [], rows: [], every_ticks: 1, seconds: 0 },
    recent_events: [],
  };
  return { label, hello, telemetry, timing: [], events, rows: rows.length };
}

/// recordingFromMcap in a Web Worker (mcapworker.ts); on the page's thread, in slices, where
/// workers are not available.
export function readRecording(bytes: Uint8Array, label: string): Promise<McapRecording> {
  if (typeof Worker === 'undefined') return recordingFromMcap(bytes, label, 0.005, 100);
  return new Promise((resolve, reject) => {
    const worker = new Worker(new URL('./mcapworker.ts', import.meta.url), { type: 'module' });
    worker.onmessage = (ev: MessageEvent<{ ok: boolean; rec?: McapRecording; error?: string }>) => {
      worker.terminate();
      if (ev.data.ok && ev.data.rec) resolve(ev.data.rec);
      else reject(new Error(ev.data.error ?? 'the reader failed'));
    };
    worker.onerror = (ev) => {
      worker.terminate();
      reject(new Error(ev.message || 'the reader failed'));
    };
    worker.postMessage({ bytes, label }, [bytes.buffer]);
  });
}
