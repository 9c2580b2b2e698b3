//! Lookup tables (Alternative 2): not-a-knot cubic splines and linear interpolation against
//! scipy (fixtures by tests/fixtures/make_spline_fixtures.py; versions inside the JSON), and
//! the lookup cascade.

#[cfg(target_arch = "wasm32")]
use wasm_bindgen_test::wasm_bindgen_test as test;

mod common;
use cascal::lookup::{Interpolation, LookupCascade, LookupStage, Table};
use common::*;
use serde_json::{json, Value};

const FIXTURES: &str = include_str!("fixtures/scipy_spline.json");

fn list(v: &Value) -> Vec<f64> {
    v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
}

#[test]
fn matches_scipy_cubic_spline_and_linear_interpolation() {
    let f: Value = serde_json::from_str(FIXTURES).unwrap();
    let cases = f["cases"].as_array().unwrap();
    assert!(cases.len() >= 7);
    for (c, case) in cases.iter().enumerate() {
        let (x, y, q) = (list(&case["x"]), list(&case["y"]), list(&case["q"]));
        for (kind, key) in [(Interpolation::Cubic, "cubic"), (Interpolation::Linear, "linear")] {
            let t = Table::new(&x, &y, kind, "t").unwrap();
            for (i, (qi, want)) in q.iter().zip(list(&case[key])).enumerate() {
                assert_close(t.eval(*qi), want, 1e-10, 1e-14, &format!("case {c} ({} entries) {key} at q[{i}] = {qi}", x.len()));
            }
        }
    }
}

#[test]
fn cubic_spline_reproduces_cubics_and_knots() {
    // not-a-knot reproduces any cubic exactly, including outside the table.
    let x = [0.0, 0.3, 0.35, 0.9, 1.4, 2.0];
    let p = |t: f64| 0.5 - t + 0.25 * t * t - 0.7 * t * t * t;
    let y: Vec<f64> = x.iter().map(|&t| p(t)).collect();
    let t = Table::new(&x, &y, Interpolation::Cubic, "t").unwrap();
    for q in [-0.5, 0.1, 0.33, 1.0, 1.9, 2.6] {
        assert_close(t.eval(q), p(q), 1e-12, 1e-12, &format!("cubic at {q}"));
    }
    let l = Table::new(&x, &y, Interpolation::Linear, "t").unwrap();
    for (xi, yi) in x.iter().zip(&y) {
        assert_eq!(l.eval(*xi), *yi);
    }
}

#[test]
fn lookup_cascade_composes_tables() {
    let x2: Vec<f64> = (0..10).map(|i| i as f64 / 9.0).collect();
    let y3: Vec<f64> = x2.iter().map(|v| v * v).collect();
    let x1 = vec![0.0, 0.2, 0.5, 0.7, 1.0];
    let r1 = vec![0.1, 0.3, 0.45, 0.8, 0.95];
    let stages = [LookupStage { input: x2.clone(), target_or_reference: y3.clone() }, LookupStage { input: x1.clone(), target_or_reference: r1.clone() }];
    let lc = LookupCascade::fit(&stages, Interpolation::Linear).unwrap();
    let t0 = Table::new(&x2, &y3, Interpolation::Linear, "t").unwrap();
    for (xi, ri) in x1.iter().zip(&r1) {
        assert_eq!(lc.predict(&[*xi])[0], t0.eval(*ri), "virtual target at a stage-1 entry");
    }
    // The JSON request gives the same.
    let req = json!({"interpolation": "linear", "stages": [{"input": x2, "target": y3}, {"input": x1, "reference": r1}]});
    assert_eq!(LookupCascade::from_request(&req).unwrap(), lc);
}

#[test]
fn bad_tables_name_the_entry() {
    let e = Table::new(&[0.0, 0.5, 0.5, 1.0], &[0.0, 1.0, 2.0, 3.0], Interpolation::Cubic, "stages[0]").unwrap_err().to_string();
    assert!(e.starts_with("stages[0].input[2]") && e.contains("strictly increasing"), "{e}");
    let e = Table::new(&[0.0, 0.6, 0.5, 1.0], &[0.0, 1.0, 2.0, 3.0], Interpolation::Linear, "stages[0]").unwrap_err().to_string();
    assert!(e.starts_with("stages[0].input[2]"), "{e}");
    let e = Table::new(&[0.0, 1.0], &[0.0, 1.0], Interpolation::Linear, "stages[0]").unwrap_err().to_string();
    assert!(e.starts_with("stages[0].input") && e.contains("at least 3"), "{e}");
    let e = Table::new(&[0.0, 0.5, 1.0], &[0.0, 1.0], Interpolation::Linear, "stages[0]").unwrap_err().to_string();
    assert!(e.starts_with("stages[0].target"), "{e}");
    let e = Table::new(&[0.0, 0.5, 1.0], &[0.0, f64::NAN, 1.0], Interpolation::Linear, "stages[0]").unwrap_err().to_string();
    assert!(e.starts_with("stages[0].target[1]"), "{e}");
    let e = LookupCascade::from_request(&json!({"stages": [{"input": [0, 1, 2], "target": [0, 1, 2]}, {"input": [0, 1, 2], "reference": [0, 1]}]})).unwrap_err().to_string();
    assert!(e.starts_with("stages[1].reference"), "{e}");
    let e = LookupCascade::from_request(&json!({"stages": [{"input": [[0, 1], [1, 2], [2, 3]], "target": [0, 1, 2]}]})).unwrap_err().to_string();
    assert!(e.starts_with("stages[0].input") && e.contains("1-D"), "{e}");
    let e = LookupCascade::from_request(&json!({"interpolation": "spline", "stages": []})).unwrap_err().to_string();
    assert!(e.starts_with("interpolation"), "{e}");
    // An empty key shows as "" in the path (it would otherwise vanish).
    let e = LookupCascade::from_request(&json!({"stages": [{"input": [0, 1, 2], "target": [0, 1, 2]}], "": 1})).unwrap_err().to_string();
    assert_eq!(e, "\"\": expected no such field; fitLookupCascade takes stages, interpolation");
    let e = LookupCascade::from_request(&json!({"stages": [{"input": [0, 1, 2], "target": [0, 1, 2]}, {"input": [0, 1, 2], "reference": [0, 1, 2], "": 1}]})).unwrap_err().to_string();
    assert_eq!(e, "stages[1].\"\": expected no such field; a lookup stage takes input, reference");
}
