//! The integration tests: one binary per target (natively and for wasm32 under
//! wasm-bindgen-test in Node), one module per area, the helpers they share in [`common`].
//!
//! Run one area with a filter on its module path, e.g. `cargo test --test it kernels::`
//! (natively) or `cargo test --profile wasm --target wasm32-unknown-unknown --test it -- kernels::`
//! (wasm32, in the build the wasm package shares; see `.ci/test`).

mod common;

mod brownian;
mod budget;
mod cascade;
mod case2;
mod cpa;
mod csv;
mod export;
mod fuzz_corpus;
mod gp;
mod hall;
mod kernels;
mod lookup;
mod numerical_safety;
mod ops;
mod optimize;
mod parallel_starts;
mod plan;
#[cfg(not(target_arch = "wasm32"))]
mod properties;
mod report;
#[cfg(not(target_arch = "wasm32"))]
mod request_types;
mod requests;
mod restarts;
mod select;
mod sklearn;
mod spectra;
mod statespace;
mod structured;
mod sweep_calibration;
mod sweeps;
mod validation;
