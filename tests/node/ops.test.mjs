// Node tests of the OPS optical kinematics and Hall decoding through pkg/ (thesis §4.3–4.4,
// Appendix C, D). Run: node --test tests/node/
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import * as cascal from '../../pkg/cascal.js';

const {
  initSync, opsDefaultGeometry, opsForward, opticalGain, gainDeterminantMap, principalCase,
  simulateAlignmentData, fitOpsInverse, simulateOpsClosedLoop, hallAngle, hallEllipse, hallToothStats,
} = cascal;
initSync({ module: readFileSync(new URL('../../pkg/cascal_bg.wasm', import.meta.url)) });

test('default geometry round-trips and aligned systems hit the OPS origin', () => {
  const g = opsDefaultGeometry();
  assert.equal(g.units, 'm');
  assert.deepEqual(g.ptb.mirrorOffset, [0, -0.2, 0]);
  for (const phi of [[0, 0], [0.3, 0.7], [2.0, 4.0], [5.5, 1.0]]) {
    const r = opsForward(g, phi, phi);
    assert.equal(r.valid, true);
    assert.ok(Math.hypot(r.x, r.y) < 1e-12, `aligned spot ${r.x}, ${r.y}`);
    assert.deepEqual(r.path.map((p) => p.surface), ['laser', 'static mirror', 'CPA azimuth mirror', 'CPA elevation mirror', 'PTB mirror', 'CPA elevation mirror', 'CPA azimuth mirror', 'static mirror', 'OPS']);
  }
  // Partial geometries keep the defaults.
  assert.equal(opsForward({}, [0.3, 0.7], [0.3, 0.7]).valid, true);
});

test('a miss reports its reason, never NaN', () => {
  const r = opsForward(opsDefaultGeometry(), [0, 0], [0.05, 0]);
  assert.equal(r.valid, false);
  assert.equal(r.x, null);
  assert.match(r.reason, /misses the CPA elevation mirror/);
  const b = opsForward({ ptb: { mirror: { normal: [0, -1, 0] } } }, [0.3, 0.7], [0.3, 0.7]);
  assert.match(b.reason, /PTB mirror from behind/);
});

test('bad geometry JSON throws an error naming the field', () => {
  const cases = [
    [{ ptb: { mirror: { radius: -1 } } }, /^geometry\.ptb\.mirror\.radius: expected a positive number/],
    [{ laser: { direction: [0, 0, 0] } }, /^geometry\.laser\.direction: expected a non-zero direction/],
    [{ ops: { center: [0, 1] } }, /^geometry\.ops\.center: expected a 3-vector/],
    [{ ops: { center: [0, NaN, 1] } }, /^geometry\.ops\.center\[1\]: expected a finite number/],
    [{ cpa: { a: 0.06 } }, /^geometry\.cpa\.a: expected no such field in cpa/],
    [{ units: 'mm' }, /^geometry\.units: expected "m"/],
    [[1, 2, 3], /^geometry: expected an object/],
  ];
  for (const [geom, re] of cases) assert.throws(() => opsForward(geom, [0, 0], [0, 0]), { message: re });
  assert.throws(() => opsForward({}, [0], [0, 0]), { message: /^phi: expected \[phi_z, phi_x\]/ });
  assert.throws(() => opticalGain({}, [0, 0], { method: 'forward' }), { message: /^options\.method/ });
});

test('optical gain: analytic vs central differences, closed-form |det| and the singular guard', () => {
  const g = opsDefaultGeometry();
  const a = opticalGain(g, [0.3, 0.7]);
  const c = opticalGain(g, [0.3, 0.7], { method: 'central' });
  for (let i = 0; i < 2; i++) for (let j = 0; j < 2; j++) assert.ok(Math.abs(a.G[i][j] - c.G[i][j]) < 1e-8);
  const L = a.returnLength;
  assert.ok(Math.abs(Math.abs(a.det) - 4 * L * L * Math.cos(0.7)) < 1e-12);
  assert.ok(a.inverse);
  const s = opticalGain(g, [1.0, Math.PI / 2]);
  assert.equal(s.inverse, undefined);
  assert.match(s.reason, /singular/);
});

