//! The Fourier engine: exact-in-feature-space GP regression for products of periodic kernels
//! with fixed periods and sums of such products.
//!
//! With the fixed Fourier basis Φ (N × M, [`FourierBasis`]) the kernel is K = Φ Λ(θ) Φᵀ with a
//! diagonal Λ that alone depends on the hyperparameters, so the GP is Bayesian linear
//! regression. The likelihood covariance is S = σ² I + F Fᵀ, where the optional N × R factor F
//! carries a low-rank propagated covariance (a cascade's stage-above predictive covariance at
//! the reference readings, eq. 2.34, expressed in that stage's features). With G = [Φ F] and
//! E = diag(√λ, 1_R) the marginal covariance is C = σ² I + G E E Gᵀ, and with
//! A = I + E GᵀG E / σ² (K × K, K = M + R), g = E Gᵀ r, v = A⁻¹ g (r = y − m(X)):
//! - rᵀC⁻¹r = (rᵀr − gᵀv/σ²)/σ²                  (Woodbury)
//! - log|C| = N log σ² + log|A|                      (matrix-determinant lemma)
//! - ∂LML/∂ln λ_m = ½ v_m²/σ⁴ − ½ (1 − (A⁻¹)_mm)   (R&W eq. 5.9 with ∂C/∂λ_m = φ_m φ_mᵀ)
//! - ∂LML/∂ln σ² = ½ σ² αᵀα − ½ σ² tr C⁻¹, αᵀα = (rᵀr − 2gᵀv/σ² + vᵀ(A − I)v/σ²)/σ⁴,
//!   tr C⁻¹ = (N − K + tr A⁻¹)/σ²,
//!
//! so GᵀG, Gᵀr and rᵀr (O(N K²), independent of θ) are computed once and every LML+gradient
//! evaluation costs O(K³). Posterior weights: mean E v/σ² (Φ block), covariance E (A⁻¹)_ΦΦ E,
//! so the predictive variance at x is ψᵀ (A⁻¹)_ΦΦ ψ with ψ = E φ(x).
//!
//! Accuracy: exact for the truncated kernel; the truncation leaves out at most `tolerance`
//! normalised weight per order combination anywhere inside the lengthscale bounds (see
//! [`basis`]). Kernels without the structure (non-periodic leaves, free periods, too many
//! features) are fitted by the dense engine; `gp::GpModel` chooses.

pub mod basis;
mod lattice;

use lattice::CoefficientBox;

pub use basis::FourierBasis;

use crate::error::{Error, Result};
use crate::gp::{
    optimizer_warnings, validate, CrossValidation, Engine, FitOptions, FitReport, FixedNoise,
    LearnedNoise, Mean, Noise, NoiseForm, Prediction,
};
use crate::kernels::{Kernel, KernelExt};
use crate::linalg::check_dense;
use crate::optimize::{maximize_with, OptimizeReport};
use crate::points::Points;
use faer::linalg::matmul::matmul;
use faer::linalg::solvers::DenseSolveCore;
use faer::{Accum, Mat, Par, Side};

const LN_2PI: f64 = 1.837_877_066_409_345_5;

/// Default truncation tolerance (normalised weight per order combination).
pub const DEFAULT_TOLERANCE: f64 = 1e-12;
/// Default cap on feature columns: above it O(K³) per evaluation stops paying off.
pub const DEFAULT_MAX_FEATURES: usize = 3000;

/// The θ-independent precomputation.
#[derive(Clone, Debug)]
struct Gram {
    /// GᵀG (K × K)
    gtg: Mat<f64>,
    /// Gᵀ r
    gtr: Vec<f64>,
    rtr: f64,
    n: usize,
    m: usize,
}

/// The factorised posterior at one θ.
#[derive(Clone, Debug)]
struct Evaluation {
    lml: f64,
    grad: Vec<f64>,
    /// √λ per Φ column
    e: Vec<f64>,
    /// v = A⁻¹ g
    v: Vec<f64>,
    /// Cholesky factor of A (A⁻¹ is formed only where the posterior covariance is needed)
    llt: faer::linalg::solvers::Llt<f64>,
    /// L⁻¹ when the gradient needed it (then A⁻¹ = L⁻ᵀ L⁻¹ needs no second inversion)
    l_inv: Option<Mat<f64>>,
    s: f64,
}

