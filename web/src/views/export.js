// Export: model JSON (and loading one back), correction table CSV with σ on a chosen grid,
// PNG of every plot drawn, and the whole session as one JSON file that re-opens identically.
import { state, set } from '../store.js';
import { engine, stageLabel, stageInputs, modelRef, tables, status, fitRequest } from '../app.js';
import { plots, download, downloadCanvas } from '../plot.js';
import { sessionJSON, openSession } from '../session.js';
import { grid2 } from './calibration.js';
import { esc } from '../dom.js';

export const id = 'export';
export const title = 'Export';

export function render(root, app) {
  const fitted = state.stages.filter((s) => state.fits[s.id]);
  root.innerHTML = `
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
    <section class="card"><h2>Correction table</h2>
      ${fitted.length ? `<div class="row"><label>Stage <select id="ct-stage">${fitted.map((s) => `<option value="${s.id}">${esc(stageLabel(s))}</option>`).join('')}</select></label>
      <label>points per axis <input id="ct-n" type="number" min="2" max="2000" value="100"></label>
      <button id="ct-go">Correction CSV</button></div>
      <div class="muted small">Columns: inputs (rad), predicted reference f̂ (rad), correction η̂ = f̂ − x (rad), σ of f̂ (rad), on an even grid spanning the training inputs.</div>` : '<p class="muted">No fitted stage yet.</p>'}
    </section>
    <section class="card"><h2>Plots</h2>
      ${plots().size ? [...plots()].map(([pid, p]) => `<button class="small" data-png="${esc(pid)}">${esc(p.title)}</button>`).join(' ') : '<p class="muted">Plots appear here once drawn (Calibration, Spectra, … views).</p>'}
    </section>`;
  const q = (s) => root.querySelector(s);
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
  root.querySelectorAll('[data-png]').forEach((b) => { b.onclick = () => downloadCanvas(plots().get(b.dataset.png).toCanvas(), `${b.dataset.png}.png`); });
  if (fitted.length) q('#ct-go').onclick = async () => {
    const stage = state.stages.find((s) => s.id === q('#ct-stage').value);
    const n = Math.round(Number(q('#ct-n').value));
    if (!(n >= 2 && n <= 2000)) { status('points per axis: expected a whole number in [2, 2000]', 'error'); return; }
    try { download(new Blob([await correctionCsv(stage, n)], { type: 'text/csv' }), 'cascal-correction.csv'); } catch (err) { status(err.message, 'error'); }
  };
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
  const p = await engine.call('predict', { ref: modelRef(fit), xq });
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
  const info = await engine.call('load', { ref: { key, json, kind: 'gp' } });
  const req = fitRequest(stage);
  const p = await engine.call('predict', { ref: { key, json, kind: 'gp' }, xq: req.x });
  const residual = Array.from(req.y, (v, i) => v - p.mean[i]);
  const residualRms = Math.sqrt(residual.reduce((a, r) => a + r * r, 0) / residual.length);
  set({ fits: { ...state.fits, [stageId]: { key, json, ...info, residual, residualRms, seconds: 0, n: req.y.length } } });
}
