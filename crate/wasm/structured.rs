//! `StructuredGp` for JavaScript: the Fourier-feature engine for periodic-product kernels
//! (any inputs, any product or sum of products of periodic kernels with fixed periods).

use super::convert::{f64s, file_json, js_error, object, plain, to_json, whole};
use crate::spec::points_from_json;
use crate::structured::StructuredGp;
use wasm_bindgen::prelude::*;

/// A GP fitted exactly in the fixed Fourier feature space of its kernel.
#[wasm_bindgen(js_name = StructuredGp)]
pub struct JsStructuredGp {
    inner: StructuredGp,
}

#[wasm_bindgen(js_class = StructuredGp)]
impl JsStructuredGp {
    /// Fit `{x, y, kernel, mean?, noise?, optimize?, jitter?, tolerance?, maxFeatures?}`; the
    /// kernel must be a product (or sum of products) of periodic kernels with fixed periods
    /// and the noise σ² I, else the Error says why (GpModel.fit takes any kernel).
    pub fn fit(#[wasm_bindgen(unchecked_param_type = "FitRequest & {tolerance?: number; maxFeatures?: number}")] request: JsValue) -> Result<JsStructuredGp, JsValue> {
        Ok(JsStructuredGp { inner: StructuredGp::fit_request(&to_json(&request, "")?).map_err(js_error)? })
    }

    /// Predictive mean and latent variance at `xq`.
    #[wasm_bindgen(unchecked_return_type = "{mean: Float64Array; variance: Float64Array}")]
    pub fn predict(&self, #[wasm_bindgen(unchecked_param_type = "Points")] xq: JsValue) -> Result<JsValue, JsValue> {
        let xq = points_from_json(&to_json(&xq, "xq")?, "xq").map_err(js_error)?;
        let (mean, var) = self.inner.predict(&xq).map_err(js_error)?;
        Ok(object(&[("mean", f64s(&mean)), ("variance", f64s(&var))]))
    }

    #[wasm_bindgen(js_name = logMarginalLikelihood)]
    pub fn log_marginal_likelihood(&self) -> f64 {
        self.inner.log_marginal_likelihood()
    }

    /// k-fold cross-validation at the fitted hyperparameters: `{folds, seed, rms, foldRms}`.
    #[wasm_bindgen(js_name = crossValidate)]
    pub fn cross_validate(&self, #[wasm_bindgen(unchecked_param_type = "number")] folds: JsValue, #[wasm_bindgen(unchecked_param_type = "number")] seed: JsValue) -> Result<JsValue, JsValue> {
        let folds = whole(Some(&to_json(&folds, "folds")?), "folds", None, 1_000_000)? as usize;
        let seed = whole(Some(&to_json(&seed, "seed")?), "seed", Some(0), u64::MAX)?;
        plain(&self.inner.cross_validate(folds, seed).map_err(js_error)?)
    }

    /// The model file as a plain object (`JSON.stringify(model)` writes it).
    #[wasm_bindgen(js_name = toJSON)]
    pub fn to_json(&self) -> Result<JsValue, JsValue> {
        plain(&self.inner.to_json())
    }

    /// Load a model file (JSON text or the object `toJSON` returned).
    #[wasm_bindgen(js_name = fromJSON)]
    pub fn from_json(model: JsValue) -> Result<JsStructuredGp, JsValue> {
        let v = file_json(&model, "model")?;
        Ok(JsStructuredGp { inner: StructuredGp::from_json(&v).map_err(js_error)? })
    }
}
