// Benchmark (not a test): tests/bench/spectra.rs in Node/wasm through pkg/ — Case 3.1
// (N = 20, M = 1000 grid), exact PSD and Monte Carlo with M_C = 1000.
// Run: node tests/node/bench_spectra.mjs
import { readFileSync } from 'node:fs';
import { initSync, fitGp, uncertaintyPsd } from '../../pkg/cascal.js';

initSync({ module: readFileSync(new URL('../../pkg/cascal_bg.wasm', import.meta.url)) });
const [m, dx, n] = [1000, 1e-3, 20];
const x = Array.from({ length: n }, (_, i) => i / (n - 1));
const model = fitGp({ x, y: x.map(v => 1e-2 * Math.sin(9 * v)), kernel: { type: 'se', variance: 1e-4, lengthscale: 0.05 },
  noise: { type: 'gaussian', variance: 1e-8, fixed: true }, optimize: false });
const grid = Float64Array.from({ length: m }, (_, k) => k * dx);
for (const options of [{ method: 'exact' }, { method: 'montecarlo', samples: 1000, seed: 1 }]) {
  const t = performance.now();
  const r = uncertaintyPsd(model, grid, options);
  const seconds = (performance.now() - t) / 1000;
  console.log(JSON.stringify({ tool: 'wasm', method: options.method, m, samples: options.samples ?? 0, seconds, totalPower: r.totalPower }));
}
model.free();
