//! simulateCpa (thesis eq. 4.33–4.35) and cpaPreset.
#[cfg(target_arch = "wasm32")]
use wasm_bindgen_test::wasm_bindgen_test as test;
mod common;

use cascal::cpa::{cpa_preset, simulate_cpa, CpaOptions, THEODOLITE_NOISE_VAR};
use cascal::kernels::parse_kernel;
use common::assert_close;
use std::f64::consts::PI;

fn small(seed: u64) -> CpaOptions {
    CpaOptions { seed, teeth: 4, n2: 25, n1: 400 }
}

#[test]
fn seeded_and_deterministic() {
    let a = simulate_cpa(small(7)).unwrap();
    let b = simulate_cpa(small(7)).unwrap();
    let c = simulate_cpa(small(8)).unwrap();
    assert_eq!(a, b);
    assert_ne!(a.stage1.cpa, c.stage1.cpa);
}

#[test]
fn grids_exclude_the_endpoint_and_held_out_are_cell_centres() {
    let s = simulate_cpa(small(1)).unwrap();
    assert_eq!(s.stage0.truth.len(), 25);
    assert_eq!(s.stage1.truth.len(), 400);
    assert_eq!(s.held_out.truth.len(), 400);
    // z outer: row 1 of the 5 × 5 grid is (0, 2π/5); row 5 is (2π/5, 0).
    assert_close(s.stage0.truth.row(1)[1], 2.0 * PI / 5.0, 1e-15, 0.0, "grid step");
    assert_close(s.stage0.truth.row(5)[0], 2.0 * PI / 5.0, 1e-15, 0.0, "grid step z");
    let max = s.stage1.truth.data().iter().cloned().fold(0.0, f64::max);
    assert_close(max, 2.0 * PI * 19.0 / 20.0, 1e-14, 0.0, "last grid point excludes 2π");
    assert_close(s.held_out.truth.row(0)[0], PI / 20.0, 1e-15, 0.0, "first cell centre");
    assert_close(s.held_out.truth.row(21)[1], 3.0 * PI / 20.0, 1e-14, 0.0, "cell centre x");
}

/// Recompute eq. 4.33/4.34 from the drawn coefficients, written out term by term.
#[test]
fn readings_follow_eq_4_33_to_4_35() {
    let s = simulate_cpa(small(3)).unwrap();
    let n = 4.0;
    for axis in 0..2 {
        let e = &s.errors.axes[axis];
        for (set, name) in [(&s.stage1, "stage1"), (&s.held_out, "held_out"), (&s.stage0, "stage0")] {
            for r in 0..set.truth.len() {
                let t = set.truth.row(r);
                let (tz, tx) = (t[0], t[1]);
                let ser = |u: f64| -> f64 {
                    let mut v = 0.0;
                    for k in 1..=3 {
                        let kf = k as f64;
                        v += e.ptb_c[k - 1] / kf.powi(3) * (kf * u).sin() + e.ptb_d[k - 1] / kf.powi(3) * (kf * u).cos();
                    }
                    v
                };
                let eta_theta = ser(tz) * ser(tx);
                let mut eta_phi = eta_theta;
                for k in 1..=3 {
                    let a = k as f64 * n * t[axis];
                    eta_phi += e.cpa_a_high[k - 1] * a.sin() + e.cpa_b_high[k - 1] * a.cos();
                }
                eta_phi += (e.cpa_a_low[0] * tz.sin() + e.cpa_b_low[0] * tz.cos()) * (e.cpa_a_low[0] * tx.sin() + e.cpa_b_low[0] * tx.cos());
                assert_close(set.ptb.row(r)[axis], t[axis] - eta_theta, 0.0, 1e-15, &format!("{name} ptb[{r}][{axis}]"));
                assert_close(set.cpa.row(r)[axis], t[axis] - eta_phi, 0.0, 1e-15, &format!("{name} cpa[{r}][{axis}]"));
            }
        }
    }
    assert_eq!(s.errors.axes[0].ptb_c.len(), 3);
    assert_eq!(s.errors.axes[0].cpa_a_high.len(), 3);
    assert_eq!(s.errors.axes[0].cpa_a_low.len(), 1);
}

