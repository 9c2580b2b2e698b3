//! The lookup-table form of a correction (`kind: "table"`, see the module docs of
//! [`crate::export`]): a regular grid of f̂ − m interpolated linearly, by a cubic spline or
//! bilinearly, its resolution given or refined until the stated deviation bound is met.

use super::{
    compare, grid, Correction, CorrectionMean, Deviation, DomainDim, ExportOptions, Interp, Source,
    CHECK_FACTOR, CORRECTION_FORMAT, CORRECTION_VERSION, MAX_POINTS_1D, MAX_POINTS_2D,
    MAX_POINTS_CUBIC,
};
use crate::error::{Error, Result};
use crate::lookup::{Interpolation, Table};
use serde::{Deserialize, Serialize};

/// Per-interval cubic coefficients of a 1-D cubic table: on interval i,
/// v_i + b_i t + c_i t² + d_i t³ with t = x − node_i (input units).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CubicCoefficients {
    /// b_i.
    pub b: Vec<f64>,
    /// c_i.
    pub c: Vec<f64>,
    /// d_i.
    pub d: Vec<f64>,
}

/// A regular grid of correction values f̂ − m.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct GridTable {
    /// Nodes per dimension.
    pub nodes: Vec<usize>,
    /// Position of node 0 per dimension.
    pub start: Vec<f64>,
    /// Node spacing per dimension: node i sits at start + i·step (periodic: step = period /
    /// nodes, and node `nodes` is node 0 again; otherwise step = (hi − lo)/(nodes − 1)).
    pub step: Vec<f64>,
    /// Whether the dimension wraps (else inputs are clamped into [start, start + (nodes−1)·step]).
    pub periodic: Vec<bool>,
    /// Values, row-major (dimension 0 outer).
    pub values: Vec<f64>,
    /// The spline's coefficients (cubic tables; one per interval: nodes − 1, or nodes when
    /// periodic, the last interval closing the period).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cubic: Option<CubicCoefficients>,
}

impl GridTable {
    /// Cell index, the next node and the fraction in [0, 1] of input `x` along dimension `d`.
    fn locate(&self, d: usize, x: f64) -> (usize, usize, f64) {
        let n = self.nodes[d];
        let u = (x - self.start[d]) / self.step[d];
        if self.periodic[d] {
            let u = u.rem_euclid(n as f64);
            let i = (u.floor() as usize).min(n - 1);
            (i, (i + 1) % n, u - i as f64)
        } else {
            let u = u.clamp(0.0, (n - 1) as f64);
            let i = (u.floor() as usize).min(n - 2);
            (i, i + 1, u - i as f64)
        }
    }

    /// The interpolated correction at `x` (NaN for an inconsistent table).
    pub fn eval(&self, x: &[f64]) -> f64 {
        let dims = self.nodes.len();
        let ok = (1..=2).contains(&dims)
            && x.len() == dims
            && self.start.len() == dims
            && self.step.len() == dims
            && self.periodic.len() == dims
            && self.nodes.iter().all(|&n| n >= 2)
            && self.values.len() == self.nodes.iter().product::<usize>();
        if !ok {
            return f64::NAN;
        }
        if dims == 1 {
            let (i, j, s) = self.locate(0, x[0]);
            let v = &self.values;
            match &self.cubic {
                Some(c) => {
                    let (Some(b), Some(cc), Some(d)) = (c.b.get(i), c.c.get(i), c.d.get(i)) else {
                        return f64::NAN;
                    };
                    let t = s * self.step[0];
                    v[i] + t * (b + t * (cc + t * d))
                }
                None => v[i] + s * (v[j] - v[i]),
            }
        } else {
            let (i0, i1, s) = self.locate(0, x[0]);
            let (j0, j1, t) = self.locate(1, x[1]);
            let n1 = self.nodes[1];
            let v = |a: usize, b: usize| self.values[a * n1 + b];
            (1.0 - s) * ((1.0 - t) * v(i0, j0) + t * v(i0, j1))
                + s * ((1.0 - t) * v(i1, j0) + t * v(i1, j1))
        }
    }
}

