// Node tests of the spectra JS API (pkg/): kernelPsd, welch, periodogram, uncertaintyPsd,
// temporalPsd, cumulativePower, errorBudget, including error messages for bad input.
// Run: node --test tests/node/
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import * as cascal from '../../pkg/cascal.js';

const { initSync, GpModel, fitGp, kernelPsd, welch, periodogram, uncertaintyPsd, temporalPsd, cumulativePower, errorBudget } = cascal;
initSync({ module: readFileSync(new URL('../../pkg/cascal_bg.wasm', import.meta.url)) });

const close = (a, b, rel, what, abs = 0) => assert.ok(Math.abs(a - b) <= rel * Math.max(Math.abs(a), Math.abs(b)) + abs, `${what}: ${a} vs ${b}`);
const fx = JSON.parse(readFileSync(new URL('../fixtures/scipy_spectra.json', import.meta.url), 'utf8'));

test('welch and periodogram match scipy through the JS API', () => {
  for (const [name, fn] of [['welch', welch], ['periodogram', periodogram]]) {
    for (const c of fx[name]) {
      const r = fn(new Float64Array(c.x), { dx: c.dx, ...c.options });
      assert.ok(r.freq instanceof Float64Array && r.psd instanceof Float64Array);
      const peak = Math.max(...c.psd);
      c.psd.forEach((p, k) => close(r.psd[k], p, 1e-10, `${name} ${JSON.stringify(c.options)} bin ${k}`, 1e-13 * peak));
    }
  }
});

test('kernelPsd: eq. 3.25, periodic lines sum to the variance', () => {
  const [sf2, l] = [1e-4, 0.05];
  const r = kernelPsd({ type: 'se', variance: sf2, lengthscale: l }, [0, 5, 10]);
  [0, 5, 10].forEach((xi, k) => close(r.psd[k], 2 * sf2 * l * Math.sqrt(2 * Math.PI) * Math.exp(-2 * Math.PI ** 2 * l * l * xi * xi), 1e-14, 'eq. 3.25'));
  const p = kernelPsd({ type: 'periodic', variance: 2, lengthscale: 0.05, period: 0.5 }, [0]);
  close(p.lines.power.reduce((a, b) => a + b, 0), 2, 1e-12, 'lines sum');
  close(p.lines.freq[1], 2, 1e-12, 'first line at 1/p');
  assert.throws(() => kernelPsd({ type: 'linear' }, [0]), /kernel\.type: expected a stationary kernel/);
  assert.throws(() => kernelPsd({ type: 'white' }, [0]), /options\.dx/);
  assert.throws(() => kernelPsd({ type: 'se' }, [-1]), /freqs\[0\]\[0\]/);
  assert.throws(() => kernelPsd({ type: 'se' }, [NaN]), /freqs\[0\]: expected a finite number/);
});

