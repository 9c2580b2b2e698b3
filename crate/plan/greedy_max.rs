//! The greedy maxStd selection on the feature form, pruned: each step bounds every
//! candidate's gain cheaply and evaluates exactly only those that could win (see
//! [`Problem::greedy_max_features`] for why the result is the unpruned loop's).

use super::greedy::{next_pick, score, Score};
use super::posterior::{axpy, dot, row, Problem};
use crate::error::Result;
use crate::linalg::check_dense;
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, Par};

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

/// The exact evaluations of one step: gains, which were evaluated, the argmax points found,
/// and the scratch column Σ_gc of the candidate being evaluated.
struct Eval<'a> {
    gain: &'a mut [(f64, f64)],
    done: &'a mut [bool],
    found: &'a mut Vec<usize>,
    is_found: &'a mut [bool],
    col: &'a mut [f64],
}

/// Grid points a step may add to the shared bound set after evaluations (each costs one
/// K-dot per candidate).
const MAX_REFINEMENTS: usize = 16;

/// Relative safety factor of the secondary gain's bound (≫ K·ε for any feature count used).
const S_BOUND_SLACK: f64 = 1e-9;

/// What every step's bounds and scores read and no step changes: the grid features, the
/// noise and the sizes in the secondary bound's margin.
struct MaxGrid {
    /// Φ_g row by row (K per grid point): Σ_gc = dot(φ_g, u_c).
    pg: Vec<f64>,
    /// Features K.
    k: usize,
    /// Grid points G.
    g: usize,
    /// σ² of one added measurement.
    s2: f64,
    /// tr(Φ_gᵀ Φ_g), at least 0.
    qnorm: f64,
    /// √qnorm.
    gnorm: f64,
}

/// What one step's bounds and scores read: the grid variances, whether it is the first step
/// (whose scores use den = d + σ² without the clamp at 0, as the dense loop's initial
/// scores) and the grid point of the largest variance.
#[derive(Clone, Copy)]
struct Step<'a> {
    var: &'a [f64],
    first: bool,
    top_var: usize,
}

impl MaxGrid {
    fn prow(&self, i: usize) -> &[f64] {
        &self.pg[i * self.k..(i + 1) * self.k]
    }

    /// den = Σ_cc + σ² of a candidate.
    fn den(&self, mc: &MaxCand, first: bool) -> f64 {
        if first {
            mc.d + self.s2
        } else {
            mc.d.max(0.0) + self.s2
        }
    }

    /// A candidate's primary bound over the grid points `shared` and its witness, and its
    /// secondary bound; −∞ for a `chosen` one or one whose den is not positive.
    fn bound(&self, step: Step<'_>, chosen: bool, shared: &[usize], mc: &mut MaxCand) {
        let den = self.den(mc, step.first);
        if chosen || den.is_nan() || den <= 0.0 {
            mc.upper = f64::NEG_INFINITY;
            mc.upper_s = f64::NEG_INFINITY;
            return;
        }
        let inv = 1.0 / den;
        let mut mx = f64::NEG_INFINITY;
        let mut at = |p: usize| {
            let x = dot(self.prow(p), &mc.u);
            mx = mx.max(step.var[p] - x * x * inv);
        };
        shared.iter().for_each(|&p| at(p));
        if mc.witness != usize::MAX {
            at(mc.witness);
        }
        mc.upper = -mx;
        let nu = dot(&mc.u, &mc.u).sqrt();
        let nt = dot(&mc.t, &mc.t).sqrt();
        let st = dot(&mc.u, &mc.t).max(0.0);
        let margin = S_BOUND_SLACK * (nu * (nt + mc.err) + nu * st.sqrt() * self.gnorm + st);
        mc.upper_s = (st + margin) * inv;
    }

    /// A candidate's primary bound tightened by grid point `p` (unless it is out already).
    fn tighten(&self, step: Step<'_>, p: usize, mc: &mut MaxCand) {
        if mc.upper > f64::NEG_INFINITY {
            let den = self.den(mc, step.first);
            let x = dot(self.prow(p), &mc.u);
            mc.upper = mc.upper.min(-(step.var[p] - x * x * (1.0 / den)));
        }
    }

