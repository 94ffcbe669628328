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
    const out = decompress(data, new Uint8Array(Number(size)));
    if (out.byteLength !== Number(size)) throw new Error(`zstd chunk: ${out.byteLength} bytes, ${size} expected`);
    return out;
  },
};

type Row = Record<string, number | null | undefined>;

/// Every message of the file by topic (JSON), in file order; a cut file ends at its last whole record.
export function readMcapMessages(bytes: Uint8Array): { topics: Map<string, unknown[]>; metadata: Record<string, string> } {
  const reader = new McapStreamReader({ decompressHandlers, validateCrcs: true });
  reader.append(bytes);
  const channels = new Map<number, string>();
  const topics = new Map<string, unknown[]>();
  const metadata: Record<string, string> = {};
  const text = new TextDecoder();
  for (;;) {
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
      list.push(JSON.parse(text.decode(r.data)));
    }
  }
  return { topics, metadata };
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
export function recordingFromMcap(bytes: Uint8Array, label: string, frame_dt_s = 0.005): McapRecording {
  const { topics, metadata } = readMcapMessages(bytes);
  const sceneMsg = topics.get('/graspd/scene')?.[0] as { scene?: Scene; scenario?: string; object?: string } | undefined;
  const scene = sceneMsg?.scene;
  if (!scene || !scene.robot) throw new Error(`${label}: no /graspd/scene message (not a graspd recording?)`);
  const rows = (topics.get('/graspd/state') ?? []) as Row[];
  if (!rows.length) throw new Error(`${label}: no /graspd/state message`);
  const telemetry: Telemetry[] = [];
  let next = -Infinity;
  rows.forEach((row, i) => {
    const t = typeof row.t === 'number' ? row.t : NaN;
    if (!(t >= next) && i !== rows.length - 1) return;
    const f = frameFromRow(row, scene, i);
    if (telemetry.length && f.t_s < telemetry[telemetry.length - 1].t_s) telemetry.length = 0; // a reset: the file's last run
    telemetry.push(f);
    next = t + frame_dt_s - 1e-9;
  });
  const first = telemetry[0]?.t_s ?? 0;
  const events = ((topics.get('/graspd/events') ?? []) as EventMessage[]).filter((e) => typeof e.t_s === 'number' && e.t_s >= first);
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
