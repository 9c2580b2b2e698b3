//! The calibration report (crate::report): every number it prints recomputed from the engine,
//! the same bytes for the same inputs apart from the date line, every section present, no
//! scripts or requests, SHA-256 against the FIPS 180-2 test vectors.
use crate::common;
#[cfg(target_arch = "wasm32")]
use wasm_bindgen_test::wasm_bindgen_test as test;

use cascal::cascade::Propagation;
use cascal::cpa::{calibrate_axis, simulate_cpa, CpaFitOptions, CpaOptions};
use cascal::export::{export_correction, ExportOptions, Source};
use cascal::gp::{FitOptions, GpModel, Mean, Noise};
use cascal::io::CsvOptions;
use cascal::kernels::parse_kernel;
use cascal::report::{
    file_report, render_html, sha256_hex, subject_report, Report, ReportOptions, Z99,
};
use cascal::Points;
use common::assert_close;
use serde_json::json;
use std::f64::consts::PI;

fn options(date: &str) -> ReportOptions {
    ReportOptions::from_json(&json!({"title": "Bench", "date": date}), "unused").unwrap()
}

/// A periodic 1-D calibration: y = x + 1e-3 sin(2x) + small noise, 30 points.
fn bench_model() -> GpModel {
    let x: Vec<f64> = (0..30).map(|i| 2.0 * PI * i as f64 / 30.0 + 0.01).collect();
    let y: Vec<f64> = x
        .iter()
        .enumerate()
        .map(|(i, v)| v + 1e-3 * (2.0 * v).sin() + 1e-6 * ((i * 7 % 5) as f64 - 2.0))
        .collect();
    let kernel = parse_kernel(&json!({"type": "periodic", "period": 2.0 * PI, "fixed": ["period"],
        "variance": 1e-6, "lengthscale": 1.0, "bounds": {"variance": [1e-12, 1e-2], "lengthscale": [0.3, 10.0]}}))
    .unwrap();
    GpModel::fit(
        Points::from_column(x, "x").unwrap(),
        y,
        kernel,
        Mean::Input(0),
        Noise::default(),
        &FitOptions::default(),
    )
    .unwrap()
}

fn csv_text() -> String {
    let mut s = String::from("y2,y3\n");
    for i in 0..30 {
        let x = 2.0 * PI * i as f64 / 30.0;
        s.push_str(&format!("{x},{}\n", x + 1e-3 * (2.0 * x).sin()));
    }
    s
}

fn report_of(model: &GpModel, opts: &ReportOptions) -> (Report, String) {
    let files = vec![file_report("bench.csv", &csv_text(), &CsvOptions::default()).unwrap()];
    let s =
        subject_report("model.json", "0".repeat(64).as_str(), Source::Model(model), opts).unwrap();
    let r = Report::new(opts, files, vec![s]).unwrap();
    let html = render_html(&r);
    (r, html)
}

