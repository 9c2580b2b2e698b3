// Kinematics of the optical position sensor (OPS), thesis §4.3–4.4 and appendix D: principal
// cases A–D of the spot (Figure 4.5), the optical gains g11…g22 over the CPA orientation with
// the singular elevations (Figure 4.7), the det(G_opt) map with its singular band (Figure
// 4.8), an alignment data set, the inverse-model fit F̂ with its error on held-out
// orientations, F̂ queried along the principal sweeps beside the true inverse (Figure 4.11),
// and the closed-loop alignment trace.
import { has, quickWorker } from '../compute.js';
import { runJob } from '../jobs.js';
import { ALIGNMENT_SPEC } from '../demos.js';
import { linePlot, heatmap, color, download } from '../plot.js';
import { num } from '../units.js';
import { esc } from '../dom.js';

export const id = 'kinematics';
export const title = 'Kinematics';
export const needs = ['opsDefaultGeometry', 'principalCase', 'gainDeterminantMap', 'simulateAlignmentData', 'fitOpsInverse', 'simulateOpsClosedLoop'];

const HELDOUT = { random: 200, seed: 2 };
// A small step (the loop converges at the rate of F̂'s error: exact kinematics in one step)
// then a ramp (a gain-1 loop lags one step behind); larger steps leave the OPS's capture range.
const LOOP = {
  trajectory: { theta: [...Array.from({ length: 20 }, () => [0.004, 0.002]), ...Array.from({ length: 80 }, (_, k) => [0.004 + (0.296 * (k + 1)) / 80, 0.002 + (0.098 * (k + 1)) / 80])] },
  phi0: [0, 0], gain: 1,
};
const THRESHOLD = 0.3; // |cos φx| below this is the near-singular band (InverseAccuracy)
let study = null;       // the last inverse-model study (kept across re-renders)
let method = 'ols';
let reopened = null;    // {name, identical, maxDiff} of the last reopened inverse-model file
let gains = null;       // the Figure 4.7 curves last drawn (the page's test reads them)
export const lastFigures = () => ({ gains, spiral: study ? study.spiral || null : null });

// Figure 4.7: G_opt over φz* for each φx* of the thesis's grid {0, π/2, π, 3π/2}; the
// singular elevations φx* = π/2, 3π/2 are highlighted.
export const GAIN_PHI_X = [0, 0.5, 1, 1.5].map((k) => k * Math.PI);
const GAIN_N = 73; // φz* in steps of 5°, both ends: the four φz* of the grid are samples
const singularElevation = (px) => Math.abs(Math.cos(px)) < 1e-9;
// Figure 4.11: F̂ queried as the CPA sweeps one turn (φz* at φx* = 0, as cases A and B; φx*
// at φz* = 0, as cases C and D) at a fixed OPS reading along x_ops or y_ops, of three sizes
// (the OPS measurements varied: the pattern grows with the reading). Rows in the near-
// singular band |cos φx| < THRESHOLD are left out: F_opt is unbounded there.
export const SPIRAL = { n: 72, radii: [1e-3, 2e-3, 3e-3] };
export function spiralQuery() {
  const q = { phiZ: [], phiX: [], xOps: [], yOps: [], panel: [], radius: [] };
  [['φz', 'x'], ['φz', 'y'], ['φx', 'x'], ['φx', 'y']].forEach(([swept, along], panel) => {
    for (const r of SPIRAL.radii) for (let k = 0; k < SPIRAL.n; k++) {
      const a = (2 * Math.PI * k) / SPIRAL.n;
      const [pz, px] = swept === 'φz' ? [a, 0] : [0, a];
      if (Math.abs(Math.cos(px)) < THRESHOLD) continue;
      q.phiZ.push(pz); q.phiX.push(px); q.xOps.push(along === 'x' ? r : 0); q.yOps.push(along === 'y' ? r : 0); q.panel.push(panel); q.radius.push(r);
    }
  });
  return q;
}
const SPIRAL_PANELS = ['φz* swept at φx* = 0 (as cases A, B), reading on x_ops', 'φz* swept at φx* = 0 (as cases A, B), reading on y_ops',
  `φx* swept at φz* = 0 (as cases C, D), reading on x_ops; |cos φx*| < ${THRESHOLD} left out`, `φx* swept at φz* = 0 (as cases C, D), reading on y_ops; |cos φx*| < ${THRESHOLD} left out`];

