// A new user's 2-DOF bench calibration in the page (the single file, file://, headless
// Chromium): the two CSVs in the documented column names (made from simulateCpa by
// make_user_csvs.mjs) are uploaded, their roles recognised and the stages chained by name,
// one cascade per output axis fitted in two workers with progress, both axes' calibration
// drawn with the 99 % band; each axis's cascade file is saved and reopened and gives
// identical predictions (numbers, also against Cascade.fromJSON in Node); the CPA view
// fits the loaded files too; and a stage the dense engine cannot hold is refused before
// the fit, with the engine's message.
// Run: node --test tests/browser/user_csv.test.mjs
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync, writeFileSync } from 'node:fs';
import * as cascal from '../../pkg/cascal.js';
import { launch, openPage, singleFileUrl, waitReady, artifacts } from './helpers.mjs';
import { makeUserCsvs } from './make_user_csvs.mjs';

cascal.initSync({ module: readFileSync(new URL('../../pkg/cascal_bg.wasm', import.meta.url)) });

let browser, csvs;
before(async () => {
  browser = await launch();
  csvs = makeUserCsvs();
});
after(async () => { await browser?.close(); });

const shot = (page, name) => page.screenshot({ path: `${artifacts}${name}.png`, fullPage: true });
// The view scrolls inside its own pane: a tall viewport shows all of it in one picture.
async function shotTall(page, name, height = 2600) {
  const size = page.viewportSize();
  await page.setViewportSize({ width: size.width, height });
  await new Promise((r) => setTimeout(r, 300)); // plots re-lay out
  await page.screenshot({ path: `${artifacts}${name}.png` });
  await page.setViewportSize(size);
}
async function until(cond, what, ms = 30000) {
  const end = Date.now() + ms;
  while (!(await cond())) {
    if (Date.now() > end) throw new Error(typeof what === 'function' ? what() : what);
    await new Promise((r) => setTimeout(r, 50));
  }
}
const same = (a, b) => a.length === b.length && Array.from(a).every((v, i) => Object.is(v, b[i]));

// Opens the single file, uploads both CSVs through the file input, waits for both cards.
export async function uploadUserCsvs(page, files) {
  await page.goto(singleFileUrl('#view=data'));
  await waitReady(page, 'done');
  await page.setInputFiles('#csv-input', [files.bench, files.device]);
  await page.waitForFunction(() => document.querySelectorAll('#datasets [data-stage]').length === 2, null, { timeout: 30000 });
}

const roles = (page, k) => page.$eval(`#datasets [data-stage="${k}"]`, (el) => ({
  in0: el.querySelector('[data-role=in0]').value, in1: el.querySelector('[data-role=in1]').value,
  t0: el.querySelector('[data-role=t0]').value, t1: el.querySelector('[data-role=t1]').value,
  chain: el.querySelector('[data-k=chain]')?.textContent || el.querySelector('[data-k=axes]')?.textContent,
}));

// The requests the page fits, rebuilt in Node from the same CSV texts: per axis the core's
// cpaPreset with the files' columns.
function nodeCascade(axis, propagation = 'none') {
  const b = cascal.parseCsv(csvs.benchText, { name: 'bench.csv' }), d = cascal.parseCsv(csvs.deviceText, { name: 'device.csv' });
  const pts = (t, names) => { const n = t.data[names[0]].length, data = new Float64Array(2 * n); for (let i = 0; i < n; i++) { data[2 * i] = t.data[names[0]][i]; data[2 * i + 1] = t.data[names[1]][i]; } return { data, dims: 2 }; };
  const p = cascal.cpaPreset({ axis });
  const data = [{ input: pts(b, ['ptb_z', 'ptb_x']), target: b.data[axis === 0 ? 'theo_z' : 'theo_x'] }, { input: pts(d, ['cpa_z', 'cpa_x']), reference: pts(d, ['ptb_z', 'ptb_x']) }];
  return { request: { ...p, propagation, stages: p.stages.map((s, k) => ({ ...s, ...data[k] })) }, xq: data[1].input };
}

