//! The PSD of the modelling uncertainty ε ~ N(0, Σ_ŷ) (Definition 5, eq. 3.7) on a grid.
//!
//! - `Method::MonteCarlo`: Algorithm 2 — draw M_C seeded samples y_i = L z_i with L the
//!   (jittered, reported) Cholesky factor of Σ, apply the estimator to each, average; the
//!   per-bin standard error is the sample standard deviation over √M_C.
//! - `Method::Exact` (beyond the thesis): the expectation of that same estimator, without
//!   sampling noise. A segment's windowed, detrended DFT is linear in y,
//!   X_l = u_lᵀ P y with u_{l,n} = w_n e^{−i2πln/nfft} and P the detrending projection, so
//!   E|X_l|² = u_lᴴ (PΣP) u_l. With A = W P Σ P W this is Σ_{n,m} A_nm e^{−iθ_l(n−m)}: one FFT
//!   per row of A gives G_{n,l} = Σ_m A_nm e^{−iθ_l m}, and E|X_l|² = Σ_n e^{−iθ_l n}·conj(G_{n,l}),
//!   O(M² log M) per segment. Segments average (mean averaging only: the expected median
//!   of χ² variates is not linear in Σ).
//!
//! Σ from a fitted model is its predictive covariance on the grid (eq. 3.23) plus, by
//! default, the homoscedastic observation noise σn²·I: the thesis's noise floor 2σn²Δx and
//! "P_t > σn²" (§3.3.3) only hold for the noisy observation ŷ = f̂ + ε_n. `include_noise:
//! false` gives the latent f̂ only.

use super::cumulative::{cumulative_power, IntegrationRule};
use super::estimator::{Average, Detrend, Estimator, EstimatorOptions, Plan, Scaling, Window};
use crate::cascade::Cascade;
use crate::error::{Error, Result};
use crate::gp::GpModel;
use crate::linalg::{check_dense, Cholesky, JitterPolicy};
use crate::points::Points;
use faer::linalg::matmul::triangular::{matmul as tri_matmul, BlockStructure};
use faer::{Accum, Mat, Par};
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rustfft::num_complex::Complex64;
use rustfft::FftPlanner;
use std::f64::consts::PI;

/// How the PSD of ε ~ N(0, Σ) is computed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Method {
    /// The estimator's expectation in closed form (no sampling noise).
    Exact,
    /// Algorithm 2: the estimator averaged over seeded samples (eq. 3.21).
    MonteCarlo {
        /// Number of samples M_C.
        samples: usize,
        /// Seed of the samples.
        seed: u64,
    },
}

/// Options of [`uncertainty_psd`] (thesis §3.3.2, Algorithm 2).
#[derive(Clone, Debug, PartialEq)]
pub struct UncertaintyOptions {
    /// Estimator applied to each sample. Defaults (Algorithm 2 step 2–4): one Hann-windowed
    /// segment of the whole grid (resolution 1/(MΔx)), no detrending (ε has zero mean;
    /// detrending would remove real low-frequency uncertainty), density scaling, one-sided.
    pub estimator: EstimatorOptions,
    /// Exact expectation or Monte Carlo.
    pub method: Method,
    /// Add the model's homoscedastic noise variance σn² to Σ's diagonal (model input only).
    pub include_noise: bool,
    /// Jitter allowed on Σ's diagonal for its Cholesky factor (Monte Carlo).
    pub jitter: JitterPolicy,
}

impl UncertaintyOptions {
    /// The defaults for grid spacing `dx` and `method`: one Hann segment, no detrending, density scaling, one-sided, σn² included.
    pub fn new(dx: f64, method: Method) -> Self {
        UncertaintyOptions {
            estimator: EstimatorOptions {
                dx,
                nperseg: None,
                noverlap: None,
                nfft: None,
                window: Window::Hann,
                detrend: Detrend::None,
                scaling: Scaling::Density,
                average: Average::Mean,
                one_sided: true,
            },
            method,
            include_noise: true,
            jitter: JitterPolicy::default(),
        }
    }
}

