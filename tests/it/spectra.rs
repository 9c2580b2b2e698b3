//! Spectra (thesis Chapter 3): closed-form prior PSDs (Corollary 1), scipy-exact estimators,
//! the exact and Monte Carlo uncertainty PSD (Algorithm 2), Case 3 (§3.3.3), spatial →
//! temporal conversion (§3.4) and cumulative power.

use crate::common;
use cascal::gp::Engine;
#[cfg(target_arch = "wasm32")]
use wasm_bindgen_test::wasm_bindgen_test as test;

use cascal::gp::{FitOptions, FixedNoise, GpModel, LearnedNoise, Mean, Noise};
use cascal::kernels::{kernel_matrix_symmetric, parse_kernel};
use cascal::special::bessel::{ive_orders, ive_significant};
use cascal::spectra::estimator::Plan;
use cascal::spectra::uncertainty::grid_spacing;
use cascal::spectra::*;
use cascal::Points;
use common::{assert_close, lcg};
use serde_json::{json, Value};
use std::f64::consts::{PI, TAU};

const FIXTURE: &str = include_str!("../fixtures/scipy_spectra.json");

fn fixture() -> Value {
    serde_json::from_str(FIXTURE).unwrap()
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
}

fn options_from(case: &Value, default_window: Window) -> EstimatorOptions {
    let o = &case["options"];
    let s = |k: &str| o.get(k).and_then(Value::as_str);
    EstimatorOptions {
        dx: case["dx"].as_f64().unwrap(),
        nperseg: o.get("nperseg").and_then(Value::as_u64).map(|v| v as usize),
        noverlap: o.get("noverlap").and_then(Value::as_u64).map(|v| v as usize),
        nfft: o.get("nfft").and_then(Value::as_u64).map(|v| v as usize),
        window: s("window").map(|w| Window::parse(w, "window").unwrap()).unwrap_or(default_window),
        detrend: s("detrend")
            .map(|d| Detrend::parse(d, "detrend").unwrap())
            .unwrap_or(Detrend::Constant),
        scaling: if s("scaling") == Some("spectrum") {
            Scaling::Spectrum
        } else {
            Scaling::Density
        },
        average: if s("average") == Some("median") { Average::Median } else { Average::Mean },
        one_sided: true,
    }
}

/// Each bin within 1e-10 relative; bins that scipy itself computes as rounding noise (the DC
/// bin after detrending, ~1e-30 of the peak) are compared on an absolute floor of 1e-13 × peak.
fn assert_spectrum(ours: &Spectrum, freq: &[f64], psd: &[f64], what: &str) {
    assert_eq!(ours.psd.len(), psd.len(), "{what}: bin count");
    let peak = psd.iter().cloned().fold(0.0, f64::max);
    for k in 0..psd.len() {
        assert_close(ours.freq[k], freq[k], 1e-12, 0.0, &format!("{what} freq[{k}]"));
        assert_close(ours.psd[k], psd[k], 1e-10, 1e-13 * peak, &format!("{what} psd[{k}]"));
    }
}

#[test]
fn welch_matches_scipy() {
    let fx = fixture();
    for (i, c) in fx["welch"].as_array().unwrap().iter().enumerate() {
        let x = floats(&c["x"]);
        let s = welch(&x, &options_from(c, Window::Hann)).unwrap();
        assert_spectrum(
            &s,
            &floats(&c["freq"]),
            &floats(&c["psd"]),
            &format!("welch case {i} {}", c["options"]),
        );
    }
}

#[test]
fn periodogram_matches_scipy() {
    let fx = fixture();
    for (i, c) in fx["periodogram"].as_array().unwrap().iter().enumerate() {
        let x = floats(&c["x"]);
        let s = periodogram(&x, &options_from(c, Window::Boxcar)).unwrap();
        assert_spectrum(
            &s,
            &floats(&c["freq"]),
            &floats(&c["psd"]),
            &format!("periodogram case {i} {}", c["options"]),
        );
    }
}

#[test]
fn scaled_bessel_matches_scipy_ive() {
    let fx = fixture();
    for c in fx["ive"].as_array().unwrap() {
        let z = c["z"].as_f64().unwrap();
        let orders: Vec<usize> =
            c["orders"].as_array().unwrap().iter().map(|v| v.as_u64().unwrap() as usize).collect();
        let want = floats(&c["values"]);
        let ours = ive_orders(z, *orders.iter().max().unwrap()).unwrap();
        for (j, w) in orders.iter().zip(&want) {
            // relative 1e-12 where the value is far above underflow
            assert_close(ours[*j], *w, 1e-11, 1e-290, &format!("ive({j}, {z})"));
        }
    }
}

#[test]
fn periodogram_parseval_and_bins_total() {
    // boxcar periodogram without detrending: Σ S_l Δf = mean(x²) exactly (Parseval)
    for n in [256usize, 301] {
        let x: Vec<f64> = lcg(7, n).iter().map(|v| v - 0.3).collect();
        let o = EstimatorOptions {
            dx: 0.01,
            window: Window::Boxcar,
            detrend: Detrend::None,
            ..EstimatorOptions::default()
        };
        let s = periodogram(&x, &o).unwrap();
        let c = cumulative_power(&s.freq, &s.psd, None).unwrap();
        assert_eq!(c.rule, IntegrationRule::Bins);
        let ms = x.iter().map(|v| v * v).sum::<f64>() / n as f64;
        assert_close(c.total, ms, 1e-12, 0.0, "Parseval");
        assert_close(c.rms, ms.sqrt(), 1e-12, 0.0, "rms");
        assert!(
            c.cumulative.windows(2).all(|w| w[1] >= w[0]),
            "cumulative power is non-decreasing"
        );
    }
}

/// ∫_{−∞}^{∞} g(ξ) dξ by ξ = c·tan θ and composite Simpson over θ ∈ (−π/2, π/2).
fn integrate_line(g: impl Fn(f64) -> f64, c: f64, n: usize) -> f64 {
    let h = PI / n as f64;
    let f = |th: f64| {
        let co = th.cos();
        if co < 1e-300 {
            0.0
        } else {
            g(c * th.tan()) * c / (co * co)
        }
    };
    let mut s = f(-PI / 2.0) + f(PI / 2.0);
    for k in 1..n {
        s += f(-PI / 2.0 + k as f64 * h) * if k % 2 == 1 { 4.0 } else { 2.0 };
    }
    s * h / 3.0
}

