//! Deployable corrections (crate::export): the trigonometric form against the engines' mean,
//! the lookup tables' stated worst-case deviation against a denser grid, the C header compiled
//! and run, the CLI, and typed errors for bad input.
use crate::common;
#[cfg(target_arch = "wasm32")]
use wasm_bindgen_test::wasm_bindgen_test as test;

use cascal::cascade::{Cascade, CascadeRequest};
use cascal::export::{
    export_correction, to_c_header, to_csv, to_json, Correction, ExportOptions, Source,
};
use cascal::gp::{Engine, FitOptions, GpModel, Mean, Noise};
use cascal::kernels::parse_kernel;
use cascal::Points;
use common::lcg;
use serde_json::{json, Value};
use std::f64::consts::PI;

const TAU: f64 = 2.0 * PI;

fn opts(v: Value) -> ExportOptions {
    ExportOptions::from_json(&v).unwrap()
}

fn fit(x: Points, y: Vec<f64>, kernel: Value, mean: Mean, noise: f64, engine: Engine) -> GpModel {
    let options = FitOptions { optimize: None, engine, ..FitOptions::default() };
    let mut n = Noise::gaussian(noise);
    if let Some(l) = n.learned.as_mut() {
        l.fixed = true;
    }
    GpModel::fit(x, y, parse_kernel(&kernel).unwrap(), mean, n, &options).unwrap()
}

/// The CPA preset's stage-1 kernel (k_H(φ_z; 2π/4) · k_L(φ; 2π), eq. 4.32) on a 2-D grid.
fn cpa_2d(engine: Engine, side: usize) -> GpModel {
    let mut data = Vec::new();
    let mut y = Vec::new();
    let e = lcg(11, side * side);
    for i in 0..side {
        for j in 0..side {
            let (a, b) = (TAU * i as f64 / side as f64, TAU * j as f64 / side as f64);
            data.extend([a, b]);
            y.push(
                a + 0.01 * (4.0 * a).sin()
                    + 0.004 * (8.0 * a + 0.3).cos()
                    + 0.03 * (a.sin() + 0.5 * a.cos()) * (b.cos() - 0.2 * b.sin())
                    + 1e-4 * (e[i * side + j] - 0.5),
            );
        }
    }
    let k = json!({"type": "product", "factors": [
        {"type": "periodic", "dims": [0], "period": TAU / 4.0, "lengthscale": 1.2, "variance": 1e-4,
         "fixed": ["period"], "bounds": {"lengthscale": [1.0, 10.0]}},
        {"type": "periodic", "dims": [0, 1], "period": TAU, "lengthscale": [1.0, 1.0], "variance": 1.0,
         "fixed": ["period", "variance", "lengthscale"]}]});
    fit(Points::new(data, 2, "x").unwrap(), y, k, Mean::Input(0), 1e-6, engine)
}

/// A non-periodic 1-D model (squared exponential over [−1, 2]).
fn se_1d() -> GpModel {
    let n = 40;
    let x: Vec<f64> = (0..n).map(|i| -1.0 + 3.0 * i as f64 / (n - 1) as f64).collect();
    let y = x.iter().map(|x| 0.5 * x + 0.05 * (4.0 * x).sin()).collect();
    let k = json!({"type": "se", "variance": 0.01, "lengthscale": 0.4});
    fit(Points::from_column(x, "x").unwrap(), y, k, Mean::Zero, 1e-8, Engine::Dense)
}

fn random_points(n: usize, dims: usize, seed: u64, lo: f64, hi: f64) -> Points {
    let u = lcg(seed, n * dims);
    Points::new(u.iter().map(|v| lo + (hi - lo) * v).collect(), dims, "q").unwrap()
}

fn worst_relative(c: &Correction, q: &Points, want: &[f64]) -> f64 {
    let range = c.max_deviation.range;
    (0..q.len()).map(|i| (c.evaluate(q.row(i)) - want[i]).abs() / range).fold(0.0, f64::max)
}

