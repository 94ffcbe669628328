// Flow control: a stalled client does not lower another's frame rate; 20 clients at 60 Hz.
// Prints (and writes to $GRASPD_FIGURES) the measured frame rates and snapshot-to-write times.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { writeFileSync } from 'node:fs';
import { startServer, http, connect, sleep, validate, wsSchema } from './helpers.mjs';

let server;
const figures = {};
before(async () => { server = await startServer(); });
after(async () => {
  console.log('figures: ' + JSON.stringify(figures, null, 1));
  if (process.env.GRASPD_FIGURES) writeFileSync(process.env.GRASPD_FIGURES, JSON.stringify(figures, null, 2) + '\n');
  await server.stop();
});

function countFrames(client, fromIndex) {
  return client.messages.slice(fromIndex).filter((m) => m.op === 'telemetry').length;
}

test('a stalled client does not lower another client\'s frame rate', async () => {
  const { json: s } = await http('POST', `${server.api}/sessions`, { body: {} });
  const fast = await connect(`${server.ws}/sessions/${s.id}/ws`);
  const stalled = await connect(`${server.ws}/sessions/${s.id}/ws`);
  await stalled.request({ op: 'subscribe', id: 1, topics: ['telemetry', 'events', 'timing'], rate_hz: 120 });
  stalled.ws._socket.pause();  // stops reading: its TCP window fills up
  await fast.request({ op: 'subscribe', id: 1, topics: ['telemetry'], rate_hz: 60 });
  await sleep(1000);
  const i0 = fast.messages.length, t0 = process.hrtime.bigint();
  await sleep(3000);
  const fps = countFrames(fast, i0) / (Number(process.hrtime.bigint() - t0) / 1e9);
  figures.fast_client_fps_with_stalled_peer = +fps.toFixed(1);
  assert.ok(fps > 54, `the fast client got ${fps.toFixed(1)} fps at 60 Hz`);
  const status = fast.of('status').at(-1);
  validate(wsSchema('Status'), status);
  // The stalled client is still connected (newest-only telemetry does not grow a queue).
  const detail = await http('GET', `${server.api}/sessions/${s.id}`);
  assert.equal(detail.json.clients, 2);
  stalled.ws._socket.resume();
  await fast.close();
  stalled.ws.terminate();
  await http('DELETE', `${server.api}/sessions/${s.id}`);
});

test('20 clients at 60 Hz: frame rate per client and snapshot-to-write time', async () => {
  const { json: s } = await http('POST', `${server.api}/sessions`, { body: {} });
  const clients = [];
  for (let i = 0; i < 20; ++i) clients.push(await connect(`${server.ws}/sessions/${s.id}/ws`));
  await Promise.all(clients.map((c) => c.request({ op: 'subscribe', id: 1, topics: ['telemetry'], rate_hz: 60 })));
  await sleep(1000);
  const starts = clients.map((c) => c.messages.length);
  const t0 = process.hrtime.bigint();
  await sleep(5000);
  const wall = Number(process.hrtime.bigint() - t0) / 1e9;
  const fps = clients.map((c, i) => countFrames(c, starts[i]) / wall).sort((a, b) => a - b);
  // Frame age on arrival (server snapshot clock and ours are both CLOCK_MONOTONIC on Linux).
  const ages = [];
  for (const c of clients)
    for (const m of c.messages.slice(starts[clients.indexOf(c)]))
      if (m.op === 'telemetry') ages.push((m.__received_ns - m.wall_ns) / 1e3);
  ages.sort((a, b) => a - b);
  const q = (arr, p) => arr[Math.min(arr.length - 1, Math.floor(p * arr.length))];
  const detail = await http('GET', `${server.api}/sessions/${s.id}`);
  const lat = detail.json.publish_latency_us;
  Object.assign(figures, {
    clients: 20,
    rate_hz: 60,
    fps_min: +fps[0].toFixed(1),
    fps_median: +q(fps, 0.5).toFixed(1),
    fps_max: +fps[fps.length - 1].toFixed(1),
    snapshot_to_socket_write_us_p50: lat.p50,
    snapshot_to_socket_write_us_p99: lat.p99,
    snapshot_to_client_receive_us_p50: +q(ages, 0.5).toFixed(0),
    snapshot_to_client_receive_us_p99: +q(ages, 0.99).toFixed(0),
    loop_missed_ticks: detail.json.snapshot.timing.loop.missed_ticks,
    loop_ticks: detail.json.snapshot.timing.loop.ticks,
    loop_lateness_p99_us: +(detail.json.snapshot.timing.loop.lateness_p99_s * 1e6).toFixed(1),
  });
  assert.ok(fps[0] > 50, `slowest client ${fps[0].toFixed(1)} fps`);
  for (const c of clients) await c.close();
  await http('DELETE', `${server.api}/sessions/${s.id}`);
});
