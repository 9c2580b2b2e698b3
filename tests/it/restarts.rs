//! Restarts of the hyperparameter optimisation (thesis §2.4.5): seeded starts inside the
//! bounds, "auto" restarts that stop once k starts agree, grouping of distinct optima (θ of
//! one covariance are one optimum) with the multi-modal warning, and data-informed starts
//! that find the best optimum more often than log-uniform ones.
#[cfg(target_arch = "wasm32")]
use wasm_bindgen_test::wasm_bindgen_test as test;

use crate::common;

use cascal::gp::{informed_starts, DataScales, FitOptions, FixedNoise, GpModel, Mean, Noise};
use cascal::kernels::parse_kernel;
use cascal::optimize::{
    draw_starts, maximize, maximize_from, OptimizeOptions, StartDistribution, StartPrior,
};
use cascal::Points;
use common::{two_scale_data, AMBIGUOUS, QUIET};
use serde_json::json;

fn quadratic(c: Vec<f64>) -> impl Fn(&[f64]) -> cascal::Result<(f64, Vec<f64>)> {
    move |t: &[f64]| {
        let v = -t.iter().zip(&c).map(|(t, c)| (t - c).powi(2)).sum::<f64>();
        Ok((v, t.iter().zip(&c).map(|(t, c)| -2.0 * (t - c)).collect()))
    }
}

#[test]
fn starts_are_reproducible_from_the_seed_and_inside_the_bounds() {
    let bounds = [(-3.0, 3.0), (0.0, 10.0), (-20.0, -19.0), (1.0, 1.0)];
    // centres outside the box and spreads far wider than it: truncation keeps them inside
    let normal = StartDistribution::Normal(vec![
        StartPrior { centre: 5.0, spread: 4.0 },
        StartPrior { centre: 2.0, spread: 0.5 },
        StartPrior { centre: 0.0, spread: 100.0 },
        StartPrior { centre: 1.0, spread: 1.0 },
    ]);
    for dist in [&StartDistribution::LogUniform, &normal] {
        let a = draw_starts(dist, &bounds, 7, 50);
        assert_eq!(a, draw_starts(dist, &bounds, 7, 50));
        assert_eq!(a[..5], draw_starts(dist, &bounds, 7, 5)[..]);
        assert_ne!(a, draw_starts(dist, &bounds, 8, 50));
        for s in &a {
            for (t, (lo, hi)) in s.iter().zip(&bounds) {
                assert!(*lo <= *t && *t <= *hi, "{t} outside [{lo}, {hi}]");
            }
        }
    }
    // the normal draws concentrate around their centre (coordinate 1: 2 ± 0.5)
    let b = draw_starts(&normal, &bounds, 1, 400);
    let mean = b.iter().map(|s| s[1]).sum::<f64>() / 400.0;
    assert!((mean - 2.0).abs() < 0.1, "{mean}");
    // a GP fit's starts: same seed, same starts; every start inside the bounds
    let fit = |seed| {
        let (x, y) = two_scale_data(60, QUIET);
        let m = GpModel::fit(
            Points::from_column(x, "x").unwrap(),
            y,
            parse_kernel(&json!({"type": "se", "variance": 1.0, "lengthscale": 0.1})).unwrap(),
            Mean::Zero,
            Noise::gaussian(1e-2),
            &FitOptions {
                optimize: Some(OptimizeOptions { restarts: 3, seed, ..OptimizeOptions::default() }),
                ..FitOptions::default()
            },
        )
        .unwrap();
        let bounds = m.bounds();
        let r = m.report().optimizer.clone().unwrap();
        for s in &r.starts {
            for (t, (lo, hi)) in s.start.iter().zip(&bounds) {
                assert!(*lo <= *t && *t <= *hi, "{t} outside [{lo}, {hi}]");
            }
        }
        r.starts.iter().map(|s| s.start.clone()).collect::<Vec<_>>()
    };
    assert_eq!(fit(3), fit(3));
    assert_ne!(fit(3), fit(4));
}

