// The 2-DOF coarse pointing assembly (thesis §4.5.4), on the loaded files (two chained
// 2-DOF stages, Data view) or on simulateCpa: per axis the GP cascade of the core's
// cpaPreset fitted by fitCascade (propagation and kernel form as chosen) beside the bilinear
// lookup table fitCpaLookup and the uncalibrated CPA reading. On the simulation: RMS on the
// training grid and at the held-out cell centres against the truth, η̂ along an azimuth and
// a diagonal sweep with the 99 % band (Figures 4.14–4.15) and |error| over the held-out
// grid. On loaded data (no truth): the correction's size, the cascade beside the table, and
// η̂ along a sweep of each CPA angle with the 99 % band. All fitting runs in workers, one per
// axis, both at once, with progress and the time left.
import { state, set } from '../store.js';
import { has, runAxes, tables, points, stageTargets, sweepQueries, chainProblem, preflight, coreCall, status } from '../app.js';
import { linePlot, heatmap, color } from '../plot.js';
import { toUnit, label, num } from '../units.js';
import { esc } from '../dom.js';
import { bandCoverage, CPA_MEASURED, overConfident, pct } from '../coverage.js';
import { calibrationPlot } from './fit.js';

export const id = 'cpa';
export const title = 'CPA (2-DOF)';
export const needs = ['cpaPreset', 'fitCascade', 'fitCpaLookup'];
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
  const what = loaded ? `CPA: fitting both axes of ${loaded.files.join(' + ')} in 2 workers (${propagation}, ${form})` : `CPA: simulating and fitting both axes in 2 workers (N1 = ${n1}, ${propagation}, ${form})`;
  let result;
  const estimates = [];
  try {
    if (loaded) {
      const requests = await Promise.all([0, 1].map(async (axis) => {
        const p = await coreCall('cpaPreset', [{ axis, ...(teeth ? { teeth } : {}), form }]);
        const data = loaded.axis(axis);
        return { ...p, propagation, stages: p.stages.map((s, k) => ({ ...s, ...(k === 0 ? data.stage0 : data.stage1) })) };
      }));
      const refusal = await preflight(requests, AXES.map((a) => `axis ${a}: `), estimates);
      if (refusal) throw new Error(`${what}: not started — ${refusal.join('; ')}`);
    }
    result = await runAxes(what, AXES.map((name, axis) => ({ axis, name })), 1, (eng, a, onEvent) =>
      eng.call('cpaAxis', { seed, teeth, n1, propagation, form, optimize, cvFolds, axis: a.axis, loaded: loaded ? loaded.axis(a.axis) : null, sweeps: sweeps.map((q) => q.xq) }, { onProgress: onEvent }), estimates)
      .then((parts) => assemble(parts, { source: loaded ? 'loaded' : 'simulate', files: loaded ? loaded.files : null, seed, teeth, n1: n1 || null, propagation, form, cvFolds: cvFolds || null, optimize: optimize || null }, sweeps));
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
function assemble([z, x], spec, sweeps) {
  const same = (a, b) => a === b || (a && b && a.length === b.length && a.every((v, i) => Object.is(v, b[i])));
  if (z.n0 !== x.n0 || z.n1 !== x.n1 || z.nHeld !== x.nHeld || !same(z.heldTruth, x.heldTruth)) throw new Error('CPA: the two axes\' workers fitted different data');
  const meta = sweeps.map((s) => ({ along: s.along, fixed: s.fixed, column: s.column, other: s.other, xs: s.xs }));
  return { spec, n0: z.n0, n1: z.n1, nHeld: z.nHeld, heldTruth: z.heldTruth, sweeps: meta, axes: [z.axis, x.axis] };
}

// #demo=cpa&n1=1600&seed=…&teeth=…&propagation=…&form=…
export function hashOverrides() {
  const out = {};
  for (const part of location.hash.replace(/^#/, '').split('&')) {
    const [k, v] = part.split('=').map(decodeURIComponent);
    if (['seed', 'teeth', 'n1', 'restarts', 'maxIter'].includes(k) && Number.isFinite(Number(v))) out[k] = Number(v);
    if (k === 'propagation' && ['full', 'none'].includes(v)) out[k] = v;
    if (k === 'form' && ['product', 'sum'].includes(v)) out[k] = v;
  }
  return out;
}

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
    <div class="muted small">${sim ? 'simulateCpa({seed, teeth, n1}) → ' : ''}per axis fitCascade with the core's cpaPreset({axis, teeth, form}) (stage 0: PTB → theodolite, stage 1: CPA → PTB; engine chosen by the core) and fitCpaLookup, one worker per axis, both at once; Cancel in the status bar stops both.</div>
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
    for (const a of r.axes) html += `<section class="card">${(r.sweeps || []).map((s) => `<div class="calib-plot" id="cpa-cal-${AXES[a.axis]}-${s.along}" data-axis="${AXES[a.axis]}" data-along="${s.along}"></div>`).join('')}</section>`;
    box.innerHTML = html;
    // one plot per task: several uPlot first draws in one task would be a long task
    for (const a of r.axes) (r.sweeps || []).forEach((s, k) => {
      const el = box.querySelector(`#cpa-cal-${AXES[a.axis]}-${s.along}`);
      const methods = [a.cascade.sweeps[k], ...(a.lookup && a.lookup.sweeps ? [a.lookup.sweeps[k]] : [])];
      setTimeout(() => { if (el.isConnected) calibrationPlot(el, { axis: a.axis, name: AXES[a.axis] }, { ...s, methods }, eu); }, 0);
    });
    return;
  }
  for (const a of r.axes) {
    const x = AXES[a.axis];
    html += `<section class="card"><div id="cpa-sweep-az-${x}"></div></section><section class="card"><div id="cpa-sweep-diag-${x}"></div></section>`;
  }
  html += `<section class="card two"><div id="cpa-heat-z"></div><div id="cpa-heat-x"></div></section>`;
  box.innerHTML = html;
  drawPlots(box, r, eu);
}

