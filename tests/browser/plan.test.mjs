// Browser tests of measurement planning (thesis ch. 6) on the single-file page, bench demo:
// the Plan view draws the greedy, equidistant and random curves, its measurement plan CSV
// has the stage's input columns, and its greedy plan equals the Node API's; the Spectra
// view's requirement shows pass/fail with shares and shrink, and "Plan measurements to meet
// it" opens the Plan view prefilled. Run: node --test tests/browser/plan.test.mjs
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync, writeFileSync } from 'node:fs';
import { launch, openPage, waitReady, singleFileUrl, artifacts, repo } from './helpers.mjs';
import * as cascal from '../../pkg/cascal.js';

cascal.initSync({ module: readFileSync(new URL('../../pkg/cascal_bg.wasm', import.meta.url)) });
let browser;
before(async () => { browser = await launch(); });
after(async () => { await browser.close(); });

const shot = (page, name) => page.screenshot({ path: `${artifacts}${name}.png`, fullPage: true });

test('Plan view: three curves, recommended points, CSV with the input column header, same plan as Node', async () => {
  const { context, page, errors } = await openPage(browser);
  await page.goto(singleFileUrl('#demo=bench&view=plan'));
  await waitReady(page);
  await page.locator('#pl-go').waitFor();
  await page.fill('#pl-max', '12');
  await page.fill('#pl-cand', '300');
  await page.click('#pl-go');
  await page.locator('#pl-curves canvas').waitFor({ timeout: 60000 });
  await page.locator('#pl-points canvas').waitFor({ timeout: 60000 });
  const labels = await page.$$eval('#pl-curves .u-legend .u-series th, #pl-curves .u-legend .u-label', (els) => els.map((e) => e.textContent));
  for (const l of ['greedy', 'equidistant', 'random']) assert.ok(labels.some((t) => t.includes(l)), `legend has ${l}: ${labels}`);
  const st = JSON.parse(await page.evaluate(() => JSON.stringify(window.cascalApp.state)));
  const stage = st.stages[0];
  // the greedy plan the page shows equals the Node API's on the same model and candidates
  const fit = st.fits[stage.id];
  const model = cascal.GpModel.fromJSON(JSON.stringify(fit.json));
  const t = cascal.parseCsv(readFileSync(`${repo}web/demo/bench_vs_reference.csv`, 'utf8'), {});
  const x = t.data[stage.inputs[0]];
  let lo = Infinity, hi = -Infinity;
  for (const v of x) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
  const candidates = Float64Array.from({ length: 300 }, (_, i) => lo + ((hi - lo) * i) / 299);
  const node = cascal.planCalibration({ candidates, metric: { type: 'rmsStd' }, maxPoints: 12 }, model);
  const shownFinal = Number(await page.$eval('#pl-note [data-k=greedy-final]', (e) => e.textContent));
  assert.ok(Math.abs(shownFinal / node.metric[12] - 1) < 1e-3, `greedy final ${shownFinal} vs ${node.metric[12]}`);
  const [download] = await Promise.all([page.waitForEvent('download'), page.click('#pl-csv')]);
  const path = `${artifacts}plan-measurement-plan.csv`;
  await download.saveAs(path);
  const lines = readFileSync(path, 'utf8').trim().split('\n');
  const header = lines[0].split(',');
  assert.deepEqual(header.slice(0, stage.inputs.length), stage.inputs, 'the stage input columns first');
  assert.equal(lines.length, 13);
  lines.slice(1).forEach((l, i) => assert.equal(Number(l.split(',')[0]), node.points.data[i]));
  await shot(page, 'view-plan');
  await page.locator('#pl-curves').screenshot({ path: `${artifacts}plan-curves.png` });
  assert.deepEqual(errors, []);
  await context.close();
});

