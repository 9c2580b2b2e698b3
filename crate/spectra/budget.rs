//! Dynamic error budget (Procedure 2) of a feedback loop with plant P and controller C:
//! S = 1/(1+PC), T = PC/(1+PC) = 1 − S, PS = P/(1+PC), and per thesis eq. 3.1–3.3
//!
//!   e_p = S r − S ε − S d_y − PS d_u       (performance error, eq. 3.1)
//!   e_k = ε                                (knowledge error, eq. 3.2)
//!   e_t = S r − T ε − S d_y − PS d_u       (total error, eq. 3.3)
//!
//! for sources at the reference r, the plant input d_u, the output d_y and the sensor ε. Each
//! source is a stationary one-sided PSD S_src(f) in units²/Hz; its contribution to an error is
//! |H(i2πf)|²·S_src(f). The sources are taken as mutually uncorrelated, so contributions add
//! in power (PSDs and variances sum); within one sensor source e_p = −Sε and e_k = ε are
//! correlated, so var(e_t) is not var(e_p) + var(e_k). Variances are trapezoidal integrals
//! over the budget's frequency grid, which should span the sources' bandwidth.
//!
//! Lines: periodic and constant kernel sources are sums of sinusoids and offsets (their
//! spectrum is Dirac lines, §3.1.1 assumption 3 keeps them out of PSDs); a line of power P at
//! f contributes |H(i2πf)|²·P to an error's variance, carried beside its PSD.
//!
//! Requirement (Procedure 2 steps 4–5): e_t's rms, variance or PSD mask over a band; the
//! verdict gives the margin, each source's share of the allowed variance and the factor by
//! which that source alone would have to shrink for the total to pass.

use super::cumulative::{check_psd, cumulative_power, IntegrationRule};
use super::kernel_psd::{kernel_psd, KernelPsdOptions};
use super::transfer::TransferFunction;
use crate::error::{Error, Result};
use crate::points::Points;
use rustfft::num_complex::Complex64;
use serde_json::Value;

/// Where a source enters the loop (thesis Fig. 3.1 / eq. 3.1–3.3).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Injection {
    /// The reference r (reaches e_t through S).
    Reference,
    /// The plant input d_u (reaches e_t through PS).
    Input,
    /// The plant output d_y (reaches e_t through S).
    Output,
    /// The sensor ε, e.g. calibration uncertainty (reaches e_t through T, e_k directly).
    Sensor,
}

impl Injection {
    /// The JSON name: "reference", "input", "output" or "sensor".
    pub fn name(self) -> &'static str {
        match self {
            Injection::Reference => "reference",
            Injection::Input => "input",
            Injection::Output => "output",
            Injection::Sensor => "sensor",
        }
    }
}

/// One error source of the budget.
#[derive(Clone, Debug, PartialEq)]
pub struct Source {
    /// Its name (as given; it labels the contribution and the ranking).
    pub name: String,
    /// Where it enters the loop.
    pub at: Injection,
    /// One-sided PSD on the budget grid.
    pub psd: Vec<f64>,
    /// Spectral lines [frequency (Hz), power] of a periodic or constant kernel source: pure
    /// sinusoids and offsets, whose variance sits at single frequencies.
    pub lines: Vec<[f64; 2]>,
}

/// A parsed budget request (Procedure 2 steps 1–4).
#[derive(Clone, Debug, PartialEq)]
pub struct BudgetSpec {
    /// The frequency grid (Hz, increasing) every PSD is evaluated on.
    pub freq: Vec<f64>,
    /// The plant P.
    pub plant: TransferFunction,
    /// The controller C.
    pub controller: TransferFunction,
    /// The error sources, taken as mutually uncorrelated.
    pub sources: Vec<Source>,
    /// Procedure 2 step 4: the requirement the total error is checked against.
    pub requirement: Option<Requirement>,
    /// What parsing noticed (e.g. a band clipped to the grid); passed on to the result.
    pub warnings: Vec<String>,
}

