/* tslint:disable */
/* eslint-disable */

/** A model or cascade to report on: a fitted instance, or its saved file (JSON text or the toJSON object). name: the title of its section (e.g. its file name). */
export interface ReportSubject { name: string; source: GpModel | Cascade | string | GpModelFile | CascadeFile }
/** A measurement file: its name, its text as read (hashed byte for byte) and the units its angle columns were recorded in. */
export interface ReportFile { name: string; text: string; units?: Record<string, "rad" | "mrad" | "urad" | "deg" | "arcsec"> }
/** A held-out check measured by the caller. */
export interface ReportValidation { label: string; points: number; rms: number; coverage99?: number; subject?: string }
export interface CalibrationReportRequest { subjects: ReportSubject[]; files?: ReportFile[]; title?: string; date?: string; correction?: ExportCorrectionOptions; budget?: BudgetSpec; validation?: ReportValidation[] }
export interface ReportStage { index: number; rows: number; inputDims: number; engine: EngineName; engineReason: string; kernel: KernelSpec; mean: MeanSpec; hyperparameters: { path: string; value: number; bounds: [number, number]; fixed: boolean; atBound?: "lower" | "upper" }[]; noiseVariance: number; logMarginalLikelihood: number; jitter: number; optimizer?: [number, number]; seconds?: number; propagatedRank: number; warnings: string[]; residualRms: number; residualMax: number; readingDim?: number; etaRms: number; band99Max: number; band: string; crossValidation?: [number, number]; selection?: Selection; calibratedBand?: [number, number] }
export interface ReportSubjectSummary { name: string; sha256: string; format: "cascal.gp" | "cascal.cascade"; propagation?: Propagation; stages: ReportStage[]; psd: { path: string; dx: number; totalPower: number } | null; psdError?: string; correction: { kind: "trig" | "table"; size: string; interpolation: string; bound: number; measured: number; relative: number; checkPoints: number; band99Max: number } | null; correctionError?: string }
export interface ReportFileSummary { name: string; bytes: number; rows: number; columns: { name: string; unit: string; min: number; max: number }[]; sha256: string; warnings: string[] }
export interface ReportSummary { title: string; date: string; version: string; files: ReportFileSummary[]; subjects: ReportSubjectSummary[]; validation: ReportValidation[]; budget: { rows: { name: string; at: string; rms: number; share: number }[]; totalRms: number; performanceRms: number; knowledgeRms: number; requirement: BudgetRequirementResult | null; warnings: string[] } | null }
/** calibrationReport's result: the self-contained HTML file and its numbers (figures left out). */
export interface CalibrationReport { html: string; report: ReportSummary }



/** An `analyzeSweeps` request. Every column has one value per sample, in sample order; the module takes the numbers in whatever units they come (positions and deviations come back in the reference's units, durations in the time column's). */
export interface SweepsRequest {
    /** The reference readings r[i]. */
    reference: number[] | Float64Array;
    /** The sensor's readings under test: with them, the ISO 230-2 figures of e = sensor − reference. */
    sensor?: number[] | Float64Array;
    /** A velocity column: its sign, beyond the dead band, gives the direction (else the differences of `reference` do). */
    velocity?: number[] | Float64Array;
    /** Sample times, strictly increasing: directions from the rates Δr/Δt, and durations. */
    time?: number[] | Float64Array;
    /** The target positions P_i (default: `grid` cell midpoints of the range every sweep used covers). */
    targets?: number[] | Float64Array;
    /** Targets of the default grid (default 20). */
    grid?: number;
    /** The least span of a sweep used, as a fraction of the widest sweep's (default 0.5): shorter sweeps are left out. */
    minCoverage?: number;
    /** An absolute dead band ≥ 0 (velocity units; reference units per time unit with `time`; per sample otherwise). Default: `deadBandFraction` × the typical magnitude. */
    deadBand?: number;
    /** The dead band as a fraction of the typical magnitude, in (0, 1] (default 0.2). */
    deadBandFraction?: number;
    /** The fewest samples of one direction that make a sweep (default 3); shorter runs are blips. */
    minSweep?: number;
    /** The fewest samples at rest that make a standstill (default 5). */
    minStandstill?: number;
}
/** One sweep: a maximal stretch of motion in one direction (standstills inside it included). */
export interface Sweep {
    /** +1: increasing readings (ISO 230-2's ↑); −1: decreasing (↓). */
    direction: 1 | -1;
    /** Its run number in its direction, from 1 (ISO 230-2's j). */
    run: number;
    /** First and last sample labelled with its direction. */
    start: number;
    end: number;
    /** Its samples labelled with its direction. */
    samples: number;
    /** First and last sample of its path (where the motion starts and stops included). */
    pathStart: number;
    pathEnd: number;
    /** The range of reference readings along its path. */
    min: number;
    max: number;
    /** time[pathEnd] − time[pathStart], null without times. */
    duration: number | null;
}
/** At least `minStandstill` samples at rest (a dwell at a target): excluded from sweeps and fits. */
export interface Standstill { start: number; end: number; count: number; position: number; duration: number | null }
/** What the labels were found from, the typical magnitude and the dead band used. */
export interface SweepDetection { basis: "velocity" | "difference" | "rate"; typicalStep: number; deadBand: number }
/** ISO 230-2 figures of one direction; the ones that need s are null for one run. */
export interface UnidirectionalStats {
    direction: 1 | -1;
    /** n */
    runs: number;
    /** The sweeps that are the runs (indices into `sweeps`). */
    sweeps: number[];
    /** x_ij: deviations[j][i], run j at target i. */
    deviations: number[][];
    /** x̄_i↑ */
    meanDeviation: number[];
    /** s_i↑ = √(Σ (x_ij − x̄_i)² / (n − 1)) */
    standardUncertainty: number[] | null;
    /** R_i↑ = 4 s_i↑ */
    repeatability: number[] | null;
    /** R↑ = max R_i↑ */
    axisRepeatability: number | null;
    /** E↑ = max x̄_i↑ − min x̄_i↑ */
    systematicDeviation: number;
    /** A↑ = max(x̄_i↑ + 2 s_i↑) − min(x̄_i↑ − 2 s_i↑) */
    accuracy: number | null;
}
/** ISO 230-2 figures of both directions together; the ones that need s are null unless both have 2 runs or more. */
export interface BidirectionalStats {
    /** x̄_i = (x̄_i↑ + x̄_i↓) / 2 */
    meanDeviation: number[];
    /** B_i = x̄_i↑ − x̄_i↓ (signed) */
    reversal: number[];
    /** B = max |B_i| */
    axisReversal: number;
    /** B̄ = mean of B_i (signed) */
    meanReversal: number;
    /** R_i = max(2 s_i↑ + 2 s_i↓ + |B_i|, R_i↑, R_i↓) */
    repeatability: number[] | null;
    /** R = max R_i */
    axisRepeatability: number | null;
    /** E = max(x̄_i↑, x̄_i↓) − min(x̄_i↑, x̄_i↓) */
    systematicDeviation: number;
    /** M = max x̄_i − min x̄_i */
    meanDeviationRange: number;
    /** A = max(x̄_i↑ + 2 s_i↑, x̄_i↓ + 2 s_i↓) − min(x̄_i↑ − 2 s_i↑, x̄_i↓ − 2 s_i↓) */
    accuracy: number | null;
}
/** ISO 230-2:2014 figures at the target positions; a direction without runs is null. */
export interface Iso230Stats { targets: number[]; increasing: UnidirectionalStats | null; decreasing: UnidirectionalStats | null; bidirectional: BidirectionalStats | null; excludedSweeps: number[] }
/** A `calibrateSweeps` request: an `analyzeSweeps` request with `sensor` required, and how to fit. */
export interface CalibrateSweepsRequest extends SweepsRequest {
    sensor: number[] | Float64Array;
    /** The `fitGp` fields every map is fitted with, without `x` and `y` (default `{ kernel: "auto", mean: { type: "input", dim: 0 } }`; given fields replace those). */
    fit?: Partial<Omit<FitRequest, "x" | "y">>;
    /** How to treat the direction of travel (default `"auto"`: fit `perDirection` and `directionInput` — only `pooled` when the record moves one way — and keep the lower CV RMS). */
    directionModel?: "auto" | DirectionModel;
}
/** `pooled`: one map for both directions; `perDirection`: one per direction; `directionInput`: one map of (reading, direction ±1), the kernel fitted for the direction with more samples on the reading plus a linear term on the direction (a reversal offset). */
export type DirectionModel = "pooled" | "perDirection" | "directionInput";
/** One way of treating the direction, fitted and scored by blocked cross-validation over every sample in motion. */
export interface DirectionScore { model: DirectionModel; cvRms: number; cvCoverage99: number; kernel: string; seconds: number; error: string | null }
/** What `calibrateSweeps` found, tried and chose. `used`: samples in motion the maps were fitted on; `leftOut`: samples at rest or turning, left out. */
export interface SweepCalibrationReport { analysis: SweepAnalysis; used: number; leftOut: number; scores: DirectionScore[]; chosen: DirectionModel; reason: string }
/** `analyzeSweeps`' result. labels: +1 increasing, −1 decreasing, 0 at rest or turning, one per sample. iso230: null without `sensor` (or without sweeps). */
export interface SweepAnalysis { labels: Int8Array; sweeps: Sweep[]; standstills: Standstill[]; detection: SweepDetection; iso230: Iso230Stats | null; warnings: string[] }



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
export type SourcePsd = number[] | Float64Array | { freq: number[] | Float64Array; psd: number[] | Float64Array } | { white: number } | { kernel: KernelSpec; speed: number; dx?: number };
export interface BudgetSource { name: string; at: "reference" | "input" | "output" | "sensor"; psd: SourcePsd }
/** Procedure 2 step 4: exactly one of rms, variance (units, units²) or psdMask (units²/Hz, linear interpolation), over band [f1, f2] Hz (default: the whole grid). */
export interface BudgetRequirement { rms?: number; variance?: number; psdMask?: { freq: number[] | Float64Array; psd: number[] | Float64Array }; band?: [number, number] }
export interface BudgetSpec { freq: number[] | Float64Array | { from: number; to: number; points: number }; plant: TransferFunction; controller: TransferFunction; sources: BudgetSource[]; requirement?: BudgetRequirement }
/** share: the source's e_t variance in the band over the allowed variance; shrink: the factor by which that source alone must shrink (PSD × 1/shrink) for e_t to meet the requirement exactly (< 1: headroom; null when removing it would not suffice or it has no power in the band). */
export interface BudgetSourceRequirement { name: string; share: number; shrink: number | null }
/** margin = required − achieved (rms / variance), or the smallest mask − PSD of e_t (psd; at worstFrequency). */
export interface BudgetRequirementResult { pass: boolean; unit: "rms" | "variance" | "psd"; required: number; achieved: number; margin: number; worstFrequency: number | null; allowedVariance: number; band: [number, number]; sources: BudgetSourceRequirement[] }
/** lines: spectral lines (periodic / constant kernel sources) after the loop, power in units² at freq Hz; counted in variance. */
export interface ErrorPart { psd: Float64Array; variance: number; rms: number; lines: { freq: Float64Array; power: Float64Array } }
export interface FrequencyResponse { re: Float64Array; im: Float64Array; magnitude: Float64Array }
export interface BudgetContribution { name: string; at: string; psd: Float64Array; variance: number; rms: number; share: number; rank: number; performance: ErrorPart; knowledge: ErrorPart }
export interface BudgetResult { freq: Float64Array; sensitivity: FrequencyResponse; complementary: FrequencyResponse; processSensitivity: FrequencyResponse; contributions: BudgetContribution[]; total: ErrorPart; performance: ErrorPart; knowledge: ErrorPart; cumulative: Float64Array; ranking: string[]; requirement: BudgetRequirementResult | null; warnings: string[] }



