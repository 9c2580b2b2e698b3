//! Replays every committed fuzz corpus file (`tests/fuzz/corpus/<target>/`) through the same
//! bodies the cargo-fuzz targets run (`tests/fuzz/targets.rs`), on stable, natively and under
//! wasm-bindgen-test. No file may panic; a failure names the file.
//!
//! wasm32 cannot read directories, so the files are embedded through the generated
//! `tests/fuzz/corpus_index.rs` (`include_bytes!` per file); natively the test also checks that
//! the index lists exactly the files on disk, so it cannot go stale. After changing a corpus:
//!     python3 tests/fuzz/write_corpus_index.py

#[cfg(target_arch = "wasm32")]
use wasm_bindgen_test::wasm_bindgen_test as test;

#[path = "../fuzz/targets.rs"]
mod targets;

// generated, one entry per line: left as the generator writes it
#[rustfmt::skip]
#[path = "../fuzz/corpus_index.rs"]
mod corpus_index;

use crate::common;
use std::cell::RefCell;

/// The fuzz targets run with the process-wide dense-memory budget lowered to
/// [`targets::FUZZ_DENSE_BUDGET`], and so do the replays; in this binary that would change the
/// engine choices and budget errors of the tests running beside them. So every test here that
/// replays or sets the budget runs in a process of its own natively
/// ([`common::in_own_process`]) and holds the fuzz budget until it ends, when the default comes
/// back (on wasm32 the tests run in turn in one thread). `None`: the test ran elsewhere.
#[must_use]
fn fuzz_budget(test: &str) -> Option<FuzzBudget> {
    common::in_own_process(test).then(|| {
        cascal::linalg::set_dense_budget(targets::FUZZ_DENSE_BUDGET);
        FuzzBudget
    })
}

/// The fuzz budget in force; dropping it restores the default budget.
struct FuzzBudget;

impl Drop for FuzzBudget {
    fn drop(&mut self) {
        cascal::linalg::set_dense_budget(0);
    }
}

thread_local! {
    static CURRENT: RefCell<String> = const { RefCell::new(String::new()) };
}

fn body(target: &str) -> fn(&[u8]) {
    targets::TARGETS
        .iter()
        .find(|(n, _)| *n == target)
        .unwrap_or_else(|| panic!("no fuzz target {target}"))
        .1
}

/// Run one input; `Err` carries the panic message. On wasm32 (panic = abort) a panic ends the
/// test run instead, after the hook below has named the file.
fn replay(target: &str, name: &str, data: &[u8]) -> Result<(), String> {
    CURRENT.with(|c| *c.borrow_mut() = format!("tests/fuzz/corpus/{target}/{name}"));
    let f = body(target);
    // (the bodies set the fuzz budget themselves, as fuzz_budget does)
    std::panic::catch_unwind(|| f(data)).map_err(|e| {
        e.downcast_ref::<String>()
            .cloned()
            .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()))
            .unwrap_or_else(|| "a panic".to_string())
    })
}

fn install_hook() {
    let prev = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        CURRENT.with(|c| {
            if !c.borrow().is_empty() {
                eprintln!("fuzz corpus replay: panic while running {}", c.borrow());
            }
        });
        prev(info);
    }));
}

#[test]
fn every_corpus_file_replays_without_a_panic() {
    let Some(_budget) = fuzz_budget("fuzz_corpus::every_corpus_file_replays_without_a_panic")
    else {
        return;
    };
    install_hook();
    let mut failures = Vec::new();
    let mut per_target = std::collections::BTreeMap::<&str, usize>::new();
    for (target, name, data) in corpus_index::CORPUS {
        *per_target.entry(target).or_default() += 1;
        if let Err(msg) = replay(target, name, data) {
            failures.push(format!("tests/fuzz/corpus/{target}/{name}: {msg}"));
        }
    }
    for (t, _) in targets::TARGETS {
        assert!(per_target.get(t).copied().unwrap_or(0) > 0, "the corpus of {t} is empty");
    }
    assert!(failures.is_empty(), "{} corpus files panic:\n{}", failures.len(), failures.join("\n"));
}

/// The index must list exactly the files on disk (regenerate it with
/// tests/fuzz/write_corpus_index.py), and the embedded bytes must be the files' bytes.
#[cfg(not(target_arch = "wasm32"))]
#[test]
fn corpus_index_matches_the_corpus_directories() {
    use std::path::Path;
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz/corpus");
    let mut on_disk = Vec::new();
    for (t, _) in targets::TARGETS {
        let dir = root.join(t);
        let mut names: Vec<String> = std::fs::read_dir(&dir)
            .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        names.sort();
        on_disk.extend(names.into_iter().map(|n| (t.to_string(), n)));
    }
    let indexed: Vec<(String, String)> =
        corpus_index::CORPUS.iter().map(|(t, n, _)| (t.to_string(), n.to_string())).collect();
    assert!(
        indexed == on_disk,
        "tests/fuzz/corpus_index.rs is stale ({} indexed, {} on disk); regenerate it with python3 tests/fuzz/write_corpus_index.py",
        indexed.len(),
        on_disk.len()
    );
    for (t, n, data) in corpus_index::CORPUS {
        assert_eq!(std::fs::read(root.join(t).join(n)).unwrap(), *data, "{t}/{n}");
    }
}

