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
//! One evaluation is one filter pass (which records its gains on a [`Tape`]) and two replays of
//! the mean recursions alone, each over R + 1 residuals at once (the tape is read once per
//! replay, not once per residual), O(N R d²): exact, with no N × N matrix. The
//! posterior follows the same way: the mean is the smoother's for r' (K_qX C⁻¹r = K_qX B⁻¹r'),
//! and the latent covariance gains Σ_a μ_a μ_aᵀ with μ_a = K_qX B⁻¹ F̃ e_a (the smoother's mean
//! for the residual F̃ e_a).

use super::filter::{self, Data, Store, Tape, LN_2PI};
use super::sde::Model;
use crate::error::Result;
use crate::linalg::{Cholesky, JitterPolicy};
use faer::linalg::matmul::triangular::{self, BlockStructure};
use faer::{Accum, Mat, MatMut, MatRef, Par};

/// A residual and a factor of the low-rank term side by side, sorted like the observations
/// and stored row by row: N × (1 + R), column 0 the residual (r or r') and columns 1..=R the
/// factor (F or F̃). It is one [`filter::replay`]'s residuals as they are, every
/// observation's values together.
#[derive(Clone, Debug)]
pub(crate) struct Stacked {
    rows: Vec<f64>,
    rank: usize,
}

impl Stacked {
    /// `first` beside the factor whose columns are `columns` (R of length N).
    pub(crate) fn new(first: &[f64], columns: &[Vec<f64>]) -> Stacked {
        let rank = columns.len();
        let width = 1 + rank;
        let mut rows = vec![0.0; first.len() * width];
        for (o, &v) in rows.iter_mut().step_by(width).zip(first) {
            *o = v;
        }
        for (a, c) in columns.iter().enumerate() {
            for (o, &v) in rows.iter_mut().skip(1 + a).step_by(width).zip(c) {
                *o = v;
            }
        }
        Stacked { rows, rank }
    }
    /// R, the factor's columns.
    pub(crate) fn rank(&self) -> usize {
        self.rank
    }
    /// Column `a` of the factor.
    pub(crate) fn column(&self, a: usize) -> Vec<f64> {
        self.rows.iter().skip(1 + a).step_by(1 + self.rank).copied().collect()
    }
    /// The residual, column 0.
    fn first(&self) -> Vec<f64> {
        self.rows.iter().step_by(1 + self.rank).copied().collect()
    }
    fn len(&self) -> usize {
        self.rows.len() / (1 + self.rank)
    }
}

/// The Woodbury pieces at one θ.
pub(crate) struct Solve {
    /// r' = r − F z* beside F̃ = F L_M⁻ᵀ.
    pub adjusted: Stacked,
    /// z*ᵀ z*.
    pub zz: f64,
    /// log|M|.
    pub log_det_m: f64,
}

/// z*, r', log|M| and F̃ for r and F in `rf`, with the gains of `tape` (recorded at this θ).
pub(crate) fn solve(model: &Model, data: &Data, tape: &Tape, rf: &Stacked) -> Result<Solve> {
    let (n, r) = (rf.len(), rf.rank);
    let width = 1 + r;
    // [w, W] = L⁻¹[r, F] in one replay (row-major, as `rf`): M = I + WᵀW and Wᵀw by faer's
    // products on views of it
    let mut white = vec![0.0; n * width];
    filter::replay(
        model,
        data,
        tape,
        &rf.rows,
        width,
        false,
        filter::ReplayOut { innovations: Some(&mut white), filtered: None },
    );
    // the lower half of [w, W]ᵀ[w, W]: Wᵀw in its first column, WᵀW below it
    let both = MatRef::from_row_major_slice(&white, n, width);
    let mut gram = Mat::<f64>::zeros(width, width);
    triangular::matmul(
        gram.as_mut(),
        BlockStructure::TriangularLower,
        Accum::Replace,
        both.transpose(),
        BlockStructure::Rectangular,
        both,
        BlockStructure::Rectangular,
        1.0,
        Par::Seq,
    );
    let m =
        Mat::<f64>::from_fn(r, r, |a, b| f64::from(a == b) + gram[(1 + a.max(b), 1 + a.min(b))]);
    let chol = Cholesky::new(m.as_ref(), JitterPolicy::default(), "I + FᵀB⁻¹F")?;
    let g: Vec<f64> = (0..r).map(|a| gram[(1 + a, 0)]).collect();
    let z = chol.solve_vec(&g);
    drop(white);
    let mut out = rf.clone();
    for row in out.rows.chunks_exact_mut(width) {
        row[0] -= row[1..].iter().zip(&z).map(|(a, b)| a * b).sum::<f64>();
    }
    // F̃ᵀ = L_M⁻¹ Fᵀ in place: Fᵀ is the R × N column-major view of columns 1..=R
    if n > 0 && r > 0 {
        let ft = MatMut::from_column_major_slice_with_stride_mut(&mut out.rows[1..], r, n, width);
        chol.l().solve_lower_triangular_in_place(ft);
    }
    let zz = z.iter().map(|v| v * v).sum();
    Ok(Solve { adjusted: out, zz, log_det_m: chol.log_det() })
}

/// log p(r) and (with `grad`) its gradient for C = B + F Fᵀ: one filter pass records the
/// gains, and every residual (r, the columns of F, r', F̃) runs the mean recursions only.
/// `store` receives the filtered moments of r' (what the smoother needs for the posterior
/// mean), from one more pass.
pub(crate) fn log_likelihood(
    model: &Model,
    data: &Data,
    noise: &filter::Noise,
    rf: &Stacked,
    grad: bool,
    store: Option<&mut Store>,
) -> Result<(f64, Vec<f64>, Solve)> {
    let mut tape = Tape::default();
    // the tape's covariance sensitivities only: the replays below form the whole gradient
    let sensitivities =
        if grad { filter::Sensitivities::Covariances } else { filter::Sensitivities::None };
    filter::filter(model, data, noise, sensitivities, None, None, Some(&mut tape))?;
    let s = solve(model, data, &tape, rf)?;
    let (log_det_b, dlog_det_b) = tape.log_det();
    // r' and (for the gradient) the columns of F̃ in one replay: the data-fit gradient and
    // ½ Σ_a v_aᵀ ∂B v_a are both its summed mean-recursion gradient
    let adjusted = &s.adjusted;
    let replayed = if grad {
        filter::replay(model, data, &tape, &adjusted.rows, 1 + adjusted.rank, true, <_>::default())
    } else {
        filter::replay(model, data, &tape, &adjusted.first(), 1, false, <_>::default())
    };
    let quad = replayed.quad[0];
    let mut g = replayed.grad;
    for (x, dl) in g.iter_mut().zip(&dlog_det_b) {
        *x -= 0.5 * dl;
    }
    if let Some(st) = store {
        let adjusted = data.with_sorted_residuals(adjusted.first());
        filter::filter(model, &adjusted, noise, filter::Sensitivities::None, Some(st), None, None)?;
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
