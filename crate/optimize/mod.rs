//! Bound-constrained maximisation of a smooth objective (the log marginal likelihood, thesis
//! eq. 2.37; hyperparameter optimisation of §2.4.5) with seeded multi-start L-BFGS.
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

/// Options of the multi-start L-BFGS maximisation of the log marginal likelihood (thesis §2.4.5).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
#[serde(rename_all = "camelCase")]
pub struct OptimizeOptions {
    /// Extra starts after the initial point.
    pub restarts: usize,
    /// L-BFGS iterations per start.
    pub max_iter: u64,
    /// Seed of the random restarts (drawn uniformly in the log-space bounds).
    pub seed: u64,
}

impl Default for OptimizeOptions {
    fn default() -> Self {
        OptimizeOptions { restarts: 2, max_iter: 200, seed: 0 }
    }
}

/// Reads a log marginal likelihood saved by serde_json, which writes −∞ (a start whose every
/// evaluation failed) as `null`: `null` reads back as −∞, so a saved report round-trips.
pub(crate) fn lml_or_null<'de, D: serde::Deserializer<'de>>(
    d: D,
) -> std::result::Result<f64, D::Error> {
    use serde::Deserialize;
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NEG_INFINITY))
}

/// What one start did.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct StartReport {
    /// The starting point θ₀ (log space).
    pub start: Vec<f64>,
    /// Where the start ended (log space).
    pub theta: Vec<f64>,
    /// The log marginal likelihood there (−∞ when every evaluation failed).
    #[serde(deserialize_with = "lml_or_null")]
    pub value: f64,
    /// L-BFGS iterations made.
    pub iterations: u64,
    /// Likelihood evaluations made.
    pub evaluations: usize,
    /// Evaluations that failed (non-finite, or the factorisation failed).
    pub failed_evaluations: usize,
    /// Why the start stopped (argmin's termination status).
    pub termination: String,
}

/// The outcome of an optimisation: the best θ over all starts, and each start.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct OptimizeReport {
    /// The best θ (log space).
    pub theta: Vec<f64>,
    /// The log marginal likelihood at `theta`.
    #[serde(deserialize_with = "lml_or_null")]
    pub value: f64,
    /// Every start, initial point first.
    pub starts: Vec<StartReport>,
}

/// Objective: value and gradient at theta, to be maximised.
pub type Objective<'a> = dyn Fn(&[f64]) -> Result<(f64, Vec<f64>)> + 'a;

struct Reparam<'a> {
    f: &'a Objective<'a>,
    bounds: &'a [(f64, f64)],
    /// Coordinates the solver moves; the others stay at their value in `base` (held at a
    /// bound by the active set, see [`run_start`]).
    free: Vec<usize>,
    base: Vec<f64>,
    /// The round's start in u: it maps back to `base` exactly (not through logit and
    /// logistic, whose rounding would miss the cached evaluation of the same point).
    u_start: Vec<f64>,
    track: &'a Tracker,
    /// The solver sees −f/scale: L-BFGS's first step is the raw negative gradient, and a
    /// log-likelihood gradient of a few hundred would throw it to the saturated ends of the
    /// logistic map and cost a dozen line-search evaluations to come back. Dividing by the
    /// start's gradient norm makes that first step unit length in u; later steps are
    /// scale-free (L-BFGS rescales by sᵀy/yᵀy), and the tolerances are scaled to match.
    scale: f64,
}

/// One evaluation: the point θ, the cost f(θ) and its gradient ∇f(θ).
type Evaluation = (Vec<f64>, f64, Vec<f64>);

