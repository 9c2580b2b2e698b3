// Node entry of the cascal package: instantiates the bundled wasm synchronously on import.
import { readFileSync } from 'node:fs';
import { initSync } from './cascal.js';

initSync({ module: readFileSync(new URL('./cascal_bg.wasm', import.meta.url)) });

export * from './cascal.js';
export { default } from './cascal.js';
