/* tslint:disable */
/* eslint-disable */

/** Inputs: rows (number[][]), one column (number[] | Float64Array) or row-major {data, dims}. */
export type Points = number[][] | number[] | Float64Array | { data: number[] | Float64Array; dims: number };
/** A kernel spec, see API.md: leaves se|rbf|matern32|matern52|periodic|linear|constant|white, composites sum|product. */
export type KernelSpec =
| { type: "se" | "rbf" | "matern32" | "matern52"; variance?: number; lengthscale?: number | number[]; dims?: number[]; bounds?: Record<string, [number, number]>; fixed?: string[] }
| { type: "periodic"; variance?: number; lengthscale?: number | number[]; period?: number | number[]; dims?: number[]; bounds?: Record<string, [number, number]>; fixed?: string[] }
| { type: "linear"; lengthscale?: number | number[]; dims?: number[]; bounds?: Record<string, [number, number]>; fixed?: string[] }
| { type: "constant"; value?: number; dims?: number[]; bounds?: Record<string, [number, number]>; fixed?: string[] }
| { type: "white"; variance?: number; dims?: number[]; bounds?: Record<string, [number, number]>; fixed?: string[] }
| { type: "sum"; terms: KernelSpec[] }
| { type: "product"; factors: KernelSpec[] };
export type MeanSpec = { type: "zero" } | { type: "constant"; value: number } | { type: "input"; dim?: number };
export type NoiseSpec =
| { type: "gaussian"; variance?: number; fixed?: boolean; bounds?: [number, number] }
| { type: "fixed"; variances: number[] | Float64Array; variance?: number; fixed?: boolean; bounds?: [number, number] }
| { type: "full"; covariance: number[] | number[][] | Float64Array; variance?: number; fixed?: boolean; bounds?: [number, number] }
| { type: "none" };
export interface OptimizeOptions { restarts?: number; maxIter?: number; seed?: number }
export interface JitterPolicy { initialRelative: number; growth: number; maxRelative: number }
export interface FitRequest { x: Points; y: number[] | Float64Array; kernel: KernelSpec; mean?: MeanSpec; noise?: NoiseSpec; optimize?: OptimizeOptions | false; jitter?: JitterPolicy }
export interface Hyperparameter { path: string; name: string; value: number; bounds: [number, number]; fixed: boolean }
export interface KernelInfo { hyperparameters: Hyperparameter[]; inputDims: number }
export interface Prediction { mean: Float64Array; variance: Float64Array; cov?: Float64Array }
export interface CsvTable { columns: string[]; rows: number; data: Record<string, Float64Array> }
export interface CsvOptions { delimiter?: "," | ";" | "\t"; units?: string | Record<string, string>; name?: string }



/**
 * A fitted Gaussian-process model.
 */
export class GpModel {
    private constructor();
    free(): void;
    [Symbol.dispose](): void;
    /**
     * Fit `{x, y, kernel, mean?, noise?, optimize?, jitter?}`.
     */
    static fit(request: FitRequest): GpModel;
    /**
     * Load a model file (JSON text or the object `toJSON` returned).
     */
    static fromJSON(model: any): GpModel;
    /**
     * Absolute jitter added to the training covariance's diagonal.
     */
    jitter(): number;
    /**
     * The kernel spec with fitted values.
     */
    kernel(): KernelSpec;
    logMarginalLikelihood(): number;
    mean(): MeanSpec;
    /**
     * The noise spec with fitted values.
     */
    noise(): NoiseSpec;
    /**
     * Predictive mean and variance at `xq`; `{cov: true}` adds the row-major covariance.
     */
    predict(xq: Points, options: {cov?: boolean} | undefined): Prediction;
    /**
     * Jitter used, final log marginal likelihood, optimiser starts and warnings.
     */
    report(): any;
    /**
     * `n` posterior samples at `xq` (row-major n × M) from a generator seeded with `seed`.
     */
    sample(xq: Points, n: number, seed: number): Float64Array;
    /**
     * The model file as a plain object (so `JSON.stringify(model)` writes it).
     */
    toJSON(): any;
}

/**
 * Validate a kernel spec and name every hyperparameter.
 */
export function kernelInfo(kernel: KernelSpec): KernelInfo;

/**
 * K(xa, xb) row-major (`xb` omitted: K(xa, xa) with white noise on its diagonal).
 */
export function kernelMatrix(kernel: KernelSpec, xa: Points, xb: Points | undefined): Float64Array;

/**
 * Parse CSV text: `{columns, rows, data: {name: Float64Array}}`. `options.units` is one unit
 * for every column or `{column: unit}` (rad, mrad, urad, deg, arcsec; converted to radians);
 * `options.name` names the file in errors.
 */
export function parseCsv(text: string, options: CsvOptions | undefined): CsvTable;

/**
 * The crate version.
 */
export function version(): string;

export type InitInput = RequestInfo | URL | Response | BufferSource | WebAssembly.Module;

export interface InitOutput {
    readonly memory: WebAssembly.Memory;
    readonly __wbg_gpmodel_free: (a: number, b: number) => void;
    readonly gpmodel_fit: (a: any) => [number, number, number];
    readonly gpmodel_fromJSON: (a: any) => [number, number, number];
    readonly gpmodel_jitter: (a: number) => number;
    readonly gpmodel_kernel: (a: number) => [number, number, number];
    readonly gpmodel_logMarginalLikelihood: (a: number) => number;
    readonly gpmodel_mean: (a: number) => [number, number, number];
    readonly gpmodel_noise: (a: number) => [number, number, number];
    readonly gpmodel_predict: (a: number, b: any, c: any) => [number, number, number];
    readonly gpmodel_report: (a: number) => [number, number, number];
    readonly gpmodel_sample: (a: number, b: any, c: number, d: number) => [number, number, number];
    readonly gpmodel_toJSON: (a: number) => [number, number, number];
    readonly kernelInfo: (a: any) => [number, number, number];
    readonly kernelMatrix: (a: any, b: any, c: any) => [number, number, number];
    readonly parseCsv: (a: number, b: number, c: any) => [number, number, number];
    readonly version: () => [number, number];
    readonly __wbindgen_malloc: (a: number, b: number) => number;
    readonly __wbindgen_realloc: (a: number, b: number, c: number, d: number) => number;
    readonly __wbindgen_free: (a: number, b: number, c: number) => void;
    readonly __wbindgen_exn_store: (a: number) => void;
    readonly __externref_table_alloc: () => number;
    readonly __wbindgen_externrefs: WebAssembly.Table;
    readonly __externref_table_dealloc: (a: number) => void;
    readonly __wbindgen_start: () => void;
}

export type SyncInitInput = BufferSource | WebAssembly.Module;

/**
 * Instantiates the given `module`, which can either be bytes or
 * a precompiled `WebAssembly.Module`.
 *
 * @param {{ module: SyncInitInput }} module - Passing `SyncInitInput` directly is deprecated.
 *
 * @returns {InitOutput}
 */
export function initSync(module: { module: SyncInitInput } | SyncInitInput): InitOutput;

/**
 * If `module_or_path` is {RequestInfo} or {URL}, makes a request and
 * for everything else, calls `WebAssembly.instantiate` directly.
 *
 * @param {{ module_or_path: InitInput | Promise<InitInput> }} module_or_path - Passing `InitInput` directly is deprecated.
 *
 * @returns {Promise<InitOutput>}
 */
export default function __wbg_init (module_or_path?: { module_or_path: InitInput | Promise<InitInput> } | InitInput | Promise<InitInput>): Promise<InitOutput>;
