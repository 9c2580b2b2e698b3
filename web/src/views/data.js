// Data: open CSVs (picker, drag-and-drop, demos), preview, column roles and units.
import { state, set } from '../store.js';
import { quickWorker } from '../compute.js';
import { status } from '../jobs.js';
import { loadDataset, tables, updateStage, stageTargets, columnUnit } from '../datasets.js';
import { axisName, isHallSignals, HALL_ANGLE } from '../roles.js';
import { overviewSeries } from '../thin.js';
import { UNITS, unitNames, num, label } from '../units.js';
import { linePlot } from '../plot.js';
import { DEMOS, startDemo, leaveStartDemo } from '../demos.js';
import { esc } from '../dom.js';
import { offerHtml, bindOffers } from './sweeps.js';

export const id = 'data';
export const title = 'Data';

let lastError = null;

// Files opened here; a file of Hall signals (d1, d2, not yet decoded) opens the Hall view.
// When none of them opens, the start-up demo comes back (the error stays on screen).
async function openFiles(files, app) {
  const demo = startDemo.shown ? { tables: new Map(tables), state: Object.fromEntries(['datasets', 'stages', 'fits', 'previousFits', 'cascade', 'truth'].map((k) => [k, state[k]])) } : null;
  leaveStartDemo();
  let hall = null, opened = 0;
  for (const f of files) {
    try {
      const d = await openText(f.name, await f.text(), {});
      opened += 1;
      if (isHallSignals(d.columns) && !d.columns.some((c) => c.toLowerCase() === HALL_ANGLE)) hall = d;
    } catch { /* shown */ }
  }
  if (demo && !opened) {
    for (const [k, v] of demo.tables) tables.set(k, v);
    startDemo.shown = true;
    set(demo.state);
  }
  if (hall) app.openHall(hall.id); else app.rerender();
}

export async function openText(name, text, units) {
  try {
    const d = await loadDataset(name, text, units);
    lastError = null;
    status(`${name}: ${d.rows} rows, ${d.columns.length} columns`, 'ok');
    return d;
  } catch (e) {
    lastError = e.message;
    status(e.message, 'error');
    throw e;
  }
}

export function render(root, app) {
  root.innerHTML = `
    <section class="card">
      ${startDemo.shown ? `<div id="start-prompt" class="prompt">This is the bench demo (encoder <code>y2</code> against the reference <code>y3</code>), fitted on opening: see Fit and Calibration.
        <b>Open your CSV</b> to calibrate your own sensor; it replaces the demo.</div>` : ''}
      <h2>Open data</h2>
      <div class="row">
        <label class="button">Open CSV…<input type="file" id="csv-input" accept=".csv,.txt,text/csv" multiple hidden></label>
        <span class="muted">or drop files anywhere on this view · nothing leaves this machine</span>
      </div>
      <div class="row">
        <span>Demos:</span>
        ${DEMOS.map((d) => `<button class="small" data-demo="${d.id}" data-compute ${d.available() ? '' : 'data-off disabled'} title="${esc(d.note())}">${esc(d.label)}</button>`).join('')}
      </div>
      <div class="muted small">${DEMOS.filter((d) => !d.available()).map((d) => `${esc(d.label)}: ${esc(d.note())}`).join(' · ')}</div>
      <div id="data-error" class="error" ${lastError ? '' : 'hidden'}>${esc(lastError || '')}</div>
    </section>
    <div id="datasets"></div>`;
  const input = root.querySelector('#csv-input');
  input.onchange = async () => {
    const files = [...input.files];
    input.value = '';
    await openFiles(files, app);
  };
  root.ondragover = (e) => { e.preventDefault(); root.classList.add('drop'); };
  root.ondragleave = () => root.classList.remove('drop');
  root.ondrop = async (e) => {
    e.preventDefault();
    root.classList.remove('drop');
    await openFiles([...e.dataTransfer.files], app);
  };
  root.querySelectorAll('[data-demo]').forEach((b) => {
    b.onclick = async () => {
      leaveStartDemo();
      try { await app.loadDemo(b.dataset.demo); } catch { /* shown */ }
      app.rerender();
    };
  });
  const list = root.querySelector('#datasets');
  for (const ds of state.datasets) list.appendChild(datasetCard(ds, app));
}

