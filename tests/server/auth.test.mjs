// Token auth: REST header, WebSocket subprotocol or query; read-only watchers; non-loopback refused without a token.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { spawnSync } from 'node:child_process';
import { startServer, http, connect, Client, validate, rest, wsSchema, graspdBin, sceneConfig } from './helpers.mjs';

let server;
const token = 'test-token-42';
before(async () => { server = await startServer([], { GRASPD_TOKEN: token }); });
after(async () => { await server.stop(); });

test('mutating REST calls need the token', async () => {
  const none = await http('POST', `${server.api}/sessions`, { body: {} });
  assert.equal(none.status, 401);
  validate(rest('Error'), none.json);
  assert.equal(none.json.error.code, 'unauthorized');
  const wrong = await http('POST', `${server.api}/sessions`, { body: {}, headers: { authorization: 'Bearer nope' } });
  assert.equal(wrong.status, 401);
  const ok = await http('POST', `${server.api}/sessions`, { body: {}, headers: { authorization: `Bearer ${token}` } });
  assert.equal(ok.status, 201);
  const read = await http('GET', `${server.api}/sessions/${ok.json.id}`);
  assert.equal(read.status, 200, 'reads stay open');
});

test('WebSocket: token by subprotocol or query controls; none watches; a wrong one is refused', async () => {
  const id = (await http('GET', `${server.api}/sessions`)).json.sessions[0].id;
  const url = `${server.ws}/sessions/${id}/ws`;
  const bySub = await connect(url, {}, ['graspd.v1', `graspd.token.${token}`]);
  assert.equal(bySub.messages[0].role, 'control');
  assert.equal(bySub.ws.protocol, 'graspd.v1');
  assert.equal((await bySub.request({ op: 'pause', id: 1 })).op, 'ack');
  const byQuery = await connect(`${url}?token=${token}`);
  assert.equal(byQuery.messages[0].role, 'control');
  const watcher = await connect(url);
  assert.equal(watcher.messages[0].role, 'watch');
  const refused = await watcher.request({ op: 'resume', id: 2 });
  validate(wsSchema('ErrorMessage'), refused);
  assert.equal(refused.error.code, 'forbidden');
  const wrong = new Client(`${url}?token=bad`);
  const err = await wrong.opened.then(() => null, (e) => e);
  assert.equal(err?.status, 401);
  for (const c of [bySub, byQuery, watcher]) await c.close();
});

test('binding a non-loopback address without a token is refused', () => {
  const env = { ...process.env };
  delete env.GRASPD_TOKEN;
  const r = spawnSync(graspdBin, ['serve', '--host', '0.0.0.0', '--port', '0', '--config', sceneConfig], { env, encoding: 'utf8', timeout: 10000 });
  assert.equal(r.status, 2);
  assert.match(r.stderr, /without a token/);
});
