// Node tests of the 2-DOF CPA case through pkg/ (thesis §4.5): simulateCpa, cpaPreset through
// fitCascade (the engine choice puts stage 1 on the Fourier engine), fitCpa (its shorthand),
// the model file, progress events and fitCpaLookup as a user calls them; the held-out RMS
// equals the former two-stage pipeline's (tests/bench/cpa_fitcpa_reference.json); bad
// requests are JS Errors naming the field, and the instance keeps working.
// Run: node --test tests/node/
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import * as cascal from '../../pkg/cascal.js';

const { initSync, simulateCpa, cpaPreset, fitCpa, fitCpaLookup, fitCascade, Cascade, estimateCascade } = cascal;
initSync({ module: readFileSync(new URL('../../pkg/cascal_bg.wasm', import.meta.url)) });

const column = (p, d) => Float64Array.from({ length: p.data.length / p.dims }, (_, i) => p.data[i * p.dims + d]);
const rms = (a, b) => Math.sqrt(a.reduce((s, v, i) => s + (v - b[i]) ** 2, 0) / a.length);

test('simulateCpa grids and cpaPreset kernels', () => {
  const s = simulateCpa({ seed: 1, n1: 400 });
  assert.equal(s.stage0.ptb.dims, 2);
  assert.equal(s.stage0.ptb.data.length, 50);
  assert.equal(s.stage1.cpa.data.length, 800);
  assert.equal(s.heldOut.truth.data[0], Math.PI / 20);
  assert.equal(s.stage0.theodolite.dims, 2);
  assert.equal(s.stage0.theodolite.data.length, 50);
  const p = cpaPreset({ axis: 1, teeth: 6 });
  assert.equal(p.propagation, 'none');
  assert.equal(p.stages[1].kernel.type, 'product');
  assert.ok(Math.abs(p.stages[1].kernel.factors[0].period - (2 * Math.PI) / 6) < 1e-15);
  assert.equal(cpaPreset({ axis: 0, form: 'sum' }).stages[1].kernel.type, 'sum');
  assert.equal(p.stages[1].fourier.tolerance, 1e-10);
  assert.deepEqual(p.stages[0].optimize, { restarts: 0, maxIter: 60, seed: 0 });
});

// cpaPreset + the readings of each stage: the request fitCascade takes
const withData = (preset, s, axis) => ({
  ...preset,
  stages: [
    { ...preset.stages[0], input: s.stage0.ptb, target: column(s.stage0.theodolite, axis) },
    { ...preset.stages[1], input: s.stage1.cpa, reference: s.stage1.ptb },
  ],
});

test('fitCascade(cpaPreset) at N1 = 6400 gives the held-out RMS of the former fitCpa pipeline', () => {
  const reference = JSON.parse(readFileSync(new URL('../bench/cpa_fitcpa_reference.json', import.meta.url), 'utf8')).runs;
  const s = simulateCpa({ seed: 0 });
  for (const axis of [0, 1]) {
    const c = fitCascade(withData(cpaPreset({ axis }), s, axis));
    assert.deepEqual(c.report().stages.map((st) => st.engine), ['dense', 'fourier']);
    const held = rms(c.predict(s.heldOut.cpa).mean, column(s.heldOut.truth, axis));
    const old = reference.find((r) => r.seed === 0 && r.mode === 'none' && r.axis === axis).heldOutRms;
    // native and wasm libm differ in the last bits; the floor is 1e-9 relative
    assert.ok(Math.abs(held / old - 1) <= 1e-9, `axis ${axis}: ${held} vs the former pipeline's ${old}`);
  }
});

