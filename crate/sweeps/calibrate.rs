//! A calibration of bidirectional (and repeated) sweeps: the record's directions found
//! ([`segment`](super::segment)), the samples at rest or turning left out, and three ways
//! of treating the direction of travel fitted and compared by blocked cross-validation:
//!
//! - **pooled**: one map for both directions (what a calibration that ignores the direction
//!   fits; where the sensor lags while moving, it splits the reversal between them; fitted
//!   when asked for, or when the record moves one way only);
//! - **per direction**: one map per direction, each with its own kernel choice;
//! - **direction as input**: one map of (reading, direction), the kernel fitted for the
//!   direction with more samples on the reading plus a linear term on the direction (±1): a
//!   shared shape and a constant reversal offset learned from both directions at once.
//!
//! By default the last two are fitted and the lower CV RMS over all used samples is chosen
//! (the request can name one way instead). The
//! report carries the ISO 230-2 figures of the record (reversal B, repeatability R) beside
//! the fit, the standstills that were left out and each way's scores.

use super::analysis::{analyze, SweepAnalysis};
use super::segments::Record;
use super::targets::IsoOptions;
use super::DetectionOptions;
use crate::error::{Error, Result};
use crate::gp::{FitRequest, GpModel};
use crate::points::Points;
use serde::Serialize;
use serde_json::{json, Value};

/// How a calibration treats the direction of travel.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "camelCase")]
pub enum DirectionModel {
    /// One map for both directions.
    Pooled,
    /// One map per direction.
    PerDirection,
    /// One map of (reading, direction ±1).
    DirectionInput,
}

impl DirectionModel {
    /// The request's name: `"pooled"`, `"perDirection"` or `"directionInput"`.
    pub fn name(self) -> &'static str {
        match self {
            DirectionModel::Pooled => "pooled",
            DirectionModel::PerDirection => "perDirection",
            DirectionModel::DirectionInput => "directionInput",
        }
    }

    /// The model a request names (`"auto"`: `None`, compare all three).
    pub fn parse(v: Option<&Value>, field: &str) -> Result<Option<DirectionModel>> {
        let all = [Self::Pooled, Self::PerDirection, Self::DirectionInput];
        match v {
            None => Ok(None),
            Some(Value::String(s)) if s == "auto" => Ok(None),
            Some(Value::String(s)) if all.iter().any(|m| m.name() == s) => {
                Ok(all.into_iter().find(|m| m.name() == s))
            }
            Some(_) => Err(Error::field(
                field,
                "\"auto\", \"pooled\", \"perDirection\" or \"directionInput\"",
            )),
        }
    }
}

/// One way of treating the direction, as fitted and scored.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct DirectionScore {
    /// Which way.
    pub model: DirectionModel,
    /// Blocked-CV RMS over every used sample (per direction: both directions' folds pooled).
    pub cv_rms: f64,
    /// Share of the held-out references inside the calibrated 99 % band.
    pub cv_coverage99: f64,
    /// The kernel(s) chosen, by name (`increasing / decreasing` per direction).
    pub kernel: String,
    /// Seconds to fit and score it.
    pub seconds: f64,
    /// Why it could not be fitted, when it could not.
    pub error: Option<String>,
}

/// The fitted maps of the chosen way.
#[derive(Clone)]
pub enum DirectionMaps {
    /// One map.
    Pooled(GpModel),
    /// One map per direction.
    PerDirection {
        /// Fitted on the increasing sweeps.
        increasing: Box<GpModel>,
        /// Fitted on the decreasing sweeps.
        decreasing: Box<GpModel>,
    },
    /// One map of (reading, direction).
    DirectionInput(GpModel),
}

