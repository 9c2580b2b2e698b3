//! `cascal ops`: the OPS optical kinematics (thesis §4.3–4.4, Appendix D) from the command
//! line — default geometry, forward trace, determinant map, alignment data, inverse fit.

use super::io::{json_arg, read_csv, write_text};
use cascal::ops::dataset::{simulate_alignment_data, AlignmentData, AlignmentSpec, COLUMNS};
use cascal::ops::gain::{determinant_map, optical_gain, GainMethod, DEFAULT_MAX_COND};
use cascal::ops::geometry::OpsGeometry;
use cascal::ops::inverse::{accuracy, InverseFitSpec};
use cascal::ops::trace;
use clap::{Args, Subcommand};
use serde_json::json;
use std::f64::consts::PI;
use std::path::{Path, PathBuf};

#[derive(Args)]
pub struct OpsArgs {
    #[command(subcommand)]
    pub command: OpsCommand,
}

#[derive(Args)]
pub struct GeometryArg {
    /// Geometry JSON (inline or a file); omitted fields keep the defaults of `cascal ops geometry`.
    #[arg(long)]
    pub geometry: Option<String>,
}

#[derive(Subcommand)]
pub enum OpsCommand {
    /// Print the default geometry JSON.
    Geometry,
    /// Trace one orientation: spot, path, reason on a miss, and the optical gain at φ.
    Forward {
        #[command(flatten)]
        geometry: GeometryArg,
        /// CPA orientation φz,φx (rad).
        #[arg(long, value_delimiter = ',', allow_hyphen_values = true, required = true)]
        phi: Vec<f64>,
        /// PTB orientation θz,θx (rad); default θ = φ (aligned).
        #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
        theta: Option<Vec<f64>>,
        #[arg(long, short)]
        out: Option<PathBuf>,
    },
    /// det G_opt over an n×n grid of (φz, φx) in [0, 2π)²; writes CSV phi_z, phi_x, det.
    GainMap {
        #[command(flatten)]
        geometry: GeometryArg,
        #[arg(long, default_value_t = 64)]
        n: usize,
        #[arg(long, short)]
        out: PathBuf,
    },
    /// Simulated alignment data (Figure 4.10); writes CSV phi_z, phi_x, x_ops, y_ops, dtheta_z, dtheta_x.
    Dataset {
        #[command(flatten)]
        geometry: GeometryArg,
        /// Alignment spec JSON, e.g. '{"random": 400, "perturbation": 5e-3, "seed": 1}'.
        #[arg(long)]
        spec: String,
        #[arg(long, short)]
        out: PathBuf,
    },
    /// Fit the inverse F̂(φ) to alignment data (CSV); reports held-out accuracy when given.
    Fit {
        /// Training CSV with columns phi_z, phi_x, x_ops, y_ops, dtheta_z, dtheta_x.
        data: PathBuf,
        /// Fit options JSON, e.g. '{"method": "ols", "order": [3, 3]}' or '{"method": "gp"}'.
        #[arg(long)]
        options: String,
        /// Held-out CSV (same columns) for the accuracy report.
        #[arg(long)]
        heldout: Option<PathBuf>,
        /// |cos φx| threshold splitting well-conditioned and near-singular rows.
        #[arg(long, default_value_t = 0.3)]
        threshold: f64,
        /// Where to write the fitted model description and report (JSON).
        #[arg(long, short)]
        out: PathBuf,
    },
}

fn geometry(a: &GeometryArg) -> Result<OpsGeometry, String> {
    let v = match &a.geometry {
        Some(s) => json_arg(s)?,
        None => serde_json::Value::Null,
    };
    OpsGeometry::from_json(&v).map_err(|e| e.to_string())
}

fn data_csv(path: &Path) -> Result<AlignmentData, String> {
    let t = read_csv(path, None)?;
    let mut cols: [Vec<f64>; 6] = Default::default();
    for (i, c) in COLUMNS.iter().enumerate() {
        cols[i] = t
            .column(c)
            .ok_or_else(|| {
                format!("{}: no column \"{c}\" (columns: {})", path.display(), t.columns.join(", "))
            })?
            .to_vec();
    }
    AlignmentData::from_columns(cols).map_err(|e| format!("{}: {e}", path.display()))
}

fn write_data_csv(path: &Path, d: &AlignmentData) -> Result<(), String> {
    let mut s = COLUMNS.join(",") + "\n";
    let cols = d.columns();
    for i in 0..d.len() {
        let row: Vec<String> = cols.iter().map(|c| format!("{}", c[i])).collect();
        s += &row.join(",");
        s.push('\n');
    }
    write_text(path, &s)
}

