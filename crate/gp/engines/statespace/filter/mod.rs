//! Kalman filter with forward sensitivity equations (the exact log marginal likelihood and its
//! gradient in O(N)), Rauch–Tung–Striebel smoother, and prediction at arbitrary points
//! (Särkkä, "Bayesian Filtering and Smoothing", 2013, §4.3, §8.2; sensitivities as in
//! Gupta & Mehra 1974).
//!
//! Observations y_i = H s(t_i) + ε_i, ε_i ~ N(0, R_i), R_i = σ² + Σ white + fixed per-point
//! variance. The filter's innovations v_i and variances S_i factor the marginal likelihood:
//! log p(y) = −½ Σ_i (log 2π + log S_i + v_i²/S_i). Each θ_j carries ∂m and ∂P through the
//! same recursions, so the gradient costs one extra pass per coordinate over d × d matrices.
//!
//! Long uniform sweeps: when Δt (to the rounding of the inputs), R and the predicted
//! covariance with all its derivatives repeat to 1e-14 relative from one step to the next,
//! the covariance recursion has reached its fixed point (the Riccati map is a contraction);
//! from there only the mean recursions run until Δt or R changes. The covariance update
//! P = P⁻ − u uᵀ/S (u = P⁻Hᵀ) is formed symmetrically.

mod predict;
mod query;
mod replay;
mod smooth;
mod steady;

pub(crate) use query::{state_at, value_at_plain};
pub(crate) use replay::{replay, ReplayOut, Tape};
pub(crate) use smooth::{smooth, smooth_recording, MeanSmoother, Smoothed};

use super::sde::{Discrete, Model};
use crate::error::{Error, Result};
use predict::{add_block_apply, apply_a, predict, predict_fixed};
use steady::Steady;

pub(crate) const LN_2PI: f64 = 1.837_877_066_409_345_5;
/// Relative change of the predicted covariance (and its derivatives) below which it is taken
/// as converged.
const STEADY: f64 = 1e-14;

/// Observations sorted by input, grouped by distinct input value.
#[derive(Clone, Debug)]
pub(crate) struct Data {
    /// Distinct inputs, increasing.
    pub times: Vec<f64>,
    /// Observations of time k are `starts[k]..starts[k + 1]` of the sorted arrays.
    pub starts: Vec<usize>,
    /// Residuals y − m(x), sorted.
    pub r: Vec<f64>,
    /// Fixed per-point noise variances, sorted.
    pub var: Option<Vec<f64>>,
    /// `order[i]`: the original index of sorted observation i.
    pub order: Vec<usize>,
}

impl Data {
    pub(crate) fn new(t: &[f64], r: &[f64], var: Option<&[f64]>) -> Data {
        let mut order: Vec<usize> = (0..t.len()).collect();
        order.sort_by(|&a, &b| t[a].total_cmp(&t[b]));
        let mut times = Vec::new();
        let mut starts = Vec::new();
        for (i, &o) in order.iter().enumerate() {
            if times.last() != Some(&t[o]) {
                times.push(t[o]);
                starts.push(i);
            }
        }
        starts.push(order.len());
        Data {
            times,
            starts,
            r: order.iter().map(|&o| r[o]).collect(),
            var: var.map(|v| order.iter().map(|&o| v[o]).collect()),
            order,
        }
    }
    /// `v` (in the original order) in the sorted order of the observations.
    pub(crate) fn sorted(&self, v: &[f64]) -> Vec<f64> {
        self.order.iter().map(|&o| v[o]).collect()
    }
    /// The same inputs with other residuals given in the sorted order.
    pub(crate) fn with_sorted_residuals(&self, r: Vec<f64>) -> Data {
        debug_assert_eq!(r.len(), self.r.len());
        Data { r, ..self.clone_inputs() }
    }
    fn clone_inputs(&self) -> Data {
        Data {
            times: self.times.clone(),
            starts: self.starts.clone(),
            r: Vec::new(),
            var: self.var.clone(),
            order: self.order.clone(),
        }
    }
}

