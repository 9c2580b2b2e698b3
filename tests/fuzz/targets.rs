//! The bodies of the cargo-fuzz targets (`tests/fuzz/fuzz_targets/*.rs`), shared with the
//! stable replay test `tests/it/fuzz_corpus.rs` (native and wasm32) through `#[path]`: each takes
//! the raw fuzz input, calls the core entry point that the JS binding of the same name calls
//! (`crate::wasm` is only a JSON conversion around these), and panics only on a bug:
//!
//! - an `Ok` result that breaks an invariant (lengths, finite numbers, a model or geometry
//!   file that does not reload to the same predictions / value);
//! - an `Err` whose message does not name where the problem is (empty field path or text).
//!
//! Work is bounded so that a small input cannot ask for unbounded time: optimiser restarts and
//! iterations are clamped (what would otherwise be the caller's choice), the dense-memory
//! budget is lowered to [`FUZZ_DENSE_BUDGET`] so the core's guard (not the fuzzer's RSS limit)
//! is what rejects huge requests, and inputs over [`MAX_INPUT`] bytes are skipped.
#![allow(dead_code)]

use cascal::cascade::{Cascade, CascadeRequest};
use cascal::error::Error;
use cascal::gp::FitRequest;
use cascal::gp::{FitOptions, GpModel};
use cascal::io::{parse_csv, AngleUnit, CsvOptions};
use cascal::kernels::{kernel_matrix, kernel_matrix_symmetric, parse_kernel, KernelExt};
use cascal::ops::{optical_gain, principal_case, trace, GainMethod, OpsGeometry};
use cascal::spectra::{error_budget, kernel_psd, BudgetSpec, KernelPsdOptions};
use cascal::Points;
use serde_json::Value;

/// Inputs longer than this are ignored (the fuzzer runs with `-max_len` below it).
pub const MAX_INPUT: usize = 64 * 1024;
/// Dense-memory budget while fuzzing: 256 MB, far below libFuzzer's 2 GB RSS limit.
pub const FUZZ_DENSE_BUDGET: u64 = 256 << 20;
/// Largest training set that is fitted with hyperparameter optimisation (larger ones are
/// only conditioned: one O(N³) factorisation).
const MAX_OPTIMIZED_POINTS: usize = 200;

/// A fuzz target: its name and the function that runs one input.
pub type Target = (&'static str, fn(&[u8]));

/// Every target by name, for the corpus replay.
pub const TARGETS: &[Target] = &[
    ("csv", csv),
    ("kernel_spec", kernel_spec),
    ("gp_model", gp_model),
    ("cascade", cascade),
    ("budget", budget),
    ("geometry", geometry),
];

fn setup() {
    cascal::linalg::set_dense_budget(FUZZ_DENSE_BUDGET);
}

/// Whether to print every rejection (`CASCAL_FUZZ_PRINT_ERRORS=1`, to read them by eye).
fn print_errors() -> bool {
    static PRINT: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *PRINT.get_or_init(|| std::env::var_os("CASCAL_FUZZ_PRINT_ERRORS").is_some())
}

/// A rejection must be a typed error that says where and what.
#[track_caller]
pub fn check_error(e: &Error) {
    let msg = e.to_string();
    if print_errors() {
        eprintln!("rejected: {msg}");
    }
    assert!(!msg.trim().is_empty(), "empty error message: {e:?}");
    match e {
        Error::InvalidField { field, expected } => {
            assert!(!field.is_empty(), "an InvalidField error without a field path: {msg}");
            assert!(!expected.is_empty(), "an InvalidField error without what was expected: {msg}");
        }
        Error::ShapeMismatch { field, expected, found } => {
            assert!(
                !field.is_empty() && !expected.is_empty() && !found.is_empty(),
                "an incomplete ShapeMismatch error: {msg}"
            );
        }
        Error::Csv { source, line, message, .. } => {
            assert!(!source.is_empty() && !message.is_empty(), "an incomplete CSV error: {msg}");
            assert!(*line >= 1, "a CSV error without a line number: {msg}");
        }
        Error::NotPositiveDefinite { what, .. }
        | Error::TooLarge { what, .. }
        | Error::Numerical { what } => {
            assert!(!what.is_empty(), "an error that does not say what failed: {msg}");
        }
    }
}

fn json(data: &[u8]) -> Option<Value> {
    if data.len() > MAX_INPUT {
        return None;
    }
    serde_json::from_slice(data).ok()
}

#[track_caller]
fn finite(v: &[f64], what: &str) {
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        panic!("{what}[{i}] is {} in an Ok result", v[i]);
    }
}

