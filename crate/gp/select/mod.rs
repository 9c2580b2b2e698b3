//! Model selection (`kernel: "auto"`): every candidate kernel ([`candidates`]) is fitted to the
//! data by maximum likelihood, then scored by blocked K-fold cross-validation at its fitted
//! hyperparameters ([`Folds::Blocked`]); the linear and cubic lookup tables are scored on the
//! same folds. The candidate with the lowest CV RMS is chosen. The thesis compares the GP with
//! a lookup table (Alternative 2) on simulations; here the comparison runs on the user's own
//! data, and when the table wins the selection says so.

mod candidates;

pub use candidates::{candidates, spans_a_turn, Candidate};

use crate::error::{Error, Result};
use crate::gp::validation::{CrossValidation, Folds};
use crate::gp::{FitOptions, GpModel, LearnedNoise, Mean, Noise};
use crate::interpolate::{Interpolation, Table};
use crate::kernels::parse_kernel;
use crate::points::Points;
use serde::{Deserialize, Serialize};

/// Default number of folds of the selection's cross-validation.
pub const DEFAULT_FOLDS: usize = 5;

/// One candidate's scores.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct CandidateScore {
    /// The candidate's short name.
    pub name: String,
    /// The kernel spec at the fitted hyperparameters (`null` when the fit failed).
    pub kernel: serde_json::Value,
    /// Blocked-CV RMS of the held-out targets (NaN when the fit failed).
    pub cv_rms: f64,
    /// The RMS the choice compares: [`query_rms`] for the table-equivalent candidate, the
    /// CV RMS for the others.
    pub query_rms: f64,
    /// Blocked-CV coverage of the raw 90 % band.
    pub cv_coverage90: f64,
    /// Blocked-CV coverage of the raw 99 % band.
    pub cv_coverage99: f64,
    /// The band factor that makes both bands hold on the folds.
    pub band_scale: f64,
    /// log p(y | X, θ) at the fitted hyperparameters.
    pub log_marginal_likelihood: f64,
    /// The learned (or pinned) noise variance σn².
    pub noise_variance: f64,
    /// Seconds to fit and cross-validate the candidate.
    pub seconds: f64,
    /// Why the candidate could not be scored, when it could not.
    pub error: Option<String>,
}

/// A lookup table scored on the same folds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct TableScore {
    /// `"linear"` or `"cubic"`.
    pub interpolation: String,
    /// Blocked-CV RMS of the held-out targets.
    pub cv_rms: f64,
    /// The RMS expected at a query between the samples ([`query_rms`]).
    pub query_rms: f64,
}

/// What `auto` compared and what it chose.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Selection {
    /// Number of folds.
    pub folds: usize,
    /// Rows per block of the blocked folds.
    pub block: usize,
    /// Every candidate, in the order tried.
    pub candidates: Vec<CandidateScore>,
    /// The lookup tables on the same folds (one input column only).
    pub tables: Vec<TableScore>,
    /// Index of the chosen candidate.
    pub chosen: usize,
    /// Whether a lookup table had a lower CV RMS than every candidate.
    pub table_wins: bool,
    /// The choice, and why, in a sentence.
    pub reason: String,
}

/// A chosen, fitted model with the selection that chose it.
pub struct Selected {
    /// The chosen candidate fitted to all the data.
    pub model: GpModel,
    /// Its blocked cross-validation.
    pub cross_validation: CrossValidation,
    /// The comparison.
    pub selection: Selection,
    /// Whether the chosen candidate is the table-equivalent one: it is shipped as fitted
    /// (its noise pinned, its variances unoptimised), not fitted again.
    pub interpolating: bool,
}

impl Selected {
    /// The chosen kernel and the likelihood and optimiser options a fit from it takes: the
    /// table-equivalent candidate is the table itself, shipped with its pinned noise and
    /// unoptimised variances as scored; any other candidate is fitted as usual from its
    /// fitted hyperparameters.
    pub fn start(
        &self,
        noise: &Noise,
        options: &FitOptions,
    ) -> (Box<dyn crate::kernels::Kernel>, Noise, FitOptions) {
        let kernel = self.model.kernel().clone_box();
        if self.interpolating {
            let pinned = Noise { learned: self.model.noise().learned.clone(), ..noise.clone() };
            (kernel, pinned, FitOptions { optimize: None, ..options.clone() })
        } else {
            (kernel, noise.clone(), options.clone())
        }
    }
}

