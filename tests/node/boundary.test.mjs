// The wasm boundary, swept: every function and class exported by pkg/cascal.js —
// free functions, static methods, instance methods and getters, enumerated from the module
// itself — is called with wrong types, missing fields, empty arrays, NaN/Inf, mismatched
// lengths and huge sizes, and must throw a JS Error (not a wasm RuntimeError, not a return)
// whose message names the field at fault. The sweep table must cover every export: a new
// export fails this test until its cases are written. Afterwards the same wasm instance
// fits the same model to the same log marginal likelihood as before the sweep.
// Field-specific checks of single exports live beside their features (gp, spectra, ops,
// cpa tests); this file is the exhaustive, per-category pass over all of them.
// Run: node --test tests/node/
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import * as cascal from '../../pkg/cascal.js';

const { initSync, GpModel, fitGp } = cascal;
initSync({ module: readFileSync(new URL('../../pkg/cascal_bg.wasm', import.meta.url)) });

// ---- every callable of the module, found programmatically --------------------------------
const NOT_API = new Set(['default', 'initSync']); // wasm-bindgen's loader, not the API
const isClass = (f) => /^class[\s{]/.test(Function.prototype.toString.call(f));
function callables() {
  const out = [];
  for (const [name, v] of Object.entries(cascal)) {
    if (NOT_API.has(name)) continue;
    if (typeof v !== 'function') { out.push(name); continue; } // a non-function export must be in the table too
    if (!isClass(v)) { out.push(name); continue; }
    for (const s of Object.getOwnPropertyNames(v)) {
      if (['length', 'name', 'prototype'].includes(s) || s.startsWith('__')) continue;
      out.push(`${name}.${s}`);
    }
    for (const [p, d] of Object.entries(Object.getOwnPropertyDescriptors(v.prototype))) {
      if (p === 'constructor' || p.startsWith('__')) continue;
      out.push(`${name}#${p}`);
    }
  }
  return out.sort();
}

// ---- fixtures -----------------------------------------------------------------------------
const G = cascal.opsDefaultGeometry();
const se = { type: 'se', lengthscale: 0.7, variance: 1 };
const GOOD = { x: [[0], [0.5], [1]], y: [0, 1, 0.5], kernel: se, noise: { type: 'gaussian', variance: 0.1, fixed: true }, optimize: false };
const gp = () => fitGp(GOOD);
const lin = (n, a = 0, b = 1) => Array.from({ length: n }, (_, i) => a + ((b - a) * i) / (n - 1));
const X8 = lin(8);
const STAGES = [
  { input: X8, target: X8.map((v) => v + 0.01 * Math.sin(6 * v)), kernel: se, mean: { type: 'input', dim: 0 }, noise: { type: 'gaussian', variance: 1e-4 }, optimize: false },
  { input: X8, reference: X8.map((v) => v + 0.02), kernel: se, mean: { type: 'input', dim: 0 }, noise: { type: 'gaussian', variance: 1e-4 }, optimize: false },
];
const cascade = () => cascal.fitCascade({ stages: STAGES, propagation: 'full' });
const LOOKUP = { stages: [{ input: X8, target: X8 }, { input: X8, reference: X8 }] };
const lookup = () => cascal.fitLookupCascade(LOOKUP);
const SIM = cascal.simulateCpa({ seed: 3, n1: 16 });
const CPA = { stage0: { input: SIM.stage0.ptb, target: SIM.stage0.theodolite.data.filter((_, i) => i % 2 === 0) }, stage1: { input: SIM.stage1.cpa, reference: SIM.stage1.ptb }, axis: 0, optimize: { restarts: 0, maxIter: 1 }, cvFolds: 0 };
const cpaLookup = () => cascal.fitCpaLookup({ stage0: CPA.stage0, stage1: CPA.stage1, axis: 0 });
const PERIODIC = { type: 'periodic', dims: [0], period: 2 * Math.PI, lengthscale: 1.5, fixed: ['period'], bounds: { lengthscale: [1, 10] } };
const SGOOD = { x: X8.map((v) => [6 * v]), y: X8.map((v) => Math.sin(6 * v)), kernel: PERIODIC, noise: { type: 'gaussian', variance: 1e-3 }, optimize: false };
const sgp = () => cascal.fitGp({ ...SGOOD, engine: 'fourier' });
const ALIGN = cascal.simulateAlignmentData(G, { grid: { phiZ: 12, phiX: 8 }, perturbationsPerOrientation: 2, seed: 1 });
const inverse = () => cascal.fitOpsInverse(ALIGN, { method: 'ols' });
const LOOP = { trajectory: { from: [0, 0], to: [0.1, 0.05], steps: 5 }, phi0: [0, 0] };
const BUDGET = { freq: [1, 2, 3], plant: { num: [1], den: [1, 1] }, controller: { num: [10], den: [1, 0] }, sources: [{ name: 's', at: 'sensor', psd: { white: 1e-6 } }] };
const PSD = { freq: [0, 1, 2], psd: [1, 1, 1] };
const PLAN = { candidates: lin(5), metric: { type: 'rmsStd' }, maxPoints: 2 };
const SIG = lin(64).map((v) => Math.sin(20 * v));
const GRID = lin(16);
const HUGE = 1e12;
const big = (n) => new Float64Array(n);
const ptbOpts = (o) => ({ ...o });
// a record of one sweep up and one down (30 samples each), the sensor lagging by ±0.005
const UP = lin(30);
const REC = [...UP, ...UP.slice().reverse()];
const SWEEPS = {
  reference: REC, sensor: REC.map((r, i) => r + 0.01 * Math.sin(6 * r) + (i < 30 ? -0.005 : 0.005)),
  fit: { kernel: se, mean: { type: 'input', dim: 0 }, noise: { type: 'gaussian', variance: 1e-6, fixed: true }, optimize: false, crossValidation: 3 },
};
const sweeps = () => cascal.calibrateSweeps(SWEEPS);

// ---- the sweep table ----------------------------------------------------------------------
// name → { make?: () => instance (instance methods), noArgs?: true, cases: [[kind, call, /message/]] }
// kinds: type (wrong type), missing (field absent), empty (empty list), nonfinite (NaN/Inf),
// length (mismatched lengths or shapes), huge (sizes past a limit or the memory budget),
// freed (an instance used after free()).
const T = 'type', M = 'missing', E = 'empty', N = 'nonfinite', L = 'length', H = 'huge';
const SWEEP = {
  version: { noArgs: true },
  opsDefaultGeometry: { noArgs: true },
  kernelLeaves: { noArgs: true },
  analyzeSweeps: { cases: [
    [T, () => cascal.analyzeSweeps('x'), /^request: expected an object/],
    [M, () => cascal.analyzeSweeps(), /^request: expected an object/],
    [M, () => cascal.analyzeSweeps({}), /^reference: expected the reference readings/],
    [N, () => cascal.analyzeSweeps({ reference: [0, 1, NaN, 3] }), /^reference\[2\]: expected a finite number/],
    [L, () => cascal.analyzeSweeps({ reference: [0, 1, 2], sensor: [0, 1] }), /^sensor: expected 3 values/],
    [T, () => cascal.analyzeSweeps({ reference: [0, 1, 2], foo: 1 }), /^foo: expected no such analyzeSweeps field/],
  ] },
  calibrateSweeps: { cases: [
    [T, () => cascal.calibrateSweeps('x'), /^request: expected an object/],
    [M, () => cascal.calibrateSweeps(), /^request: expected an object/],
    [M, () => cascal.calibrateSweeps({ reference: REC }), /^sensor: expected the sensor's readings/],
    [E, () => cascal.calibrateSweeps({ reference: [], sensor: [] }), /^reference: expected at least 2 readings/],
    [E, () => cascal.calibrateSweeps({ reference: [0, 1, 2, 3], sensor: [0, 1, 2, 3] }), /^reference: expected at least 20 samples in motion/],
    [N, () => cascal.calibrateSweeps({ ...SWEEPS, sensor: [NaN, ...SWEEPS.sensor.slice(1)] }), /^sensor\[0\]: expected a finite number/],
    [L, () => cascal.calibrateSweeps({ ...SWEEPS, sensor: SWEEPS.sensor.slice(1) }), /^sensor: expected 60 values/],
    [T, () => cascal.calibrateSweeps({ ...SWEEPS, fit: 5 }), /^fit: expected an object of fitGp fields/],
    [T, () => cascal.calibrateSweeps({ ...SWEEPS, fit: { x: [1] } }), /^fit\.x: expected no data/],
    [T, () => cascal.calibrateSweeps({ ...SWEEPS, directionModel: 1 }), /^directionModel: expected "auto", "pooled"/],
    [H, () => cascal.calibrateSweeps({ ...SWEEPS, grid: HUGE }), /^grid: expected a whole number/],
  ] },
  'SweepCalibration#report': { make: sweeps, cases: [] },
  'SweepCalibration#predict': { make: sweeps, cases: [
    [M, (m) => m.predict(), /^sensor: expected a list of numbers/],
    [M, (m) => m.predict([0.5]), /^direction: expected a list of numbers/],
    [T, (m) => m.predict('x', [1]), /^sensor: expected a list of numbers/],
    [T, (m) => m.predict([0.5], [2]), /^direction\[0\]: expected -1, 0 or \+1/],
    [N, (m) => m.predict([NaN], [1]), /^sensor\[0\]: expected a finite number/],
    [L, (m) => m.predict([0.5, 0.6], [1]), /^direction: expected one direction per reading \(2\), found 1/],
  ] },
  'SweepCalibration#model': { make: sweeps, cases: [] },
  'SweepCalibration#free': { make: sweeps, cases: [] },
  parseCsv: { cases: [
    [T, () => cascal.parseCsv(5), /^text: expected the CSV text/],
    [T, () => cascal.parseCsv({ a: 1 }), /^text: expected the CSV text/],
    [M, () => cascal.parseCsv(), /^text: expected the CSV text/],
    [T, () => cascal.parseCsv('a\n1\n', 'rad'), /^options: expected an object/],
    [T, () => cascal.parseCsv('a\n1\n', { units: 7 }), /options\.units/],
    [T, () => cascal.parseCsv('a\n1\n', { '': 1 }), /^options\."": expected no such option; use delimiter, units, name/],
    [E, () => cascal.parseCsv('', { name: 'e.csv' }), /e\.csv/],
    [N, () => cascal.parseCsv('a,b\n1,NaN\n', { name: 'n.csv' }), /n\.csv: line 2, column 2/],
    [N, () => cascal.parseCsv('a,b\n1,inf\n', { name: 'n.csv' }), /n\.csv: line 2, column 2/],
    [L, () => cascal.parseCsv('a,b\n1,2\n3\n', { name: 'l.csv' }), /l\.csv: line 3/],
  ] },
  kernelInfo: { cases: [
    [T, () => cascal.kernelInfo('se'), /^kernel: expected a kernel object/],
    [M, () => cascal.kernelInfo({}), /^kernel\.type/],
    [M, () => cascal.kernelInfo(), /^kernel/],
    [E, () => cascal.kernelInfo({ type: 'sum', terms: [] }), /^kernel\.terms/],
    [N, () => cascal.kernelInfo({ type: 'se', lengthscale: NaN }), /kernel\.lengthscale/],
    [T, () => cascal.kernelInfo({ type: 'se', bounds: { '': [1, 2] } }), /^kernel\.bounds\."": expected a hyperparameter of this kernel/],
    [N, () => cascal.kernelInfo({ type: 'se', variance: Infinity }), /kernel\.variance/],
    [L, () => cascal.kernelInfo({ type: 'se', lengthscale: [1, 2], dims: [0] }), /kernel\.lengthscale/],
    [H, () => { let k = { type: 'se' }; for (let i = 0; i < 1000; i++) k = { type: 'sum', terms: [k] }; return cascal.kernelInfo(k); }, /kernel(\.terms\[0\])+.*(deep|depth|nest)/i],
  ] },
  kernelMatrix: { cases: [
    [T, () => cascal.kernelMatrix(se, 'x'), /^xa: expected rows/],
    [M, () => cascal.kernelMatrix(se), /^xa/],
    [M, () => cascal.kernelMatrix({ lengthscale: 1 }, [0]), /^kernel\.type/],
    [E, () => cascal.kernelMatrix(se, [], [[0]]), null, { accepted: 'an empty point set is a valid 0 × 1 matrix', check: (v) => v.length === 0 }],
    [N, () => cascal.kernelMatrix(se, [0, NaN]), /^xa\[1\]: expected a finite number/],
    [N, () => cascal.kernelMatrix(se, [0], [-Infinity]), /^xb\[0\]: expected a finite number/],
    [L, () => cascal.kernelMatrix(se, { data: [1, 2, 3], dims: 2 }), /^xa/],
    [H, () => cascal.kernelMatrix(se, big(100000), big(100000)), /kernelMatrix \(100000 × 100000.*dense memory/],
  ] },
  kernelPsd: { cases: [
    [T, () => cascal.kernelPsd(se, 'f'), /^freqs/],
    [T, () => cascal.kernelPsd(se, [0, 1], { oneSided: 'yes' }), /^options\.oneSided/],
    [T, () => cascal.kernelPsd(se, [0, 1], { '': 1 }), /^options\."": expected no such option; use oneSided, dx/],
    [M, () => cascal.kernelPsd(se), /^freqs/],
    [N, () => cascal.kernelPsd(se, [0, Infinity]), /^freqs\[1\]/],
    [L, () => cascal.kernelPsd({ type: 'se', dims: [0, 1] }, [0, 1]), /freqs|dims|column/],
    [E, () => cascal.kernelPsd(se, []), null, { accepted: 'no frequencies: an empty PSD', check: (v) => v.psd.length === 0 }],
  ] },
  fitGp: { cases: [
    [T, () => fitGp('x'), /object|request/],
    [T, () => fitGp({ ...GOOD, y: 'abc' }), /^y/],
    [M, () => fitGp({ ...GOOD, kernel: undefined }), /^kernel/],
    [M, () => fitGp({ y: GOOD.y, kernel: se }), /^x/],
    [E, () => fitGp({ ...GOOD, x: [], y: [] }), /^x/],
    [N, () => fitGp({ ...GOOD, y: [0, NaN, 1] }), /^y\[1\]: expected a finite number/],
    [N, () => fitGp({ ...GOOD, x: [[0], [Infinity], [1]] }), /^x\[1\]\[0\]: expected a finite number/],
    [N, () => fitGp({ ...GOOD, y: new Float64Array([0, 1, NaN]) }), /^y\[2\]: expected a finite number \(got NaN\)/],
    [N, () => fitGp({ ...GOOD, x: new Float32Array([0, -Infinity, 1]) }), /^x\[1\]: expected a finite number/],
    [L, () => fitGp({ ...GOOD, y: [0, 1] }), /^y: expected 3/],
    [H, () => fitGp({ x: big(60000), y: big(60000), kernel: se }), /training covariance \(60000 × 60000.*dense memory/],
    // the Fourier engine (the former StructuredGp) rejects what it cannot fit, naming the field
    [T, () => cascal.fitGp({ ...SGOOD, engine: 'fourier', kernel: se }), /^engine: .*no exact Fourier basis/],
    [T, () => cascal.fitGp({ ...SGOOD, engine: 'fourier', noise: { type: 'fixed', variances: X8.map(() => 1e-3) } }), /^engine: .*per-point/],
    [H, () => cascal.fitGp({ ...SGOOD, engine: 'fourier', fourier: { maxFeatures: HUGE } }), /^fourier\.maxFeatures/],
    [N, () => cascal.fitGp({ ...SGOOD, engine: 'fourier', fourier: { tolerance: NaN } }), /^fourier\.tolerance/],
    [L, () => cascal.fitGp({ ...SGOOD, engine: 'fourier', y: SGOOD.y.slice(1) }), /^y/],
  ] },
  fitGpStarts: { cases: [
    [T, () => cascal.fitGpStarts('x', { run: [] }), /object|request/],
    [M, () => cascal.fitGpStarts({ ...GOOD, optimize: { restarts: 1 } }), /^batch/],
    [T, () => cascal.fitGpStarts({ ...GOOD, optimize: { restarts: 1 } }, { run: 'all' }), /^batch\.run: expected an array/],
    [T, () => cascal.fitGpStarts({ ...GOOD, optimize: { restarts: 1 } }, { run: [-1] }), /^batch\.run\[0\]: expected a non-negative whole number/],
    [T, () => cascal.fitGpStarts({ ...GOOD, optimize: { restarts: 1 } }, { run: [], done: [{ theta: 1 }] }), /^batch\.done\[0\]: expected a start report/],
    [T, () => cascal.fitGpStarts({ ...GOOD, optimize: { restarts: 1 } }, { run: [], every: 1 }), /^batch\.every: expected no such field/],
    [T, () => cascal.fitGpStarts({ ...GOOD, optimize: { restarts: 1 } }, [{ run: [] }, { run: 'all' }]), /^batch\[1\]\.run: expected an array/],
    [N, () => cascal.fitGpStarts({ ...GOOD, optimize: { restarts: 1 } }, { run: [NaN] }), /^batch\.run\[0\]/],
    [N, () => cascal.fitGpStarts({ ...GOOD, y: [0, NaN, 1] }, { run: [0] }), /^y\[1\]: expected a finite number/],
    [L, () => cascal.fitGpStarts({ ...GOOD, y: [0, 1] }, { run: [0] }), /^y: expected 3/],
    [T, () => cascal.fitGpStarts({ ...GOOD, threads: 0 }, { run: [0] }), /^threads: expected a whole number from 1 to 256/],
    [H, () => cascal.fitGpStarts({ ...GOOD, threads: 1e6 }, { run: [0] }), /^threads: expected a whole number from 1 to 256/],
  ] },
  // the deprecated alias runs the same parser as fitGp: the same errors, field by field
  'GpModel.fit': { cases: [
    [T, () => cascal.GpModel.fit('x'), /object|request/],
    [M, () => cascal.GpModel.fit({ ...GOOD, kernel: undefined }), /^kernel/],
    [E, () => cascal.GpModel.fit({ ...GOOD, x: [], y: [] }), /^x/],
    [N, () => cascal.GpModel.fit({ ...GOOD, y: [0, NaN, 1] }), /^y\[1\]: expected a finite number/],
    [L, () => cascal.GpModel.fit({ ...GOOD, y: [0, 1] }), /^y: expected 3/],
  ] },
  'GpModel.fromJSON': { cases: [
    [T, () => GpModel.fromJSON(5), /^model: expected/],
    [T, () => GpModel.fromJSON('not json'), /^model: expected JSON text/],
    [M, () => GpModel.fromJSON({}), /format/],
    [M, () => GpModel.fromJSON(), /^model/],
    [E, () => { const j = gp().toJSON(); j.x = { data: [], dims: 1 }; j.y = []; return GpModel.fromJSON(j); }, /^x/],
    [N, () => { const j = gp().toJSON(); j.y[1] = NaN; return GpModel.fromJSON(j); }, /^model\.y\[1\]: expected a finite number/],
    [N, () => { const j = gp().toJSON(); j.kernel.lengthscale = Infinity; return GpModel.fromJSON(j); }, /^model\.kernel\.lengthscale/],
    [L, () => { const j = gp().toJSON(); j.y.pop(); return GpModel.fromJSON(j); }, /^y: expected 3/],
    // a file of the former StructuredGp (cascal.structured-gp, version 1)
    [L, () => { const j = sgp().toJSON(); return GpModel.fromJSON({ ...j, format: 'cascal.structured-gp', version: 1, tolerance: j.fourier.tolerance, maxFeatures: j.fourier.maxFeatures, y: [1] }); }, /^y/],
  ] },
  'GpModel#predict': { make: gp, cases: [
    [T, (m) => m.predict('abc'), /^xq: expected rows/],
    [T, (m) => m.predict([0], 5), /^options: expected an object/],
    [T, (m) => m.predict([0], { cov: 'yes' }), /^options\.cov: expected true or false/],
    [T, (m) => m.predict([0], { covv: true }), /^options\.covv: expected no such option/],
    [T, (m) => m.predict([0], { '': true }), /^options\."": expected no such option; use cov/],
    [M, (m) => m.predict(), /^xq: expected rows/],
    [N, (m) => m.predict([NaN]), /^xq\[0\]: expected a finite number/],
    [L, (m) => m.predict([[0, 1]]), /^xq: expected 1 columns/],
    [H, (m) => m.predict(big(100000), { cov: true }), /predictive covariance \(100000 × 100000.*dense memory/],
  ] },
  'GpModel#sample': { make: gp, cases: [
    [T, (m) => m.sample([0], 'x', 0), /^n: expected a non-negative whole number/],
    [T, (m) => m.sample([0], 1, 0.5), /^seed/],
    [M, (m) => m.sample([0]), /^n:/],
    [N, (m) => m.sample([0], NaN, 0), /^n:/],
    [N, (m) => m.sample([0], 1, Infinity), /^seed/],
    [N, (m) => m.sample([Infinity], 1, 0), /^xq\[0\]/],
    [L, (m) => m.sample([[0, 1]], 1, 0), /^xq: expected 1 columns/],
    [H, (m) => m.sample([0], HUGE, 0), /samples \(.*dense memory/],
  ] },
  'GpModel#uncertaintyPsd': { make: gp, cases: [
    [T, (m) => m.uncertaintyPsd(GRID, 5), /^options: expected an options object/],
    [T, (m) => m.uncertaintyPsd(GRID, { method: 7 }), /^options\.method/],
    [M, (m) => m.uncertaintyPsd(), /grid/],
    [E, (m) => m.uncertaintyPsd([]), /^grid: expected at least 2/],
    [N, (m) => m.uncertaintyPsd([0, NaN, 1]), /^grid\[1\]/],
    [L, (m) => m.uncertaintyPsd([0, 0.1, 0.25]), /^grid\[\d\]/],
    [H, (m) => m.uncertaintyPsd(lin(100000)), /dense memory/],
  ] },
  'GpModel#planCalibration': { make: gp, cases: [
    [T, (m) => m.planCalibration(5), /^plan: expected an object/],
    [T, (m) => m.planCalibration({ ...PLAN, metric: { type: 7 } }), /^metric\.type/],
    [T, (m) => m.planCalibration({ ...PLAN, kernel: se }), /^kernel: expected no such field when planning from a fitted model/],
    [M, (m) => m.planCalibration({ ...PLAN, metric: undefined }), /^metric/],
    [E, (m) => m.planCalibration({ ...PLAN, candidates: [] }), /^candidates/],
    [N, (m) => m.planCalibration({ ...PLAN, target: NaN }), /^target/],
    [L, (m) => m.planCalibration({ ...PLAN, metric: { type: 'bandPower', band: [1] } }), /^metric\.band/],
    [H, (m) => m.planCalibration({ ...PLAN, maxPoints: HUGE }), /^maxPoints/],
  ] },
  'GpModel#crossValidate': { make: gp, cases: [
    [T, (m) => m.crossValidate('x', 0), /^folds/],
    [M, (m) => m.crossValidate(), /^folds/],
    [N, (m) => m.crossValidate(NaN, 0), /^folds/],
    [H, (m) => m.crossValidate(HUGE, 0), /^folds/],
    [L, (m) => m.crossValidate(9, 0), /^folds: expected a number of folds in 2..=3/],
    [T, (m) => m.crossValidate(2, 'x'), /^seed/],
  ] },
  'GpModel#atOptimum': { make: () => fitGp({ ...GOOD, optimize: { restarts: 1, seed: 0 } }), cases: [
    [T, (m) => m.atOptimum('x'), /^optimum: expected a non-negative whole number/],
    [M, (m) => m.atOptimum(), /^optimum/],
    [N, (m) => m.atOptimum(Infinity), /^optimum/],
    [N, (m) => m.atOptimum(-1), /^optimum/],
    [H, (m) => m.atOptimum(HUGE), /^optimum: expected an index into the fit's \d distinct optima/],
    [L, () => gp().atOptimum(0), /^optimum: expected a model whose hyperparameters were optimised/],
  ] },
  'GpModel#engine': { make: gp, cases: [] },
  'GpModel#jitter': { make: gp, cases: [] },
  'GpModel#kernel': { make: gp, cases: [] },
  'GpModel#logMarginalLikelihood': { make: gp, cases: [] },
  'GpModel#mean': { make: gp, cases: [] },
  'GpModel#noise': { make: gp, cases: [] },
  'GpModel#report': { make: gp, cases: [] },
  'GpModel#toJSON': { make: gp, cases: [] },
  'GpModel#free': { make: gp, cases: [] },
  fitCascade: { cases: [
    [T, () => cascal.fitCascade('x'), /object|request/],
    [T, () => cascal.fitCascade({ stages: STAGES, propagation: 'sideways' }), /^propagation/],
    [M, () => cascal.fitCascade({}), /^stages/],
    [M, () => cascal.fitCascade({ stages: [STAGES[0], { ...STAGES[1], reference: undefined }] }), /^stages\[1\]\.reference/],
    [E, () => cascal.fitCascade({ stages: [] }), /^stages/],
    [N, () => cascal.fitCascade({ stages: [{ ...STAGES[0], target: X8.map((v, i) => (i === 3 ? NaN : v)) }, STAGES[1]] }), /^stages\[0\]\.target\[3\]/],
    [L, () => cascal.fitCascade({ stages: [STAGES[0], { ...STAGES[1], reference: [0, 1] }] }), /^stages\[1\]\.reference/],
    [H, () => cascal.fitCascade({ stages: [{ ...STAGES[0], input: big(60000), target: big(60000) }] }), /dense memory/],
    [T, () => cascal.fitCascade({ stages: STAGES, threads: 'two' }), /^threads: expected a whole number from 1 to 256/],
  ] },
  fitCascadeStarts: { cases: [
    [T, () => cascal.fitCascadeStarts('x', []), /object|request/],
    [M, () => cascal.fitCascadeStarts({ stages: STAGES }), /^batches/],
    [T, () => cascal.fitCascadeStarts({ stages: STAGES }, { run: [0] }), /^batches: expected an array/],
    [T, () => cascal.fitCascadeStarts({ stages: STAGES }, [{ run: 'all' }]), /^batches\[0\]\.run: expected an array/],
    [N, () => cascal.fitCascadeStarts({ stages: STAGES }, [{ run: [], done: [] }, { run: [NaN] }]), /^batches\[1\]\.run\[0\]/],
    [T, () => cascal.fitCascadeStarts({ stages: STAGES }, [{ run: [], done: [{ theta: 1 }] }]), /^batches\[0\]\.done\[0\]: expected a start report/],
    [E, () => cascal.fitCascadeStarts({ stages: [] }, []), /^stages/],
    [N, () => cascal.fitCascadeStarts({ stages: [{ ...STAGES[0], target: X8.map((v, i) => (i === 3 ? NaN : v)) }, STAGES[1]] }, []), /^stages\[0\]\.target\[3\]/],
    [L, () => cascal.fitCascadeStarts({ stages: [STAGES[0], { ...STAGES[1], reference: [0, 1] }] }, []), /^stages\[1\]\.reference/],
    [H, () => cascal.fitCascadeStarts({ stages: STAGES, threads: 1e6 }, []), /^threads: expected a whole number from 1 to 256/],
  ] },
  'Cascade.fromJSON': { cases: [
    [T, () => cascal.Cascade.fromJSON(5), /cascade|file|format/],
    [T, () => cascal.Cascade.fromJSON('{'), /JSON/],
    [M, () => cascal.Cascade.fromJSON({}), /^format: expected "cascal\.cascade"/],
    [E, () => { const j = cascade().toJSON(); j.stages = []; return cascal.Cascade.fromJSON(j); }, /stages/],
  ] },
  'Cascade#predict': { make: cascade, cases: [
    [T, (c) => c.predict('x'), /^xq: expected rows/],
    [T, (c) => c.predict([0], 5), /^options: expected an object/],
    [T, (c) => c.predict([0], { cov: 1 }), /^options\.cov/],
    [T, (c) => c.predict([0], { covv: true }), /^options\.covv: expected no such option/],
    [M, (c) => c.predict(), /^xq/],
    [N, (c) => c.predict([0, NaN]), /^xq\[1\]/],
    [L, (c) => c.predict([[0, 1]]), /^xq: expected 1 columns/],
    [H, (c) => c.predict(big(100000), { cov: true }), /dense memory/],
  ] },
  'Cascade#stage': { make: cascade, cases: [
    [T, (c) => c.stage('x'), /^k: expected a non-negative whole stage index/],
    [M, (c) => c.stage(), /^k:/],
    [N, (c) => c.stage(NaN), /^k:/],
    [N, (c) => c.stage(-1), /^k:/],
    [H, (c) => c.stage(HUGE), /^k: expected a stage index below 2/],
  ] },
  'Cascade#uncertaintyPsd': { make: cascade, cases: [
    [T, (c) => c.uncertaintyPsd(GRID, 5), /^options: expected an options object/],
    [M, (c) => c.uncertaintyPsd(), /grid/],
    [E, (c) => c.uncertaintyPsd([]), /^grid: expected at least 2/],
    [N, (c) => c.uncertaintyPsd([0, NaN, 1]), /^grid\[1\]/],
    [L, (c) => c.uncertaintyPsd([[0, 1], [1, 2]]), /^grid: expected a 1-D equally spaced grid, or give options\.dx/],
    [H, (c) => c.uncertaintyPsd(lin(100000)), /dense memory/],
  ] },
  'Cascade#planCalibration': { make: cascade, cases: [
    [T, (c) => c.planCalibration(5), /^plan: expected an object/],
    [T, (c) => c.planCalibration({ ...PLAN, stage: 'x' }), /^stage: expected a stage index below 2/],
    [M, (c) => c.planCalibration({ ...PLAN, candidates: undefined }), /^candidates/],
    [E, (c) => c.planCalibration({ ...PLAN, candidates: [] }), /^candidates/],
    [N, (c) => c.planCalibration({ ...PLAN, candidates: [0, NaN] }), /^candidates\[1\]/],
    [L, (c) => c.planCalibration({ ...PLAN, candidates: [[0, 1]] }), /^candidates/],
    [H, (c) => c.planCalibration({ ...PLAN, stage: HUGE }), /^stage: expected a stage index below 2/],
  ] },
  'Cascade#toJSON': { make: cascade, cases: [] },
  'Cascade#report': { make: cascade, cases: [] },
  estimateCascade: { cases: [
    [T, () => cascal.estimateCascade('x'), /object|request|cascade/],
    [T, () => cascal.estimateCascade({ stages: STAGES, engine: 'sparse' }), /^engine: expected one of "auto", "dense", "fourier"/],
    [M, () => cascal.estimateCascade({}), /^stages/],
    [E, () => cascal.estimateCascade({ stages: [] }), /^stages/],
    [N, () => cascal.estimateCascade({ stages: [{ ...STAGES[0], target: X8.map((v, i) => (i === 3 ? NaN : v)) }, STAGES[1]] }), /^stages\[0\]\.target\[3\]/],
    [L, () => cascal.estimateCascade({ stages: [STAGES[0], { ...STAGES[1], reference: [0, 1] }] }), /^stages\[1\]\.reference/],
    [H, () => cascal.estimateCascade({ stages: STAGES, fourier: { maxFeatures: HUGE } }), /^fourier\.maxFeatures/],
  ] },
  kernelPresets: { cases: [
    [T, () => cascal.kernelPresets('x'), /^options/],
    [M, () => cascal.kernelPresets({}), /^dims/],
    [E, () => cascal.kernelPresets({ dims: 0 }), /^dims: expected at least one input column/],
    [N, () => cascal.kernelPresets({ dims: NaN }), /^options\.dims: expected a finite number/],
    [H, () => cascal.kernelPresets({ dims: HUGE }), /^dims/],
    [L, () => cascal.kernelPresets({ dims: 2, axis: 5 }), /^axis: expected an input column below 2/],
    [T, () => cascal.kernelPresets({ dims: 2, teeth: 'four' }), /^teeth/],
  ] },
  'Cascade#nStages': { make: cascade, cases: [] },
  'LookupCascade.fromJSON': { cases: [
    [T, () => cascal.LookupCascade.fromJSON(5), /^lookup: expected a cascal\.lookup-cascade model file/],
    [T, () => cascal.LookupCascade.fromJSON('{'), /^lookup: expected JSON text/],
    [M, () => cascal.LookupCascade.fromJSON({}), /^format: expected "cascal\.lookup-cascade"/],
    [M, () => { const j = lookup().toJSON(); delete j.stages[1].values; return cascal.LookupCascade.fromJSON(j); }, /^stages\[1\]\.values: expected .*\(missing\)/],
    [E, () => { const j = lookup().toJSON(); j.stages = []; return cascal.LookupCascade.fromJSON(j); }, /^stages: expected a non-empty list/],
    [N, () => { const j = lookup().toJSON(); j.stages[1].values[3] = NaN; return cascal.LookupCascade.fromJSON(j); }, /^lookup\.stages\[1\]\.values\[3\]: expected a finite number/],
    [L, () => { const j = lookup().toJSON(); j.stages[1].values.pop(); return cascal.LookupCascade.fromJSON(j); }, /^stages\[1\]\.values: expected 8 values/],
  ] },
  'LookupCascade#toJSON': { make: lookup, cases: [] },
  'CpaLookup.fromJSON': { cases: [
    [T, () => cascal.CpaLookup.fromJSON(5), /^cpaLookup: expected a cascal\.cpa-lookup model file/],
    [T, () => cascal.CpaLookup.fromJSON('{'), /^cpaLookup: expected JSON text/],
    [M, () => cascal.CpaLookup.fromJSON({}), /^format: expected "cascal\.cpa-lookup"/],
    [E, () => { const j = cpaLookup().toJSON(); j.stages = []; return cascal.CpaLookup.fromJSON(j); }, /^stages: expected 2 tables/],
    [N, () => { const j = cpaLookup().toJSON(); j.stages[1].values[3] = Infinity; return cascal.CpaLookup.fromJSON(j); }, /^cpaLookup\.stages\[1\]\.values\[3\]: expected a finite number/],
    [L, () => { const j = cpaLookup().toJSON(); j.stages[1].values.pop(); return cascal.CpaLookup.fromJSON(j); }, /^stages\[1\]\.values: expected 16 values/],
    [H, () => { const j = cpaLookup().toJSON(); j.stages[0].nodes = [4294967295, 4294967295]; return cascal.CpaLookup.fromJSON(j); }, /^stages\[0\]\.values: expected 18446744065119617025 values/],
  ] },
  'CpaLookup#toJSON': { make: cpaLookup, cases: [] },
  'OpsInverse.fromJSON': { cases: [
    [T, () => cascal.OpsInverse.fromJSON(5), /^inverse: expected a cascal\.ops-inverse model file/],
    [T, () => cascal.OpsInverse.fromJSON('{'), /^inverse: expected JSON text/],
    [M, () => cascal.OpsInverse.fromJSON({}), /^format: expected "cascal\.ops-inverse"/],
    [E, () => { const j = inverse().toJSON(); j.coefficients = []; return cascal.OpsInverse.fromJSON(j); }, /^coefficients: expected 2 lists/],
    [N, () => { const j = inverse().toJSON(); j.coefficients[1][7] = NaN; return cascal.OpsInverse.fromJSON(j); }, /^inverse\.coefficients\[1\]\[7\]: expected a finite number/],
    [L, () => { const j = inverse().toJSON(); j.coefficients[0].pop(); return cascal.OpsInverse.fromJSON(j); }, /^coefficients\[0\]: expected 98 values for order \[3, 3\]/],
  ] },
  'OpsInverse#toJSON': { make: inverse, cases: [] },
  'Cascade#propagation': { make: cascade, cases: [] },
  'Cascade#free': { make: cascade, cases: [] },
  fitLookupCascade: { cases: [
    [T, () => cascal.fitLookupCascade('x'), /object|request/],
    [T, () => cascal.fitLookupCascade({ ...LOOKUP, interpolation: 'quadratic' }), /^interpolation/],
    [T, () => cascal.fitLookupCascade({ ...LOOKUP, '': 1 }), /^"": expected no such field; fitLookupCascade takes stages, interpolation/],
    [T, () => cascal.fitLookupCascade({ stages: [{ input: X8, target: X8, '': 1 }] }), /^stages\[0\]\."": expected no such field; a lookup stage takes input, target/],
    [M, () => cascal.fitLookupCascade({}), /^stages/],
    [E, () => cascal.fitLookupCascade({ stages: [] }), /^stages: expected a non-empty list/],
    [E, () => cascal.fitLookupCascade({ stages: [{ input: [], target: [] }] }), /^stages\[0\]\.input/],
    [N, () => cascal.fitLookupCascade({ stages: [{ input: [0, NaN, 2], target: [0, 1, 2] }] }), /^stages\[0\]\.input\[1\]/],
    [L, () => cascal.fitLookupCascade({ stages: [{ input: [0, 1, 2], target: [0, 1] }] }), /^stages\[0\]\.target: expected 3 values/],
  ] },
  'LookupCascade#predict': { make: lookup, cases: [
    [T, (l) => l.predict('x'), /^xq/],
    [M, (l) => l.predict(), /^xq/],
    [N, (l) => l.predict([Infinity]), /^xq\[0\]/],
    [L, (l) => l.predict([[0, 1]]), /^xq/],
  ] },
  'LookupCascade#free': { make: lookup, cases: [] },
  simulateCase2: { cases: [
    [T, () => cascal.simulateCase2('2.1'), /^options/],
    [T, () => cascal.simulateCase2({ case: 2.1, seed: 1 }), /^case/],
    [T, () => cascal.simulateCase2({ case: '2.1', seed: 1, '': 1 }), /^"": expected no such option; use case, seed, n1, run/],
    [M, () => cascal.simulateCase2({ case: '2.1' }), /^seed/],
    [N, () => cascal.simulateCase2({ case: '2.1', seed: NaN }), /^options\.seed: expected a finite number/],
    [N, () => cascal.simulateCase2({ case: '2.1', seed: 1, n1: Infinity }), /^options\.n1: expected a finite number/],
    [H, () => cascal.simulateCase2({ case: '2.1', seed: 1, n1: 1e9 }), /^n1: expected a whole number in 0\.\.=100000/],
    [L, () => cascal.simulateCase2({ case: '2.1', seed: 1, n1: 1 }), /^n1/],
  ] },
  monteCarloCase2: { cases: [
    [T, () => cascal.monteCarloCase2('2.1'), /^options/],
    [T, () => cascal.monteCarloCase2({ case: '2.1', runs: 1, seed: 1, onProgress: 5 }), /^onProgress: expected a function/],
    [M, () => cascal.monteCarloCase2({ case: '2.1', seed: 1 }), /^runs/],
    [E, () => cascal.monteCarloCase2({ case: '2.1', runs: 1, seed: 1, methods: [] }), /^methods: expected a non-empty list/],
    [N, () => cascal.monteCarloCase2({ case: '2.1', runs: NaN, seed: 1 }), /^runs/],
    [H, () => cascal.monteCarloCase2({ case: '2.1', runs: HUGE, seed: 1 }), /^runs: expected at most/],
    [H, () => cascal.monteCarloCase2({ case: '2.1', runs: 1, seed: 1, n1: 1e9 }), /^n1: expected a number of D1 points between 3 and 100000 \(got 1000000000\)/],
    [H, () => cascal.monteCarloCase2({ case: '2.1', runs: 1, seed: 1, n1: 50000 }), /^n1: expected at most \d+ D1 points with the GP methods \(got 50000\).*dense-memory budget/],
    [H, () => cascal.monteCarloCase2({ case: '2.1', runs: 1, seed: 1, restarts0: 1e6 }), /^restarts0: expected at most 100 random restarts \(got 1000000\)/],
    [T, () => cascal.monteCarloCase2({ case: '2.1', runs: 1, seed: 1, methods: ['full', 'full'] }), /^methods\[1\]: expected each method once/],
  ] },
  cpaPreset: { cases: [
    [T, () => cascal.cpaPreset('z'), /^options/],
    [M, () => cascal.cpaPreset({}), /^axis/],
    [N, () => cascal.cpaPreset({ axis: NaN }), /^options\.axis: expected a finite number/],
    [H, () => cascal.cpaPreset({ axis: 0, teeth: HUGE }), /^teeth/],
    [T, () => cascal.cpaPreset({ axis: 0, referenceNoiseVariance: 'x' }), /^referenceNoiseVariance: expected a number/],
    [H, () => cascal.cpaPreset({ axis: 0, referenceNoiseVariance: 1 }), /^referenceNoiseVariance: expected the reference instrument/],
  ] },
  simulateCpa: { cases: [
    [T, () => cascal.simulateCpa(3), /^options/],
    [M, () => cascal.simulateCpa(), /^options: expected an object/],
    [M, () => cascal.simulateCpa({}), /^seed/],
    [N, () => cascal.simulateCpa({ seed: 1, teeth: NaN }), /^options\.teeth: expected a finite number/],
    [L, () => cascal.simulateCpa({ seed: 1, n1: 7 }), /^n1: expected a perfect square/],
    [H, () => cascal.simulateCpa({ seed: 1, n1: 1e10 }), /^n1/],
  ] },
  fitCpa: { cases: [
    [T, () => cascal.fitCpa('x'), /object|request/],
    [T, () => cascal.fitCpa({ ...CPA, form: 7 }), /^form/],
    [T, () => cascal.fitCpa({ ...CPA, '': 1 }), /^"": expected no such fitCpa option/],
    [T, () => cascal.fitCpa({ ...CPA, optimize: { restarts: 0, '': 1 } }), /^stages\[0\]\.optimize\."": expected no such option; use restarts, maxIter, maxEvaluations, seed, agree, maxRestarts, subsample/],
    [T, () => cascal.fitCpa({ ...CPA, optimize: { restarts: 'often' } }), /^stages\[0\]\.optimize\.restarts: expected a non-negative integer or "auto"/],
    [T, () => cascal.fitCpa({ ...CPA, optimize: { restarts: 1, agree: 2 } }), /^stages\[0\]\.optimize\.agree: expected only with restarts: "auto"/],
    [L, () => cascal.fitCpa({ ...CPA, optimize: { restarts: 'auto', agree: 0 } }), /^stages\[0\]\.optimize\.agree: expected a positive integer/],
    [H, () => cascal.fitCpa({ ...CPA, optimize: { restarts: 'auto', agree: 5, maxRestarts: 2 } }), /^stages\[0\]\.optimize\.agree: expected at most maxRestarts \+ 1 = 3 starts/],
    [L, () => cascal.fitCpa({ ...CPA, optimize: { restarts: 0, maxEvaluations: 0 } }), /^stages\[0\]\.optimize\.maxEvaluations: expected a positive integer/],
    [L, () => cascal.fitCpa({ ...CPA, optimize: { restarts: 0, subsample: 99 } }), /^stages\[0\]\.optimize\.subsample: expected false, 0, or at least 100 rows/],
    [T, () => cascal.fitCpa({ ...CPA, optimize: { restarts: 0, subsample: 'half' } }), /^stages\[0\]\.optimize\.subsample: expected false, 0, or at least 100 rows/],
    [M, () => cascal.fitCpa({ ...CPA, stage1: undefined }), /^stage1/],
    [E, () => cascal.fitCpa({ ...CPA, stage0: { input: [], target: [] } }), /^stage0\.input/],
    [N, () => cascal.fitCpa({ ...CPA, stage0: { ...CPA.stage0, target: Array(25).fill(Infinity) } }), /^stage0\.target\[0\]/],
    [L, () => cascal.fitCpa({ ...CPA, stage0: { ...CPA.stage0, target: [1, 2] } }), /^stage0\.target/],
    [H, () => cascal.fitCpa({ ...CPA, teeth: HUGE }), /^teeth/],
    [E, () => cascal.fitCpa({ ...CPA, referenceNoiseVariance: 0 }), /^referenceNoiseVariance: expected the reference instrument/],
    [T, () => cascal.fitCpa({ ...CPA, referenceNoiseVariance: [1e-6] }), /^referenceNoiseVariance: expected a number/],
  ] },
  fitCpaLookup: { cases: [
    [T, () => cascal.fitCpaLookup('x'), /object|request|stage0/],
    [M, () => cascal.fitCpaLookup({}), /^stage0: expected an object/],
    [N, () => cascal.fitCpaLookup({ stage0: { ...CPA.stage0, target: Array(25).fill(NaN) }, stage1: CPA.stage1, axis: 0 }), /^stage0\.target\[0\]/],
    [L, () => cascal.fitCpaLookup({ stage0: CPA.stage0, stage1: { input: { data: [0, 0, 1, 1, 2, 2], dims: 2 }, reference: { data: [0, 0, 1, 1, 2, 2], dims: 2 } }, axis: 0 }), /square grid/],
    [E, () => cascal.fitCpaLookup({ stage0: CPA.stage0, stage1: { input: [], reference: [] }, axis: 0 }), /^stage1\.input/],
  ] },
  'CpaLookup#predict': { make: cpaLookup, cases: [
    [T, (l) => l.predict('x'), /^xq/],
    [M, (l) => l.predict(), /^xq/],
    [N, (l) => l.predict({ data: [Infinity, 0], dims: 2 }), /^xq/],
    [L, (l) => l.predict([0, 1]), /^xq/],
  ] },
  'CpaLookup#free': { make: cpaLookup, cases: [] },
  uncertaintyPsd: { cases: [
    [T, () => cascal.uncertaintyPsd(5), /^source: expected a GpModel, a Cascade or \{cov\}/],
    [M, () => cascal.uncertaintyPsd({}), /^source/],
    [E, () => cascal.uncertaintyPsd({ cov: [] }, undefined, { dx: 1 }), /^source\.cov/],
    [N, () => cascal.uncertaintyPsd({ cov: [[1, NaN], [NaN, 1]] }, undefined, { dx: 1 }), /^source\.cov/],
    [L, () => cascal.uncertaintyPsd({ cov: [1, 2, 3] }, undefined, { dx: 1 }), /^source\.cov: expected a square/],
    [H, () => cascal.uncertaintyPsd(gp(), lin(100000)), /dense memory/],
  ] },
  planCalibration: { cases: [
    [T, () => cascal.planCalibration(5), /^plan: expected an object/],
    [T, () => cascal.planCalibration(PLAN, { not: 'a model' }), /^source: expected a fitted GpModel or Cascade/],
    [M, () => cascal.planCalibration(PLAN), /^kernel/],
    [E, () => cascal.planCalibration({ ...PLAN, kernel: se, candidates: [] }), /^candidates/],
    [N, () => cascal.planCalibration({ ...PLAN, kernel: se, existing: [Infinity] }), /^existing\[0\]/],
    [L, () => cascal.planCalibration({ ...PLAN, kernel: se, existing: [0, 1], existingTargets: [1] }), /^existingTargets/],
    [H, () => cascal.planCalibration({ ...PLAN, kernel: se, maxPoints: HUGE }), /^maxPoints/],
  ] },
  exportCorrection: { cases: [
    [T, () => cascal.exportCorrection(5), /^source: expected a GpModel \(fitGp\) or a Cascade/],
    [T, () => cascal.exportCorrection(gp(), 'x'), /^options: expected an object/],
    [T, () => cascal.exportCorrection(gp(), { kind: 'trig' }), /^options\.kind: expected "table" for this model/],
    [M, () => cascal.exportCorrection(), /^source/],
    [E, () => cascal.exportCorrection(gp(), { domain: [] }), /^options\.domain: expected 1 ranges/],
    [N, () => cascal.exportCorrection(gp(), { maxDeviation: NaN }), /^options\.maxDeviation: expected a finite number/],
    [N, () => cascal.exportCorrection(gp(), { domain: [[0, Infinity]] }), /^options\.domain/],
    [L, () => cascal.exportCorrection(gp(), { points: [10, 10] }), /^options\.points: expected one node count, found 2/],
    [H, () => cascal.exportCorrection(gp(), { points: HUGE }), /^options\.points/],
    [H, () => cascal.exportCorrection(gp(), { maxDeviation: 1e-300 }), /^options\.maxDeviation: expected a deviation a cubic table of at most 1024 nodes/],
  ] },
  calibrationReport: { cases: [
    [T, () => cascal.calibrationReport(5), /^request: expected an object/],
    [T, () => cascal.calibrationReport({ subjects: [{ name: 'm', source: 42 }] }), /^subjects\[0\]\.source: expected a GpModel or Cascade/],
    [M, () => cascal.calibrationReport({}), /^subjects: expected at least one/],
    [E, () => cascal.calibrationReport({ subjects: [] }), /^subjects: expected at least one/],
    [N, () => cascal.calibrationReport({ subjects: [{ name: 'm', source: gp() }], validation: [{ label: 'v', points: 1, rms: NaN }] }), /^validation\[0\]\.rms/],
    [L, () => cascal.calibrationReport({ subjects: [{ name: 'm', source: gp() }], files: [{ name: 'f.csv', text: 'a,b\n1\n' }] }), /f\.csv/],
    [H, () => cascal.calibrationReport({ subjects: [{ name: 'm', source: gp() }], correction: { points: HUGE } }), /^correction\.points/],
  ] },
  temporalPsd: { cases: [
    [T, () => cascal.temporalPsd(5, { speed: 1 }), /^source/],
    [M, () => cascal.temporalPsd(PSD, {}), /^options\.speed/],
    [E, () => cascal.temporalPsd({ freq: [], psd: [] }, { speed: 1 }), /^source\.freq|source/],
    [N, () => cascal.temporalPsd(PSD, { speed: NaN }), /^options\.speed: expected a finite number/],
    [L, () => cascal.temporalPsd({ freq: [0, 1, 2], psd: [1, 1] }, { speed: 1 }), /^source\.psd/],
    [H, () => cascal.temporalPsd(gp(), { trajectory: { profile: 'constant', x0: 0, speed: 1, dt: 0.01, samples: 1e9 } }), /^options\.trajectory\.samples/],
  ] },
  welch: { cases: [
    [T, () => cascal.welch('abc', { dx: 1 }), /^signal: expected a list of numbers/],
    [M, () => cascal.welch(SIG, {}), /^options\.dx/],
    [E, () => cascal.welch([], { dx: 1 }), /^signal/],
    [N, () => cascal.welch([1, NaN, 2, 3], { dx: 1 }), /^signal\[1\]/],
    [N, () => cascal.welch(SIG, { dx: Infinity }), /^options\.dx/],
    [L, () => cascal.welch(SIG, { dx: 1, nperseg: 16, noverlap: 16 }), /^options\.noverlap/],
    [H, () => cascal.welch(SIG, { dx: 1, nperseg: HUGE }), /^options\.nperseg/],
  ] },
  periodogram: { cases: [
    [T, () => cascal.periodogram(7, { dx: 1 }), /^signal/],
    [M, () => cascal.periodogram(SIG), /^options/],
    [E, () => cascal.periodogram([], { dx: 1 }), /^signal/],
    [N, () => cascal.periodogram([1, NaN, 2], { dx: 1 }), /^signal\[1\]: expected a finite number/],
    [H, () => cascal.periodogram(SIG, { dx: 1, nfft: HUGE }), /^options\.nfft/],
  ] },
  cumulativePower: { cases: [
    [T, () => cascal.cumulativePower('f', [1]), /^freq/],
    [T, () => cascal.cumulativePower([0, 1], [1, 1], { rule: 'simpson' }), /^options\.rule/],
    [M, () => cascal.cumulativePower([0, 1]), /^psd/],
    [E, () => cascal.cumulativePower([], []), /^freq: expected at least one frequency/],
    [N, () => cascal.cumulativePower([0, 1], [1, Infinity]), /^psd\[1\]: expected a finite number/],
    [L, () => cascal.cumulativePower([0, 1], [1]), /^psd: expected 2 values/],
  ] },
  errorBudget: { cases: [
    [T, () => cascal.errorBudget('x'), /^budget: expected an object/],
    [M, () => cascal.errorBudget({ ...BUDGET, plant: undefined }), /^plant/],
    [E, () => cascal.errorBudget({ ...BUDGET, freq: [] }), /^freq/],
    [N, () => cascal.errorBudget({ ...BUDGET, freq: [1, NaN] }), /^freq\[1\]/],
    [L, () => cascal.errorBudget({ ...BUDGET, plant: { num: [1], den: [] } }), /^plant\.den/],
    [H, () => cascal.errorBudget({ ...BUDGET, freq: { from: 1, to: 2, points: HUGE } }), /^freq\.points/],
  ] },
  opsForward: { cases: [
    [T, () => cascal.opsForward('g', [0, 0], [0, 0]), /^geometry/],
    [M, () => cascal.opsForward(G, [0, 0]), /^theta/],
    [N, () => cascal.opsForward(G, [0, 0], [NaN, 0]), /^theta\[0\]: expected a finite number/],
    [L, () => cascal.opsForward(G, [0], [0, 0]), /^phi: expected \[phi_z, phi_x\]/],
    [E, () => cascal.opsForward(G, [], [0, 0]), /^phi/],
  ] },
  opticalGain: { cases: [
    [T, () => cascal.opticalGain(G, [0, 0], { method: 'forward' }), /^options\.method/],
    [T, () => cascal.opticalGain(G, [0, 0], { '': 1 }), /^options\."": expected no such option; use method, step, maxCond/],
    [M, () => cascal.opticalGain(G), /^phi/],
    [N, () => cascal.opticalGain(G, [Infinity, 0]), /^phi\[0\]: expected a finite number/],
    [L, () => cascal.opticalGain(G, [0, 0, 0]), /^phi/],
    [E, () => cascal.opticalGain(G, []), /^phi/],
  ] },
  gainDeterminantMap: { cases: [
    [T, () => cascal.gainDeterminantMap(G, 'grid'), /^grid/],
    [M, () => cascal.gainDeterminantMap(G, {}), /^grid\.phiZ/],
    [E, () => cascal.gainDeterminantMap(G, { phiZ: [], phiX: 4 }), /^grid\.phiZ/],
    [N, () => cascal.gainDeterminantMap(G, { phiZ: [0, NaN], phiX: 4 }), /^grid\.phiZ/],
    [H, () => cascal.gainDeterminantMap(G, { phiZ: 1e6, phiX: 1e6 }), /^grid\.phiZ: expected a grid size between 1 and 4096/],
  ] },
  principalCase: { cases: [
    [T, () => cascal.principalCase(G, 5, 10), /^case: expected "A", "B", "C" or "D"/],
    [T, () => cascal.principalCase(G, 'A', 'x'), /^n: expected a whole number/],
    [M, () => cascal.principalCase(G), /^case: expected/],
    [N, () => cascal.principalCase(G, 'A', NaN), /^n: expected a whole number/],
    [N, () => cascal.principalCase(G, 'A', Infinity), /^n: expected a whole number/],
    [H, () => cascal.principalCase(G, 'A', HUGE), /^n: expected a number of samples between 4 and 1000000/],
  ] },
  simulateAlignmentData: { cases: [
    [T, () => cascal.simulateAlignmentData(G, 'grid'), /^spec/],
    [M, () => cascal.simulateAlignmentData(G, {}), /^spec\.phi: expected exactly one of phi, grid, random/],
    [E, () => cascal.simulateAlignmentData(G, { phi: [] }), /^spec\.phi: expected a non-empty list of \[φz, φx\] pairs/],
    [N, () => cascal.simulateAlignmentData(G, { phi: [[NaN, 0]] }), /^spec\.phi\[0\]/],
    [L, () => cascal.simulateAlignmentData(G, { phi: [[0]] }), /^spec\.phi\[0\]/],
    [H, () => cascal.simulateAlignmentData(G, { random: HUGE }), /^spec\.random: expected a whole number between 1 and 1000000/],
  ] },
  simulateOpsClosedLoop: { cases: [
    [T, () => cascal.simulateOpsClosedLoop(G, 'loop'), /^spec/],
    [M, () => cascal.simulateOpsClosedLoop(G, {}), /^spec\.trajectory/],
    [E, () => cascal.simulateOpsClosedLoop(G, { trajectory: { theta: [] } }), /^spec\.trajectory/],
    [N, () => cascal.simulateOpsClosedLoop(G, { ...LOOP, gain: NaN }), /^spec\.gain/],
    [L, () => cascal.simulateOpsClosedLoop(G, { trajectory: { theta: [[0, 0], [0]] } }), /^spec\.trajectory\.theta\[1\]/],
    [H, () => cascal.simulateOpsClosedLoop(G, { trajectory: { from: [0, 0], to: [0.1, 0.1], steps: HUGE } }), /^spec\.trajectory\.steps/],
  ] },
  fitOpsInverse: { cases: [
    [T, () => cascal.fitOpsInverse('data', { method: 'ols' }), /^data/],
    [T, () => cascal.fitOpsInverse(ALIGN, { method: 'svm' }), /^options\.method/],
    [T, () => cascal.fitOpsInverse(ALIGN, { method: 'gp', target: 'inverseOverCos' }), /^options\.target: expected "inverse" or "gain" for the GP/],
    [M, () => cascal.fitOpsInverse({}, { method: 'ols' }), /^data\.phiZ: expected an array of numbers/],
    [E, () => cascal.fitOpsInverse({ ...ALIGN, phiZ: [], phiX: [], xOps: [], yOps: [], dthetaZ: [], dthetaX: [] }, { method: 'ols' }), /^data/],
    [N, () => cascal.fitOpsInverse({ ...ALIGN, xOps: Float64Array.from(ALIGN.xOps, (v, i) => (i === 2 ? NaN : v)) }, { method: 'ols' }), /^data\.xOps\[2\]/],
    [L, () => cascal.fitOpsInverse({ ...ALIGN, xOps: ALIGN.xOps.slice(1) }, { method: 'ols' }), /^data\.xOps: expected 192 values like data\.phiZ, found 191 values/],
    [H, () => cascal.fitOpsInverse(ALIGN, { method: 'ols', order: [HUGE, HUGE] }), /^options\.order/],
  ] },
  'OpsInverse#accuracy': { make: inverse, cases: [
    [T, (m) => m.accuracy(ALIGN, 'x'), /^threshold: expected a \|cos φx\| threshold in \[0, 1\]/],
    [M, (m) => m.accuracy(), /^heldout|^data/],
    [N, (m) => m.accuracy(ALIGN, NaN), /^threshold/],
    [L, (m) => m.accuracy({ ...ALIGN, dthetaX: ALIGN.dthetaX.slice(2) }), /^heldout\.dthetaX: expected 192 values like heldout\.phiZ, found 190 values/],
  ] },
  'OpsInverse#matrix': { make: inverse, cases: [
    [T, (m) => m.matrix('x'), /^phi: expected a list of numbers/],
    [M, (m) => m.matrix(), /^phi/],
    [N, (m) => m.matrix([NaN, 0]), /^phi\[0\]: expected a finite number/],
    [L, (m) => m.matrix([0]), /^phi/],
  ] },
  'OpsInverse#predict': { make: inverse, cases: [
    [T, (m) => m.predict('x'), /^data/],
    [M, (m) => m.predict({ phiZ: ALIGN.phiZ }), /^data\.phiX/],
    [N, (m) => m.predict({ ...ALIGN, phiX: Float64Array.from(ALIGN.phiX, (v, i) => (i ? v : Infinity)) }), /^data\.phiX\[0\]/],
    [L, (m) => m.predict({ ...ALIGN, yOps: ALIGN.yOps.slice(5) }), /^data\.yOps: expected 192 values like data\.phiZ, found 187 values/],
  ] },
  'OpsInverse#simulateClosedLoop': { make: inverse, cases: [
    [T, (m) => m.simulateClosedLoop(G, 5), /^spec/],
    [M, (m) => m.simulateClosedLoop(G, {}), /^spec\.trajectory/],
    [N, (m) => m.simulateClosedLoop(G, { ...LOOP, phi0: [NaN, 0] }), /^spec\.phi0/],
    [H, (m) => m.simulateClosedLoop(G, { trajectory: { from: [0, 0], to: [0.1, 0.1], steps: HUGE } }), /^spec\.trajectory\.steps/],
  ] },
  'OpsInverse#describe': { make: inverse, cases: [] },
  'OpsInverse#fitTimeMs': { make: inverse, cases: [] },
  'OpsInverse#free': { make: inverse, cases: [] },
  hallAngle: { cases: [
    [T, () => cascal.hallAngle('a', [1], 4), /^d1/],
    [M, () => cascal.hallAngle([1], [1]), /^teeth/],
    [E, () => cascal.hallAngle([], [], 4), /^d1/],
    [N, () => cascal.hallAngle([NaN], [1], 4), /^d1\[0\]: expected a finite number/],
    [L, () => cascal.hallAngle([1, 2], [1], 4), /^d2: expected 2 samples like d1/],
    [H, () => cascal.hallAngle([1], [1], HUGE), /^teeth/],
  ] },
  hallEllipse: { cases: [
    [T, () => cascal.hallEllipse('x', 'y'), /^d1: expected a list of numbers/],
    [M, () => cascal.hallEllipse([1, 2, 3]), /^d2/],
    [E, () => cascal.hallEllipse([], []), /^d1: expected at least one sample/],
    [N, () => cascal.hallEllipse([1, 2, 3], [1, Infinity, 3]), /^d2\[1\]/],
    [L, () => cascal.hallEllipse([1, 2, 3], [1, 2]), /^d2/],
  ] },
  hallToothStats: { cases: [
    [T, () => cascal.hallToothStats('x', [1], 4), /^hall: expected/],
    [M, () => cascal.hallToothStats([0, 1], [0, 1]), /^teeth/],
    [E, () => cascal.hallToothStats([], [], 4), /^hall: expected/],
    [N, () => cascal.hallToothStats([0, NaN], [0, 1], 4), /\[1\]: expected a finite number/],
    [L, () => cascal.hallToothStats([0, 1], [0], 4), /^reference/],
    [H, () => cascal.hallToothStats([0, 1], [0, 1], 4, { bins: HUGE }), /^bins: expected a number of phase bins between 1 and 100000/],
  ] },
};

// Instance methods also fail cleanly on an instance already freed (a JS Error, not a trap).
const FREED = /null pointer passed to rust|freed|destroyed/;
const argsOf = (name) => {
  const [cls, method] = name.split('#');
  return { cls, method };
};

const failures = [];
const known = [];
const accepted = [];
function expectError(label, call, re, mark = {}) {
  if (mark.accepted) {
    // A documented valid call (not an error): it must answer, and as stated.
    try {
      const v = call();
      if (!mark.check(v)) failures.push(`${label}: accepted as ${mark.accepted}, but returned ${JSON.stringify(v)?.slice(0, 120)}`);
      else accepted.push(`${label.split(' ')[0]}: ${mark.accepted}`);
    } catch (e) { failures.push(`${label}: documented as accepted (${mark.accepted}) but threw ${e.message}`); }
    return;
  }
  if (mark.known) {
    // A known defect outside crate/wasm, reported: it must not trap; whether it is still
    // there is printed (drop the mark once it is fixed).
    let still = true;
    try { call(); } catch (e) {
      if (e instanceof WebAssembly.RuntimeError) { failures.push(`${label}: wasm trap (${e.message})`); return; }
      still = !(e instanceof Error && re.test(e.message));
    }
    known.push(`${still ? 'still present' : 'FIXED, drop the mark'}: ${label.split(' ')[0]}: ${mark.known}`);
    return;
  }
  let out;
  try {
    out = call();
  } catch (e) {
    if (e instanceof WebAssembly.RuntimeError) failures.push(`${label}: wasm trap (${e.message})`);
    else if (!(e instanceof Error)) failures.push(`${label}: threw a non-Error ${typeof e}: ${String(e)}`);
    else if (!re.test(e.message)) failures.push(`${label}: message ${JSON.stringify(e.message.slice(0, 200))} does not match ${re}`);
    return;
  }
  failures.push(`${label}: returned ${JSON.stringify(out)?.slice(0, 120) ?? String(out)} instead of throwing`);
}

test('every export, static and instance method of pkg/cascal.js is in the sweep table (and nothing else is)', () => {
  const found = callables();
  const missing = found.filter((n) => !(n in SWEEP));
  const stale = Object.keys(SWEEP).filter((n) => !found.includes(n));
  assert.deepEqual(missing, [], `exports without boundary cases: add them to SWEEP in ${import.meta.url}`);
  assert.deepEqual(stale, [], 'sweep entries for exports that no longer exist');
  // Every entry that takes arguments sweeps at least three of the seven kinds; instance
  // members are all swept on a freed instance as well (below).
  for (const [name, e] of Object.entries(SWEEP)) {
    if (e.noArgs || name.includes('#')) continue;
    const kinds = new Set(e.cases.map((c) => c[0]));
    assert.ok(kinds.size >= 3, `${name}: only ${[...kinds].join(', ')} swept`);
  }
  console.log(`# boundary sweep covers ${found.length} callables: ${found.filter((n) => !n.includes('.') && !n.includes('#')).length} functions, ${found.filter((n) => n.includes('.')).length} static methods, ${found.filter((n) => n.includes('#')).length} instance members`);
});

test('bad input to every export throws a JS Error naming the field; the same instance then fits the same LML', () => {
  const before = gp().logMarginalLikelihood();
  const optimised = fitGp({ ...GOOD, optimize: { restarts: 1, seed: 2 } }).logMarginalLikelihood();
  let count = 0;
  const byKind = {};
  for (const [name, entry] of Object.entries(SWEEP)) {
    if (entry.noArgs) {
      // Takes no arguments: junk arguments are ignored and it still answers.
      const fn = cascal[name];
      assert.notEqual(fn(1, 'x', {}, NaN), undefined, name);
      continue;
    }
    const instance = entry.make ? entry.make() : null;
    for (const [kind, call, re, mark] of entry.cases) {
      expectError(`${name} [${kind}] ${String(call).replace(/\s+/g, ' ').slice(0, 110)}`, () => call(instance), re, mark);
      byKind[kind] = (byKind[kind] || 0) + 1;
      count++;
    }
    if (entry.make) {
      // The member on a freed instance (getters read through the same pointer).
      const { method } = argsOf(name);
      const dead = entry.make();
      dead.free();
      const desc = Object.getOwnPropertyDescriptor(Object.getPrototypeOf(dead), method);
      expectError(`${name} [freed]`, () => (desc.get ? desc.get.call(dead) : dead[method]([0])), FREED);
      byKind.freed = (byKind.freed || 0) + 1;
      count++;
      instance.free();
    }
  }
  console.log(`# ${count} bad calls swept: ${Object.entries(byKind).map(([k, v]) => `${k} ${v}`).join(', ')}; ${failures.length} did not throw a matching Error`);
  for (const a of accepted) console.log(`# accepted (valid, not an error): ${a}`);
  for (const k of known) console.log(`# known defect, ${k}`);
  assert.deepEqual(failures, []);
  // The same wasm instance, after every rejection above: bit-identical fits.
  assert.equal(gp().logMarginalLikelihood(), before);
  assert.equal(fitGp({ ...GOOD, optimize: { restarts: 1, seed: 2 } }).logMarginalLikelihood(), optimised);
  const m = gp();
  const p = m.predict([0.25, 0.75]);
  assert.ok(p.mean.every(Number.isFinite) && p.variance.every((v) => v >= 0));
});
