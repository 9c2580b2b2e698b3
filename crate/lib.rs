//! cascal — cascaded Gaussian-process calibration of precision position sensors.
//!
//! The core (everything but [`wasm`]) knows nothing of JavaScript; the wasm binding layer and
//! the CLI are thin shells over it. Thesis equation numbers in comments refer to
//! `../shared/seed/000_fe9b9775e1fb6a2f.txt`.

pub mod cascade;
pub mod clock;
pub mod cpa;
pub mod error;
pub mod export;
pub mod gp;
pub mod hall;
pub mod io;
pub mod kernels;
pub mod linalg;
pub mod lookup;
pub mod ops;
pub mod optimize;
pub mod points;
pub mod simulate;
pub mod spec;
pub mod spectra;
pub mod structured;

pub use error::{Error, Result};
pub use points::Points;

/// The crate version, as `version()` reports it.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// The Rust examples of README.md, compiled and run by `cargo test --doc`.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;

#[cfg(target_arch = "wasm32")]
pub mod wasm;
