// Node tests of pkg/ exactly as a user imports it in Node 20: initSync with the wasm bytes.
// Run: node --test tests/node/
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import * as cascal from '../../pkg/cascal.js';

const { initSync, version, GpModel, fitGp, kernelInfo, kernelMatrix, parseCsv } = cascal;
initSync({ module: readFileSync(new URL('../../pkg/cascal_bg.wasm', import.meta.url)) });

const close = (a, b, rel, what) => assert.ok(Math.abs(a - b) <= rel * Math.max(Math.abs(a), Math.abs(b)), `${what}: ${a} vs ${b}`);

test('version matches Cargo.toml', () => {
  const cargo = readFileSync(new URL('../../Cargo.toml', import.meta.url), 'utf8');
  assert.equal(version(), cargo.match(/^version = "(.*)"/m)[1]);
});

test('fit and predict agree with scikit-learn fixtures through the JS API', () => {
  const fx = JSON.parse(readFileSync(new URL('../fixtures/sklearn_gp.json', import.meta.url), 'utf8'));
  for (const c of fx.cases) {
    const m = fitGp({ x: c.x, y: c.y, kernel: c.kernel, noise: { type: 'gaussian', variance: c.noise_variance, fixed: true }, optimize: false });
    close(m.logMarginalLikelihood(), c.lml, 1e-8, `${c.name} lml`);
    const p = m.predict(c.xq, { cov: true });
    assert.ok(p.mean instanceof Float64Array && p.variance instanceof Float64Array && p.cov instanceof Float64Array);
    c.std.forEach((s, i) => close(Math.sqrt(p.variance[i]), s, 1e-8, `${c.name} std[${i}]`));
    c.mean.forEach((v, i) => assert.ok(Math.abs(p.mean[i] - v) <= 1e-8 * Math.abs(v) + 1e-12, `${c.name} mean[${i}]`));
    m.free();
  }
});

test('one-point GP closed form, typed arrays and {data, dims} inputs', () => {
  const [s2, l, sn2, x0, y0] = [1.7, 0.8, 0.3, 0.4, 2.5];
  const m = fitGp({ x: { data: new Float64Array([x0]), dims: 1 }, y: new Float64Array([y0]), kernel: { type: 'se', variance: s2, lengthscale: l },
    mean: { type: 'input', dim: 0 }, noise: { type: 'gaussian', variance: sn2, fixed: true }, optimize: false });
  const r = y0 - x0;
  close(m.logMarginalLikelihood(), -0.5 * r * r / (s2 + sn2) - 0.5 * Math.log(s2 + sn2) - 0.5 * Math.log(2 * Math.PI), 1e-14, 'lml');
  const p = m.predict(new Float64Array([1.1]));
  const kq = s2 * Math.exp(-0.5 * ((1.1 - x0) / l) ** 2);
  close(p.mean[0], 1.1 + kq / (s2 + sn2) * r, 1e-14, 'mean');
  close(p.variance[0], s2 - kq * kq / (s2 + sn2), 1e-13, 'variance');
  assert.equal(p.cov, undefined);
});

test('optimised fit: fitted spec, report, model file round trip, seeded samples', () => {
  const n = 80;
  const x = Array.from({ length: n }, (_, k) => [k / (n - 1)]);
  const y = x.map(([v], k) => Math.sin(6 * v) + 0.05 * Math.sin(1234.567 * k));
  const m = fitGp({ x, y, kernel: { type: 'se', lengthscale: 0.3 }, noise: { type: 'gaussian', variance: 1e-2 }, optimize: { restarts: 2, seed: 5 } });
  const k = m.kernel();
  assert.equal(k.type, 'se');
  assert.ok(k.lengthscale > 0.05 && k.lengthscale < 2, `lengthscale ${k.lengthscale}`);
  const rep = m.report();
  assert.equal(rep.optimizer.starts.length, 3);
  assert.equal(rep.jitter, m.jitter());
  assert.ok(rep.logMarginalLikelihood === m.logMarginalLikelihood());
  const text = JSON.stringify(m);
  const back = GpModel.fromJSON(text);
  const xq = Array.from({ length: 33 }, (_, i) => i / 32);
  const [a, b] = [m.predict(xq, { cov: true }), back.predict(xq, { cov: true })];
  assert.deepEqual(Array.from(b.mean), Array.from(a.mean));
  assert.deepEqual(Array.from(b.variance), Array.from(a.variance));
  assert.deepEqual(Array.from(b.cov), Array.from(a.cov));
  const s1 = m.sample(xq, 4, 9), s2 = m.sample(xq, 4, 9), s3 = m.sample(xq, 4, 10);
  assert.equal(s1.length, 4 * 33);
  assert.deepEqual(Array.from(s1), Array.from(s2));
  assert.notDeepEqual(Array.from(s1), Array.from(s3));
});

test('kernelInfo names every hyperparameter; kernelMatrix matches the closed form', () => {
  const spec = { type: 'product', factors: [
    { type: 'periodic', dims: [0], period: Math.PI / 2, lengthscale: [0.8], variance: 1e-4, fixed: ['period'] },
    { type: 'periodic', dims: [0, 1], period: 2 * Math.PI, lengthscale: [1.0, 1.0] }] };
  const info = kernelInfo(spec);
  assert.deepEqual(info.hyperparameters.map(h => h.path), [
    'factors[0].variance', 'factors[0].lengthscale[0]', 'factors[0].period',
    'factors[1].variance', 'factors[1].lengthscale[0]', 'factors[1].lengthscale[1]', 'factors[1].period']);
  assert.equal(info.hyperparameters[2].fixed, true);
  assert.equal(info.inputDims, 2);
  const K = kernelMatrix({ type: 'se', variance: 2, lengthscale: 0.5 }, [[0], [1]], [[0], [0.5], [2]]);
  assert.equal(K.length, 6);
  close(K[4], 2 * Math.exp(-0.5 * 1), 1e-15, 'K[1][1]');
  const W = kernelMatrix({ type: 'white', variance: 0.3 }, [[0], [1]]);
  assert.deepEqual(Array.from(W), [0.3, 0, 0, 0.3]);
});

