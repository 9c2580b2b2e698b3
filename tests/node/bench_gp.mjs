// Benchmark (not a test): the same fits as tests/bench/gp_fit.rs, in Node through pkg/'s
// Node entry, on 1 and more threads (`threads`: the optimiser's starts on worker threads).
// Run: node tests/node/bench_gp.mjs [250 500 ...] [--threads 1,2] (env GP_FIT_SUBSAMPLE as in
// gp_fit.rs; one JSON object per size and thread count; the worker pool is started by an
// untimed warm-up fit first)
import { availableParallelism, cpus } from 'node:os';
import { fitGp } from '../../pkg/cascal.node.js';

const args = process.argv.slice(2);
const ti = args.indexOf('--threads');
const threadList = ti >= 0 ? args[ti + 1].split(',').map(Number) : [1, availableParallelism()];
const sizes = args.filter((a, i) => i !== ti && i !== ti + 1).map(Number).filter(Boolean);

function data(n) {
  const x = new Float64Array(n);
  const y = new Float64Array(n);
  for (let k = 0; k < n; k++) {
    x[k] = k / (n - 1);
    y[k] = Math.sin(2 * Math.PI * 3 * x[k]) + 0.3 * Math.sin(2 * Math.PI * 7.3 * x[k] + 0.4) + 0.05 * Math.sin(1234.567 * k);
  }
  return { x, y };
}

const request = (n, threads) => ({
  ...data(n),
  // scikit-learn's bounds, given: unset ones would scale with the data (crate/gp/bounds.rs)
  kernel: { type: 'se', variance: 1.0, lengthscale: 0.1, bounds: { variance: [1e-5, 1e5], lengthscale: [1e-5, 1e5] } },
  noise: { type: 'gaussian', variance: 1e-2, bounds: [1e-5, 1e5] },
  // GP_FIT_SUBSAMPLE: optimize.subsample (0: every start on all rows, the baseline)
  optimize: { restarts: 2, maxIter: 200, seed: 0, ...(process.env.GP_FIT_SUBSAMPLE ? { subsample: Number(process.env.GP_FIT_SUBSAMPLE) } : {}) },
  threads,
});

// warm-up: starts the workers (and compiles the wasm in each) outside the timed fits
fitGp(request(60, Math.max(...threadList))).free();
const machine = `${cpus()[0]?.model ?? '?'} (${availableParallelism()} logical CPUs)`;
for (const n of sizes.length ? sizes : [250, 500, 1000, 2000]) {
  for (const threads of threadList) {
    const t = performance.now();
    const model = fitGp(request(n, threads));
    const seconds = (performance.now() - t) / 1000;
    const k = model.kernel();
    const evaluations = model.report().optimizer.starts.reduce((s, r) => s + r.evaluations, 0);
    console.log(JSON.stringify({ tool: 'wasm', n, threads, seconds, lml: model.logMarginalLikelihood(), variance: k.variance, lengthscale: k.lengthscale, noise: model.noise().variance, evaluations, machine }));
    model.free();
  }
}
