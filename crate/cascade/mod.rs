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
//! - Warm start (optional): when `warm_start` is set and a later stage's kernel has
//!   as many free hyperparameters as the stage above, its initial theta (and σ²) are the
//!   stage above's optimum, clamped into its own bounds.
//! - Engines: every stage runs on its own engine (`gp::Engine`, chosen per stage). In mode
//!   `Full` a Fourier or state-space stage takes the stage above's predictive covariance as a
//!   compressed low-rank term F Fᵀ (eq. 2.34 without forming N × N; directions below
//!   [`PROPAGATED_RANK_TOL`] of the largest are dropped): exact from a Fourier stage above
//!   (or a dense one with a periodic kernel), by pivoted Cholesky to the same tolerance from
//!   another dense stage (at most [`MAX_PROPAGATED_RANK`] columns); a dense stage takes it
//!   exactly.
//!   `Literal` (no σ²) and `Diagonal` (per-point variances) are dense-only likelihoods.
//! - Bad input: every stage needs ≥ 3 points, finite values, as many targets/references as
//!   inputs, references with as many columns as the stage above's inputs, and no duplicate
//!   input rows with different targets (references).

mod file;
mod spec;
mod stage;
mod validate;

pub use spec::{CascadeRequest, StageReadings, REQUEST_KEYS, STAGE_KEYS};
use stage::{fit_on_plan, over_budget_advice, plan_seconds, VirtualStage};
use validate::validate_stage;

use crate::error::{Error, Result};
use crate::gp::engines::fourier::{compress_factor, FourierBasis};
use crate::gp::engines::takes_low_rank_exactly;
use crate::gp::{
    plan_engine, Band, CrossValidation, Engine, FitOptions, FixedNoise, Folds, GpModel,
    LearnedNoise, Mean, Noise, NoiseForm, Problem,
};
use crate::kernels::{Kernel, KernelExt};
use crate::points::Points;
use serde_json::{json, Value};

/// Eigen-directions of a propagated covariance below this fraction of its largest eigenvalue
/// are dropped when it enters a Fourier stage as F Fᵀ (their variance is < 1e-9 of the
/// largest, far below any σ² the stage can learn); this keeps the stage's Woodbury system
/// small.
pub const PROPAGATED_RANK_TOL: f64 = 1e-9;

/// The most columns a propagated covariance without an exact low-rank form (a dense stage
/// above with a non-periodic kernel) may take as a pivoted-Cholesky factor; beyond it the
/// stage takes the covariance exactly on the dense engine.
pub const MAX_PROPAGATED_RANK: usize = 128;

/// How the previous stage's predictive covariance enters a virtual regression.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Propagation {
    /// Σ = cov(f̂_{k−1}(Ȳ_ref)) + σ² I, σ² learned (eq. 2.34 plus the sensors' noise).
    #[default]
    Full,
    /// Σ = cov(f̂_{k−1}(Ȳ_ref)) alone, eq. 2.34 as printed.
    Literal,
    /// Σ = diag(cov(f̂_{k−1}(Ȳ_ref))) + σ² I.
    Diagonal,
    /// Σ = σ² I: Alternative 1 of §2.5.1 (no propagated uncertainty).
    None,
}

impl Propagation {
    /// The mode's name in specs (`full`, `literal`, `diagonal`, `none`).
    pub fn name(self) -> &'static str {
        match self {
            Propagation::Full => "full",
            Propagation::Literal => "literal",
            Propagation::Diagonal => "diagonal",
            Propagation::None => "none",
        }
    }
    /// Parse a mode name; `field` names it in errors.
    pub fn parse(s: &str, field: &str) -> Result<Self> {
        Ok(match s {
            "full" => Propagation::Full,
            "literal" => Propagation::Literal,
            "diagonal" => Propagation::Diagonal,
            "none" => Propagation::None,
            other => {
                return Err(Error::field(
                    field,
                    format!(
                        "one of \"full\", \"literal\", \"diagonal\", \"none\" (got \"{other}\")"
                    ),
                ))
            }
        })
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
    /// The stage's sensor readings (N × D).
    pub input: Points,
    /// Its targets (stage 0) or the reference readings of the sensor above (later stages).
    pub data: StageData,
    /// The stage's kernel k_i (thesis §2.4.4).
    pub kernel: Box<dyn Kernel>,
    /// Choose the kernel at fit time among [`select`](crate::gp::select::select)'s candidates
    /// on the stage's targets (for a later stage, the stage above's predictions at its
    /// reference readings), with the stage's homoscedastic noise; `kernel` is then the
    /// chosen one's fitted kernel and the stage is fitted from it as usual.
    pub auto: bool,
    /// The stage's prior mean m_i.
    pub mean: Mean,
    /// Stage 0: the full likelihood (any noise spec). Later stages: only `learned` is used
    /// (the σ² of `Full`/`Diagonal`/`None`).
    pub noise: Noise,
    /// How to fit the stage (optimiser, jitter, engine).
    pub options: FitOptions,
}

