// The page's compute workers and what the loaded pkg/ exports. Views and drivers call the
// wasm API only through these workers, never on the page's thread.
import { ComputeWorker } from './worker-client.js';
import { setLeafTable } from './kernels.js';

export const quickWorker = new ComputeWorker('cascal');    // quick calls: parse, predict, kernelInfo
export const jobWorker = new ComputeWorker('cascal-job');  // long calls (fits), cancellable
export const caps = { exports: new Set(), version: '' };
export const has = (...names) => names.every((n) => caps.exports.has(n));

// A free function of the API, run in the quick worker.
export const coreCall = (fn, args) => quickWorker.call('call', { fn, args });

// Starts the quick worker, records the exports and version of the wasm it loaded, and reads
// the core's kernel leaf table for the builder.
export async function startQuickWorker() {
  const info = await quickWorker.start();
  info.exports.forEach((n) => caps.exports.add(n));
  caps.version = info.version;
  setLeafTable(await coreCall('kernelLeaves', []));
  return info;
}
