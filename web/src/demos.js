// Built-in demos and what they load: the bench file, the simulated cascades of Case 2.1/2.2,
// the OPS alignment data, the CPA study and simulated Hall signals; and the bench demo the
// page opens on. Each demo names the API it needs; one whose API is not in this build of
// pkg/ is shown disabled with that reason, never faked. A demo's load(app) gets the page's
// context (main.js): it opens files and views through it, so this module imports no view.
import { state, set } from './store.js';
import { has, quickWorker } from './compute.js';
import { tables, loadDataset } from './datasets.js';
import { status } from './jobs.js';
import { demoCsv } from './platform.js';
import { DEFAULT_TEETH } from './roles.js';

// The bench demo the page opened on (main.js, no hash, no autosave): the user's first file
// or demo replaces it instead of being chained to it as a later stage.
export const startDemo = { shown: false };
export function leaveStartDemo() {
  if (!startDemo.shown) return;
  startDemo.shown = false;
  tables.clear();
  set({ datasets: [], stages: [], fits: {}, previousFits: {}, cascade: null, truth: null });
}

const csvOf = (cols) => {
  const names = Object.keys(cols);
  const n = cols[names[0]].length;
  const lines = [names.join(',')];
  for (let i = 0; i < n; i++) lines.push(names.map((c) => cols[c][i]).join(','));
  return lines.join('\n') + '\n';
};

// Case 2.1/2.2 (eq. 2.38): D2 = (y2 → y3) is stage 0, D1 = (y1 → y2) is stage 1; the truth
// f_{1→3} on the J grid is kept so the Fit view can report J for every method.
export async function loadCase2(which, seed = 1) {
  const d = await quickWorker.call('call', { fn: 'simulateCase2', args: [{ case: which, seed }] });
  const reset = { datasets: [], stages: [], fits: {}, previousFits: {}, cascade: null };
  set(reset);
  tables.clear();
  await loadDataset(`case${which}_D2.csv`, csvOf({ y2: d.d2.y2, y3: d.d2.y3 }));
  await loadDataset(`case${which}_D1.csv`, csvOf({ y1: d.d1.y1, y2: d.d1.y2 }));
  // Case 2's functions are smooth and non-periodic on [0, 1]: a squared exponential per stage,
  // with the starting values, bounds and noise of the Monte Carlo study (crate/simulate:
  // se_kernel(1e-3, 0.3), sim_noise()), so one run here compares with the Monte Carlo view.
  const kernel = { type: 'se', dims: [0], variance: 1e-3, lengthscale: 0.3, bounds: { variance: [1e-8, 1], lengthscale: [1e-2, 10] } };
  const noise = { type: 'gaussian', variance: 1e-6, fixed: false, bounds: [1e-12, 1e-2] };
  const stages = state.stages.map((s, k) => ({ ...s, preset: 'custom', kernel: { ...kernel }, noise: { ...noise }, optimize: { restarts: k === 0 ? 2 : 0, maxIter: 200, seed: k + 1 } }));
  set({ stages, truth: { label: `the 2000-point J grid of Case ${which} (seed ${seed})`, case: which, y1: Array.from(d.truth.y1), y3: Array.from(d.truth.y3), stages: 2 } });
  status(`Case ${which}: D2 ${d.d2.y2.length} points, D1 ${d.d1.y1.length} points (simulateCase2, seed ${seed})`, 'ok');
  return { fit: false };
}

// The alignment data set of the OPS (thesis §4.4.1, Figure 4.10): PTB/CPA orientations, spot positions and the
// perturbations Δθ, from the default geometry.
export const ALIGNMENT_SPEC = { grid: { phiZ: 12, phiX: 8 }, perturbationsPerOrientation: 2, seed: 1 };
export async function loadAlignment() {
  const g = await quickWorker.call('call', { fn: 'opsDefaultGeometry', args: [] });
  const a = await quickWorker.call('call', { fn: 'simulateAlignmentData', args: [g, ALIGNMENT_SPEC] });
  await loadDataset('alignment.csv', csvOf({ phi_z: a.phiZ, phi_x: a.phiX, x_ops: a.xOps, y_ops: a.yOps, dtheta_z: a.dthetaZ, dtheta_x: a.dthetaX }));
  status(`alignment data: ${a.phiZ.length} rows (simulateAlignmentData on opsDefaultGeometry)`, 'ok');
  return { fit: false };
}

