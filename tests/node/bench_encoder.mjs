// Node/wasm timing of a 1-D encoder sweep (a rotary encoder against a reference over one
// revolution, N readings): fitGp with a periodic kernel of period 2π plus a learned
// gaussian noise, hyperparameters selected, engine "auto" (it picks the Fourier engine; the
// dense engine's estimate from the same cost model is printed beside it). Runs `repeats` times
// and prints the range; the floor for N = 100 000 is ≤ 3 s.
//   node tests/node/bench_encoder.mjs [n=100000] [repeats=3] [pkgDir=pkg]
import { readFileSync } from 'node:fs';
import { fileURLToPath, pathToFileURL } from 'node:url';
import { dirname, join, resolve } from 'node:path';

const root = join(dirname(fileURLToPath(import.meta.url)), '..', '..');
const [nArg = '100000', repeatsArg = '3', pkgDir = 'pkg'] = process.argv.slice(2);
const dir = resolve(root, pkgDir);
const cascal = await import(pathToFileURL(join(dir, 'cascal.js')).href);
cascal.initSync({ module: readFileSync(join(dir, 'cascal_bg.wasm')) });

const n = Number(nArg);
// a seeded sweep: truth θ over [0, 2π), reading θ + e(θ) + white noise of 1e-6 rad
let s = 1;
const rand = () => ((s = (s * 48271) % 2147483647) / 2147483647);
const gauss = () => Math.sqrt(-2 * Math.log(rand() + 1e-300)) * Math.cos(2 * Math.PI * rand());
const truth = Float64Array.from({ length: n }, (_, i) => (2 * Math.PI * (i + rand())) / n);
const err = (t) => 1e-3 * Math.sin(t + 0.3) + 4e-4 * Math.sin(2 * t) + 1e-4 * Math.cos(5 * t) + 3e-5 * Math.sin(17 * t);
const reading = truth.map((t) => t + err(t) + 1e-6 * gauss());
const request = {
  x: reading, y: truth, mean: { type: 'input', dim: 0 },
  kernel: { type: 'periodic', period: 2 * Math.PI, lengthscale: 1, variance: 1e-6, fixed: ['period'], bounds: { lengthscale: [0.2, 10], variance: [1e-12, 1e-2] } },
  noise: { type: 'gaussian', variance: 1e-10, bounds: [1e-16, 1e-6] },
  optimize: { restarts: 0, maxIter: 60 },
};
const times = [];
let model;
for (let r = 0; r < Number(repeatsArg); r++) {
  const t0 = performance.now();
  model = cascal.fitGp(request);
  times.push((performance.now() - t0) / 1000);
}
// accuracy at held-out readings: the truth θ whose reading is q, by fixed-point iteration
const q = Float64Array.from({ length: 1000 }, (_, i) => (2 * Math.PI * (i + 0.5)) / 1000);
const t = q.map((x) => { let th = x; for (let k = 0; k < 20; k++) th = x - err(th); return th; });
const p = model.predict(q);
const rmsErr = Math.sqrt(p.mean.reduce((a, m, i) => a + (m - t[i]) ** 2, 0) / q.length);
const r = model.report();
times.sort((a, b) => a - b);
console.log(JSON.stringify({
  tool: 'cascal-wasm', node: process.version, n, engine: model.engine, reason: r.engine.reason, features: r.engine.features,
  fitSeconds: { min: times[0], max: times[times.length - 1], all: times }, floor: '≤ 3 s at n = 100000',
  denseEstimateSeconds: r.engine.cost.dense, fourierEstimateSeconds: r.engine.cost.fourier,
  evaluations: r.optimizer?.starts?.[0]?.evaluations, heldOutRmsRad: rmsErr, uncalibratedRmsRad: Math.sqrt(q.reduce((a, x, i) => a + (x - t[i]) ** 2, 0) / q.length),
  noiseVariance: model.noise().variance,
}));
