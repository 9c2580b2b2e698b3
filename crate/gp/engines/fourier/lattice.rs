//! Integer frequency lattice of a Fourier basis: fast features, Gram matrices and predictions.
//!
//! When every period acting on input dimension d divides one base period P_d (the thesis's
//! k_H(φ_i; 2π/n)·k_L(φ; 2π): P = 2π), every feature frequency is f = k ∘ b with an integer
//! vector k and b_d = 1/P_d, so each column is Re(α_c e^{i2π (k_c∘b)·x}) with α = 1 (cos) or
//! −i (sin). Products of two columns are again lattice exponentials at k_a ± k_b, which gives:
//! - features from per-dimension tables e^{i2π k b_d x_d} (a handful of sin/cos per point
//!   instead of one per column);
//! - ΦᵀΦ from the structure function S(g) = Σ_n e^{i2π (g∘b)·x_n} on the box |g| ≤ 2K,
//!   O(N · box) by one matmul of tables, instead of O(N M²);
//! - any quadratic form ψ(x)ᵀ W ψ(x) (the predictive variance) or linear form wᵀψ(x) (the
//!   mean) as a trigonometric polynomial with O(box) coefficients, evaluated at Q points by
//!   one matmul of tables, O(Q · box) instead of O(Q M²).
//!
//! Every sum is the same sum in another order; nothing is approximated.
//!
//! Coefficient boxes store the last dimension's non-negative half only: the functions are
//! real, so a coefficient c_g and its mirror c_{−g} combine into Re(c_g e^{iG}) + Re(c_{−g}
//! e^{−iG}) = Re((c_g + conj c_{−g}) e^{iG}).

use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, Par};
use std::f64::consts::PI;

/// Largest coefficient box (complex entries) the lattice path builds; beyond it (many input
/// dimensions with high orders) the direct path is cheaper.
const MAX_BOX: usize = 4_000_000;
/// Rows processed per block (bounds the table memory to ROW_BLOCK × box).
const ROW_BLOCK: usize = 512;
/// Exact sin/cos every this many orders; the recurrence in between loses < 1e-15 per step.
const RESYNC: usize = 16;

/// The lattice of one basis: base frequencies and each column's integer vector and kind.
#[derive(Clone, Debug)]
pub(crate) struct Lattice {
    /// Base frequency b_d (cycles per input unit) per input dimension.
    base: Vec<f64>,
    /// Integer frequency vector per column.
    k: Vec<Vec<i64>>,
    /// Whether each column is the sin (else cos) of its frequency.
    sin: Vec<bool>,
    /// Largest |k_d| over the columns, per dimension.
    kmax: Vec<usize>,
}

/// Complex numbers as (re, im) pairs: faer's matmul is used on the real and imaginary parts.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct C {
    re: f64,
    im: f64,
}

impl C {
    fn mul(self, o: C) -> C {
        C { re: self.re * o.re - self.im * o.im, im: self.re * o.im + self.im * o.re }
    }
    fn conj(self) -> C {
        C { re: self.re, im: -self.im }
    }
    fn scale(self, s: f64) -> C {
        C { re: self.re * s, im: self.im * s }
    }
}

/// α of a column: φ = Re(α e^{iA}), 1 for cos, −i for sin.
fn alpha(sin: bool) -> C {
    if sin {
        C { re: 0.0, im: -1.0 }
    } else {
        C { re: 1.0, im: 0.0 }
    }
}

/// Index layout of a coefficient box: dims before the last span [−s_d, s_d], the last [0, s_D].
#[derive(Clone, Debug)]
struct BoxShape {
    span: Vec<usize>,
}