/// The summary of a sweep calibration (what the API's `report()` returns).
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct SweepCalibrationReport {
    /// Directions, sweeps, standstills and ISO 230-2 figures of e = sensor − reference.
    pub analysis: SweepAnalysis,
    /// Samples the fits used (labelled increasing or decreasing).
    pub used: usize,
    /// Samples left out: at rest (standstills) or turning (label 0).
    pub left_out: usize,
    /// Every way fitted, in the order pooled, per direction, direction as input.
    pub scores: Vec<DirectionScore>,
    /// The way chosen.
    pub chosen: DirectionModel,
    /// The choice in a sentence, with the reversal it rests on.
    pub reason: String,
}

/// A calibration of a bidirectional record: the report and the chosen maps.
#[derive(Clone)]
pub struct SweepCalibration {
    /// What was found, tried and chosen.
    pub report: SweepCalibrationReport,
    /// The chosen way's fitted maps.
    pub maps: DirectionMaps,
}

/// What a sweep calibration fits, beyond the record: the `fitGp` request of each map
/// (`kernel`, `mean`, `band`, `crossValidation`, `optimize`, ... — without `x` and `y`) and
/// the way to treat the direction (`None`: compare all three).
#[derive(Clone, Debug)]
pub struct CalibrationOptions {
    /// The `fitGp` fields every map is fitted with (default `{kernel: "auto", mean: input}`).
    pub fit: Value,
    /// The way to fit, or `None` to compare.
    pub model: Option<DirectionModel>,
}

impl Default for CalibrationOptions {
    fn default() -> Self {
        CalibrationOptions {
            fit: json!({"kernel": "auto", "mean": {"type": "input", "dim": 0}}),
            model: None,
        }
    }
}

