//! A deployable correction: the calibrated reading f̂(x) of a fitted GP or cascade as a compact,
//! exactly specified function for a device's firmware, with its stated worst-case deviation
//! from the model's predictive mean (thesis eq. 2.26 for one GP, eq. 2.35 for the cascade's
//! final stage f̂_{1→n}).
//!
//! Two forms ([`Correction`]):
//! - **Trigonometric polynomial** (`kind: "trig"`), for kernels with a Fourier basis (products
//!   of periodic kernels with fixed periods and sums of them, see [`crate::gp::engines::fourier`]):
//!   f̂(x) = m(x) + Σ_k [a_k cos(2π f_k·x) + b_k sin(2π f_k·x)], with the frequencies f_k in
//!   **cycles per input unit**, one entry per input dimension (f_kd = j/p_d for order j and
//!   period p_d). On the Fourier engine the weights are the engine's posterior mean weights; on
//!   the dense engine the posterior mean m(x) + Σ_i k(x, x_i) α_i (eq. 2.26) is rewritten
//!   exactly in the kernel's Fourier series, k(x, x_i) = Σ_c λ_c φ_c(x) φ_c(x_i), so
//!   w_c = λ_c Σ_i φ_c(x_i) α_i, for any likelihood covariance. The series' truncation
//!   tolerance is lowered until the polynomial agrees with the dense mean on the check grid to
//!   1e-13 of the correction's range (max − min of f̂ − m over the domain).
//! - **Lookup table** (`kind: "table"`) for any model in 1 or 2 input dimensions: the values
//!   f̂ − m at regular nodes, interpolated linearly or by the not-a-knot cubic spline of
//!   [`crate::lookup::Table`] (1-D), or bilinearly (2-D); periodic dimensions wrap, others
//!   clamp the input into the domain. The resolution is given (`points`) or chosen to meet a
//!   stated worst-case deviation (`maxDeviation`).
//!
//! The table stores f̂ − m, not f̂: with the calibration mean m(x) = x_i (thesis §2.4.4) the
//! correction η = f̂ − m is periodic where the kernel is, f̂ itself is not.
//!
//! Deviation from the model: measured on a check grid 10× denser than the table in every
//! dimension (its nodes are check points), reported as `measured` (largest |table − mean| on
//! it, and `at` where) and `bound`: measured + 2 · Σ_d max|Δ²_d h| / 8, the interpolation
//! error of the gaps between check points (|e − I e| ≤ Σ_d δ_d²/8 ‖∂²_d e‖ for the piecewise
//! linear interpolant I of e on the check grid), with the second differences Δ²_d of h = the
//! GP correction (linear, bilinear: e and the mean have the same second derivative inside a
//! cell) or of e itself (cubic: the spline is C², so e'' is continuous), and a factor 2 for
//! the curvature between the check points. `maxDeviation` requests are met by `bound`.
//!
//! The 99 % band (`band99Max`) is the largest 2.576 · √variance over a band grid of the
//! domain: the model's latent predictive variance, or for a cascade its honest band
//! ([`crate::cascade::BandPrediction::variance`]).

mod writers;

pub use writers::{to_c_header, to_csv, to_json};

use crate::cascade::Cascade;
use crate::error::{Error, Result};
use crate::gp::engines::fourier::FourierBasis;
use crate::gp::{GpModel, Mean};
use crate::kernels::{leaves, Kernel, LeafKind};
use crate::lookup::{Interpolation, Table};
use crate::points::Points;
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::f64::consts::TAU;

/// Format tag of a saved [`Correction`].
pub const CORRECTION_FORMAT: &str = "cascal.correction";
/// Version of the correction files this build writes.
pub const CORRECTION_VERSION: u32 = 1;
/// The check grid is this many times denser than the table in every dimension.
pub const CHECK_FACTOR: usize = 10;
/// z of the two-sided 99 % band.
pub const Z99: f64 = 2.576;
/// A trigonometric export must reproduce the model's mean to this fraction of its range.
pub const TRIG_RELATIVE_TOLERANCE: f64 = 1e-12;
/// Most table nodes per dimension: 1-D linear, 1-D cubic (its spline is solved densely), 2-D.
pub const MAX_POINTS_1D: usize = 65_536;
/// See [`MAX_POINTS_1D`].
pub const MAX_POINTS_CUBIC: usize = 1024;
/// See [`MAX_POINTS_1D`].
pub const MAX_POINTS_2D: usize = 256;

/// What is exported: a fitted GP or a cascade (its final stage's mean, eq. 2.35).
#[derive(Clone, Copy, Debug)]
pub enum Source<'a> {
    /// One fitted GP.
    Model(&'a GpModel),
    /// A fitted cascade: the calibrated reading is its final stage's posterior mean at the raw
    /// reading of the last sensor; its band is the cascade's honest band.
    Cascade(&'a Cascade),
}

impl Source<'_> {
    /// The GP whose mean is the calibrated reading.
    fn model(&self) -> &GpModel {
        match self {
            Source::Model(m) => m,
            Source::Cascade(c) => c.last(),
        }
    }
    /// Mean and variance at `xq`: the model's latent band, or the cascade's honest band.
    fn mean_variance(&self, xq: &Points) -> Result<(Vec<f64>, Vec<f64>)> {
        match self {
            Source::Model(m) => {
                let p = m.predict(xq, false)?;
                Ok((p.mean, p.variance))
            }
            Source::Cascade(c) => {
                let p = c.predict(xq, false)?;
                Ok((p.mean, p.variance))
            }
        }
    }
    /// f̂ − m at `xq`.
    fn correction(&self, xq: &Points) -> Result<Vec<f64>> {
        let m = self.model();
        let mean = m.mean();
        let f = m.predict_mean(xq)?;
        Ok(f.iter().enumerate().map(|(i, v)| v - mean.eval(xq.row(i))).collect())
    }
    fn info(&self) -> SourceInfo {
        let m = self.model();
        let (format, stages, propagation) = match self {
            Source::Model(_) => ("cascal.gp", 1, None),
            Source::Cascade(c) => {
                ("cascal.cascade", c.n_stages(), Some(c.propagation().name().to_string()))
            }
        };
        SourceInfo {
            format: format.into(),
            engine: m.engine().name().into(),
            stages,
            propagation,
            kernel: m.kernel().to_spec(),
            training_points: m.train_x().len(),
            features: None,
            tolerance: None,
        }
    }
}

