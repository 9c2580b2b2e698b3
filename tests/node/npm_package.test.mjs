// The npm package as a user installs it: `npm pack` of pkg/, installed into an empty folder
// with no network (--offline: the package has no dependencies), then
// `import { fitGp } from 'cascal'` in Node fits and predicts with no initSync boilerplate,
// and the package resolves to the browser entry for bundlers. Run: node --test tests/node/
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import { mkdtempSync, readdirSync, rmSync, writeFileSync, readFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { fileURLToPath } from 'node:url';

const pkg = fileURLToPath(new URL('../../pkg/', import.meta.url));

test('npm pack of pkg/ installs offline and imports in Node without initSync', () => {
  const work = mkdtempSync(join(tmpdir(), 'cascal-npm-'));
  try {
    const npm = (args, cwd) => execFileSync('npm', args, { cwd, encoding: 'utf8', env: { ...process.env, npm_config_audit: 'false', npm_config_fund: 'false', npm_config_update_notifier: 'false' } });
    npm(['pack', pkg, '--pack-destination', work, '--silent'], work);
    const tarball = readdirSync(work).find((f) => f.endsWith('.tgz'));
    assert.ok(tarball, 'npm pack wrote a tarball');
    const app = join(work, 'app');
    execFileSync('mkdir', ['-p', app]);
    writeFileSync(join(app, 'package.json'), JSON.stringify({ name: 'app', private: true, type: 'module' }));
    npm(['install', '--offline', '--no-save', join(work, tarball)], app);
    const installed = JSON.parse(readFileSync(join(app, 'node_modules', 'cascal', 'package.json'), 'utf8'));
    assert.equal(installed.exports['.'].node, './cascal.node.js');
    assert.ok(readdirSync(join(app, 'node_modules', 'cascal')).includes('README.md'), 'the API reference ships with the package');
    writeFileSync(join(app, 'main.mjs'), `
      import { fitGp, version } from 'cascal';
      const x = [0, 0.5, 1, 1.5, 2], y = x.map((v) => Math.sin(v));
      const m = fitGp({ x, y, kernel: { type: 'se', lengthscale: 1, variance: 1 }, noise: { type: 'gaussian', variance: 1e-6, fixed: true }, optimize: false });
      const p = m.predict([0.25]);
      console.log(JSON.stringify({ version: version(), engine: m.engine, mean: p.mean[0] }));
    `);
    const out = JSON.parse(execFileSync(process.execPath, ['main.mjs'], { cwd: app, encoding: 'utf8' }));
    assert.equal(out.engine, 'dense');
    assert.ok(Math.abs(out.mean - Math.sin(0.25)) < 1e-2, `prediction ${out.mean}`);
    // bundlers and browsers (no "node" condition) resolve the browser entry, which loads the
    // wasm by init(): esbuild, bundling for the browser, must take cascal.js and not the Node
    // entry (which reads the wasm with node:fs)
    const esbuild = fileURLToPath(new URL('../../web/node_modules/esbuild/bin/esbuild', import.meta.url));
    writeFileSync(join(app, 'web.mjs'), "import init, { GpModel } from 'cascal'; export { init, GpModel };");
    const meta = JSON.parse(execFileSync(esbuild, ['web.mjs', '--bundle', '--platform=browser', '--format=esm', '--metafile=meta.json', '--outfile=out.js', '--log-level=error'], { cwd: app, encoding: 'utf8' }) || readFileSync(join(app, 'meta.json'), 'utf8'));
    const inputs = Object.keys(meta.inputs);
    assert.ok(inputs.some((f) => f.endsWith('cascal/cascal.js')) && !inputs.some((f) => f.endsWith('cascal.node.js')), `bundled: ${inputs.join(', ')}`);
  } finally {
    rmSync(work, { recursive: true, force: true });
  }
});