test('user CSVs: roles recognised and chained, both axes calibrated with bands, cascade files reopen to identical predictions', async () => {
  const { page, errors } = await openPage(browser, { height: 1000 });
  await uploadUserCsvs(page, csvs);
  assert.deepEqual(await roles(page, 0).then(({ chain, ...r }) => r), { in0: 'ptb_z', in1: 'ptb_x', t0: 'theo_z', t1: 'theo_x' });
  const r1 = await roles(page, 1);
  assert.deepEqual({ ...r1, chain: undefined }, { in0: 'cpa_z', in1: 'cpa_x', t0: 'ptb_z', t1: 'ptb_x', chain: undefined });
  assert.match(r1.chain, /chained/);
  const st = await page.evaluate(() => window.cascalApp.state.stages.map((s) => ({ inputs: s.inputs, targets: s.targets, preset: s.preset })));
  assert.deepEqual(st.map((s) => s.targets), [['theo_z', 'theo_x'], ['ptb_z', 'ptb_x']]);
  assert.deepEqual(st.map((s) => s.preset), ['cpa-cascade', 'cpa-cascade'], 'the 2-DOF chain takes the core\'s cpaPreset');
  await shotTall(page, 'user-csv-data', 1800);

  await page.click('#nav a[data-view=fit]');
  // progress: the status bar reports the engine's evaluations (and the time left) while fitting
  const progress = [];
  await page.exposeFunction('__progress', (t) => progress.push(t));
  await page.evaluate(() => new MutationObserver(() => window.__progress(document.getElementById('status-text').textContent)).observe(document.getElementById('status-text'), { childList: true, characterData: true, subtree: true }));
  // Cancel terminates both axis workers (the page keeps its quick-call worker), nothing is kept.
  await page.click('#fit-cascade');
  await page.locator('#status-cancel:not([hidden])').waitFor();
  await until(() => page.workers().length === 3, () => `${page.workers().length} workers while both axes fit, expected 3`);
  await page.click('#status-cancel');
  await page.waitForFunction(() => /cancelled/.test(document.getElementById('status-text').textContent));
  await until(() => page.workers().length === 1, () => `${page.workers().length} workers after Cancel, expected 1`);
  assert.equal(await page.evaluate(() => window.cascalApp.state.cascade), null);
  progress.length = 0;
  await page.click('#fit-cascade');
  await page.waitForFunction(() => document.querySelectorAll('#baselines tr[data-axis]').length >= 2 && document.querySelectorAll('.calib-plot[data-axis] canvas').length >= 4, null, { timeout: 300000 });
  assert.ok(progress.some((t) => /axis z: .*evaluation \d+ of ~\d+/.test(t) && /axis x: /.test(t)), `progress of both axes shown: ${progress.slice(-3).join(' | ')}`);
  assert.ok(progress.some((t) => /≈ \d+ s left/.test(t)), `the time left shown: ${progress.slice(-3).join(' | ')}`);
  console.log(`# progress shown: ${progress.filter((t) => /left/.test(t)).slice(-1)[0]}`);
  const shown = await page.evaluate(() => window.cascalApp.state.cascade.axes.map((a) => ({ name: a.name, methods: a.methods.map((m) => ({ propagation: m.propagation, mean: Array.from(m.mean), variance: m.variance && Array.from(m.variance), file: m.file })), bandMin: Math.min(...[...document.querySelectorAll(`.calib-plot[data-axis="${a.name}"]`)].map((e) => Number(e.dataset.bandMin))) })));
  assert.deepEqual(shown.map((a) => a.name), ['z', 'x']);
  for (const [axis, a] of shown.entries()) {
    assert.ok(a.bandMin > 0, `axis ${a.name}: a 99 % band is drawn`);
    const { request, xq } = nodeCascade(axis);
    const c = cascal.fitCascade(request);
    const p = c.predict(xq, {});
    assert.ok(same(p.mean, a.methods[0].mean), `axis ${a.name}: the page's cascade mean equals fitCascade in Node`);
    assert.ok(same(p.variance, a.methods[0].variance), `axis ${a.name}: variance equals Node`);
    // the file the page saves reopens in Node to the same predictions
    const back = cascal.Cascade.fromJSON(a.methods[0].file).predict(xq, {});
    assert.ok(same(back.mean, p.mean) && same(back.variance, p.variance), `axis ${a.name}: Cascade.fromJSON(file) predicts identically`);
    c.free();
  }
  await shotTall(page, 'user-csv-fit');
  // Each stage alone (Fit all stages): the 6400-row stage goes to the Fourier engine.
  await page.click('#fit-all');
  await page.waitForFunction(() => document.querySelectorAll('#fit-cards [data-k=engine]').length === 2 && !document.body.dataset.busy, null, { timeout: 120000 });
  assert.deepEqual(await page.$$eval('#fit-cards [data-k=engine]', (els) => els.map((e) => e.dataset.raw)), ['dense', 'fourier']);
  assert.ok(progress.some((t) => /^Fitting stage 1 .*evaluation \d+ of ~\d+/.test(t)), `a single stage's fit shows its evaluations: ${progress.filter((t) => /^Fitting stage 1/.test(t)).slice(-2).join(' | ')}`);

  // Export each axis's cascade file, reopen it through the page's Open…, compare numbers.
  await page.click('#nav a[data-view=export]');
  for (const a of [0, 1]) {
    const id = `fit-${a}-0`;
    const [download] = await Promise.all([page.waitForEvent('download'), page.click(`[data-cfile="${id}"]`)]);
    const path = `${artifacts}${download.suggestedFilename()}`;
    await download.saveAs(path);
    assert.equal(readFileSync(path, 'utf8'), shown[a].methods[0].file, 'the saved file is the model file');
    await page.setInputFiles(`[data-copen="${id}"]`, path);
    await page.waitForFunction((i) => document.querySelector(`[data-model-file="${i}"] [data-k=reopened]`)?.dataset.identical !== '', id, { timeout: 60000 });
    const r = await page.$eval(`[data-model-file="${id}"] [data-k=reopened]`, (e) => ({ ...e.dataset }));
    assert.equal(r.identical, 'true', `axis ${a}: reopened predictions identical (max |Δ mean| ${r.maxMean}, |Δ variance| ${r.maxVariance})`);
  }
  await shot(page, 'user-csv-export');
  assert.deepEqual(errors, []);
  await page.context().close();
});

