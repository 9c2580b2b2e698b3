//! Cascaded calibration of n sensors through GP regression (thesis §2.2–2.4, Procedure 1,
//! Algorithm 1, eq. 2.29–2.35), generalised from n = 3 to any depth and to multi-dimensional
//! readings per stage.
//!
//! Stage 0 is the first-stage regression: sensor S_{n−1} against the reference S_n
//! (`input`, `target`). Each later stage k fits the next, less accurate sensor against the
//! *virtual targets* Ŷ = f̂_{k−1}(Ȳ_ref) produced by the cascade so far (eq. 2.34): `reference`
//! holds the readings of the sensor above (the input sensor of stage k−1) taken together with
//! this stage's `input`, and stage k−1 already maps that sensor onto S_n. So stage k models
//! f̂_{i→n} directly and the final stage is the calibration f̂_{1→n}.
//!
//! Likelihood covariance of a later stage (`Propagation`):
//! - `Full` (default): Σ = cov(f̂_{k−1}(Ȳ_ref)) + σ²·I, σ² learned — the propagated model
//!   uncertainty (eq. 2.34) plus the sensors' own measurement noise, which eq. 2.34 as printed
//!   leaves out although the readings of eq. 2.38 carry ε.
//! - `Literal`: Σ = cov(f̂_{k−1}(Ȳ_ref)) alone, eq. 2.34 exactly as printed. That matrix has
//!   rank ≤ N_{k−1} < N_k, so it is singular and only the engine's jitter (reported in the
//!   stage's fit report) makes it factorable; the fitted stage then interpolates the virtual
//!   targets almost exactly (see the report for how that behaves in the Monte Carlo).
//! - `Diagonal`: only the predictive variances diag(cov) plus σ² (learned).
//! - `None`: Alternative 1 of §2.5.1, Σ = σ²·I with σ² learned.
//!
//! Choices where the thesis is silent (also in the report):
//! - Stage 0 always uses its own noise spec (default: a learned Gaussian σ², eq. 2.30).
//! - A later stage's `noise` spec must be Gaussian (it is the σ² part); in `Literal` mode it
//!   is ignored, since Σ has no σ² there.
//! - Warm start (allowed by the issue): when `warm_start` is set and a later stage's kernel has
//!   as many free hyperparameters as the stage above, its initial theta (and σ²) are the
//!   stage above's optimum, clamped into its own bounds.
//! - Bad input: every stage needs ≥ 3 points, finite values, as many targets/references as
//!   inputs, references with as many columns as the stage above's inputs, and no duplicate
//!   input rows with different targets (references).

mod spec;

pub use spec::CascadeRequest;

use crate::error::{Error, Result};
use crate::gp::{FitOptions, FixedNoise, GpModel, LearnedNoise, Mean, Noise, Prediction};
use crate::kernels::{Kernel, KernelExt};
use crate::points::Points;
use serde_json::{json, Value};

/// How the previous stage's predictive covariance enters a virtual regression.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Propagation {
    #[default]
    Full,
    Literal,
    Diagonal,
    None,
}

impl Propagation {
    pub fn name(self) -> &'static str {
        match self {
            Propagation::Full => "full",
            Propagation::Literal => "literal",
            Propagation::Diagonal => "diagonal",
            Propagation::None => "none",
        }
    }
    pub fn parse(s: &str, field: &str) -> Result<Self> {
        Ok(match s {
            "full" => Propagation::Full,
            "literal" => Propagation::Literal,
            "diagonal" => Propagation::Diagonal,
            "none" => Propagation::None,
            other => return Err(Error::field(field, format!("one of \"full\", \"literal\", \"diagonal\", \"none\" (got \"{other}\")"))),
        })
    }
    /// Whether the stage needs the full predictive covariance of the stage above.
    fn needs_cov(self) -> bool {
        matches!(self, Propagation::Full | Propagation::Literal)
    }
}

