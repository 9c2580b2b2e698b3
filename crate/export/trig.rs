//! The trigonometric-polynomial form of a correction (`kind: "trig"`, see the module docs of
//! [`crate::export`]): its terms, and the export that finds them, from the Fourier engine's
//! posterior mean weights or by rewriting the dense posterior mean (eq. 2.26) in the kernel's
//! Fourier series.

use super::domain::per_dim;
use super::{
    compare, grid, Correction, CorrectionMean, Deviation, DomainDim, ExportOptions, Source,
    SourceInfo, CORRECTION_FORMAT, CORRECTION_VERSION, TRIG_RELATIVE_TOLERANCE,
};
use crate::error::{Error, Result};
use crate::gp::engines::fourier::FourierBasis;
use crate::gp::GpModel;
use crate::kernels::{Kernel, LeafKind};
use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;

/// The terms of a trigonometric correction: Σ_k a_k cos(2π f_k·x) + b_k sin(2π f_k·x).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct TrigTerms {
    /// Always `"cycles per input unit"`: f_k·x counts cycles.
    pub frequency_unit: String,
    /// f_k, one entry per input dimension.
    pub frequencies: Vec<Vec<f64>>,
    /// a_k.
    pub cos: Vec<f64>,
    /// b_k.
    pub sin: Vec<f64>,
}

impl TrigTerms {
    /// Σ_k a_k cos(2π r_k) + b_k sin(2π r_k), r_k = f_k·x − ⌊f_k·x⌋ (the phase reduced to one
    /// cycle before the multiplication by 2π, which keeps single precision usable).
    pub fn eval(&self, x: &[f64]) -> f64 {
        let mut s = 0.0;
        for (k, f) in self.frequencies.iter().enumerate() {
            let p: f64 = f.iter().zip(x).map(|(f, x)| f * x).sum();
            let arg = TAU * (p - p.floor());
            let (a, b) = (self.cos.get(k).copied(), self.sin.get(k).copied());
            s += a.unwrap_or(f64::NAN) * arg.cos() + b.unwrap_or(f64::NAN) * arg.sin();
        }
        s
    }
}

/// The kernel with every hyperparameter of its periodic leaves fixed at its value: its Fourier
/// basis is then sized for these values, not for the whole optimisation range.
fn fixed_kernel(kernel: &dyn Kernel) -> Box<dyn Kernel> {
    let mut k = kernel.clone_box();
    k.for_each_leaf_mut(&mut |kind, core| {
        if kind == LeafKind::Periodic {
            core.params.iter_mut().for_each(|p| p.fixed = true);
        }
    });
    k
}

/// The Fourier basis a trig export of `model` uses at tolerance `tol` (the engine's own for a
/// Fourier-fitted model), or why there is none.
pub(super) fn trig_basis(model: &GpModel, tol: f64) -> Result<FourierBasis> {
    if let Some(f) = model.as_fourier() {
        return Ok(f.basis().clone());
    }
    let k = fixed_kernel(model.kernel());
    let dims = model.train_x().dims();
    match FourierBasis::new(k.as_ref(), dims, tol, 50_000)? {
        Ok(b) => Ok(b),
        Err(why) => Err(Error::field(
            "kind",
            format!("\"table\" for this model: a trigonometric correction needs a kernel with a Fourier basis (products of periodic kernels with fixed periods, or sums of them), got {why}"),
        )),
    }
}

