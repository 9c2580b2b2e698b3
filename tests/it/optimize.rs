//! The bound-constrained maximiser (crate/optimize) on objectives with known maxima: interior,
//! on a bound, and starting on a bound; the active set must end at the exact bound where the
//! gradient presses against it (KKT), release a coordinate that starts on a bound but is
//! pulled inside, and not crawl towards a bound through the logistic map.
#[cfg(target_arch = "wasm32")]
use wasm_bindgen_test::wasm_bindgen_test as test;

use cascal::optimize::{maximize, OptimizeOptions};

/// f(θ) = −Σ w_i (θ_i − c_i)², maximum at c (clipped to the box when c lies outside).
fn quadratic(c: Vec<f64>, w: Vec<f64>) -> impl Fn(&[f64]) -> cascal::Result<(f64, Vec<f64>)> {
    move |t: &[f64]| {
        let v = -t.iter().zip(&c).zip(&w).map(|((t, c), w)| w * (t - c).powi(2)).sum::<f64>();
        let g = t.iter().zip(&c).zip(&w).map(|((t, c), w)| -2.0 * w * (t - c)).collect();
        Ok((v, g))
    }
}

fn once() -> OptimizeOptions {
    OptimizeOptions { restarts: 0, max_iter: 200, seed: 0, ..OptimizeOptions::default() }
}

#[test]
fn interior_maximum_is_found() {
    let f = quadratic(vec![0.3, -1.2, 2.0], vec![1.0, 10.0, 0.1]);
    let r =
        maximize(&f, &[0.0, 0.0, 0.0], &[(-5.0, 5.0), (-5.0, 5.0), (-5.0, 5.0)], &once()).unwrap();
    // L-BFGS stops on a relative change of f of ~2e-9 of its start value (|f| ≈ 10 here)
    assert!(r.value > -1e-6, "{r:?}");
    for (t, c) in r.theta.iter().zip([0.3, -1.2, 2.0]) {
        assert!((t - c).abs() < 1e-2, "{:?}", r.theta);
    }
}

#[test]
fn maximum_beyond_a_bound_ends_exactly_on_it() {
    // c_1 = −9 lies below the bound −5, c_2 = 12 above 5: both must end on their bounds,
    // the interior coordinate at its maximum, and without crawling (few evaluations).
    let f = quadratic(vec![0.5, -9.0, 12.0], vec![1.0, 1.0, 1.0]);
    let r =
        maximize(&f, &[0.0, 0.0, 0.0], &[(-5.0, 5.0), (-5.0, 5.0), (-5.0, 5.0)], &once()).unwrap();
    assert_eq!(r.theta[1], -5.0, "{:?}", r);
    assert_eq!(r.theta[2], 5.0, "{:?}", r);
    assert!(r.value > -16.0 - 49.0 - 1e-6, "{r:?}");
    assert!((r.theta[0] - 0.5).abs() < 1e-3, "{:?}", r.theta);
    assert!(r.starts[0].evaluations < 40, "{} evaluations", r.starts[0].evaluations);
    assert!(r.starts[0].termination.contains("2 of 3 at a bound"), "{}", r.starts[0].termination);
}

#[test]
fn start_on_a_bound_is_released_when_the_maximum_is_inside() {
    // The old logistic map kept a coordinate that started on a bound there (σ' ≈ 1e-9).
    let f = quadratic(vec![1.0, -2.0], vec![1.0, 1.0]);
    let r = maximize(&f, &[-5.0, 5.0], &[(-5.0, 5.0), (-5.0, 5.0)], &once()).unwrap();
    assert!(r.value > -1e-6, "{r:?}");
    assert!((r.theta[0] - 1.0).abs() < 1e-3 && (r.theta[1] + 2.0).abs() < 1e-3, "{:?}", r);
}

#[test]
fn start_on_a_bound_stays_when_pressed_against_it() {
    let f = quadratic(vec![-7.0, 0.0], vec![1.0, 1.0]);
    let r = maximize(&f, &[-5.0, 3.0], &[(-5.0, 5.0), (-5.0, 5.0)], &once()).unwrap();
    assert_eq!(r.theta[0], -5.0);
    assert!(r.value > -4.0 - 1e-6, "{r:?}");
    assert!(r.theta[1].abs() < 1e-3, "{:?}", r.theta);
}

#[test]
fn after_pinning_a_coordinate_the_others_are_optimised_again() {
    // Coupled: the best θ_1 depends on θ_0, which ends on its bound 5 (unconstrained optimum
    // 9), so θ_1 must end at 5/2 + …, found only by optimising θ_1 with θ_0 held.
    let f = |t: &[f64]| -> cascal::Result<(f64, Vec<f64>)> {
        let (a, b) = (t[0] - 9.0, t[1] - 0.5 * t[0]);
        Ok((-a * a - 4.0 * b * b, vec![-2.0 * a + 4.0 * b, -8.0 * b]))
    };
    let r = maximize(&f, &[0.0, 0.0], &[(-5.0, 5.0), (-5.0, 5.0)], &once()).unwrap();
    assert_eq!(r.theta[0], 5.0, "{r:?}");
    assert!((r.theta[1] - 2.5).abs() < 1e-3, "{r:?}");
}

/// Σ_i log N(y_i | μ, e^s) for θ = (μ, s): maximum at μ = mean(y), e^s = mean((y − μ)²).
fn gaussian_rows(y: Vec<f64>) -> impl Fn(&[f64]) -> cascal::Result<(f64, Vec<f64>)> {
    move |t: &[f64]| {
        let (mu, s) = (t[0], t[1]);
        let w = (-s).exp();
        let q: f64 = y.iter().map(|v| (v - mu).powi(2)).sum();
        let v = -0.5 * (y.len() as f64 * s + w * q);
        let g = vec![w * y.iter().map(|v| v - mu).sum::<f64>(), -0.5 * (y.len() as f64 - w * q)];
        Ok((v, g))
    }
}

