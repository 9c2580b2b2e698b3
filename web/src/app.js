// Services shared by the views: the engine (compute worker), what the loaded pkg/ exports,
// the status bar, long jobs with progress and cancel, and the data/fit actions that change
// state. Views call these; none of them touches the wasm directly.
import { Engine } from './worker-client.js';
import { state, set, newId } from './store.js';
import { detectRoles } from './roles.js';
import { presetKernel, defaultNoise, defaultOptimize } from './kernels.js';

export const engine = new Engine('cascal');      // quick calls: parse, predict, kernelInfo
export const jobEngine = new Engine('cascal-job'); // long calls (fits), cancellable
export const tables = new Map();                 // dataset id -> parsed table (derived, not saved)
export const caps = { exports: new Set(), version: '' };
export const has = (...names) => names.every((n) => caps.exports.has(n));

export async function startEngine() {
  const info = await engine.start();
  info.exports.forEach((n) => caps.exports.add(n));
  caps.version = info.version;
  return info;
}

// ---- status bar and jobs ------------------------------------------------------------------
let statusEl, progressEl, cancelBtn;
export function bindStatus(root) {
  statusEl = root.querySelector('#status-text');
  progressEl = root.querySelector('#status-progress');
  cancelBtn = root.querySelector('#status-cancel');
}
export function status(text, kind = 'info') {
  if (!statusEl) return;
  statusEl.textContent = text;
  statusEl.dataset.kind = kind;
}

let currentJob = null;
// Every button that starts a computation carries data-compute (and data-off when it is
// unavailable for another reason): while a job runs they are all disabled, on every view,
// and re-enabled when it finishes, fails or is cancelled. main.js calls this after each render.
export function syncBusy(root = document) {
  const busy = currentJob !== null;
  if (busy) document.body.dataset.busy = currentJob; else delete document.body.dataset.busy;
  root.querySelectorAll('[data-compute]').forEach((b) => { b.disabled = busy || b.hasAttribute('data-off'); });
}

// Runs `work(engine, onProgress)` on the job worker with a progress bar (indeterminate until
// the work reports {done, total}) and a Cancel button that terminates the worker.
export async function runJob(label, work, { engine: eng = jobEngine, onCancel } = {}) {
  if (currentJob) throw new Error(`busy: ${currentJob} is running`);
  currentJob = label;
  syncBusy();
  const t0 = performance.now();
  status(`${label} …`, 'busy');
  progressEl.hidden = false;
  progressEl.removeAttribute('value');
  cancelBtn.hidden = false;
  const tick = setInterval(() => status(`${label} … ${((performance.now() - t0) / 1000).toFixed(1)} s`, 'busy'), 250);
  cancelBtn.onclick = () => { (onCancel || (() => eng.cancel()))(); };
  const onProgress = ({ done, total }) => { progressEl.max = total; progressEl.value = done; };
  try {
    const result = await work(eng, onProgress);
    status(`${label}: done in ${((performance.now() - t0) / 1000).toFixed(2)} s`, 'ok');
    return result;
  } catch (e) {
    status(e.cancelled ? `${label}: cancelled` : `${label}: ${e.message}`, e.cancelled ? 'info' : 'error');
    throw e;
  } finally {
    clearInterval(tick);
    progressEl.hidden = true;
    cancelBtn.hidden = true;
    currentJob = null;
    syncBusy();
  }
}
export const jobRunning = () => currentJob !== null;

// ---- data -------------------------------------------------------------------------------
// Parses in the worker; on success adds (or replaces, same name) the dataset and gives it a
// stage with auto-detected roles. On error throws, and state is left exactly as it was.
export async function loadDataset(name, text, units = {}, { replaceId } = {}) {
  const table = await engine.call('parseCsv', { text, name, units });
  const existing = state.datasets.find((d) => d.id === replaceId || (!replaceId && d.name === name));
  const id = existing ? existing.id : newId('d');
  const dataset = { id, name, text, units: { ...units }, columns: table.columns, rows: table.rows, warnings: table.warnings || [] };
  tables.set(id, table);
  const datasets = existing ? state.datasets.map((d) => (d.id === id ? dataset : d)) : [...state.datasets, dataset];
  let stages = state.stages;
  const fits = { ...state.fits };
  const previousFits = { ...state.previousFits };
  if (existing) {
    // Columns may have changed: keep stages whose columns still exist; their fits become
    // previous fits (shown in the Fit view for comparison, used nowhere else).
    stages = stages.map((s) => {
      if (s.dataset !== id) return s;
      if (fits[s.id]) previousFits[s.id] = fits[s.id];
      delete fits[s.id];
      const ok = [...s.inputs, s.target].every((c) => table.columns.includes(c));
      return ok ? s : newStage(dataset);
    });
  } else {
    stages = [...stages, newStage(dataset)];
  }
  set({ datasets, stages, fits, previousFits });
  return dataset;
}

