// Shared helpers of the server tests: start a real `graspd serve`, talk HTTP and WebSocket to it,
// validate against api/openapi.yaml and api/asyncapi.yaml.
import { spawn } from 'node:child_process';
import { readFileSync } from 'node:fs';
import net from 'node:net';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import WebSocket from 'ws';
import YAML from 'yaml';
import Ajv2020 from 'ajv/dist/2020.js';
import addFormats from 'ajv-formats';

const here = path.dirname(fileURLToPath(import.meta.url));
export const sourceDir = path.resolve(here, '../..');
export const graspdBin = process.env.GRASPD_BIN ?? path.join(sourceDir, 'build/server/graspd');
export const sceneConfig = process.env.GRASPD_SCENE ?? path.join(here, 'data/scene.json');

// --- the server ----------------------------------------------------------------------------------
export async function startServer(extraArgs = [], env = {}) {
  const args = ['serve', '--host', '127.0.0.1', '--port', '0', '--config', sceneConfig, ...extraArgs];
  const child = spawn(graspdBin, args, { env: { ...process.env, ...env }, stdio: ['ignore', 'pipe', 'pipe'] });
  let out = '', err = '';
  child.stderr.on('data', (d) => { err += d; });
  const url = await new Promise((resolve, reject) => {
    const timer = setTimeout(() => reject(new Error(`graspd serve did not start: ${out} ${err}`)), 15000);
    child.stdout.on('data', (d) => {
      out += d;
      const m = out.match(/listening on (http:\/\/[^/\s]+)\//);
      if (m) { clearTimeout(timer); resolve(m[1]); }
    });
    child.on('exit', (code) => { clearTimeout(timer); reject(new Error(`graspd serve exited ${code}: ${out} ${err}`)); });
  });
  const port = Number(new URL(url).port);
  return {
    url, port, child, api: `${url}/api/v1`, ws: `ws://127.0.0.1:${port}/api/v1`,
    output: () => out, errors: () => err,
    async stop() {
      if (child.exitCode !== null) return child.exitCode;
      const exited = new Promise((r) => child.once('exit', (code) => r(code)));
      child.kill('SIGTERM');
      return exited;
    },
  };
}

// --- HTTP ----------------------------------------------------------------------------------------
export async function http(method, url, { body, headers = {}, raw = false } = {}) {
  const init = { method, headers: { ...headers } };
  if (body !== undefined) {
    init.body = typeof body === 'string' ? body : JSON.stringify(body);
    init.headers['content-type'] ??= 'application/json';
  }
  const res = await fetch(url, init);
  const text = await res.text();
  let json;
  if (!raw) { try { json = JSON.parse(text); } catch { json = undefined; } }
  return { status: res.status, headers: res.headers, text, json };
}

/// A raw HTTP/1.1 request over a socket (no URL normalisation), for path traversal tests.
export function rawRequest(port, requestText) {
  return new Promise((resolve, reject) => {
    const s = net.connect(port, '127.0.0.1');
    let data = '';
    s.on('connect', () => s.write(requestText));
    s.on('data', (d) => { data += d; });
    s.on('end', () => resolve(data));
    s.on('close', () => resolve(data));
    s.on('error', reject);
    setTimeout(() => { s.destroy(); resolve(data); }, 3000);
  });
}
export function parseRaw(response) {
  const status = Number(response.split(' ')[1]);
  const body = response.slice(response.indexOf('\r\n\r\n') + 4);
  let json;
  try { json = JSON.parse(body); } catch { json = undefined; }
  return { status, body, json, head: response.slice(0, response.indexOf('\r\n\r\n')) };
}

// --- WebSocket -----------------------------------------------------------------------------------
/// A client that keeps every message, and waits for ones matching a predicate.
export class Client {
  constructor(url, options = {}, protocols = undefined) {
    this.messages = [];
    this.waiters = [];
    this.ws = new WebSocket(url, protocols, options);
    this.closed = new Promise((resolve) => this.ws.on('close', (code, reason) => resolve({ code, reason: reason.toString() })));
    this.opened = new Promise((resolve, reject) => {
      this.ws.on('open', resolve);
      this.ws.on('error', reject);
      this.ws.on('unexpected-response', (req, res) => {
        let body = '';
        res.on('data', (d) => { body += d; });
        res.on('end', () => reject(Object.assign(new Error(`HTTP ${res.statusCode}`), { status: res.statusCode, body })));
      });
    });
    this.ws.on('message', (data, isBinary) => {
      if (isBinary) return;
      const m = JSON.parse(data.toString());
      m.__received_ns = Number(process.hrtime.bigint());
      this.messages.push(m);
      this.waiters = this.waiters.filter((w) => { if (w.pred(m)) { w.resolve(m); return false; } return true; });
    });
  }
  send(obj) { this.ws.send(typeof obj === 'string' ? obj : JSON.stringify(obj)); }
  wait(pred, timeoutMs = 5000, what = 'message') {
    const found = this.messages.find(pred);
    if (found) return Promise.resolve(found);
    return new Promise((resolve, reject) => {
      const w = { pred, resolve };
      this.waiters.push(w);
      setTimeout(() => { this.waiters = this.waiters.filter((x) => x !== w); reject(new Error(`timeout waiting for ${what}`)); }, timeoutMs);
    });
  }
  /// Sends and waits for the reply with the same id.
  async request(obj, timeoutMs = 5000) {
    this.send(obj);
    return this.wait((m) => m.id === obj.id && m.op !== 'telemetry', timeoutMs, `reply to ${JSON.stringify(obj).slice(0, 80)}`);
  }
  of(op) { return this.messages.filter((m) => m.op === op); }
  close() { this.ws.close(); return this.closed; }
}

export async function connect(url, options = {}, protocols) {
  const c = new Client(url, options, protocols);
  await c.opened;
  await c.wait((m) => m.op === 'hello', 5000, 'hello');
  return c;
}

export const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

// --- schemas -------------------------------------------------------------------------------------
const ajv = new Ajv2020({ strict: false, allErrors: true });
addFormats(ajv);
const openapi = YAML.parse(readFileSync(path.join(sourceDir, 'api/openapi.yaml'), 'utf8'));
const asyncapi = YAML.parse(readFileSync(path.join(sourceDir, 'api/asyncapi.yaml'), 'utf8'));
ajv.addSchema({ ...openapi, $id: 'openapi.yaml' });
ajv.addSchema({ ...asyncapi, $id: 'asyncapi.yaml' });

function strip(value) {
  if (Array.isArray(value)) return value.map(strip);
  if (value && typeof value === 'object') {
    const out = {};
    for (const [k, v] of Object.entries(value)) if (!k.startsWith('__')) out[k] = strip(v);
    return out;
  }
  return value;
}

/// Throws with the validator's errors unless `value` matches `ref` (e.g. 'openapi.yaml#/components/schemas/Health').
export function validate(ref, value) {
  const check = ajv.getSchema(ref);
  if (!check) throw new Error(`no schema ${ref}`);
  if (!check(strip(value))) throw new Error(`${ref}: ${ajv.errorsText(check.errors)}\n${JSON.stringify(strip(value)).slice(0, 600)}`);
  return true;
}
export const rest = (name) => `openapi.yaml#/components/schemas/${name}`;
export const wsSchema = (name) => `asyncapi.yaml#/components/schemas/${name}`;
