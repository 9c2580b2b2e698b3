// The 2-DOF coarse pointing assembly (thesis §4.5.4), on the loaded files (two chained
// 2-DOF stages, Data view) or on simulateCpa: per axis the GP cascade of the core's
// cpaPreset fitted by fitCpa (propagation and kernel form as chosen) beside the bilinear
// lookup table fitCpaLookup and the uncalibrated CPA reading. On the simulation: RMS on the
// training grid and at the held-out cell centres against the truth, η̂ along an azimuth and
// a diagonal sweep with the 99 % band (Figures 4.14–4.15) and the error surfaces over the
// held-out grid. Beside each sweep of the CPA Hall encoder (panel (b) of Figures 4.14–4.15: η̂_φ =
// f̂ − φ) the PTB stage's panel (a): stage 0's η̂_θ = f̂_0(θ) − θ with its 99 % band and the
// D2 points near the sweep line; on the simulation the drawn error functions η (truth, as in
// Figures 4.12–4.13) beside each estimate, and the error surfaces of §4.5.4 as heatmaps
// (η̂, η and their difference, the error of the calibrated reading). On loaded data (no
// truth): the correction's size, the cascade beside the table, and η̂ along a sweep of each
// CPA angle with the 99 % band, stage 0's beside it, and both η̂ surfaces. All fitting runs in
// workers, one per axis, both at once, with progress and the time left.
import { state, set } from '../store.js';
import { has, coreCall } from '../compute.js';
import { runAxes, status } from '../jobs.js';
import { tables, stageTargets, chainProblem } from '../datasets.js';
import { points, stageInputs, sweepQueries, cpaAxisRequest, cpaEstimateRequest } from '../requests.js';
import { preflight } from '../fit-driver.js';
import { loadCpaPreset } from '../kernels.js';
import { linePlot, heatmap, color } from '../plot.js';
import { toUnit, label, num } from '../units.js';
import { esc } from '../dom.js';
import { bandCoverage, CPA_MEASURED, overConfident, pct } from '../coverage.js';
import { calibrationPlot } from './fit.js';
import { grid2 } from './calibration.js';

export const id = 'cpa';
export const title = 'CPA (2-DOF)';
export const needs = ['cpaPreset', 'fitCpa', 'fitCpaLookup'];
const Z99 = 2.5758293035489004;
const AXES = ['z', 'x'];
export const DEFAULTS = { seed: 0, teeth: 4, n1: 6400, propagation: 'none', form: 'product', cvFolds: 5 };
const GENERALISE = 1.3; // held-out RMS above this × training RMS: a warning

// The last study is state.cpaResult: saved in the session file and the autosave (its
// predictions and truths as plain numbers, which JSON round-trips exactly), so re-opening
// shows the identical table and plots without re-fitting.
let lastError = null;
export const lastStudy = () => state.cpaResult;
const settings = () => ({ ...DEFAULTS, source: loadedCpa() ? 'loaded' : 'simulate', ...(state.cpa || {}) });

export const rmsDiff = (a, b) => { let s = 0; for (let i = 0; i < a.length; i++) s += (a[i] - b[i]) ** 2; return Math.sqrt(s / a.length); };

// The loaded files as the CPA case: two stages of two inputs each, stage 1's reference the
// readings of stage 0's inputs. Null (with the reason in .why) otherwise.
export function loadedCpa() {
  const st = state.stages;
  if (!(st.length === 2 && st.every((s) => s.inputs.length === 2 && stageTargets(s).length === 2)) || chainProblem()) return null;
  const [t0, t1] = st.map((s) => tables.get(s.dataset));
  if (!t0 || !t1) return null;
  const stage1 = { input: points(t1, st[1].inputs), reference: points(t1, stageTargets(st[1])) };
  return {
    names: stageTargets(st[0]).map((c) => c),
    axis: (axis) => ({ stage0: { input: points(t0, st[0].inputs), target: t0.data[stageTargets(st[0])[axis]] }, stage1 }),
    files: st.map((s) => state.datasets.find((d) => d.id === s.dataset)?.name),
  };
}

