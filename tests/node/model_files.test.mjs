// Node tests of the model files of the lookup tables and the OPS inverse through pkg/:
// LookupCascade (cascal.lookup-cascade), CpaLookup (cascal.cpa-lookup) and OpsInverse
// (cascal.ops-inverse). JSON.stringify(obj) → Class.fromJSON(text) gives bit-identical
// predictions; a bad file throws an Error naming the field, and the instance keeps working.
// Run: node --test tests/node/
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import * as cascal from '../../pkg/cascal.js';

const { initSync, fitLookupCascade, LookupCascade, simulateCpa, fitCpaLookup, CpaLookup, opsDefaultGeometry, simulateAlignmentData, fitOpsInverse, OpsInverse } = cascal;
initSync({ module: readFileSync(new URL('../../pkg/cascal_bg.wasm', import.meta.url)) });

// Deterministic pseudo-random numbers in [0, 1).
function lcg(seed, n) {
  let s = (seed * 2654435761) >>> 0;
  return Array.from({ length: n }, () => ((s = (Math.imul(s, 1664525) + 1013904223) >>> 0) / 2 ** 32));
}
// Bit-for-bit equality of two lists of doubles (distinguishes −0 from 0, unlike ===).
function sameBits(a, b, what) {
  assert.equal(a.length, b.length, `${what}: lengths`);
  const [x, y] = [new BigUint64Array(Float64Array.from(a).buffer), new BigUint64Array(Float64Array.from(b).buffer)];
  const i = x.findIndex((v, k) => v !== y[k]);
  assert.equal(i, -1, `${what}: entry ${i} differs (${a[i]} vs ${b[i]})`);
}
// Throws an Error (not a wasm RuntimeError) whose message matches `re`.
function rejects(call, re, what) {
  assert.throws(call, (e) => e instanceof Error && !(e instanceof WebAssembly.RuntimeError) && re.test(e.message), what);
}
const edited = (obj, edit) => { const j = JSON.parse(JSON.stringify(obj)); edit(j); return j; };

// ---- LookupCascade ------------------------------------------------------------------------
const sorted = (seed, n) => { let acc = 0; return lcg(seed, n).map((u) => (acc += 0.05 + u) / n); };
const X3 = sorted(1, 17), X2 = sorted(2, 12), X1 = sorted(3, 9);
const LOOKUP = (interpolation) => ({
  interpolation,
  stages: [
    { input: X3, target: X3.map((x, i) => Math.sin(7 * x) + 0.1 * lcg(4, 17)[i]) },
    { input: X2, reference: X2.map((x, i) => x + 0.01 * (lcg(5, 12)[i] - 0.5)) },
    { input: X1, reference: X1.map((x, i) => x - 0.02 * lcg(6, 9)[i]) },
  ],
});
const Q1 = [...lcg(7, 300).map((u) => 1.6 * u - 0.3), ...X1];

test('LookupCascade: JSON.stringify → fromJSON predicts bit-identically (cubic and linear)', () => {
  for (const interpolation of ['cubic', 'linear']) {
    const lc = fitLookupCascade(LOOKUP(interpolation));
    const text = JSON.stringify(lc);
    const file = JSON.parse(text);
    assert.equal(file.format, 'cascal.lookup-cascade');
    assert.equal(file.version, 1);
    assert.equal(file.interpolation, interpolation);
    assert.deepEqual(file.stages.map((s) => s.nodes.length), [17, 12, 9]);
    const want = lc.predict(Q1).mean;
    for (const [how, back] of [['text', LookupCascade.fromJSON(text)], ['object', LookupCascade.fromJSON(lc.toJSON())], ['parsed', LookupCascade.fromJSON(file)]]) {
      sameBits(back.predict(Q1).mean, want, `${interpolation} from ${how}`);
      assert.equal(JSON.stringify(back), text, `${interpolation} from ${how}: written again, the same file`);
    }
    // the predictions come from the file
    const moved = LookupCascade.fromJSON(edited(file, (j) => { j.stages[2].values[4] += 1e-3; }));
    assert.notEqual(moved.predict([X1[4]]).mean[0], lc.predict([X1[4]]).mean[0]);
  }
});

