//! The JSON request of a plan (shared by the CLI and the JS binding). Every error names the
//! field at fault.
//!
//! ```json
//! { "kernel": {…}, "noise": {…}?, "mean": {…}?, "existing": Points?, "existingTargets": [..]?,
//!   "candidates": Points,
//!   "metric": {"type": "rmsStd"|"maxStd"|"totalPower"|"bandPower", "grid": Points?,
//!              "band": [f1, f2]?, …uncertaintyPsd options (dx, window, nperseg, includeNoise…)},
//!   "target": number?, "maxPoints": number, "strategy": "greedy"|"equidistant"|"random"?,
//!   "seed": number?, "engine": "auto"|"dense"|"fourier"?, "fourier": {tolerance, maxFeatures}? }
//! ```
//! Points are `number[][]` rows, a `number[]` column or `{data, dims}`. From a model or a
//! cascade stage ([`PlanRequest::from_model_json`]) the prior fields are not allowed.

use super::metric::{metric_field, MetricKind, MetricSpec};
use super::{Prior, Strategy};
use crate::error::{key, Error, Result};
use crate::gp::{Engine, FourierOptions, GpModel, Mean, Noise};
use crate::kernels::parse_kernel;
use crate::points::Points;
use crate::request::{f64_list, points_from_json};
use crate::spectra::spec::uncertainty_options;
use serde_json::{Map, Value};

/// A parsed plan request.
#[derive(Clone, Debug)]
pub struct PlanRequest {
    /// Where the posterior comes from.
    pub prior: Prior,
    /// Inputs that may be measured.
    pub candidates: Points,
    /// What to minimise, and where.
    pub metric: MetricSpec,
    /// Stop when the metric is at or below this value.
    pub target: Option<f64>,
    /// Most points to add.
    pub max_points: usize,
    /// How to choose.
    pub strategy: Strategy,
    /// Seed of the random strategy.
    pub seed: u64,
    /// Posterior form: auto, dense or fourier (feature space).
    pub engine: Engine,
    /// Basis options of the feature form (request with a kernel only).
    pub fourier: FourierOptions,
}

const PLAN_KEYS: [&str; 6] = ["candidates", "metric", "target", "maxPoints", "strategy", "seed"];
const PRIOR_KEYS: [&str; 5] = ["kernel", "noise", "mean", "existing", "existingTargets"];

fn metric_spec(v: &Value) -> Result<MetricSpec> {
    let o = v.as_object().ok_or_else(|| {
        Error::field(
            "metric",
            "{type: \"rmsStd\"|\"maxStd\"|\"totalPower\"|\"bandPower\", grid?, band?, …}",
        )
    })?;
    let kind = MetricKind::parse(
        o.get("type").and_then(Value::as_str).ok_or_else(|| {
            Error::field("metric.type", "\"rmsStd\", \"maxStd\", \"totalPower\" or \"bandPower\"")
        })?,
        "metric.type",
    )?;
    let grid = match o.get("grid") {
        None | Some(Value::Null) => None,
        Some(g) => Some(points_from_json(g, "metric.grid")?),
    };
    let band = match o.get("band") {
        None | Some(Value::Null) => None,
        Some(b) => {
            let b = f64_list(b, "metric.band")?;
            if b.len() != 2 || !(b[0] >= 0.0 && b[1] > b[0]) {
                return Err(Error::field(
                    "metric.band",
                    "[f1, f2] with 0 <= f1 < f2 (cycles per input unit)",
                ));
            }
            Some([b[0], b[1]])
        }
    };
    if band.is_some() && kind != MetricKind::BandPower {
        return Err(Error::field("metric.band", "only with type \"bandPower\""));
    }
    let mut rest = Map::new();
    for (k, val) in o {
        if !["type", "grid", "band"].contains(&k.as_str()) {
            rest.insert(k.clone(), val.clone());
        }
    }
    let psd = match kind {
        MetricKind::RmsStd | MetricKind::MaxStd => {
            if let Some(k) = rest.keys().next() {
                return Err(Error::field(
                    format!("metric.{}", key(k)),
                    "no such option for a variance metric; use type, grid",
                ));
            }
            None
        }
        MetricKind::TotalPower | MetricKind::BandPower => {
            for k in ["method", "samples", "seed"] {
                if rest.contains_key(k) {
                    return Err(Error::field(
                        format!("metric.{k}"),
                        "no such option: a plan uses the exact expected PSD (method \"exact\")",
                    ));
                }
            }
            // dx (or fs) may be left to the grid: a placeholder, reset to NaN below
            let given = rest.contains_key("dx") || rest.contains_key("fs");
            let (mut opts, _) =
                uncertainty_options(&Value::Object(rest), Some(1.0), &[]).map_err(metric_field)?;
            if !given {
                opts.estimator.dx = f64::NAN;
            }
            Some(opts)
        }
    };
    Ok(MetricSpec { kind, grid, band, psd })
}

