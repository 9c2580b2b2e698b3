// Calibration plots: the estimated sensor error η̂(x) = f̂(x) − x with its 99 % band along a
// sweep (thesis Figures 4.14–4.15), training points, residuals, and for two input angles the
// heatmaps of correction and σ over (x₁, x₂).
import { state, set } from '../store.js';
import { quickWorker } from '../compute.js';
import { stageLabel, tables } from '../datasets.js';
import { stageInputs, modelRef } from '../requests.js';
import { linePlot, heatmap } from '../plot.js';
import { toUnit, label, unitNames, UNITS, num } from '../units.js';
import { esc } from '../dom.js';

export const id = 'calibration';
export const title = 'Calibration';
const Z99 = 2.5758293035489004; // two-sided 99 % quantile of the standard normal

export function sweepGrid(stage, axis, fixed, n) {
  const { cols, dims } = stageInputs(stage);
  const c = cols[axis];
  let lo = Infinity, hi = -Infinity;
  for (const v of c) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
  const xs = Float64Array.from({ length: n }, (_, i) => lo + ((hi - lo) * i) / (n - 1));
  if (dims === 1) return { xs, xq: xs };
  const data = new Float64Array(n * dims);
  for (let i = 0; i < n; i++) for (let k = 0; k < dims; k++) data[i * dims + k] = k === axis ? xs[i] : fixed;
  return { xs, xq: { data, dims } };
}

// Merges a curve family sampled on xa with scatter series on xb into uPlot's aligned table.
function join(xa, ya, xb, yb) {
  const idx = [...Array.from(xa, (x, i) => [x, 0, i]), ...Array.from(xb, (x, i) => [x, 1, i])].sort((p, q) => p[0] - q[0]);
  const out = [idx.map((p) => p[0])];
  ya.forEach((y) => out.push(idx.map((p) => (p[1] === 0 ? y[p[2]] : null))));
  yb.forEach((y) => out.push(idx.map((p) => (p[1] === 1 ? y[p[2]] : null))));
  return out;
}

export function render(root) {
  const fitted = state.stages.filter((s) => state.fits[s.id]);
  if (!fitted.length) { root.innerHTML = `<section class="card"><p>Fit a stage first (Fit view).</p></section>`; return; }
  const sw = state.sweep;
  const stage = fitted.find((s) => s.id === sw.stage) || fitted[0];
  const nd = stage.inputs.length;
  const axis = Math.min(sw.axis, nd - 1);
  const { cols } = stageInputs(stage);
  const other = nd > 1 ? cols[1 - axis] : null;
  const fixedDefault = other ? other.reduce((a, b) => a + b, 0) / other.length : 0;
  const fixed = sw.stage === stage.id && sw.fixedSet ? sw.fixed : fixedDefault;
  const { errorUnit: eu, angleUnit: au } = state.display;
  root.innerHTML = `
    <section class="card"><h2>Calibration</h2>
      <div class="row">
        <label>Stage <select id="cal-stage">${fitted.map((s) => `<option value="${s.id}" ${s.id === stage.id ? 'selected' : ''}>${esc(stageLabel(s))}</option>`).join('')}</select></label>
        ${nd > 1 ? `<label>Sweep along <select id="cal-axis">${stage.inputs.map((c, i) => `<option value="${i}" ${i === axis ? 'selected' : ''}>${esc(c)}</option>`).join('')}</select></label>
        <label>${esc(stage.inputs[1 - axis])} fixed at (rad) <input id="cal-fixed" value="${fixed}"></label>` : ''}
        <label>points <input id="cal-n" type="number" min="10" max="5000" value="${sw.points}"></label>
        <label>error unit <select id="cal-eu">${unitNames.map((u) => `<option value="${u}" ${u === eu ? 'selected' : ''}>${UNITS[u].label}</option>`).join('')}</select></label>
        <label>angle unit <select id="cal-au">${unitNames.map((u) => `<option value="${u}" ${u === au ? 'selected' : ''}>${UNITS[u].label}</option>`).join('')}</select></label>
      </div>
      <div class="muted small" id="cal-summary"></div>
    </section>
    <section class="card"><div id="plot-eta"></div></section>
    <section class="card"><div id="plot-residual"></div></section>
    ${nd > 1 ? '<section class="card two"><div id="heat-corr"></div><div id="heat-sigma"></div></section>' : ''}`;
  const q = (s) => root.querySelector(s);
  const upd = (patch) => set({ sweep: { ...state.sweep, ...patch } });
  q('#cal-stage').onchange = () => { upd({ stage: q('#cal-stage').value, axis: 0, fixedSet: false }); };
  if (nd > 1) {
    q('#cal-axis').onchange = () => upd({ stage: stage.id, axis: Number(q('#cal-axis').value), fixedSet: false });
    q('#cal-fixed').onchange = () => { const v = Number(q('#cal-fixed').value); if (Number.isFinite(v)) upd({ stage: stage.id, fixed: v, fixedSet: true }); };
  }
  q('#cal-n').onchange = () => { const v = Math.round(Number(q('#cal-n').value)); if (v >= 10 && v <= 5000) upd({ points: v }); };
  q('#cal-eu').onchange = () => set({ display: { ...state.display, errorUnit: q('#cal-eu').value } });
  q('#cal-au').onchange = () => set({ display: { ...state.display, angleUnit: q('#cal-au').value } });
  // Stops (and reports nothing) once this render has been replaced while it awaited the engine.
  const summary = q('#cal-summary');
  draw(root, stage, axis, fixed, () => summary.isConnected).catch((e) => { if (summary.isConnected) summary.innerHTML = `<span class="error">${esc(e.message)}</span>`; });
}

