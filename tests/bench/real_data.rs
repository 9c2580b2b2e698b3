//! The calibration on real measurements (tests/fixtures/real): for every sweep of every data
//! set, train on every k-th sample (k = 2, 5, 10), score on the rest, and compare
//! `kernel: "auto"` (band calibrated on its blocked cross-validation) with the linear lookup
//! table through the same training samples. Floors, on the held-out samples inside the
//! calibrated range (between the outermost training samples): the calibration's held-out RMS
//! ≤ the table's, and its 99 % band holds ≥ 97 % of the held-out references. The samples past
//! the last training sample (up to k − 1 per sweep) are extrapolation, where cascal's firmware
//! table clamps and the benchmark's table extends its end segment; they are printed apart.
//!
//!   cargo bench --bench real_data            every set, every sweep, k = 2, 5, 10
//!   cargo bench --bench real_data -- moteus  the sets whose file name contains "moteus"
//!
//! Prints one line per (set, sweep, k) and a summary; exits non-zero when a floor fails.

use cascal::gp::select::{candidates, table_through};
use cascal::gp::{FitRequest, Z99};
use cascal::io::{parse_csv, CsvOptions};
use cascal::lookup::Interpolation;
use serde_json::json;
use std::collections::BTreeMap;

/// One data set: file, sensor and reference columns, the factor to radians (angles) or 1,
/// and the columns that tell sweeps apart.
struct Set {
    file: &'static str,
    sensor: &'static str,
    reference: &'static str,
    to_unit: f64,
    unit: &'static str,
    group: &'static [&'static str],
}

const DEG: f64 = std::f64::consts::PI / 180.0;

const SETS: &[Set] = &[
    Set {
        file: "amci_resolver_el7211.csv",
        sensor: "sensor_deg",
        reference: "reference_deg",
        to_unit: DEG,
        unit: "rad",
        group: &["direction", "run"],
    },
    Set {
        file: "moteus_encoder_cal.csv",
        sensor: "sensor_deg",
        reference: "reference_deg",
        to_unit: DEG,
        unit: "rad",
        group: &["direction", "run"],
    },
    Set {
        file: "servoproject_output_encoder.csv",
        sensor: "sensor_units",
        reference: "reference_units",
        to_unit: std::f64::consts::TAU / 4096.0,
        unit: "rad",
        group: &["sweep"],
    },
    Set {
        file: "xingorno_joint1_protractor.csv",
        sensor: "sensor_deg",
        reference: "reference_deg",
        to_unit: DEG,
        unit: "rad",
        group: &["direction", "run"],
    },
    Set {
        file: "bifrost_slit_resolver.csv",
        sensor: "sensor_mm",
        reference: "reference_mm",
        to_unit: 1.0,
        unit: "mm",
        group: &["direction", "run"],
    },
];

fn rms(v: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), e| (s + e * e, n + 1));
    (s / n.max(1) as f64).sqrt()
}