/** Inputs: rows (number[][]), one column (number[] | Float64Array) or row-major {data, dims}. */
export type Points = number[][] | number[] | Float64Array | { data: number[] | Float64Array; dims: number };
/** A kernel spec (pkg/README.md, "Data and kernels"): leaves se|rbf|matern12|matern32|matern52|rq|periodic|linear|constant|white|brownian|wrapped_brownian, composites sum|product. */
/** One row of the core's leaf table (`kernelLeaves()`): its hyperparameters, and its settings (fixed numbers of either sign, never optimised, e.g. brownian's origin) when it has any. */
export interface KernelLeaf { type: string; params: { name: string; default: number; perDimension: boolean }[]; settings?: { name: string; default: number }[] }
export type KernelSpec =
| { type: "se" | "rbf" | "matern12" | "matern32" | "matern52"; variance?: number; lengthscale?: number | number[]; dims?: number[]; bounds?: Record<string, [number, number]>; fixed?: string[] }
| { type: "rq"; variance?: number; lengthscale?: number | number[]; alpha?: number; dims?: number[]; bounds?: Record<string, [number, number]>; fixed?: string[] }
| { type: "periodic"; variance?: number; lengthscale?: number | number[]; period?: number | number[]; dims?: number[]; bounds?: Record<string, [number, number]>; fixed?: string[] }
| { type: "linear"; lengthscale?: number | number[]; dims?: number[]; bounds?: Record<string, [number, number]>; fixed?: string[] }
| { type: "constant"; value?: number; dims?: number[]; bounds?: Record<string, [number, number]>; fixed?: string[] }
| { type: "white"; variance?: number; dims?: number[]; bounds?: Record<string, [number, number]>; fixed?: string[] }
| { type: "brownian"; variance?: number; origin?: number; dims?: number[]; bounds?: Record<string, [number, number]>; fixed?: string[] }
| { type: "wrapped_brownian"; variance?: number; period?: number; dims?: number[]; bounds?: Record<string, [number, number]>; fixed?: string[] }
| { type: "sum"; terms: KernelSpec[] }
| { type: "product"; factors: KernelSpec[] };
export type MeanSpec = { type: "zero" } | { type: "constant"; value: number } | { type: "input"; dim?: number };
export type NoiseSpec =
| { type: "gaussian"; variance?: number; fixed?: boolean; bounds?: [number, number] }
| { type: "fixed"; variances: number[] | Float64Array; variance?: number; fixed?: boolean; bounds?: [number, number] }
| { type: "full"; covariance: number[] | number[][] | Float64Array; variance?: number; fixed?: boolean; bounds?: [number, number] }
| { type: "none" };
/** subsample: fits of at least twice as many rows run their starts on one row in k (at most this many: every k-th on the state-space engine, a seeded random sample on the dense one) and refine on all rows (default 10000 state-space, 500 dense; false or 0: off). */
export interface OptimizeOptions { restarts?: number | "auto"; agree?: number; maxRestarts?: number; maxIter?: number; maxEvaluations?: number; seed?: number; subsample?: number | false }
export interface JitterPolicy { initialRelative: number; growth: number; maxRelative: number }
/** `kernel: "auto"` chooses among candidate kernels by blocked cross-validation; `band` (default "calibrated" under auto, else "raw") widens the latent band by the CV band factor; `crossValidation` (default 5 folds up to 5000 rows): false, true or the number of blocked folds. */
export interface FitRequest { x: Points; y: number[] | Float64Array; kernel: KernelSpec | "auto"; mean?: MeanSpec; noise?: NoiseSpec; optimize?: OptimizeOptions | false; jitter?: JitterPolicy; engine?: Engine; fourier?: FourierOptions; threads?: number; band?: "raw" | "calibrated"; crossValidation?: boolean | number }
/** Part of a fit's optimisation (`fitGpStarts`): the planned starts to run now, and the reports of starts 0, 1, … made so far. */
export interface StartBatch { run: number[]; done?: OptimizerStart[] }
/** planned: starts the fit plans (0: nothing to optimise); used: set when `done` decides the optimisation (then `model` is the finished fit, the same as `fitGp`); reports: the starts run, in the order of `run`. */
export interface StartBatchResult { optimization: number; planned: number; used: number | null; agree: number | null; reports: OptimizerStart[]; model?: GpModel }
/** `fitCascadeStarts`: what the cascade's first undecided optimisation (`optimization`, stage by stage) did with its batch, or the finished `cascade`. */
export interface CascadeBatchResult { optimization: number; planned: number; used: number | null; agree: number | null; reports: OptimizerStart[]; cascade?: Cascade }
export interface Hyperparameter { path: string; name: string; value: number; bounds: [number, number]; fixed: boolean }
export interface KernelInfo { hyperparameters: Hyperparameter[]; inputDims: number }
/** Returned 2-D point sets: row-major `data` with `dims` columns (a valid Points input). */
export interface PointSet { data: Float64Array; dims: number }
export interface PredictOptions { cov?: boolean }
/** variance: the latent function's (likelihood noise not included); cov: row-major M × M when asked for. */
export interface Prediction { mean: Float64Array; variance: Float64Array; cov?: Float64Array }
/** A GP model file; `fit` holds the fit report. Older files: format "cascal.structured-gp" (version 1), "cascal.gp" version 1 (dense). */
export interface GpModelFile { format: "cascal.gp" | "cascal.structured-gp"; version: number; engine?: EngineName; kernel: KernelSpec; mean: MeanSpec; noise: NoiseSpec; x: { dims: number; data: number[] }; y: number[]; jitter?: JitterPolicy; fourier?: { tolerance: number; maxFeatures: number }; fit?: { [key: string]: unknown } }
/** The unit a CSV column was read in (pkg/README.md, parseCsv). */
export interface CsvUnit {
    /** As written in the header or units row (`deg` of `PTB az [deg]`), or the option's unit name. */
    unit: string;
    /** What the column measures. */
    quantity: "angle" | "angularVelocity" | "length" | "velocity" | "time" | "voltage" | "other";
    /** The unit of the column's values in `data`: rad, rad/s, m, m/s, s, V, A, Hz; an unknown or other unit as written. */
    stored: string;
    /** value in `data` = value in the file × factor (1 for a unit kept as read). */
    factor: number;
    /** "header": the header cell or the units row below it; "options": `CsvOptions.units`. */
    source: "header" | "options";
}
/** A parsed CSV table (parseCsv). */
export interface CsvTable {
    /** Column names in file order, without their units (`PTB az` of the header cell `PTB az [deg]`). */
    columns: string[];
    /** Number of data rows. */
    rows: number;
    /** One Float64Array per column, in SI units: angles in rad, lengths in m, times in s (see `units`); a column without a unit as read. */
    data: Record<string, Float64Array>;
    /** Probable mistakes, the values kept as read: an angle column spanning many turns, a unit cascal does not know, rows repeating an earlier row exactly. */
    warnings: string[];
    /** The lines above the header (a metadata block, comments) as [key, value] pairs in file order; free text has the key "". */
    metadata: [string, string][];
    /** The unit of each column that has one (from the header or the options), by column name. */
    units: Record<string, CsvUnit>;
    /** The column holding the time (`t`, `time`, `timestamp`, or a time unit such as `[s]`), its values in seconds; null when there is none. */
    timeColumn: string | null;
    /** The delimiter the cells are separated by (detected unless given). */
    delimiter: "," | ";" | "\t";
    /** The decimal separator of the numbers ("," only with ";" or tab). */
    decimal: "." | ",";
    /** 1-based line of the header row (below a metadata block it is not 1). */
    headerLine: number;
}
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
/** mean: rows (Δθ̂_z, Δθ̂_x) in rad; variance: the same in rad² (GP with target "inverse"), null where the model has no band. */
export interface InversePrediction { mean: PointSet; variance: PointSet | null }
export type OpsInverseDescription =
| { type: "gp"; target: "inverse" | "gain"; kernel: [KernelSpec, KernelSpec]; noise: [NoiseSpec, NoiseSpec]; logMarginalLikelihood: [number, number]; units: string }
| { type: "ols"; target: "inverse" | "gain" | "inverseOverCos"; order: [number, number]; rank: number; coefficients: [number[], number[]] }
| { type: "true"; damping: number };
export type OpsInverseFile = { format: "cascal.ops-inverse"; version: number } & (
| { method: "gp"; target: "inverse" | "gain"; models: [GpModelFile, GpModelFile] }
| { method: "ols"; target: "inverse" | "gain" | "inverseOverCos"; order: [number, number]; rank: number; coefficients: [number[], number[]] }
| { method: "true"; geometry: OpsGeometry; damping: number });
export interface InverseAccuracy { relativeRmsWellConditioned: number; rowsWellConditioned: number; relativeRmsNearSingular: number | null; rowsNearSingular: number; threshold: number }
export interface ClosedLoopSpec { trajectory: { from: [number, number]; to: [number, number]; steps: number } | { theta: [number, number][] }; phi0?: [number, number]; gain?: number; opsNoise?: number; seed?: number }
export interface ClosedLoopRun { thetaZ: Float64Array; thetaX: Float64Array; phiZ: Float64Array; phiX: Float64Array; errorZ: Float64Array; errorX: Float64Array; misalignment: Float64Array; xOps: Float64Array; yOps: Float64Array; valid: boolean[]; lost: { step: number; reason: string }[]; rmsMisalignment: number; maxMisalignment: number }
export interface HallEllipse { offsetSin: number; offsetCos: number; amplitudeSin: number; amplitudeCos: number; phase: number }
export interface ToothErrorStats { psi: number[]; count: number[]; mean: (number | null)[]; lower: (number | null)[]; upper: (number | null)[]; toothMean: (number | null)[]; rms: number }



