// Sweeps: a record of sweeps in both directions (reference, sensor, velocity?, time?)
// calibrated by calibrateSweeps in the job worker — directions found, samples at rest or
// turning left out, the sensor → reference map fitted pooled, per direction and with the
// direction as an input, the lowest blocked-CV RMS kept — with the record's ISO 230-2
// reversal and a plot of the error against the reading with each direction's map and band.
// The Data and Fit views offer it (`offerHtml`) when a file has a velocity column.
import { state, set } from '../store.js';
import { has, jobWorker } from '../compute.js';
import { status, runJob } from '../jobs.js';
import { tables, columnUnit, notAngles } from '../datasets.js';
import { sweepColumns } from '../roles.js';
import { linePlot, color } from '../plot.js';
import { num } from '../units.js';
import { esc } from '../dom.js';

export const id = 'sweeps';
export const title = 'Sweeps';
export const needs = ['calibrateSweeps'];

const Z99 = 2.5758293035489004;
const ROLES = [
  ['reference', 'Reference position', false],
  ['sensor', 'Sensor reading', false],
  ['velocity', 'Velocity (optional: its sign is the direction)', true],
  ['time', 'Time (optional)', true],
];
const WAYS = { pooled: 'pooled (one map)', perDirection: 'per direction (one map each)', directionInput: 'direction as input (shared map + offset)' };
const MAPS = {
  quick: 'Matérn 3/2 + constant, one optimiser start (quick)',
  auto: 'kernel "auto": every candidate compared by CV (slower)',
};

// The last calibration: the dataset it ran on (and that file's text, so a reloaded file
// does not show it), its columns and options (the request without the columns), the
// worker's result; or the last error. Not saved in sessions.
let last = null;
let lastError = null;
export const lastSweeps = () => last;

// The record's columns: the ones picked in this view for this dataset, else the ones named
// for the roles (roles.js sweepColumns), else the dataset's stage's (its one input is the
// sensor, its target the reference).
export function recordColumns(ds) {
  const t = tables.get(ds.id);
  const found = sweepColumns(ds.columns, { timeColumn: t?.timeColumn ?? null, notAngle: notAngles(t) });
  const stage = state.stages.find((s) => s.dataset === ds.id && s.inputs.length === 1);
  if (stage && !(found.reference && found.sensor)) Object.assign(found, { reference: stage.target, sensor: stage.inputs[0] });
  const picked = state.sweeps?.dataset === ds.id ? state.sweeps.columns : {};
  const out = {};
  for (const [role] of ROLES) out[role] = role in picked ? picked[role] : found[role];
  return out;
}

// The Data and Fit views' offer: for a file with a velocity column, the button that opens
// this view and calibrates it.
export function offerHtml(ds) {
  if (!has('calibrateSweeps') || !tables.get(ds.id)) return '';
  const c = recordColumns(ds);
  if (!c.velocity || !c.reference || !c.sensor) return '';
  return `<div class="row" data-k="sweeps-offer"><span>${esc(ds.name)} has a velocity column, <code>${esc(c.velocity)}</code>: sweeps of <code>${esc(c.sensor)}</code> against <code>${esc(c.reference)}</code>, in both directions?</span>
    <button class="small primary" data-k="calibrate-sweeps" data-dataset="${esc(ds.id)}" data-compute>Calibrate sweeps (both directions)</button></div>`;
}
// An offer on screen starts the job worker (it instantiates the wasm), so a click on it runs
// the calibration at once.
export function bindOffers(root, app) {
  const offers = root.querySelectorAll('[data-k="calibrate-sweeps"][data-dataset]');
  offers.forEach((b) => {
    b.onclick = () => { app.calibrateSweeps(b.dataset.dataset).catch(() => {}); };
  });
  if (offers.length) jobWorker.start().catch(() => {});
}

