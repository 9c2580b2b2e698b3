//! Measurement planning (crate::plan): greedy rank-1 choices against exhaustive refits, the
//! strategies on thesis Case 3 (§3.3.3), spectral planning, the feature-space (Fourier) form
//! against the dense form, plans from a fitted model, and typed errors.

use crate::common;
#[cfg(target_arch = "wasm32")]
use wasm_bindgen_test::wasm_bindgen_test as test;

use cascal::gp::{FitOptions, FixedNoise, GpModel, LearnedNoise, Mean, Noise};
use cascal::kernels::{kernel_matrix, kernel_matrix_symmetric, parse_kernel, Kernel};
use cascal::linalg::{Cholesky, JitterPolicy};
use cascal::plan::{plan_calibration, PlanRequest, PlanResult};
use cascal::spectra::{uncertainty_psd, Covariance, Method, UncertaintyOptions};
use cascal::Points;
use common::{assert_close, lcg};
use faer::linalg::matmul::matmul;
use faer::{Accum, Par};
use serde_json::{json, Value};
use std::f64::consts::PI;

fn plan(v: Value) -> PlanResult {
    plan_calibration(&PlanRequest::from_json(&v).unwrap()).unwrap()
}

fn plan_err(v: Value) -> String {
    match PlanRequest::from_json(&v).and_then(|r| plan_calibration(&r)) {
        Ok(_) => panic!("expected an error for {v}"),
        Err(e) => e.to_string(),
    }
}

fn rows(p: &Points) -> Vec<Vec<f64>> {
    (0..p.len()).map(|i| p.row(i).to_vec()).collect()
}

/// Latent posterior covariance on `grid` after `design` (noise σ² each), by a direct
/// Cholesky of the whole design: the reference the rank-1 updates must reproduce.
fn refit_cov(kernel: &dyn Kernel, s2: f64, design: &[Vec<f64>], grid: &Points) -> Vec<f64> {
    let g = grid.len();
    let mut k = kernel_matrix_symmetric(kernel, grid);
    if !design.is_empty() {
        let d = Points::from_rows(design, "design").unwrap();
        let mut kdd = kernel_matrix_symmetric(kernel, &d);
        for i in 0..d.len() {
            kdd[(i, i)] += s2;
        }
        let chol = Cholesky::new(
            kdd.as_ref(),
            JitterPolicy { initial_relative: 1e-300, growth: 10.0, max_relative: 1e-300 },
            "refit",
        )
        .unwrap();
        let mut v = kernel_matrix(kernel, &d, grid);
        chol.solve_lower_in_place(&mut v);
        matmul(k.as_mut(), Accum::Add, v.transpose(), v.as_ref(), -1.0, Par::Seq);
    }
    (0..g * g).map(|i| 0.5 * (k[(i / g, i % g)] + k[(i % g, i / g)])).collect()
}

#[derive(Clone, Copy)]
enum M {
    Rms,
    Max,
    Total(f64),
    Band(f64, f64, f64),
}

fn metric_of(cov: &[f64], g: usize, s2: f64, m: M) -> f64 {
    let diag = (0..g).map(|i| cov[i * g + i]);
    match m {
        M::Rms => (diag.sum::<f64>() / g as f64).sqrt(),
        M::Max => diag.fold(f64::NEG_INFINITY, f64::max).sqrt(),
        M::Total(dx) | M::Band(dx, ..) => {
            let mut data = cov.to_vec();
            for i in 0..g {
                data[i * g + i] += s2;
            }
            let c = Covariance { m: g, data, noise_variance: s2 };
            let p = uncertainty_psd(&c, &UncertaintyOptions::new(dx, Method::Exact)).unwrap();
            match m {
                M::Band(_, a, b) => {
                    let df = p.freq[1] - p.freq[0];
                    p.freq
                        .iter()
                        .zip(&p.psd)
                        .filter(|(f, _)| **f >= a && **f <= b)
                        .map(|(_, s)| s * df)
                        .sum()
                }
                _ => p.total_power,
            }
        }
    }
}

fn metric_json(m: M, grid: Option<&Points>) -> Value {
    let mut v = match m {
        M::Rms => json!({"type": "rmsStd"}),
        M::Max => json!({"type": "maxStd"}),
        M::Total(_) => json!({"type": "totalPower"}),
        M::Band(_, a, b) => json!({"type": "bandPower", "band": [a, b]}),
    };
    if let Some(g) = grid {
        v["grid"] = json!(rows(g));
        if g.dims() > 1 {
            if let M::Total(dx) | M::Band(dx, ..) = m {
                v["dx"] = json!(dx);
            }
        }
    }
    v
}

