// Idle sessions (no clients, no requests) expire after --idle-expiry seconds; a watched one stays.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { startServer, http, connect, sleep } from './helpers.mjs';

test('idle sessions expire, watched ones stay', async () => {
  const server = await startServer(['--idle-expiry', '1']);
  try {
    const idle = (await http('POST', `${server.api}/sessions`, { body: {} })).json.id;
    const watched = (await http('POST', `${server.api}/sessions`, { body: {} })).json.id;
    const c = await connect(`${server.ws}/sessions/${watched}/ws`);
    await sleep(2600);
    assert.equal((await http('GET', `${server.api}/sessions/${idle}`)).status, 404, 'the idle session expired');
    assert.equal((await http('GET', `${server.api}/sessions/${watched}`)).status, 200, 'the watched session stays');
    await c.close();
  } finally {
    assert.equal(await server.stop(), 0);
  }
});
