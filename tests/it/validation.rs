//! Cross-validation scores: fold assignment, band coverage and the band factor against direct
//! counts, and the same held-out predictions from every engine that fits the model exactly.

use crate::common;
#[cfg(target_arch = "wasm32")]
use wasm_bindgen_test::wasm_bindgen_test as test;

use cascal::gp::{band_scale, Engine, FitOptions, Folds, GpModel, Mean, Noise, Z90, Z99};
use cascal::kernels::parse_kernel;
use cascal::Points;
use common::{assert_close, lcg};
use serde_json::json;

/// Blocked folds: runs of `block` consecutive rows dealt round-robin; every row held once.
#[test]
fn blocked_folds_deal_runs_of_rows() {
    let folds = Folds::Blocked { folds: 3, block: 2 }.assign(14).unwrap();
    assert_eq!(folds[0], vec![0, 1, 6, 7, 12, 13]);
    assert_eq!(folds[1], vec![2, 3, 8, 9]);
    assert_eq!(folds[2], vec![4, 5, 10, 11]);
    let mut all: Vec<usize> = Folds::Shuffled { folds: 5, seed: 3 }.assign(23).unwrap().concat();
    all.sort();
    assert_eq!(all, (0..23).collect::<Vec<_>>());
    assert_eq!(Folds::blocked(5), Folds::Blocked { folds: 5, block: 1 });
}

/// The band factor: the least s ≥ 1 at which both bands hold their nominal share (found here
/// by bisection on a direct count), unless the residuals' spread asks for more: then s makes
/// mean r² / (s'² latent + noise) = 1 at s' = s / (t_{0.995, m−1} / z_{0.995}), with the
/// Student-t quantile t_{0.995, 199} = 2.600760 (scipy.stats.t.ppf(0.995, 199)).
#[test]
fn band_scale_is_the_least_factor_that_makes_both_bands_hold() {
    let n = 200;
    let u = lcg(5, 3 * n);
    let latent: Vec<f64> = (0..n).map(|i| 0.2 + u[n + i]).collect();
    let noise: Vec<f64> = (0..n).map(|i| 0.3 * u[2 * n + i]).collect();
    let share = |r: &[f64], s: f64, z: f64| {
        (0..n).filter(|&i| r[i].abs() <= z * (s * s * latent[i] + noise[i]).sqrt()).count() as f64
            / n as f64
    };
    let bisect = |f: &dyn Fn(f64) -> bool| {
        let (mut lo, mut hi): (f64, f64) = (1e-3, 1e3);
        for _ in 0..200 {
            let mid = (lo * hi).sqrt();
            if f(mid) {
                hi = mid
            } else {
                lo = mid
            }
        }
        hi
    };
    // heavy tails: a few residuals far out set the 99 % level
    let tails: Vec<f64> =
        (0..n).map(|i| (u[i] - 0.5) * if i % 37 == 0 { 30.0 } else { 1.0 }).collect();
    let holds = |s: f64| share(&tails, s, Z90) >= 0.90 && share(&tails, s, Z99) >= 0.99;
    let s = band_scale(&tails, &latent, &noise);
    assert_close(s, bisect(&holds), 1e-9, 0.0, "band factor (tails)");
    assert!(holds(s) && !holds(s * (1.0 - 1e-6)));
    // uniform residuals: the spread sets it
    let spread: Vec<f64> = (0..n).map(|i| (u[i] - 0.5) * 6.0).collect();
    let mean_z2 = |s: f64| {
        (0..n).map(|i| spread[i].powi(2) / (s * s * latent[i] + noise[i])).sum::<f64>() / n as f64
    };
    let s = band_scale(&spread, &latent, &noise);
    let expected = bisect(&|s| mean_z2(s) <= 1.0) * 2.600_760 / Z99;
    assert_close(s, expected, 1e-4, 0.0, "band factor (spread)");
    assert!(share(&spread, s, Z99) >= 0.99);
    // residuals already inside both bands: no widening
    let small: Vec<f64> = spread.iter().map(|r| r * 1e-3).collect();
    assert_eq!(band_scale(&small, &latent, &noise), 1.0);
}

