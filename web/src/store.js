// A small state store: one plain object, replaced slice by slice; views subscribe to the
// keys they draw. Everything in `state` is serialisable (the session file is a snapshot).
const listeners = new Set();

export const state = {
  view: 'data',
  datasets: [],        // [{id, name, text, units: {column: unit}, table?: {columns, rows}}]
  stages: [],          // [{id, dataset, inputs: [col], target, meanDim, preset, teeth, kernel, noise, optimize}]
  propagation: 'full',
  cascade: null,       // the Fit view's cascade vs baselines (saved: its numbers, not the worker's model)
  cpa: null,           // the CPA view's settings {seed, teeth, n1, propagation, form, restarts?, maxIter?}
  cpaResult: null,     // the CPA view's last study (numbers only: per axis predictions, truths, fit JSON)
  truth: null,         // a simulated case's f_{1→3} on its J grid {label, y1, y3, stages}
  fits: {},            // stage id -> fit result summary (+ model JSON)
  previousFits: {},    // stage id -> the fit its settings changed away from (Fit view only)
  display: { errorUnit: 'urad', angleUnit: 'rad' },
  sweep: { stage: null, axis: 0, fixed: 0, points: 400 },
  // The Sweeps view: its data set, the columns picked by hand ({} : by name), the maps' fit.
  sweeps: { dataset: null, columns: {}, maps: 'quick' },
  mc: { case: '2.1', runs: 40, workers: 2, seed: 1 },
  // Spectra view settings; motion 'speed' (constant v) or 'trajectory' (a CSV of t, x(t)).
  spectra: { stage: null, points: 512, samples: 64, seed: 1, speed: 1, motion: 'speed', trajectory: null,
    plant: '{"num": [1], "den": [1, 0, 0]}', controller: '{"zeros": [-10], "poles": [-1000], "gain": 100000}', disturbance: 1e-6 },
};

export function set(patch) {
  Object.assign(state, patch);
  const keys = Object.keys(patch);
  for (const fn of listeners) fn(keys);
}

export function subscribe(fn) {
  listeners.add(fn);
  return () => listeners.delete(fn);
}

let idCounter = 0;
export function newId(prefix) {
  idCounter += 1;
  return `${prefix}${Date.now().toString(36)}${idCounter}`;
}