/// Greedy's first two choices are the exhaustive best by refit, and its curve equals the
/// refit values of its own design to 1e-10.
fn check_greedy_against_refit(
    kernel: Value,
    s2: f64,
    existing: &[Vec<f64>],
    cand: &Points,
    grid: Option<&Points>,
    m: M,
    what: &str,
) {
    let k = parse_kernel(&kernel).unwrap();
    let noise = json!({"type": "gaussian", "variance": s2, "fixed": true});
    let r = plan(json!({"kernel": kernel, "noise": noise, "existing": existing,
        "candidates": rows(cand), "metric": metric_json(m, grid), "maxPoints": 3, "engine": "dense"}));
    assert_eq!(r.indices.len(), 3, "{what}");
    assert_eq!(r.metric.len(), 4, "{what}");
    let gp = grid.unwrap_or(cand);
    let g = gp.len();
    let mut design: Vec<Vec<f64>> = existing.to_vec();
    let value = |d: &[Vec<f64>]| metric_of(&refit_cov(k.as_ref(), s2, d, gp), g, s2, m);
    assert_close(r.metric[0], value(&design), 1e-10, 0.0, &format!("{what}: metric[0]"));
    for step in 0..2 {
        let mut best = (usize::MAX, f64::INFINITY);
        for c in 0..cand.len() {
            if r.indices[..step].contains(&c) {
                continue;
            }
            let mut d = design.clone();
            d.push(cand.row(c).to_vec());
            let v = value(&d);
            if v < best.1 {
                best = (c, v);
            }
        }
        let pick = r.indices[step];
        design.push(cand.row(pick).to_vec());
        let refit = value(&design);
        assert_close(
            r.metric[step + 1],
            refit,
            1e-10,
            0.0,
            &format!("{what}: metric[{}]", step + 1),
        );
        // the pick is the exhaustive argmin (or ties with it to rounding)
        assert!(
            pick == best.0 || (refit - best.1).abs() <= 1e-12 * best.1.abs(),
            "{what}: step {step} picked {pick} ({refit:e}), exhaustive best {} ({:e})",
            best.0,
            best.1
        );
    }
    design.push(cand.row(r.indices[2]).to_vec());
    assert_close(r.metric[3], value(&design), 1e-10, 0.0, &format!("{what}: metric[3]"));
}

fn line(n: usize, a: f64, b: f64) -> Points {
    Points::from_column((0..n).map(|i| a + (b - a) * i as f64 / (n - 1) as f64).collect(), "x")
        .unwrap()
}

#[test]
fn greedy_is_the_exhaustive_best_in_1d() {
    let kernel = json!({"type": "se", "variance": 1.0, "lengthscale": 0.08});
    let cand = line(48, 0.0, 1.0);
    let dx = 1.0 / 47.0;
    let existing = vec![vec![0.11], vec![0.17], vec![0.62]];
    for m in [M::Rms, M::Max, M::Total(dx), M::Band(dx, 2.0, 6.0)] {
        let what = match m {
            M::Rms => "1-D rmsStd",
            M::Max => "1-D maxStd",
            M::Total(_) => "1-D totalPower",
            M::Band(..) => "1-D bandPower",
        };
        check_greedy_against_refit(kernel.clone(), 1e-4, &existing, &cand, None, m, what);
    }
    // a separate evaluation grid, finer than the candidates
    let grid = line(101, 0.0, 1.0);
    check_greedy_against_refit(
        kernel,
        1e-4,
        &existing,
        &cand,
        Some(&grid),
        M::Total(0.01),
        "1-D grid",
    );
}

fn orientation_grid(side: usize) -> Points {
    let step = 2.0 * PI / side as f64;
    let mut rows = Vec::new();
    for i in 0..side {
        for j in 0..side {
            rows.push(vec![i as f64 * step, j as f64 * step]);
        }
    }
    Points::from_rows(&rows, "grid").unwrap()
}

fn ptb_kernel() -> Value {
    json!({"type": "periodic", "dims": [0, 1], "period": 2.0 * PI, "lengthscale": [1.2, 0.9], "variance": 1e-4, "fixed": ["period"]})
}

#[test]
fn greedy_is_the_exhaustive_best_in_2d() {
    let cand = orientation_grid(7);
    let existing = vec![vec![0.3, 0.2], vec![1.0, 4.1], vec![3.9, 2.2], vec![5.0, 5.5]];
    // the spectral metrics along a path through the orientations (θ_z = t, θ_x = 2t)
    let n = 40;
    let dt = 2.0 * PI / n as f64;
    let path = Points::from_rows(
        &(0..n)
            .map(|i| vec![i as f64 * dt, (2.0 * i as f64 * dt) % (2.0 * PI)])
            .collect::<Vec<_>>(),
        "path",
    )
    .unwrap();
    for (m, grid, what) in [
        (M::Rms, None, "2-D rmsStd"),
        (M::Max, None, "2-D maxStd"),
        (M::Total(dt), Some(&path), "2-D totalPower"),
        (M::Band(dt, 0.0, 0.5), Some(&path), "2-D bandPower"),
    ] {
        check_greedy_against_refit(ptb_kernel(), 1e-6, &existing, &cand, grid, m, what);
    }
}

