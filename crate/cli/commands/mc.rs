//! `cascal mc`: the thesis §2.5 Monte Carlo (Cases 2.1/2.2) on all cores; progress on stderr,
//! a summary table on stdout, everything (per-run J, summaries, win rates, PDF/CDF) in --out.

use super::io::write_text;
use cascal::error::Error;
use cascal::simulate::{monte_carlo_case2_parallel, Case, McOptions, McResult, Method};
use clap::Args;
use std::io::Write;
use std::path::PathBuf;
use std::sync::Mutex;
use std::time::Instant;

#[derive(Args)]
pub struct McArgs {
    /// "2.1" (equidistant D2, N2 = 40) or "2.2" (limited reach, N2 = 64).
    #[arg(long)]
    pub case: String,
    #[arg(long, default_value_t = 5000)]
    pub runs: usize,
    /// Index of the first run (for shards: any split gives identical per-run results).
    #[arg(long, default_value_t = 0)]
    pub first_run: u64,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Points in D1.
    #[arg(long, default_value_t = 100)]
    pub n1: usize,
    /// Methods, comma separated: full, literal, diagonal, none, lookup.
    #[arg(long, value_delimiter = ',', default_value = "full,none,lookup")]
    pub methods: Vec<String>,
    /// Random restarts of stage 0 / of stage 1 (stage 1 also starts from stage 0's optimum).
    #[arg(long, default_value_t = 2)]
    pub restarts0: usize,
    #[arg(long, default_value_t = 0)]
    pub restarts1: usize,
    /// Run only shard k of n (k = 1..n) of runs first-run .. first-run + runs: runs
    /// ⌊(k−1)·runs/n⌋ .. ⌊k·runs/n⌋ of them. `cascal merge` joins the shards' files into the
    /// unsplit result, bit for bit (each run's randomness comes from the seed and its index).
    #[arg(long)]
    pub shard: Option<String>,
    /// Output JSON file.
    #[arg(long, short)]
    pub out: PathBuf,
}

#[derive(Args)]
pub struct MergeArgs {
    /// Result files of `cascal mc` (shards of one run set, in any order).
    #[arg(required = true)]
    pub shards: Vec<PathBuf>,
    /// Output JSON file: the result of the unsplit run.
    #[arg(long, short)]
    pub out: PathBuf,
}

/// `k/n` → the sub-range of `runs` runs from `first` that shard k (1-based) of n takes.
fn shard_range(spec: &str, first: u64, runs: usize) -> Result<(u64, usize), String> {
    let bad = || format!("--shard: expected k/n with 1 <= k <= n (got \"{spec}\")");
    let (k, n) = spec.split_once('/').ok_or_else(bad)?;
    let (k, n): (usize, usize) =
        (k.trim().parse().map_err(|_| bad())?, n.trim().parse().map_err(|_| bad())?);
    if k == 0 || k > n {
        return Err(bad());
    }
    let lo = ((k - 1) as u128 * runs as u128 / n as u128) as usize;
    let hi = (k as u128 * runs as u128 / n as u128) as usize;
    Ok((first + lo as u64, hi - lo))
}

/// The summary table of a result, on stdout.
fn print_summary(res: &McResult, n1: Option<usize>) {
    println!(
        "Case {} — {} runs (first {}), seed {}{}, {} draws rejected (Assumption 1)",
        res.case.name(),
        res.runs,
        res.first_run,
        res.seed,
        n1.map_or(String::new(), |n| format!(", N1 = {n}")),
        res.rejections
    );
    println!(
        "{:>9} {:>12} {:>12} {:>12} {:>12} {:>9}",
        "method", "median J", "q25", "q75", "mean", "failures"
    );
    for m in 0..res.methods.len() {
        let s = res.summary(m);
        println!(
            "{:>9} {:>12.4e} {:>12.4e} {:>12.4e} {:>12.4e} {:>9}",
            res.methods[m].name(),
            s.median,
            s.q25,
            s.q75,
            s.mean,
            s.failures
        );
    }
    for a_ in 0..res.methods.len() {
        for b in a_ + 1..res.methods.len() {
            println!(
                "{} beats {} in {:.1} % of runs",
                res.methods[a_].name(),
                res.methods[b].name(),
                100.0 * res.win_rate(a_, b)
            );
        }
    }
}

pub fn merge(a: MergeArgs) -> Result<String, String> {
    let parts = a
        .shards
        .iter()
        .map(|p| {
            let v = super::io::read_json(p)?;
            McResult::from_json(&v).map_err(|e| format!("{}: {e}", p.display()))
        })
        .collect::<Result<Vec<_>, String>>()?;
    let res = McResult::merge(parts).map_err(|e| e.to_string())?;
    write_text(&a.out, &serde_json::to_string(&res.to_json()).map_err(|e| e.to_string())?)?;
    print_summary(&res, None);
    Ok(format!("merged {} shards: {} runs -> {}", a.shards.len(), res.runs, a.out.display()))
}

/// An options error with the JS field name (`firstRun`, `methods[1]`) as the flag
/// (`--first-run`, `--methods[1]`).
fn flag_error(e: Error) -> Error {
    let flag = |f: String| match f.as_str() {
        "firstRun" => "--first-run".to_string(),
        _ => format!("--{f}"),
    };
    match e {
        Error::InvalidField { field, expected } => {
            Error::InvalidField { field: flag(field), expected }
        }
        Error::ShapeMismatch { field, expected, found } => {
            Error::ShapeMismatch { field: flag(field), expected, found }
        }
        other => other,
    }
}

pub fn mc(a: McArgs) -> Result<String, String> {
    let case = Case::parse(&a.case, "--case").map_err(|e| e.to_string())?;
    let (first_run, runs) = match &a.shard {
        Some(spec) => shard_range(spec, a.first_run, a.runs)?,
        None => (a.first_run, a.runs),
    };
    let mut opts = McOptions::new(case, runs, a.seed);
    opts.first_run = first_run;
    opts.n1 = a.n1;
    opts.effort.restarts0 = a.restarts0;
    opts.effort.restarts1 = a.restarts1;
    opts.methods = a
        .methods
        .iter()
        .enumerate()
        .map(|(i, m)| Method::parse(m, &format!("--methods[{i}]")))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| e.to_string())?;
    // The core's range checks (n1 against the simulator's limit and the dense-memory budget,
    // runs, first run, restarts, methods), named as the flags they came from.
    opts.validate().map_err(|e| flag_error(e).to_string())?;
    let t0 = Instant::now();
    let last = Mutex::new(0.0f64);
    let progress = |done: usize, total: usize| {
        let el = t0.elapsed().as_secs_f64();
        let mut l = last.lock().unwrap_or_else(|e| e.into_inner());
        if done == total || el - *l > 1.0 {
            *l = el;
            eprint!("\rcascal mc: {done}/{total} runs, {el:.1} s");
            let _ = std::io::stderr().flush();
        }
    };
    let res = monte_carlo_case2_parallel(&opts, &progress);
    let wall = t0.elapsed().as_secs_f64();
    eprintln!();
    let text = serde_json::to_string(&res.to_json()).map_err(|e| e.to_string())?;
    write_text(&a.out, &text)?;
    print_summary(&res, Some(a.n1));
    for e in res.errors.iter().take(5) {
        eprintln!("cascal mc: {e}");
    }
    Ok(format!(
        "{} runs in {wall:.1} s ({:.4} s/run wall, {} threads) -> {}",
        res.runs,
        wall / res.runs.max(1) as f64,
        cascal::simulate::parallel_threads(),
        a.out.display()
    ))
}