/// Which form to export.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Kind {
    /// Trig when the kernel has a Fourier basis and no table option was given, else a table.
    #[default]
    Auto,
    /// A trigonometric polynomial.
    Trig,
    /// A lookup table.
    Table,
}

/// How a table interpolates between its nodes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interp {
    /// Piecewise linear (1-D).
    Linear,
    /// Not-a-knot cubic spline (1-D), as [`crate::lookup::Table`].
    Cubic,
    /// Bilinear (2-D).
    Bilinear,
}

impl Interp {
    /// `"linear"`, `"cubic"` or `"bilinear"`.
    pub fn parse(s: &str, field: &str) -> Result<Self> {
        match s {
            "linear" => Ok(Interp::Linear),
            "cubic" => Ok(Interp::Cubic),
            "bilinear" => Ok(Interp::Bilinear),
            other => Err(Error::field(
                field,
                format!("one of \"linear\", \"cubic\" (1-D), \"bilinear\" (2-D) (got \"{other}\")"),
            )),
        }
    }
    /// The name [`Interp::parse`] reads.
    pub fn name(self) -> &'static str {
        match self {
            Interp::Linear => "linear",
            Interp::Cubic => "cubic",
            Interp::Bilinear => "bilinear",
        }
    }
}

/// Options of [`export_correction`].
#[derive(Clone, Debug, PartialEq, Default)]
pub struct ExportOptions {
    /// The form to export.
    pub kind: Kind,
    /// Table nodes per dimension (one value for every dimension, or one per dimension).
    pub points: Option<Vec<usize>>,
    /// Worst-case deviation from the model's mean the table must meet (the tool refines).
    pub max_deviation: Option<f64>,
    /// Table interpolation (default: cubic in 1-D, bilinear in 2-D).
    pub interpolation: Option<Interp>,
    /// `[lo, hi]` per input dimension, overriding the training range / the period.
    pub domain: Option<Vec<[f64; 2]>>,
    /// Fourier truncation tolerance for a trig export of a dense-fitted model (default: lowered
    /// from 1e-12 until the mean is reproduced).
    pub tolerance: Option<f64>,
    /// Names of the input dimensions, carried into the file.
    pub input_names: Option<Vec<String>>,
}

impl ExportOptions {
    /// `{kind?, points?, maxDeviation?, interpolation?, domain?, tolerance?, inputNames?}`;
    /// errors name the field.
    pub fn from_json(v: &Value) -> Result<Self> {
        let mut o = ExportOptions::default();
        if v.is_null() {
            return Ok(o);
        }
        let obj = v.as_object().ok_or_else(|| {
            Error::field("", "an object {kind?, points?, maxDeviation?, interpolation?, domain?, tolerance?, inputNames?}")
        })?;
        for (k, x) in obj {
            if x.is_null() {
                continue;
            }
            match k.as_str() {
                "kind" => {
                    o.kind = match x.as_str() {
                        Some("auto") => Kind::Auto,
                        Some("trig") => Kind::Trig,
                        Some("table") => Kind::Table,
                        _ => {
                            return Err(Error::field(
                                "kind",
                                format!("one of \"auto\", \"trig\", \"table\" (got {x})"),
                            ))
                        }
                    }
                }
                "points" => {
                    let one = |v: &Value, f: &str| -> Result<usize> {
                        v.as_u64().filter(|n| (2..=1 << 20).contains(n)).map(|n| n as usize).ok_or_else(|| {
                            Error::field(f, format!("a whole number of table nodes ≥ 2 (got {v})"))
                        })
                    };
                    o.points = Some(match x {
                        Value::Array(a) => a
                            .iter()
                            .enumerate()
                            .map(|(i, v)| one(v, &format!("points[{i}]")))
                            .collect::<Result<_>>()?,
                        v => vec![one(v, "points")?],
                    });
                }
                "maxDeviation" => {
                    o.max_deviation = Some(check_max_deviation(x.as_f64(), x)?);
                }
                "interpolation" => {
                    let s = x.as_str().ok_or_else(|| {
                        Error::field("interpolation", format!("a string (got {x})"))
                    })?;
                    o.interpolation = Some(Interp::parse(s, "interpolation")?);
                }
                "domain" => {
                    let a = x.as_array().ok_or_else(|| {
                        Error::field("domain", "a list of [lo, hi] per input dimension")
                    })?;
                    let mut d = Vec::with_capacity(a.len());
                    for (i, r) in a.iter().enumerate() {
                        let pair = r.as_array().filter(|p| p.len() == 2);
                        let lo = pair.and_then(|p| p[0].as_f64());
                        let hi = pair.and_then(|p| p[1].as_f64());
                        match (lo, hi) {
                            (Some(lo), Some(hi)) if lo.is_finite() && hi.is_finite() && hi > lo => {
                                d.push([lo, hi])
                            }
                            _ => {
                                return Err(Error::field(
                                    format!("domain[{i}]"),
                                    format!("[lo, hi] with finite lo < hi (got {r})"),
                                ))
                            }
                        }
                    }
                    o.domain = Some(d);
                }
                "tolerance" => {
                    o.tolerance =
                        Some(x.as_f64().filter(|t| *t > 0.0 && *t < 1.0).ok_or_else(|| {
                            Error::field("tolerance", format!("a number in (0, 1) (got {x})"))
                        })?)
                }
                "inputNames" => {
                    let a = x.as_array().ok_or_else(|| {
                        Error::field("inputNames", "a list of strings, one per input dimension")
                    })?;
                    o.input_names = Some(
                        a.iter()
                            .enumerate()
                            .map(|(i, s)| {
                                s.as_str().map(str::to_string).ok_or_else(|| {
                                    Error::field(format!("inputNames[{i}]"), "a string")
                                })
                            })
                            .collect::<Result<_>>()?,
                    );
                }
                _ => {
                    return Err(Error::field(
                        crate::error::key(k),
                        "no such option; use kind, points, maxDeviation, interpolation, domain, tolerance, inputNames",
                    ))
                }
            }
        }
        o.validate()?;
        Ok(o)
    }

