//! The Kalman prediction step with its θ-sensitivities, and the block-diagonal products it is
//! made of.

use crate::gp::engines::statespace::sde::{DerivKind, Discrete, Model};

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
pub(super) fn add_block_apply(mb: &[f64], o: usize, n: usize, x: &[f64], out: &mut [f64]) {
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
pub(super) fn predict_fixed<const D: usize>(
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
pub(super) fn predict(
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

pub(super) fn symmetrise(p: &mut [f64], d: usize) {
    for a in 0..d {
        for b in a + 1..d {
            let x = 0.5 * (p[a * d + b] + p[b * d + a]);
            p[a * d + b] = x;
            p[b * d + a] = x;
        }
    }
}