fn psd_1d(kernel: Value, xi: f64, one_sided: bool) -> f64 {
    let f = Points::from_column(vec![xi], "f").unwrap();
    kernel_psd(&kernel, &f, &KernelPsdOptions { one_sided, dx: None }).unwrap().psd[0]
}

#[test]
fn closed_form_spectra_integrate_to_the_variance() {
    for (ty, var, ls) in
        [("se", 2.5, 0.05), ("matern12", 1.1, 0.4), ("matern32", 0.7, 1.3), ("matern52", 1e-4, 0.2)]
    {
        let k = json!({"type": ty, "variance": var, "lengthscale": ls});
        let two = integrate_line(|x| psd_1d(k.clone(), x, false), 1.0 / ls, 4000);
        assert_close(two, var, 1e-6, 0.0, &format!("{ty} two-sided"));
        let one = 0.5 * integrate_line(|x| psd_1d(k.clone(), x.abs(), true), 1.0 / ls, 4000);
        assert_close(one, var, 1e-6, 0.0, &format!("{ty} one-sided over [0, ∞)"));
    }
    // eq. 3.25 in the thesis' own form
    let (sf2, l) = (1e-4, 0.05);
    let n = 1.0 / (2.0 * l * l);
    for xi in [0.0, 1.0, 7.5, 20.0] {
        let thesis = 2.0 * sf2 * (PI / n).sqrt() * (-PI * PI * xi * xi / n).exp();
        assert_close(
            psd_1d(json!({"type": "se", "variance": sf2, "lengthscale": l}), xi, true),
            thesis,
            1e-14,
            0.0,
            "eq. 3.25",
        );
    }
    // 2-D ARD: SE and Matérn 5/2 (ξ = c tan θ in each direction)
    for ty in ["se", "matern52"] {
        let k = json!({"type": ty, "variance": 3.0, "lengthscale": [0.4, 2.0]});
        let n = 600;
        let mut rows = Vec::new();
        let h = PI / n as f64;
        let nodes: Vec<(f64, f64)> = (1..n)
            .map(|i| {
                let th = -PI / 2.0 + i as f64 * h;
                (
                    th.tan(),
                    h / (th.cos() * th.cos()) * if i % 2 == 1 { 4.0 / 3.0 } else { 2.0 / 3.0 },
                )
            })
            .collect();
        for &(a, _) in &nodes {
            for &(b, _) in &nodes {
                rows.push(vec![a / 0.4, b / 2.0]);
            }
        }
        let f = Points::from_rows(&rows, "f").unwrap();
        let s = kernel_psd(&k, &f, &KernelPsdOptions { one_sided: false, dx: None }).unwrap();
        let mut total = 0.0;
        for (i, &(_, wa)) in nodes.iter().enumerate() {
            for (j, &(_, wb)) in nodes.iter().enumerate() {
                total += s.psd[i * nodes.len() + j] * wa / 0.4 * wb / 2.0;
            }
        }
        assert_close(total, 3.0, 1e-6, 0.0, &format!("{ty} 2-D ARD"));
    }
    // white noise (eq. 3.16): σ²Δx up to Nyquist
    let w = kernel_psd(
        &json!({"type": "white", "variance": 0.3}),
        &Points::from_column(vec![0.0, 10.0, 499.9, 500.1], "f").unwrap(),
        &KernelPsdOptions { one_sided: true, dx: Some(vec![1e-3]) },
    )
    .unwrap();
    assert_close(w.psd[0], 2.0 * 0.3 * 1e-3, 1e-15, 0.0, "white one-sided 2σ²Δx");
    assert_eq!(w.psd[3], 0.0, "no power above Nyquist");
    assert_close(w.psd[2] * 500.0, 0.3, 1e-12, 0.0, "white integrates to σ² over [0, Nyquist]");
}

#[test]
fn closed_form_spectra_invert_to_their_kernels() {
    for (ty, ls) in [("se", 0.3), ("matern32", 0.5), ("matern52", 0.25)] {
        let spec = json!({"type": ty, "variance": 1.7, "lengthscale": ls});
        let k = parse_kernel(&spec).unwrap();
        for tau in [0.0, 0.3 * ls, ls, 2.5 * ls] {
            // k(τ) = ∫ S(ξ) cos(2πξτ) dξ
            let inv = integrate_line(
                |x| psd_1d(spec.clone(), x, false) * (2.0 * PI * x * tau).cos(),
                1.0 / ls,
                20000,
            );
            assert_close(
                inv,
                k.eval(&[tau], &[0.0], false),
                0.0,
                1e-6 * 1.7,
                &format!("{ty} inverse FT at τ = {tau}"),
            );
        }
    }
}

/// Γ(x) for a positive integer or half-integer x, by Γ(x + 1) = xΓ(x) from Γ(1) or Γ(½) = √π.
fn gamma_int_or_half(x: f64) -> f64 {
    let frac = x - x.floor();
    assert!(frac == 0.0 || frac == 0.5, "{x}");
    let (mut z, mut g) = if frac == 0.0 { (1.0, 1.0) } else { (0.5, PI.sqrt()) };
    while z < x {
        g *= z;
        z += 1.0;
    }
    g
}

/// The two-sided RQ spectrum σ² Π_d ℓ_d (2π)^{q/2} · 2α^α/Γ(α) (b/α)^{ν/2} K_ν(2√(αb)),
/// b = 2π² Σ_d ℓ_d²ξ_d², ν = α − q/2, for half-integer ν = n + ½, where
/// K_{n+½}(x) = √(π/2x) e^{−x} Σ_{k≤n} (n+k)!/(k!(n−k)!) (2x)^{−k} (DLMF 10.49.12) — an
/// independent closed form; at ξ = 0 it is σ² Π_d ℓ_d (2π)^{q/2} α^{q/2} Γ(ν)/Γ(α).
fn rq_psd_half_integer(variance: f64, ls: &[f64], alpha: f64, xi: &[f64]) -> f64 {
    let q = ls.len() as f64;
    let nu = alpha - q / 2.0;
    let n = (nu - 0.5).round();
    assert!(n >= 0.0 && nu - 0.5 == n, "ν = {nu} is not n + ½");
    let n = n as usize;
    let pref = variance * ls.iter().product::<f64>() * (2.0 * PI).powf(q / 2.0);
    let b: f64 = 2.0 * PI * PI * ls.iter().zip(xi).map(|(l, x)| (l * x).powi(2)).sum::<f64>();
    if b == 0.0 {
        return pref * alpha.powf(q / 2.0) * gamma_int_or_half(nu) / gamma_int_or_half(alpha);
    }
    let x = 2.0 * (alpha * b).sqrt();
    let (mut c, mut series) = (1.0, 1.0);
    for k in 0..n {
        c *= ((n + k + 1) * (n - k)) as f64 / ((k + 1) as f64 * 2.0 * x);
        series += c;
    }
    let kv = (PI / (2.0 * x)).sqrt() * (-x).exp() * series;
    pref * 2.0 * alpha.powf(alpha) / gamma_int_or_half(alpha) * (b / alpha).powf(nu / 2.0) * kv
}

