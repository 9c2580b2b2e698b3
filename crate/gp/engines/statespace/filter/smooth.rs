//! The Rauch–Tung–Striebel smoother over the filtered moments.

use super::predict::{a_times, add_block, apply_a, symmetrise, times_at};
use super::{close, same_step, Store};
use crate::error::{Error, Result};
use crate::gp::engines::statespace::sde::{Discrete, Model};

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
