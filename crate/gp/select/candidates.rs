//! The candidate kernels `kernel: "auto"` compares, built from the data: the inputs' span
//! and spacing set the starting lengthscales, an input that spans a turn adds periodic terms,
//! and the table-equivalent kernel (Brownian motion, whose posterior mean is the
//! piecewise-linear interpolation of the data) keeps the lookup table inside the family.

use crate::points::Points;
use serde_json::{json, Value};
use std::f64::consts::TAU;

/// A kernel `auto` tries: a short name for the tables, its spec, and whether its noise is
/// pinned near zero (the table-equivalent candidate interpolates its data).
#[derive(Clone, Debug, PartialEq)]
pub struct Candidate {
    /// Short name shown in the selection table (`brownian+constant`, `matern32+constant`, …).
    pub name: String,
    /// The kernel spec with its starting hyperparameters.
    pub kernel: Value,
    /// Fit with σn² fixed at a tiny value: the GP interpolates its data.
    pub interpolating: bool,
}

/// The scales of one input column and of the targets that set the candidates' starts.
#[derive(Clone, Copy, Debug)]
struct Scales {
    lo: f64,
    span: f64,
    spacing: f64,
    variance: f64,
}

/// An input column spans a turn when its range is at most two turns and either covers at
/// least 95 % of 2π or leaves a gap across the wrap (2π − range) no wider than 1.5 × its
/// widest gap inside (radians inside: angle columns are converted at the edges). A grid over
/// a turn leaves its endpoint out (it is the start again): n equidistant angles, or clusters
/// of readings about them, span (n − 1)/n of the turn with the wrap as wide as a step.
pub fn spans_a_turn(column: &[f64]) -> bool {
    let (lo, hi) = min_max(column);
    let span = hi - lo;
    if !(span <= 2.0 * TAU) {
        return false;
    }
    if span >= 0.95 * TAU {
        return true;
    }
    let mut sorted = column.to_vec();
    sorted.sort_by(f64::total_cmp);
    let widest = sorted.windows(2).map(|w| w[1] - w[0]).fold(0.0, f64::max);
    span >= 0.5 * TAU && TAU - span <= 1.5 * widest
}

/// The median positive gap between sorted values.
fn median_spacing(column: &[f64]) -> Option<f64> {
    let mut sorted = column.to_vec();
    sorted.sort_by(f64::total_cmp);
    let mut gaps: Vec<f64> = sorted.windows(2).map(|w| w[1] - w[0]).filter(|g| *g > 0.0).collect();
    gaps.sort_by(f64::total_cmp);
    gaps.get(gaps.len() / 2).copied()
}

fn min_max(v: &[f64]) -> (f64, f64) {
    v.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| (lo.min(x), hi.max(x)))
}

fn scales(column: &[f64], residual: &[f64]) -> Scales {
    let (lo, hi) = min_max(column);
    let span = (hi - lo).max(f64::MIN_POSITIVE);
    let spacing = median_spacing(column).unwrap_or(span);
    let n = residual.len().max(1) as f64;
    let mean = residual.iter().sum::<f64>() / n;
    let variance = (residual.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / n).max(1e-300);
    Scales { lo, span, spacing, variance }
}