impl Selection {
    /// Set [`table_wins`](Self::table_wins) and [`reason`](Self::reason) from the scores.
    fn explain(&mut self) {
        let (scores, chosen) = (&self.candidates, self.chosen);
        let best_table = self.tables.iter().min_by(|a, b| a.query_rms.total_cmp(&b.query_rms));
        self.table_wins = best_table.is_some_and(|t| t.query_rms < scores[chosen].query_rms);
        let lowest = (0..scores.len())
            .filter(|&i| scores[i].error.is_none())
            .min_by(|&a, &b| scores[a].query_rms.total_cmp(&scores[b].query_rms));
        let mut reason = reason(&scores[chosen], best_table, self.table_wins);
        if let Some(l) = lowest.filter(|&l| l != chosen) {
            reason = format!(
                "{} is kept over {} (query RMS {:.4e}): a smoother kernel is chosen over the table only when its query RMS is below {MARGIN_OVER_TABLE} × the table's; {reason}",
                scores[chosen].name, scores[l].name, scores[l].query_rms
            );
        }
        self.reason = reason;
    }
}

impl Selected {
    /// The chosen candidate fitted again to (x, y) with `options` (the request's restarts),
    /// from its optimum, when they ask for restarts and it is not the table-equivalent one
    /// (shipped as scored): kept, with its cross-validation and its row of the selection
    /// updated, when it ends at least as high. [`select`] fits every candidate from one start;
    /// a fit that takes the chosen kernel on from there (a cascade stage's) needs no refit.
    pub fn refit_with_restarts(
        mut self,
        x: &Points,
        y: &[f64],
        mean: Mean,
        options: &FitOptions,
    ) -> Result<Selected> {
        let restarts =
            options.optimize.as_ref().is_some_and(|o| o.restarts > 0 || o.agree.is_some());
        if !restarts || self.interpolating {
            return Ok(self);
        }
        let started = crate::platform::now();
        let scheme = Folds::blocked(self.selection.folds);
        let again = crate::optimize::outside_start_batches(|| {
            let m = GpModel::fit(
                x.clone(),
                y.to_vec(),
                self.model.kernel().clone_box(),
                mean,
                self.model.noise().clone(),
                options,
            )?;
            let cv = m.cross_validate_folds(&scheme)?;
            Ok::<_, Error>((m.with_validation(cv.clone(), None), cv))
        });
        // the restarts start from the chosen optimum: kept when they end at least as high (a
        // refit that fails keeps the selected fit)
        let Ok((m, cv)) = again else { return Ok(self) };
        if m.log_marginal_likelihood() >= self.model.log_marginal_likelihood() - 1e-9 {
            let chosen = self.selection.chosen;
            let row = &self.selection.candidates[chosen];
            let seconds = row.seconds + crate::platform::now() - started;
            self.selection.candidates[chosen] = score(&row.name.clone(), &m, &cv, cv.rms, seconds);
            self.model = m;
            self.cross_validation = cv;
            self.selection.explain();
        }
        Ok(self)
    }
}

