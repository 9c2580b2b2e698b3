// The plan of a fit whose optimiser starts run on several threads, one optimisation after
// the other (one for fitGp; one per optimised stage for fitCascade), shared by the Node
// entry (worker threads, synchronous) and the page (Web Workers, asynchronous).
//
// `parallelPlan(threads)` is a generator of work items; its driver runs each item with the
// core's batched fit (`fitGpStarts` / `fitCascadeStarts`) and sends the result back:
// - `{ merge: batches }`: one call with these batches on any thread; send back its result.
//   When every optimisation is decided the result holds the finished fit and the plan
//   returns that result.
// - `{ run: [batches, …] }`: one call per entry, on as many threads as there are; send back
//   the array of their `reports` arrays, in the same order.
// Batch i limits the fit's i-th optimisation: `done` holds the reports made so far (in plan
// order) and `run` the starts to make now. A fixed restart count is one item of every start;
// "auto" restarts run `threads` starts at a time, and the core cuts the reports back to the
// prefix at which the serial fit stops, so the fit equals the one-thread fit.

/** Threads when the caller does not say: the cores, at most this many. */
export const DEFAULT_MAX_THREADS = 4;
/** Fits whose largest stage has fewer training rows than this run on one thread unless told
 * otherwise: a worker's start-up (~30 ms in Node, more in a browser) is more than their
 * starts cost. */
export const PARALLEL_MIN_ROWS = 200;

/** Fits whose largest stage has more rows than this run on one thread unless told otherwise:
 * a state-space stage of more rows runs its starts on a subset of this many (the default of
 * `optimize.subsample`), which costs less than what every thread repeats before its starts
 * (the upstream stages' fits and predictions at every row, the sweep's preparation). */
export const PARALLEL_MAX_ROWS = 10_000;

/** Rows of a request's points, in any of the API's forms (`Points` in cascal.d.ts): rows
 * (number[][]), one column (number[] | Float64Array) or row-major `{data, dims}`; 0 for
 * anything else (the core names what is wrong with it). */
export function pointRows(points) {
  if (points == null) return 0;
  if (Array.isArray(points) || ArrayBuffer.isView(points)) return points.length;
  const { data, dims } = points;
  if ((Array.isArray(data) || ArrayBuffer.isView(data)) && Number.isInteger(dims) && dims >= 1) return Math.floor(data.length / dims);
  return 0;
}

/** Threads for a fit whose largest stage has `rows` rows on a machine with `cores` cores,
 * when the caller does not say: the cores, at most DEFAULT_MAX_THREADS, from
 * PARALLEL_MIN_ROWS to PARALLEL_MAX_ROWS rows; else one. */
export function defaultThreads(cores, rows = PARALLEL_MIN_ROWS) {
  if (rows < PARALLEL_MIN_ROWS || rows > PARALLEL_MAX_ROWS) return 1;
  return Math.max(1, Math.min(cores || 1, DEFAULT_MAX_THREADS));
}

/** Whether a batched result holds the finished fit (a GpModel or a Cascade). */
export const finished = (r) => r.model !== undefined || r.cascade !== undefined;

export function* parallelPlan(threads) {
  const decided = [];
  let done = [];
  for (;;) {
    const merged = yield { merge: [...decided, { run: [], done }] };
    if (finished(merged)) return merged;
    // the reports decided the last optimisation and the fit went on to the next
    if (merged.optimization > decided.length) {
      decided.push({ run: [], done });
      done = [];
    }
    const size = merged.agree === null ? merged.planned : threads;
    const queue = [];
    for (let i = done.length; i < Math.min(done.length + size, merged.planned); i++) queue.push(i);
    if (!queue.length) throw new Error('cascal: the batched optimisation did not settle');
    const got = yield { run: queue.map((i) => [...decided, { run: [i], done }]) };
    done = done.concat(got.flat());
  }
}
