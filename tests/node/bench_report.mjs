// Benchmark (not a test) of calibrationReport in Node/wasm for the 2-DOF CPA case at the
// thesis's scale (N1 = 6400): both axes fitted with fitCpa (the page's defaults: propagation
// none, 5-fold cross-validation), then the report of both, min–max over repeated runs, with
// the parts of one axis timed alone (the correction export with its 64 × 64 band grid, the
// uncertainty PSD along 256 points). Run: node tests/node/bench_report.mjs [runs=5] [n1=6400]
import { calibrationReport, exportCorrection, fitCpa, simulateCpa } from '../../pkg/cascal.node.js';

const runs = Number(process.argv[2] || 5);
const n1 = Number(process.argv[3] || 6400);
const sim = simulateCpa({ seed: 0, teeth: 4, n1 });
const column = (p, k) => p.data.filter((_, i) => i % p.dims === k);
let t = performance.now();
const cascades = [0, 1].map((axis) => fitCpa({
  stage0: { input: sim.stage0.ptb, target: column(sim.stage0.theodolite, axis) },
  stage1: { input: sim.stage1.cpa, reference: sim.stage1.ptb }, axis, cvFolds: 5 }));
console.log(`CPA N1 = ${n1}, both axes fitted in ${((performance.now() - t) / 1000).toFixed(2)} s`);
const time = (f) => { const t0 = performance.now(); const r = f(); return [(performance.now() - t0) / 1000, r]; };
const seconds = [];
let bytes = 0;
for (let k = 0; k < runs; k++) {
  const [s, r] = time(() => calibrationReport({ subjects: cascades.map((c, a) => ({ name: `axis ${'zx'[a]}`, source: c })), date: 'bench' }));
  seconds.push(s);
  bytes = r.html.length;
}
const [exportSeconds] = time(() => exportCorrection(cascades[0]));
const path = { data: Float64Array.from({ length: 512 }, (_, i) => (i % 2 ? Math.PI : (2 * Math.PI * (i >> 1)) / 256)), dims: 2 };
const [psdSeconds] = time(() => cascades[0].uncertaintyPsd(path, { dx: (2 * Math.PI) / 256 }));
const f = (v) => v.toFixed(3);
console.log(`report of both axes: ${f(Math.min(...seconds))}–${f(Math.max(...seconds))} s over ${runs} runs, ${bytes} bytes; one axis: correction export ${f(exportSeconds)} s, uncertainty PSD ${f(psdSeconds)} s`);