/// Filtered moments at every distinct input (covariances pooled: a steady state stores one).
#[derive(Clone, Debug, Default)]
pub(crate) struct Store {
    pub m: Vec<f64>,
    pub p_idx: Vec<u32>,
    pub pool: Vec<f64>,
}

/// Whether Δt is Δt_ref to the rounding of the inputs t₀ < t₁.
#[inline]
pub(crate) fn same_step(dt: f64, dt_ref: f64, t0: f64, t1: f64) -> bool {
    (dt - dt_ref).abs() <= 8.0 * f64::EPSILON * t0.abs().max(t1.abs())
}

/// What the filter needs besides the model and the data.
#[derive(Clone, Copy)]
pub(crate) struct Noise<'a> {
    /// σ² + white + jitter, added to every observation.
    pub r: f64,
    /// ∂R/∂θ_j per θ coordinate (kernel θ then the learned noise's).
    pub dr: &'a [f64],
}

/// Which θ-sensitivities [`filter`] propagates.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Sensitivities {
    /// None: the log-likelihood alone.
    None,
    /// Of the means and the covariances: the log-likelihood's gradient.
    Gradient,
    /// Of the covariances only, for a tape whose replays form the gradient (the low-rank
    /// term's): the filter's own gradient is not formed and comes back empty.
    Covariances,
}

/// Kalman filter: log p(y | θ) and, with [`Sensitivities::Gradient`], its gradient (length
/// `noise.dr.len()`).
pub(crate) fn filter(
    model: &Model,
    data: &Data,
    noise: &Noise,
    sensitivities: Sensitivities,
    mut store: Option<&mut Store>,
    mut innovations: Option<&mut Vec<f64>>,
    mut tape: Option<&mut Tape>,
) -> Result<(f64, Vec<f64>)> {
    let mut kf = Kalman::new(model, data, noise, sensitivities);
    if let Some(tp) = tape.as_deref_mut() {
        *tp = Tape::new(kf.d, kf.nth);
    }
    let mut k = 0;
    while k < data.times.len() {
        if let Some(end) = kf.steady_run(k, &mut store, &mut innovations) {
            if let Some(tp) = tape.as_deref_mut() {
                for _ in k..end {
                    tp.push_step(kf.tape_transition);
                    tp.push_observation(kf.tape_frozen_gain);
                }
            }
            k = end;
            continue;
        }
        let (s0, s1) = (data.starts[k], data.starts[k + 1]);
        let single = s1 - s0 == 1;
        let mut same_dt = false;
        if k == 0 {
            if let Some(tp) = tape.as_deref_mut() {
                tp.push_step(u32::MAX);
            }
        }
        if k > 0 {
            same_dt = kf.transition(k, tape.as_deref_mut());
            if kf.frozen && same_dt && single && kf.obs_r(s0) == kf.frozen_r {
                if let Some(tp) = tape.as_deref_mut() {
                    tp.push_observation(kf.tape_frozen_gain);
                }
                kf.frozen_step(s0, store.as_deref_mut(), innovations.as_deref_mut());
                k += 1;
                continue;
            }
            kf.frozen = false;
            kf.predict();
        }
        let r0 = kf.obs_r(s0);
        let candidate = kf.steady_candidate(k, same_dt, single, r0);
        for i in s0..s1 {
            let s = kf.update(k, i, innovations.as_deref_mut())?;
            if let Some(tp) = tape.as_deref_mut() {
                let record = tp.record_gain(&kf.u, &kf.du, s, &kf.ds);
                if candidate {
                    kf.tape_frozen_gain = record;
                }
            }
            if candidate {
                kf.freeze_gains(s);
            }
        }
        if candidate {
            kf.frozen = true;
            kf.frozen_r = r0;
        }
        if let Some(st) = store.as_deref_mut() {
            st.m.extend_from_slice(&kf.m);
            st.p_idx.push((st.pool.len() / kf.d2) as u32);
            st.pool.extend_from_slice(&kf.p);
        }
        k += 1;
    }
    if !kf.lml.is_finite() {
        return Err(Error::Numerical {
            what: "the Kalman log marginal likelihood is not finite".into(),
        });
    }
    Ok((kf.lml, kf.g))
}