impl BoxShape {
    /// Entries over the leading dimensions (rows of the box as a matrix).
    fn lead(&self) -> usize {
        self.span[..self.span.len() - 1].iter().map(|s| 2 * s + 1).product()
    }
    /// Entries of the last (half) dimension (columns of the box as a matrix).
    fn last(&self) -> usize {
        self.span[self.span.len() - 1] + 1
    }
    fn size(&self) -> usize {
        self.lead() * self.last()
    }
    /// (row, column) of σ·g (σ = ±1), or None if it lies outside the box; σ·g_D must be ≥ 0.
    fn index(&self, g: &[i64], sign: i64) -> Option<(usize, usize)> {
        let d = self.span.len();
        let mut row = 0usize;
        for (q, &s) in self.span[..d - 1].iter().enumerate() {
            let v = sign * g[q] + s as i64;
            if v < 0 || v > 2 * s as i64 {
                return None;
            }
            row = row * (2 * s + 1) + v as usize;
        }
        let last = sign * g[d - 1];
        (last >= 0 && last <= self.span[d - 1] as i64).then_some((row, last as usize))
    }
}

/// A complex coefficient box as two real lead × last matrices.
#[derive(Clone, Debug)]
pub(crate) struct CoefficientBox {
    shape: BoxShape,
    re: Mat<f64>,
    im: Mat<f64>,
}

impl CoefficientBox {
    fn zeros(shape: BoxShape) -> CoefficientBox {
        let (r, c) = (shape.lead(), shape.last());
        CoefficientBox { shape, re: Mat::zeros(r, c), im: Mat::zeros(r, c) }
    }
    /// Add c·e^{iG} (a real function's term); g outside the half box is mirrored.
    fn add(&mut self, g: &[i64], c: C) {
        let (sign, c) = if g[g.len() - 1] < 0 { (-1, c.conj()) } else { (1, c) };
        let (r, col) = self.shape.index(g, sign).expect("the box covers every k_a ± k_b");
        self.re[(r, col)] += c.re;
        self.im[(r, col)] += c.im;
    }
    /// S(g) for any g in the full box (S(−g) = conj S(g): the structure function of real points).
    fn get(&self, g: &[i64]) -> C {
        let sign = if g[g.len() - 1] < 0 { -1 } else { 1 };
        let (r, c) = self.shape.index(g, sign).expect("the box covers every k_a ± k_b");
        let v = C { re: self.re[(r, c)], im: self.im[(r, c)] };
        if sign < 0 {
            v.conj()
        } else {
            v
        }
    }
}

/// e^{i2π k b x} for k = −s..=s (full) or 0..=s (half), by exact sin/cos every RESYNC orders.
fn table(b: f64, x: f64, s: usize, half: bool, out: &mut Vec<C>) {
    out.clear();
    let w = 2.0 * PI * b * x;
    let (s1, c1) = w.sin_cos();
    let step = C { re: c1, im: s1 };
    let mut pos = Vec::with_capacity(s + 1);
    let mut cur = C { re: 1.0, im: 0.0 };
    for k in 0..=s {
        if k % RESYNC == 0 {
            let (sk, ck) = (k as f64 * w).sin_cos();
            cur = C { re: ck, im: sk };
        }
        pos.push(cur);
        cur = cur.mul(step);
    }
    if !half {
        out.extend(pos[1..].iter().rev().map(|c| c.conj()));
    }
    out.extend(pos);
}

impl Lattice {
    /// The lattice of columns with frequencies `freqs` (cycles per unit, one vector per
    /// column) and kinds `sin`, given the periods acting on each dimension; None when the
    /// periods of a dimension are not all divisors of the largest one, or the box is too large.
    pub(crate) fn new(
        freqs: &[Vec<f64>],
        sin: &[bool],
        periods_per_dim: &[Vec<f64>],
    ) -> Option<Lattice> {
        let dims = periods_per_dim.len();
        let mut base = vec![1.0; dims];
        for (d, periods) in periods_per_dim.iter().enumerate() {
            let big = periods.iter().cloned().fold(0.0, f64::max);
            if big > 0.0 {
                if periods.iter().any(|p| {
                    let r = big / p;
                    (r - r.round()).abs() > 1e-9 * r
                }) {
                    return None;
                }
                base[d] = 1.0 / big;
            }
        }
        let mut k = Vec::with_capacity(freqs.len());
        for f in freqs {
            let kv: Vec<i64> =
                f.iter().zip(&base).map(|(fd, bd)| (fd / bd).round() as i64).collect();
            if kv
                .iter()
                .zip(f.iter().zip(&base))
                .any(|(kd, (fd, bd))| (*kd as f64 * bd - fd).abs() > 1e-9 * fd.abs().max(*bd))
            {
                return None;
            }
            k.push(kv);
        }
        let kmax = (0..dims)
            .map(|d| k.iter().map(|kv| kv[d].unsigned_abs() as usize).max().unwrap_or(0))
            .collect::<Vec<_>>();
        let lattice = Lattice { base, k, sin: sin.to_vec(), kmax };
        (lattice.shape(2).size() <= MAX_BOX).then_some(lattice)
    }

