//! The JavaScript interface (`pkg/cascal.js`). A thin shell: each export converts its
//! arguments, calls the core, and converts the result; every core error becomes a JS
//! `Error` with the core's field-level message. The crate is empty but on wasm32.

#![cfg(target_arch = "wasm32")]

mod cascade;
mod convert;
mod cpa;
mod export;
mod gp;
mod lookup;
mod ops;
mod plan;
mod report;
mod spectra;
mod sweeps;

use cascal::error::Error;
use cascal::io::{parse_csv, UnitSource};
use cascal::kernels::{kernel_matrix, kernel_matrix_symmetric, parse_kernel, KernelExt};
use cascal::request::points_from_json;
use convert::{f64s, js_error, object, or_undefined, plain, to_json};
use js_sys::Float64Array;
use wasm_bindgen::prelude::*;

pub use cascade::JsCascade;

pub use gp::JsGpModel;
pub use lookup::JsLookupCascade;

#[wasm_bindgen(typescript_custom_section)]
const TS_CASCADE_TYPES: &'static str = r#"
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
"#;

#[wasm_bindgen(typescript_custom_section)]
const TS_TYPES: &'static str = r#"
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
"#;

/// The version of cascal this package was built from (Cargo.toml's, e.g. "0.1.0").
#[wasm_bindgen]
pub fn version() -> String {
    cascal::VERSION.to_string()
}

/// Parse CSV text → `{columns, rows, data: {name: Float64Array}, warnings, metadata, units,
/// timeColumn, delimiter, decimal, headerLine}` (the `CsvTable` type; the formats read are in
/// pkg/README.md, "parseCsv"). Options: `delimiter` (detected by default: ",", ";" or "\t"),
/// `units` (one unit for every column without one, or `{column: unit}`: rad, mrad, urad,
/// deg, arcmin, arcsec; converted to radians; a column's unit in the header must agree),
/// `name` (names the file in errors). A bad cell throws `kind: "csv"` with `line` and
/// `column`.
#[wasm_bindgen(js_name = parseCsv, unchecked_return_type = "CsvTable")]
pub fn parse_csv_js(
    #[wasm_bindgen(unchecked_param_type = "string")] text: JsValue,
    #[wasm_bindgen(unchecked_optional_param_type = "CsvOptions")] options: Option<JsValue>,
) -> Result<JsValue, JsValue> {
    let options = or_undefined(options);
    let text = &convert::string_arg(&text, "text", "the CSV text as a string")?;
    let opts = to_json(&options, "options")?;
    let (name, csv_options) = cascal::request::csv_options(&opts).map_err(js_error)?;
    let table = parse_csv(text, &name, &csv_options).map_err(js_error)?;
    let data = js_sys::Object::new();
    let units = js_sys::Object::new();
    for ((c, values), unit) in table.columns.iter().zip(&table.data).zip(&table.units) {
        let _ = js_sys::Reflect::set(&data, &JsValue::from_str(c), &f64s(values));
        if let Some(u) = unit {
            let source = match u.source {
                UnitSource::Header => "header",
                UnitSource::Options => "options",
            };
            let u = object(&[
                ("unit", JsValue::from_str(&u.written)),
                ("quantity", JsValue::from_str(u.quantity.name())),
                ("stored", JsValue::from_str(&u.stored)),
                ("factor", JsValue::from_f64(u.factor)),
                ("source", JsValue::from_str(source)),
            ]);
            let _ = js_sys::Reflect::set(&units, &JsValue::from_str(c), &u);
        }
    }
    let strings =
        |v: &[String]| -> js_sys::Array { v.iter().map(|s| JsValue::from_str(s)).collect() };
    let metadata: js_sys::Array = table
        .metadata
        .iter()
        .map(|(k, v)| JsValue::from(strings(&[k.clone(), v.clone()])))
        .collect();
    let time = table.time_column.map_or(JsValue::NULL, |t| JsValue::from_str(&table.columns[t]));
    Ok(object(&[
        ("columns", strings(&table.columns).into()),
        ("rows", JsValue::from(table.rows as u32)),
        ("data", data.into()),
        // e.g. an angle column spanning many turns: probably degrees read as radians
        ("warnings", strings(&table.warnings).into()),
        ("metadata", metadata.into()),
        ("units", units.into()),
        ("timeColumn", time),
        ("delimiter", JsValue::from_str(&(table.delimiter as char).to_string())),
        ("decimal", JsValue::from_str(if table.decimal_comma { "," } else { "." })),
        ("headerLine", JsValue::from(table.header_line as u32)),
    ]))
}

