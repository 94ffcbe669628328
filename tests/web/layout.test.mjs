// The layout never hides the scene: at 1280x720 and 1920x1080 the object, the hand and the table
// lie in the visible, uncovered part of the 3D view before and after a Ctrl+drag; the header is
// one row; every plot fits the plot column; the help overlay opens on `?`; a repeated event is
// listed once with its count. Screenshots go to $GRASPD_SCREENSHOTS (layout-*.png).
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { startServer, launchBrowser, openPage, screenshot, getJson, sleep, until, writeFigures } from './helpers.mjs';

let server, browser;
const figures = {};
const g = (page, expr, arg) => page.evaluate(expr, arg);
before(async () => {
  server = await startServer();
  browser = await launchBrowser();
});
after(async () => {
  writeFigures('layout', figures);
  await browser?.close();
  await server?.stop();
});

/// For each part: its centre in page pixels, whether that point lies inside the 3D canvas, and
/// what element is on top there (the canvas itself when nothing covers it). Also the rectangles of
/// everything that lies over the view (the HUD's texts).
async function visibility(page, parts) {
  return page.evaluate((names) => {
    const canvas = document.getElementById('view3d');
    const r = canvas.getBoundingClientRect();
    const covers = [...document.querySelectorAll('#hud > *')].map((e) => e.getBoundingClientRect()).filter((b) => b.width > 0 && b.height > 0);
    const out = {};
    for (const name of names) {
      const p = window.graspd.screenPositionOf(name);
      if (!p) { out[name] = { drawn: false }; continue; }
      const inside = p.x >= r.left && p.x < r.right && p.y >= r.top && p.y < r.bottom;
      const top = inside ? document.elementFromPoint(p.x, p.y) : null;
      const underHud = covers.some((b) => p.x >= b.left && p.x <= b.right && p.y >= b.top && p.y <= b.bottom);
      out[name] = { drawn: true, x: Math.round(p.x), y: Math.round(p.y), inside, onTop: top ? top.id || top.tagName : null, underHud };
    }
    return { out, view: { left: r.left, top: r.top, width: r.width, height: r.height } };
  }, parts);
}

function assertVisible(v, when) {
  for (const [name, s] of Object.entries(v.out)) {
    assert.ok(s.drawn, `${when}: the ${name} is drawn`);
    assert.ok(s.inside, `${when}: the ${name} at (${s.x}, ${s.y}) lies inside the 3D view ${JSON.stringify(v.view)}`);
    assert.equal(s.onTop, 'view3d', `${when}: nothing covers the ${name} (on top there: ${s.onTop})`);
    assert.equal(s.underHud, false, `${when}: the HUD text does not cover the ${name}`);
  }
}

