//! cargo-fuzz target `cascade`: the body is `targets::cascade` (shared with tests/it/fuzz_corpus.rs).
#![no_main]

#[path = "../targets.rs"]
mod targets;

libfuzzer_sys::fuzz_target!(|data: &[u8]| targets::cascade(data));
