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

use super::sde::{DerivKind, Discrete, Model};
use crate::error::{Error, Result};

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
    let d = model.d;
    let d2 = d * d;
    let nth = if sensitivities == Sensitivities::None { 0 } else { noise.dr.len() };
    let means = sensitivities == Sensitivities::Gradient;
    // the mean sensitivities (and the filter's own gradient) exist only for the gradient
    let nm = if means { nth } else { 0 };
    if let Some(tp) = tape.as_deref_mut() {
        *tp = Tape { d, nth, ..Tape::default() };
    }
    // the tape's current transition and the frozen steady state's gain record
    let mut tape_transition = u32::MAX;
    let mut tape_frozen_gain = u32::MAX;
    let nk = model.derivs.len().min(nth);
    let mut m = vec![0.0; d];
    let mut p = model.p_inf.clone();
    let mut dm = vec![0.0; nm * d];
    let mut dp = vec![0.0; nth * d2];
    for j in 0..nk {
        if let Some(dpi) = &model.dp_inf[j] {
            model.blocks[model.derivs[j].block].scatter(dpi, &mut dp[j * d2..(j + 1) * d2], d);
        }
    }
    let mut lml = 0.0;
    let mut g = vec![0.0; nm];
    let mut disc = Discrete::default();
    let mut disc_dt = f64::NAN;
    // scratch
    let mut w = vec![0.0; d2];
    let mut v2 = vec![0.0; d2];
    let mut m_old = vec![0.0; d];
    let mut u = vec![0.0; d];
    let mut du = vec![0.0; nth * d];
    let mut ds = vec![0.0; nth];
    let mut prev_pp = vec![f64::NAN; d2];
    let mut prev_dpp = vec![f64::NAN; nth * d2];
    let mut prev_r = f64::NAN;
    let mut prev_single = false;
    let mut frozen = false;
    let mut frozen_r = f64::NAN;
    // gains of the frozen steady state: K = u/S and ∂K
    let mut fk = vec![0.0; d];
    let mut fdk = vec![0.0; nth * d];
    let mut fs = 0.0f64;
    let mut fds = vec![0.0; nth];
    let obs_r = |i: usize| noise.r + data.var.as_ref().map_or(0.0, |v| v[i]);
    let h = &model.h;
    let one_block = model.blocks.len() == 1 && h == &[0];
    // an innovation variance within the rounding of the update P − u uᵀ/S (a few ulps of the
    // prior variance H P∞ Hᵀ) is zero: a repeated input without noise
    let s_floor = 64.0
        * f64::EPSILON
        * h.iter().flat_map(|&a| h.iter().map(move |&c| model.p_inf[a * d + c])).sum::<f64>().abs();
    let mut k = 0;
    while k < data.times.len() {
        if frozen && one_block && (1..=3).contains(&d) {
            let run = Steady {
                a: &disc.a[0],
                da: &disc.da,
                k: &fk,
                dk: &fdk,
                s: fs,
                ds: &fds,
                dt: disc_dt,
                r: frozen_r,
            };
            let end = match d {
                1 => run.run::<1>(
                    data,
                    &obs_r,
                    k,
                    &mut m,
                    &mut dm,
                    &mut lml,
                    &mut g,
                    &mut store,
                    &mut innovations,
                ),
                2 => run.run::<2>(
                    data,
                    &obs_r,
                    k,
                    &mut m,
                    &mut dm,
                    &mut lml,
                    &mut g,
                    &mut store,
                    &mut innovations,
                ),
                _ => run.run::<3>(
                    data,
                    &obs_r,
                    k,
                    &mut m,
                    &mut dm,
                    &mut lml,
                    &mut g,
                    &mut store,
                    &mut innovations,
                ),
            };
            if end > k {
                if let Some(tp) = tape.as_deref_mut() {
                    for _ in k..end {
                        tp.steps.push(tape_transition);
                        tp.observations.push(tape_frozen_gain);
                    }
                }
                k = end;
                continue;
            }
        }
        let (s0, s1) = (data.starts[k], data.starts[k + 1]);
        let single = s1 - s0 == 1;
        let mut same_dt = false;
        if k == 0 {
            if let Some(tp) = tape.as_deref_mut() {
                tp.steps.push(u32::MAX);
            }
        }
        if k > 0 {
            let (t0, t1) = (data.times[k - 1], data.times[k]);
            let dt = t1 - t0;
            same_dt = same_step(dt, disc_dt, t0, t1);
            if !same_dt {
                model.discretise_into(dt, nth > 0, &mut disc);
                disc_dt = dt;
                if let Some(tp) = tape.as_deref_mut() {
                    tape_transition = tp.transitions.len() as u32;
                    if one_block && d <= 3 {
                        tape_transition = (tp.flat.len() / ((1 + nth) * d2)) as u32;
                        tp.flat.extend_from_slice(&disc.a[0]);
                        tp.a_free.resize(nth, true);
                        for j in 0..nth {
                            match disc.da.get(j).and_then(|x| x.as_ref()) {
                                Some(da) => {
                                    tp.flat.extend_from_slice(da);
                                    tp.a_free[j] = false;
                                }
                                None => tp.flat.extend(std::iter::repeat_n(0.0, d2)),
                            }
                        }
                    } else {
                        tp.transitions.push(Transition { a: disc.a.clone(), da: disc.da.clone() });
                    }
                }
            }
            if let Some(tp) = tape.as_deref_mut() {
                tp.steps.push(tape_transition);
            }
            if frozen && same_dt && single && obs_r(s0) == frozen_r {
                if let Some(tp) = tape.as_deref_mut() {
                    tp.observations.push(tape_frozen_gain);
                }
                // steady state: mean recursions only
                m_old.copy_from_slice(&m);
                apply_a(model, &disc.a, &m_old, &mut m);
                for j in 0..nm {
                    let dmj = &mut dm[j * d..(j + 1) * d];
                    u.copy_from_slice(dmj);
                    apply_a(model, &disc.a, &u, dmj);
                    if let Some(da) = disc.da.get(j).and_then(|x| x.as_ref()) {
                        let b = &model.blocks[model.derivs[j].block];
                        add_block_apply(da, b.offset, b.size, &m_old, dmj);
                    }
                }
                let v = data.r[s0] - h.iter().map(|&i| m[i]).sum::<f64>();
                for i in 0..d {
                    m[i] += fk[i] * v;
                }
                lml -= 0.5 * (LN_2PI + fs.ln() + v * v / fs);
                if let Some(e) = innovations.as_deref_mut() {
                    e.push(v / fs.sqrt());
                }
                for j in 0..nm {
                    let dmj = &mut dm[j * d..(j + 1) * d];
                    let dv = -h.iter().map(|&i| dmj[i]).sum::<f64>();
                    let dkj = &fdk[j * d..(j + 1) * d];
                    for i in 0..d {
                        dmj[i] += dkj[i] * v + fk[i] * dv;
                    }
                    g[j] += -0.5 * fds[j] / fs - v * dv / fs + 0.5 * v * v * fds[j] / (fs * fs);
                }
                if let Some(st) = store.as_deref_mut() {
                    st.m.extend_from_slice(&m);
                    let last = *st.p_idx.last().expect("a stored step before a steady one");
                    st.p_idx.push(last);
                }
                k += 1;
                continue;
            }
            frozen = false;
            match d {
                1 if one_block => {
                    predict_fixed::<1>(&disc, &mut m, &mut p, &mut dm, &mut dp, nth, means)
                }
                2 if one_block => {
                    predict_fixed::<2>(&disc, &mut m, &mut p, &mut dm, &mut dp, nth, means)
                }
                3 if one_block => {
                    predict_fixed::<3>(&disc, &mut m, &mut p, &mut dm, &mut dp, nth, means)
                }
                _ => predict(
                    model, &disc, &mut m, &mut p, &mut dm, &mut dp, nth, means, &mut w, &mut v2,
                    &mut m_old,
                ),
            }
        }
        let r0 = obs_r(s0);
        let candidate = k > 1
            && same_dt
            && single
            && prev_single
            && r0 == prev_r
            && close(&p, &prev_pp)
            && (0..nth).all(|j| close(&dp[j * d2..(j + 1) * d2], &prev_dpp[j * d2..(j + 1) * d2]));
        prev_pp.copy_from_slice(&p);
        prev_dpp.copy_from_slice(&dp);
        prev_single = single;
        prev_r = r0;
        for i in s0..s1 {
            let ri = obs_r(i);
            for a in 0..d {
                u[a] = h.iter().map(|&c| p[a * d + c]).sum();
            }
            let s = h.iter().map(|&c| u[c]).sum::<f64>() + ri;
            if !(s > s_floor && s.is_finite()) {
                return Err(Error::NotPositiveDefinite {
                    what: format!(
                        "the innovation variance of the Kalman filter at x = {} (S = {s:e})",
                        data.times[k]
                    ),
                    max_jitter: 0.0,
                });
            }
            let v = data.r[i] - h.iter().map(|&c| m[c]).sum::<f64>();
            lml -= 0.5 * (LN_2PI + s.ln() + v * v / s);
            if let Some(e) = innovations.as_deref_mut() {
                e.push(v / s.sqrt());
            }
            for j in 0..nth {
                let dpj = &dp[j * d2..(j + 1) * d2];
                let duj = &mut du[j * d..(j + 1) * d];
                for a in 0..d {
                    duj[a] = h.iter().map(|&c| dpj[a * d + c]).sum();
                }
                let dr = if j < noise.dr.len() { noise.dr[j] } else { 0.0 };
                ds[j] = h.iter().map(|&c| duj[c]).sum::<f64>() + dr;
                if means {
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
            if let Some(tp) = tape.as_deref_mut() {
                tp.observations.push(tp.gain_count() as u32);
                tp.gains.extend(u.iter().map(|x| x / s));
                for j in 0..nth {
                    tp.gains.extend((0..d).map(|a| du[j * d + a] / s - u[a] * ds[j] / (s * s)));
                }
                tp.gains.push(s);
                tp.gains.extend_from_slice(&ds[..nth]);
                if candidate {
                    tape_frozen_gain = tp.observations[tp.observations.len() - 1];
                }
            }
            if candidate {
                fs = s;
                for a in 0..d {
                    fk[a] = u[a] / s;
                }
                for j in 0..nth {
                    fds[j] = ds[j];
                    for a in 0..d {
                        fdk[j * d + a] = du[j * d + a] / s - u[a] * ds[j] / (s * s);
                    }
                }
            }
        }
        if candidate {
            frozen = true;
            frozen_r = r0;
        }
        if let Some(st) = store.as_deref_mut() {
            st.m.extend_from_slice(&m);
            st.p_idx.push((st.pool.len() / d2) as u32);
            st.pool.extend_from_slice(&p);
        }
        k += 1;
    }
    if !lml.is_finite() {
        return Err(Error::Numerical {
            what: "the Kalman log marginal likelihood is not finite".into(),
        });
    }
    Ok((lml, g))
}

/// One step's transition A and its θ-derivatives ∂A (block-local, as [`Discrete`]).
#[derive(Clone, Debug, Default)]
pub(crate) struct Transition {
    a: Vec<Vec<f64>>,
    da: Vec<Option<Vec<f64>>>,
}

/// What the filter's mean recursions need to run again on other residuals at the same θ
/// ([`replay`]): per step its transition (pooled while Δt repeats), per observation its gain
/// record K, ∂K, S, ∂S (pooled in the steady state). The covariance recursion, the costly
/// part on non-uniform inputs, is then not repeated per residual.
#[derive(Clone, Debug, Default)]
pub(crate) struct Tape {
    d: usize,
    nth: usize,
    transitions: Vec<Transition>,
    /// Per distinct input: its transition's index in `transitions`, or in `flat` for one-block
    /// models with d ≤ 3 (`u32::MAX` for the first input).
    steps: Vec<u32>,
    /// Per observation: its gain record's index.
    observations: Vec<u32>,
    /// Gain records of `d + nth·d + 1 + nth` values each.
    gains: Vec<f64>,
    /// One-block models with H = e₁ and d ≤ 3: the transitions (instead of `transitions`) as
    /// A then every ∂A_j (zeros where θ_j leaves A alone), d² values each, for [`replay`]'s
    /// unrolled loop.
    flat: Vec<f64>,
    /// Per θ_j: whether it leaves every transition in `flat` alone (a variance or the noise),
    /// so the replay skips its ∂A_j m term.
    a_free: Vec<bool>,
}

impl Tape {
    fn record_len(&self) -> usize {
        self.d + self.nth * self.d + 1 + self.nth
    }
    fn gain_count(&self) -> usize {
        self.gains.len() / self.record_len()
    }
    /// Σ log S_i and, per θ, Σ ∂S_i/S_i over the observations: log|B| and tr(B⁻¹ ∂B).
    pub(crate) fn log_det(&self) -> (f64, Vec<f64>) {
        let (d, len) = (self.d, self.record_len());
        let mut ld = 0.0;
        let mut g = vec![0.0; self.nth];
        for &o in &self.observations {
            let rec = &self.gains[o as usize * len..(o as usize + 1) * len];
            let s = rec[d + self.nth * d];
            ld += s.ln();
            for j in 0..self.nth {
                g[j] += rec[d + self.nth * d + 1 + j] / s;
            }
        }
        (ld, g)
    }
}

/// What [`replay`] writes besides its sums, for its C residuals: the whitened innovations
/// (row-major, N observations × C, as the residuals), and the filtered state means (d per
/// input as [`Store::m`], residual by residual: residual c's at c·steps·d).
#[derive(Default)]
pub(crate) struct ReplayOut<'a> {
    pub innovations: Option<&'a mut [f64]>,
    pub filtered: Option<&'a mut [f64]>,
}