/// What a stage regresses on.
#[derive(Clone, Debug)]
pub enum StageData {
    /// Stage 0: observed reference values (S_n readings).
    Target(Vec<f64>),
    /// Later stages: readings of the sensor above, passed through the cascade so far.
    Reference(Points),
}

/// One stage of a cascade to fit.
#[derive(Clone, Debug)]
pub struct StageSpec {
    pub input: Points,
    pub data: StageData,
    pub kernel: Box<dyn Kernel>,
    pub mean: Mean,
    /// Stage 0: the full likelihood (any noise spec). Later stages: only `learned` is used
    /// (the σ² of `Full`/`Diagonal`/`None`).
    pub noise: Noise,
    pub options: FitOptions,
}

/// A fitted stage: its GP and, for later stages, the reference readings it was fitted from.
#[derive(Clone, Debug)]
pub struct CascadeStage {
    pub model: GpModel,
    pub reference: Option<Points>,
}

/// A fitted cascade f̂_{1→n}.
#[derive(Clone, Debug)]
pub struct Cascade {
    propagation: Propagation,
    stages: Vec<CascadeStage>,
}

/// Check one stage's arrays; `k` names it in errors.
fn validate_stage(k: usize, s: &StageSpec, prev_dims: Option<usize>) -> Result<()> {
    let f = |x: &str| format!("stages[{k}].{x}");
    let n = s.input.len();
    if n < 3 {
        return Err(Error::shape(f("input"), "at least 3 points", format!("{n}")));
    }
    match (&s.data, prev_dims) {
        (StageData::Target(t), None) => {
            if t.len() != n {
                return Err(Error::shape(f("target"), format!("{n} values, one per row of stages[{k}].input"), t.len().to_string()));
            }
            if let Some(i) = t.iter().position(|v| !v.is_finite()) {
                return Err(Error::field(format!("stages[{k}].target[{i}]"), format!("a finite number (got {})", t[i])));
            }
        }
        (StageData::Reference(r), Some(d)) => {
            if r.len() != n {
                return Err(Error::shape(f("reference"), format!("{n} rows, one per row of stages[{k}].input"), format!("{} rows", r.len())));
            }
            if r.dims() != d {
                return Err(Error::shape(
                    f("reference"),
                    format!("{d} columns, the input dimension of stages[{}] (the stages must chain)", k - 1),
                    format!("{} columns", r.dims()),
                ));
            }
        }
        (StageData::Target(_), Some(_)) => return Err(Error::field(f("reference"), "readings of the sensor above (only stage 0 has a target)")),
        (StageData::Reference(_), None) => return Err(Error::field(f("target"), "the reference values (stage 0 has a target, not a reference)")),
    }
    // Points::new already rejected non-finite inputs, but StageSpec may be built by hand.
    if let Some(i) = s.input.data().iter().position(|v| !v.is_finite()) {
        let d = s.input.dims();
        return Err(Error::field(format!("stages[{k}].input[{}][{}]", i / d, i % d), "a finite number"));
    }
    check_duplicates(k, s)
}

/// Duplicate input rows whose targets (references) differ make the noise-free part of the
/// model contradictory; reject them with both row numbers.
fn check_duplicates(k: usize, s: &StageSpec) -> Result<()> {
    let x = &s.input;
    let mut idx: Vec<usize> = (0..x.len()).collect();
    let cmp_rows = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(p, q)| p.total_cmp(q)).find(|o| o.is_ne()).unwrap_or(std::cmp::Ordering::Equal);
    idx.sort_by(|&a, &b| cmp_rows(x.row(a), x.row(b)));
    for w in idx.windows(2) {
        let (a, b) = (w[0].min(w[1]), w[0].max(w[1]));
        if x.row(a) == x.row(b) {
            let differ = match &s.data {
                StageData::Target(t) => t[a] != t[b],
                StageData::Reference(r) => r.row(a) != r.row(b),
            };
            if differ {
                let what = if matches!(s.data, StageData::Target(_)) { "target" } else { "reference" };
                return Err(Error::field(format!("stages[{k}].input[{b}]"), format!("no duplicate of row {a} with a different {what}")));
            }
        }
    }
    Ok(())
}

