//! Helpers shared by the integration tests (native and wasm32 under wasm-bindgen-test).
#![allow(dead_code)]

use cascal::Points;

/// Whether the calling test runs its body in this process. Natively, the first call runs the
/// test `name` (its path in this binary, `module::function`) again, alone, in a child process
/// of this binary, and returns false once the child passed (it panics with the child's output
/// otherwise); in the child it returns true. On wasm32, where tests run one at a time in one
/// thread, it is always true. For tests that change process-wide state, such as the
/// dense-memory budget, which would otherwise reach the tests running beside them.
pub fn in_own_process(name: &str) -> bool {
    #[cfg(target_arch = "wasm32")]
    {
        let _ = name;
        true
    }
    #[cfg(not(target_arch = "wasm32"))]
    {
        const CHILD: &str = "CASCAL_TEST_OWN_PROCESS";
        if std::env::var(CHILD).as_deref() == Ok(name) {
            return true;
        }
        let exe = std::env::current_exe().expect("the test binary's path");
        let out = std::process::Command::new(exe)
            .args([name, "--exact", "--test-threads=1", "--nocapture"])
            .env(CHILD, name)
            .output()
            .expect("the test binary runs again");
        let text = format!(
            "{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(
            out.status.success() && text.contains("test result: ok. 1 passed"),
            "{name} in a process of its own ({}):\n{text}",
            out.status
        );
        print!("{text}");
        false
    }
}

/// Deterministic pseudo-random numbers in [0, 1) (no RNG dependency in test data).
pub fn lcg(seed: u64, n: usize) -> Vec<f64> {
    let mut s = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    (0..n)
        .map(|_| {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        })
        .collect()
}

pub fn points(rows: usize, dims: usize, seed: u64, scale: f64) -> Points {
    Points::new(lcg(seed, rows * dims).into_iter().map(|v| v * scale).collect(), dims, "x").unwrap()
}

/// |a − b| ≤ rel·max(|a|, |b|) + abs
pub fn close(a: f64, b: f64, rel: f64, abs: f64) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs()) + abs
}

#[track_caller]
pub fn assert_close(a: f64, b: f64, rel: f64, abs: f64, what: &str) {
    assert!(close(a, b, rel, abs), "{what}: {a:e} vs {b:e} (diff {:e})", (a - b).abs());
}

/// A 1-D signal with two scales, a slow drift plus a fast ripple, and a pseudo-random term of
/// amplitude `noise`.
pub fn two_scale_data(n: usize, noise: f64) -> (Vec<f64>, Vec<f64>) {
    let x: Vec<f64> = (0..n).map(|k| k as f64 / (n - 1) as f64).collect();
    let y = x
        .iter()
        .enumerate()
        .map(|(k, &t)| {
            (2.0 * std::f64::consts::PI * 0.7 * t).sin()
                + 0.3 * (2.0 * std::f64::consts::PI * 9.0 * t).sin()
                + noise * (1234.567 * k as f64).sin()
        })
        .collect();
    (x, y)
}

/// A small pseudo-random term for [`two_scale_data`].
pub const QUIET: f64 = 0.01;
/// A pseudo-random term of the ripple's size (standard deviation 0.15): an SE kernel explains
/// the ripple either as signal (short lengthscale, little noise) or as noise (long
/// lengthscale), two different models within a nat of each other.
pub const AMBIGUOUS: f64 = 0.15 * std::f64::consts::SQRT_2;

/// A 1-D periodic model on 60 jittered points of one period: a reading x with a small
/// periodic error, fitted (hyperparameters kept, noise fixed at 1e-8) on `engine`.
pub fn periodic_model_1d(engine: cascal::gp::Engine) -> cascal::gp::GpModel {
    use cascal::gp::{FitOptions, GpModel, Mean, Noise};
    use std::f64::consts::TAU;
    let n = 60;
    let e = lcg(3, n);
    let x: Vec<f64> = (0..n).map(|i| TAU * (i as f64 + 0.3 * e[i]) / n as f64).collect();
    let y: Vec<f64> = x
        .iter()
        .zip(&e)
        .map(|(x, e)| x + 0.01 * (3.0 * x).sin() + 0.004 * (5.0 * x + 1.0).cos() + 1e-4 * (e - 0.5))
        .collect();
    let k = serde_json::json!({"type": "periodic", "period": TAU, "lengthscale": 0.8, "variance": 1e-4,
                   "fixed": ["period"], "bounds": {"lengthscale": [0.3, 10.0]}});
    let options = FitOptions { optimize: None, engine, ..FitOptions::default() };
    let mut noise = Noise::gaussian(1e-8);
    if let Some(l) = noise.learned.as_mut() {
        l.fixed = true;
    }
    let kernel = cascal::kernels::parse_kernel(&k).unwrap();
    GpModel::fit(Points::from_column(x, "x").unwrap(), y, kernel, Mean::Input(0), noise, &options)
        .unwrap()
}
