// Services shared by the views: the engine (compute worker), what the loaded pkg/ exports,
// the status bar, long jobs with progress and cancel, and the data/fit actions that change
// state. Views call these; none of them touches the wasm directly.
import { Engine } from './worker-client.js';
import { state, set, newId } from './store.js';
import { detectRoles, chainTargets, axisName } from './roles.js';
import { pool } from './worker-client.js';
import { parallelPlan, defaultThreads, DEFAULT_MAX_THREADS } from '../../pkg/cascal.starts.js';
import { defaultNoise, defaultOptimize, fallbackKernel, loadPresets, loadCpaPreset, CPA_CASCADE, CUSTOM } from './kernels.js';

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
  // The progress text (e.g. evaluations and the time left) is shown by the 4 Hz tick, not per
  // event: a fit reports after every likelihood evaluation.
  let detail = '';
  const tick = setInterval(() => status(`${label} … ${((performance.now() - t0) / 1000).toFixed(1)} s${detail ? ` · ${detail}` : ''}`, 'busy'), 250);
  cancelBtn.onclick = () => { (onCancel || (() => eng.cancel()))(); };
  const onProgress = ({ done, total, text }) => {
    if (total > 0) { progressEl.max = total; progressEl.value = done; }
    if (text !== undefined) { detail = text; progressEl.title = text; }
  };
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
// A free function of the API, run in the quick engine's worker.
export const coreCall = (fn, args) => engine.call('call', { fn, args });

// Parses in the worker; on success adds (or replaces, same name) the dataset and gives it a
// stage with auto-detected roles; later stages are chained to the one above (chainStages).
// On error throws, and state is left exactly as it was.
export async function loadDataset(name, text, units = {}, { replaceId } = {}) {
  const table = await engine.call('parseCsv', { text, name, units });
  const existing = state.datasets.find((d) => d.id === replaceId || (!replaceId && d.name === name));
  const id = existing ? existing.id : newId('d');
  const dataset = { id, name, text, units: { ...units }, columns: table.columns, rows: table.rows, warnings: table.warnings || [] };
  if (existing?.hall) dataset.hall = existing.hall; // the Hall view's settings of this file
  const fresh = await newStage(dataset); // null for Hall signals (the Hall view decodes them)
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
      const ok = [...s.inputs, ...stageTargets(s)].every((c) => table.columns.includes(c));
      return ok ? s : fresh;
    }).filter(Boolean);
    // Hall signals that gained their decoded angle become a stage.
    if (fresh && !stages.some((s) => s.dataset === id)) stages = [...stages, fresh];
  } else if (fresh) {
    stages = [...stages, fresh];
  }
  const cpa = await applyCpaPreset(chainStages(stages, datasets));
  set({ datasets, stages: cpa.stages, fits, previousFits, cascade: null, ...(cpa.propagation ? { propagation: cpa.propagation } : {}) });
  return dataset;
}

// A stage's target columns, one per output axis (sessions saved before targets existed
// have `target` alone).
export const stageTargets = (s) => (Array.isArray(s.targets) && s.targets.length ? s.targets : [s.target]);

export async function newStage(dataset) {
  const roles = detectRoles(dataset.columns);
  if (roles.hall) return null;
  const nd = roles.inputs.length;
  const first = await presetList(nd).then((l) => l[0]).catch(() => null);
  return {
    id: newId('s'),
    dataset: dataset.id,
    inputs: roles.inputs,
    targets: roles.targets,
    target: roles.target,
    meanDim: roles.meanDim,
    layout: roles.kind,
    guessed: roles.guessed,
    chain: 'auto',      // 'auto': targets follow the stage above by name; 'manual': mapped by hand
    preset: first ? first.id : 'builder',   // 'builder': the builder's default leaf (no core presets in this build)
    teeth: null,        // the CPA's tooth count; null: the core's default
    engine: 'auto',
    kernel: first ? first.kernel : fallbackKernel(nd),
    noise: first?.noise ?? defaultNoise(),
    optimize: first?.optimize ?? defaultOptimize(),
  };
}

