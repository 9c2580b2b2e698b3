// Hall: two Hall-sensor channels decoded into the rotor angle (thesis App. C.2–C.3). The
// sine channel d1 and cosine channel d2 give the motor phase ψ = atan2(d1, d2) (eq. C.2),
// unwrapped and divided by the number of teeth N the rotor angle φ (eq. C.3). The Lissajous
// figure (d2 on the x-axis, d1 on the y-axis, as in Figure C.3) is drawn before and after the
// core's ellipse correction (hallEllipse: channel offsets, amplitudes and phase error); with a
// reference angle (the Renishaw encoder's φ_ren of App. C.3) the per-tooth error
// η_ψ = ψ_ren − ψ with its mean and 99 % band (Figure C.4, hallToothStats). "Send on" adds φ
// to a loaded data set as the column hall_phi (radians), a stage input for the Data and Model
// views. Every number comes from the core; this module only arranges and draws them.
import { state, set } from '../store.js';
import { coreCall, quickWorker } from '../compute.js';
import { status } from '../jobs.js';
import { tables, loadDataset, stageTargets, updateStage } from '../datasets.js';
import { HALL_ANGLE, HALL_REFERENCES, isHallSignals, hallReference, DEFAULT_TEETH } from '../roles.js';
import { linePlot, color } from '../plot.js';
import { UNITS, unitNames, num } from '../units.js';
import { leaveStartDemo } from '../demos.js';
import { esc } from '../dom.js';

export const id = 'hall';
export const title = 'Hall';
export const needs = ['hallAngle', 'hallEllipse', 'hallToothStats'];

const DEFAULT_BINS = 64; // hallToothStats' default number of phase bins

let selected = null;  // the data set shown (default: the last one with d1, d2)
let cache = null;     // {key, text, result} of the last decoding
let sent = null;      // {dataset, name, stage} after "send on", for the confirmation line
// Shows data set `datasetId`; forgetSent: drop the last "send on" confirmation (a new file).
export function select(datasetId, { forgetSent = false } = {}) { selected = datasetId; if (forgetSent) sent = null; }
// The decoding on screen (the browser test compares it with the Node API).
export const lastDecoding = () => cache?.result ?? null;

const col = (ds, name) => ds.columns.find((c) => c.toLowerCase() === name);
const hallSets = () => state.datasets.filter((d) => isHallSignals(d.columns));

// The view's settings of one file, kept on its data set (so the session and autosave keep
// them): teeth N, ellipse correction, reference column ('' = none; unset = found by name), bins.
function settingsOf(ds) {
  const h = ds.hall || {};
  const reference = h.reference !== undefined && (h.reference === '' || ds.columns.includes(h.reference)) ? h.reference : hallReference(ds.columns) ?? '';
  return { teeth: h.teeth ?? DEFAULT_TEETH, correct: h.correct ?? true, bins: h.bins ?? DEFAULT_BINS, reference };
}
function saveSettings(ds, patch) {
  set({ datasets: state.datasets.map((d) => (d.id === ds.id ? { ...d, hall: { ...(d.hall || {}), ...patch } } : d)) });
}

const wrap = (a) => { const w = a - 2 * Math.PI * Math.round(a / (2 * Math.PI)); return w <= -Math.PI ? w + 2 * Math.PI : w; };

// Both decodings (eq. C.2–C.3 as measured, and after the ellipse correction) and, with a
// reference, the per-tooth error statistics of each; the checkbox picks which one is shown
// in Figure C.4 and sent on.
async function decode(ds, s) {
  const t = tables.get(ds.id);
  const d1 = t.data[col(ds, 'd1')], d2 = t.data[col(ds, 'd2')];
  const out = { dataset: ds.id, rows: ds.rows, teeth: s.teeth, bins: s.bins, reference: s.reference || null };
  out.phiRaw = await coreCall('hallAngle', [d1, d2, s.teeth]);
  try {
    out.ellipse = await coreCall('hallEllipse', [d1, d2]);
    out.phiCorrected = await coreCall('hallAngle', [d1, d2, s.teeth, { correct: true }]);
  } catch (e) { out.ellipseError = e.message; }
  if (s.reference) {
    const ref = t.data[s.reference];
    out.statsRaw = await coreCall('hallToothStats', [out.phiRaw, ref, s.teeth, { bins: s.bins }]);
    if (out.phiCorrected) out.statsCorrected = await coreCall('hallToothStats', [out.phiCorrected, ref, s.teeth, { bins: s.bins }]);
  }
  return out;
}

