/* tslint:disable */
/* eslint-disable */
export const memory: WebAssembly.Memory;
export const __wbg_gpmodel_free: (a: number, b: number) => void;
export const gpmodel_fit: (a: any) => [number, number, number];
export const gpmodel_fromJSON: (a: any) => [number, number, number];
export const gpmodel_jitter: (a: number) => number;
export const gpmodel_kernel: (a: number) => [number, number, number];
export const gpmodel_logMarginalLikelihood: (a: number) => number;
export const gpmodel_mean: (a: number) => [number, number, number];
export const gpmodel_noise: (a: number) => [number, number, number];
export const gpmodel_predict: (a: number, b: any, c: any) => [number, number, number];
export const gpmodel_report: (a: number) => [number, number, number];
export const gpmodel_sample: (a: number, b: any, c: number, d: number) => [number, number, number];
export const gpmodel_toJSON: (a: number) => [number, number, number];
export const kernelInfo: (a: any) => [number, number, number];
export const kernelMatrix: (a: any, b: any, c: any) => [number, number, number];
export const parseCsv: (a: number, b: number, c: any) => [number, number, number];
export const version: () => [number, number];
export const __wbindgen_malloc: (a: number, b: number) => number;
export const __wbindgen_realloc: (a: number, b: number, c: number, d: number) => number;
export const __wbindgen_free: (a: number, b: number, c: number) => void;
export const __wbindgen_exn_store: (a: number) => void;
export const __externref_table_alloc: () => number;
export const __wbindgen_externrefs: WebAssembly.Table;
export const __externref_table_dealloc: (a: number) => void;
export const __wbindgen_start: () => void;
