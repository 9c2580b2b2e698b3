// The calibration report of the session (calibrationReport, built in the worker): every fitted
// cascade (per axis the Fit view's chosen propagation mode, and the CPA view's cascades) or,
// with none, every fitted stage model; the loaded CSV files as read (hashed byte for byte,
// with their units); the CPA view's held-out checks against the simulation's truth; the
// Spectra view's last error budget with its requirement. One self-contained HTML file.
import { state } from './store.js';
import { quickWorker } from './compute.js';
import { methodRows } from './views/cpa.js';
import { lastBudget } from './views/spectra.js';

// The CPA view's held-out results per axis (simulation only: loaded data has no truth).
function cpaValidation(names) {
  const r = state.cpaResult;
  if (!r || !r.axes) return [];
  const out = [];
  for (const a of r.axes) {
    const row = methodRows(a).find((m) => m.key === 'cascade');
    if (!row || row.held == null) continue;
    out.push({ label: `held-out cell centres against the simulation's truth (φ_${['z', 'x'][a.axis]})`, subject: names.get(`cpa-${['z', 'x'][a.axis]}-cascade`), points: a.heldTruth.length, rms: row.held, ...(row.coverage != null ? { coverage99: row.coverage } : {}) });
  }
  return out;
}

// The request for the session: `cascades` are the Export view's cascade entries {id, label,
// ref()}, `stages` its fitted stage models {label, ref()}.
export function reportRequest({ cascades, stages, title }) {
  const chosen = cascades.filter((c) => !/^fit-\d+-[1-9]/.test(c.id)); // the Fit view's first mode per axis
  const subjects = (chosen.length ? chosen : stages).map((s) => ({ name: s.label, ref: s.ref() }));
  if (!subjects.length) throw new Error('report: nothing fitted yet (fit a stage, a cascade or the CPA study first)');
  const names = new Map(chosen.map((c) => [c.id, c.label]));
  const request = {
    subjects,
    files: state.datasets.map((d) => ({ name: d.name, text: d.text, units: d.units || {} })),
    validation: cpaValidation(names),
  };
  if (title) request.title = title;
  if (lastBudget) request.budget = lastBudget;
  return request;
}

// Build the report in the worker → {html, report, seconds}.
export async function buildReport(args) {
  const t0 = performance.now();
  const r = await quickWorker.call('calibrationReport', reportRequest(args));
  return { ...r, seconds: (performance.now() - t0) / 1000 };
}