/** Options of exportCorrection: the form (auto: trig when the kernel has a Fourier basis and no table option is given), the table's resolution (points, or the worst-case deviation maxDeviation it must meet, not both), interpolation (linear / cubic in 1-D, bilinear in 2-D), the domain ([lo, hi] per input; default the period or the training range), the Fourier tolerance of a dense model's trig export, input names, and the C symbol prefix (default "cascal"). */
export interface ExportCorrectionOptions { kind?: "auto" | "trig" | "table"; points?: number | number[]; maxDeviation?: number; interpolation?: "linear" | "cubic" | "bilinear"; domain?: [number, number][]; tolerance?: number; inputNames?: string[]; prefix?: string }
/** Deviation of the correction from the model's mean: measured on the check grid (10× the table's density), and bound, the worst case over the whole domain. */
export interface CorrectionDeviation { stated?: number; measured: number; bound: number; relative: number; range: number; at: number[]; checkPoints: number }
/** A cascal.correction file: f(x) = mean(x) + Σ_k cos_k cos(2π f_k·x) + sin_k sin(2π f_k·x) (kind "trig", frequencies in cycles per input unit), or mean(x) + the table interpolated at x (kind "table": node i at start + i·step; periodic dimensions wrap, others clamp). */
export interface CorrectionFile {
    format: "cascal.correction"; version: 1; kind: "trig" | "table"; inputDims: number; inputNames?: string[];
    mean: { type: "zero" } | { type: "constant"; value: number } | { type: "input"; dim: number };
    terms?: { frequencyUnit: "cycles per input unit"; frequencies: number[][]; cos: number[]; sin: number[] };
    table?: { nodes: number[]; start: number[]; step: number[]; periodic: boolean[]; values: number[]; cubic?: { b: number[]; c: number[]; d: number[] } };
    interpolation: "trigonometric" | "linear" | "cubic" | "bilinear";
    domain: { lo: number; hi: number; periodic: boolean }[];
    maxDeviation: CorrectionDeviation; band99Max: number; band99At: number[]; bandCheckPoints: number;
    source: { format: "cascal.gp" | "cascal.cascade"; engine: EngineName; stages: number; propagation?: Propagation; kernel: KernelSpec; trainingPoints: number; features?: number; tolerance?: number };
}
/** exportCorrection's result: the correction and its three file texts (c: a C99 header with <prefix>_correction and <prefix>_correction_f). */
export interface ExportedCorrection { correction: CorrectionFile; json: string; csv: string; c: string }