/// The PSD of the modelling uncertainty ε (eq. 3.7) on a grid.
#[derive(Clone, Debug, PartialEq)]
pub struct UncertaintyPsd {
    /// Frequencies, cycles per input unit.
    pub freq: Vec<f64>,
    /// S(f), units² per (cycle per input unit).
    pub psd: Vec<f64>,
    /// Monte Carlo only: standard error of each bin's average.
    pub stderr: Option<Vec<f64>>,
    /// P_t: Σ_l S_l·Δf (the bins rule of [`cumulative_power`]).
    pub total_power: f64,
    /// Monte Carlo only: jitter added to Σ's diagonal for its Cholesky factor.
    pub jitter: Option<f64>,
    /// σn² added to Σ's diagonal (0 when not included).
    pub noise_variance: f64,
    /// Number of segments averaged.
    pub segments: usize,
    /// Samples per segment.
    pub nperseg: usize,
}

/// A row-major M × M covariance.
#[derive(Clone, Debug, PartialEq)]
pub struct Covariance {
    /// Size M of the grid.
    pub m: usize,
    /// The M² values, row-major.
    pub data: Vec<f64>,
    /// σn² already on its diagonal.
    pub noise_variance: f64,
}

impl Covariance {
    /// Check shape, finiteness and symmetry of an explicit covariance.
    pub fn explicit(data: Vec<f64>, field: &str) -> Result<Self> {
        let m = (data.len() as f64).sqrt().round() as usize;
        if m * m != data.len() || m == 0 {
            return Err(Error::shape(
                field,
                "a square M × M covariance (row-major, M² values)",
                format!("{} values", data.len()),
            ));
        }
        if let Some(i) = data.iter().position(|v| !v.is_finite()) {
            return Err(Error::field(format!("{field}[{}][{}]", i / m, i % m), "a finite number"));
        }
        for i in 0..m {
            if data[i * m + i] < 0.0 {
                return Err(Error::field(
                    format!("{field}[{i}][{i}]"),
                    "a variance >= 0 on the diagonal",
                ));
            }
            for j in 0..i {
                let (a, b) = (data[i * m + j], data[j * m + i]);
                if (a - b).abs() > 1e-10 * (a.abs().max(b.abs())) + 1e-300 {
                    return Err(Error::field(format!("{field}[{i}][{j}]"), format!("a symmetric covariance (cov[{i}][{j}] = {a:e} but cov[{j}][{i}] = {b:e})")));
                }
            }
        }
        Ok(Covariance { m, data, noise_variance: 0.0 })
    }

    /// Σ_ŷ of a fitted model on `grid` (eq. 3.23), plus σn²·I when `include_noise`.
    pub fn from_model(model: &GpModel, grid: &Points, include_noise: bool) -> Result<Self> {
        if grid.len() < 2 {
            return Err(Error::field("grid", "at least 2 grid points"));
        }
        let p = model.predict(grid, true).map_err(|e| match e {
            Error::ShapeMismatch { field, expected, found } if field == "xq" => {
                Error::ShapeMismatch { field: "grid".into(), expected, found }
            }
            other => other,
        })?;
        let m = grid.len();
        let mut data = p.cov.expect("asked for the covariance");
        let noise_variance =
            if include_noise { model.noise().homoscedastic_variance() } else { 0.0 };
        for i in 0..m {
            data[i * m + i] += noise_variance;
        }
        Ok(Covariance { m, data, noise_variance })
    }
}

impl Covariance {
    /// The honest band's covariance of a cascade's calibrated reading on `grid`: the final
    /// stage's latent predictive covariance plus diag(upstream) (only the upstream variances
    /// are available, so that part enters white; it is zero in "full"/"literal" propagation,
    /// where the latent covariance carries it), plus σ²·I of the final stage when
    /// `include_noise`.
    pub fn from_cascade(cascade: &Cascade, grid: &Points, include_noise: bool) -> Result<Self> {
        if grid.len() < 2 {
            return Err(Error::field("grid", "at least 2 grid points"));
        }
        let p = cascade.predict(grid, true).map_err(|e| match e {
            Error::ShapeMismatch { field, expected, found } if field == "xq" => {
                Error::ShapeMismatch { field: "grid".into(), expected, found }
            }
            other => other,
        })?;
        let m = grid.len();
        let mut data = p.cov.expect("asked for the covariance");
        let noise_variance = if include_noise { p.noise } else { 0.0 };
        for i in 0..m {
            data[i * m + i] += p.upstream[i] + noise_variance;
        }
        Ok(Covariance { m, data, noise_variance })
    }
}