/// An error signal (or one source's part of it): its PSD, variance and rms.
#[derive(Clone, Debug, PartialEq)]
pub struct ErrorPart {
    /// One-sided PSD on the budget grid (units²/Hz).
    pub psd: Vec<f64>,
    /// ∫ psd df (trapezoid over the grid) plus the powers of the lines.
    pub variance: f64,
    /// √variance.
    pub rms: f64,
    /// Lines [frequency (Hz), power] after the loop's |H(i2πf)|².
    pub lines: Vec<[f64; 2]>,
}

/// One source's contribution to the errors.
#[derive(Clone, Debug, PartialEq)]
pub struct Contribution {
    /// The source's name.
    pub name: String,
    /// Where it enters.
    pub at: Injection,
    /// To the total error e_t.
    pub total: ErrorPart,
    /// To the performance error e_p (eq. 3.1).
    pub performance: ErrorPart,
    /// To the knowledge error e_k (eq. 3.2; zero unless the source is at the sensor).
    pub knowledge: ErrorPart,
    /// Share of var(e_t).
    pub share: f64,
    /// 1 = largest contributor to var(e_t).
    pub rank: usize,
}

/// The budget (Procedure 2 step 3) and, with a requirement, its verdict (steps 4–5).
#[derive(Clone, Debug, PartialEq)]
pub struct BudgetResult {
    /// The frequency grid (Hz).
    pub freq: Vec<f64>,
    /// S(i2πf) = 1/(1+PC).
    pub sensitivity: Vec<Complex64>,
    /// T(i2πf) = PC/(1+PC).
    pub complementary: Vec<Complex64>,
    /// PS(i2πf) = P/(1+PC).
    pub process_sensitivity: Vec<Complex64>,
    /// Per source, in the spec's order.
    pub contributions: Vec<Contribution>,
    /// The total error e_t (eq. 3.3): the sources' parts summed in power.
    pub total: ErrorPart,
    /// The performance error e_p (eq. 3.1).
    pub performance: ErrorPart,
    /// The knowledge error e_k (eq. 3.2).
    pub knowledge: ErrorPart,
    /// Cumulative power of e_t, low → high frequency.
    pub cumulative: Vec<f64>,
    /// Source names, largest contributor first.
    pub ranking: Vec<String>,
    /// The requirement's verdict, when the spec has one.
    pub requirement: Option<RequirementResult>,
    /// Warnings of parsing and of the requirement check.
    pub warnings: Vec<String>,
}

fn part(freq: &[f64], psd: Vec<f64>, lines: Vec<[f64; 2]>) -> Result<ErrorPart> {
    let c = cumulative_power(freq, &psd, Some(IntegrationRule::Trapezoid))?;
    let variance = c.total + lines.iter().map(|l| l[1]).sum::<f64>();
    Ok(ErrorPart { psd, variance, rms: variance.sqrt(), lines })
}

/// The budget grid: a list of frequencies (Hz) or `{from, to, points}` (logarithmic).
fn budget_freq(v: &Value) -> Result<Vec<f64>> {
    let freq = match v {
        Value::Object(o) => {
            let g = |k: &str| {
                o.get(k)
                    .and_then(Value::as_f64)
                    .filter(|x| x.is_finite() && *x > 0.0)
                    .ok_or_else(|| Error::field(format!("freq.{k}"), "a finite frequency > 0 (Hz)"))
            };
            let (a, b) = (g("from")?, g("to")?);
            let n = o
                .get("points")
                .and_then(Value::as_u64)
                .filter(|&n| (2..=1_000_000).contains(&n))
                .ok_or_else(|| Error::field("freq.points", "a whole number, 2 to 1000000"))?
                as usize;
            if b <= a {
                return Err(Error::field("freq.to", "a frequency above freq.from"));
            }
            (0..n).map(|k| a * (b / a).powf(k as f64 / (n - 1) as f64)).collect()
        }
        _ => crate::request::f64_list(v, "freq")?,
    };
    if freq.len() < 2 {
        return Err(Error::field("freq", "at least 2 frequencies"));
    }
    for (i, f) in freq.iter().enumerate() {
        if *f < 0.0 || (i > 0 && *f <= freq[i - 1]) {
            return Err(Error::field(
                format!("freq[{i}]"),
                "strictly increasing frequencies >= 0 (Hz)",
            ));
        }
    }
    Ok(freq)
}