#[test]
fn trig_reproduces_the_mean_of_both_engines_1d_with_input_mean() {
    for engine in [Engine::Dense, Engine::Fourier] {
        let m = common::periodic_model_1d(engine);
        assert_eq!(m.engine(), engine.name());
        let c = export_correction(Source::Model(&m), &opts(json!({"kind": "trig"}))).unwrap();
        assert_eq!(c.kind, "trig");
        assert!(c.domain[0].periodic && c.domain[0].hi == TAU);
        // beyond the domain too: the polynomial is the mean everywhere
        let q = random_points(500, 1, 5, -TAU, 2.0 * TAU);
        let rel = worst_relative(&c, &q, &m.predict_mean(&q).unwrap());
        println!(
            "1-D {}: {} terms, relative error {rel:.2e} (check grid {:.2e}, tolerance {:?})",
            engine.name(),
            c.size(),
            c.max_deviation.relative,
            c.source.tolerance
        );
        assert!(rel <= 1e-12, "{}: {rel:e}", engine.name());
        assert!(c.max_deviation.relative <= 1e-12);
        let back =
            Correction::from_json(&serde_json::from_str(&to_json(&c).unwrap()).unwrap()).unwrap();
        assert_eq!(back, c, "the JSON round-trips");
    }
}

#[test]
fn trig_reproduces_the_mean_of_both_engines_2d_cpa_product() {
    for engine in [Engine::Dense, Engine::Fourier] {
        let m = cpa_2d(engine, 14);
        let c = export_correction(Source::Model(&m), &ExportOptions::default()).unwrap();
        assert_eq!(c.kind, "trig", "auto picks trig for a periodic product");
        assert_eq!(c.terms.as_ref().unwrap().frequencies[0].len(), 2);
        let q = random_points(400, 2, 9, -1.0, TAU + 1.0);
        let rel = worst_relative(&c, &q, &m.predict_mean(&q).unwrap());
        println!("2-D CPA {}: {} terms, relative error {rel:.2e}", engine.name(), c.size());
        assert!(rel <= 1e-12, "{}: {rel:e}", engine.name());
    }
}

fn cascade(prop: &str, engine: &str) -> Cascade {
    let periodic = json!({"type": "periodic", "period": TAU, "lengthscale": 1.2, "variance": 1e-6, "fixed": ["period"], "bounds": {"lengthscale": [0.8, 10.0], "variance": [1e-12, 1e-2]}});
    let n0 = 40;
    let t0: Vec<f64> = (0..n0).map(|i| TAU * (i as f64 + 0.5) / n0 as f64).collect();
    let r0: Vec<f64> = t0.iter().map(|t| t + 1e-3 * (2.0 * t).sin()).collect();
    let n1 = 200;
    let t1: Vec<f64> = (0..n1).map(|i| TAU * i as f64 / n1 as f64).collect();
    let ref1: Vec<f64> = t1.iter().map(|t| t + 1e-3 * (2.0 * t).sin()).collect();
    let in1: Vec<f64> = t1.iter().map(|t| t + 2e-3 * (3.0 * t).cos()).collect();
    let gauss = json!({"type": "gaussian", "variance": 1e-9, "fixed": true});
    let req = json!({"propagation": prop, "optimize": false, "stages": [
        {"input": r0, "target": t0, "kernel": periodic, "mean": {"type": "input", "dim": 0}, "noise": gauss},
        {"input": in1, "reference": ref1, "kernel": periodic, "mean": {"type": "input", "dim": 0}, "noise": gauss, "engine": engine},
    ]});
    CascadeRequest::from_json(&req).unwrap().fit().unwrap()
}