/// A fitted structured GP.
#[derive(Clone, Debug)]
pub struct FourierGp {
    basis: FourierBasis,
    kernel: Box<dyn Kernel>,
    mean: Mean,
    noise: LearnedNoise,
    low_rank: Option<Mat<f64>>,
    x: Points,
    y: Vec<f64>,
    gram: Gram,
    eval: Evaluation,
    /// Posterior weight covariance E (A⁻¹)_ΦΦ E (M × M).
    weight_cov: Mat<f64>,
    /// Posterior mean and variance as trigonometric polynomials, when the basis has a lattice.
    forms: Option<(CoefficientBox, CoefficientBox)>,
    report: FitReport,
}

/// GᵀG, Gᵀr and rᵀr for G = [Φ F] at the points `x` (rows of F in `low_rank_rows`): the ΦᵀΦ
/// block and Φᵀr from the basis (by its frequency lattice when it has one: then Φ is formed
/// only for the blocks with F), the blocks with F by matmul. `phi` is Φ at `x` when the caller
/// has it already.
fn gram(
    basis: &FourierBasis,
    x: &Points,
    phi: Option<&Mat<f64>>,
    low_rank_rows: Option<&Mat<f64>>,
    r: &[f64],
) -> Gram {
    let n = x.len();
    let m = basis.n_columns();
    let rr = low_rank_rows.map_or(0, |f| f.ncols());
    let k = m + rr;
    // Φ itself is needed for the F blocks and on the lattice-free path.
    let formed;
    let phi = match phi {
        Some(p) => Some(p),
        None if low_rank_rows.is_some() || !basis.has_lattice() => {
            formed = basis.features(x.data(), n);
            Some(&formed)
        }
        None => None,
    };
    let mut gtg = Mat::<f64>::zeros(k, k);
    match (basis.has_lattice(), phi) {
        (false, Some(p)) => gtg.as_mut().submatrix_mut(0, 0, m, m).copy_from(basis::gram_direct(p)),
        _ => gtg.as_mut().submatrix_mut(0, 0, m, m).copy_from(basis.gram(x.data(), n)),
    }
    let mut gtr = match phi {
        Some(p) => basis::project_direct(p, r),
        None => basis.project(x.data(), n, r, || basis.features(x.data(), n)),
    };
    if let (Some(f), Some(phi)) = (low_rank_rows, phi) {
        matmul(
            gtg.as_mut().submatrix_mut(m, 0, rr, m),
            Accum::Replace,
            f.transpose(),
            phi.as_ref(),
            1.0,
            Par::Seq,
        );
        matmul(
            gtg.as_mut().submatrix_mut(m, m, rr, rr),
            Accum::Replace,
            f.transpose(),
            f.as_ref(),
            1.0,
            Par::Seq,
        );
        for i in 0..rr {
            for j in 0..m {
                gtg[(j, m + i)] = gtg[(m + i, j)];
            }
        }
        gtr.extend((0..rr).map(|j| (0..n).map(|i| f[(i, j)] * r[i]).sum::<f64>()));
    }
    Gram { gtg, gtr, rtr: r.iter().map(|v| v * v).sum(), n, m }
}

