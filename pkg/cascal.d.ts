/* tslint:disable */
/* eslint-disable */

/** Frequencies are in cycles per unit of input (1/m, 1/rad, Hz); one-sided PSDs double every bin but DC and Nyquist (scipy.signal). */
export interface KernelPsdOptions { oneSided?: boolean; dx?: number | number[] }
export interface KernelPsdResult { freq: Float64Array; psd: Float64Array; dims: number; variance: number; lines?: { freq: Float64Array; power: Float64Array } }
export interface EstimatorOptions { dx?: number; fs?: number; nperseg?: number; noverlap?: number; nfft?: number; window?: "hann" | "hamming" | "boxcar"; detrend?: "constant" | "linear" | "none" | false; scaling?: "density" | "spectrum"; average?: "mean" | "median"; oneSided?: boolean }
export interface Psd { freq: Float64Array; psd: Float64Array }
export interface UncertaintyPsdOptions extends EstimatorOptions { method?: "exact" | "montecarlo"; samples?: number; seed?: number; includeNoise?: boolean; jitter?: JitterPolicy }
export interface UncertaintyPsdResult extends Psd { stderr?: Float64Array; totalPower: number; jitter?: number; noiseVariance: number; segments: number; nperseg: number; dt?: number }
export type Trajectory = { t: number[] | Float64Array; x: Points } | { profile: "constant"; x0: number; speed: number; dt: number; samples: number } | { profile: "sine"; center: number; amplitude: number; frequency: number; dt: number; samples: number; phase?: number };
export interface CumulativePowerResult { freq: Float64Array; cumulative: Float64Array; total: number; rms: number; sigma1: number; sigma2: number; sigma3: number; rule: "bins" | "trapezoid" }
export type TransferFunction = { num: number[]; den: number[] } | { zeros: (number | [number, number])[]; poles: (number | [number, number])[]; gain: number } | { freq: number[] | Float64Array; re: number[] | Float64Array; im: number[] | Float64Array };
export type SourcePsd = { freq: number[] | Float64Array; psd: number[] | Float64Array } | { white: number } | { kernel: KernelSpec; speed: number; dx?: number };
export interface BudgetSource { name: string; at: "reference" | "input" | "output" | "sensor"; psd: SourcePsd }
export interface BudgetSpec { freq: number[] | Float64Array | { from: number; to: number; points: number }; plant: TransferFunction; controller: TransferFunction; sources: BudgetSource[] }
export interface ErrorPart { psd: Float64Array; variance: number; rms: number }
export interface FrequencyResponse { re: Float64Array; im: Float64Array; magnitude: Float64Array }
export interface BudgetContribution { name: string; at: string; psd: Float64Array; variance: number; rms: number; share: number; rank: number; performance: ErrorPart; knowledge: ErrorPart }
export interface BudgetResult { freq: Float64Array; sensitivity: FrequencyResponse; complementary: FrequencyResponse; processSensitivity: FrequencyResponse; contributions: BudgetContribution[]; total: ErrorPart; performance: ErrorPart; knowledge: ErrorPart; cumulative: Float64Array; ranking: string[]; warnings: string[] }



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
export interface FitRequest { x: Points; y: number[] | Float64Array; kernel: KernelSpec; mean?: MeanSpec; noise?: NoiseSpec; optimize?: OptimizeOptions | false; jitter?: JitterPolicy; engine?: Engine; fourier?: FourierOptions }
export interface Hyperparameter { path: string; name: string; value: number; bounds: [number, number]; fixed: boolean }
export interface KernelInfo { hyperparameters: Hyperparameter[]; inputDims: number }
export interface Prediction { mean: Float64Array; variance: Float64Array; cov?: Float64Array }
export interface CsvTable { columns: string[]; rows: number; data: Record<string, Float64Array>; warnings: string[] }
export interface CsvOptions { delimiter?: "," | ";" | "\t"; units?: string | Record<string, string>; name?: string }



