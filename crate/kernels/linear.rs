//! Linear kernel k(a, b) = aᵀ diag(ℓ²) b = Σ_d ℓ_d² a_d b_d (thesis eq. 4.20, P = diag(ℓ²)).

use super::{leaf_core_accessors, LeafCore, LeafKernel};

/// Linear kernel k(a, b) = Σ_d ℓ_d² a_d b_d (thesis eq. 4.20).
#[derive(Clone, Debug, PartialEq)]
pub struct Linear {
    /// Active dims and the `lengthscale` ℓ (one per dimension or shared).
    pub core: LeafCore,
}

impl LeafKernel for Linear {
    const KIND: super::LeafKind = super::LeafKind::Linear;
    const TYPE: &'static str = "linear";
    const PARAMS: &'static [(&'static str, f64, bool)] = &[("lengthscale", 1.0, true)];
    leaf_core_accessors!();

    #[inline]
    fn value(&self, a: &[f64], b: &[f64], _same: bool) -> f64 {
        let c = &self.core;
        let ls = &c.params[0];
        (0..c.n_active(a.len()))
            .map(|k| {
                let d = c.dim(k);
                ls.at(k) * ls.at(k) * a[d] * b[d]
            })
            .sum()
    }

    #[inline]
    fn value_grad(&self, a: &[f64], b: &[f64], _same: bool, g: &mut [f64]) -> f64 {
        let c = &self.core;
        let ls = &c.params[0];
        let mut v = 0.0;
        for k in 0..c.n_active(a.len()) {
            let d = c.dim(k);
            let term = ls.at(k) * ls.at(k) * a[d] * b[d];
            v += term;
            g[ls.slot(k)] += 2.0 * term;
        }
        v
    }
}
