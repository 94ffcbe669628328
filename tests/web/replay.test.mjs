// Replay in the browser: a kinematic hold is pushed, then the timeline goes back to the push
// ("[": the previous event), and the object the 3D view draws there is where the server's 1 kHz
// recording (the REST export) has it at that tick; every plot ends at the replayed time; Space
// plays the replay (the session runs on), ← steps back, L is live again. Then the session's MCAP
// recording (serve --data-dir) is replayed from the server's list, and its drawn object is
// checked against the same export. The replay's screenshot goes to $GRASPD_SCREENSHOTS, and with
// GRASPD_UPDATE_DOC_IMAGES=1 also to docs/images/replay.png (the README's).
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { mkdtempSync, mkdirSync, rmSync, copyFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import path from 'node:path';
import { startServer, launchBrowser, openPage, screenshot, getJson, sourceDir, until, writeFigures } from './helpers.mjs';

let server, browser, dataDir;
const figures = {};
const g = (page, expr, arg) => page.evaluate(expr, arg);
before(async () => {
  dataDir = mkdtempSync(path.join(tmpdir(), 'graspd-replay-'));
  server = await startServer({ extraArgs: ['--data-dir', dataDir] });
  browser = await launchBrowser();
});
after(async () => {
  writeFigures('replay', figures);
  await browser?.close();
  await server?.stop();
  if (dataDir) rmSync(dataDir, { recursive: true, force: true });
});

/// The recording's row of the tick that ends at session time `t_s` (telemetry's time is the end
/// of its tick, a row's `t` the start), from GET /sessions/{id}/telemetry?format=json.
async function recordedRow(api, id, t_s) {
  const { status, json } = await getJson(`${api}/sessions/${id}/telemetry?format=json&from=${t_s - 0.004}&to=${t_s + 0.004}`);
  assert.equal(status, 200);
  const ti = json.columns.indexOf('t');
  const rows = json.rows.map((r) => Object.fromEntries(json.columns.map((c, i) => [c, r[i]])));
  assert.ok(ti >= 0 && rows.length > 0, `the export has rows around ${t_s} s`);
  return rows.reduce((best, r) => (Math.abs(r.t + 0.001 - t_s) < Math.abs(best.t + 0.001 - t_s) ? r : best));
}

/// Waits for the view to have drawn the replayed frame; returns it and the drawn object pose.
/// (Software GL on a loaded 2-core machine draws a frame every few seconds at worst: long timeouts.)
async function drawn(page) {
  const f0 = await g(page, () => window.graspd.frames);
  await page.waitForFunction((f) => window.graspd.frames > f + 1, f0, { timeout: 240000 });
  return g(page, () => ({ frame: window.graspd.replay.frame(), pose: window.graspd.drawnObjectPose(), time: window.graspd.replay.time, live: window.graspd.replay.live, plots: window.graspd.plots.lastTimes() }));
}

const dist = (a, b) => Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);