/** Stage 0: {input, target}; later stages: {input, reference} (readings of the sensor above). */
/** The engine a fit asks for; `EngineName` is the one that ran. */
export type Engine = "auto" | "dense" | "fourier" | "statespace";
export type EngineName = "dense" | "fourier" | "statespace";
export interface FourierOptions { tolerance?: number; maxFeatures?: number }
/** `kernel: "auto"`: chosen at fit time by blocked cross-validation on the stage's own targets (a later stage's: the stage above's predictions). */
export interface CascadeStage { input: Points; target?: number[] | Float64Array; reference?: Points; kernel?: KernelSpec | "auto"; mean?: MeanSpec; noise?: NoiseSpec; optimize?: OptimizeOptions | false; engine?: Engine; fourier?: FourierOptions }
export type Propagation = "full" | "literal" | "diagonal" | "none";
/** One likelihood evaluation while fitting (onProgress). */
export interface ProgressEvent { stage: number; stages: number; evaluation: number; expectedEvaluations: number; maxEvaluations: number; engine: EngineName; estimatedSeconds: number }
export interface CascadeRequest { stages: CascadeStage[]; propagation?: Propagation; optimize?: OptimizeOptions | false; warmStart?: boolean; band?: "raw" | "calibrated"; jitter?: JitterPolicy; engine?: Engine; fourier?: FourierOptions; cvFolds?: number; threads?: number; onProgress?: (event: ProgressEvent) => void }
/** The parts of a cascade's band: the final stage's latent variance, its noise variance σ² and the variance carried from the stages above. */
export interface BandParts { latent: Float64Array; noise: number; upstream: Float64Array }
/** variance = parts.latent + parts.noise + parts.upstream: the honest band for the true value (99 %: mean ± 2.576 √variance). */
export interface BandPrediction { mean: Float64Array; variance: Float64Array; parts: BandParts; cov?: Float64Array }
/** A lookup table's prediction: tables carry no uncertainty, so `variance` is null (not zeros). */
export interface LookupPrediction { mean: Float64Array; variance: null }
/** One optimiser start: where it began and ended, the log marginal likelihood reached, and why it stopped. */
export interface OptimizerStart { start: number[]; theta: number[]; value: number; iterations: number; evaluations: number; failedEvaluations: number; termination: string; projectedGradient?: number }
/** The best start's hyperparameters (log scale) and value, and every start. */
/** A distinct optimum: the starts (indices into `starts`) that ended there, best first; `midpointValue` for the runner-up within 2 nats of the best. */
export interface OptimizerOptimum { theta: number[]; value: number; starts: number[]; midpointValue?: number | null }
/** The subset a subsampled optimisation's first `starts` starts ran on: `rows` of `total` rows, one in `stride` (every `stride`-th in input order, or with `random` a seeded random sample: the dense engine); the later starts refined their optima on all rows, and when a refinement moved θ by more than a factor 10 (`rejected`) every start ran again on all rows after them. */
export interface OptimizerSubsample { rows: number; total: number; stride: number; random: boolean; starts: number; rejected: boolean }
export interface OptimizerReport { theta: number[]; value: number; starts: OptimizerStart[]; optima: OptimizerOptimum[]; stop: string; subsample?: OptimizerSubsample }
/** k-fold cross-validation at the fitted hyperparameters. `coverage90`/`coverage99`: fraction of held-out targets inside mean ± z √(latent + noise variance); `bandScale`: the least factor (≥ 1) on the latent standard deviation that makes both bands, s² latent + `bandFloor` + noise, hold their nominal share; `bandFloor`: the white scatter of the targets (replicates and neighbours' pseudo-residuals, and the part of the held-out error a narrower gap would not shrink) that the noise variance does not carry; `pairedRms`: the held-out RMS with pairs of neighbouring rows held out (blocked folds of one row on one input). Blocked folds on one input never hold out its least or greatest input. `block`: rows per block for blocked folds, null for shuffled ones. */
export interface CrossValidation { folds: number; seed: number; block: number | null; rms: number; foldRms: number[]; pairedRms?: number; coverage90: number; coverage99: number; bandScale: number; bandFloor: number; calibratedCoverage90: number; calibratedCoverage99: number }
export interface EngineChoice { name: EngineName; requested: Engine; reason: string; features: number; cost: { dense: number | null; fourier: number | null; statespace: number | null } }
/** optimizer: null when the fit kept the given hyperparameters (optimize: false). */
/** One candidate of `kernel: "auto"`: its blocked-CV RMS, the RMS the choice compares (`queryRms`: for the table-equivalent candidate its CV RMS carried to a query between the samples, else the CV RMS) and raw band coverage, the band factor that makes the bands hold, LML and seconds (NaN scores and `error` when its fit failed). */
export interface CandidateScore { name: string; kernel: KernelSpec | null; cvRms: number; queryRms: number; cvCoverage90: number; cvCoverage99: number; bandScale: number; logMarginalLikelihood: number; noiseVariance: number; seconds: number; error: string | null }
/** What `kernel: "auto"` compared (candidates and lookup tables on the same blocked folds) and chose, and why; `tableWins`: a lookup table had the lowest query RMS. */
export interface Selection { folds: number; block: number; candidates: CandidateScore[]; tables: { interpolation: "linear" | "cubic"; cvRms: number; queryRms: number }[]; chosen: number; tableWins: boolean; reason: string }
/** `crossValidation`: the fit's blocked cross-validation (absent with `crossValidation: false`); `bandScale` (absent when 1): the factor the calibrated band puts on the latent standard deviation; `bandFloor` (absent when 0): the variance it adds to every latent variance; `selection`: what `kernel: "auto"` compared. */
export interface FitReport { engine: EngineChoice; jitter: number; logMarginalLikelihood: number; optimizer: OptimizerReport | null; warnings: string[]; optimum: number; crossValidation?: CrossValidation; bandScale?: number; bandFloor?: number; selection?: Selection }
export interface CascadeStageReport { engine: EngineName; reason: string; features: number; rows: number; seconds: number; logMarginalLikelihood: number; noiseVariance: number; kernel: KernelSpec; propagatedRank: number; jitter: number; warnings: string[]; optimizer: OptimizerReport | null; crossValidation: CrossValidation | null; bandScale: number; bandFloor: number; selection: Selection | null }
export interface CascadeReport { propagation: Propagation; seconds: number; stages: CascadeStageReport[] }
export interface StageEstimate { engine: EngineName; reason: string; rows: number; bytes: number; withinBudget: boolean; estimatedSeconds: number; message?: string }
export interface CascadeEstimate { ok: boolean; stages: StageEstimate[] }
/** `kernel: "auto"` (the last preset): the kernel is chosen at fit time by blocked cross-validation. */
export interface KernelPreset { id: string; label: string; kernel: KernelSpec | "auto"; noise: NoiseSpec; optimize: OptimizeOptions; mean: MeanSpec; fourier?: FourierOptions }
export interface LookupRequest { stages: { input: number[] | Float64Array; target?: number[] | Float64Array; reference?: number[] | Float64Array }[]; interpolation?: "cubic" | "linear" }
/** A stage spec of a preset: add input / target (stage 0) or input / reference (later stages) for fitCascade. */
export interface PresetStage { kernel: KernelSpec; mean: MeanSpec; noise: NoiseSpec; optimize?: OptimizeOptions | false; engine?: Engine; fourier?: FourierOptions }
export interface CpaPresetOptions { axis: 0 | 1; teeth?: number; form?: "sum" | "product"; referenceNoiseVariance?: number }
export interface CpaPreset { stages: [PresetStage, PresetStage]; propagation: Propagation }
export interface KernelPresetOptions { dims: number; teeth?: number; axis?: number }
export interface CpaSimulationOptions { seed: number; teeth?: number; n2?: number; n1?: number }
/** Row-major 2-column points (φ_z, φ_x) in radians: the true angles, the PTB's, the CPA's and the theodolite's readings. */
export interface CpaSet { truth: PointSet; ptb: PointSet; cpa: PointSet; theodolite: PointSet }
export interface CpaSimulation { stage0: CpaSet; stage1: CpaSet; heldOut: CpaSet }
export interface CpaLookupRequest { stage0: { input: Points; target: number[] | Float64Array }; stage1: { input: Points; reference: Points }; axis: 0 | 1 }
export interface Case2Options { case: "2.1" | "2.2"; seed: number; n1?: number; run?: number }
/** D2: bench y2 vs reference y3; D1: device y1 vs bench y2; truth: f_{1→3} on the J grid. */
export interface Case2Simulation { case: "2.1" | "2.2"; d2: { y2: Float64Array; y3: Float64Array }; d1: { y1: Float64Array; y2: Float64Array }; truth: { y1: Float64Array; y3: Float64Array }; rejections: number }
/** A cascade file: every stage's model file, its reference readings (later stages) and cross-validation. */
export interface CascadeFile { format: "cascal.cascade"; version: number; propagation: Propagation; stages: { model: GpModelFile; propagatedRank: number; seconds: number; reference?: { dims: number; data: number[] }; crossValidation?: CrossValidation | null }[] }
export interface LookupCascadeFile { format: "cascal.lookup-cascade"; version: number; interpolation: "cubic" | "linear"; stages: { nodes: number[]; values: number[] }[] }
export interface CpaLookupFile { format: "cascal.cpa-lookup"; version: number; axis: 0 | 1; stages: { nodes: [number, number]; period: [number, number]; values: number[] }[] }
export interface CpaRequest { stage0: { input: Points; target: number[] | Float64Array }; stage1: { input: Points; reference: Points }; axis: 0 | 1; teeth?: number; form?: "sum" | "product"; propagation?: Propagation; optimize?: OptimizeOptions; cvFolds?: number; referenceNoiseVariance?: number; onProgress?: (event: ProgressEvent) => void }
export type McMethod = "full" | "literal" | "diagonal" | "none" | "lookup";
export interface MonteCarloOptions { case: "2.1" | "2.2"; runs: number; firstRun?: number; seed: number; n1?: number; methods?: McMethod[]; restarts0?: number; restarts1?: number; maxIter?: number; onProgress?: (done: number, total: number) => void }
export interface McSummary { median: number; q25: number; q75: number; mean: number; min: number; max: number; failures: number }
/** J[method][r] is run firstRun + r (NaN where that method's fit failed; counted in summary.failures). */
export interface MonteCarloResult { case: string; seed: number; firstRun: number; runs: number; rejections: number; J: Record<string, Float64Array>; summary: Record<string, McSummary>; winRate: Record<string, number | null>; distribution: { edges: number[]; pdf: Record<string, number[]>; cdf: Record<string, number[]> }; errors: string[] }



export type PlanMetricType = "rmsStd" | "maxStd" | "totalPower" | "bandPower";
/** What a plan minimises: rmsStd / maxStd of the posterior latent std on `grid` (default: the candidates), or the exact expected uncertainty PSD's integral (totalPower) or its integral over `band` (bandPower; cycles per input unit) with uncertaintyPsd's estimator options. */
export interface PlanMetric extends EstimatorOptions { type: PlanMetricType; grid?: Points; band?: [number, number]; includeNoise?: boolean; jitter?: JitterPolicy }
/** A plan request. With a GpModel or Cascade source, leave out kernel, noise, mean, existing, existingTargets and fourier (the model's are used); `stage` picks a cascade's stage (default 0). */
export interface PlanRequest { candidates: Points; metric: PlanMetric; maxPoints: number; target?: number; strategy?: "greedy" | "equidistant" | "random"; seed?: number; engine?: Engine; kernel?: KernelSpec; noise?: NoiseSpec; mean?: MeanSpec; existing?: Points; existingTargets?: number[] | Float64Array; fourier?: FourierOptions; stage?: number; model?: GpModel; cascade?: Cascade }
/** metric[0] is the metric with the existing points only, metric[i] after the i-th added point; n: added points needed to meet the target (null when not met or no target). */
export interface PlanResult { points: PointSet; indices: number[]; metric: Float64Array; metricType: PlanMetricType; target: number | null; reached: boolean; n: number | null; hyperparametersFixed: true; note: string; strategy: "greedy" | "equidistant" | "random"; engine: "dense" | "fourier" | "lowRank"; features: number | null; noiseVariance: number }



/**
 * A fitted cascade f̂_{1→n} of GP stages (from `fitCascade`, `fitCpa` or `Cascade.fromJSON`).
 */
