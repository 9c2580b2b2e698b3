//! The calibration report for JavaScript (cascal::report): `calibrationReport(request)` →
//! `{html, report}`, from fitted `GpModel` / `Cascade` instances or their saved files and the
//! measurement CSV texts.

use super::cascade::JsCascade;
use super::convert::{field, js_error, object, plain, to_json_skipping};
use super::gp::JsGpModel;
use cascal::error::Error;
use cascal::export::Source;
use cascal::report::{
    file_subject_report, render_html, sha256_hex, subject_report, Report, ReportOptions,
    ReportRequest, ReportSubjectRequest, SubjectReport,
};
use serde_json::Value;
use wasm_bindgen::prelude::*;
use wasm_bindgen::JsCast;

#[wasm_bindgen(typescript_custom_section)]
const TS_REPORT: &'static str = r#"
/** A model or cascade to report on: a fitted instance, or its saved file (JSON text or the toJSON object). name: the title of its section (e.g. its file name). */
export interface ReportSubject { name: string; source: GpModel | Cascade | string | GpModelFile | CascadeFile }
/** A measurement file: its name, its text as read (hashed byte for byte) and the units its angle columns were recorded in. */
export interface ReportFile { name: string; text: string; units?: Record<string, "rad" | "mrad" | "urad" | "deg" | "arcsec"> }
/** A held-out check measured by the caller. */
export interface ReportValidation { label: string; points: number; rms: number; coverage99?: number; subject?: string }
export interface CalibrationReportRequest { subjects: ReportSubject[]; files?: ReportFile[]; title?: string; date?: string; correction?: ExportCorrectionOptions; budget?: BudgetSpec; validation?: ReportValidation[] }
export interface ReportStage { index: number; rows: number; inputDims: number; engine: EngineName; engineReason: string; kernel: KernelSpec; mean: MeanSpec; hyperparameters: { path: string; value: number; bounds: [number, number]; fixed: boolean; atBound?: "lower" | "upper" }[]; noiseVariance: number; logMarginalLikelihood: number; jitter: number; optimizer?: [number, number]; seconds?: number; propagatedRank: number; warnings: string[]; residualRms: number; residualMax: number; readingDim?: number; etaRms: number; band99Max: number; band: string; crossValidation?: [number, number]; selection?: Selection; calibratedBand?: [number, number] }
export interface ReportSubjectSummary { name: string; sha256: string; format: "cascal.gp" | "cascal.cascade"; propagation?: Propagation; stages: ReportStage[]; psd: { path: string; dx: number; totalPower: number } | null; psdError?: string; correction: { kind: "trig" | "table"; size: string; interpolation: string; bound: number; measured: number; relative: number; checkPoints: number; band99Max: number } | null; correctionError?: string }
export interface ReportFileSummary { name: string; bytes: number; rows: number; columns: { name: string; unit: string; min: number; max: number }[]; sha256: string; warnings: string[] }
export interface ReportSummary { title: string; date: string; version: string; files: ReportFileSummary[]; subjects: ReportSubjectSummary[]; validation: ReportValidation[]; budget: { rows: { name: string; at: string; rms: number; share: number }[]; totalRms: number; performanceRms: number; knowledgeRms: number; requirement: BudgetRequirementResult | null; warnings: string[] } | null }
/** calibrationReport's result: the self-contained HTML file and its numbers (figures left out). */
export interface CalibrationReport { html: string; report: ReportSummary }
"#;

/// The sections of one instance, as the JSON of a `SubjectReport` (one call per instance, so
/// each borrow of a wasm-bindgen object stays inside its own method); `options` is the JSON
/// text of the request's option fields.
fn section(name: &str, source: Source<'_>, options: &JsValue) -> Result<JsValue, JsValue> {
    let options: Value = serde_json::from_str(&options.as_string().unwrap_or_default())
        .map_err(|e| js_error(Error::Numerical { what: format!("report options: {e}") }))?;
    let opts = ReportOptions::from_json(&options, &cascal::platform::today()).map_err(js_error)?;
    let file = match source {
        Source::Model(m) => m.to_json(),
        Source::Cascade(c) => c.to_json(),
    };
    let sha = sha256_hex(serde_json::to_string(&file).unwrap_or_default().as_bytes());
    let s = subject_report(name, &sha, source, &opts).map_err(js_error)?;
    serde_json::to_string(&s)
        .map(|t| JsValue::from_str(&t))
        .map_err(|e| js_error(Error::Numerical { what: format!("report section: {e}") }))
}

#[wasm_bindgen(js_class = GpModel)]
impl JsGpModel {
    /// `calibrationReport`'s section of this model (called through the free function).
    #[wasm_bindgen(js_name = __reportSection, skip_typescript)]
    pub fn report_section(&self, name: JsValue, options: JsValue) -> Result<JsValue, JsValue> {
        section(&name.as_string().unwrap_or_default(), Source::Model(self.inner()), &options)
    }
}

