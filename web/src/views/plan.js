// Measurement planning (thesis ch. 6, "efficient exploration based on spectral information"):
// where to measure next on a fitted stage so that its posterior uncertainty, or the power of
// its uncertainty PSD in a band (the budget's calibration source, Procedure 2 step 5), falls
// fastest. Runs planCalibration for greedy, equidistant and random (several seeds) in the
// job worker, plots the metric against the number of added points, shows the recommended
// points over the existing data and exports the measurement plan as CSV.
import { state, set } from '../store.js';
import { has, quickWorker } from '../compute.js';
import { runJob, syncBusy, status } from '../jobs.js';
import { stageLabel, tables } from '../datasets.js';
import { stageInputs, modelRef } from '../requests.js';
import { linePlot, color, download } from '../plot.js';
import { num, toUnit, label } from '../units.js';
import { esc } from '../dom.js';

export const id = 'plan';
export const title = 'Plan';
export const needs = ['planCalibration'];

const DEFAULTS = { stage: null, metric: 'rmsStd', band: '', target: '', maxPoints: 20, candidates: 400, span: 'data', seeds: 5, axis: 0, fixed: null, pathPoints: 256 };
const Z99 = 2.5758293035489004;
export let lastPlan = null; // the last plans on screen (tests and the CSV export read it)

const settings = () => ({ ...DEFAULTS, ...(state.plan || {}) });

// The first `period` in a kernel spec (a periodic factor), for a candidate grid over one period.
function periodOf(kernel) {
  if (!kernel || typeof kernel !== 'object') return null;
  if (Number.isFinite(kernel.period)) return kernel.period;
  for (const v of Object.values(kernel)) {
    const p = Array.isArray(v) ? v.map(periodOf).find((x) => x) : (typeof v === 'object' ? periodOf(v) : null);
    if (p) return p;
  }
  return null;
}

const span = (c) => { let lo = Infinity, hi = -Infinity; for (const v of c) { lo = Math.min(lo, v); hi = Math.max(hi, v); } return [lo, hi]; };
const linspace = (lo, hi, n) => Float64Array.from({ length: n }, (_, i) => (n === 1 ? (lo + hi) / 2 : lo + ((hi - lo) * i) / (n - 1)));

// The candidate inputs: an even grid over the stage's input span (or one kernel period from
// the lowest input), `n` points in 1-D, n × n in 2-D (n = ⌈√size⌉).
export function candidateGrid(stage, opts, fit) {
  const { cols, dims } = stageInputs(stage);
  const period = opts.span === 'period' ? periodOf(fit.kernel) : null;
  const ranges = cols.map((c) => { const [lo, hi] = span(c); return period ? [lo, lo + period * (1 - 1 / opts.candidates)] : [lo, hi]; });
  if (dims === 1) return { dims, ranges, points: linspace(...ranges[0], opts.candidates) };
  const n = Math.max(2, Math.ceil(Math.sqrt(opts.candidates)));
  const axes = ranges.map(([lo, hi]) => linspace(lo, hi, n));
  const data = new Float64Array(n * n * 2);
  let k = 0;
  for (const a of axes[0]) for (const b of axes[1]) { data[k++] = a; data[k++] = b; }
  return { dims, ranges, points: { data, dims: 2 } };
}

// The evaluation grid of a spectral metric on a 2-D stage: a sweep along `axis` at the fixed
// other coordinate, as the Spectra view's path (spacing dx along it).
function sweepPath(ranges, axis, fixed, m = 256) {
  const [lo, hi] = ranges[axis];
  const xs = linspace(lo, hi, m);
  const data = new Float64Array(2 * m);
  for (let i = 0; i < m; i++) { data[2 * i + axis] = xs[i]; data[2 * i + 1 - axis] = fixed; }
  return { grid: { data, dims: 2 }, dx: (hi - lo) / (m - 1) };
}

function parseBand(text) {
  if (!String(text).trim()) return null;
  const b = String(text).split(/[,;\s]+/).filter(Boolean).map(Number);
  if (b.length !== 2 || !b.every(Number.isFinite)) throw new Error(`band: expected "f1, f2" in cycles/rad (got "${text}")`);
  return b;
}