test('replay: scrub to the push, the drawn object matches the recording, plots follow, play, step, live; an MCAP from the server', async () => {
  const { page, context, problems } = await openPage(browser, `${server.url}/?physics=none&scenario=hold`, { width: 1280, height: 720 });
  try {
    await page.waitForFunction(() => window.graspd?.connected && window.graspd.lastTelemetry?.t_s > 1.0, null, { timeout: 300000 });
    const id = await g(page, () => window.graspd.sessionId);
    assert.equal(await g(page, () => window.graspd.replay.live), true, 'live at the start');
    const timeline = await page.locator('#timeline').boundingBox();
    const view = await page.locator('#view3d').boundingBox();
    assert.ok(timeline.y >= view.y + view.height - 1, `the timeline lies under the view: ${JSON.stringify({ timeline, view })}`);

    // A push, then 1.5 s of the session after it.
    await page.click('#btn-push');
    await until(() => g(page, () => window.graspd.replay.events().find((e) => e.type === 'impulse')), 30000, 'the impulse in the window');
    const push = await g(page, () => window.graspd.replay.events().find((e) => e.type === 'impulse'));
    await page.waitForFunction((t) => window.graspd.lastTelemetry.t_s > t + 1.5, push.t_s, { timeout: 120000 });

    // "[" from live: the previous event, the push; the first frame at or after it is shown.
    await page.locator('#view3d').click({ position: { x: 20, y: 20 } });
    await page.keyboard.press('[');
    const atPush = await drawn(page);
    assert.equal(atPush.live, false, 'replaying after [');
    assert.ok(atPush.frame.t_s >= push.t_s && atPush.frame.t_s < push.t_s + 0.1, `the frame of the push: ${atPush.frame.t_s} for the push at ${push.t_s}`);
    const row = await recordedRow(server.api, id, atPush.frame.t_s);
    const rec = [row.obj_x, row.obj_y, row.obj_z];
    const err = dist(atPush.pose.p, rec);
    figures.push_t_s = push.t_s;
    figures.frame_t_s = atPush.frame.t_s;
    figures.drawn_vs_recording_m = err;
    assert.ok(err < 1e-6, `the drawn object ${atPush.pose.p} is the recording's ${rec} at ${row.t} s (+1 ms): ${err} m`);
    assert.ok(dist(atPush.pose.p, atPush.frame.object.p) < 1e-9, 'and the replayed frame is what is drawn');

    // Every plot ends at the replayed frame (the timing plot at its last 10 Hz frame before it).
    for (const [plot, t] of Object.entries(atPush.plots)) {
      if (plot === 'timing') assert.ok(t <= atPush.frame.t_s + 1e-9 && t > atPush.frame.t_s - 0.5, `timing ends at ${t}, the frame is at ${atPush.frame.t_s}`);
      else assert.equal(t, atPush.frame.t_s, `the ${plot} plot ends at the replayed frame`);
    }

    // 0.6 s after the push (the plots show the spike, the track its mark), at 1600x900: the
    // README's picture.
    await page.setViewportSize({ width: 1600, height: 900 });
    await g(page, (t) => window.graspd.replay.seek(t + 0.6), push.t_s);
    const afterPush = await drawn(page);
    const rowAfter = await recordedRow(server.api, id, afterPush.frame.t_s);
    figures.drawn_vs_recording_after_push_m = dist(afterPush.pose.p, [rowAfter.obj_x, rowAfter.obj_y, rowAfter.obj_z]);
    figures.object_moved_by_push_m = dist(afterPush.pose.p, atPush.pose.p);
    assert.ok(figures.drawn_vs_recording_after_push_m < 1e-6, `0.6 s after the push too: ${figures.drawn_vs_recording_after_push_m} m`);
    await screenshot(page, 'replay');
    await page.setViewportSize({ width: 1280, height: 720 });
    // The README's picture is refreshed only on request (a test run leaves the sources as they are).
    if (process.env.GRASPD_UPDATE_DOC_IMAGES === '1') {
      mkdirSync(path.join(sourceDir, 'docs/images'), { recursive: true });
      copyFileSync(path.join(process.env.GRASPD_SCREENSHOTS ?? path.join(sourceDir, 'build/screenshots'), 'replay.png'), path.join(sourceDir, 'docs/images/replay.png'));
    }

    // 0.5 s before the push by the track (a click on it), then the frame there matches the recording too.
    // The viewport changed just above: the layout (the plot column's width, so the track's) settles
    // in the frames after it, so the track is measured after two of them.
    await page.evaluate(() => new Promise((done) => requestAnimationFrame(() => requestAnimationFrame(done))));
    const r = await g(page, () => window.graspd.replay.range());
    const track = await page.locator('#tl-track').boundingBox();
    const tClick = push.t_s - 0.5;
    const fraction = (tClick - r.from) / (r.to - r.from);
    await page.mouse.click(track.x + fraction * track.width, track.y + track.height / 2);
    const before = await drawn(page);
    // The session runs on, so the window may have grown between reading its range and the click:
    // the cursor lands where that fraction of the track is, at the range of either moment (2 px).
    const r2 = await g(page, () => window.graspd.replay.range());
    const aimed = [tClick, r2.from + fraction * (r2.to - r2.from)];
    const px = ((r2.to - r2.from) / track.width) * 2;
    assert.ok(before.time > Math.min(...aimed) - px && before.time < Math.max(...aimed) + px,
      `the click put the cursor at ${before.time} (aimed ${aimed.join(' to ')})`);
    const rowBefore = await recordedRow(server.api, id, before.frame.t_s);
    figures.drawn_vs_recording_before_push_m = dist(before.pose.p, [rowBefore.obj_x, rowBefore.obj_y, rowBefore.obj_z]);
    assert.ok(figures.drawn_vs_recording_before_push_m < 1e-6, `before the push too: ${figures.drawn_vs_recording_before_push_m} m`);
    assert.equal(before.plots.fig12, before.frame.t_s, 'the plots went back with the cursor');

    // ← one frame back; Space plays (the session itself runs on); L is live again.
    await page.keyboard.press('ArrowLeft');
    const back = await drawn(page);
    assert.ok(back.frame.t_s < before.frame.t_s && back.frame.t_s > before.frame.t_s - 0.1, `← went one frame back: ${before.frame.t_s} -> ${back.frame.t_s}`);
    const liveT0 = await g(page, () => window.graspd.lastTelemetry.t_s);
    await page.keyboard.press(' ');
    assert.equal(await g(page, () => window.graspd.replay.playing), true, 'Space plays the replay');
    // 0.3 s of replay, so the plots (which end at the last frame at or before the cursor, up to a
    // telemetry frame behind it) are surely 0.2 s on.
    await page.waitForFunction((t) => window.graspd.replay.time > t + 0.3, back.time, { timeout: 240000 });
    await page.keyboard.press(' ');
    assert.equal(await g(page, () => window.graspd.replay.playing), false, 'Space pauses it');
    const played = await drawn(page);
    assert.ok(played.plots.fig12 > back.frame.t_s + 0.2, `the plots played along: ${played.plots.fig12}`);
    await page.waitForFunction((t) => window.graspd.lastTelemetry.t_s > t + 0.2, liveT0, { timeout: 60000 });
    assert.equal((await getJson(`${server.api}/sessions/${id}`)).json.paused, false, 'the session was not paused by Space during the replay');
    await page.keyboard.press('l');
    const live = await drawn(page);
    assert.equal(live.live, true, 'L: live again');
    const newest = await g(page, () => window.graspd.lastTelemetry.t_s);
    assert.ok(live.plots.fig12 > newest - 0.5, `the plots are live again: ${live.plots.fig12} (newest ${newest})`);

    // The server's recording of this session (live, up to its last chunk), from the timeline's list.
    await page.locator('#tl-recordings').focus();
    await page.waitForFunction((sid) => [...document.querySelectorAll('#tl-recordings option')].some((o) => o.value.startsWith(sid + '-')), id, { timeout: 60000 });
    const name = await g(page, (sid) => [...document.querySelectorAll('#tl-recordings option')].map((o) => o.value).find((v) => v.startsWith(sid + '-')), id);
    assert.ok(name, 'the session has a recording');
    // The server's window keeps 60 s: its last 8 s now, to check the file against (the file, read
    // after it, reaches at least as far).
    const tNow = await g(page, () => window.graspd.lastTelemetry.t_s);
    const exported = await getJson(`${server.api}/sessions/${id}/telemetry?format=json&from=${tNow - 8}`);
    assert.equal(exported.status, 200);
    const exportRows = exported.json.rows.map((r) => Object.fromEntries(exported.json.columns.map((c, i) => [c, r[i]])));
    const opened_ms = Date.now();
    await page.selectOption('#tl-recordings', name);
    await page.waitForFunction((n) => window.graspd.replay.source === n, name, { timeout: 240000 });
    figures.mcap_open_ms = Date.now() - opened_ms;
    figures.mcap_message = await g(page, () => window.graspd.messages.map((m) => m.text).find((t) => /^replaying /.test(t)));
    const file = await drawn(page);
    assert.equal(file.live, false);
    // From the file's start, "]" goes to its first marked event.
    const marks = await g(page, () => window.graspd.replay.events().filter((e) => ['touch', 'impulse', 'push_applied', 'force_started', 'object_jump', 'numerical_fault', 'watchdog_trip', 'estop', 'object_lost'].includes(e.type)));
    await page.keyboard.press(']');
    const first = await drawn(page);
    assert.ok(first.frame.t_s >= marks[0].t_s && first.frame.t_s < marks[0].t_s + 0.01, `] went to the file's first mark: ${first.frame.t_s} for ${JSON.stringify(marks[0])}`);
    const events = marks.filter((e) => e.type === 'impulse');
    assert.equal(events.length, 1, 'the file has the push');
    assert.ok(Math.abs(events[0].t_s - push.t_s) < 1e-6, `at its time: ${events[0].t_s} in the file, ${push.t_s} live`);
    const fileRange = await g(page, () => window.graspd.replay.range());
    figures.mcap_range_s = fileRange;
    assert.ok(fileRange.to > exportRows.at(-1).t - 0.5, `the file reaches the export's end: ${fileRange.to} vs ${exportRows.at(-1).t}`);
    await g(page, (t) => window.graspd.replay.seek(t), exportRows.at(-1).t - 2);
    const inFile = await drawn(page);
    // A file's frame is a row: its time is the row's t (the start of the tick).
    const rowFile = exportRows.find((r) => Math.abs(r.t - inFile.frame.t_s) < 1e-7);
    assert.ok(rowFile, `the export has the row of the file's frame at ${inFile.frame.t_s} s`);
    figures.mcap_drawn_vs_recording_m = dist(inFile.pose.p, [rowFile.obj_x, rowFile.obj_y, rowFile.obj_z]);
    assert.ok(figures.mcap_drawn_vs_recording_m < 1e-6, `the MCAP's drawn object matches the export: ${figures.mcap_drawn_vs_recording_m} m`);
    assert.equal(inFile.plots.fig12, inFile.frame.t_s, 'the plots follow the file');
    await screenshot(page, 'replay-mcap');
    await page.keyboard.press('End');
    await page.waitForFunction(() => window.graspd.replay.live && window.graspd.replay.source === 'live window', null, { timeout: 30000 });
    assert.deepEqual(problems, []);
  } finally {
    await context.close();
  }
});