// Largest |a − b| over every number of two results of the same shape (Infinity if they differ
// in shape).
function maxDiff(a, b) {
  if (typeof a === 'number' || typeof b === 'number') return a === b || (Number.isNaN(a) && Number.isNaN(b)) ? 0 : Math.abs(a - b);
  if (a === null || b === null || typeof a !== 'object' || typeof b !== 'object') return a === b ? 0 : Infinity;
  const ka = Object.keys(a), kb = Object.keys(b);
  if (ka.length !== kb.length) return Infinity;
  return ka.reduce((m, k) => Math.max(m, k in b ? maxDiff(a[k], b[k]) : Infinity), 0);
}

export function render(root, app) {
  const missing = needs.filter((n) => !has(n));
  if (missing.length) {
    root.innerHTML = `<section class="card"><h2>Kinematics</h2><p class="muted">Not available in this build: ${missing.map((m) => `<code>${m}</code>`).join(', ')} ${missing.length > 1 ? 'are' : 'is'} not in pkg/cascal.js.</p></section>`;
    return;
  }
  root.innerHTML = `<section class="card"><h2>OPS kinematics (thesis §4.3–4.4, appendix D)</h2><div class="muted small" id="kin-note">default geometry (opsDefaultGeometry)</div></section>
    <section class="card"><div id="kin-cases"></div></section>
    <section class="card"><div class="plot-title">Optical gain G_opt(φ*) over the CPA orientation (thesis eq. 4.8–4.9, Figure 4.7): g11, g12, g21, g22 in m/rad; highlighted: the singular elevations φx* = π/2, 3π/2 where det G_opt = 0</div><div class="quad" id="kin-gains"></div></section>
    <section class="card two"><div id="kin-det"></div><div id="kin-det-line"></div></section>
    <section class="card"><h2>Inverse model F̂(φ) and closed-loop alignment</h2>
      <div class="row"><label>method <select id="kin-method">${['ols', 'gp'].map((m) => `<option ${m === method ? 'selected' : ''}>${m}</option>`).join('')}</select></label>
      <button id="kin-fit" class="primary" data-compute>Fit inverse model</button>
      <span class="muted small">alignment set: ${ALIGNMENT_SPEC.grid.phiZ}×${ALIGNMENT_SPEC.grid.phiX} orientations × ${ALIGNMENT_SPEC.perturbationsPerOrientation} perturbations (seed ${ALIGNMENT_SPEC.seed}); held out: ${HELDOUT.random} random orientations. GP takes several seconds (Cancel in the status bar).</span></div>
      <div id="kin-acc">${study ? '' : '<p class="muted">Not fitted yet.</p>'}</div></section>
    <section class="card two"><div id="kin-data"></div><div id="kin-err"></div></section>
    <section class="card"><div class="plot-title">F̂ queried along the principal sweeps, beside the true inverse F_opt(φ)·reading (•) (thesis §4.4.6, Figure 4.11)</div><div class="quad" id="kin-spiral">${study ? '' : '<p class="muted">Fit the inverse model to draw it.</p>'}</div></section>
    <section class="card"><div id="kin-loop"></div></section>`;
  root.querySelector('#kin-method').onchange = (e) => { method = e.target.value; };
  root.querySelector('#kin-fit').onclick = async () => {
    try {
      const geometry = await quickWorker.call('call', { fn: 'opsDefaultGeometry', args: [] });
      study = await runJob(`Fitting the inverse model (${method})`, (worker) => worker.call('opsInverseStudy', { geometry, spec: ALIGNMENT_SPEC, heldoutSpec: HELDOUT, method, closedLoop: LOOP, spiral: spiralQuery() }));
      reopened = null;
    } catch { return; }
    app.rerender();
  };
  // A render replaced while draw() awaits the engine (the user moved on) leaves its note
  // detached: draw() then stops instead of writing into whatever view is on screen.
  const note = root.querySelector('#kin-note');
  draw(root, () => note.isConnected).catch((e) => { if (note.isConnected) note.innerHTML = `<span class="error">${esc(e.message)}</span>`; });
  if (study) drawStudy(root, study);
}

// Several (x, y) curves on one uPlot scatter: uPlot needs one shared, sorted x.
function scatterData(curves) {
  const all = [];
  curves.forEach((c, k) => c.x.forEach((x, i) => all.push([x, k, c.y[i]])));
  all.sort((a, b) => a[0] - b[0]);
  return [all.map((p) => p[0]), ...curves.map((_, k) => all.map((p) => (p[1] === k ? p[2] : null)))];
}

