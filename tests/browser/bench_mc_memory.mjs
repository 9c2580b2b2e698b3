// The 12 000-run Case 2.1 Monte Carlo in the page (2 workers), memory before/after:
//   node tests/browser/bench_mc_memory.mjs [runs=12000] [workers=2]
// About half an hour on a 2-vCPU machine; the test suite runs the same measurement on a
// short run (tests/browser/montecarlo-memory.test.mjs).
import { mcMemory, report } from './mc-memory.mjs';

const runs = Number(process.argv[2] || 12000), workers = Number(process.argv[3] || 2);
const r = await mcMemory({ runs, workers, log: (l) => console.log(`  ${l}`) });
console.log(report(r));
const allowance = r.jBytes + 8 * 1048576;
console.log(`page heap growth ${((r.after.used - r.before.used) / 1048576).toFixed(2)} MB vs allowance (J arrays + 8 MB) ${(allowance / 1048576).toFixed(2)} MB: ${r.after.used - r.before.used <= allowance ? 'flat' : 'GROWS'}`);
if (r.errors.length) console.log(`page errors: ${r.errors.join(' | ')}`);
