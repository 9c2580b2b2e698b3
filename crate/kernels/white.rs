//! White-noise kernel: σ² on the diagonal of k(X, X) only (zero between distinct points and
//! between different sets, as scikit-learn's WhiteKernel), thesis eq. (3.16).

use super::{leaf_core_accessors, LeafCore, LeafKernel};

/// White-noise kernel: σ² on the diagonal of k(X, X) only (thesis eq. 3.16).
#[derive(Clone, Debug, PartialEq)]
pub struct White {
    /// Hyperparameter `variance` σ².
    pub core: LeafCore,
}

impl LeafKernel for White {
    const KIND: super::LeafKind = super::LeafKind::White;
    const TYPE: &'static str = "white";
    const PARAMS: &'static [(&'static str, f64, bool)] = &[("variance", 1.0, false)];
    leaf_core_accessors!();

    #[inline]
    fn value(&self, _a: &[f64], _b: &[f64], same: bool) -> f64 {
        if same {
            self.core.params[0].values[0]
        } else {
            0.0
        }
    }

    #[inline]
    fn value_grad(&self, a: &[f64], b: &[f64], same: bool, g: &mut [f64]) -> f64 {
        let v = self.value(a, b, same);
        g[0] = v;
        v
    }
}