#[test]
fn rq_spectrum_matches_the_bessel_closed_form() {
    // (α, lengthscales): ν = α − q/2 ∈ {½, 3/2, 7/2, 19½} over one, two and three dimensions
    let cases: [(f64, &[f64]); 8] = [
        (1.0, &[0.7]),
        (2.0, &[1.3]),
        (4.0, &[0.05]),
        (20.0, &[2.0]),
        (1.5, &[0.4, 1.1]),
        (4.5, &[2.0, 0.3]),
        (2.0, &[0.5, 0.8, 1.7]),
        (3.0, &[1.0, 1.0, 1.0]),
    ];
    for (alpha, ls) in cases {
        let q = ls.len();
        let spec = json!({"type": "rq", "variance": 0.3, "lengthscale": ls, "alpha": alpha});
        let mut rows = vec![vec![0.0; q]];
        for (i, r) in [1e-6, 1e-3, 0.05, 0.2, 0.7, 1.5, 4.0, 10.0].iter().enumerate() {
            // frequencies in units of 1/ℓ, along a direction that changes with i
            rows.push((0..q).map(|d| r / ls[d] * (1.0 + ((i + d) % 3) as f64) / 2.0).collect());
        }
        let f = Points::from_rows(&rows, "f").unwrap();
        let two = kernel_psd(&spec, &f, &KernelPsdOptions { one_sided: false, dx: None }).unwrap();
        let one = kernel_psd(&spec, &f, &KernelPsdOptions::default()).unwrap();
        assert_eq!(two.variance, 0.3);
        for (i, row) in rows.iter().enumerate() {
            let want = rq_psd_half_integer(0.3, ls, alpha, row);
            let what = format!("rq α = {alpha}, ℓ = {ls:?}, ξ = {row:?}");
            assert_close(two.psd[i], want, 1e-12, 0.0, &what);
            assert_close(one.psd[i], 2f64.powi(q as i32) * want, 1e-12, 0.0, &what);
        }
    }
    // α = 1 in 1-D is the Cauchy kernel: S = σ² πa e^{−2πa|ξ|}, a = √2 ℓ
    let a = 2f64.sqrt() * 0.7;
    for xi in [0.0, 0.3, 2.0] {
        assert_close(
            psd_1d(json!({"type": "rq", "lengthscale": 0.7, "alpha": 1.0}), xi, false),
            PI * a * (-2.0 * PI * a * xi).exp(),
            1e-13,
            0.0,
            "Cauchy",
        );
    }
}

/// k(τ) = 2∫₀^∞ S(ξ) cos(2πξτ) dξ for an even 1-D spectrum: the trapezoidal rule in t = ln ξ
/// over [t_lo, t_hi] with step h (geometric convergence for an integrand analytic in t that
/// vanishes at both ends, even where S is singular at ξ = 0).
fn invert_1d(spec: &Value, taus: &[f64], t_lo: f64, t_hi: f64, h: f64) -> Vec<f64> {
    let n = ((t_hi - t_lo) / h).ceil() as usize;
    let xi: Vec<f64> = (0..=n).map(|i| (t_lo + i as f64 * h).exp()).collect();
    let f = Points::from_column(xi.clone(), "f").unwrap();
    let s = kernel_psd(spec, &f, &KernelPsdOptions { one_sided: false, dx: None }).unwrap();
    taus.iter()
        .map(|tau| {
            2.0 * h
                * xi.iter()
                    .zip(&s.psd)
                    .map(|(x, p)| p * x * (2.0 * PI * x * tau).cos())
                    .sum::<f64>()
        })
        .collect()
}

#[test]
fn rq_spectrum_inverts_to_its_kernel() {
    // α ≤ ½ has S ~ |ξ|^{2α−1} → ∞ at 0 (integrable); large α is close to the SE spectrum
    for (alpha, ls, t_lo) in
        [(0.3, 0.5, -75.0), (0.8, 1.7, -45.0), (2.7, 0.2, -40.0), (25.0, 1.0, -40.0)]
    {
        let spec = json!({"type": "rq", "variance": 1.7, "lengthscale": ls, "alpha": alpha});
        let k = parse_kernel(&spec).unwrap();
        let taus = [0.0, 0.3 * ls, ls, 2.5 * ls];
        let inv = invert_1d(&spec, &taus, t_lo, (300.0 / ls).ln(), 4e-3);
        for (tau, v) in taus.iter().zip(inv) {
            assert_close(
                v,
                k.eval(&[*tau], &[0.0], false),
                1e-12,
                0.0,
                &format!("rq α = {alpha} inverse FT at τ = {tau}"),
            );
        }
    }
}