/// LML and gradient (kernel theta, then ln σ² when `noise_free`) at column variances λ.
fn evaluate(
    gram: &Gram,
    lam: &[f64],
    dlam: &[Vec<f64>],
    s: f64,
    noise_free: bool,
) -> Result<Evaluation> {
    let k = gram.gtg.nrows();
    let m = gram.m;
    let n = gram.n as f64;
    if !(s.is_finite() && s > 0.0) {
        return Err(Error::field(
            "noise.variance",
            "a finite variance > 0 (the structured engine needs σ² > 0)",
        ));
    }
    let e: Vec<f64> = lam.iter().map(|l| l.max(0.0).sqrt()).collect();
    let ek = |i: usize| if i < m { e[i] } else { 1.0 };
    let a = Mat::from_fn(k, k, |i, j| {
        ek(i) * gram.gtg[(i, j)] * ek(j) / s + if i == j { 1.0 } else { 0.0 }
    });
    let llt = a.llt(Side::Lower).map_err(|_| Error::NotPositiveDefinite {
        what: "I + E GᵀG E / σ² (structured GP)".into(),
        max_jitter: 0.0,
    })?;
    let g: Vec<f64> = (0..k).map(|i| ek(i) * gram.gtr[i]).collect();
    let mut vm = Mat::from_fn(k, 1, |i, _| g[i]);
    faer::linalg::solvers::Solve::solve_in_place(&llt, vm.as_mut());
    let v: Vec<f64> = (0..k).map(|i| vm[(i, 0)]).collect();
    let l = llt.L();
    let log_det_a = 2.0 * (0..k).map(|i| l[(i, i)].ln()).sum::<f64>();
    let gv: f64 = g.iter().zip(&v).map(|(a, b)| a * b).sum();
    let fit = (gram.rtr - gv / s) / s;
    let lml = -0.5 * fit - 0.5 * (n * s.ln() + log_det_a) - 0.5 * n * LN_2PI;
    if !lml.is_finite() {
        return Err(Error::Numerical {
            what: "the structured log marginal likelihood is not finite".into(),
        });
    }
    // The gradient needs only diag(A⁻¹) (and its trace): with Z = L⁻¹, (A⁻¹)_ii = Σ_r Z_ri²,
    // a triangular inverse (K³/6) instead of the full inverse (K³/2) per evaluation.
    let n_theta = dlam.len();
    let mut diag_inv = vec![0.0; k];
    let mut l_inv = None;
    if n_theta > 0 || noise_free {
        let mut z = Mat::<f64>::zeros(k, k);
        faer::linalg::triangular_inverse::invert_lower_triangular(
            z.as_mut(),
            l,
            faer::get_global_parallelism(),
        );
        for (i, d) in diag_inv.iter_mut().enumerate() {
            *d = (i..k).map(|r| z[(r, i)] * z[(r, i)]).sum();
        }
        l_inv = Some(z);
    }
    let mut grad = vec![0.0; n_theta + noise_free as usize];
    for col in 0..m {
        if lam[col] <= 1e-300 {
            continue;
        }
        let d_ln = 0.5 * v[col] * v[col] / (s * s) - 0.5 * (1.0 - diag_inv[col]);
        let per_lambda = d_ln / lam[col];
        for (t, d) in dlam.iter().enumerate() {
            grad[t] += per_lambda * d[col];
        }
    }
    if noise_free {
        // vᵀ(A − I)v = vᵀg − vᵀv
        let vv: f64 = v.iter().map(|x| x * x).sum();
        let ata = (gram.rtr - 2.0 * gv / s + (gv - vv) / s) / (s * s);
        let tr_a_inv: f64 = diag_inv.iter().sum();
        let tr_c_inv = (n - k as f64 + tr_a_inv) / s;
        grad[n_theta] = 0.5 * s * ata - 0.5 * s * tr_c_inv;
    }
    Ok(Evaluation { lml, grad, e, v, llt, l_inv, s })
}

/// Posterior weight covariance E (A⁻¹)_ΦΦ E (M × M), from L⁻¹ when the evaluation kept it:
/// (A⁻¹)_ΦΦ = (L⁻¹)_{:,Φ}ᵀ (L⁻¹)_{:,Φ}.
fn posterior_weight_covariance(eval: &Evaluation, m: usize) -> Mat<f64> {
    let a_inv_phi = match &eval.l_inv {
        Some(z) => {
            use faer::linalg::matmul::triangular::{matmul as tri_matmul, BlockStructure};
            let k = z.nrows();
            let mut full = Mat::<f64>::zeros(k, k);
            tri_matmul(
                full.as_mut(),
                BlockStructure::TriangularLower,
                Accum::Replace,
                z.transpose(),
                BlockStructure::TriangularUpper,
                z.as_ref(),
                BlockStructure::TriangularLower,
                1.0,
                faer::get_global_parallelism(),
            );
            Mat::from_fn(m, m, |i, j| if i >= j { full[(i, j)] } else { full[(j, i)] })
        }
        None => eval.llt.inverse().as_ref().submatrix(0, 0, m, m).to_owned(),
    };
    Mat::from_fn(m, m, |i, j| eval.e[i] * a_inv_phi[(i, j)] * eval.e[j])
}

/// Posterior mean weights E v / σ² of the Φ columns.
fn posterior_weights(eval: &Evaluation, m: usize) -> Vec<f64> {
    (0..m).map(|c| eval.e[c] * eval.v[c] / eval.s).collect()
}

fn with_theta(
    kernel: &dyn Kernel,
    noise: &LearnedNoise,
    theta: &[f64],
) -> (Box<dyn Kernel>, LearnedNoise) {
    let mut k = kernel.clone_box();
    let used = k.set_theta(theta);
    let mut nz = noise.clone();
    if !nz.fixed {
        nz.variance = theta[used].exp().clamp(nz.bounds.0, nz.bounds.1);
    }
    (k, nz)
}

