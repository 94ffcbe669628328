// The graspd WebSocket protocol as the client sees it (api/asyncapi.yaml): the messages the
// server sends, checked and typed on arrival, and the commands the client sends, built and
// checked against the same limits the server enforces (engine/loop/commands.hpp), so that a bad
// value is refused in the page with a message instead of a round trip.

export type Vec3 = [number, number, number];
export type Quat = [number, number, number, number]; // w, x, y, z

export interface Pose {
  p: Vec3;
  q: Quat;
}

export interface Geometry {
  type: 'sphere' | 'box' | 'cylinder' | 'capsule' | 'ellipsoid' | 'mesh';
  radius_m?: number;
  half_length_m?: number;
  half_extents_m?: Vec3;
  radii_m?: Vec3;
  vertices_m?: Vec3[];
  triangles?: [number, number, number][];
  render_vertices_m?: Vec3[];
  render_triangles?: [number, number, number][];
}

export interface LinkVisual {
  geometry: Geometry;
  link_T_geometry: Pose;
  mesh_file?: string;
  mesh_scale?: Vec3;
  mesh_url?: string;
}

export interface SceneLink {
  name: string;
  parent_joint: number;
  visuals: LinkVisual[];
}

export interface SceneJoint {
  name: string;
  type: 'revolute' | 'prismatic' | 'fixed';
  parent_link: number;
  child_link: number;
  parent_T_joint: Pose;
  axis: Vec3;
  lower: number;
  upper: number;
  dof: number;
}

export interface SceneObject {
  name: string;
  shape: Geometry;
  mass_kg: number;
  color: string;
  in_session: boolean;
  mesh_url?: string;
}

export interface ScenePad {
  name: string;
  link: string;
  position_link_m: Vec3;
  normal_link: Vec3;
  radius_m: number;
  finger: number;
}

export interface Scene {
  frame: string;
  robot: { name: string; links: SceneLink[]; joints: SceneJoint[]; palm_link: string };
  objects: SceneObject[];
  object: string;
  table: { height_m: number; half_extents_m: Vec3; centre_xy_m: [number, number] };
  camera: { world_T_camera: Pose; fov_deg: number };
  pads: ScenePad[];
  finger_joints: string[];
  fingers: string[];
  evaluation_names: string[];
  /// The recording schema's columns (the CSV's and the history's), in order; `telemetry` is the
  /// JSON pointer of the same value in a telemetry frame, where it has one.
  recording_columns?: RecordingColumn[];
}

export interface RecordingColumn {
  name: string;
  unit: string;
  description: string;
  telemetry?: string;
}

/// The recording column that holds the telemetry value at `pointer` (e.g. '/eps/grasp'), or null.
export function recordingColumnOf(scene: Scene, pointer: string): string | null {
  return scene.recording_columns?.find((c) => c.telemetry === pointer)?.name ?? null;
}

export interface ParamSpec {
  key: string;
  value?: number;
  default?: number;
  unit: string;
  min: number | null;
  max: number | null;
  help: string;
}

export interface SessionSummary {
  id: string;
  scenario: string;
  object: string;
  physics: 'ode' | 'none';
  t_s: number;
  tick: number;
  paused: boolean;
  time_scale: number;
  clients: number;
  age_s: number;
  idle_s: number;
}

export interface EventMessage {
  op?: 'event';
  seq: number;
  t_s: number;
  type: string;
  values: (number | null)[];
}

export interface Hello {
  op: 'hello';
  protocol: string;
  session: SessionSummary;
  role: 'control' | 'watch';
  scene: Scene;
  params: ParamSpec[];
  topics: string[];
  max_rate_hz: number;
  max_message_bytes: number;
  history: { columns: string[]; rows: (number | null)[][]; every_ticks: number; seconds: number };
  recent_events: EventMessage[];
}

export type Num = number | null;

export interface Telemetry {
  op: 'telemetry';
  seq: number;
  t_s: number;
  tick: number;
  wall_ns: number;
  paused: boolean;
  time_scale: number;
  eps: Record<string, Num> & { grasp: Num; contact: Num; contact_true: Num };
  approach_active: boolean;
  contact_distance_m: Num[];
  contact_distance_true_m: Num[];
  theta_rad: Num[];
  palm: Pose;
  object: Pose;
  object_estimate: Pose;
  grasp_target: Pose;
  links: Pose[];
  pads: { touching: number[]; force_N: Num[]; provided: boolean };
  drag: { active: boolean; target_world_m: Vec3; force_N: Vec3 };
  disturbance: { force_N: Vec3; count: number };
  /// The driver's safety layer (physical sessions); null without a driver.
  safety?: { state: string; fault: string; hardware: boolean; trips: number } | null;
}