    /// Checks that need no model: positive deviation, exclusive resolution options.
    pub fn validate(&self) -> Result<()> {
        if let Some(d) = self.max_deviation {
            check_max_deviation(Some(d), &Value::from(d))?;
        }
        if self.points.is_some() && self.max_deviation.is_some() {
            return Err(Error::field(
                "maxDeviation",
                "either points or maxDeviation, not both (points fixes the resolution, maxDeviation lets the tool choose it)",
            ));
        }
        if let Some(p) = &self.points {
            if let Some(i) = p.iter().position(|&n| n < 2) {
                return Err(Error::field(format!("points[{i}]"), "at least 2 table nodes"));
            }
            if p.is_empty() {
                return Err(Error::field("points", "a node count (or one per dimension)"));
            }
        }
        if self.kind == Kind::Trig {
            for (given, name) in [
                (self.points.is_some(), "points"),
                (self.max_deviation.is_some(), "maxDeviation"),
                (self.interpolation.is_some(), "interpolation"),
            ] {
                if given {
                    return Err(Error::field(
                        name,
                        "absent for kind \"trig\" (a table option; the polynomial reproduces the mean to rounding)",
                    ));
                }
            }
        }
        Ok(())
    }
}

fn check_max_deviation(v: Option<f64>, raw: &Value) -> Result<f64> {
    v.filter(|d| d.is_finite() && *d > 0.0).ok_or_else(|| {
        Error::field("maxDeviation", format!("a finite deviation > 0 in output units (got {raw})"))
    })
}

/// The prior mean m(x) of the correction.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "lowercase", deny_unknown_fields)]
pub enum CorrectionMean {
    /// m(x) = 0.
    Zero,
    /// m(x) = value.
    Constant {
        /// The constant.
        value: f64,
    },
    /// m(x) = x_dim (the calibration mean of thesis §2.4.4).
    Input {
        /// The input dimension.
        dim: usize,
    },
}

impl CorrectionMean {
    fn of(m: Mean) -> Self {
        match m {
            Mean::Zero => CorrectionMean::Zero,
            Mean::Constant(value) => CorrectionMean::Constant { value },
            Mean::Input(dim) => CorrectionMean::Input { dim },
        }
    }
    /// m(x); NaN when `dim` is outside `x`.
    pub fn eval(&self, x: &[f64]) -> f64 {
        match *self {
            CorrectionMean::Zero => 0.0,
            CorrectionMean::Constant { value } => value,
            CorrectionMean::Input { dim } => x.get(dim).copied().unwrap_or(f64::NAN),
        }
    }
}

/// The terms of a trigonometric correction: Σ_k a_k cos(2π f_k·x) + b_k sin(2π f_k·x).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct TrigTerms {
    /// Always `"cycles per input unit"`: f_k·x counts cycles.
    pub frequency_unit: String,
    /// f_k, one entry per input dimension.
    pub frequencies: Vec<Vec<f64>>,
    /// a_k.
    pub cos: Vec<f64>,
    /// b_k.
    pub sin: Vec<f64>,
}

impl TrigTerms {
    /// Σ_k a_k cos(2π r_k) + b_k sin(2π r_k), r_k = f_k·x − ⌊f_k·x⌋ (the phase reduced to one
    /// cycle before the multiplication by 2π, which keeps single precision usable).
    pub fn eval(&self, x: &[f64]) -> f64 {
        let mut s = 0.0;
        for (k, f) in self.frequencies.iter().enumerate() {
            let p: f64 = f.iter().zip(x).map(|(f, x)| f * x).sum();
            let arg = TAU * (p - p.floor());
            let (a, b) = (self.cos.get(k).copied(), self.sin.get(k).copied());
            s += a.unwrap_or(f64::NAN) * arg.cos() + b.unwrap_or(f64::NAN) * arg.sin();
        }
        s
    }
}

/// Per-interval cubic coefficients of a 1-D cubic table: on interval i,
/// v_i + b_i t + c_i t² + d_i t³ with t = x − node_i (input units).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CubicCoefficients {
    /// b_i.
    pub b: Vec<f64>,
    /// c_i.
    pub c: Vec<f64>,
    /// d_i.
    pub d: Vec<f64>,
}

/// A regular grid of correction values f̂ − m.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct GridTable {
    /// Nodes per dimension.
    pub nodes: Vec<usize>,
    /// Position of node 0 per dimension.
    pub start: Vec<f64>,
    /// Node spacing per dimension: node i sits at start + i·step (periodic: step = period /
    /// nodes, and node `nodes` is node 0 again; otherwise step = (hi − lo)/(nodes − 1)).
    pub step: Vec<f64>,
    /// Whether the dimension wraps (else inputs are clamped into [start, start + (nodes−1)·step]).
    pub periodic: Vec<bool>,
    /// Values, row-major (dimension 0 outer).
    pub values: Vec<f64>,
    /// The spline's coefficients (cubic tables; one per interval: nodes − 1, or nodes when
    /// periodic, the last interval closing the period).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cubic: Option<CubicCoefficients>,
}

impl GridTable {
    /// Cell index, the next node and the fraction in [0, 1] of input `x` along dimension `d`.
    fn locate(&self, d: usize, x: f64) -> (usize, usize, f64) {
        let n = self.nodes[d];
        let u = (x - self.start[d]) / self.step[d];
        if self.periodic[d] {
            let u = u.rem_euclid(n as f64);
            let i = (u.floor() as usize).min(n - 1);
            (i, (i + 1) % n, u - i as f64)
        } else {
            let u = u.clamp(0.0, (n - 1) as f64);
            let i = (u.floor() as usize).min(n - 2);
            (i, i + 1, u - i as f64)
        }
    }