impl FourierGp {
    /// Fit on (x, y) with likelihood covariance σ² I + F Fᵀ (`low_rank` = F, N × R) in the
    /// Fourier basis `basis` of `kernel` (built for these inputs' dimension), calling
    /// `on_evaluation` after every likelihood evaluation.
    #[allow(clippy::too_many_arguments)]
    pub fn fit_with_basis(
        basis: FourierBasis,
        x: Points,
        y: Vec<f64>,
        kernel: Box<dyn Kernel>,
        mean: Mean,
        noise: LearnedNoise,
        low_rank: Option<Mat<f64>>,
        options: &FitOptions,
        on_evaluation: &dyn Fn(),
    ) -> Result<FourierGp> {
        validate(&x, &y, kernel.as_ref(), &mean, &Noise::from(noise.clone()))?;
        if let Some(f) = &low_rank {
            if f.nrows() != x.len() {
                return Err(Error::shape(
                    "noise.factor",
                    format!("{} rows, one per training point", x.len()),
                    f.nrows().to_string(),
                ));
            }
            if let Some(bad) = (0..f.ncols())
                .flat_map(|j| (0..f.nrows()).map(move |i| (i, j)))
                .find(|&(i, j)| !f[(i, j)].is_finite())
            {
                return Err(Error::field(
                    format!("noise.factor[{}][{}]", bad.0, bad.1),
                    "a finite number",
                ));
            }
        }
        let k = basis.n_columns() + low_rank.as_ref().map_or(0, |f| f.ncols());
        check_dense("the structured features [Φ F]", x.len(), k, 2)?;
        check_dense("the structured Gram matrix", k, k, 4)?;
        let r: Vec<f64> = (0..x.len()).map(|i| y[i] - mean.eval(x.row(i))).collect();
        let gram = gram(&basis, &x, None, low_rank.as_ref(), &r);
        let mut kernel = kernel;
        let mut noise = noise;
        let n_theta = kernel.n_theta() + (!noise.fixed) as usize;
        let mut optimizer = None;
        let mut kept = None;
        let mut warnings = Vec::new();
        if let (Some(opts), true) = (options.optimize.as_ref(), n_theta > 0) {
            let scales = crate::gp::DataScales::of(&x, &r);
            crate::gp::widen_unset_bounds(kernel.as_mut(), Some(&mut noise), &scales);
            let mut bounds = kernel.bounds_vec();
            let mut theta0 = kernel.theta_vec();
            if !noise.fixed {
                bounds.push((noise.bounds.0.ln(), noise.bounds.1.ln()));
                theta0.push(noise.variance.ln());
            }
            // The best evaluation is kept: the optimum needs no second factorisation.
            let best: std::cell::RefCell<Option<(Vec<f64>, Evaluation)>> = Default::default();
            let objective = |theta: &[f64]| -> Result<(f64, Vec<f64>)> {
                let (kk, nz) = with_theta(kernel.as_ref(), &noise, theta);
                let (lam, dlam) = basis.column_variances(kk.as_ref(), true)?;
                let ev = evaluate(&gram, &lam, &dlam, nz.variance, !nz.fixed)?;
                on_evaluation();
                let out = (ev.lml, ev.grad.clone());
                let mut b = best.borrow_mut();
                if b.as_ref().is_none_or(|(_, e)| ev.lml > e.lml) {
                    *b = Some((theta.to_vec(), ev));
                }
                Ok(out)
            };
            let starts =
                crate::gp::informed_starts(kernel.as_ref(), !noise.fixed, &scales, &bounds);
            // the likelihood's covariance: the given F Fᵀ and the learned σ² I (the test keeps
            // only its compared rows, so the copy of F is dropped here)
            let same = crate::gp::same_covariance(
                kernel.as_ref(),
                &Noise {
                    fixed: low_rank.clone().map_or(FixedNoise::None, FixedNoise::LowRank),
                    learned: Some(noise.clone()),
                },
                &x,
            );
            let report = maximize_with(&objective, Some(&same), &theta0, &bounds, &starts, opts)?;
            let (kk, nz) = with_theta(kernel.as_ref(), &noise, &report.theta);
            kernel = kk;
            noise = nz;
            let as_noise = Noise::from(noise.clone());
            warnings.extend(optimizer_warnings(&report, kernel.as_ref(), &as_noise, &bounds));
            optimizer = Some(report);
            kept = best
                .into_inner()
                .filter(|(t, _)| Some(t) == optimizer.as_ref().map(|r| &r.theta))
                .map(|(_, e)| e);
        }
        let eval = match kept {
            Some(e) => e,
            None => {
                let (lam, dlam) = basis.column_variances(kernel.as_ref(), true)?;
                evaluate(&gram, &lam, &dlam, noise.variance, !noise.fixed)?
            }
        };
        let m = basis.n_columns();
        let weight_cov = posterior_weight_covariance(&eval, m);
        let forms = basis
            .lattice()
            .map(|l| (l.linear_form(&posterior_weights(&eval, m)), l.quadratic_form(&weight_cov)));
        if let Ok(neglected) = basis.neglected(kernel.as_ref()) {
            if neglected > 1e-6 {
                warnings.push(format!("the truncated Fourier basis leaves out {neglected:.1e} of the prior variance at the fitted hyperparameters; lower fourier.tolerance"));
            }
        }
        let report = FitReport {
            log_marginal_likelihood: eval.lml,
            optimizer,
            warnings,
            ..FitReport::default()
        };
        Ok(FourierGp {
            basis,
            kernel,
            mean,
            noise,
            low_rank,
            x,
            y,
            gram,
            eval,
            weight_cov,
            forms,
            report,
        })
    }

