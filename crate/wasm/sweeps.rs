//! `analyzeSweeps` for JavaScript: a record's direction of travel, sweeps and standstills,
//! and the ISO 230-2 figures of the sensor's error (the core's `cascal::sweeps`).

use super::convert::{block_numbers, f64s, js_error, numbers_arg, object, plain, to_json_skipping};
use super::gp::JsGpModel;
use cascal::sweeps::{CalibrateRequest, Columns, SweepCalibration, SweepsRequest};
use wasm_bindgen::prelude::*;

#[wasm_bindgen(typescript_custom_section)]
const TS_SWEEPS: &'static str = r#"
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
"#;

/// The direction of travel, sweeps and standstills of a record, and with `sensor` the
/// ISO 230-2 figures of e = sensor − reference at target positions: `{reference, sensor?,
/// velocity?, time?, targets?, grid?, minCoverage?, deadBand?, deadBandFraction?, minSweep?,
/// minStandstill?}` → `{labels, sweeps, standstills, detection, iso230, warnings}`. Throws
/// an `Error` naming the field (`reference[3]` not finite, `velocity` of another length,
/// `time[5]` not increasing, `targets[1]` outside the range the sweeps cover, …).
#[wasm_bindgen(js_name = analyzeSweeps, unchecked_return_type = "SweepAnalysis")]
pub fn analyze_sweeps(
    #[wasm_bindgen(unchecked_param_type = "SweepsRequest")] request: JsValue,
) -> Result<JsValue, JsValue> {
    let (columns, rest) = record_columns(&request)?;
    let req = SweepsRequest::from_json_with(&rest, columns).map_err(js_error)?;
    let mut analysis = req.analyze().map_err(js_error)?;
    // one label per sample: a typed array, as long as the record (not a JS array first)
    let labels = std::mem::take(&mut analysis.segmentation.labels);
    let out = plain(&analysis)?;
    let labels = js_sys::Int8Array::from(labels.as_slice());
    js_sys::Reflect::set(&out, &JsValue::from_str("labels"), &labels)?;
    Ok(out)
}

/// A calibration of bidirectional sweeps ([`calibrate_sweeps`]).
#[wasm_bindgen(js_name = SweepCalibration)]
pub struct JsSweepCalibration {
    inner: SweepCalibration,
}

/// Calibrate a record of sweeps: directions found, samples at rest or turning left out, the
/// sensor → reference map fitted pooled, per direction and with the direction as an input,
/// and the lowest blocked-CV RMS kept: `{reference, sensor, velocity?, time?, fit?,
/// directionModel?, ...analyzeSweeps options}` → `SweepCalibration`. Throws an `Error`
/// naming the field.
#[wasm_bindgen(js_name = calibrateSweeps)]
pub fn calibrate_sweeps(
    #[wasm_bindgen(unchecked_param_type = "CalibrateSweepsRequest")] request: JsValue,
) -> Result<JsSweepCalibration, JsValue> {
    let (columns, rest) = record_columns(&request)?;
    let req = CalibrateRequest::from_json_with(&rest, columns).map_err(js_error)?;
    Ok(JsSweepCalibration { inner: req.calibrate().map_err(js_error)? })
}

#[wasm_bindgen(js_class = SweepCalibration)]
impl JsSweepCalibration {
    /// What was found, tried and chosen (`labels` as an Int8Array).
    #[wasm_bindgen(unchecked_return_type = "SweepCalibrationReport")]
    pub fn report(&self) -> Result<JsValue, JsValue> {
        let mut report = self.inner.report.clone();
        let labels = std::mem::take(&mut report.analysis.segmentation.labels);
        let out = plain(&report)?;
        let analysis = js_sys::Reflect::get(&out, &JsValue::from_str("analysis"))?;
        js_sys::Reflect::set(
            &analysis,
            &JsValue::from_str("labels"),
            &js_sys::Int8Array::from(labels.as_slice()),
        )?;
        Ok(out)
    }

    /// The calibrated positions at `sensor` readings taken moving in `direction` (+1, −1, or
    /// 0 when unknown: the mean of both directions, the variance widened by half their
    /// difference squared) → `{mean, variance}` (latent, the calibrated band). Both lists are
    /// read here, so a missing or malformed one is an `Error` naming it.
    #[wasm_bindgen(unchecked_return_type = "{ mean: Float64Array; variance: Float64Array }")]
    pub fn predict(
        &self,
        #[wasm_bindgen(unchecked_param_type = "number[] | Float64Array")] sensor: JsValue,
        #[wasm_bindgen(unchecked_param_type = "number[] | Float64Array")] direction: JsValue,
    ) -> Result<JsValue, JsValue> {
        let sensor = numbers_arg(&sensor, "sensor")?;
        let direction = numbers_arg(&direction, "direction")?;
        let p = self.inner.predict(&sensor, &direction).map_err(js_error)?;
        Ok(object(&[("mean", f64s(&p.mean)), ("variance", f64s(&p.variance))]))
    }

    /// The map fitted for `direction` (+1 or −1; the one map when pooled or with the
    /// direction as an input, whose inputs are then (reading, direction)).
    pub fn model(&self, direction: f64) -> JsGpModel {
        JsGpModel::new(self.inner.model(if direction < 0.0 { -1 } else { 1 }).clone())
    }
}

/// A record request's columns that arrived as blocks of numbers (typed arrays or number
/// lists, read without a JSON value per number), and the rest of the request as JSON.
fn record_columns(request: &JsValue) -> Result<(Columns, serde_json::Value), JsValue> {
    let columns = Columns {
        reference: block_numbers(request, "reference", "reference")?,
        sensor: block_numbers(request, "sensor", "sensor")?,
        velocity: block_numbers(request, "velocity", "velocity")?,
        time: block_numbers(request, "time", "time")?,
    };
    let skip: Vec<String> = [
        ("reference", columns.reference.is_some()),
        ("sensor", columns.sensor.is_some()),
        ("velocity", columns.velocity.is_some()),
        ("time", columns.time.is_some()),
    ]
    .into_iter()
    .filter(|(_, taken)| *taken)
    .map(|(k, _)| k.to_string())
    .collect();
    Ok((columns, to_json_skipping(request, &skip)?))
}
