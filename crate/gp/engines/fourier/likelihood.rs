//! The Fourier engine's likelihood in feature space: the θ-independent Gram pieces GᵀG, Gᵀr,
//! rᵀr of G = [Φ F], and at each θ the Woodbury form of the LML and its gradient (A = I + E GᵀG
//! E/σ², see the module above), with the posterior weights it leaves.

use super::{basis, FourierBasis};
use crate::error::{Error, Result};
use crate::points::Points;
use faer::linalg::matmul::matmul;
use faer::linalg::solvers::DenseSolveCore;
use faer::{Accum, Mat, Par, Side};

const LN_2PI: f64 = 1.837_877_066_409_345_5;

/// The θ-independent precomputation.
#[derive(Clone, Debug)]
pub(super) struct Gram {
    /// GᵀG (K × K)
    pub(super) gtg: Mat<f64>,
    /// Gᵀ r
    pub(super) gtr: Vec<f64>,
    pub(super) rtr: f64,
    pub(super) n: usize,
    pub(super) m: usize,
}

/// The factorised posterior at one θ.
#[derive(Clone, Debug)]
pub(super) struct Evaluation {
    pub(super) lml: f64,
    pub(super) grad: Vec<f64>,
    /// √λ per Φ column
    pub(super) e: Vec<f64>,
    /// v = A⁻¹ g
    pub(super) v: Vec<f64>,
    /// Cholesky factor of A (A⁻¹ is formed only where the posterior covariance is needed)
    pub(super) llt: faer::linalg::solvers::Llt<f64>,
    /// L⁻¹ when the gradient needed it (then A⁻¹ = L⁻ᵀ L⁻¹ needs no second inversion)
    pub(super) l_inv: Option<Mat<f64>>,
    pub(super) s: f64,
}

/// GᵀG, Gᵀr and rᵀr for G = [Φ F] at the points `x` (rows of F in `low_rank_rows`): the ΦᵀΦ
/// block and Φᵀr from the basis (by its frequency lattice when it has one: then Φ is formed
/// only for the blocks with F), the blocks with F by matmul. `phi` is Φ at `x` when the caller
/// has it already.
pub(super) fn gram(
    basis: &FourierBasis,
    x: &Points,
    phi: Option<&Mat<f64>>,
    low_rank_rows: Option<&Mat<f64>>,
    r: &[f64],
) -> Gram {
    let n = x.len();
    let m = basis.n_columns();
    let rr = low_rank_rows.map_or(0, |f| f.ncols());
    let k = m + rr;
    // Φ itself is needed for the F blocks and on the lattice-free path.
    let formed;
    let phi = match phi {
        Some(p) => Some(p),
        None if low_rank_rows.is_some() || !basis.has_lattice() => {
            formed = basis.features(x.data(), n);
            Some(&formed)
        }
        None => None,
    };
    let mut gtg = Mat::<f64>::zeros(k, k);
    match (basis.has_lattice(), phi) {
        (false, Some(p)) => gtg.as_mut().submatrix_mut(0, 0, m, m).copy_from(basis::gram_direct(p)),
        _ => gtg.as_mut().submatrix_mut(0, 0, m, m).copy_from(basis.gram(x.data(), n)),
    }
    let mut gtr = match phi {
        Some(p) => basis::project_direct(p, r),
        None => basis.project(x.data(), n, r, || basis.features(x.data(), n)),
    };
    if let (Some(f), Some(phi)) = (low_rank_rows, phi) {
        matmul(
            gtg.as_mut().submatrix_mut(m, 0, rr, m),
            Accum::Replace,
            f.transpose(),
            phi.as_ref(),
            1.0,
            Par::Seq,
        );
        matmul(
            gtg.as_mut().submatrix_mut(m, m, rr, rr),
            Accum::Replace,
            f.transpose(),
            f.as_ref(),
            1.0,
            Par::Seq,
        );
        for i in 0..rr {
            for j in 0..m {
                gtg[(j, m + i)] = gtg[(m + i, j)];
            }
        }
        gtr.extend((0..rr).map(|j| (0..n).map(|i| f[(i, j)] * r[i]).sum::<f64>()));
    }
    Gram { gtg, gtr, rtr: r.iter().map(|v| v * v).sum(), n, m }
}