impl Cascade {
    /// Fit every stage in order (Algorithm 1, generalised to n stages).
    pub fn fit(stages: Vec<StageSpec>, propagation: Propagation, warm_start: bool) -> Result<Cascade> {
        if stages.is_empty() {
            return Err(Error::field("stages", "at least one stage"));
        }
        let mut prev_dims = None;
        for (k, s) in stages.iter().enumerate() {
            validate_stage(k, s, prev_dims)?;
            prev_dims = Some(s.input.dims());
        }
        let mut fitted: Vec<CascadeStage> = Vec::with_capacity(stages.len());
        for (k, s) in stages.into_iter().enumerate() {
            let stage = match (s.data, fitted.last()) {
                (StageData::Target(t), _) => {
                    let m = GpModel::fit(s.input, t, s.kernel, s.mean, s.noise, &s.options).map_err(|e| e.within(&format!("stages[{k}]")))?;
                    CascadeStage { model: m, reference: None }
                }
                (StageData::Reference(r), Some(prev)) => {
                    let m = fit_virtual(k, &prev.model, s.input, &r, s.kernel, s.mean, s.noise.learned, &s.options, propagation, warm_start)?;
                    CascadeStage { model: m, reference: Some(r) }
                }
                (StageData::Reference(_), None) => unreachable!("validated: stage 0 has a target"),
            };
            fitted.push(stage);
        }
        Ok(Cascade { propagation, stages: fitted })
    }

    /// Fit one virtual regression (stage index 1) after an already fitted stage `prev`, without
    /// refitting it: the Monte Carlo shares one stage-0 fit between propagation modes.
    pub fn fit_stage_after(prev: &GpModel, spec: StageSpec, propagation: Propagation, warm_start: bool) -> Result<GpModel> {
        validate_stage(1, &spec, Some(prev.train_x().dims()))?;
        let StageData::Reference(r) = spec.data else { unreachable!("validated: a later stage has a reference") };
        fit_virtual(1, prev, spec.input, &r, spec.kernel, spec.mean, spec.noise.learned, &spec.options, propagation, warm_start)
    }

    pub fn propagation(&self) -> Propagation {
        self.propagation
    }
    pub fn n_stages(&self) -> usize {
        self.stages.len()
    }
    pub fn stages(&self) -> &[CascadeStage] {
        &self.stages
    }
    /// Stage `k` (0 = first-stage regression), or an error naming the valid range.
    pub fn stage(&self, k: usize) -> Result<&CascadeStage> {
        self.stages.get(k).ok_or_else(|| Error::field("k", format!("a stage index below {} (got {k})", self.stages.len())))
    }
    /// The calibration f̂_{1→n}: the final stage.
    pub fn last(&self) -> &GpModel {
        &self.stages.last().expect("a cascade has at least one stage").model
    }
    pub fn input_dims(&self) -> usize {
        self.last().train_x().dims()
    }

    /// Mean, variance and (when asked) covariance of f̂_{1→n}(xq), eq. (2.35).
    pub fn predict(&self, xq: &Points, with_cov: bool) -> Result<Prediction> {
        self.last().predict(xq, with_cov)
    }
    pub fn predict_mean(&self, xq: &Points) -> Result<Vec<f64>> {
        self.last().predict_mean(xq)
    }

    /// The cascade file: every stage's model file and reference readings. Reloading refits
    /// each stage with its saved hyperparameters and likelihood covariance, so predictions are
    /// bit-identical.
    pub fn to_json(&self) -> Value {
        let stages: Vec<Value> = self
            .stages
            .iter()
            .map(|s| {
                let mut v = json!({"model": s.model.to_json()});
                if let Some(r) = &s.reference {
                    v["reference"] = json!({"dims": r.dims(), "data": r.data()});
                }
                v
            })
            .collect();
        json!({"format": "cascal.cascade", "version": 1, "propagation": self.propagation.name(), "stages": stages})
    }

