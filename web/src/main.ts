// The graspd browser client: opens (or joins, by the session id in the URL) a live session,
// draws it, plots it, and sends what the user does. See web/README section in the top README.

import './style.css';
import * as THREE from 'three';
import { Connection, type ConnectionState } from './connection';
import { Panel } from './panel';
import { Plots } from './plots';
import {
  type Command,
  commands,
  describeEvent,
  type EventMessage,
  type Hello,
  searchWithSession,
  type ServerMessage,
  sessionIdFromSearch,
  subprotocols,
  type Telemetry,
  type Timing,
  type Vec3,
  wsUrl,
} from './protocol';
import { SceneView } from './scene';

const $ = <T extends HTMLElement>(id: string) => document.getElementById(id) as T;

// --- page state ------------------------------------------------------------------------------
const query = new URLSearchParams(location.search);
const token = query.get('token') ?? localStorage.getItem('graspd.token');
let sessionId: string | null = sessionIdFromSearch(location.search);
let hello: Hello | null = null;
let lastTelemetry: Telemetry | null = null;
let lastTiming: Timing | null = null;
let appliedSeq = -1;
let frames = 0;
let dragging = false;
let pendingDragTarget: Vec3 | null = null;
let dragPlanePoint: THREE.Vector3 | null = null;
const messages: { t: number; kind: string; text: string }[] = [];

// --- messages --------------------------------------------------------------------------------
function message(text: string, kind: 'info' | 'event' | 'error' = 'info'): void {
  messages.push({ t: Date.now(), kind, text });
  if (messages.length > 200) messages.shift();
  const list = $('messages');
  const li = document.createElement('li');
  li.className = kind;
  li.textContent = text;
  list.prepend(li);
  while (list.children.length > 8) list.lastElementChild?.remove();
  setTimeout(() => li.classList.add('old'), 10000);
}

// --- REST ------------------------------------------------------------------------------------
function authHeaders(): Record<string, string> {
  return token ? { Authorization: `Bearer ${token}` } : {};
}

async function restJson(method: string, path: string, body?: unknown): Promise<any> {
  const res = await fetch(path, {
    method,
    headers: { ...authHeaders(), ...(body === undefined ? {} : { 'content-type': 'application/json' }) },
    body: body === undefined ? undefined : JSON.stringify(body),
  });
  const text = await res.text();
  let json: any = undefined;
  try {
    json = JSON.parse(text);
  } catch {
    /* not JSON */
  }
  if (!res.ok) {
    const e = json?.error;
    throw new Error(e ? `${method} ${path}: ${res.status} ${e.code}: ${e.message}` : `${method} ${path}: HTTP ${res.status}`);
  }
  return json;
}

/// A new session from the page's query (physics, scenario, object); the physical world by default.
async function createSession(opts: { physics?: string; scenario?: string; object?: string; profile?: string } = {}): Promise<string> {
  const body: Record<string, string> = { physics: opts.physics ?? query.get('physics') ?? 'ode' };
  const scenario = opts.scenario ?? query.get('scenario') ?? (body.physics === 'ode' ? 'lift' : 'fig12');
  if (scenario) body.scenario = scenario;
  const object = opts.object ?? query.get('object');
  if (object) body.object = object;
  if (opts.profile && opts.profile !== 'graspd') body.profile = opts.profile;
  const s = await restJson('POST', '/api/v1/sessions', body);
  return s.id as string;
}

/// The session of the URL if it still exists, or a new one; the URL then names it.
async function resolveSession(): Promise<string> {
  if (sessionId) {
    const res = await fetch(`/api/v1/sessions/${sessionId}`);
    if (res.ok) return sessionId;
    message(`session ${sessionId} does not exist (any more): starting a new one`, 'error');
  }
  const id = await createSession();
  history.replaceState(null, '', location.pathname + searchWithSession(location.search, id));
  return id;
}

// --- the views -------------------------------------------------------------------------------
const view = new SceneView($('view'));
const plots = new Plots($('plots'));
const panel = new Panel($('panel-host'), {
  setParam: (key, value) => {
    if (!hello) return;
    try {
      for (const c of commands.setParams({ [key]: value }, hello.params))
        send(c).then(() => refreshParams(), () => refreshParams());
    } catch (e) {
      message((e as Error).message, 'error');
      refreshParams();
    }
  },
  reset: (scenario) => send(commands.reset(scenario)).then(() => message(`reset to scenario ${scenario}`)),
  newSession: (opts) => switchSession(opts),
  overlay: (name, on) => view.setOverlay(name, on),
});

