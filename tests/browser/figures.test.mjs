// The thesis figures the page draws beside its tables, checked number for number against the
// Node API: the PTB stage's η̂_θ along the CPA sweeps (panel (a) of Figures 4.14–4.15, stage 0
// of the page's own cascade), the η / η̂ error surfaces of §4.5.4, the optical gains of Figure
// 4.7 (zero where the thesis says), the inverse model queried as in Figure 4.11, and a firmware
// correction exported from a fitted cascade (CPA view and Fit view). Screenshots of each go
// to /tmp/fig-*.png. Run: node --test tests/browser/figures.test.mjs (after building pkg/).
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import * as cascal from '../../pkg/cascal.js';
import { launch, openPage, singleFileUrl, waitReady, artifacts } from './helpers.mjs';
import { makeUserCsvs } from './make_user_csvs.mjs';

cascal.initSync({ module: readFileSync(new URL('../../pkg/cascal_bg.wasm', import.meta.url)) });

let browser;
before(async () => { browser = await launch(); });
after(async () => { await browser?.close(); });

const shotEl = (page, sel, name) => page.locator(sel).screenshot({ path: `/tmp/fig-${name}.png` });
const Z99 = 2.5758293035489004;
const UNIT = { rad: 1, mrad: 1e-3, urad: 1e-6, deg: Math.PI / 180, arcsec: Math.PI / 648000 };
const col = (p, k) => Float64Array.from({ length: p.data.length / p.dims }, (_, r) => p.data[r * p.dims + k]);
const circ = (v) => Math.abs(((((v + Math.PI) % (2 * Math.PI)) + 2 * Math.PI) % (2 * Math.PI)) - Math.PI);
const close = (a, b, tol, what) => assert.ok(Math.abs(a - b) <= tol * Math.max(1, Math.abs(b)), `${what}: ${a} vs ${b}`);
const plotRange = (page, sel) => page.$eval(sel, (e) => [Number(e.dataset.ymin), Number(e.dataset.ymax), Number(e.dataset.points)]);

