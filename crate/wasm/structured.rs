//! `StructuredGp`: the former name of a `GpModel` on the Fourier engine, kept as a deprecated
//! alias. `StructuredGp.fit(request)` is `GpModel.fit({...request, engine: "fourier"})`.

use super::convert::{file_json, js_error, to_json};
use super::gp::JsGpModel;
use crate::gp::{Engine, GpModel};
use crate::spec::FitRequest;
use wasm_bindgen::prelude::*;

/// Deprecated: use `GpModel.fit({..., engine: "fourier"})`.
#[wasm_bindgen(js_name = StructuredGp)]
pub struct JsStructuredGp {}

#[wasm_bindgen(js_class = StructuredGp)]
impl JsStructuredGp {
    /// Deprecated: `GpModel.fit({...request, engine: "fourier"})`.
    pub fn fit(
        #[wasm_bindgen(unchecked_param_type = "FitRequest")] request: JsValue,
    ) -> Result<JsGpModel, JsValue> {
        let mut req = FitRequest::from_json(&to_json(&request, "")?).map_err(js_error)?;
        req.options.engine = Engine::Fourier;
        Ok(JsGpModel::new(req.fit().map_err(js_error)?))
    }

    /// Deprecated: `GpModel.fromJSON(file)`.
    #[wasm_bindgen(js_name = fromJSON)]
    pub fn from_json(model: JsValue) -> Result<JsGpModel, JsValue> {
        let v = file_json(&model, "model")?;
        Ok(JsGpModel::new(GpModel::from_json(&v).map_err(js_error)?))
    }
}
