//! `GpModel` for JavaScript.

use super::convert::{cov_option, f64s, file_json, js_error, object, or_undefined, plain, to_json};
use crate::error::Error;
use crate::gp::GpModel;
use crate::spec::{points_from_json, FitRequest};
use js_sys::Float64Array;
use wasm_bindgen::prelude::*;

/// A fitted Gaussian-process model (from `fitGp`, `Cascade.stage(k)` or `GpModel.fromJSON`).
#[wasm_bindgen(js_name = GpModel)]
pub struct JsGpModel {
    inner: GpModel,
}

impl JsGpModel {
    /// The core model, for bindings in other files (spectra).
    pub(crate) fn inner(&self) -> &GpModel {
        &self.inner
    }
    pub(crate) fn new(inner: GpModel) -> Self {
        JsGpModel { inner }
    }
}

/// Fit a Gaussian process to `{x, y, kernel, mean?, noise?, optimize?, jitter?, engine?,
/// fourier?}` → `GpModel`. `optimize` (`{restarts?, maxIter?, seed?}`, or `false` to keep the
/// given hyperparameters) maximises the log marginal likelihood; `engine` is "auto" (default:
/// exact for the kernel, cheapest for N), "dense", "fourier" (the structured low-rank
/// engine, for periodic and constant kernels; it replaces the former `StructuredGp`) or
/// "statespace" (Kalman filtering, for 1-D Matérn-family kernels). Throws
/// an `Error` whose `kind`/`field` name the bad field (`invalidField`, `shapeMismatch`,
/// `tooLarge`, `notPositiveDefinite`, `numerical`).
#[wasm_bindgen(js_name = fitGp)]
pub fn fit_gp(
    #[wasm_bindgen(unchecked_param_type = "FitRequest")] request: JsValue,
) -> Result<JsGpModel, JsValue> {
    let req = FitRequest::from_json(&to_json(&request, "")?).map_err(js_error)?;
    Ok(JsGpModel { inner: req.fit().map_err(js_error)? })
}

#[wasm_bindgen(js_class = GpModel)]
impl JsGpModel {
    /// The same as `fitGp(request)`, kept so that code written against the interface's
    /// `GpModel.fit` keeps working; new code calls `fitGp`.
    ///
    /// @deprecated Use `fitGp(request)`: every fit in cascal is a free function.
    pub fn fit(
        #[wasm_bindgen(unchecked_param_type = "FitRequest")] request: JsValue,
    ) -> Result<JsGpModel, JsValue> {
        fit_gp(request)
    }

    /// The engine that fitted the model: "dense", "fourier" or "statespace".
    #[wasm_bindgen(getter, unchecked_return_type = "\"dense\" | \"fourier\" | \"statespace\"")]
    pub fn engine(&self) -> String {
        self.inner.engine().to_string()
    }

    /// k-fold cross-validation at the fitted hyperparameters (no refit per fold):
    /// `{folds, seed, rms, foldRms}`; `seed` (default 0) shuffles the rows into folds.
    #[wasm_bindgen(js_name = crossValidate, unchecked_return_type = "CrossValidation")]
    pub fn cross_validate(
        &self,
        #[wasm_bindgen(unchecked_param_type = "number")] folds: JsValue,
        #[wasm_bindgen(unchecked_optional_param_type = "number")] seed: Option<JsValue>,
    ) -> Result<JsValue, JsValue> {
        let seed = or_undefined(seed);
        let folds =
            super::convert::whole(Some(&to_json(&folds, "folds")?), "folds", None, 1_000_000)?
                as usize;
        let seed =
            super::convert::whole(Some(&to_json(&seed, "seed")?), "seed", Some(0), u64::MAX)?;
        plain(&self.inner.cross_validate(folds, seed).map_err(js_error)?)
    }