function datasetCard(ds, app) {
  const card = document.createElement('section');
  card.className = 'card';
  const t = tables.get(ds.id);
  const stage = state.stages.find((s) => s.dataset === ds.id);
  const units = Object.fromEntries(ds.columns.map((c) => [c, columnUnit(ds, t, c)]));
  const preview = Math.min(ds.rows, 12);
  const colOpts = (sel, allowNone) => (allowNone ? `<option value="">—</option>` : '') + ds.columns.map((c) => `<option ${c === sel ? 'selected' : ''}>${esc(c)}</option>`).join('');
  // A unit from the file is shown as it is written (the values are converted from it); a
  // column without one gets the angle-unit choice.
  const unitCell = (c) => {
    const u = units[c];
    if (!u.fixed) return `<select data-unit="${esc(c)}">${unitNames.map((n) => `<option value="${n}" ${n === u.pageUnit ? 'selected' : ''}>${UNITS[n].label}</option>`).join('')}</select>`;
    const what = t.timeColumn === c ? 'time' : ['angle', 'other'].includes(u.quantity) ? '' : u.quantity.replace(/[A-Z]/g, (m) => ` ${m.toLowerCase()}`);
    return `<span class="unit" data-unit-fixed="${esc(c)}" title="from the file">${what ? `${esc(what)}, ` : ''}${esc(u.label)}</span>`;
  };
  card.innerHTML = `
    <h2>${esc(ds.name)} <span class="muted">${ds.rows} rows × ${ds.columns.length} columns</span></h2>
    ${(ds.warnings || []).map((w) => `<div class="warn small">${esc(w)}</div>`).join('')}
    ${layoutHtml(t)}
    ${isHallSignals(ds.columns) ? `<div class="row" data-k="hall">${stage ? `Hall signals with their decoded angle <code>${HALL_ANGLE}</code>.` : 'Hall encoder signals <code>d1</code>, <code>d2</code> (thesis App. C.2): decoded to the rotor angle in the Hall view, then sent on as a stage input.'}
      <button class="small" data-k="hall-open">Hall view</button></div>` : ''}
    ${offerHtml(ds)}
    ${stage ? rolesHtml(stage, colOpts) : ''}
    <div class="table-wrap"><table class="preview">
      <thead><tr>${ds.columns.map((c) => `<th>${esc(c)}<br>${unitCell(c)}</th>`).join('')}</tr></thead>
      <tbody>${Array.from({ length: preview }, (_, i) => `<tr>${ds.columns.map((c) => `<td>${num(t.data[c][i] / units[c].factor, 8)}</td>`).join('')}</tr>`).join('')}</tbody>
    </table></div>
    <div class="muted small">Showing ${preview} of ${ds.rows} rows, in the file's units; the engine receives radians (all ${ds.rows} rows; plots of more than 4000 points are thinned for drawing only).</div>
    ${stage ? '<div data-k="overview"></div>' : ''}`;
  // The overview plot is drawn after the card is on screen (a large file's preview first).
  if (stage) {
    const el = card.querySelector('[data-k="overview"]');
    setTimeout(() => { if (el.isConnected) overview(el, ds, stage, t); }, 0);
  }
  bindOffers(card, app);
  const hallOpen = card.querySelector('[data-k="hall-open"]');
  if (hallOpen) hallOpen.onclick = () => app.openHall(ds.id);
  card.querySelectorAll('[data-unit]').forEach((sel) => {
    sel.onchange = async () => {
      const chosen = { ...ds.units, [sel.dataset.unit]: sel.value };
      try { await loadDataset(ds.name, ds.text, chosen, { replaceId: ds.id }); status(`${ds.name}: ${sel.dataset.unit} in ${UNITS[sel.value].label}`, 'ok'); } catch (e) { status(e.message, 'error'); }
      app.rerender();
    };
  });
  if (stage) {
    const get = (r) => card.querySelector(`[data-role="${r}"]`)?.value || '';
    const k = state.stages.indexOf(stage);
    card.querySelectorAll('[data-role]').forEach((sel) => {
      sel.onchange = async () => {
        const inputs = [get('in0'), get('in1')].filter(Boolean);
        const targets = [get('t0'), get('t1')].filter(Boolean);
        const m = get('mean');
        const meanDim = m === 'zero' ? null : Math.min(Number(m.slice(5)), inputs.length - 1);
        const patch = { inputs, targets, target: targets[0], meanDim, guessed: false };
        // A later stage's targets mapped by hand stop following the stage above by name.
        if (k > 0 && /^t/.test(sel.dataset.role)) patch.chain = 'manual';
        if (inputs.length !== stage.inputs.length) Object.assign(patch, await app.presetFor(stage, inputs.length));
        updateStage(stage.id, patch);
        app.rerender();
      };
    });
    const follow = card.querySelector('[data-k="follow"]');
    if (follow) follow.onclick = () => { updateStage(stage.id, { chain: 'auto' }); app.rerender(); };
  }
  return card;
}

// How the file was read, when it is not a plain CSV: delimiter, decimal comma, the header's
// line, and the metadata block above it (key → value; free text in one cell).
function layoutHtml(t) {
  if (!t) return '';
  const meta = t.metadata || [];
  const names = { ',': 'comma', ';': 'semicolon', '\t': 'tab' };
  const notes = [];
  if (t.delimiter && t.delimiter !== ',') notes.push(`${names[t.delimiter] || esc(t.delimiter)}-separated`);
  if (t.decimal === ',') notes.push('decimal comma');
  if (t.headerLine > 1) notes.push(`header on line ${t.headerLine}`);
  if (t.timeColumn) notes.push(`time column <code>${esc(t.timeColumn)}</code> (s)`);
  const rows = meta.map(([k, v]) => (k ? `<tr><th>${esc(k)}</th><td>${esc(v)}</td></tr>` : `<tr><td colspan="2">${esc(v)}</td></tr>`)).join('');
  return `${notes.length ? `<div class="muted small" data-k="layout-read">Read as ${notes.join(', ')}.</div>` : ''}
    ${meta.length ? `<details data-k="metadata"><summary>Metadata: ${meta.length} line${meta.length > 1 ? 's' : ''} above the header</summary>
      <div class="table-wrap"><table class="kv">${rows}</table></div></details>` : ''}`;
}