async function switchSession(opts: { object: string; physics: string; scenario: string; profile?: string }): Promise<void> {
  try {
    const id = await createSession(opts);
    sessionId = id;
    history.pushState(null, '', location.pathname + searchWithSession(location.search, id));
    message(`new session ${id}: ${opts.object}, physics ${opts.physics}, scenario ${opts.scenario}`);
    conn.reconnectNow();
  } catch (e) {
    message((e as Error).message, 'error');
  }
}

async function refreshParams(): Promise<void> {
  if (!sessionId) return;
  try {
    const detail = await restJson('GET', `/api/v1/sessions/${sessionId}`);
    panel.applyServerValues(detail.params);
    panel.session.scenario = detail.scenario;
    serverParams = detail.params;
  } catch (e) {
    message(`parameters: ${(e as Error).message}`, 'error');
  }
}
let serverParams: Record<string, number> = {};

// --- the connection --------------------------------------------------------------------------
const conn = new Connection(
  {
    url: () => wsUrl(location.origin, sessionId ?? 's0'),
    protocols: subprotocols(token),
    createSocket: (url, protocols) => new WebSocket(url, protocols) as any,
    telemetry_hz: 60,
    timing_hz: 10,
  },
  {
    state: (s, detail) => showState(s, detail),
    hello: (h) => onHello(h),
    message: (m) => onMessage(m),
    invalid: (reason) => message(`unreadable message from the server: ${reason}`, 'error'),
    closed: (code, reason, attempt) => onClosed(code, reason, attempt),
  },
);

function showState(s: ConnectionState, detail: string): void {
  const el = $('conn');
  el.className = `conn ${s}`;
  el.textContent = s === 'open' ? 'connected' : s;
  el.title = detail;
  $('conn-detail').textContent = detail;
}

async function onClosed(code: number, reason: string, attempt: number): Promise<void> {
  if (attempt === 1 && hello) message(`connection lost (${code}${reason ? ': ' + reason : ''}); reconnecting`, 'error');
  // A session that no longer exists (deleted, expired, server restarted): start a new one.
  if (!sessionId || (attempt < 2 && !/deleted/.test(reason))) return;
  try {
    const res = await fetch(`/api/v1/sessions/${sessionId}`);
    if (res.status === 404) {
      message(`session ${sessionId} is gone: starting a new one`, 'error');
      sessionId = await createSession({ physics: hello?.session.physics, scenario: hello?.session.scenario, object: hello?.session.object });
      history.replaceState(null, '', location.pathname + searchWithSession(location.search, sessionId));
      conn.reconnectNow();
    }
  } catch {
    /* the server is down: the connection keeps retrying */
  }
}

function onHello(h: Hello): void {
  const first = !hello;
  const sameSession = hello?.session.id === h.session.id;
  hello = h;
  sessionId = h.session.id;
  $('session').textContent = h.session.id;
  ($('session') as HTMLAnchorElement).href = location.pathname + searchWithSession(location.search, h.session.id);
  $('role').textContent = h.role === 'control' ? '' : 'watch only (no token)';
  $('scenario').textContent = `${h.session.scenario} · ${h.session.object} · physics ${h.session.physics}`;
  view.build(h);
  plots.build(h);
  if (plots.paused) plots.setPaused(true);
  const specs = h.params;
  serverParams = Object.fromEntries(specs.map((s) => [s.key, s.value ?? NaN]));
  panel.build(specs, scenarioNames.length ? scenarioNames : [h.session.scenario], h.scene.objects.map((o) => o.name), {
    scenario: h.session.scenario,
    object: h.session.object,
    physics: h.session.physics,
  });
  for (const name of Object.keys(panel.overlays)) view.setOverlay(name as any, panel.overlays[name]);
  appliedSeq = -1;
  if (first) message(`joined session ${h.session.id} (${h.session.scenario}, ${h.session.object}, physics ${h.session.physics}); open this URL in another tab to watch it too`);
  else if (!sameSession) message(`now on session ${h.session.id}`);
  else message('reconnected');
  for (const e of h.recent_events.slice(-3)) message(`${e.t_s.toFixed(2)} s: ${describeEvent(e, h.scene.pads)}`, 'event');
}

const quietEvents = new Set(['touch', 'release', 'drag_started', 'drag_ended']);
function onMessage(m: ServerMessage): void {
  switch (m.op) {
    case 'telemetry':
      lastTelemetry = m;
      plots.addTelemetry(m);
      break;
    case 'timing':
      lastTiming = m;
      plots.addTiming(m);
      break;
    case 'event':
      onEvent(m);
      break;
    case 'error':
      // Replies to tracked commands are shown where they are awaited; the rest here.
      if (typeof m.id !== 'number') message(`server: ${m.error.code}: ${m.error.message}`, 'error');
      break;
    default:
      break;
  }
}

