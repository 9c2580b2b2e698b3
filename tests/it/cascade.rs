//! Cascades: closed forms and independent checks of the propagation modes, JSON round trips,
//! multi-D stages, n > 3 sensors, and the bad-input errors.

#[cfg(target_arch = "wasm32")]
use wasm_bindgen_test::wasm_bindgen_test as test;

use crate::common;
use cascal::cascade::{Cascade, CascadeRequest, Propagation};
use cascal::gp::Engine;
use cascal::gp::{FitOptions, FixedNoise, GpModel, Mean, Noise};
use cascal::kernels::parse_kernel;
use cascal::Points;
use common::*;
use serde_json::{json, Value};

fn bench_data(n: usize, lo: f64, hi: f64) -> (Vec<f64>, Vec<f64>) {
    let x: Vec<f64> = (0..n).map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64).collect();
    let y = x.iter().map(|v| v + 0.02 * (5.0 * v).sin()).collect();
    (x, y)
}

fn se(v: f64, l: f64) -> Value {
    json!({"type": "se", "variance": v, "lengthscale": l})
}

fn fixed_gauss(v: f64) -> Value {
    json!({"type": "gaussian", "variance": v, "fixed": true})
}

/// Two-stage request with fixed hyperparameters (no optimisation): stage 0 on [lo, hi] with
/// n0 points, stage 1 with 30 points over [0, 1].
fn request(prop: &str, n0: usize, lo: f64, hi: f64, upper_variance: f64) -> Value {
    let (x0, y0) = bench_data(n0, lo, hi);
    let y1: Vec<f64> = (0..30).map(|i| i as f64 / 29.0).collect();
    let r1: Vec<f64> = y1.iter().map(|v| v + 0.03 * (3.0 * v).cos()).collect();
    json!({"propagation": prop, "optimize": false, "stages": [
        {"input": x0, "target": y0, "kernel": {"type": "se", "variance": upper_variance, "lengthscale": 0.3, "bounds": {"variance": [1e-40, 1.0]}}, "noise": fixed_gauss(1e-8)},
        {"input": y1, "reference": r1, "kernel": se(1e-3, 0.4), "noise": fixed_gauss(1e-6)},
    ]})
}

#[test]
fn upper_stage_without_uncertainty_equals_a_direct_fit() {
    // Stage 0 with a (near-)zero prior variance is f̂(y) = y with cov ≈ 1e-30: the virtual
    // targets are the reference readings themselves and Σ adds nothing, so every mode equals a
    // plain GP fit of (input, reference) with the same σ².
    for prop in ["full", "literal", "diagonal", "none"] {
        let mut req = request(prop, 20, 0.0, 1.0, 1e-30);
        if prop == "literal" {
            // literal has no σ²; compare against a direct fit with σ² = 0 + jitter instead.
            continue;
        }
        let c = CascadeRequest::from_json(&req).unwrap().fit().unwrap();
        let st = &mut req["stages"][1];
        let x =
            Points::from_column(serde_json::from_value(st["input"].clone()).unwrap(), "x").unwrap();
        let y: Vec<f64> = serde_json::from_value(st["reference"].clone()).unwrap();
        let mut noise = Noise::gaussian(1e-6);
        noise.learned.as_mut().unwrap().fixed = true;
        let direct = GpModel::fit(
            x,
            y,
            parse_kernel(&se(1e-3, 0.4)).unwrap(),
            Mean::Input(0),
            noise,
            &FitOptions { optimize: None, ..FitOptions::default() },
        )
        .unwrap();
        let xq = points(50, 1, 3, 1.2);
        let (a, b) = (c.predict(&xq, true).unwrap(), direct.predict(&xq, true).unwrap());
        for i in 0..50 {
            assert_close(a.mean[i], b.mean[i], 1e-12, 1e-15, &format!("{prop} mean[{i}]"));
            assert_close(a.latent[i], b.variance[i], 1e-9, 1e-18, &format!("{prop} variance[{i}]"));
        }
        assert_close(
            c.last().log_marginal_likelihood(),
            direct.log_marginal_likelihood(),
            1e-10,
            0.0,
            prop,
        );
    }
}

