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

use super::engines::dense::{optimizer_warnings, DenseGp};
use super::engines::fourier::{FourierFit, FourierGp};
use super::engines::statespace::StateSpaceGp;
use super::engines::{plan_engine, EnginePlan, FittedEngine, PlannedEngine};
use super::fit::{
    Conditioned, Engine, FitOptions, FitReport, FourierOptions, Prediction, Problem, Samples,
};
use super::mean::Mean;
use super::noise::{Noise, NoiseForm};
use super::validation::{gapless_variance, white_variance, CrossValidation, Folds};
use crate::error::{Error, Result};
use crate::kernels::{parse_kernel, Kernel, KernelExt};
use crate::linalg::{check_dense, Cholesky, JitterPolicy};
use crate::optimize::OptimizeReport;
use crate::points::Points;
use faer::Mat;
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use serde_json::{json, Value};
use std::sync::Arc;

/// A fitted Gaussian-process model on one of the engines.
#[derive(Clone, Debug)]
pub struct GpModel {
    fitted: Arc<dyn FittedEngine>,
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
        Self::fit_planned(plan, Problem { x, y, kernel, mean, noise }, options, on_evaluation)
    }

    /// Fit `problem` on the engine of an [`EnginePlan`] made for its inputs.
    pub fn fit_planned(
        plan: EnginePlan,
        problem: Problem,
        options: &FitOptions,
        on_evaluation: &dyn Fn(),
    ) -> Result<Self> {
        let EnginePlan { choice, engine, .. } = plan;
        let fitted: Arc<dyn FittedEngine> = match engine {
            PlannedEngine::StateSpace => {
                Arc::new(StateSpaceGp::fit_observed(problem, options, on_evaluation)?)
            }
            PlannedEngine::Dense => {
                Arc::new(DenseGp::fit_observed(problem, options, on_evaluation)?)
            }
            PlannedEngine::Fourier(basis) => {
                Arc::new(FourierFit::fit(basis, problem, options, on_evaluation)?)
            }
        };
        let mut report = fitted.report().clone();
        report.engine = choice;
        Ok(GpModel { fitted, report, options: options.clone() })
    }

    /// The engine that fitted the model (dense, Fourier or state-space; never auto).
    pub fn engine(&self) -> Engine {
        self.fitted.engine()
    }
    /// The state-space model, if the state-space engine fitted it.
    pub fn as_statespace(&self) -> Option<&StateSpaceGp> {
        self.fitted.as_any().downcast_ref()
    }
    /// The dense model, if the dense engine fitted it.
    pub fn as_dense(&self) -> Option<&DenseGp> {
        self.fitted.as_any().downcast_ref()
    }
    /// The Fourier model, if the Fourier engine fitted it.
    pub fn as_fourier(&self) -> Option<&FourierGp> {
        self.fitted.as_any().downcast_ref()
    }
    /// The options the model was fitted with.
    pub fn options(&self) -> &FitOptions {
        &self.options
    }
    /// The data, prior and likelihood the model is conditioned on, at the fitted values.
    pub fn conditioned(&self) -> Conditioned<'_> {
        self.fitted.conditioned()
    }
    /// The kernel with fitted hyperparameters.
    pub fn kernel(&self) -> &dyn Kernel {
        self.conditioned().kernel
    }
    /// The prior mean function m(x).
    pub fn mean(&self) -> Mean {
        self.conditioned().mean
    }
    /// The likelihood with fitted values (σ² and any fixed part).
    pub fn noise(&self) -> &Noise {
        self.conditioned().noise
    }
    /// The training inputs X.
    pub fn train_x(&self) -> &Points {
        self.conditioned().x
    }
    /// The training targets y.
    pub fn train_y(&self) -> &[f64] {
        self.conditioned().y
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
        let engine = self.engine();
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
        self.fitted.log_marginal_likelihood_at(theta)
    }

    /// Predictive mean and latent variance (and covariance when `with_cov`) at `xq`, eq. (2.26).
    /// Latent variances carry the band ([`GpModel::with_band`]): s² v + floor.
    pub fn predict(&self, xq: &Points, with_cov: bool) -> Result<Prediction> {
        let mut p = self.fitted.predict(xq, with_cov)?;
        let s2 = self.report.band_scale.powi(2);
        let floor = self.report.band_floor;
        if s2 != 1.0 || floor != 0.0 {
            p.variance.iter_mut().for_each(|v| *v = s2 * *v + floor);
            let m = p.variance.len();
            if let Some(cov) = p.cov.as_mut() {
                cov.iter_mut().for_each(|c| *c *= s2);
                (0..m).for_each(|i| cov[i * m + i] += floor);
            }
        }
        Ok(p)
    }

    /// The factor s on the latent predictive standard deviation of every prediction, sample
    /// and factor of this model (1: the raw posterior).
    pub fn band_scale(&self) -> f64 {
        self.report.band_scale
    }

    /// The white variance every latent predictive variance of this model carries on top of
    /// its scaled posterior variance (0: none; see [`CrossValidation::band_floor`]).
    pub fn band_floor(&self) -> f64 {
        self.report.band_floor
    }

    /// The same model with its latent predictive variance widened to s² v + `floor`, where
    /// `scale` = s ≥ 1 and `floor` ≥ 0 are finite: the calibrated band of
    /// [`Band::Calibrated`](crate::gp::Band).
    pub fn with_band(mut self, scale: f64, floor: f64) -> Result<Self> {
        if !(scale.is_finite() && scale >= 1.0) {
            return Err(Error::field("band", format!("a finite band factor ≥ 1 (got {scale})")));
        }
        if !(floor.is_finite() && floor >= 0.0) {
            return Err(Error::field("band", format!("a finite band floor ≥ 0 (got {floor})")));
        }
        self.report.band_scale = scale;
        self.report.band_floor = floor;
        Ok(self)
    }

    /// The same model with its band calibrated: the latent standard deviation widened by the
    /// band factor of its cross-validation (the report's, else a new one on the default
    /// blocked folds), which is returned with the model.
    pub fn with_calibrated_band(self) -> Result<(Self, CrossValidation)> {
        let cv = match &self.report.cross_validation {
            Some(cv) => cv.clone(),
            None => {
                let n = self.train_y().len();
                let folds = Folds::blocked(crate::gp::select::DEFAULT_FOLDS.min(n));
                self.cross_validate_folds(&folds).map_err(|e| e.within("band"))?
            }
        };
        let mut m = self.with_band(cv.band_scale, cv.band_floor)?;
        m.report.cross_validation = Some(cv.clone());
        Ok((m, cv))
    }

    /// Attach a cross-validation (and the selection that chose the model) to its report.
    pub fn with_validation(
        mut self,
        cross_validation: CrossValidation,
        selection: Option<crate::gp::select::Selection>,
    ) -> Self {
        self.report.cross_validation = Some(cross_validation);
        self.report.selection = selection;
        self
    }

    /// Predictive mean only at `xq`.
    pub fn predict_mean(&self, xq: &Points) -> Result<Vec<f64>> {
        self.fitted.predict_mean(xq)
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
        let (mean, mut factor) =
            self.fitted.predictive_mean_and_factor(xq, rel_tol, max_rank, &self.options)?;
        if self.report.band_floor > 0.0 {
            // s² F Fᵀ + floor · I is not of low rank
            return Ok((mean, None));
        }
        let s = self.report.band_scale;
        if s != 1.0 {
            factor.iter_mut().for_each(|f| *f *= s);
        }
        Ok((mean, factor))
    }

    /// k-fold cross-validation at the fitted hyperparameters with rows dealt into `folds`
    /// folds by a seeded shuffle ([`Folds::Shuffled`]); see [`GpModel::cross_validate_folds`].
    pub fn cross_validate(&self, folds: usize, seed: u64) -> Result<CrossValidation> {
        self.cross_validate_folds(&Folds::Shuffled { folds, seed })
    }

    /// k-fold cross-validation at the fitted hyperparameters: each fold is predicted by the
    /// posterior conditioned on the other folds (Fourier: Gram downdates; dense and
    /// state-space: the other rows conditioned again) and scored against its targets: RMS,
    /// the coverage of the 90 % and 99 % predictive bands (latent + noise variance) and the
    /// band factor that would make them hold. Hyperparameters are not re-optimised per fold.
    pub fn cross_validate_folds(&self, folds: &Folds) -> Result<CrossValidation> {
        let Conditioned { x, y, noise, mean, .. } = self.conditioned();
        let assigned = folds.assign_within_range(x)?;
        let held = self.fitted.held_out(&assigned, &self.options)?;
        let variances = noise.variances(y.len());
        let residual: Vec<f64> = (0..y.len()).map(|i| y[i] - mean.eval(x.row(i))).collect();
        // blocked folds of single rows along one input: the same with pairs held out, whose
        // wider gaps tell the part of the held-out error that a narrower gap would not shrink
        let paired = match *folds {
            Folds::Blocked { folds: k, block: 1 } if x.dims() == 1 => {
                let pairs = Folds::Blocked { folds: k, block: 2 }.assign_within_range(x);
                match pairs {
                    Ok(p) if 2 * k + 2 < y.len() => Some(self.held_out_rms(&p)?),
                    _ => None,
                }
            }
            _ => None,
        };
        let carried = variances.iter().sum::<f64>() / variances.len().max(1) as f64;
        let white = white_variance(x, &residual);
        let gapless = paired.map_or(0.0, |p| gapless_variance(held.rms(y, &assigned), p));
        let floor = (white.max(gapless) - carried).max(0.0);
        let mut cv = CrossValidation::score(folds, &assigned, y, &variances, &held, floor);
        cv.paired_rms = paired;
        Ok(cv)
    }

    /// RMS of the held-out targets of the rows in `assigned` (held-out rows per fold), each
    /// fold predicted by the model conditioned on the other rows at the fitted
    /// hyperparameters (the mean of [`GpModel::cross_validate_folds`] on other folds).
    pub fn held_out_rms(&self, assigned: &[Vec<usize>]) -> Result<f64> {
        let held = self.fitted.held_out(assigned, &self.options)?;
        Ok(held.rms(self.conditioned().y, assigned))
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
            "engine": self.engine().name(),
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
        let x = crate::request::points_from_json(get("x")?, "x")?;
        let y = crate::request::f64_list(get("y")?, "y")?;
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
            if saved.engine.name != Engine::Auto {
                model.report.engine = saved.engine;
            }
            model.report.optimizer = saved.optimizer;
            model.report.warnings = saved.warnings;
            model.report.optimum = saved.optimum;
            if saved.band_scale.is_finite() && saved.band_scale >= 1.0 {
                model.report.band_scale = saved.band_scale;
            }
            if saved.band_floor.is_finite() && saved.band_floor >= 0.0 {
                model.report.band_floor = saved.band_floor;
            }
            model.report.cross_validation = saved.cross_validation;
            model.report.selection = saved.selection;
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
