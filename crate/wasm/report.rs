//! The calibration report for JavaScript (cascal::report): `calibrationReport(request)` →
//! `{html, report}`, from fitted `GpModel` / `Cascade` instances or their saved files and the
//! measurement CSV texts.

use super::cascade::JsCascade;
use super::convert::{js_error, object, plain, to_json};
use super::gp::JsGpModel;
use cascal::error::Error;
use cascal::export::Source;
use cascal::io::{AngleUnit, CsvOptions};
use cascal::model_file::ModelFile;
use cascal::report::{
    file_report, render_html, sha256_hex, subject_report, FileReport, Report, ReportOptions,
    SubjectReport,
};
use js_sys::Reflect;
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
export interface ReportStage { index: number; rows: number; inputDims: number; engine: EngineName; engineReason: string; kernel: KernelSpec; mean: MeanSpec; hyperparameters: { path: string; value: number; bounds: [number, number]; fixed: boolean; atBound?: "lower" | "upper" }[]; noiseVariance: number; logMarginalLikelihood: number; jitter: number; optimizer?: [number, number]; seconds?: number; propagatedRank: number; warnings: string[]; residualRms: number; residualMax: number; readingDim?: number; etaRms: number; band99Max: number; band: string; crossValidation?: [number, number] }
export interface ReportSubjectSummary { name: string; sha256: string; format: "cascal.gp" | "cascal.cascade"; propagation?: Propagation; stages: ReportStage[]; psd: { path: string; dx: number; totalPower: number } | null; psdError?: string; correction: { kind: "trig" | "table"; size: string; interpolation: string; bound: number; measured: number; relative: number; checkPoints: number; band99Max: number } | null; correctionError?: string }
export interface ReportFileSummary { name: string; bytes: number; rows: number; columns: { name: string; unit: string; min: number; max: number }[]; sha256: string; warnings: string[] }
export interface ReportSummary { title: string; date: string; version: string; files: ReportFileSummary[]; subjects: ReportSubjectSummary[]; validation: ReportValidation[]; budget: { rows: { name: string; at: string; rms: number; share: number }[]; totalRms: number; performanceRms: number; knowledgeRms: number; requirement: BudgetRequirementResult | null; warnings: string[] } | null }
/** calibrationReport's result: the self-contained HTML file and its numbers (figures left out). */
export interface CalibrationReport { html: string; report: ReportSummary }
"#;

