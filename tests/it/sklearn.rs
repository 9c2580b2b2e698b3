//! Independent reference: scikit-learn's GaussianProcessRegressor with fixed hyperparameters
//! (fixtures made by tests/fixtures/make_sklearn_fixtures.py; versions inside the JSON).
//! Log marginal likelihood, predictive mean, std and covariance agree to 1e-8 relative.

#[cfg(target_arch = "wasm32")]
use wasm_bindgen_test::wasm_bindgen_test as test;

use crate::common;
use cascal::gp::{FitOptions, GpModel, Mean, Noise};
use cascal::kernels::parse_kernel;
use cascal::request::{f64_list, points_from_json};
use common::*;
use serde_json::Value;

const FIXTURES: &str = include_str!("../fixtures/sklearn_gp.json");

#[test]
fn matches_scikit_learn_for_every_kernel() {
    let fixtures: Value = serde_json::from_str(FIXTURES).unwrap();
    let cases = fixtures["cases"].as_array().unwrap();
    assert!(cases.len() >= 16);
    for name in ["rq_white_1d", "rq_2d", "matern12_white_1d", "matern12_ard_2d"] {
        assert!(cases.iter().any(|c| c["name"] == name), "fixture case {name}");
    }
    for case in cases {
        let name = case["name"].as_str().unwrap();
        let x = points_from_json(&case["x"], "x").unwrap();
        let xq = points_from_json(&case["xq"], "xq").unwrap();
        let y = f64_list(&case["y"], "y").unwrap();
        let kernel = parse_kernel(&case["kernel"]).unwrap();
        let mut noise = Noise::gaussian(case["noise_variance"].as_f64().unwrap());
        noise.learned.as_mut().unwrap().fixed = true;
        let options = FitOptions { optimize: None, ..FitOptions::default() };
        let model = GpModel::fit(x, y, kernel, Mean::Zero, noise, &options).unwrap();
        assert_eq!(model.jitter(), 0.0, "{name}: no jitter expected");
        assert_close(
            model.log_marginal_likelihood(),
            case["lml"].as_f64().unwrap(),
            1e-8,
            0.0,
            &format!("{name}: lml"),
        );
        let p = model.predict(&xq, true).unwrap();
        let mean = f64_list(&case["mean"], "mean").unwrap();
        let std = f64_list(&case["std"], "std").unwrap();
        let scale = mean.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for i in 0..xq.len() {
            assert_close(p.mean[i], mean[i], 1e-8, 1e-12 * scale, &format!("{name}: mean[{i}]"));
            assert_close(p.variance[i].sqrt(), std[i], 1e-8, 0.0, &format!("{name}: std[{i}]"));
        }
        let cov = p.cov.unwrap();
        let m = xq.len();
        let ref_cov = case["cov"].as_array().unwrap();
        let cscale = (0..m).map(|i| cov[i * m + i]).fold(0.0, f64::max);
        for i in 0..m {
            let row = f64_list(&ref_cov[i], "cov").unwrap();
            for j in 0..m {
                assert_close(
                    cov[i * m + j],
                    row[j],
                    1e-8,
                    1e-10 * cscale,
                    &format!("{name}: cov[{i}][{j}]"),
                );
            }
        }
    }
}