// Simulated Hall signals in closed form, made at load time: one rotor rotation at constant
// velocity (the measurement of App. C.2), K samples of φ; the motor phase ψ = Nφ + η(φ) with a
// tooth-repeating error η_H (period 2π/N in φ) and a once-per-rotation error η_L (the two
// categories of §4.1, eq. 4.1), channels with offsets, amplitudes and a phase error (the
// ellipse), Gaussian noise; the reference `ref` is φ itself (App. C.3's Renishaw encoder,
// taken as exact).
export const HALL_DEMO = { teeth: DEFAULT_TEETH, samples: 2000, seed: 1, offsetSin: 0.06, offsetCos: -0.04, amplitudeSin: 1.15, amplitudeCos: 0.9, phase: 0.08, noise: 0.004 };
export function hallDemoCsv(o = HALL_DEMO) {
  let a = o.seed >>> 0;
  const uniform = () => { a = (a + 0x6d2b79f5) >>> 0; let z = a; z = Math.imul(z ^ (z >>> 15), z | 1); z ^= z + Math.imul(z ^ (z >>> 7), z | 61); return ((z ^ (z >>> 14)) >>> 0) / 4294967296; };
  const gauss = () => Math.sqrt(-2 * Math.log(1 - uniform())) * Math.cos(2 * Math.PI * uniform());
  const lines = ['d1,d2,ref'];
  for (let i = 0; i < o.samples; i++) {
    const phi = (2 * Math.PI * i) / o.samples;
    const etaH = 0.03 * Math.sin(3 * o.teeth * phi + 0.4);
    const etaL = 0.02 * Math.sin(phi + 0.5);
    const psi = o.teeth * phi + etaH + etaL;
    const d1 = o.offsetSin + o.amplitudeSin * Math.sin(psi + o.phase) + o.noise * gauss();
    const d2 = o.offsetCos + o.amplitudeCos * Math.cos(psi) + o.noise * gauss();
    lines.push(`${d1.toPrecision(10)},${d2.toPrecision(10)},${phi.toPrecision(15)}`);
  }
  return lines.join('\n') + '\n';
}

// Opens the simulated signals and shows them in the Hall view (a fresh selection there).
export async function loadHallDemo(app) {
  const d = await app.openText('hall_demo.csv', hallDemoCsv(), {});
  app.openHall(d.id, { forgetSent: true });
  return { fit: false };
}

// #demo=cpa&n1=1600&seed=…&teeth=…&propagation=…&form=…
export function hashOverrides() {
  const out = {};
  for (const part of location.hash.replace(/^#/, '').split('&')) {
    const [k, v] = part.split('=').map(decodeURIComponent);
    if (['seed', 'teeth', 'n1', 'restarts', 'maxIter'].includes(k) && Number.isFinite(Number(v))) out[k] = Number(v);
    if (k === 'propagation' && ['full', 'none'].includes(v)) out[k] = v;
    if (k === 'form' && ['product', 'sum'].includes(v)) out[k] = v;
  }
  return out;
}

export const DEMOS = [
  {
    id: 'bench', label: 'Bench vs reference (1-D)', needs: [],
    available: () => true, note: () => 'web/demo/bench_vs_reference.csv (tests/fixtures/make_demo.py)',
    load: async (app) => { await app.openText('bench_vs_reference.csv', await demoCsv('bench_vs_reference.csv'), {}); return { fit: true }; },
  },
  {
    id: 'case2.1', label: 'Case 2.1 (simulated cascade)', needs: ['simulateCase2'],
    available: () => has('simulateCase2'), note: () => (has('simulateCase2') ? 'simulateCase2({case: "2.1"})' : 'needs simulateCase2, not in this build of pkg/'),
    load: () => loadCase2('2.1'),
  },
  {
    id: 'case2.2', label: 'Case 2.2 (simulated cascade)', needs: ['simulateCase2'],
    available: () => has('simulateCase2'), note: () => (has('simulateCase2') ? 'simulateCase2({case: "2.2"})' : 'needs simulateCase2, not in this build of pkg/'),
    load: () => loadCase2('2.2'),
  },
  {
    id: 'alignment', label: 'Alignment (OPS)', needs: ['simulateAlignmentData', 'opsDefaultGeometry'],
    available: () => has('simulateAlignmentData', 'opsDefaultGeometry'), note: () => (has('simulateAlignmentData') ? 'simulateAlignmentData(opsDefaultGeometry(), …)' : 'needs simulateAlignmentData, not in this build of pkg/'),
    load: () => loadAlignment(),
  },
  {
    // Settings from the CPA view (seed 0, 4 teeth, N1 = 6400, propagation none, product
    // kernel by default); a link may override them: #demo=cpa&n1=1600&propagation=full&….
    id: 'cpa', label: '2-DOF CPA (N1 = 6400)', needs: ['simulateCpa', 'cpaPreset', 'fitCpa', 'fitCpaLookup'],
    available: () => has('simulateCpa', 'cpaPreset', 'fitCpa', 'fitCpaLookup'), note: () => (has('simulateCpa', 'cpaPreset', 'fitCpa', 'fitCpaLookup') ? 'simulateCpa, then per axis fitCpa and fitCpaLookup (CPA view)' : 'needs simulateCpa, cpaPreset, fitCpa and fitCpaLookup, not in this build of pkg/'),
    load: async (app) => { await app.runCpaStudy({ source: 'simulate', ...hashOverrides() }); return { fit: false }; },
  },
  {
    // Raw Hall channels d1, d2 and a reference angle, simulated in closed form (hallDemoCsv);
    // opens the Hall view.
    id: 'hall', label: 'Hall encoder signals (App. C)', needs: ['hallAngle', 'hallEllipse', 'hallToothStats'],
    available: () => has('hallAngle', 'hallEllipse', 'hallToothStats'), note: () => (has('hallAngle', 'hallEllipse', 'hallToothStats') ? `d1, d2, ref of one rotor turn, N = ${HALL_DEMO.teeth} teeth, ${HALL_DEMO.samples} samples (closed form, views/hall.js); decoded in the Hall view` : 'needs hallAngle, hallEllipse and hallToothStats, not in this build of pkg/'),
    load: (app) => loadHallDemo(app),
  },
];
