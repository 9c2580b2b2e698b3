//! OPS optical kinematics (thesis §4.3–4.4, Appendix D): forward model, optical gain,
//! singularities, principal cases, alignment data, inverse models (and their model files) and
//! closed loop.
use crate::common;
#[cfg(target_arch = "wasm32")]
use wasm_bindgen_test::wasm_bindgen_test as test;

use cascal::ops::gain::{det2, CENTRAL_STEP};
use cascal::ops::*;
use serde_json::json;
use std::f64::consts::PI;

fn grid(n: usize) -> Vec<f64> {
    (0..n).map(|k| 2.0 * PI * k as f64 / n as f64).collect()
}

#[test]
fn aligned_systems_put_the_spot_at_the_origin_on_a_64x64_grid() {
    let g = OpsGeometry::default();
    let mut worst: f64 = 0.0;
    for &z in &grid(64) {
        for &x in &grid(64) {
            let s = spot(&g, [z, x], [z, x])
                .unwrap_or_else(|f| panic!("aligned trace at [{z}, {x}] failed: {f}"));
            worst = worst.max(s[0].hypot(s[1]));
        }
    }
    println!("max |spot| aligned over 64x64: {worst:e} m");
    assert!(worst <= 1e-12, "aligned spot {worst:e} m off the origin");
}

#[test]
fn the_printed_appendix_d_frames_do_not_align() {
    // As printed: n_ca = [0,-1,1], n_ce = [1,1,0], T_φx offset [0,-b,0], T_m offset [0,0,-c].
    let printed = OpsGeometry::from_json(&json!({
        "cpa": {"elevationOffset": [0, -0.05, 0], "azimuthMirror": {"normal": [0, -1, 1]}, "elevationMirror": {"normal": [1, 1, 0]}},
        "ptb": {"mirrorOffset": [0, 0, -0.2]}
    }))
    .unwrap();
    let mut aligned = 0;
    let mut total = 0;
    for &z in &grid(8) {
        for &x in &grid(8) {
            total += 1;
            if let Ok(s) = spot(&printed, [z, x], [z, x]) {
                if s[0].hypot(s[1]) < 1e-9 {
                    aligned += 1;
                }
            }
        }
    }
    println!("printed frames: {aligned} of {total} aligned orientations reach the OPS origin");
    assert!(
        aligned < total / 2,
        "the printed frames unexpectedly align at {aligned}/{total} orientations"
    );
}

#[test]
fn the_spot_is_linear_in_the_misalignment() {
    // Eq. 4.7: spot = G_opt Δθ* + O(|Δθ*|²); the relative linearisation error must shrink in
    // proportion to |Δθ*|.
    let g = OpsGeometry::default();
    let mut worst = [0.0_f64; 3];
    for &z in &grid(8) {
        for &x in &grid(8) {
            for (k, mag) in [1e-2, 5e-3, 2.5e-3].iter().enumerate() {
                for dir in [[1.0, 0.0], [0.0, 1.0], [0.6, -0.8]] {
                    let (e, _) =
                        linearisation_error(&g, [z, x], [mag * dir[0], mag * dir[1]]).unwrap();
                    worst[k] = worst[k].max(e);
                }
            }
        }
    }
    println!("linearisation error (relative to sigma_max |dtheta|): |dtheta| = 1e-2: {:.3e}, 5e-3: {:.3e}, 2.5e-3: {:.3e}", worst[0], worst[1], worst[2]);
    assert!(worst[0] < 0.05, "linearisation error {:.3e} at |Δθ| = 1e-2", worst[0]);
    for k in 0..2 {
        let ratio = worst[k] / worst[k + 1];
        assert!(
            (1.8..2.2).contains(&ratio),
            "halving Δθ should halve the relative error, ratio {ratio}"
        );
    }
}

#[test]
fn principal_cases_trace_the_periods_of_figure_4_5() {
    let g = OpsGeometry::default();
    for (case, periods) in [("A", 1.0), ("B", 1.0), ("C", 2.0), ("D", 1.0)] {
        let p = principal_case(&g, case, 256).unwrap();
        println!("case {case}: winding about the centroid {:.6}", p.winding);
        common::assert_close(p.winding.abs(), periods, 0.0, 1e-9, &format!("case {case} periods"));
    }
    // Case C passes the origin exactly at the singular elevations and nowhere else.
    let c = principal_case(&g, "C", 256).unwrap();
    let r: Vec<f64> = c.x.iter().zip(&c.y).map(|(x, y)| x.hypot(*y)).collect();
    let rmax = r.iter().cloned().fold(0.0, f64::max);
    let near: Vec<usize> = (0..r.len()).filter(|&k| r[k] < 1e-3 * rmax).collect();
    assert_eq!(near, vec![64, 192], "case C near-origin samples");
    assert!(
        r[64] < 1e-12 && r[192] < 1e-12,
        "case C at the singular elevations: {:e}, {:e}",
        r[64],
        r[192]
    );
    // A, B, D keep away from the origin.
    for case in ["A", "B", "D"] {
        let p = principal_case(&g, case, 256).unwrap();
        let rmin = p.x.iter().zip(&p.y).map(|(x, y)| x.hypot(*y)).fold(f64::INFINITY, f64::min);
        assert!(rmin > 1e-3, "case {case} comes within {rmin:e} m of the origin");
    }
}

