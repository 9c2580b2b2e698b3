//! Bound-constrained maximisation of a smooth objective (the log marginal likelihood) with
//! seeded multi-start L-BFGS.
//!
//! argmin's L-BFGS is unconstrained, so each log-space hyperparameter θ_i ∈ [lo_i, hi_i] is
//! reparametrised as θ_i = lo_i + (hi_i − lo_i)·σ(u_i) with σ the logistic function: every
//! iterate is inside the bounds, and the chain rule gives the gradient in u. Starts are the
//! initial theta and `restarts` log-uniform draws inside the bounds (scikit-learn's
//! `n_restarts_optimizer`). Evaluations that fail (non-finite, or a covariance that stays
//! indefinite after jitter) are counted and end that start at the best point it reached;
//! the other starts continue.

use crate::error::{Error, Result};
use argmin::core::{CostFunction, Executor, Gradient, State};
use argmin::solver::linesearch::MoreThuenteLineSearch;
use argmin::solver::quasinewton::LBFGS;
use rand::{Rng, SeedableRng};
use std::cell::RefCell;

#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
#[serde(rename_all = "camelCase")]
pub struct OptimizeOptions {
    /// Extra starts after the initial point.
    pub restarts: usize,
    /// L-BFGS iterations per start.
    pub max_iter: u64,
    pub seed: u64,
}

impl Default for OptimizeOptions {
    fn default() -> Self {
        OptimizeOptions { restarts: 2, max_iter: 200, seed: 0 }
    }
}

/// What one start did.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
#[serde(rename_all = "camelCase")]
pub struct StartReport {
    pub start: Vec<f64>,
    pub theta: Vec<f64>,
    pub value: f64,
    pub iterations: u64,
    pub evaluations: usize,
    pub failed_evaluations: usize,
    pub termination: String,
}

#[derive(Clone, Debug, PartialEq, serde::Serialize)]
#[serde(rename_all = "camelCase")]
pub struct OptimizeReport {
    pub theta: Vec<f64>,
    pub value: f64,
    pub starts: Vec<StartReport>,
}

/// Objective: value and gradient at theta, to be maximised.
pub type Objective<'a> = dyn Fn(&[f64]) -> Result<(f64, Vec<f64>)> + 'a;

struct Reparam<'a> {
    f: &'a Objective<'a>,
    bounds: &'a [(f64, f64)],
    track: &'a Tracker,
    /// The solver sees −f/scale: L-BFGS's first step is the raw negative gradient, and a
    /// log-likelihood gradient of a few hundred would throw it to the saturated ends of the
    /// logistic map and cost a dozen line-search evaluations to come back. Dividing by the
    /// start's gradient norm makes that first step unit length in u; later steps are
    /// scale-free (L-BFGS rescales by sᵀy/yᵀy), and the tolerances are scaled to match.
    scale: f64,
}

/// What a start has seen, kept outside the problem that argmin's executor consumes.
#[derive(Default)]
struct Tracker {
    /// Recent evaluations, newest last: cost and gradient at the same u cost one evaluation,
    /// and so does the solver's return to a line-search trial point that was not the last one.
    cache: RefCell<Vec<(Vec<f64>, f64, Vec<f64>)>>,
    best: RefCell<Option<(Vec<f64>, f64)>>,
    evaluations: RefCell<usize>,
    failures: RefCell<usize>,
}

/// How many recent evaluations a start remembers.
const EVALUATION_CACHE: usize = 8;

fn logistic(u: f64) -> f64 {
    1.0 / (1.0 + (-u).exp())
}

impl Reparam<'_> {
    fn theta(&self, u: &[f64]) -> Vec<f64> {
        u.iter().zip(self.bounds).map(|(u, (lo, hi))| lo + (hi - lo) * logistic(*u)).collect()
    }

    fn u_of(&self, theta: &[f64]) -> Vec<f64> {
        theta
            .iter()
            .zip(self.bounds)
            .map(|(t, (lo, hi))| {
                if hi <= lo {
                    return 0.0;
                }
                let s = ((t - lo) / (hi - lo)).clamp(1e-9, 1.0 - 1e-9);
                (s / (1.0 - s)).ln()
            })
            .collect()
    }

    /// −f and −∇_u f at u.
    fn eval(&self, u: &[f64]) -> std::result::Result<(f64, Vec<f64>), argmin::core::Error> {
        if let Some((_, c, g)) = self.track.cache.borrow().iter().rev().find(|(cu, _, _)| cu.as_slice() == u) {
            return Ok((*c, g.clone()));
        }
        *self.track.evaluations.borrow_mut() += 1;
        let theta = self.theta(u);
        let result = (self.f)(&theta).and_then(|(v, g)| {
            if v.is_finite() && g.iter().all(|x| x.is_finite()) {
                Ok((v, g))
            } else {
                Err(Error::Numerical { what: "non-finite objective or gradient".into() })
            }
        });
        match result {
            Ok((v, g)) => {
                let gu: Vec<f64> = g
                    .iter()
                    .zip(u)
                    .zip(self.bounds)
                    .map(|((g, u), (lo, hi))| {
                        let s = logistic(*u);
                        -g * (hi - lo) * s * (1.0 - s) / self.scale
                    })
                    .collect();
                let mut best = self.track.best.borrow_mut();
                if best.as_ref().is_none_or(|(_, b)| v > *b) {
                    *best = Some((theta, v));
                }
                let mut cache = self.track.cache.borrow_mut();
                if cache.len() == EVALUATION_CACHE {
                    cache.remove(0);
                }
                cache.push((u.to_vec(), -v / self.scale, gu.clone()));
                Ok((-v / self.scale, gu))
            }
            Err(e) => {
                *self.track.failures.borrow_mut() += 1;
                Err(argmin::core::Error::msg(e.to_string()))
            }
        }
    }
}