#[test]
fn feature_space_plan_equals_the_dense_plan() {
    let cand = orientation_grid(12);
    let existing = json!([[0.3, 0.2], [1.0, 4.1], [3.9, 2.2], [5.0, 5.5], [2.0, 2.0]]);
    let n = 48;
    let dt = 2.0 * PI / n as f64;
    let path: Vec<Vec<f64>> =
        (0..n).map(|i| vec![i as f64 * dt, 1.0 + 0.5 * (i as f64 * dt).sin()]).collect();
    for metric in [
        json!({"type": "rmsStd"}),
        json!({"type": "maxStd"}),
        json!({"type": "totalPower", "grid": path, "dx": dt}),
        json!({"type": "bandPower", "grid": path, "dx": dt, "band": [0.0, 0.4]}),
    ] {
        let base = json!({"kernel": ptb_kernel(), "noise": {"type": "gaussian", "variance": 1e-6, "fixed": true},
            "existing": existing, "candidates": rows(&cand), "metric": metric, "maxPoints": 8});
        let mut d = base.clone();
        d["engine"] = json!("dense");
        let mut f = base.clone();
        f["engine"] = json!("fourier");
        let (d, f) = (plan(d), plan(f));
        assert_eq!(d.engine, "dense");
        assert_eq!(f.engine, "fourier");
        assert!(f.features.unwrap() > 0);
        assert_eq!(d.indices, f.indices, "{metric}: same picks");
        for (k, (a, b)) in d.metric.iter().zip(&f.metric).enumerate() {
            assert_close(*a, *b, 1e-8, 0.0, &format!("{metric}: metric[{k}] dense vs fourier"));
        }
    }
    // auto takes the feature form here: fewer basis columns than 144 candidates? report it
    let auto = plan(
        json!({"kernel": ptb_kernel(), "noise": {"type": "gaussian", "variance": 1e-6, "fixed": true},
        "existing": existing, "candidates": rows(&orientation_grid(30)), "metric": {"type": "rmsStd"}, "maxPoints": 2}),
    );
    assert_eq!(auto.engine, "fourier", "auto picks the feature form for 900 candidates");
}

#[test]
fn pruned_max_std_greedy_picks_the_exhaustive_best_at_every_step() {
    // maxStd on a feature form scores only the candidates whose certified bounds could win
    // (crate::plan module docs). Every pick must be the best of all candidates by refit: the
    // smallest max variance, and among the ties (1e-12) the largest variance removed. With a
    // plateau of prior variance (every candidate ties) and with separated maxima.
    let kernel = json!({"type": "se", "variance": 1e-4, "lengthscale": 0.05});
    let k = parse_kernel(&kernel).unwrap();
    let s2 = 1e-8;
    let x = line(300, 0.0, 1.0);
    let g = x.len();
    for existing in [vec![0.05, 0.1, 0.12], vec![0.03, 0.2, 0.33, 0.5, 0.71, 0.86, 0.97]] {
        let r = plan(
            json!({"kernel": kernel, "noise": {"type": "gaussian", "variance": s2, "fixed": true},
            "existing": existing, "candidates": x.data(), "metric": {"type": "maxStd"}, "maxPoints": 30}),
        );
        assert_eq!(r.engine, "lowRank");
        let mut design: Vec<Vec<f64>> = existing.iter().map(|v| vec![*v]).collect();
        for (step, &pick) in r.indices.iter().enumerate() {
            let cov = refit_cov(k.as_ref(), s2, &design, &x);
            let after = |j: usize| {
                let den = cov[j * g + j] + s2;
                let m = (0..g)
                    .map(|i| cov[i * g + i] - cov[i * g + j].powi(2) / den)
                    .fold(f64::NEG_INFINITY, f64::max);
                let removed: f64 = (0..g).map(|i| cov[i * g + j].powi(2) / den).sum();
                (m, removed)
            };
            let scores: Vec<(f64, f64)> = (0..g).map(after).collect();
            let free = |j: &usize| !r.indices[..step].contains(j);
            let top = (0..g).filter(free).map(|j| scores[j].0).fold(f64::INFINITY, f64::min);
            let what = format!("existing {existing:?}, step {step}, pick {pick}");
            assert!(
                scores[pick].0 <= top * (1.0 + 1e-10),
                "{what}: {:e} vs best {top:e}",
                scores[pick].0
            );
            let best_removed = (0..g)
                .filter(free)
                .filter(|&j| scores[j].0 <= top * (1.0 + 1e-12))
                .map(|j| scores[j].1)
                .fold(0.0, f64::max);
            assert!(
                scores[pick].1 >= best_removed * (1.0 - 1e-9),
                "{what}: removed {:e} vs best of the ties {best_removed:e}",
                scores[pick].1
            );
            assert_close(r.metric[step], cov_max(&cov, g).sqrt(), 1e-9, 0.0, &what);
            design.push(x.row(pick).to_vec());
        }
    }
}

fn cov_max(cov: &[f64], g: usize) -> f64 {
    (0..g).map(|i| cov[i * g + i]).fold(f64::NEG_INFINITY, f64::max)
}

// ---------------------------------------------------------------- thesis Case 3 (§3.3.3)

const SF2: f64 = 1e-4;
const ELL: f64 = 5e-2;
const SN2: f64 = 1e-8;
const MG: usize = 1000;
const DX: f64 = 1e-3;

fn case3_kernel() -> Value {
    json!({"type": "se", "variance": SF2, "lengthscale": ELL})
}

fn case3_grid() -> Points {
    Points::from_column((0..MG).map(|k| k as f64 * DX).collect(), "grid").unwrap()
}

