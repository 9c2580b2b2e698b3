//! Lookup tables (Alternative 2): not-a-knot cubic splines and linear interpolation against
//! scipy (fixtures by tests/fixtures/make_spline_fixtures.py; versions inside the JSON), the
//! lookup cascade, and the model files of the 1-D cascade and of the 2-D CPA tables.

#[cfg(target_arch = "wasm32")]
use wasm_bindgen_test::wasm_bindgen_test as test;

use crate::common;
use cascal::cpa::{simulate_cpa, CpaOptions};
use cascal::lookup::{CpaLookup, Interpolation, LookupCascade, LookupStage, Table};
use cascal::Points;
use common::*;
use serde_json::{json, Value};

const FIXTURES: &str = include_str!("../fixtures/scipy_spline.json");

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
                assert_close(
                    t.eval(*qi),
                    want,
                    1e-10,
                    1e-14,
                    &format!("case {c} ({} entries) {key} at q[{i}] = {qi}", x.len()),
                );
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
    let stages = [
        LookupStage { input: x2.clone(), target_or_reference: y3.clone() },
        LookupStage { input: x1.clone(), target_or_reference: r1.clone() },
    ];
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
    let e =
        Table::new(&[0.0, 0.5, 0.5, 1.0], &[0.0, 1.0, 2.0, 3.0], Interpolation::Cubic, "stages[0]")
            .unwrap_err()
            .to_string();
    assert!(e.starts_with("stages[0].input[2]") && e.contains("strictly increasing"), "{e}");
    let e = Table::new(
        &[0.0, 0.6, 0.5, 1.0],
        &[0.0, 1.0, 2.0, 3.0],
        Interpolation::Linear,
        "stages[0]",
    )
    .unwrap_err()
    .to_string();
    assert!(e.starts_with("stages[0].input[2]"), "{e}");
    let e = Table::new(&[0.0, 1.0], &[0.0, 1.0], Interpolation::Linear, "stages[0]")
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("stages[0].input") && e.contains("at least 3"), "{e}");
    let e = Table::new(&[0.0, 0.5, 1.0], &[0.0, 1.0], Interpolation::Linear, "stages[0]")
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("stages[0].target"), "{e}");
    let e = Table::new(&[0.0, 0.5, 1.0], &[0.0, f64::NAN, 1.0], Interpolation::Linear, "stages[0]")
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("stages[0].target[1]"), "{e}");
    let e = LookupCascade::from_request(&json!({"stages": [{"input": [0, 1, 2], "target": [0, 1, 2]}, {"input": [0, 1, 2], "reference": [0, 1]}]})).unwrap_err().to_string();
    assert!(e.starts_with("stages[1].reference"), "{e}");
    let e = LookupCascade::from_request(
        &json!({"stages": [{"input": [[0, 1], [1, 2], [2, 3]], "target": [0, 1, 2]}]}),
    )
    .unwrap_err()
    .to_string();
    assert!(e.starts_with("stages[0].input") && e.contains("1-D"), "{e}");
    let e = LookupCascade::from_request(&json!({"interpolation": "spline", "stages": []}))
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("interpolation"), "{e}");
    // An empty key shows as "" in the path (it would otherwise vanish).
    let e = LookupCascade::from_request(
        &json!({"stages": [{"input": [0, 1, 2], "target": [0, 1, 2]}], "": 1}),
    )
    .unwrap_err()
    .to_string();
    assert_eq!(e, "\"\": expected no such field; fitLookupCascade takes stages, interpolation");
    let e = LookupCascade::from_request(&json!({"stages": [{"input": [0, 1, 2], "target": [0, 1, 2]}, {"input": [0, 1, 2], "reference": [0, 1, 2], "": 1}]})).unwrap_err().to_string();
    assert_eq!(e, "stages[1].\"\": expected no such field; a lookup stage takes input, reference");
}

// ---- model files ---------------------------------------------------------------------------