// The core's preset table for `dims` inputs ([] when this build has no kernelPresets).
export function presetList(dims, teeth) {
  if (!has('kernelPresets')) return Promise.resolve([]);
  return loadPresets(coreCall, dims, teeth);
}

// Stage k ≥ 1 regresses the readings of the sensor above on its own: its targets are stage
// k−1's input columns, found by name in its file (so `ptb_z, ptb_x` in the CPA file follow
// the bench file's inputs). Stages mapped by hand keep their mapping.
export function chainStages(stages, datasets = state.datasets) {
  return stages.map((s, k) => {
    if (k === 0 || s.chain === 'manual') return s;
    const ds = datasets.find((d) => d.id === s.dataset);
    const found = ds && chainTargets(stages[k - 1].inputs, ds.columns);
    if (!found) return { ...s, chained: false };
    return { ...s, targets: found, target: found[0], chained: true };
  });
}

// Two chained 2-DOF stages (bench: 2 inputs, 2 targets; device: 2 inputs, the bench's 2
// readings) are the CPA case: both stages take the core's cpaPreset (per axis) and its
// propagation mode, unless the user has set a stage's model by hand.
async function applyCpaPreset(stages) {
  const twoDof = stages.length === 2 && stages.every((s) => s.inputs.length === 2 && stageTargets(s).length === 2) && stages[1].chained;
  if (!twoDof || !has('cpaPreset') || stages.some((s) => s.preset === CUSTOM || s.preset === CPA_CASCADE)) return { stages };
  const p = await loadCpaPreset(coreCall, 0);
  return {
    stages: stages.map((s, k) => ({ ...s, preset: CPA_CASCADE, kernel: p.stages[k].kernel, noise: p.stages[k].noise ?? s.noise, optimize: p.stages[k].optimize ?? s.optimize })),
    propagation: p.propagation,
  };
}

// A changed model invalidates its fit (and the cascade built on it). The Fit view keeps
// showing it as the previous fit, so a refit that fails leaves the last results on screen.
export function updateStage(id, patch) {
  const fits = { ...state.fits };
  const previousFits = { ...state.previousFits };
  if (fits[id]) previousFits[id] = fits[id];
  delete fits[id];
  const stages = chainStages(state.stages.map((s) => (s.id === id ? { ...s, ...patch } : s)));
  set({ stages, fits, previousFits, cascade: null });
}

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

// The last failure of each stage's fit (message), shown on its Fit card; not saved.
export const fitErrors = new Map();

// Pre-flight (estimateCascade, no fit): which engine each stage would use and the memory it
// needs. Returns null when every stage can run (or this build has no estimateCascade), else
// the messages of the stages that cannot, each saying what to change.
// `estimates` (optional, filled in): per request the engine's estimated seconds of the fit.
export const preflightRefusal = { message: null };
export async function preflight(requests, labels = requests.map(() => ''), estimates = []) {
  if (!has('estimateCascade')) return null;
  const strip = (r) => ({ ...r, onProgress: undefined });
  const out = [];
  for (const [i, r] of requests.entries()) {
    const e = await coreCall('estimateCascade', [strip(r)]);
    const secs = e.stages.map((st) => st.estimatedSeconds);
    estimates[i] = secs.every((v) => Number.isFinite(v)) ? secs.reduce((a, b) => a + b, 0) : null;
    if (e.ok) continue;
    e.stages.forEach((st, k) => {
      if (!(st.withinBudget === false || st.message)) return;
      // the core's message names the stage, its rows and memory, and what to change
      const msg = st.message || `stages[${k}]: ${st.rows} rows need ${(st.bytes / 1e9).toFixed(1)} GB with the ${st.engine} engine, over the memory budget`;
      const forced = st.reason === 'requested' ? ` (the Model view asks for the ${st.engine} engine here; engine "auto" lets the core choose)` : '';
      out.push(`${labels[i]}${msg}${forced}`);
    });
    if (!out.length) out.push(`${labels[i]}the fit cannot run (estimateCascade)`);
  }
  return out.length ? out : null;
}
function refuse(what, messages) {
  const err = new Error(`${what}: not started — ${messages.join('; ')}`);
  err.refused = true;
  preflightRefusal.message = err.message;
  status(err.message, 'error');
  return err;
}

