// Builds pkg/cascal.html: ONE self-contained file (the app, uPlot and its CSS, the compute
// worker and the wasm module, base64) that works from file:// offline. Deterministic: the
// same sources, pkg/ and esbuild version give the same bytes (CI compares a rebuild).
// Usage: node web/build.mjs [OUT_DIR]   (default ../pkg; writes OUT_DIR/cascal.html)
import { build } from 'esbuild';
import { readFileSync, writeFileSync, mkdirSync } from 'node:fs';
import { fileURLToPath } from 'node:url';
import { resolve } from 'node:path';
import { gzipSync } from 'node:zlib';
import { createHash } from 'node:crypto';

const here = (p) => fileURLToPath(new URL(p, import.meta.url));
const outDir = resolve(process.argv[2] || here('../pkg'));
// The wasm comes from OUT_DIR when .ci/build-pkg builds into a fresh directory.
const wasmPath = [resolve(outDir, 'cascal_bg.wasm'), here('../pkg/cascal_bg.wasm')].find((p) => { try { readFileSync(p); return true; } catch { return false; } });
const glueDir = resolve(wasmPath, '..');

const common = { bundle: true, minify: true, legalComments: 'none', target: ['chrome109', 'firefox115', 'safari16'], write: false, logLevel: 'warning', logOverride: { 'import-is-undefined': 'silent' }, charset: 'utf8' };

// The wasm-bindgen glue next to the wasm we inline (so glue and module always match).
const gluePlugin = {
  name: 'cascal-glue',
  setup(b) {
    b.onResolve({ filter: /pkg\/cascal\.js$/ }, () => ({ path: resolve(glueDir, 'cascal.js') }));
  },
};

const worker = await build({ ...common, entryPoints: [here('src/worker.js')], format: 'iife', plugins: [gluePlugin],
  define: { 'import.meta.url': '"about:blank"' } });
const workerCode = worker.outputFiles[0].text;
// gzip before base64: the module compresses ~3×, which keeps the file within its 2 MB floor;
// the page inflates it with the browser's own DecompressionStream (no library, no URL).
// Node writes a fixed gzip header (mtime 0), so the output stays deterministic.
const wasmRaw = readFileSync(wasmPath);
const wasmBase64 = gzipSync(wasmRaw, { level: 9 }).toString('base64');

const inlinePlugin = {
  name: 'cascal-inline',
  setup(b) {
    b.onResolve({ filter: /\/platform\.js$/ }, () => ({ path: here('src/platform-inline.js') }));
    b.onResolve({ filter: /^cascal:/ }, (a) => ({ path: a.path, namespace: 'cascal' }));
    b.onLoad({ filter: /.*/, namespace: 'cascal' }, (a) => ({
      contents: a.path === 'cascal:worker-bundle' ? workerCode : wasmBase64, loader: 'text',
    }));
  },
};

const app = await build({ ...common, entryPoints: [here('src/main.js')], format: 'iife', plugins: [inlinePlugin], loader: { '.csv': 'text' } });
const css = readFileSync(here('node_modules/uplot/dist/uPlot.min.css'), 'utf8') + '\n' + readFileSync(here('src/styles.css'), 'utf8');

const template = readFileSync(here('index.html'), 'utf8');
// Content-Security-Policy (a <meta>, so it holds from file:// too): nothing may load but what
// the page itself carries. The served index.html allows 'self' plus its inline import map by
// hash (checked here, so an edited import map cannot silently break the served page); the
// single file allows exactly its one inline script and one inline style, by hash. No
// 'unsafe-eval' and no 'unsafe-inline' anywhere; 'wasm-unsafe-eval' only permits compiling
// WebAssembly (the inlined module, in the workers, which inherit the page's policy);
// workers come from blob: URLs; the single file makes no fetch at all (connect-src 'none').
const sha256 = (text) => `'sha256-${createHash('sha256').update(text, 'utf8').digest('base64')}'`;
const importMap = /<script type="importmap">([\s\S]*?)<\/script>/.exec(template)[1];
if (!template.includes(sha256(importMap))) throw new Error(`index.html: the CSP must allow the import map by hash ${sha256(importMap)}`);
const csp = (scriptHash, styleHash) => ["default-src 'none'", `script-src ${scriptHash} 'wasm-unsafe-eval'`, 'worker-src blob:', "connect-src 'none'",
  `style-src ${styleHash}`, 'img-src data: blob:', "base-uri 'none'", "form-action 'none'"].join('; ');
const block = (name, html, body) => {
  const re = new RegExp(`<!-- build:${name} -->[\\s\\S]*?<!-- /build:${name} -->`);
  if (!re.test(html)) throw new Error(`index.html: marker build:${name} missing`);
  return html.replace(re, () => body);
};
// "</script" cannot appear inside an inline script; esbuild escapes it in strings, check anyway.
const js = app.outputFiles[0].text;
if (/<\/script/i.test(js)) throw new Error('bundle contains </script');
if (/\beval\s*\(|new\s+Function\b/.test(js)) throw new Error('bundle contains eval or new Function (the CSP forbids them)');
const styleText = `\n${css}`, scriptText = `\n${js}`;
let html = block('csp', template, `<meta http-equiv="Content-Security-Policy" content="${csp(sha256(scriptText), sha256(styleText))}">`);
html = block('css', html, `<style>${styleText}</style>`);
html = block('importmap', html, '');
html = block('script', html, `<script>${scriptText}</script>`);
html = html.replace('<title>', '<!-- pkg/cascal.html is generated by web/build.mjs from web/; do not edit -->\n<title>');

mkdirSync(outDir, { recursive: true });
const out = resolve(outDir, 'cascal.html');
writeFileSync(out, html);
console.log(`${out}: ${(Buffer.byteLength(html) / 1048576).toFixed(2)} MB (wasm ${(wasmRaw.length / 1048576).toFixed(2)} MB, inlined gzip+base64 ${(wasmBase64.length / 1048576).toFixed(2)} MB)`);
