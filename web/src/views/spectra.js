// Spectra and budget (thesis §3): prior (kernel) PSD vs the posterior uncertainty PSD of a
// fitted 1-D stage, exact (Σ's expectation) and Monte Carlo (Algorithm 2), with the noise
// floor; the cumulative power; the temporal PSD for a scanning speed (§3.4, S_t(f) =
// S_x(f/v)/|v|) or along a measured trajectory x(t) (Procedure 3); CSV exports of the
// spectra and the budget; and a small error budget of a control loop fed by that PSD, checked
// against a requirement (Procedure 2 step 4: RMS or a PSD mask over a band) with each source's
// share and shrink factor (step 5). A 2-D stage is taken along a path: a sweep of one input at
// a fixed value of the other (e.g. azimuth at fixed elevation), spaced evenly.
import { state, set } from '../store.js';
import { has, quickWorker } from '../compute.js';
import { status, syncBusy } from '../jobs.js';
import { stageLabel } from '../datasets.js';
import { stageInputs, modelRef } from '../requests.js';
import { linePlot, color, download } from '../plot.js';
import { num, UNITS, unitNames } from '../units.js';
import { esc } from '../dom.js';
import { openPrefilled } from './plan.js';

export const id = 'spectra';
export const title = 'Spectra';
export const needs = ['kernelPsd', 'uncertaintyPsd', 'cumulativePower', 'temporalPsd', 'errorBudget'];

// Settings live in state.spectra (saved in the session and the autosave).
export let lastSpectra = null;
// The last error budget computed (its errorBudget spec, requirement included): the report's.
export let lastBudget = null;
let generation = 0; // a re-render while computing abandons the older computation

