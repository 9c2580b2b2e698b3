// Every browser example in README.md and pkg/README.md runs in headless Chromium, read from the
// Markdown itself so that an example cannot drift from the code. Run: node --test tests/browser/
//
// A fenced block whose info string is `js browser` (or `javascript browser`) is one example
// (tests/node/markdown_examples.test.mjs runs the plain `js` blocks in Node). Each runs as an
// ES module in its own page, served on loopback from the repo root: the module is at the root
// (`/.markdown-example-<n>.mjs`), so `./pkg/cascal.js` resolves as in a checkout, and an
// import map resolves `'cascal'` to `/pkg/cascal.js`, as a bundler resolves the package's
// browser entry. An example fails the test when it throws (or rejects), or when the page
// reports an uncaught error; examples state what they expect by throwing. A file may have no
// browser block; the test says how many ran.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { createServer } from 'node:http';
import { readFile, stat } from 'node:fs/promises';
import { readFileSync } from 'node:fs';
import { extname, join, normalize, sep } from 'node:path';
import { launch, repo } from './helpers.mjs';
import { codeBlocks } from '../node/markdown.mjs';

/** The examples that run in a browser: blocks tagged `js browser`. */
export function browserExamples(markdown) {
  return codeBlocks(markdown).filter((b) => /^(js|javascript)\s+browser$/.test(b.info));
}

const TYPES = { '.html': 'text/html', '.js': 'text/javascript', '.mjs': 'text/javascript', '.wasm': 'application/wasm',
  '.json': 'application/json', '.csv': 'text/csv', '.md': 'text/plain' };
const examples = new Map();   // url path -> module source
const page = `<!doctype html><meta charset="utf-8"><title>markdown example</title>
<script type="importmap">{"imports": {"cascal": "/pkg/cascal.js"}}</script>
<script type="module">
  const src = new URLSearchParams(location.search).get('example');
  import(src).then(() => { window.__example = 'ok'; }, (e) => { window.__example = 'error: ' + (e && e.stack || e); });
</script>`;

let server, origin, browser;
before(async () => {
  server = createServer(async (req, res) => {
    const path = decodeURIComponent(new URL(req.url, 'http://x').pathname);
    if (path === '/.markdown-example.html') return void res.writeHead(200, { 'content-type': 'text/html' }).end(page);
    if (examples.has(path)) return void res.writeHead(200, { 'content-type': 'text/javascript' }).end(examples.get(path));
    const file = normalize(join(repo, path));
    if (!file.startsWith(repo.endsWith(sep) ? repo : repo + sep) || file.split(sep).includes('.git')) return void res.writeHead(403).end();
    try {
      if (!(await stat(file)).isFile()) throw new Error('not a file');
      res.writeHead(200, { 'content-type': TYPES[extname(file)] || 'application/octet-stream' }).end(await readFile(file));
    } catch {
      res.writeHead(404).end('not found');
    }
  });
  await new Promise((resolve) => server.listen(0, '127.0.0.1', resolve));
  origin = `http://127.0.0.1:${server.address().port}`;
  browser = await launch();
});
after(async () => {
  await browser?.close();
  await new Promise((resolve) => (server ? server.close(resolve) : resolve()));
});

let n = 0;
for (const file of ['README.md', 'pkg/README.md']) {
  const found = browserExamples(readFileSync(join(repo, file), 'utf8'));
  let ran = 0;
  for (const ex of found) {
    const path = `/.markdown-example-${n++}.mjs`;
    examples.set(path, ex.code);
    test(`${file}:${ex.line} runs in Chromium`, async () => {
      const context = await browser.newContext();
      try {
        const p = await context.newPage();
        const errors = [];
        p.on('pageerror', (e) => errors.push(e.message));
        await p.goto(`${origin}/.markdown-example.html?example=${encodeURIComponent(path)}`);
        await p.waitForFunction(() => window.__example !== undefined, null, { timeout: 120_000 });
        const result = await p.evaluate(() => window.__example);
        assert.equal(result, 'ok', `${file}:${ex.line}: the example failed: ${result}`);
        assert.deepEqual(errors, [], `${file}:${ex.line}: uncaught errors in the page`);
        ran++;
      } finally {
        await context.close();
      }
    });
  }
  // runs after the file's examples (top-level tests run in order); zero blocks is fine
  test(`${file}: all ${found.length} browser example(s) ran`, () => assert.equal(ran, found.length));
}

test('browserExamples picks the js browser blocks only', () => {
  const md = '```js\na\n```\n```js browser\nb\n```\n```javascript browser\nc\n```\n```sh\nd\n```\n';
  assert.deepEqual(browserExamples(md).map((b) => [b.code, b.line]), [['b', 4], ['c', 7]]);
});
