//! One Gaussian-process model type for every engine: fitting (with optional hyperparameter
//! optimisation), prediction (eq. 2.26), posterior samples (App. A.4), k-fold
//! cross-validation, the fit report, and one model file that reloads to bit-identical
//! predictions.
//!
//! The engine is chosen per fit ([`Engine`]):
//! - `dense` ([`DenseGp`]): the Cholesky factor of the N × N training covariance; any kernel,
//!   any likelihood covariance; O(N³) per likelihood evaluation.
//! - `fourier` ([`FourierGp`]): products of periodic kernels with fixed periods, and sums of
//!   such products, exactly in their fixed Fourier feature space (Bayesian linear regression,
//!   Woodbury identity); likelihood σ² I + F Fᵀ; O(N K²) once plus O(K³) per evaluation for
//!   K = features + rank of F.
//! - `statespace` ([`StateSpaceGp`]): Matérn, periodic × Matérn and constant terms (and sums
//!   of them) on one input dimension, by Kalman filtering and smoothing of their SDE form;
//!   likelihood σ² I plus per-point variances; O(N d³) per evaluation for state dimension d.
//! - `auto` picks the engine that is exact for the kernel and the likelihood, and of those the
//!   one the cost model ([`CostModel`]) expects to be cheapest for this N; the report says
//!   which ran and why.

use super::dense::{optimizer_warnings, DenseGp};
use super::mean::Mean;
use super::noise::{FixedNoise, LearnedNoise, Noise};
use crate::error::{Error, Result};
use crate::kernels::{parse_kernel, Kernel, KernelExt};
use crate::linalg::{check_dense, dense_budget, Cholesky, JitterPolicy};
use crate::optimize::{OptimizeOptions, OptimizeReport};
use crate::points::Points;
use crate::statespace::StateSpaceGp;
use crate::structured::{FourierBasis, FourierGp, DEFAULT_MAX_FEATURES, DEFAULT_TOLERANCE};
use faer::Mat;
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use serde_json::{json, Value};

/// Which engine fits a model.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Engine {
    /// The exact engine that the cost model expects to be cheapest.
    #[default]
    Auto,
    /// The dense engine ([`DenseGp`]): any kernel and likelihood, O(N³).
    Dense,
    /// The Fourier engine ([`FourierGp`]): periodic products with fixed periods and sums of them, O(N K²) once and O(K³) per evaluation.
    Fourier,
    /// The state-space engine ([`StateSpaceGp`]): 1-D Matérn-family kernels by Kalman filtering, O(N).
    StateSpace,
}