/// One model, three engines: the dense, state-space and Fourier engines predict the same
/// held-out means and variances, so their CV scores agree.
#[test]
fn every_engine_scores_the_same_model_alike() {
    let n = 120;
    let x: Vec<f64> = (0..n).map(|i| i as f64 * std::f64::consts::TAU / n as f64).collect();
    let u = lcg(11, n);
    let y: Vec<f64> = x.iter().zip(&u).map(|(x, u)| (2.0 * x).sin() + 0.1 * (u - 0.5)).collect();
    let kernel = json!({"type": "periodic", "variance": 1.0, "lengthscale": 0.8,
                        "period": std::f64::consts::TAU, "fixed": ["period"],
                        "bounds": {"lengthscale": [0.5, 10.0]}});
    let fit = |engine| {
        GpModel::fit(
            Points::new(x.clone(), 1, "x").unwrap(),
            y.clone(),
            parse_kernel(&kernel).unwrap(),
            Mean::Zero,
            Noise::gaussian(1e-3),
            &FitOptions { optimize: None, engine, ..FitOptions::default() },
        )
        .unwrap()
    };
    let folds = Folds::blocked(5);
    let dense = fit(Engine::Dense).cross_validate_folds(&folds).unwrap();
    assert_eq!(dense.block, Some(1));
    for engine in [Engine::StateSpace, Engine::Fourier] {
        let other = fit(engine).cross_validate_folds(&folds).unwrap();
        assert_close(other.rms, dense.rms, 1e-6, 1e-12, &format!("{engine} CV RMS"));
        assert_eq!(other.coverage99, dense.coverage99, "{engine} 99 % coverage");
        assert_close(other.band_scale, dense.band_scale, 1e-5, 0.0, &format!("{engine} factor"));
    }
}

/// Data drawn from the model's own prior: the CV bands hold about as often as they claim.
#[test]
fn bands_of_a_well_specified_model_hold_at_their_nominal_rate() {
    let n = 400;
    let x: Vec<f64> = (0..n).map(|i| i as f64 * 0.05).collect();
    // a Matérn-1/2 path (an Ornstein–Uhlenbeck process, exact AR(1) steps) plus noise
    let (ell, sf2, sn2): (f64, f64, f64) = (0.5, 1.0, 0.01);
    let u = lcg(21, 2 * n);
    let e = lcg(22, 2 * n);
    let normal =
        |a: f64, b: f64| (-2.0 * a.max(1e-300).ln()).sqrt() * (std::f64::consts::TAU * b).cos();
    let rho = (-0.05 / ell).exp();
    let mut f = normal(u[0], u[1]) * sf2.sqrt();
    let mut y = Vec::with_capacity(n);
    for i in 0..n {
        if i > 0 {
            f = rho * f + (sf2 * (1.0 - rho * rho)).sqrt() * normal(u[2 * i], u[2 * i + 1]);
        }
        y.push(f + sn2.sqrt() * normal(e[2 * i], e[2 * i + 1]));
    }
    let m = GpModel::fit(
        Points::new(x, 1, "x").unwrap(),
        y,
        parse_kernel(&json!({"type": "matern12", "variance": sf2, "lengthscale": ell})).unwrap(),
        Mean::Zero,
        Noise::gaussian(sn2),
        &FitOptions { optimize: None, engine: Engine::Dense, ..FitOptions::default() },
    )
    .unwrap();
    let cv = m.cross_validate_folds(&Folds::Shuffled { folds: 5, seed: 1 }).unwrap();
    assert!((0.85..=0.95).contains(&cv.coverage90), "90 % band holds {}", cv.coverage90);
    assert!(cv.coverage99 >= 0.97, "99 % band holds {}", cv.coverage99);
    assert!(cv.band_scale < 1.3, "factor {}", cv.band_scale);
}