/// What a user does with a model file: serialise to text, parse it back.
fn through_text(v: &Value) -> Value {
    serde_json::from_str(&serde_json::to_string(v).unwrap()).unwrap()
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// A three-stage cascade on irregular, strictly increasing inputs with rough values.
fn three_stage(interpolation: Interpolation) -> LookupCascade {
    let sorted = |seed: u64, n: usize| -> Vec<f64> {
        let mut acc = 0.0;
        lcg(seed, n)
            .into_iter()
            .map(|u| {
                acc += 0.05 + u;
                acc / n as f64
            })
            .collect()
    };
    let (x3, x2, x1) = (sorted(1, 17), sorted(2, 12), sorted(3, 9));
    let y: Vec<f64> = x3.iter().zip(lcg(4, 17)).map(|(x, u)| (7.0 * x).sin() + 0.1 * u).collect();
    let r2: Vec<f64> = x2.iter().zip(lcg(5, 12)).map(|(x, u)| x + 0.01 * (u - 0.5)).collect();
    let r1: Vec<f64> = x1.iter().zip(lcg(6, 9)).map(|(x, u)| x - 0.02 * u).collect();
    let stages = [
        LookupStage { input: x3, target_or_reference: y },
        LookupStage { input: x2, target_or_reference: r2 },
        LookupStage { input: x1, target_or_reference: r1 },
    ];
    LookupCascade::fit(&stages, interpolation).unwrap()
}

#[test]
fn lookup_cascade_file_reloads_to_bit_identical_predictions() {
    // queries inside the tables, beyond both ends, and at the nodes themselves
    let mut q: Vec<f64> = lcg(7, 200).into_iter().map(|u| 1.6 * u - 0.3).collect();
    for interpolation in [Interpolation::Cubic, Interpolation::Linear] {
        let lc = three_stage(interpolation);
        q.extend_from_slice(lc.tables[2].x());
        let file = lc.to_json();
        assert_eq!(file["format"], "cascal.lookup-cascade");
        assert_eq!(file["version"], 1);
        assert_eq!(file["interpolation"], interpolation.name());
        assert_eq!(file["stages"].as_array().unwrap().len(), 3);
        let back = LookupCascade::from_json(&through_text(&file)).unwrap();
        assert_eq!(
            bits(&back.predict(&q)),
            bits(&lc.predict(&q)),
            "{} predictions",
            interpolation.name()
        );
        // every table, spline coefficients included, is rebuilt exactly
        assert_eq!(back, lc);
        // and written again, the file is the same text
        assert_eq!(
            serde_json::to_string(&back.to_json()).unwrap(),
            serde_json::to_string(&file).unwrap()
        );
        // the predictions do come from the file: one value changed, one prediction moves
        let mut edited = through_text(&file);
        let v = edited["stages"][2]["values"][4].as_f64().unwrap();
        edited["stages"][2]["values"][4] = json!(v + 1e-3);
        let moved = LookupCascade::from_json(&edited).unwrap();
        let x4 = lc.tables[2].x()[4];
        assert_ne!(moved.predict(&[x4]), lc.predict(&[x4]));
    }
}

#[test]
fn malformed_lookup_cascade_files_name_the_field() {
    let good = three_stage(Interpolation::Cubic).to_json();
    let err = |edit: &dyn Fn(&mut Value)| {
        let mut v = good.clone();
        edit(&mut v);
        LookupCascade::from_json(&through_text(&v)).unwrap_err().to_string()
    };
    assert_eq!(
        LookupCascade::from_json(&json!([1, 2])).unwrap_err().to_string(),
        "lookup: expected a cascal.lookup-cascade model file (an object, got [1,2])"
    );
    assert_eq!(
        err(&|v| v["format"] = json!("cascal.cascade")),
        "format: expected \"cascal.lookup-cascade\" (got \"cascal.cascade\")"
    );
    assert_eq!(
        err(&|v| {
            v.as_object_mut().unwrap().remove("format");
        }),
        "format: expected \"cascal.lookup-cascade\" (got nothing)"
    );
    assert_eq!(
        err(&|v| v["version"] = json!(2)),
        "version: expected 1, the cascal.lookup-cascade version this build reads (got 2)"
    );
    assert_eq!(
        err(&|v| v["version"] = json!("1")),
        "version: expected 1, the cascal.lookup-cascade version this build reads (got \"1\")"
    );
    // format and version are checked before anything else
    assert!(err(&|v| {
        v["format"] = json!("x");
        v["stages"] = json!(null);
    })
    .starts_with("format: "));
    assert!(err(&|v| {
        v["version"] = json!(0);
        v["stages"] = json!(null);
    })
    .starts_with("version: "));
    assert_eq!(
        err(&|v| {
            v.as_object_mut().unwrap().remove("interpolation");
        }),
        "interpolation: expected \"cubic\" or \"linear\" (missing)"
    );
    assert_eq!(
        err(&|v| v["interpolation"] = json!("spline")),
        "interpolation: expected \"cubic\" or \"linear\" (got \"spline\")"
    );
    assert_eq!(
        err(&|v| v["interpolation"] = json!(3)),
        "interpolation: expected \"cubic\" or \"linear\" (got 3)"
    );
    assert_eq!(
        err(&|v| {
            v.as_object_mut().unwrap().remove("stages");
        }),
        "stages: expected a non-empty list of stages {nodes, values} (missing)"
    );
    assert_eq!(
        err(&|v| v["stages"] = json!([])),
        "stages: expected a non-empty list of stages {nodes, values} (got [])"
    );
    assert_eq!(
        err(&|v| v["stages"][1] = json!(5)),
        "stages[1]: expected a stage {nodes, values} (got 5)"
    );
    assert_eq!(
        err(&|v| {
            v["stages"][1].as_object_mut().unwrap().remove("values");
        }),
        "stages[1].values: expected a list of table values (missing)"
    );
    assert_eq!(
        err(&|v| {
            v["stages"][0].as_object_mut().unwrap().remove("nodes");
        }),
        "stages[0].nodes: expected a list of table inputs (missing)"
    );
    // NaN has no JSON spelling: serde_json and JSON.stringify both write null
    assert_eq!(
        err(&|v| v["stages"][1]["values"][3] = json!(f64::NAN)),
        "stages[1].values[3]: expected a finite number (got null)"
    );
    assert_eq!(
        err(&|v| v["stages"][2]["nodes"][0] = json!("0.1")),
        "stages[2].nodes[0]: expected a finite number (got \"0.1\")"
    );
    assert_eq!(
        err(&|v| v["stages"][1]["values"] = json!({"a": 1})),
        "stages[1].values: expected a list of numbers"
    );
    assert_eq!(
        err(&|v| {
            v["stages"][2]["values"].as_array_mut().unwrap().pop();
        }),
        "stages[2].values: expected 9 values, one per input, found 8"
    );
    assert_eq!(
        err(&|v| {
            v["stages"][0]["nodes"] = json!([0, 1]);
            v["stages"][0]["values"] = json!([0, 1]);
        }),
        "stages[0].nodes: expected at least 3 table entries, found 2"
    );
    let e = err(&|v| v["stages"][1]["nodes"][5] = v["stages"][1]["nodes"][4].clone());
    assert!(
        e.starts_with("stages[1].nodes[5]: expected strictly increasing lookup-table inputs"),
        "{e}"
    );
    // a number JSON can spell but f64 cannot hold is a parse error, before from_json
    assert!(serde_json::from_str::<Value>(r#"{"values": [1e999]}"#).is_err());
}

fn cpa_lookups() -> (Vec<CpaLookup>, Points) {
    let s = simulate_cpa(CpaOptions { seed: 5, teeth: 4, n2: 25, n1: 400 }).unwrap();
    let fits = (0..2)
        .map(|axis| {
            CpaLookup::fit(
                &s.stage0.ptb,
                &s.stage0.theodolite[axis],
                &s.stage1.cpa,
                &s.stage1.ptb,
                axis,
            )
            .unwrap()
        })
        .collect();
    // random readings over two periods either way (the tables wrap), then the held-out cell
    // centres and the training nodes
    let mut q: Vec<f64> =
        lcg(11, 600).into_iter().map(|u| (8.0 * u - 4.0) * std::f64::consts::PI).collect();
    q.extend_from_slice(s.held_out.cpa.data());
    q.extend_from_slice(s.stage1.cpa.data());
    (fits, Points::new(q, 2, "q").unwrap())
}

#[test]
fn cpa_lookup_file_reloads_to_bit_identical_predictions() {
    let (fits, q) = cpa_lookups();
    for l in &fits {
        let file = l.to_json();
        assert_eq!(file["format"], "cascal.cpa-lookup");
        assert_eq!(file["version"], 1);
        assert_eq!(file["axis"], l.axis);
        assert_eq!(file["stages"][1]["nodes"], json!([20, 20]));
        assert_eq!(file["stages"][1]["values"].as_array().unwrap().len(), 400);
        let back = CpaLookup::from_json(&through_text(&file)).unwrap();
        assert_eq!(bits(&back.predict(&q)), bits(&l.predict(&q)), "axis {}", l.axis);
        assert_eq!(&back, l);
        let mut edited = through_text(&file);
        edited["stages"][1]["values"][21] =
            json!(edited["stages"][1]["values"][21].as_f64().unwrap() + 1e-6);
        let node = l.stage1.node(1, 1);
        assert_ne!(
            CpaLookup::from_json(&edited)
                .unwrap()
                .predict(&Points::new(node.to_vec(), 2, "q").unwrap()),
            l.predict(&Points::new(node.to_vec(), 2, "q").unwrap())
        );
    }
    assert_ne!(
        bits(&fits[0].predict(&q)),
        bits(&fits[1].predict(&q)),
        "the two axes are different models"
    );
}

#[test]
fn malformed_cpa_lookup_files_name_the_field() {
    let (fits, _) = cpa_lookups();
    let good = fits[1].to_json();
    let err = |edit: &dyn Fn(&mut Value)| {
        let mut v = good.clone();
        edit(&mut v);
        CpaLookup::from_json(&through_text(&v)).unwrap_err().to_string()
    };
    assert_eq!(
        CpaLookup::from_json(&json!("x")).unwrap_err().to_string(),
        "cpaLookup: expected a cascal.cpa-lookup model file (an object, got \"x\")"
    );
    assert_eq!(
        err(&|v| v["format"] = json!("cascal.lookup-cascade")),
        "format: expected \"cascal.cpa-lookup\" (got \"cascal.lookup-cascade\")"
    );
    assert_eq!(
        err(&|v| v["version"] = json!(2)),
        "version: expected 1, the cascal.cpa-lookup version this build reads (got 2)"
    );
    assert_eq!(
        err(&|v| {
            v.as_object_mut().unwrap().remove("version");
        }),
        "version: expected 1, the cascal.cpa-lookup version this build reads (got nothing)"
    );
    assert_eq!(err(&|v| v["axis"] = json!(2)), "axis: expected 0 (φ_z) or 1 (φ_x) (got 2)");
    assert_eq!(
        err(&|v| {
            v.as_object_mut().unwrap().remove("axis");
        }),
        "axis: expected 0 (φ_z) or 1 (φ_x) (missing)"
    );
    assert_eq!(
        err(&|v| {
            v["stages"].as_array_mut().unwrap().pop();
        }),
        "stages: expected 2 tables [stage0, stage1], found 1 tables"
    );
    assert_eq!(
        err(&|v| v["stages"] = json!({})),
        "stages: expected the two tables [stage0, stage1] (got {})"
    );
    assert_eq!(
        err(&|v| v["stages"][0] = json!([1])),
        "stages[0]: expected a table {nodes, period, values} (got [1])"
    );
    assert_eq!(
        err(&|v| v["stages"][1]["values"][3] = json!(f64::INFINITY)),
        "stages[1].values[3]: expected a finite number (got null)"
    );
    assert_eq!(
        err(&|v| {
            v["stages"][1]["values"].as_array_mut().unwrap().pop();
        }),
        "stages[1].values: expected 400 values (20 × 20 nodes, row-major), found 399 values"
    );
    assert_eq!(
        err(&|v| v["stages"][0]["nodes"] = json!([5])),
        "stages[0].nodes: expected two node counts [n0, n1] (2 values), found 1 values"
    );
    assert_eq!(
        err(&|v| v["stages"][0]["nodes"][1] = json!(1)),
        "stages[0].nodes[1]: expected a whole number of nodes ≥ 2 (got 1)"
    );
    assert_eq!(
        err(&|v| v["stages"][0]["nodes"][0] = json!(2.5)),
        "stages[0].nodes[0]: expected a whole number of nodes ≥ 2 (got 2.5)"
    );
    // counts whose product overflows 32 bits (a wasm32 usize) are a length error, not a panic
    assert_eq!(err(&|v| v["stages"][0]["nodes"] = json!([4294967295u64, 4294967295u64])), "stages[0].values: expected 18446744065119617025 values (4294967295 × 4294967295 nodes, row-major), found 25 values");
    assert_eq!(
        err(&|v| v["stages"][1]["period"][0] = json!(-1.0)),
        "stages[1].period[0]: expected a positive finite period (got -1.0)"
    );
    assert_eq!(
        err(&|v| {
            v["stages"][1].as_object_mut().unwrap().remove("period");
        }),
        "stages[1].period: expected two periods [p0, p1] (missing)"
    );
}