/** Optical set-up (metres). Every field is optional in inputs: omitted fields keep the default. */
export interface OpsMirror { center?: [number, number, number]; normal?: [number, number, number]; radius?: number }
export interface OpsGeometry {
    units?: "m";
    laser?: { position?: [number, number, number]; direction?: [number, number, number] };
    staticMirror?: OpsMirror;
    cpa?: { azimuthOffset?: [number, number, number]; elevationOffset?: [number, number, number]; azimuthMirror?: OpsMirror; elevationMirror?: OpsMirror };
    ptb?: { mirrorOffset?: [number, number, number]; mirror?: OpsMirror };
    ops?: { center?: [number, number, number]; normal?: [number, number, number]; xAxis?: [number, number, number]; halfWidth?: number };
}
export interface OpsPathPoint { surface: string; point: [number, number, number] }
/** x, y in metres on the OPS; null with `reason` when the ray does not reach the sensor. */
export interface OpsForward { x: number | null; y: number | null; valid: boolean; reason?: string; path: OpsPathPoint[] }
export interface OpticalGainOptions { method?: "analytic" | "central"; step?: number; maxCond?: number }
export interface OpticalGain { G: [[number, number], [number, number]]; det: number; cond: number; singularValues: [number, number]; inverse?: [[number, number], [number, number]]; reason?: string; returnLength: number }
/** phiZ / phiX: angle lists, or a count n for the grid 2πk/n. */
export interface DeterminantGrid { phiZ: number[] | Float64Array | number; phiX: number[] | Float64Array | number }
export interface DeterminantMap { det: Float64Array; phiZ: Float64Array; phiX: Float64Array; failures: { i: number; j: number; reason: string }[] }
export interface PrincipalCase { x: Float64Array; y: Float64Array; phiZ: Float64Array; phiX: Float64Array; deltaTheta: [number, number]; winding: number }
export interface AlignmentSpec { phi?: [number, number][]; grid?: { phiZ: number; phiX: number }; random?: number; perturbationsPerOrientation?: number; perturbation?: number; opsNoise?: number; seed?: number; minAbsCosPhiX?: number }
export interface AlignmentData { phiZ: Float64Array; phiX: Float64Array; xOps: Float64Array; yOps: Float64Array; dthetaZ: Float64Array; dthetaX: Float64Array; skipped?: { orientation: number; reason: string }[]; alignedResidual?: number }
export interface OpsInverseOptions { method: "gp" | "ols"; target?: "gain" | "inverse" | "inverseOverCos"; order?: [number, number]; optimize?: OptimizeOptions | false; noiseVariance?: number }
export interface InverseAccuracy { relativeRmsWellConditioned: number; rowsWellConditioned: number; relativeRmsNearSingular: number | null; rowsNearSingular: number; threshold: number }
export interface ClosedLoopSpec { trajectory: { from: [number, number]; to: [number, number]; steps: number } | { theta: [number, number][] }; phi0?: [number, number]; gain?: number; opsNoise?: number; seed?: number }
export interface ClosedLoopRun { thetaZ: Float64Array; thetaX: Float64Array; phiZ: Float64Array; phiX: Float64Array; errorZ: Float64Array; errorX: Float64Array; misalignment: Float64Array; xOps: Float64Array; yOps: Float64Array; valid: boolean[]; lost: { step: number; reason: string }[]; rmsMisalignment: number; maxMisalignment: number }
export interface HallEllipse { offsetSin: number; offsetCos: number; amplitudeSin: number; amplitudeCos: number; phase: number }
export interface ToothErrorStats { psi: number[]; count: number[]; mean: (number | null)[]; lower: (number | null)[]; upper: (number | null)[]; toothMean: (number | null)[]; rms: number }