    /// The Fourier basis Φ the model is fitted on.
    pub fn basis(&self) -> &FourierBasis {
        &self.basis
    }
    /// The kernel with fitted hyperparameters.
    pub fn kernel(&self) -> &dyn Kernel {
        self.kernel.as_ref()
    }
    /// The learned σ² of the likelihood.
    pub fn noise(&self) -> &LearnedNoise {
        &self.noise
    }
    /// The training inputs X.
    pub fn train_x(&self) -> &Points {
        &self.x
    }
    /// The training targets y.
    pub fn train_y(&self) -> &[f64] {
        &self.y
    }
    /// The factor F of the low-rank likelihood term σ² I + F Fᵀ, when one was given.
    /// Posterior covariance of the feature weights, E (A⁻¹)_ΦΦ E (M × M): the latent
    /// predictive covariance at any points is Φ W Φᵀ (what `crate::plan` updates by rank 1).
    pub fn weight_covariance(&self) -> &Mat<f64> {
        &self.weight_cov
    }
    /// The fixed low-rank likelihood factor F (N × r) of σ²I + F Fᵀ, when the stage was fitted
    /// with one (the propagated covariance of the stage above, Algorithm 1).
    pub fn low_rank(&self) -> Option<&Mat<f64>> {
        self.low_rank.as_ref()
    }
    /// The optimiser's summary (`None` when the hyperparameters were kept).
    pub fn optimizer(&self) -> Option<&OptimizeReport> {
        self.report.optimizer.as_ref()
    }
    /// The engine's part of the fit report (the model type adds the engine choice).
    pub fn report(&self) -> &FitReport {
        &self.report
    }
    /// The prior mean function m(x).
    pub fn mean(&self) -> Mean {
        self.mean
    }
    /// log p(y | X, θ) at the fitted hyperparameters (eq. 2.37, via the Woodbury identity).
    pub fn log_marginal_likelihood(&self) -> f64 {
        self.eval.lml
    }
    /// Gradient of the LML at the fitted theta (kernel theta, then ln σ² if free).
    pub fn gradient(&self) -> &[f64] {
        &self.eval.grad
    }
    /// Kernel theta, then ln σ² if free.
    pub fn theta(&self) -> Vec<f64> {
        let mut t = self.kernel.theta_vec();
        if !self.noise.fixed {
            t.push(self.noise.variance.ln());
        }
        t
    }
    /// Posterior mean weights w of the feature columns (E v / σ²): the predictive mean is
    /// m(x) + Σ_c w_c φ_c(x) with φ_c from [`FourierBasis::column_frequencies`].
    pub fn mean_weights(&self) -> Vec<f64> {
        posterior_weights(&self.eval, self.basis.n_columns())
    }
    /// Fraction of the prior variance the truncated basis leaves out at the fitted θ.
    pub fn neglected_variance(&self) -> Result<f64> {
        self.basis.neglected(self.kernel.as_ref())
    }

    /// LML and gradient at another theta on the same data, O(K³).
    pub fn log_marginal_likelihood_at(&self, theta: &[f64]) -> Result<(f64, Vec<f64>)> {
        let n = self.kernel.n_theta() + (!self.noise.fixed) as usize;
        if theta.len() != n {
            return Err(Error::shape(
                "theta",
                format!("{n} log-space values"),
                theta.len().to_string(),
            ));
        }
        if let Some(i) = theta.iter().position(|t| !t.is_finite()) {
            return Err(Error::field(format!("theta[{i}]"), "a finite number"));
        }
        let (k, nz) = with_theta(self.kernel.as_ref(), &self.noise, theta);
        let (lam, dlam) = self.basis.column_variances(k.as_ref(), true)?;
        let ev = evaluate(&self.gram, &lam, &dlam, nz.variance, !nz.fixed)?;
        Ok((ev.lml, ev.grad))
    }

