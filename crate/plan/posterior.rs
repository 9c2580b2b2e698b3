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
    fn g(&self) -> usize {
        self.grid.len()
    }
    fn c(&self) -> usize {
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

    /// Greedy selection: at every step the candidate whose rank-1 update lowers m most, until
    /// `max_points` are chosen or the reported value reaches `target`. Returns the chosen
    /// indices and the curve (length chosen + 1).
    pub(crate) fn greedy(
        &self,
        f: &Functional,
        max_points: usize,
        target: Option<f64>,
    ) -> Result<(Vec<usize>, Vec<f64>)> {
        let (g, c) = (self.g(), self.c());
        let (mut m, mut var) = self.initial(f)?;
        let mut curve = vec![f.report(m)];
        let steps = max_points.min(c);
        if steps == 0 || target.is_some_and(|t| curve[0] <= t) {
            return Ok((vec![], curve));
        }
        let is_max = matches!(f, Functional::Max);
        if let (true, Repr::Feature { phi_g, phi_c, w }) = (is_max, &self.repr) {
            let (picks, rest) = self.greedy_max_features(phi_g, phi_c, w, steps, target, &var)?;
            curve.extend(rest);
            return Ok((picks, curve));
        }
        let bilinear = !is_max && matches!(self.repr, Repr::Feature { .. });
        // rep: per candidate its factor column (dense: v_c, growing by one row per step;
        // features: u_c = W φ_c). store: per candidate Aᵀ Σ_gc (norm form), Q u_c (bilinear
        // form) or Σ_gc (maxStd).
        let (rep_len, b) = match &self.repr {
            Repr::Dense { vc, .. } => (vc.nrows() + steps, if is_max { g } else { f.rows(g) }),
            Repr::Feature { w, .. } => (w.nrows(), w.nrows()),
        };
        check_dense("the plan's per-candidate state", c, rep_len + b, 1)?;
        let mut rep = vec![0.0; c * rep_len];
        let mut store = vec![0.0; c * b];
        let d0 = self.cand_var();
        let mut d = d0.clone();
        let mut nrep = 0;
        let mut buf = Vec::new();
        match &self.repr {
            Repr::Dense { kernel, vg, vc } => {
                nrep = vc.nrows();
                for j in 0..c {
                    rep[j * rep_len..j * rep_len + nrep].copy_from_slice(vc.col_as_slice(j));
                }
                check_dense("the grid × candidates covariance", g, c, 1)?;
                let mut cross = kernel_matrix(kernel.as_ref(), self.grid, self.cand);
                if nrep > 0 {
                    matmul(cross.as_mut(), Accum::Add, vg.transpose(), vc.as_ref(), -1.0, Par::Seq);
                }
                for j in 0..c {
                    let out = &mut store[j * b..(j + 1) * b];
                    if is_max {
                        out.copy_from_slice(cross.col_as_slice(j));
                    } else {
                        f.apply(cross.col_as_slice(j), out, &mut buf);
                    }
                }
            }
            Repr::Feature { phi_g, phi_c, w } => {
                let k = w.nrows();
                // U = Φ_c W (row j = u_jᵀ, W symmetric)
                let mut u = Mat::<f64>::zeros(c, k);
                matmul(u.as_mut(), Accum::Replace, phi_c.as_ref(), w.as_ref(), 1.0, Par::Seq);
                for j in 0..c {
                    for i in 0..k {
                        rep[j * rep_len + i] = u[(j, i)];
                    }
                }
                // Q = (AᵀΦ_g)ᵀ(AᵀΦ_g), T = U Q
                let rows = f.rows(g);
                let mut ma = Mat::<f64>::zeros(rows, k);
                let mut col = vec![0.0; g];
                let mut out = vec![0.0; rows];
                for i in 0..k {
                    col.iter_mut().enumerate().for_each(|(r, v)| *v = phi_g[(r, i)]);
                    f.apply(&col, &mut out, &mut buf);
                    out.iter().enumerate().for_each(|(r, v)| ma[(r, i)] = *v);
                }
                let mut q = Mat::<f64>::zeros(k, k);
                matmul(q.as_mut(), Accum::Replace, ma.transpose(), ma.as_ref(), 1.0, Par::Seq);
                let mut t = Mat::<f64>::zeros(c, k);
                matmul(t.as_mut(), Accum::Replace, u.as_ref(), q.as_ref(), 1.0, Par::Seq);
                for j in 0..c {
                    for i in 0..k {
                        store[j * b + i] = t[(j, i)];
                    }
                }
            }
        }
        let s2 = self.noise;
        let kind = if is_max {
            Score::Max
        } else if bilinear {
            Score::Bilinear
        } else {
            Score::Norm
        };
        let mut gain: Vec<(f64, f64)> = (0..c)
            .map(|j| {
                let (rep_c, store_c) =
                    (&rep[j * rep_len..(j + 1) * rep_len], &store[j * b..(j + 1) * b]);
                score(kind, rep_c, store_c, d[j] + s2, &var)
            })
            .collect();
        let mut chosen = vec![false; c];
        let mut picks = Vec::with_capacity(steps);
        let mut rstar = vec![0.0; rep_len];
        let mut sstar = vec![0.0; b];
        for _ in 0..steps {
            let Some(cs) = best(&gain, &chosen) else { break };
            let delta = d[cs].max(0.0) + s2;
            if delta.is_nan() || delta <= 0.0 {
                break;
            }
            chosen[cs] = true;
            picks.push(cs);
            rstar.copy_from_slice(&rep[cs * rep_len..(cs + 1) * rep_len]);
            sstar.copy_from_slice(&store[cs * b..(cs + 1) * b]);
            if is_max {
                var.iter_mut().zip(&sstar).for_each(|(v, s)| *v -= s * s / delta);
                m = var.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
            } else {
                m -= gain[cs].0;
            }
            curve.push(f.report(m));
            let phistar = match &self.repr {
                Repr::Feature { phi_c, .. } => row(phi_c, cs),
                Repr::Dense { .. } => vec![],
            };
            let sq = delta.sqrt();
            let (var, rstar, sstar, chosen) = (&var, &rstar, &sstar, &chosen);
            let column = |j: usize, rep_c: &mut [f64], store_c: &mut [f64], dj: &mut f64| {
                let s = match &self.repr {
                    Repr::Dense { kernel, .. } => {
                        let v = dot(&rstar[..nrep], &rep_c[..nrep]);
                        let s = kernel.eval(self.cand.row(cs), self.cand.row(j), j == cs) - v;
                        rep_c[nrep] = s / sq;
                        s
                    }
                    Repr::Feature { .. } => {
                        let s = dot(&phistar, rep_c);
                        axpy(rep_c, rstar, s / delta);
                        s
                    }
                };
                *dj -= s * s / delta;
                axpy(store_c, sstar, s / delta);
                if chosen[j] {
                    (f64::NEG_INFINITY, 0.0)
                } else {
                    score(kind, rep_c, store_c, dj.max(0.0) + s2, var)
                }
            };
            #[cfg(not(target_arch = "wasm32"))]
            {
                use rayon::prelude::*;
                rep.par_chunks_mut(rep_len)
                    .zip(store.par_chunks_mut(b))
                    .zip(d.par_iter_mut())
                    .zip(gain.par_iter_mut())
                    .enumerate()
                    .with_min_len(64)
                    .for_each(|(j, (((rep_c, store_c), dj), gj))| {
                        *gj = column(j, rep_c, store_c, dj)
                    });
            }
            #[cfg(target_arch = "wasm32")]
            for (j, (((rep_c, store_c), dj), gj)) in rep
                .chunks_mut(rep_len)
                .zip(store.chunks_mut(b))
                .zip(d.iter_mut())
                .zip(gain.iter_mut())
                .enumerate()
            {
                *gj = column(j, rep_c, store_c, dj);
            }
            if matches!(self.repr, Repr::Dense { .. }) {
                nrep += 1;
            }
            if target.is_some_and(|t| f.report(m) <= t) {
                break;
            }
        }
        Ok((picks, curve))
    }
}

