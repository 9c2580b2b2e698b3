//! Benchmark (not a test): hyperparameter optimisation of a 1-D SE GP at N = 250…2000,
//! natively. Same data, kernel, bounds and restarts as tests/bench/sklearn_bench.py and
//! tests/node/bench_gp.mjs; tests/bench/compare_gp.py runs all three side by side.
//!
//! Run: cargo bench --bench gp_fit [-- 250 500] [--threads 1,2] (env `GP_FIT_SUBSAMPLE`)
//! (prints one JSON object per size and thread count; `threads` runs the optimiser's starts
//! on that many threads, `cascal::optimize::fit_on_threads`)

use cascal::gp::{FitOptions, GpModel, Mean, Noise};
use cascal::kernels::parse_kernel;
use cascal::optimize::OptimizeOptions;
use cascal::Points;
use serde_json::json;
use std::time::Instant;

/// tests/bench/sklearn_bench.py's data, evaluated in the same order.
fn data(n: usize) -> (Vec<f64>, Vec<f64>) {
    let pi = std::f64::consts::PI;
    let x: Vec<f64> = (0..n).map(|k| k as f64 / (n - 1) as f64).collect();
    let y = (0..n)
        .map(|k| {
            (2.0 * pi * 3.0 * x[k]).sin()
                + 0.3 * (2.0 * pi * 7.3 * x[k] + 0.4).sin()
                + 0.05 * (1234.567 * k as f64).sin()
        })
        .collect();
    (x, y)
}

/// `GP_FIT_SUBSAMPLE`: the optimiser's `subsample` (0: every start on all rows, the baseline
/// for the dense engine's default subset); unset: the default.
fn subsample() -> Option<usize> {
    std::env::var("GP_FIT_SUBSAMPLE").ok().and_then(|v| v.parse().ok())
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let ti = args.iter().position(|a| a == "--threads");
    let thread_list: Vec<usize> = ti
        .and_then(|i| args.get(i + 1))
        .map(|t| t.split(',').filter_map(|v| v.parse().ok()).collect())
        .unwrap_or_else(|| vec![1]);
    let sizes: Vec<usize> = args
        .iter()
        .enumerate()
        .filter(|(i, _)| ti.is_none_or(|t| *i != t && *i != t + 1))
        .filter_map(|(_, a)| a.parse().ok())
        .collect();
    let sizes = if sizes.is_empty() { vec![250, 500, 1000, 2000] } else { sizes };
    for n in sizes {
        for &threads in &thread_list {
            bench(n, threads);
        }
    }
}

fn bench(n: usize, threads: usize) {
    {
        let (x, y) = data(n);
        // ConstantKernel(1, (1e-5, 1e5)) * RBF(0.1, (1e-5, 1e5)) + WhiteKernel(1e-2, (1e-5, 1e5))
        // scikit-learn's bounds, given: unset ones would scale with the data (crate/gp/bounds.rs)
        let box_ = [1e-5, 1e5];
        let kernel = parse_kernel(&json!({"type": "se", "variance": 1.0, "lengthscale": 0.1,
                                          "bounds": {"variance": box_, "lengthscale": box_}}))
        .unwrap();
        let noise =
            Noise::from_spec(&json!({"type": "gaussian", "variance": 1e-2, "bounds": box_}))
                .unwrap();
        let options = FitOptions {
            optimize: Some(OptimizeOptions {
                restarts: 2,
                max_iter: 200,
                seed: 0,
                subsample: subsample(),
                ..OptimizeOptions::default()
            }),
            ..FitOptions::default()
        };
        let t = Instant::now();
        let fit = || {
            GpModel::fit(
                Points::from_column(x.clone(), "x").unwrap(),
                y.clone(),
                kernel.clone_box(),
                Mean::Zero,
                noise.clone(),
                &options,
            )
        };
        let model = cascal::optimize::fit_on_threads(threads, &fit).unwrap();
        let seconds = t.elapsed().as_secs_f64();
        let spec = model.kernel().to_spec();
        let evaluations: usize = model
            .report()
            .optimizer
            .as_ref()
            .map_or(0, |r| r.starts.iter().map(|s| s.evaluations).sum());
        println!(
            "{}",
            json!({"tool": "native", "n": n, "threads": threads, "seconds": seconds, "lml": model.log_marginal_likelihood(),
                   "variance": spec["variance"], "lengthscale": spec["lengthscale"],
                   "noise": model.noise().homoscedastic_variance(), "evaluations": evaluations})
        );
    }
}
