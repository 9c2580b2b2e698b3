//! Benchmark (not a test) of the engine cost model (`gp::CostModel`): seconds per likelihood
//! evaluation of the dense engine at several N and of the Fourier engine at several (N, K),
//! the constants they imply next to the ones in `gp::COST_MODEL`, and the engine `auto`
//! picks for a 1-D periodic kernel at each N with both engines' measured fit times, so a
//! wrong choice shows as "auto picked the slower engine".
//!
//!     cargo bench --bench engines

use cascal::gp::{plan_engine, Engine, FitOptions, GpModel, Mean, Noise, NoiseForm, COST_MODEL};
use cascal::kernels::parse_kernel;
use cascal::optimize::OptimizeOptions;
use cascal::Points;
use std::time::Instant;

fn best_of(runs: usize, f: &mut dyn FnMut()) -> f64 {
    (0..runs)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min)
}

fn encoder(n: usize) -> (Points, Vec<f64>) {
    let truth: Vec<f64> = (0..n)
        .map(|i| {
            2.0 * std::f64::consts::PI * (i as f64 + 0.37 * ((i * 7919) % 13) as f64 / 13.0)
                / n as f64
        })
        .collect();
    let reading: Vec<f64> = truth
        .iter()
        .map(|t| {
            t + 1e-3 * (3.0 * t).sin()
                + 2e-4 * (7.0 * t).cos()
                + 1e-6 * (((*t * 1e4) as u64 % 17) as f64 - 8.0)
        })
        .collect();
    (Points::from_column(reading, "x").unwrap(), truth)
}

fn kernel(lower: f64) -> serde_json::Value {
    serde_json::json!({"type": "periodic", "period": 2.0 * std::f64::consts::PI, "lengthscale": 1.0, "variance": 1e-6, "fixed": ["period"],
                       "bounds": {"lengthscale": [lower, 10.0], "variance": [1e-12, 1e-2]}})
}

fn main() {
    let fixed = FitOptions { optimize: None, ..FitOptions::default() };
    println!("dense engine: one likelihood + gradient evaluation (best of 3)");
    println!("     N   seconds   s / N³      model / measured");
    let mut dense_constants = Vec::new();
    for n in [200, 400, 800, 1600] {
        let (x, y) = encoder(n);
        let m = GpModel::fit(
            x,
            y,
            parse_kernel(&kernel(0.5)).unwrap(),
            Mean::Input(0),
            Noise::gaussian(1e-10),
            &FitOptions { engine: Engine::Dense, ..fixed.clone() },
        )
        .unwrap();
        let theta = m.theta();
        let s = best_of(3, &mut || {
            m.log_marginal_likelihood_at(&theta).unwrap();
        });
        let c = s / (n as f64).powi(3);
        dense_constants.push(c);
        println!("{n:>6}   {s:>7.4}   {c:.2e}    {:.2}", COST_MODEL.dense_seconds(n, 1) / s);
    }
    println!(
        "\nFourier engine: one evaluation at the fitted θ, and the once-only setup (best of 3)"
    );
    println!("     N      K   eval s    s / K³     setup s   model / measured (eval, whole fit of 1 evaluation)");
    for (n, lower) in [(2_000, 0.5), (20_000, 0.3), (100_000, 0.3), (6_400, 0.05)] {
        let (x, y) = encoder(n);
        let opts = FitOptions { engine: Engine::Fourier, ..fixed.clone() };
        let mut model = None;
        let setup = best_of(3, &mut || {
            model = Some(
                GpModel::fit(
                    x.clone(),
                    y.clone(),
                    parse_kernel(&kernel(lower)).unwrap(),
                    Mean::Input(0),
                    Noise::gaussian(1e-10),
                    &opts,
                )
                .unwrap(),
            );
        });
        let m = model.unwrap();
        let k = m.report().engine.features;
        let theta = m.theta();
        let eval = best_of(3, &mut || {
            m.log_marginal_likelihood_at(&theta).unwrap();
        });
        let lattice = m.as_fourier().unwrap().basis().has_lattice();
        let predicted = COST_MODEL.fourier_seconds(n, k, 0, lattice, 1);
        println!(
            "{n:>6} {k:>6}   {eval:.5}   {:.2e}   {setup:.4}    {:.2}, {:.2}",
            eval / (k as f64).powi(3),
            (COST_MODEL.fourier_per_k3 * (k as f64).powi(3) + COST_MODEL.fourier_per_evaluation)
                / eval,
            predicted / setup
        );
    }
    dense_constants.sort_by(f64::total_cmp);
    println!(
        "\ndense s/N³ measured {:.2e}–{:.2e}; COST_MODEL.dense_per_n3 = {:.2e}",
        dense_constants[0],
        dense_constants[dense_constants.len() - 1],
        COST_MODEL.dense_per_n3
    );

    println!("\nauto for a 1-D periodic kernel (lengthscale ≥ 0.5), hyperparameters selected (one start, ≤ 60 iterations): measured fit seconds");
    println!("     N   auto      dense s   fourier s   auto picked the faster?");
    let opt = FitOptions {
        optimize: Some(OptimizeOptions {
            restarts: 0,
            max_iter: 60,
            seed: 0,
            ..OptimizeOptions::default()
        }),
        ..FitOptions::default()
    };
    for n in [30, 100, 300, 1000] {
        let (x, y) = encoder(n);
        let k = parse_kernel(&kernel(0.5)).unwrap();
        let plan = plan_engine(k.as_ref(), 1, n, NoiseForm::Iid, &opt).unwrap();
        let time = |engine: Engine| {
            best_of(2, &mut || {
                GpModel::fit(
                    x.clone(),
                    y.clone(),
                    k.clone(),
                    Mean::Input(0),
                    Noise::gaussian(1e-10),
                    &FitOptions { engine, ..opt.clone() },
                )
                .unwrap();
            })
        };
        let (d, f) = (time(Engine::Dense), time(Engine::Fourier));
        let faster = if d < f { "dense" } else { "fourier" };
        println!(
            "{n:>6}   {:<8}  {d:>8.4}   {f:>8.4}    {}",
            plan.choice.name,
            if plan.choice.name == faster || (d - f).abs() < 0.2 * d.min(f) { "yes" } else { "NO" }
        );
    }
}