// On failure or cancel, state is left as it was (the previous results stay) and the error
// is kept for the Fit card. A stage the engine cannot fit is refused before it starts.
export async function fitStage(stage) {
  const request = fitRequest(stage);
  const key = newId('m');
  let refusal;
  const estimates = [];
  try {
    refusal = await preflight([{ stages: [{ input: request.x, target: request.y, kernel: request.kernel, mean: request.mean, noise: request.noise, optimize: request.optimize, ...engineOpt(stage) }] }], [''], estimates);
  } catch (e) {
    // an invalid request: the core's message names the field, as the fit's would
    fitErrors.set(stage.id, e.message);
    status(`Fitting ${stageLabel(stage)}: ${e.message}`, 'error');
    throw e;
  }
  if (refusal) {
    const err = refuse(`Fitting ${stageLabel(stage)}`, refusal);
    fitErrors.set(stage.id, err.message);
    throw err;
  }
  preflightRefusal.message = null;
  let r;
  try {
    const tracker = new AxisProgress('', 0, 1, estimates[0] ?? null);
    const threads = fitThreads(request);
    const label = `Fitting ${stageLabel(stage)}${threads > 1 ? ` (starts on ${threads} workers)` : ''}`;
    r = await runJob(label, (eng, onProgress) => {
      const progress = (ev) => { tracker.update(ev); onProgress({ done: tracker.fraction(), total: 1, text: tracker.text() }); };
      return threads > 1 ? fitOnWorkers(eng, key, request, threads, progress) : eng.call('fit', { key, request }, { onProgress: progress });
    }, { onCancel: () => { jobEngine.cancel(); startHelpers.cancel(); } });
  } catch (e) {
    if (!e.cancelled) fitErrors.set(stage.id, e.message);
    throw e;
  }
  fitErrors.delete(stage.id);
  return keepFit(stage, r, request.y.length, r.seconds);
}

// The optimiser's starts of a fit run on this many workers (defaultThreads: the cores, at
// most 4, for a large enough fit with restarts; else one). The workers exchange messages
// only (no shared memory), so this works from file:// too.
function fitThreads(request) {
  if (!has('fitCascadeStarts') || request.optimize === false) return 1;
  return defaultThreads(navigator.hardwareConcurrency, request.y.length);
}
const startHelpers = pool(DEFAULT_MAX_THREADS - 1, 'cascal-starts');

// `fit` with the optimiser's starts on the job worker and `threads` − 1 helpers, driven by
// the core's plan (parallelPlan): the same model as the one-worker fit. Progress counts the
// evaluations of every worker.
async function fitOnWorkers(eng, key, request, threads, onProgress) {
  const engines = [eng, ...startHelpers.engines.slice(0, threads - 1)];
  const t0 = performance.now();
  let finishedEvaluations = 0;
  let item = 0;
  const running = new Map();
  const progress = (id, ev) => {
    running.set(id, ev.evaluation);
    let total = finishedEvaluations;
    for (const v of running.values()) total += v;
    onProgress({ ...ev, evaluation: total, elapsedSeconds: (performance.now() - t0) / 1000 });
  };
  // one work item of the plan: the merge on the job worker, or starts on every worker
  const work = async (value) => {
    if (value.merge) return eng.call('fitStarts', { key, request, batches: value.merge });
    const reports = new Array(value.run.length);
    let next = 0;
    await Promise.all(engines.slice(0, value.run.length).map(async (e) => {
      while (next < value.run.length) {
        const k = next++;
        const id = item++;
        const r = await e.call('fitStarts', { key: null, request, batches: value.run[k] }, { onProgress: (ev) => progress(id, ev) });
        reports[k] = r.reports;
        running.delete(id);
        for (const s of r.reports) finishedEvaluations += s.evaluations;
      }
    }));
    return reports;
  };
  const plan = parallelPlan(threads);
  try {
    let step = plan.next();
    while (!step.done) step = plan.next(await work(step.value));
    return { ...step.value.fit, seconds: (performance.now() - t0) / 1000 };
  } catch (e) {
    startHelpers.cancel(); // helpers may still be running starts of this fit
    throw e;
  }
}

