//! The calibration report: one self-contained HTML file that says what was measured, how it
//! was modelled and how well, for a reviewer to sign.
//!
//! Sections, in order:
//! - **Input files**: name, size, rows, columns with their units and ranges, SHA-256 of the
//!   bytes as read, and the reader's unit warnings.
//! - Per **model or cascade** ("subject"): its file's SHA-256, the propagation mode (thesis
//!   §2.4: Algorithm 1 or Alternative 1), and per stage the engine, kernel, fitted
//!   hyperparameters (a value within 0.1 % of a bound is flagged), σ², log marginal
//!   likelihood (eq. 2.37), jitter and the fit's warnings; the residuals y − f̂(X) at the
//!   training inputs; the estimated sensor inaccuracy η̂(x) = f̂(x) − x_d (the reading of the
//!   input dimension the mean m(x) = x_d takes, thesis §2.4.4) with its 99 % band over the
//!   domain, beside the measured errors y − x_d; and the k-fold cross-validation RMS when the
//!   fit ran one. The final stage's band is the cascade's honest band (latent + σ² +
//!   upstream, eq. 2.35); earlier stages show their own latent band.
//! - The **uncertainty PSD** of the calibrated reading (Algorithm 2) along an evenly spaced
//!   path through the domain (the first input dimension; a second one held at the middle of
//!   its range), with its total power P_t.
//! - The **deployable correction** ([`crate::export`]) and its worst-case deviation from the
//!   model's mean.
//! - Held-out **validation** results the caller measured (RMS, 99 % band coverage).
//! - The **error budget** (Procedure 2) with its verdict when a requirement was given.
//! - cascal's version and the date: the only line that changes between two runs on the same
//!   inputs (every number is printed from the same arithmetic, figures at 0.1 px).
//!
//! The native CLI (`cascal report`) and the JS binding (`calibrationReport`) both assemble a
//! [`Report`] from these parts and render it with [`render_html`].

mod html;
mod request;
mod stage;
mod svg;

pub use html::render_html;
pub use request::{file_subject_report, InputFile, ReportRequest, ReportSubjectRequest};
pub use stage::{HyperparameterReport, StageReport};

use crate::error::{Error, Result};
use crate::export::{domain_of, export_correction_with, BandGrid, ExportOptions, Source};
use crate::io::{parse_csv, CsvOptions, ANGLE_COLUMN_NAMES};
use crate::points::Points;
use crate::spectra::budget::{error_budget, BudgetSpec};
use crate::spectra::uncertainty::{uncertainty_psd, Covariance, Method, UncertaintyOptions};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use sha2::{Digest, Sha256};
use stage::{stage_report, HONEST, LATENT};
use svg::{Layer, LinePlot, BLUE, GREEN, GREY, ORANGE};

/// z of the two-sided 99 % band.
pub const Z99: f64 = 2.5758293035489004;
/// Points of the uncertainty-PSD path.
const PSD_POINTS: usize = 256;

/// SHA-256 of `bytes`, lower-case hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes).iter().map(|b| format!("{b:02x}")).collect()
}

/// What the caller adds to the computed sections.
#[derive(Clone, Debug, Default)]
pub struct ReportOptions {
    /// The report's title (default "Calibration report").
    pub title: Option<String>,
    /// The date line, as the caller wants it shown (e.g. 2026-12-18).
    pub date: String,
    /// How the correction is exported.
    pub correction: ExportOptions,
    /// The error budget to show, with its requirement.
    pub budget: Option<(BudgetSpec, Value)>,
    /// Held-out validation results measured by the caller.
    pub validation: Vec<Validation>,
}

/// A held-out check the caller measured (e.g. against the truth of a simulation).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Validation {
    /// Which subject it checks, when one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub subject: Option<String>,
    /// What was checked.
    pub label: String,
    /// Number of held-out points.
    pub points: usize,
    /// RMS of (calibrated reading − truth).
    pub rms: f64,
    /// Fraction of held-out points inside the 99 % band.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coverage99: Option<f64>,
}

/// One column of an input file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ColumnReport {
    /// Header name.
    pub name: String,
    /// The unit it was read in.
    pub unit: String,
    /// Smallest value, after conversion to radians for angle columns.
    pub min: f64,
    /// Largest value.
    pub max: f64,
}

