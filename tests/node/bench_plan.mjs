// Benchmark (not a test): planCalibration in Node/wasm through pkg/, with floors.
//  1-D: Case 3.1-like stage (N = 20, SE kernel), 2000 candidates, 100 greedy points, each
//       metric — floor 1 s per plan.
//  2-D: CPA stage 0 (the 25 simulateCpa stage-0 points, cpaPreset stage 0 fitted), 80 × 80
//       candidate orientations, 25 greedy points, rmsStd / maxStd, and the spectral metrics
//       along an azimuth sweep at the middle elevation (256 points) — floor 5 s per plan.
// Each case runs 3 times (min–max printed) beside a baseline measured in the same run: one
// fitGp of the same stage (hyperparameters optimised as in the page), for the ratio.
// Run: node tests/node/bench_plan.mjs   (exit code 1 if a floor is missed)
import { readFileSync } from 'node:fs';
import { initSync, fitGp, planCalibration, simulateCpa, cpaPreset } from '../../pkg/cascal.js';

initSync({ module: readFileSync(new URL('../../pkg/cascal_bg.wasm', import.meta.url)) });
const REPEATS = 3;
const lin = (n, a, b) => Float64Array.from({ length: n }, (_, i) => a + ((b - a) * i) / (n - 1));
const timed = (f) => { const t = performance.now(); const r = f(); return [(performance.now() - t) / 1000, r]; };
const range = (ts) => [Math.min(...ts), Math.max(...ts)];
let failed = false;

function bench(label, floor, fit, plans) {
  const base = [];
  let model;
  for (let r = 0; r < REPEATS; r++) { const [s, m] = timed(fit); base.push(s); if (model) model.free(); model = m; }
  const [b0, b1] = range(base);
  for (const [name, request] of plans) {
    const ts = [];
    let res;
    for (let r = 0; r < REPEATS; r++) { const [s, p] = timed(() => planCalibration(request, model)); ts.push(s); res = p; }
    const [t0, t1] = range(ts);
    const ok = t1 <= floor;
    failed ||= !ok;
    console.log(JSON.stringify({ case: label, metric: name, points: res.indices.length, engine: res.engine, features: res.features, secondsMin: +t0.toFixed(4), secondsMax: +t1.toFixed(4),
      floor, ok, baselineFitGpMin: +b0.toFixed(4), baselineFitGpMax: +b1.toFixed(4), ratioToBaseline: +(t0 / b0).toFixed(3), first: res.metric[0], last: res.metric[res.metric.length - 1] }));
  }
  model.free();
}

// 1-D
{
  const n = 20;
  const x = lin(n, 0, 1);
  const y = Float64Array.from(x, (v) => 1e-2 * Math.sin(9 * v) + 1e-4 * Math.cos(40 * v));
  const fit = () => fitGp({ x, y, kernel: { type: 'se', variance: 1e-4, lengthscale: 0.05 }, noise: { type: 'gaussian', variance: 1e-8 }, optimize: { restarts: 0, maxIter: 60, seed: 0 } });
  const candidates = lin(2000, 0, 1);
  const req = (metric) => ({ candidates, metric, maxPoints: 100 });
  bench('1-D, 2000 candidates, 100 greedy points', 1, fit, [
    ['rmsStd', req({ type: 'rmsStd' })],
    ['maxStd', req({ type: 'maxStd' })],
    ['totalPower', req({ type: 'totalPower' })],
    ['bandPower', req({ type: 'bandPower', band: [2, 50] })],
  ]);
}

// 2-D CPA stage 0
{
  const s = simulateCpa({ seed: 0 });
  const st = cpaPreset({ axis: 0 }).stages[0];
  const dims = s.stage0.ptb.dims;
  const target = Float64Array.from({ length: s.stage0.ptb.data.length / dims }, (_, i) => s.stage0.theodolite.data[i * dims]);
  const fit = () => fitGp({ x: s.stage0.ptb, y: target, kernel: st.kernel, mean: st.mean, noise: st.noise, optimize: st.optimize });
  const col = (k) => Array.from({ length: target.length }, (_, i) => s.stage0.ptb.data[i * dims + k]);
  const [az, el] = [col(0), col(1)];
  const span = (c) => [Math.min(...c), Math.max(...c)];
  const [a0, a1] = span(az), [e0, e1] = span(el);
  const ga = lin(80, a0, a1), ge = lin(80, e0, e1);
  const data = new Float64Array(80 * 80 * 2);
  let k = 0;
  for (const a of ga) for (const e of ge) { data[k++] = a; data[k++] = e; }
  const candidates = { data, dims: 2 };
  const m = 256, mid = (e0 + e1) / 2, sweep = lin(m, a0, a1);
  const path = { data: Float64Array.from({ length: 2 * m }, (_, i) => (i % 2 === 0 ? sweep[i / 2] : mid)), dims: 2 };
  const dx = (a1 - a0) / (m - 1);
  const req = (metric) => ({ candidates, metric, maxPoints: 25 });
  console.log(JSON.stringify({ case: 'CPA stage 0', existing: target.length, candidates: 6400 }));
  bench('2-D CPA stage 0, 80 × 80 candidates, 25 greedy points', 5, fit, [
    ['rmsStd', req({ type: 'rmsStd' })],
    ['maxStd', req({ type: 'maxStd' })],
    ['totalPower (azimuth sweep)', req({ type: 'totalPower', grid: path, dx })],
    ['bandPower (azimuth sweep)', req({ type: 'bandPower', grid: path, dx, band: [1 / (a1 - a0), 20 / (a1 - a0)] })],
  ]);
}
if (failed) { console.error('a floor was missed'); process.exitCode = 1; }
