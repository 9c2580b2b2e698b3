//! File helpers for the CLI: errors carry the file name.

use cascal::io::{parse_csv, AngleUnit, CsvOptions, Table};
use serde_json::Value;
use std::path::Path;

pub fn read_text(path: &Path) -> Result<String, String> {
    std::fs::read_to_string(path).map_err(|e| format!("{}: cannot read: {e}", path.display()))
}

pub fn read_json(path: &Path) -> Result<Value, String> {
    let text = read_text(path)?;
    serde_json::from_str(&text).map_err(|e| format!("{}: not valid JSON: {e}", path.display()))
}

/// A JSON argument given inline (`{...}`) or as a file path.
pub fn json_arg(arg: &str) -> Result<Value, String> {
    if arg.trim_start().starts_with('{') || arg.trim_start().starts_with('[') {
        serde_json::from_str(arg).map_err(|e| format!("inline JSON: {e}"))
    } else {
        read_json(Path::new(arg))
    }
}

pub fn read_csv(path: &Path, unit: Option<&str>) -> Result<Table, String> {
    let text = read_text(path)?;
    let mut options = CsvOptions::default();
    if let Some(u) = unit {
        options.default_unit = Some(AngleUnit::parse(u, "--units").map_err(|e| e.to_string())?);
    }
    let table =
        parse_csv(&text, &path.display().to_string(), &options).map_err(|e| e.to_string())?;
    for w in &table.warnings {
        eprintln!("warning: {w}");
    }
    Ok(table)
}

/// Columns by name, as row-major points.
pub fn columns(table: &Table, names: &[String], file: &Path) -> Result<cascal::Points, String> {
    let mut cols = Vec::new();
    for n in names {
        cols.push(table.column(n).ok_or_else(|| {
            format!("{}: no column \"{n}\" (columns: {})", file.display(), table.columns.join(", "))
        })?);
    }
    let mut data = Vec::with_capacity(table.rows * names.len());
    for i in 0..table.rows {
        for c in &cols {
            data.push(c[i]);
        }
    }
    cascal::Points::new(data, names.len(), "x").map_err(|e| e.to_string())
}

pub fn write_text(path: &Path, text: &str) -> Result<(), String> {
    std::fs::write(path, text).map_err(|e| format!("{}: cannot write: {e}", path.display()))
}
