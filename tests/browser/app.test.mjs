// The web page in a real browser (Debian's Chromium, headless, via playwright-core): the
// single file from file://, the served page, CSV upload + mapping + fit against the Node API,
// malformed CSV, session/model round trips, cancel, long tasks, time to interactive, embedding,
// and the request log. Screenshots of each view go to tests/browser/artifacts/.
// Run: node --test tests/browser/   (after `npm ci` in web/ and `apt-get install chromium`)
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync, writeFileSync, statSync } from 'node:fs';
import { createHash } from 'node:crypto';
import * as cascal from '../../pkg/cascal.js';
import { launch, openPage, singleFileUrl, waitReady, artifacts, raw, repo } from './helpers.mjs';
import { startServer } from '../../web/serve.mjs';

cascal.initSync({ module: readFileSync(new URL('../../pkg/cascal_bg.wasm', import.meta.url)) });
const exported = new Set(Object.keys(cascal));

let browser, server;
before(async () => {
  browser = await launch();
  server = await startServer({ port: 0, quiet: true });
});
after(async () => {
  await browser?.close();
  server?.server.close();
});

const local = (u) => /^(file|blob|data):/.test(u);
const shot = (page, name) => page.screenshot({ path: `${artifacts}${name}.png`, fullPage: true });
// The view scrolls inside its own pane, so plots below the fold get their own picture.
const shotEl = (page, sel, name) => page.locator(sel).screenshot({ path: `${artifacts}${name}.png` });
// Polls a condition on the test's side (e.g. page.workers()) until it holds or `ms` pass.
async function until(cond, what, ms = 30000) {
  const end = Date.now() + ms;
  while (!(await cond())) {
    if (Date.now() > end) throw new Error(typeof what === 'function' ? what() : what);
    await new Promise((r) => setTimeout(r, 50));
  }
}

// A 1-D calibration CSV in degrees with names the page does not know (so roles are mapped by
// hand): a reading with a two-harmonic error against a noisy reference; deterministic LCG.
function syntheticCsv(n, seed = 3) {
  let s = seed;
  const u = () => ((s = (s * 1103515245 + 12345) % 2147483648) / 2147483648);
  const lines = ['index,encoder_deg,reference_deg'];
  for (let i = 0; i < n; i++) {
    const truth = (360 * (i + u())) / n;
    const r = (truth * Math.PI) / 180;
    const err = 0.02 * Math.sin(r) + 0.008 * Math.cos(3 * r);
    lines.push(`${i},${truth - err},${truth + 0.001 * (u() - 0.5)}`);
  }
  return lines.join('\n') + '\n';
}

async function uploadAndMap(page, name, text, { input = 'encoder_deg', target = 'reference_deg', unit = 'deg' } = {}) {
  const path = `${artifacts}${name}`;
  writeFileSync(path, text);
  await page.click('#nav a[data-view=data]');
  await page.setInputFiles('#csv-input', path);
  await page.waitForFunction((n) => [...document.querySelectorAll('#datasets h2')].some((h) => h.textContent.startsWith(n)), name);
  const card = page.locator('#datasets section', { hasText: name });
  await card.locator('[data-role=in0]').selectOption(input);
  await card.locator('[data-role=t0]').selectOption(target);
  for (const col of [input, target]) {
    await page.locator('#datasets section', { hasText: name }).locator(`[data-unit="${col}"]`).selectOption(unit);
    await page.waitForFunction(([n, c, un]) => {
      const sec = [...document.querySelectorAll('#datasets section')].find((s) => s.querySelector('h2').textContent.startsWith(n));
      return sec && sec.querySelector(`[data-unit="${c}"]`).value === un;
    }, [name, col, unit]);
  }
}

async function fitResults(page, stageIndex) {
  const card = page.locator('#fit-cards section').nth(stageIndex);
  await card.locator('[data-k=lml]').waitFor();
  await card.locator('[data-path]').first().waitFor();
  return card.evaluate((el) => ({
    lml: Number(el.querySelector('[data-k=lml]').dataset.raw),
    rms: Number(el.querySelector('[data-k=rms]').dataset.raw),
    noise: Number(el.querySelector('[data-k=noise]').dataset.raw),
    jitter: Number(el.querySelector('[data-k=jitter]').dataset.raw),
    hyper: Object.fromEntries([...el.querySelectorAll('[data-path]')].map((e) => [e.dataset.path, Number(e.dataset.raw)])),
  }));
}