export function newStage(dataset) {
  const roles = detectRoles(dataset.columns);
  const nd = roles.inputs.length;
  return {
    id: newId('s'),
    dataset: dataset.id,
    inputs: roles.inputs,
    target: roles.target,
    meanDim: roles.meanDim,
    layout: roles.kind,
    guessed: roles.guessed,
    preset: 'ptb',
    teeth: 50,
    kernel: presetKernel('ptb', nd),
    noise: defaultNoise(),
    optimize: defaultOptimize(),
  };
}

// A changed model invalidates its fit (and the cascade built on it). The Fit view keeps
// showing it as the previous fit, so a refit that fails leaves the last results on screen.
export function updateStage(id, patch) {
  const fits = { ...state.fits };
  const previousFits = { ...state.previousFits };
  if (fits[id]) previousFits[id] = fits[id];
  delete fits[id];
  set({ stages: state.stages.map((s) => (s.id === id ? { ...s, ...patch } : s)), fits, previousFits, cascade: null });
}

export function stageInputs(stage) {
  const t = tables.get(stage.dataset);
  const cols = stage.inputs.map((c) => t.data[c]);
  if (cols.length === 1) return { x: cols[0], dims: 1, cols };
  const n = cols[0].length, d = cols.length;
  const data = new Float64Array(n * d);
  for (let i = 0; i < n; i++) for (let k = 0; k < d; k++) data[i * d + k] = cols[k][i];
  return { x: { data, dims: d }, dims: d, cols };
}

// The exact request handed to GpModel.fit (the Fit view shows it; tests replay it in Node).
export function fitRequest(stage) {
  const { x } = stageInputs(stage);
  const y = tables.get(stage.dataset).data[stage.target];
  return {
    x, y,
    kernel: stage.kernel,
    mean: stage.meanDim === null || stage.meanDim === undefined ? { type: 'zero' } : { type: 'input', dim: stage.meanDim },
    noise: stage.noise,
    optimize: stage.optimize,
  };
}

// The last failure of each stage's fit (message), shown on its Fit card; not saved.
export const fitErrors = new Map();

// On failure or cancel, state is left as it was (the previous results stay) and the error
// is kept for the Fit card.
export async function fitStage(stage) {
  const request = fitRequest(stage);
  const key = newId('m');
  let r;
  try {
    r = await runJob(`Fitting ${stageLabel(stage)}`, (eng) => eng.call('fit', { key, request }));
  } catch (e) {
    if (!e.cancelled) fitErrors.set(stage.id, e.message);
    throw e;
  }
  fitErrors.delete(stage.id);
  const fit = {
    key, json: r.json, kernel: r.kernel, noise: r.noise, mean: r.mean, lml: r.lml, jitter: r.jitter,
    report: r.report, residualRms: r.residualRms, residual: Array.from(r.residual), seconds: r.seconds, n: request.y.length,
  };
  const previousFits = { ...state.previousFits };
  delete previousFits[stage.id];
  set({ fits: { ...state.fits, [stage.id]: fit }, previousFits });
  return fit;
}

export function stageLabel(stage) {
  const ds = state.datasets.find((d) => d.id === stage.dataset);
  const k = state.stages.indexOf(stage);
  return `stage ${k} (${ds ? ds.name : '?'}: ${stage.inputs.join(', ')} → ${stage.target})`;
}

export const modelRef = (fit) => ({ key: fit.key, json: fit.json, kind: 'gp' });

// ---- cascades (thesis Algorithm 1) and their baselines ----------------------------------
// Stage 0 regresses its target on its input; stage k ≥ 1 regresses the readings of the
// sensor above (its `reference`) on its own readings. The stage settings of the Model view
// are passed as they are; the propagation mode is the Model view's selector.
export function cascadeRequest(propagation = state.propagation) {
  return {
    propagation,
    stages: state.stages.map((s, k) => {
      const r = fitRequest(s);
      const stage = { input: r.x, kernel: r.kernel, mean: r.mean, noise: r.noise, optimize: r.optimize };
      if (k === 0) stage.target = r.y; else stage.reference = r.y;
      return stage;
    }),
  };
}

