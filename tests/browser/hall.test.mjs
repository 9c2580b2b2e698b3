// The single file from file:// in Chromium: what the page opens on with no hash (the bench
// demo, fitted, under the open-CSV prompt; a stored autosave is offered first), and the Hall
// view (thesis App. C): Lissajous figures, the decoded angle, the ellipse numbers against the
// Node API, and the decoded angle sent on as a stage input. Screenshots go to artifacts/.
// Run: node --test tests/browser/hall.test.mjs   (after `npm ci` in web/)
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { writeFileSync } from 'node:fs';
import * as cascal from '../../pkg/cascal.node.js';
import { launch, openPage, singleFileUrl, waitReady, artifacts } from './helpers.mjs';

let browser;
before(async () => { browser = await launch(); });
after(async () => { await browser?.close(); });

const local = (u) => /^(file|blob|data):/.test(u);
const shotEl = (page, sel, name) => page.locator(sel).screenshot({ path: `${artifacts}${name}.png` });
const near = (a, b, tol) => Math.abs(a - b) <= tol * Math.max(1, Math.abs(b));

// Raw Hall channels of `turns` rotor turns with N teeth: offsets, unequal amplitudes, a phase
// error and a per-tooth harmonic; `ref` the true rotor angle.
function hallCsv({ n = 1200, teeth = 5, withRef = true, sep = ',', eol = '\n' } = {}) {
  const lines = [withRef ? ['d1', 'd2', 'ref'].join(sep) : ['d1', 'd2'].join(sep)];
  const ref = ['ref'];
  for (let i = 0; i < n; i++) {
    const phi = (2 * Math.PI * i) / n;
    const psi = teeth * phi + 0.02 * Math.sin(2 * teeth * phi);
    const d1 = 0.1 + 1.3 * Math.sin(psi + 0.05), d2 = -0.05 + 0.8 * Math.cos(psi);
    lines.push((withRef ? [d1, d2, phi] : [d1, d2]).join(sep));
    ref.push(String(phi));
  }
  return { text: lines.join(eol) + eol, ref: ref.join('\n') + '\n' };
}

test('no hash: the bench demo, fitted and plotted under the open-CSV prompt, no network, not autosaved; the first file replaces it; a stored session is offered first', async () => {
  const { context, page, requests, errors } = await openPage(browser);
  await page.goto(singleFileUrl());
  await waitReady(page);
  await page.locator('#datasets .plot canvas').waitFor();
  assert.equal(await page.locator('#start-prompt').isVisible(), true, 'the open-CSV prompt');
  assert.match(await page.textContent('#start-prompt'), /Open your CSV/);
  // The prompt is above the demo's plot.
  const [promptBox, plotBox] = [await page.locator('#start-prompt').boundingBox(), await page.locator('#datasets .plot').boundingBox()];
  assert.ok(promptBox.y < plotBox.y);
  const st = await page.evaluate(() => ({ view: window.cascalApp.state.view, ds: window.cascalApp.state.datasets.map((d) => d.name), stages: window.cascalApp.state.stages.map((s) => s.id), fits: Object.keys(window.cascalApp.state.fits), saves: window.cascalApp.autosave.saves }));
  assert.equal(st.view, 'data');
  assert.deepEqual(st.ds, ['bench_vs_reference.csv']);
  assert.deepEqual(st.fits, st.stages, 'the demo stage is fitted');
  await page.waitForTimeout(800); // past the autosave delay
  assert.equal(await page.evaluate(() => window.cascalApp.autosave.saves), 0, 'the start-up demo is not autosaved');
  await shotEl(page, '#view', 'hall-start-page');
  assert.deepEqual(requests.filter((u) => !local(u)), [], 'no network request');

  // A first file that does not open leaves the demo; the user's own file replaces it (it is
  // not chained to it as a later stage).
  writeFileSync(`${artifacts}bad.csv`, 'y2,y3\n0,1\n1,x\n');
  await page.setInputFiles('#csv-input', `${artifacts}bad.csv`);
  await page.locator('#data-error:not([hidden])').waitFor();
  assert.match(await page.textContent('#data-error'), /bad\.csv/);
  assert.deepEqual(await page.evaluate(() => window.cascalApp.state.datasets.map((d) => d.name)), ['bench_vs_reference.csv']);
  assert.equal(await page.locator('#start-prompt').isVisible(), true);
  await page.locator('#datasets .plot canvas').waitFor();
  const path = `${artifacts}own.csv`;
  writeFileSync(path, 'y2,y3\n0,0.001\n1,1.002\n2,2.001\n3,3.003\n4,4.002\n5,5.001\n');
  await page.setInputFiles('#csv-input', path);
  await page.waitForFunction(() => window.cascalApp.state.datasets.map((d) => d.name).join() === 'own.csv');
  assert.equal(await page.locator('#start-prompt').count(), 0);
  assert.equal(await page.evaluate(() => window.cascalApp.state.stages.length), 1);
  await page.waitForFunction(() => window.cascalApp.autosave.saves > 0 && !window.cascalApp.autosave.pending);

  // A returning user: the saved session is offered and nothing else is loaded; Dismiss shows the demo.
  await page.reload();
  await waitReady(page);
  await page.locator('#banner:not([hidden])').waitFor();
  assert.equal(await page.evaluate(() => window.cascalApp.state.datasets.length), 0, 'no demo while the autosave is offered');
  await page.click('#autosave-dismiss');
  await page.waitForFunction(() => window.cascalApp.state.datasets.map((d) => d.name).join() === 'bench_vs_reference.csv' && Object.keys(window.cascalApp.state.fits).length === 1);
  await page.locator('#start-prompt').waitFor();
  // Restore still works after that: the saved session was not overwritten by the demo.
  await page.waitForTimeout(800);
  await page.reload();
  await waitReady(page);
  await page.locator('#banner:not([hidden])').waitFor();
  await page.click('#autosave-restore');
  await page.waitForFunction(() => window.cascalApp.state.datasets.map((d) => d.name).join() === 'own.csv');
  assert.deepEqual(requests.filter((u) => !local(u)), []);
  assert.deepEqual(errors, []);
  await context.close();
});

