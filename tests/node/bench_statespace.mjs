// Benchmark (not a test): the state-space engine in Node/wasm, the floors of the long-sweep
// calibration: a Matérn-5/2 + noise sweep fitted with hyperparameter optimisation at
// N = 1e5 and 1e6, prediction with variance at 1e6 query points, and agreement with the
// dense engine at N = 2000, and a two-stage cascade in mode full (100 reference points on the
// dense engine, 1e5 sweep readings on the state-space engine) with its band coverage. Memory: the wasm heap (it only grows, so it is the peak) and the
// process's resident set.
// Run: node tests/node/bench_statespace.mjs [runs] [cascade]   ("cascade": that case alone;
// CASCADE_THREADS=1,2 for the thread counts, CASCADE_N1 the sweep's length, CASCADE_OPTIMIZE
// the optimiser options as JSON; STATESPACE_OPTIMIZE the single-stage fits')   (CASCAL_PKG=/tmp/ss-pkg to use a pkg built
// by `.ci/build-pkg /tmp/ss-pkg`; default ../../pkg)
import { readFileSync } from 'node:fs';
import { pathToFileURL } from 'node:url';

const dir = process.env.CASCAL_PKG ? pathToFileURL(process.env.CASCAL_PKG + '/').href : new URL('../../pkg/', import.meta.url).href;
const { initSync, fitGp, fitCascade } = await import(dir + 'cascal.js');
const wasm = initSync({ module: readFileSync(new URL('cascal_bg.wasm', dir)) });
const runs = Number(process.argv[2] ?? 3);

// a linear-stage sweep: x on [0, 100) mm, y = η(x) in μm + 0.2 μm noise (as tests/bench/statespace.rs)
function sweep(n, seed) {
  let s = BigInt(seed) * 6364136223846793005n + 1n;
  const u = () => {
    s = (s * 6364136223846793005n + 1442695040888963407n) & 0xffffffffffffffffn;
    return (Number(s >> 11n) + 0.5) / 2 ** 53;
  };
  const x = new Float64Array(n);
  const y = new Float64Array(n);
  for (let i = 0; i < n; i++) {
    x[i] = (i * 100) / n;
    const g = Math.sqrt(-2 * Math.log(u())) * Math.cos(2 * Math.PI * u());
    y[i] = 3 * Math.sin(0.21 * x[i]) + Math.cos(1.7 * x[i] + 0.3) + 0.2 * g;
  }
  return { x, y };
}

const kernel = { type: 'matern52', variance: 5, lengthscale: 5 };
const mb = () => ({ wasmHeapMB: Math.round(wasm.memory.buffer.byteLength / 2 ** 20), rssMB: Math.round(process.memoryUsage().rss / 2 ** 20) });
const range = (t) => [Math.min(...t), Math.max(...t)].map((v) => +v.toFixed(3));

// The two-stage sweep calibration in mm, as tests/bench/statespace.rs `two_stage` builds it.
function normals(seed) {
  let s = (BigInt(seed) * 6364136223846793005n + 1n) & 0xffffffffffffffffn;
  const u = () => {
    s = (s * 6364136223846793005n + 1442695040888963407n) & 0xffffffffffffffffn;
    return (Number(s >> 11n) + 0.5) / 2 ** 53;
  };
  return () => {
    const a = u();
    const b = u();
    return Math.sqrt(-2 * Math.log(a)) * Math.cos(2 * Math.PI * b);
  };
}
function twoStage(n1) {
  const eB = (p) => 2e-3 * Math.sin(0.05 * p) + 1e-3 * Math.cos(0.13 * p + 1);
  const eS = (p) => 5e-3 * Math.sin(0.21 * p) + 2e-3 * Math.cos(1.7 * p + 0.3);
  const g = normals(5);
  const p0 = Array.from({ length: 100 }, (_, i) => i + 0.5);
  const b0 = p0.map((p) => p + eB(p) + 1e-4 * g());
  const b1 = new Float64Array(n1);
  const s1 = new Float64Array(n1);
  for (let i = 0; i < n1; i++) {
    const p = (100 * i) / n1;
    b1[i] = p + eB(p) + 1e-4 * g();
  }
  for (let i = 0; i < n1; i++) {
    const p = (100 * i) / n1;
    s1[i] = p + eS(p) + 2e-4 * g();
  }
  const pt = Array.from({ length: 2000 }, (_, i) => 0.5 + (99 * ((i * 7919) % 2000)) / 2000);
  const st = pt.map((p) => p + eS(p) + 2e-4 * g());
  const request = {
    propagation: 'full',
    stages: [
      { input: b0, target: p0, kernel: { type: 'se', variance: 1e-5, lengthscale: 10 }, mean: { type: 'input', dim: 0 }, noise: { type: 'gaussian', variance: 1e-8 }, engine: 'dense' },
      { input: s1, reference: b1, kernel: { type: 'matern52', variance: 1e-5, lengthscale: 2 }, mean: { type: 'input', dim: 0 }, noise: { type: 'gaussian', variance: 1e-7 }, engine: 'statespace' },
    ],
  };
  return { request, st, pt };
}

