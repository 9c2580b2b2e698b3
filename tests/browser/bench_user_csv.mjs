// A new user's 2-DOF calibration in the single file (pkg/cascal.html from file://, headless
// Chromium): from uploading the two CSVs (make_user_csvs.mjs: 25 and 6400 rows) to both
// axes calibrated with their 99 % bands drawn (Fit view: Fit cascade and baselines), with the
// longest main-thread task meanwhile (PerformanceObserver longtask). Floors: wall ≤ 10 s,
// longest task ≤ 100 ms. Not part of the suite; run by hand:
//   node tests/browser/bench_user_csv.mjs [runs=3] [view=fit|cpa]
import { launch, openPage, singleFileUrl, waitReady, artifacts } from './helpers.mjs';
import { makeUserCsvs } from './make_user_csvs.mjs';

const runs = Number(process.argv[2] || 3);
const view = process.argv[3] || 'fit';
const csvs = makeUserCsvs();
const browser = await launch();
const results = [];
for (let run = 0; run < runs; run++) {
  const { page, context, errors } = await openPage(browser, { height: 1000 });
  await page.goto(singleFileUrl('#view=data'));
  await waitReady(page, 'done');
  const start = await page.evaluate(() => performance.now());
  const t0 = Date.now();
  await page.setInputFiles('#csv-input', [csvs.bench, csvs.device]);
  await page.waitForFunction(() => document.querySelectorAll('#datasets [data-stage]').length === 2 && window.cascalApp.state.stages[1]?.chained);
  let drawn;
  if (view === 'cpa') {
    await page.click('#nav a[data-view=cpa]');
    await page.click('#cpa-run');
    drawn = () => document.querySelectorAll('#cpa-results .calib-plot canvas').length >= 4;
  } else {
    await page.click('#nav a[data-view=fit]');
    await page.click('#fit-cascade');
    drawn = () => document.querySelectorAll('.calib-plot[data-axis] canvas').length >= 4 && [...document.querySelectorAll('.calib-plot[data-axis]')].every((e) => Number(e.dataset.bandMin) > 0);
  }
  await page.waitForFunction(drawn, null, { timeout: 600000, polling: 20 });
  const wall = (Date.now() - t0) / 1000;
  const r = await page.evaluate((s) => {
    const tasks = window.__longTasks.filter((t) => t.start >= s);
    return {
      pageSeconds: (performance.now() - s) / 1000,
      longestTaskMs: Math.max(0, ...tasks.map((t) => t.duration)),
      longTasks: tasks.map((t) => [Math.round(t.start - s), Math.round(t.duration)]),
      engines: (window.cascalApp.state.cascade?.axes || []).map((a) => `${a.name}: ${a.methods.map((m) => `${m.propagation} ${m.seconds.toFixed(2)} s [${(m.stages || []).map((x) => x.engine).join(', ')}]`).join('; ')}`),
      status: document.getElementById('status-text').textContent,
    };
  }, start);
  if (run === 0) await page.screenshot({ path: `${artifacts}bench-user-csv-${view}.png` });
  results.push({ run, wallSeconds: wall, ...r, pageErrors: errors });
  console.log(JSON.stringify(results[results.length - 1]));
  await context.close();
}
const range = (k) => `${Math.min(...results.map((r) => r[k])).toFixed(k === 'longestTaskMs' ? 0 : 2)}–${Math.max(...results.map((r) => r[k])).toFixed(k === 'longestTaskMs' ? 0 : 2)}`;
// The longtask API reports tasks of 50 ms and more: 0 means none reached 50 ms.
const longest = Math.max(...results.map((r) => r.longestTaskMs));
console.log(`user CSVs → both axes with bands (${view} view), ${runs} runs: wall ${range('wallSeconds')} s (floor ≤ 10 s), longest main-thread task ${longest ? `${range('longestTaskMs')} ms` : 'below 50 ms in every run (no longtask entry)'} (floor ≤ 100 ms)`);
await browser.close();