test('pkg/cascal.html is one file within 2 MB', () => {
  const size = statSync(`${repo}pkg/cascal.html`).size;
  console.log(`# pkg/cascal.html: ${(size / 1048576).toFixed(3)} MB`);
  assert.ok(size <= 2 * 1024 * 1024, `${size} bytes`);
  const html = readFileSync(`${repo}pkg/cascal.html`, 'utf8');
  assert.ok(!/<script[^>]+src=|<link[^>]+href="(?!data:)/.test(html), 'no external script, stylesheet or icon');
});

test('file:// single file: interactive within 1.5 s, fits the demo, no network, every view', async () => {
  const { context, page, requests, errors } = await openPage(browser);
  await page.goto(singleFileUrl('#demo=bench&view=fit'));
  await waitReady(page, 'engine');
  const [ui, tti] = await page.evaluate(() => [window.__uiReadyAt, window.__engineReadyAt]);
  console.log(`# time to interactive, file://: page drawn ${ui.toFixed(0)} ms, engine ready ${tti.toFixed(0)} ms after navigation`);
  assert.ok(tti <= 1500, `interactive after ${tti} ms`);
  await waitReady(page);
  const r = await fitResults(page, 0);
  // The same request through the Node API gives the same numbers, bit for bit.
  const req = JSON.parse(await page.evaluate(() => JSON.stringify(window.cascalApp.state.stages[0])));
  const t = cascal.parseCsv(readFileSync(`${repo}web/demo/bench_vs_reference.csv`, 'utf8'), { name: 'bench_vs_reference.csv' });
  const m = cascal.fitGp({ x: t.data.y2, y: t.data.y3, kernel: req.kernel, mean: { type: 'input', dim: 0 }, noise: req.noise, optimize: req.optimize });
  assert.equal(r.lml, m.logMarginalLikelihood());
  assert.ok(Number.isFinite(r.rms) && r.rms > 0 && r.rms < 1e-3, `rms ${r.rms}`);
  for (const view of ['data', 'model', 'fit', 'calibration', 'spectra', 'kinematics', 'montecarlo', 'export']) {
    await page.click(`#nav a[data-view=${view}]`);
    await page.waitForTimeout(view === 'calibration' ? 700 : 250);
    await shot(page, `view-${view}`);
  }
  await page.click('#nav a[data-view=calibration]');
  await page.locator('#plot-eta canvas').waitFor();
  assert.deepEqual(requests.filter((u) => !local(u)), [], 'requests other than file:, blob:, data:');
  assert.deepEqual(errors, []);
  await context.close();
});

test('served page loads from web/index.html and fits the demo', async () => {
  const { context, page, requests, errors } = await openPage(browser);
  const base = `http://127.0.0.1:${server.port}/`;
  await page.goto(`${base}web/index.html#demo=bench&view=calibration`);
  await waitReady(page);
  await page.locator('#plot-eta canvas').waitFor();
  assert.equal(await page.evaluate(() => document.getElementById('engine').textContent.includes('served')), true);
  await shot(page, 'served-calibration');
  assert.deepEqual(requests.filter((u) => !local(u) && !u.startsWith(base)), []);
  assert.deepEqual(errors, []);
  await context.close();
});

test('uploaded CSV, mapped (units in degrees), fitted: numbers equal the Node API; long tasks ≤ 100 ms', async () => {
  const { context, page, errors } = await openPage(browser);
  await page.goto(singleFileUrl('#view=data'));
  await waitReady(page);
  const text = syntheticCsv(300);
  await uploadAndMap(page, 'encoder.csv', text);
  await shot(page, 'upload-mapped');
  await page.click('#nav a[data-view=fit]');
  const t0 = await page.evaluate(() => performance.now());
  await page.click('#fit-all');
  const r = await fitResults(page, 0);
  const t1 = await page.evaluate(() => performance.now());
  const long = await page.evaluate(([a, b]) => window.__longTasks.filter((t) => t.start + t.duration >= a && t.start <= b), [t0, t1]);
  const worst = Math.max(0, ...long.map((t) => t.duration));
  console.log(`# fit of 300 points: ${(t1 - t0).toFixed(0)} ms; longest main-thread task during it: ${worst.toFixed(0)} ms (${long.length} long tasks)`);
  assert.ok(worst <= 100, `long task of ${worst} ms during the fit`);
  const stage = JSON.parse(await page.evaluate(() => JSON.stringify(window.cascalApp.state.stages[0])));
  assert.deepEqual(stage.inputs, ['encoder_deg']);
  assert.equal(stage.target, 'reference_deg');
  const tab = cascal.parseCsv(text, { name: 'encoder.csv', units: { encoder_deg: 'deg', reference_deg: 'deg' } });
  const kernel = { type: 'periodic', dims: [0], variance: 1e-6, lengthscale: 1, period: 2 * Math.PI, fixed: ['period'], bounds: { variance: [1e-14, 1e-2], lengthscale: [1e-2, 1e2] } };
  const m = cascal.fitGp({ x: tab.data.encoder_deg, y: tab.data.reference_deg, kernel, mean: { type: 'input', dim: 0 },
    noise: { type: 'gaussian', variance: 1e-8, fixed: false, bounds: [1e-14, 1e-4] }, optimize: { restarts: 4, maxIter: 200, seed: 0 } });
  assert.equal(r.lml, m.logMarginalLikelihood());
  assert.equal(r.noise, m.noise().variance);
  assert.equal(r.jitter, m.jitter());
  const k = m.kernel();
  assert.equal(r.hyper.variance, k.variance);
  assert.equal(r.hyper.lengthscale, Array.isArray(k.lengthscale) ? k.lengthscale[0] : k.lengthscale);
  const p = m.predict(tab.data.encoder_deg);
  const res = Array.from(tab.data.reference_deg, (v, i) => v - p.mean[i]);
  assert.equal(r.rms, Math.sqrt(res.reduce((a, v) => a + v * v, 0) / res.length));
  await shot(page, 'upload-fitted');
  assert.deepEqual(errors, []);
  await context.close();
});

test('malformed CSV names file, line and column; previous results stay', async () => {
  const { context, page } = await openPage(browser);
  await page.goto(singleFileUrl('#demo=bench&view=fit'));
  await waitReady(page);
  const before = await fitResults(page, 0);
  const path = `${artifacts}broken.csv`;
  writeFileSync(path, 'y2,y3\n0.1,0.1\n0.2,abc\n0.3,0.3\n');
  await page.click('#nav a[data-view=data]');
  await page.setInputFiles('#csv-input', path);
  await page.locator('#data-error:not([hidden])').waitFor();
  const msg = await page.textContent('#data-error');
  assert.match(msg, /broken\.csv/);
  assert.match(msg, /line 3/);
  assert.match(msg, /column 2|"y3"/);
  assert.equal(await page.evaluate(() => window.cascalApp.state.datasets.length), 1);
  await shot(page, 'malformed-csv');
  await page.click('#nav a[data-view=fit]');
  assert.deepEqual(await fitResults(page, 0), before);
  await context.close();
});

test('session JSON and model JSON re-import to the same numbers', async () => {
  const { context, page } = await openPage(browser);
  await page.goto(singleFileUrl('#demo=bench&view=export'));
  await waitReady(page);
  await page.click('#nav a[data-view=fit]');
  const first = await fitResults(page, 0);
  await page.click('#nav a[data-view=export]');
  const [dl] = await Promise.all([page.waitForEvent('download'), page.click('#save-session')]);
  const sessionPath = `${artifacts}session.json`;
  await dl.saveAs(sessionPath);
  const [dlm] = await Promise.all([page.waitForEvent('download'), page.click('[data-model]')]);
  const modelPath = `${artifacts}model.json`;
  await dlm.saveAs(modelPath);
  const [dlc] = await Promise.all([page.waitForEvent('download'), page.click('#ct-go')]);
  const csvPath = `${artifacts}correction.csv`;
  await dlc.saveAs(csvPath);
  // The correction table equals the model file's predictions in Node.
  const csv = readFileSync(csvPath, 'utf8').trim().split('\n');
  assert.equal(csv[0], 'y2,y3_hat,correction,sigma');
  assert.equal(csv.length, 101);
  const model = cascal.GpModel.fromJSON(readFileSync(modelPath, 'utf8'));
  const rows = csv.slice(1).map((l) => l.split(',').map(Number));
  const p = model.predict(rows.map((r) => r[0]));
  rows.forEach((r, i) => {
    assert.equal(r[1], p.mean[i], `row ${i} mean`);
    assert.equal(r[2], p.mean[i] - r[0], `row ${i} correction`);
    assert.equal(r[3], Math.sqrt(p.variance[i]), `row ${i} sigma`);
  });
  assert.equal(model.logMarginalLikelihood(), first.lml);
  // A fresh page opens the session: identical numbers without re-fitting.
  const fresh = await openPage(browser);
  await fresh.page.goto(singleFileUrl('#view=export'));
  await waitReady(fresh.page);
  await fresh.page.setInputFiles('#open-session', sessionPath);
  await fresh.page.waitForFunction(() => window.cascalApp.state.datasets.length === 1);
  assert.equal(await fresh.page.evaluate(() => window.cascalApp.state.view), 'export');
  await fresh.page.click('#nav a[data-view=fit]');
  assert.deepEqual(await fitResults(fresh.page, 0), first);
  // Loading the model file into the stage gives the same numbers too.
  await fresh.page.click('#nav a[data-view=export]');
  await fresh.page.setInputFiles('[data-load]', modelPath);
  await fresh.page.waitForFunction(() => Object.values(window.cascalApp.state.fits)[0].key.startsWith('file-'));
  await fresh.page.click('#nav a[data-view=fit]');
  const loaded = await fitResults(fresh.page, 0);
  assert.equal(loaded.lml, first.lml);
  assert.equal(loaded.rms, first.rms);
  await shot(fresh.page, 'session-reopened');
  await fresh.context.close();
  await context.close();
});

test('correction for firmware: the downloaded JSON equals exportCorrection in Node; the C header and the summary', async () => {
  const { context, page } = await openPage(browser);
  await page.goto(singleFileUrl('#demo=bench&view=export'));
  await waitReady(page);
  await page.click('#nav a[data-view=fit]');
  await fitResults(page, 0);
  await page.click('#nav a[data-view=export]');
  const [dlm] = await Promise.all([page.waitForEvent('download'), page.click('[data-model]')]);
  const modelPath = `${artifacts}firmware-model.json`;
  await dlm.saveAs(modelPath);
  await page.selectOption('#fw-kind', 'table');
  await page.selectOption('#fw-res', 'maxDeviation');
  await page.fill('#fw-value', '1e-6');
  const [dl] = await Promise.all([page.waitForEvent('download'), page.click('#fw-go')]);
  const path = `${artifacts}firmware-correction.json`;
  await dl.saveAs(path);
  const page_ = JSON.parse(readFileSync(path, 'utf8'));
  const node = cascal.exportCorrection(cascal.GpModel.fromJSON(readFileSync(modelPath, 'utf8')), { kind: 'table', maxDeviation: 1e-6 }).correction;
  assert.deepEqual(page_, node);
  assert.ok(node.maxDeviation.bound <= 1e-6);
  assert.match(await page.textContent('#fw-result'), /lookup table, \d+ points, cubic: worst-case deviation/);
  await page.selectOption('#fw-format', 'c');
  await page.fill('#fw-prefix', 'enc');
  const [dlc] = await Promise.all([page.waitForEvent('download'), page.click('#fw-go')]);
  assert.equal(dlc.suggestedFilename(), 'enc-correction.h');
  const cpath = `${artifacts}firmware-correction.h`;
  await dlc.saveAs(cpath);
  assert.match(readFileSync(cpath, 'utf8'), /float enc_correction_f\(const float \*x\)/);
  // a bad value names the field and downloads nothing
  await page.fill('#fw-value', '-1');
  await page.click('#fw-go');
  assert.match(await page.textContent('#fw-result'), /max deviation: expected a number > 0/);
  await context.close();
});

test('a long fit can be cancelled and the previous results stay', async () => {
  const { context, page } = await openPage(browser);
  await page.goto(singleFileUrl('#demo=bench&view=fit'));
  await waitReady(page);
  const before = await fitResults(page, 0);
  await uploadAndMap(page, 'long.csv', syntheticCsv(400));
  await page.click('#nav a[data-view=fit]');
  await page.locator('#fit-cards section').nth(1).locator('[data-fit]').click();
  await page.locator('#status-cancel:not([hidden])').waitFor();
  await page.waitForTimeout(300);
  await shot(page, 'fit-running');
  await page.click('#status-cancel');
  await page.waitForFunction(() => /cancelled/.test(document.getElementById('status-text').textContent));
  assert.equal(await page.locator('#status-progress').isHidden(), true);
  assert.equal(await page.evaluate(() => Object.keys(window.cascalApp.state.fits).length), 1);
  assert.deepEqual(await fitResults(page, 0), before);
  // The next job runs on a fresh worker and gives the same numbers as before the cancel.
  await page.locator('#fit-cards section').nth(0).locator('[data-fit]').click();
  await page.waitForFunction(() => /done/.test(document.getElementById('status-text').textContent));
  assert.deepEqual(await fitResults(page, 0), before);
  await context.close();
});

test('Monte Carlo view finishes a small run with 2 workers', async () => {
  const { context, page, errors } = await openPage(browser);
  await page.goto(singleFileUrl('#view=montecarlo'));
  await waitReady(page);
  await page.locator('#mc-case').selectOption('2.1');
  await page.locator('#mc-runs').fill('4');
  await page.locator('#mc-workers').fill('2');
  await page.locator('#mc-seed').fill('1');
  await page.click('#mc-go');
  // Two shards of 2 runs run at once: two distinct workers named mc-0, mc-1 exist meanwhile.
  await page.locator('#mc-summary table').waitFor({ timeout: 120000 });
  assert.match(await page.textContent('#mc-summary'), /4 runs on 2 workers/);
  // The unsharded run in Node: every shard's runs are seeded by run index, so the page's
  // medians over the two shards equal the engine's own summary of one 4-run study.
  const direct = cascal.monteCarloCase2({ case: '2.1', runs: 4, seed: 1 });
  const shown = await page.$$eval('#mc-summary tr[data-method]', (rows) => rows.map((r) => [r.dataset.method, Number(r.querySelector('[data-raw]').dataset.raw)]));
  assert.deepEqual(shown.map((r) => r[0]), Object.keys(direct.J));
  for (const [m, med] of shown) assert.equal(med, direct.summary[m].median, `median J of ${m}`);
  // The measured 500-run coverage beside each GP method (the MC API returns J only).
  assert.equal(await raw(page, '#mc-summary tr[data-method=full] [data-k=coverage]'), 1);
  assert.equal(await raw(page, '#mc-summary tr[data-method=none] [data-k=coverage]'), 1);
  assert.match(await page.textContent('#mc-summary tr[data-method=none] [data-k=coverage-note]'), /^Its 99 % band held the truth at 100\.0 % over 500 runs/);
  const J = await page.evaluate(() => window.cascalApp.lastMonteCarlo && Object.fromEntries(Object.entries(window.cascalApp.lastMonteCarlo.J).map(([k, v]) => [k, Array.from(v)])));
  for (const m of Object.keys(direct.J)) assert.deepEqual(J[m], Array.from(direct.J[m]), `J of ${m}, run by run`);
  await page.locator('#mc-pdf canvas').waitFor();
  await page.locator('#mc-cdf canvas').waitFor();
  await shot(page, 'montecarlo');
  assert.deepEqual(errors, []);
  await context.close();
});

test('Monte Carlo run can be cancelled', async () => {
  const { context, page } = await openPage(browser);
  await page.goto(singleFileUrl('#view=montecarlo'));
  await waitReady(page);
  await page.locator('#mc-runs').fill('400');
  await page.locator('#mc-workers').fill('2');
  await page.click('#mc-go');
  await page.locator('#status-cancel:not([hidden])').waitFor();
  await page.waitForFunction(() => Number(document.getElementById('status-progress').value) >= 1, null, { timeout: 30000 });
  await shot(page, 'montecarlo-running');
  await page.click('#status-cancel');
  await page.waitForFunction(() => /cancelled/.test(document.getElementById('status-text').textContent));
  assert.equal(await page.locator('#mc-summary table').count(), 0);
  await context.close();
});

// J of eq. 2.27, summed in the same order as the worker.
const rmsTo = (mean, truth) => { let s = 0; for (let i = 0; i < truth.length; i++) s += (mean[i] - truth[i]) ** 2; return Math.sqrt(s / truth.length); };

test('Case 2.1 demo: cascade (full) beside Alternative 1 and the lookup table; J equals the Node API', async () => {
  const { context, page, errors } = await openPage(browser);
  await page.goto(singleFileUrl('#demo=case2.1&view=fit'));
  await waitReady(page);
  assert.equal(await page.evaluate(() => window.cascalApp.state.stages.length), 2);
  assert.equal(await page.inputValue('#fit-propagation'), 'full');
  const t0 = await page.evaluate(() => performance.now());
  await page.click('#fit-cascade');
  await page.locator('table.baselines').waitFor({ timeout: 120000 });
  const t1 = await page.evaluate(() => performance.now());
  const long = await page.evaluate(([a, b]) => window.__longTasks.filter((t) => t.start + t.duration >= a && t.start <= b), [t0, t1]);
  const worst = Math.max(0, ...long.map((t) => t.duration));
  console.log(`# Case 2.1 cascade + baselines: ${(t1 - t0).toFixed(0)} ms; longest main-thread task ${worst.toFixed(0)} ms`);
  assert.ok(worst <= 100, `long task of ${worst} ms during the cascade fit`);
  const shown = await page.$$eval('table.baselines tr[data-method]', (rows) => rows.map((r) => [r.dataset.method, Number(r.querySelector('[data-k=J]').dataset.raw)]));
  assert.deepEqual(shown.map((r) => r[0]), ['full', 'none', 'lookup']);
  // Independent replay: the same simulated data and stage settings through the Node API.
  const st = JSON.parse(await page.evaluate(() => JSON.stringify(window.cascalApp.state)));
  const d = cascal.simulateCase2({ case: '2.1', seed: 1 });
  const stage = (s, input, y, k) => ({ input, [k === 0 ? 'target' : 'reference']: y, kernel: s.kernel, mean: { type: 'input', dim: 0 }, noise: s.noise, optimize: s.optimize });
  const stages = [stage(st.stages[0], d.d2.y2, d.d2.y3, 0), stage(st.stages[1], d.d1.y1, d.d1.y2, 1)];
  const Z99 = 2.5758293035489004;
  const coverage = (p, truth) => { let k = 0; for (let i = 0; i < truth.length; i++) if (Math.abs(p.mean[i] - truth[i]) <= Z99 * Math.sqrt(Math.max(0, p.variance[i]))) k++; return k / truth.length; };
  for (const [method, J] of shown.slice(0, 2)) {
    const c = cascal.fitCascade({ stages, propagation: method });
    const p = c.predict(d.truth.y1, {});
    assert.equal(J, rmsTo(p.mean, d.truth.y3), `J of ${method}`);
    // Honest uncertainty: this run's 99 % band coverage of the truth, as the page shows it.
    const shownCov = await raw(page, `table.baselines tr[data-method=${method}] [data-k=coverage]`);
    assert.equal(shownCov, coverage(p, d.truth.y3), `coverage of ${method}`);
    console.log(`# Case 2.1 ${method}: 99 % band holds the truth at ${(100 * shownCov).toFixed(1)} % of the J grid; note: ${await page.textContent(`table.baselines tr[data-method=${method}] [data-k=coverage-note]`)}`);
  }
  assert.match(await page.textContent('table.baselines tr[data-method=none] [data-k=coverage-note]'), /^(Over-confident on this run\. )?Its 99 % band held the truth at 100\.0 % over 500 runs of Case 2\.1\.$/);
  assert.match(await page.textContent('[data-k=coverage-footnote]'), /measured with cargo bench --bench case2_mc -- --coverage --runs 100\./);
  assert.match(await page.textContent('table.baselines tr[data-method=full] [data-k=coverage-note]'), /100\.0 %/);
  assert.doesNotMatch(await page.textContent('table.baselines tr[data-method=full] [data-k=coverage-note]'), /^Over-confident:/);
  const lut = cascal.fitLookupCascade({ stages: [{ input: d.d2.y2, target: d.d2.y3 }, { input: d.d1.y1, reference: d.d1.y2 }] });
  assert.equal(shown[2][1], rmsTo(lut.predict(d.truth.y1).mean, d.truth.y3), 'J of the lookup table');
  await page.locator('#plot-cascade canvas').waitFor();
  await shot(page, 'fit-case2.1-baselines');
  // Another propagation mode invalidates the comparison and refits in that mode.
  await page.locator('#fit-propagation').selectOption('diagonal');
  await page.locator('table.baselines').waitFor({ state: 'detached' });
  await page.click('#fit-cascade');
  await page.locator('table.baselines tr[data-method=diagonal]').waitFor({ timeout: 120000 });
  const diagJ = await raw(page, 'table.baselines tr[data-method=diagonal] [data-k=J]');
  assert.match(await page.textContent('table.baselines tr[data-method=diagonal] [data-k=coverage-note]'), /Its 99 % band held the truth at 100\.0 % over 500 runs/);
  await shotEl(page, 'table.baselines', 'fit-case2.1-coverage');
  assert.equal(diagJ, rmsTo(cascal.fitCascade({ stages, propagation: 'diagonal' }).predict(d.truth.y1, {}).mean, d.truth.y3));
  // The 1-D lookup-table cascade's model file: saved from Export, it is the Node API's file,
  // and reopened through Open… it predicts identically.
  await page.click('#nav a[data-view=export]');
  const lutId = await page.evaluate(() => [...document.querySelectorAll('[data-model-file]')].find((r) => /lookup table/.test(r.textContent))?.dataset.modelFile);
  assert.ok(lutId, 'the lookup table has a model file');
  const [lutDownload] = await Promise.all([page.waitForEvent('download'), page.click(`[data-cfile="${lutId}"]`)]);
  const lutPath = `${artifacts}${lutDownload.suggestedFilename()}`;
  await lutDownload.saveAs(lutPath);
  assert.equal(readFileSync(lutPath, 'utf8'), JSON.stringify(lut), 'the saved lookup file is the Node API\'s');
  await page.setInputFiles(`[data-copen="${lutId}"]`, lutPath);
  await page.waitForFunction((i) => document.querySelector(`[data-model-file="${i}"] [data-k=reopened]`)?.dataset.identical !== '', lutId, { timeout: 60000 });
  assert.equal(await page.$eval(`[data-model-file="${lutId}"] [data-k=reopened]`, (e) => e.dataset.identical), 'true');
  await page.click('#nav a[data-view=model]');
  assert.equal(await page.inputValue('#propagation'), 'diagonal');
  assert.deepEqual(errors, []);
  await context.close();
});

test('Case 2.2 and alignment demos load their data sets', async () => {
  const { context, page, errors } = await openPage(browser);
  await page.goto(singleFileUrl('#demo=case2.2&view=data'));
  await waitReady(page);
  const d = cascal.simulateCase2({ case: '2.2', seed: 1 });
  const rows = await page.evaluate(() => window.cascalApp.state.datasets.map((x) => [x.name, x.rows]));
  assert.deepEqual(rows, [['case2.2_D2.csv', d.d2.y2.length], ['case2.2_D1.csv', d.d1.y1.length]]);
  await page.click('[data-demo=alignment]');
  await page.waitForFunction(() => window.cascalApp.state.datasets.some((x) => x.name === 'alignment.csv'));
  const g = cascal.opsDefaultGeometry();
  const a = cascal.simulateAlignmentData(g, { grid: { phiZ: 12, phiX: 8 }, perturbationsPerOrientation: 2, seed: 1 });
  const al = await page.evaluate(() => { const x = window.cascalApp.state.datasets.find((y) => y.name === 'alignment.csv'); return { rows: x.rows, text: x.text }; });
  assert.equal(al.rows, a.phiZ.length);
  const second = al.text.split('\n')[1].split(',').map(Number);
  assert.deepEqual(second, [a.phiZ[0], a.phiX[0], a.xOps[0], a.yOps[0], a.dthetaZ[0], a.dthetaX[0]]);
  await shot(page, 'data-demos');
  assert.deepEqual(errors, []);
  await context.close();
});

test('Spectra view: exact posterior power equals the Node API; MC, temporal PSD and budget drawn', async () => {
  const { context, page, errors } = await openPage(browser);
  await page.goto(singleFileUrl('#demo=bench&view=spectra'));
  await waitReady(page);
  await page.locator('#sp-note [data-k=power]').waitFor({ timeout: 60000 });
  for (const id of ['sp-psd', 'sp-cum', 'sp-temporal', 'sp-budget-plot']) await page.locator(`#${id} canvas`).waitFor();
  const shown = await raw(page, '#sp-note [data-k=power]');
  const st = JSON.parse(await page.evaluate(() => JSON.stringify(window.cascalApp.state)));
  const fit = Object.values(st.fits)[0];
  const model = cascal.GpModel.fromJSON(JSON.stringify(fit.json));
  const t = cascal.parseCsv(readFileSync(`${repo}web/demo/bench_vs_reference.csv`, 'utf8'), {});
  let lo = Infinity, hi = -Infinity;
  for (const v of t.data.y2) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
  const m = 512, dx = (hi - lo) / m;
  const exact = cascal.uncertaintyPsd(model, Float64Array.from({ length: m }, (_, i) => lo + i * dx), { method: 'exact' });
  assert.equal(shown, exact.totalPower);
  const total = await raw(page, '#sp-budget [data-k=total]');
  assert.ok(Number.isFinite(total) && total > 0, `budget total ${total}`);
  assert.equal(await page.locator('#sp-budget tbody tr').count(), 4);
  await shot(page, 'view-spectra-computed');
  await shotEl(page, '#sp-temporal', 'spectra-temporal');
  await shotEl(page, '#sp-budget-plot', 'spectra-budget-plot');
  await shotEl(page, '#sp-budget', 'spectra-budget-table');
  assert.deepEqual(errors, []);
  await context.close();
});

test('Kinematics view: cases, det map, inverse fit accuracy equals the Node API, closed loop', async () => {
  const { context, page, errors } = await openPage(browser);
  await page.goto(singleFileUrl('#view=kinematics'));
  await waitReady(page);
  await page.locator('#kin-cases canvas').first().waitFor();
  await page.locator('#kin-det canvas').waitFor();
  await page.click('#kin-fit');
  await page.locator('#kin-acc [data-k=rel-well]').waitFor({ timeout: 60000 });
  const g = cascal.opsDefaultGeometry();
  const data = cascal.simulateAlignmentData(g, { grid: { phiZ: 12, phiX: 8 }, perturbationsPerOrientation: 2, seed: 1 });
  const heldout = cascal.simulateAlignmentData(g, { random: 200, seed: 2 });
  const inv = cascal.fitOpsInverse(data, { method: 'ols' });
  const acc = inv.accuracy(heldout);
  assert.equal(await raw(page, '#kin-acc [data-k=rel-well]'), acc.relativeRmsWellConditioned);
  assert.equal(await raw(page, '#kin-acc [data-k=rel-sing]'), acc.relativeRmsNearSingular);
  const theta = [];
  for (let k = 0; k < 20; k++) theta.push([0.004, 0.002]);
  for (let k = 1; k <= 80; k++) theta.push([0.004 + (0.296 * k) / 80, 0.002 + (0.098 * k) / 80]);
  const loop = inv.simulateClosedLoop(g, { trajectory: { theta }, phi0: [0, 0], gain: 1 });
  assert.equal(loop.lost.length, 0);
  assert.equal(await raw(page, '#kin-acc [data-k=loop-rms]'), loop.rmsMisalignment);
  // The inverse model's file: saved from the page, it is the Node API's model file, and
  // reopened through the page's Open… it predicts the held-out set identically.
  const [saved] = await Promise.all([page.waitForEvent('download'), page.click('#kin-save')]);
  const path = `${artifacts}${saved.suggestedFilename()}`;
  await saved.saveAs(path);
  const file = readFileSync(path, 'utf8');
  assert.deepEqual(cascal.OpsInverse.fromJSON(file).predict(heldout), inv.predict(heldout), 'the saved file reloads in Node to the same predictions');
  await page.setInputFiles('#kin-open', path);
  await page.waitForFunction(() => document.querySelector('#kin-acc [data-k=inverse-reopened]')?.dataset.identical !== '', null, { timeout: 60000 });
  assert.equal(await page.$eval('#kin-acc [data-k=inverse-reopened]', (e) => e.dataset.identical), 'true', await page.textContent('#kin-acc [data-k=inverse-reopened]'));
  for (const id of ['kin-data', 'kin-err', 'kin-loop']) await page.locator(`#${id} canvas`).waitFor();
  await page.waitForTimeout(200);
  await shot(page, 'view-kinematics-fitted');
  for (const id of ['kin-data', 'kin-err', 'kin-loop']) await shotEl(page, `#${id}`, `kinematics-${id.slice(4)}`);
  assert.deepEqual(errors, []);
  await context.close();
});

test('embed: the example page iframes pkg/cascal.html and draws with the module API', async () => {
  const { context, page, errors } = await openPage(browser);
  await page.goto(`http://127.0.0.1:${server.port}/web/embed-example.html`);
  await page.waitForFunction(() => document.body.dataset.ready === 'done', null, { timeout: 30000 });
  assert.ok((await page.locator('#direct-plot path').count()) >= 2);
  const frame = page.frameLocator('#embedded');
  await frame.locator('#plot-eta canvas').waitFor({ timeout: 30000 });
  assert.equal(await frame.locator('#nav').isHidden(), true, 'embed mode hides the navigation');
  await shot(page, 'embed-example');
  assert.deepEqual(errors, []);
  await context.close();
});

test('embed: #data= inline CSV with units and fit', async () => {
  const { context, page } = await openPage(browser);
  const csv = 'a,b\n' + Array.from({ length: 30 }, (_, i) => { const x = (i * 12) + 3; return `${x - 0.05 * Math.sin(x * Math.PI / 180)},${x}`; }).join('\n');
  const url = `data:text/csv;base64,${Buffer.from(csv).toString('base64')}`;
  await page.goto(singleFileUrl(`#embed&view=fit&name=inline.csv&units=a:deg,b:deg&fit&data=${encodeURIComponent(url)}`));
  await waitReady(page);
  const r = await fitResults(page, 0);
  const t = cascal.parseCsv(csv, { units: { a: 'deg', b: 'deg' } });
  const stage = JSON.parse(await page.evaluate(() => JSON.stringify(window.cascalApp.state.stages[0])));
  const m = cascal.fitGp({ x: t.data.a, y: t.data.b, kernel: stage.kernel, mean: { type: 'input', dim: 0 }, noise: stage.noise, optimize: stage.optimize });
  assert.equal(r.lml, m.logMarginalLikelihood());
  await shot(page, 'embed-inline-data');
  await context.close();
});

// ---- busy state, failed fits, sessions with the cascade, CSV exports, trajectories, autosave,
// CSP and markup in CSVs, large files -------------------------------------------------------

// Every compute button ([data-compute]) on the current view: [name, disabled].
const computeButtons = (page) => page.$$eval('[data-compute]', (bs) => bs.map((b) => [b.id || (b.dataset.demo ? `demo:${b.dataset.demo}` : 'stage-fit'), b.disabled, b.hasAttribute('data-off')]));
const allEnabled = (list) => list.every(([, disabled, off]) => disabled === off);
const allDisabled = (list) => list.length > 0 && list.every(([, disabled]) => disabled);

test('compute buttons are disabled while a job runs and re-enabled after cancel, failure and success; a failed fit keeps the previous results', async () => {
  const { context, page, errors } = await openPage(browser);
  await page.goto(singleFileUrl('#demo=bench&view=fit'));
  await waitReady(page);
  const before = await fitResults(page, 0);
  assert.ok(allEnabled(await computeButtons(page)), 'idle: enabled');
  await uploadAndMap(page, 'long.csv', syntheticCsv(400));
  await page.click('#nav a[data-view=fit]');
  await page.locator('#fit-cards section').nth(1).locator('[data-fit]').click();
  await page.locator('#status-cancel:not([hidden])').waitFor();
  const during = await computeButtons(page);
  assert.deepEqual(during.map((b) => b[0]).sort(), ['fit-all', 'fit-cascade', 'stage-fit', 'stage-fit']);
  assert.ok(allDisabled(during), `fit view while fitting: ${JSON.stringify(during)}`);
  await shot(page, 'busy-fit-view');
  // Other views drawn while the job runs have theirs disabled too.
  for (const [view, sel] of [['kinematics', '#kin-fit'], ['montecarlo', '#mc-go'], ['data', '[data-demo=bench]']]) {
    await page.click(`#nav a[data-view=${view}]`);
    await page.locator(sel).waitFor();
    assert.ok(allDisabled(await computeButtons(page)), `${view} view while fitting`);
  }
  await page.click('#status-cancel');
  await page.waitForFunction(() => /cancelled/.test(document.getElementById('status-text').textContent));
  const afterCancel = await computeButtons(page);
  assert.ok(allEnabled(afterCancel), `after cancel: ${JSON.stringify(afterCancel)}`);
  // Every demo is available in this build (the CPA demo too): all enabled again.
  assert.ok(afterCancel.some(([n, d, off]) => n === 'demo:cpa' && !d && !off), 'the CPA demo is enabled after cancel');
  // A malformed model (noise bounds lower > upper): the fit fails in the worker, the
  // previous results stay on screen with the error, the buttons come back.
  await page.click('#nav a[data-view=model]');
  const card = page.locator('#stage-cards section').first();
  await card.locator('[data-k=nlo]').fill('1');
  await card.locator('[data-k=nlo]').dispatchEvent('change');
  await page.click('#nav a[data-view=fit]');
  await page.locator('#fit-cards section').first().locator('[data-k=stale]').waitFor();
  assert.deepEqual(await fitResults(page, 0), before, 'previous fit shown after the settings changed');
  await page.locator('#fit-cards section').first().locator('[data-fit]').click();
  await page.locator('#fit-cards section').first().locator('[data-k=fit-error]').waitFor();
  assert.match(await page.textContent('#fit-cards section [data-k=fit-error]'), /noise\.bounds/);
  assert.equal(await page.$eval('#status-text', (e) => e.dataset.kind), 'error');
  assert.deepEqual(await fitResults(page, 0), before, 'failed fit: previous LML, noise, jitter, RMS and hyperparameters stay');
  assert.ok(allEnabled(await computeButtons(page)), 'after failure');
  await shot(page, 'fit-failed-previous-kept');
  // Back to valid bounds: the refit succeeds (same seed, same numbers) and replaces it.
  await page.click('#nav a[data-view=model]');
  await card.locator('[data-k=nlo]').fill('1e-14');
  await card.locator('[data-k=nlo]').dispatchEvent('change');
  await page.click('#nav a[data-view=fit]');
  await page.locator('#fit-cards section').first().locator('[data-fit]').click();
  await page.waitForFunction(() => /done/.test(document.getElementById('status-text').textContent));
  await page.locator('#fit-cards section').first().locator('[data-k=stale]').waitFor({ state: 'detached' });
  assert.equal(await page.locator('#fit-cards section [data-k=fit-error]').count(), 0);
  assert.deepEqual(await fitResults(page, 0), before);
  assert.ok(allEnabled(await computeButtons(page)), 'after success');
  assert.deepEqual(errors, []);
  await context.close();
});

// Everything the Fit view shows as numbers: stage cards and the cascade table, as text and raw.
async function fitViewNumbers(page) {
  await page.locator('#fit-cards [data-path]').first().waitFor();
  return page.evaluate(() => ({
    text: document.getElementById('view').innerText,
    raw: [...document.querySelectorAll('#view [data-raw]')].map((e) => `${e.dataset.k || e.dataset.path}=${e.dataset.raw}`),
    cascade: JSON.stringify(window.cascalApp.state.cascade, (_k, v) => (ArrayBuffer.isView(v) ? Array.from(v) : v)),
  }));
}

test('session JSON with the cascade comparison: export, reload, import gives identical numbers', async () => {
  const { context, page, errors } = await openPage(browser);
  await page.goto(singleFileUrl('#demo=case2.1&view=fit'));
  await waitReady(page);
  await page.click('#fit-all');
  await page.waitForFunction(() => Object.keys(window.cascalApp.state.fits).length === 2, null, { timeout: 120000 });
  await page.click('#fit-cascade');
  await page.locator('table.baselines').waitFor({ timeout: 120000 });
  await page.locator('#plot-cascade canvas').waitFor();
  const first = await fitViewNumbers(page);
  assert.equal(first.raw.filter((r) => r.startsWith('J=')).length, 3);
  await page.click('#nav a[data-view=export]');
  const [dl] = await Promise.all([page.waitForEvent('download'), page.click('#save-session')]);
  const sessionPath = `${artifacts}session-cascade.json`;
  await dl.saveAs(sessionPath);
  const saved = JSON.parse(readFileSync(sessionPath, 'utf8'));
  assert.equal(saved.cascade.methods.length, 3);
  assert.equal(saved.cascade.methods[0].mean.length, 2000);
  await page.reload();
  await waitReady(page);
  assert.equal(await page.evaluate(() => window.cascalApp.state.datasets.length), 2, 'the #demo hash reloads the demo, unfitted');
  assert.equal(await page.evaluate(() => window.cascalApp.state.cascade), null);
  await page.click('#nav a[data-view=export]');
  await page.setInputFiles('#open-session', sessionPath);
  await page.waitForFunction(() => window.cascalApp.state.cascade !== null);
  await page.click('#nav a[data-view=fit]');
  await page.locator('#plot-cascade canvas').waitFor();
  const second = await fitViewNumbers(page);
  assert.deepEqual(second.raw, first.raw);
  assert.equal(second.text, first.text);
  assert.equal(second.cascade, first.cascade);
  await shot(page, 'session-cascade-reopened');
  assert.deepEqual(errors, []);
  await context.close();
});

// RFC 4180 CSV (quoted cells with commas and doubled quotes) → rows of strings.
function parseCsvText(text) {
  const rows = [];
  let row = [], cell = '', q = false;
  for (let i = 0; i < text.length; i++) {
    const c = text[i];
    if (q) { if (c === '"' && text[i + 1] === '"') { cell += '"'; i++; } else if (c === '"') q = false; else cell += c; continue; }
    if (c === '"') q = true;
    else if (c === ',') { row.push(cell); cell = ''; }
    else if (c === '\n') { row.push(cell); rows.push(row); row = []; cell = ''; }
    else cell += c;
  }
  if (cell || row.length) { row.push(cell); rows.push(row); }
  return rows;
}

async function downloadCsv(page, kind) {
  const [dl] = await Promise.all([page.waitForEvent('download'), page.click(`[data-csv="${kind}"]`)]);
  const path = `${artifacts}spectra-${kind}.csv`;
  await dl.saveAs(path);
  const rows = parseCsvText(readFileSync(path, 'utf8'));
  return { header: rows[0], rows: rows.slice(1), col: (name) => rows.slice(1).map((r) => Number(r[rows[0].indexOf(name)])) };
}

// The bench demo's stage-0 model and the Spectra view's grid, replayed in Node.
function benchSpectra(st) {
  const model = cascal.GpModel.fromJSON(JSON.stringify(Object.values(st.fits)[0].json));
  const t = cascal.parseCsv(readFileSync(`${repo}web/demo/bench_vs_reference.csv`, 'utf8'), {});
  let lo = Infinity, hi = -Infinity;
  for (const v of t.data.y2) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
  const m = st.spectra.points, dx = (hi - lo) / m;
  const grid = Float64Array.from({ length: m }, (_, i) => lo + i * dx);
  return { model, grid, dx, lo, hi };
}

const budgetSpec = (st, temporal, noiseLevel) => {
  const fmax = temporal.freq[temporal.freq.length - 1];
  return { freq: { from: Math.max(fmax / 1e4, 1e-3), to: fmax, points: 200 }, plant: JSON.parse(st.spectra.plant), controller: JSON.parse(st.spectra.controller),
    sources: [
      { name: 'calibration uncertainty (GP posterior, noise excluded)', at: 'sensor', psd: { freq: temporal.freq, psd: temporal.psd } },
      { name: 'sensor noise (σn², white)', at: 'sensor', psd: { white: noiseLevel } },
      { name: 'input disturbance (white)', at: 'input', psd: { white: st.spectra.disturbance } },
    ] };
};

test('Spectra CSV exports: PSDs and error budget with units in the headers equal the page and the Node API', async () => {
  const { context, page, errors } = await openPage(browser);
  await page.goto(singleFileUrl('#demo=bench&view=spectra'));
  await waitReady(page);
  await page.locator('#sp-export:not([hidden])').waitFor({ timeout: 60000 });
  const st = JSON.parse(await page.evaluate(() => JSON.stringify(window.cascalApp.state)));
  const { model, grid, dx } = benchSpectra(st);
  const exact = cascal.uncertaintyPsd(model, grid, { method: 'exact' });
  const mc = cascal.uncertaintyPsd(model, grid, { method: 'montecarlo', samples: st.spectra.samples, seed: st.spectra.seed });
  const cum = cascal.cumulativePower(exact.freq, exact.psd, { rule: 'bins' });
  const psd = await downloadCsv(page, 'psd');
  assert.deepEqual(psd.header, ['frequency [cycles/rad]', 'prior PSD [rad^2*rad]', 'posterior PSD exact [rad^2*rad]', 'posterior PSD Monte Carlo [rad^2*rad]',
    'posterior PSD Monte Carlo stderr [rad^2*rad]', 'noise floor 2*sigma_n^2*dx [rad^2*rad]', 'cumulative posterior power exact [rad^2]']);
  assert.equal(psd.rows.length, exact.freq.length);
  assert.deepEqual(psd.col('frequency [cycles/rad]'), Array.from(exact.freq));
  assert.deepEqual(psd.col('posterior PSD exact [rad^2*rad]'), Array.from(exact.psd));
  assert.deepEqual(psd.col('posterior PSD Monte Carlo [rad^2*rad]'), Array.from(mc.psd));
  assert.deepEqual(psd.col('cumulative posterior power exact [rad^2]'), Array.from(cum.cumulative));
  assert.equal(psd.col('noise floor 2*sigma_n^2*dx [rad^2*rad]')[0], 2 * exact.noiseVariance * dx);
  // The page's own numbers (what it drew) are the same.
  const shownPsd = await page.evaluate(() => Array.from(window.cascalApp.lastSpectra.exact.psd));
  assert.deepEqual(psd.col('posterior PSD exact [rad^2*rad]'), shownPsd);
  assert.equal(await raw(page, '#sp-note [data-k=power]'), exact.totalPower);
  // Temporal PSD at the page's speed (noise excluded) and the budget it feeds.
  const noNoise = cascal.uncertaintyPsd(model, grid, { method: 'exact', includeNoise: false });
  const temporal = cascal.temporalPsd({ freq: noNoise.freq, psd: noNoise.psd }, { speed: st.spectra.speed });
  const tcsv = await downloadCsv(page, 'temporal');
  assert.deepEqual(tcsv.header, ['frequency [Hz]', 'modelling uncertainty PSD, noise excluded [rad^2/Hz]', 'sensor noise PSD [rad^2/Hz]']);
  assert.deepEqual(tcsv.col('frequency [Hz]'), Array.from(temporal.freq));
  assert.deepEqual(tcsv.col('modelling uncertainty PSD, noise excluded [rad^2/Hz]'), Array.from(temporal.psd));
  const b = cascal.errorBudget(budgetSpec(st, temporal, exact.noiseVariance * 2 * dx / Math.abs(st.spectra.speed)));
  const bcsv = await downloadCsv(page, 'budget');
  assert.deepEqual(bcsv.header, ['rank', 'source', 'enters at', 'RMS error [rad]', 'variance [rad^2]', 'share of variance [1]']);
  assert.equal(bcsv.rows.length, b.contributions.length + 1);
  const shownRms = await page.$$eval('#sp-budget tbody tr [data-raw]', (es) => es.map((e) => Number(e.dataset.raw)));
  assert.deepEqual(bcsv.col('RMS error [rad]'), shownRms, 'CSV RMS column = the table on the page (sources, then total)');
  for (const r of bcsv.rows.slice(0, -1)) {
    const c = b.contributions.find((x) => x.name === r[1]);
    assert.ok(c, `source ${r[1]} (quoted name with a comma parsed whole)`);
    assert.equal(Number(r[3]), c.rms);
    assert.equal(Number(r[0]), c.rank);
  }
  assert.deepEqual(bcsv.rows.at(-1).slice(0, 4), ['', 'total', '', String(b.total.rms)]);
  const scsv = await downloadCsv(page, 'budget-spectra');
  assert.equal(scsv.header[0], 'frequency [Hz]');
  assert.equal(scsv.header.length, b.contributions.length + 2);
  assert.ok(scsv.header.slice(1, -1).every((h) => h.endsWith(': error PSD [rad^2/Hz]')));
  assert.deepEqual(scsv.col('frequency [Hz]'), Array.from(b.freq));
  const first = [...b.contributions].sort((x, y) => x.rank - y.rank)[0];
  assert.deepEqual(scsv.col(`${first.name}: error PSD [rad^2/Hz]`), Array.from(first.psd));
  await shot(page, 'spectra-export');
  assert.deepEqual(errors, []);
  await context.close();
});

test('Spectra: temporal PSD along a trajectory CSV (t, x(t)) equals temporalPsd(model, {trajectory}) in Node', async () => {
  const { context, page, errors } = await openPage(browser);
  await page.goto(singleFileUrl('#demo=bench&view=spectra'));
  await waitReady(page);
  await page.locator('#sp-export:not([hidden])').waitFor({ timeout: 60000 });
  await page.locator('#sp-motion').selectOption('trajectory');
  // A sinusoidal scan inside the training range, sampled every 5 ms, in degrees.
  const n = 800, dt = 0.005;
  const lines = ['time_s,angle_deg'];
  for (let k = 0; k < n; k++) { const t = k * dt; lines.push(`${t},${(180 / Math.PI) * (3 + 1.5 * Math.sin(2 * Math.PI * 0.5 * t))}`); }
  const text = lines.join('\n') + '\n';
  const path = `${artifacts}trajectory.csv`;
  writeFileSync(path, text);
  await page.setInputFiles('#sp-traj-input', path);
  await page.locator('#sp-traj-unit').selectOption('deg');
  await page.waitForFunction(() => window.cascalApp.state.spectra.trajectory?.unit === 'deg');
  await page.waitForFunction(() => /trajectory trajectory\.csv/.test(document.getElementById('sp-note').textContent) && !document.getElementById('sp-export').hidden, null, { timeout: 60000 });
  assert.equal(await page.inputValue('#sp-traj-t'), 'time_s');
  assert.equal(await page.inputValue('#sp-traj-x'), 'angle_deg');
  const st = JSON.parse(await page.evaluate(() => JSON.stringify(window.cascalApp.state)));
  const { model, grid } = benchSpectra(st);
  const tab = cascal.parseCsv(text, { name: 'trajectory.csv', units: { angle_deg: 'deg' } });
  const direct = cascal.temporalPsd(model, { trajectory: { t: tab.data.time_s, x: tab.data.angle_deg }, method: 'exact', includeNoise: false });
  assert.ok(Math.abs(direct.dt - dt) < 1e-12, `dt ${direct.dt}`);
  assert.equal(await raw(page, '#sp-note [data-k=temporal-power]'), direct.totalPower);
  const tcsv = await downloadCsv(page, 'temporal');
  assert.deepEqual(tcsv.col('frequency [Hz]'), Array.from(direct.freq));
  assert.deepEqual(tcsv.col('modelling uncertainty PSD, noise excluded [rad^2/Hz]'), Array.from(direct.psd));
  // Nyquist of 5 ms sampling is 100 Hz; the budget uses the trajectory's PSD and 2σn²Δt.
  assert.equal(direct.freq[direct.freq.length - 1], 100);
  const exact = cascal.uncertaintyPsd(model, grid, { method: 'exact' });
  assert.equal(tcsv.col('sensor noise PSD [rad^2/Hz]')[0], 2 * exact.noiseVariance * direct.dt);
  const b = cascal.errorBudget(budgetSpec(st, direct, 2 * exact.noiseVariance * direct.dt));
  assert.equal(await raw(page, '#sp-budget [data-k=total]'), b.total.rms);
  assert.match(await page.textContent('.plot-title >> nth=2'), /along trajectory\.csv \(800 samples/);
  await shotEl(page, '#sp-temporal', 'spectra-temporal-trajectory');
  await shot(page, 'spectra-trajectory');
  // A non-uniform time column is refused by the engine with its field name.
  const bad = `${artifacts}trajectory-bad.csv`;
  writeFileSync(bad, 't,x\n0,3\n0.1,3.1\n0.3,3.2\n0.4,3.3\n');
  await page.setInputFiles('#sp-traj-input', bad);
  await page.waitForFunction(() => /trajectory/.test(document.querySelector('#sp-note .error')?.textContent || ''), null, { timeout: 30000 });
  console.log(`# non-uniform trajectory: ${await page.textContent('#sp-note .error')}`);
  assert.deepEqual(errors, []);
  await context.close();
});

test('autosave to IndexedDB: fit, reload, Restore gives identical numbers; Dismiss leaves the page empty', async () => {
  const { context, page, errors } = await openPage(browser);
  const url = `http://127.0.0.1:${server.port}/web/index.html#view=data`;
  await page.goto(url);
  await waitReady(page);
  assert.equal(await page.locator('#banner').isHidden(), true, 'nothing saved yet: no banner');
  await uploadAndMap(page, 'autosave.csv', syntheticCsv(120, 7));
  await page.click('#nav a[data-view=fit]');
  await page.click('#fit-all');
  const first = await fitResults(page, 0);
  const stages = await page.evaluate(() => JSON.stringify(window.cascalApp.state.stages));
  await page.waitForFunction(() => { const a = window.cascalApp.autosave; return a.armed && !a.pending && a.saves > 0; });
  assert.match(await page.textContent('#autosave'), /autosaved/);
  await page.reload();
  await waitReady(page);
  await page.locator('#banner:not([hidden])').waitFor();
  assert.match(await page.textContent('#banner'), /1 data set, 1 fitted stage/);
  assert.equal(await page.evaluate(() => window.cascalApp.state.datasets.length), 0);
  await shot(page, 'autosave-banner');
  await page.click('#autosave-restore');
  await page.waitForFunction(() => window.cascalApp.state.datasets.length === 1);
  assert.equal(await page.locator('#banner').isHidden(), true);
  assert.equal(await page.evaluate(() => window.cascalApp.state.view), 'fit', 'the view is restored too');
  assert.deepEqual(await fitResults(page, 0), first);
  assert.equal(await page.evaluate(() => JSON.stringify(window.cascalApp.state.stages)), stages);
  await shot(page, 'autosave-restored');
  // Dismiss: the banner goes, nothing is loaded.
  await page.reload();
  await waitReady(page);
  await page.locator('#banner:not([hidden])').waitFor();
  await page.click('#autosave-dismiss');
  assert.equal(await page.locator('#banner').isHidden(), true);
  assert.equal(await page.evaluate(() => window.cascalApp.state.datasets.length), 0);
  assert.deepEqual(errors, []);
  await context.close();
});

const cspOf = (html) => /<meta http-equiv="Content-Security-Policy" content="([^"]+)">/.exec(html)?.[1];
const sha = (text) => `'sha256-${createHash('sha256').update(text, 'utf8').digest('base64')}'`;