    /// The box of spans `factor` × kmax (1: linear forms, 2: products of two columns).
    fn shape(&self, factor: usize) -> BoxShape {
        BoxShape { span: self.kmax.iter().map(|k| factor * k).collect() }
    }

    /// Per-row tables of the leading dimensions' outer product (lead × rows) and of the last
    /// dimension (last × rows), real and imaginary parts; one column per row, so each row's
    /// tables are written contiguously (callers use transposed views where they need rows
    /// × entries).
    fn row_tables(
        &self,
        x: &[f64],
        rows: std::ops::Range<usize>,
        shape: &BoxShape,
    ) -> [Mat<f64>; 4] {
        let d = self.base.len();
        let (lead, last) = (shape.lead(), shape.last());
        let n = rows.len();
        let (mut ur, mut ui) = (Mat::<f64>::zeros(lead, n), Mat::<f64>::zeros(lead, n));
        let (mut tr, mut ti) = (Mat::<f64>::zeros(last, n), Mat::<f64>::zeros(last, n));
        let mut t = Vec::new();
        let mut outer = vec![C::default(); lead];
        let mut next = Vec::with_capacity(lead);
        for (i, r) in rows.enumerate() {
            let xr = &x[r * d..(r + 1) * d];
            outer.truncate(1);
            outer[0] = C { re: 1.0, im: 0.0 };
            for q in 0..d - 1 {
                table(self.base[q], xr[q], shape.span[q], false, &mut t);
                next.clear();
                for o in &outer {
                    next.extend(t.iter().map(|tk| o.mul(*tk)));
                }
                std::mem::swap(&mut outer, &mut next);
            }
            let (cr, ci) = (
                ur.col_mut(i)
                    .try_as_col_major_mut()
                    .expect("a fresh Mat's column is contiguous")
                    .as_slice_mut(),
                ui.col_mut(i).try_as_col_major_mut().expect("contiguous").as_slice_mut(),
            );
            for (j, o) in outer.iter().enumerate() {
                cr[j] = o.re;
                ci[j] = o.im;
            }
            table(self.base[d - 1], xr[d - 1], shape.span[d - 1], true, &mut t);
            let (cr, ci) = (
                tr.col_mut(i).try_as_col_major_mut().expect("contiguous").as_slice_mut(),
                ti.col_mut(i).try_as_col_major_mut().expect("contiguous").as_slice_mut(),
            );
            for (j, tk) in t.iter().enumerate() {
                cr[j] = tk.re;
                ci[j] = tk.im;
            }
        }
        [ur, ui, tr, ti]
    }

    /// Feature matrix Φ (rows × columns) of `rows` points stored row-major in `x`.
    pub(crate) fn features(&self, x: &[f64], rows: usize) -> Mat<f64> {
        let d = self.base.len();
        let mut out = Mat::<f64>::zeros(rows, self.k.len());
        let mut tables: Vec<Vec<C>> = vec![Vec::new(); d];
        for r in 0..rows {
            for q in 0..d {
                table(self.base[q], x[r * d + q], self.kmax[q], false, &mut tables[q]);
            }
            for (c, kv) in self.k.iter().enumerate() {
                let mut z = C { re: 1.0, im: 0.0 };
                for q in 0..d {
                    z = z.mul(tables[q][(kv[q] + self.kmax[q] as i64) as usize]);
                }
                out[(r, c)] = if self.sin[c] { z.im } else { z.re };
            }
        }
        out
    }

