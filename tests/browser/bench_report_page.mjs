// The calibration report of the 2-DOF CPA demo at the thesis's scale (N1 = 6400) from the
// page (Export view, Report…) in the single file from file:// in headless Chromium: seconds
// per report (the worker's calibrationReport plus the round trip, as the page shows them),
// min–max over repeated clicks, and the file's size. The first click comes at once on
// opening the view, so it also waits for the view's reopening of both cascades in the page's
// worker (they were fitted in the axis workers); it is reported apart as `cold`. Not part of
// the suite; run:
//   node tests/browser/bench_report_page.mjs [n1=6400] [runs=5]
import { launch, openPage, singleFileUrl, waitReady } from './helpers.mjs';

const n1 = Number(process.argv[2] || 6400);
const runs = Number(process.argv[3] || 5);
const browser = await launch();
const { page, errors } = await openPage(browser, { height: 1100 });
await page.goto(singleFileUrl(`#demo=cpa&n1=${n1}`));
await waitReady(page, 'done', 900000);
await page.locator('[data-k="x-cascade-held"]').waitFor();
await page.click('#nav a[data-view=export]');
const seconds = [];
let bytes = 0, cold = null;
for (let k = 0; k <= runs; k++) {
  await page.evaluate(() => { const r = document.querySelector('#rp-result'); r.className = 'small'; r.dataset.seconds = ''; });
  const [dl] = await Promise.all([page.waitForEvent('download', { timeout: 120000 }), page.click('#rp-go')]);
  await dl.path();
  await page.locator('#rp-result.ok').waitFor();
  const t = Number(await page.$eval('#rp-result', (e) => e.dataset.seconds));
  if (k === 0) cold = t; else seconds.push(t);
  bytes = Number(await page.$eval('#rp-result', (e) => e.dataset.bytes));
}
console.log(JSON.stringify({ n1, runs, cold, seconds, min: Math.min(...seconds), max: Math.max(...seconds), bytes, pageErrors: errors }));
await browser.close();