/// The candidates for inputs `x` and targets' residuals about the prior mean `residual`.
/// One input column: Matérn ½, 3/2 and 5/2, a smooth-plus-rough sum and the table-equivalent
/// Brownian motion, each with a constant offset; periodic forms when the input spans a turn.
/// More columns: Matérn 3/2, 5/2 and SE with one lengthscale per column, and a periodic
/// kernel over the turn when every column spans one.
pub fn candidates(x: &Points, residual: &[f64]) -> Vec<Candidate> {
    let dims = x.dims();
    let columns: Vec<Vec<f64>> = (0..dims).map(|d| x.column(d)).collect();
    let s: Vec<Scales> = columns.iter().map(|c| scales(c, residual)).collect();
    let v = s[0].variance;
    let constant = json!({"type": "constant", "value": v.max(1e-12)});
    let with_constant = |k: Value| json!({"type": "sum", "terms": [k, constant.clone()]});
    let c = |name: &str, kernel: Value, interpolating: bool| Candidate {
        name: name.into(),
        kernel,
        interpolating,
    };
    if dims > 1 {
        let ell: Vec<f64> = s.iter().map(|s| s.span / 4.0).collect();
        let lo = s.iter().map(|s| s.spacing).fold(f64::INFINITY, f64::min);
        let hi = s.iter().map(|s| 100.0 * s.span).fold(0.0, f64::max);
        let mut out: Vec<Candidate> = ["matern32", "matern52", "se"]
            .iter()
            .map(|t| {
                let k = json!({"type": t, "variance": v, "lengthscale": ell,
                               "bounds": {"lengthscale": [lo, hi]}});
                c(&format!("{t}+constant"), with_constant(k), false)
            })
            .collect();
        if columns.iter().all(|col| spans_a_turn(col)) {
            // every input an angle over a turn (a 2-axis mechanism's): periodic in each,
            // one lengthscale per angle (relative to the period)
            let k = json!({"type": "periodic", "variance": v, "lengthscale": vec![1.0; dims],
                           "period": TAU, "fixed": ["period"],
                           "bounds": {"lengthscale": [0.05, 100.0]}});
            out.push(c("periodic+constant", with_constant(k), false));
        }
        return out;
    }
    let s = s[0];
    let ell = (s.span / 10.0).max(2.0 * s.spacing);
    let rough = (s.span / 50.0).max(s.spacing);
    // Brownian motion's variance is per unit of input: the mean squared increment of the
    // residual per unit step along the sorted inputs (its maximum-likelihood value without
    // noise), else the residual's spread over its span
    let per_unit = increment_variance(&columns[0], residual).unwrap_or(v / s.span).max(1e-300);
    let brownian = json!({"type": "brownian", "variance": per_unit, "origin": s.lo});
    // no lengthscale below the sampling: a term that decorrelates between neighbouring
    // samples is white noise at the samples but a narrow band beside them, so the noise it
    // hides from the likelihood would be missing from the band between samples
    let (lo, hi) = (s.spacing, 100.0 * s.span);
    let matern = |t: &str, l: f64| {
        json!({"type": t, "variance": v, "lengthscale": l.clamp(lo, hi),
               "bounds": {"lengthscale": [lo, hi]}})
    };
    let mut out = vec![
        c("brownian+constant (table)", with_constant(brownian.clone()), true),
        c("brownian+constant", with_constant(brownian), false),
        c("matern12+constant", with_constant(matern("matern12", ell)), false),
        c("matern32+constant", with_constant(matern("matern32", ell)), false),
        c("matern52+constant", with_constant(matern("matern52", ell)), false),
        c(
            "matern52+matern12+constant",
            json!({"type": "sum", "terms": [matern("matern52", ell), matern("matern12", rough),
                                            constant.clone()]}),
            false,
        ),
    ];
    if spans_a_turn(&columns[0]) {
        let wrapped = json!({"type": "wrapped_brownian", "variance": per_unit, "period": TAU,
                             "fixed": ["period"]});
        let periodic = json!({"type": "periodic", "variance": v, "lengthscale": 1.0,
                              "period": TAU, "fixed": ["period"],
                              "bounds": {"lengthscale": [0.05, 100.0]}});
        // (the periodic lengthscale is relative to the period: 0.05 resolves ≈ 20 harmonics)
        out.push(c("wrapped_brownian+constant", with_constant(wrapped), false));
        out.push(c(
            "periodic+matern12+constant",
            json!({"type": "sum", "terms": [periodic, matern("matern12", rough),
                                            constant.clone()]}),
            false,
        ));
    }
    out
}

/// Σ (Δr)² / Δx over neighbours in input order, divided by their count: the Wiener variance
/// per unit of input that makes the residual's increments unit-normal on average.
fn increment_variance(column: &[f64], residual: &[f64]) -> Option<f64> {
    let mut order: Vec<usize> = (0..column.len()).collect();
    order.sort_by(|&a, &b| column[a].total_cmp(&column[b]));
    let terms: Vec<f64> = order
        .windows(2)
        .filter(|w| column[w[1]] > column[w[0]])
        .map(|w| (residual[w[1]] - residual[w[0]]).powi(2) / (column[w[1]] - column[w[0]]))
        .collect();
    (!terms.is_empty()).then(|| terms.iter().sum::<f64>() / terms.len() as f64)
}