/** Stage 0: {input, target}; later stages: {input, reference} (readings of the sensor above). */
export type Engine = "auto" | "dense" | "fourier";
export interface FourierOptions { tolerance?: number; maxFeatures?: number }
export interface CascadeStage { input: Points; target?: number[] | Float64Array; reference?: Points; kernel?: KernelSpec; mean?: MeanSpec; noise?: NoiseSpec; optimize?: OptimizeOptions | false; engine?: Engine; fourier?: FourierOptions }
export type Propagation = "full" | "literal" | "diagonal" | "none";
/** One likelihood evaluation while fitting (onProgress). */
export interface ProgressEvent { stage: number; stages: number; evaluation: number; expectedEvaluations: number; maxEvaluations: number; engine: string; estimatedSeconds: number }
export interface CascadeRequest { stages: CascadeStage[]; propagation?: Propagation; optimize?: OptimizeOptions | false; warmStart?: boolean; jitter?: JitterPolicy; engine?: Engine; fourier?: FourierOptions; cvFolds?: number; onProgress?: (event: ProgressEvent) => void }
/** variance = latent + noise + upstream: the honest band for the true value (99 %: mean ± 2.576 √variance). */
export interface BandPrediction { mean: Float64Array; variance: Float64Array; latent: Float64Array; noise: number; upstream: Float64Array; cov?: Float64Array }
export interface CrossValidation { folds: number; seed: number; rms: number; foldRms: number[] }
export interface EngineChoice { name: "dense" | "fourier"; requested: Engine; reason: string; features: number; cost: { dense: number | null; fourier: number | null } }
export interface FitReport { engine: EngineChoice; jitter: number; logMarginalLikelihood: number; optimizer: unknown; warnings: string[] }
export interface CascadeStageReport { engine: string; reason: string; features: number; rows: number; seconds: number; logMarginalLikelihood: number; noiseVariance: number; kernel: KernelSpec; propagatedRank: number; jitter: number; warnings: string[]; optimizer: unknown; crossValidation: CrossValidation | null }
export interface CascadeReport { propagation: Propagation; seconds: number; stages: CascadeStageReport[] }
export interface StageEstimate { engine: string; reason: string; rows: number; bytes: number; withinBudget: boolean; estimatedSeconds: number; message?: string }
export interface CascadeEstimate { ok: boolean; stages: StageEstimate[] }
export interface KernelPreset { id: string; label: string; kernel: KernelSpec; noise: NoiseSpec; optimize: OptimizeOptions; mean: MeanSpec; fourier?: FourierOptions }
export interface LookupRequest { stages: { input: number[] | Float64Array; target?: number[] | Float64Array; reference?: number[] | Float64Array }[]; interpolation?: "cubic" | "linear" }
export interface CpaRequest { stage0: { input: Points; target: number[] | Float64Array }; stage1: { input: Points; reference: Points }; axis: 0 | 1; teeth?: number; form?: "sum" | "product"; propagation?: Propagation; optimize?: OptimizeOptions; cvFolds?: number; referenceNoiseVariance?: number; onProgress?: (event: ProgressEvent) => void }
export type McMethod = "full" | "literal" | "diagonal" | "none" | "lookup";
export interface MonteCarloOptions { case: "2.1" | "2.2"; runs: number; firstRun?: number; seed: number; n1?: number; methods?: McMethod[]; restarts0?: number; restarts1?: number; maxIter?: number; onProgress?: (done: number, total: number) => void }
export interface McSummary { median: number; q25: number; q75: number; mean: number; min: number; max: number; failures: number }
/** J[method][r] is run firstRun + r (NaN where that method's fit failed; counted in summary.failures). */
export interface MonteCarloResult { case: string; seed: number; firstRun: number; runs: number; rejections: number; J: Record<string, Float64Array>; summary: Record<string, McSummary>; winRate: Record<string, number | null>; distribution: { edges: number[]; pdf: Record<string, number[]>; cdf: Record<string, number[]> }; errors: string[] }



/**
 * A fitted cascade f̂_{1→n}.
 */
