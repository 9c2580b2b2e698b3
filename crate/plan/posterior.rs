//! The latent posterior over grid ∪ candidates in one of two factored forms, the greedy
//! rank-1 loop and the batch (prefix) evaluation of a given design (module docs of
//! [`crate::plan`] for the algebra).

use super::metric::Functional;
use crate::error::{Error, Result};
use crate::kernels::{kernel_matrix, kernel_matrix_symmetric, Kernel};
use crate::linalg::{check_dense, Cholesky, JitterPolicy};
use crate::points::Points;
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, Par};

/// Σ(a, b) = k(a, b) − v_aᵀ v_b (dense: v = L⁻¹ k(X, ·) of the existing design X), or
/// Σ(a, b) = φ_aᵀ W φ_b (features: W the posterior weight covariance).
pub(crate) enum Repr {
    Dense {
        kernel: Box<dyn Kernel>,
        /// n0 × G
        vg: Mat<f64>,
        /// n0 × C
        vc: Mat<f64>,
    },
    Feature {
        /// G × K
        phi_g: Mat<f64>,
        /// C × K
        phi_c: Mat<f64>,
        /// K × K
        w: Mat<f64>,
    },
}

/// The posterior on the grid and the candidates, and the noise of a new measurement.
pub(crate) struct Problem<'a> {
    pub grid: &'a Points,
    pub cand: &'a Points,
    pub repr: Repr,
    /// σ² of one added measurement.
    pub noise: f64,
    /// σn² the spectral metrics may add to the grid covariance (uncertaintyPsd's includeNoise).
    pub grid_noise: f64,
}

impl Repr {
    /// Dense form: L = chol(K(X, X) + Σ_noise), v = L⁻¹ k(X, ·).
    pub(crate) fn dense(
        kernel: Box<dyn Kernel>,
        existing: Option<(&Points, &crate::gp::Noise)>,
        grid: &Points,
        cand: &Points,
    ) -> Result<Self> {
        let (vg, vc) = match existing.filter(|(x, _)| !x.is_empty()) {
            None => (Mat::zeros(0, grid.len()), Mat::zeros(0, cand.len())),
            Some((x, noise)) => {
                check_dense(
                    "the existing design × (grid + candidates)",
                    x.len(),
                    grid.len() + cand.len(),
                    1,
                )?;
                let mut k = kernel_matrix_symmetric(kernel.as_ref(), x);
                noise.add_to(&mut k);
                let chol = Cholesky::new(
                    k.as_ref(),
                    JitterPolicy::default(),
                    "K(existing, existing) + noise",
                )?;
                let mut vg = kernel_matrix(kernel.as_ref(), x, grid);
                chol.solve_lower_in_place(&mut vg);
                let mut vc = kernel_matrix(kernel.as_ref(), x, cand);
                chol.solve_lower_in_place(&mut vc);
                (vg, vc)
            }
        };
        Ok(Repr::Dense { kernel, vg, vc })
    }

    /// Number of feature weights (features form only).
    pub(crate) fn features(&self) -> Option<usize> {
        match self {
            Repr::Dense { .. } => None,
            Repr::Feature { w, .. } => Some(w.nrows()),
        }
    }
}

/// W = E (I + E ΦᵀΦ E/σ²)⁻¹ E with E = diag(√λ): the weight posterior after the existing
/// points X with noise σ² (the prior Λ when there are none).
pub(crate) fn weight_posterior(lambda: &[f64], phi_x: &Mat<f64>, s2: f64) -> Result<Mat<f64>> {
    let k = lambda.len();
    let e: Vec<f64> = lambda.iter().map(|l| l.max(0.0).sqrt()).collect();
    if phi_x.nrows() == 0 {
        return Ok(Mat::from_fn(k, k, |i, j| if i == j { lambda[i] } else { 0.0 }));
    }
    if s2.is_nan() || s2 <= 0.0 {
        return Err(Error::field(
            "noise",
            "a noise variance > 0 for the feature-space plan with existing points",
        ));
    }
    let mut g = Mat::<f64>::zeros(k, k);
    matmul(g.as_mut(), Accum::Replace, phi_x.transpose(), phi_x.as_ref(), 1.0, Par::Seq);
    let a = Mat::from_fn(k, k, |i, j| (i == j) as u8 as f64 + e[i] * g[(i, j)] * e[j] / s2);
    let chol = Cholesky::new(a.as_ref(), JitterPolicy::default(), "the weight precision")?;
    let inv = chol.inverse();
    Ok(Mat::from_fn(k, k, |i, j| e[i] * 0.5 * (inv[(i, j)] + inv[(j, i)]) * e[j]))
}

