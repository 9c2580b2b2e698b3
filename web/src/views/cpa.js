// The 2-DOF coarse pointing assembly (thesis §4.5.4): simulateCpa, then per axis the GP
// cascade fitCpa (propagation and kernel form as chosen) beside the bilinear lookup table
// fitCpaLookup and the uncalibrated CPA reading; RMS on the training grid, at the held-out
// cell centres and by 5-fold CV; η̂ along an azimuth and a diagonal sweep with the 99 % band
// (Figures 4.14–4.15) and |error| over the held-out grid. All fitting runs in workers, one
// per axis, both at once.
import { state, set } from '../store.js';
import { has, runJob } from '../app.js';
import { pool } from '../worker-client.js';
import { linePlot, heatmap, color } from '../plot.js';
import { toUnit, label, num } from '../units.js';
import { esc } from '../dom.js';
import { bandCoverage, CPA_MEASURED, overConfident, pct } from '../coverage.js';

export const id = 'cpa';
export const title = 'CPA (2-DOF)';
export const needs = ['simulateCpa', 'cpaPreset', 'fitCpa', 'fitCpaLookup'];
const Z99 = 2.5758293035489004;
const AXES = ['z', 'x'];
export const DEFAULTS = { seed: 0, teeth: 4, n1: 6400, propagation: 'none', form: 'product' };
const GENERALISE = 1.3; // held-out RMS above this × training RMS: a warning

// The last study is state.cpaResult: saved in the session file and the autosave (its
// predictions and truths as plain numbers, which JSON round-trips exactly), so re-opening
// shows the identical table and plots without re-fitting.
let lastError = null;
export const lastStudy = () => state.cpaResult;
const settings = () => ({ ...DEFAULTS, ...(state.cpa || {}) });

export const rmsDiff = (a, b) => { let s = 0; for (let i = 0; i < a.length; i++) s += (a[i] - b[i]) ** 2; return Math.sqrt(s / a.length); };

// Runs the study: the two axes are independent fits, so each runs in its own worker (two at
// once, a fresh pair per run, terminated when it ends). Progress counts the four fits of both
// workers; Cancel terminates both; a failure on either axis terminates the other too, names
// the axis, and leaves the previous study (state.cpaResult) as it was.
export async function runStudy(patch = {}) {
  const spec = { ...settings(), ...patch };
  if (!('restarts' in patch)) delete spec.restarts;
  if (!('maxIter' in patch)) delete spec.maxIter;
  set({ cpa: spec, view: 'cpa' });
  const { seed, teeth, n1, propagation, form } = spec;
  // The optimizer's defaults unless restarts/maxIter were given (#demo=cpa&maxIter=3&restarts=0).
  const optimize = spec.restarts !== undefined || spec.maxIter !== undefined ? { ...(spec.restarts !== undefined ? { restarts: spec.restarts } : {}), ...(spec.maxIter !== undefined ? { maxIter: spec.maxIter } : {}) } : undefined;
  const workers = pool(2, 'cascal-cpa');
  let result;
  try {
    result = await runJob(`CPA: simulating and fitting both axes in 2 workers (N1 = ${n1}, ${propagation}, ${form})`, async (_eng, onProgress) => {
      const done = [0, 0];
      const parts = await workers.run([0, 1].map((axis) => (eng) =>
        eng.call('cpaAxis', { seed, teeth, n1, propagation, form, optimize, axis }, {
          onProgress: (p) => { done[axis] = p.done; onProgress({ done: done[0] + done[1], total: 4 }); },
        }).catch((e) => {
          if (!e.cancelled) e.message = `axis φ_${AXES[axis]}: ${e.message}`;
          throw e;
        })));
      return assemble(parts, { seed, teeth, n1: n1 || null, propagation, form, optimize: optimize || null });
    }, { onCancel: () => workers.cancel() });
    lastError = null;
  } catch (e) {
    lastError = e.cancelled ? 'cancelled' : e.message;
    set({ view: 'cpa' });
    throw e;
  } finally {
    workers.close();
  }
  set({ cpaResult: result, view: 'cpa' });
  return result;
}