export class Cascade {
    private constructor();
    free(): void;
    [Symbol.dispose](): void;
    /**
     * Load a cascade file (JSON text or the object `toJSON` returned).
     */
    static fromJSON(file: any): Cascade;
    /**
     * The calibrated value at `xq` and its honest band: `{mean, variance, latent, noise,
     * upstream}` with `variance = latent + noise + upstream`; `{cov: true}` adds the final
     * stage's latent covariance (row-major).
     */
    predict(xq: Points, options: {cov?: boolean} | undefined): BandPrediction;
    /**
     * Per stage: engine and why, rows, seconds, LML, σ², kernel, propagated rank, warnings,
     * optimiser starts, cross-validation.
     */
    report(): CascadeReport;
    /**
     * Stage `k` as a `GpModel` (0 = the first-stage regression).
     */
    stage(k: number): GpModel;
    /**
     * The cascade file as a plain object (`JSON.stringify(cascade)` writes it).
     */
    toJSON(): any;
    readonly nStages: number;
    readonly propagation: string;
}

/**
 * The 2-D periodic bilinear lookup-table cascade (Alternative 2) for one axis; rows in grid
 * order (φ_z outer) as simulateCpa returns them.
 */
export class CpaLookup {
    private constructor();
    free(): void;
    [Symbol.dispose](): void;
    /**
     * Load a model file (JSON text or the object `toJSON` returned); predictions are
     * bit-identical to the saved tables'.
     */
    static fromJSON(file: any): CpaLookup;
    /**
     * Calibrated angle at CPA readings `xq`.
     */
    predict(xq: Points): Float64Array;
    /**
     * The model file (`cascal.cpa-lookup`) as a plain object; `JSON.stringify(lookup)`
     * writes it.
     */
    toJSON(): any;
}

/**
 * A fitted Gaussian-process model.
 */
export class GpModel {
    private constructor();
    free(): void;
    [Symbol.dispose](): void;
    /**
     * k-fold cross-validation at the fitted hyperparameters: `{folds, seed, rms, foldRms}`.
     */
    crossValidate(folds: number, seed: number | undefined): CrossValidation;
    /**
     * Fit `{x, y, kernel, mean?, noise?, optimize?, jitter?, engine?, fourier?}` on the
     * engine `engine` ("auto" by default: exact for the kernel, cheapest for N).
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
     * Engine (name, requested, reason, features, cost estimate), jitter used, final log
     * marginal likelihood, optimiser starts and warnings.
     */
    report(): FitReport;
    /**
     * `n` posterior samples at `xq` (row-major n × M) from a generator seeded with `seed`.
     */
    sample(xq: Points, n: number, seed: number): Float64Array;
    /**
     * The model file as a plain object (so `JSON.stringify(model)` writes it).
     */
    toJSON(): any;
    /**
     * The PSD of this model's modelling uncertainty on `grid` (Algorithm 2, or its exact
     * expectation): Σ = predictive covariance (+ σn²I unless includeNoise is false).
     */
    uncertaintyPsd(grid: Points, options: UncertaintyPsdOptions | undefined): UncertaintyPsdResult;
    /**
     * The engine that fitted the model: "dense" or "fourier".
     */
    readonly engine: string;
}

/**
 * A cascade of lookup tables (Alternative 2, 1-D).
 */
export class LookupCascade {
    private constructor();
    free(): void;
    [Symbol.dispose](): void;
    /**
     * Load a model file (JSON text or the object `toJSON` returned); predictions are
     * bit-identical to the saved cascade's.
     */
    static fromJSON(file: any): LookupCascade;
    /**
     * The calibrated value at first-stage readings `xq` (1-D).
     */
    predict(xq: number[] | Float64Array): {mean: Float64Array};
    /**
     * The model file (`cascal.lookup-cascade`) as a plain object; `JSON.stringify(lookup)`
     * writes it.
     */
    toJSON(): any;
}

