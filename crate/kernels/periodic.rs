//! Periodic (ExpSineSquared) kernel, thesis eq. (4.20) and (4.31)–(4.32):
//! k(a, b) = σ² · exp(−2 Σ_d sin²(π|a_d − b_d|/p_d) / ℓ_d²).
//!
//! The thesis prints `sin(π|τ|/p)` without the square. That is not a covariance: for
//! p < |τ| < 2p the sine is negative, so k(τ) > k(0), which no positive semi-definite kernel
//! allows, and it is not smooth at τ = 0. The squared form is the standard MacKay /
//! scikit-learn ExpSineSquared kernel, and it is what we implement.

use super::{leaf_core_accessors, LeafCore, LeafKernel};
use std::f64::consts::PI;

/// Periodic (ExpSineSquared) kernel σ² exp(−2 Σ_d sin²(π|τ_d|/p_d)/ℓ_d²) (thesis eq. 4.20).
#[derive(Clone, Debug, PartialEq)]
pub struct Periodic {
    /// Active dims and the `variance` σ², `lengthscale` ℓ and `period` p.
    pub core: LeafCore,
}

impl LeafKernel for Periodic {
    const KIND: super::LeafKind = super::LeafKind::Periodic;
    const TYPE: &'static str = "periodic";
    const PARAMS: &'static [(&'static str, f64, bool)] =
        &[("variance", 1.0, false), ("lengthscale", 1.0, true), ("period", 1.0, true)];
    leaf_core_accessors!();

    #[inline]
    fn value(&self, a: &[f64], b: &[f64], _same: bool) -> f64 {
        let c = &self.core;
        let (ls, p) = (&c.params[1], &c.params[2]);
        let mut arg = 0.0;
        for k in 0..c.n_active(a.len()) {
            let d = c.dim(k);
            let s = (PI * (a[d] - b[d]) / p.at(k)).sin();
            let l = ls.at(k);
            arg += s * s / (l * l);
        }
        c.params[0].values[0] * (-2.0 * arg).exp()
    }

    #[inline]
    fn value_grad(&self, a: &[f64], b: &[f64], _same: bool, g: &mut [f64]) -> f64 {
        let c = &self.core;
        let (ls, p) = (&c.params[1], &c.params[2]);
        let p_off = 1 + ls.values.len();
        let mut arg = 0.0;
        for k in 0..c.n_active(a.len()) {
            let d = c.dim(k);
            let u = PI * (a[d] - b[d]) / p.at(k);
            let (s, co) = u.sin_cos();
            let l2 = ls.at(k) * ls.at(k);
            arg += s * s / l2;
            // ∂(−2 s²/ℓ²)/∂ln ℓ = 4 s²/ℓ²;  ∂(−2 s²/ℓ²)/∂ln p = 4 s cos(u) u / ℓ².
            g[1 + ls.slot(k)] += 4.0 * s * s / l2;
            g[p_off + p.slot(k)] += 4.0 * s * co * u / l2;
        }
        let v = c.params[0].values[0] * (-2.0 * arg).exp();
        g[0] = v;
        for x in &mut g[1..] {
            *x *= v;
        }
        v
    }
}
