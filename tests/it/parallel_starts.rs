//! The optimiser's starts run in batches on several threads (`plan_starts`, `run_planned`,
//! `starts_used`, `finish`, `with_start_batches`): whatever the thread count and whichever
//! thread runs which start, the merged result is the serial optimisation's, report for report.
#[cfg(target_arch = "wasm32")]
use wasm_bindgen_test::wasm_bindgen_test as test;

use crate::common;

use cascal::gp::{FitOptions, GpModel, Mean, Noise};
use cascal::kernels::parse_kernel;
use cascal::optimize::{
    finish, maximize, plan_starts, run_planned, starts_used, with_start_batches, OptimizeOptions,
    OptimizeReport, StartBatch, StartDistribution, StartReport, BATCH_PENDING,
};
use cascal::Points;
use common::{two_scale_data, QUIET};
use serde_json::json;

/// Three bumps of different heights in 2-D: restarts end in different optima, so "auto"
/// needs several starts to agree.
fn bumps(t: &[f64]) -> cascal::Result<(f64, Vec<f64>)> {
    let peaks = [([1.5, -1.0], 1.0), ([-2.0, 2.0], 0.9), ([0.0, 3.0], 0.5)];
    let (mut v, mut g) = (0.0, vec![0.0; 2]);
    for (c, h) in peaks {
        let d2 = (t[0] - c[0]).powi(2) + (t[1] - c[1]).powi(2);
        let e = h * (-d2).exp();
        v += e;
        g[0] -= 2.0 * (t[0] - c[0]) * e;
        g[1] -= 2.0 * (t[1] - c[1]) * e;
    }
    Ok((v, g))
}

/// The batched optimisation as the JavaScript thread pool runs it: a fixed count in one
/// batch dealt round-robin over `threads`, "auto" in batches of `threads` starts; each
/// thread's starts run in reverse order, and the reports are put back in plan order.
fn batched(
    f: &cascal::optimize::Objective<'_>,
    theta0: &[f64],
    bounds: &[(f64, f64)],
    options: &OptimizeOptions,
    threads: usize,
) -> OptimizeReport {
    let points = plan_starts(theta0, bounds, &StartDistribution::LogUniform, options);
    let mut done: Vec<StartReport> = Vec::new();
    while starts_used(&done, bounds, None, options).is_none() {
        let size = if options.agree.is_some() { threads } else { points.len() };
        let batch: Vec<usize> = (done.len()..(done.len() + size).min(points.len())).collect();
        let mut got: Vec<(usize, StartReport)> = Vec::new();
        for t in 0..threads {
            let mine: Vec<usize> = batch.iter().copied().skip(t).step_by(threads).rev().collect();
            got.extend(mine.iter().copied().zip(run_planned(f, &points, &mine, bounds, options)));
        }
        got.sort_by_key(|(i, _)| *i);
        done.extend(got.into_iter().map(|(_, r)| r));
    }
    finish(f, done, bounds, None, options).unwrap()
}

#[test]
fn batched_starts_merge_into_the_serial_optimisation() {
    let bounds = [(-4.0, 4.0), (-4.0, 4.0)];
    let theta0 = [0.2, 2.5];
    let cases = [
        OptimizeOptions { restarts: 5, seed: 3, ..OptimizeOptions::default() },
        OptimizeOptions { restarts: 0, ..OptimizeOptions::default() },
        OptimizeOptions { seed: 11, ..OptimizeOptions::auto(2, 10) },
        OptimizeOptions { seed: 5, ..OptimizeOptions::auto(3, 10) },
        // agreement asks for more starts than the cap allows: the cap ends it
        OptimizeOptions { seed: 2, ..OptimizeOptions::auto(6, 4) },
    ];
    let mut extra_restarts = 0;
    for options in &cases {
        let serial = maximize(&bumps, &theta0, &bounds, options).unwrap();
        if options.agree.is_some() {
            extra_restarts += serial.starts.len() - 1;
        }
        for threads in 1..=4 {
            let par = batched(&bumps, &theta0, &bounds, options, threads);
            assert_eq!(par, serial, "{options:?} on {threads} threads");
        }
    }
    // the "auto" cases exercised batches that overshoot the serial stop
    assert!(extra_restarts >= 4, "{extra_restarts}");
}

