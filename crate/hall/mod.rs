//! Hall-encoder decoding (thesis Appendix C.2–C.3).
//!
//! Two Hall sensors give an approximate sine d₁ and cosine d₂ of the motor phase ψ, which
//! turns once per rotor tooth. ψ = atan2(d₁, d₂) (eq. C.2), unwrapped and divided by the
//! number of teeth N gives the rotor angle φ (eq. C.3). Unwrapping takes the step between
//! consecutive samples to be the one in (−π, π], so it is right as long as the rotor moves
//! less than half a tooth (plus the noise) between samples — sample gaps shorter than half a
//! tooth are harmless, longer ones lose whole teeth.
//!
//! Amplitude, offset and phase errors of the two channels turn the Lissajous circle into an
//! ellipse and give a per-tooth error η_ψ; [`EllipseCorrection`] (Heydemann's least-squares
//! conic fit) estimates and removes them. [`tooth_error_stats`] gives the per-tooth error
//! against a reference encoder: the mean curve and 99 % band of Figure C.4.

use crate::error::{Error, Result};
use nalgebra::{Matrix5, Vector5};
use std::f64::consts::PI;

fn check_signals(d1: &[f64], d2: &[f64]) -> Result<()> {
    if d1.len() != d2.len() {
        return Err(Error::shape(
            "d2",
            format!("{} samples like d1", d1.len()),
            format!("{} samples", d2.len()),
        ));
    }
    if d1.is_empty() {
        return Err(Error::field("d1", "at least one sample"));
    }
    for (name, v) in [("d1", d1), ("d2", d2)] {
        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
            return Err(Error::field(format!("{name}[{i}]"), "a finite number"));
        }
    }
    if let Some(i) = d1.iter().zip(d2).position(|(a, b)| *a == 0.0 && *b == 0.0) {
        return Err(Error::field(
            format!("d1[{i}]"),
            "a sample with d1 and d2 not both zero (atan2(0, 0) has no phase)",
        ));
    }
    Ok(())
}

fn check_teeth(teeth: f64) -> Result<usize> {
    if !(teeth.is_finite() && teeth >= 1.0 && teeth.fract() == 0.0 && teeth <= 1e6) {
        return Err(Error::field("teeth", "a whole number of rotor teeth ≥ 1"));
    }
    Ok(teeth as usize)
}

/// Wrap an angle to (−π, π].
pub fn wrap(a: f64) -> f64 {
    let w = a - 2.0 * PI * (a / (2.0 * PI)).round();
    if w <= -PI {
        w + 2.0 * PI
    } else {
        w
    }
}

/// Unwrap a phase sequence: each step is taken as the equivalent step in (−π, π]
/// (Matlab's `unwrap` with its default tolerance π).
pub fn unwrap(psi: &[f64]) -> Vec<f64> {
    let mut out = Vec::with_capacity(psi.len());
    let mut acc = 0.0;
    for (k, &p) in psi.iter().enumerate() {
        if k == 0 {
            acc = p;
        } else {
            acc += wrap(p - psi[k - 1]);
        }
        out.push(acc);
    }
    out
}

/// Relative motor phase ψ = atan2(d₁, d₂) ∈ (−π, π] (eq. C.2).
pub fn motor_phase(d1: &[f64], d2: &[f64]) -> Result<Vec<f64>> {
    check_signals(d1, d2)?;
    Ok(d1.iter().zip(d2).map(|(s, c)| s.atan2(*c)).collect())
}

/// Rotor angle φ = unwrap(ψ)/N (eq. C.3), radians.
pub fn hall_angle(d1: &[f64], d2: &[f64], teeth: f64) -> Result<Vec<f64>> {
    let n = check_teeth(teeth)?;
    let psi = motor_phase(d1, d2)?;
    Ok(unwrap(&psi).into_iter().map(|p| p / n as f64).collect())
}

/// Channel imperfections of the Lissajous ellipse: d₂ = o₂ + A₂ cos ψ,
/// d₁ = o₁ + A₁ sin(ψ + δ).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
#[serde(rename_all = "camelCase")]
pub struct EllipseCorrection {
    /// Offset o₁ of the sine channel d₁.
    pub offset_sin: f64,
    /// Offset o₂ of the cosine channel d₂.
    pub offset_cos: f64,
    /// Amplitude A₁ of the sine channel d₁.
    pub amplitude_sin: f64,
    /// Amplitude A₂ of the cosine channel d₂.
    pub amplitude_cos: f64,
    /// δ, radians.
    pub phase: f64,
}

