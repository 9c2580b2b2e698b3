//! cargo-fuzz target `kernel_spec`: the body is `targets::kernel_spec` (shared with tests/it/fuzz_corpus.rs).
#![no_main]

#[path = "../targets.rs"]
mod targets;

libfuzzer_sys::fuzz_target!(|data: &[u8]| targets::kernel_spec(data));