test('LookupCascade.fromJSON: a bad file throws an Error naming the field; the instance keeps working', () => {
  const lc = fitLookupCascade(LOOKUP('cubic'));
  const before = lc.predict(Q1).mean;
  const file = lc.toJSON();
  const bad = (edit) => JSON.stringify(edited(file, edit));
  const cases = [
    [() => LookupCascade.fromJSON('{"format": '), /^lookup: expected JSON text/],
    [() => LookupCascade.fromJSON(5), /^lookup: expected a cascal\.lookup-cascade model file/],
    [() => LookupCascade.fromJSON(bad((j) => { j.format = 'cascal.cascade'; })), /^format: expected "cascal\.lookup-cascade" \(got "cascal\.cascade"\)/],
    [() => LookupCascade.fromJSON(bad((j) => { j.version = 2; })), /^version: expected 1, .* \(got 2\)/],
    [() => LookupCascade.fromJSON(bad((j) => { delete j.interpolation; })), /^interpolation: expected "cubic" or "linear" \(missing\)/],
    [() => LookupCascade.fromJSON(bad((j) => { delete j.stages[1].values; })), /^stages\[1\]\.values: expected .* \(missing\)/],
    [() => LookupCascade.fromJSON(bad((j) => { j.stages[1].values[3] = NaN; })), /^stages\[1\]\.values\[3\]: expected a finite number \(got null\)/],
    [() => LookupCascade.fromJSON(edited(file, (j) => { j.stages[1].values[3] = NaN; })), /^(lookup\.)?stages\[1\]\.values\[3\]: expected a finite number/],
    [() => LookupCascade.fromJSON(bad((j) => { j.stages[2].values.pop(); })), /^stages\[2\]\.values: expected 9 values, one per input, found 8/],
    [() => LookupCascade.fromJSON(bad((j) => { j.stages[0].nodes[3] = j.stages[0].nodes[2]; })), /^stages\[0\]\.nodes\[3\]: expected strictly increasing/],
  ];
  for (const [call, re] of cases) rejects(call, re, String(call));
  sameBits(lc.predict(Q1).mean, before, 'the instance after the bad files');
  sameBits(LookupCascade.fromJSON(JSON.stringify(lc)).predict(Q1).mean, before, 'a good file after the bad ones');
});

// ---- CpaLookup ----------------------------------------------------------------------------
const SIM = simulateCpa({ seed: 5, teeth: 4, n1: 400 });
const column = (p, d) => Float64Array.from({ length: p.data.length / p.dims }, (_, i) => p.data[i * p.dims + d]);
const cpaLookup = (axis) => fitCpaLookup({ stage0: { input: SIM.stage0.ptb, target: column(SIM.stage0.theodolite, axis) }, stage1: { input: SIM.stage1.cpa, reference: SIM.stage1.ptb }, axis });
// random readings over two periods either way (the tables wrap), and the held-out cell centres
const Q2 = { data: [...lcg(11, 800).map((u) => (8 * u - 4) * Math.PI), ...SIM.heldOut.cpa.data], dims: 2 };

test('CpaLookup: JSON.stringify → fromJSON predicts bit-identically (both axes)', () => {
  const preds = [];
  for (const axis of [0, 1]) {
    const l = cpaLookup(axis);
    const text = JSON.stringify(l);
    const file = JSON.parse(text);
    assert.equal(file.format, 'cascal.cpa-lookup');
    assert.equal(file.version, 1);
    assert.equal(file.axis, axis);
    assert.deepEqual(file.stages.map((s) => s.nodes), [[5, 5], [20, 20]]);
    const want = l.predict(Q2).mean;
    preds.push(want);
    for (const [how, back] of [['text', CpaLookup.fromJSON(text)], ['object', CpaLookup.fromJSON(l.toJSON())]]) {
      sameBits(back.predict(Q2).mean, want, `axis ${axis} from ${how}`);
      assert.equal(JSON.stringify(back), text, `axis ${axis} from ${how}: written again, the same file`);
    }
  }
  assert.notDeepEqual(preds[0], preds[1], 'two axes, two models');
});

