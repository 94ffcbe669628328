// At least 30 bad inputs, each answered with the documented error while the server stays up and
// another session runs undisturbed. Every error body validates against api/.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { mkdtempSync, mkdirSync, writeFileSync, symlinkSync } from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { startServer, http, connect, Client, rawRequest, parseRaw, sleep, validate, rest, wsSchema } from './helpers.mjs';

let server, web, witness, witnessClient, id, witnessStart;
const cases = [];

before(async () => {
  web = mkdtempSync(path.join(os.tmpdir(), 'graspd-web-'));
  mkdirSync(path.join(web, 'assets'));
  writeFileSync(path.join(web, 'index.html'), '<!doctype html><title>graspd</title>');
  writeFileSync(path.join(web, 'assets', 'app.js'), 'console.log(1);');
  writeFileSync(path.join(web, 'assets', 'style.css'), 'body{}');
  symlinkSync('/etc', path.join(web, 'escape'));
  server = await startServer(['--web', web]);
  id = (await http('POST', `${server.api}/sessions`, { body: {} })).json.id;
  witness = (await http('POST', `${server.api}/sessions`, { body: {} })).json.id;
  witnessClient = await connect(`${server.ws}/sessions/${witness}/ws`);
  await witnessClient.request({ op: 'subscribe', id: 0, topics: ['telemetry'], rate_hz: 30 });
  witnessStart = Date.now();
});
after(async () => {
  console.log(`bad inputs checked: ${cases.length}`);
  assert.ok(cases.length >= 30, `${cases.length} bad inputs`);
  await server.stop();
});

function restCase(name, method, url, body, status, code, extra = {}) {
  test(`REST: ${name} -> ${status} ${code}`, async () => {
    const r = await http(method, `${server.api}${url}`, { body, ...extra });
    assert.equal(r.status, status, r.text);
    validate(rest('Error'), r.json);
    assert.equal(r.json.error.code, code, r.text);
    cases.push(name);
  });
}

