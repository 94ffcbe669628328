// The push button in a kinematic session chosen by the URL (?physics=none&scenario=hold): the
// hand holds the object, an impulse moves it, eps_contact spikes and the loop closes it again.
// Its own server and browser, so that nothing else draws meanwhile.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { startServer, launchBrowser, openPage, screenshot, getJson, writeFigures } from './helpers.mjs';

let other, browser;
const figures = {};
const g = (page, expr, arg) => page.evaluate(expr, arg);
before(async () => {
  other = await startServer();
  browser = await launchBrowser();
});
after(async () => {
  writeFigures('push', figures);
  await browser?.close();
  await other?.stop();
});

test('the push button makes eps_contact spike and recover (a session chosen by the URL: physics none, hold)', async () => {
  const { page, context, problems } = await openPage(browser, `${other.url}/?physics=none&scenario=hold`, { width: 1000, height: 650 });
  try {
    await page.waitForFunction(() => window.graspd?.connected && window.graspd.lastTelemetry?.t_s > 0.5, null, { timeout: 300000 });
    const id = await g(page, () => window.graspd.sessionId);
    const detail = (await getJson(`${other.api}/sessions/${id}`)).json;
    assert.equal(detail.physics, 'none');
    assert.equal(detail.scenario, 'hold');
    // Session-time samples of eps_contact, from the page's own telemetry.
    await page.evaluate(() => {
      window.__samples = [];
      window.__timer = setInterval(() => { const t = window.graspd.lastTelemetry; window.__samples.push([t.t_s, t.eps.contact]); }, 10);
    });
    const tPush = await g(page, () => window.graspd.lastTelemetry.t_s + 0.3);
    await page.waitForFunction((t) => window.graspd.lastTelemetry.t_s > t, tPush, { timeout: 30000 });
    await page.click('#btn-push');
    await page.waitForFunction(() => window.graspd.messages.some((m) => /impulse/.test(m.text)), null, { timeout: 15000 });
    const tEvent = (await getJson(`${other.api}/sessions/${id}`)).json.recent_events.filter((e) => e.type === 'impulse').at(-1).t_s;
    await page.waitForFunction((t) => window.graspd.lastTelemetry.t_s > t + 1.5, tEvent, { timeout: 60000 });
    const samples = await page.evaluate(() => { clearInterval(window.__timer); return window.__samples; });
    const before = samples.filter(([t]) => t < tEvent).map((s) => s[1]);
    const after = samples.filter(([t]) => t >= tEvent && t < tEvent + 0.5).map((s) => s[1]);
    const end = samples.filter(([t]) => t > tEvent + 1.0).map((s) => s[1]);
    const baseline = Math.max(...before), peak = Math.max(...after), settled = Math.max(...end);
    figures.push = { eps_contact_before: baseline, eps_contact_peak: peak, eps_contact_1s_after: settled, samples: samples.length };
    assert.ok(before.length > 3 && after.length > 3 && end.length > 3, `enough samples: ${before.length}, ${after.length}, ${end.length}`);
    // The default push is a velocity change of 0.3 m/s (0.03 N s on the 0.1 kg sphere): eps_contact
    // rises from about 1e-18 to about 1e-9.
    assert.ok(peak > 1000 * baseline && peak > 1e-12, `eps_contact spikes: ${baseline} -> ${peak}`);
    assert.ok(settled < 0.1 * peak, `and recovers: peak ${peak}, 1 s later ${settled}`);
    await screenshot(page, 'push');
    assert.deepEqual(problems, []);
  } finally {
    await context.close();
  }
});

