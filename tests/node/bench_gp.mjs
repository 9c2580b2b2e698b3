// Benchmark (not a test): the same fits as tests/bench/gp_fit.rs, in Node through pkg/.
// Run: node tests/node/bench_gp.mjs [250 500 ...]   (one JSON object per size)
import { readFileSync } from 'node:fs';
import { initSync, fitGp } from '../../pkg/cascal.js';

initSync({ module: readFileSync(new URL('../../pkg/cascal_bg.wasm', import.meta.url)) });

const sizes = process.argv.slice(2).map(Number).filter(Boolean);
for (const n of sizes.length ? sizes : [250, 500, 1000, 2000]) {
  const x = new Float64Array(n);
  const y = new Float64Array(n);
  for (let k = 0; k < n; k++) {
    x[k] = k / (n - 1);
    y[k] = Math.sin(2 * Math.PI * 3 * x[k]) + 0.3 * Math.sin(2 * Math.PI * 7.3 * x[k] + 0.4) + 0.05 * Math.sin(1234.567 * k);
  }
  const t = performance.now();
  const model = fitGp({
    x, y,
    kernel: { type: 'se', variance: 1.0, lengthscale: 0.1 },
    noise: { type: 'gaussian', variance: 1e-2, bounds: [1e-5, 1e5] },
    optimize: { restarts: 2, maxIter: 200, seed: 0 },
  });
  const seconds = (performance.now() - t) / 1000;
  const k = model.kernel();
  console.log(JSON.stringify({ tool: 'wasm', n, seconds, lml: model.logMarginalLikelihood(), variance: k.variance, lengthscale: k.lengthscale, noise: model.noise().variance }));
  model.free();
}