#[test]
fn analytic_gain_matches_central_differences() {
    let g = OpsGeometry::default();
    let mut worst: f64 = 0.0;
    for &z in &grid(16) {
        for &x in &grid(16) {
            let a = optical_gain(&g, [z, x], GainMethod::Analytic, 1e6).unwrap();
            let c = optical_gain(&g, [z, x], GainMethod::Central(CENTRAL_STEP), 1e6).unwrap();
            for r in 0..2 {
                for k in 0..2 {
                    worst = worst.max((a.g[r][k] - c.g[r][k]).abs() / a.singular_values[0]);
                }
            }
        }
    }
    println!("analytic vs central-difference G_opt: max |diff|/sigma_max = {worst:.3e}");
    assert!(worst < 1e-8, "analytic and central-difference gains differ by {worst:e}");
}

#[test]
fn gain_has_the_closed_form_singular_values_2l_and_2l_cos() {
    // A tilt δ of the PTB normal deviates the retro-reflected beam by 2δ; the azimuth stage
    // tilts the normal by Δθz·|cos φx|, the elevation stage by Δθx, in orthogonal directions;
    // the flat mirrors after it preserve angles and lengths. So σ(G) = {2L, 2L|cos φx|}, with
    // L the Rx path length from the PTB mirror to the OPS, and |det G| = 4L²|cos φx|.
    let g = OpsGeometry::default();
    for &z in &grid(12) {
        for &x in &grid(12) {
            let o = optical_gain(&g, [z, x], GainMethod::Analytic, 1e6).unwrap();
            let l = o.return_length;
            let tag = format!("phi = [{z:.3}, {x:.3}]");
            common::assert_close(
                o.singular_values[0],
                2.0 * l,
                1e-12,
                0.0,
                &format!("{tag} sigma_max"),
            );
            common::assert_close(
                o.singular_values[1],
                2.0 * l * x.cos().abs(),
                1e-10,
                1e-15,
                &format!("{tag} sigma_min"),
            );
            common::assert_close(
                o.det.abs(),
                4.0 * l * l * x.cos().abs(),
                1e-10,
                1e-15,
                &format!("{tag} |det|"),
            );
            // L = (c − a sin φx) + b + (z_s + a) + d_ops for the default geometry.
            common::assert_close(
                l,
                0.2 - 0.06 * x.sin() + 0.05 + 0.10 + 0.05,
                1e-12,
                0.0,
                &format!("{tag} L"),
            );
        }
    }
}

#[test]
#[allow(clippy::needless_range_loop)] // (G·F)_rc written out as in the matrix product
fn determinant_vanishes_exactly_at_zenith_and_nadir() {
    let g = OpsGeometry::default();
    let (pz, px) = (grid(64), grid(64));
    let map = determinant_map(&g, &pz, &px).unwrap();
    assert!(map.failures.is_empty(), "{:?}", map.failures.first());
    let mut min_elsewhere = f64::INFINITY;
    let mut max_singular: f64 = 0.0;
    for i in 0..64 {
        for j in 0..64 {
            let d = map.det[i * 64 + j].abs();
            if j == 16 || j == 48 {
                max_singular = max_singular.max(d);
            } else {
                min_elsewhere = min_elsewhere.min(d);
            }
        }
    }
    println!("|det G| at phi_x = pi/2, 3pi/2: <= {max_singular:.3e}; elsewhere >= {min_elsewhere:.3e} (m/rad)^2");
    // Zero to rounding: cos(π/2) in f64 is 6.1e−17 and 4L² < 1.
    assert!(max_singular <= 1e-15);
    assert!(min_elsewhere >= 0.04);
    // The gain guard refuses an inverse there and gives one elsewhere with G·F = I.
    let s = optical_gain(&g, [0.7, PI / 2.0], GainMethod::Analytic, 1e6).unwrap();
    assert!(s.inverse.is_none() && s.reason.as_deref().unwrap().contains("singular"));
    let o = optical_gain(&g, [0.3, 0.7], GainMethod::Analytic, 1e6).unwrap();
    let f = o.inverse.unwrap();
    for r in 0..2 {
        for c in 0..2 {
            let v = o.g[r][0] * f[0][c] + o.g[r][1] * f[1][c];
            common::assert_close(v, if r == c { 1.0 } else { 0.0 }, 0.0, 1e-12, "G·F");
        }
    }
    common::assert_close(o.det, det2(&o.g), 0.0, 0.0, "det");
}

