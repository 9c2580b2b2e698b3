// Export: the calibration report (one self-contained HTML file, report.js), model JSON (and
// loading one back), correction table CSV with σ on a chosen grid, a correction for firmware
// of a fitted stage or cascade (exportCorrection: trigonometric polynomial or lookup table as
// JSON, CSV or a C header), PNG of every plot drawn, and the whole session as one JSON file
// that re-opens identically.
import { state, set } from '../store.js';
import { quickWorker } from '../compute.js';
import { status } from '../jobs.js';
import { stageLabel, tables } from '../datasets.js';
import { stageInputs, modelRef, fitRequest, cascadeQuery } from '../requests.js';
import { plots, download, downloadCanvas } from '../plot.js';
import { sessionJSON, openSession } from '../session.js';
import { grid2 } from './calibration.js';
import { esc } from '../dom.js';
import { buildReport } from '../report.js';

export const id = 'export';
export const title = 'Export';

export function render(root, app) {
  const fitted = state.stages.filter((s) => state.fits[s.id]);
  const sources = correctionSources();
  root.innerHTML = `
    <section class="card" id="report-card"><h2>Calibration report</h2>
      ${sources.length ? `<div class="row"><label>Title <input id="rp-title" type="text" size="32" value="Calibration report"></label>
      <button id="rp-go" class="primary">Report…</button><span class="small" id="rp-result" role="status"></span></div>
      <div class="muted small">One HTML file to hand over or print to PDF (no scripts, no network): the loaded files with their SHA-256, per cascade (the Fit view's chosen propagation per axis and the CPA view's) or else per fitted stage: engine, kernel, fitted hyperparameters (at-bound flagged), residuals, η̂ = f̂ − reading with its 99 % band, cross-validation, the uncertainty PSD and the firmware correction's worst-case deviation; the CPA view's held-out checks and the Spectra view's last error budget with its verdict.</div>` : '<p class="muted">No fitted stage or cascade yet.</p>'}
    </section>
    <section class="card"><h2>Session</h2>
      <div class="row"><button id="save-session" class="primary">Save session JSON</button>
      <label class="button">Open session…<input type="file" id="open-session" accept=".json,application/json" hidden></label></div>
      <div class="muted small">Holds the CSV texts, units, roles, models, options and fitted model files; opening it restores this exact state.</div>
      <div class="error" id="session-error" hidden></div>
    </section>
    <section class="card"><h2>Models</h2>
      ${fitted.length ? `<table class="kv">${fitted.map((s) => `<tr><th>${esc(stageLabel(s))}</th><td>
        <button class="small" data-model="${s.id}">Model JSON</button>
        <label class="button small">Load model…<input type="file" data-load="${s.id}" accept=".json" hidden></label></td></tr>`).join('')}</table>` : '<p class="muted">No fitted stage yet.</p>'}
    </section>
    <section class="card"><h2>Cascade and lookup model files</h2>${cascadeFilesHtml()}
      <div class="muted small">A model file is JSON.stringify(model); Cascade.fromJSON(text) (LookupCascade.fromJSON or CpaLookup.fromJSON for a lookup table, OpsInverse.fromJSON for the inverse kinematics) reopens it (here or in Node) with the same predictions. Opening one here predicts at the fit's points and compares.</div>
    </section>
    <section class="card"><h2>Correction table</h2>
      ${fitted.length ? `<div class="row"><label>Stage <select id="ct-stage">${fitted.map((s) => `<option value="${s.id}">${esc(stageLabel(s))}</option>`).join('')}</select></label>
      <label>points per axis <input id="ct-n" type="number" min="2" max="2000" value="100"></label>
      <button id="ct-go">Correction CSV</button></div>
      <div class="muted small">Columns: inputs (rad), predicted reference f̂ (rad), correction η̂ = f̂ − x (rad), σ of f̂ (rad), on an even grid spanning the training inputs.</div>` : '<p class="muted">No fitted stage yet.</p>'}
    </section>
    <section class="card"><h2>Correction for firmware</h2>
      ${sources.length ? `<div class="row"><label>Model <select id="fw-stage">${sources.map((o) => `<option value="${esc(o.value)}">${esc(o.label)}</option>`).join('')}</select></label>
      <label>Kind <select id="fw-kind"><option value="auto">auto</option><option value="trig">trigonometric polynomial</option><option value="table">lookup table</option></select></label>
      <label>Resolution <select id="fw-res"><option value="points">points per axis</option><option value="maxDeviation">max deviation</option></select></label>
      <input id="fw-value" type="text" size="8" placeholder="default" aria-label="points or max deviation">
      <label>Interpolation <select id="fw-interp"><option value="">default</option><option value="linear">linear (1-D)</option><option value="cubic">cubic (1-D)</option><option value="bilinear">bilinear (2-D)</option></select></label></div>
      <div class="row"><label>Format <select id="fw-format"><option value="json">JSON</option><option value="csv">CSV</option><option value="c">C header</option></select></label>
      <label>C prefix <input id="fw-prefix" type="text" size="10" value="cascal"></label>
      <button id="fw-go">Export correction</button></div>
      <div class="small" id="fw-result" role="status"></div>
      <div class="muted small">The calibrated reading as firmware can evaluate it: a trigonometric polynomial (periodic kernels; the model's mean to 1e-12 of its range) or a table of f̂ − m interpolated between nodes; the worst-case deviation from the model's mean is measured on a grid 10× denser than the table. Band: the largest 99 % half-width 2.576 σ over the domain. A cascade's correction is its final stage's mean at the last sensor's raw reading (thesis eq. 2.35), with the cascade's band.</div>` : '<p class="muted">No fitted stage or cascade yet.</p>'}
    </section>
    <section class="card"><h2>Plots</h2>
      ${plots().size ? [...plots()].map(([pid, p]) => `<button class="small" data-png="${esc(pid)}">${esc(p.title)}</button>`).join(' ') : '<p class="muted">Plots appear here once drawn (Calibration, Spectra, … views).</p>'}
    </section>`;
  const q = (s) => root.querySelector(s);
  warmCascades();
  q('#save-session').onclick = () => download(new Blob([sessionJSON()], { type: 'application/json' }), 'cascal-session.json');
  q('#open-session').onchange = async (e) => {
    const f = e.target.files[0];
    if (!f) return;
    try { await openSession(await f.text(), f.name); status(`${f.name}: session restored`, 'ok'); app.rerender(); } catch (err) {
      q('#session-error').hidden = false; q('#session-error').textContent = err.message; status(err.message, 'error');
    }
  };
  root.querySelectorAll('[data-model]').forEach((b) => {
    b.onclick = () => download(new Blob([JSON.stringify(state.fits[b.dataset.model].json)], { type: 'application/json' }), `cascal-model-${state.stages.findIndex((s) => s.id === b.dataset.model)}.json`);
  });
  root.querySelectorAll('[data-load]').forEach((inp) => {
    inp.onchange = async () => {
      const f = inp.files[0];
      if (!f) return;
      try { await loadModelInto(inp.dataset.load, await f.text(), f.name); status(`${f.name}: model loaded`, 'ok'); app.rerender(); } catch (err) { status(`${f.name}: ${err.message}`, 'error'); }
    };
  });
  root.querySelectorAll('[data-cfile]').forEach((b) => {
    b.onclick = () => {
      const e = modelFiles().find((x) => x.id === b.dataset.cfile);
      download(new Blob([e.file], { type: 'application/json' }), e.name);
    };
  });
  root.querySelectorAll('[data-copen]').forEach((inp) => {
    inp.onchange = async () => {
      const f = inp.files[0];
      if (!f) return;
      try { const r = await reopenModelFile(inp.dataset.copen, await f.text(), f.name); status(`${f.name}: reopened, ${r.identical ? 'identical predictions' : `predictions differ by up to ${r.maxMean}`}`, r.identical ? 'ok' : 'error'); } catch (err) { status(`${f.name}: ${err.message}`, 'error'); }
      app.rerender();
    };
  });
  root.querySelectorAll('[data-png]').forEach((b) => { b.onclick = () => downloadCanvas(plots().get(b.dataset.png).toCanvas(), `${b.dataset.png}.png`); });
  if (sources.length) q('#rp-go').onclick = async () => {
    const out = q('#rp-result');
    out.className = 'small muted'; out.textContent = 'building the report…';
    try {
      const stages = correctionSources().filter((o) => o.value.startsWith('stage:'));
      const cascades = modelFiles().filter((e) => e.kind === 'cascade').map((e) => ({ id: e.id, label: e.label, ref: () => cascadeRef(e) }));
      const r = await buildReport({ cascades, stages, title: q('#rp-title').value.trim() });
      const blob = new Blob([r.html], { type: 'text/html' });
      download(blob, 'cascal-report.html');
      out.className = 'small ok';
      out.innerHTML = `${r.report.subjects.length} section(s), ${(r.html.length / 1024).toFixed(0)} KB in ${r.seconds.toFixed(2)} s: saved cascal-report.html · <a href="${URL.createObjectURL(blob)}" target="_blank" rel="noopener" id="rp-open">open it</a>`;
      out.dataset.seconds = String(r.seconds);
      out.dataset.bytes = String(r.html.length);
    } catch (err) { out.className = 'small error'; out.textContent = err.message; status(err.message, 'error'); }
  };
  if (sources.length) q('#fw-go').onclick = async () => {
    const source = correctionSources().find((o) => o.value === q('#fw-stage').value);
    const out = q('#fw-result');
    try {
      if (!source) throw new Error('model: no longer fitted');
      const { options, format, prefix } = firmwareOptions(q('#fw-kind').value, q('#fw-res').value, q('#fw-value').value, q('#fw-interp').value, q('#fw-format').value, q('#fw-prefix').value);
      const r = await quickWorker.call('exportCorrection', { ref: source.ref(), options: { ...options, prefix } });
      const types = { json: ['application/json', 'json'], csv: ['text/csv', 'csv'], c: ['text/x-c', 'h'] };
      download(new Blob([r[format]], { type: types[format][0] }), `${prefix}-correction.${types[format][1]}`);
      out.className = 'small ok';
      out.textContent = correctionSummary(r.correction);
    } catch (err) { out.className = 'small error'; out.textContent = err.message; status(err.message, 'error'); }
  };
  if (fitted.length) q('#ct-go').onclick = async () => {
    const stage = state.stages.find((s) => s.id === q('#ct-stage').value);
    const n = Math.round(Number(q('#ct-n').value));
    if (!(n >= 2 && n <= 2000)) { status('points per axis: expected a whole number in [2, 2000]', 'error'); return; }
    try { download(new Blob([await correctionCsv(stage, n)], { type: 'text/csv' }), 'cascal-correction.csv'); } catch (err) { status(err.message, 'error'); }
  };
}

// What exportCorrection can take: every fitted stage model and every fitted cascade (the Fit
// view's, per axis and propagation mode, and the CPA view's, per axis), by form value.
// A cascade goes to the worker as its file; the key names that file's owner object, so a
// refit (a new object) is never served from the worker's cache of an older one.
const cascadeKeys = new WeakMap();
let nextCascadeKey = 1;
function cascadeRef(e) {
  if (!cascadeKeys.has(e.owner)) cascadeKeys.set(e.owner, `export-cascade-${nextCascadeKey++}`);
  return { key: cascadeKeys.get(e.owner), json: e.file, kind: 'cascade' };
}
// The cascades were fitted in other workers: reopen each once in the page's worker in the
// background when the view opens (a call queued behind it, e.g. Report…, waits for it).
const warmed = new WeakSet();
function warmCascades() {
  for (const e of modelFiles()) {
    if (e.kind !== 'cascade' || warmed.has(e.owner)) continue;
    warmed.add(e.owner);
    quickWorker.call('warm', { ref: cascadeRef(e) }).catch(() => warmed.delete(e.owner));
  }
}
export function correctionSources() {
  const stages = state.stages.filter((s) => state.fits[s.id]).map((s) => ({ value: `stage:${s.id}`, label: stageLabel(s), ref: () => modelRef(state.fits[s.id]) }));
  const cascades = modelFiles().filter((e) => e.kind === 'cascade').map((e) => ({ value: `file:${e.id}`, label: e.label, ref: () => cascadeRef(e) }));
  return [...stages, ...cascades];
}

// The exportCorrection options of the firmware form; the message names the field at fault.
export function firmwareOptions(kind, res, value, interpolation, format, prefix) {
  const options = { kind };
  const v = String(value).trim();
  if (v !== '') {
    const x = Number(v);
    if (res === 'points') {
      if (!(Number.isInteger(x) && x >= 2)) throw new Error('points per axis: expected a whole number ≥ 2');
      options.points = x;
    } else {
      if (!(Number.isFinite(x) && x > 0)) throw new Error('max deviation: expected a number > 0 (output units)');
      options.maxDeviation = x;
    }
  }
  if (interpolation) options.interpolation = interpolation;
  if (!['json', 'csv', 'c'].includes(format)) throw new Error('format: expected JSON, CSV or C header');
  const p = String(prefix).trim() || 'cascal';
  if (!/^[A-Za-z_][A-Za-z0-9_]*$/.test(p)) throw new Error('C prefix: expected a C identifier (letters, digits, _)');
  return { options, format, prefix: p };
}

// One line: kind, size, worst-case deviation (measured), band max.
export function correctionSummary(c) {
  const size = c.kind === 'trig' ? `${c.terms.frequencies.length} terms` : `${c.table.nodes.join(' × ')} points, ${c.interpolation}`;
  const d = c.maxDeviation;
  return `${c.kind === 'trig' ? 'trigonometric polynomial' : 'lookup table'}, ${size}: worst-case deviation from the model ${d.bound.toExponential(3)} (measured ${d.measured.toExponential(3)} on ${d.checkPoints} points${d.stated ? `, asked ≤ ${d.stated.toExponential(2)}` : ''}); 99 % band max ${c.band99Max.toExponential(3)}`;
}

export async function correctionCsv(stage, n) {
  const fit = state.fits[stage.id];
  const { cols, dims } = stageInputs(stage);
  let xq, rows;
  if (dims === 1) {
    let lo = Infinity, hi = -Infinity;
    for (const v of cols[0]) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
    xq = Float64Array.from({ length: n }, (_, i) => lo + ((hi - lo) * i) / (n - 1));
    rows = (i) => [xq[i]];
  } else {
    if (n * n > 250000) throw new Error('correction table: at most 500 points per axis for two inputs');
    xq = grid2(cols, n).xq;
    rows = (i) => [xq.data[2 * i], xq.data[2 * i + 1]];
  }
  const p = await quickWorker.call('predict', { ref: modelRef(fit), xq });
  const md = stage.meanDim;
  const lines = [[...stage.inputs, `${stage.target}_hat`, 'correction', 'sigma'].join(',')];
  for (let i = 0; i < p.mean.length; i++) {
    const x = rows(i);
    lines.push([...x, p.mean[i], p.mean[i] - (md === null ? 0 : x[md]), Math.sqrt(Math.max(0, p.variance[i]))].map((v) => String(v)).join(','));
  }
  return lines.join('\n') + '\n';
}

// A model file replaces a stage's fit; residuals are recomputed at the stage's training data.
async function loadModelInto(stageId, text, name) {
  const stage = state.stages.find((s) => s.id === stageId);
  const key = `file-${name}-${Date.now()}`;
  const json = JSON.parse(text);
  const info = await quickWorker.call('load', { ref: { key, json, kind: 'gp' } });
  const req = fitRequest(stage);
  const p = await quickWorker.call('predict', { ref: { key, json, kind: 'gp' }, xq: req.x });
  const residual = Array.from(req.y, (v, i) => v - p.mean[i]);
  const residualRms = Math.sqrt(residual.reduce((a, r) => a + r * r, 0) / residual.length);
  set({ fits: { ...state.fits, [stageId]: { key, json, ...info, residual, residualRms, seconds: 0, n: req.y.length } } });
}

// Every fitted cascade's file (per axis; the Fit view's comparison and the CPA view's
// study) and the lookup tables', with what reopening one must reproduce: its predictions at
// the fit's points (the comparison query or the training inputs, and the sweeps).
const reopened = new Map(); // entry id -> {name, maxMean, maxVariance, identical, points}
export const reopenedFiles = () => reopened;
const interleave = (a, b) => { const d = new Float64Array(2 * a.length); for (let i = 0; i < a.length; i++) { d[2 * i] = a[i]; d[2 * i + 1] = b[i]; } return { data: d, dims: 2 }; };
const sweepPoints = (s) => {
  // the same arithmetic as app.sweepQueries, so the points are the fit's
  const n = s.xs.length, data = new Float64Array(2 * n);
  for (let i = 0; i < n; i++) { data[2 * i + s.along] = s.xs[i]; data[2 * i + 1 - s.along] = s.fixed; }
  return { data, dims: 2 };
};
export function modelFiles() {
  const out = [];
  const c = state.cascade;
  if (c && c.axes) c.axes.forEach((ax, a) => ax.methods.forEach((m, k) => {
    if (!m.file) return;
    const lookup = m.propagation === 'lookup';
    out.push({ id: `fit-${a}-${k}`, owner: m, label: `Fit view: ${ax.name ? `axis ${ax.name} (${ax.column}), ` : ''}${m.name}`, kind: lookup ? (m.lookupKind || 'lookup') : 'cascade', file: m.file,
      name: `cascal-${lookup ? 'lookup' : 'cascade'}${ax.name ? `-${ax.name}` : ''}.json`,
      xq: () => cascadeQuery().xq, mean: m.mean, variance: lookup ? null : m.variance,
      sweeps: (ax.sweeps || []).map((sw) => ({ xq: sweepPoints(sw), mean: sw.methods[k].mean, variance: lookup ? null : sw.methods[k].variance })) });
  }));
  const r = state.cpaResult;
  if (r && r.axes && r.axes.length === 2 && r.axes[0].cascade.file) {
    const xq = () => interleave(r.axes[0].trainCpa, r.axes[1].trainCpa);
    r.axes.forEach((a) => {
      const ax = ['z', 'x'][a.axis];
      out.push({ id: `cpa-${ax}-cascade`, owner: a.cascade, label: `CPA view: axis ${ax}, GP cascade (${a.cascade.propagation})`, kind: 'cascade', file: a.cascade.file, name: `cascal-cpa-cascade-${ax}.json`,
        xq, mean: a.cascade.trainMean, variance: a.cascade.trainVariance,
        sweeps: (r.sweeps || []).map((sw, k) => ({ xq: sweepPoints(sw), mean: a.cascade.sweeps[k].mean, variance: a.cascade.sweeps[k].variance })) });
      if (a.lookup && a.lookup.file) out.push({ id: `cpa-${ax}-lookup`, label: `CPA view: axis ${ax}, lookup table`, kind: 'lookup', file: a.lookup.file, name: `cascal-cpa-lookup-${ax}.json`, xq, mean: a.lookup.trainMean, variance: null, sweeps: [] });
    });
  }
  return out;
}

function cascadeFilesHtml() {
  const rows = modelFiles();
  if (!rows.length) return '<p class="muted">No cascade fitted yet (Fit view: Fit cascade and baselines, or the CPA view).</p>';
  return `<table class="kv">${rows.map((e) => {
    const r = reopened.get(e.id);
    return `<tr data-model-file="${esc(e.id)}"><th>${esc(e.label)}</th><td>
      <button class="small" data-cfile="${esc(e.id)}">Save ${esc(e.name)}</button>
      <label class="button small">Open…<input type="file" data-copen="${esc(e.id)}" accept=".json,application/json" hidden></label>
      <span class="small ${r ? (r.identical ? 'ok' : 'error') : 'muted'}" data-k="reopened" data-identical="${r ? r.identical : ''}" data-max-mean="${r ? r.maxMean : ''}" data-max-variance="${r ? r.maxVariance : ''}">${r ? `${esc(r.name)}: ${r.identical ? 'identical predictions' : `max |Δ mean| ${r.maxMean}, max |Δ variance| ${r.maxVariance}`} at ${r.points} points` : `${(e.file.length / 1024).toFixed(0)} KB`}</span></td></tr>`;
  }).join('')}</table>`;
}

const maxAbsDiff = (a, b) => {
  if (!a || !b) return a == b ? 0 : Infinity; // eslint-disable-line eqeqeq
  if (a.length !== b.length) return Infinity;
  let d = 0;
  for (let i = 0; i < a.length; i++) d = Math.max(d, Math.abs(a[i] - b[i]));
  return d;
};

// Opens a model file with its class's fromJSON in the engine's worker and predicts where the
// fit predicted: a file that reopens to the same model gives identical numbers.
export async function reopenModelFile(id, text, name) {
  const e = modelFiles().find((x) => x.id === id);
  if (!e) throw new Error(`no fitted model ${id}`);
  const r = await quickWorker.call('openModel', { key: `open-${id}-${Date.now()}`, kind: e.kind, text, xq: e.xq(), sweeps: e.sweeps.map((s) => s.xq) });
  let maxMean = maxAbsDiff(r.at.mean, e.mean), maxVariance = e.variance ? maxAbsDiff(r.at.variance, e.variance) : 0;
  e.sweeps.forEach((s, i) => {
    maxMean = Math.max(maxMean, maxAbsDiff(r.sweeps[i].mean, s.mean));
    if (s.variance) maxVariance = Math.max(maxVariance, maxAbsDiff(r.sweeps[i].variance, s.variance));
  });
  const out = { name, maxMean, maxVariance, identical: maxMean === 0 && maxVariance === 0, points: r.at.mean.length + e.sweeps.reduce((n, s) => n + s.mean.length, 0) };
  reopened.set(id, out);
  return out;
}