#[test]
fn auto_restarts_stop_once_k_starts_agree() {
    let f = quadratic(vec![0.3, -1.2]);
    let bounds = [(-5.0, 5.0), (-5.0, 5.0)];
    for k in [1, 2, 3, 5] {
        let o = OptimizeOptions::auto(k, 10);
        let r = maximize(&f, &[0.0, 0.0], &bounds, &o).unwrap();
        assert_eq!(r.starts.len(), k, "{k}: {:?}", r.stop);
        assert_eq!(r.optima.len(), 1, "{:?}", r.optima);
        assert_eq!(r.optima[0].starts.len(), k);
        assert!(r.stop.starts_with("auto: the best optimum was reached by"), "{}", r.stop);
    }
    // two equal maxima at ±2 in θ_0: the cap ends it when agreement asks for more starts
    // than there are
    let twin = |t: &[f64]| -> cascal::Result<(f64, Vec<f64>)> {
        let (a, b) = ((t[0] - 2.0).powi(2), (t[0] + 2.0).powi(2));
        Ok((-a * b, vec![-2.0 * (t[0] - 2.0) * b - 2.0 * (t[0] + 2.0) * a]))
    };
    let r = maximize(&twin, &[0.5], &[(-5.0, 5.0)], &OptimizeOptions::auto(20, 4)).unwrap();
    assert_eq!(r.starts.len(), 5);
    assert!(r.stop.starts_with("auto: cap of 4 restarts"), "{}", r.stop);
    assert_eq!(r.optima.len(), 2, "{:?}", r.optima);
    assert_eq!(r.optima.iter().map(|o| o.starts.len()).sum::<usize>(), 5);
    // equal optima with a dip between them: competing
    let (a, b) = r.competing_optima().expect("two competing optima");
    assert!((a.theta[0].abs() - 2.0).abs() < 1e-3 && (b.theta[0].abs() - 2.0).abs() < 1e-3);
    assert!(b.midpoint_value.unwrap() < -15.0, "{:?}", b.midpoint_value);
}

#[test]
fn per_start_evaluation_cap_ends_a_start_at_its_best_point() {
    let f = quadratic(vec![0.3, -1.2, 2.0]);
    let o = OptimizeOptions { restarts: 1, max_evaluations: 3, ..OptimizeOptions::default() };
    let r = maximize(&f, &[-4.0, 4.0, -4.0], &[(-5.0, 5.0); 3], &o).unwrap();
    for s in &r.starts {
        assert!(s.evaluations <= 3, "{s:?}");
        assert!(s.termination.contains("evaluation cap (3)"), "{}", s.termination);
        assert!(s.value.is_finite());
    }
}

fn fit_with_restarts(
    (x, y): (Vec<f64>, Vec<f64>),
    kernel: serde_json::Value,
    noise: f64,
    optimize: OptimizeOptions,
) -> GpModel {
    GpModel::fit(
        Points::from_column(x, "x").unwrap(),
        y,
        parse_kernel(&kernel).unwrap(),
        Mean::Zero,
        Noise::gaussian(noise),
        &FitOptions { optimize: Some(optimize), ..FitOptions::default() },
    )
    .unwrap()
}

#[test]
fn ripple_as_signal_or_as_noise_is_reported_as_a_multimodal_likelihood() {
    let m = fit_with_restarts(
        two_scale_data(80, AMBIGUOUS),
        json!({"type": "se", "variance": 1.0, "lengthscale": 0.3}),
        1e-4,
        OptimizeOptions { restarts: 8, seed: 1, ..OptimizeOptions::default() },
    );
    let r = m.report().optimizer.as_ref().unwrap();
    let (a, b) = r.competing_optima().expect("competing optima");
    assert!(a.value - b.value < 2.0, "{} vs {}", a.value, b.value);
    // one optimum has the ripple in its lengthscale, the other in its noise
    let (la, lb) = (a.theta[1].exp(), b.theta[1].exp());
    assert!(la.max(lb) / la.min(lb) > 5.0, "lengthscales {la} and {lb}");
    let w = m
        .report()
        .warnings
        .iter()
        .find(|w| w.contains("multi-modal"))
        .unwrap_or_else(|| panic!("{:?}", m.report().warnings));
    for name in ["kernel.lengthscale", "noise.variance"] {
        assert!(w.contains(name), "{w}");
    }
    assert!(
        w.contains(&format!("{:.4}", a.value)) && w.contains(&format!("{:.4}", b.value)),
        "{w}"
    );
    // the report round-trips through the model file with its optima
    let back = GpModel::from_json(&m.to_json()).unwrap();
    assert_eq!(back.report().optimizer.as_ref().unwrap().optima, r.optima);
}

