//! A fitted cascade's summary and its file (`cascal.cascade`): every stage's model file and fit
//! report, reloaded to bit-identical predictions.

use super::*;

impl Cascade {
    /// Per stage: engine and why, rows, seconds, LML, σ², propagated rank, warnings, and the
    /// cross-validation when one was asked for.
    pub fn report(&self) -> Value {
        let stages: Vec<Value> = self
            .stages
            .iter()
            .map(|s| {
                let r = s.model.report();
                json!({
                    "engine": r.engine.name, "reason": r.engine.reason, "features": r.engine.features,
                    "rows": s.model.train_x().len(), "seconds": s.seconds,
                    "logMarginalLikelihood": r.log_marginal_likelihood,
                    "noiseVariance": s.model.noise().homoscedastic_variance(),
                    "kernel": s.model.kernel().to_spec(),
                    "propagatedRank": s.propagated_rank, "jitter": r.jitter, "warnings": r.warnings,
                    "optimizer": r.optimizer, "crossValidation": s.cross_validation,
                    "bandScale": r.band_scale, "bandFloor": r.band_floor, "selection": s.selection,
                })
            })
            .collect();
        json!({"propagation": self.propagation.name(), "seconds": self.stages.iter().map(|s| s.seconds).sum::<f64>(), "stages": stages})
    }

    /// The cascade file: every stage's model file (likelihood covariance included) and
    /// reference readings. Reloading conditions each stage again with its saved
    /// hyperparameters and likelihood on its saved engine, so predictions are bit-identical.
    pub fn to_json(&self) -> Value {
        let stages: Vec<Value> = self
            .stages
            .iter()
            .map(|s| {
                let mut v = json!({"model": s.model.to_json(), "propagatedRank": s.propagated_rank, "seconds": s.seconds});
                if let Some(r) = &s.reference {
                    v["reference"] = json!({"dims": r.dims(), "data": r.data()});
                }
                if let Some(cv) = &s.cross_validation {
                    v["crossValidation"] = serde_json::to_value(cv).unwrap_or(Value::Null);
                }
                v
            })
            .collect();
        json!({"format": "cascal.cascade", "version": 2, "propagation": self.propagation.name(), "stages": stages})
    }

    /// Reload a cascade file (`cascal.cascade` version 1 or 2): every stage refitted without optimisation.
    pub fn from_json(v: &Value) -> Result<Cascade> {
        let obj =
            v.as_object().ok_or_else(|| Error::field("cascade", "a cascal.cascade object"))?;
        if obj.get("format").and_then(Value::as_str) != Some("cascal.cascade") {
            return Err(Error::field("format", "\"cascal.cascade\""));
        }
        if !matches!(obj.get("version").and_then(Value::as_u64), Some(1 | 2)) {
            return Err(Error::field("version", "1 or 2"));
        }
        let propagation = Propagation::parse(
            obj.get("propagation").and_then(Value::as_str).unwrap_or(""),
            "propagation",
        )?;
        let list = obj
            .get("stages")
            .and_then(Value::as_array)
            .filter(|l| !l.is_empty())
            .ok_or_else(|| Error::field("stages", "a non-empty list of stages"))?;
        let mut stages: Vec<CascadeStage> = Vec::with_capacity(list.len());
        for (k, s) in list.iter().enumerate() {
            let at = format!("stages[{k}]");
            let model = GpModel::from_json(
                s.get("model")
                    .ok_or_else(|| Error::field(format!("{at}.model"), "a cascal.gp model"))?,
            )
            .map_err(|e| e.within(&format!("{at}.model")))?;
            let reference = match (k, s.get("reference")) {
                (0, None) => None,
                (0, Some(_)) => {
                    return Err(Error::field(format!("{at}.reference"), "absent on stage 0"))
                }
                (_, None) => {
                    return Err(Error::field(
                        format!("{at}.reference"),
                        "the reference readings of a later stage",
                    ))
                }
                (_, Some(r)) => {
                    let r = crate::request::points_from_json(r, &format!("{at}.reference"))?;
                    let d = stages[k - 1].model.train_x().dims();
                    if r.dims() != d || r.len() != model.train_x().len() {
                        return Err(Error::shape(
                            format!("{at}.reference"),
                            format!("{} rows × {d} columns", model.train_x().len()),
                            format!("{} × {}", r.len(), r.dims()),
                        ));
                    }
                    Some(r)
                }
            };
            let whole = |key: &str| -> Result<usize> {
                match s.get(key) {
                    None | Some(Value::Null) => Ok(0),
                    Some(v) => v
                        .as_u64()
                        .map(|u| u as usize)
                        .ok_or_else(|| Error::field(format!("{at}.{key}"), "a whole number")),
                }
            };
            let propagated_rank = whole("propagatedRank")?;
            let seconds = s.get("seconds").and_then(Value::as_f64).unwrap_or(0.0);
            let cross_validation = match s.get("crossValidation") {
                None | Some(Value::Null) => None,
                Some(cv) => Some(
                    cross_validation_from_json(cv)
                        .map_err(|e| e.within(&format!("{at}.crossValidation")))?,
                ),
            };
            stages.push(CascadeStage {
                model,
                reference,
                propagated_rank,
                seconds,
                cross_validation,
                selection: None,
            });
        }
        Ok(Cascade { propagation, stages })
    }
}

fn cross_validation_from_json(v: &Value) -> Result<CrossValidation> {
    let get = |k: &str| v.get(k).ok_or_else(|| Error::field(k, "present"));
    let folds =
        get("folds")?.as_u64().ok_or_else(|| Error::field("folds", "a whole number"))? as usize;
    let seed = get("seed")?.as_u64().ok_or_else(|| Error::field("seed", "a whole number"))?;
    let rms = get("rms")?
        .as_f64()
        .filter(|r| r.is_finite())
        .ok_or_else(|| Error::field("rms", "a finite number"))?;
    let fold_rms = crate::request::f64_list(get("foldRms")?, "foldRms")?;
    let block = v.get("block").and_then(Value::as_u64).map(|b| b as usize);
    // files written before band coverage was scored have none: not known, not zero
    let score = |k: &str| v.get(k).and_then(Value::as_f64).unwrap_or(f64::NAN);
    Ok(CrossValidation {
        folds,
        seed,
        block,
        rms,
        fold_rms,
        paired_rms: v.get("pairedRms").and_then(Value::as_f64),
        coverage90: score("coverage90"),
        coverage99: score("coverage99"),
        band_scale: score("bandScale"),
        band_floor: v.get("bandFloor").and_then(Value::as_f64).unwrap_or(0.0),
        calibrated_coverage90: score("calibratedCoverage90"),
        calibrated_coverage99: score("calibratedCoverage99"),
    })
}