if (process.argv[3] === 'cascade') {
  const n1 = Number(process.env.CASCADE_N1 ?? 100_000);
  const { request, st, pt } = twoStage(n1);
  // CASCADE_OPTIMIZE: the request's optimiser options as JSON (default: the defaults)
  if (process.env.CASCADE_OPTIMIZE) request.optimize = JSON.parse(process.env.CASCADE_OPTIMIZE);
  // CASCADE_THREADS=1,2: each count in turn; > 1 through the Node entry (each stage's
  // optimiser starts on worker threads)
  for (const threads of (process.env.CASCADE_THREADS ?? '1').split(',').map(Number)) {
  const fit = threads > 1 ? (await import(dir + 'cascal.node.js')).fitCascade : fitCascade;
  const times = [];
  let c = null;
  for (let r = 0; r < runs; r++) {
    if (c) c.free();
    const t = performance.now();
    c = fit({ ...request, threads });
    times.push((performance.now() - t) / 1000);
  }
  const tp = performance.now();
  const p = c.predict(st);
  const predictSeconds = +((performance.now() - tp) / 1000).toFixed(3);
  const covered = (z) => pt.filter((v, i) => Math.abs(v - p.mean[i]) <= z * Math.sqrt(p.variance[i])).length / pt.length;
  const rms = Math.sqrt(pt.reduce((a, v, i) => a + (v - p.mean[i]) ** 2, 0) / pt.length);
  const rep = c.report();
  const s1 = rep.stages[1];
  console.log(JSON.stringify({ case: 'two-stage cascade', n1, threads, optimize: request.optimize ?? 'default', seconds: range(times), runs, engine: s1.engine?.name ?? s1.engine, propagatedRank: s1.propagatedRank, rmsMicrons: +(rms * 1e3).toFixed(4), coverage95: covered(1.959964), coverage99: covered(2.575829), predictSeconds, ...mb() }));
  }
  process.exit(0);
}

// STATESPACE_OPTIMIZE: the single-stage fits' optimiser options as JSON (default: the defaults)
const optimize = process.env.STATESPACE_OPTIMIZE ? { optimize: JSON.parse(process.env.STATESPACE_OPTIMIZE) } : {};
let big = null;
for (const n of [100_000, 1_000_000]) {
  const { x, y } = sweep(n, 3);
  const times = [];
  let report = null;
  for (let r = 0; r < runs; r++) {
    const t = performance.now();
    const model = fitGp({ x, y, kernel, noise: { type: 'gaussian', variance: 0.1 }, engine: 'auto', ...optimize });
    times.push((performance.now() - t) / 1000);
    report = model.report();
    if (n === 1_000_000 && r === runs - 1) big = model;
    else model.free();
  }
  // with the starts on a subset: evaluations on the subset, then on all rows
  const sum = (starts) => starts.reduce((a, s) => a + s.evaluations, 0);
  const sub = report.optimizer.subsample;
  const evaluations = sub ? { subset: sum(report.optimizer.starts.slice(0, sub.starts)), rows: sub.rows, all: sum(report.optimizer.starts.slice(sub.starts)) } : sum(report.optimizer.starts);
  console.log(JSON.stringify({ case: 'fit', n, seconds: range(times), runs, engine: report.engine.name, evaluations, lml: report.logMarginalLikelihood, ...mb() }));
}

{
  const n = 1_000_000;
  const xq = new Float64Array(n);
  for (let i = 0; i < n; i++) xq[i] = (((i * 2654435761) % n) * 100) / n + 3e-5;
  const times = [];
  for (let r = 0; r < runs; r++) {
    const t = performance.now();
    const p = big.predict(xq);
    times.push((performance.now() - t) / 1000);
    if (p.variance.length !== n) throw new Error('variance length');
  }
  console.log(JSON.stringify({ case: 'predict', queries: n, seconds: range(times), runs, ...mb() }));
  big.free();
}

{
  const { x, y } = sweep(2000, 1);
  const xq = Array.from({ length: 500 }, (_, i) => ((i * 7919) % 500) * 0.23 - 5);
  const fit = (engine) => fitGp({ x, y, kernel, noise: { type: 'gaussian', variance: 0.04 }, engine, optimize: false });
  const [a, b] = [fit('statespace'), fit('dense')];
  const [pa, pb] = [a.predict(xq), b.predict(xq)];
  const rel = (u, v) => Math.abs(u - v) / Math.max(Math.abs(u), Math.abs(v), 1e-300);
  let mean = 0;
  let std = 0;
  for (let i = 0; i < xq.length; i++) {
    mean = Math.max(mean, Math.abs(pa.mean[i] - pb.mean[i]) / Math.max(Math.abs(pb.mean[i]), 1e-3));
    std = Math.max(std, rel(Math.sqrt(pa.variance[i]), Math.sqrt(pb.variance[i])));
  }
  console.log(JSON.stringify({ case: 'dense agreement', n: 2000, lml: rel(a.logMarginalLikelihood(), b.logMarginalLikelihood()), mean, std }));
}