fn case3_request(existing: &[f64], metric: Value, max_points: usize, strategy: &str) -> Value {
    let g = case3_grid();
    let mut v = json!({"kernel": case3_kernel(), "noise": {"type": "gaussian", "variance": SN2, "fixed": true},
        "candidates": g.data(), "metric": metric, "maxPoints": max_points, "strategy": strategy});
    if !existing.is_empty() {
        v["existing"] = json!(existing);
    }
    v
}

fn case3_model(x: Vec<f64>) -> GpModel {
    let y = vec![0.0; x.len()];
    let noise = Noise {
        fixed: FixedNoise::None,
        learned: Some(LearnedNoise {
            variance: SN2,
            bounds: (1e-12, 1.0),
            fixed: true,
            unset_bounds: false,
        }),
    };
    GpModel::fit(
        Points::from_column(x, "x").unwrap(),
        y,
        parse_kernel(&case3_kernel()).unwrap(),
        Mean::Zero,
        noise,
        &FitOptions { optimize: None, ..FitOptions::default() },
    )
    .unwrap()
}

/// P_t of the noisy uncertainty on the Case 3 grid for a design, as tests/it/spectra.rs computes
/// it (Covariance::from_model with σn²I, exact PSD).
fn case3_pt(x: Vec<f64>) -> f64 {
    let c = Covariance::from_model(&case3_model(x), &case3_grid(), true).unwrap();
    uncertainty_psd(&c, &UncertaintyOptions::new(DX, Method::Exact)).unwrap().total_power
}

#[test]
fn case3_total_power_table_by_equidistant_and_random_plans() {
    let g = case3_grid();
    let eq = plan(case3_request(&[], json!({"type": "totalPower"}), 100, "equidistant"));
    assert_eq!(eq.metric.len(), 101);
    assert_close(eq.metric[0], SF2 + SN2, 1e-9, 0.0, "P_t at N = 0 (prior + noise)");
    let mut prev = eq.metric[0];
    for n in [10usize, 20, 50, 100] {
        // the N-point equidistant design: linspace over the grid span, nearest grid points
        let x: Vec<f64> = (0..n)
            .map(|i| g.row(((i as f64 / (n - 1) as f64) * 999.0).round() as usize)[0])
            .collect();
        assert_close(eq.metric[n], case3_pt(x), 1e-9, 0.0, &format!("equidistant P_t at N = {n}"));
        assert!(
            eq.metric[n] < prev && eq.metric[n] > SN2 && eq.metric[n] < SF2,
            "σn² < P_t < σ_f², falling"
        );
        prev = eq.metric[n];
    }
    assert_eq!(eq.indices.len(), 100);
    assert!(eq.metric[100] < 3.0 * SN2, "P_t approaches σn² by N = 100: {}", eq.metric[100]);
    // random designs: the curve follows the drawing order, checked against refits; the mean
    // over seeds is above the equidistant P_t at every N of the table (thesis Fig. 3.10)
    let seeds = 20;
    let mut mean = [0.0; 4];
    for seed in 0..seeds {
        let mut req = case3_request(&[], json!({"type": "totalPower"}), 100, "random");
        req["seed"] = json!(seed);
        let r = plan(req);
        assert_eq!(r.metric.len(), 101);
        for (k, n) in [10usize, 20, 50, 100].into_iter().enumerate() {
            if seed < 2 {
                let x: Vec<f64> = r.indices[..n].iter().map(|&i| g.row(i)[0]).collect();
                assert_close(
                    r.metric[n],
                    case3_pt(x),
                    1e-9,
                    0.0,
                    &format!("random P_t at N = {n}"),
                );
            }
            mean[k] += r.metric[n] / seeds as f64;
        }
    }
    for (k, n) in [10usize, 20, 50, 100].into_iter().enumerate() {
        println!(
            "N = {n}: P_t equidistant {:.4e}, random (mean of {seeds}) {:.4e}",
            eq.metric[n], mean[k]
        );
        assert!(
            eq.metric[n] < mean[k],
            "equidistant {} < random {} at N = {n}",
            eq.metric[n],
            mean[k]
        );
    }
}

#[test]
fn case3_greedy_beats_equidistant_beats_random_for_rms_std() {
    // a clustered existing design: five points in [0.05, 0.15]
    let existing = [0.05, 0.07, 0.1, 0.12, 0.15];
    let n = 20;
    let metric = json!({"type": "rmsStd"});
    let greedy = plan(case3_request(&existing, metric.clone(), n, "greedy"));
    let eq = plan(case3_request(&existing, metric.clone(), n, "equidistant"));
    let mut random = vec![0.0; n + 1];
    let seeds = 24;
    for seed in 0..seeds {
        let mut req = case3_request(&existing, metric.clone(), n, "random");
        req["seed"] = json!(seed);
        let r = plan(req);
        for (acc, v) in random.iter_mut().zip(&r.metric) {
            *acc += v / seeds as f64;
        }
    }
    assert_close(greedy.metric[0], eq.metric[0], 1e-12, 0.0, "same start");
    for (k, rk) in random.iter().enumerate().take(n + 1).skip(1) {
        println!(
            "N = {k}: rmsStd greedy {:.4e}, equidistant {:.4e}, random {rk:.4e}",
            greedy.metric[k], eq.metric[k]
        );
        assert!(greedy.metric[k] <= eq.metric[k], "greedy ≤ equidistant at N = {k}");
    }
    // with few points the linspace design spends its end points next to the cluster and at
    // the edge; from N = 12 on it is below the random mean
    for k in [12, 16, 20] {
        assert!(eq.metric[k] < random[k], "equidistant < random mean at N = {k}");
    }
    // greedy's curve is the refit value of its design
    let k = parse_kernel(&case3_kernel()).unwrap();
    let mut d: Vec<Vec<f64>> = existing.iter().map(|v| vec![*v]).collect();
    d.extend(rows(&greedy.points));
    let refit = metric_of(&refit_cov(k.as_ref(), SN2, &d, &case3_grid()), MG, SN2, M::Rms);
    assert_close(greedy.metric[n], refit, 1e-8, 0.0, "greedy rmsStd after 20 points vs refit");
}