// Regressions: requests that used to exhaust memory, refused by the core's guard instead.

/// 10⁶ frequencies and 300 white sources (a 13 kB JSON) would need ~9.7 GB; before the
/// guard in BudgetSpec::from_json this allocated until the process died.
#[test]
fn a_budget_that_would_need_gigabytes_is_refused_by_the_memory_guard() {
    let Some(_budget) = fuzz_budget(
        "fuzz_corpus::a_budget_that_would_need_gigabytes_is_refused_by_the_memory_guard",
    ) else {
        return;
    };
    let sources: Vec<serde_json::Value> = (0..300).map(|i| serde_json::json!({"name": format!("s{i}"), "at": "output", "psd": {"white": 1e-9}})).collect();
    let spec = serde_json::json!({"freq": {"from": 1e-3, "to": 1e3, "points": 1_000_000}, "plant": {"num": [1.0], "den": [1.0, 1.0]}, "controller": {"num": [1.0], "den": [1.0, 0.0]}, "sources": sources});
    for budget in [cascal::linalg::DENSE_BUDGET_BYTES, targets::FUZZ_DENSE_BUDGET] {
        cascal::linalg::set_dense_budget(budget);
        match cascal::spectra::BudgetSpec::from_json(&spec) {
            Err(e @ cascal::Error::TooLarge { .. }) => assert!(e.to_string().starts_with("the error budget (frequencies × (4 per source + 10)) (1000000 × 1210, 1 dense copies) needs about 9680.0 MB"), "{e}"),
            other => panic!("expected TooLarge, got {other:?}"),
        }
    }
    let bytes = serde_json::to_vec(&spec).unwrap();
    replay("budget", "(generated: 300 sources × 10⁶ frequencies)", &bytes).unwrap();
}

/// A fit whose training covariance exceeds the budget fails at once, naming the size and the
/// structured alternative, before any N × N allocation.
#[test]
fn a_fit_over_the_dense_budget_is_refused_at_once() {
    let Some(_budget) = fuzz_budget("fuzz_corpus::a_fit_over_the_dense_budget_is_refused_at_once")
    else {
        return;
    };
    let n = 3400; // 3 × 3400² × 8 B = 277 MB > 256 MB
    let x: Vec<f64> = (0..n).map(|i| i as f64 * 1e-3).collect();
    let req = serde_json::json!({"x": x, "y": x, "kernel": {"type": "se"}, "optimize": false});
    let e = cascal::gp::FitRequest::from_json(&req).unwrap().fit().unwrap_err();
    let msg = e.to_string();
    assert!(
        matches!(e, cascal::Error::TooLarge { .. })
            && msg.starts_with(
                "the training covariance (3400 × 3400, 3 dense copies) needs about 277.4 MB"
            ),
        "{msg}"
    );
    assert!(msg.contains("structured Fourier-feature engine"), "{msg}");
    replay("gp_model", "(generated: 3400-point fit)", &serde_json::to_vec(&req).unwrap()).unwrap();
}

/// Found by the gp_model target: an empty JSON key vanished from the error's field path
/// (`: expected no such field; fit takes ...`). Keys are now shown quoted when empty.
#[test]
fn an_empty_unknown_key_is_named_in_the_error() {
    let Some(_budget) = fuzz_budget("fuzz_corpus::an_empty_unknown_key_is_named_in_the_error")
    else {
        return;
    };
    let cases = [
        (
            cascal::gp::FitRequest::from_json(&serde_json::json!({"": 0})).map(|_| ()),
            r#""": expected no such field; fit takes"#,
        ),
        (
            cascal::kernels::parse_kernel(&serde_json::json!({"type": "se", "": 1}))
                .map(|_| ())
                .map_err(|e| e.within("kernel")),
            r#"kernel."": expected no such field; a leaf takes"#,
        ),
        (
            cascal::kernels::parse_kernel(
                &serde_json::json!({"type": "sum", "terms": [{"type": "se"}], "": 1}),
            )
            .map(|_| ())
            .map_err(|e| e.within("kernel")),
            r#"kernel."": expected no such field; a sum takes"#,
        ),
        (
            cascal::cascade::CascadeRequest::from_json(&serde_json::json!({"": 1})).map(|_| ()),
            r#""": expected no such field; fitCascade takes"#,
        ),
        (
            cascal::spectra::BudgetSpec::from_json(&serde_json::json!({"": 1})).map(|_| ()),
            r#""": expected no such field; a budget takes"#,
        ),
        (
            cascal::ops::OpsGeometry::from_json(&serde_json::json!({"": 1})).map(|_| ()),
            r#"geometry."": expected no such field in geometry"#,
        ),
        (
            cascal::ops::OpsGeometry::from_json(&serde_json::json!({"cpa": {"": 1}})).map(|_| ()),
            r#"geometry.cpa."": expected no such field in cpa"#,
        ),
    ];
    for (r, want) in cases {
        let msg = r.unwrap_err().to_string();
        assert!(msg.starts_with(want), "{msg}");
    }
    replay("gp_model", "(regression: {\"\": 0})", b"{\n\"\": 0\t}").unwrap();
}