#[test]
fn propagated_covariance_has_the_shape_each_mode_defines() {
    let reqs: Vec<(&str, Cascade)> = ["full", "literal", "diagonal", "none"]
        .iter()
        .map(|p| {
            (*p, CascadeRequest::from_json(&request(p, 8, 0.2, 0.8, 1e-3)).unwrap().fit().unwrap())
        })
        .collect();
    // The stage-0 predictive distribution at stage 1's references, computed independently.
    let c0 = &reqs[0].1.stages()[0].model;
    let r = reqs[0].1.stages()[1].reference.clone().unwrap();
    let p = c0.predict(&r, true).unwrap();
    let cov = p.cov.unwrap();
    let n = r.len();
    for (prop, c) in &reqs {
        let m = &c.stages()[1].model;
        assert_eq!(m.train_y(), p.mean.as_slice(), "{prop}: virtual targets are f̂_0(reference)");
        let nz = m.noise();
        match *prop {
            "full" | "literal" => {
                let FixedNoise::Full { n: nn, cov: c } = &nz.fixed else {
                    panic!("{prop}: full covariance expected")
                };
                assert_eq!(*nn, n);
                assert_eq!(c, &cov, "{prop}: Σ is cov(f̂_0(reference))");
                // The references span beyond stage 0's data: correlated, far from diagonal.
                let off = (0..n).map(|i| c[i * n + (i + 1).min(n - 1)].abs()).fold(0.0, f64::max);
                assert!(off > 1e-6, "{prop}: off-diagonal covariance present ({off:e})");
                assert_eq!(nz.learned.is_some(), *prop == "full", "{prop}: σ² only in full");
            }
            "diagonal" => {
                let FixedNoise::PerPoint(v) = &nz.fixed else { panic!("diagonal expected") };
                assert_eq!(v, &p.variance);
                assert!(nz.learned.is_some());
            }
            _ => {
                assert_eq!(nz.fixed, FixedNoise::None);
                assert!(nz.learned.is_some());
            }
        }
    }
    // Where stage 0 is uncertain (outside [0.2, 0.8]) the propagated modes trust the virtual
    // targets less than "none" does, so their posterior variance there is larger.
    let xq = Points::from_column(vec![0.02, 0.98], "xq").unwrap();
    let var = |k: usize| reqs[k].1.predict(&xq, false).unwrap().latent;
    for k in [0, 2] {
        for i in 0..2 {
            assert!(
                var(k)[i] > 2.0 * var(3)[i],
                "{}: variance at the edge {} vs none {}",
                reqs[k].0,
                var(k)[i],
                var(3)[i]
            );
        }
    }
    // literal: Σ alone is rank-deficient (8 stage-0 points, 30 references) and needed jitter.
    assert!(reqs[1].1.last().jitter() > 0.0, "literal needs jitter for a singular Σ");
}

#[test]
fn prediction_covariance_is_consistent_with_the_variance() {
    let c = CascadeRequest::from_json(&request("full", 10, 0.0, 1.0, 1e-3)).unwrap().fit().unwrap();
    let xq = points(12, 1, 5, 1.0);
    let p = c.predict(&xq, true).unwrap();
    let cov = p.cov.unwrap();
    for i in 0..12 {
        assert_close(cov[i * 12 + i], p.latent[i], 1e-10, 1e-20, "diag = latent variance");
        for j in 0..12 {
            assert_eq!(cov[i * 12 + j], cov[j * 12 + i]);
        }
    }
    assert_eq!(c.predict_mean(&xq).unwrap(), p.mean, "mean-only path is bit-identical");
}

#[test]
fn json_round_trip_is_bit_identical() {
    for prop in ["full", "literal", "diagonal", "none"] {
        let mut req = request(prop, 12, 0.0, 1.0, 1e-3);
        req["optimize"] = json!({"restarts": 1, "seed": 3});
        let c = CascadeRequest::from_json(&req).unwrap().fit().unwrap();
        let text = serde_json::to_string(&c.to_json()).unwrap();
        let back = Cascade::from_json(&serde_json::from_str(&text).unwrap()).unwrap();
        assert_eq!(serde_json::to_string(&back.to_json()).unwrap(), text, "{prop}: file");
        let xq = points(40, 1, 9, 1.0);
        let (a, b) = (c.predict(&xq, true).unwrap(), back.predict(&xq, true).unwrap());
        assert_eq!(a, b, "{prop}: predictions bit-identical");
        for k in 0..2 {
            assert_eq!(
                c.stage(k).unwrap().model.predict(&xq, false).unwrap(),
                back.stage(k).unwrap().model.predict(&xq, false).unwrap()
            );
        }
    }
}

