//! Dynamic error budget (Procedure 2, eq. 3.1–3.3) against closed forms.

use crate::common;
#[cfg(target_arch = "wasm32")]
use wasm_bindgen_test::wasm_bindgen_test as test;

use cascal::spectra::budget::{error_budget, BudgetSpec};
use cascal::spectra::TransferFunction;
use common::assert_close;
use serde_json::{json, Value};
use std::f64::consts::PI;

fn budget(v: Value) -> cascal::spectra::BudgetResult {
    error_budget(&BudgetSpec::from_json(&v).unwrap()).unwrap()
}

#[test]
fn white_sensor_noise_through_a_first_order_loop() {
    // P = 1, C = ω_c/s: T = ω_c/(s + ω_c); ∫₀^∞ S₀ |T(i2πf)|² df = S₀ ω_c / 4
    let (s0, wc) = (2e-6, 2.0 * PI * 50.0);
    let fc = wc / (2.0 * PI);
    for (plant, controller) in [
        (json!({"num": [1.0], "den": [1.0]}), json!({"num": [wc], "den": [1.0, 0.0]})),
        (
            json!({"zeros": [], "poles": [], "gain": 1.0}),
            json!({"zeros": [], "poles": [0.0], "gain": wc}),
        ),
    ] {
        let r = budget(
            json!({"freq": {"from": fc * 1e-6, "to": fc * 1e7, "points": 200001}, "plant": plant, "controller": controller,
            "sources": [{"name": "sensor noise", "at": "sensor", "psd": {"white": s0}}]}),
        );
        // the grid misses ∫ below f_min (≈ S₀ f_min) and above f_max (≈ S₀ f_c²/f_max)
        assert_close(r.total.variance, s0 * wc / 4.0, 2e-6, 0.0, "S₀ω_c/4");
        assert_close(
            r.contributions[0].knowledge.variance,
            s0 * (fc * 1e7 - fc * 1e-6),
            1e-9,
            0.0,
            "e_k = ε",
        );
        for k in (0..r.freq.len()).step_by(997) {
            let w = 2.0 * PI * r.freq[k];
            assert_close(
                r.complementary[k].norm_sqr(),
                wc * wc / (w * w + wc * wc),
                1e-12,
                0.0,
                "|T|²",
            );
            assert_close((r.sensitivity[k] + r.complementary[k]).re, 1.0, 1e-12, 0.0, "S + T = 1");
        }
    }
}

#[test]
fn uncorrelated_sources_add_in_power() {
    let freq: Vec<f64> = (1..=400).map(|k| k as f64 * 0.5).collect();
    let table = json!({"freq": [0.5, 50.0, 200.0], "psd": [1e-9, 4e-9, 0.0]});
    let r = budget(json!({"freq": freq,
        "plant": {"num": [1.0], "den": [0.01, 0.1, 0.0]},
        "controller": {"zeros": [-20.0], "poles": [-400.0], "gain": 800.0},
        "sources": [
            {"name": "reference", "at": "reference", "psd": {"white": 1e-10}},
            {"name": "force", "at": "input", "psd": table},
            {"name": "floor", "at": "output", "psd": {"white": 3e-10}},
            {"name": "calibration", "at": "sensor", "psd": {"kernel": {"type": "se", "variance": 1e-8, "lengthscale": 0.01}, "speed": 0.5}}]}));
    let n = r.freq.len();
    let sum_var: f64 = r.contributions.iter().map(|c| c.total.variance).sum();
    assert_close(r.total.variance, sum_var, 1e-13, 0.0, "variances add");
    for k in 0..n {
        let s: f64 = r.contributions.iter().map(|c| c.total.psd[k]).sum();
        assert_close(r.total.psd[k], s, 1e-14, 0.0, "PSDs add");
        let (sv, ps) = (r.sensitivity[k].norm_sqr(), r.process_sensitivity[k].norm_sqr());
        assert_close(
            r.contributions[0].total.psd[k],
            sv * 1e-10,
            1e-12,
            0.0,
            "reference through S",
        );
        assert_close(r.contributions[2].total.psd[k], sv * 3e-10, 1e-12, 0.0, "output through S");
        assert_close(
            r.contributions[1].performance.psd[k],
            ps * r.contributions[1].total.psd[k] / ps,
            1e-12,
            0.0,
            "input through PS",
        );
        assert_close(
            r.contributions[3].performance.psd[k],
            sv * r.contributions[3].knowledge.psd[k],
            1e-12,
            0.0,
            "e_p of ε through S",
        );
        assert_close(
            r.contributions[3].total.psd[k],
            r.complementary[k].norm_sqr() * r.contributions[3].knowledge.psd[k],
            1e-12,
            0.0,
            "e_t of ε through T",
        );
    }
    let shares: f64 = r.contributions.iter().map(|c| c.share).sum();
    assert_close(shares, 1.0, 1e-12, 0.0, "shares");
    let mut ranks: Vec<usize> = r.contributions.iter().map(|c| c.rank).collect();
    ranks.sort();
    assert_eq!(ranks, vec![1, 2, 3, 4]);
    let first = r.contributions.iter().find(|c| c.rank == 1).unwrap();
    assert!(r.contributions.iter().all(|c| c.total.variance <= first.total.variance));
    assert_eq!(r.ranking[0], first.name);
    assert_close(
        *r.cumulative.last().unwrap(),
        r.total.variance,
        1e-13,
        0.0,
        "cumulative ends at the total",
    );
    // the kernel source is S_x(f/v)/v: se one-sided 2σ²ℓ√(2π)exp(−2π²ℓ²ξ²)
    let (v, l) = (0.5, 0.01);
    let xi = r.freq[10] / v;
    assert_close(
        r.contributions[3].knowledge.psd[10],
        2.0 * 1e-8 * l * (2.0 * PI).sqrt() * (-2.0 * PI * PI * l * l * xi * xi).exp() / v,
        1e-12,
        0.0,
        "kernel source",
    );
    // the table source interpolates linearly
    assert_close(r.contributions[1].knowledge.psd[0], 0.0, 0.0, 0.0, "not at the sensor");
}

