// Fit: run each stage's GP fit in the job worker; show fitted hyperparameters, log marginal
// likelihood, jitter, residual RMS, optimiser report and warnings; baselines beside it when
// the cascade and lookup APIs are in this build.
import { state, set } from '../store.js';
import { quickWorker, has } from '../compute.js';
import { stageLabel, cascadeAxes, chainProblem } from '../datasets.js';
import { fitRequest, cascadeQuery, lookupRequest } from '../requests.js';
import { fitStage, useOptimum, fitErrors, fitCascadeBaselines, preflightRefusal } from '../fit-driver.js';
import { linePlot, color } from '../plot.js';
import { num, angle, toUnit, label } from '../units.js';
import { esc } from '../dom.js';
import { offerHtml, bindOffers } from './sweeps.js';
import { bandCoverage, case2Sentence, case2Footnote, overConfident, pct } from '../coverage.js';

export const id = 'fit';
export const title = 'Fit';

export function render(root, app) {
  if (!state.stages.length) { root.innerHTML = `<section class="card"><p>Open a data set first (Data view).</p></section>`; return; }
  root.innerHTML = `
    <section class="card">
      <h2>Fit</h2>
      <div class="row"><button id="fit-all" class="primary" data-compute>Fit all stages</button>
      <span class="muted small">Runs in workers (a fit of ≥ 200 rows spreads its optimiser starts over one per core); Cancel in the status bar stops it.</span></div>
      ${state.datasets.map(offerHtml).join('')}
    </section>
    <div id="fit-cards"></div>
    <section class="card"><h2>Cascade and baselines</h2><div id="baselines"></div></section>`;
  root.querySelector('#fit-all').onclick = async () => {
    for (const s of state.stages) {
      try { await fitStage(s); } catch { app.rerender(); break; }
      app.rerender();
    }
  };
  bindOffers(root, app);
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
      <tr><th>engine</th><td data-k="engine" data-raw="${esc(fit.report?.engine?.name ?? '')}">${fit.report?.engine ? `${esc(fit.report.engine.name)} <span class="muted small">(${esc(fit.report.engine.reason)})</span>` : '—'}</td></tr>
      <tr><th>points · time</th><td>${fit.n} · ${fit.seconds.toFixed(2)} s</td></tr>
      <tr><th>optimiser starts</th><td data-k="optimum" data-raw="${fit.report?.optimum ?? 0}">${fit.report?.optimizer?.starts?.length ?? '—'}${fit.report?.optimizer?.optima?.length ? ` · ${fit.report.optimizer.optima.length} distinct optim${fit.report.optimizer.optima.length === 1 ? 'um' : 'a'}, in use: ${(fit.report.optimum ?? 0) + 1}${fit.report.optimum ? ' (not the best)' : ' (the best)'}` : ''}</td></tr>
      ${validationRows(fit.report, eu)}
    </table>
    ${selectionTable(fit.report?.selection, eu)}
    <h3>Fitted hyperparameters</h3>
    <table class="params fitted"><thead><tr><th>path</th><th>value</th><th>bounds</th><th></th></tr></thead><tbody data-k="hyper"><tr><td colspan="4" class="muted">…</td></tr></tbody></table>
    ${fit.report?.optimizer?.starts?.length ? `<details data-k="starts-box"><summary>Optimiser starts and optima${fit.report.optimizer.stop ? ` <span class="muted small">(${esc(fit.report.optimizer.stop)})</span>` : ''}</summary>
    <table class="params starts"><thead><tr><th>start</th><th>log marginal likelihood</th><th>optimum</th><th>evaluations</th><th title="the largest |∂ log p / ∂ log θ| where the start stopped, leaving out hyperparameters held at a bound: 0 at an exact optimum, larger at a sharply curved one, and many times larger where the iteration or evaluation cap cut the start">|∇| at stop</th><th>stop reason</th><th>θ (natural units)</th><th>model</th></tr></thead><tbody data-k="starts"><tr><td colspan="8" class="muted">…</td></tr></tbody></table>
    <p class="muted small">Starts that end on one model (the same distribution of the observations, e.g. two terms that swapped roles) are one optimum. Each distinct optimum's best start has a Use button: the stage then takes that optimum's hyperparameters (no refit) and every plot follows.</p></details>` : ''}
    <div data-k="warnings">${(fit.report?.warnings || []).map((w) => `<div class="warn small">⚠ ${esc(typeof w === 'string' ? w : JSON.stringify(w))}</div>`).join('')}</div>
    <details><summary>Request (replay with fitGp in Node)</summary><pre data-k="request"></pre></details>`
    : '<p class="muted">Not fitted yet.</p>'}`;
  card.querySelector('[data-fit]').onclick = async () => { try { await fitStage(stage); } catch { /* status bar */ } app.rerender(); };
  if (fit) {
    // The request shows the current settings, so it is left out for a previous fit.
    if (current) {
      const req = fitRequest(stage);
      card.querySelector('[data-k="request"]').textContent = JSON.stringify({ ...req, x: `${stage.inputs.join(', ')} (${req.y.length} rows, rad)`, y: `${stage.target} (rad)` }, null, 1);
    } else card.querySelector('details').hidden = true;
    quickWorker.call('kernelInfo', { kernel: fit.kernel }).then((info) => {
      card.querySelector('[data-k="hyper"]').innerHTML = info.hyperparameters.map((h) => {
        const atBound = !h.fixed && (Math.abs(Math.log(h.value / h.bounds[0])) < 1e-3 || Math.abs(Math.log(h.value / h.bounds[1])) < 1e-3);
        return `<tr><td>${esc(h.path)}</td><td data-raw="${h.value}" data-path="${esc(h.path)}">${num(h.value, 6)}</td><td>[${num(h.bounds[0])}, ${num(h.bounds[1])}]</td><td>${h.fixed ? 'fixed' : atBound ? '<span class="warn">at bound</span>' : ''}</td></tr>`;
      }).join('');
      const starts = card.querySelector('[data-k="starts"]');
      if (starts) {
        starts.innerHTML = startsRows(fit.report.optimizer, info.hyperparameters.filter((h) => !h.fixed).map((h) => `kernel.${h.path}`), current ? (fit.report.optimum ?? 0) : null);
        starts.querySelectorAll('[data-optimum]').forEach((b) => {
          b.onclick = async () => { try { await useOptimum(stage, Number(b.dataset.optimum)); } catch { /* status bar */ } app.rerender(); };
        });
      }
    }).catch((e) => { card.querySelector('[data-k="hyper"]').innerHTML = `<tr><td colspan="4" class="error">${esc(e.message)}</td></tr>`; });
  }
  return card;
}

