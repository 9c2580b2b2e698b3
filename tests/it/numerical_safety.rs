//! Numerical safety: zero noise on near-singular data, hyperparameters on their
//! bounds, rank-deficient and indefinite likelihood covariances, failing optimiser
//! evaluations, and angle columns in the wrong unit. Jitter escalates and is reported, failures
//! are counted and reported, and nothing comes back NaN without an error. (Exact duplicate
//! inputs without noise: tests/it/gp.rs; the rank-deficient propagated covariance of the literal
//! cascade: tests/it/cascade.rs.)

#[cfg(target_arch = "wasm32")]
use wasm_bindgen_test::wasm_bindgen_test as test;

use cascal::gp::FitRequest;
use cascal::gp::{FitOptions, GpModel, Mean, Noise};
use cascal::io::{parse_csv, AngleUnit, CsvOptions};
use cascal::kernels::parse_kernel;
use cascal::{Error, Points};
use serde_json::json;

fn all_finite(m: &GpModel, xq: &Points) {
    let p = m.predict(xq, true).unwrap();
    assert!(
        p.mean.iter().chain(&p.variance).chain(p.cov.as_ref().unwrap()).all(|v| v.is_finite()),
        "non-finite prediction"
    );
    assert!(p.variance.iter().all(|v| *v >= 0.0));
    assert!(m.log_marginal_likelihood().is_finite());
}

fn grid(n: usize, hi: f64) -> Points {
    Points::from_column((0..n).map(|i| hi * i as f64 / (n - 1) as f64).collect(), "x").unwrap()
}

#[test]
fn zero_noise_on_dense_smooth_data_escalates_jitter_and_reports_it() {
    // 80 points on [0, 1] under an SE kernel with ℓ = 1: K is numerically singular (condition
    // number far beyond 1/ε) and there is no noise to regularise it.
    let x = grid(80, 1.0);
    let y: Vec<f64> = (0..80).map(|i| (i as f64 / 79.0 * 3.0).sin()).collect();
    let k = parse_kernel(&json!({"type": "se", "lengthscale": 1.0})).unwrap();
    let m = GpModel::fit(
        x,
        y,
        k,
        Mean::Zero,
        Noise { fixed: cascal::gp::FixedNoise::None, learned: None },
        &FitOptions { optimize: None, ..FitOptions::default() },
    )
    .unwrap();
    assert!(m.jitter() > 0.0, "a singular K needed jitter");
    assert_eq!(m.report().jitter, m.jitter());
    assert!(m.report().warnings.iter().any(|w| w.contains("jitter")), "{:?}", m.report().warnings);
    all_finite(&m, &grid(7, 1.2));
    // and the saved file says so too
    assert_eq!(m.to_json()["fit"]["jitter"], json!(m.jitter()));
}

#[test]
fn hyperparameters_starting_and_ending_on_a_bound_are_reported() {
    // Smooth data, lengthscale confined to [1e-3, 1e-2] and started exactly on its upper
    // bound: the optimum is on that bound, which the report names; no NaN from the
    // reparametrisation at the edge.
    let x = grid(20, 3.0);
    let y: Vec<f64> = (0..20).map(|i| (i as f64 / 19.0 * 3.0).sin()).collect();
    let req = json!({"x": x.data(), "y": y, "kernel": {"type": "se", "lengthscale": 1e-2, "bounds": {"lengthscale": [1e-3, 1e-2]}},
        "noise": {"type": "gaussian", "variance": 1e-4, "bounds": [1e-4, 1.0]}, "optimize": {"restarts": 1, "seed": 3}});
    let m = FitRequest::from_json(&req).unwrap().fit().unwrap();
    let w = &m.report().warnings;
    assert!(
        w.iter().any(|w| w == "kernel.lengthscale ended at its upper bound; consider widening it"),
        "{w:?}"
    );
    assert!(m.theta().iter().all(|t| t.is_finite()));
    all_finite(&m, &grid(5, 3.0));
}

#[test]
fn rank_deficient_likelihood_covariance_gets_reported_jitter() {
    // Σ = v vᵀ (rank 1) and a kernel with a tiny variance: K + Σ is rank-deficient.
    let n = 12;
    let v: Vec<f64> = (0..n).map(|i| 1e-3 * (1.0 + i as f64)).collect();
    let cov: Vec<f64> = (0..n * n).map(|p| v[p / n] * v[p % n]).collect();
    let noise = Noise::full(n, cov, None);
    let k = parse_kernel(
        &json!({"type": "se", "variance": 1e-30, "lengthscale": 0.3, "fixed": ["variance"]}),
    )
    .unwrap();
    let y: Vec<f64> = (0..n).map(|i| 1e-3 * i as f64).collect();
    let m = GpModel::fit(
        grid(n, 1.0),
        y,
        k,
        Mean::Zero,
        noise,
        &FitOptions { optimize: None, ..FitOptions::default() },
    )
    .unwrap();
    assert!(m.jitter() > 0.0);
    assert!(m.report().warnings.iter().any(|w| w.contains("jitter")));
    all_finite(&m, &grid(4, 1.0));
}

