// The Fit view's starts table on a likelihood with two optima (se + se on a slow drift plus a
// fast ripple: a slow and a fast term, the terms in either role, and 0.08 nats below one fast
// term alone, however its variance is split): every start listed, the best optimum in use, and
// Use on the other one moves the stage there without a refit — the same model as
// atOptimum(1) through the Node API, and the Calibration view follows.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { launch, openPage, openReadingStage, artifacts } from './helpers.mjs';
import * as cascal from '../../pkg/cascal.node.js';

const N = 80;
const x = Array.from({ length: N }, (_, k) => k / (N - 1));
// a reading x with an error of two scales (rad); the reference is the truth
const truth = x.map((t, k) => t + 1e-3 * (Math.sin(2 * Math.PI * 0.7 * t) + 0.3 * Math.sin(2 * Math.PI * 9 * t) + 0.01 * Math.sin(1234.567 * k)));
const KERNEL = { type: 'sum', terms: [{ type: 'se', variance: 1e-6, lengthscale: 0.3 }, { type: 'se', variance: 1e-7, lengthscale: 0.03 }] };

test('Fit view: the starts table, and Use moves a stage to another optimum', async () => {
  const browser = await launch();
  try {
    const { page, errors } = await openPage(browser, { height: 1200 });
    await openReadingStage(page, 'two-scale.csv', x, truth, KERNEL);
    // Model view: 8 restarts, σn² 1e-10 learned with bounds from the data
    await page.evaluate(() => {
      const q = (k) => document.querySelector(`[data-k=${k}]`);
      Object.entries({ nv: '1e-10', nlo: '', nhi: '', restarts: '8', seed: '1' }).forEach(([k, v]) => { q(k).value = v; });
      q('seed').dispatchEvent(new Event('change'));
    });
    await page.waitForFunction(() => window.cascalApp.state.stages[0].optimize.restarts === 8);
    const stage = await page.evaluate(() => JSON.parse(JSON.stringify(window.cascalApp.state.stages[0])));
    assert.deepEqual(stage.kernel, KERNEL);
    assert.equal(stage.optimize.restarts, 8);
    assert.equal(stage.noise.bounds, undefined, 'empty noise bounds leave them to the data');

    await page.click('#nav a[data-view=fit]');
    await page.click('#fit-all');
    const fitCard = page.locator('#fit-cards section').first();
    await fitCard.locator('[data-k=lml]').waitFor({ timeout: 120000 });
    await fitCard.locator('[data-k=starts-box] summary').click();
    await fitCard.locator('[data-k=in-use]').waitFor();
    const rows = await fitCard.locator('[data-k=starts] tr').count();
    assert.equal(rows, 9, 'the initial start and 8 restarts');
    const before = Number(await fitCard.locator('[data-k=lml]').getAttribute('data-raw'));

    // the same fit through the Node API, then its optimum 2 (index 1)
    const model = cascal.fitCascade({ stages: [{ input: x, target: truth, kernel: stage.kernel, mean: { type: 'input', dim: 0 }, noise: stage.noise, optimize: stage.optimize }] }).stage(0);
    assert.equal(before, model.logMarginalLikelihood());
    const optima = model.report().optimizer.optima;
    assert.ok(optima.length >= 2, `${optima.length} optima`);
    // the |∇| column: each start's projected gradient where it stopped, to 2 digits
    const shown = await fitCard.locator('[data-k=starts] tr td:nth-child(5)').allTextContents();
    const starts = model.report().optimizer.starts;
    assert.equal(shown.length, starts.length);
    shown.forEach((t, i) => {
      const g = starts[i].projectedGradient;
      assert.ok(g >= 0 && Math.abs(Number(t) - g) <= 0.05 * g, `start ${i}: shown ${t}, reported ${g}`);
    });
    const other = model.atOptimum(1);

    const etaBefore = await page.evaluate(() => window.cascalApp.state.fits[window.cascalApp.state.stages[0].id].residual.slice(0, 5));
    await fitCard.locator('[data-optimum="1"]').click();
    const after = page.locator('#fit-cards section').first();
    await after.locator('[data-k=optimum][data-raw="1"]').waitFor({ timeout: 60000 });
    await after.locator('[data-path]').first().waitFor();
    assert.equal(Number(await after.locator('[data-k=lml]').getAttribute('data-raw')), other.logMarginalLikelihood());
    assert.match(await after.locator('[data-k=warnings]').textContent(), /not its best/);
    const hyper = await after.evaluate((el) => Object.fromEntries([...el.querySelectorAll('[data-path]')].map((e) => [e.dataset.path, Number(e.dataset.raw)])));
    const k = other.kernel();
    assert.equal(hyper['terms[0].lengthscale'], k.terms[0].lengthscale);
    assert.equal(hyper['terms[1].lengthscale'], k.terms[1].lengthscale);
    const fit = await page.evaluate(() => window.cascalApp.state.fits[window.cascalApp.state.stages[0].id]);
    assert.equal(fit.report.optimum, 1);
    assert.notDeepEqual(fit.residual.slice(0, 5), etaBefore, 'the residuals follow the optimum');
    // the best optimum's row offers it back
    await after.locator('[data-k=starts-box] summary').click();
    await after.locator('[data-optimum="0"]').waitFor();

    // the Calibration view draws the stage at its new optimum
    await page.click('#nav a[data-view=calibration]');
    await page.locator('#plot-eta canvas').waitFor();
    await page.screenshot({ path: `${artifacts}optima-calibration.png` });
    assert.deepEqual(errors, []);
  } finally {
    await browser.close();
  }
});