#[test]
fn measured_response_interpolates_and_matches_the_model() {
    let tf =
        TransferFunction::from_json(&json!({"num": [3.0, 1.0], "den": [1.0, 2.0, 5.0]}), "plant")
            .unwrap();
    let freq: Vec<f64> = (0..50).map(|k| 0.1 * k as f64).collect();
    let h: Vec<_> = freq.iter().map(|f| tf.eval(*f, "plant").unwrap()).collect();
    let measured = TransferFunction::from_json(&json!({"freq": freq, "re": h.iter().map(|c| c.re).collect::<Vec<_>>(), "im": h.iter().map(|c| c.im).collect::<Vec<_>>()}), "plant").unwrap();
    for (k, f) in freq.iter().enumerate() {
        let m = measured.eval(*f, "plant").unwrap();
        assert_close(m.re, h[k].re, 1e-15, 0.0, "table point");
    }
    let mid = measured.eval(0.15, "plant").unwrap();
    assert_close(mid.re, 0.5 * (h[1].re + h[2].re), 1e-14, 0.0, "linear interpolation");
    // zpk of the same system: 3(s + 1/3)/((s + 1 − 2i)(s + 1 + 2i))
    let zpk = TransferFunction::from_json(
        &json!({"zeros": [-1.0 / 3.0], "poles": [[-1.0, 2.0], [-1.0, -2.0]], "gain": 3.0}),
        "plant",
    )
    .unwrap();
    for f in [0.0, 0.3, 7.0] {
        let (a, b) = (tf.eval(f, "p").unwrap(), zpk.eval(f, "p").unwrap());
        assert_close(a.re, b.re, 1e-13, 1e-15, "zpk re");
        assert_close(a.im, b.im, 1e-13, 1e-15, "zpk im");
    }
    let err = measured.eval(10.0, "plant").unwrap_err().to_string();
    assert!(err.contains("plant.freq"), "{err}");
}

#[test]
fn budget_errors_name_the_field() {
    let base = json!({"freq": [1.0, 2.0], "plant": {"num": [1.0], "den": [1.0]}, "controller": {"num": [1.0], "den": [1.0, 0.0]},
        "sources": [{"name": "a", "at": "sensor", "psd": {"white": 1.0}}]});
    let err = |patch: &dyn Fn(&mut Value)| {
        let mut v = base.clone();
        patch(&mut v);
        match BudgetSpec::from_json(&v).and_then(|s| error_budget(&s)) {
            Ok(_) => panic!("accepted {v}"),
            Err(e) => e.to_string(),
        }
    };
    assert!(err(&|v| v["sources"][0]["at"] = json!("plant")).contains("sources[0].at"));
    assert!(err(&|v| v["plant"] = json!({"num": [1.0]})).contains("plant.den"));
    assert!(err(&|v| v["controller"]["den"] = json!([0.0, 0.0])).contains("controller.den"));
    assert!(err(&|v| v["freq"] = json!([1.0, 1.0])).contains("freq[1]"));
    assert!(err(&|v| v["sources"][0]["psd"] = json!({"freq": [1.0, 2.0], "psd": [1.0, -1.0]}))
        .contains("sources[0].psd.psd[1]"));
    // a periodic kernel is budgeted as lines (its sinusoids), not refused
    let mut periodic = base.clone();
    periodic["sources"][0]["psd"] = json!({"kernel": {"type": "periodic"}, "speed": 1.0});
    let r = error_budget(&BudgetSpec::from_json(&periodic).unwrap()).unwrap();
    assert!(!r.knowledge.lines.is_empty() && r.knowledge.variance > 0.0);
    assert!(err(&|v| v["freq"] = json!([0.0, 1.0])).contains("controller"));
    assert!(err(&|v| v["extra"] = json!(1)).contains("extra"));
}

/// A source PSD given as a bare list aligned with the budget's `freq` is the same source as
/// the table `{freq, psd}` on that grid; a list of the wrong length or with a negative value
/// names the field.
#[test]
fn a_bare_psd_list_on_the_budget_grid() {
    let freq: Vec<f64> = (0..200).map(|i| 0.5 + i as f64 * 0.75).collect();
    let psd: Vec<f64> = freq.iter().map(|f| 1e-8 / (1.0 + (f / 20.0f64).powi(2))).collect();
    let spec = |source: Value| {
        json!({"freq": freq, "plant": {"num": [1.0], "den": [1.0]}, "controller": {"num": [2.0 * PI * 10.0], "den": [1.0, 0.0]},
                                      "sources": [{"name": "s", "at": "sensor", "psd": source}]})
    };
    let bare = budget(spec(json!(psd)));
    let table = budget(spec(json!({"freq": freq, "psd": psd})));
    assert_eq!(bare.total.variance, table.total.variance);
    assert_eq!(bare.cumulative, table.cumulative);
    assert!(bare.total.variance > 0.0);
    let err = |source: Value| {
        BudgetSpec::from_json(&spec(source)).and_then(|s| error_budget(&s)).unwrap_err().to_string()
    };
    let e = err(json!(psd[..199].to_vec()));
    assert!(
        e.starts_with("sources[0].psd: expected 200 PSD values, one per budget frequency"),
        "{e}"
    );
    let mut negative = psd.clone();
    negative[7] = -1.0;
    let e = err(json!(negative));
    assert!(e.starts_with("sources[0].psd[7]: expected a one-sided PSD value >= 0"), "{e}");
}
