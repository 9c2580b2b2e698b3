// fitGp's `threads` (the Node entry runs the optimiser's starts on worker threads): the
// threaded fit is the serial fit — same best θ, LML and report of every start — for a fixed
// restart count and for "auto" restarts on a likelihood with competing optima, at several
// thread counts; bad input throws the same typed error; without the Node entry (cascal.js,
// as in a browser) `threads` falls back to one thread with the same model.
// Run: node --test tests/node/
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import * as entry from '../../pkg/cascal.node.js';
import * as web from '../../pkg/cascal.js';
import { defaultThreads, pointRows, PARALLEL_MIN_ROWS } from '../../pkg/cascal.starts.js';

web.initSync({ module: readFileSync(new URL('../../pkg/cascal_bg.wasm', import.meta.url)) });

// a slow drift plus a fast ripple under se + se: restarts end in two optima 0.08 nats apart
// (a slow and a fast term in either role, or one fast term), so "auto" needs several starts
// to agree
const n = 80;
const x = Array.from({ length: n }, (_, i) => i / (n - 1));
const y = x.map((t, i) => Math.sin(2 * Math.PI * 0.7 * t) + 0.3 * Math.sin(2 * Math.PI * 9 * t) + 0.01 * Math.sin(1234.567 * i));
const kernel = { type: 'sum', terms: [{ type: 'se', variance: 1, lengthscale: 0.3 }, { type: 'se', variance: 0.1, lengthscale: 0.03 }] };
const base = { x, y, kernel, noise: { type: 'gaussian', variance: 1e-2 } };

function same(a, b, what) {
  assert.equal(a.logMarginalLikelihood(), b.logMarginalLikelihood(), what);
  assert.deepEqual(a.kernel(), b.kernel(), what);
  assert.deepEqual(a.noise(), b.noise(), what);
  assert.deepEqual(a.report().optimizer, b.report().optimizer, what);
  assert.deepEqual(a.report().warnings, b.report().warnings, what);
}

test('a fit on 2 and 3 threads equals the one-thread fit (fixed restarts and "auto")', () => {
  for (const optimize of [{ restarts: 4, seed: 3 }, { restarts: 'auto', agree: 2, maxRestarts: 8, seed: 5 }, { restarts: 0 }]) {
    const serial = entry.fitGp({ ...base, optimize, threads: 1 });
    const starts = serial.report().optimizer.starts.length;
    for (const threads of [2, 3]) {
      same(entry.fitGp({ ...base, optimize, threads }), serial, `${JSON.stringify(optimize)} on ${threads} threads`);
    }
    if (optimize.restarts === 'auto') assert.ok(starts >= 2 && starts <= 9, `${starts} starts`);
  }
});

test('the threaded fit throws the one-thread fit\'s typed errors', () => {
  const bad = { ...base, y: y.map((v, i) => (i === 3 ? NaN : v)), optimize: { restarts: 2 } };
  assert.throws(() => entry.fitGp({ ...bad, threads: 2 }), (e) => e instanceof Error && e.kind === 'invalidField' && /^y\[3\]: expected a finite number/.test(e.message));
  assert.throws(() => entry.fitGp({ ...base, threads: 1.5 }), /^Error: threads: expected a whole number from 1 to 256/);
});

test('without the Node entry, threads falls back to one thread with the same model', () => {
  const optimize = { restarts: 3, seed: 2 };
  same(web.fitGp({ ...base, optimize, threads: 4 }), entry.fitGp({ ...base, optimize, threads: 1 }), 'cascal.js');
  // the building block agrees with the merge: every start run, then merged, is fitGp
  const a = web.fitGpStarts({ ...base, optimize }, { run: [3, 1] });
  const b = web.fitGpStarts({ ...base, optimize }, { run: [0, 2] });
  assert.equal(a.planned, 4);
  assert.equal(a.used, null);
  const done = JSON.parse(JSON.stringify([b.reports[0], a.reports[1], b.reports[1], a.reports[0]]));
  const merged = web.fitGpStarts({ ...base, optimize }, { run: [0], done });
  assert.equal(merged.used, 4);
  assert.deepEqual(merged.reports, []);
  same(merged.model, web.fitGp({ ...base, optimize }), 'fitGpStarts merge');
});

