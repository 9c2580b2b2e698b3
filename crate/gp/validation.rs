//! Cross-validation of a fitted GP: how rows are dealt into folds ([`Folds`]), what each
//! engine predicts for a fold from the model conditioned on the other folds ([`HeldOut`]),
//! and what that says about the model ([`CrossValidation`]): the held-out RMS, how often the
//! central 90 % and 99 % predictive bands hold the held-out targets, and the factor on the
//! latent standard deviation that would make them hold as often as they claim.
//!
//! Hyperparameters stay at the fitted values in every fold (no refit per fold): the scores
//! judge the conditioned model, which is what a calibration ships.

use crate::error::{Error, Result};
use crate::points::Points;
use rand::seq::SliceRandom;
use rand::SeedableRng;

/// The standard normal's 95th percentile: the 90 % band is mean ± Z90 σ.
pub const Z90: f64 = 1.644_853_626_951_472_2;
/// The standard normal's 99.5th percentile: the 99 % band is mean ± Z99 σ.
pub const Z99: f64 = 2.575_829_303_548_900_4;

/// How rows are dealt into folds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "camelCase", tag = "scheme")]
pub enum Folds {
    /// Rows shuffled by a generator seeded with `seed`, then dealt round-robin.
    Shuffled {
        /// The number of folds k.
        folds: usize,
        /// The shuffle's seed.
        seed: u64,
    },
    /// Runs of `block` consecutive rows (in the order given, i.e. along the sweep as
    /// recorded) dealt round-robin, so that a held-out row's nearest neighbours along the
    /// sweep are held out with it and cannot stand in for it: on densely sampled sensors
    /// neighbouring errors are nearly equal, and shuffled folds then reward models that
    /// only interpolate neighbours.
    Blocked {
        /// The number of folds k.
        folds: usize,
        /// Rows per block.
        block: usize,
    },
}

impl Folds {
    /// Blocked folds with the default block: one row, so that every held-out
    /// row is predicted from its kept neighbours on both sides, at the midpoint of their
    /// spacing — where a calibration is used, between its samples. Longer blocks predict
    /// across gaps: they rank kernels by how they bridge a gap the calibration never has to
    /// bridge (a smooth kernel then beats one that follows a ripple of a few samples, which
    /// the samples do resolve) and scale the band on errors a query between samples does
    /// not meet.
    pub fn blocked(folds: usize) -> Folds {
        Folds::Blocked { folds, block: 1 }
    }

    /// The number of folds k.
    pub fn count(&self) -> usize {
        match *self {
            Folds::Shuffled { folds, .. } | Folds::Blocked { folds, .. } => folds,
        }
    }

    /// The held-out rows of each fold, for `n` rows (every row in exactly one fold).
    pub fn assign(&self, n: usize) -> Result<Vec<Vec<usize>>> {
        let k = self.count();
        if k < 2 || k > n {
            return Err(Error::field("folds", format!("a number of folds in 2..={n} (got {k})")));
        }
        let mut held = vec![Vec::new(); k];
        match *self {
            Folds::Shuffled { seed, .. } => {
                let mut order: Vec<usize> = (0..n).collect();
                order.shuffle(&mut rand::rngs::StdRng::seed_from_u64(seed));
                for (i, r) in order.into_iter().enumerate() {
                    held[i % k].push(r);
                }
            }
            Folds::Blocked { block, .. } => {
                if block == 0 || block * k > n {
                    return Err(Error::field(
                        "block",
                        format!("rows per block in 1..={} for {k} folds of {n} rows", n / k),
                    ));
                }
                for r in 0..n {
                    held[(r / block) % k].push(r);
                }
            }
        }
        Ok(held)
    }

    /// [`Folds::assign`] for the rows of `x`, except that blocked folds on one input column
    /// never hold out the row with the least or the greatest input: a held-out end would be
    /// extrapolated, and a calibration's range ends at its outermost samples (its firmware
    /// table clamps there). Those rows stay in every fold's kept rows.
    pub fn assign_within_range(&self, x: &Points) -> Result<Vec<Vec<usize>>> {
        let n = x.len();
        let mut held = self.assign(n)?;
        if matches!(self, Folds::Blocked { .. }) && x.dims() == 1 && n > 2 * self.count() + 2 {
            let column = x.column(0);
            let ends = [
                (0..n).min_by(|&a, &b| column[a].total_cmp(&column[b])),
                (0..n).max_by(|&a, &b| column[a].total_cmp(&column[b])),
            ];
            for end in ends.into_iter().flatten() {
                held.iter_mut().for_each(|rows| rows.retain(|&r| r != end));
            }
        }
        Ok(held)
    }
}