// One row per optimiser start: its log marginal likelihood, the distinct optimum it reached
// (numbered best first), evaluations, why it stopped and where it ended. θ is log space; the
// names are the free kernel hyperparameters in order, then the learned noise variance. The
// best start of each optimum offers it to the stage (`current`: the optimum in use, null for
// a previous fit, which cannot be switched). A long sweep's starts on a subset of its rows
// are marked "subset" (their likelihood is the subset's; they reach no optimum of the fit),
// the refinements on all rows "(all rows)".
function startsRows(opt, names, current) {
  const optimumOf = (i) => (opt.optima || []).findIndex((o) => o.starts.includes(i));
  const theta = (t) => t.map((v, i) => `${esc(names[i] ?? (i === names.length ? 'noise.variance' : `theta[${i}]`))} = ${num(Math.exp(v), 4)}`).join('<br>');
  const use = (i, o) => {
    if (o < 0 || opt.optima[o].starts[0] !== i || current === null) return '';
    return o === current ? '<span data-k="in-use">in use</span>' : `<button class="small" data-optimum="${o}" data-compute>Use</button>`;
  };
  return opt.starts.map((s, i) => {
    const o = optimumOf(i);
    const subset = i < (opt.subsample?.starts ?? 0) ? ` <span class="muted small" title="the log marginal likelihood of the ${opt.subsample.rows}-row subset (${opt.subsample.random ? 'a seeded random sample' : 'every ' + opt.subsample.stride + '-th row'} of ${opt.subsample.total})">subset</span>` : '';
    return `<tr data-start="${i}"><td>${i === 0 ? '0 (spec)' : opt.subsample && i >= opt.subsample.starts ? `${i} (all rows)` : i}</td><td data-raw="${s.value}">${s.value === null ? '—' : num(s.value, 8)}${subset}</td><td>${o < 0 ? '—' : o + 1}</td><td>${s.evaluations}${s.failedEvaluations ? ` (${s.failedEvaluations} failed)` : ''}</td><td>${s.projectedGradient == null ? '—' : num(s.projectedGradient, 2)}</td><td class="small">${esc(String(s.termination || '').replace(/^; /, ''))}</td><td class="small">${theta(s.theta)}</td><td>${use(i, o)}</td></tr>`;
  }).join('');
}

