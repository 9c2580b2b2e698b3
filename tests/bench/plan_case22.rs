//! Benchmark (not a test): do planned calibration points help a cascade? Thesis §2.5 Case 2.2
//! (D2 without the positions 0–7, 40–59 and 92–99 of y* = k/99): per Monte Carlo run, D2 —
//! stage 0's design, f̂_{2→3}, the stage whose inputs the gaps are in — is extended by k
//! readings at positions chosen
//! - `planned`: greedily by `crate::plan` (metric rmsStd, or `--metric totalPower`, on 200
//!   equidistant ȳ2 spanning the D1 readings' range, the domain stage 0 is evaluated on in
//!   the cascade), from the run's fitted stage-0 model (its ML-II hyperparameters, existing
//!   inputs = the D2 readings). The candidates are the 100 positions y* = k/99 of D1, whose
//!   ȳ2 readings are known from D1;
//! - `equidistant`: y* = linspace(0, 1, k) over the whole domain;
//! - `in gaps`: k of the 36 removed positions, spread evenly over them (for k = 8: 2, 4, 2);
//! - `equid. (cand.)`: the planner's `equidistant` design over the same candidates (nearest
//!   to linspace in ȳ2);
//!
//! then the cascade (method full) is refitted and J (eq. 2.27, RMS over 2000 equidistant y1)
//! computed as the Monte Carlo does. The new readings get the generator's noise N(0, 1e−8)
//! from a seed of their own (`Case2Data::with_d2_points`); every variant of a run uses the
//! same run data and optimiser seeds.
//!
//!     cargo bench --bench plan_case22 -- [--runs 200] [--seed 7] [--k 8] [--metric rmsStd]

#![cfg_attr(target_arch = "wasm32", allow(unused))]

use cascal::cascade::Propagation;
use cascal::plan::{equidistant_design, plan_calibration, PlanRequest};
use cascal::simulate::{
    evaluate_run, fit_stage0, quantile, run_seed, simulate_case2, Case, FitEffort, Method,
};
use cascal::Points;
use serde_json::json;
use std::time::Instant;

const VARIANTS: [&str; 5] = ["none", "planned", "equidistant", "in gaps", "equid. (cand.)"];

/// J of the five variants of one run (NaN where a fit failed).
fn run(seed: u64, r: u64, k: usize, metric: &str) -> [f64; 5] {
    let data = simulate_case2(Case::C22, seed, r, 100).expect("simulated run");
    let effort = FitEffort::default();
    let opt_seed = run_seed(seed, r);
    let methods = [Method::Gp(Propagation::Full)];
    let j = |d: &cascal::simulate::Case2Data| {
        evaluate_run(d, &methods, effort, opt_seed)[0].clone().unwrap_or(f64::NAN)
    };
    let extra = |ystar: &[f64]| {
        data.with_d2_points(ystar, 1e-8, opt_seed ^ 0x5EED_0FD2).expect("extended D2")
    };
    let mut out = [f64::NAN; 5];
    out[0] = j(&data);
    let n1 = data.d1_y2.len();
    let pos = |i: usize| i as f64 / (n1 - 1) as f64;
    if let Ok(model) = fit_stage0(&data, effort, opt_seed) {
        let (lo, hi) = data
            .d1_y2
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
        let grid: Vec<f64> = (0..200).map(|i| lo + (hi - lo) * i as f64 / 199.0).collect();
        let req = json!({"candidates": data.d1_y2, "metric": {"type": metric, "grid": grid},
            "maxPoints": k, "strategy": "greedy"});
        let plan = PlanRequest::from_model_json(&model, &req).and_then(|r| plan_calibration(&r));
        if let Ok(p) = plan {
            let ys: Vec<f64> = p.indices.iter().map(|&i| pos(i)).collect();
            out[1] = j(&extra(&ys));
        }
        let cand = Points::from_column(data.d1_y2.clone(), "candidates").expect("finite");
        let ys: Vec<f64> = equidistant_design(&cand, k).into_iter().map(pos).collect();
        out[4] = j(&extra(&ys));
    }
    let ys: Vec<f64> = (0..k).map(|i| i as f64 / (k.max(2) - 1) as f64).collect();
    out[2] = j(&extra(&ys));
    let removed: Vec<usize> =
        (0..100).filter(|&i| i <= 7 || (40..=59).contains(&i) || i >= 92).collect();
    let ys: Vec<f64> = (0..k)
        .map(|i| pos(removed[((i as f64 + 0.5) * removed.len() as f64 / k as f64) as usize]))
        .collect();
    out[3] = j(&extra(&ys));
    out
}

#[cfg(target_arch = "wasm32")]
fn main() {}

#[cfg(not(target_arch = "wasm32"))]
fn main() {
    use rayon::prelude::*;
    let args: Vec<String> = std::env::args().collect();
    let get = |k: &str| args.iter().position(|a| a == k).and_then(|i| args.get(i + 1)).cloned();
    let runs: u64 = get("--runs").map_or(200, |v| v.parse().expect("--runs N"));
    let seed: u64 = get("--seed").map_or(7, |v| v.parse().expect("--seed N"));
    let k: usize = get("--k").map_or(8, |v| v.parse().expect("--k N"));
    let metric = get("--metric").unwrap_or_else(|| "rmsStd".into());
    let t = Instant::now();
    let js: Vec<[f64; 5]> = (0..runs).into_par_iter().map(|r| run(seed, r, k, &metric)).collect();
    println!(
        "Case 2.2, {runs} runs, seed {seed}, k = {k} added D2 points, planner metric {metric}, method full ({:.1} s)",
        t.elapsed().as_secs_f64()
    );
    println!("| D2 | median J | q25 | q75 | IQR | failures | beats +k planned |");
    println!("| --- | --- | --- | --- | --- | --- | --- |");
    for (v, name) in VARIANTS.iter().enumerate() {
        let mut x: Vec<f64> = js.iter().map(|r| r[v]).filter(|j| j.is_finite()).collect();
        x.sort_by(f64::total_cmp);
        let (q25, med, q75) = (quantile(&x, 0.25), quantile(&x, 0.5), quantile(&x, 0.75));
        let wins = js.iter().filter(|r| r[v] < r[1]).count();
        let label = if v == 0 { "as simulated".to_string() } else { format!("+{k} {name}") };
        println!(
            "| {label} | {med:.4e} | {q25:.4e} | {q75:.4e} | {:.4e} | {} | {} |",
            q75 - q25,
            js.len() - x.len(),
            if v == 1 {
                "—".to_string()
            } else {
                format!("{:.1} % of runs", 100.0 * wins as f64 / js.len() as f64)
            }
        );
    }
}