/// The white scatter of `y` about a smooth function of one input column, estimated from the
/// pseudo-residuals of Gasser, Sroka & Jennen-Steinmetz (Biometrika 73, 1986): each row's
/// target against the straight line through its two neighbours along the sorted input,
/// e_i = (h₊ y₋ + h₋ y₊)/(h₋ + h₊) − y_i, scaled to unit noise by c_i² = a_i² + b_i² + 1 and
/// averaged. A structure resolved by the sampling cancels in e_i; what is left is what no
/// interpolation between the samples recovers (reading noise, a ripple the sampling
/// aliases). Rows with equal inputs count as replicates, (y_a − y_b)²/2. 0 for several input
/// columns or fewer than three rows.
pub fn white_variance(x: &Points, y: &[f64]) -> f64 {
    if x.dims() != 1 {
        return 0.0;
    }
    let column = x.column(0);
    let mut order: Vec<usize> = (0..y.len()).collect();
    order.sort_by(|&a, &b| column[a].total_cmp(&column[b]));
    let (mut sum, mut count) = (0.0, 0usize);
    // replicates (equal inputs): their difference is noise alone, of variance 2σ²
    for w in order.windows(2) {
        if column[w[0]] == column[w[1]] {
            sum += (y[w[0]] - y[w[1]]).powi(2) / 2.0;
            count += 1;
        }
    }
    for w in order.windows(3) {
        let (x0, x1, x2) = (column[w[0]], column[w[1]], column[w[2]]);
        let (hl, hr) = (x1 - x0, x2 - x1);
        if !(hl > 0.0 && hr > 0.0) {
            continue;
        }
        let (a, b) = (hr / (hl + hr), hl / (hl + hr));
        let e = a * y[w[0]] + b * y[w[2]] - y[w[1]];
        sum += e * e / (a * a + b * b + 1.0);
        count += 1;
    }
    if count == 0 {
        0.0
    } else {
        sum / count as f64
    }
}

/// The kept rows of each fold of `assigned` (held-out rows per fold) among `n` rows: every row
/// not held out by that fold, rows in no fold included.
pub fn kept_rows(n: usize, assigned: &[Vec<usize>]) -> Vec<Vec<usize>> {
    let mut in_fold = vec![usize::MAX; n];
    for (f, rows) in assigned.iter().enumerate() {
        rows.iter().for_each(|&r| in_fold[r] = f);
    }
    (0..assigned.len()).map(|f| (0..n).filter(|&r| in_fold[r] != f).collect()).collect()
}

/// What one engine predicts for every row from the model conditioned on the other folds:
/// the predictive mean and latent variance of f at that row (no noise).
#[derive(Clone, Debug, PartialEq)]
pub struct HeldOut {
    /// Predictive mean per row.
    pub mean: Vec<f64>,
    /// Latent predictive variance per row.
    pub variance: Vec<f64>,
}

impl HeldOut {
    /// Room for `n` rows, filled fold by fold with [`HeldOut::set`].
    pub fn with_rows(n: usize) -> HeldOut {
        HeldOut { mean: vec![f64::NAN; n], variance: vec![f64::NAN; n] }
    }

    /// RMS of (target − held-out mean) over the rows of `assigned` (rows in no fold are not
    /// scored).
    pub fn rms(&self, y: &[f64], assigned: &[Vec<usize>]) -> f64 {
        let rows = assigned.iter().flatten();
        let count = assigned.iter().map(Vec::len).sum::<usize>().max(1);
        (rows.map(|&r| (y[r] - self.mean[r]).powi(2)).sum::<f64>() / count as f64).sqrt()
    }

    /// Store one fold's predictions at its held-out `rows`.
    pub fn set(&mut self, rows: &[usize], mean: &[f64], variance: &[f64]) {
        for ((&r, &m), &v) in rows.iter().zip(mean).zip(variance) {
            self.mean[r] = m;
            self.variance[r] = v.max(0.0);
        }
    }
}