test('CpaLookup.fromJSON: a bad file throws an Error naming the field; the instance keeps working', () => {
  const l = cpaLookup(1);
  const before = l.predict(Q2).mean;
  const file = l.toJSON();
  const bad = (edit) => JSON.stringify(edited(file, edit));
  const cases = [
    [() => CpaLookup.fromJSON('not json'), /^cpaLookup: expected JSON text/],
    [() => CpaLookup.fromJSON([1, 2]), /^cpaLookup: expected a cascal\.cpa-lookup model file/],
    [() => CpaLookup.fromJSON(bad((j) => { j.format = 'cascal.lookup-cascade'; })), /^format: expected "cascal\.cpa-lookup"/],
    [() => CpaLookup.fromJSON(bad((j) => { delete j.version; })), /^version: expected 1, .* \(got nothing\)/],
    [() => CpaLookup.fromJSON(bad((j) => { j.axis = 2; })), /^axis: expected 0 \(φ_z\) or 1 \(φ_x\) \(got 2\)/],
    [() => CpaLookup.fromJSON(bad((j) => { delete j.stages[1].period; })), /^stages\[1\]\.period: expected .* \(missing\)/],
    [() => CpaLookup.fromJSON(bad((j) => { j.stages[1].values[3] = Infinity; })), /^stages\[1\]\.values\[3\]: expected a finite number \(got null\)/],
    [() => CpaLookup.fromJSON(edited(file, (j) => { j.stages[1].values[3] = NaN; })), /^(cpaLookup\.)?stages\[1\]\.values\[3\]: expected a finite number/],
    [() => CpaLookup.fromJSON(bad((j) => { j.stages[0].values.pop(); })), /^stages\[0\]\.values: expected 25 values \(5 × 5 nodes, row-major\), found 24/],
    [() => CpaLookup.fromJSON(bad((j) => { j.stages.pop(); })), /^stages: expected 2 tables/],
    [() => CpaLookup.fromJSON(bad((j) => { j.stages[0].nodes = [4294967295, 4294967295]; })), /^stages\[0\]\.values: expected 18446744065119617025 values/],
  ];
  for (const [call, re] of cases) rejects(call, re, String(call));
  sameBits(l.predict(Q2).mean, before, 'the instance after the bad files');
  sameBits(CpaLookup.fromJSON(JSON.stringify(l)).predict(Q2).mean, before, 'a good file after the bad ones');
});

// ---- OpsInverse ---------------------------------------------------------------------------
const G = opsDefaultGeometry();
const TRAIN = simulateAlignmentData(G, { random: 40, perturbationsPerOrientation: 2, perturbation: 5e-3, opsNoise: 1e-6, seed: 4 });
const QUERY = simulateAlignmentData(G, { random: 60, perturbation: 5e-3, seed: 5 });
const PHIS = lcg(21, 40).map((u, i, a) => [2 * Math.PI * u - Math.PI, 2 * Math.PI * a[(i + 7) % a.length] - Math.PI]);
const INVERSES = {
  'gp gain': () => fitOpsInverse(TRAIN, { method: 'gp', target: 'gain', optimize: { restarts: 0, maxIter: 20 } }),
  'gp inverse': () => fitOpsInverse(TRAIN, { method: 'gp', target: 'inverse', optimize: { restarts: 0, maxIter: 20 } }),
  'ols gain': () => fitOpsInverse(TRAIN, { method: 'ols', target: 'gain', order: [2, 1] }),
  'ols inverseOverCos': () => fitOpsInverse(TRAIN, { method: 'ols', target: 'inverseOverCos', order: [2, 1] }),
};
const inverseOutputs = (m) => { const p = m.predict(QUERY); return [...p.mean.data, ...(p.variance ? p.variance.data : []), ...PHIS.flatMap((phi) => m.matrix(phi).flat())]; };

