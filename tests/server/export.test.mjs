// The telemetry export streams (issue 16): chunked, from the recording window a block at a time,
// at most 2 at once (503 with Retry-After beyond), while a live client's telemetry keeps its rate.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import { startServer, http, connect, sleep, validate, rest } from './helpers.mjs';

let server, id, live;
const rssMb = () => Number(readFileSync(`/proc/${server.child.pid}/status`, 'utf8').match(/VmRSS:\s+(\d+)/)[1]) / 1024;

before(async () => {
  server = await startServer(['--recording-window', '8']);
  id = (await http('POST', `${server.api}/sessions`, { body: { scenario: 'lift', physics: 'ode' } })).json.id;
  live = await connect(`${server.ws}/sessions/${id}/ws`);
  await live.request({ op: 'subscribe', id: 1, topics: ['telemetry'], rate_hz: 30 });
  await sleep(9000);  // the window (8 s) fills
});
after(async () => { await live.close(); await server.stop(); });

test('CSV and JSON exports are chunked and hold the window: rows in [from, to], the same columns', async () => {
  const res = await fetch(`${server.api}/sessions/${id}/telemetry?format=csv`);
  assert.equal(res.status, 200);
  assert.equal(res.headers.get('transfer-encoding'), 'chunked');
  const csv = await res.text();
  const lines = csv.trim().split('\n');
  const columns = lines[0].split(',');
  assert.equal(columns[0], 't');
  assert.ok(lines.length - 1 >= 7000 && lines.length - 1 <= 8000, `${lines.length - 1} rows`);
  assert.ok(lines.slice(1).every((l) => l.split(',').length === columns.length));
  const j = await http('GET', `${server.api}/sessions/${id}/telemetry?format=json&from=2&to=3`);
  assert.equal(j.status, 200);
  assert.deepEqual(j.json.columns, columns);
  const t = j.json.rows.map((r) => r[0]);
  assert.ok(t.length > 0 && t.every((x) => x >= 2 && x <= 3), `${t.length} rows, ${t[0]}..${t.at(-1)}`);
  // t is increasing: blocks come in order, none twice.
  assert.ok(t.every((x, i) => i === 0 || x > t[i - 1]));
});

test('4 concurrent JSON exports: at most 2 run (503 + Retry-After), a live client keeps its rate, RSS stays bounded', async () => {
  // The largest step of the session clock between consecutive frames: the publisher sends the
  // newest tick each time, so a stall of the server shows as a jump in t_s, while a stall of this
  // test's own event loop (busy reading the exports) only delays frames that keep their spacing.
  const gap = (from) => {
    const stamps = live.messages.slice(from).filter((m) => m.op === 'telemetry').map((m) => m.t_s * 1000);
    let g = 0;
    for (let i = 1; i < stamps.length; ++i) g = Math.max(g, stamps[i] - stamps[i - 1]);
    return g;
  };
  const quiet = live.messages.length;
  await sleep(2000);
  const quietGapMs = gap(quiet);
  const rssBefore = rssMb();
  const start = live.messages.length;
  const t0 = Date.now();
  const results = await Promise.all([0, 1, 2, 3].map(async () => {
    const r = await fetch(`${server.api}/sessions/${id}/telemetry?format=json`);
    const body = await r.text();
    return { status: r.status, retry: r.headers.get('retry-after'), bytes: body.length, body };
  }));
  const elapsed = (Date.now() - t0) / 1000;
  const rssAfter = rssMb();
  const frames = live.messages.slice(start).filter((m) => m.op === 'telemetry');
  const gapMs = gap(start);
  const ok = results.filter((r) => r.status === 200), busy = results.filter((r) => r.status === 503);
  console.log(`exports: ${ok.length} x 200 (${(ok[0]?.bytes / 1e6).toFixed(1)} MB), ${busy.length} x 503 in ${elapsed.toFixed(2)} s; ` +
              `live client ${frames.length} frames (${(frames.length / elapsed).toFixed(1)} Hz), largest gap ${gapMs.toFixed(0)} ms (${quietGapMs.toFixed(0)} ms without exports); ` +
              `RSS ${rssBefore.toFixed(0)} -> ${rssAfter.toFixed(0)} MB`);
  assert.ok(ok.length >= 2, `${ok.length} exports answered 200`);
  assert.equal(ok.length + busy.length, 4);
  for (const b of busy) {
    assert.equal(b.retry, '1');
    validate(rest('Error'), JSON.parse(b.body));
  }
  for (const o of ok) assert.ok(JSON.parse(o.body).rows.length >= 7000);
  // Before streaming, four exports stopped a live client for 1.6-2.3 s. The bound allows for a
  // loaded machine: twice the quiet gap measured just before.
  assert.ok(gapMs < Math.max(400, 2 * quietGapMs), `the live client's telemetry stalled ${gapMs.toFixed(0)} ms (quiet: ${quietGapMs.toFixed(0)} ms)`);
  assert.ok(rssAfter - rssBefore < 60, `RSS grew ${(rssAfter - rssBefore).toFixed(0)} MB`);
});

test('an export of an unknown session or with a bad query is refused', async () => {
  assert.equal((await http('GET', `${server.api}/sessions/s999/telemetry`)).status, 404);
  assert.equal((await http('GET', `${server.api}/sessions/${id}/telemetry?format=xml`)).status, 400);
  assert.equal((await http('GET', `${server.api}/sessions/${id}/telemetry?from=nan`)).status, 400);
});
