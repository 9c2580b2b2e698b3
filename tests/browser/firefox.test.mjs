// pkg/cascal.html in Firefox (Debian's firefox-esr, headless, empty profile), driven by
// puppeteer-core over WebDriver BiDi (playwright-core drives only Playwright's patched
// Firefox builds): the single file opened from file://, offline, loads the demo and fits it
// through the UI, a CSV is uploaded, mapped and fitted, the Case 2.1 cascade runs, and every
// number shown equals the Node API's for the same data; every request the page makes is
// recorded and must be file:, blob: or data:; every view of the nav renders once. The Case 2.1
// cascade, a second pass of the Fit view, is in the soak tier (bash .ci/test --full).
// Screenshots go to tests/browser/artifacts/.
// Run: node --test tests/browser/firefox.test.mjs   (after `apt-get install firefox-esr`)
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync, writeFileSync, existsSync, mkdtempSync, rmSync } from 'node:fs';
import { createRequire } from 'node:module';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { createServer } from 'node:net';
import * as cascal from '../../pkg/cascal.js';
import { singleFileUrl, artifacts, repo, soakOnly } from './helpers.mjs';

const require = createRequire(new URL('../../web/package.json', import.meta.url));
const puppeteer = require('puppeteer-core');

cascal.initSync({ module: readFileSync(new URL('../../pkg/cascal_bg.wasm', import.meta.url)) });

const FIREFOX = process.env.FIREFOX || '/usr/bin/firefox-esr';
// Skipped where Firefox is missing, except in CI (where .ci/test installs it): there it fails.
const skip = existsSync(FIREFOX) || process.env.CI ? false : `${FIREFOX} not installed (apt-get install firefox-esr)`;
const local = (u) => /^(file|blob|data):/.test(u);

// Every proxy setting of the profile points at this loopback listener, which records each
// connection (the first line of what is sent: "GET http://…" or "CONNECT host:443") and
// closes it: a request that puppeteer's event log might miss (a worker's, a WebSocket,
// Firefox's own background services) still shows up here.
const proxied = [];
const proxy = createServer((sock) => {
  sock.once('data', (b) => { proxied.push(b.toString('latin1').split('\r\n')[0]); sock.destroy(); });
  sock.on('error', () => {});
});

let browser, profile;
before(async () => {
  if (skip) return;
  await new Promise((res) => proxy.listen(0, '127.0.0.1', res));
  const port = proxy.address().port;
  // An empty profile of our own, removed afterwards (no state carried between runs).
  profile = mkdtempSync(join(tmpdir(), 'cascal-firefox-'));
  browser = await puppeteer.launch({
    browser: 'firefox',
    executablePath: FIREFOX,
    headless: true,
    userDataDir: profile,
    protocolTimeout: 600000,
    // Release builds ignore services.settings.server (which puppeteer points at a dummy data:
    // URL) unless this is set; without it Firefox syncs its remote settings over https.
    env: { ...process.env, MOZ_REMOTE_SETTINGS_DEVTOOLS: '1' },
    // No network at all: offline mode, and none of Firefox's own background services.
    extraPrefsFirefox: {
      'network.proxy.type': 1,
      'network.proxy.http': '127.0.0.1', 'network.proxy.http_port': port,
      'network.proxy.ssl': '127.0.0.1', 'network.proxy.ssl_port': port,
      'network.proxy.socks': '127.0.0.1', 'network.proxy.socks_port': port,
      'network.proxy.no_proxies_on': '', 'network.proxy.allow_hijacking_localhost': true,
      'network.connectivity-service.enabled': false,
      'network.captive-portal-service.enabled': false,
      'browser.shell.checkDefaultBrowser': false,
      'app.update.enabled': false,
      'extensions.update.enabled': false,
      'toolkit.telemetry.enabled': false,
      'datareporting.policy.dataSubmissionEnabled': false,
      'browser.safebrowsing.malware.enabled': false,
      'browser.safebrowsing.phishing.enabled': false,
    },
  });
});
after(async () => {
  await browser?.close();
  proxy.close();
  if (profile) rmSync(profile, { recursive: true, force: true });
});

// A page that records every request it makes (the BiDi network.beforeRequestSent events),
// errors and console errors.
async function openPage({ width = 1280, height = 900 } = {}) {
  const page = await browser.newPage();
  try {
    await page.setViewport({ width, height });
  } catch (e) {
    // puppeteer-core sends emulation.setScreenOrientationOverride beside
    // browsingContext.setViewport; Firefox ESR 140 does not know that command (the viewport
    // itself is set all the same).
    if (!/unknown command emulation\.setScreenOrientationOverride/.test(String(e && e.message))) throw e;
  }
  const requests = [];
  page.on('request', (r) => requests.push(r.url()));
  const errors = [];
  page.on('pageerror', (e) => errors.push(String(e && e.message ? e.message : e)));
  page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
  return { page, requests, errors };
}