/// The sections of one instance, as the JSON of a `SubjectReport` (one call per instance, so
/// each borrow of a wasm-bindgen object stays inside its own method).
fn section(name: &str, source: Source<'_>, options: &JsValue) -> Result<JsValue, JsValue> {
    let opts = report_options(options)?;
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

const OPTION_KEYS: [&str; 5] = ["title", "date", "correction", "budget", "validation"];

/// The request's option fields as [`ReportOptions`] (the date defaults to today, UTC).
fn report_options(request: &JsValue) -> Result<ReportOptions, JsValue> {
    let mut o = serde_json::Map::new();
    for k in OPTION_KEYS {
        let v = Reflect::get(request, &JsValue::from_str(k)).unwrap_or(JsValue::UNDEFINED);
        let j = to_json(&v, k)?;
        if !j.is_null() {
            o.insert(k.into(), j);
        }
    }
    ReportOptions::from_json(&Value::Object(o), &cascal::platform::today()).map_err(js_error)
}

fn get(v: &JsValue, key: &str) -> JsValue {
    if v.is_object() {
        Reflect::get(v, &JsValue::from_str(key)).unwrap_or(JsValue::UNDEFINED)
    } else {
        JsValue::UNDEFINED
    }
}

fn list(v: &JsValue, field: &str, what: &str) -> Result<Vec<JsValue>, JsValue> {
    if v.is_undefined() || v.is_null() {
        return Ok(Vec::new());
    }
    if !js_sys::Array::is_array(v) {
        return Err(js_error(Error::field(field, what)));
    }
    Ok(js_sys::Array::from(v).iter().collect())
}

fn subject(i: usize, s: &JsValue, request: &JsValue) -> Result<SubjectReport, JsValue> {
    let at = format!("subjects[{i}]");
    let name = get(s, "name").as_string().ok_or_else(|| {
        js_error(Error::field(format!("{at}.name"), "the section's name (a string)"))
    })?;
    let source = get(s, "source");
    let method = get(&source, "__reportSection").dyn_into::<js_sys::Function>().ok();
    if let Some(f) = method {
        let text =
            f.call2(&source, &JsValue::from_str(&name), request)?.as_string().unwrap_or_default();
        return serde_json::from_str(&text).map_err(|e| {
            js_error(Error::Numerical { what: format!("{at}: report section: {e}") })
        });
    }
    // a saved file: hashed as given (text) or as cascal serialises the object
    let (file, bytes) = match source.as_string() {
        Some(text) => (
            serde_json::from_str::<Value>(&text).map_err(|e| {
                js_error(Error::field(format!("{at}.source"), format!("JSON text ({e})")))
            })?,
            text.into_bytes(),
        ),
        None if source.is_object() => {
            let v = to_json(&source, &format!("{at}.source"))?;
            let t = serde_json::to_string(&v).unwrap_or_default();
            (v, t.into_bytes())
        }
        None => {
            return Err(js_error(Error::field(
                format!("{at}.source"),
                "a GpModel or Cascade instance, or its saved file (JSON text or object)",
            )))
        }
    };
    let opts = report_options(request)?;
    let within = |e: Error| js_error(e.within(&format!("{at}.source")));
    let sha = sha256_hex(&bytes);
    let loaded = ModelFile::gp_or_cascade(&file).map_err(within)?;
    let source = loaded.source().ok_or_else(|| {
        js_error(Error::field(format!("{at}.source"), "a GpModel or Cascade model file"))
    })?;
    subject_report(&name, &sha, source, &opts).map_err(js_error)
}

fn input_file(i: usize, f: &JsValue) -> Result<FileReport, JsValue> {
    let at = format!("files[{i}]");
    let name = get(f, "name").as_string().ok_or_else(|| {
        js_error(Error::field(format!("{at}.name"), "the file's name (a string)"))
    })?;
    let text = get(f, "text").as_string().ok_or_else(|| {
        js_error(Error::field(format!("{at}.text"), "the file's text as read (a string)"))
    })?;
    let mut csv = CsvOptions::default();
    let units = to_json(&get(f, "units"), &format!("{at}.units"))?;
    match &units {
        Value::Null => {}
        Value::Object(m) => {
            for (col, u) in m {
                let field = format!("{at}.units.{}", cascal::error::key(col));
                let unit = u.as_str().ok_or_else(|| {
                    js_error(Error::field(&field, "a unit name (rad, mrad, urad, deg, arcsec)"))
                })?;
                csv.units.push((col.clone(), AngleUnit::parse(unit, &field).map_err(js_error)?));
            }
        }
        _ => return Err(js_error(Error::field(format!("{at}.units"), "an object {column: unit}"))),
    }
    file_report(&name, &text, &csv).map_err(js_error)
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
    if !request.is_object() {
        return Err(js_error(Error::field(
            "request",
            "an object {subjects, files?, title?, date?, correction?, budget?, validation?}",
        )));
    }
    if let Ok(keys) = Reflect::own_keys(&request) {
        for k in keys.iter().filter_map(|k| k.as_string()) {
            if k != "subjects" && k != "files" && !OPTION_KEYS.contains(&k.as_str()) {
                return Err(js_error(Error::field(
                    cascal::error::key(&k),
                    "no such field; calibrationReport takes subjects, files, title, date, correction, budget, validation",
                )));
            }
        }
    }
    let options = report_options(&request)?;
    let subjects = list(&get(&request, "subjects"), "subjects", "a list of {name, source}")?;
    if subjects.is_empty() {
        return Err(js_error(Error::field(
            "subjects",
            "at least one {name, source}: a fitted GpModel or Cascade or its file",
        )));
    }
    let subjects = subjects
        .iter()
        .enumerate()
        .map(|(i, s)| subject(i, s, &request))
        .collect::<Result<Vec<_>, _>>()?;
    let files = list(&get(&request, "files"), "files", "a list of {name, text, units?}")?
        .iter()
        .enumerate()
        .map(|(i, f)| input_file(i, f))
        .collect::<Result<Vec<_>, _>>()?;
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