// ---------------------------------------------------------------------------------------------
// CSV (`parseCsv`): byte 0 picks the delimiter, byte 1 the default unit, byte 2 whether the
// first line of the rest lists per-column units (`name|name|...`, units cycling); the rest is
// the CSV text.

const UNITS: [AngleUnit; 5] =
    [AngleUnit::Rad, AngleUnit::Mrad, AngleUnit::Urad, AngleUnit::Deg, AngleUnit::Arcsec];

pub fn csv(data: &[u8]) {
    if data.len() < 3 || data.len() > MAX_INPUT {
        return;
    }
    let (head, rest) = data.split_at(3);
    let mut o = CsvOptions {
        delimiter: match head[0] % 6 {
            0 | 1 => None,
            2 => Some(b','),
            3 => Some(b';'),
            4 => Some(b'\t'),
            _ => Some(head[0]),
        },
        ..CsvOptions::default()
    };
    if head[1] % 2 == 1 {
        o.default_unit = Some(UNITS[(head[1] as usize / 2) % UNITS.len()]);
    }
    let text = String::from_utf8_lossy(rest);
    let mut text: &str = &text;
    if head[2] % 4 == 1 {
        let (first, body) = text.split_once('\n').unwrap_or((text, ""));
        for (k, name) in first.split('|').enumerate().take(16) {
            // the same parser the binding uses for unit names
            match AngleUnit::parse(name, "options.units") {
                Ok(u) => o.units.push((name.to_string(), u)),
                Err(e) => {
                    check_error(&e);
                    o.units.push((name.to_string(), UNITS[k % UNITS.len()]));
                }
            }
        }
        text = body;
    }
    match parse_csv(text, "fuzz.csv", &o) {
        Ok(t) => {
            assert!(!t.columns.is_empty() && t.rows >= 1, "an empty table");
            assert_eq!(t.columns.len(), t.data.len(), "one data vector per column");
            for (c, col) in t.columns.iter().zip(&t.data) {
                assert_eq!(
                    col.len(),
                    t.rows,
                    "column {c} has {} values for {} rows",
                    col.len(),
                    t.rows
                );
                finite(col, c);
            }
            for w in &t.warnings {
                assert!(!w.is_empty(), "an empty warning");
            }
        }
        Err(e) => check_error(&e),
    }
}

// ---------------------------------------------------------------------------------------------
// Kernel spec JSON (`kernelInfo`, `kernelMatrix`, `kernelPsd`).

pub fn kernel_spec(data: &[u8]) {
    setup();
    let Some(v) = json(data) else { return };
    let k = match parse_kernel(&v) {
        Ok(k) => k,
        Err(e) => return check_error(&e.within("kernel")),
    };
    let hp = k.hyperparameter_list();
    assert!(hp.iter().all(|h| !h.path.is_empty()), "a hyperparameter without a path");
    // spec round trip: to_spec parses to the same spec
    let spec = k.to_spec();
    let k2 = parse_kernel(&spec)
        .unwrap_or_else(|e| panic!("the kernel's own spec does not parse: {e}\n{spec}"));
    assert_eq!(k2.to_spec(), spec, "spec round trip");
    // theta round trip
    let theta = k.theta_vec();
    assert_eq!(theta.len(), k.n_theta());
    assert_eq!(k.bounds_vec().len(), k.n_theta());
    let mut k3 = k.clone_box();
    assert_eq!(k3.set_theta(&theta), theta.len());
    let d = k.min_input_dims().max(1);
    if d > 8 {
        return;
    }
    k.check_input_dims(d).unwrap_or_else(|e| panic!("min_input_dims {d} is refused: {e}"));
    let x = Points::new((0..4 * d).map(|i| 0.37 * i as f64 - 0.5).collect(), d, "x")
        .expect("finite points");
    let xb = Points::new((0..3 * d).map(|i| 0.21 * i as f64 + 0.1).collect(), d, "x")
        .expect("finite points");
    let kxx = kernel_matrix_symmetric(k.as_ref(), &x);
    let kxb = kernel_matrix(k.as_ref(), &x, &xb);
    assert_eq!((kxx.nrows(), kxx.ncols(), kxb.nrows(), kxb.ncols()), (4, 4, 4, 3));
    for i in 0..4 {
        for j in 0..4 {
            let (a, b) = (kxx[(i, j)], kxx[(j, i)]);
            assert!(
                a == b || (a.is_nan() && b.is_nan()),
                "K(X, X) is not symmetric at ({i}, {j}): {a} vs {b}"
            );
        }
    }
    // eval_grad agrees with eval
    let mut g = vec![0.0; k.n_theta()];
    let a = k.eval(x.row(0), x.row(1), false);
    let b = k.eval_grad(x.row(0), x.row(1), false, &mut g);
    assert!(a == b || (a.is_nan() && b.is_nan()), "eval {a} vs eval_grad {b}");
    let n = x.len();
    let mut km = faer::Mat::<f64>::zeros(n, n);
    let mut dk = vec![0.0; n * (n + 1) / 2 * k.n_theta()];
    k.gram_with_grad(&x, &mut km, &mut dk);
    // the prior spectrum (stationary kernels only; others are typed errors)
    let freqs =
        Points::new((0..3 * d).map(|i| 0.5 * i as f64).collect(), d, "freqs").expect("finite");
    match kernel_psd(&v, &freqs, &KernelPsdOptions { one_sided: true, dx: Some(vec![0.1; d]) }) {
        Ok(s) => {
            assert_eq!(s.psd.len(), 3);
            assert!(!s.variance.is_nan(), "kernel PSD variance is NaN");
        }
        Err(e) => check_error(&e),
    }
}

