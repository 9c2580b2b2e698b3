//! The `analyzeSweeps` request: `{reference, sensor?, velocity?, time?, targets?, grid?,
//! minCoverage?, deadBand?, deadBandFraction?, minSweep?, minStandstill?}`, parsed with
//! every error naming its field.

use super::analysis::{analyze, SweepAnalysis};
use super::calibrate::{calibrate, CalibrationOptions, DirectionModel, SweepCalibration};
use super::segments::Record;
use super::targets::IsoOptions;
use super::DetectionOptions;
use crate::error::{Error, Result};
use crate::gp::FitRequest;
use crate::request::Fields;
use serde_json::Value;

/// The columns of a request that arrived as blocks of numbers (the bindings' typed arrays):
/// each given here is taken instead of the request's field.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Columns {
    /// `reference`.
    pub reference: Option<Vec<f64>>,
    /// `sensor`.
    pub sensor: Option<Vec<f64>>,
    /// `velocity`.
    pub velocity: Option<Vec<f64>>,
    /// `time`.
    pub time: Option<Vec<f64>>,
}

/// A parsed `analyzeSweeps` request.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepsRequest {
    /// The reference readings.
    pub reference: Vec<f64>,
    /// The sensor's readings.
    pub sensor: Option<Vec<f64>>,
    /// A velocity column.
    pub velocity: Option<Vec<f64>>,
    /// Sample times.
    pub time: Option<Vec<f64>>,
    /// Direction detection: `deadBand`, `deadBandFraction`, `minSweep`, `minStandstill`.
    pub detection: DetectionOptions,
    /// The ISO 230-2 evaluation: `targets`, `grid`, `minCoverage`.
    pub iso: IsoOptions,
}

impl SweepsRequest {
    /// The keys an `analyzeSweeps` request takes.
    pub const KEYS: &'static [&'static str] = &[
        "reference",
        "sensor",
        "velocity",
        "time",
        "targets",
        "grid",
        "minCoverage",
        "deadBand",
        "deadBandFraction",
        "minSweep",
        "minStandstill",
    ];

    /// Parse a request.
    pub fn from_json(v: &Value) -> Result<SweepsRequest> {
        Self::from_json_with(v, Columns::default())
    }

    /// Parse a request whose `columns`, where given, are taken from the caller rather than
    /// from `v`.
    pub fn from_json_with(v: &Value, columns: Columns) -> Result<SweepsRequest> {
        let r = Fields::top(
            v,
            "request",
            "an object {reference, sensor?, velocity?, time?, targets?, ...}",
            Self::KEYS,
            "no such analyzeSweeps field; use",
        )?;
        Self::from_fields(&r, columns)
    }

    /// The record and options of `r`, a request with (at least) these [`KEYS`](Self::KEYS).
    pub fn from_fields(r: &Fields, columns: Columns) -> Result<SweepsRequest> {
        let column = |given: Option<Vec<f64>>, key: &str| match given {
            Some(c) => Ok(Some(c)),
            None => r.read::<Vec<f64>>(key),
        };
        let reference = match column(columns.reference, "reference")? {
            Some(c) => c,
            None => {
                return Err(Error::field("reference", "the reference readings, a list of numbers"))
            }
        };
        let d = DetectionOptions::default();
        let detection = DetectionOptions {
            dead_band: r.read::<f64>("deadBand")?,
            dead_band_fraction: r.read::<f64>("deadBandFraction")?.unwrap_or(d.dead_band_fraction),
            min_sweep: r.whole("minSweep", Some(d.min_sweep as u64), 1 << 32)? as usize,
            min_standstill: r.whole("minStandstill", Some(d.min_standstill as u64), 1 << 32)?
                as usize,
        };
        let o = IsoOptions::default();
        let iso = IsoOptions {
            targets: r.read::<Vec<f64>>("targets")?,
            grid: r.whole("grid", Some(o.grid as u64), 100_000)? as usize,
            min_coverage: r.read::<f64>("minCoverage")?.unwrap_or(o.min_coverage),
        };
        detection.validate()?;
        iso.validate()?;
        Ok(SweepsRequest {
            reference,
            sensor: column(columns.sensor, "sensor")?,
            velocity: column(columns.velocity, "velocity")?,
            time: column(columns.time, "time")?,
            detection,
            iso,
        })
    }

    /// The record the request holds.
    pub fn record(&self) -> Record<'_> {
        Record {
            reference: &self.reference,
            sensor: self.sensor.as_deref(),
            velocity: self.velocity.as_deref(),
            time: self.time.as_deref(),
        }
    }

    /// Analyse the record ([`analyze`]).
    pub fn analyze(&self) -> Result<SweepAnalysis> {
        analyze(&self.record(), &self.detection, &self.iso)
    }
}

/// A parsed `calibrateSweeps` request: an `analyzeSweeps` request (`sensor` required) and
/// `fit?` (the `fitGp` fields every map is fitted with, without `x` and `y`; default
/// `{kernel: "auto", mean: {type: "input", dim: 0}}`) and `directionModel?` (`"auto"`,
/// `"pooled"`, `"perDirection"`, `"directionInput"`).
#[derive(Clone, Debug)]
pub struct CalibrateRequest {
    /// The record and its segmentation and ISO 230-2 options.
    pub sweeps: SweepsRequest,
    /// The maps' fit and the way to treat the direction.
    pub options: CalibrationOptions,
}

impl CalibrateRequest {
    /// The keys a `calibrateSweeps` request takes.
    pub const KEYS: &'static [&'static str] = &[
        "reference",
        "sensor",
        "velocity",
        "time",
        "targets",
        "grid",
        "minCoverage",
        "deadBand",
        "deadBandFraction",
        "minSweep",
        "minStandstill",
        "fit",
        "directionModel",
    ];

    /// Parse a request whose `columns`, where given, are taken from the caller.
    pub fn from_json_with(v: &Value, columns: Columns) -> Result<CalibrateRequest> {
        let r = Fields::top(
            v,
            "request",
            "an object {reference, sensor, velocity?, time?, fit?, directionModel?, ...}",
            Self::KEYS,
            "no such calibrateSweeps field; use",
        )?;
        let sweeps = SweepsRequest::from_fields(&r, columns)?;
        if sweeps.sensor.is_none() {
            return Err(Error::field("sensor", "the sensor's readings, one per reference"));
        }
        let mut options = CalibrationOptions::default();
        match r.raw("fit") {
            None => {}
            Some(Value::Object(fit)) => {
                for key in ["x", "y"] {
                    if fit.contains_key(key) {
                        return Err(Error::field(
                            format!("fit.{key}"),
                            "no data: the maps' inputs and targets are the record's sensor and reference",
                        ));
                    }
                }
                let mut merged = options.fit.clone();
                for (k, v) in fit {
                    merged[k] = v.clone();
                }
                // checked here, with paths under `fit`, before any map is fitted
                let mut probe = merged.clone();
                probe["x"] = serde_json::json!([0.0, 1.0]);
                probe["y"] = serde_json::json!([0.0, 1.0]);
                FitRequest::from_json(&probe).map_err(|e| e.within("fit"))?;
                options.fit = merged;
            }
            Some(_) => return Err(Error::field("fit", "an object of fitGp fields")),
        }
        options.model = DirectionModel::parse(r.raw("directionModel"), "directionModel")?;
        Ok(CalibrateRequest { sweeps, options })
    }

    /// Calibrate the record ([`calibrate`]).
    pub fn calibrate(&self) -> Result<SweepCalibration> {
        calibrate(&self.sweeps.record(), &self.sweeps.detection, &self.sweeps.iso, &self.options)
    }
}
