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
//!   so each term is the data-fit gradient of the mean recursions for the residual F̃ e_a
//!   (`filter::replay`).
//!
//! One evaluation is one filter pass (which records its gains on a [`Tape`]) and 2R + 2 runs
//! of the mean recursions alone, O(N R d²): exact, with no N × N matrix. The
//! posterior follows the same way: the mean is the smoother's for r' (K_qX C⁻¹r = K_qX B⁻¹r'),
//! and the latent covariance gains Σ_a μ_a μ_aᵀ with μ_a = K_qX B⁻¹ F̃ e_a (the smoother's mean
//! for the residual F̃ e_a).

use super::filter::{self, Data, Store, Tape, LN_2PI};
use super::sde::Model;
use crate::error::Result;
use crate::linalg::{Cholesky, JitterPolicy};
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, Par};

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

/// z*, r', log|M| and F̃ for the sorted factor columns `columns` (R of length N), with the
/// gains of `tape` (recorded at this θ).
pub(crate) fn solve(
    model: &Model,
    data: &Data,
    tape: &Tape,
    columns: &[Vec<f64>],
) -> Result<Solve> {
    let n = data.r.len();
    let r = columns.len();
    let whiten = |u: &[f64]| {
        let mut e = Vec::with_capacity(n);
        filter::replay(
            model,
            data,
            tape,
            u,
            false,
            filter::ReplayOut { innovations: Some(&mut e), filtered: None },
        );
        e
    };
    let w = whiten(&data.r);
    // W = L⁻¹F as an N × R matrix: M = I + WᵀW and Wᵀw by faer's products
    let mut wmat = Mat::<f64>::zeros(n, r);
    for (a, c) in columns.iter().enumerate() {
        let e = whiten(c);
        for (i, v) in e.into_iter().enumerate() {
            wmat[(i, a)] = v;
        }
    }
    let mut m = Mat::<f64>::identity(r, r);
    matmul(m.as_mut(), Accum::Add, wmat.transpose(), wmat.as_ref(), 1.0, Par::Seq);
    let chol = Cholesky::new(m.as_ref(), JitterPolicy::default(), "I + FᵀB⁻¹F")?;
    let wcol = Mat::<f64>::from_fn(n, 1, |i, _| w[i]);
    let mut g = Mat::<f64>::zeros(r, 1);
    matmul(g.as_mut(), Accum::Replace, wmat.transpose(), wcol.as_ref(), 1.0, Par::Seq);
    let z = chol.solve_vec(&(0..r).map(|a| g[(a, 0)]).collect::<Vec<_>>());
    drop(wmat);
    let mut adjusted = data.r.clone();
    for (c, &za) in columns.iter().zip(&z) {
        for (x, f) in adjusted.iter_mut().zip(c) {
            *x -= za * f;
        }
    }
    // F̃ = F L_M⁻ᵀ: L_M F̃ᵀ = Fᵀ, one triangular solve over the transposed view
    let mut ft = Mat::<f64>::from_fn(n, r, |i, a| columns[a][i]);
    chol.l().solve_lower_triangular_in_place(ft.as_mut().transpose_mut());
    let tilde: Vec<Vec<f64>> = (0..r).map(|a| (0..n).map(|i| ft[(i, a)]).collect()).collect();
    let zz = z.iter().map(|v| v * v).sum();
    Ok(Solve { adjusted, zz, log_det_m: chol.log_det(), tilde })
}

/// log p(r) and (with `grad`) its gradient for C = B + F Fᵀ: one filter pass records the
/// gains, and every residual (r, the columns of F, r', F̃) runs the mean recursions only.
/// `store` receives the filtered moments of r' (what the smoother needs for the posterior
/// mean), from one more pass.
pub(crate) fn log_likelihood(
    model: &Model,
    data: &Data,
    noise: &filter::Noise,
    columns: &[Vec<f64>],
    grad: bool,
    store: Option<&mut Store>,
) -> Result<(f64, Vec<f64>, Solve)> {
    let mut tape = Tape::default();
    filter::filter(model, data, noise, grad, None, None, Some(&mut tape))?;
    let s = solve(model, data, &tape, columns)?;
    let (log_det_b, dlog_det_b) = tape.log_det();
    let (quad, mut g) = filter::replay(model, data, &tape, &s.adjusted, grad, Default::default());
    if grad {
        for (x, dl) in g.iter_mut().zip(&dlog_det_b) {
            *x -= 0.5 * dl;
        }
        for col in &s.tilde {
            let (_, ga) = filter::replay(model, data, &tape, col, true, Default::default());
            for (x, y) in g.iter_mut().zip(ga) {
                *x += y;
            }
        }
    }
    if let Some(st) = store {
        let adjusted = data.with_sorted_residuals(s.adjusted.clone());
        filter::filter(model, &adjusted, noise, false, Some(st), None, None)?;
    }
    let n = data.r.len() as f64;
    let lml_b = -0.5 * (n * LN_2PI + log_det_b + quad);
    let lml = lml_b - 0.5 * s.zz - 0.5 * s.log_det_m;
    if !lml.is_finite() {
        return Err(crate::error::Error::Numerical {
            what: "the low-rank log marginal likelihood is not finite".into(),
        });
    }
    Ok((lml, g, s))
}
