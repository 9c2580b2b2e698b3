//! `fitCascade` / `Cascade`, `fitLookupCascade`, `simulateCase2`, `monteCarloCase2` for
//! JavaScript.

use super::convert::{
    block_numbers, block_points, cov_option, f64s, field, file_json, js_error, object,
    or_undefined, plain, to_json, to_json_skipping,
};
use super::gp::JsGpModel;
use cascal::cascade::{Cascade, CascadeRequest, StageData, StageReadings};
use cascal::error::Error;
use cascal::request::points_from_json;
use cascal::simulate::{monte_carlo_case2, Case2Request, McOptions};
use wasm_bindgen::prelude::*;
use wasm_bindgen::JsCast;

/// A fitted cascade f̂_{1→n} of GP stages (from `fitCascade`, `fitCpa` or `Cascade.fromJSON`).
#[wasm_bindgen(js_name = Cascade)]
pub struct JsCascade {
    inner: Cascade,
}

/// Fit a cascade `{stages, propagation?, optimize?, warmStart?, jitter?, engine?, fourier?,
/// cvFolds?, onProgress?}` → `Cascade`. Stage 0 is `{input, target}` (the first-stage
/// regression), each later stage `{input, reference}` (readings of the sensor above, passed
/// through the cascade so far); per-stage `kernel`, `mean`, `noise`, `optimize`, `engine`,
/// `fourier` override the request's. `propagation` ("full" by default, "literal", "diagonal",
/// "none") says how stage k's uncertainty enters stage k+1. `onProgress(event)` is called
/// after every likelihood evaluation (an exception it throws is rethrown). Errors name the
/// field (`stages[1].reference`, ...).
#[wasm_bindgen(js_name = fitCascade)]
pub fn fit_cascade(
    #[wasm_bindgen(unchecked_param_type = "CascadeRequest")] request: JsValue,
) -> Result<JsCascade, JsValue> {
    let callback = progress_callback(&request)?;
    let req = cascade_request(&request)?;
    Ok(JsCascade { inner: fit_reporting(req, callback.as_ref())? })
}

/// Run part of a cascade fit's optimisations (its stages' optimiser starts), as `fitGpStarts`
/// does for one GP: `batches[i]` (`{run, done?}`) limits the fit's i-th optimisation (stage
/// by stage; an empty batch past the list) → `{optimization, planned, used, agree, reports,
/// cascade?}`. An optimisation whose `done` reports decide it finishes from them and the fit
/// goes on; the first that is not decided runs only its batch's `run` (`reports`, in that
/// order) and the fit stops there (`optimization` names it). When every optimisation is
/// decided, `cascade` is the finished fit — identical to `fitCascade(request)`. The Node entry's
/// `fitCascade` runs each stage's starts on worker threads this way, and so does the page.
/// `onProgress` is called after every likelihood evaluation of this call.
#[wasm_bindgen(js_name = fitCascadeStarts, unchecked_return_type = "CascadeBatchResult")]
pub fn fit_cascade_starts(
    #[wasm_bindgen(unchecked_param_type = "CascadeRequest")] request: JsValue,
    #[wasm_bindgen(unchecked_param_type = "StartBatch[]")] batches: JsValue,
) -> Result<JsValue, JsValue> {
    let callback = progress_callback(&request)?;
    let req = cascade_request(&request)?;
    let list = to_json(&batches, "batches")?;
    if !list.is_array() {
        return Err(js_error(Error::field("batches", "an array of batches {run, done?}")));
    }
    let batches = super::gp::start_batches(&list, "batches").map_err(js_error)?;
    let (fit, outcome) =
        cascal::optimize::with_start_batches(batches, || fit_reporting(req, callback.as_ref()));
    let cascade = match fit {
        Ok(c) => Some(c),
        Err(_) if outcome.pending() => None,
        Err(e) => return Err(e),
    };
    super::gp::batch_result(
        &outcome,
        cascade.map(|c| ("cascade", JsValue::from(JsCascade { inner: c }))),
    )
}