    /// The interpolated correction at `x` (NaN for an inconsistent table).
    pub fn eval(&self, x: &[f64]) -> f64 {
        let dims = self.nodes.len();
        let ok = (1..=2).contains(&dims)
            && x.len() == dims
            && self.start.len() == dims
            && self.step.len() == dims
            && self.periodic.len() == dims
            && self.nodes.iter().all(|&n| n >= 2)
            && self.values.len() == self.nodes.iter().product::<usize>();
        if !ok {
            return f64::NAN;
        }
        if dims == 1 {
            let (i, j, s) = self.locate(0, x[0]);
            let v = &self.values;
            match &self.cubic {
                Some(c) => {
                    let (Some(b), Some(cc), Some(d)) = (c.b.get(i), c.c.get(i), c.d.get(i)) else {
                        return f64::NAN;
                    };
                    let t = s * self.step[0];
                    v[i] + t * (b + t * (cc + t * d))
                }
                None => v[i] + s * (v[j] - v[i]),
            }
        } else {
            let (i0, i1, s) = self.locate(0, x[0]);
            let (j0, j1, t) = self.locate(1, x[1]);
            let n1 = self.nodes[1];
            let v = |a: usize, b: usize| self.values[a * n1 + b];
            (1.0 - s) * ((1.0 - t) * v(i0, j0) + t * v(i0, j1))
                + s * ((1.0 - t) * v(i1, j0) + t * v(i1, j1))
        }
    }
}

/// One dimension of the domain.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct DomainDim {
    /// Lower end.
    pub lo: f64,
    /// Upper end (periodic: lo + period).
    pub hi: f64,
    /// Whether the correction is periodic along this dimension with period hi − lo.
    pub periodic: bool,
}

/// How far the correction is from the model's mean.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Deviation {
    /// The requested worst-case deviation, when one was.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stated: Option<f64>,
    /// Largest |correction − model mean| on the check grid.
    pub measured: f64,
    /// Worst-case deviation over the whole domain: `measured` plus the interpolation error of
    /// the gaps between check points (tables; see the module docs); `measured` for trig.
    pub bound: f64,
    /// `measured` / `range`.
    pub relative: f64,
    /// max − min of f̂ − m over the check grid.
    pub range: f64,
    /// Where `measured` was found.
    pub at: Vec<f64>,
    /// Points of the check grid.
    pub check_points: usize,
}

/// Where the correction came from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct SourceInfo {
    /// `cascal.gp` or `cascal.cascade`.
    pub format: String,
    /// Engine of the (final-stage) model.
    pub engine: String,
    /// Stages (1 for one GP).
    pub stages: usize,
    /// The cascade's propagation mode.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub propagation: Option<String>,
    /// The (final-stage) kernel with fitted values.
    pub kernel: Value,
    /// Training points of the (final-stage) model.
    pub training_points: usize,
    /// Fourier feature columns behind a trig export.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub features: Option<usize>,
    /// Fourier truncation tolerance behind a trig export.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tolerance: Option<f64>,
}

/// A deployable correction: see the module docs. Serialises to the `cascal.correction` JSON.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Correction {
    /// `cascal.correction`.
    pub format: String,
    /// [`CORRECTION_VERSION`].
    pub version: u32,
    /// `trig` or `table`.
    pub kind: String,
    /// Input dimensions (raw readings per call).
    pub input_dims: usize,
    /// Names of the inputs, when given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub input_names: Option<Vec<String>>,
    /// m(x).
    pub mean: CorrectionMean,
    /// The trigonometric terms (kind `trig`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub terms: Option<TrigTerms>,
    /// The table (kind `table`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub table: Option<GridTable>,
    /// `trigonometric`, `linear`, `cubic` or `bilinear`.
    pub interpolation: String,
    /// The domain the deviation and band refer to.
    pub domain: Vec<DomainDim>,
    /// Deviation from the model's mean.
    pub max_deviation: Deviation,
    /// Largest half-width 2.576 · √variance of the 99 % band over the band grid.
    pub band99_max: f64,
    /// Where `band99Max` was found.
    pub band99_at: Vec<f64>,
    /// Points of the band grid.
    pub band_check_points: usize,
    /// Where the correction came from.
    pub source: SourceInfo,
}

impl Correction {
    /// The calibrated reading f̂(x) at the raw reading `x` (one value per input dimension):
    /// the reference evaluation that the C header reproduces. NaN for a wrong-length or
    /// non-finite `x`.
    pub fn evaluate(&self, x: &[f64]) -> f64 {
        if x.len() != self.input_dims || x.iter().any(|v| !v.is_finite()) {
            return f64::NAN;
        }
        self.mean.eval(x) + self.correction_at(x)
    }

    /// f̂(x) − m(x).
    fn correction_at(&self, x: &[f64]) -> f64 {
        match (&self.terms, &self.table) {
            (Some(t), _) => t.eval(x),
            (None, Some(t)) => t.eval(x),
            (None, None) => f64::NAN,
        }
    }

    /// Number of terms (trig) or table values.
    pub fn size(&self) -> usize {
        match (&self.terms, &self.table) {
            (Some(t), _) => t.frequencies.len(),
            (None, Some(t)) => t.values.len(),
            _ => 0,
        }
    }