impl EllipseCorrection {
    /// Least-squares conic a u² + b uv + c v² + d u + e v = 1 through (u, v) = (d₂, d₁)
    /// (Heydemann 1981), converted to offsets, amplitudes and the phase error. The samples
    /// should cover at least one full tooth.
    pub fn fit(d1: &[f64], d2: &[f64]) -> Result<Self> {
        check_signals(d1, d2)?;
        if d1.len() < 5 {
            return Err(Error::field("d1", "at least 5 samples to fit the Lissajous ellipse"));
        }
        // Work in units of the signal scale so the normal equations are well conditioned.
        let scale = d1.iter().chain(d2).fold(0.0_f64, |m, x| m.max(x.abs()));
        let mut ata = Matrix5::<f64>::zeros();
        let mut atb = Vector5::<f64>::zeros();
        for (s, c) in d1.iter().zip(d2) {
            let (u, v) = (c / scale, s / scale);
            let row = Vector5::new(u * u, u * v, v * v, u, v);
            ata += row * row.transpose();
            atb += row;
        }
        let not_ellipse = || {
            Error::field("d1", "signals whose Lissajous figure (d2, d1) is an ellipse around a full tooth (the conic fit failed)")
        };
        let p = ata.lu().solve(&atb).ok_or_else(not_ellipse)?;
        let (a, b, c, d, e) = (p[0], p[1], p[2], p[3], p[4]);
        let disc = 4.0 * a * c - b * b;
        if !(disc > 0.0 && a > 0.0) {
            return Err(not_ellipse());
        }
        // Centre: the gradient of the conic vanishes.
        let u0 = (b * e - 2.0 * c * d) / disc;
        let v0 = (b * d - 2.0 * a * e) / disc;
        let k = 1.0 + a * u0 * u0 + b * u0 * v0 + c * v0 * v0;
        if !(k > 0.0) {
            return Err(not_ellipse());
        }
        // (u'/A_u)² + (v'/A_v)² − 2 sinδ u'v'/(A_u A_v) = cos²δ  ⇔  (a u'² + b u'v' + c v'²)/k = 1.
        let sin_delta = -b / (2.0 * (a * c).sqrt());
        let cos_delta = (1.0 - sin_delta * sin_delta).sqrt();
        let amp_u = (k / a).sqrt() / cos_delta;
        let amp_v = (k / c).sqrt() / cos_delta;
        let out = EllipseCorrection {
            offset_sin: v0 * scale,
            offset_cos: u0 * scale,
            amplitude_sin: amp_v * scale,
            amplitude_cos: amp_u * scale,
            phase: sin_delta.asin(),
        };
        if ![out.offset_sin, out.offset_cos, out.amplitude_sin, out.amplitude_cos, out.phase]
            .iter()
            .all(|x| x.is_finite())
        {
            return Err(not_ellipse());
        }
        Ok(out)
    }

    /// The corrected motor phase of one sample.
    pub fn phase_of(&self, d1: f64, d2: f64) -> f64 {
        let cos_psi = (d2 - self.offset_cos) / self.amplitude_cos;
        let (sd, cd) = self.phase.sin_cos();
        let sin_psi = ((d1 - self.offset_sin) / self.amplitude_sin - cos_psi * sd) / cd;
        sin_psi.atan2(cos_psi)
    }
}

/// Rotor angle after removing the fitted channel errors: φ = unwrap(ψ̂)/N.
pub fn hall_angle_corrected(
    d1: &[f64],
    d2: &[f64],
    teeth: f64,
) -> Result<(Vec<f64>, EllipseCorrection)> {
    let n = check_teeth(teeth)?;
    let corr = EllipseCorrection::fit(d1, d2)?;
    let psi: Vec<f64> = d1.iter().zip(d2).map(|(s, c)| corr.phase_of(*s, *c)).collect();
    Ok((unwrap(&psi).into_iter().map(|p| p / n as f64).collect(), corr))
}

