// Memory over a long Monte Carlo run in the page (a 12 000-run Monte Carlo in the page must keep
// memory flat): Case 2.1 on 2 workers from the single file, with
// - the page's JS heap before and after (CDP Performance.getMetrics JSHeapUsedSize, each
//   after a forced garbage collection: HeapProfiler.collectGarbage),
// - each worker's engine memory (the size of its WebAssembly.Memory, reported by the worker
//   with every run's progress): after its first run and at the end. Wasm memory never
//   shrinks, so a per-run leak would show as steady growth here. (The workers' own JS heaps
//   are not reachable from playwright's page CDP session; the workers are terminated when
//   the run ends, which releases everything they held.)
// Used by tests/browser/montecarlo-memory.test.mjs (a short run) and, for the 12 000-run
// study, by `node tests/browser/bench_mc_memory.mjs [runs]`.
import { launch, openPage, singleFileUrl, waitReady, artifacts } from './helpers.mjs';

const heap = async (cdp) => {
  await cdp.send('HeapProfiler.collectGarbage');
  const { metrics } = await cdp.send('Performance.getMetrics');
  const get = (n) => metrics.find((m) => m.name === n)?.value;
  return { used: get('JSHeapUsedSize'), total: get('JSHeapTotalSize') };
};

export async function mcMemory({ runs, workers = 2, seed = 1, browser: given, log = () => {} } = {}) {
  const browser = given || await launch();
  try {
    const { context, page, errors } = await openPage(browser);
    await page.goto(singleFileUrl('#view=montecarlo'));
    await waitReady(page);
    const cdp = await context.newCDPSession(page);
    await cdp.send('Performance.enable');
    await cdp.send('HeapProfiler.enable');
    const before = await heap(cdp);
    await page.locator('#mc-case').selectOption('2.1');
    await page.locator('#mc-runs').fill(String(runs));
    await page.locator('#mc-workers').fill(String(workers));
    await page.locator('#mc-seed').fill(String(seed));
    const t0 = Date.now();
    await page.click('#mc-go');
    // Progress every ~10 % (the status bar's progress element).
    let next = 0.1;
    for (;;) {
      const done = await page.evaluate(() => !!document.querySelector('#mc-summary table'));
      if (done) break;
      const p = await page.evaluate(() => { const e = document.getElementById('status-progress'); return e && e.max ? e.value / e.max : 0; });
      if (p >= next) { const h = await heap(cdp); log(`${(100 * p).toFixed(0)} % after ${((Date.now() - t0) / 1000).toFixed(0)} s: page heap ${(h.used / 1048576).toFixed(1)} MB`); next = Math.floor(p * 10 + 1) / 10; }
      await page.waitForTimeout(1000);
    }
    const seconds = (Date.now() - t0) / 1000;
    const after = await heap(cdp);
    const res = await page.evaluate(() => {
      const r = window.cascalApp.lastMonteCarlo;
      return { runs: r.runs, methods: Object.keys(r.J), values: Object.values(r.J).reduce((a, v) => a + v.length, 0), failures: Object.values(r.J).reduce((a, v) => a + v.filter((x) => !Number.isFinite(x)).length, 0), workerMemory: r.workerMemory, summary: document.querySelector('#mc-summary p').textContent };
    });
    await page.screenshot({ path: `${artifacts}montecarlo-memory-${runs}.png`, fullPage: true });
    await context.close();
    return { runs, workers, seconds, before, after, jBytes: res.values * 8, ...res, errors };
  } finally {
    if (!given) await browser.close();
  }
}

export function report(r) {
  const MB = (b) => `${(b / 1048576).toFixed(2)} MB`;
  return [
    `Case 2.1, ${r.runs} runs on ${r.workers} workers: ${r.seconds.toFixed(0)} s; ${r.values} J values (${r.methods.join(', ')}; ${r.failures} failed fits) = ${MB(r.jBytes)} as Float64`,
    `page JS heap (after GC): before ${MB(r.before.used)}, after ${MB(r.after.used)} (growth ${MB(r.after.used - r.before.used)})`,
    ...r.workerMemory.map((m, k) => `worker ${k}: wasm memory after its first run ${MB(m.first)}, peak ${MB(m.peak)}, at the end ${MB(m.last)} (${m.samples} samples; grew at run ${m.growth.map(([d, b]) => `${d} → ${MB(b)}`).join(', ') || 'never'})`),
  ].join('\n');
}
