// The safety layer through the API: e-stop and recovery over WebSocket and REST on a simulated
// physical session, and a real hardware driver (the udp plugin against graspd-fake-robot) on
// which pause, step, time scaling, moving the object and drag are refused.
import { test, after } from 'node:test';
import assert from 'node:assert/strict';
import { spawn } from 'node:child_process';
import { mkdtempSync, writeFileSync } from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { startServer, http, connect, sleep, validate, rest, wsSchema, sceneConfig } from './helpers.mjs';

const fakeRobot = process.env.GRASPD_FAKE_ROBOT;
const pluginDir = process.env.GRASPD_PLUGIN_DIR_FOR_TESTS;
const cleanups = [];
after(async () => { for (const c of cleanups.reverse()) await c(); });

async function telemetryWhere(c, pred, what, timeoutMs = 5000) {
  return c.wait((m) => m.op === 'telemetry' && pred(m), timeoutMs, what);
}

test('e-stop and recovery on a simulated physical session, over WebSocket and REST', async () => {
  const server = await startServer();
  cleanups.push(() => server.stop());
  const created = await http('POST', `${server.api}/sessions`, { body: { physics: 'ode' } });
  assert.equal(created.status, 201, created.text);
  validate(rest('SessionCreated'), created.json);
  assert.equal(created.json.hardware, false);
  const id = created.json.id;
  const c = await connect(`${server.ws}/sessions/${id}/ws`);
  await c.request({ op: 'subscribe', id: 1, topics: ['telemetry', 'events'], rate_hz: 60 });
  const active = await telemetryWhere(c, (m) => m.t_s > 0.2 && m.safety?.state === 'ACTIVE', 'ACTIVE telemetry');
  validate(wsSchema('Telemetry'), active);
  assert.equal(active.safety.hardware, false);

  // E-stop over the WebSocket: FAULT (estop), the arm holds still.
  const ack = await c.request({ op: 'estop', id: 2 });
  assert.equal(ack.op, 'ack');
  const fault = await telemetryWhere(c, (m) => m.safety?.state === 'FAULT', 'FAULT telemetry');
  validate(wsSchema('Telemetry'), fault);
  assert.equal(fault.safety.fault, 'estop');
  assert.ok(fault.safety.trips >= 1);
  await c.wait((m) => m.op === 'event' && m.type === 'estop', 3000, 'estop event');
  const stateEvent = await c.wait((m) => m.op === 'event' && m.type === 'safety_state' && m.values[0] === 3, 3000, 'safety_state FAULT event');
  assert.equal(stateEvent.values[1], 1);  // SafetyFault::EStop
  // The fault latches: still FAULT a second later, until a recover (the hold itself is checked
  // by tests/engine/safety and tests/driver against the robot's commands).
  await sleep(1000);
  const b = c.of('telemetry').at(-1);
  assert.equal(b.safety.state, 'FAULT');
  assert.equal(b.safety.fault, 'estop');

  // Recover over REST: INACTIVE, then ACTIVE again.
  const r = await http('POST', `${server.api}/sessions/${id}/commands`, { body: { op: 'recover', id: 'r1' } });
  assert.equal(r.status, 202, r.text);
  const again = await telemetryWhere(c, (m) => m.t_s > b.t_s && m.safety?.state === 'ACTIVE', 'ACTIVE after recover');
  assert.equal(again.safety.fault, 'none');
  await c.wait((m) => m.op === 'event' && m.type === 'safety_state' && m.values[0] === 1, 3000, 'INACTIVE event');
  // E-stop over REST too.
  const e = await http('POST', `${server.api}/sessions/${id}/commands`, { body: { op: 'estop' } });
  assert.equal(e.status, 202, e.text);
  await telemetryWhere(c, (m) => m.safety?.state === 'FAULT' && m.t_s > again.t_s, 'FAULT after REST estop');
  await c.close();

  // Without physics there is no driver: e-stop is refused with a clear error.
  const plain = await http('POST', `${server.api}/sessions`, { body: { physics: 'none' } });
  const refused = await http('POST', `${server.api}/sessions/${plain.json.id}/commands`, { body: { op: 'estop' } });
  assert.equal(refused.status, 409, refused.text);
  validate(rest('Error'), refused.json);
  assert.equal(refused.json.error.code, 'refused');
  assert.match(refused.json.error.message, /needs a physical session/);
});

test('a hardware driver (udp to graspd-fake-robot): commands that exist only in simulation are refused', { skip: !fakeRobot && 'GRASPD_FAKE_ROBOT not set' }, async () => {
  const port = 47700 + (process.pid % 200);
  const robot = spawn(fakeRobot, ['--port', String(port), '--config', sceneConfig],
                      { stdio: ['ignore', 'pipe', 'pipe'] });
  cleanups.push(async () => { robot.kill('SIGTERM'); });
  await sleep(400);
  const dir = mkdtempSync(path.join(os.tmpdir(), 'graspd-driver-'));
  const config = path.join(dir, 'udp.json');
  writeFileSync(config, JSON.stringify({ port, safety: { count_missed_deadlines: false } }));
  const server = await startServer(['--driver', 'udp', '--driver-config', config, '--plugin-dir', pluginDir]);
  cleanups.push(() => server.stop());
  const created = await http('POST', `${server.api}/sessions`, { body: { physics: 'ode' } });
  assert.equal(created.status, 201, created.text);
  assert.equal(created.json.hardware, true);
  const id = created.json.id;
  // One robot, one session.
  const second = await http('POST', `${server.api}/sessions`, { body: { physics: 'ode' } });
  assert.equal(second.status, 503, second.text);
  assert.match(second.json.error.message, /in use by session/);

  const c = await connect(`${server.ws}/sessions/${id}/ws`);
  await c.request({ op: 'subscribe', id: 1, topics: ['telemetry', 'events'], rate_hz: 30 });
  const t = await telemetryWhere(c, (m) => m.safety?.state === 'ACTIVE', 'ACTIVE on the robot');
  validate(wsSchema('Telemetry'), t);
  assert.equal(t.safety.hardware, true);
  for (const [op, extra] of [['pause', {}], ['step', { n: 1 }], ['time_scale', { scale: 0.5 }],
                             ['move_object', { position_m: [0.5, 0, 0.8] }],
                             ['drag_start', { point_world_m: [0.5, 0, 0.75] }],
                             ['disturb', { kind: 'impulse', vector: [0, 0, 0.1], point_world_m: [0.5, 0, 0.75] }]]) {
    const reply = await c.request({ op, id: `x-${op}`, ...extra });
    assert.equal(reply.op, 'error', JSON.stringify(reply));
    assert.equal(reply.error?.code ?? reply.code, 'refused', JSON.stringify(reply));
    const viaRest = await http('POST', `${server.api}/sessions/${id}/commands`, { body: { op, ...extra } });
    assert.equal(viaRest.status, 409, viaRest.text);
    assert.match(viaRest.json.error.message, new RegExp(`${op} is refused on a hardware driver`));
  }
  // E-stop and recovery on the robot.
  await c.request({ op: 'estop', id: 'e' });
  const fault = await telemetryWhere(c, (m) => m.safety?.state === 'FAULT', 'FAULT on the robot');
  assert.equal(fault.safety.fault, 'estop');
  await c.request({ op: 'recover', id: 'r' });
  await telemetryWhere(c, (m) => m.t_s > fault.t_s && m.safety?.state === 'ACTIVE', 'ACTIVE after recover on the robot');
  await c.close();
});
