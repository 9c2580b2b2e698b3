//! A kernel hyperparameter (part of Θ in thesis eq. 2.37): its natural-unit value(s), bounds and fixed flag, with the
//! log-space view the optimiser works in (scikit-learn's `Hyperparameter` / `theta`).

/// Default bounds, as scikit-learn's kernels use. A fit widens the bounds a spec leaves unset
/// to the data's scales first (`crate::gp::widen_unset_bounds`), so these hold only for
/// kernels that are never fitted.
pub const DEFAULT_BOUNDS: (f64, f64) = (1e-5, 1e5);

/// One named hyperparameter of a leaf kernel: its value(s), bounds and whether it is fixed.
#[derive(Clone, Debug, PartialEq)]
pub struct Hyperparameter {
    /// `variance`, `lengthscale`, `period`, `alpha` or `value`.
    pub name: &'static str,
    /// Natural-unit values: one shared value, or one per active dimension.
    pub values: Vec<f64>,
    /// Whether the spec gave a list (one value per dimension) rather than a number; kept so a
    /// spec round-trips to the same JSON shape.
    pub per_dim: bool,
    /// Natural-unit bounds `[lo, hi]`, both > 0.
    pub bounds: (f64, f64),
    /// Kept at its value by the optimiser (the spec's `fixed` list).
    pub fixed: bool,
    /// The spec gave no bounds: `bounds` is [`DEFAULT_BOUNDS`] until a fit widens it to the
    /// data's scales, and the value need not lie inside it yet.
    pub unset_bounds: bool,
}

impl Hyperparameter {
    /// A free scalar parameter `name` = `value` with the default bounds.
    pub fn scalar(name: &'static str, value: f64) -> Self {
        Hyperparameter {
            name,
            values: vec![value],
            per_dim: false,
            bounds: DEFAULT_BOUNDS,
            fixed: false,
            unset_bounds: true,
        }
    }

    /// Value at local active dimension `k` (shared values broadcast).
    #[inline]
    pub fn at(&self, k: usize) -> f64 {
        if self.values.len() == 1 {
            self.values[0]
        } else {
            self.values[k]
        }
    }

    /// Index into this parameter's slice of a gradient for local dimension `k`: a shared
    /// value collects the contributions of every dimension.
    #[inline]
    pub fn slot(&self, k: usize) -> usize {
        if self.values.len() == 1 {
            0
        } else {
            k
        }
    }

    /// Log-space entries this parameter contributes to `theta` (0 when fixed).
    pub fn n_free(&self) -> usize {
        if self.fixed {
            0
        } else {
            self.values.len()
        }
    }
}

/// A hyperparameter as reported to users: its path inside the spec and current value.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct HyperparameterInfo {
    /// Path inside the kernel spec, e.g. `factors[0].lengthscale[1]`.
    pub path: String,
    /// Parameter name (`variance`, `lengthscale`, `period`, `alpha` or `value`).
    pub name: String,
    /// Current value, natural units.
    pub value: f64,
    /// Bounds `[lo, hi]`, natural units.
    pub bounds: [f64; 2],
    /// Whether the optimiser leaves it alone.
    pub fixed: bool,
}
