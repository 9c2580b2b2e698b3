// calibrationReport in Node (wasm): its numbers against the engine and node:crypto, the same
// bytes for the same inputs apart from the date line, the same bytes as the native CLI on
// the same files, every section, typed errors that name the field, file and line.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { createHash } from 'node:crypto';
import { existsSync, mkdtempSync, readFileSync, writeFileSync } from 'node:fs';
import { execFileSync } from 'node:child_process';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { calibrationReport, fitGp, fitCpa, simulateCpa } from '../../pkg/cascal.node.js';

const repo = new URL('../../', import.meta.url).pathname;
const csv = readFileSync(join(repo, 'web/demo/bench_vs_reference.csv'), 'utf8');
const column = (name) => {
  const [head, ...rows] = csv.trim().split('\n');
  const k = head.split(',').indexOf(name);
  return rows.map((r) => Number(r.split(',')[k]));
};
const kernel = { type: 'periodic', period: 2 * Math.PI, fixed: ['period'], variance: 1e-6, lengthscale: 1, bounds: { variance: [1e-12, 1e-2], lengthscale: [0.3, 10] } };
const model = fitGp({ x: column('y2'), y: column('y3'), kernel, mean: { type: 'input', dim: 0 } });
const files = [{ name: 'bench_vs_reference.csv', text: csv }];

test('the numbers are the engine\'s and the file hash is node:crypto\'s', () => {
  const { html, report } = calibrationReport({ subjects: [{ name: 'model.json', source: model }], files, date: '2026-12-18' });
  const f = report.files[0];
  assert.equal(f.sha256, createHash('sha256').update(csv).digest('hex'));
  assert.equal(f.rows, 40);
  assert.deepEqual(f.columns.map((c) => c.name), ['y2', 'y3']);
  const st = report.subjects[0].stages[0];
  const p = model.predict(column('y2'));
  const y = column('y3');
  const rms = Math.sqrt(y.reduce((s, v, i) => s + (v - p.mean[i]) ** 2, 0) / y.length);
  assert.ok(Math.abs(st.residualRms - rms) <= 1e-15 + 1e-12 * rms, `${st.residualRms} vs ${rms}`);
  assert.equal(st.engine, model.report().engine.name);
  assert.match(report.subjects[0].sha256, /^[0-9a-f]{64}$/);
  for (const id of ['inputs', 'subject-0', 'subject-0-stage-0', 'subject-0-psd', 'subject-0-correction', 'date']) assert.match(html, new RegExp(`id="${id}"`), id);
  assert.doesNotMatch(html, /<script/);
  assert.ok(!('figures' in st), 'the summary leaves the SVG out');
});

test('the same request gives the same bytes; another date changes only the date line', () => {
  const req = (date) => ({ subjects: [{ name: 'model.json', source: model }], files, date });
  const a = calibrationReport(req('2026-12-18')).html;
  assert.equal(calibrationReport(req('2026-12-18')).html, a);
  const b = calibrationReport(req('2030-01-01')).html.split('\n');
  const diff = a.split('\n').filter((line, i) => line !== b[i]);
  assert.equal(diff.length, 1);
  assert.match(diff[0], /Date: 2026-12-18/);
});