#[test]
fn starts_used_follows_the_serial_stopping_rule() {
    let bounds = [(-4.0, 4.0), (-4.0, 4.0)];
    let fixed = OptimizeOptions { restarts: 3, ..OptimizeOptions::default() };
    let points = plan_starts(&[0.0, 0.0], &bounds, &StartDistribution::LogUniform, &fixed);
    assert_eq!(points.len(), 4);
    assert_eq!(points[0], vec![0.0, 0.0]);
    let reports = run_planned(&bumps, &points, &[0, 1, 2, 3, 9], &bounds, &fixed);
    assert_eq!(reports.len(), 4, "index 9 is past the plan and skipped");
    assert_eq!(starts_used(&reports[..3], &bounds, None, &fixed), None);
    assert_eq!(starts_used(&reports, &bounds, None, &fixed), Some(4));
    // "auto" k = 1: the initial start alone decides
    let auto1 = OptimizeOptions::auto(1, 3);
    assert_eq!(starts_used(&reports[..1], &bounds, None, &auto1), Some(1));
    assert_eq!(starts_used(&[], &bounds, None, &auto1), None);
    // extra reports past the decision are cut back by finish
    let r = finish(&bumps, reports.clone(), &bounds, None, &auto1).unwrap();
    assert_eq!(r.starts, reports[..1]);
}

fn gp_request(options: OptimizeOptions) -> (Points, Vec<f64>, FitOptions) {
    let (x, y) = two_scale_data(70, QUIET);
    let fit = FitOptions { optimize: Some(options), ..FitOptions::default() };
    (Points::from_column(x, "x").unwrap(), y, fit)
}

fn fit_gp(options: OptimizeOptions) -> cascal::Result<GpModel> {
    let (x, y, fit) = gp_request(options);
    let kernel = parse_kernel(&json!({"type": "sum", "terms": [
        {"type": "se", "variance": 1.0, "lengthscale": 0.3},
        {"type": "se", "variance": 0.1, "lengthscale": 0.03}]}))
    .unwrap();
    GpModel::fit(x, y, kernel, Mean::Zero, Noise::gaussian(1e-2), &fit)
}

#[test]
fn a_gp_fit_run_in_batches_equals_the_serial_fit() {
    for options in [
        OptimizeOptions { restarts: 4, seed: 1, ..OptimizeOptions::default() },
        OptimizeOptions { seed: 4, ..OptimizeOptions::auto(2, 6) },
    ] {
        let serial = fit_gp(options).unwrap();
        for threads in [2, 3] {
            let mut done: Vec<StartReport> = Vec::new();
            let model = loop {
                // the merge: finished once the reports so far decide the optimisation
                let (fit, outcome) = with_start_batches(
                    vec![StartBatch { done: done.clone(), run: vec![] }],
                    || fit_gp(options),
                );
                assert_eq!(outcome.planned, options.restarts + 1);
                assert_eq!(outcome.agree, options.agree);
                if let Some(m) = outcome.used {
                    assert!(m <= done.len());
                    break fit.unwrap();
                }
                let e = fit.err().unwrap().to_string();
                assert!(e.contains(BATCH_PENDING), "{e}");
                // each thread: its own fit, limited to its start of the next batch
                let next = done.len();
                let mut got = Vec::new();
                for t in 0..threads {
                    let batch = StartBatch { done: done.clone(), run: vec![next + t] };
                    let (fit, outcome) = with_start_batches(vec![batch], || fit_gp(options));
                    assert!(fit.is_err());
                    assert!(outcome.reports.len() <= 1);
                    got.extend(outcome.reports);
                }
                done.extend(got);
            };
            assert_eq!(model.report().optimizer, serial.report().optimizer, "{threads} threads");
            assert_eq!(model.theta(), serial.theta());
            assert_eq!(model.log_marginal_likelihood(), serial.log_marginal_likelihood());
            assert_eq!(model.report().warnings, serial.report().warnings);
        }
    }
    // a fit that optimises nothing ignores the batch and completes
    let (fit, outcome) =
        with_start_batches(vec![StartBatch { done: vec![], run: vec![0, 1] }], || {
            let (x, y, _) = gp_request(OptimizeOptions::default());
            let kernel = parse_kernel(&json!({"type": "se"})).unwrap();
            GpModel::fit(
                x,
                y,
                kernel,
                Mean::Zero,
                Noise::gaussian(1e-2),
                &FitOptions { optimize: None, ..FitOptions::default() },
            )
        });
    assert!(fit.is_ok());
    assert_eq!(outcome.planned, 0);
}

#[test]
fn a_fit_request_on_several_threads_equals_the_one_thread_fit() {
    let x: Vec<f64> = (0..60).map(|k| k as f64 / 59.0).collect();
    let y: Vec<f64> = x
        .iter()
        .enumerate()
        .map(|(k, t)| (6.0 * t).sin() + 0.05 * (1234.567 * k as f64).sin())
        .collect();
    for optimize in [
        json!({"restarts": 3, "seed": 2}),
        json!({"restarts": "auto", "agree": 2, "maxRestarts": 6, "seed": 9}),
    ] {
        let fit = |threads: usize| {
            cascal::gp::FitRequest::from_json(&json!({
                "x": x, "y": y, "kernel": {"type": "se", "lengthscale": 0.3},
                "optimize": optimize, "threads": threads}))
            .unwrap()
            .fit()
            .unwrap()
        };
        let serial = fit(1);
        for threads in [2, 4] {
            let par = fit(threads);
            assert_eq!(par.report().optimizer, serial.report().optimizer, "{optimize} × {threads}");
            assert_eq!(par.log_marginal_likelihood(), serial.log_marginal_likelihood());
        }
    }
    let bad = cascal::gp::FitRequest::from_json(&json!({
        "x": [0.0, 1.0], "y": [0.0, 1.0], "kernel": {"type": "se"}, "threads": 0}));
    assert_eq!(bad.unwrap_err().to_string(), "threads: expected a whole number from 1 to 256");
}

