//! A Monte Carlo's result: per-run J per method, its summaries, win rates and empirical
//! PDF/CDF (Figures 2.12–2.13), merged from shards and written to and read from JSON.

use super::{Case, McOptions, Method, RunOutcome};
use crate::error::{Error, Result};
use serde_json::{json, Value};

/// Per-method statistics of J.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Summary {
    /// Median of J.
    pub median: f64,
    /// First quartile of J.
    pub q25: f64,
    /// Third quartile of J.
    pub q75: f64,
    /// Mean of J.
    pub mean: f64,
    /// Smallest J.
    pub min: f64,
    /// Largest J.
    pub max: f64,
    /// Runs whose fit failed (J = NaN in `j`, left out of these statistics).
    pub failures: usize,
}

/// Monte Carlo output: per-run J per method (NaN where that method failed), summaries,
/// pairwise win rates and the empirical PDF/CDF of Figures 2.12–2.13.
#[derive(Clone, Debug)]
pub struct McResult {
    /// Case 2.1 or 2.2.
    pub case: Case,
    /// Seed of the study.
    pub seed: u64,
    /// Global index of the first run.
    pub first_run: u64,
    /// Number of runs.
    pub runs: usize,
    /// The methods compared, in the order of `j`.
    pub methods: Vec<Method>,
    /// `j[m][r]`: method m, run first_run + r.
    pub j: Vec<Vec<f64>>,
    /// Draws discarded for violating Assumption 1, over all runs.
    pub rejections: usize,
    /// The first fit-failure messages (at most 20).
    pub errors: Vec<String>,
}

/// Quantile with linear interpolation between order statistics (numpy's default).
pub fn quantile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let h = (sorted.len() - 1) as f64 * p;
    let (lo, hi) = (h.floor() as usize, h.ceil() as usize);
    sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
}

impl McResult {
    pub(super) fn collect(opts: &McOptions, outcomes: Vec<RunOutcome>) -> McResult {
        let nm = opts.methods.len();
        let mut j = vec![Vec::with_capacity(outcomes.len()); nm];
        let mut errors = Vec::new();
        let mut rejections = 0;
        for o in &outcomes {
            rejections += o.rejections;
            for (m, r) in o.j.iter().enumerate() {
                match r {
                    Ok(v) => j[m].push(*v),
                    Err(e) => {
                        j[m].push(f64::NAN);
                        if errors.len() < 20 {
                            errors.push(format!("run {} {}: {e}", o.run, opts.methods[m].name()));
                        }
                    }
                }
            }
        }
        McResult {
            case: opts.case,
            seed: opts.seed,
            first_run: opts.first_run,
            runs: outcomes.len(),
            methods: opts.methods.clone(),
            j,
            rejections,
            errors,
        }
    }

    /// Statistics of J for method `m` over the runs where it succeeded.
    pub fn summary(&self, m: usize) -> Summary {
        let mut v: Vec<f64> = self.j[m].iter().copied().filter(|x| x.is_finite()).collect();
        v.sort_by(f64::total_cmp);
        let failures = self.j[m].len() - v.len();
        let mean = if v.is_empty() { f64::NAN } else { v.iter().sum::<f64>() / v.len() as f64 };
        Summary {
            median: quantile(&v, 0.5),
            q25: quantile(&v, 0.25),
            q75: quantile(&v, 0.75),
            mean,
            min: v.first().copied().unwrap_or(f64::NAN),
            max: v.last().copied().unwrap_or(f64::NAN),
            failures,
        }
    }

    /// Fraction of runs (where both succeeded) in which method a has the lower J than b.
    pub fn win_rate(&self, a: usize, b: usize) -> f64 {
        let (mut wins, mut n) = (0usize, 0usize);
        for (x, y) in self.j[a].iter().zip(&self.j[b]) {
            if x.is_finite() && y.is_finite() {
                n += 1;
                wins += (x < y) as usize;
            }
        }
        if n == 0 {
            f64::NAN
        } else {
            wins as f64 / n as f64
        }
    }

    /// Position of the method called `name` in `methods`.
    pub fn index(&self, name: &str) -> Option<usize> {
        self.methods.iter().position(|m| m.name() == name)
    }

