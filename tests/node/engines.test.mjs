// GpModel's engines through the JS API as a user calls them: the same request on the Fourier
// and the dense engine gives the same numbers for a periodic-product kernel on scattered 2-D
// inputs; "auto" picks the engine the cost model expects to be cheapest and says why; model
// files reload on their engine to bit-identical predictions; engine "fourier" replaces the
// removed StructuredGp class, whose old files still load through GpModel.fromJSON.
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

const fourier = { ...request, engine: 'fourier' };
const dense = { ...request, engine: 'dense' };

test('the Fourier engine equals the dense engine at the same hyperparameters', () => {
  const st = cascal.fitGp(fourier);
  const d = cascal.fitGp(dense);
  assert.equal(st.engine, 'fourier');
  assert.equal(d.engine, 'dense');
  assert.equal(st.report().engine.reason, 'requested');
  assert.ok(Math.abs(st.logMarginalLikelihood() / d.logMarginalLikelihood() - 1) < 1e-6, `${st.logMarginalLikelihood()} vs ${d.logMarginalLikelihood()}`);
  const a = st.predict(xq);
  const b = d.predict(xq);
  for (let i = 0; i < xq.length; i++) {
    assert.ok(Math.abs(a.mean[i] - b.mean[i]) < 1e-7, `mean ${i}: ${a.mean[i]} vs ${b.mean[i]}`);
    assert.ok(Math.abs(Math.sqrt(a.variance[i]) / Math.sqrt(b.variance[i]) - 1) < 1e-3, `std ${i}`);
  }
  // the covariance too (Φ W Φᵀ against K** − K*ᵀ K̃⁻¹ K*)
  const [ca, cb] = [st.predict(xq.slice(0, 10), { cov: true }).cov, d.predict(xq.slice(0, 10), { cov: true }).cov];
  for (let i = 0; i < 100; i++) assert.ok(Math.abs(ca[i] - cb[i]) <= 1e-3 * Math.abs(cb[Math.floor(i / 10) * 11]), `cov ${i}`);
  const file = st.toJSON();
  assert.equal(file.format, 'cascal.gp');
  assert.equal(file.engine, 'fourier');
  assert.equal(file.fit.lattice, true);
  const back = cascal.GpModel.fromJSON(JSON.stringify(file));
  assert.equal(back.engine, 'fourier');
  assert.deepEqual(back.predict(xq), a);
  for (const m of [st, d]) {
    const cv = m.crossValidate(5, 1);
    assert.equal(cv.foldRms.length, 5);
    assert.ok(Number.isFinite(cv.rms) && cv.rms > 0 && cv.rms < 0.1, `cv rms ${cv.rms}`);
  }
  // the two engines' cross-validations agree (same folds, same posterior up to truncation)
  assert.ok(Math.abs(st.crossValidate(5, 1).rms / d.crossValidate(5, 1).rms - 1) < 1e-4);
});

test('auto: dense for few points, Fourier for many, dense where only dense is exact', () => {
  const few = cascal.fitGp({ ...request, x: x.slice(0, 20), y: y.slice(0, 20) });
  assert.equal(few.engine, 'dense');
  assert.match(few.report().engine.reason, /dense engine is expected to take/);
  const m = 20000;
  const sweep = Array.from({ length: m }, (_, i) => (2 * Math.PI * i) / m);
  const reading = sweep.map((t) => t + 1e-3 * Math.sin(3 * t) + 2e-4 * Math.cos(7 * t));
  const encoder = { x: reading, y: sweep, mean: { type: 'input', dim: 0 }, noise: { type: 'gaussian', variance: 1e-10, bounds: [1e-14, 1e-4] },
    kernel: { type: 'periodic', period: 2 * Math.PI, lengthscale: 1, variance: 1e-6, fixed: ['period'], bounds: { lengthscale: [0.3, 10], variance: [1e-12, 1e-2] } },
    optimize: { restarts: 0, maxIter: 30 } };
  const many = cascal.fitGp(encoder);
  assert.equal(many.engine, 'fourier');
  assert.match(many.report().engine.reason, /Fourier engine .* is expected to take/);
  const q = [0.5, 1.5, 4];
  const p = many.predict(q);
  for (let i = 0; i < q.length; i++) {
    // the truth is the sweep angle whose reading is q (one Newton step from q suffices at 1e-3)
    const t = q[i] - 1e-3 * Math.sin(3 * q[i]) - 2e-4 * Math.cos(7 * q[i]);
    assert.ok(Math.abs(p.mean[i] - t) < 2e-5, `encoder ${i}: ${p.mean[i]} vs ${t}`);
  }
  const se = cascal.fitGp({ ...request, kernel: { type: 'matern52', lengthscale: 1 }, optimize: false });
  assert.equal(se.engine, 'dense');
  assert.match(se.report().engine.reason, /only the dense engine is exact/);
});

test('engine "fourier" replaces StructuredGp, whose files still load through GpModel.fromJSON', () => {
  assert.equal(cascal.StructuredGp, undefined);
  const st = cascal.fitGp({ ...fourier, optimize: { restarts: 0, maxIter: 4 } });
  assert.ok(st instanceof cascal.GpModel);
  assert.equal(st.engine, 'fourier');
  const fixed = cascal.fitGp(fourier);
  assert.ok(st.logMarginalLikelihood() >= fixed.logMarginalLikelihood(), 'optimisation does not lower the LML');
  assert.ok(st.report().optimizer.starts[0].evaluations > 1);
  // a file written by the former StructuredGp: format cascal.structured-gp, version 1
  const { format, version, engine, ...body } = fixed.toJSON();
  const old = cascal.GpModel.fromJSON({ ...body, format: 'cascal.structured-gp', version: 1, tolerance: body.fourier.tolerance, maxFeatures: body.fourier.maxFeatures });
  assert.equal(old.engine, 'fourier');
  assert.deepEqual(old.predict(xq.slice(0, 5)), fixed.predict(xq.slice(0, 5)));
  assert.throws(() => cascal.fitGp({ ...fourier, kernel: { type: 'matern52', lengthscale: 1 } }), (e) => e instanceof Error && /^engine: .*no exact Fourier basis.*use engine "dense"/.test(e.message));
  assert.throws(() => cascal.fitGp({ ...request, engine: 'sparse' }), (e) => e instanceof Error && /^engine: expected one of "auto", "dense", "fourier"/.test(e.message));
});

test('errors keep their messages and carry machine-readable kind and field', () => {
  const caught = (f) => { try { f(); } catch (e) { return e; } assert.fail('expected an Error'); };
  const e = caught(() => cascal.fitGp({ ...request, engine: 'sparse' }));
  assert.ok(e instanceof Error);
  assert.equal(e.kind, 'invalidField');
  assert.equal(e.field, 'engine');
  assert.match(e.message, /^engine: expected one of/);
  const shape = caught(() => cascal.fitGp({ ...request, y: y.slice(1) }));
  assert.equal(shape.kind, 'shapeMismatch');
  assert.equal(shape.field, 'y');
  const csv = caught(() => cascal.parseCsv('a,b\n1,2\n3,x\n', { name: 'bench.csv' }));
  assert.equal(csv.kind, 'csv');
  assert.equal(csv.field, 'bench.csv');
  assert.equal(csv.line, 3);
  assert.equal(csv.column, 2);
  const big = caught(() => cascal.fitGp({ x: Array.from({ length: 60000 }, (_, i) => i), y: Array.from({ length: 60000 }, (_, i) => i), kernel: { type: 'se' }, optimize: false }));
  assert.equal(big.kind, 'tooLarge');
});