/// A fitted stage: its GP and, for later stages, the reference readings it was fitted from.
#[derive(Clone, Debug)]
pub struct CascadeStage {
    /// The stage's fitted GP f̂_{i→n}.
    pub model: GpModel,
    /// The readings of the sensor above it was fitted from (`None` on stage 0).
    pub reference: Option<Points>,
    /// Rank of the propagated covariance term F Fᵀ in a Fourier stage's likelihood (0 when
    /// none: stage 0, dense stages, modes other than `Full`).
    pub propagated_rank: usize,
    /// Wall seconds of this stage's fit (virtual targets included).
    pub seconds: f64,
    /// The stage's blocked cross-validation, when asked for.
    pub cross_validation: Option<CrossValidation>,
    /// What `kernel: "auto"` compared and chose for this stage.
    pub selection: Option<crate::gp::select::Selection>,
}

/// A fitted cascade f̂_{1→n}.
#[derive(Clone, Debug)]
pub struct Cascade {
    propagation: Propagation,
    stages: Vec<CascadeStage>,
}

/// How to fit a cascade.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct CascadeOptions {
    /// How each later stage's likelihood takes the stage above's uncertainty.
    pub propagation: Propagation,
    /// Start each later stage's optimiser from the stage above's optimum where the shapes agree.
    pub warm_start: bool,
    /// Folds of the blocked cross-validation reported per stage (0: none).
    pub cv_folds: usize,
    /// Each stage's band: raw, or widened by its own cross-validation's band factor (the
    /// stages below then take the widened covariance in their likelihood).
    pub band: Band,
}

/// One likelihood evaluation done while fitting a cascade.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
#[serde(rename_all = "camelCase")]
pub struct ProgressEvent {
    /// Index of the stage being fitted (0 = first-stage regression).
    pub stage: usize,
    /// Number of stages.
    pub stages: usize,
    /// Evaluations of this stage so far.
    pub evaluation: usize,
    /// Evaluations the optimiser is expected to make on this stage, and at most.
    pub expected_evaluations: usize,
    /// The most evaluations the optimiser may make on this stage.
    pub max_evaluations: usize,
    /// The engine fitting this stage.
    pub engine: Engine,
    /// The cost model's estimate of this stage's fit, seconds.
    pub estimated_seconds: f64,
}

/// The honest predictive band of a cascade for the true value at new readings, and its
/// parts (all variances in squared output units).
#[derive(Clone, Debug, PartialEq)]
pub struct BandPrediction {
    /// The calibrated value f̂_{1→n}(xq) (eq. 2.35).
    pub mean: Vec<f64>,
    /// `latent + noise + upstream`.
    pub variance: Vec<f64>,
    /// The final stage's latent posterior variance (in `Full`/`Literal` the propagated
    /// upstream covariance is part of it).
    pub latent: Vec<f64>,
    /// The final stage's learned σ² (0 for a one-stage cascade: stage 0's σ² is the
    /// reference's own measurement noise, not an error of the calibrated value). A later
    /// stage's targets are readings mapped by the cascade, so σ² is what its kernel cannot
    /// represent plus the sensors' noise, and both are present at a new reading too.
    pub noise: f64,
    /// In `None` and `Diagonal`, where the latent posterior treats the virtual targets as
    /// exact (or as independently noisy): the band of the stage above, evaluated at the same
    /// readings. The stage reproduces its targets, upstream error included, so that error
    /// reaches the calibrated value (law of total variance, stage errors independent). The
    /// readings of the sensor above are unknown at deployment; the stage's own readings stand
    /// in for them (they differ by the sensors' errors, orders below the lengthscales on which
    /// the upstream variance changes). Where the stage above has inputs of another dimension,
    /// its band's mean over this stage's reference readings. 0 in `Full`/`Literal`.
    pub upstream: Vec<f64>,
    /// Row-major latent predictive covariance of the final stage, when asked for.
    pub cov: Option<Vec<f64>>,
}

