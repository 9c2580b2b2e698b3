// Node entry of the cascal package: instantiates the bundled wasm synchronously on import.
// Its fitGp and fitCascade run the optimiser's starts on worker threads (`threads`,
// cascal.threads.js).
import { readFileSync } from 'node:fs';
import { initSync } from './cascal.js';
import { setModule } from './cascal.threads.js';

const module = new WebAssembly.Module(readFileSync(new URL('./cascal_bg.wasm', import.meta.url)));
initSync({ module });
setModule(module);

export * from './cascal.js';
export { default } from './cascal.js';
export { fitGp, fitCascade } from './cascal.threads.js';
