// Telemetry under load: starts a real `graspd serve` (the default scene), creates one physical
// `lift` session, connects N WebSocket clients subscribed to telemetry at R Hz and, for a number
// of runs, measures each client's frame rate and the server's snapshot-to-socket-write time
// (the session's publish_latency histogram, GET /sessions/{id}) and the frame age on arrival.
// Prints a table and the medians over the runs; --json FILE writes every figure.
//   node bench/telemetry_load.mjs [--clients 20] [--rate 60] [--seconds 5] [--runs 3] [--json out.json] [--no-realtime]
// GRASPD_BIN selects the binary (default build/server/graspd). Needs tests/server's npm packages
// (npm ci --prefix tests/server).
import { writeFileSync } from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));
process.env.GRASPD_SCENE ??= path.resolve(here, '../assets/config/default.json');
const { startServer, http, connect, sleep } = await import('../tests/server/helpers.mjs');

const args = process.argv.slice(2);
const opt = (name, dflt) => {
  const i = args.indexOf(`--${name}`);
  return i >= 0 ? args[i + 1] : dflt;
};
const nClients = Number(opt('clients', 20)), rate = Number(opt('rate', 60));
const seconds = Number(opt('seconds', 5)), runs = Number(opt('runs', 3));
const jsonPath = opt('json', '');
const scenario = opt('scenario', 'lift'), physics = opt('physics', 'ode');

const q = (sorted, p) => sorted.length ? sorted[Math.min(sorted.length - 1, Math.floor(p * sorted.length))] : NaN;
const median = (xs) => q([...xs].sort((a, b) => a - b), 0.5);

// The default serve tries SCHED_FIFO for the loops and the io threads (below the loops) and
// mlockall; --no-realtime passes on to serve: ordinary scheduling. (--realtime and
// --realtime-io are the defaults now and pass on too.)
const server = await startServer(['--realtime', '--realtime-io', '--no-realtime'].filter((f) => args.includes(f)));
const results = [];
try {
  for (let run = 0; run < runs; ++run) {
    // A fresh session per run: its latency histogram holds this run only (plus 1 s of warm-up).
    const created = await http('POST', `${server.api}/sessions`, { body: { scenario, physics } });
    if (created.status !== 201) throw new Error(`POST /sessions: ${created.status} ${created.text}`);
    const id = created.json.id;
    const clients = [];
    for (let i = 0; i < nClients; ++i) clients.push(await connect(`${server.ws}/sessions/${id}/ws`));
    await Promise.all(clients.map((c) => c.request({ op: 'subscribe', id: 1, topics: ['telemetry'], rate_hz: rate })));
    await sleep(1000);
    const before = (await http('GET', `${server.api}/sessions/${id}`)).json;
    const starts = clients.map((c) => c.messages.length);
    const t0 = process.hrtime.bigint();
    await sleep(seconds * 1000);
    const wall = Number(process.hrtime.bigint() - t0) / 1e9;
    const detail = (await http('GET', `${server.api}/sessions/${id}`)).json;
    const fps = [], ages = [];
    clients.forEach((c, i) => {
      const frames = c.messages.slice(starts[i]).filter((m) => m.op === 'telemetry');
      fps.push(frames.length / wall);
      for (const m of frames) ages.push((m.__received_ns - m.wall_ns) / 1e3);
    });
    fps.sort((a, b) => a - b);
    ages.sort((a, b) => a - b);
    const lat = detail.publish_latency_us;
    const loop = detail.snapshot.timing.loop;
    const r = {
      run: run + 1, clients: nClients, rate_hz: rate, seconds: +wall.toFixed(2),
      fps_min: +fps[0].toFixed(1), fps_median: +q(fps, 0.5).toFixed(1), fps_max: +fps.at(-1).toFixed(1),
      write_us_p50: lat.p50, write_us_p99: lat.p99, write_count: lat.count - before.publish_latency_us.count,
      pickup_to_write_us_p50: lat.pickup_p50 ?? null, pickup_to_write_us_p99: lat.pickup_p99 ?? null,
      receive_age_us_p50: +q(ages, 0.5).toFixed(0), receive_age_us_p99: +q(ages, 0.99).toFixed(0),
      loop_ticks: loop.ticks, loop_missed_ticks: loop.missed_ticks,
      loop_lateness_p99_us: +(loop.lateness_p99_s * 1e6).toFixed(1),
    };
    results.push(r);
    console.log(JSON.stringify(r));
    for (const c of clients) await c.close();
    await http('DELETE', `${server.api}/sessions/${id}`);
  }
} finally {
  await server.stop();
}
const summary = {};
for (const k of Object.keys(results[0])) if (typeof results[0][k] === 'number' && k !== 'run') summary[k] = median(results.map((r) => r[k]));
console.log(`telemetry: ${nClients} clients at ${rate} Hz on one ${scenario} (${physics}) session, ${runs} runs of ${seconds} s; medians over the runs:`);
console.log(`  fps per client: min ${summary.fps_min}, median ${summary.fps_median}, max ${summary.fps_max}`);
console.log(`  snapshot filled -> socket write (us): p50 ${summary.write_us_p50}, p99 ${summary.write_us_p99}`);
if (results[0].pickup_to_write_us_p50 !== null)
  console.log(`  publisher picks the snapshot -> socket write (us): p50 ${summary.pickup_to_write_us_p50}, p99 ${summary.pickup_to_write_us_p99}`);
console.log(`  snapshot filled -> client receive (us): p50 ${summary.receive_age_us_p50}, p99 ${summary.receive_age_us_p99}`);
console.log(`  loop: ${summary.loop_missed_ticks} missed of ${summary.loop_ticks} ticks, lateness p99 ${summary.loop_lateness_p99_us} us`);
if (jsonPath) writeFileSync(jsonPath, JSON.stringify({ runs: results, medians: summary }, null, 2) + '\n');