test('#demo=hall: Lissajous figures, decoded angle, ellipse numbers equal hallEllipse in Node; the angle sent on is a stage input', async () => {
  const { context, page, requests, errors } = await openPage(browser, { width: 1280, height: 1000 });
  await page.goto(singleFileUrl('#demo=hall'));
  await waitReady(page);
  assert.equal(await page.evaluate(() => window.cascalApp.state.view), 'hall');
  for (const sel of ['#hall-liss-raw canvas', '#hall-liss-corr canvas', '#hall-angle canvas', '#hall-signals canvas', '#hall-tooth canvas', '#hall-teeth-mean canvas']) await page.locator(sel).waitFor();
  assert.match(await page.textContent('#hall-numbers [data-k=decoded]'), /φ over 2000 samples/);
  assert.match(await page.textContent('#hall-liss-raw .plot-title'), /Lissajous/);
  assert.equal(await page.inputValue('#hall-teeth'), '4', 'simulateCpa’s default tooth count');
  assert.equal(await page.inputValue('#hall-ref'), 'ref', 'the reference found by name');
  const ds = await page.evaluate(() => { const d = window.cascalApp.state.datasets[0]; return { name: d.name, text: d.text, stages: window.cascalApp.state.stages.length }; });
  assert.equal(ds.stages, 0, 'raw Hall signals are not a stage');
  const t = cascal.parseCsv(ds.text, { name: ds.name });
  const e = cascal.hallEllipse(t.data.d1, t.data.d2);
  const shown = await page.evaluate(() => Object.fromEntries([...document.querySelectorAll('#hall-numbers [data-value]')].map((el) => [el.dataset.k, Number(el.dataset.value)])));
  assert.deepEqual(Object.keys(shown).sort(), Object.keys(e).sort());
  for (const k of Object.keys(e)) assert.ok(near(shown[k], e[k], 1e-12), `${k}: page ${shown[k]}, Node ${e[k]}`);
  // The decoded angle and Figure C.4's statistics are the Node API's too.
  const phi = cascal.hallAngle(t.data.d1, t.data.d2, 4, { correct: true });
  const stats = cascal.hallToothStats(phi, t.data.ref, 4, { bins: 64 });
  const page_ = await page.evaluate(() => { const r = window.cascalApp.lastHall; return { phi: Array.from(r.phiCorrected), rms: r.statsCorrected.rms, mean: r.statsCorrected.mean }; });
  assert.ok(page_.phi.every((v, i) => near(v, phi[i], 1e-12)));
  assert.ok(near(page_.rms, stats.rms, 1e-12));
  assert.deepEqual(page_.mean.map((v) => v === null), stats.mean.map((v) => v === null));
  // The demo's channel errors are recovered (offsets 0.06, −0.04; amplitudes 1.15, 0.9; δ 0.08).
  assert.ok(Math.abs(e.offsetSin - 0.06) < 2e-3 && Math.abs(e.offsetCos + 0.04) < 2e-3 && Math.abs(e.amplitudeSin - 1.15) < 2e-3 && Math.abs(e.amplitudeCos - 0.9) < 2e-3 && Math.abs(e.phase - 0.08) < 2e-3);
  for (const [i, name] of [[1, 'ellipse'], [2, 'lissajous'], [4, 'angle'], [5, 'tooth-error']]) await shotEl(page, `#view section:nth-of-type(${i + 1})`, `hall-${name}`);
  await shotEl(page, '#view section:nth-of-type(1)', 'hall-settings');

  // Send on: hall_phi becomes a column and the input of a stage against ref, with N = 4.
  await page.click('#hall-send');
  await page.locator('#hall-sent [data-k=sent]').waitFor();
  const after_ = await page.evaluate(() => {
    const s = window.cascalApp.state, d = s.datasets[0], tbl = window.cascalApp.ctx.tables.get(d.id);
    return { columns: d.columns, stages: s.stages.map((x) => ({ inputs: x.inputs, targets: x.targets, teeth: x.teeth, meanDim: x.meanDim })), col: Array.from(tbl.data.hall_phi) };
  });
  assert.deepEqual(after_.columns, ['d1', 'd2', 'ref', 'hall_phi']);
  assert.deepEqual(after_.stages, [{ inputs: ['hall_phi'], targets: ['ref'], teeth: 4, meanDim: 0 }]);
  assert.ok(after_.col.every((v, i) => v === page_.phi[i]), 'the column holds the decoded angle exactly');
  // Sending again replaces the column (the uncorrected decoding this time).
  await page.uncheck('#hall-correct');
  await page.click('#hall-send');
  await page.waitForFunction((v) => { const d = window.cascalApp.state.datasets[0]; return d.columns.length === 4 && window.cascalApp.ctx.tables.get(d.id).data.hall_phi[7] !== v; }, page_.phi[7]);
  const raw = cascal.hallAngle(t.data.d1, t.data.d2, 4);
  assert.ok(near(await page.evaluate(() => { const d = window.cascalApp.state.datasets[0]; return window.cascalApp.ctx.tables.get(d.id).data.hall_phi[7]; }), raw[7], 1e-12));
  await page.check('#hall-correct');
  await page.click('#hall-send');
  await page.waitForFunction((v) => { const d = window.cascalApp.state.datasets[0]; return window.cascalApp.ctx.tables.get(d.id).data.hall_phi[7] === v; }, page_.phi[7]);

  // The Data, Model and Fit views use it: the fit's request has hall_phi as x and ref as y
  // with the calibration mean and the encoder preset, and the core's pre-flight
  // (estimateCascade) accepts it.
  await page.click('#hall-sent [data-go=data]');
  assert.equal(await page.inputValue('#datasets [data-role=in0]'), 'hall_phi');
  assert.equal(await page.inputValue('#datasets [data-role=t0]'), 'ref');
  await page.click('#nav a[data-view=model]');
  assert.match(await page.textContent('#stage-cards h2'), /hall_phi → ref/);
  await page.click('#nav a[data-view=fit]');
  assert.match(await page.textContent('#view'), /hall_phi → ref/);
  const req = await page.evaluate(async () => {
    const c = window.cascalApp.ctx, r = c.fitRequest(window.cascalApp.state.stages[0]);
    const refused = await c.preflight([{ stages: [{ input: r.x, target: r.y, kernel: r.kernel, mean: r.mean, noise: r.noise, optimize: r.optimize }] }]);
    return { refused, x: Array.from(r.x), y: Array.from(r.y), mean: r.mean, kernel: r.kernel, preset: window.cascalApp.state.stages[0].preset };
  });
  assert.equal(req.refused, null);
  assert.deepEqual(req.mean, { type: 'input', dim: 0 });
  // the core's one-angle encoder preset: the tooth period 2π/N times the once-per-turn term
  assert.equal(req.preset, 'encoder');
  assert.deepEqual(req.kernel.factors.map((f) => f.period), [Math.PI / 2, 2 * Math.PI]);
  assert.ok(req.x.every((v, i) => v === page_.phi[i]) && req.y.every((v, i) => v === t.data.ref[i]));
  assert.deepEqual(requests.filter((u) => !local(u)), []);
  assert.deepEqual(errors, []);
  await context.close();
});

