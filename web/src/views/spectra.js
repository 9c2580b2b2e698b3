// Spectra and budget: prior (kernel) PSD vs the posterior uncertainty PSD of a fitted 1-D
// stage with the noise floor, and the cumulative power. Uses kernelPsd / uncertaintyPsd /
// cumulativePower when this build of pkg/ has them.
import { state } from '../store.js';
import { has, engine, stageLabel, stageInputs, modelRef } from '../app.js';
import { linePlot } from '../plot.js';
import { num } from '../units.js';
import { esc } from '../dom.js';

export const id = 'spectra';
export const title = 'Spectra';
export const needs = ['kernelPsd', 'uncertaintyPsd', 'cumulativePower'];

export function render(root) {
  const missing = needs.filter((n) => !has(n));
  if (missing.length) {
    root.innerHTML = `<section class="card"><h2>Spectra and budget</h2><p class="muted">Not available in this build: ${missing.map((m) => `<code>${m}</code>`).join(', ')} ${missing.length > 1 ? 'are' : 'is'} not in pkg/cascal.js.</p></section>`;
    return;
  }
  const fitted = state.stages.filter((s) => state.fits[s.id] && s.inputs.length === 1);
  if (!fitted.length) { root.innerHTML = '<section class="card"><h2>Spectra</h2><p>Fit a stage with one input angle first.</p></section>'; return; }
  const stage = fitted[0];
  root.innerHTML = `<section class="card"><h2>Spectra of ${esc(stageLabel(stage))}</h2><div class="muted small" id="sp-note"></div></section>
    <section class="card"><div id="sp-psd"></div></section><section class="card"><div id="sp-cum"></div></section>`;
  draw(root, stage).catch((e) => { root.querySelector('#sp-note').innerHTML = `<span class="error">${esc(e.message)}</span>`; });
}

async function draw(root, stage) {
  const fit = state.fits[stage.id];
  const { cols } = stageInputs(stage);
  let lo = Infinity, hi = -Infinity;
  for (const v of cols[0]) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
  const m = 512, dx = (hi - lo) / (m - 1);
  const grid = Float64Array.from({ length: m }, (_, i) => lo + i * dx);
  const post = await engine.call('posteriorPsd', { ref: modelRef(fit), grid, options: { method: 'exact' } });
  const freq = Float64Array.from(post.freq).filter((f) => f > 0);
  const prior = await engine.call('call', { fn: 'kernelPsd', args: [fit.kernel, freq, { oneSided: true }] });
  const p0 = post.freq[0] > 0 ? 0 : 1;
  const postPsd = Array.from(post.psd).slice(p0);
  const floor = fit.noise.variance * 2 * dx; // one-sided white-noise density at sample spacing dx
  linePlot(root.querySelector('#sp-psd'), {
    id: 'psd', title: 'Prior vs posterior PSD of the sensor error', xLabel: 'spatial frequency (cycles/rad)', yLabel: 'PSD (rad²·rad)', xLog: true, yLog: true,
    series: [{ label: 'prior k(τ)' }, { label: 'posterior (exact)' }, { label: 'noise floor', dash: [4, 4] }],
    data: [Array.from(freq), Array.from(prior.psd), postPsd, Array.from(freq, () => floor)],
  });
  const cum = await engine.call('call', { fn: 'cumulativePower', args: [post.freq, post.psd] });
  const cumArr = Array.from(cum.cumulative || cum.power || cum).slice(p0);
  linePlot(root.querySelector('#sp-cum'), { id: 'psd-cumulative', title: 'Cumulative power of the posterior uncertainty', xLabel: 'spatial frequency (cycles/rad)', yLabel: 'power (rad²)', xLog: true, series: [{ label: 'cumulative' }], data: [Array.from(freq), cumArr] });
  root.querySelector('#sp-note').textContent = `total posterior power ${num(post.totalPower)} rad² on ${m} points, spacing ${num(dx)} rad`;
}