test('the report from Node (wasm) is the CLI\'s (native) on the same files, apart from rounding-level numbers', (t) => {
  const cli = ['target/debug/cascal', 'target/release/cascal'].map((p) => join(repo, p)).find(existsSync);
  if (!cli) { t.skip('no built cascal binary (cargo build) to compare with'); return; }
  const dir = mkdtempSync(join(tmpdir(), 'cascal-report-'));
  const modelText = JSON.stringify(model.toJSON());
  writeFileSync(join(dir, 'model.json'), modelText);
  writeFileSync(join(dir, 'bench_vs_reference.csv'), csv);
  execFileSync(cli, ['report', join(dir, 'model.json'), '--data', join(dir, 'bench_vs_reference.csv'), '--date', 'fixed', '-o', join(dir, 'cli.html')]);
  const { html: node, report } = calibrationReport({ subjects: [{ name: 'model.json', source: modelText }], files, date: 'fixed' });
  assert.equal(report.subjects[0].sha256, createHash('sha256').update(modelText).digest('hex'), 'a file given as text is hashed as given');
  const native = readFileSync(join(dir, 'cli.html'), 'utf8');
  // The only numbers allowed to differ are rounding-level ones (the trig export's deviation
  // from the mean is a few ulps, and libm's last bits differ between the two builds): the
  // text around them is identical and they agree to 1e-3.
  const a = node.split('\n'), b = native.split('\n');
  assert.equal(a.length, b.length);
  const numbers = /\d+(?:\.\d+)?(?:e[−-]?\d+)?/g;
  const value = (s) => Number(s.replace('−', '-'));
  let differing = 0;
  a.forEach((line, i) => {
    if (line === b[i]) return;
    differing++;
    assert.equal(line.replace(numbers, '#'), b[i].replace(numbers, '#'), `line ${i}: only numbers may differ`);
    const [x, y] = [line.match(numbers), b[i].match(numbers)];
    x.forEach((v, k) => assert.ok(Math.abs(value(v) - value(y[k])) <= 1e-3 * Math.abs(value(v)), `line ${i}: ${v} vs ${y[k]}`));
  });
  assert.ok(differing <= 1, `${differing} lines differ`);
});

test('a 2-DOF CPA cascade: both stages, the honest band, validation and an error budget with its verdict', () => {
  const sim = simulateCpa({ seed: 2, teeth: 4, n1: 400 });
  const column = (p, k) => p.data.filter((_, i) => i % p.dims === k);
  const subjects = ['z', 'x'].map((axis, a) => ({ name: `axis ${axis}`, source: fitCpa({
    stage0: { input: sim.stage0.ptb, target: column(sim.stage0.theodolite, a) },
    stage1: { input: sim.stage1.cpa, reference: sim.stage1.ptb },
    axis: a, optimize: { restarts: 0, maxIter: 15, seed: 1 }, cvFolds: 3 }) }));
  const budget = { freq: { from: 0.1, to: 100, points: 50 }, plant: { num: [1], den: [1, 1, 0] }, controller: { num: [10, 1], den: [1] },
    sources: [{ name: 'sensor', at: 'sensor', psd: { white: 1e-12 } }], requirement: { rms: 1e-9 } };
  const { html, report } = calibrationReport({ subjects, budget, validation: [{ label: 'held-out', subject: 'axis z', points: 400, rms: 1e-6, coverage99: 0.985 }] });
  assert.equal(report.subjects.length, 2);
  for (const s of report.subjects) {
    assert.equal(s.stages.length, 2);
    assert.equal(s.stages[1].band, 'honest (latent + σ² + upstream)');
    assert.ok(s.correction && s.correction.bound >= s.correction.measured);
    assert.equal(s.stages[1].crossValidation[0], 3);
  }
  assert.equal(report.budget.requirement.pass, false);
  assert.match(html, /FAIL/);
  for (const id of ['subject-1-stage-1', 'validation', 'budget']) assert.match(html, new RegExp(`id="${id}"`));
  assert.match(report.date, /^\d{4}-\d{2}-\d{2}$/, 'the date defaults to today');
});

test('bad input is a typed error naming the field, file or line; the model stays usable', () => {
  const err = (req) => { try { calibrationReport(req); } catch (e) { return e; } assert.fail('no error'); };
  let e = err({ subjects: [] });
  assert.equal(e.field, 'subjects');
  e = err({ subjects: [{ name: 'm', source: 42 }] });
  assert.equal(e.field, 'subjects[0].source');
  e = err({ subjects: [{ name: 'm', source: model }], files: [{ name: 'run3.csv', text: 'a,b\n1,2\n3,x\n' }] });
  assert.equal(e.kind, 'csv');
  assert.match(e.message, /run3\.csv.*line 3/);
  e = err({ subjects: [{ name: 'm', source: model }], files: [{ name: 'f.csv', text: 'a\n1\n', units: { a: 'furlong' } }] });
  assert.match(e.field, /files\[0\]\.units\.a/);
  e = err({ subjects: [{ name: 'm', source: model }], colour: 'red' });
  assert.equal(e.field, 'colour');
  e = err({ subjects: [{ name: 'm', source: '{"format": "cascal.gp", "version": 9}' }] });
  assert.match(e.field, /subjects\[0\]\.source/);
  assert.equal(model.predict([1]).mean.length, 1);
});
