// The single-file build's engine source (see build.mjs): the worker bundle and the wasm
// module (gzip, base64) are inlined as strings, so pkg/cascal.html needs no URL at all (file:// works).
import workerBundle from 'cascal:worker-bundle';
import wasmBase64 from 'cascal:wasm-base64';

export const mode = 'single-file';

export function workerSource() {
  return { source: workerBundle, type: 'classic' };
}

let bytes;
export async function wasmBytes() {
  if (!bytes) {
    // build.mjs stores the module gzip-compressed; the browser's DecompressionStream inflates it.
    const bin = atob(wasmBase64);
    const gz = new Uint8Array(bin.length);
    for (let i = 0; i < bin.length; i++) gz[i] = bin.charCodeAt(i);
    bytes = await new Response(new Blob([gz]).stream().pipeThrough(new DecompressionStream('gzip'))).arrayBuffer();
  }
  return bytes;
}

import benchCsv from '../demo/bench_vs_reference.csv';
const DEMO_FILES = { 'bench_vs_reference.csv': benchCsv };
export async function demoCsv(name) {
  if (!(name in DEMO_FILES)) throw new Error(`demo ${name} is not in this build`);
  return DEMO_FILES[name];
}