test('CPA: panel (a) is stage 0 of the cascade, the surfaces are η̂, η and their difference; a correction exported from the CPA cascade evaluates to its mean', async () => {
  const spec = { seed: 0, teeth: 4, n1: 100, restarts: 0, maxIter: 3 };
  const { context, page, errors } = await openPage(browser, { height: 1100 });
  await page.goto(singleFileUrl(`#demo=cpa&n1=${spec.n1}&restarts=0&maxIter=3`));
  await page.waitForFunction(() => window.cascalApp.state.cpaResult !== null, null, { timeout: 60000 });
  await page.locator('#cpa-heat-x canvas').waitFor();
  await page.locator('#cpa-ptb-diag-x canvas').waitFor();
  const eu = await page.evaluate(() => window.cascalApp.state.display.errorUnit);
  const u = (v) => v / UNIT[eu];
  const r = await page.evaluate(() => JSON.parse(JSON.stringify(window.cascalApp.state.cpaResult, (_k, v) => (ArrayBuffer.isView(v) ? Array.from(v) : v))));
  // Node: the same simulation, and stage 0 of the page's own cascade file predicted at the
  // held-out cells' PTB readings.
  const sim = cascal.simulateCpa({ seed: spec.seed, teeth: spec.teeth, n1: spec.n1 });
  const m = Math.round(Math.sqrt(r.nHeld));
  const t = sim.heldOut.truth.data;
  let best = 0;
  for (let ix = 0; ix < m; ix++) if (circ(t[ix * 2 + 1] - Math.PI) < circ(t[best * 2 + 1] - Math.PI)) best = ix;
  const thetaX = t[best * 2 + 1];
  const rows = { az: Array.from({ length: m }, (_, iz) => iz * m + best), diag: Array.from({ length: m }, (_, k) => k * m + k) };
  const off = { az: (tz, tx) => circ(tx - thetaX), diag: (tz, tx) => circ(tz - tx) / Math.SQRT2 };
  for (const a of r.axes) {
    const name = ['z', 'x'][a.axis];
    const cal = cascal.Cascade.fromJSON(a.cascade.file);
    const s0 = cal.stage(0);
    const p0 = s0.predict(sim.heldOut.ptb, {});
    const ptb = col(sim.heldOut.ptb, a.axis), truth = col(sim.heldOut.truth, a.axis), cpa = col(sim.heldOut.cpa, a.axis);
    assert.deepEqual(a.stage0.held.mean, Array.from(p0.mean), `${name}: the page's stage-0 mean is stage 0 of its cascade`);
    assert.deepEqual(a.stage0.held.variance, Array.from(p0.variance), `${name}: the page's stage-0 variance`);
    // D2 is the simulation's stage-0 data set: PTB readings and the theodolite's reading.
    assert.deepEqual(a.stage0.input.data, Array.from(sim.stage0.ptb.data));
    assert.deepEqual(a.stage0.target, Array.from(sim.stage0.theodolite.data.filter((_, i) => i % 2 === a.axis)));
    for (const sweep of ['az', 'diag']) {
      // panel (a): band η̂_θ ± 2.576 σ_0, truth η_θ and the D2 points on/near the line
      const ys = [];
      for (const i of rows[sweep]) {
        const eta = p0.mean[i] - ptb[i], h = Z99 * Math.sqrt(Math.max(0, p0.variance[i]));
        ys.push(u(eta - h), u(eta + h), u(truth[i] - ptb[i]));
      }
      const d = [];
      for (let i = 0; i < sim.stage0.ptb.data.length / 2; i++) d.push(off[sweep](sim.stage0.ptb.data[2 * i], sim.stage0.ptb.data[2 * i + 1]));
      const dmin = Math.min(...d);
      let near = 0;
      d.forEach((v, i) => { if (v <= dmin + 0.02) { near++; ys.push(u(a.stage0.target[i] - sim.stage0.ptb.data[2 * i + a.axis])); } });
      const [ymin, ymax, points] = await plotRange(page, `#cpa-ptb-${sweep}-${name}`);
      close(ymin, Math.min(...ys), 1e-12, `${name} ${sweep} panel (a) lower end`);
      close(ymax, Math.max(...ys), 1e-12, `${name} ${sweep} panel (a) upper end`);
      assert.equal(points, near, `${name} ${sweep}: D2 points near the line`);
      assert.ok(near >= (sweep === 'diag' ? Math.round(Math.sqrt(sim.stage0.ptb.data.length / 2)) : 1), `${name} ${sweep}: ${near} D2 points`);
      if (sweep === 'diag') assert.ok(dmin < 0.02, 'the diagonal sweep runs through the D2 grid\'s diagonal');
      // panel (b): η̂_φ = f̂(φ) − φ of the cascade with its band, the truth η_φ, the lookup table
      const yb = [];
      for (const i of rows[sweep]) {
        const eta = a.cascade.heldMean[i] - cpa[i], h = Z99 * Math.sqrt(Math.max(0, a.cascade.heldVariance[i]));
        yb.push(u(eta - h), u(eta + h), u(truth[i] - cpa[i]), u(a.lookup.heldMean[i] - cpa[i]));
      }
      const [bmin, bmax] = await plotRange(page, `#cpa-sweep-${sweep}-${name}`);
      close(bmin, Math.min(...yb), 1e-12, `${name} ${sweep} panel (b) lower end`);
      close(bmax, Math.max(...yb), 1e-12, `${name} ${sweep} panel (b) upper end`);
    }
    // the surfaces: m × m, every cell finite, colour range = the Node values' range
    const s1 = cal.predict(sim.heldOut.cpa, {});
    const want = {
      'ptb-est': (i) => p0.mean[i] - ptb[i], 'ptb-true': (i) => truth[i] - ptb[i], 'ptb-diff': (i) => p0.mean[i] - truth[i],
      'cpa-est': (i) => s1.mean[i] - cpa[i], 'cpa-true': (i) => truth[i] - cpa[i], '': (i) => s1.mean[i] - truth[i],
    };
    const values = Object.fromEntries(Object.entries(want).map(([k, f]) => [k, Array.from({ length: m * m }, (_, i) => u(f(i)))]));
    for (const [k, v] of Object.entries(values)) {
      const sel = k ? `#cpa-heat-${name}-${k}` : `#cpa-heat-${name}`;
      const h = await page.$eval(sel, (e) => ({ ...e.dataset }));
      assert.deepEqual([Number(h.nx), Number(h.ny), Number(h.finite)], [m, m, m * m], `${sel} dimensions`);
      close(Number(h.zmin), Math.min(...v), 1e-12, `${sel} min`);
      close(Number(h.zmax), Math.max(...v), 1e-12, `${sel} max`);
      // an estimate and its truth share the colour bar
      const pair = k.endsWith('-est') || k.endsWith('-true') ? [...values[k.replace(/-(est|true)$/, '-est')], ...values[k.replace(/-(est|true)$/, '-true')]] : v;
      close(Number(h.barMin), Math.min(...pair), 1e-12, `${sel} colour bar min`);
      close(Number(h.barMax), Math.max(...pair), 1e-12, `${sel} colour bar max`);
    }
    s0.free(); cal.free();
  }
  await page.waitForTimeout(300);
  await shotEl(page, '#cpa-ptb-az-z', 'cpa-ptb-az-z');
  await shotEl(page, '#cpa-ptb-az-z >> xpath=..', 'cpa-panels-az-z');
  await shotEl(page, '#cpa-ptb-diag-z >> xpath=..', 'cpa-panels-diag-z');
  await shotEl(page, '#cpa-heat-z >> xpath=..', 'cpa-surfaces-z');

  // Export view: the CPA cascade of axis z as a firmware correction; the trigonometric
  // polynomial evaluated here equals the cascade's mean at held-out CPA readings.
  await page.click('#nav a[data-view=export]');
  const options = await page.$$eval('#fw-stage option', (os) => os.map((o) => o.value));
  assert.ok(options.includes('file:cpa-z-cascade') && options.includes('file:cpa-x-cascade'), `correction sources ${options}`);
  await page.selectOption('#fw-stage', 'file:cpa-z-cascade');
  const [dl] = await Promise.all([page.waitForEvent('download', { timeout: 60000 }), page.click('#fw-go')]);
  const path = `${artifacts}figures-cpa-correction.json`;
  await dl.saveAs(path);
  const c = JSON.parse(readFileSync(path, 'utf8'));
  assert.equal(c.kind, 'trig');
  assert.deepEqual(c.mean, { type: 'input', dim: 0 });
  const cal = cascal.Cascade.fromJSON(r.axes[0].cascade.file);
  const q = sim.heldOut.cpa;
  const mean = cal.predict(q, {}).mean;
  const tol = c.maxDeviation.bound + 1e-12;
  for (let i = 0; i < mean.length; i += 7) {
    const x = [q.data[2 * i], q.data[2 * i + 1]];
    let f = x[0];
    c.terms.frequencies.forEach((fk, k) => { const w = 2 * Math.PI * (fk[0] * x[0] + fk[1] * x[1]); f += c.terms.cos[k] * Math.cos(w) + c.terms.sin[k] * Math.sin(w); });
    assert.ok(Math.abs(f - mean[i]) <= tol, `correction at row ${i}: ${f} vs the cascade's mean ${mean[i]} (bound ${tol})`);
  }
  assert.match(await page.textContent('#fw-result'), /trigonometric polynomial, \d+ terms/);
  cal.free();
  assert.deepEqual(errors, []);
  await context.close();
});