    /// Empirical PDF (histogram normalised to unit area, on `bins` log-spaced bins shared by
    /// all methods: J spans decades) and CDF at the bin edges.
    pub fn distribution(&self, bins: usize) -> Value {
        let all: Vec<f64> =
            self.j.iter().flatten().copied().filter(|x| x.is_finite() && *x > 0.0).collect();
        if all.is_empty() || bins == 0 {
            return json!({"edges": [], "pdf": {}, "cdf": {}});
        }
        let lo = all.iter().copied().fold(f64::INFINITY, f64::min).ln();
        let hi = all.iter().copied().fold(f64::NEG_INFINITY, f64::max).ln();
        let hi = if hi > lo { hi } else { lo + 1e-9 };
        let mut edges: Vec<f64> =
            (0..=bins).map(|i| (lo + (hi - lo) * i as f64 / bins as f64).exp()).collect();
        // exp(ln x) need not round back to x: pin the ends to the data so the CDF reaches 1.
        edges[0] = all.iter().copied().fold(f64::INFINITY, f64::min);
        edges[bins] = edges[bins].max(all.iter().copied().fold(f64::NEG_INFINITY, f64::max));
        let mut pdf = serde_json::Map::new();
        let mut cdf = serde_json::Map::new();
        for (m, method) in self.methods.iter().enumerate() {
            let mut v: Vec<f64> =
                self.j[m].iter().copied().filter(|x| x.is_finite() && *x > 0.0).collect();
            v.sort_by(f64::total_cmp);
            let n = v.len().max(1) as f64;
            let mut counts = vec![0usize; bins];
            for &x in &v {
                let b = (((x.ln() - lo) / (hi - lo)) * bins as f64).floor() as isize;
                counts[b.clamp(0, bins as isize - 1) as usize] += 1;
            }
            let density: Vec<f64> = counts
                .iter()
                .enumerate()
                .map(|(i, &c)| c as f64 / n / (edges[i + 1] - edges[i]))
                .collect();
            let c: Vec<f64> =
                edges.iter().map(|&e| v.partition_point(|&x| x <= e) as f64 / n).collect();
            pdf.insert(method.name().into(), Value::from(density));
            cdf.insert(method.name().into(), Value::from(c));
        }
        json!({"edges": edges, "pdf": pdf, "cdf": cdf})
    }

    /// Read back what [`to_json`](Self::to_json) wrote (the per-run J, rejections and
    /// errors; summaries and distributions are recomputed from them). `null` J entries are
    /// failed runs (NaN).
    pub fn from_json(v: &Value) -> Result<McResult> {
        let obj = v.as_object().ok_or_else(|| {
            Error::field("result", "a Monte Carlo result object (cascal mc --out)")
        })?;
        let get =
            |k: &str| obj.get(k).ok_or_else(|| Error::field(k, "present in a Monte Carlo result"));
        let whole = |k: &str| get(k)?.as_u64().ok_or_else(|| Error::field(k, "a whole number"));
        let case = Case::parse(get("case")?.as_str().unwrap_or(""), "case")?;
        let runs = whole("runs")? as usize;
        let jm = get("J")?
            .as_object()
            .ok_or_else(|| Error::field("J", "an object of per-run J lists, one per method"))?;
        let (mut methods, mut j) = (Vec::new(), Vec::new());
        for (name, list) in jm {
            methods.push(Method::parse(name, &format!("J.{}", crate::error::key(name)))?);
            let l = list.as_array().filter(|l| l.len() == runs).ok_or_else(|| {
                Error::shape(
                    format!("J.{name}"),
                    format!("{runs} values, one per run"),
                    "another length or type",
                )
            })?;
            j.push(
                l.iter()
                    .enumerate()
                    .map(|(r, x)| match x {
                        Value::Null => Ok(f64::NAN),
                        x => x.as_f64().filter(|x| x.is_finite()).ok_or_else(|| {
                            Error::field(
                                format!("J.{name}[{r}]"),
                                "a finite number or null (a failed run)",
                            )
                        }),
                    })
                    .collect::<Result<Vec<f64>>>()?,
            );
        }
        let errors = match obj.get("errors") {
            None => Vec::new(),
            Some(e) => e
                .as_array()
                .ok_or_else(|| Error::field("errors", "a list of messages"))?
                .iter()
                .map(|m| {
                    m.as_str()
                        .map(str::to_string)
                        .ok_or_else(|| Error::field("errors", "a list of messages"))
                })
                .collect::<Result<_>>()?,
        };
        Ok(McResult {
            case,
            seed: whole("seed")?,
            first_run: whole("firstRun")?,
            runs,
            methods,
            j,
            rejections: whole("rejections")? as usize,
            errors,
        })
    }