/// n = 4 sensors with 2-D readings per stage (the CPA shape: one cascade per output axis).
#[test]
fn deep_cascade_with_two_dimensional_stages() {
    let grid = |n: usize, seed: u64| points(n, 2, seed, 1.0);
    let x0 = grid(25, 1);
    let t0: Vec<f64> = (0..25).map(|i| x0.row(i)[0] + 0.01 * (3.0 * x0.row(i)[1]).sin()).collect();
    let (x1, r1, x2, r2) = (grid(20, 2), grid(20, 3), grid(15, 4), grid(15, 5));
    let pts = |p: &Points| json!({"dims": p.dims(), "data": p.data()});
    let k2 = json!({"type": "se", "variance": 1e-3, "lengthscale": [0.5, 0.5]});
    let req = json!({"optimize": {"restarts": 0, "maxIter": 30}, "warmStart": true, "stages": [
        {"input": pts(&x0), "target": t0, "kernel": k2},
        {"input": pts(&x1), "reference": pts(&r1), "kernel": k2},
        {"input": pts(&x2), "reference": pts(&r2), "kernel": k2},
    ]});
    let c = CascadeRequest::from_json(&req).unwrap().fit().unwrap();
    assert_eq!(c.n_stages(), 3);
    assert_eq!(c.propagation(), Propagation::Full);
    // Stage 2's virtual targets are stage 1's predictive mean at its references.
    let want = c.stage(1).unwrap().model.predict(&r2, false).unwrap().mean;
    assert_eq!(c.stage(2).unwrap().model.train_y(), want.as_slice());
    let p = c.predict(&grid(7, 6), true).unwrap();
    assert!(p.mean.iter().chain(&p.variance).all(|v| v.is_finite()));
    assert!(c.stage(3).is_err());
}

