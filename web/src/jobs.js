// Long jobs and the status bar: the status line, a progress bar (indeterminate until the
// work reports {done, total}), Cancel (terminates the job's workers), and the busy state
// that disables every compute button while a job runs.
import { jobWorker } from './compute.js';
import { pool } from './worker-client.js';
import { AxisProgress } from './fit-progress.js';

let statusEl, progressEl, cancelBtn;
export function bindStatus(root) {
  statusEl = root.querySelector('#status-text');
  progressEl = root.querySelector('#status-progress');
  cancelBtn = root.querySelector('#status-cancel');
}
export function status(text, kind = 'info') {
  if (!statusEl) return;
  statusEl.textContent = text;
  statusEl.dataset.kind = kind;
}

let currentJob = null;
// Every button that starts a computation carries data-compute (and data-off when it is
// unavailable for another reason): while a job runs they are all disabled, on every view,
// and re-enabled when it finishes, fails or is cancelled. main.js calls this after each render.
export function syncBusy(root = document) {
  const busy = currentJob !== null;
  if (busy) document.body.dataset.busy = currentJob; else delete document.body.dataset.busy;
  root.querySelectorAll('[data-compute]').forEach((b) => { b.disabled = busy || b.hasAttribute('data-off'); });
}

// Runs `work(worker, onProgress)` on the job worker with a progress bar (indeterminate until
// the work reports {done, total}) and a Cancel button that terminates the worker.
export async function runJob(label, work, { worker = jobWorker, onCancel } = {}) {
  if (currentJob) throw new Error(`busy: ${currentJob} is running`);
  currentJob = label;
  syncBusy();
  const t0 = performance.now();
  status(`${label} …`, 'busy');
  progressEl.hidden = false;
  progressEl.removeAttribute('value');
  cancelBtn.hidden = false;
  // The progress text (e.g. evaluations and the time left) is shown by the 4 Hz tick, not per
  // event: a fit reports after every likelihood evaluation.
  let detail = '';
  const tick = setInterval(() => status(`${label} … ${((performance.now() - t0) / 1000).toFixed(1)} s${detail ? ` · ${detail}` : ''}`, 'busy'), 250);
  cancelBtn.onclick = () => { (onCancel || (() => worker.cancel()))(); };
  const onProgress = ({ done, total, text }) => {
    if (total > 0) { progressEl.max = total; progressEl.value = done; }
    if (text !== undefined) { detail = text; progressEl.title = text; }
  };
  try {
    const result = await work(worker, onProgress);
    status(`${label}: done in ${((performance.now() - t0) / 1000).toFixed(2)} s`, 'ok');
    return result;
  } catch (e) {
    status(e.cancelled ? `${label}: cancelled` : `${label}: ${e.message}`, e.cancelled ? 'info' : 'error');
    throw e;
  } finally {
    clearInterval(tick);
    progressEl.hidden = true;
    cancelBtn.hidden = true;
    currentJob = null;
    syncBusy();
  }
}
export const jobRunning = () => currentJob !== null;

// Runs one job per axis (or per axis and method: `axes[i].label`, `.first`, `.methods`),
// each in its own worker, all at once; Cancel terminates all of them; a failure in one job
// terminates the others and names its axis. `job(worker, axis, onEvent)` returns the job's
// result. The status bar shows each job's progress and the longest time left.
export async function runAxes(label, axes, methods, job, estimates = []) {
  const workers = pool(axes.length, 'cascal-axis');
  const trackers = axes.map((a, i) => new AxisProgress(a.label ?? (a.name ? `axis ${a.name}` : ''), a.first ?? 0, a.methods ?? methods, estimates[i] ?? null));
  try {
    return await runJob(label, async (_worker, onProgress) => {
      const report = () => {
        // the job's time left: the longest of the axes still running (shown with two or more)
        const running = trackers.filter((t) => !t.done);
        const lefts = running.map((t) => t.secondsLeft());
        const left = running.length > 1 && lefts.every((v) => v !== null) ? Math.max(...lefts) : null;
        onProgress({ done: trackers.reduce((s, t) => s + t.fraction(), 0), total: trackers.length, text: trackers.map((t) => t.text()).join(' · ') + (left === null ? '' : ` · all axes ≈ ${Math.ceil(left)} s left`) });
      };
      return workers.run(axes.map((a, i) => (w) => job(w, a, (ev) => { trackers[i].update(ev); report(); })
        .then((r) => { trackers[i].done = true; report(); return r; })
        .catch((e) => {
          if (!e.cancelled) { e.message = `${a.name ? `axis ${a.name}` : a.label ?? 'axis'}: ${e.message}`; workers.cancel(); }
          throw e;
        })));
    }, { onCancel: () => workers.cancel() });
  } finally {
    workers.close();
  }
}