// The planCalibration requests of one run: greedy, equidistant, and random for seeds 1..S.
export function planRequests(stage, opts, fit) {
  const cand = candidateGrid(stage, opts, fit);
  const metric = { type: opts.metric };
  const spectral = opts.metric === 'totalPower' || opts.metric === 'bandPower';
  if (opts.metric === 'bandPower') {
    const band = parseBand(opts.band);
    if (!band) throw new Error('band: bandPower needs a band "f1, f2" (cycles/rad)');
    metric.band = band;
  }
  if (spectral) metric.includeNoise = false; // the calibration uncertainty alone, as the budget's source
  if (spectral && cand.dims === 2) {
    const fixed = Number.isFinite(opts.fixed) ? opts.fixed : (cand.ranges[1 - opts.axis][0] + cand.ranges[1 - opts.axis][1]) / 2;
    const { grid, dx } = sweepPath(cand.ranges, opts.axis, fixed, opts.pathPoints);
    Object.assign(metric, { grid, dx });
  }
  const target = String(opts.target).trim() === '' ? undefined : Number(opts.target);
  if (target !== undefined && !(target >= 0)) throw new Error(`target: expected a metric value >= 0 (got "${opts.target}")`);
  const base = { candidates: cand.points, metric, maxPoints: Math.round(opts.maxPoints), ...(target !== undefined ? { target } : {}) };
  const seeds = Array.from({ length: Math.max(1, Math.round(opts.seeds)) }, (_, i) => i + 1);
  return { cand, requests: [{ ...base, strategy: 'greedy' }, { ...base, strategy: 'equidistant' }, ...seeds.map((seed) => ({ ...base, strategy: 'random', seed }))] };
}

export function render(root) {
  if (!has(...needs)) { root.innerHTML = '<section class="card"><h2>Plan measurements</h2><p class="muted">Not available in this build: <code>planCalibration</code> is not in pkg/cascal.js.</p></section>'; return; }
  const fitted = state.stages.filter((s) => state.fits[s.id] && s.inputs.length <= 2);
  if (!fitted.length) { root.innerHTML = '<section class="card"><h2>Plan measurements</h2><p>Fit a stage with one or two input angles first (Fit view).</p></section>'; return; }
  const opts = settings();
  const stage = fitted.find((s) => s.id === opts.stage) || fitted[0];
  const fit = state.fits[stage.id];
  const nd = stage.inputs.length;
  const period = periodOf(fit.kernel);
  const metrics = [['rmsStd', 'RMS posterior std'], ['maxStd', 'max posterior std'], ['totalPower', 'total uncertainty power'], ['bandPower', 'uncertainty power in a band']];
  root.innerHTML = `<section class="card"><h2>Plan measurements</h2>
      <p class="muted small">Where to measure next: each strategy adds candidates one at a time and reports the metric after each; hyperparameters stay fixed at the fitted ones (refit after measuring, then plan again).</p>
      <div class="row">
        <label>stage <select id="pl-stage">${fitted.map((s) => `<option value="${s.id}" ${s.id === stage.id ? 'selected' : ''}>${esc(stageLabel(s))}</option>`).join('')}</select></label>
        <label>metric <select id="pl-metric">${metrics.map(([v, l]) => `<option value="${v}" ${v === opts.metric ? 'selected' : ''}>${l}</option>`).join('')}</select></label>
        <label ${opts.metric === 'bandPower' ? '' : 'hidden'}>band (cycles/rad) <input id="pl-band" size="22" placeholder="f1, f2" value="${esc(opts.band)}"></label>
        <label>target <input id="pl-target" size="9" placeholder="none" value="${esc(opts.target)}"></label>
        <label>max points <input id="pl-max" type="number" min="1" max="500" value="${opts.maxPoints}"></label>
      </div>
      <div class="row">
        <label>candidates <input id="pl-cand" type="number" min="4" max="20000" value="${opts.candidates}"></label>
        <label>over <select id="pl-span"><option value="data" ${opts.span === 'data' ? 'selected' : ''}>the input span</option>${period ? `<option value="period" ${opts.span === 'period' ? 'selected' : ''}>one period (${num(period)} rad)</option>` : ''}</select></label>
        <label>random seeds <input id="pl-seeds" type="number" min="1" max="50" value="${opts.seeds}"></label>
        ${nd === 2 ? `<label>spectral path along <select id="pl-axis">${stage.inputs.map((c, i) => `<option value="${i}" ${i === opts.axis ? 'selected' : ''}>${esc(c)}</option>`).join('')}</select></label>
        <label>at fixed ${esc(stage.inputs[1 - opts.axis])} (rad) <input id="pl-fixed" size="9" placeholder="middle" value="${Number.isFinite(opts.fixed) ? opts.fixed : ''}"></label>` : ''}
        <button id="pl-go" class="primary" data-compute>Plan</button>
      </div>
      <div class="muted small" id="pl-note">${nd === 2 ? `${Math.ceil(Math.sqrt(opts.candidates)) ** 2} candidate orientations (n × n). ` : ''}Press Plan.</div>
      <div class="row small" id="pl-export" hidden>Export: <button class="small" id="pl-csv">measurement plan CSV (greedy)</button></div></section>
    <section class="card two"><div id="pl-curves"></div><div id="pl-points"></div></section>`;
  const q = (s) => root.querySelector(s);
  const read = () => ({
    ...opts, stage: q('#pl-stage').value, metric: q('#pl-metric').value, band: q('#pl-band').value, target: q('#pl-target').value,
    maxPoints: Number(q('#pl-max').value), candidates: Math.round(Number(q('#pl-cand').value)), span: q('#pl-span').value, seeds: Math.round(Number(q('#pl-seeds').value)),
    ...(nd === 2 ? { axis: Number(q('#pl-axis').value), fixed: q('#pl-fixed').value.trim() === '' ? null : Number(q('#pl-fixed').value) } : {}),
  });
  q('#pl-stage').onchange = () => set({ plan: { ...read(), axis: 0, fixed: null } });
  q('#pl-metric').onchange = () => set({ plan: read() });
  q('#pl-go').onclick = () => { const o = read(); state.plan = o; run(root, stage, o).catch((e) => { if (!e.cancelled) q('#pl-note').innerHTML = `<span class="error">${esc(e.message)}</span>`; }); };
  q('#pl-csv').onclick = () => { if (lastPlan) download(new Blob([planCsv(lastPlan)], { type: 'text/csv' }), 'cascal-measurement-plan.csv'); };
  if (lastPlan && lastPlan.stageId === stage.id) show(root, lastPlan);
  if (opts.autorun) { state.plan = { ...opts, autorun: false }; q('#pl-go').click(); }
}