/// Fit every candidate for (x, y) with prior mean `mean` and likelihood `noise`, score each by
/// blocked `folds`-fold cross-validation, and return the best with the comparison.
pub fn select(
    x: &Points,
    y: &[f64],
    mean: Mean,
    noise: &Noise,
    options: &FitOptions,
    folds: usize,
) -> Result<Selected> {
    let n = y.len();
    mean.check_input_dims(x.dims())?;
    if n < 2 * folds.max(2) {
        return Err(Error::shape(
            "y",
            format!("at least {} targets for {folds}-fold model selection", 2 * folds.max(2)),
            n.to_string(),
        ));
    }
    let scheme = Folds::blocked(folds);
    let assigned = scheme.assign_within_range(x)?;
    let pairs = Folds::Blocked { folds, block: 2 }.assign_within_range(x)?;
    let residual: Vec<f64> = (0..n).map(|i| y[i] - mean.eval(x.row(i))).collect();
    let mut scores = Vec::new();
    let mut fitted: Vec<Option<(GpModel, f64, bool)>> = Vec::new();
    // every candidate from its data-informed start alone (a fit of the chosen one with the
    // request's restarts: `Selected::refit_with_restarts`)
    let single_start = FitOptions {
        optimize: options.optimize.map(|o| crate::optimize::OptimizeOptions {
            restarts: 0,
            agree: None,
            ..o
        }),
        ..options.clone()
    };
    for candidate in candidates(x, &residual) {
        let started = crate::platform::now();
        // whole (no start batches): a batched fit splits only the chosen model's optimisation
        let fit = crate::optimize::outside_start_batches(|| {
            fit_candidate(&candidate, x, y, mean, noise, &single_start).and_then(|m| {
                let cv = m.cross_validate_folds(&scheme)?;
                // only an interpolant's error is the gap's (see query_rms)
                let q = match cv.paired_rms {
                    Some(wide) if candidate.interpolating => query_rms(cv.rms, wide),
                    _ => cv.rms,
                };
                Ok((m.with_validation(cv.clone(), None), cv, q))
            })
        });
        let seconds = crate::platform::now() - started;
        match fit {
            Ok((m, cv, q)) => {
                scores.push(score(&candidate.name, &m, &cv, q, seconds));
                fitted.push(Some((m, q, candidate.interpolating)));
            }
            Err(e) => {
                scores.push(failed(&candidate, seconds, e.to_string()));
                fitted.push(None);
            }
        }
    }
    let tables =
        if x.dims() == 1 { table_scores(&x.column(0), y, &assigned, &pairs) } else { vec![] };
    // the smoother's bar is the table the table-equivalent candidate is (the linear one): a
    // better cubic table is reported (`table_wins`), but no GP here reproduces it
    let linear = tables.iter().find(|t| t.interpolation == Interpolation::Linear.name());
    let Some(chosen) = choose(&fitted, linear.map(|t| t.query_rms)) else {
        let why: Vec<String> = scores.iter().filter_map(|s| s.error.clone()).collect();
        return Err(Error::field("kernel", format!("a kernel auto can fit ({})", why.join("; "))));
    };
    let (model, _, interpolating) = fitted.swap_remove(chosen).expect("chosen was fitted");
    let cross_validation = model.report().cross_validation.clone().expect("scored");
    let mut selection = Selection {
        folds,
        block: match scheme {
            Folds::Blocked { block, .. } => block,
            Folds::Shuffled { .. } => 1,
        },
        candidates: scores,
        tables,
        chosen,
        table_wins: false,
        reason: String::new(),
    };
    selection.explain();
    Ok(Selected { model, cross_validation, selection, interpolating })
}

/// A smoothing candidate must beat the table by this factor of query RMS to be chosen over
/// the table-equivalent one.
pub const MARGIN_OVER_TABLE: f64 = 0.96;

/// The RMS an interpolation between the samples errs by at a query spread evenly between
/// neighbouring samples, from the held-out RMS with single rows held out (`single`, a query
/// at the middle of a gap of 2 spacings) and with pairs (`paired`, at the thirds of a gap of
/// 3). Cross-validation cannot hold a row out without widening the gap around it. For an
/// error that wanders like Brownian motion (a rough sensor's), the squared error at
/// fraction t of a gap of g spacings grows as β = t(1 − t) g: 1/2 for `single`, 2/3 for
/// `paired`, 1/6 on average at the calibration's own queries. The squared RMS is extrapolated
/// linearly in β to 1/6 and kept between β's proportional share (1/3 of `single`'s) and
/// `single`'s. Where the samples scatter white, an interpolant errs slightly more beside a
/// sample than between two (W (1 + t² + (1 − t)²), see
/// [`interpolation_error_parts`](crate::gp::interpolation_error_parts)), so this credits the
/// table with more than it gains: the choice leans to the table, the baseline a calibration
/// must not lose to. (The two-part decomposition itself is too ill-conditioned on a few
/// hundred rows to rank by.) Only the linear interpolants (the linear table and the
/// table-equivalent candidate) are scored so; every other candidate keeps its CV RMS.
pub fn query_rms(single: f64, paired: f64) -> f64 {
    let (e1, e2) = (single * single, paired * paired);
    let (b1, b2, bq) = (0.5, 2.0 / 3.0, 1.0 / 6.0);
    let eq = e1 + (e2 - e1) * (bq - b1) / (b2 - b1);
    eq.clamp(e1 * bq / b1, e1).sqrt()
}

