//! The predictive mean of a 1-D SE stage on the equidistant J grid of eq. 2.27 by an exact
//! recurrence instead of one exp per grid point.

use crate::gp::{GpModel, Mean};
use crate::kernels::{KernelNode, LeafKind};

/// The predictive mean m(q) + Σ_i σ² exp(−(q − x_i)²/2ℓ²) α_i of a 1-D SE model with mean
/// m(q) = q on the equidistant grid q_j = a + jΔ, j < m — the J grid of eq. 2.27 — with the
/// Gaussian factors advanced by the exact recurrence e_{j+1} = e_j R_j, R_{j+1} = R_j e^{−Δ²/ℓ²}
/// outwards from each x_i and re-anchored with a fresh exp every 32 steps (relative rounding
/// ≲ 1e−13 per term instead of one exp per grid point: 200 000 exps per run become ~6 000).
/// Terms are dropped once e_j < 1e−40 (outwards from the peak they only shrink). `None` when
/// the model is not of that form.
pub(super) fn se_mean_on_grid(model: &GpModel, a: f64, step: f64, m: usize) -> Option<Vec<f64>> {
    let KernelNode::Leaf(leaf) = model.kernel().node() else { return None };
    if leaf.kind != LeafKind::Se
        || model.mean() != Mean::Input(0)
        || model.train_x().dims() != 1
        || !(step > 0.0)
    {
        return None;
    }
    let s2 = leaf.value("variance");
    // one lengthscale for the one input; a per-dimension list is left to the general path
    let lengthscale = leaf.core.param("lengthscale");
    if lengthscale.per_dim {
        return None;
    }
    let l = lengthscale.values[0];
    let c = 0.5 / (l * l);
    let mut acc: Vec<f64> = (0..m).map(|j| a + j as f64 * step).collect();
    let x = model.train_x().data();
    let v = (-2.0 * c * step * step).exp();
    const ANCHOR: usize = 32;
    const TINY: f64 = 1e-40;
    for (&xi, &ai) in x.iter().zip(model.as_dense()?.alpha()) {
        let w = s2 * ai;
        let j0 = ((xi - a) / step).round().clamp(0.0, (m - 1) as f64) as usize;
        // forward: j = j0, j0+1, …
        let mut j = j0;
        while j < m {
            let d = a + j as f64 * step - xi;
            let mut e = (-c * d * d).exp();
            let mut r = (-c * (2.0 * d * step + step * step)).exp();
            let end = (j + ANCHOR).min(m);
            while j < end {
                acc[j] += w * e;
                e *= r;
                r *= v;
                j += 1;
            }
            if e < TINY && d >= 0.0 {
                break;
            }
        }
        // backward: j = j0−1, j0−2, …
        let mut j = j0 as isize - 1;
        while j >= 0 {
            let d = a + j as f64 * step - xi;
            let mut e = (-c * d * d).exp();
            let mut r = (-c * (-2.0 * d * step + step * step)).exp();
            let end = (j - ANCHOR as isize).max(-1);
            while j > end {
                acc[j as usize] += w * e;
                e *= r;
                r *= v;
                j -= 1;
            }
            if e < TINY && d <= 0.0 {
                break;
            }
        }
    }
    Some(acc)
}