// Runs the study: the two axes are independent fits, so each runs in its own worker (two at
// once, a fresh pair per run, terminated when it ends). Progress shows both workers'
// evaluations and the time left; Cancel terminates both; a failure on either axis
// terminates the other too, names the axis, and leaves the previous study as it was.
// On loaded data a fit the engine cannot do is refused before it starts (estimateCascade).
export async function runStudy(patch = {}) {
  const spec = { ...settings(), ...patch };
  if (!('restarts' in patch)) delete spec.restarts;
  if (!('maxIter' in patch)) delete spec.maxIter;
  spec.cvFolds ??= DEFAULTS.cvFolds;
  set({ cpa: spec, view: 'cpa' });
  const { seed, teeth, n1, propagation, form, source, cvFolds } = spec;
  // The optimizer's defaults unless restarts/maxIter were given (#demo=cpa&maxIter=3&restarts=0).
  const optimize = spec.restarts !== undefined || spec.maxIter !== undefined ? { ...(spec.restarts !== undefined ? { restarts: spec.restarts } : {}), ...(spec.maxIter !== undefined ? { maxIter: spec.maxIter } : {}) } : undefined;
  const loaded = source === 'loaded' ? loadedCpa() : null;
  if (source === 'loaded' && !loaded) { lastError = 'loaded data: open two chained 2-DOF files first (Data view: ptb_z, ptb_x, theo_z, theo_x and cpa_z, cpa_x, ptb_z, ptb_x)'; set({ view: 'cpa' }); throw new Error(lastError); }
  const sweeps = loaded ? sweepQueries() : [];
  // The η̂ surfaces on loaded data: a SURFACE × SURFACE grid over the CPA readings (on the
  // simulation the held-out cell centres are the grid).
  const surface = loaded ? grid2(stageInputs(state.stages[1]).cols, SURFACE) : null;
  const what = loaded ? `CPA: fitting both axes of ${loaded.files.join(' + ')} in 2 workers (${propagation}, ${form})` : `CPA: simulating and fitting both axes in 2 workers (N1 = ${n1}, ${propagation}, ${form})`;
  let result;
  const estimates = [];
  try {
    if (loaded) {
      const requests = await Promise.all([0, 1].map(async (axis) => cpaEstimateRequest(await coreCall('cpaPreset', [{ axis, ...(teeth ? { teeth } : {}), form }]), propagation, loaded.axis(axis))));
      const refusal = await preflight(requests, AXES.map((a) => `axis ${a}: `), estimates);
      if (refusal) throw new Error(`${what}: not started — ${refusal.join('; ')}`);
    }
    // each axis's fitCpa request (the preset is loaded first so that its errors name the axis)
    const axisRequests = await Promise.all([0, 1].map((axis) => loadCpaPreset(coreCall, axis, teeth, form)
      .then(() => cpaAxisRequest({ axis, teeth, form, propagation, cvFolds, optimize }), (e) => { e.message = `axis ${AXES[axis]}: ${e.message}`; throw e; })));
    result = await runAxes(what, AXES.map((name, axis) => ({ axis, name })), 1, (worker, a, onEvent) =>
      worker.call('cpaAxis', { seed, teeth, n1, form, axis: a.axis, request: axisRequests[a.axis], loaded: loaded ? loaded.axis(a.axis) : null, sweeps: sweeps.map((q) => q.xq), surface: surface ? surface.xq : null }, { onProgress: onEvent }), estimates)
      .then((parts) => assemble(parts, { source: loaded ? 'loaded' : 'simulate', files: loaded ? loaded.files : null, seed, teeth, n1: n1 || null, propagation, form, cvFolds: cvFolds || null, optimize: optimize || null }, sweeps, surface));
    lastError = null;
  } catch (e) {
    lastError = e.cancelled ? 'cancelled' : e.message;
    if (!e.cancelled) status(e.message, 'error');
    set({ view: 'cpa' });
    throw e;
  }
  set({ cpaResult: result, view: 'cpa' });
  return result;
}

// The study as saved in the session file and the autosave. On the simulation both workers
// drew from the same seed, so their grids must agree exactly.
function assemble([z, x], spec, sweeps, surface) {
  const same = (a, b) => a === b || (a && b && a.length === b.length && a.every((v, i) => Object.is(v, b[i])));
  if (z.n0 !== x.n0 || z.n1 !== x.n1 || z.nHeld !== x.nHeld || !same(z.heldTruth, x.heldTruth)) throw new Error('CPA: the two axes\' workers fitted different data');
  const meta = sweeps.map((s) => ({ along: s.along, fixed: s.fixed, column: s.column, other: s.other, xs: s.xs }));
  return { spec, n0: z.n0, n1: z.n1, nHeld: z.nHeld, heldTruth: z.heldTruth, sweeps: meta, surface: surface ? { gx: surface.gx, gy: surface.gy } : null, axes: [z.axis, x.axis] };
}

const SURFACE = 40;
// |v| on the circle (v an angle difference).
const circ = (v) => Math.abs(((((v + Math.PI) % (2 * Math.PI)) + 2 * Math.PI) % (2 * Math.PI)) - Math.PI);

