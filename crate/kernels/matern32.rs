//! Matérn ν = 3/2 kernel over the scaled Euclidean distance r = √(Σ_d τ_d²/ℓ_d²):
//! k = σ² (1 + √3 r) exp(−√3 r). Not used by the thesis; offered beside the SE kernel of eq. 2.36.

use super::{leaf_core_accessors, LeafCore, LeafKernel};

const SQRT3: f64 = 1.732_050_807_568_877_2;

/// Matérn ν = 3/2 kernel σ² (1 + √3 r) exp(−√3 r).
#[derive(Clone, Debug, PartialEq)]
pub struct Matern32 {
    /// Active dims and the `variance` σ² and `lengthscale` ℓ.
    pub core: LeafCore,
}

impl LeafKernel for Matern32 {
    const KIND: super::LeafKind = super::LeafKind::Matern32;
    const TYPE: &'static str = "matern32";
    const PARAMS: &'static [(&'static str, f64, bool)] =
        &[("variance", 1.0, false), ("lengthscale", 1.0, true)];
    leaf_core_accessors!();

    #[inline]
    fn value(&self, a: &[f64], b: &[f64], _same: bool) -> f64 {
        let r = scaled_distance(&self.core, a, b, None);
        self.core.params[0].values[0] * (1.0 + SQRT3 * r) * (-SQRT3 * r).exp()
    }

    #[inline]
    fn value_grad(&self, a: &[f64], b: &[f64], _same: bool, g: &mut [f64]) -> f64 {
        // ∂k/∂ln ℓ_d = σ²·3·exp(−√3 r)·τ_d²/ℓ_d²: the 1/r of ∂r/∂ln ℓ_d cancels, so r = 0 is safe.
        let r = scaled_distance(&self.core, a, b, Some(&mut g[1..]));
        let s2 = self.core.params[0].values[0];
        let e = (-SQRT3 * r).exp();
        let v = s2 * (1.0 + SQRT3 * r) * e;
        g[0] = v;
        for x in &mut g[1..] {
            *x *= 3.0 * s2 * e;
        }
        v
    }
}

/// r = √(Σ_d τ_d²/ℓ_d²); when `terms` is given, adds τ_d²/ℓ_d² into the lengthscale slots.
#[inline]
pub(super) fn scaled_distance(
    c: &LeafCore,
    a: &[f64],
    b: &[f64],
    mut terms: Option<&mut [f64]>,
) -> f64 {
    let ls = &c.params[1];
    let mut r2 = 0.0;
    for k in 0..c.n_active(a.len()) {
        let d = c.dim(k);
        let t = (a[d] - b[d]) / ls.at(k);
        let t2 = t * t;
        r2 += t2;
        if let Some(g) = terms.as_deref_mut() {
            g[ls.slot(k)] += t2;
        }
    }
    r2.sqrt()
}
