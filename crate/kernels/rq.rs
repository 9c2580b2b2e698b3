//! Rational quadratic kernel with ARD lengthscales, r² = Σ_d τ_d²/ℓ_d²:
//! k = σ² (1 + r²/(2α))^(−α) (Rasmussen & Williams §4.2.1; scikit-learn's `RationalQuadratic`,
//! which has one shared lengthscale). It is the Gamma(α, rate α) scale mixture of SE kernels
//! of precision λ, k = σ² ∫ exp(−λ r²/2) Γ(λ; α, α) dλ, so it mixes many lengthscales; α → ∞
//! gives the SE kernel of eq. 2.36. Not used by the thesis.

use super::{leaf_core_accessors, LeafCore, LeafKernel};

/// Rational quadratic kernel σ² (1 + r²/(2α))^(−α), r² = Σ_d τ_d²/ℓ_d².
#[derive(Clone, Debug, PartialEq)]
pub struct RationalQuadratic {
    /// Active dims and the `variance` σ², `lengthscale` ℓ and shape `alpha` α.
    pub core: LeafCore,
}

impl LeafKernel for RationalQuadratic {
    const KIND: super::LeafKind = super::LeafKind::Rq;
    const TYPE: &'static str = "rq";
    const PARAMS: &'static [(&'static str, f64, bool)] =
        &[("variance", 1.0, false), ("lengthscale", 1.0, true), ("alpha", 1.0, false)];
    leaf_core_accessors!();

    #[inline]
    fn value(&self, a: &[f64], b: &[f64], _same: bool) -> f64 {
        let c = &self.core;
        let ls = &c.params[1];
        let mut r2 = 0.0;
        for k in 0..c.n_active(a.len()) {
            let d = c.dim(k);
            let t = (a[d] - b[d]) / ls.at(k);
            r2 += t * t;
        }
        let alpha = c.params[2].values[0];
        // (1 + x)^(−α) as exp(−α ln1p(x)): exact to rounding for large α as well.
        c.params[0].values[0] * (-alpha * (r2 / (2.0 * alpha)).ln_1p()).exp()
    }

    #[inline]
    fn value_grad(&self, a: &[f64], b: &[f64], _same: bool, g: &mut [f64]) -> f64 {
        let c = &self.core;
        let ls = &c.params[1];
        let alpha_slot = 1 + ls.values.len();
        let mut r2 = 0.0;
        for k in 0..c.n_active(a.len()) {
            let d = c.dim(k);
            let t = (a[d] - b[d]) / ls.at(k);
            let t2 = t * t;
            r2 += t2;
            g[1 + ls.slot(k)] += t2;
        }
        let alpha = c.params[2].values[0];
        let x = r2 / (2.0 * alpha);
        let ln_base = x.ln_1p();
        let v = c.params[0].values[0] * (-alpha * ln_base).exp();
        g[0] = v;
        // ln k = ln σ² − α ln(1 + x), x = r²/(2α):
        // ∂ln k/∂ln ℓ_d = (τ_d²/ℓ_d²)/(1 + x);  ∂ln k/∂ln α = α (x/(1 + x) − ln(1 + x)).
        let f = v / (1.0 + x);
        for y in &mut g[1..alpha_slot] {
            *y *= f;
        }
        g[alpha_slot] = v * alpha * (x / (1.0 + x) - ln_base);
        v
    }
}
