// The browser client end to end: headless Debian chromium (playwright-core) against a real
// `graspd serve --web web/dist`. Screenshots go to build/screenshots (GRASPD_SCREENSHOTS);
// the measured frame rate to $GRASPD_WEB_FIGURES (default build/web_figures.json).
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { mkdirSync, readFileSync } from 'node:fs';
import path from 'node:path';
import { startServer, launchBrowser, openPage, screenshot, getJson, sleep, until, screenshotDir, writeFigures } from './helpers.mjs';

let server, browser, tab, sessionId;
const figures = {};

before(async () => {
  server = await startServer();
  browser = await launchBrowser();
});
after(async () => {
  writeFigures('client', figures);
  await browser?.close();
  await server?.stop();
});

const g = (page, expr, arg) => page.evaluate(expr, arg);
const telemetry = (page) => g(page, () => window.graspd.lastTelemetry);
/// Opens or closes the whole panel (its root title), so that it does not cover the object.
async function setPanelOpen(page, open) {
  await page.evaluate((o) => {
    const root = document.getElementById('panel');
    if (root.classList.contains('lil-closed') === o) root.querySelector(':scope > .lil-title').click();
  }, open);
  await page.waitForFunction((o) => document.getElementById('panel').classList.contains('lil-closed') !== o, open);
}
const serverSnapshot = async () => (await getJson(`${server.api}/sessions/${sessionId}`)).json;

test('the page opens a physical session by default, names it in the URL, and connects without console errors', async () => {
  const first = await openPage(browser, `${server.url}/`, { width: 1000, height: 650 });
  // A failure here must not leave this page rendering (software GL) under the next tests.
  try {
    const { page, problems } = first;
    await page.waitForFunction(() => window.graspd?.connected && window.graspd.lastTelemetry, null, { timeout: 300000 });
    const id = await g(page, () => window.graspd.sessionId);
    assert.match(id, /^s[0-9]+$/);
    assert.equal(new URL(page.url()).searchParams.get('session'), id);
    const detail = (await getJson(`${server.api}/sessions/${id}`)).json;
    assert.equal(detail.physics, 'ode', 'the browser default is the physical world');
    assert.equal(detail.scenario, 'lift');
    assert.equal(await page.textContent('#conn'), 'connected');
    assert.equal(await page.textContent('#session'), id);
    await sleep(1500);
    await screenshot(page, 'physical');
    // Esc is the emergency stop of a physical session: FAULT, then recover.
    await page.waitForFunction(() => window.graspd.lastTelemetry.safety?.state === 'ACTIVE', null, { timeout: 60000 });
    await page.keyboard.press('Escape');
    await page.waitForFunction(() => window.graspd.lastTelemetry.safety.state === 'FAULT', null, { timeout: 60000 });
    // The header follows the telemetry at the frame rate (seconds per frame with software GL on a
    // busy machine): wait for it to show the fault rather than read it once.
    await page.waitForFunction(() => /FAULT/.test(document.getElementById('safety').textContent), null, { timeout: 60000 });
    assert.match(await page.textContent('#safety'), /FAULT/);
    await page.click('#btn-recover');
    await page.waitForFunction(() => window.graspd.lastTelemetry.safety.state !== 'FAULT', null, { timeout: 60000 });
    assert.deepEqual(problems, []);
    await fetch(`${server.api}/sessions/${id}`, { method: 'DELETE' });
  } finally {
    await first.context.close();
  }
});

// The other tests drive a kinematic session (?physics=none&scenario=hold: the hand holds the
// object on the table): what they check does not depend on the state of a physical world.
test('a session of the kind the URL asks for', async () => {
  tab = await openPage(browser, `${server.url}/?physics=none&scenario=hold`, { width: 1280, height: 720 });
  const { page, problems } = tab;
  await page.waitForFunction(() => window.graspd?.connected && window.graspd.lastTelemetry, null, { timeout: 300000 });
  sessionId = await g(page, () => window.graspd.sessionId);
  const detail = await serverSnapshot();
  assert.equal(detail.physics, 'none');
  assert.equal(detail.scenario, 'hold');
  assert.deepEqual(problems, []);
});