async function draw(root, live) {
  const call = (fn, ...args) => quickWorker.call('call', { fn, args });
  const geometry = await call('opsDefaultGeometry');
  const cases = [];
  for (const c of ['A', 'B', 'C', 'D']) cases.push(await call('principalCase', geometry, c, 200));
  if (!live()) return;
  const mm = (a) => Array.from(a, (v) => v * 1e3);
  // One small plot per case: A and B (and C and D) trace the same curve with other phases,
  // so on one plot the later case hides the earlier one. Points are coloured per case and the
  // swept angle is named; the first point is marked so the phase shows.
  const box = root.querySelector('#kin-cases');
  box.innerHTML = '<div class="plot-title">Principal cases A–D of the OPS spot</div><div class="quad"></div>';
  const quad = box.querySelector('.quad');
  cases.forEach((p, i) => {
    const el = document.createElement('div');
    quad.appendChild(el);
    const swept = p.phiX.every((v) => v === p.phiX[0]) ? 'φz' : 'φx';
    const name = 'ABCD'[i];
    linePlot(el, {
      id: `ops-case-${name}`, title: `case ${name}: Δθ = (${p.deltaTheta.map((v) => num(v, 2)).join(', ')}) rad, ${swept} swept, winding ${num(p.winding, 3)}`, height: 220,
      xLabel: 'x on the OPS (mm)', yLabel: 'y (mm)',
      series: [{ label: `case ${name}`, stroke: color(i), points: true, size: 3 }, { label: `${swept} = 0`, stroke: '#000', points: true, size: 8 }],
      data: scatterData([{ x: mm(p.x), y: mm(p.y) }, { x: mm(p.x.slice(0, 1)), y: mm(p.y.slice(0, 1)) }]),
    });
  });
  await drawGains(root, geometry, live);
  if (!live()) return;
  const n = 90;
  const phiZ = Array.from({ length: n }, (_, i) => (2 * Math.PI * i) / n);
  const phiX = Array.from({ length: n }, (_, i) => (2 * Math.PI * i) / n);
  const map = await call('gainDeterminantMap', geometry, { phiZ, phiX });
  if (!live()) return;
  // map.det is row-major with φz outer: transpose to rows of φx for the heatmap.
  const vals = new Float64Array(n * n);
  let minAbs = Infinity;
  for (let a = 0; a < n; a++) for (let b = 0; b < n; b++) { const v = map.det[a * n + b]; vals[b * n + a] = v; minAbs = Math.min(minAbs, Math.abs(v)); }
  heatmap(root.querySelector('#kin-det'), { id: 'ops-det', title: 'det(G_opt) over (φz, φx); singular band where it crosses 0', xLabel: 'φz (rad)', yLabel: 'φx (rad)', zLabel: 'det G', x: phiZ, y: phiX, values: vals });
  // The cut at φz = 0: where det crosses zero G_opt is singular and the inverse blows up.
  linePlot(root.querySelector('#kin-det-line'), {
    id: 'ops-det-cut', title: 'det(G_opt) along φx at φz = 0', xLabel: 'φx (rad)', yLabel: 'det G', height: 300,
    series: [{ label: 'det G', stroke: color(0) }, { label: '0', stroke: '#888', dash: [4, 4] }],
    data: [phiX, Array.from({ length: n }, (_, b) => map.det[b]), phiX.map(() => 0)],
  });
  root.querySelector('#kin-note').textContent = `default geometry (opsDefaultGeometry) · principal cases of ${cases[0].x.length} points · det(G_opt) on ${n}×${n} orientations, min |det| = ${num(minAbs)}${map.failures.length ? `, ${map.failures.length} orientations where the ray misses` : ''}`;
}