/**
 * A fitted inverse optical kinematic model F̂(φ) (GP or OLS).
 */
export class OpsInverse {
    private constructor();
    free(): void;
    [Symbol.dispose](): void;
    /**
     * Relative RMS error on held-out data, split at |cos φx| = `threshold` (default 0.3).
     */
    accuracy(heldout: AlignmentData, threshold?: number | null): InverseAccuracy;
    /**
     * Hyperparameters (GP) or coefficients (OLS).
     */
    describe(): any;
    /**
     * Load a model file (JSON text or the object `toJSON` returned). The GP models are
     * conditioned again, not refitted, so F̂ and Δθ̂ are bit-identical to the saved model's.
     */
    static fromJSON(file: any): OpsInverse;
    /**
     * F̂(φ) = [[f11, f12], [f21, f22]] in rad/m.
     */
    matrix(phi: [number, number]): [[number, number], [number, number]];
    /**
     * Δθ̂ for every row of `data` (only phiZ, phiX, xOps, yOps are used; dtheta* may be zeros).
     */
    predict(data: AlignmentData): {dthetaZ: Float64Array, dthetaX: Float64Array};
    /**
     * Closed-loop alignment (PTB master, CPA slave) driven by this F̂.
     */
    simulateClosedLoop(geometry_js: OpsGeometry, spec: ClosedLoopSpec): ClosedLoopRun;
    /**
     * The model file (`cascal.ops-inverse`) as a plain object; `JSON.stringify(inverse)`
     * writes it.
     */
    toJSON(): any;
    /**
     * Fit time in milliseconds (0 for a model loaded with `fromJSON`: no fit ran).
     */
    readonly fitTimeMs: number;
}

/**
 * Deprecated: use `GpModel.fit({..., engine: "fourier"})`.
 */
export class StructuredGp {
    private constructor();
    free(): void;
    [Symbol.dispose](): void;
    /**
     * Deprecated: `GpModel.fit({...request, engine: "fourier"})`.
     */
    static fit(request: FitRequest): GpModel;
    /**
     * Deprecated: `GpModel.fromJSON(file)`.
     */
    static fromJSON(model: any): GpModel;
}

/**
 * The recommended stage specs `{stages: [stage0, stage1], propagation}` for axis 0 (z) or 1 (x).
 */
export function cpaPreset(options: {teeth?: number; axis: number; form?: "sum" | "product"; referenceNoiseVariance?: number}): any;

/**
 * Cumulative power (low → high frequency), total power, RMS and 1σ/2σ/3σ levels.
 */
export function cumulativePower(freq: number[] | Float64Array, psd: number[] | Float64Array, options: {rule?: "bins" | "trapezoid"} | undefined): CumulativePowerResult;

/**
 * Dynamic error budget (Procedure 2, eq. 3.1–3.3).
 */
export function errorBudget(spec: BudgetSpec): BudgetResult;

/**
 * Which engine each stage of `request` would run on, the memory it needs and the cost
 * model's time, without fitting: `{ok, stages: [{engine, reason, rows, bytes, withinBudget,
 * estimatedSeconds, message?}]}` (`message`: why a stage cannot run and what to change).
 */
export function estimateCascade(request: CascadeRequest): CascadeEstimate;

/**
 * Fit `{stages, propagation?, optimize?, warmStart?, jitter?, engine?, fourier?, cvFolds?,
 * onProgress?}`; `onProgress(event)` is called after every likelihood evaluation.
 */
export function fitCascade(request: CascadeRequest): Cascade;

/**
 * Fit `{stage0: {input, target}, stage1: {input, reference}, axis, teeth?, form?,
 * propagation?, optimize?, cvFolds?, referenceNoiseVariance?, onProgress?}`: the CPA preset
 * with these readings through `fitCascade` (a shorthand; returns the `Cascade`).
 */
export function fitCpa(request: CpaRequest): Cascade;