// The cascade in the Model view's propagation mode beside Alternative 1 (propagation "none")
// and the lookup table (Alternative 2), thesis §2.5, for two or more stages; one cascade per
// output axis (stage 0's targets), each fitted in its own worker. On a simulated case the
// truth is known and J (eq. 2.27) ranks them. Two input angles: the calibration η̂ = f̂ − x
// along a sweep of each input, with the cascade's 99 % band (mean ± 2.576 √variance, where
// variance = latent + noise + upstream).
const Z99 = 2.5758293035489004;
function baselines(el, app) {
  const missing = ['fitCascade'].filter((n) => !has(n));
  if (missing.length) {
    el.innerHTML = `<p class="muted">Not available in this build: ${missing.join(', ')} is not in pkg/.</p>`;
    return;
  }
  if (state.stages.length < 2) {
    el.innerHTML = '<p class="muted">Baselines compare cascades: add a second stage (open a second CSV, e.g. device vs bench) or load a Case 2 demo (Data view).</p>';
    return;
  }
  const c = state.cascade;
  const q = cascadeQuery();
  const axes = cascadeAxes();
  const chain = chainProblem();
  // Which Case 2 study the measured coverage comes from: the simulated case shown, else 2.1.
  const simCase = state.truth && state.truth.stages === state.stages.length ? (state.truth.case || (/Case (2\.[12])/.exec(state.truth.label) || [])[1] || null) : null;
  const coverageOf = (m) => (q.truth && m.variance && c && q.truth.length === m.mean.length ? bandCoverage(m.mean, m.variance, q.truth) : null);
  const coverageNote = (m, f) => {
    if (m.propagation === 'lookup') return 'A lookup table gives no uncertainty.';
    const here = f !== null && overConfident(f) ? 'Over-confident on this run. ' : '';
    return here + case2Sentence(simCase || '2.1', m.propagation);
  };
  const eu = state.display.errorUnit;
  const lutNote = lookupRequest() ? '' : '<p class="muted small">The lookup table needs one input angle per stage, or two stages of two angles each; not shown.</p>';
  const cAxes = c ? (c.axes || [{ axis: 0, name: '', methods: c.methods, sweeps: [] }]) : [];
  const multi = cAxes.length > 1;
  const rows = (ax) => ax.methods.map((m) => {
    const score = m.J !== null && m.J !== undefined ? m.J : rmsDiff(m.mean, ax.methods[0].mean);
    const sig = m.variance ? Math.sqrt(Array.from(m.variance).reduce((s, v) => s + v, 0) / m.variance.length) : null;
    const f = coverageOf(m);
    const note = coverageNote(m, f);
    const bad = (f !== null && overConfident(f)) || /^Over-confident/.test(note);
    const engines = (m.stages || []).map((s) => s.engine).filter(Boolean).join(' · ');
    return `<tr data-method="${esc(m.propagation)}" ${multi ? `data-axis="${esc(ax.name)}"` : ''}>${multi ? `<td>${esc(ax.name)}</td>` : ''}<td>${esc(m.name)}</td><td data-raw="${score}" data-k="J">${angle(score, eu)}</td><td data-k="sigma" data-raw="${sig ?? ''}">${sig === null ? '—' : angle(sig, eu)}</td>${q.truth ? `<td data-k="coverage" data-raw="${f ?? ''}">${f === null ? '—' : pct(f)}</td>` : ''}<td>${(m.stages || []).map((st) => num(st.lml, 6)).join(' · ') || '—'}</td><td data-k="engines">${esc(engines || '—')}</td><td>${m.seconds.toFixed(2)} s</td>${multi ? '' : `<td class="small note ${bad ? 'warn' : 'muted'}" data-k="coverage-note">${esc(note)}</td>`}</tr>`;
  }).join('');
  el.innerHTML = `<div class="row"><label>propagation <select id="fit-propagation">${['full', 'literal', 'diagonal', 'none'].map((p) => `<option ${state.propagation === p ? 'selected' : ''}>${p}</option>`).join('')}</select></label>
    <button id="fit-cascade" class="primary" data-compute ${chain ? 'data-off' : ''}>Fit cascade and baselines</button>
    <span class="muted small">${state.stages.length} stages, ${axes.length} output ax${axes.length > 1 ? `es (${axes.map((a) => `${esc(a.name)}: ${esc(a.column)}`).join(', ')}), one worker each` : 'is'}; compared on ${esc(q.label)}</span></div>${lutNote}
    ${chain ? `<div class="error" data-k="chain-error">${esc(chain)}</div>` : ''}
    <div class="error" data-k="refusal" ${preflightRefusal.message ? '' : 'hidden'}>${esc(preflightRefusal.message || '')}</div>
    ${c ? `<div class="wide"><table class="kv baselines"><thead><tr>${multi ? '<th>axis</th>' : ''}<th>method</th><th>${c.methods[0].J === null ? 'RMS difference to the first row' : 'J = RMS(f̂ − f) (eq. 2.27)'}</th><th>mean σ̂</th>${q.truth ? '<th>99 % band holds the truth</th>' : ''}<th>stage log marginal likelihoods</th><th>stage engines</th><th>time</th>${multi ? '' : '<th></th>'}</tr></thead><tbody>
      ${cAxes.map(rows).join('')}</tbody></table></div>
      ${cAxes.filter((ax) => ax.lookupError).map((ax) => `<p class="muted small" data-k="lookup-note">axis ${esc(ax.name)}: no lookup table — ${esc(ax.lookupError)}</p>`).join('')}
      <p class="muted small" data-k="coverage-footnote">${multi ? `One cascade per output axis, each fitted in its own worker. The 99 % band is mean ± 2.576 √variance, variance = latent + noise + upstream (the stages above, carried through). Your data has no known truth: the first column compares each method with the cascade.` : `${esc(case2Footnote(simCase || '2.1'))}${simCase ? ` The “holds the truth” column is this run, on ${esc(q.label)}.` : ' Your data has no known truth: the sentences give the modes’ measured behaviour on simulated Case 2.1.'}`}</p>
      <div id="plot-cascade"></div>${cAxes.flatMap((ax) => (ax.sweeps || []).map((sw) => `<div class="calib-plot" id="plot-cal-${esc(ax.name)}-${sw.along}" data-axis="${esc(ax.name)}" data-along="${sw.along}"></div>`)).join('')}` : '<p class="muted">Not fitted yet.</p>'}`;
  el.querySelector('#fit-propagation').onchange = (e) => set({ propagation: e.target.value, cascade: null });
  // Success re-renders through the store (set); only a failure needs an explicit re-render.
  el.querySelector('#fit-cascade').onclick = async () => { try { await fitCascadeBaselines(); } catch { app.rerender(); } };
  if (!c) return;
  // Calibration plots along the sweeps, each in its own task (layout and uPlot's first draw
  // of several plots in one task would be a long main-thread task).
  for (const ax of cAxes) for (const sw of ax.sweeps || []) {
    const target = el.querySelector(`#plot-cal-${CSS.escape(ax.name)}-${sw.along}`);
    setTimeout(() => { if (target.isConnected) calibrationPlot(target, ax, sw, eu); }, 0);
  }
  if (q.xq.length === c.xq.length && !(q.xq.dims)) {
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
    const target = el.querySelector('#plot-cascade');
    setTimeout(() => { if (target.isConnected) linePlot(target, { id: 'cascade', title: 'Cascade estimate f̂₁→ₙ(y) − y per method', xLabel: 'last-stage input (rad)', yLabel: 'f̂ − y (rad)', series, data }); }, 0);
  }
}

