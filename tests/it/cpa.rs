//! simulateCpa (thesis eq. 4.33–4.35) and cpaPreset.
use crate::common;
use cascal::gp::Engine;
#[cfg(target_arch = "wasm32")]
use wasm_bindgen_test::wasm_bindgen_test as test;

use cascal::cascade::Propagation;
use cascal::cpa::{
    calibrate_axis, cpa_preset, cpa_preset_form, simulate_cpa, CpaFitOptions, CpaOptions,
    KernelForm, THEODOLITE_NOISE_VAR,
};
use cascal::gp::{FitOptions, GpModel, Mean, Noise};
use cascal::kernels::parse_kernel;
use cascal::lookup::CpaLookup;
use cascal::Points;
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
        for (set, name) in [(&s.stage1, "stage1"), (&s.held_out, "held_out"), (&s.stage0, "stage0")]
        {
            for r in 0..set.truth.len() {
                let t = set.truth.row(r);
                let (tz, tx) = (t[0], t[1]);
                let ser = |u: f64| -> f64 {
                    let mut v = 0.0;
                    for k in 1..=3 {
                        let kf = k as f64;
                        v += e.ptb_c[k - 1] / kf.powi(3) * (kf * u).sin()
                            + e.ptb_d[k - 1] / kf.powi(3) * (kf * u).cos();
                    }
                    v
                };
                let eta_theta = ser(tz) * ser(tx);
                let mut eta_phi = eta_theta;
                for k in 1..=3 {
                    let a = k as f64 * n * t[axis];
                    eta_phi += e.cpa_a_high[k - 1] * a.sin() + e.cpa_b_high[k - 1] * a.cos();
                }
                eta_phi += (e.cpa_a_low[0] * tz.sin() + e.cpa_b_low[0] * tz.cos())
                    * (e.cpa_a_low[0] * tx.sin() + e.cpa_b_low[0] * tx.cos());
                assert_close(
                    set.ptb.row(r)[axis],
                    t[axis] - eta_theta,
                    0.0,
                    1e-15,
                    &format!("{name} ptb[{r}][{axis}]"),
                );
                assert_close(
                    set.cpa.row(r)[axis],
                    t[axis] - eta_phi,
                    0.0,
                    1e-15,
                    &format!("{name} cpa[{r}][{axis}]"),
                );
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
    for (v, want, name) in [
        (&ptb, 2.5e-3, "ptb c,d"),
        (&high, 1e-4, "cpa a_H,b_H"),
        (&low, 2.5e-3, "cpa a_L,b_L"),
        (&eps, THEODOLITE_NOISE_VAR, "theodolite ε"),
    ] {
        let m = v.len() as f64;
        let var = v.iter().map(|x| x * x).sum::<f64>() / m;
        let rel = 5.0 * (2.0 / m).sqrt();
        assert!(
            (var / want - 1.0).abs() < rel,
            "{name}: sample variance {var:e} vs {want:e} (M = {m})"
        );
    }
}

#[test]
fn only_the_theodolite_is_noisy() {
    let s = simulate_cpa(small(5)).unwrap();
    // PTB and CPA readings are exact functions of the truth (checked above); the theodolite
    // differs from the truth by noise of σ = 1e-3.
    let d: Vec<f64> =
        s.stage0.truth_axis(0).iter().zip(&s.stage0.theodolite[0]).map(|(t, y)| t - y).collect();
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
    for bad in [0.0, -1e-6, f64::NAN, f64::INFINITY, 0.5] {
        let e = cpa_preset_form(4, 0, KernelForm::Product, bad).unwrap_err().to_string();
        assert!(e.starts_with("referenceNoiseVariance") && e.contains("theodolite"), "{e}");
    }
}

/// The reference's noise variance fixes stage 0's noise and floors stage 1's.
#[test]
fn preset_uses_the_reference_noise() {
    let p = cpa_preset_form(4, 1, KernelForm::Product, 4e-8).unwrap();
    let n0 = Noise::from_spec(&p["stages"][0]["noise"]).unwrap().learned.unwrap();
    assert_eq!((n0.variance, n0.fixed), (4e-8, true));
    let n1 = Noise::from_spec(&p["stages"][1]["noise"]).unwrap().learned.unwrap();
    assert!(!n1.fixed && n1.bounds.0 == 4e-8 && n1.variance >= 4e-8, "{n1:?}");
}

#[test]
fn preset_is_eq_4_30_to_4_32() {
    for axis in 0..2 {
        let p = cpa_preset(4, axis).unwrap();
        assert_eq!(p["propagation"], "none");
        let st = p["stages"].as_array().unwrap();
        assert_eq!(st.len(), 2);
        for s in st {
            assert_eq!(s["mean"]["type"], "input");
            assert_eq!(s["mean"]["dim"], axis);
        }
        let k0 = parse_kernel(&st[0]["kernel"]).unwrap();
        let k1 = parse_kernel(&st[1]["kernel"]).unwrap();
        // stage 0: variance + 2 lengthscales free; stage 1 (product): σ_H² and ℓ_H (σ_L² is
        // fixed: only σ_H²·σ_L² is identifiable; ℓ_L is fixed at 1, see cpa_preset_form).
        assert_eq!(k0.n_theta(), 3);
        assert_eq!(k1.n_theta(), 2);
        assert_eq!(
            parse_kernel(
                &cpa_preset_form(4, axis, KernelForm::Sum, THEODOLITE_NOISE_VAR).unwrap()["stages"]
                    [1]["kernel"]
            )
            .unwrap()
            .n_theta(),
            3
        );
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

fn rms(a: &[f64], b: &[f64]) -> f64 {
    (a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / a.len() as f64).sqrt()
}

/// The structured CPA cascade on a 40 × 40 grid with n = 2 teeth (the grid must sample the
/// kernel's highest harmonics above their Nyquist rate — with 4 teeth that takes the thesis's
/// 80 × 80 grid, which `cargo bench --bench cpa` runs): both modes calibrate, the calibration
/// holds between the training points (held-out RMS within 1.3× the training RMS, far below
/// the uncalibrated error), and 5-fold CV is reported.
#[test]
fn calibration_generalises_between_grid_points() {
    let s = simulate_cpa(CpaOptions { seed: 2, teeth: 2, n2: 25, n1: 1600 }).unwrap();
    for axis in 0..2 {
        for mode in [Propagation::None, Propagation::Full] {
            let opts = CpaFitOptions {
                axis,
                teeth: 2,
                propagation: mode,
                optimize: Some(serde_json::json!({"restarts": 0, "maxIter": 15, "seed": 1})),
                ..CpaFitOptions::default()
            };
            let c = calibrate_axis(
                &s.stage0.ptb,
                &s.stage0.theodolite[axis],
                &s.stage1.cpa,
                &s.stage1.ptb,
                &opts,
            )
            .unwrap();
            let stages = c.cascade.stages();
            assert_eq!(
                (stages[0].model.engine(), stages[1].model.engine()),
                (Engine::Dense, Engine::Fourier),
                "the engine choice at 25 and 1600 points"
            );
            let stage1 = &stages[1].model;
            let train = stage1.predict_mean(&s.stage1.cpa).unwrap();
            let latent = stage1.predict(&s.held_out.cpa, false).unwrap();
            let (held, var) = (latent.mean.clone(), latent.variance.clone());
            let (tr, he) =
                (rms(&train, &s.stage1.truth_axis(axis)), rms(&held, &s.held_out.truth_axis(axis)));
            let uncal = rms(&s.held_out.cpa.column(axis), &s.held_out.truth_axis(axis));
            assert!(
                he <= 1.3 * tr && he < 0.3 * uncal,
                "axis {axis} {mode:?}: train {tr:e}, held {he:e}, uncalibrated {uncal:e}"
            );
            assert!(var.iter().all(|v| v.is_finite() && *v >= 0.0));
            assert_eq!(stages[1].cross_validation.as_ref().unwrap().fold_rms.len(), 5);
            assert_eq!(stages[1].propagated_rank > 0, mode == Propagation::Full);
            // the honest band: its parts add up, stage 0 enters only in mode "none" (in
            // "full" it is in the latent posterior already), and it holds the truth
            let p = c.predict(&s.held_out.cpa).unwrap();
            let s0 = stages[0].model.predict(&s.held_out.cpa, false).unwrap();
            for i in 0..held.len() {
                assert_eq!(p.mean[i], held[i]);
                assert_eq!(p.latent[i], var[i]);
                assert_eq!(
                    p.upstream[i],
                    if mode == Propagation::None { s0.variance[i] } else { 0.0 }
                );
                assert_close(
                    p.variance[i],
                    p.latent[i] + p.noise + p.upstream[i],
                    1e-15,
                    0.0,
                    "band parts",
                );
            }
            assert!(p.noise >= opts.reference_noise_variance, "stage-1 noise floor: {:e}", p.noise);
            let truth = s.held_out.truth_axis(axis);
            let inside = (0..held.len())
                .filter(|&i| {
                    (p.mean[i] - truth[i]).abs() <= cascal::simulate::Z99 * p.variance[i].sqrt()
                })
                .count() as f64
                / held.len() as f64;
            assert!(
                inside >= 0.95,
                "axis {axis} {mode:?}: 99 % band holds the truth at {:.1} % of the held-out points",
                100.0 * inside
            );
        }
        // the Fourier engine's likelihood is σ² I + F Fᵀ: per-point variances (mode diagonal)
        // are refused when it is forced, with the reason
        let mut req = cascal::cpa::cpa_request(
            &s.stage0.ptb,
            &s.stage0.theodolite[axis],
            &s.stage1.cpa,
            &s.stage1.ptb,
            &CpaFitOptions {
                axis,
                teeth: 2,
                propagation: Propagation::Diagonal,
                ..CpaFitOptions::default()
            },
        )
        .unwrap();
        req["stages"][1]["engine"] = serde_json::json!("fourier");
        let e = cascal::cascade::CascadeRequest::from_json(&req)
            .unwrap()
            .fit()
            .unwrap_err()
            .to_string();
        assert!(e.contains("stages[1]") && e.contains("per-point"), "{e}");
    }
}

/// The bilinear periodic table reproduces its nodes and interpolates linearly between them.
#[test]
fn lookup_table_cascade_hits_its_nodes() {
    let s = simulate_cpa(CpaOptions { seed: 3, teeth: 4, n2: 25, n1: 400 }).unwrap();
    let l = CpaLookup::fit(&s.stage0.ptb, &s.stage0.theodolite[0], &s.stage1.cpa, &s.stage1.ptb, 0)
        .unwrap();
    // at node (i, j) the stage-1 table holds target − reading, so querying the node position
    // returns reading(node) + target − reading.
    for r in [0usize, 17, 233, 399] {
        let node = l.stage1.node(r / 20, r % 20);
        let c = l.stage1.eval(node);
        let target = s.stage1.ptb.row(r)[0]
            + l.stage0.eval([s.stage1.ptb.row(r)[0], s.stage1.ptb.row(r)[1]]);
        assert_close(c, target - s.stage1.cpa.row(r)[0], 1e-12, 1e-15, "node value");
        // periodic: one period further is the same value
        assert_close(
            l.stage1.eval([node[0] + 2.0 * PI, node[1] - 2.0 * PI]),
            c,
            1e-12,
            1e-15,
            "periodic",
        );
    }
    // halfway between two nodes along x: the mean of the two
    let (a, b) = (l.stage1.eval(l.stage1.node(3, 4)), l.stage1.eval(l.stage1.node(3, 5)));
    let mid = [l.stage1.node(3, 4)[0], 0.5 * (l.stage1.node(3, 4)[1] + l.stage1.node(3, 5)[1])];
    assert_close(l.stage1.eval(mid), 0.5 * (a + b), 1e-12, 1e-15, "bilinear");
    let e = CpaLookup::fit(
        &s.stage0.ptb,
        &s.stage0.theodolite[0],
        &Points::new(vec![0.0; 6], 2, "x").unwrap(),
        &Points::new(vec![0.0; 6], 2, "x").unwrap(),
        0,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("square grid"), "{e}");
}

/// Figures 4.14–4.15: for the stage-0 (PTB) model fitted on the 5 × 5 grid, a pure azimuth
/// sweep at θ_x = π (midway between grid lines) has a larger mean predictive variance than
/// the diagonal sweep θ_z = θ_x (through the grid nodes).
#[test]
fn ptb_model_is_less_certain_between_grid_lines() {
    for seed in 0..3 {
        let s = simulate_cpa(CpaOptions { seed, teeth: 4, n2: 25, n1: 400 }).unwrap();
        let st = cpa_preset(4, 0).unwrap();
        let m = GpModel::fit(
            s.stage0.ptb.clone(),
            s.stage0.theodolite[0].clone(),
            parse_kernel(&st["stages"][0]["kernel"]).unwrap(),
            Mean::Input(0),
            Noise::from_spec(&st["stages"][0]["noise"]).unwrap(),
            &FitOptions::default(),
        )
        .unwrap();
        let sweep = |f: &dyn Fn(f64) -> [f64; 2]| {
            let pts: Vec<f64> = (0..200).flat_map(|k| f(2.0 * PI * k as f64 / 200.0)).collect();
            let p = m.predict(&Points::new(pts, 2, "sweep").unwrap(), false).unwrap();
            p.variance.iter().sum::<f64>() / p.variance.len() as f64
        };
        let azimuth = sweep(&|t| [t, PI]);
        let diagonal = sweep(&|t| [t, t]);
        assert!(
            azimuth > diagonal,
            "seed {seed}: mean variance azimuth sweep {azimuth:e} vs diagonal {diagonal:e}"
        );
        println!("seed {seed}: stage-0 mean predictive variance, azimuth sweep at θx = π {azimuth:.3e}, diagonal {diagonal:.3e} (ratio {:.2})", azimuth / diagonal);
    }
}

/// The one-angle `encoder` preset is the §4.5 stage-1 product (eq. 4.32) on a single input:
/// periods 2π/N and 2π on column 0. On an encoder whose error repeats every tooth (App. C's
/// per-tooth decoding error) plus once per turn, it predicts held-out angles far better than
/// the once-per-turn `ptb` preset, which cannot represent the tooth harmonic.
#[test]
fn encoder_preset_models_the_tooth_harmonic_of_one_angle() {
    let teeth = 4;
    let presets = cascal::cpa::kernel_presets(1, teeth, 0).unwrap();
    let find =
        |id: &str| presets.as_array().unwrap().iter().find(|p| p["id"] == id).unwrap().clone();
    let encoder = find("encoder");
    let factors = encoder["kernel"]["factors"].as_array().unwrap();
    let periods: Vec<f64> = factors.iter().map(|f| f["period"].as_f64().unwrap()).collect();
    assert_close(periods[0], 2.0 * PI / teeth as f64, 1e-15, 0.0, "tooth period");
    assert_close(periods[1], 2.0 * PI, 1e-15, 0.0, "turn period");
    assert!(factors.iter().all(|f| f["dims"] == serde_json::json!([0])));
    // the encoder's reading φ of the true angle θ, 160 training and 37 held-out poses
    let error = |t: f64| 2e-3 * (teeth as f64 * t + 0.3).sin() + 1e-3 * (t - 1.0).cos();
    let poses = |n: usize, off: f64| (0..n).map(move |i| 2.0 * PI * (i as f64 + off) / n as f64);
    let train: Vec<f64> = poses(160, 0.0).collect();
    let held: Vec<f64> = poses(37, 0.5).collect();
    let reading = |t: &f64| t + error(*t);
    let rms = |preset: &serde_json::Value| {
        let m = GpModel::fit(
            Points::from_column(train.iter().map(reading).collect(), "x").unwrap(),
            train.clone(),
            parse_kernel(&preset["kernel"]).unwrap(),
            Mean::from_spec(&preset["mean"]).unwrap(),
            Noise::from_spec(
                &serde_json::json!({"type": "gaussian", "variance": 1e-10, "fixed": true}),
            )
            .unwrap(),
            &FitOptions::default(),
        )
        .unwrap();
        let p = m
            .predict(&Points::from_column(held.iter().map(reading).collect(), "xq").unwrap(), false)
            .unwrap();
        (p.mean.iter().zip(&held).map(|(m, t)| (m - t).powi(2)).sum::<f64>() / held.len() as f64)
            .sqrt()
    };
    let (with_teeth, per_turn) = (rms(&encoder), rms(&find("ptb")));
    println!("held-out RMS: encoder preset {with_teeth:.3e} rad, ptb preset {per_turn:.3e} rad");
    assert!(with_teeth < 1e-6, "encoder preset: held-out RMS {with_teeth:e} rad");
    assert!(with_teeth < 0.1 * per_turn, "encoder {with_teeth:e} vs ptb {per_turn:e} rad");
}

/// One rule for a request over the preset: given options go over the preset's key by key, so
/// `optimize: {restarts: 2}` keeps the preset's `maxIter` (60) and `seed`, in the JSON request
/// and in the typed one alike.
#[test]
fn optimize_overrides_merge_over_the_preset_key_by_key() {
    let opts = CpaFitOptions {
        optimize: Some(serde_json::json!({"restarts": 2})),
        ..CpaFitOptions::default()
    };
    let settings = cascal::cpa::cpa_settings(&opts).unwrap();
    for s in settings["stages"].as_array().unwrap() {
        assert_eq!(s["optimize"], serde_json::json!({"restarts": 2, "maxIter": 60, "seed": 0}));
    }
    let s = simulate_cpa(small(1)).unwrap();
    let readings = cascal::cpa::CpaReadings {
        ptb0: s.stage0.ptb.clone(),
        theodolite0: s.stage0.theodolite[0].clone(),
        cpa1: s.stage1.cpa.clone(),
        ptb1: s.stage1.ptb.clone(),
    };
    let typed = cascal::cpa::cpa_cascade_request(&readings, &opts).unwrap();
    let json = cascal::cascade::CascadeRequest::from_json(
        &cascal::cpa::cpa_request(
            &readings.ptb0,
            &readings.theodolite0,
            &readings.cpa1,
            &readings.ptb1,
            &opts,
        )
        .unwrap(),
    )
    .unwrap();
    for (a, b) in typed.stages.iter().zip(&json.stages) {
        let o = a.options.optimize.as_ref().unwrap();
        assert_eq!((o.restarts, o.max_iter, o.seed), (2, 60, 0));
        assert_eq!(a.options, b.options);
        assert_eq!(a.input, b.input);
        assert_eq!(a.kernel.to_spec(), b.kernel.to_spec());
    }
    assert_eq!(typed.options, json.options);
    // optimize: false turns the optimiser off on both stages
    let off =
        CpaFitOptions { optimize: Some(serde_json::json!(false)), ..CpaFitOptions::default() };
    let typed = cascal::cpa::cpa_cascade_request(&readings, &off).unwrap();
    assert!(typed.stages.iter().all(|s| s.options.optimize.is_none()));
}

/// A fitCpa request names every field it does not take, inside stage0 and stage1 too.
#[test]
fn cpa_requests_reject_unknown_fields_with_their_path() {
    let s = simulate_cpa(small(2)).unwrap();
    let pts = |p: &cascal::Points| serde_json::json!({"dims": p.dims(), "data": p.data()});
    let request = |extra0: serde_json::Value| {
        let mut stage0 =
            serde_json::json!({"input": pts(&s.stage0.ptb), "target": s.stage0.theodolite[0]});
        if let (Some(o), Some(e)) = (stage0.as_object_mut(), extra0.as_object()) {
            o.extend(e.clone());
        }
        serde_json::json!({"stage0": stage0, "stage1": {"input": pts(&s.stage1.cpa), "reference": pts(&s.stage1.ptb)}, "axis": 0})
    };
    assert!(cascal::cpa::CpaRequest::from_json(&request(serde_json::json!({}))).is_ok());
    let e = cascal::cpa::CpaRequest::from_json(&request(serde_json::json!({"taget": [1.0]})))
        .unwrap_err()
        .to_string();
    assert_eq!(e, "stage0.taget: expected no such field; stage0 takes input, target");
    let mut r = request(serde_json::json!({}));
    r["stage1"]["optimize"] = serde_json::json!({});
    let e = cascal::cpa::CpaRequest::from_json(&r).unwrap_err().to_string();
    assert_eq!(e, "stage1.optimize: expected no such field; stage1 takes input, reference");
    r["stage1"].as_object_mut().unwrap().remove("optimize");
    r["stage0"] = serde_json::json!(3);
    let e = cascal::cpa::CpaRequest::from_json(&r).unwrap_err().to_string();
    assert!(e.starts_with("stage0: expected an object {input, target}"), "{e}");
}
