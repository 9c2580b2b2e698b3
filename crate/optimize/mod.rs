//! Bound-constrained maximisation of a smooth objective (the log marginal likelihood, thesis
//! eq. 2.37; hyperparameter optimisation of §2.4.5) with seeded multi-start L-BFGS.
//!
//! argmin's L-BFGS is unconstrained, so each log-space hyperparameter θ_i ∈ [lo_i, hi_i] is
//! reparametrised as θ_i = lo_i + (hi_i − lo_i)·σ(u_i) with σ the logistic function: every
//! iterate is inside the bounds, and the chain rule gives the gradient in u. Starts are the
//! initial theta and seeded draws inside the bounds from a [`StartDistribution`]: log-uniform
//! over the box (scikit-learn's `n_restarts_optimizer`) or, as the GP fits pass it, a normal
//! per coordinate around a data-informed centre. Either a fixed number of restarts, or
//! "auto": restarts until k starts agree on the best optimum (see [`group_optima`]), at most
//! a cap. Evaluations that fail (non-finite, or a covariance that stays indefinite after
//! jitter) are counted and end that start at the best point it reached; the other starts
//! continue. Distinct optima are grouped in the report ([`Optimum`]).

use crate::error::{Error, Result};
use argmin::core::{CostFunction, Executor, Gradient, State};
use argmin::solver::linesearch::MoreThuenteLineSearch;
use argmin::solver::quasinewton::{BFGS, LBFGS};
use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, StandardNormal};
use std::cell::RefCell;
use std::ops::ControlFlow;

/// Options of the multi-start L-BFGS maximisation of the log marginal likelihood (thesis §2.4.5).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OptimizeOptions {
    /// Extra starts after the initial point; with [`agree`](Self::agree) set, the most extra
    /// starts ("auto" restarts stop earlier once enough starts agree).
    pub restarts: usize,
    /// `Some(k)`: "auto" restarts, which stop once k starts have reached the best optimum
    /// (the initial point counts); `None`: exactly `restarts` extra starts.
    pub agree: Option<usize>,
    /// L-BFGS iterations per start (per active-set round).
    pub max_iter: u64,
    /// Likelihood evaluations per start at most; the start ends at its best point there.
    pub max_evaluations: usize,
    /// Seed of the random restarts: the same seed draws the same starts.
    pub seed: u64,
    /// Fits of at least twice as many rows run their starts on a subset of at most this many
    /// (one row in k, [`subset_positions`]) and refine each distinct optimum those reach by one
    /// start on all rows ([`maximize_subsampled`]); `Some(0)`: every start on all rows;
    /// `None`: the engine's default ([`DEFAULT_SUBSAMPLE`] rows on the state-space engine,
    /// [`DEFAULT_DENSE_SUBSAMPLE`] on the dense one; the Fourier engine runs every start on
    /// all rows).
    pub subsample: Option<usize>,
}

/// "auto" restarts: starts that must agree on the best optimum, by default.
pub const DEFAULT_AGREE: usize = 2;
/// "auto" restarts: the most extra starts, by default.
pub const DEFAULT_MAX_RESTARTS: usize = 10;
/// Likelihood evaluations per start at most, by default: far above the 10–40 a start
/// usually takes, it only stops a start that keeps line-searching on a bad surface.
pub const DEFAULT_MAX_EVALUATIONS: usize = 1000;
/// The state-space engine's default subset (fits of 2·10⁴ rows or more run their starts on at
/// most this many): a start on 10⁴ rows explores the likelihood of a 10⁵–10⁶-row sweep at a
/// tenth or less of its cost, and the refinement on all rows moves θ by the subset's sampling
/// error only.
pub const DEFAULT_SUBSAMPLE: usize = 10_000;
/// The dense engine's default subset: an evaluation costs O(N³), so starts on 500 rows of a
/// 1000-row fit cost an eighth of starts on all of them, and the refinement on all rows takes
/// 7–15 evaluations where a start takes 25–40 (tests/bench/README.md). Fits of fewer than
/// 1000 rows run every start on all rows.
pub const DEFAULT_DENSE_SUBSAMPLE: usize = 500;

impl Default for OptimizeOptions {
    fn default() -> Self {
        OptimizeOptions {
            restarts: 2,
            agree: None,
            max_iter: 200,
            max_evaluations: DEFAULT_MAX_EVALUATIONS,
            seed: 0,
            subsample: None,
        }
    }
}

impl OptimizeOptions {
    /// "auto" restarts: stop once `agree` starts reached the best optimum, or after
    /// `max_restarts` extra starts.
    pub fn auto(agree: usize, max_restarts: usize) -> Self {
        OptimizeOptions { restarts: max_restarts, agree: Some(agree), ..Self::default() }
    }

    /// The most rows a fit's starts run on (0: all), with `engine_default` the engine's
    /// default subset size.
    pub fn subsample_limit(&self, engine_default: usize) -> usize {
        self.subsample.unwrap_or(engine_default)
    }
}

/// The JSON form of the spec (`crate::request::optimize_options` reads it back):
/// `{restarts: n, maxIter, maxEvaluations, seed, subsample}` or
/// `{restarts: "auto", agree, maxRestarts, maxIter, maxEvaluations, seed, subsample}`.
impl serde::Serialize for OptimizeOptions {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut m = s.serialize_map(None)?;
        match self.agree {
            None => m.serialize_entry("restarts", &self.restarts)?,
            Some(k) => {
                m.serialize_entry("restarts", "auto")?;
                m.serialize_entry("agree", &k)?;
                m.serialize_entry("maxRestarts", &self.restarts)?;
            }
        }
        m.serialize_entry("maxIter", &self.max_iter)?;
        m.serialize_entry("maxEvaluations", &self.max_evaluations)?;
        m.serialize_entry("seed", &self.seed)?;
        if let Some(rows) = self.subsample {
            m.serialize_entry("subsample", &rows)?;
        }
        m.end()
    }
}