const big = 'x'.repeat(70 * 1024);
restCase('malformed JSON body', 'POST', '/sessions', '{"scenario": ', 400, 'malformed_json');
restCase('body is not an object', 'POST', '/sessions', '[1,2]', 400, 'bad_request');
restCase('scenario of the wrong type', 'POST', '/sessions', { scenario: 5 }, 400, 'bad_request');
restCase('unknown scenario', 'POST', '/sessions', { scenario: 'juggle' }, 400, 'unknown_scenario');
restCase('unknown field', 'POST', '/sessions', { scenario: 'fig12', colour: 'red' }, 400, 'unknown_field');
restCase('unknown param key', 'POST', '/sessions', { params: { 'planner.warp': 1 } }, 400, 'unknown_param');
restCase('param of the wrong type', 'POST', '/sessions', { params: { 'planner.gamma_c': 'fast' } }, 400, 'bad_request');
restCase('huge param value', 'POST', '/sessions', { params: { 'planner.gamma_c': 1e300 } }, 400, 'out_of_range');
restCase('unknown object', 'POST', '/sessions', { object: 'teapot' }, 400, 'unknown_object');
restCase('oversize body', 'POST', '/sessions', JSON.stringify({ scenario: big }), 413, 'too_large');
restCase('bad session id', 'GET', '/sessions/abc', undefined, 400, 'bad_id');
restCase('encoded traversal as id', 'GET', '/sessions/..%2F..%2Fetc', undefined, 400, 'bad_id');
restCase('unknown session', 'GET', '/sessions/s999', undefined, 404, 'unknown_session');
restCase('unknown API path', 'GET', '/sessionz', undefined, 404, 'not_found');
restCase('wrong method', 'DELETE', '/health', undefined, 405, 'method_not_allowed');
restCase('command: malformed JSON', 'POST', '/sessions/s1/commands', '{"op":', 400, 'malformed_json');
restCase('command: NaN literal', 'POST', '/sessions/s1/commands', '{"op":"time_scale","scale":NaN}', 400, 'malformed_json');
restCase('command: 1e400 overflows', 'POST', '/sessions/s1/commands', '{"op":"time_scale","scale":1e400}', 400, 'malformed_json');
restCase('command: unknown op', 'POST', '/sessions/s1/commands', { op: 'explode' }, 400, 'unknown_op');
restCase('command: unknown field', 'POST', '/sessions/s1/commands', { op: 'pause', force: true }, 400, 'unknown_field');
restCase('command: op not a string', 'POST', '/sessions/s1/commands', { op: 7 }, 400, 'bad_request');
restCase('command: steps of the wrong type', 'POST', '/sessions/s1/commands', { op: 'step', n: 'ten' }, 400, 'bad_request');
restCase('command: too many steps', 'POST', '/sessions/s1/commands', { op: 'step', n: 1e9 }, 400, 'out_of_range');
restCase('command: time scale out of range', 'POST', '/sessions/s1/commands', { op: 'time_scale', scale: 5 }, 400, 'out_of_range');
restCase('command: vector of two', 'POST', '/sessions/s1/commands', { op: 'drag_start', point_world_m: [1, 2] }, 400, 'bad_request');
restCase('command: far away target', 'POST', '/sessions/s1/commands', { op: 'drag_start', point_world_m: [1e6, 0, 0] }, 400, 'out_of_range');
restCase('command: vector element a string', 'POST', '/sessions/s1/commands', { op: 'drag_move', target_world_m: [0, 'a', 0] }, 400, 'bad_request');
restCase('command: unknown disturbance kind', 'POST', '/sessions/s1/commands', { op: 'disturb', kind: 'zap', vector: [0, 0, 1], point_world_m: [0, 0, 0] }, 400, 'bad_request');
restCase('command: force without duration', 'POST', '/sessions/s1/commands', { op: 'disturb', kind: 'force', vector: [0, 0, 1], point_world_m: [0.5, 0, 0.8] }, 400, 'bad_request');
restCase('command: huge impulse', 'POST', '/sessions/s1/commands', { op: 'disturb', kind: 'impulse', vector: [0, 0, 1e9], point_world_m: [0.5, 0, 0.8] }, 400, 'out_of_range');
restCase('command: unknown object name', 'POST', '/sessions/s1/commands', { op: 'move_object', object: 'teapot', position_m: [0.5, 0, 0.8] }, 400, 'unknown_object');
restCase('command: unknown param', 'POST', '/sessions/s1/commands', { op: 'set_params', params: { 'nope.k': 1 } }, 400, 'unknown_param');
restCase('command: param out of range', 'POST', '/sessions/s1/commands', { op: 'set_params', params: { 'planner.gamma_c': -1 } }, 400, 'out_of_range');
restCase('command: foreign Origin', 'POST', '/sessions/s1/commands', { op: 'pause' }, 403, 'forbidden_origin', { headers: { origin: 'http://evil.example' } });
restCase('telemetry: bad format', 'GET', '/sessions/s1/telemetry?format=xml', undefined, 400, 'bad_request');
restCase('telemetry: bad from', 'GET', '/sessions/s1/telemetry?from=yesterday', undefined, 400, 'bad_request');

function rawCase(name, request, status, code) {
  test(`static: ${name} -> ${status} ${code}`, async () => {
    const r = parseRaw(await rawRequest(server.port, request));
    assert.equal(r.status, status, r.body);
    validate(rest('Error'), r.json);
    assert.equal(r.json.error.code, code);
    cases.push(name);
  });
}
rawCase('path traversal', 'GET /../../etc/passwd HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n', 400, 'bad_path');
rawCase('encoded path traversal', 'GET /%2e%2e/%2e%2e/etc/passwd HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n', 400, 'bad_path');
rawCase('symlink escape', 'GET /escape/passwd HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n', 403, 'forbidden');
rawCase('bad percent-encoding', 'GET /%zz HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n', 400, 'bad_path');
rawCase('missing file', 'GET /nope.html HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n', 404, 'not_found');

test('static files are served with their MIME types', async () => {
  for (const [p, type] of [['/', /text\/html/], ['/assets/app.js', /text\/javascript/], ['/assets/style.css', /text\/css/]]) {
    const r = await http('GET', `${server.url}${p}`, { raw: true });
    assert.equal(r.status, 200);
    assert.match(r.headers.get('content-type'), type);
  }
});

