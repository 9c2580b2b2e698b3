// Node/wasm timing of the 2-DOF CPA cascade at N1 = 6400 (thesis §4.5.4): per axis
// fitCascade(cpaPreset) with the readings (the engine choice: stage 0 dense, stage 1 Fourier;
// hyperparameter selection included; no cross-validation)
// and a 10⁴-point prediction of mean and (honest) variance, min of 3. The two axes share nothing, so they run in
// two worker threads at once (one wasm instance each, as the page's workers do); `serial`
// runs them one after the other in this thread instead.
//   node tests/node/bench_cpa.mjs [seed=0] [propagation=none] [form=product] [pkgDir=pkg] [parallel|serial]
import { readFileSync } from 'node:fs';
import { fileURLToPath, pathToFileURL } from 'node:url';
import { dirname, join, resolve } from 'node:path';
import { Worker, isMainThread, parentPort, workerData } from 'node:worker_threads';

const root = join(dirname(fileURLToPath(import.meta.url)), '..', '..');

async function load(dir) {
  const cascal = await import(pathToFileURL(join(dir, 'cascal.js')).href);
  cascal.initSync({ module: readFileSync(join(dir, 'cascal_bg.wasm')) });
  return cascal;
}

const column = (p, d) => Float64Array.from({ length: p.data.length / p.dims }, (_, i) => p.data[i * p.dims + d]);
const rms = (a, b) => Math.sqrt(a.reduce((acc, v, i) => acc + (v - b[i]) ** 2, 0) / a.length);

/// One axis: fit, predict 10⁴ points, held-out RMS.
function runAxis(cascal, s, axis, propagation, form) {
  const q = { data: Float64Array.from({ length: 20000 }, (_, i) => ((i * 0.7548776662) % 1) * 2 * Math.PI), dims: 2 };
  const t0 = performance.now();
  const preset = cascal.cpaPreset({ axis, form });
  const c = cascal.fitCascade({ ...preset, propagation, stages: [
    { ...preset.stages[0], input: s.stage0.ptb, target: column(s.stage0.theodolite, axis) },
    { ...preset.stages[1], input: s.stage1.cpa, reference: s.stage1.ptb },
  ] });
  const fitSeconds = (performance.now() - t0) / 1000;
  // min of 3 (as the native bench): in parallel mode the first axis predicts while the other
  // worker is still fitting on the second core
  let predict1e4Seconds = Infinity;
  for (let k = 0; k < 3; k++) {
    const t1 = performance.now();
    c.predict(q);
    predict1e4Seconds = Math.min(predict1e4Seconds, (performance.now() - t1) / 1000);
  }
  const heldOutRms = rms(c.predict(s.heldOut.cpa).mean, column(s.heldOut.truth, axis));
  const r = c.report().stages[1];
  return { axis, fitSeconds, predict1e4Seconds, heldOutRms, engines: c.report().stages.map((st) => st.engine), featureColumns: r.features, evaluations: r.optimizer?.starts?.[0]?.evaluations };
}

if (isMainThread) {
  const [seed = '0', propagation = 'none', form = 'product', pkgDir = 'pkg', mode = 'parallel'] = process.argv.slice(2);
  const dir = resolve(root, pkgDir);
  let axes;
  const t0 = performance.now();
  if (mode === 'serial') {
    const cascal = await load(dir);
    const s = cascal.simulateCpa({ seed: Number(seed) });
    const start = performance.now();
    axes = [0, 1].map((axis) => runAxis(cascal, s, axis, propagation, form));
    var wall = (performance.now() - start) / 1000;
  } else {
    // Workers load and simulate first, then start their fits together on "go".
    const workers = [0, 1].map((axis) => new Worker(fileURLToPath(import.meta.url), { workerData: { dir, seed: Number(seed), axis, propagation, form } }));
    await Promise.all(workers.map((w) => new Promise((ok) => w.once('message', ok))));
    const start = performance.now();
    const done = workers.map((w) => new Promise((ok, fail) => { w.once('message', ok); w.once('error', fail); }));
    workers.forEach((w) => w.postMessage('go'));
    axes = await Promise.all(done);
    var wall = (performance.now() - start) / 1000;
    workers.forEach((w) => w.terminate());
  }
  console.log(JSON.stringify({
    tool: 'cascal-wasm', node: process.version, seed: Number(seed), propagation, form, n1: 6400, mode, axes,
    fitSecondsBothAxesWall: wall, setupSeconds: (performance.now() - t0) / 1000 - wall, rssMB: process.memoryUsage().rss / 1e6,
  }));
} else {
  const { dir, seed, axis, propagation, form } = workerData;
  const cascal = await load(dir);
  const s = cascal.simulateCpa({ seed });
  parentPort.postMessage('ready');
  parentPort.once('message', () => parentPort.postMessage(runAxis(cascal, s, axis, propagation, form)));
}
