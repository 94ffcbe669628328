// Two `graspd serve --instance NAME` processes behind a real nginx (Debian's nginx-light) routed
// the way docker/k8s/serve-proxy.yaml routes them: the test takes routes.conf out of that
// ConfigMap as it is, and only the two maps (instance -> backend, new sessions -> instances) are
// loopback ports here instead of cluster DNS names. Through the proxy: sessions are created
// (the full instance answers 503 and the POST goes on to the other), driven (WebSocket
// telemetry and a command, REST) and deleted.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { spawn } from 'node:child_process';
import { existsSync, mkdtempSync, mkdirSync, readFileSync, rmSync, writeFileSync, chmodSync } from 'node:fs';
import net from 'node:net';
import os from 'node:os';
import path from 'node:path';
import YAML from 'yaml';
import { startServer, http, connect, sleep, sourceDir } from './helpers.mjs';

const nginxBin = process.env.GRASPD_NGINX ?? '/usr/sbin/nginx';
let alpha, beta, nginx, dir, proxyPort, proxy;

function routesConf() {
  const docs = YAML.parseAllDocuments(readFileSync(path.join(sourceDir, 'docker/k8s/serve-proxy.yaml'), 'utf8'));
  const cm = docs.map((d) => d.toJSON()).find((o) => o?.kind === 'ConfigMap' && o.metadata.name === 'graspd-serve-proxy');
  return cm.data['routes.conf'];
}

function freePort() {
  return new Promise((resolve, reject) => {
    const s = net.createServer();
    s.listen(0, '127.0.0.1', () => { const { port } = s.address(); s.close(() => resolve(port)); });
    s.on('error', reject);
  });
}

async function waitForPort(port, ms) {
  const end = Date.now() + ms;
  while (Date.now() < end) {
    const ok = await new Promise((r) => {
      const s = net.connect(port, '127.0.0.1', () => { s.destroy(); r(true); });
      s.on('error', () => r(false));
    });
    if (ok) return;
    await sleep(50);
  }
  throw new Error(`nginx did not listen on ${port}: ${readFileSync(path.join(dir, 'error.log'), 'utf8')}`);
}

function nginxConf(routes) {
  // nginx.conf of serve-proxy.yaml with its two maps pointing at the local instances.
  return `worker_processes 1;
error_log ${dir}/error.log warn;
pid ${dir}/nginx.pid;
events { worker_connections 256; }
http {
  access_log off;
  client_body_temp_path ${dir}/tmp/body;
  proxy_temp_path ${dir}/tmp/proxy;
  fastcgi_temp_path ${dir}/tmp/fastcgi;
  uwsgi_temp_path ${dir}/tmp/uwsgi;
  scgi_temp_path ${dir}/tmp/scgi;
  map $graspd_instance $graspd_backend {
    default "";
    alpha 127.0.0.1:${alpha.port};
    beta 127.0.0.1:${beta.port};
  }
  upstream graspd_new_sessions {
    server 127.0.0.1:${alpha.port} max_fails=0;
    server 127.0.0.1:${beta.port} max_fails=0;
  }
  map $http_upgrade $graspd_connection { default upgrade; "" ""; }
  server {
    listen 127.0.0.1:${proxyPort};
    include ${dir}/routes.conf;
  }
}
`;
}

before(async () => {
  assert.ok(existsSync(nginxBin), `${nginxBin} is missing: apt-get install nginx-light (scripts/setup.sh does)`);
  alpha = await startServer(['--instance', 'alpha', '--max-sessions', '1', '--no-realtime', '--workers', '1']);
  beta = await startServer(['--instance', 'beta', '--max-sessions', '4', '--no-realtime', '--workers', '1']);
  dir = mkdtempSync(path.join(os.tmpdir(), 'graspd-proxy-'));
  chmodSync(dir, 0o755);
  mkdirSync(path.join(dir, 'tmp'), { mode: 0o777 });
  proxyPort = await freePort();
  writeFileSync(path.join(dir, 'routes.conf'), routesConf());
  writeFileSync(path.join(dir, 'nginx.conf'), nginxConf());
  nginx = spawn(nginxBin, ['-p', dir, '-c', path.join(dir, 'nginx.conf'), '-g', 'daemon off;'], { stdio: ['ignore', 'pipe', 'pipe'] });
  let err = '';
  nginx.stderr.on('data', (d) => { err += d; });
  nginx.on('exit', (code) => { if (code) console.error(`nginx exited ${code}: ${err}`); });
  await waitForPort(proxyPort, 10000);
  proxy = { api: `http://127.0.0.1:${proxyPort}/api/v1`, ws: `ws://127.0.0.1:${proxyPort}/api/v1` };
});