    /// Read a correction file written by [`to_json`].
    pub fn from_json(v: &Value) -> Result<Correction> {
        let obj = v.as_object().ok_or_else(|| Error::field("correction", "an object"))?;
        if obj.get("format").and_then(Value::as_str) != Some(CORRECTION_FORMAT) {
            return Err(Error::field("format", format!("\"{CORRECTION_FORMAT}\"")));
        }
        if obj.get("version").and_then(Value::as_u64) != Some(CORRECTION_VERSION as u64) {
            return Err(Error::field("version", CORRECTION_VERSION.to_string()));
        }
        let c: Correction = serde_json::from_value(v.clone())
            .map_err(|e| Error::field("correction", format!("a {CORRECTION_FORMAT} file ({e})")))?;
        match (c.kind.as_str(), &c.terms, &c.table) {
            ("trig", Some(t), _) => {
                if t.cos.len() != t.frequencies.len() || t.sin.len() != t.frequencies.len() {
                    return Err(Error::shape(
                        "terms",
                        format!("{} cos and sin weights", t.frequencies.len()),
                        format!("{} and {}", t.cos.len(), t.sin.len()),
                    ));
                }
                if let Some(k) = t.frequencies.iter().position(|f| f.len() != c.input_dims) {
                    return Err(Error::shape(
                        format!("terms.frequencies[{k}]"),
                        format!("{} entries", c.input_dims),
                        t.frequencies[k].len().to_string(),
                    ));
                }
            }
            ("table", _, Some(t)) => {
                let dims = c.input_dims;
                let consistent = (1..=2).contains(&dims)
                    && [t.nodes.len(), t.start.len(), t.step.len(), t.periodic.len()]
                        .iter()
                        .all(|&l| l == dims)
                    && t.nodes.iter().all(|&n| n >= 2)
                    && t.step.iter().chain(&t.start).all(|v| v.is_finite())
                    && t.step.iter().all(|&h| h > 0.0)
                    && t.values.len() == t.nodes.iter().product::<usize>()
                    && t.values.iter().all(|v| v.is_finite());
                if !consistent {
                    return Err(Error::field(
                        "table",
                        "a consistent table (1 or 2 dimensions; nodes ≥ 2, finite start, step > 0 and periodic per dimension; Π nodes finite values)",
                    ));
                }
                if let Some(cc) = &t.cubic {
                    let intervals = t.nodes[0] - usize::from(!t.periodic[0]);
                    if dims != 1
                        || [cc.b.len(), cc.c.len(), cc.d.len()].iter().any(|&l| l != intervals)
                    {
                        return Err(Error::shape(
                            "table.cubic",
                            format!("a 1-D table with {intervals} coefficients b, c, d (one per interval)"),
                            format!("{dims}-D, {} / {} / {}", cc.b.len(), cc.c.len(), cc.d.len()),
                        ));
                    }
                }
            }
            _ => return Err(Error::field("kind", "\"trig\" with terms or \"table\" with table")),
        }
        Ok(c)
    }
}

/// The predictive mean and variance of a source on the band grid of a domain (2048 points in
/// 1-D, 64 × 64 in 2-D): what `band99Max` is the largest half-width over. Built once, it
/// serves the export and whoever draws the band (the calibration report).
#[derive(Clone, Debug)]
pub struct BandGrid {
    /// The domain it covers.
    pub domain: Vec<DomainDim>,
    /// The grid points, dimension 0 outer (row-major, the last dimension fastest).
    pub points: Points,
    /// The coordinates per dimension.
    pub axes: Vec<Vec<f64>>,
    /// Predictive mean f̂ at each point.
    pub mean: Vec<f64>,
    /// The band's variance at each point (a model's latent, a cascade's honest band).
    pub variance: Vec<f64>,
}

impl BandGrid {
    /// The band grid of `source` over the domain of `options` (default: the period or the
    /// training range per input).
    pub fn of(source: Source<'_>, options: &ExportOptions) -> Result<Self> {
        let domain = domain_of(source.model(), options.domain.as_deref())?;
        let n = if domain.len() == 1 { vec![2048] } else { per_dim(4096, domain.len()) };
        let (points, axes) = grid(&domain, &n)?;
        let (mean, variance) = source.mean_variance(&points)?;
        Ok(BandGrid { domain, points, axes, mean, variance })
    }
}

/// Export the calibrated reading of `source` as a [`Correction`] (see the module docs).
pub fn export_correction(source: Source<'_>, options: &ExportOptions) -> Result<Correction> {
    options.validate()?;
    export_correction_with(source, options, &BandGrid::of(source, options)?)
}

/// [`export_correction`] with the band grid already computed (by [`BandGrid::of`] with the
/// same source and options).
pub fn export_correction_with(
    source: Source<'_>,
    options: &ExportOptions,
    band: &BandGrid,
) -> Result<Correction> {
    options.validate()?;
    let model = source.model();
    let dims = model.train_x().dims();
    if let Some(n) = &options.input_names {
        if n.len() != dims {
            return Err(Error::shape(
                "inputNames",
                format!("{dims} names, one per input dimension"),
                n.len().to_string(),
            ));
        }
    }
    let domain = band.domain.clone();
    let table_asked = options.points.is_some()
        || options.max_deviation.is_some()
        || options.interpolation.is_some();
    let mut c = match options.kind {
        Kind::Trig => trig(source, &domain, options)?,
        Kind::Table => table(source, &domain, options)?,
        Kind::Auto if table_asked => table(source, &domain, options)?,
        // a trig export that cannot reach the stated accuracy falls back to a table
        Kind::Auto => match trig_basis(model, 1e-12) {
            Ok(_) => match trig(source, &domain, options) {
                Ok(c) => c,
                Err(_) => table(source, &domain, options)?,
            },
            Err(_) => table(source, &domain, options)?,
        },
    };
    c.input_names = options.input_names.clone();
    let (band, at, points) = band_max(band)?;
    c.band99_max = band;
    c.band99_at = at;
    c.band_check_points = points;
    Ok(c)
}

/// Per input dimension: the period of the correction when the kernel is periodic along it
/// (every leaf acting on it periodic with a fixed period, all periods commensurate: the
/// longest is an integer multiple of the others), else `None`.
pub fn kernel_periods(kernel: &dyn Kernel, dims: usize) -> Vec<Option<f64>> {
    let mut periods = vec![Vec::new(); dims];
    let mut broken = vec![false; dims];
    for leaf in leaves(kernel) {
        let active = leaf.active(dims);
        match leaf.kind {
            // a constant or white leaf adds no variation along any input
            LeafKind::Constant | LeafKind::White => {}
            LeafKind::Periodic => {
                let fixed = leaf.is_fixed("period");
                let p = leaf.core.param("period");
                for (k, &d) in active.iter().enumerate() {
                    // a per-dimension period has one value per active dimension, a shared one
                    // serves them all
                    let pk = if p.per_dim { p.values.get(k).copied() } else { Some(p.values[0]) };
                    match (fixed, pk) {
                        (true, Some(pk)) if d < dims && pk > 0.0 => periods[d].push(pk),
                        _ if d < dims => broken[d] = true,
                        _ => {}
                    }
                }
            }
            _ => {
                for &d in active.iter().filter(|&&d| d < dims) {
                    broken[d] = true;
                }
            }
        }
    }
    (0..dims)
        .map(|d| {
            if broken[d] || periods[d].is_empty() {
                return None;
            }
            let big = periods[d].iter().copied().fold(0.0, f64::max);
            periods[d]
                .iter()
                .all(|p| {
                    let r = big / p;
                    (r - r.round()).abs() <= 1e-9 * r
                })
                .then_some(big)
        })
        .collect()
}

