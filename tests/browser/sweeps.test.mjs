// A record of sweeps in both directions in the page (the single file, file://, headless
// Chromium): the AMCI scope export (tests/fixtures/real/amci_scope_export.csv: metadata block,
// `;`, units in the headers) is opened through the file picker with no editing; its roles are
// recognised by name (Stepper position → reference, Resolver position → sensor, Velocity);
// "Calibrate sweeps (both directions)" finds the two sweeps and calibrates both directions
// with their bands within 5 s of choosing the file; the page's numbers equal the Node API's
// calibrateSweeps on the same columns and options. Screenshot: /tmp/sweeps.png and artifacts/.
// Run: node --test tests/browser/sweeps.test.mjs
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import * as cascal from '../../pkg/cascal.node.js';
import { launch, openPage, singleFileUrl, waitReady, artifacts, repo, raw } from './helpers.mjs';

let browser;
before(async () => { browser = await launch(); });
after(async () => { await browser?.close(); });

const FILE = `${repo}tests/fixtures/real/amci_scope_export.csv`;
const LIMIT_MS = 5000;
const close = (a, b) => Math.abs(a - b) <= 1e-9 * Math.max(Math.abs(a), Math.abs(b));

test('a scope export of sweeps up and down: directions found, both calibrated with bands, the Node API\'s numbers, within 5 s', async () => {
  const { context, page, errors } = await openPage(browser, { height: 1800 });
  await page.goto(singleFileUrl('#view=data'));
  await waitReady(page);
  const t0 = await page.evaluate(() => performance.now());
  await page.setInputFiles('#csv-input', FILE);
  const offer = page.locator('#datasets [data-k=calibrate-sweeps]');
  await offer.waitFor();
  // the roles by name, the time and velocity columns left out of the stage
  const stage = await page.evaluate(() => window.cascalApp.state.stages[0]);
  assert.deepEqual([stage.inputs, stage.target, stage.guessed], [['Resolver position'], 'Stepper position', false]);
  assert.match(await page.locator('#datasets [data-k=sweeps-offer]').textContent(), /velocity column, Velocity: sweeps of Resolver position against Stepper position/);
  await offer.click();
  const result = page.locator('[data-k=sweeps-result]');
  await result.waitFor({ timeout: 60000 });
  await page.locator('[data-k=sweeps-plot] canvas').waitFor();
  const t1 = await page.evaluate(() => performance.now());
  const ms = t1 - t0;
  console.log(`# amci_scope_export.csv (518 rows): file chosen → sweeps calibrated and shown in ${ms.toFixed(0)} ms (limit ${LIMIT_MS} ms)`);

  // directions: two sweeps, one each way; the samples at rest or turning left out
  assert.equal(await raw(page, '[data-k=sweeps]'), 2);
  const used = await raw(page, '[data-k=used]');
  const leftOut = await raw(page, '[data-k=left-out]');
  assert.equal(used + leftOut, 518);
  assert.ok(leftOut > 0, `${leftOut} left out`);
  assert.equal(await page.locator('[data-k=sweeps-plot]').getAttribute('data-directions'), '2');
  // the shown numbers against the Node API on the same columns (radians) and options
  const shown = await page.evaluate(() => {
    const l = window.cascalApp.lastSweeps;
    return { columns: l.columns, options: l.options, variance: l.result.maps.map((m) => Array.from(m.variance)) };
  });
  assert.deepEqual(shown.columns, { reference: 'Stepper position', sensor: 'Resolver position', velocity: 'Velocity', time: 'Time' });
  // both directions carry a band: every variance positive and finite
  for (const v of shown.variance) assert.ok(v.length > 0 && v.every((x) => x > 0 && Number.isFinite(x)), 'a band on each direction');
  const t = cascal.parseCsv(readFileSync(FILE, 'utf8'));
  const cal = cascal.calibrateSweeps({
    reference: t.data['Stepper position'], sensor: t.data['Resolver position'], velocity: t.data.Velocity, time: t.data.Time, ...shown.options,
  });
  const node = cal.report();
  cal.free();
  assert.equal(await page.locator('[data-k=chosen]').getAttribute('data-raw'), node.chosen);
  assert.equal(node.analysis.sweeps.length, 2);
  assert.deepEqual(node.analysis.sweeps.map((s) => s.direction), [1, -1]);
  assert.equal(used, node.used);
  for (const s of node.scores) {
    const row = page.locator(`[data-k=scores] tr[data-model=${s.model}]`);
    const rms = Number(await row.locator('[data-k=cv-rms]').getAttribute('data-raw'));
    const cov = Number(await row.locator('[data-k=coverage]').getAttribute('data-raw'));
    assert.ok(close(rms, s.cvRms), `${s.model}: page CV RMS ${rms}, Node ${s.cvRms}`);
    assert.ok(close(cov, s.cvCoverage99), `${s.model}: page coverage ${cov}, Node ${s.cvCoverage99}`);
  }
  assert.equal(await page.locator('[data-k=scores] tr.chosen').getAttribute('data-model'), node.chosen);
  // the reversal in the file's unit (deg): the Node figures, ≈ 2.4° between the directions
  const b = node.analysis.iso230.bidirectional;
  assert.ok(close(await raw(page, '[data-k=mean-reversal]'), b.meanReversal));
  assert.ok(close(await raw(page, '[data-k=axis-reversal]'), b.axisReversal));
  assert.match(await page.locator('[data-k=mean-reversal]').textContent(), /deg$/);
  const deg = Math.abs(b.meanReversal) * 180 / Math.PI;
  assert.ok(deg > 1.5 && deg < 3.5, `mean reversal ${deg}°`);
  await page.screenshot({ path: '/tmp/sweeps.png', fullPage: true });
  await page.screenshot({ path: `${artifacts}sweeps.png`, fullPage: true });
  assert.deepEqual(errors, []);
  assert.ok(ms <= LIMIT_MS, `file chosen → result shown took ${ms.toFixed(0)} ms (limit ${LIMIT_MS} ms)`);
  await context.close();
});
