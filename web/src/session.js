// The session file: every input (CSV texts, units, roles, kernel specs, options), every
// fitted model file and the cascade comparison's results, so re-opening restores the
// identical state without re-fitting (model files re-condition with the same arithmetic, so
// predictions are bit-identical; the cascade's predictions and J are stored as numbers,
// which JSON round-trips exactly). The autosave (autosave.js) stores this same text.
import { state, set } from './store.js';
import { quickWorker, caps } from './compute.js';
import { tables } from './datasets.js';

export const FORMAT = 'cascal-session';
const SAVED = ['view', 'datasets', 'stages', 'propagation', 'truth', 'fits', 'previousFits', 'cascade', 'cpa', 'cpaResult', 'display', 'sweep', 'mc', 'spectra'];
// Typed arrays (the cascade's xq, means, variances) are written as plain arrays.
const plainArrays = (_k, v) => (ArrayBuffer.isView(v) ? Array.from(v) : v);

export function sessionJSON(space = 1) {
  const s = { format: FORMAT, version: 1, engine: caps.version };
  for (const k of SAVED) s[k] = state[k];
  return JSON.stringify(s, plainArrays, space);
}

// Validates and re-parses everything first; state changes only if all of it succeeds.
export async function openSession(text, name = 'session.json') {
  let s;
  try { s = JSON.parse(text); } catch (e) { throw new Error(`${name}: not JSON (${e.message})`); }
  if (!s || s.format !== FORMAT) throw new Error(`${name}: field "format": expected "${FORMAT}"`);
  for (const k of ['datasets', 'stages', 'fits']) if (typeof s[k] !== 'object' || s[k] === null) throw new Error(`${name}: field "${k}": missing`);
  const parsed = new Map();
  for (const [i, d] of s.datasets.entries()) {
    try { parsed.set(d.id, await quickWorker.call('parseCsv', { text: d.text, name: d.name, units: d.units || {} })); } catch (e) { throw new Error(`${name}: datasets[${i}]: ${e.message}`); }
  }
  for (const [i, st] of s.stages.entries()) {
    const t = parsed.get(st.dataset);
    if (!t) throw new Error(`${name}: stages[${i}].dataset: no dataset "${st.dataset}"`);
    for (const c of [...st.inputs, ...(st.targets || [st.target])]) if (!t.columns.includes(c)) throw new Error(`${name}: stages[${i}]: column "${c}" not in ${t.columns.join(', ')}`);
  }
  for (const [sid, f] of Object.entries(s.fits)) {
    try { await quickWorker.call('load', { ref: { key: f.key, json: f.json, kind: 'gp' } }); } catch (e) { throw new Error(`${name}: fits.${sid}: ${e.message}`); }
  }
  const c = s.cascade;
  if (c !== undefined && c !== null && !(Array.isArray(c.methods) && c.methods.every((m) => Array.isArray(m.mean) && typeof m.name === 'string') && c.xq)) {
    throw new Error(`${name}: field "cascade": expected null or {methods: [{name, mean, …}], xq, …}`);
  }
  const r = s.cpaResult;
  const arr = (v) => Array.isArray(v);
  const cpaOk = (x) => {
    if (!(arr(x.axes) && x.spec && x.axes.every((a) => a.cascade && typeof a.cascade.file === 'string' && arr(a.cascade.trainMean) && arr(a.trainCpa)))) return false;
    if (x.spec.source === 'loaded') return true;
    return arr(x.heldTruth) && x.axes.every((a) => arr(a.cascade.heldMean) && arr(a.cascade.heldVariance) && arr(a.heldTruth) && arr(a.trainTruth) && arr(a.heldCpa));
  };
  if (r !== undefined && r !== null && !cpaOk(r)) {
    throw new Error(`${name}: field "cpaResult": expected null or the CPA view's study {spec, axes: [{cascade: {file, trainMean, …}, lookup, trainCpa, …}], …}`);
  }
  // Stages saved before they had one target per axis.
  s.stages = s.stages.map((st) => (Array.isArray(st.targets) ? st : { ...st, targets: [st.target], chain: 'auto' }));
  tables.clear();
  for (const [k, v] of parsed) tables.set(k, v);
  const patch = {};
  for (const k of SAVED) if (k in s) patch[k] = s[k];
  if (!('truth' in s)) patch.truth = null;
  patch.cascade = s.cascade ?? null;
  patch.cpa = s.cpa ?? null;
  patch.cpaResult = s.cpaResult ?? null;
  patch.previousFits = s.previousFits ?? {};
  if (s.spectra) patch.spectra = { ...state.spectra, ...s.spectra };
  set(patch);
}