// Per axis and method: {train, held, seconds, ...} against the simulation's truth; on loaded
// data the correction's size (RMS of f̂ − x at the training inputs) and the RMS difference to
// the cascade. Also used by the test through the page.
export function methodRows(a) {
  const c = a.cascade;
  const st1 = c.report?.stages?.[1] || {};
  const lut = a.lookup && !a.lookup.error ? a.lookup : null;
  if (!a.trainTruth) {
    const sig = Math.sqrt(Array.from(c.trainVariance).reduce((s, v) => s + v, 0) / c.trainVariance.length);
    return [
      { key: 'cascade', name: `GP cascade (${c.propagation}, ${c.form})`, correction: rmsDiff(c.trainMean, a.trainCpa), vsCascade: 0, sigma: sig, seconds: c.seconds, engine: st1.engine ?? null, rank: st1.propagatedRank ?? null, cv: st1.crossValidation?.rms ?? null, features: st1.features ?? null },
      lut ? { key: 'lookup', name: 'lookup table (bilinear, Alt. 2)', correction: rmsDiff(lut.trainMean, a.trainCpa), vsCascade: rmsDiff(lut.trainMean, c.trainMean), sigma: null, seconds: lut.seconds, engine: null, rank: null }
        : { key: 'lookup', name: 'lookup table (bilinear, Alt. 2)', correction: null, vsCascade: null, sigma: null, seconds: null, engine: null, rank: null, error: a.lookup?.error },
    ];
  }
  return [
    { key: 'cascade', name: `GP cascade (${c.propagation}, ${c.form})`, train: rmsDiff(c.trainMean, a.trainTruth), held: rmsDiff(c.heldMean, a.heldTruth), seconds: c.seconds, engine: st1.engine ?? null, rank: st1.propagatedRank ?? null, cv: st1.crossValidation?.rms ?? null, features: st1.features ?? null,
      // The held-out truth inside the pointwise 99 % band of the predicted mean and variance.
      coverage: c.heldVariance ? bandCoverage(c.heldMean, c.heldVariance, a.heldTruth) : null },
    lut ? { key: 'lookup', name: 'lookup table (bilinear, Alt. 2)', train: rmsDiff(lut.trainMean, a.trainTruth), held: rmsDiff(lut.heldMean, a.heldTruth), seconds: lut.seconds }
      : { key: 'lookup', name: 'lookup table (bilinear, Alt. 2)', train: null, held: null, seconds: null, error: a.lookup?.error },
    { key: 'uncalibrated', name: 'uncalibrated (CPA reading)', train: rmsDiff(a.trainCpa, a.trainTruth), held: rmsDiff(a.heldCpa, a.heldTruth), seconds: null },
  ];
}

export function render(root) {
  const missing = needs.filter((n) => !has(n));
  if (missing.length) {
    root.innerHTML = `<section class="card"><h2>2-DOF CPA</h2><p class="muted">Not available in this build: ${missing.map((m) => `<code>${m}</code>`).join(', ')} not in pkg/cascal.js.</p></section>`;
    return;
  }
  const s = settings();
  const loaded = loadedCpa();
  const eu = state.display.errorUnit;
  const sel = (idn, opts, v) => `<select id="${idn}">${opts.map((o) => `<option ${o === v ? 'selected' : ''}>${o}</option>`).join('')}</select>`;
  const sim = s.source !== 'loaded';
  root.innerHTML = `<section class="card"><h2>2-DOF coarse pointing assembly (thesis §4.5.4)</h2>
    <div class="row">
      <label>data <select id="cpa-source"><option value="loaded" ${!sim ? 'selected' : ''} ${loaded ? '' : 'disabled'}>loaded data${loaded ? ` (${esc(loaded.files.join(' + '))})` : ' (none: open two 2-DOF files)'}</option><option value="simulate" ${sim ? 'selected' : ''} ${has('simulateCpa') ? '' : 'disabled'}>simulate (simulateCpa)</option></select></label>
      <span ${sim ? '' : 'hidden'}><label>seed <input id="cpa-seed" type="number" value="${s.seed}" class="w5"></label>
      <label>N1 (a square) <input id="cpa-n1" type="number" min="4" value="${s.n1}" class="w6"></label></span>
      <label>teeth <input id="cpa-teeth" type="number" min="1" value="${s.teeth}" class="w4"></label>
      <label>propagation ${sel('cpa-prop', ['none', 'full'], s.propagation)}</label>
      <label>kernel form ${sel('cpa-form', ['product', 'sum'], s.form)}</label>
      <button id="cpa-run" class="primary" data-compute>${sim ? 'Simulate and fit' : 'Fit both axes'}</button>
    </div>
    <div class="muted small">${sim ? 'simulateCpa({seed, teeth, n1}) → ' : ''}per axis fitCpa, the core's cpaPreset({axis, teeth, form}) with these settings (stage 0: PTB → theodolite, stage 1: CPA → PTB; engine chosen by the core) and fitCpaLookup, one worker per axis, both at once; Cancel in the status bar stops both.</div>
    <div id="cpa-error" class="error" ${lastError ? '' : 'hidden'}>${esc(lastError || '')}</div></section>
    <div id="cpa-results">${state.cpaResult ? '' : '<section class="card"><p class="muted">Not fitted yet.</p></section>'}</div>`;
  const q = (x) => root.querySelector(x);
  q('#cpa-source').onchange = () => set({ cpa: { ...settings(), source: q('#cpa-source').value } });
  q('#cpa-run').onclick = async () => {
    const source = q('#cpa-source').value;
    const n1 = Math.round(Number(q('#cpa-n1').value));
    const m = Math.round(Math.sqrt(n1));
    if (source === 'simulate' && !(m >= 2 && m * m === n1)) { lastError = `N1 = ${q('#cpa-n1').value}: expected a perfect square ≥ 4`; set({ view: 'cpa' }); return; }
    try {
      await runStudy({ source, seed: Math.round(Number(q('#cpa-seed').value)) || 0, teeth: Math.max(1, Math.round(Number(q('#cpa-teeth').value)) || 4), n1, propagation: q('#cpa-prop').value, form: q('#cpa-form').value });
    } catch { /* shown */ }
  };
  if (state.cpaResult) drawResults(q('#cpa-results'), state.cpaResult, eu);
}