// The maps' fit: "auto" is the core's default (kernel auto); "quick" one Matérn 3/2 map plus
// a constant, its starts from the data (the spread of reference − sensor and a tenth of the
// sensor's span), one optimiser start, scored by the same 5-fold blocked CV and calibrated
// band as auto's.
export function fitOptions(maps, reference, sensor) {
  if (maps === 'auto') return null;
  let lo = Infinity, hi = -Infinity, s = 0, ss = 0;
  for (let i = 0; i < sensor.length; i++) {
    lo = Math.min(lo, sensor[i]); hi = Math.max(hi, sensor[i]);
    const r = reference[i] - sensor[i];
    s += r; ss += r * r;
  }
  const n = sensor.length;
  const variance = Math.max(ss / n - (s / n) ** 2, 1e-12);
  const lengthscale = Math.max((hi - lo) / 10, 1e-9);
  return {
    kernel: { type: 'sum', terms: [{ type: 'matern32', variance, lengthscale }, { type: 'constant', value: variance }] },
    mean: { type: 'input', dim: 0 },
    optimize: { restarts: 0 },
    crossValidation: 5,
    band: 'calibrated',
  };
}

// The calibrateSweeps request of a dataset's record (columns in the engine's units: rad,
// rad/s, s), and its options alone (what the view shows and a replay needs beside the columns).
export function sweepsRequest(ds) {
  const t = tables.get(ds.id);
  const columns = recordColumns(ds);
  if (!columns.reference || !columns.sensor) throw new Error(`${ds.name}: pick the reference and the sensor columns (Sweeps view)`);
  const request = { reference: t.data[columns.reference], sensor: t.data[columns.sensor] };
  if (columns.velocity) request.velocity = t.data[columns.velocity];
  if (columns.time) request.time = t.data[columns.time];
  const fit = fitOptions(state.sweeps?.maps ?? 'quick', request.reference, request.sensor);
  const options = fit ? { fit } : {};
  return { request: { ...request, ...options }, options, columns };
}

// Calibrates dataset `datasetId` in the job worker (status bar, Cancel) and shows this view.
export async function run(datasetId, app) {
  const ds = state.datasets.find((d) => d.id === datasetId);
  if (!ds) throw new Error(`no dataset ${datasetId}`);
  if (state.sweeps?.dataset !== ds.id) set({ sweeps: { ...state.sweeps, dataset: ds.id, columns: {} } });
  if (state.view !== id) set({ view: id });
  let built;
  try { built = sweepsRequest(ds); } catch (e) { lastError = e.message; status(e.message, 'error'); app.rerender(); throw e; }
  try {
    const result = await runJob(`Calibrating the sweeps of ${ds.name}`, (worker) => worker.call('calibrateSweeps', { request: built.request, points: 400 }));
    last = { dataset: ds.id, text: ds.text, columns: built.columns, options: built.options, result };
    lastError = null;
  } catch (e) {
    if (!e.cancelled) lastError = e.message;
    throw e;
  } finally {
    app.rerender();
  }
  return last;
}

export function render(root, app) {
  if (!has('calibrateSweeps')) { root.innerHTML = '<section class="card"><p class="muted">Not available in this build: calibrateSweeps is not in pkg/.</p></section>'; return; }
  if (!state.datasets.length) { root.innerHTML = '<section class="card"><p>Open a data set first (Data view): a record of sweeps with reference, sensor and (best) velocity columns.</p></section>'; return; }
  const ds = state.datasets.find((d) => d.id === state.sweeps?.dataset) || state.datasets.find((d) => offerHtml(d)) || state.datasets[0];
  const t = tables.get(ds.id);
  const columns = recordColumns(ds);
  const opts = (sel, optional) => (optional || !sel ? '<option value="">—</option>' : '') + ds.columns.map((c) => `<option ${c === sel ? 'selected' : ''}>${esc(c)}</option>`).join('');
  const maps = state.sweeps?.maps ?? 'quick';
  const shown = last && last.dataset === ds.id && last.text === ds.text ? last : null;
  root.innerHTML = `
    <section class="card">
      <h2>Calibrate sweeps (both directions)</h2>
      <p class="muted small">A record of the sensor moving up and down its range against a reference: the directions are found (from the velocity's sign, else the reference's rate or steps), samples at rest or turning are left out, and the sensor → reference map is fitted one map per direction and one map with the direction as an input (one map for both directions when the record moves one way), compared by blocked cross-validation; the lower CV RMS is kept.</p>
      <div class="grid roles">
        <label>Data set <select data-k="sweeps-dataset">${state.datasets.map((d) => `<option value="${esc(d.id)}" ${d.id === ds.id ? 'selected' : ''}>${esc(d.name)}</option>`).join('')}</select></label>
        ${ROLES.map(([role, text, optional]) => `<label>${esc(text)} <select data-sweep-role="${role}">${opts(columns[role], optional)}</select></label>`).join('')}
        <label>Maps <select data-k="sweeps-maps">${Object.entries(MAPS).map(([k, v]) => `<option value="${k}" ${k === maps ? 'selected' : ''}>${esc(v)}</option>`).join('')}</select></label>
      </div>
      <div class="row"><button class="primary" data-k="sweeps-run" data-compute>Calibrate sweeps (both directions)</button>
        <span class="muted small">${ds.rows} rows; runs in the job worker, Cancel in the status bar stops it.</span></div>
      <div class="error" data-k="sweeps-error" ${lastError ? '' : 'hidden'}>${esc(lastError || '')}</div>
    </section>
    ${shown ? resultHtml(ds, t, shown) : ''}`;
  root.querySelector('[data-k="sweeps-dataset"]').onchange = (e) => set({ sweeps: { ...state.sweeps, dataset: e.target.value, columns: {} } });
  root.querySelectorAll('[data-sweep-role]').forEach((sel) => {
    sel.onchange = () => {
      const picked = { ...recordColumns(ds), [sel.dataset.sweepRole]: sel.value || null };
      set({ sweeps: { ...state.sweeps, dataset: ds.id, columns: picked } });
    };
  });
  root.querySelector('[data-k="sweeps-maps"]').onchange = (e) => set({ sweeps: { ...state.sweeps, maps: e.target.value } });
  root.querySelector('[data-k="sweeps-run"]').onclick = () => { run(ds.id, app).catch(() => {}); };
  if (shown) {
    const el = root.querySelector('[data-k="sweeps-plot"]');
    plotError(el, ds, t, shown);
    plotResidual(root.querySelector('[data-k="sweeps-residual"]'), ds, t, shown);
  }
}