/// k-fold cross-validation at the fitted hyperparameters.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct CrossValidation {
    /// Number of folds k.
    pub folds: usize,
    /// Seed of the random fold assignment (shuffled folds; 0 for blocked ones).
    pub seed: u64,
    /// Rows per block (blocked folds), `None` for shuffled folds.
    pub block: Option<usize>,
    /// RMS of (held-out target − predictive mean of the model fitted without its fold).
    pub rms: f64,
    /// The same RMS per fold.
    pub fold_rms: Vec<f64>,
    /// The held-out RMS with pairs of neighbouring rows held out instead of single ones
    /// (blocked folds of one row on one input column; `None` otherwise): the wider gaps
    /// tell how the error grows with the distance to the kept samples.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub paired_rms: Option<f64>,
    /// Fraction of held-out targets inside mean ± Z90 √(latent variance + noise variance).
    pub coverage90: f64,
    /// Fraction of held-out targets inside mean ± Z99 √(latent variance + noise variance).
    pub coverage99: f64,
    /// The smallest factor s on the latent standard deviation with which both bands,
    /// mean ± z √(s² latent variance + noise variance), hold at least their nominal share of
    /// the held-out targets (1 when they already do; see [`band_scale`]).
    pub band_scale: f64,
    /// The variance added to the calibrated band's latent variance, s² latent + floor: the
    /// targets' white scatter ([`white_variance`]) that the model's noise variance does not
    /// carry (0 when it does). A model that interpolates its samples has no latent variance
    /// at them, but a new reading there still scatters as its neighbours did.
    #[serde(default)]
    pub band_floor: f64,
    /// [`coverage90`](Self::coverage90) of the band widened by `band_scale`.
    pub calibrated_coverage90: f64,
    /// [`coverage99`](Self::coverage99) of the band widened by `band_scale`.
    pub calibrated_coverage99: f64,
}

impl CrossValidation {
    /// Score `held` (from folds `assigned`, made by `folds`) against the targets `y`, whose
    /// noise variances are `noise`; rows in no fold are not scored. `floor` is the calibrated
    /// band's [`band_floor`](Self::band_floor).
    pub fn score(
        folds: &Folds,
        assigned: &[Vec<usize>],
        y: &[f64],
        noise: &[f64],
        held: &HeldOut,
        floor: f64,
    ) -> CrossValidation {
        let sq = |r: usize| (y[r] - held.mean[r]).powi(2);
        let fold_rms = assigned
            .iter()
            .map(|rows| {
                (rows.iter().map(|&r| sq(r)).sum::<f64>() / rows.len().max(1) as f64).sqrt()
            })
            .collect();
        let rows: Vec<usize> = assigned.iter().flatten().copied().collect();
        let rms = held.rms(y, assigned);
        let residual: Vec<f64> = rows.iter().map(|&r| y[r] - held.mean[r]).collect();
        let latent: Vec<f64> = rows.iter().map(|&r| held.variance[r]).collect();
        let raw: Vec<f64> = rows.iter().map(|&r| noise[r]).collect();
        let floored: Vec<f64> = raw.iter().map(|e| e + floor).collect();
        let scale = band_scale(&residual, &latent, &floored);
        let (seed, block) = match *folds {
            Folds::Shuffled { seed, .. } => (seed, None),
            Folds::Blocked { block, .. } => (0, Some(block)),
        };
        CrossValidation {
            folds: folds.count(),
            seed,
            block,
            rms,
            fold_rms,
            paired_rms: None,
            coverage90: coverage(&residual, &latent, &raw, 1.0, Z90),
            coverage99: coverage(&residual, &latent, &raw, 1.0, Z99),
            band_scale: scale,
            band_floor: floor,
            calibrated_coverage90: coverage(&residual, &latent, &floored, scale, Z90),
            calibrated_coverage99: coverage(&residual, &latent, &floored, scale, Z99),
        }
    }
}

/// The held-out squared error of an interpolation between neighbouring samples, split into
/// the samples' white scatter W and a Brownian wander B per spacing: at fraction t of a gap
/// of g spacings, the target's own scatter, the neighbours' interpolated scatter and the
/// bridge give e² = W (1 + t² + (1 − t)²) + B t (1 − t) g. With single rows held out (t = ½,
/// g = 2: 1.5 W + 0.5 B = `single`²) and pairs (t = ⅓, g = 3: 14/9 W + 2/3 B = `paired`²),
/// (W, B) follow, both at least 0 (one of them alone when the other would be negative).
pub fn interpolation_error_parts(single: f64, paired: f64) -> (f64, f64) {
    let (e1, e2) = (single * single, paired * paired);
    let (a1, b1, a2, b2) = (1.5, 0.5, 14.0 / 9.0, 2.0 / 3.0);
    let det = a1 * b2 - b1 * a2;
    let w = (e1 * b2 - b1 * e2) / det;
    let b = (a1 * e2 - a2 * e1) / det;
    if w < 0.0 {
        (0.0, (e1 * b1 + e2 * b2) / (b1 * b1 + b2 * b2))
    } else if b < 0.0 {
        ((e1 * a1 + e2 * a2) / (a1 * a1 + a2 * a2), 0.0)
    } else {
        (w, b)
    }
}