/// The candidate to ship: the lowest query RMS ([`query_rms`]), except that a candidate that
/// does not interpolate is chosen over the table-equivalent one (which does) only when its
/// query RMS is below [`MARGIN_OVER_TABLE`] × the better of the table-equivalent's and the
/// linear lookup table's (`table_rms`): the table is what the user keeps otherwise.
fn choose(fitted: &[Option<(GpModel, f64, bool)>], table_rms: Option<f64>) -> Option<usize> {
    let rms = |i: usize| fitted[i].as_ref().map_or(f64::INFINITY, |(_, q, _)| *q);
    let ok = (0..fitted.len()).filter(|&i| fitted[i].is_some());
    let best = ok.clone().min_by(|&a, &b| rms(a).total_cmp(&rms(b)))?;
    let table_like = ok
        .filter(|&i| fitted[i].as_ref().is_some_and(|f| f.2))
        .min_by(|&a, &b| rms(a).total_cmp(&rms(b)));
    match table_like {
        Some(t) if t != best => {
            let bar = rms(t).min(table_rms.unwrap_or(f64::INFINITY));
            Some(if rms(best) < MARGIN_OVER_TABLE * bar { best } else { t })
        }
        _ => Some(best),
    }
}

fn fit_candidate(
    candidate: &Candidate,
    x: &Points,
    y: &[f64],
    mean: Mean,
    noise: &Noise,
    options: &FitOptions,
) -> Result<GpModel> {
    let kernel = parse_kernel(&candidate.kernel).map_err(|e| e.within("kernel"))?;
    let mut noise = noise.clone();
    if candidate.interpolating {
        // the table-equivalent GP interpolates: σn² pinned far below the residuals' spread
        // (not to zero: equal inputs with different targets, a quantised sensor's, would
        // make the covariance singular)
        let n = y.len() as f64;
        let r: Vec<f64> = (0..y.len()).map(|i| y[i] - mean.eval(x.row(i))).collect();
        let centre = r.iter().sum::<f64>() / n;
        let spread = r.iter().map(|v| (v - centre).powi(2)).sum::<f64>() / n;
        noise.learned = Some(LearnedNoise {
            variance: (1e-10 * spread).max(1e-300),
            bounds: (0.0, f64::INFINITY),
            fixed: true,
            unset_bounds: false,
        });
    }
    let options = if candidate.interpolating {
        // its mean is the table whatever its variances; they set only the band, which the
        // cross-validation scales: the starting values (the increments' own scale) are kept
        FitOptions { optimize: None, ..options.clone() }
    } else {
        options.clone()
    };
    GpModel::fit(x.clone(), y.to_vec(), kernel, mean, noise, &options)
}

fn score(
    name: &str,
    m: &GpModel,
    cv: &CrossValidation,
    query_rms: f64,
    seconds: f64,
) -> CandidateScore {
    CandidateScore {
        name: name.to_string(),
        kernel: m.kernel().to_spec(),
        cv_rms: cv.rms,
        query_rms,
        cv_coverage90: cv.coverage90,
        cv_coverage99: cv.coverage99,
        band_scale: cv.band_scale,
        log_marginal_likelihood: m.log_marginal_likelihood(),
        noise_variance: m.noise().homoscedastic_variance(),
        seconds,
        error: None,
    }
}

fn failed(candidate: &Candidate, seconds: f64, error: String) -> CandidateScore {
    CandidateScore {
        name: candidate.name.clone(),
        kernel: serde_json::Value::Null,
        cv_rms: f64::NAN,
        query_rms: f64::NAN,
        cv_coverage90: f64::NAN,
        cv_coverage99: f64::NAN,
        band_scale: f64::NAN,
        log_marginal_likelihood: f64::NAN,
        noise_variance: f64::NAN,
        seconds,
        error: Some(error),
    }
}

fn reason(chosen: &CandidateScore, table: Option<&TableScore>, wins: bool) -> String {
    let mut s = format!(
        "{}: query RMS {:.4e} (blocked-CV RMS {:.4e}); its raw 99 % band holds {:.1} % of the held-out targets, ×{:.3} makes both bands hold",
        chosen.name,
        chosen.query_rms,
        chosen.cv_rms,
        100.0 * chosen.cv_coverage99,
        chosen.band_scale
    );
    if let Some(t) = table {
        if wins {
            s += &format!(
                "; the {} lookup table does better on the same folds (query RMS {:.4e}): a table is the better correction for these data",
                t.interpolation, t.query_rms
            );
        } else {
            s += &format!(
                "; the best lookup table ({}) scores {:.4e}",
                t.interpolation, t.query_rms
            );
        }
    }
    s
}