#[test]
fn band_power_planning_lowers_the_band_more_than_total_power_planning() {
    let band = [0.0, 4.0];
    let n = 6;
    let existing = [0.3, 0.32];
    let by_band =
        plan(case3_request(&existing, json!({"type": "bandPower", "band": band}), n, "greedy"));
    let by_total = plan(case3_request(&existing, json!({"type": "totalPower"}), n, "greedy"));
    let k = parse_kernel(&case3_kernel()).unwrap();
    let band_of = |r: &PlanResult| {
        let mut d: Vec<Vec<f64>> = existing.iter().map(|v| vec![*v]).collect();
        d.extend(rows(&r.points));
        metric_of(
            &refit_cov(k.as_ref(), SN2, &d, &case3_grid()),
            MG,
            SN2,
            M::Band(DX, band[0], band[1]),
        )
    };
    let (a, b) = (band_of(&by_band), band_of(&by_total));
    assert_close(a, by_band.metric[n], 1e-9, 0.0, "bandPower curve vs refit");
    println!("in-band power after {n} points: bandPower plan {a:.4e}, totalPower plan {b:.4e}");
    assert!(a < b, "bandPower plan {a} < totalPower plan {b} in band");
}

#[test]
fn a_target_stops_the_plan_and_reports_n() {
    let r = plan(json!({"kernel": {"type": "se", "variance": 1.0, "lengthscale": 0.1},
        "noise": {"type": "gaussian", "variance": 1e-4, "fixed": true},
        "candidates": line(60, 0.0, 1.0).data(), "metric": {"type": "maxStd"}, "target": 0.2, "maxPoints": 40}));
    let n = r.n.expect("reached");
    assert!(r.reached);
    assert_eq!(r.indices.len(), n);
    assert_eq!(r.metric.len(), n + 1);
    assert!(r.metric[n] <= 0.2 && r.metric[n - 1] > 0.2);
    assert!(r.hyperparameters_fixed && r.note.contains("fixed"));
    let j = r.to_json();
    assert_eq!(j["metricType"], "maxStd");
    assert_eq!(j["strategy"], "greedy");
    assert_eq!(j["points"].as_array().unwrap().len(), n);
    assert_eq!(j["hyperparametersFixed"], true);
    // unreachable target: all points, reached false, n null
    let r = plan(json!({"kernel": {"type": "se", "variance": 1.0, "lengthscale": 0.1},
        "noise": {"type": "gaussian", "variance": 1e-4, "fixed": true},
        "candidates": line(20, 0.0, 1.0).data(), "metric": {"type": "rmsStd"}, "target": 1e-9, "maxPoints": 5}));
    assert!(!r.reached && r.n.is_none() && r.indices.len() == 5);
}

#[test]
fn plan_from_a_fitted_model_equals_the_spec_plan() {
    let x: Vec<f64> = lcg(7, 6).into_iter().map(|v| 0.4 * v).collect();
    let y: Vec<f64> = x.iter().map(|v| (7.0 * v).sin()).collect();
    let model = GpModel::fit(
        Points::from_column(x.clone(), "x").unwrap(),
        y,
        parse_kernel(&json!({"type": "matern52", "variance": 0.5, "lengthscale": 0.15})).unwrap(),
        Mean::Zero,
        Noise::gaussian(1e-3),
        &FitOptions { optimize: None, ..FitOptions::default() },
    )
    .unwrap();
    let request = json!({"candidates": line(50, 0.0, 1.0).data(), "metric": {"type": "totalPower"}, "maxPoints": 5});
    let a = plan_calibration(&PlanRequest::from_model_json(&model, &request).unwrap()).unwrap();
    let mut spec = request.clone();
    spec["kernel"] = model.kernel().to_spec();
    spec["noise"] = json!({"type": "gaussian", "variance": 1e-3, "fixed": true});
    spec["existing"] = json!(x);
    let b = plan(spec);
    assert_eq!(a.indices, b.indices);
    for (u, v) in a.metric.iter().zip(&b.metric) {
        assert_close(*u, *v, 1e-10, 0.0, "model vs spec");
    }
    assert_close(a.noise_variance, 1e-3, 1e-12, 0.0, "σ² of added points");
    // prior fields are refused on a model plan
    let mut bad = request.clone();
    bad["kernel"] = json!({"type": "se"});
    let e = PlanRequest::from_model_json(&model, &bad).unwrap_err();
    assert_eq!(e.field_path(), "kernel");
}