/**
 * Fit the two tables from `{stage0: {input, target}, stage1: {input, reference}, axis}`.
 */
export function fitCpaLookup(request: {stage0: {input: Points; target: number[] | Float64Array}; stage1: {input: Points; reference: Points}; axis: number}): CpaLookup;

/**
 * Fit `{stages: [{input, target}, {input, reference}, ...], interpolation: "cubic" | "linear"}`.
 */
export function fitLookupCascade(request: LookupRequest): LookupCascade;

/**
 * Fit F̂ to alignment data: `{method: "gp" | "ols", target?, order?, optimize?}`.
 */
export function fitOpsInverse(data: AlignmentData, options: OpsInverseOptions): OpsInverse;

/**
 * det G_opt over φz × φx, row-major with φz outer.
 */
export function gainDeterminantMap(geometry_js: OpsGeometry, grid: DeterminantGrid): DeterminantMap;

/**
 * Unwrapped rotor angle φ = unwrap(atan2(d1, d2))/teeth (eq. C.2–C.3);
 * `{correct: true}` first removes the fitted channel offsets, amplitudes and phase error.
 */
export function hallAngle(d1: number[] | Float64Array, d2: number[] | Float64Array, teeth: number, options: {correct?: boolean} | undefined): Float64Array;

/**
 * The Lissajous-ellipse fit of the two Hall channels (offsets, amplitudes, phase error).
 */
export function hallEllipse(d1: number[] | Float64Array, d2: number[] | Float64Array): HallEllipse;

/**
 * Per-tooth error of a Hall angle against a reference encoder (Figure C.4), motor-phase rad.
 */
export function hallToothStats(hall_phi: number[] | Float64Array, reference: number[] | Float64Array, teeth: number, options: {bins?: number} | undefined): ToothErrorStats;

/**
 * Validate a kernel spec and name every hyperparameter.
 */
export function kernelInfo(kernel: KernelSpec): KernelInfo;

/**
 * K(xa, xb) row-major (`xb` omitted: K(xa, xa) with white noise on its diagonal).
 */
export function kernelMatrix(kernel: KernelSpec, xa: Points, xb: Points | undefined): Float64Array;

/**
 * The page's kernel presets from the core, for `dims` input columns: `[{id, label, kernel,
 * noise, optimize, mean}]`; `cpa` is the CPA preset's stage-1 kernel for `axis` with `teeth`.
 */
export function kernelPresets(options: {dims: number; teeth?: number; axis?: number}): KernelPreset[];

/**
 * The closed-form prior spectrum (Corollary 1) of a stationary kernel at `freqs`
 * (number[] for 1-D, rows for D dimensions).
 */
export function kernelPsd(kernel: KernelSpec, freqs: Points, options: KernelPsdOptions | undefined): KernelPsdResult;

/**
 * Monte Carlo shard `firstRun .. firstRun + runs` of Case 2.1/2.2, single-threaded;
 * `onProgress(done, total)` is called after every run.
 */
export function monteCarloCase2(options: MonteCarloOptions): MonteCarloResult;

/**
 * The default optical set-up (see `crate::ops::geometry` for every choice).
 */
export function opsDefaultGeometry(): OpsGeometry;

/**
 * Trace at CPA orientation `phi = [φz, φx]` and PTB orientation `theta = [θz, θx]`.
 */
export function opsForward(geometry_js: OpsGeometry, phi: [number, number], theta: [number, number]): OpsForward;

/**
 * G_opt, det, cond and F_opt (when well conditioned) at φ*.
 */
export function opticalGain(geometry_js: OpsGeometry, phi: [number, number], options: OpticalGainOptions | undefined): OpticalGain;

/**
 * Parse CSV text: `{columns, rows, data: {name: Float64Array}}`. `options.units` is one unit
 * for every column or `{column: unit}` (rad, mrad, urad, deg, arcsec; converted to radians);
 * `options.name` names the file in errors.
 */