/// What [`replay`] sums: per residual Σ v_i²/S_i, and the gradient over all of them.
pub(crate) struct Replayed {
    pub quad: Vec<f64>,
    pub grad: Vec<f64>,
}

/// The filter's mean recursions on C residuals at once with the gains of `tape`: `residuals`
/// is row-major, N observations (sorted like `data`) × `width` = C, so one pass reads the
/// tape once and every observation's C values together. Per residual Σ v_i²/S_i and, when
/// the tape has sensitivities and `grad`, the gradient of −½ Σ_c r_cᵀB⁻¹r_c (without the
/// log-determinant term); whitened innovations and filtered means into `out`.
pub(crate) fn replay(
    model: &Model,
    data: &Data,
    tape: &Tape,
    residuals: &[f64],
    width: usize,
    grad: bool,
    out: ReplayOut<'_>,
) -> Replayed {
    if width == 0 {
        return Replayed { quad: Vec::new(), grad: vec![0.0; if grad { tape.nth } else { 0 }] };
    }
    let plain = model.blocks.len() == 1 && model.h == [0] && !tape.flat.is_empty();
    match model.d {
        1 if plain => replay_fixed::<1>(data, tape, residuals, width, grad, out),
        2 if plain => replay_fixed::<2>(data, tape, residuals, width, grad, out),
        3 if plain => replay_fixed::<3>(data, tape, residuals, width, grad, out),
        _ => replay_blocks(model, data, tape, residuals, width, grad, out),
    }
}