// What the calibration found, tried and chose, in the reference column's units.
function resultHtml(ds, t, shown) {
  const { report, seconds } = shown.result;
  const { analysis } = report;
  const c = shown.columns;
  const u = columnUnit(ds, t, c.reference);
  const pos = (rad, digits = 4) => `${num(rad / u.factor, digits)} ${esc(u.label)}`;
  const arrow = (d) => (d > 0 ? '↑ increasing' : '↓ decreasing');
  const up = analysis.sweeps.filter((s) => s.direction > 0).length;
  const down = analysis.sweeps.length - up;
  const det = analysis.detection;
  const vu = c.velocity ? columnUnit(ds, t, c.velocity) : null;
  const basis = det.basis === 'velocity' ? `the sign of <code>${esc(c.velocity)}</code>, dead band ${num(det.deadBand / vu.factor)} ${esc(vu.label)}`
    : det.basis === 'rate' ? `the reference's rate Δr/Δt, dead band ${num(det.deadBand / u.factor)} ${esc(u.label)}/s`
    : `the reference's steps, dead band ${pos(det.deadBand)} per sample`;
  const still = analysis.standstills;
  const bi = analysis.iso230?.bidirectional;
  const best = report.scores.find((s) => s.model === report.chosen);
  const scoreRows = report.scores.map((s) => `<tr data-model="${esc(s.model)}" ${s.model === report.chosen ? 'class="chosen"' : ''}>
      <td>${s.model === report.chosen ? '▶ ' : ''}${esc(WAYS[s.model] ?? s.model)}</td>
      ${s.error ? `<td colspan="4" class="warn small" data-k="score-error">${esc(s.error)}</td>` : `<td data-k="cv-rms" data-raw="${s.cvRms}">${pos(s.cvRms)}</td>
      <td data-k="coverage" data-raw="${s.cvCoverage99}">${(100 * s.cvCoverage99).toFixed(1)} %</td>
      <td class="small">${esc(s.kernel)}</td><td>${s.seconds.toFixed(2)} s</td>`}</tr>`).join('');
  const replay = { ...shown.options, ...Object.fromEntries(Object.entries(c).filter(([, v]) => v).map(([k, v]) => [k, `${v} (${analysis.labels.length} rows, ${k === 'velocity' ? 'rad/s' : k === 'time' ? 's' : 'rad'})`])) };
  return `<section class="card" data-k="sweeps-result">
      <h2>${esc(ds.name)}: ${esc(c.sensor)} against ${esc(c.reference)} <span class="muted small">calibrated in ${seconds.toFixed(2)} s</span></h2>
      <h3>Directions found</h3>
      <table class="kv">
        <tr><th>sweeps</th><td data-k="sweeps" data-raw="${analysis.sweeps.length}">${analysis.sweeps.length}: ${up} increasing, ${down} decreasing</td></tr>
        <tr><th>samples used (in motion)</th><td data-k="used" data-raw="${report.used}">${report.used}</td></tr>
        <tr><th>left out (at rest or turning)</th><td data-k="left-out" data-raw="${report.leftOut}">${report.leftOut}</td></tr>
        <tr><th>standstills</th><td data-k="standstills" data-raw="${still.length}">${still.length}${still.length ? `: ${still.map((s) => `${s.count} samples at ${pos(s.position, 5)}`).join(', ')}` : ''}</td></tr>
        <tr><th>directions from</th><td class="small">${basis}</td></tr>
      </table>
      <table class="params" data-k="sweep-list"><thead><tr><th>sweep</th><th>direction</th><th>run</th><th>samples</th><th>reference range</th><th>duration</th></tr></thead><tbody>
        ${analysis.sweeps.map((s, i) => `<tr><td>${i + 1}</td><td>${arrow(s.direction)}</td><td>${s.run}</td><td>${s.samples}</td><td>${pos(s.min, 5)} … ${pos(s.max, 5)}</td><td>${s.duration === null ? '—' : `${num(s.duration)} s`}</td></tr>`).join('')}</tbody></table>
      ${analysis.warnings.map((w) => `<div class="muted small">${esc(w)}</div>`).join('')}
      <h3>Three ways of treating the direction, by blocked cross-validation</h3>
      <table class="params" data-k="scores"><thead><tr><th>way</th><th>CV RMS</th><th>CV 99 % band holds</th><th>kernel</th><th>time</th></tr></thead><tbody>${scoreRows}</tbody></table>
      <p class="small" data-k="chosen" data-raw="${esc(report.chosen)}">Chosen: <b>${esc(WAYS[report.chosen] ?? report.chosen)}</b>, CV RMS ${best ? pos(best.cvRms) : '—'}.</p>
      <p class="muted small" data-k="reason">${esc(report.reason)} <span class="muted">(the core's sentence: numbers in rad)</span></p>
      <h3>ISO 230-2 reversal (error e = sensor − reference)</h3>
      ${bi ? `<table class="kv">
        <tr><th>mean reversal B̄</th><td data-k="mean-reversal" data-raw="${bi.meanReversal}">${pos(bi.meanReversal)}</td></tr>
        <tr><th>axis reversal B = max |B<sub>i</sub>|</th><td data-k="axis-reversal" data-raw="${bi.axisReversal}">${pos(bi.axisReversal)}</td></tr>
        <tr><th>targets</th><td>${analysis.iso230.targets.length} positions, ${pos(analysis.iso230.targets[0], 5)} … ${pos(analysis.iso230.targets.at(-1), 5)}</td></tr>
      </table>` : '<p class="muted small" data-k="no-reversal">No reversal: the record needs a sweep in each direction over a common range.</p>'}
      <div data-k="sweeps-plot"></div>
      <div data-k="sweeps-residual"></div>
      <details><summary>Request (replay with calibrateSweeps in Node)</summary><pre data-k="sweeps-request">${esc(JSON.stringify(replay, null, 1))}</pre></details>
    </section>`;
}