#[test]
fn rq_spectrum_in_two_dimensions_marginalises_to_one() {
    // k(τ₁, 0) is the 1-D rq kernel with ℓ₁: ∫ S₂(ξ₁, ξ₂) dξ₂ = S₁(ξ₁). ξ₂ = sinh t makes the
    // exponentially decaying integrand doubly exponential in t, for the trapezoidal rule.
    for alpha in [0.8, 3.3] {
        let (l1, l2) = (0.6, 1.9);
        let spec2 = json!({"type": "rq", "variance": 2.0, "lengthscale": [l1, l2], "alpha": alpha});
        let spec1 = json!({"type": "rq", "variance": 2.0, "lengthscale": l1, "alpha": alpha});
        let (h, tmax) = (0.01, 9.0);
        let nodes: Vec<f64> =
            (0..=(2.0 * tmax / h) as usize).map(|i| -tmax + i as f64 * h).collect();
        for xi1 in [0.1, 0.5, 1.3] {
            let rows: Vec<Vec<f64>> = nodes.iter().map(|t| vec![xi1, t.sinh() / l2]).collect();
            let f = Points::from_rows(&rows, "f").unwrap();
            let s =
                kernel_psd(&spec2, &f, &KernelPsdOptions { one_sided: false, dx: None }).unwrap();
            let marginal: f64 =
                h * nodes.iter().zip(&s.psd).map(|(t, p)| p * t.cosh() / l2).sum::<f64>();
            assert_close(
                marginal,
                psd_1d(spec1.clone(), xi1, false),
                1e-12,
                0.0,
                &format!("rq α = {alpha} 2-D marginal at ξ₁ = {xi1}"),
            );
        }
    }
}

#[test]
fn rq_spectrum_limits_and_errors() {
    // α → ∞ is the SE spectrum (relative difference O(1/α))
    for xi in [0.0, 0.5, 1.0] {
        let big = json!({"type": "rq", "variance": 1.5, "lengthscale": 0.4, "alpha": 1e5});
        let se = json!({"type": "se", "variance": 1.5, "lengthscale": 0.4});
        assert_close(psd_1d(big, xi, true), psd_1d(se, xi, true), 1e-4, 0.0, "rq → se");
    }
    // tiny α: finite away from 0, and an error naming the frequency at 0 (S(0) = ∞ for α ≤ q/2)
    let tiny = json!({"type": "rq", "lengthscale": 1.0, "alpha": 1e-5});
    let v = psd_1d(tiny.clone(), 0.2, true);
    assert!(v.is_finite() && v > 0.0, "{v}");
    for (spec, q) in [(tiny, 1), (json!({"type": "rq", "alpha": 1.0}), 2)] {
        let f = Points::from_rows(&[vec![0.5; q], vec![0.0; q]], "f").unwrap();
        let e = kernel_psd(&spec, &f, &KernelPsdOptions::default()).unwrap_err().to_string();
        assert!(e.starts_with("freqs[1]") && e.contains("alpha"), "{e}");
    }
    assert!(kernel_psd(
        &json!({"type": "rq", "alpha": 0.0}),
        &Points::from_column(vec![1.0], "f").unwrap(),
        &KernelPsdOptions::default()
    )
    .unwrap_err()
    .to_string()
    .contains("kernel.alpha"));
}

#[test]
fn matern12_spectrum_is_the_lorentzian() {
    // 1-D: S = σ² 2ℓ/(1 + 4π²ℓ²ξ²); 2-D ARD (ν = ½, q = 2): S = σ² 2π ℓ₁ℓ₂ (1 + 4π²ρ²)^{−3/2}
    for xi in [0.0, 0.1, 1.0, 30.0] {
        let l = 0.35;
        assert_close(
            psd_1d(json!({"type": "matern12", "variance": 2.0, "lengthscale": l}), xi, false),
            2.0 * 2.0 * l / (1.0 + 4.0 * PI * PI * l * l * xi * xi),
            1e-14,
            0.0,
            "matern12 1-D",
        );
        let (l1, l2) = (0.5, 2.0);
        let f = Points::from_rows(&[vec![xi, 0.3 * xi + 0.1]], "f").unwrap();
        let s = kernel_psd(
            &json!({"type": "matern12", "variance": 2.0, "lengthscale": [l1, l2]}),
            &f,
            &KernelPsdOptions { one_sided: false, dx: None },
        )
        .unwrap();
        let rho2 = (l1 * xi).powi(2) + (l2 * (0.3 * xi + 0.1)).powi(2);
        assert_close(
            s.psd[0],
            2.0 * TAU * l1 * l2 * (1.0 + 4.0 * PI * PI * rho2).powf(-1.5),
            1e-14,
            0.0,
            "matern12 2-D ARD",
        );
    }
}

#[test]
fn periodic_line_spectrum_is_exact() {
    for (ls, p, var) in [(1.0, 1.5, 2.0), (0.05, 0.7, 1e-4), (3.0, TAU, 1.0), (0.01, 1.0, 1.0)] {
        let spec = json!({"type": "periodic", "variance": var, "lengthscale": ls, "period": p});
        let k = parse_kernel(&spec).unwrap();
        let s = kernel_psd(
            &spec,
            &Points::from_column(vec![0.0], "f").unwrap(),
            &KernelPsdOptions { one_sided: false, dx: None },
        )
        .unwrap();
        assert_eq!(s.psd[0], 0.0, "no continuous part");
        let sum: f64 = s.lines.iter().map(|l| l.power).sum();
        assert_close(sum, var, 1e-12, 0.0, &format!("lines sum to σ² (ℓ = {ls})"));
        for tau in [0.0, 0.1, 0.37 * p, 1.3] {
            let from_lines: f64 =
                s.lines.iter().map(|l| l.power * (2.0 * PI * l.freq[0] * tau).cos()).sum();
            assert_close(
                from_lines,
                k.eval(&[tau], &[0.0], false),
                1e-10,
                1e-14 * var,
                &format!("Σ lines cos = k(τ) (ℓ = {ls}, τ = {tau})"),
            );
        }
        // one-sided: q_0² = σ² e^{−z} I_0(z), q_j² = 2σ² e^{−z} I_j(z) at j/p
        let one = kernel_psd(
            &spec,
            &Points::from_column(vec![0.0], "f").unwrap(),
            &KernelPsdOptions::default(),
        )
        .unwrap();
        let z = 1.0 / (ls * ls);
        let ive = ive_significant(z, 1e-16).unwrap();
        assert_close(one.lines[0].power, var * ive[0], 1e-13, 0.0, "q_0²");
        assert_close(one.lines[1].freq[0], 1.0 / p, 1e-13, 0.0, "first line at 1/p");
        assert_close(one.lines[1].power, 2.0 * var * ive[1], 1e-13, 0.0, "q_1²");
    }
}

