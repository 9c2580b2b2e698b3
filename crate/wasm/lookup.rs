//! `fitLookupCascade` / `LookupCascade` and `fitCpaLookup` / `CpaLookup` for JavaScript: the
//! lookup-table cascades (Alternative 2 of thesis §2.5.1).

use super::convert::{f64s, file_json, js_error, object, plain, to_json};
use cascal::cpa::{output_axis, CpaReadings};
use cascal::error::Error;
use cascal::lookup::{CpaLookup, LookupCascade};
use cascal::request::points_from_json;
use cascal::request::Fields;
use wasm_bindgen::prelude::*;

/// A cascade of 1-D lookup tables (Alternative 2 of thesis §2.5.1), from `fitLookupCascade` or
/// `LookupCascade.fromJSON`. Tables carry no uncertainty: `predict` gives `variance: null`.
#[wasm_bindgen(js_name = LookupCascade)]
pub struct JsLookupCascade {
    inner: LookupCascade,
}

/// Fit a lookup-table cascade `{stages: [{input, target}, {input, reference}, ...],
/// interpolation?: "cubic" | "linear"}` → `LookupCascade` (1-D inputs; each stage's table maps
/// its readings to the values of the stage above, cubic by default). Errors name the field
/// (`stages[0].target`, ...).
#[wasm_bindgen(js_name = fitLookupCascade)]
pub fn fit_lookup_cascade(
    #[wasm_bindgen(unchecked_param_type = "LookupRequest")] request: JsValue,
) -> Result<JsLookupCascade, JsValue> {
    Ok(JsLookupCascade {
        inner: LookupCascade::from_request(&to_json(&request, "")?).map_err(js_error)?,
    })
}

#[wasm_bindgen(js_class = LookupCascade)]
impl JsLookupCascade {
    /// The calibrated value at first-stage readings `xq` (1-D): `{mean, variance: null}`
    /// (a lookup table has no predictive variance).
    #[wasm_bindgen(unchecked_return_type = "LookupPrediction")]
    pub fn predict(
        &self,
        #[wasm_bindgen(unchecked_param_type = "number[] | Float64Array")] xq: JsValue,
    ) -> Result<JsValue, JsValue> {
        let xq = points_from_json(&to_json(&xq, "xq")?, "xq").map_err(js_error)?;
        if xq.dims() != 1 {
            return Err(js_error(Error::shape(
                "xq",
                "1 column (lookup tables are 1-D)",
                format!("{} columns", xq.dims()),
            )));
        }
        Ok(lookup_prediction(&self.inner.predict(xq.data())))
    }

    /// The model file (`cascal.lookup-cascade`) as a plain object; `JSON.stringify(lookup)`
    /// writes it.
    #[wasm_bindgen(js_name = toJSON, unchecked_return_type = "LookupCascadeFile")]
    pub fn to_json(&self) -> Result<JsValue, JsValue> {
        plain(&self.inner.to_json())
    }

    /// Load a model file (JSON text or the object `toJSON` returned); predictions are
    /// bit-identical to the saved cascade's.
    #[wasm_bindgen(js_name = fromJSON)]
    pub fn from_json(
        #[wasm_bindgen(unchecked_param_type = "string | LookupCascadeFile")] file: JsValue,
    ) -> Result<JsLookupCascade, JsValue> {
        let v = file_json(&file, "lookup")?;
        Ok(JsLookupCascade { inner: LookupCascade::from_json(&v).map_err(js_error)? })
    }
}

/// The 2-D periodic bilinear lookup-table cascade (Alternative 2) for one CPA axis, from
/// `fitCpaLookup` or `CpaLookup.fromJSON`; rows in grid order (φ_z outer) as `simulateCpa`
/// returns them. Tables carry no uncertainty: `predict` gives `variance: null`.
#[wasm_bindgen(js_name = CpaLookup)]
pub struct JsCpaLookup {
    inner: CpaLookup,
}

/// Fit the two periodic tables of one CPA axis from `{stage0: {input, target}, stage1:
/// {input, reference}, axis}` (the data of `fitCpa`, on full grids: stage 0 PTB readings →
/// the theodolite's for `axis`, stage 1 CPA readings → PTB readings) → `CpaLookup`.
#[wasm_bindgen(js_name = fitCpaLookup)]
pub fn fit_cpa_lookup(
    #[wasm_bindgen(unchecked_param_type = "CpaLookupRequest")] request: JsValue,
) -> Result<JsCpaLookup, JsValue> {
    let o = to_json(&request, "")?;
    let lookup = || -> cascal::Result<CpaLookup> {
        let r = Fields::top(
            &o,
            "request",
            "an object {stage0, stage1, axis}",
            &["stage0", "stage1", "axis"],
            "no such fitCpaLookup option; use",
        )?;
        let CpaReadings { ptb0, theodolite0, cpa1, ptb1 } = CpaReadings::from_fields(&r, None)?;
        CpaLookup::fit(&ptb0, &theodolite0, &cpa1, &ptb1, output_axis(&r)?)
    };
    Ok(JsCpaLookup { inner: lookup().map_err(js_error)? })
}

#[wasm_bindgen(js_class = CpaLookup)]
impl JsCpaLookup {
    /// Calibrated angle at CPA readings `xq` (2 columns φ_z, φ_x): `{mean, variance: null}`
    /// (a lookup table has no predictive variance).
    #[wasm_bindgen(unchecked_return_type = "LookupPrediction")]
    pub fn predict(
        &self,
        #[wasm_bindgen(unchecked_param_type = "Points")] xq: JsValue,
    ) -> Result<JsValue, JsValue> {
        let xq = points_from_json(&to_json(&xq, "xq")?, "xq").map_err(js_error)?;
        if xq.dims() != 2 {
            return Err(js_error(Error::shape(
                "xq",
                "2 columns (φ_z, φ_x)",
                format!("{} columns", xq.dims()),
            )));
        }
        Ok(lookup_prediction(&self.inner.predict(&xq)))
    }

    /// The model file (`cascal.cpa-lookup`) as a plain object; `JSON.stringify(lookup)`
    /// writes it.
    #[wasm_bindgen(js_name = toJSON, unchecked_return_type = "CpaLookupFile")]
    pub fn to_json(&self) -> Result<JsValue, JsValue> {
        plain(&self.inner.to_json())
    }

    /// Load a model file (JSON text or the object `toJSON` returned); predictions are
    /// bit-identical to the saved tables'.
    #[wasm_bindgen(js_name = fromJSON)]
    pub fn from_json(
        #[wasm_bindgen(unchecked_param_type = "string | CpaLookupFile")] file: JsValue,
    ) -> Result<JsCpaLookup, JsValue> {
        let v = file_json(&file, "cpaLookup")?;
        Ok(JsCpaLookup { inner: CpaLookup::from_json(&v).map_err(js_error)? })
    }
}

/// A lookup table's prediction: the mean, and `variance: null` (tables carry no uncertainty;
/// zeros or NaN would pass for a band).
fn lookup_prediction(mean: &[f64]) -> JsValue {
    object(&[("mean", f64s(mean)), ("variance", JsValue::NULL)])
}
