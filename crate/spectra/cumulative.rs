//! Total power P_t, cumulative power spectrum and RMS of a one-sided PSD (thesis §3.1.1,
//! Procedure 2; P_t of Figure 3.10).
//!
//! The cumulative power runs from low to high frequency: C(f_k) = power in [0, f_k], so
//! C(f_max) = P_t and √C(f_max) is the RMS (the 1σ level of a zero-mean process; 2σ and 3σ
//! are reported as multiples). Two rules:
//! - `Bins`: C(f_k) = Σ_{l≤k} S_l·Δf for estimator output on a uniform grid starting at 0 —
//!   with scipy's one-sided doubling this is Parseval's sum (for the boxcar periodogram it is
//!   exactly the mean square of the signal).
//! - `Trapezoid`: for PSD models on arbitrary (e.g. logarithmic) grids.
//!
//! The default is `Bins` for a uniform grid from 0, `Trapezoid` otherwise; the rule used is
//! reported.

use crate::error::{Error, Result};

/// How the cumulative power integrates a PSD.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum IntegrationRule {
    /// C(f_k) = Σ_{l≤k} S_l·Δf, for estimator output on a uniform grid from 0.
    Bins,
    /// The trapezoid rule, for PSD models on arbitrary grids.
    Trapezoid,
}

impl IntegrationRule {
    /// Parse `bins` or `trapezoid`; `field` names it in errors.
    pub fn parse(s: &str, field: &str) -> Result<Self> {
        match s {
            "bins" => Ok(IntegrationRule::Bins),
            "trapezoid" => Ok(IntegrationRule::Trapezoid),
            _ => Err(Error::field(field, format!("\"bins\" or \"trapezoid\" (got \"{s}\")"))),
        }
    }
    /// The rule's name as [`IntegrationRule::parse`] reads it.
    pub fn name(self) -> &'static str {
        match self {
            IntegrationRule::Bins => "bins",
            IntegrationRule::Trapezoid => "trapezoid",
        }
    }
}

/// The cumulative power spectrum of a PSD, its total P_t and RMS.
#[derive(Clone, Debug, PartialEq)]
pub struct CumulativePower {
    /// C(f_k), low → high frequency.
    pub cumulative: Vec<f64>,
    /// P_t = C(f_max).
    pub total: f64,
    /// √P_t (1σ).
    pub rms: f64,
    /// The rule that was used.
    pub rule: IntegrationRule,
}

fn uniform_from_zero(freq: &[f64]) -> bool {
    if freq.len() < 2 || freq[0] != 0.0 {
        return false;
    }
    let df = freq[1] - freq[0];
    df > 0.0 && freq.windows(2).all(|w| ((w[1] - w[0]) - df).abs() <= 1e-9 * df)
}

/// Check a (freq, psd) pair: same length, finite, increasing frequencies, psd >= 0.
pub fn check_psd(freq: &[f64], psd: &[f64], field: &str) -> Result<()> {
    let field = if field.is_empty() { String::new() } else { format!("{field}.") };
    if freq.len() != psd.len() {
        return Err(Error::shape(
            format!("{field}psd"),
            format!("{} values, one per frequency", freq.len()),
            psd.len().to_string(),
        ));
    }
    if freq.is_empty() {
        return Err(Error::field(format!("{field}freq"), "at least one frequency"));
    }
    for (i, f) in freq.iter().enumerate() {
        if !f.is_finite() || *f < 0.0 {
            return Err(Error::field(
                format!("{field}freq[{i}]"),
                format!("a finite frequency >= 0 (one-sided), got {f}"),
            ));
        }
        if i > 0 && *f <= freq[i - 1] {
            return Err(Error::field(
                format!("{field}freq[{i}]"),
                "strictly increasing frequencies",
            ));
        }
    }
    if let Some(i) = psd.iter().position(|v| !v.is_finite() || *v < 0.0) {
        return Err(Error::field(
            format!("{field}psd[{i}]"),
            format!("a finite PSD value >= 0, got {}", psd[i]),
        ));
    }
    Ok(())
}

/// Cumulative power C(f_k), P_t and RMS of a one-sided PSD; `rule: None` chooses `Bins` for a uniform grid from 0, `Trapezoid` otherwise.
pub fn cumulative_power(
    freq: &[f64],
    psd: &[f64],
    rule: Option<IntegrationRule>,
) -> Result<CumulativePower> {
    check_psd(freq, psd, "")?;
    let rule = rule.unwrap_or(if uniform_from_zero(freq) {
        IntegrationRule::Bins
    } else {
        IntegrationRule::Trapezoid
    });
    let mut cumulative = Vec::with_capacity(freq.len());
    match rule {
        IntegrationRule::Bins => {
            if !uniform_from_zero(freq) {
                return Err(Error::field("rule", "\"trapezoid\" for frequencies that are not a uniform grid starting at 0 (\"bins\" needs estimator bins)"));
            }
            let df = freq[1] - freq[0];
            let mut c = 0.0;
            for s in psd {
                c += s * df;
                cumulative.push(c);
            }
        }
        IntegrationRule::Trapezoid => {
            let mut c = 0.0;
            cumulative.push(0.0);
            for k in 1..freq.len() {
                c += 0.5 * (psd[k] + psd[k - 1]) * (freq[k] - freq[k - 1]);
                cumulative.push(c);
            }
        }
    }
    let total = *cumulative.last().unwrap_or(&0.0);
    Ok(CumulativePower { cumulative, total, rms: total.sqrt(), rule })
}
