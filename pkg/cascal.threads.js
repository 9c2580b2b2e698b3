// Node entry's `fitGp` and `fitCascade`: the optimiser's starts (initial point, then the
// seeded restarts) are independent, so with `threads` > 1 they run on worker threads, each
// with its own instance of the wasm module, and the reports are merged in plan order by the
// core (`fitGpStarts`, `fitCascadeStarts`; a cascade stage by stage, see cascal.starts.js):
// the fit equals the single-threaded fit, whatever the thread count. Both stay synchronous:
// the calling thread runs starts itself and blocks on the workers' replies (Atomics.wait on
// a shared counter, replies read with receiveMessageOnPort). A cascade's `onProgress` is
// called on the calling thread for every evaluation of every thread, `evaluation` counting
// the stage's evaluations on all of them.
//
// Batching: a fixed `restarts` count is one batch of restarts + 1 starts, handed out one at a
// time to whichever thread is free. `restarts: "auto"` (stop once `agree` starts reached the
// best optimum) runs batches of `threads` starts; after each batch the core cuts the reports
// back to the prefix at which a serial fit would have stopped, so up to threads − 1 starts
// of the last batch are extra work and are not reported.
import { Worker, MessageChannel, receiveMessageOnPort } from 'node:worker_threads';
import { availableParallelism } from 'node:os';
import { fitGp as fitGpSerial, fitGpStarts, fitCascade as fitCascadeSerial, fitCascadeStarts } from './cascal.js';
import { parallelPlan, finished, defaultThreads, pointRows } from './cascal.starts.js';

let wasmModule = null;
const pool = [];
const signal = new Int32Array(new SharedArrayBuffer(4));

/** Called by the Node entry with the compiled module, which every worker instantiates. */
export function setModule(module) {
  wasmModule = module;
}

function threadsFor(request, n) {
  const t = request.threads;
  if (t !== undefined) return Number.isInteger(t) && t >= 1 ? Math.min(t, 256) : 1;
  return defaultThreads(availableParallelism(), n);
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

function rethrow(e) {
  const err = new Error(e.message);
  for (const k of Object.keys(e)) if (k !== 'message') err[k] = e[k];
  throw err;
}

/** The batched fit of `kind` on this thread, one batch per optimisation of the fit. */
const batched = {
  gp: (request, batches) => fitGpStarts(request, batches),
  cascade: (request, batches) => fitCascadeStarts(request, batches),
};

/** Frees the fit a batched call finished (a start's call only needs its reports). */
function freeFit(r) {
  r.model?.free();
  r.cascade?.free();
}

/**
 * Run the batched calls `items` (batch lists) on this thread and `helpers` workers, handing
 * each free thread the next one; returns their reports arrays in the order of `items`.
 * Progress events the workers send go to `onProgress` as they are read.
 */
function runItems(kind, request, items, helpers, onProgress) {
  const got = new Array(items.length);
  const busy = new Map();
  let failure = null;
  const idle = [];
  const queue = items.map((batches, k) => [k, batches]);
  const { onProgress: _, ...portable } = request;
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
    for (const [w, k] of busy) {
      for (let m = receiveMessageOnPort(w.port); m; m = receiveMessageOnPort(w.port)) {
        any = true;
        if (m.message.progress) {
          onProgress?.(m.message.progress);
          continue;
        }
        busy.delete(w);
        idle.push(w);
        if (m.message.error) failure ??= m.message.error;
        else got[k] = JSON.parse(m.message.reports);
        break;
      }
    }
    return any;
  };
  while (queue.length || busy.size) {
    while (idle.length && queue.length && !failure) {
      const w = idle.pop();
      const [k, batches] = queue.shift();
      busy.set(w, k);
      w.port.postMessage({ kind, request: portable, batches, progress: !!onProgress });
    }
    if (queue.length && !failure) {
      const [k, batches] = queue.shift();
      try {
        const r = batched[kind](onProgress ? { ...portable, onProgress } : portable, batches);
        freeFit(r);
        got[k] = JSON.parse(JSON.stringify(r.reports));
      } catch (e) {
        // thrown after the busy workers reply, so no reply is left for the next fit
        failure = { thrown: e };
      }
      poll();
      continue;
    }
    if (failure) queue.length = 0;
    const before = Atomics.load(signal, 0);
    if (!poll() && busy.size && Atomics.wait(signal, 0, before, 10_000) === 'timed-out') {
      // a worker that died (threadId −1 once it has exited) never replies
      poll();
      for (const [w, k] of busy) {
        if (w.worker.threadId === -1) {
          busy.delete(w);
          pool.splice(pool.indexOf(w), 1);
          failure ??= { message: `cascal: the worker running batch ${k} exited` };
        }
      }
    }
  }
  if (failure?.thrown) throw failure.thrown;
  if (failure) rethrow(failure);
  return got;
}

/** Drives parallelPlan with the batched fit of `kind`; returns the finished result. */
function onThreads(kind, request, threads) {
  // Every thread's evaluations of a stage count towards its `evaluation`; a stage already
  // decided, which each later call finishes again from its reports, is not reported again.
  // As on one thread, an exception of `onProgress` stops its calls and is rethrown when the
  // fit returns.
  const counts = [];
  let current = 0;
  let thrown = null;
  const user = request.onProgress;
  const onProgress = typeof user === 'function'
    ? (ev) => {
      if (ev.stage < current || thrown) return;
      current = ev.stage;
      counts[ev.stage] = (counts[ev.stage] ?? 0) + 1;
      try {
        user({ ...ev, evaluation: counts[ev.stage] });
      } catch (e) {
        thrown = { e };
      }
    }
    : undefined;
  const local = onProgress ? { ...request, onProgress } : request;
  const plan = parallelPlan(threads);
  let step = plan.next();
  while (!step.done) {
    const item = step.value;
    if (item.merge) {
      const r = batched[kind](local, item.merge);
      if (!finished(r)) freeFit(r);
      step = plan.next(r);
    } else {
      step = plan.next(runItems(kind, request, item.run, Math.min(threads, item.run.length) - 1, onProgress));
    }
  }
  if (thrown) {
    freeFit(step.value);
    throw thrown.e;
  }
  return step.value;
}

/** `fitGp(request)`; with `request.threads` > 1 (or by default for large fits) the
 * optimiser's starts run on worker threads. Same model as on one thread. */
export function fitGp(request) {
  if (request === null || typeof request !== 'object' || request.optimize === false || !wasmModule) {
    return fitGpSerial(request);
  }
  const threads = threadsFor(request, pointRows(request.x));
  if (threads <= 1) return fitGpSerial(request);
  return onThreads('gp', request, threads).model;
}

/** `fitCascade(request)`; with `request.threads` > 1 (or by default when a stage is large)
 * each stage's optimiser starts run on worker threads. Same cascade as on one thread. */
export function fitCascade(request) {
  if (request === null || typeof request !== 'object' || request.optimize === false || !wasmModule || !Array.isArray(request.stages)) {
    return fitCascadeSerial(request);
  }
  const threads = threadsFor(request, Math.max(0, ...request.stages.map((s) => pointRows(s?.input))));
  if (threads <= 1) return fitCascadeSerial(request);
  return onThreads('cascade', request, threads).cascade;
}
