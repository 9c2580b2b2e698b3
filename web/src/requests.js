// The request objects the wasm API gets, built from the page's state: a stage's inputs and
// targets as the API's Points, its kernel, mean, noise, optimizer and engine; the cascade
// request of one output axis (the CPA cascade preset per axis, or the Model view's
// settings); the lookup-table baselines; the query points of a comparison; and the CPA
// study's cascade request (the core's cpaPreset with the page's overrides and readings).
import { state } from './store.js';
import { has, coreCall } from './compute.js';
import { tables, stageTargets, cascadeAxes, chainProblem } from './datasets.js';
import { loadCpaPreset, CPA_CASCADE } from './kernels.js';

// Columns of a table as the API's Points: one column → a plain array, more → {data, dims}.
export function points(table, columns) {
  const cols = columns.map((c) => table.data[c]);
  if (cols.length === 1) return cols[0];
  const n = cols[0].length, d = cols.length;
  const data = new Float64Array(n * d);
  for (let i = 0; i < n; i++) for (let k = 0; k < d; k++) data[i * d + k] = cols[k][i];
  return { data, dims: d };
}

export function stageInputs(stage) {
  const t = tables.get(stage.dataset);
  const cols = stage.inputs.map((c) => t.data[c]);
  return { x: points(t, stage.inputs), dims: cols.length, cols };
}

// The mean of a stage for output axis `axis` of `nAxes`: m(x) = x_axis (the GP models the
// sensor's error on that axis), or zero.
function meanFor(stage, axis, nAxes) {
  if (stage.meanDim === null || stage.meanDim === undefined) return { type: 'zero' };
  return { type: 'input', dim: nAxes > 1 ? Math.min(axis, stage.inputs.length - 1) : stage.meanDim };
}
const engineOpt = (stage) => (stage.engine && stage.engine !== 'auto' ? { engine: stage.engine } : {});

// The exact request handed to fitGp (the Fit view shows it; tests replay it in Node):
// the stage alone, against its first target.
export function fitRequest(stage) {
  const { x } = stageInputs(stage);
  const y = tables.get(stage.dataset).data[stage.target];
  return {
    x, y,
    kernel: stage.kernel,
    mean: meanFor(stage, 0, 1),
    noise: stage.noise,
    optimize: stage.optimize,
    ...engineOpt(stage),
  };
}

// The estimateCascade request of a stage's fit: `request` (fitRequest) as a one-stage cascade.
export function fitEstimateRequest(stage, request) {
  return { stages: [{ input: request.x, target: request.y, kernel: request.kernel, mean: request.mean, noise: request.noise, optimize: request.optimize, ...engineOpt(stage) }] };
}

// A fitted model in a worker, by key; a fresh worker reopens it from its JSON.
export const modelRef = (fit) => ({ key: fit.key, json: fit.json, kind: 'gp' });

// Stage k's settings for axis `axis`: the core's cpaPreset stage k for the CPA cascade
// preset, else the Model view's kernel, noise and optimizer with the axis's mean.
async function axisStageSpec(stage, k, axis, nAxes, cpa = {}) {
  if (stage.preset === CPA_CASCADE && state.stages.length === 2) {
    const p = await loadCpaPreset(coreCall, axis, cpa.teeth ?? stage.teeth ?? undefined, cpa.form);
    // every field of the preset's stage (kernel, mean, noise, optimize, engine, fourier, …)
    return { ...p.stages[k], ...engineOpt(stage) };
  }
  return { kernel: stage.kernel, mean: meanFor(stage, axis, nAxes), noise: stage.noise, optimize: stage.optimize, ...engineOpt(stage) };
}

// The fitCascade request of one axis (no onProgress: the worker adds it).
export async function cascadeRequest(axis = 0, propagation = state.propagation, cpa) {
  const problem = chainProblem();
  if (problem) throw new Error(problem);
  const nAxes = cascadeAxes().length;
  const stages = [];
  for (const [k, s] of state.stages.entries()) {
    const t = tables.get(s.dataset);
    const st = { input: points(t, s.inputs), ...(await axisStageSpec(s, k, axis, nAxes, cpa)) };
    if (k === 0) st.target = t.data[stageTargets(s)[axis]]; else st.reference = points(t, stageTargets(s));
    stages.push(st);
  }
  return { propagation, stages };
}