test('parseCsv: columns as Float64Arrays, units, errors naming file, line and column', () => {
  const t = parseCsv('ptb_z;theo_z\r\n10;20\r\n\r\n30;40\r\n', { units: { ptb_z: 'deg' }, name: 'bench.csv' });
  assert.deepEqual(t.columns, ['ptb_z', 'theo_z']);
  assert.equal(t.rows, 2);
  assert.ok(t.data.ptb_z instanceof Float64Array);
  close(t.data.ptb_z[1], 30 * Math.PI / 180, 1e-15, 'deg');
  assert.equal(t.data.theo_z[1], 40);
  assert.throws(() => parseCsv('a,b\n1,2\n3,x\n', { name: 'bench.csv' }), { message: 'bench.csv: line 3, column 2: column "b": expected a number, found "x"' });
  assert.throws(() => parseCsv('a,b\n1,2,3\n', { name: 'f.csv' }), /f\.csv: line 2: expected 2 fields/);
  assert.throws(() => parseCsv('a\n1\n', { units: 'gon' }), /options\.units/);
});

test('malformed input throws Error naming the field, and the instance still fits correctly', () => {
  const good = { x: [[0], [0.5], [1]], y: [0, 1, 0.5], kernel: { type: 'se', lengthscale: 0.7, variance: 1 }, noise: { type: 'gaussian', variance: 0.1, fixed: true }, optimize: false };
  const before = fitGp(good).logMarginalLikelihood();
  const bad = [
    [undefined, /fit: expected an object/],
    [{ ...good, y: [0, NaN, 1] }, /y\[1\]: expected a finite number/],
    [{ ...good, y: [0, 1] }, /^Error: y: expected 3 values/],
    [{ ...good, x: [[0], [Infinity], [1]] }, /x\[1\]\[0\]: expected a finite number/],
    [{ ...good, x: [[0], [1, 2], [1]] }, /x\[1\]: expected 1 values/],
    [{ ...good, kernel: { type: 'nope' } }, /kernel\.type/],
    [{ ...good, kernel: { type: 'sum', terms: [{ type: 'se', lengthscale: -1 }] } }, /kernel\.terms\[0\]\.lengthscale/],
    [{ ...good, kernel: 'se' }, /kernel/],
    [{ ...good, noise: { type: 'fixed', variances: [1] } }, /noise\.variances/],
    [{ ...good, optimize: { restarts: -1 } }, /optimize\.restarts/],
    [{ ...good, mean: { type: 'input', dim: 5 } }, /mean\.dim/],
    [{ ...good, x: [] }, /x/],
    [{ ...good, extra: 1 }, /extra/],
    [{ ...good, x: { data: new Float64Array(3), dims: 0 } }, /x\.dims/],
    [{ ...good, x: Array.from({ length: 20000 }, (_, i) => [i]), y: new Float64Array(20000) }, /over the budget/],
  ];
  for (const [req, pattern] of bad) {
    assert.throws(() => fitGp(req), (e) => e instanceof Error && pattern.test(String(e)), `${JSON.stringify(req)?.slice(0, 80)}`);
  }
  assert.throws(() => kernelInfo({ type: 'se', fixed: ['period'] }), /kernel\.fixed\[0\]/);
  assert.throws(() => kernelMatrix({ type: 'se' }, [[0]], [[0, 1]]), /xb/);
  assert.throws(() => GpModel.fromJSON('{"format": "other"}'), /format/);
  assert.throws(() => GpModel.fromJSON('not json'), /model: expected JSON text/);
  const m = fitGp(good);
  assert.throws(() => m.predict([[0, 1]]), /xq: expected 1 columns/);
  assert.throws(() => m.sample([[0]], -1, 0), /n: expected a non-negative whole number/);
  assert.throws(() => m.sample([[0]], 1, 0.5), /seed/);
  // the same wasm instance is intact: identical LML and a valid optimised fit
  assert.equal(fitGp(good).logMarginalLikelihood(), before);
  const opt = fitGp({ ...good, optimize: { restarts: 1 } });
  assert.ok(opt.logMarginalLikelihood() >= before);
});

test('parseCsv warns when an angle column spans many turns (degrees read as radians)', () => {
  const rows = Array.from({ length: 20 }, (_, i) => `${(i * 18).toFixed(1)},${(i * 18 + 0.01).toFixed(2)}`);
  const deg = parseCsv(`ptb_z,theo_z\n${rows.join('\n')}\n`, { name: 'deg.csv' });
  assert.equal(deg.rows, 20);
  assert.ok(deg.warnings.length >= 1 && /ptb_z/.test(deg.warnings[0]) && /deg/.test(deg.warnings[0]), JSON.stringify(deg.warnings));
  assert.deepEqual(parseCsv(`ptb_z,theo_z\n${rows.join('\n')}\n`, { name: 'deg.csv', units: 'deg' }).warnings, []);
});
