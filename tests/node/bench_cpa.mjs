// Node/wasm timing of the 2-DOF CPA cascade at N1 = 6400 (thesis §4.5.4), single-threaded:
// per axis fitCpa (stage 0 dense, stage 1 structured) and a 10⁴-point prediction.
//   node tests/node/bench_cpa.mjs [seed=0] [propagation=none] [form=product] [pkgDir=pkg]
import { readFileSync } from 'node:fs';
import { fileURLToPath, pathToFileURL } from 'node:url';
import { dirname, join, resolve } from 'node:path';

const root = join(dirname(fileURLToPath(import.meta.url)), '..', '..');
const [seed = '0', propagation = 'none', form = 'product', pkgDir = 'pkg'] = process.argv.slice(2);
const dir = resolve(root, pkgDir);
const cascal = await import(pathToFileURL(join(dir, 'cascal.js')).href);
cascal.initSync({ module: readFileSync(join(dir, 'cascal_bg.wasm')) });
const s = cascal.simulateCpa({ seed: Number(seed) });
const column = (p, d) => Float64Array.from({ length: p.data.length / p.dims }, (_, i) => p.data[i * p.dims + d]);
const rms = (a, b) => Math.sqrt(a.reduce((acc, v, i) => acc + (v - b[i]) ** 2, 0) / a.length);
const q = { data: Float64Array.from({ length: 20000 }, (_, i) => ((i * 0.7548776662) % 1) * 2 * Math.PI), dims: 2 };
const out = [];
let total = 0;
for (const axis of [0, 1]) {
  const t0 = performance.now();
  const c = cascal.fitCpa({
    stage0: { input: s.stage0.ptb, target: axis ? s.stage0.theodolite.x : s.stage0.theodolite.z },
    stage1: { input: s.stage1.cpa, reference: s.stage1.ptb }, axis, propagation, form, cvFolds: 0,
  });
  const fit = (performance.now() - t0) / 1000;
  total += fit;
  const t1 = performance.now();
  c.predict(q);
  const predict = (performance.now() - t1) / 1000;
  const held = rms(c.predict(s.heldOut.cpa).mean, column(s.heldOut.truth, axis));
  out.push({ axis, fitSeconds: fit, predict1e4Seconds: predict, heldOutRms: held, featureColumns: c.toJSON().stage1.featureColumns });
}
console.log(JSON.stringify({ tool: 'cascal-wasm', node: process.version, seed: Number(seed), propagation, form, n1: 6400, axes: out, fitSecondsBothAxes: total, heapMB: process.memoryUsage().rss / 1e6 }));
