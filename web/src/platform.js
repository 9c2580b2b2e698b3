// How the page gets its engine when served from the repo (web/index.html over HTTP):
// the worker is a module worker whose blob: source imports web/src/worker.js by absolute
// URL, and the wasm bytes are read once from pkg/ and posted to each worker.
// The single-file build (build.mjs) swaps this module for platform-inline.js.
export const mode = 'served';

export function workerSource() {
  const url = new URL('./worker.js', import.meta.url).href;
  return { source: `import ${JSON.stringify(url)};`, type: 'module' };
}

let bytes;
export async function wasmBytes() {
  if (!bytes) {
    const res = await fetch(new URL('../../pkg/cascal_bg.wasm', import.meta.url));
    if (!res.ok) throw new Error(`pkg/cascal_bg.wasm: HTTP ${res.status} (run .ci/build-pkg)`);
    bytes = await res.arrayBuffer();
  }
  return bytes;
}

export async function demoCsv(name) {
  const res = await fetch(new URL(`../demo/${name}`, import.meta.url));
  if (!res.ok) throw new Error(`web/demo/${name}: HTTP ${res.status}`);
  return res.text();
}
