//! Calibrating bidirectional sweeps on a real record (tests/fixtures/real, AMCI resolver vs
//! an open-loop stepper, configuration 0: one sweep up, one down, a reversal of about 2.4°):
//! the directions are found from the velocity column, the samples at rest are left out, the
//! maps per direction (or with the direction as input) beat one pooled map by
//! cross-validation and on held-out samples, and the request's errors name their fields.

use cascal::io::{parse_csv, CsvOptions};
use cascal::sweeps::{CalibrateRequest, Columns, DirectionModel};
use serde_json::json;

const DEG: f64 = std::f64::consts::PI / 180.0;

/// Configuration 0 of the AMCI record in radians: (reference, sensor, velocity, direction).
fn amci_run0() -> (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>) {
    let text = include_str!("../fixtures/real/amci_resolver_el7211.csv");
    let t = parse_csv(text, "amci_resolver_el7211.csv", &CsvOptions::default()).unwrap();
    let col = |c: &str| t.column(c).unwrap().to_vec();
    let (reference, sensor, velocity, direction, run) = (
        col("reference_deg"),
        col("sensor_deg"),
        col("velocity_deg_s"),
        col("direction"),
        col("run"),
    );
    let rows: Vec<usize> = (0..t.rows).filter(|&i| run[i] == 0.0).collect();
    let pick = |v: &[f64], f: f64| rows.iter().map(|&i| v[i] * f).collect::<Vec<f64>>();
    (pick(&reference, DEG), pick(&sensor, DEG), pick(&velocity, DEG), pick(&direction, 1.0))
}

fn rms(v: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), e| (s + e * e, n + 1));
    (s / n.max(1) as f64).sqrt()
}