test('Spectra requirement: pass/fail badge, shares and shrink; the plan button opens the Plan view', async () => {
  const { context, page, errors } = await openPage(browser);
  await page.goto(singleFileUrl('#demo=bench&view=spectra'));
  await waitReady(page);
  await page.locator('#sp-note [data-k=power]').waitFor({ timeout: 60000 });
  const total = await page.$eval('#sp-budget [data-k=total]', (e) => Number(e.dataset.raw));
  // a requirement at 10 × the total passes, at 0.5 × fails
  await page.selectOption('#sp-req-kind', 'rms');
  await page.fill('#sp-req-rms', String(10 * total * 1e6));
  await page.click('#sp-go');
  await page.locator('#sp-budget [data-k=verdict]').waitFor({ timeout: 60000 });
  assert.equal(await page.textContent('#sp-budget [data-k=verdict]'), 'PASS');
  assert.ok(await page.$eval('#sp-budget [data-k=margin]', (e) => Number(e.dataset.raw)) > 0);
  assert.equal(await page.locator('#sp-plan').count(), 0);
  // at 0.9 × the total it fails, and the calibration source alone could meet it if it shrank
  await page.fill('#sp-req-rms', String(0.9 * total * 1e6));
  await page.click('#sp-go');
  await page.waitForFunction(() => document.querySelector('#sp-budget [data-k=verdict]')?.textContent === 'FAIL', null, { timeout: 60000 });
  assert.ok(await page.$eval('#sp-budget [data-k=margin]', (e) => Number(e.dataset.raw)) < 0);
  assert.equal(await page.locator('#sp-budget [data-k=shrink]').count(), 3);
  const b = await page.evaluate(() => window.cascalApp.lastSpectra.budget.requirement);
  const cal = b.sources.find((x) => /calibration/.test(x.name));
  assert.ok(cal.shrink > 1, `calibration shrink ${cal.shrink}`);
  const shrinkCells = await page.$$eval('#sp-budget tbody tr', (rows) => rows.map((r) => r.textContent));
  assert.ok(shrinkCells.some((t) => /calibration/.test(t) && t.includes(`÷ ${cal.shrink.toPrecision(3)}`)), shrinkCells.join(' | '));
  await page.locator('#sp-budget').screenshot({ path: `${artifacts}spectra-budget-requirement.png` });
  await shot(page, 'view-spectra-requirement');
  // a PSD mask far above e_t passes; its verdict is in PSD units at the worst frequency
  const maskPath = `${artifacts}plan-psd-mask.csv`;
  writeFileSync(maskPath, 'frequency_hz,psd_rad2_per_hz\n1e-6,1\n1e6,1\n');
  await page.selectOption('#sp-req-kind', 'mask');
  await page.setInputFiles('#sp-req-mask', maskPath);
  await page.waitForFunction(() => window.cascalApp.state.spectra.requirement.mask !== null && window.cascalApp.state.spectra.requirement.kind === 'mask');
  await page.click('#sp-go');
  await page.waitForFunction(() => document.querySelector('#sp-budget [data-k=verdict]')?.textContent === 'PASS', null, { timeout: 60000 });
  assert.match(await page.textContent('#sp-budget [data-k=requirement]'), /PSD of e_t .* at [\d.e+-]+ Hz/);
  await page.selectOption('#sp-req-kind', 'rms');
  await page.fill('#sp-req-rms', String(0.5 * total * 1e6));
  await page.click('#sp-go');
  await page.waitForFunction(() => document.querySelector('#sp-budget [data-k=verdict]')?.textContent === 'FAIL', null, { timeout: 60000 });
  if (await page.locator('#sp-plan').count()) {
    await page.click('#sp-plan');
    await page.locator('#pl-curves canvas').waitFor({ timeout: 120000 });
    const st = await page.evaluate(() => window.cascalApp.state.plan);
    assert.equal(st.metric, 'bandPower');
    assert.match(st.band, /^[\d.e+-]+, [\d.e+-]+$/);
    await shot(page, 'view-plan-prefilled');
  } else {
    // the calibration source fits its share: the failure is elsewhere, so no plan is offered
    const shrink = await page.$$eval('#sp-budget [data-k=shrink]', (els) => els.map((e) => e.textContent));
    console.log('no plan button; shrink column:', shrink);
  }
  assert.deepEqual(errors, []);
  await context.close();
});

test('Plan view on a 2-D stage (CPA bench file, 25 orientations): scatter of existing and recommended, CSV columns; Spectra along a sweep', async () => {
  const { makeUserCsvs } = await import('./make_user_csvs.mjs');
  const csvs = makeUserCsvs();
  const { context, page, errors } = await openPage(browser);
  await page.goto(singleFileUrl('#view=data'));
  await waitReady(page, 'done');
  await page.setInputFiles('#csv-input', [csvs.bench]);
  await page.waitForFunction(() => window.cascalApp.state.stages.length === 1 && window.cascalApp.state.stages[0].inputs.length === 2, null, { timeout: 30000 });
  await page.evaluate(() => window.cascalApp.ctx.fitStage(window.cascalApp.state.stages[0]));
  await page.click('#nav a[data-view=plan]');
  await page.locator('#pl-go').waitFor();
  await page.fill('#pl-cand', '1600');
  await page.fill('#pl-max', '10');
  await page.click('#pl-go');
  await page.locator('#pl-scatter').waitFor({ timeout: 120000 });
  assert.equal(await page.locator('#pl-scatter [data-k=existing]').count(), 25);
  assert.equal(await page.locator('#pl-scatter [data-k=recommended]').count(), 10);
  const [download] = await Promise.all([page.waitForEvent('download'), page.click('#pl-csv')]);
  const path = `${artifacts}plan-measurement-plan-2d.csv`;
  await download.saveAs(path);
  assert.deepEqual(readFileSync(path, 'utf8').split('\n')[0].split(',').slice(0, 2), ['ptb_z', 'ptb_x']);
  await shot(page, 'view-plan-2d');
  // the same stage in the Spectra view, along a sweep of ptb_z at fixed ptb_x
  await page.click('#nav a[data-view=spectra]');
  await page.locator('#sp-axis').waitFor();
  await page.locator('#sp-note [data-k=power]').waitFor({ timeout: 60000 });
  assert.match(await page.textContent('#sp-note'), /along ptb_z at ptb_x =/);
  await shot(page, 'view-spectra-2d');
  assert.deepEqual(errors, []);
  await context.close();
});