#[test]
fn a_cascade_exports_its_final_stage_mean_and_its_honest_band() {
    for (prop, engine) in [("none", "dense"), ("full", "dense"), ("full", "fourier")] {
        let c = cascade(prop, engine);
        let q = random_points(300, 1, 21, 0.0, TAU);
        let want = c.predict_mean(&q).unwrap();
        let trig = export_correction(Source::Cascade(&c), &opts(json!({"kind": "trig"}))).unwrap();
        let rel = worst_relative(&trig, &q, &want);
        println!("cascade {prop}/{engine}: trig relative error {rel:.2e}");
        assert!(rel <= 1e-12, "{prop}/{engine}: {rel:e}");
        assert_eq!(trig.source.format, "cascal.cascade");
        assert_eq!(trig.source.stages, 2);
        // the band is the cascade's honest band at the reported point
        let at = Points::from_column(trig.band99_at.clone(), "at").unwrap();
        let v = c.predict(&at, false).unwrap().variance[0];
        assert!((trig.band99_max - 2.576 * v.sqrt()).abs() <= 1e-12 * trig.band99_max);
        let table = export_correction(Source::Cascade(&c), &opts(json!({"points": 64}))).unwrap();
        assert_eq!((table.kind.as_str(), table.interpolation.as_str()), ("table", "cubic"));
        assert_eq!(table.band99_max, trig.band99_max);
    }
}

/// Largest |evaluate − mean| on a grid 10× denser than the check grid in every dimension,
/// offset so that it shares no point with it but the domain's ends. In 2-D it covers four
/// table cells (the one holding the check grid's worst point, a corner cell, an inner one and
/// the last), at 100 × 100 points per cell.
fn dense_deviation(m: &GpModel, c: &Correction) -> f64 {
    let dims = c.input_dims;
    let table = c.table.as_ref().unwrap();
    let q = if dims == 1 {
        let check =
            if table.periodic[0] { table.nodes[0] * 10 } else { (table.nodes[0] - 1) * 10 + 1 };
        let dom = c.domain[0];
        let k = check * 10 + 3;
        let data = (0..k).map(|i| dom.lo + (dom.hi - dom.lo) * i as f64 / (k - 1) as f64).collect();
        Points::from_column(data, "q").unwrap()
    } else {
        let cell_of =
            |d: usize, x: f64| ((x - table.start[d]) / table.step[d]).floor().max(0.0) as usize;
        let at = &c.max_deviation.at;
        let (n0, n1) = (table.nodes[0], table.nodes[1]);
        let cells =
            [(cell_of(0, at[0]), cell_of(1, at[1])), (0, 0), (n0 / 2, n1 / 3), (n0 - 2, n1 - 2)];
        let mut data = Vec::new();
        for (i, j) in cells {
            for a in 0..=100 {
                for b in 0..=100 {
                    let u = (a as f64 + 0.37) / 101.0;
                    let v = (b as f64 + 0.61) / 101.0;
                    data.push(table.start[0] + (i as f64 + u) * table.step[0]);
                    data.push(table.start[1] + (j as f64 + v) * table.step[1]);
                }
            }
        }
        Points::new(data, 2, "q").unwrap()
    };
    let want = m.predict_mean(&q).unwrap();
    (0..q.len()).map(|i| (c.evaluate(q.row(i)) - want[i]).abs()).fold(0.0, f64::max)
}