export function parseCsv(text: string, options: CsvOptions | undefined): CsvTable;

/**
 * scipy.signal.periodogram (window "boxcar" by default; `dx` or `fs` required).
 */
export function periodogram(signal_values: number[] | Float64Array, options: EstimatorOptions): Psd;

/**
 * Principal case "A" | "B" | "C" | "D" of thesis §4.3.2 with `n` samples.
 */
export function principalCase(geometry_js: OpsGeometry, _case: string, n: number): PrincipalCase;

/**
 * Thesis Figure 4.10: aligned orientations, PTB perturbations, recorded readings.
 */
export function simulateAlignmentData(geometry_js: OpsGeometry, spec: AlignmentSpec): AlignmentData;

/**
 * One simulated run of Case 2.1/2.2 (eq. 2.38): `{case, seed, n1?, run?}` →
 * `{d2: {y2, y3}, d1: {y1, y2}, rejections, truth: {y1, y3}}` (truth: the J grid and f_{1→3}).
 */
export function simulateCase2(options: {case: "2.1" | "2.2"; seed: number; n1?: number; run?: number}): any;

/**
 * Simulate the §4.5.4 case: `{seed, teeth?: 4, n2?: 25, n1?: 6400}` → stage0 (PTB vs
 * theodolite), stage1 (CPA vs PTB) and heldOut (cell centres), each {truth, ptb, cpa,
 * theodolite} with row-major 2-column points (φ_z, φ_x) in radians.
 */
export function simulateCpa(options: {seed: number; teeth?: number; n2?: number; n1?: number}): any;

/**
 * Closed-loop alignment driven by the true F_opt of the forward model (damped by 1e−3·σ_max
 * near the singular elevations).
 */
export function simulateOpsClosedLoop(geometry_js: OpsGeometry, spec: ClosedLoopSpec): ClosedLoopRun;

/**
 * Spatial → temporal (§3.4): `temporalPsd({freq, psd}, {speed})` (S_t(f) = S_x(f/v)/|v|), or
 * `temporalPsd(model, {trajectory, ...uncertaintyPsd options})` (Procedure 3).
 */
export function temporalPsd(source: Psd | GpModel, options: {speed: number} | (UncertaintyPsdOptions & {trajectory: Trajectory})): Psd | UncertaintyPsdResult;

/**
 * `uncertaintyPsd(model | {cov}, grid, options)`.
 */
export function uncertaintyPsd(source: GpModel | {cov: Float64Array | number[] | number[][]}, grid: Points | undefined, options: UncertaintyPsdOptions | undefined): UncertaintyPsdResult;

/**
 * The crate version.
 */
export function version(): string;

/**
 * scipy.signal.welch (window "hann" by default; `dx` or `fs` required).
 */
export function welch(signal_values: number[] | Float64Array, options: EstimatorOptions): Psd;

export type InitInput = RequestInfo | URL | Response | BufferSource | WebAssembly.Module;