/// What a start has seen, kept outside the problem that argmin's executor consumes.
#[derive(Default)]
struct Tracker {
    /// Recent evaluations (theta, f, ∇f), newest last: cost and gradient at the same point
    /// cost one evaluation, and so does the solver's return to a line-search trial point
    /// that was not the last one.
    cache: RefCell<Vec<Evaluation>>,
    best: RefCell<Option<(Vec<f64>, f64)>>,
    evaluations: RefCell<usize>,
    failures: RefCell<usize>,
    /// Free coordinates found pressing against a bound at a new best point (see `SATURATED`).
    saturated: RefCell<Vec<usize>>,
}

/// How many recent evaluations a start remembers.
const EVALUATION_CACHE: usize = 8;
/// A free coordinate within this fraction of its range from a bound, whose gradient pushes
/// further out, at a new best point: the logistic map would only crawl towards the bound
/// (each step gains less as σ' → 0), so the round stops and the coordinate is held at the
/// bound (an active-set step, as L-BFGS-B does by projection).
const SATURATED: f64 = 1e-2;
/// A coordinate released from a bound restarts this fraction of its range inside.
const RELEASE: f64 = 1e-2;
/// Message of the error that ends a round at a saturated point.
const SATURATION_STOP: &str = "a coordinate reached its bound";

fn logistic(u: f64) -> f64 {
    1.0 / (1.0 + (-u).exp())
}

/// Where θ_i sits in its range, in [0, 1].
fn fraction(t: f64, (lo, hi): (f64, f64)) -> f64 {
    if hi <= lo {
        0.5
    } else {
        ((t - lo) / (hi - lo)).clamp(0.0, 1.0)
    }
}

/// Whether moving θ_i out through the bound it sits at would increase f.
fn pushes_out(frac: f64, g: f64) -> bool {
    (frac <= 0.5 && g < 0.0) || (frac > 0.5 && g > 0.0)
}

