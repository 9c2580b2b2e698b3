//! The thesis §2.5 Monte Carlo: generators, Assumption 1 rejections, inverse maps, J, shard
//! invariance and (small M_C) the direction of the acceptance effects.

#[cfg(target_arch = "wasm32")]
use wasm_bindgen_test::wasm_bindgen_test as test;

use crate::common;
use cascal::simulate::*;
use common::*;

/// Independent monotonicity check: finite differences on a grid 10× finer than the library's.
fn increasing(g: &SensorMap) -> bool {
    let n = 20_001;
    let mut prev = g.eval(0.0);
    (1..n).all(|i| {
        let v = g.eval(i as f64 / (n - 1) as f64);
        let ok = v > prev;
        prev = v;
        ok
    })
}

#[test]
fn case_grids_have_the_documented_sizes() {
    assert_eq!(Case::C21.d2_grid().len(), 40);
    let g = Case::C22.d2_grid();
    assert_eq!(g.len(), 64);
    // gaps: indices 0–7, 40–59, 92–99 of k/99 removed
    assert_close(g[0], 8.0 / 99.0, 1e-15, 0.0, "first");
    assert!(g.iter().all(|&y| !(y > 39.5 / 99.0 && y < 59.5 / 99.0)));
    assert_close(*g.last().unwrap(), 91.0 / 99.0, 1e-15, 0.0, "last");
}

#[test]
fn rejections_are_counted_exactly() {
    // Far larger coefficients than eq. 2.38 so that most draws violate Assumption 1.
    let gen = Generator { amplitude_var: 4e-3, frequency_var: 60.0, noise_var: 1e-8 };
    let mut total = 0;
    for run in 0..12 {
        let d = simulate_case2_with(&gen, Case::C21, 5, run, 20).unwrap();
        assert!(increasing(&d.g2) && increasing(&d.g1), "run {run}: accepted maps are increasing");
        // Replay the run's candidate stream and count, with the independent check, how many
        // pairs come before the accepted one.
        let mut expect = 0;
        for (g2, g1) in Candidates::new(&gen, 5, run).unwrap() {
            if increasing(&g2) && increasing(&g1) {
                assert_eq!(g2, d.g2);
                assert_eq!(g1, d.g1);
                break;
            }
            expect += 1;
        }
        assert_eq!(d.rejections, expect, "run {run}");
        total += d.rejections;
    }
    assert!(total > 12, "the test generator must actually reject ({total})");
}

#[test]
fn generator_follows_eq_2_38() {
    let mut a = Vec::new();
    let mut w = Vec::new();
    let mut noise = Vec::new();
    for run in 0..200 {
        let d = simulate_case2(Case::C21, 3, run, 100).unwrap();
        a.extend(d.g2.a.iter().chain(&d.g1.b));
        w.extend(d.g2.omega.iter().chain(&d.g1.omega));
        // y3 = y* + ε on the grid k/39
        noise.extend(d.d2_y3.iter().enumerate().map(|(k, y)| y - k as f64 / 39.0));
    }
    let var = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64;
    // second argument of N(0, ·) is a variance: 1e-4, 6 and 1e-8 (5 % sampling tolerance)
    assert_close(var(&a), 1e-4, 0.05, 0.0, "amplitude variance");
    assert_close(var(&w), 6.0, 0.05, 0.0, "frequency variance");
    assert_close(var(&noise), 1e-8, 0.05, 0.0, "noise variance");
}

#[test]
fn inverse_map_and_cost() {
    let d = simulate_case2(Case::C22, 11, 4, 50).unwrap();
    let (y1, truth) = d.j_grid();
    assert_eq!(y1.len(), 2000);
    assert_close(y1[0], d.g1.eval(0.0), 1e-15, 0.0, "range start");
    assert_close(y1[1999], d.g1.eval(1.0), 1e-15, 0.0, "range end");
    for (y, t) in y1.iter().zip(&truth) {
        assert_close(d.g1.eval(*t), *y, 0.0, 1e-14, "g1(g1⁻¹(y)) = y");
    }
    // J of a constant offset is that offset; J of the truth is 0.
    let off: Vec<f64> = truth.iter().map(|t| t + 3e-4).collect();
    assert_close(cost_j(&off, &truth), 3e-4, 1e-12, 0.0, "J offset");
    assert_eq!(cost_j(&truth, &truth), 0.0);
}

fn small(case: Case, runs: usize, seed: u64) -> McOptions {
    let mut o = McOptions::new(case, runs, seed);
    o.n1 = 40;
    o
}