/// Where one θ coordinate's restarts are drawn: a normal in log space with this centre and
/// spread (standard deviation), truncated to the bounds.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StartPrior {
    /// Centre, log space.
    pub centre: f64,
    /// Standard deviation, log space (> 0).
    pub spread: f64,
}

/// The distribution restarts are drawn from. The optimiser knows nothing about what θ means:
/// the caller (a GP fit, `crate::gp::informed_starts`) builds it from the hyperparameters and
/// the data.
#[derive(Clone, Debug, PartialEq)]
pub enum StartDistribution {
    /// Uniform over each coordinate's log-space bounds (scikit-learn's restarts).
    LogUniform,
    /// One [`StartPrior`] per θ coordinate.
    Normal(Vec<StartPrior>),
}

/// `count` seeded starts from `dist`, every one inside `bounds`: the same seed gives the same
/// starts, and the first k of a longer draw are the k of a shorter one.
pub fn draw_starts(
    dist: &StartDistribution,
    bounds: &[(f64, f64)],
    seed: u64,
    count: usize,
) -> Vec<Vec<f64>> {
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    (0..count).map(|_| draw_one(dist, bounds, &mut rng)).collect()
}

fn draw_one(dist: &StartDistribution, bounds: &[(f64, f64)], rng: &mut impl Rng) -> Vec<f64> {
    bounds
        .iter()
        .enumerate()
        .map(|(i, &(lo, hi))| match dist {
            StartDistribution::Normal(p) if i < p.len() && hi > lo => {
                let StartPrior { centre, spread } = p[i];
                let centre =
                    if centre.is_finite() { centre.clamp(lo, hi) } else { 0.5 * (lo + hi) };
                let spread = if spread.is_finite() && spread > 0.0 { spread } else { hi - lo };
                // Truncation by rejection; a centre far outside a narrow box falls back to a
                // uniform draw rather than piling starts on the bound.
                for _ in 0..32 {
                    let z: f64 = StandardNormal.sample(rng);
                    let t = centre + spread * z;
                    if (lo..=hi).contains(&t) {
                        return t;
                    }
                }
                lo + (hi - lo) * rng.random::<f64>()
            }
            _ => lo + (hi - lo) * rng.random::<f64>(),
        })
        .collect()
}

/// Reads a log marginal likelihood saved by serde_json, which writes −∞ (a start whose every
/// evaluation failed) as `null`: `null` reads back as −∞, so a saved report round-trips.
pub(crate) fn lml_or_null<'de, D: serde::Deserializer<'de>>(
    d: D,
) -> std::result::Result<f64, D::Error> {
    use serde::Deserialize;
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NEG_INFINITY))
}

/// [`lml_or_null`] for a value that is present: `null` reads back as `Some(−∞)`.
fn some_lml_or_null<'de, D: serde::Deserializer<'de>>(
    d: D,
) -> std::result::Result<Option<f64>, D::Error> {
    lml_or_null(d).map(Some)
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
    /// max_i |∂f/∂θ_i| at `theta`, leaving out coordinates at a bound whose derivative points
    /// out of the box (the projected gradient's ∞-norm, scipy L-BFGS-B's `pgtol` test), of
    /// the objective the start maximised (a subset's, for a start on a subset). A start stops
    /// on a small change of f; this says how stationary that point is: 0 at an exact optimum,
    /// larger at a sharply curved one for the same remaining gain, and many times larger where
    /// an iteration or evaluation cap cut the start. `None`: no evaluation succeeded, or an
    /// older report.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub projected_gradient: Option<f64>,
}

/// max_i |g_i| over the coordinates of θ that can move uphill inside `bounds` (see
/// [`StartReport::projected_gradient`]).
pub fn projected_gradient(theta: &[f64], g: &[f64], bounds: &[(f64, f64)]) -> f64 {
    theta
        .iter()
        .zip(g)
        .zip(bounds)
        .map(|((&t, &g), &(lo, hi))| {
            let at_bound = t <= lo || t >= hi;
            if hi <= lo || (at_bound && pushes_out(fraction(t, (lo, hi)), g)) {
                0.0
            } else {
                g.abs()
            }
        })
        .fold(0.0, f64::max)
}

/// One distinct optimum: the starts that ended there (see [`group_optima`]).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Optimum {
    /// θ of the best start in the group (log space).
    pub theta: Vec<f64>,
    /// Its log marginal likelihood.
    pub value: f64,
    /// Indices into [`OptimizeReport::starts`] of the starts that reached it, best first.
    pub starts: Vec<usize>,
    /// The log marginal likelihood at the log-space midpoint between this optimum and the
    /// best one, evaluated for the runner-up when it is within [`MULTIMODAL_NATS`] of the
    /// best: below both optima, the two are separate modes; level with them, a flat ridge.
    /// `None` when not evaluated (absent); −∞ (saved as `null`) when the evaluation failed.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "some_lml_or_null"
    )]
    pub midpoint_value: Option<f64>,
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
    /// The distinct optima the starts reached, best first (empty in reports saved before
    /// optima were grouped).
    #[serde(default)]
    pub optima: Vec<Optimum>,
    /// Why no further start was made (the restart count, or "auto" agreement or its cap).
    #[serde(default)]
    pub stop: String,
    /// When the starts ran on a thinned subset of the rows: which, and how many of the
    /// leading `starts` did (the rest refined their optima on all rows; `optima` groups
    /// those). Absent when every start saw all rows.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub subsample: Option<SubsampleReport>,
}

