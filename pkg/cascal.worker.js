// A worker of the Node entry's thread pool (cascal.threads.js): its own instance of the wasm
// module; runs the batched fit it is sent (fitGpStarts / fitCascadeStarts) and replies on its
// port with the reports, bumping the shared counter the blocked caller waits on. With
// `progress`, every likelihood evaluation is sent ahead of the reply the same way.
import { workerData } from 'node:worker_threads';
import { initSync, fitGpStarts, fitCascadeStarts } from './cascal.js';

initSync({ module: workerData.module });
const { port, signal } = workerData;
const wake = () => {
  Atomics.add(signal, 0, 1);
  Atomics.notify(signal, 0);
};
port.on('message', ({ kind, request, batches, progress }) => {
  let reply;
  try {
    const onProgress = progress ? (ev) => { port.postMessage({ progress: ev }); wake(); } : undefined;
    const r = kind === 'cascade'
      ? fitCascadeStarts(onProgress ? { ...request, onProgress } : request, batches)
      : fitGpStarts(request, batches);
    r.model?.free();
    r.cascade?.free();
    reply = { reports: JSON.stringify(r.reports) };
  } catch (e) {
    const error = { message: String(e?.message ?? e) };
    for (const k of ['kind', 'field', 'expected', 'got']) if (e && e[k] !== undefined) error[k] = e[k];
    reply = { error };
  }
  port.postMessage(reply);
  wake();
});
