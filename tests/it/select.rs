//! `kernel: "auto"`: the candidates, the choice against the lookup tables on the same folds,
//! the calibrated band, and the cascade stage that chooses its own kernel.

use crate::common;
#[cfg(target_arch = "wasm32")]
use wasm_bindgen_test::wasm_bindgen_test as test;

use cascal::cascade::CascadeRequest;
use cascal::gp::select::{candidates, select, spans_a_turn, table_through};
use cascal::gp::{FitOptions, FitRequest, Folds, Mean, Noise};
use cascal::lookup::Interpolation;
use cascal::Points;
use common::{assert_close, lcg};
use serde_json::json;
use std::f64::consts::TAU;

fn sweep(n: usize, f: impl Fn(f64) -> f64, noise: f64, seed: u64) -> (Vec<f64>, Vec<f64>) {
    let u = lcg(seed, n);
    let x: Vec<f64> = (0..n).map(|i| i as f64 * TAU / n as f64).collect();
    let y = x.iter().zip(&u).map(|(&t, e)| t + f(t) + noise * (e - 0.5)).collect();
    (x, y)
}

/// The candidate set follows the data: periodic forms only when the input spans a turn,
/// lengthscales never below the sampling, one candidate pinned to interpolate.
#[test]
fn candidates_follow_the_inputs() {
    let (x, y) = sweep(100, |t| 1e-3 * t.sin(), 0.0, 1);
    let r: Vec<f64> = x.iter().zip(&y).map(|(a, b)| b - a).collect();
    let turn = candidates(&Points::new(x.clone(), 1, "x").unwrap(), &r);
    assert!(spans_a_turn(&x));
    assert!(turn.iter().any(|c| c.name.starts_with("wrapped_brownian")));
    assert_eq!(turn.iter().filter(|c| c.interpolating).count(), 1);
    let half: Vec<f64> = x.iter().map(|t| t / 2.0).collect();
    assert!(!spans_a_turn(&half));
    let line = candidates(&Points::new(half, 1, "x").unwrap(), &r);
    assert!(line.iter().all(|c| !c.name.contains("periodic") && !c.name.contains("wrapped")));
    let spacing = TAU / 200.0;
    for c in &line {
        for leaf in c.kernel["terms"].as_array().unwrap() {
            if let Some(lo) = leaf["bounds"]["lengthscale"][0].as_f64() {
                assert_close(lo, spacing, 1e-9, 0.0, &c.name);
            }
        }
    }
}

/// A smooth error with reading noise: a smoothing kernel wins, beats both lookup tables on
/// the same folds, and its reported CV is the chosen candidate's.
#[test]
fn a_smooth_error_is_fitted_better_than_the_table() {
    let (x, y) = sweep(150, |t| 2e-3 * t.sin() + 5e-4 * (3.0 * t).cos(), 4e-4, 2);
    let s = select(
        &Points::new(x, 1, "x").unwrap(),
        &y,
        Mean::Input(0),
        &Noise::gaussian(1e-8),
        &FitOptions::default(),
        5,
    )
    .unwrap();
    let sel = &s.selection;
    let chosen = &sel.candidates[sel.chosen];
    assert!(chosen.error.is_none());
    assert!(!chosen.name.contains("(table)"), "{}", sel.reason);
    assert_eq!(s.cross_validation.rms, chosen.cv_rms);
    assert_eq!(sel.tables.len(), 2);
    assert!(sel.tables.iter().all(|t| t.cv_rms > chosen.cv_rms), "{sel:?}");
    assert!(!sel.table_wins);
    assert_eq!(s.cross_validation.block, Some(1));
}

/// A noise-free random walk (the Brownian prior's own kind of path): the table-equivalent
/// candidate is kept, and it reproduces the linear table at every interior held-out row.
#[test]
fn the_table_equivalent_candidate_is_the_linear_table() {
    let n = 60;
    let x: Vec<f64> = (0..n).map(|i| i as f64 * 0.1).collect();
    let u = lcg(3, n);
    let mut walk = 0.0;
    let y: Vec<f64> = x
        .iter()
        .zip(&u)
        .map(|(t, e)| {
            walk += 0.05 * (e - 0.5);
            t + walk
        })
        .collect();
    let s = select(
        &Points::new(x.clone(), 1, "x").unwrap(),
        &y,
        Mean::Input(0),
        &Noise::gaussian(1e-8),
        &FitOptions::default(),
        5,
    )
    .unwrap();
    let sel = &s.selection;
    let table_like = sel.candidates.iter().position(|c| c.name.contains("(table)")).unwrap();
    assert_eq!(sel.chosen, table_like, "{}", sel.reason);
    // the chosen model conditioned on every other row predicts what the table through them does
    let kept: Vec<usize> = (0..n).step_by(2).collect();
    let table = table_through(&kept, &x, &y, Interpolation::Linear).unwrap();
    let req = json!({"x": {"dims": 1, "data": kept.iter().map(|&i| x[i]).collect::<Vec<_>>()},
                     "y": kept.iter().map(|&i| y[i]).collect::<Vec<_>>(),
                     "kernel": sel.candidates[table_like].kernel, "mean": {"type": "input", "dim": 0},
                     "noise": {"type": "gaussian", "variance": 1e-12, "fixed": true},
                     "optimize": false, "crossValidation": false});
    let m = FitRequest::from_json(&req).unwrap().fit().unwrap();
    let held: Vec<f64> = (1..n - 1).step_by(2).map(|i| x[i]).collect();
    let p = m.predict(&Points::new(held.clone(), 1, "xq").unwrap(), false).unwrap();
    for (q, mu) in held.iter().zip(&p.mean) {
        assert_close(*mu, table.eval(*q), 1e-8, 1e-10, &format!("at {q}"));
    }
}

