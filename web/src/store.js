// A small state store: one plain object, replaced slice by slice; views subscribe to the
// keys they draw. Everything in `state` is serialisable (the session file is a snapshot).
const listeners = new Set();

export const state = {
  view: 'data',
  datasets: [],        // [{id, name, text, units: {column: unit}, table?: {columns, rows}}]
  stages: [],          // [{id, dataset, inputs: [col], target, meanDim, preset, teeth, kernel, noise, optimize}]
  propagation: 'full',
  cascade: null,       // the Fit view's cascade vs baselines (derived: not saved)
  truth: null,         // a simulated case's f_{1→3} on its J grid {label, y1, y3, stages}
  fits: {},            // stage id -> fit result summary (+ model JSON)
  display: { errorUnit: 'urad', angleUnit: 'rad' },
  sweep: { stage: null, axis: 0, fixed: 0, points: 400 },
  mc: { case: '2.1', runs: 40, workers: 2, seed: 1 },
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