export interface Timing {
  op: 'timing';
  t_s: number;
  stages_last_s: Record<string, Num>;
  loop: {
    ticks: number;
    missed_ticks: number;
    max_consecutive_missed: number;
    lateness_p50_s: number;
    lateness_p99_s: number;
    lateness_max_s: number;
    tick_cost_mean_s: number;
  };
  events_dropped: number;
}

export interface Ack {
  op: 'ack';
  command: string;
  id?: string | number;
}
export interface ErrorMessage {
  op: 'error';
  error: { code: string; message: string };
  id?: string | number;
}
export interface Status {
  op: 'status';
  telemetry_sent: number;
  telemetry_dropped: number;
}
export interface Subscribed {
  op: 'subscribed' | 'unsubscribed';
  topics: string[];
  rate_hz?: number;
  id?: string | number;
}
export interface Pong {
  op: 'pong';
  id?: string | number;
}

export type ServerMessage =
  | Hello
  | Telemetry
  | Timing
  | (EventMessage & { op: 'event' })
  | Ack
  | ErrorMessage
  | Status
  | Subscribed
  | Pong;

export type Parsed = { ok: true; message: ServerMessage } | { ok: false; reason: string };

const isObject = (v: unknown): v is Record<string, unknown> => typeof v === 'object' && v !== null && !Array.isArray(v);
const isPose = (v: unknown): v is Pose =>
  isObject(v) && Array.isArray(v.p) && v.p.length === 3 && Array.isArray(v.q) && v.q.length === 4;

/// Required fields of each server message (what the client reads); anything else is refused
/// with a reason naming the problem.
const required: Record<string, string[]> = {
  hello: ['session', 'role', 'scene', 'params', 'history'],
  telemetry: ['seq', 't_s', 'eps', 'links', 'object', 'object_estimate', 'palm', 'pads', 'drag', 'disturbance'],
  timing: ['t_s', 'loop', 'stages_last_s'],
  event: ['seq', 't_s', 'type', 'values'],
  ack: ['command'],
  error: ['error'],
  status: ['telemetry_sent', 'telemetry_dropped'],
  subscribed: ['topics'],
  unsubscribed: ['topics'],
  pong: [],
};

/// Parses one text frame. Never throws: a frame that is not JSON, not an object, of an unknown
/// op or without a field the client needs comes back as {ok: false, reason}.
export function parseServerMessage(text: string): Parsed {
  let m: unknown;
  try {
    m = JSON.parse(text);
  } catch {
    return { ok: false, reason: 'not valid JSON' };
  }
  if (!isObject(m)) return { ok: false, reason: 'not a JSON object' };
  const op = m.op;
  if (typeof op !== 'string') return { ok: false, reason: 'no op' };
  const fields = required[op];
  if (!fields) return { ok: false, reason: `unknown op '${op}'` };
  for (const f of fields) if (!(f in m)) return { ok: false, reason: `${op}: missing field '${f}'` };
  if (op === 'telemetry') {
    if (typeof m.t_s !== 'number') return { ok: false, reason: 'telemetry: t_s is not a number' };
    if (!isPose(m.object) || !isPose(m.object_estimate) || !isPose(m.palm))
      return { ok: false, reason: 'telemetry: a pose is malformed' };
    if (!Array.isArray(m.links) || !m.links.every(isPose)) return { ok: false, reason: 'telemetry: links malformed' };
  }
  if (op === 'hello') {
    const scene = m.scene;
    if (!isObject(scene) || !isObject(scene.robot) || !Array.isArray(scene.objects))
      return { ok: false, reason: 'hello: scene malformed' };
  }
  if (op === 'error') {
    const e = m.error;
    if (!isObject(e) || typeof e.code !== 'string' || typeof e.message !== 'string')
      return { ok: false, reason: 'error: malformed error object' };
  }
  return { ok: true, message: m as unknown as ServerMessage };
}

// --- commands -------------------------------------------------------------------------------

/// The limits of engine/loop/commands.hpp.
export const limits = {
  maxImpulse_Ns: 5.0,
  maxForce_N: 50.0,
  maxDisturbDuration_s: 10.0,
  maxWorkspace_m: 5.0,
  minTimeScale: 0.01,
  maxTimeScale: 1.0,
  maxStepsPerCommand: 60000,
  maxParamAssignments: 16,
} as const;

export type Command = { op: string; [field: string]: unknown };

export class CommandError extends Error {}