/// The lookup tables through each fold's complement, evaluated at the fold: inputs sorted,
/// the targets of equal inputs averaged; scored on the single-row folds `assigned` and the
/// paired ones `pairs` ([`query_rms`] for the linear table).
fn table_scores(
    x: &[f64],
    y: &[f64],
    assigned: &[Vec<usize>],
    pairs: &[Vec<usize>],
) -> Vec<TableScore> {
    [Interpolation::Linear, Interpolation::Cubic]
        .into_iter()
        .filter_map(|kind| {
            let cv_rms = table_held_out_rms(x, y, assigned, kind)?;
            // the query law is the linear interpolant's: the cubic table keeps its CV RMS
            let query_rms = match kind {
                Interpolation::Linear => query_rms(cv_rms, table_held_out_rms(x, y, pairs, kind)?),
                _ => cv_rms,
            };
            Some(TableScore { interpolation: kind.name().into(), cv_rms, query_rms })
        })
        .collect()
}

fn table_held_out_rms(
    x: &[f64],
    y: &[f64],
    assigned: &[Vec<usize>],
    kind: Interpolation,
) -> Option<f64> {
    let scored = assigned.iter().map(Vec::len).sum::<usize>().max(1);
    let mut sq = 0.0;
    for (held, kept) in assigned.iter().zip(crate::gp::validation::kept_rows(y.len(), assigned)) {
        let table = table_through(&kept, x, y, kind).ok()?;
        sq += held.iter().map(|&r| (y[r] - table.eval(x[r])).powi(2)).sum::<f64>();
    }
    Some((sq / scored as f64).sqrt())
}

/// The lookup table through rows `rows` of (x, y): sorted by x, equal inputs averaged.
pub fn table_through(rows: &[usize], x: &[f64], y: &[f64], kind: Interpolation) -> Result<Table> {
    let mut order = rows.to_vec();
    order.sort_by(|&a, &b| x[a].total_cmp(&x[b]));
    let (mut xs, mut ys, mut counts): (Vec<f64>, Vec<f64>, Vec<f64>) = (vec![], vec![], vec![]);
    for r in order {
        if xs.last() == Some(&x[r]) {
            *ys.last_mut().expect("one per input") += y[r];
            *counts.last_mut().expect("one per input") += 1.0;
        } else {
            xs.push(x[r]);
            ys.push(y[r]);
            counts.push(1.0);
        }
    }
    ys.iter_mut().zip(&counts).for_each(|(v, c)| *v /= c);
    Table::new(&xs, &ys, kind, "table")
}

/// The comparison as a plain-text table (the CLI's summary): one row per candidate and per
/// lookup table, the chosen one marked, then the reason.
impl std::fmt::Display for Selection {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "kernel auto: {} blocked folds ({} rows per block)\n  {:<30} {:>12} {:>12} {:>8} {:>8} {:>7} {:>14} {:>8}",
            self.folds, self.block, "candidate", "query RMS", "CV RMS", "cov 90", "cov 99", "factor", "log ML", "seconds"
        )?;
        for (i, c) in self.candidates.iter().enumerate() {
            let mark = if i == self.chosen { "*" } else { " " };
            match &c.error {
                Some(e) => writeln!(f, "{mark} {:<30} failed: {e}", c.name)?,
                None => writeln!(
                    f,
                    "{mark} {:<30} {:>12.4e} {:>12.4e} {:>7.1}% {:>7.1}% {:>7.3} {:>14.4} {:>8.2}",
                    c.name,
                    c.query_rms,
                    c.cv_rms,
                    100.0 * c.cv_coverage90,
                    100.0 * c.cv_coverage99,
                    c.band_scale,
                    c.log_marginal_likelihood,
                    c.seconds
                )?,
            }
        }
        for t in &self.tables {
            writeln!(
                f,
                "  {:<30} {:>12.4e} {:>12.4e}",
                format!("lookup table ({})", t.interpolation),
                t.query_rms,
                t.cv_rms
            )?;
        }
        writeln!(f, "{}", self.reason)
    }
}
