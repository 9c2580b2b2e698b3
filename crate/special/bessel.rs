//! Exponentially scaled modified Bessel functions of the first kind, e^{−z}·I_j(z), for the
//! line spectrum of the periodic kernel, S_0 = F{k} of thesis eq. 3.18 (scipy.special.ive).
//!
//! With z = 1/ℓ² the periodic kernel is k(τ) = σ²·exp(−2 sin²(πτ/p)/ℓ²) = σ² e^{−z} e^{z cos(2πτ/p)},
//! and the generating function e^{z cos θ} = I₀(z) + 2 Σ_{j≥1} I_j(z) cos(jθ) turns it into a
//! sum of cosines: lines at f = ±j/p of power σ² e^{−z} I_j(z). I_j(z) alone overflows for
//! z ≳ 700 (ℓ ≲ 0.04), so only the scaled values are ever formed.
//!
//! Method: Miller's backward recurrence. I_j is the minimal solution of
//! I_{j−1}(z) = I_{j+1}(z) + (2j/z)·I_j(z) as j → ∞, so running it downwards from a start far
//! above the significant orders is stable; the arbitrary start values are normalised with the
//! same identity at θ = 0: e^{−z}(I₀ + 2 Σ_{j≥1} I_j) = 1. No power series, no overflow, and
//! the normalisation makes the lines sum to σ² to rounding.

use crate::error::{Error, Result};

/// Largest recurrence length accepted (memory: 8 bytes per order).
pub const MAX_ORDERS: usize = 4_000_000;

/// Start order of the recurrence for values needed up to order `jmax`: I_j/I_0 behaves like
/// exp(−j²/(2z)) for j ≪ z and falls faster than any exponential for j ≫ z, so
/// √(200 z) + 40 orders above `jmax` put the start values below e^{−100} of the result.
fn start_order(z: f64, jmax: usize) -> usize {
    jmax + 40 + (200.0 * z).sqrt().ceil() as usize
}

/// e^{−z}·I_j(z) for j = 0..=jmax (z ≥ 0, finite).
pub fn ive_orders(z: f64, jmax: usize) -> Result<Vec<f64>> {
    if !(z.is_finite() && z >= 0.0) {
        return Err(Error::field("z", format!("a finite number >= 0 (got {z})")));
    }
    if z == 0.0 {
        // I_0(0) = 1, I_j(0) = 0 for j ≥ 1.
        let mut v = vec![0.0; jmax + 1];
        v[0] = 1.0;
        return Ok(v);
    }
    let n = start_order(z, jmax);
    if n > MAX_ORDERS {
        return Err(Error::field(
            "lengthscale",
            format!("a periodic lengthscale that needs at most {MAX_ORDERS} Bessel orders (z = 1/ℓ² = {z:e} needs about {n}); its spectrum has too many lines to list"),
        ));
    }
    let mut f = vec![0.0; n + 1];
    let (mut next, mut cur) = (0.0_f64, 1e-300_f64); // f_{n+1}, f_n
    f[n] = cur;
    for k in (1..=n).rev() {
        let prev = next + (2.0 * k as f64 / z) * cur; // f_{k−1}
        next = cur;
        cur = prev;
        f[k - 1] = cur;
        if cur > 1e250 {
            // Rescale everything computed so far; the smallest entries underflow to 0, which
            // is harmless: they are below 1e-500 of the result.
            for v in &mut f[k - 1..] {
                *v *= 1e-250;
            }
            next *= 1e-250;
            cur = f[k - 1];
        }
    }
    let sum: f64 = f[0] + 2.0 * f[1..].iter().sum::<f64>();
    if !(sum.is_finite() && sum > 0.0) {
        return Err(Error::Numerical {
            what: format!("Bessel recurrence at z = {z:e} did not normalise"),
        });
    }
    f.truncate(jmax + 1);
    for v in &mut f {
        *v /= sum;
    }
    Ok(f)
}

/// e^{−z}·I_j(z) for every order whose line matters: j = 0..J with the two-sided tail
/// 2 Σ_{j>J} e^{−z} I_j(z) below `tail` (relative to the total 1).
pub fn ive_significant(z: f64, tail: f64) -> Result<Vec<f64>> {
    // orders with any weight lie below √(200 z) + 40 (see `start_order`)
    let all = ive_orders(z, ((200.0 * z.max(0.0)).sqrt().ceil() as usize) + 40)?;
    let mut cut = all.len();
    let mut acc = 0.0;
    while cut > 1 {
        let next = acc + 2.0 * all[cut - 1];
        if next >= tail {
            break;
        }
        acc = next;
        cut -= 1;
    }
    let mut v = all;
    v.truncate(cut);
    Ok(v)
}