const norm = (v: Vec3) => Math.hypot(v[0], v[1], v[2]);
function checkVec(name: string, v: Vec3, maxNorm?: number): Vec3 {
  if (!Array.isArray(v) || v.length !== 3 || !v.every((x) => typeof x === 'number' && Number.isFinite(x)))
    throw new CommandError(`${name}: must be 3 finite numbers`);
  if (maxNorm !== undefined && norm(v) > maxNorm) throw new CommandError(`${name}: |${name}| must be at most ${maxNorm}`);
  return [v[0], v[1], v[2]];
}
const checkPoint = (name: string, v: Vec3) => {
  const out = checkVec(name, v);
  if (out.some((x) => Math.abs(x) > limits.maxWorkspace_m))
    throw new CommandError(`${name}: every coordinate within ${limits.maxWorkspace_m} m of the origin`);
  return out;
};

export const commands = {
  pause: (): Command => ({ op: 'pause' }),
  estop: (): Command => ({ op: 'estop' }),
  recover: (): Command => ({ op: 'recover' }),
  resume: (): Command => ({ op: 'resume' }),
  step: (n = 1): Command => {
    if (!Number.isInteger(n) || n < 1 || n > limits.maxStepsPerCommand)
      throw new CommandError(`n: an integer in [1, ${limits.maxStepsPerCommand}]`);
    return { op: 'step', n };
  },
  reset: (scenario?: string): Command => (scenario ? { op: 'reset', scenario } : { op: 'reset' }),
  timeScale: (scale: number): Command => {
    if (!Number.isFinite(scale) || scale < limits.minTimeScale || scale > limits.maxTimeScale)
      throw new CommandError(`scale: in [${limits.minTimeScale}, ${limits.maxTimeScale}]`);
    return { op: 'time_scale', scale };
  },
  dragStart: (point: Vec3, target: Vec3, object?: string): Command => {
    const c: Command = { op: 'drag_start', point_world_m: checkPoint('point_world_m', point), target_world_m: checkPoint('target_world_m', target) };
    if (object) c.object = object;
    return c;
  },
  dragMove: (target: Vec3): Command => ({ op: 'drag_move', target_world_m: checkPoint('target_world_m', target) }),
  dragEnd: (): Command => ({ op: 'drag_end' }),
  impulse: (vector_Ns: Vec3, point: Vec3, object?: string): Command => {
    const c: Command = {
      op: 'disturb',
      kind: 'impulse',
      vector: checkVec('vector', vector_Ns, limits.maxImpulse_Ns),
      point_world_m: checkPoint('point_world_m', point),
    };
    if (object) c.object = object;
    return c;
  },
  force: (vector_N: Vec3, point: Vec3, duration_s: number, object?: string): Command => {
    if (!Number.isFinite(duration_s) || duration_s <= 0 || duration_s > limits.maxDisturbDuration_s)
      throw new CommandError(`duration_s: in (0, ${limits.maxDisturbDuration_s}]`);
    const c: Command = {
      op: 'disturb',
      kind: 'force',
      vector: checkVec('vector', vector_N, limits.maxForce_N),
      point_world_m: checkPoint('point_world_m', point),
      duration_s,
    };
    if (object) c.object = object;
    return c;
  },
  moveObject: (position: Vec3, rpy?: Vec3, object?: string): Command => {
    const c: Command = { op: 'move_object', position_m: checkPoint('position_m', position) };
    if (rpy) c.rpy_rad = checkVec('rpy_rad', rpy);
    if (object) c.object = object;
    return c;
  },
  /// set_params commands for `values` checked against `specs`; split into commands of at most 16 keys.
  setParams: (values: Record<string, number>, specs: ParamSpec[]): Command[] => {
    const byKey = new Map(specs.map((s) => [s.key, s]));
    const entries = Object.entries(values);
    if (entries.length === 0) throw new CommandError('params: nothing to set');
    for (const [k, v] of entries) {
      const s = byKey.get(k);
      if (!s) throw new CommandError(`params.${k}: unknown parameter`);
      if (typeof v !== 'number' || !Number.isFinite(v)) throw new CommandError(`params.${k}: must be a finite number`);
      if (s.min !== null && v < s.min) throw new CommandError(`params.${k}: at least ${s.min}`);
      if (s.max !== null && v > s.max) throw new CommandError(`params.${k}: at most ${s.max}`);
    }
    const out: Command[] = [];
    for (let i = 0; i < entries.length; i += limits.maxParamAssignments)
      out.push({ op: 'set_params', params: Object.fromEntries(entries.slice(i, i + limits.maxParamAssignments)) });
    return out;
  },
};

// --- session id, URLs -----------------------------------------------------------------------

const sessionIdPattern = /^([A-Za-z0-9-]{1,63}-)?s[0-9]{1,12}$/;  // serve --instance NAME: NAME-s3

/// The session id named by the page's query (`?session=s3`), or null when absent or malformed.
export function sessionIdFromSearch(search: string): string | null {
  const id = new URLSearchParams(search).get('session');
  return id !== null && sessionIdPattern.test(id) ? id : null;
}