#[test]
fn shards_give_identical_runs() {
    let mut o = small(Case::C22, 5, 9);
    o.methods = vec![
        Method::Gp(cascal::cascade::Propagation::Full),
        Method::Gp(cascal::cascade::Propagation::None),
        Method::Lookup,
    ];
    let mut calls = Vec::new();
    let whole = monte_carlo_case2(&o, &mut |d, t| calls.push((d, t)));
    assert_eq!(calls, (1..=5).map(|d| (d, 5)).collect::<Vec<_>>());
    let (mut a, mut b) = (o.clone(), o.clone());
    a.runs = 2;
    b.first_run = 2;
    b.runs = 3;
    let (ra, rb) = (monte_carlo_case2(&a, &mut |_, _| {}), monte_carlo_case2(&b, &mut |_, _| {}));
    for m in 0..3 {
        let joined: Vec<u64> = ra.j[m].iter().chain(&rb.j[m]).map(|v| v.to_bits()).collect();
        assert_eq!(
            joined,
            whole.j[m].iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            "method {m}"
        );
        assert!(whole.j[m].iter().all(|v| v.is_finite() && *v > 0.0));
    }
    #[cfg(not(target_arch = "wasm32"))]
    {
        let par = monte_carlo_case2_parallel(&o, &|_, _| {});
        assert_eq!(par.j, whole.j, "rayon gives the same per-run values");
    }
}