/// [`replay`] for a one-block model with H = e₁ and d = D ≤ 3, from the flat transitions:
/// the residuals in groups of 4 (then 2, then 1), each group's state in fixed-size arrays that
/// the compiler keeps in registers and vectorises across the group.
fn replay_fixed<const D: usize>(
    data: &Data,
    tape: &Tape,
    residuals: &[f64],
    width: usize,
    grad: bool,
    out: ReplayOut<'_>,
) -> Replayed {
    let ReplayOut { mut innovations, mut filtered } = out;
    let nth = if grad { tape.nth } else { 0 };
    let mut quad = vec![0.0; width];
    let mut g = vec![0.0; nth];
    let mut first = 0;
    while first < width {
        let group = Group {
            data,
            tape,
            residuals,
            width,
            first,
            nth,
            quad: &mut quad,
            g: &mut g,
            innovations: innovations.as_deref_mut(),
            filtered: filtered.as_deref_mut(),
        };
        first += match width - first {
            1 => group.run::<D, 1>(),
            2 | 3 => group.run::<D, 2>(),
            _ => group.run::<D, 4>(),
        };
    }
    Replayed { quad, grad: g }
}

/// One group of residuals of [`replay_fixed`], from column `first` of the row-major
/// `residuals` (`width` columns).
struct Group<'a> {
    data: &'a Data,
    tape: &'a Tape,
    residuals: &'a [f64],
    width: usize,
    first: usize,
    nth: usize,
    quad: &'a mut [f64],
    g: &'a mut [f64],
    innovations: Option<&'a mut [f64]>,
    filtered: Option<&'a mut [f64]>,
}

impl Group<'_> {
    /// Runs residuals first..first + B; returns B.
    fn run<const D: usize, const B: usize>(self) -> usize {
        let Group {
            data,
            tape,
            residuals,
            width,
            first,
            nth,
            quad,
            g,
            mut innovations,
            mut filtered,
        } = self;
        let steps = data.times.len();
        let len = tape.record_len();
        let stride = (1 + tape.nth) * D * D;
        let moves: Vec<bool> =
            (0..nth).map(|j| !tape.a_free.get(j).copied().unwrap_or(false)).collect();
        // state means m[a][b] and sensitivities dm[j][a][b] of residual first + b
        let mut m = [[0.0; B]; D];
        let mut dm = vec![[[0.0; B]; D]; nth];
        let mut q = [0.0; B];
        for k in 0..steps {
            let t = tape.steps[k];
            if t != u32::MAX {
                let tr = &tape.flat[t as usize * stride..(t as usize + 1) * stride];
                let mut mp = [[0.0; B]; D];
                for i in 0..D {
                    for l in 0..D {
                        let ail = tr[i * D + l];
                        for b in 0..B {
                            mp[i][b] += ail * m[l][b];
                        }
                    }
                }
                for (j, dmj) in dm.iter_mut().enumerate() {
                    let mut x = [[0.0; B]; D];
                    for i in 0..D {
                        for l in 0..D {
                            let ail = tr[i * D + l];
                            for b in 0..B {
                                x[i][b] += ail * dmj[l][b];
                            }
                        }
                    }
                    if moves[j] {
                        let da = &tr[(1 + j) * D * D..(2 + j) * D * D];
                        for i in 0..D {
                            for l in 0..D {
                                let dail = da[i * D + l];
                                for b in 0..B {
                                    x[i][b] += dail * m[l][b];
                                }
                            }
                        }
                    }
                    *dmj = x;
                }
                m = mp;
            }
            for i in data.starts[k]..data.starts[k + 1] {
                let o = tape.observations[i] as usize;
                let rec = &tape.gains[o * len..(o + 1) * len];
                let s = rec[D + tape.nth * D];
                let inv_s = 1.0 / s;
                let row = &residuals[i * width + first..i * width + first + B];
                let mut v = [0.0; B];
                for b in 0..B {
                    v[b] = row[b] - m[0][b];
                    q[b] += v[b] * v[b] * inv_s;
                }
                if let Some(e) = innovations.as_deref_mut() {
                    let w = 1.0 / s.sqrt();
                    for b in 0..B {
                        e[i * width + first + b] = v[b] * w;
                    }
                }
                for (j, dmj) in dm.iter_mut().enumerate() {
                    // dv = −∂m₀: the gradient of −½ v²/S and the gain's update of ∂m
                    let half_ds = 0.5 * rec[D + tape.nth * D + 1 + j] * inv_s * inv_s;
                    let d0 = dmj[0];
                    let mut gj = 0.0;
                    for b in 0..B {
                        gj += v[b] * d0[b] * inv_s + half_ds * v[b] * v[b];
                    }
                    g[j] += gj;
                    let dk = &rec[D + j * D..D + (j + 1) * D];
                    for a in 0..D {
                        for b in 0..B {
                            dmj[a][b] += dk[a] * v[b] - rec[a] * d0[b];
                        }
                    }
                }
                for a in 0..D {
                    for b in 0..B {
                        m[a][b] += rec[a] * v[b];
                    }
                }
            }
            if let Some(f) = filtered.as_deref_mut() {
                for b in 0..B {
                    for a in 0..D {
                        f[((first + b) * steps + k) * D + a] = m[a][b];
                    }
                }
            }
        }
        quad[first..first + B].copy_from_slice(&q);
        B
    }
}

