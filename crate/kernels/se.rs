//! Squared exponential (RBF) kernel, thesis eq. (2.36) with ARD lengthscales:
//! k(a, b) = σ² · exp(−½ Σ_d (a_d − b_d)² / ℓ_d²).

use super::{leaf_core_accessors, LeafCore, LeafKernel};

/// Squared exponential kernel σ² exp(−½ Σ_d τ_d²/ℓ_d²) (thesis eq. 2.36, with ARD lengthscales).
#[derive(Clone, Debug, PartialEq)]
pub struct SquaredExponential {
    /// Active dims and the `variance` σ² and `lengthscale` ℓ.
    pub core: LeafCore,
}

impl LeafKernel for SquaredExponential {
    const KIND: super::LeafKind = super::LeafKind::Se;
    const TYPE: &'static str = "se";
    const PARAMS: &'static [(&'static str, f64, bool)] =
        &[("variance", 1.0, false), ("lengthscale", 1.0, true)];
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
        c.params[0].values[0] * (-0.5 * r2).exp()
    }

    #[inline]
    fn value_grad(&self, a: &[f64], b: &[f64], _same: bool, g: &mut [f64]) -> f64 {
        let c = &self.core;
        let ls = &c.params[1];
        let mut r2 = 0.0;
        for k in 0..c.n_active(a.len()) {
            let d = c.dim(k);
            let t = (a[d] - b[d]) / ls.at(k);
            let t2 = t * t;
            r2 += t2;
            // ∂(−½t²)/∂ln ℓ = t²; multiplied by k below.
            g[1 + ls.slot(k)] += t2;
        }
        let v = c.params[0].values[0] * (-0.5 * r2).exp();
        g[0] = v;
        for x in &mut g[1..] {
            *x *= v;
        }
        v
    }

    /// The same pair loop as [`LeafKernel::value_grad`] with the active dimensions, inverse
    /// lengthscales and gradient slots looked up once per matrix instead of once per pair.
    fn gram_with_grad_all(
        &self,
        x: &crate::points::Points,
        k: &mut faer::Mat<f64>,
        dk: &mut [f64],
    ) {
        let c = &self.core;
        let ls = &c.params[1];
        let variance = c.params[0].values[0];
        let active: Vec<(usize, f64, usize)> =
            (0..c.n_active(x.dims())).map(|k| (c.dim(k), 1.0 / ls.at(k), 1 + ls.slot(k))).collect();
        let nv = c.n_values();
        super::gram_with_grad_by(x, nv, k, dk, |a, b, _, g| {
            g.iter_mut().for_each(|v| *v = 0.0);
            let mut r2 = 0.0;
            for &(d, inv, slot) in &active {
                let t = (a[d] - b[d]) * inv;
                let t2 = t * t;
                r2 += t2;
                g[slot] += t2;
            }
            let v = variance * (-0.5 * r2).exp();
            g[0] = v;
            for x in &mut g[1..] {
                *x *= v;
            }
            v
        });
    }
}
