// Turns Google Benchmark's JSON (scripts/bench.sh) into a short markdown table: the median of the
// repetitions per benchmark, with the spread (cv) and the machine's load average.
// Usage: node scripts/bench_table.mjs results.json [load_before] [load_after]
import { readFileSync } from 'node:fs';

const [file, loadBefore = '?', loadAfter = '?'] = process.argv.slice(2);
const doc = JSON.parse(readFileSync(file, 'utf8'));
const rows = new Map();
for (const b of doc.benchmarks) {
  const name = b.run_name ?? b.name;
  const row = rows.get(name) ?? { name };
  if (b.run_type === 'aggregate') row[b.aggregate_name] = b;
  else (row.runs ??= []).push(b);
  rows.set(name, row);
}
const fmt = (t, unit) => {
  const ns = t * ({ ns: 1, us: 1e3, ms: 1e6, s: 1e9 }[unit] ?? 1);
  return ns >= 1e6 ? `${(ns / 1e6).toFixed(2)} ms` : ns >= 1e3 ? `${(ns / 1e3).toFixed(2)} us` : `${ns.toFixed(0)} ns`;
};
const ctx = doc.context;
console.log(`# graspd benchmarks (${ctx.date})`);
console.log('');
console.log(`${ctx.num_cpus} CPUs at ${ctx.mhz_per_cpu} MHz, Google Benchmark library built as ${ctx.library_build_type ?? "?"}; ` +
            `load average ${loadBefore} before, ${loadAfter} after.`);
console.log('');
console.log('| benchmark | median (wall) | median (CPU) | cv | repetitions |');
console.log('|---|---:|---:|---:|---:|');
for (const r of rows.values()) {
  const med = r.median ?? (r.runs && r.runs[Math.floor(r.runs.length / 2)]);
  if (!med) continue;
  const cv = r.cv ? `${(r.cv.real_time * 100).toFixed(1)}%` : '';
  const reps = med.repetitions ?? (r.runs ? r.runs.length : 1);
  console.log(`| ${r.name} | ${fmt(med.real_time, med.time_unit)} | ${fmt(med.cpu_time, med.time_unit)} | ${cv} | ${reps} |`);
}