// ---------------------------------------------------------------------------------------------
// GP model files (`GpModel.fromJSON`) and fit requests (`GpModel.fit`).

fn bound_options(o: &mut FitOptions, n: usize) {
    if n > MAX_OPTIMIZED_POINTS {
        o.optimize = None;
    }
    if let Some(opt) = o.optimize.as_mut() {
        opt.restarts = opt.restarts.min(1);
        opt.max_iter = opt.max_iter.min(15);
    }
}

fn query_points(train: &Points) -> Points {
    let d = train.dims();
    let m = train.len().min(6);
    let mut q: Vec<f64> = train.data()[..m * d].to_vec();
    q.extend(train.data()[..m * d].iter().map(|v| v + 0.25));
    Points::new(q, d, "xq").expect("finite query points")
}

/// Predict, then save and reload: the reloaded model must predict bit-identically.
fn exercise_model(m: &GpModel) {
    let xq = query_points(m.train_x());
    let p = match m.predict(&xq, true) {
        Ok(p) => p,
        Err(e) => return check_error(&e),
    };
    assert_eq!((p.mean.len(), p.variance.len()), (xq.len(), xq.len()));
    finite(&p.mean, "predictive mean");
    finite(&p.variance, "predictive variance");
    assert!(p.variance.iter().all(|v| *v >= 0.0), "negative predictive variance");
    assert!(m.jitter() >= 0.0 && m.jitter().is_finite());
    let file = m.to_json();
    let text = serde_json::to_string(&file).expect("a model file serialises");
    let back: Value = serde_json::from_str(&text).expect("and parses");
    let m2 =
        GpModel::from_json(&back).unwrap_or_else(|e| panic!("a saved model does not reload: {e}"));
    let p2 =
        m2.predict(&xq, true).unwrap_or_else(|e| panic!("a reloaded model does not predict: {e}"));
    assert!(
        bits(&p.mean) == bits(&p2.mean) && bits(&p.variance) == bits(&p2.variance),
        "reloaded predictions differ"
    );
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

pub fn gp_model(data: &[u8]) {
    setup();
    let Some(v) = json(data) else { return };
    if v.get("format").is_some() {
        match GpModel::from_json(&v) {
            Ok(m) => exercise_model(&m),
            Err(e) => check_error(&e.within("model")),
        }
        return;
    }
    let mut req = match FitRequest::from_json(&v) {
        Ok(r) => r,
        Err(e) => return check_error(&e),
    };
    bound_options(&mut req.options, req.x.len());
    match req.fit() {
        Ok(m) => {
            assert!(
                m.log_marginal_likelihood().is_finite(),
                "a fitted model with a non-finite LML"
            );
            exercise_model(&m);
        }
        Err(e) => check_error(&e),
    }
}

// ---------------------------------------------------------------------------------------------
// Cascade requests (`fitCascade`) and files (`Cascade.fromJSON`).

fn exercise_cascade(c: &Cascade) {
    let xq = query_points(c.last().train_x());
    let p = match c.predict(&xq, false) {
        Ok(p) => p,
        Err(e) => return check_error(&e),
    };
    finite(&p.mean, "cascade mean");
    finite(&p.variance, "cascade variance");
    let file: Value =
        serde_json::from_str(&serde_json::to_string(&c.to_json()).expect("serialises"))
            .expect("parses");
    let c2 = Cascade::from_json(&file)
        .unwrap_or_else(|e| panic!("a saved cascade does not reload: {e}"));
    let p2 = c2
        .predict(&xq, false)
        .unwrap_or_else(|e| panic!("a reloaded cascade does not predict: {e}"));
    assert!(
        bits(&p.mean) == bits(&p2.mean) && bits(&p.variance) == bits(&p2.variance),
        "reloaded cascade predictions differ"
    );
}

pub fn cascade(data: &[u8]) {
    setup();
    let Some(v) = json(data) else { return };
    if v.get("format").is_some() {
        match Cascade::from_json(&v) {
            Ok(c) => exercise_cascade(&c),
            Err(e) => check_error(&e.within("cascade")),
        }
        return;
    }
    let mut req = match CascadeRequest::from_json(&v) {
        Ok(r) => r,
        Err(e) => return check_error(&e),
    };
    let total: usize = req.stages.iter().map(|s| s.input.len()).sum();
    for s in &mut req.stages {
        bound_options(&mut s.options, total);
    }
    match req.fit() {
        Ok(c) => exercise_cascade(&c),
        Err(e) => check_error(&e),
    }
}

// ---------------------------------------------------------------------------------------------
// Error-budget specs (`errorBudget`).

pub fn budget(data: &[u8]) {
    setup();
    let Some(v) = json(data) else { return };
    let spec = match BudgetSpec::from_json(&v) {
        Ok(s) => s,
        Err(e) => return check_error(&e),
    };
    match error_budget(&spec) {
        Ok(r) => {
            let n = r.freq.len();
            assert_eq!((r.sensitivity.len(), r.total.psd.len(), r.cumulative.len()), (n, n, n));
            assert_eq!(r.contributions.len(), spec.sources.len());
            assert_eq!(r.ranking.len(), spec.sources.len());
            for (what, x) in [
                ("total", r.total.variance),
                ("performance", r.performance.variance),
                ("knowledge", r.knowledge.variance),
            ] {
                assert!(!x.is_nan(), "budget {what} variance is NaN");
            }
            for c in &r.contributions {
                assert!(
                    !c.total.variance.is_nan() && !c.share.is_nan(),
                    "contribution {} is NaN",
                    c.name
                );
            }
        }
        Err(e) => check_error(&e),
    }
}

// ---------------------------------------------------------------------------------------------
// OPS geometry JSON (`opsForward`, `opticalGain`, `principalCase`).

const POSES: [([f64; 2], [f64; 2]); 4] = [
    ([0.0, 0.0], [0.0, 0.0]),
    ([0.3, -0.2], [0.31, -0.19]),
    ([1.5, 0.7], [1.4, 0.75]),
    ([-3.0, 3.1], [0.0, 0.0]),
];

pub fn geometry(data: &[u8]) {
    setup();
    let Some(v) = json(data) else { return };
    let g = match OpsGeometry::from_json(&v) {
        Ok(g) => g,
        Err(e) => return check_error(&e),
    };
    let back = OpsGeometry::from_json(&g.to_json())
        .unwrap_or_else(|e| panic!("a geometry's own JSON does not parse: {e}"));
    assert_eq!(back, g, "geometry JSON round trip");
    for (phi, theta) in POSES {
        match trace(&g, phi, theta) {
            Ok(t) => assert!(
                t.x.is_finite() && t.y.is_finite(),
                "a valid trace with a non-finite spot ({}, {})",
                t.x,
                t.y
            ),
            Err(e) => {
                assert!(!e.failure.to_string().is_empty(), "a trace failure without a reason")
            }
        }
        for method in [GainMethod::Analytic, GainMethod::Central(1e-6)] {
            match optical_gain(&g, phi, method, 1e6) {
                Ok(o) => {
                    assert!(o.inverse.is_some() || o.reason.is_some(), "no F_opt and no reason");
                    if let Some(f) = o.inverse {
                        assert!(f.iter().flatten().all(|x| x.is_finite()), "a non-finite F_opt");
                    }
                }
                Err(e) => check_error(&e),
            }
        }
    }
    match principal_case(&g, "A", 8) {
        Ok(p) => assert_eq!(p.x.len(), p.y.len()),
        Err(e) => check_error(&e),
    }
}
