// Monte Carlo: Cases 2.1/2.2 spread over workers by shards of runs (monteCarloCase2's
// firstRun keeps every run's seed independent of the sharding), live progress, PDF and CDF
// of the cost J per method (thesis Figures 2.12–2.13).
import { state, set } from '../store.js';
import { has } from '../compute.js';
import { runJob, status } from '../jobs.js';
import { pool } from '../worker-client.js';
import { linePlot, color } from '../plot.js';
import { num } from '../units.js';
import { esc } from '../dom.js';
import { CASE2_MEASURED, case2Sentence, case2Footnote, overConfident, pct } from '../coverage.js';

export const id = 'montecarlo';
export const title = 'Monte Carlo';
export const needs = ['monteCarloCase2'];
let last = null;
export const lastResult = () => last;

export function render(root, app) {
  if (!has(...needs)) {
    root.innerHTML = `<section class="card"><h2>Monte Carlo</h2><p class="muted">Not available in this build: <code>monteCarloCase2</code> is not in pkg/cascal.js. This view runs Cases 2.1/2.2 over workers once it is.</p></section>`;
    return;
  }
  const mc = state.mc;
  const maxWorkers = Math.max(1, navigator.hardwareConcurrency || 2);
  root.innerHTML = `
    <section class="card"><h2>Monte Carlo, Cases 2.1 / 2.2</h2>
      <div class="row">
        <label>Case <select id="mc-case">${['2.1', '2.2'].map((c) => `<option ${mc.case === c ? 'selected' : ''}>${c}</option>`).join('')}</select></label>
        <label>runs <input id="mc-runs" type="number" min="1" max="100000" value="${mc.runs}"></label>
        <label>workers <input id="mc-workers" type="number" min="1" max="${maxWorkers}" value="${Math.min(mc.workers, maxWorkers)}"></label>
        <label>seed <input id="mc-seed" type="number" min="0" value="${mc.seed}"></label>
        <button id="mc-go" class="primary" data-compute>Run</button>
      </div>
      <div class="muted small">navigator.hardwareConcurrency = ${navigator.hardwareConcurrency}; each worker runs a shard of consecutive runs.</div>
    </section>
    <section class="card"><h2>Summary of J</h2><div id="mc-summary">${last ? '' : '<p class="muted">No run yet.</p>'}</div></section>
    <section class="card two"><div id="mc-pdf"></div><div id="mc-cdf"></div></section>`;
  const q = (s) => root.querySelector(s);
  q('#mc-go').onclick = async () => {
    const spec = { case: q('#mc-case').value, runs: Math.round(Number(q('#mc-runs').value)), workers: Math.round(Number(q('#mc-workers').value)), seed: Math.round(Number(q('#mc-seed').value)) };
    if (!(spec.runs >= 1 && spec.workers >= 1 && spec.seed >= 0)) { status('Monte Carlo: runs, workers ≥ 1 and seed ≥ 0 expected', 'error'); return; }
    set({ mc: spec });
    try { last = await runMonteCarlo(spec); } catch { return; }
    app.rerender();
  };
  if (last) show(root, last);
}

export async function runMonteCarlo({ case: c, runs, workers, seed }) {
  const n = Math.min(workers, runs);
  const p = pool(n, 'mc');
  const shards = Array.from({ length: n }, (_, k) => {
    const first = Math.floor((k * runs) / n), end = Math.floor(((k + 1) * runs) / n);
    return { firstRun: first, runs: end - first };
  });
  const done = new Array(n).fill(0);
  // Per shard: the worker's wasm memory after its first run, its largest, and at the end.
  // `growth`: [runs done in the shard, new size] each time the memory grew.
  const memory = shards.map(() => ({ first: null, peak: 0, last: null, samples: 0, growth: [] }));
  const sample = (k, bytes) => {
    if (!Number.isFinite(bytes)) return;
    const m = memory[k];
    if (m.first === null) m.first = bytes;
    else if (bytes > m.last) m.growth.push([done[k], bytes]);
    m.peak = Math.max(m.peak, bytes);
    m.last = bytes;
    m.samples++;
  };
  try {
    return await runJob(`Monte Carlo ${c}, ${runs} runs on ${n} workers`, async (_worker, onProgress) => {
      const results = await p.run(shards.map((sh, k) => (worker) => worker.call('monteCarlo', { spec: { case: c, seed, ...sh } }, {
        onProgress: ({ done: d, wasmBytes }) => { done[k] = d; sample(k, wasmBytes); onProgress({ done: done.reduce((a, b) => a + b, 0), total: runs }); },
      }).then((r) => { done[k] = sh.runs; sample(k, r.wasmBytes); onProgress({ done: done.reduce((a, b) => a + b, 0), total: runs }); return r; })));
      // Shards are consecutive runs in order, so concatenating gives run 0 … runs−1.
      const J = {};
      for (const r of results) for (const [m, v] of Object.entries(r.J)) J[m] = J[m] ? Float64Array.from([...J[m], ...v]) : Float64Array.from(v);
      const rejections = results.reduce((a, r) => a + r.rejections, 0);
      const errors = results.flatMap((r) => r.errors || []);
      return { case: c, runs, workers: n, seed, J, rejections, errors, workerMemory: memory };
    }, { onCancel: () => p.cancel() });
  } finally {
    p.close();
  }
}

