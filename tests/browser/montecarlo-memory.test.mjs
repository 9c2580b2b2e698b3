// Memory stays flat over a Monte Carlo run in the page: Case 2.1, 2 workers, from
// the single file; the page's JS heap after the run is at most its heap before plus the J
// arrays it keeps (runs × methods × 8 bytes) plus 8 MB, and each worker's wasm memory at the
// end of its shard is within 4 MB of its size after the first run (wasm memory never
// shrinks, so a per-run leak would grow it steadily). 300 runs here, in the soak tier
// (bash .ci/test --full); the
// 12 000-run study is `node tests/browser/bench_mc_memory.mjs` (about half an hour).
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { launch, soakOnly } from './helpers.mjs';
import { mcMemory, report } from './mc-memory.mjs';

let browser;
before(async () => { if (!soakOnly) browser = await launch(); });
after(async () => { await browser?.close(); });

test('Monte Carlo (Case 2.1, 300 runs, 2 workers): page heap and worker memory stay flat', { skip: soakOnly, timeout: 600000 }, async () => {
  const r = await mcMemory({ runs: 300, workers: 2, browser });
  for (const line of report(r).split('\n')) console.log(`# ${line}`);
  assert.equal(r.runs, 300);
  assert.equal(r.values, 300 * r.methods.length);
  assert.ok(r.after.used - r.before.used <= r.jBytes + 8 * 1048576, `page heap grew ${r.after.used - r.before.used} bytes`);
  assert.equal(r.workerMemory.length, 2);
  for (const [k, m] of r.workerMemory.entries()) {
    assert.ok(m.samples >= 100, `worker ${k}: ${m.samples} memory samples`);
    assert.ok(m.last - m.first <= 4 * 1048576, `worker ${k}: wasm memory ${m.first} → ${m.last} bytes`);
  }
  assert.match(r.summary, /engine memory per worker/);
  assert.deepEqual(r.errors, []);
});