// Rows of one plot: every series' points at their own x, others null, sorted by x (uPlot
// needs one ascending x; the lines span the gaps).
function merged(nSeries, parts) {
  const rows = [];
  for (const { k, xs, ys } of parts) for (let i = 0; i < xs.length; i++) rows.push([xs[i], k, ys[i]]);
  rows.sort((a, b) => a[0] - b[0]);
  const data = [rows.map((r) => r[0]), ...Array.from({ length: nSeries }, () => new Array(rows.length).fill(null))];
  rows.forEach((r, i) => { data[1 + r[1]][i] = r[2]; });
  return data;
}

const BAND = ['rgba(31,95,168,0.22)', 'rgba(194,70,27,0.22)'];
const NAMES = { 1: 'increasing', '-1': 'decreasing' };

// The error reference − sensor against the sensor reading, per direction: the samples used,
// each direction's calibrated map (its mean − reading) and 99 % band.
function plotError(el, ds, t, shown) {
  const { report, maps } = shown.result;
  const c = shown.columns;
  const u = columnUnit(ds, t, c.reference);
  const ref = t.data[c.reference], sen = t.data[c.sensor];
  const labels = report.analysis.labels;
  const parts = [];
  const series = [];
  const bands = [];
  maps.forEach((m, j) => {
    const pts = { xs: [], ys: [] };
    for (let i = 0; i < labels.length; i++) if (labels[i] === m.direction) { pts.xs.push(sen[i] / u.factor); pts.ys.push((ref[i] - sen[i]) / u.factor); }
    const k0 = series.length;
    const xs = Array.from(m.x, (x) => x / u.factor);
    const mean = Array.from(m.x, (x, i) => (m.mean[i] - x) / u.factor);
    const half = Array.from(m.variance, (v) => (Z99 * Math.sqrt(Math.max(0, v))) / u.factor);
    parts.push({ k: k0, ...pts }, { k: k0 + 1, xs, ys: mean.map((v, i) => v - half[i]) }, { k: k0 + 2, xs, ys: mean.map((v, i) => v + half[i]) }, { k: k0 + 3, xs, ys: mean });
    series.push(
      { label: `${NAMES[m.direction]}: samples`, stroke: color(j), points: true, size: 3 },
      { label: `${NAMES[m.direction]}: 99 % lower`, stroke: BAND[j], width: 1 },
      { label: `${NAMES[m.direction]}: 99 % upper`, stroke: BAND[j], width: 1 },
      { label: `${NAMES[m.direction]}: calibrated map`, stroke: color(j), width: 2 },
    );
    bands.push({ series: [k0 + 3, k0 + 2], fill: BAND[j] }); // uPlot's indices (0 is x): upper, lower
  });
  linePlot(el, {
    id: `sweeps-${ds.id}`, height: 320,
    title: `${ds.name}: error ${c.reference} − ${c.sensor} against ${c.sensor}, both directions, with each direction's calibrated map (${report.chosen}) and 99 % band`,
    xLabel: `${c.sensor} (${u.label})`, yLabel: `reference − sensor (${u.label})`,
    series, bands,
    data: merged(series.length, parts),
  });
  el.dataset.directions = maps.filter((m) => m.x.length).length;
}

