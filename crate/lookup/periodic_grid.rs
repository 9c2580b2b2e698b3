//! A 2-D periodic lookup table with bilinear interpolation: the lookup-table baseline
//! (Alternative 2 of thesis §2.5.1) for the 2-DOF CPA case, where both stages are measured on
//! regular grids over [0, p_z) × [0, p_x).
//!
//! The table is indexed by the nominal grid node (the commanded position of the measurement),
//! as a calibration table on a test bench is: node (i, j) sits at (i·p_z/n_z, j·p_x/n_x) and
//! holds the correction measured there. A query at a reading q interpolates bilinearly between
//! the four surrounding nodes, wrapping around both periods. That the sensor's reading of a node
//! differs from the node by its own error (here ≈ 0.1 cell) is part of what a table gets wrong.

use super::{got, required};
use crate::error::{Error, Result};
use serde_json::{json, Value};

/// Values on a regular periodic grid, interpolated bilinearly (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct PeriodicGridTable {
    nodes: [usize; 2],
    period: [f64; 2],
    /// values[i * nodes[1] + j]: node (i, j), first index along dimension 0.
    values: Vec<f64>,
}

impl PeriodicGridTable {
    /// A table of `values` on an `nodes[0] × nodes[1]` grid (row-major, dimension 0 outer).
    pub fn new(
        nodes: [usize; 2],
        period: [f64; 2],
        values: Vec<f64>,
        field: &str,
    ) -> Result<PeriodicGridTable> {
        if nodes[0] < 2 || nodes[1] < 2 {
            return Err(Error::field(
                format!("{field}.nodes"),
                format!("at least 2 nodes per dimension (got {} × {})", nodes[0], nodes[1]),
            ));
        }
        if !period.iter().all(|p| p.is_finite() && *p > 0.0) {
            return Err(Error::field(format!("{field}.period"), "two positive finite periods"));
        }
        if values.len() != nodes[0] * nodes[1] {
            return Err(Error::shape(
                format!("{field}.values"),
                format!("{} values ({} × {} nodes)", nodes[0] * nodes[1], nodes[0], nodes[1]),
                values.len().to_string(),
            ));
        }
        if let Some(i) = values.iter().position(|v| !v.is_finite()) {
            return Err(Error::field(format!("{field}.values[{i}]"), "a finite number"));
        }
        Ok(PeriodicGridTable { nodes, period, values })
    }

    /// Nodes per dimension.
    pub fn nodes(&self) -> [usize; 2] {
        self.nodes
    }

    /// The period of each dimension.
    pub fn period(&self) -> [f64; 2] {
        self.period
    }

    /// The node values, row-major (dimension 0 outer).
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// `{nodes: [n0, n1], period: [p0, p1], values}` (values row-major, dimension 0 outer).
    pub fn to_json(&self) -> Value {
        json!({"nodes": self.nodes, "period": self.period, "values": self.values})
    }

    /// Read what [`PeriodicGridTable::to_json`] wrote; `at` is the table's path in the file
    /// and prefixes every error (`stages[1].values[3]`).
    pub fn from_json(v: &Value, at: &str) -> Result<PeriodicGridTable> {
        let o = v.as_object().ok_or_else(|| {
            Error::field(at, format!("a table {{nodes, period, values}} (got {})", got(Some(v))))
        })?;
        let pair = |key: &str, expected: &str| -> Result<&Vec<Value>> {
            let f = format!("{at}.{key}");
            let a = required(o, key, at, expected)?
                .as_array()
                .ok_or_else(|| Error::field(&f, format!("{expected} (got {})", got(o.get(key)))))?;
            if a.len() != 2 {
                return Err(Error::shape(
                    &f,
                    format!("{expected} (2 values)"),
                    format!("{} values", a.len()),
                ));
            }
            Ok(a)
        };
        let mut nodes = [0usize; 2];
        for (d, n) in pair("nodes", "two node counts [n0, n1]")?.iter().enumerate() {
            let count = n.as_u64().filter(|c| *c >= 2 && *c <= u32::MAX as u64);
            nodes[d] = count.ok_or_else(|| {
                Error::field(
                    format!("{at}.nodes[{d}]"),
                    format!("a whole number of nodes ≥ 2 (got {})", got(Some(n))),
                )
            })? as usize;
        }
        let mut period = [0.0; 2];
        for (d, p) in pair("period", "two periods [p0, p1]")?.iter().enumerate() {
            period[d] = p.as_f64().filter(|p| p.is_finite() && *p > 0.0).ok_or_else(|| {
                Error::field(
                    format!("{at}.period[{d}]"),
                    format!("a positive finite period (got {})", got(Some(p))),
                )
            })?;
        }
        let vf = format!("{at}.values");
        let values =
            crate::request::f64_list(required(o, "values", at, "a list of node values")?, &vf)?;
        // checked: on wasm32 a usize is 32 bits, so n0 · n1 may not fit.
        if nodes[0].checked_mul(nodes[1]) != Some(values.len()) {
            return Err(Error::shape(
                vf,
                format!(
                    "{} values ({} × {} nodes, row-major)",
                    nodes[0] as u64 * nodes[1] as u64,
                    nodes[0],
                    nodes[1]
                ),
                format!("{} values", values.len()),
            ));
        }
        PeriodicGridTable::new(nodes, period, values, at)
    }

    /// Position of node (i, j).
    pub fn node(&self, i: usize, j: usize) -> [f64; 2] {
        [
            i as f64 * self.period[0] / self.nodes[0] as f64,
            j as f64 * self.period[1] / self.nodes[1] as f64,
        ]
    }

    /// Bilinear, periodic interpolation at `q` (any real coordinates).
    pub fn eval(&self, q: [f64; 2]) -> f64 {
        let mut idx = [[0usize; 2]; 2];
        let mut frac = [0.0; 2];
        for d in 0..2 {
            let n = self.nodes[d];
            let u = (q[d] / self.period[d] * n as f64).rem_euclid(n as f64);
            let i0 = (u.floor() as usize).min(n - 1);
            frac[d] = u - i0 as f64;
            idx[d] = [i0, (i0 + 1) % n];
        }
        let v = |a: usize, b: usize| self.values[idx[0][a] * self.nodes[1] + idx[1][b]];
        let (s, t) = (frac[0], frac[1]);
        (1.0 - s) * ((1.0 - t) * v(0, 0) + t * v(0, 1)) + s * ((1.0 - t) * v(1, 0) + t * v(1, 1))
    }
}
