//! Whether two hyperparameter vectors give the same GP: the same distribution of the
//! observations, N(m, K_θ(X, X) + σ²_θ I + Σ_given), at the training inputs.
//!
//! The log marginal likelihood (thesis eq. 2.37) sees θ only through that covariance, so
//! where it does not identify every hyperparameter it has ridges of equal value: a term whose
//! variance vanished leaves its lengthscale free, two terms with one lengthscale split their
//! variance arbitrarily, a term much shorter than the point spacing trades variance with the
//! noise. Starts end anywhere along such a ridge; told apart by θ they would look like many
//! optima, and "auto" restarts would never see two agree. The optimiser
//! ([`crate::optimize::group_optima`]) merges end points that this test calls the same.
//!
//! The test is the symmetrised Kullback–Leibler divergence between the two Gaussians,
//! J = KL(a‖b) + KL(b‖a) = ½ tr(C_b⁻¹ C_a + C_a⁻¹ C_b) − m (the log-determinants cancel),
//! with tr(C_b⁻¹ C_a) = ‖L_b⁻¹ L_a‖²_F from the Cholesky factors. KL(a‖b) is the expected
//! log-likelihood ratio of data drawn from a: at [`SAME_MODEL_NATS`] data of this size favour
//! either model over the other by a hundredth of a nat on average, far below any evidence.

use crate::kernels::{kernel_matrix_symmetric, Kernel};
use crate::linalg::{Cholesky, JitterPolicy};
use crate::points::Points;
use std::cell::RefCell;

use super::Noise;

/// Rows the covariances are compared at: twice this many at most (a 200 × 200 factor per
/// end point, a small fraction of one likelihood evaluation of a fit that large).
const COMPARED_PAIRS: usize = 100;
/// End points whose factors are kept (the oldest is dropped beyond).
const KEPT: usize = 32;
/// Two end points are the same model when the symmetrised KL divergence between their
/// distributions of the observations, scaled from the compared rows to all rows, is at most
/// this (nats).
pub const SAME_MODEL_NATS: f64 = 1e-2;

/// The rows compared: every row of a fit of at most 2 × [`COMPARED_PAIRS`], otherwise
/// [`COMPARED_PAIRS`] evenly spaced rows in input order, each with its successor (so the
/// shortest spacing of a sorted sweep is among the compared distances).
fn compared_rows(n: usize) -> Vec<usize> {
    if n <= 2 * COMPARED_PAIRS {
        return (0..n).collect();
    }
    let stride = n / COMPARED_PAIRS;
    (0..COMPARED_PAIRS).flat_map(|k| [k * stride, k * stride + 1]).collect()
}

/// A pair of end points asked about, and the answer.
type Answer = (Vec<f64>, Vec<f64>, bool);

/// ‖L_b⁻¹ L_a‖²_F = tr(C_b⁻¹ C_a).
fn trace_of_quotient(a: &Cholesky, b: &Cholesky) -> f64 {
    let mut x = a.l().to_owned();
    b.solve_lower_in_place(&mut x);
    let m = x.nrows();
    (0..m).map(|j| (0..m).map(|i| x[(i, j)] * x[(i, j)]).sum::<f64>()).sum()
}

/// The test "θ_a and θ_b give the same distribution of the observations" for `kernel` and
/// `noise` (the fit's, θ in their order: kernel, then the learned noise variance) at the
/// inputs `x`: the symmetrised KL divergence between N(0, K_θ + σ²_θ I + Σ_given) at up to
/// 200 of the rows, times rows / compared rows, at most [`SAME_MODEL_NATS`]. The given
/// noise (per-point variances, a cascade stage's propagated covariance, eq. 2.34) is the
/// same at every θ, but it is part of what the data see: where it is large, kernels that
/// differ only beneath it are the same model. A covariance that is not positive definite
/// without jitter is the same as nothing. The factors of the last 32 end points are kept
/// while the test lives.
pub fn same_covariance(
    kernel: &dyn Kernel,
    noise: &Noise,
    x: &Points,
) -> impl Fn(&[f64], &[f64]) -> bool {
    let compared = compared_rows(x.len());
    let rows = x.rows(&compared);
    let scale = x.len() as f64 / rows.len().max(1) as f64;
    let (kernel, noise) = (kernel.clone_box(), noise.subset(&compared));
    // one attempt without jitter: the first jitter tried (1) exceeds the largest allowed (0)
    let no_jitter = JitterPolicy { initial_relative: 1.0, growth: 10.0, max_relative: 0.0 };
    let factor = move |theta: &[f64]| -> Option<Cholesky> {
        let mut k = kernel.clone_box();
        let used = k.set_theta(theta);
        let mut nz = noise.clone();
        nz.set_theta(&theta[used.min(theta.len())..]);
        let mut c = kernel_matrix_symmetric(k.as_ref(), &rows);
        nz.add_to(&mut c);
        Cholesky::new(c.as_ref(), no_jitter, "the compared covariance").ok()
    };
    let seen: RefCell<Vec<(Vec<f64>, Option<Cholesky>)>> = RefCell::new(Vec::new());
    let answered: RefCell<Vec<Answer>> = RefCell::new(Vec::new());
    move |a: &[f64], b: &[f64]| {
        let asked = |(p, q, _): &&Answer| {
            (p.as_slice() == a && q.as_slice() == b) || (p.as_slice() == b && q.as_slice() == a)
        };
        if let Some((_, _, same)) = answered.borrow().iter().find(asked) {
            return *same;
        }
        let mut seen = seen.borrow_mut();
        for t in [a, b] {
            if !seen.iter().any(|(s, _)| s.as_slice() == t) {
                if seen.len() >= KEPT {
                    if let Some(i) =
                        seen.iter().position(|(s, _)| s.as_slice() != a && s.as_slice() != b)
                    {
                        seen.remove(i);
                    }
                }
                let l = factor(t);
                seen.push((t.to_vec(), l));
            }
        }
        let find =
            |t: &[f64]| seen.iter().find(|(s, _)| s.as_slice() == t).and_then(|(_, l)| l.as_ref());
        let (Some(la), Some(lb)) = (find(a), find(b)) else {
            return false;
        };
        let m = la.l().nrows() as f64;
        let divergence = 0.5 * (trace_of_quotient(la, lb) + trace_of_quotient(lb, la)) - m;
        let same = divergence.is_finite() && divergence * scale <= SAME_MODEL_NATS;
        let mut answered = answered.borrow_mut();
        if answered.len() >= KEPT * KEPT {
            answered.remove(0);
        }
        answered.push((a.to_vec(), b.to_vec(), same));
        same
    }
}
