// A worker of the Node entry's thread pool (cascal.threads.js): its own instance of the wasm
// module; runs the starts it is sent with fitGpStarts and replies on its port, then bumps the
// shared counter the blocked caller waits on.
import { workerData } from 'node:worker_threads';
import { initSync, fitGpStarts } from './cascal.js';

initSync({ module: workerData.module });
const { port, signal } = workerData;
port.on('message', ({ request, run, done }) => {
  let reply;
  try {
    const r = fitGpStarts(request, { run, done });
    r.model?.free();
    reply = { reports: JSON.stringify(r.reports) };
  } catch (e) {
    const error = { message: String(e?.message ?? e) };
    for (const k of ['kind', 'field', 'expected', 'got']) if (e && e[k] !== undefined) error[k] = e[k];
    reply = { error };
  }
  port.postMessage(reply);
  Atomics.add(signal, 0, 1);
  Atomics.notify(signal, 0);
});