test('the world is drawn: pixels of the robot and the object differ from the background', async () => {
  const { page } = tab;
  // The hand has approached (session time: a loaded machine runs the loop slower than real time).
  await page.waitForFunction(() => window.graspd.lastTelemetry.t_s > 0.5, null, { timeout: 60000 });
  await page.waitForFunction((f) => window.graspd.frames > f + 2, await g(page, () => window.graspd.frames), { timeout: 60000 });
  const hello = await g(page, () => window.graspd.hello);
  const object = hello.scene.object;
  const palm = hello.scene.robot.palm_link;
  const points = await g(page, ([o, p]) => {
    const view = document.getElementById('view3d').getBoundingClientRect();
    const grid = [];
    for (let i = 0; i < 48; ++i) for (let j = 0; j < 27; ++j) grid.push({ x: view.left + (i + 0.5) * view.width / 48, y: view.top + (j + 0.5) * view.height / 27 });
    return { object: window.graspd.screenPositionOf(o), palm: window.graspd.screenPositionOf(p), base: window.graspd.screenPositionOf(window.graspd.hello.scene.robot.links[0].name), grid, view: { w: view.width, h: view.height } };
  }, [object, palm]);
  assert.ok(points.object && points.palm, `the object and the palm are on screen: ${JSON.stringify([points.object, points.palm])}`);
  const px = await g(page, (pts) => window.graspd.pixelsAt(pts), [points.object, points.palm, points.base, ...points.grid]);
  const background = [0x1d, 0x21, 0x27];
  const dist = (a, b) => Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
  const [objPx, palmPx, basePx, ...gridPx] = px;
  assert.ok(dist(objPx, background) > 40, `object pixel ${objPx} is not background`);
  assert.ok(dist(palmPx, background) > 40, `palm pixel ${palmPx} is not background`);
  assert.ok(dist(basePx, background) > 40, `arm base pixel ${basePx} is not background`);
  // The object's colour (sphere #d08a3c: orange, red > green > blue) shows around its centre.
  const objColour = hello.scene.objects.find((o) => o.name === object).color;
  figures.object_pixel = objPx.slice(0, 3);
  figures.object_colour = objColour;
  const drawn = gridPx.filter((p) => dist(p, background) > 30).length / gridPx.length;
  figures.view_non_background_share = +drawn.toFixed(3);
  assert.ok(drawn > 0.1, `only ${(drawn * 100).toFixed(1)} % of the view is drawn`);
  await screenshot(page, 'world');
});

test('the plots advance at display rate', async () => {
  const { page } = tab;
  const state = () => g(page, () => ({ t: window.graspd.plots.lastTimes(), r: window.graspd.plots.redraws, c: window.graspd.plots.redrawCounts() }));
  const a = await state();
  await sleep(4000);
  // On a loaded machine a software-GL frame can take seconds, and a slow frame redraws two plots
  // (round robin): wait until every plot had its turn.
  const b = await until(async () => {
    const s = await state();
    return Object.keys(a.c).every((id) => s.c[id] > a.c[id]) ? s : null;
  }, 120000, 'every plot to be redrawn');
  // A kinematic session has no arm-joint plot (the arm does not move there).
  const ids = await g(page, () => window.graspd.plots.ids());
  assert.deepEqual(ids, ['fig12', 'components', 'distances', 'fingers', 'timing']);
  for (const id of ids) {
    assert.ok(b.t[id] > a.t[id], `plot ${id} advanced (${a.t[id]} -> ${b.t[id]})`);
    assert.ok(b.c[id] > a.c[id], `plot ${id} was redrawn (${a.c[id]} -> ${b.c[id]})`);
  }
  assert.ok(b.r - a.r >= 5, `plots redrawn: ${b.r - a.r}`);
  const legend = await page.locator('[data-plot="fig12"] .u-legend .u-series:nth-child(2) .u-value').textContent();
  assert.match(legend, /e[-+][0-9]+/, `the legend shows the newest eps_grasp: ${legend}`);
  assert.equal(await page.locator('.plot canvas').count() >= 5, true);
  // Pausing the plots freezes them; the session goes on.
  await page.click('#btn-plots');
  const f1 = await g(page, () => window.graspd.plots.lastTimes().fig12);
  const shown1 = await g(page, () => window.graspd.plots.latestValues());
  await sleep(1000);
  const shown2 = await g(page, () => window.graspd.plots.latestValues());
  assert.deepEqual(shown2, shown1, 'a paused plot shows the same data');
  assert.ok((await g(page, () => window.graspd.plots.lastTimes().fig12)) > f1, 'the buffers keep filling');
  await page.click('#btn-plots');
  assert.equal(await g(page, () => window.graspd.plots.paused), false);
});

