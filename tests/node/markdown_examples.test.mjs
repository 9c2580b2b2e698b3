// Every JavaScript example in README.md and pkg/README.md runs, read from the Markdown itself so
// that an example cannot drift from the code. Run: node --test tests/node/
//
// A fenced block whose info string is `js` (or `javascript`) is one example: it runs as an ES
// module in a worker thread of its own (its own module graph and wasm instance, nothing shared
// with the other examples), all in this one Node process, from a file beside README.md and
// with the working directory at the repo root (examples read `web/demo/…` and `pkg/…` as a
// user's checkout has them). `import … from 'cascal'` resolves to
// the package's Node entry (`pkg/cascal.node.js`), exactly what `npm install` gives a user. An
// example fails the test when it throws, rejects or exits non-zero; examples state what they expect with
// `node:assert`. A block tagged `js browser` is a browser-only snippet; it runs in headless
// Chromium in tests/browser/markdown_examples.test.mjs instead.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { Worker } from 'node:worker_threads';
import { readFileSync, rmSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { fileURLToPath, pathToFileURL } from 'node:url';
import { codeBlocks } from './markdown.mjs';

const root = fileURLToPath(new URL('../../', import.meta.url));
const nodeEntry = pathToFileURL(join(root, 'pkg', 'cascal.node.js')).href;

/** The examples that run in Node: blocks tagged exactly `js` or `javascript`. */
export function nodeExamples(markdown) {
  return codeBlocks(markdown).filter((b) => /^(js|javascript)$/.test(b.info));
}

function resolveCascal(code) {
  return code.replace(/(from\s*|import\s*\(\s*)(['"])cascal\2/g, (_, lead, q) => `${lead}${q}${nodeEntry}${q}`);
}

/** Run one module in a worker of its own; resolves to its exit code and what it printed. */
function runInWorker(script, timeoutMs) {
  return new Promise((resolve) => {
    const worker = new Worker(pathToFileURL(script), { stdout: true, stderr: true });
    let out = '', error = null;
    worker.stdout.on('data', (b) => { out += b; });
    worker.stderr.on('data', (b) => { out += b; });
    const timer = setTimeout(() => { error = `timed out after ${timeoutMs} ms`; worker.terminate(); }, timeoutMs);
    worker.on('error', (e) => { error = e?.stack ?? String(e); });
    worker.on('exit', (code) => { clearTimeout(timer); resolve({ code, out: out.trim(), error }); });
  });
}

// the examples read web/demo/… and pkg/… relative to a checkout's root
process.chdir(root);
for (const file of ['README.md', 'pkg/README.md']) {
  const examples = nodeExamples(readFileSync(join(root, file), 'utf8'));
  test(`${file} has JavaScript examples`, () => assert.ok(examples.length > 0, `${file}: no \`\`\`js block found`));
  for (const ex of examples) {
    test(`${file}:${ex.line} runs`, async () => {
      // beside README.md, so that relative imports (`./pkg/cascal.js`) resolve as in a checkout
      const script = join(root, `.example-${process.pid}-${file.replace(/\W/g, '_')}-${ex.line}.mjs`);
      try {
        writeFileSync(script, resolveCascal(ex.code));
        const run = await runInWorker(script, 180_000);
        assert.ok(run.code === 0 && run.error === null, `${file}:${ex.line}: the example failed (exit code ${run.code}):\n${run.error ?? ''}\n${run.out}`);
      } finally {
        rmSync(script, { force: true });
      }
    });
  }
}

test('an example that throws, rejects or exits non-zero fails; one that returns passes', async () => {
  const cases = [['throw new Error("boom");', 1, /boom/], ['await Promise.reject(new Error("late"));', 1, /late/],
    ['process.exitCode = 3;', 3, null], ['import assert from "node:assert/strict"; assert.equal(1, 1);', 0, null]];
  for (const [code, want, message] of cases) {
    const script = join(root, `.example-${process.pid}-self-test.mjs`);
    try {
      writeFileSync(script, code);
      const run = await runInWorker(script, 30_000);
      assert.equal(run.code, want, code);
      if (message) assert.match(run.error ?? '', message, code);
      else assert.equal(run.error, null, code);
    } finally {
      rmSync(script, { force: true });
    }
  }
});

test('codeBlocks reads fences, info strings and line numbers', () => {
  const md = 'a\n```js\nx = 1\n```\n\n~~~sh example\necho hi\n~~~\n  ```js browser\n  y\n  ```\n';
  const blocks = codeBlocks(md);
  assert.deepEqual(blocks.map((b) => [b.info, b.code, b.line]), [['js', 'x = 1', 2], ['sh example', 'echo hi', 6], ['js browser', 'y', 9]]);
  assert.equal(nodeExamples(md).length, 1);
  assert.equal(resolveCascal(`import { A } from 'cascal';\nconst m = await import("cascal");`),
    `import { A } from '${nodeEntry}';\nconst m = await import("${nodeEntry}");`);
});

test('README.md is a front page: at most 250 lines, and it points at nothing outside the repo', () => {
  const readme = readFileSync(join(root, 'README.md'), 'utf8');
  const lines = readme.split('\n').length - (readme.endsWith('\n') ? 1 : 0);
  assert.ok(lines <= 250, `README.md has ${lines} lines`);
  for (const file of ['README.md', 'pkg/README.md']) {
    assert.doesNotMatch(readFileSync(join(root, file), 'utf8'), /\.\.\/shared\b/, `${file} points at ../shared/, which a clone does not have`);
  }
});