// Roles of a stage: its inputs (1–2 sensor angles), its targets — stage 0: one reference
// reading per output axis (theo_z, theo_x); a later stage: the readings of the sensor above,
// as many columns as the stage above has inputs (followed by name unless mapped by hand) —
// and its mean.
function rolesHtml(stage, colOpts) {
  const k = state.stages.indexOf(stage);
  const above = k > 0 ? state.stages[k - 1] : null;
  const targets = stageTargets(stage);
  const tLabel = (i) => (k === 0 ? `Target, axis ${i + 1}${i ? ' (optional)' : ''} (reference reading)` : `Reference ${i + 1}${above ? `: reading of ${esc(above.inputs[i] ?? '—')}` : ''}`);
  const chainNote = k === 0 ? `<span class="muted small" data-k="axes">${targets.length} output ax${targets.length > 1 ? 'es' : 'is'}: ${targets.map((t) => `${esc(axisName(t))} (${esc(t)})`).join(', ')}; one cascade each</span>`
    : stage.chain === 'manual' ? `<span class="muted small" data-k="chain">mapped by hand <button class="small" data-k="follow">follow stage ${k - 1} by name</button></span>`
    : stage.chained ? `<span class="ok small" data-k="chain">chained: the readings of stage ${k - 1}'s inputs (${esc(above.inputs.join(', '))}), by name</span>`
    : `<span class="warn small" data-k="chain">stage ${k - 1}'s inputs (${esc(above.inputs.join(', '))}) are not all columns here: map the reference by hand</span>`;
  return `<div class="grid roles" data-stage="${k}">
      <div class="span">Stage <b>${k}</b> · layout <b data-k="layout">${esc(stage.layout)}</b>${stage.guessed ? ' <span class="warn">(guessed: check the roles)</span>' : ''} · ${chainNote}</div>
      <label>Input 1 (sensor angle) <select data-role="in0">${colOpts(stage.inputs[0])}</select></label>
      <label>Input 2 (optional) <select data-role="in1">${colOpts(stage.inputs[1], true)}</select></label>
      <label>${tLabel(0)} <select data-role="t0">${colOpts(targets[0])}</select></label>
      <label>${tLabel(1)} <select data-role="t1">${colOpts(targets[1], true)}</select></label>
      <label>Mean m(x) <select data-role="mean">
        <option value="input0" ${stage.meanDim === 0 ? 'selected' : ''}>x of the axis (calibration mean)</option>
        <option value="input1" ${stage.meanDim === 1 ? 'selected' : ''} ${stage.inputs.length < 2 ? 'disabled' : ''}>x₂</option>
        <option value="zero" ${stage.meanDim === null ? 'selected' : ''}>zero</option></select></label>
    </div>`;
}

// The target against the first input (or, with the calibration mean m(x) = x₁, the sensor
// error target − x₁) for every row. Which rows to draw (≤ 4·OVERVIEW_BINS = 2000, extremes
// and outliers kept; thin.js) and their values in display units are worked out in the
// engine's worker for a large file, so this thread runs no per-row step (thinning 100 000
// rows takes 50–70 ms); and the plot draws its frame and its points in two tasks. 500 bins
// are more than one per 3 px of the plot's width. Drawing only: the fit always gets every
// row.
const OVERVIEW_BINS = 500;
async function overview(el, ds, stage, t) {
  const xc = stage.inputs[0];
  const x = t.data[xc], y = t.data[stage.target];
  if (!x || !y) return;
  const xu = columnUnit(ds, t, xc), yu = columnUnit(ds, t, stage.target), eu = state.display.errorUnit;
  const err = stage.meanDim === 0;
  const how = { err, bins: OVERVIEW_BINS, xFactor: xu.factor, yFactor: yu.factor, errFactor: UNITS[eu].factor };
  let series;
  try {
    series = x.length > 4 * OVERVIEW_BINS ? await quickWorker.call('overviewSeries', { x, y, ...how }) : overviewSeries(x, y, how);
  } catch { return; } // a cancelled worker: the next render draws it
  if (!el.isConnected) return;
  const { xs, ys } = series;
  linePlot(el, {
    id: `data-${ds.id}`, title: `${ds.name}: ${err ? `${stage.target} − ${xc}` : stage.target} against ${xc}`, height: 220,
    xLabel: `${xc} (${xu.label})`, yLabel: err ? `${stage.target} − ${xc} (${label(eu)})` : `${stage.target} (${yu.label})`,
    series: [{ label: err ? 'error' : stage.target, stroke: '#1f5fa8', points: true, size: 3 }],
    data: [xs, ys], total: x.length, incremental: true,
  });
}