test('uncertaintyPsd: model and {cov}, exact vs Monte Carlo, errors', () => {
  const n = 20, m = 400, dx = 1e-3 * 1000 / m;
  const x = Array.from({ length: n }, (_, i) => i / (n - 1));
  const model = fitGp({ x, y: x.map(v => 1e-2 * Math.sin(9 * v)), kernel: { type: 'se', variance: 1e-4, lengthscale: 0.05 },
    noise: { type: 'gaussian', variance: 1e-8, fixed: true }, optimize: false });
  const grid = Float64Array.from({ length: m }, (_, k) => k * dx);
  const exact = uncertaintyPsd(model, grid, { method: 'exact' });
  const same = model.uncertaintyPsd(grid);
  assert.deepEqual(Array.from(exact.psd), Array.from(same.psd));
  assert.equal(exact.noiseVariance, 1e-8);
  const mc = uncertaintyPsd(model, grid, { method: 'montecarlo', samples: 400, seed: 3 });
  assert.ok(mc.stderr instanceof Float64Array && mc.jitter === 0);
  let worst = 0;
  exact.psd.forEach((p, k) => { worst = Math.max(worst, Math.abs(mc.psd[k] - p) / mc.stderr[k]); });
  assert.ok(worst < 4.5, `worst bin ${worst} SE`);
  // explicit covariance: the same Σ gives the same exact PSD
  const p = model.predict(grid, { cov: true });
  const cov = Float64Array.from(p.cov);
  for (let i = 0; i < m; i++) cov[i * m + i] += 1e-8;
  const ex2 = uncertaintyPsd({ cov }, grid);
  exact.psd.forEach((v, k) => close(ex2.psd[k], v, 1e-12, `explicit cov bin ${k}`));
  assert.throws(() => uncertaintyPsd({ cov: [1, 2, 3] }, undefined, { dx: 1 }), /source\.cov: expected a square/);
  assert.throws(() => uncertaintyPsd(model, [0, 0.1, 0.25]), /grid\[1\]|grid\[2\]/);
  assert.throws(() => uncertaintyPsd(model, grid, { method: 'mc' }), /options\.method/);
  assert.throws(() => uncertaintyPsd(model, grid, { average: 'median' }), /options\.average/);
  assert.throws(() => uncertaintyPsd(model, grid, { windw: 'hann' }), /options\.windw: expected no such option/);
  // Procedure 3 along x = v t equals the spatial PSD rescaled
  const v = 0.05;
  const t = temporalPsd(model, { trajectory: { profile: 'constant', x0: 0, speed: v, dt: dx / v, samples: m } });
  const scaled = temporalPsd({ freq: exact.freq, psd: exact.psd }, { speed: v });
  t.psd.forEach((s, k) => close(s, scaled.psd[k], 1e-8, `temporal bin ${k}`, 1e-30));
  assert.throws(() => temporalPsd({ freq: exact.freq, psd: exact.psd }, {}), /options\.speed/);
  model.free();
});

test('cumulativePower and errorBudget closed forms', () => {
  const c = cumulativePower([0, 1, 2, 3], [1, 1, 1, 1]);
  assert.equal(c.rule, 'bins');
  close(c.total, 4, 1e-15, 'bins total');
  close(c.sigma3, 6, 1e-15, '3σ');
  assert.throws(() => cumulativePower([0, 1], [1]), /psd: expected 2 values/);
  const [s0, wc] = [1e-6, 2 * Math.PI * 10];
  const r = errorBudget({ freq: { from: 1e-5, to: 1e8, points: 200001 }, plant: { num: [1], den: [1] }, controller: { num: [wc], den: [1, 0] },
    sources: [{ name: 'sensor', at: 'sensor', psd: { white: s0 } }, { name: 'floor', at: 'output', psd: { white: 1e-8 } }] });
  close(r.contributions[0].variance, s0 * wc / 4, 2e-6, 'S0 ωc/4');
  close(r.total.variance, r.contributions[0].variance + r.contributions[1].variance, 1e-13, 'sum');
  assert.equal(r.ranking.length, 2);
  assert.throws(() => errorBudget({ freq: [1, 2], plant: { num: [1], den: [1] }, controller: { num: [1], den: [1] }, sources: [{ name: 'a', at: 'nowhere', psd: { white: 1 } }] }), /sources\[0\]\.at/);
  assert.throws(() => errorBudget({ freq: [1, 2], plant: { num: [1] }, controller: { num: [1], den: [1] }, sources: [] }), /plant\.den/);
});

test('errorBudget takes a source PSD as a bare Float64Array aligned with freq', () => {
  const freq = Float64Array.from({ length: 100 }, (_, i) => 0.5 + i);
  const psd = freq.map((f) => 1e-8 / (1 + (f / 20) ** 2));
  const spec = (source) => ({ freq, plant: { num: [1], den: [1] }, controller: { num: [2 * Math.PI * 10], den: [1, 0] }, sources: [{ name: 's', at: 'sensor', psd: source }] });
  const bare = cascal.errorBudget(spec(psd));
  const table = cascal.errorBudget(spec({ freq, psd }));
  assert.equal(bare.total.variance, table.total.variance);
  assert.ok(bare.total.variance > 0);
  assert.throws(() => cascal.errorBudget(spec(psd.slice(1))), (e) => e instanceof Error && /^sources\[0\]\.psd: expected 100 PSD values, one per budget frequency/.test(e.message) && e.kind === 'shapeMismatch');
});
