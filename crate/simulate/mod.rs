//! The Monte Carlo study of thesis §2.5 (eq. 2.38, Cases 2.1/2.2, cost J of eq. 2.27,
//! Figures 2.12/2.13).
//!
//! Generators (eq. 2.38), the second argument of N(·,·) a variance throughout:
//! y3 = y* + ε, y2 = g2(y*) + ε, y1 = g1(y*) + ε with g_i(y*) = y* + Σ_{k<10} a_k sin(ω_k y*) +
//! b_k cos(ω_k y*), a_k, b_k ~ N(0, 1e−4), ω_k ~ N(0, 6), ε ~ N(0, 1e−8), y* ∈ [0, 1].
//!
//! Choices where the thesis is silent (listed in the report too):
//! - ε is drawn independently for every reading of every sensor.
//! - Assumption 1 (strictly increasing maps) is checked as g_i′(y*) > 0 on 1001 equidistant
//!   points of [0, 1] (the largest |ω| in practice is ≲ 12, so features are ≳ 0.1 wide, far
//!   wider than the 1e−3 spacing) plus g_i(0) < … < g_i(1) on the same grid; a draw that
//!   fails for either sensor is discarded whole and redrawn, and the discards are counted.
//! - Case 2.1: D2 at y* = k/39, k = 0..39 (N2 = 40). Case 2.2: y* = k/99 with indices 0–7,
//!   40–59 and 92–99 removed, N2 = 64 (8 + 20 + 8 = 36 removed: the thesis's "10 % on either
//!   edge, 20 % in the centre" would remove 40 and leave 60, not the 64 it states; we keep its
//!   N2 = 64 with 8 % edges and a 20 % centre). D1 at N1 equidistant y* on [0, 1] (default 100).
//! - J (eq. 2.27) is the RMS of f̂_{1→3} − f_{1→3} over 2000 equidistant y1 spanning
//!   [g1(0), g1(1)], the range of y1 on y* ∈ [0, 1]; the true f_{1→3} = g1⁻¹ comes from a
//!   safeguarded Newton iteration (bisection fallback, bracket kept) to |Δ| < 1e−15.
//! - GP stages: mean m(y) = y, SE kernel (eq. 2.36) with variance ∈ [1e−8, 1], lengthscale ∈
//!   [1e−2, 10], learned σn² ∈ [1e−12, 1e−2]; stage 0 (f̂_{2→3}) optimised from a fixed start
//!   plus `restarts0` random starts; stage 1 warm-started from stage 0's optimum plus
//!   `restarts1` random starts (allowed, not in the thesis). The GP methods share one stage-0 fit.
//! - The lookup method uses a cubic spline in Case 2.1 and linear interpolation in Case 2.2
//!   (§2.5.1); the noisy D2/D1 readings are sorted by input before tabulation.
//! - A run whose fit fails for a method records J = NaN for it; the runner counts these
//!   failures per method, reports the first messages, and leaves them out of the summary.
//!
//! Reproducibility: run r's generator is seeded from (seed, r) alone (SplitMix64 of both), and
//! the optimiser seeds derive from the same, so any split of runs into shards gives the same
//! per-run J. Natively, runs are spread over all cores with rayon. Across platforms, per-run
//! values can differ in the last bits (the platform's libm sin/exp), not statistically.

mod case;
mod grid;
mod monte_carlo;
mod result;
mod run;

pub use case::{
    cost_j, run_seed, simulate_case2, simulate_case2_with, Candidates, Case, Case2Data,
    Case2Request, Generator, SensorMap,
};
pub use monte_carlo::{
    monte_carlo_case2, run_one, McOptions, RunOutcome, MAX_N1, MAX_RESTARTS, MAX_RUNS,
};
#[cfg(not(target_arch = "wasm32"))]
pub use monte_carlo::{monte_carlo_case2_parallel, parallel_threads};
pub use result::{quantile, McResult, Summary};
pub use run::{band_coverage_run, evaluate_run, fit_stage0, BandCoverage, FitEffort, Method, Z99};

/// Number of sine/cosine pairs N_s in each sensor map g_i (eq. 2.38).
pub const N_SINES: usize = 10;
/// Number of equidistant y1 points over which the cost J (eq. 2.27) is evaluated.
pub const J_POINTS: usize = 2000;