function hyperRows(a) {
  const out = [];
  const walk = (obj, prefix) => {
    if (typeof obj === 'number') { out.push([prefix, obj]); return; }
    if (Array.isArray(obj)) { obj.forEach((v, i) => walk(v, `${prefix}[${i}]`)); return; }
    if (obj && typeof obj === 'object') for (const [k, v] of Object.entries(obj)) if (!['bounds', 'fixed', 'dims', 'period', 'type'].includes(k)) walk(v, prefix ? `${prefix}.${k}` : k);
  };
  for (const h of a.cascade.hyper || []) walk({ kernel: h.kernel, noiseVariance: h.noiseVariance, logMarginalLikelihood: h.logMarginalLikelihood }, `stage${h.stage}`);
  return out;
}

function drawResults(box, r, eu) {
  const u = label(eu);
  const sp = r.spec;
  const loaded = sp.source === 'loaded';
  const cell = (k, v, f = (x) => num(toUnit(x, eu))) => `<td data-k="${k}" data-raw="${v ?? ''}">${v === null || v === undefined ? '—' : f(v)}</td>`;
  let html = `<section class="card"><h2>Results</h2><div class="muted small" id="cpa-summary">${loaded ? `loaded data ${esc((sp.files || []).join(' + '))}: N2 = ${r.n0} PTB–theodolite points, N1 = ${r.n1} CPA–PTB points` : `seed ${sp.seed}, ${sp.teeth} teeth, N2 = ${r.n0} PTB–theodolite points, N1 = ${r.n1} CPA–PTB points, ${r.nHeld} held-out cell centres`} · propagation ${esc(sp.propagation)}, kernel form ${esc(sp.form)} · optimizer ${sp.optimize ? esc(JSON.stringify(sp.optimize)) : 'defaults'} · RMS in ${u}</div>
    <div class="wide"><table class="cpa-results">`;
  if (loaded) {
    html += `<tr><th>axis</th><th>method</th><th>RMS correction f̂ − x (training inputs)</th><th>RMS difference to the cascade</th><th>RMS σ of the band</th><th><span class="nw">${sp.cvFolds || 5}-fold</span> CV RMS</th><th>fit (s)</th><th>stage-1 engine</th><th>features</th><th></th></tr>`;
    for (const a of r.axes) for (const m of methodRows(a)) {
      const k = `${AXES[a.axis]}-${m.key}`;
      html += `<tr data-row="${k}"><td>φ_${AXES[a.axis]}</td><td>${esc(m.name)}</td>${cell(`${k}-correction`, m.correction)}${cell(`${k}-vs-cascade`, m.vsCascade)}${cell(`${k}-sigma`, m.sigma)}${cell(`${k}-cv`, m.cv)}${cell(`${k}-seconds`, m.seconds, (x) => num(x, 3))}${cell(`${k}-engine`, m.engine, (x) => esc(x))}${cell(`${k}-features`, m.features, (x) => String(x))}<td class="small muted">${m.error ? esc(m.error) : ''}</td></tr>`;
    }
  } else {
    html += `<tr><th>axis</th><th>method</th><th>RMS training grid</th><th>RMS <span class="nw">held-out</span></th><th>99 % band holds the <span class="nw">held-out</span> truth</th><th><span class="nw">${sp.cvFolds || 5}-fold</span> CV RMS</th><th>fit (s)</th><th>stage-1 engine</th><th>features</th><th>propagated rank</th><th></th></tr>`;
    for (const a of r.axes) for (const m of methodRows(a)) {
      const k = `${AXES[a.axis]}-${m.key}`;
      const warn = m.held !== null && m.train !== null && m.held > GENERALISE * m.train;
      html += `<tr data-row="${k}"><td>φ_${AXES[a.axis]}</td><td>${esc(m.name)}</td>${cell(`${k}-train`, m.train)}${cell(`${k}-held`, m.held)}
        <td data-k="${k}-coverage" data-raw="${m.coverage ?? ''}">${m.coverage == null ? '—' : `${pct(m.coverage)}${overConfident(m.coverage) ? ' <span class="small warn" data-k="' + k + '-overconfident">over-confident</span>' : ''}`}</td>
        ${cell(`${k}-cv`, m.cv)}${cell(`${k}-seconds`, m.seconds, (x) => num(x, 3))}${cell(`${k}-engine`, m.engine, (x) => esc(x))}${cell(`${k}-features`, m.features, (x) => String(x))}${cell(`${k}-rank`, m.rank, (x) => String(x))}
        <td>${warn ? `<span class="error small" data-k="${k}-warning" title="held-out RMS ${num(m.held / m.train, 3)}× the training RMS: the calibration does not generalise between training points">⚠ held-out ${num(m.held / m.train, 3)}× training</span>` : m.error ? `<span class="small muted">${esc(m.error)}</span>` : ''}</td></tr>`;
    }
  }
  html += `</table></div>${loaded ? '' : `<p class="muted small" data-k="coverage-footnote">99 % band coverage = fraction of the ${r.nHeld} held-out truths inside mean ± 2.576 σ of the cascade's predicted variance (latent + noise + upstream); below 95 % the band is over-confident. Measured at N1 = 6400, seeds 0–4 (cargo bench --bench cpa): none ${CPA_MEASURED.none}, full ${CPA_MEASURED.full}.</p>`}`;
  for (const a of r.axes) {
    html += `<details><summary>φ_${AXES[a.axis]}: fitted hyperparameters of the cascade</summary><table class="kv small">${hyperRows(a).map(([p, v]) => `<tr><th>${esc(p)}</th><td data-hyper="${AXES[a.axis]}:${esc(p)}" data-raw="${v}">${num(v, 6)}</td></tr>`).join('')}</table></details>`;
  }
  html += '</section>';
  if (loaded) {
    // Per sweep: stage 0's η̂_θ (panel (a)) beside the cascade's η̂_φ (panel (b), fit.js).
    for (const a of r.axes) for (const sw of r.sweeps || []) html += `<section class="card two"><div id="cpa-ptb-${AXES[a.axis]}-${sw.along}"></div><div class="calib-plot" id="cpa-cal-${AXES[a.axis]}-${sw.along}" data-axis="${AXES[a.axis]}" data-along="${sw.along}"></div></section>`;
    if (r.surface) for (const a of r.axes) html += `<section class="card two"><div id="cpa-heat-${AXES[a.axis]}-ptb-est"></div><div id="cpa-heat-${AXES[a.axis]}-cpa-est"></div></section>`;
    box.innerHTML = html;
    drawLoaded(box, r, eu);
    return;
  }
  for (const a of r.axes) {
    const x = AXES[a.axis];
    for (const name of ['az', 'diag']) html += `<section class="card two"><div id="cpa-ptb-${name}-${x}"></div><div id="cpa-sweep-${name}-${x}"></div></section>`;
    html += `<section class="card three">${['ptb-est', 'ptb-true', 'ptb-diff', 'cpa-est', 'cpa-true'].map((k) => `<div id="cpa-heat-${x}-${k}"></div>`).join('')}<div id="cpa-heat-${x}"></div></section>`;
  }
  box.innerHTML = html;
  drawPlots(box, r, eu);
}

