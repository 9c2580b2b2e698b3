//! cargo-fuzz target `csv`: the body is `targets::csv` (shared with tests/it/fuzz_corpus.rs).
#![no_main]

#[path = "../targets.rs"]
mod targets;

libfuzzer_sys::fuzz_target!(|data: &[u8]| targets::csv(data));