test('user CSVs in the CPA view (loaded data): both axes fitted in two workers, bands drawn', async () => {
  const { page, errors } = await openPage(browser, { height: 1000 });
  await uploadUserCsvs(page, csvs);
  await page.click('#nav a[data-view=cpa]');
  assert.equal(await page.$eval('#cpa-source', (e) => e.value), 'loaded');
  await page.click('#cpa-run');
  await page.waitForFunction(() => document.querySelector('[data-k="x-cascade-correction"]') && document.querySelectorAll('#cpa-results .calib-plot canvas').length >= 4, null, { timeout: 300000 });
  const r = await page.evaluate(() => window.cascalApp.state.cpaResult.axes.map((a) => ({ mean: Array.from(a.cascade.trainMean), variance: Array.from(a.cascade.trainVariance) })));
  for (const [axis, a] of r.entries()) {
    const { request, xq } = nodeCascade(axis);
    const c = cascal.fitCascade(request);
    const p = c.predict(xq, {});
    assert.ok(same(p.mean, a.mean) && same(p.variance, a.variance), `axis ${axis}: CPA view on loaded data equals fitCascade(cpaPreset) in Node`);
    c.free();
  }
  await shotTall(page, 'user-csv-cpa-view');
  assert.deepEqual(errors, []);
  await page.context().close();
});

test('a stage too big for the dense engine is refused before the fit, with the engine\'s message', async () => {
  const { page, errors } = await openPage(browser);
  await page.goto(singleFileUrl('#view=data'));
  await waitReady(page, 'done');
  // 1-D bench data of 40 000 rows, fitted with the dense engine forced (Model view)
  const n = 40000, lines = ['y2,y3'];
  for (let i = 0; i < n; i++) { const x = (2 * Math.PI * i) / n; lines.push(`${x},${x + 1e-3 * Math.sin(x)}`); }
  const path = `${artifacts}big_dense.csv`;
  writeFileSync(path, lines.join('\n') + '\n');
  await page.setInputFiles('#csv-input', path);
  await page.waitForFunction(() => document.querySelectorAll('#datasets [data-stage]').length === 1, null, { timeout: 30000 });
  await page.click('#nav a[data-view=model]');
  await page.selectOption('[data-k=engine]', 'dense');
  await page.click('#nav a[data-view=fit]');
  await page.evaluate(() => { window.__busy = false; new MutationObserver(() => { if (document.body.dataset.busy) window.__busy = true; }).observe(document.body, { attributes: true }); });
  await page.click('[data-fit]');
  await page.waitForSelector('[data-k=fit-error]', { timeout: 30000 });
  const msg = await page.$eval('[data-k=fit-error]', (e) => e.textContent);
  assert.match(msg, /not started/);
  // the same pre-flight in Node, with the page's stage settings
  const stage = await page.evaluate(() => { const s = window.cascalApp.state.stages[0]; return { kernel: s.kernel, noise: s.noise, optimize: s.optimize }; });
  const x = Float64Array.from({ length: n }, (_, i) => (2 * Math.PI * i) / n);
  const est = cascal.estimateCascade({ stages: [{ input: x, target: x.map((v) => v + 1e-3 * Math.sin(v)), ...stage, mean: { type: 'input', dim: 0 }, engine: 'dense' }] });
  assert.equal(est.ok, false);
  assert.ok(msg.includes(est.stages[0].message), `the page shows the engine's message: ${msg}`);
  assert.equal(await page.evaluate(() => window.__busy), false, 'no fit job was started');
  await shot(page, 'user-csv-refused');
  assert.deepEqual(errors, []);
  await page.context().close();
});