#[test]
fn table_worst_case_bounds_a_ten_times_denser_grid_and_requests_are_met() {
    let se = se_1d();
    let p1 = common::periodic_model_1d(Engine::Fourier);
    let p2 = cpa_2d(Engine::Fourier, 14);
    let cases: Vec<(&str, &GpModel, Value)> = vec![
        ("se linear 33", &se, json!({"kind": "table", "interpolation": "linear", "points": 33})),
        ("se cubic 20", &se, json!({"kind": "table", "interpolation": "cubic", "points": 20})),
        ("se linear ≤ 1e-5", &se, json!({"interpolation": "linear", "maxDeviation": 1e-5})),
        ("se cubic ≤ 1e-8", &se, json!({"interpolation": "cubic", "maxDeviation": 1e-8})),
        (
            "periodic linear 50",
            &p1,
            json!({"kind": "table", "interpolation": "linear", "points": 50}),
        ),
        ("periodic cubic ≤ 1e-9", &p1, json!({"kind": "table", "maxDeviation": 1e-9})),
        ("cpa bilinear 12", &p2, json!({"kind": "table", "points": [12, 10]})),
        ("cpa bilinear ≤ 2e-4", &p2, json!({"kind": "table", "maxDeviation": 2e-4})),
    ];
    for (name, m, o) in cases {
        let c = export_correction(Source::Model(m), &opts(o.clone())).unwrap();
        let dense = dense_deviation(m, &c);
        let dev = &c.max_deviation;
        println!(
            "{name}: nodes {:?}, measured {:.3e}, bound {:.3e}, 10×-denser grid {dense:.3e}",
            c.table.as_ref().unwrap().nodes,
            dev.measured,
            dev.bound
        );
        assert!(dense <= dev.bound, "{name}: {dense:e} > bound {:e}", dev.bound);
        assert!(dev.measured <= dev.bound);
        if let Some(target) = o.get("maxDeviation").and_then(Value::as_f64) {
            assert_eq!(dev.stated, Some(target));
            assert!(dev.bound <= target, "{name}: {:e} > {target:e}", dev.bound);
        }
        // periodic tables wrap
        if c.domain[0].periodic {
            let x: Vec<f64> = (0..c.input_dims).map(|d| 0.37 + d as f64).collect();
            let mut y = x.clone();
            y[0] += TAU;
            let shift = c.evaluate(&y) - c.evaluate(&x);
            assert!((shift - TAU).abs() < 1e-12, "{name}: m(x) = x plus a periodic table");
        }
    }
}

#[test]
fn writers_describe_the_same_function() {
    let m = common::periodic_model_1d(Engine::Fourier);
    let c = export_correction(Source::Model(&m), &opts(json!({"kind": "trig"}))).unwrap();
    let csv = to_csv(&c).unwrap();
    let rows: Vec<&str> = csv.lines().filter(|l| !l.starts_with('#')).collect();
    assert_eq!(rows[0], "f_0,a,b");
    assert_eq!(rows.len() - 1, c.size());
    // evaluate from the CSV rows alone
    let x = 1.234;
    let s: f64 = rows[1..]
        .iter()
        .map(|r| {
            let v: Vec<f64> = r.split(',').map(|t| t.parse().unwrap()).collect();
            let p = v[0] * x;
            let a = TAU * (p - p.floor());
            v[1] * a.cos() + v[2] * a.sin()
        })
        .sum();
    assert!((x + s - c.evaluate(&[x])).abs() < 1e-15);
    let t = export_correction(
        Source::Model(&m),
        &opts(json!({"points": 16, "interpolation": "cubic"})),
    )
    .unwrap();
    let csv = to_csv(&t).unwrap();
    let rows: Vec<&str> = csv.lines().filter(|l| !l.starts_with('#')).collect();
    assert_eq!(rows[0], "x_0,value,b,c,d");
    assert_eq!(rows.len(), 17);
    let json: Value = serde_json::from_str(&to_json(&t).unwrap()).unwrap();
    assert_eq!(json["format"], "cascal.correction");
    assert_eq!(json["version"], 1);
    assert_eq!(json["kind"], "table");
    assert_eq!(json["mean"], json!({"type": "input", "dim": 0}));
    assert!(json["maxDeviation"]["measured"].is_number() && json["band99Max"].is_number());
    assert_eq!(Correction::from_json(&json).unwrap(), t, "a table round-trips");
    let mut bad = json.clone();
    bad["table"]["cubic"]["b"] = json!([1.0]);
    assert_eq!(Correction::from_json(&bad).unwrap_err().field_path(), "table.cubic");
    bad["table"]["values"] = json!([1.0, 2.0]);
    assert_eq!(Correction::from_json(&bad).unwrap_err().field_path(), "table");
}

fn err(m: &GpModel, o: Value) -> cascal::Error {
    match ExportOptions::from_json(&o) {
        Err(e) => e,
        Ok(o) => export_correction(Source::Model(m), &o).unwrap_err(),
    }
}

