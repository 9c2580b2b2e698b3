//! cargo-fuzz target `gp_model`: the body is `targets::gp_model` (shared with tests/it/fuzz_corpus.rs).
#![no_main]

#[path = "../targets.rs"]
mod targets;

libfuzzer_sys::fuzz_target!(|data: &[u8]| targets::gp_model(data));