/// Calibrate `record` (its `sensor` readings required): segment it, leave out the samples at
/// rest or turning, fit the sensor → reference map each way and keep the best by CV.
pub fn calibrate(
    record: &Record,
    detection: &DetectionOptions,
    iso: &IsoOptions,
    options: &CalibrationOptions,
) -> Result<SweepCalibration> {
    let sensor = record
        .sensor
        .ok_or_else(|| Error::field("sensor", "the sensor's readings, one per reference"))?;
    let analysis = analyze(record, detection, iso)?;
    let labels = &analysis.segmentation.labels;
    let rows =
        |want: i8| -> Vec<usize> { (0..labels.len()).filter(|&i| labels[i] == want).collect() };
    let (up, down) = (rows(1), rows(-1));
    let moving: Vec<usize> = (0..labels.len()).filter(|&i| labels[i] != 0).collect();
    if moving.len() < 20 {
        return Err(Error::field(
            "reference",
            format!("at least 20 samples in motion to calibrate (found {})", moving.len()),
        ));
    }
    // one map: the rows' readings (and their directions, for the direction-as-input map)
    // against their references, fitted by the `fitGp` request `request`
    let fit = |rows: &[usize], with_direction: bool, request: &Value| -> Result<GpModel> {
        let x: Vec<f64> = if with_direction {
            rows.iter().flat_map(|&i| [sensor[i], labels[i] as f64]).collect()
        } else {
            rows.iter().map(|&i| sensor[i]).collect()
        };
        let dims = if with_direction { 2 } else { 1 };
        let y: Vec<f64> = rows.iter().map(|&i| record.reference[i]).collect();
        FitRequest::from_json_with(request, Some(Points::new(x, dims, "sensor")?), Some(y))?.fit()
    };
    let both_ways = up.len() >= 10 && down.len() >= 10;
    // compared by default: a map per direction and one with the direction as input (a
    // pooled map serves one direction only, and is fitted when asked for or when the record
    // has one direction)
    let wanted = |m: DirectionModel| match options.model {
        Some(w) => w == m,
        None => (m == DirectionModel::Pooled) != both_ways,
    };
    let mut tried: Vec<Tried> = vec![];
    if wanted(DirectionModel::Pooled) {
        let started = crate::platform::now();
        let out = fit(&moving, false, &options.fit).map_err(|e| e.within("pooled")).map(|m| {
            let (rms, cov) = scores(&m);
            let name = kernel_name(&m);
            (DirectionMaps::Pooled(m), rms, cov, name)
        });
        tried.push((DirectionModel::Pooled, out, crate::platform::now() - started));
    }
    let one_way_error = || {
        Error::field(
            "reference",
            format!(
                "at least 10 samples each way for maps of both directions (found {} increasing, {} decreasing)",
                up.len(),
                down.len()
            ),
        )
    };
    // the direction-as-input map takes its shape from the direction with more samples
    let mut shape: Option<GpModel> = None;
    if wanted(DirectionModel::PerDirection) {
        let started = crate::platform::now();
        let out = if !both_ways {
            Err(one_way_error())
        } else {
            fit(&up, false, &options.fit).map_err(|e| e.within("increasing")).and_then(|inc| {
                let dec = fit(&down, false, &options.fit).map_err(|e| e.within("decreasing"))?;
                shape = Some(if up.len() >= down.len() { inc.clone() } else { dec.clone() });
                let ((ri, ci), (rd, cd)) = (scores(&inc), scores(&dec));
                let (ni, nd) = (up.len() as f64, down.len() as f64);
                let rms = ((ni * ri * ri + nd * rd * rd) / (ni + nd)).sqrt();
                let cov = (ni * ci + nd * cd) / (ni + nd);
                let name = format!("{} / {}", kernel_name(&inc), kernel_name(&dec));
                Ok((
                    DirectionMaps::PerDirection {
                        increasing: Box::new(inc),
                        decreasing: Box::new(dec),
                    },
                    rms,
                    cov,
                    name,
                ))
            })
        };
        tried.push((DirectionModel::PerDirection, out, crate::platform::now() - started));
    }
    if wanted(DirectionModel::DirectionInput) {
        let started = crate::platform::now();
        let longer = if up.len() >= down.len() { &up } else { &down };
        let shape = match shape {
            Some(m) => Ok(m),
            None if !both_ways => Err(one_way_error()),
            None => fit(longer, false, &options.fit).map_err(|e| e.within("directionInput")),
        };
        let out = shape.and_then(|shape| {
            let request = direction_input_request(&options.fit, &shape, record, sensor, labels);
            fit(&moving, true, &request).map_err(|e| e.within("directionInput")).map(|m| {
                let (rms, cov) = scores(&m);
                let name = format!("{} + linear(direction)", kernel_name(&shape));
                (DirectionMaps::DirectionInput(m), rms, cov, name)
            })
        });
        tried.push((DirectionModel::DirectionInput, out, crate::platform::now() - started));
    }
    let (used, left_out) = (moving.len(), labels.len() - moving.len());
    choose(analysis, used, left_out, tried)
}

/// The CV RMS and calibrated 99 % coverage of a fitted map (NaN without a CV).
fn scores(m: &GpModel) -> (f64, f64) {
    m.report()
        .cross_validation
        .as_ref()
        .map_or((f64::NAN, f64::NAN), |cv| (cv.rms, cv.calibrated_coverage99))
}

/// The chosen candidate's name under `auto`, else the kernel's type.
fn kernel_name(m: &GpModel) -> String {
    match &m.report().selection {
        Some(s) => s.candidates[s.chosen].name.clone(),
        None => kernel_name_of(&m.kernel().to_spec()),
    }
}

fn kernel_name_of(spec: &Value) -> String {
    spec["type"].as_str().unwrap_or("kernel").to_string()
}

