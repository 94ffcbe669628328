// graspd study report in headless chromium: the report of a quick study opens from a file with
// no network, and every figure is drawn (an SVG with its marks on screen, as many as the data).
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import { mkdtempSync, readFileSync, rmSync } from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { after, before, test } from 'node:test';
import { fileURLToPath, pathToFileURL } from 'node:url';
import { graspdBin, launchBrowser, screenshotDir } from '../web/helpers.mjs';

const here = path.dirname(fileURLToPath(import.meta.url));
const study = path.join(here, 'data/hold_small.yaml');
let dir, browser;

before(() => {
  dir = mkdtempSync(path.join(os.tmpdir(), 'graspd-report-'));
  execFileSync(graspdBin, ['study', 'run', study, '--out', dir, '--jobs', '2'], { stdio: 'ignore' });
  execFileSync(graspdBin, ['study', 'report', dir], { stdio: 'ignore' });
});
after(async () => {
  await browser?.close();
  rmSync(dir, { recursive: true, force: true });
});

test('the report opens offline and draws every figure', async () => {
  browser = await launchBrowser();
  const page = await browser.newPage({ viewport: { width: 1400, height: 900 } });
  const requests = [];
  const problems = [];
  page.on('request', (r) => { if (!r.url().startsWith('file:')) requests.push(r.url()); });
  page.on('console', (m) => { if (m.type() === 'error') problems.push(m.text()); });
  page.on('pageerror', (e) => problems.push(String(e)));
  await page.goto(pathToFileURL(path.join(dir, 'report/report.html')).href);

  const figures = await page.$$eval('figure[data-figure]', (els) => els.map((f) => {
    const svg = f.querySelector('svg');
    const box = svg ? svg.getBoundingClientRect() : { width: 0, height: 0 };
    const marks = svg ? [...svg.querySelectorAll('g.cell rect, g.box rect, path')]
      .filter((e) => { const b = e.getBoundingClientRect(); return b.width > 0 || b.height > 0; }).length : 0;
    return { name: f.dataset.figure, expected: Number(f.dataset.marks), width: box.width, height: box.height, marks };
  }));
  const names = figures.map((f) => f.name);
  for (const want of ['heatmap', 'distribution_0', 'distribution_0_by_x', 'traces']) assert.ok(names.includes(want), `no ${want} in ${names}`);
  for (const f of figures) {
    assert.ok(f.width > 100 && f.height > 100, `${f.name} is not on screen (${f.width} x ${f.height})`);
    assert.ok(f.expected > 0, `${f.name} has no data`);
    assert.equal(f.marks, f.expected, `${f.name}: ${f.marks} marks drawn, ${f.expected} in the data`);
  }
  // 2 rates x 2 latencies; 4 example traces (the seed-1 runs, at most 4) in 2 panels.
  assert.equal(figures.find((f) => f.name === 'heatmap').marks, 4);
  assert.equal(figures.find((f) => f.name === 'traces').marks, 8);
  assert.match(await page.textContent('#study-file'), /name: hold_small/);
  assert.match(await page.textContent('#version'), /graspd \d+\.\d+\.\d+/);
  assert.match(await page.textContent('#counts'), /^8 runs, 0 of them failed/);
  assert.deepEqual(requests, [], 'the report must not load anything');
  assert.deepEqual(problems, []);
  await page.screenshot({ path: path.join(screenshotDir, 'study_report.png'), fullPage: true });
});

test('the figures are written for papers as SVG and PNG', () => {
  const svg = readFileSync(path.join(dir, 'report/heatmap.svg'), 'utf8');
  assert.match(svg, /^<svg xmlns="http:\/\/www.w3.org\/2000\/svg"/);
  const png = readFileSync(path.join(dir, 'report/heatmap.png'));
  assert.deepEqual([...png.subarray(0, 8)], [0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a]);
});