// A worker's fit result as the stage's current fit (the views draw state.fits).
function keepFit(stage, r, n, seconds) {
  const fit = {
    key: r.key, json: r.json, kernel: r.kernel, noise: r.noise, mean: r.mean, lml: r.lml, jitter: r.jitter,
    report: r.report, residualRms: r.residualRms, residual: Array.from(r.residual), seconds, n,
  };
  const previousFits = { ...state.previousFits };
  delete previousFits[stage.id];
  set({ fits: { ...state.fits, [stage.id]: fit }, previousFits });
  return fit;
}

// Moves a fitted stage to another distinct optimum of its fit (0 = the best): the same
// data and model at that optimum's hyperparameters, no refit; every view that draws the
// stage's fit follows. The fit's time and its starts stay as they were.
export async function useOptimum(stage, optimum) {
  const fit = state.fits[stage.id];
  if (!fit) throw new Error(`${stageLabel(stage)} has no current fit`);
  const request = fitRequest(stage);
  const r = await runJob(`${stageLabel(stage)}: optimum ${optimum + 1}`, (eng) => eng.call('atOptimum', { ref: modelRef(fit), key: newId('m'), optimum, request: { x: request.x, y: request.y } }));
  return keepFit(stage, r, fit.n, fit.seconds);
}

export function stageLabel(stage) {
  const ds = state.datasets.find((d) => d.id === stage.dataset);
  const k = state.stages.indexOf(stage);
  return `stage ${k} (${ds ? ds.name : '?'}: ${stage.inputs.join(', ')} → ${stageTargets(stage).join(', ')})`;
}

export const modelRef = (fit) => ({ key: fit.key, json: fit.json, kind: 'gp' });

// ---- cascades (thesis Algorithm 1) and their baselines ----------------------------------
// One cascade per output axis: stage 0's targets are the axes (theo_z, theo_x); axis a's
// cascade has stage 0's target a and m(x) = x_a on every stage, and each later stage's
// reference is all of its targets (the readings of the sensor above, as many columns as
// the stage above has inputs).
export function cascadeAxes() {
  const s0 = state.stages[0];
  if (!s0) return [];
  return stageTargets(s0).map((column, axis) => ({ axis, column, name: axisName(column) }));
}

// Why the stages do not chain (null when they do): stage k's reference must have as many
// columns as stage k−1 has inputs.
export function chainProblem() {
  for (let k = 1; k < state.stages.length; k++) {
    const s = state.stages[k], above = state.stages[k - 1], ref = stageTargets(s);
    if (ref.length !== above.inputs.length) {
      return `${stageLabel(s)}: its reference needs ${above.inputs.length} column${above.inputs.length > 1 ? 's' : ''}, the readings of stage ${k - 1}'s inputs (${above.inputs.join(', ')}), found ${ref.length} (${ref.join(', ')}); map them in the Data view`;
    }
  }
  return null;
}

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

