//! Benchmark (not a test) of the calibration report (`crate::report`) for the 2-DOF CPA case
//! of thesis §4.5.4 at N1 = 6400: both axes' cascades fitted as the page fits them (preset,
//! propagation none, product form, 5-fold cross-validation), then the report of both built
//! and rendered, min–max over repeated runs, with its size. The floors (3 s in the page,
//! 1 MB) are for the browser; this is the native baseline of the same work.
//!
//!     cargo bench --bench report -- --runs 5

use cascal::cascade::Propagation;
use cascal::cpa::{calibrate_axis, simulate_cpa, CpaFitOptions, CpaOptions};
use cascal::export::{export_correction, ExportOptions, Source};
use cascal::report::{render_html, subject_report, Report, ReportOptions};
use cascal::spectra::uncertainty::{uncertainty_psd, Covariance, Method, UncertaintyOptions};
use cascal::Points;
use serde_json::json;
use std::f64::consts::PI;
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let runs = args
        .iter()
        .position(|a| a == "--runs")
        .and_then(|i| args.get(i + 1))
        .and_then(|r| r.parse().ok())
        .unwrap_or(5usize);
    let s = simulate_cpa(CpaOptions { seed: 0, teeth: 4, n2: 25, n1: 6400 }).expect("simulation");
    let t = Instant::now();
    let cascades: Vec<_> = (0..2)
        .map(|axis| {
            let opts = CpaFitOptions {
                axis,
                propagation: Propagation::None,
                cv_folds: 5,
                ..CpaFitOptions::default()
            };
            calibrate_axis(
                &s.stage0.ptb,
                &s.stage0.theodolite[axis],
                &s.stage1.cpa,
                &s.stage1.ptb,
                &opts,
            )
            .expect("fit")
            .cascade
        })
        .collect();
    println!("CPA N1 = 6400, both axes fitted in {:.2} s", t.elapsed().as_secs_f64());
    let options = ReportOptions::from_json(&json!({"date": "bench"}), "").expect("options");
    let mut times = Vec::new();
    let mut size = 0;
    for _ in 0..runs {
        let t = Instant::now();
        let subjects = cascades
            .iter()
            .zip(["axis z", "axis x"])
            .map(|(c, name)| {
                subject_report(name, "", Source::Cascade(c), &options).expect("section")
            })
            .collect();
        let html = render_html(&Report::new(&options, vec![], subjects).expect("report"));
        times.push(t.elapsed().as_secs_f64());
        size = html.len();
    }
    // where the time goes, for one axis: the correction export, the PSD path, the rest
    let c = &cascades[0];
    let t = Instant::now();
    let _ = export_correction(Source::Cascade(c), &ExportOptions::default()).expect("export");
    let export = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let path: Vec<f64> = (0..256).flat_map(|i| [2.0 * PI * i as f64 / 256.0, PI]).collect();
    let cov = Covariance::from_cascade(c, &Points::new(path, 2, "path").expect("path"), true)
        .expect("covariance");
    let _ = uncertainty_psd(&cov, &UncertaintyOptions::new(2.0 * PI / 256.0, Method::Exact))
        .expect("psd");
    let psd = t.elapsed().as_secs_f64();
    println!("one axis: correction export {export:.3} s, uncertainty PSD {psd:.3} s");
    let lo = times.iter().cloned().fold(f64::INFINITY, f64::min);
    let hi = times.iter().cloned().fold(0.0, f64::max);
    println!("report of both axes: {lo:.3}–{hi:.3} s over {runs} runs, {size} bytes");
}