/// An input file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FileReport {
    /// File name.
    pub name: String,
    /// Size in bytes.
    pub bytes: usize,
    /// Data rows.
    pub rows: usize,
    /// Columns in file order.
    pub columns: Vec<ColumnReport>,
    /// SHA-256 of the bytes as read.
    pub sha256: String,
    /// The reader's warnings (probable unit mistakes).
    pub warnings: Vec<String>,
}

/// Read an input file (a CSV table) for the report: errors name the file, line and column.
pub fn file_report(name: &str, text: &str, options: &CsvOptions) -> Result<FileReport> {
    let table = parse_csv(text, name, options)?;
    let columns = table
        .columns
        .iter()
        .zip(&table.data)
        .zip(&table.units)
        .map(|((c, values), u)| {
            // the unit the file or the options give (the values are converted from it)
            let unit = match u {
                Some(u) => u.written.clone(),
                None if ANGLE_COLUMN_NAMES.contains(&c.as_str()) => "rad".into(),
                None => "as recorded".into(),
            };
            let (min, max) = values
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(*v), b.max(*v)));
            ColumnReport { name: c.clone(), unit, min, max }
        })
        .collect();
    Ok(FileReport {
        name: name.to_string(),
        bytes: text.len(),
        rows: table.rows,
        columns,
        sha256: sha256_hex(text.as_bytes()),
        warnings: table.warnings,
    })
}

/// The uncertainty PSD of a subject's calibrated reading.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct PsdReport {
    /// How the path runs through the domain.
    pub path: String,
    /// Path spacing Δx.
    pub dx: f64,
    /// P_t = Σ S Δf.
    pub total_power: f64,
    /// The figure.
    pub figure: String,
}

/// The deployable correction's summary.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct CorrectionReport {
    /// `trig` or `table`.
    pub kind: String,
    /// Terms, or table nodes per dimension.
    pub size: String,
    /// Interpolation rule.
    pub interpolation: String,
    /// Worst-case deviation from the model's mean over the domain.
    pub bound: f64,
    /// Largest deviation measured on the check grid.
    pub measured: f64,
    /// `measured` over the range of f̂ − m.
    pub relative: f64,
    /// Check-grid points.
    pub check_points: usize,
    /// Largest 99 % half-width over the band grid.
    pub band99_max: f64,
}

/// One model or cascade.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct SubjectReport {
    /// The name it is shown under (its file name).
    pub name: String,
    /// SHA-256 of its file.
    pub sha256: String,
    /// `cascal.gp` or `cascal.cascade`.
    pub format: String,
    /// Propagation mode (cascades).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub propagation: Option<String>,
    /// Stages, stage 0 first.
    pub stages: Vec<StageReport>,
    /// The calibrated reading's uncertainty PSD.
    pub psd: Option<PsdReport>,
    /// Why there is no PSD.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub psd_error: Option<String>,
    /// The exported correction.
    pub correction: Option<CorrectionReport>,
    /// Why no correction could be exported.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub correction_error: Option<String>,
}

/// One budget contribution.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BudgetRow {
    /// Source name.
    pub name: String,
    /// Where it enters the loop.
    pub at: String,
    /// RMS of its part of e_t.
    pub rms: f64,
    /// Its share of var(e_t).
    pub share: f64,
}

/// The error budget (Procedure 2) and its verdict.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct BudgetReport {
    /// Per source, in the spec's order.
    pub rows: Vec<BudgetRow>,
    /// RMS of e_t, e_p and e_k.
    pub total_rms: f64,
    /// See `total_rms`.
    pub performance_rms: f64,
    /// See `total_rms`.
    pub knowledge_rms: f64,
    /// The requirement's verdict, when one was given.
    pub requirement: Option<Value>,
    /// The budget's warnings.
    pub warnings: Vec<String>,
    /// The figure.
    pub figure: String,
}