// Held-out rows are the m × m cell centres, φ_z outer (row = iz·m + ix).
export function sweeps(r) {
  const n = r.nHeld, m = Math.round(Math.sqrt(n));
  const t = r.heldTruth;
  let best = 0;
  for (let ix = 0; ix < m; ix++) if (circ(t[ix * 2 + 1] - Math.PI) < circ(t[best * 2 + 1] - Math.PI)) best = ix;
  const azimuth = Array.from({ length: m }, (_, iz) => iz * m + best).sort((p, q) => t[p * 2] - t[q * 2]);
  const diagonal = Array.from({ length: m }, (_, k) => k * m + k).sort((p, q) => t[p * 2] - t[q * 2]);
  return { m, azimuth, diagonal, thetaX: t[best * 2 + 1] };
}

// The D2 points (stage 0's training data: PTB readings θ and the theodolite's θ_t) nearest a
// sweep line, projected on it (Figures 4.14a–4.15a): those whose distance to the line is
// within NEAR of the smallest (well above the readings' errors, well below the grid
// spacing). `off(θz, θx)`: a point's distance to the line; `at`: its coordinate along the
// sweep. y is the measured error θ_t − θ of `axis`.
const NEAR = 0.02; // rad
export function d2Near(stage0, axis, off, at) {
  const { input, target } = stage0;
  const n = target.length, d = [];
  for (let i = 0; i < n; i++) d.push(off(input.data[2 * i], input.data[2 * i + 1]));
  const dmin = Math.min(...d);
  const x = [], y = [];
  for (let i = 0; i < n; i++) if (d[i] <= dmin + NEAR) { x.push(at(input.data[2 * i], input.data[2 * i + 1])); y.push(target[i] - input.data[2 * i + axis]); }
  return { x, y, distance: dmin };
}