export class Cascade {
    private constructor();
    free(): void;
    [Symbol.dispose](): void;
    /**
     * Load a cascade file (JSON text or the object `toJSON` returned); each stage is
     * conditioned again, not refitted, so predictions are bit-identical to the saved
     * cascade's. Errors name the field (`field: "cascade"` for a file that is not an object).
     */
    static fromJSON(file: string | CascadeFile): Cascade;
    /**
     * Plan the next measurements on stage `request.stage` (default 0, the first-stage
     * regression) of this cascade: that stage's fitted model, as `GpModel.planCalibration`
     * → `PlanResult`.
     */
    planCalibration(request: PlanRequest): PlanResult;
    /**
     * The calibrated value at first-stage readings `xq` and its honest band: `{mean,
     * variance, parts: {latent, noise, upstream}}` with `variance = latent + noise +
     * upstream` (the 99 % band is mean ± 2.576 √variance); `{cov: true}` adds `cov`, the
     * final stage's latent covariance (row-major M × M).
     */
    predict(xq: Points, options?: PredictOptions): BandPrediction;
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
     * The cascade file (`cascal.cascade`: every stage's model file and reference readings)
     * as a plain object (`JSON.stringify(cascade)` writes it).
     */
    toJSON(): CascadeFile;
    /**
     * The PSD of this cascade's honest band along the evenly spaced `grid` (first-stage
     * readings; a multi-dimensional path needs `options.dx`): Σ = the final stage's latent
     * predictive covariance (`predict(grid, {cov: true}).cov`) + diag(`parts.upstream`) (only
     * the upstream variances are available, so that part enters white; it is zero in
     * "full"/"literal" propagation, where the latent covariance carries it) + `parts.noise`·I
     * unless `includeNoise` is false → `{freq, psd, totalPower, ...}`.
     */
    uncertaintyPsd(grid: Points, options?: UncertaintyPsdOptions): UncertaintyPsdResult;
    /**
     * The number of stages.
     */
    readonly nStages: number;
    /**
     * The propagation mode the cascade was fitted with: "full", "literal", "diagonal" or
     * "none".
     */
    readonly propagation: Propagation;
}

/**
 * The 2-D periodic bilinear lookup-table cascade (Alternative 2) for one CPA axis, from
 * `fitCpaLookup` or `CpaLookup.fromJSON`; rows in grid order (φ_z outer) as `simulateCpa`
 * returns them. Tables carry no uncertainty: `predict` gives `variance: null`.
 */
export class CpaLookup {
    private constructor();
    free(): void;
    [Symbol.dispose](): void;
    /**
     * Load a model file (JSON text or the object `toJSON` returned); predictions are
     * bit-identical to the saved tables'.
     */
    static fromJSON(file: string | CpaLookupFile): CpaLookup;
    /**
     * Calibrated angle at CPA readings `xq` (2 columns φ_z, φ_x): `{mean, variance: null}`
     * (a lookup table has no predictive variance).
     */
    predict(xq: Points): LookupPrediction;
    /**
     * The model file (`cascal.cpa-lookup`) as a plain object; `JSON.stringify(lookup)`
     * writes it.
     */
    toJSON(): CpaLookupFile;
}

/**
 * A fitted Gaussian-process model (from `fitGp`, `Cascade.stage(k)` or `GpModel.fromJSON`).
 */
export class GpModel {
    private constructor();
    free(): void;
    [Symbol.dispose](): void;
    /**
     * The same model at another of its fit's distinct optima (`report().optimizer.optima`,
     * best first): `index` 0 is the best, which a fit returns. The data, mean, likelihood
     * and engine stay; the kernel and noise take that optimum's hyperparameters, without
     * optimising. `report().optimum` says which one a model is at.
     */
    atOptimum(index: number): GpModel;
    /**
     * k-fold cross-validation at the fitted hyperparameters (no refit per fold):
     * `{folds, seed, block, rms, foldRms, coverage90, coverage99, bandScale}`. Rows are
     * shuffled into folds by `seed` (default 0), or, with `block`, dealt in runs of `block`
     * consecutive rows (blocked folds: neighbours along the sweep are held out together).
     */
    crossValidate(folds: number, seed?: number, block?: number): CrossValidation;
    /**
     * The same as `fitGp(request)`, kept so that code written against the interface's
     * `GpModel.fit` keeps working; new code calls `fitGp`.
     *
     * @deprecated Use `fitGp(request)`: every fit in cascal is a free function.
     */
    static fit(request: FitRequest): GpModel;
    /**
     * Load a model file (JSON text or the object `toJSON` returned; `cascal.gp`, and the
     * older `cascal.structured-gp` files). Errors name the field (`field: "model"` for a
     * file that is not an object or not JSON).
     */
    static fromJSON(model: string | GpModelFile): GpModel;
    /**
     * Absolute jitter added to the training covariance's diagonal.
     */
    jitter(): number;
    /**
     * The kernel spec with fitted values.
     */
    kernel(): KernelSpec;
    /**
     * The log marginal likelihood log p(y | X, θ) at the fitted hyperparameters.
     */
    logMarginalLikelihood(): number;
    /**
     * The mean function spec.
     */
    mean(): MeanSpec;
    /**
     * The noise spec with fitted values.
     */
    noise(): NoiseSpec;
    /**
     * Plan the next measurements on this fitted model (its kernel with the fitted
     * hyperparameters, its σ² for the added points, its training inputs as the existing
     * design): `{candidates, metric, maxPoints, target?, strategy?, seed?, engine?}` →
     * `PlanResult` (as `planCalibration(request, model)`).
     */
    planCalibration(request: PlanRequest): PlanResult;
    /**
     * Predictive mean and latent variance at `xq`: `{mean, variance}` (Float64Arrays, one
     * value per row); `{cov: true}` adds `cov`, the row-major M × M covariance.
     */
    predict(xq: Points, options?: PredictOptions): Prediction;
    /**
     * Engine (name, requested, reason, features, cost estimate), jitter used, final log
     * marginal likelihood, optimiser starts and warnings.
     */
    report(): FitReport;
    /**
     * `n` posterior samples of the latent function at `xq` (row-major n × M Float64Array)
     * from a generator seeded with `seed`.
     */
    sample(xq: Points, n: number, seed: number): Float64Array;
    /**
     * The model file (`cascal.gp`) as a plain object (so `JSON.stringify(model)` writes it).
     */
    toJSON(): GpModelFile;
    /**
     * The PSD of this model's modelling uncertainty on the evenly spaced `grid` (Algorithm 2
     * with `method: "montecarlo"`, or its exact expectation, the default): Σ = predictive
     * covariance (+ σn²I unless `includeNoise` is false) → `{freq, psd, totalPower, ...}`.
     */
    uncertaintyPsd(grid: Points, options?: UncertaintyPsdOptions): UncertaintyPsdResult;
    /**
     * The engine that fitted the model: "dense", "fourier" or "statespace".
     */
    readonly engine: "dense" | "fourier" | "statespace";
}

/**
 * A cascade of 1-D lookup tables (Alternative 2 of thesis §2.5.1), from `fitLookupCascade` or
 * `LookupCascade.fromJSON`. Tables carry no uncertainty: `predict` gives `variance: null`.
 */
export class LookupCascade {
    private constructor();
    free(): void;
    [Symbol.dispose](): void;
    /**
     * Load a model file (JSON text or the object `toJSON` returned); predictions are
     * bit-identical to the saved cascade's.
     */
    static fromJSON(file: string | LookupCascadeFile): LookupCascade;
    /**
     * The calibrated value at first-stage readings `xq` (1-D): `{mean, variance: null}`
     * (a lookup table has no predictive variance).
     */
    predict(xq: number[] | Float64Array): LookupPrediction;
    /**
     * The model file (`cascal.lookup-cascade`) as a plain object; `JSON.stringify(lookup)`
     * writes it.
     */
    toJSON(): LookupCascadeFile;
}

/**
 * A fitted inverse optical kinematic model F̂(φ) (GP or OLS), from `fitOpsInverse` or
 * `OpsInverse.fromJSON`.
 */
export class OpsInverse {
    private constructor();
    free(): void;
    [Symbol.dispose](): void;
    /**
     * Relative RMS error of Δθ̂ on held-out data, split at |cos φx| = `threshold` (default
     * 0.3) into well-conditioned and near-singular rows.
     */
    accuracy(heldout: AlignmentData, threshold?: number | null): InverseAccuracy;
    /**
     * Hyperparameters (GP: `{type: "gp", target, kernel, noise, logMarginalLikelihood,
     * units}`, one entry per output) or coefficients (OLS: `{type: "ols", order, target, rank,
     * coefficients}`).
     */
    describe(): OpsInverseDescription;
    /**
     * Load a model file (JSON text or the object `toJSON` returned). The GP models are
     * conditioned again, not refitted, so F̂ and Δθ̂ are bit-identical to the saved model's.
     * Errors name the field (`field: "inverse"` for a file that is not an object).
     */
    static fromJSON(file: string | OpsInverseFile): OpsInverse;
    /**
     * F̂(φ) = [[f11, f12], [f21, f22]] in rad/m at `phi = [φz, φx]`.
     */
    matrix(phi: [number, number]): [[number, number], [number, number]];
    /**
     * Δθ̂ = F̂(φ)·reading for every row of `data` (only phiZ, phiX, xOps, yOps are used;
     * dtheta* may be zeros) → `{mean, variance}`: `mean` is 2-column Points `{data, dims: 2}`
     * (rows Δθ̂_z, Δθ̂_x in rad); `variance` the same shape in rad² for the GP inverse with
     * target "inverse" (its latent variance), `null` for OLS and target "gain" (no band).
     */
    predict(data: AlignmentData): InversePrediction;
    /**
     * Closed-loop alignment (PTB master, CPA slave) driven by this F̂: the PTB follows
     * `spec.trajectory`, the CPA is steered by Δθ̂ from the OPS readings → `ClosedLoopRun`.
     */
    simulateClosedLoop(geometry: OpsGeometry, spec: ClosedLoopSpec): ClosedLoopRun;
    /**
     * The model file (`cascal.ops-inverse`) as a plain object; `JSON.stringify(inverse)`
     * writes it.
     */
    toJSON(): OpsInverseFile;
    /**
     * Fit time in milliseconds (0 for a model loaded with `fromJSON`: no fit ran).
     */
    readonly fitTimeMs: number;
}

/**
 * A calibration of bidirectional sweeps ([`calibrate_sweeps`]).
 */
export class SweepCalibration {
    private constructor();
    free(): void;
    [Symbol.dispose](): void;
    /**
     * The map fitted for `direction` (+1 or −1; the one map when pooled or with the
     * direction as an input, whose inputs are then (reading, direction)).
     */
    model(direction: number): GpModel;
    /**
     * The calibrated positions at `sensor` readings taken moving in `direction` (+1, −1, or
     * 0 when unknown: the mean of both directions, the variance widened by half their
     * difference squared) → `{mean, variance}` (latent, the calibrated band). Both lists are
     * read here, so a missing or malformed one is an `Error` naming it.
     */
    predict(sensor: number[] | Float64Array, direction: number[] | Float64Array): { mean: Float64Array; variance: Float64Array };
    /**
     * What was found, tried and chosen (`labels` as an Int8Array).
     */
    report(): SweepCalibrationReport;
}

/**
 * The direction of travel, sweeps and standstills of a record, and with `sensor` the
 * ISO 230-2 figures of e = sensor − reference at target positions: `{reference, sensor?,
 * velocity?, time?, targets?, grid?, minCoverage?, deadBand?, deadBandFraction?, minSweep?,
 * minStandstill?}` → `{labels, sweeps, standstills, detection, iso230, warnings}`. Throws
 * an `Error` naming the field (`reference[3]` not finite, `velocity` of another length,
 * `time[5]` not increasing, `targets[1]` outside the range the sweeps cover, …).
 */
export function analyzeSweeps(request: SweepsRequest): SweepAnalysis;

/**
 * Calibrate a record of sweeps: directions found, samples at rest or turning left out, the
 * sensor → reference map fitted pooled, per direction and with the direction as an input,
 * and the lowest blocked-CV RMS kept: `{reference, sensor, velocity?, time?, fit?,
 * directionModel?, ...analyzeSweeps options}` → `SweepCalibration`. Throws an `Error`
 * naming the field.
 */
export function calibrateSweeps(request: CalibrateSweepsRequest): SweepCalibration;

/**
 * The calibration report (see the crate's `report` module): one self-contained HTML file
 * (inline CSS and SVG figures, no scripts) with the input files and their SHA-256, per
 * model or cascade its stages, fitted hyperparameters (at-bound flagged), residuals, η̂ with
 * its 99 % band, cross-validation, uncertainty PSD and deployable correction, the caller's
 * validation results, the error budget with its verdict, cascal's version and the date →
 * `{html, report}` (`report`: the numbers, figures left out).
 */
export function calibrationReport(request: CalibrationReportRequest): CalibrationReport;

/**
 * The recommended stage specs for calibrating one CPA axis, `{teeth?: 4, axis: 0 | 1,
 * form?: "sum" | "product", referenceNoiseVariance?: 1e-6}` → `{stages: [stage0, stage1],
 * propagation}` where each stage is `{kernel, mean, noise, optimize?, engine?, fourier?}`;
 * add `input` / `target` (stage 0) and `input` / `reference` (stage 1) and pass it to
 * `fitCascade`.
 */
export function cpaPreset(options: CpaPresetOptions): CpaPreset;

/**
 * Cumulative power of a PSD (low → high frequency) → `{freq, cumulative, total, rms,
 * sigma1, sigma2, sigma3, rule}`; `rule` "bins" (default: Σ psd·Δf) or "trapezoid".
 */
export function cumulativePower(freq: number[] | Float64Array, psd: number[] | Float64Array, options?: {rule?: "bins" | "trapezoid"}): CumulativePowerResult;

/**
 * Dynamic error budget (Procedure 2, eq. 3.1–3.3) of a feedback loop: `{freq, plant,
 * controller, sources: [{name, at, psd}]}` → the sensitivities, each source's contribution
 * to the total error e_t (split into performance e_p and knowledge e_k), totals, cumulative
 * power and the ranking. A source PSD is a list on `freq`, `{freq, psd}`, `{white}` or
 * `{kernel, speed}`. With `requirement: {rms | variance | psdMask: {freq, psd}, band?}`
 * (Procedure 2 step 4) the result's `requirement` is the verdict `{pass, unit, required,
 * achieved, margin, worstFrequency, allowedVariance, band, sources: [{name, share,
 * shrink}]}` (null without one).
 */
export function errorBudget(spec: BudgetSpec): BudgetResult;

/**
 * Which engine each stage of a `fitCascade` request would run on, the memory it needs and the cost
 * model's time, without fitting: `{ok, stages: [{engine, reason, rows, bytes, withinBudget,
 * estimatedSeconds, message?}]}` (`message`: why a stage cannot run and what to change).
 */
export function estimateCascade(request: CascadeRequest): CascadeEstimate;

/**
 * A deployable correction of a fitted `GpModel` or `Cascade` (its final stage's mean, thesis
 * eq. 2.35): a trigonometric polynomial (periodic kernels, reproducing the mean to 1e-12 of
 * its range) or a lookup table at a chosen resolution or worst-case deviation, with the
 * measured deviation and the 99 % band's largest half-width → `{correction, json, csv, c}`.
 */
export function exportCorrection(source: GpModel | Cascade, options?: ExportCorrectionOptions): ExportedCorrection;

/**
 * Fit a cascade `{stages, propagation?, optimize?, warmStart?, jitter?, engine?, fourier?,
 * cvFolds?, onProgress?}` → `Cascade`. Stage 0 is `{input, target}` (the first-stage
 * regression), each later stage `{input, reference}` (readings of the sensor above, passed
 * through the cascade so far); per-stage `kernel`, `mean`, `noise`, `optimize`, `engine`,
 * `fourier` override the request's. `propagation` ("full" by default, "literal", "diagonal",
 * "none") says how stage k's uncertainty enters stage k+1. `onProgress(event)` is called
 * after every likelihood evaluation (an exception it throws is rethrown). Errors name the
 * field (`stages[1].reference`, ...).
 */
export function fitCascade(request: CascadeRequest): Cascade;

/**
 * Run part of a cascade fit's optimisations (its stages' optimiser starts), as `fitGpStarts`
 * does for one GP: `batches[i]` (`{run, done?}`) limits the fit's i-th optimisation (stage
 * by stage; an empty batch past the list) → `{optimization, planned, used, agree, reports,
 * cascade?}`. An optimisation whose `done` reports decide it finishes from them and the fit
 * goes on; the first that is not decided runs only its batch's `run` (`reports`, in that
 * order) and the fit stops there (`optimization` names it). When every optimisation is
 * decided, `cascade` is the finished fit — identical to `fitCascade(request)`. The Node entry's
 * `fitCascade` runs each stage's starts on worker threads this way, and so does the page.
 * `onProgress` is called after every likelihood evaluation of this call.
 */
export function fitCascadeStarts(request: CascadeRequest, batches: StartBatch[]): CascadeBatchResult;

/**
 * Fit one CPA axis, `{stage0: {input, target}, stage1: {input, reference}, axis, teeth?,
 * form?, propagation?, optimize?, cvFolds?, referenceNoiseVariance?, onProgress?}` →
 * `Cascade`: the `cpaPreset` stages with these readings through `fitCascade` (stage 0: PTB
 * readings → the theodolite's for `axis`; stage 1: CPA readings → PTB readings).
 */
export function fitCpa(request: CpaRequest): Cascade;

/**
 * Fit the two periodic tables of one CPA axis from `{stage0: {input, target}, stage1:
 * {input, reference}, axis}` (the data of `fitCpa`, on full grids: stage 0 PTB readings →
 * the theodolite's for `axis`, stage 1 CPA readings → PTB readings) → `CpaLookup`.
 */
export function fitCpaLookup(request: CpaLookupRequest): CpaLookup;

/**
 * Fit a Gaussian process to `{x, y, kernel, mean?, noise?, optimize?, jitter?, engine?,
 * fourier?}` → `GpModel`. `optimize` (`{restarts?, maxIter?, seed?}`, or `false` to keep the
 * given hyperparameters) maximises the log marginal likelihood; `engine` is "auto" (default:
 * exact for the kernel, cheapest for N), "dense", "fourier" (the structured low-rank
 * engine, for periodic and constant kernels; it replaces the former `StructuredGp`) or
 * "statespace" (Kalman filtering, for 1-D Matérn-family kernels). Throws
 * an `Error` whose `kind`/`field` name the bad field (`invalidField`, `shapeMismatch`,
 * `tooLarge`, `notPositiveDefinite`, `numerical`).
 */
export function fitGp(request: FitRequest): GpModel;

/**
 * Run part of a fit's optimisation: the planned starts `batch.run` (0 is the initial
 * hyperparameters, then the seeded restarts, in the order a serial fit makes them), given the
 * reports `batch.done` of starts 0, 1, … made so far →
 * `{planned, used, agree, reports, model?}`. When `done` already decides the optimisation
 * (all starts of a fixed count, or the prefix at which "auto" restarts stop), nothing is run,
 * `used` says how many of `done` count and `model` is the finished fit — identical to
 * `fitGp(request)`. A fit whose starts run on a subset (`optimize.subsample`)
 * optimises twice, the subset's starts and then their refinement on all rows: `batch` is
 * then an array, one batch per optimisation (as for `fitCascadeStarts`; `optimization` in the
 * result names the one that ran). The building block of `fitGp`'s `threads` option: each
 * thread runs its own starts, and the merge does not depend on which thread ran which.
 */
export function fitGpStarts(request: FitRequest, batch: StartBatch | StartBatch[]): StartBatchResult;

/**
 * Fit a lookup-table cascade `{stages: [{input, target}, {input, reference}, ...],
 * interpolation?: "cubic" | "linear"}` → `LookupCascade` (1-D inputs; each stage's table maps
 * its readings to the values of the stage above, cubic by default). Errors name the field
 * (`stages[0].target`, ...).
 */
export function fitLookupCascade(request: LookupRequest): LookupCascade;

/**
 * Fit the inverse kinematic model F̂ to alignment data → `OpsInverse`. Options: `method`
 * "gp" (thesis eq. 4.18–4.20) or "ols" (truncated Fourier basis of `order` [M, N]),
 * `target` "gain" (default: G's entries, inverted), "inverse" (F's entries, Δθ on readings)
 * or "inverseOverCos" (OLS only), `order` (OLS, default [3, 3]), `optimize` and
 * `noiseVariance` (GP, mrad²).
 */
export function fitOpsInverse(data: AlignmentData, options: OpsInverseOptions): OpsInverse;

/**
 * det G_opt over the grid φz × φx (`{phiZ, phiX}`: angle lists, or counts n for 2πk/n) →
 * `{det, phiZ, phiX, failures}`, `det` row-major with φz outer.
 */
export function gainDeterminantMap(geometry: OpsGeometry, grid: DeterminantGrid): DeterminantMap;

/**
 * Unwrapped rotor angle φ = unwrap(atan2(d1, d2))/teeth (eq. C.2–C.3);
 * `{correct: true}` first removes the fitted channel offsets, amplitudes and phase error.
 */
export function hallAngle(d1: number[] | Float64Array, d2: number[] | Float64Array, teeth: number, options?: {correct?: boolean}): Float64Array;

/**
 * The Lissajous-ellipse fit of the two Hall channels d1 (sin) and d2 (cos): offsets,
 * amplitudes and phase error.
 */
export function hallEllipse(d1: number[] | Float64Array, d2: number[] | Float64Array): HallEllipse;

/**
 * Per-tooth error of a Hall angle against a reference encoder (Figure C.4), motor-phase rad:
 * mean and band per phase bin (`bins`, default 64) and per tooth, and the RMS.
 */
export function hallToothStats(hallPhi: number[] | Float64Array, reference: number[] | Float64Array, teeth: number, options?: {bins?: number}): ToothErrorStats;

/**
 * Validate a kernel spec and name every hyperparameter → `{hyperparameters: [{path, name,
 * value, bounds, fixed}], inputDims}` (`path` like `factors[0].lengthscale[1]`).
 */
export function kernelInfo(kernel: KernelSpec): KernelInfo;

/**
 * The kernel leaves the core knows, `[{type, params: [{name, default, perDimension}],
 * settings?: [{name, default}]}]`: the one leaf table, which the page's kernel builder and
 * the TypeScript types follow.
 */
export function kernelLeaves(): KernelLeaf[];

/**
 * The kernel matrix K(xa, xb) as a row-major Float64Array (`xb` omitted: K(xa, xa), with
 * white-noise terms on its diagonal).
 */
export function kernelMatrix(kernel: KernelSpec, xa: Points, xb?: Points): Float64Array;

/**
 * The page's kernel presets from the core, `{dims, teeth?: 4, axis?: 0}` → `[{id, label,
 * kernel, noise, optimize, mean, fourier?}]` for `dims` input columns; `cpa` is the CPA
 * preset's stage-1 kernel for `axis` with `teeth`.
 */
export function kernelPresets(options: KernelPresetOptions): KernelPreset[];

/**
 * The closed-form prior spectrum (Corollary 1) of a stationary kernel at `freqs` (number[]
 * for 1-D, rows for D dimensions) → `{freq, psd, dims, variance, lines?}`; periodic kernels
 * have a line spectrum (`lines: {freq, power}`). Options: `oneSided`, `dx`.
 */
export function kernelPsd(kernel: KernelSpec, freqs: Points, options?: KernelPsdOptions): KernelPsdResult;

/**
 * Monte Carlo shard `firstRun .. firstRun + runs` of Case 2.1/2.2, single-threaded:
 * `{case, runs, seed, firstRun?, n1?, methods?, restarts0?, restarts1?, maxIter?,
 * onProgress?}` → `{J: {method: Float64Array}, summary, winRate, distribution, errors, ...}`;
 * `onProgress(done, total)` is called after every run.
 */
export function monteCarloCase2(options: MonteCarloOptions): MonteCarloResult;

/**
 * The default optical set-up (laser, static mirror, CPA and PTB mirrors, OPS), in metres; pass
 * it (or a partial override: omitted fields keep the default) to every `geometry` argument.
 */
export function opsDefaultGeometry(): OpsGeometry;

/**
 * Trace the laser at CPA orientation `phi = [φz, φx]` and PTB orientation `theta = [θz, θx]`
 * (radians) → `{x, y, valid, reason?, path}`: the spot on the OPS in metres, or `x = y =
 * null` with `reason` when the ray misses.
 */
export function opsForward(geometry: OpsGeometry, phi: [number, number], theta: [number, number]): OpsForward;

/**
 * The optical gain G_opt (m/rad) at the aligned orientation `phi`, with det, cond, singular
 * values and F_opt = G_opt⁻¹ (`inverse`, when cond ≤ maxCond; else `reason`). Options:
 * `method` "analytic" (default) or "central" differences with `step`, `maxCond` (default 1e8).
 */
export function opticalGain(geometry: OpsGeometry, phi: [number, number], options?: OpticalGainOptions): OpticalGain;

/**
 * Parse CSV text → `{columns, rows, data: {name: Float64Array}, warnings, metadata, units,
 * timeColumn, delimiter, decimal, headerLine}` (the `CsvTable` type; the formats read are in
 * pkg/README.md, "parseCsv"). Options: `delimiter` (detected by default: ",", ";" or "\t"),
 * `units` (one unit for every column without one, or `{column: unit}`: rad, mrad, urad,
 * deg, arcmin, arcsec; converted to radians; a column's unit in the header must agree),
 * `name` (names the file in errors). A bad cell throws `kind: "csv"` with `line` and
 * `column`.
 */
export function parseCsv(text: string, options?: CsvOptions): CsvTable;

/**
 * The periodogram of an evenly sampled signal, as scipy.signal.periodogram → `{freq, psd}`
 * (window "boxcar" by default; `dx` or `fs` required).
 */
export function periodogram(signal: number[] | Float64Array, options: EstimatorOptions): Psd;

/**
 * Where to measure next (thesis ch. 6): choose up to `maxPoints` of the `candidates` that
 * minimise a posterior-uncertainty `metric` (rmsStd, maxStd, totalPower, bandPower), with
 * the hyperparameters fixed. `source` (or `request.model` / `request.cascade`) is a fitted
 * `GpModel` or a `Cascade` (stage `request.stage`, default 0); without one the request
 * carries its own prior `{kernel, noise?, mean?, existing?}`. → `{points: {data, dims},
 * indices, metric: Float64Array (metric[0] before any point), metricType, target, reached,
 * n, hyperparametersFixed, note, strategy, engine, features, noiseVariance}`. Errors name the
 * field (`candidates`, `metric.band`, `maxPoints`, …).
 */
export function planCalibration(request: PlanRequest, source?: GpModel | Cascade): PlanResult;

/**
 * Principal case "A" | "B" | "C" | "D" of thesis §4.3.2 with `n` samples: the OPS spot path
 * `{x, y}` while φ sweeps `{phiZ, phiX}`, the fixed `deltaTheta` and the path's `winding`.
 */
export function principalCase(geometry: OpsGeometry, caseName: "A" | "B" | "C" | "D", n: number): PrincipalCase;

/**
 * Simulated alignment data (thesis Figure 4.10): aligned orientations (`phi`, `grid` or
 * `random`), PTB perturbations and the recorded OPS readings → `AlignmentData`, the columns
 * `{phiZ, phiX, xOps, yOps, dthetaZ, dthetaX}` that `fitOpsInverse` takes.
 */
export function simulateAlignmentData(geometry: OpsGeometry, spec: AlignmentSpec): AlignmentData;

/**
 * One simulated run of Case 2.1/2.2 (eq. 2.38): `{case, seed, n1?: 100, run?: 0}` →
 * `{case, d2: {y2, y3}, d1: {y1, y2}, truth: {y1, y3}, rejections}`: the two data sets as
 * 1-D Float64Array columns (D2: bench y2 vs reference y3; D1: device y1 vs bench y2) and the
 * truth on the 2000-point J grid (f_{1→3}).
 */
export function simulateCase2(options: Case2Options): Case2Simulation;

/**
 * Simulate the §4.5.4 case: `{seed, teeth?: 4, n2?: 25, n1?: 6400}` → `{stage0, stage1,
 * heldOut}`: stage 0 (PTB vs theodolite, n2 points), stage 1 (CPA vs PTB, n1 points) and the
 * held-out cell centres, each `{truth, ptb, cpa, theodolite}` of row-major 2-column Points
 * `{data, dims: 2}` (columns φ_z, φ_x) in radians.
 */
export function simulateCpa(options: CpaSimulationOptions): CpaSimulation;

/**
 * Closed-loop alignment like `OpsInverse.simulateClosedLoop`, driven by the true F_opt of the
 * forward model (damped by 1e−3·σ_max near the singular elevations): the reference run.
 */
export function simulateOpsClosedLoop(geometry: OpsGeometry, spec: ClosedLoopSpec): ClosedLoopRun;

/**
 * Spatial → temporal PSD (§3.4): `temporalPsd({freq, psd}, {speed})` at constant speed
 * (S_t(f) = S_x(f/v)/|v|) → `{freq, psd}`, or `temporalPsd(model, {trajectory,
 * ...uncertaintyPsd options})` along a motion x(t) (Procedure 3) → an uncertainty PSD in Hz
 * with `dt`.
 */
export function temporalPsd(source: Psd | GpModel, options: {speed: number} | (UncertaintyPsdOptions & {trajectory: Trajectory})): Psd | UncertaintyPsdResult;

/**
 * The uncertainty PSD of a `GpModel` or a `Cascade` on `grid` (the same as
 * `source.uncertaintyPsd(grid, options)`; a 2-D path, e.g. an azimuth sweep at fixed
 * elevation, takes its spacing from `options.dx`), or of an explicit covariance `{cov}` (M × M, row-major or rows; give
 * `options.dx`, or a `grid` to take the spacing from) → `{freq, psd, totalPower, ...}`.
 */
export function uncertaintyPsd(source: GpModel | Cascade | {cov: Float64Array | number[] | number[][]}, grid?: Points, options?: UncertaintyPsdOptions): UncertaintyPsdResult;

/**
 * The version of cascal this package was built from (Cargo.toml's, e.g. "0.1.0").
 */
export function version(): string;

/**
 * Welch's PSD estimate of an evenly sampled signal, as scipy.signal.welch → `{freq, psd}`
 * (window "hann" by default; `dx` or `fs` required; nperseg, noverlap, nfft, detrend,
 * scaling, average, oneSided as in scipy).
 */
export function welch(signal: number[] | Float64Array, options: EstimatorOptions): Psd;

export type InitInput = RequestInfo | URL | Response | BufferSource | WebAssembly.Module;

export interface InitOutput {
    readonly memory: WebAssembly.Memory;
    readonly __wbg_cascade_free: (a: number, b: number) => void;
    readonly __wbg_cpalookup_free: (a: number, b: number) => void;
    readonly __wbg_gpmodel_free: (a: number, b: number) => void;
    readonly __wbg_lookupcascade_free: (a: number, b: number) => void;
    readonly __wbg_opsinverse_free: (a: number, b: number) => void;
    readonly __wbg_sweepcalibration_free: (a: number, b: number) => void;
    readonly analyzeSweeps: (a: any) => [number, number, number];
    readonly calibrateSweeps: (a: any) => [number, number, number];
    readonly calibrationReport: (a: any) => [number, number, number];
    readonly cascade___exportCorrection: (a: number, b: any) => [number, number, number];
    readonly cascade___reportSection: (a: number, b: any, c: any) => [number, number, number];
    readonly cascade_fromJSON: (a: any) => [number, number, number];
    readonly cascade_nStages: (a: number) => number;
    readonly cascade_planCalibration: (a: number, b: any) => [number, number, number];
    readonly cascade_predict: (a: number, b: any, c: number) => [number, number, number];
    readonly cascade_propagation: (a: number) => [number, number];
    readonly cascade_report: (a: number) => [number, number, number];
    readonly cascade_stage: (a: number, b: number) => [number, number, number];
    readonly cascade_toJSON: (a: number) => [number, number, number];
    readonly cascade_uncertaintyPsd: (a: number, b: any, c: number) => [number, number, number];
    readonly cpaPreset: (a: any) => [number, number, number];
    readonly cpalookup_fromJSON: (a: any) => [number, number, number];
    readonly cpalookup_predict: (a: number, b: any) => [number, number, number];
    readonly cpalookup_toJSON: (a: number) => [number, number, number];
    readonly cumulativePower: (a: any, b: any, c: number) => [number, number, number];
    readonly errorBudget: (a: any) => [number, number, number];
    readonly estimateCascade: (a: any) => [number, number, number];
    readonly exportCorrection: (a: any, b: number) => [number, number, number];
    readonly fitCascade: (a: any) => [number, number, number];
    readonly fitCascadeStarts: (a: any, b: any) => [number, number, number];
    readonly fitCpa: (a: any) => [number, number, number];
    readonly fitCpaLookup: (a: any) => [number, number, number];
    readonly fitGp: (a: any) => [number, number, number];
    readonly fitGpStarts: (a: any, b: any) => [number, number, number];
    readonly fitLookupCascade: (a: any) => [number, number, number];
    readonly fitOpsInverse: (a: any, b: any) => [number, number, number];
    readonly gainDeterminantMap: (a: any, b: any) => [number, number, number];
    readonly gpmodel___exportCorrection: (a: number, b: any) => [number, number, number];
    readonly gpmodel___reportSection: (a: number, b: any, c: any) => [number, number, number];
    readonly gpmodel_atOptimum: (a: number, b: number) => [number, number, number];
    readonly gpmodel_crossValidate: (a: number, b: any, c: number, d: number) => [number, number, number];
    readonly gpmodel_engine: (a: number) => [number, number];
    readonly gpmodel_fit: (a: any) => [number, number, number];
    readonly gpmodel_fromJSON: (a: any) => [number, number, number];
    readonly gpmodel_jitter: (a: number) => number;
    readonly gpmodel_kernel: (a: number) => [number, number, number];
    readonly gpmodel_logMarginalLikelihood: (a: number) => number;
    readonly gpmodel_mean: (a: number) => [number, number, number];
    readonly gpmodel_noise: (a: number) => [number, number, number];
    readonly gpmodel_planCalibration: (a: number, b: any) => [number, number, number];
    readonly gpmodel_predict: (a: number, b: any, c: number) => [number, number, number];
    readonly gpmodel_report: (a: number) => [number, number, number];
    readonly gpmodel_sample: (a: number, b: any, c: number, d: number) => [number, number, number];
    readonly gpmodel_toJSON: (a: number) => [number, number, number];
    readonly gpmodel_uncertaintyPsd: (a: number, b: any, c: number) => [number, number, number];
    readonly hallAngle: (a: any, b: any, c: number, d: number) => [number, number, number];
    readonly hallEllipse: (a: any, b: any) => [number, number, number];
    readonly hallToothStats: (a: any, b: any, c: number, d: number) => [number, number, number];
    readonly kernelInfo: (a: any) => [number, number, number];
    readonly kernelLeaves: () => [number, number, number];
    readonly kernelMatrix: (a: any, b: any, c: number) => [number, number, number];
    readonly kernelPresets: (a: any) => [number, number, number];
    readonly kernelPsd: (a: any, b: any, c: number) => [number, number, number];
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
    readonly opticalGain: (a: any, b: any, c: number) => [number, number, number];
    readonly parseCsv: (a: any, b: number) => [number, number, number];
    readonly periodogram: (a: any, b: any) => [number, number, number];
    readonly planCalibration: (a: any, b: number) => [number, number, number];
    readonly principalCase: (a: any, b: any, c: number) => [number, number, number];
    readonly simulateAlignmentData: (a: any, b: any) => [number, number, number];
    readonly simulateCase2: (a: any) => [number, number, number];
    readonly simulateCpa: (a: any) => [number, number, number];
    readonly simulateOpsClosedLoop: (a: any, b: any) => [number, number, number];
    readonly sweepcalibration_model: (a: number, b: number) => number;
    readonly sweepcalibration_predict: (a: number, b: any, c: any) => [number, number, number];
    readonly sweepcalibration_report: (a: number) => [number, number, number];
    readonly temporalPsd: (a: any, b: any) => [number, number, number];
    readonly uncertaintyPsd: (a: any, b: number, c: number) => [number, number, number];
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