/// The kernel leaves the core knows, `[{type, params: [{name, default, perDimension}],
/// settings?: [{name, default}]}]`: the one leaf table, which the page's kernel builder and
/// the TypeScript types follow.
#[wasm_bindgen(js_name = kernelLeaves, unchecked_return_type = "KernelLeaf[]")]
pub fn kernel_leaves() -> Result<JsValue, JsValue> {
    plain(&cascal::kernels::leaf_table())
}

/// Validate a kernel spec and name every hyperparameter → `{hyperparameters: [{path, name,
/// value, bounds, fixed}], inputDims}` (`path` like `factors[0].lengthscale[1]`).
#[wasm_bindgen(js_name = kernelInfo, unchecked_return_type = "KernelInfo")]
pub fn kernel_info(
    #[wasm_bindgen(unchecked_param_type = "KernelSpec")] kernel: JsValue,
) -> Result<JsValue, JsValue> {
    let k = parse_kernel(&to_json(&kernel, "kernel")?).map_err(|e| js_error(e.within("kernel")))?;
    let hp = plain(&k.hyperparameter_list())?;
    Ok(object(&[("hyperparameters", hp), ("inputDims", JsValue::from(k.min_input_dims() as u32))]))
}

/// The kernel matrix K(xa, xb) as a row-major Float64Array (`xb` omitted: K(xa, xa), with
/// white-noise terms on its diagonal).
#[wasm_bindgen(js_name = kernelMatrix)]
pub fn kernel_matrix_js(
    #[wasm_bindgen(unchecked_param_type = "KernelSpec")] kernel: JsValue,
    #[wasm_bindgen(unchecked_param_type = "Points")] xa: JsValue,
    #[wasm_bindgen(unchecked_optional_param_type = "Points")] xb: Option<JsValue>,
) -> Result<Float64Array, JsValue> {
    let xb = or_undefined(xb);
    let k = parse_kernel(&to_json(&kernel, "kernel")?).map_err(|e| js_error(e.within("kernel")))?;
    let a = points_from_json(&to_json(&xa, "xa")?, "xa").map_err(js_error)?;
    k.check_input_dims(a.dims()).map_err(|e| js_error(e.within("kernel")))?;
    let m = if xb.is_undefined() || xb.is_null() {
        cascal::linalg::check_dense("kernelMatrix", a.len(), a.len(), 1).map_err(js_error)?;
        kernel_matrix_symmetric(k.as_ref(), &a)
    } else {
        let b = points_from_json(&to_json(&xb, "xb")?, "xb").map_err(js_error)?;
        if b.dims() != a.dims() {
            return Err(js_error(Error::shape(
                "xb",
                format!("{} columns like xa", a.dims()),
                format!("{} columns", b.dims()),
            )));
        }
        cascal::linalg::check_dense("kernelMatrix", a.len(), b.len(), 1).map_err(js_error)?;
        kernel_matrix(k.as_ref(), &a, &b)
    };
    let mut out = Vec::with_capacity(m.nrows() * m.ncols());
    for i in 0..m.nrows() {
        for j in 0..m.ncols() {
            out.push(m[(i, j)]);
        }
    }
    Ok(Float64Array::from(out.as_slice()))
}
