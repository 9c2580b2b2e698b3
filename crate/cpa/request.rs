//! The CPA requests (the same in the JS API and the CLI): `fitCpa` `{stage0: {input, target},
//! stage1: {input, reference}, axis, teeth?, form?, propagation?, optimize?, cvFolds?,
//! referenceNoiseVariance?}` and `fitCpaLookup` `{stage0, stage1, axis}`, and the one rule by
//! which a request's settings go over the preset's ([`over_preset`]).

use super::{
    check_stages, cpa_preset_form, CpaFitOptions, CpaOptions, KernelForm, THEODOLITE_NOISE_VAR,
};
use crate::cascade::{CascadeRequest, Propagation, StageData, StageReadings};
use crate::error::{Error, Result};
use crate::points::Points;
use crate::request::Fields;
use serde_json::{Map, Value};

/// The keys whose values are option objects: a request's keys go over the preset's one by one.
const OPTION_OBJECTS: &[&str] = &["optimize", "fourier"];

/// The one rule by which given settings go over a preset's stage: a field given replaces the
/// preset's, except the option objects `optimize` and `fourier`, whose given keys replace the
/// preset's one by one (so `optimize: {restarts: 2}` keeps the preset's `maxIter` and `seed`),
/// and `optimize: false`, which turns the optimiser off.
pub fn over_preset(preset: &mut Map<String, Value>, given: &Map<String, Value>) {
    for (k, v) in given {
        match (preset.get_mut(k), v) {
            (Some(Value::Object(p)), Value::Object(g)) if OPTION_OBJECTS.contains(&k.as_str()) => {
                for (gk, gv) in g {
                    p.insert(gk.clone(), gv.clone());
                }
            }
            _ => {
                preset.insert(k.clone(), v.clone());
            }
        }
    }
}

/// The two stages' readings of a CPA calibration: stage 0 PTB readings and the theodolite's
/// for one axis, stage 1 CPA readings and the PTB's.
#[derive(Clone, Debug)]
pub struct CpaReadings {
    /// Stage 0 inputs: PTB readings (N₂ × 2).
    pub ptb0: Points,
    /// Stage 0 targets: the theodolite's readings of the calibrated axis.
    pub theodolite0: Vec<f64>,
    /// Stage 1 inputs: CPA readings (N₁ × 2).
    pub cpa1: Points,
    /// Stage 1 references: the PTB's readings at the same poses (N₁ × 2).
    pub ptb1: Points,
}

impl CpaReadings {
    /// `stage0` and `stage1` of a request; with `given`, the stage objects are only checked
    /// for fields they do not take and the readings are `given`.
    pub fn from_fields(r: &Fields, given: Option<CpaReadings>) -> Result<CpaReadings> {
        let s0 = r.get("stage0").unwrap_or(&Value::Null);
        let s0 = Fields::new(
            s0,
            "stage0",
            "an object {input, target}: PTB readings and the theodolite's for this axis",
            &["input", "target"],
            "no such field; stage0 takes",
        )?;
        let s1 = r.get("stage1").unwrap_or(&Value::Null);
        let s1 = Fields::new(
            s1,
            "stage1",
            "an object {input, reference}: CPA readings and the PTB's",
            &["input", "reference"],
            "no such field; stage1 takes",
        )?;
        if let Some(given) = given {
            return Ok(given);
        }
        let ptb0: Points = s0.require("input", "present")?;
        let theodolite0: Vec<f64> = s0.require("target", "present")?;
        CpaReadings::new(
            ptb0,
            theodolite0,
            s1.require("input", "present")?,
            s1.require("reference", "present")?,
        )
    }

    /// The readings, with one theodolite reading per stage-0 row.
    pub fn new(ptb0: Points, theodolite0: Vec<f64>, cpa1: Points, ptb1: Points) -> Result<Self> {
        if theodolite0.len() != ptb0.len() {
            return Err(Error::shape(
                "stage0.target",
                format!("{} values, one per row of stage0.input", ptb0.len()),
                theodolite0.len().to_string(),
            ));
        }
        Ok(CpaReadings { ptb0, theodolite0, cpa1, ptb1 })
    }
}

/// The `axis` of a CPA request: 0 (z) or 1 (x).
pub fn output_axis(r: &Fields) -> Result<usize> {
    r.get("axis")
        .and_then(Value::as_u64)
        .filter(|a| *a <= 1)
        .map(|a| a as usize)
        .ok_or_else(|| Error::field("axis", "0 (z, azimuth) or 1 (x, elevation)"))
}

/// A parsed `fitCpa` request.
#[derive(Clone, Debug)]
pub struct CpaRequest {
    /// The readings of both stages.
    pub readings: CpaReadings,
    /// Axis, preset and fit options.
    pub options: CpaFitOptions,
}

