//! What a fit is asked and what it reports, the same for every engine: the engine asked for
//! ([`Engine`]), the options ([`FitOptions`], [`FourierOptions`]), the report
//! ([`FitReport`], [`EngineChoice`]), and the results ([`Prediction`], eq. 2.26;
//! [`Samples`], App. A.4; [`CrossValidation`](crate::gp::CrossValidation)).

use crate::error::{Error, Result};
use crate::gp::engines::fourier::{DEFAULT_MAX_FEATURES, DEFAULT_TOLERANCE};
use crate::gp::{Mean, Noise};
use crate::kernels::Kernel;
use crate::linalg::JitterPolicy;
use crate::optimize::{OptimizeOptions, OptimizeReport};
use crate::points::Points;
use serde_json::{json, Value};

/// Which engine fits a model: asked for in a request, and reported as the one that ran.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Engine {
    /// The exact engine that the cost model expects to be cheapest.
    #[default]
    Auto,
    /// The dense engine ([`DenseGp`](crate::gp::DenseGp)): any kernel and likelihood, O(N³).
    Dense,
    /// The Fourier engine ([`FourierGp`](crate::gp::engines::fourier::FourierGp)): periodic products with fixed periods and sums of them, O(N K²) once and O(K³) per evaluation.
    Fourier,
    /// The state-space engine ([`StateSpaceGp`](crate::gp::engines::statespace::StateSpaceGp)): 1-D Matérn-family kernels by Kalman filtering, O(N).
    StateSpace,
}

impl Engine {
    /// Every engine choice, in the order the spec error messages list them.
    pub const ALL: [Engine; 4] = [Engine::Auto, Engine::Dense, Engine::Fourier, Engine::StateSpace];
    /// The engine's name in specs and reports (`auto`, `dense`, `fourier`, `statespace`).
    pub fn name(self) -> &'static str {
        match self {
            Engine::Auto => "auto",
            Engine::Dense => "dense",
            Engine::Fourier => "fourier",
            Engine::StateSpace => "statespace",
        }
    }
    /// Parse the `engine` field (absent: `auto`).
    pub fn parse(v: Option<&Value>, field: &str) -> Result<Self> {
        match v {
            None | Some(Value::Null) => Ok(Engine::Auto),
            Some(Value::String(s)) => match Engine::ALL.into_iter().find(|e| e.name() == s) {
                Some(e) => Ok(e),
                None => Err(Error::field(
                    field,
                    format!(
                        "one of \"auto\", \"dense\", \"fourier\", \"statespace\" (got \"{s}\")"
                    ),
                )),
            },
            Some(other) => Err(Error::field(
                field,
                format!("one of \"auto\", \"dense\", \"fourier\", \"statespace\" (got {other})"),
            )),
        }
    }
}

impl std::fmt::Display for Engine {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// An engine equals its name (`"dense"`, …), as specs and reports spell it.
impl PartialEq<&str> for Engine {
    fn eq(&self, name: &&str) -> bool {
        self.name() == *name
    }
}

/// What a fit conditions on: the data (x, y), the prior (kernel and mean) and the likelihood.
#[derive(Clone, Debug)]
pub struct Problem {
    /// Training inputs X.
    pub x: Points,
    /// Training targets y.
    pub y: Vec<f64>,
    /// The prior covariance, with its initial hyperparameters.
    pub kernel: Box<dyn Kernel>,
    /// The prior mean m(x).
    pub mean: Mean,
    /// The likelihood.
    pub noise: Noise,
}

/// What a fitted GP is conditioned on, at the fitted values: the [`Problem`]'s data, prior
/// and likelihood, borrowed from the engine that holds them.
#[derive(Clone, Copy)]
pub struct Conditioned<'a> {
    /// Training inputs X.
    pub x: &'a Points,
    /// Training targets y.
    pub y: &'a [f64],
    /// The prior covariance at the fitted hyperparameters.
    pub kernel: &'a dyn Kernel,
    /// The prior mean m(x).
    pub mean: Mean,
    /// The likelihood at the fitted values (σ² and any fixed part).
    pub noise: &'a Noise,
}

/// Options of the Fourier engine's basis (see `structured::basis`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FourierOptions {
    /// Truncation tolerance: normalised prior weight left out per order combination.
    pub tolerance: f64,
    /// Cap on feature columns.
    pub max_features: usize,
}

impl Default for FourierOptions {
    fn default() -> Self {
        FourierOptions { tolerance: DEFAULT_TOLERANCE, max_features: DEFAULT_MAX_FEATURES }
    }
}

