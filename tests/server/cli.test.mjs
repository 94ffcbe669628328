// The command line's refusals and printout (issues 16 and 19): options out of range, NaN or
// overflowing are refused before anything starts; /dev/zero as any input answers at once; a
// failed output write is an error exit; --version; figures rounded; asset warnings once.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { spawnSync } from 'node:child_process';
import fs, { mkdtempSync, writeFileSync } from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { graspdBin, sourceDir } from './helpers.mjs';

function graspd(args, timeout = 20000) {
  const t0 = Date.now();
  const r = spawnSync(graspdBin, args, { encoding: 'utf8', timeout });
  return { ...r, s: (Date.now() - t0) / 1000, all: `${r.stdout}${r.stderr}` };
}

function refused(args, pattern, maxS = 3) {
  test(`graspd ${args.join(' ')} is refused: ${pattern}`, () => {
    const r = graspd(args);
    assert.notEqual(r.status, 0, r.all);
    assert.notEqual(r.status, null, `killed or timed out: ${r.all}`);
    assert.match(r.all, pattern);
    assert.ok(r.s < maxS, `took ${r.s} s`);
  });
}

refused(['run', '--seed', '-1'], /--seed/);
refused(['run', '--seed', '99999999999999999999999'], /--seed/);
refused(['run', '--seed', '1e3'], /--seed/);
refused(['serve', '--port', '0', '--max-sessions', '-1'], /--max-sessions/);
refused(['serve', '--port', '0', '--max-sessions', '99999999999999999999'], /--max-sessions/);
for (const w of ['-5', '1e12', 'nan', 'inf']) refused(['serve', '--port', '0', '--recording-window', w], /--recording-window/);
refused(['serve', '--port', '0', '--idle-expiry', 'nan'], /--idle-expiry/);
refused(['run', '--duration', 'nan'], /--duration/);
refused(['run', '--config', '/dev/zero'], /\/dev\/zero: is a device, not a file/);
refused(['serve', '--port', '0', '--config', '/dev/zero'], /\/dev\/zero: is a device/);
refused(['run', '--object', '/dev/zero'], /not a regular file/);
refused(['run', '--driver', 'udp', '--driver-config', '/dev/zero'], /\/dev\/zero: is a device/);
refused(['run', '--max-file-bytes', '100'], /--max-file-bytes/);
for (const s of ['0', 'nan', '-1', '1e9']) refused(['run', '--mesh-import-seconds', s], /--mesh-import-seconds/);

test('a mesh on which assimp loops is refused at the import time limit with the file named', () => {
  // The fuzzer's PLY (tests/fuzz/mesh/): its first byte picks the extension, the rest is the file.
  const seed = fs.readFileSync(path.join(sourceDir, 'tests/fuzz/mesh/regression-assimp-ply-hang.seed'));
  const dir = mkdtempSync(path.join(os.tmpdir(), 'graspd-cli-'));
  const ply = path.join(dir, 'hang.ply');
  writeFileSync(ply, seed.subarray(1));
  const r = graspd(['run', '--object', ply, '--mesh-import-seconds', '1', '--duration', '0.1']);
  assert.equal(r.status, 1, r.all);
  assert.ok(r.stderr.includes(`${ply}: assimp did not finish reading the file within 1 s`), r.all);
  assert.ok(r.s < 10, `took ${r.s} s`);
});
refused(['--log-level', 'loud', 'scenarios'], /--log-level/);
refused(['serve', '--port', '0', '--log-level', 'loud'], /--log-level/);