pub fn ops(a: OpsArgs) -> Result<String, String> {
    match a.command {
        OpsCommand::Geometry => {
            Ok(serde_json::to_string_pretty(&OpsGeometry::default().to_json()).unwrap_or_default())
        }
        OpsCommand::Forward { geometry: ga, phi, theta, out } => {
            let g = geometry(&ga)?;
            let pair = |v: &[f64], flag: &str| -> Result<[f64; 2], String> {
                match v {
                    [z, x] if z.is_finite() && x.is_finite() => Ok([*z, *x]),
                    _ => Err(format!(
                        "{flag}: expected two finite angles z,x in radians, got {} values",
                        v.len()
                    )),
                }
            };
            let phi = pair(&phi, "--phi")?;
            let theta = match theta {
                Some(t) => pair(&t, "--theta")?,
                None => phi,
            };
            let report = match trace(&g, phi, theta) {
                Ok(t) => json!({"x": t.x, "y": t.y, "valid": true, "path": t.path}),
                Err(e) => {
                    json!({"x": null, "y": null, "valid": false, "reason": e.failure.to_string(), "path": e.path})
                }
            };
            let gain = optical_gain(&g, phi, GainMethod::Analytic, DEFAULT_MAX_COND)
                .map_err(|e| e.to_string())?;
            let text = serde_json::to_string_pretty(&json!({"forward": report, "gain": gain}))
                .unwrap_or_default();
            let summary = match report["valid"].as_bool() {
                Some(true) => format!(
                    "spot ({:.6e}, {:.6e}) m; det G = {:.6e}, cond {:.3e}",
                    report["x"].as_f64().unwrap_or(0.0),
                    report["y"].as_f64().unwrap_or(0.0),
                    gain.det,
                    gain.cond
                ),
                _ => format!("no spot: {}", report["reason"].as_str().unwrap_or("")),
            };
            match out {
                Some(p) => {
                    write_text(&p, &text)?;
                    Ok(format!("{summary}; wrote {}", p.display()))
                }
                None => Ok(format!("{text}\n{summary}")),
            }
        }
        OpsCommand::GainMap { geometry: ga, n, out } => {
            let g = geometry(&ga)?;
            if !(1..=4096).contains(&n) {
                return Err("--n: expected a grid size between 1 and 4096".into());
            }
            let grid: Vec<f64> = (0..n).map(|k| 2.0 * PI * k as f64 / n as f64).collect();
            let m = determinant_map(&g, &grid, &grid).map_err(|e| e.to_string())?;
            let mut s = String::from("phi_z,phi_x,det\n");
            for i in 0..n {
                for j in 0..n {
                    s += &format!("{},{},{}\n", grid[i], grid[j], m.det[i * n + j]);
                }
            }
            write_text(&out, &s)?;
            let zeros = m.det.iter().filter(|d| d.abs() <= 1e-15).count();
            Ok(format!(
                "det G_opt on {n}x{n}: {zeros} zeros (|det| <= 1e-15), {} failed traces; wrote {}",
                m.failures.len(),
                out.display()
            ))
        }
        OpsCommand::Dataset { geometry: ga, spec, out } => {
            let g = geometry(&ga)?;
            let spec = AlignmentSpec::from_json(&json_arg(&spec)?).map_err(|e| e.to_string())?;
            let d = simulate_alignment_data(&g, &spec).map_err(|e| e.to_string())?;
            write_data_csv(&out, &d)?;
            Ok(format!(
                "{} alignment rows ({} perturbations skipped); wrote {}",
                d.len(),
                d.skipped.len(),
                out.display()
            ))
        }
        OpsCommand::Fit { data, options, heldout, threshold, out } => {
            let d = data_csv(&data)?;
            let spec =
                InverseFitSpec::from_json(&json_arg(&options)?).map_err(|e| e.to_string())?;
            let (model, ms) = spec.fit(&d).map_err(|e| e.to_string())?;
            let acc = match &heldout {
                Some(p) => Some(
                    accuracy(&model, &data_csv(p)?, threshold)
                        .map_err(|e| format!("{}: {e}", p.display()))?,
                ),
                None => None,
            };
            let text = serde_json::to_string_pretty(&json!({"model": model.describe(), "fitTimeMs": ms, "trainingRows": d.len(), "accuracy": acc})).unwrap_or_default();
            write_text(&out, &text)?;
            let acc_s = acc
                .map(|a| {
                    format!(
                        "; held-out relative RMS {:.4} where |cos phi_x| >= {threshold} ({} rows)",
                        a.relative_rms_well_conditioned, a.rows_well_conditioned
                    )
                })
                .unwrap_or_default();
            Ok(format!(
                "fitted F̂ on {} rows in {ms:.0} ms{acc_s}; wrote {}",
                d.len(),
                out.display()
            ))
        }
    }
}
