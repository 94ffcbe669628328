// The soak of issue 16 (scripts/soak.sh DURATION_S): a real `graspd serve` with 8 physical
// sessions, 20 WebSocket clients (telemetry at 30 Hz; one per session also on timing at 1 Hz),
// a REST export every few seconds (CSV and JSON in turn) and 4 clients that disconnect and
// reconnect every 15 s. Every 5 s: the server's RSS, each client's telemetry rate, the loops'
// missed ticks. Fails (exit 1) on RSS growth above 5% after the warm-up, a lost client (one that
// closes without being told to, or receives under half its rate over an interval after warm-up),
// or a failed export. Writes the figures as JSON to $SOAK_JSON when set.
import { spawn } from 'node:child_process';
import { readFileSync, writeFileSync } from 'node:fs';
import WebSocket from 'ws';

const durationS = Number(process.argv[2] ?? 150);
const bin = process.env.GRASPD_BIN ?? 'build/server/graspd';
const sessionsWanted = Number(process.env.SOAK_SESSIONS ?? 8);
const clientsWanted = Number(process.env.SOAK_CLIENTS ?? 20);
const rateHz = 30;
const windowS = 20;  // recording window: full after 20 s, so the warm-up covers it
const warmupS = Math.max(45, 0.2 * durationS);
const sampleS = 5;

const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
const log = (...a) => console.log(`[soak ${((Date.now() - t0) / 1000).toFixed(0).padStart(5)} s]`, ...a);
const t0 = Date.now();

function rssMb(pid) {
  const m = readFileSync(`/proc/${pid}/status`, 'utf8').match(/VmRSS:\s+(\d+) kB/);
  return m ? Number(m[1]) / 1024 : NaN;
}