// Polls `fn(...args)` in the page until it returns a truthy value. puppeteer's own
// waitForFunction / waitForSelector rebuild the predicate with Function() inside the page,
// which Firefox (ESR 140) refuses under the page's strict CSP (no 'unsafe-eval'); a plain
// evaluate is a WebDriver BiDi script.callFunction and is not subject to it.
async function waitUntil(page, fn, { timeout = 30000, polling = 100 } = {}, ...args) {
  const end = Date.now() + timeout;
  for (;;) {
    const ok = await page.evaluate(fn, ...args).catch((e) => { if (/context|navigat|destroyed/i.test(String(e && e.message))) return false; throw e; });
    if (ok) return ok;
    if (Date.now() > end) throw new Error(`waitUntil: ${timeout} ms exceeded waiting for ${String(fn).slice(0, 120)}`);
    await new Promise((r) => setTimeout(r, polling));
  }
}
const waitForSelectorIn = (page, sel, options = {}) => waitUntil(page, (q) => Boolean(document.querySelector(q)), options, sel);

const waitReady = (page, timeout = 120000) => waitUntil(page, () => document.body.dataset.ready === 'done', { timeout, polling: 100 });
const shot = (page, name) => page.screenshot({ path: `${artifacts}${name}.png`, fullPage: true });

async function fitResults(page, stageIndex) {
  await waitUntil(page, (k) => {
    const el = document.querySelectorAll('#fit-cards section')[k];
    return Boolean(el && el.querySelector('[data-k=lml]') && el.querySelector('[data-path]'));
  }, { timeout: 120000, polling: 100 }, stageIndex);
  return page.evaluate((k) => {
    const el = document.querySelectorAll('#fit-cards section')[k];
    return {
      lml: Number(el.querySelector('[data-k=lml]').dataset.raw),
      rms: Number(el.querySelector('[data-k=rms]').dataset.raw),
      noise: Number(el.querySelector('[data-k=noise]').dataset.raw),
      jitter: Number(el.querySelector('[data-k=jitter]').dataset.raw),
      hyper: Object.fromEntries([...el.querySelectorAll('[data-path]')].map((e) => [e.dataset.path, Number(e.dataset.raw)])),
    };
  }, stageIndex);
}

const nav = (page, view) => page.click(`#nav a[data-view=${view}]`);
const rmsTo = (mean, truth) => { let s = 0; for (let i = 0; i < truth.length; i++) s += (mean[i] - truth[i]) ** 2; return Math.sqrt(s / truth.length); };

test('Firefox: file:// single file loads the demo, fits it through the UI; numbers equal the Node API; no network', { skip, timeout: 600000 }, async () => {
  const { page, requests, errors } = await openPage();
  const ua = await browser.version();
  console.log(`# browser: ${ua}`);
  const t0 = Date.now();
  await page.goto(singleFileUrl('#demo=bench&view=fit'), { waitUntil: 'load' });
  await waitReady(page);
  const [ui, tti] = await page.evaluate(() => [window.__uiReadyAt, window.__engineReadyAt]);
  console.log(`# Firefox, file://: page drawn ${Number(ui).toFixed(0)} ms, engine ready ${Number(tti).toFixed(0)} ms after navigation; demo fitted ${Date.now() - t0} ms after goto`);
  const first = await fitResults(page, 0);
  // Refit through the UI (the Fit all button): the same numbers again.
  await page.evaluate(() => { document.getElementById('status-text').textContent = ''; });
  await page.click('#fit-all');
  await waitUntil(page, () => /done in/.test(document.getElementById('status-text').textContent) && !document.querySelector('#fit-all').disabled, { timeout: 120000, polling: 100 });
  const r = await fitResults(page, 0);
  assert.deepEqual(r, first);
  const req = JSON.parse(await page.evaluate(() => JSON.stringify(window.cascalApp.state.stages[0])));
  const t = cascal.parseCsv(readFileSync(`${repo}web/demo/bench_vs_reference.csv`, 'utf8'), { name: 'bench_vs_reference.csv' });
  const m = cascal.fitGp({ x: t.data.y2, y: t.data.y3, kernel: req.kernel, mean: { type: 'input', dim: 0 }, noise: req.noise, optimize: req.optimize });
  assert.equal(r.lml, m.logMarginalLikelihood());
  assert.equal(r.noise, m.noise().variance);
  assert.equal(r.jitter, m.jitter());
  const p = m.predict(t.data.y2);
  const res = Array.from(t.data.y3, (v, i) => v - p.mean[i]);
  assert.equal(r.rms, Math.sqrt(res.reduce((a, v) => a + v * v, 0) / res.length));
  console.log(`# Firefox demo fit: LML ${r.lml} (Node API ${m.logMarginalLikelihood()}), residual RMS ${r.rms}`);
  await shot(page, 'firefox-fit');
  await nav(page, 'calibration');
  await waitForSelectorIn(page, '#plot-eta canvas', { timeout: 60000 });
  await new Promise((res) => setTimeout(res, 700));
  await shot(page, 'firefox-calibration');
  // One pass of every view of the nav (the scenarios repeated from Chromium beyond this are
  // the soak tier's): each renders its root, without an error.
  const views = await page.evaluate(() => [...document.querySelectorAll('#nav a[data-view]:not(.unavailable)')].map((a) => a.dataset.view));
  assert.ok(views.length >= 10, `views in the nav: ${views.join(', ')}`);
  for (const view of views) {
    await nav(page, view);
    await waitUntil(page, (v) => { const root = document.getElementById('view'); return root.dataset.view === v && root.children.length > 0; }, { timeout: 30000 }, view);
    await new Promise((res) => setTimeout(res, view === 'calibration' || view === 'cpa' ? 700 : 250));
    await shot(page, `firefox-view-${view}`);
  }
  console.log(`# Firefox views rendered: ${views.join(', ')}`);
  const foreign = requests.filter((u) => !local(u));
  console.log(`# Firefox requests: ${requests.length} (${[...new Set(requests.map((u) => u.split(':')[0]))].join(', ')}), other than file:/blob:/data:: ${foreign.length}`);
  assert.deepEqual(foreign, [], 'requests other than file:, blob:, data:');
  console.log(`# connections to the catch-all proxy: ${proxied.length}${proxied.length ? `: ${proxied.join(' | ')}` : ''}`);
  assert.deepEqual(proxied, [], 'connections through the proxy (any http:, https:, ws: request)');
  assert.deepEqual(errors, []);
  await page.close();
});

