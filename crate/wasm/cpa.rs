//! `simulateCpa`, `cpaPreset`, `fitCpa` → `CpaCalibration` and `fitCpaLookup` for JavaScript:
//! the 2-DOF CPA case of thesis §4.5 at the thesis's scale (structured stage 1).

use super::convert::{f64s, js_error, object, plain, to_json, whole};
use crate::cascade::Propagation;
use crate::cpa::{calibrate_axis, cpa_preset_form, simulate_cpa, AxisCalibration, CpaFitOptions, CpaOptions, CpaSet, KernelForm, THEODOLITE_NOISE_VAR};
use crate::error::Error;
use crate::optimize::OptimizeOptions;
use crate::points::Points;
use crate::spec::{f64_list, points_from_json};
use serde_json::{Map, Value};
use wasm_bindgen::prelude::*;

/// Reject keys of `obj` outside `allowed`; `parent` is the field path of `obj` ("" at the top).
pub(super) fn check_keys(obj: &Map<String, Value>, allowed: &[&str], what: &str, parent: &str) -> Result<(), JsValue> {
    match obj.keys().find(|k| !allowed.contains(&k.as_str())) {
        Some(k) => {
            let k = crate::error::key(k);
            let field = if parent.is_empty() { k } else { format!("{parent}.{k}") };
            Err(js_error(Error::field(field, format!("no such {what} option; use {}", allowed.join(", ")))))
        }
        None => Ok(()),
    }
}

fn set_js(s: &CpaSet) -> JsValue {
    let pts = |p: &Points| object(&[("data", f64s(p.data())), ("dims", JsValue::from(p.dims() as u32))]);
    object(&[
        ("truth", pts(&s.truth)),
        ("ptb", pts(&s.ptb)),
        ("cpa", pts(&s.cpa)),
        ("theodolite", object(&[("z", f64s(&s.theodolite[0])), ("x", f64s(&s.theodolite[1]))])),
    ])
}

/// Simulate the §4.5.4 case: `{seed, teeth?: 4, n2?: 25, n1?: 6400}` → stage0 (PTB vs
/// theodolite), stage1 (CPA vs PTB) and heldOut (cell centres), each {truth, ptb, cpa,
/// theodolite} with row-major 2-column points (φ_z, φ_x) in radians.
#[wasm_bindgen(js_name = simulateCpa)]
pub fn simulate_cpa_js(#[wasm_bindgen(unchecked_param_type = "{seed: number; teeth?: number; n2?: number; n1?: number}")] options: JsValue) -> Result<JsValue, JsValue> {
    let o = to_json(&options, "options")?;
    let obj = o.as_object().ok_or_else(|| js_error(Error::field("options", "an object {seed, teeth?, n2?, n1?}")))?;
    check_keys(obj, &["seed", "teeth", "n2", "n1"], "simulateCpa", "")?;
    let d = CpaOptions::default();
    let opts = CpaOptions {
        seed: whole(obj.get("seed"), "seed", None, u64::MAX)?,
        teeth: whole(obj.get("teeth"), "teeth", Some(d.teeth as u64), 10_000)? as usize,
        n2: whole(obj.get("n2"), "n2", Some(d.n2 as u64), 1_000_000)? as usize,
        n1: whole(obj.get("n1"), "n1", Some(d.n1 as u64), 4_000_000)? as usize,
    };
    let sim = simulate_cpa(opts).map_err(js_error)?;
    Ok(object(&[("stage0", set_js(&sim.stage0)), ("stage1", set_js(&sim.stage1)), ("heldOut", set_js(&sim.held_out))]))
}

/// The recommended stage specs `{stages: [stage0, stage1], propagation}` for axis 0 (z) or 1 (x).
#[wasm_bindgen(js_name = cpaPreset)]
pub fn cpa_preset_js(#[wasm_bindgen(unchecked_param_type = "{teeth?: number; axis: number; form?: \"sum\" | \"product\"; referenceNoiseVariance?: number}")] options: JsValue) -> Result<JsValue, JsValue> {
    let o = to_json(&options, "options")?;
    let obj = o.as_object().ok_or_else(|| js_error(Error::field("options", "an object {teeth?, axis, form?, referenceNoiseVariance?}")))?;
    check_keys(obj, &["teeth", "axis", "form", "referenceNoiseVariance"], "cpaPreset", "")?;
    let form = match obj.get("form") {
        None | Some(Value::Null) => KernelForm::default(),
        Some(v) => KernelForm::parse(v.as_str().unwrap_or(""), "form").map_err(js_error)?,
    };
    let axis = obj.get("axis").and_then(Value::as_u64).ok_or_else(|| js_error(Error::field("axis", "0 (z, azimuth) or 1 (x, elevation)")))?;
    let preset = cpa_preset_form(whole(obj.get("teeth"), "teeth", Some(4), 10_000)? as usize, axis as usize, form, reference_noise(obj)?).map_err(js_error)?;
    plain(&preset)
}