#[wasm_bindgen(js_class = Cascade)]
impl JsCascade {
    /// `calibrationReport`'s section of this cascade (called through the free function).
    #[wasm_bindgen(js_name = __reportSection, skip_typescript)]
    pub fn report_section(&self, name: JsValue, options: JsValue) -> Result<JsValue, JsValue> {
        section(&name.as_string().unwrap_or_default(), Source::Cascade(self.inner()), &options)
    }
}

/// The `__reportSection` method of subject `i`'s source when it is a fitted instance.
fn instance_section(request: &JsValue, i: u32) -> Option<(JsValue, js_sys::Function)> {
    let subject = js_sys::Array::from(&field(request, "subjects")).get(i);
    let source = field(&subject, "source");
    let f = field(&source, "__reportSection").dyn_into::<js_sys::Function>().ok()?;
    Some((source, f))
}

/// The section of subject `i`: from its instance (`instance`), or from its saved file.
fn subject(
    i: usize,
    s: &ReportSubjectRequest,
    instance: Option<(JsValue, js_sys::Function)>,
    options: &ReportOptions,
    options_text: &str,
) -> Result<SubjectReport, JsValue> {
    let at = format!("subjects[{i}]");
    if let Some((source, f)) = instance {
        let name = JsValue::from_str(&s.name);
        let text = f.call2(&source, &name, &JsValue::from_str(options_text))?;
        return serde_json::from_str(&text.as_string().unwrap_or_default()).map_err(|e| {
            js_error(Error::Numerical { what: format!("{at}: report section: {e}") })
        });
    }
    let Some((file, bytes)) = &s.file else {
        return Err(js_error(Error::field(
            format!("{at}.source"),
            "a GpModel or Cascade instance, or its saved file (JSON text or object)",
        )));
    };
    file_subject_report(&s.name, file, bytes, options)
        .map_err(|e| js_error(e.within(&format!("{at}.source"))))
}

/// The calibration report (see the crate's `report` module): one self-contained HTML file
/// (inline CSS and SVG figures, no scripts) with the input files and their SHA-256, per
/// model or cascade its stages, fitted hyperparameters (at-bound flagged), residuals, η̂ with
/// its 99 % band, cross-validation, uncertainty PSD and deployable correction, the caller's
/// validation results, the error budget with its verdict, cascal's version and the date →
/// `{html, report}` (`report`: the numbers, figures left out).
#[wasm_bindgen(js_name = calibrationReport, unchecked_return_type = "CalibrationReport")]
pub fn calibration_report_js(
    #[wasm_bindgen(unchecked_param_type = "CalibrationReportRequest")] request: JsValue,
) -> Result<JsValue, JsValue> {
    // fitted instances stay JS objects: their sections are computed by their own methods
    let n = if js_sys::Array::is_array(&field(&request, "subjects")) {
        js_sys::Array::from(&field(&request, "subjects")).length()
    } else {
        0
    };
    let instances: Vec<_> = (0..n).map(|i| instance_section(&request, i)).collect();
    let skip: Vec<String> = (0..n as usize)
        .filter(|&i| instances[i].is_some())
        .map(|i| format!("subjects[{i}].source"))
        .collect();
    let v = to_json_skipping(&request, &skip)?;
    let req = ReportRequest::from_json(&v, &cascal::platform::today()).map_err(js_error)?;
    // the option fields alone, for the instances' sections (the files' texts stay here)
    let options_json: serde_json::Map<String, Value> = v
        .as_object()
        .into_iter()
        .flatten()
        .filter(|(k, _)| !matches!(k.as_str(), "subjects" | "files"))
        .map(|(k, x)| (k.clone(), x.clone()))
        .collect();
    let options_text = Value::Object(options_json).to_string();
    let mut instances = instances.into_iter();
    let subjects = req
        .subjects
        .iter()
        .enumerate()
        .map(|(i, s)| subject(i, s, instances.next().flatten(), &req.options, &options_text))
        .collect::<Result<Vec<_>, _>>()?;
    let files =
        req.files.iter().map(|f| f.report()).collect::<Result<Vec<_>, _>>().map_err(js_error)?;
    let options = req.options;
    let report = Report::new(&options, files, subjects).map_err(js_error)?;
    let html = render_html(&report);
    let mut summary = serde_json::to_value(&report)
        .map_err(|e| js_error(Error::Numerical { what: format!("report: {e}") }))?;
    strip_figures(&mut summary);
    Ok(object(&[("html", JsValue::from_str(&html)), ("report", plain(&summary)?)]))
}

/// The summary without the SVG markup (the HTML has it).
fn strip_figures(v: &mut Value) {
    match v {
        Value::Object(m) => {
            m.remove("figures");
            m.remove("figure");
            m.values_mut().for_each(strip_figures);
        }
        Value::Array(a) => a.iter_mut().for_each(strip_figures),
        _ => {}
    }
}
