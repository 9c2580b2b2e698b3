//! The 2-D periodic lookup-table cascade of the CPA case (Alternative 2 of thesis §2.5.1 on
//! the §4.5 grids).

use super::PeriodicGridTable;
use crate::cpa::check_stages;
use crate::error::{Error, Result};
use crate::points::Points;
use std::f64::consts::PI;

/// The lookup-table cascade (Alternative 2) on regular grids: stage 0 tabulates the
/// theodolite-minus-PTB correction at the √N2 × √N2 nodes, stage 1 the virtual-target-minus-
/// CPA correction at the √N1 × √N1 nodes; both interpolate bilinearly and periodically.
#[derive(Clone, Debug)]
pub struct CpaLookup {
    pub axis: usize,
    pub stage0: PeriodicGridTable,
    pub stage1: PeriodicGridTable,
}

fn side_of(n: usize, field: &str) -> Result<usize> {
    crate::cpa::square_side(n).ok_or_else(|| Error::field(field, format!("a square grid of readings (got {n} rows)")))
}

impl CpaLookup {
    /// Rows in grid order (φ_z outer), as `simulateCpa` produces them.
    pub fn fit(ptb0: &Points, theodolite0: &[f64], cpa1: &Points, ptb1: &Points, axis: usize) -> Result<CpaLookup> {
        check_stages(ptb0, cpa1, ptb1)?;
        let (s0, s1) = (side_of(ptb0.len(), "stages[0].input")?, side_of(cpa1.len(), "stages[1].input")?);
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

    pub fn predict(&self, cpa: &Points) -> Vec<f64> {
        (0..cpa.len()).map(|i| cpa.row(i)[self.axis] + self.stage1.eval([cpa.row(i)[0], cpa.row(i)[1]])).collect()
    }
}