#[test]
fn swapped_roles_of_a_sum_of_two_se_are_one_optimum() {
    // se + se on a slow drift plus a fast ripple: (terms[0] slow, terms[1] fast) and the
    // swapped assignment are different θ of one covariance, so one model, not two optima
    let kernel = json!({"type": "sum", "terms": [
        {"type": "se", "variance": 1.0, "lengthscale": 0.3},
        {"type": "se", "variance": 0.1, "lengthscale": 0.03}]});
    let fixed = OptimizeOptions { restarts: 8, seed: 1, ..OptimizeOptions::default() };
    let m = fit_with_restarts(two_scale_data(80, QUIET), kernel.clone(), 1e-4, fixed);
    let r = m.report().optimizer.as_ref().unwrap();
    let best = &r.optima[0];
    let slow_first = |i: usize| r.starts[i].theta[1] > r.starts[i].theta[3];
    assert!(
        best.starts.iter().any(|&i| slow_first(i)) && best.starts.iter().any(|&i| !slow_first(i)),
        "both assignments in the best optimum: {:?}",
        best.starts.iter().map(|&i| &r.starts[i].theta).collect::<Vec<_>>()
    );
    // and no optimum is another's swap (the other optima are different models, e.g. the
    // slow term gone)
    let swap = |t: &[f64]| vec![t[2], t[3], t[0], t[1], t[4]];
    for (i, a) in r.optima.iter().enumerate() {
        for b in &r.optima[i + 1..] {
            let d =
                swap(&a.theta).iter().zip(&b.theta).map(|(p, q)| (p - q).abs()).fold(0.0, f64::max);
            assert!(d > 0.1, "optima {:?} and {:?} are swaps", a.theta, b.theta);
        }
    }
    // "auto" counts both assignments as agreeing
    let auto = OptimizeOptions { seed: 1, ..OptimizeOptions::auto(2, 10) };
    let a = fit_with_restarts(two_scale_data(80, QUIET), kernel, 1e-4, auto);
    let ra = a.report().optimizer.as_ref().unwrap();
    assert!(ra.stop.starts_with("auto: the best optimum was reached by 2"), "{}", ra.stop);
    assert!(ra.starts.len() < 11, "{} starts", ra.starts.len());
}

#[test]
fn same_covariance_is_a_symmetrised_kl_divergence_below_a_hundredth_of_a_nat() {
    // white kernel + learned noise: C = (v + σ²) I on all 50 rows, so between totals s_a and
    // s_b the symmetrised divergence is N/2 (r + 1/r − 2) = 25 (r − 1)²/r with r = s_a / s_b
    let n = 50;
    let x = Points::from_column((0..n).map(|k| k as f64).collect(), "x").unwrap();
    let white = parse_kernel(&json!({"type": "white", "variance": 0.5})).unwrap();
    let same = cascal::gp::same_covariance(white.as_ref(), &Noise::gaussian(0.5), &x);
    let theta = |v: f64, s2: f64| vec![v.ln(), s2.ln()];
    let j = |r: f64| 25.0 * (r - 1.0).powi(2) / r;
    assert!(j(1.012) < cascal::gp::SAME_MODEL_NATS && j(1.025) > cascal::gp::SAME_MODEL_NATS);
    assert!(same(&theta(0.3, 0.7), &theta(0.6, 0.4)), "the same total variance");
    assert!(same(&theta(0.3, 0.7), &theta(0.312, 0.7)), "J = {}", j(1.012));
    assert!(!same(&theta(0.3, 0.7), &theta(0.325, 0.7)), "J = {}", j(1.025));
    assert!(same(&theta(0.3, 0.7), &theta(0.312, 0.7)), "asked again: the kept answer");
    // given noise 2 I on top (per point, as a full covariance, as F Fᵀ with F = √2 I): the
    // totals 3 and 3.025 are r = 1.0083 apart, J = 0.0017, the same model
    let two = FixedNoise::Full {
        n,
        cov: (0..n * n).map(|k| if k % (n + 1) == 0 { 2.0 } else { 0.0 }).collect(),
    };
    let root_two =
        FixedNoise::LowRank(faer::Mat::from_fn(
            n,
            n,
            |i, k| if i == k { 2f64.sqrt() } else { 0.0 },
        ));
    for fixed in [FixedNoise::PerPoint(vec![2.0; n]), two, root_two] {
        let given = Noise { fixed, ..Noise::gaussian(0.5) };
        let same = cascal::gp::same_covariance(white.as_ref(), &given, &x);
        assert!(j(3.025 / 3.0) < cascal::gp::SAME_MODEL_NATS);
        assert!(same(&theta(0.3, 0.7), &theta(0.325, 0.7)), "{:?}", given.fixed);
        assert!(!same(&theta(0.3, 0.7), &theta(0.4, 0.7)), "J = {}", j(3.1 / 3.0));
    }
    // a different correlation is a different model at any variance
    let se = parse_kernel(&json!({"type": "se", "variance": 1.0, "lengthscale": 1.0})).unwrap();
    let same = cascal::gp::same_covariance(se.as_ref(), &Noise::gaussian(0.1), &x);
    assert!(same(&[0.0, 0.0, 0.1f64.ln()], &[0.0, 0.0, 0.1f64.ln()]));
    assert!(!same(&[0.0, 0.0, 0.1f64.ln()], &[0.0, 0.2, 0.1f64.ln()]));
}

