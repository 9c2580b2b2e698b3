//! The `fitGp` request (`GpModel.fit` in the CLI and the JS API): `{x, y, kernel, mean?, noise?,
//! optimize?, jitter?, engine?, fourier?, threads?}`, parsed with field-level errors.

use crate::error::{Error, Result};
use crate::gp::{Engine, FitOptions, FourierOptions, Mean, Noise};
use crate::kernels::{parse_kernel, Kernel};
use crate::points::Points;
use crate::request::{jitter_policy, optimize_options, threads_option, Fields};
use serde_json::Value;

/// A parsed `GpModel.fit` request.
#[derive(Debug, Clone)]
pub struct FitRequest {
    /// Training inputs X.
    pub x: Points,
    /// Training targets y.
    pub y: Vec<f64>,
    /// The kernel, with its initial hyperparameters.
    pub kernel: Box<dyn Kernel>,
    /// The prior mean.
    pub mean: Mean,
    /// The likelihood.
    pub noise: Noise,
    /// Optimiser, jitter and engine options.
    pub options: FitOptions,
    /// Threads the optimiser's starts run on (1: this thread; see
    /// [`fit_on_threads`](crate::optimize::fit_on_threads)).
    pub threads: usize,
}

impl FitRequest {
    /// The fields a `fitGp` request takes (the d.ts `FitRequest` has exactly these).
    pub const KEYS: &'static [&'static str] = &[
        "x", "y", "kernel", "mean", "noise", "optimize", "jitter", "engine", "fourier", "threads",
    ];

    /// Parse a request `{x, y, kernel, mean, noise, optimize, jitter, engine, fourier}`.
    pub fn from_json(v: &Value) -> Result<Self> {
        Self::from_json_with(v, None, None)
    }

    /// Parse a request with `x` and `y`, when given here, taken from the caller rather than
    /// from `v` (the bindings' typed arrays: no JSON value per number on the way in).
    pub fn from_json_with(v: &Value, x: Option<Points>, y: Option<Vec<f64>>) -> Result<Self> {
        let r = Fields::top(
            v,
            "fit",
            "an object {x, y, kernel, mean?, noise?, optimize?}",
            Self::KEYS,
            "no such field; fit takes",
        )?;
        let threads = threads_option(r.raw("threads"))?;
        let x = match x {
            Some(x) => x,
            None => r.require("x", "training inputs")?,
        };
        let y = match y {
            Some(y) => y,
            None => r.require("y", "training targets")?,
        };
        let kernel =
            parse_kernel(r.raw("kernel").ok_or_else(|| Error::field("kernel", "a kernel spec"))?)
                .map_err(|e| e.within("kernel"))?;
        let mean = match r.get("mean") {
            None => Mean::Zero,
            Some(m) => Mean::from_spec(m)?,
        };
        let noise = match r.get("noise") {
            None => Noise::default(),
            Some(n) => Noise::from_spec(n)?,
        };
        let options = FitOptions {
            optimize: optimize_options(r.raw("optimize"), "optimize")?,
            jitter: jitter_policy(r.raw("jitter"))?,
            engine: Engine::parse(r.raw("engine"), "engine")?,
            fourier: FourierOptions::parse(r.raw("fourier"), "fourier")?,
        };
        Ok(FitRequest { x, y, kernel, mean, noise, options, threads })
    }

    /// Fit the GP the request describes, the optimiser's starts on `threads` threads (the
    /// same model as on one).
    pub fn fit(self) -> Result<crate::gp::GpModel> {
        let fit = || {
            let r = self.clone();
            crate::gp::GpModel::fit(r.x, r.y, r.kernel, r.mean, r.noise, &r.options)
        };
        crate::optimize::fit_on_threads(self.threads, &fit)
    }
}
