//! The design metrics as functionals of the latent posterior covariance Σ on the evaluation
//! grid, and the linear map Aᵀ with m(Σ) = tr(Aᵀ Σ A) for the linear ones (module docs of
//! [`crate::plan`]).

use crate::error::{Error, Result};
use crate::points::Points;
use crate::spectra::estimator::{detrend, Plan};
use crate::spectra::uncertainty::{grid_spacing, uncertainty_psd, Covariance, UncertaintyOptions};
use rustfft::num_complex::Complex64;
use rustfft::{Fft, FftPlanner};
use std::sync::Arc;

/// Which design metric a plan minimises.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "camelCase")]
pub enum MetricKind {
    /// √(mean over the grid of the latent posterior variance).
    RmsStd,
    /// √(max over the grid of the latent posterior variance).
    MaxStd,
    /// P_t: the bins-rule integral of the exact expected uncertainty PSD (thesis §3.3.3).
    TotalPower,
    /// The same integral over the bins with f1 ≤ ξ_l ≤ f2.
    BandPower,
}

impl MetricKind {
    /// The name used in requests and results.
    pub fn name(self) -> &'static str {
        match self {
            MetricKind::RmsStd => "rmsStd",
            MetricKind::MaxStd => "maxStd",
            MetricKind::TotalPower => "totalPower",
            MetricKind::BandPower => "bandPower",
        }
    }

    /// Parse a request's `metric.type`.
    pub fn parse(s: &str, field: &str) -> Result<Self> {
        match s {
            "rmsStd" => Ok(MetricKind::RmsStd),
            "maxStd" => Ok(MetricKind::MaxStd),
            "totalPower" => Ok(MetricKind::TotalPower),
            "bandPower" => Ok(MetricKind::BandPower),
            _ => Err(Error::field(
                field,
                format!("\"rmsStd\", \"maxStd\", \"totalPower\" or \"bandPower\" (got \"{s}\")"),
            )),
        }
    }
}

/// A parsed metric: its kind, evaluation grid and, for the spectral metrics, the estimator
/// options of the exact uncertainty PSD (Algorithm 2's expectation) and the band.
#[derive(Clone, Debug, PartialEq)]
pub struct MetricSpec {
    /// The metric.
    pub kind: MetricKind,
    /// Evaluation grid; `None` means the candidates.
    pub grid: Option<Points>,
    /// [f1, f2] in cycles per input unit (bandPower only).
    pub band: Option<[f64; 2]>,
    /// Options of the uncertainty PSD (spectral metrics; method is always exact).
    pub psd: Option<UncertaintyOptions>,
}

/// The functional m(Σ) on a grid of G points, with what is needed to update it by rank 1.
pub(crate) enum Functional {
    /// m = mean var (value √m).
    Mean { g: usize },
    /// m = max var (value √m).
    Max,
    /// m = Σ_l c_l E|X_l|² + noise offset = ‖Aᵀ y‖² in expectation.
    Spectral(Box<Spectral>),
}

/// The windowed, detrended DFT per segment with weights c_l = scale·fold(l)·Δf/segments on the
/// bins counted by the metric (all, or the band): Aᵀ y = (√c_l Re X_l, √c_l Im X_l)_l.
pub(crate) struct Spectral {
    plan: Plan,
    fft: Arc<dyn Fft<f64>>,
    /// (bin, √c_l, has an imaginary part)
    bins: Vec<(usize, f64, bool)>,
    rows: usize,
    pub(crate) options: UncertaintyOptions,
    band: Option<[f64; 2]>,
}

impl Spectral {
    fn new(g: usize, options: &UncertaintyOptions, band: Option<[f64; 2]>) -> Result<Self> {
        let plan = Plan::new(g, &options.estimator, g).map_err(metric_field)?;
        if plan.options.average != crate::spectra::Average::Mean {
            return Err(Error::field(
                "metric.average",
                "\"mean\" (the expected median of χ² variates is not linear in Σ)",
            ));
        }
        let freq = plan.freq();
        if !plan.options.one_sided || plan.options.scaling != crate::spectra::Scaling::Density {
            return Err(Error::field(
                "metric.oneSided",
                "a one-sided density (the bins rule integrates one-sided densities)",
            ));
        }
        let df = 1.0 / (plan.nfft as f64 * plan.options.dx);
        let nseg = plan.segments.max(1) as f64;
        let mut bins = Vec::new();
        let mut rows = 0;
        for (l, f) in freq.iter().enumerate() {
            if let Some([a, b]) = band {
                if *f < a || *f > b {
                    continue;
                }
            }
            let c = plan.scale * plan.fold(l) * df / nseg;
            let imag = !(l == 0 || (plan.nfft % 2 == 0 && l == plan.nfft / 2));
            rows += plan.segments.max(1) * (1 + imag as usize);
            bins.push((l, c.sqrt(), imag));
        }
        if bins.is_empty() {
            return Err(Error::field(
                "metric.band",
                format!(
                    "a band containing at least one PSD bin (bins are {} apart from 0 to {})",
                    df,
                    freq.last().copied().unwrap_or(0.0)
                ),
            ));
        }
        let fft = FftPlanner::new().plan_fft_forward(plan.nfft);
        Ok(Spectral { plan, fft, bins, rows, options: options.clone(), band })
    }

