//! Welch's averaged periodogram and the periodogram, with scipy.signal's conventions exactly
//! (`scipy.signal.welch` / `periodogram`, scipy 1.17): periodic windows, segments of `nperseg`
//! samples every `nperseg − noverlap`, per-segment detrending, density scaling
//! 1/(fs·Σw²) or spectrum scaling 1/(Σw)², one-sided doubling of every bin but DC and (even
//! nfft) Nyquist, and mean or bias-corrected median averaging.
//!
//! With the boxcar window and one segment this is step 3–4 of Algorithm 2,
//! S_l = (Δx/M)|F_l|², doubled for the one-sided estimate.

use crate::error::{Error, Result};
use rustfft::num_complex::Complex64;
use rustfft::{Fft, FftPlanner};
use std::f64::consts::PI;
use std::sync::Arc;

/// The data window of each segment.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Window {
    /// Periodic Hann, 0.5 − 0.5 cos(2πn/N) (scipy's `get_window('hann', N)`).
    Hann,
    /// Periodic Hamming, 0.54 − 0.46 cos(2πn/N).
    Hamming,
    /// Rectangular.
    Boxcar,
}

impl Window {
    /// Parse `hann`, `hamming` or `boxcar`; `field` names it in errors.
    pub fn parse(s: &str, field: &str) -> Result<Self> {
        match s {
            "hann" | "hanning" => Ok(Window::Hann),
            "hamming" => Ok(Window::Hamming),
            "boxcar" | "rectangular" | "none" => Ok(Window::Boxcar),
            _ => Err(Error::field(
                field,
                format!("\"hann\", \"hamming\" or \"boxcar\" (got \"{s}\")"),
            )),
        }
    }
    /// The window's N samples.
    pub fn samples(self, n: usize) -> Vec<f64> {
        (0..n)
            .map(|k| {
                let c = (2.0 * PI * k as f64 / n as f64).cos();
                match self {
                    Window::Hann => 0.5 - 0.5 * c,
                    Window::Hamming => 0.54 - 0.46 * c,
                    Window::Boxcar => 1.0,
                }
            })
            .collect()
    }
}

/// What is removed from each segment before its DFT.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Detrend {
    /// The segment's mean.
    Constant,
    /// The segment's least-squares line.
    Linear,
    /// Nothing.
    None,
}

impl Detrend {
    /// Parse `constant`, `linear` or `none`; `field` names it in errors.
    pub fn parse(s: &str, field: &str) -> Result<Self> {
        match s {
            "constant" => Ok(Detrend::Constant),
            "linear" => Ok(Detrend::Linear),
            "none" | "false" => Ok(Detrend::None),
            _ => Err(Error::field(
                field,
                format!("\"constant\", \"linear\" or \"none\" (got \"{s}\")"),
            )),
        }
    }
}

/// How |X_l|² is scaled.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scaling {
    /// Power spectral density, units²/(cycles per unit).
    Density,
    /// Power spectrum, units² per bin.
    Spectrum,
}

/// How the segments' periodograms are combined.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Average {
    /// Mean over segments.
    Mean,
    /// Median over segments divided by scipy's `_median_bias` (the median of a χ²₂ periodogram
    /// bin is biased low).
    Median,
}

/// Options of the estimator. `nperseg: None` means scipy's default 256 (capped at the signal
/// length) for `welch`, the whole signal for `periodogram` and `uncertainty_psd`.
#[derive(Clone, Debug, PartialEq)]
pub struct EstimatorOptions {
    /// Sample spacing Δx (1/fs).
    pub dx: f64,
    /// Samples per segment.
    pub nperseg: Option<usize>,
    /// Default nperseg/2 (rounded down).
    pub noverlap: Option<usize>,
    /// FFT length ≥ nperseg (zero padding); default nperseg.
    pub nfft: Option<usize>,
    /// Window of each segment.
    pub window: Window,
    /// Detrending of each segment.
    pub detrend: Detrend,
    /// Density or spectrum scaling.
    pub scaling: Scaling,
    /// Mean or median over segments.
    pub average: Average,
    /// One-sided (non-negative frequencies, doubled) or two-sided.
    pub one_sided: bool,
}

impl Default for EstimatorOptions {
    /// scipy.signal.welch's defaults.
    fn default() -> Self {
        EstimatorOptions {
            dx: 1.0,
            nperseg: None,
            noverlap: None,
            nfft: None,
            window: Window::Hann,
            detrend: Detrend::Constant,
            scaling: Scaling::Density,
            average: Average::Mean,
            one_sided: true,
        }
    }
}

