// The compute worker's operations that are more than one call into the wasm API: a fit with
// the residuals the Fit view shows, the cascade method comparison of one axis, the CPA and
// OPS studies, measurement plans, model files opened in the page, a calibration of sweeps
// with the curves the Sweeps view draws (and, with no wasm call at
// all, the Data view's overview thinning). worker.js dispatches to them; each is written so
// that it can later become one call into the Rust core.
//
// `io` is what the worker lends them: io.relay(method) makes an onProgress callback that
// forwards the engine's events to the page (tagged with the method's index), io.progress(p)
// posts a progress report as is, io.model(ref) is the worker's model of a ref (reopened from
// its JSON when this worker does not hold it), io.keep(key, model) keeps a model by key.
import * as cascal from '../../pkg/cascal.js';
import { overviewSeries as thinSeries } from './thin.js';

function rms(values) {
  let s = 0;
  for (const v of values) s += v * v;
  return Math.sqrt(s / values.length);
}

// A fitted stage model, kept under `key`, and what the fit view shows of it (residuals at the
// training inputs).
function fitResult(io, key, model, request, seconds) {
  io.keep(key, model);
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
}

// The Data view's overview series of (x, y) in display units (display only, see thin.js).
export function overviewSeries({ x, y, ...how }) {
  return thinSeries(x, y, how);
}

// One GP stage: fit, then everything the fit view shows (residuals at the training inputs).
// The fit runs as a one-stage cascade, whose stage 0 is the model fitGp gives (the
// same model file), because fitCascade reports every likelihood evaluation (onProgress).
export function fit({ key, request }, io) {
  const started = performance.now();
  let model;
  if (typeof cascal.estimateCascade === 'function') {
    const { x, y, jitter, ...spec } = request;
    const c = cascal.fitCascade({ stages: [{ input: x, target: y, ...spec }], ...(jitter !== undefined ? { jitter } : {}), onProgress: io.relay(0) });
    model = c.stage(0);
    c.free();
  } else model = cascal.fitGp(request);
  const seconds = (performance.now() - started) / 1000;
  return fitResult(io, key, model, request, seconds);
}

// Part of `fit` on several workers (the page's driver, cascal.starts.js): the one-stage
// cascade's batched fit (fitCascadeStarts) with `batches`; the reports of the starts it ran
// (JSON-safe), and, once the batches decide the optimisation, the fit as `fit` returns it
// (kept under `key`). Its progress events count this call's evaluations only.
export function fitStarts({ key, request, batches }, io) {
  const { x, y, jitter, ...spec } = request;
  const r = cascal.fitCascadeStarts({ stages: [{ input: x, target: y, ...spec }], ...(jitter !== undefined ? { jitter } : {}), onProgress: io.relay(0) }, batches);
  const out = { optimization: r.optimization, planned: r.planned, used: r.used, agree: r.agree, reports: JSON.parse(JSON.stringify(r.reports)) };
  if (r.cascade) {
    const model = r.cascade.stage(0);
    r.cascade.free();
    out.cascade = key;
    out.fit = fitResult(io, key, model, request, 0);
  }
  return out;
}

// The stage's model at another of its fit's distinct optima (GpModel.atOptimum), with
// everything the fit view shows, as `fit` returns it.
export function atOptimum({ ref, key, optimum, request }, io) {
  const started = performance.now();
  const model = io.model(ref).atOptimum(optimum);
  return fitResult(io, key, model, request, (performance.now() - started) / 1000);
}