impl Reparam<'_> {
    fn theta(&self, u: &[f64]) -> Vec<f64> {
        let mut t = self.base.clone();
        if u == self.u_start.as_slice() {
            return t;
        }
        for (&i, u) in self.free.iter().zip(u) {
            let (lo, hi) = self.bounds[i];
            t[i] = lo + (hi - lo) * logistic(*u);
        }
        t
    }

    fn u_of(&self, theta: &[f64]) -> Vec<f64> {
        self.free
            .iter()
            .map(|&i| {
                let (lo, hi) = self.bounds[i];
                if hi <= lo {
                    return 0.0;
                }
                let s = ((theta[i] - lo) / (hi - lo)).clamp(1e-9, 1.0 - 1e-9);
                (s / (1.0 - s)).ln()
            })
            .collect()
    }

    /// f and ∇_θ f at theta, from the cache or one evaluation.
    fn raw(&self, theta: &[f64]) -> Result<(f64, Vec<f64>)> {
        if let Some((_, v, g)) =
            self.track.cache.borrow().iter().rev().find(|(t, _, _)| t.as_slice() == theta)
        {
            return Ok((*v, g.clone()));
        }
        *self.track.evaluations.borrow_mut() += 1;
        let result = (self.f)(theta).and_then(|(v, g)| {
            if v.is_finite() && g.iter().all(|x| x.is_finite()) {
                Ok((v, g))
            } else {
                Err(Error::Numerical { what: "non-finite objective or gradient".into() })
            }
        });
        match &result {
            Ok((v, g)) => {
                let mut cache = self.track.cache.borrow_mut();
                if cache.len() == EVALUATION_CACHE {
                    cache.remove(0);
                }
                cache.push((theta.to_vec(), *v, g.clone()));
            }
            Err(_) => *self.track.failures.borrow_mut() += 1,
        }
        result
    }

    /// −f/scale and its gradient in u at u.
    fn eval(&self, u: &[f64]) -> std::result::Result<(f64, Vec<f64>), argmin::core::Error> {
        let theta = self.theta(u);
        let (v, g) = self.raw(&theta).map_err(|e| argmin::core::Error::msg(e.to_string()))?;
        let gu: Vec<f64> = self
            .free
            .iter()
            .zip(u)
            .map(|(&i, u)| {
                let (lo, hi) = self.bounds[i];
                let s = logistic(*u);
                -g[i] * (hi - lo) * s * (1.0 - s) / self.scale
            })
            .collect();
        let improved = {
            let mut best = self.track.best.borrow_mut();
            let better = best.as_ref().is_none_or(|(_, b)| v > *b);
            if better {
                *best = Some((theta.clone(), v));
            }
            better
        };
        if improved {
            let saturated: Vec<usize> = self
                .free
                .iter()
                .copied()
                .filter(|&i| {
                    let frac = fraction(theta[i], self.bounds[i]);
                    frac.min(1.0 - frac) < SATURATED && pushes_out(frac, g[i])
                })
                .collect();
            if !saturated.is_empty() {
                *self.track.saturated.borrow_mut() = saturated;
                return Err(argmin::core::Error::msg(SATURATION_STOP));
            }
        }
        Ok((-v / self.scale, gu))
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
pub fn maximize(
    f: &Objective<'_>,
    theta0: &[f64],
    bounds: &[(f64, f64)],
    options: &OptimizeOptions,
) -> Result<OptimizeReport> {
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
        .ok_or_else(|| Error::Numerical {
            what: format!("every optimiser start failed; first: {}", reports[0].termination),
        })?;
    Ok(OptimizeReport { theta: best.theta.clone(), value: best.value, starts: reports })
}

/// One start: L-BFGS rounds over an active set. Coordinates at a bound whose gradient pushes
/// out are held there (so are coordinates a round drove to a bound); the others move. After
/// each round the bound coordinates are checked (KKT): one whose gradient now points inside
/// is released. It ends when a round changes nothing, i.e. at a point where free coordinates
/// are stationary and held ones press against their bounds — L-BFGS-B's optimality test.
fn run_start(
    f: &Objective<'_>,
    start: &[f64],
    bounds: &[(f64, f64)],
    max_iter: u64,
) -> StartReport {
    let track = Tracker::default();
    let n = start.len();
    let mut report = StartReport {
        start: start.to_vec(),
        theta: start.to_vec(),
        value: f64::NEG_INFINITY,
        iterations: 0,
        evaluations: 0,
        failed_evaluations: 0,
        termination: String::new(),
    };
    let mut theta: Vec<f64> =
        start.iter().zip(bounds).map(|(t, (lo, hi))| t.clamp(*lo, *hi)).collect();
    let mut held = vec![false; n];
    let mut pinned_last_round = false;
    let mut termination = String::new();
    // A few rounds per coordinate at most (each round pins or releases at least one).
    for round in 0..(2 * n + 2) {
        let probe = Reparam {
            f,
            bounds,
            free: Vec::new(),
            base: theta.clone(),
            u_start: Vec::new(),
            track: &track,
            scale: 1.0,
        };
        let (v0, g0) = match probe.raw(&theta) {
            Ok(r) => r,
            Err(e) => {
                termination = format!("start point failed: {e}");
                break;
            }
        };
        {
            let mut best = track.best.borrow_mut();
            if best.as_ref().is_none_or(|(_, b)| v0 > *b) {
                *best = Some((theta.clone(), v0));
            }
        }
        // Active set at this point (a round that just pinned a coordinate changed it: the
        // others have not been optimised with it held yet).
        let mut changed = round == 0 || pinned_last_round;
        pinned_last_round = false;
        for i in 0..n {
            let frac = fraction(theta[i], bounds[i]);
            let at_bound = frac.min(1.0 - frac) < SATURATED;
            let (lo, hi) = bounds[i];
            if held[i] || at_bound {
                let hold = at_bound && pushes_out(frac, g0[i]);
                // Release only when a step of RELEASE inside gains more than the cost tolerance.
                let gain = g0[i].abs() * RELEASE * (hi - lo);
                if held[i] && !hold && gain > 1e-6 * v0.abs().max(1.0) {
                    theta[i] = if frac <= 0.5 {
                        lo + RELEASE * (hi - lo)
                    } else {
                        hi - RELEASE * (hi - lo)
                    };
                    held[i] = false;
                    changed = true;
                } else if !held[i] && hold {
                    theta[i] = if frac <= 0.5 { lo } else { hi };
                    held[i] = true;
                    changed = true;
                } else if !held[i] && at_bound {
                    // at a bound but pulled inside: start the logistic where it has slope
                    theta[i] = if frac <= 0.5 {
                        lo + RELEASE * (hi - lo)
                    } else {
                        hi - RELEASE * (hi - lo)
                    };
                }
            }
        }
        if !changed {
            termination = format!(
                "{termination}; optimal with {} of {n} at a bound",
                held.iter().filter(|h| **h).count()
            );
            break;
        }
        let free: Vec<usize> = (0..n).filter(|&i| !held[i]).collect();
        if free.is_empty() {
            termination = format!("all {n} coordinates at a bound");
            break;
        }
        let mut problem = Reparam {
            f,
            bounds,
            free,
            base: theta.clone(),
            u_start: Vec::new(),
            track: &track,
            scale: 1.0,
        };
        let u0 = problem.u_of(&theta);
        problem.u_start = u0.clone();
        let (c0, g0u) = match problem.eval(&u0) {
            Ok(r) => r,
            Err(e) if e.to_string() == SATURATION_STOP => {
                theta = track.best.borrow().as_ref().map(|(t, _)| t.clone()).unwrap_or(theta);
                for i in std::mem::take(&mut *track.saturated.borrow_mut()) {
                    let frac = fraction(theta[i], bounds[i]);
                    theta[i] = if frac <= 0.5 { bounds[i].0 } else { bounds[i].1 };
                    held[i] = true;
                    pinned_last_round = true;
                }
                continue;
            }
            Err(e) => {
                termination = format!("start point failed: {e}");
                break;
            }
        };
        problem.scale = g0u.iter().map(|g| g * g).sum::<f64>().sqrt().max(1.0);
        // Stop on a relative change of the objective of ~2e-9 (scikit-learn's factr = 1e7)
        // or a tiny gradient in u, both in the unscaled objective.
        let tol_cost = 2.2e-9 * c0.abs().max(1.0) / problem.scale;
        let tol_grad = 1e-8 / problem.scale;
        let solver = match LBFGS::new(MoreThuenteLineSearch::new(), 10)
            .with_tolerance_grad(tol_grad)
            .and_then(|s| s.with_tolerance_cost(tol_cost))
        {
            Ok(s) => s,
            Err(e) => {
                termination = format!("solver setup failed: {e}");
                break;
            }
        };
        let run = Executor::new(problem, solver)
            .configure(|s| s.param(u0.clone()).max_iters(max_iter))
            .timer(false)
            .run();
        let saturated = std::mem::take(&mut *track.saturated.borrow_mut());
        theta = track.best.borrow().as_ref().map(|(t, _)| t.clone()).unwrap_or(theta);
        match run {
            Ok(res) => {
                report.iterations += res.state().get_iter();
                termination = format!("{}", res.state().get_termination_status());
            }
            Err(e) if !saturated.is_empty() => termination = format!("{e}"),
            Err(e) => {
                termination = format!("stopped early: {e}");
                break;
            }
        }
        for i in saturated {
            let frac = fraction(theta[i], bounds[i]);
            theta[i] = if frac <= 0.5 { bounds[i].0 } else { bounds[i].1 };
            held[i] = true;
            pinned_last_round = true;
        }
    }
    if let Some((theta, v)) = track.best.borrow().clone() {
        report.theta = theta;
        report.value = v;
    }
    report.evaluations = *track.evaluations.borrow();
    report.failed_evaluations = *track.failures.borrow();
    report.termination = termination;
    report
}
