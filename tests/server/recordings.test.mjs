// `serve --data-dir`: an MCAP recording per session, readable by @mcap/core after the server is
// killed with SIGKILL up to the last flushed chunk (the last second before the kill); REST lists,
// downloads and deletes recordings; the folder keeps within its size bound.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { mkdtempSync, readdirSync, rmSync, statSync, writeFileSync } from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { http, sleep, startServer } from './helpers.mjs';
import { indexedReader, readBytes, streamRecords } from '../recording/mcap_helpers.mjs';

const decode = (m) => JSON.parse(new TextDecoder().decode(m.data));

async function createSession(api, body, headers = {}) {
  const r = await http('POST', `${api}/sessions`, { body, headers });
  assert.equal(r.status, 201, r.text);
  return r.json.id;
}

test('a server killed with SIGKILL leaves a readable recording of the last second before the kill', async () => {
  const dir = mkdtempSync(path.join(os.tmpdir(), 'graspd-data-'));
  const server = await startServer(['--data-dir', dir]);
  try {
    const id = await createSession(server.api, { scenario: 'lift', physics: 'ode' });
    await sleep(3000);
    const before = (await http('GET', `${server.api}/sessions/${id}`)).json.t_s;
    server.child.kill('SIGKILL');
    await new Promise((r) => server.child.once('exit', r));
    const files = readdirSync(dir).filter((f) => f.endsWith('.mcap'));
    assert.equal(files.length, 1);
    assert.match(files[0], new RegExp(`^${id}-\\d{8}T\\d{6}Z\\.mcap$`));
    const bytes = readBytes(path.join(dir, files[0]));
    // No summary (the writer never closed): the streaming reader takes every whole chunk.
    await assert.rejects(indexedReader(bytes));
    const records = await streamRecords(bytes);
    const channels = new Map(records.filter((r) => r.type === 'Channel').map((c) => [c.id, c.topic]));
    for (const t of ['/graspd/state', '/graspd/events', '/graspd/params', '/graspd/scene', '/graspd/safety'])
      assert.ok([...channels.values()].includes(t), `channel ${t}`);
    const states = records.filter((r) => r.type === 'Message' && channels.get(r.channelId) === '/graspd/state').map(decode);
    assert.ok(states.length > 1000, `${states.length} states`);
    const last = states[states.length - 1].t;
    assert.ok(last >= before - 1.0, `the last state recorded (t ${last} s) is within 1 s of the time read before the kill (${before} s)`);
    // Every tick from the start, none missing.
    for (let i = 1; i < states.length; i++) assert.ok(Math.abs(states[i].t - states[i - 1].t - 0.001) < 1e-6, `tick ${i}`);
    const params = records.filter((r) => r.type === 'Message' && channels.get(r.channelId) === '/graspd/params').map(decode);
    assert.equal(params[0].reason, 'initial');
    assert.ok(records.some((r) => r.type === 'Attachment' && r.name.endsWith('.urdf')));
  } finally {
    if (server.child.exitCode === null) server.child.kill('SIGKILL');
    rmSync(dir, { recursive: true, force: true });
  }
});

test('REST lists, downloads and deletes recordings; a deleted session leaves a complete file', async () => {
  const dir = mkdtempSync(path.join(os.tmpdir(), 'graspd-data-'));
  const server = await startServer(['--data-dir', dir, '--token', 'secret']);
  const auth = { authorization: 'Bearer secret' };
  try {
    const id = await createSession(server.api, { scenario: 'fig12' }, auth);
    await http('POST', `${server.api}/sessions/${id}/commands`, { body: { op: 'set_params', params: { 'planner.gamma_c': 1.5 } }, headers: auth });
    await sleep(1500);
    let list = (await http('GET', `${server.api}/recordings`)).json.recordings;
    assert.equal(list.length, 1);
    assert.equal(list[0].session, id);
    assert.equal(list[0].live, true);
    const mine = (await http('GET', `${server.api}/sessions/${id}/recordings`)).json.recordings;
    assert.deepEqual(mine.map((f) => f.name), [list[0].name]);
    assert.equal((await http('DELETE', `${server.api}/recordings/${list[0].name}`, { headers: auth })).status, 409);
    assert.equal((await http('DELETE', `${server.api}/sessions/${id}`, { headers: auth })).status, 200);
    await sleep(300);
    list = (await http('GET', `${server.api}/recordings`)).json.recordings;
    assert.equal(list[0].live, false);
    // The download is the whole file, with its summary: the indexed reader opens it.
    const res = await fetch(`${server.api}/recordings/${list[0].name}`);
    assert.equal(res.status, 200);
    assert.equal(res.headers.get('content-type'), 'application/x-mcap');
    const bytes = new Uint8Array(await res.arrayBuffer());
    assert.equal(bytes.byteLength, list[0].bytes);
    const reader = await indexedReader(bytes);
    const params = [];
    for await (const m of reader.readMessages({ topics: ['/graspd/params'] })) params.push(decode(m));
    assert.deepEqual(params.map((p) => p.reason), ['initial', 'set_params']);
    assert.equal(params[1].values['planner.gamma_c'], 1.5);
    assert.ok(reader.statistics.messageCount > 1000n);
    // Errors name the problem; deleting needs the token.
    assert.equal((await http('GET', `${server.api}/recordings/..%2Fetc.mcap`)).status, 400);
    assert.equal((await http('GET', `${server.api}/recordings/nope.mcap`)).status, 404);
    assert.equal((await http('DELETE', `${server.api}/recordings/${list[0].name}`)).status, 401);
    assert.equal((await http('DELETE', `${server.api}/recordings/${list[0].name}`, { headers: auth })).status, 200);
    assert.equal((await http('GET', `${server.api}/recordings`)).json.recordings.length, 0);
  } finally {
    await server.stop();
    rmSync(dir, { recursive: true, force: true });
  }
});

test('the data folder keeps within its size bound, oldest first, and without --data-dir the routes say so', async () => {
  const dir = mkdtempSync(path.join(os.tmpdir(), 'graspd-data-'));
  // Two finished recordings of 1.5 MiB each (made to look old), a 2 MiB bound.
  for (const [name, age] of [['s90-20250101T000000Z.mcap', 3600], ['s91-20250101T000100Z.mcap', 1800]]) {
    const f = path.join(dir, name);
    writeFileSync(f, Buffer.alloc(1536 * 1024));
    const t = Date.now() / 1000 - age;
    (await import('node:fs')).utimesSync(f, t, t);
  }
  const server = await startServer(['--data-dir', dir, '--data-max-mb', '2']);
  try {
    await sleep(500);
    const names = readdirSync(dir);
    assert.deepEqual(names, ['s91-20250101T000100Z.mcap'], 'the oldest went first');
    assert.ok(statSync(path.join(dir, names[0])).size > 0);
  } finally {
    await server.stop();
    rmSync(dir, { recursive: true, force: true });
  }
  const plain = await startServer([]);
  try {
    const r = await http('GET', `${plain.api}/recordings`);
    assert.equal(r.status, 404);
    assert.match(r.json.error.message, /--data-dir/);
  } finally {
    await plain.stop();
  }
});
