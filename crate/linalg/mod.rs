//! Dense linear-algebra helpers over faer: Cholesky with reported jitter escalation, and the
//! few solves the GP needs.

use crate::error::{Error, Result};
use faer::{Mat, MatRef, Par};

/// How much jitter may be added to a diagonal before giving up.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct JitterPolicy {
    /// First jitter tried, relative to the mean of the diagonal.
    pub initial_relative: f64,
    /// Factor between attempts.
    pub growth: f64,
    /// Largest jitter tried, relative to the mean of the diagonal.
    pub max_relative: f64,
}

impl Default for JitterPolicy {
    fn default() -> Self {
        // 1e-10·mean(diag), ×10 per attempt, up to 1e-4·mean(diag) (7 attempts): large enough
        // to rescue duplicate inputs, small enough never to be mistaken for modelled noise.
        JitterPolicy { initial_relative: 1e-10, growth: 10.0, max_relative: 1e-4 }
    }
}

/// A Cholesky factor L (lower) of A + jitter·I.
#[derive(Clone, Debug)]
pub struct Cholesky {
    /// L in the lower triangle, zeros above.
    factor: Mat<f64>,
    /// Absolute jitter that was added to the diagonal (0 when none was needed).
    pub jitter: f64,
}

impl Cholesky {
    /// Factor `a` (symmetric; the lower triangle is read), escalating jitter per `policy`.
    /// `what` names the matrix in the error.
    pub fn new(a: MatRef<'_, f64>, policy: JitterPolicy, what: &str) -> Result<Self> {
        let n = a.nrows();
        Self::factor_with(Mat::zeros(n, n), |m| m.copy_from(a), policy, what)
    }

    /// [`new`](Self::new) for the square matrix A that `fill` writes into `storage` (its
    /// lower triangle is read), factorised there: given the storage of an earlier factor of
    /// the same size ([`into_storage`](Self::into_storage)), no n × n allocation. The
    /// factorisation overwrites A, so `fill` is called again before each jitter attempt.
    pub fn factor_with(
        mut storage: Mat<f64>,
        mut fill: impl FnMut(&mut Mat<f64>),
        policy: JitterPolicy,
        what: &str,
    ) -> Result<Self> {
        use faer::linalg::cholesky::llt::factor::{
            cholesky_in_place, cholesky_in_place_scratch, LltRegularization,
        };
        fill(&mut storage);
        let n = storage.nrows();
        let diagonal: Vec<f64> = (0..n).map(|i| storage[(i, i)]).collect();
        if let Some(bad) = diagonal.iter().position(|d| !d.is_finite()) {
            return Err(Error::Numerical {
                what: format!("{what} has a non-finite diagonal entry at {bad}"),
            });
        }
        let mut buffer = faer::dyn_stack::MemBuffer::new(cholesky_in_place_scratch::<f64>(
            n,
            Par::Seq,
            Default::default(),
        ));
        let mut factorised = |a: &mut Mat<f64>| {
            cholesky_in_place(
                a.as_mut(),
                LltRegularization::default(),
                Par::Seq,
                faer::dyn_stack::MemStack::new(&mut buffer),
                Default::default(),
            )
            .is_ok()
                && (0..n).all(|i| a[(i, i)].is_finite() && a[(i, i)] > 0.0)
        };
        let mean_diag =
            if n == 0 { 1.0 } else { diagonal.iter().map(|d| d.abs()).sum::<f64>() / n as f64 };
        let scale = if mean_diag > 0.0 { mean_diag } else { 1.0 };
        let mut jitter = 0.0;
        let mut rel = policy.initial_relative;
        loop {
            if factorised(&mut storage) {
                // faer leaves scratch in the strict upper triangle
                for j in 1..n {
                    for i in 0..j {
                        storage[(i, j)] = 0.0;
                    }
                }
                return Ok(Cholesky { factor: storage, jitter });
            }
            if rel > policy.max_relative * (1.0 + 1e-12) {
                return Err(Error::NotPositiveDefinite {
                    what: what.to_string(),
                    max_jitter: policy.max_relative * scale,
                });
            }
            jitter = rel * scale;
            fill(&mut storage);
            for (i, d) in diagonal.iter().enumerate() {
                storage[(i, i)] = d + jitter;
            }
            rel *= policy.growth;
        }
    }

    /// The factor's storage back, for the next [`factor_with`](Self::factor_with) of the same
    /// size.
    pub fn into_storage(self) -> Mat<f64> {
        self.factor
    }