#[test]
fn a_cascade_request_on_several_threads_equals_the_one_thread_fit() {
    // stage 0: bench against reference positions; stage 1: sensor against the bench, its
    // likelihood carrying stage 0's covariance (mode full): each stage's starts on threads
    let p0: Vec<f64> = (0..40).map(|k| k as f64 / 39.0).collect();
    let b0: Vec<f64> = p0
        .iter()
        .enumerate()
        .map(|(k, p)| p + 0.01 * (3.0 * p).sin() + 1e-4 * (999.0 * k as f64).sin())
        .collect();
    let p1: Vec<f64> = (0..120).map(|k| k as f64 / 119.0).collect();
    let b1: Vec<f64> = p1
        .iter()
        .enumerate()
        .map(|(k, p)| p + 0.01 * (3.0 * p).sin() + 1e-4 * (777.0 * k as f64).sin())
        .collect();
    let s1: Vec<f64> = p1
        .iter()
        .enumerate()
        .map(|(k, p)| p + 0.02 * (11.0 * p).sin() + 2e-4 * (555.0 * k as f64).sin())
        .collect();
    for optimize in [
        json!({"restarts": 3, "seed": 1}),
        json!({"restarts": "auto", "agree": 2, "maxRestarts": 6, "seed": 3}),
    ] {
        let fit = |threads: usize| {
            cascal::cascade::CascadeRequest::from_json(&json!({
                "threads": threads, "optimize": optimize, "stages": [
                    {"input": b0, "target": p0, "kernel": {"type": "se", "variance": 1e-4, "lengthscale": 0.3}},
                    {"input": s1, "reference": b1, "kernel": {"type": "se", "variance": 1e-4, "lengthscale": 0.1}}]}))
            .unwrap()
            .fit()
            .unwrap()
        };
        let serial = fit(1);
        for threads in [2, 3] {
            let par = fit(threads);
            for k in 0..2 {
                let (a, b) = (&par.stages()[k].model, &serial.stages()[k].model);
                assert_eq!(
                    a.report().optimizer,
                    b.report().optimizer,
                    "{optimize} × {threads}, stage {k}"
                );
                assert_eq!(a.log_marginal_likelihood(), b.log_marginal_likelihood());
            }
        }
    }
    let bad = cascal::cascade::CascadeRequest::from_json(&json!({
        "threads": 0, "stages": [{"input": [0.0, 1.0, 2.0], "target": [0.0, 1.0, 2.0]}]}));
    assert_eq!(bad.unwrap_err().to_string(), "threads: expected a whole number from 1 to 256");
}

#[test]
fn a_subsampled_fit_on_several_threads_equals_the_one_thread_fit() {
    // two optimisations in one fit: the subset's starts, then their refinement on all rows;
    // the state-space engine's subset is every 5th row, the dense engine's a random fifth
    let x: Vec<f64> = (0..900).map(|k| k as f64 / 30.0).collect();
    let y: Vec<f64> = x
        .iter()
        .enumerate()
        .map(|(k, t)| (0.7 * t).sin() + 0.05 * (1234.567 * k as f64).sin())
        .collect();
    for (engine, rows, optimize) in [
        ("statespace", 900, json!({"restarts": 2, "seed": 2, "subsample": 200})),
        (
            "statespace",
            900,
            json!({"restarts": "auto", "agree": 2, "maxRestarts": 5, "seed": 9, "subsample": 200}),
        ),
        ("dense", 450, json!({"restarts": 2, "seed": 3, "subsample": 100})),
    ] {
        let (x, y) = (&x[..rows], &y[..rows]);
        let fit = |threads: usize| {
            cascal::gp::FitRequest::from_json(&json!({
                "x": x, "y": y, "kernel": {"type": "matern52", "lengthscale": 2.0},
                "engine": engine, "optimize": optimize, "threads": threads}))
            .unwrap()
            .fit()
            .unwrap()
        };
        let serial = fit(1);
        let report = serial.report().optimizer.clone().unwrap();
        let sub = report.subsample.unwrap();
        assert_eq!((sub.stride, sub.random), (5, engine == "dense"), "{optimize}");
        for threads in [2, 3] {
            let par = fit(threads);
            assert_eq!(par.report().optimizer, serial.report().optimizer, "{optimize} × {threads}");
            assert_eq!(par.log_marginal_likelihood(), serial.log_marginal_likelihood());
        }
    }
}