pub(super) fn table(
    source: Source<'_>,
    domain: &[DomainDim],
    options: &ExportOptions,
) -> Result<Correction> {
    let dims = domain.len();
    if dims > 2 {
        return Err(Error::field(
            "kind",
            format!("\"trig\" for a model of {dims} input dimensions (tables are 1-D or 2-D)"),
        ));
    }
    let interp =
        options.interpolation.unwrap_or(if dims == 1 { Interp::Cubic } else { Interp::Bilinear });
    match (interp, dims) {
        (Interp::Bilinear, 1) => {
            return Err(Error::field(
                "interpolation",
                "\"linear\" or \"cubic\" for a 1-D table (bilinear is 2-D)",
            ))
        }
        (Interp::Linear | Interp::Cubic, 2) => {
            return Err(Error::field(
                "interpolation",
                "\"bilinear\" for a 2-D table (linear and cubic are 1-D)",
            ))
        }
        _ => {}
    }
    let cap = match (interp, dims) {
        (Interp::Cubic, _) => MAX_POINTS_CUBIC,
        (_, 1) => MAX_POINTS_1D,
        _ => MAX_POINTS_2D,
    };
    let min_nodes = if interp == Interp::Cubic { 4 } else { 2 };
    let build = |n: &[usize]| table_at(source, domain, interp, n);
    if let Some(p) = &options.points {
        let n = match p.len() {
            1 => vec![p[0]; dims],
            l if l == dims => p.clone(),
            l => {
                return Err(Error::shape(
                    "points",
                    if dims == 1 {
                        "one node count".to_string()
                    } else {
                        format!("one node count, or {dims} (one per input)")
                    },
                    l.to_string(),
                ))
            }
        };
        for (d, &k) in n.iter().enumerate() {
            if k < min_nodes || k > cap {
                return Err(Error::field(
                    if p.len() == 1 { "points".to_string() } else { format!("points[{d}]") },
                    format!("{min_nodes}..={cap} nodes for a {} table (got {k})", interp.name()),
                ));
            }
        }
        return build(&n);
    }
    let Some(target) = options.max_deviation else {
        return build(&vec![if dims == 1 { 256 } else { 64 }; dims]);
    };
    let order = if interp == Interp::Cubic { 4.0 } else { 2.0 };
    let mut n = vec![if dims == 1 { 16 } else { 12 }; dims];
    let mut last = None;
    for _ in 0..40 {
        let c = build(&n)?;
        let bound = c.max_deviation.bound;
        if bound <= target {
            let mut c = c;
            c.max_deviation.stated = Some(target);
            return Ok(c);
        }
        if n.iter().all(|&k| k >= cap) {
            last = Some(bound);
            break;
        }
        let grow = (bound / target).powf(1.0 / order) * 1.1;
        n = n.iter().map(|&k| ((k as f64 * grow).ceil() as usize).max(k + 1).min(cap)).collect();
    }
    Err(Error::field(
        "maxDeviation",
        format!(
            "a deviation a {} table of at most {cap} nodes per dimension can meet (it reaches {:.3e}, asked {target:.3e}); ask for more, use kind \"trig\" or cubic interpolation",
            interp.name(),
            last.unwrap_or(f64::NAN)
        ),
    ))
}