/// [`replay`] for any block structure, one residual after the other.
fn replay_blocks(
    model: &Model,
    data: &Data,
    tape: &Tape,
    residuals: &[f64],
    width: usize,
    grad: bool,
    out: ReplayOut<'_>,
) -> Replayed {
    let ReplayOut { mut innovations, mut filtered } = out;
    let (n, per) = (data.r.len(), data.times.len() * model.d);
    let nth = if grad { tape.nth } else { 0 };
    let mut quad = Vec::with_capacity(width);
    let mut g = vec![0.0; nth];
    let mut e = innovations.as_ref().map(|_| vec![0.0; n]);
    for c in 0..width {
        let r: Vec<f64> = residuals.iter().skip(c).step_by(width).copied().collect();
        let f = filtered.as_deref_mut().map(|f| &mut f[c * per..(c + 1) * per]);
        quad.push(replay_blocks_one(model, data, tape, &r, nth, &mut g, e.as_deref_mut(), f));
        if let (Some(out), Some(e)) = (innovations.as_deref_mut(), &e) {
            for (o, &v) in out.iter_mut().skip(c).step_by(width).zip(e) {
                *o = v;
            }
        }
    }
    Replayed { quad, grad: g }
}

/// One residual of [`replay_blocks`]: returns Σ v_i²/S_i and adds its gradient to `g`.
#[allow(clippy::too_many_arguments)]
fn replay_blocks_one(
    model: &Model,
    data: &Data,
    tape: &Tape,
    r: &[f64],
    nth: usize,
    g: &mut [f64],
    mut innovations: Option<&mut [f64]>,
    mut filtered: Option<&mut [f64]>,
) -> f64 {
    let d = model.d;
    let len = tape.record_len();
    let h = &model.h;
    let mut m = vec![0.0; d];
    let mut m_old = vec![0.0; d];
    let mut dm = vec![0.0; nth * d];
    let mut tmp = vec![0.0; d];
    let mut quad = 0.0;
    for k in 0..data.times.len() {
        let t = tape.steps[k];
        if t != u32::MAX {
            let tr = &tape.transitions[t as usize];
            m_old.copy_from_slice(&m);
            apply_a(model, &tr.a, &m_old, &mut m);
            for j in 0..nth {
                let dmj = &mut dm[j * d..(j + 1) * d];
                tmp.copy_from_slice(dmj);
                apply_a(model, &tr.a, &tmp, dmj);
                if let Some(da) = tr.da.get(j).and_then(|x| x.as_ref()) {
                    let b = &model.blocks[model.derivs[j].block];
                    add_block_apply(da, b.offset, b.size, &m_old, dmj);
                }
            }
        }
        for i in data.starts[k]..data.starts[k + 1] {
            let o = tape.observations[i] as usize;
            let rec = &tape.gains[o * len..(o + 1) * len];
            let (kg, rest) = rec.split_at(d);
            let (dk, rest) = rest.split_at(tape.nth * d);
            let s = rest[0];
            let ds = &rest[1..];
            let v = r[i] - h.iter().map(|&c| m[c]).sum::<f64>();
            quad += v * v / s;
            if let Some(e) = innovations.as_deref_mut() {
                e[i] = v / s.sqrt();
            }
            for j in 0..nth {
                let dmj = &mut dm[j * d..(j + 1) * d];
                let dv = -h.iter().map(|&c| dmj[c]).sum::<f64>();
                g[j] += -v * dv / s + 0.5 * v * v * ds[j] / (s * s);
                for a in 0..d {
                    dmj[a] += dk[j * d + a] * v + kg[a] * dv;
                }
            }
            for a in 0..d {
                m[a] += kg[a] * v;
            }
        }
        if let Some(f) = filtered.as_deref_mut() {
            f[k * d..(k + 1) * d].copy_from_slice(&m);
        }
    }
    quad
}

/// The steady state of a one-block model with H = e₁ and d ≤ 3 in fixed-size arrays: the
/// mean recursions of [`filter`]'s frozen steps, unrolled by the compiler.
struct Steady<'a> {
    a: &'a [f64],
    da: &'a [Option<Vec<f64>>],
    k: &'a [f64],
    dk: &'a [f64],
    s: f64,
    ds: &'a [f64],
    dt: f64,
    r: f64,
}

impl Steady<'_> {
    /// Runs from step `k0` while Δt, the single observation and its R stay those of the
    /// steady state; returns the first step it did not take.
    #[allow(clippy::too_many_arguments)]
    fn run<const D: usize>(
        &self,
        data: &Data,
        obs_r: &dyn Fn(usize) -> f64,
        k0: usize,
        m: &mut [f64],
        dm: &mut [f64],
        lml: &mut f64,
        g: &mut [f64],
        store: &mut Option<&mut Store>,
        innovations: &mut Option<&mut Vec<f64>>,
    ) -> usize {
        let nth = g.len();
        let mut a = [[0.0; D]; D];
        for i in 0..D {
            for j in 0..D {
                a[i][j] = self.a[i * D + j];
            }
        }
        let mut kk = [0.0; D];
        kk.copy_from_slice(&self.k[..D]);
        let mut mm = [0.0; D];
        mm.copy_from_slice(&m[..D]);
        let mut dmm: Vec<[f64; D]> = (0..nth)
            .map(|j| {
                let mut v = [0.0; D];
                v.copy_from_slice(&dm[j * D..(j + 1) * D]);
                v
            })
            .collect();
        let dkk: Vec<[f64; D]> = (0..nth)
            .map(|j| {
                let mut v = [0.0; D];
                v.copy_from_slice(&self.dk[j * D..(j + 1) * D]);
                v
            })
            .collect();
        let daa: Vec<Option<[[f64; D]; D]>> = (0..nth)
            .map(|j| {
                self.da.get(j).and_then(|x| x.as_ref()).map(|x| {
                    let mut v = [[0.0; D]; D];
                    for i in 0..D {
                        for l in 0..D {
                            v[i][l] = x[i * D + l];
                        }
                    }
                    v
                })
            })
            .collect();
        let (s, ln_s) = (self.s, self.s.ln());
        let inv_s = 1.0 / s;
        let sqrt_s = s.sqrt();
        // per-step constants of the gradient: −½ ∂S/S and ½ ∂S/S²
        let c0: Vec<f64> = self.ds.iter().map(|d| -0.5 * d * inv_s).collect();
        let c2: Vec<f64> = self.ds.iter().map(|d| 0.5 * d * inv_s * inv_s).collect();
        let mut acc = 0.0;
        let mut gacc = vec![0.0; nth];
        let mut k = k0;
        let nt = data.times.len();
        let last_idx = store.as_ref().and_then(|st| st.p_idx.last().copied());
        while k < nt {
            let (t0, t1) = (data.times[k - 1], data.times[k]);
            let s0 = data.starts[k];
            if !(same_step(t1 - t0, self.dt, t0, t1)
                && data.starts[k + 1] - s0 == 1
                && obs_r(s0) == self.r)
            {
                break;
            }
            let mut mp = [0.0; D];
            for i in 0..D {
                for l in 0..D {
                    mp[i] += a[i][l] * mm[l];
                }
            }
            let v = data.r[s0] - mp[0];
            acc += v * v;
            if let Some(e) = innovations.as_deref_mut() {
                e.push(v / sqrt_s);
            }
            for j in 0..nth {
                let dmj = &mut dmm[j];
                let mut dp = [0.0; D];
                for i in 0..D {
                    for l in 0..D {
                        dp[i] += a[i][l] * dmj[l];
                    }
                }
                if let Some(da) = &daa[j] {
                    for i in 0..D {
                        for l in 0..D {
                            dp[i] += da[i][l] * mm[l];
                        }
                    }
                }
                let dv = -dp[0];
                for i in 0..D {
                    dmj[i] = dp[i] + dkk[j][i] * v + kk[i] * dv;
                }
                gacc[j] += -v * dv * inv_s + c2[j] * v * v;
            }
            for i in 0..D {
                mm[i] = mp[i] + kk[i] * v;
            }
            if let Some(st) = store.as_deref_mut() {
                st.m.extend_from_slice(&mm);
                st.p_idx.push(last_idx.expect("a stored step before a steady one"));
            }
            k += 1;
        }
        let steps = (k - k0) as f64;
        *lml -= 0.5 * (steps * (LN_2PI + ln_s) + acc * inv_s);
        for j in 0..nth {
            g[j] += gacc[j] + steps * c0[j];
        }
        m[..D].copy_from_slice(&mm);
        for j in 0..nth {
            dm[j * D..(j + 1) * D].copy_from_slice(&dmm[j]);
        }
        k
    }
}

