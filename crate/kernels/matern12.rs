//! Matérn ν = 1/2 (exponential, Ornstein–Uhlenbeck) kernel over the scaled Euclidean distance
//! r = √(Σ_d τ_d²/ℓ_d²): k = σ² exp(−r) (Rasmussen & Williams §4.2.1; scikit-learn's
//! `Matern(nu=0.5)`). Not used by the thesis; offered beside the SE kernel of eq. 2.36 for
//! rough (continuous, nowhere differentiable) errors.

use super::matern32::scaled_distance;
use super::{leaf_core_accessors, LeafCore, LeafKernel};

/// Matérn ν = 1/2 (exponential) kernel σ² exp(−r), r = √(Σ_d τ_d²/ℓ_d²).
#[derive(Clone, Debug, PartialEq)]
pub struct Matern12 {
    /// Active dims and the `variance` σ² and `lengthscale` ℓ.
    pub core: LeafCore,
}

impl LeafKernel for Matern12 {
    const KIND: super::LeafKind = super::LeafKind::Matern12;
    const TYPE: &'static str = "matern12";
    const PARAMS: &'static [(&'static str, f64, bool)] =
        &[("variance", 1.0, false), ("lengthscale", 1.0, true)];
    leaf_core_accessors!();

    #[inline]
    fn value(&self, a: &[f64], b: &[f64], _same: bool) -> f64 {
        let r = scaled_distance(&self.core, a, b, None);
        self.core.params[0].values[0] * (-r).exp()
    }

    #[inline]
    fn value_grad(&self, a: &[f64], b: &[f64], _same: bool, g: &mut [f64]) -> f64 {
        // ∂r/∂ln ℓ_d = −(τ_d²/ℓ_d²)/r, so ∂k/∂ln ℓ_d = k·(τ_d²/ℓ_d²)/r. Each term is at most r,
        // so the gradient tends to 0 as r → 0 and is 0 at r = 0 (scikit-learn sets it so too).
        let r = scaled_distance(&self.core, a, b, Some(&mut g[1..]));
        let v = self.core.params[0].values[0] * (-r).exp();
        g[0] = v;
        let f = if r > 0.0 { v / r } else { 0.0 };
        for x in &mut g[1..] {
            *x *= f;
        }
        v
    }
}