export function render(root, app) {
  const missing = needs.filter((n) => !app.has(n));
  if (missing.length) {
    root.innerHTML = `<section class="card"><h2>Hall encoder decoding</h2><p class="muted">Not available in this build: ${missing.map((m) => `<code>${m}</code>`).join(', ')} not in pkg/cascal.js.</p></section>`;
    return;
  }
  const sets = hallSets();
  const ds = sets.find((d) => d.id === selected) || sets[sets.length - 1];
  const accepts = `Columns: <code>d1</code> (sine channel), <code>d2</code> (cosine channel), optionally a reference rotor angle named
    ${HALL_REFERENCES.map((r) => `<code>${r}</code>`).join(', ')} (any other column can be picked below, or one can come from a second CSV with the same rows).`;
  if (!ds) {
    root.innerHTML = `<section class="card"><h2>Hall encoder decoding (thesis App. C.2–C.3)</h2>
      <p>Open a CSV of the two Hall channels: the rotor angle φ = unwrap(atan2(d₁, d₂))/N is decoded here and can then be sent on as a stage input.</p>
      <p class="muted small">${accepts}</p>
      <div class="row"><label class="button">Open Hall CSV…<input type="file" id="hall-input" accept=".csv,.txt,text/csv" hidden></label>
      <button class="small" id="hall-demo" data-compute>Demo: simulated Hall signals</button></div></section>`;
    bindOpen(root, app);
    root.querySelector('#hall-demo').onclick = async () => { try { await app.loadDemo('hall'); } catch { /* shown */ } app.rerender(); };
    return;
  }
  selected = ds.id;
  const s = settingsOf(ds);
  const others = ds.columns.filter((c) => !['d1', 'd2', HALL_ANGLE].includes(c.toLowerCase()));
  const refUnit = s.reference ? ds.units[s.reference] || 'rad' : 'rad';
  const sameRows = state.datasets.filter((d) => d.rows === ds.rows);
  root.innerHTML = `
    <section class="card"><h2>Hall encoder decoding (thesis App. C.2–C.3)</h2>
      <div class="row">
        ${sets.length > 1 ? `<label>file <select id="hall-file">${sets.map((d) => `<option value="${esc(d.id)}" ${d.id === ds.id ? 'selected' : ''}>${esc(d.name)}</option>`).join('')}</select></label>` : `<b>${esc(ds.name)}</b>`}
        <span class="muted">${ds.rows} samples</span>
        <label class="button small">Open Hall CSV…<input type="file" id="hall-input" accept=".csv,.txt,text/csv" hidden></label>
      </div>
      <div class="row">
        <label title="N of eq. C.3: the motor phase turns once per rotor tooth">teeth N <input id="hall-teeth" type="number" min="1" step="1" value="${s.teeth}" class="w5"></label>
        <label title="hallAngle(d1, d2, N, {correct: true}): removes the fitted offsets, amplitudes and phase error first"><input id="hall-correct" type="checkbox" ${s.correct ? 'checked' : ''}> ellipse correction</label>
        <label>reference φ_ren <select id="hall-ref"><option value="">— none</option>${others.map((c) => `<option ${c === s.reference ? 'selected' : ''}>${esc(c)}</option>`).join('')}</select></label>
        <label>in <select id="hall-ref-unit" ${s.reference ? '' : 'disabled'}>${unitNames.map((u) => `<option value="${u}" ${u === refUnit ? 'selected' : ''}>${UNITS[u].label}</option>`).join('')}</select></label>
        <label class="button small">Reference from a second CSV…<input type="file" id="hall-ref-input" accept=".csv,.txt,text/csv" hidden></label>
        <label title="phase bins of Figure C.4">bins <input id="hall-bins" type="number" min="1" step="1" value="${s.bins}" class="w5"></label>
      </div>
      <div class="muted small">ψ = atan2(d₁, d₂) (eq. C.2), φ = unwrap(ψ)/N (eq. C.3); default N = ${DEFAULT_TEETH} as simulateCpa (the single-axis CPA of App. C.1 has 131 teeth). ${accepts}</div>
      <div id="hall-error" class="error" hidden></div>
    </section>
    <section class="card"><h2>Lissajous ellipse <span class="muted">hallEllipse(d1, d2): d₂ = o₂ + A₂ cos ψ, d₁ = o₁ + A₁ sin(ψ + δ)</span></h2>
      <div id="hall-numbers" class="muted">decoding…</div></section>
    <section class="card two"><div id="hall-liss-raw" class="square-plot"></div><div id="hall-liss-corr" class="square-plot"></div></section>
    <section class="card"><h2>Send the decoded angle on as a stage input</h2>
      <div class="row">
        <label>add <code>${HALL_ANGLE}</code> (rad, <span data-k="which">${s.correct ? 'ellipse-corrected' : 'as measured'}</span>) to
          <select id="hall-target">${sameRows.map((d) => `<option value="${esc(d.id)}" ${d.id === ds.id ? 'selected' : ''}>${esc(d.name)}${d.id === ds.id ? ' (this file)' : ''}</option>`).join('')}</select></label>
        <button id="hall-send" class="primary" data-compute>Send on as stage input</button>
      </div>
      <div class="muted small">The file gains the column <code>${HALL_ANGLE}</code> (replaced if it has one already). In this file it becomes a stage's input against the reference
        (${s.reference ? `<code>${esc(s.reference)}</code>` : 'none chosen: map the target in the Data view'}), or, as a later stage, against the readings of the sensor above by name;
        in another file with the same ${ds.rows} rows pick it as an input in the Data view.</div>
      <div id="hall-sent">${sent ? sentHtml() : ''}</div>
    </section>
    <section class="card two"><div id="hall-signals"></div><div id="hall-angle"></div></section>
    <section class="card two"><div id="hall-tooth"></div><div id="hall-teeth-mean"></div></section>`;
  bindOpen(root, app);
  const q = (sel) => root.querySelector(sel);
  if (q('#hall-file')) q('#hall-file').onchange = (e) => { selected = e.target.value; sent = null; app.rerender(); };
  q('#hall-teeth').onchange = (e) => {
    const n = Number(e.target.value);
    if (!(Number.isInteger(n) && n >= 1)) { showError(root, `teeth: a whole number of rotor teeth ≥ 1, found "${e.target.value}"`); return; }
    saveSettings(ds, { teeth: n });
  };
  q('#hall-bins').onchange = (e) => {
    const n = Number(e.target.value);
    if (!(Number.isInteger(n) && n >= 1)) { showError(root, `bins: a whole number ≥ 1, found "${e.target.value}"`); return; }
    saveSettings(ds, { bins: n });
  };
  q('#hall-correct').onchange = (e) => saveSettings(ds, { correct: e.target.checked });
  q('#hall-ref').onchange = (e) => saveSettings(ds, { reference: e.target.value });
  q('#hall-ref-unit').onchange = async (e) => {
    try { await loadDataset(ds.name, ds.text, { ...ds.units, [s.reference]: e.target.value }, { replaceId: ds.id }); } catch (err) { status(err.message, 'error'); }
  };
  q('#hall-ref-input').onchange = async (e) => {
    const f = e.target.files[0];
    e.target.value = '';
    if (!f) return;
    try { await addReferenceFile(ds, f.name, await f.text()); } catch (err) { status(err.message, 'error'); showError(root, err.message); }
  };
  q('#hall-send').onclick = async () => {
    const r = lastDecoding();
    const phi = r && (s.correct && r.phiCorrected ? r.phiCorrected : r.phiRaw);
    const target = state.datasets.find((d) => d.id === q('#hall-target').value);
    if (!phi || !target) return;
    try { await sendOn(target, phi, s.teeth, app); } catch (err) { status(err.message, 'error'); showError(root, err.message); return; }
    app.rerender();
  };
  q('#hall-sent').querySelectorAll('[data-go]').forEach((b) => { b.onclick = () => set({ view: b.dataset.go }); });

  const key = JSON.stringify([ds.id, ds.units, s.teeth, s.bins, s.reference]);
  // this render's element: after a view switch the root holds another view (or none)
  const numbers = q('#hall-numbers');
  const live = () => !!numbers && numbers.isConnected;
  const show = (result) => { if (live()) draw(root, ds, s, result); };
  if (cache && cache.key === key && cache.text === ds.text) { show(cache.result); return; }
  decode(ds, s).then((result) => { cache = { key, text: ds.text, result }; show(result); })
    .catch((e) => { if (live()) { numbers.textContent = ''; showError(root, e.message); } });
}

