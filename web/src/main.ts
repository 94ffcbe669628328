// The graspd browser client: opens (or joins, by the session id in the URL) a live session,
// draws it, plots it, and sends what the user does. The parts, by concern:
//   rest.ts         the REST client (sessions, scenarios, the CSV export)
//   session.ts      the session's life cycle and what each server message changes
//   keys.ts         the key bindings (and the help overlay's list: help.ts)
//   interaction.ts  the buttons' disturbances, the e-stop, Ctrl+drag and Shift+click
//   frameloop.ts    the animation frame: drag target, 3D view, plots, header
//   replay.ts       the live window and the replay cursor (timeline.ts draws it, replaydriver.ts
//                   moves the view and the plots with it, mcap.ts reads recordings)
//   hud.ts          the header, the HUD and the grouped messages
//   automation.ts   window.graspd for tests and scripts
//   layout.ts       the dock, the view and the resizable plot column
// This file wires them together.

import './style.css';
import { App } from './app';
import { installAutomation } from './automation';
import { Connection } from './connection';
import { startFrameLoop } from './frameloop';
import { HelpOverlay } from './help';
import { Hud } from './hud';
import { Interaction } from './interaction';
import { installKeys } from './keys';
import { installSplitter, setDockCollapsed } from './layout';
import { Panel } from './panel';
import { Plots } from './plots';
import { commands, subprotocols, wsUrl } from './protocol';
import { pageToken, Rest } from './rest';
import { type CameraPreset, SceneView } from './scene';
import { SessionLife } from './session';
import { Timeline } from './timeline';
import { readRecording } from './mcap';

const $ = <T extends HTMLElement>(id: string) => document.getElementById(id) as T;

const query = new URLSearchParams(location.search);
const token = pageToken(location.search, window.localStorage ?? null);
const hud = new Hud();
const view = new SceneView($('view'));
const plots = new Plots($('plots'));
// The panel's actions reach the session through `life`, made just below.
let life: SessionLife;
const panel = new Panel($('panel-host'), {
  setParam: (key, value) => life.setParam(key, value),
  reset: (scenario) => app.send(commands.reset(scenario)).then(() => app.message(`reset to scenario ${scenario}`)),
  newSession: (opts) => void life.switchTo(opts),
  overlay: (name, on) => view.setOverlay(name, on),
  collapsed: (closed) => setDockCollapsed(closed),
});
const app = new App(new Rest(token), query, view, plots, panel, hud);
life = new SessionLife(app);
app.conn = new Connection(
  {
    url: () => wsUrl(location.origin, app.sessionId ?? 's0'),
    protocols: subprotocols(token),
    createSocket: (url, protocols) => new WebSocket(url, protocols) as any,
    telemetry_hz: 60,
    timing_hz: 10,
  },
  {
    state: (s, detail) => hud.showState(s, detail),
    hello: (h) => life.onHello(h),
    message: (m) => life.onMessage(m),
    invalid: (reason) => app.message(`unreadable message from the server: ${reason}`, 'error'),
    closed: (code, reason, attempt) => void life.onClosed(code, reason, attempt),
  },
);

// --- what the user does ----------------------------------------------------------------------
const interaction = new Interaction(app);
const help = new HelpOverlay(document.body);
const replay = app.replay;
/// Replays an MCAP recording (from disk or the server) in the view and the plots; L goes live.
async function openRecording(name: string, bytes: () => Promise<Uint8Array>): Promise<void> {
  try {
    app.message(`reading ${name}...`);
    const t0 = performance.now();
    const data = await bytes();
    const t1 = performance.now();
    const rec = await readRecording(data, name);
    replay.open(rec);
    const s = (ms: number) => (ms / 1000).toFixed(1);
    app.message(`replaying ${name}: ${rec.rows} states, ${rec.events.length} events (fetched in ${s(t1 - t0)} s, read in ${s(performance.now() - t1)} s; L or End: live again)`);
  } catch (e) {
    app.message(`cannot replay ${name}: ${(e as Error).message}`, 'error');
  }
}
const timeline = new Timeline($('timeline'), replay, {
  openFile: (f) => void openRecording(f.name, async () => new Uint8Array(await f.arrayBuffer())),
  listRecordings: () => app.rest.recordingNames(),
  openRecording: (name) => void openRecording(name, () => app.rest.recording(name)),
});

