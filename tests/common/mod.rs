//! Helpers shared by the integration tests (native and wasm32 under wasm-bindgen-test).
#![allow(dead_code)]

use cascal::Points;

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