function showError(root, message) {
  const el = root.querySelector('#hall-error');
  if (!el) return;
  el.textContent = message;
  el.hidden = false;
}

function bindOpen(root, app) {
  const input = root.querySelector('#hall-input');
  input.onchange = async () => {
    const f = input.files[0];
    input.value = '';
    if (!f) return;
    leaveStartDemo();
    try {
      const d = await app.openText(f.name, await f.text(), {});
      if (isHallSignals(d.columns)) { selected = d.id; sent = null; } else status(`${f.name}: no columns d1 and d2 (the Hall channels); opened in the Data view`, 'error');
    } catch { /* shown */ }
    app.rerender();
  };
}

function sentHtml() {
  const ds = state.datasets.find((d) => d.id === sent.dataset);
  const stage = state.stages.find((x) => x.dataset === sent.dataset && x.inputs.includes(HALL_ANGLE));
  const k = stage ? state.stages.indexOf(stage) : -1;
  return `<div class="ok small" data-k="sent">${esc(HALL_ANGLE)} added to ${esc(ds ? ds.name : '?')}${stage ? `: stage ${k} has input ${esc(HALL_ANGLE)} → ${esc(stageTargets(stage).join(', '))}` : ': pick it as an input in the Data view'}.
    <button class="small" data-go="data">Data view</button> <button class="small" data-go="model">Model view</button></div>`;
}