/// `request.onProgress` when it is a function.
pub(super) fn progress_callback(request: &JsValue) -> Result<Option<js_sys::Function>, JsValue> {
    let f = js_sys::Reflect::get(request, &JsValue::from_str("onProgress"))
        .unwrap_or(JsValue::UNDEFINED);
    if f.is_undefined() || f.is_null() {
        return Ok(None);
    }
    Ok(Some(f.dyn_into().map_err(|_| js_error(Error::field("onProgress", "a function (event)")))?))
}

/// Fit, calling `callback(event)` after every evaluation; once the callback throws it is not
/// called again, and its exception is rethrown when the fit returns.
pub(super) fn fit_reporting(
    req: CascadeRequest,
    callback: Option<&js_sys::Function>,
) -> Result<Cascade, JsValue> {
    let thrown: std::cell::RefCell<Option<JsValue>> = Default::default();
    let on_progress = |e: &cascal::cascade::ProgressEvent| {
        if let (Some(f), None) = (callback, thrown.borrow().as_ref()) {
            let event = plain(e).unwrap_or(JsValue::NULL);
            if let Err(err) = f.call1(&JsValue::NULL, &event) {
                *thrown.borrow_mut() = Some(err);
            }
        }
    };
    let res = req.fit_observed(&on_progress);
    if let Some(e) = thrown.into_inner() {
        return Err(e);
    }
    res.map_err(js_error)
}

/// Which engine each stage of a `fitCascade` request would run on, the memory it needs and the cost
/// model's time, without fitting: `{ok, stages: [{engine, reason, rows, bytes, withinBudget,
/// estimatedSeconds, message?}]}` (`message`: why a stage cannot run and what to change).
#[wasm_bindgen(js_name = estimateCascade, unchecked_return_type = "CascadeEstimate")]
pub fn estimate_cascade(
    #[wasm_bindgen(unchecked_param_type = "CascadeRequest")] request: JsValue,
) -> Result<JsValue, JsValue> {
    let req = cascade_request(&request)?;
    let stages = req.estimate().map_err(js_error)?;
    let ok = stages.iter().all(|s| s.message.is_none());
    plain(&serde_json::json!({"ok": ok, "stages": stages}))
}

impl JsCascade {
    pub(super) fn new(inner: Cascade) -> Self {
        JsCascade { inner }
    }

    /// The core cascade.
    pub(super) fn inner(&self) -> &Cascade {
        &self.inner
    }
}

#[wasm_bindgen(js_class = Cascade)]
impl JsCascade {
    /// The calibrated value at first-stage readings `xq` and its honest band: `{mean,
    /// variance, parts: {latent, noise, upstream}}` with `variance = latent + noise +
    /// upstream` (the 99 % band is mean ± 2.576 √variance); `{cov: true}` adds `cov`, the
    /// final stage's latent covariance (row-major M × M).
    #[wasm_bindgen(unchecked_return_type = "BandPrediction")]
    pub fn predict(
        &self,
        #[wasm_bindgen(unchecked_param_type = "Points")] xq: JsValue,
        #[wasm_bindgen(unchecked_optional_param_type = "PredictOptions")] options: Option<JsValue>,
    ) -> Result<JsValue, JsValue> {
        let options = or_undefined(options);
        let xq = points_from_json(&to_json(&xq, "xq")?, "xq").map_err(js_error)?;
        let p = self.inner.predict(&xq, cov_option(&options)?).map_err(js_error)?;
        Ok(band_js(&p))
    }

    /// Stage `k` as a `GpModel` (0 = the first-stage regression).
    pub fn stage(&self, k: f64) -> Result<JsGpModel, JsValue> {
        if !(k.is_finite() && k >= 0.0 && k.fract() == 0.0) {
            return Err(js_error(Error::field("k", "a non-negative whole stage index")));
        }
        let s = self.inner.stage(k as usize).map_err(js_error)?;
        Ok(JsGpModel::new(s.model.clone()))
    }

