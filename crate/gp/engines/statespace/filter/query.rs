//! The posterior state at an arbitrary input: a prediction from the filtered moments before it
//! and one smoother step from the smoothed moments after it.

use super::predict::{a_times, add_block, apply_a, symmetrise, times_at};
use super::smooth::{chol_solve_columns, cholesky, Smoothed};
use super::Store;
use crate::error::Result;
use crate::gp::engines::statespace::sde::Model;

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
    let step =
        |dt: f64| crate::gp::engines::statespace::sde::matern_aq(d, lambda * dt, sigma2, matern);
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
