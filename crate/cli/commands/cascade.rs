//! `cascal cascade`: fit a cascade from CSV files and a JSON spec; writes the cascade file.
//!
//! The spec is a `fitCascade` request whose stages name CSV columns instead of carrying data:
//! `{"propagation": "full", "stages": [
//!    {"csv": "bench_ref.csv", "input": ["y2"], "target": "y3", "kernel": {...}},
//!    {"csv": "device_bench.csv", "input": ["y1"], "reference": ["y2"]}]}`.
//! CSV paths are relative to the spec file. Everything else is passed through unchanged.

use super::io::{columns, json_arg, read_csv, write_text};
use cascal::cascade::CascadeRequest;
use clap::Args;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

#[derive(Args)]
pub struct CascadeArgs {
    /// Spec: inline JSON or a file.
    pub spec: String,
    /// Unit of every CSV column (rad, mrad, urad, deg, arcsec).
    #[arg(long)]
    pub units: Option<String>,
    /// Where to write the cascade file.
    #[arg(long, short)]
    pub out: PathBuf,
}

fn names(v: Option<&Value>, field: &str) -> Result<Vec<String>, String> {
    match v {
        Some(Value::String(s)) => Ok(vec![s.clone()]),
        Some(Value::Array(a)) if !a.is_empty() => a.iter().enumerate().map(|(i, x)| x.as_str().map(str::to_string).ok_or_else(|| format!("{field}[{i}]: expected a column name"))).collect(),
        _ => Err(format!("{field}: expected a column name or a list of column names")),
    }
}

pub fn cascade(a: CascadeArgs) -> Result<String, String> {
    let mut spec = json_arg(&a.spec)?;
    let base = if a.spec.trim_start().starts_with('{') { PathBuf::from(".") } else { Path::new(&a.spec).parent().map(Path::to_path_buf).unwrap_or_default() };
    let stages = spec.get_mut("stages").and_then(Value::as_array_mut).ok_or("stages: expected a non-empty list of stages")?;
    for (k, s) in stages.iter_mut().enumerate() {
        let at = format!("stages[{k}]");
        let obj = s.as_object_mut().ok_or(format!("{at}: expected an object"))?;
        let csv = obj.remove("csv").and_then(|v| v.as_str().map(str::to_string)).ok_or(format!("{at}.csv: expected the CSV file of this stage"))?;
        let path = base.join(&csv);
        let table = read_csv(&path, a.units.as_deref())?;
        let input = columns(&table, &names(obj.get("input"), &format!("{at}.input"))?, &path)?;
        obj.insert("input".into(), json!({"dims": input.dims(), "data": input.data()}));
        let key = if k == 0 { "target" } else { "reference" };
        let cols = names(obj.get(key), &format!("{at}.{key}"))?;
        let v = columns(&table, &cols, &path)?;
        if k == 0 && v.dims() != 1 {
            return Err(format!("{at}.target: expected one column"));
        }
        obj.insert(key.into(), if k == 0 { json!(v.data()) } else { json!({"dims": v.dims(), "data": v.data()}) });
    }
    let cascade = CascadeRequest::from_json(&spec).and_then(CascadeRequest::fit).map_err(|e| e.to_string())?;
    let text = serde_json::to_string(&cascade.to_json()).map_err(|e| e.to_string())?;
    write_text(&a.out, &text)?;
    for (k, s) in cascade.stages().iter().enumerate() {
        for w in &s.model.report().warnings {
            eprintln!("cascal: warning: stages[{k}]: {w}");
        }
    }
    let last = cascade.last();
    Ok(format!(
        "fit a {}-stage cascade ({}), final stage {} points × {} dims, log marginal likelihood {:.6} -> {}",
        cascade.n_stages(),
        cascade.propagation().name(),
        last.train_x().len(),
        last.train_x().dims(),
        last.log_marginal_likelihood(),
        a.out.display()
    ))
}
