// The page: left nav of views, a status bar, hash parameters (#view=…&demo=…&data=…&embed),
// and re-rendering of the current view when the state changes.
import { state, set, subscribe } from './store.js';
import * as compute from './compute.js';
import * as jobs from './jobs.js';
import * as datasets from './datasets.js';
import * as requests from './requests.js';
import * as fitDriver from './fit-driver.js';
import * as demos from './demos.js';
import { DEMOS, startDemo as shownDemo } from './demos.js';
import { CUSTOM, fallbackKernel } from './kernels.js';
import { openText } from './views/data.js';
import { esc } from './dom.js';
import * as data from './views/data.js';
import * as hall from './views/hall.js';
import * as model from './views/model.js';
import * as fit from './views/fit.js';
import * as sweeps from './views/sweeps.js';
import * as calibration from './views/calibration.js';
import * as spectra from './views/spectra.js';
import * as plan from './views/plan.js';
import * as kinematics from './views/kinematics.js';
import * as montecarlo from './views/montecarlo.js';
import * as cpa from './views/cpa.js';
import * as exporter from './views/export.js';
import { mode } from './platform.js';
import { disposePlots } from './plot.js';
import { autosave, startAutosave, unsaved } from './autosave.js';

// To add a view: write a module exporting {id, title, needs?, render(root, ctx)} and list it here.
const VIEWS = [data, model, fit, sweeps, calibration, spectra, plan, kinematics, cpa, montecarlo, exporter];
VIEWS.splice(VIEWS.indexOf(data) + 1, 0, hall); // Hall decoding (App. C) comes before a stage exists

// What views and demos get as `app`: the page's services (compute, jobs, data model,
// requests, fit driver, demo loaders) and the page's own actions.
const ctx = {
  ...compute, ...jobs, ...datasets, ...requests, ...fitDriver,
  loadCase2: demos.loadCase2, loadAlignment: demos.loadAlignment, ALIGNMENT_SPEC: demos.ALIGNMENT_SPEC,
  openText,
  rerender: () => renderView(),
  // The model of a stage whose input count changed: the core's preset of the same id for nd
  // inputs, else the core's first preset, else the builder's default leaf.
  presetFor: async (stage, nd) => {
    const list = await datasets.presetList(nd, stage.teeth || undefined).catch(() => []);
    const p = list.find((x) => x.id === stage.preset) || list[0];
    return p ? { preset: p.id, kernel: p.kernel, noise: p.noise ?? stage.noise, optimize: p.optimize ?? stage.optimize } : { preset: CUSTOM, kernel: fallbackKernel(nd) };
  },
  loadDemo: async (demoId) => {
    const d = DEMOS.find((x) => x.id === demoId);
    if (!d) throw new Error(`#demo=${demoId}: unknown demo (known: ${DEMOS.map((x) => x.id).join(', ')})`);
    if (!d.available()) throw new Error(`demo ${d.label}: ${d.note()}`);
    const r = await d.load(ctx);
    if (r && r.fit) for (const s of state.stages) await fitDriver.fitStage(s);
  },
  openHall: (datasetId, opts) => { hall.select(datasetId, opts); set({ view: 'hall' }); },
  runCpaStudy: (patch) => cpa.runStudy(patch),
  // A record of sweeps in both directions calibrated (the Sweeps view shows it).
  calibrateSweeps: (datasetId) => sweeps.run(datasetId, ctx),
};

// With no hash and no autosaved session on offer, the page opens on the bench demo, fitted,
// under the Data view's "open your CSV" prompt; it is not autosaved (unsaved) and the user's
// first file replaces it (data.js).
async function startDemo() {
  shownDemo.shown = true;
  try { await unsaved(() => ctx.loadDemo('bench')); } catch (e) { shownDemo.shown = false; jobs.status(e.message, 'error'); }
  renderView();
}

function renderNav() {
  const nav = document.getElementById('nav');
  nav.innerHTML = VIEWS.map((v) => {
    const off = v.needs && !compute.has(...v.needs);
    return `<a href="#view=${v.id}" data-view="${v.id}" class="${state.view === v.id ? 'active' : ''} ${off ? 'unavailable' : ''}" title="${off ? esc(`needs ${v.needs.join(', ')} (not in this build)`) : ''}">${esc(v.title)}</a>`;
  }).join('');
  nav.querySelectorAll('a').forEach((a) => {
    a.onclick = (e) => { e.preventDefault(); set({ view: a.dataset.view }); };
  });
}

