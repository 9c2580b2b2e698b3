//! Benchmark (not a test) of the 2-DOF CPA cascade at the thesis's scale (§4.5.4, N1 = 6400):
//! for each seed, axis, stage-1 kernel form (k_H + k_L, k_H·k_L) and propagation mode
//! ("none", "full"), the structured cascade's training-grid RMS, held-out (cell-centre) RMS and
//! 5-fold cross-validation RMS against the 2-D periodic bilinear lookup-table cascade and no
//! calibration, plus fit times. Ends with the accuracy floor per (form, mode, axis): held-out
//! RMS ≤ the lookup table's and ≤ 1.3 × its own training RMS on every seed.
//!
//!     cargo bench --bench cpa                                    # seeds 0-4, sum, none+full
//!     CPA_SEEDS=0,1 CPA_FORMS=product,sum CPA_MODES=full cargo bench --bench cpa
//!
//! Env: CPA_SEEDS, CPA_FORMS, CPA_MODES, CPA_N1 (6400), CPA_MAXITER (60), CPA_RESTARTS (0),
//! CPA_TEETH (4).

use cascal::cascade::Propagation;
use cascal::cpa::{calibrate_axis, simulate_cpa, CpaFitOptions, CpaOptions, KernelForm};
use cascal::lookup::CpaLookup;
use std::time::Instant;

/// One row of the accuracy table: (kernel form, propagation mode, axis).
type Cell = (KernelForm, Propagation, usize);
/// The RMS errors of one seed: (held-out, training, lookup held-out).
type SeedRms = (f64, f64, f64);

fn optimize(restarts: usize, max_iter: u64, seed: u64) -> Option<serde_json::Value> {
    Some(serde_json::json!({"restarts": restarts, "maxIter": max_iter, "seed": seed}))
}

fn stage1(cal: &cascal::cpa::AxisCalibration) -> &cascal::gp::GpModel {
    &cal.cascade.stages()[1].model
}

fn env_list(name: &str, default: &str) -> Vec<String> {
    std::env::var(name)
        .unwrap_or_else(|_| default.into())
        .split(',')
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .collect()
}