test('determinant map is zero at zenith and nadir only', () => {
  const m = gainDeterminantMap(opsDefaultGeometry(), { phiZ: 16, phiX: 16 });
  assert.ok(m.det instanceof Float64Array && m.det.length === 256);
  assert.equal(m.failures.length, 0);
  for (let i = 0; i < 16; i++) for (let j = 0; j < 16; j++) {
    const d = Math.abs(m.det[i * 16 + j]);
    if (j === 4 || j === 12) assert.ok(d <= 1e-15); else assert.ok(d > 0.04);
  }
});

test('principal cases: A, B, D one period, C two', () => {
  const g = opsDefaultGeometry();
  for (const [k, w] of [['A', 1], ['B', 1], ['C', 2], ['D', 1]]) {
    const p = principalCase(g, k, 128);
    assert.ok(p.x instanceof Float64Array && p.x.length === 128);
    assert.ok(Math.abs(Math.abs(p.winding) - w) < 1e-9, `${k}: ${p.winding}`);
  }
  assert.throws(() => principalCase(g, 'E', 64), { message: /^case: expected "A", "B", "C" or "D"/ });
});

test('alignment data, OLS inverse and closed loop through the JS API', () => {
  const g = opsDefaultGeometry();
  const train = simulateAlignmentData(g, { random: 200, perturbationsPerOrientation: 2, opsNoise: 1e-6, seed: 1 });
  const heldout = simulateAlignmentData(g, { random: 300, seed: 99 });
  assert.equal(train.phiZ.length, 400);
  assert.ok(train.alignedResidual < 1e-12);
  const m = fitOpsInverse(train, { method: 'ols', order: [3, 3] });
  const acc = m.accuracy(heldout);
  assert.ok(acc.relativeRmsWellConditioned < 0.05, JSON.stringify(acc));
  assert.ok(m.fitTimeMs >= 0);
  const F = m.matrix([0.3, 0.7]);
  const G = opticalGain(g, [0.3, 0.7]).inverse;
  for (let i = 0; i < 2; i++) for (let j = 0; j < 2; j++) assert.ok(Math.abs(F[i][j] - G[i][j]) < 0.05 * Math.abs(G[0][0]));
  const spec = { trajectory: { from: [0.2, 0.3], to: [0.2 + 2e-4 * 199, 0.3 + 1e-4 * 199], steps: 200 }, gain: 0.5 };
  const runTrue = simulateOpsClosedLoop(g, spec);
  const runOls = m.simulateClosedLoop(g, spec);
  for (const r of [runTrue, runOls]) {
    assert.equal(r.lost.length, 0);
    assert.ok(Math.abs(r.errorZ[199] - 4e-4) < 1e-5, `${r.errorZ[199]}`);
  }
  assert.throws(() => fitOpsInverse(train, { method: 'svm' }), { message: /^options\.method/ });
  assert.throws(() => simulateAlignmentData(g, { random: 3, grid: { phiZ: 2, phiX: 2 } }), { message: /^spec\.phi: expected exactly one of phi, grid, random/ });
  m.free();
});

test('hallAngle decodes eq. C.2-C.3 and the ellipse fit removes channel errors', () => {
  const teeth = 131, n = 5000;
  const phi = Float64Array.from({ length: n }, (_, k) => (2 * Math.PI * 1.1 * k) / (n - 1));
  const d1 = phi.map((p) => 0.03 + 1.1 * Math.sin(teeth * p + 0.04));
  const d2 = phi.map((p) => -0.02 + 0.95 * Math.cos(teeth * p));
  const raw = hallAngle(d1, d2, teeth);
  assert.ok(raw instanceof Float64Array);
  const err = (a) => Math.max(...a.map((v, k) => Math.abs(v - phi[k]))) * teeth;
  assert.ok(err(raw) < 0.2 && err(raw) > 0.02);
  assert.ok(err(hallAngle(d1, d2, teeth, { correct: true })) < 1e-8);
  const e = hallEllipse(d1, d2);
  assert.ok(Math.abs(e.phase - 0.04) < 1e-9 && Math.abs(e.amplitudeSin - 1.1) < 1e-9);
  const s = hallToothStats(raw, phi, teeth, { bins: 16 });
  assert.equal(s.psi.length, 16);
  assert.throws(() => hallAngle([1, 2], [1], teeth), { message: /^d2: expected 2 samples like d1/ });
  assert.throws(() => hallAngle([1], [1], 0), { message: /^teeth:/ });
});