fn close(a: &[f64], b: &[f64]) -> bool {
    let scale = a.iter().fold(0.0f64, |s, v| s.max(v.abs()));
    a.iter().zip(b).all(|(x, y)| (x - y).abs() <= STEADY * scale)
}

/// out = A x (A block-diagonal).
#[inline]
pub(crate) fn apply_a(model: &Model, a: &[Vec<f64>], x: &[f64], out: &mut [f64]) {
    for (b, ab) in model.blocks.iter().zip(a) {
        let (o, n) = (b.offset, b.size);
        for i in 0..n {
            let row = &ab[i * n..(i + 1) * n];
            out[o + i] = row.iter().zip(&x[o..o + n]).map(|(p, q)| p * q).sum();
        }
    }
}

/// out[block] += M x[block] for a block-local M.
#[inline]
fn add_block_apply(mb: &[f64], o: usize, n: usize, x: &[f64], out: &mut [f64]) {
    for i in 0..n {
        let row = &mb[i * n..(i + 1) * n];
        out[o + i] += row.iter().zip(&x[o..o + n]).map(|(p, q)| p * q).sum::<f64>();
    }
}

/// out = A M (block rows), M d × d.
pub(crate) fn a_times(model: &Model, a: &[Vec<f64>], mat: &[f64], out: &mut [f64]) {
    let d = model.d;
    for (b, ab) in model.blocks.iter().zip(a) {
        let (o, n) = (b.offset, b.size);
        for i in 0..n {
            let orow = &mut out[(o + i) * d..(o + i + 1) * d];
            orow.iter_mut().for_each(|x| *x = 0.0);
            for k in 0..n {
                let aik = ab[i * n + k];
                if aik == 0.0 {
                    continue;
                }
                let mrow = &mat[(o + k) * d..(o + k + 1) * d];
                for (x, y) in orow.iter_mut().zip(mrow) {
                    *x += aik * y;
                }
            }
        }
    }
}

/// out = M Aᵀ (block columns), M d × d.
pub(crate) fn times_at(model: &Model, a: &[Vec<f64>], mat: &[f64], out: &mut [f64]) {
    let d = model.d;
    for i in 0..d {
        let mrow = &mat[i * d..(i + 1) * d];
        for (b, ab) in model.blocks.iter().zip(a) {
            let (o, n) = (b.offset, b.size);
            for l in 0..n {
                let arow = &ab[l * n..(l + 1) * n];
                out[i * d + o + l] = arow.iter().zip(&mrow[o..o + n]).map(|(p, q)| p * q).sum();
            }
        }
    }
}

/// Add a block-local matrix into the full one.
pub(crate) fn add_block(model: &Model, blocks: &[Vec<f64>], out: &mut [f64]) {
    let d = model.d;
    for (b, q) in model.blocks.iter().zip(blocks) {
        let (o, n) = (b.offset, b.size);
        for i in 0..n {
            for j in 0..n {
                out[(o + i) * d + o + j] += q[i * n + j];
            }
        }
    }
}

/// [`predict`] for a one-block model of d = D ≤ 3 states, in fixed-size arrays (∂m only with
/// `means`: `dm` is empty without).
fn predict_fixed<const D: usize>(
    disc: &Discrete,
    m: &mut [f64],
    p: &mut [f64],
    dm: &mut [f64],
    dp: &mut [f64],
    nth: usize,
    means: bool,
) {
    let load = |v: &[f64]| {
        let mut x = [[0.0; D]; D];
        for i in 0..D {
            for l in 0..D {
                x[i][l] = v[i * D + l];
            }
        }
        x
    };
    let a = load(&disc.a[0]);
    let mut m_old = [0.0; D];
    m_old.copy_from_slice(&m[..D]);
    for i in 0..D {
        m[i] = (0..D).map(|l| a[i][l] * m_old[l]).sum();
    }
    // W = A P (kept: ∂A P Aᵀ = ∂A Wᵀ)
    let p0 = load(&p[..D * D]);
    let mut w = [[0.0; D]; D];
    for i in 0..D {
        for l in 0..D {
            w[i][l] = (0..D).map(|k| a[i][k] * p0[k][l]).sum();
        }
    }
    let q = &disc.q[0];
    for i in 0..D {
        for l in i..D {
            let v = 0.5
                * ((0..D).map(|k| w[i][k] * a[l][k]).sum::<f64>()
                    + (0..D).map(|k| w[l][k] * a[i][k]).sum::<f64>()
                    + q[i * D + l]
                    + q[l * D + i]);
            p[i * D + l] = v;
            p[l * D + i] = v;
        }
    }
    for j in 0..nth {
        let mut x = [0.0; D];
        if means {
            for i in 0..D {
                x[i] = (0..D).map(|l| a[i][l] * dm[j * D + l]).sum();
            }
        }
        let dpj = &mut dp[j * D * D..(j + 1) * D * D];
        let dp0 = load(dpj);
        let mut v = [[0.0; D]; D];
        for i in 0..D {
            for l in 0..D {
                v[i][l] = (0..D).map(|k| a[i][k] * dp0[k][l]).sum();
            }
        }
        let mut out = [[0.0; D]; D];
        for i in 0..D {
            for l in 0..D {
                out[i][l] = (0..D).map(|k| v[i][k] * a[l][k]).sum();
            }
        }
        if let Some(da) = disc.da.get(j).and_then(|x| x.as_ref()) {
            let da = load(da);
            for i in 0..D {
                if means {
                    x[i] += (0..D).map(|l| da[i][l] * m_old[l]).sum::<f64>();
                }
                for l in 0..D {
                    let t: f64 = (0..D).map(|k| da[i][k] * w[l][k]).sum();
                    out[i][l] += t;
                    out[l][i] += t;
                }
            }
        }
        if let Some(dq) = disc.dq.get(j).and_then(|x| x.as_ref()) {
            for i in 0..D {
                for l in 0..D {
                    out[i][l] += dq[i * D + l];
                }
            }
        }
        if means {
            dm[j * D..(j + 1) * D].copy_from_slice(&x);
        }
        for i in 0..D {
            for l in i..D {
                let s = 0.5 * (out[i][l] + out[l][i]);
                dpj[i * D + l] = s;
                dpj[l * D + i] = s;
            }
        }
    }
}

