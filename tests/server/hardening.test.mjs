// Hostile inputs of issue 16, each answered (status and a JSON error that validates against api/)
// while the server stays up: bytes that are not UTF-8 in the URL, a session id and the Origin;
// requests Beast cannot parse; the connection cap; idle sockets that would hold every slot.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { mkdtempSync, writeFileSync } from 'node:fs';
import net from 'node:net';
import os from 'node:os';
import path from 'node:path';
import { startServer, http, parseRaw, sleep, validate, rest } from './helpers.mjs';

let server, web, id;

/// Sends `bytes` (a Buffer, or a string taken byte for byte as latin1) and collects the answer
/// until the server closes (or `ms` pass).
function rawBytes(port, bytes, ms = 4000) {
  return new Promise((resolve, reject) => {
    const s = net.connect(port, '127.0.0.1');
    const chunks = [];
    const done = () => resolve(Buffer.concat(chunks).toString('utf8'));
    s.on('connect', () => s.write(typeof bytes === 'string' ? Buffer.from(bytes, 'latin1') : bytes));
    s.on('data', (d) => chunks.push(d));
    s.on('close', done);
    s.on('error', (e) => (e.code === 'ECONNRESET' || e.code === 'EPIPE' ? done() : reject(e)));
    setTimeout(() => { s.destroy(); done(); }, ms);
  });
}

async function expectAnswer(bytes, status, code) {
  const text = await rawBytes(server.port, bytes);
  assert.ok(text.length > 0, 'an answer, not a silent close');
  const r = parseRaw(text);
  assert.equal(r.status, status, text.slice(0, 400));
  assert.ok(r.json, `a JSON body: ${r.body.slice(0, 200)}`);
  validate(rest('Error'), r.json);
  if (code) assert.equal(r.json.error.code, code, r.body);
  return r;
}

before(async () => {
  web = mkdtempSync(path.join(os.tmpdir(), 'graspd-web-'));
  writeFileSync(path.join(web, 'index.html'), '<!doctype html><title>graspd</title>');
  server = await startServer(['--web', web]);
  id = (await http('POST', `${server.api}/sessions`, { body: {} })).json.id;
});
after(async () => {
  const code = await server.stop();
  assert.equal(code, 0, `graspd serve exited ${code}: ${server.errors().slice(-2000)}`);
});

async function alive() {
  const h = await http('GET', `${server.api}/health`);
  assert.equal(h.status, 200);
}

// --- bytes that are not UTF-8 echoed in an error ------------------------------------------------
const close = 'Connection: close\r\n';
test('GET /%ff of the static client: 404 with valid JSON, server up', async () => {
  const r = await expectAnswer(`GET /%ff HTTP/1.1\r\nHost: x\r\n${close}\r\n`, 404, 'not_found');
  assert.match(r.json.error.message, /\\xff/);
  await alive();
});
test('GET of a raw 0xff byte in the path', async () => {
  const r = await expectAnswer(`GET /\xff\xfe HTTP/1.1\r\nHost: x\r\n${close}\r\n`, 404, 'not_found');
  assert.match(r.json.error.message, /\\xff\\xfe/);
  await alive();
});
test('WebSocket upgrade to /api/v1/sessions/%ff/ws and /\\xff/ws: 404 with valid JSON', async () => {
  const up = 'Upgrade: websocket\r\nConnection: Upgrade\r\nSec-WebSocket-Version: 13\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n';
  await expectAnswer(`GET /api/v1/sessions/%ff/ws HTTP/1.1\r\nHost: x\r\n${up}\r\n`, 404, 'unknown_session');
  const r = await expectAnswer(`GET /api/v1/sessions/\xff/ws HTTP/1.1\r\nHost: x\r\n${up}\r\n`, 404, 'unknown_session');
  assert.match(r.json.error.message, /\\xff/);
  await alive();
});
test('WebSocket upgrade with Origin: http://\\xff: 403 with valid JSON', async () => {
  const up = 'Upgrade: websocket\r\nConnection: Upgrade\r\nSec-WebSocket-Version: 13\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n';
  const r = await expectAnswer(`GET /api/v1/sessions/${id}/ws HTTP/1.1\r\nHost: x\r\nOrigin: http://\xff\r\n${up}\r\n`, 403, 'forbidden_origin');
  assert.match(r.json.error.message, /\\xff/);
  await alive();
});
test('REST POST with Origin: http://\\xff: 403 with valid JSON', async () => {
  const body = '{"op":"pause"}';
  await expectAnswer(`POST /api/v1/sessions/${id}/commands HTTP/1.1\r\nHost: x\r\nOrigin: http://\xff\r\nContent-Type: application/json\r\nContent-Length: ${body.length}\r\n${close}\r\n${body}`, 403, 'forbidden_origin');
});
test('a 39-character id followed by é (cut in half at 40 bytes): 400 bad_id with valid JSON', async () => {
  const idText = 's' + '1'.repeat(38);
  const r = await expectAnswer(Buffer.concat([Buffer.from(`GET /api/v1/sessions/${idText}`), Buffer.from('é'), Buffer.from(` HTTP/1.1\r\nHost: x\r\n${close}\r\n`)]), 400, 'bad_id');
  assert.ok(r.json.error.message.includes(idText));
  const r2 = await expectAnswer(Buffer.concat([Buffer.from('GET /api/v1/sessions/s1'), Buffer.from([0xc3]), Buffer.from(` HTTP/1.1\r\nHost: x\r\n${close}\r\n`)]), 400, 'bad_id');
  assert.match(r2.json.error.message, /\\xc3/);
  await alive();
});
test('REST: unknown API path with 0xff: 404 with valid JSON', async () => {
  await expectAnswer(`GET /api/v1/\xff HTTP/1.1\r\nHost: x\r\n${close}\r\n`, 404, 'not_found');
  await expectAnswer(`GET /api/\xff HTTP/1.1\r\nHost: x\r\n${close}\r\n`, 404, 'not_found');
});