/// The thinned subset a subsampled optimisation's starts ran on ([`maximize_subsampled`]).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct SubsampleReport {
    /// Rows in the subset.
    pub rows: usize,
    /// Rows of the fit.
    pub total: usize,
    /// One row in `stride` is in the subset: every `stride`-th in input order, or with
    /// [`random`](Self::random) a seeded random sample of that size.
    pub stride: usize,
    /// Whether the subset is a seeded random sample of the rows (the dense engine) rather
    /// than every `stride`-th row in input order (the state-space engine).
    #[serde(default)]
    pub random: bool,
    /// The leading [`OptimizeReport::starts`] that ran on the subset; each later one
    /// refined one of their distinct optima on all rows.
    pub starts: usize,
    /// Whether a refinement moved θ by more than [`SUBSET_MOVE`] from the subset's optimum,
    /// so that every start ran again on all rows (listed after the refinements; `optima`
    /// groups those).
    #[serde(default)]
    pub rejected: bool,
}

/// Two optima closer than this in log marginal likelihood (nats) make the fit report warn
/// that the likelihood is multi-modal (when the midpoint between them is lower than both).
pub const MULTIMODAL_NATS: f64 = 2.0;
/// Relative LML tolerance of "the same optimum" (well above L-BFGS's ~2e-9 stop).
pub const SAME_VALUE_RELATIVE: f64 = 1e-6;
/// θ resolution of "the same optimum", as a fraction of each coordinate's log-bound width.
pub const THETA_RESOLUTION: f64 = 1e-3;

/// Per-coordinate θ resolution: [`THETA_RESOLUTION`] of each log-bound width.
pub fn theta_resolution(bounds: &[(f64, f64)]) -> Vec<f64> {
    bounds.iter().map(|(lo, hi)| THETA_RESOLUTION * (hi - lo).max(0.0)).collect()
}

/// Whether two end points are the same optimum: log marginal likelihoods within
/// [`SAME_VALUE_RELATIVE`] (relative to max(|v|, 1)) and every θ coordinate within its
/// [`theta_resolution`].
pub fn same_optimum(a: (&[f64], f64), b: (&[f64], f64), resolution: &[f64]) -> bool {
    let (ta, va) = a;
    let (tb, vb) = b;
    let scale = va.abs().max(vb.abs()).max(1.0);
    (va - vb).abs() <= SAME_VALUE_RELATIVE * scale
        && ta.iter().zip(tb).zip(resolution).all(|((x, y), r)| (x - y).abs() <= *r)
}

/// The caller's test of whether two points θ_a, θ_b give the same model although θ differs
/// (the optimiser knows nothing about what θ means): a likelihood that does not identify
/// every hyperparameter has ridges of equal value — a term whose variance vanished leaves
/// its lengthscale free, two terms with one lengthscale split their variance arbitrarily —
/// and starts end anywhere along them. A GP fit passes "the same covariance of the
/// observations" (`crate::gp::same_covariance`).
pub type SameModel<'a> = dyn Fn(&[f64], &[f64]) -> bool + 'a;

/// End points further apart than this in log marginal likelihood (nats) are distinct optima
/// without asking the caller's [`SameModel`] test: it is asked about nearly equal values only.
pub const SAME_MODEL_CHECK_NATS: f64 = 1.0;

/// Group the starts' end points into distinct optima, best first. Each start joins the best
/// group it is [`same_optimum`] with, or, within [`SAME_MODEL_CHECK_NATS`] of it, whose θ
/// `same` calls the same model; failed starts (−∞) join none.
pub fn group_optima(
    starts: &[StartReport],
    bounds: &[(f64, f64)],
    same: Option<&SameModel<'_>>,
) -> Vec<Optimum> {
    let resolution = theta_resolution(bounds);
    let mut order: Vec<usize> =
        (0..starts.len()).filter(|&i| starts[i].value.is_finite()).collect();
    order.sort_by(|&a, &b| starts[b].value.total_cmp(&starts[a].value).then(a.cmp(&b)));
    let mut groups: Vec<Optimum> = Vec::new();
    for i in order {
        let s = &starts[i];
        let joins = |g: &Optimum| {
            same_optimum((&g.theta, g.value), (&s.theta, s.value), &resolution)
                || ((g.value - s.value).abs() <= SAME_MODEL_CHECK_NATS
                    && same.is_some_and(|m| m(&g.theta, &s.theta)))
        };
        match groups.iter_mut().find(|g| joins(g)) {
            Some(g) => g.starts.push(i),
            None => groups.push(Optimum {
                theta: s.theta.clone(),
                value: s.value,
                starts: vec![i],
                midpoint_value: None,
            }),
        }
    }
    groups
}

impl OptimizeReport {
    /// The best two distinct optima when they are within [`MULTIMODAL_NATS`] of each other and
    /// the log-space midpoint between them is lower than both (by more than the
    /// same-optimum tolerance): separate modes, not one flat ridge.
    pub fn competing_optima(&self) -> Option<(&Optimum, &Optimum)> {
        let (a, b) = (self.optima.first()?, self.optima.get(1)?);
        let mid = b.midpoint_value?;
        let tol = SAME_VALUE_RELATIVE * a.value.abs().max(1.0);
        (a.value - b.value <= MULTIMODAL_NATS && mid < b.value - tol).then_some((a, b))
    }
}