    /// Predictive mean and latent variance at `xq`: O(Q · box) by the lattice's trigonometric
    /// polynomials when the basis has one, else O(Q M²) through the features.
    pub fn predict(&self, xq: &Points) -> Result<(Vec<f64>, Vec<f64>)> {
        self.x.check_query(xq)?;
        let q = xq.len();
        let prior_mean = (0..q).map(|i| self.mean.eval(xq.row(i)));
        if let (Some((mean_form, var_form)), Some(lattice)) = (&self.forms, self.basis.lattice()) {
            let mean = prior_mean
                .zip(lattice.evaluate(mean_form, xq.data(), q))
                .map(|(a, b)| a + b)
                .collect();
            let var =
                lattice.evaluate(var_form, xq.data(), q).into_iter().map(|v| v.max(0.0)).collect();
            return Ok((mean, var));
        }
        let m = self.basis.n_columns();
        check_dense("the query features", q, m, 2)?;
        let phi = self.basis.features(xq.data(), q);
        let w = posterior_weights(&self.eval, m);
        let mean = prior_mean
            .enumerate()
            .map(|(i, m0)| m0 + (0..m).map(|c| phi[(i, c)] * w[c]).sum::<f64>())
            .collect();
        let mut pw = Mat::<f64>::zeros(q, m);
        matmul(pw.as_mut(), Accum::Replace, phi.as_ref(), self.weight_cov.as_ref(), 1.0, Par::Seq);
        let var = (0..q)
            .map(|i| (0..m).map(|c| pw[(i, c)] * phi[(i, c)]).sum::<f64>().max(0.0))
            .collect();
        Ok((mean, var))
    }

    /// Row-major Q × Q predictive covariance Φ_q W Φ_qᵀ at `xq` (W the posterior weight
    /// covariance).
    pub fn predictive_covariance(&self, xq: &Points) -> Result<Vec<f64>> {
        self.x.check_query(xq)?;
        let (q, m) = (xq.len(), self.basis.n_columns());
        check_dense("the query features", q, m, 2)?;
        check_dense("the predictive covariance", q, q, 1)?;
        let phi = self.basis.features(xq.data(), q);
        let mut pw = Mat::<f64>::zeros(q, m);
        matmul(pw.as_mut(), Accum::Replace, phi.as_ref(), self.weight_cov.as_ref(), 1.0, Par::Seq);
        let mut c = Mat::<f64>::zeros(q, q);
        matmul(c.as_mut(), Accum::Replace, pw.as_ref(), phi.transpose(), 1.0, Par::Seq);
        Ok((0..q)
            .flat_map(|i| (0..q).map(move |j| (i, j)))
            .map(|(i, j)| 0.5 * (c[(i, j)] + c[(j, i)]))
            .collect())
    }

    /// A factor F_q (Q × M) of the predictive covariance at `xq`: cov = F_q F_qᵀ. A later
    /// cascade stage passes it as its `low_rank` term (eq. 2.34 without forming Q × Q).
    pub fn predictive_factor(&self, xq: &Points) -> Result<Mat<f64>> {
        self.x.check_query(xq)?;
        let m = self.basis.n_columns();
        check_dense("the predictive covariance factor", xq.len(), m, 2)?;
        // weight_cov = E (A⁻¹)_ΦΦ E is PSD: its Cholesky factor (with jitter for the directions
        // the data pinned down to rounding) gives the factor.
        let chol = crate::linalg::Cholesky::new(
            self.weight_cov.as_ref(),
            crate::linalg::JitterPolicy {
                initial_relative: 1e-14,
                growth: 10.0,
                max_relative: 1e-8,
            },
            "the posterior weight covariance",
        )?;
        let phi = self.basis.features(xq.data(), xq.len());
        let mut out = Mat::<f64>::zeros(xq.len(), m);
        matmul(out.as_mut(), Accum::Replace, phi.as_ref(), chol.l(), 1.0, Par::Seq);
        Ok(out)
    }
}

