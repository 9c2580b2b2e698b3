//! The scaled Matérn SDE of d = p + 1 states (ν = p + ½) over one step x = λΔt: the
//! companion drift F̂, the unit-variance stationary covariance P̂∞, the exact transition
//! Â(x) = e^{−x} Σ_{k<d} N̂^k x^k/k! and process noise Q̂(x) = q̂ ∫₀ˣ Â(s) e_d e_dᵀ Â(s)ᵀ ds
//! (incomplete gamma integrals, no cancellation at small x), and their x-derivatives.

/// F̂ of Matérn p = 0, 1, 2 (d = p + 1), row-major (padded to 3 × 3).
const F_HAT: [[f64; 9]; 3] = [
    [-1.0, 0., 0., 0., 0., 0., 0., 0., 0.],
    [0.0, 1.0, -1.0, -2.0, 0., 0., 0., 0., 0.],
    [0.0, 1.0, 0.0, 0.0, 0.0, 1.0, -1.0, -3.0, -3.0],
];
/// P̂∞ (unit variance), row-major.
pub(super) const P_INF: [[f64; 9]; 3] = [
    [1.0, 0., 0., 0., 0., 0., 0., 0., 0.],
    [1.0, 0.0, 0.0, 1.0, 0., 0., 0., 0., 0.],
    [1.0, 0.0, -1.0 / 3.0, 0.0, 1.0 / 3.0, 0.0, -1.0 / 3.0, 0.0, 1.0],
];
/// q̂, the white-noise density of the last scaled state (2, 4, 16/3; Hartikainen & Särkkä 2010
/// eq. 15 in scaled time and state).
const Q_HAT: [f64; 3] = [2.0, 4.0, 16.0 / 3.0];

/// The scaled Matérn step at x = λΔt: Â, F̂Â, Q̂ and dQ̂/dx, each dm × dm row-major.
pub(crate) struct MaternStep {
    pub a: Vec<f64>,
    pub fa: Vec<f64>,
    pub q: Vec<f64>,
    pub dq: Vec<f64>,
}

/// [`MaternStep`] in 3 × 3 storage with stride dm, without heap allocation.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct MaternFixed {
    pub a: [f64; 9],
    pub fa: [f64; 9],
    pub q: [f64; 9],
    pub dq: [f64; 9],
}

/// The unit-variance scaled Matérn matrices of `dm` states at x (`matern` false: a constant
/// state, Â = 1, Q̂ = 0).
pub(crate) fn matern_step(dm: usize, x: f64, matern: bool) -> MaternStep {
    let f = matern_fixed(dm, x, matern);
    let n = if matern { dm * dm } else { 1 };
    MaternStep {
        a: f.a[..n].to_vec(),
        fa: f.fa[..n].to_vec(),
        q: f.q[..n].to_vec(),
        dq: f.dq[..n].to_vec(),
    }
}

/// N̂^k/k! (N̂ = F̂ + I, nilpotent) for k < dm, per state count dm = 1, 2, 3, row-major with
/// stride dm: the constants of every step's Â = e^{−x} Σ_k N̂^k x^k/k!.
const N_POWERS: [[[f64; 9]; 3]; 3] = n_powers();

const fn n_powers() -> [[[f64; 9]; 3]; 3] {
    let mut out = [[[0.0; 9]; 3]; 3];
    let mut dm = 1;
    while dm <= 3 {
        let f = &F_HAT[dm - 1];
        let mut nh = [0.0; 9];
        let mut i = 0;
        while i < dm * dm {
            nh[i] = f[i];
            i += 1;
        }
        i = 0;
        while i < dm {
            nh[i * dm + i] += 1.0;
            i += 1;
        }
        let p = &mut out[dm - 1];
        i = 0;
        while i < dm {
            p[0][i * dm + i] = 1.0;
            i += 1;
        }
        let mut k = 1;
        while k < dm {
            // N̂^k/k! = (N̂^{k−1}/(k−1)!) N̂ / k
            let mut i = 0;
            while i < dm {
                let mut l = 0;
                while l < dm {
                    let mut sum = 0.0;
                    let mut j = 0;
                    while j < dm {
                        sum += p[k - 1][i * dm + j] * nh[j * dm + l];
                        j += 1;
                    }
                    p[k][i * dm + l] = sum / k as f64;
                    l += 1;
                }
                i += 1;
            }
            k += 1;
        }
        dm += 1;
    }
    out
}

/// Â and Q̂ of a Matérn step at x in fixed storage (stride dm), with e^{−2x} and the
/// coefficients a(x) = Â(x) e_d of dQ̂/dx: Â = e^{−x} Σ_k N̂^k x^k/k!, Q̂ = q̂ ∫₀ˣ a(s) a(s)ᵀ ds
/// with a(s) = e^{−s} Σ_k c_k s^k, c_k = N̂^k e_d / k! (the last column of N_POWERS[k]).
fn matern_a_q(dm: usize, x: f64) -> ([f64; 9], [f64; 9], f64, [f64; 3]) {
    let pows = &N_POWERS[dm - 1];
    let (mut a, mut q) = ([0.0; 9], [0.0; 9]);
    let e = (-x).exp();
    let mut xk = 1.0;
    for p in pows.iter().take(dm) {
        for i in 0..dm * dm {
            a[i] += p[i] * xk;
        }
        xk *= x;
    }
    for v in a.iter_mut().take(dm * dm) {
        *v *= e;
    }
    let c = |k: usize, i: usize| pows[k][i * dm + dm - 1];
    let e2 = e * e;
    let mut g = [0.0; 5];
    for (n, gn) in g.iter_mut().enumerate().take(2 * dm - 1) {
        *gn = gamma_integral(n, x, e2);
    }
    let qh = Q_HAT[dm - 1];
    let mut ax = [0.0; 3];
    let mut xk = 1.0;
    for k in 0..dm {
        for l in 0..dm {
            let w = qh * g[k + l];
            for i in 0..dm {
                for j in 0..dm {
                    q[i * dm + j] += w * c(k, i) * c(l, j);
                }
            }
        }
        for (i, v) in ax.iter_mut().enumerate().take(dm) {
            *v += c(k, i) * xk;
        }
        xk *= x;
    }
    (a, q, e2, ax)
}