/// The whole report; [`render_html`] turns it into the file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Report {
    /// Title.
    pub title: String,
    /// The date line.
    pub date: String,
    /// cascal's version.
    pub version: String,
    /// Input files.
    pub files: Vec<FileReport>,
    /// Models and cascades.
    pub subjects: Vec<SubjectReport>,
    /// Held-out checks.
    pub validation: Vec<Validation>,
    /// The error budget.
    pub budget: Option<BudgetReport>,
}

impl Report {
    /// Put the parts together.
    pub fn new(
        options: &ReportOptions,
        files: Vec<FileReport>,
        subjects: Vec<SubjectReport>,
    ) -> Result<Report> {
        let budget = options.budget.as_ref().map(|(spec, _)| budget_report(spec)).transpose()?;
        Ok(Report {
            title: options.title.clone().unwrap_or_else(|| "Calibration report".into()),
            date: options.date.clone(),
            version: env!("CARGO_PKG_VERSION").to_string(),
            files,
            subjects,
            validation: options.validation.clone(),
            budget,
        })
    }
}

fn psd_report(source: Source<'_>) -> Result<PsdReport> {
    let model = match source {
        Source::Model(m) => m,
        Source::Cascade(c) => c.last(),
    };
    let domain = domain_of(model, None)?;
    let dims = domain.len();
    if dims > 2 {
        return Err(Error::field("psd", "a path through at most 2 input dimensions"));
    }
    let d0 = domain[0];
    let intervals = if d0.periodic { PSD_POINTS } else { PSD_POINTS - 1 };
    let dx = (d0.hi - d0.lo) / intervals as f64;
    let mut data = Vec::with_capacity(PSD_POINTS * dims);
    for i in 0..PSD_POINTS {
        data.push(d0.lo + i as f64 * dx);
        if dims == 2 {
            data.push(0.5 * (domain[1].lo + domain[1].hi));
        }
    }
    let path = Points::new(data, dims, "psd path")?;
    let cov = match source {
        Source::Model(m) => Covariance::from_model(m, &path, true)?,
        Source::Cascade(c) => Covariance::from_cascade(c, &path, true)?,
    };
    let u = uncertainty_psd(&cov, &UncertaintyOptions::new(dx, Method::Exact))?;
    let path_text = if dims == 1 {
        format!("x over [{}, {}], {PSD_POINTS} points", num(d0.lo), num(d0.hi))
    } else {
        format!(
            "x0 over [{}, {}] at x1 = {}, {PSD_POINTS} points",
            num(d0.lo),
            num(d0.hi),
            num(0.5 * (domain[1].lo + domain[1].hi))
        )
    };
    // DC has no place on a log axis, and the Nyquist bin of a one-sided PSD is not doubled
    // (it would show as a drop): both are left out of the plot, not of P_t
    let inner = 1..u.freq.len().saturating_sub(1);
    let f: Vec<f64> = u.freq[inner.clone()].to_vec();
    let s: Vec<f64> = u.psd[inner].to_vec();
    let figure = LinePlot {
        title: "uncertainty PSD of the calibrated reading",
        x_label: "spatial frequency (cycles per input unit)",
        y_label: "S(f) (unit² per cycle/unit)",
        log_x: true,
        log_y: true,
        layers: vec![Layer::Line { x: &f, y: &s, color: BLUE, dashed: false, label: "" }],
    }
    .render();
    Ok(PsdReport { path: path_text, dx, total_power: u.total_power, figure })
}

fn correction_report(
    source: Source<'_>,
    options: &ExportOptions,
    band: &BandGrid,
) -> Result<CorrectionReport> {
    let c = export_correction_with(source, options, band)?;
    let size = match &c.table {
        Some(t) => format!(
            "{} nodes",
            t.nodes.iter().map(|n| n.to_string()).collect::<Vec<_>>().join(" × ")
        ),
        None => format!("{} terms", c.size()),
    };
    Ok(CorrectionReport {
        kind: c.kind.clone(),
        size,
        interpolation: c.interpolation.clone(),
        bound: c.max_deviation.bound,
        measured: c.max_deviation.measured,
        relative: c.max_deviation.relative,
        check_points: c.max_deviation.check_points,
        band99_max: c.band99_max,
    })
}