/// Objective: value and gradient at theta, to be maximised.
pub type Objective<'a> = dyn Fn(&[f64]) -> Result<(f64, Vec<f64>)> + 'a;

/// An estimate of the objective's Hessian ∇²f at θ (n × n, row by row), or `None`: the
/// curvature a refinement starts its quasi-Newton model from.
pub type Curvature<'a> = dyn Fn(&[f64]) -> Option<Vec<Vec<f64>>> + 'a;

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

/// Maximise `f` over the box `bounds` from `theta0` and log-uniform seeded restarts.
pub fn maximize(
    f: &Objective<'_>,
    theta0: &[f64],
    bounds: &[(f64, f64)],
    options: &OptimizeOptions,
) -> Result<OptimizeReport> {
    maximize_from(f, theta0, bounds, &StartDistribution::LogUniform, options)
}

/// Maximise `f` over the box `bounds` from `theta0` and seeded restarts drawn from `starts`:
/// `options.restarts` of them, or with `options.agree = Some(k)` until k starts reached the
/// best optimum (at most `options.restarts`). Distinct optima are grouped; when the best two
/// are within [`MULTIMODAL_NATS`], `f` is evaluated once more at their log-space midpoint.
///
/// Inside [`with_start_batches`] the starts are not all run here: see [`StartBatch`].
pub fn maximize_from(
    f: &Objective<'_>,
    theta0: &[f64],
    bounds: &[(f64, f64)],
    starts: &StartDistribution,
    options: &OptimizeOptions,
) -> Result<OptimizeReport> {
    maximize_with(f, None, theta0, bounds, starts, options)
}

/// [`maximize_from`], grouping end points that `same` calls the same model into one optimum
/// ([`group_optima`]): they count as agreeing for "auto" restarts, and two of them are not
/// competing optima.
pub fn maximize_with(
    f: &Objective<'_>,
    same: Option<&SameModel<'_>>,
    theta0: &[f64],
    bounds: &[(f64, f64)],
    starts: &StartDistribution,
    options: &OptimizeOptions,
) -> Result<OptimizeReport> {
    let points = plan_starts(theta0, bounds, starts, options);
    settled(maximize_points(f, None, same, &points, bounds, options))
}

/// Maximise `f` from the planned starts `points` (see [`plan_starts`]), in batches inside
/// [`with_start_batches`]; `curvature` as in [`run_start`]. `Break` when the optimisation ran
/// one batch of its starts and needs more.
fn maximize_points(
    f: &Objective<'_>,
    curvature: Option<&Curvature<'_>>,
    same: Option<&SameModel<'_>>,
    points: &[Vec<f64>],
    bounds: &[(f64, f64)],
    options: &OptimizeOptions,
) -> Batched<Result<OptimizeReport>> {
    let batch = BATCHES.with(|b| {
        b.borrow_mut().as_mut().map(|(queue, taken)| {
            *taken += 1;
            (queue.pop_front().unwrap_or_default(), *taken - 1)
        })
    });
    if let Some((batch, optimization)) = batch {
        return run_batch(f, curvature, same, points, bounds, options, (batch, optimization));
    }
    let mut reports = Vec::new();
    while starts_used(&reports, bounds, same, options).is_none() {
        reports.extend(run_starts(f, curvature, points, &[reports.len()], bounds, options));
    }
    ControlFlow::Continue(finish(f, reports, bounds, same, options))
}

