//! The low-rank likelihood term of a cascade stage, C = B + F Fᵀ, over Kalman solves.
//!
//! B = K + σ² I (+ per-point variances) is what the filter factors: its innovations are
//! L⁻¹u for any column u (B = L Lᵀ). With W = L⁻¹F (N × R), w = L⁻¹r and
//! M = I + WᵀW = L_M L_Mᵀ (R × R), the Woodbury identity and the matrix-determinant lemma give
//! - rᵀC⁻¹r = min_z (r − F z)ᵀ B⁻¹ (r − F z) + zᵀz, attained at z* = M⁻¹ Wᵀw,
//! - log|C| = log|B| + log|M|,
//!
//! so log p(r) = [filter of r' = r − F z*] − ½ z*ᵀz* − ½ log|M|. Its gradient:
//! - the data-fit term: by the envelope theorem (z* minimises), the filter's gradient for the
//!   fixed residual r', which with its log-determinant term is ∂(−½ r'ᵀB⁻¹r' − ½ log|B|);
//! - −½ ∂log|M| = −½ tr(M⁻¹ ∂M) with ∂M = −Uᵀ ∂B U, U = B⁻¹F: = ½ Σ_a v_aᵀ ∂B v_a for the
//!   columns v_a of U L_M⁻ᵀ. B v_a is the a-th column of F̃ = F L_M⁻ᵀ, known without a solve,
//!   so each term is the data-fit part of the filter's gradient for the residual F̃ e_a.
//!
//! One evaluation is 2R + 2 filter passes, O(N R d²): exact, with no N × N matrix. The
//! posterior follows the same way: the mean is the smoother's for r' (K_qX C⁻¹r = K_qX B⁻¹r'),
//! and the latent covariance gains Σ_a μ_a μ_aᵀ with μ_a = K_qX B⁻¹ F̃ e_a (the smoother's mean
//! for the residual F̃ e_a).

use super::filter::{self, Data, Store};
use super::sde::Model;
use crate::error::Result;
use crate::linalg::{Cholesky, JitterPolicy};
use faer::Mat;

/// The Woodbury pieces at one θ.
pub(crate) struct Solve {
    /// r' = r − F z*, sorted like the observations.
    pub adjusted: Vec<f64>,
    /// z*ᵀ z*.
    pub zz: f64,
    /// log|M|.
    pub log_det_m: f64,
    /// The columns of F̃ = F L_M⁻ᵀ, sorted like the observations.
    pub tilde: Vec<Vec<f64>>,
}

/// Whitened innovations L⁻¹u of the sorted column `u`.
fn whiten(model: &Model, data: &Data, noise: &filter::Noise, u: &[f64]) -> Result<Vec<f64>> {
    let d = data.with_sorted_residuals(u.to_vec());
    let mut e = Vec::with_capacity(u.len());
    filter::filter(model, &d, noise, false, None, Some(&mut e))?;
    Ok(e)
}

/// z*, r', log|M| and F̃ for the sorted factor columns `columns` (R of length N).
pub(crate) fn solve(
    model: &Model,
    data: &Data,
    noise: &filter::Noise,
    columns: &[Vec<f64>],
) -> Result<Solve> {
    let n = data.r.len();
    let r = columns.len();
    let w = whiten(model, data, noise, &data.r)?;
    let whitened: Vec<Vec<f64>> =
        columns.iter().map(|c| whiten(model, data, noise, c)).collect::<Result<_>>()?;
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    let m =
        Mat::from_fn(r, r, |i, j| f64::from(u8::from(i == j)) + dot(&whitened[i], &whitened[j]));
    let chol = Cholesky::new(m.as_ref(), JitterPolicy::default(), "I + FᵀB⁻¹F")?;
    let g: Vec<f64> = whitened.iter().map(|c| dot(c, &w)).collect();
    let z = chol.solve_vec(&g);
    let mut adjusted = data.r.clone();
    for (c, &za) in columns.iter().zip(&z) {
        for (x, f) in adjusted.iter_mut().zip(c) {
            *x -= za * f;
        }
    }
    // F̃ᵀ = L_M⁻¹ Fᵀ
    let mut ft = Mat::from_fn(r, n, |a, i| columns[a][i]);
    chol.solve_lower_in_place(&mut ft);
    let tilde = (0..r).map(|a| (0..n).map(|i| ft[(a, i)]).collect()).collect();
    Ok(Solve { adjusted, zz: dot(&z, &z), log_det_m: chol.log_det(), tilde })
}

/// log p(r) and (with `grad`) its gradient for C = B + F Fᵀ; `store` receives the filtered
/// moments of r' (what the smoother needs for the posterior mean).
pub(crate) fn log_likelihood(
    model: &Model,
    data: &Data,
    noise: &filter::Noise,
    columns: &[Vec<f64>],
    grad: bool,
    store: Option<&mut Store>,
) -> Result<(f64, Vec<f64>, Solve)> {
    let plain = filter::Noise { log_det_gradient: false, ..*noise };
    let s = solve(model, data, &plain, columns)?;
    let adjusted = data.with_sorted_residuals(s.adjusted.clone());
    let (lml_b, mut g) = filter::filter(model, &adjusted, noise, grad, store, None)?;
    if grad {
        for col in &s.tilde {
            let d = data.with_sorted_residuals(col.clone());
            let (_, ga) = filter::filter(model, &d, &plain, true, None, None)?;
            for (x, y) in g.iter_mut().zip(ga) {
                *x += y;
            }
        }
    }
    Ok((lml_b - 0.5 * s.zz - 0.5 * s.log_det_m, g, s))
}