test('Firefox: a CSV uploaded, mapped in degrees and fitted equals the Node API', { skip, timeout: 600000 }, async () => {
  const { page, requests, errors } = await openPage();
  await page.goto(singleFileUrl('#view=data'), { waitUntil: 'load' });
  await waitReady(page);
  // The same synthetic encoder data as the Chromium test (deterministic LCG).
  let s = 3;
  const u = () => ((s = (s * 1103515245 + 12345) % 2147483648) / 2147483648);
  const lines = ['index,encoder_deg,reference_deg'];
  for (let i = 0; i < 300; i++) {
    const truth = (360 * (i + u())) / 300, r = (truth * Math.PI) / 180;
    lines.push(`${i},${truth - (0.02 * Math.sin(r) + 0.008 * Math.cos(3 * r))},${truth + 0.001 * (u() - 0.5)}`);
  }
  const text = lines.join('\n') + '\n';
  const path = `${artifacts}firefox-encoder.csv`;
  writeFileSync(path, text);
  const input = await page.$('#csv-input');
  await input.uploadFile(path);
  await waitUntil(page, () => window.cascalApp.state.datasets.length === 1, { timeout: 60000, polling: 100 });
  const pick = async (sel, value) => {
    await page.select(sel, value);
    await waitUntil(page, (q, v) => document.querySelector(q) && document.querySelector(q).value === v, { polling: 50 }, sel, value);
  };
  await pick('#datasets [data-role=in0]', 'encoder_deg');
  await pick('#datasets [data-role=t0]', 'reference_deg');
  for (const col of ['encoder_deg', 'reference_deg']) await pick(`#datasets [data-unit="${col}"]`, 'deg');
  await waitUntil(page, () => { const d = window.cascalApp.state.datasets[0]; return d.units.encoder_deg === 'deg' && d.units.reference_deg === 'deg'; }, { polling: 50 });
  await shot(page, 'firefox-upload-mapped');
  await nav(page, 'fit');
  await page.click('#fit-all');
  const r = await fitResults(page, 0);
  const tab = cascal.parseCsv(text, { name: 'firefox-encoder.csv', units: { encoder_deg: 'deg', reference_deg: 'deg' } });
  const st = JSON.parse(await page.evaluate(() => JSON.stringify(window.cascalApp.state.stages[0])));
  assert.deepEqual(st.inputs, ['encoder_deg']);
  const m = cascal.fitGp({ x: tab.data.encoder_deg, y: tab.data.reference_deg, kernel: st.kernel, mean: { type: 'input', dim: 0 }, noise: st.noise, optimize: st.optimize });
  assert.equal(r.lml, m.logMarginalLikelihood());
  assert.equal(r.noise, m.noise().variance);
  const k = m.kernel();
  assert.equal(r.hyper.variance, k.variance);
  await shot(page, 'firefox-upload-fitted');
  assert.deepEqual(requests.filter((x) => !local(x)), []);
  assert.deepEqual(errors, []);
  await page.close();
});