/// [`matern_step`] in fixed storage: Â and Q̂ ([`matern_a_q`]), F̂Â, and dQ̂/dx = q̂ a(x) a(x)ᵀ.
pub(crate) fn matern_fixed(dm: usize, x: f64, matern: bool) -> MaternFixed {
    let mut out = MaternFixed::default();
    if !matern {
        out.a[0] = 1.0;
        return out;
    }
    let f = &F_HAT[dm - 1];
    let (a, q, e2, ax) = matern_a_q(dm, x);
    out.a = a;
    out.q = q;
    for i in 0..dm {
        for l in 0..dm {
            out.fa[i * dm + l] = (0..dm).map(|j| f[i * dm + j] * out.a[j * dm + l]).sum();
        }
    }
    let qh = Q_HAT[dm - 1];
    for i in 0..dm {
        for j in 0..dm {
            out.dq[i * dm + j] = qh * e2 * ax[i] * ax[j];
        }
    }
    out
}

/// Â(x) and σ²Q̂(x) of a one-block Matérn (or constant, `matern` false) model without heap
/// allocation, row-major with stride `dm` in 3 × 3 storage (the prediction hot path, which
/// needs neither F̂Â nor dQ̂/dx).
pub(crate) fn matern_aq(dm: usize, x: f64, sigma2: f64, matern: bool) -> ([f64; 9], [f64; 9]) {
    if !matern {
        let mut a = [0.0; 9];
        a[0] = 1.0;
        return (a, [0.0; 9]);
    }
    let (a, mut q, _, _) = matern_a_q(dm, x);
    q.iter_mut().for_each(|v| *v *= sigma2);
    (a, q)
}

/// ∫₀ˣ sⁿ e^{−2s} ds = γ(n + 1, 2x)/2^{n+1}: the positive series
/// γ(n+1, y) = e^{−y} y^{n+1} Σ_m y^m/((n+1)…(n+1+m)) for y < 8 (no cancellation as y → 0),
/// else n!(1 − e^{−y} Σ_{m≤n} y^m/m!) (the subtracted part is below e^{−8}·poly, no cancellation).
/// `e2` is e^{−2x}, which every n shares (one exponential per step of the filter).
fn gamma_integral(n: usize, x: f64, e2: f64) -> f64 {
    // 1/i for small i: the series' divisions become products (the filter's hot path)
    const RECIPROCALS: [f64; 64] = {
        let mut r = [0.0; 64];
        let mut i = 1;
        while i < 64 {
            r[i] = 1.0 / i as f64;
            i += 1;
        }
        r
    };
    let y = 2.0 * x;
    let scale = 0.5f64.powi(n as i32 + 1);
    if y <= 0.0 {
        return 0.0;
    }
    if y < 8.0 {
        let mut term = 1.0 / (n as f64 + 1.0);
        let mut sum = term;
        let mut k = n + 2;
        while term > 1e-18 * sum {
            term *= y * RECIPROCALS.get(k).copied().unwrap_or(1.0 / k as f64);
            sum += term;
            k += 1;
        }
        scale * e2 * y.powi(n as i32 + 1) * sum
    } else {
        let mut fact = 1.0;
        let mut term = 1.0;
        let mut sum = 1.0;
        for m in 1..=n {
            fact *= m as f64;
            term *= y / m as f64;
            sum += term;
        }
        scale * fact * (1.0 - e2 * sum)
    }
}

#[cfg(test)]
fn matmul(a: &[f64], b: &[f64], n: usize) -> Vec<f64> {
    let mut out = vec![0.0; n * n];
    for i in 0..n {
        for k in 0..n {
            let aik = a[i * n + k];
            for j in 0..n {
                out[i * n + j] += aik * b[k * n + j];
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matern_step_matches_kernel_and_difference_form() {
        for dm in 1..=3 {
            for &x in &[1e-6, 0.01, 0.7, 3.0, 9.0, 40.0] {
                let s = matern_step(dm, x, true);
                let p = &P_INF[dm - 1][..dm * dm];
                // Q̂ = P̂∞ − Â P̂∞ Âᵀ
                let ap = matmul(&s.a, p, dm);
                for i in 0..dm {
                    for j in 0..dm {
                        let apa: f64 = (0..dm).map(|k| ap[i * dm + k] * s.a[j * dm + k]).sum();
                        let diff = p[i * dm + j] - apa;
                        assert!(
                            (diff - s.q[i * dm + j]).abs() < 1e-13,
                            "dm {dm} x {x}: {diff} vs {}",
                            s.q[i * dm + j]
                        );
                    }
                }
                // (Â P̂∞)₁₁ is the unit kernel at r = x/√(2ν)
                let r = x;
                let k = match dm {
                    1 => (-r).exp(),
                    2 => (1.0 + r) * (-r).exp(),
                    _ => (1.0 + r + r * r / 3.0) * (-r).exp(),
                };
                assert!((ap[0] - k).abs() < 1e-15, "dm {dm} x {x}");
            }
        }
    }
}