#[test]
fn model_files_without_optima_still_load() {
    let (x, y) = two_scale_data(20, QUIET);
    let m = GpModel::fit(
        Points::from_column(x, "x").unwrap(),
        y,
        parse_kernel(&json!({"type": "se"})).unwrap(),
        Mean::Zero,
        Noise::gaussian(1e-2),
        &FitOptions::default(),
    )
    .unwrap();
    let mut v = m.to_json();
    let opt = v.pointer_mut("/fit/optimizer").and_then(|o| o.as_object_mut());
    let opt = opt.unwrap_or_else(|| panic!("{}", serde_json::to_string(&m.to_json()).unwrap()));
    opt.remove("optima");
    opt.remove("stop");
    let back = GpModel::from_json(&v).unwrap();
    assert!(back.report().optimizer.as_ref().unwrap().optima.is_empty());
}

#[test]
fn informed_starts_reach_the_best_optimum_more_often_than_log_uniform_ones() {
    // The gp_fit data (three periods plus a ripple) with an SE kernel whose given start is
    // far off (lengthscale 100: a constant). One random restart per seed; how often does the
    // best of the two starts reach the best optimum found over all runs?
    let n = 120;
    let x: Vec<f64> = (0..n).map(|k| k as f64 / (n - 1) as f64).collect();
    let y: Vec<f64> = x
        .iter()
        .enumerate()
        .map(|(k, &t)| {
            (2.0 * std::f64::consts::PI * 3.0 * t).sin()
                + 0.3 * (2.0 * std::f64::consts::PI * 7.3 * t + 0.4).sin()
                + 0.05 * (1234.567 * k as f64).sin()
        })
        .collect();
    let kernel =
        parse_kernel(&json!({"type": "se", "variance": 1.0, "lengthscale": 100.0})).unwrap();
    let mut noise = Noise::gaussian(1.0);
    noise.learned.as_mut().unwrap().bounds = (1e-5, 1e5);
    let xp = Points::from_column(x, "x").unwrap();
    let m = GpModel::fit(
        xp.clone(),
        y.clone(),
        kernel.clone(),
        Mean::Zero,
        noise.clone(),
        &FitOptions { optimize: None, ..FitOptions::default() },
    )
    .unwrap();
    let f = |t: &[f64]| m.log_marginal_likelihood_at(t);
    let theta0 = m.theta();
    let bounds = m.bounds();
    let informed = informed_starts(m.kernel(), true, &DataScales::of(&xp, &y), &bounds);
    let seeds = 20;
    let run = |dist: &StartDistribution| -> Vec<f64> {
        (0..seeds)
            .map(|seed| {
                let o = OptimizeOptions { restarts: 1, seed, ..OptimizeOptions::default() };
                maximize_from(&f, &theta0, &bounds, dist, &o).unwrap().value
            })
            .collect()
    };
    let uniform = run(&StartDistribution::LogUniform);
    let data = run(&informed);
    let best = uniform.iter().chain(&data).cloned().fold(f64::NEG_INFINITY, f64::max);
    let hits = |v: &[f64]| v.iter().filter(|l| best - **l < 1e-3 * best.abs().max(1.0)).count();
    let (hu, hd) = (hits(&uniform), hits(&data));
    println!("best LML {best:.4}: log-uniform {hu}/{seeds}, data-informed {hd}/{seeds}");
    // measured: log-uniform 5 of 20, data-informed 15 of 20
    assert!(hd >= 2 * hu, "log-uniform {hu}, data-informed {hd}");
    assert!(hd >= seeds as usize * 3 / 4, "data-informed {hd} of {seeds}");
    assert!(hu < seeds as usize, "log-uniform should miss sometimes: {hu} of {seeds}");
    // the direct check through maximize (log-uniform) agrees with maximize_from's default
    let o = OptimizeOptions { restarts: 1, seed: 0, ..OptimizeOptions::default() };
    assert_eq!(
        maximize(&f, &theta0, &bounds, &o).unwrap(),
        maximize_from(&f, &theta0, &bounds, &StartDistribution::LogUniform, &o).unwrap()
    );
}