test('Firefox: Case 2.1 cascade beside its baselines; J equals the Node API', { skip: skip || soakOnly, timeout: 600000 }, async () => {
  const { page, requests, errors } = await openPage();
  await page.goto(singleFileUrl('#demo=case2.1&view=fit'), { waitUntil: 'load' });
  await waitReady(page);
  await page.click('#fit-cascade');
  await waitForSelectorIn(page, 'table.baselines', { timeout: 300000 });
  const shown = await page.$$eval('table.baselines tr[data-method]', (rows) => rows.map((r) => [r.dataset.method, Number(r.querySelector('[data-k=J]').dataset.raw)]));
  assert.deepEqual(shown.map((r) => r[0]), ['full', 'none', 'lookup']);
  const st = JSON.parse(await page.evaluate(() => JSON.stringify(window.cascalApp.state)));
  const d = cascal.simulateCase2({ case: '2.1', seed: 1 });
  const stage = (x, input, y, k) => ({ input, [k === 0 ? 'target' : 'reference']: y, kernel: x.kernel, mean: { type: 'input', dim: 0 }, noise: x.noise, optimize: x.optimize });
  const stages = [stage(st.stages[0], d.d2.y2, d.d2.y3, 0), stage(st.stages[1], d.d1.y1, d.d1.y2, 1)];
  for (const [method, J] of shown.slice(0, 2)) assert.equal(J, rmsTo(cascal.fitCascade({ stages, propagation: method }).predict(d.truth.y1, {}).mean, d.truth.y3), `J of ${method}`);
  console.log(`# Firefox Case 2.1: J ${shown.map(([k, v]) => `${k} ${v.toExponential(4)}`).join(', ')} (equal to the Node API)`);
  await waitForSelectorIn(page, '#plot-cascade canvas');
  await shot(page, 'firefox-case2.1');
  assert.deepEqual(requests.filter((x) => !local(x)), []);
  assert.deepEqual(errors, []);
  await page.close();
});

test('Firefox: Monte Carlo view finishes a small run with 2 workers; J run by run equals the Node API', { skip, timeout: 600000 }, async () => {
  const { page, requests, errors } = await openPage();
  await page.goto(singleFileUrl('#view=montecarlo'), { waitUntil: 'load' });
  await waitReady(page);
  await page.select('#mc-case', '2.1');
  for (const [sel, v] of [['#mc-runs', '4'], ['#mc-workers', '2'], ['#mc-seed', '1']]) {
    await page.$eval(sel, (e, x) => { e.value = x; }, v);
  }
  await page.click('#mc-go');
  await waitForSelectorIn(page, '#mc-summary table', { timeout: 300000 });
  const summary = await page.$eval('#mc-summary', (e) => e.textContent);
  assert.match(summary, /4 runs on 2 workers/);
  const direct = cascal.monteCarloCase2({ case: '2.1', runs: 4, seed: 1 });
  const J = await page.evaluate(() => Object.fromEntries(Object.entries(window.cascalApp.lastMonteCarlo.J).map(([k, v]) => [k, Array.from(v)])));
  for (const m of Object.keys(direct.J)) assert.deepEqual(J[m], Array.from(direct.J[m]), `J of ${m}, run by run`);
  await waitForSelectorIn(page, '#mc-cdf canvas');
  await shot(page, 'firefox-montecarlo');
  assert.deepEqual(requests.filter((x) => !local(x)), []);
  assert.deepEqual(errors, []);
  await page.close();
});

test('Firefox: over all the tests above, no connection reached the catch-all proxy', { skip }, () => {
  assert.deepEqual(proxied, []);
});

// The two recorders work: a page that does make an http: request is seen by both.
test('Firefox: the request log and the proxy do see a page that fetches over http:', { skip, timeout: 120000 }, async () => {
  const { page, requests } = await openPage();
  const before = proxied.length;
  const url = 'http://cascal-probe.invalid/probe.png';
  await page.goto(`data:text/html,<img src="${url}">`, { waitUntil: 'load' }).catch(() => {});
  await waitUntil(page, () => document.images[0] && document.images[0].complete, { timeout: 30000 }).catch(() => {});
  await new Promise((res) => setTimeout(res, 500));
  assert.ok(requests.includes(url), `request log: ${JSON.stringify(requests)}`);
  assert.ok(proxied.slice(before).some((l) => l.includes('cascal-probe.invalid')), `proxy: ${JSON.stringify(proxied.slice(before))}`);
  proxied.length = before; // the probe is not the page's
  await page.close();
});
