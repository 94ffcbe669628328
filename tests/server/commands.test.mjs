// Commands against a real `graspd serve`: one rule on REST and the WebSocket (the same refusal,
// code and message, for the same bad command), the schema generated from the command structs
// equal to api/asyncapi.yaml's Command, and the scenario's physics as the default of POST /sessions.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import path from 'node:path';
import YAML from 'yaml';
import { startServer, http, connect, validate, rest, wsSchema, sourceDir } from './helpers.mjs';

let server, id, client;

before(async () => {
  server = await startServer();
  id = (await http('POST', `${server.api}/sessions`, { body: { scenario: 'fig12' } })).json.id;
  client = await connect(`${server.ws}/sessions/${id}/ws`);
});
after(async () => {
  await client.close();
  await server.stop();
});

// Each: a command the schema refuses, and the code both transports must answer.
const badCommands = [
  ['a field the schema does not have', { op: 'resume', speed: 2 }, 'unknown_field', /speed/],
  ['a field of another op', { op: 'pause', scale: 0.5 }, 'unknown_field', /scale/],
  ['an id of the wrong type', { op: 'resume', id: { x: 1 } }, 'bad_request', /id/],
  ['a fractional id', { op: 'resume', id: 1.5 }, 'bad_request', /id/],
  ['a wrong type', { op: 'time_scale', scale: 'slow' }, 'bad_request', /scale/],
  ['out of range', { op: 'step', n: 0 }, 'out_of_range', /n: 0 is outside \[1, 60000\]/],
  ['a huge number', { op: 'move_object', position_m: [1e308, 0, 0] }, 'out_of_range', /position_m/],
  ['an unknown parameter', { op: 'set_params', params: { 'planner.warp': 1 } }, 'unknown_param', /params\.planner\.warp/],
  ['a parameter out of range', { op: 'set_params', params: { 'planner.gamma_c': -1 } }, 'out_of_range', /params\.planner\.gamma_c/],
  ['a force without duration', { op: 'disturb', kind: 'force', vector: [1, 0, 0], point_world_m: [0.5, 0, 0.8] }, 'bad_request', /duration_s/],
  ['a scenario that needs physics', { op: 'reset', scenario: 'lift' }, 'conflict', /lift.*physics ode/],
  ['e-stop without a driver', { op: 'estop' }, 'refused', /physical session/],
];

for (const [name, command, code, names] of badCommands) {
  test(`one rule on REST and WebSocket: ${name} -> ${code}`, async () => {
    const r = await http('POST', `${server.api}/sessions/${id}/commands`, { body: command });
    assert.equal(r.status, code === 'refused' ? 409 : 400, r.text);
    validate(rest('Error'), r.json);
    assert.equal(r.json.error.code, code, r.text);
    assert.match(r.json.error.message, names);

    const start = client.messages.length;
    client.send('id' in command ? command : { ...command, id: `ws: ${name}` });
    const m = await client.wait((x) => x.op === 'error' && client.messages.indexOf(x) >= start, 3000, 'error');
    validate(wsSchema('ErrorMessage'), m);
    assert.deepEqual(m.error, r.json.error, 'the same code and message on both');
  });
}

test('a good command is acknowledged the same on both, with its id', async () => {
  const r = await http('POST', `${server.api}/sessions/${id}/commands`, { body: { op: 'resume', id: 42 } });
  assert.equal(r.status, 202);
  validate(rest('Ack'), r.json);
  const w = await client.request({ op: 'resume', id: 43 });
  assert.deepEqual([w.op, w.command, w.id], ['ack', 'resume', 43]);
  assert.deepEqual(r.json, { op: 'ack', command: 'resume', id: 42 });
});

test('a parameter change is read back from the session at once', async () => {
  const r = await http('POST', `${server.api}/sessions/${id}/commands`, { body: { op: 'set_params', params: { 'planner.gamma_c': 27 } } });
  assert.equal(r.status, 202, r.text);
  const inspected = await http('GET', `${server.api}/sessions/${id}`);
  assert.equal(inspected.json.params['planner.gamma_c'], 27);
  validate(rest('SessionDetail'), inspected.json);
});