/// A spectrum estimate: frequencies and values.
#[derive(Clone, Debug, PartialEq)]
pub struct Spectrum {
    /// Frequencies, cycles per unit of the sample spacing.
    pub freq: Vec<f64>,
    /// PSD (or power spectrum) per frequency.
    pub psd: Vec<f64>,
}

/// The resolved segmentation of a signal of `n` samples.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    /// Samples per segment.
    pub nperseg: usize,
    /// Samples between segment starts (nperseg − noverlap).
    pub step: usize,
    /// FFT length.
    pub nfft: usize,
    /// Number of segments.
    pub segments: usize,
    /// The window's nperseg samples.
    pub window: Vec<f64>,
    /// Factor on |X_l|²: 1/(fs·Σw²) or 1/(Σw)².
    pub scale: f64,
    /// Number of output frequency bins.
    pub bins: usize,
    /// The options the plan was resolved from.
    pub options: EstimatorOptions,
}

impl Plan {
    /// scipy's argument checks and defaults, with our field names in the errors.
    pub fn new(n: usize, options: &EstimatorOptions, default_nperseg: usize) -> Result<Self> {
        if n == 0 {
            return Err(Error::field("signal", "at least one sample"));
        }
        if !(options.dx.is_finite() && options.dx > 0.0) {
            return Err(Error::field(
                "options.dx",
                format!("a finite sample spacing > 0 (got {})", options.dx),
            ));
        }
        let nperseg = options.nperseg.unwrap_or(default_nperseg).min(n);
        if nperseg == 0 {
            return Err(Error::field("options.nperseg", "a positive segment length"));
        }
        let nfft = options.nfft.unwrap_or(nperseg);
        if nfft < nperseg {
            return Err(Error::field(
                "options.nfft",
                format!("an FFT length >= nperseg ({nperseg}), got {nfft}"),
            ));
        }
        if nfft > 1 << 26 {
            return Err(Error::field("options.nfft", "at most 2^26"));
        }
        let noverlap = options.noverlap.unwrap_or(nperseg / 2);
        if noverlap >= nperseg {
            return Err(Error::field(
                "options.noverlap",
                format!("fewer than nperseg ({nperseg}) samples, got {noverlap}"),
            ));
        }
        let step = nperseg - noverlap;
        let segments = (n - noverlap) / step;
        let window = options.window.samples(nperseg);
        let scale = match options.scaling {
            Scaling::Density => options.dx / window.iter().map(|w| w * w).sum::<f64>(),
            Scaling::Spectrum => 1.0 / window.iter().sum::<f64>().powi(2),
        };
        let bins = if options.one_sided { nfft / 2 + 1 } else { nfft };
        Ok(Plan { nperseg, step, nfft, segments, window, scale, bins, options: options.clone() })
    }

    /// Frequencies of the bins: rfftfreq (one-sided) or fftfreq order (two-sided), cycles per
    /// unit of input.
    pub fn freq(&self) -> Vec<f64> {
        let df = 1.0 / (self.nfft as f64 * self.options.dx);
        (0..self.bins)
            .map(|k| {
                if !self.options.one_sided && k > (self.nfft - 1) / 2 {
                    (k as f64 - self.nfft as f64) * df
                } else {
                    k as f64 * df
                }
            })
            .collect()
    }

    /// One-sided doubling per bin: every bin but DC and, for even nfft, Nyquist.
    pub fn fold(&self, k: usize) -> f64 {
        if !self.options.one_sided || k == 0 || (self.nfft % 2 == 0 && k == self.nfft / 2) {
            1.0
        } else {
            2.0
        }
    }
}

/// Reusable FFT state for many signals of the same plan.
pub struct Estimator {
    /// The segmentation every signal is estimated with.
    pub plan: Plan,
    fft: Arc<dyn Fft<f64>>,
    buf: Vec<Complex64>,
    scratch: Vec<Complex64>,
    seg: Vec<f64>,
    per_segment: Vec<f64>,
}

impl Estimator {
    /// An estimator for signals segmented by `plan`.
    pub fn new(plan: Plan) -> Self {
        let fft = FftPlanner::new().plan_fft_forward(plan.nfft);
        let scratch = vec![Complex64::new(0.0, 0.0); fft.get_inplace_scratch_len()];
        let buf = vec![Complex64::new(0.0, 0.0); plan.nfft];
        let per_segment = Vec::with_capacity(plan.segments * plan.bins);
        let seg = vec![0.0; plan.nperseg];
        Estimator { plan, fft, buf, scratch, seg, per_segment }
    }