/// A source PSD on the budget grid: a bare list (one one-sided PSD value per budget
/// frequency, aligned with `freq`), `{freq, psd}` (linear interpolation, 0 outside its range,
/// with a warning), `{white: S0}` or `{kernel, speed, dx?}` (a prior spectrum traversed at
/// constant speed, S_t(f) = S_x(f/v)/v).
fn source_psd(
    v: &Value,
    freq: &[f64],
    field: &str,
    warnings: &mut Vec<String>,
) -> Result<(Vec<f64>, Vec<[f64; 2]>)> {
    if v.is_array() {
        let p = crate::request::f64_list(v, field)?;
        if p.len() != freq.len() {
            return Err(Error::shape(
                field,
                format!(
                    "{} PSD values, one per budget frequency (or {{freq, psd}} on its own grid)",
                    freq.len()
                ),
                format!("{} values", p.len()),
            ));
        }
        if let Some(i) = p.iter().position(|x| *x < 0.0) {
            return Err(Error::field(
                format!("{field}[{i}]"),
                format!("a one-sided PSD value >= 0 (got {})", p[i]),
            ));
        }
        return Ok((p, vec![]));
    }
    let obj = v.as_object().ok_or_else(|| {
        Error::field(
            field,
            "a list of PSD values aligned with freq, {freq, psd}, {white} or {kernel, speed}",
        )
    })?;
    if let Some(w) = obj.get("white") {
        let s0 = w.as_f64().filter(|x| x.is_finite() && *x >= 0.0).ok_or_else(|| {
            Error::field(format!("{field}.white"), "a one-sided PSD level >= 0 (units²/Hz)")
        })?;
        return Ok((vec![s0; freq.len()], vec![]));
    }
    if let Some(k) = obj.get("kernel") {
        let speed = obj.get("speed").and_then(Value::as_f64).filter(|x| x.is_finite() && *x != 0.0).ok_or_else(|| Error::field(format!("{field}.speed"), "the constant speed (input units per second) at which the kernel's input is traversed"))?.abs();
        let dx = match obj.get("dx") {
            None | Some(Value::Null) => None,
            Some(d) => Some(vec![d
                .as_f64()
                .filter(|x| x.is_finite() && *x > 0.0)
                .ok_or_else(|| Error::field(format!("{field}.dx"), "a grid spacing > 0"))?]),
        };
        let xi = Points::from_column(freq.iter().map(|f| f / speed).collect(), "freq")?;
        let s = kernel_psd(k, &xi, &KernelPsdOptions { one_sided: true, dx })
            .map_err(|e| e.within(field))?;
        // Lines (periodic and constant kernels: sinusoids and offsets) keep their power at
        // f = v·ξ; §3.1.1's assumption 3 keeps them out of PSDs, so they are carried apart.
        let (lo, hi) = (freq[0], freq[freq.len() - 1]);
        let mut lines = Vec::new();
        let mut outside = 0.0;
        for l in &s.lines {
            let f = l.freq.first().copied().unwrap_or(0.0).abs() * speed;
            if f >= lo && f <= hi {
                lines.push([f, l.power]);
            } else {
                outside += l.power;
            }
        }
        if !lines.is_empty() {
            warnings.push(format!("{field}: {} spectral lines (sinusoids/offsets of a periodic or constant kernel) are budgeted as discrete powers at their frequencies, outside the PSD (§3.1.1, assumption 3)", lines.len()));
        }
        if outside > 0.0 {
            warnings.push(format!("{field}: lines with power {outside:e} lie outside the budget's [{lo}, {hi}] Hz and are left out"));
        }
        return Ok((s.psd.iter().map(|p| p / speed).collect(), lines));
    }
    let f = crate::request::f64_list(
        obj.get("freq")
            .ok_or_else(|| Error::field(format!("{field}.freq"), "the table's frequencies (Hz)"))?,
        &format!("{field}.freq"),
    )?;
    let p = crate::request::f64_list(
        obj.get("psd").ok_or_else(|| {
            Error::field(format!("{field}.psd"), "the table's one-sided PSD values")
        })?,
        &format!("{field}.psd"),
    )?;
    check_psd(&f, &p, field)?;
    Ok((interpolate(&f, &p, freq, field, warnings), vec![]))
}