test('CSP: strict policy in the single file and the served page, enforced, no violations; no eval or new Function in the bundle', async () => {
  const single = readFileSync(`${repo}pkg/cascal.html`, 'utf8');
  const served = readFileSync(`${repo}web/index.html`, 'utf8');
  for (const [name, html] of [['pkg/cascal.html', single], ['web/index.html', served]]) {
    const csp = cspOf(html);
    assert.ok(csp, `${name}: CSP meta`);
    console.log(`# ${name} CSP: ${csp.replace(/'sha256-[^']+'/g, "'sha256-…'")}`);
    const d = Object.fromEntries(csp.split(';').map((p) => p.trim().split(/\s+/)).map(([k, ...v]) => [k, v]));
    assert.deepEqual(d['default-src'], ["'none'"]);
    assert.ok(!/'unsafe-eval'|'unsafe-inline'|'unsafe-hashes'/.test(csp), `${name}: no 'unsafe-eval' / 'unsafe-inline'`);
    assert.ok(d['script-src'].includes("'wasm-unsafe-eval'"));
    assert.ok(d['worker-src'].includes('blob:'));
    assert.ok(!d['script-src'].includes('blob:') && !d['script-src'].includes('data:'));
    assert.ok(html.indexOf('Content-Security-Policy') < html.indexOf('<script'), `${name}: the policy comes before any script`);
  }
  // The single file allows exactly its inline script and style, by hash; it fetches nothing.
  const csp = cspOf(single);
  const scripts = [...single.matchAll(/<script>([\s\S]*?)<\/script>/g)].map((m) => m[1]);
  const styles = [...single.matchAll(/<style>([\s\S]*?)<\/style>/g)].map((m) => m[1]);
  assert.equal(scripts.length, 1);
  assert.equal(styles.length, 1);
  assert.ok(csp.includes(`script-src ${sha(scripts[0])} 'wasm-unsafe-eval'`));
  assert.ok(csp.includes(`style-src ${sha(styles[0])};`));
  assert.ok(csp.includes("connect-src 'none'"));
  const importMap = /<script type="importmap">([\s\S]*?)<\/script>/.exec(served)[1];
  assert.ok(cspOf(served).includes(sha(importMap)));
  // No eval / new Function anywhere in the built file (app, uPlot, worker, wasm-bindgen glue).
  assert.equal(/\beval\s*\(|new\s+Function\b|[^\w.$]Function\s*\(/.exec(single), null);
  // Enforced in the browser: both pages work (workers, wasm, demo fit, spectra) with no
  // violation, and an injected inline script and new Function are refused.
  for (const url of [singleFileUrl('#demo=bench&view=spectra'), `http://127.0.0.1:${server.port}/web/index.html#demo=bench&view=spectra`]) {
    const { context, page, errors } = await openPage(browser);
    await page.addInitScript(() => {
      window.__csp = [];
      document.addEventListener('securitypolicyviolation', (e) => window.__csp.push(`${e.violatedDirective} ${e.blockedURI}`));
    });
    await page.goto(url);
    await waitReady(page);
    await page.locator('#sp-export:not([hidden])').waitFor({ timeout: 60000 });
    await page.click('#nav a[data-view=calibration]');
    await page.locator('#plot-eta canvas').waitFor();
    assert.deepEqual(await page.evaluate(() => window.__csp), [], `${url}: no CSP violations`);
    // (DevTools' own evaluation is exempt from the eval check, so new Function is not probed
    // here; the grep above covers it.) Inline script, inline handler and inline style attribute:
    const probe = await page.evaluate(async () => {
      const s = document.createElement('script');
      s.textContent = 'window.__inlineRan = true';
      document.head.appendChild(s);
      const box = document.createElement('div');
      box.innerHTML = '<img src="data:," onload="window.__handlerRan = true"><span style="display: inline-block; width: 123px"></span>';
      document.body.appendChild(box);
      await new Promise((r) => setTimeout(r, 300));
      const r = { inline: window.__inlineRan === true, handler: window.__handlerRan === true, style: box.querySelector('span').getBoundingClientRect().width === 123 };
      box.remove();
      return r;
    });
    assert.deepEqual(probe, { inline: false, handler: false, style: false }, url);
    // The inline script and the inline style attribute are reported by every Chromium; the
    // blocked data: image (and with it the handler, which never gets to run) only by some.
    await page.waitForFunction(() => window.__csp.some((v) => v.startsWith('script-src')) && window.__csp.some((v) => v.startsWith('style-src')));
    console.log(`# ${url.slice(0, 30)}…: probes refused: ${await page.evaluate(() => window.__csp.join(' | '))}`);
    const violations = errors.filter((e) => !/Content Security Policy/.test(e));
    assert.deepEqual(violations, [], `${url}: errors other than the probes' CSP reports`);
    await context.close();
  }
});

test('CSV names and cells are rendered as text: markup in a header or a cell never runs', async () => {
  const { context, page, errors } = await openPage(browser);
  const dialogs = [];
  page.on('dialog', (d) => { dialogs.push(d.message()); d.dismiss().catch(() => {}); });
  await page.goto(singleFileUrl('#view=data'));
  await waitReady(page);
  const evil = '<img src=x onerror=alert(1)>';
  const path = `${artifacts}markup-header.csv`;
  writeFileSync(path, `angle,${evil}\n${Array.from({ length: 20 }, (_, i) => `${i * 0.3},${i * 0.3 + 1e-4 * Math.sin(i)}`).join('\n')}\n`);
  await page.setInputFiles('#csv-input', path);
  await page.waitForFunction(() => window.cascalApp.state.datasets.length === 1);
  await page.locator('#datasets table.preview th').nth(1).waitFor();
  assert.equal((await page.locator('#datasets table.preview th').nth(1).innerText()).split('\n')[0], evil, 'the header shows the markup literally');
  assert.equal(await page.locator('[data-role=t0] option', { hasText: evil }).count(), 1);
  for (const view of ['model', 'fit', 'export', 'data']) {
    await page.click(`#nav a[data-view=${view}]`);
    await page.waitForTimeout(150);
    assert.equal(await page.evaluate(() => document.querySelectorAll('img, [onerror]').length), 0, `${view}: no element made from the markup`);
  }
  assert.ok((await page.textContent('#view')).includes(evil));
  // A cell with markup: the parse error names it, shown as text.
  const cellPath = `${artifacts}markup-cell.csv`;
  writeFileSync(cellPath, `y2,y3\n0.1,0.1\n0.2,${evil}\n`);
  await page.setInputFiles('#csv-input', cellPath);
  await page.locator('#data-error:not([hidden])').waitFor();
  const msg = await page.textContent('#data-error');
  assert.ok(msg.includes(evil), msg);
  assert.match(msg, /line 3/);
  assert.ok((await page.textContent('#status-text')).includes(evil));
  await page.waitForTimeout(300);
  assert.equal(await page.evaluate(() => document.querySelectorAll('img, [onerror]').length), 0);
  assert.deepEqual(dialogs, []);
  await shot(page, 'markup-as-text');
  assert.deepEqual(errors, []);
  await context.close();
});

test('a 100 000-row, 3-column CSV is parsed and previewed within 1 s; plots thin it for display only, the fit request has every row', async () => {
  const { context, page, errors } = await openPage(browser);
  await page.goto(singleFileUrl('#view=data'));
  await waitReady(page);
  const n = 100000;
  const lines = ['y2,y3,temperature_c'];
  let s = 11;
  const u = () => ((s = (s * 1103515245 + 12345) % 2147483648) / 2147483648);
  for (let i = 0; i < n; i++) { const x = (2 * Math.PI * i) / n; lines.push(`${x},${x + 2e-5 * Math.sin(3 * x) + 1e-6 * (u() - 0.5)},${(20 + u()).toFixed(3)}`); }
  lines[1 + 54321] = `${(2 * Math.PI * 54321) / n},${(2 * Math.PI * 54321) / n + 5e-4},20.5`; // one outlier the thinned plot must keep
  const path = `${artifacts}large.csv`;
  writeFileSync(path, lines.join('\n') + '\n');
  console.log(`# large CSV: ${n} rows, ${(statSync(path).size / 1048576).toFixed(1)} MB`);
  await page.evaluate(() => {
    window.__t = {};
    document.addEventListener('change', (e) => { if (e.target.id === 'csv-input') window.__t.change = performance.now(); }, true);
    new MutationObserver((_, obs) => {
      if (document.querySelector('#datasets table.preview tbody tr')) { window.__t.preview = performance.now(); obs.disconnect(); }
    }).observe(document.getElementById('view'), { childList: true, subtree: true });
  });
  await page.setInputFiles('#csv-input', path);
  await page.waitForFunction(() => window.__t.preview, null, { timeout: 30000 });
  const t = await page.evaluate(() => window.__t);
  const ms = t.preview - t.change;
  console.log(`# 100 000-row CSV: file selected → preview shown in ${ms.toFixed(0)} ms`);
  assert.ok(ms <= 1000, `${ms} ms`);
  assert.deepEqual(await page.evaluate(() => window.cascalApp.state.datasets.map((d) => [d.rows, d.columns])), [[n, ['y2', 'y3', 'temperature_c']]]);
  assert.equal(await page.locator('#datasets table.preview tbody tr').count(), 12);
  // The fit request is built from every row (decimation is for drawing only).
  const req = await page.evaluate(() => { const r = window.cascalApp.ctx.fitRequest(window.cascalApp.state.stages[0]); return { nx: r.x.length, ny: r.y.length, y54321: r.y[54321] }; });
  assert.deepEqual(req, { nx: n, ny: n, y54321: (2 * Math.PI * 54321) / n + 5e-4 });
  const plot = page.locator('#datasets [data-k=overview]');
  await plot.locator('canvas').waitFor();
  const shown = await plot.evaluate((el) => ({ total: Number(el.dataset.total), shown: Number(el.dataset.shown), note: el.querySelector('[data-k=decimated]').textContent }));
  console.log(`# overview plot: ${shown.shown} of ${shown.total} points drawn`);
  assert.equal(shown.total, n);
  assert.ok(shown.shown <= 4000 && shown.shown >= 1000, `${shown.shown} points drawn`);
  assert.match(shown.note, /display only/);
  // Min/max per bucket keeps the outlier (500 µrad above the others).
  const max = await plot.evaluate((el) => Number(el.dataset.ymax));
  assert.ok(max > 400 && max < 600, `largest drawn error ${max} µrad`);
  // The main thread while the file is read, parsed (in the worker), previewed and plotted.
  await page.waitForTimeout(500);
  const long = await page.evaluate((t0) => Math.max(0, ...window.__longTasks.filter((x) => x.start + x.duration >= t0).map((x) => x.duration)), t.change);
  console.log(`# longest main-thread task from file selection to the drawn overview: ${long.toFixed(0)} ms`);
  assert.ok(long <= 100, `main thread blocked ${long} ms while loading 100 000 rows`);
  await shot(page, 'large-csv');
  assert.deepEqual(errors, []);
  await context.close();
});

test('a large CSV in the page (CRLF, blank lines, units) gives the numbers and error lines of parseCsv in Node', async () => {
  const { context, page, errors } = await openPage(browser);
  await page.goto(singleFileUrl('#view=data'));
  await waitReady(page);
  // 12 000 rows with CRLF line ends, blank and whitespace-only lines, units in degrees.
  const lines = ['enc_deg;ref_deg;t'];
  for (let i = 0; i < 12000; i++) {
    lines.push(`${(i * 0.03).toFixed(4)};${(i * 0.03 + 1e-3 * Math.sin(i)).toPrecision(12)};${i}`);
    if (i % 997 === 5) lines.push('');
    if (i % 1409 === 7) lines.push('   ');
  }
  const text = lines.join('\r\n') + '\r\n\r\n';
  assert.ok(text.length > 200000);
  const path = `${artifacts}blocks.csv`;
  writeFileSync(path, text);
  await page.setInputFiles('#csv-input', path);
  await page.waitForFunction(() => window.cascalApp.state.datasets.length === 1, null, { timeout: 30000 });
  await page.locator('#datasets [data-unit=enc_deg]').selectOption('deg');
  await page.waitForFunction(() => window.cascalApp.state.datasets[0].units.enc_deg === 'deg');
  const shown = await page.evaluate(() => {
    const t = window.cascalApp.ctx.tables.get(window.cascalApp.state.datasets[0].id);
    return { columns: t.columns, rows: t.rows, data: Object.fromEntries(Object.entries(t.data).map(([k, v]) => [k, Array.from(v)])) };
  });
  const whole = cascal.parseCsv(text, { name: 'blocks.csv', units: { enc_deg: 'deg' } });
  assert.deepEqual(shown.columns, whole.columns);
  assert.equal(shown.rows, 12000);
  for (const c of whole.columns) assert.deepEqual(shown.data[c], Array.from(whole.data[c]), `column ${c}`);
  // A bad cell deep in the file: the message (file, line, column) equals the whole-file one.
  const bad = text.split('\r\n');
  bad[9000] = bad[9000].replace(/;[^;]*$/, ';12x');
  const badText = bad.join('\r\n');
  let expected;
  try { cascal.parseCsv(badText, { name: 'blocks-bad.csv' }); } catch (e) { expected = e.message; }
  assert.match(expected, /line 9001, column 3/);
  const badPath = `${artifacts}blocks-bad.csv`;
  writeFileSync(badPath, badText);
  await page.setInputFiles('#csv-input', badPath);
  await page.locator('#data-error:not([hidden])').waitFor({ timeout: 30000 });
  assert.equal(await page.textContent('#data-error'), expected);
  // A ragged row (no column in the message) is moved to its file line too.
  const ragged = text.split('\r\n');
  ragged[5000] = '1;2';
  try { cascal.parseCsv(ragged.join('\r\n'), { name: 'blocks-ragged.csv' }); } catch (e) { expected = e.message; }
  writeFileSync(`${artifacts}blocks-ragged.csv`, ragged.join('\r\n'));
  await page.setInputFiles('#csv-input', `${artifacts}blocks-ragged.csv`);
  await page.waitForFunction(() => /blocks-ragged/.test(document.getElementById('data-error').textContent), null, { timeout: 30000 });
  assert.equal(await page.textContent('#data-error'), expected);
  console.log(`# large-file error lines match Node: ${expected}`);
  assert.deepEqual(errors, []);
  await context.close();
});

// The 2-DOF CPA demo from the single file, with N1 = 1600 and a short optimizer run (the
// default optimizer takes minutes per axis on this machine): the page's numbers equal the
// same simulateCpa, fitCascade(cpaPreset) (= fitCpa) and fitCpaLookup calls in Node, and the cascade beats the raw reading.
test('CPA demo (N1 = 1600) from file:// matches fitCascade(cpaPreset) and fitCpaLookup in Node', async () => {
  const { context, page, errors } = await openPage(browser, { height: 1100 });
  const spec = { seed: 0, teeth: 4, n1: 1600, propagation: 'none', form: 'product', optimize: { restarts: 0, maxIter: 3 } };
  await page.goto(singleFileUrl(`#demo=cpa&n1=${spec.n1}&restarts=0&maxIter=3`));
  await page.locator('#status-cancel:not([hidden])').waitFor();
  assert.equal(await page.locator('#cpa-run').isDisabled(), true, 'the run button is disabled while the job runs');
  const t0 = performance.now();
  // The progress bar's values as the two workers report (the sum of both axes' fractions of 1).
  await page.evaluate(() => {
    const el = document.getElementById('status-progress');
    window.__cpaProgress = [];
    new MutationObserver(() => { const v = [el.value, el.max], l = window.__cpaProgress.at(-1); if (el.hasAttribute('value') && !(l && l[0] === v[0] && l[1] === v[1])) window.__cpaProgress.push(v); }).observe(el, { attributes: true });
  });
  // The two axes fit at once, one worker each (besides the page's quick-call worker).
  await until(() => page.workers().length === 3, () => `${page.workers().length} workers while the CPA job runs, expected 3`);
  // The main thread stays free while the worker fits: a timer still fires on time.
  const lag = await page.evaluate(() => new Promise((res) => { const a = performance.now(); setTimeout(() => res(performance.now() - a - 200), 200); }));
  assert.ok(lag < 150, `timer late by ${lag} ms while fitting`);
  await waitReady(page, 'done', 900000);
  await page.locator('[data-k="x-uncalibrated-held"]').waitFor();
  const shown = await page.evaluate(() => Object.fromEntries([...document.querySelectorAll('[data-k][data-raw]')].filter((e) => /^(z|x)-/.test(e.dataset.k)).map((e) => [e.dataset.k, e.dataset.raw])));
  const hyper = await page.evaluate(() => Object.fromEntries([...document.querySelectorAll('[data-hyper]')].map((e) => [e.dataset.hyper, Number(e.dataset.raw)])));
  console.log(`# CPA in the browser (N1 = ${spec.n1}, ${JSON.stringify(spec.optimize)}): fit z ${Number(shown['z-cascade-seconds']).toFixed(2)} s, x ${Number(shown['x-cascade-seconds']).toFixed(2)} s; job ${((performance.now() - t0) / 1000).toFixed(1)} s after start`);
  await shot(page, 'cpa-demo');
  await shotEl(page, '#cpa-sweep-az-z', 'cpa-sweep-az-z');
  const sim = cascal.simulateCpa({ seed: spec.seed, teeth: spec.teeth, n1: spec.n1 });
  const rms = (a, b) => { let s = 0; for (let i = 0; i < a.length; i++) s += (a[i] - b[i]) ** 2; return Math.sqrt(s / a.length); };
  const col = (p, i) => Float64Array.from({ length: p.data.length / 2 }, (_, r) => p.data[r * 2 + i]);
  const close = (a, b, what) => assert.ok(Math.abs(a - b) <= 1e-9 * Math.abs(b), `${what}: page ${a} vs Node ${b}`);
  for (const [axis, name] of [[0, 'z'], [1, 'x']]) {
    const stage0 = { input: sim.stage0.ptb, target: col(sim.stage0.theodolite, axis) };
    const stage1 = { input: sim.stage1.cpa, reference: sim.stage1.ptb };
    const preset = cascal.cpaPreset({ axis, teeth: spec.teeth, form: spec.form });
    const cal = cascal.fitCascade({ ...preset, propagation: spec.propagation, cvFolds: 5, stages: preset.stages.map((s, k) => ({ ...s, optimize: { ...(s.optimize || {}), ...spec.optimize }, ...(k ? stage1 : stage0) })) });
    const report = cal.report();
    // fitCpa with the page's settings is the same cascade, bit for bit (one preset rule)
    const viaFitCpa = cascal.fitCpa({ stage0, stage1, axis, teeth: spec.teeth, form: spec.form, propagation: spec.propagation, optimize: spec.optimize, cvFolds: 5 });
    assert.deepEqual(viaFitCpa.predict(sim.heldOut.cpa, {}).mean, cal.predict(sim.heldOut.cpa, {}).mean, `${name}: fitCpa equals fitCascade(cpaPreset) with the page's settings`);
    viaFitCpa.free();
    const lut = cascal.fitCpaLookup({ stage0, stage1, axis });
    const tTrain = col(sim.stage1.truth, axis), tHeld = col(sim.heldOut.truth, axis);
    const want = {
      'cascade-train': rms(cal.predict(sim.stage1.cpa, {}).mean, tTrain), 'cascade-held': rms(cal.predict(sim.heldOut.cpa, {}).mean, tHeld),
      'lookup-train': rms(lut.predict(sim.stage1.cpa).mean, tTrain), 'lookup-held': rms(lut.predict(sim.heldOut.cpa).mean, tHeld),
      'uncalibrated-train': rms(col(sim.stage1.cpa, axis), tTrain), 'uncalibrated-held': rms(col(sim.heldOut.cpa, axis), tHeld),
    };
    for (const [k, v] of Object.entries(want)) close(Number(shown[`${name}-${k}`]), v, `${name} ${k}`);
    assert.equal(shown[`${name}-cascade-engine`], report.stages[1].engine);
    assert.equal(Number(shown[`${name}-cascade-features`]), report.stages[1].features);
    close(Number(shown[`${name}-cascade-cv`]), report.stages[1].crossValidation.rms, `${name} cascade CV`);
    // Honest uncertainty: the held-out truth inside the 99 % band of the predicted variance.
    const held = cal.predict(sim.heldOut.cpa, {});
    let inside = 0;
    for (let i = 0; i < tHeld.length; i++) if (Math.abs(held.mean[i] - tHeld[i]) <= 2.5758293035489004 * Math.sqrt(Math.max(0, held.variance[i]))) inside++;
    // (one point may sit on the band's edge: page and Node means agree to 1e-9, not bitwise)
    assert.ok(Math.abs(Number(shown[`${name}-cascade-coverage`]) - inside / tHeld.length) <= 1 / tHeld.length + 1e-12, `${name} coverage: page ${shown[`${name}-cascade-coverage`]} vs Node ${inside / tHeld.length}`);
    assert.equal(await page.locator(`[data-k="${name}-cascade-overconfident"]`).count(), inside / tHeld.length < 0.95 ? 1 : 0, `${name} over-confidence note`);
    console.log(`# CPA ${name}: 99 % band holds the held-out truth at ${(100 * inside / tHeld.length).toFixed(1)} %`);
    assert.equal(Number(shown[`${name}-cascade-rank`]), report.stages[1].propagatedRank);
    const s1 = cal.stage(1), s0 = cal.stage(0);
    close(hyper[`${name}:stage1.noiseVariance`], s1.noise().variance, `${name} stage-1 noise`);
    close(hyper[`${name}:stage0.logMarginalLikelihood`], s0.logMarginalLikelihood(), `${name} stage-0 LML`);
    close(hyper[`${name}:stage1.logMarginalLikelihood`], s1.logMarginalLikelihood(), `${name} stage-1 LML`);
    s0.free(); s1.free();
    assert.ok(want['cascade-held'] < want['uncalibrated-held'], `${name}: cascade held-out RMS ${want['cascade-held']} vs uncalibrated ${want['uncalibrated-held']}`);
    // The warning appears exactly where held-out RMS > 1.3 × training RMS.
    for (const m of ['cascade', 'lookup', 'uncalibrated']) {
      const warned = await page.locator(`[data-k="${name}-${m}-warning"]`).count();
      assert.equal(warned, Number(shown[`${name}-${m}-held`]) > 1.3 * Number(shown[`${name}-${m}-train`]) ? 1 : 0, `${name} ${m} warning`);
    }
    console.log(`# CPA ${name}: held-out RMS cascade ${want['cascade-held'].toExponential(3)}, lookup ${want['lookup-held'].toExponential(3)}, uncalibrated ${want['uncalibrated-held'].toExponential(3)} rad; train cascade ${want['cascade-train'].toExponential(3)}`);
    cal.free(); lut.free();
  }
  assert.equal(await page.locator('#cpa-results .plot canvas').count() >= 6, true, 'four sweeps and two heatmaps drawn');
  assert.equal(await page.locator('#cpa-run').isDisabled(), false, 'the run button is enabled again');
  const prog = await page.evaluate(() => window.__cpaProgress);
  assert.ok(prog.length >= 2 && prog.every(([v, m], i) => m === 2 && (i === 0 || v >= prog[i - 1][0])) && prog.at(-1)[0] === 2, `progress over both workers rises to 2 of 2: ${JSON.stringify(prog)}`);
  await until(() => page.workers().length === 1, () => `${page.workers().length} workers after the CPA job, expected 1 (its two are terminated)`);
  // All the columns of the results table fit in its card at 1280 px (no horizontal scroll).
  const table = await page.$eval('#cpa-results .wide', (w) => ({ client: w.clientWidth, scroll: w.scrollWidth, right: w.querySelector('tr').lastElementChild.getBoundingClientRect().right, box: w.getBoundingClientRect().right }));
  assert.ok(table.scroll <= table.client && table.right <= table.box + 0.5, `CPA table ${table.scroll} px wide in ${table.client} px`);
  // The study is part of the session: export, open in a fresh page, identical numbers (every
  // data-raw of the table, the hyperparameters and the plots' drawn ranges), no re-fit.
  const numbers = (p) => p.evaluate(() => Object.fromEntries([...document.querySelectorAll('#cpa-results [data-k][data-raw], #cpa-results [data-hyper]')].map((e) => [e.dataset.k || e.dataset.hyper, e.dataset.raw])));
  const ranges = (p) => p.evaluate(() => [...document.querySelectorAll('#cpa-results .plot')].map((e) => [e.dataset.total, e.dataset.ymin, e.dataset.ymax].join(' ')));
  const want = await numbers(page), wantRanges = await ranges(page);
  assert.ok(Object.keys(want).length > 40, `${Object.keys(want).length} numbers`);
  await page.waitForFunction(() => { const a = window.cascalApp.autosave; return a.armed && !a.pending && a.saves > 0; }, null, { timeout: 30000 });
  await page.click('#nav a[data-view=export]');
  const [dl] = await Promise.all([page.waitForEvent('download'), page.click('#save-session')]);
  const sessionPath = `${artifacts}session-cpa.json`;
  await dl.saveAs(sessionPath);
  console.log(`# CPA session file (N1 = ${spec.n1}): ${(statSync(sessionPath).size / 1048576).toFixed(2)} MB`);
  const fresh = await openPage(browser, { height: 1100 });
  await fresh.page.goto(singleFileUrl('#view=export'));
  await waitReady(fresh.page);
  await fresh.page.setInputFiles('#open-session', sessionPath);
  await fresh.page.waitForFunction(() => window.cascalApp.state.cpaResult !== null);
  await fresh.page.click('#nav a[data-view=cpa]');
  await fresh.page.locator('#cpa-results .plot canvas').nth(5).waitFor();
  assert.deepEqual(await numbers(fresh.page), want, 'numbers after export and import');
  assert.deepEqual(await ranges(fresh.page), wantRanges, 'plots after export and import');
  assert.equal(await fresh.page.inputValue('#cpa-n1'), String(spec.n1), 'the settings come back too');
  await shot(fresh.page, 'cpa-session-reopened');
  assert.deepEqual(fresh.errors, []);
  await fresh.context.close();
  // The IndexedDB autosave holds it too: reload, Restore, identical numbers.
  await page.reload();
  await waitReady(page);
  await page.locator('#banner:not([hidden])').waitFor();
  assert.match(await page.textContent('#banner'), /a CPA study/);
  await page.click('#autosave-restore');
  await page.waitForFunction(() => window.cascalApp.state.cpaResult !== null);
  await page.click('#nav a[data-view=cpa]');
  await page.locator('#cpa-results .plot canvas').nth(5).waitFor();
  assert.deepEqual(await numbers(page), want, 'numbers after autosave and restore');
  assert.deepEqual(errors, []);
  await context.close();
});

// The two CPA axes run in two workers at once: Cancel terminates both, and a fit that fails
// (a tooth count over the core's limit) fails on its axis, names it
// and terminates the other; both times the previous study stays on screen, number for number.
test('CPA: Cancel terminates both axis workers; a failed fit names its axis and keeps the previous study', async () => {
  const { context, page, errors } = await openPage(browser, { height: 1100 });
  await page.goto(singleFileUrl('#demo=cpa&n1=100&restarts=0&maxIter=3'));
  await waitReady(page, 'done', 300000);
  await page.locator('[data-k="x-uncalibrated-held"]').waitFor();
  const numbers = () => page.evaluate(() => Object.fromEntries([...document.querySelectorAll('#cpa-results [data-k][data-raw], #cpa-results [data-hyper]')].map((e) => [e.dataset.k || e.dataset.hyper, e.dataset.raw])));
  const study = () => page.evaluate(() => JSON.stringify(window.cascalApp.state.cpaResult, (_k, v) => (ArrayBuffer.isView(v) ? Array.from(v) : v)));
  const want = await numbers(), wantStudy = await study();
  assert.ok(Object.keys(want).length > 40);
  await until(() => page.workers().length === 1, () => `${page.workers().length} workers after the study, expected 1`);
  // Cancel while both axes fit (N1 = 6400, the default optimizer: seconds per axis).
  await page.fill('#cpa-n1', '6400');
  await page.click('#cpa-run');
  await page.locator('#status-cancel:not([hidden])').waitFor();
  await until(() => page.workers().length === 3, () => `${page.workers().length} workers while fitting, expected 3`);
  await page.click('#status-cancel');
  await page.waitForFunction(() => /cancelled/.test(document.getElementById('status-text').textContent));
  await until(() => page.workers().length === 1, () => `${page.workers().length} workers after Cancel, expected 1 (both axis workers terminated)`);
  assert.equal((await page.textContent('#cpa-error')).trim(), 'cancelled');
  assert.deepEqual(await numbers(), want, 'cancelled: the previous study stays');
  assert.equal(await study(), wantStudy);
  assert.equal(await page.locator('#cpa-run').isDisabled(), false, 'the run button is enabled after Cancel');
  // A failed fit: the error of the axis that failed first, prefixed with its name (a tooth
  // count over the core's limit, rejected in each axis's worker; Node gives the message).
  let message = null;
  try { cascal.simulateCpa({ seed: 0, teeth: 10001, n1: 100 }); } catch (e) { message = e.message; }
  assert.ok(message, 'simulateCpa rejects 10001 teeth in Node too');
  const expected = ['z', 'x'].map((a) => `axis ${a}: ${message}`);
  await page.fill('#cpa-n1', '100');
  await page.fill('#cpa-teeth', '10001');
  await page.click('#cpa-run');
  await page.waitForFunction(() => document.getElementById('status-text').dataset.kind === 'error', null, { timeout: 60000 });
  const shown = (await page.textContent('#cpa-error')).trim();
  assert.ok(expected.includes(shown), `error shown: ${shown}; expected one of ${JSON.stringify(expected)}`);
  assert.ok((await page.textContent('#status-text')).endsWith(shown), 'the status bar says the same');
  await until(() => page.workers().length === 1, () => `${page.workers().length} workers after the failure, expected 1`);
  assert.deepEqual(await numbers(), want, 'failed: the previous study stays');
  assert.equal(await study(), wantStudy);
  assert.equal(await page.locator('#cpa-run').isDisabled(), false, 'the run button is enabled after the failure');
  await shot(page, 'cpa-failed-previous-kept');
  assert.deepEqual(errors, []);
  await context.close();
});

// The served page (module workers whose blob: source imports web/src/worker.js) runs the two
// axis workers too, and gives the single file's numbers.
test('CPA from the served page: two axis workers, the numbers of the single file', async () => {
  const hash = '#demo=cpa&n1=100&restarts=0&maxIter=3';
  const got = [];
  for (const url of [singleFileUrl(hash), `http://127.0.0.1:${server.port}/web/index.html${hash}`]) {
    const { context, page, errors } = await openPage(browser);
    let most = 0;
    page.on('worker', () => { most = Math.max(most, page.workers().length); });
    await page.goto(url);
    await waitReady(page, 'done', 300000);
    await page.locator('[data-k="x-uncalibrated-held"]').waitFor();
    got.push(await page.evaluate(() => Object.fromEntries([...document.querySelectorAll('#cpa-results [data-k][data-raw], #cpa-results [data-hyper]')].filter((e) => !/seconds$/.test(e.dataset.k || '')).map((e) => [e.dataset.k || e.dataset.hyper, e.dataset.raw]))));
    assert.equal(most, 3, `${url}: the quick-call worker and two CPA workers`);
    assert.deepEqual(errors, []);
    await context.close();
  }
  assert.ok(Object.keys(got[0]).length > 40);
  assert.deepEqual(got[1], got[0], 'served = single file');
});
