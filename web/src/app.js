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
// Runs `work(engine, onProgress)` on the job worker with a progress bar (indeterminate until
// the work reports {done, total}) and a Cancel button that terminates the worker.
export async function runJob(label, work, { engine: eng = jobEngine, onCancel } = {}) {
  if (currentJob) throw new Error(`busy: ${currentJob} is running`);
  currentJob = label;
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
  const dataset = { id, name, text, units: { ...units }, columns: table.columns, rows: table.rows };
  tables.set(id, table);
  const datasets = existing ? state.datasets.map((d) => (d.id === id ? dataset : d)) : [...state.datasets, dataset];
  let stages = state.stages;
  const fits = { ...state.fits };
  if (existing) {
    // Columns may have changed: keep stages whose columns still exist, drop stale fits.
    stages = stages.map((s) => {
      if (s.dataset !== id) return s;
      delete fits[s.id];
      const ok = [...s.inputs, s.target].every((c) => table.columns.includes(c));
      return ok ? s : newStage(dataset);
    });
  } else {
    stages = [...stages, newStage(dataset)];
  }
  set({ datasets, stages, fits });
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

export function updateStage(id, patch) {
  const fits = { ...state.fits };
  delete fits[id]; // a changed model invalidates its fit
  set({ stages: state.stages.map((s) => (s.id === id ? { ...s, ...patch } : s)), fits });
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

export async function fitStage(stage) {
  const request = fitRequest(stage);
  const key = newId('m');
  const r = await runJob(`Fitting ${stageLabel(stage)}`, (eng) => eng.call('fit', { key, request }));
  const fit = {
    key, json: r.json, kernel: r.kernel, noise: r.noise, mean: r.mean, lml: r.lml, jitter: r.jitter,
    report: r.report, residualRms: r.residualRms, residual: Array.from(r.residual), seconds: r.seconds, n: request.y.length,
  };
  set({ fits: { ...state.fits, [stage.id]: fit } });
  return fit;
}

export function stageLabel(stage) {
  const ds = state.datasets.find((d) => d.id === stage.dataset);
  const k = state.stages.indexOf(stage);
  return `stage ${k} (${ds ? ds.name : '?'}: ${stage.inputs.join(', ')} → ${stage.target})`;
}

export const modelRef = (fit) => ({ key: fit.key, json: fit.json, kind: 'gp' });
