//! Constant kernel k(a, b) = c: a signal variance σ_f² (as in eq. 2.36) as a factor of a product.

use super::{leaf_core_accessors, LeafCore, LeafKernel};

/// Constant kernel k(a, b) = c.
#[derive(Clone, Debug, PartialEq)]
pub struct Constant {
    /// Hyperparameter `value` (c).
    pub core: LeafCore,
}

impl LeafKernel for Constant {
    const KIND: super::LeafKind = super::LeafKind::Constant;
    const TYPE: &'static str = "constant";
    const PARAMS: &'static [(&'static str, f64, bool)] = &[("value", 1.0, false)];
    leaf_core_accessors!();

    #[inline]
    fn value(&self, _a: &[f64], _b: &[f64], _same: bool) -> f64 {
        self.core.params[0].values[0]
    }

    #[inline]
    fn value_grad(&self, _a: &[f64], _b: &[f64], _same: bool, g: &mut [f64]) -> f64 {
        let v = self.core.params[0].values[0];
        g[0] = v;
        v
    }
}
