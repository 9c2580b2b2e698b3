// Talks to compute workers started from blob: URLs. A `ComputeWorker` owns one worker; a call is a
// promise; `cancel()` terminates the worker (the only way to stop a running wasm call) and
// the next call starts a fresh one. `pool(n)` spreads independent jobs over n workers.
import { workerSource, wasmBytes } from './platform.js';

let blobUrl;
function workerUrl() {
  const { source, type } = workerSource();
  if (!blobUrl) blobUrl = URL.createObjectURL(new Blob([source], { type: 'text/javascript' }));
  return { url: blobUrl, type };
}

export class ComputeWorker {
  constructor(name) {
    this.name = name;
    this.worker = null;
    this.ready = null;
    this.pending = new Map();
    this.nextId = 1;
    this.info = null;
  }

  start() {
    if (this.ready) return this.ready;
    const { url, type } = workerUrl();
    this.worker = new Worker(url, { type, name: this.name });
    this.worker.onmessage = (e) => this.onMessage(e.data);
    this.worker.onerror = (e) => {
      const err = new Error(`worker ${this.name}: ${e.message || 'failed to start'}`);
      for (const p of this.pending.values()) p.reject(err);
      this.pending.clear();
    };
    this.ready = wasmBytes().then((wasm) => this.send('init', { wasm: wasm.slice(0) })).then((info) => (this.info = info));
    return this.ready;
  }

  onMessage({ id, result, error, progress }) {
    const p = this.pending.get(id);
    if (!p) return;
    if (progress) { p.onProgress && p.onProgress(progress); return; }
    this.pending.delete(id);
    if (error !== undefined) p.reject(new Error(error));
    else p.resolve(result);
  }

  send(op, args, { onProgress, transfer } = {}) {
    const id = this.nextId++;
    return new Promise((resolve, reject) => {
      this.pending.set(id, { resolve, reject, onProgress });
      this.worker.postMessage({ id, op, args }, transfer || []);
    });
  }

  async call(op, args, opts) {
    await this.start();
    return this.send(op, args, opts);
  }

  get busy() { return this.pending.size > 0; }

  cancel() {
    if (!this.worker) return;
    this.worker.terminate();
    const err = new Error('cancelled');
    err.cancelled = true;
    for (const p of this.pending.values()) p.reject(err);
    this.pending.clear();
    this.worker = null;
    this.ready = null;
  }
}

// Runs `jobs` (functions worker => promise) on up to n workers; cancel() stops them all.
export function pool(n, name = 'pool') {
  const workers = Array.from({ length: n }, (_, i) => new ComputeWorker(`${name}-${i}`));
  return {
    workers,
    async run(jobs) {
      const results = new Array(jobs.length);
      let next = 0;
      await Promise.all(workers.map(async (worker) => {
        while (next < jobs.length) {
          const k = next++;
          results[k] = await jobs[k](worker);
        }
      }));
      return results;
    },
    cancel() { workers.forEach((w) => w.cancel()); },
    close() { workers.forEach((w) => w.cancel()); },
  };
}
