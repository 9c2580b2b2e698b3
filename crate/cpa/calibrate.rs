//! The 2-DOF CPA cascade of thesis §4.5 per output axis, at the thesis's scale: stage 0 (PTB
//! against the theodolite, a few dozen points) by the dense exact GP, stage 1 (CPA against the
//! PTB's virtual targets, N1 = 6400) by the structured Fourier-feature GP, with the stage-0
//! predictive covariance at the stage-1 PTB readings as a low-rank likelihood term (eq. 2.34,
//! mode "full") or not at all (mode "none", Alternative 1). Every fit reports k-fold
//! cross-validation next to its training-point fit. The lookup-table baseline is the 2-D
//! periodic bilinear table cascade ([`CpaLookup`]).

use super::{cpa_preset_form, KernelForm, THEODOLITE_NOISE_VAR};
use crate::cascade::Propagation;
use crate::error::{Error, Result};
use crate::gp::{FitOptions, GpModel, LearnedNoise, Mean, Noise};
use crate::kernels::parse_kernel;
use crate::optimize::OptimizeOptions;
use crate::points::Points;
use crate::structured::{compress_factor, CrossValidation, StructuredGp, StructuredOptions};

/// Eigen-directions of the propagated stage-0 covariance below this fraction of its largest
/// eigenvalue are dropped (their variance is < 1e-9 of the largest, far below any σ² the
/// stage can learn); this keeps the stage-1 Woodbury system small.
pub const PROPAGATED_RANK_TOL: f64 = 1e-9;

/// How to calibrate one axis.
#[derive(Clone, Debug, PartialEq)]
pub struct CpaFitOptions {
    pub axis: usize,
    pub teeth: usize,
    pub form: KernelForm,
    /// `Full` or `None` (the structured stage supports these two).
    pub propagation: Propagation,
    pub optimize: OptimizeOptions,
    /// Folds of the cross-validation of stage 1 (0: none).
    pub cv_folds: usize,
    /// Truncation tolerance of the stage-1 Fourier basis (see `structured::basis`).
    pub tolerance: f64,
    /// The theodolite's noise variance σ_n² (rad²): stage 0's fixed noise and stage 1's
    /// noise floor (see [`cpa_preset_form`]).
    pub reference_noise_variance: f64,
}

impl Default for CpaFitOptions {
    fn default() -> Self {
        CpaFitOptions { axis: 0, teeth: 4, form: KernelForm::default(), propagation: Propagation::None, optimize: OptimizeOptions { restarts: 0, max_iter: 60, seed: 0 }, cv_folds: 5, tolerance: 1e-10, reference_noise_variance: THEODOLITE_NOISE_VAR }
    }
}

/// One calibrated axis.
#[derive(Clone, Debug)]
pub struct AxisCalibration {
    pub options: CpaFitOptions,
    pub stage0: GpModel,
    pub stage1: StructuredGp,
    /// Rank of the propagated stage-0 covariance term (0 in mode "none").
    pub propagated_rank: usize,
    pub cross_validation: Option<CrossValidation>,
    /// Wall seconds: stage 0, propagation, stage 1, cross-validation.
    pub seconds: [f64; 4],
}

fn now() -> f64 {
    // Instant is unavailable in wasm32-unknown-unknown; timings there come from JS.
    #[cfg(not(target_arch = "wasm32"))]
    {
        use std::time::{SystemTime, UNIX_EPOCH};
        SystemTime::now().duration_since(UNIX_EPOCH).map_or(0.0, |d| d.as_secs_f64())
    }
    #[cfg(target_arch = "wasm32")]
    {
        0.0
    }
}

/// Both CPA cascades need non-empty 2-D readings (φ_z, φ_x) in every stage and one PTB
/// reference per CPA reading (fields named as in the JS request).
pub(crate) fn check_stages(ptb0: &Points, cpa1: &Points, ptb1: &Points) -> Result<()> {
    for (p, field) in [(ptb0, "stage0.input"), (cpa1, "stage1.input"), (ptb1, "stage1.reference")] {
        if p.dims() != 2 || p.is_empty() {
            return Err(Error::shape(field, "2-D readings (φ_z, φ_x), at least one row", format!("{} rows of {} columns", p.len(), p.dims())));
        }
    }
    if cpa1.len() != ptb1.len() {
        return Err(Error::shape("stage1.reference", format!("{} rows, one per CPA reading", cpa1.len()), ptb1.len().to_string()));
    }
    Ok(())
}