/// [`maximize_with`] for an objective that is a sum over many rows, coarse to fine: the
/// starts run on `coarse` (the same objective on a thinned subset of the rows, described by
/// `subset`), then every distinct optimum they reached within [`MULTIMODAL_NATS`] of their
/// best is refined by one start of `fine` (all rows) from it, its quasi-Newton model started
/// from the subset's curvature there scaled to all rows (so its first step is close to the
/// Newton step, where a cold start would first step along the gradient). The report lists
/// the coarse starts (their values are the subset's likelihood), then the refinements, whose
/// end points are grouped into `optima`: θ and values on all rows, the optimisation's result.
/// When a refinement moves θ by more than [`SUBSET_MOVE`] (or every refinement fails), the
/// subset misrepresents the likelihood: every start runs again on all rows, listed after
/// the refinements, and that optimisation is the result. Inside [`with_start_batches`] these
/// are two optimisations (three when rejected), the coarse one first.
pub fn maximize_subsampled(
    (coarse, subset): (&Objective<'_>, SubsampleReport),
    fine: &Objective<'_>,
    same: Option<&SameModel<'_>>,
    theta0: &[f64],
    bounds: &[(f64, f64)],
    starts: &StartDistribution,
    options: &OptimizeOptions,
) -> Result<OptimizeReport> {
    let explored = maximize_with(coarse, same, theta0, bounds, starts, options)?;
    let best = explored.value;
    let points: Vec<Vec<f64>> = explored
        .optima
        .iter()
        .filter(|o| o.value >= best - MULTIMODAL_NATS)
        .map(|o| o.theta.clone())
        .collect();
    let refine = OptimizeOptions { restarts: points.len() - 1, agree: None, ..*options };
    // The log-likelihood is a sum over rows: its curvature on all of them is about
    // total / rows times the subset's.
    let rows_ratio = subset.total as f64 / subset.rows.max(1) as f64;
    let curvature = |theta: &[f64]| -> Option<Vec<Vec<f64>>> {
        let h = central_hessian(coarse, theta, bounds)?;
        Some(h.into_iter().map(|row| row.into_iter().map(|v| v * rows_ratio).collect()).collect())
    };
    // A refinement that fails numerically (every start failed) rejects the subset below.
    let refined = match maximize_points(fine, Some(&curvature), same, &points, bounds, &refine) {
        ControlFlow::Break(pending) => return Err(pending.into()),
        ControlFlow::Continue(Err(Error::Numerical { .. })) => None,
        ControlFlow::Continue(r) => Some(r?),
    };
    let offset = explored.starts.len();
    let mut summary = format!(
        "{} on {} of {} rows (one in {}{}); {} distinct optim{} refined on all rows",
        explored.stop,
        subset.rows,
        subset.total,
        subset.stride,
        if subset.random { ", at random" } else { "" },
        points.len(),
        if points.len() == 1 { "um" } else { "a" }
    );
    let mut all = explored.starts;
    // A refinement that moved far from the subset's optimum shows that the subset's
    // likelihood is not the data's (e.g. a ripple aliased by the stride): every start then
    // runs again on all rows, and that optimisation is the result.
    let rejected = refined.as_ref().is_none_or(|r| {
        r.starts.iter().zip(&points).any(|(s, p)| {
            s.value.is_finite() && s.theta.iter().zip(p).any(|(a, b)| (a - b).abs() > SUBSET_MOVE)
        })
    });
    let (result, from) = match refined {
        Some(refined) if !rejected => (refined, offset),
        refined => {
            let again = maximize_with(fine, same, theta0, bounds, starts, options)?;
            let why = match &refined {
                Some(_) => format!(
                    "which moved θ by more than a factor {:.0} from the subset's optimum",
                    SUBSET_MOVE.exp()
                ),
                None => "where every refinement failed".to_string(),
            };
            all.extend(refined.map_or_else(Vec::new, |r| r.starts));
            summary = format!("{summary}, {why}; then {} on all rows", again.stop);
            (again, all.len())
        }
    };
    all.extend(result.starts);
    let optima = result
        .optima
        .into_iter()
        .map(|o| Optimum { starts: o.starts.iter().map(|i| i + from).collect(), ..o })
        .collect();
    Ok(OptimizeReport {
        theta: result.theta,
        value: result.value,
        starts: all,
        optima,
        stop: summary,
        subsample: Some(SubsampleReport { starts: offset, rejected, ..subset }),
    })
}

/// How far (log space) a refinement may move any θ coordinate from the subset's optimum
/// before the subset is taken to misrepresent the likelihood: a factor 10. On smooth sweeps
/// the refinement moves θ by the subset's sampling error (a factor ≈ 2 at most along a
/// variance–lengthscale ridge on the benchmarks).
pub const SUBSET_MOVE: f64 = std::f64::consts::LN_10;

/// The stride k = ⌈n / limit⌉ and the rows ⌈n / k⌉ of [`subset_positions`]' subset; `None`
/// (every start on all rows) when `limit` is 0 or `n` < 2 `limit`: a subset pays for the
/// refinement on all rows only when it leaves out at least half of them (and on a fit of a
/// few hundred rows, a composite kernel's shortest lengthscale is often the row spacing,
/// which a thinner subset cannot resolve).
pub fn subset_size(n: usize, limit: usize) -> Option<(usize, usize)> {
    if limit == 0 || n < limit.saturating_mul(2) {
        return None;
    }
    let stride = n.div_ceil(limit);
    Some((stride, n.div_ceil(stride)))
}

/// The positions (ascending, in `0..n`) of the subset a subsampled optimisation of `n` rows
/// runs its starts on, one in k = ⌈n / limit⌉ (so at most `limit`), with its report; `None`
/// when [`subset_size`] says every start runs on all rows. `random: None` takes every
/// k-th position — evenly spaced inputs stay evenly spaced, so the state-space filter keeps
/// its steady state — and `Some(seed)` a seeded uniform sample of ⌈n / k⌉ positions, which no
/// periodic structure of the rows can alias (the dense engine, whose cost does not depend
/// on the spacing).
pub fn subset_positions(
    n: usize,
    limit: usize,
    random: Option<u64>,
) -> Option<(Vec<usize>, SubsampleReport)> {
    let (stride, rows) = subset_size(n, limit)?;
    let positions = match random {
        None => (0..n).step_by(stride).collect(),
        Some(seed) => {
            let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
            let mut p = rand::seq::index::sample(&mut rng, n, rows).into_vec();
            p.sort_unstable();
            p
        }
    };
    let report = SubsampleReport {
        rows,
        total: n,
        stride,
        random: random.is_some(),
        starts: 0,
        rejected: false,
    };
    Some((positions, report))
}

/// The fit warning of a subsampled optimisation whose subset was rejected (every start ran
/// again on all rows), `None` otherwise.
pub fn subsample_warning(report: &OptimizeReport) -> Option<String> {
    let sub = report.subsample.filter(|s| s.rejected)?;
    Some(format!(
        "the starts on {} of the {} rows (one in {}{}) did not carry over to all rows (the refinement moved a hyperparameter by more than a factor {:.0}, or failed), so every start ran again on all rows; the subset misrepresents these data{}: set optimize.subsample to false or to more rows",
        sub.rows,
        sub.total,
        sub.stride,
        if sub.random { ", at random" } else { "" },
        SUBSET_MOVE.exp(),
        if sub.random { "" } else { " (e.g. a ripple shorter than its spacing)" }
    ))
}

/// Relative step of [`central_hessian`]'s differences, in log-space θ.
const HESSIAN_STEP: f64 = 1e-4;

/// ∇²f at θ by central differences of the analytic gradient, symmetrised (2n evaluations);
/// `None` when an evaluation fails or a step would leave the bounds.
fn central_hessian(
    f: &Objective<'_>,
    theta: &[f64],
    bounds: &[(f64, f64)],
) -> Option<Vec<Vec<f64>>> {
    let n = theta.len();
    let mut columns = Vec::with_capacity(n);
    for i in 0..n {
        let h = HESSIAN_STEP * theta[i].abs().max(1.0);
        let (lo, hi) = bounds[i];
        if theta[i] - h < lo || theta[i] + h > hi {
            return None;
        }
        let at = |x: f64| {
            let mut t = theta.to_vec();
            t[i] = x;
            f(&t).ok().map(|(_, g)| g)
        };
        let (gp, gm) = (at(theta[i] + h)?, at(theta[i] - h)?);
        columns.push(gp.iter().zip(&gm).map(|(a, b)| (a - b) / (2.0 * h)).collect::<Vec<f64>>());
    }
    Some((0..n).map(|r| (0..n).map(|c| 0.5 * (columns[c][r] + columns[r][c])).collect()).collect())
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

/// Every start a fit may make, in order: `theta0`, then the `options.restarts` seeded draws
/// from `dist` ("auto" restarts use a prefix of them). The same seed gives the same list.
pub fn plan_starts(
    theta0: &[f64],
    bounds: &[(f64, f64)],
    dist: &StartDistribution,
    options: &OptimizeOptions,
) -> Vec<Vec<f64>> {
    let mut points = vec![theta0.to_vec()];
    points.extend(draw_starts(dist, bounds, options.seed, options.restarts));
    points
}

/// Run the planned starts `which` (indices into `points`, see [`plan_starts`]); one report
/// each, in the order of `which`; indices past the plan are skipped. Starts are independent:
/// a start's report does not depend on which others ran, or where.
pub fn run_planned(
    f: &Objective<'_>,
    points: &[Vec<f64>],
    which: &[usize],
    bounds: &[(f64, f64)],
    options: &OptimizeOptions,
) -> Vec<StartReport> {
    run_starts(f, None, points, which, bounds, options)
}

/// [`run_planned`], each start's first round from `curvature` when given (see [`run_start`]).
fn run_starts(
    f: &Objective<'_>,
    curvature: Option<&Curvature<'_>>,
    points: &[Vec<f64>],
    which: &[usize],
    bounds: &[(f64, f64)],
    options: &OptimizeOptions,
) -> Vec<StartReport> {
    let cap = options.max_evaluations.max(1);
    which
        .iter()
        .filter_map(|&i| points.get(i))
        .map(|p| run_start(f, curvature, p, bounds, options.max_iter, cap))
        .collect()
}

/// How many of the leading `reports` (starts 0, 1, … in plan order) the optimisation uses,
/// once that is decided: all `restarts + 1` for a fixed count; for "auto", the first prefix
/// whose best optimum k starts reached, or the cap. `None` while more starts are needed.
/// Running the starts one by one and stopping here is the serial optimisation; running
/// them in batches and cutting back to this prefix gives the same result.
pub fn starts_used(
    reports: &[StartReport],
    bounds: &[(f64, f64)],
    same: Option<&SameModel<'_>>,
    options: &OptimizeOptions,
) -> Option<usize> {
    let total = options.restarts + 1;
    match options.agree {
        None => (reports.len() >= total).then_some(total),
        Some(k) => (1..=reports.len().min(total)).find(|&m| {
            m == total
                || group_optima(&reports[..m], bounds, same)
                    .first()
                    .is_some_and(|o| o.starts.len() >= k.max(1))
        }),
    }
}

/// The optimisation's outcome from the reports of the starts it used (the prefix
/// [`starts_used`] names; longer lists are cut back to it): best θ, grouped optima, the stop
/// reason, and the midpoint evaluation between two close optima.
pub fn finish(
    f: &Objective<'_>,
    mut reports: Vec<StartReport>,
    bounds: &[(f64, f64)],
    same: Option<&SameModel<'_>>,
    options: &OptimizeOptions,
) -> Result<OptimizeReport> {
    if let Some(m) = starts_used(&reports, bounds, same, options) {
        reports.truncate(m);
    }
    let first = reports.first().map_or_else(String::new, |r| r.termination.clone());
    let mut optima = group_optima(&reports, bounds, same);
    let made = reports.len().saturating_sub(1);
    let stop = match options.agree {
        None => format!("{} restarts", options.restarts),
        Some(k) => {
            let reached = optima.first().map_or(0, |o| o.starts.len());
            if reached >= k.max(1) {
                format!("auto: the best optimum was reached by {k} starts after {made} restarts")
            } else {
                format!(
                    "auto: cap of {} restarts; the best optimum was reached by {reached} of {} starts",
                    options.restarts,
                    reports.len()
                )
            }
        }
    };
    let best = optima.first().ok_or_else(|| Error::Numerical {
        what: format!("every optimiser start failed; first: {first}"),
    })?;
    let (theta, value) = (best.theta.clone(), best.value);
    if optima.len() >= 2 && optima[0].value - optima[1].value <= MULTIMODAL_NATS {
        let mid: Vec<f64> = optima[0]
            .theta
            .iter()
            .zip(&optima[1].theta)
            .zip(bounds)
            .map(|((a, b), (lo, hi))| (0.5 * (a + b)).clamp(*lo, *hi))
            .collect();
        let v = match f(&mid) {
            Ok((v, _)) if v.is_finite() => v,
            _ => f64::NEG_INFINITY,
        };
        optima[1].midpoint_value = Some(v);
    }
    Ok(OptimizeReport { theta, value, starts: reports, optima, stop, subsample: None })
}

/// Part of an optimisation, for running its starts on several threads (each with its own
/// copy of the objective): the reports of the leading starts already made, and the planned
/// starts to run now.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StartBatch {
    /// Reports of starts 0, 1, … (plan order, see [`plan_starts`]) made so far.
    pub done: Vec<StartReport>,
    /// Planned starts to run now (indices past the plan are skipped).
    pub run: Vec<usize>,
}

/// What the last optimisation inside [`with_start_batches`] did with its [`StartBatch`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BatchOutcome {
    /// Which optimisation of the fit this is (0 the first; a cascade optimises stage by
    /// stage).
    pub optimization: usize,
    /// How many starts the optimisation plans (`restarts + 1`); 0 when no optimisation ran
    /// (nothing to optimise, or optimisation off).
    pub planned: usize,
    /// `Some(m)`: the first m reports of `done` decide the optimisation ([`starts_used`]),
    /// nothing was run, and the fit inside went on to completion with them. `None`: more
    /// starts are needed; `reports` holds the batch's.
    pub used: Option<usize>,
    /// "auto" restarts: the starts that must agree; `None` for a fixed count.
    pub agree: Option<usize>,
    /// Reports of the starts run, in the order of [`StartBatch::run`].
    pub reports: Vec<StartReport>,
}

