//! One start: L-BFGS (BFGS for a refinement with a curvature estimate) in the logistic
//! reparametrisation θ_i = lo_i + (hi_i − lo_i)·σ(u_i), with an active set of coordinates
//! held at their bounds.

use super::*;
use argmin::core::{CostFunction, Executor, Gradient, State};
use argmin::solver::linesearch::MoreThuenteLineSearch;
use argmin::solver::quasinewton::{BFGS, LBFGS};
use std::cell::RefCell;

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
    /// The best evaluation so far.
    best: RefCell<Option<Evaluation>>,
    evaluations: RefCell<usize>,
    failures: RefCell<usize>,
    /// Free coordinates found pressing against a bound at a new best point (see `SATURATED`).
    saturated: RefCell<Vec<usize>>,
    /// Evaluations allowed (0: no cap); the start ends at its best point when they run out.
    max_evaluations: usize,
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

/// Message of the error that ends a start whose evaluations ran out.
const EVALUATION_CAP: &str = "the per-start evaluation cap was reached";

/// The error a cost or gradient evaluation returns to argmin to end a round at a saturated
/// point (the coordinates are in [`Tracker::saturated`]); [`run_start`] recognises it by its
/// type, downcast from argmin's error.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct SaturationStop;

impl std::fmt::Display for SaturationStop {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("a coordinate reached its bound")
    }
}

impl std::error::Error for SaturationStop {}

pub(super) fn logistic(u: f64) -> f64 {
    1.0 / (1.0 + (-u).exp())
}

/// Where θ_i sits in its range, in [0, 1].
pub(super) fn fraction(t: f64, (lo, hi): (f64, f64)) -> f64 {
    if hi <= lo {
        0.5
    } else {
        ((t - lo) / (hi - lo)).clamp(0.0, 1.0)
    }
}