// Alternative 2 (§2.5): a cascade of 1-D lookup tables when every stage has one input angle;
// for the two-stage 2-DOF case the bilinear lookup table of one axis (fitCpaLookup, square
// grids only: the worker reports when it cannot).
export function lookupRequest(axis = 0) {
  const st = state.stages;
  if (st.every((s) => s.inputs.length === 1)) {
    return { kind: 'cascade1d', request: { stages: st.map((s, k) => {
      const t = tables.get(s.dataset);
      return k === 0 ? { input: t.data[s.inputs[0]], target: t.data[stageTargets(s)[0]] } : { input: t.data[s.inputs[0]], reference: t.data[stageTargets(s)[0]] };
    }) } };
  }
  if (st.length === 2 && st.every((s) => s.inputs.length === 2 && stageTargets(s).length === 2) && has('fitCpaLookup')) {
    const [t0, t1] = st.map((s) => tables.get(s.dataset));
    return { kind: 'cpa', request: { stage0: { input: points(t0, st[0].inputs), target: t0.data[stageTargets(st[0])[axis]] }, stage1: { input: points(t1, st[1].inputs), reference: points(t1, stageTargets(st[1])) }, axis } };
  }
  return null;
}

// The query points of a cascade comparison: the truth grid of a simulated case (J of eq. 2.27
// is the RMS error there), else the last stage's own inputs.
export function cascadeQuery() {
  const last = state.stages[state.stages.length - 1];
  if (state.truth && state.truth.stages === state.stages.length) return { xq: Float64Array.from(state.truth.y1), truth: Float64Array.from(state.truth.y3), label: state.truth.label };
  return { xq: stageInputs(last).x, truth: null, label: `the ${tables.get(last.dataset).rows} inputs of the last stage` };
}

// Sweeps for the calibration plots of a 2-input last stage: along each input from its
// minimum to its maximum, the other held at its median; `n` points each.
export function sweepQueries(n = 300) {
  const last = state.stages[state.stages.length - 1];
  const { cols, dims } = stageInputs(last);
  if (dims !== 2) return [];
  const med = (c) => { const s = Float64Array.from(c).sort(); return s[s.length >> 1]; };
  return [0, 1].map((along) => {
    let lo = Infinity, hi = -Infinity;
    for (const v of cols[along]) { if (v < lo) lo = v; if (v > hi) hi = v; }
    const fixed = med(cols[1 - along]);
    const xs = Float64Array.from({ length: n }, (_, i) => lo + ((hi - lo) * i) / (n - 1));
    const data = new Float64Array(2 * n);
    for (let i = 0; i < n; i++) { data[2 * i + along] = xs[i]; data[2 * i + 1 - along] = fixed; }
    return { along, fixed, column: last.inputs[along], other: last.inputs[1 - along], xs, xq: { data, dims: 2 } };
  });
}

// The CPA study's fitCpa request of one output axis, without its data: the axis, the rotor
// teeth and kernel form of the core's preset, the study's propagation mode (the preset's own
// when unset), its cross-validation folds and the optimizer settings, which the core merges
// over the preset's (pkg/README.md, "Settings over the preset"). The worker adds the stages'
// readings (the loaded files' or simulateCpa's).
export function cpaAxisRequest({ axis, teeth, form, propagation, cvFolds, optimize }) {
  return {
    axis,
    ...(teeth ? { teeth } : {}),
    ...(form ? { form } : {}),
    ...(propagation ? { propagation } : {}),
    cvFolds: cvFolds || 0,
    ...(optimize ? { optimize } : {}),
  };
}

// The pre-flight (estimateCascade) request of one axis of the CPA study on loaded data:
// the preset's stages with the files' readings (`data`: {stage0, stage1}), in `propagation`.
export function cpaEstimateRequest(preset, propagation, data) {
  return { ...preset, propagation, stages: preset.stages.map((s, k) => ({ ...s, ...(k === 0 ? data.stage0 : data.stage1) })) };
}