    /// The estimate for one signal (length as planned), written into `out` (plan.bins).
    pub fn estimate(&mut self, x: &[f64], out: &mut [f64]) {
        let p = &self.plan;
        self.per_segment.clear();
        for s in 0..p.segments.max(1) {
            let start = s * p.step;
            self.seg.copy_from_slice(&x[start..start + p.nperseg]);
            detrend(&mut self.seg, p.options.detrend);
            for (b, (v, w)) in self.buf.iter_mut().zip(self.seg.iter().zip(&p.window)) {
                *b = Complex64::new(v * w, 0.0);
            }
            for b in &mut self.buf[p.nperseg..] {
                *b = Complex64::new(0.0, 0.0);
            }
            self.fft.process_with_scratch(&mut self.buf, &mut self.scratch);
            for k in 0..p.bins {
                self.per_segment.push(self.buf[k].norm_sqr() * p.scale * p.fold(k));
            }
        }
        let nseg = p.segments.max(1);
        match p.options.average {
            Average::Mean => {
                for k in 0..p.bins {
                    out[k] = (0..nseg).map(|s| self.per_segment[s * p.bins + k]).sum::<f64>()
                        / nseg as f64;
                }
            }
            Average::Median => {
                let bias = if nseg > 1 { median_bias(nseg) } else { 1.0 };
                let mut col = vec![0.0; nseg];
                for k in 0..p.bins {
                    for s in 0..nseg {
                        col[s] = self.per_segment[s * p.bins + k];
                    }
                    out[k] = median(&mut col) / bias;
                }
            }
        }
    }
}

/// scipy.signal._spectral_py._median_bias: 1 + Σ_{i=1}^{(n−1)/2} (1/(2i+1) − 1/(2i)).
pub fn median_bias(n: usize) -> f64 {
    1.0 + (1..=(n - 1) / 2).map(|i| 1.0 / (2 * i + 1) as f64 - 1.0 / (2 * i) as f64).sum::<f64>()
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(|a, b| a.partial_cmp(b).unwrap_or(std::cmp::Ordering::Equal));
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// scipy.signal.detrend on one segment: remove the mean, or the least-squares line.
pub fn detrend(x: &mut [f64], how: Detrend) {
    let n = x.len() as f64;
    match how {
        Detrend::None => {}
        Detrend::Constant => {
            let m = x.iter().sum::<f64>() / n;
            x.iter_mut().for_each(|v| *v -= m);
        }
        Detrend::Linear => {
            if x.len() < 2 {
                x.iter_mut().for_each(|v| *v = 0.0);
                return;
            }
            // centred abscissa t_k = k − (n−1)/2 makes the normal equations diagonal
            let c = (n - 1.0) / 2.0;
            let m = x.iter().sum::<f64>() / n;
            let stt: f64 = (0..x.len()).map(|k| (k as f64 - c).powi(2)).sum();
            let sty: f64 = x.iter().enumerate().map(|(k, v)| (k as f64 - c) * v).sum();
            let slope = sty / stt;
            x.iter_mut().enumerate().for_each(|(k, v)| *v -= m + slope * (k as f64 - c));
        }
    }
}

fn check_signal(x: &[f64]) -> Result<()> {
    if let Some(i) = x.iter().position(|v| !v.is_finite()) {
        return Err(Error::field(
            format!("signal[{i}]"),
            format!("a finite number (got {})", x[i]),
        ));
    }
    Ok(())
}

/// `scipy.signal.welch(x, fs=1/dx, ...)`.
pub fn welch(x: &[f64], options: &EstimatorOptions) -> Result<Spectrum> {
    check_signal(x)?;
    let plan = Plan::new(x.len(), options, 256)?;
    let freq = plan.freq();
    let mut psd = vec![0.0; plan.bins];
    Estimator::new(plan).estimate(x, &mut psd);
    Ok(Spectrum { freq, psd })
}

/// `scipy.signal.periodogram(x, fs=1/dx, window, nfft, detrend, ...)`: one segment of the whole
/// signal (the first nfft samples when nfft is shorter), boxcar by default.
pub fn periodogram(x: &[f64], options: &EstimatorOptions) -> Result<Spectrum> {
    check_signal(x)?;
    let mut o = options.clone();
    let x = match o.nfft {
        Some(nfft) if nfft < x.len() && nfft > 0 => {
            o.nfft = None;
            &x[..nfft]
        }
        _ => x,
    };
    o.nperseg = Some(x.len());
    o.noverlap = Some(0);
    let plan = Plan::new(x.len(), &o, x.len())?;
    let freq = plan.freq();
    let mut psd = vec![0.0; plan.bins];
    Estimator::new(plan).estimate(x, &mut psd);
    Ok(Spectrum { freq, psd })
}