/// fitGp with kernel "auto": the report carries the selection and the CV; the calibrated band
/// holds on the folds and the predictions carry its factor.
#[test]
fn fit_gp_auto_reports_and_calibrates() {
    let (x, y) = sweep(120, |t| 1e-3 * (2.0 * t).sin(), 2e-4, 4);
    let req = json!({"x": {"dims": 1, "data": x}, "y": y, "kernel": "auto",
                     "mean": {"type": "input", "dim": 0}});
    let m = FitRequest::from_json(&req).unwrap().fit().unwrap();
    let r = m.report();
    let cv = r.cross_validation.as_ref().unwrap();
    assert!(r.selection.is_some());
    assert_eq!(m.band_scale(), cv.band_scale);
    assert!(
        cv.band_scale >= 1.0 && cv.calibrated_coverage99 >= 0.99 && cv.calibrated_coverage90 >= 0.9
    );
    let raw = json!({"x": {"dims": 1, "data": [0.0, 1.0, 2.0, 3.0]}, "y": [0.0, 1.0, 0.5, 0.2],
                     "kernel": "auto"});
    let e = FitRequest::from_json(&raw).unwrap().fit().unwrap_err().to_string();
    assert!(e.contains("at least 10 targets"), "{e}");
    let bad = json!({"x": [0.0], "y": [0.0], "kernel": {"type": "se"}, "band": "wide"});
    assert!(FitRequest::from_json(&bad).unwrap_err().to_string().contains("band"));
    // the CV the request asked for, on the folds it names
    let cv_only = json!({"x": {"dims": 1, "data": (0..40).map(|i| i as f64).collect::<Vec<_>>()},
                         "y": (0..40).map(|i| (i as f64 * 0.3).sin()).collect::<Vec<_>>(),
                         "kernel": {"type": "matern32", "lengthscale": 3.0}, "crossValidation": 4});
    let m = FitRequest::from_json(&cv_only).unwrap().fit().unwrap();
    let cv = m.report().cross_validation.clone().unwrap();
    assert_eq!(cv, m.cross_validate_folds(&Folds::blocked(4)).unwrap());
    assert_eq!(m.band_scale(), 1.0);
}

/// A cascade stage with kernel "auto" chooses on its own targets (for a later stage, the
/// stage above's predictions) and carries the selection and its calibrated band.
#[test]
fn a_cascade_stage_chooses_its_kernel() {
    let n = 80;
    let theo: Vec<f64> = (0..n).map(|i| i as f64 * TAU / n as f64).collect();
    let ptb: Vec<f64> = theo.iter().map(|t| t + 1e-3 * t.sin()).collect();
    let enc: Vec<f64> = ptb.iter().map(|t| t + 2e-3 * (2.0 * t).cos()).collect();
    let req = json!({"stages": [
        {"input": {"dims": 1, "data": ptb}, "target": theo, "kernel": "auto"},
        {"input": {"dims": 1, "data": enc}, "reference": {"dims": 1, "data": ptb}, "kernel": "auto"}]});
    let c = CascadeRequest::from_json(&req).unwrap().fit().unwrap();
    for s in c.stages() {
        let sel = s.selection.as_ref().expect("a selection per auto stage");
        assert!(sel.candidates[sel.chosen].error.is_none());
        let cv = s.cross_validation.as_ref().unwrap();
        assert_eq!(s.model.band_scale(), cv.band_scale);
    }
    assert!(c.report()["stages"][1]["selection"]["candidates"].is_array());
}

/// On the CPA's first stage (a 5 × 5 grid of bench angles over the turn, thesis §4.5.4) the
/// candidates include a periodic kernel over both angles, and `auto` then calibrates the
/// cascade as well as the hand-made preset does (held-out RMS against the truth at the cell
/// centres within 1 %).
#[test]
fn cpa_stage0_auto_finds_the_periodic_kernel() {
    use cascal::cpa::{cpa_cascade_request, simulate_cpa, CpaFitOptions, CpaOptions, CpaReadings};
    for (seed, axis) in [(1u64, 0usize), (2, 0)] {
        let s = simulate_cpa(CpaOptions { seed, ..CpaOptions::default() }).unwrap();
        let readings = CpaReadings {
            ptb0: s.stage0.ptb.clone(),
            theodolite0: s.stage0.theodolite[axis].clone(),
            cpa1: s.stage1.cpa.clone(),
            ptb1: s.stage1.ptb.clone(),
        };
        let truth = s.held_out.truth_axis(axis);
        let held_out_rms = |auto: bool| {
            let mut req =
                cpa_cascade_request(&readings, &CpaFitOptions { axis, ..Default::default() })
                    .unwrap();
            req.stages[0].auto = auto;
            let c = req.fit().unwrap();
            let p = c.predict(&s.held_out.cpa, false).unwrap();
            let sq: f64 = p.mean.iter().zip(&truth).map(|(a, b)| (a - b).powi(2)).sum();
            let chosen =
                c.stages()[0].selection.as_ref().map(|sel| sel.candidates[sel.chosen].name.clone());
            ((sq / truth.len() as f64).sqrt(), chosen)
        };
        let (preset, _) = held_out_rms(false);
        let (auto, chosen) = held_out_rms(true);
        assert_eq!(chosen.as_deref(), Some("periodic+constant"), "seed {seed}");
        assert!(
            auto <= 1.01 * preset,
            "seed {seed}: auto {auto:e} against the preset's {preset:e}"
        );
    }
}