// One output axis of a cascade comparison (thesis §2.5): the cascade in each propagation
// mode of `methods` (the chosen one first, then Alternative 1 = "none" when different) and
// the lookup table (Alternative 2: the 1-D cascade of tables, or for the 2-DOF case the
// bilinear table of this axis). Predictions at `xq` and along `sweeps` (the calibration
// plots); with `truth` (a simulated case) J = RMS(f̂ − f) of eq. 2.27. The first method's
// cascade stays in this worker by key, and its model file (JSON text) goes to the page.
// The engine's onProgress events go to the page, at most every 100 ms and at each stage's
// start, tagged with the method's index. `methodOffset`: the index of `methods[0]` in the
// comparison when its methods are split over workers (the first method is the one kept).
export function cascadeAxis({ key, request, methods, methodOffset = 0, lookup, xq, truth, sweeps = [] }, io) {
  const out = { methods: [], sweeps: sweeps.map(() => []), lookup: null };
  const score = (mean) => {
    if (!truth) return null;
    let s = 0;
    for (let i = 0; i < truth.length; i++) s += (mean[i] - truth[i]) ** 2;
    return Math.sqrt(s / truth.length);
  };
  methods.forEach((propagation, k) => {
    const method = methodOffset + k;
    const onProgress = io.relay(method);
    const t0 = performance.now();
    const c = cascal.fitCascade({ ...request, propagation, onProgress });
    const seconds = (performance.now() - t0) / 1000;
    const p = c.predict(xq, {});
    const report = typeof c.report === 'function' ? c.report() : null;
    const stages = [];
    for (let s = 0; s < c.nStages; s++) {
      const m = c.stage(s);
      stages.push({ lml: m.logMarginalLikelihood(), kernel: m.kernel(), noise: m.noise(), jitter: m.jitter(), engine: report?.stages?.[s]?.engine ?? null, reason: report?.stages?.[s]?.reason ?? null });
      m.free();
    }
    sweeps.forEach((q, k) => { const sp = c.predict(q, {}); out.sweeps[k].push({ propagation, mean: sp.mean, variance: sp.variance }); });
    const file = method === 0 ? JSON.stringify(c) : null;
    if (method === 0) io.keep(key, c); else c.free();
    out.methods.push({ name: propagation === 'none' ? 'none (Alternative 1)' : propagation, propagation, mean: p.mean, variance: p.variance, J: score(p.mean), seconds, stages, report, file });
  });
  if (lookup) {
    const t0 = performance.now();
    try {
      const lut = lookup.kind === 'cpa' ? cascal.fitCpaLookup(lookup.request) : cascal.fitLookupCascade(lookup.request);
      const mean = (q) => lut.predict(q).mean;
      const m = mean(xq);
      const seconds = (performance.now() - t0) / 1000;
      sweeps.forEach((q, k) => out.sweeps[k].push({ propagation: 'lookup', mean: mean(q), variance: null }));
      const file = JSON.stringify(lut);
      lut.free();
      out.methods.push({ name: lookup.kind === 'cpa' ? 'lookup table (bilinear, Alternative 2)' : 'lookup table (Alternative 2)', propagation: 'lookup', lookupKind: lookup.kind === 'cpa' ? 'lookup' : 'lookup1d', mean: m, variance: null, J: score(m), seconds, stages: [], file });
    } catch (e) {
      // e.g. a 2-DOF data set that is not on a square grid: the table is left out, saying why
      out.lookup = { error: String(e && e.message ? e.message : e) };
    }
  }
  return out;
}

// A model file opened in the page: its class's fromJSON, kept by key; predictions at `xq`
// and along `sweeps` (the same points as the fit's, so they can be compared).
export function openModel({ key, kind, text, xq, sweeps = [] }, io) {
  const cls = { cascade: cascal.Cascade, gp: cascal.GpModel, lookup: cascal.CpaLookup, lookup1d: cascal.LookupCascade, inverse: cascal.OpsInverse }[kind];
  if (!cls) throw new Error(`model file: unknown kind ${kind}`);
  const m = cls.fromJSON(text);
  if (kind === 'inverse') {
    // the inverse kinematic model predicts on an alignment data set: its own
    const at = m.predict(xq);
    m.free();
    return { inverse: at };
  }
  const pred = (q) => { const r = m.predict(q); return { mean: r.mean, variance: r.variance ?? null }; };
  const out = { at: xq ? pred(xq) : null, sweeps: sweeps.map(pred), report: typeof m.report === 'function' ? m.report() : null };
  if (kind === 'lookup' || kind === 'lookup1d') m.free(); else io.keep(key, m);
  return out;
}

// The optical gain G_opt(φ*) (thesis eq. 4.8, Figure 4.7) at each orientation of `phi`
// ([[φz, φx], …]): its entries g11, g12, g21, g22 and det G_opt (eq. 4.10), one list each.
export function opticalGains({ geometry, phi }) {
  const out = { g11: new Float64Array(phi.length), g12: new Float64Array(phi.length), g21: new Float64Array(phi.length), g22: new Float64Array(phi.length), det: new Float64Array(phi.length) };
  phi.forEach((p, i) => {
    const { G, det } = cascal.opticalGain(geometry, p);
    out.g11[i] = G[0][0]; out.g12[i] = G[0][1]; out.g21[i] = G[1][0]; out.g22[i] = G[1][1]; out.det[i] = det;
  });
  return out;
}