/// The sections of one model or cascade; `sha256` is its file's.
pub fn subject_report(
    name: &str,
    sha256: &str,
    source: Source<'_>,
    options: &ReportOptions,
) -> Result<SubjectReport> {
    // the final stage's band grid is the correction's: computed once for both
    let final_band = BandGrid::of(source, &options.correction)?;
    let (format, propagation, stages) = match source {
        Source::Model(m) => {
            let cv = m.report().cross_validation.as_ref().map(|cv| (cv.folds, cv.rms));
            ("cascal.gp", None, vec![stage_report(0, m, &final_band, LATENT, None, 0, cv)?])
        }
        Source::Cascade(c) => {
            let n = c.n_stages();
            let stages = c
                .stages()
                .iter()
                .enumerate()
                .map(|(k, s)| {
                    let own;
                    let (band, label) = if k + 1 == n {
                        (&final_band, HONEST)
                    } else {
                        own = BandGrid::of(Source::Model(&s.model), &ExportOptions::default())?;
                        (&own, LATENT)
                    };
                    stage_report(
                        k,
                        &s.model,
                        band,
                        label,
                        Some(s.seconds),
                        s.propagated_rank,
                        s.cross_validation.as_ref().map(|cv| (cv.folds, cv.rms)),
                    )
                })
                .collect::<Result<Vec<_>>>()?;
            ("cascal.cascade", Some(c.propagation().name().to_string()), stages)
        }
    };
    let psd = psd_report(source);
    let correction = correction_report(source, &options.correction, &final_band);
    Ok(SubjectReport {
        name: name.to_string(),
        sha256: sha256.to_string(),
        format: format.into(),
        propagation,
        stages,
        psd: psd.as_ref().ok().cloned(),
        psd_error: psd.err().map(|e| e.to_string()),
        correction: correction.as_ref().ok().cloned(),
        correction_error: correction.err().map(|e| e.to_string()),
    })
}

fn budget_report(spec: &BudgetSpec) -> Result<BudgetReport> {
    let b = error_budget(spec)?;
    let rows = b
        .contributions
        .iter()
        .map(|c| BudgetRow {
            name: c.name.clone(),
            at: c.at.name().to_string(),
            rms: c.total.rms,
            share: c.share,
        })
        .collect();
    let cumulative_rms: Vec<f64> = b.cumulative.iter().map(|v| v.max(0.0).sqrt()).collect();
    let mut layers =
        vec![Layer::Line { x: &b.freq, y: &b.total.psd, color: BLUE, dashed: false, label: "e_t" }];
    let colors = [ORANGE, GREEN, GREY];
    for (k, c) in b.contributions.iter().enumerate().take(3) {
        layers.push(Layer::Line {
            x: &b.freq,
            y: &c.total.psd,
            color: colors[k],
            dashed: true,
            label: &c.name,
        });
    }
    let psd = LinePlot {
        title: "Error budget: PSD of the total error and its largest sources",
        x_label: "frequency (Hz)",
        y_label: "PSD (unit²/Hz)",
        log_x: true,
        log_y: true,
        layers,
    }
    .render();
    let cumulative = LinePlot {
        title: "Cumulative RMS of e_t",
        x_label: "frequency (Hz)",
        y_label: "RMS up to f",
        log_x: true,
        log_y: false,
        layers: vec![Layer::Line {
            x: &b.freq,
            y: &cumulative_rms,
            color: BLUE,
            dashed: false,
            label: "",
        }],
    }
    .render();
    Ok(BudgetReport {
        rows,
        total_rms: b.total.rms,
        performance_rms: b.performance.rms,
        knowledge_rms: b.knowledge.rms,
        requirement: b.requirement.as_ref().map(|r| serde_json::to_value(r).unwrap_or(Value::Null)),
        warnings: b.warnings.clone(),
        figure: psd + &cumulative,
    })
}

/// A number as the report prints it: 4 significant digits.
pub(crate) fn num(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    if !v.is_finite() {
        return v.to_string();
    }
    let a = v.abs();
    if (1e-3..1e5).contains(&a) {
        let decimals = (3 - a.log10().floor() as i32).max(0) as usize;
        format!("{v:.decimals$}")
    } else {
        format!("{v:.3e}").replace("e-", "e−")
    }
}