fn env_num(name: &str, default: u64) -> u64 {
    std::env::var(name).ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

fn rms(a: &[f64], b: &[f64]) -> f64 {
    (a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / a.len() as f64).sqrt()
}

/// The structured stage 1 against the dense exact GP at the same hyperparameters (and the
/// same propagated covariance, as a full matrix): LML relative difference, mean difference
/// relative to the dense model's error RMS, worst relative std difference at held-out points.
fn dense_check(cal: &cascal::cpa::AxisCalibration, sim: &cascal::cpa::CpaSimulation) {
    use cascal::gp::{Engine, FitOptions, GpModel, LearnedNoise};
    let s1 = stage1(cal);
    let n = s1.train_x().len();
    let t = Instant::now();
    // the same likelihood (σ² fixed, F Fᵀ as it is) on the dense engine
    let mut noise = s1.noise().clone();
    noise.learned = Some(LearnedNoise { fixed: true, ..noise.learned.clone().unwrap() });
    let d = GpModel::fit(
        s1.train_x().clone(),
        s1.train_y().to_vec(),
        s1.kernel().clone_box(),
        s1.mean(),
        noise,
        &FitOptions { optimize: None, engine: Engine::Dense, ..FitOptions::default() },
    )
    .unwrap();
    let truth = sim.held_out.truth_axis(cal.options.axis);
    let p = d.predict(&sim.held_out.cpa, false).unwrap();
    let q = s1.predict(&sim.held_out.cpa, false).unwrap();
    let (m, v) = (q.mean, q.variance);
    let err = rms(&p.mean, &truth);
    let diff = rms(&m, &p.mean);
    let std_rel =
        (0..v.len()).map(|i| (v[i].sqrt() / p.variance[i].sqrt() - 1.0).abs()).fold(0.0, f64::max);
    println!(
        "    dense check (N = {n}, {:.1} s): LML structured {:.6} dense {:.6} (rel {:.1e}); mean diff RMS / dense error RMS {:.1e}; max std rel diff {std_rel:.1e}; dense jitter {:e}",
        t.elapsed().as_secs_f64(),
        s1.log_marginal_likelihood(),
        d.log_marginal_likelihood(),
        (s1.log_marginal_likelihood() / d.log_marginal_likelihood() - 1.0).abs(),
        diff / err,
        d.jitter()
    );
}

fn main() {
    let seeds: Vec<u64> = env_list("CPA_SEEDS", "0,1,2,3,4")
        .iter()
        .map(|s| s.parse().expect("CPA_SEEDS: numbers"))
        .collect();
    let forms: Vec<KernelForm> = env_list("CPA_FORMS", "product")
        .iter()
        .map(|s| KernelForm::parse(s, "CPA_FORMS").unwrap())
        .collect();
    let modes: Vec<Propagation> = env_list("CPA_MODES", "none,full")
        .iter()
        .map(|s| Propagation::parse(s, "CPA_MODES").unwrap())
        .collect();
    let n1 = env_num("CPA_N1", 6400) as usize;
    let teeth = env_num("CPA_TEETH", 4) as usize;
    let max_iter = env_num("CPA_MAXITER", 60);
    let restarts = env_num("CPA_RESTARTS", 0) as usize;
    let reference = fitcpa_reference();
    // (form, mode, axis) → per seed (held-out, training, lookup held-out)
    let mut table: Vec<(Cell, Vec<SeedRms>)> = Vec::new();
    let mut coverage: Vec<(Cell, f64)> = Vec::new();
    let mut worst_vs_reference: Option<f64> = None;
    println!("seed axis form     mode   columns+rank  fit s (stage0/prop/stage1/cv)  evals   train RMS   held RMS    5-fold CV   lookup held  uncal held  θ");
    for &seed in &seeds {
        let sim = simulate_cpa(CpaOptions { seed, teeth, n1, ..CpaOptions::default() }).unwrap();
        for axis in 0..2 {
            let truth_held = sim.held_out.truth_axis(axis);
            let lookup = CpaLookup::fit(
                &sim.stage0.ptb,
                &sim.stage0.theodolite[axis],
                &sim.stage1.cpa,
                &sim.stage1.ptb,
                axis,
            )
            .unwrap();
            let lookup_held = rms(&lookup.predict(&sim.held_out.cpa), &truth_held);
            let uncal = rms(&sim.held_out.cpa.column(axis), &truth_held);
            for &form in &forms {
                for &mode in &modes {
                    let opts = CpaFitOptions {
                        axis,
                        teeth,
                        form,
                        propagation: mode,
                        optimize: optimize(restarts, max_iter, seed),
                        cv_folds: 5,
                        ..CpaFitOptions::default()
                    };
                    let t = Instant::now();
                    let cal = calibrate_axis(
                        &sim.stage0.ptb,
                        &sim.stage0.theodolite[axis],
                        &sim.stage1.cpa,
                        &sim.stage1.ptb,
                        &opts,
                    )
                    .unwrap();
                    let wall = t.elapsed().as_secs_f64();
                    let train = stage1(&cal).predict_mean(&sim.stage1.cpa).unwrap();
                    let st = cal.cascade.stages();
                    let pred = cal.predict(&sim.held_out.cpa).unwrap();
                    let held = &pred.mean;
                    // honest uncertainty: the held-out truth inside the pointwise 99 %
                    // band, for the calibration's band and for its parts alone
                    let cover = |v: &dyn Fn(usize) -> f64| {
                        100.0
                            * (0..held.len())
                                .filter(|&i| {
                                    (held[i] - truth_held[i]).abs()
                                        <= cascal::simulate::Z99 * v(i).sqrt()
                                })
                                .count() as f64
                            / held.len() as f64
                    };
                    let band_std = (pred.variance.iter().sum::<f64>() / held.len() as f64).sqrt();
                    let c = [
                        cover(&|i| pred.variance[i]),
                        cover(&|i| pred.latent[i]),
                        cover(&|i| pred.latent[i] + pred.upstream[i]),
                    ];
                    let s0 = st[0].model.predict(&sim.held_out.ptb, false).unwrap();
                    let s0_cover = 100.0
                        * (0..held.len())
                            .filter(|&i| {
                                (s0.mean[i] - truth_held[i]).abs()
                                    <= cascal::simulate::Z99 * s0.variance[i].sqrt()
                            })
                            .count() as f64
                        / held.len() as f64;
                    println!(
                        "    99 % band coverage at the held-out points: {:.1} % (RMS band σ {band_std:.2e} vs error RMS {:.2e}); stage-1 latent alone {:.1} %, without σ² {:.1} %; stage 0 alone (PTB → truth) {s0_cover:.1} %",
                        c[0],
                        rms(held, &truth_held),
                        c[1],
                        c[2]
                    );
                    coverage.push(((form, mode, axis), c[0]));
                    let train_rms = rms(&train, &sim.stage1.truth_axis(axis));
                    let held_rms = rms(held, &truth_held);
                    let evals: usize = stage1(&cal)
                        .report()
                        .optimizer
                        .as_ref()
                        .map_or(0, |o| o.starts.iter().map(|s| s.evaluations).sum());
                    println!(
                        "{seed:>4} {axis:>4} {:<8} {:<6} {:>5}+{:<6}  {wall:>6.2} ({:.2}/{:.2}, CV included)  {evals:>6}   {train_rms:.3e}   {held_rms:.3e}   {:.3e}   {lookup_held:.3e}   {uncal:.3e}   {:?}   engines {}/{}",
                        form.name(),
                        mode.name(),
                        stage1(&cal).report().engine.features,
                        st[1].propagated_rank,
                        st[0].seconds,
                        st[1].seconds,
                        st[1].cross_validation.as_ref().map_or(f64::NAN, |c| c.rms),
                        stage1(&cal).theta().iter().map(|t| format!("{:.3}", t.exp())).collect::<Vec<_>>(),
                        st[0].model.engine(),
                        st[1].model.engine()
                    );
                    if let Some(old) = reference
                        .iter()
                        .find(|r| r.0 == seed && r.1 == mode.name() && r.2 == axis)
                        .filter(|_| {
                            form == KernelForm::Product
                                && n1 == 6400
                                && teeth == 4
                                && max_iter == 60
                                && restarts == 0
                        })
                    {
                        println!("    held-out RMS against the former fitCpa pipeline: {:.17e} vs {:.17e}, relative difference {:.1e}", held_rms, old.3, (held_rms / old.3 - 1.0).abs());
                        worst_vs_reference = Some(
                            worst_vs_reference.unwrap_or(0.0).max((held_rms / old.3 - 1.0).abs()),
                        );
                    }
                    // Figures 4.14–4.15 for stage 1: mean predictive variance along a pure azimuth
                    // sweep at φ_x = π and along the diagonal.
                    let sweep = |f: &dyn Fn(f64) -> [f64; 2]| {
                        let pts: Vec<f64> = (0..400)
                            .flat_map(|k| f(2.0 * std::f64::consts::PI * k as f64 / 400.0))
                            .collect();
                        let v = stage1(&cal)
                            .predict(&cascal::Points::new(pts, 2, "sweep").unwrap(), false)
                            .unwrap()
                            .variance;
                        v.iter().sum::<f64>() / v.len() as f64
                    };
                    println!("    stage-1 mean predictive variance: azimuth sweep at φx = π {:.3e}, diagonal {:.3e}", sweep(&|t| [t, std::f64::consts::PI]), sweep(&|t| [t, t]));
                    if std::env::var("CPA_DENSE_CHECK").is_ok() {
                        dense_check(&cal, &sim);
                    }
                    let key = (form, mode, axis);
                    match table.iter_mut().find(|(k, _)| *k == key) {
                        Some((_, v)) => v.push((held_rms, train_rms, lookup_held)),
                        None => table.push((key, vec![(held_rms, train_rms, lookup_held)])),
                    }
                }
            }
        }
    }
    println!(
        "\nfloor per (form, mode, axis) over {} seeds: held ≤ lookup held and held ≤ 1.3 × train",
        seeds.len()
    );
    for ((form, mode, axis), v) in &table {
        let vs_lookup = v.iter().filter(|(h, _, l)| h <= l).count();
        let vs_train = v.iter().filter(|(h, t, _)| *h <= 1.3 * t).count();
        let worst_ratio = v.iter().map(|(h, t, _)| h / t).fold(0.0, f64::max);
        let mean_held = v.iter().map(|x| x.0).sum::<f64>() / v.len() as f64;
        let mean_lookup = v.iter().map(|x| x.2).sum::<f64>() / v.len() as f64;
        println!(
            "{:<8} {:<6} axis {axis}: held ≤ lookup on {vs_lookup}/{n}, held ≤ 1.3 train on {vs_train}/{n} (worst held/train {worst_ratio:.2}); mean held {mean_held:.3e} vs lookup {mean_lookup:.3e}  {}",
            form.name(),
            mode.name(),
            if vs_lookup == v.len() && vs_train == v.len() { "PASS" } else { "FAIL" },
            n = v.len()
        );
    }
    println!("\nband floor: coverage of the 99 % band ≥ 95 % at the held-out points, per (form, mode, axis) and seed");
    let mut keys = Vec::new();
    for (k, _) in &coverage {
        if !keys.contains(k) {
            keys.push(*k);
        }
    }
    for key in keys {
        let c: Vec<f64> = coverage.iter().filter(|(k, _)| *k == key).map(|(_, c)| *c).collect();
        let worst = c.iter().copied().fold(f64::INFINITY, f64::min);
        let mean = c.iter().sum::<f64>() / c.len() as f64;
        println!(
            "{:<8} {:<6} axis {}: mean {mean:.1} %, worst {worst:.1} % over {} seeds  {}",
            key.0.name(),
            key.1.name(),
            key.2,
            c.len(),
            if worst >= 95.0 { "PASS" } else { "FAIL" }
        );
    }
    if let Some(worst_vs_reference) = worst_vs_reference {
        println!("\nheld-out RMS against the former fitCpa pipeline (tests/bench/cpa_fitcpa_reference.json): worst relative difference {worst_vs_reference:.1e}  {}", if worst_vs_reference <= 1e-9 { "PASS (≤ 1e-9)" } else { "FAIL (> 1e-9)" });
    }
    speed(seeds[0], n1, teeth, max_iter);
}

/// (seed, mode, axis, held-out RMS) of the former two-stage fitCpa pipeline, recorded by
/// tests/bench/cpa_fitcpa_reference.json (see its "how" field).
fn fitcpa_reference() -> Vec<(u64, String, usize, f64)> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/bench/cpa_fitcpa_reference.json");
    let Some(v) = std::fs::read_to_string(path)
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
    else {
        return vec![];
    };
    v["runs"]
        .as_array()
        .into_iter()
        .flatten()
        .filter_map(|r| {
            Some((
                r["seed"].as_u64()?,
                r["mode"].as_str()?.to_string(),
                r["axis"].as_u64()? as usize,
                r["heldOutRms"].as_f64()?,
            ))
        })
        .collect()
}

