//! JSON options of the spectra functions, shared by the JS bindings and the CLI. Every error
//! names the option at fault.

use super::cumulative::IntegrationRule;
use super::estimator::{Average, Detrend, EstimatorOptions, Scaling, Window};
use super::uncertainty::{Method, UncertaintyOptions};
use crate::error::{Error, Result};
use serde_json::{Map, Value};

fn count(v: &Value, field: &str) -> Result<usize> {
    v.as_u64()
        .filter(|&n| (1..=1 << 26).contains(&n))
        .map(|n| n as usize)
        .ok_or_else(|| Error::field(field, "a positive whole number"))
}

fn text<'a>(v: &'a Value, field: &str) -> Result<&'a str> {
    v.as_str().ok_or_else(|| Error::field(field, "a string"))
}

/// Estimator fields of `o` into `base`; returns the keys it did not know.
fn apply_estimator(
    o: &Map<String, Value>,
    base: &mut EstimatorOptions,
    prefix: &str,
) -> Result<Vec<String>> {
    let mut rest = Vec::new();
    for (k, v) in o {
        let f = format!("{prefix}.{}", crate::error::key(k));
        if v.is_null() {
            continue;
        }
        match k.as_str() {
            "dx" => {
                base.dx = v
                    .as_f64()
                    .filter(|x| x.is_finite() && *x > 0.0)
                    .ok_or_else(|| Error::field(&f, "a finite sample spacing > 0"))?
            }
            "fs" => {
                base.dx = 1.0
                    / v.as_f64()
                        .filter(|x| x.is_finite() && *x > 0.0)
                        .ok_or_else(|| Error::field(&f, "a finite sampling frequency > 0"))?
            }
            "nperseg" => base.nperseg = Some(count(v, &f)?),
            "noverlap" => {
                base.noverlap = Some(
                    v.as_u64().ok_or_else(|| Error::field(&f, "a whole number >= 0"))? as usize,
                )
            }
            "nfft" => base.nfft = Some(count(v, &f)?),
            "window" => base.window = Window::parse(text(v, &f)?, &f)?,
            "detrend" => {
                base.detrend = match v {
                    Value::Bool(false) => Detrend::None,
                    _ => Detrend::parse(text(v, &f)?, &f)?,
                }
            }
            "scaling" => {
                base.scaling = match text(v, &f)? {
                    "density" => Scaling::Density,
                    "spectrum" => Scaling::Spectrum,
                    s => {
                        return Err(Error::field(
                            &f,
                            format!("\"density\" or \"spectrum\" (got \"{s}\")"),
                        ))
                    }
                }
            }
            "average" => {
                base.average = match text(v, &f)? {
                    "mean" => Average::Mean,
                    "median" => Average::Median,
                    s => {
                        return Err(Error::field(
                            &f,
                            format!("\"mean\" or \"median\" (got \"{s}\")"),
                        ))
                    }
                }
            }
            "oneSided" => {
                base.one_sided = v.as_bool().ok_or_else(|| Error::field(&f, "true or false"))?
            }
            _ => rest.push(k.clone()),
        }
    }
    Ok(rest)
}

fn object<'a>(
    v: &'a Value,
    field: &str,
    empty: &'a Map<String, Value>,
) -> Result<&'a Map<String, Value>> {
    match v {
        Value::Null => Ok(empty),
        Value::Object(o) => Ok(o),
        _ => Err(Error::field(field, "an options object")),
    }
}

const ESTIMATOR_KEYS: &str =
    "dx, fs, nperseg, noverlap, nfft, window, detrend, scaling, average, oneSided";

/// `welch` / `periodogram` options; `dx` (or `fs`) is required.
pub fn estimator_options(v: &Value, periodogram: bool) -> Result<EstimatorOptions> {
    let empty = Map::new();
    let o = object(v, "options", &empty)?;
    let mut base = EstimatorOptions {
        dx: f64::NAN,
        window: if periodogram { Window::Boxcar } else { Window::Hann },
        ..EstimatorOptions::default()
    };
    let rest = apply_estimator(o, &mut base, "options")?;
    if let Some(k) = rest.first() {
        return Err(Error::field(
            format!("options.{}", crate::error::key(k)),
            format!("no such option; use {ESTIMATOR_KEYS}"),
        ));
    }
    if base.dx.is_nan() {
        return Err(Error::field("options.dx", "the sample spacing Δx (or fs = 1/Δx)"));
    }
    Ok(base)
}

/// `uncertaintyPsd` options. `dx` is the grid spacing when not given in `v`; `allow` lists
/// extra keys the caller handles (returned with their values).
pub fn uncertainty_options(
    v: &Value,
    dx: Option<f64>,
    allow: &[&str],
) -> Result<(UncertaintyOptions, Map<String, Value>)> {
    let empty = Map::new();
    let o = object(v, "options", &empty)?;
    let mut opts = UncertaintyOptions::new(dx.unwrap_or(f64::NAN), Method::Exact);
    let rest = apply_estimator(o, &mut opts.estimator, "options")?;
    let mut method = "exact";
    let mut samples = 1000usize;
    let mut seed = 0u64;
    let mut extra = Map::new();
    for k in rest {
        let val = &o[&k];
        let f = format!("options.{}", crate::error::key(&k));
        match k.as_str() {
            "method" => {
                method = match text(val, &f)? {
                    "exact" => "exact",
                    "montecarlo" | "monteCarlo" => "montecarlo",
                    s => return Err(Error::field(&f, format!("\"exact\" or \"montecarlo\" (got \"{s}\")"))),
                }
            }
            "samples" => samples = val.as_u64().filter(|&n| n <= 1 << 24).ok_or_else(|| Error::field(&f, "a whole number of Monte Carlo samples"))? as usize,
            "seed" => seed = val.as_u64().ok_or_else(|| Error::field(&f, "a non-negative whole number"))?,
            "includeNoise" => opts.include_noise = val.as_bool().ok_or_else(|| Error::field(&f, "true or false"))?,
            "jitter" => opts.jitter = crate::request::jitter_policy(Some(val)).map_err(|e| e.within("options"))?,
            _ if allow.contains(&k.as_str()) => {
                extra.insert(k.clone(), val.clone());
            }
            _ => return Err(Error::field(&f, format!("no such option; use method, samples, seed, includeNoise, jitter, {ESTIMATOR_KEYS}{}{}", if allow.is_empty() { "" } else { ", " }, allow.join(", ")))),
        }
    }
    if method == "montecarlo" {
        opts.method = Method::MonteCarlo { samples, seed };
    } else if o.contains_key("samples") || o.contains_key("seed") {
        return Err(Error::field(
            "options.method",
            "\"montecarlo\" when samples or seed are given (method \"exact\" draws no samples)",
        ));
    }
    if opts.estimator.dx.is_nan() {
        return Err(Error::field("options.dx", "the sample spacing (Δx of the grid, or Δt of a trajectory); it is derived only from a 1-D equally spaced grid"));
    }
    Ok((opts, extra))
}

/// Read `options.rule` (`bins` or `trapezoid`; absent: chosen from the grid).
pub fn integration_rule(v: &Value) -> Result<Option<IntegrationRule>> {
    let empty = Map::new();
    let o = object(v, "options", &empty)?;
    let mut rule = None;
    for (k, val) in o {
        match k.as_str() {
            "rule" => {
                rule = Some(IntegrationRule::parse(text(val, "options.rule")?, "options.rule")?)
            }
            _ => {
                return Err(Error::field(
                    format!("options.{}", crate::error::key(k)),
                    "no such option; use rule",
                ))
            }
        }
    }
    Ok(rule)
}
