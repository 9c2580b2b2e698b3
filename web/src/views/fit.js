// Fit: run each stage's GP fit in the job worker; show fitted hyperparameters, log marginal
// likelihood, jitter, residual RMS, optimiser report and warnings; baselines beside it when
// the cascade and lookup APIs are in this build.
import { state, set } from '../store.js';
import { fitStage, fitErrors, stageLabel, engine, has, fitRequest, fitCascadeBaselines, cascadeQuery, lookupRequest } from '../app.js';
import { linePlot, color } from '../plot.js';
import { num, angle } from '../units.js';
import { esc } from '../dom.js';
import { bandCoverage, case2Sentence, case2Footnote, overConfident, pct } from '../coverage.js';

export const id = 'fit';
export const title = 'Fit';

export function render(root, app) {
  if (!state.stages.length) { root.innerHTML = `<section class="card"><p>Open a data set first (Data view).</p></section>`; return; }
  root.innerHTML = `
    <section class="card">
      <h2>Fit</h2>
      <div class="row"><button id="fit-all" class="primary" data-compute>Fit all stages</button>
      <span class="muted small">Runs in a worker; Cancel in the status bar stops it.</span></div>
    </section>
    <div id="fit-cards"></div>
    <section class="card"><h2>Cascade and baselines</h2><div id="baselines"></div></section>`;
  root.querySelector('#fit-all').onclick = async () => {
    for (const s of state.stages) {
      try { await fitStage(s); } catch { app.rerender(); break; }
      app.rerender();
    }
  };
  const cards = root.querySelector('#fit-cards');
  state.stages.forEach((s) => cards.appendChild(stageResult(s, app)));
  baselines(root.querySelector('#baselines'), app);
}