for (const [width, height] of [[1280, 720], [1920, 1080]]) {
  test(`${width}x${height}: the scene is visible and uncovered before and after a Ctrl+drag; header, plots, help, grouped messages`, async () => {
    const tab = await openPage(browser, `${server.url}/?physics=none&scenario=hold`, { width, height });
    const { page, problems } = tab;
    const fig = (figures[`${width}x${height}`] = {});
    let id = null;
    try {
      // Software GL on a loaded 2-core machine: a 1920x1080 page can take minutes to start.
      await page.waitForFunction(() => window.graspd?.connected && window.graspd.lastTelemetry?.t_s > 0.5, null, { timeout: 300000 });
      await page.waitForFunction((f) => window.graspd.frames > f + 2, await g(page, () => window.graspd.frames), { timeout: 60000 });
      id = await g(page, () => window.graspd.sessionId);

      // The header is one row: nothing wraps, nothing is cut off.
      const bar = await g(page, () => {
        const b = document.getElementById('bar');
        return { height: b.getBoundingClientRect().height, scroll: b.scrollWidth, client: b.clientWidth };
      });
      fig.header = bar;
      assert.ok(bar.height <= 40, `the header is one row: ${bar.height} px high`);
      assert.ok(bar.scroll <= bar.client + 1, `nothing in the header is cut off: ${bar.scroll} > ${bar.client}`);

      // Every plot that applies fits the column (no scrolling), and the arm plot is left out here.
      const plots = await g(page, () => {
        const col = document.getElementById('plots');
        return { ids: window.graspd.plots.ids(), scroll: col.scrollHeight, client: col.clientHeight };
      });
      fig.plots = plots;
      assert.ok(!plots.ids.includes('arm'), `no arm-joint plot in a kinematic session: ${plots.ids}`);
      assert.deepEqual(plots.ids, ['fig12', 'components', 'distances', 'fingers', 'timing']);
      assert.ok(plots.scroll <= plots.client + 2, `all ${plots.ids.length} plots are visible: ${plots.scroll} px in ${plots.client}`);
      const labels = await page.locator('[data-plot="distances"]').evaluate((el) => ({ note: el.querySelector('.plot-note')?.textContent ?? '' }));
      assert.match(labels.note, /5 mm/, "the distance plot explains the 5 mm of a touching pad");

      // A legend entry hides its series.
      await page.locator('[data-plot="fig12"] .u-legend .u-series').nth(1).click();
      assert.equal((await g(page, () => window.graspd.plots.seriesShown('fig12')))['eps_grasp'], false, 'clicking the legend hid eps_grasp');
      await page.locator('[data-plot="fig12"] .u-legend .u-series').nth(1).click();
      assert.equal((await g(page, () => window.graspd.plots.seriesShown('fig12')))['eps_grasp'], true);

      const parts = ['object', 'hand', 'table'];
      const before = await visibility(page, parts);
      fig.before = before.out;
      assertVisible(before, 'at the start');
      await screenshot(page, `layout-${width}x${height}`);

      // Ctrl+drag the object towards the panel side (the old layout carried it under the panel).
      const at = before.out.object;
      await page.mouse.move(at.x, at.y);
      await page.keyboard.down('Control');
      await page.mouse.down();
      await until(() => g(page, () => window.graspd.lastTelemetry.drag.active), 60000, 'the drag to start');
      for (let i = 1; i <= 12; ++i) {
        await page.mouse.move(at.x + 8 * i, at.y - 2 * i);
        await sleep(60);
      }
      const t0 = await g(page, () => window.graspd.lastTelemetry.t_s);
      await page.waitForFunction((t) => window.graspd.lastTelemetry.t_s > t + 0.5, t0, { timeout: 60000 });
      await page.mouse.up();
      await page.keyboard.up('Control');
      await page.waitForFunction((f) => window.graspd.frames > f + 2, await g(page, () => window.graspd.frames), { timeout: 60000 });
      const afterDrag = await visibility(page, parts);
      fig.after_drag = afterDrag.out;
      const moved = Math.hypot(afterDrag.out.object.x - at.x, afterDrag.out.object.y - at.y);
      fig.object_moved_px = Math.round(moved);
      assert.ok(moved > 10, `the drag moved the object on screen: ${moved.toFixed(0)} px`);
      assertVisible(afterDrag, 'after the Ctrl+drag');
      await screenshot(page, `layout-${width}x${height}-after-drag`);

      // The help overlay opens on ? and lists the keys and the mouse.
      await page.locator('#view3d').click({ position: { x: 30, y: 30 } });
      await page.keyboard.press('?');
      await page.waitForFunction(() => window.graspd.help === true, null, { timeout: 30000 });
      const helpText = await page.textContent('#help');
      for (const k of ['Space', 'Esc', 'Backspace', 'Ctrl+drag', 'Shift+click', 'follow the hand']) assert.ok(helpText.includes(k), `the help lists ${k}`);
      await screenshot(page, `help-${width}x${height}`);
      await page.keyboard.press('?');
      await page.waitForFunction(() => window.graspd.help === false, null, { timeout: 30000 });

      // A repeated event is listed once with its count: four pauses give one "paused ×4".
      for (let i = 0; i < 4; ++i) {
        await g(page, () => window.graspd.send({ op: 'pause' }));
        await g(page, () => window.graspd.send({ op: 'resume' }));
      }
      await page.waitForFunction(() => window.graspd.messageGroups().some((m) => m.key === 'paused' && m.count >= 4), null, { timeout: 60000 });
      const groups = await g(page, () => window.graspd.messageGroups());
      assert.equal(groups.filter((m) => m.key === 'paused').length, 1, 'one entry for the repeated event');
      await page.waitForFunction(() => [...document.querySelectorAll('#messages li')].some((li) => /^paused ×[4-9]/.test(li.textContent)), null, { timeout: 30000 });
      assert.equal(await page.locator('#messages li', { hasText: /^paused ×/ }).count(), 1, 'the list shows it once');
      // The filter hides a kind.
      await page.click('#message-filters button[data-kind="event"]');
      assert.equal(await page.locator('#messages li', { hasText: /^paused/ }).count(), 0, 'the events filter hides it');
      await page.click('#message-filters button[data-kind="event"]');
      assert.deepEqual(problems, []);
    } finally {
      await tab.context.close();
      // A failed test must not leave its session running under the next ones.
      if (id) await fetch(`${server.api}/sessions/${id}`, { method: 'DELETE' });
    }
  });
}

