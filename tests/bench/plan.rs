//! Benchmark (not a test) of measurement planning (`crate::plan`), native timings, min–max
//! over repeated runs:
//! - 1-D: 2000 candidates (= the evaluation grid) under the thesis Case 3 prior (§3.3.3), 100
//!   greedy points, each metric (the floor for Node/wasm is 1 s);
//! - 2-D: CPA stage 0 (§4.5, PTB vs theodolite) fitted on the 25 simulated points, 80 × 80
//!   candidate orientations, 25 greedy points (floor 5 s in Node/wasm).
//!
//!     cargo bench --bench plan

use cascal::cpa::{cpa_preset, simulate_cpa, CpaOptions};
use cascal::gp::FitRequest;
use cascal::plan::{plan_calibration, PlanRequest, PlanResult};
use serde_json::{json, Value};
use std::f64::consts::PI;
use std::time::Instant;

fn timed(runs: usize, f: &mut dyn FnMut() -> PlanResult) -> (f64, f64, PlanResult) {
    let mut times = Vec::new();
    let mut last = None;
    for _ in 0..runs {
        let t = Instant::now();
        last = Some(f());
        times.push(t.elapsed().as_secs_f64());
    }
    let min = times.iter().cloned().fold(f64::INFINITY, f64::min);
    let max = times.iter().cloned().fold(0.0, f64::max);
    (min, max, last.expect("runs >= 1"))
}

/// A short fingerprint of the picks, to compare the chosen designs across builds.
/// One line of the table: the metric, the time range over `runs`, the engine and the curve.
fn print_row(metric: &Value, runs: usize, (lo, hi): (f64, f64), r: &PlanResult) {
    println!(
        "  {:<10} {lo:.3}–{hi:.3} s  ({} runs; engine {} with {:?} features, metric {:.4e} → {:.4e}; {})",
        metric["type"].as_str().unwrap(),
        runs,
        r.engine,
        r.features,
        r.metric[0],
        r.metric.last().unwrap(),
        picks(r)
    );
}

fn picks(r: &PlanResult) -> String {
    let h = r
        .indices
        .iter()
        .fold(0xcbf2_9ce4_8422_2325u64, |h, &i| (h ^ i as u64).wrapping_mul(0x0100_0000_01b3));
    format!("{} picks, fingerprint {h:016x}", r.indices.len())
}

fn main() {
    let runs = 4;
    let c = 2000;
    let x: Vec<f64> = (0..c).map(|i| i as f64 / (c - 1) as f64).collect();
    let dx = 1.0 / (c - 1) as f64;
    println!("1-D: {c} candidates = grid, SE σ_f = 1e-2, ℓ = 5e-2, σn² = 1e-8, 100 greedy points (Δx = {dx:.3e})");
    for metric in [
        json!({"type": "rmsStd"}),
        json!({"type": "maxStd"}),
        json!({"type": "totalPower"}),
        json!({"type": "bandPower", "band": [0.0, 20.0]}),
    ] {
        let req = json!({"kernel": {"type": "se", "variance": 1e-4, "lengthscale": 5e-2},
            "noise": {"type": "gaussian", "variance": 1e-8, "fixed": true},
            "existing": [0.05, 0.1, 0.12], "candidates": x, "metric": metric, "maxPoints": 100});
        let req = PlanRequest::from_json(&req).unwrap();
        let (lo, hi, r) = timed(runs, &mut || plan_calibration(&req).unwrap());
        print_row(&metric, runs, (lo, hi), &r);
    }

    let sim = simulate_cpa(CpaOptions::default()).unwrap();
    let preset = cpa_preset(4, 0).unwrap();
    let mut fit: Value = preset["stages"][0].clone();
    fit["x"] = json!((0..sim.stage0.ptb.len())
        .map(|i| sim.stage0.ptb.row(i).to_vec())
        .collect::<Vec<_>>());
    fit["y"] = json!(sim.stage0.theodolite[0]);
    let model = FitRequest::from_json(&fit).unwrap().fit().unwrap();
    let side = 80;
    let step = 2.0 * PI / side as f64;
    let cand: Vec<Vec<f64>> = (0..side * side)
        .map(|k| vec![(k / side) as f64 * step, (k % side) as f64 * step])
        .collect();
    println!(
        "2-D: CPA stage 0 (axis z) fitted on {} points ({} engine), {side} × {side} candidates, 25 greedy points",
        model.train_x().len(),
        model.engine()
    );
    let coarse: Vec<Vec<f64>> = (0..40 * 40)
        .map(|k| vec![(k / 40) as f64 * 2.0 * step, (k % 40) as f64 * 2.0 * step])
        .collect();
    // maxStd on a coarser 40 × 40 evaluation grid, as the timings in tests/bench/README.md
    for metric in [json!({"type": "rmsStd"}), json!({"type": "maxStd", "grid": coarse})] {
        let req = json!({"candidates": cand, "metric": metric, "maxPoints": 25});
        let req = PlanRequest::from_model_json(&model, &req).unwrap();
        let (lo, hi, r) = timed(runs, &mut || plan_calibration(&req).unwrap());
        print_row(&metric, runs, (lo, hi), &r);
    }
}