function onEvent(e: EventMessage): void {
  const v = e.values.map((x) => x ?? 0);
  if (e.type === 'impulse') view.showImpulse([v[0], v[1], v[2]], [v[3], v[4], v[5]], performance.now());
  if (e.type === 'push_applied' && lastTelemetry) view.showImpulse([v[0], v[1], v[2]], lastTelemetry.object.p as Vec3, performance.now());
  if (e.type === 'params_changed') refreshParams();
  if (!quietEvents.has(e.type)) message(`${e.t_s.toFixed(2)} s: ${describeEvent(e, hello?.scene.pads)}`, 'event');
}

/// Sends a command; a refusal shows as a message.
function send(c: Command): Promise<unknown> {
  return conn.send(c).catch((e: Error) => {
    message(e.message, 'error');
    throw e;
  });
}
const fire = (c: Command | (() => Command)) => {
  try {
    send(typeof c === 'function' ? c() : c).catch(() => {});
  } catch (e) {
    message((e as Error).message, 'error');
  }
};

// --- buttons and keys ------------------------------------------------------------------------
function togglePause(): void {
  fire(lastTelemetry?.paused ? commands.resume() : commands.pause());
}
function objectPoint(): Vec3 | null {
  return lastTelemetry ? (lastTelemetry.object.p.map((x) => x ?? 0) as Vec3) : null;
}
function push(): void {
  const p = objectPoint();
  if (!p) return;
  fire(() => commands.impulse([0, panel.interaction.push_Ns, 0], p, hello?.session.object));
}
function randomDisturbance(): void {
  const p = objectPoint();
  if (!p) return;
  const phi = Math.random() * 2 * Math.PI, z = Math.random() * 0.6 - 0.2;
  const r = Math.sqrt(1 - z * z), m = panel.interaction.random_Ns;
  fire(() => commands.impulse([m * r * Math.cos(phi), m * r * Math.sin(phi), m * z], p, hello?.session.object));
}
function moveObject(): void {
  const p = objectPoint();
  if (!p) return;
  const i = panel.interaction;
  fire(() => commands.moveObject([p[0] + i.move_dx_m, p[1] + i.move_dy_m, p[2] + i.move_dz_m], undefined, hello?.session.object));
}
function togglePlots(): void {
  plots.setPaused(!plots.paused);
  $('btn-plots').textContent = plots.paused ? 'resume plots' : 'pause plots';
}
/// The recording of the plotted window (10 s, or what a paused plot shows) as CSV, at 1 kHz,
/// from the REST export (GET /sessions/{id}/telemetry?format=csv&from=&to=).
async function exportCsv(): Promise<void> {
  if (!sessionId) return;
  const range = plots.shownRange();
  const q = range ? `&from=${range.from}&to=${range.to}` : '';
  try {
    const res = await fetch(`/api/v1/sessions/${sessionId}/telemetry?format=csv${q}`);
    if (!res.ok) throw new Error(`CSV export: HTTP ${res.status}`);
    const blob = await res.blob();
    const a = document.createElement('a');
    a.href = URL.createObjectURL(blob);
    a.download = `graspd-${sessionId}${range ? `-${range.from.toFixed(1)}-${range.to.toFixed(1)}s` : ''}.csv`;
    document.body.appendChild(a);
    a.click();
    a.remove();
    setTimeout(() => URL.revokeObjectURL(a.href), 10000);
    message(`exported ${(blob.size / 1024).toFixed(0)} KiB of 1 kHz telemetry as ${a.download}`);
  } catch (e) {
    message((e as Error).message, 'error');
  }
}

/// Esc: the emergency stop. A session with a driver (physical) gets `estop`: its safety layer
/// holds the robot and goes to FAULT until `recover`. A kinematic session has no driver: Esc
/// ends any drag and pauses it.
function emergencyStop(): void {
  if (dragging) endDrag();
  if (lastTelemetry?.safety) {
    fire(commands.estop());
    message('Esc: emergency stop sent (the safety layer holds the robot; "recover" resumes)', 'error');
  } else {
    fire(commands.pause());
    message('Esc: paused (this session has no driver, so no emergency stop)', 'error');
  }
}