fn main() {
    let filter = std::env::args().skip(1).find(|a| !a.starts_with('-'));
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/real/");
    let (mut runs, mut rms_fail, mut band_fail) = (0, 0, 0);
    let mut ratios = Vec::new();
    let mut costs = Vec::new();
    println!("set                              sweep      n   k     auto_rms    table_rms  ratio  cov99  scale  chosen");
    for set in SETS.iter().filter(|s| filter.as_deref().is_none_or(|f| s.file.contains(f))) {
        let text = std::fs::read_to_string(format!("{dir}{}", set.file)).expect("fixture");
        let t = parse_csv(&text, set.file, &CsvOptions::default()).expect("parses");
        let col = |c: &str| t.column(c).unwrap_or_else(|| panic!("{}: no column {c}", set.file));
        let (sensor, reference) = (col(set.sensor), col(set.reference));
        let keys: Vec<&[f64]> = set.group.iter().map(|g| col(g)).collect();
        let mut sweeps: BTreeMap<Vec<i64>, Vec<usize>> = BTreeMap::new();
        for i in 0..t.rows {
            sweeps.entry(keys.iter().map(|k| k[i] as i64).collect()).or_default().push(i);
        }
        for (key, rows) in &sweeps {
            let x: Vec<f64> = rows.iter().map(|&i| sensor[i] * set.to_unit).collect();
            let y: Vec<f64> = rows.iter().map(|&i| reference[i] * set.to_unit).collect();
            for k in [2usize, 5, 10] {
                let train: Vec<usize> = (0..x.len()).step_by(k).collect();
                let xt: Vec<f64> = train.iter().map(|&i| x[i]).collect();
                // held-out samples inside the calibrated range (the floors); those past the
                // outermost training sample are extrapolated (the firmware table clamps
                // there) and scored apart
                let (lo, hi) = xt
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
                let (test, beyond): (Vec<usize>, Vec<usize>) =
                    (0..x.len()).filter(|i| i % k != 0).partition(|&i| (lo..=hi).contains(&x[i]));
                let yt: Vec<f64> = train.iter().map(|&i| y[i]).collect();
                let started = std::time::Instant::now();
                let req = json!({"x": {"dims": 1, "data": xt}, "y": yt, "kernel": "auto",
                                 "mean": {"type": "input", "dim": 0}});
                let model = FitRequest::from_json(&req).and_then(FitRequest::fit);
                let seconds = started.elapsed().as_secs_f64();
                let model = match model {
                    Ok(m) => m,
                    Err(e) => {
                        println!("{:<32} {key:?} k={k}: fit failed: {e}", set.file);
                        rms_fail += 1;
                        continue;
                    }
                };
                let xq =
                    cascal::Points::new(test.iter().map(|&i| x[i]).collect(), 1, "xq").unwrap();
                let p = model.predict(&xq, false).unwrap();
                let sn2 = model.noise().homoscedastic_variance();
                let auto = rms(test.iter().zip(&p.mean).map(|(&i, m)| y[i] - m));
                let all: Vec<usize> = (0..xt.len()).collect();
                let table = table_through(&all, &xt, &yt, Interpolation::Linear).unwrap();
                let lut = rms(test.iter().map(|&i| y[i] - table.eval(x[i])));
                let (auto_beyond, lut_beyond) = if beyond.is_empty() {
                    (f64::NAN, f64::NAN)
                } else {
                    let xb = cascal::Points::new(beyond.iter().map(|&i| x[i]).collect(), 1, "xb")
                        .unwrap();
                    let pb = model.predict_mean(&xb).unwrap();
                    (
                        rms(beyond.iter().zip(&pb).map(|(&i, m)| y[i] - m)),
                        rms(beyond.iter().map(|&i| y[i] - table.eval(x[i]))),
                    )
                };
                let inside = test
                    .iter()
                    .zip(p.mean.iter().zip(&p.variance))
                    .filter(|(&i, (m, v))| (y[i] - *m).abs() <= Z99 * (*v + sn2).sqrt())
                    .count() as f64
                    / test.len() as f64;
                let sel = model.report().selection.as_ref().unwrap();
                // one fit of the chosen kernel from its data-informed start, the request's other
                // options as auto's (the table-equivalent one is a conditioning, not a fit)
                let one_fit = if sel.candidates[sel.chosen].name.contains("(table)") {
                    None
                } else {
                    let xp = cascal::Points::new(xt.clone(), 1, "x").unwrap();
                    let r: Vec<f64> = xt.iter().zip(&yt).map(|(a, b)| b - a).collect();
                    let start = candidates(&xp, &r)
                        .into_iter()
                        .find(|c| c.name == sel.candidates[sel.chosen].name)
                        .unwrap();
                    let req = json!({"x": {"dims": 1, "data": xt}, "y": yt, "kernel": start.kernel,
                                     "mean": {"type": "input", "dim": 0}, "crossValidation": false});
                    let t0 = std::time::Instant::now();
                    FitRequest::from_json(&req).and_then(FitRequest::fit).unwrap();
                    Some(t0.elapsed().as_secs_f64())
                };
                if let Some(t) = one_fit {
                    costs.push(seconds / t);
                }
                runs += 1;
                if auto > lut * (1.0 + 1e-6) || inside < 0.97 {
                    // the comparison that chose, for the runs that fail a floor
                    println!(
                        "{sel}band floor {:.3e} (σ {:.3e}); CV {:?}",
                        model.band_floor(),
                        model.band_floor().sqrt(),
                        model.report().cross_validation
                    );
                }
                rms_fail += (auto > lut * (1.0 + 1e-6)) as usize;
                band_fail += (inside < 0.97) as usize;
                ratios.push(auto / lut);
                println!(
                    "{:<32} {:<9} {:>5} {:>3} {:>12.4e} {:>12.4e} {:>8.6} {:>6.3} {:>6.2}  {} (beyond the range: {} samples, {:.3e} vs table {:.3e}; CV: rms {:.3e} vs table-GP {:.3e} vs table {:.3e}, 99 % {:.3}; σn {:.2e}; {seconds:.1} s = {} one fit of the chosen kernel, {})",
                    set.file,
                    format!("{key:?}"),
                    x.len(),
                    k,
                    auto,
                    lut,
                    auto / lut,
                    inside,
                    model.band_scale(),
                    sel.candidates[sel.chosen].name,
                    beyond.len(),
                    auto_beyond,
                    lut_beyond,
                    sel.candidates[sel.chosen].cv_rms,
                    sel.candidates[0].cv_rms,
                    sel.tables[0].cv_rms,
                    sel.candidates[sel.chosen].cv_coverage99,
                    sn2.sqrt(),
                    one_fit.map_or("(table: no fit)".to_string(), |t| format!("{:.1} ×", seconds / t)),
                    set.unit
                );
            }
        }
    }
    ratios.sort_by(f64::total_cmp);
    let med = ratios.get(ratios.len() / 2).copied().unwrap_or(f64::NAN);
    println!(
        "{runs} runs: auto RMS / table RMS median {med:.3}, worst {:.3}; RMS floor failed {rms_fail}, band floor failed {band_fail}",
        ratios.last().copied().unwrap_or(f64::NAN)
    );
    costs.sort_by(f64::total_cmp);
    println!(
        "auto's seconds / one fit of the chosen kernel ({} runs where a fitted kernel was chosen): median {:.1}, worst {:.1}",
        costs.len(),
        costs.get(costs.len() / 2).copied().unwrap_or(f64::NAN),
        costs.last().copied().unwrap_or(f64::NAN)
    );
    if rms_fail + band_fail > 0 {
        std::process::exit(1);
    }
}