test('CPA on loaded files: panel (a) is stage 0 along the sweeps of the CPA readings; the η̂ surfaces on a 40 × 40 grid', async () => {
  const files = makeUserCsvs(undefined, { n1: 400 });
  const { context, page, errors } = await openPage(browser, { height: 1100 });
  await page.goto(singleFileUrl('#view=data'));
  await waitReady(page, 'done');
  await page.setInputFiles('#csv-input', [files.bench, files.device]);
  await page.waitForFunction(() => document.querySelectorAll('#datasets [data-stage]').length === 2, null, { timeout: 30000 });
  await page.click('#nav a[data-view=cpa]');
  assert.equal(await page.$eval('#cpa-source', (e) => e.value), 'loaded');
  await page.click('#cpa-run');
  await page.waitForFunction(() => window.cascalApp.state.cpaResult !== null, null, { timeout: 60000 });
  await page.locator('#cpa-heat-x-cpa-est canvas').waitFor();
  await page.locator('#cpa-ptb-x-1 canvas').waitFor();
  const eu = await page.evaluate(() => window.cascalApp.state.display.errorUnit);
  const u = (v) => v / UNIT[eu];
  const r = await page.evaluate(() => JSON.parse(JSON.stringify(window.cascalApp.state.cpaResult, (_k, v) => (ArrayBuffer.isView(v) ? Array.from(v) : v))));
  const rows = readFileSync(files.device, 'utf8').trim().split('\n').slice(1).map((l) => l.split(',').map(Number));
  const range = (k) => [Math.min(...rows.map((x) => x[k])), Math.max(...rows.map((x) => x[k]))];
  const n = 40, [a0, a1] = range(0), [b0, b1] = range(1);
  const gx = Array.from({ length: n }, (_, i) => a0 + ((a1 - a0) * i) / (n - 1)), gy = Array.from({ length: n }, (_, i) => b0 + ((b1 - b0) * i) / (n - 1));
  const grid = { data: new Float64Array(2 * n * n), dims: 2 };
  for (let q = 0; q < n; q++) for (let c = 0; c < n; c++) { grid.data[2 * (q * n + c)] = gx[c]; grid.data[2 * (q * n + c) + 1] = gy[q]; }
  for (const a of r.axes) {
    const name = ['z', 'x'][a.axis];
    const cal = cascal.Cascade.fromJSON(a.cascade.file);
    const s0 = cal.stage(0);
    for (const [k, sw] of r.sweeps.entries()) {
      const q = { data: new Float64Array(2 * sw.xs.length), dims: 2 };
      sw.xs.forEach((x, i) => { q.data[2 * i + sw.along] = x; q.data[2 * i + 1 - sw.along] = sw.fixed; });
      const p = s0.predict(q, {});
      assert.deepEqual(a.stage0.sweeps[k].mean, Array.from(p.mean), `${name} sweep ${k}: stage 0 of the cascade`);
      const own = (i) => (sw.along === a.axis ? sw.xs[i] : sw.fixed);
      const ys = [];
      sw.xs.forEach((_, i) => { const e = p.mean[i] - own(i), h = Z99 * Math.sqrt(Math.max(0, p.variance[i])); ys.push(u(e - h), u(e + h)); });
      const inp = a.stage0.input.data, d = [];
      for (let i = 0; i < a.stage0.target.length; i++) d.push(circ(inp[2 * i + 1 - sw.along] - sw.fixed));
      const dmin = Math.min(...d);
      let near = 0;
      d.forEach((v, i) => { if (v <= dmin + 0.02) { near++; ys.push(u(a.stage0.target[i] - inp[2 * i + a.axis])); } });
      const [ymin, ymax, points] = await plotRange(page, `#cpa-ptb-${name}-${sw.along}`);
      close(ymin, Math.min(...ys), 1e-12, `${name} sweep ${k} panel (a) lower end`);
      close(ymax, Math.max(...ys), 1e-12, `${name} sweep ${k} panel (a) upper end`);
      assert.equal(points, near);
    }
    const own = (i) => grid.data[2 * i + a.axis];
    for (const [k, mean] of [['ptb-est', s0.predict(grid, {}).mean], ['cpa-est', cal.predict(grid, {}).mean]]) {
      const v = Array.from(mean, (m, i) => u(m - own(i)));
      const h = await page.$eval(`#cpa-heat-${name}-${k}`, (e) => ({ ...e.dataset }));
      assert.deepEqual([Number(h.nx), Number(h.ny), Number(h.finite)], [n, n, n * n]);
      close(Number(h.zmin), Math.min(...v), 1e-12, `${name} ${k} min`);
      close(Number(h.zmax), Math.max(...v), 1e-12, `${name} ${k} max`);
    }
    s0.free(); cal.free();
  }
  await page.waitForTimeout(300);
  await shotEl(page, '#cpa-ptb-z-0 >> xpath=..', 'cpa-loaded-panels-z');
  await shotEl(page, '#cpa-heat-z-ptb-est >> xpath=..', 'cpa-loaded-surfaces-z');
  assert.deepEqual(errors, []);
  await context.close();
});

