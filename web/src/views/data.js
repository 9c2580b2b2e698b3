// Data: open CSVs (picker, drag-and-drop, demos), preview, column roles and units.
import { state } from '../store.js';
import { loadDataset, tables, updateStage, status, engine } from '../app.js';
import { overviewRows } from '../thin.js';
import { UNITS, unitNames, num, toUnit, label } from '../units.js';
import { linePlot } from '../plot.js';
import { DEMOS } from '../demos.js';
import { esc } from '../dom.js';

export const id = 'data';
export const title = 'Data';

let lastError = null;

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
    for (const f of input.files) {
      try { await openText(f.name, await f.text(), {}); } catch { /* shown */ }
    }
    input.value = '';
    app.rerender();
  };
  root.ondragover = (e) => { e.preventDefault(); root.classList.add('drop'); };
  root.ondragleave = () => root.classList.remove('drop');
  root.ondrop = async (e) => {
    e.preventDefault();
    root.classList.remove('drop');
    for (const f of e.dataTransfer.files) {
      try { await openText(f.name, await f.text(), {}); } catch { /* shown */ }
    }
    app.rerender();
  };
  root.querySelectorAll('[data-demo]').forEach((b) => {
    b.onclick = async () => {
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
  const unitOf = (c) => ds.units[c] || 'rad';
  const preview = Math.min(ds.rows, 12);
  const colOpts = (sel, allowNone) => (allowNone ? `<option value="">—</option>` : '') + ds.columns.map((c) => `<option ${c === sel ? 'selected' : ''}>${esc(c)}</option>`).join('');
  card.innerHTML = `
    <h2>${esc(ds.name)} <span class="muted">${ds.rows} rows × ${ds.columns.length} columns</span></h2>
    ${(ds.warnings || []).map((w) => `<div class="warn small">${esc(w)}</div>`).join('')}
    ${stage ? `<div class="grid roles">
      <label>Layout <b>${esc(stage.layout)}</b>${stage.guessed ? ' <span class="warn">(guessed: check the roles)</span>' : ''}</label>
      <label>Input 1 (sensor angle) <select data-role="in0">${colOpts(stage.inputs[0])}</select></label>
      <label>Input 2 (optional) <select data-role="in1">${colOpts(stage.inputs[1], true)}</select></label>
      <label>Target (reference reading) <select data-role="target">${colOpts(stage.target)}</select></label>
      <label>Mean m(x) <select data-role="mean">
        <option value="input0" ${stage.meanDim === 0 ? 'selected' : ''}>x₁ (calibration mean)</option>
        <option value="input1" ${stage.meanDim === 1 ? 'selected' : ''} ${stage.inputs.length < 2 ? 'disabled' : ''}>x₂</option>
        <option value="zero" ${stage.meanDim === null ? 'selected' : ''}>zero</option></select></label>
    </div>` : ''}
    <div class="table-wrap"><table class="preview">
      <thead><tr>${ds.columns.map((c) => `<th>${esc(c)}<br><select data-unit="${esc(c)}">${unitNames.map((u) => `<option value="${u}" ${u === unitOf(c) ? 'selected' : ''}>${UNITS[u].label}</option>`).join('')}</select></th>`).join('')}</tr></thead>
      <tbody>${Array.from({ length: preview }, (_, i) => `<tr>${ds.columns.map((c) => `<td>${num(t.data[c][i] / UNITS[unitOf(c)].factor, 8)}</td>`).join('')}</tr>`).join('')}</tbody>
    </table></div>
    <div class="muted small">Showing ${preview} of ${ds.rows} rows, in the file's units; the engine receives radians (all ${ds.rows} rows; plots of more than 4000 points are thinned for drawing only).</div>
    ${stage ? '<div data-k="overview"></div>' : ''}`;
  // The overview plot is drawn after the card is on screen (a large file's preview first).
  if (stage) {
    const el = card.querySelector('[data-k="overview"]');
    setTimeout(() => { if (el.isConnected) overview(el, ds, stage, t); }, 0);
  }
  card.querySelectorAll('[data-unit]').forEach((sel) => {
    sel.onchange = async () => {
      const units = { ...ds.units, [sel.dataset.unit]: sel.value };
      try { await loadDataset(ds.name, ds.text, units, { replaceId: ds.id }); status(`${ds.name}: ${sel.dataset.unit} in ${UNITS[sel.value].label}`, 'ok'); } catch (e) { status(e.message, 'error'); }
      app.rerender();
    };
  });
  if (stage) {
    const get = (r) => card.querySelector(`[data-role="${r}"]`).value;
    card.querySelectorAll('[data-role]').forEach((sel) => {
      sel.onchange = () => {
        const inputs = [get('in0'), get('in1')].filter(Boolean);
        const m = get('mean');
        const meanDim = m === 'zero' ? null : Math.min(Number(m.slice(5)), inputs.length - 1);
        const patch = { inputs, target: get('target'), meanDim, guessed: false };
        if (inputs.length !== stage.inputs.length) patch.kernel = app.presetFor(stage, inputs.length);
        updateStage(stage.id, patch);
        app.rerender();
      };
    });
  }
  return card;
}

// The target against the first input (or, with the calibration mean m(x) = x₁, the sensor
// error target − x₁) for every row. Which rows to draw (≤ 4000, extremes and outliers kept;
// thin.js) is worked out in the engine's worker: at 100 000 rows that pass took 50–70 ms
// on this page's thread. Drawing only: the fit always gets every row.
async function overview(el, ds, stage, t) {
  const xc = stage.inputs[0];
  const x = t.data[xc], y = t.data[stage.target];
  if (!x || !y) return;
  const xu = ds.units[xc] || 'rad', yu = ds.units[stage.target] || 'rad', eu = state.display.errorUnit;
  const err = stage.meanDim === 0;
  let rows;
  try {
    rows = x.length > 4000 ? (await engine.call('overviewRows', { x, y, err })).rows : overviewRows(x, y, err);
  } catch { return; } // a cancelled engine: the next render draws it
  if (!el.isConnected) return;
  const xs = Array.from(rows, (i) => toUnit(x[i], xu));
  const ys = Array.from(rows, (i) => (err ? toUnit(y[i] - x[i], eu) : toUnit(y[i], yu)));
  linePlot(el, {
    id: `data-${ds.id}`, title: `${ds.name}: ${err ? `${stage.target} − ${xc}` : stage.target} against ${xc}`, height: 220,
    xLabel: `${xc} (${label(xu)})`, yLabel: err ? `${stage.target} − ${xc} (${label(eu)})` : `${stage.target} (${label(yu)})`,
    series: [{ label: err ? 'error' : stage.target, stroke: '#1f5fa8', points: true, size: 3 }],
    data: [xs, ys], total: x.length,
  });
}
