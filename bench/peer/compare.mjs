// The MuJoCo comparison of scripts/bench.sh: graspd's whole physical lift tick
// (BM_PhysicalTickLift) and its ODE step alone (BM_WorldStep), against MuJoCo's bare step of the
// same world (mujoco-testspeed on bench/peer/graspd_world.xml), each run once per round, rounds
// interleaved (graspd, MuJoCo, graspd, MuJoCo, ...). Prints a markdown table of the medians over
// the rounds and the ratios; writes them as JSON.
// Usage: node bench/peer/compare.mjs OUT.json ROUND_DIR...   (each ROUND_DIR holds graspd.json
// from --benchmark_out and mujoco.txt, mujoco-testspeed's output)
import { readFileSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';

const [outFile, ...rounds] = process.argv.slice(2);
if (!outFile || rounds.length === 0) {
  console.error('usage: node bench/peer/compare.mjs OUT.json ROUND_DIR...');
  process.exit(2);
}

const toUs = (t, unit) => t * ({ ns: 1e-3, us: 1, ms: 1e3, s: 1e6 }[unit] ?? 1e-3);
const median = (xs) => {
  const s = [...xs].sort((a, b) => a - b);
  const n = s.length;
  return n === 0 ? NaN : n % 2 ? s[(n - 1) / 2] : 0.5 * (s[n / 2 - 1] + s[n / 2]);
};

/** Wall time per iteration (us) of each benchmark in one Google Benchmark JSON file. */
function graspdRound(file) {
  const doc = JSON.parse(readFileSync(file, 'utf8'));
  const out = {};
  // Per-repetition entries; a benchmark that fixes its own repetitions and reports aggregates
  // only (an older binary) gives its median instead.
  const base = (b) => (b.run_name ?? b.name).replace(/\/repeats:\d+$/, '');
  const perRun = new Set(doc.benchmarks.filter((b) => b.run_type !== 'aggregate').map(base));
  for (const b of doc.benchmarks) {
    const own = perRun.has(base(b));
    if (own ? b.run_type === 'aggregate' : b.aggregate_name !== 'median') continue;
    const name = base(b);
    (out[name] ??= []).push(toUs(b.real_time, b.time_unit));
    if (name === 'BM_WorldStep' && b.contacts !== undefined) out.world_contacts = [b.contacts];
  }
  return out;
}

/** mujoco-testspeed's "Time per step" (us) and "Contacts per step". */
function mujocoRound(file) {
  const text = readFileSync(file, 'utf8');
  const step = /Time per step\s*:\s*([\d.]+)\s*ms/.exec(text);
  const contacts = /Contacts per step\s*:\s*([\d.]+)/.exec(text);
  const dof = /Degrees of freedom\s*:\s*(\d+)/.exec(text);
  if (!step) throw new Error(`${file}: no "Time per step" in mujoco-testspeed's output`);
  return { step_us: Number(step[1]) * 1e3, contacts: contacts ? Number(contacts[1]) : NaN, dof: dof ? Number(dof[1]) : NaN };
}

const series = { tick: [], ode: [], mujoco: [] };
let mujocoContacts = NaN, mujocoDof = NaN, odeContacts = NaN;
for (const dir of rounds) {
  const g = graspdRound(join(dir, 'graspd.json'));
  const m = mujocoRound(join(dir, 'mujoco.txt'));
  if (g.BM_PhysicalTickLift) series.tick.push(median(g.BM_PhysicalTickLift));
  if (g.BM_WorldStep) series.ode.push(median(g.BM_WorldStep));
  if (g.world_contacts) odeContacts = g.world_contacts[0];
  series.mujoco.push(m.step_us);
  mujocoContacts = m.contacts;
  mujocoDof = m.dof;
}
const tick = median(series.tick), ode = median(series.ode), mujoco = median(series.mujoco);
const result = {
  rounds: rounds.length,
  whole_lift_tick_us: tick,
  ode_step_us: ode,
  mujoco_step_us: mujoco,
  tick_over_mujoco: tick / mujoco,
  ode_over_mujoco: ode / mujoco,
  ode_contacts_per_step: odeContacts,
  mujoco_contacts_per_step: mujocoContacts,
  mujoco_dof: mujocoDof,
  per_round_us: series,
};
writeFileSync(outFile, JSON.stringify(result, null, 2) + '\n');

const f = (x) => (Number.isFinite(x) ? x.toFixed(1) : '?');
const r = (x) => (Number.isFinite(x) ? `${x.toFixed(2)}x` : '?');
console.log(`## graspd against MuJoCo's bare step of the same world (${rounds.length} interleaved rounds, medians)`);
console.log('');
console.log('| what | per step (wall) | / MuJoCo | rounds (us) |');
console.log('|---|---:|---:|---|');
console.log(`| graspd whole physical lift tick (BM_PhysicalTickLift) | ${f(tick)} us | ${r(tick / mujoco)} | ${series.tick.map(f).join(', ')} |`);
console.log(`| graspd ODE step alone (BM_WorldStep, ${f(odeContacts)} contacts) | ${f(ode)} us | ${r(ode / mujoco)} | ${series.ode.map(f).join(', ')} |`);
console.log(`| MuJoCo step (mujoco-testspeed, ${mujocoDof} DOF, ${f(mujocoContacts)} contacts) | ${f(mujoco)} us | 1.00x | ${series.mujoco.map(f).join(', ')} |`);
