//! `cascal demo`: fit the bundled demo calibration (a bench against a reference, one axis)
//! and print what a calibration engineer looks at first.

use cascal::gp::FitRequest;
use cascal::io::{parse_csv, CsvOptions};
use cascal::kernels::KernelNode;
use clap::Args;
use serde_json::json;

const DEMO_CSV: &str = include_str!("../../../web/demo/bench_vs_reference.csv");

#[derive(Args)]
pub struct DemoArgs {
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
}

pub fn demo(a: DemoArgs) -> Result<String, String> {
    let table = parse_csv(DEMO_CSV, "web/demo/bench_vs_reference.csv", &CsvOptions::default())
        .map_err(|e| e.to_string())?;
    let y2 = table.column("y2").ok_or("demo data lacks y2")?.to_vec();
    let y3 = table.column("y3").ok_or("demo data lacks y3")?.to_vec();
    // Calibration mean m(y2) = y2 (thesis §2.4.4); a 2π-periodic kernel for a rotary axis.
    let req = json!({
        "x": y2, "y": y3,
        "kernel": {"type": "periodic", "period": std::f64::consts::TAU, "variance": 1e-6, "lengthscale": 1.0,
                   "fixed": ["period"], "bounds": {"variance": [1e-12, 1e-2], "lengthscale": [0.05, 20.0]}},
        "mean": {"type": "input", "dim": 0},
        "noise": {"type": "gaussian", "variance": 1e-8, "bounds": [1e-14, 1e-4]},
        "optimize": {"restarts": 4, "seed": a.seed},
    });
    let model = FitRequest::from_json(&req).and_then(FitRequest::fit).map_err(|e| e.to_string())?;
    // the fitted kernel is the one periodic leaf of the request; its scalar variance and
    // lengthscale are printed (NaN if the kernel were of another form)
    let scalar = |name: &str| match model.kernel().node() {
        KernelNode::Leaf(l) => l
            .core
            .params
            .iter()
            .find(|p| p.name == name && !p.per_dim)
            .map_or(f64::NAN, |p| p.values[0]),
        _ => f64::NAN,
    };
    let x = cascal::Points::from_column(y2.clone(), "y2").map_err(|e| e.to_string())?;
    let p = model.predict(&x, false).map_err(|e| e.to_string())?;
    let raw_rms =
        (y2.iter().zip(&y3).map(|(a, b)| (b - a).powi(2)).sum::<f64>() / y2.len() as f64).sqrt();
    let res_rms = (p.mean.iter().zip(&y3).map(|(a, b)| (b - a).powi(2)).sum::<f64>()
        / y2.len() as f64)
        .sqrt();
    let grid: Vec<f64> = (0..720).map(|i| i as f64 * std::f64::consts::TAU / 720.0).collect();
    let pg = model
        .predict(&cascal::Points::from_column(grid, "grid").map_err(|e| e.to_string())?, false)
        .map_err(|e| e.to_string())?;
    let max_sigma = pg.variance.iter().fold(0.0f64, |m, v| m.max(v.sqrt()));
    Ok(format!(
        "demo: bench vs reference, {} points | error before calibration {:.3e} rad RMS, residual after {:.3e} rad RMS | \
         kernel variance {:.3e}, lengthscale {:.3}, noise variance {:.3e}, LML {:.2}, jitter {:.1e} | largest 1σ over the turn {:.3e} rad",
        y2.len(),
        raw_rms,
        res_rms,
        scalar("variance"),
        scalar("lengthscale"),
        model.noise().homoscedastic_variance(),
        model.log_marginal_likelihood(),
        model.jitter(),
        max_sigma
    ))
}