async function drawGains(root, geometry, live) {
  const phiZ = Array.from({ length: GAIN_N }, (_, i) => (2 * Math.PI * i) / (GAIN_N - 1));
  const phi = GAIN_PHI_X.flatMap((px) => phiZ.map((pz) => [pz, px]));
  const g = await quickWorker.call('opticalGains', { geometry, phi });
  if (!live()) return;
  const box = root.querySelector('#kin-gains');
  const panels = GAIN_PHI_X.map((px, k) => {
    const part = (a) => Array.from(a.slice(k * GAIN_N, (k + 1) * GAIN_N));
    return { phiX: px, phiZ, g11: part(g.g11), g12: part(g.g12), g21: part(g.g21), g22: part(g.g22), det: part(g.det) };
  });
  gains = panels;
  const names = ['0', 'π/2', 'π', '3π/2'];
  panels.forEach((p, k) => {
    const el = document.createElement('div');
    box.appendChild(el);
    const sing = singularElevation(p.phiX);
    if (sing) el.classList.add('singular');
    el.dataset.phiX = p.phiX;
    // line styles of Figure 4.7: g11 solid, g12 dashed, g21 dash-dot, g22 solid
    linePlot(el, {
      id: `ops-gain-${k}`, height: 220, xLabel: 'φz* (rad)', yLabel: 'g (m/rad)',
      title: `φx* = ${names[k]}${sing ? ': singular, det G_opt = 0' : `: det G_opt = ${num(p.det[0], 3)} m²/rad² at φz* = 0`}`,
      // g11 wide and light beneath g22: at φx* = 0 the two are equal and would hide each other
      series: [{ label: 'g11', stroke: 'rgba(31,95,168,0.45)', width: 5 }, { label: 'g12', stroke: color(1), dash: [6, 4], width: 2 }, { label: 'g21', stroke: color(2), dash: [8, 3, 2, 3], width: 2 }, { label: 'g22', stroke: color(3), width: 1.5 }],
      data: [phiZ, p.g11, p.g12, p.g21, p.g22],
    });
  });
}

// Figure 4.11 from the study's spiral queries: per panel Δθ̂ = F̂(φ)·reading (small dots, one
// colour per reading size) and the true inverse (•).
function drawSpiral(root, s) {
  const box = root.querySelector('#kin-spiral');
  box.innerHTML = '';
  const { query: q, prediction, truth } = s.spiral;
  const pm = prediction.mean.data;
  const mrad = (v) => (v === null ? null : v * 1e3);
  SPIRAL_PANELS.forEach((title, panel) => {
    const rows = q.panel.map((p, i) => (p === panel ? i : -1)).filter((i) => i >= 0);
    // the true inverse first, so the estimate's smaller dots are drawn on top of it
    const ok = rows.filter((i) => truth.dthetaZ[i] !== null);
    const curves = [{ x: ok.map((i) => mrad(truth.dthetaZ[i])), y: ok.map((i) => mrad(truth.dthetaX[i])) }, ...SPIRAL.radii.map((r) => {
      const own = rows.filter((i) => q.radius[i] === r);
      return { x: own.map((i) => mrad(pm[2 * i])), y: own.map((i) => mrad(pm[2 * i + 1])) };
    })];
    const el = document.createElement('div');
    box.appendChild(el);
    linePlot(el, {
      id: `ops-spiral-${panel}`, height: 240, title: `${title}`, xLabel: 'Δθ_z (mrad)', yLabel: 'Δθ_x (mrad)',
      series: [{ label: 'true inverse F_opt(φ)·reading (•)', stroke: '#000', points: true, size: 8 }, ...SPIRAL.radii.map((r, k) => ({ label: `F̂ (${s.method}), |reading| ${num(r * 1e3)} mm`, stroke: color(k + 1), points: true, size: 3 }))],
      data: scatterData(curves),
    });
  });
}