/// Per-candidate state of the pruned maxStd greedy (feature form).
struct MaxCand {
    /// u_c = W φ_c (K)
    u: Vec<f64>,
    /// t_c = Q u_c with Q = Φ_gᵀ Φ_g (K): Σ_g Σ_gc² = u_cᵀ t_c
    t: Vec<f64>,
    /// Σ_cc
    d: f64,
    /// Accumulated size of the rounding in t_c's updates (module docs: the S bound's margin).
    err: f64,
    /// Grid point of the maximum at the candidate's last exact evaluation.
    witness: usize,
    /// Upper bound on the primary gain −max_g(var_g − Σ_gc²/den).
    upper: f64,
    /// Upper bound on the secondary gain Σ_g Σ_gc²/den.
    upper_s: f64,
}

/// The exact evaluations of one step: gains, which were evaluated, the argmax points found.
struct Eval<'a> {
    gain: &'a mut [(f64, f64)],
    done: &'a mut [bool],
    found: &'a mut Vec<usize>,
    is_found: &'a mut [bool],
}

/// Grid points a step may add to the shared bound set after evaluations (each costs one
/// K-dot per candidate).
const MAX_REFINEMENTS: usize = 16;

/// Relative safety factor of the secondary gain's bound (≫ K·ε for any feature count used).
const S_BOUND_SLACK: f64 = 1e-9;