/// R_i of observation i: σ² + white + jitter, plus its fixed per-point variance.
fn observation_variance(noise: &Noise, data: &Data, i: usize) -> f64 {
    noise.r + data.var.as_ref().map_or(0.0, |v| v[i])
}

/// The running state of [`filter`]: the moments m, P and their θ-sensitivities ∂m, ∂P, the
/// log-likelihood and its gradient so far, the current step's discretisation, scratch, and
/// the steady-state detection with the frozen gains K = u/S, ∂K, S, ∂S.
struct Kalman<'a> {
    model: &'a Model,
    data: &'a Data,
    noise: &'a Noise<'a>,
    d: usize,
    d2: usize,
    /// θ coordinates whose covariance sensitivities run.
    nth: usize,
    /// θ coordinates whose mean sensitivities (and gradient) run: `nth` or 0.
    nm: usize,
    means: bool,
    /// One block with H = e₁ (the fixed-size paths for d ≤ 3).
    one_block: bool,
    /// Innovation variances up to this are zero to rounding.
    s_floor: f64,
    m: Vec<f64>,
    p: Vec<f64>,
    dm: Vec<f64>,
    dp: Vec<f64>,
    lml: f64,
    g: Vec<f64>,
    disc: Discrete,
    disc_dt: f64,
    // scratch
    w: Vec<f64>,
    v2: Vec<f64>,
    m_old: Vec<f64>,
    u: Vec<f64>,
    du: Vec<f64>,
    ds: Vec<f64>,
    // the previous step, to detect the covariance's fixed point
    prev_pp: Vec<f64>,
    prev_dpp: Vec<f64>,
    prev_r: f64,
    prev_single: bool,
    frozen: bool,
    frozen_r: f64,
    fk: Vec<f64>,
    fdk: Vec<f64>,
    fs: f64,
    fds: Vec<f64>,
    /// The tape's current transition and the frozen steady state's gain record.
    tape_transition: u32,
    tape_frozen_gain: u32,
}

impl<'a> Kalman<'a> {
    /// The prior at the first input: m = 0, P = P∞, ∂P = ∂P∞.
    fn new(
        model: &'a Model,
        data: &'a Data,
        noise: &'a Noise<'a>,
        sensitivities: Sensitivities,
    ) -> Self {
        let d = model.d;
        let d2 = d * d;
        let nth = if sensitivities == Sensitivities::None { 0 } else { noise.dr.len() };
        let means = sensitivities == Sensitivities::Gradient;
        // the mean sensitivities (and the filter's own gradient) exist only for the gradient
        let nm = if means { nth } else { 0 };
        let nk = model.derivs.len().min(nth);
        let mut dp = vec![0.0; nth * d2];
        for j in 0..nk {
            if let Some(dpi) = &model.dp_inf[j] {
                model.blocks[model.derivs[j].block].scatter(dpi, &mut dp[j * d2..(j + 1) * d2], d);
            }
        }
        let h = &model.h;
        // an innovation variance within the rounding of the update P − u uᵀ/S (a few ulps of
        // the prior variance H P∞ Hᵀ) is zero: a repeated input without noise
        let s_floor = 64.0
            * f64::EPSILON
            * h.iter()
                .flat_map(|&a| h.iter().map(move |&c| model.p_inf[a * d + c]))
                .sum::<f64>()
                .abs();
        Kalman {
            model,
            data,
            noise,
            d,
            d2,
            nth,
            nm,
            means,
            one_block: model.blocks.len() == 1 && h == &[0],
            s_floor,
            m: vec![0.0; d],
            p: model.p_inf.clone(),
            dm: vec![0.0; nm * d],
            dp,
            lml: 0.0,
            g: vec![0.0; nm],
            disc: Discrete::default(),
            disc_dt: f64::NAN,
            w: vec![0.0; d2],
            v2: vec![0.0; d2],
            m_old: vec![0.0; d],
            u: vec![0.0; d],
            du: vec![0.0; nth * d],
            ds: vec![0.0; nth],
            prev_pp: vec![f64::NAN; d2],
            prev_dpp: vec![f64::NAN; nth * d2],
            prev_r: f64::NAN,
            prev_single: false,
            frozen: false,
            frozen_r: f64::NAN,
            fk: vec![0.0; d],
            fdk: vec![0.0; nth * d],
            fs: 0.0,
            fds: vec![0.0; nth],
            tape_transition: u32::MAX,
            tape_frozen_gain: u32::MAX,
        }
    }