async function run(root, stage, opts) {
  const fit = state.fits[stage.id];
  const { cand, requests } = planRequests(stage, opts, fit);
  const results = await runJob('Planning measurements', (worker, onProgress) => worker.call('plan', { ref: modelRef(fit), requests }, {
    onProgress: (p) => onProgress({ done: p.done, total: p.total, text: `${p.done} of ${p.total} plans` }),
  }));
  lastPlan = { stageId: stage.id, stage, inputs: stage.inputs.slice(), opts, cand, results };
  await show(root, lastPlan);
  syncBusy(root);
}

// Metric curves: greedy, equidistant, random mean with min–max spread; the first N where a
// target is met ends a curve (later entries are empty).
function curves(results, maxPoints) {
  const N = Array.from({ length: maxPoints + 1 }, (_, i) => i);
  const at = (r, i) => (i < r.metric.length ? r.metric[i] : null);
  const random = results.filter((r) => r.strategy === 'random');
  const stat = (f) => N.map((i) => { const v = random.map((r) => at(r, i)).filter((x) => x !== null); return v.length ? f(v) : null; });
  return {
    N,
    greedy: N.map((i) => at(results[0], i)),
    equidistant: N.map((i) => at(results[1], i)),
    mean: stat((v) => v.reduce((a, b) => a + b, 0) / v.length),
    min: stat((v) => Math.min(...v)),
    max: stat((v) => Math.max(...v)),
    seeds: random.length,
  };
}

const METRIC_UNIT = { rmsStd: 'rad', maxStd: 'rad', totalPower: 'rad²', bandPower: 'rad²' };