#[test]
fn bad_input_is_a_typed_error_naming_the_field() {
    let se = se_1d();
    let p = common::periodic_model_1d(Engine::Dense);
    let e = err(&se, json!({"kind": "trig"}));
    assert_eq!(e.field_path(), "kind");
    assert!(e.to_string().contains("Fourier basis") && e.to_string().contains("\"se\""), "{e}");
    for bad in [json!(0.0), json!(-1e-3), json!("small"), json!(null)] {
        if bad.is_null() {
            continue;
        }
        let e = err(&p, json!({"maxDeviation": bad}));
        assert_eq!(e.field_path(), "maxDeviation", "{e}");
    }
    assert_eq!(err(&p, json!({"points": 10, "maxDeviation": 1e-3})).field_path(), "maxDeviation");
    assert_eq!(err(&p, json!({"kind": "trig", "points": 10})).field_path(), "points");
    assert_eq!(
        err(&p, json!({"kind": "table", "interpolation": "bilinear"})).field_path(),
        "interpolation"
    );
    assert_eq!(err(&p, json!({"interpolation": "quintic"})).field_path(), "interpolation");
    assert_eq!(err(&p, json!({"points": 1})).field_path(), "points");
    assert_eq!(err(&p, json!({"points": [10, 10]})).field_path(), "points");
    assert_eq!(err(&p, json!({"domain": [[0.0, 1.0], [0.0, 1.0]]})).field_path(), "domain");
    assert_eq!(err(&p, json!({"domain": [[1.0, 0.0]]})).field_path(), "domain[0]");
    assert_eq!(err(&p, json!({"kind": "cubic"})).field_path(), "kind");
    assert_eq!(err(&p, json!({"colour": 1})).field_path(), "colour");
    assert_eq!(err(&p, json!({"inputNames": ["a", "b"]})).field_path(), "inputNames");
    // a deviation below what the largest table can reach
    let e = err(&p, json!({"interpolation": "linear", "maxDeviation": 1e-300}));
    assert_eq!(e.field_path(), "maxDeviation");
    assert!(e.to_string().contains("65536"), "{e}");
    let c = export_correction(Source::Model(&p), &ExportOptions::default()).unwrap();
    assert_eq!(to_c_header(&c, Some("9lives")).unwrap_err().field_path(), "prefix");
    assert_eq!(to_c_header(&c, Some("a-b")).unwrap_err().field_path(), "prefix");
    assert!(c.evaluate(&[]).is_nan() && c.evaluate(&[f64::NAN]).is_nan());
    assert_eq!(
        Correction::from_json(&json!({"format": "cascal.gp"})).unwrap_err().field_path(),
        "format"
    );
}

#[cfg(not(target_arch = "wasm32"))]
mod native {
    use super::*;
    use std::path::{Path, PathBuf};
    use std::process::Command;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("cascal-export-{}-{name}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn compiler() -> Option<String> {
        for cc in ["cc", "gcc", "clang"] {
            if Command::new(cc).arg("--version").output().is_ok_and(|o| o.status.success()) {
                return Some(cc.into());
            }
        }
        None
    }

