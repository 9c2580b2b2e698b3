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

use super::cumulative::{check_psd, cumulative_power, IntegrationRule};
use super::kernel_psd::{kernel_psd, KernelPsdOptions};
use super::transfer::TransferFunction;
use crate::error::{Error, Result};
use crate::points::Points;
use rustfft::num_complex::Complex64;
use serde_json::Value;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Injection {
    Reference,
    Input,
    Output,
    Sensor,
}

impl Injection {
    pub fn name(self) -> &'static str {
        match self {
            Injection::Reference => "reference",
            Injection::Input => "input",
            Injection::Output => "output",
            Injection::Sensor => "sensor",
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Source {
    pub name: String,
    pub at: Injection,
    /// One-sided PSD on the budget grid.
    pub psd: Vec<f64>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct BudgetSpec {
    pub freq: Vec<f64>,
    pub plant: TransferFunction,
    pub controller: TransferFunction,
    pub sources: Vec<Source>,
    pub warnings: Vec<String>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct ErrorPart {
    pub psd: Vec<f64>,
    pub variance: f64,
    pub rms: f64,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Contribution {
    pub name: String,
    pub at: Injection,
    /// To the total error e_t.
    pub total: ErrorPart,
    pub performance: ErrorPart,
    pub knowledge: ErrorPart,
    /// Share of var(e_t).
    pub share: f64,
    /// 1 = largest contributor to var(e_t).
    pub rank: usize,
}

#[derive(Clone, Debug, PartialEq)]
pub struct BudgetResult {
    pub freq: Vec<f64>,
    pub sensitivity: Vec<Complex64>,
    pub complementary: Vec<Complex64>,
    pub process_sensitivity: Vec<Complex64>,
    pub contributions: Vec<Contribution>,
    pub total: ErrorPart,
    pub performance: ErrorPart,
    pub knowledge: ErrorPart,
    /// Cumulative power of e_t, low → high frequency.
    pub cumulative: Vec<f64>,
    /// Source names, largest contributor first.
    pub ranking: Vec<String>,
    pub warnings: Vec<String>,
}

fn part(freq: &[f64], psd: Vec<f64>) -> Result<ErrorPart> {
    let c = cumulative_power(freq, &psd, Some(IntegrationRule::Trapezoid))?;
    Ok(ErrorPart { psd, variance: c.total, rms: c.rms })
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
        _ => crate::spec::f64_list(v, "freq")?,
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
) -> Result<Vec<f64>> {
    if v.is_array() {
        let p = crate::spec::f64_list(v, field)?;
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
        return Ok(p);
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
        return Ok(vec![s0; freq.len()]);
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
        if !s.lines.is_empty() {
            return Err(Error::field(
                format!("{field}.kernel"),
                "a kernel without a line spectrum: periodic and constant kernels are sinusoids and offsets, whose PSD peaks are infinite, which the error budget excludes (§3.1.1, assumption 3)",
            ));
        }
        return Ok(s.psd.iter().map(|p| p / speed).collect());
    }
    let f = crate::spec::f64_list(
        obj.get("freq")
            .ok_or_else(|| Error::field(format!("{field}.freq"), "the table's frequencies (Hz)"))?,
        &format!("{field}.freq"),
    )?;
    let p = crate::spec::f64_list(
        obj.get("psd").ok_or_else(|| {
            Error::field(format!("{field}.psd"), "the table's one-sided PSD values")
        })?,
        &format!("{field}.psd"),
    )?;
    check_psd(&f, &p, field)?;
    let (lo, hi) = (f[0], f[f.len() - 1]);
    let outside = freq.iter().filter(|&&x| x < lo || x > hi).count();
    if outside > 0 {
        warnings.push(format!("{field}: {outside} budget frequencies are outside the table's [{lo}, {hi}] Hz; the source's PSD is taken as 0 there"));
    }
    Ok(freq
        .iter()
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
        .collect())
}

impl BudgetSpec {
    /// `{freq, plant, controller, sources: [{name, at, psd}]}`.
    pub fn from_json(v: &Value) -> Result<Self> {
        let obj = v.as_object().ok_or_else(|| {
            Error::field("budget", "an object {freq, plant, controller, sources}")
        })?;
        if let Some(k) =
            obj.keys().find(|k| !["freq", "plant", "controller", "sources"].contains(&k.as_str()))
        {
            return Err(Error::field(
                crate::error::key(k),
                "no such field; a budget takes freq, plant, controller, sources",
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
            let psd = source_psd(
                o.get("psd").ok_or_else(|| Error::field(format!("{f}.psd"), "the source's PSD"))?,
                &freq,
                &format!("{f}.psd"),
                &mut warnings,
            )?;
            sources.push(Source { name, at, psd });
        }
        if sources.is_empty() {
            return Err(Error::field("sources", "at least one error source"));
        }
        Ok(BudgetSpec { freq, plant, controller, sources, warnings })
    }
}

/// Evaluate the budget (eq. 3.1–3.3).
pub fn error_budget(spec: &BudgetSpec) -> Result<BudgetResult> {
    let n = spec.freq.len();
    let one = Complex64::new(1.0, 0.0);
    let mut s_vec = Vec::with_capacity(n);
    let mut t_vec = Vec::with_capacity(n);
    let mut ps_vec = Vec::with_capacity(n);
    for &f in &spec.freq {
        let p = spec.plant.eval(f, "plant")?;
        let c = spec.controller.eval(f, "controller")?;
        let l = p * c;
        let d = one + l;
        if d.norm() == 0.0 {
            return Err(Error::Numerical {
                what: format!("1 + PC is 0 at {f} Hz (the loop is marginally stable there)"),
            });
        }
        s_vec.push(one / d);
        t_vec.push(l / d);
        ps_vec.push(p / d);
    }
    let mut contributions = Vec::with_capacity(spec.sources.len());
    let (mut tot_t, mut tot_p, mut tot_k) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    for src in &spec.sources {
        let mut et = vec![0.0; n];
        let mut ep = vec![0.0; n];
        let mut ek = vec![0.0; n];
        for k in 0..n {
            let (hp, ht, hk) = match src.at {
                Injection::Reference | Injection::Output => {
                    (s_vec[k].norm_sqr(), s_vec[k].norm_sqr(), 0.0)
                }
                Injection::Input => (ps_vec[k].norm_sqr(), ps_vec[k].norm_sqr(), 0.0),
                Injection::Sensor => (s_vec[k].norm_sqr(), t_vec[k].norm_sqr(), 1.0),
            };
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
            total: part(&spec.freq, et)?,
            performance: part(&spec.freq, ep)?,
            knowledge: part(&spec.freq, ek)?,
            share: 0.0,
            rank: 0,
        });
    }
    let total = part(&spec.freq, tot_t)?;
    let cumulative =
        cumulative_power(&spec.freq, &total.psd, Some(IntegrationRule::Trapezoid))?.cumulative;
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
    Ok(BudgetResult {
        freq: spec.freq.clone(),
        sensitivity: s_vec,
        complementary: t_vec,
        process_sensitivity: ps_vec,
        contributions,
        performance: part(&spec.freq, tot_p)?,
        knowledge: part(&spec.freq, tot_k)?,
        total,
        cumulative,
        ranking,
        warnings: spec.warnings.clone(),
    })
}