#[test]
fn subsampled_starts_refine_to_the_optimum_on_all_rows() {
    use cascal::optimize::{
        maximize_from, maximize_subsampled, StartDistribution, SubsampleReport,
    };
    let n = 20_000;
    let y: Vec<f64> = (0..n)
        .map(|i| 1.5 + 0.3 * ((i as f64 * 0.618_034).fract() - 0.5) + 0.01 * (i as f64).sin())
        .collect();
    let stride = 10;
    let subset: Vec<f64> = y.iter().copied().step_by(stride).collect();
    let (fine, coarse) = (gaussian_rows(y.clone()), gaussian_rows(subset.clone()));
    let bounds = [(-5.0, 5.0), (-12.0, 3.0)];
    let options = OptimizeOptions { restarts: 2, seed: 5, ..OptimizeOptions::default() };
    let sub = SubsampleReport {
        rows: subset.len(),
        total: n,
        stride,
        random: false,
        starts: 0,
        rejected: false,
    };
    let r = maximize_subsampled(
        (&coarse, sub),
        &fine,
        None,
        &[0.0, 0.0],
        &bounds,
        &StartDistribution::LogUniform,
        &options,
    )
    .unwrap();
    // closed form on all rows
    let mu = y.iter().sum::<f64>() / n as f64;
    let var = y.iter().map(|v| (v - mu).powi(2)).sum::<f64>() / n as f64;
    assert!((r.theta[0] - mu).abs() < 1e-6 * mu.abs(), "{:?} vs μ {mu}", r.theta);
    assert!((r.theta[1] - var.ln()).abs() < 1e-5, "{:?} vs ln σ² {}", r.theta, var.ln());
    assert_eq!(r.value, fine(&r.theta).unwrap().0);
    // the starts ran on the subset (their values are its likelihood), then one refinement
    let report = r.subsample.unwrap();
    assert_eq!(report, SubsampleReport { starts: 3, ..sub });
    assert_eq!(r.starts.len(), 4);
    for s in &r.starts[..3] {
        assert_eq!(s.value, coarse(&s.theta).unwrap().0);
    }
    assert_eq!(r.optima.len(), 1);
    assert_eq!(r.optima[0].starts, vec![3]);
    let best = r.starts[..3].iter().max_by(|a, b| a.value.total_cmp(&b.value)).unwrap();
    assert_eq!(r.starts[3].start, best.theta);
    assert!(r.stop.contains("on 2000 of 20000 rows (one in 10)"), "{}", r.stop);
    // the refinement started from the subset's curvature needs fewer evaluations than a cold
    // start of the same objective from the same point
    let cold = maximize_from(
        &fine,
        &r.starts[3].start,
        &bounds,
        &StartDistribution::LogUniform,
        &OptimizeOptions { restarts: 0, ..options },
    )
    .unwrap();
    assert!(
        r.starts[3].evaluations < cold.starts[0].evaluations,
        "refined in {} evaluations, cold in {}",
        r.starts[3].evaluations,
        cold.starts[0].evaluations
    );
}

/// The reported projected gradient is the closed-form gradient's ∞-norm at the reported θ,
/// leaving out a coordinate held at the bound it presses against: small where the start
/// converged, the remaining slope where the iteration cap stopped it.
#[test]
fn each_start_reports_the_projected_gradient_where_it_stopped() {
    // c[1] = 8 lies beyond the bound 5: θ₁ ends held there with ∂f/∂θ₁ = −2·10·(5 − 8) = 60
    let (c, w) = (vec![0.3, 8.0, 2.0], vec![1.0, 10.0, 0.1]);
    let f = quadratic(c.clone(), w.clone());
    let bounds = [(-5.0, 5.0), (-5.0, 5.0), (-5.0, 5.0)];
    let gradient = |t: &[f64]| -> Vec<f64> {
        t.iter().zip(&c).zip(&w).map(|((t, c), w)| -2.0 * w * (t - c)).collect()
    };
    let converged = maximize(&f, &[0.0, 0.0, 0.0], &bounds, &once()).unwrap();
    let s = &converged.starts[0];
    assert_eq!(s.theta[1], 5.0, "{s:?}");
    let g = gradient(&s.theta);
    assert!((g[1] - 60.0).abs() < 1e-9, "{g:?}");
    let expected = g[0].abs().max(g[2].abs());
    let reported = s.projected_gradient.expect("a projected gradient");
    assert!((reported - expected).abs() <= 1e-12 * expected.max(1.0), "{reported} vs {expected}");
    assert!(reported < 1e-2, "converged, yet |g| = {reported}: {s:?}");

    // One iteration: the start stops on the way, where the slope is still large.
    let capped = OptimizeOptions { max_iter: 1, ..once() };
    let r = maximize(&f, &[-4.0, 0.0, -4.0], &bounds, &capped).unwrap();
    let s = &r.starts[0];
    let g = gradient(&s.theta);
    let free = |i: usize| !(s.theta[i] >= 5.0 && g[i] > 0.0 || s.theta[i] <= -5.0 && g[i] < 0.0);
    let expected = (0..3).filter(|&i| free(i)).map(|i| g[i].abs()).fold(0.0, f64::max);
    let reported = s.projected_gradient.expect("a projected gradient");
    assert!((reported - expected).abs() <= 1e-12 * expected.max(1.0), "{reported} vs {expected}");
    assert!(reported > 0.1, "stopped after one iteration, yet |g| = {reported}: {s:?}");
}