// Progress and time left of one axis's fits from the engine's onProgress events (as the
// worker relays them: {method, stage, stages, evaluation, expectedEvaluations,
// maxEvaluations, elapsedSeconds, engine}, method = index of `methods` on this axis). The
// rate of the current stage (seconds per evaluation since the stage began) times the
// evaluations left of its expected count; fits still to come on this axis are assumed to
// take as long as the first one did.
export class AxisProgress {
  // label: what the status bar calls this job ('' for the only one); its events' methods are
  // first, first + 1, …, first + methods − 1 of the comparison. estimate: the engine's
  // estimated seconds of one fit on this axis (estimateCascade), used until the fit's last
  // stage reports
  constructor(label, first, methods, estimate = null) { this.label = label; this.first = first; this.methods = methods; this.estimate = estimate; this.created = performance.now(); this.ev = null; this.stageStart = 0; this.firstMethodSeconds = null; this.done = false; }
  update(event) {
    const ev = { ...event, method: (event.method || 0) - this.first };
    const prev = this.ev;
    if (!prev || prev.method !== ev.method || prev.stage !== ev.stage) {
      // elapsed may count from the fit's start or restart per stage
      this.stageStart = prev && prev.method === ev.method && ev.elapsedSeconds >= prev.elapsedSeconds ? prev.elapsedSeconds : 0;
    }
    if (prev && prev.method !== ev.method && this.firstMethodSeconds === null) this.firstMethodSeconds = prev.elapsedSeconds;
    this.ev = ev;
  }
  fraction() {
    const e = this.ev;
    if (this.done) return 1;
    if (!e) return 0;
    const inStage = e.expectedEvaluations > 0 ? Math.min(1, e.evaluation / e.expectedEvaluations) : 0;
    return Math.min(1, ((e.method || 0) + (e.stage + inStage) / e.stages) / this.methods);
  }
  // null until the last stage of a fit has reported (stage 0 is small and says little).
  secondsLeft() {
    const e = this.ev;
    if (this.done) return 0;
    if (!e || e.stage < e.stages - 1 || !(e.evaluation > 0)) {
      if (!Number.isFinite(this.estimate)) return null;
      return Math.max(0, this.estimate * this.methods - (performance.now() - this.created) / 1000);
    }
    const rate = (e.elapsedSeconds - this.stageStart) / e.evaluation;
    const thisFit = Math.max(0, e.expectedEvaluations - e.evaluation) * rate;
    const later = (this.methods - 1 - (e.method || 0)) * (this.firstMethodSeconds ?? e.elapsedSeconds + thisFit);
    return thisFit + later;
  }
  text() {
    const e = this.ev;
    const who = this.label ? `${this.label}: ` : '';
    if (this.done) return `${who}done`;
    if (!e) return `${who}starting`;
    const left = this.secondsLeft();
    return `${who}${this.methods > 1 ? `fit ${(e.method || 0) + 1}/${this.methods}, ` : ''}stage ${e.stage + 1}/${e.stages}${e.engine ? ` (${e.engine})` : ''}, evaluation ${e.evaluation} of ~${e.expectedEvaluations}${e.maxEvaluations > e.expectedEvaluations ? ` (≤ ${e.maxEvaluations})` : ''}, ${e.elapsedSeconds.toFixed(1)} s${left === null ? '' : `, ≈ ${Math.ceil(left)} s left`}`;
  }
}

// Runs one job per axis (or per axis and method: `axes[i].label`, `.first`, `.methods`),
// each in its own worker, all at once; Cancel terminates all of them; a failure in one job
// terminates the others and names its axis. `job(engine, axis, onEvent)` returns the job's
// result. The status bar shows each job's progress and the longest time left.
export async function runAxes(label, axes, methods, job, estimates = []) {
  const workers = pool(axes.length, 'cascal-axis');
  const trackers = axes.map((a, i) => new AxisProgress(a.label ?? (a.name ? `axis ${a.name}` : ''), a.first ?? 0, a.methods ?? methods, estimates[i] ?? null));
  try {
    return await runJob(label, async (_eng, onProgress) => {
      const report = () => {
        // the job's time left: the longest of the axes still running (shown with two or more)
        const running = trackers.filter((t) => !t.done);
        const lefts = running.map((t) => t.secondsLeft());
        const left = running.length > 1 && lefts.every((v) => v !== null) ? Math.max(...lefts) : null;
        onProgress({ done: trackers.reduce((s, t) => s + t.fraction(), 0), total: trackers.length, text: trackers.map((t) => t.text()).join(' · ') + (left === null ? '' : ` · all axes ≈ ${Math.ceil(left)} s left`) });
      };
      return workers.run(axes.map((a, i) => (eng) => job(eng, a, (ev) => { trackers[i].update(ev); report(); })
        .then((r) => { trackers[i].done = true; report(); return r; })
        .catch((e) => {
          if (!e.cancelled) { e.message = `${a.name ? `axis ${a.name}` : a.label ?? 'axis'}: ${e.message}`; workers.cancel(); }
          throw e;
        })));
    }, { onCancel: () => workers.cancel() });
  } finally {
    workers.close();
  }
}