/// Δx of an equally spaced 1-D grid (errors name the first point out of step).
pub fn grid_spacing(grid: &Points, field: &str) -> Result<f64> {
    if grid.dims() != 1 {
        return Err(Error::field(field, "a 1-D equally spaced grid, or give options.dx (the sample spacing) for a multi-dimensional path"));
    }
    let m = grid.len();
    if m < 2 {
        return Err(Error::field(field, "at least 2 grid points"));
    }
    let x = grid.data();
    let dx = (x[m - 1] - x[0]) / (m - 1) as f64;
    if !(dx > 0.0) {
        return Err(Error::field(field, "increasing grid points"));
    }
    for i in 1..m {
        let step = x[i] - x[i - 1];
        if (step - dx).abs() > 1e-6 * dx {
            return Err(Error::field(format!("{field}[{i}]"), format!("equally spaced points (step {dx:e}; this step is {step:e}); resample, or give options.dx for a path")));
        }
    }
    Ok(dx)
}

/// The PSD of N(0, Σ) under the estimator of `options`.
pub fn uncertainty_psd(cov: &Covariance, options: &UncertaintyOptions) -> Result<UncertaintyPsd> {
    let m = cov.m;
    let plan = Plan::new(m, &options.estimator, m)?;
    let freq = plan.freq();
    let (psd, stderr, jitter) = match options.method {
        Method::Exact => {
            if plan.options.average == Average::Median {
                return Err(Error::field("options.average", "\"mean\" for method \"exact\" (the expected median is not linear in Σ); use method \"montecarlo\" for median averaging"));
            }
            (exact(cov, &plan), None, None)
        }
        Method::MonteCarlo { samples, seed } => {
            if samples < 2 {
                return Err(Error::field(
                    "options.samples",
                    "at least 2 Monte Carlo samples (for a standard error)",
                ));
            }
            let (psd, se, jitter) = monte_carlo(cov, plan.clone(), samples, seed, options.jitter)?;
            (psd, Some(se), Some(jitter))
        }
    };
    let total_power = total(&freq, &psd, &plan);
    Ok(UncertaintyPsd {
        freq,
        psd,
        stderr,
        total_power,
        jitter,
        noise_variance: cov.noise_variance,
        segments: plan.segments,
        nperseg: plan.nperseg,
    })
}

fn total(freq: &[f64], psd: &[f64], plan: &Plan) -> f64 {
    match plan.options.scaling {
        Scaling::Spectrum => psd.iter().sum(),
        Scaling::Density => {
            if plan.options.one_sided {
                cumulative_power(freq, psd, Some(IntegrationRule::Bins))
                    .map(|c| c.total)
                    .unwrap_or(f64::NAN)
            } else {
                psd.iter().sum::<f64>() / (plan.nfft as f64 * plan.options.dx)
            }
        }
    }
}

/// E[S_l] for every bin: scale·fold·u_lᴴ (PΣP) u_l, averaged over segments.
fn exact(cov: &Covariance, plan: &Plan) -> Vec<f64> {
    let (n, nfft, m) = (plan.nperseg, plan.nfft, cov.m);
    let fft = FftPlanner::new().plan_fft_forward(nfft);
    let mut scratch = vec![Complex64::new(0.0, 0.0); fft.get_inplace_scratch_len()];
    let mut row = vec![Complex64::new(0.0, 0.0); nfft];
    // e^{−i2πk/nfft}, k = 0..nfft: twiddle of bin l at sample n is roots[(l·n) mod nfft]
    let roots: Vec<Complex64> =
        (0..nfft).map(|k| Complex64::from_polar(1.0, -2.0 * PI * k as f64 / nfft as f64)).collect();
    let mut acc = vec![0.0; plan.bins];
    let mut c = vec![0.0; n * n];
    for s in 0..plan.segments.max(1) {
        let start = s * plan.step;
        for i in 0..n {
            c[i * n..(i + 1) * n]
                .copy_from_slice(&cov.data[(start + i) * m + start..(start + i) * m + start + n]);
        }
        project(&mut c, n, plan.options.detrend);
        for i in 0..n {
            let wi = plan.window[i];
            for j in 0..n {
                row[j] = Complex64::new(wi * c[i * n + j] * plan.window[j], 0.0);
            }
            row[n..].iter_mut().for_each(|v| *v = Complex64::new(0.0, 0.0));
            fft.process_with_scratch(&mut row, &mut scratch);
            for l in 0..plan.bins {
                let t = roots[(l * i) % nfft];
                acc[l] += (t * row[l].conj()).re;
            }
        }
    }
    let nseg = plan.segments.max(1) as f64;
    acc.iter().enumerate().map(|(l, a)| a.max(0.0) * plan.scale * plan.fold(l) / nseg).collect()
}