impl FourierGp {
    /// k-fold cross-validation at the fitted hyperparameters: points are dealt into `folds`
    /// folds by a seeded shuffle; for each fold the posterior without it is the same Woodbury
    /// form with the fold's rows of G = [Φ F] taken out of GᵀG and Gᵀr (O(N_f K² + K³) per
    /// fold, no refactorisation of the other N − N_f rows), and its predictive mean is compared
    /// with the fold's targets. Hyperparameters are not re-optimised per fold (they were
    /// chosen on all data, so this slightly flatters the model; it still measures accuracy
    /// between training inputs, which the training-point fit cannot).
    pub fn cross_validate(&self, folds: usize, seed: u64) -> Result<CrossValidation> {
        use rand::seq::SliceRandom;
        use rand::SeedableRng;
        let n = self.x.len();
        if folds < 2 || folds > n {
            return Err(Error::field(
                "folds",
                format!("a number of folds in 2..={n} (got {folds})"),
            ));
        }
        let mut order: Vec<usize> = (0..n).collect();
        order.shuffle(&mut rand::rngs::StdRng::seed_from_u64(seed));
        let m = self.basis.n_columns();
        let rr = self.low_rank.as_ref().map_or(0, |f| f.ncols());
        let k = m + rr;
        let (lam, _) = self.basis.column_variances(self.kernel.as_ref(), false)?;
        let mut sq_total = 0.0;
        let mut fold_rms = Vec::with_capacity(folds);
        for f in 0..folds {
            let rows: Vec<usize> =
                order.iter().enumerate().filter(|(i, _)| i % folds == f).map(|(_, &r)| r).collect();
            let xf = self.x.rows(&rows);
            let ff = self
                .low_rank
                .as_ref()
                .map(|lr| Mat::from_fn(rows.len(), rr, |i, j| lr[(rows[i], j)]));
            let r: Vec<f64> =
                rows.iter().map(|&i| self.y[i] - self.mean.eval(self.x.row(i))).collect();
            let phi = self.basis.features(xf.data(), rows.len());
            let fold = gram(&self.basis, &xf, Some(&phi), ff.as_ref(), &r);
            let mut gtg = self.gram.gtg.clone();
            gtg -= &fold.gtg;
            let gtr: Vec<f64> = (0..k).map(|j| self.gram.gtr[j] - fold.gtr[j]).collect();
            let rtr = self.gram.rtr - fold.rtr;
            let reduced = Gram { gtg, gtr, rtr, n: n - rows.len(), m };
            let ev = evaluate(&reduced, &lam, &[], self.eval.s, false)
                .map_err(|e| e.within(&format!("fold {f}")))?;
            let w = posterior_weights(&ev, m);
            let sq: f64 = (0..rows.len())
                .map(|i| (r[i] - (0..m).map(|c| phi[(i, c)] * w[c]).sum::<f64>()).powi(2))
                .sum();
            sq_total += sq;
            fold_rms.push((sq / rows.len() as f64).sqrt());
        }
        Ok(CrossValidation { folds, seed, rms: (sq_total / n as f64).sqrt(), fold_rms })
    }
}

/// A thinner factor F' (N × R') with F' F'ᵀ = F Fᵀ up to `rel_tol` · ‖F Fᵀ‖₂: the eigenpairs
/// of FᵀF (R × R) below `rel_tol` times the largest are dropped, F' = F U_kept, and the
/// dropped part F U_d U_dᵀ Fᵀ has spectral norm = the largest dropped eigenvalue. A stage
/// above with M₀ features has a propagated covariance of numerical rank far below M₀ once its
/// data pinned most directions down; this keeps K = M + R' of the next stage small.
pub fn compress_factor(f: &Mat<f64>, rel_tol: f64) -> Result<Mat<f64>> {
    if !(0.0..1.0).contains(&rel_tol) {
        return Err(Error::field("relTol", format!("a number in [0, 1) (got {rel_tol})")));
    }
    let r = f.ncols();
    if r == 0 {
        return Ok(f.clone());
    }
    let mut ftf = Mat::<f64>::zeros(r, r);
    matmul(ftf.as_mut(), Accum::Replace, f.transpose(), f.as_ref(), 1.0, Par::Seq);
    let evd = ftf
        .self_adjoint_eigen(Side::Lower)
        .map_err(|_| Error::Numerical { what: "eigendecomposition of FᵀF".into() })?;
    let s = evd.S();
    let u = evd.U();
    let max = (0..r).map(|i| s[i]).fold(0.0, f64::max);
    let keep: Vec<usize> = (0..r).filter(|&i| s[i] > rel_tol * max && s[i] > 0.0).collect();
    let uk = Mat::from_fn(r, keep.len(), |i, j| u[(i, keep[j])]);
    let mut out = Mat::<f64>::zeros(f.nrows(), keep.len());
    matmul(out.as_mut(), Accum::Replace, f.as_ref(), uk.as_ref(), 1.0, Par::Seq);
    Ok(out)
}

/// The Fourier engine takes σ² I + F Fᵀ with σ² > 0 (learned or fixed); why not, otherwise.
pub(crate) fn fourier_noise(
    noise: &Noise,
) -> std::result::Result<(LearnedNoise, Option<Mat<f64>>), String> {
    NoiseForm::of(noise).fourier_compatible()?;
    let learned = noise.learned.clone().expect("checked: σ² present");
    match &noise.fixed {
        FixedNoise::LowRank(f) => Ok((learned, Some(f.clone()))),
        _ => Ok((learned, None)),
    }
}

