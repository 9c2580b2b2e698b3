//! The engines that compute one GP's evidence and posterior, each exact for the kernels and
//! likelihoods it accepts: [`dense`] (Cholesky of the N × N covariance, any kernel), [`fourier`]
//! (Bayesian linear regression in a fixed Fourier feature space, periodic products) and
//! [`statespace`] (Kalman filtering of the kernel's SDE, one input dimension, O(N)).

pub mod dense;
pub mod fourier;
pub mod statespace;

mod choice;
pub(crate) use choice::PlannedEngine;
pub use choice::{plan_engine, takes_low_rank_exactly, CostModel, EnginePlan, COST_MODEL};

use crate::error::{Error, Result};
use crate::gp::fit::{Conditioned, Engine, FitOptions, FitReport, Prediction};
use crate::gp::validation::HeldOut;
use crate::points::Points;
use faer::Mat;

/// A GP conditioned on its data by one engine: what [`GpModel`](crate::gp::GpModel) asks of
/// whichever engine fitted it. Every engine answers in the same types; what an engine cannot
/// do exactly it says in its result (`None` factor), never by a different signature.
pub(crate) trait FittedEngine: std::fmt::Debug + Send + Sync {
    /// Which engine this is (never [`Engine::Auto`]).
    fn engine(&self) -> Engine;
    /// The data, prior and likelihood the engine is conditioned on, at the fitted values.
    fn conditioned(&self) -> Conditioned<'_>;
    /// How the engine's fit went.
    fn report(&self) -> &FitReport;
    /// log p(y | X, θ) and its gradient at another θ, on the same data (eq. 2.37).
    fn log_marginal_likelihood_at(&self, theta: &[f64]) -> Result<(f64, Vec<f64>)>;
    /// The predictive distribution at `xq` (eq. 2.26), with its covariance when `with_cov`.
    fn predict(&self, xq: &Points, with_cov: bool) -> Result<Prediction>;
    /// The predictive mean alone at `xq`.
    fn predict_mean(&self, xq: &Points) -> Result<Vec<f64>>;
    /// The predictive mean at `xq` and an exact low-rank factor F_q of the predictive
    /// covariance (cov = F_q F_qᵀ) when one exists (see
    /// [`GpModel::predictive_mean_and_factor`](crate::gp::GpModel::predictive_mean_and_factor)).
    fn predictive_mean_and_factor(
        &self,
        xq: &Points,
        rel_tol: f64,
        max_rank: usize,
        options: &FitOptions,
    ) -> Result<(Vec<f64>, Option<Mat<f64>>)>;
    /// Each fold of `assigned` (held-out rows per fold) predicted by the model conditioned on
    /// the other folds at the fitted hyperparameters.
    fn held_out(&self, assigned: &[Vec<usize>], options: &FitOptions) -> Result<HeldOut>;
    /// The engine's own model, for callers that need engine-specific parts (the Fourier
    /// basis, the dense α).
    fn as_any(&self) -> &dyn std::any::Any;
}

/// A θ at which an engine evaluates its evidence: `n` log-space values (kernel θ, then ln σ²
/// when the noise is free), all finite.
pub(crate) fn check_theta(theta: &[f64], n: usize) -> Result<()> {
    if theta.len() != n {
        return Err(Error::shape(
            "theta",
            format!("{n} log-space values"),
            theta.len().to_string(),
        ));
    }
    match theta.iter().position(|t| !t.is_finite()) {
        Some(i) => Err(Error::field(format!("theta[{i}]"), "a finite number")),
        None => Ok(()),
    }
}

/// Held-out predictions by conditioning again: each fold of `assigned` predicted by
/// `predict_without(kept, held)`, the predictive mean and latent variance at the held-out rows
/// of the model conditioned on the kept ones.
pub(crate) fn held_out_by_refit(
    n: usize,
    assigned: &[Vec<usize>],
    mut predict_without: impl FnMut(&[usize], &[usize]) -> Result<(Vec<f64>, Vec<f64>)>,
) -> Result<HeldOut> {
    let mut out = HeldOut::with_rows(n);
    let kept = crate::gp::validation::kept_rows(n, assigned);
    for (f, (held, kept)) in assigned.iter().zip(&kept).enumerate() {
        let (mean, variance) =
            predict_without(kept, held).map_err(|e| e.within(&format!("fold {f}")))?;
        out.set(held, &mean, &variance);
    }
    Ok(out)
}