    fn obs_r(&self, i: usize) -> f64 {
        observation_variance(self.noise, self.data, i)
    }

    /// In a frozen steady state of a one-block model with d ≤ 3: the fixed-size mean
    /// recursions ([`Steady::run`]) from step `k` on; the first step they did not take, when
    /// they took any.
    fn steady_run(
        &mut self,
        k: usize,
        store: &mut Option<&mut Store>,
        innovations: &mut Option<&mut Vec<f64>>,
    ) -> Option<usize> {
        if !(self.frozen && self.one_block && (1..=3).contains(&self.d)) {
            return None;
        }
        let (noise, data) = (self.noise, self.data);
        let obs_r = move |i: usize| observation_variance(noise, data, i);
        let Kalman { disc, fk, fdk, fs, fds, disc_dt, frozen_r, m, dm, lml, g, .. } = self;
        let run = Steady {
            a: &disc.a[0],
            da: &disc.da,
            k: fk,
            dk: fdk,
            s: *fs,
            ds: fds,
            dt: *disc_dt,
            r: *frozen_r,
        };
        let end = match self.d {
            1 => run.run::<1>(data, &obs_r, k, m, dm, lml, g, store, innovations),
            2 => run.run::<2>(data, &obs_r, k, m, dm, lml, g, store, innovations),
            _ => run.run::<3>(data, &obs_r, k, m, dm, lml, g, store, innovations),
        };
        (end > k).then_some(end)
    }

    /// The step from input k − 1 to k: A and Q over Δt (unless Δt repeats, to the rounding of
    /// the inputs), recorded on the tape; whether Δt repeats.
    fn transition(&mut self, k: usize, tape: Option<&mut Tape>) -> bool {
        let (t0, t1) = (self.data.times[k - 1], self.data.times[k]);
        let dt = t1 - t0;
        let same_dt = same_step(dt, self.disc_dt, t0, t1);
        let mut tape = tape;
        if !same_dt {
            self.model.discretise_into(dt, self.nth > 0, &mut self.disc);
            self.disc_dt = dt;
            if let Some(tp) = tape.as_deref_mut() {
                self.tape_transition =
                    tp.record_transition(&self.disc, self.one_block && self.d <= 3);
            }
        }
        if let Some(tp) = tape {
            tp.push_step(self.tape_transition);
        }
        same_dt
    }