// The column `name` appended to CSV text, keeping every cell of the file as written: the
// delimiter is the header's most frequent of tab, ';', ',' (the core's parser's rule, ties to
// ','); blank lines stay. A column of that name is replaced when it is the last one (a second
// send); elsewhere it is an error.
export function withColumn(text, name, values) {
  const eol = /\r\n/.test(text) ? '\r\n' : '\n';
  const lines = text.split(/\r?\n/);
  const h = lines.findIndex((l) => l.trim() !== '');
  if (h < 0) throw new Error('the file is empty');
  const count = (c) => lines[h].split(c).length - 1;
  const delim = [['\t', count('\t')], [';', count(';')], [',', count(',')]].reduce((a, b) => (b[1] >= a[1] ? b : a))[0];
  const cells = lines[h].split(delim).map((c) => c.trim().replace(/^"(.*)"$/, '$1').toLowerCase());
  const at = cells.indexOf(name.toLowerCase());
  if (at >= 0 && at !== cells.length - 1) throw new Error(`${name}: already a column of this file (not the last one): rename it first`);
  const strip = at >= 0 ? (l) => l.slice(0, l.lastIndexOf(delim)) : (l) => l;
  const records = lines.map((l, i) => (i > h && l.trim() !== '' ? i : -1)).filter((i) => i >= 0);
  if (records.length !== values.length) throw new Error(`${name}: the file has ${records.length} data lines, the angle ${values.length} samples (quoted line breaks are not supported here)`);
  const out = lines.slice();
  out[h] = `${strip(lines[h])}${delim}${name}`;
  records.forEach((i, k) => { out[i] = `${strip(lines[i])}${delim}${String(values[k])}`; });
  return out.join(eol);
}