impl FourierOptions {
    /// `{tolerance?, maxFeatures?}`.
    pub fn parse(v: Option<&Value>, field: &str) -> Result<Self> {
        let mut o = FourierOptions::default();
        let Some(v) = v.filter(|v| !v.is_null()) else { return Ok(o) };
        let obj = v
            .as_object()
            .ok_or_else(|| Error::field(field, "an object {tolerance?, maxFeatures?}"))?;
        for (k, x) in obj {
            match k.as_str() {
                "tolerance" => {
                    o.tolerance = x.as_f64().filter(|t| *t > 0.0 && *t < 1.0).ok_or_else(|| {
                        Error::field(
                            format!("{field}.tolerance"),
                            format!("a number in (0, 1) (got {x})"),
                        )
                    })?
                }
                "maxFeatures" => {
                    o.max_features =
                        x.as_u64().filter(|m| (1..=100_000).contains(m)).ok_or_else(|| {
                            Error::field(
                                format!("{field}.maxFeatures"),
                                format!("a whole number in 1..=100000 (got {x})"),
                            )
                        })? as usize
                }
                _ => {
                    return Err(Error::field(
                        format!("{field}.{}", crate::error::key(k)),
                        "no such option; use tolerance, maxFeatures",
                    ))
                }
            }
        }
        Ok(o)
    }
    /// The JSON form `{tolerance, maxFeatures}`.
    pub fn to_json(&self) -> Value {
        json!({"tolerance": self.tolerance, "maxFeatures": self.max_features})
    }
}

/// How to fit a GP: optimiser, jitter policy, engine and Fourier-engine options.
#[derive(Clone, Debug, PartialEq)]
pub struct FitOptions {
    /// `None`: keep the given hyperparameters.
    pub optimize: Option<OptimizeOptions>,
    /// Diagonal jitter allowed when K̃ is numerically singular.
    pub jitter: JitterPolicy,
    /// Which engine fits the model.
    pub engine: Engine,
    /// Options of the Fourier engine (truncation tolerance, feature cap).
    pub fourier: FourierOptions,
}

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions {
            optimize: Some(OptimizeOptions::default()),
            jitter: JitterPolicy::default(),
            engine: Engine::Auto,
            fourier: FourierOptions::default(),
        }
    }
}

impl FitOptions {
    /// Likelihood evaluations the optimiser is expected to make: L-BFGS on these likelihoods
    /// stops after 10–40 evaluations per start (`cargo bench --bench engines`), capped by
    /// the iteration limit.
    pub fn expected_evaluations(&self) -> usize {
        match &self.optimize {
            None => 1,
            // "auto" usually stops soon after `agree` starts found the best optimum
            Some(o) => {
                let starts = o.agree.map_or(o.restarts, |k| (k + 1).min(o.restarts)) + 1;
                starts * (o.max_iter as usize + 1).min(25)
            }
        }
    }
    /// The most evaluations the optimiser may make (progress bars use it as the upper end);
    /// with `subsampled: Some(n_theta)` the starts run on a subset, so at most one refinement
    /// per start (after 2 n_theta evaluations of the subset's curvature) and, when the subset is
    /// rejected, every start again on all rows come on top.
    pub fn max_evaluations(&self, subsampled: Option<usize>) -> usize {
        match &self.optimize {
            None => 1,
            // line searches take a few evaluations per iteration
            Some(o) => {
                let starts = o.restarts + 1;
                let per_start = (o.max_iter as usize * 3 + 1).min(o.max_evaluations.max(1));
                match subsampled {
                    None => starts * per_start,
                    Some(n_theta) => starts * (3 * per_start + 2 * n_theta),
                }
            }
        }
    }
    /// Rows of the subset the starts of an `n`-row fit run on, with `engine_default` the
    /// engine's default subset size (`None`: every start on all rows).
    pub fn subset_rows(&self, n: usize, engine_default: usize) -> Option<usize> {
        let limit = self.optimize.as_ref()?.subsample_limit(engine_default);
        crate::optimize::subset_size(n, limit).map(|(_, rows)| rows)
    }
}

/// Estimated seconds of a fit on each engine (`None`: the engine cannot fit it exactly).
#[derive(Clone, Debug, PartialEq, Default, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct CostEstimate {
    /// Seconds on the dense engine.
    pub dense: Option<f64>,
    /// Seconds on the Fourier engine.
    pub fourier: Option<f64>,
    /// Seconds on the state-space engine.
    pub statespace: Option<f64>,
}