async function start() {
  const child = spawn(bin, ['--log-level', 'warn', 'serve', '--host', '127.0.0.1', '--port', '0', '--max-sessions', String(sessionsWanted),
    '--recording-window', String(windowS), '--idle-expiry', String(durationS + 600),
    // On a shared machine the first loops miss ticks before the eighth session is created; the
    // soak is about memory and clients, and reports the missed ticks instead.
    ...(process.env.SOAK_MEASURED_ADMISSION ? [] : ['--no-measured-admission'])],
  { stdio: ['ignore', 'pipe', 'pipe'] });
  let out = '';
  child.stderr.on('data', (d) => process.stderr.write(d));
  const url = await new Promise((resolve, reject) => {
    const timer = setTimeout(() => reject(new Error(`graspd serve did not start: ${out}`)), 30000);
    child.stdout.on('data', (d) => {
      out += d;
      const m = out.match(/listening on (http:\/\/[^/\s]+)\//);
      if (m) { clearTimeout(timer); resolve(m[1]); }
    });
    child.on('exit', (code) => reject(new Error(`graspd serve exited ${code}: ${out}`)));
  });
  return { child, url, api: `${url}/api/v1`, ws: url.replace('http://', 'ws://') + '/api/v1' };
}

class SoakClient {
  constructor(server, sessionId, index, timing) {
    Object.assign(this, { server, sessionId, index, timing });
    this.frames = 0;
    this.lost = null;
    this.expectedClose = false;
    this.missed = null;
    this.connects = 0;
  }
  connect() {
    this.connects += 1;
    this.expectedClose = false;
    return new Promise((resolve, reject) => {
      const ws = new WebSocket(`${this.server.ws}/sessions/${this.sessionId}/ws`);
      this.ws = ws;
      ws.on('open', () => {
        ws.send(JSON.stringify({ op: 'subscribe', id: 1, topics: ['telemetry'], rate_hz: rateHz }));
        if (this.timing) ws.send(JSON.stringify({ op: 'subscribe', id: 2, topics: ['timing'], rate_hz: 1 }));
        resolve();
      });
      ws.on('message', (data) => {
        const text = data.toString();
        if (text.startsWith('{"op":"telemetry"')) { this.frames += 1; return; }
        if (text.startsWith('{"op":"timing"')) {
          const m = JSON.parse(text);
          this.missed = m.loop.missed_ticks;
          this.ticks = m.loop.ticks;
        }
      });
      ws.on('close', (code, reason) => {
        if (!this.expectedClose && !this.lost) this.lost = `closed ${code} ${reason}`;
      });
      ws.on('error', (e) => { if (!this.lost && !this.expectedClose) this.lost = `error ${e.message}`; reject(e); });
    });
  }
  async reconnect() {
    this.expectedClose = true;
    const closed = new Promise((r) => this.ws.once('close', r));
    this.ws.close();
    await closed;
    await this.connect();
  }
}

async function main() {
  const server = await start();
  log(`graspd serve at ${server.url}, pid ${server.child.pid}; ${durationS} s, warm-up ${warmupS} s`);
  // All at once: admission control also refuses a session while a running one misses ticks,
  // which on a shared machine the first ones may do before the last is created.
  const ids = await Promise.all(Array.from({ length: sessionsWanted }, async (_, i) => {
    const r = await fetch(`${server.api}/sessions`, { method: 'POST', headers: { 'content-type': 'application/json' },
      body: JSON.stringify({ scenario: 'lift', physics: 'ode' }) });
    const j = await r.json();
    if (r.status !== 201) throw new Error(`session ${i}: ${r.status} ${JSON.stringify(j)}`);
    return j.id;
  }));
  const clients = [];
  const connectRetries = [];
  for (let i = 0; i < clientsWanted; ++i) {
    const c = new SoakClient(server, ids[i % ids.length], i, i < ids.length);
    // A refused first connection is retried (and counted); one lost later fails the soak.
    for (let attempt = 1; ; ++attempt) {
      try {
        await c.connect();
        break;
      } catch (e) {
        connectRetries.push(`client ${i}: ${e.message}`);
        if (attempt >= 3) throw e;
        await sleep(500);
      }
    }
    c.lost = null;
    clients.push(c);
  }
  const reconnecting = clients.slice(clients.length - 4);
  log(`${ids.length} physical sessions, ${clients.length} clients (${reconnecting.length} reconnect every 15 s)`);

  const samples = [];
  const exports = [];
  let failures = [];
  let stopping = false;
  server.child.on('exit', (code, signal) => {
    if (!stopping) failures.push(`graspd serve exited during the soak: code ${code}, signal ${signal}`);
  });
  let exportIndex = 0;
  const exportsInFlight = new Set();
  const exportTimer = setInterval(() => {
    const done = exportOnce();
    exportsInFlight.add(done);
    done.finally(() => exportsInFlight.delete(done));
  }, 4000);
  async function exportOnce() {
    const id = ids[exportIndex % ids.length];
    const format = exportIndex % 2 ? 'json' : 'csv';
    exportIndex += 1;
    const started = Date.now();
    try {
      const r = await fetch(`${server.api}/sessions/${id}/telemetry?format=${format}`);
      const body = await r.arrayBuffer();
      if (r.status === 503) { exports.push({ format, status: 503 }); return; }
      if (r.status !== 200) failures.push(`export ${format} ${id}: ${r.status}`);
      exports.push({ format, status: r.status, mb: body.byteLength / 1e6, s: (Date.now() - started) / 1000 });
    } catch (e) {
      failures.push(`export ${format} ${id}: ${e.message} ${e.cause?.code ?? e.cause?.message ?? ''}`);
    }
  }
  const reconnectTimer = setInterval(() => {
    for (const c of reconnecting) c.reconnect().catch((e) => { if (!stopping) failures.push(`reconnect ${c.index}: ${e.message}`); });
  }, 15000);

  let lastFrames = clients.map((c) => c.frames);
  let lastAt = Date.now();
  const end = t0 + durationS * 1000;
  while (Date.now() < end) {
    await sleep(sampleS * 1000);
    const now = Date.now();
    const dt = (now - lastAt) / 1000;
    const rates = clients.map((c, i) => (c.frames - lastFrames[i]) / dt);
    lastFrames = clients.map((c) => c.frames);
    lastAt = now;
    const missed = clients.filter((c) => c.timing).map((c) => c.missed ?? 0);
    const ticks = clients.filter((c) => c.timing).map((c) => c.ticks ?? 0);
    const steady = clients.filter((c) => !reconnecting.includes(c));
    const steadyRates = rates.filter((_, i) => !reconnecting.includes(clients[i]));
    const sample = {
      t_s: (now - t0) / 1000, rss_mb: rssMb(server.child.pid),
      rate_min_hz: Math.min(...steadyRates), rate_mean_hz: steadyRates.reduce((a, b) => a + b, 0) / steadyRates.length,
      missed_ticks: missed.reduce((a, b) => a + b, 0), ticks: ticks.reduce((a, b) => a + b, 0),
    };
    samples.push(sample);
    log(`rss ${sample.rss_mb.toFixed(1)} MB, telemetry min ${sample.rate_min_hz.toFixed(1)} Hz mean ${sample.rate_mean_hz.toFixed(1)} Hz, ` +
        `missed ticks ${sample.missed_ticks} of ${sample.ticks}, exports ${exports.length}`);
    for (const c of steady) if (c.lost) failures.push(`client ${c.index} lost: ${c.lost}`);
    if (sample.t_s > warmupS && sample.rate_min_hz < 0.5 * rateHz) failures.push(`a client got ${sample.rate_min_hz.toFixed(1)} Hz at ${sample.t_s.toFixed(0)} s`);
    if (failures.length) break;
  }
  clearInterval(exportTimer);
  clearInterval(reconnectTimer);
  // An export still in flight is finished and judged before the server is stopped (stopping it
  // under a running export cut that export's socket: the soak reported UND_ERR_SOCKET).
  await Promise.allSettled([...exportsInFlight]);
  stopping = true;  // what fails from here on is the soak's own shutdown
  for (const c of clients) { c.expectedClose = true; c.ws.close(); }

  const after = samples.filter((s) => s.t_s > warmupS);
  let growth = 0;
  if (after.length >= 2) {
    const base = after[0].rss_mb;
    const last = after.slice(-Math.min(3, after.length));
    growth = Math.max(...last.map((s) => s.rss_mb)) / base - 1;
    if (growth > 0.05) failures.push(`RSS grew ${(growth * 100).toFixed(1)}% after warm-up (${base.toFixed(1)} -> ${Math.max(...last.map((s) => s.rss_mb)).toFixed(1)} MB)`);
  } else if (!failures.length) {
    failures.push(`the run is too short for a warm-up of ${warmupS} s`);
  }
  const ok503 = exports.filter((e) => e.status === 503).length;
  const done = exports.filter((e) => e.status === 200);
  const figures = {
    duration_s: durationS, warmup_s: warmupS, sessions: ids.length, clients: clients.length,
    rss_mb: { first: samples[0]?.rss_mb, after_warmup: after[0]?.rss_mb, last: samples.at(-1)?.rss_mb, max: Math.max(...samples.map((s) => s.rss_mb)) },
    rss_growth_after_warmup: growth,
    telemetry_hz: { min: Math.min(...after.map((s) => s.rate_min_hz)), mean: after.reduce((a, s) => a + s.rate_mean_hz, 0) / Math.max(after.length, 1) },
    missed_ticks: samples.at(-1)?.missed_ticks, ticks: samples.at(-1)?.ticks,
    exports: { done: done.length, refused_503: ok503, mb_max: Math.max(0, ...done.map((e) => e.mb)), s_max: Math.max(0, ...done.map((e) => e.s)) },
    reconnects: reconnecting.reduce((a, c) => a + c.connects - 1, 0), connect_retries: connectRetries,
    failures, samples,
  };
  if (process.env.SOAK_JSON) writeFileSync(process.env.SOAK_JSON, JSON.stringify(figures, null, 2));
  log(`RSS ${figures.rss_mb.first?.toFixed(1)} -> ${figures.rss_mb.after_warmup?.toFixed(1)} (after warm-up) -> ${figures.rss_mb.last?.toFixed(1)} MB, ` +
      `growth after warm-up ${(growth * 100).toFixed(2)}%; telemetry min ${figures.telemetry_hz.min.toFixed(1)} Hz; ` +
      `missed ticks ${figures.missed_ticks} of ${figures.ticks}; ${done.length} exports (${ok503} answered 503), largest ${figures.exports.mb_max.toFixed(1)} MB in ${figures.exports.s_max.toFixed(2)} s; ` +
      `${figures.reconnects} reconnects; ${connectRetries.length} first connections retried ${connectRetries.join('; ')}`);
  if (server.child.exitCode === null && server.child.signalCode === null) {
    server.child.kill('SIGTERM');
    await new Promise((r) => server.child.once('exit', r));
  }
  if (failures.length) {
    console.error(`soak: FAILED:\n  ${failures.join('\n  ')}`);
    process.exit(1);
  }
  log('soak: ok');
}

main().catch((e) => { console.error(`soak: ${e.stack}`); process.exit(1); });