/// The domain: the given one, or per dimension [0, period) when the kernel is periodic along
/// it, else the training inputs' range. A given range on a periodic dimension stays periodic
/// only when it spans exactly the period.
pub(crate) fn domain_of(model: &GpModel, given: Option<&[[f64; 2]]>) -> Result<Vec<DomainDim>> {
    let x = model.train_x();
    let dims = x.dims();
    let periods = kernel_periods(model.kernel(), dims);
    if let Some(g) = given {
        if g.len() != dims {
            return Err(Error::shape(
                "domain",
                format!("{dims} ranges [lo, hi], one per input dimension"),
                g.len().to_string(),
            ));
        }
    }
    (0..dims)
        .map(|d| {
            if let Some([lo, hi]) = given.map(|g| g[d]) {
                let periodic =
                    periods[d].is_some_and(|p| ((hi - lo) - p).abs() <= 1e-12 * p.max(1.0));
                return Ok(DomainDim { lo, hi, periodic });
            }
            if let Some(p) = periods[d] {
                return Ok(DomainDim { lo: 0.0, hi: p, periodic: true });
            }
            let (lo, hi) = (0..x.len())
                .map(|i| x.row(i)[d])
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
            if hi > lo {
                Ok(DomainDim { lo, hi, periodic: false })
            } else {
                Err(Error::field(
                    format!("domain[{d}]"),
                    format!("a range [lo, hi] (the training inputs of dimension {d} span no range: all {lo})"),
                ))
            }
        })
        .collect()
}

/// A regular grid over the domain: `n[d]` points per dimension (periodic: the end excluded),
/// row-major with dimension 0 outer; also the coordinates per dimension.
pub(crate) fn grid(domain: &[DomainDim], n: &[usize]) -> Result<(Points, Vec<Vec<f64>>)> {
    let axes: Vec<Vec<f64>> = domain
        .iter()
        .zip(n)
        .map(|(d, &n)| {
            let intervals = if d.periodic { n } else { n - 1 };
            let step = (d.hi - d.lo) / intervals as f64;
            (0..n).map(|i| d.lo + i as f64 * step).collect()
        })
        .collect();
    let total: usize = n.iter().product();
    let dims = n.len();
    let mut data = Vec::with_capacity(total * dims);
    for flat in 0..total {
        let mut rest = flat;
        let mut row = vec![0.0; dims];
        for d in (0..dims).rev() {
            row[d] = axes[d][rest % n[d]];
            rest /= n[d];
        }
        data.extend(row);
    }
    Ok((Points::new(data, dims, "grid")?, axes))
}

/// Points per dimension of a grid of about `total` points.
fn per_dim(total: usize, dims: usize) -> Vec<usize> {
    let side = (total as f64).powf(1.0 / dims as f64).floor().max(3.0) as usize;
    vec![side; dims]
}

/// Largest 99 % half-width over the band grid, where, and the grid's size.
fn band_max(band: &BandGrid) -> Result<(f64, Vec<f64>, usize)> {
    let (i, max) = band
        .variance
        .iter()
        .copied()
        .enumerate()
        .fold((0, f64::NEG_INFINITY), |a, b| if b.1 > a.1 { b } else { a });
    if !max.is_finite() {
        return Err(Error::Numerical { what: "the predictive variance over the domain".into() });
    }
    Ok((Z99 * max.max(0.0).sqrt(), band.points.row(i).to_vec(), band.points.len()))
}

/// Largest |a − b|, where (index), and max − min of `b`.
fn compare(a: &[f64], b: &[f64]) -> (f64, usize, f64) {
    let (mut worst, mut at) = (0.0, 0);
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        let d = (x - y).abs();
        if d > worst || d.is_nan() {
            worst = d;
            at = i;
        }
    }
    let (lo, hi) =
        b.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| (l.min(v), h.max(v)));
    (worst, at, hi - lo)
}

/// The kernel with every hyperparameter of its periodic leaves fixed at its value: its Fourier
/// basis is then sized for these values, not for the whole optimisation range.
fn fixed_kernel(kernel: &dyn Kernel) -> Box<dyn Kernel> {
    let mut k = kernel.clone_box();
    k.for_each_leaf_mut(&mut |kind, core| {
        if kind == LeafKind::Periodic {
            core.params.iter_mut().for_each(|p| p.fixed = true);
        }
    });
    k
}

/// The Fourier basis a trig export of `model` uses at tolerance `tol` (the engine's own for a
/// Fourier-fitted model), or why there is none.
fn trig_basis(model: &GpModel, tol: f64) -> Result<FourierBasis> {
    if let Some(f) = model.as_fourier() {
        return Ok(f.basis().clone());
    }
    let k = fixed_kernel(model.kernel());
    let dims = model.train_x().dims();
    match FourierBasis::new(k.as_ref(), dims, tol, 50_000)? {
        Ok(b) => Ok(b),
        Err(why) => Err(Error::field(
            "kind",
            format!("\"table\" for this model: a trigonometric correction needs a kernel with a Fourier basis (products of periodic kernels with fixed periods, or sums of them), got {why}"),
        )),
    }
}