#[test]
fn failed_traces_say_why() {
    let base = OpsGeometry::default();
    let reason = |geom: serde_json::Value, phi: [f64; 2], theta: [f64; 2]| -> String {
        let g = OpsGeometry::from_json(&geom).unwrap();
        let e = trace(&g, phi, theta).expect_err("trace should fail");
        assert!(!e.path.is_empty());
        e.failure.to_string()
    };
    let r = reason(json!({"ptb": {"mirror": {"radius": 0.001}}}), [0.3, 0.7], [0.3, 0.7]);
    assert!(r.contains("misses the PTB mirror"), "{r}");
    let r = reason(json!({"ptb": {"mirror": {"normal": [0, -1, 0]}}}), [0.3, 0.7], [0.3, 0.7]);
    assert!(r.contains("PTB mirror from behind"), "{r}");
    let r = reason(json!({"laser": {"direction": [1, 0, 0]}}), [0.0, 0.0], [0.0, 0.0]);
    assert!(r.contains("parallel to the static mirror"), "{r}");
    let r = reason(json!({"laser": {"position": [0, -0.3, -0.26]}}), [0.0, 0.0], [0.0, 0.0]);
    assert!(r.contains("static mirror plane lies behind"), "{r}");
    let e = trace(&base, [0.0, 0.0], [0.02, 0.0]).unwrap_err();
    assert!(e.failure.to_string().contains("outside the OPS sensitive area"), "{}", e.failure);
    // Never NaN: every successful trace is finite.
    let t = trace(&base, [1.0, 2.0], [1.001, 2.002]).unwrap();
    assert!(t.x.is_finite() && t.y.is_finite());
}

#[test]
fn geometry_json_round_trips_and_names_bad_fields() {
    let g = OpsGeometry::default();
    assert_eq!(OpsGeometry::from_json(&g.to_json()).unwrap(), g);
    assert_eq!(OpsGeometry::from_json(&json!({})).unwrap(), g);
    let err = |v: serde_json::Value| OpsGeometry::from_json(&v).unwrap_err().to_string();
    assert!(err(json!({"ptb": {"mirror": {"radius": -1}}}))
        .starts_with("geometry.ptb.mirror.radius: expected a positive"));
    assert!(err(json!({"laser": {"direction": [0, 0, 0]}}))
        .starts_with("geometry.laser.direction: expected a non-zero"));
    assert!(err(json!({"ops": {"center": [0, 1]}}))
        .starts_with("geometry.ops.center: expected a 3-vector"));
    assert!(err(json!({"ops": {"center": [0, "a", 1]}}))
        .starts_with("geometry.ops.center[1]: expected a finite number"));
    assert!(err(json!({"cpa": {"b": 0.05}})).starts_with("geometry.cpa.b: expected no such field"));
    assert!(err(json!({"ops": {"xAxis": [0, 1, 0]}}))
        .starts_with("geometry.ops.xAxis: expected a direction in the sensor plane"));
    assert!(err(json!([1, 2])).starts_with("geometry: expected an object"));
}

fn train_and_heldout() -> (AlignmentData, AlignmentData, OpsGeometry) {
    let g = OpsGeometry::default();
    let train = simulate_alignment_data(&g, &AlignmentSpec::from_json(&json!({"random": 200, "perturbationsPerOrientation": 2, "perturbation": 5e-3, "opsNoise": 1e-6, "seed": 1})).unwrap()).unwrap();
    let heldout = simulate_alignment_data(
        &g,
        &AlignmentSpec::from_json(&json!({"random": 400, "perturbation": 5e-3, "seed": 99}))
            .unwrap(),
    )
    .unwrap();
    (train, heldout, g)
}