#[test]
fn indefinite_likelihood_covariance_is_a_typed_error() {
    // [[1, 2], [2, 1]] has eigenvalue −1: no allowed jitter rescues it, and the error says so
    // (instead of a NaN log-determinant).
    let req = json!({"x": [0.0, 1.0], "y": [0.0, 1.0], "kernel": {"type": "se", "variance": 1e-6}, "noise": {"type": "full", "covariance": [[1.0, 2.0], [2.0, 1.0]]}, "optimize": false});
    let e = FitRequest::from_json(&req).and_then(|r| r.fit()).unwrap_err();
    assert!(matches!(e, Error::NotPositiveDefinite { .. } | Error::InvalidField { .. }), "{e:?}");
    assert!(!e.to_string().is_empty());
}

/// A likelihood covariance C with eigenvalue −0.5 plus a learned σ²: K + C + σ²I is positive
/// definite only for σ² above ~0.5, so the optimiser's starts and steps below that fail.
fn indefinite_request(noise_bounds: [f64; 2], variance: f64, restarts: u64) -> serde_json::Value {
    json!({"x": [0.0, 1.0, 2.0], "y": [0.3, -0.2, 0.1], "kernel": {"type": "se", "variance": 1e-6, "fixed": ["variance"]},
        "noise": {"type": "full", "covariance": [[1.0, 1.5, 0.0], [1.5, 1.0, 0.0], [0.0, 0.0, 1.0]], "variance": variance, "bounds": noise_bounds},
        "optimize": {"restarts": restarts, "seed": 0, "maxIter": 30}})
}

#[test]
fn failing_optimiser_evaluations_are_skipped_counted_and_reported() {
    let m =
        FitRequest::from_json(&indefinite_request([1e-3, 10.0], 1.0, 6)).unwrap().fit().unwrap();
    let failed: usize =
        m.report().optimizer.as_ref().unwrap().starts.iter().map(|s| s.failed_evaluations).sum();
    assert!(failed > 0, "some evaluations should fail here");
    assert!(
        m.report()
            .warnings
            .iter()
            .any(|w| w.contains(&format!("{failed} optimiser evaluations failed"))),
        "{:?}",
        m.report().warnings
    );
    let s2 = m.noise().learned.as_ref().unwrap().variance;
    assert!(s2 > 0.49, "the fit ends where the covariance is positive definite (σ² = {s2})");
    all_finite(&m, &Points::from_column(vec![0.5, 1.5], "xq").unwrap());
}

#[test]
fn every_start_failing_is_an_error_not_a_nan_model() {
    // σ² confined to [1e-6, 1e-3]: every evaluation is indefinite, and the fit says so.
    let e = FitRequest::from_json(&indefinite_request([1e-6, 1e-3], 1e-4, 2))
        .unwrap()
        .fit()
        .unwrap_err();
    assert!(matches!(e, Error::Numerical { .. } | Error::NotPositiveDefinite { .. }), "{e:?}");
    assert!(e.to_string().contains("every optimiser start failed"), "{e}");
}

#[test]
fn angle_columns_spanning_more_than_two_turns_are_warned_about() {
    // Degrees read as radians: 0..350 "rad" is 56 turns.
    let rows: String =
        (0..36).map(|i| format!("{},{},{}\n", 10 * i, 10.0 * i as f64 + 0.01, i)).collect();
    let text = format!("ptb_z,theo_z,t\n{rows}");
    let t = parse_csv(&text, "bench.csv", &CsvOptions::default()).unwrap();
    assert_eq!(t.warnings.len(), 2, "{:?}", t.warnings);
    assert!(t.warnings[0].starts_with("column \"ptb_z\": the angles span 3.5000e2 rad (55.7 turns) read as rad (no unit given), more than 2 turns"), "{}", t.warnings[0]);
    assert!(t.warnings[0].contains("if it was recorded in deg"), "{}", t.warnings[0]);
    assert!(t.warnings[0].contains(r#"units: {"ptb_z": "deg"}"#), "{}", t.warnings[0]);
    assert!(t.warnings[1].starts_with("column \"theo_z\""));
    // "t" is not an angle column (not a known name, no declared unit): no warning for it
    assert!(t.warnings.iter().all(|w| !w.contains("\"t\"")));
    // declared in degrees, the same data is fine; the values are kept as read either way
    let mut o = CsvOptions { default_unit: Some(AngleUnit::Deg), ..CsvOptions::default() };
    let t2 = parse_csv(&text, "bench.csv", &o).unwrap();
    assert!(t2.warnings.is_empty(), "{:?}", t2.warnings);
    assert_eq!(t.column("ptb_z").unwrap()[35], 350.0);
    // arcseconds declared as degrees: 0..350 000 deg is ~970 turns; arcsec is suggested
    o.units = vec![("t".into(), AngleUnit::Deg)];
    let t3 = parse_csv("t\n0\n350000\n", "f.csv", &o).unwrap();
    assert_eq!(t3.warnings.len(), 1);
    assert!(
        t3.warnings[0].contains("read as deg") && t3.warnings[0].contains("recorded in arcsec"),
        "{}",
        t3.warnings[0]
    );
    // a calibration sweep of one turn plus margin (−π .. 3π = 2 turns) is not warned about
    let t4 = parse_csv(
        &format!("y2\n{}\n{}\n", -std::f64::consts::PI, 3.0 * std::f64::consts::PI),
        "f.csv",
        &CsvOptions::default(),
    )
    .unwrap();
    assert!(t4.warnings.is_empty());
}