test('a second tab joins the same session by its URL', async () => {
  // A loaded machine with software GL starts a second page slowly (tens of seconds): wait long.
  const second = await openPage(browser, tab.page.url(), { width: 900, height: 600 });
  await second.page.waitForFunction(() => window.graspd?.connected && window.graspd.lastTelemetry, null, { timeout: 180000 });
  assert.equal(await g(second.page, () => window.graspd.sessionId), sessionId);
  // The same session: a pause from the second tab is seen by the first.
  await second.page.evaluate(() => window.graspd.send({ op: 'pause' }));
  await tab.page.waitForFunction(() => window.graspd.lastTelemetry.paused === true, null, { timeout: 60000 });
  await tab.page.evaluate(() => window.graspd.send({ op: 'resume' }));
  await second.page.waitForFunction(() => window.graspd.lastTelemetry.paused === false, null, { timeout: 60000 });
  const detail = await serverSnapshot();
  assert.equal(detail.clients, 2);
  // A change made in one tab is reflected in the other.
  await tab.page.evaluate(() => window.graspd.send({ op: 'set_params', params: { 'tactile.noise_N': 0.07 } }));
  await second.page.waitForFunction(() => window.graspd.params['tactile.noise_N'] === 0.07, null, { timeout: 60000 });
  assert.deepEqual(second.problems, []);
  await second.context.close();
});

test('Ctrl+drag with the mouse pulls the object (seen in the server telemetry) and shows the force', async () => {
  const { page } = tab;
  const hello = await g(page, () => window.graspd.hello);
  // From the scenario's start: the object rests on the table in view.
  const tBefore = (await telemetry(page)).t_s;
  await page.evaluate(() => window.graspd.send({ op: 'reset' }));
  await page.waitForFunction((b) => window.graspd.lastTelemetry.t_s < b - 0.2, tBefore, { timeout: 60000 });
  await page.waitForFunction(() => window.graspd.lastTelemetry.t_s > 0.3, null, { timeout: 60000 });
  await setPanelOpen(page, false);
  const before = (await serverSnapshot()).snapshot.object.p;
  const at = await g(page, (o) => window.graspd.screenPositionOf(o), hello.scene.object);
  await page.mouse.move(at.x, at.y);
  await page.keyboard.down('Control');
  await page.mouse.down();
  await until(() => g(page, () => window.graspd.lastTelemetry.drag.active), 60000, 'the drag to start');
  await page.evaluate(() => {
    window.__dragMax = 0;
    window.__dragLabel = '';
    window.__dragTimer = setInterval(() => {
      const f = window.graspd.lastTelemetry.drag.force_N;
      window.__dragMax = Math.max(window.__dragMax, Math.hypot(f[0], f[1], f[2]));
      const l = [...document.querySelectorAll('.label')].find((e) => e.style.display !== 'none' && /drag/.test(e.textContent));
      if (l) window.__dragLabel = l.textContent;
    }, 20);
  });
  for (let i = 1; i <= 20; ++i) {
    await page.mouse.move(at.x + 6 * i, at.y - 3 * i);
    await sleep(50);
  }
  const t0 = (await serverSnapshot()).snapshot.t_s;
  await until(async () => (await serverSnapshot()).snapshot.t_s > t0 + 0.5, 60000, '0.5 s of session time');
  const during = await serverSnapshot();
  assert.equal(during.snapshot.drag.active, true);
  const { max, label } = await page.evaluate(() => { clearInterval(window.__dragTimer); return { max: window.__dragMax, label: window.__dragLabel }; });
  figures.drag_force_max_N = +max.toFixed(3);
  assert.ok(max > 0.01, `the spring pulled: at most ${max} N`);
  assert.match(label, /drag [0-9.]+ N/, 'the force is shown with its magnitude');
  await screenshot(page, 'drag');
  await page.mouse.up();
  await page.keyboard.up('Control');
  const moved = during.snapshot.object.p;
  const d = Math.hypot(moved[0] - before[0], moved[1] - before[1], moved[2] - before[2]);
  figures.drag_object_moved_m = +d.toFixed(4);
  assert.ok(d > 0.01, `the object moved ${d.toFixed(4)} m`);
  await until(async () => !(await serverSnapshot()).snapshot.drag.active, 60000, 'the drag to end');
});

