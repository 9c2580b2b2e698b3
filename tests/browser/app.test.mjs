// The web page in a real browser (Debian's Chromium, headless, via playwright-core): the
// single file from file://, the served page, CSV upload + mapping + fit against the Node API,
// malformed CSV, session/model round trips, cancel, long tasks, time to interactive, embedding,
// and the request log. Screenshots of each view go to tests/browser/artifacts/.
// Run: node --test tests/browser/   (after `npm ci` in web/ and `apt-get install chromium`)
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync, writeFileSync, statSync } from 'node:fs';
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
  await card.locator('[data-role=target]').selectOption(target);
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
  const m = cascal.GpModel.fit({ x: t.data.y2, y: t.data.y3, kernel: req.kernel, mean: { type: 'input', dim: 0 }, noise: req.noise, optimize: req.optimize });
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
  const m = cascal.GpModel.fit({ x: tab.data.encoder_deg, y: tab.data.reference_deg, kernel, mean: { type: 'input', dim: 0 },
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
  for (const [method, J] of shown.slice(0, 2)) {
    const c = cascal.fitCascade({ stages, propagation: method });
    assert.equal(J, rmsTo(c.predict(d.truth.y1, {}).mean, d.truth.y3), `J of ${method}`);
  }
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
  assert.equal(diagJ, rmsTo(cascal.fitCascade({ stages, propagation: 'diagonal' }).predict(d.truth.y1, {}).mean, d.truth.y3));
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
  const m = cascal.GpModel.fit({ x: t.data.a, y: t.data.b, kernel: stage.kernel, mean: { type: 'input', dim: 0 }, noise: stage.noise, optimize: stage.optimize });
  assert.equal(r.lml, m.logMarginalLikelihood());
  await shot(page, 'embed-inline-data');
  await context.close();
});