// The Fit view's comparison: per axis the cascade in the chosen propagation mode, Alternative
// 1 (propagation "none") beside it when that is another mode, and the lookup table; refused
// before anything runs when a stage cannot be fitted (estimateCascade says why).
export async function fitCascadeBaselines() {
  const propagation = state.propagation;
  const axes = cascadeAxes();
  const what = `Fitting the cascade (${propagation}) and baselines${axes.length > 1 ? `, ${axes.length} axes` : ''}`;
  let requests;
  try { requests = await Promise.all(axes.map((a) => cascadeRequest(a.axis, propagation))); } catch (e) { status(`${what}: ${e.message}`, 'error'); throw e; }
  const estimates = [];
  let refusal;
  try {
    refusal = await preflight(requests, axes.map((a) => (axes.length > 1 ? `axis ${a.name}: ` : '')), estimates);
  } catch (e) {
    preflightRefusal.message = `${what}: ${e.message}`;
    status(preflightRefusal.message, 'error');
    throw e;
  }
  if (refusal) throw refuse(what, refusal);
  preflightRefusal.message = null;
  const { xq, truth, label } = cascadeQuery();
  const sweeps = sweepQueries();
  const methods = propagation === 'none' ? ['none'] : [propagation, 'none'];
  const key = newId('c');
  // With a core per axis and method, each method of an axis fits in its own worker (the
  // lookup table with the last); otherwise one worker per axis fits its methods in turn.
  const cores = defaultThreads(navigator.hardwareConcurrency);
  const split = methods.length > 1 && axes.length * methods.length <= cores;
  const jobs = split
    ? axes.flatMap((a) => methods.map((m, i) => ({ ...a, label: `${a.name ? `axis ${a.name}, ` : ''}${m}`, first: i, methods: 1, only: [m], lookup: i === methods.length - 1 })))
    : axes.map((a) => ({ ...a, first: 0, methods: methods.length, only: methods, lookup: true }));
  const done = await runAxes(jobs.length > 1 ? `${what} in ${jobs.length} workers` : what, jobs, methods.length, (eng, j, onEvent) =>
    eng.call('cascadeAxis', { key: `${key}-${j.axis}`, request: requests[j.axis], methods: j.only, methodOffset: j.first, lookup: j.lookup ? lookupRequest(j.axis) : null, xq, truth, sweeps: sweeps.map((s) => s.xq) }, { onProgress: onEvent }), jobs.map((j) => estimates[j.axis]));
  // each axis's jobs in method order: their methods and sweep curves side by side
  const results = axes.map((a) => {
    const mine = done.filter((_, i) => jobs[i].axis === a.axis);
    return { methods: mine.flatMap((r) => r.methods), lookup: mine.find((r) => r.lookup)?.lookup ?? null, sweeps: sweeps.map((_, k) => mine.flatMap((r) => r.sweeps[k])) };
  });
  const perAxis = results.map((r, i) => ({ methods: r.methods, lookupError: r.lookup?.error ?? null, ...axes[i], sweeps: sweeps.map((s, k) => ({ along: s.along, fixed: s.fixed, column: s.column, other: s.other, xs: s.xs, methods: r.sweeps[k] })) }));
  // methods and xq of axis 0 at the top level: the single-axis shape of earlier sessions.
  set({ cascade: { methods: perAxis[0].methods, xq, key, label, propagation, stages: state.stages.length, axes: perAxis } });
  return perAxis;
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

// The alignment data set of the OPS (thesis §4.4.1, Figure 4.10): PTB/CPA orientations, spot positions and the
// perturbations Δθ, from the default geometry.
export const ALIGNMENT_SPEC = { grid: { phiZ: 12, phiX: 8 }, perturbationsPerOrientation: 2, seed: 1 };
export async function loadAlignment() {
  const g = await engine.call('call', { fn: 'opsDefaultGeometry', args: [] });
  const a = await engine.call('call', { fn: 'simulateAlignmentData', args: [g, ALIGNMENT_SPEC] });
  await loadDataset('alignment.csv', csvOf({ phi_z: a.phiZ, phi_x: a.phiX, x_ops: a.xOps, y_ops: a.yOps, dtheta_z: a.dthetaZ, dtheta_x: a.dthetaX }));
  status(`alignment data: ${a.phiZ.length} rows (simulateAlignmentData on opsDefaultGeometry)`, 'ok');
  return { fit: false };
}