/// A table (f, p) linearly interpolated onto `freq`, 0 outside its range (with a warning).
fn interpolate(
    f: &[f64],
    p: &[f64],
    freq: &[f64],
    field: &str,
    warnings: &mut Vec<String>,
) -> Vec<f64> {
    let (lo, hi) = (f[0], f[f.len() - 1]);
    let outside = freq.iter().filter(|&&x| x < lo || x > hi).count();
    if outside > 0 {
        warnings.push(format!("{field}: {outside} budget frequencies are outside the table's [{lo}, {hi}] Hz; the source's PSD is taken as 0 there"));
    }
    freq.iter()
        .map(|&x| {
            if x < lo || x > hi {
                return 0.0;
            }
            if f.len() == 1 {
                return p[0];
            }
            let k = f.partition_point(|&y| y <= x).clamp(1, f.len() - 1);
            let t = (x - f[k - 1]) / (f[k] - f[k - 1]);
            p[k - 1] + t * (p[k] - p[k - 1])
        })
        .collect()
}

impl BudgetSpec {
    /// `{freq, plant, controller, sources: [{name, at, psd}]}`.
    pub fn from_json(v: &Value) -> Result<Self> {
        let obj = v.as_object().ok_or_else(|| {
            Error::field("budget", "an object {freq, plant, controller, sources}")
        })?;
        if let Some(k) = obj.keys().find(|k| {
            !["freq", "plant", "controller", "sources", "requirement"].contains(&k.as_str())
        }) {
            return Err(Error::field(
                crate::error::key(k),
                "no such field; a budget takes freq, plant, controller, sources, requirement",
            ));
        }
        let req = |k: &str, what: &str| obj.get(k).ok_or_else(|| Error::field(k, what.to_string()));
        let freq = budget_freq(req(
            "freq",
            "the budget's frequencies (Hz): a list or {from, to, points}",
        )?)?;
        let plant = TransferFunction::from_json(req("plant", "the plant P")?, "plant")?;
        let controller =
            TransferFunction::from_json(req("controller", "the controller C")?, "controller")?;
        let list = req("sources", "a list of error sources")?
            .as_array()
            .ok_or_else(|| Error::field("sources", "a list of {name, at, psd}"))?;
        // Per frequency: each source's PSD and its three error parts, the loop's three complex
        // responses and the three totals with the cumulative power.
        crate::linalg::check_dense(
            "the error budget (frequencies × (4 per source + 10))",
            freq.len(),
            list.len().saturating_mul(4).saturating_add(10),
            1,
        )?;
        let mut warnings = Vec::new();
        let mut sources = Vec::with_capacity(list.len());
        for (i, s) in list.iter().enumerate() {
            let f = format!("sources[{i}]");
            let o = s.as_object().ok_or_else(|| Error::field(&f, "{name, at, psd}"))?;
            if let Some(k) = o.keys().find(|k| !["name", "at", "psd"].contains(&k.as_str())) {
                return Err(Error::field(
                    format!("{f}.{}", crate::error::key(k)),
                    "no such field; a source takes name, at, psd",
                ));
            }
            let name = o
                .get("name")
                .and_then(Value::as_str)
                .map(str::to_string)
                .unwrap_or_else(|| format!("source {i}"));
            let at =
                match o.get("at").and_then(Value::as_str) {
                    Some("reference") => Injection::Reference,
                    Some("input") => Injection::Input,
                    Some("output") => Injection::Output,
                    Some("sensor") => Injection::Sensor,
                    _ => return Err(Error::field(
                        format!("{f}.at"),
                        "\"reference\" (r), \"input\" (d_u), \"output\" (d_y) or \"sensor\" (ε)",
                    )),
                };
            let (psd, lines) = source_psd(
                o.get("psd").ok_or_else(|| Error::field(format!("{f}.psd"), "the source's PSD"))?,
                &freq,
                &format!("{f}.psd"),
                &mut warnings,
            )?;
            sources.push(Source { name, at, psd, lines });
        }
        if sources.is_empty() {
            return Err(Error::field("sources", "at least one error source"));
        }
        let requirement = match obj.get("requirement") {
            None | Some(Value::Null) => None,
            Some(r) => Some(Requirement::from_json(r, &freq, &mut warnings)?),
        };
        Ok(BudgetSpec { freq, plant, controller, sources, requirement, warnings })
    }
}