    /// The lower-triangular factor L.
    pub fn l(&self) -> MatRef<'_, f64> {
        self.factor.as_ref()
    }

    /// log|A| = 2 Σ log L_ii.
    pub fn log_det(&self) -> f64 {
        let l = self.l();
        2.0 * (0..l.nrows()).map(|i| l[(i, i)].ln()).sum::<f64>()
    }

    /// A⁻¹ b.
    pub fn solve_vec(&self, b: &[f64]) -> Vec<f64> {
        let mut m = Mat::from_fn(b.len(), 1, |i, _| b[i]);
        faer::linalg::cholesky::llt::solve::solve_in_place(
            self.l(),
            m.as_mut(),
            Par::Seq,
            faer::dyn_stack::MemStack::new(&mut []),
        );
        (0..b.len()).map(|i| m[(i, 0)]).collect()
    }

    /// L⁻¹ B, in place.
    pub fn solve_lower_in_place(&self, b: &mut Mat<f64>) {
        self.l().solve_lower_triangular_in_place(b.as_mut());
    }

    /// The lower triangle of A⁻¹ into `out` (n × n; its strict upper triangle is left as it
    /// was), with `buffer` as scratch (grown when too small).
    pub fn inverse_lower_into(&self, out: &mut Mat<f64>, buffer: &mut faer::dyn_stack::MemBuffer) {
        use faer::linalg::cholesky::llt::inverse::{inverse, inverse_scratch};
        let n = self.factor.nrows();
        // bytes for the scratch at any alignment of the buffer
        let need = inverse_scratch::<f64>(n, Par::Seq).unaligned_bytes_required();
        if buffer.len() < need {
            *buffer = faer::dyn_stack::MemBuffer::new(faer::dyn_stack::StackReq::new::<u8>(need));
        }
        inverse(out.as_mut(), self.l(), Par::Seq, faer::dyn_stack::MemStack::new(buffer));
    }

    /// A⁻¹ (symmetric), from the factor.
    pub fn inverse(&self) -> Mat<f64> {
        let n = self.factor.nrows();
        let mut out = Mat::zeros(n, n);
        self.inverse_lower_into(
            &mut out,
            &mut faer::dyn_stack::MemBuffer::new(faer::dyn_stack::StackReq::EMPTY),
        );
        for j in 1..n {
            for i in 0..j {
                out[(i, j)] = out[(j, i)];
            }
        }
        out
    }
}

/// Dense-memory budget per request: 1 GB in wasm (a 32-bit address space of at most 4 GB),
/// 8 GB natively.
pub const DENSE_BUDGET_BYTES: u64 = if cfg!(target_arch = "wasm32") { 1 << 30 } else { 8 << 30 };

static DENSE_BUDGET: std::sync::atomic::AtomicU64 =
    std::sync::atomic::AtomicU64::new(DENSE_BUDGET_BYTES);

/// The dense-memory budget in force (default [`DENSE_BUDGET_BYTES`]).
pub fn dense_budget() -> u64 {
    DENSE_BUDGET.load(std::sync::atomic::Ordering::Relaxed)
}

/// Change the dense-memory budget for the whole process (e.g. a fuzzer or an embedding with
/// less memory than the default assumes); returns the previous one. 0 restores the default.
pub fn set_dense_budget(bytes: u64) -> u64 {
    let b = if bytes == 0 { DENSE_BUDGET_BYTES } else { bytes };
    DENSE_BUDGET.swap(b, std::sync::atomic::Ordering::Relaxed)
}

/// Fail fast, naming the size, when `copies` dense `rows × cols` f64 matrices would exceed
/// the budget: a clear error instead of an allocation failure that aborts the process (or
/// poisons the wasm instance).
pub fn check_dense(what: &str, rows: usize, cols: usize, copies: usize) -> Result<()> {
    let bytes = (rows as u128) * (cols as u128) * (copies as u128) * 8;
    let budget = dense_budget();
    if bytes > budget as u128 {
        return Err(Error::TooLarge {
            what: format!("{what} ({rows} × {cols}, {copies} dense copies)"),
            bytes: bytes.min(u64::MAX as u128) as u64,
            budget,
        });
    }
    Ok(())
}

/// Partial pivoted Cholesky of a PSD matrix A (n × n) known only by its diagonal and its
/// columns on demand: L (n × r) with A ≈ L Lᵀ, greedily pivoting on the largest remaining
/// variance (Harbrecht, Peters & Schneider 2012). Stops when every remaining diagonal entry of
/// A − L Lᵀ is ≤ `rel_tol` times the largest diagonal entry of A (that residual is PSD, so
/// its entries are bounded by its diagonal); `None` when that takes more than `max_rank`
/// columns. Costs `rank` column evaluations and O(n rank²).
pub fn pivoted_cholesky(
    diagonal: Vec<f64>,
    mut column: impl FnMut(usize) -> Result<Vec<f64>>,
    rel_tol: f64,
    max_rank: usize,
) -> Result<Option<Mat<f64>>> {
    let n = diagonal.len();
    let mut d = diagonal;
    let largest = d.iter().copied().fold(0.0, f64::max);
    let mut cols: Vec<Vec<f64>> = Vec::new();
    loop {
        let (p, dp) = d.iter().copied().enumerate().fold((0, f64::NEG_INFINITY), |b, (i, v)| {
            if v > b.1 {
                (i, v)
            } else {
                b
            }
        });
        if n == 0 || !(dp > rel_tol * largest) {
            break;
        }
        if cols.len() == max_rank {
            return Ok(None);
        }
        let mut c = column(p)?;
        for l in &cols {
            let lp = l[p];
            for (x, y) in c.iter_mut().zip(l) {
                *x -= lp * y;
            }
        }
        let s = dp.sqrt();
        for (i, x) in c.iter_mut().enumerate() {
            *x /= s;
            d[i] -= *x * *x;
        }
        d[p] = 0.0;
        cols.push(c);
    }
    Ok(Some(Mat::from_fn(n, cols.len(), |i, j| cols[j][i])))
}