/// The direction of the acceptance effects at a small M_C (the full numbers come from
/// `cascal mc` / the case2_mc bench at M_C ≥ 1000). N1 = 40 keeps it fast.
#[test]
fn monte_carlo_direction_of_the_effects() {
    let r21 = monte_carlo_case2(&small(Case::C21, 30, 2024), &mut |_, _| {});
    let r22 = monte_carlo_case2(&small(Case::C22, 30, 2025), &mut |_, _| {});
    let ix = |r: &McResult, n: &str| r.index(n).unwrap();
    for r in [&r21, &r22] {
        for m in 0..r.methods.len() {
            assert_eq!(r.summary(m).failures, 0, "{}", r.errors.join("; "));
        }
    }
    let (f, n, l) = (ix(&r21, "full"), ix(&r21, "none"), ix(&r21, "lookup"));
    let med = |r: &McResult, m: usize| r.summary(m).median;
    // Case 2.1: full and none at parity; the cubic lookup table clearly worse.
    let w21 = r21.win_rate(f, n);
    assert!((0.25..=0.75).contains(&w21), "Case 2.1 full vs none win rate {w21}");
    assert!(
        med(&r21, l) > 1.5 * med(&r21, f).max(med(&r21, n)),
        "Case 2.1 lookup {} vs GP {} / {}",
        med(&r21, l),
        med(&r21, f),
        med(&r21, n)
    );
    // Case 2.2: full beats none in most runs, with the lower median; linear lookup far worse.
    let w22 = r22.win_rate(f, n);
    assert!(w22 > 0.55, "Case 2.2 full beats none in {w22}");
    assert!(
        med(&r22, f) < med(&r22, n),
        "Case 2.2 medians full {} none {}",
        med(&r22, f),
        med(&r22, n)
    );
    assert!(
        med(&r22, l) > 3.0 * med(&r22, f),
        "Case 2.2 lookup {} vs full {}",
        med(&r22, l),
        med(&r22, f)
    );
    // The output carries the figures' data: the CDF ends at 1 and the PDF has unit area.
    let dist = r22.distribution(20);
    let edges: Vec<f64> =
        dist["edges"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    for name in ["full", "none", "lookup"] {
        let pdf: Vec<f64> =
            dist["pdf"][name].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
        let area: f64 = pdf.iter().enumerate().map(|(i, p)| p * (edges[i + 1] - edges[i])).sum();
        assert_close(area, 1.0, 1e-12, 0.0, "pdf area");
        assert_eq!(dist["cdf"][name].as_array().unwrap().last().unwrap().as_f64().unwrap(), 1.0);
    }
}

#[test]
fn options_errors_name_the_field() {
    let e = |v: serde_json::Value| McOptions::from_json(&v).unwrap_err().to_string();
    assert!(e(serde_json::json!({"case": "2.3", "runs": 1, "seed": 0})).starts_with("case"));
    assert!(e(serde_json::json!({"case": "2.1", "seed": 0})).starts_with("runs"));
    assert!(e(
        serde_json::json!({"case": "2.1", "runs": 1, "seed": 0, "methods": ["full", "exact"]})
    )
    .starts_with("methods[1]"));
    assert!(e(serde_json::json!({"case": "2.1", "runs": 1, "seed": 0, "n1": 2})).starts_with("n1"));
    assert!(e(serde_json::json!({"case": "2.1", "runs": 1, "seed": -1})).starts_with("seed"));
    assert!(e(serde_json::json!({"case": "2.1", "runs": 1, "seed": 0, "speed": 1}))
        .starts_with("speed"));
    assert_eq!(e(serde_json::json!({"case": "2.1", "runs": 1, "seed": 0, "": 1})), "\"\": expected no such option; use case, runs, firstRun, seed, n1, methods, restarts0, restarts1, maxIter");
}

/// Sizes are range-checked before any run (not one failed run per run in errors[]), with the
/// value as given (not clamped).
#[test]
fn options_sizes_are_range_checked_before_any_run() {
    let e = |k: &str, v: serde_json::Value| {
        let mut o = serde_json::json!({"case": "2.1", "runs": 1, "seed": 1});
        o[k] = v;
        McOptions::from_json(&o).unwrap_err().to_string()
    };
    assert_eq!(
        e("n1", serde_json::json!(1_000_000_000u64)),
        "n1: expected a number of D1 points between 3 and 100000 (got 1000000000)"
    );
    assert_eq!(
        e("n1", serde_json::json!(100_001)),
        "n1: expected a number of D1 points between 3 and 100000 (got 100001)"
    );
    assert_eq!(
        e("n1", serde_json::json!(2)),
        "n1: expected a number of D1 points between 3 and 100000 (got 2)"
    );
    assert_eq!(e("runs", serde_json::json!(1e12 as u64)), "runs: expected at most 10000000 runs per call; split larger studies into shards with firstRun (got 1000000000000)");
    assert_eq!(
        e("restarts0", serde_json::json!(101)),
        "restarts0: expected at most 100 random restarts (got 101)"
    );
    assert_eq!(
        e("restarts1", serde_json::json!(u64::MAX)),
        format!("restarts1: expected at most 100 random restarts (got {})", u64::MAX)
    );
    assert_eq!(
        e("methods", serde_json::json!(["none", "lookup", "none"])),
        "methods[2]: expected each method once (\"none\" repeats)"
    );
    assert_eq!(
        e("methods", serde_json::json!([])),
        "methods: expected a non-empty list of full, literal, diagonal, none, lookup"
    );
    // The GP methods: the stage-1 GP on D1 must fit the dense-memory budget (3 N1 × N1
    // copies, as GpModel fits check); the lookup table alone may use the simulator's limit.
    let max = ((cascal::linalg::dense_budget() / 24) as f64).sqrt() as usize;
    assert!(max < 100_000, "the default budget caps N1 below the simulator's limit ({max})");
    let msg = e("n1", serde_json::json!(max + 1));
    assert!(
        msg.starts_with(&format!(
            "n1: expected at most {max} D1 points with the GP methods (got {})",
            max + 1
        )),
        "{msg}"
    );
    assert!(msg.contains("dense-memory budget") && msg.contains("methods: [\"lookup\"]"), "{msg}");
    let ok = |v: serde_json::Value| McOptions::from_json(&v).unwrap();
    assert_eq!(ok(serde_json::json!({"case": "2.1", "runs": 1, "seed": 1, "n1": max})).n1, max);
    assert_eq!(ok(serde_json::json!({"case": "2.1", "runs": 1, "seed": 1, "n1": 100_000, "methods": ["lookup"]})).n1, 100_000);
    // The native entry point (cascal mc) builds McOptions directly and gets the same checks.
    let mut o = McOptions::new(Case::C21, 2, 1);
    assert_eq!(o.validate(), Ok(()));
    o.first_run = u64::MAX - 1;
    assert!(o
        .validate()
        .unwrap_err()
        .to_string()
        .starts_with("firstRun: expected a first run index with firstRun + runs"));
    o.first_run = 0;
    o.n1 = usize::MAX;
    assert_eq!(
        o.validate().unwrap_err().to_string(),
        format!("n1: expected a number of D1 points between 3 and 100000 (got {})", usize::MAX)
    );
    o.n1 = 100;
    o.methods.clear();
    assert!(o
        .validate()
        .unwrap_err()
        .to_string()
        .starts_with("methods: expected a non-empty list"));
}
