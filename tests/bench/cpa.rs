//! First benchmark of the 2-DOF CPA cascade (thesis §4.5.4) with the structured engine for
//! stage 1 (CPA vs PTB, N1 points). Not a test: prints timings and accuracies.
//!
//! Per axis: stage 0 (PTB vs theodolite, 25 points) dense exact with the preset kernel and
//! maximum marginal likelihood; its predictive covariance at the 6400 PTB readings expressed in
//! its own Fourier features (structured refit at the fitted θ, factor compressed to rank R');
//! stage 1 structured, propagation "none" (σ² I) and "full" (σ² I + F Fᵀ), maximum marginal
//! likelihood. Reports training-grid RMS, held-out (cell-centre) RMS and the uncalibrated RMS.
//!
//! `cargo bench --bench cpa` (env: CPA_SEED, CPA_N1, CPA_RESTARTS, CPA_MAXITER, CPA_AXES).

use cascal::cpa::{cpa_preset, simulate_cpa, CpaOptions};
use cascal::gp::{FitOptions, GpModel, LearnedNoise, Mean, Noise};
use cascal::kernels::parse_kernel;
use cascal::optimize::OptimizeOptions;
use cascal::structured::{compress_factor, StructuredGp, StructuredOptions};
use std::time::Instant;

fn env(name: &str, default: u64) -> u64 {
    std::env::var(name).ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

fn rms(a: &[f64], b: &[f64]) -> f64 {
    (a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / a.len() as f64).sqrt()
}

fn main() {
    let seed = env("CPA_SEED", 0);
    let n1 = env("CPA_N1", 6400) as usize;
    let opt = OptimizeOptions { restarts: env("CPA_RESTARTS", 0) as usize, max_iter: env("CPA_MAXITER", 30), seed };
    let axes = env("CPA_AXES", 2) as usize;
    let t = Instant::now();
    let sim = simulate_cpa(CpaOptions { seed, n1, ..CpaOptions::default() }).unwrap();
    println!("simulateCpa seed {seed}, n1 {n1}: {:.3} s", t.elapsed().as_secs_f64());
    for axis in 0..axes {
        let preset = cpa_preset(4, axis).unwrap();
        let st = &preset["stages"];
        let t0 = Instant::now();
        let fit = FitOptions { optimize: Some(opt), ..FitOptions::default() };
        let m0 = GpModel::fit(sim.stage0.ptb.clone(), sim.stage0.theodolite[axis].clone(), parse_kernel(&st[0]["kernel"]).unwrap(), Mean::Input(axis), Noise::from_spec(&st[0]["noise"]).unwrap(), &fit).unwrap();
        let s0_time = t0.elapsed().as_secs_f64();
        let held_ptb = m0.predict_mean(&sim.held_out.ptb).unwrap();
        println!(
            "axis {axis} stage 0 (dense, N2 = 25): {s0_time:.3} s, LML {:.3}, PTB held-out RMS {:.3e} (uncalibrated {:.3e})",
            m0.log_marginal_likelihood(),
            rms(&held_ptb, &sim.held_out.truth_axis(axis)),
            rms(&sim.held_out.ptb.column(axis), &sim.held_out.truth_axis(axis))
        );
        let t1 = Instant::now();
        let s0_noise = LearnedNoise { variance: m0.noise().homoscedastic_variance(), bounds: (1e-12, 1.0), fixed: true };
        let no_opt = StructuredOptions { fit: FitOptions { optimize: None, ..FitOptions::default() }, ..StructuredOptions::default() };
        let s0 = StructuredGp::fit(sim.stage0.ptb.clone(), sim.stage0.theodolite[axis].clone(), m0.kernel().clone_box(), Mean::Input(axis), s0_noise, None, &no_opt).unwrap().expect("stage-0 kernel is structured");
        let factor = s0.predictive_factor(&sim.stage1.ptb).unwrap();
        let thin = compress_factor(&factor, 1e-12).unwrap();
        println!(
            "axis {axis} stage-0 covariance factor: {} features → rank {} ({:.3} s); structured vs dense stage-0 LML {:.6} vs {:.6}",
            factor.ncols(),
            thin.ncols(),
            t1.elapsed().as_secs_f64(),
            s0.log_marginal_likelihood(),
            m0.log_marginal_likelihood()
        );
        let targets = m0.predict_mean(&sim.stage1.ptb).unwrap();
        for (mode, f) in [("none", None), ("full", Some(thin.clone()))] {
            let t2 = Instant::now();
            let k1 = parse_kernel(&st[1]["kernel"]).unwrap();
            let nz = LearnedNoise { variance: 1e-8, bounds: (1e-12, 1e-2), fixed: false };
            let so = StructuredOptions { fit: fit.clone(), ..StructuredOptions::default() };
            let m1 = StructuredGp::fit(sim.stage1.cpa.clone(), targets.clone(), k1, Mean::Input(axis), nz, f, &so).unwrap().expect("stage-1 kernel is structured");
            let fit_time = t2.elapsed().as_secs_f64();
            let evals: usize = m1.optimizer().map_or(0, |o| o.starts.iter().map(|s| s.evaluations).sum());
            let t3 = Instant::now();
            let (train, _) = m1.predict(&sim.stage1.cpa).unwrap();
            let (held, var) = m1.predict(&sim.held_out.cpa).unwrap();
            let pred_time = t3.elapsed().as_secs_f64();
            println!(
                "axis {axis} stage 1 [{mode}] structured: {} columns + rank {}, fit {fit_time:.2} s ({evals} LML evaluations), predict 2×{n1} {pred_time:.2} s, LML {:.2}, neglected prior variance {:.1e}",
                m1.basis().n_columns(),
                m1.low_rank().map_or(0, |f| f.ncols()),
                m1.log_marginal_likelihood(),
                m1.neglected_variance().unwrap()
            );
            println!(
                "    training-grid RMS {:.3e}, held-out RMS {:.3e}, uncalibrated held-out RMS {:.3e}, mean predictive std at held-out {:.3e}; θ = {:?}",
                rms(&train, &sim.stage1.truth_axis(axis)),
                rms(&held, &sim.held_out.truth_axis(axis)),
                rms(&sim.held_out.cpa.column(axis), &sim.held_out.truth_axis(axis)),
                var.iter().map(|v| v.sqrt()).sum::<f64>() / var.len() as f64,
                m1.theta().iter().map(|t| format!("{:.3}", t.exp())).collect::<Vec<_>>()
            );
        }
    }
}