/// `referenceNoiseVariance` of a CPA request (default: §4.5.4's theodolite, 1e-6 rad²).
fn reference_noise(obj: &Map<String, Value>) -> Result<f64, JsValue> {
    match obj.get("referenceNoiseVariance") {
        None | Some(Value::Null) => Ok(THEODOLITE_NOISE_VAR),
        // the value's range is checked by the core's preset (cpa_preset_form)
        Some(v) => v.as_f64().ok_or_else(|| js_error(Error::field("referenceNoiseVariance", format!("a number: the theodolite's noise variance in rad² (got {v})")))),
    }
}

/// Stage data of a CPA request: stage0 {input, target}, stage1 {input, reference}.
pub(super) fn stages(obj: &Map<String, Value>) -> Result<(Points, Vec<f64>, Points, Points), JsValue> {
    let s0 = obj.get("stage0").and_then(Value::as_object).ok_or_else(|| js_error(Error::field("stage0", "an object {input, target}: PTB readings and the theodolite's for this axis")))?;
    let s1 = obj.get("stage1").and_then(Value::as_object).ok_or_else(|| js_error(Error::field("stage1", "an object {input, reference}: CPA readings and the PTB's")))?;
    let get = |o: &Map<String, Value>, k: &str, at: &str| o.get(k).cloned().ok_or_else(|| js_error(Error::field(format!("{at}.{k}"), "present")));
    let ptb0 = points_from_json(&get(s0, "input", "stage0")?, "stage0.input").map_err(js_error)?;
    let target = f64_list(&get(s0, "target", "stage0")?, "stage0.target").map_err(js_error)?;
    if target.len() != ptb0.len() {
        return Err(js_error(Error::shape("stage0.target", format!("{} values, one per row of stage0.input", ptb0.len()), target.len().to_string())));
    }
    let cpa1 = points_from_json(&get(s1, "input", "stage1")?, "stage1.input").map_err(js_error)?;
    let ptb1 = points_from_json(&get(s1, "reference", "stage1")?, "stage1.reference").map_err(js_error)?;
    Ok((ptb0, target, cpa1, ptb1))
}

/// The `axis` field of a CPA request: 0 (z) or 1 (x).
pub(super) fn output_axis(obj: &Map<String, Value>) -> Result<usize, JsValue> {
    obj.get("axis").and_then(Value::as_u64).filter(|a| *a <= 1).map(|a| a as usize).ok_or_else(|| js_error(Error::field("axis", "0 (z, azimuth) or 1 (x, elevation)")))
}

/// One calibrated CPA axis (stage 0 dense, stage 1 structured).
#[wasm_bindgen(js_name = CpaCalibration)]
pub struct JsCpaCalibration {
    inner: AxisCalibration,
}