test('the default push (a velocity change scaled by the mass) keeps the held sphere in the hand', async () => {
  const tab = await openPage(browser, `${server.url}/`, { width: 1280, height: 720 });
  const { page, problems } = tab;
  let id = null;
  try {
    await page.waitForFunction(() => window.graspd?.connected && window.graspd.lastTelemetry, null, { timeout: 300000 });
    id = await g(page, () => window.graspd.sessionId);
    const detail = (await getJson(`${server.api}/sessions/${id}`)).json;
    assert.equal(detail.physics, 'ode');
    assert.equal(detail.object, 'sphere');
    const d = await g(page, () => window.graspd.disturbances);
    figures.push = { push_dv_mps: d.push_dv_mps, push_Ns: d.push_Ns };
    assert.ok(Math.abs(d.push_Ns - 0.1 * d.push_dv_mps) < 1e-12, `the push is mass × Δv: ${JSON.stringify(d)}`);
    // Held and lifted (the scenario lifts from about 2 s and pushes at 3.5 s).
    await page.waitForFunction(() => window.graspd.lastTelemetry.t_s > 6, null, { timeout: 180000 });
    const rel = (t) => t.object.p.map((x, i) => x - t.palm.p[i]);
    const t0 = await g(page, () => window.graspd.lastTelemetry);
    const tableTop = (await g(page, () => window.graspd.hello.scene.table.height_m));
    assert.ok(t0.object.p[2] > tableTop + 0.05, `the sphere is lifted before the push: z ${t0.object.p[2]}`);
    await page.click('#btn-push');
    await page.waitForFunction(() => window.graspd.messages.some((m) => /impulse/.test(m.text)), null, { timeout: 60000 });
    const ev = (await getJson(`${server.api}/sessions/${id}`)).json.recent_events.filter((e) => e.type === 'impulse').at(-1);
    assert.ok(Math.abs(ev.values[1] - d.push_Ns) < 1e-9, `the server got the push of ${d.push_Ns} N s: ${ev.values}`);
    await page.waitForFunction((t) => window.graspd.lastTelemetry.t_s > t + 3, ev.t_s, { timeout: 180000 });
    const t1 = await g(page, () => window.graspd.lastTelemetry);
    const change = Math.hypot(...rel(t1).map((x, i) => x - rel(t0)[i]));
    figures.push.hand_object_change_m = +change.toFixed(4);
    figures.push.z_after_m = +t1.object.p[2].toFixed(4);
    assert.ok(t1.object.p[2] > tableTop + 0.05, `the sphere is still up 3 s after the push: z ${t1.object.p[2]}`);
    assert.ok(change < 0.02, `and in the hand: its place relative to the palm changed by ${change.toFixed(4)} m`);
    const lost = (await getJson(`${server.api}/sessions/${id}`)).json.recent_events.filter((e) => e.type === 'object_lost');
    assert.equal(lost.length, 0, 'no object_lost event');
    await screenshot(page, 'push-held');
    assert.deepEqual(problems, []);
  } finally {
    await tab.context.close();
    if (id) await fetch(`${server.api}/sessions/${id}`, { method: 'DELETE' });
  }
});