#[test]
fn sha256_matches_the_fips_test_vectors() {
    assert_eq!(
        sha256_hex(b"abc"),
        "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
    );
    assert_eq!(sha256_hex(b""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
    assert_eq!(
        sha256_hex(b"abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
        "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1"
    );
}

#[test]
fn the_same_inputs_give_the_same_bytes_apart_from_the_date_line() {
    let m = bench_model();
    let (_, a) = report_of(&m, &options("2026-12-18"));
    let (_, b) = report_of(&m, &options("2026-12-18"));
    assert_eq!(a, b, "two runs on the same inputs");
    let (_, c) = report_of(&m, &options("2031-01-02"));
    let differing: Vec<(&str, &str)> = a.lines().zip(c.lines()).filter(|(x, y)| x != y).collect();
    assert_eq!(a.lines().count(), c.lines().count());
    assert_eq!(differing.len(), 1, "only the date line differs: {differing:?}");
    assert!(
        differing[0].0.contains("Date: 2026-12-18") && differing[0].1.contains("Date: 2031-01-02")
    );
}

#[test]
fn every_number_is_the_engine_s() {
    let m = bench_model();
    let (r, html) = report_of(&m, &options("d"));
    let st = &r.subjects[0].stages[0];
    // residuals at the training inputs
    let f = m.predict_mean(m.train_x()).unwrap();
    let res: Vec<f64> = m.train_y().iter().zip(&f).map(|(y, p)| y - p).collect();
    let rms = (res.iter().map(|r| r * r).sum::<f64>() / res.len() as f64).sqrt();
    assert_close(st.residual_rms, rms, 1e-14, 0.0, "residual RMS");
    // η̂ = f̂ − x and its band on the 2048-point periodic band grid
    let grid: Vec<f64> = (0..2048).map(|i| 2.0 * PI * i as f64 / 2048.0).collect();
    let p = m.predict(&Points::from_column(grid.clone(), "g").unwrap(), false).unwrap();
    let eta_rms =
        (grid.iter().zip(&p.mean).map(|(x, f)| (f - x).powi(2)).sum::<f64>() / 2048.0).sqrt();
    assert_close(st.eta_rms, eta_rms, 1e-12, 0.0, "η̂ RMS");
    let band = p.variance.iter().fold(0.0_f64, |a, v| a.max(Z99 * v.sqrt()));
    assert_close(st.band99_max, band, 1e-12, 0.0, "band max");
    // η̂ of a 1e-3 sine: RMS 1e-3/√2 within the fit's error
    assert_close(st.eta_rms, 1e-3 / 2f64.sqrt(), 0.0, 2e-5, "η̂ against the truth");
    // the correction is the export's
    let c = export_correction(Source::Model(&m), &ExportOptions::default()).unwrap();
    let rc = r.subjects[0].correction.as_ref().unwrap();
    assert_eq!((rc.kind.as_str(), rc.bound), ("trig", c.max_deviation.bound));
    // the PSD's total power is the trace of the path covariance over its length (Parseval:
    // one Hann segment, density scaling → P_t = Σ diag / M up to the window's leakage)
    let psd = r.subjects[0].psd.as_ref().unwrap();
    let path: Vec<f64> = (0..256).map(|i| 2.0 * PI * i as f64 / 256.0).collect();
    let pv = m.predict(&Points::from_column(path, "p").unwrap(), false).unwrap();
    let mean_var = pv.variance.iter().sum::<f64>() / 256.0 + m.noise().homoscedastic_variance();
    assert_close(psd.total_power, mean_var, 0.15, 0.0, "P_t against the mean variance");
    // the file section
    let fr = &r.files[0];
    assert_eq!((fr.rows, fr.columns.len()), (30, 2));
    assert_eq!(fr.sha256, sha256_hex(csv_text().as_bytes()));
    assert!(html.contains(&fr.sha256));
    assert!(html.contains(&format!("{} terms", c.size())));
}

#[test]
fn the_html_is_self_contained_and_has_every_section() {
    let m = bench_model();
    let opts = ReportOptions::from_json(
        &json!({"date": "d", "validation": [{"label": "held-out", "points": 10, "rms": 1e-6, "coverage99": 0.99}],
                "budget": {"freq": {"from": 0.1, "to": 100.0, "points": 64},
                           "plant": {"num": [1.0], "den": [1.0, 1.0, 0.0]}, "controller": {"num": [10.0, 1.0], "den": [1.0]},
                           "sources": [{"name": "sensor", "at": "sensor", "psd": {"white": 1e-10}}],
                           "requirement": {"rms": 1.0}}}),
        "unused",
    )
    .unwrap();
    let (r, html) = report_of(&m, &opts);
    for id in [
        "inputs",
        "subject-0",
        "subject-0-stage-0",
        "subject-0-psd",
        "subject-0-correction",
        "validation",
        "budget",
        "date",
    ] {
        assert!(html.contains(&format!("id=\"{id}\"")), "section {id}");
    }
    assert!(!html.contains("<script"), "no scripts");
    let urls: Vec<&str> =
        html.match_indices("http").map(|(i, _)| &html[i..(i + 40).min(html.len())]).collect();
    assert!(
        urls.iter()
            .all(|u| u.starts_with("http://www.w3.org/2000/svg") || u.starts_with("http-equiv")),
        "{urls:?}"
    );
    assert!(html.contains("default-src 'none'"));
    let verdict = r.budget.as_ref().unwrap().requirement.as_ref().unwrap();
    assert_eq!(verdict["pass"], json!(true));
    assert!(html.contains("PASS"));
}

#[test]
fn a_hyperparameter_at_its_bound_is_flagged() {
    // a signal variance kept at its upper bound, a lengthscale 1 % inside its lower one
    let x: Vec<f64> = (0..25).map(|i| i as f64 * 0.25).collect();
    let y: Vec<f64> = x.iter().map(|v| 10.0 * (3.0 * v).sin()).collect();
    let kernel = parse_kernel(&json!({"type": "se", "variance": 0.1, "lengthscale": 0.505,
        "bounds": {"variance": [1e-3, 0.1], "lengthscale": [0.5, 5.0]}}))
    .unwrap();
    let kept = FitOptions { optimize: None, ..FitOptions::default() };
    let m = GpModel::fit(
        Points::from_column(x, "x").unwrap(),
        y,
        kernel,
        Mean::Zero,
        Noise::default(),
        &kept,
    )
    .unwrap();
    let s = subject_report("m", "", Source::Model(&m), &options("d")).unwrap();
    let h = s.stages[0].hyperparameters.iter().find(|h| h.path.ends_with("variance")).unwrap();
    assert_eq!(h.at_bound.as_deref(), Some("upper"), "{h:?}");
    let l = s.stages[0].hyperparameters.iter().find(|h| h.path.ends_with("lengthscale")).unwrap();
    assert_eq!(l.at_bound, None, "1 % inside is not at the bound: {l:?}");
    let html = render_html(&Report::new(&options("d"), vec![], vec![s]).unwrap());
    assert!(html.contains("at its upper bound"));
}

#[test]
fn a_bad_file_names_the_file_and_line() {
    let e =
        file_report("run3.csv", "a,b\n1,2\n3,x\n", &CsvOptions::default()).unwrap_err().to_string();
    assert!(e.contains("run3.csv") && e.contains("line 3"), "{e}");
    let e = ReportOptions::from_json(
        &json!({"validation": [{"label": "v", "points": 3, "rms": -1.0}]}),
        "d",
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("validation[0].rms"), "{e}");
}

/// The 2-DOF CPA case (thesis §4.5.4) at a small N1: both axes' cascades, each with two 2-D
/// stages, the final stage's band the cascade's honest band.
#[test]
fn the_cpa_cascade_reports_both_stages_with_the_honest_band() {
    let s = simulate_cpa(CpaOptions { seed: 3, teeth: 4, n2: 25, n1: 400 }).unwrap();
    let opts = CpaFitOptions {
        axis: 0,
        propagation: Propagation::None,
        optimize: Some(json!({"restarts": 0, "maxIter": 15, "seed": 1})),
        cv_folds: 3,
        ..CpaFitOptions::default()
    };
    let c =
        calibrate_axis(&s.stage0.ptb, &s.stage0.theodolite[0], &s.stage1.cpa, &s.stage1.ptb, &opts)
            .unwrap()
            .cascade;
    let rep = subject_report("axis z", "", Source::Cascade(&c), &options("d")).unwrap();
    assert_eq!(rep.stages.len(), 2);
    assert_eq!(rep.stages[1].band, "honest (latent + σ² + upstream)");
    assert_eq!(rep.stages[0].band, "latent");
    assert_eq!(rep.stages[1].figures.len(), 2, "η̂ surface and band surface");
    let cv = c.stages()[1].cross_validation.as_ref().unwrap();
    assert_eq!(rep.stages[1].cross_validation, Some((3, cv.rms)));
    // the honest band on the 64 × 64 band grid over [0, 2π)²
    let side: Vec<f64> = (0..64).map(|i| 2.0 * PI * i as f64 / 64.0).collect();
    let grid: Vec<f64> =
        side.iter().flat_map(|a| side.iter().flat_map(move |b| [*a, *b])).collect();
    let p = c.predict(&Points::new(grid, 2, "g").unwrap(), false).unwrap();
    let band = p.variance.iter().fold(0.0_f64, |a, v| a.max(Z99 * v.sqrt()));
    assert_close(rep.stages[1].band99_max, band, 1e-12, 0.0, "honest band max");
    let html = render_html(&Report::new(&options("d"), vec![], vec![rep]).unwrap());
    assert!(html.len() < 400_000, "{} bytes", html.len());
}

/// A model chosen by `kernel: "auto"` keeps its selection and cross-validation through its
/// model file, and the report shows them: every candidate, both lookup tables, the choice and
/// the calibrated band's factor and floor.
#[test]
fn the_report_shows_the_model_selection_of_a_saved_auto_model() {
    let x: Vec<f64> = (0..80).map(|i| 2.0 * PI * i as f64 / 80.0).collect();
    let y: Vec<f64> = x
        .iter()
        .enumerate()
        .map(|(i, v)| v + 1e-3 * (2.0 * v).sin() + 2e-5 * ((i * 7 % 5) as f64 - 2.0))
        .collect();
    let req = json!({"x": {"dims": 1, "data": x}, "y": y, "kernel": "auto",
                     "mean": {"type": "input", "dim": 0}});
    let fitted = cascal::gp::FitRequest::from_json(&req).unwrap().fit().unwrap();
    let loaded = GpModel::from_json(&fitted.to_json()).unwrap();
    let (a, b) = (fitted.report(), loaded.report());
    assert_eq!(a.selection, b.selection);
    assert_eq!(a.cross_validation, b.cross_validation);
    let sel = b.selection.as_ref().unwrap();
    let (r, html) = report_of(&loaded, &options("2026-12-25"));
    assert_eq!(r.subjects[0].stages[0].selection.as_ref(), Some(sel));
    assert!(html.contains("kernel auto: 5 blocked folds"), "no selection table");
    for c in &sel.candidates {
        assert!(html.contains(&c.name), "{} missing", c.name);
    }
    assert!(html.contains("lookup table (linear)") && html.contains("lookup table (cubic)"));
    assert_eq!(html.matches("<td>✔</td>").count(), 1);
    assert!(html.contains("cross-validation</th><td>5-fold"), "the CV row");
    // an unreadable selection in a file is left out, the rest of the file still loads
    let mut file = fitted.to_json();
    file["fit"]["selection"] = json!({"folds": "five"});
    let partial = GpModel::from_json(&file).unwrap();
    assert!(partial.report().selection.is_none());
    assert_eq!(partial.report().cross_validation, a.cross_validation);
}
