// The two CSVs of a 2-DOF bench calibration as a user brings them, in the documented column
// names, made from the simulation (simulateCpa, seed 0, Node, the committed pkg/): stage 0
// `ptb_z,ptb_x,theo_z,theo_x` (PTB against theodolite, 25 rows) and stage 1
// `cpa_z,cpa_x,ptb_z,ptb_x` (CPA Hall encoder against PTB, 6400 rows), radians, every number
// written in full (String(x) is the shortest text that reads back as the same double).
// Usage: node tests/browser/make_user_csvs.mjs [dir]   (default: a fresh temp dir; prints paths)
import { readFileSync, writeFileSync, mkdtempSync, mkdirSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { pathToFileURL } from 'node:url';
import * as cascal from '../../pkg/cascal.js';

let ready = false;
function init() {
  if (!ready) cascal.initSync({ module: readFileSync(new URL('../../pkg/cascal_bg.wasm', import.meta.url)) });
  ready = true;
}

const csv = (names, cols) => {
  const n = cols[0].length;
  const lines = [names.join(',')];
  for (let i = 0; i < n; i++) lines.push(cols.map((c) => String(c[i])).join(','));
  return lines.join('\n') + '\n';
};
const col = (pts, k) => Float64Array.from({ length: pts.data.length / pts.dims }, (_, i) => pts.data[i * pts.dims + k]);

// n1: the device file's rows (a square; default the simulation's 6400).
// Returns {bench, device} paths (and the texts) of the two files written into `dir`.
export function makeUserCsvs(dir = mkdtempSync(join(tmpdir(), 'cascal-user-')), { seed = 0, n1 } = {}) {
  init();
  mkdirSync(dir, { recursive: true });
  const sim = cascal.simulateCpa(n1 ? { seed, n1 } : { seed });
  const s0 = sim.stage0, s1 = sim.stage1;
  const benchText = csv(['ptb_z', 'ptb_x', 'theo_z', 'theo_x'], [col(s0.ptb, 0), col(s0.ptb, 1), col(s0.theodolite, 0), col(s0.theodolite, 1)]);
  const deviceText = csv(['cpa_z', 'cpa_x', 'ptb_z', 'ptb_x'], [col(s1.cpa, 0), col(s1.cpa, 1), col(s1.ptb, 0), col(s1.ptb, 1)]);
  const bench = join(dir, 'bench_ptb_vs_theodolite.csv');
  const device = join(dir, 'cpa_vs_ptb.csv');
  writeFileSync(bench, benchText);
  writeFileSync(device, deviceText);
  return { dir, bench, device, benchText, deviceText };
}

if (import.meta.url === pathToFileURL(process.argv[1] || '').href) {
  const r = makeUserCsvs(process.argv[2]);
  console.log(`${r.bench}\n${r.device}`);
}
