//! The 2-D periodic lookup-table cascade of the CPA case (Alternative 2 of thesis §2.5.1 on
//! the §4.5 grids), and its model file `cascal.cpa-lookup`.

use super::{got, open_file, required, PeriodicGridTable, FILE_VERSION};
use crate::cpa::check_stages;
use crate::error::{Error, Result};
use crate::points::Points;
use serde_json::{json, Value};
use std::f64::consts::PI;

/// Format tag of a saved [`CpaLookup`].
pub const CPA_LOOKUP_FORMAT: &str = "cascal.cpa-lookup";

/// The lookup-table cascade (Alternative 2) on regular grids: stage 0 tabulates the
/// theodolite-minus-PTB correction at the √N2 × √N2 nodes, stage 1 the virtual-target-minus-
/// CPA correction at the √N1 × √N1 nodes; both interpolate bilinearly and periodically.
#[derive(Clone, Debug, PartialEq)]
pub struct CpaLookup {
    /// The calibrated axis: 0 = φ_z, 1 = φ_x.
    pub axis: usize,
    /// PTB reading → theodolite-minus-PTB correction.
    pub stage0: PeriodicGridTable,
    /// CPA reading → virtual-target-minus-CPA correction.
    pub stage1: PeriodicGridTable,
}

fn side_of(n: usize, field: &str) -> Result<usize> {
    crate::cpa::square_side(n)
        .ok_or_else(|| Error::field(field, format!("a square grid of readings (got {n} rows)")))
}

impl CpaLookup {
    /// Rows in grid order (φ_z outer), as `simulateCpa` produces them.
    pub fn fit(
        ptb0: &Points,
        theodolite0: &[f64],
        cpa1: &Points,
        ptb1: &Points,
        axis: usize,
    ) -> Result<CpaLookup> {
        check_stages(ptb0, cpa1, ptb1)?;
        let (s0, s1) =
            (side_of(ptb0.len(), "stages[0].input")?, side_of(cpa1.len(), "stages[1].input")?);
        let period = [2.0 * PI, 2.0 * PI];
        let c0: Vec<f64> = (0..ptb0.len()).map(|i| theodolite0[i] - ptb0.row(i)[axis]).collect();
        let stage0 = PeriodicGridTable::new([s0, s0], period, c0, "stages[0]")?;
        let c1: Vec<f64> = (0..cpa1.len())
            .map(|i| {
                let r = ptb1.row(i);
                let target = r[axis] + stage0.eval([r[0], r[1]]);
                target - cpa1.row(i)[axis]
            })
            .collect();
        let stage1 = PeriodicGridTable::new([s1, s1], period, c1, "stages[1]")?;
        Ok(CpaLookup { axis, stage0, stage1 })
    }

    /// Calibrated angle of axis `axis` at CPA readings `cpa` (two columns φ_z, φ_x): the
    /// reading plus the stage-1 correction.
    pub fn predict(&self, cpa: &Points) -> Vec<f64> {
        (0..cpa.len())
            .map(|i| cpa.row(i)[self.axis] + self.stage1.eval([cpa.row(i)[0], cpa.row(i)[1]]))
            .collect()
    }

    /// The model file `{format: "cascal.cpa-lookup", version: 1, axis, stages: [stage0,
    /// stage1]}`, each stage a table `{nodes: [n_z, n_x], period: [p_z, p_x], values}`
    /// (values row-major, φ_z outer).
    pub fn to_json(&self) -> Value {
        json!({"format": CPA_LOOKUP_FORMAT, "version": FILE_VERSION, "axis": self.axis, "stages": [self.stage0.to_json(), self.stage1.to_json()]})
    }

    /// Reload a model file written by [`CpaLookup::to_json`]: format tag and version first,
    /// then every field (errors name it, e.g. `stages[1].values[3]`). The tables hold the
    /// saved values as they are, so predictions are bit-identical.
    pub fn from_json(v: &Value) -> Result<CpaLookup> {
        let obj = open_file(v, CPA_LOOKUP_FORMAT, "cpaLookup")?;
        let a = required(obj, "axis", "", "0 (φ_z) or 1 (φ_x)")?;
        let axis = a.as_u64().filter(|a| *a <= 1).ok_or_else(|| {
            Error::field("axis", format!("0 (φ_z) or 1 (φ_x) (got {})", got(Some(a))))
        })? as usize;
        let list = required(obj, "stages", "", "the two tables [stage0, stage1]")?
            .as_array()
            .ok_or_else(|| {
                Error::field(
                    "stages",
                    format!("the two tables [stage0, stage1] (got {})", got(obj.get("stages"))),
                )
            })?;
        if list.len() != 2 {
            return Err(Error::shape(
                "stages",
                "2 tables [stage0, stage1]",
                format!("{} tables", list.len()),
            ));
        }
        let stage0 = PeriodicGridTable::from_json(&list[0], "stages[0]")?;
        let stage1 = PeriodicGridTable::from_json(&list[1], "stages[1]")?;
        Ok(CpaLookup { axis, stage0, stage1 })
    }
}