/// The variance of a new reading right beside a sample that an interpolation between the
/// samples misses, 2 W ([`interpolation_error_parts`]): the reading's own scatter and the
/// sample's. An interpolating model has no latent variance there; a band floor of this size
/// covers it.
pub fn gapless_variance(single: f64, paired: f64) -> f64 {
    2.0 * interpolation_error_parts(single, paired).0
}

/// Fraction of `residual`s inside ± z √(s² latent + noise).
pub fn coverage(residual: &[f64], latent: &[f64], noise: &[f64], s: f64, z: f64) -> f64 {
    let inside = residual
        .iter()
        .zip(latent.iter().zip(noise))
        .filter(|(r, (v, e))| r.abs() <= z * (s * s * **v + **e).sqrt())
        .count();
    inside as f64 / residual.len().max(1) as f64
}

/// The smallest s ≥ 1 with which both the 90 % and the 99 % band hold at least their nominal
/// share of the residuals, and no smaller than the spread's factor (`spread_scale`): per level, the coverage is a step function of s that only grows,
/// so the least s is one of the values at which a residual enters the band,
/// s_i = √((r_i²/z² − noise_i) / latent_i); the answer is the nominal order statistic of
/// those. Infinite when a residual lies outside a band whatever s (zero latent variance).
pub fn band_scale(residual: &[f64], latent: &[f64], noise: &[f64]) -> f64 {
    let n = residual.len();
    if n == 0 {
        return 1.0;
    }
    let level = |z: f64, nominal: f64| -> f64 {
        let mut entry: Vec<f64> = residual
            .iter()
            .zip(latent.iter().zip(noise))
            .map(|(r, (v, e))| {
                let need = r * r / (z * z) - e;
                if need <= 0.0 {
                    0.0
                } else if *v > 0.0 {
                    (need / v).sqrt()
                } else {
                    f64::INFINITY
                }
            })
            .collect();
        entry.sort_by(f64::total_cmp);
        // the least s with #{s_i ≤ s} ≥ nominal · n
        let needed = ((nominal * n as f64) - 1e-9).ceil().max(1.0) as usize;
        entry[needed.min(n) - 1]
    };
    level(Z90, 0.90).max(level(Z99, 0.99)).max(spread_scale(residual, latent, noise)).max(1.0)
}

/// The factor from the residuals' spread rather than their tail: the s at which the mean of
/// r² / (s² latent + noise) is 1, times t_{0.995, m−1} / z_{0.995} for the m residuals (a
/// Gaussian band whose variance is estimated from m residuals needs Student-t quantiles).
/// The order statistic of [`band_scale`] rests on the largest few residuals; with tens of
/// residuals this uses all of them.
fn spread_scale(residual: &[f64], latent: &[f64], noise: &[f64]) -> f64 {
    let m = residual.len();
    let mean_z2 = |s: f64| {
        residual
            .iter()
            .zip(latent.iter().zip(noise))
            .map(|(r, (v, e))| r * r / (s * s * v + e).max(f64::MIN_POSITIVE))
            .sum::<f64>()
            / m as f64
    };
    if m < 3 || mean_z2(1.0) <= 1.0 {
        return 1.0;
    }
    // mean_z2 falls as s grows: bisect on ln s
    let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
    while mean_z2(hi.exp()) > 1.0 && hi < 50.0 {
        hi *= 2.0;
    }
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if mean_z2(mid.exp()) > 1.0 {
            lo = mid
        } else {
            hi = mid
        }
    }
    let nu = (m - 1) as f64;
    let z = Z99;
    // Cornish–Fisher expansion of Student's t quantile in 1/ν
    let t = z
        + (z.powi(3) + z) / (4.0 * nu)
        + (5.0 * z.powi(5) + 16.0 * z.powi(3) + 3.0 * z) / (96.0 * nu * nu);
    hi.exp() * t / z
}