$('btn-pause').onclick = togglePause;
$('btn-estop').onclick = emergencyStop;
$('btn-recover').onclick = () => fire(commands.recover());
$('btn-step').onclick = () => fire(commands.step(1));
$('btn-step10').onclick = () => fire(commands.step(10));
$('btn-reset').onclick = () => fire(commands.reset());
$('btn-push').onclick = push;
$('btn-random').onclick = randomDisturbance;
$('btn-move').onclick = moveObject;
$('btn-plots').onclick = togglePlots;
$('btn-csv').onclick = () => void exportCsv();
($('speed') as HTMLSelectElement).onchange = (ev) => fire(() => commands.timeScale(Number((ev.target as HTMLSelectElement).value)));

document.addEventListener('keydown', (ev) => {
  const t = ev.target as HTMLElement;
  if (t && (t.tagName === 'INPUT' || t.tagName === 'SELECT' || t.tagName === 'TEXTAREA' || t.isContentEditable)) return;
  if (ev.key === ' ') togglePause();
  else if (ev.key === 'ArrowRight') fire(commands.step(ev.shiftKey ? 100 : 1));
  else if (ev.key === 'Backspace') fire(commands.reset());
  else if (ev.key === 'Escape') emergencyStop();
  else return;
  ev.preventDefault();
});

// --- mouse: Ctrl+drag pulls the object with the drag spring, Shift+click applies an impulse ---
const viewEl = $('view');
viewEl.addEventListener(
  'pointerdown',
  (ev) => {
    if (!(ev.ctrlKey || ev.metaKey || ev.shiftKey) || ev.button !== 0 || !hello) return;
    const hit = view.pick(ev.clientX, ev.clientY);
    if (!hit) return; // not on the object: the orbit camera pans as usual
    ev.stopPropagation();
    ev.preventDefault();
    if (ev.shiftKey && !(ev.ctrlKey || ev.metaKey)) {
      const dir = view.rayAt(ev.clientX, ev.clientY).ray.direction.clone().normalize().multiplyScalar(panel.interaction.impulse_Ns);
      fire(() => commands.impulse([dir.x, dir.y, dir.z], hit.point, hit.object));
      return;
    }
    dragging = true;
    dragPlanePoint = new THREE.Vector3(...hit.point);
    view.setDragGrab(hit.point);
    view.controls.enabled = false;
    viewEl.setPointerCapture(ev.pointerId);
    fire(() => commands.dragStart(hit.point, hit.point, hit.object));
  },
  { capture: true },
);
viewEl.addEventListener('pointermove', (ev) => {
  if (!dragging || !dragPlanePoint) return;
  const p = view.pointOnViewPlane(ev.clientX, ev.clientY, dragPlanePoint);
  if (p) pendingDragTarget = [p.x, p.y, p.z];
});
function endDrag(): void {
  if (!dragging) return;
  dragging = false;
  pendingDragTarget = null;
  view.controls.enabled = true;
  fire(commands.dragEnd());
  setTimeout(() => view.setDragGrab(null), 300);
}
viewEl.addEventListener('pointerup', endDrag);
viewEl.addEventListener('pointercancel', endDrag);

// --- the frame loop --------------------------------------------------------------------------
let lastHeader = 0;
let lastFrame_ms = 0;
let frameInterval_ms = 16;
/// Smoothed cost of one frame's plot redraws and 3D render (ms), for automation and the report.
const frameCost = { plots_ms: 0, view_ms: 0 };
function frame(now: number): void {
  ++frames;
  if (lastFrame_ms) frameInterval_ms = 0.8 * frameInterval_ms + 0.2 * (now - lastFrame_ms);
  lastFrame_ms = now;
  view.adaptResolution(frameInterval_ms, now);
  if (pendingDragTarget && dragging) {
    try {
      conn.sendNoReply(commands.dragMove(pendingDragTarget));
    } catch (e) {
      message((e as Error).message, 'error');
    }
    pendingDragTarget = null;
  }
  if (lastTelemetry && lastTelemetry.seq !== appliedSeq) {
    appliedSeq = lastTelemetry.seq;
    view.update(lastTelemetry, now);
  }
  const t0 = performance.now();
  // Slow frames (software GL on a busy machine): two plots per frame, round robin.
  plots.draw(frameInterval_ms > 50 ? 2 : Infinity);
  const t1 = performance.now();
  view.render();
  const t2 = performance.now();
  frameCost.plots_ms = 0.9 * frameCost.plots_ms + 0.1 * (t1 - t0);
  frameCost.view_ms = 0.9 * frameCost.view_ms + 0.1 * (t2 - t1);
  if (now - lastHeader > 100 && lastTelemetry) {
    lastHeader = now;
    const t = lastTelemetry;
    $('time').textContent = `t = ${t.t_s.toFixed(2)} s`;
    $('btn-pause').textContent = t.paused ? 'resume' : 'pause';
    $('state').textContent = t.paused ? 'paused' : t.time_scale < 1 ? `×${t.time_scale}` : 'running';
    const sel = $('speed') as HTMLSelectElement;
    if (document.activeElement !== sel) sel.value = String(t.time_scale);
    const safety = $('safety');
    safety.textContent = t.safety ? `safety ${t.safety.state}${t.safety.state === 'FAULT' ? ` (${t.safety.fault})` : ''}` : '';
    safety.className = t.safety?.state === 'FAULT' ? 'warn' : '';
    ($('btn-recover') as HTMLButtonElement).disabled = t.safety?.state !== 'FAULT';
    const eps = t.eps;
    $('eps').textContent = `ε_grasp ${fmt(eps.grasp)} · ε_contact ${fmt(eps.contact)}`;
    if (lastTiming) {
      const l = lastTiming.loop;
      $('loop').textContent = `loop ${(l.tick_cost_mean_s * 1e6).toFixed(0)} µs/tick · missed ${l.missed_ticks} of ${l.ticks}`;
    }
  }
  requestAnimationFrame(frame);
}
const fmt = (x: number | null) => (x === null ? '–' : x.toExponential(2));

