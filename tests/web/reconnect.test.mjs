// The connection state is always visible, and the client reconnects by itself: the server goes
// away and comes back on the same port; the old session is gone with it, so the client starts a
// new one (a new server numbers its sessions from s1 again) and names it in the URL.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { startServer, launchBrowser, openPage, screenshot, getJson } from './helpers.mjs';

let server, browser, tab, sessionId;
const g = (page, expr, arg) => page.evaluate(expr, arg);
before(async () => {
  server = await startServer();
  browser = await launchBrowser();
  tab = await openPage(browser, `${server.url}/`, { width: 1100, height: 650 });
  await tab.page.waitForFunction(() => window.graspd?.connected && window.graspd.lastTelemetry, null, { timeout: 300000 });
  sessionId = await g(tab.page, () => window.graspd.sessionId);
});
after(async () => {
  await browser?.close();
  await server?.stop();
});

test('the connection state is visible and the client reconnects when the server comes back', async () => {
  const { page } = tab;
  const port = server.port;
  await server.stop();
  await page.waitForFunction(() => document.getElementById('conn').textContent === 'reconnecting', null, { timeout: 30000 });
  assert.equal(await g(page, () => window.graspd.connected), false);
  await screenshot(page, 'reconnecting');
  server = await startServer({ port });
  // The old session is gone with the old server: the client starts a new one and names it in the URL.
  await page.waitForFunction(() => window.graspd.connected && window.graspd.messages.some((m) => /is gone: starting a new one/.test(m.text)), null, { timeout: 120000 });
  const id = await g(page, () => window.graspd.sessionId);
  assert.equal(new URL(page.url()).searchParams.get('session'), id);
  const detail = await getJson(`${server.api}/sessions/${id}`);
  assert.equal(detail.status, 200, 'the session the page shows exists on the new server');
  assert.equal(detail.json.clients, 1);
  assert.equal(await page.textContent('#conn'), 'connected');
  assert.ok(await g(page, () => window.graspd.messages.some((m) => /gone/.test(m.text))));
});
