//! The 2-DOF CPA calibration of thesis §4.5 per output axis: the CPA preset ([`cpa_preset_form`])
//! with the user's (or the simulation's) readings, fitted by the one engine-agnostic
//! [`Cascade`]. At N1 = 6400 the engine choice puts stage 0 (PTB against the theodolite, 25
//! points) on the dense engine and stage 1 (CPA against the PTB's virtual targets) on the
//! Fourier engine; in mode "full" the stage-0 predictive covariance enters stage 1 as a
//! compressed low-rank term.

use super::request::{cpa_cascade_request, cpa_settings, CpaReadings};
use super::{KernelForm, THEODOLITE_NOISE_VAR};
use crate::cascade::{BandPrediction, Cascade, Propagation};
use crate::error::{Error, Result};
use crate::points::Points;
use serde_json::{json, Value};

/// How to calibrate one axis.
#[derive(Clone, Debug, PartialEq)]
pub struct CpaFitOptions {
    /// The axis to calibrate: 0 = z (azimuth), 1 = x (elevation).
    pub axis: usize,
    /// Number of rotor teeth n (the high-frequency period 2π/n).
    pub teeth: usize,
    /// Structure of the stage-1 kernel.
    pub form: KernelForm,
    /// How stage 1 takes stage 0's uncertainty.
    pub propagation: Propagation,
    /// Overrides the preset's optimiser options (`{restarts, maxIter, seed}`) when set.
    pub optimize: Option<Value>,
    /// Folds of the cross-validation reported per stage (0: none).
    pub cv_folds: usize,
    /// The theodolite's noise variance σ_n² (rad²): stage 0's fixed noise and stage 1's
    /// noise floor (see [`cpa_preset_form`](super::cpa_preset_form)).
    pub reference_noise_variance: f64,
}

impl Default for CpaFitOptions {
    fn default() -> Self {
        CpaFitOptions {
            axis: 0,
            teeth: 4,
            form: KernelForm::default(),
            propagation: Propagation::None,
            optimize: None,
            cv_folds: 5,
            reference_noise_variance: THEODOLITE_NOISE_VAR,
        }
    }
}

/// One calibrated axis: the options and the fitted cascade.
#[derive(Clone, Debug)]
pub struct AxisCalibration {
    /// The options it was calibrated with.
    pub options: CpaFitOptions,
    /// The fitted two-stage cascade (PTB → theodolite, CPA → PTB; thesis §4.5.2).
    pub cascade: Cascade,
}

/// Both CPA cascades need non-empty 2-D readings (φ_z, φ_x) in every stage and one PTB
/// reference per CPA reading (fields named as in the JS request).
pub(crate) fn check_stages(ptb0: &Points, cpa1: &Points, ptb1: &Points) -> Result<()> {
    for (p, field) in [(ptb0, "stage0.input"), (cpa1, "stage1.input"), (ptb1, "stage1.reference")] {
        if p.dims() != 2 || p.is_empty() {
            return Err(Error::shape(
                field,
                "2-D readings (φ_z, φ_x), at least one row",
                format!("{} rows of {} columns", p.len(), p.dims()),
            ));
        }
    }
    if cpa1.len() != ptb1.len() {
        return Err(Error::shape(
            "stage1.reference",
            format!("{} rows, one per CPA reading", cpa1.len()),
            ptb1.len().to_string(),
        ));
    }
    Ok(())
}

fn points_json(p: &Points) -> Value {
    json!({"dims": p.dims(), "data": p.data()})
}

/// The `fitCascade` request of the CPA preset with these readings, as JSON: stage 0 (`ptb0`,
/// `theodolite0`), stage 1 (`cpa1`, `ptb1`), the settings of [`cpa_settings`].
pub fn cpa_request(
    ptb0: &Points,
    theodolite0: &[f64],
    cpa1: &Points,
    ptb1: &Points,
    opts: &CpaFitOptions,
) -> Result<Value> {
    check_stages(ptb0, cpa1, ptb1)?;
    let mut req = cpa_settings(opts)?;
    let stages = req["stages"].as_array_mut().expect("the preset has stages");
    stages[0]["input"] = points_json(ptb0);
    stages[0]["target"] = json!(theodolite0);
    stages[1]["input"] = points_json(cpa1);
    stages[1]["reference"] = points_json(ptb1);
    Ok(req)
}

/// Calibrate axis `opts.axis`: the CPA preset fitted by [`Cascade`].
pub fn calibrate_axis(
    ptb0: &Points,
    theodolite0: &[f64],
    cpa1: &Points,
    ptb1: &Points,
    opts: &CpaFitOptions,
) -> Result<AxisCalibration> {
    let readings = CpaReadings {
        ptb0: ptb0.clone(),
        theodolite0: theodolite0.to_vec(),
        cpa1: cpa1.clone(),
        ptb1: ptb1.clone(),
    };
    let cascade = cpa_cascade_request(&readings, opts)?.fit()?;
    Ok(AxisCalibration { options: opts.clone(), cascade })
}

impl AxisCalibration {
    /// Calibrated angle of this axis at CPA readings `cpa` (N × 2) and its honest band
    /// ([`BandPrediction`]). Measured coverage of the 99 % band at the held-out cell centres:
    /// `cargo bench --bench cpa`.
    pub fn predict(&self, cpa: &Points) -> Result<BandPrediction> {
        self.cascade.predict(cpa, false)
    }
}

/// Both output axes (z, then x) with the options of `opts` (its `axis` is ignored). The two
/// fits share nothing; natively they run on two threads at once.
pub fn calibrate_axes(
    ptb0: &Points,
    theodolite0: [&[f64]; 2],
    cpa1: &Points,
    ptb1: &Points,
    opts: &CpaFitOptions,
) -> Result<[AxisCalibration; 2]> {
    let axis = |a: usize| {
        calibrate_axis(ptb0, theodolite0[a], cpa1, ptb1, &CpaFitOptions { axis: a, ..opts.clone() })
            .map_err(|e| e.within(&format!("axis {a}")))
    };
    #[cfg(not(target_arch = "wasm32"))]
    let (z, x) = rayon::join(|| axis(0), || axis(1));
    #[cfg(target_arch = "wasm32")]
    let (z, x) = (axis(0), axis(1));
    Ok([z?, x?])
}