after(async () => {
  if (nginx && nginx.exitCode === null) {
    const exited = new Promise((r) => nginx.once('exit', r));
    nginx.kill('SIGQUIT');
    await Promise.race([exited, sleep(3000)]);
    if (nginx.exitCode === null) nginx.kill('SIGKILL');
  }
  await alpha?.stop();
  await beta?.stop();
  if (dir) rmSync(dir, { recursive: true, force: true });
});

test('sessions are created, driven and deleted through the proxy, each on the instance its id names', async () => {
  const created = [];
  for (let i = 0; i < 3; ++i) {
    const r = await http('POST', `${proxy.api}/sessions`, { body: { scenario: 'hold', physics: 'ode' } });
    assert.equal(r.status, 201, `POST ${i}: ${r.text}`);
    assert.match(r.json.id, /^(alpha|beta)-s[0-9]+$/);
    assert.equal(r.json.ws_url, `/api/v1/sessions/${r.json.id}/ws`);
    created.push(r.json.id);
  }
  // alpha holds one session at most: it is full (not ready), and the others went to beta.
  assert.equal(created.filter((id) => id.startsWith('alpha-')).length, 1, created.join(' '));
  assert.equal(created.filter((id) => id.startsWith('beta-')).length, 2, created.join(' '));
  const ready = await http('GET', `${alpha.api}/ready`);
  assert.equal(ready.status, 503);
  assert.equal(ready.json.error.code, 'capacity');
  assert.equal((await http('GET', `${beta.api}/ready`)).status, 200);

  for (const id of created) {
    // REST through the proxy reaches the instance holding the session.
    const detail = await http('GET', `${proxy.api}/sessions/${id}`);
    assert.equal(detail.status, 200, `${id}: ${detail.text}`);
    assert.equal(detail.json.id, id);
    const holder = id.startsWith('alpha-') ? alpha : beta;
    assert.equal((await http('GET', `${holder.api}/sessions/${id}`)).status, 200);

    // WebSocket through the proxy: telemetry flows, a command is answered and takes effect.
    const c = await connect(`${proxy.ws}/sessions/${id}/ws`);
    await c.request({ op: 'subscribe', id: 1, topics: ['telemetry'], rate_hz: 60 });
    const first = c.of('telemetry').length;
    await sleep(500);
    assert.ok(c.of('telemetry').length - first >= 10, `${id}: ${c.of('telemetry').length - first} telemetry frames in 0.5 s`);
    const reply = await c.request({ op: 'pause', id: 2 });
    assert.equal(reply.op, 'ack', JSON.stringify(reply));
    await c.wait((m) => m.op === 'telemetry' && m.paused === true, 3000, 'a paused telemetry frame');
    await c.close();
    const after = await http('GET', `${proxy.api}/sessions/${id}`);
    assert.equal(after.json.paused, true, `${id} paused through the proxy`);
  }

  for (const id of created) {
    const del = await http('DELETE', `${proxy.api}/sessions/${id}`);
    assert.ok(del.status === 204 || del.status === 200, `DELETE ${id}: ${del.status} ${del.text}`);
    assert.equal((await http('GET', `${proxy.api}/sessions/${id}`)).status, 404);
  }
  assert.equal((await http('GET', `${alpha.api}/ready`)).status, 200, 'alpha has room again');
});

test('a session id naming no instance is answered by the proxy, not passed on', async () => {
  const r = await http('GET', `${proxy.api}/sessions/gamma-s1`);
  assert.equal(r.status, 404);
  assert.equal(r.json.error.code, 'unknown_instance');
  const health = await http('GET', `${proxy.api}/health`);
  assert.equal(health.status, 200);
  assert.equal(health.json.status, 'ok');
});
