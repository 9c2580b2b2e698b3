// A long calibration sweep in the page (the single file, file://, headless Chromium): a
// 1e5-row CSV of a rotary encoder against its reference is loaded, a Matérn stage fitted in
// the worker (auto picks the state-space engine, its starts on a subset of the rows) with
// progress shown, the fit's numbers
// equal the Node API's on the same request, the calibration plots thin for drawing only,
// and Cancel during a refit leaves the previous fit in place with the page usable.
// Run: node --test tests/browser/sweep.test.mjs
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { launch, openPage, openReadingStage, artifacts } from './helpers.mjs';
import * as cascal from '../../pkg/cascal.node.js';
import { defaultThreads } from '../../pkg/cascal.starts.js';

const N = 100_000;
// readings of a sweep over one turn with a 3-per-rev and a 40-per-rev error (rad) and 2 µrad
// of uniform reading noise, the reference angle with 1 µrad; the readings are not equally
// spaced
let seed = 12345;
const uniform = () => { seed = (Math.imul(seed, 1103515245) + 12345) >>> 0; return seed / 2 ** 32 - 0.5; };
const theta = Array.from({ length: N }, (_, k) => (2 * Math.PI * k) / N);
const reading = theta.map((t) => t + 2e-4 * Math.sin(3 * t + 0.4) + 5e-5 * Math.sin(40 * t) + 4e-6 * uniform());
const reference = theta.map((t) => t + 2e-6 * uniform());
const KERNEL = { type: 'matern52', variance: 1e-8, lengthscale: 0.3 };

test('a 1e5-row sweep calibrates in the Data → Fit flow on the state-space engine', async () => {
  const browser = await launch();
  try {
    const { page, errors } = await openPage(browser, { height: 1400 });
    await openReadingStage(page, 'encoder-sweep.csv', reading, reference, KERNEL);
    await page.evaluate(() => {
      const q = (k) => document.querySelector(`[data-k=${k}]`);
      Object.entries({ nv: '1e-12', nlo: '', nhi: '' }).forEach(([k, v]) => { q(k).value = v; });
      q('nhi').dispatchEvent(new Event('change'));
    });
    await page.waitForFunction(() => window.cascalApp.state.stages[0].noise.variance === 1e-12);
    const stage = await page.evaluate(() => JSON.parse(JSON.stringify(window.cascalApp.state.stages[0])));

    await page.click('#nav a[data-view=fit]');
    const started = Date.now();
    await page.click('#fit-all');
    // progress while the worker fits
    await page.locator('#status-cancel').waitFor({ state: 'visible', timeout: 10000 });
    // a sweep this long runs its starts on a subset in one worker (defaultThreads: the
    // workers would each repeat the fit's set-up, which costs more than the subset's starts)
    const cores = defaultThreads(await page.evaluate(() => navigator.hardwareConcurrency), N);
    assert.equal(cores, 1);
    const label = await page.locator('#status-text').textContent();
    assert.doesNotMatch(label, /starts on \d+ workers/, label);
    await page.waitForTimeout(2500);
    await page.screenshot({ path: `${artifacts}sweep-fitting.png` });
    const fitCard = page.locator('#fit-cards section').first();
    await fitCard.locator('[data-k=lml]').waitFor({ timeout: 240000 });
    const seconds = (Date.now() - started) / 1000;
    assert.equal(await fitCard.locator('[data-k=engine]').getAttribute('data-raw'), 'statespace');
    const lml = Number(await fitCard.locator('[data-k=lml]').getAttribute('data-raw'));

    // the same fit through the Node API
    const nodeStarted = Date.now();
    const model = cascal.fitCascade({ stages: [{ input: reading, target: reference, kernel: stage.kernel, mean: { type: 'input', dim: 0 }, noise: stage.noise, optimize: stage.optimize }], threads: 1 }).stage(0);
    const nodeSeconds = (Date.now() - nodeStarted) / 1000;
    assert.equal(model.report().engine.name, 'statespace');
    // the starts ran on every 10th reading, their optimum refined on all (the table says so)
    assert.deepEqual(model.report().optimizer.subsample, { rows: 10000, total: N, stride: 10, random: false, starts: model.report().optimizer.subsample.starts, rejected: false });
    assert.match(await fitCard.locator('[data-k=starts-box]').textContent(), /on 10000 of 100000 rows[\s\S]*subset/);
    await fitCard.locator('[data-k=starts-box] summary').click();
    await fitCard.screenshot({ path: `${artifacts}sweep-fit-starts.png` });
    assert.equal(lml, model.logMarginalLikelihood());

    // the calibration view draws the sweep thinned, and says so
    await page.click('#nav a[data-view=calibration]');
    await page.locator('#plot-residual [data-k=decimated]').waitFor({ timeout: 60000 });
    const note = await page.locator('#plot-residual [data-k=decimated]').textContent();
    assert.match(note, new RegExp(`of ${N} points`), note);
    const shown = Number(await page.locator('#plot-residual').getAttribute('data-shown'));
    assert.ok(shown > 0 && shown < 20000, `${shown} points drawn`);
    await page.screenshot({ path: `${artifacts}sweep-calibration.png`, fullPage: true });

    // Cancel a refit: the previous fit stays, the page keeps working
    await page.click('#nav a[data-view=fit]');
    await page.click('#fit-all');
    await page.locator('#status-cancel').waitFor({ state: 'visible', timeout: 10000 });
    await page.click('#status-cancel');
    await page.waitForFunction(() => /cancelled/.test(document.querySelector('#status-text')?.textContent ?? ''), null, { timeout: 30000 });
    const kept = await page.evaluate(() => window.cascalApp.state.fits[window.cascalApp.state.stages[0].id]?.report?.logMarginalLikelihood);
    assert.equal(kept, lml, 'the previous fit is kept');
    assert.deepEqual(errors, []);
    // the page's fit (starts on `workers` workers) against the same fit on one thread in Node
    console.log(JSON.stringify({ rows: N, workers: cores, pageFitSeconds: +seconds.toFixed(1), nodeOneThreadSeconds: +nodeSeconds.toFixed(1), drawn: shown }));
  } finally {
    await browser.close();
  }
});