// η̂ = f̂ − x_axis of one axis along one sweep of the last stage's inputs: the first method
// with its 99 % band, the others (baselines) as lines.
export function calibrationPlot(target, ax, sw, eu) {
  const xa = ax.axis;
  // x of the sweep point for this axis's correction: the swept input when it is this axis,
  // else the fixed one
  const own = (i) => (sw.along === xa ? sw.xs[i] : sw.fixed);
  const [first, ...rest] = sw.methods;
  const err = (m, i) => toUnit(m.mean[i] - own(i), eu);
  const half = (i) => toUnit(Z99 * Math.sqrt(Math.max(0, first.variance[i])), eu);
  const n = sw.xs.length;
  const idx = Array.from({ length: n }, (_, i) => i);
  linePlot(target, {
    id: `cal-${ax.name}-${sw.along}`, height: 260,
    title: `axis ${ax.name}: calibration η̂ = f̂ − ${sw.along === xa ? sw.column : `x_${ax.name}`} along ${sw.column} (${sw.other} = ${num(sw.fixed, 5)} rad), 99 % band of the ${first.propagation} cascade`,
    xLabel: `${sw.column} (rad)`, yLabel: `η̂ (${label(eu)})`,
    series: [
      { label: '99 % lower', stroke: 'rgba(31,95,168,0.5)', width: 1 },
      { label: '99 % upper', stroke: 'rgba(31,95,168,0.5)', width: 1 },
      { label: `cascade (${first.propagation})`, stroke: color(0), width: 2 },
      ...rest.map((m, k) => ({ label: m.propagation === 'lookup' ? 'lookup table' : `cascade (${m.propagation})`, stroke: color(k + 1), dash: [5, 3] })),
    ],
    bands: [{ series: [2, 1] }],
    data: [Array.from(sw.xs), idx.map((i) => err(first, i) - half(i)), idx.map((i) => err(first, i) + half(i)), idx.map((i) => err(first, i)), ...rest.map((m) => idx.map((i) => err(m, i)))],
  });
  target.dataset.bandMin = Math.min(...idx.map((i) => half(i)));
}

