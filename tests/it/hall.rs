//! Hall-encoder decoding (thesis Appendix C, eq. C.2–C.3) and per-tooth error statistics
//! (Figure C.4), on synthetic signals with amplitude, offset and phase errors.
use crate::common;
#[cfg(target_arch = "wasm32")]
use wasm_bindgen_test::wasm_bindgen_test as test;

use cascal::hall::*;
use std::f64::consts::PI;

const TEETH: f64 = 131.0; // the single-axis CPA rotor of Appendix C.1

/// Rotor angles over 1.2 turns (backwards for a while to test both directions).
fn rotor(n: usize) -> Vec<f64> {
    (0..n)
        .map(|k| {
            let t = k as f64 / (n - 1) as f64;
            2.0 * PI * (1.2 * t - 0.05 * (2.0 * PI * t).sin())
        })
        .collect()
}

struct Channels {
    a_sin: f64,
    a_cos: f64,
    o_sin: f64,
    o_cos: f64,
    phase: f64,
    noise: f64,
}

fn signals(phi: &[f64], c: &Channels, seed: u64) -> (Vec<f64>, Vec<f64>) {
    let u = common::lcg(seed, 4 * phi.len());
    // Box–Muller from the test LCG: Gaussian noise without an RNG dependency.
    let g = |k: usize| (-2.0 * (u[2 * k] + 1e-300).ln()).sqrt() * (2.0 * PI * u[2 * k + 1]).cos();
    let d1 = phi
        .iter()
        .enumerate()
        .map(|(k, p)| c.o_sin + c.a_sin * (TEETH * p + c.phase).sin() + c.noise * g(2 * k))
        .collect();
    let d2 = phi
        .iter()
        .enumerate()
        .map(|(k, p)| c.o_cos + c.a_cos * (TEETH * p).cos() + c.noise * g(2 * k + 1))
        .collect();
    (d1, d2)
}