#[test]
fn alignment_data_follow_the_three_step_procedure() {
    let g = OpsGeometry::default();
    let spec = AlignmentSpec::from_json(&json!({"grid": {"phiZ": 6, "phiX": 5}, "perturbationsPerOrientation": 3, "perturbation": 4e-3, "seed": 7})).unwrap();
    let d = simulate_alignment_data(&g, &spec).unwrap();
    assert_eq!(d.len(), 90);
    assert!(d.skipped.is_empty());
    assert!(d.aligned_residual <= 1e-12);
    assert_eq!(simulate_alignment_data(&g, &spec).unwrap(), d, "same seed, same data");
    for i in 0..d.len() {
        assert!(d.dtheta_z[i].abs() <= 4e-3 && d.dtheta_x[i].abs() <= 4e-3);
        let s = spot_at(&g, [d.phi_z[i], d.phi_x[i]], [d.dtheta_z[i], d.dtheta_x[i]]).unwrap();
        assert_eq!([s[0], s[1]], [d.x_ops[i], d.y_ops[i]]);
    }
    // OPS noise: the residual to the noiseless reading has the requested spread.
    let noisy = simulate_alignment_data(
        &g,
        &AlignmentSpec::from_json(&json!({"random": 500, "opsNoise": 1e-5, "seed": 3})).unwrap(),
    )
    .unwrap();
    let mut sq = 0.0;
    for i in 0..noisy.len() {
        let s =
            spot_at(&g, [noisy.phi_z[i], noisy.phi_x[i]], [noisy.dtheta_z[i], noisy.dtheta_x[i]])
                .unwrap();
        sq += (noisy.x_ops[i] - s[0]).powi(2) + (noisy.y_ops[i] - s[1]).powi(2);
    }
    common::assert_close((sq / (2.0 * noisy.len() as f64)).sqrt(), 1e-5, 0.1, 0.0, "OPS noise std");
    let e = AlignmentSpec::from_json(&json!({"grid": {"phiZ": 4}, "random": 3}))
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("spec.phi: expected exactly one of phi, grid, random"), "{e}");
    let e = AlignmentSpec::from_json(&json!({"phi": [[0, 1], [2]]})).unwrap_err().to_string();
    assert!(e.starts_with("spec.phi[1]: expected a pair"), "{e}");
    // An empty list names spec.phi (not "no perturbation reached the OPS").
    let e = AlignmentSpec::from_json(&json!({"phi": []})).unwrap_err().to_string();
    assert_eq!(e, "spec.phi: expected a non-empty list of [φz, φx] pairs in radians");
}

/// The data set from JSON (the JS shape) names the JS keys under the caller's field; from
/// CSV columns, the CSV column names.
#[test]
fn alignment_data_errors_name_the_js_keys_or_the_csv_columns() {
    let g = OpsGeometry::default();
    let d = simulate_alignment_data(
        &g,
        &AlignmentSpec::from_json(&json!({"grid": {"phiZ": 4, "phiX": 3}, "seed": 1})).unwrap(),
    )
    .unwrap();
    assert_eq!(d.len(), 12);
    let js = |d: &AlignmentData| -> serde_json::Value {
        let [a, b, c, e, f, h] = d.columns();
        json!({"phiZ": a, "phiX": b, "xOps": c, "yOps": e, "dthetaZ": f, "dthetaX": h})
    };
    assert_eq!(
        AlignmentData::from_json(&js(&d), "data").unwrap(),
        AlignmentData { skipped: vec![], aligned_residual: 0.0, ..d.clone() }
    );
    let cut = |key: &str, keep: usize| {
        let mut v = js(&d);
        let col: Vec<serde_json::Value> = v[key].as_array().unwrap()[..keep].to_vec();
        v[key] = serde_json::Value::Array(col);
        v
    };
    let err = |v: serde_json::Value, field: &str| {
        AlignmentData::from_json(&v, field).unwrap_err().to_string()
    };
    assert_eq!(
        err(cut("xOps", 11), "data"),
        "data.xOps: expected 12 values like data.phiZ, found 11 values"
    );
    assert_eq!(
        err(cut("yOps", 7), "data"),
        "data.yOps: expected 12 values like data.phiZ, found 7 values"
    );
    assert_eq!(
        err(cut("dthetaX", 10), "heldout"),
        "heldout.dthetaX: expected 12 values like heldout.phiZ, found 10 values"
    );
    assert_eq!(
        err(cut("dthetaZ", 0), "heldout"),
        "heldout.dthetaZ: expected 12 values like heldout.phiZ, found 0 values"
    );
    let empty =
        json!({"phiZ": [], "phiX": [], "xOps": [], "yOps": [], "dthetaZ": [], "dthetaX": []});
    assert_eq!(err(empty, "data"), "data.phiZ: expected at least one row");
    assert_eq!(err(json!({"phiZ": [0]}), "data"), "data.phiX: expected an array of numbers");
    // CSV columns keep their names (the CLI reads phi_z, …, dtheta_x).
    let mut cols = d.columns().map(|c| c.clone());
    cols[2].pop();
    assert_eq!(
        AlignmentData::from_columns(cols).unwrap_err().to_string(),
        "x_ops: expected 12 values like phi_z, found 11 values"
    );
    let mut cols = d.columns().map(|c| c.clone());
    cols[5][3] = f64::NAN;
    assert_eq!(
        AlignmentData::from_columns(cols).unwrap_err().to_string(),
        "dtheta_x[3]: expected a finite number"
    );
    // A GP target the engine has no kernel for is an options error (named options.target),
    // not a fit-time one.
    let e = cascal::ops::inverse::InverseFitSpec::from_json(
        &json!({"method": "gp", "target": "inverseOverCos"}),
    )
    .unwrap_err()
    .to_string();
    assert!(e.starts_with("options.target: expected \"inverse\" or \"gain\" for the GP"), "{e}");
}