    /// Aᵀ y for one grid vector y, written into `out` (length `rows`).
    pub(crate) fn apply(&self, y: &[f64], out: &mut [f64], buf: &mut Vec<Complex64>) {
        let p = &self.plan;
        let mut seg = vec![0.0; p.nperseg];
        let mut k = 0;
        buf.resize(p.nfft, Complex64::new(0.0, 0.0));
        for s in 0..p.segments.max(1) {
            let start = s * p.step;
            seg.copy_from_slice(&y[start..start + p.nperseg]);
            detrend(&mut seg, p.options.detrend);
            for (b, (v, w)) in buf.iter_mut().zip(seg.iter().zip(&p.window)) {
                *b = Complex64::new(v * w, 0.0);
            }
            for b in &mut buf[p.nperseg..] {
                *b = Complex64::new(0.0, 0.0);
            }
            self.fft.process(buf);
            for &(l, w, imag) in &self.bins {
                out[k] = w * buf[l].re;
                k += 1;
                if imag {
                    out[k] = w * buf[l].im;
                    k += 1;
                }
            }
        }
    }

    /// The metric of a grid covariance (latent, row-major G × G) through
    /// [`uncertainty_psd`]'s exact expectation, with σn² on the diagonal when the options
    /// include noise: the total, or the bins of the band, times Δf.
    pub(crate) fn value_of(&self, mut cov: Vec<f64>, g: usize, noise: f64) -> Result<f64> {
        let nv = if self.options.include_noise { noise } else { 0.0 };
        for i in 0..g {
            cov[i * g + i] += nv;
        }
        let c = Covariance { m: g, data: cov, noise_variance: nv };
        let psd = uncertainty_psd(&c, &self.options).map_err(metric_field)?;
        Ok(match self.band {
            None => psd.total_power,
            Some([a, b]) => {
                let df = psd.freq.get(1).copied().unwrap_or(0.0) - psd.freq[0];
                psd.freq
                    .iter()
                    .zip(&psd.psd)
                    .filter(|(f, _)| **f >= a && **f <= b)
                    .map(|(_, s)| s * df)
                    .sum()
            }
        })
    }
}

/// Errors of the shared PSD option parser name `options.*`; here they are `metric.*`.
pub(crate) fn metric_field(e: Error) -> Error {
    let fix = |f: String| {
        if let Some(rest) = f.strip_prefix("options") {
            format!("metric{rest}")
        } else {
            f
        }
    };
    match e {
        Error::InvalidField { field, expected } => {
            Error::InvalidField { field: fix(field), expected }
        }
        Error::ShapeMismatch { field, expected, found } => {
            Error::ShapeMismatch { field: fix(field), expected, found }
        }
        other => other,
    }
}

impl Functional {
    /// The functional of `spec` on a grid of `g` points (`grid` for the spacing check).
    pub(crate) fn new(spec: &MetricSpec, grid: &Points, grid_field: &str) -> Result<Self> {
        let g = grid.len();
        Ok(match spec.kind {
            MetricKind::RmsStd => Functional::Mean { g },
            MetricKind::MaxStd => Functional::Max,
            MetricKind::TotalPower | MetricKind::BandPower => {
                let mut options = spec
                    .psd
                    .clone()
                    .ok_or_else(|| Error::field("metric", "PSD options for a spectral metric"))?;
                if options.estimator.dx.is_nan() {
                    options.estimator.dx = grid_spacing(grid, grid_field)?;
                } else if grid.dims() == 1 {
                    // a 1-D grid must be equally spaced even when dx is given
                    grid_spacing(grid, grid_field)?;
                }
                if g < 2 {
                    return Err(Error::field(grid_field, "at least 2 grid points"));
                }
                let band = if spec.kind == MetricKind::BandPower {
                    Some(spec.band.ok_or_else(|| {
                        Error::field("metric.band", "[f1, f2] (cycles per input unit)")
                    })?)
                } else {
                    None
                };
                Functional::Spectral(Box::new(Spectral::new(g, &options, band)?))
            }
        })
    }

    /// Rows of Aᵀ (the length of each candidate's column in the greedy state).
    pub(crate) fn rows(&self, g: usize) -> usize {
        match self {
            Functional::Mean { .. } | Functional::Max => g,
            Functional::Spectral(s) => s.rows,
        }
    }

    /// Aᵀ y (rmsStd: y/√G; maxStd: y).
    pub(crate) fn apply(&self, y: &[f64], out: &mut [f64], buf: &mut Vec<Complex64>) {
        match self {
            Functional::Mean { g } => {
                let s = 1.0 / (*g as f64).sqrt();
                out.iter_mut().zip(y).for_each(|(o, v)| *o = v * s);
            }
            Functional::Max => out.copy_from_slice(y),
            Functional::Spectral(sp) => sp.apply(y, out, buf),
        }
    }

    /// The reported value of m: √m for the standard deviations, m for powers.
    pub(crate) fn report(&self, m: f64) -> f64 {
        match self {
            Functional::Mean { .. } | Functional::Max => m.max(0.0).sqrt(),
            Functional::Spectral(_) => m,
        }
    }
}
