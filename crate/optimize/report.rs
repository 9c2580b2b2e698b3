//! What an optimisation reports: each start, the distinct optima they reached (grouped by
//! value and θ, or by the caller's same-model test) and the best θ.

use super::*;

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
