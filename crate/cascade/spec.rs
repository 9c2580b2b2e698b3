//! `fitCascade` requests (JSON, `../shared/API.md`):
//! `{stages: [{input, target | reference, kernel?, mean?, noise?, optimize?}], propagation?,
//! optimize?, warmStart?, jitter?}`. Errors name the field (`stages[1].reference[4][0]`).
//!
//! Defaults (thesis §2.4.4): kernel SE, mean m(x) = x_0 (`{"type": "input", "dim": 0}`), noise a
//! learned Gaussian σ². A stage's `optimize` overrides the top-level one.

use super::{Cascade, Propagation, StageData, StageSpec};
use crate::error::{Error, Result};
use crate::gp::{FitOptions, FixedNoise, Mean, Noise};
use crate::kernels::parse_kernel;
use crate::spec::{f64_list, jitter_policy, optimize_options, points_from_json};
use serde_json::{json, Value};

#[derive(Debug, Clone)]
pub struct CascadeRequest {
    pub stages: Vec<StageSpec>,
    pub propagation: Propagation,
    pub warm_start: bool,
}

const TOP: &[&str] = &["stages", "propagation", "optimize", "warmStart", "jitter"];
const STAGE: &[&str] = &["input", "target", "reference", "kernel", "mean", "noise", "optimize"];

impl CascadeRequest {
    pub fn from_json(v: &Value) -> Result<Self> {
        let obj = v.as_object().ok_or_else(|| Error::field("cascade", "an object {stages, propagation?, optimize?, warmStart?}"))?;
        if let Some(k) = obj.keys().find(|k| !TOP.contains(&k.as_str())) {
            return Err(Error::field(crate::error::key(k), format!("no such field; fitCascade takes {}", TOP.join(", "))));
        }
        let propagation = match obj.get("propagation") {
            None | Some(Value::Null) => Propagation::Full,
            Some(Value::String(s)) => Propagation::parse(s, "propagation")?,
            Some(_) => return Err(Error::field("propagation", "one of \"full\", \"literal\", \"diagonal\", \"none\"")),
        };
        let warm_start = match obj.get("warmStart") {
            None | Some(Value::Null) => false,
            Some(Value::Bool(b)) => *b,
            Some(_) => return Err(Error::field("warmStart", "true or false")),
        };
        let optimize = optimize_options(obj.get("optimize"), "optimize")?;
        let jitter = jitter_policy(obj.get("jitter"))?;
        let list = obj.get("stages").and_then(Value::as_array).filter(|l| !l.is_empty()).ok_or_else(|| Error::field("stages", "a non-empty list of stages"))?;
        let mut stages = Vec::with_capacity(list.len());
        for (k, s) in list.iter().enumerate() {
            let at = format!("stages[{k}]");
            let so = s.as_object().ok_or_else(|| Error::field(&at, "a stage object {input, target | reference, kernel?, mean?, noise?, optimize?}"))?;
            if let Some(key) = so.keys().find(|key| !STAGE.contains(&key.as_str())) {
                return Err(Error::field(format!("{at}.{}", crate::error::key(key)), format!("no such field; a stage takes {}", STAGE.join(", "))));
            }
            let input = points_from_json(so.get("input").ok_or_else(|| Error::field(format!("{at}.input"), "the stage's sensor readings"))?, &format!("{at}.input"))?;
            let data = match (k, so.get("target"), so.get("reference")) {
                (0, Some(t), None) => StageData::Target(f64_list(t, &format!("{at}.target"))?),
                (0, _, Some(_)) => return Err(Error::field(format!("{at}.reference"), "absent: stage 0 is the first-stage regression and takes target")),
                (0, None, None) => return Err(Error::field(format!("{at}.target"), "the reference sensor's readings (one per input row)")),
                (_, None, Some(r)) => StageData::Reference(points_from_json(r, &format!("{at}.reference"))?),
                (_, Some(_), _) => return Err(Error::field(format!("{at}.target"), "absent: later stages take reference (readings of the sensor above)")),
                (_, None, None) => return Err(Error::field(format!("{at}.reference"), "readings of the sensor above, one row per input row")),
            };
            let kernel = parse_kernel(so.get("kernel").unwrap_or(&json!({"type": "se"}))).map_err(|e| e.within(&format!("{at}.kernel")))?;
            let mean = match so.get("mean") {
                None | Some(Value::Null) => Mean::Input(0),
                Some(m) => Mean::from_spec(m).map_err(|e| e.within(&at))?,
            };
            let noise = match so.get("noise") {
                None | Some(Value::Null) => Noise::default(),
                Some(n) => Noise::from_spec(n).map_err(|e| e.within(&at))?,
            };
            if k > 0 && (noise.fixed != FixedNoise::None) {
                return Err(Error::field(format!("{at}.noise"), "a gaussian noise: a later stage's likelihood covariance comes from the cascade (propagation)"));
            }
            let opt = match so.get("optimize") {
                None => optimize,
                v => optimize_options(v, &format!("{at}.optimize"))?,
            };
            stages.push(StageSpec { input, data, kernel, mean, noise, options: FitOptions { optimize: opt, jitter } });
        }
        Ok(CascadeRequest { stages, propagation, warm_start })
    }

    pub fn fit(self) -> Result<Cascade> {
        Cascade::fit(self.stages, self.propagation, self.warm_start)
    }
}