test('Model view: the state-space engine fits a Matérn stage, as fitCascade does in Node', async () => {
  const browser = await launch();
  try {
    const { page, errors } = await openPage(browser, { height: 1000 });
    await openReadingStage(page, 'two-scale-ss.csv', x, truth, { type: 'matern52', variance: 1e-6, lengthscale: 0.1 });
    await page.locator('[data-k=engine]').first().selectOption('statespace');
    await page.waitForFunction(() => window.cascalApp.state.stages[0].engine === 'statespace');
    const stage = await page.evaluate(() => JSON.parse(JSON.stringify(window.cascalApp.state.stages[0])));
    await page.click('#nav a[data-view=fit]');
    await page.click('#fit-all');
    const fitCard = page.locator('#fit-cards section').first();
    await fitCard.locator('[data-k=lml]').waitFor({ timeout: 120000 });
    assert.equal(await fitCard.locator('[data-k=engine]').getAttribute('data-raw'), 'statespace');
    const model = cascal.fitCascade({ stages: [{ input: x, target: truth, kernel: stage.kernel, mean: { type: 'input', dim: 0 }, noise: stage.noise, optimize: stage.optimize, engine: 'statespace' }] }).stage(0);
    assert.equal(model.engine, 'statespace');
    assert.equal(Number(await fitCard.locator('[data-k=lml]').getAttribute('data-raw')), model.logMarginalLikelihood());
    assert.deepEqual(errors, []);
  } finally {
    await browser.close();
  }
});

test('Model view: "auto" restarts, as fitCascade runs them in Node', async () => {
  const browser = await launch();
  try {
    const { page, errors } = await openPage(browser, { height: 1000 });
    await openReadingStage(page, 'two-scale-auto.csv', x, truth, KERNEL);
    const model = page.locator('#stage-cards section').first();
    assert.equal(await model.locator('[data-k=agree]').isVisible(), false, 'agree only shows for auto');
    const set = (fields) => page.evaluate((f) => {
      const q = (k) => document.querySelector(`#stage-cards [data-k=${k}]`);
      Object.entries(f).forEach(([k, v]) => { q(k).value = v; });
      q('restarts').dispatchEvent(new Event('change'));
    }, fields);
    // a word that is neither a count nor auto: named, and the stage keeps its settings
    const kept = await page.evaluate(() => window.cascalApp.state.stages[0].optimize);
    await set({ restarts: 'many' });
    assert.match(await model.locator('[data-k=error]').textContent(), /restarts: expected a whole number ≥ 0 or auto, found "many"/);
    assert.deepEqual(await page.evaluate(() => window.cascalApp.state.stages[0].optimize), kept);
    await set({ restarts: 'auto', agree: '0' });
    assert.match(await model.locator('[data-k=error]').textContent(), /agree: expected a whole number ≥ 1, found "0"/);
    await set({ nv: '1e-10', nlo: '', nhi: '', restarts: 'auto', agree: '2', maxRestarts: '6', seed: '1' });
    await page.waitForFunction(() => window.cascalApp.state.stages[0].optimize.restarts === 'auto');
    assert.equal(await model.locator('[data-k=error]').textContent(), '');
    assert.equal(await model.locator('[data-k=agree]').isVisible(), true);
    const stage = await page.evaluate(() => JSON.parse(JSON.stringify(window.cascalApp.state.stages[0])));
    assert.deepEqual({ ...stage.optimize }, { restarts: 'auto', agree: 2, maxRestarts: 6, maxIter: stage.optimize.maxIter, seed: 1 });

    await page.click('#nav a[data-view=fit]');
    await page.click('#fit-all');
    const fitCard = page.locator('#fit-cards section').first();
    await fitCard.locator('[data-k=lml]').waitFor({ timeout: 120000 });
    const node = cascal.fitCascade({ stages: [{ input: x, target: truth, kernel: stage.kernel, mean: { type: 'input', dim: 0 }, noise: stage.noise, optimize: stage.optimize }] }).stage(0);
    const report = node.report().optimizer;
    assert.match(report.stop, /^auto: /);
    assert.equal(Number(await fitCard.locator('[data-k=lml]').getAttribute('data-raw')), node.logMarginalLikelihood());
    await fitCard.locator('[data-k=starts-box] summary').click();
    assert.equal(await fitCard.locator('[data-k=starts] tr').count(), report.starts.length, 'the starts auto made');
    assert.ok(report.starts.length <= 7);
    assert.match(await fitCard.locator('[data-k=starts-box] summary').textContent(), new RegExp(report.stop.replace(/[()]/g, '.')));
    await page.screenshot({ path: `${artifacts}optima-auto.png` });
    assert.deepEqual(errors, []);
  } finally {
    await browser.close();
  }
});