// η̂ along a sweep with its 99 % band, the truth η and other estimates (dashed) where given,
// and measured points (markers): one shared, sorted x as uPlot needs (the points' x merged
// in, the curves spanning the gaps). Values in radians; drawn in the error unit.
function etaPlot(el, { id, title, xLabel, xs, eta, half, truth, others = [], pts, eu }) {
  const u = (v) => (v === null || v === undefined ? null : toUnit(v, eu));
  const rows = xs.map((x, i) => ({ x, i, p: -1 }));
  if (pts) pts.x.forEach((x, k) => rows.push({ x, i: -1, p: k }));
  rows.sort((a, b) => a.x - b.x);
  const at = (f) => rows.map((r) => (r.i >= 0 ? u(f(r.i)) : null));
  const series = [
    { label: '99 % lower', stroke: 'rgba(31,95,168,0.5)', width: 1 },
    { label: '99 % upper', stroke: 'rgba(31,95,168,0.5)', width: 1 },
    { label: eta.label, stroke: color(0), width: 2 },
  ];
  const data = [rows.map((r) => r.x), at((i) => eta.values[i] - half[i]), at((i) => eta.values[i] + half[i]), at((i) => eta.values[i])];
  if (truth) { series.push({ label: truth.label, stroke: '#111', dash: [2, 2], width: 1.5 }); data.push(at((i) => truth.values[i])); }
  others.forEach((o, k) => { series.push({ label: o.label, stroke: color(k + 1), dash: [5, 3] }); data.push(at((i) => o.values[i])); });
  if (pts) { series.push({ label: pts.label, stroke: color(2), points: true, size: 7 }); data.push(rows.map((r) => (r.p >= 0 ? u(pts.y[r.p]) : null))); }
  linePlot(el, { id, title, height: 280, xLabel, yLabel: `inaccuracy (${label(eu)})`, series, bands: [{ series: [2, 1] }], data });
  el.dataset.points = pts ? pts.x.length : 0;
}

const later = (el, draw) => setTimeout(() => { if (el.isConnected) draw(); }, 0);