async function draw(root, stage, axis, fixed, live = () => true) {
  const fit = state.fits[stage.id];
  const { errorUnit: eu, angleUnit: au } = state.display;
  const { xs, xq } = sweepGrid(stage, axis, fixed, state.sweep.points);
  const md = stage.meanDim;
  const p = await quickWorker.call('predict', { ref: modelRef(fit), xq });
  if (!live()) return;
  const n = xs.length;
  const base = (i) => (md === null ? 0 : (xq.data ? xq.data[i * xq.dims + md] : xs[i]));
  const eta = new Float64Array(n), lo = new Float64Array(n), hi = new Float64Array(n);
  let maxSigma = 0;
  for (let i = 0; i < n; i++) {
    const s = Math.sqrt(Math.max(0, p.variance[i]));
    maxSigma = Math.max(maxSigma, s);
    eta[i] = toUnit(p.mean[i] - base(i), eu);
    lo[i] = toUnit(p.mean[i] - base(i) - Z99 * s, eu);
    hi[i] = toUnit(p.mean[i] - base(i) + Z99 * s, eu);
  }
  const { cols } = stageInputs(stage);
  const y = tables.get(stage.dataset).data[stage.target];
  const tx = cols[axis];
  const teta = Float64Array.from(y, (v, i) => toUnit(v - (md === null ? 0 : cols[md][i]), eu));
  const xsU = Float64Array.from(xs, (v) => toUnit(v, au));
  const txU = Float64Array.from(tx, (v) => toUnit(v, au));
  const what = md === null ? 'f̂(x)' : 'η̂ = f̂(x) − x';
  linePlot(root.querySelector('#plot-eta'), {
    id: 'calibration-eta', title: `Estimated sensor error ${what} with 99 % band${stage.inputs.length > 1 ? ` (${stage.inputs[1 - axis]} = ${num(fixed)} rad)` : ''}`,
    xLabel: `${stage.inputs[axis]} (${label(au)})`, yLabel: `error (${label(eu)})`,
    series: [
      { label: '99 % lower', stroke: 'rgba(31,95,168,0.5)', width: 1 },
      { label: '99 % upper', stroke: 'rgba(31,95,168,0.5)', width: 1 },
      { label: what, stroke: '#1f5fa8', width: 2 },
      { label: `training ${stage.target} − x`, stroke: '#c2461b', points: true },
    ],
    bands: [{ series: [2, 1] }],
    data: join(xsU, [lo, hi, eta], txU, [teta]),
  });
  const order = Array.from(tx, (_, i) => i).sort((a, b) => tx[a] - tx[b]);
  linePlot(root.querySelector('#plot-residual'), {
    id: 'calibration-residual', title: 'Residuals at the training points: y − f̂(x)', height: 220,
    xLabel: `${stage.inputs[axis]} (${label(au)})`, yLabel: `residual (${label(eu)})`,
    series: [{ label: 'residual', stroke: '#2f8a3b', points: true }],
    data: [order.map((i) => txU[i]), order.map((i) => toUnit(fit.residual[i], eu))],
  });
  root.querySelector('#cal-summary').textContent = `${n} sweep points · max σ on the sweep ${num(toUnit(maxSigma, eu))} ${label(eu)} · training RMS residual ${num(toUnit(fit.residualRms, eu))} ${label(eu)}`;
  if (stage.inputs.length > 1) await drawHeatmaps(root, stage, fit, cols, live);
}

export function grid2(cols, n) {
  const range = (c) => { let lo = Infinity, hi = -Infinity; for (const v of c) { lo = Math.min(lo, v); hi = Math.max(hi, v); } return [lo, hi]; };
  const [a0, a1] = range(cols[0]), [b0, b1] = range(cols[1]);
  const gx = Array.from({ length: n }, (_, i) => a0 + ((a1 - a0) * i) / (n - 1));
  const gy = Array.from({ length: n }, (_, i) => b0 + ((b1 - b0) * i) / (n - 1));
  const data = new Float64Array(n * n * 2);
  for (let r = 0; r < n; r++) for (let c = 0; c < n; c++) { data[(r * n + c) * 2] = gx[c]; data[(r * n + c) * 2 + 1] = gy[r]; }
  return { gx, gy, xq: { data, dims: 2 } };
}

async function drawHeatmaps(root, stage, fit, cols, live) {
  const { errorUnit: eu } = state.display;
  const n = 60;
  const { gx, gy, xq } = grid2(cols, n);
  const p = await quickWorker.call('predict', { ref: modelRef(fit), xq });
  if (!live()) return;
  const md = stage.meanDim;
  const corr = new Float64Array(n * n), sig = new Float64Array(n * n);
  for (let i = 0; i < n * n; i++) {
    corr[i] = toUnit(p.mean[i] - (md === null ? 0 : xq.data[i * 2 + md]), eu);
    sig[i] = toUnit(Math.sqrt(Math.max(0, p.variance[i])), eu);
  }
  const common = { x: gx, y: gy, xLabel: `${stage.inputs[0]} (rad)`, yLabel: `${stage.inputs[1]} (rad)` };
  heatmap(root.querySelector('#heat-corr'), { ...common, id: 'heat-correction', title: 'Correction η̂ over the inputs', zLabel: `η̂ (${label(eu)})`, values: corr });
  heatmap(root.querySelector('#heat-sigma'), { ...common, id: 'heat-sigma', title: 'Predictive σ over the inputs', zLabel: `σ (${label(eu)})`, values: sig });
}