test('a d1; d2 CSV (CRLF) opened in the Data view opens the Hall view; a reference from a second CSV gives Figure C.4; the file keeps its delimiter and line ends', async () => {
  const { context, page, errors } = await openPage(browser);
  await page.goto(singleFileUrl('#view=data'));
  await waitReady(page);
  const { text, ref } = hallCsv({ withRef: false, sep: ';', eol: '\r\n' });
  writeFileSync(`${artifacts}hall_raw.csv`, text);
  writeFileSync(`${artifacts}hall_ref.csv`, ref);
  await page.setInputFiles('#csv-input', `${artifacts}hall_raw.csv`);
  await page.waitForFunction(() => window.cascalApp.state.view === 'hall');
  await page.locator('#hall-liss-corr canvas').waitFor();
  assert.equal(await page.evaluate(() => window.cascalApp.state.stages.length), 0, 'no stage of d2 on d1');
  assert.match(await page.textContent('#hall-tooth'), /needs a reference angle/);
  await page.fill('#hall-teeth', '5');
  await page.dispatchEvent('#hall-teeth', 'change');
  await page.waitForFunction(() => window.cascalApp.lastHall?.teeth === 5);
  await page.setInputFiles('#hall-ref-input', `${artifacts}hall_ref.csv`);
  await page.locator('#hall-tooth canvas').waitFor();
  assert.equal(await page.inputValue('#hall-ref'), 'ref');
  const ds = await page.evaluate(() => window.cascalApp.state.datasets[0]);
  assert.deepEqual(ds.columns, ['d1', 'd2', 'ref']);
  const t = cascal.parseCsv(ds.text);
  const phi = cascal.hallAngle(t.data.d1, t.data.d2, 5, { correct: true });
  const s = cascal.hallToothStats(phi, t.data.ref, 5);
  assert.ok(near(await page.evaluate(() => window.cascalApp.lastHall.statsCorrected.rms), s.rms, 1e-12));
  // Columns were appended in the file's own format; hall_phi with N = 5 makes a stage.
  assert.ok(ds.text.startsWith('d1;d2;ref\r\n') && !/[^\r]\n/.test(ds.text));
  await page.click('#hall-send');
  await page.locator('#hall-sent [data-k=sent]').waitFor();
  const sent = await page.evaluate(() => ({ d: window.cascalApp.state.datasets[0], s: window.cascalApp.state.stages }));
  assert.deepEqual(sent.d.columns, ['d1', 'd2', 'ref', 'hall_phi']);
  assert.ok(sent.d.text.startsWith('d1;d2;ref;hall_phi\r\n'));
  assert.deepEqual(sent.s.map((x) => [x.inputs, x.targets, x.teeth]), [[['hall_phi'], ['ref'], 5]]);
  // The Data view's card offers the Hall view for it.
  await page.click('#nav a[data-view=data]');
  await page.click('#datasets [data-k=hall-open]');
  assert.equal(await page.evaluate(() => window.cascalApp.state.view), 'hall');
  assert.deepEqual(errors, []);
  await context.close();
});

