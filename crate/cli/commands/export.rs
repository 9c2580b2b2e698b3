//! `cascal export`: a deployable correction (crate::export) of a model or cascade file, as
//! `cascal.correction` JSON, CSV or a C99 header.

use super::io::{read_json, write_text};
use cascal::export::{export_correction, to_c_header, to_csv, to_json, ExportOptions};
use cascal::model_file::ModelFile;
use clap::Args;
use serde_json::{json, Value};
use std::path::PathBuf;

#[derive(Args)]
pub struct ExportArgs {
    /// A model file (`cascal fit`, `cascal.gp`) or a cascade file (`cascal cascade`).
    pub model: PathBuf,
    /// Output format: json, csv or c (a C99 header).
    #[arg(long, default_value = "json")]
    pub format: String,
    /// Where to write the correction.
    #[arg(long, short)]
    pub out: PathBuf,
    /// trig (trigonometric polynomial) or table; default trig when the kernel allows it.
    #[arg(long)]
    pub kind: Option<String>,
    /// Table nodes per dimension.
    #[arg(long)]
    pub points: Option<u64>,
    /// Worst-case deviation from the model's mean the table must meet (output units).
    #[arg(long)]
    pub max_deviation: Option<f64>,
    /// Table interpolation: linear, cubic (1-D) or bilinear (2-D).
    #[arg(long)]
    pub interpolation: Option<String>,
    /// Prefix of every C symbol (default cascal).
    #[arg(long)]
    pub prefix: Option<String>,
}

pub fn export(a: ExportArgs) -> Result<String, String> {
    let file = read_json(&a.model)?;
    let at = |e: cascal::Error| format!("{}: {e}", a.model.display());
    let mut o = serde_json::Map::new();
    if let Some(k) = &a.kind {
        o.insert("kind".into(), json!(k));
    }
    if let Some(p) = a.points {
        o.insert("points".into(), json!(p));
    }
    if let Some(d) = a.max_deviation {
        // a non-finite value has no JSON number; it is rejected as such
        o.insert(
            "maxDeviation".into(),
            serde_json::Number::from_f64(d).map_or(json!(d.to_string()), Value::Number),
        );
    }
    if let Some(i) = &a.interpolation {
        o.insert("interpolation".into(), json!(i));
    }
    let options = ExportOptions::from_json(&Value::Object(o)).map_err(|e| e.to_string())?;
    let loaded = ModelFile::gp_or_cascade(&file).map_err(at)?;
    let source = loaded.source().ok_or("expected a cascal.gp or cascal.cascade model file")?;
    let c = export_correction(source, &options).map_err(|e| e.to_string())?;
    let text = match a.format.as_str() {
        "json" => to_json(&c),
        "csv" => to_csv(&c),
        "c" => to_c_header(&c, a.prefix.as_deref()),
        other => return Err(format!("--format: expected json, csv or c (got \"{other}\")")),
    }
    .map_err(|e| e.to_string())?;
    write_text(&a.out, &text)?;
    let size = match &c.table {
        Some(t) => format!(
            "{} points ({}, {})",
            t.nodes.iter().map(|n| n.to_string()).collect::<Vec<_>>().join(" × "),
            c.interpolation,
            if t.periodic.iter().all(|p| *p) { "periodic" } else { "clamped" }
        ),
        None => format!("{} terms", c.size()),
    };
    Ok(format!(
        "{} correction, {size}: worst-case deviation from the model {:.3e} (measured {:.3e} on {} check points), 99 % band max {:.3e} -> {}",
        c.kind,
        c.max_deviation.bound,
        c.max_deviation.measured,
        c.max_deviation.check_points,
        c.band99_max,
        a.out.display()
    ))
}
