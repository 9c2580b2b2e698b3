//! The `fitGp` request (`GpModel.fit` in the CLI and the JS API): `{x, y, kernel, mean?, noise?,
//! optimize?, jitter?, engine?, fourier?, threads?, band?, crossValidation?}`, parsed with
//! field-level errors. `kernel: "auto"` chooses the kernel by blocked cross-validation.

use crate::error::{Error, Result};
use crate::gp::select::DEFAULT_FOLDS;
use crate::gp::{Band, Engine, FitOptions, Folds, FourierOptions, Mean, Noise};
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
    /// The kernel, with its initial hyperparameters, or `auto`.
    pub kernel: KernelChoice,
    /// The prior mean.
    pub mean: Mean,
    /// The likelihood.
    pub noise: Noise,
    /// Optimiser, jitter and engine options.
    pub options: FitOptions,
    /// The band the model's predictions carry (default: calibrated under `auto`, raw
    /// otherwise).
    pub band: Band,
    /// Folds of the fit's blocked cross-validation (0: none; default
    /// [`DEFAULT_FOLDS`](crate::gp::select::DEFAULT_FOLDS) from 2 × that many rows up to
    /// [`CV_BY_DEFAULT_MAX_ROWS`] rows, none outside).
    pub cv_folds: usize,
    /// Threads the optimiser's starts run on (1: this thread; see
    /// [`fit_on_threads`](crate::optimize::fit_on_threads)).
    pub threads: usize,
}

impl FitRequest {
    /// The fields a `fitGp` request takes (the d.ts `FitRequest` has exactly these).
    pub const KEYS: &'static [&'static str] = &[
        "x",
        "y",
        "kernel",
        "mean",
        "noise",
        "optimize",
        "jitter",
        "engine",
        "fourier",
        "threads",
        "band",
        "crossValidation",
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
        let kernel = match r.raw("kernel") {
            None => return Err(Error::field("kernel", "a kernel spec or \"auto\"")),
            Some(Value::String(a)) if a == "auto" => KernelChoice::Auto,
            Some(spec) => KernelChoice::Given(parse_kernel(spec).map_err(|e| e.within("kernel"))?),
        };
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
        let band = match r.raw("band") {
            None if matches!(kernel, KernelChoice::Auto) => Band::Calibrated,
            None => Band::Raw,
            Some(Value::String(b)) if b == "raw" => Band::Raw,
            Some(Value::String(b)) if b == "calibrated" => Band::Calibrated,
            Some(_) => return Err(Error::field("band", "\"raw\" or \"calibrated\"")),
        };
        let cv_folds = match r.raw("crossValidation") {
            None if matches!(kernel, KernelChoice::Auto) => DEFAULT_FOLDS,
            None if (2 * DEFAULT_FOLDS..=CV_BY_DEFAULT_MAX_ROWS).contains(&x.len()) => {
                DEFAULT_FOLDS
            }
            None | Some(Value::Bool(false)) => 0,
            Some(Value::Bool(true)) => DEFAULT_FOLDS,
            Some(v) => {
                match crate::request::whole_number(Some(v), "crossValidation", None, 1000)? {
                    k @ 2.. => k as usize,
                    _ => {
                        return Err(Error::field(
                            "crossValidation",
                            "false, true or folds in 2..=1000",
                        ))
                    }
                }
            }
        };
        if band == Band::Calibrated && cv_folds == 0 {
            return Err(Error::field(
                "crossValidation",
                "folds for the calibrated band (it is scaled on the cross-validation)",
            ));
        }
        Ok(FitRequest { x, y, kernel, mean, noise, options, band, cv_folds, threads })
    }

    /// Fit the GP the request describes, the optimiser's starts on `threads` threads (the
    /// same model as on one); `auto` fits and scores every candidate kernel
    /// ([`select`](crate::gp::select::select)). With folds, the model's report carries its
    /// blocked cross-validation; a calibrated band is widened by its band factor.
    pub fn fit(self) -> Result<crate::gp::GpModel> {
        let folds = self.cv_folds;
        let (model, cv, selection) = match &self.kernel {
            KernelChoice::Given(kernel) => {
                let fit = || {
                    let r = self.clone();
                    crate::gp::GpModel::fit(
                        r.x,
                        r.y,
                        kernel.clone_box(),
                        r.mean,
                        r.noise,
                        &r.options,
                    )
                };
                let model = crate::optimize::fit_on_threads(self.threads, &fit)?;
                if folds < 2 {
                    return Ok(model);
                }
                let scheme = Folds::blocked(folds.min(self.y.len()));
                let cv =
                    model.cross_validate_folds(&scheme).map_err(|e| e.within("crossValidation"))?;
                (model, cv, None)
            }
            // `auto` fits every candidate with these options and cross-validates it on blocked
            // folds: the chosen one is shipped as selected (a second fit from its optimum would
            // end where it started)
            KernelChoice::Auto => {
                let s = crate::gp::select::select(
                    &self.x,
                    &self.y,
                    self.mean,
                    &self.noise,
                    &self.options,
                    folds.max(2),
                )?
                .refit_with_restarts(
                    &self.x,
                    &self.y,
                    self.mean,
                    &self.options,
                )?;
                (s.model, s.cross_validation, Some(s.selection))
            }
        };
        let model = model.with_validation(cv, selection);
        match self.band {
            Band::Raw => Ok(model),
            Band::Calibrated => Ok(model.with_calibrated_band()?.0),
        }
    }
}

/// A request's kernel: given, or chosen from candidates by cross-validation.
#[derive(Clone, Debug)]
pub enum KernelChoice {
    /// This kernel, with its initial hyperparameters.
    Given(Box<dyn Kernel>),
    /// `"auto"`: the candidates of [`select`](crate::gp::select::select).
    Auto,
}

/// Up to this many rows a fit cross-validates by default (K refits of the dense engine cost
/// K times its conditioning; above, ask with `crossValidation`).
pub const CV_BY_DEFAULT_MAX_ROWS: usize = 5000;
