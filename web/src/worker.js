// The compute worker: every call into the wasm engine runs here, never on the page's thread.
// Started from a blob: URL by worker-client.js; the page posts the wasm bytes and we
// instantiate synchronously (initSync), so no URL is ever fetched from inside the worker.
import * as cascal from '../../pkg/cascal.js';
import { overviewRows } from './thin.js';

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

function rms(values) {
  let s = 0;
  for (const v of values) s += v * v;
  return Math.sqrt(s / values.length);
}

const ops = {
  init({ wasm }) {
    wasmMemory = cascal.initSync({ module: wasm }).memory;
    const exports = Object.keys(cascal).filter((k) => !k.startsWith('__') && k !== 'default' && k !== 'initSync');
    return { version: cascal.version(), exports };
  },
  // The engine's parser, whole file at once (linear in its length since 0d9edc0).
  parseCsv({ text, name, units }) {
    return cascal.parseCsv(text, { name, units });
  },
  // Rows of (x, y) to draw in the Data view's overview (display only, see thin.js).
  overviewRows({ x, y, err }) {
    return { rows: Int32Array.from(overviewRows(x, y, err)) };
  },
  kernelInfo({ kernel }) {
    return cascal.kernelInfo(kernel);
  },
  // One GP stage: fit, then everything the fit view shows (residuals at the training inputs).
  fit({ key, request }) {
    const started = performance.now();
    const model = cascal.GpModel.fit(request);
    const seconds = (performance.now() - started) / 1000;
    models.set(key, model);
    const train = model.predict(request.x, {});
    const residual = new Float64Array(request.y.length);
    for (let i = 0; i < residual.length; i++) residual[i] = request.y[i] - train.mean[i];
    return {
      key,
      json: model.toJSON(),
      kernel: model.kernel(),
      noise: model.noise(),
      mean: model.mean(),
      lml: model.logMarginalLikelihood(),
      jitter: model.jitter(),
      report: model.report(),
      residual,
      residualRms: rms(residual),
      trainMean: train.mean,
      trainVariance: train.variance,
      seconds,
    };
  },
  load({ ref }) {
    const m = modelFor(ref);
    return { kernel: m.kernel(), noise: m.noise(), mean: m.mean(), lml: m.logMarginalLikelihood(), jitter: m.jitter(), report: m.report() };
  },
  predict({ ref, xq, cov }) {
    return modelFor(ref).predict(xq, { cov: !!cov });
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
  // The cascade in the chosen propagation mode beside its baselines (thesis §2.5):
  // Alternative 1 = propagation "none" (stages fitted independently, no uncertainty passed
  // on) and Alternative 2 = the lookup-table cascade. Predictions at `xq`; with `truth`
  // (a simulated case) also J = RMS(f̂ − f) of eq. 2.27.
  cascadeBaselines({ key, request, lookup, xq, truth }, progress) {
    const methods = [request.propagation || 'full'];
    if (methods[0] !== 'none') methods.push('none');
    const total = methods.length + (lookup ? 1 : 0);
    const out = { methods: [], xq };
    const score = (mean) => {
      if (!truth) return null;
      let s = 0;
      for (let i = 0; i < truth.length; i++) s += (mean[i] - truth[i]) ** 2;
      return Math.sqrt(s / truth.length);
    };
    methods.forEach((propagation, k) => {
      const t0 = performance.now();
      const c = cascal.fitCascade({ ...request, propagation });
      const seconds = (performance.now() - t0) / 1000;
      const p = c.predict(xq, {});
      const stages = [];
      for (let s = 0; s < c.nStages; s++) {
        const m = c.stage(s);
        stages.push({ lml: m.logMarginalLikelihood(), kernel: m.kernel(), noise: m.noise(), jitter: m.jitter() });
        m.free();
      }
      // The cascade stays in this worker by key; its file (~0.2 MB) is not shipped to the page.
      if (k === 0) models.set(key, c); else c.free();
      out.methods.push({ name: propagation === 'none' ? 'none (Alternative 1)' : propagation, propagation, mean: p.mean, variance: p.variance, J: score(p.mean), seconds, stages });
      progress({ done: k + 1, total });
    });
    if (lookup) {
      const t0 = performance.now();
      const lut = cascal.fitLookupCascade(lookup);
      const p = lut.predict(xq);
      lut.free();
      out.methods.push({ name: 'lookup table (Alternative 2)', propagation: 'lookup', mean: p.mean, variance: null, J: score(p.mean), seconds: (performance.now() - t0) / 1000, stages: [] });
      progress({ done: total, total });
    }
    return out;
  },
  // The inverse optical kinematic model F̂(φ) (thesis §5): fit on an alignment data set,
  // its error on held-out orientations, and the closed-loop alignment it drives beside the
  // loop driven by the exact kinematics.
  opsInverseStudy({ geometry, spec, heldoutSpec, method, closedLoop }) {
    const data = cascal.simulateAlignmentData(geometry, spec);
    const heldout = cascal.simulateAlignmentData(geometry, heldoutSpec);
    const inv = cascal.fitOpsInverse(data, { method });
    const out = {
      method, data, heldout,
      fitTimeMs: inv.fitTimeMs,
      describe: inv.describe(),
      accuracy: inv.accuracy(heldout),
      prediction: inv.predict(heldout),
      loop: inv.simulateClosedLoop(geometry, closedLoop),
      exactLoop: cascal.simulateOpsClosedLoop(geometry, closedLoop),
    };
    inv.free();
    return out;
  },
  // One axis of the 2-DOF CPA case (thesis §4.5.4), axis 0 = z or 1 = x: simulate (the
  // simulation depends on the seed alone, so the two axes' workers draw the same data), then
  // the GP cascade fitCpa (stage 0 PTB → theodolite, stage 1 CPA → PTB) and the bilinear
  // lookup table fitCpaLookup; predictions on the training grid (stage1.cpa) and at the
  // held-out cell centres (heldOut.cpa). Fit seconds are measured here (performance.now()).
  // The CPA view runs the two axes in two workers at once and assembles the study.
  cpaAxis({ seed, teeth, n1, propagation, form, optimize, axis }, progress) {
    if (axis !== 0 && axis !== 1) throw new Error(`axis: expected 0 (z) or 1 (x), got ${axis}`);
    const sim = cascal.simulateCpa(n1 ? { seed, teeth, n1 } : { seed, teeth });
    const total = 2;
    const col = (pts, i) => { const n = pts.data.length / pts.dims, out = new Float64Array(n); for (let r = 0; r < n; r++) out[r] = pts.data[r * pts.dims + i]; return out; };
    const stage0 = { input: sim.stage0.ptb, target: axis === 0 ? sim.stage0.theodolite.z : sim.stage0.theodolite.x };
    const stage1 = { input: sim.stage1.cpa, reference: sim.stage1.ptb };
    let t0 = performance.now();
    const cal = cascal.fitCpa({ stage0, stage1, axis, teeth, form, propagation, ...(optimize ? { optimize } : {}) });
    const seconds = (performance.now() - t0) / 1000;
    const json = cal.toJSON();
    const train = cal.predict(sim.stage1.cpa);
    const held = cal.predict(sim.heldOut.cpa);
    cal.free();
    progress({ done: 1, total });
    t0 = performance.now();
    const lut = cascal.fitCpaLookup({ stage0, stage1, axis });
    const lutSeconds = (performance.now() - t0) / 1000;
    const lutTrain = lut.predict(sim.stage1.cpa);
    const lutHeld = lut.predict(sim.heldOut.cpa);
    lut.free();
    progress({ done: 2, total });
    return {
      n0: sim.stage0.truth.data.length / 2, n1: sim.stage1.truth.data.length / 2, nHeld: sim.heldOut.truth.data.length / 2, heldTruth: sim.heldOut.truth.data,
      axis: {
        axis,
        cascade: { json, seconds, trainMean: train.mean, heldMean: held.mean, heldVariance: held.variance },
        lookup: { seconds: lutSeconds, trainMean: lutTrain, heldMean: lutHeld },
        trainTruth: col(sim.stage1.truth, axis), trainCpa: col(sim.stage1.cpa, axis),
        heldTruth: col(sim.heldOut.truth, axis), heldCpa: col(sim.heldOut.cpa, axis),
      },
    };
  },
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