impl CpaRequest {
    /// The keys a `fitCpa` request takes (`onProgress`, a JS callback, is the binding's).
    pub const KEYS: &'static [&'static str] = &[
        "stage0",
        "stage1",
        "axis",
        "teeth",
        "form",
        "propagation",
        "optimize",
        "cvFolds",
        "referenceNoiseVariance",
        "onProgress",
    ];

    /// Parse a `fitCpa` request.
    pub fn from_json(v: &Value) -> Result<CpaRequest> {
        Self::from_json_with(v, None)
    }

    /// Parse a `fitCpa` request whose `stage0` and `stage1`, when `readings` is given, are
    /// taken from the caller rather than from `v` (the bindings' typed arrays).
    pub fn from_json_with(v: &Value, readings: Option<CpaReadings>) -> Result<CpaRequest> {
        let r = Fields::top(
            v,
            "request",
            "an object {stage0, stage1, axis, ...}",
            Self::KEYS,
            "no such fitCpa option; use",
        )?;
        let readings = CpaReadings::from_fields(&r, readings)?;
        let d = CpaFitOptions::default();
        let text = |key: &str| r.get(key).map(|v| v.as_str().unwrap_or(""));
        let options = CpaFitOptions {
            axis: output_axis(&r)?,
            teeth: r.whole("teeth", Some(d.teeth as u64), 10_000)? as usize,
            form: text("form").map_or(Ok(d.form), |f| KernelForm::parse(f, "form"))?,
            propagation: text("propagation")
                .map_or(Ok(d.propagation), |p| Propagation::parse(p, "propagation"))?,
            optimize: r.get("optimize").cloned(),
            cv_folds: r.whole("cvFolds", Some(d.cv_folds as u64), 1000)? as usize,
            reference_noise_variance: reference_noise(&r)?,
        };
        Ok(CpaRequest { readings, options })
    }

    /// The `fitCascade` request it stands for: the preset's stages with these readings.
    pub fn cascade_request(&self) -> Result<CascadeRequest> {
        cpa_cascade_request(&self.readings, &self.options)
    }
}

/// A `cpaPreset` request `{teeth?: 4, axis: 0 | 1, form?, referenceNoiseVariance?}` → the
/// preset's settings ([`cpa_preset_form`]).
pub fn cpa_preset_request(v: &Value) -> Result<Value> {
    let r = Fields::top(
        v,
        "options",
        "an object {teeth?, axis, form?, referenceNoiseVariance?}",
        &["teeth", "axis", "form", "referenceNoiseVariance"],
        "no such cpaPreset option; use",
    )?;
    let form = match r.get("form") {
        None => KernelForm::default(),
        Some(v) => KernelForm::parse(v.as_str().unwrap_or(""), "form")?,
    };
    let axis = r
        .get("axis")
        .and_then(Value::as_u64)
        .ok_or_else(|| Error::field("axis", "0 (z, azimuth) or 1 (x, elevation)"))?;
    let teeth = r.whole("teeth", Some(4), 10_000)? as usize;
    cpa_preset_form(teeth, axis as usize, form, reference_noise(&r)?)
}

/// `referenceNoiseVariance` (default: §4.5.4's theodolite, 1e-6 rad²); its range is checked
/// by the preset ([`cpa_preset_form`]).
pub fn reference_noise(r: &Fields) -> Result<f64> {
    match r.get("referenceNoiseVariance") {
        None => Ok(THEODOLITE_NOISE_VAR),
        Some(v) => v.as_f64().ok_or_else(|| {
            Error::field(
                "referenceNoiseVariance",
                format!("a number: the theodolite's noise variance in rad² (got {v})"),
            )
        }),
    }
}

/// The CPA preset's settings for `opts` (the `fitCascade` request without readings): the
/// preset of [`cpa_preset_form`], `opts.optimize` over each stage's by [`over_preset`], the
/// propagation mode and the cross-validation folds.
pub fn cpa_settings(opts: &CpaFitOptions) -> Result<Value> {
    let mut req = cpa_preset_form(opts.teeth, opts.axis, opts.form, opts.reference_noise_variance)?;
    if let Some(o) = &opts.optimize {
        let given: Map<String, Value> = [("optimize".to_string(), o.clone())].into_iter().collect();
        for s in req["stages"].as_array_mut().expect("the preset has stages") {
            over_preset(s.as_object_mut().expect("a preset stage is an object"), &given);
        }
    }
    req["propagation"] = Value::from(opts.propagation.name());
    req["cvFolds"] = Value::from(opts.cv_folds);
    Ok(req)
}

/// The typed `fitCascade` request of the CPA preset with these readings.
pub fn cpa_cascade_request(readings: &CpaReadings, opts: &CpaFitOptions) -> Result<CascadeRequest> {
    let CpaReadings { ptb0, theodolite0, cpa1, ptb1 } = readings;
    check_stages(ptb0, cpa1, ptb1)?;
    let stages = vec![
        Some(StageReadings { input: ptb0.clone(), data: StageData::Target(theodolite0.clone()) }),
        Some(StageReadings { input: cpa1.clone(), data: StageData::Reference(ptb1.clone()) }),
    ];
    CascadeRequest::from_json_with_readings(&cpa_settings(opts)?, stages)
}

/// A `simulateCpa` request `{seed, teeth?, n2?, n1?}` (defaults of [`CpaOptions`]).
pub fn cpa_simulation_request(v: &Value) -> Result<CpaOptions> {
    let r = Fields::top(
        v,
        "options",
        "an object {seed, teeth?, n2?, n1?}",
        &["seed", "teeth", "n2", "n1"],
        "no such simulateCpa option; use",
    )?;
    let d = CpaOptions::default();
    Ok(CpaOptions {
        seed: r.whole("seed", None, u64::MAX)?,
        teeth: r.whole("teeth", Some(d.teeth as u64), 10_000)? as usize,
        n2: r.whole("n2", Some(d.n2 as u64), 1_000_000)? as usize,
        n1: r.whole("n1", Some(d.n1 as u64), 4_000_000)? as usize,
    })
}

/// A `kernelPresets` request `{dims, teeth?: 4, axis?: 0}` → the presets of
/// [`kernel_presets`](super::kernel_presets).
pub fn kernel_presets_request(v: &Value) -> Result<Value> {
    let r = Fields::top(
        v,
        "options",
        "an object {dims, teeth?, axis?}",
        &["dims", "teeth", "axis"],
        "no such kernelPresets option; use",
    )?;
    let dims = r.whole("dims", None, 64)? as usize;
    let teeth = r.whole("teeth", Some(4), 10_000)? as usize;
    let axis = r.whole("axis", Some(0), 63)? as usize;
    super::kernel_presets(dims, teeth, axis)
}