    /// Per stage: engine and why, rows, seconds, LML, σ², kernel, propagated rank, warnings,
    /// optimiser starts, cross-validation.
    #[wasm_bindgen(unchecked_return_type = "CascadeReport")]
    pub fn report(&self) -> Result<JsValue, JsValue> {
        plain(&self.inner.report())
    }

    /// The number of stages.
    #[wasm_bindgen(getter, js_name = nStages)]
    pub fn n_stages(&self) -> u32 {
        self.inner.n_stages() as u32
    }

    /// The propagation mode the cascade was fitted with: "full", "literal", "diagonal" or
    /// "none".
    #[wasm_bindgen(getter, unchecked_return_type = "Propagation")]
    pub fn propagation(&self) -> String {
        self.inner.propagation().name().to_string()
    }

    /// The cascade file (`cascal.cascade`: every stage's model file and reference readings)
    /// as a plain object (`JSON.stringify(cascade)` writes it).
    #[wasm_bindgen(js_name = toJSON, unchecked_return_type = "CascadeFile")]
    pub fn to_json(&self) -> Result<JsValue, JsValue> {
        plain(&self.inner.to_json())
    }

    /// Load a cascade file (JSON text or the object `toJSON` returned); each stage is
    /// conditioned again, not refitted, so predictions are bit-identical to the saved
    /// cascade's. Errors name the field (`field: "cascade"` for a file that is not an object).
    #[wasm_bindgen(js_name = fromJSON)]
    pub fn from_json(
        #[wasm_bindgen(unchecked_param_type = "string | CascadeFile")] file: JsValue,
    ) -> Result<JsCascade, JsValue> {
        let v = file_json(&file, "cascade")?;
        Ok(JsCascade { inner: Cascade::from_json(&v).map_err(js_error)? })
    }
}

/// One simulated run of Case 2.1/2.2 (eq. 2.38): `{case, seed, n1?: 100, run?: 0}` →
/// `{case, d2: {y2, y3}, d1: {y1, y2}, truth: {y1, y3}, rejections}`: the two data sets as
/// 1-D Float64Array columns (D2: bench y2 vs reference y3; D1: device y1 vs bench y2) and the
/// truth on the 2000-point J grid (f_{1→3}).
#[wasm_bindgen(js_name = simulateCase2, unchecked_return_type = "Case2Simulation")]
pub fn simulate_case2_js(
    #[wasm_bindgen(unchecked_param_type = "Case2Options")] options: JsValue,
) -> Result<JsValue, JsValue> {
    let req = Case2Request::from_json(&to_json(&options, "options")?).map_err(js_error)?;
    let (case, d) = (req.case, req.simulate().map_err(js_error)?);
    let (gy1, gy3) = d.j_grid();
    Ok(object(&[
        ("case", JsValue::from_str(case.name())),
        ("d2", object(&[("y2", f64s(&d.d2_y2)), ("y3", f64s(&d.d2_y3))])),
        ("d1", object(&[("y1", f64s(&d.d1_y1)), ("y2", f64s(&d.d1_y2))])),
        ("truth", object(&[("y1", f64s(&gy1)), ("y3", f64s(&gy3))])),
        ("rejections", JsValue::from(d.rejections as u32)),
    ]))
}