// Alternative 2 (§2.5): a cascade of 1-D lookup tables, possible only when every stage has
// one input angle.
export function lookupRequest() {
  if (!state.stages.every((s) => s.inputs.length === 1)) return null;
  return {
    stages: state.stages.map((s, k) => {
      const r = fitRequest(s);
      return k === 0 ? { input: r.x, target: r.y } : { input: r.x, reference: r.y };
    }),
  };
}

// The query points of a cascade comparison: the truth grid of a simulated case (J of eq. 2.27
// is the RMS error there), else the last stage's own inputs.
export function cascadeQuery() {
  const last = state.stages[state.stages.length - 1];
  if (state.truth && state.truth.stages === state.stages.length) return { xq: Float64Array.from(state.truth.y1), truth: Float64Array.from(state.truth.y3), label: state.truth.label };
  return { xq: stageInputs(last).x, truth: null, label: `the ${tables.get(last.dataset).rows} inputs of the last stage` };
}

export async function fitCascadeBaselines() {
  const { xq, truth, label } = cascadeQuery();
  const request = cascadeRequest(state.propagation);
  const lookup = lookupRequest();
  const key = newId('c');
  const r = await runJob(`Fitting the cascade (${state.propagation}) and baselines`, (eng, onProgress) =>
    eng.call('cascadeBaselines', { key, request, lookup, xq, truth }, { onProgress }));
  set({ cascade: { ...r, key, label, propagation: state.propagation, stages: state.stages.length } });
  return r;
}

// ---- simulated demos ----------------------------------------------------------------------
const csvOf = (cols) => {
  const names = Object.keys(cols);
  const n = cols[names[0]].length;
  const lines = [names.join(',')];
  for (let i = 0; i < n; i++) lines.push(names.map((c) => cols[c][i]).join(','));
  return lines.join('\n') + '\n';
};

// Case 2.1/2.2 (eq. 2.38): D2 = (y2 → y3) is stage 0, D1 = (y1 → y2) is stage 1; the truth
// f_{1→3} on the J grid is kept so the Fit view can report J for every method.
export async function loadCase2(which, seed = 1) {
  const d = await engine.call('call', { fn: 'simulateCase2', args: [{ case: which, seed }] });
  const reset = { datasets: [], stages: [], fits: {}, previousFits: {}, cascade: null };
  set(reset);
  tables.clear();
  await loadDataset(`case${which}_D2.csv`, csvOf({ y2: d.d2.y2, y3: d.d2.y3 }));
  await loadDataset(`case${which}_D1.csv`, csvOf({ y1: d.d1.y1, y2: d.d1.y2 }));
  // Case 2's functions are smooth and non-periodic on [0, 1]: a squared exponential per stage,
  // with the starting values, bounds and noise of the Monte Carlo study (crate/simulate:
  // se_kernel(1e-3, 0.3), sim_noise()), so one run here compares with the Monte Carlo view.
  const kernel = { type: 'se', dims: [0], variance: 1e-3, lengthscale: 0.3, bounds: { variance: [1e-8, 1], lengthscale: [1e-2, 10] } };
  const noise = { type: 'gaussian', variance: 1e-6, fixed: false, bounds: [1e-12, 1e-2] };
  const stages = state.stages.map((s, k) => ({ ...s, preset: 'custom', kernel: { ...kernel }, noise: { ...noise }, optimize: { restarts: k === 0 ? 2 : 0, maxIter: 200, seed: k + 1 } }));
  set({ stages, truth: { label: `the 2000-point J grid of Case ${which} (seed ${seed})`, case: which, y1: Array.from(d.truth.y1), y3: Array.from(d.truth.y3), stages: 2 } });
  status(`Case ${which}: D2 ${d.d2.y2.length} points, D1 ${d.d1.y1.length} points (simulateCase2, seed ${seed})`, 'ok');
  return { fit: false };
}

// The alignment data set of the OPS (§5): PTB/CPA orientations, spot positions and the
// perturbations Δθ, from the default geometry.
export const ALIGNMENT_SPEC = { grid: { phiZ: 12, phiX: 8 }, perturbationsPerOrientation: 2, seed: 1 };
export async function loadAlignment() {
  const g = await engine.call('call', { fn: 'opsDefaultGeometry', args: [] });
  const a = await engine.call('call', { fn: 'simulateAlignmentData', args: [g, ALIGNMENT_SPEC] });
  await loadDataset('alignment.csv', csvOf({ phi_z: a.phiZ, phi_x: a.phiX, x_ops: a.xOps, y_ops: a.yOps, dtheta_z: a.dthetaZ, dtheta_x: a.dthetaX }));
  status(`alignment data: ${a.phiZ.length} rows (simulateAlignmentData on opsDefaultGeometry)`, 'ok');
  return { fit: false };
}
