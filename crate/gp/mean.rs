//! Prior mean functions. The calibration mean m(x) = x_i (thesis §2.4.4) makes the GP model
//! only the sensor's position-dependent error η(x) = f(x) − x_i.

use crate::error::{Error, Result};
use serde_json::{json, Value};

/// A GP prior mean function m(x) (thesis eq. 2.24–2.25).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Mean {
    /// m(x) = 0.
    Zero,
    /// m(x) = c.
    Constant(f64),
    /// m(x) = x\[dim\] (the reading of input dimension `dim`).
    Input(usize),
}

impl Mean {
    /// m(x) at one point.
    #[inline]
    pub fn eval(&self, x: &[f64]) -> f64 {
        match *self {
            Mean::Zero => 0.0,
            Mean::Constant(c) => c,
            Mean::Input(d) => x[d],
        }
    }

    /// Check that the mean's input dimension exists in D-dimensional inputs.
    pub fn check_input_dims(&self, dims: usize) -> Result<()> {
        match *self {
            Mean::Input(d) if d >= dims => Err(Error::shape(
                "mean.dim",
                format!("an input dimension below {dims}"),
                d.to_string(),
            )),
            _ => Ok(()),
        }
    }

    /// Parse `{"type": "zero" | "constant" | "input", ...}`.
    pub fn from_spec(spec: &Value) -> Result<Self> {
        let obj = spec.as_object().ok_or_else(|| {
            Error::field("mean", "an object such as {\"type\": \"input\", \"dim\": 0}")
        })?;
        let ty = obj
            .get("type")
            .and_then(Value::as_str)
            .ok_or_else(|| Error::field("mean.type", "one of zero, constant, input"))?;
        let allowed: &[&str] = match ty {
            "zero" => &["type"],
            "constant" => &["type", "value"],
            "input" => &["type", "dim"],
            other => {
                return Err(Error::field(
                    "mean.type",
                    format!("one of zero, constant, input (got \"{other}\")"),
                ))
            }
        };
        if let Some(k) = obj.keys().find(|k| !allowed.contains(&k.as_str())) {
            return Err(Error::field(
                format!("mean.{}", crate::error::key(k)),
                format!("no such field; a {ty} mean takes {}", allowed.join(", ")),
            ));
        }
        Ok(match ty {
            "zero" => Mean::Zero,
            "constant" => Mean::Constant(
                obj.get("value")
                    .and_then(Value::as_f64)
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| Error::field("mean.value", "a finite number"))?,
            ),
            _ => Mean::Input(match obj.get("dim") {
                None => 0,
                Some(v) => v.as_u64().filter(|&d| d < 1 << 16).ok_or_else(|| {
                    Error::field("mean.dim", "a non-negative integer input dimension")
                })? as usize,
            }),
        })
    }

    /// The spec [`Mean::from_spec`] reads back.
    pub fn to_spec(&self) -> Value {
        match *self {
            Mean::Zero => json!({"type": "zero"}),
            Mean::Constant(c) => json!({"type": "constant", "value": c}),
            Mean::Input(d) => json!({"type": "input", "dim": d}),
        }
    }
}