function drawLoaded(box, r, eu) {
  // one plot per task: several uPlot first draws in one task would be a long task
  for (const a of r.axes) (r.sweeps || []).forEach((s, k) => {
    const x = AXES[a.axis];
    const el = box.querySelector(`#cpa-cal-${x}-${s.along}`);
    const methods = [a.cascade.sweeps[k], ...(a.lookup && a.lookup.sweeps ? [a.lookup.sweeps[k]] : [])];
    later(el, () => calibrationPlot(el, { axis: a.axis, name: x }, { ...s, methods }, eu));
    const pa = box.querySelector(`#cpa-ptb-${x}-${s.along}`);
    if (!a.stage0) { pa.innerHTML = '<p class="muted small">Stage 0 along the sweep: not in this saved study (fit again to draw it).</p>'; return; }
    const own = (i) => (s.along === a.axis ? s.xs[i] : s.fixed);
    const p0 = a.stage0.sweeps[k];
    const xs = Array.from(s.xs);
    const pts = d2Near(a.stage0, a.axis, (tz, tx) => circ((s.along === 0 ? tx : tz) - s.fixed), (tz, tx) => (s.along === 0 ? tz : tx));
    later(pa, () => etaPlot(pa, {
      id: `cpa-ptb-${x}-${s.along}`, eu, xLabel: `${s.column} read as the PTB reading θ (rad)`, xs,
      title: `(a) PTB stage 0, axis ${x}: η̂_θ = f̂_0(θ) − θ along ${s.column} (${s.other} = ${num(s.fixed, 5)} rad), 99 % band`,
      eta: { label: 'η̂_θ (stage 0)', values: xs.map((_, i) => p0.mean[i] - own(i)) },
      half: xs.map((_, i) => Z99 * Math.sqrt(Math.max(0, p0.variance[i]))),
      pts: { ...pts, label: `D2: θ_t − θ (${num(pts.distance, 3)} rad off the line)` },
    }));
  });
  if (!r.surface) return;
  const { gx, gy } = r.surface;
  const n = gx.length;
  for (const a of r.axes) {
    if (!a.stage0 || !a.stage0.surface || !a.cascade.surface) continue;
    const x = AXES[a.axis];
    // grid rows of φ_x (grid2): this axis's reading at point i
    const own = (i) => (a.axis === 0 ? gx[i % n] : gy[Math.floor(i / n)]);
    const common = { x: gx, y: gy, xLabel: `${r.sweeps?.[0]?.column || 'φ_z'} (rad)`, yLabel: `${r.sweeps?.[1]?.column || 'φ_x'} (rad)` };
    const est0 = Float64Array.from({ length: n * n }, (_, i) => toUnit(a.stage0.surface.mean[i] - own(i), eu));
    const est1 = Float64Array.from({ length: n * n }, (_, i) => toUnit(a.cascade.surface.mean[i] - own(i), eu));
    const e0 = box.querySelector(`#cpa-heat-${x}-ptb-est`), e1 = box.querySelector(`#cpa-heat-${x}-cpa-est`);
    later(e0, () => heatmap(e0, { ...common, id: `cpa-heat-${x}-ptb-est`, title: `PTB axis ${x}: η̂_θ = f̂_0(θ) − θ (stage 0, grid read as PTB readings)`, zLabel: `η̂_θ (${label(eu)})`, values: est0 }));
    later(e1, () => heatmap(e1, { ...common, id: `cpa-heat-${x}-cpa-est`, title: `CPA axis ${x}: η̂_φ = f̂(φ) − φ (cascade)`, zLabel: `η̂_φ (${label(eu)})`, values: est1 }));
  }
}

