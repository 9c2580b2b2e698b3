//! Row-major N × D input points.

use crate::error::{Error, Result};

/// N input points of D coordinates each, stored row-major; every value finite.
#[derive(Clone, Debug, PartialEq)]
pub struct Points {
    data: Vec<f64>,
    dims: usize,
}

impl Points {
    /// Row-major `data` with `dims` columns; every value must be finite.
    pub fn new(data: Vec<f64>, dims: usize, field: &str) -> Result<Self> {
        if dims == 0 {
            return Err(Error::field(format!("{field}.dims"), "at least one input dimension"));
        }
        if data.len() % dims != 0 {
            return Err(Error::shape(
                field,
                format!("a multiple of {dims} values (N × {dims}, row-major)"),
                format!("{} values", data.len()),
            ));
        }
        if let Some(i) = data.iter().position(|v| !v.is_finite()) {
            return Err(Error::field(
                format!("{field}[{}][{}]", i / dims, i % dims),
                format!("a finite number (got {})", data[i]),
            ));
        }
        Ok(Points { data, dims })
    }

    /// One point per value (D = 1).
    pub fn from_column(values: Vec<f64>, field: &str) -> Result<Self> {
        Points::new(values, 1, field)
    }

    /// From rows of equal length.
    pub fn from_rows(rows: &[Vec<f64>], field: &str) -> Result<Self> {
        let dims = rows.first().map_or(1, |r| r.len());
        let mut data = Vec::with_capacity(rows.len() * dims);
        for (i, r) in rows.iter().enumerate() {
            if r.len() != dims {
                return Err(Error::shape(
                    format!("{field}[{i}]"),
                    format!("{dims} values like row 0"),
                    format!("{}", r.len()),
                ));
            }
            data.extend_from_slice(r);
        }
        Points::new(data, dims, field)
    }

    /// Number of points N.
    #[inline]
    pub fn len(&self) -> usize {
        self.data.len() / self.dims
    }
    /// Whether there are no points.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }
    /// Input dimension D.
    #[inline]
    pub fn dims(&self) -> usize {
        self.dims
    }
    /// Query points `xq` for a model trained on `self`: an error unless they have as many
    /// columns.
    pub fn check_query(&self, xq: &Points) -> crate::error::Result<()> {
        if xq.dims() != self.dims {
            return Err(crate::error::Error::shape(
                "xq",
                format!("{} columns like the training inputs", self.dims),
                format!("{} columns", xq.dims()),
            ));
        }
        Ok(())
    }
    /// Point `i` (its D coordinates).
    #[inline]
    pub fn row(&self, i: usize) -> &[f64] {
        &self.data[i * self.dims..(i + 1) * self.dims]
    }
    /// All values, row-major (N · D).
    pub fn data(&self) -> &[f64] {
        &self.data
    }
    /// Coordinate `d` of every point, as a new vector.
    pub fn column(&self, d: usize) -> Vec<f64> {
        (0..self.len()).map(|i| self.data[i * self.dims + d]).collect()
    }
    /// The points `rows` (indices into these, in that order), as new points: a
    /// cross-validation fold, an optimiser's subset.
    pub fn rows(&self, rows: &[usize]) -> Points {
        let data = rows.iter().flat_map(|&r| self.row(r).iter().copied()).collect();
        Points { data, dims: self.dims }
    }
}