#[test]
fn ols_fourier_inverse_recovers_f_opt_on_held_out_orientations() {
    let (train, heldout, g) = train_and_heldout();
    for (target, floor) in [
        (FourierTarget::Gain, 0.05),
        (FourierTarget::InverseOverCos, 0.05),
        (FourierTarget::Inverse, f64::INFINITY),
    ] {
        let t0 = cascal::platform::now();
        let m = InverseModel::fit_fourier(&train, [3, 3], target).unwrap();
        let ms = 1e3 * (cascal::platform::now() - t0);
        let a = accuracy(&m, &heldout, 0.3).unwrap();
        // F̂ against the true F_opt at the held-out orientations with |cos φx| ≥ 0.3.
        let mut worst: f64 = 0.0;
        for i in (0..heldout.len()).filter(|&i| heldout.phi_x[i].cos().abs() >= 0.3).take(100) {
            let phi = [heldout.phi_z[i], heldout.phi_x[i]];
            let f = optical_gain(&g, phi, GainMethod::Analytic, 1e6).unwrap().inverse.unwrap();
            let fh = m.matrix(phi).unwrap();
            let num: f64 =
                (0..4).map(|k| (f[k / 2][k % 2] - fh[k / 2][k % 2]).powi(2)).sum::<f64>().sqrt();
            let den: f64 = (0..4).map(|k| f[k / 2][k % 2].powi(2)).sum::<f64>().sqrt();
            worst = worst.max(num / den);
        }
        println!(
            "OLS order [3,3] target {}: relative RMS {:.4} where |cos phi_x| >= 0.3 ({} rows), {:?} near the singularities ({} rows); max |F̂ − F|/|F| = {worst:.4}; fit {ms:.1} ms on {} rows",
            target.name(), a.relative_rms_well_conditioned, a.rows_well_conditioned, a.relative_rms_near_singular, a.rows_near_singular, train.len()
        );
        assert!(
            a.relative_rms_well_conditioned <= floor,
            "{} misses the 5 % floor: {}",
            target.name(),
            a.relative_rms_well_conditioned
        );
        if floor.is_finite() {
            assert!(worst <= 0.05, "F̂ entries off by {worst}");
        }
    }
}

#[test]
fn gp_inverse_with_the_thesis_kernel_recovers_f_opt() {
    let (train, heldout, _) = train_and_heldout();
    let o = GpInverseOptions { target: FourierTarget::Gain, ..GpInverseOptions::default() };
    let t0 = cascal::platform::now();
    let m = InverseModel::fit_gp(&train, &o).unwrap();
    let ms = 1e3 * (cascal::platform::now() - t0);
    let a = accuracy(&m, &heldout, 0.3).unwrap();
    println!(
        "GP periodic x linear, target gain: relative RMS {:.4} where |cos phi_x| >= 0.3, {:?} near the singularities; fit {ms:.0} ms on {} rows\n{}",
        a.relative_rms_well_conditioned, a.relative_rms_near_singular, train.len(), m.describe()
    );
    assert!(a.relative_rms_well_conditioned <= 0.05);
}