// All at once (a re-opened session compares every plot as soon as the view shows).
function drawPlots(box, r, eu) {
  const later = (_el, draw) => draw();
  const { m, azimuth, diagonal, thetaX } = sweeps(r);
  const t = r.heldTruth;
  for (const a of r.axes) {
    const x = AXES[a.axis];
    const half = (v) => Z99 * Math.sqrt(Math.max(0, v));
    for (const [name, rows, what, off] of [
      ['az', azimuth, `azimuth sweep at θ_x* = ${num(thetaX)} rad (nearest π)`, (tz, tx) => circ(tx - thetaX)],
      ['diag', diagonal, 'diagonal sweep θ_z* = θ_x*', (tz, tx) => circ(tz - tx) / Math.SQRT2],
    ]) {
      const xs = rows.map((i) => t[i * 2]);
      const xLabel = 'θ_z* = φ_z*, true azimuth (rad)';
      // (b) the CPA Hall encoder: η̂_φ = f̂(φ) − φ at the held-out cells' CPA readings φ, and
      // the drawn η_φ = φ* − φ (eq. 4.35).
      const el = box.querySelector(`#cpa-sweep-${name}-${x}`);
      later(el, () => etaPlot(el, {
        id: `cpa-${name}-${x}`, eu, xLabel, xs: Array.from(xs),
        title: `(b) CPA φ_${x}: η̂_φ = f̂(φ) − φ, ${what}, held-out cell centres, 99 % band`,
        eta: { label: 'η̂_φ (GP cascade)', values: rows.map((i) => a.cascade.heldMean[i] - a.heldCpa[i]) },
        half: rows.map((i) => half(a.cascade.heldVariance[i])),
        truth: { label: 'η_φ (truth)', values: rows.map((i) => a.heldTruth[i] - a.heldCpa[i]) },
        others: [{ label: 'η̂_φ (lookup table)', values: rows.map((i) => (a.lookup && a.lookup.heldMean ? a.lookup.heldMean[i] - a.heldCpa[i] : null)) }],
      }));
      // (a) the PTB, stage 0 alone: η̂_θ = f̂_0(θ) − θ at the same cells' PTB readings θ,
      // the drawn η_θ = θ* − θ, and the D2 points nearest the sweep line.
      const pa = box.querySelector(`#cpa-ptb-${name}-${x}`);
      if (!a.stage0 || !a.stage0.held || !a.heldPtb) { pa.innerHTML = '<p class="muted small">(a) PTB stage 0: not in this saved study (fit again to draw it).</p>'; continue; }
      const s0 = a.stage0.held;
      const pts = d2Near(a.stage0, a.axis, off, (tz) => tz);
      later(pa, () => etaPlot(pa, {
        id: `cpa-ptb-${name}-${x}`, eu, xLabel, xs: Array.from(xs),
        title: `(a) PTB θ_${x}: η̂_θ = f̂_0(θ) − θ (stage 0), ${what}, 99 % band`,
        eta: { label: 'η̂_θ (stage 0)', values: rows.map((i) => s0.mean[i] - a.heldPtb[i]) },
        half: rows.map((i) => half(s0.variance[i])),
        truth: { label: 'η_θ (truth)', values: rows.map((i) => a.heldTruth[i] - a.heldPtb[i]) },
        pts: { ...pts, label: `D2: θ_t − θ (${pts.distance < NEAR ? `on the line, ± ${NEAR} rad` : `${num(pts.distance, 3)} rad off the line`})` },
      }));
    }
    // The error surfaces of §4.5.4 over the held-out cells (rows of θ_x: the φ_z-outer order
    // transposed): the estimate η̂, the drawn η and the error of the calibrated reading.
    const gz = Array.from({ length: m }, (_, iz) => t[iz * m * 2]);
    const gx = Array.from({ length: m }, (_, ix) => t[ix * 2 + 1]);
    const surf = (f) => { const v = new Float64Array(m * m); for (let iz = 0; iz < m; iz++) for (let ix = 0; ix < m; ix++) v[ix * m + iz] = toUnit(f(iz * m + ix), eu); return v; };
    const u = label(eu);
    const maps = [
      ['cpa-est', `CPA φ_${x}: η̂_φ = f̂(φ) − φ (cascade)`, `η̂_φ (${u})`, (i) => a.cascade.heldMean[i] - a.heldCpa[i]],
      ['cpa-true', `CPA φ_${x}: η_φ = φ* − φ (truth)`, `η_φ (${u})`, (i) => a.heldTruth[i] - a.heldCpa[i]],
      ['', `CPA φ_${x}: error of the calibrated reading f̂ − φ* (= η̂_φ − η_φ)`, `f̂ − φ* (${u})`, (i) => a.cascade.heldMean[i] - a.heldTruth[i]],
    ];
    if (a.stage0 && a.stage0.held && a.heldPtb) {
      const s0 = a.stage0.held;
      maps.unshift(
        ['ptb-est', `PTB θ_${x}: η̂_θ = f̂_0(θ) − θ (stage 0)`, `η̂_θ (${u})`, (i) => s0.mean[i] - a.heldPtb[i]],
        ['ptb-true', `PTB θ_${x}: η_θ = θ* − θ (truth)`, `η_θ (${u})`, (i) => a.heldTruth[i] - a.heldPtb[i]],
        ['ptb-diff', `PTB θ_${x}: error of the calibrated reading f̂_0 − θ* (= η̂_θ − η_θ)`, `f̂_0 − θ* (${u})`, (i) => s0.mean[i] - a.heldTruth[i]],
      );
    }
    // an estimate and its truth share one colour bar, so the two maps compare cell by cell
    const values = new Map(maps.map(([k, , , f]) => [k, surf(f)]));
    const range = (...ks) => { let lo = Infinity, hi = -Infinity; for (const k of ks) for (const v of values.get(k) || []) { lo = Math.min(lo, v); hi = Math.max(hi, v); } return [lo, hi]; };
    const shared = { 'ptb-est': range('ptb-est', 'ptb-true'), 'ptb-true': range('ptb-est', 'ptb-true'), 'cpa-est': range('cpa-est', 'cpa-true'), 'cpa-true': range('cpa-est', 'cpa-true') };
    for (const [k, title, zLabel] of maps) {
      const hid = k ? `cpa-heat-${x}-${k}` : `cpa-heat-${x}`;
      const el = box.querySelector(`#${hid}`);
      later(el, () => heatmap(el, { id: hid, title: `${title}, held-out cells`, xLabel: 'θ_z* (rad)', yLabel: 'θ_x* (rad)', zLabel, x: gz, y: gx, values: values.get(k), height: 260, zRange: shared[k] }));
    }
  }
}