/// Prediction step with sensitivities: m ← A m, P ← A P Aᵀ + Q, and per θ_j
/// ∂m ← A ∂m + ∂A m (with `means`), ∂P ← A ∂P Aᵀ + ∂A P Aᵀ + A P ∂Aᵀ + ∂Q.
#[allow(clippy::too_many_arguments)]
fn predict(
    model: &Model,
    disc: &Discrete,
    m: &mut [f64],
    p: &mut [f64],
    dm: &mut [f64],
    dp: &mut [f64],
    nth: usize,
    means: bool,
    w: &mut [f64],
    v2: &mut [f64],
    m_old: &mut [f64],
) {
    let d = model.d;
    let d2 = d * d;
    m_old.copy_from_slice(m);
    apply_a(model, &disc.a, m_old, m);
    // W = A P (kept: ∂A P Aᵀ = ∂A Wᵀ)
    a_times(model, &disc.a, p, w);
    times_at(model, &disc.a, w, p);
    add_block(model, &disc.q, p);
    symmetrise(p, d);
    for j in 0..nth {
        // the mean sensitivity, with `means` (`dm` is empty without)
        let mut dmj = if means { Some(&mut dm[j * d..(j + 1) * d]) } else { None };
        if let Some(dmj) = dmj.as_deref_mut() {
            let mut tmp = [0.0; 64];
            let tmp: &mut [f64] = if d <= 64 { &mut tmp[..d] } else { &mut vec![0.0; d] };
            tmp.copy_from_slice(dmj);
            apply_a(model, &disc.a, tmp, dmj);
        }
        let dpj = &mut dp[j * d2..(j + 1) * d2];
        a_times(model, &disc.a, dpj, v2);
        times_at(model, &disc.a, v2, dpj);
        if j < model.derivs.len() {
            let dv = model.derivs[j];
            if let Some(da) = disc.da.get(j).and_then(|x| x.as_ref()) {
                let b = &model.blocks[dv.block];
                let (o, n) = (b.offset, b.size);
                if let Some(dmj) = dmj {
                    add_block_apply(da, o, n, m_old, dmj);
                }
                // X[i][l] = Σ_k ∂A[i][k] W[l][k] for rows i of the block; ∂P += X + Xᵀ
                for i in 0..n {
                    for l in 0..d {
                        let x: f64 = (0..n).map(|k| da[i * n + k] * w[l * d + o + k]).sum();
                        dpj[(o + i) * d + l] += x;
                        dpj[l * d + o + i] += x;
                    }
                }
            }
            if let Some(dq) = disc.dq.get(j).and_then(|x| x.as_ref()) {
                let b = &model.blocks[dv.block];
                let (o, n) = (b.offset, b.size);
                for i in 0..n {
                    for l in 0..n {
                        dpj[(o + i) * d + o + l] += dq[i * n + l];
                    }
                }
            }
            debug_assert!(
                !matches!(dv.kind, DerivKind::White(_))
                    || disc.da.get(j).is_none_or(|x| x.is_none())
            );
        }
        symmetrise(dpj, d);
    }
}

fn symmetrise(p: &mut [f64], d: usize) {
    for a in 0..d {
        for b in a + 1..d {
            let x = 0.5 * (p[a * d + b] + p[b * d + a]);
            p[a * d + b] = x;
            p[b * d + a] = x;
        }
    }
}

/// Smoothed moments at every distinct input.
#[derive(Clone, Debug, Default)]
pub(crate) struct Smoothed {
    pub m: Vec<f64>,
    pub p_idx: Vec<u32>,
    pub pool: Vec<f64>,
}

/// The smoother's mean recursion at one θ, which is the same for every residual:
/// ms_k = C_k m_k + Gᵀ_k ms_{k+1} with C_k = I − G_kᵀ A_k (m_k filtered, A_k the transition to
/// input k + 1, G_k the RTS gain), two d × d matrices per step (row-major).
#[derive(Default)]
pub(crate) struct MeanSmoother {
    d: usize,
    c: Vec<f64>,
    gt: Vec<f64>,
}

impl MeanSmoother {
    /// Smoothed means (d per input) from the filtered means `filtered` of any residual.
    pub(crate) fn run(&self, filtered: &[f64]) -> Vec<f64> {
        let d = self.d;
        let t = filtered.len() / d.max(1);
        let mut out = filtered.to_vec();
        for k in (0..t.saturating_sub(1)).rev() {
            let (c, gt) =
                (&self.c[k * d * d..(k + 1) * d * d], &self.gt[k * d * d..(k + 1) * d * d]);
            let (head, next) = out.split_at_mut((k + 1) * d);
            let mk = &filtered[k * d..(k + 1) * d];
            for i in 0..d {
                head[k * d + i] =
                    (0..d).map(|l| c[i * d + l] * mk[l] + gt[i * d + l] * next[l]).sum::<f64>();
            }
        }
        out
    }
}

/// Rauch–Tung–Striebel backward pass over the filtered moments.
pub(crate) fn smooth(model: &Model, times: &[f64], f: &Store) -> Result<Smoothed> {
    smooth_recording(model, times, f, None)
}