/// What a fit would do, per stage, before it runs.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
#[serde(rename_all = "camelCase")]
pub struct StageEstimate {
    /// The engine the stage would run on.
    pub engine: Engine,
    /// Why that engine.
    pub reason: String,
    /// Training rows N of the stage.
    pub rows: usize,
    /// Bytes of the engine's largest arrays.
    pub bytes: u64,
    /// Whether `bytes` is within the memory budget.
    pub within_budget: bool,
    /// The cost model's estimate of the stage's fit, seconds.
    pub estimated_seconds: f64,
    /// Why the stage cannot run and what to change.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub message: Option<String>,
}

impl Cascade {
    /// Fit every stage in order (Algorithm 1, generalised to n stages).
    pub fn fit(
        stages: Vec<StageSpec>,
        propagation: Propagation,
        warm_start: bool,
    ) -> Result<Cascade> {
        Self::fit_observed(
            stages,
            &CascadeOptions { propagation, warm_start, cv_folds: 0, band: Band::Raw },
            &|_| {},
        )
    }

    fn validate(stages: &[StageSpec]) -> Result<()> {
        if stages.is_empty() {
            return Err(Error::field("stages", "at least one stage"));
        }
        let mut prev_dims = None;
        for (k, s) in stages.iter().enumerate() {
            validate_stage(k, s, prev_dims)?;
            prev_dims = Some(s.input.dims());
        }
        Ok(())
    }

    /// [`fit`](Self::fit) with options, calling `on_progress` after every likelihood
    /// evaluation.
    pub fn fit_observed(
        stages: Vec<StageSpec>,
        options: &CascadeOptions,
        on_progress: &dyn Fn(&ProgressEvent),
    ) -> Result<Cascade> {
        Self::validate(&stages)?;
        let n_stages = stages.len();
        let mut fitted: Vec<CascadeStage> = Vec::with_capacity(n_stages);
        for (k, mut s) in stages.into_iter().enumerate() {
            let started = crate::platform::now();
            let selection = if s.auto {
                Some(select_stage_kernel(&mut s, fitted.last().map(|f| &f.model), k)?)
            } else {
                None
            };
            let mut stage = match (s.data, fitted.last()) {
                (StageData::Target(t), _) => {
                    let noise_form = NoiseForm::of(&s.noise);
                    let plan = plan_engine(
                        s.kernel.as_ref(),
                        s.input.dims(),
                        s.input.len(),
                        noise_form,
                        &s.options,
                    )
                    .map_err(|e| e.within(&format!("stages[{k}]")))?;
                    let m = fit_on_plan(
                        k,
                        n_stages,
                        plan,
                        Problem {
                            x: s.input,
                            y: t,
                            kernel: s.kernel,
                            mean: s.mean,
                            noise: s.noise,
                        },
                        &s.options,
                        on_progress,
                    )?;
                    CascadeStage {
                        model: m,
                        reference: None,
                        propagated_rank: 0,
                        seconds: 0.0,
                        cross_validation: None,
                        selection: None,
                    }
                }
                (StageData::Reference(r), Some(prev)) => {
                    let virt = VirtualStage {
                        k,
                        n_stages,
                        input: s.input,
                        kernel: s.kernel,
                        mean: s.mean,
                        learned: s.noise.learned,
                        options: s.options,
                    };
                    let (m, rank) = virt.fit(
                        &prev.model,
                        &r,
                        options.propagation,
                        options.warm_start,
                        on_progress,
                    )?;
                    CascadeStage {
                        model: m,
                        reference: Some(r),
                        propagated_rank: rank,
                        seconds: 0.0,
                        cross_validation: None,
                        selection: None,
                    }
                }
                (StageData::Reference(_), None) => unreachable!("validated: stage 0 has a target"),
            };
            stage.selection = selection.clone();
            if options.cv_folds >= 2 {
                let n = stage.model.train_x().len();
                let cv = stage
                    .model
                    .cross_validate_folds(&Folds::blocked(options.cv_folds.min(n)))
                    .map_err(|e| e.within(&format!("stages[{k}].crossValidation")))?;
                let mut model = stage.model.clone().with_validation(cv.clone(), selection.clone());
                if options.band == Band::Calibrated {
                    model = model
                        .with_calibrated_band()
                        .map_err(|e| e.within(&format!("stages[{k}]")))?
                        .0;
                }
                stage.model = model;
                stage.cross_validation = Some(cv);
            }
            stage.seconds = crate::platform::now() - started;
            fitted.push(stage);
        }
        Ok(Cascade { propagation: options.propagation, stages: fitted })
    }