async function show(root, p) {
  const q = (s) => root.querySelector(s);
  const { results, opts } = p;
  const c = curves(results, Math.round(opts.maxPoints));
  linePlot(q('#pl-curves'), {
    id: 'plan-curves', title: `${opts.metric} vs added points`, xLabel: 'added points N', yLabel: `${opts.metric} (${METRIC_UNIT[opts.metric]})`, yLog: false,
    series: [
      { label: 'greedy', stroke: color(1), width: 2 },
      { label: 'equidistant', stroke: color(2) },
      { label: `random, mean of ${c.seeds}`, stroke: color(3) },
      { label: 'random min', stroke: color(3), dash: [3, 3], width: 1 },
      { label: 'random max', stroke: color(3), dash: [3, 3], width: 1 },
    ],
    data: [c.N, c.greedy, c.equidistant, c.mean, c.min, c.max],
    bands: [{ series: [5, 4], fill: 'rgba(120,120,120,0.12)' }],
  });
  const g = results[0];
  const last = (r) => r.metric[r.metric.length - 1];
  const target = results[0].target;
  const reach = (r) => (target === null ? '' : r.reached ? `, target met after ${r.n}` : ', target not met');
  q('#pl-note').innerHTML = `<span data-k="plan-summary">${opts.metric} now <b>${num(g.metric[0])}</b> ${METRIC_UNIT[opts.metric]}; after ${g.indices.length} points: greedy <b data-k="greedy-final">${num(last(g))}</b>${reach(g)} · equidistant ${num(last(results[1]))}${reach(results[1])} · random ${num(c.mean[c.mean.length - 1] ?? NaN)} (${num(c.min[c.min.length - 1] ?? NaN)}–${num(c.max[c.max.length - 1] ?? NaN)})</span>
    · engine ${esc(g.engine)}${g.features ? ` (${g.features} features)` : ''} · ${p.cand.dims === 2 ? `${p.cand.points.data.length / 2}` : p.cand.points.length} candidates · ${results.reduce((s, r) => s + (r.seconds || 0), 0).toFixed(2)} s
    <div class="muted small">${esc(g.note)}</div>`;
  q('#pl-export').hidden = false;
  await pointsPlot(q('#pl-points'), p);
}

