//! Log marginal likelihood (thesis eq. 2.37) and its analytic gradient.
//!
//! log p(y | X, θ) = −½ rᵀ K̃⁻¹ r − ½ log|K̃| − (N/2) log 2π, with r = y − m(X) and
//! K̃ = K(X, X) + Σ. Its gradient is ∂/∂θ_j = ½ tr((ααᵀ − K̃⁻¹) ∂K̃/∂θ_j), α = K̃⁻¹ r
//! (Rasmussen & Williams eq. 5.9).

use super::noise::Noise;
use crate::error::Result;
use crate::kernels::{kernel_matrix_symmetric, Kernel};
use crate::linalg::{Cholesky, JitterPolicy};
use crate::points::Points;

/// ln(2π)
const LN_2PI: f64 = 1.837_877_066_409_345_5;

/// The factorised training covariance and everything prediction needs.
#[derive(Clone, Debug)]
pub struct Posterior {
    /// Cholesky factor of K̃ = K(X, X) + Σ (with any jitter).
    pub chol: Cholesky,
    /// α = K̃⁻¹ (y − m(X))
    pub alpha: Vec<f64>,
    /// log p(y | X, θ), thesis eq. (2.37).
    pub lml: f64,
}

/// K̃ = K(X, X) + Σ, factorised, and the log marginal likelihood.
pub fn posterior(
    kernel: &dyn Kernel,
    noise: &Noise,
    x: &Points,
    residual: &[f64],
    jitter: JitterPolicy,
) -> Result<Posterior> {
    condition(kernel_matrix_symmetric(kernel, x), noise, residual, jitter)
}

/// Add Σ to a kernel matrix K(X, X), factorise, and evaluate eq. (2.37).
fn condition(
    mut k: faer::Mat<f64>,
    noise: &Noise,
    residual: &[f64],
    jitter: JitterPolicy,
) -> Result<Posterior> {
    noise.add_to(&mut k);
    let chol = Cholesky::new(k.as_ref(), jitter, "the training covariance K(X, X) + Σ")?;
    let alpha = chol.solve_vec(residual);
    let fit: f64 = residual.iter().zip(&alpha).map(|(r, a)| r * a).sum();
    let lml = -0.5 * fit - 0.5 * chol.log_det() - 0.5 * residual.len() as f64 * LN_2PI;
    Ok(Posterior { chol, alpha, lml })
}

/// Log marginal likelihood and its gradient with respect to the GP's theta
/// (kernel theta, then the learned noise variance's log if it is free).
pub fn lml_gradient(kernel: &dyn Kernel, noise: &Noise, x: &Points, post: &Posterior) -> Vec<f64> {
    let n = x.len();
    let nk = kernel.n_theta();
    let mut grad = vec![0.0; nk + noise.n_theta()];
    // W = ααᵀ − K̃⁻¹, symmetric; only the lower triangle is read.
    let w = post.chol.inverse();
    let alpha = &post.alpha;
    let mut kg = vec![0.0; nk];
    let mut trace_w = 0.0;
    for j in 0..n {
        let xj = x.row(j);
        for i in j..n {
            let wij = alpha[i] * alpha[j] - w[(i, j)];
            if i == j {
                trace_w += wij;
            }
            if nk > 0 {
                kernel.eval_grad(x.row(i), xj, i == j, &mut kg);
                // Off-diagonal pairs appear twice in the trace.
                let weight = if i == j { 0.5 * wij } else { wij };
                for (g, d) in grad.iter_mut().zip(&kg) {
                    *g += weight * d;
                }
            }
        }
    }
    if noise.n_theta() == 1 {
        // ∂K̃/∂ln σn² = σn² I
        grad[nk] = 0.5 * noise.homoscedastic_variance() * trace_w;
    }
    grad
}

/// Largest gradient cache (bytes) [`posterior_with_gradient`] keeps; above it the two-pass
/// [`posterior`] + [`lml_gradient`] path is used.
const GRAD_CACHE_BYTES: usize = 64 << 20;

/// [`posterior`] and [`lml_gradient`] in one pass over the pairs: k(x_i, x_j) and ∂k/∂θ come
/// from one `eval_grad` call per pair (one exp for the SE kernel instead of two), and the
/// gradient then only reads the cached ∂K/∂θ. Same value and gradient as the two-pass path
/// up to rounding: this is what the optimiser calls on every evaluation.
pub fn posterior_with_gradient(
    kernel: &dyn Kernel,
    noise: &Noise,
    x: &Points,
    residual: &[f64],
    jitter: JitterPolicy,
) -> Result<(Posterior, Vec<f64>)> {
    let n = x.len();
    let nk = kernel.n_theta();
    let pairs = n * (n + 1) / 2;
    if nk == 0 || pairs.saturating_mul(nk).saturating_mul(8) > GRAD_CACHE_BYTES {
        let post = posterior(kernel, noise, x, residual, jitter)?;
        let g = lml_gradient(kernel, noise, x, &post);
        return Ok((post, g));
    }
    let mut k = faer::Mat::<f64>::zeros(n, n);
    // dk[p * nk + t]: ∂k/∂θ_t of pair p, pairs in the column-major lower-triangle order below.
    let mut dk = vec![0.0; pairs * nk];
    kernel.gram_with_grad(x, &mut k, &mut dk);
    let post = condition(k, noise, residual, jitter)?;
    let w = post.chol.inverse();
    let alpha = &post.alpha;
    let mut grad = vec![0.0; nk + noise.n_theta()];
    let mut trace_w = 0.0;
    let mut p = 0;
    for j in 0..n {
        let aj = alpha[j];
        let wc = w.col(j);
        for i in j..n {
            let wij = alpha[i] * aj - wc[i];
            let weight = if i == j {
                trace_w += wij;
                0.5 * wij
            } else {
                wij
            };
            for (g, d) in grad[..nk].iter_mut().zip(&dk[p * nk..(p + 1) * nk]) {
                *g += weight * d;
            }
            p += 1;
        }
    }
    if noise.n_theta() == 1 {
        grad[nk] = 0.5 * noise.homoscedastic_variance() * trace_w;
    }
    Ok((post, grad))
}