test('Fit view cascade: the correction exported from it is exportCorrection of its model file in Node', async () => {
  const { context, page, errors } = await openPage(browser);
  await page.goto(singleFileUrl('#demo=case2.1&view=fit'));
  await waitReady(page);
  await page.click('#fit-cascade');
  await page.locator('table.baselines').waitFor({ timeout: 60000 });
  await page.click('#nav a[data-view=export]');
  const files = await page.evaluate(() => window.cascalApp.state.cascade.axes[0].methods.map((m) => m.file));
  await page.selectOption('#fw-stage', 'file:fit-0-0');
  await page.selectOption('#fw-kind', 'table');
  await page.fill('#fw-value', '64');
  await page.selectOption('#fw-interp', 'linear');
  const [dl] = await Promise.all([page.waitForEvent('download', { timeout: 60000 }), page.click('#fw-go')]);
  const path = `${artifacts}figures-fit-cascade-correction.json`;
  await dl.saveAs(path);
  const shown = JSON.parse(readFileSync(path, 'utf8'));
  const cal = cascal.Cascade.fromJSON(files[0]);
  const node = cascal.exportCorrection(cal, { kind: 'table', points: 64, interpolation: 'linear', prefix: 'cascal' }).correction;
  assert.deepEqual(shown, node);
  cal.free();
  assert.deepEqual(errors, []);
  await context.close();
});

