// Node entry's `fitGp`: the optimiser's starts (initial point, then the seeded restarts) are
// independent, so with `threads` > 1 they run on worker threads, each with its own instance
// of the wasm module, and the reports are merged in plan order by the core (`fitGpStarts`):
// the model equals the single-threaded fit's, whatever the thread count. `fitGp` stays
// synchronous: the calling thread runs starts itself and blocks on the workers' replies
// (Atomics.wait on a shared counter, replies read with receiveMessageOnPort).
//
// Batching: a fixed `restarts` count is one batch of restarts + 1 starts, handed out one at a
// time to whichever thread is free. `restarts: "auto"` (stop once `agree` starts reached the
// best optimum) runs batches of `threads` starts; after each batch the core cuts the reports
// back to the prefix at which a serial fit would have stopped, so up to threads − 1 starts
// of the last batch are extra work and are not reported.
import { Worker, MessageChannel, receiveMessageOnPort } from 'node:worker_threads';
import { availableParallelism } from 'node:os';
import { fitGp as fitGpSerial, fitGpStarts } from './cascal.js';

/** Threads when `threads` is not given: the cores, at most this many. */
export const DEFAULT_MAX_THREADS = 4;
/** Fits with fewer training rows than this run on one thread unless `threads` is given: a
 * worker's start-up (~30 ms) is more than their starts cost. */
export const PARALLEL_MIN_ROWS = 200;

let wasmModule = null;
const pool = [];
const signal = new Int32Array(new SharedArrayBuffer(4));

/** Called by the Node entry with the compiled module, which every worker instantiates. */
export function setModule(module) {
  wasmModule = module;
}

function rows(x) {
  if (x == null) return 0;
  if (Array.isArray(x) || ArrayBuffer.isView(x)) return x.length;
  if (typeof x === 'object' && Array.isArray(x.data) && Array.isArray(x.shape)) return x.shape[0] ?? 0;
  if (typeof x === 'object' && ArrayBuffer.isView(x.data) && Array.isArray(x.shape)) return x.shape[0] ?? 0;
  return 0;
}

function threadsFor(request) {
  const t = request.threads;
  if (t !== undefined) return Number.isInteger(t) && t >= 1 ? Math.min(t, 256) : 1;
  if (rows(request.x) < PARALLEL_MIN_ROWS) return 1;
  return Math.max(1, Math.min(availableParallelism(), DEFAULT_MAX_THREADS));
}

function worker(i) {
  while (pool.length <= i) {
    const { port1, port2 } = new MessageChannel();
    const w = new Worker(new URL('./cascal.worker.js', import.meta.url), {
      workerData: { module: wasmModule, port: port2, signal },
      transferList: [port2],
    });
    w.unref();
    port1.unref();
    pool.push({ worker: w, port: port1 });
  }
  return pool[i];
}

/** Reports as JSON-safe objects (−∞ becomes null, which the core reads back as −∞). */
const plainReports = (r) => JSON.parse(JSON.stringify(r));

function rethrow(e) {
  const err = new Error(e.message);
  for (const k of Object.keys(e)) if (k !== 'message') err[k] = e[k];
  throw err;
}

/**
 * Run the starts `queue` (plan indices) on this thread and `helpers` workers, handing each
 * free thread the next index; returns [index, report] pairs.
 */
function runStarts(request, done, queue, helpers) {
  const got = [];
  const busy = new Map();
  let failure = null;
  const idle = [];
  for (let i = 0; i < helpers; i++) {
    // No worker (a runtime without worker_threads support for it): the rest run here.
    try {
      idle.push(worker(i));
    } catch {
      break;
    }
  }
  const poll = () => {
    let any = false;
    for (const [w, index] of busy) {
      const m = receiveMessageOnPort(w.port);
      if (!m) continue;
      any = true;
      busy.delete(w);
      idle.push(w);
      if (m.message.error) failure ??= m.message.error;
      else for (const r of JSON.parse(m.message.reports)) got.push([index, r]);
    }
    return any;
  };
  while (queue.length || busy.size) {
    while (idle.length && queue.length && !failure) {
      const w = idle.pop();
      const index = queue.shift();
      busy.set(w, index);
      w.port.postMessage({ request, run: [index], done });
    }
    if (queue.length && !failure) {
      const index = queue.shift();
      const r = fitGpStarts(request, { run: [index], done });
      r.model?.free();
      for (const rep of plainReports(r.reports)) got.push([index, rep]);
      poll();
      continue;
    }
    if (failure) queue.length = 0;
    const before = Atomics.load(signal, 0);
    if (!poll() && busy.size && Atomics.wait(signal, 0, before, 10_000) === 'timed-out') {
      // a worker that died (threadId −1 once it has exited) never replies
      poll();
      for (const [w, index] of busy) {
        if (w.worker.threadId === -1) {
          busy.delete(w);
          pool.splice(pool.indexOf(w), 1);
          failure ??= { message: `cascal: the worker running start ${index} exited` };
        }
      }
    }
  }
  if (failure) rethrow(failure);
  return got;
}

/** `fitGp(request)`; with `request.threads` > 1 (or by default for large fits) the
 * optimiser's starts run on worker threads. Same model as on one thread. */
export function fitGp(request) {
  if (request === null || typeof request !== 'object' || request.optimize === false || !wasmModule) {
    return fitGpSerial(request);
  }
  const threads = threadsFor(request);
  if (threads <= 1) return fitGpSerial(request);
  // Functions (none today) cannot cross to a worker; the request is otherwise cloned as is.
  const plan = fitGpStarts(request, { run: [] });
  if (plan.model) return plan.model; // nothing to optimise
  let done = [];
  for (;;) {
    const size = plan.agree === null ? plan.planned : threads;
    const queue = [];
    for (let i = done.length; i < Math.min(done.length + size, plan.planned); i++) queue.push(i);
    const got = runStarts(request, done, queue, Math.min(threads, queue.length) - 1);
    got.sort((a, b) => a[0] - b[0]);
    done = done.concat(got.map(([, r]) => r));
    const merged = fitGpStarts(request, { run: [], done });
    if (merged.model) return merged.model;
    if (done.length >= plan.planned) throw new Error('cascal: the batched optimisation did not settle');
  }
}
