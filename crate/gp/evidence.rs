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
    condition(
        faer::Mat::new(),
        |k| *k = kernel_matrix_symmetric(kernel, x),
        noise,
        residual,
        jitter,
    )
}

/// Factorise K̃ = K(X, X) + Σ in `storage`, with K(X, X) written there by `kernel_matrix`
/// (again for each jitter attempt; it may also replace `storage`), and evaluate eq. (2.37).
fn condition(
    storage: faer::Mat<f64>,
    mut kernel_matrix: impl FnMut(&mut faer::Mat<f64>),
    noise: &Noise,
    residual: &[f64],
    jitter: JitterPolicy,
) -> Result<Posterior> {
    let fill = |k: &mut faer::Mat<f64>| {
        kernel_matrix(k);
        noise.add_to(k);
    };
    let chol = Cholesky::factor_with(storage, fill, jitter, "the training covariance K(X, X) + Σ")?;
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

/// The n × n buffers of one [`posterior_with_gradient_in`], kept for the next evaluation of
/// the same size: the kernel matrix (factorised in place), ∂K/∂θ, K̃⁻¹ and faer's scratch.
/// An optimiser evaluates the likelihood a hundred times at one size; allocating these anew
/// each time costs as much as the factorisation at a few hundred points (fresh pages from the
/// operating system, zeroed).
pub struct EvidenceScratch {
    k: faer::Mat<f64>,
    dk: Vec<f64>,
    inverse: faer::Mat<f64>,
    buffer: faer::dyn_stack::MemBuffer,
}

impl Default for EvidenceScratch {
    fn default() -> Self {
        EvidenceScratch {
            k: faer::Mat::new(),
            dk: Vec::new(),
            inverse: faer::Mat::new(),
            buffer: faer::dyn_stack::MemBuffer::new(faer::dyn_stack::StackReq::EMPTY),
        }
    }
}

impl EvidenceScratch {
    /// Take back the factor's storage of a posterior that is no longer needed.
    pub fn recycle(&mut self, post: Posterior) {
        self.k = post.chol.into_storage();
    }
}

/// An n × n matrix from `m`'s storage when it has that size (its values are left to be
/// overwritten), else a new one.
fn sized(m: &mut faer::Mat<f64>, n: usize) -> faer::Mat<f64> {
    let m = std::mem::replace(m, faer::Mat::new());
    if m.nrows() == n && m.ncols() == n {
        m
    } else {
        faer::Mat::zeros(n, n)
    }
}

/// [`posterior`] and [`lml_gradient`] in one pass over the pairs: k(x_i, x_j) and ∂k/∂θ come
/// from one `eval_grad` call per pair (one exp for the SE kernel instead of two), and the
/// gradient then only reads the cached ∂K/∂θ. Same value and gradient as the two-pass path
/// up to rounding.
pub fn posterior_with_gradient(
    kernel: &dyn Kernel,
    noise: &Noise,
    x: &Points,
    residual: &[f64],
    jitter: JitterPolicy,
) -> Result<(Posterior, Vec<f64>)> {
    posterior_with_gradient_in(&mut EvidenceScratch::default(), kernel, noise, x, residual, jitter)
}

/// [`posterior_with_gradient`] in the buffers of `scratch`: what the optimiser calls on every
/// evaluation, handing the posterior back with [`EvidenceScratch::recycle`].
pub fn posterior_with_gradient_in(
    scratch: &mut EvidenceScratch,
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
    // dk[p * nk + t]: ∂k/∂θ_t of pair p, pairs in the column-major lower-triangle order below;
    // gram_with_grad writes every entry of it and of K.
    let dk = &mut scratch.dk;
    dk.resize(pairs * nk, 0.0);
    let storage = sized(&mut scratch.k, n);
    let post = condition(storage, |k| kernel.gram_with_grad(x, k, dk), noise, residual, jitter)?;
    let dk = &scratch.dk;
    let mut w = sized(&mut scratch.inverse, n);
    post.chol.inverse_lower_into(&mut w, &mut scratch.buffer);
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
    scratch.inverse = w;
    Ok((post, grad))
}
