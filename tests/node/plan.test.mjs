// Node tests of planCalibration (where to measure next, thesis ch. 6) and of the spectra
// bindings that feed it: a plan on a fitted GpModel or a cascade stage equals the plan on the
// explicit kernel/noise/existing request; greedy's metric curve never rises; errors name the
// field; errorBudget's requirement verdict; uncertaintyPsd of a Cascade and of a 2-D path.
// Run: node --test tests/node/
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import * as cascal from '../../pkg/cascal.js';

const { initSync, fitGp, fitCascade, planCalibration, uncertaintyPsd, errorBudget, simulateCpa, cpaPreset } = cascal;
initSync({ module: readFileSync(new URL('../../pkg/cascal_bg.wasm', import.meta.url)) });

const lin = (n, a = 0, b = 1) => Array.from({ length: n }, (_, i) => a + ((b - a) * i) / (n - 1));
const close = (a, b, rel, what, abs = 0) => assert.ok(Math.abs(a - b) <= rel * Math.max(Math.abs(a), Math.abs(b)) + abs, `${what}: ${a} vs ${b}`);
const X = lin(12, 0, 1).map((v, i) => v + 0.013 * Math.sin(7 * i));
const Y = X.map((v) => Math.sin(2 * Math.PI * 1.5 * v) + 0.02 * Math.cos(17 * v));
const SE = { type: 'se', lengthscale: 0.3, variance: 1 };
const model = () => fitGp({ x: X, y: Y, kernel: SE, noise: { type: 'gaussian', variance: 1e-3 }, optimize: { restarts: 0, maxIter: 30 } });
const CAND = lin(101, -0.2, 1.2);
const PLANS = [
  { metric: { type: 'rmsStd' }, maxPoints: 8 },
  { metric: { type: 'maxStd', grid: lin(57, -0.2, 1.2) }, maxPoints: 6 },
  { metric: { type: 'bandPower', band: [0.5, 3] }, maxPoints: 6 },
  { metric: { type: 'totalPower' }, maxPoints: 5, strategy: 'equidistant' },
  { metric: { type: 'rmsStd' }, maxPoints: 5, strategy: 'random', seed: 3 },
];

// the model's prior as an explicit request: fitted kernel, noise and training inputs
const explicit = (m) => ({ kernel: m.kernel(), noise: m.noise(), existing: m.toJSON().x });

const samePlan = (a, b, what) => {
  assert.deepEqual(a.indices, b.indices, `${what}: indices`);
  assert.equal(a.metric.length, b.metric.length, `${what}: metric length`);
  a.metric.forEach((v, i) => close(v, b.metric[i], 1e-9, `${what}: metric[${i}]`, 1e-300));
  assert.deepEqual([...a.points.data], [...b.points.data], `${what}: points`);
};

test('a plan on a fitted GpModel equals the plan on its explicit kernel/noise/existing', () => {
  const m = model();
  for (const p of PLANS) {
    const req = { candidates: CAND, ...p };
    const a = planCalibration(req, m);
    const b = planCalibration({ ...req, ...explicit(m) });
    const c = m.planCalibration(req);
    const d = planCalibration({ ...req, model: m });
    samePlan(a, b, `${p.metric.type}/${p.strategy ?? 'greedy'} model vs explicit`);
    samePlan(a, c, 'free function vs method');
    samePlan(a, d, 'second argument vs request.model');
    assert.ok(a.points.data instanceof Float64Array && a.points.dims === 1);
    assert.ok(a.metric instanceof Float64Array && a.metric.length === a.indices.length + 1);
    assert.ok(Array.isArray(a.indices));
    assert.equal(a.metricType, p.metric.type);
    assert.equal(a.hyperparametersFixed, true);
    a.indices.forEach((k, i) => assert.equal(a.points.data[i], CAND[k]));
  }
});

test('greedy metric curves never rise; a target stops the plan', () => {
  const m = model();
  for (const type of ['rmsStd', 'maxStd', 'totalPower', 'bandPower']) {
    const metric = type === 'bandPower' ? { type, band: [0.2, 4] } : { type };
    const r = planCalibration({ candidates: CAND, metric, maxPoints: 12 }, m);
    for (let i = 1; i < r.metric.length; i++) assert.ok(r.metric[i] <= r.metric[i - 1] * (1 + 1e-12), `${type}: metric[${i}] = ${r.metric[i]} > ${r.metric[i - 1]}`);
    assert.equal(r.reached, false);
    assert.equal(r.n, null);
    const target = r.metric[4];
    const t = planCalibration({ candidates: CAND, metric, maxPoints: 12, target }, m);
    assert.equal(t.reached, true);
    assert.ok(t.n <= 4 && t.indices.length === t.n, `${type}: n = ${t.n}`);
  }
});