impl Engine {
    /// The engine's name in specs and reports (`auto`, `dense`, `fourier`).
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
            Some(Value::String(s)) => match s.as_str() {
                "auto" => Ok(Engine::Auto),
                "dense" => Ok(Engine::Dense),
                "fourier" => Ok(Engine::Fourier),
                "statespace" => Ok(Engine::StateSpace),
                other => Err(Error::field(
                    field,
                    format!(
                        "one of \"auto\", \"dense\", \"fourier\", \"statespace\" (got \"{other}\")"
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
    /// The engine that ran (`dense` or `fourier`).
    pub name: String,
    /// The engine asked for (`auto`, `dense` or `fourier`).
    pub requested: String,
    /// Why this engine (the cost estimate, or what keeps the other one out).
    pub reason: String,
    /// Fourier feature columns (0 on the dense engine).
    pub features: usize,
    /// Estimated seconds on each engine.
    pub cost: CostEstimate,
}

/// How the fit went: reported on the model, never silent.
#[derive(Clone, Debug, PartialEq, Default, serde::Serialize, serde::Deserialize)]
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
    /// hyperparameters are: 0 for a fit, k after [`GpModel::at_optimum`]`(k)`.
    pub optimum: usize,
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

/// k-fold cross-validation at the fitted hyperparameters.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
#[serde(rename_all = "camelCase")]
pub struct CrossValidation {
    /// Number of folds k.
    pub folds: usize,
    /// Seed of the random fold assignment.
    pub seed: u64,
    /// RMS of (held-out target − predictive mean of the model fitted without its fold).
    pub rms: f64,
    /// The same RMS per fold.
    pub fold_rms: Vec<f64>,
}

/// Seconds per operation of each engine, measured by `cargo bench --bench engines` on this
/// project's reference machine (2 vCPUs; the bench prints fresh values and the ratio of the
/// predicted to the measured time, so a drift shows). Only ratios matter for the choice.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CostModel {
    /// Dense: seconds per N³ of one likelihood-and-gradient evaluation (Cholesky, K̃⁻¹).
    pub dense_per_n3: f64,
    /// Dense: seconds per N² of one evaluation (the kernel matrix and the gradient's traces,
    /// which dominate below N ≈ 500).
    pub dense_per_n2: f64,
    /// Fourier: seconds per N·K² of the once-only Gram matrix GᵀG without a lattice.
    pub fourier_gram_per_nk2: f64,
    /// Fourier: seconds per N·K of the features or the lattice's structure function.
    pub fourier_setup_per_nk: f64,
    /// Fourier: seconds per K³ of one evaluation (Cholesky and triangular inverse of A).
    pub fourier_per_k3: f64,
    /// Fourier: fixed seconds per evaluation (the column variances and their derivatives).
    pub fourier_per_evaluation: f64,
    /// State space: seconds per filter step per d²·(d + n_θ) of one likelihood-and-gradient
    /// evaluation (d the state dimension, n_θ the free hyperparameters), before a steady state.
    pub statespace_per_step: f64,
}

/// The reference machine's constants (see [`CostModel`]): dense 5.8e-11–3.6e-10 s/N³ measured
/// at N = 1600…200, Fourier 5e-11 s/K³ at K = 277 and 2e-5 s per evaluation at K ≤ 53, setup
/// 1.5e-8–2e-8 s per N·K, state space 7e-9–1.1e-8 s per step per d²(d + n_θ) at N = 100…3200
/// on non-uniform inputs.
pub const COST_MODEL: CostModel = CostModel {
    dense_per_n3: 6e-11,
    dense_per_n2: 3e-8,
    fourier_gram_per_nk2: 6e-10,
    fourier_setup_per_nk: 1.5e-8,
    fourier_per_k3: 5e-11,
    fourier_per_evaluation: 1e-5,
    statespace_per_step: 1e-8,
};

impl CostModel {
    /// Estimated seconds of `evaluations` state-space likelihood evaluations with N = `n`,
    /// state dimension `d` and `n_theta` free hyperparameters.
    pub fn statespace_seconds(
        &self,
        n: usize,
        d: usize,
        n_theta: usize,
        evaluations: usize,
    ) -> f64 {
        let d = d as f64;
        self.statespace_per_step * n as f64 * d * d * (d + n_theta as f64) * evaluations as f64
    }
    /// Estimated seconds of `evaluations` likelihood evaluations on the dense engine with N = `n`.
    pub fn dense_seconds(&self, n: usize, evaluations: usize) -> f64 {
        let n = n as f64;
        (self.dense_per_n3 * n * n * n + self.dense_per_n2 * n * n) * evaluations as f64
    }
    /// Estimated seconds of a Fourier-engine fit with N = `n`, M = `features` and a propagated factor of rank `rank`.
    pub fn fourier_seconds(
        &self,
        n: usize,
        features: usize,
        rank: usize,
        lattice: bool,
        evaluations: usize,
    ) -> f64 {
        let (n, k) = (n as f64, (features + rank) as f64);
        // With a lattice only the blocks with the factor F are formed by matmul.
        let gram_cols = if lattice { rank as f64 } else { k };
        self.fourier_setup_per_nk * n * features as f64
            + self.fourier_gram_per_nk2 * n * gram_cols * k
            + (self.fourier_per_k3 * k * k * k + self.fourier_per_evaluation) * evaluations as f64
    }
}

/// The Fourier engine takes σ² I + F Fᵀ with σ² > 0 (learned or fixed); why not, otherwise.
fn fourier_noise(noise: &Noise) -> std::result::Result<(LearnedNoise, Option<Mat<f64>>), String> {
    NoiseForm::of(noise).fourier_compatible()?;
    let learned = noise.learned.clone().expect("checked: σ² present");
    match &noise.fixed {
        FixedNoise::LowRank(f) => Ok((learned, Some(f.clone()))),
        _ => Ok((learned, None)),
    }
}

/// The shape of a likelihood covariance, which decides the engines that can take it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NoiseForm {
    /// σ² I
    Iid,
    /// σ² I + F Fᵀ with F of this many columns
    LowRank(usize),
    /// per-point variances (+ σ² I)
    PerPoint,
    /// a full N × N covariance (+ σ² I)
    Dense,
    /// no σ² > 0 at all
    NoSigma,
}

impl NoiseForm {
    /// The form of `noise`'s likelihood covariance.
    pub fn of(noise: &Noise) -> NoiseForm {
        let sigma = matches!(&noise.learned, Some(l) if l.variance > 0.0 || !l.fixed);
        match &noise.fixed {
            FixedNoise::PerPoint(_) => NoiseForm::PerPoint,
            FixedNoise::Full { .. } => NoiseForm::Dense,
            _ if !sigma => NoiseForm::NoSigma,
            FixedNoise::None => NoiseForm::Iid,
            FixedNoise::LowRank(f) => NoiseForm::LowRank(f.ncols()),
        }
    }
    fn fourier_compatible(self) -> std::result::Result<(), String> {
        match self {
            NoiseForm::Iid | NoiseForm::LowRank(_) => Ok(()),
            NoiseForm::NoSigma => Err("a likelihood without σ² > 0 (the Fourier engine needs σ² I in its likelihood)".into()),
            NoiseForm::PerPoint => Err("per-point noise variances (the Fourier engine's likelihood is σ² I + F Fᵀ)".into()),
            NoiseForm::Dense => Err("a full N × N likelihood covariance (the Fourier engine's likelihood is σ² I + F Fᵀ)".into()),
        }
    }
}

/// The engine decision for a fit, before it runs: what `estimateCascade` reports and what
/// [`GpModel::fit`] follows.
#[derive(Debug)]
pub struct EnginePlan {
    /// The engine that will run, with its reason and cost estimate.
    pub choice: EngineChoice,
    /// The Fourier basis when the Fourier engine was chosen.
    basis: Option<FourierBasis>,
    /// Whether the state-space engine was chosen.
    statespace: bool,
    /// Bytes of the chosen engine's largest arrays.
    pub bytes: u64,
    /// Whether `bytes` fits the dense-memory budget.
    pub within_budget: bool,
}

impl EnginePlan {
    /// The default subset size of the chosen engine's subsampled starts
    /// ([`crate::optimize::OptimizeOptions::subsample`]); `None`: the engine runs every
    /// start on all rows.
    pub fn subsample_default(&self) -> Option<usize> {
        if self.statespace {
            Some(crate::optimize::DEFAULT_SUBSAMPLE)
        } else if self.basis.is_none() {
            Some(crate::optimize::DEFAULT_DENSE_SUBSAMPLE)
        } else {
            None
        }
    }
}

/// Choose the engine for a fit of `n` points of `dims` columns with a likelihood of shape
/// `noise` (errors: a forced engine that cannot fit this exactly).
pub fn plan_engine(
    kernel: &dyn Kernel,
    dims: usize,
    n: usize,
    noise: NoiseForm,
    options: &FitOptions,
) -> Result<EnginePlan> {
    let evaluations = options.expected_evaluations();
    let requested = options.engine;
    if requested == Engine::StateSpace || requested == Engine::Auto {
        if let Some(plan) = plan_statespace(kernel, dims, n, noise, options, evaluations)? {
            return Ok(plan);
        }
    }
    // Why the Fourier engine cannot take it, or its basis.
    let fourier: std::result::Result<FourierBasis, String> =
        match (requested, noise.fourier_compatible()) {
            (Engine::Dense, _) => Err("the dense engine was requested".into()),
            (_, Err(why)) => Err(why),
            (_, Ok(())) => match FourierBasis::new(
                kernel,
                dims,
                options.fourier.tolerance,
                options.fourier.max_features,
            )? {
                Ok(b) => Ok(b),
                Err(why) => Err(format!("the kernel has no exact Fourier basis: {why}")),
            },
        };
    let rank = match noise {
        NoiseForm::LowRank(r) => r,
        _ => 0,
    };
    let dense_cost = dense_fit_seconds(n, options, evaluations);
    let dense_bytes = (n as u64).saturating_mul(n as u64).saturating_mul(3 * 8);
    let dense_fits = dense_bytes <= dense_budget();
    let fourier_cost = fourier
        .as_ref()
        .ok()
        .map(|b| COST_MODEL.fourier_seconds(n, b.n_columns(), rank, b.has_lattice(), evaluations));
    let mut choice = EngineChoice {
        requested: requested.name().into(),
        cost: CostEstimate { dense: Some(dense_cost), fourier: fourier_cost, statespace: None },
        ..Default::default()
    };
    let use_fourier = match (requested, &fourier) {
        (Engine::Fourier, Err(why)) => return Err(Error::field("engine", format!("a kernel and likelihood the Fourier engine fits exactly: products of periodic kernels with fixed periods or sums of them, with σ² I (+ F Fᵀ) noise (got {why}); use engine \"dense\" or \"auto\""))),
        (Engine::Fourier, Ok(_)) => {
            choice.reason = "requested".into();
            true
        }
        // (a state-space request was planned above: it returned or failed there)
        (Engine::Dense | Engine::StateSpace, _) => {
            choice.reason = "requested".into();
            false
        }
        (Engine::Auto, Err(why)) => {
            choice.reason = format!("only the dense engine is exact here: {why}");
            false
        }
        (Engine::Auto, Ok(b)) => {
            let f = fourier_cost.expect("a basis has a cost");
            if !dense_fits || f < dense_cost {
                choice.reason = format!(
                    "both engines are exact; the Fourier engine ({} features{}) is expected to take {} against the dense engine's {}{}",
                    b.n_columns(),
                    if rank > 0 { format!(" + rank {rank}") } else { String::new() },
                    seconds(f),
                    seconds(dense_cost),
                    if dense_fits { "" } else { " (and the dense engine is over the memory budget)" }
                );
                true
            } else {
                choice.reason = format!("both engines are exact; the dense engine is expected to take {} against the Fourier engine's {} ({} features)", seconds(dense_cost), seconds(f), b.n_columns());
                false
            }
        }
    };
    if use_fourier {
        let b = fourier.expect("checked above");
        let k = (b.n_columns() + rank) as u64;
        choice.name = "fourier".into();
        choice.features = b.n_columns();
        let bytes = (n as u64)
            .saturating_mul(k)
            .saturating_mul(2 * 8)
            .saturating_add(k.saturating_mul(k).saturating_mul(4 * 8));
        Ok(EnginePlan {
            choice,
            basis: Some(b),
            statespace: false,
            bytes,
            within_budget: bytes <= dense_budget(),
        })
    } else {
        choice.name = "dense".into();
        Ok(EnginePlan {
            choice,
            basis: None,
            statespace: false,
            bytes: dense_bytes,
            within_budget: dense_fits,
        })
    }
}

/// The state-space engine's plan: `Some` when it is requested (an error when it cannot fit
/// this exactly) or when `auto` finds it exact and expected to be cheapest; `None` otherwise.
/// Evaluations on all rows of a subsampled optimisation's refinement, expected (11–22 on the
/// long-sweep benchmarks, tests/bench/README.md).
const REFINE_EVALUATIONS: usize = 15;

/// Estimated seconds of a dense fit of `n` rows whose optimiser is expected to make
/// `evaluations` evaluations: on the subset its starts run on, then the refinement's on all.
fn dense_fit_seconds(n: usize, options: &FitOptions, evaluations: usize) -> f64 {
    match options.subset_rows(n, crate::optimize::DEFAULT_DENSE_SUBSAMPLE) {
        Some(rows) if evaluations > 1 => {
            COST_MODEL.dense_seconds(rows, evaluations)
                + COST_MODEL.dense_seconds(n, REFINE_EVALUATIONS)
        }
        _ => COST_MODEL.dense_seconds(n, evaluations),
    }
}

fn plan_statespace(
    kernel: &dyn Kernel,
    dims: usize,
    n: usize,
    noise: NoiseForm,
    options: &FitOptions,
    evaluations: usize,
) -> Result<Option<EnginePlan>> {
    let requested = options.engine;
    let why_not: std::result::Result<usize, String> = match noise {
        NoiseForm::Dense => Err("a full N × N likelihood covariance".into()),
        _ => crate::statespace::Structure::from_spec(&kernel.to_spec()).and_then(|s| {
            s.input_column(dims)?;
            if requested == Engine::Auto && !s.has_matern() {
                return Err(
                    "no Matérn term (auto leaves periodic-only kernels to the other engines)"
                        .into(),
                );
            }
            s.state_dim(&kernel.theta_vec(), options.fourier.tolerance).map_err(|e| e.to_string())
        }),
    };
    let d = match (requested, why_not) {
        (Engine::StateSpace, Err(why)) => {
            return Err(Error::field("engine", format!("a kernel and likelihood the state-space engine fits exactly: matern12/32/52, periodic × matern, constant and white terms and sums of them on one input dimension, with σ² I, per-point noise and a low-rank term F Fᵀ (got {why}); use engine \"dense\" or \"auto\"")))
        }
        (_, Err(_)) => return Ok(None),
        (_, Ok(d)) => d,
    };
    let n_theta = kernel.n_theta() + 1;
    // a low-rank term of rank R: one filter pass and two replays of the mean recursions over
    // R + 1 residuals (statespace::woodbury), ≈ 4 filter passes at R = 19 (measured on the
    // two-stage sweep cascade, tests/bench/README.md)
    let passes = match noise {
        NoiseForm::LowRank(r) => 2 + r / 8,
        _ => 1,
    };
    // starts on a subset (`OptimizeOptions::subsample`): the evaluations on it, then the
    // refinement's on all rows
    let ss = if let (Some(subset), true) =
        (options.subset_rows(n, crate::optimize::DEFAULT_SUBSAMPLE), evaluations > 1)
    {
        COST_MODEL.statespace_seconds(subset.saturating_mul(passes), d, n_theta, evaluations)
            + COST_MODEL.statespace_seconds(
                n.saturating_mul(passes),
                d,
                n_theta,
                REFINE_EVALUATIONS,
            )
    } else {
        COST_MODEL.statespace_seconds(n.saturating_mul(passes), d, n_theta, evaluations)
    };
    let dense = dense_fit_seconds(n, options, evaluations);
    let dense_bytes = (n as u64).saturating_mul(n as u64).saturating_mul(3 * 8);
    let dense_fits = dense_bytes <= dense_budget();
    let reason = if requested == Engine::StateSpace {
        "requested".to_string()
    } else if !dense_fits || ss < dense {
        format!(
            "the state-space engine is exact here (state dimension {d}) and is expected to take {} against the dense engine's {}{}",
            seconds(ss),
            seconds(dense),
            if dense_fits { "" } else { " (and the dense engine is over the memory budget)" }
        )
    } else {
        return Ok(None);
    };
    // filtered and smoothed means and, before a steady state, covariances per distinct input
    // (and the low-rank term's r beside F and r' beside F̃)
    let stacked = match noise {
        NoiseForm::LowRank(r) => 2 * (r + 1),
        _ => 0,
    };
    let bytes = (n as u64).saturating_mul((2 * d * (d + 1) + 4 + stacked) as u64 * 8);
    let choice = EngineChoice {
        name: "statespace".into(),
        requested: requested.name().into(),
        reason,
        features: 0,
        cost: CostEstimate { dense: Some(dense), fourier: None, statespace: Some(ss) },
    };
    Ok(Some(EnginePlan {
        choice,
        basis: None,
        statespace: true,
        bytes,
        within_budget: bytes <= dense_budget(),
    }))
}

fn seconds(s: f64) -> String {
    if s < 1.0 {
        format!("{:.0} ms", s * 1e3)
    } else if s < 3600.0 {
        format!("{s:.1} s")
    } else {
        format!("{:.1} h", s / 3600.0)
    }
}

#[derive(Clone, Debug)]
enum Fitted {
    Dense(Box<DenseGp>),
    /// The Fourier model and its likelihood as a [`Noise`] (σ² and the factor F).
    Fourier(Box<FourierGp>, Noise),
    StateSpace(Box<StateSpaceGp>),
}

/// A fitted Gaussian-process model on one of the engines.
#[derive(Clone, Debug)]
pub struct GpModel {
    fitted: Fitted,
    report: FitReport,
    options: FitOptions,
}

impl GpModel {
    /// Condition a GP on (x, y) on the engine `options.engine` (or the one `auto` chooses),
    /// optimising hyperparameters when `options.optimize` is set.
    pub fn fit(
        x: Points,
        y: Vec<f64>,
        kernel: Box<dyn Kernel>,
        mean: Mean,
        noise: Noise,
        options: &FitOptions,
    ) -> Result<Self> {
        Self::fit_observed(x, y, kernel, mean, noise, options, &|| {})
    }

    /// [`fit`](Self::fit), calling `on_evaluation` after every likelihood evaluation.
    pub fn fit_observed(
        x: Points,
        y: Vec<f64>,
        kernel: Box<dyn Kernel>,
        mean: Mean,
        noise: Noise,
        options: &FitOptions,
        on_evaluation: &dyn Fn(),
    ) -> Result<Self> {
        kernel.check_input_dims(x.dims()).map_err(|e| e.within("kernel"))?;
        noise.check_len(x.len())?;
        let plan = plan_engine(kernel.as_ref(), x.dims(), x.len(), NoiseForm::of(&noise), options)?;
        Self::fit_planned(plan, x, y, kernel, mean, noise, options, on_evaluation)
    }

    /// Fit on the engine of an [`EnginePlan`] made for these inputs.
    #[allow(clippy::too_many_arguments)]
    pub fn fit_planned(
        plan: EnginePlan,
        x: Points,
        y: Vec<f64>,
        kernel: Box<dyn Kernel>,
        mean: Mean,
        noise: Noise,
        options: &FitOptions,
        on_evaluation: &dyn Fn(),
    ) -> Result<Self> {
        let EnginePlan { choice, basis, statespace, .. } = plan;
        if statespace {
            let m = StateSpaceGp::fit_observed(x, y, kernel, mean, noise, options, on_evaluation)?;
            let mut report = m.report().clone();
            report.engine = choice;
            return Ok(GpModel {
                fitted: Fitted::StateSpace(Box::new(m)),
                report,
                options: options.clone(),
            });
        }
        match basis {
            None => {
                let m = DenseGp::fit_observed(x, y, kernel, mean, noise, options, on_evaluation)?;
                let mut report = m.report().clone();
                report.engine = choice;
                Ok(GpModel { fitted: Fitted::Dense(Box::new(m)), report, options: options.clone() })
            }
            Some(basis) => {
                let (learned, factor) =
                    fourier_noise(&noise).map_err(|why| Error::field("noise", why))?;
                let m = FourierGp::fit_with_basis(
                    basis,
                    x,
                    y,
                    kernel,
                    mean,
                    learned.clone(),
                    factor,
                    options,
                    on_evaluation,
                )?;
                let mut report = m.report().clone();
                report.engine = choice;
                let noise = Noise { fixed: noise.fixed, learned: Some(m.noise().clone()) };
                Ok(GpModel {
                    fitted: Fitted::Fourier(Box::new(m), noise),
                    report,
                    options: options.clone(),
                })
            }
        }
    }

    /// "dense", "fourier" or "statespace".
    pub fn engine(&self) -> &'static str {
        match &self.fitted {
            Fitted::Dense(_) => "dense",
            Fitted::Fourier(..) => "fourier",
            Fitted::StateSpace(_) => "statespace",
        }
    }
    /// The state-space model, if the state-space engine fitted it.
    pub fn as_statespace(&self) -> Option<&StateSpaceGp> {
        match &self.fitted {
            Fitted::StateSpace(m) => Some(m),
            _ => None,
        }
    }
    /// The dense model, if the dense engine fitted it.
    pub fn as_dense(&self) -> Option<&DenseGp> {
        match &self.fitted {
            Fitted::Dense(m) => Some(m),
            _ => None,
        }
    }
    /// The Fourier model, if the Fourier engine fitted it.
    pub fn as_fourier(&self) -> Option<&FourierGp> {
        match &self.fitted {
            Fitted::Fourier(m, _) => Some(m),
            _ => None,
        }
    }
    /// The options the model was fitted with.
    pub fn options(&self) -> &FitOptions {
        &self.options
    }
    /// The kernel with fitted hyperparameters.
    pub fn kernel(&self) -> &dyn Kernel {
        match &self.fitted {
            Fitted::Dense(m) => m.kernel(),
            Fitted::Fourier(m, _) => m.kernel(),
            Fitted::StateSpace(m) => m.kernel(),
        }
    }
    /// The prior mean function m(x).
    pub fn mean(&self) -> Mean {
        match &self.fitted {
            Fitted::Dense(m) => m.mean(),
            Fitted::Fourier(m, _) => m.mean(),
            Fitted::StateSpace(m) => m.mean(),
        }
    }
    /// The likelihood with fitted values (σ² and any fixed part).
    pub fn noise(&self) -> &Noise {
        match &self.fitted {
            Fitted::Dense(m) => m.noise(),
            Fitted::Fourier(_, n) => n,
            Fitted::StateSpace(m) => m.noise(),
        }
    }
    /// The training inputs X.
    pub fn train_x(&self) -> &Points {
        match &self.fitted {
            Fitted::Dense(m) => m.train_x(),
            Fitted::Fourier(m, _) => m.train_x(),
            Fitted::StateSpace(m) => m.train_x(),
        }
    }
    /// The training targets y.
    pub fn train_y(&self) -> &[f64] {
        match &self.fitted {
            Fitted::Dense(m) => m.train_y(),
            Fitted::Fourier(m, _) => m.train_y(),
            Fitted::StateSpace(m) => m.train_y(),
        }
    }
    /// How the fit went.
    pub fn report(&self) -> &FitReport {
        &self.report
    }
    /// Absolute jitter added to K̃ (0 on the Fourier engine).
    pub fn jitter(&self) -> f64 {
        self.report.jitter
    }
    /// log p(y | X, θ) at the fitted hyperparameters (thesis eq. 2.37).
    pub fn log_marginal_likelihood(&self) -> f64 {
        self.report.log_marginal_likelihood
    }
    /// Log-space hyperparameters: kernel theta, then the learned noise's log variance if free.
    pub fn theta(&self) -> Vec<f64> {
        let mut t = self.kernel().theta_vec();
        self.noise().theta(&mut t);
        t
    }
    /// Log-space bounds of θ, in the order of [`GpModel::theta`].
    pub fn bounds(&self) -> Vec<(f64, f64)> {
        let mut b = self.kernel().bounds_vec();
        self.noise().bounds(&mut b);
        b
    }

    /// The same model at another of its fit's distinct optima: `index` into the optimiser
    /// report's `optima` (best first; 0 gives the fitted hyperparameters back). The data,
    /// mean, likelihood, engine and options stay; the kernel and noise take that optimum's θ
    /// and the GP is conditioned on them without optimising. The report keeps every start
    /// and optimum, says which one the model is at (`optimum`) and warns when it is not the
    /// best.
    pub fn at_optimum(&self, index: usize) -> Result<GpModel> {
        let opt = self.report.optimizer.as_ref().ok_or_else(|| {
            Error::field(
                "optimum",
                "a model whose hyperparameters were optimised (this one's were kept)",
            )
        })?;
        let Some(optimum) = opt.optima.get(index) else {
            return Err(Error::field(
                "optimum",
                format!(
                    "an index into the fit's {} distinct optima (0 = the best), got {index}",
                    opt.optima.len()
                ),
            ));
        };
        let mut kernel = self.kernel().clone_box();
        let mut noise = self.noise().clone();
        if optimum.theta.len() != kernel.n_theta() + noise.n_theta() {
            return Err(Error::field("optimum", "an optimum of this model's free hyperparameters"));
        }
        let used = kernel.set_theta(&optimum.theta);
        noise.set_theta(&optimum.theta[used..]);
        let engine = match &self.fitted {
            Fitted::Dense(_) => Engine::Dense,
            Fitted::Fourier(..) => Engine::Fourier,
            Fitted::StateSpace(_) => Engine::StateSpace,
        };
        let options = FitOptions { optimize: None, engine, ..self.options.clone() };
        let x = self.train_x().clone();
        let y = self.train_y().to_vec();
        let mut m = GpModel::fit(x, y, kernel, self.mean(), noise, &options)?;
        m.options = self.options.clone();
        m.report.engine = self.report.engine.clone();
        m.report.optimizer = Some(opt.clone());
        m.report.optimum = index;
        let mut warnings = Vec::new();
        if index > 0 {
            warnings.push(format!(
                "the hyperparameters are the fit's optimum {} (log marginal likelihood {:.6}), not its best ({:.6})",
                index + 1,
                optimum.value,
                opt.optima[0].value
            ));
        }
        // bounds hit at this optimum's θ, failed evaluations, competing optima; then jitter
        let at_this = OptimizeReport { theta: optimum.theta.clone(), ..opt.clone() };
        warnings.extend(optimizer_warnings(&at_this, m.kernel(), m.noise(), &m.bounds()));
        warnings.extend(m.report.warnings.iter().cloned());
        m.report.warnings = warnings;
        Ok(m)
    }

    /// Log marginal likelihood and its gradient at another theta, on this model's data.
    pub fn log_marginal_likelihood_at(&self, theta: &[f64]) -> Result<(f64, Vec<f64>)> {
        match &self.fitted {
            Fitted::Dense(m) => m.log_marginal_likelihood_at(theta),
            Fitted::Fourier(m, _) => m.log_marginal_likelihood_at(theta),
            Fitted::StateSpace(m) => m.log_marginal_likelihood_at(theta),
        }
    }

    /// Predictive mean and latent variance (and covariance when `with_cov`) at `xq`, eq. (2.26).
    pub fn predict(&self, xq: &Points, with_cov: bool) -> Result<Prediction> {
        match &self.fitted {
            Fitted::Dense(m) => m.predict(xq, with_cov),
            Fitted::Fourier(m, _) => {
                let (mean, variance) = m.predict(xq)?;
                let cov = if with_cov { Some(m.predictive_covariance(xq)?) } else { None };
                Ok(Prediction { mean, variance, cov })
            }
            Fitted::StateSpace(m) => m.prediction(xq, with_cov),
        }
    }

    /// Predictive mean only at `xq`.
    pub fn predict_mean(&self, xq: &Points) -> Result<Vec<f64>> {
        match &self.fitted {
            Fitted::Dense(m) => m.predict_mean(xq),
            Fitted::Fourier(m, _) => Ok(m.predict(xq)?.0),
            Fitted::StateSpace(m) => Ok(m.predict(xq)?.0),
        }
    }

    /// The predictive mean at `xq` ([`GpModel::predict_mean`]) and a factor F_q (Q × R) of
    /// the predictive covariance there (cov = F_q F_qᵀ) when one of rank below Q exists
    /// exactly: on the Fourier engine from the posterior weight covariance; on the dense
    /// engine when the kernel has a Fourier basis and the likelihood is σ² I (+ F Fᵀ), by
    /// conditioning the Fourier form of the same model at the same hyperparameters. Other
    /// dense models: a pivoted-Cholesky factor whose dropped variance is ≤ `rel_tol` of the
    /// largest predictive variance ([`DenseGp::predictive_mean_and_factor`], which forms the
    /// mean from the same cross-covariance), when at most `max_rank` columns reach that.
    /// `None` otherwise.
    pub fn predictive_mean_and_factor(
        &self,
        xq: &Points,
        rel_tol: f64,
        max_rank: usize,
    ) -> Result<(Vec<f64>, Option<Mat<f64>>)> {
        match &self.fitted {
            Fitted::Fourier(m, _) => Ok((self.predict_mean(xq)?, Some(m.predictive_factor(xq)?))),
            Fitted::StateSpace(_) => Ok((self.predict_mean(xq)?, None)),
            Fitted::Dense(m) => {
                let pivoted = || m.predictive_mean_and_factor(xq, rel_tol, max_rank);
                let Ok((learned, factor)) = fourier_noise(m.noise()) else { return pivoted() };
                let fixed = LearnedNoise { fixed: true, ..learned };
                let opts = FitOptions { optimize: None, ..self.options.clone() };
                let Ok(basis) = FourierBasis::new(
                    m.kernel(),
                    xq.dims(),
                    opts.fourier.tolerance,
                    opts.fourier.max_features,
                )?
                else {
                    return pivoted();
                };
                let twin = FourierGp::fit_with_basis(
                    basis,
                    m.train_x().clone(),
                    m.train_y().to_vec(),
                    m.kernel().clone_box(),
                    m.mean(),
                    fixed,
                    factor,
                    &opts,
                    &|| {},
                )?;
                Ok((self.predict_mean(xq)?, Some(twin.predictive_factor(xq)?)))
            }
        }
    }

    /// k-fold cross-validation at the fitted hyperparameters: points dealt into `folds` folds
    /// by a seeded shuffle; each fold is predicted by the posterior conditioned on the other
    /// folds (Fourier: Gram downdates; dense: the other rows conditioned again).
    /// Hyperparameters are not re-optimised per fold.
    pub fn cross_validate(&self, folds: usize, seed: u64) -> Result<CrossValidation> {
        match &self.fitted {
            Fitted::Fourier(m, _) => m.cross_validate(folds, seed),
            Fitted::Dense(m) => dense_cross_validate(m, folds, seed),
            Fitted::StateSpace(m) => statespace_cross_validate(m, &self.options, folds, seed),
        }
    }

    /// `n` posterior samples of f(xq) via the Cholesky factor of the predictive covariance
    /// (App. A.4): f = μ + L z, z ~ N(0, I) from a generator seeded with `seed`.
    pub fn sample(&self, xq: &Points, n: usize, seed: u64) -> Result<Samples> {
        let m = xq.len();
        check_dense("the samples", n, m, 1)?;
        let p = self.predict(xq, true)?;
        let cov = p.cov.expect("asked for covariance");
        let c = Mat::from_fn(m, m, |i, j| cov[i * m + j]);
        let chol = Cholesky::new(
            c.as_ref(),
            self.options.jitter,
            "the predictive covariance at the sample points",
        )?;
        let l = chol.l();
        let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
        let mut values = Vec::with_capacity(n * m);
        let mut z = vec![0.0; m];
        for _ in 0..n {
            z.iter_mut().for_each(|z| *z = StandardNormal.sample(&mut rng));
            for i in 0..m {
                let lz: f64 = (0..=i).map(|k| l[(i, k)] * z[k]).sum();
                values.push(p.mean[i] + lz);
            }
        }
        Ok(Samples { values, n, jitter: chol.jitter })
    }

    /// The model file: specs with fitted values, the training data, the engine and its
    /// options, and the fit report.
    pub fn to_json(&self) -> Value {
        let x = self.train_x();
        let mut fit = serde_json::to_value(&self.report).unwrap_or(Value::Null);
        if let Some(m) = self.as_fourier() {
            fit["lattice"] = Value::from(m.basis().has_lattice());
            fit["neglectedPriorVariance"] =
                m.neglected_variance().ok().map_or(Value::Null, Value::from);
        }
        // enough for the same basis on reload (the cap only rejects, it never truncates)
        let fourier = FourierOptions {
            max_features: self.options.fourier.max_features.max(self.report.engine.features),
            ..self.options.fourier
        };
        json!({
            "format": "cascal.gp",
            "version": 2,
            "engine": self.engine(),
            "fourier": fourier.to_json(),
            "kernel": self.kernel().to_spec(),
            "mean": self.mean().to_spec(),
            "noise": self.noise().to_spec(),
            "x": {"dims": x.dims(), "data": x.data()},
            "y": self.train_y(),
            "jitter": self.options.jitter,
            "fit": fit,
        })
    }

    /// Reload a model file (`cascal.gp` version 1 or 2, or the Fourier engine's former
    /// `cascal.structured-gp`): the same specs and data conditioned again on the same engine
    /// with the same arithmetic, so predictions are bit-identical to the saved model's.
    pub fn from_json(v: &Value) -> Result<Self> {
        let obj = v.as_object().ok_or_else(|| Error::field("model", "a cascal.gp model object"))?;
        let format = obj.get("format").and_then(Value::as_str);
        let version = obj.get("version").and_then(Value::as_u64);
        let engine = match (format, version) {
            (Some("cascal.gp"), Some(1)) => Engine::Dense,
            (Some("cascal.gp"), Some(2)) => match obj.get("engine") {
                Some(Value::String(s)) if s == "dense" || s == "fourier" || s == "statespace" => {
                    Engine::parse(obj.get("engine"), "engine")?
                }
                _ => return Err(Error::field(
                    "engine",
                    "\"dense\", \"fourier\" or \"statespace\" (the engine that fitted the model)",
                )),
            },
            (Some("cascal.structured-gp"), Some(1)) => Engine::Fourier,
            (Some("cascal.gp"), _) => return Err(Error::field("version", "1 or 2")),
            (Some("cascal.structured-gp"), _) => return Err(Error::field("version", "1")),
            _ => return Err(Error::field("format", "\"cascal.gp\"")),
        };
        let get = |k: &str| obj.get(k).ok_or_else(|| Error::field(k, "present in the model file"));
        let kernel = parse_kernel(get("kernel")?).map_err(|e| e.within("kernel"))?;
        let mean = Mean::from_spec(get("mean")?)?;
        let noise = Noise::from_spec(get("noise")?)?;
        let x = crate::spec::points_from_json(get("x")?, "x")?;
        let y = crate::spec::f64_list(get("y")?, "y")?;
        let jitter: JitterPolicy = match obj.get("jitter") {
            Some(j) => serde_json::from_value(j.clone()).map_err(|e| {
                Error::field("jitter", format!("{{initialRelative, growth, maxRelative}} ({e})"))
            })?,
            None if engine == Engine::Fourier => JitterPolicy::default(),
            None => return Err(Error::field("jitter", "present in the model file")),
        };
        let fourier = if format == Some("cascal.structured-gp") {
            let mut f = serde_json::Map::new();
            for k in ["tolerance", "maxFeatures"] {
                f.insert(k.into(), get(k)?.clone());
            }
            FourierOptions::parse(Some(&Value::Object(f)), "")?
        } else {
            FourierOptions::parse(obj.get("fourier"), "fourier")?
        };
        let mut model = GpModel::fit(
            x,
            y,
            kernel,
            mean,
            noise,
            &FitOptions { optimize: None, jitter, engine, fourier },
        )?;
        // The saved report says how the model was fitted (engine choice, optimiser starts,
        // warnings); conditioning again reproduces its jitter and LML.
        let saved = obj.get("fit").filter(|f| !f.is_null()).and_then(|f| {
            serde_json::from_value::<FitReport>(f.clone())
                .map_err(|e| {
                    crate::platform::warn(&format!(
                        "the model file's fit report is unreadable ({e}); the reloaded model \
                         reports the reload only (no optimiser summary or fit warnings)"
                    ))
                })
                .ok()
        });
        if let Some(saved) = saved {
            if !saved.engine.name.is_empty() {
                model.report.engine = saved.engine;
            }
            model.report.optimizer = saved.optimizer;
            model.report.warnings = saved.warnings;
            model.report.optimum = saved.optimum;
        }
        if version == Some(1) {
            // Read as before, but the caller should know the file is of an older format.
            crate::platform::warn(&format!(
                "read a {} version 1 model file and upgraded it; saving the model writes \
                 cascal.gp version 2",
                format.unwrap_or_default()
            ));
        }
        Ok(model)
    }
}

/// k-fold cross-validation on the state-space engine: each fold's complement is filtered and
/// smoothed again at the fitted hyperparameters (O(N) per fold).
fn statespace_cross_validate(
    m: &StateSpaceGp,
    options: &FitOptions,
    folds: usize,
    seed: u64,
) -> Result<CrossValidation> {
    use rand::seq::SliceRandom;
    let x = m.train_x();
    let n = x.len();
    if folds < 2 || folds > n {
        return Err(Error::field("folds", format!("a number of folds in 2..={n} (got {folds})")));
    }
    let mut order: Vec<usize> = (0..n).collect();
    order.shuffle(&mut rand::rngs::StdRng::seed_from_u64(seed));
    let opts = FitOptions { optimize: None, engine: Engine::StateSpace, ..options.clone() };
    let (mut sq_total, mut fold_rms) = (0.0, Vec::with_capacity(folds));
    for f in 0..folds {
        let (held, kept): (Vec<usize>, Vec<usize>) = (0..n).partition(|i| i % folds == f);
        let held: Vec<usize> = held.into_iter().map(|i| order[i]).collect();
        let kept: Vec<usize> = kept.into_iter().map(|i| order[i]).collect();
        let y: Vec<f64> = kept.iter().map(|&i| m.train_y()[i]).collect();
        let without = StateSpaceGp::fit_observed(
            x.rows(&kept),
            y,
            m.kernel().clone_box(),
            m.mean(),
            m.noise().subset(&kept),
            &opts,
            &|| {},
        )
        .map_err(|e| e.within(&format!("fold {f}")))?;
        let pred = without.predict(&x.rows(&held))?.0;
        let sq: f64 = held.iter().zip(&pred).map(|(&i, p)| (m.train_y()[i] - p).powi(2)).sum();
        sq_total += sq;
        fold_rms.push((sq / held.len() as f64).sqrt());
    }
    Ok(CrossValidation { folds, seed, rms: (sq_total / n as f64).sqrt(), fold_rms })
}

fn dense_cross_validate(m: &DenseGp, folds: usize, seed: u64) -> Result<CrossValidation> {
    use rand::seq::SliceRandom;
    let x = m.train_x();
    let n = x.len();
    if folds < 2 || folds > n {
        return Err(Error::field("folds", format!("a number of folds in 2..={n} (got {folds})")));
    }
    let mut order: Vec<usize> = (0..n).collect();
    order.shuffle(&mut rand::rngs::StdRng::seed_from_u64(seed));
    let opts = FitOptions {
        optimize: None,
        jitter: m.jitter_policy(),
        engine: Engine::Dense,
        ..FitOptions::default()
    };
    let (mut sq_total, mut fold_rms) = (0.0, Vec::with_capacity(folds));
    for f in 0..folds {
        let (held, kept): (Vec<_>, Vec<_>) =
            order.iter().copied().enumerate().partition(|(i, _)| i % folds == f);
        let held: Vec<usize> = held.into_iter().map(|(_, r)| r).collect();
        let kept: Vec<usize> = kept.into_iter().map(|(_, r)| r).collect();
        let y: Vec<f64> = kept.iter().map(|&i| m.train_y()[i]).collect();
        let without = DenseGp::fit(
            x.rows(&kept),
            y,
            m.kernel().clone_box(),
            m.mean(),
            m.noise().subset(&kept),
            &opts,
        )
        .map_err(|e| e.within(&format!("fold {f}")))?;
        let pred = without.predict_mean(&x.rows(&held))?;
        let sq: f64 = held.iter().zip(&pred).map(|(&i, p)| (m.train_y()[i] - p).powi(2)).sum();
        sq_total += sq;
        fold_rms.push((sq / held.len() as f64).sqrt());
    }
    Ok(CrossValidation { folds, seed, rms: (sq_total / n as f64).sqrt(), fold_rms })
}