/// Trig terms of `model`'s mean at tolerance `tol`: frequencies, cos and sin weights (equal
/// frequencies merged), and the number of feature columns.
#[allow(clippy::type_complexity)]
fn trig_terms(model: &GpModel, tol: f64) -> Result<(TrigTerms, usize, f64)> {
    let basis = trig_basis(model, tol)?;
    let cols = basis.column_frequencies();
    let w = match (model.as_fourier(), model.as_dense()) {
        (Some(f), _) => f.mean_weights(),
        (None, Some(d)) => {
            let k = fixed_kernel(model.kernel());
            let (lam, _) = basis.column_variances(k.as_ref(), false)?;
            let x = d.train_x();
            crate::linalg::check_dense(
                "the Fourier features of the training inputs",
                x.len(),
                cols.len(),
                1,
            )?;
            let phi = basis.features(x.data(), x.len());
            let alpha = d.alpha();
            (0..cols.len())
                .map(|c| lam[c] * (0..x.len()).map(|i| phi[(i, c)] * alpha[i]).sum::<f64>())
                .collect()
        }
        (None, None) => unreachable!("a model is dense or Fourier"),
    };
    let mut terms = TrigTerms {
        frequency_unit: "cycles per input unit".into(),
        frequencies: vec![],
        cos: vec![],
        sin: vec![],
    };
    let mut index: std::collections::HashMap<Vec<u64>, usize> = Default::default();
    for ((f, sin), w) in cols.into_iter().zip(w) {
        let key: Vec<u64> = f.iter().map(|v| (v + 0.0).to_bits()).collect();
        let k = *index.entry(key).or_insert_with(|| {
            terms.frequencies.push(f.clone());
            terms.cos.push(0.0);
            terms.sin.push(0.0);
            terms.frequencies.len() - 1
        });
        if sin {
            terms.sin[k] += w;
        } else {
            terms.cos[k] += w;
        }
    }
    let features = basis.n_columns();
    Ok((terms, features, basis.tolerance()))
}

fn trig(source: Source<'_>, domain: &[DomainDim], options: &ExportOptions) -> Result<Correction> {
    let model = source.model();
    let dims = domain.len();
    let n = if dims == 1 { vec![16_384] } else { per_dim(16_384, dims) };
    let (g, _) = grid(domain, &n)?;
    let want = source.correction(&g)?;
    let tolerances: Vec<f64> = match (options.tolerance, model.as_fourier()) {
        (Some(t), None) => vec![t],
        (_, Some(_)) => vec![model.options().fourier.tolerance],
        (None, None) => vec![1e-12, 1e-14, 1e-16, 1e-18, 1e-20],
    };
    let mut best: Option<(Correction, f64)> = None;
    for tol in tolerances {
        let (terms, features, tol) = trig_terms(model, tol)?;
        let mut c = Correction {
            format: CORRECTION_FORMAT.into(),
            version: CORRECTION_VERSION,
            kind: "trig".into(),
            input_dims: dims,
            input_names: None,
            mean: CorrectionMean::of(model.mean()),
            terms: Some(terms),
            table: None,
            interpolation: "trigonometric".into(),
            domain: domain.to_vec(),
            max_deviation: Deviation {
                stated: None,
                measured: 0.0,
                bound: 0.0,
                relative: 0.0,
                range: 0.0,
                at: vec![],
                check_points: g.len(),
            },
            band99_max: 0.0,
            band99_at: vec![],
            band_check_points: 0,
            source: SourceInfo { features: Some(features), tolerance: Some(tol), ..source.info() },
        };
        let got: Vec<f64> = (0..g.len()).map(|i| c.correction_at(g.row(i))).collect();
        let (worst, at, range) = compare(&got, &want);
        let scale = if range > 0.0 {
            range
        } else {
            want.iter().fold(0.0, |a: f64, b| a.max(b.abs())).max(f64::MIN_POSITIVE)
        };
        c.max_deviation.measured = worst;
        c.max_deviation.bound = worst;
        c.max_deviation.range = range;
        c.max_deviation.relative = worst / scale;
        c.max_deviation.at = g.row(at).to_vec();
        let rel = worst / scale;
        let done = rel <= 0.1 * TRIG_RELATIVE_TOLERANCE;
        if best.as_ref().is_none_or(|(_, r)| rel < *r) {
            best = Some((c, rel));
        }
        if done {
            break;
        }
    }
    let (c, rel) = best.expect("at least one tolerance");
    if rel > TRIG_RELATIVE_TOLERANCE || rel.is_nan() {
        return Err(Error::field(
            "tolerance",
            format!("a Fourier truncation that reproduces the mean to {TRIG_RELATIVE_TOLERANCE:e} of its range (the best reached {rel:.2e}); use kind \"table\""),
        ));
    }
    Ok(c)
}

fn table(source: Source<'_>, domain: &[DomainDim], options: &ExportOptions) -> Result<Correction> {
    let dims = domain.len();
    if dims > 2 {
        return Err(Error::field(
            "kind",
            format!("\"trig\" for a model of {dims} input dimensions (tables are 1-D or 2-D)"),
        ));
    }
    let interp =
        options.interpolation.unwrap_or(if dims == 1 { Interp::Cubic } else { Interp::Bilinear });
    match (interp, dims) {
        (Interp::Bilinear, 1) => {
            return Err(Error::field(
                "interpolation",
                "\"linear\" or \"cubic\" for a 1-D table (bilinear is 2-D)",
            ))
        }
        (Interp::Linear | Interp::Cubic, 2) => {
            return Err(Error::field(
                "interpolation",
                "\"bilinear\" for a 2-D table (linear and cubic are 1-D)",
            ))
        }
        _ => {}
    }
    let cap = match (interp, dims) {
        (Interp::Cubic, _) => MAX_POINTS_CUBIC,
        (_, 1) => MAX_POINTS_1D,
        _ => MAX_POINTS_2D,
    };
    let min_nodes = if interp == Interp::Cubic { 4 } else { 2 };
    let build = |n: &[usize]| table_at(source, domain, interp, n);
    if let Some(p) = &options.points {
        let n = match p.len() {
            1 => vec![p[0]; dims],
            l if l == dims => p.clone(),
            l => {
                return Err(Error::shape(
                    "points",
                    if dims == 1 {
                        "one node count".to_string()
                    } else {
                        format!("one node count, or {dims} (one per input)")
                    },
                    l.to_string(),
                ))
            }
        };
        for (d, &k) in n.iter().enumerate() {
            if k < min_nodes || k > cap {
                return Err(Error::field(
                    if p.len() == 1 { "points".to_string() } else { format!("points[{d}]") },
                    format!("{min_nodes}..={cap} nodes for a {} table (got {k})", interp.name()),
                ));
            }
        }
        return build(&n);
    }
    let Some(target) = options.max_deviation else {
        return build(&vec![if dims == 1 { 256 } else { 64 }; dims]);
    };
    let order = if interp == Interp::Cubic { 4.0 } else { 2.0 };
    let mut n = vec![if dims == 1 { 16 } else { 12 }; dims];
    let mut last = None;
    for _ in 0..40 {
        let c = build(&n)?;
        let bound = c.max_deviation.bound;
        if bound <= target {
            let mut c = c;
            c.max_deviation.stated = Some(target);
            return Ok(c);
        }
        if n.iter().all(|&k| k >= cap) {
            last = Some(bound);
            break;
        }
        let grow = (bound / target).powf(1.0 / order) * 1.1;
        n = n.iter().map(|&k| ((k as f64 * grow).ceil() as usize).max(k + 1).min(cap)).collect();
    }
    Err(Error::field(
        "maxDeviation",
        format!(
            "a deviation a {} table of at most {cap} nodes per dimension can meet (it reaches {:.3e}, asked {target:.3e}); ask for more, use kind \"trig\" or cubic interpolation",
            interp.name(),
            last.unwrap_or(f64::NAN)
        ),
    ))
}