/// Coefficient and noise variances of §4.5.4, pooled over seeds: the sample variance of
/// M draws has relative standard error √(2/M); the bounds are 5 of those.
#[test]
fn variances_match_section_4_5_4() {
    let (mut ptb, mut high, mut low, mut eps) = (vec![], vec![], vec![], vec![]);
    for seed in 0..300 {
        let s = simulate_cpa(CpaOptions { seed, teeth: 4, n2: 25, n1: 4 }).unwrap();
        for axis in 0..2 {
            let e = &s.errors.axes[axis];
            ptb.extend(e.ptb_c.iter().chain(&e.ptb_d));
            high.extend(e.cpa_a_high.iter().chain(&e.cpa_b_high));
            low.extend(e.cpa_a_low.iter().chain(&e.cpa_b_low));
            let truth = s.stage0.truth_axis(axis);
            eps.extend(truth.iter().zip(&s.stage0.theodolite[axis]).map(|(t, y)| t - y));
        }
    }
    for (v, want, name) in [(&ptb, 2.5e-3, "ptb c,d"), (&high, 1e-4, "cpa a_H,b_H"), (&low, 2.5e-3, "cpa a_L,b_L"), (&eps, THEODOLITE_NOISE_VAR, "theodolite ε")] {
        let m = v.len() as f64;
        let var = v.iter().map(|x| x * x).sum::<f64>() / m;
        let rel = 5.0 * (2.0 / m).sqrt();
        assert!((var / want - 1.0).abs() < rel, "{name}: sample variance {var:e} vs {want:e} (M = {m})");
    }
}

#[test]
fn only_the_theodolite_is_noisy() {
    let s = simulate_cpa(small(5)).unwrap();
    // PTB and CPA readings are exact functions of the truth (checked above); the theodolite
    // differs from the truth by noise of σ = 1e-3.
    let d: Vec<f64> = s.stage0.truth_axis(0).iter().zip(&s.stage0.theodolite[0]).map(|(t, y)| t - y).collect();
    assert!(d.iter().any(|x| x.abs() > 1e-5));
    assert!(d.iter().all(|x| x.abs() < 6e-3));
    assert!(s.stage1.theodolite[0].is_empty());
}

#[test]
fn bad_options_are_typed_errors() {
    let e = simulate_cpa(CpaOptions { n2: 24, ..small(0) }).unwrap_err().to_string();
    assert!(e.contains("n2") && e.contains("perfect square"), "{e}");
    let e = simulate_cpa(CpaOptions { n1: 3, ..small(0) }).unwrap_err().to_string();
    assert!(e.contains("n1"), "{e}");
    let e = simulate_cpa(CpaOptions { teeth: 0, ..small(0) }).unwrap_err().to_string();
    assert!(e.contains("teeth"), "{e}");
    assert!(cpa_preset(4, 2).unwrap_err().to_string().contains("axis"));
    assert!(cpa_preset(0, 0).unwrap_err().to_string().contains("teeth"));
}

#[test]
fn preset_is_eq_4_30_to_4_32() {
    for axis in 0..2 {
        let p = cpa_preset(4, axis).unwrap();
        assert_eq!(p["propagation"], "full");
        let st = p["stages"].as_array().unwrap();
        assert_eq!(st.len(), 2);
        for s in st {
            assert_eq!(s["mean"]["type"], "input");
            assert_eq!(s["mean"]["dim"], axis);
        }
        let k0 = parse_kernel(&st[0]["kernel"]).unwrap();
        let k1 = parse_kernel(&st[1]["kernel"]).unwrap();
        // stage 0: variance + 2 lengthscales free; stage 1: 2 × variance + 1 + 2 lengthscales.
        assert_eq!(k0.n_theta(), 3);
        assert_eq!(k1.n_theta(), 5);
        let f = &st[1]["kernel"]["factors"];
        assert_eq!(f[0]["dims"][0], axis);
        assert_close(f[0]["period"].as_f64().unwrap(), PI / 2.0, 1e-15, 0.0, "p_H = 2π/n");
        // the H factor repeats every 2π/n along its axis only
        let a = [0.3, 1.1];
        let mut b = a;
        b[axis] += PI / 2.0;
        let h = parse_kernel(&f[0]).unwrap();
        assert_close(h.eval(&a, &b, false), h.eval(&a, &a, false), 1e-12, 0.0, "H periodic in p_H");
    }
}