#[test]
fn bad_input_names_the_field() {
    let ok = || {
        json!({"kernel": {"type": "se", "variance": 1.0, "lengthscale": 0.1},
            "noise": {"type": "gaussian", "variance": 1e-4, "fixed": true},
            "candidates": [0.0, 0.25, 0.5, 0.75, 1.0], "metric": {"type": "totalPower"}, "maxPoints": 2})
    };
    plan(ok());
    type Edit = Box<dyn Fn(&mut Value)>;
    let cases: Vec<(Edit, &str)> = vec![
        (
            Box::new(|v| {
                v.as_object_mut().unwrap().remove("candidates");
            }),
            "candidates",
        ),
        (Box::new(|v| v["candidates"] = json!([0.0, null, 1.0])), "candidates[1]"),
        (Box::new(|v| v["candidates"] = json!([0.0, f64::NAN])), "candidates[1]"),
        (Box::new(|v| v["candidates"] = json!([])), "candidates"),
        (Box::new(|v| v["maxPoints"] = json!(0)), "maxPoints"),
        (Box::new(|v| v["maxPoints"] = json!(1.5)), "maxPoints"),
        (
            Box::new(|v| {
                v.as_object_mut().unwrap().remove("maxPoints");
            }),
            "maxPoints",
        ),
        (
            Box::new(|v| v["metric"] = json!({"type": "bandPower", "band": [3.0, 1.0]})),
            "metric.band",
        ),
        (Box::new(|v| v["metric"] = json!({"type": "bandPower"})), "metric.band"),
        (
            Box::new(|v| v["metric"] = json!({"type": "bandPower", "band": [100.0, 200.0]})),
            "metric.band",
        ),
        (Box::new(|v| v["metric"] = json!({"type": "rmsStd", "band": [0.0, 1.0]})), "metric.band"),
        (Box::new(|v| v["metric"] = json!({"type": "variance"})), "metric.type"),
        (
            Box::new(|v| v["metric"] = json!({"type": "totalPower", "method": "montecarlo"})),
            "metric.method",
        ),
        (
            Box::new(|v| v["metric"] = json!({"type": "totalPower", "window": "blackman-x"})),
            "metric.window",
        ),
        (Box::new(|v| v["metric"] = json!({"type": "rmsStd", "dx": 0.1})), "metric.dx"),
        (Box::new(|v| v["candidates"] = json!([0.0, 0.3, 0.4, 1.0])), "candidates[1]"),
        (
            Box::new(|v| {
                v["metric"] = json!({"type": "totalPower", "grid": [[0.0, 1.0], [0.5, 1.0]]})
            }),
            "metric.grid",
        ),
        (Box::new(|v| v["strategy"] = json!("best")), "strategy"),
        (Box::new(|v| v["seed"] = json!(3)), "seed"),
        (Box::new(|v| v["target"] = json!(-1.0)), "target"),
        (Box::new(|v| v["engine"] = json!("fourier")), "engine"),
        (Box::new(|v| v["existing"] = json!([[0.1, 0.2]])), "candidates"),
        (Box::new(|v| v["existingTargets"] = json!([1.0])), "existingTargets"),
        (Box::new(|v| v["candidate"] = json!([1.0])), "candidate"),
        (
            Box::new(|v| v["kernel"] = json!({"type": "se", "lengthscale": -1.0})),
            "kernel.lengthscale",
        ),
    ];
    for (edit, field) in cases {
        let mut v = ok();
        edit(&mut v);
        let msg = plan_err(v.clone());
        assert!(msg.starts_with(field), "{v}: expected an error on {field}, got {msg}");
    }
    // 2-D candidates with a spectral metric need a path spacing
    let msg = plan_err(
        json!({"kernel": ptb_kernel(), "noise": {"type": "gaussian", "variance": 1e-6, "fixed": true},
        "candidates": rows(&orientation_grid(4)), "metric": {"type": "totalPower"}, "maxPoints": 2}),
    );
    assert!(msg.starts_with("candidates"), "{msg}");
}

// ---------------------------------------------------------------- error-budget requirement

mod requirement {
    #[cfg(target_arch = "wasm32")]
    use wasm_bindgen_test::wasm_bindgen_test as test;

    use super::common::assert_close;
    use cascal::spectra::budget::{band_variance, error_budget, BudgetSpec};
    use cascal::spectra::{kernel_psd, BudgetResult, KernelPsdOptions};
    use cascal::Points;
    use serde_json::{json, Value};
    use std::f64::consts::PI;

    fn budget(v: Value) -> BudgetResult {
        error_budget(&BudgetSpec::from_json(&v).unwrap()).unwrap()
    }

    /// P = 1, C = ω_c/s: T = ω_c/(s + ω_c), |T|² = f_c²/(f² + f_c²), |S|² = f²/(f² + f_c²).
    fn loop_spec(sources: Value, requirement: Value) -> Value {
        let wc = 2.0 * PI * 50.0;
        let freq: Vec<f64> = (1..=40000).map(|k| k as f64 * 0.05).collect();
        json!({"freq": freq, "plant": {"num": [1.0], "den": [1.0]},
            "controller": {"num": [wc], "den": [1.0, 0.0]}, "sources": sources, "requirement": requirement})
    }