// The inverse optical kinematic model F̂(φ) (thesis §4.4): fit on an alignment data set,
// its error on held-out orientations, and the closed-loop alignment it drives beside the
// loop driven by the exact kinematics. With `spiral` (query rows {phiZ, phiX, xOps, yOps}):
// F̂ queried there and the true inverse F_opt(φ)·reading (eq. 4.11–4.12, null where G_opt
// has no inverse), thesis Figure 4.11.
export function opsInverseStudy({ geometry, spec, heldoutSpec, method, closedLoop, spiral }) {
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
    // the model file (OpsInverse.fromJSON reopens it to the same predictions)
    file: typeof inv.toJSON === 'function' ? JSON.stringify(inv) : null,
  };
  if (spiral) {
    const n = spiral.phiZ.length, z = new Array(n).fill(null), x = new Array(n).fill(null);
    for (let i = 0; i < n; i++) {
      const F = cascal.opticalGain(geometry, [spiral.phiZ[i], spiral.phiX[i]]).inverse;
      if (F) { z[i] = F[0][0] * spiral.xOps[i] + F[0][1] * spiral.yOps[i]; x[i] = F[1][0] * spiral.xOps[i] + F[1][1] * spiral.yOps[i]; }
    }
    // predict validates every column of an alignment data set: the unknown Δθ as zeros
    const rows = { phiZ: spiral.phiZ, phiX: spiral.phiX, xOps: spiral.xOps, yOps: spiral.yOps, dthetaZ: new Float64Array(n), dthetaX: new Float64Array(n) };
    out.spiral = { query: spiral, prediction: inv.predict(rows), truth: { dthetaZ: z, dthetaX: x } };
  }
  inv.free();
  return out;
}

// One axis of the 2-DOF CPA case (thesis §4.5.4), axis 0 = z or 1 = x: the GP cascade of
// the core's fitCpa for `request` (the page's settings over the core's preset, built by
// requests.js cpaAxisRequest: stage 0 PTB → theodolite, stage 1 CPA → PTB), and
// the bilinear lookup table fitCpaLookup, on `loaded` data ({stage0: {input, target},
// stage1: {input, reference}} from the page's files) or on simulateCpa (it depends on the
// seed alone, so the two axes' workers draw the same data). Predictions on the training
// grid, at the held-out cell centres (simulation only) and along `sweeps`; with cvFolds the
// core's k-fold cross-validation of each stage (in its report). Fit seconds are
// measured here. The engine's onProgress events go to the page (at most every 100 ms).
export function cpaAxis({ seed, teeth, n1, form, axis, request: spec, loaded, sweeps = [], surface = null }, io) {
  if (axis !== 0 && axis !== 1) throw new Error(`axis: expected 0 (z) or 1 (x), got ${axis}`);
  const sim = loaded ? null : cascal.simulateCpa(n1 ? { seed, teeth, n1 } : { seed, teeth });
  const col = (pts, i) => { const n = pts.data.length / pts.dims, out = new Float64Array(n); for (let r = 0; r < n; r++) out[r] = pts.data[r * pts.dims + i]; return out; };
  const stage0 = loaded ? loaded.stage0 : { input: sim.stage0.ptb, target: col(sim.stage0.theodolite, axis) };
  const stage1 = loaded ? loaded.stage1 : { input: sim.stage1.cpa, reference: sim.stage1.ptb };
  const onProgress = io.relay(0);
  // the page's fitCpa request with the stages' readings
  const request = { ...spec, stage0, stage1, onProgress };
  let t0 = performance.now();
  const c = cascal.fitCpa(request);
  const seconds = (performance.now() - t0) / 1000;
  const file = JSON.stringify(c);
  const report = typeof c.report === 'function' ? c.report() : null;
  const train = c.predict(stage1.input, {});
  const held = sim ? c.predict(sim.heldOut.cpa, {}) : null;
  const sweep = sweeps.map((q) => { const p = c.predict(q, {}); return { propagation: request.propagation || 'none', mean: p.mean, variance: p.variance }; });
  // Stage 0 alone, the PTB calibration f̂_0 (thesis Figures 4.12, 4.14a, 4.15a): its
  // estimated inaccuracy η̂_θ = f̂_0(θ) − θ at PTB readings θ, with the latent variance
  // cov(θ̂_t) of its band: at the held-out cells' PTB readings (simulation), along `sweeps`
  // and on `surface` (loaded data; both read as PTB readings, as the aligned PTB reads
  // about what the CPA reads). With the data set D2 it was fitted on.
  const s0 = c.stage(0);
  const p0 = (q) => { const p = s0.predict(q, {}); return { mean: p.mean, variance: p.variance }; };
  const stage0Fit = {
    input: stage0.input, target: stage0.target, truth: sim ? col(sim.stage0.truth, axis) : null,
    held: sim ? p0(sim.heldOut.ptb) : null, sweeps: sweeps.map(p0), surface: surface ? p0(surface) : null,
  };
  s0.free();
  const surfaceFit = surface ? (({ mean, variance }) => ({ mean, variance }))(c.predict(surface, {})) : null;
  const hyper = [];
  for (let k = 0; k < c.nStages; k++) {
    const m = c.stage(k);
    hyper.push({ stage: k, kernel: m.kernel(), noiseVariance: m.noise().variance, logMarginalLikelihood: m.logMarginalLikelihood() });
    m.free();
  }
  c.free();
  let lookup;
  t0 = performance.now();
  try {
    const lut = cascal.fitCpaLookup({ stage0, stage1, axis });
    const lutSeconds = (performance.now() - t0) / 1000;
    lookup = { seconds: lutSeconds, trainMean: lut.predict(stage1.input).mean, heldMean: sim ? lut.predict(sim.heldOut.cpa).mean : null, file: JSON.stringify(lut) };
    lookup.sweeps = sweeps.map((q) => ({ propagation: 'lookup', mean: lut.predict(q).mean, variance: null }));
    lut.free();
  } catch (e) {
    lookup = { error: String(e && e.message ? e.message : e) };
  }
  const trainInput = stage1.input;
  return {
    n0: stage0.target.length, n1: trainInput.data.length / 2, nHeld: sim ? sim.heldOut.truth.data.length / 2 : 0, heldTruth: sim ? sim.heldOut.truth.data : null,
    axis: {
      axis,
      cascade: { file, report, hyper, seconds, propagation: request.propagation || 'none', form: form || 'product', trainMean: train.mean, trainVariance: train.variance, heldMean: held ? held.mean : null, heldVariance: held ? held.variance : null, sweeps: sweep, surface: surfaceFit },
      stage0: stage0Fit,
      lookup,
      trainTruth: sim ? col(sim.stage1.truth, axis) : null, trainCpa: col(trainInput, axis),
      heldTruth: sim ? col(sim.heldOut.truth, axis) : null, heldCpa: sim ? col(sim.heldOut.cpa, axis) : null, heldPtb: sim ? col(sim.heldOut.ptb, axis) : null,
    },
  };
}

