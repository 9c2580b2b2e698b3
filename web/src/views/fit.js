// Fit: run each stage's GP fit in the job worker; show fitted hyperparameters, log marginal
// likelihood, jitter, residual RMS, optimiser report and warnings; baselines beside it when
// the cascade and lookup APIs are in this build.
import { state } from '../store.js';
import { fitStage, stageLabel, engine, has, fitRequest, jobRunning } from '../app.js';
import { num, angle } from '../units.js';
import { esc } from '../dom.js';

export const id = 'fit';
export const title = 'Fit';

export function render(root, app) {
  if (!state.stages.length) { root.innerHTML = `<section class="card"><p>Open a data set first (Data view).</p></section>`; return; }
  root.innerHTML = `
    <section class="card">
      <h2>Fit</h2>
      <div class="row"><button id="fit-all" class="primary" ${jobRunning() ? 'disabled' : ''}>Fit all stages</button>
      <span class="muted small">Runs in a worker; Cancel in the status bar stops it.</span></div>
    </section>
    <div id="fit-cards"></div>
    <section class="card"><h2>Baselines</h2><div id="baselines"></div></section>`;
  root.querySelector('#fit-all').onclick = async () => {
    for (const s of state.stages) {
      try { await fitStage(s); } catch { break; }
      app.rerender();
    }
  };
  const cards = root.querySelector('#fit-cards');
  state.stages.forEach((s) => cards.appendChild(stageResult(s, app)));
  baselines(root.querySelector('#baselines'));
}

function stageResult(stage, app) {
  const card = document.createElement('section');
  card.className = 'card';
  card.dataset.stage = stage.id;
  const fit = state.fits[stage.id];
  const eu = state.display.errorUnit;
  card.innerHTML = `<h2>${esc(stageLabel(stage))} <button class="small" data-fit ${jobRunning() ? 'disabled' : ''}>Fit</button></h2>
    ${fit ? `
    <table class="kv">
      <tr><th>log marginal likelihood</th><td data-raw="${fit.lml}" data-k="lml">${num(fit.lml, 8)}</td></tr>
      <tr><th>residual RMS (training)</th><td data-raw="${fit.residualRms}" data-k="rms">${angle(fit.residualRms, eu)}</td></tr>
      <tr><th>noise σn² (fitted)</th><td data-raw="${fit.noise.variance}" data-k="noise">${num(fit.noise.variance)} rad² (σn = ${angle(Math.sqrt(fit.noise.variance), eu)})</td></tr>
      <tr><th>jitter added</th><td data-raw="${fit.jitter}" data-k="jitter">${num(fit.jitter)}</td></tr>
      <tr><th>points · time</th><td>${fit.n} · ${fit.seconds.toFixed(2)} s</td></tr>
      <tr><th>optimiser starts</th><td>${fit.report?.optimizer?.starts?.length ?? '—'}</td></tr>
    </table>
    <h3>Fitted hyperparameters</h3>
    <table class="params fitted"><thead><tr><th>path</th><th>value</th><th>bounds</th><th></th></tr></thead><tbody data-k="hyper"><tr><td colspan="4" class="muted">…</td></tr></tbody></table>
    <div data-k="warnings">${(fit.report?.warnings || []).map((w) => `<div class="warn small">⚠ ${esc(typeof w === 'string' ? w : JSON.stringify(w))}</div>`).join('')}</div>
    <details><summary>Request (replay with GpModel.fit in Node)</summary><pre data-k="request"></pre></details>`
    : '<p class="muted">Not fitted yet.</p>'}`;
  card.querySelector('[data-fit]').onclick = async () => { try { await fitStage(stage); } catch { /* status bar */ } app.rerender(); };
  if (fit) {
    const req = fitRequest(stage);
    card.querySelector('[data-k="request"]').textContent = JSON.stringify({ ...req, x: `${stage.inputs.join(', ')} (${req.y.length} rows, rad)`, y: `${stage.target} (rad)` }, null, 1);
    engine.call('kernelInfo', { kernel: fit.kernel }).then((info) => {
      card.querySelector('[data-k="hyper"]').innerHTML = info.hyperparameters.map((h) => {
        const atBound = !h.fixed && (Math.abs(Math.log(h.value / h.bounds[0])) < 1e-3 || Math.abs(Math.log(h.value / h.bounds[1])) < 1e-3);
        return `<tr><td>${esc(h.path)}</td><td data-raw="${h.value}" data-path="${esc(h.path)}">${num(h.value, 6)}</td><td>[${num(h.bounds[0])}, ${num(h.bounds[1])}]</td><td>${h.fixed ? 'fixed' : atBound ? '<span class="warn">at bound</span>' : ''}</td></tr>`;
      }).join('');
    }).catch((e) => { card.querySelector('[data-k="hyper"]').innerHTML = `<tr><td colspan="4" class="error">${esc(e.message)}</td></tr>`; });
  }
  return card;
}

// Alternative 1 (propagation "none") and the lookup table (Alternative 2) compare cascades of
// two or more stages (thesis §2.5); the page uses them where the API exists.
function baselines(el) {
  const missing = ['fitCascade', 'fitLookupCascade'].filter((n) => !has(n));
  if (missing.length) {
    el.innerHTML = `<p class="muted">Not available in this build: ${missing.join(', ')} ${missing.length > 1 ? 'are' : 'is'} not in pkg/. The Monte Carlo view compares all methods on Cases 2.1/2.2 when they land.</p>`;
    return;
  }
  if (state.stages.length < 2) {
    el.innerHTML = '<p class="muted">Baselines compare cascades: add a second stage (open a second CSV, e.g. device vs bench) or load a Case 2 demo. The Monte Carlo view compares all methods on Cases 2.1/2.2.</p>';
    return;
  }
  el.innerHTML = '<p class="muted">Use the Monte Carlo view to compare full propagation, Alternative 1 and the lookup table.</p>';
}