test('a plan on a cascade stage equals the plan on that stage model and on its explicit prior', () => {
  const x = lin(10);
  const stages = [
    { input: x, target: x.map((v) => v + 0.01 * Math.sin(6 * v)), kernel: SE, mean: { type: 'input', dim: 0 }, noise: { type: 'gaussian', variance: 1e-4 }, optimize: false },
    { input: x, reference: x.map((v) => v + 0.02), kernel: SE, mean: { type: 'input', dim: 0 }, noise: { type: 'gaussian', variance: 1e-4 }, optimize: false },
  ];
  const c = fitCascade({ stages, propagation: 'full' });
  const req = { candidates: CAND, metric: { type: 'rmsStd' }, maxPoints: 5 };
  const s0 = planCalibration(req, c);
  samePlan(s0, planCalibration({ ...req, stage: 0 }, c), 'stage defaults to 0');
  samePlan(s0, planCalibration({ ...req, ...explicit(c.stage(0)) }), 'cascade stage 0 vs explicit');
  samePlan(s0, planCalibration({ ...req, cascade: c }), 'request.cascade');
  const s1 = c.planCalibration({ ...req, stage: 1 });
  samePlan(s1, c.stage(1).planCalibration(req), 'cascade stage 1 vs its GpModel');
  assert.throws(() => planCalibration({ ...req, stage: 2 }, c), (e) => e.kind === 'invalidField' && e.field === 'stage' && /below 2/.test(e.message));
  assert.throws(() => planCalibration({ ...req, stage: 0 }, c.stage(0)), (e) => e.field === 'stage');
});

test('plan errors name the field, and the model stays usable after one', () => {
  const m = model();
  const ok = { candidates: CAND, metric: { type: 'rmsStd' }, maxPoints: 3 };
  const cases = [
    [{ ...ok, candidates: undefined }, 'candidates'],
    [{ ...ok, candidates: [0, NaN, 1] }, 'candidates[1]'],
    [{ ...ok, candidates: [[0, 1], [1, 2]] }, 'candidates'],
    [{ ...ok, metric: { type: 'bandPower', band: [3, 1] } }, 'metric.band'],
    [{ ...ok, metric: { type: 'rmsStd', band: [1, 3] } }, 'metric.band'],
    [{ ...ok, metric: { type: 'loudness' } }, 'metric.type'],
    [{ ...ok, maxPoints: 0 }, 'maxPoints'],
    [{ ...ok, maxPoints: 2.5 }, 'maxPoints'],
    [{ ...ok, maxPoints: undefined }, 'maxPoints'],
    [{ ...ok, kernel: SE }, 'kernel'],
  ];
  for (const [req, field] of cases) {
    assert.throws(() => planCalibration(req, m), (e) => {
      assert.ok(e instanceof Error);
      assert.ok(['invalidField', 'shapeMismatch'].includes(e.kind), `${field}: kind ${e.kind}`);
      assert.ok(e.field.startsWith(field), `expected field ${field}, got ${e.field}: ${e.message}`);
      return true;
    });
  }
  assert.throws(() => planCalibration(ok, { not: 'a model' }), (e) => e.field === 'source');
  assert.throws(() => planCalibration({ ...ok, model: m, cascade: m }), (e) => e.field === 'cascade');
  assert.throws(() => planCalibration(ok), (e) => e.field === 'kernel');
  // the instance survives every error above
  assert.equal(m.predict([0.5]).mean.length, 1);
  assert.equal(planCalibration(ok, m).indices.length, 3);
});

test('2-D plan on CPA stage 0 candidates: points are {data, dims: 2} rows of the candidates', () => {
  const s = simulateCpa({ seed: 1, n1: 16 });
  const p = cpaPreset({ axis: 0 });
  const target = s.stage0.theodolite.data.filter((_, i) => i % 2 === 0);
  const c = fitCascade({ ...p, stages: [{ ...p.stages[0], input: s.stage0.ptb, target }, { ...p.stages[1], input: s.stage1.cpa, reference: s.stage1.ptb }] });
  const g = lin(12, -0.05, 0.05);
  const cand = g.flatMap((a) => g.map((b) => [a, b]));
  const r = planCalibration({ candidates: cand, metric: { type: 'rmsStd' }, maxPoints: 4 }, c);
  assert.equal(r.points.dims, 2);
  assert.equal(r.points.data.length, 8);
  r.indices.forEach((k, i) => assert.deepEqual([r.points.data[2 * i], r.points.data[2 * i + 1]], cand[k]));
});

