//! The saved model files, read by one loader: a file's `format` says what it holds (a GP, a
//! cascade, or a lookup-table calibration), and each is reloaded to bit-identical predictions.

use crate::cascade::Cascade;
use crate::error::Result;
use crate::export::Source;
use crate::gp::GpModel;
use crate::lookup::{CpaLookup, LookupCascade};
use serde_json::Value;

/// A saved calibration, as its file's `format` says.
#[derive(Clone, Debug)]
pub enum ModelFile {
    /// `cascal.gp` (and its older forms): one GP.
    Gp(Box<GpModel>),
    /// `cascal.cascade`: a cascade of GPs.
    Cascade(Box<Cascade>),
    /// `cascal.lookup-cascade`: 1-D lookup tables (Alternative 2).
    LookupCascade(Box<LookupCascade>),
    /// `cascal.cpa-lookup`: the CPA's 2-D periodic lookup tables.
    CpaLookup(Box<CpaLookup>),
}

impl ModelFile {
    /// Read a model file. A file of no other format is read as a GP model file, whose loader
    /// names the formats it takes.
    pub fn from_json(v: &Value) -> Result<ModelFile> {
        Ok(match v.get("format").and_then(Value::as_str) {
            Some("cascal.cascade") => ModelFile::Cascade(Box::new(Cascade::from_json(v)?)),
            Some("cascal.lookup-cascade") => {
                ModelFile::LookupCascade(Box::new(LookupCascade::from_json(v)?))
            }
            Some("cascal.cpa-lookup") => ModelFile::CpaLookup(Box::new(CpaLookup::from_json(v)?)),
            _ => ModelFile::Gp(Box::new(GpModel::from_json(v)?)),
        })
    }

    /// Read a file that must hold a GP or a cascade (what reports and exports are made of);
    /// any other file is read as a GP model file, whose loader names the formats it takes.
    pub fn gp_or_cascade(v: &Value) -> Result<ModelFile> {
        match v.get("format").and_then(Value::as_str) {
            Some("cascal.cascade") => Ok(ModelFile::Cascade(Box::new(Cascade::from_json(v)?))),
            _ => Ok(ModelFile::Gp(Box::new(GpModel::from_json(v)?))),
        }
    }

    /// The GP or cascade a report or an export is made of (`None` for a lookup table).
    pub fn source(&self) -> Option<Source<'_>> {
        match self {
            ModelFile::Gp(m) => Some(Source::Model(m)),
            ModelFile::Cascade(c) => Some(Source::Cascade(c)),
            ModelFile::LookupCascade(_) | ModelFile::CpaLookup(_) => None,
        }
    }
}
