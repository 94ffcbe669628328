// Shared helpers of the browser tests: a real `graspd serve` with the built client (web/dist),
// and Debian's chromium driven by playwright-core (no browser download).
import { spawn } from 'node:child_process';
import { mkdirSync, readFileSync, writeFileSync } from 'node:fs';
import { createRequire } from 'node:module';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));
export const sourceDir = path.resolve(here, '../..');
export const graspdBin = process.env.GRASPD_BIN ?? path.join(sourceDir, 'build/server/graspd');
export const webDist = process.env.GRASPD_WEB_DIST ?? path.join(sourceDir, 'web/dist');
export const screenshotDir = process.env.GRASPD_SCREENSHOTS ?? path.join(sourceDir, 'build/screenshots');
export const chromiumPath = process.env.CHROMIUM ?? '/usr/bin/chromium';
// playwright-core is a dev dependency of web/ (one lock file): resolve it from there.
const requireFromWeb = createRequire(path.join(sourceDir, 'web/package.json'));
export const { chromium } = requireFromWeb('playwright-core');

export async function startServer({ port = 0, extraArgs = [] } = {}) {
  const args = ['serve', '--host', '127.0.0.1', '--port', String(port), '--web', webDist, ...extraArgs];
  const child = spawn(graspdBin, args, { stdio: ['ignore', 'pipe', 'pipe'] });
  let out = '', err = '';
  child.stderr.on('data', (d) => { err += d; });
  const url = await new Promise((resolve, reject) => {
    const timer = setTimeout(() => reject(new Error(`graspd serve did not start: ${out} ${err}`)), 20000);
    child.stdout.on('data', (d) => {
      out += d;
      const m = out.match(/listening on (http:\/\/[^/\s]+)\//);
      if (m) { clearTimeout(timer); resolve(m[1]); }
    });
    child.on('exit', (code) => { clearTimeout(timer); reject(new Error(`graspd serve exited ${code}: ${out} ${err}`)); });
  });
  return {
    url, port: Number(new URL(url).port), api: `${url}/api/v1`, child, errors: () => err,
    async stop() {
      if (child.exitCode !== null) return child.exitCode;
      const exited = new Promise((r) => child.once('exit', (code) => r(code)));
      child.kill('SIGTERM');
      return exited;
    },
  };
}

export async function launchBrowser() {
  return chromium.launch({
    executablePath: chromiumPath,
    headless: true,
    // Root in a container needs --no-sandbox; WebGL runs on SwiftShader (software GL) here.
    args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--ignore-gpu-blocklist'],
  });
}

/// A page that records console errors and uncaught exceptions.
export async function openPage(browser, url, { width = 1600, height = 900 } = {}) {
  const context = await browser.newContext({ viewport: { width, height }, acceptDownloads: true });
  // Generous: on a loaded machine with software GL a frame can take seconds, and input waits for frames.
  context.setDefaultTimeout(120000);
  const page = await context.newPage();
  const problems = [];
  page.on('console', (m) => { if (m.type() === 'error') problems.push(`console.error: ${m.text()}`); });
  page.on('pageerror', (e) => problems.push(`page error: ${e.message}`));
  await page.goto(url, { waitUntil: 'domcontentloaded', timeout: 180000 });
  return { page, context, problems };
}

export async function screenshot(page, name) {
  mkdirSync(screenshotDir, { recursive: true });
  const file = path.join(screenshotDir, `${name}.png`);
  await page.screenshot({ path: file });
  return file;
}

export async function getJson(url) {
  const res = await fetch(url);
  return { status: res.status, json: await res.json() };
}

export const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

/// Polls `fn` (in node) until it returns a truthy value or the time runs out.
export async function until(fn, timeoutMs, what) {
  const end = Date.now() + timeoutMs;
  let last;
  while (Date.now() < end) {
    last = await fn();
    if (last) return last;
    await sleep(100);
  }
  throw new Error(`timeout (${timeoutMs} ms) waiting for ${what}; last: ${JSON.stringify(last)}`);
}

/// Merges `figures` under `name` into $GRASPD_WEB_FIGURES (default build/web_figures.json) and prints them.
export function writeFigures(name, figures) {
  const file = process.env.GRASPD_WEB_FIGURES ?? path.join(sourceDir, 'build/web_figures.json');
  let all = {};
  try { all = JSON.parse(readFileSync(file, 'utf8')); } catch { /* first */ }
  all[name] = figures;
  mkdirSync(path.dirname(file), { recursive: true });
  writeFileSync(file, JSON.stringify(all, null, 2) + '\n');
  console.log(`figures (${name}): ` + JSON.stringify(figures));
}