    fn compile(cc: &str, dir: &Path, src: &str, name: &str) -> PathBuf {
        let c = dir.join(format!("{name}.c"));
        std::fs::write(&c, src).unwrap();
        let exe = dir.join(name);
        let out = Command::new(cc)
            .args(["-Wall", "-Wextra", "-Werror", "-std=c99", "-pedantic", "-O2", "-o"])
            .arg(&exe)
            .arg(&c)
            .arg("-lm")
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{name}: {}\n{}",
            String::from_utf8_lossy(&out.stderr),
            src.lines().take(5).collect::<Vec<_>>().join("\n")
        );
        exe
    }

    /// Compile `c`'s header into a program printing both functions at `q`; compare with
    /// `Correction::evaluate` and the engine's mean.
    fn check_header(cc: &str, name: &str, m: &GpModel, c: &Correction, q: &Points) {
        let dir = scratch(name);
        std::fs::write(dir.join("corr.h"), to_c_header(c, Some("fw")).unwrap()).unwrap();
        std::fs::write(dir.join("plain.h"), to_c_header(c, None).unwrap()).unwrap();
        let dims = q.dims();
        let pts: Vec<String> = q.data().iter().map(|v| format!("{v:.17e}")).collect();
        let src = format!(
            "#include <stdio.h>\n#include \"corr.h\"\n#include \"plain.h\"\nstatic const double q[] = {{{}}};\nint main(void)\n{{\n    int i, d;\n    for (i = 0; i < {}; ++i) {{\n        float qf[{dims}];\n        for (d = 0; d < {dims}; ++d) qf[d] = (float)q[i * {dims} + d];\n        printf(\"%.17g %.9g %.17g\\n\", fw_correction(&q[i * {dims}]), (double)fw_correction_f(qf), cascal_correction(&q[i * {dims}]));\n    }}\n    return FW_INPUT_DIMS == {dims} ? 0 : 1;\n}}\n",
            pts.join(", "),
            q.len()
        );
        let exe = compile(cc, &dir, &src, "main");
        // a unit that uses only one of the functions compiles without warnings too
        compile(cc, &dir, "#include \"corr.h\"\nint main(void)\n{\n    double x[8] = {0};\n    return fw_correction(x) > 1e300;\n}\n", "one");
        let out = Command::new(&exe).output().unwrap();
        assert!(out.status.success());
        let text = String::from_utf8(out.stdout).unwrap();
        let engine = m.predict_mean(q).unwrap();
        let scale = engine.iter().fold(0.0, |a: f64, b| a.max(b.abs()));
        let (mut worst_d, mut worst_f, mut worst_e) = (0.0f64, 0.0f64, 0.0f64);
        for (i, line) in text.lines().enumerate() {
            let v: Vec<f64> = line.split(' ').map(|t| t.parse().unwrap()).collect();
            let reference = c.evaluate(q.row(i));
            assert_eq!(v[0], v[2], "the prefix changes names only");
            worst_d = worst_d.max((v[0] - reference).abs() / scale);
            worst_e = worst_e.max((v[0] - engine[i]).abs() / scale);
            worst_f = worst_f.max((v[1] - reference).abs() / scale);
        }
        println!(
            "{name}: C double vs evaluate {worst_d:.2e}, vs engine {worst_e:.2e}, float {worst_f:.2e} (relative to {scale:.3})"
        );
        assert_eq!(text.lines().count(), q.len());
        assert!(worst_d <= 1e-12 && worst_f <= 1e-5, "{name}");
        if c.kind == "trig" {
            assert!(worst_e <= 1e-12, "{name}");
        } else {
            assert!(worst_e * scale <= c.max_deviation.bound * (1.0 + 1e-9) + 1e-15, "{name}");
        }
    }

    #[test]
    fn the_c_header_compiles_and_reproduces_the_correction() {
        let Some(cc) = compiler() else {
            println!("no C compiler (cc, gcc, clang) found: the C header test is skipped");
            return;
        };
        let p1 = common::periodic_model_1d(Engine::Dense);
        let p2 = cpa_2d(Engine::Fourier, 14);
        let se = se_1d();
        let q1 = random_points(200, 1, 31, -1.0, TAU + 1.0);
        let q2 = random_points(200, 2, 32, -1.0, TAU + 1.0);
        let qs = random_points(200, 1, 33, -1.0, 2.0);
        let cases: Vec<(&str, &GpModel, Value, &Points)> = vec![
            ("trig-1d", &p1, json!({"kind": "trig"}), &q1),
            ("trig-2d", &p2, json!({"kind": "trig"}), &q2),
            ("cubic-periodic", &p1, json!({"points": 40}), &q1),
            ("linear-periodic", &p1, json!({"points": 40, "interpolation": "linear"}), &q1),
            ("cubic-se", &se, json!({"points": 30}), &qs),
            ("linear-se", &se, json!({"points": 30, "interpolation": "linear"}), &qs),
            ("bilinear", &p2, json!({"points": 24, "kind": "table"}), &q2),
        ];
        for (name, m, o, q) in cases {
            let c = export_correction(Source::Model(m), &opts(o)).unwrap();
            check_header(&cc, name, m, &c, q);
        }
    }
}
