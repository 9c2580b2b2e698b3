// Node/wasm timing of the thesis §2.5 Monte Carlo, Case 2.1, single-threaded (methods full,
// none, lookup), via the JS API. Rebuild pkg/ first:  .ci/build-pkg
//   node tests/node/bench_case2.mjs [runs=100] [seed=1]
import { readFileSync } from "node:fs";
import { fileURLToPath } from "node:url";
import { dirname, join } from "node:path";
import { initSync, monteCarloCase2 } from "../../pkg/cascal.js";

const root = join(dirname(fileURLToPath(import.meta.url)), "..", "..");
initSync({ module: readFileSync(join(root, "pkg", "cascal_bg.wasm")) });
const runs = Number(process.argv[2] ?? 100);
const seed = Number(process.argv[3] ?? 1);
let calls = 0;
const t0 = performance.now();
const r = monteCarloCase2({ case: "2.1", runs, seed, onProgress: () => { calls++; } });
const sec = (performance.now() - t0) / 1000;
const med = Object.fromEntries(Object.entries(r.summary).map(([k, v]) => [k, v.median]));
console.log(JSON.stringify({ tool: "cascal-wasm", node: process.version, case: "2.1", runs, seed, seconds: sec, secondsPerRun: sec / runs, progressCalls: calls, medianJ: med, winRate: r.winRate["full<none"] }));
if (calls !== runs || r.J.full.length !== runs) process.exit(1);