// --- the schema ---------------------------------------------------------------------------------
const asyncapi = YAML.parse(readFileSync(path.join(sourceDir, 'api/asyncapi.yaml'), 'utf8'));
const schemas = asyncapi.components.schemas;

/// A property as the parts both sides state: type, ranges, enum, lengths ($refs resolved).
function norm(prop) {
  let p = prop;
  if (p.$ref) {
    const ref = schemas[p.$ref.replace('#/components/schemas/', '')];
    assert.ok(ref, `no schema ${p.$ref}`);
    p = { ...ref, ...p };
    delete p.$ref;
  }
  const out = {};
  for (const k of ['type', 'const', 'enum', 'minimum', 'maximum', 'exclusiveMinimum', 'minItems', 'maxItems', 'maxLength',
    'maxProperties', 'x-max-norm'])
    if (p[k] !== undefined) out[k] = p[k];
  if (p.items) out.items = norm(p.items);
  if (p.additionalProperties !== undefined) out.additionalProperties = typeof p.additionalProperties === 'object' ? norm(p.additionalProperties) : p.additionalProperties;
  return out;
}

/// op -> {required, properties} of a list of command schemas (an entry may cover several ops).
function byOp(list) {
  const out = {};
  for (const s of list) {
    const ops = s.properties.op.const !== undefined ? [s.properties.op.const] : s.properties.op.enum;
    const properties = {};
    for (const [k, v] of Object.entries(s.properties)) if (k !== 'op') properties[k] = norm(v);
    for (const op of ops) out[op] = { additionalProperties: s.additionalProperties, required: [...s.required].sort(), properties };
  }
  return out;
}

test('the schema made from the command structs is asyncapi.yaml\'s Command, op by op and field by field', async () => {
  const r = await http('GET', `${server.api}/schema/commands`);
  assert.equal(r.status, 200);
  const generated = byOp(r.json.commands);
  const documented = byOp(schemas.Command.oneOf);
  assert.deepEqual(Object.keys(documented).sort(), Object.keys(generated).sort(), 'the same ops');
  for (const op of Object.keys(generated)) assert.deepEqual(documented[op], generated[op], `op ${op}`);
});

// --- defaults: the scenario decides the physics ---------------------------------------------------
test('POST /sessions: the scenario decides the physics; a conflicting request names both', async () => {
  const lift = await http('POST', `${server.api}/sessions`, { body: { scenario: 'lift' } });
  assert.equal(lift.status, 201, lift.text);
  assert.equal(lift.json.physics, 'ode');
  assert.equal(lift.json.scenario, 'lift');
  await http('DELETE', `${server.api}/sessions/${lift.json.id}`);

  const conflict = await http('POST', `${server.api}/sessions`, { body: { scenario: 'lift', physics: 'none' } });
  assert.equal(conflict.status, 400);
  validate(rest('Error'), conflict.json);
  assert.equal(conflict.json.error.code, 'conflict');
  assert.match(conflict.json.error.message, /lift/);
  assert.match(conflict.json.error.message, /physics none/);

  const fig12 = await http('POST', `${server.api}/sessions`, { body: { scenario: 'fig12' } });
  assert.equal(fig12.json.physics, 'none', 'fig12 is kinematic by default');
  await http('DELETE', `${server.api}/sessions/${fig12.json.id}`);
  const physicalFig12 = await http('POST', `${server.api}/sessions`, { body: { scenario: 'fig12', physics: 'ode' } });
  assert.equal(physicalFig12.json.physics, 'ode', 'fig12 runs physical on request');
  await http('DELETE', `${server.api}/sessions/${physicalFig12.json.id}`);

  const scenarios = await http('GET', `${server.api}/scenarios`);
  validate(rest('ScenarioList'), scenarios.json);
  const rule = Object.fromEntries(scenarios.json.scenarios.map((s) => [s.name, s.physics]));
  assert.equal(rule.lift, 'ode');
  assert.equal(rule.fig12, 'either');
});
