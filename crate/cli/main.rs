//! `cascal` command line: batch runs over CSV/JSON files. A thin shell over the library;
//! every subcommand prints a one-line summary and exits non-zero with a clear message on
//! bad input.

#[cfg(not(target_arch = "wasm32"))]
mod commands;

#[cfg(not(target_arch = "wasm32"))]
fn main() {
    std::process::exit(commands::run());
}

/// The CLI is native only; the wasm build exposes the JS API instead.
#[cfg(target_arch = "wasm32")]
fn main() {}
