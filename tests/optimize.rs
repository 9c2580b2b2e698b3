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