#[test]
fn directions_are_found_and_fitted_apart() {
    let (reference, sensor, velocity, direction) = amci_run0();
    // calibrate on every 4th sample, check on the samples two after each
    let every =
        |v: &[f64], from: usize| v.iter().skip(from).step_by(4).copied().collect::<Vec<f64>>();
    let columns = Columns {
        reference: Some(every(&reference, 0)),
        sensor: Some(every(&sensor, 0)),
        velocity: Some(every(&velocity, 0)),
        time: None,
    };
    let req = CalibrateRequest::from_json_with(&json!({}), columns).unwrap();
    let cal = req.calibrate().unwrap();
    let r = &cal.report;
    // the velocity's sign gives the fixture's own direction code nearly everywhere
    let labels = &r.analysis.segmentation.labels;
    let given = every(&direction, 0);
    let moving = labels.iter().filter(|&&l| l != 0).count();
    let agree = labels.iter().zip(&given).filter(|(&l, &d)| l != 0 && l as f64 == d).count();
    assert!(agree as f64 >= 0.98 * moving as f64, "{agree} of {moving}");
    assert_eq!(r.used, moving);
    assert_eq!(r.used + r.left_out, labels.len());
    assert_eq!(r.analysis.segmentation.sweeps.len(), 2, "{:?}", r.analysis.segmentation.sweeps);
    // both ways of fitting the directions apart, compared; the lower CV RMS is chosen
    assert_eq!(r.scores.len(), 2);
    assert!(r.scores.iter().all(|s| s.error.is_none()), "{:?}", r.scores);
    let models: Vec<DirectionModel> = r.scores.iter().map(|s| s.model).collect();
    assert_eq!(models, [DirectionModel::PerDirection, DirectionModel::DirectionInput]);
    let score = |m: DirectionModel| r.scores.iter().find(|s| s.model == m).unwrap().cv_rms;
    let best = r.scores.iter().map(|s| s.cv_rms).fold(f64::INFINITY, f64::min);
    assert_eq!(best, score(r.chosen));
    // ISO 230-2's mean reversal is the directions' mean error difference, ≈ −2.4°
    let b = r.analysis.iso230.as_ref().unwrap().bidirectional.as_ref().unwrap();
    assert!((b.mean_reversal.abs() / DEG - 2.44).abs() < 0.3, "B̄ {}°", b.mean_reversal / DEG);
    assert!(r.reason.contains("reversal value B"), "{}", r.reason);
    // held out: the chosen maps beat the pooled one and no calibration, and the band holds
    let (xs, ys, ds) = (every(&sensor, 2), every(&reference, 2), every(&direction, 2));
    let p = cal.predict(&xs, &ds).unwrap();
    let err = rms(p.mean.iter().zip(&ys).map(|(m, y)| m - y));
    let raw = rms(xs.iter().zip(&ys).map(|(x, y)| x - y));
    let pooled_req = CalibrateRequest::from_json_with(
        &json!({"directionModel": "pooled"}),
        Columns {
            reference: Some(every(&reference, 0)),
            sensor: Some(every(&sensor, 0)),
            velocity: Some(every(&velocity, 0)),
            time: None,
        },
    )
    .unwrap();
    let pooled = pooled_req.calibrate().unwrap();
    assert_eq!(pooled.report.scores.len(), 1);
    // a map that ignores the direction splits the reversal: it loses by CV and held out
    assert!(pooled.report.scores[0].cv_rms > 3.0 * best, "{}", pooled.report.reason);
    let pp = pooled.predict(&xs, &ds).unwrap();
    let pooled_err = rms(pp.mean.iter().zip(&ys).map(|(m, y)| m - y));
    assert!(err < 0.3 * pooled_err && pooled_err < raw, "{err:e} {pooled_err:e} {raw:e}");
    let inside = p
        .mean
        .iter()
        .zip(&p.variance)
        .zip(&ys)
        .filter(|((m, v), y)| (*y - *m).abs() <= cascal::gp::Z99 * v.sqrt())
        .count();
    assert!(inside as f64 >= 0.97 * ys.len() as f64, "{inside} of {}", ys.len());
    // a reading of unknown direction: the two maps' midpoint, the band widened by half their gap
    let up = cal.predict(&xs[..3], &[1.0; 3]).unwrap();
    let down = cal.predict(&xs[..3], &[-1.0; 3]).unwrap();
    let unknown = cal.predict(&xs[..3], &[0.0; 3]).unwrap();
    for i in 0..3 {
        let half = 0.5 * (up.mean[i] - down.mean[i]);
        assert!((unknown.mean[i] - (up.mean[i] + down.mean[i]) / 2.0).abs() < 1e-15);
        let v = 0.5 * (up.variance[i] + down.variance[i]) + half * half;
        assert!((unknown.variance[i] - v).abs() <= 1e-12 * v);
    }
}

#[test]
fn calibration_requests_name_their_fields() {
    let n = 60;
    let reference: Vec<f64> = (0..n).map(|i| (i as f64 * 0.1).sin()).collect();
    let sensor: Vec<f64> =
        reference.iter().enumerate().map(|(i, r)| r + 1e-3 * (7.0 * i as f64).sin()).collect();
    let err = |v: serde_json::Value| {
        let mut v = v;
        v["reference"] = json!(reference);
        CalibrateRequest::from_json_with(&v, Columns::default()).err().unwrap().to_string()
    };
    assert!(err(json!({})).contains("sensor"));
    assert!(err(json!({"sensor": sensor, "fit": {"x": [1]}})).contains("fit.x"));
    assert!(
        err(json!({"sensor": sensor, "fit": {"kernel": {"type": "nope"}}})).contains("fit.kernel")
    );
    assert!(err(json!({"sensor": sensor, "directionModel": "both"})).contains("directionModel"));
    assert!(err(json!({"sensor": sensor, "fits": {}})).contains("fits"));
    let ok = CalibrateRequest::from_json_with(
        &json!({"reference": reference, "sensor": sensor,
                "fit": {"kernel": {"type": "matern32", "variance": 1e-4, "lengthscale": 1.0}}}),
        Columns::default(),
    )
    .unwrap();
    let cal = ok.calibrate().unwrap();
    let e = cal.predict(&[0.1, 0.2], &[1.0]).err().unwrap().to_string();
    assert!(e.contains("direction"), "{e}");
    let e = cal.predict(&[0.1], &[2.0]).err().unwrap().to_string();
    assert!(e.contains("direction[0]"), "{e}");
}
