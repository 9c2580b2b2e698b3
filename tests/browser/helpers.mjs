// Shared set-up of the browser tests: Debian's Chromium driven by playwright-core, a record
// of every request the page makes, long tasks observed from the first script on.
import { createRequire } from 'node:module';
import { mkdirSync, writeFileSync } from 'node:fs';
import { fileURLToPath, pathToFileURL } from 'node:url';

const require = createRequire(new URL('../../web/package.json', import.meta.url));
const { chromium } = require('playwright-core');

export const repo = fileURLToPath(new URL('../../', import.meta.url));
export const artifacts = fileURLToPath(new URL('./artifacts/', import.meta.url));
mkdirSync(artifacts, { recursive: true });
// The soak and endurance tier (`bash .ci/test --full` sets CASCAL_TEST_TIER=full): a test
// marked `{ skip: soakOnly }` runs only there, and says so when skipped.
export const soakOnly = process.env.CASCAL_TEST_TIER === 'full' ? false : 'soak/endurance tier: bash .ci/test --full';
export const singleFileUrl = (hash = '') => pathToFileURL(`${repo}pkg/cascal.html`).href + hash;

export async function launch() {
  return chromium.launch({
    executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
    headless: true,
    args: ['--no-sandbox', '--disable-gpu', '--disable-background-networking', '--disable-component-update', '--disable-sync'],
  });
}

// A page that records requests (url scheme) and long tasks (PerformanceObserver, buffered).
export async function openPage(browser, { width = 1280, height = 900 } = {}) {
  const context = await browser.newContext({ viewport: { width, height }, acceptDownloads: true });
  const page = await context.newPage();
  const requests = [];
  context.on('request', (r) => requests.push(r.url()));
  const errors = [];
  page.on('pageerror', (e) => errors.push(e.message));
  page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
  await page.addInitScript(() => {
    window.__longTasks = [];
    new PerformanceObserver((list) => { for (const e of list.getEntries()) window.__longTasks.push({ start: e.startTime, duration: e.duration }); })
      .observe({ type: 'longtask', buffered: true });
  });
  return { context, page, requests, errors };
}

export async function waitReady(page, state = 'done', timeout = 60000) {
  // 'engine' is passed on the way to 'done'; a fast demo can get there between two polls.
  await page.waitForFunction((s) => document.body.dataset.ready === s || (s === 'engine' && document.body.dataset.ready === 'done'), state, { timeout });
}

export const raw = (page, sel) => page.$eval(sel, (e) => Number(e.dataset.raw));

// Stage 0 from a CSV of two columns, reading_rad (the input) and reference_rad (the target),
// written to artifacts/`name` and opened in the Data view, with `kernel` applied as JSON in
// the Model view (the page is left there).
export async function openReadingStage(page, name, reading, reference, kernel) {
  await page.goto(singleFileUrl('#view=data'));
  await waitReady(page, 'engine');
  const path = `${artifacts}${name}`;
  writeFileSync(path, ['reading_rad,reference_rad', ...reading.map((v, k) => `${v},${reference[k]}`)].join('\n') + '\n');
  await page.setInputFiles('#csv-input', path);
  await page.waitForFunction((n) => [...document.querySelectorAll('#datasets h2')].some((h) => h.textContent.startsWith(n)), name, { timeout: 60000 });
  const card = page.locator('#datasets section', { hasText: name });
  await card.locator('[data-role=in0]').selectOption('reading_rad');
  await card.locator('[data-role=t0]').selectOption('reference_rad');
  await page.click('#nav a[data-view=model]');
  await page.locator('details', { hasText: 'Kernel JSON' }).first().locator('summary').click();
  await page.locator('[data-k=json]').first().evaluate((el, k) => { el.value = k; }, JSON.stringify(kernel));
  await page.locator('[data-k=apply-json]').first().click();
}