// Linear interpolation between order statistics, the same rule as the engine's summary
// (crate/simulate quantile), so a sharded run reports the numbers of an unsharded one.
function quantile(sorted, p) {
  const h = (sorted.length - 1) * p, lo = Math.floor(h), hi = Math.ceil(h);
  return sorted[lo] + (h - lo) * (sorted[hi] - sorted[lo]);
}

// Each worker's engine (wasm) memory over its shard: after the first run and at the end.
const MB = (b) => `${(b / 1048576).toFixed(1)} MB`;
function memoryNote(res) {
  const m = (res.workerMemory || []).filter((x) => x.first !== null);
  if (!m.length) return '';
  return ` · engine memory per worker: ${m.map((x) => `${MB(x.first)} → ${MB(x.last)}`).join(', ')}`;
}

function show(root, res) {
  const methods = Object.keys(res.J);
  // A failed fit is J = NaN for that run and method: counted, left out of the statistics.
  const sorted = Object.fromEntries(methods.map((m) => [m, Float64Array.from(res.J[m]).filter((v) => Number.isFinite(v)).sort()]));
  const failures = Object.fromEntries(methods.map((m) => [m, res.J[m].length - sorted[m].length]));
  root.querySelector('#mc-summary').innerHTML = `<p class="small muted">Case ${res.case}, ${res.runs} runs on ${res.workers} workers, seed ${res.seed}${res.rejections ? `, ${res.rejections} rejected draws` : ''}${res.errors.length ? ` · <span class="warn">${esc(res.errors.slice(0, 3).join('; '))}</span>` : ''}${memoryNote(res)}</p>
    <div class="wide"><table class="kv"><tr><th>method</th><th>median J</th><th>q25</th><th>q75</th><th>mean</th><th>failures</th><th>99 % band coverage (500 runs, measured)</th><th></th></tr>
    ${methods.map((m) => {
      const s = sorted[m]; const mean = s.reduce((a, b) => a + b, 0) / s.length;
      // This API returns J per run, not the band's coverage: the measured 500-run values are shown.
      const cov = (CASE2_MEASURED[res.case] || {})[m];
      const note = m === 'lookup' ? 'A lookup table gives no uncertainty.' : case2Sentence(res.case, m);
      return `<tr data-method="${esc(m)}"><td>${esc(m)}</td><td data-raw="${quantile(s, 0.5)}">${num(quantile(s, 0.5))}</td><td>${num(quantile(s, 0.25))}</td><td>${num(quantile(s, 0.75))}</td><td>${num(mean)}</td><td>${failures[m]}</td><td data-k="coverage" data-raw="${cov ?? ''}">${cov === undefined ? '—' : pct(cov)}</td><td class="small note ${overConfident(cov) ? 'warn' : 'muted'}" data-k="coverage-note">${esc(note)}</td></tr>`;
    }).join('')}</table></div><p class="muted small" data-k="coverage-footnote">${esc(case2Footnote(res.case))} (The Monte Carlo API returns J per run, not the coverage of this run.)</p>`;
  // Empirical CDF on a common log-spaced axis, and a histogram density on log bins.
  const all = methods.flatMap((m) => Array.from(sorted[m])).filter((v) => v > 0);
  if (!all.length) return;
  const lo = Math.log10(Math.min(...all)), hi = Math.log10(Math.max(...all));
  // Rice's rule for the bin count; a log J axis only when J spans more than a decade.
  const total = Math.max(...methods.map((m) => sorted[m].length));
  const xLog = hi - lo > 1;
  const nb = Math.max(4, Math.min(40, Math.ceil(2 * Math.cbrt(total)))), edges = Array.from({ length: nb + 1 }, (_, i) => 10 ** (lo + ((hi - lo) * i) / nb));
  const mids = edges.slice(0, -1).map((e, i) => Math.sqrt(e * edges[i + 1]));
  const pdf = methods.map((m) => { const h = new Array(nb).fill(0); for (const v of sorted[m]) { const b = Math.min(nb - 1, Math.max(0, Math.floor(((Math.log10(v) - lo) / (hi - lo || 1)) * nb))); h[b] += 1; } return h.map((c, i) => c / sorted[m].length / (edges[i + 1] - edges[i])); });
  // The empirical CDF is a step function: evaluate it on a fine log grid so the steps show.
  const fine = Array.from({ length: 241 }, (_, i) => 10 ** (lo + ((hi - lo) * i) / 240));
  const cdf = methods.map((m) => fine.map((x) => { let k = 0; while (k < sorted[m].length && sorted[m][k] <= x) k++; return k / sorted[m].length; }));
  linePlot(root.querySelector('#mc-pdf'), { id: 'mc-pdf', title: `PDF of J, Case ${res.case}`, xLabel: 'J', yLabel: 'density', xLog, series: methods.map((m, i) => ({ label: m, stroke: color(i) })), data: [mids, ...pdf] });
  linePlot(root.querySelector('#mc-cdf'), { id: 'mc-cdf', title: `CDF of J, Case ${res.case}`, xLabel: 'J', yLabel: 'P(J ≤ x)', xLog, series: methods.map((m, i) => ({ label: m, stroke: color(i) })), data: [fine, ...cdf] });
}