#[test]
fn a_model_moves_to_another_optimum_without_refitting() {
    let (x, y) = two_scale_data(80, AMBIGUOUS);
    let kernel = parse_kernel(&json!({"type": "se", "variance": 1.0, "lengthscale": 0.3})).unwrap();
    let x = Points::from_column(x, "x").unwrap();
    let options = FitOptions {
        optimize: Some(OptimizeOptions { restarts: 8, seed: 1, ..OptimizeOptions::default() }),
        ..FitOptions::default()
    };
    let m = GpModel::fit(x.clone(), y.clone(), kernel, Mean::Zero, Noise::gaussian(1e-4), &options)
        .unwrap();
    let r = m.report().optimizer.clone().unwrap();
    assert!(r.optima.len() >= 2, "{:?}", r.optima);
    assert_eq!(m.report().optimum, 0);
    let xq = Points::from_column((0..7).map(|k| k as f64 / 6.0 + 0.01).collect(), "xq").unwrap();

    // optimum 0 is the fitted model itself
    let same = m.at_optimum(0).unwrap();
    let (p, q) = (m.predict(&xq, false).unwrap(), same.predict(&xq, false).unwrap());
    for i in 0..p.mean.len() {
        assert!((p.mean[i] - q.mean[i]).abs() <= 1e-12 * (1.0 + p.mean[i].abs()));
        assert!((p.variance[i] - q.variance[i]).abs() <= 1e-10 * p.variance[i]);
    }

    // optimum 1: its θ and log marginal likelihood, and the same posterior as conditioning
    // the spec at that θ directly
    let other = m.at_optimum(1).unwrap();
    assert_eq!(other.report().optimum, 1);
    assert_eq!(other.report().optimizer.as_ref().unwrap().optima, r.optima);
    let o = &r.optima[1];
    for (a, b) in other.theta().iter().zip(&o.theta) {
        assert!((a - b).abs() < 1e-12, "{:?} vs {:?}", other.theta(), o.theta);
    }
    assert!(
        (other.log_marginal_likelihood() - o.value).abs() < 1e-8 * o.value.abs().max(1.0),
        "{} vs {}",
        other.log_marginal_likelihood(),
        o.value
    );
    assert!(other.report().warnings.iter().any(|w| w.contains("not its best")));
    let direct = GpModel::fit(
        x,
        y,
        other.kernel().clone_box(),
        Mean::Zero,
        other.noise().clone(),
        &FitOptions { optimize: None, ..FitOptions::default() },
    )
    .unwrap();
    let (p, q) = (direct.predict(&xq, false).unwrap(), other.predict(&xq, false).unwrap());
    for i in 0..p.mean.len() {
        assert!((p.mean[i] - q.mean[i]).abs() <= 1e-12 * (1.0 + p.mean[i].abs()));
    }
    // the choice survives the model file; a bad index names the field
    let back = GpModel::from_json(&other.to_json()).unwrap();
    assert_eq!(back.report().optimum, 1);
    let err = m.at_optimum(r.optima.len()).unwrap_err().to_string();
    assert!(err.contains("optimum") && err.contains("distinct optima"), "{err}");
    let kept = GpModel::fit(
        Points::from_column(vec![0.0, 1.0, 2.0], "x").unwrap(),
        vec![0.0, 1.0, 0.0],
        parse_kernel(&json!({"type": "se"})).unwrap(),
        Mean::Zero,
        Noise::gaussian(1e-4),
        &FitOptions { optimize: None, ..FitOptions::default() },
    )
    .unwrap();
    assert!(kept.at_optimum(0).unwrap_err().to_string().contains("optimised"));
}