#[test]
fn sums_and_products_of_spectra() {
    // quasi-periodic: periodic × se on one dimension is a sum of shifted SE densities
    let qp = json!({"type": "product", "factors": [
        {"type": "periodic", "variance": 2.0, "lengthscale": 1.0, "period": 0.5},
        {"type": "se", "variance": 1.5, "lengthscale": 2.0}]});
    let two = integrate_line(|x| psd_1d(qp.clone(), x, false), 2.0, 40000);
    assert_close(two, 3.0, 1e-6, 0.0, "quasi-periodic integrates to σ₁²σ₂²");
    let k = parse_kernel(&qp).unwrap();
    let inv =
        integrate_line(|x| psd_1d(qp.clone(), x, false) * (2.0 * PI * x * 0.3).cos(), 2.0, 40000);
    assert_close(inv, k.eval(&[0.3], &[0.0], false), 0.0, 1e-6, "quasi-periodic inverse FT");
    // sum: continuous part + lines
    let sum = json!({"type": "sum", "terms": [{"type": "se", "variance": 0.5, "lengthscale": 0.2}, {"type": "periodic", "variance": 0.25, "lengthscale": 0.8, "period": 0.1}, {"type": "constant", "value": 0.1}]});
    let s = kernel_psd(
        &sum,
        &Points::from_column(vec![0.0], "f").unwrap(),
        &KernelPsdOptions::default(),
    )
    .unwrap();
    let lines: f64 = s.lines.iter().map(|l| l.power).sum();
    assert_close(lines, 0.35, 1e-12, 0.0, "periodic + constant lines");
    assert_eq!(s.lines[0].freq[0], 0.0);
    assert_close(s.variance, 0.85, 1e-12, 0.0, "variance");
    // separable product over two dimensions = product spectrum
    let sep = json!({"type": "product", "factors": [{"type": "se", "dims": [0], "variance": 2.0, "lengthscale": 0.3}, {"type": "matern32", "dims": [1], "lengthscale": 1.1}]});
    let f = Points::from_rows(&[vec![0.4, 0.2], vec![1.0, 0.0]], "f").unwrap();
    let s = kernel_psd(&sep, &f, &KernelPsdOptions { one_sided: false, dx: None }).unwrap();
    for i in 0..2 {
        let a =
            psd_1d(json!({"type": "se", "variance": 2.0, "lengthscale": 0.3}), f.row(i)[0], false);
        let b = psd_1d(json!({"type": "matern32", "lengthscale": 1.1}), f.row(i)[1], false);
        assert_close(s.psd[i], a * b, 1e-13, 0.0, "separable product");
    }
    // se × se on the same dimension is se with 1/ℓ² = 1/ℓ₁² + 1/ℓ₂²
    let sese = json!({"type": "product", "factors": [{"type": "se", "lengthscale": 0.3}, {"type": "se", "variance": 2.0, "lengthscale": 0.4}]});
    let l = 1.0 / (1.0 / 0.09f64 + 1.0 / 0.16).sqrt();
    assert_close(
        psd_1d(sese, 1.2, true),
        psd_1d(json!({"type": "se", "variance": 2.0, "lengthscale": l}), 1.2, true),
        1e-13,
        0.0,
        "se × se",
    );
}

#[test]
fn kernel_psd_errors_name_the_field() {
    let f = Points::from_column(vec![0.0, 1.0], "f").unwrap();
    let err = |k: Value, o: KernelPsdOptions| kernel_psd(&k, &f, &o).unwrap_err().to_string();
    assert!(err(json!({"type": "linear"}), KernelPsdOptions::default())
        .contains("kernel.type: expected a stationary kernel"));
    assert!(err(json!({"type": "white"}), KernelPsdOptions::default()).contains("options.dx"));
    assert!(err(json!({"type": "se", "lengthscale": -1}), KernelPsdOptions::default())
        .contains("kernel.lengthscale"));
    assert!(err(
        json!({"type": "product", "factors": [{"type": "matern32"}, {"type": "se"}]}),
        KernelPsdOptions::default()
    )
    .contains("kernel.factors[1]"));
    let neg = Points::from_column(vec![-1.0], "f").unwrap();
    assert!(kernel_psd(&json!({"type": "se"}), &neg, &KernelPsdOptions::default())
        .unwrap_err()
        .to_string()
        .contains("freqs[0][0]"));
    let two = Points::from_rows(&[vec![0.0, 0.0]], "f").unwrap();
    assert!(kernel_psd(&json!({"type": "se", "dims": [0]}), &two, &KernelPsdOptions::default())
        .unwrap_err()
        .to_string()
        .contains("Dirac"));
}

#[test]
fn estimator_errors_name_the_field() {
    let o = EstimatorOptions::default();
    assert!(welch(&[1.0, f64::NAN, 2.0], &o).unwrap_err().to_string().contains("signal[1]"));
    let bad = EstimatorOptions { nperseg: Some(8), noverlap: Some(8), ..o.clone() };
    assert!(welch(&[0.0; 32], &bad).unwrap_err().to_string().contains("options.noverlap"));
    let bad = EstimatorOptions { nperseg: Some(8), nfft: Some(4), ..o.clone() };
    assert!(welch(&[0.0; 32], &bad).unwrap_err().to_string().contains("options.nfft"));
    let bad = EstimatorOptions { dx: 0.0, ..o };
    assert!(welch(&[0.0; 32], &bad).unwrap_err().to_string().contains("options.dx"));
}

// ---------------------------------------------------------------- uncertainty PSD

fn se_model(x: Vec<f64>, sf2: f64, l: f64, sn2: f64) -> GpModel {
    let y: Vec<f64> = x.iter().map(|v| 1e-2 * (9.0 * v).sin()).collect();
    let kernel = parse_kernel(&json!({"type": "se", "variance": sf2, "lengthscale": l})).unwrap();
    let noise = Noise {
        fixed: FixedNoise::None,
        learned: Some(LearnedNoise {
            variance: sn2,
            bounds: (1e-12, 1.0),
            fixed: true,
            unset_bounds: false,
        }),
    };
    GpModel::fit(
        Points::from_column(x, "x").unwrap(),
        y,
        kernel,
        Mean::Zero,
        noise,
        &FitOptions { optimize: None, ..FitOptions::default() },
    )
    .unwrap()
}

/// Case 3 (§3.3.3): σ_f = 1e−2, ℓ = 5e−2, σn² = 1e−8, grid M = 1000 with Δx = 1e−3.
const SF2: f64 = 1e-4;
const ELL: f64 = 5e-2;
const SN2: f64 = 1e-8;
const M: usize = 1000;
const DX: f64 = 1e-3;