thread_local! {
    /// Inside [`with_start_batches`]: the batches not yet taken, and how many optimisations
    /// took one.
    static BATCHES: std::cell::RefCell<Option<(std::collections::VecDeque<StartBatch>, usize)>> =
        const { std::cell::RefCell::new(None) };
    static OUTCOME: std::cell::RefCell<Option<BatchOutcome>> = const { std::cell::RefCell::new(None) };
}

/// Message of the error that ends a fit whose optimisation ran only part of its starts (the
/// [`Error`] a [`BatchPending`] becomes).
pub const BATCH_PENDING: &str = "the optimisation ran one batch of its starts; more are needed";

/// An optimisation inside [`with_start_batches`] ran one batch of its starts and needs more,
/// so the fit stops there. A fit returns [`Result`], so it leaves the fit as an
/// [`Error::Numerical`] with the message [`BATCH_PENDING`]; the fit's caller tells it apart by
/// [`BatchOutcome::pending`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BatchPending;

impl From<BatchPending> for Error {
    fn from(_: BatchPending) -> Self {
        Error::Numerical { what: BATCH_PENDING.into() }
    }
}

/// An optimisation's outcome inside or outside [`with_start_batches`]: `Continue` with its
/// result, or `Break` when it ran one batch of its starts and needs more.
type Batched<T> = ControlFlow<BatchPending, T>;