    pub fn from_json(v: &Value) -> Result<Cascade> {
        let obj = v.as_object().ok_or_else(|| Error::field("cascade", "a cascal.cascade object"))?;
        if obj.get("format").and_then(Value::as_str) != Some("cascal.cascade") {
            return Err(Error::field("format", "\"cascal.cascade\""));
        }
        if obj.get("version").and_then(Value::as_u64) != Some(1) {
            return Err(Error::field("version", "1"));
        }
        let propagation = Propagation::parse(obj.get("propagation").and_then(Value::as_str).unwrap_or(""), "propagation")?;
        let list = obj.get("stages").and_then(Value::as_array).filter(|l| !l.is_empty()).ok_or_else(|| Error::field("stages", "a non-empty list of stages"))?;
        let mut stages: Vec<CascadeStage> = Vec::with_capacity(list.len());
        for (k, s) in list.iter().enumerate() {
            let at = format!("stages[{k}]");
            let model = GpModel::from_json(s.get("model").ok_or_else(|| Error::field(format!("{at}.model"), "a cascal.gp model"))?).map_err(|e| e.within(&format!("{at}.model")))?;
            let reference = match (k, s.get("reference")) {
                (0, None) => None,
                (0, Some(_)) => return Err(Error::field(format!("{at}.reference"), "absent on stage 0")),
                (_, None) => return Err(Error::field(format!("{at}.reference"), "the reference readings of a later stage")),
                (_, Some(r)) => {
                    let r = crate::spec::points_from_json(r, &format!("{at}.reference"))?;
                    let d = stages[k - 1].model.train_x().dims();
                    if r.dims() != d || r.len() != model.train_x().len() {
                        return Err(Error::shape(format!("{at}.reference"), format!("{} rows × {d} columns", model.train_x().len()), format!("{} × {}", r.len(), r.dims())));
                    }
                    Some(r)
                }
            };
            stages.push(CascadeStage { model, reference });
        }
        Ok(Cascade { propagation, stages })
    }
}

/// Fit a virtual regression (eq. 2.33–2.35): targets and likelihood covariance from the
/// stage above's predictive distribution at the reference readings.
#[allow(clippy::too_many_arguments)]
fn fit_virtual(
    k: usize,
    prev: &GpModel,
    input: Points,
    reference: &Points,
    mut kernel: Box<dyn Kernel>,
    mean: Mean,
    learned: Option<LearnedNoise>,
    options: &FitOptions,
    propagation: Propagation,
    warm_start: bool,
) -> Result<GpModel> {
    let at = format!("stages[{k}]");
    let n = input.len();
    // Ŷ and cov(Ŷ) of eq. 2.34 (Algorithm 1 step 3).
    let p = prev.predict(reference, propagation.needs_cov()).map_err(|e| e.within(&format!("{at}.reference")))?;
    let mut learned = learned;
    if warm_start && kernel.n_theta() == prev.kernel().n_theta() {
        kernel.set_theta(&prev.kernel().theta_vec());
        if let (Some(l), Some(pl)) = (learned.as_mut(), prev.noise().learned.as_ref()) {
            if !l.fixed {
                l.variance = pl.variance.clamp(l.bounds.0, l.bounds.1);
            }
        }
    }
    let noise = match propagation {
        Propagation::Full => Noise::full(n, p.cov.expect("asked for covariance"), learned),
        Propagation::Literal => Noise::full(n, p.cov.expect("asked for covariance"), None),
        Propagation::Diagonal => Noise { fixed: FixedNoise::PerPoint(p.variance), learned },
        Propagation::None => Noise { fixed: FixedNoise::None, learned },
    };
    if propagation != Propagation::Literal && noise.learned.is_none() {
        return Err(Error::field(format!("{at}.noise"), format!("a gaussian noise (σ²) for propagation \"{}\"", propagation.name())));
    }
    GpModel::fit(input, p.mean, kernel, mean, noise, options).map_err(|e| e.within(&at))
}