    /// Structure function S(g) = Σ_n e^{i2π (g∘b)·x_n} of `rows` points on the box |g| ≤ 2K.
    fn structure(&self, x: &[f64], rows: usize) -> CoefficientBox {
        let shape = self.shape(2);
        let mut s = CoefficientBox::zeros(shape.clone());
        for start in (0..rows).step_by(ROW_BLOCK) {
            let [ur, ui, tr, ti] = self.row_tables(x, start..rows.min(start + ROW_BLOCK), &shape);
            // S = Σ_rows U Tᵀ: Re = Ur Trᵀ − Ui Tiᵀ, Im = Ur Tiᵀ + Ui Trᵀ.
            matmul(s.re.as_mut(), Accum::Add, ur.as_ref(), tr.transpose(), 1.0, Par::Seq);
            matmul(s.re.as_mut(), Accum::Add, ui.as_ref(), ti.transpose(), -1.0, Par::Seq);
            matmul(s.im.as_mut(), Accum::Add, ur.as_ref(), ti.transpose(), 1.0, Par::Seq);
            matmul(s.im.as_mut(), Accum::Add, ui.as_ref(), tr.transpose(), 1.0, Par::Seq);
        }
        s
    }

    /// Φᵀr (one value per column) for weights `r` at `rows` points, without forming Φ: with
    /// the weighted structure function W(g) = Σ_n r_n e^{i2π (g∘b)·x_n} on the box |g| ≤ K
    /// (one matmul of tables, O(N · box)), Σ_n r_n φ_c(x_n) = Re(α_c W(k_c)).
    pub(crate) fn project(&self, x: &[f64], rows: usize, r: &[f64]) -> Vec<f64> {
        let shape = self.shape(1);
        let mut w = CoefficientBox::zeros(shape.clone());
        for start in (0..rows).step_by(ROW_BLOCK) {
            let end = rows.min(start + ROW_BLOCK);
            let [mut ur, mut ui, tr, ti] = self.row_tables(x, start..end, &shape);
            for i in 0..end - start {
                let ri = r[start + i];
                for j in 0..ur.nrows() {
                    ur[(j, i)] *= ri;
                    ui[(j, i)] *= ri;
                }
            }
            matmul(w.re.as_mut(), Accum::Add, ur.as_ref(), tr.transpose(), 1.0, Par::Seq);
            matmul(w.re.as_mut(), Accum::Add, ui.as_ref(), ti.transpose(), -1.0, Par::Seq);
            matmul(w.im.as_mut(), Accum::Add, ur.as_ref(), ti.transpose(), 1.0, Par::Seq);
            matmul(w.im.as_mut(), Accum::Add, ui.as_ref(), tr.transpose(), 1.0, Par::Seq);
        }
        self.k.iter().zip(&self.sin).map(|(kv, &sin)| alpha(sin).mul(w.get(kv)).re).collect()
    }

    /// ΦᵀΦ (columns × columns) of `rows` points, from the structure function:
    /// cos·cos = ½(Re S₋ + Re S₊), sin·sin = ½(Re S₋ − Re S₊), cos_a·sin_b = ½(Im S₊ − Im S₋),
    /// sin_a·cos_b = ½(Im S₊ + Im S₋), with S± = S(k_a ± k_b).
    pub(crate) fn gram(&self, x: &[f64], rows: usize) -> Mat<f64> {
        let s = self.structure(x, rows);
        let m = self.k.len();
        let mut out = Mat::<f64>::zeros(m, m);
        let mut gp = vec![0i64; self.base.len()];
        let mut gm = vec![0i64; self.base.len()];
        for a in 0..m {
            for b in 0..=a {
                for q in 0..gp.len() {
                    gp[q] = self.k[a][q] + self.k[b][q];
                    gm[q] = self.k[a][q] - self.k[b][q];
                }
                let (sp, sm) = (s.get(&gp), s.get(&gm));
                let v = 0.5
                    * match (self.sin[a], self.sin[b]) {
                        (false, false) => sm.re + sp.re,
                        (true, true) => sm.re - sp.re,
                        (false, true) => sp.im - sm.im,
                        (true, false) => sp.im + sm.im,
                    };
                out[(a, b)] = v;
                out[(b, a)] = v;
            }
        }
        out
    }