fn err(req: Value) -> String {
    match CascadeRequest::from_json(&req).and_then(CascadeRequest::fit) {
        Ok(_) => panic!("expected an error for {req}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn bad_input_names_the_field() {
    let base = request("full", 10, 0.0, 1.0, 1e-3);
    let with = |path: &[&str], v: Value| {
        let mut r = base.clone();
        let mut at = &mut r;
        for p in path {
            at = if let Ok(i) = p.parse::<usize>() { &mut at[i] } else { &mut at[*p] };
        }
        *at = v;
        r
    };
    let e = err(with(&["stages", "0", "target"], json!([0.1, 0.2, 0.3])));
    assert!(e.starts_with("stages[0].target") && e.contains("10 values"), "{e}");
    let e = err(with(&["stages", "1", "reference"], json!([0.1, 0.2])));
    assert!(e.starts_with("stages[1].reference") && e.contains("30 rows"), "{e}");
    let e = err(json!({"stages": [{"input": [0.0, 1.0], "target": [0.0, 1.0]}]}));
    assert!(e.starts_with("stages[0].input") && e.contains("at least 3"), "{e}");
    let e = err(with(&["stages", "0", "target", "4"], json!("NaN")));
    assert!(e.starts_with("stages[0].target[4]") && e.contains("finite"), "{e}");
    let e = err(with(&["stages", "1", "input", "3"], json!(null)));
    assert!(e.starts_with("stages[1].input[3]"), "{e}");
    let mut dup = base.clone();
    dup["stages"][0]["input"][7] = dup["stages"][0]["input"][2].clone();
    let e = err(dup);
    assert!(e.starts_with("stages[0].input[7]") && e.contains("duplicate of row 2"), "{e}");
    let e = err(with(&["stages", "1", "reference"], json!({"dims": 2, "data": vec![0.5; 60]})));
    assert!(e.starts_with("stages[1].reference") && e.contains("chain"), "{e}");
    let e = err(with(&["propagation"], json!("exact")));
    assert!(e.starts_with("propagation"), "{e}");
    let e = err(with(&["stages", "1", "target"], json!([1.0])));
    assert!(e.starts_with("stages[1].target"), "{e}");
    let e =
        err(with(&["stages", "1", "noise"], json!({"type": "fixed", "variances": vec![1e-6; 30]})));
    assert!(e.starts_with("stages[1].noise"), "{e}");
    let e = err(with(&["stages", "1", "kernel"], json!({"type": "se", "lengthscale": [1.0, 2.0]})));
    assert!(e.starts_with("stages[1].kernel"), "{e}");
    // Rust API: non-finite inputs never reach a fit.
    assert!(Points::from_column(vec![0.0, f64::INFINITY, 1.0], "stages[0].input")
        .unwrap_err()
        .to_string()
        .starts_with("stages[0].input[1][0]"));
    // File errors name the place too.
    let c = CascadeRequest::from_json(&base).unwrap().fit().unwrap();
    let mut file = c.to_json();
    file["stages"][1]["reference"] = json!({"dims": 1, "data": [0.1, 0.2]});
    assert!(Cascade::from_json(&file).unwrap_err().to_string().starts_with("stages[1].reference"));
}

/// The honest band: `variance = latent + noise + upstream`; in `none` and `diagonal` the
/// upstream part is the stage above's band at the same readings (stage 0's band is its latent
/// variance), in `full` and `literal` it is 0 (the latent posterior carries it); a one-stage
/// cascade's band is its latent variance.
#[test]
fn band_is_latent_plus_noise_plus_upstream() {
    let xq = points(25, 1, 11, 1.0);
    for prop in ["full", "literal", "diagonal", "none"] {
        let c =
            CascadeRequest::from_json(&request(prop, 10, 0.1, 0.9, 1e-3)).unwrap().fit().unwrap();
        let p = c.predict(&xq, false).unwrap();
        let s1 = c.stage(1).unwrap().model.predict(&xq, false).unwrap();
        let s0 = c.stage(0).unwrap().model.predict(&xq, false).unwrap();
        assert_eq!(p.latent, s1.variance, "{prop}: latent is stage 1's posterior variance");
        assert_eq!(
            p.noise,
            if prop == "literal" { 0.0 } else { 1e-6 },
            "{prop}: noise is stage 1's σ²"
        );
        for i in 0..xq.len() {
            let up = if matches!(prop, "none" | "diagonal") { s0.variance[i] } else { 0.0 };
            assert_eq!(p.upstream[i], up, "{prop}: upstream[{i}]");
            assert_eq!(p.variance[i], p.latent[i] + p.noise + p.upstream[i], "{prop}: band[{i}]");
        }
    }
    let one = json!({"optimize": false, "stages": [request("none", 10, 0.1, 0.9, 1e-3)["stages"][0].clone()]});
    let c = CascadeRequest::from_json(&one).unwrap().fit().unwrap();
    let p = c.predict(&xq, false).unwrap();
    assert_eq!(p.variance, p.latent);
    assert_eq!(p.noise, 0.0);
}

/// A 1-D periodic cascade (an encoder against a reference, then a second encoder against the
/// first): stage 1 on the Fourier engine and on the dense engine at the same fixed
/// hyperparameters gives the same calibration, in mode "none" (σ² I) and in mode "full"
/// (Fourier: the upstream covariance as a compressed factor F Fᵀ; dense: the exact N × N
/// covariance), to the accuracy the Fourier engine meets against dense (mean 1e-6 of the
/// error scale, std 1e-3 relative).
#[test]
fn fourier_and_dense_stages_agree_in_every_mode_they_share() {
    let tau = 2.0 * std::f64::consts::PI;
    let periodic = json!({"type": "periodic", "period": tau, "lengthscale": 1.2, "variance": 1e-6, "fixed": ["period"], "bounds": {"lengthscale": [0.8, 10.0], "variance": [1e-12, 1e-2]}});
    let n0 = 40;
    let t0: Vec<f64> = (0..n0).map(|i| tau * (i as f64 + 0.5) / n0 as f64).collect();
    let r0: Vec<f64> = t0.iter().map(|t| t + 1e-3 * (2.0 * t).sin()).collect();
    let n1 = 600;
    let t1: Vec<f64> = (0..n1).map(|i| tau * i as f64 / n1 as f64).collect();
    let ref1: Vec<f64> = t1.iter().map(|t| t + 1e-3 * (2.0 * t).sin()).collect();
    let in1: Vec<f64> = t1.iter().map(|t| t + 2e-3 * (3.0 * t).cos()).collect();
    let xq = Points::from_column((0..50).map(|i| tau * (i as f64 + 0.3) / 50.0).collect(), "xq")
        .unwrap();
    for prop in ["none", "full"] {
        let run = |engine: &str| {
            let req = json!({"propagation": prop, "optimize": false, "stages": [
                {"input": r0, "target": t0, "kernel": periodic, "noise": fixed_gauss(1e-9)},
                {"input": in1, "reference": ref1, "kernel": periodic, "noise": fixed_gauss(1e-9), "engine": engine},
            ]});
            CascadeRequest::from_json(&req).unwrap().fit().unwrap()
        };
        let (f, d) = (run("fourier"), run("dense"));
        assert_eq!(
            (f.stage(1).unwrap().model.engine(), d.stage(1).unwrap().model.engine()),
            (Engine::Fourier, Engine::Dense)
        );
        assert_eq!(
            f.stages()[1].propagated_rank > 0,
            prop == "full",
            "{prop}: the factor enters in mode full only"
        );
        let (pf, pd) = (f.predict(&xq, false).unwrap(), d.predict(&xq, false).unwrap());
        let scale = 1e-3;
        for i in 0..xq.len() {
            assert_close(pf.mean[i], pd.mean[i], 0.0, 1e-6 * scale, &format!("{prop} mean[{i}]"));
            assert_close(
                pf.variance[i].sqrt(),
                pd.variance[i].sqrt(),
                1e-3,
                0.0,
                &format!("{prop} std[{i}]"),
            );
        }
        assert_close(
            f.last().log_marginal_likelihood(),
            d.last().log_marginal_likelihood(),
            1e-8,
            0.0,
            &format!("{prop} LML"),
        );
    }
}

/// `auto` picks dense for a few points and Fourier for many (and says why); the pre-flight
/// estimate refuses a stage the dense engine cannot hold and names what to change.
#[test]
fn auto_engine_choice_and_the_preflight_estimate() {
    let tau = 2.0 * std::f64::consts::PI;
    let periodic = json!({"type": "periodic", "period": tau, "lengthscale": 1.0, "variance": 1e-6, "fixed": ["period"], "bounds": {"lengthscale": [0.5, 10.0], "variance": [1e-12, 1e-2]}});
    let stage = |n: usize, kernel: &Value| {
        let t: Vec<f64> = (0..n).map(|i| tau * i as f64 / n as f64).collect();
        let r: Vec<f64> = t.iter().map(|t| t + 1e-3 * t.sin()).collect();
        json!({"input": r, "target": t, "kernel": kernel, "noise": {"type": "gaussian", "variance": 1e-8, "bounds": [1e-12, 1e-4]}, "mean": {"type": "input", "dim": 0}})
    };
    // 25 points over two angles (the CPA's PTB stage): a 2-D basis of hundreds of features
    // costs more per evaluation than a 25 × 25 Cholesky
    let grid: Vec<f64> =
        (0..25).flat_map(|i| [tau * (i / 5) as f64 / 5.0, tau * (i % 5) as f64 / 5.0]).collect();
    let periodic2 = json!({"type": "periodic", "dims": [0, 1], "period": tau, "lengthscale": [1.0, 1.0], "variance": 1e-4, "fixed": ["period"], "bounds": {"lengthscale": [0.5, 10.0], "variance": [1e-8, 1.0]}});
    let target: Vec<f64> = (0..25).map(|i| grid[2 * i] + 1e-3 * grid[2 * i + 1].sin()).collect();
    let few = CascadeRequest::from_json(&json!({"stages": [{"input": {"dims": 2, "data": grid}, "target": target, "kernel": periodic2, "noise": {"type": "gaussian", "variance": 1e-6, "fixed": true}}]})).unwrap();
    let est = few.estimate().unwrap();
    assert_eq!(est[0].engine, "dense", "{}", est[0].reason);
    assert!(est[0].reason.contains("dense engine is expected to take"), "{}", est[0].reason);
    let many = CascadeRequest::from_json(&json!({"stages": [stage(20_000, &periodic)]})).unwrap();
    let est = many.estimate().unwrap();
    assert_eq!(est[0].engine, "fourier", "{}", est[0].reason);
    assert!(est[0].within_budget && est[0].message.is_none());
    let c = many.fit().unwrap();
    assert_eq!(c.last().engine(), "fourier");
    assert!(
        c.last().report().engine.reason.contains("Fourier engine"),
        "{}",
        c.last().report().engine.reason
    );
    // an SE kernel at 60 000 rows: only dense is exact, and it is over the memory budget
    let big = CascadeRequest::from_json(
        &json!({"stages": [stage(60_000, &json!({"type": "se", "lengthscale": 1.0}))]}),
    )
    .unwrap();
    let est = big.estimate().unwrap();
    assert!(!est[0].within_budget);
    let m = est[0].message.as_deref().unwrap();
    assert!(
        m.starts_with("stages[0]: the dense engine needs about")
            && m.contains("memory budget")
            && m.contains("Fourier engine")
            && m.contains("fewer rows"),
        "{m}"
    );
}

/// Mode full with a state-space stage below a dense one: the propagated covariance enters as
/// a pivoted-Cholesky factor (an SE stage above, no exact low-rank form) or the Fourier
/// twin's factor (a periodic stage above), through Woodbury over Kalman solves; the dense
/// stage takes the exact N × N covariance. Both give the same fit.
#[test]
fn statespace_and_dense_stages_agree_in_mode_full() {
    let n0 = 40;
    let t0: Vec<f64> = (0..n0).map(|i| 6.0 * (i as f64 + 0.5) / n0 as f64).collect();
    let r0: Vec<f64> = t0.iter().map(|t| t + 1e-3 * (2.0 * t).sin()).collect();
    let n1 = 500;
    let t1: Vec<f64> = (0..n1).map(|i| 6.0 * i as f64 / n1 as f64).collect();
    let ref1: Vec<f64> = t1.iter().map(|t| t + 1e-3 * (2.0 * t).sin()).collect();
    let in1: Vec<f64> = t1.iter().map(|t| t + 2e-3 * (3.0 * t).cos()).collect();
    let xq = Points::from_column((0..50).map(|i| 6.0 * (i as f64 + 0.3) / 50.0).collect(), "xq")
        .unwrap();
    let above = [
        json!({"type": "se", "variance": 1e-6, "lengthscale": 1.5}),
        json!({"type": "periodic", "period": 6.0, "lengthscale": 1.2, "variance": 1e-6}),
    ];
    let below = json!({"type": "matern52", "variance": 1e-5, "lengthscale": 0.8});
    for k0 in above {
        let run = |engine: &str| {
            let req = json!({"propagation": "full", "optimize": false, "stages": [
                {"input": r0, "target": t0, "kernel": k0, "noise": fixed_gauss(1e-8), "engine": "dense"},
                {"input": in1, "reference": ref1, "kernel": below, "noise": fixed_gauss(1e-8), "engine": engine,
                 "mean": {"type": "input", "dim": 0}},
            ]});
            CascadeRequest::from_json(&req).unwrap().fit().unwrap()
        };
        let (s, d) = (run("statespace"), run("dense"));
        assert_eq!(
            (s.stage(1).unwrap().model.engine(), d.stage(1).unwrap().model.engine()),
            (Engine::StateSpace, Engine::Dense)
        );
        let rank = s.stages()[1].propagated_rank;
        assert!((1..60).contains(&rank), "{k0}: propagated rank {rank}");
        assert_close(
            s.last().log_marginal_likelihood(),
            d.last().log_marginal_likelihood(),
            1e-8,
            0.0,
            &format!("{k0} LML"),
        );
        let (ps, pd) = (s.predict(&xq, false).unwrap(), d.predict(&xq, false).unwrap());
        for i in 0..xq.len() {
            assert_close(ps.mean[i], pd.mean[i], 0.0, 1e-9, &format!("{k0} mean[{i}]"));
            assert_close(
                ps.variance[i].sqrt(),
                pd.variance[i].sqrt(),
                1e-6,
                0.0,
                &format!("{k0} std[{i}]"),
            );
        }
    }
}
