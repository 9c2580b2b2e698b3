//! The starts of an optimisation: drawn from a [`StartDistribution`], planned in order, run
//! one by one, and how many of them the optimisation uses.

use super::*;
use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, StandardNormal};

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
pub(super) fn run_starts(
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