    #[test]
    fn rms_requirement_band_integral_and_shrink_factor() {
        let (s0, s1, fc, fa, f2): (f64, f64, f64, f64, f64) = (2e-6, 5e-9, 50.0, 0.05, 120.0);
        let sources = json!([
            {"name": "sensor", "at": "sensor", "psd": {"white": s0}},
            {"name": "floor", "at": "output", "psd": {"white": s1}},
        ]);
        let required = 1.2e-2;
        let r = budget(loop_spec(sources.clone(), json!({"rms": required, "band": [fa, f2]})));
        let q = r.requirement.as_ref().unwrap();
        // ∫ S₀ f_c²/(f²+f_c²) df = S₀ f_c atan(f/f_c); ∫ S₁ f²/(f²+f_c²) df = S₁(f − f_c atan(f/f_c))
        let at = (f2 / fc).atan() - (fa / fc).atan();
        let v0 = s0 * fc * at;
        let v1 = s1 * ((f2 - fa) - fc * at);
        assert_close(q.achieved, (v0 + v1).sqrt(), 1e-6, 0.0, "rms in band");
        assert_eq!(q.unit, "rms");
        assert_eq!(q.pass, (v0 + v1).sqrt() <= required);
        assert_close(q.margin, required - q.achieved, 1e-12, 0.0, "margin");
        assert_close(
            q.sources[0].share,
            v0 / (required * required),
            1e-6,
            0.0,
            "share of the allowed variance",
        );
        // the shrink factor makes the total meet the requirement exactly
        let s = q.sources[0].shrink.unwrap();
        let shrunk = json!([
            {"name": "sensor", "at": "sensor", "psd": {"white": s0 / s}},
            {"name": "floor", "at": "output", "psd": {"white": s1}},
        ]);
        let r2 = budget(loop_spec(shrunk, json!({"rms": required, "band": [fa, f2]})));
        assert_close(
            r2.requirement.unwrap().achieved,
            required,
            1e-12,
            0.0,
            "total(shrunk) = requirement",
        );
        // a source whose removal cannot pass has no shrink factor
        // variance v1 + v0/2: the sensor must halve; the floor alone cannot make it pass
        let tight =
            budget(loop_spec(sources, json!({"variance": v1 + 0.5 * v0, "band": [fa, f2]})));
        let q = tight.requirement.unwrap();
        assert!(!q.pass && q.sources[1].shrink.is_none());
        assert_close(q.sources[0].shrink.unwrap(), 2.0, 1e-5, 0.0, "sensor shrink 2");
        assert_close(q.margin, -0.5 * v0, 1e-5, 0.0, "variance margin");
    }

    #[test]
    fn psd_mask_requirement_worst_frequency_and_shrink() {
        let s0 = 2e-6;
        let sources = json!([
            {"name": "sensor", "at": "sensor", "psd": {"white": s0}},
            {"name": "disturbance", "at": "output", "psd": {"freq": [0.0, 2000.0], "psd": [1e-7, 1e-7]}},
        ]);
        let mask = json!({"psdMask": {"freq": [0.0, 2000.0], "psd": [1.5e-6, 1.5e-6]}, "band": [9.99, 200.0]});
        let r = budget(loop_spec(sources, mask));
        let q = r.requirement.as_ref().unwrap();
        // e_t PSD = S₀|T|² + 1e-7|S|², largest at the lowest frequency of the band
        let f = 10.0f64;
        let t2 = 2500.0 / (f * f + 2500.0);
        let et = s0 * t2 + 1e-7 * (1.0 - t2);
        assert_close(q.worst_frequency.unwrap(), 10.0, 1e-12, 0.0, "worst frequency");
        assert_close(q.margin, 1.5e-6 - et, 1e-9, 0.0, "mask margin");
        assert!(!q.pass);
        let s = q.sources[0].shrink.unwrap();
        // at 10 Hz: S₀|T|²/s + 1e-7|S|² = mask
        assert_close(
            s,
            s0 * t2 / (1.5e-6 - 1e-7 * (1.0 - t2)),
            1e-9,
            0.0,
            "shrink solves the mask at the worst bin",
        );
    }

