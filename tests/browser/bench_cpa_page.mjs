// The CPA demo at the thesis's scale (N1 = 6400, default optimizer) in the single file, from
// file:// in headless Chromium: time until both axes are fitted and shown, and the main
// thread's longest task meanwhile (a fit must not freeze the page). Not part of the
// suite (about half a minute here); run:  node tests/browser/bench_cpa_page.mjs [n1=6400] [page.html]
// (page.html: another build of the single file, e.g. a copy of an older pkg/cascal.html, to
// compare builds one run after the other on this noisy machine; default pkg/cascal.html).
import { pathToFileURL } from 'node:url';
import { resolve, basename } from 'node:path';
import { launch, openPage, singleFileUrl, waitReady, artifacts } from './helpers.mjs';

const n1 = Number(process.argv[2] || 6400);
const html = process.argv[3];
const pageUrl = (hash) => (html ? pathToFileURL(resolve(html)).href + hash : singleFileUrl(hash));
const browser = await launch();
const { page, errors } = await openPage(browser, { height: 1100 });
const t0 = Date.now();
await page.goto(pageUrl(`#demo=cpa&n1=${n1}`));
await page.locator('#status-cancel:not([hidden])').waitFor();
const start = await page.evaluate(() => performance.now());
// a timer that should fire every 50 ms: its worst lateness is how long the page froze
await page.evaluate(() => { window.__lag = 0; let last = performance.now(); window.__tick = setInterval(() => { const now = performance.now(); window.__lag = Math.max(window.__lag, now - last - 50); last = now; }, 50); });
await waitReady(page, 'done', 900000);
await page.locator('[data-k="x-uncalibrated-held"]').waitFor();
const r = await page.evaluate((s) => ({
  jobSeconds: (performance.now() - s) / 1000,
  longestTaskMs: Math.max(0, ...window.__longTasks.filter((t) => t.start >= s).map((t) => t.duration)),
  longTasks: window.__longTasks.filter((t) => t.start >= s).map((t) => [Math.round(t.start - s), Math.round(t.duration)]),
  worstTimerLagMs: window.__lag,
  fit: Object.fromEntries([...document.querySelectorAll('[data-k][data-raw]')].filter((e) => /cascade-(seconds|held)$/.test(e.dataset.k)).map((e) => [e.dataset.k, Number(e.dataset.raw)])),
}), start);
await page.screenshot({ path: `${artifacts}cpa-demo-${n1}${html ? `-${basename(html, '.html')}` : ''}.png`, fullPage: false });
console.log(JSON.stringify({ n1, ...(html ? { html } : {}), wallSecondsFromNavigation: (Date.now() - t0) / 1000, ...r, pageErrors: errors }));
await browser.close();