function rmsDiff(a, b) {
  let s = 0;
  for (let i = 0; i < a.length; i++) s += (a[i] - b[i]) ** 2;
  return Math.sqrt(s / a.length);
}

const share = (v) => (Number.isFinite(v) ? `${(100 * v).toFixed(1)} %` : '—');

// The fit's blocked cross-validation: held-out RMS and how often the raw and the calibrated
// 90 % / 99 % bands held the held-out targets.
function validationRows(report, eu) {
  const cv = report?.crossValidation;
  if (!cv) return '';
  const scale = report.bandScale ?? 1;
  return `<tr><th>blocked CV (${cv.folds} folds, ${cv.block ?? 1} rows per block)</th><td data-k="cv-rms" data-raw="${cv.rms}">held-out RMS ${angle(cv.rms, eu)}</td></tr>
      <tr><th>CV band coverage 90 % · 99 %</th><td data-k="cv-coverage" data-raw="${cv.coverage99}">raw ${share(cv.coverage90)} · ${share(cv.coverage99)}; calibrated (×${num(cv.bandScale, 4)}) ${share(cv.calibratedCoverage90)} · ${share(cv.calibratedCoverage99)}${scale !== 1 ? ` <span class="muted small">— the bands shown carry ×${num(scale, 4)}</span>` : ' <span class="muted small">— the bands shown are raw</span>'}</td></tr>`;
}

// What kernel "auto" compared: every candidate and the lookup tables on the same blocked
// folds, the chosen one marked, and why.
function selectionTable(sel, eu) {
  if (!sel) return '';
  const rows = sel.candidates.map((c, i) => `<tr${i === sel.chosen ? ' class="chosen"' : ''}><td>${i === sel.chosen ? '▶ ' : ''}${esc(c.name)}</td>${c.error ? `<td colspan="5" class="warn small">${esc(c.error)}</td>` : `<td data-raw="${c.cvRms}">${angle(c.cvRms, eu)}</td><td>${share(c.cvCoverage90)}</td><td>${share(c.cvCoverage99)}</td><td>${num(c.logMarginalLikelihood, 6)}</td><td>${c.seconds.toFixed(2)} s</td>`}</tr>`).join('');
  const tables = sel.tables.map((t) => `<tr class="table-row"><td>lookup table (${esc(t.interpolation)})</td><td data-raw="${t.cvRms}">${angle(t.cvRms, eu)}</td><td colspan="4" class="muted small">no band</td></tr>`).join('');
  return `<h3>Kernel chosen by blocked cross-validation</h3>
    <table class="params" data-k="selection"><thead><tr><th>candidate</th><th>CV RMS</th><th>CV 90 % band holds</th><th>CV 99 % band holds</th><th>log ML</th><th>time</th></tr></thead><tbody>${rows}${tables}</tbody></table>
    <p class="small ${sel.tableWins ? 'warn' : 'muted'}" data-k="selection-reason">${sel.tableWins ? '⚠ ' : ''}${esc(sel.reason)}${sel.tableWins ? ' Export the lookup table from the Export view (firmware correction).' : ''}</p>`;
}