#[test]
fn closed_loop_tracking_has_the_integrator_lag() {
    // Away from the singularities a ramp of v per step leaves e = v/κ (see closed_loop.rs).
    let g = OpsGeometry::default();
    let v = [2e-4, 1e-4];
    let steps = 200;
    let spec = ClosedLoopSpec::from_json(&json!({"trajectory": {"from": [0.2, 0.3], "to": [0.2 + v[0] * (steps - 1) as f64, 0.3 + v[1] * (steps - 1) as f64], "steps": steps}, "gain": 0.5})).unwrap();
    let (train, _, _) = train_and_heldout();
    let models = [
        ("true", InverseModel::exact(&g, 1e-3)),
        ("ols", InverseModel::fit_fourier(&train, [3, 3], FourierTarget::Gain).unwrap()),
    ];
    for (name, m) in &models {
        let run = simulate_closed_loop(&g, m, &spec).unwrap();
        assert!(run.lost.is_empty());
        let last = steps - 1;
        println!(
            "closed loop ({name}): final error [{:.4e}, {:.4e}] vs v/κ = [{:.1e}, {:.1e}]",
            run.error_z[last],
            run.error_x[last],
            v[0] / 0.5,
            v[1] / 0.5
        );
        common::assert_close(
            run.error_z[last],
            v[0] / 0.5,
            0.02,
            0.0,
            &format!("{name} azimuth lag"),
        );
        common::assert_close(
            run.error_x[last],
            v[1] / 0.5,
            0.02,
            0.0,
            &format!("{name} elevation lag"),
        );
    }
}

#[test]
fn closed_loop_through_zenith() {
    // The master crosses φx = π/2 while turning in azimuth: Δθz is unobservable there.
    let g = OpsGeometry::default();
    let spec = ClosedLoopSpec::from_json(&json!({"trajectory": {"from": [0.0, 1.2], "to": [0.6, 1.95], "steps": 300}, "gain": 0.5, "opsNoise": 1e-6, "seed": 2})).unwrap();
    let run = simulate_closed_loop(&g, &InverseModel::exact(&g, 1e-3), &spec).unwrap();
    let near: Vec<usize> = (0..300).filter(|&k| run.phi_x[k].cos().abs() < 0.05).collect();
    let max_near = near.iter().map(|&k| run.error_z[k].abs()).fold(0.0, f64::max);
    // The ramp's steady azimuth lag away from the singularity: v_z/κ.
    let lag = 0.6 / 299.0 / 0.5;
    println!("zenith crossing (true model): max |e_z| near zenith {max_near:.3e} vs ramp lag {lag:.3e}, lost steps {}, max misalignment {:.3e}, final |e| {:.3e}", run.lost.len(), run.max_misalignment, run.misalignment[299]);
    assert!(
        !near.is_empty() && max_near > 3.0 * lag,
        "the azimuth error should grow where it is unobservable"
    );
    // ... and the loop recovers the lag after the crossing.
    common::assert_close(run.error_z[299], lag, 0.2, 0.0, "azimuth lag after the crossing");
    assert!(run.misalignment.iter().all(|m| m.is_finite()));
}

// ---- the inverse model file (cascal.ops-inverse) -------------------------------------------

/// Serialise to text and parse back, as a user saving and loading a file does.
fn through_text(v: &serde_json::Value) -> serde_json::Value {
    serde_json::from_str(&serde_json::to_string(v).unwrap()).unwrap()
}

/// Every prediction of an inverse, as bits: Δθ̂ on `data` and F̂'s entries at `phis`.
fn inverse_bits(m: &InverseModel, data: &AlignmentData, phis: &[[f64; 2]]) -> Vec<u64> {
    let mut out: Vec<u64> =
        m.predict(data).unwrap().iter().flat_map(|p| [p[0].to_bits(), p[1].to_bits()]).collect();
    for f in m.matrices(phis).unwrap() {
        out.extend(f.iter().flatten().map(|v| v.to_bits()));
    }
    out
}

/// Small training and query sets (the GP fits in well under a second), and random
/// orientations including near-singular elevations.
fn small_inverse_data() -> (AlignmentData, AlignmentData, Vec<[f64; 2]>) {
    let g = OpsGeometry::default();
    let train = simulate_alignment_data(&g, &AlignmentSpec::from_json(&json!({"random": 40, "perturbationsPerOrientation": 2, "perturbation": 5e-3, "opsNoise": 1e-6, "seed": 4})).unwrap()).unwrap();
    let query = simulate_alignment_data(
        &g,
        &AlignmentSpec::from_json(&json!({"random": 60, "perturbation": 5e-3, "seed": 5})).unwrap(),
    )
    .unwrap();
    let u = common::lcg(21, 200);
    let mut phis: Vec<[f64; 2]> =
        u.chunks(2).map(|c| [2.0 * PI * c[0] - PI, 2.0 * PI * c[1] - PI]).collect();
    phis.extend([[0.3, PI / 2.0], [1.0, -PI / 2.0 + 1e-9]]);
    (train, query, phis)
}

