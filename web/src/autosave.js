// Autosave: the session text (session.js: inputs, settings, fitted models, cascade results)
// is written to this origin's IndexedDB shortly after every change, and on the next load a
// banner offers to restore it. Nothing leaves the machine. While the offer is open nothing
// is written, so a fresh page (or a demo link) cannot overwrite the saved work before the
// user has chosen; Dismiss keeps it until the next change is saved over it.
import { state, subscribe } from './store.js';
import { sessionJSON, openSession } from './session.js';
import { status } from './jobs.js';
import { esc } from './dom.js';

const DB = 'cascal', STORE = 'autosave', KEY = 'session';
const DELAY = 400; // ms after the last change

export const autosave = { armed: false, pending: false, saves: 0, savedAt: null, error: null, offered: false };
let timer = null;
let lastText = null;

function db() {
  return new Promise((resolve, reject) => {
    const r = indexedDB.open(DB, 1);
    r.onupgradeneeded = () => r.result.createObjectStore(STORE);
    r.onsuccess = () => resolve(r.result);
    r.onerror = () => reject(r.error);
  });
}

async function tx(mode, fn) {
  const d = await db();
  try {
    return await new Promise((resolve, reject) => {
      const t = d.transaction(STORE, mode);
      const req = fn(t.objectStore(STORE));
      t.oncomplete = () => resolve(req.result);
      t.onerror = () => reject(t.error);
      t.onabort = () => reject(t.error || new Error('IndexedDB transaction aborted'));
    });
  } finally { d.close(); }
}

export const readSaved = () => tx('readonly', (s) => s.get(KEY));
const write = (record) => tx('readwrite', (s) => s.put(record, KEY));

async function saveNow() {
  timer = null;
  if (!autosave.armed || (!state.datasets.length && !state.cpaResult)) { autosave.pending = false; return; }
  const text = sessionJSON(0);
  if (text === lastText) { autosave.pending = false; return; }
  const savedAt = new Date().toISOString();
  try {
    await write({ savedAt, text, datasets: state.datasets.length, fits: Object.keys(state.fits).length, cascade: !!state.cascade, cpa: !!state.cpaResult });
    lastText = text;
    autosave.saves += 1;
    autosave.savedAt = savedAt;
    autosave.error = null;
    const el = document.getElementById('autosave');
    if (el) el.textContent = `autosaved ${savedAt.slice(11, 19)} UTC`;
  } catch (e) {
    autosave.error = String(e && e.message ? e.message : e);
  }
  // A change that came in while writing schedules its own save.
  autosave.pending = timer !== null;
}

function schedule() {
  if (!autosave.armed) return;
  autosave.pending = true;
  clearTimeout(timer);
  timer = setTimeout(saveNow, DELAY);
}

function arm() {
  autosave.armed = true;
  schedule();
}

// Work whose result is not the user's (the start-up demo, main.js): nothing is written while
// it runs and its state counts as saved, so it never replaces a stored session; the next
// change the user makes is saved as usual.
export async function unsaved(fn) {
  const armed = autosave.armed;
  autosave.armed = false;
  try { return await fn(); } finally {
    lastText = sessionJSON(0);
    autosave.armed = armed;
  }
}

// Called once the engine is up (restoring needs it). Shows the banner when a saved session
// exists; otherwise starts saving at once. `onDismissed` runs after Dismiss.
export async function startAutosave(bannerEl, onRestored, onDismissed) {
  if (typeof indexedDB === 'undefined') { autosave.error = 'IndexedDB is not available here'; return; }
  subscribe(schedule);
  let saved = null;
  try { saved = await readSaved(); } catch (e) { autosave.error = String(e && e.message ? e.message : e); }
  if (!saved || !saved.text) { arm(); return; }
  autosave.offered = true;
  bannerEl.innerHTML = `<span>An autosaved session from <b>${esc(new Date(saved.savedAt).toLocaleString())}</b> is stored in this browser
    (${saved.datasets} data set${saved.datasets === 1 ? '' : 's'}, ${saved.fits} fitted stage${saved.fits === 1 ? '' : 's'}${saved.cascade ? ', a cascade comparison' : ''}${saved.cpa ? ', a CPA study' : ''}).</span>
    <button id="autosave-restore" class="primary small">Restore</button> <button id="autosave-dismiss" class="small">Dismiss</button>`;
  bannerEl.hidden = false;
  bannerEl.querySelector('#autosave-restore').onclick = async () => {
    try {
      await openSession(saved.text, 'autosaved session');
      lastText = saved.text;
      status(`autosaved session of ${new Date(saved.savedAt).toLocaleString()} restored`, 'ok');
      bannerEl.hidden = true;
      arm();
      onRestored?.();
    } catch (e) {
      status(e.message, 'error');
    }
  };
  bannerEl.querySelector('#autosave-dismiss').onclick = () => { bannerEl.hidden = true; arm(); onDismissed?.(); };
}