// The study as the one-worker job returned it (the session file and the autosave keep this
// shape): both workers simulated from the same seed, so their grids must agree exactly.
function assemble([z, x], spec) {
  const same = (a, b) => a.length === b.length && a.every((v, i) => Object.is(v, b[i]));
  if (z.n0 !== x.n0 || z.n1 !== x.n1 || z.nHeld !== x.nHeld || !same(z.heldTruth, x.heldTruth)) throw new Error('CPA: the two axes\' workers simulated different data');
  return { spec, n0: z.n0, n1: z.n1, nHeld: z.nHeld, heldTruth: z.heldTruth, axes: [z.axis, x.axis] };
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

// Flattens a kernel/stage description to "path = value" for the fitted numbers.
function hyperList(obj, prefix = '', out = []) {
  if (obj === null || obj === undefined) return out;
  if (typeof obj === 'number') { out.push([prefix, obj]); return out; }
  if (Array.isArray(obj)) { obj.forEach((v, i) => hyperList(v, `${prefix}[${i}]`, out)); return out; }
  if (typeof obj === 'object') for (const [k, v] of Object.entries(obj)) {
    if (['bounds', 'fixed', 'dims', 'period', 'type'].includes(k)) continue;
    hyperList(v, prefix ? `${prefix}.${k}` : k, out);
  }
  return out;
}

// Per axis and method: {train, held, cv, seconds, ...}; also used by the test through the page.
export function methodRows(a) {
  const c = a.cascade.json;
  return [
    { key: 'cascade', name: `GP cascade (${c.propagation}, ${c.form})`, train: rmsDiff(a.cascade.trainMean, a.trainTruth), held: rmsDiff(a.cascade.heldMean, a.heldTruth), cv: c.crossValidation ? c.crossValidation.rms : null, seconds: a.cascade.seconds, features: c.stage1.featureColumns, rank: c.stage1.propagatedRank, json: c,
      // The held-out truth inside the pointwise 99 % band of the predicted mean and variance.
      coverage: a.cascade.heldVariance ? bandCoverage(a.cascade.heldMean, a.cascade.heldVariance, a.heldTruth) : null },
    { key: 'lookup', name: 'lookup table (bilinear, Alternative 2)', train: rmsDiff(a.lookup.trainMean, a.trainTruth), held: rmsDiff(a.lookup.heldMean, a.heldTruth), cv: null, seconds: a.lookup.seconds },
    { key: 'uncalibrated', name: 'uncalibrated (CPA reading)', train: rmsDiff(a.trainCpa, a.trainTruth), held: rmsDiff(a.heldCpa, a.heldTruth), cv: null, seconds: null },
  ];
}

export function render(root) {
  const missing = needs.filter((n) => !has(n));
  if (missing.length) {
    root.innerHTML = `<section class="card"><h2>2-DOF CPA</h2><p class="muted">Not available in this build: ${missing.map((m) => `<code>${m}</code>`).join(', ')} not in pkg/cascal.js.</p></section>`;
    return;
  }
  const s = settings();
  const eu = state.display.errorUnit;
  const sel = (idn, opts, v) => `<select id="${idn}">${opts.map((o) => `<option ${o === v ? 'selected' : ''}>${o}</option>`).join('')}</select>`;
  root.innerHTML = `<section class="card"><h2>2-DOF coarse pointing assembly (thesis §4.5.4)</h2>
    <div class="row">
      <label>seed <input id="cpa-seed" type="number" value="${s.seed}" class="w5"></label>
      <label>teeth <input id="cpa-teeth" type="number" min="1" value="${s.teeth}" class="w4"></label>
      <label>N1 (a square) <input id="cpa-n1" type="number" min="4" value="${s.n1}" class="w6"></label>
      <label>propagation ${sel('cpa-prop', ['none', 'full'], s.propagation)}</label>
      <label>kernel form ${sel('cpa-form', ['product', 'sum'], s.form)}</label>
      <button id="cpa-run" class="primary" data-compute>Simulate and fit</button>
    </div>
    <div class="muted small">simulateCpa({seed, teeth, n1}) → per axis fitCpa (stage 0: PTB → theodolite, stage 1: CPA → PTB) and fitCpaLookup, one worker per axis, both at once; a fit takes seconds to minutes per axis (Cancel in the status bar stops both).</div>
    <div id="cpa-error" class="error" ${lastError ? '' : 'hidden'}>${esc(lastError || '')}</div></section>
    <div id="cpa-results">${state.cpaResult ? '' : '<section class="card"><p class="muted">Not fitted yet.</p></section>'}</div>`;
  const q = (x) => root.querySelector(x);
  q('#cpa-run').onclick = async () => {
    const n1 = Math.round(Number(q('#cpa-n1').value));
    const m = Math.round(Math.sqrt(n1));
    if (!(m >= 2 && m * m === n1)) { lastError = `N1 = ${q('#cpa-n1').value}: expected a perfect square ≥ 4`; set({ view: 'cpa' }); return; }
    try {
      await runStudy({ seed: Math.round(Number(q('#cpa-seed').value)) || 0, teeth: Math.max(1, Math.round(Number(q('#cpa-teeth').value)) || 4), n1, propagation: q('#cpa-prop').value, form: q('#cpa-form').value });
    } catch { /* shown */ }
  };
  if (state.cpaResult) drawResults(q('#cpa-results'), state.cpaResult, eu);
}

function drawResults(box, r, eu) {
  const u = label(eu);
  const sp = r.spec;
  let html = `<section class="card"><h2>Results</h2><div class="muted small" id="cpa-summary">seed ${sp.seed}, ${sp.teeth} teeth, N2 = ${r.n0} PTB–theodolite points, N1 = ${r.n1} CPA–PTB points, ${r.nHeld} held-out cell centres · propagation ${esc(sp.propagation)}, kernel form ${esc(sp.form)} · optimizer ${sp.optimize ? esc(JSON.stringify(sp.optimize)) : 'defaults'} · RMS in ${u}</div>
    <div class="wide"><table class="cpa-results"><tr><th>axis</th><th>method</th><th>RMS training grid</th><th>RMS <span class="nw">held-out</span></th><th>99 % band holds the <span class="nw">held-out</span> truth</th><th><span class="nw">5-fold</span> CV RMS</th><th>fit (s)</th><th>feature columns</th><th>propagated rank</th><th></th></tr>`;
  for (const a of r.axes) {
    for (const m of methodRows(a)) {
      const k = `${AXES[a.axis]}-${m.key}`;
      const warn = m.held > GENERALISE * m.train;
      html += `<tr data-row="${k}"><td>φ_${AXES[a.axis]}</td><td>${esc(m.name)}</td>
        <td data-k="${k}-train" data-raw="${m.train}">${num(toUnit(m.train, eu))}</td>
        <td data-k="${k}-held" data-raw="${m.held}">${num(toUnit(m.held, eu))}</td>
        <td data-k="${k}-coverage" data-raw="${m.coverage ?? ''}">${m.coverage == null ? '—' : `${pct(m.coverage)}${overConfident(m.coverage) ? ' <span class="small warn" data-k="' + k + '-overconfident">over-confident</span>' : ''}`}</td>
        <td data-k="${k}-cv" data-raw="${m.cv ?? ''}">${m.cv === null ? '—' : num(toUnit(m.cv, eu))}</td>
        <td data-k="${k}-seconds" data-raw="${m.seconds ?? ''}">${m.seconds === null ? '—' : num(m.seconds, 3)}</td>
        <td data-k="${k}-features" data-raw="${m.features ?? ''}">${m.features ?? '—'}</td>
        <td data-k="${k}-rank" data-raw="${m.rank ?? ''}">${m.rank ?? '—'}</td>
        <td>${warn ? `<span class="error small" data-k="${k}-warning">⚠ held-out RMS ${num(m.held / m.train, 3)}× training RMS: does not generalise between training points</span>` : ''}</td></tr>`;
    }
  }
  html += `</table></div><p class="muted small" data-k="coverage-footnote">99 % band coverage = fraction of the ${r.nHeld} held-out truths inside mean ± 2.576 σ of the cascade's predicted variance (stage 1's latent variance + its misfit σ² + in mode none stage 0's variance, carried through); below 95 % the band is over-confident. Measured at N1 = 6400, seeds 0–4 (cargo bench --bench cpa): none ${CPA_MEASURED.none}, full ${CPA_MEASURED.full} — both hold the truth (conservative: the band's σ is up to 2.8× the error).</p>`;
  for (const a of r.axes) {
    const c = a.cascade.json;
    const hyp = [...hyperList({ stage0: { kernel: c.stage0.kernel, noiseVariance: c.stage0.noiseVariance, logMarginalLikelihood: c.stage0.logMarginalLikelihood } }),
      ...hyperList({ stage1: { kernel: c.stage1.kernel, noiseVariance: c.stage1.noiseVariance, logMarginalLikelihood: c.stage1.logMarginalLikelihood } })];
    html += `<details><summary>φ_${AXES[a.axis]}: fitted hyperparameters of the cascade</summary><table class="kv small">${hyp.map(([p, v]) => `<tr><th>${esc(p)}</th><td data-hyper="${AXES[a.axis]}:${esc(p)}" data-raw="${v}">${num(v, 6)}</td></tr>`).join('')}</table></details>`;
  }
  html += '</section>';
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
        data: [xs, rows.map((i) => err(a.cascade.heldMean, i) - sd(i)), rows.map((i) => err(a.cascade.heldMean, i) + sd(i)), rows.map((i) => err(a.cascade.heldMean, i)), rows.map((i) => err(a.lookup.heldMean, i))],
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
