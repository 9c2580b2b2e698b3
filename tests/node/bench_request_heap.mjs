// Benchmark (not a test): the wasm heap a fitGp request of 10⁶ points costs on its way in.
// One fresh module per case (the heap only grows, so its size after the call is the peak):
// a 1-D Matérn-5/2 sweep with the hyperparameters kept (optimize: false) on the state-space
// engine, x and y as Float64Arrays and as plain arrays; and the way in alone: the same request
// with a kernel it rejects after reading x and y (the heap then holds what reading them cost).
// Run: node tests/node/bench_request_heap.mjs [n=1000000]   (CASCAL_PKG=/tmp/pkg to measure
// a package built by `.ci/build-pkg /tmp/pkg`; default ../../pkg)
import { readFileSync } from 'node:fs';
import { pathToFileURL } from 'node:url';
import { Worker, isMainThread, workerData, parentPort } from 'node:worker_threads';

const dir = process.env.CASCAL_PKG ? pathToFileURL(process.env.CASCAL_PKG + '/').href : new URL('../../pkg/', import.meta.url).href;
const n = Number(process.argv[2] ?? 1e6);

if (isMainThread) {
  const run = (typed, inOnly) => new Promise((resolve, reject) => {
    const w = new Worker(new URL(import.meta.url), { workerData: { typed, inOnly, n, dir } });
    w.on('message', resolve);
    w.on('error', reject);
  });
  for (const inOnly of [true, false]) {
    for (const typed of [true, false]) {
      const r = await run(typed, inOnly);
      const what = inOnly ? 'reading the request' : 'the fit';
      console.log(`N = ${n}, x and y as ${typed ? 'Float64Array' : 'plain arrays'}, ${what}: wasm heap ${r.before} MB before, ${r.after} MB after (+${r.after - r.before} MB; the data itself is ${(16 * n / 2 ** 20).toFixed(0)} MB), ${r.seconds} s${r.engine ? `, engine ${r.engine}` : `, ${r.error}`}`);
    }
  }
} else {
  const { typed, inOnly, n, dir } = workerData;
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
  const kernel = inOnly ? { type: 'no-such-kernel' } : { type: 'matern52', variance: 5, lengthscale: 5 };
  let engine = null;
  let error = null;
  try {
    engine = fitGp({ x: typed ? x : Array.from(x), y: typed ? y : Array.from(y), kernel, noise: { type: 'gaussian', variance: 0.04 }, optimize: false, engine: 'statespace' }).engine;
  } catch (e) {
    error = e.message.slice(0, 40);
  }
  parentPort.postMessage({ before, after: mb(), seconds: ((performance.now() - t0) / 1000).toFixed(2), engine, error });
}