/// Monte Carlo shard `firstRun .. firstRun + runs` of Case 2.1/2.2, single-threaded:
/// `{case, runs, seed, firstRun?, n1?, methods?, restarts0?, restarts1?, maxIter?,
/// onProgress?}` → `{J: {method: Float64Array}, summary, winRate, distribution, errors, ...}`;
/// `onProgress(done, total)` is called after every run.
#[wasm_bindgen(js_name = monteCarloCase2, unchecked_return_type = "MonteCarloResult")]
pub fn monte_carlo_case2_js(
    #[wasm_bindgen(unchecked_param_type = "MonteCarloOptions")] options: JsValue,
) -> Result<JsValue, JsValue> {
    let on_progress = js_sys::Reflect::get(&options, &JsValue::from_str("onProgress"))
        .unwrap_or(JsValue::UNDEFINED);
    let callback: Option<js_sys::Function> = if on_progress.is_undefined() || on_progress.is_null()
    {
        None
    } else {
        Some(
            on_progress
                .dyn_into()
                .map_err(|_| js_error(Error::field("onProgress", "a function (done, total)")))?,
        )
    };
    let opts = McOptions::from_json(&to_json(&options, "")?).map_err(js_error)?;
    let mut thrown: Option<JsValue> = None;
    let res = monte_carlo_case2(&opts, &mut |done, total| {
        if let (Some(f), None) = (&callback, &thrown) {
            if let Err(e) =
                f.call2(&JsValue::NULL, &JsValue::from(done as u32), &JsValue::from(total as u32))
            {
                thrown = Some(e);
            }
        }
    });
    if let Some(e) = thrown {
        // The callback threw: surface it instead of silently continuing.
        return Err(e);
    }
    let full = res.to_json();
    let j = js_sys::Object::new();
    for (m, method) in res.methods.iter().enumerate() {
        let _ = js_sys::Reflect::set(&j, &JsValue::from_str(method.name()), &f64s(&res.j[m]));
    }
    let pairs = [
        ("case", JsValue::from_str(res.case.name())),
        ("seed", JsValue::from(res.seed as f64)),
        ("firstRun", JsValue::from(res.first_run as f64)),
        ("runs", JsValue::from(res.runs as u32)),
        ("rejections", JsValue::from(res.rejections as f64)),
        ("J", j.into()),
        ("summary", plain(&full["summary"])?),
        ("winRate", plain(&full["winRate"])?),
        ("distribution", plain(&full["distribution"])?),
        ("errors", plain(&full["errors"])?),
    ];
    Ok(object(&pairs))
}

/// A cascade's band prediction as a JS object.
pub(super) fn band_js(p: &cascal::cascade::BandPrediction) -> JsValue {
    let parts = object(&[
        ("latent", f64s(&p.latent)),
        ("noise", JsValue::from(p.noise)),
        ("upstream", f64s(&p.upstream)),
    ]);
    let mut pairs =
        vec![("mean", f64s(&p.mean)), ("variance", f64s(&p.variance)), ("parts", parts)];
    if let Some(c) = &p.cov {
        pairs.push(("cov", f64s(c)));
    }
    object(&pairs)
}

/// A `fitCascade` request from JS: the readings of every stage whose readings are all typed
/// arrays (`input`, and `target` on stage 0 or `reference` later) cross as blocks of numbers;
/// the rest as JSON.
pub(super) fn cascade_request(request: &JsValue) -> Result<CascadeRequest, JsValue> {
    let stages = field(request, "stages");
    let Some(stages) = stages.dyn_ref::<js_sys::Array>() else {
        return CascadeRequest::from_json(&to_json(request, "")?).map_err(js_error);
    };
    let mut skip = Vec::new();
    let mut readings = Vec::with_capacity(stages.length() as usize);
    for (k, stage) in stages.iter().enumerate() {
        let at = format!("stages[{k}]");
        let key = if k == 0 { "target" } else { "reference" };
        let other = if k == 0 { "reference" } else { "target" };
        let input = block_points(&stage, "input", &format!("{at}.input"))?;
        let data = match k {
            0 => block_numbers(&stage, key, &format!("{at}.{key}"))?.map(StageData::Target),
            _ => block_points(&stage, key, &format!("{at}.{key}"))?.map(StageData::Reference),
        };
        readings.push(match (input, data) {
            (Some(input), Some(data)) if field(&stage, other).is_undefined() => {
                skip.extend([format!("{at}.input"), format!("{at}.{key}")]);
                Some(StageReadings { input, data })
            }
            _ => None,
        });
    }
    let v = to_json_skipping(request, &skip)?;
    CascadeRequest::from_json_with_readings(&v, readings).map_err(js_error)
}