// A stage made here takes the decoding's tooth count and the core's one-angle encoder preset
// (periodic 2π/N × periodic 2π, the §4.5 stage-1 product on a single angle).
async function sendOn(target, phi, teeth, app) {
  const text = withColumn(target.text, HALL_ANGLE, phi);
  const units = { ...target.units, [HALL_ANGLE]: 'rad' };
  const before = new Set(state.stages.map((x) => x.id));
  await loadDataset(target.name, text, units, { replaceId: target.id });
  sent = { dataset: target.id };
  let stage = state.stages.find((x) => x.dataset === target.id && x.inputs.includes(HALL_ANGLE));
  if (stage && !before.has(stage.id)) {
    updateStage(stage.id, { teeth, ...(await app.presetFor({ ...stage, teeth, preset: 'encoder' }, 1)) });
    stage = state.stages.find((x) => x.id === stage.id);
  }
  status(`${HALL_ANGLE} (${phi.length} samples, rad) added to ${target.name}${stage ? `: stage ${state.stages.indexOf(stage)} input` : ''}`, 'ok');
}

// A reference angle from a second CSV (the same number of rows): its column named like a
// reference (HALL_REFERENCES), or its only column, is added to the Hall file.
async function addReferenceFile(ds, name, text) {
  const t = await quickWorker.call('parseCsv', { text, name, units: {} });
  const c = hallReference(t.columns) ?? (t.columns.length === 1 ? t.columns[0] : null);
  if (!c) throw new Error(`${name}: no reference column (named ${HALL_REFERENCES.join(', ')}, or a file of one column); found ${t.columns.join(', ')}`);
  if (t.rows !== ds.rows) throw new Error(`${name}: ${t.rows} rows, the Hall file ${ds.name} has ${ds.rows}`);
  if (ds.columns.some((x) => x.toLowerCase() === c.toLowerCase())) throw new Error(`${name}: ${ds.name} has a column ${c} already`);
  await loadDataset(ds.name, withColumn(ds.text, c, t.data[c]), ds.units, { replaceId: ds.id });
  const fresh = state.datasets.find((d) => d.id === ds.id);
  saveSettings(fresh, { reference: c });
  status(`${c} from ${name} added to ${ds.name} as the reference angle`, 'ok');
}

// Several (x, y) curves on one uPlot chart: uPlot needs one shared ascending x, so the
// samples and curve points are merged and sorted (nulls elsewhere).
function scatterData(curves) {
  const all = [];
  curves.forEach((c, k) => { for (let i = 0; i < c.x.length; i++) all.push([c.x[i], k, c.y[i]]); });
  all.sort((a, b) => a[0] - b[0]);
  return [all.map((p) => p[0]), ...curves.map((_, k) => all.map((p) => (p[1] === k ? p[2] : null)))];
}

// A closed curve (u(t), v(t)) as its two arcs over ascending u: t from π to 0 and from −π to 0.
function arcs(fu, fv, n = 181) {
  const ts = Array.from({ length: n }, (_, i) => Math.PI * (1 - i / (n - 1)));
  return [{ x: ts.map(fu), y: ts.map(fv) }, { x: ts.map((t) => fu(-t)), y: ts.map((t) => fv(-t)) }];
}

const fmt = (v) => (Number.isFinite(v) ? Number(v.toPrecision(6)).toString() : String(v));

