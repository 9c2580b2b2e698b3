// Node tests of calibrateSweeps through pkg/ on a real record (the AMCI resolver against the
// stepper's count, tests/fixtures/real/amci_scope_export.csv: one sweep up, one down): the
// scope export holds the committed AMCI run 0, the directions and standstill are found, the
// maps per direction and with the direction as input are scored (one pooled map on request)
// and the lowest CV RMS is kept, predict and model per direction; bad
// requests are JS Errors naming the field, and the instance keeps working.
// Run: node --test tests/node/
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import * as cascal from '../../pkg/cascal.js';

const { initSync, parseCsv, calibrateSweeps, GpModel } = cascal;
initSync({ module: readFileSync(new URL('../../pkg/cascal_bg.wasm', import.meta.url)) });

const real = (name) => readFileSync(new URL(`../fixtures/real/${name}`, import.meta.url), 'utf8');
const table = parseCsv(real('amci_scope_export.csv'), { name: 'amci_scope_export.csv' });
const record = {
  reference: table.data['Stepper position'],
  sensor: table.data['Resolver position'],
  velocity: table.data.Velocity,
  time: table.data.Time,
};
// One Matérn 3/2 map (+ a constant) per fit, one optimiser start: the page's quick maps,
// its starts from the data (the spread of reference − sensor, a tenth of the span).
const QUICK = {
  kernel: { type: 'sum', terms: [{ type: 'matern32', variance: 0.01, lengthscale: 0.63 }, { type: 'constant', value: 0.01 }] },
  mean: { type: 'input', dim: 0 },
  optimize: { restarts: 0 },
  crossValidation: 5,
  band: 'calibrated',
};

test('the scope export is run 0 of the AMCI record, every 4th sample, in radians', () => {
  assert.deepEqual(table.columns, ['Time', 'Stepper position', 'Velocity', 'Resolver position']);
  assert.equal(table.rows, 518);
  const amci = parseCsv(real('amci_resolver_el7211.csv'));
  const run0 = [...amci.data.run.keys()].filter((i) => amci.data.run[i] === 0).filter((_, k) => k % 4 === 0);
  assert.equal(run0.length, 518);
  const deg = Math.PI / 180;
  for (const [mine, theirs] of [['Stepper position', 'reference_deg'], ['Resolver position', 'sensor_deg'], ['Velocity', 'velocity_deg_s']]) {
    run0.forEach((i, k) => assert.ok(Math.abs(table.data[mine][k] - amci.data[theirs][i] * deg) <= 1e-15 * Math.max(1, Math.abs(table.data[mine][k])), `${mine}[${k}]`));
  }
});

test('calibrateSweeps on the AMCI scope export: two sweeps, both ways of fitting them apart, the lowest CV RMS kept', () => {
  const cal = calibrateSweeps({ ...record, fit: QUICK });
  const r = cal.report();
  const a = r.analysis;
  assert.ok(a.labels instanceof Int8Array && a.labels.length === 518);
  assert.deepEqual(a.sweeps.map((s) => s.direction), [1, -1]);
  assert.equal(a.detection.basis, 'velocity');
  assert.equal(r.used + r.leftOut, 518);
  assert.equal(r.used, a.labels.filter((l) => l !== 0).length);
  assert.ok(a.standstills.length >= 1, 'the dwell at 360° is a standstill');
  assert.deepEqual(r.scores.map((s) => s.model), ['perDirection', 'directionInput']);
  for (const s of r.scores) {
    assert.equal(s.error, null, s.model);
    assert.ok(s.cvRms > 0 && Number.isFinite(s.cvRms), s.model);
    assert.ok(s.cvCoverage99 >= 0 && s.cvCoverage99 <= 1, s.model);
  }
  const best = r.scores.reduce((m, s) => (s.cvRms < m.cvRms ? s : m));
  assert.equal(r.chosen, best.model);
  assert.match(r.reason, new RegExp(`^${r.chosen}: blocked-CV RMS`));
  // the resolver lags in both directions alike: ≈ 2.4–2.6° between the directions' errors
  const b = a.iso230.bidirectional;
  assert.ok(Math.abs(b.meanReversal) * 180 / Math.PI > 1.5 && Math.abs(b.meanReversal) * 180 / Math.PI < 3.5, `${b.meanReversal}`);
  assert.ok(b.axisReversal >= Math.abs(b.meanReversal));
  // the directions' maps: the one that knows the direction beats one map for both
  const one = calibrateSweeps({ ...record, fit: QUICK, directionModel: 'pooled' });
  const pooled = one.report().scores[0];
  assert.equal(pooled.model, 'pooled');
  assert.ok(best.cvRms < pooled.cvRms / 2, `${best.model} ${best.cvRms} vs pooled ${pooled.cvRms}`);
  one.free();
  // predictions per direction, and the mean of both for an unknown one
  const x = Float64Array.from([1, 2, 3]);
  const up = cal.predict(x, Float64Array.from([1, 1, 1]));
  const down = cal.predict(x, Float64Array.from([-1, -1, -1]));
  const either = cal.predict(x, Float64Array.from([0, 0, 0]));
  for (let i = 0; i < 3; i++) {
    assert.ok(Math.abs(either.mean[i] - (up.mean[i] + down.mean[i]) / 2) < 1e-12);
    assert.ok(either.variance[i] >= Math.min(up.variance[i], down.variance[i]));
    assert.ok(up.variance[i] > 0 && down.variance[i] > 0);
  }
  assert.ok(cal.model(1) instanceof GpModel && cal.model(-1) instanceof GpModel);
  cal.free();
});

test('bad requests: Errors naming the field; the instance keeps working', () => {
  const { sensor, ...noSensor } = record;
  const cases = [
    [noSensor, /^sensor: expected the sensor's readings/],
    [{ ...record, fit: { ...QUICK, x: [1, 2, 3] } }, /^fit\.x: expected no data/],
    [{ ...record, directionModel: 'both' }, /^directionModel: expected "auto", "pooled", "perDirection" or "directionInput"/],
    [{ ...record, sensor: sensor.slice(1) }, /^sensor: expected 518 values/],
  ];
  for (const [req, re] of cases) assert.throws(() => calibrateSweeps(req), (e) => e instanceof Error && re.test(e.message), String(re));
  const cal = calibrateSweeps({ ...record, fit: QUICK, directionModel: 'perDirection' });
  const x = Float64Array.from([1, 2]);
  assert.throws(() => cal.predict(x, Float64Array.from([1])), (e) => e instanceof Error && /^direction: expected one direction per reading \(2\), found 1/.test(e.message));
  assert.throws(() => cal.predict(x, Float64Array.from([1, 2])), (e) => e instanceof Error && /^direction\[1\]: expected -1, 0 or \+1/.test(e.message));
  // the same instance, and a new calibration, after the errors
  const p = cal.predict(x, Float64Array.from([1, -1]));
  assert.ok(p.mean.every(Number.isFinite) && p.variance.every((v) => v > 0));
  assert.deepEqual(cal.report().scores.map((s) => s.model), ['perDirection']);
  assert.equal(cal.report().chosen, 'perDirection');
  cal.free();
  const again = calibrateSweeps({ ...record, fit: QUICK, directionModel: 'pooled' });
  assert.equal(again.report().chosen, 'pooled');
  again.free();
});