// --- requests the parser refuses ------------------------------------------------------------------
const cases = [
  ['conflicting Content-Length', 'POST /api/v1/sessions HTTP/1.1\r\nHost: x\r\nContent-Length: 2\r\nContent-Length: 5\r\n\r\n{}', 400],
  ['negative Content-Length', 'POST /api/v1/sessions HTTP/1.1\r\nHost: x\r\nContent-Length: -1\r\n\r\n{}', 400],
  ['duplicate Transfer-Encoding', 'POST /api/v1/sessions HTTP/1.1\r\nHost: x\r\nTransfer-Encoding: chunked\r\nTransfer-Encoding: chunked\r\n\r\n2\r\n{}\r\n0\r\n\r\n', 400],
  ['huge chunk size', 'POST /api/v1/sessions HTTP/1.1\r\nHost: x\r\nTransfer-Encoding: chunked\r\n\r\nffffffffffffffffff\r\n{}', null],
  ['chunk beyond the body limit', 'POST /api/v1/sessions HTTP/1.1\r\nHost: x\r\nTransfer-Encoding: chunked\r\n\r\nfffffff\r\n{}', 413],
  ['100 KB URL', `GET /${'a'.repeat(100 * 1024)} HTTP/1.1\r\nHost: x\r\n\r\n`, 414],
  ['100 KB header', `GET / HTTP/1.1\r\nHost: x\r\nX-Big: ${'b'.repeat(100 * 1024)}\r\n\r\n`, 431],
  ['5000 headers', `GET / HTTP/1.1\r\nHost: x\r\n${Array.from({ length: 5000 }, (_, i) => `X-H${i}: v\r\n`).join('')}\r\n`, 431],
  ['HTTP/9.9', 'GET / HTTP/9.9\r\nHost: x\r\n\r\n', 505],
  ['HTTP/2 preface', 'PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n', 505],
  ['bare LF', 'GET / HTTP/1.1\nHost: x\n\n', 400],
  ['NUL in the request line', 'GET /\0 HTTP/1.1\r\nHost: x\r\n\r\n', 400],
  ['garbage', '\x16\x03\x01\x02\x00\x01\x00\x01\xfc\x03\x03 TLS hello\r\n\r\n', 400],
  ['body larger than announced limit', `POST /api/v1/sessions HTTP/1.1\r\nHost: x\r\nContent-Length: 99999999\r\n\r\n`, 413],
];
for (const [name, bytes, status] of cases) {
  test(`unparsable request: ${name} -> ${status ?? '400 or 413'} with a JSON error`, async () => {
    const text = await rawBytes(server.port, bytes);
    assert.ok(text.length > 0, 'an answer, not a silent close');
    const r = parseRaw(text);
    if (status) assert.equal(r.status, status, text.slice(0, 300));
    else assert.ok(r.status === 400 || r.status === 413, text.slice(0, 300));
    validate(rest('Error'), r.json);
    assert.match(r.head, /connection: close/i);
    await alive();
  });
}

test('the access log has a line per answer', async () => {
  await http('GET', `${server.api}/health`);
  await sleep(100);
  assert.match(server.errors(), /\[info\] access 127\.0\.0\.1:\d+ "GET \/api\/v1\/health" 200 \d+/);
});

test('GET /api/v1/health carries the version of graspd --version', async () => {
  const h = await http('GET', `${server.api}/health`);
  assert.match(h.json.version, /^\d+\.\d+\.\d+$/);
});

// --- the connection cap and idle sockets -----------------------------------------------------------
test('beyond the connection cap: 503 with Retry-After; idle sockets are closed after the header timeout', async () => {
  const small = await startServer(['--max-connections', '8', '--header-timeout', '1']);
  try {
    const idle = [];
    for (let i = 0; i < 8; ++i) {
      const s = net.connect(small.port, '127.0.0.1');
      await new Promise((r) => s.on('connect', r));
      s.on('error', () => {});
      idle.push(s);
    }
    await sleep(100);
    const text = await new Promise((resolve) => {
      const s = net.connect(small.port, '127.0.0.1');
      let data = '';
      s.on('connect', () => s.write('GET /api/v1/health HTTP/1.1\r\nHost: x\r\n\r\n'));
      s.on('data', (d) => { data += d; });
      s.on('close', () => resolve(data));
      s.on('error', () => resolve(data));
    });
    const r = parseRaw(text);
    assert.equal(r.status, 503, text);
    assert.match(r.head, /retry-after: \d+/i);
    validate(rest('Error'), r.json);
    assert.equal(r.json.error.code, 'capacity');
    // The idle sockets are closed by the server within the header timeout (1 s here)...
    const closedAt = await Promise.all(idle.map((s) => new Promise((res) => {
      const t0 = Date.now();
      s.on('close', () => res(Date.now() - t0));
      setTimeout(() => res(Infinity), 4000);
    })));
    assert.ok(closedAt.every((ms) => ms < 3000), `idle sockets closed after ${closedAt} ms`);
    // ...and a new client gets in.
    const h = await http('GET', `${small.api}/health`);
    assert.equal(h.status, 200);
  } finally {
    await small.stop();
  }
});