function draw(root, ds, s, r) {
  const q = (sel) => root.querySelector(sel);
  const t = tables.get(ds.id);
  const d1 = t.data[col(ds, 'd1')], d2 = t.data[col(ds, 'd2')];
  const n = d1.length;
  const e = r.ellipse;
  const stats = s.correct && r.statsCorrected ? r.statsCorrected : r.statsRaw;
  const phi = s.correct && r.phiCorrected ? r.phiCorrected : r.phiRaw;
  const turns = (phi[n - 1] - phi[0]) / (2 * Math.PI);
  const row = (k, sym, name, unit) => `<tr><th>${sym}</th><td data-k="${k}" data-value="${e[k]}">${fmt(e[k])}${unit}</td><td class="muted">${name}</td></tr>`;
  const rms = (st) => (st ? `${num(st.rms, 4)} rad (motor phase) = ${num((st.rms / s.teeth) * 1e6, 4)} µrad of rotor angle` : '—');
  q('#hall-numbers').innerHTML = `${e ? `<table class="kv"><tbody>
      ${row('offsetSin', 'o₁', 'offset of d₁ (sine channel)', '')}
      ${row('offsetCos', 'o₂', 'offset of d₂ (cosine channel)', '')}
      ${row('amplitudeSin', 'A₁', 'amplitude of d₁', '')}
      ${row('amplitudeCos', 'A₂', 'amplitude of d₂', '')}
      ${row('phase', 'δ', 'phase error of d₁ against d₂', ' rad')}
    </tbody></table>` : `<div class="error">ellipse fit: ${esc(r.ellipseError)}</div>`}
    <table class="kv"><tbody>
      <tr><th>decoded</th><td data-k="decoded">φ over ${n} samples: ${fmt(phi[0])} → ${fmt(phi[n - 1])} rad (${num(turns, 4)} turns, ${num(turns * s.teeth, 4)} tooth periods), ${s.correct && r.phiCorrected ? 'ellipse-corrected' : 'as measured'}</td></tr>
      ${r.reference ? `<tr><th>RMS η_ψ</th><td data-k="rms">as measured ${rms(r.statsRaw)}; ellipse-corrected ${rms(r.statsCorrected)}</td></tr>` : '<tr><th>η_ψ</th><td class="muted">no reference angle: choose one above for Figure C.4</td></tr>'}
    </tbody></table>`;

  // Lissajous figure before the correction (Figure C.3: d2 on x, d1 on y) with the fitted ellipse.
  // The curves are drawn as dense points: uPlot draws every series' points after all lines,
  // so a line under the samples would be hidden.
  // Equal axis ranges on a square plot, so a circle looks round.
  const extent = (xs, ys, c) => { let m = 0; for (let i = 0; i < xs.length; i++) m = Math.max(m, Math.abs(xs[i] - c[0]), Math.abs(ys[i] - c[1])); return m * 1.08; };
  const centre = e ? [e.offsetCos, e.offsetSin] : [0, 0];
  const R = extent(d2, d1, centre);
  const curves = [{ x: d2, y: d1 }];
  if (e) curves.push(...arcs((a) => e.offsetCos + e.amplitudeCos * Math.cos(a), (a) => e.offsetSin + e.amplitudeSin * Math.sin(a + e.phase)));
  linePlot(q('#hall-liss-raw'), {
    id: 'hall-lissajous', title: 'Lissajous figure as measured (Figure C.3)', height: 380, maxPoints: 8000,
    xLabel: 'd₂ (cosine channel)', yLabel: 'd₁ (sine channel)', xRange: [centre[0] - R, centre[0] + R], yRange: [centre[1] - R, centre[1] + R],
    series: [{ label: 'samples', stroke: '#8fb0d6', points: true, size: 4 }, ...(e ? [{ label: 'fitted ellipse, upper half', stroke: color(1), points: true, size: 2 }, { label: 'lower half', stroke: color(1), points: true, size: 2 }] : [])],
    data: scatterData(curves),
  });
  if (e) {
    // The corrected channels: cos ψ̂ = (d₂ − o₂)/A₂, sin ψ̂ = ((d₁ − o₁)/A₁ − cos ψ̂ sin δ)/cos δ
    // (the core's EllipseCorrection::phase_of), on the unit circle when the ellipse fits.
    const cs = Float64Array.from(d2, (v) => (v - e.offsetCos) / e.amplitudeCos);
    const sn = Float64Array.from(d1, (v, i) => ((v - e.offsetSin) / e.amplitudeSin - cs[i] * Math.sin(e.phase)) / Math.cos(e.phase));
    linePlot(q('#hall-liss-corr'), {
      id: 'hall-lissajous-corrected', title: 'Lissajous figure after the ellipse correction', height: 380, maxPoints: 8000,
      xLabel: 'cos ψ̂ = (d₂ − o₂)/A₂', yLabel: 'sin ψ̂', xRange: [-1.25, 1.25], yRange: [-1.25, 1.25],
      series: [{ label: 'corrected samples', stroke: '#98cfa2', points: true, size: 4 }, { label: 'unit circle, upper half', stroke: color(1), points: true, size: 2 }, { label: 'lower half', stroke: color(1), points: true, size: 2 }],
      data: scatterData([{ x: cs, y: sn }, ...arcs(Math.cos, Math.sin)]),
    });
  } else q('#hall-liss-corr').innerHTML = '<p class="muted">No corrected figure: the ellipse fit failed.</p>';

  const k = Array.from({ length: n }, (_, i) => i);
  linePlot(q('#hall-signals'), {
    id: 'hall-signals', title: 'Hall signals d₁, d₂ (Figure C.3)', height: 260,
    xLabel: 'sample k', yLabel: 'differential flux density', series: [{ label: 'd₁ (sine)', stroke: color(0) }, { label: 'd₂ (cosine)', stroke: color(1) }],
    data: [k, Array.from(d1), Array.from(d2)],
  });
  const ref = r.reference ? t.data[r.reference] : null;
  linePlot(q('#hall-angle'), {
    id: 'hall-angle', title: `Rotor angle φ = unwrap(ψ)/N (eq. C.3), N = ${s.teeth}`, height: 260,
    xLabel: 'sample k', yLabel: 'rotor angle (rad)',
    series: [{ label: `φ (${HALL_ANGLE})`, stroke: color(0) }, ...(ref ? [{ label: `φ_ren (${r.reference})`, stroke: color(1), dash: [6, 4] }] : [])],
    data: [k, Array.from(phi), ...(ref ? [Array.from(ref)] : [])],
  });

  if (!stats) {
    q('#hall-tooth').innerHTML = `<p class="muted">Figure C.4 (η_ψ against ψ, its mean and 99 % band) needs a reference angle: choose a column or a second CSV above.</p>`;
    q('#hall-teeth-mean').innerHTML = '';
    return;
  }
  // Figure C.4: η_ψ = wrap(N φ_ren − N φ) of every sample against its Hall motor phase
  // ψ = wrap(N φ) (as hallToothStats bins them), the per-bin mean (—) and 99 % band (- -).
  const N = s.teeth;
  const psi = Float64Array.from(phi, (p) => wrap(N * p));
  const eta = Float64Array.from(phi, (p, i) => wrap(N * ref[i] - N * p));
  const [x, samples, mean, lower, upper] = scatterData([{ x: psi, y: eta }, { x: stats.psi, y: stats.mean }, { x: stats.psi, y: stats.lower }, { x: stats.psi, y: stats.upper }]);
  linePlot(q('#hall-tooth'), {
    id: 'hall-tooth-error', title: `Per-tooth error η_ψ = ψ_ren − ψ (Figure C.4), ${s.correct && r.statsCorrected ? 'ellipse-corrected' : 'as measured'}`, height: 300, maxPoints: 8000,
    xLabel: 'Hall motor phase ψ (rad)', yLabel: 'η_ψ (rad, motor phase)',
    series: [{ label: 'samples', stroke: '#9db6d3', points: true, size: 2 }, { label: 'mean', stroke: color(1), width: 2 }, { label: '99 % band, 0.5 %', stroke: color(1), dash: [5, 4] }, { label: '99.5 %', stroke: color(1), dash: [5, 4] }],
    data: [x, samples, mean, lower, upper],
  });
  const teeth = Array.from({ length: N }, (_, i) => i);
  linePlot(q('#hall-teeth-mean'), {
    id: 'hall-teeth-mean', title: 'Mean η_ψ of each tooth (hallToothStats toothMean)', height: 300,
    xLabel: 'tooth', yLabel: 'mean η_ψ (rad, motor phase)',
    series: [{ label: 'as measured', stroke: color(0), points: true, size: 7 }, ...(r.statsCorrected ? [{ label: 'ellipse-corrected', stroke: color(2), points: true, size: 7 }] : [])],
    data: [teeth, r.statsRaw.toothMean, ...(r.statsCorrected ? [r.statsCorrected.toothMean] : [])],
  });
}
