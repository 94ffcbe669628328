// Mesh files: hello names a URL for every mesh object; GET serves the file the model loaded, by
// name only (no path from the client reaches the file system).
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

process.env.GRASPD_SCENE = path.join(path.dirname(fileURLToPath(import.meta.url)), 'data/mesh_scene.json');
const { startServer, http, connect, validate, rest, wsSchema } = await import('./helpers.mjs');

let server;
before(async () => { server = await startServer(); });
after(async () => { await server.stop(); });

test('hello gives mesh objects a URL that serves their file', async () => {
  const created = await http('POST', `${server.api}/sessions`, { body: {} });
  assert.equal(created.status, 201);
  const c = await connect(`${server.ws}/sessions/${created.json.id}/ws`);
  const hello = c.of('hello')[0];
  validate(wsSchema('Hello'), hello);
  const rock = hello.scene.objects.find((o) => o.name === 'rock');
  const ball = hello.scene.objects.find((o) => o.name === 'ball');
  assert.equal(rock.mesh_url, '/api/v1/meshes/objects/rock');
  assert.equal(ball.mesh_url, undefined, 'primitives have no mesh file');
  const res = await fetch(`${server.url}${rock.mesh_url}`);
  assert.equal(res.status, 200);
  assert.equal(res.headers.get('content-type'), 'application/octet-stream');
  const body = await res.text();
  assert.ok(body.startsWith('ply'), 'the PLY file itself');
  await c.close();
});

test('unknown meshes and paths are errors that name them', async () => {
  const ball = await http('GET', `${server.api}/meshes/objects/ball`);
  assert.equal(ball.status, 404);
  validate(rest('Error'), ball.json);
  assert.match(ball.json.error.message, /ball/);
  for (const p of ['/meshes/objects/..%2F..%2Fetc%2Fpasswd', '/meshes/objects/../../etc/passwd', '/meshes/links/0/0', '/meshes/links/x/0']) {
    const r = await http('GET', `${server.api}${p}`);
    assert.equal(r.status, 404, p);
    validate(rest('Error'), r.json);
  }
  const post = await http('POST', `${server.api}/meshes/objects/rock`, { body: {} });
  assert.equal(post.status, 405);
});