/// A table of `n` nodes per dimension, with its deviation measured on the check grid.
fn table_at(
    source: Source<'_>,
    domain: &[DomainDim],
    interp: Interp,
    n: &[usize],
) -> Result<Correction> {
    let model = source.model();
    let dims = n.len();
    let check_n: Vec<usize> = domain
        .iter()
        .zip(n)
        .map(|(d, &k)| if d.periodic { k * CHECK_FACTOR } else { (k - 1) * CHECK_FACTOR + 1 })
        .collect();
    let (g, _) = grid(domain, &check_n)?;
    let h = source.correction(&g)?;
    if let Some(i) = h.iter().position(|v| !v.is_finite()) {
        return Err(Error::Numerical { what: format!("the model's mean at {:?}", g.row(i)) });
    }
    // nodes are every CHECK_FACTOR-th check point
    let node_index = |idx: &[usize]| -> usize {
        let mut flat = 0;
        for d in 0..dims {
            flat = flat * check_n[d] + idx[d] * CHECK_FACTOR;
        }
        flat
    };
    let values: Vec<f64> = if dims == 1 {
        (0..n[0]).map(|i| h[node_index(&[i])]).collect()
    } else {
        (0..n[0])
            .flat_map(|i| (0..n[1]).map(move |j| (i, j)))
            .map(|(i, j)| h[node_index(&[i, j])])
            .collect()
    };
    let step: Vec<f64> = domain
        .iter()
        .zip(n)
        .map(|(d, &k)| (d.hi - d.lo) / if d.periodic { k } else { k - 1 } as f64)
        .collect();
    let cubic = if interp == Interp::Cubic {
        let d = domain[0];
        let k = n[0];
        let (xs, ys): (Vec<f64>, Vec<f64>) = if d.periodic {
            // the node after the last is node 0 one period on
            let mut xs: Vec<f64> = (0..k).map(|i| d.lo + i as f64 * step[0]).collect();
            xs.push(d.hi);
            let mut ys = values.clone();
            ys.push(values[0]);
            (xs, ys)
        } else {
            ((0..k).map(|i| d.lo + i as f64 * step[0]).collect(), values.clone())
        };
        let t = Table::new(&xs, &ys, Interpolation::Cubic, "table")?;
        let (b, c, dd) = t.coefficients();
        Some(CubicCoefficients { b: b.to_vec(), c: c.to_vec(), d: dd.to_vec() })
    } else {
        None
    };
    let table = GridTable {
        nodes: n.to_vec(),
        start: domain.iter().map(|d| d.lo).collect(),
        step,
        periodic: domain.iter().map(|d| d.periodic).collect(),
        values,
        cubic,
    };
    let got: Vec<f64> = (0..g.len()).map(|i| table.eval(g.row(i))).collect();
    let (worst, at, range) = compare(&got, &h);
    // curvature of the gaps between check points
    let e: Vec<f64> = got.iter().zip(&h).map(|(a, b)| a - b).collect();
    let curved = if interp == Interp::Cubic { &e } else { &h };
    let gap: f64 = (0..dims)
        .map(|d| 2.0 * max_second_difference(curved, &check_n, d, domain[d].periodic) / 8.0)
        .sum();
    let scale = if range > 0.0 { range } else { f64::MIN_POSITIVE };
    Ok(Correction {
        format: CORRECTION_FORMAT.into(),
        version: CORRECTION_VERSION,
        kind: "table".into(),
        input_dims: dims,
        input_names: None,
        mean: CorrectionMean::of(model.mean()),
        terms: None,
        table: Some(table),
        interpolation: interp.name().into(),
        domain: domain.to_vec(),
        max_deviation: Deviation {
            stated: None,
            measured: worst,
            bound: worst + gap,
            relative: worst / scale,
            range,
            at: g.row(at).to_vec(),
            check_points: g.len(),
        },
        band99_max: 0.0,
        band99_at: vec![],
        band_check_points: 0,
        source: source.info(),
    })
}

/// Largest |v[i−1] − 2 v[i] + v[i+1]| along dimension `d` of a row-major grid of shape `n`
/// (wrapping when `periodic`).
fn max_second_difference(v: &[f64], n: &[usize], d: usize, periodic: bool) -> f64 {
    let stride: usize = n[d + 1..].iter().product();
    let len = n[d];
    let mut worst: f64 = 0.0;
    for flat in 0..v.len() {
        let i = (flat / stride) % len;
        let base = flat - i * stride;
        let at = |k: usize| v[base + k * stride];
        let (prev, next) = if periodic {
            ((i + len - 1) % len, (i + 1) % len)
        } else if i == 0 || i + 1 == len {
            continue;
        } else {
            (i - 1, i + 1)
        };
        worst = worst.max((at(prev) - 2.0 * at(i) + at(next)).abs());
    }
    worst
}