export function render(root) {
  const missing = needs.filter((n) => !has(n));
  if (missing.length) {
    root.innerHTML = `<section class="card"><h2>Spectra and budget</h2><p class="muted">Not available in this build: ${missing.map((m) => `<code>${m}</code>`).join(', ')} ${missing.length > 1 ? 'are' : 'is'} not in pkg/cascal.js.</p></section>`;
    return;
  }
  const fitted = state.stages.filter((s) => state.fits[s.id] && s.inputs.length <= 2);
  if (!fitted.length) { root.innerHTML = '<section class="card"><h2>Spectra</h2><p>Fit a stage with one or two input angles first (Fit view).</p></section>'; return; }
  const opts = { ...REQ_DEFAULTS, ...state.spectra };
  const stage = fitted.find((s) => s.id === opts.stage) || fitted[0];
  const nd = stage.inputs.length;
  const rq = opts.requirement;
  const tr = opts.trajectory;
  const traj = opts.motion === 'trajectory';
  root.innerHTML = `<section class="card"><h2>Spectra and budget</h2>
      <div class="row">
        <label>stage <select id="sp-stage">${fitted.map((s) => `<option value="${s.id}" ${s.id === stage.id ? 'selected' : ''}>${esc(stageLabel(s))}</option>`).join('')}</select></label>
        <label>grid points <input id="sp-points" type="number" min="16" max="4096" value="${opts.points}"></label>
        <label>MC samples <input id="sp-samples" type="number" min="2" max="2000" value="${opts.samples}"></label>
        <label>seed <input id="sp-seed" type="number" min="0" value="${opts.seed}"></label>
        <button id="sp-go" class="primary" data-compute>Compute</button>
      </div>
      ${nd === 2 ? `<div class="row">
        <label>path: sweep <select id="sp-axis">${stage.inputs.map((c, i) => `<option value="${i}" ${i === opts.pathAxis ? 'selected' : ''}>${esc(c)}</option>`).join('')}</select></label>
        <label>at fixed ${esc(stage.inputs[1 - opts.pathAxis])} (rad) <input id="sp-fixed" size="10" placeholder="middle" value="${Number.isFinite(opts.pathFixed) ? opts.pathFixed : ''}"></label>
        <span class="muted small">a 2-D stage has no single spacing: its PSD is taken along this sweep, frequencies in cycles per rad of the swept input</span></div>` : ''}
      <div class="row">
        <label>motion <select id="sp-motion">
          <option value="speed" ${traj ? '' : 'selected'}>constant speed</option>
          <option value="trajectory" ${traj ? 'selected' : ''}>trajectory CSV (t, x(t))</option></select></label>
        <label ${traj ? 'hidden' : ''}>speed v (rad/s) <input id="sp-speed" value="${opts.speed}"></label>
        <span ${traj ? '' : 'hidden'} class="row">
          <label class="button small">Open trajectory CSV…<input type="file" id="sp-traj-input" accept=".csv,.txt,text/csv" hidden></label>
          ${tr ? `<span data-k="traj-name">${esc(tr.name)}</span>
          <label>time (s) <select id="sp-traj-t">${tr.columns.map((c) => `<option ${c === tr.time ? 'selected' : ''}>${esc(c)}</option>`).join('')}</select></label>
          <label>position <select id="sp-traj-x">${tr.columns.map((c) => `<option ${c === tr.position ? 'selected' : ''}>${esc(c)}</option>`).join('')}</select></label>
          <label>in <select id="sp-traj-unit">${unitNames.map((u) => `<option value="${u}" ${u === tr.unit ? 'selected' : ''}>${UNITS[u].label}</option>`).join('')}</select></label>` : '<span class="muted small">uniform sample times t (s) and the sensor angle x(t)</span>'}
        </span>
      </div>
      <div class="muted small" id="sp-note">computing…</div>
      <div class="row small" id="sp-export" hidden>Export CSV:
        <button class="small" data-csv="psd">spatial PSD</button>
        <button class="small" data-csv="temporal">temporal PSD</button>
        <button class="small" data-csv="budget">error budget</button>
        <button class="small" data-csv="budget-spectra">budget spectra</button></div></section>
    <section class="card two"><div id="sp-psd"></div><div id="sp-cum"></div></section>
    <section class="card two"><div id="sp-temporal"></div><div id="sp-budget-plot"></div></section>
    <section class="card"><h2>Error budget</h2>
      <div class="row small">
        <label>plant P(s) <input id="sp-plant" size="34" value='${esc(opts.plant)}'></label>
        <label>controller C(s) <input id="sp-controller" size="44" value='${esc(opts.controller)}'></label>
        <label>input disturbance (white, per Hz) <input id="sp-dist" size="8" value="${opts.disturbance}"></label>
      </div>
      <div class="row small">
        <label>requirement <select id="sp-req-kind">
          <option value="none" ${rq.kind === 'none' ? 'selected' : ''}>none</option>
          <option value="rms" ${rq.kind === 'rms' ? 'selected' : ''}>RMS of e_t</option>
          <option value="mask" ${rq.kind === 'mask' ? 'selected' : ''}>PSD mask (CSV)</option></select></label>
        <label ${rq.kind === 'rms' ? '' : 'hidden'}>RMS ≤ <input id="sp-req-rms" size="8" value="${esc(rq.rms)}"> µrad</label>
        <span ${rq.kind === 'mask' ? '' : 'hidden'} class="row">
          <label class="button small">Open mask CSV…<input type="file" id="sp-req-mask" accept=".csv,.txt,text/csv" hidden></label>
          <span class="muted small" data-k="mask-name">${rq.mask ? `${esc(rq.mask.name)}: ${rq.mask.freq.length} points (Hz, rad²/Hz)` : 'columns: frequency (Hz), PSD (rad²/Hz)'}</span></span>
        <label ${rq.kind === 'none' ? 'hidden' : ''}>band (Hz) <input id="sp-req-band" size="14" placeholder="whole grid" value="${esc(rq.band)}"></label>
      </div>
      <div id="sp-budget"></div></section>`;
  const q = (s) => root.querySelector(s);
  const upd = (patch) => set({ spectra: { ...state.spectra, ...patch } });
  q('#sp-stage').onchange = () => upd({ stage: q('#sp-stage').value });
  q('#sp-motion').onchange = () => upd({ motion: q('#sp-motion').value });
  const reqNow = () => ({ ...rq, kind: q('#sp-req-kind').value, rms: q('#sp-req-rms').value, band: q('#sp-req-band').value });
  const pathNow = () => (nd === 2 ? { pathAxis: Number(q('#sp-axis').value), pathFixed: q('#sp-fixed').value.trim() === '' ? null : Number(q('#sp-fixed').value) } : {});
  q('#sp-go').onclick = () => upd({ stage: stage.id, points: Math.round(Number(q('#sp-points').value)), samples: Math.round(Number(q('#sp-samples').value)), seed: Math.round(Number(q('#sp-seed').value)),
    speed: Number(q('#sp-speed').value), plant: q('#sp-plant').value, controller: q('#sp-controller').value, disturbance: Number(q('#sp-dist').value), requirement: reqNow(), ...pathNow() });
  q('#sp-req-kind').onchange = () => upd({ requirement: reqNow() });
  if (nd === 2) q('#sp-axis').onchange = () => upd({ pathAxis: Number(q('#sp-axis').value), pathFixed: null });
  q('#sp-req-mask').onchange = async (e) => {
    const f = e.target.files[0];
    if (!f) return;
    try { upd({ requirement: { ...reqNow(), kind: 'mask', mask: await maskFile(f.name, await f.text()) } }); status(`${f.name}: PSD mask loaded`, 'ok'); } catch (err) { status(err.message, 'error'); q('#sp-note').innerHTML = `<span class="error">${esc(err.message)}</span>`; }
  };
  q('#sp-traj-input').onchange = async (e) => {
    const f = e.target.files[0];
    if (!f) return;
    try { upd({ motion: 'trajectory', trajectory: await trajectoryFile(f.name, await f.text()) }); status(`${f.name}: trajectory loaded`, 'ok'); } catch (err) { status(err.message, 'error'); q('#sp-note').innerHTML = `<span class="error">${esc(err.message)}</span>`; }
  };
  if (tr) {
    const cols = () => ({ ...tr, time: q('#sp-traj-t').value, position: q('#sp-traj-x').value, unit: q('#sp-traj-unit').value });
    ['#sp-traj-t', '#sp-traj-x', '#sp-traj-unit'].forEach((sel) => { q(sel).onchange = () => upd({ trajectory: cols() }); });
  }
  root.querySelectorAll('[data-csv]').forEach((b) => {
    b.onclick = () => { if (lastSpectra && (lastSpectra.budget || !b.dataset.csv.startsWith('budget'))) download(new Blob([CSV[b.dataset.csv](lastSpectra)], { type: 'text/csv' }), `cascal-${b.dataset.csv}.csv`); };
  });
  const go = q('#sp-go');
  const token = ++generation;
  go.setAttribute('data-off', '');
  draw(root, stage, token, opts)
    .then(() => { if (token === generation) q('#sp-export').hidden = false; })
    .catch((e) => { if (token === generation && !e.superseded) q('#sp-note').innerHTML = `<span class="error">${esc(e.message)}</span>`; })
    .finally(() => { if (token === generation) { go.removeAttribute('data-off'); syncBusy(root); } });
}