/// The page's query with `session` set to `id` (other parameters kept).
export function searchWithSession(search: string, id: string): string {
  const q = new URLSearchParams(search);
  q.set('session', id);
  return '?' + q.toString();
}

/// The WebSocket URL of a session for a page at `origin` (http: -> ws:, https: -> wss:).
export function wsUrl(origin: string, sessionId: string): string {
  const u = new URL(`/api/v1/sessions/${sessionId}/ws`, origin);
  u.protocol = u.protocol === 'https:' ? 'wss:' : 'ws:';
  return u.toString();
}

/// Subprotocols a browser offers: graspd.v1, and the token when there is one.
export function subprotocols(token: string | null): string[] {
  return token ? ['graspd.v1', `graspd.token.${token}`] : ['graspd.v1'];
}

// --- replies --------------------------------------------------------------------------------

export interface Pending {
  command: Command;
  sent_ms: number;
  resolve: (a: Ack) => void;
  reject: (e: Error) => void;
}

/// Matches acks and errors to the commands that asked for them (by id); rejects what is left
/// when the connection drops or a reply takes too long.
export class RequestTracker {
  private next = 1;
  private pending = new Map<number, Pending>();
  constructor(private timeout_ms = 5000) {}

  /// Gives `command` an id and returns the promise of its reply.
  track(command: Command, now_ms: number): { message: Command; reply: Promise<Ack> } {
    const id = this.next++;
    const message = { ...command, id };
    const reply = new Promise<Ack>((resolve, reject) => this.pending.set(id, { command: message, sent_ms: now_ms, resolve, reject }));
    return { message, reply };
  }

  /// Handles a reply; true when it answered a tracked command.
  handle(m: ServerMessage): boolean {
    if (m.op !== 'ack' && m.op !== 'error') return false;
    if (typeof m.id !== 'number') return false;
    const p = this.pending.get(m.id);
    if (!p) return false;
    this.pending.delete(m.id);
    if (m.op === 'ack') p.resolve(m);
    else p.reject(new CommandError(`${p.command.op}: ${m.error.code}: ${m.error.message}`));
    return true;
  }

  /// Rejects the commands whose reply is overdue at `now_ms`.
  expire(now_ms: number): number {
    let n = 0;
    for (const [id, p] of this.pending)
      if (now_ms - p.sent_ms > this.timeout_ms) {
        this.pending.delete(id);
        p.reject(new CommandError(`${p.command.op}: no reply within ${this.timeout_ms} ms`));
        ++n;
      }
    return n;
  }

  /// Rejects every pending command (the connection dropped).
  failAll(reason: string): void {
    for (const p of this.pending.values()) p.reject(new CommandError(`${p.command.op}: ${reason}`));
    this.pending.clear();
  }

  get size(): number {
    return this.pending.size;
  }
}

/// Events worth a message line for the user, with a readable text.
export function describeEvent(e: EventMessage, pads: ScenePad[] = []): string {
  const v = e.values.map((x) => (x === null ? NaN : x));
  const f3 = (a: number[]) => a.map((x) => x.toFixed(3)).join(', ');
  const mag = (a: number[]) => Math.hypot(a[0] ?? 0, a[1] ?? 0, a[2] ?? 0).toFixed(2);
  switch (e.type) {
    case 'impulse':
      return `impulse ${mag(v)} N s at (${f3(v.slice(3, 6))}) m`;
    case 'force_started':
      return `force ${mag(v)} N at (${f3(v.slice(3, 6))}) m`;
    case 'object_jump':
      return `object jumped by (${f3(v.slice(0, 3))}) m`;
    case 'belief_shift':
      return `estimate shifted by (${f3(v.slice(0, 3))}) m`;
    case 'object_moved':
      return `object moved to (${f3(v.slice(0, 3))}) m`;
    case 'drag_started':
      return `drag started, target (${f3(v.slice(0, 3))}) m`;
    case 'drag_ended':
      return `drag ended, last force ${mag(v)} N`;
    case 'touch':
    case 'release':
      return `${e.type} ${pads[v[0]]?.name ?? `pad ${v[0]}`}`;
    case 'push_applied':
      return `scenario push ${mag(v)} N s`;
    case 'object_lost':
      return 'object lost: it is neither in the hand nor on the table (reset brings it back)';
    case 'grasp_refused': {
      // values: object width, hand span max, span min, object height (m), weight, hold capacity (N)
      const cm = (m: number) => `${(m * 100).toFixed(1)} cm`;
      return (
        `grasp refused: the object is ${cm(v[0])} wide and ${cm(v[3])} tall, weighs ${v[4].toFixed(2)} N; ` +
        `this hand spans ${cm(v[2])} to ${cm(v[1])} and holds ${v[5].toFixed(2)} N`
      );
    }
    default:
      return e.type.replace(/_/g, ' ');
  }
}