    /// Candidate j's exact score: Σ_gc over the whole grid (by [`dot`], always the same way),
    /// its gain, and the grid point of its maximum (its new witness, added to those found).
    fn evaluate(&self, step: Step<'_>, j: usize, mc: &mut MaxCand, ev: &mut Eval) {
        let den = self.den(mc, step.first);
        for (i, x) in ev.col.iter_mut().enumerate() {
            *x = dot(self.prow(i), &mc.u);
        }
        let col = &*ev.col;
        let sc = score(Score::Max, &[], col, den, step.var);
        ev.gain[j] = sc;
        let inv = 1.0 / den;
        let m = -sc.0;
        let p =
            (0..self.g).find(|&i| step.var[i] - col[i] * col[i] * inv == m).unwrap_or(step.top_var);
        mc.witness = p;
        if !ev.is_found[p] {
            ev.is_found[p] = true;
            ev.found.push(p);
        }
        ev.done[j] = true;
    }

    /// (1) The top exactly: evaluate in decreasing primary bound until no unevaluated bound
    /// exceeds the best exact gain `top`; a maximum found at a grid point not yet in
    /// `shared` tightens every bound (one K-dot per candidate), at most [`MAX_REFINEMENTS`]
    /// times a step. `top` and the candidates still in the running, in decreasing bound;
    /// `None` when no gain is finite.
    fn search_top(
        &self,
        step: Step<'_>,
        cands: &mut [MaxCand],
        shared: &mut Vec<usize>,
        ev: &mut Eval,
    ) -> Option<(f64, Vec<usize>)> {
        let sort_desc = |v: &mut Vec<usize>, cands: &[MaxCand]| {
            v.sort_by(|&a, &b| cands[b].upper.total_cmp(&cands[a].upper))
        };
        let mut order: Vec<usize> =
            (0..cands.len()).filter(|&j| cands[j].upper > f64::NEG_INFINITY).collect();
        sort_desc(&mut order, cands);
        let mut top = f64::NEG_INFINITY;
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
            self.evaluate(step, j, &mut cands[j], ev);
            top = top.max(ev.gain[j].0);
            let p = cands[j].witness;
            if refinements < MAX_REFINEMENTS && !shared.contains(&p) {
                refinements += 1;
                shared.push(p);
                for_each_cand(cands, &|_, mc| self.tighten(step, p, mc));
                order.retain(|&j| !ev.done[j]);
                sort_desc(&mut order, cands);
                next = 0;
            }
        }
        top.is_finite().then_some((top, order))
    }

    /// (2) The tie set's best secondary: a candidate of `order` whose primary bound is below
    /// top − 1e-12|top| cannot enter the tie set of [`best`](super::greedy::best), one whose
    /// secondary bound is below the best exact secondary of the tie set cannot win it; the
    /// others are evaluated, in decreasing secondary bound.
    fn search_ties(
        &self,
        step: Step<'_>,
        cands: &mut [MaxCand],
        (order, top): (&[usize], f64),
        ev: &mut Eval,
    ) {
        let thr = top - 1e-12 * top.abs();
        let mut sb = (0..cands.len())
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
            self.evaluate(step, j, &mut cands[j], ev);
            if ev.gain[j].0 >= thr {
                sb = sb.max(ev.gain[j].1);
            }
        }
    }
}

/// The state of the pruned maxStd greedy between steps.
struct MaxGreedy {
    grid: MaxGrid,
    /// The grid variances under the current posterior.
    var: Vec<f64>,
    cands: Vec<MaxCand>,
    chosen: Vec<bool>,
    /// The argmax grid points the last step's exact evaluations found, and a flag per grid
    /// point for them.
    found: Vec<usize>,
    is_found: Vec<bool>,
    /// Whether the next step is the first.
    first: bool,
}

impl MaxGreedy {
    /// The state before the first step: u_c = W φ_c, t_c = Φ_c (W Q) and Σ_cc per candidate,
    /// with grid variances `var0`.
    fn new(phi_g: &Mat<f64>, phi_c: &Mat<f64>, w: &Mat<f64>, s2: f64, var0: &[f64]) -> Self {
        let (g, c, k) = (phi_g.nrows(), phi_c.nrows(), w.nrows());
        // row-major Φ_g: Σ_gc = dot(φ_g, u_c)
        let pg: Vec<f64> =
            (0..g).flat_map(|i| (0..k).map(move |j| (i, j))).map(|(i, j)| phi_g[(i, j)]).collect();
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
        let cands: Vec<MaxCand> = (0..c)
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
        MaxGreedy {
            grid: MaxGrid { pg, k, g, s2, qnorm, gnorm },
            var: var0.to_vec(),
            cands,
            chosen: vec![false; c],
            found: vec![],
            is_found: vec![false; g],
            first: true,
        }
    }