/// Calibrate axis `opts.axis`: stage 0 on (`ptb0`, `theodolite0`), stage 1 on (`cpa1`, `ptb1`).
pub fn calibrate_axis(ptb0: &Points, theodolite0: &[f64], cpa1: &Points, ptb1: &Points, opts: &CpaFitOptions) -> Result<AxisCalibration> {
    if !matches!(opts.propagation, Propagation::Full | Propagation::None) {
        return Err(Error::field(
            "propagation",
            format!("\"full\" or \"none\" for the structured CPA stage (got \"{}\"; \"diagonal\" and \"literal\" need the dense engine, use fitCascade)", opts.propagation.name()),
        ));
    }
    check_stages(ptb0, cpa1, ptb1)?;
    let preset = cpa_preset_form(opts.teeth, opts.axis, opts.form, opts.reference_noise_variance)?;
    let st = &preset["stages"];
    let fit = FitOptions { optimize: Some(opts.optimize), ..FitOptions::default() };
    let t0 = now();
    let k0 = parse_kernel(&st[0]["kernel"]).map_err(|e| e.within("stages[0].kernel"))?;
    let n0 = Noise::from_spec(&st[0]["noise"]).map_err(|e| e.within("stages[0].noise"))?;
    let m0 = GpModel::fit(ptb0.clone(), theodolite0.to_vec(), k0, Mean::Input(opts.axis), n0, &fit).map_err(|e| e.within("stages[0]"))?;
    let t1 = now();
    // Virtual targets f̂_{2→3}(θ̄) and, for "full", their covariance as a factor in stage 0's
    // own Fourier features (rank ≤ its feature count, compressed to numerical rank).
    let targets = m0.predict_mean(ptb1).map_err(|e| e.within("stages[1].reference"))?;
    let factor = if opts.propagation == Propagation::Full {
        let s0_noise = LearnedNoise { variance: m0.noise().homoscedastic_variance(), bounds: (1e-300, f64::MAX), fixed: true };
        let no_opt = StructuredOptions { fit: FitOptions { optimize: None, ..FitOptions::default() }, ..StructuredOptions::default() };
        let s0 = StructuredGp::fit(ptb0.clone(), theodolite0.to_vec(), m0.kernel().clone_box(), Mean::Input(opts.axis), s0_noise, None, &no_opt)?
            .map_err(|why| Error::field("stages[0].kernel", format!("a kernel with a Fourier basis for the propagated covariance (got {why})")))?;
        Some(compress_factor(&s0.predictive_factor(ptb1)?, PROPAGATED_RANK_TOL)?)
    } else {
        None
    };
    let propagated_rank = factor.as_ref().map_or(0, |f| f.ncols());
    let t2 = now();
    let k1 = parse_kernel(&st[1]["kernel"]).map_err(|e| e.within("stages[1].kernel"))?;
    let nz = Noise::from_spec(&st[1]["noise"]).map_err(|e| e.within("stages[1].noise"))?.learned.ok_or_else(|| Error::field("stages[1].noise", "a gaussian noise σ²"))?;
    let so = StructuredOptions { fit, tolerance: opts.tolerance, ..StructuredOptions::default() };
    let m1 = StructuredGp::fit(cpa1.clone(), targets, k1, Mean::Input(opts.axis), nz, factor, &so)
        .map_err(|e| e.within("stages[1]"))?
        .map_err(|why| Error::field("stages[1].kernel", format!("a kernel with a Fourier basis (got {why})")))?;
    let t3 = now();
    let cross_validation = if opts.cv_folds >= 2 { Some(m1.cross_validate(opts.cv_folds, opts.optimize.seed)?) } else { None };
    let t4 = now();
    Ok(AxisCalibration { options: opts.clone(), stage0: m0, stage1: m1, propagated_rank, cross_validation, seconds: [t1 - t0, t2 - t1, t3 - t2, t4 - t3] })
}

/// The calibrated angle at CPA readings with its honest predictive variance and the parts it
/// is made of (all rad²).
#[derive(Clone, Debug, PartialEq)]
pub struct CpaPrediction {
    pub mean: Vec<f64>,
    /// `latent + noise + stage0`: the band for the true angle.
    pub variance: Vec<f64>,
    /// Stage 1's posterior variance of its latent map (includes the propagated stage-0
    /// covariance in mode "full").
    pub latent: Vec<f64>,
    /// Stage 1's learned noise σ²: its targets are noise-free readings mapped by stage 0, so
    /// σ² is what the kernel cannot represent, and that misfit is present at a new reading too.
    pub noise: f64,
    /// Mode "none" only (0 in "full", where the latent variance already carries it): stage 0's
    /// predictive variance at the reading. Stage 1 reproduces its targets, stage-0 error
    /// included, so that error reaches the calibrated angle (law of total variance, stage-0
    /// and stage-1 errors independent). It is evaluated at the CPA reading in place of the
    /// unknown PTB reading: the two differ by the sensors' errors (~1e-2 rad), three orders
    /// below the scale on which stage 0's variance changes (its lengthscales ≥ 0.5 rad).
    pub stage0: Vec<f64>,
}

impl AxisCalibration {
    /// Calibrated angle of this axis at CPA readings `cpa` (N × 2) and its predictive variance.
    /// Measured coverage of the 99 % band at the held-out cell centres: README (`cargo bench
    /// --bench cpa`).
    pub fn predict(&self, cpa: &Points) -> Result<CpaPrediction> {
        let (mean, latent) = self.stage1.predict(cpa)?;
        let noise = self.stage1.noise().variance;
        let stage0 = if self.options.propagation == Propagation::None { self.stage0.predict(cpa, false)?.variance } else { vec![0.0; cpa.len()] };
        let variance = (0..mean.len()).map(|i| latent[i] + noise + stage0[i]).collect();
        Ok(CpaPrediction { mean, variance, latent, noise, stage0 })
    }
}

/// Both output axes (z, then x) with the options of `opts` (its `axis` is ignored). The two
/// fits share nothing; natively they run on two threads at once.
pub fn calibrate_axes(ptb0: &Points, theodolite0: [&[f64]; 2], cpa1: &Points, ptb1: &Points, opts: &CpaFitOptions) -> Result<[AxisCalibration; 2]> {
    let axis = |a: usize| calibrate_axis(ptb0, theodolite0[a], cpa1, ptb1, &CpaFitOptions { axis: a, ..opts.clone() }).map_err(|e| e.within(&format!("axis {a}")));
    #[cfg(not(target_arch = "wasm32"))]
    let (z, x) = rayon::join(|| axis(0), || axis(1));
    #[cfg(target_arch = "wasm32")]
    let (z, x) = (axis(0), axis(1));
    Ok([z?, x?])
}
