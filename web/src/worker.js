// The compute worker: every call into the wasm engine runs here, never on the page's thread.
// Started from a blob: URL by worker-client.js; the page posts the wasm bytes and we
// instantiate synchronously (initSync), so no URL is ever fetched from inside the worker.
// This file is transport only: a message names an operation and its arguments, the
// operation calls the wasm export (or one of worker-composites.js, the operations that are
// more than one call), and the result, progress or error goes back to the page.
import * as cascal from '../../pkg/cascal.js';
import * as composites from './worker-composites.js';

// Models live in the worker by key; the page keeps each model's JSON file and re-sends it
// when a fresh worker (after a cancel) does not know the key. Loading a model file
// re-conditions with the same arithmetic, so predictions stay bit-identical.
const models = new Map();
let wasmMemory = null; // this worker's WebAssembly.Memory (its size is the worker's engine heap)
const memoryBytes = () => (wasmMemory ? wasmMemory.buffer.byteLength : null);

function modelFor(ref) {
  if (models.has(ref.key)) return models.get(ref.key);
  const cls = ref.kind === 'cascade' ? cascal.Cascade : cascal.GpModel;
  const m = cls.fromJSON(typeof ref.json === 'string' ? ref.json : JSON.stringify(ref.json));
  models.set(ref.key, m);
  return m;
}

// Typed arrays go back as transferables (no copy); plain JSON values pass through.
function transferables(value, out = new Set()) {
  if (ArrayBuffer.isView(value)) out.add(value.buffer);
  else if (value && typeof value === 'object') for (const v of Object.values(value)) transferables(v, out);
  return out;
}

// The engine's onProgress events of one fit, forwarded to the page at most every 100 ms (and
// at each stage's start), with the fit's elapsed seconds measured here
// when the event does not carry them and the method's index for the page's time left.
function progressRelay(progress, method) {
  const t0 = performance.now();
  let lastPost = 0, lastStage = -1;
  return (ev) => {
    const now = performance.now();
    const expected = ev.expectedEvaluations ?? ev.maxEvaluations;
    if (ev.stage === lastStage && now - lastPost < 100) return;
    lastPost = now; lastStage = ev.stage;
    progress({ method, stage: ev.stage, stages: ev.stages, evaluation: ev.evaluation, expectedEvaluations: expected, maxEvaluations: ev.maxEvaluations ?? expected,
      elapsedSeconds: ev.elapsedSeconds ?? (now - t0) / 1000, engine: ev.engine });
  };
}

// What the composite operations may use of this worker (see worker-composites.js).
const io = (progress) => ({
  relay: (method) => progressRelay(progress, method),
  progress,
  model: modelFor,
  keep: (key, model) => { models.set(key, model); },
});

const ops = {
  init({ wasm }) {
    wasmMemory = cascal.initSync({ module: wasm }).memory;
    const exports = Object.keys(cascal).filter((k) => !k.startsWith('__') && k !== 'default' && k !== 'initSync');
    return { version: cascal.version(), exports };
  },
  // The engine's parser, whole file at once (linear in its length).
  parseCsv({ text, name, units }) {
    return cascal.parseCsv(text, { name, units });
  },
  overviewSeries: (args) => composites.overviewSeries(args),
  kernelInfo({ kernel }) {
    return cascal.kernelInfo(kernel);
  },
  // A stage's fit with its residuals, part of it on several workers, another optimum of it.
  fit: (args, progress) => composites.fit(args, io(progress)),
  fitStarts: (args, progress) => composites.fitStarts(args, io(progress)),
  atOptimum: (args, progress) => composites.atOptimum(args, io(progress)),
  // Reopen a model or cascade file ahead of its use (the Export view does it for the
  // cascades fitted in other workers, so Report… and exports start at once).
  warm({ ref }) {
    modelFor(ref);
    return true;
  },
  load({ ref }) {
    const m = modelFor(ref);
    return { kernel: m.kernel(), noise: m.noise(), mean: m.mean(), lml: m.logMarginalLikelihood(), jitter: m.jitter(), report: m.report() };
  },
  predict({ ref, xq, cov }) {
    return modelFor(ref).predict(xq, { cov: !!cov });
  },
  // A deployable correction of a fitted model or cascade (exportCorrection): the file object
  // and texts.
  exportCorrection({ ref, options }) {
    return cascal.exportCorrection(modelFor(ref), options);
  },
  // The calibration report (calibrationReport) of fitted models and cascades by ref, with
  // the measurement files, validation results and error budget the page passes.
  calibrationReport({ subjects, ...rest }) {
    return cascal.calibrationReport({ subjects: subjects.map((s) => ({ name: s.name, source: modelFor(s.ref) })), ...rest });
  },
  sample({ ref, xq, n, seed }) {
    return modelFor(ref).sample(xq, n, seed);
  },
  // Any free function of the API by name (spectra, kinematics, simulations, ...): the page
  // checks the name against `exports` from init first, so a missing one fails loudly here.
  call({ fn, args }) {
    if (typeof cascal[fn] !== 'function') throw new Error(`${fn} is not in this build of pkg/cascal.js`);
    return cascal[fn](...args);
  },
  // The Fit view's cascade comparison, model files, the OPS and CPA studies (see there).
  cascadeAxis: (args, progress) => composites.cascadeAxis(args, io(progress)),
  openModel: (args, progress) => composites.openModel(args, io(progress)),
  opticalGains: (args) => composites.opticalGains(args),
  opsInverseStudy: (args) => composites.opsInverseStudy(args),
  cpaAxis: (args, progress) => composites.cpaAxis(args, io(progress)),
  // One shard of a Monte Carlo study, reporting progress as runs finish, with the size of
  // this worker's wasm memory (it only grows: a leak per run would show as steady growth).
  monteCarlo({ spec }, progress) {
    const onProgress = (a, b) => progress({ ...(typeof a === 'object' ? { done: a.done, total: a.total } : { done: a, total: b }), wasmBytes: memoryBytes() });
    const r = cascal.monteCarloCase2({ ...spec, onProgress });
    r.wasmBytes = memoryBytes();
    return r;
  },
  // Posterior uncertainty PSD of a model this worker holds (uncertaintyPsd takes the model).
  posteriorPsd({ ref, grid, options }) {
    return cascal.uncertaintyPsd(modelFor(ref), grid, options);
  },
  // The same along a motion x(t) sampled at uniform times (Procedure 3): temporalPsd(model,
  // {trajectory: {t, x}, ...}) with Δt as the sample spacing; frequencies in Hz.
  trajectoryPsd({ ref, trajectory, options }) {
    return cascal.temporalPsd(modelFor(ref), { ...options, trajectory });
  },
  // A record of sweeps in both directions calibrated (the Sweeps view).
  calibrateSweeps: (args) => composites.calibrateSweeps(args),
  // Measurement plans on one fitted model (thesis ch. 6).
  plan: (args, progress) => composites.plan(args, io(progress)),
};

self.onmessage = (event) => {
  const { id, op, args } = event.data;
  const progress = (p) => self.postMessage({ id, progress: p });
  try {
    if (!ops[op]) throw new Error(`unknown worker operation ${op}`);
    const result = ops[op](args, progress);
    self.postMessage({ id, result }, [...transferables(result)]);
  } catch (e) {
    self.postMessage({ id, error: String(e && e.message ? e.message : e) });
  }
};