// What is left after the calibration: reference − calibrated map at each sample used, and the
// map's 99 % band about zero there, per direction (the band is too narrow to see beside the
// error). At the samples, not on the grid: between samples a short-lengthscale band widens,
// and a grid coarser than the samples would draw that as a beat.
function plotResidual(el, ds, t, shown) {
  const { report, maps, fitted, fittedVariance } = shown.result;
  const c = shown.columns;
  const u = columnUnit(ds, t, c.reference);
  const ref = t.data[c.reference], sen = t.data[c.sensor];
  const labels = report.analysis.labels;
  const parts = [];
  const series = [];
  maps.forEach((m, j) => {
    const pts = { xs: [], ys: [] }, half = [];
    for (let i = 0; i < labels.length; i++) {
      if (labels[i] !== m.direction) continue;
      pts.xs.push(sen[i] / u.factor);
      pts.ys.push((ref[i] - fitted[i]) / u.factor);
      half.push((Z99 * Math.sqrt(Math.max(0, fittedVariance[i]))) / u.factor);
    }
    const k0 = series.length;
    parts.push({ k: k0, ...pts }, { k: k0 + 1, xs: pts.xs, ys: half.map((h) => -h) }, { k: k0 + 2, xs: pts.xs, ys: half });
    series.push(
      { label: `${NAMES[m.direction]}: residual`, stroke: color(j), points: true, size: 3 },
      { label: `${NAMES[m.direction]}: 99 % band −`, stroke: color(j), width: 1, dash: j ? [5, 3] : undefined },
      { label: `${NAMES[m.direction]}: 99 % band +`, stroke: color(j), width: 1, dash: j ? [5, 3] : undefined },
    );
  });
  linePlot(el, {
    id: `sweeps-residual-${ds.id}`, height: 240,
    title: `${ds.name}: after calibration, ${c.reference} − calibrated map at the samples used, with each direction's 99 % band there`,
    xLabel: `${c.sensor} (${u.label})`, yLabel: `reference − map (${u.label})`,
    series, data: merged(series.length, parts),
  });
}