/// The white-scatter estimate recovers the noise of a smooth curve, replicates included, and
/// is blind to a straight line; the two-gap decomposition inverts its own closed form.
#[test]
fn white_scatter_and_the_interpolation_error_parts() {
    use cascal::gp::{gapless_variance, interpolation_error_parts, white_variance};
    let n = 4000;
    let sigma = 1e-3;
    let x: Vec<f64> = (0..n).map(|i| (i / 2) as f64 * 1e-3).collect(); // every input twice
    let mut state = 7u64;
    let mut normal = || {
        // Box–Muller from a 64-bit LCG
        let mut u = || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((state >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        };
        let (a, b) = (u(), u());
        (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
    };
    let y: Vec<f64> = x.iter().map(|t| (3.0 * t).sin() + 2.0 * t + sigma * normal()).collect();
    let p = Points::new(x.clone(), 1, "x").unwrap();
    let w = white_variance(&p, &y);
    assert!((w / (sigma * sigma) - 1.0).abs() < 0.08, "white variance {w:e}");
    let line: Vec<f64> = x.iter().map(|t| 0.5 - 3.0 * t).collect();
    assert!(white_variance(&p, &line) < 1e-20);
    // e² = W (1 + t² + (1 − t)²) + B t (1 − t) g at (t, g) = (½, 2) and (⅓, 3)
    let (w0, b0) = (2.0e-6_f64, 5.0e-6_f64);
    let single = (1.5 * w0 + 0.5 * b0).sqrt();
    let paired = (14.0 / 9.0 * w0 + 2.0 / 3.0 * b0).sqrt();
    let (w1, b1) = interpolation_error_parts(single, paired);
    assert_close(w1, w0, 1e-9, 0.0, "W");
    assert_close(b1, b0, 1e-9, 0.0, "B");
    assert_close(gapless_variance(single, paired), 2.0 * w0, 1e-9, 0.0, "2W");
    // pure wander: no white part, never a negative one
    let (w2, _) = interpolation_error_parts((0.5 * b0).sqrt(), (2.0 / 3.0 * b0).sqrt());
    assert!(w2.abs() < 1e-18, "{w2:e}");
    assert!(interpolation_error_parts(1.0, 0.1).0 >= 0.0);
}

/// Blocked folds on one input never hold out its least or greatest input; a calibrated band
/// carries its floor in every variance and covariance the model hands out.
#[test]
fn folds_keep_the_ends_and_the_band_carries_its_floor() {
    let n = 40;
    let x: Vec<f64> = (0..n).map(|i| ((i * 17) % n) as f64 * 0.1).collect(); // shuffled order
    let p = Points::new(x.clone(), 1, "x").unwrap();
    let held = Folds::blocked(5).assign_within_range(&p).unwrap();
    let rows: Vec<usize> = held.iter().flatten().copied().collect();
    assert_eq!(rows.len(), n - 2);
    let lo = (0..n).min_by(|&a, &b| x[a].total_cmp(&x[b])).unwrap();
    let hi = (0..n).max_by(|&a, &b| x[a].total_cmp(&x[b])).unwrap();
    assert!(!rows.contains(&lo) && !rows.contains(&hi));
    let y: Vec<f64> = x.iter().map(|t| (2.0 * t).sin()).collect();
    let kernel = cascal::kernels::parse_kernel(&serde_json::json!(
        {"type": "matern32", "variance": 1.0, "lengthscale": 0.5}))
    .unwrap();
    let m = GpModel::fit(
        p.clone(),
        y,
        kernel,
        Mean::Zero,
        Noise::gaussian(1e-4),
        &FitOptions { optimize: None, ..FitOptions::default() },
    )
    .unwrap();
    let q = Points::new(vec![0.05, 1.23, 2.5], 1, "q").unwrap();
    let raw = m.predict(&q, true).unwrap();
    let banded = m.clone().with_band(2.0, 3e-3).unwrap();
    let b = banded.predict(&q, true).unwrap();
    for i in 0..3 {
        assert_close(b.variance[i], 4.0 * raw.variance[i] + 3e-3, 1e-12, 0.0, "variance");
        let (rc, bc) = (raw.cov.as_ref().unwrap(), b.cov.as_ref().unwrap());
        for j in 0..3 {
            let want = 4.0 * rc[i * 3 + j] + if i == j { 3e-3 } else { 0.0 };
            assert_close(bc[i * 3 + j], want, 1e-12, 1e-18, "covariance");
        }
    }
    assert!(banded.predictive_mean_and_factor(&q, 1e-9, 10).unwrap().1.is_none());
    assert!(m.clone().with_band(1.0, -1.0).is_err() && m.with_band(0.5, 0.0).is_err());
}