    /// A step of the frozen steady state (its single observation s0 has the steady R): the
    /// mean recursions alone, with the frozen gains.
    fn frozen_step(
        &mut self,
        s0: usize,
        store: Option<&mut Store>,
        innovations: Option<&mut Vec<f64>>,
    ) {
        let (model, d) = (self.model, self.d);
        let h = &model.h;
        let Kalman { disc, m, m_old, dm, u, fk, fdk, fs, fds, lml, g, .. } = self;
        let fs = *fs;
        m_old.copy_from_slice(m);
        apply_a(model, &disc.a, m_old, m);
        for j in 0..self.nm {
            let dmj = &mut dm[j * d..(j + 1) * d];
            u.copy_from_slice(dmj);
            apply_a(model, &disc.a, u, dmj);
            if let Some(da) = disc.da.get(j).and_then(|x| x.as_ref()) {
                let b = &model.blocks[model.derivs[j].block];
                add_block_apply(da, b.offset, b.size, m_old, dmj);
            }
        }
        let v = self.data.r[s0] - h.iter().map(|&i| m[i]).sum::<f64>();
        for i in 0..d {
            m[i] += fk[i] * v;
        }
        *lml -= 0.5 * (LN_2PI + fs.ln() + v * v / fs);
        if let Some(e) = innovations {
            e.push(v / fs.sqrt());
        }
        for j in 0..self.nm {
            let dmj = &mut dm[j * d..(j + 1) * d];
            let dv = -h.iter().map(|&i| dmj[i]).sum::<f64>();
            let dkj = &fdk[j * d..(j + 1) * d];
            for i in 0..d {
                dmj[i] += dkj[i] * v + fk[i] * dv;
            }
            g[j] += -0.5 * fds[j] / fs - v * dv / fs + 0.5 * v * v * fds[j] / (fs * fs);
        }
        if let Some(st) = store {
            st.m.extend_from_slice(m);
            let last = *st.p_idx.last().expect("a stored step before a steady one");
            st.p_idx.push(last);
        }
    }

    /// The prediction step to the current input ([`predict_fixed`] for one block of d ≤ 3).
    fn predict(&mut self) {
        let (model, nth, means) = (self.model, self.nth, self.means);
        let Kalman { disc, m, p, dm, dp, w, v2, m_old, .. } = self;
        match self.d {
            1 if self.one_block => predict_fixed::<1>(disc, m, p, dm, dp, nth, means),
            2 if self.one_block => predict_fixed::<2>(disc, m, p, dm, dp, nth, means),
            3 if self.one_block => predict_fixed::<3>(disc, m, p, dm, dp, nth, means),
            _ => predict(model, disc, m, p, dm, dp, nth, means, w, v2, m_old),
        }
    }

    /// Whether step k's gains become the frozen steady state's: Δt, a single observation and
    /// its R repeat, and the predicted covariance and its derivatives have converged
    /// ([`close`]). Remembers this step's for the next.
    fn steady_candidate(&mut self, k: usize, same_dt: bool, single: bool, r0: f64) -> bool {
        let (d2, nth) = (self.d2, self.nth);
        let (p, dp) = (&self.p, &self.dp);
        let candidate = k > 1
            && same_dt
            && single
            && self.prev_single
            && r0 == self.prev_r
            && close(p, &self.prev_pp)
            && (0..nth)
                .all(|j| close(&dp[j * d2..(j + 1) * d2], &self.prev_dpp[j * d2..(j + 1) * d2]));
        self.prev_pp.copy_from_slice(p);
        self.prev_dpp.copy_from_slice(dp);
        self.prev_single = single;
        self.prev_r = r0;
        candidate
    }