// --- automation ------------------------------------------------------------------------------
/// For tests and scripts: the session, the connection, the latest frames, where things are drawn.
const automation = {
  get sessionId() {
    return sessionId;
  },
  get connected() {
    return conn.connected;
  },
  get lastTelemetry() {
    return lastTelemetry;
  },
  get lastTiming() {
    return lastTiming;
  },
  get hello() {
    return hello;
  },
  get frames() {
    return frames;
  },
  get reconnects() {
    return conn.reconnects;
  },
  get params() {
    return { ...panel.values };
  },
  get serverParams() {
    return { ...serverParams };
  },
  messages,
  frameCost,
  get glRenderer() {
    return view.glRenderer;
  },
  /// The 3D view's resolution relative to CSS pixels (lowered on slow software GL).
  get resolutionScale() {
    return view.resolutionScale;
  },
  /// The page pixel position of the session's object (by its name) or of a robot link.
  screenPositionOf: (name: string) => view.screenPositionOf(name),
  send: (c: Command) => conn.send(c),
  plots: {
    lastTimes: () => plots.lastTimes(),
    redrawCounts: () => plots.redrawCounts(),
    latestValues: () => plots.latestValues(),
    get redraws() {
      return plots.redraws;
    },
    get paused() {
      return plots.paused;
    },
  },
  /// RGBA of the 3D view at page points, from a fresh render (for pixel checks).
  pixelsAt(points: { x: number; y: number }[]): number[][] {
    view.render();
    const c = view.renderer.domElement;
    const rect = c.getBoundingClientRect();
    const tmp = document.createElement('canvas');
    tmp.width = c.width;
    tmp.height = c.height;
    const ctx = tmp.getContext('2d')!;
    ctx.drawImage(c, 0, 0);
    const sx = c.width / rect.width, sy = c.height / rect.height;
    return points.map((p) => Array.from(ctx.getImageData(Math.round((p.x - rect.left) * sx), Math.round((p.y - rect.top) * sy), 1, 1).data));
  },
  overlays: (name: string, on: boolean) => view.setOverlay(name as any, on),
  /// Puts the camera at `position` looking at `target` (world frame, metres), e.g. for close-ups.
  setCamera(position: [number, number, number], target: [number, number, number]) {
    view.camera.position.set(...position);
    view.controls.target.set(...target);
    view.controls.update();
    view.render();
  },
};
(window as any).graspd = automation;

// --- start -----------------------------------------------------------------------------------
let scenarioNames: string[] = [];
showState('connecting', 'starting');
(async () => {
  try {
    const s = await restJson('GET', '/api/v1/scenarios');
    scenarioNames = s.scenarios.map((x: { name: string }) => x.name);
  } catch (e) {
    message((e as Error).message, 'error');
  }
  for (let attempt = 0; ; ++attempt) {
    try {
      sessionId = await resolveSession();
      break;
    } catch (e) {
      if (attempt === 0) message(`cannot open a session: ${(e as Error).message}; retrying`, 'error');
      showState('reconnecting', (e as Error).message);
      await new Promise((r) => setTimeout(r, Math.min(5000, 500 * 2 ** attempt)));
    }
  }
  conn.start();
})();
window.addEventListener('popstate', () => {
  const id = sessionIdFromSearch(location.search);
  if (id && id !== sessionId) {
    sessionId = id;
    conn.reconnectNow();
  }
});
requestAnimationFrame(frame);