/// Fit `{stage0: {input, target}, stage1: {input, reference}, axis, teeth?, form?,
/// propagation?: "full" | "none", optimize?, cvFolds?, referenceNoiseVariance?}`.
#[wasm_bindgen(js_name = fitCpa)]
pub fn fit_cpa(#[wasm_bindgen(unchecked_param_type = "CpaRequest")] request: JsValue) -> Result<JsCpaCalibration, JsValue> {
    let o = to_json(&request, "")?;
    let obj = o.as_object().ok_or_else(|| js_error(Error::field("request", "an object {stage0, stage1, axis, ...}")))?;
    check_keys(obj, &["stage0", "stage1", "axis", "teeth", "form", "propagation", "optimize", "cvFolds", "referenceNoiseVariance"], "fitCpa", "")?;
    let (ptb0, target, cpa1, ptb1) = stages(obj)?;
    let d = CpaFitOptions::default();
    let axis = output_axis(obj)?;
    let form = match obj.get("form") {
        None | Some(Value::Null) => d.form,
        Some(v) => KernelForm::parse(v.as_str().unwrap_or(""), "form").map_err(js_error)?,
    };
    let propagation = match obj.get("propagation") {
        None | Some(Value::Null) => d.propagation,
        Some(v) => Propagation::parse(v.as_str().unwrap_or(""), "propagation").map_err(js_error)?,
    };
    let mut optimize = d.optimize;
    if let Some(op) = obj.get("optimize").filter(|v| !v.is_null()) {
        let op = op.as_object().ok_or_else(|| js_error(Error::field("optimize", "an object {restarts?, maxIter?, seed?}")))?;
        check_keys(op, &["restarts", "maxIter", "seed"], "optimize", "optimize")?;
        optimize = OptimizeOptions {
            restarts: whole(op.get("restarts"), "optimize.restarts", Some(optimize.restarts as u64), 100)? as usize,
            max_iter: whole(op.get("maxIter"), "optimize.maxIter", Some(optimize.max_iter), 10_000)?,
            seed: whole(op.get("seed"), "optimize.seed", Some(optimize.seed), u64::MAX)?,
        };
    }
    let opts = CpaFitOptions { axis, teeth: whole(obj.get("teeth"), "teeth", Some(d.teeth as u64), 10_000)? as usize, form, propagation, optimize, cv_folds: whole(obj.get("cvFolds"), "cvFolds", Some(d.cv_folds as u64), 1000)? as usize, tolerance: d.tolerance, reference_noise_variance: reference_noise(obj)? };
    Ok(JsCpaCalibration { inner: calibrate_axis(&ptb0, &target, &cpa1, &ptb1, &opts).map_err(js_error)? })
}

#[wasm_bindgen(js_class = CpaCalibration)]
impl JsCpaCalibration {
    /// Calibrated angle (mean) at CPA readings `xq` and its predictive variance for the true
    /// angle, `variance = latentVariance + noiseVariance + stage0Variance` (see the core's
    /// `CpaPrediction`: stage 1's latent posterior, its learned misfit σ², and in mode "none"
    /// stage 0's variance carried through the cascade).
    #[wasm_bindgen(unchecked_return_type = "{mean: Float64Array; variance: Float64Array; latentVariance: Float64Array; noiseVariance: number; stage0Variance: Float64Array}")]
    pub fn predict(&self, #[wasm_bindgen(unchecked_param_type = "Points")] xq: JsValue) -> Result<JsValue, JsValue> {
        let xq = points_from_json(&to_json(&xq, "xq")?, "xq").map_err(js_error)?;
        let p = self.inner.predict(&xq).map_err(js_error)?;
        Ok(object(&[("mean", f64s(&p.mean)), ("variance", f64s(&p.variance)), ("latentVariance", f64s(&p.latent)), ("noiseVariance", JsValue::from(p.noise)), ("stage0Variance", f64s(&p.stage0))]))
    }

    /// What was fitted: both stages' hyperparameters and LML, basis size, propagated rank,
    /// cross-validation, timings.
    #[wasm_bindgen(js_name = toJSON)]
    pub fn to_json(&self) -> Result<JsValue, JsValue> {
        let c = &self.inner;
        let s1 = &c.stage1;
        let summary = serde_json::json!({
            "axis": c.options.axis,
            "teeth": c.options.teeth,
            "form": c.options.form.name(),
            "propagation": c.options.propagation.name(),
            "referenceNoiseVariance": c.options.reference_noise_variance,
            "stage0": {"kernel": c.stage0.kernel().to_spec(), "noiseVariance": c.stage0.noise().homoscedastic_variance(), "logMarginalLikelihood": c.stage0.log_marginal_likelihood(), "jitter": c.stage0.jitter()},
            "stage1": {"kernel": s1.kernel().to_spec(), "noiseVariance": s1.noise().variance, "logMarginalLikelihood": s1.log_marginal_likelihood(),
                       "featureColumns": s1.basis().n_columns(), "propagatedRank": c.propagated_rank, "neglectedPriorVariance": s1.neglected_variance().map_err(js_error)?,
                       "optimizer": s1.optimizer()},
            "crossValidation": c.cross_validation,
        });
        plain(&summary)
    }
}
