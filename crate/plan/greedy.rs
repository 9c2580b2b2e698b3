//! The greedy selection on either factored form: at every step the candidate whose rank-1
//! update of the posterior lowers the metric most (module docs of [`crate::plan`]). Each
//! candidate keeps its factor column and what its score reads, so that a step costs one
//! update per candidate instead of a new posterior.

use super::metric::Functional;
use super::posterior::{axpy, dot, row, Problem, Repr};
use crate::error::Result;
use crate::kernels::kernel_matrix;
use crate::linalg::check_dense;
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, Par};

/// Per-candidate state of the greedy loop: one block of `rep_len` and one of `b` values per
/// candidate, and its Σ_cc.
struct Candidates {
    /// Per candidate its factor column (dense: v_c, growing by one row per step; features:
    /// u_c = W φ_c).
    rep: Vec<f64>,
    rep_len: usize,
    /// Per candidate Aᵀ Σ_gc (norm form), Q u_c (bilinear form) or Σ_gc (maxStd).
    store: Vec<f64>,
    b: usize,
    /// Rows of the dense factor columns filled so far.
    nrep: usize,
    /// Σ_cc of every candidate under the current posterior.
    d: Vec<f64>,
    /// How a candidate's gain is read from its state.
    kind: Score,
}

impl Candidates {
    fn rep(&self, j: usize) -> &[f64] {
        &self.rep[j * self.rep_len..(j + 1) * self.rep_len]
    }
    fn store(&self, j: usize) -> &[f64] {
        &self.store[j * self.b..(j + 1) * self.b]
    }
}

impl Problem<'_> {
    /// Greedy selection: at every step the candidate whose rank-1 update lowers m most, until
    /// `max_points` are chosen or the reported value reaches `target`. Returns the chosen
    /// indices and the curve (length chosen + 1).
    pub(crate) fn greedy(
        &self,
        f: &Functional,
        max_points: usize,
        target: Option<f64>,
    ) -> Result<(Vec<usize>, Vec<f64>)> {
        let c = self.c();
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
        let kind = if is_max {
            Score::Max
        } else if bilinear {
            Score::Bilinear
        } else {
            Score::Norm
        };
        let mut cands = self.candidates(f, steps, kind)?;
        let s2 = self.noise;
        let mut gain: Vec<(f64, f64)> = (0..c)
            .map(|j| score(kind, cands.rep(j), cands.store(j), cands.d[j] + s2, &var))
            .collect();
        let mut chosen = vec![false; c];
        let mut picks = Vec::with_capacity(steps);
        let mut rstar = vec![0.0; cands.rep_len];
        let mut sstar = vec![0.0; cands.b];
        for _ in 0..steps {
            let Some((cs, delta)) = next_pick(&gain, &chosen, |j| cands.d[j], s2) else { break };
            chosen[cs] = true;
            picks.push(cs);
            rstar.copy_from_slice(cands.rep(cs));
            sstar.copy_from_slice(cands.store(cs));
            if is_max {
                var.iter_mut().zip(&sstar).for_each(|(v, s)| *v -= s * s / delta);
                m = var.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
            } else {
                m -= gain[cs].0;
            }
            curve.push(f.report(m));
            self.rank_one(&mut cands, &mut gain, (cs, delta), (&rstar, &sstar), (&var, &chosen));
            if target.is_some_and(|t| f.report(m) <= t) {
                break;
            }
        }
        Ok((picks, curve))
    }

    /// The greedy's per-candidate state under the current posterior, for `steps` steps of
    /// scores of `kind`.
    fn candidates(&self, f: &Functional, steps: usize, kind: Score) -> Result<Candidates> {
        let (g, c) = (self.g(), self.c());
        let is_max = matches!(kind, Score::Max);
        let (rep_len, b) = match &self.repr {
            Repr::Dense { vc, .. } => (vc.nrows() + steps, if is_max { g } else { f.rows(g) }),
            Repr::Feature { w, .. } => (w.nrows(), w.nrows()),
        };
        check_dense("the plan's per-candidate state", c, rep_len + b, 1)?;
        let mut rep = vec![0.0; c * rep_len];
        let mut store = vec![0.0; c * b];
        let d = self.cand_var();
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
        Ok(Candidates { rep, rep_len, store, b, nrep, d, kind })
    }

    /// The rank-1 update after a measurement at candidate `cs` (with Σ_cc + σ² = `delta`
    /// there, and `rstar`, `sstar` its state before the update): every candidate's factor
    /// column, Σ_cc and stored column, and its new gain under the grid variances `var`
    /// (−∞ for the `chosen`).
    fn rank_one(
        &self,
        cands: &mut Candidates,
        gain: &mut [(f64, f64)],
        (cs, delta): (usize, f64),
        (rstar, sstar): (&[f64], &[f64]),
        (var, chosen): (&[f64], &[bool]),
    ) {
        let (s2, kind, nrep) = (self.noise, cands.kind, cands.nrep);
        let phistar = match &self.repr {
            Repr::Feature { phi_c, .. } => row(phi_c, cs),
            Repr::Dense { .. } => vec![],
        };
        let sq = delta.sqrt();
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
        let (rep_len, b) = (cands.rep_len, cands.b);
        #[cfg(not(target_arch = "wasm32"))]
        {
            use rayon::prelude::*;
            cands
                .rep
                .par_chunks_mut(rep_len)
                .zip(cands.store.par_chunks_mut(b))
                .zip(cands.d.par_iter_mut())
                .zip(gain.par_iter_mut())
                .enumerate()
                .with_min_len(64)
                .for_each(|(j, (((rep_c, store_c), dj), gj))| *gj = column(j, rep_c, store_c, dj));
        }
        #[cfg(target_arch = "wasm32")]
        for (j, (((rep_c, store_c), dj), gj)) in cands
            .rep
            .chunks_mut(rep_len)
            .zip(cands.store.chunks_mut(b))
            .zip(cands.d.iter_mut())
            .zip(gain.iter_mut())
            .enumerate()
        {
            *gj = column(j, rep_c, store_c, dj);
        }
        if matches!(self.repr, Repr::Dense { .. }) {
            cands.nrep += 1;
        }
    }
}

/// How a candidate's gain is read from its state.
#[derive(Clone, Copy)]
pub(super) enum Score {
    /// ‖Aᵀ Σ_gc‖² / den
    Norm,
    /// u_cᵀ Q u_c / den
    Bilinear,
    /// −max_g(var_g − Σ_gc²/den), ties broken by Σ_g Σ_gc²/den
    Max,
}

/// (primary, secondary) gain of one candidate; `den` = Σ_cc + σ².
pub(super) fn score(
    kind: Score,
    rep_c: &[f64],
    store_c: &[f64],
    den: f64,
    var: &[f64],
) -> (f64, f64) {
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
pub(super) fn best(gain: &[(f64, f64)], chosen: &[bool]) -> Option<usize> {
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

/// The next point of a greedy loop: the candidate [`best`] names, with the variance
/// δ = max(Σ_cc, 0) + σ² of a measurement there (`d(j)` is candidate j's Σ_cc, `s2` σ²).
/// `None` stops the loop: no candidate has a finite gain, or δ is not positive.
pub(super) fn next_pick(
    gain: &[(f64, f64)],
    chosen: &[bool],
    d: impl Fn(usize) -> f64,
    s2: f64,
) -> Option<(usize, f64)> {
    let cs = best(gain, chosen)?;
    let delta = d(cs).max(0.0) + s2;
    if delta.is_nan() || delta <= 0.0 {
        return None;
    }
    Some((cs, delta))
}