fn case3_grid() -> Points {
    Points::from_column((0..M).map(|k| k as f64 * DX).collect(), "grid").unwrap()
}

/// Σ_ŷ (+ σn²I) for N observations at `x` (N = 0: the prior).
fn case3_cov(x: &[f64], include_noise: bool) -> Covariance {
    let grid = case3_grid();
    if x.is_empty() {
        let k = kernel_matrix_symmetric(
            parse_kernel(&json!({"type": "se", "variance": SF2, "lengthscale": ELL}))
                .unwrap()
                .as_ref(),
            &grid,
        );
        let mut data: Vec<f64> = (0..M * M).map(|i| k[(i / M, i % M)]).collect();
        let nv = if include_noise { SN2 } else { 0.0 };
        for i in 0..M {
            data[i * M + i] += nv;
        }
        let mut c = Covariance::explicit(data, "cov").unwrap();
        c.noise_variance = nv;
        return c;
    }
    Covariance::from_model(&se_model(x.to_vec(), SF2, ELL, SN2), &grid, include_noise).unwrap()
}

fn equidistant(n: usize) -> Vec<f64> {
    (0..n).map(|i| if n == 1 { 0.5 } else { i as f64 / (n - 1) as f64 }).collect()
}

fn exact_psd(c: &Covariance) -> UncertaintyPsd {
    uncertainty_psd(c, &UncertaintyOptions::new(DX, Method::Exact)).unwrap()
}

#[test]
fn exact_expectation_matches_a_direct_sum() {
    // E[S_l] = scale·fold·Σ_seg u_lᴴ P Σ P u_l / K, written out with explicit loops
    let m = 40;
    let x: Vec<f64> = lcg(3, m * m);
    let mut a = vec![0.0; m * m];
    for i in 0..m {
        for j in 0..m {
            a[i * m + j] = (0..m).map(|k| x[i * m + k] * x[j * m + k]).sum::<f64>() / m as f64
                + if i == j { 0.1 } else { 0.0 };
        }
    }
    let cov = Covariance::explicit(a.clone(), "cov").unwrap();
    for (window, detrend, nfft) in [
        (Window::Hamming, Detrend::Linear, 20),
        (Window::Hann, Detrend::Constant, 16),
        (Window::Boxcar, Detrend::None, 17),
    ] {
        let est = EstimatorOptions {
            dx: 0.5,
            nperseg: Some(16),
            noverlap: Some(8),
            nfft: Some(nfft),
            window,
            detrend,
            ..EstimatorOptions::default()
        };
        let opts = UncertaintyOptions {
            estimator: est.clone(),
            method: Method::Exact,
            include_noise: false,
            jitter: Default::default(),
        };
        let ours = uncertainty_psd(&cov, &opts).unwrap();
        let plan = Plan::new(m, &est, m).unwrap();
        let n = plan.nperseg;
        // P as a matrix
        let mut p = vec![0.0; n * n];
        for i in 0..n {
            let mut e = vec![0.0; n];
            e[i] = 1.0;
            cascal::spectra::estimator::detrend(&mut e, detrend);
            for j in 0..n {
                p[j * n + i] = e[j];
            }
        }
        for l in 0..plan.bins {
            let mut acc = 0.0;
            for s in 0..plan.segments {
                let st = s * plan.step;
                // v = P u_l (complex), then vᴴ Σ v
                let u: Vec<(f64, f64)> = (0..n)
                    .map(|k| {
                        let th = -2.0 * PI * (l * k) as f64 / nfft as f64;
                        (plan.window[k] * th.cos(), plan.window[k] * th.sin())
                    })
                    .collect();
                let v: Vec<(f64, f64)> = (0..n)
                    .map(|i| {
                        (0..n).fold((0.0, 0.0), |acc, k| {
                            (acc.0 + p[i * n + k] * u[k].0, acc.1 + p[i * n + k] * u[k].1)
                        })
                    })
                    .collect();
                for i in 0..n {
                    for j in 0..n {
                        let c = a[(st + i) * m + st + j];
                        acc += c * (v[i].0 * v[j].0 + v[i].1 * v[j].1);
                    }
                }
            }
            let want = acc * plan.scale * plan.fold(l) / plan.segments as f64;
            assert_close(
                ours.psd[l],
                want,
                1e-10,
                1e-15,
                &format!("{window:?}/{detrend:?} bin {l}"),
            );
        }
    }
    // white Σ = σ²I: every bin but DC and Nyquist is 2σ²Δx, whatever the window
    let white = Covariance::explicit(
        (0..64 * 64).map(|i| if i % 65 == 0 { 0.3 } else { 0.0 }).collect(),
        "cov",
    )
    .unwrap();
    let s = uncertainty_psd(&white, &UncertaintyOptions::new(0.01, Method::Exact)).unwrap();
    for l in 1..s.psd.len() - 1 {
        assert_close(s.psd[l], 2.0 * 0.3 * 0.01, 1e-12, 0.0, "white floor");
    }
    assert_close(s.total_power, 0.3, 1e-12, 0.0, "P_t of white noise");
}

#[test]
#[allow(clippy::needless_range_loop)] // bin l of three spectra side by side
fn monte_carlo_converges_to_the_exact_psd() {
    // Case 3.1 with N = 20 observations, M_C = 1000 (Algorithm 2)
    let cov = case3_cov(&equidistant(20), true);
    let exact = exact_psd(&cov);
    let mc = uncertainty_psd(
        &cov,
        &UncertaintyOptions::new(DX, Method::MonteCarlo { samples: 1000, seed: 11 }),
    )
    .unwrap();
    let se = mc.stderr.as_ref().unwrap();
    assert_eq!(mc.jitter, Some(0.0), "Σ + σn²I needs no jitter");
    let mut beyond3 = 0;
    let mut worst: f64 = 0.0;
    for l in 0..exact.psd.len() {
        let z = (mc.psd[l] - exact.psd[l]).abs() / se[l];
        worst = worst.max(z);
        if z > 3.0 {
            beyond3 += 1;
        }
    }
    // Per bin the MC mean is ~normal around E[S_l] with sd ≈ stderr; over 501 bins a few
    // exceed 3 SE by chance (0.27 % each), none should exceed 4.5 SE (7e-6 each).
    println!("MC vs exact: {beyond3} of {} bins beyond 3 SE, worst {worst:.2} SE", exact.psd.len());
    assert!(beyond3 as f64 <= 0.01 * exact.psd.len() as f64, "{beyond3} bins beyond 3 SE");
    assert!(worst < 4.5, "worst bin {worst} SE");
    // same seed, same numbers
    let again = uncertainty_psd(
        &cov,
        &UncertaintyOptions::new(DX, Method::MonteCarlo { samples: 1000, seed: 11 }),
    )
    .unwrap();
    assert_eq!(again.psd, mc.psd);
    assert_close(mc.total_power, exact.total_power, 0.05, 0.0, "P_t");
}