/// C ← P C P for the detrending projection P (symmetric, idempotent).
fn project(c: &mut [f64], n: usize, how: Detrend) {
    let basis: Vec<Vec<f64>> = match how {
        Detrend::None => return,
        Detrend::Constant => vec![vec![1.0 / (n as f64).sqrt(); n]],
        Detrend::Linear => {
            let mid = (n as f64 - 1.0) / 2.0;
            let t: Vec<f64> = (0..n).map(|k| k as f64 - mid).collect();
            let norm = t.iter().map(|v| v * v).sum::<f64>().sqrt();
            let mut b = vec![vec![1.0 / (n as f64).sqrt(); n]];
            if norm > 0.0 {
                b.push(t.iter().map(|v| v / norm).collect());
            }
            b
        }
    };
    // P C P = C − Q(QᵀC) − (CQ)Qᵀ + Q(QᵀCQ)Qᵀ with Q orthonormal
    let r = basis.len();
    let cq: Vec<Vec<f64>> = basis
        .iter()
        .map(|q| (0..n).map(|i| (0..n).map(|j| c[i * n + j] * q[j]).sum()).collect())
        .collect(); // C q_a (= (qᵀC)ᵀ)
    let qcq: Vec<Vec<f64>> = (0..r)
        .map(|a| (0..r).map(|b| (0..n).map(|i| basis[a][i] * cq[b][i]).sum()).collect())
        .collect();
    for i in 0..n {
        for j in 0..n {
            let mut v = c[i * n + j];
            for a in 0..r {
                v -= basis[a][i] * cq[a][j] + cq[a][i] * basis[a][j];
                for b in 0..r {
                    v += basis[a][i] * qcq[a][b] * basis[b][j];
                }
            }
            c[i * n + j] = v;
        }
    }
}

/// Algorithm 2: average of the estimator over `samples` draws of N(0, Σ).
fn monte_carlo(
    cov: &Covariance,
    plan: Plan,
    samples: usize,
    seed: u64,
    jitter: JitterPolicy,
) -> Result<(Vec<f64>, Vec<f64>, f64)> {
    let m = cov.m;
    check_dense("the Monte Carlo samples", m, samples, 2)?;
    let sigma = Mat::from_fn(m, m, |i, j| cov.data[i * m + j]);
    let chol = Cholesky::new(sigma.as_ref(), jitter, "the uncertainty covariance Σ on the grid")?;
    drop(sigma);
    // z drawn sample by sample (each sample's M values in turn), as GpModel::sample does
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let mut z = Mat::<f64>::zeros(m, samples);
    for i in 0..samples {
        for v in z.col_as_slice_mut(i) {
            *v = StandardNormal.sample(&mut rng);
        }
    }
    let mut y = Mat::<f64>::zeros(m, samples);
    tri_matmul(
        y.as_mut(),
        BlockStructure::Rectangular,
        Accum::Replace,
        chol.l(),
        BlockStructure::TriangularLower,
        z.as_ref(),
        BlockStructure::Rectangular,
        1.0,
        Par::Seq,
    );
    drop(z);
    let bins = plan.bins;
    let mut est = Estimator::new(plan);
    let mut one = vec![0.0; bins];
    // Welford's running mean and M2 per bin
    let mut mean = vec![0.0; bins];
    let mut m2 = vec![0.0; bins];
    for i in 0..samples {
        est.estimate(y.col_as_slice(i), &mut one);
        let k = (i + 1) as f64;
        for l in 0..bins {
            let d = one[l] - mean[l];
            mean[l] += d / k;
            m2[l] += d * (one[l] - mean[l]);
        }
    }
    let n = samples as f64;
    let stderr = m2.iter().map(|v| (v / (n - 1.0) / n).sqrt()).collect();
    Ok((mean, stderr, chol.jitter))
}