impl Problem<'_> {
    /// Greedy maxStd on the feature form without the G × C pass per step: Σ_gc = φ_gᵀ u_c is
    /// computed (by [`dot`], always the same way) only for the candidates that could win.
    ///
    /// Exactness. A candidate's primary gain is −M_c with M_c = max_g(var_g − Σ_gc²/den_c).
    /// For any grid subset S, −max_{g∈S}(…) ≥ −M_c, evaluated with the very same floating-
    /// point operations as the full score, so it is an upper bound on the computed gain, not
    /// only on the exact one. S = the grid maximum of var, the argmax points found by the
    /// previous step's exact evaluations (the competing maxima) and the candidate's own
    /// witness (where its maximum was at its last evaluation). The secondary gain (the
    /// tie-break Σ_g Σ_gc²/den of [`best`]) is bounded by u_cᵀ t_c/den plus a margin of
    /// [`S_BOUND_SLACK`] times the sizes of the terms and of the accumulated rounding. Then:
    /// (1) candidates are evaluated exactly in decreasing primary bound until no unevaluated
    /// bound exceeds the best exact primary gain `top` (so `top` is the true top);
    /// (2) a candidate whose bound is below top − 1e-12|top| cannot enter the tie set of
    /// [`best`]; one whose secondary bound is below the best exact secondary of the tie set
    /// cannot win it; the others are evaluated, in decreasing secondary bound. [`best`] over
    /// the evaluated candidates is then [`best`] over all of them.
    fn greedy_max_features(
        &self,
        phi_g: &Mat<f64>,
        phi_c: &Mat<f64>,
        w: &Mat<f64>,
        steps: usize,
        target: Option<f64>,
        var0: &[f64],
    ) -> Result<(Vec<usize>, Vec<f64>)> {
        let (g, c, k) = (self.g(), self.c(), w.nrows());
        check_dense("the plan's per-candidate state", c, 2 * k, 1)?;
        check_dense("the grid features", g, k, 1)?;
        let mut var = var0.to_vec();
        // row-major Φ_g: Σ_gc = dot(φ_g, u_c)
        let pg: Vec<f64> =
            (0..g).flat_map(|i| (0..k).map(move |j| (i, j))).map(|(i, j)| phi_g[(i, j)]).collect();
        let prow = |i: usize| &pg[i * k..(i + 1) * k];
        let mut u = Mat::<f64>::zeros(c, k);
        matmul(u.as_mut(), Accum::Replace, phi_c.as_ref(), w.as_ref(), 1.0, Par::Seq);
        let mut q = Mat::<f64>::zeros(k, k);
        matmul(q.as_mut(), Accum::Replace, phi_g.transpose(), phi_g.as_ref(), 1.0, Par::Seq);
        let qnorm: f64 = (0..k).map(|i| q[(i, i)]).sum::<f64>().max(0.0);
        let gnorm = qnorm.sqrt();
        // T = Φ_c (W Q): only the secondary bound uses t, so its rounding need not match U Q
        let mut wq = Mat::<f64>::zeros(k, k);
        matmul(wq.as_mut(), Accum::Replace, w.as_ref(), q.as_ref(), 1.0, Par::Seq);
        let mut t = Mat::<f64>::zeros(c, k);
        matmul(t.as_mut(), Accum::Replace, phi_c.as_ref(), wq.as_ref(), 1.0, Par::Seq);
        // Σ_cc = φ_cᵀ u_c, summed as quad_rows does (the same bits as cand_var)
        let d0: Vec<f64> =
            (0..c).map(|i| (0..k).map(|j| u[(i, j)] * phi_c[(i, j)]).sum()).collect();
        let s2 = self.noise;
        let mut cands: Vec<MaxCand> = (0..c)
            .map(|j| MaxCand {
                u: row(&u, j),
                t: row(&t, j),
                d: d0[j],
                err: 0.0,
                witness: usize::MAX,
                upper: f64::INFINITY,
                upper_s: f64::INFINITY,
            })
            .collect();
        drop((u, t));
        let mut chosen = vec![false; c];
        let mut picks = Vec::with_capacity(steps);
        let mut curve = Vec::with_capacity(steps);
        let mut found: Vec<usize> = vec![];
        let mut is_found = vec![false; g];
        let mut col = vec![0.0; g];
        // The initial scores use den = d + σ² (without the clamp at 0), as the dense loop.
        let mut first = true;
        for _ in 0..steps {
            let top_var = argmax(&var);
            let mut shared: Vec<usize> = vec![top_var];
            for &p in &found {
                if !shared.contains(&p) && shared.len() < 16 {
                    shared.push(p);
                }
            }
            let (var_r, shared_r, chosen_r) = (&var, &shared, &chosen);
            let bound = |j: usize, mc: &mut MaxCand| {
                let den = if first { mc.d + s2 } else { mc.d.max(0.0) + s2 };
                if chosen_r[j] || den.is_nan() || den <= 0.0 {
                    mc.upper = f64::NEG_INFINITY;
                    mc.upper_s = f64::NEG_INFINITY;
                    return;
                }
                let inv = 1.0 / den;
                let mut mx = f64::NEG_INFINITY;
                let mut at = |p: usize| {
                    let x = dot(&pg[p * k..(p + 1) * k], &mc.u);
                    mx = mx.max(var_r[p] - x * x * inv);
                };
                shared_r.iter().for_each(|&p| at(p));
                if mc.witness != usize::MAX {
                    at(mc.witness);
                }
                mc.upper = -mx;
                let nu = dot(&mc.u, &mc.u).sqrt();
                let nt = dot(&mc.t, &mc.t).sqrt();
                let st = dot(&mc.u, &mc.t).max(0.0);
                let margin = S_BOUND_SLACK * (nu * (nt + mc.err) + nu * st.sqrt() * gnorm + st);
                mc.upper_s = (st + margin) * inv;
            };
            for_each_cand(&mut cands, &bound);
            // exact evaluations
            let mut gain = vec![(f64::NEG_INFINITY, 0.0); c];
            let mut done = vec![false; c];
            for &p in &found {
                is_found[p] = false;
            }
            found.clear();
            let mut ev = Eval {
                gain: &mut gain,
                done: &mut done,
                found: &mut found,
                is_found: &mut is_found,
            };
            let eval = |j: usize, mc: &mut MaxCand, col: &mut [f64], ev: &mut Eval| {
                let den = if first { mc.d + s2 } else { mc.d.max(0.0) + s2 };
                for (i, x) in col.iter_mut().enumerate() {
                    *x = dot(prow(i), &mc.u);
                }
                let sc = score(Score::Max, &[], col, den, &var);
                ev.gain[j] = sc;
                let inv = 1.0 / den;
                let m = -sc.0;
                let p = (0..g).find(|&i| var[i] - col[i] * col[i] * inv == m).unwrap_or(top_var);
                mc.witness = p;
                if !ev.is_found[p] {
                    ev.is_found[p] = true;
                    ev.found.push(p);
                }
                ev.done[j] = true;
            };
            let sort_desc = |v: &mut Vec<usize>, cands: &[MaxCand]| {
                v.sort_by(|&a, &b| cands[b].upper.total_cmp(&cands[a].upper))
            };
            let mut order: Vec<usize> =
                (0..c).filter(|&j| cands[j].upper > f64::NEG_INFINITY).collect();
            sort_desc(&mut order, &cands);
            let mut top = f64::NEG_INFINITY;
            // (1) the top exactly: evaluate in decreasing bound; a maximum found at a grid
            // point not yet in the shared set tightens every bound (one K-dot per candidate)
            let mut next = 0;
            let mut refinements = 0;
            while next < order.len() {
                let j = order[next];
                next += 1;
                if ev.done[j] {
                    continue;
                }
                if cands[j].upper <= top {
                    break;
                }
                eval(j, &mut cands[j], &mut col, &mut ev);
                top = top.max(ev.gain[j].0);
                let p = cands[j].witness;
                if refinements < MAX_REFINEMENTS && !shared.contains(&p) {
                    refinements += 1;
                    shared.push(p);
                    let var_r = &var;
                    let tighten = |_: usize, mc: &mut MaxCand| {
                        if mc.upper > f64::NEG_INFINITY {
                            let den = if first { mc.d + s2 } else { mc.d.max(0.0) + s2 };
                            let x = dot(&pg[p * k..(p + 1) * k], &mc.u);
                            mc.upper = mc.upper.min(-(var_r[p] - x * x * (1.0 / den)));
                        }
                    };
                    for_each_cand(&mut cands, &tighten);
                    order.retain(|&j| !ev.done[j]);
                    sort_desc(&mut order, &cands);
                    next = 0;
                }
            }
            if !top.is_finite() {
                break;
            }
            // (2) the tie set's best secondary
            let thr = top - 1e-12 * top.abs();
            let mut sb = (0..c)
                .filter(|&j| ev.done[j] && ev.gain[j].0 >= thr)
                .map(|j| ev.gain[j].1)
                .fold(f64::NEG_INFINITY, f64::max);
            let mut rest: Vec<usize> =
                order.iter().copied().filter(|&j| !ev.done[j] && cands[j].upper >= thr).collect();
            rest.sort_by(|&a, &b| cands[b].upper_s.total_cmp(&cands[a].upper_s));
            for &j in &rest {
                if cands[j].upper_s < sb {
                    break;
                }
                eval(j, &mut cands[j], &mut col, &mut ev);
                if ev.gain[j].0 >= thr {
                    sb = sb.max(ev.gain[j].1);
                }
            }
            first = false;
            let Some(cs) = best(&gain, &chosen) else { break };
            let delta = cands[cs].d.max(0.0) + s2;
            if delta.is_nan() || delta <= 0.0 {
                break;
            }
            chosen[cs] = true;
            picks.push(cs);
            let ustar = cands[cs].u.clone();
            let tstar = cands[cs].t.clone();
            for (i, v) in var.iter_mut().enumerate() {
                let s = dot(prow(i), &ustar);
                *v -= s * s / delta;
            }
            let m = var.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
            curve.push(m.max(0.0).sqrt());
            let phistar = row(phi_c, cs);
            let (nus, nts) = (dot(&ustar, &ustar).sqrt(), dot(&tstar, &tstar).sqrt());
            let update = |_: usize, mc: &mut MaxCand| {
                let s = dot(&phistar, &mc.u);
                let a = s / delta;
                let (nu, nt) = (dot(&mc.u, &mc.u).sqrt(), dot(&mc.t, &mc.t).sqrt());
                mc.err += qnorm * (nu + nus * a.abs()) + nts * a.abs() + nt;
                axpy(&mut mc.u, &ustar, a);
                axpy(&mut mc.t, &tstar, a);
                mc.d -= s * s / delta;
            };
            for_each_cand(&mut cands, &update);
            if target.is_some_and(|t| m.max(0.0).sqrt() <= t) {
                break;
            }
        }
        Ok((picks, curve))
    }
}