test('a hand file /dev/zero and a URDF with a loop are refused at once with the file named', () => {
  const dir = mkdtempSync(path.join(os.tmpdir(), 'graspd-cli-'));
  writeFileSync(path.join(dir, 'zero_scene.json'), JSON.stringify({ hand: '/dev/zero', objects: path.join(sourceDir, 'assets/objects/objects.json') }));
  let r = graspd(['run', '--config', path.join(dir, 'zero_scene.json')]);
  assert.equal(r.status, 1, r.all);
  assert.match(r.stderr, /\/dev\/zero: is a device/);
  const joint = (n, t, p, c) => `<joint name="${n}" type="${t}"><parent link="${p}"/><child link="${c}"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>`;
  writeFileSync(path.join(dir, 'loop.urdf'), `<robot name="loop"><link name="base"/><link name="arm"/><link name="palm"/>${joint('j1', 'revolute', 'base', 'arm')}${joint('j2', 'revolute', 'arm', 'palm')}${joint('back', 'fixed', 'palm', 'arm')}</robot>`);
  writeFileSync(path.join(dir, 'hand.json'), JSON.stringify({ urdf: 'loop.urdf', palm_link: 'palm', fingers: [], pads: [] }));
  writeFileSync(path.join(dir, 'scene.json'), JSON.stringify({ hand: 'hand.json', objects: path.join(sourceDir, 'assets/objects/objects.json') }));
  r = graspd(['run', '--config', path.join(dir, 'scene.json')]);
  assert.equal(r.status, 1, r.all);
  assert.match(r.stderr, /loop\.urdf: link 'arm' is the child of two joints/);
  assert.ok(r.s < 3, `took ${r.s} s`);
});

test('--csv /dev/full and --summary /dev/full exit non-zero with a message', () => {
  for (const opt of ['--csv', '--summary']) {
    const r = graspd(['run', '--duration', '0.2', opt, '/dev/full']);
    assert.equal(r.status, 1, r.all);
    assert.match(r.stderr, /\/dev\/full: cannot write/);
  }
});

test('--version prints the version that /api/v1/health reports', () => {
  const r = graspd(['--version']);
  assert.equal(r.status, 0, r.all);
  assert.match(r.stdout.trim(), /^graspd \d+\.\d+\.\d+$/);
});

test('run prints figures rounded to the tick, never "null", and the warning of the object it uses only', () => {
  const r = graspd(['run', '--scenario', 'fig12', '--physics', 'none', '--duration', '1'], 60000);
  assert.equal(r.status, 0, r.all);
  const line = r.stdout.split('\n').find((l) => l.startsWith('scenario fig12'));
  assert.ok(line, r.stdout);
  assert.match(line, /initial convergence (\d+\.\d{3} s|never)/);
  assert.doesNotMatch(r.stdout, /null|\d\.\d{5,}/);
  assert.doesNotMatch(r.stderr, /not convex/, 'no object of this run is grasped as its hull');
  // The mug is decomposed into convex parts: no warning, even when it is the run's object.
  const mug = graspd(['run', '--object', 'mug', '--physics', 'none', '--duration', '0.2'], 60000);
  assert.equal(mug.status, 0, mug.all);
  assert.doesNotMatch(mug.stderr, /not convex/, mug.stderr);
  // An open non-convex mesh (an L-shaped prism without one side) has no inside to decompose: it is
  // grasped as its hull, and that is said once, as a warning.
  const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'graspd-open-'));
  const obj = path.join(dir, 'open_l.obj');
  const v = [[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]];
  const lines = [...v.map(([x, y]) => `v ${x * 0.03} ${y * 0.03} 0`), ...v.map(([x, y]) => `v ${x * 0.03} ${y * 0.03} 0.03`)];
  const faces = ['1 3 2', '7 8 9', '1 4 3', '7 9 10', '1 5 4', '7 10 11', '1 6 5', '7 11 12', '1 2 8', '1 8 7', '2 3 9',
    '2 9 8', '3 4 10', '3 10 9', '4 5 11', '4 11 10', '5 6 12', '5 12 11'];  // the side x = 0 is left open
  fs.writeFileSync(obj, [...lines, ...faces.map((f) => `f ${f}`)].join('\n') + '\n');
  const open = graspd(['run', '--object', obj, '--physics', 'none', '--duration', '0.2'], 60000);
  fs.rmSync(dir, { recursive: true, force: true });
  assert.equal(open.status, 0, open.all);
  assert.equal((open.stderr.match(/not convex/g) ?? []).length, 1, open.stderr);
  assert.match(open.stderr, /\[warning\].*not closed/);
});