/// Whether moving θ_i out through the bound it sits at would increase f.
pub(super) fn pushes_out(frac: f64, g: f64) -> bool {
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
        if self.track.max_evaluations > 0
            && *self.track.evaluations.borrow() >= self.track.max_evaluations
        {
            return Err(Error::Numerical { what: EVALUATION_CAP.into() });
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
            let better = best.as_ref().is_none_or(|(_, b, _)| v > *b);
            if better {
                *best = Some((theta.clone(), v, g.clone()));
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
                return Err(argmin::core::Error::new(SaturationStop));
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

/// The inverse Hessian, in u, of the solver's cost −f/scale at u (θ = lo + (hi − lo) σ(u)),
/// from the θ-space Hessian `h` of f: with J = diag(dθ/du), ∇²_u cost ≈ −J h J / scale (the
/// term of ∇f times d²θ/du² is left out: it vanishes at the optimum being refined). `None`
/// unless that is positive definite (f's maximum, not a saddle).
fn cost_inverse_hessian(
    h: &[Vec<f64>],
    u: &[f64],
    bounds: &[(f64, f64)],
    scale: f64,
) -> Option<Vec<Vec<f64>>> {
    let n = u.len();
    let jac: Vec<f64> = u
        .iter()
        .zip(bounds)
        .map(|(&u, &(lo, hi))| {
            let s = logistic(u);
            (hi - lo) * s * (1.0 - s)
        })
        .collect();
    let a = nalgebra::DMatrix::from_fn(n, n, |r, c| -jac[r] * h[r][c] * jac[c] / scale);
    let inv = a.cholesky()?.inverse();
    inv.iter()
        .all(|v| v.is_finite())
        .then(|| (0..n).map(|r| inv.row(r).iter().copied().collect()).collect())
}

/// One start: L-BFGS rounds over an active set. Coordinates at a bound whose gradient pushes
/// out are held there (so are coordinates a round drove to a bound); the others move. After
/// each round the bound coordinates are checked (KKT): one whose gradient now points inside
/// is released. It ends when a round changes nothing, i.e. at a point where free coordinates
/// are stationary and held ones press against their bounds — L-BFGS-B's optimality test.
/// With `curvature` (a refinement), a first round with every coordinate free runs BFGS from
/// that Hessian estimate instead of L-BFGS from scratch.
pub(super) fn run_start(
    f: &Objective<'_>,
    curvature: Option<&Curvature<'_>>,
    start: &[f64],
    bounds: &[(f64, f64)],
    max_iter: u64,
    max_evaluations: usize,
) -> StartReport {
    let track = Tracker { max_evaluations, ..Tracker::default() };
    let n = start.len();
    let mut report = StartReport {
        start: start.to_vec(),
        theta: start.to_vec(),
        value: f64::NEG_INFINITY,
        iterations: 0,
        evaluations: 0,
        failed_evaluations: 0,
        termination: String::new(),
        projected_gradient: None,
    };
    let mut set = ActiveSet {
        theta: start.iter().zip(bounds).map(|(t, (lo, hi))| t.clamp(*lo, *hi)).collect(),
        held: vec![false; n],
        pinned_last_round: false,
    };
    let rounds = Rounds { f, curvature, bounds, track: &track, max_iter };
    let mut termination = String::new();
    // A few rounds per coordinate at most (each round pins or releases at least one).
    for round in 0..(2 * n + 2) {
        let step = rounds.run(round, &mut set, &mut termination, &mut report.iterations);
        if step.is_break() {
            break;
        }
    }
    if let Some((theta, v, g)) = track.best.borrow().clone() {
        report.projected_gradient = Some(projected_gradient(&theta, &g, bounds));
        report.theta = theta;
        report.value = v;
    }
    report.evaluations = *track.evaluations.borrow();
    report.failed_evaluations = *track.failures.borrow();
    if max_evaluations > 0 && report.evaluations >= max_evaluations {
        termination = format!("evaluation cap ({max_evaluations}) reached");
    }
    report.termination = termination;
    report
}

/// A start's point between rounds, and which of its coordinates are held at a bound.
struct ActiveSet {
    theta: Vec<f64>,
    held: Vec<bool>,
    /// Whether the last round pinned a coordinate: the others have not been optimised with
    /// it held yet, so the active set counts as changed.
    pinned_last_round: bool,
}

impl ActiveSet {
    /// The KKT check of the coordinates at or held at a bound, at θ with value `v0` and
    /// gradient `g0`: a held one whose gradient points inside is released when a step of
    /// [`RELEASE`] inside gains more than the cost tolerance, a free one at a bound whose
    /// gradient pushes out is held there, and a free one at a bound pulled inside restarts
    /// [`RELEASE`] inside, where the logistic has slope. Whether a coordinate was held or
    /// released.
    fn check_bounds(&mut self, bounds: &[(f64, f64)], v0: f64, g0: &[f64]) -> bool {
        let (theta, held) = (&mut self.theta, &mut self.held);
        let mut changed = false;
        for i in 0..theta.len() {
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
        changed
    }

    /// Go on from the start's best point so far (if any), with the `saturated` coordinates
    /// held at the bound each is nearest.
    fn hold_at_best(&mut self, track: &Tracker, saturated: Vec<usize>, bounds: &[(f64, f64)]) {
        if let Some((t, _, _)) = track.best.borrow().as_ref() {
            self.theta = t.clone();
        }
        for i in saturated {
            let frac = fraction(self.theta[i], bounds[i]);
            self.theta[i] = if frac <= 0.5 { bounds[i].0 } else { bounds[i].1 };
            self.held[i] = true;
            self.pinned_last_round = true;
        }
    }
}

/// What every round of one start shares: the objective, the box, the start's evaluations
/// and the solver's iteration limit.
struct Rounds<'a> {
    f: &'a Objective<'a>,
    curvature: Option<&'a Curvature<'a>>,
    bounds: &'a [(f64, f64)],
    track: &'a Tracker,
    max_iter: u64,
}

impl Rounds<'_> {
    /// The problem the solver sees, moving the coordinates `free` from `base`.
    fn problem(&self, free: Vec<usize>, base: Vec<f64>) -> Reparam<'_> {
        Reparam {
            f: self.f,
            bounds: self.bounds,
            free,
            base,
            u_start: Vec::new(),
            track: self.track,
            scale: 1.0,
        }
    }

    /// Round `round` of the start from `set`: the KKT check of the active set, then one solver
    /// run over the free coordinates. `Break` ends the start, with `termination` saying why;
    /// `iterations` counts the solver's iterations.
    fn run(
        &self,
        round: usize,
        set: &mut ActiveSet,
        termination: &mut String,
        iterations: &mut u64,
    ) -> ControlFlow<()> {
        let (bounds, track) = (self.bounds, self.track);
        let n = set.theta.len();
        let probe = self.problem(Vec::new(), set.theta.clone());
        let (v0, g0) = match probe.raw(&set.theta) {
            Ok(r) => r,
            Err(e) => {
                *termination = format!("start point failed: {e}");
                return ControlFlow::Break(());
            }
        };
        {
            let mut best = track.best.borrow_mut();
            if best.as_ref().is_none_or(|(_, b, _)| v0 > *b) {
                *best = Some((set.theta.clone(), v0, g0.clone()));
            }
        }
        // Active set at this point (a round that just pinned a coordinate changed it: the
        // others have not been optimised with it held yet).
        let pinned = std::mem::take(&mut set.pinned_last_round);
        let moved = set.check_bounds(bounds, v0, &g0);
        if !(round == 0 || pinned || moved) {
            *termination = format!(
                "{termination}; optimal with {} of {n} at a bound",
                set.held.iter().filter(|h| **h).count()
            );
            return ControlFlow::Break(());
        }
        let free: Vec<usize> = (0..n).filter(|&i| !set.held[i]).collect();
        if free.is_empty() {
            *termination = format!("all {n} coordinates at a bound");
            return ControlFlow::Break(());
        }
        let mut problem = self.problem(free, set.theta.clone());
        let u0 = problem.u_of(&set.theta);
        problem.u_start = u0.clone();
        let (c0, g0u) = match problem.eval(&u0) {
            Ok(r) => r,
            Err(e) if e.is::<SaturationStop>() => {
                let saturated = std::mem::take(&mut *track.saturated.borrow_mut());
                set.hold_at_best(track, saturated, bounds);
                return ControlFlow::Continue(());
            }
            Err(e) => {
                *termination = format!("start point failed: {e}");
                return ControlFlow::Break(());
            }
        };
        problem.scale = g0u.iter().map(|g| g * g).sum::<f64>().sqrt().max(1.0);
        // Stop on a relative change of the objective of ~2e-9 (scikit-learn's factr = 1e7)
        // or a tiny gradient in u, both in the unscaled objective.
        let tol_cost = 2.2e-9 * c0.abs().max(1.0) / problem.scale;
        let tol_grad = 1e-8 / problem.scale;
        // The first round of a start with a curvature estimate and every coordinate free: BFGS
        // from that curvature, in u for the scaled cost; otherwise L-BFGS from scratch.
        let inverse_hessian = match self.curvature {
            Some(c) if round == 0 && problem.free.len() == n => {
                c(&set.theta).and_then(|h| cost_inverse_hessian(&h, &u0, bounds, problem.scale))
            }
            _ => None,
        };
        let run = solve(problem, u0, inverse_hessian, (tol_grad, tol_cost), self.max_iter);
        let saturated = std::mem::take(&mut *track.saturated.borrow_mut());
        let pressed = !saturated.is_empty();
        set.hold_at_best(track, saturated, bounds);
        match run {
            Ok((made, status)) => {
                *iterations += made;
                *termination = status;
            }
            Err(e) if pressed => *termination = format!("{e}"),
            Err(e) => {
                *termination = format!("stopped early: {e}");
                return ControlFlow::Break(());
            }
        }
        ControlFlow::Continue(())
    }
}

/// One solver run on `problem` from `u0` with Moré–Thuente line searches, stopping at the
/// gradient and cost tolerances or after `max_iter` iterations: BFGS from `inverse_hessian`
/// when given, otherwise L-BFGS (memory 10) from scratch. Its iterations and termination
/// status.
fn solve(
    problem: Reparam<'_>,
    u0: Vec<f64>,
    inverse_hessian: Option<Vec<Vec<f64>>>,
    (tol_grad, tol_cost): (f64, f64),
    max_iter: u64,
) -> std::result::Result<(u64, String), argmin::core::Error> {
    match inverse_hessian {
        Some(inv) => BFGS::new(MoreThuenteLineSearch::new())
            .with_tolerance_grad(tol_grad)
            .and_then(|s| s.with_tolerance_cost(tol_cost))
            .and_then(|solver| {
                Executor::new(problem, solver)
                    .configure(|s| s.param(u0).inv_hessian(inv).max_iters(max_iter))
                    .timer(false)
                    .run()
                    .map(|r| summary(r.state()))
            }),
        None => LBFGS::new(MoreThuenteLineSearch::new(), 10)
            .with_tolerance_grad(tol_grad)
            .and_then(|s| s.with_tolerance_cost(tol_cost))
            .and_then(|solver| {
                Executor::new(problem, solver)
                    .configure(|s| s.param(u0).max_iters(max_iter))
                    .timer(false)
                    .run()
                    .map(|r| summary(r.state()))
            }),
    }
}

/// A solver's iterations and termination status.
fn summary(state: &impl State) -> (u64, String) {
    (state.get_iter(), state.get_termination_status().to_string())
}