function wsCase(name, send, code) {
  test(`WS: ${name} -> ${code}`, async () => {
    const c = await connect(`${server.ws}/sessions/${id}/ws`);
    const start = c.messages.length;
    c.send(send);
    const m = await c.wait((x) => x.op === 'error' && c.messages.indexOf(x) >= start, 3000, 'error');
    validate(wsSchema('ErrorMessage'), m);
    assert.equal(m.error.code, code, JSON.stringify(m));
    const obj = (() => { try { return JSON.parse(send); } catch { return null; } })();
    if (obj && typeof obj === 'object' && (typeof obj.id === 'string' || Number.isInteger(obj.id))) assert.equal(m.id, obj.id);
    // The connection still works.
    const pong = await c.request({ op: 'ping', id: 'alive' });
    validate(wsSchema('Pong'), pong);
    await c.close();
    cases.push(name);
  });
}
wsCase('malformed JSON', '{"op": "pause"', 'malformed_json');
wsCase('NaN', '{"op":"time_scale","scale":NaN,"id":1}', 'malformed_json');
wsCase('not an object', '[1, 2, 3]', 'bad_request');
wsCase('id of the wrong type', '{"op":"pause","id":{"a":1}}', 'bad_request');
wsCase('missing op', '{"id": 4}', 'bad_request');
wsCase('unknown op', '{"op":"fly","id":5}', 'unknown_op');
wsCase('unknown field', '{"op":"resume","id":6,"speed":2}', 'unknown_field');
wsCase('subscribe rate too high', '{"op":"subscribe","id":7,"topics":["telemetry"],"rate_hz":1000}', 'out_of_range');
wsCase('unknown topic', '{"op":"subscribe","id":8,"topics":["gossip"]}', 'unknown_topic');
wsCase('huge number', '{"op":"move_object","id":9,"position_m":[1e308,0,0]}', 'out_of_range');
wsCase('wrong type', '{"op":"time_scale","id":10,"scale":"slow"}', 'bad_request');
wsCase('unknown pad-like object', '{"op":"drag_start","id":11,"object":"left_tip","point_world_m":[0.5,0,0.8]}', 'unknown_object');

test('WS: a binary frame gets bad_request', async () => {
  const c = await connect(`${server.ws}/sessions/${id}/ws`);
  c.ws.send(Buffer.from([1, 2, 3]), { binary: true });
  const m = await c.wait((x) => x.op === 'error');
  assert.equal(m.error.code, 'bad_request');
  await c.close();
  cases.push('binary frame');
});

test('WS: an oversize frame closes the connection with 1009', async () => {
  const c = await connect(`${server.ws}/sessions/${id}/ws`);
  c.send(JSON.stringify({ op: 'ping', pad: big }));
  const closed = await c.closed;
  assert.equal(closed.code, 1009);
  cases.push('oversize frame');
});

test('WS: commands beyond the rate limit get rate_limited', async () => {
  const c = await connect(`${server.ws}/sessions/${id}/ws`);
  for (let i = 0; i < 400; ++i) c.send({ op: 'drag_end', id: i });
  const m = await c.wait((x) => x.op === 'error' && x.error.code === 'rate_limited', 5000);
  validate(wsSchema('ErrorMessage'), m);
  await c.close();
  cases.push('rate limit');
});

test('WS: unknown session, bad path and foreign Origin are refused at the upgrade', async () => {
  for (const [url, opts, status] of [
    [`${server.ws}/sessions/s999/ws`, {}, 404],
    [`${server.ws}/sessions/${id}/wsx`, {}, 404],
    [`${server.ws}/sessions/${id}/ws`, { origin: 'http://evil.example' }, 403],
  ]) {
    const c = new Client(url, opts);
    const err = await c.opened.then(() => null, (e) => e);
    assert.ok(err, `${url} must be refused`);
    assert.equal(err.status, status);
    validate(rest('Error'), JSON.parse(err.body));
    cases.push(`upgrade ${status} ${url}`);
  }
  // The server's own origin is allowed.
  const ok = new Client(`${server.ws}/sessions/${id}/ws`, { origin: server.url });
  await ok.opened;
  await ok.close();
});

test('after all that, the server is up and the witness session ran undisturbed', async () => {
  await sleep(1000);  // the witness keeps running well past the bad inputs
  const h = await http('GET', `${server.api}/health`);
  assert.equal(h.status, 200);
  const frames = witnessClient.of('telemetry');
  assert.ok(frames.length > 10, `${frames.length} witness frames`);
  assert.ok(frames.every((f) => !f.paused));
  const last = frames[frames.length - 1];
  const elapsed = (Date.now() - witnessStart) / 1000;
  assert.ok(last.t_s > 0.7 * elapsed, `witness clock ${last.t_s} s after ${elapsed} s`);
  assert.ok(frames.length > 0.7 * 30 * elapsed, `witness got ${frames.length} frames in ${elapsed} s at 30 Hz`);
  const detail = await http('GET', `${server.api}/sessions/${witness}`);
  assert.ok(detail.json.recent_events.every((e) => e.type !== 'paused' && e.type !== 'object_moved'));
});