test('the panel changes a parameter on the server, and shows the value the server reports', async () => {
  const { page } = tab;
  const key = 'planner.gamma_c';
  await setPanelOpen(page, true);
  // The folder starts closed: open it by its title.
  await page.evaluate(() => [...document.querySelectorAll('#panel .lil-title')].find((e) => e.textContent.trim() === 'Gains').click());
  const input = page.locator(`[data-key="${key}"] input`).first();
  await input.scrollIntoViewIfNeeded();
  await input.fill('123');
  await input.press('Enter');
  await until(async () => (await serverSnapshot()).params[key] === 123, 60000, `${key} on the server`);
  await page.waitForFunction((k) => window.graspd.serverParams[k] === 123, key, { timeout: 60000 });
  // A change made elsewhere (REST) is reflected in the panel.
  const res = await fetch(`${server.api}/sessions/${sessionId}/commands`, {
    method: 'POST', headers: { 'content-type': 'application/json' },
    body: JSON.stringify({ op: 'set_params', params: { [key]: 77 } }),
  });
  assert.equal(res.status, 202);
  await page.waitForFunction((k) => window.graspd.params[k] === 77, key, { timeout: 60000 });
  await page.waitForFunction((k) => document.querySelector(`[data-key="${k}"] input`).value === '77', key, { timeout: 60000 });
});

test('keyboard: space pauses and resumes, the right arrow steps, Backspace resets', async () => {
  const { page } = tab;
  await page.locator('#view3d').click({ position: { x: 20, y: 20 } });
  await page.keyboard.press('Space');
  await page.waitForFunction(() => window.graspd.lastTelemetry.paused === true, null, { timeout: 60000 });
  await sleep(300);
  const t0 = (await telemetry(page)).tick;
  await page.keyboard.press('ArrowRight');
  await page.waitForFunction((t) => window.graspd.lastTelemetry.tick === t + 1, t0, { timeout: 60000 });
  await page.keyboard.press('Shift+ArrowRight');
  await page.waitForFunction((t) => window.graspd.lastTelemetry.tick === t + 101, t0, { timeout: 60000 });
  await page.keyboard.press('Space');
  await page.waitForFunction(() => window.graspd.lastTelemetry.paused === false, null, { timeout: 60000 });
  await page.waitForFunction(() => window.graspd.lastTelemetry.t_s > 1.5, null, { timeout: 60000 });
  const before = (await telemetry(page)).t_s;
  await page.keyboard.press('Backspace');
  await page.waitForFunction((b) => window.graspd.lastTelemetry.t_s < b - 1, before, { timeout: 60000 });
  // Speed: slow motion through the select.
  await page.selectOption('#speed', '0.25');
  await page.waitForFunction(() => window.graspd.lastTelemetry.time_scale === 0.25, null, { timeout: 60000 });
  await page.selectOption('#speed', '1');
  await page.waitForFunction(() => window.graspd.lastTelemetry.time_scale === 1, null, { timeout: 60000 });
});

