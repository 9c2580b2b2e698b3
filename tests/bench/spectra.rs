//! Benchmark (not a test): the uncertainty PSD of Case 3.1 (§3.3.3, N = 20, M = 1000 grid),
//! exact expectation and Monte Carlo with M_C = 1000 (Algorithm 2), natively. The same runs
//! in Node/wasm: tests/node/bench_spectra.mjs.
//!
//! Run: cargo bench --bench spectra        (prints one JSON object per method)

use cascal::gp::{FitOptions, FixedNoise, GpModel, LearnedNoise, Mean, Noise};
use cascal::kernels::parse_kernel;
use cascal::spectra::{uncertainty_psd, Covariance, Method, UncertaintyOptions};
use cascal::Points;
use serde_json::json;
use std::time::Instant;

fn main() {
    let (m, dx, n) = (1000usize, 1e-3, 20usize);
    let x: Vec<f64> = (0..n).map(|i| i as f64 / (n - 1) as f64).collect();
    let y: Vec<f64> = x.iter().map(|v| 1e-2 * (9.0 * v).sin()).collect();
    let kernel =
        parse_kernel(&json!({"type": "se", "variance": 1e-4, "lengthscale": 0.05})).unwrap();
    let noise = Noise {
        fixed: FixedNoise::None,
        learned: Some(LearnedNoise {
            variance: 1e-8,
            bounds: (1e-12, 1.0),
            fixed: true,
            unset_bounds: false,
        }),
    };
    let model = GpModel::fit(
        Points::from_column(x, "x").unwrap(),
        y,
        kernel,
        Mean::Zero,
        noise,
        &FitOptions { optimize: None, ..FitOptions::default() },
    )
    .unwrap();
    let grid = Points::from_column((0..m).map(|k| k as f64 * dx).collect(), "grid").unwrap();
    for method in [Method::Exact, Method::MonteCarlo { samples: 1000, seed: 1 }] {
        let t = Instant::now();
        // timed as a user calls it: predictive covariance on the grid, then the PSD
        let cov = Covariance::from_model(&model, &grid, true).unwrap();
        let t_cov = t.elapsed().as_secs_f64();
        let psd = uncertainty_psd(&cov, &UncertaintyOptions::new(dx, method)).unwrap();
        let seconds = t.elapsed().as_secs_f64();
        let name = if matches!(method, Method::Exact) { "exact" } else { "montecarlo" };
        println!(
            "{}",
            json!({"tool": "native", "method": name, "m": m, "samples": if name == "exact" { 0 } else { 1000 }, "seconds": seconds, "covarianceSeconds": t_cov, "totalPower": psd.total_power})
        );
    }
}
