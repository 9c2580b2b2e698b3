// Kinematics of the optical position sensor (OPS), thesis §5: principal cases A–D of the spot,
// the det(G_opt) map with its singular band, an alignment data set, the inverse-model fit F̂
// with its error on held-out orientations, and the closed-loop alignment trace.
import { has, engine, runJob, ALIGNMENT_SPEC } from '../app.js';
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
  root.innerHTML = `<section class="card"><h2>OPS kinematics</h2><div class="muted small" id="kin-note">default geometry (opsDefaultGeometry)</div></section>
    <section class="card"><div id="kin-cases"></div></section>
    <section class="card two"><div id="kin-det"></div><div id="kin-det-line"></div></section>
    <section class="card"><h2>Inverse model F̂(φ) and closed-loop alignment</h2>
      <div class="row"><label>method <select id="kin-method">${['ols', 'gp'].map((m) => `<option ${m === method ? 'selected' : ''}>${m}</option>`).join('')}</select></label>
      <button id="kin-fit" class="primary" data-compute>Fit inverse model</button>
      <span class="muted small">alignment set: ${ALIGNMENT_SPEC.grid.phiZ}×${ALIGNMENT_SPEC.grid.phiX} orientations × ${ALIGNMENT_SPEC.perturbationsPerOrientation} perturbations (seed ${ALIGNMENT_SPEC.seed}); held out: ${HELDOUT.random} random orientations. GP takes several seconds (Cancel in the status bar).</span></div>
      <div id="kin-acc">${study ? '' : '<p class="muted">Not fitted yet.</p>'}</div></section>
    <section class="card two"><div id="kin-data"></div><div id="kin-err"></div></section>
    <section class="card"><div id="kin-loop"></div></section>`;
  root.querySelector('#kin-method').onchange = (e) => { method = e.target.value; };
  root.querySelector('#kin-fit').onclick = async () => {
    try {
      const geometry = await engine.call('call', { fn: 'opsDefaultGeometry', args: [] });
      study = await runJob(`Fitting the inverse model (${method})`, (eng) => eng.call('opsInverseStudy', { geometry, spec: ALIGNMENT_SPEC, heldoutSpec: HELDOUT, method, closedLoop: LOOP }));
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
  const call = (fn, ...args) => engine.call('call', { fn, args });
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
        const r = await engine.call('openModel', { key: `open-inverse-${Date.now()}`, kind: 'inverse', text: await f.text(), xq: s.heldout });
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
  const steps = Array.from(s.loop.misalignment, (_, i) => i);
  linePlot(root.querySelector('#kin-loop'), {
    id: 'ops-closed-loop', title: 'Closed-loop alignment: misalignment per step', xLabel: 'step', yLabel: 'misalignment (µrad)', yLog: true,
    series: [{ label: `F̂ (${s.method})`, stroke: color(0) }, { label: 'exact kinematics', stroke: color(1), dash: [4, 4] }],
    // µrad: uPlot's log ticks end near 1e-16, and the exact loop reaches rounding (~1e-16 rad).
    data: [steps, Array.from(s.loop.misalignment, (v) => (v > 0 ? v * 1e6 : null)), Array.from(s.exactLoop.misalignment, (v) => (v > 0 ? v * 1e6 : null))],
  });
}