/// `f(j, state)` for every candidate, on all cores natively.
fn for_each_cand(cands: &mut [MaxCand], f: &(dyn Fn(usize, &mut MaxCand) + Sync)) {
    #[cfg(not(target_arch = "wasm32"))]
    {
        use rayon::prelude::*;
        cands.par_iter_mut().enumerate().with_min_len(64).for_each(|(j, mc)| f(j, mc));
    }
    #[cfg(target_arch = "wasm32")]
    cands.iter_mut().enumerate().for_each(|(j, mc)| f(j, mc));
}

/// Index of the largest value (the first of equal ones).
fn argmax(v: &[f64]) -> usize {
    let mut best = 0;
    for (i, x) in v.iter().enumerate() {
        if *x > v[best] {
            best = i;
        }
    }
    best
}

#[derive(Clone, Copy)]
enum Score {
    /// ‖Aᵀ Σ_gc‖² / den
    Norm,
    /// u_cᵀ Q u_c / den
    Bilinear,
    /// −max_g(var_g − Σ_gc²/den), ties broken by Σ_g Σ_gc²/den
    Max,
}

/// (primary, secondary) gain of one candidate; `den` = Σ_cc + σ².
fn score(kind: Score, rep_c: &[f64], store_c: &[f64], den: f64, var: &[f64]) -> (f64, f64) {
    if den.is_nan() || den <= 0.0 {
        return (f64::NEG_INFINITY, 0.0);
    }
    match kind {
        Score::Norm => (dot(store_c, store_c) / den, 0.0),
        Score::Bilinear => (dot(rep_c, store_c) / den, 0.0),
        Score::Max => {
            let inv = 1.0 / den;
            let mut mx = [f64::NEG_INFINITY; 4];
            let mut sq = [0.0; 4];
            let (a, ra) = store_c.split_at(store_c.len() / 4 * 4);
            let (v, rv) = var.split_at(a.len());
            for (x, y) in a.chunks_exact(4).zip(v.chunks_exact(4)) {
                for k in 0..4 {
                    let q = x[k] * x[k];
                    sq[k] += q;
                    mx[k] = mx[k].max(y[k] - q * inv);
                }
            }
            for (x, y) in ra.iter().zip(rv) {
                sq[0] += x * x;
                mx[0] = mx[0].max(y - x * x * inv);
            }
            let m = mx.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
            (-m, sq.iter().sum::<f64>() * inv)
        }
    }
}

/// The unchosen candidate with the largest primary gain; among those within 1e-12 (relative)
/// of it, the largest secondary gain (maxStd's plateaus of equal maxima).
fn best(gain: &[(f64, f64)], chosen: &[bool]) -> Option<usize> {
    let top = (0..gain.len())
        .filter(|&j| !chosen[j] && gain[j].0.is_finite())
        .map(|j| gain[j].0)
        .fold(f64::NEG_INFINITY, f64::max);
    if !top.is_finite() {
        return None;
    }
    let tol = 1e-12 * top.abs();
    (0..gain.len())
        .filter(|&j| !chosen[j] && gain[j].0 >= top - tol)
        .max_by(|&a, &b| gain[a].1.total_cmp(&gain[b].1).then(gain[a].0.total_cmp(&gain[b].0)))
}

/// x ← x − t·r
fn axpy(x: &mut [f64], r: &[f64], t: f64) {
    x.iter_mut().zip(r).for_each(|(a, b)| *a -= b * t);
}

/// Σ a_i b_i with eight partial sums (the compiler may not reorder a float reduction).
fn dot(a: &[f64], b: &[f64]) -> f64 {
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

fn row(m: &Mat<f64>, i: usize) -> Vec<f64> {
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