/// [`smooth`], also recording its mean recursion into `means` (for other residuals at the
/// same θ: [`MeanSmoother::run`]).
pub(crate) fn smooth_recording(
    model: &Model,
    times: &[f64],
    f: &Store,
    mut means: Option<&mut MeanSmoother>,
) -> Result<Smoothed> {
    let d = model.d;
    let d2 = d * d;
    let t = times.len();
    let mut out = Smoothed { m: vec![0.0; t * d], p_idx: vec![0; t], pool: Vec::new() };
    out.m[(t - 1) * d..].copy_from_slice(&f.m[(t - 1) * d..]);
    let last = f.p_idx[t - 1] as usize;
    out.pool.extend_from_slice(&f.pool[last * d2..(last + 1) * d2]);
    out.p_idx[t - 1] = 0;
    let mut disc = Discrete::default();
    let mut disc_dt = f64::NAN;
    let mut pp = vec![0.0; d2];
    let mut w = vec![0.0; d2];
    let mut gain = vec![0.0; d2];
    let mut mp = vec![0.0; d];
    let mut diff = vec![0.0; d2];
    let mut tmp = vec![0.0; d2];
    let mut ps = vec![0.0; d2];
    let mut prev_key: Option<(u32, bool)> = None;
    if let Some(ms) = means.as_deref_mut() {
        *ms = MeanSmoother { d, c: vec![0.0; (t - 1) * d2], gt: vec![0.0; (t - 1) * d2] };
    }
    let (mut unit, mut a_unit) = (vec![0.0; d], vec![0.0; d]);
    for k in (0..t - 1).rev() {
        let dt = times[k + 1] - times[k];
        let same = same_step(dt, disc_dt, times[k], times[k + 1]);
        if !same {
            model.discretise_into(dt, false, &mut disc);
            disc_dt = dt;
        }
        let pk = &f.pool[f.p_idx[k] as usize * d2..(f.p_idx[k] as usize + 1) * d2];
        let mk = &f.m[k * d..(k + 1) * d];
        apply_a(model, &disc.a, mk, &mut mp);
        a_times(model, &disc.a, pk, &mut w); // W = A P_k
        times_at(model, &disc.a, &w, &mut pp);
        add_block(model, &disc.q, &mut pp);
        symmetrise(&mut pp, d);
        // G = P_k Aᵀ P⁻⁻¹ = (P⁻⁻¹ W)ᵀ
        let chol = cholesky(&pp, d)?;
        gain.copy_from_slice(&w);
        chol_solve_columns(&chol, d, &mut gain); // rows of P⁻⁻¹ W … gain = P⁻⁻¹ W (d × d)
                                                 // ms_k = m_k + G (ms_{k+1} − m⁻) with G = gainᵀ
        let next_idx = out.p_idx[k + 1] as usize;
        for i in 0..d {
            let mut acc = mk[i];
            for l in 0..d {
                acc += gain[l * d + i] * (out.m[(k + 1) * d + l] - mp[l]);
            }
            out.m[k * d + i] = acc;
        }
        if let Some(ms) = means.as_deref_mut() {
            // C = I − Gᵀ A: the columns of A are A applied to the unit vectors
            let (c, gt) = (&mut ms.c[k * d2..(k + 1) * d2], &mut ms.gt[k * d2..(k + 1) * d2]);
            for col in 0..d {
                unit.iter_mut()
                    .enumerate()
                    .for_each(|(i, x)| *x = if i == col { 1.0 } else { 0.0 });
                apply_a(model, &disc.a, &unit, &mut a_unit);
                for i in 0..d {
                    let gta: f64 = (0..d).map(|l| gain[l * d + i] * a_unit[l]).sum();
                    c[i * d + col] = if i == col { 1.0 } else { 0.0 } - gta;
                    gt[i * d + col] = gain[col * d + i];
                }
            }
        }
        // Ps_k = P_k + G (Ps_{k+1} − P⁻) Gᵀ
        let psn = &out.pool[next_idx * d2..(next_idx + 1) * d2];
        for i in 0..d2 {
            diff[i] = psn[i] - pp[i];
        }
        // tmp = diff · gain  (= (Ps − P⁻) Gᵀ), then ps = P_k + Gᵀᵀ tmp = P_k + gainᵀ tmp
        for i in 0..d {
            for j in 0..d {
                tmp[i * d + j] = (0..d).map(|l| diff[i * d + l] * gain[l * d + j]).sum();
            }
        }
        for i in 0..d {
            for j in 0..d {
                ps[i * d + j] =
                    pk[i * d + j] + (0..d).map(|l| gain[l * d + i] * tmp[l * d + j]).sum::<f64>();
            }
        }
        symmetrise(&mut ps, d);
        let key = (f.p_idx[k], same);
        let reuse = prev_key == Some(key) && f.p_idx[k] == f.p_idx[k + 1] && close(&ps, psn);
        prev_key = Some(key);
        if reuse {
            out.p_idx[k] = next_idx as u32;
        } else {
            out.p_idx[k] = (out.pool.len() / d2) as u32;
            out.pool.extend_from_slice(&ps);
        }
    }
    Ok(out)
}

/// Lower Cholesky factor of a small SPD matrix, with jitter escalated from 1e-14 of the mean
/// diagonal when the matrix is singular to rounding.
pub(crate) fn cholesky(a: &[f64], d: usize) -> Result<Vec<f64>> {
    let mean = (0..d).map(|i| a[i * d + i].abs()).sum::<f64>() / d as f64;
    let mut jitter = 0.0;
    loop {
        if let Some(l) = try_cholesky(a, d, jitter) {
            return Ok(l);
        }
        jitter = if jitter == 0.0 { 1e-14 * mean.max(f64::MIN_POSITIVE) } else { jitter * 10.0 };
        if jitter > 1e-6 * mean.max(f64::MIN_POSITIVE) {
            return Err(Error::NotPositiveDefinite {
                what: "the predicted state covariance of the smoother".into(),
                max_jitter: jitter,
            });
        }
    }
}

fn try_cholesky(a: &[f64], d: usize, jitter: f64) -> Option<Vec<f64>> {
    let mut l = vec![0.0; d * d];
    for j in 0..d {
        let mut s =
            a[j * d + j] + jitter - (0..j).map(|k| l[j * d + k] * l[j * d + k]).sum::<f64>();
        if !(s > 0.0 && s.is_finite()) {
            return None;
        }
        s = s.sqrt();
        l[j * d + j] = s;
        for i in j + 1..d {
            let v = a[i * d + j] - (0..j).map(|k| l[i * d + k] * l[j * d + k]).sum::<f64>();
            l[i * d + j] = v / s;
        }
    }
    Some(l)
}

/// b ← (L Lᵀ)⁻¹ b for a d × d right-hand side b (row-major, columns solved together).
pub(crate) fn chol_solve_columns(l: &[f64], d: usize, b: &mut [f64]) {
    let ncol = b.len() / d;
    for c in 0..ncol {
        // forward
        for i in 0..d {
            let mut v = b[i * ncol + c];
            for k in 0..i {
                v -= l[i * d + k] * b[k * ncol + c];
            }
            b[i * ncol + c] = v / l[i * d + i];
        }
        // backward
        for i in (0..d).rev() {
            let mut v = b[i * ncol + c];
            for k in i + 1..d {
                v -= l[k * d + i] * b[k * ncol + c];
            }
            b[i * ncol + c] = v / l[i * d + i];
        }
    }
}