export interface InitOutput {
    readonly memory: WebAssembly.Memory;
    readonly __wbg_cascade_free: (a: number, b: number) => void;
    readonly __wbg_cpalookup_free: (a: number, b: number) => void;
    readonly __wbg_gpmodel_free: (a: number, b: number) => void;
    readonly __wbg_lookupcascade_free: (a: number, b: number) => void;
    readonly __wbg_opsinverse_free: (a: number, b: number) => void;
    readonly __wbg_structuredgp_free: (a: number, b: number) => void;
    readonly cascade_fromJSON: (a: any) => [number, number, number];
    readonly cascade_nStages: (a: number) => number;
    readonly cascade_predict: (a: number, b: any, c: any) => [number, number, number];
    readonly cascade_propagation: (a: number) => [number, number];
    readonly cascade_report: (a: number) => [number, number, number];
    readonly cascade_stage: (a: number, b: number) => [number, number, number];
    readonly cascade_toJSON: (a: number) => [number, number, number];
    readonly cpaPreset: (a: any) => [number, number, number];
    readonly cpalookup_fromJSON: (a: any) => [number, number, number];
    readonly cpalookup_predict: (a: number, b: any) => [number, number, number];
    readonly cpalookup_toJSON: (a: number) => [number, number, number];
    readonly cumulativePower: (a: any, b: any, c: any) => [number, number, number];
    readonly errorBudget: (a: any) => [number, number, number];
    readonly estimateCascade: (a: any) => [number, number, number];
    readonly fitCascade: (a: any) => [number, number, number];
    readonly fitCpa: (a: any) => [number, number, number];
    readonly fitCpaLookup: (a: any) => [number, number, number];
    readonly fitLookupCascade: (a: any) => [number, number, number];
    readonly fitOpsInverse: (a: any, b: any) => [number, number, number];
    readonly gainDeterminantMap: (a: any, b: any) => [number, number, number];
    readonly gpmodel_crossValidate: (a: number, b: any, c: any) => [number, number, number];
    readonly gpmodel_engine: (a: number) => [number, number];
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
    readonly gpmodel_uncertaintyPsd: (a: number, b: any, c: any) => [number, number, number];
    readonly hallAngle: (a: any, b: any, c: number, d: any) => [number, number, number];
    readonly hallEllipse: (a: any, b: any) => [number, number, number];
    readonly hallToothStats: (a: any, b: any, c: number, d: any) => [number, number, number];
    readonly kernelInfo: (a: any) => [number, number, number];
    readonly kernelMatrix: (a: any, b: any, c: any) => [number, number, number];
    readonly kernelPresets: (a: any) => [number, number, number];
    readonly kernelPsd: (a: any, b: any, c: any) => [number, number, number];
    readonly lookupcascade_fromJSON: (a: any) => [number, number, number];
    readonly lookupcascade_predict: (a: number, b: any) => [number, number, number];
    readonly lookupcascade_toJSON: (a: number) => [number, number, number];
    readonly monteCarloCase2: (a: any) => [number, number, number];
    readonly opsDefaultGeometry: () => [number, number, number];
    readonly opsForward: (a: any, b: any, c: any) => [number, number, number];
    readonly opsinverse_accuracy: (a: number, b: any, c: number, d: number) => [number, number, number];
    readonly opsinverse_describe: (a: number) => [number, number, number];
    readonly opsinverse_fitTimeMs: (a: number) => number;
    readonly opsinverse_fromJSON: (a: any) => [number, number, number];
    readonly opsinverse_matrix: (a: number, b: any) => [number, number, number];
    readonly opsinverse_predict: (a: number, b: any) => [number, number, number];
    readonly opsinverse_simulateClosedLoop: (a: number, b: any, c: any) => [number, number, number];
    readonly opsinverse_toJSON: (a: number) => [number, number, number];
    readonly opticalGain: (a: any, b: any, c: any) => [number, number, number];
    readonly parseCsv: (a: any, b: any) => [number, number, number];
    readonly periodogram: (a: any, b: any) => [number, number, number];
    readonly principalCase: (a: any, b: any, c: number) => [number, number, number];
    readonly simulateAlignmentData: (a: any, b: any) => [number, number, number];
    readonly simulateCase2: (a: any) => [number, number, number];
    readonly simulateCpa: (a: any) => [number, number, number];
    readonly simulateOpsClosedLoop: (a: any, b: any) => [number, number, number];
    readonly structuredgp_fit: (a: any) => [number, number, number];
    readonly structuredgp_fromJSON: (a: any) => [number, number, number];
    readonly temporalPsd: (a: any, b: any) => [number, number, number];
    readonly uncertaintyPsd: (a: any, b: any, c: any) => [number, number, number];
    readonly version: () => [number, number];
    readonly welch: (a: any, b: any) => [number, number, number];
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