/// The `fitGp` request of the direction-as-input map: the fitted kernel of `shape` (a map of
/// one direction) on the
/// reading (dims [0]) plus a linear term on the direction (dims [1]) whose ℓ² is the prior
/// variance of half the reversal offset, started at half the mean difference between the
/// directions' errors. When `auto` chose the table-equivalent kernel for that map, its
/// pinned noise and unoptimised variances are kept (it interpolates each direction), with the
/// offset's scale fixed at that start.
fn direction_input_request(
    fit: &Value,
    shape: &GpModel,
    record: &Record,
    sensor: &[f64],
    labels: &[i8],
) -> Value {
    let mean_error = |want: i8| -> Option<f64> {
        let e: Vec<f64> = (0..labels.len())
            .filter(|&i| labels[i] == want)
            .map(|i| sensor[i] - record.reference[i])
            .collect();
        (!e.is_empty()).then(|| e.iter().sum::<f64>() / e.len() as f64)
    };
    let half = match (mean_error(1), mean_error(-1)) {
        (Some(a), Some(b)) => 0.5 * (a - b).abs(),
        _ => 0.0,
    };
    let scale = half.max(1e-9);
    let mut request = fit.clone();
    // scored and banded as `auto` scores and bands the other maps
    if request.get("band").is_none() {
        request["band"] = json!("calibrated");
    }
    if request.get("crossValidation").is_none() {
        request["crossValidation"] = json!(crate::gp::select::DEFAULT_FOLDS);
    }
    // it starts at the other map's optimum: one start, unless the request asks for restarts
    if request.get("optimize").is_none() {
        request["optimize"] = json!({"restarts": 0});
    }
    request["kernel"] = json!({"type": "sum", "terms": [
        with_dims(shape.kernel().to_spec(), 0),
        {"type": "linear", "lengthscale": scale, "dims": [1],
         "bounds": {"lengthscale": [scale * 1e-6, scale * 1e6]}}
    ]});
    let table = shape
        .report()
        .selection
        .as_ref()
        .is_some_and(|s| s.candidates[s.chosen].name.contains("(table)"));
    if table {
        request["noise"] = json!({"type": "gaussian",
            "variance": shape.noise().homoscedastic_variance(), "fixed": true});
        request["optimize"] = json!(false);
    }
    request
}

/// `spec` restricted to input dimension `d` (every leaf; sums and products pass it down).
fn with_dims(mut spec: Value, d: usize) -> Value {
    if let Some(terms) = spec.get_mut("terms").and_then(Value::as_array_mut) {
        for t in terms.iter_mut() {
            *t = with_dims(t.take(), d);
        }
    } else if let Some(obj) = spec.as_object_mut() {
        obj.insert("dims".into(), json!([d]));
    }
    spec
}

type Tried = (DirectionModel, Result<(DirectionMaps, f64, f64, String)>, f64);

fn choose(
    analysis: SweepAnalysis,
    used: usize,
    left_out: usize,
    tried: Vec<Tried>,
) -> Result<SweepCalibration> {
    let mut scores = Vec::new();
    let mut maps = Vec::new();
    for (model, out, seconds) in tried {
        match out {
            Ok((m, cv_rms, cv_coverage99, kernel)) => {
                scores.push(DirectionScore {
                    model,
                    cv_rms,
                    cv_coverage99,
                    kernel,
                    seconds,
                    error: None,
                });
                maps.push(Some(m));
            }
            Err(e) => {
                scores.push(DirectionScore {
                    model,
                    cv_rms: f64::NAN,
                    cv_coverage99: f64::NAN,
                    kernel: String::new(),
                    seconds,
                    error: Some(e.to_string()),
                });
                maps.push(None);
            }
        }
    }
    let best = (0..scores.len())
        .filter(|&i| maps[i].is_some() && scores[i].cv_rms.is_finite())
        .min_by(|&a, &b| scores[a].cv_rms.total_cmp(&scores[b].cv_rms));
    let Some(best) = best else {
        let why: Vec<String> = scores.iter().filter_map(|s| s.error.clone()).collect();
        return Err(Error::field(
            "calibration",
            format!("a way to fit these sweeps ({})", why.join("; ")),
        ));
    };
    let reversal =
        analysis.iso230.as_ref().and_then(|s| s.bidirectional.as_ref()).map(|b| b.axis_reversal);
    let mut reason = format!(
        "{}: blocked-CV RMS {:.4e} over {used} samples in motion ({left_out} at rest or turning left out)",
        scores[best].model.name(),
        scores[best].cv_rms
    );
    for (i, s) in scores.iter().enumerate() {
        if i != best && s.error.is_none() {
            reason += &format!("; {} {:.4e}", s.model.name(), s.cv_rms);
        }
    }
    if let Some(b) = reversal {
        reason += &format!("; the record's reversal value B (ISO 230-2) is {b:.4e}");
    }
    let chosen = scores[best].model;
    let maps = maps.swap_remove(best).expect("the best was fitted");
    Ok(SweepCalibration {
        report: SweepCalibrationReport { analysis, used, left_out, scores, chosen, reason },
        maps,
    })
}