/// Posterior mean and covariance of the state at `q` (H applied by the caller).
pub(crate) fn state_at(
    model: &Model,
    times: &[f64],
    f: &Store,
    s: &Smoothed,
    q: f64,
) -> Result<(Vec<f64>, Vec<f64>)> {
    let d = model.d;
    let d2 = d * d;
    let t = times.len();
    let k = times.partition_point(|&x| x <= q);
    let sm = |i: usize| -> (&[f64], &[f64]) {
        let pi = s.p_idx[i] as usize;
        (&s.m[i * d..(i + 1) * d], &s.pool[pi * d2..(pi + 1) * d2])
    };
    if k > 0 && times[k - 1] == q {
        let (m, p) = sm(k - 1);
        return Ok((m.to_vec(), p.to_vec()));
    }
    let mut mq = vec![0.0; d];
    let mut pq = vec![0.0; d2];
    let mut w = vec![0.0; d2];
    if k == t {
        // beyond the last input: predict forward from the smoothed (= filtered) last state
        let disc = model.discretise(q - times[t - 1], false);
        let (m, p) = sm(t - 1);
        apply_a(model, &disc.a, m, &mut mq);
        a_times(model, &disc.a, p, &mut w);
        times_at(model, &disc.a, &w, &mut pq);
        add_block(model, &disc.q, &mut pq);
        symmetrise(&mut pq, d);
        return Ok((mq, pq));
    }
    if k == 0 {
        pq.copy_from_slice(&model.p_inf);
    } else {
        let disc = model.discretise(q - times[k - 1], false);
        let pi = f.p_idx[k - 1] as usize;
        apply_a(model, &disc.a, &f.m[(k - 1) * d..k * d], &mut mq);
        a_times(model, &disc.a, &f.pool[pi * d2..(pi + 1) * d2], &mut w);
        times_at(model, &disc.a, &w, &mut pq);
        add_block(model, &disc.q, &mut pq);
        symmetrise(&mut pq, d);
    }
    // one smoother step from the next input
    let disc = model.discretise(times[k] - q, false);
    let mut mp = vec![0.0; d];
    let mut pp = vec![0.0; d2];
    apply_a(model, &disc.a, &mq, &mut mp);
    a_times(model, &disc.a, &pq, &mut w);
    times_at(model, &disc.a, &w, &mut pp);
    add_block(model, &disc.q, &mut pp);
    symmetrise(&mut pp, d);
    let chol = cholesky(&pp, d)?;
    let mut gain = w.clone();
    chol_solve_columns(&chol, d, &mut gain);
    let (msn, psn) = sm(k);
    let mut out_m = mq.clone();
    for i in 0..d {
        for l in 0..d {
            out_m[i] += gain[l * d + i] * (msn[l] - mp[l]);
        }
    }
    let mut tmp = vec![0.0; d2];
    for i in 0..d {
        for j in 0..d {
            tmp[i * d + j] =
                (0..d).map(|l| (psn[i * d + l] - pp[i * d + l]) * gain[l * d + j]).sum();
        }
    }
    let mut out_p = pq;
    for i in 0..d {
        for j in 0..d {
            out_p[i * d + j] += (0..d).map(|l| gain[l * d + i] * tmp[l * d + j]).sum::<f64>();
        }
    }
    symmetrise(&mut out_p, d);
    Ok((out_m, out_p))
}

/// [`state_at`] for a one-block model without a periodic factor (d ≤ 3, H = e₁), in fixed
/// storage: H m and H P Hᵀ of the posterior at `q`.
pub(crate) fn value_at_plain(
    model: &Model,
    times: &[f64],
    f: &Store,
    s: &Smoothed,
    q: f64,
    k: usize,
) -> Result<(f64, f64)> {
    let (d, lambda, sigma2, matern) = model.blocks[0].plain().expect("a plain block");
    let d2 = d * d;
    let t = times.len();
    debug_assert_eq!(k, times.partition_point(|&x| x <= q));
    let step = |dt: f64| super::sde::matern_aq(d, lambda * dt, sigma2, matern);
    // m ← A m, P ← A P Aᵀ + Q, returning W = A P too
    let predict = |a: &[f64; 9], qm: &[f64; 9], m: &[f64], p: &[f64]| {
        let mut mo = [0.0; 3];
        let mut w = [0.0; 9];
        let mut po = [0.0; 9];
        for i in 0..d {
            mo[i] = (0..d).map(|l| a[i * d + l] * m[l]).sum();
            for j in 0..d {
                w[i * d + j] = (0..d).map(|l| a[i * d + l] * p[l * d + j]).sum();
            }
        }
        for i in 0..d {
            for j in 0..d {
                po[i * d + j] =
                    (0..d).map(|l| w[i * d + l] * a[j * d + l]).sum::<f64>() + qm[i * d + j];
            }
        }
        for i in 0..d {
            for j in i + 1..d {
                let x = 0.5 * (po[i * d + j] + po[j * d + i]);
                po[i * d + j] = x;
                po[j * d + i] = x;
            }
        }
        (mo, po, w)
    };
    let sm = |i: usize| -> (&[f64], &[f64]) {
        let pi = s.p_idx[i] as usize;
        (&s.m[i * d..(i + 1) * d], &s.pool[pi * d2..(pi + 1) * d2])
    };
    if k > 0 && times[k - 1] == q {
        let (m, p) = sm(k - 1);
        return Ok((m[0], p[0]));
    }
    if k == t {
        let (a, qm) = step(q - times[t - 1]);
        let (m, p) = sm(t - 1);
        let (mo, po, _) = predict(&a, &qm, m, p);
        return Ok((mo[0], po[0]));
    }
    let (mq, pq) = if k == 0 {
        let mut p = [0.0; 9];
        p[..d2].copy_from_slice(&model.p_inf[..d2]);
        ([0.0; 3], p)
    } else {
        let (a, qm) = step(q - times[k - 1]);
        let pi = f.p_idx[k - 1] as usize;
        let (mo, po, _) =
            predict(&a, &qm, &f.m[(k - 1) * d..k * d], &f.pool[pi * d2..(pi + 1) * d2]);
        (mo, po)
    };
    let (a, qm) = step(times[k] - q);
    let (mp, pp, w) = predict(&a, &qm, &mq, &pq);
    // G = P_q Aᵀ P⁻⁻¹ = (P⁻⁻¹ W)ᵀ; only row 0 of G is needed for H m and H P Hᵀ
    let mut gain = [0.0; 9];
    gain[..d2].copy_from_slice(&w[..d2]);
    match small_cholesky(&pp, d) {
        Some(l) => chol_solve_columns(&l[..d2], d, &mut gain[..d2]),
        None => chol_solve_columns(&cholesky(&pp[..d2], d)?, d, &mut gain[..d2]),
    }
    let (msn, psn) = sm(k);
    let mut g0 = [0.0; 3];
    for l in 0..d {
        g0[l] = gain[l * d];
    }
    let mean = mq[0] + (0..d).map(|l| g0[l] * (msn[l] - mp[l])).sum::<f64>();
    let mut var = pq[0];
    for i in 0..d {
        for j in 0..d {
            var += g0[i] * (psn[i * d + j] - pp[i * d + j]) * g0[j];
        }
    }
    Ok((mean, var))
}

/// Cholesky factor of a d ≤ 3 SPD matrix in fixed storage; `None` when it needs jitter.
fn small_cholesky(a: &[f64; 9], d: usize) -> Option<[f64; 9]> {
    let mut l = [0.0; 9];
    for j in 0..d {
        let s = a[j * d + j] - (0..j).map(|k| l[j * d + k] * l[j * d + k]).sum::<f64>();
        if !(s > 0.0 && s.is_finite()) {
            return None;
        }
        let s = s.sqrt();
        l[j * d + j] = s;
        for i in j + 1..d {
            l[i * d + j] =
                (a[i * d + j] - (0..j).map(|k| l[i * d + k] * l[j * d + k]).sum::<f64>()) / s;
        }
    }
    Some(l)
}