// Held-out rows are the m × m cell centres, φ_z outer (row = iz·m + ix).
export function sweeps(r) {
  const n = r.nHeld, m = Math.round(Math.sqrt(n));
  const t = r.heldTruth;
  const wrapDist = (v) => Math.abs(((v - Math.PI + 3 * Math.PI) % (2 * Math.PI)) - Math.PI);
  let best = 0;
  for (let ix = 0; ix < m; ix++) if (wrapDist(t[ix * 2 + 1]) < wrapDist(t[best * 2 + 1])) best = ix;
  const azimuth = Array.from({ length: m }, (_, iz) => iz * m + best).sort((p, q) => t[p * 2] - t[q * 2]);
  const diagonal = Array.from({ length: m }, (_, k) => k * m + k).sort((p, q) => t[p * 2] - t[q * 2]);
  return { m, azimuth, diagonal, thetaX: t[best * 2 + 1] };
}

function drawPlots(box, r, eu) {
  const { m, azimuth, diagonal, thetaX } = sweeps(r);
  const t = r.heldTruth;
  for (const a of r.axes) {
    const x = AXES[a.axis];
    for (const [name, rows, what] of [['az', azimuth, `azimuth sweep at θ_x = ${num(thetaX)} rad (nearest π)`], ['diag', diagonal, 'diagonal sweep θ_z = θ_x']]) {
      const xs = rows.map((i) => t[i * 2]);
      const err = (mean, i) => toUnit(mean[i] - a.heldTruth[i], eu);
      const sd = (i) => toUnit(Z99 * Math.sqrt(Math.max(0, a.cascade.heldVariance[i])), eu);
      linePlot(box.querySelector(`#cpa-sweep-${name}-${x}`), {
        id: `cpa-${name}-${x}`, title: `φ_${x}: error η̂ = prediction − truth, ${what}, held-out cell centres`, height: 260,
        xLabel: 'θ_z (rad)', yLabel: `error (${label(eu)})`,
        series: [
          { label: '99 % lower', stroke: 'rgba(31,95,168,0.5)', width: 1 },
          { label: '99 % upper', stroke: 'rgba(31,95,168,0.5)', width: 1 },
          { label: 'GP cascade', stroke: color(0), width: 2 },
          { label: 'lookup table', stroke: color(1), dash: [5, 3] },
        ],
        bands: [{ series: [2, 1] }],
        data: [xs, rows.map((i) => err(a.cascade.heldMean, i) - sd(i)), rows.map((i) => err(a.cascade.heldMean, i) + sd(i)), rows.map((i) => err(a.cascade.heldMean, i)), rows.map((i) => (a.lookup && a.lookup.heldMean ? err(a.lookup.heldMean, i) : null))],
      });
    }
    // heatmap values are rows of φ_x: transpose the φ_z-outer order.
    const gz = Array.from({ length: m }, (_, iz) => t[iz * m * 2]);
    const gx = Array.from({ length: m }, (_, ix) => t[ix * 2 + 1]);
    const vals = new Float64Array(m * m);
    for (let iz = 0; iz < m; iz++) for (let ix = 0; ix < m; ix++) { const i = iz * m + ix; vals[ix * m + iz] = toUnit(Math.abs(a.cascade.heldMean[i] - a.heldTruth[i]), eu); }
    heatmap(box.querySelector(`#cpa-heat-${x}`), { id: `cpa-heat-${x}`, title: `φ_${x}: |cascade error| at the held-out cell centres`, xLabel: 'θ_z (rad)', yLabel: 'θ_x (rad)', zLabel: `|error| (${label(eu)})`, x: gz, y: gx, values: vals });
  }
}