    /// One step's bounds and exact evaluations ((1) and (2) of
    /// [`Problem::greedy_max_features`]): the gains of the candidates evaluated (−∞ for the
    /// others), over which [`best`](super::greedy::best) names the candidate it names over
    /// all of them; `None` when no candidate has a finite gain. `col`: scratch of G values.
    fn search(&mut self, col: &mut [f64]) -> Option<Vec<(f64, f64)>> {
        let c = self.cands.len();
        let top_var = argmax(&self.var);
        let mut shared: Vec<usize> = vec![top_var];
        for &p in &self.found {
            if !shared.contains(&p) && shared.len() < 16 {
                shared.push(p);
            }
        }
        let step = Step { var: &self.var, first: self.first, top_var };
        let (grid, chosen) = (&self.grid, &self.chosen);
        for_each_cand(&mut self.cands, &|j, mc| grid.bound(step, chosen[j], &shared, mc));
        // exact evaluations
        let mut gain = vec![(f64::NEG_INFINITY, 0.0); c];
        let mut done = vec![false; c];
        for &p in &self.found {
            self.is_found[p] = false;
        }
        self.found.clear();
        let mut ev = Eval {
            gain: &mut gain,
            done: &mut done,
            found: &mut self.found,
            is_found: &mut self.is_found,
            col,
        };
        let (top, order) = grid.search_top(step, &mut self.cands, &mut shared, &mut ev)?;
        grid.search_ties(step, &mut self.cands, (&order, top), &mut ev);
        Some(gain)
    }

    /// A measurement at candidate `cs` (δ = `delta` there): the rank-1 update of the grid
    /// variances and of every candidate's u_c, t_c, Σ_cc and rounding size. Returns the
    /// largest grid variance after it.
    fn take(&mut self, cs: usize, delta: f64, phi_c: &Mat<f64>) -> f64 {
        let ustar = self.cands[cs].u.clone();
        let tstar = self.cands[cs].t.clone();
        for (i, v) in self.var.iter_mut().enumerate() {
            let s = dot(self.grid.prow(i), &ustar);
            *v -= s * s / delta;
        }
        let m = self.var.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        let phistar = row(phi_c, cs);
        let (nus, nts) = (dot(&ustar, &ustar).sqrt(), dot(&tstar, &tstar).sqrt());
        let qnorm = self.grid.qnorm;
        let update = |_: usize, mc: &mut MaxCand| {
            let s = dot(&phistar, &mc.u);
            let a = s / delta;
            let (nu, nt) = (dot(&mc.u, &mc.u).sqrt(), dot(&mc.t, &mc.t).sqrt());
            mc.err += qnorm * (nu + nus * a.abs()) + nts * a.abs() + nt;
            axpy(&mut mc.u, &ustar, a);
            axpy(&mut mc.t, &tstar, a);
            mc.d -= s * s / delta;
        };
        for_each_cand(&mut self.cands, &update);
        m
    }
}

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
    /// tie-break Σ_g Σ_gc²/den of [`best`](super::greedy::best)) is bounded by u_cᵀ t_c/den
    /// plus a margin of [`S_BOUND_SLACK`] times the sizes of the terms and of the accumulated
    /// rounding. Then:
    /// (1) candidates are evaluated exactly in decreasing primary bound until no unevaluated
    /// bound exceeds the best exact primary gain `top` (so `top` is the true top);
    /// (2) a candidate whose bound is below top − 1e-12|top| cannot enter the tie set of
    /// [`best`](super::greedy::best); one whose secondary bound is below the best exact
    /// secondary of the tie set cannot win it; the others are evaluated, in decreasing
    /// secondary bound. [`best`](super::greedy::best) over the evaluated candidates is then
    /// [`best`](super::greedy::best) over all of them.
    pub(super) fn greedy_max_features(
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
        let mut state = MaxGreedy::new(phi_g, phi_c, w, self.noise, var0);
        let mut picks = Vec::with_capacity(steps);
        let mut curve = Vec::with_capacity(steps);
        let mut col = vec![0.0; g];
        for _ in 0..steps {
            let Some(gain) = state.search(&mut col) else { break };
            state.first = false;
            let cands = &state.cands;
            let Some((cs, delta)) = next_pick(&gain, &state.chosen, |j| cands[j].d, self.noise)
            else {
                break;
            };
            state.chosen[cs] = true;
            picks.push(cs);
            let m = state.take(cs, delta, phi_c);
            curve.push(m.max(0.0).sqrt());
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