/// Space, → and Shift+→ drive the replay while it is shown, the session otherwise.
const replaying = () => !replay.isLive;
function replayPlay(): void {
  if (replay.isLive) replay.seek(replay.time - 5);
  replay.togglePlay();
}

function togglePlots(): void {
  plots.setPaused(!plots.paused);
  $('btn-plots').textContent = plots.paused ? 'resume plots' : 'pause plots';
}

/// The recording of the plotted window (10 s, or what a paused plot shows) as CSV, at 1 kHz,
/// from the REST export (GET /sessions/{id}/telemetry?format=csv&from=&to=).
async function exportCsv(): Promise<void> {
  const id = app.sessionId;
  if (!id) return;
  const range = plots.shownRange();
  try {
    const blob = await app.rest.telemetryCsv(id, range);
    const a = document.createElement('a');
    a.href = URL.createObjectURL(blob);
    a.download = `graspd-${id}${range ? `-${range.from.toFixed(1)}-${range.to.toFixed(1)}s` : ''}.csv`;
    document.body.appendChild(a);
    a.click();
    a.remove();
    setTimeout(() => URL.revokeObjectURL(a.href), 10000);
    app.message(`exported ${(blob.size / 1024).toFixed(0)} KiB of 1 kHz telemetry as ${a.download}`);
  } catch (e) {
    app.message((e as Error).message, 'error');
  }
}

const cameraSelect = $('camera') as HTMLSelectElement;
function camera(p: CameraPreset | 'follow'): void {
  if (p === 'follow') view.follow = !view.follow;
  else view.setCameraPreset(p);
  cameraSelect.value = view.follow ? 'follow' : (view.preset ?? 'default');
}
cameraSelect.onchange = () => {
  const v = cameraSelect.value as CameraPreset | 'follow';
  if (v === 'follow') view.follow = true;
  else {
    view.follow = false;
    view.setCameraPreset(v);
  }
  cameraSelect.blur();
};

$('btn-pause').onclick = () => interaction.togglePause();
$('btn-estop').onclick = () => interaction.emergencyStop();
$('btn-recover').onclick = () => app.fire(commands.recover());
$('btn-step').onclick = () => app.fire(commands.step(1));
$('btn-step10').onclick = () => app.fire(commands.step(10));
$('btn-reset').onclick = () => app.fire(commands.reset());
$('btn-push').onclick = () => interaction.push();
$('btn-random').onclick = () => interaction.randomDisturbance();
$('btn-move').onclick = () => interaction.moveObject();
$('btn-plots').onclick = togglePlots;
$('btn-csv').onclick = () => void exportCsv();
$('btn-help').onclick = () => help.toggle();
($('speed') as HTMLSelectElement).onchange = (ev) => app.fire(() => commands.timeScale(Number((ev.target as HTMLSelectElement).value)));

installKeys({
  pause: () => (replaying() ? replay.togglePlay() : interaction.togglePause()),
  step: () => (replaying() ? replay.stepFrames(1) : app.fire(commands.step(1))),
  step100: () => (replaying() ? replay.stepSeconds(1) : app.fire(commands.step(100))),
  reset: () => app.fire(commands.reset()),
  estop: () => {
    help.close();
    interaction.emergencyStop();
  },
  push: () => interaction.push(),
  random: () => interaction.randomDisturbance(),
  'camera-front': () => camera('front'),
  'camera-side': () => camera('side'),
  'camera-top': () => camera('top'),
  'camera-default': () => camera('default'),
  'camera-follow': () => camera('follow'),
  help: () => help.toggle(),
  'replay-back': () => replay.stepFrames(-1),
  'replay-back-1s': () => replay.stepSeconds(-1),
  'replay-play': replayPlay,
  'event-prev': () => {
    if (!replay.jumpToEvent(-1)) app.message('replay: no earlier touch, push or fault in the window');
  },
  'event-next': () => {
    if (!replay.jumpToEvent(1)) app.message('replay: no later touch, push or fault');
  },
  live: () => replay.goLive(),
});
interaction.installPointer($('view'));
installSplitter($('splitter'), $('plot-column'));

// --- start -----------------------------------------------------------------------------------
hud.showState('connecting', 'starting');
const frameCost = startFrameLoop(app, interaction, timeline);
installAutomation(app, frameCost, help);
void life.start();