// A trajectory file: parsed in the worker (so a malformed file is named with line and
// column); the time column is "t"/"time…" if there is one, the position the next column.
async function trajectoryFile(name, text) {
  const t = await quickWorker.call('parseCsv', { text, name, units: {} });
  if (t.columns.length < 2) throw new Error(`${name}: a trajectory needs two columns (time in s, position), found ${t.columns.length}`);
  const time = t.columns.find((c) => /^(t|time)\b/i.test(c)) || t.columns[0];
  const position = t.columns.find((c) => c !== time);
  return { name, text, columns: t.columns, time, position, unit: 'rad', rows: t.rows };
}

// A PSD mask file: the first two columns, frequency (Hz) and PSD (rad²/Hz), parsed in the worker.
async function maskFile(name, text) {
  const t = await quickWorker.call('parseCsv', { text, name, units: {} });
  if (t.columns.length < 2) throw new Error(`${name}: a PSD mask needs two columns (frequency in Hz, PSD in rad²/Hz), found ${t.columns.length}`);
  return { name, freq: Array.from(t.data[t.columns[0]]), psd: Array.from(t.data[t.columns[1]]) };
}

// Requirement defaults (older sessions have none); a 2-D stage's path: sweep input 0 at the
// middle of input 1 unless chosen.
const REQ_DEFAULTS = { requirement: { kind: 'none', rms: '', band: '', mask: null }, pathAxis: 0, pathFixed: null };