// 1-D: the estimated error η̂(x) = f̂(x) − x with its 99 % band, the training points and the
// recommended points on η̂; 2-D: existing and recommended orientations (SVG scatter).
async function pointsPlot(el, p) {
  const { stage, results } = p;
  const fit = state.fits[stage.id];
  const g = results[0];
  const t = tables.get(stage.dataset);
  const { cols, dims } = stageInputs(stage);
  const eu = state.display.errorUnit;
  if (dims === 1) {
    const [lo, hi] = span([...cols[0], ...g.points.data]);
    const xs = linspace(lo, hi, 300);
    const meanOf = (x) => (stage.meanDim === null || stage.meanDim === undefined ? 0 : x);
    const pr = await quickWorker.call('predict', { ref: modelRef(fit), xq: xs });
    const at = await quickWorker.call('predict', { ref: modelRef(fit), xq: g.points.data });
    const eta = Array.from(pr.mean, (m, i) => toUnit(m - meanOf(xs[i]), eu));
    const band = Array.from(pr.variance, (v) => toUnit(Z99 * Math.sqrt(v), eu));
    const y = t.data[stage.target];
    const rows = [
      ...Array.from(xs, (x, i) => [x, eta[i], eta[i] - band[i], eta[i] + band[i], null, null]),
      ...Array.from(cols[0], (x, i) => [x, null, null, null, toUnit(y[i] - meanOf(x), eu), null]),
      ...Array.from(g.points.data, (x, i) => [x, null, null, null, null, toUnit(at.mean[i] - meanOf(x), eu)]),
    ].sort((a, b) => a[0] - b[0]);
    linePlot(el, {
      id: 'plan-points', title: `Recommended points (greedy, ${g.indices.length}) on η̂`, xLabel: `${stage.inputs[0]} (rad)`, yLabel: `η̂ (${label(eu)})`,
      series: [{ label: 'η̂ = f̂ − x', stroke: color(1) }, { label: '99 % band −', stroke: '#9bb' }, { label: '99 % band +', stroke: '#9bb' },
        { label: 'existing', stroke: '#333', points: true, size: 4 }, { label: 'recommended', stroke: color(4), points: true, size: 9 }],
      data: [0, 1, 2, 3, 4, 5].map((k) => rows.map((r) => r[k])),
      bands: [{ series: [3, 2] }],
    });
    return;
  }
  const ex = Array.from({ length: cols[0].length }, (_, i) => [cols[0][i], cols[1][i]]);
  const rec = Array.from({ length: g.indices.length }, (_, i) => [g.points.data[2 * i], g.points.data[2 * i + 1]]);
  const [x0, x1] = span([...ex.map((r) => r[0]), ...rec.map((r) => r[0])]);
  const [y0, y1] = span([...ex.map((r) => r[1]), ...rec.map((r) => r[1])]);
  const W = 540, H = 300, pad = 60;
  const sx = (v) => pad + ((v - x0) / (x1 - x0 || 1)) * (W - 2 * pad);
  const sy = (v) => H - pad + ((v - y0) / (y1 - y0 || 1)) * (2 * pad - H);
  const tick = (lo, hi) => [0, 0.5, 1].map((f) => lo + f * (hi - lo));
  el.classList.add('plot');
  el.innerHTML = `<div class="plot-head"><span class="plot-title">Existing and recommended orientations (greedy, ${rec.length})</span></div>
    <svg id="pl-scatter" viewBox="0 0 ${W} ${H}" width="100%" class="scatter" role="img" aria-label="scatter of existing and recommended orientations">
      <rect x="${pad}" y="${pad / 2}" width="${W - 2 * pad}" height="${H - 1.5 * pad}" fill="none" stroke="#ccc"/>
      ${tick(x0, x1).map((v) => `<text x="${sx(v)}" y="${H - pad + 22}" font-size="11" text-anchor="middle">${num(v, 3)}</text>`).join('')}
      ${tick(y0, y1).map((v) => `<text x="${pad - 6}" y="${sy(v) + 4}" font-size="11" text-anchor="end">${num(v, 3)}</text>`).join('')}
      <text x="${W / 2}" y="${H - 6}" font-size="12" text-anchor="middle">${esc(stage.inputs[0])} (rad)</text>
      <text x="12" y="${H / 2}" font-size="12" text-anchor="middle" transform="rotate(-90 12 ${H / 2})">${esc(stage.inputs[1])} (rad)</text>
      ${ex.map(([a, b]) => `<circle data-k="existing" cx="${sx(a)}" cy="${sy(b)}" r="3" fill="#333"/>`).join('')}
      ${rec.map(([a, b], i) => `<g data-k="recommended"><circle cx="${sx(a)}" cy="${sy(b)}" r="6" fill="none" stroke="${color(4)}" stroke-width="2"/><text x="${sx(a) + 7}" y="${sy(b) - 5}" font-size="10" fill="${color(4)}">${i + 1}</text></g>`).join('')}
      <circle cx="${W - pad - 110}" cy="14" r="3" fill="#333"/><text x="${W - pad - 102}" y="18" font-size="11">existing</text>
      <circle cx="${W - pad - 44}" cy="14" r="6" fill="none" stroke="${color(4)}" stroke-width="2"/><text x="${W - pad - 34}" y="18" font-size="11">recommended</text>
    </svg>`;
}

// The measurement plan: the greedy points in the order to measure them, one column per stage
// input first (the stage's column names, rad), then the order and the metric after each point.
export function planCsv(p) {
  const g = p.results[0];
  const d = g.points.dims;
  const rows = g.indices.map((_, i) => [...Array.from({ length: d }, (_, k) => g.points.data[i * d + k]), i + 1, g.metric[i + 1]]);
  const head = [...p.inputs, 'order', `${g.metricType} after this point`];
  return [head, ...rows].map((r) => r.map((v) => (typeof v === 'number' ? String(v) : /[",\r\n]/.test(v) ? `"${v.replace(/"/g, '""')}"` : v)).join(',')).join('\n') + '\n';
}

// The Spectra view's "Plan measurements to meet it": open this view on `stage` with the
// metric bandPower over `band` (cycles/rad) and run it.
// `points`: the Spectra view's grid size, used for the candidates (1-D) or the path (2-D) so
// that the band lies below the plan grid's Nyquist frequency as it did in the Spectra view.
export function openPrefilled(stageId, band, points, path = {}) {
  status('Plan: bandPower on the band where the calibration source is over its share', 'info');
  set({ plan: { ...settings(), stage: stageId, metric: band ? 'bandPower' : 'totalPower', band: band ? band.map((v) => v.toPrecision(4)).join(', ') : '',
    candidates: points, pathPoints: points, ...path, autorun: true }, view: 'plan' });
}