/// A [`Batched`] result as a fit's [`Result`]: a pending batch becomes its [`Error`].
fn settled<T>(batched: Batched<Result<T>>) -> Result<T> {
    match batched {
        ControlFlow::Continue(r) => r,
        ControlFlow::Break(pending) => Err(pending.into()),
    }
}

impl BatchOutcome {
    /// Whether the optimisation needs more starts (the fit stopped there with
    /// [`BATCH_PENDING`]).
    pub fn pending(&self) -> bool {
        self.planned > 0 && self.used.is_none()
    }
}

/// Run `fit` with its optimisations limited to `batches`, in the order the fit makes them
/// (one for a GP; one per optimised stage for a cascade): the i-th [`maximize_from`] inside
/// takes `batches[i]`, or an empty batch past the list. An optimisation whose batch's `done`
/// reports decide it finishes from them (as the serial fit would) and the fit goes on;
/// otherwise it runs only the batch's `run` and the fit fails with [`BATCH_PENDING`]. Returns
/// the fit's result and what its last optimisation did. A fit that optimises nothing
/// completes normally (`planned` 0).
pub fn with_start_batches<R>(
    batches: Vec<StartBatch>,
    fit: impl FnOnce() -> R,
) -> (R, BatchOutcome) {
    BATCHES.with(|b| *b.borrow_mut() = Some((batches.into(), 0)));
    OUTCOME.with(|o| *o.borrow_mut() = None);
    let r = fit();
    BATCHES.with(|b| *b.borrow_mut() = None);
    (r, OUTCOME.with(|o| o.borrow_mut().take()).unwrap_or_default())
}

fn run_batch(
    f: &Objective<'_>,
    curvature: Option<&Curvature<'_>>,
    same: Option<&SameModel<'_>>,
    points: &[Vec<f64>],
    bounds: &[(f64, f64)],
    options: &OptimizeOptions,
    (batch, optimization): (StartBatch, usize),
) -> Batched<Result<OptimizeReport>> {
    let used = starts_used(&batch.done, bounds, same, options);
    let mut outcome = BatchOutcome {
        optimization,
        planned: points.len(),
        used,
        agree: options.agree,
        reports: Vec::new(),
    };
    if used.is_some() {
        OUTCOME.with(|o| *o.borrow_mut() = Some(outcome));
        return ControlFlow::Continue(finish(f, batch.done, bounds, same, options));
    }
    outcome.reports = run_starts(f, curvature, points, &batch.run, bounds, options);
    OUTCOME.with(|o| *o.borrow_mut() = Some(outcome));
    ControlFlow::Break(BatchPending)
}