function stageResult(stage, app) {
  const card = document.createElement('section');
  card.className = 'card';
  card.dataset.stage = stage.id;
  // A stage whose settings changed since its fit shows that fit as "previous" until a refit
  // succeeds; a failed refit leaves it (and its numbers) on screen with the error.
  const current = state.fits[stage.id];
  const fit = current || state.previousFits?.[stage.id];
  const failed = fitErrors.get(stage.id);
  const eu = state.display.errorUnit;
  card.innerHTML = `<h2>${esc(stageLabel(stage))} <button class="small" data-fit data-compute>Fit</button></h2>
    ${failed ? `<div class="error" data-k="fit-error">Last fit failed: ${esc(failed)}</div>` : ''}
    ${fit && !current ? '<div class="warn small" data-k="stale">⚠ Previous fit: the model or data settings changed since. Fit again to update it; Calibration, Spectra and Export use current fits only.</div>' : ''}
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
    // The request shows the current settings, so it is left out for a previous fit.
    if (current) {
      const req = fitRequest(stage);
      card.querySelector('[data-k="request"]').textContent = JSON.stringify({ ...req, x: `${stage.inputs.join(', ')} (${req.y.length} rows, rad)`, y: `${stage.target} (rad)` }, null, 1);
    } else card.querySelector('details').hidden = true;
    engine.call('kernelInfo', { kernel: fit.kernel }).then((info) => {
      card.querySelector('[data-k="hyper"]').innerHTML = info.hyperparameters.map((h) => {
        const atBound = !h.fixed && (Math.abs(Math.log(h.value / h.bounds[0])) < 1e-3 || Math.abs(Math.log(h.value / h.bounds[1])) < 1e-3);
        return `<tr><td>${esc(h.path)}</td><td data-raw="${h.value}" data-path="${esc(h.path)}">${num(h.value, 6)}</td><td>[${num(h.bounds[0])}, ${num(h.bounds[1])}]</td><td>${h.fixed ? 'fixed' : atBound ? '<span class="warn">at bound</span>' : ''}</td></tr>`;
      }).join('');
    }).catch((e) => { card.querySelector('[data-k="hyper"]').innerHTML = `<tr><td colspan="4" class="error">${esc(e.message)}</td></tr>`; });
  }
  return card;
}

// The cascade in the Model view's propagation mode beside Alternative 1 (propagation "none")
// and the lookup-table cascade (Alternative 2), thesis §2.5, for two or more stages. On a
// simulated case the truth is known and J (eq. 2.27) ranks them.
function baselines(el, app) {
  const missing = ['fitCascade', 'fitLookupCascade'].filter((n) => !has(n));
  if (missing.length) {
    el.innerHTML = `<p class="muted">Not available in this build: ${missing.join(', ')} ${missing.length > 1 ? 'are' : 'is'} not in pkg/.</p>`;
    return;
  }
  if (state.stages.length < 2) {
    el.innerHTML = '<p class="muted">Baselines compare cascades: add a second stage (open a second CSV, e.g. device vs bench) or load a Case 2 demo (Data view).</p>';
    return;
  }
  const c = state.cascade;
  const q = cascadeQuery();
  // Which Case 2 study the measured coverage comes from: the simulated case shown, else 2.1.
  const simCase = state.truth && state.truth.stages === state.stages.length ? (state.truth.case || (/Case (2\.[12])/.exec(state.truth.label) || [])[1] || null) : null;
  const coverageOf = (m) => (q.truth && m.variance && c && q.truth.length === m.mean.length ? bandCoverage(m.mean, m.variance, q.truth) : null);
  const coverageNote = (m, f) => {
    if (m.propagation === 'lookup') return 'A lookup table gives no uncertainty.';
    const here = f !== null && overConfident(f) ? 'Over-confident on this run. ' : '';
    return here + case2Sentence(simCase || '2.1', m.propagation);
  };
  const eu = state.display.errorUnit;
  const lutNote = lookupRequest() ? '' : '<p class="muted small">The lookup table needs one input angle per stage; not shown.</p>';
  el.innerHTML = `<div class="row"><label>propagation <select id="fit-propagation">${['full', 'literal', 'diagonal', 'none'].map((p) => `<option ${state.propagation === p ? 'selected' : ''}>${p}</option>`).join('')}</select></label>
    <button id="fit-cascade" class="primary" data-compute>Fit cascade and baselines</button>
    <span class="muted small">${state.stages.length} stages; compared on ${esc(q.label)}</span></div>${lutNote}
    ${c ? `<div class="wide"><table class="kv baselines"><thead><tr><th>method</th><th>${c.methods[0].J === null ? 'RMS difference to the first row' : 'J = RMS(f̂ − f) (eq. 2.27)'}</th><th>mean σ̂</th><th>99 % band holds the truth</th><th>stage log marginal likelihoods</th><th>time</th><th></th></tr></thead><tbody>
      ${c.methods.map((m) => {
        const score = m.J !== null ? m.J : rmsDiff(m.mean, c.methods[0].mean);
        const sig = m.variance ? Math.sqrt(Array.from(m.variance).reduce((a, v) => a + v, 0) / m.variance.length) : null;
        const f = coverageOf(m);
        const note = coverageNote(m, f);
        const bad = (f !== null && overConfident(f)) || /^Over-confident/.test(note);
        return `<tr data-method="${esc(m.propagation)}"><td>${esc(m.name)}</td><td data-raw="${score}" data-k="J">${angle(score, eu)}</td><td>${sig === null ? '—' : angle(sig, eu)}</td><td data-k="coverage" data-raw="${f ?? ''}">${f === null ? '—' : pct(f)}</td><td>${m.stages.map((s) => num(s.lml, 6)).join(' · ') || '—'}</td><td>${m.seconds.toFixed(2)} s</td><td class="small note ${bad ? 'warn' : 'muted'}" data-k="coverage-note">${esc(note)}</td></tr>`;
      }).join('')}</tbody></table></div><p class="muted small" data-k="coverage-footnote">${esc(case2Footnote(simCase || '2.1'))}${simCase ? ` The “holds the truth” column is this run, on ${esc(q.label)}.` : ' Your data has no known truth: the sentences give the modes’ measured behaviour on simulated Case 2.1.'}</p><div id="plot-cascade"></div>` : '<p class="muted">Not fitted yet.</p>'}`;
  el.querySelector('#fit-propagation').onchange = (e) => set({ propagation: e.target.value, cascade: null });
  // Success re-renders through the store (set); only a failure needs an explicit re-render.
  el.querySelector('#fit-cascade').onclick = async () => { try { await fitCascadeBaselines(); } catch { app.rerender(); } };
  if (c && q.xq.length === c.xq.length && !(q.xq.dims)) {
    // Estimates along the query (sorted), and the truth when the case is simulated.
    // At most ~500 points per curve: the plot is for the eye, and drawing all 2000 of the J
    // grid four times cost a 40 ms main-thread task.
    const sortedIdx = Array.from(c.xq, (x, i) => [x, i]).sort((a, b) => a[0] - b[0]).map((p) => p[1]);
    const stride = Math.max(1, Math.ceil(sortedIdx.length / 500));
    const order = sortedIdx.filter((_, k) => k % stride === 0 || k === sortedIdx.length - 1);
    const x = order.map((i) => c.xq[i]);
    const series = c.methods.map((m, k) => ({ label: m.name, stroke: color(k) }));
    const data = [x, ...c.methods.map((m) => order.map((i) => m.mean[i] - c.xq[i]))];
    if (q.truth) { series.push({ label: 'truth f − y₁', stroke: '#000', dash: [4, 4] }); data.push(order.map((i) => q.truth[i] - c.xq[i])); }
    // Drawn in its own task after the table: the view's layout and uPlot's first draw in one
    // task came close to the 100 ms long-task floor on a loaded machine.
    const target = el.querySelector('#plot-cascade');
    setTimeout(() => { if (target.isConnected) linePlot(target, { id: 'cascade', title: 'Cascade estimate f̂₁→ₙ(y) − y per method', xLabel: 'last-stage input (rad)', yLabel: 'f̂ − y (rad)', series, data }); }, 0);
  }
}

function rmsDiff(a, b) {
  let s = 0;
  for (let i = 0; i < a.length; i++) s += (a[i] - b[i]) ** 2;
  return Math.sqrt(s / a.length);
}