/// LML and gradient (kernel theta, then ln σ² when `noise_free`) at column variances λ.
pub(super) fn evaluate(
    gram: &Gram,
    lam: &[f64],
    dlam: &[Vec<f64>],
    s: f64,
    noise_free: bool,
) -> Result<Evaluation> {
    let k = gram.gtg.nrows();
    let m = gram.m;
    let n = gram.n as f64;
    if !(s.is_finite() && s > 0.0) {
        return Err(Error::field(
            "noise.variance",
            "a finite variance > 0 (the structured engine needs σ² > 0)",
        ));
    }
    let e: Vec<f64> = lam.iter().map(|l| l.max(0.0).sqrt()).collect();
    let ek = |i: usize| if i < m { e[i] } else { 1.0 };
    let a = Mat::from_fn(k, k, |i, j| {
        ek(i) * gram.gtg[(i, j)] * ek(j) / s + if i == j { 1.0 } else { 0.0 }
    });
    let llt = a.llt(Side::Lower).map_err(|_| Error::NotPositiveDefinite {
        what: "I + E GᵀG E / σ² (structured GP)".into(),
        max_jitter: 0.0,
    })?;
    let g: Vec<f64> = (0..k).map(|i| ek(i) * gram.gtr[i]).collect();
    let mut vm = Mat::from_fn(k, 1, |i, _| g[i]);
    faer::linalg::solvers::Solve::solve_in_place(&llt, vm.as_mut());
    let v: Vec<f64> = (0..k).map(|i| vm[(i, 0)]).collect();
    let l = llt.L();
    let log_det_a = 2.0 * (0..k).map(|i| l[(i, i)].ln()).sum::<f64>();
    let gv: f64 = g.iter().zip(&v).map(|(a, b)| a * b).sum();
    let fit = (gram.rtr - gv / s) / s;
    let lml = -0.5 * fit - 0.5 * (n * s.ln() + log_det_a) - 0.5 * n * LN_2PI;
    if !lml.is_finite() {
        return Err(Error::Numerical {
            what: "the structured log marginal likelihood is not finite".into(),
        });
    }
    // The gradient needs only diag(A⁻¹) (and its trace): with Z = L⁻¹, (A⁻¹)_ii = Σ_r Z_ri²,
    // a triangular inverse (K³/6) instead of the full inverse (K³/2) per evaluation.
    let n_theta = dlam.len();
    let mut diag_inv = vec![0.0; k];
    let mut l_inv = None;
    if n_theta > 0 || noise_free {
        let mut z = Mat::<f64>::zeros(k, k);
        faer::linalg::triangular_inverse::invert_lower_triangular(
            z.as_mut(),
            l,
            faer::get_global_parallelism(),
        );
        for (i, d) in diag_inv.iter_mut().enumerate() {
            *d = (i..k).map(|r| z[(r, i)] * z[(r, i)]).sum();
        }
        l_inv = Some(z);
    }
    let mut grad = vec![0.0; n_theta + noise_free as usize];
    for col in 0..m {
        if lam[col] <= 1e-300 {
            continue;
        }
        let d_ln = 0.5 * v[col] * v[col] / (s * s) - 0.5 * (1.0 - diag_inv[col]);
        let per_lambda = d_ln / lam[col];
        for (t, d) in dlam.iter().enumerate() {
            grad[t] += per_lambda * d[col];
        }
    }
    if noise_free {
        // vᵀ(A − I)v = vᵀg − vᵀv
        let vv: f64 = v.iter().map(|x| x * x).sum();
        let ata = (gram.rtr - 2.0 * gv / s + (gv - vv) / s) / (s * s);
        let tr_a_inv: f64 = diag_inv.iter().sum();
        let tr_c_inv = (n - k as f64 + tr_a_inv) / s;
        grad[n_theta] = 0.5 * s * ata - 0.5 * s * tr_c_inv;
    }
    Ok(Evaluation { lml, grad, e, v, llt, l_inv, s })
}

/// Posterior weight covariance E (A⁻¹)_ΦΦ E (M × M), from L⁻¹ when the evaluation kept it:
/// (A⁻¹)_ΦΦ = (L⁻¹)_{:,Φ}ᵀ (L⁻¹)_{:,Φ}.
pub(super) fn posterior_weight_covariance(eval: &Evaluation, m: usize) -> Mat<f64> {
    let a_inv_phi = match &eval.l_inv {
        Some(z) => {
            use faer::linalg::matmul::triangular::{matmul as tri_matmul, BlockStructure};
            let k = z.nrows();
            let mut full = Mat::<f64>::zeros(k, k);
            tri_matmul(
                full.as_mut(),
                BlockStructure::TriangularLower,
                Accum::Replace,
                z.transpose(),
                BlockStructure::TriangularUpper,
                z.as_ref(),
                BlockStructure::TriangularLower,
                1.0,
                faer::get_global_parallelism(),
            );
            Mat::from_fn(m, m, |i, j| if i >= j { full[(i, j)] } else { full[(j, i)] })
        }
        None => eval.llt.inverse().as_ref().submatrix(0, 0, m, m).to_owned(),
    };
    Mat::from_fn(m, m, |i, j| eval.e[i] * a_inv_phi[(i, j)] * eval.e[j])
}

/// Posterior mean weights E v / σ² of the Φ columns.
pub(super) fn posterior_weights(eval: &Evaluation, m: usize) -> Vec<f64> {
    (0..m).map(|c| eval.e[c] * eval.v[c] / eval.s).collect()
}