test('Kinematics: the gains of Figure 4.7 are opticalGain, zero where the thesis says; Figure 4.11 is F̂ and the true inverse at the queried rows', async () => {
  const { context, page, errors } = await openPage(browser, { height: 1100 });
  await page.goto(singleFileUrl('#view=kinematics'));
  await waitReady(page);
  await page.locator('#kin-gains canvas').nth(3).waitFor({ timeout: 30000 });
  const g = cascal.opsDefaultGeometry();
  const panels = await page.evaluate(() => window.cascalApp.lastKinematics.gains);
  assert.deepEqual(panels.map((p) => p.phiX), [0, 0.5, 1, 1.5].map((k) => k * Math.PI));
  for (const p of panels) for (const i of [0, 9, 18, 36, 54, 61, 72]) {
    const want = cascal.opticalGain(g, [p.phiZ[i], p.phiX]);
    assert.deepEqual([p.g11[i], p.g12[i], p.g21[i], p.g22[i], p.det[i]], [want.G[0][0], want.G[0][1], want.G[1][0], want.G[1][1], want.det], `G at (${p.phiZ[i]}, ${p.phiX})`);
  }
  // φz* = 3π/2, φx* = π/2 (thesis §4.3.3): three of the four gains vanish; det = 0 along
  // φx* = π/2 and 3π/2, and not at φx* = 0, π.
  const sing = panels[1], k = 54;
  assert.ok(Math.abs(sing.phiZ[k] - 1.5 * Math.PI) < 1e-12);
  const gs = [sing.g11[k], sing.g12[k], sing.g21[k], sing.g22[k]].map(Math.abs);
  const top = Math.max(...gs);
  assert.equal(gs.filter((v) => v < 1e-12 * top).length, 3, `gains at the singular point ${gs}`);
  for (const p of panels) {
    const worst = Math.max(...p.det.map(Math.abs));
    if (Math.abs(Math.cos(p.phiX)) < 1e-9) assert.ok(worst < 1e-12, `det at φx* = ${p.phiX}: ${worst}`);
    else assert.ok(Math.min(...p.det.map(Math.abs)) > 0.1, `det at φx* = ${p.phiX}`);
  }
  assert.deepEqual(await page.$$eval('#kin-gains > div', (ds) => ds.map((d) => d.classList.contains('singular'))), [false, true, false, true], 'the singular elevations are highlighted');
  await shotEl(page, '#kin-gains >> xpath=..', 'kinematics-gains');

  await page.click('#kin-fit');
  await page.locator('#kin-spiral canvas').nth(3).waitFor({ timeout: 60000 });
  const spiral = await page.evaluate(() => JSON.parse(JSON.stringify(window.cascalApp.lastKinematics.spiral, (_k, v) => (ArrayBuffer.isView(v) ? Array.from(v) : v))));
  const data = cascal.simulateAlignmentData(g, { grid: { phiZ: 12, phiX: 8 }, perturbationsPerOrientation: 2, seed: 1 });
  const inv = cascal.fitOpsInverse(data, { method: 'ols' });
  const q = spiral.query;
  const pred = inv.predict({ phiZ: q.phiZ, phiX: q.phiX, xOps: q.xOps, yOps: q.yOps, dthetaZ: q.phiZ.map(() => 0), dthetaX: q.phiZ.map(() => 0) });
  assert.deepEqual(spiral.prediction.mean.data, Array.from(pred.mean.data), 'F̂ at the queried rows');
  assert.ok(q.phiX.every((px) => Math.abs(Math.cos(px)) >= 0.3), 'no row in the near-singular band');
  assert.deepEqual([...new Set(q.panel)], [0, 1, 2, 3]);
  let worst = 0;
  for (let i = 0; i < q.phiZ.length; i++) {
    const F = cascal.opticalGain(g, [q.phiZ[i], q.phiX[i]]).inverse;
    const z = F[0][0] * q.xOps[i] + F[0][1] * q.yOps[i], x = F[1][0] * q.xOps[i] + F[1][1] * q.yOps[i];
    assert.deepEqual([spiral.truth.dthetaZ[i], spiral.truth.dthetaX[i]], [z, x], `true inverse at row ${i}`);
    worst = Math.max(worst, Math.hypot(pred.mean.data[2 * i] - z, pred.mean.data[2 * i + 1] - x) / Math.hypot(z, x));
  }
  console.log(`# Figure 4.11: ${q.phiZ.length} queried rows, worst relative error of F̂ ${worst.toExponential(2)}`);
  assert.ok(worst < 0.5, `F̂ follows the true inverse away from the singular band (worst ${worst})`);
  await shotEl(page, '#kin-spiral >> xpath=..', 'kinematics-spiral');
  inv.free();
  assert.deepEqual(errors, []);
  await context.close();
});