#[test]
fn case3_prior_spectrum_and_noise_floor() {
    let s0 = exact_psd(&case3_cov(&[], true));
    let floor = 2.0 * SN2 * DX;
    // A Hann window over the M·Δx = 1 m record smooths the spectrum over ~±1 bin: to second
    // order E[S] ≈ S + ½σ_W²S'' with σ_W² = 1/3 bin² (∫w'²/(4π²∫w²) for w = sin²(πt/T)).
    // Where eq. 3.25 bends sharply (ξ ≈ 7–18 m⁻¹) that bias exceeds 5 %, up to ~40 % at
    // ξ ≈ 16; elsewhere the thesis's "equals" holds within 5 %.
    let a = 2.0 * PI * PI * ELL * ELL;
    let mut worst_flat: f64 = 0.0;
    for l in 2..s0.freq.len() - 1 {
        // (the last bin is Nyquist, not doubled: scipy's one-sided convention)
        let xi = s0.freq[l];
        let prior = 2.0 * SF2 * ELL * (2.0 * PI).sqrt() * (-a * xi * xi).exp();
        let want = prior + floor;
        let dev = s0.psd[l] / want - 1.0;
        let predicted = 0.5 / 3.0 * (4.0 * a * a * xi * xi - 2.0 * a) * prior / want;
        if predicted.abs() <= 0.025 {
            worst_flat = worst_flat.max(dev.abs());
            assert!(
                dev.abs() < 0.05,
                "N = 0 bin {l} (ξ = {xi}): {} vs eq. 3.25 + 2σn²Δx = {want} ({:.1} %)",
                s0.psd[l],
                dev * 100.0
            );
        } else if predicted < 0.25 && prior > 100.0 * floor {
            assert!(
                (dev - predicted).abs() < 0.2 * predicted.abs() + 0.005,
                "bin {l}: deviation {dev} vs the Hann resolution bias {predicted}"
            );
        } else {
            assert!(dev.abs() < 0.45, "bin {l}: deviation {dev}");
        }
    }
    println!(
        "N = 0: within {:.2} % of eq. 3.25 + noise floor where the Hann resolution bias is small",
        worst_flat * 100.0
    );
    assert_close(s0.total_power, SF2 + SN2, 1e-9, 0.0, "P_t at N = 0");
    // noise floor at high frequency, with and without observations
    for n in [0usize, 20, 100] {
        let s = exact_psd(&case3_cov(&equidistant(n), true));
        for l in (s.freq.len() / 10)..s.freq.len() - 1 {
            assert_close(
                s.psd[l],
                floor,
                0.05,
                0.0,
                &format!("noise floor N = {n} at ξ = {}", s.freq[l]),
            );
        }
    }
}

#[test]
fn case3_total_power_and_placement() {
    let ns = [10usize, 20, 50, 100];
    let p0 = exact_psd(&case3_cov(&[], true)).total_power;
    let mut prev = p0;
    let draws = 12;
    for &n in &ns {
        let eq = exact_psd(&case3_cov(&equidistant(n), true)).total_power;
        assert!(eq < prev, "P_t falls with N: {eq} at N = {n} vs {prev}");
        assert!(eq > SN2 && eq < SF2, "σn² < P_t < σ_f² at N = {n}: {eq}");
        prev = eq;
        let mut random = 0.0;
        for d in 0..draws {
            // uniform draws without replacement (distinct with probability 1; checked)
            let x = lcg(1000 + d as u64 * 31 + n as u64, n);
            let mut sorted = x.clone();
            sorted.sort_by(|a, b| a.partial_cmp(b).unwrap());
            assert!(sorted.windows(2).all(|w| w[1] > w[0]));
            random += exact_psd(&case3_cov(&x, true)).total_power / draws as f64;
        }
        println!("N = {n}: P_t equidistant {eq:.4e}, random (mean of {draws}) {random:.4e}");
        assert!(eq < random, "equidistant P_t {eq} < random {random} at N = {n}");
    }
    assert!(prev < 3.0 * SN2, "P_t approaches σn² by N = 100: {prev}");
    // latent-only variant: no noise floor
    let latent = exact_psd(&case3_cov(&equidistant(100), false));
    assert!(
        latent.total_power < prev - 0.9 * SN2,
        "latent P_t {} excludes σn²",
        latent.total_power
    );
}

#[test]
fn rectangular_window_leaks() {
    // Without a window the periodogram of the non-periodic prior leaks into high frequencies
    // far above the noise floor; Hann (Algorithm 2 step 2) does not.
    let cov = case3_cov(&[], true);
    let mut o = UncertaintyOptions::new(DX, Method::Exact);
    o.estimator.window = Window::Boxcar;
    let boxcar = uncertainty_psd(&cov, &o).unwrap();
    let hann = exact_psd(&cov);
    let l = 300; // ξ = 300 m⁻¹
    println!(
        "ξ = {}: boxcar {:.3e}, hann {:.3e}, floor {:.3e}",
        boxcar.freq[l],
        boxcar.psd[l],
        hann.psd[l],
        2.0 * SN2 * DX
    );
    assert!(boxcar.psd[l] > 5.0 * 2.0 * SN2 * DX, "boxcar leaks");
    assert_close(hann.psd[l], 2.0 * SN2 * DX, 0.05, 0.0, "hann at ξ = 300");
}