    #[test]
    fn periodic_kernel_sources_count_their_lines() {
        let (speed, period, var) = (10.0, 1.0, 1e-6);
        let kernel =
            json!({"type": "periodic", "period": period, "lengthscale": 1.0, "variance": var});
        let r = budget(loop_spec(
            json!([{"name": "encoder", "at": "sensor", "psd": {"kernel": kernel, "speed": speed}}]),
            json!({"variance": 1e-7, "band": [15.0, 45.0]}),
        ));
        let s = kernel_psd(
            &kernel,
            &Points::from_column(vec![0.5], "f").unwrap(),
            &KernelPsdOptions { one_sided: true, dx: None },
        )
        .unwrap();
        // knowledge error e_k = ε: all the lines inside the grid (f = v j/p ≤ 2000 Hz)
        // (the offset, j = 0, is below the grid's 0.05 Hz and left out with a warning)
        let lines: Vec<(f64, f64)> = s
            .lines
            .iter()
            .map(|l| (l.freq[0] * speed, l.power))
            .filter(|(f, _)| *f >= 0.05 && *f <= 2000.0)
            .collect();
        let expect_k: f64 = lines.iter().map(|l| l.1).sum();
        assert_close(
            r.knowledge.variance,
            expect_k,
            1e-12,
            0.0,
            "lines sum to the variance in e_k",
        );
        let dc = s.lines.iter().filter(|l| l.freq[0] == 0.0).map(|l| l.power).sum::<f64>();
        assert_close(expect_k + dc, var, 1e-9, 0.0, "lines with the offset sum to σ²");
        assert!(r.warnings.iter().any(|w| w.contains("outside")));
        // e_t: each line through |T(i2πf)|²
        let t2 = |f: f64| 2500.0 / (f * f + 2500.0);
        let expect_t: f64 = lines.iter().map(|(f, p)| t2(*f) * p).sum();
        assert_close(r.total.variance, expect_t, 1e-9, 0.0, "e_t lines");
        // band [15, 45] Hz holds the lines at 20, 30, 40 Hz only
        let in_band: f64 =
            lines.iter().filter(|(f, _)| *f >= 15.0 && *f <= 45.0).map(|(f, p)| t2(*f) * p).sum();
        let q = r.requirement.unwrap();
        assert_close(q.achieved, in_band, 1e-9, 0.0, "band variance counts lines");
        assert_close(
            band_variance(&r.freq, &r.total.psd, &r.total.lines, [15.0, 45.0]),
            in_band,
            1e-9,
            0.0,
            "band_variance",
        );
        assert!(r.warnings.iter().any(|w| w.contains("lines")));
    }

    #[test]
    fn uncertainty_psd_as_a_source_and_bad_requirements() {
        // a cascade/GP uncertainty PSD handed over as {freq, psd}
        let f: Vec<f64> = (0..=100).map(|k| k as f64 * 20.0).collect();
        let p: Vec<f64> = f.iter().map(|x| 1e-8 * (-x / 300.0f64).exp()).collect();
        let r = budget(loop_spec(
            json!([{"name": "calibration", "at": "sensor", "psd": {"freq": f, "psd": p}}]),
            json!({"rms": 1.0}),
        ));
        assert!(r.requirement.unwrap().pass);
        for (req, field) in [
            (json!({"rms": -1.0}), "requirement.rms"),
            (json!({"rms": 1.0, "variance": 1.0}), "requirement"),
            (json!({}), "requirement"),
            (json!({"rms": 1.0, "band": [5.0, 1.0]}), "requirement.band"),
            (json!({"rms": 1.0, "band": [5000.0, 6000.0]}), "requirement.band"),
            (json!({"psdMask": {"freq": [0.0, 1.0], "psd": [1.0]}}), "requirement.psdMask.psd"),
            (json!({"rms": 1.0, "limit": 2}), "requirement.limit"),
        ] {
            let e = BudgetSpec::from_json(&loop_spec(
                json!([{"name": "s", "at": "sensor", "psd": {"white": 1e-9}}]),
                req.clone(),
            ))
            .unwrap_err();
            assert!(e.to_string().starts_with(field), "{req}: {e}");
        }
    }
}

// ---------------------------------------------------------------- CLI

#[test]
fn case22_design_hooks_extend_d2_and_plan_from_its_stage_0() {
    // tests/bench/plan_case22.rs: a run's D2 extended at chosen positions, planned from the
    // run's fitted stage-0 model (thesis §2.5 Case 2.2)
    use cascal::simulate::{fit_stage0, run_seed, simulate_case2, Case, FitEffort};
    let data = simulate_case2(Case::C22, 7, 0, 100).unwrap();
    let model = fit_stage0(&data, FitEffort::default(), run_seed(7, 0)).unwrap();
    assert_eq!(model.train_x().len(), 64);
    let r = plan_calibration(
        &PlanRequest::from_model_json(
            &model,
            &json!({"candidates": data.d1_y2, "metric": {"type": "rmsStd"}, "maxPoints": 8}),
        )
        .unwrap(),
    )
    .unwrap();
    assert_eq!(r.indices.len(), 8);
    let ys: Vec<f64> = r.indices.iter().map(|&i| i as f64 / 99.0).collect();
    let more = data.with_d2_points(&ys, 1e-8, 3).unwrap();
    assert_eq!(more.d2_y2.len(), 72);
    assert_eq!(&more.d2_y2[..64], &data.d2_y2[..]);
    for (k, &y) in ys.iter().enumerate() {
        assert!((more.d2_y2[64 + k] - data.g2.eval(y)).abs() < 1e-3);
        assert!((more.d2_y3[64 + k] - y).abs() < 1e-3);
    }
    // the planned positions fill the gaps (indices 0–7, 40–59, 92–99 were removed)
    let in_gap = r.indices.iter().filter(|&&i| i <= 7 || (40..=59).contains(&i) || i >= 92).count();
    assert!(in_gap >= 6, "{in_gap} of 8 planned points in the gaps: {:?}", r.indices);
}
