// StructuredGp through the JS API as a user calls it: the same request as GpModel.fit, the
// same numbers as the dense engine for a periodic-product kernel on scattered 2-D inputs,
// a model file that reloads to bit-identical predictions, cross-validation.
// Run: node --test tests/node/
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import * as cascal from '../../pkg/cascal.js';

cascal.initSync({ module: readFileSync(new URL('../../pkg/cascal_bg.wasm', import.meta.url)) });

let s = 12345;
const rand = () => ((s = (s * 1103515245 + 12345) % 2147483648) / 2147483648);
const n = 150;
const x = Array.from({ length: n }, () => [2 * Math.PI * rand(), 2 * Math.PI * rand()]);
const y = x.map(([a, b]) => a + 0.3 * Math.sin(4 * a) + 0.2 * Math.cos(b) * Math.sin(a) + 0.01 * (rand() - 0.5));
// thesis eq. 4.32 with n = 4 teeth, fixed hyperparameters
const kernel = { type: 'product', factors: [
  { type: 'periodic', dims: [0], period: (2 * Math.PI) / 4, lengthscale: 1.1, variance: 0.5, fixed: ['period'], bounds: { lengthscale: [0.8, 10] } },
  { type: 'periodic', dims: [0, 1], period: 2 * Math.PI, lengthscale: [1.3, 2.0], variance: 1, fixed: ['period'], bounds: { lengthscale: [0.8, 10] } },
] };
const request = { x, y, kernel, mean: { type: 'input', dim: 0 }, noise: { type: 'gaussian', variance: 1e-5 }, optimize: false };
const xq = Array.from({ length: 100 }, () => [2 * Math.PI * rand(), 2 * Math.PI * rand()]);

test('StructuredGp equals the dense GpModel at the same hyperparameters', () => {
  const st = cascal.StructuredGp.fit(request);
  const dense = cascal.GpModel.fit(request);
  assert.ok(Math.abs(st.logMarginalLikelihood() / dense.logMarginalLikelihood() - 1) < 1e-6, `${st.logMarginalLikelihood()} vs ${dense.logMarginalLikelihood()}`);
  const a = st.predict(xq);
  const b = dense.predict(xq);
  for (let i = 0; i < xq.length; i++) {
    assert.ok(Math.abs(a.mean[i] - b.mean[i]) < 1e-7, `mean ${i}: ${a.mean[i]} vs ${b.mean[i]}`);
    assert.ok(Math.abs(Math.sqrt(a.variance[i]) / Math.sqrt(b.variance[i]) - 1) < 1e-3, `std ${i}`);
  }
  const file = st.toJSON();
  assert.equal(file.format, 'cascal.structured-gp');
  assert.equal(file.fit.lattice, true);
  const back = cascal.StructuredGp.fromJSON(JSON.stringify(file));
  assert.deepEqual(back.predict(xq), a);
  const cv = st.crossValidate(5, 1);
  assert.equal(cv.foldRms.length, 5);
  assert.ok(Number.isFinite(cv.rms) && cv.rms > 0 && cv.rms < 0.1, `cv rms ${cv.rms}`);
});

test('StructuredGp optimises its hyperparameters and names kernels it cannot take', () => {
  const st = cascal.StructuredGp.fit({ ...request, optimize: { restarts: 0, maxIter: 30 } });
  const fixed = cascal.StructuredGp.fit(request);
  assert.ok(st.logMarginalLikelihood() >= fixed.logMarginalLikelihood(), 'optimisation does not lower the LML');
  assert.ok(st.toJSON().fit.optimizer.starts[0].evaluations > 1);
  assert.throws(() => cascal.StructuredGp.fit({ ...request, kernel: { type: 'matern52', lengthscale: 1 } }), (e) => e instanceof Error && /^kernel: .*GpModel\.fit/.test(e.message));
});
