// Node tests of the 2-DOF CPA case through pkg/ (thesis §4.5): simulateCpa, cpaPreset, fitCpa
// (structured stage 1) and fitCpaLookup as a user calls them; bad requests are JS Errors
// naming the field, and the instance keeps working. Run: node --test tests/node/
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import * as cascal from '../../pkg/cascal.js';

const { initSync, simulateCpa, cpaPreset, fitCpa, fitCpaLookup } = cascal;
initSync({ module: readFileSync(new URL('../../pkg/cascal_bg.wasm', import.meta.url)) });

const column = (p, d) => Float64Array.from({ length: p.data.length / p.dims }, (_, i) => p.data[i * p.dims + d]);
const rms = (a, b) => Math.sqrt(a.reduce((s, v, i) => s + (v - b[i]) ** 2, 0) / a.length);

test('simulateCpa grids and cpaPreset kernels', () => {
  const s = simulateCpa({ seed: 1, n1: 400 });
  assert.equal(s.stage0.ptb.dims, 2);
  assert.equal(s.stage0.ptb.data.length, 50);
  assert.equal(s.stage1.cpa.data.length, 800);
  assert.equal(s.heldOut.truth.data[0], Math.PI / 20);
  assert.equal(s.stage0.theodolite.z.length, 25);
  const p = cpaPreset({ axis: 1, teeth: 6 });
  assert.equal(p.propagation, 'none');
  assert.equal(p.stages[1].kernel.type, 'product');
  assert.ok(Math.abs(p.stages[1].kernel.factors[0].period - (2 * Math.PI) / 6) < 1e-15);
  assert.equal(cpaPreset({ axis: 0, form: 'sum' }).stages[1].kernel.type, 'sum');
});

test('fitCpa calibrates between the grid points; lookup baseline; same numbers on refit', () => {
  const s = simulateCpa({ seed: 2, teeth: 2, n1: 1600 });
  const req = (axis) => ({
    stage0: { input: s.stage0.ptb, target: axis ? s.stage0.theodolite.x : s.stage0.theodolite.z },
    stage1: { input: s.stage1.cpa, reference: s.stage1.ptb },
    axis, teeth: 2, optimize: { maxIter: 15 },
  });
  const c = fitCpa(req(0));
  const truth = column(s.heldOut.truth, 0);
  const held = c.predict(s.heldOut.cpa);
  const train = c.predict(s.stage1.cpa).mean;
  const uncal = rms(column(s.heldOut.cpa, 0), truth);
  const heldRms = rms(held.mean, truth);
  assert.ok(heldRms < 0.3 * uncal, `held ${heldRms} vs uncalibrated ${uncal}`);
  assert.ok(heldRms <= 1.3 * rms(train, column(s.stage1.truth, 0)));
  const info = c.toJSON();
  assert.equal(info.propagation, 'none');
  assert.equal(info.crossValidation.folds, 5);
  assert.ok(info.stage1.featureColumns > 100 && info.stage1.propagatedRank === 0);
  assert.ok(held.variance.every((v) => v >= 0 && Number.isFinite(v)));
  // the honest band: its parts add up, and it holds the truth (issue 8)
  assert.equal(info.referenceNoiseVariance, 1e-6);
  assert.ok(held.noiseVariance >= 1e-6);
  held.variance.forEach((v, i) => assert.ok(Math.abs(v - (held.latentVariance[i] + held.noiseVariance + held.stage0Variance[i])) <= 1e-15 * v, `band parts at ${i}`));
  assert.ok(held.stage0Variance.every((v) => v > 0), 'mode none carries stage 0');
  const inside = held.mean.filter((m, i) => Math.abs(m - truth[i]) <= 2.5758293035489004 * Math.sqrt(held.variance[i])).length / truth.length;
  assert.ok(inside >= 0.95, `99 % band holds the truth at ${inside}`);
  // deterministic: the same request gives the same numbers
  assert.deepEqual(fitCpa(req(0)).predict(s.heldOut.cpa).mean, held.mean);
  const l = fitCpaLookup({ stage0: req(0).stage0, stage1: req(0).stage1, axis: 0 });
  assert.ok(rms(l.predict(s.heldOut.cpa), truth) < uncal);
});

test('bad CPA requests are JS Errors naming the field; the instance keeps working', () => {
  const s = simulateCpa({ seed: 3, n1: 400 });
  const good = { stage0: { input: s.stage0.ptb, target: s.stage0.theodolite.z }, stage1: { input: s.stage1.cpa, reference: s.stage1.ptb }, axis: 0, optimize: { maxIter: 3 }, cvFolds: 0 };
  const cases = [
    [() => simulateCpa({ seed: 1, n1: 401 }), /n1/],
    [() => simulateCpa({ seed: -1 }), /seed/],
    [() => simulateCpa({ seed: 1, bogus: 1 }), /bogus/],
    [() => cpaPreset({ axis: 2 }), /axis/],
    [() => cpaPreset({ axis: 0, form: 'tensor' }), /form/],
    [() => fitCpa({ ...good, axis: 3 }), /axis/],
    [() => fitCpa({ ...good, propagation: 'diagonal' }), /propagation/],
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
  assert.ok(Number.isFinite(c.toJSON().stage1.logMarginalLikelihood));
});
