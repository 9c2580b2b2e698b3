//! Matérn ν = 5/2 kernel over the scaled Euclidean distance r:
//! k = σ² (1 + √5 r + 5r²/3) exp(−√5 r). Not used by the thesis; offered beside eq. 2.36.

use super::matern32::scaled_distance;
use super::{leaf_core_accessors, LeafCore, LeafKernel};

const SQRT5: f64 = 2.236_067_977_499_79;

/// Matérn ν = 5/2 kernel σ² (1 + √5 r + 5r²/3) exp(−√5 r).
#[derive(Clone, Debug, PartialEq)]
pub struct Matern52 {
    /// Active dims and the `variance` σ² and `lengthscale` ℓ.
    pub core: LeafCore,
}

impl LeafKernel for Matern52 {
    const KIND: super::LeafKind = super::LeafKind::Matern52;
    const TYPE: &'static str = "matern52";
    const PARAMS: &'static [(&'static str, f64, bool)] =
        &[("variance", 1.0, false), ("lengthscale", 1.0, true)];
    leaf_core_accessors!();

    #[inline]
    fn value(&self, a: &[f64], b: &[f64], _same: bool) -> f64 {
        let r = scaled_distance(&self.core, a, b, None);
        self.core.params[0].values[0] * (1.0 + SQRT5 * r + 5.0 / 3.0 * r * r) * (-SQRT5 * r).exp()
    }

    #[inline]
    fn value_grad(&self, a: &[f64], b: &[f64], _same: bool, g: &mut [f64]) -> f64 {
        // dk/dr = −σ²(5/3) r (1 + √5 r) e^{−√5 r} and ∂r/∂ln ℓ_d = −(τ_d²/ℓ_d²)/r, so
        // ∂k/∂ln ℓ_d = σ²(5/3)(1 + √5 r) e^{−√5 r} τ_d²/ℓ_d², finite at r = 0.
        let r = scaled_distance(&self.core, a, b, Some(&mut g[1..]));
        let s2 = self.core.params[0].values[0];
        let e = (-SQRT5 * r).exp();
        let v = s2 * (1.0 + SQRT5 * r + 5.0 / 3.0 * r * r) * e;
        g[0] = v;
        let f = s2 * 5.0 / 3.0 * (1.0 + SQRT5 * r) * e;
        for x in &mut g[1..] {
            *x *= f;
        }
        v
    }
}
