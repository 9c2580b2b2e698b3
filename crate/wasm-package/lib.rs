//! The cdylib that `.ci/build-pkg` turns into the npm package `pkg/`: cascal's JS bindings
//! (`cascal::wasm`, compiled for wasm32 only) linked into one WebAssembly module. The
//! bindings' `#[wasm_bindgen]` exports live in the cascal library, so this crate only links it;
//! keeping the cdylib here means no native build or test links a cdylib nobody uses.

// linked for its exports; nothing is called from here
use cascal as _;