/// Which engine ran, which was asked for, and why.
#[derive(Clone, Debug, PartialEq, Default, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct EngineChoice {
    /// The engine that ran (never `auto`).
    pub name: Engine,
    /// The engine asked for.
    pub requested: Engine,
    /// Why this engine (the cost estimate, or what keeps the other one out).
    pub reason: String,
    /// Fourier feature columns (0 on the dense engine).
    pub features: usize,
    /// Estimated seconds on each engine.
    pub cost: CostEstimate,
}

/// How the fit went: reported on the model, never silent.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "camelCase", default)]
pub struct FitReport {
    /// Which engine ran and why.
    pub engine: EngineChoice,
    /// Absolute jitter added to the diagonal of K(X, X) + Σ at the final hyperparameters
    /// (dense engine; the Fourier engine's I + E GᵀG E / σ² needs none).
    pub jitter: f64,
    /// log p(y | X, θ) at the final hyperparameters (thesis eq. 2.37).
    #[serde(deserialize_with = "crate::optimize::lml_or_null")]
    pub log_marginal_likelihood: f64,
    /// The optimiser's summary (`None` when the hyperparameters were kept).
    pub optimizer: Option<OptimizeReport>,
    /// Anything the user should know about the fit (bounds hit, jitter, failed starts).
    pub warnings: Vec<String>,
    /// Which of the optimiser's distinct optima (`optimizer.optima`, best first) the model's
    /// hyperparameters are: 0 for a fit, k after [`GpModel::at_optimum`](crate::gp::GpModel::at_optimum)`(k)`.
    pub optimum: usize,
    /// Blocked cross-validation of the fitted model: held-out RMS and how often its 90 % and
    /// 99 % bands hold the held-out targets (kept in model files; one a file cannot give is
    /// left out, not an error).
    #[serde(
        default,
        deserialize_with = "kept_if_readable",
        skip_serializing_if = "Option::is_none"
    )]
    pub cross_validation: Option<crate::gp::CrossValidation>,
    /// The factor on the latent predictive standard deviation the model's bands carry (1: the
    /// raw posterior; see [`Band`]).
    #[serde(skip_serializing_if = "is_one")]
    pub band_scale: f64,
    /// The white variance the model's latent band carries on top of s² v (0: none; see
    /// [`CrossValidation::band_floor`](crate::gp::CrossValidation::band_floor)).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub band_floor: f64,
    /// What `kernel: "auto"` compared and chose (kept in model files, as the cross-validation).
    #[serde(
        default,
        deserialize_with = "kept_if_readable",
        skip_serializing_if = "Option::is_none"
    )]
    pub selection: Option<crate::gp::select::Selection>,
}

impl Default for FitReport {
    fn default() -> Self {
        FitReport {
            engine: EngineChoice::default(),
            jitter: 0.0,
            log_marginal_likelihood: 0.0,
            optimizer: None,
            warnings: Vec::new(),
            optimum: 0,
            cross_validation: None,
            band_scale: 1.0,
            band_floor: 0.0,
            selection: None,
        }
    }
}

/// A field of an older or foreign model file that does not read as `T` is left out.
fn kept_if_readable<'de, D, T>(d: D) -> std::result::Result<Option<T>, D::Error>
where
    D: serde::Deserializer<'de>,
    T: serde::de::DeserializeOwned,
{
    let v = <serde_json::Value as serde::Deserialize>::deserialize(d)?;
    Ok(serde_json::from_value(v).ok())
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

fn is_one(v: &f64) -> bool {
    *v == 1.0
}

/// Which predictive band a fit reports.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Band {
    /// The posterior as it is.
    #[default]
    Raw,
    /// The latent standard deviation widened by the cross-validation's band factor, so that
    /// the 90 % and 99 % bands hold at least their nominal share of held-out targets.
    Calibrated,
}

/// The predictive distribution at M query points (thesis eq. 2.26).
#[derive(Clone, Debug, PartialEq)]
pub struct Prediction {
    /// Predictive mean at each query point.
    pub mean: Vec<f64>,
    /// Predictive variance of the latent function (white-noise kernel terms included on the
    /// diagonal, as scikit-learn does; the likelihood noise Σ is not).
    pub variance: Vec<f64>,
    /// Row-major M × M predictive covariance, when asked for.
    pub cov: Option<Vec<f64>>,
}

/// Posterior samples: `n` rows of M values, and the jitter their covariance needed.
#[derive(Clone, Debug, PartialEq)]
pub struct Samples {
    /// Row-major n × M sample values.
    pub values: Vec<f64>,
    /// Number of samples n.
    pub n: usize,
    /// Absolute jitter added to the predictive covariance before its Cholesky factor.
    pub jitter: f64,
}
