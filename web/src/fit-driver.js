// The fit driver: runs a stage's fit (its optimiser's starts on several workers when that
// pays), moves a fit to another optimum, and runs the Fit view's cascade comparison; checks
// each with the core's pre-flight (estimateCascade) first and stores the results in state.
import { state, set, newId } from './store.js';
import { has, jobWorker, coreCall } from './compute.js';
import { pool } from './worker-client.js';
import { parallelPlan, defaultThreads, DEFAULT_MAX_THREADS } from '../../pkg/cascal.starts.js';
import { status, runJob, runAxes } from './jobs.js';
import { AxisProgress } from './fit-progress.js';
import { stageLabel, cascadeAxes } from './datasets.js';
import { fitRequest, fitEstimateRequest, modelRef, cascadeRequest, lookupRequest, cascadeQuery, sweepQueries } from './requests.js';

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
    refusal = await preflight([fitEstimateRequest(stage, request)], [''], estimates);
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
    r = await runJob(label, (worker, onProgress) => {
      const progress = (ev) => { tracker.update(ev); onProgress({ done: tracker.fraction(), total: 1, text: tracker.text() }); };
      return threads > 1 ? fitOnWorkers(worker, key, request, threads, progress) : worker.call('fit', { key, request }, { onProgress: progress });
    }, { onCancel: () => { jobWorker.cancel(); startHelpers.cancel(); } });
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
async function fitOnWorkers(jobW, key, request, threads, onProgress) {
  const workers = [jobW, ...startHelpers.workers.slice(0, threads - 1)];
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
    if (value.merge) return jobW.call('fitStarts', { key, request, batches: value.merge });
    const reports = new Array(value.run.length);
    let next = 0;
    await Promise.all(workers.slice(0, value.run.length).map(async (w) => {
      while (next < value.run.length) {
        const k = next++;
        const id = item++;
        const r = await w.call('fitStarts', { key: null, request, batches: value.run[k] }, { onProgress: (ev) => progress(id, ev) });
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
  const r = await runJob(`${stageLabel(stage)}: optimum ${optimum + 1}`, (worker) => worker.call('atOptimum', { ref: modelRef(fit), key: newId('m'), optimum, request: { x: request.x, y: request.y } }));
  return keepFit(stage, r, fit.n, fit.seconds);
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
  const done = await runAxes(jobs.length > 1 ? `${what} in ${jobs.length} workers` : what, jobs, methods.length, (worker, j, onEvent) =>
    worker.call('cascadeAxis', { key: `${key}-${j.axis}`, request: requests[j.axis], methods: j.only, methodOffset: j.first, lookup: j.lookup ? lookupRequest(j.axis) : null, xq, truth, sweeps: sweeps.map((s) => s.xq) }, { onProgress: onEvent }), jobs.map((j) => estimates[j.axis]));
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