fn max_err(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

#[test]
fn ideal_signals_decode_exactly() {
    let phi = rotor(20_000);
    let (d1, d2) = signals(
        &phi,
        &Channels { a_sin: 1.0, a_cos: 1.0, o_sin: 0.0, o_cos: 0.0, phase: 0.0, noise: 0.0 },
        1,
    );
    let out = hall_angle(&d1, &d2, TEETH).unwrap();
    let e = max_err(&out, &phi);
    assert!(e < 1e-12, "ideal decoding error {e:e}");
}

#[test]
fn channel_errors_give_a_bounded_per_tooth_error_that_the_ellipse_fit_removes() {
    let phi = rotor(20_000);
    let c =
        Channels { a_sin: 1.1, a_cos: 0.93, o_sin: 0.04, o_cos: -0.03, phase: 0.05, noise: 0.002 };
    let (d1, d2) = signals(&phi, &c, 2);
    let raw = hall_angle(&d1, &d2, TEETH).unwrap();
    // Uncorrected: no tooth is lost, the error stays at the per-tooth level.
    let e_raw = max_err(&raw, &phi) * TEETH;
    println!("uncorrected max error {e_raw:.4} rad motor phase");
    assert!(e_raw < 0.2 && e_raw > 0.03, "uncorrected motor-phase error {e_raw}");
    let (fixed, fit) = hall_angle_corrected(&d1, &d2, TEETH).unwrap();
    println!("ellipse fit {fit:?}");
    common::assert_close(fit.amplitude_sin, c.a_sin, 2e-3, 0.0, "A_sin");
    common::assert_close(fit.amplitude_cos, c.a_cos, 2e-3, 0.0, "A_cos");
    common::assert_close(fit.offset_sin, c.o_sin, 0.0, 2e-4, "o_sin");
    common::assert_close(fit.offset_cos, c.o_cos, 0.0, 2e-4, "o_cos");
    common::assert_close(fit.phase, c.phase, 0.0, 2e-3, "phase");
    // Corrected: what remains is noise, σ/A ≈ 2e−3 per sample (5σ bound).
    let e_fixed = max_err(&fixed, &phi) * TEETH;
    println!("corrected max error {e_fixed:.5} rad motor phase");
    assert!(e_fixed < 5.0 * 0.002 / 0.93 * 1.5, "corrected error {e_fixed}");
}

#[test]
fn gaps_shorter_than_half_a_tooth_are_harmless_longer_ones_lose_a_tooth() {
    let tooth = 2.0 * PI / TEETH;
    let c = Channels { a_sin: 1.0, a_cos: 1.0, o_sin: 0.0, o_cos: 0.0, phase: 0.0, noise: 0.01 };
    for (gap, teeth_lost) in [(0.45, 0.0), (0.55, 1.0)] {
        // Dense samples, then one jump of `gap` teeth, then dense again (forward motion).
        let mut phi: Vec<f64> = (0..2000).map(|k| k as f64 * tooth * 0.01).collect();
        let last = *phi.last().unwrap();
        phi.extend((1..2000).map(|k| last + gap * tooth + k as f64 * tooth * 0.01));
        let (d1, d2) = signals(&phi, &c, 3);
        let out = hall_angle(&d1, &d2, TEETH).unwrap();
        let end = out.len() - 1;
        let slip = (phi[end] - out[end]) / tooth;
        println!("gap {gap} tooth: final error {slip:.4} teeth");
        common::assert_close(
            slip,
            teeth_lost,
            0.0,
            0.05,
            &format!("teeth lost over a {gap}-tooth gap"),
        );
    }
}

#[test]
fn per_tooth_statistics_recover_the_mean_curve_and_the_99_band() {
    // η_ψ(ψ) = 0.02 sin 2ψ + per-tooth offset + Gaussian scatter σ = 0.005 (motor-phase rad).
    let n = 131 * 400;
    let phi_ref: Vec<f64> = (0..n).map(|k| 2.0 * PI * k as f64 / n as f64).collect();
    let u = common::lcg(4, 2 * n);
    let offsets: Vec<f64> = common::lcg(5, 131).iter().map(|v| 0.004 * (v - 0.5)).collect();
    let sigma = 0.005;
    let mut phi_hall = Vec::with_capacity(n);
    for (k, p) in phi_ref.iter().enumerate() {
        let psi = TEETH * p;
        let tooth = ((psi / (2.0 * PI)).floor() as usize) % 131;
        let g = (-2.0 * (u[2 * k] + 1e-300).ln()).sqrt() * (2.0 * PI * u[2 * k + 1]).cos();
        let eta = 0.02 * (2.0 * psi).sin() + offsets[tooth] + sigma * g;
        phi_hall.push(p - eta / TEETH);
    }
    let s = tooth_error_stats(&phi_hall, &phi_ref, TEETH, 32).unwrap();
    let mean_offset = offsets.iter().sum::<f64>() / 131.0;
    for b in 0..32 {
        let m = s.mean[b].unwrap();
        // The bin average of sin 2ψ over a bin of width w is sin(2ψ_c)·sin(w)/w.
        let w = 2.0 * PI / 32.0;
        let expect = 0.02 * (2.0 * s.psi[b]).sin() * w.sin() / w + mean_offset;
        common::assert_close(m, expect, 0.0, 6e-4, &format!("bin {b} mean"));
        // The 99 % band of a near-Gaussian bin is about ±2.576 standard deviations.
        let members: Vec<f64> = phi_hall
            .iter()
            .zip(&phi_ref)
            .filter_map(|(h, r)| {
                let psi = wrap(TEETH * h);
                let bin = (((psi + PI) / (2.0 * PI)) * 32.0).floor() as usize;
                (bin.min(31) == b).then(|| wrap(TEETH * r - TEETH * h))
            })
            .collect();
        let mu = members.iter().sum::<f64>() / members.len() as f64;
        let sd = (members.iter().map(|e| (e - mu).powi(2)).sum::<f64>()
            / (members.len() - 1) as f64)
            .sqrt();
        common::assert_close(
            s.upper[b].unwrap() - s.lower[b].unwrap(),
            2.0 * 2.576 * sd,
            0.1,
            0.0,
            &format!("bin {b} band"),
        );
        assert_eq!(s.count[b], members.len());
    }
    // The tooth means recover the offsets (the sin 2ψ term averages out over a tooth).
    for (t, &offset) in offsets.iter().enumerate() {
        common::assert_close(s.tooth_mean[t].unwrap(), offset, 0.0, 1e-3, &format!("tooth {t}"));
    }
    common::assert_close(
        s.rms,
        (0.02f64.powi(2) / 2.0 + sigma * sigma + 0.004f64.powi(2) / 12.0).sqrt(),
        0.03,
        0.0,
        "rms",
    );
}

#[test]
fn bad_input_is_named() {
    let e = hall_angle(&[1.0, 2.0], &[1.0], TEETH).unwrap_err().to_string();
    assert!(e.starts_with("d2: expected 2 samples like d1"), "{e}");
    let e = hall_angle(&[1.0, f64::NAN], &[1.0, 1.0], TEETH).unwrap_err().to_string();
    assert!(e.starts_with("d1[1]: expected a finite number"), "{e}");
    let e = hall_angle(&[1.0], &[1.0], 0.0).unwrap_err().to_string();
    assert!(e.starts_with("teeth:"), "{e}");
    let e = hall_angle(&[0.0], &[0.0], 3.0).unwrap_err().to_string();
    assert!(e.starts_with("d1[0]: expected a sample with d1 and d2 not both zero"), "{e}");
    let e = hall_angle_corrected(&[1.0, 2.0, 3.0, 4.0, 5.0], &[1.0, 2.0, 3.0, 4.0, 5.0], 3.0)
        .unwrap_err()
        .to_string();
    assert!(e.contains("ellipse"), "{e}");
}
