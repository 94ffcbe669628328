// The Foxglove WebSocket protocol (server/foxglove.*) with the reference client
// (@foxglove/ws-protocol) against a real graspd serve: serverInfo and advertise, the state at the
// rate asked, the scene as foxglove.SceneUpdate, time, unsubscribe, parameters and the token.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import WebSocket from 'ws';
import protocol from '@foxglove/ws-protocol';
import { http, sleep, startServer } from './helpers.mjs';

const { FoxgloveClient } = protocol;
const decode = (dv) => JSON.parse(new TextDecoder().decode(new Uint8Array(dv.buffer, dv.byteOffset, dv.byteLength)));

/// A connected client with what it received, by channel topic.
async function connect(url) {
  const ws = new WebSocket(url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]);
  const client = new FoxgloveClient({ ws });
  const got = { serverInfo: null, channels: new Map(), byTopic: new Map(), subs: new Map(), times: [], status: [], params: [] };
  client.on('serverInfo', (i) => { got.serverInfo = i; });
  client.on('advertise', (chs) => chs.forEach((c) => got.channels.set(c.topic, c)));
  client.on('status', (s) => got.status.push(s));
  client.on('time', (t) => got.times.push(t.timestamp));
  client.on('parameterValues', (p) => got.params.push(p));
  client.on('message', (m) => {
    const topic = got.subs.get(m.subscriptionId);
    if (!got.byTopic.has(topic)) got.byTopic.set(topic, []);
    got.byTopic.get(topic).push({ t: m.timestamp, data: decode(m.data) });
  });
  const deadline = Date.now() + 10000;
  while (got.channels.size < 5 && Date.now() < deadline) await sleep(20);
  assert.equal(got.channels.size, 5, 'five channels advertised');
  const subscribe = (topic) => {
    const id = client.subscribe(got.channels.get(topic).id);
    got.subs.set(id, topic);
    return id;
  };
  return { client, got, subscribe, ws };
}

/// The HTTP status of a refused Foxglove upgrade (-1: it was accepted or failed otherwise).
function refusal(url) {
  const ws = new WebSocket(url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]);
  return new Promise((r) => {
    ws.on('unexpected-response', (_, res) => r(res.statusCode));
    ws.on('open', () => { ws.close(); r(-1); });
    ws.on('error', () => r(-1));
  });
}

async function until(f, ms = 5000) {
  const deadline = Date.now() + ms;
  while (!f() && Date.now() < deadline) await sleep(20);
  return f();
}