function drawStudy(root, s) {
  const a = s.accuracy;
  root.querySelector('#kin-acc').innerHTML = `<table class="kv inverse"><tr><th>method</th><td>${esc(s.method)} (fit ${num(s.fitTimeMs / 1000, 3)} s, ${s.data.phiZ.length} rows)</td></tr>
    <tr><th>relative RMS error, |cos φx| ≥ ${a.threshold}</th><td data-k="rel-well" data-raw="${a.relativeRmsWellConditioned}">${num(a.relativeRmsWellConditioned)} (${a.rowsWellConditioned} rows)</td></tr>
    <tr><th>relative RMS error, near-singular band</th><td data-k="rel-sing" data-raw="${a.relativeRmsNearSingular ?? ''}">${a.relativeRmsNearSingular === null ? '—' : num(a.relativeRmsNearSingular)} (${a.rowsNearSingular} rows)</td></tr>
    <tr><th>closed loop with F̂: RMS / max misalignment</th><td data-k="loop-rms" data-raw="${s.loop.rmsMisalignment}">${num(s.loop.rmsMisalignment)} / ${num(s.loop.maxMisalignment)} rad${s.loop.lost.length ? ` · lost ${s.loop.lost.length} steps` : ''}</td></tr>
    <tr><th>closed loop with exact kinematics</th><td data-raw="${s.exactLoop.rmsMisalignment}">${num(s.exactLoop.rmsMisalignment)} / ${num(s.exactLoop.maxMisalignment)} rad</td></tr>
    ${s.file ? `<tr><th>model file</th><td><button class="small" id="kin-save">Save cascal-ops-inverse.json</button>
      <label class="button small">Open…<input type="file" id="kin-open" accept=".json,application/json" hidden></label>
      <span class="small ${reopened ? (reopened.identical ? 'ok' : 'error') : 'muted'}" data-k="inverse-reopened" data-identical="${reopened ? reopened.identical : ''}">${reopened ? `${esc(reopened.name)}: ${reopened.identical ? 'identical predictions' : `predictions differ by up to ${reopened.maxDiff}`} at the ${s.heldout.phiZ.length} held-out orientations` : `${(s.file.length / 1024).toFixed(0)} KB; OpsInverse.fromJSON reopens it`}</span></td></tr>` : ''}</table>`;
  if (s.file) {
    root.querySelector('#kin-save').onclick = () => download(new Blob([s.file], { type: 'application/json' }), 'cascal-ops-inverse.json');
    root.querySelector('#kin-open').onchange = async (e) => {
      const f = e.target.files[0];
      if (!f) return;
      try {
        // predicted where the study predicted: a file of the same model gives identical numbers
        const r = await quickWorker.call('openModel', { key: `open-inverse-${Date.now()}`, kind: 'inverse', text: await f.text(), xq: s.heldout });
        const d = maxDiff(r.inverse, s.prediction);
        reopened = { name: f.name, identical: d === 0, maxDiff: d };
      } catch (err) {
        reopened = { name: f.name, identical: false, maxDiff: err.message };
      }
      drawStudy(root, s);
    };
  }
  const d = s.data;
  linePlot(root.querySelector('#kin-data'), {
    id: 'ops-alignment', title: 'Alignment data: spot positions on the OPS', xLabel: 'x_ops (mm)', yLabel: 'y_ops (mm)',
    series: [{ label: 'training rows', stroke: color(0), points: true, size: 4 }],
    data: scatterData([{ x: Array.from(d.xOps, (v) => v * 1e3), y: Array.from(d.yOps, (v) => v * 1e3) }]),
  });
  // Per held-out row: |Δθ̂ − Δθ| / |Δθ| against φx; the band |cos φx| < threshold is where
  // G_opt is near singular and the inverse is ill-conditioned.
  const h = s.heldout, p = s.prediction;
  const pm = p.mean.data; // rows (Δθ̂_z, Δθ̂_x)
  const rel = Array.from(h.phiX, (_, i) => Math.hypot(pm[2 * i] - h.dthetaZ[i], pm[2 * i + 1] - h.dthetaX[i]) / Math.hypot(h.dthetaZ[i], h.dthetaX[i]));
  const wrap = (v) => ((v % (2 * Math.PI)) + 2 * Math.PI) % (2 * Math.PI);
  const well = { x: [], y: [] }, sing = { x: [], y: [] };
  Array.from(h.phiX).forEach((px, i) => { const t = Math.abs(Math.cos(px)) >= THRESHOLD ? well : sing; t.x.push(wrap(px)); t.y.push(Math.max(rel[i], 1e-8)); });
  const curves = [well, sing].filter((c) => c.x.length);
  linePlot(root.querySelector('#kin-err'), {
    id: 'ops-inverse-error', title: 'Inverse-model error on held-out orientations', xLabel: 'φx (rad)', yLabel: '|Δθ̂ − Δθ| / |Δθ|', yLog: true,
    series: [{ label: `|cos φx| ≥ ${THRESHOLD}`, stroke: color(0), points: true, size: 4 }, { label: 'near-singular band', stroke: color(1), points: true, size: 4 }].filter((_, k) => [well, sing][k].x.length),
    data: scatterData(curves),
  });
  if (s.spiral) drawSpiral(root, s);
  const steps = Array.from(s.loop.misalignment, (_, i) => i);
  linePlot(root.querySelector('#kin-loop'), {
    id: 'ops-closed-loop', title: 'Closed-loop alignment: misalignment per step', xLabel: 'step', yLabel: 'misalignment (µrad)', yLog: true,
    series: [{ label: `F̂ (${s.method})`, stroke: color(0) }, { label: 'exact kinematics', stroke: color(1), dash: [4, 4] }],
    // µrad: uPlot's log ticks end near 1e-16, and the exact loop reaches rounding (~1e-16 rad).
    data: [steps, Array.from(s.loop.misalignment, (v) => (v > 0 ? v * 1e6 : null)), Array.from(s.exactLoop.misalignment, (v) => (v > 0 ? v * 1e6 : null))],
  });
}