test('by default a fit of ≥ 200 rows runs threaded, with the one-thread model', () => {
  const m = 240;
  const xs = Array.from({ length: m }, (_, i) => i / (m - 1));
  const ys = xs.map((t, i) => Math.sin(2 * Math.PI * 3 * t) + 0.05 * Math.sin(1234.567 * i));
  const req = { x: xs, y: ys, kernel: { type: 'se', lengthscale: 0.1 }, noise: { type: 'gaussian', variance: 1e-2 }, optimize: { restarts: 2, seed: 0 } };
  same(entry.fitGp(req), entry.fitGp({ ...req, threads: 1 }), 'default threads');
});

test('the default thread count counts rows in every form of Points, 2-D {data, dims} included', () => {
  const m = 300;
  const col = Array.from({ length: m }, (_, i) => i / m);
  const rowsOf2 = col.map((v) => [v, 1 - v]);
  const flat = new Float64Array(rowsOf2.flat());
  for (const [points, want] of [[col, m], [Float64Array.from(col), m], [rowsOf2, m], [{ data: flat, dims: 2 }, m],
    [{ data: Array.from(flat), dims: 2 }, m], [{ data: flat, dims: 3 }, 200], [{ data: flat }, 0], [{ data: flat, dims: 0 }, 0], [null, 0], [7, 0]]) {
    assert.equal(pointRows(points), want, JSON.stringify(points)?.slice(0, 60));
  }
  // a 2-D fit of 300 rows is over the threshold, so it runs threaded by default
  assert.ok(pointRows({ data: flat, dims: 2 }) >= PARALLEL_MIN_ROWS);
  assert.equal(defaultThreads(4, pointRows({ data: flat, dims: 2 })), 4);
  const y = Array.from({ length: m }, (_, i) => Math.sin(6 * col[i]) + 0.3 * Math.cos(4 * (1 - col[i])) + 0.01 * Math.sin(999 * i));
  const req = { x: { data: flat, dims: 2 }, y, kernel: { type: 'se', lengthscale: [0.3, 0.3] }, noise: { type: 'gaussian', variance: 1e-3 }, optimize: { restarts: 2, seed: 0 } };
  same(entry.fitGp(req), entry.fitGp({ ...req, threads: 1 }), '2-D fit, default threads');
});

// a two-stage cascade in mode full: stage 0 bench → reference, stage 1 sensor → bench
const n0 = 40, n1 = 150;
const p0 = Array.from({ length: n0 }, (_, i) => i / (n0 - 1));
const b0 = p0.map((p, i) => p + 0.01 * Math.sin(3 * p) + 1e-4 * Math.sin(999 * i));
const p1 = Array.from({ length: n1 }, (_, i) => i / (n1 - 1));
const b1 = p1.map((p, i) => p + 0.01 * Math.sin(3 * p) + 1e-4 * Math.sin(777 * i));
const s1 = p1.map((p, i) => p + 0.02 * Math.sin(11 * p) + 2e-4 * Math.sin(555 * i));
const cascadeRequest = (optimize) => ({ optimize, stages: [
  { input: b0, target: p0, kernel: { type: 'se', variance: 1e-4, lengthscale: 0.3 } },
  { input: s1, reference: b1, kernel: { type: 'se', variance: 1e-4, lengthscale: 0.1 } }] });
const sameCascade = (a, b, what) => {
  assert.equal(a.nStages, b.nStages);
  for (let k = 0; k < a.nStages; k++) same(a.stage(k), b.stage(k), `${what}, stage ${k}`);
};