    /// The update with observation i (at input k): m, P and the log-likelihood, with their
    /// sensitivities; leaves u = P⁻Hᵀ, ∂u and ∂S for the gain record, and returns S.
    fn update(&mut self, k: usize, i: usize, innovations: Option<&mut Vec<f64>>) -> Result<f64> {
        let (d, model) = (self.d, self.model);
        let h = &model.h;
        let ri = self.obs_r(i);
        let (p, u) = (&mut self.p, &mut self.u);
        for a in 0..d {
            u[a] = h.iter().map(|&c| p[a * d + c]).sum();
        }
        let s = h.iter().map(|&c| u[c]).sum::<f64>() + ri;
        if !(s > self.s_floor && s.is_finite()) {
            return Err(Error::NotPositiveDefinite {
                what: format!(
                    "the innovation variance of the Kalman filter at x = {} (S = {s:e})",
                    self.data.times[k]
                ),
                max_jitter: 0.0,
            });
        }
        let m = &mut self.m;
        let v = self.data.r[i] - h.iter().map(|&c| m[c]).sum::<f64>();
        self.lml -= 0.5 * (LN_2PI + s.ln() + v * v / s);
        if let Some(e) = innovations {
            e.push(v / s.sqrt());
        }
        self.update_sensitivities(s, v);
        let (m, p, u) = (&mut self.m, &mut self.p, &self.u);
        for a in 0..d {
            m[a] += u[a] * v / s;
        }
        for a in 0..d {
            for b in a..d {
                let x = p[a * d + b] - u[a] * u[b] / s;
                p[a * d + b] = x;
                p[b * d + a] = x;
            }
        }
        Ok(s)
    }

    /// The update of ∂m (with `means`, and the gradient) and ∂P per θ_j for the innovation v
    /// of variance S (u = P⁻Hᵀ): ∂u = ∂P⁻Hᵀ, ∂S = H∂u + ∂R, ∂K = ∂u/S − u ∂S/S².
    fn update_sensitivities(&mut self, s: f64, v: f64) {
        let (d, d2, model) = (self.d, self.d2, self.model);
        let h = &model.h;
        let dr_all = self.noise.dr;
        let Kalman { dp, du, ds, dm, g, u, .. } = self;
        for j in 0..self.nth {
            let dpj = &dp[j * d2..(j + 1) * d2];
            let duj = &mut du[j * d..(j + 1) * d];
            for a in 0..d {
                duj[a] = h.iter().map(|&c| dpj[a * d + c]).sum();
            }
            let dr = if j < dr_all.len() { dr_all[j] } else { 0.0 };
            ds[j] = h.iter().map(|&c| duj[c]).sum::<f64>() + dr;
            if self.means {
                let dmj = &mut dm[j * d..(j + 1) * d];
                let dv = -h.iter().map(|&c| dmj[c]).sum::<f64>();
                g[j] += -0.5 * ds[j] / s - v * dv / s + 0.5 * v * v * ds[j] / (s * s);
                for a in 0..d {
                    let dk = duj[a] / s - u[a] * ds[j] / (s * s);
                    dmj[a] += dk * v + u[a] / s * dv;
                }
            }
            let dpj = &mut dp[j * d2..(j + 1) * d2];
            let ss = s * s;
            for a in 0..d {
                for b in a..d {
                    let x = (duj[a] * u[b] + u[a] * duj[b]) / s - u[a] * u[b] * ds[j] / ss;
                    dpj[a * d + b] -= x;
                    if b != a {
                        dpj[b * d + a] = dpj[a * d + b];
                    }
                }
            }
        }
    }

    /// This observation's gains (S and u = P⁻Hᵀ, ∂u, ∂S left by [`Kalman::update`]) as the
    /// frozen steady state's.
    fn freeze_gains(&mut self, s: f64) {
        let (d, u, du, ds) = (self.d, &self.u, &self.du, &self.ds);
        self.fs = s;
        for a in 0..d {
            self.fk[a] = u[a] / s;
        }
        for j in 0..self.nth {
            self.fds[j] = ds[j];
            for a in 0..d {
                self.fdk[j * d + a] = du[j * d + a] / s - u[a] * ds[j] / (s * s);
            }
        }
    }
}

/// Whether `a` is `b` to [`STEADY`] relative to the largest |a|.
fn close(a: &[f64], b: &[f64]) -> bool {
    let scale = a.iter().fold(0.0f64, |s, v| s.max(v.abs()));
    a.iter().zip(b).all(|(x, y)| (x - y).abs() <= STEADY * scale)
}