    /// Which engine each stage would run on, the memory it needs and the cost model's time,
    /// without fitting. A later stage's propagated rank is not known before the stage above
    /// is fitted; its upper bound (the stage above's feature count) is used.
    pub fn estimate(stages: &[StageSpec], propagation: Propagation) -> Result<Vec<StageEstimate>> {
        Self::validate(stages)?;
        let mut out: Vec<StageEstimate> = Vec::with_capacity(stages.len());
        let mut prev_features = 0usize;
        for (k, s) in stages.iter().enumerate() {
            let n = s.input.len();
            let form = if k == 0 {
                NoiseForm::of(&s.noise)
            } else {
                let sigma = s.noise.learned.is_some();
                match propagation {
                    Propagation::None if sigma => NoiseForm::Iid,
                    Propagation::Full
                        if sigma && prev_features > 0 && s.options.engine != Engine::Dense =>
                    {
                        NoiseForm::LowRank(prev_features)
                    }
                    Propagation::Full | Propagation::Literal => NoiseForm::Dense,
                    Propagation::Diagonal => NoiseForm::PerPoint,
                    Propagation::None => NoiseForm::NoSigma,
                }
            };
            let est = match plan_engine(s.kernel.as_ref(), s.input.dims(), n, form, &s.options) {
                Ok(plan) => {
                    let message = (!plan.within_budget).then(|| {
                        over_budget_advice(k, n, plan.bytes, plan.choice.name, &plan.choice.reason)
                    });
                    StageEstimate {
                        engine: plan.choice.name,
                        reason: plan.choice.reason.clone(),
                        rows: n,
                        bytes: plan.bytes,
                        within_budget: plan.within_budget,
                        estimated_seconds: plan_seconds(&plan.choice),
                        message,
                    }
                }
                Err(e) => StageEstimate {
                    engine: s.options.engine,
                    reason: String::new(),
                    rows: n,
                    bytes: 0,
                    within_budget: false,
                    estimated_seconds: 0.0,
                    message: Some(format!("stages[{k}].{e}")),
                },
            };
            // the rank bound of this stage's predictive factor: its Fourier features, or the
            // pivoted-Cholesky cap on the dense engine (the state-space engine has none)
            prev_features = FourierBasis::new(
                s.kernel.as_ref(),
                s.input.dims(),
                s.options.fourier.tolerance,
                s.options.fourier.max_features,
            )
            .ok()
            .and_then(|b| b.ok())
            .map_or(if est.engine == "dense" { MAX_PROPAGATED_RANK } else { 0 }, |b| b.n_columns());
            out.push(est);
        }
        Ok(out)
    }

    /// Fit one virtual regression (stage index 1) after an already fitted stage `prev`, without
    /// refitting it: the Monte Carlo shares one stage-0 fit between propagation modes.
    pub fn fit_stage_after(
        prev: &GpModel,
        spec: StageSpec,
        propagation: Propagation,
        warm_start: bool,
    ) -> Result<GpModel> {
        validate_stage(1, &spec, Some(prev.train_x().dims()))?;
        let StageData::Reference(r) = spec.data else {
            unreachable!("validated: a later stage has a reference")
        };
        let virt = VirtualStage {
            k: 1,
            n_stages: 2,
            input: spec.input,
            kernel: spec.kernel,
            mean: spec.mean,
            learned: spec.noise.learned,
            options: spec.options,
        };
        Ok(virt.fit(prev, &r, propagation, warm_start, &|_| {})?.0)
    }

    /// A cascade of stages fitted one by one ([`fit_stage_after`](Self::fit_stage_after)):
    /// stage 0 from `first`, then `model` fitted after it from `reference` in mode
    /// `propagation`. The Monte Carlo assembles its cascades this way to share one stage-0 fit.
    pub fn with_stage(
        first: &Cascade,
        model: GpModel,
        reference: Points,
        propagation: Propagation,
    ) -> Result<Cascade> {
        let above = first.last().train_x().dims();
        if reference.dims() != above || reference.len() != model.train_x().len() {
            return Err(Error::shape(
                "reference",
                format!("{} rows × {above} columns", model.train_x().len()),
                format!("{} × {}", reference.len(), reference.dims()),
            ));
        }
        let mut stages = first.stages.clone();
        stages.push(CascadeStage {
            model,
            reference: Some(reference),
            propagated_rank: 0,
            seconds: 0.0,
            cross_validation: None,
            selection: None,
        });
        Ok(Cascade { propagation, stages })
    }