    /// Coefficients of the linear form wᵀψ(x) = Re Σ_c w_c α_c e^{iK_c}.
    pub(crate) fn linear_form(&self, w: &[f64]) -> CoefficientBox {
        let mut c = CoefficientBox::zeros(self.shape(1));
        for (col, kv) in self.k.iter().enumerate() {
            c.add(kv, alpha(self.sin[col]).scale(w[col]));
        }
        c
    }

    /// Coefficients of the quadratic form ψ(x)ᵀ W ψ(x), from
    /// Re(z)Re(w) = ½Re(z w) + ½Re(z w̄): W_ab φ_aφ_b = ½W_ab Re(α_aα_b e^{i(A+B)}) + ½W_ab Re(α_aᾱ_b e^{i(A−B)}).
    pub(crate) fn quadratic_form(&self, w: &Mat<f64>) -> CoefficientBox {
        let mut c = CoefficientBox::zeros(self.shape(2));
        let m = self.k.len();
        let mut gp = vec![0i64; self.base.len()];
        let mut gm = vec![0i64; self.base.len()];
        for a in 0..m {
            let aa = alpha(self.sin[a]);
            for b in 0..m {
                let wab = w[(a, b)];
                if wab == 0.0 {
                    continue;
                }
                let ab = alpha(self.sin[b]);
                for q in 0..gp.len() {
                    gp[q] = self.k[a][q] + self.k[b][q];
                    gm[q] = self.k[a][q] - self.k[b][q];
                }
                c.add(&gp, aa.mul(ab).scale(0.5 * wab));
                c.add(&gm, aa.mul(ab.conj()).scale(0.5 * wab));
            }
        }
        c
    }

    /// Re Σ_g c_g e^{i2π (g∘b)·x} at `rows` points: with U (lead tables) and T (last-dim
    /// tables) per row, value = Re Σ_l T_l (U C)_l. The contraction over the long leading
    /// axis comes first, so the intermediate is rows × last (small) rather than rows × lead.
    pub(crate) fn evaluate(&self, c: &CoefficientBox, x: &[f64], rows: usize) -> Vec<f64> {
        let mut out = Vec::with_capacity(rows);
        let (c_sum, c_diff) = (&c.re + &c.im, &c.im - &c.re);
        for start in (0..rows).step_by(ROW_BLOCK) {
            let end = rows.min(start + ROW_BLOCK);
            let [ur, ui, tr, ti] = self.row_tables(x, start..end, &c.shape);
            let n = end - start;
            let last = c.shape.last();
            // Z = Cᵀ U (last × rows), Re = CrᵀUr − CiᵀUi, Im = CiᵀUr + CrᵀUi, by three real
            // products (Gauss): k1 = Crᵀ(Ur + Ui), k2 = (Cr + Ci)ᵀUi, k3 = (Ci − Cr)ᵀUr,
            // Re = k1 − k2, Im = k1 + k3.
            let u_sum = &ur + &ui;
            let mut zr = Mat::<f64>::zeros(last, n);
            matmul(zr.as_mut(), Accum::Replace, c.re.transpose(), u_sum.as_ref(), 1.0, Par::Seq);
            let mut zi = zr.clone();
            matmul(zr.as_mut(), Accum::Add, c_sum.transpose(), ui.as_ref(), -1.0, Par::Seq);
            matmul(zi.as_mut(), Accum::Add, c_diff.transpose(), ur.as_ref(), 1.0, Par::Seq);
            for i in 0..n {
                out.push(
                    (0..last).map(|l| tr[(l, i)] * zr[(l, i)] - ti[(l, i)] * zi[(l, i)]).sum(),
                );
            }
        }
        out
    }
}
