// Close-up screenshots of a physical session at given session times, taken with the browser
// client (Debian chromium, playwright-core from web/node_modules), for looking at a grasp:
//   node scripts/closeups.mjs OBJECT TIMES VIEWS [OUT_DIR]
//   node scripts/closeups.mjs box 0.7,1.5,3 side,front,top,back build/closeups
// PARAMS='{"grip.force_N": 5}' sets session parameters. The session is paused and stepped to each
// time, so the pictures are of the same run whatever the machine's load.
import { mkdirSync } from 'node:fs';
import { startServer, launchBrowser, openPage, sleep } from '../tests/web/helpers.mjs';
const [object = 'box', times = '0.7,1.5,3', views = 'side', outDir = 'build/closeups'] = process.argv.slice(2);
mkdirSync(outDir, { recursive: true });
const params = JSON.parse(process.env.PARAMS ?? '{}');
const server = await startServer();
const browser = await launchBrowser();
const post = (u, b) => fetch(u, { method: 'POST', headers: { 'content-type': 'application/json' }, body: JSON.stringify(b) }).then((r) => r.json());
try {
  const s = await post(`${server.api}/sessions`, { scenario: 'lift', object, physics: 'ode', params });
  if (!s.id) throw new Error(`session not created: ${JSON.stringify(s)}`);
  const id = s.id;
  await post(`${server.api}/sessions/${id}/commands`, { op: 'pause' });
  await sleep(300);
  let d;
  const { page } = await openPage(browser, `${server.url}/?session=${id}`, { width: 900, height: 700 });
  await page.waitForFunction(() => window.graspd?.connected && window.graspd.lastTelemetry, null, { timeout: 120000 });
  await page.evaluate(() => { const root = document.getElementById('panel'); if (!root.classList.contains('lil-closed')) root.querySelector(':scope > .lil-title').click(); });
  for (const t of times.split(',').map(Number)) {
    d = await (await fetch(`${server.api}/sessions/${id}`)).json();
    const n = Math.round((t - d.t_s) * 1000);
    if (n > 0) await post(`${server.api}/sessions/${id}/commands`, { op: 'step', n });
    await page.waitForFunction((tt) => window.graspd.lastTelemetry.t_s >= tt - 0.0015, t, { timeout: 120000 });
    await sleep(500);
    const o = (await page.evaluate(() => window.graspd.lastTelemetry.object.p));
    const cams = { side: [o[0], o[1] - 0.28, o[2] + 0.06], front: [o[0] + 0.28, o[1], o[2] + 0.06], top: [o[0] + 0.02, o[1] - 0.02, o[2] + 0.35], back: [o[0] - 0.2, o[1] - 0.2, o[2] + 0.15] };
    for (const v of views.split(',')) {
      await page.evaluate(([p, tg]) => window.graspd.setCamera(p, tg), [cams[v], [o[0], o[1], o[2] + 0.02]]);
      await sleep(300);
      await page.screenshot({ path: `${outDir}/${object}-${t}-${v}.png` });
      console.log(`${outDir}/${object}-${t}-${v}.png`);
    }
  }
} finally {
  await browser.close();
  await server.stop();
}