/// Per-tooth error of a Hall angle against a reference encoder (Figure C.4), in motor-phase
/// radians (divide by N for rotor radians): η_ψ = wrap(N φ_ref − N φ_hall) binned by the Hall
/// motor phase ψ = wrap(N φ_hall).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
#[serde(rename_all = "camelCase")]
pub struct ToothErrorStats {
    /// Bin centres in ψ ∈ (−π, π].
    pub psi: Vec<f64>,
    /// Number of samples per bin.
    pub count: Vec<usize>,
    /// Mean error per bin (`None` for an empty bin).
    pub mean: Vec<Option<f64>>,
    /// Empirical 0.5 % and 99.5 % quantiles per bin: the 99 % band.
    pub lower: Vec<Option<f64>>,
    /// Upper end (99.5 % quantile) of the band per bin.
    pub upper: Vec<Option<f64>>,
    /// Mean error of each tooth (tooth k spans N φ_hall ∈ [2πk, 2π(k+1)) modulo N).
    pub tooth_mean: Vec<Option<f64>>,
    /// RMS of η_ψ over all samples.
    pub rms: f64,
}

/// Bin the per-tooth error of `phi_hall` against `phi_ref` (both radians) for a sensor of `teeth` teeth into `bins` bins of motor phase (Figure C.4).
pub fn tooth_error_stats(
    phi_hall: &[f64],
    phi_ref: &[f64],
    teeth: f64,
    bins: usize,
) -> Result<ToothErrorStats> {
    let n = check_teeth(teeth)?;
    if phi_hall.len() != phi_ref.len() {
        return Err(Error::shape(
            "reference",
            format!("{} samples like the Hall angle", phi_hall.len()),
            format!("{} samples", phi_ref.len()),
        ));
    }
    if phi_hall.is_empty() {
        return Err(Error::field("hall", "at least one sample"));
    }
    for (name, v) in [("hall", phi_hall), ("reference", phi_ref)] {
        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
            return Err(Error::field(format!("{name}[{i}]"), "a finite angle in radians"));
        }
    }
    if !(1..=100_000).contains(&bins) {
        return Err(Error::field("bins", "a number of phase bins between 1 and 100000"));
    }
    let nf = n as f64;
    let mut per_bin: Vec<Vec<f64>> = vec![Vec::new(); bins];
    let mut per_tooth: Vec<(f64, usize)> = vec![(0.0, 0); n];
    let mut sq = 0.0;
    for (h, r) in phi_hall.iter().zip(phi_ref) {
        let psi = wrap(nf * h);
        let eta = wrap(nf * r - nf * h);
        sq += eta * eta;
        let b = (((psi + PI) / (2.0 * PI)) * bins as f64).floor() as isize;
        per_bin[b.clamp(0, bins as isize - 1) as usize].push(eta);
        let tooth = ((nf * h / (2.0 * PI)).floor() as i64).rem_euclid(n as i64) as usize;
        per_tooth[tooth].0 += eta;
        per_tooth[tooth].1 += 1;
    }
    let mut out = ToothErrorStats {
        psi: vec![],
        count: vec![],
        mean: vec![],
        lower: vec![],
        upper: vec![],
        tooth_mean: vec![],
        rms: (sq / phi_hall.len() as f64).sqrt(),
    };
    for (b, mut v) in per_bin.into_iter().enumerate() {
        out.psi.push(-PI + (b as f64 + 0.5) * 2.0 * PI / bins as f64);
        out.count.push(v.len());
        if v.is_empty() {
            out.mean.push(None);
            out.lower.push(None);
            out.upper.push(None);
            continue;
        }
        v.sort_by(|a, b| a.total_cmp(b));
        out.mean.push(Some(v.iter().sum::<f64>() / v.len() as f64));
        out.lower.push(Some(quantile(&v, 0.005)));
        out.upper.push(Some(quantile(&v, 0.995)));
    }
    out.tooth_mean =
        per_tooth.into_iter().map(|(s, c)| if c > 0 { Some(s / c as f64) } else { None }).collect();
    Ok(out)
}

/// Linear-interpolated quantile of sorted data (numpy's default "linear" method).
fn quantile(sorted: &[f64], q: f64) -> f64 {
    let pos = q * (sorted.len() - 1) as f64;
    let i = pos.floor() as usize;
    let j = (i + 1).min(sorted.len() - 1);
    sorted[i] + (pos - i as f64) * (sorted[j] - sorted[i])
}
