//! The steady state's mean recursions of a one-block model with d ≤ 3, in fixed-size arrays.

use super::{same_step, Data, Store, LN_2PI};

/// The steady state of a one-block model with H = e₁ and d ≤ 3 in fixed-size arrays: the
/// mean recursions of [`filter`](super::filter)'s frozen steps, unrolled by the compiler.
pub(super) struct Steady<'a> {
    /// A (d × d, row-major) and its θ-derivatives ∂A_j.
    pub(super) a: &'a [f64],
    pub(super) da: &'a [Option<Vec<f64>>],
    /// The frozen gain K = u/S and ∂K_j (d per θ_j).
    pub(super) k: &'a [f64],
    pub(super) dk: &'a [f64],
    /// The frozen innovation variance S and ∂S_j.
    pub(super) s: f64,
    pub(super) ds: &'a [f64],
    /// The step Δt and observation variance R of the steady state.
    pub(super) dt: f64,
    pub(super) r: f64,
}

/// [`Steady`]'s transition A, gain K and their θ-derivatives ∂K, ∂A (`None`: ∂A = 0) in
/// fixed-size arrays.
struct Fixed<const D: usize> {
    a: [[f64; D]; D],
    k: [f64; D],
    dk: Vec<[f64; D]>,
    da: Vec<Option<[[f64; D]; D]>>,
}

impl Steady<'_> {
    /// A, K, ∂K and ∂A of the steady state in fixed-size arrays, for `nth` θ coordinates.
    fn fixed<const D: usize>(&self, nth: usize) -> Fixed<D> {
        let mut a = [[0.0; D]; D];
        for i in 0..D {
            for j in 0..D {
                a[i][j] = self.a[i * D + j];
            }
        }
        let mut kk = [0.0; D];
        kk.copy_from_slice(&self.k[..D]);
        let dk: Vec<[f64; D]> = (0..nth)
            .map(|j| {
                let mut v = [0.0; D];
                v.copy_from_slice(&self.dk[j * D..(j + 1) * D]);
                v
            })
            .collect();
        let da: Vec<Option<[[f64; D]; D]>> = (0..nth)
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
        Fixed { a, k: kk, dk, da }
    }

    /// Runs from step `k0` while Δt, the single observation and its R stay those of the
    /// steady state; returns the first step it did not take.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn run<const D: usize>(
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
        let Fixed { a, k: kk, dk: dkk, da: daa } = self.fixed::<D>(nth);
        let mut mm = [0.0; D];
        mm.copy_from_slice(&m[..D]);
        let mut dmm: Vec<[f64; D]> = (0..nth)
            .map(|j| {
                let mut v = [0.0; D];
                v.copy_from_slice(&dm[j * D..(j + 1) * D]);
                v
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
