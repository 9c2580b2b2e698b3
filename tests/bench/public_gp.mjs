// cascal's fitGp in Node/wasm on one request written by tests/bench/public_gp.py.
//   node tests/bench/public_gp.mjs <request.json> <restarts (a number, or "auto" as JSON)>
// Prints one JSON line: {lml, seconds, starts: [{lml, evaluations, iterations}]}; seconds
// is the wall time of the fitGp call alone (the wasm is instantiated before it).
import { readFileSync } from 'node:fs';
import { performance } from 'node:perf_hooks';
import { initSync, fitGp } from '../../pkg/cascal.js';

initSync({ module: readFileSync(new URL('../../pkg/cascal_bg.wasm', import.meta.url)) });

const [reqPath, restartsArg] = process.argv.slice(2);
const req = JSON.parse(readFileSync(reqPath, 'utf8'));
req.optimize = { restarts: JSON.parse(restartsArg), seed: 0 };
const t0 = performance.now();
let model;
try {
  model = fitGp(req);
} catch (e) {
  // one JSON line either way, so the driver reports the message in its table
  console.log(JSON.stringify({ error: e.message }));
  process.exit(0);
}
const seconds = (performance.now() - t0) / 1000;
const opt = model.report().optimizer;
console.log(JSON.stringify({
  lml: model.logMarginalLikelihood(),
  seconds,
  starts: opt.starts.map((s) => ({ lml: s.value, evaluations: s.evaluations, iterations: s.iterations })),
}));