    /// Shards of one Monte Carlo (the same case, seed and methods; runs that join up, in any
    /// order) as the unsplit result: every run's randomness comes from (seed, run index)
    /// alone, so on one platform the merged result equals the unsplit one bit for bit.
    pub fn merge(mut parts: Vec<McResult>) -> Result<McResult> {
        if parts.is_empty() {
            return Err(Error::field("shards", "at least one Monte Carlo result"));
        }
        parts.sort_by_key(|p| p.first_run);
        let first = &parts[0];
        let (case, seed) = (first.case, first.seed);
        let mut names: Vec<&str> = first.methods.iter().map(|m| m.name()).collect();
        names.sort();
        let mut out = McResult {
            case,
            seed,
            first_run: first.first_run,
            runs: 0,
            methods: first.methods.clone(),
            j: vec![Vec::new(); first.methods.len()],
            rejections: 0,
            errors: Vec::new(),
        };
        for (k, p) in parts.iter().enumerate() {
            let mut theirs: Vec<&str> = p.methods.iter().map(|m| m.name()).collect();
            theirs.sort();
            if p.case != case || p.seed != seed || theirs != names {
                return Err(Error::field(format!("shards[{k}]"), format!("the same case, seed and methods as the first shard (case {}, seed {seed}, methods {names:?}; got case {}, seed {}, methods {theirs:?})", case.name(), p.case.name(), p.seed)));
            }
            let next = out.first_run + out.runs as u64;
            if p.first_run != next {
                return Err(Error::field(
                    format!("shards[{k}]"),
                    format!(
                        "runs from {next} on (the shards must join up; this one starts at run {})",
                        p.first_run
                    ),
                ));
            }
            for (m, method) in out.methods.iter().enumerate() {
                let i = p.methods.iter().position(|x| x == method).expect("same method set");
                out.j[m].extend_from_slice(&p.j[i]);
            }
            out.runs += p.runs;
            out.rejections += p.rejections;
            out.errors.extend(p.errors.iter().cloned());
        }
        // as one run keeps them: the first 20 in run order
        out.errors.truncate(20);
        Ok(out)
    }

    /// The JSON form `monteCarloCase2` returns (J per method, summaries, win rates, PDF/CDF).
    pub fn to_json(&self) -> Value {
        let mut jm = serde_json::Map::new();
        let mut sm = serde_json::Map::new();
        for (m, method) in self.methods.iter().enumerate() {
            // NaN (failed runs) is not JSON: written as null, counted in summary.failures.
            jm.insert(
                method.name().into(),
                Value::from(
                    self.j[m]
                        .iter()
                        .map(|x| if x.is_finite() { Value::from(*x) } else { Value::Null })
                        .collect::<Vec<_>>(),
                ),
            );
            sm.insert(
                method.name().into(),
                serde_json::to_value(self.summary(m)).expect("plain numbers"),
            );
        }
        let mut wins = serde_json::Map::new();
        for a in 0..self.methods.len() {
            for b in 0..self.methods.len() {
                if a != b {
                    let r = self.win_rate(a, b);
                    wins.insert(
                        format!("{}<{}", self.methods[a].name(), self.methods[b].name()),
                        if r.is_finite() { Value::from(r) } else { Value::Null },
                    );
                }
            }
        }
        json!({
            "case": self.case.name(), "seed": self.seed, "firstRun": self.first_run, "runs": self.runs,
            "rejections": self.rejections, "J": jm, "summary": sm, "winRate": wins,
            "distribution": self.distribution(40), "errors": self.errors,
        })
    }
}