/// Trig terms of `model`'s mean at tolerance `tol`: frequencies, cos and sin weights (equal
/// frequencies merged), and the number of feature columns.
#[allow(clippy::type_complexity)]
fn trig_terms(model: &GpModel, tol: f64) -> Result<(TrigTerms, usize, f64)> {
    let basis = trig_basis(model, tol)?;
    let cols = basis.column_frequencies();
    let w = match (model.as_fourier(), model.as_dense()) {
        (Some(f), _) => f.mean_weights(),
        (None, Some(d)) => {
            let k = fixed_kernel(model.kernel());
            let (lam, _) = basis.column_variances(k.as_ref(), false)?;
            let x = model.train_x();
            crate::linalg::check_dense(
                "the Fourier features of the training inputs",
                x.len(),
                cols.len(),
                1,
            )?;
            let phi = basis.features(x.data(), x.len());
            let alpha = d.alpha();
            (0..cols.len())
                .map(|c| lam[c] * (0..x.len()).map(|i| phi[(i, c)] * alpha[i]).sum::<f64>())
                .collect()
        }
        (None, None) => unreachable!("a model is dense or Fourier"),
    };
    let mut terms = TrigTerms {
        frequency_unit: "cycles per input unit".into(),
        frequencies: vec![],
        cos: vec![],
        sin: vec![],
    };
    let mut index: std::collections::HashMap<Vec<u64>, usize> = Default::default();
    for ((f, sin), w) in cols.into_iter().zip(w) {
        let key: Vec<u64> = f.iter().map(|v| (v + 0.0).to_bits()).collect();
        let k = *index.entry(key).or_insert_with(|| {
            terms.frequencies.push(f.clone());
            terms.cos.push(0.0);
            terms.sin.push(0.0);
            terms.frequencies.len() - 1
        });
        if sin {
            terms.sin[k] += w;
        } else {
            terms.cos[k] += w;
        }
    }
    let features = basis.n_columns();
    Ok((terms, features, basis.tolerance()))
}

pub(super) fn trig(
    source: Source<'_>,
    domain: &[DomainDim],
    options: &ExportOptions,
) -> Result<Correction> {
    let model = source.model();
    let dims = domain.len();
    let n = if dims == 1 { vec![16_384] } else { per_dim(16_384, dims) };
    let (g, _) = grid(domain, &n)?;
    let want = source.correction(&g)?;
    let tolerances: Vec<f64> = match (options.tolerance, model.as_fourier()) {
        (Some(t), None) => vec![t],
        (_, Some(_)) => vec![model.options().fourier.tolerance],
        (None, None) => vec![1e-12, 1e-14, 1e-16, 1e-18, 1e-20],
    };
    let mut best: Option<(Correction, f64)> = None;
    for tol in tolerances {
        let (terms, features, tol) = trig_terms(model, tol)?;
        let mut c = Correction {
            format: CORRECTION_FORMAT.into(),
            version: CORRECTION_VERSION,
            kind: "trig".into(),
            input_dims: dims,
            input_names: None,
            mean: CorrectionMean::of(model.mean()),
            terms: Some(terms),
            table: None,
            interpolation: "trigonometric".into(),
            domain: domain.to_vec(),
            max_deviation: Deviation {
                stated: None,
                measured: 0.0,
                bound: 0.0,
                relative: 0.0,
                range: 0.0,
                at: vec![],
                check_points: g.len(),
            },
            band99_max: 0.0,
            band99_at: vec![],
            band_check_points: 0,
            source: SourceInfo { features: Some(features), tolerance: Some(tol), ..source.info() },
        };
        let got: Vec<f64> = (0..g.len()).map(|i| c.correction_at(g.row(i))).collect();
        let (worst, at, range) = compare(&got, &want);
        let scale = if range > 0.0 {
            range
        } else {
            want.iter().fold(0.0, |a: f64, b| a.max(b.abs())).max(f64::MIN_POSITIVE)
        };
        c.max_deviation.measured = worst;
        c.max_deviation.bound = worst;
        c.max_deviation.range = range;
        c.max_deviation.relative = worst / scale;
        c.max_deviation.at = g.row(at).to_vec();
        let rel = worst / scale;
        let done = rel <= 0.1 * TRIG_RELATIVE_TOLERANCE;
        if best.as_ref().is_none_or(|(_, r)| rel < *r) {
            best = Some((c, rel));
        }
        if done {
            break;
        }
    }
    let (c, rel) = best.expect("at least one tolerance");
    if rel > TRIG_RELATIVE_TOLERANCE || rel.is_nan() {
        return Err(Error::field(
            "tolerance",
            format!("a Fourier truncation that reproduces the mean to {TRIG_RELATIVE_TOLERANCE:e} of its range (the best reached {rel:.2e}); use kind \"table\""),
        ));
    }
    Ok(c)
}