impl Problem<'_> {
    pub(super) fn g(&self) -> usize {
        self.grid.len()
    }
    pub(super) fn c(&self) -> usize {
        self.cand.len()
    }

    /// Latent variance at every grid point.
    pub(crate) fn grid_var(&self) -> Vec<f64> {
        match &self.repr {
            Repr::Dense { kernel, vg, .. } => (0..self.g())
                .map(|i| {
                    let r = self.grid.row(i);
                    kernel.eval(r, r, true) - vg.col(i).iter().map(|v| v * v).sum::<f64>()
                })
                .collect(),
            Repr::Feature { phi_g, w, .. } => quad_rows(phi_g, w),
        }
    }

    /// Latent variance at every candidate.
    pub(crate) fn cand_var(&self) -> Vec<f64> {
        match &self.repr {
            Repr::Dense { kernel, vc, .. } => (0..self.c())
                .map(|i| {
                    let r = self.cand.row(i);
                    kernel.eval(r, r, true) - vc.col(i).iter().map(|v| v * v).sum::<f64>()
                })
                .collect(),
            Repr::Feature { phi_c, w, .. } => quad_rows(phi_c, w),
        }
    }

    /// Row-major G × G latent covariance of the grid.
    pub(crate) fn grid_cov(&self) -> Result<Vec<f64>> {
        let g = self.g();
        check_dense("the grid covariance", g, g, 2)?;
        let m = match &self.repr {
            Repr::Dense { kernel, vg, .. } => {
                let mut k = kernel_matrix_symmetric(kernel.as_ref(), self.grid);
                if vg.nrows() > 0 {
                    matmul(k.as_mut(), Accum::Add, vg.transpose(), vg.as_ref(), -1.0, Par::Seq);
                }
                k
            }
            Repr::Feature { phi_g, w, .. } => {
                let mut pw = Mat::<f64>::zeros(g, w.ncols());
                matmul(pw.as_mut(), Accum::Replace, phi_g.as_ref(), w.as_ref(), 1.0, Par::Seq);
                let mut c = Mat::<f64>::zeros(g, g);
                matmul(c.as_mut(), Accum::Replace, pw.as_ref(), phi_g.transpose(), 1.0, Par::Seq);
                c
            }
        };
        Ok((0..g * g).map(|i| 0.5 * (m[(i / g, i % g)] + m[(i % g, i / g)])).collect())
    }

    /// Σ(grid, p) for candidate p.
    fn cross_col(&self, p: usize) -> Vec<f64> {
        match &self.repr {
            Repr::Dense { kernel, vg, vc } => {
                let b = self.cand.row(p);
                let vp = vc.col(p);
                (0..self.g())
                    .map(|i| {
                        let v: f64 = vg.col(i).iter().zip(vp.iter()).map(|(a, b)| a * b).sum();
                        kernel.eval(self.grid.row(i), b, false) - v
                    })
                    .collect()
            }
            Repr::Feature { phi_g, phi_c, w } => {
                let u = mat_vec(w, &row(phi_c, p));
                (0..self.g()).map(|i| dot(&row(phi_g, i), &u)).collect()
            }
        }
    }

    /// Σ(q, p) between candidates.
    fn cand_cov(&self, q: usize, p: usize) -> f64 {
        match &self.repr {
            Repr::Dense { kernel, vc, .. } => {
                let v: f64 = vc.col(q).iter().zip(vc.col(p).iter()).map(|(a, b)| a * b).sum();
                kernel.eval(self.cand.row(q), self.cand.row(p), q == p) - v
            }
            Repr::Feature { phi_c, w, .. } => dot(&row(phi_c, q), &mat_vec(w, &row(phi_c, p))),
        }
    }

    /// m(Σ) of the current posterior (before any added point).
    pub(crate) fn initial(&self, f: &Functional) -> Result<(f64, Vec<f64>)> {
        let var = self.grid_var();
        let m = match f {
            Functional::Mean { g } => var.iter().sum::<f64>() / *g as f64,
            Functional::Max => var.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
            Functional::Spectral(s) => s.value_of(self.grid_cov()?, self.g(), self.grid_noise)?,
        };
        Ok((m, var))
    }

    /// The metric after each prefix of `order` (length order.len() + 1) from `start` (the
    /// [`initial`](Self::initial) state), by the blocked
    /// update Σ' = Σ − (Σ_gP L⁻ᵀ)(L⁻¹ Σ_Pg), L = chol(Σ_PP + σ²I), grown one column at a time.
    pub(crate) fn curve(
        &self,
        f: &Functional,
        order: &[usize],
        start: &(f64, Vec<f64>),
    ) -> Result<Vec<f64>> {
        let (mut m, mut var) = start.clone();
        let g = self.g();
        let b = f.rows(g);
        let mut out = vec![f.report(m)];
        let mut lrows: Vec<Vec<f64>> = Vec::with_capacity(order.len());
        let mut wcols: Vec<Vec<f64>> = Vec::with_capacity(order.len());
        let mut buf = Vec::new();
        for (n, &p) in order.iter().enumerate() {
            let mut l = vec![0.0; n + 1];
            for j in 0..n {
                let mut v = self.cand_cov(order[j], p);
                for i in 0..j {
                    v -= lrows[j][i] * l[i];
                }
                l[j] = v / lrows[j][j];
            }
            let d = self.cand_cov(p, p) + self.noise - l[..n].iter().map(|v| v * v).sum::<f64>();
            l[n] = if d > 0.0 { d.sqrt() } else { 0.0 };
            let mut a = vec![0.0; b];
            f.apply(&self.cross_col(p), &mut a, &mut buf);
            if l[n] > 0.0 {
                for j in 0..n {
                    let c = l[j];
                    a.iter_mut().zip(&wcols[j]).for_each(|(x, w)| *x -= c * w);
                }
                a.iter_mut().for_each(|x| *x /= l[n]);
            } else {
                a.iter_mut().for_each(|x| *x = 0.0);
            }
            match f {
                Functional::Max => {
                    var.iter_mut().zip(&a).for_each(|(v, w)| *v -= w * w);
                    m = var.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
                }
                _ => m -= a.iter().map(|x| x * x).sum::<f64>(),
            }
            out.push(f.report(m));
            lrows.push(l);
            wcols.push(a);
        }
        Ok(out)
    }
}

