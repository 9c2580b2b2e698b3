// The calibration report from the page (Export view, Report…) on the 2-DOF CPA demo: the
// downloaded file opened in Chromium shows every section, makes no request, and prints to
// PDF in at most 10 pages; its numbers are the page's (the CPA study's held-out checks).
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import { pathToFileURL } from 'node:url';
import { launch, openPage, singleFileUrl, waitReady, artifacts } from './helpers.mjs';

test('Report… on the CPA demo: every section shown, no network, ≤ 10 printed pages', async () => {
  const browser = await launch();
  try {
    const { page, errors } = await openPage(browser, { height: 1000 });
    await page.goto(singleFileUrl('#demo=cpa&n1=1600'));
    await waitReady(page, 'done', 300000);
    await page.locator('[data-k="x-cascade-held"]').waitFor();
    const held = await Promise.all(['z', 'x'].map((ax) => page.$eval(`[data-k="${ax}-cascade-held"]`, (e) => Number(e.dataset.raw))));
    await page.click('#nav a[data-view=export]');
    const [dl] = await Promise.all([page.waitForEvent('download', { timeout: 120000 }), page.click('#rp-go')]);
    assert.equal(dl.suggestedFilename(), 'cascal-report.html');
    const file = `${artifacts}cpa-report.html`;
    await dl.saveAs(file);
    const result = await page.locator('#rp-result.ok').textContent();
    assert.match(result, /2 section\(s\)/);
    const html = readFileSync(file, 'utf8');
    assert.ok(html.length <= 1024 * 1024, `${html.length} bytes`);
    assert.doesNotMatch(html, /<script/);
    assert.equal(errors.length, 0, errors.join('\n'));

    // the report alone, offline: every section visible, nothing requested but the file
    const { page: report, requests } = await openPage(browser, { width: 900, height: 1200 });
    await report.route('**/*', (route) => (route.request().url().startsWith('file:') ? route.continue() : route.abort()));
    await report.goto(pathToFileURL(file).href);
    assert.deepEqual(requests, [pathToFileURL(file).href], 'the report requests nothing');
    const sections = ['#about', '#date', '#inputs', '#subject-0', '#subject-0-stage-0', '#subject-0-stage-1', '#subject-0-psd', '#subject-0-correction',
      '#subject-1', '#subject-1-stage-1', '#subject-1-correction', '#validation'];
    for (const s of sections) {
      const box = await report.locator(s).boundingBox();
      assert.ok(box && box.width > 0 && box.height > 0, `${s} is shown`);
    }
    const svgs = await report.$$eval('#subject-0 svg', (l) => l.map((s) => s.getBoundingClientRect().width));
    assert.ok(svgs.length >= 5 && svgs.every((w) => w > 200), `figures drawn: ${svgs}`);
    // the held-out checks are the CPA view's numbers (printed to 4 digits)
    const rms = await report.$$eval('#validation tr td:nth-child(4)', (l) => l.map((td) => Number(td.textContent.replace('−', '-'))));
    assert.equal(rms.length, 2, 'one held-out row per axis');
    rms.forEach((v, a) => assert.ok(Math.abs(v - held[a]) <= 1e-3 * held[a], `axis ${a}: ${v} vs ${held[a]}`));
    await report.screenshot({ path: `${artifacts}cpa-report.png`, fullPage: false });
    const pdf = await report.pdf({ format: 'A4' });
    const pages = (pdf.toString('latin1').match(/\/Type\s*\/Page[^s]/g) || []).length;
    assert.ok(pages >= 2 && pages <= 10, `${pages} printed pages`);
  } finally {
    await browser.close();
  }
});
