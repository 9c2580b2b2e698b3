//! `cascal sweeps`: calibrate a record of bidirectional sweeps (directions found, samples at
//! rest or turning left out, pooled / per-direction / direction-as-input maps compared by
//! cross-validation) and print what was found, tried and chosen.

use super::io::{json_arg, read_csv, write_text};
use cascal::sweeps::{CalibrateRequest, Columns, DirectionMaps};
use clap::Args;
use serde_json::json;
use std::path::PathBuf;

#[derive(Args)]
pub struct SweepsArgs {
    /// CSV file with the record, one row per sample in time order.
    pub data: PathBuf,
    /// The reference column (the bench's position).
    #[arg(long)]
    pub reference: String,
    /// The sensor column (the readings to calibrate).
    #[arg(long)]
    pub sensor: String,
    /// A velocity column: its sign gives the direction (else the reference's differences).
    #[arg(long)]
    pub velocity: Option<String>,
    /// A time column (strictly increasing).
    #[arg(long)]
    pub time: Option<String>,
    /// How to treat the direction: auto (compare), pooled, perDirection or directionInput.
    #[arg(long, default_value = "auto")]
    pub direction_model: String,
    /// The maps' kernel: "auto" (the default) or a kernel spec (inline JSON or a file).
    #[arg(long, default_value = "auto")]
    pub kernel: String,
    /// Unit of every angle column without one in its header (rad, mrad, urad, deg, arcsec).
    #[arg(long)]
    pub units: Option<String>,
    /// Where to write the report and the chosen maps' model files (JSON).
    #[arg(long, short)]
    pub out: Option<PathBuf>,
}

pub fn sweeps(a: SweepsArgs) -> Result<String, String> {
    let table = read_csv(&a.data, a.units.as_deref())?;
    let column = |name: &str| -> Result<Vec<f64>, String> {
        table.column(name).map(<[f64]>::to_vec).ok_or_else(|| {
            format!(
                "{}: no column \"{name}\" (columns: {})",
                a.data.display(),
                table.columns.join(", ")
            )
        })
    };
    let columns = Columns {
        reference: Some(column(&a.reference)?),
        sensor: Some(column(&a.sensor)?),
        velocity: a.velocity.as_deref().map(column).transpose()?,
        time: a.time.as_deref().map(column).transpose()?,
    };
    let kernel = if a.kernel == "auto" { json!("auto") } else { json_arg(&a.kernel)? };
    let request = json!({"fit": {"kernel": kernel}, "directionModel": a.direction_model});
    let cal = CalibrateRequest::from_json_with(&request, columns)
        .and_then(|r| r.calibrate())
        .map_err(|e| format!("{}: {e}", a.data.display()))?;
    let r = &cal.report;
    let s = &r.analysis.segmentation;
    let mut out = format!(
        "{}: {} sweeps ({} increasing, {} decreasing), {} samples in motion used, {} at rest or turning left out ({} standstills)\n",
        a.data.display(),
        s.sweeps.len(),
        s.sweeps.iter().filter(|w| w.direction.label() > 0).count(),
        s.sweeps.iter().filter(|w| w.direction.label() < 0).count(),
        r.used,
        r.left_out,
        s.standstills.len()
    );
    out += &format!(
        "  {:<16} {:>12} {:>8} {:>8}  kernel\n",
        "direction model", "CV RMS", "cov 99", "seconds"
    );
    for sc in &r.scores {
        let mark = if sc.model == r.chosen { "*" } else { " " };
        match &sc.error {
            Some(e) => out += &format!("{mark} {:<16} failed: {e}\n", sc.model.name()),
            None => {
                out += &format!(
                    "{mark} {:<16} {:>12.4e} {:>7.1}% {:>8.2}  {}\n",
                    sc.model.name(),
                    sc.cv_rms,
                    100.0 * sc.cv_coverage99,
                    sc.seconds,
                    sc.kernel
                )
            }
        }
    }
    if let Some(b) = r.analysis.iso230.as_ref().and_then(|i| i.bidirectional.as_ref()) {
        out += &format!(
            "ISO 230-2 (e = sensor − reference): reversal B = {:.4e}, mean reversal B̄ = {:.4e}, systematic deviation E = {:.4e}\n",
            b.axis_reversal, b.mean_reversal, b.systematic_deviation
        );
    }
    for w in &r.analysis.warnings {
        out += &format!("warning: {w}\n");
    }
    out += &r.reason;
    if let Some(path) = &a.out {
        let maps = match &cal.maps {
            DirectionMaps::Pooled(m) => json!({"pooled": m.to_json()}),
            DirectionMaps::PerDirection { increasing, decreasing } => {
                json!({"increasing": increasing.to_json(), "decreasing": decreasing.to_json()})
            }
            DirectionMaps::DirectionInput(m) => json!({"directionInput": m.to_json()}),
        };
        let mut report = serde_json::to_value(r).map_err(|e| e.to_string())?;
        report["analysis"]["labels"] = json!(s.labels);
        let text = serde_json::to_string_pretty(&json!({"report": report, "maps": maps}))
            .map_err(|e| e.to_string())?;
        write_text(path, &text)?;
        out += &format!("\nwrote {}", path.display());
    }
    Ok(out)
}