test('as a later stage the decoded angle chains to the stage above by name (Hall encoder → bench → reference)', async () => {
  const { context, page, errors } = await openPage(browser);
  await page.goto(singleFileUrl('#demo=bench&view=data'));
  await waitReady(page);
  // The bench's reading y2 recorded with the Hall channels (here: the true angle).
  const { text } = hallCsv({ n: 600, teeth: 4 });
  writeFileSync(`${artifacts}hall_bench.csv`, text.replace(/^d1,d2,ref/, 'd1,d2,y2'));
  await page.setInputFiles('#csv-input', `${artifacts}hall_bench.csv`);
  await page.waitForFunction(() => window.cascalApp.state.view === 'hall');
  await page.locator('#hall-liss-raw canvas').waitFor();
  await page.selectOption('#hall-ref', 'y2');
  await page.locator('#hall-tooth canvas').waitFor();
  await page.click('#hall-send');
  await page.locator('#hall-sent [data-k=sent]').waitFor();
  const stages = await page.evaluate(() => window.cascalApp.state.stages.map((s) => ({ inputs: s.inputs, targets: s.targets, chained: s.chained ?? null })));
  assert.deepEqual(stages, [{ inputs: ['y2'], targets: ['y3'], chained: null }, { inputs: ['hall_phi'], targets: ['y2'], chained: true }]);
  assert.match(await page.textContent('#hall-sent'), /stage 1 has input hall_phi → y2/);
  assert.deepEqual(errors, []);
  await context.close();
});