fn common(obj: &Map<String, Value>, prior: Prior) -> Result<PlanRequest> {
    let candidates = points_from_json(
        obj.get("candidates").ok_or_else(|| {
            Error::field("candidates", "the inputs that may be measured (Points)")
        })?,
        "candidates",
    )?;
    let metric = metric_spec(
        obj.get("metric").ok_or_else(|| Error::field("metric", "{type, grid?, band?, …}"))?,
    )?;
    let target = match obj.get("target") {
        None | Some(Value::Null) => None,
        Some(t) => Some(t.as_f64().filter(|t| t.is_finite() && *t >= 0.0).ok_or_else(|| {
            Error::field("target", format!("a finite metric value >= 0 (got {t})"))
        })?),
    };
    let max_points = obj
        .get("maxPoints")
        .ok_or_else(|| Error::field("maxPoints", "the most points to add (a whole number >= 1)"))?
        .as_u64()
        .filter(|n| (1..=1_000_000).contains(n))
        .ok_or_else(|| Error::field("maxPoints", "a whole number in 1..=1000000"))?
        as usize;
    let strategy = match obj.get("strategy") {
        None | Some(Value::Null) => Strategy::Greedy,
        Some(s) => Strategy::parse(
            s.as_str().ok_or_else(|| Error::field("strategy", "a string"))?,
            "strategy",
        )?,
    };
    let seed = match obj.get("seed") {
        None | Some(Value::Null) => 0,
        Some(s) => s.as_u64().ok_or_else(|| Error::field("seed", "a whole number >= 0"))?,
    };
    if obj.contains_key("seed") && strategy != Strategy::Random {
        return Err(Error::field("seed", "only with strategy \"random\""));
    }
    let engine = Engine::parse(obj.get("engine"), "engine")?;
    let fourier = FourierOptions::parse(obj.get("fourier"), "fourier")?;
    Ok(PlanRequest {
        prior,
        candidates,
        metric,
        target,
        max_points,
        strategy,
        seed,
        engine,
        fourier,
    })
}

fn check_keys(obj: &Map<String, Value>, allowed: &[&str], what: &str) -> Result<()> {
    if let Some(k) = obj.keys().find(|k| !allowed.contains(&k.as_str())) {
        return Err(Error::field(
            key(k),
            format!("no such field; {what} takes {}", allowed.join(", ")),
        ));
    }
    Ok(())
}

impl PlanRequest {
    /// A request with its own prior: kernel (hyperparameters as given), noise, existing points.
    pub fn from_json(v: &Value) -> Result<Self> {
        let obj = v.as_object().ok_or_else(|| {
            Error::field(
                "plan",
                "an object {kernel, noise?, existing?, candidates, metric, maxPoints, …}",
            )
        })?;
        let allowed: Vec<&str> =
            PLAN_KEYS.iter().chain(&PRIOR_KEYS).chain(&["engine", "fourier"]).copied().collect();
        check_keys(obj, &allowed, "a plan")?;
        let kernel =
            parse_kernel(obj.get("kernel").ok_or_else(|| Error::field("kernel", "a kernel spec"))?)
                .map_err(|e| e.within("kernel"))?;
        let noise = match obj.get("noise") {
            None | Some(Value::Null) => Noise::default(),
            Some(n) => Noise::from_spec(n).map_err(|e| {
                if e.field_path().starts_with("noise") {
                    e
                } else {
                    e.within("noise")
                }
            })?,
        };
        let existing = match obj.get("existing") {
            None | Some(Value::Null) => None,
            Some(x) => Some(points_from_json(x, "existing")?),
        };
        if let Some(m) = obj.get("mean").filter(|m| !m.is_null()) {
            let mean = Mean::from_spec(m)?;
            if let Some(x) = &existing {
                mean.check_input_dims(x.dims())?;
            }
        }
        if let Some(t) = obj.get("existingTargets").filter(|t| !t.is_null()) {
            let t = f64_list(t, "existingTargets")?;
            let n = existing.as_ref().map_or(0, Points::len);
            if t.len() != n {
                return Err(Error::shape(
                    "existingTargets",
                    format!("{n} values, one per existing point"),
                    format!("{} values", t.len()),
                ));
            }
        }
        common(obj, Prior::Spec { kernel, noise, existing })
    }

    /// A request planned on a fitted model (a cascade stage's model): its kernel with the
    /// fitted hyperparameters, its likelihood (σ² for the added points) and training inputs.
    pub fn from_model_json(model: &GpModel, v: &Value) -> Result<Self> {
        let obj = v
            .as_object()
            .ok_or_else(|| Error::field("plan", "an object {candidates, metric, maxPoints, …}"))?;
        if let Some(k) = obj.keys().find(|k| PRIOR_KEYS.contains(&k.as_str())) {
            return Err(Error::field(
                key(k),
                "no such field when planning from a fitted model (its kernel, noise and training inputs are used)",
            ));
        }
        let allowed: Vec<&str> = PLAN_KEYS.iter().chain(&["engine"]).copied().collect();
        check_keys(obj, &allowed, "a plan on a model")?;
        common(obj, Prior::Model(Box::new(model.clone())))
    }

    /// A request planned on stage `stage` of a fitted cascade (that stage's model).
    pub fn from_cascade_json(
        cascade: &crate::cascade::Cascade,
        stage: usize,
        v: &Value,
    ) -> Result<Self> {
        let s = cascade.stage(stage).map_err(|_| {
            Error::field(
                "stage",
                format!("a stage index below {} (got {stage})", cascade.n_stages()),
            )
        })?;
        Self::from_model_json(&s.model, v)
    }
}