impl FourierGp {
    /// The Fourier form of a model another engine fitted, at the same hyperparameters and on
    /// the same data, when its kernel has a Fourier basis and its likelihood is σ² I (+ F Fᵀ);
    /// `None` otherwise. Its predictive covariance equals the model's exactly, as a factor of
    /// rank ≤ features.
    pub(crate) fn twin_of(
        kernel: &dyn Kernel,
        x: &Points,
        y: &[f64],
        mean: Mean,
        noise: &Noise,
        options: &FitOptions,
    ) -> Result<Option<FourierGp>> {
        let Ok((learned, factor)) = fourier_noise(noise) else { return Ok(None) };
        let fixed = LearnedNoise { fixed: true, ..learned };
        let opts = FitOptions { optimize: None, ..options.clone() };
        let tolerance = opts.fourier.tolerance;
        let Ok(basis) = FourierBasis::new(kernel, x.dims(), tolerance, opts.fourier.max_features)?
        else {
            return Ok(None);
        };
        let twin = FourierGp::fit_with_basis(
            basis,
            x.clone(),
            y.to_vec(),
            kernel.clone_box(),
            mean,
            fixed,
            factor,
            &opts,
            &|| {},
        )?;
        Ok(Some(twin))
    }
}

/// A Fourier-engine fit with its likelihood in the common form: the fitted σ² and the fixed
/// part (F Fᵀ) it was given.
#[derive(Clone, Debug)]
pub(crate) struct FourierFit {
    /// The fitted model.
    pub(crate) gp: FourierGp,
    /// σ² I + F Fᵀ as a [`Noise`].
    pub(crate) noise: Noise,
}

impl FourierFit {
    /// Fit on the basis a plan built, with the likelihood `noise` (σ² I + F Fᵀ).
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn fit(
        basis: FourierBasis,
        x: Points,
        y: Vec<f64>,
        kernel: Box<dyn Kernel>,
        mean: Mean,
        noise: Noise,
        options: &FitOptions,
        on_evaluation: &dyn Fn(),
    ) -> Result<FourierFit> {
        let (learned, factor) = fourier_noise(&noise).map_err(|why| Error::field("noise", why))?;
        let gp = FourierGp::fit_with_basis(
            basis,
            x,
            y,
            kernel,
            mean,
            learned,
            factor,
            options,
            on_evaluation,
        )?;
        let noise = Noise { fixed: noise.fixed, learned: Some(gp.noise().clone()) };
        Ok(FourierFit { gp, noise })
    }
}

impl super::FittedEngine for FourierFit {
    fn engine(&self) -> Engine {
        Engine::Fourier
    }
    fn kernel(&self) -> &dyn Kernel {
        self.gp.kernel()
    }
    fn mean(&self) -> Mean {
        self.gp.mean()
    }
    fn noise(&self) -> &Noise {
        &self.noise
    }
    fn train_x(&self) -> &Points {
        self.gp.train_x()
    }
    fn train_y(&self) -> &[f64] {
        self.gp.train_y()
    }
    fn report(&self) -> &FitReport {
        self.gp.report()
    }
    fn log_marginal_likelihood_at(&self, theta: &[f64]) -> Result<(f64, Vec<f64>)> {
        self.gp.log_marginal_likelihood_at(theta)
    }
    fn predict(&self, xq: &Points, with_cov: bool) -> Result<Prediction> {
        let (mean, variance) = self.gp.predict(xq)?;
        let cov = if with_cov { Some(self.gp.predictive_covariance(xq)?) } else { None };
        Ok(Prediction { mean, variance, cov })
    }
    fn predict_mean(&self, xq: &Points) -> Result<Vec<f64>> {
        Ok(self.gp.predict(xq)?.0)
    }
    fn predictive_mean_and_factor(
        &self,
        xq: &Points,
        _rel_tol: f64,
        _max_rank: usize,
        _options: &FitOptions,
    ) -> Result<(Vec<f64>, Option<Mat<f64>>)> {
        Ok((self.predict_mean(xq)?, Some(self.gp.predictive_factor(xq)?)))
    }
    fn cross_validate(
        &self,
        folds: usize,
        seed: u64,
        _options: &FitOptions,
    ) -> Result<CrossValidation> {
        self.gp.cross_validate(folds, seed)
    }
    fn as_any(&self) -> &dyn std::any::Any {
        &self.gp
    }
}