test('Foxglove: advertise, the state at the rate asked, the scene, time and unsubscribe', async () => {
  const server = await startServer([]);
  try {
    const id = (await http('POST', `${server.api}/sessions`, { body: { scenario: 'lift', physics: 'ode' } })).json.id;
    const { client, got, subscribe } = await connect(`${server.ws}/sessions/${id}/ws?rate_hz=100`);
    assert.ok(got.serverInfo.capabilities.includes('parameters'));
    assert.ok(got.serverInfo.capabilities.includes('time'));
    for (const topic of ['/graspd/state', '/graspd/evaluation', '/joint_states', '/scene', '/graspd/events']) {
      const c = got.channels.get(topic);
      assert.equal(c.encoding, 'json');
      assert.equal(c.schemaEncoding, 'jsonschema');
      assert.equal(JSON.parse(c.schema).type, 'object');
    }
    assert.equal(got.channels.get('/scene').schemaName, 'foxglove.SceneUpdate');
    const stateSub = subscribe('/graspd/state');
    subscribe('/graspd/evaluation');
    subscribe('/scene');
    subscribe('/joint_states');
    await sleep(3000);

    const states = got.byTopic.get('/graspd/state') ?? [];
    assert.ok(states.length >= 150, `${states.length} states in 3 s at 100 Hz`);
    // 100 Hz of session time: every 10th tick, none missing (a fast client drops nothing).
    for (let i = 1; i < states.length; i++)
      assert.ok(Math.abs(states[i].data.t - states[i - 1].data.t - 0.01) < 1e-6, `state ${i}: ${states[i - 1].data.t} -> ${states[i].data.t}`);
    const span = Number(states.at(-1).t - states[0].t) * 1e-9;
    assert.ok(Math.abs(span - (states.at(-1).data.t - states[0].data.t)) < 1e-6, 'timestamps follow the session clock');
    assert.ok('eps_contact' in states[0].data && 'obj_z' in states[0].data, 'the recording columns');
    const evals = got.byTopic.get('/graspd/evaluation');
    assert.ok(Math.abs(evals.length - states.length) <= 5, 'the evaluation at the same rate (subscribed a tick apart)');
    assert.ok('eps_grasp' in evals[0].data);
    const joints = got.byTopic.get('/joint_states');
    assert.ok(joints.length > 20 && joints[0].data.name.length === joints[0].data.position.length);
    const scenes = got.byTopic.get('/scene') ?? [];
    assert.ok(scenes.length >= 10, `${scenes.length} scene updates in 3 s`);
    const entities = new Map(scenes.at(-1).data.entities.map((e) => [e.id, e]));
    for (const e of ['robot', 'pads', 'object', 'object_estimate', 'table']) assert.ok(entities.has(e), `entity ${e}`);
    assert.ok(entities.get('pads').arrows.length >= 2, 'a normal per pad');
    assert.ok(entities.get('robot').cubes.length + entities.get('robot').cylinders.length + entities.get('robot').spheres.length +
      entities.get('robot').models.length + entities.get('robot').triangles.length > 3, 'the robot links');
    assert.equal(entities.get('object').frame_id, 'world');
    assert.ok(got.times.length > 50, 'time messages');

    const evaluationsBefore = got.byTopic.get('/graspd/evaluation').length;  // a count (the array keeps growing)
    client.unsubscribe(stateSub);
    await sleep(300);
    const n = got.byTopic.get('/graspd/state').length;
    await sleep(500);
    assert.equal(got.byTopic.get('/graspd/state').length, n, 'no state after unsubscribe');
    assert.ok(got.byTopic.get('/graspd/evaluation').length > evaluationsBefore, 'the other subscriptions go on');
    client.close();

    // 1000 Hz: every tick.
    const full = await connect(`${server.ws}/sessions/${id}/ws?rate_hz=1000`);
    full.subscribe('/graspd/state');
    await sleep(1000);
    const all = full.got.byTopic.get('/graspd/state');
    assert.ok(all.length > 500, `${all.length} states in 1 s at 1 kHz`);
    for (let i = 1; i < all.length; i++) assert.ok(Math.abs(all[i].data.t - all[i - 1].data.t - 0.001) < 1e-6);
    full.client.close();
    assert.equal(await refusal(`${server.ws}/sessions/${id}/ws?rate_hz=5000`), 400, 'a rate outside [1, 1000] is refused');
  } finally {
    await server.stop();
  }
});

test('Foxglove: parameters map to graspd params; setting them needs the token', async () => {
  const server = await startServer(['--token', 'secret']);
  try {
    const id = (await http('POST', `${server.api}/sessions`, { body: { scenario: 'fig12' }, headers: { authorization: 'Bearer secret' } })).json.id;
    const watcher = await connect(`${server.ws}/sessions/${id}/ws`);
    watcher.client.getParameters(['planner.gamma_c'], 'get-1');
    assert.ok(await until(() => watcher.got.params.some((p) => p.id === 'get-1')));
    const before = watcher.got.params.find((p) => p.id === 'get-1').parameters;
    assert.deepEqual(before.map((p) => p.name), ['planner.gamma_c']);
    watcher.client.setParameters([{ name: 'planner.gamma_c', value: 7 }], 'set-0');
    assert.ok(await until(() => watcher.got.status.some((s) => s.level === 2 && /token/.test(s.message))), 'refused without the token');
    watcher.client.getParameters([], 'all');
    assert.ok(await until(() => watcher.got.params.some((p) => p.id === 'all')));
    assert.ok(watcher.got.params.find((p) => p.id === 'all').parameters.length > 20, 'every graspd parameter');
    watcher.client.subscribeParameterUpdates(['planner.gamma_c']);

    const control = await connect(`${server.ws}/sessions/${id}/ws?token=secret`);
    control.client.setParameters([{ name: 'planner.gamma_c', value: 7 }], 'set-1');
    assert.ok(await until(() => control.got.params.some((p) => p.id === 'set-1')));
    assert.equal(control.got.params.find((p) => p.id === 'set-1').parameters[0].value, 7);
    const inspected = (await http('GET', `${server.api}/sessions/${id}`)).json;
    assert.equal(inspected.params['planner.gamma_c'], 7);
    // The watcher subscribed to the parameter: it hears of the change.
    assert.ok(await until(() => watcher.got.params.some((p) => p.id === undefined && p.parameters.some((q) => q.name === 'planner.gamma_c' && q.value === 7))));
    control.client.setParameters([{ name: 'no.such.key', value: 1 }], 'set-2');
    assert.ok(await until(() => control.got.status.some((s) => s.level === 2 && /no\.such\.key/.test(s.message))));
    assert.equal(await refusal(`${server.ws}/sessions/${id}/ws?token=nope`), 401, 'a wrong token is refused');
    watcher.client.close();
    control.client.close();
  } finally {
    await server.stop();
  }
});
