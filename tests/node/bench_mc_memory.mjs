// The engine's wasm memory over one long monteCarloCase2 call in Node (the size of the
// module's WebAssembly.Memory, sampled in onProgress; it only grows):
//   node tests/node/bench_mc_memory.mjs [runs=2100] [methods=full,none,lookup]
// Measured (Dec 2026): default methods grow 128 KiB every ~1024 runs (at runs 52, 660, 1688
// of 2100: ≈128 B/run, linear; the J values kept are 24 B/run); `none` alone or `lookup` alone
// stays flat after the first ~600 runs; `full` alone flat from run 43 to 1300.
import { readFileSync } from 'node:fs';
import * as cascal from '../../pkg/cascal.js';

const out = cascal.initSync({ module: readFileSync(new URL('../../pkg/cascal_bg.wasm', import.meta.url)) });
const mem = () => out.memory.buffer.byteLength;
const runs = Number(process.argv[2] || 2100);
const methods = process.argv[3] ? process.argv[3].split(',') : undefined;
const steps = [];
let last = mem();
const t0 = Date.now();
cascal.monteCarloCase2({ case: '2.1', runs, seed: 1, ...(methods ? { methods } : {}), onProgress: (done) => { const m = mem(); if (m > last) { steps.push(`run ${done} → ${(m / 1048576).toFixed(3)} MB`); last = m; } } });
console.log(`Case 2.1, ${runs} runs (${methods ? methods.join(', ') : 'default methods'}) in ${((Date.now() - t0) / 1000).toFixed(0)} s; wasm memory ${(mem() / 1048576).toFixed(3)} MB; grew at ${steps.join(', ') || 'no run'}`);