// Measurement plans on one fitted model (thesis ch. 6): planCalibration per request, in
// order, reporting {done, total} after each (the page's progress bar; Cancel ends the worker).
export function plan({ ref, requests }, io) {
  const m = io.model(ref);
  return requests.map((r, i) => {
    const t0 = performance.now();
    const res = cascal.planCalibration(r, m);
    io.progress({ done: i + 1, total: requests.length });
    return { ...res, seconds: (performance.now() - t0) / 1000 };
  });
}

// A calibration of a record of sweeps (calibrateSweeps) and what the Sweeps view draws of it:
// the report, and each direction's calibrated map (mean and latent variance) on `points`
// readings spread evenly over the sensor range that direction covered.
export function calibrateSweeps({ request, points = 200 }) {
  const started = performance.now();
  const cal = cascal.calibrateSweeps(request);
  try {
    const seconds = (performance.now() - started) / 1000;
    const report = cal.report();
    const labels = report.analysis.labels;
    const maps = [1, -1].map((direction) => {
      let lo = Infinity, hi = -Infinity;
      for (let i = 0; i < labels.length; i++) {
        if (labels[i] !== direction) continue;
        lo = Math.min(lo, request.sensor[i]);
        hi = Math.max(hi, request.sensor[i]);
      }
      if (!(hi >= lo)) return { direction, x: new Float64Array(0), mean: new Float64Array(0), variance: new Float64Array(0) };
      const x = Float64Array.from({ length: points }, (_, k) => lo + ((hi - lo) * k) / (points - 1));
      const p = cal.predict(x, new Float64Array(points).fill(direction));
      return { direction, x, mean: p.mean, variance: p.variance };
    });
    // the calibrated position and its band at every sample, in its own direction (0: both maps')
    const at = cal.predict(request.sensor, Float64Array.from(labels));
    return { report, maps, fitted: at.mean, fittedVariance: at.variance, seconds };
  } finally {
    cal.free();
  }
}