test('the CPA cascade calibrates between the grid points; band parts; model file; progress; lookup baseline', () => {
  const s = simulateCpa({ seed: 2, teeth: 2, n1: 1600 });
  const req = (axis) => ({
    stage0: { input: s.stage0.ptb, target: column(s.stage0.theodolite, axis) },
    stage1: { input: s.stage1.cpa, reference: s.stage1.ptb },
    axis, teeth: 2, optimize: { maxIter: 15 },
  });
  const events = [];
  const c = fitCpa({ ...req(0), onProgress: (e) => events.push(e) });
  assert.ok(c instanceof Cascade, 'fitCpa is fitCascade(cpaPreset) and returns the Cascade');
  assert.ok(events.length > 2 && events.some((e) => e.stage === 1 && e.engine === 'fourier'), 'progress events of both stages');
  assert.ok(events.every((e) => e.evaluation >= 1 && e.evaluation <= e.maxEvaluations && e.stages === 2));
  const truth = column(s.heldOut.truth, 0);
  const held = c.predict(s.heldOut.cpa);
  const train = c.predict(s.stage1.cpa).mean;
  const uncal = rms(column(s.heldOut.cpa, 0), truth);
  const heldRms = rms(held.mean, truth);
  assert.ok(heldRms < 0.3 * uncal, `held ${heldRms} vs uncalibrated ${uncal}`);
  assert.ok(heldRms <= 1.3 * rms(train, column(s.stage1.truth, 0)));
  const info = c.report();
  assert.equal(info.propagation, 'none');
  assert.equal(info.stages[1].crossValidation.folds, 5);
  assert.ok(info.stages[1].features > 100 && info.stages[1].propagatedRank === 0);
  assert.ok(info.stages[1].seconds > 0 && info.seconds >= info.stages[1].seconds, 'stage timings come from the platform clock in wasm too');
  assert.ok(held.variance.every((v) => v >= 0 && Number.isFinite(v)));
  // the honest band: its parts add up, and it holds the truth
  assert.ok(held.parts.noise >= 1e-6);
  const { latent, noise, upstream } = held.parts;
  held.variance.forEach((v, i) => assert.ok(Math.abs(v - (latent[i] + noise + upstream[i])) <= 1e-15 * v, `band parts at ${i}`));
  assert.ok(upstream.every((v) => v > 0), 'mode none carries stage 0');
  const inside = held.mean.filter((m, i) => Math.abs(m - truth[i]) <= 2.5758293035489004 * Math.sqrt(held.variance[i])).length / truth.length;
  assert.ok(inside >= 0.95, `99 % band holds the truth at ${inside}`);
  // fitCpa is the shorthand of fitCascade(cpaPreset) with the same readings, its optimize
  // merged over each stage's key by key (the one preset rule, pkg/README.md)
  const direct = fitCascade({ ...withData(cpaPreset({ axis: 0, teeth: 2 }), s, 0), optimize: { maxIter: 15 }, stages: withData(cpaPreset({ axis: 0, teeth: 2 }), s, 0).stages.map((st) => ({ ...st, optimize: { ...st.optimize, maxIter: 15 } })) });
  assert.deepEqual(direct.predict(s.heldOut.cpa).mean, held.mean);
  // the model file reloads to bit-identical predictions (and the mode full cascade too)
  const back = Cascade.fromJSON(JSON.stringify(c));
  assert.deepEqual(back.predict(s.heldOut.cpa), held);
  const full = fitCpa({ ...req(1), propagation: 'full', cvFolds: 0 });
  assert.ok(full.report().stages[1].propagatedRank > 0);
  const fullBack = Cascade.fromJSON(JSON.stringify(full));
  assert.deepEqual(fullBack.predict(s.heldOut.cpa), full.predict(s.heldOut.cpa));
  assert.ok(full.predict(s.heldOut.cpa).parts.upstream.every((v) => v === 0), 'mode full carries stage 0 in the latent posterior');
  // the pre-flight estimate names the engines without fitting
  const est = estimateCascade(withData(cpaPreset({ axis: 0, teeth: 2 }), s, 0));
  assert.equal(est.ok, true);
  assert.deepEqual(est.stages.map((st) => st.engine), ['dense', 'fourier']);
  const l = fitCpaLookup({ stage0: req(0).stage0, stage1: req(0).stage1, axis: 0 });
  const lp = l.predict(s.heldOut.cpa);
  assert.equal(lp.variance, null, 'a lookup table has no band');
  assert.ok(rms(lp.mean, truth) < uncal);
});

test('bad CPA requests are JS Errors naming the field; the instance keeps working', () => {
  const s = simulateCpa({ seed: 3, n1: 400 });
  const good = { stage0: { input: s.stage0.ptb, target: column(s.stage0.theodolite, 0) }, stage1: { input: s.stage1.cpa, reference: s.stage1.ptb }, axis: 0, optimize: { maxIter: 3 }, cvFolds: 0 };
  const cases = [
    [() => simulateCpa({ seed: 1, n1: 401 }), /n1/],
    [() => simulateCpa({ seed: -1 }), /seed/],
    [() => simulateCpa({ seed: 1, bogus: 1 }), /bogus/],
    [() => cpaPreset({ axis: 2 }), /axis/],
    [() => cpaPreset({ axis: 0, form: 'tensor' }), /form/],
    [() => fitCpa({ ...good, axis: 3 }), /axis/],
    [() => fitCpa({ ...good, propagation: 'sideways' }), /^propagation/],
    [() => fitCascade({ ...withData(cpaPreset({ axis: 0 }), s, 0), propagation: 'diagonal', engine: 'fourier', stages: withData(cpaPreset({ axis: 0 }), s, 0).stages.map((st) => ({ ...st, engine: 'fourier' })) }), /^stages\[0\]\.engine|^stages\[1\]\.engine.*per-point/],
    [() => fitCpa({ ...good, stage0: { input: s.stage0.ptb, target: [1, 2] } }), /stage0\.target/],
    [() => fitCpa({ ...good, stage1: { input: s.stage1.cpa, reference: { data: [0, 0], dims: 2 } } }), /^stage1\.reference/],
    [() => fitCpa({ ...good, stage0: { input: s.stage0.ptb, target: Array(25).fill(NaN) } }), /stage0\.target\[0\]/],
    [() => fitCpa({ ...good, cvFolds: 100000 }), /cvFolds|folds/],
    [() => fitCpa({ stage1: good.stage1, axis: 0 }), /stage0/],
    [() => fitCpaLookup({ stage0: good.stage0, stage1: { input: { data: [0, 0, 1, 1, 2, 2], dims: 2 }, reference: { data: [0, 0, 1, 1, 2, 2], dims: 2 } }, axis: 0 }), /square grid/],
  ];
  for (const [call, re] of cases) {
    assert.throws(call, (e) => e instanceof Error && re.test(e.message), String(call));
  }
  const c = fitCpa(good);
  assert.ok(Number.isFinite(c.report().stages[1].logMarginalLikelihood));
});