let rendering = false;
function renderView() {
  if (rendering) return;
  rendering = true;
  try {
    renderNav();
    const v = VIEWS.find((x) => x.id === state.view) || VIEWS[0];
    const root = document.getElementById('view');
    root.dataset.view = v.id;
    const t0 = performance.now();
    disposePlots();
    v.render(root, ctx);
    jobs.syncBusy();
    // Kept for the browser test's long-task diagnosis: how long each view render took.
    (window.__renders ||= []).push({ view: v.id, start: t0, ms: performance.now() - t0 });
  } finally {
    rendering = false;
  }
}

function hashParams() {
  const h = location.hash.replace(/^#/, '');
  const out = {};
  for (const part of h.split('&')) {
    if (!part) continue;
    const i = part.indexOf('=');
    out[decodeURIComponent(i < 0 ? part : part.slice(0, i))] = i < 0 ? '' : decodeURIComponent(part.slice(i + 1));
  }
  return out;
}

// data=<data: URL of a CSV> (base64 or percent-encoded): decoded here, never fetched.
function decodeDataUrl(url) {
  const m = /^data:([^,]*?)(;base64)?,(.*)$/s.exec(url);
  if (!m) throw new Error('#data=: expected a data: URL (data:text/csv;base64,…)');
  if (!m[2]) return decodeURIComponent(m[3]);
  const bin = atob(m[3]);
  return new TextDecoder().decode(Uint8Array.from(bin, (c) => c.charCodeAt(0)));
}

async function boot() {
  const t0 = performance.now();
  jobs.bindStatus(document);
  const params = hashParams();
  if ('embed' in params) document.body.classList.add('embed');
  if (params.view && VIEWS.some((v) => v.id === params.view)) state.view = params.view;
  subscribe(() => renderView());
  renderView();
  window.__uiReadyAt = performance.now();
  try {
    const info = await compute.startQuickWorker();
    document.getElementById('engine').textContent = `cascal ${info.version} · ${mode} · ${info.exports.length} API exports`;
    jobs.status(`engine ready in ${(performance.now() - t0).toFixed(0)} ms`, 'ok');
  } catch (e) {
    jobs.status(`engine failed to start: ${e.message}`, 'error');
    return;
  }
  window.__engineReadyAt = performance.now();
  document.body.dataset.ready = 'engine';
  renderView();
  // Not in embed mode: several embedded copies on one origin would overwrite each other.
  const bare = !Object.keys(params).length;
  if (!('embed' in params)) await startAutosave(document.getElementById('banner'), () => renderView(), () => { if (bare) startDemo(); });
  try {
    if (params.data) await openText(params.name || 'inline.csv', decodeDataUrl(params.data), params.units ? { ...Object.fromEntries(decodeUnits(params.units)) } : {});
    if (params.data && 'fit' in params) for (const s of state.stages) await fitDriver.fitStage(s);
    if (params.demo) await ctx.loadDemo(params.demo);
    if (bare && !autosave.offered) await startDemo();
  } catch (e) {
    jobs.status(e.message, 'error');
  }
  document.body.dataset.ready = 'done';
  renderView();
}

// units=col:unit,col:unit
function decodeUnits(s) {
  return s.split(',').filter(Boolean).map((p) => p.split(':'));
}

window.addEventListener('hashchange', () => {
  const p = hashParams();
  if (p.view && p.view !== state.view && VIEWS.some((v) => v.id === p.view)) set({ view: p.view });
});
window.cascalApp = { state, ctx, autosave, get lastMonteCarlo() { return montecarlo.lastResult(); }, get lastSpectra() { return spectra.lastSpectra; }, get lastCpa() { return cpa.lastStudy(); }, get lastKinematics() { return kinematics.lastFigures(); }, get lastHall() { return hall.lastDecoding(); }, get lastSweeps() { return sweeps.lastSweeps(); } };
boot();