test('OpsInverse: JSON.stringify → fromJSON predicts bit-identically (GP and OLS)', () => {
  for (const [name, fit] of Object.entries(INVERSES)) {
    const m = fit();
    const text = JSON.stringify(m);
    const file = JSON.parse(text);
    assert.equal(file.format, 'cascal.ops-inverse');
    assert.equal(file.version, 1);
    assert.equal(`${file.method} ${file.target}`, name);
    if (file.method === 'gp') assert.deepEqual(file.models.map((g) => g.format), ['cascal.gp', 'cascal.gp']);
    const want = inverseOutputs(m);
    for (const [how, back] of [['text', OpsInverse.fromJSON(text)], ['object', OpsInverse.fromJSON(m.toJSON())]]) {
      sameBits(inverseOutputs(back), want, `${name} from ${how}`);
      assert.deepEqual(back.describe(), m.describe(), `${name} from ${how}: describe`);
      assert.equal(back.fitTimeMs, 0, 'a loaded model ran no fit');
      assert.equal(JSON.stringify(back), text, `${name} from ${how}: written again, the same file`);
    }
  }
});

test('OpsInverse.fromJSON: a bad file throws an Error naming the field; the instance keeps working', () => {
  const gp = INVERSES['gp gain']();
  const ols = INVERSES['ols gain']();
  const before = [inverseOutputs(gp), inverseOutputs(ols)];
  const bad = (m, edit) => JSON.stringify(edited(m.toJSON(), edit));
  const cases = [
    [() => OpsInverse.fromJSON('{'), /^inverse: expected JSON text/],
    [() => OpsInverse.fromJSON(undefined), /^inverse: expected a cascal\.ops-inverse model file/],
    [() => OpsInverse.fromJSON(bad(ols, (j) => { j.format = 'cascal.gp'; })), /^format: expected "cascal\.ops-inverse" \(got "cascal\.gp"\)/],
    [() => OpsInverse.fromJSON(bad(gp, (j) => { j.version = 0; })), /^version: expected 1, .* \(got 0\)/],
    [() => OpsInverse.fromJSON(bad(ols, (j) => { delete j.method; })), /^method: expected "gp", "ols" or "true" \(missing\)/],
    [() => OpsInverse.fromJSON(bad(ols, (j) => { j.coefficients[1][7] = NaN; })), /^coefficients\[1\]\[7\]: expected a finite number \(got null\)/],
    [() => OpsInverse.fromJSON(edited(ols.toJSON(), (j) => { j.coefficients[1][7] = NaN; })), /^(inverse\.)?coefficients\[1\]\[7\]: expected a finite number/],
    [() => OpsInverse.fromJSON(bad(ols, (j) => { j.coefficients[0].pop(); })), /^coefficients\[0\]: expected 30 values for order \[2, 1\], found 29/],
    [() => OpsInverse.fromJSON(bad(gp, (j) => { j.models.pop(); })), /^models: expected 2 cascal\.gp model files, found 1/],
    [() => OpsInverse.fromJSON(bad(gp, (j) => { delete j.models; })), /^models: expected .* \(missing\)/],
    [() => OpsInverse.fromJSON(bad(gp, (j) => { j.models[0].y[2] = NaN; })), /^models\[0\]\.y\[2\]: expected a finite number/],
    [() => OpsInverse.fromJSON(bad(gp, (j) => { j.models[1].y.pop(); })), /^models\[1\]\.y: expected 80 values/],
    [() => OpsInverse.fromJSON(bad(gp, (j) => { j.target = 'inverseOverCos'; })), /^target: expected "inverse" or "gain" for the GP/],
  ];
  for (const [call, re] of cases) rejects(call, re, String(call));
  sameBits(inverseOutputs(gp), before[0], 'the GP instance after the bad files');
  sameBits(inverseOutputs(ols), before[1], 'the OLS instance after the bad files');
  sameBits(inverseOutputs(OpsInverse.fromJSON(JSON.stringify(gp))), before[0], 'a good file after the bad ones');
});