fn reload(m: &InverseModel) -> InverseModel {
    InverseModel::from_json(&through_text(&m.to_json())).unwrap()
}

#[test]
fn ops_inverse_file_reloads_gp_ols_and_exact_models_to_bit_identical_predictions() {
    let (train, query, phis) = small_inverse_data();
    let mut models = Vec::new();
    for target in [FourierTarget::Gain, FourierTarget::Inverse] {
        let o = GpInverseOptions {
            target,
            optimize: Some(cascal::optimize::OptimizeOptions {
                restarts: 0,
                max_iter: 30,
                seed: 0,
                ..cascal::optimize::OptimizeOptions::default()
            }),
            ..GpInverseOptions::default()
        };
        models.push(InverseModel::fit_gp(&train, &o).unwrap());
    }
    for target in [FourierTarget::Gain, FourierTarget::Inverse, FourierTarget::InverseOverCos] {
        models.push(InverseModel::fit_fourier(&train, [2, 1], target).unwrap());
    }
    models.push(InverseModel::exact(&OpsGeometry::default(), 1e-3));
    for m in &models {
        let file = m.to_json();
        let what = format!("{} {}", file["method"], file["target"]);
        assert_eq!(file["format"], "cascal.ops-inverse");
        assert_eq!(file["version"], 1);
        let back = reload(m);
        assert_eq!(inverse_bits(&back, &query, &phis), inverse_bits(m, &query, &phis), "{what}");
        assert_eq!(back.describe(), m.describe(), "{what}");
        assert_eq!(
            serde_json::to_string(&back.to_json()).unwrap(),
            serde_json::to_string(&file).unwrap(),
            "{what}: written again, the same file"
        );
    }
    // The GP file holds the two cascal.gp files, the OLS file its coefficients; the
    // predictions come from them: a changed coefficient or hyperparameter moves F̂.
    let gp = models[0].to_json();
    assert_eq!(gp["method"], "gp");
    assert_eq!(gp["models"][1]["format"], "cascal.gp");
    let mut edited = through_text(&gp);
    let ls = edited["models"][0]["kernel"]["factors"][1]["lengthscale"][0].as_f64().unwrap();
    edited["models"][0]["kernel"]["factors"][1]["lengthscale"][0] = json!(ls * 1.01);
    assert_ne!(
        inverse_bits(&InverseModel::from_json(&edited).unwrap(), &query, &phis),
        inverse_bits(&models[0], &query, &phis)
    );
    let ols = models[2].to_json();
    assert_eq!(ols["coefficients"][0].as_array().unwrap().len(), 2 * 5 * 3);
    let mut edited = through_text(&ols);
    edited["coefficients"][1][7] = json!(edited["coefficients"][1][7].as_f64().unwrap() + 1e-3);
    assert_ne!(
        inverse_bits(&InverseModel::from_json(&edited).unwrap(), &query, &phis),
        inverse_bits(&models[2], &query, &phis)
    );
}