test('Shift+click applies an impulse at the clicked point; move object teleports it', async () => {
  const { page } = tab;
  const resets = async () => (await serverSnapshot()).recent_events.filter((e) => e.type === 'reset').length;
  const r0 = await resets();
  await page.click('#btn-reset');
  await until(async () => (await resets()) > r0, 60000, 'the reset button to reset the session');
  await page.waitForFunction(() => window.graspd.lastTelemetry.t_s > 0.8, null, { timeout: 60000 });
  const hello = await g(page, () => window.graspd.hello);
  await setPanelOpen(page, false);
  const count0 = (await telemetry(page)).disturbance.count;
  const at = await g(page, (o) => window.graspd.screenPositionOf(o), hello.scene.object);
  await page.keyboard.down('Shift');
  await page.mouse.click(at.x, at.y);
  await page.keyboard.up('Shift');
  await page.waitForFunction(() => window.graspd.messages.some((m) => /^[0-9.]+ s: impulse/.test(m.text)), null, { timeout: 60000 });
  const recent = (await serverSnapshot()).recent_events.filter((e) => e.type === 'impulse');
  assert.ok(recent.length >= 1);
  const v = recent.at(-1).values;
  // The panel's Shift+click Δv times the object's mass.
  const { click_dv_mps } = await g(page, () => window.graspd.disturbances);
  const mass = hello.scene.objects.find((o) => o.name === hello.scene.object).mass_kg;
  assert.ok(Math.abs(Math.hypot(v[0], v[1], v[2]) - mass * click_dv_mps) < 1e-9, `the panel's ${click_dv_mps} m/s × ${mass} kg: ${v}`);
  assert.ok((await telemetry(page)).disturbance.count >= count0);
  // The button's own handler, and the object position it started from, in one task of the page.
  const p0 = await page.evaluate(() => { const p = window.graspd.lastTelemetry.object.p; document.getElementById('btn-move').click(); return p; });
  await page.waitForFunction(() => window.graspd.messages.some((m) => /object moved/.test(m.text)), null, { timeout: 60000 });
  const moved = (await serverSnapshot()).recent_events.filter((e) => e.type === 'object_moved').at(-1).values;
  assert.ok(Math.abs(moved[1] - (p0[1] + 0.03)) < 1e-6 && Math.abs(moved[0] - p0[0]) < 1e-6, `moved by the panel's dy: ${p0} -> ${moved}`);
});

test('CSV export through the REST endpoint', async () => {
  const { page } = tab;
  const [download] = await Promise.all([page.waitForEvent('download'), page.click('#btn-csv')]);
  const file = path.join(screenshotDir, 'export.csv');
  mkdirSync(screenshotDir, { recursive: true });
  await download.saveAs(file);
  const text = readFileSync(file, 'utf8');
  const lines = text.trim().split('\n');
  assert.match(lines[0], /^t,eps_grasp,eps_contact,/);
  assert.ok(lines.length > 500, `${lines.length} rows at 1 kHz`);
});

test('frame rate in headless chromium with the 3D view and all plots running', async () => {
  const { page } = tab;
  const r = await page.evaluate(async () => {
    const f0 = window.graspd.frames, r0 = window.graspd.plots.redraws, t0 = performance.now();
    await new Promise((res) => setTimeout(res, 10000));
    return { frames: window.graspd.frames - f0, redraws: window.graspd.plots.redraws - r0, ms: performance.now() - t0 };
  });
  figures.fps = +((r.frames * 1000) / r.ms).toFixed(1);
  figures.plot_redraws_per_s = +((r.redraws * 1000) / r.ms).toFixed(1);
  figures.gl_renderer = await page.evaluate(() => {
    const gl = document.getElementById('view3d').getContext('webgl2');
    const ext = gl.getExtension('WEBGL_debug_renderer_info');
    return ext ? gl.getParameter(ext.UNMASKED_RENDERER_WEBGL) : gl.getParameter(gl.RENDERER);
  });
  figures.load_average = (await import('node:os')).loadavg().map((x) => +x.toFixed(2));
  assert.ok(r.frames > 0, 'the page draws');
  await screenshot(page, 'running');
  assert.deepEqual(tab.problems, []);
});