/// x ← x − t·r
pub(super) fn axpy(x: &mut [f64], r: &[f64], t: f64) {
    x.iter_mut().zip(r).for_each(|(a, b)| *a -= b * t);
}

/// Σ a_i b_i with eight partial sums (the compiler may not reorder a float reduction).
pub(super) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0; 8];
    let (ha, ta) = a.split_at(n / 8 * 8);
    let (hb, tb) = b.split_at(n / 8 * 8);
    for (x, y) in ha.chunks_exact(8).zip(hb.chunks_exact(8)) {
        for k in 0..8 {
            acc[k] += x[k] * y[k];
        }
    }
    let mut s = ((acc[0] + acc[4]) + (acc[1] + acc[5])) + ((acc[2] + acc[6]) + (acc[3] + acc[7]));
    for (x, y) in ta.iter().zip(tb) {
        s += x * y;
    }
    s
}

pub(super) fn row(m: &Mat<f64>, i: usize) -> Vec<f64> {
    (0..m.ncols()).map(|j| m[(i, j)]).collect()
}

fn mat_vec(m: &Mat<f64>, v: &[f64]) -> Vec<f64> {
    (0..m.nrows()).map(|i| (0..m.ncols()).map(|j| m[(i, j)] * v[j]).sum()).collect()
}

/// diag(Φ W Φᵀ).
fn quad_rows(phi: &Mat<f64>, w: &Mat<f64>) -> Vec<f64> {
    let mut pw = Mat::<f64>::zeros(phi.nrows(), w.ncols());
    matmul(pw.as_mut(), Accum::Replace, phi.as_ref(), w.as_ref(), 1.0, Par::Seq);
    (0..phi.nrows()).map(|i| (0..w.ncols()).map(|j| pw[(i, j)] * phi[(i, j)]).sum()).collect()
}

/// Pivoted Cholesky of the kernel over the rows of `sets` (one after another): K ≈ L Lᵀ
/// (N × r), stopping when the largest residual variance is below `tol` times the largest
/// prior variance. The residual K − L Lᵀ is positive semi-definite with that diagonal, so
/// every variance of the truncated posterior is within tol·max k(x, x) of the exact one.
/// `None` when more than `max_rank` columns would be needed (then the exact dense form).
pub(crate) fn pivoted_cholesky(
    kernel: &dyn Kernel,
    sets: &[&Points],
    tol: f64,
    max_rank: usize,
) -> Option<Vec<Mat<f64>>> {
    let rows: Vec<&[f64]> = sets.iter().flat_map(|p| (0..p.len()).map(move |i| p.row(i))).collect();
    let n = rows.len();
    let mut d: Vec<f64> = rows.iter().map(|r| kernel.eval(r, r, true)).collect();
    let scale = d.iter().cloned().fold(0.0, f64::max);
    if scale.is_nan() || scale <= 0.0 || !scale.is_finite() {
        return None;
    }
    let cap = max_rank.min(n);
    // row-major N × cap
    let mut l = vec![0.0; n * cap];
    let mut r = 0;
    loop {
        let (p, dp) =
            d.iter()
                .enumerate()
                .fold((0, f64::NEG_INFINITY), |a, (i, &v)| if v > a.1 { (i, v) } else { a });
        if dp <= tol * scale {
            break;
        }
        if r == cap {
            return None;
        }
        let lp = dp.sqrt();
        let prow: Vec<f64> = l[p * cap..p * cap + r].to_vec();
        for i in 0..n {
            let v = if i == p {
                lp
            } else {
                (kernel.eval(rows[i], rows[p], false) - dot(&l[i * cap..i * cap + r], &prow)) / lp
            };
            l[i * cap + r] = v;
            d[i] -= v * v;
        }
        d[p] = 0.0;
        r += 1;
    }
    let mut out = Vec::with_capacity(sets.len());
    let mut first = 0;
    for s in sets {
        out.push(Mat::from_fn(s.len(), r, |i, j| l[(first + i) * cap + j]));
        first += s.len();
    }
    Some(out)
}
