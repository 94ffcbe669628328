// The server serves the API specifications it implements, byte for byte those of api/.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import path from 'node:path';
import YAML from 'yaml';
import { http, sourceDir, startServer } from './helpers.mjs';

test('GET /api/v1/openapi.yaml and /api/v1/asyncapi.yaml serve the files of api/', async () => {
  const server = await startServer([]);
  try {
    for (const name of ['openapi.yaml', 'asyncapi.yaml']) {
      const r = await http('GET', `${server.api}/${name}`, { raw: true });
      assert.equal(r.status, 200);
      assert.equal(r.headers.get('content-type'), 'application/yaml');
      assert.equal(r.text, readFileSync(path.join(sourceDir, 'api', name), 'utf8'));
      assert.ok(YAML.parse(r.text).info.title.startsWith('graspd'));
    }
    const paths = YAML.parse(readFileSync(path.join(sourceDir, 'api/openapi.yaml'), 'utf8')).paths;
    for (const p of ['/recordings', '/recordings/{name}', '/sessions/{id}/recordings', '/openapi.yaml', '/asyncapi.yaml'])
      assert.ok(paths[p], `api/openapi.yaml documents ${p}`);
    assert.equal((await http('POST', `${server.api}/openapi.yaml`)).status, 405);
  } finally {
    await server.stop();
  }
});