#[test]
fn uncertainty_errors_name_the_field() {
    let bad = Covariance::explicit(vec![1.0, 0.5, 0.4, 1.0], "cov").unwrap_err().to_string();
    assert!(bad.contains("cov[1][0]"), "{bad}");
    assert!(Covariance::explicit(vec![1.0, 2.0, 3.0], "cov")
        .unwrap_err()
        .to_string()
        .contains("square"));
    let c = Covariance::explicit(vec![1.0, 0.0, 0.0, 1.0], "cov").unwrap();
    let mut o = UncertaintyOptions::new(1.0, Method::Exact);
    o.estimator.average = Average::Median;
    assert!(uncertainty_psd(&c, &o).unwrap_err().to_string().contains("options.average"));
    let o = UncertaintyOptions::new(1.0, Method::MonteCarlo { samples: 1, seed: 0 });
    assert!(uncertainty_psd(&c, &o).unwrap_err().to_string().contains("options.samples"));
    let uneven = Points::from_column(vec![0.0, 0.1, 0.25], "grid").unwrap();
    assert!(
        grid_spacing(&uneven, "grid").unwrap_err().to_string().contains("grid[1]")
            || grid_spacing(&uneven, "grid").unwrap_err().to_string().contains("grid[2]")
    );
}

// ---------------------------------------------------------------- spatial → temporal

#[test]
fn constant_speed_preserves_variance_and_matches_a_trajectory() {
    let spatial = exact_psd(&case3_cov(&equidistant(20), true));
    for v in [0.05, -2.0] {
        let t = constant_speed_psd(
            &Spectrum { freq: spatial.freq.clone(), psd: spatial.psd.clone() },
            v,
        )
        .unwrap();
        let cx = cumulative_power(&spatial.freq, &spatial.psd, None).unwrap();
        let ct = cumulative_power(&t.freq, &t.psd, None).unwrap();
        assert_close(ct.total, cx.total, 1e-12, 0.0, "variance preserved");
    }
    // Procedure 3 along x(t) = v t with Δt = Δx/v: the same samples, so S_t(f) = S_x(f/v)/v
    let v = 0.05;
    let traj = Trajectory::from_json(
        &json!({"profile": "constant", "x0": 0.0, "speed": v, "dt": DX / v, "samples": M}),
        "trajectory",
    )
    .unwrap();
    let model = se_model(equidistant(20), SF2, ELL, SN2);
    let cov = Covariance::from_model(&model, &traj.x, true).unwrap();
    let temporal = uncertainty_psd(&cov, &UncertaintyOptions::new(traj.dt, Method::Exact)).unwrap();
    let scaled =
        constant_speed_psd(&Spectrum { freq: spatial.freq.clone(), psd: spatial.psd.clone() }, v)
            .unwrap();
    for l in 0..temporal.psd.len() {
        assert_close(temporal.freq[l], scaled.freq[l], 1e-9, 0.0, "f = vξ");
        assert_close(temporal.psd[l], scaled.psd[l], 1e-8, 1e-30, "S_t = S_x/v");
    }
    // an arbitrary (sinusoidal) motion: the exact PSD and Monte Carlo agree on P_t
    let sine = Trajectory::from_json(&json!({"profile": "sine", "center": 0.5, "amplitude": 0.4, "frequency": 2.0, "dt": 1e-3, "samples": 500}), "trajectory").unwrap();
    let cov = Covariance::from_model(&model, &sine.x, true).unwrap();
    let ex = uncertainty_psd(&cov, &UncertaintyOptions::new(sine.dt, Method::Exact)).unwrap();
    let mc = uncertainty_psd(
        &cov,
        &UncertaintyOptions::new(sine.dt, Method::MonteCarlo { samples: 400, seed: 5 }),
    )
    .unwrap();
    assert_close(mc.total_power, ex.total_power, 0.1, 0.0, "P_t along a sine motion");
    // the Hann-weighted mean variance along the path
    let w = Window::Hann.samples(500);
    let weighted: f64 = (0..500).map(|k| w[k] * w[k] * cov.data[k * 500 + k]).sum::<f64>()
        / w.iter().map(|v| v * v).sum::<f64>();
    assert_close(ex.total_power, weighted, 1e-9, 0.0, "P_t = Σw²σ²/Σw²");
    let bad =
        Trajectory::from_json(&json!({"t": [0.0, 1.0, 3.0], "x": [0.0, 0.1, 0.2]}), "trajectory")
            .unwrap_err()
            .to_string();
    assert!(bad.contains("trajectory.t[1]") && bad.contains("equally spaced"), "{bad}");
}

/// Algorithm 2 on the state-space engine: the posterior covariance along a sweep, and so its
/// uncertainty PSD, is the dense engine's for the same model (Matérn-5/2 + noise, 600 readings,
/// grid of 256 points inside and beyond the sweep).
#[test]
fn uncertainty_psd_is_the_same_on_the_statespace_and_dense_engines() {
    let x: Vec<f64> = (0..600).map(|i| 0.05 * i as f64 + 0.01 * (i as f64).sin()).collect();
    let y: Vec<f64> = x.iter().map(|v| (0.7 * v).sin() + 0.2 * (3.1 * v).cos()).collect();
    let kernel = json!({"type": "matern52", "variance": 0.5, "lengthscale": 1.3});
    let fit = |engine: &str| {
        GpModel::fit(
            Points::from_column(x.clone(), "x").unwrap(),
            y.clone(),
            parse_kernel(&kernel).unwrap(),
            Mean::Zero,
            Noise::gaussian(1e-3),
            &FitOptions {
                optimize: None,
                engine: cascal::gp::Engine::parse(Some(&json!(engine)), "engine").unwrap(),
                ..FitOptions::default()
            },
        )
        .unwrap()
    };
    let (ss, de) = (fit("statespace"), fit("dense"));
    assert_eq!((ss.engine(), de.engine()), (Engine::StateSpace, Engine::Dense));
    let dx = 0.125;
    let grid = Points::from_column((0..256).map(|k| k as f64 * dx).collect(), "grid").unwrap();
    let options = UncertaintyOptions::new(dx, Method::Exact);
    let a = uncertainty_psd(&Covariance::from_model(&ss, &grid, true).unwrap(), &options).unwrap();
    let b = uncertainty_psd(&Covariance::from_model(&de, &grid, true).unwrap(), &options).unwrap();
    let scale = b.psd.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert_eq!(a.psd.len(), b.psd.len());
    for (i, (p, q)) in a.psd.iter().zip(&b.psd).enumerate() {
        assert_close(*p, *q, 1e-8, 1e-10 * scale, &format!("PSD bin {i}"));
    }
}
