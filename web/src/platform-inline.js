// The single-file build's engine source (see build.mjs): the worker bundle and the wasm
// module are inlined as strings, so pkg/cascal.html needs no URL at all (file:// works).
import workerBundle from 'cascal:worker-bundle';
import wasmBase64 from 'cascal:wasm-base64';

export const mode = 'single-file';

export function workerSource() {
  return { source: workerBundle, type: 'classic' };
}

let bytes;
export async function wasmBytes() {
  if (!bytes) {
    const bin = atob(wasmBase64);
    const out = new Uint8Array(bin.length);
    for (let i = 0; i < bin.length; i++) out[i] = bin.charCodeAt(i);
    bytes = out.buffer;
  }
  return bytes;
}

import benchCsv from '../demo/bench_vs_reference.csv';
const DEMO_FILES = { 'bench_vs_reference.csv': benchCsv };
export async function demoCsv(name) {
  if (!(name in DEMO_FILES)) throw new Error(`demo ${name} is not in this build`);
  return DEMO_FILES[name];
}