#[test]
fn malformed_ops_inverse_files_name_the_field() {
    let (train, _, _) = small_inverse_data();
    let ols = InverseModel::fit_fourier(&train, [2, 1], FourierTarget::Gain).unwrap().to_json();
    let o = GpInverseOptions { optimize: None, ..GpInverseOptions::default() };
    let gp = InverseModel::fit_gp(&train, &o).unwrap().to_json();
    let exact = InverseModel::exact(&OpsGeometry::default(), 1e-3).to_json();
    let err = |good: &serde_json::Value, edit: &dyn Fn(&mut serde_json::Value)| {
        let mut v = good.clone();
        edit(&mut v);
        InverseModel::from_json(&through_text(&v)).unwrap_err().to_string()
    };
    let drop = |v: &mut serde_json::Value, k: &str| {
        v.as_object_mut().unwrap().remove(k);
    };
    assert_eq!(
        InverseModel::from_json(&json!(3)).unwrap_err().to_string(),
        "inverse: expected a cascal.ops-inverse model file (an object, got 3)"
    );
    for good in [&ols, &gp, &exact] {
        assert_eq!(
            err(good, &|v| v["format"] = json!("cascal.gp")),
            "format: expected \"cascal.ops-inverse\" (got \"cascal.gp\")"
        );
        assert_eq!(
            err(good, &|v| v["version"] = json!(2)),
            "version: expected 1, the cascal.ops-inverse version this build reads (got 2)"
        );
        assert_eq!(
            err(good, &|v| drop(v, "method")),
            "method: expected \"gp\", \"ols\" or \"true\" (missing)"
        );
    }
    assert_eq!(
        err(&ols, &|v| v["method"] = json!("svd")),
        "method: expected \"gp\", \"ols\" or \"true\" (got \"svd\")"
    );
    // OLS
    assert_eq!(
        err(&ols, &|v| drop(v, "coefficients")),
        "coefficients: expected two lists of coefficients (missing)"
    );
    assert_eq!(
        err(&ols, &|v| v["coefficients"][1][7] = json!(f64::NAN)),
        "coefficients[1][7]: expected a finite number (got null)"
    );
    assert_eq!(
        err(&ols, &|v| {
            v["coefficients"][0].as_array_mut().unwrap().pop();
        }),
        "coefficients[0]: expected 30 values for order [2, 1], found 29 values"
    );
    assert_eq!(
        err(&ols, &|v| {
            v["coefficients"].as_array_mut().unwrap().pop();
        }),
        "coefficients: expected 2 lists, one per row of F̂, found 1 lists"
    );
    assert_eq!(
        err(&ols, &|v| v["order"] = json!([2, 2])),
        "coefficients[0]: expected 50 values for order [2, 2], found 30 values"
    );
    assert_eq!(
        err(&ols, &|v| v["order"][1] = json!(21)),
        "order[1]: expected a whole Fourier order between 0 and 20 (got 21)"
    );
    assert_eq!(
        err(&ols, &|v| v["order"] = json!([2])),
        "order: expected a pair [M, N] of Fourier orders (got [2])"
    );
    assert_eq!(
        err(&ols, &|v| v["rank"] = json!(31)),
        "rank: expected a whole number between 0 and 30 (got 31)"
    );
    assert_eq!(
        err(&ols, &|v| v["target"] = json!("forward")),
        "target: expected \"inverse\", \"gain\" or \"inverseOverCos\""
    );
    assert_eq!(
        err(&ols, &|v| drop(v, "target")),
        "target: expected \"inverse\", \"gain\" or \"inverseOverCos\" (missing)"
    );
    // GP: the two cascal.gp files, each checked by GpModel::from_json under models[k]
    assert_eq!(err(&gp, &|v| v["target"] = json!("inverseOverCos")), "target: expected \"inverse\" or \"gain\" for the GP (the 1/cos φx factor is not a kernel of the engine)");
    assert_eq!(
        err(&gp, &|v| drop(v, "models")),
        "models: expected the two cascal.gp model files (missing)"
    );
    assert_eq!(
        err(&gp, &|v| {
            v["models"].as_array_mut().unwrap().pop();
        }),
        "models: expected 2 cascal.gp model files, found 1 files"
    );
    assert_eq!(
        err(&gp, &|v| v["models"][1] = json!("gp")),
        "models[1]: expected a cascal.gp model file (got \"gp\")"
    );
    assert_eq!(
        err(&gp, &|v| v["models"][1]["format"] = json!("cascal.cascade")),
        "models[1].format: expected \"cascal.gp\""
    );
    assert_eq!(
        err(&gp, &|v| v["models"][0]["y"][2] = json!(f64::NAN)),
        "models[0].y[2]: expected a finite number (got null)"
    );
    let e = err(&gp, &|v| {
        v["models"][1]["y"].as_array_mut().unwrap().pop();
    });
    assert!(e.starts_with("models[1].y: expected 80 values"), "{e}");
    let e = err(&gp, &|v| v["models"][0]["kernel"]["factors"][0]["lengthscale"][1] = json!(-1));
    assert!(e.starts_with("models[0].kernel.factors[0].lengthscale"), "{e}");
    // a 4-column kernel on 2-column inputs: a field error from the GP file, not a panic
    let e = err(&gp, &|v| {
        let x = &mut v["models"][0]["x"];
        let data: Vec<f64> =
            x["data"].as_array().unwrap().iter().map(|t| t.as_f64().unwrap()).collect();
        x["dims"] = json!(2);
        x["data"] = json!(data[..160].to_vec());
    });
    assert!(e.starts_with("models[0]."), "{e}");
    // exact
    assert_eq!(
        err(&exact, &|v| v["damping"] = json!(-1)),
        "damping: expected a non-negative finite damping factor (got -1)"
    );
    assert_eq!(
        err(&exact, &|v| drop(v, "geometry")),
        "geometry: expected the optical set-up (missing)"
    );
    assert!(err(&exact, &|v| v["geometry"]["ptb"]["mirror"]["radius"] = json!(-1))
        .starts_with("geometry.ptb.mirror.radius: expected a positive"));
}