    /// How the stages' likelihoods took the uncertainty of the stage above.
    pub fn propagation(&self) -> Propagation {
        self.propagation
    }
    /// Number of stages.
    pub fn n_stages(&self) -> usize {
        self.stages.len()
    }
    /// The fitted stages, first-stage regression first.
    pub fn stages(&self) -> &[CascadeStage] {
        &self.stages
    }
    /// Stage `k` (0 = first-stage regression), or an error naming the valid range.
    pub fn stage(&self, k: usize) -> Result<&CascadeStage> {
        self.stages.get(k).ok_or_else(|| {
            Error::field("k", format!("a stage index below {} (got {k})", self.stages.len()))
        })
    }
    /// The calibration f̂_{1→n}: the final stage.
    pub fn last(&self) -> &GpModel {
        &self.stages.last().expect("a cascade has at least one stage").model
    }
    /// Input dimension of the calibration (the final stage's readings).
    pub fn input_dims(&self) -> usize {
        self.last().train_x().dims()
    }

    /// The calibrated value f̂_{1→n}(xq) (eq. 2.35) and its honest band with the parts
    /// ([`BandPrediction`]); `with_cov` adds the final stage's latent covariance.
    pub fn predict(&self, xq: &Points, with_cov: bool) -> Result<BandPrediction> {
        self.band(self.stages.len() - 1, xq, with_cov)
    }

    fn band(&self, k: usize, xq: &Points, with_cov: bool) -> Result<BandPrediction> {
        let model = &self.stages[k].model;
        let p = model.predict(xq, with_cov)?;
        let noise = if k == 0 { 0.0 } else { model.noise().homoscedastic_variance() };
        let leaves_out_upstream =
            matches!(self.propagation, Propagation::None | Propagation::Diagonal);
        let upstream = if k > 0 && leaves_out_upstream {
            let above = self.stages[k - 1].model.train_x().dims();
            if above == xq.dims() {
                self.band(k - 1, xq, false)?.variance
            } else {
                // The stage above reads other quantities than this stage's readings: its band
                // cannot be evaluated at them, so it enters as its mean over the reference
                // readings this stage was fitted from (the average upstream uncertainty over
                // the calibrated range).
                let reference = self.stages[k]
                    .reference
                    .as_ref()
                    .expect("a later stage has its reference readings");
                let v = self.band(k - 1, reference, false)?.variance;
                vec![v.iter().sum::<f64>() / v.len() as f64; xq.len()]
            }
        } else {
            vec![0.0; xq.len()]
        };
        let variance = (0..xq.len()).map(|i| p.variance[i] + noise + upstream[i]).collect();
        Ok(BandPrediction {
            mean: p.mean,
            variance,
            latent: p.variance,
            noise,
            upstream,
            cov: p.cov,
        })
    }

    /// The calibrated value f̂_{1→n}(xq) alone (eq. 2.35), without the band.
    pub fn predict_mean(&self, xq: &Points) -> Result<Vec<f64>> {
        self.last().predict_mean(xq)
    }
}

/// Choose stage `k`'s kernel ([`StageSpec::auto`]): the candidates fitted to the stage's
/// targets — its own, or the predictive mean of the stage above (`above`) at its reference
/// readings — with the stage's homoscedastic noise, scored by blocked cross-validation. The
/// chosen fitted kernel replaces `stage.kernel` as the start of the stage's usual fit.
fn select_stage_kernel(
    stage: &mut StageSpec,
    above: Option<&GpModel>,
    k: usize,
) -> Result<crate::gp::select::Selection> {
    let at = format!("stages[{k}].kernel");
    let targets = match (&stage.data, above) {
        (StageData::Target(t), _) => t.clone(),
        (StageData::Reference(r), Some(m)) => m.predict_mean(r).map_err(|e| e.within(&at))?,
        (StageData::Reference(_), None) => {
            return Err(Error::field(at, "a stage above to predict this stage's targets"))
        }
    };
    let noise = Noise { fixed: FixedNoise::None, learned: stage.noise.learned.clone() };
    let chosen = crate::gp::select::select(
        &stage.input,
        &targets,
        stage.mean,
        &noise,
        &stage.options,
        crate::gp::select::DEFAULT_FOLDS,
    )
    .map_err(|e| e.within(&at))?;
    let (kernel, noise, options) = chosen.start(&stage.noise, &stage.options);
    (stage.kernel, stage.noise, stage.options) = (kernel, noise, options);
    Ok(chosen.selection)
}