test('fitCascade on 2 and 3 threads equals the one-thread cascade, and reports progress stage by stage', () => {
  for (const optimize of [{ restarts: 3, seed: 1 }, { restarts: 'auto', agree: 2, maxRestarts: 6, seed: 3 }]) {
    const serialEvents = [];
    const serial = entry.fitCascade({ ...cascadeRequest(optimize), threads: 1, onProgress: (e) => serialEvents.push(e) });
    for (const threads of [2, 3]) {
      const events = [];
      const par = entry.fitCascade({ ...cascadeRequest(optimize), threads, onProgress: (e) => events.push(e) });
      sameCascade(par, serial, `${JSON.stringify(optimize)} on ${threads} threads`);
      // stages in order, each stage's count rising by one per evaluation on any thread
      for (let i = 1; i < events.length; i++) {
        assert.ok(events[i].stage >= events[i - 1].stage);
        if (events[i].stage === events[i - 1].stage) assert.equal(events[i].evaluation, events[i - 1].evaluation + 1);
      }
      for (const k of [0, 1]) {
        const evaluations = serial.stage(k).report().optimizer.starts.reduce((s, x) => s + x.evaluations, 0);
        const last = events.filter((e) => e.stage === k).at(-1).evaluation;
        // "auto" may run up to threads − 1 starts past the reported prefix (see cascal.threads.js)
        const extra = optimize.restarts === 'auto' ? Infinity : threads;
        assert.ok(last >= evaluations && last <= evaluations + extra, `stage ${k}: ${last} events for ${evaluations} evaluations`);
      }
    }
  }
  const bad = cascadeRequest({ restarts: 2 });
  bad.stages[1].reference = b1.map((v, i) => (i === 7 ? NaN : v));
  assert.throws(() => entry.fitCascade({ ...bad, threads: 2 }), (e) => e.kind === 'invalidField' && /^stages\[1\]\.reference\[7\]/.test(e.message));
  assert.throws(() => entry.fitCascade({ ...cascadeRequest({ restarts: 2 }), threads: 0 }), /^Error: threads: expected a whole number from 1 to 256/);
});

test('fitCascadeStarts: stage by stage, the batches merge into fitCascade', () => {
  const req = cascadeRequest({ restarts: 2, seed: 4 });
  const probe = web.fitCascadeStarts(req, []);
  assert.deepEqual([probe.optimization, probe.planned, probe.used, probe.reports.length, probe.cascade], [0, 3, null, 0, undefined]);
  const run = (batches) => JSON.parse(JSON.stringify(web.fitCascadeStarts(req, batches).reports));
  const done0 = [...run([{ run: [0, 1] }]), ...run([{ run: [2] }])];
  const next = web.fitCascadeStarts(req, [{ run: [], done: done0 }]);
  assert.deepEqual([next.optimization, next.planned, next.cascade], [1, 3, undefined]);
  const done1 = run([{ run: [], done: done0 }, { run: [2, 0, 1] }]);
  const merged = web.fitCascadeStarts(req, [{ run: [], done: done0 }, { run: [], done: [done1[1], done1[2], done1[0]] }]);
  assert.equal(merged.optimization, 1);
  sameCascade(merged.cascade, web.fitCascade(req), 'fitCascadeStarts merge');
  assert.throws(() => web.fitCascadeStarts(req, [{ run: [-1] }]), /^Error: batches\[0\]\.run\[0\]: expected a non-negative whole number/);
  assert.throws(() => web.fitCascadeStarts(req, {}), /^Error: batches: expected an array of batches/);
});

test('an onProgress that throws stops being called, its exception comes back at the end, and the threads stay usable', () => {
  const req = { ...cascadeRequest({ restarts: 3, seed: 1 }), threads: 2 };
  let calls = 0;
  assert.throws(() => entry.fitCascade({ ...req, onProgress: () => { calls++; throw new Error('stop here'); } }), /^Error: stop here$/);
  assert.equal(calls, 1);
  // the next threaded fit reads only its own replies: the same cascade as on one thread
  sameCascade(entry.fitCascade(req), entry.fitCascade({ ...req, threads: 1 }), 'after a thrown onProgress');
});