/// S, T and PS at `f`.
fn loop_at(spec: &BudgetSpec, f: f64) -> Result<(Complex64, Complex64, Complex64)> {
    let one = Complex64::new(1.0, 0.0);
    let p = spec.plant.eval(f, "plant")?;
    let c = spec.controller.eval(f, "controller")?;
    let l = p * c;
    let d = one + l;
    if d.norm() == 0.0 {
        return Err(Error::Numerical {
            what: format!("1 + PC is 0 at {f} Hz (the loop is marginally stable there)"),
        });
    }
    Ok((one / d, l / d, p / d))
}

/// |H|² of the (performance, total, knowledge) error for a source injected at `at`.
fn gains(at: Injection, s: Complex64, t: Complex64, ps: Complex64) -> (f64, f64, f64) {
    match at {
        Injection::Reference | Injection::Output => (s.norm_sqr(), s.norm_sqr(), 0.0),
        Injection::Input => (ps.norm_sqr(), ps.norm_sqr(), 0.0),
        Injection::Sensor => (s.norm_sqr(), t.norm_sqr(), 1.0),
    }
}

/// Evaluate the budget (eq. 3.1–3.3), and its requirement (Procedure 2 step 4) if any.
pub fn error_budget(spec: &BudgetSpec) -> Result<BudgetResult> {
    let n = spec.freq.len();
    let mut s_vec = Vec::with_capacity(n);
    let mut t_vec = Vec::with_capacity(n);
    let mut ps_vec = Vec::with_capacity(n);
    for &f in &spec.freq {
        let (s, t, ps) = loop_at(spec, f)?;
        s_vec.push(s);
        t_vec.push(t);
        ps_vec.push(ps);
    }
    let mut contributions = Vec::with_capacity(spec.sources.len());
    let (mut tot_t, mut tot_p, mut tot_k) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let (mut lines_t, mut lines_p, mut lines_k) = (vec![], vec![], vec![]);
    for src in &spec.sources {
        let (mut lt, mut lp, mut lk) = (vec![], vec![], vec![]);
        for &[f, power] in &src.lines {
            let (s, t, ps) = loop_at(spec, f)?;
            let (hp, ht, hk) = gains(src.at, s, t, ps);
            lt.push([f, ht * power]);
            lp.push([f, hp * power]);
            lk.push([f, hk * power]);
        }
        lines_t.extend_from_slice(&lt);
        lines_p.extend_from_slice(&lp);
        lines_k.extend_from_slice(&lk);
        let mut et = vec![0.0; n];
        let mut ep = vec![0.0; n];
        let mut ek = vec![0.0; n];
        for k in 0..n {
            let (hp, ht, hk) = gains(src.at, s_vec[k], t_vec[k], ps_vec[k]);
            et[k] = ht * src.psd[k];
            ep[k] = hp * src.psd[k];
            ek[k] = hk * src.psd[k];
            tot_t[k] += et[k];
            tot_p[k] += ep[k];
            tot_k[k] += ek[k];
        }
        contributions.push(Contribution {
            name: src.name.clone(),
            at: src.at,
            total: part(&spec.freq, et, lt)?,
            performance: part(&spec.freq, ep, lp)?,
            knowledge: part(&spec.freq, ek, lk)?,
            share: 0.0,
            rank: 0,
        });
    }
    let total = part(&spec.freq, tot_t, lines_t)?;
    let mut cumulative =
        cumulative_power(&spec.freq, &total.psd, Some(IntegrationRule::Trapezoid))?.cumulative;
    // a line steps the cumulative power up at the first grid frequency at or above it
    for &[f, power] in &total.lines {
        let k = spec.freq.partition_point(|&x| x < f);
        cumulative[k.min(n - 1)..].iter_mut().for_each(|c| *c += power);
    }
    let mut order: Vec<usize> = (0..contributions.len()).collect();
    order.sort_by(|&a, &b| {
        contributions[b]
            .total
            .variance
            .partial_cmp(&contributions[a].total.variance)
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    for (r, &i) in order.iter().enumerate() {
        contributions[i].rank = r + 1;
        contributions[i].share = if total.variance > 0.0 {
            contributions[i].total.variance / total.variance
        } else {
            0.0
        };
    }
    let ranking = order.iter().map(|&i| contributions[i].name.clone()).collect();
    let mut warnings = spec.warnings.clone();
    let requirement = spec
        .requirement
        .as_ref()
        .map(|r| r.check(&spec.freq, &total, &contributions, &mut warnings))
        .transpose()?;
    Ok(BudgetResult {
        freq: spec.freq.clone(),
        sensitivity: s_vec,
        complementary: t_vec,
        process_sensitivity: ps_vec,
        contributions,
        performance: part(&spec.freq, tot_p, lines_p)?,
        knowledge: part(&spec.freq, tot_k, lines_k)?,
        total,
        cumulative,
        ranking,
        requirement,
        warnings,
    })
}

/// What the total error e_t must meet (Procedure 2 step 4).
#[derive(Clone, Debug, PartialEq)]
pub enum RequirementKind {
    /// RMS of e_t in the band at most this value.
    Rms(f64),
    /// Variance of e_t in the band at most this value.
    Variance(f64),
    /// The PSD of e_t at most this mask (linear interpolation) at every budget frequency in
    /// the band and the mask's range.
    PsdMask {
        /// Mask frequencies (Hz).
        freq: Vec<f64>,
        /// Mask one-sided PSD (units²/Hz).
        psd: Vec<f64>,
    },
}

/// A requirement on e_t over a band.
#[derive(Clone, Debug, PartialEq)]
pub struct Requirement {
    /// The bound.
    pub kind: RequirementKind,
    /// [f1, f2] in Hz; `None` is the whole budget grid.
    pub band: Option<[f64; 2]>,
}

/// One source's part of a requirement's verdict.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
#[serde(rename_all = "camelCase")]
pub struct SourceRequirement {
    /// The source's name.
    pub name: String,
    /// Its e_t variance in the band over the allowed variance (rms², variance, or ∫ mask).
    pub share: f64,
    /// The factor by which this source alone would have to shrink (its PSD and lines times
    /// 1/factor) for the total to meet the requirement exactly; < 1 is headroom. `None` when
    /// even removing the source would not pass, or when it has no power in the band.
    pub shrink: Option<f64>,
}

/// The verdict of a requirement.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
#[serde(rename_all = "camelCase")]
pub struct RequirementResult {
    /// Whether e_t meets the requirement.
    pub pass: bool,
    /// "rms", "variance" or "psd": the unit of `required`, `achieved` and `margin`.
    pub unit: String,
    /// The bound (rms or variance; for a mask its minimum over the checked frequencies).
    pub required: f64,
    /// e_t's rms or variance in the band (for a mask: its PSD at the worst frequency).
    pub achieved: f64,
    /// required − achieved (mask: min over the checked frequencies of mask − PSD of e_t).
    pub margin: f64,
    /// The frequency of the smallest mask margin (mask only).
    pub worst_frequency: Option<f64>,
    /// The variance the requirement allows in the band: rms², variance or ∫ mask df.
    pub allowed_variance: f64,
    /// The band checked, Hz.
    pub band: [f64; 2],
    /// Per source, in budget order.
    pub sources: Vec<SourceRequirement>,
}

/// ∫_a^b psd df by the trapezoid rule on `freq` clipped to [a, b] (linear interpolation at
/// the ends), plus the lines with a ≤ f ≤ b.
pub fn band_variance(freq: &[f64], psd: &[f64], lines: &[[f64; 2]], band: [f64; 2]) -> f64 {
    let [a, b] = band;
    let at = |x: f64| {
        let k = freq.partition_point(|&y| y <= x).clamp(1, freq.len() - 1);
        let t = (x - freq[k - 1]) / (freq[k] - freq[k - 1]);
        psd[k - 1] + t * (psd[k] - psd[k - 1])
    };
    let mut pts: Vec<(f64, f64)> = vec![(a, at(a))];
    pts.extend(freq.iter().zip(psd).filter(|(f, _)| **f > a && **f < b).map(|(f, p)| (*f, *p)));
    pts.push((b, at(b)));
    let cont: f64 = pts.windows(2).map(|w| 0.5 * (w[0].1 + w[1].1) * (w[1].0 - w[0].0)).sum();
    cont + lines.iter().filter(|l| l[0] >= a && l[0] <= b).map(|l| l[1]).sum::<f64>()
}

impl Requirement {
    /// `{rms | variance | psdMask: {freq, psd}, band?: [f1, f2]}` (exactly one bound).
    pub fn from_json(v: &Value, freq: &[f64], warnings: &mut Vec<String>) -> Result<Self> {
        let o = v.as_object().ok_or_else(|| {
            Error::field("requirement", "{rms | variance | psdMask: {freq, psd}, band?}")
        })?;
        if let Some(k) =
            o.keys().find(|k| !["rms", "variance", "psdMask", "band"].contains(&k.as_str()))
        {
            return Err(Error::field(
                format!("requirement.{}", crate::error::key(k)),
                "no such field; a requirement takes rms, variance or psdMask, and band",
            ));
        }
        let given: Vec<&str> =
            ["rms", "variance", "psdMask"].into_iter().filter(|k| o.contains_key(*k)).collect();
        if given.len() != 1 {
            return Err(Error::field(
                "requirement",
                format!("exactly one of rms, variance, psdMask (got {})", given.len()),
            ));
        }
        let positive = |k: &str| {
            o[k].as_f64()
                .filter(|x| x.is_finite() && *x > 0.0)
                .ok_or_else(|| Error::field(format!("requirement.{k}"), "a finite number > 0"))
        };
        let kind = match given[0] {
            "rms" => RequirementKind::Rms(positive("rms")?),
            "variance" => RequirementKind::Variance(positive("variance")?),
            _ => {
                let m = &o["psdMask"];
                let field = "requirement.psdMask";
                let f = crate::request::f64_list(
                    m.get("freq").ok_or_else(|| {
                        Error::field(format!("{field}.freq"), "the mask's frequencies (Hz)")
                    })?,
                    &format!("{field}.freq"),
                )?;
                let p = crate::request::f64_list(
                    m.get("psd").ok_or_else(|| {
                        Error::field(format!("{field}.psd"), "the mask's one-sided PSD values")
                    })?,
                    &format!("{field}.psd"),
                )?;
                check_psd(&f, &p, field)?;
                if f.len() < 2 {
                    return Err(Error::field(format!("{field}.freq"), "at least 2 frequencies"));
                }
                RequirementKind::PsdMask { freq: f, psd: p }
            }
        };
        let band = match o.get("band") {
            None | Some(Value::Null) => None,
            Some(b) => {
                let b = crate::request::f64_list(b, "requirement.band")?;
                if b.len() != 2 || !(b[0] >= 0.0 && b[1] > b[0]) {
                    return Err(Error::field(
                        "requirement.band",
                        "[f1, f2] with 0 <= f1 < f2 (Hz)",
                    ));
                }
                if b[1] < freq[0] || b[0] > freq[freq.len() - 1] {
                    return Err(Error::field(
                        "requirement.band",
                        format!(
                            "a band overlapping the budget's [{}, {}] Hz",
                            freq[0],
                            freq[freq.len() - 1]
                        ),
                    ));
                }
                if b[0] < freq[0] || b[1] > freq[freq.len() - 1] {
                    warnings.push(format!("requirement.band: [{}, {}] Hz reaches beyond the budget grid [{}, {}] Hz; only the overlap is checked", b[0], b[1], freq[0], freq[freq.len() - 1]));
                }
                Some([b[0].max(freq[0]), b[1].min(freq[freq.len() - 1])])
            }
        };
        Ok(Requirement { kind, band })
    }

    /// Check e_t (`total`, with each source's part in `contributions`) against the bound.
    pub fn check(
        &self,
        freq: &[f64],
        total: &ErrorPart,
        contributions: &[Contribution],
        warnings: &mut Vec<String>,
    ) -> Result<RequirementResult> {
        let band = self.band.unwrap_or([freq[0], freq[freq.len() - 1]]);
        let var_of = |p: &ErrorPart| band_variance(freq, &p.psd, &p.lines, band);
        let v_total = var_of(total);
        let v_src: Vec<f64> = contributions.iter().map(|c| var_of(&c.total)).collect();
        let names = contributions.iter().map(|c| c.name.clone());
        match &self.kind {
            RequirementKind::Rms(_) | RequirementKind::Variance(_) => {
                let (allowed, unit, required, achieved) = match self.kind {
                    RequirementKind::Rms(r) => (r * r, "rms", r, v_total.sqrt()),
                    RequirementKind::Variance(v) => (v, "variance", v, v_total),
                    _ => unreachable!(),
                };
                // total(shrunk) = (v_total − v_i) + v_i/s = allowed  ⇒  s = v_i/(allowed − rest)
                let sources = names
                    .zip(&v_src)
                    .map(|(name, &vi)| {
                        let room = allowed - (v_total - vi);
                        SourceRequirement {
                            name,
                            share: vi / allowed,
                            shrink: (vi > 0.0 && room > 0.0).then(|| vi / room),
                        }
                    })
                    .collect();
                Ok(RequirementResult {
                    pass: v_total <= allowed,
                    unit: unit.into(),
                    required,
                    achieved,
                    margin: required - achieved,
                    worst_frequency: None,
                    allowed_variance: allowed,
                    band,
                    sources,
                })
            }
            RequirementKind::PsdMask { freq: mf, psd: mp } => {
                let (lo, hi) = (mf[0].max(band[0]), mf[mf.len() - 1].min(band[1]));
                let ks: Vec<usize> =
                    (0..freq.len()).filter(|&k| freq[k] >= lo && freq[k] <= hi).collect();
                if ks.is_empty() {
                    return Err(Error::field(
                        "requirement.psdMask.freq",
                        "a mask covering at least one budget frequency in the band",
                    ));
                }
                if total.lines.iter().any(|l| l[0] >= band[0] && l[0] <= band[1]) {
                    warnings.push("requirement.psdMask: spectral lines in the band have no density and are not compared with the mask (they count in the shares)".into());
                }
                let mask = interpolate(mf, mp, freq, "requirement.psdMask", &mut Vec::new());
                let (mut margin, mut worst) = (f64::INFINITY, ks[0]);
                for &k in &ks {
                    let m = mask[k] - total.psd[k];
                    if m < margin {
                        margin = m;
                        worst = k;
                    }
                }
                let allowed = band_variance(freq, &mask, &[], [lo, hi]);
                // source i alone scaled by 1/s passes where rest_k + src_k/s <= mask_k for
                // every k: s = max_k src_k/(mask_k − rest_k), impossible where rest_k > mask_k
                let sources = names
                    .zip(contributions)
                    .zip(&v_src)
                    .map(|((name, c), &vi)| {
                        let mut s: Option<f64> = Some(0.0);
                        for &k in &ks {
                            let src = c.total.psd[k];
                            let room = mask[k] - (total.psd[k] - src);
                            if room < 0.0 || (room == 0.0 && src > 0.0) {
                                s = None;
                                break;
                            }
                            if src > 0.0 {
                                s = s.map(|v| v.max(src / room));
                            }
                        }
                        SourceRequirement {
                            name,
                            share: if allowed > 0.0 { vi / allowed } else { f64::INFINITY },
                            shrink: s.filter(|v| *v > 0.0),
                        }
                    })
                    .collect();
                Ok(RequirementResult {
                    pass: margin >= 0.0,
                    unit: "psd".into(),
                    required: mask[worst],
                    achieved: total.psd[worst],
                    margin,
                    worst_frequency: Some(freq[worst]),
                    allowed_variance: allowed,
                    band,
                    sources,
                })
            }
        }
    }
}