/// One start: L-BFGS rounds over an active set. Coordinates at a bound whose gradient pushes
/// out are held there (so are coordinates a round drove to a bound); the others move. After
/// each round the bound coordinates are checked (KKT): one whose gradient now points inside
/// is released. It ends when a round changes nothing, i.e. at a point where free coordinates
/// are stationary and held ones press against their bounds — L-BFGS-B's optimality test.
/// With `curvature` (a refinement), a first round with every coordinate free runs BFGS from
/// that Hessian estimate instead of L-BFGS from scratch.
fn run_start(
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
            if best.as_ref().is_none_or(|(_, b, _)| v0 > *b) {
                *best = Some((theta.clone(), v0, g0.clone()));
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
            Err(e) if e.is::<SaturationStop>() => {
                theta = track.best.borrow().as_ref().map(|(t, _, _)| t.clone()).unwrap_or(theta);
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
        // The first round of a start with a curvature estimate and every coordinate free: BFGS
        // from that curvature, in u for the scaled cost; otherwise L-BFGS from scratch.
        let inverse_hessian = match curvature {
            Some(c) if round == 0 && problem.free.len() == n => {
                c(&theta).and_then(|h| cost_inverse_hessian(&h, &u0, bounds, problem.scale))
            }
            _ => None,
        };
        let run = match inverse_hessian {
            Some(inv) => BFGS::new(MoreThuenteLineSearch::new())
                .with_tolerance_grad(tol_grad)
                .and_then(|s| s.with_tolerance_cost(tol_cost))
                .and_then(|solver| {
                    Executor::new(problem, solver)
                        .configure(|s| s.param(u0.clone()).inv_hessian(inv).max_iters(max_iter))
                        .timer(false)
                        .run()
                        .map(|r| {
                            (r.state().get_iter(), r.state().get_termination_status().to_string())
                        })
                }),
            None => LBFGS::new(MoreThuenteLineSearch::new(), 10)
                .with_tolerance_grad(tol_grad)
                .and_then(|s| s.with_tolerance_cost(tol_cost))
                .and_then(|solver| {
                    Executor::new(problem, solver)
                        .configure(|s| s.param(u0.clone()).max_iters(max_iter))
                        .timer(false)
                        .run()
                        .map(|r| {
                            (r.state().get_iter(), r.state().get_termination_status().to_string())
                        })
                }),
        };
        let saturated = std::mem::take(&mut *track.saturated.borrow_mut());
        theta = track.best.borrow().as_ref().map(|(t, _, _)| t.clone()).unwrap_or(theta);
        match run {
            Ok((iterations, status)) => {
                report.iterations += iterations;
                termination = status;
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

/// Threads a fit's starts use when the caller does not say (the CLI; the Node entry and the
/// page use the same cap): the cores, at most this many.
pub const DEFAULT_MAX_THREADS: usize = 4;

/// The cores, at most [`DEFAULT_MAX_THREADS`] (1 where the count is unknown).
pub fn default_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get()).clamp(1, DEFAULT_MAX_THREADS)
}

/// Run `fit` (a GP or a cascade fit, called once per thread and batch; it must make the same
/// optimisations every time) with each optimisation's starts on up to `threads` threads, one
/// optimisation after the other, each thread running whole starts with its own copy of the
/// objective. A fixed restart count is one batch of every start, handed to whichever thread
/// is free; "auto" restarts run in batches of `threads` starts, and the merge cuts the
/// reports back to the prefix at which the serial optimisation stops, so the result is the
/// serial fit's for any thread count. Optimisations already decided only finish from their
/// reports. On wasm32 (no threads without shared memory) and with `threads` ≤ 1 it is `fit()`.
pub fn fit_on_threads<R: Send>(threads: usize, fit: &(dyn Fn() -> Result<R> + Sync)) -> Result<R> {
    #[cfg(target_arch = "wasm32")]
    let threads = threads.min(1);
    if threads <= 1 {
        return fit();
    }
    // the optimisations decided so far, and the reports of the pending one
    let mut decided: Vec<StartBatch> = Vec::new();
    let mut done: Vec<StartReport> = Vec::new();
    let with = |done: &[StartReport], run: Vec<usize>, decided: &[StartBatch]| {
        let mut batches = decided.to_vec();
        batches.push(StartBatch { done: done.to_vec(), run });
        batches
    };
    loop {
        // the merge: goes on to the next optimisation once the reports decide this one
        let (r, o) = with_start_batches(with(&done, Vec::new(), &decided), fit);
        if r.is_ok() || !o.pending() {
            return r;
        }
        if o.optimization > decided.len() {
            decided.push(StartBatch { done: std::mem::take(&mut done), run: Vec::new() });
        }
        let size = if o.agree.is_some() { threads } else { o.planned };
        let batch: Vec<usize> = (done.len()..(done.len() + size).min(o.planned)).collect();
        if batch.is_empty() {
            return r;
        }
        let next = std::sync::atomic::AtomicUsize::new(0);
        let got: std::sync::Mutex<Vec<(usize, StartReport)>> = Default::default();
        let failed: std::sync::Mutex<Option<Error>> = Default::default();
        let (prefix, decided_so_far) = (&done, &decided);
        std::thread::scope(|s| {
            for _ in 0..threads.min(batch.len()) {
                s.spawn(|| loop {
                    let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    let Some(&index) = batch.get(k) else { break };
                    let (r, o) = with_start_batches(with(prefix, vec![index], decided_so_far), fit);
                    match (r, o.reports.into_iter().next()) {
                        (_, Some(report)) => got.lock().unwrap().push((index, report)),
                        (Err(e), None) => *failed.lock().unwrap() = Some(e),
                        (Ok(_), None) => {}
                    }
                });
            }
        });
        if let Some(e) = failed.into_inner().unwrap() {
            return Err(e);
        }
        let mut got = got.into_inner().unwrap();
        got.sort_by_key(|(i, _)| *i);
        done.extend(got.into_iter().map(|(_, r)| r));
    }
}
