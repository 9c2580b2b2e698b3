//! The state-space (Kalman/RTS) engine against the dense engine (LML, predictive mean and
//! standard deviation), central finite differences of its LML, and the GpModel plumbing.
#[cfg(target_arch = "wasm32")]
use wasm_bindgen_test::wasm_bindgen_test as test;
mod common;

use cascal::gp::{DenseGp, FitOptions, FixedNoise, LearnedNoise, Mean, Noise};
use cascal::kernels::{parse_kernel, Kernel};
use cascal::statespace::StateSpaceGp;
use cascal::Points;
use common::{assert_close, lcg};
use serde_json::{json, Value};

fn fixed_options() -> FitOptions {
    FitOptions { optimize: None, ..FitOptions::default() }
}

/// A wiggly 1-D signal at `n` unsorted inputs in [0, span), with some repeated inputs.
fn sweep(n: usize, span: f64, seed: u64) -> (Points, Vec<f64>) {
    let u = lcg(seed, 2 * n);
    let mut x: Vec<f64> = (0..n).map(|i| u[i] * span).collect();
    for i in (0..n).step_by(97) {
        if i + 1 < n {
            x[i + 1] = x[i];
        }
    }
    let y = x
        .iter()
        .enumerate()
        .map(|(i, t)| (1.3 * t).sin() + 0.3 * (5.1 * t).cos() + 0.05 * (u[n + i] - 0.5))
        .collect();
    (Points::from_column(x, "x").unwrap(), y)
}

fn noise(v: f64) -> Noise {
    Noise::gaussian(v)
}

fn kernel(spec: Value) -> Box<dyn Kernel> {
    parse_kernel(&spec).unwrap()
}

/// Fits both engines at fixed θ and compares LML, mean and std at training and query points.
fn agree(spec: Value, nz: Noise, mean: Mean, n: usize, span: f64, tol: f64) {
    let (x, y) = sweep(n, span, 7);
    let ss = StateSpaceGp::fit_observed(
        x.clone(),
        y.clone(),
        kernel(spec.clone()),
        mean,
        nz.clone(),
        &fixed_options(),
        &|| {},
    )
    .unwrap();
    let de = DenseGp::fit(x.clone(), y, kernel(spec.clone()), mean, nz, &fixed_options()).unwrap();
    assert_close(ss.log_marginal_likelihood(), de.log_marginal_likelihood(), tol, 0.0, &format!("LML {spec}"));
    let mut q: Vec<f64> = lcg(11, 200).into_iter().map(|v| v * span * 1.2 - 0.1 * span).collect();
    q.extend_from_slice(&x.data()[..20]);
    let xq = Points::from_column(q, "xq").unwrap();
    let (m1, v1) = ss.predict(&xq).unwrap();
    let p2 = de.predict(&xq, false).unwrap();
    let scale = p2.mean.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    for i in 0..xq.len() {
        assert_close(m1[i], p2.mean[i], tol, tol * scale, &format!("mean {i} {spec}"));
        assert_close(v1[i].sqrt(), p2.variance[i].sqrt(), tol, 0.0, &format!("std {i} at {} {spec}", xq.row(i)[0]));
    }
}

#[test]
fn matern_kernels_agree_with_dense() {
    for ty in ["matern12", "matern32", "matern52"] {
        agree(
            json!({"type": ty, "variance": 1.7, "lengthscale": 0.8}),
            noise(1e-3),
            Mean::Zero,
            400,
            20.0,
            1e-9,
        );
    }
}