// The budget's requirement from the view's settings (rms in µrad → rad), or undefined.
function requirementSpec(rq) {
  if (!rq || rq.kind === 'none') return undefined;
  let band;
  if (String(rq.band).trim()) {
    band = String(rq.band).split(/[,;\s]+/).filter(Boolean).map(Number);
    if (band.length !== 2 || !band.every(Number.isFinite)) throw new Error(`requirement band: expected "f1, f2" in Hz (got "${rq.band}")`);
  }
  if (rq.kind === 'rms') {
    const r = Number(rq.rms);
    if (!(r > 0)) throw new Error(`requirement: expected an RMS > 0 in µrad (got "${rq.rms}")`);
    return { rms: r * 1e-6, ...(band ? { band } : {}) };
  }
  if (!rq.mask) throw new Error('requirement: open a PSD mask CSV (frequency in Hz, PSD in rad²/Hz)');
  return { psdMask: { freq: rq.mask.freq, psd: rq.mask.psd }, ...(band ? { band } : {}) };
}

const call = (fn, ...args) => quickWorker.call('call', { fn, args });
const U2 = 1e12; // rad² → µrad² on the plots (the tables and exports stay in rad)

async function draw(root, stage, token, opts) {
  const alive = () => { if (token !== generation) throw Object.assign(new Error('superseded'), { superseded: true }); };
  const fit = state.fits[stage.id];
  const { cols, dims } = stageInputs(stage);
  const axis = dims === 2 ? opts.pathAxis : 0;
  let lo = Infinity, hi = -Infinity;
  for (const v of cols[axis]) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
  // An equidistant grid over the stage's input range: the PSD's frequency axis is k/(m·dx).
  // 2-D: the sweep of input `axis` at the fixed other input (a path; dx given explicitly).
  const m = opts.points, dx = (hi - lo) / m;
  const line = Float64Array.from({ length: m }, (_, i) => lo + i * dx);
  let grid = line, fixed = null;
  if (dims === 2) {
    const other = cols[1 - axis];
    let olo = Infinity, ohi = -Infinity;
    for (const v of other) { olo = Math.min(olo, v); ohi = Math.max(ohi, v); }
    fixed = Number.isFinite(opts.pathFixed) ? opts.pathFixed : (olo + ohi) / 2;
    const data = new Float64Array(2 * m);
    for (let i = 0; i < m; i++) { data[2 * i + axis] = line[i]; data[2 * i + 1 - axis] = fixed; }
    grid = { data, dims: 2 };
    if (opts.motion === 'trajectory') throw new Error('trajectory: a trajectory x(t) is one angle; a 2-D stage is taken along its sweep at constant speed');
  }
  const pathDx = dims === 2 ? { dx } : {};
  const ref = modelRef(fit);
  const exact = await quickWorker.call('posteriorPsd', { ref, grid, options: { method: 'exact', ...pathDx } });
  const mc = await quickWorker.call('posteriorPsd', { ref, grid, options: { method: 'montecarlo', samples: opts.samples, seed: opts.seed, ...pathDx } });
  // The prior of a 2-D kernel along a line is not its 1-D spectrum: shown for 1-D stages only.
  const prior = dims === 1 ? await call('kernelPsd', fit.kernel, exact.freq, { oneSided: true, dx }) : { psd: new Float64Array(exact.freq.length) };
  alive();
  // A periodic kernel's spectrum is lines (power per line, rad²): spread each into its bin
  // as a density (÷ bin width) so prior and posterior share units (rad²·rad).
  const df = exact.freq[1] - exact.freq[0];
  const priorDensity = Float64Array.from(prior.psd, (v) => Math.max(0, v));
  if (prior.lines) prior.lines.freq.forEach((f, i) => { const k = Math.round(f / df); if (k < priorDensity.length) priorDensity[k] += prior.lines.power[i] / df; });
  // White noise σn² sampled at dx has the one-sided density 2σn²·dx (DC and Nyquist: σn²·dx).
  const floor = 2 * exact.noiseVariance * dx;
  const k0 = 1; // log axes: leave out f = 0
  const f = Array.from(exact.freq).slice(k0);
  // Positive values within 15 decades of the largest: the exact PSD without noise reaches
  // denormals (~1e-320) at high frequency, where uPlot's log ticks (10^k underflows to 0)
  // loop until the array overflows.
  // Plotted in µrad² (×1e12): uPlot's log ticks come from a table that ends near 1e-16, and
  // PSDs in rad² reach far below it. Positive values within 15 decades of the largest only.
  const pos = (a) => { const top = Math.max(...a); return Array.from(a).slice(k0).map((v) => (v > 0 && v > top * 1e-15 ? v * U2 : null)); };
  // The prior of a smooth kernel falls by tens of decades; below 1e-3 × the noise floor it
  // only squeezes the interesting range, so it is cut there.
  const priorShown = pos(priorDensity).map((v) => (v !== null && v >= 2e-3 * exact.noiseVariance * dx * U2 ? v : null));
  linePlot(root.querySelector('#sp-psd'), {
    id: 'psd', title: 'Prior vs posterior PSD of the sensor error', xLabel: 'spatial frequency (cycles/rad)', yLabel: 'PSD (µrad²·rad)', xLog: true, yLog: true,
    series: [...(dims === 1 ? [{ label: 'prior k(τ)', stroke: color(0) }] : []), { label: 'posterior, exact', stroke: color(1) }, { label: `posterior, MC (${opts.samples})`, stroke: color(2), points: true, size: 3 }, { label: 'noise floor 2σn²dx', stroke: '#555', dash: [4, 4] }],
    data: [f, ...(dims === 1 ? [priorShown] : []), pos(exact.psd), pos(mc.psd), f.map(() => floor * U2)],
  });
  const cumExact = await call('cumulativePower', exact.freq, exact.psd, { rule: 'bins' });
  const cumPrior = await call('cumulativePower', exact.freq, priorDensity, { rule: 'bins' });
  alive();
  linePlot(root.querySelector('#sp-cum'), {
    id: 'psd-cumulative', title: 'Cumulative power', xLabel: 'spatial frequency (cycles/rad)', yLabel: 'power (µrad²)', xLog: true,
    // a 2-D stage has no prior along the path (see above): posterior only
    series: [...(dims === 1 ? [{ label: 'prior', stroke: color(0) }] : []), { label: 'posterior, exact', stroke: color(1) }],
    data: [f, ...(dims === 1 ? [Array.from(cumPrior.cumulative, (v) => v * U2).slice(k0)] : []), Array.from(cumExact.cumulative, (v) => v * U2).slice(k0)],
  });
  // The budget lists sensor noise as its own source, so the calibration source is the
  // modelling uncertainty alone (includeNoise: false), else σn² would be counted twice.
  const model = await quickWorker.call('posteriorPsd', { ref, grid, options: { method: 'exact', includeNoise: false, ...pathDx } });
  let temporal, dt, motion;
  if (opts.motion === 'trajectory') {
    // Procedure 3 (§3.4): the modelling uncertainty sampled along x(t) at uniform Δt, its
    // exact expected PSD (temporalPsd(model, {trajectory})), in rad²/Hz.
    const tr = opts.trajectory;
    if (!tr) throw new Error('trajectory: open a CSV with the sample times t (s) and the sensor angle x(t)');
    const t = await quickWorker.call('parseCsv', { text: tr.text, name: tr.name, units: { [tr.position]: tr.unit } });
    const x = t.data[tr.position];
    let xlo = Infinity, xhi = -Infinity;
    for (const v of x) { xlo = Math.min(xlo, v); xhi = Math.max(xhi, v); }
    temporal = await quickWorker.call('trajectoryPsd', { ref, trajectory: { t: t.data[tr.time], x }, options: { method: 'exact', includeNoise: false } });
    dt = temporal.dt;
    const outside = xlo < lo || xhi > hi;
    motion = { kind: 'trajectory', label: `along ${tr.name} (${t.rows} samples, Δt = ${num(dt)} s)`,
      note: `trajectory ${esc(tr.name)}: ${t.rows} samples, Δt = ${num(dt)} s, x ∈ [${num(xlo)}, ${num(xhi)}] rad${outside ? ` <span class="warn">(leaves the training range [${num(lo)}, ${num(hi)}] rad: the uncertainty there is the prior's)</span>` : ''}` };
  } else {
    const v = opts.speed;
    if (!(Number.isFinite(v) && v !== 0)) throw new Error('speed v: expected a non-zero number (rad/s)');
    temporal = await call('temporalPsd', { freq: model.freq, psd: model.psd }, { speed: v });
    dt = dx / Math.abs(v);
    motion = { kind: 'speed', label: `at v = ${num(v)} rad/s`, note: `v = ${num(v)} rad/s` };
  }
  alive();
  linePlot(root.querySelector('#sp-temporal'), {
    id: 'psd-temporal', title: `Temporal PSD ${motion.label}`, xLabel: 'frequency (Hz)', yLabel: 'PSD (µrad²/Hz)', xLog: true, yLog: true,
    series: [{ label: 'modelling uncertainty (noise excluded)', stroke: color(1) }], data: [Array.from(temporal.freq).slice(k0), pos(temporal.psd)],
  });
  // White sensor noise σn² sampled every Δt: one-sided density 2σn²Δt (rad²/Hz).
  const noiseLevel = exact.noiseVariance * 2 * dt;
  const b = await budget(root, temporal, noiseLevel, alive, opts, { stage, motion });
  alive();
  lastSpectra = { exact, mc, model, prior: priorDensity, floor, cumulative: cumExact, temporal, noiseLevel, budget: b, dx, motion, path: dims === 2 ? { axis: stage.inputs[axis], fixedInput: stage.inputs[1 - axis], fixed } : null };
  root.querySelector('#sp-note').innerHTML = `<span data-k="power" data-raw="${exact.totalPower}">total posterior power ${num(exact.totalPower)} rad²</span> (MC ${num(mc.totalPower)}) · RMS ${num(cumExact.rms)} rad, 3σ ${num(cumExact.sigma3)} rad · ${m} points, dx = ${num(dx)} rad${dims === 2 ? ` along ${esc(stage.inputs[axis])} at ${esc(stage.inputs[1 - axis])} = ${num(fixed)} rad (prior not shown for a 2-D kernel)` : ''} · σn² = ${num(exact.noiseVariance)} rad² · <span data-k="temporal-power" data-raw="${temporal.totalPower ?? ''}">${motion.note}</span>`;
}

// CSV exports of the results on screen: values in rad-based SI units named in each header,
// every number written with JS's shortest round-trip form (re-reads to the same double).
const cell = (v) => {
  if (typeof v === 'number') return String(v);
  const t = String(v ?? '');
  return /[",\r\n]/.test(t) ? `"${t.replace(/"/g, '""')}"` : t;
};
const csvText = (header, rows) => [header, ...rows].map((r) => r.map(cell).join(',')).join('\n') + '\n';
const CSV = {
  psd: (r) => csvText(
    ['frequency [cycles/rad]', 'prior PSD [rad^2*rad]', 'posterior PSD exact [rad^2*rad]', 'posterior PSD Monte Carlo [rad^2*rad]', 'posterior PSD Monte Carlo stderr [rad^2*rad]', 'noise floor 2*sigma_n^2*dx [rad^2*rad]', 'cumulative posterior power exact [rad^2]'],
    Array.from(r.exact.freq, (f, i) => [f, r.prior[i], r.exact.psd[i], r.mc.psd[i], r.mc.stderr ? r.mc.stderr[i] : '', r.floor, r.cumulative.cumulative[i]])),
  temporal: (r) => csvText(
    ['frequency [Hz]', 'modelling uncertainty PSD, noise excluded [rad^2/Hz]', 'sensor noise PSD [rad^2/Hz]'],
    Array.from(r.temporal.freq, (f, i) => [f, r.temporal.psd[i], r.noiseLevel])),
  budget: (r) => csvText(
    ['rank', 'source', 'enters at', 'RMS error [rad]', 'variance [rad^2]', 'share of variance [1]'],
    [...[...r.budget.contributions].sort((a, c) => a.rank - c.rank).map((c) => [c.rank, c.name, c.at, c.rms, c.variance, c.share]), ['', 'total', '', r.budget.total.rms, r.budget.total.variance, 1]]),
  'budget-spectra': (r) => {
    const cs = [...r.budget.contributions].sort((a, c) => a.rank - c.rank);
    return csvText(['frequency [Hz]', ...cs.map((c) => `${c.name}: error PSD [rad^2/Hz]`), 'cumulative total variance [rad^2]'],
      Array.from(r.budget.freq, (f, i) => [f, ...cs.map((c) => c.psd[i]), r.budget.cumulative[i]]));
  },
};

async function budget(root, temporal, noiseLevel, alive, opts, { stage, motion }) {
  const el = root.querySelector('#sp-budget');
  let plant, controller;
  try { plant = JSON.parse(opts.plant); controller = JSON.parse(opts.controller); } catch (e) { el.innerHTML = `<p class="error">plant/controller: not JSON (${esc(e.message)})</p>`; return null; }
  const fmax = temporal.freq[temporal.freq.length - 1];
  const spec = {
    freq: { from: Math.max(fmax / 1e4, 1e-3), to: fmax, points: 200 }, plant, controller,
    sources: [
      { name: 'calibration uncertainty (GP posterior, noise excluded)', at: 'sensor', psd: { freq: temporal.freq, psd: temporal.psd } },
      { name: 'sensor noise (σn², white)', at: 'sensor', psd: { white: noiseLevel } },
      { name: 'input disturbance (white)', at: 'input', psd: { white: opts.disturbance } },
    ],
  };
  let b;
  try {
    const requirement = requirementSpec(opts.requirement);
    const full = requirement ? { ...spec, requirement } : spec;
    b = await call('errorBudget', full);
    lastBudget = full;
  } catch (e) { alive(); el.innerHTML = `<p class="error">${esc(e.message)}</p>`; return null; }
  alive();
  const rq = b.requirement;
  const bySource = new Map((rq ? rq.sources : []).map((s) => [s.name, s]));
  // shrink > 1: this source alone must shrink by that factor; < 1: headroom (×1/shrink).
  const shrinkText = (s) => (!s ? '' : s.shrink === null ? (s.share > 0 ? 'cannot pass alone' : '—') : s.shrink > 1 ? `<span class="error">÷ ${s.shrink.toPrecision(3)}</span>` : `headroom × ${(1 / s.shrink).toPrecision(3)}`);
  const unit = rq && rq.unit === 'rms' ? 'µrad' : 'rad²/Hz';
  const scale = rq && rq.unit === 'rms' ? 1e6 : 1;
  const verdict = !rq ? '' : `<div class="row" data-k="requirement"><span class="verdict ${rq.pass ? 'pass' : 'fail'}" data-k="verdict">${rq.pass ? 'PASS' : 'FAIL'}</span>
      <span>${rq.unit === 'rms' ? 'RMS of e_t' : 'PSD of e_t'} ${num(rq.achieved * scale)} ${unit} vs required ${num(rq.required * scale)} ${unit}${rq.worstFrequency !== null ? ` at ${num(rq.worstFrequency)} Hz` : ''} · margin <b data-k="margin" data-raw="${rq.margin}">${num(rq.margin * scale)} ${unit}</b> · band ${num(rq.band[0])}–${num(rq.band[1])} Hz</span></div>`;
  const cal = rq && rq.sources[0];
  const over = cal && !rq.pass && cal.share > 0 && (cal.shrink === null || cal.shrink > 1);
  el.innerHTML = `${verdict}<table class="kv budget"><thead><tr><th>rank</th><th>source</th><th>enters at</th><th>RMS error (rad)</th><th>share of variance</th>${rq ? '<th>share of allowed</th><th>shrink to pass</th>' : ''}</tr></thead><tbody>
    ${[...b.contributions].sort((a, c) => a.rank - c.rank).map((c) => { const s = bySource.get(c.name); return `<tr><td>${c.rank}</td><td>${esc(c.name)}</td><td>${esc(c.at)}</td><td data-raw="${c.rms}">${num(c.rms)}</td><td>${(100 * c.share).toFixed(2)} %</td>${rq ? `<td data-k="allowed-share">${(100 * s.share).toFixed(1)} %</td><td data-k="shrink">${shrinkText(s)}</td>` : ''}</tr>`; }).join('')}
    <tr><th></th><th>total</th><th></th><th data-raw="${b.total.rms}" data-k="total">${num(b.total.rms)}</th><th>100 %</th>${rq ? `<th>${(100 * b.requirement.sources.reduce((a, s) => a + s.share, 0)).toFixed(1)} %</th><th></th>` : ''}</tr></tbody></table>
    ${over ? `<div class="row"><button id="sp-plan" class="primary small">Plan measurements to meet it</button><span class="muted small">the requirement fails; ${cal.shrink === null ? 'even a perfect calibration would not meet it alone (other sources must shrink too), but a better one helps' : `the calibration source alone meets it if it shrinks ÷ ${cal.shrink.toPrecision(3)}`}: open the Plan view on ${esc(stageLabel(stage))} with ${motion.kind === 'speed' ? 'metric bandPower on the violating band (Hz ÷ |v| → cycles/rad)' : 'metric totalPower (a trajectory has no single speed to map Hz to cycles/rad)'}</span></div>` : ''}
    ${b.warnings.map((w) => `<div class="warn small">⚠ ${esc(w)}</div>`).join('')}`;
  if (over) el.querySelector('#sp-plan').onclick = () => openPrefilled(stage.id, motion.kind === 'speed' ? violatingBand(b, opts.requirement).map((f) => f / Math.abs(opts.speed)) : null, opts.points,
    stage.inputs.length === 2 ? { axis: opts.pathAxis, fixed: Number.isFinite(opts.pathFixed) ? opts.pathFixed : null } : {});
  // Stacked cumulative variance: each source's running integral, added up in rank order.
  const order = [...b.contributions].sort((a, c) => c.rank - a.rank);
  const fr = Array.from(b.freq);
  const dfs = fr.map((x, i) => (i + 1 < fr.length ? fr[i + 1] - x : x - fr[i - 1]));
  let base = fr.map(() => 0);
  const layers = order.map((c) => { let acc = 0; const run = fr.map((_, i) => (acc += c.psd[i] * dfs[i] * U2)); base = base.map((v, i) => v + run[i]); return base.slice(); });
  linePlot(root.querySelector('#sp-budget-plot'), {
    id: 'budget-cumulative', title: 'Error budget: stacked cumulative variance', xLabel: 'frequency (Hz)', yLabel: 'variance (µrad²)', xLog: true,
    series: order.map((c, i) => ({ label: c.name, stroke: color(i + 3), fill: `${color(i + 3)}33` })), data: [fr, ...layers],
  });
  return b;
}

// The band (Hz) where e_t breaks the requirement: the requirement's band for an RMS bound; for
// a mask the span of budget frequencies where e_t's PSD is above it (linear interpolation).
function violatingBand(b, rq) {
  const band = b.requirement.band;
  if (rq.kind !== 'mask' || !rq.mask) return band;
  const { freq: mf, psd: mp } = rq.mask;
  const at = (f) => { let k = 1; while (k < mf.length - 1 && mf[k] < f) k++; const t = (f - mf[k - 1]) / (mf[k] - mf[k - 1]); return mp[k - 1] + t * (mp[k] - mp[k - 1]); };
  const bad = Array.from(b.freq).filter((f, i) => f >= Math.max(band[0], mf[0]) && f <= Math.min(band[1], mf[mf.length - 1]) && b.total.psd[i] > at(f));
  return bad.length ? [bad[0], bad[bad.length - 1]] : band;
}