    /// Predictive mean and latent variance at `xq`: `{mean, variance}` (Float64Arrays, one
    /// value per row); `{cov: true}` adds `cov`, the row-major M × M covariance.
    #[wasm_bindgen(unchecked_return_type = "Prediction")]
    pub fn predict(
        &self,
        #[wasm_bindgen(unchecked_param_type = "Points")] xq: JsValue,
        #[wasm_bindgen(unchecked_optional_param_type = "PredictOptions")] options: Option<JsValue>,
    ) -> Result<JsValue, JsValue> {
        let options = or_undefined(options);
        let xq = points_from_json(&to_json(&xq, "xq")?, "xq").map_err(js_error)?;
        let p = self.inner.predict(&xq, cov_option(&options)?).map_err(js_error)?;
        let mut pairs = vec![("mean", f64s(&p.mean)), ("variance", f64s(&p.variance))];
        if let Some(c) = &p.cov {
            pairs.push(("cov", f64s(c)));
        }
        Ok(object(&pairs))
    }

    /// `n` posterior samples of the latent function at `xq` (row-major n × M Float64Array)
    /// from a generator seeded with `seed`.
    pub fn sample(
        &self,
        #[wasm_bindgen(unchecked_param_type = "Points")] xq: JsValue,
        n: f64,
        seed: f64,
    ) -> Result<Float64Array, JsValue> {
        let xq = points_from_json(&to_json(&xq, "xq")?, "xq").map_err(js_error)?;
        let n = whole(n, "n")?;
        let seed = whole(seed, "seed")?;
        let s = self.inner.sample(&xq, n as usize, seed).map_err(js_error)?;
        Ok(Float64Array::from(s.values.as_slice()))
    }

    /// The log marginal likelihood log p(y | X, θ) at the fitted hyperparameters.
    #[wasm_bindgen(js_name = logMarginalLikelihood)]
    pub fn log_marginal_likelihood(&self) -> f64 {
        self.inner.log_marginal_likelihood()
    }

    /// The kernel spec with fitted values.
    #[wasm_bindgen(unchecked_return_type = "KernelSpec")]
    pub fn kernel(&self) -> Result<JsValue, JsValue> {
        plain(&self.inner.kernel().to_spec())
    }

    /// The noise spec with fitted values.
    #[wasm_bindgen(unchecked_return_type = "NoiseSpec")]
    pub fn noise(&self) -> Result<JsValue, JsValue> {
        plain(&self.inner.noise().to_spec())
    }

    /// The mean function spec.
    #[wasm_bindgen(unchecked_return_type = "MeanSpec")]
    pub fn mean(&self) -> Result<JsValue, JsValue> {
        plain(&self.inner.mean().to_spec())
    }

    /// Engine (name, requested, reason, features, cost estimate), jitter used, final log
    /// marginal likelihood, optimiser starts and warnings.
    #[wasm_bindgen(unchecked_return_type = "FitReport")]
    pub fn report(&self) -> Result<JsValue, JsValue> {
        plain(self.inner.report())
    }

    /// Absolute jitter added to the training covariance's diagonal.
    pub fn jitter(&self) -> f64 {
        self.inner.jitter()
    }

    /// The model file (`cascal.gp`) as a plain object (so `JSON.stringify(model)` writes it).
    #[wasm_bindgen(js_name = toJSON, unchecked_return_type = "GpModelFile")]
    pub fn to_json(&self) -> Result<JsValue, JsValue> {
        plain(&self.inner.to_json())
    }

    /// Load a model file (JSON text or the object `toJSON` returned; `cascal.gp`, and the
    /// older `cascal.structured-gp` files). Errors name the field (`field: "model"` for a
    /// file that is not an object or not JSON).
    #[wasm_bindgen(js_name = fromJSON)]
    pub fn from_json(
        #[wasm_bindgen(unchecked_param_type = "string | GpModelFile")] model: JsValue,
    ) -> Result<JsGpModel, JsValue> {
        let v = file_json(&model, "model")?;
        Ok(JsGpModel { inner: GpModel::from_json(&v).map_err(js_error)? })
    }
}

fn whole(x: f64, field: &str) -> Result<u64, JsValue> {
    if x.is_finite() && x >= 0.0 && x.fract() == 0.0 && x <= 9_007_199_254_740_991.0 {
        Ok(x as u64)
    } else {
        Err(js_error(Error::field(field, "a non-negative whole number")))
    }
}