/// What a sweep calibration predicts at readings with their directions.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DirectedPrediction {
    /// The calibrated reference position per reading.
    pub mean: Vec<f64>,
    /// Its latent variance (the map's band; a reading of unknown direction adds the spread
    /// between the directions' means).
    pub variance: Vec<f64>,
}

impl SweepCalibration {
    /// The calibrated positions at `sensor` readings taken moving in `direction` (+1, −1, or
    /// 0 when not known: the mean of both directions' maps, the variance widened by half
    /// their difference squared). Errors name the reading: lengths that differ, a value not
    /// finite, a direction other than −1, 0, +1.
    pub fn predict(&self, sensor: &[f64], direction: &[f64]) -> Result<DirectedPrediction> {
        if direction.len() != sensor.len() {
            return Err(Error::shape(
                "direction",
                format!("one direction per reading ({})", sensor.len()),
                direction.len().to_string(),
            ));
        }
        if let Some(i) = direction.iter().position(|d| ![-1.0, 0.0, 1.0].contains(d)) {
            return Err(Error::field(format!("direction[{i}]"), "-1, 0 or +1"));
        }
        let at = |d: f64| -> Result<(Vec<f64>, Vec<f64>)> {
            let p = match &self.maps {
                DirectionMaps::Pooled(m) => {
                    m.predict(&Points::new(sensor.to_vec(), 1, "sensor")?, false)?
                }
                DirectionMaps::PerDirection { increasing, decreasing } => {
                    let m = if d > 0.0 { increasing } else { decreasing };
                    m.predict(&Points::new(sensor.to_vec(), 1, "sensor")?, false)?
                }
                DirectionMaps::DirectionInput(m) => {
                    let x: Vec<f64> = sensor.iter().flat_map(|&s| [s, d]).collect();
                    m.predict(&Points::new(x, 2, "sensor")?, false)?
                }
            };
            Ok((p.mean, p.variance))
        };
        let (mu, vu) = at(1.0)?;
        let (md, vd) = at(-1.0)?;
        let mut out = DirectedPrediction { mean: vec![], variance: vec![] };
        for i in 0..sensor.len() {
            let (m, v) = match direction[i] {
                d if d > 0.0 => (mu[i], vu[i]),
                d if d < 0.0 => (md[i], vd[i]),
                _ => {
                    let half = 0.5 * (mu[i] - md[i]);
                    (0.5 * (mu[i] + md[i]), 0.5 * (vu[i] + vd[i]) + half * half)
                }
            };
            out.mean.push(m);
            out.variance.push(v);
        }
        Ok(out)
    }

    /// The map fitted for `direction` (+1 or −1; the one map when pooled or with direction as
    /// input).
    pub fn model(&self, direction: i8) -> &GpModel {
        match &self.maps {
            DirectionMaps::Pooled(m) | DirectionMaps::DirectionInput(m) => m,
            DirectionMaps::PerDirection { increasing, decreasing } => {
                if direction >= 0 {
                    increasing
                } else {
                    decreasing
                }
            }
        }
    }
}
