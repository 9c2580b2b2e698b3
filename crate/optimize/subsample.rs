//! Coarse to fine: the starts on a thinned subset of the rows, each distinct optimum they
//! reach refined by one start on all rows from the subset's curvature there.

use super::*;
use rand::SeedableRng;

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
    let plan = Planned {
        f: fine,
        curvature: Some(&curvature),
        same,
        points: &points,
        bounds,
        options: &refine,
    };
    let refined = match maximize_points(&plan) {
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