impl CostFunction for Reparam<'_> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, u: &Vec<f64>) -> std::result::Result<f64, argmin::core::Error> {
        self.eval(u).map(|(c, _)| c)
    }
}

impl Gradient for Reparam<'_> {
    type Param = Vec<f64>;
    type Gradient = Vec<f64>;
    fn gradient(&self, u: &Vec<f64>) -> std::result::Result<Vec<f64>, argmin::core::Error> {
        self.eval(u).map(|(_, g)| g)
    }
}

/// Maximise `f` over the box `bounds` from `theta0` and `options.restarts` seeded random starts.
pub fn maximize(f: &Objective<'_>, theta0: &[f64], bounds: &[(f64, f64)], options: &OptimizeOptions) -> Result<OptimizeReport> {
    let mut rng = rand::rngs::StdRng::seed_from_u64(options.seed);
    let mut starts = vec![theta0.to_vec()];
    for _ in 0..options.restarts {
        starts.push(bounds.iter().map(|(lo, hi)| lo + (hi - lo) * rng.random::<f64>()).collect());
    }
    let mut reports = Vec::with_capacity(starts.len());
    for start in starts {
        reports.push(run_start(f, &start, bounds, options.max_iter));
    }
    let best = reports
        .iter()
        .filter(|r| r.value.is_finite())
        .max_by(|a, b| a.value.total_cmp(&b.value))
        .ok_or_else(|| Error::Numerical { what: format!("every optimiser start failed; first: {}", reports[0].termination) })?;
    Ok(OptimizeReport { theta: best.theta.clone(), value: best.value, starts: reports })
}

fn run_start(f: &Objective<'_>, start: &[f64], bounds: &[(f64, f64)], max_iter: u64) -> StartReport {
    let track = Tracker::default();
    let mut problem = Reparam { f, bounds, track: &track, scale: 1.0 };
    let u0 = problem.u_of(start);
    let mut report = StartReport {
        start: start.to_vec(),
        theta: start.to_vec(),
        value: f64::NEG_INFINITY,
        iterations: 0,
        evaluations: 0,
        failed_evaluations: 0,
        termination: String::new(),
    };
    let first = problem.eval(&u0);
    let termination = match first {
        Err(e) => format!("start point failed: {e}"),
        Ok((c0, g0)) => {
            problem.scale = g0.iter().map(|g| g * g).sum::<f64>().sqrt().max(1.0);
            // Cached values were unscaled.
            track.cache.borrow_mut().clear();
            // Stop on a relative change of the objective of ~2e-9 (scikit-learn's factr = 1e7)
            // or a tiny gradient in u, both in the unscaled objective.
            let tol_cost = 2.2e-9 * c0.abs().max(1.0) / problem.scale;
            let tol_grad = 1e-8 / problem.scale;
            let solver = LBFGS::new(MoreThuenteLineSearch::new(), 10).with_tolerance_grad(tol_grad).and_then(|s| s.with_tolerance_cost(tol_cost));
            match solver {
                Err(e) => format!("solver setup failed: {e}"),
                Ok(solver) => {
                    let run = Executor::new(problem, solver).configure(|s| s.param(u0.clone()).max_iters(max_iter)).timer(false).run();
                    match run {
                        Ok(res) => {
                            report.iterations = res.state().get_iter();
                            format!("{}", res.state().get_termination_status())
                        }
                        Err(e) => format!("stopped early: {e}"),
                    }
                }
            }
        }
    };
    if let Some((theta, v)) = track.best.borrow().clone() {
        report.theta = theta;
        report.value = v;
    }
    report.evaluations = *track.evaluations.borrow();
    report.failed_evaluations = *track.failures.borrow();
    report.termination = termination;
    report
}
