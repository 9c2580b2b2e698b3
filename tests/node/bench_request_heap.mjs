// Benchmark (not a test): the wasm heap a fitGp request of 10⁶ points costs on its way in.
// One fresh module per case (the heap only grows, so its size after the call is the peak):
// a 1-D Matérn-5/2 sweep with the hyperparameters kept (optimize: false) on the state-space
// engine, x and y as Float64Arrays and as plain arrays.
// Run: node tests/node/bench_request_heap.mjs [n=1000000]   (CASCAL_PKG=/tmp/pkg to measure
// a package built by `.ci/build-pkg /tmp/pkg`; default ../../pkg)
import { readFileSync } from 'node:fs';
import { pathToFileURL } from 'node:url';
import { Worker, isMainThread, workerData, parentPort } from 'node:worker_threads';

const dir = process.env.CASCAL_PKG ? pathToFileURL(process.env.CASCAL_PKG + '/').href : new URL('../../pkg/', import.meta.url).href;
const n = Number(process.argv[2] ?? 1e6);

if (isMainThread) {
  const run = (typed) => new Promise((resolve, reject) => {
    const w = new Worker(new URL(import.meta.url), { workerData: { typed, n, dir } });
    w.on('message', resolve);
    w.on('error', reject);
  });
  for (const typed of [true, false]) {
    const r = await run(typed);
    console.log(`N = ${n}, x and y as ${typed ? 'Float64Array' : 'plain arrays'}: wasm heap ${r.before} MB before, ${r.after} MB after the fit (+${r.after - r.before} MB; the data itself is ${(16 * n / 2 ** 20).toFixed(0)} MB), ${r.seconds} s, engine ${r.engine}`);
  }
} else {
  const { typed, n, dir } = workerData;
  const { initSync, fitGp } = await import(dir + 'cascal.js');
  const wasm = initSync({ module: readFileSync(new URL('cascal_bg.wasm', dir)) });
  const mb = () => Math.round(wasm.memory.buffer.byteLength / 2 ** 20);
  const x = new Float64Array(n);
  const y = new Float64Array(n);
  for (let i = 0; i < n; i++) {
    x[i] = (i * 100) / n;
    y[i] = 3 * Math.sin(0.21 * x[i]) + Math.cos(1.7 * x[i] + 0.3);
  }
  const before = mb();
  const t0 = performance.now();
  const m = fitGp({ x: typed ? x : Array.from(x), y: typed ? y : Array.from(y), kernel: { type: 'matern52', variance: 5, lengthscale: 5 }, noise: { type: 'gaussian', variance: 0.04 }, optimize: false, engine: 'statespace' });
  parentPort.postMessage({ before, after: mb(), seconds: ((performance.now() - t0) / 1000).toFixed(2), engine: m.engine });
}