/// A table of `n` nodes per dimension, with its deviation measured on the check grid.
fn table_at(
    source: Source<'_>,
    domain: &[DomainDim],
    interp: Interp,
    n: &[usize],
) -> Result<Correction> {
    let model = source.model();
    let dims = n.len();
    let check_n: Vec<usize> = domain
        .iter()
        .zip(n)
        .map(|(d, &k)| if d.periodic { k * CHECK_FACTOR } else { (k - 1) * CHECK_FACTOR + 1 })
        .collect();
    let (g, _) = grid(domain, &check_n)?;
    let h = source.correction(&g)?;
    if let Some(i) = h.iter().position(|v| !v.is_finite()) {
        return Err(Error::Numerical { what: format!("the model's mean at {:?}", g.row(i)) });
    }
    // nodes are every CHECK_FACTOR-th check point
    let node_index = |idx: &[usize]| -> usize {
        let mut flat = 0;
        for d in 0..dims {
            flat = flat * check_n[d] + idx[d] * CHECK_FACTOR;
        }
        flat
    };
    let values: Vec<f64> = if dims == 1 {
        (0..n[0]).map(|i| h[node_index(&[i])]).collect()
    } else {
        (0..n[0])
            .flat_map(|i| (0..n[1]).map(move |j| (i, j)))
            .map(|(i, j)| h[node_index(&[i, j])])
            .collect()
    };
    let step: Vec<f64> = domain
        .iter()
        .zip(n)
        .map(|(d, &k)| (d.hi - d.lo) / if d.periodic { k } else { k - 1 } as f64)
        .collect();
    let cubic = if interp == Interp::Cubic {
        let d = domain[0];
        let k = n[0];
        let (xs, ys): (Vec<f64>, Vec<f64>) = if d.periodic {
            // the node after the last is node 0 one period on
            let mut xs: Vec<f64> = (0..k).map(|i| d.lo + i as f64 * step[0]).collect();
            xs.push(d.hi);
            let mut ys = values.clone();
            ys.push(values[0]);
            (xs, ys)
        } else {
            ((0..k).map(|i| d.lo + i as f64 * step[0]).collect(), values.clone())
        };
        let t = Table::new(&xs, &ys, Interpolation::Cubic, "table")?;
        let (b, c, dd) = t.coefficients();
        Some(CubicCoefficients { b: b.to_vec(), c: c.to_vec(), d: dd.to_vec() })
    } else {
        None
    };
    let table = GridTable {
        nodes: n.to_vec(),
        start: domain.iter().map(|d| d.lo).collect(),
        step,
        periodic: domain.iter().map(|d| d.periodic).collect(),
        values,
        cubic,
    };
    let got: Vec<f64> = (0..g.len()).map(|i| table.eval(g.row(i))).collect();
    let (worst, at, range) = compare(&got, &h);
    // curvature of the gaps between check points
    let e: Vec<f64> = got.iter().zip(&h).map(|(a, b)| a - b).collect();
    let curved = if interp == Interp::Cubic { &e } else { &h };
    let gap: f64 = (0..dims)
        .map(|d| 2.0 * max_second_difference(curved, &check_n, d, domain[d].periodic) / 8.0)
        .sum();
    let scale = if range > 0.0 { range } else { f64::MIN_POSITIVE };
    Ok(Correction {
        format: CORRECTION_FORMAT.into(),
        version: CORRECTION_VERSION,
        kind: "table".into(),
        input_dims: dims,
        input_names: None,
        mean: CorrectionMean::of(model.mean()),
        terms: None,
        table: Some(table),
        interpolation: interp.name().into(),
        domain: domain.to_vec(),
        max_deviation: Deviation {
            stated: None,
            measured: worst,
            bound: worst + gap,
            relative: worst / scale,
            range,
            at: g.row(at).to_vec(),
            check_points: g.len(),
        },
        band99_max: 0.0,
        band99_at: vec![],
        band_check_points: 0,
        source: source.info(),
    })
}

/// Largest |v[i−1] − 2 v[i] + v[i+1]| along dimension `d` of a row-major grid of shape `n`
/// (wrapping when `periodic`).
fn max_second_difference(v: &[f64], n: &[usize], d: usize, periodic: bool) -> f64 {
    let stride: usize = n[d + 1..].iter().product();
    let len = n[d];
    let mut worst: f64 = 0.0;
    for flat in 0..v.len() {
        let i = (flat / stride) % len;
        let base = flat - i * stride;
        let at = |k: usize| v[base + k * stride];
        let (prev, next) = if periodic {
            ((i + len - 1) % len, (i + 1) % len)
        } else if i == 0 || i + 1 == len {
            continue;
        } else {
            (i - 1, i + 1)
        };
        worst = worst.max((at(prev) - 2.0 * at(i) + at(next)).abs());
    }
    worst
}