/// The speed floor (≤ 1 s natively): both axes, both stages, hyperparameter selection
/// included (default preset, mode "none", no cross-validation), the axes on two threads; then
/// the serial time, the 10⁴-point mean+variance prediction, and the ratios to the dense exact
/// path (one dense evaluation at the same N1 times the structured evaluation count) and to the
/// committed scikit-learn measurement (tests/bench/sklearn_cpa.json, see sklearn_cpa.py).
fn speed(seed: u64, n1: usize, teeth: usize, max_iter: u64) {
    use cascal::cpa::calibrate_axes;
    let sim = simulate_cpa(CpaOptions { seed, teeth, n1, ..CpaOptions::default() }).unwrap();
    let opts = CpaFitOptions {
        teeth,
        optimize: optimize(0, max_iter, seed),
        cv_folds: 0,
        ..CpaFitOptions::default()
    };
    let th = [sim.stage0.theodolite[0].as_slice(), sim.stage0.theodolite[1].as_slice()];
    let time = |f: &dyn Fn()| {
        let mut t: Vec<f64> = (0..3)
            .map(|_| {
                let s = Instant::now();
                f();
                s.elapsed().as_secs_f64()
            })
            .collect();
        t.sort_by(f64::total_cmp);
        (t[0], t[1])
    };
    let (par_min, par_med) = time(&|| {
        calibrate_axes(&sim.stage0.ptb, th, &sim.stage1.cpa, &sim.stage1.ptb, &opts).unwrap();
    });
    let (ser_min, ser_med) = time(&|| {
        for (axis, &t) in th.iter().enumerate() {
            calibrate_axis(
                &sim.stage0.ptb,
                t,
                &sim.stage1.cpa,
                &sim.stage1.ptb,
                &CpaFitOptions { axis, ..opts.clone() },
            )
            .unwrap();
        }
    });
    let cals =
        calibrate_axes(&sim.stage0.ptb, th, &sim.stage1.cpa, &sim.stage1.ptb, &opts).unwrap();
    let q = cascal::Points::new(
        (0..20_000)
            .map(|i| ((i as f64 * 0.7548776662) % 1.0) * 2.0 * std::f64::consts::PI)
            .collect(),
        2,
        "q",
    )
    .unwrap();
    let (pred_min, _) = time(&|| {
        stage1(&cals[0]).predict(&q, false).unwrap();
    });
    let (band_min, _) = time(&|| {
        cals[0].predict(&q).unwrap();
    });
    let evals: Vec<usize> = cals
        .iter()
        .map(|c| {
            stage1(c)
                .report()
                .optimizer
                .as_ref()
                .map_or(0, |o| o.starts.iter().map(|s| s.evaluations).sum())
        })
        .collect();
    println!("\nspeed (seed {seed}, N1 = {n1}, product, none, no CV; min / median of 3):");
    println!("  both axes, both stages, hyperparameters selected, 2 threads: {par_min:.3} / {par_med:.3} s   (floor ≤ 1 s)");
    println!("  the same, axes one after the other:                         {ser_min:.3} / {ser_med:.3} s");
    println!("  stage-1 evaluations (z, x): {evals:?}; predict 10⁴ points, mean + variance: {pred_min:.4} s, honest band (stage 0 too): {band_min:.4} s");
    // Dense exact path: one LML + gradient evaluation of stage 1 at the fitted hyperparameters.
    use cascal::gp::{Engine, FitOptions, GpModel, Mean, Noise};
    let s1 = stage1(&cals[0]);
    let t = Instant::now();
    let d = GpModel::fit(
        s1.train_x().clone(),
        s1.train_y().to_vec(),
        s1.kernel().clone_box(),
        Mean::Input(0),
        Noise::gaussian(s1.noise().homoscedastic_variance()),
        &FitOptions { optimize: None, engine: Engine::Dense, ..FitOptions::default() },
    )
    .unwrap();
    d.log_marginal_likelihood_at(&d.theta()).unwrap();
    let dense_eval = t.elapsed().as_secs_f64();
    let dense_est = dense_eval * evals.iter().sum::<usize>() as f64;
    println!("  dense exact path: one stage-1 fit + LML gradient {dense_eval:.2} s → ≈ {dense_est:.0} s for both axes' {} evaluations ({:.0}× the 2-thread time)", evals.iter().sum::<usize>(), dense_est / par_min);
    let sk = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bench/sklearn_cpa.json");
    match std::fs::read_to_string(&sk)
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
    {
        Some(v) => {
            let per_axis = v["secondsPerAxis"].as_f64().unwrap_or(f64::NAN);
            println!("  scikit-learn ({}; N1 = {}): {per_axis:.0} s per axis → {:.0}× the 2-thread time for both axes", v["tool"], v["n1"], 2.0 * per_axis / par_min);
        }
        None => println!(
            "  scikit-learn: no measurement at {} (run tests/bench/sklearn_cpa.py)",
            sk.display()
        ),
    }
}