test('errorBudget requirement: pass/fail, margin and shrink factors', () => {
  const spec = (rms) => ({
    freq: { from: 1e-2, to: 1e3, points: 4001 },
    plant: { num: [1], den: [1, 0, 0] },
    controller: { num: [100, 1000], den: [1] },
    sources: [
      { name: 'calibration', at: 'sensor', psd: { white: 1e-12 } },
      { name: 'sensor noise', at: 'sensor', psd: { white: 1e-14 } },
    ],
    requirement: { rms, band: [1e-2, 1e3] },
  });
  const free = errorBudget({ ...spec(1), requirement: undefined });
  assert.equal(free.requirement, null);
  const total = free.total.rms;
  const pass = errorBudget(spec(2 * total)).requirement;
  assert.equal(pass.pass, true);
  assert.equal(pass.unit, 'rms');
  close(pass.margin, total, 1e-3, 'margin = required − achieved');
  assert.ok(pass.sources.every((s) => s.shrink === null || s.shrink < 1), 'headroom: shrink < 1');
  const fail = errorBudget(spec(0.5 * total)).requirement;
  assert.equal(fail.pass, false);
  assert.ok(fail.margin < 0);
  const cal = fail.sources.find((s) => s.name === 'calibration');
  assert.ok(cal.shrink > 1, `calibration must shrink: ${cal.shrink}`);
  assert.ok(cal.share > 1, 'over its share of the allowed variance');
  assert.ok(free.total.lines.freq instanceof Float64Array);
  assert.throws(() => errorBudget({ ...spec(1), requirement: { rms: 1, variance: 1 } }), (e) => e.field.startsWith('requirement'));
});

test('uncertaintyPsd of a Cascade equals the explicit {cov} from its predict; a 2-D path needs dx', () => {
  const x = lin(10);
  const base = { kernel: SE, mean: { type: 'input', dim: 0 }, noise: { type: 'gaussian', variance: 1e-4 }, optimize: false };
  const stages = [{ ...base, input: x, target: x.map((v) => v + 0.01 * Math.sin(6 * v)) }, { ...base, input: x, reference: x.map((v) => v + 0.02) }];
  const grid = lin(64, 0, 1);
  const dx = 1 / 63;
  for (const propagation of ['full', 'diagonal']) {
    const c = fitCascade({ stages, propagation });
    const p = c.predict(grid, { cov: true });
    const m = grid.length;
    const cov = Float64Array.from(p.cov);
    for (let i = 0; i < m; i++) cov[i * m + i] += p.parts.upstream[i] + p.parts.noise;
    const a = uncertaintyPsd(c, grid);
    const b = uncertaintyPsd({ cov }, grid);
    const d = c.uncertaintyPsd(grid, { dx });
    a.psd.forEach((v, k) => close(v, b.psd[k], 1e-9, `${propagation} bin ${k}`, 1e-300));
    a.psd.forEach((v, k) => close(v, d.psd[k], 1e-9, `${propagation} method bin ${k}`, 1e-300));
    close(a.noiseVariance, p.parts.noise, 1e-12, 'noise on the diagonal', 1e-300);
    const latent = c.uncertaintyPsd(grid, { includeNoise: false });
    assert.ok(latent.totalPower <= a.totalPower);
  }
  // a 2-D path: an azimuth sweep at fixed elevation on CPA stage 0
  const s = simulateCpa({ seed: 1, n1: 16 });
  const pre = cpaPreset({ axis: 0 });
  const target = s.stage0.theodolite.data.filter((_, i) => i % 2 === 0);
  const cpa = fitCascade({ ...pre, stages: [{ ...pre.stages[0], input: s.stage0.ptb, target }, { ...pre.stages[1], input: s.stage1.cpa, reference: s.stage1.ptb }] });
  const az = lin(48, -0.05, 0.05);
  const path = { data: Float64Array.from(az.flatMap((a) => [a, 0.01])), dims: 2 };
  const st0 = cpa.stage(0);
  assert.throws(() => uncertaintyPsd(st0, path), (e) => e.field === 'grid' && /options\.dx/.test(e.message));
  const u = uncertaintyPsd(st0, path, { dx: az[1] - az[0] });
  const pc = st0.predict(path, { cov: true });
  const cov = Float64Array.from(pc.cov);
  const nv = u.noiseVariance;
  for (let i = 0; i < 48; i++) cov[i * 48 + i] += nv;
  const e = uncertaintyPsd({ cov }, undefined, { dx: az[1] - az[0] });
  u.psd.forEach((v, k) => close(v, e.psd[k], 1e-9, `2-D path bin ${k}`, 1e-300));
  // the whole CPA cascade along the same path (its final stage reads CPA angles)
  const w = uncertaintyPsd(cpa, path, { dx: az[1] - az[0] });
  assert.ok(w.totalPower > 0 && w.freq.length > 0);
});
