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

use crate::cascade::{Cascade, Propagation, StageData, StageSpec};
use crate::error::{Error, Result};
use crate::gp::{FitOptions, Mean, Noise};
use crate::kernels::{parse_kernel, KernelNode, LeafKind};
use crate::linalg::JitterPolicy;
use crate::lookup::{Interpolation, LookupCascade, LookupStage};
use crate::optimize::OptimizeOptions;
use crate::points::Points;
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use serde_json::{json, Value};

/// Number of sine/cosine pairs N_s in each sensor map g_i (eq. 2.38).
pub const N_SINES: usize = 10;
/// Number of equidistant y1 points over which the cost J (eq. 2.27) is evaluated.
pub const J_POINTS: usize = 2000;
const MONOTONE_GRID: usize = 1001;
const MAX_DRAWS: usize = 100_000;

/// The two simulation cases of §2.5.1, which differ in the D2 calibration points.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Case {
    /// Equidistant D2, N2 = 40.
    C21,
    /// D2 with limited reach, N2 = 64.
    C22,
}

impl Case {
    /// Parse `2.1` or `2.2`; `field` names it in errors.
    pub fn parse(s: &str, field: &str) -> Result<Case> {
        match s {
            "2.1" => Ok(Case::C21),
            "2.2" => Ok(Case::C22),
            other => Err(Error::field(field, format!("\"2.1\" or \"2.2\" (got \"{other}\")"))),
        }
    }
    /// The case's name as [`Case::parse`] reads it.
    pub fn name(self) -> &'static str {
        match self {
            Case::C21 => "2.1",
            Case::C22 => "2.2",
        }
    }
    /// True positions of D2.
    pub fn d2_grid(self) -> Vec<f64> {
        match self {
            Case::C21 => (0..40).map(|k| k as f64 / 39.0).collect(),
            Case::C22 => (0..100usize)
                .filter(|&k| !(k <= 7 || (40..=59).contains(&k) || k >= 92))
                .map(|k| k as f64 / 99.0)
                .collect(),
        }
    }
    /// The lookup table's interpolation in this case (§2.5.1).
    pub fn lookup_interpolation(self) -> Interpolation {
        match self {
            Case::C21 => Interpolation::Cubic,
            Case::C22 => Interpolation::Linear,
        }
    }
}

/// g(y*) = y* + Σ a_k sin(ω_k y*) + b_k cos(ω_k y*): a sensor's reading of true position y*.
#[derive(Clone, Debug, PartialEq)]
pub struct SensorMap {
    /// Sine amplitudes a_k.
    pub a: [f64; N_SINES],
    /// Cosine amplitudes b_k.
    pub b: [f64; N_SINES],
    /// Angular frequencies ω_k.
    pub omega: [f64; N_SINES],
}

impl SensorMap {
    /// g(y) at true position y.
    #[inline]
    pub fn eval(&self, y: f64) -> f64 {
        self.eval_deriv(y).0
    }

    /// g(y) and g′(y) from one sin_cos per term.
    #[inline]
    pub fn eval_deriv(&self, y: f64) -> (f64, f64) {
        let (mut g, mut d) = (y, 1.0);
        for k in 0..N_SINES {
            let w = self.omega[k];
            let (s, c) = (w * y).sin_cos();
            g += self.a[k] * s + self.b[k] * c;
            d += w * (self.a[k] * c - self.b[k] * s);
        }
        (g, d)
    }

    /// Assumption 1 on [0, 1] (see the module comment for how it is checked).
    pub fn is_strictly_increasing(&self) -> bool {
        let mut prev = f64::NEG_INFINITY;
        for i in 0..MONOTONE_GRID {
            let (g, d) = self.eval_deriv(i as f64 / (MONOTONE_GRID - 1) as f64);
            if !(d > 0.0) || !(g > prev) {
                return false;
            }
            prev = g;
        }
        true
    }

    /// y* with g(y*) = y, for y in [g(0), g(1)] (clamped outside): Newton from `guess`,
    /// falling back to bisection whenever a step leaves the bracket or shrinks too slowly.
    pub fn inverse(&self, y: f64, guess: f64) -> f64 {
        let (mut lo, mut hi) = (0.0f64, 1.0f64);
        if y <= self.eval(0.0) {
            return 0.0;
        }
        if y >= self.eval(1.0) {
            return 1.0;
        }
        let mut t = guess.clamp(0.0, 1.0);
        for _ in 0..200 {
            let (g, d) = self.eval_deriv(t);
            let r = g - y;
            if r == 0.0 {
                return t;
            }
            if r > 0.0 {
                hi = t;
            } else {
                lo = t;
            }
            let newton = t - r / d;
            let next = if d > 0.0 && newton > lo && newton < hi { newton } else { 0.5 * (lo + hi) };
            if (next - t).abs() < 1e-15 || hi - lo < 1e-15 {
                return next;
            }
            t = next;
        }
        t
    }
}

/// One simulated cascade: the maps and data sets D2 = {ȳ2, ȳ3}, D1 = {ȳ1, ȳ2}.
#[derive(Clone, Debug)]
pub struct Case2Data {
    /// Which case the data follow.
    pub case: Case,
    /// The true map g2 of sensor S2.
    pub g2: SensorMap,
    /// The true map g1 of sensor S1.
    pub g1: SensorMap,
    /// D2: readings ȳ2 of S2.
    pub d2_y2: Vec<f64>,
    /// D2: readings ȳ3 of the reference S3 at the same positions.
    pub d2_y3: Vec<f64>,
    /// D1: readings ȳ1 of S1.
    pub d1_y1: Vec<f64>,
    /// D1: readings ȳ2 of S2 at the same positions.
    pub d1_y2: Vec<f64>,
    /// Draws discarded for violating Assumption 1 before this one.
    pub rejections: usize,
}

/// SplitMix64 finaliser: decorrelates (seed, run) pairs into one generator seed.
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The generator seed of run `run` under `seed` (also the base of its optimiser seeds).
pub fn run_seed(seed: u64, run: u64) -> u64 {
    mix(mix(seed) ^ run.wrapping_mul(0xD1B5_4A32_D192_ED03))
}

/// The variances of eq. 2.38 (the second argument of N(·,·)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Generator {
    /// a_k, b_k, c_k, d_k ~ N(0, amplitude_var)
    pub amplitude_var: f64,
    /// ω_{i,k} ~ N(0, frequency_var)
    pub frequency_var: f64,
    /// ε ~ N(0, noise_var)
    pub noise_var: f64,
}

impl Default for Generator {
    /// Eq. 2.38: N(0, 1e−4) coefficients, N(0, 6) frequencies, N(0, 1e−8) noise.
    fn default() -> Self {
        Generator { amplitude_var: 1e-4, frequency_var: 6.0, noise_var: 1e-8 }
    }
}

/// The candidate map pairs (g2, g1) of a run, in the order its generator draws them; the first
/// pair satisfying Assumption 1 is used, the ones before it are the run's rejections.
pub struct Candidates {
    rng: rand::rngs::StdRng,
    amp: Normal<f64>,
    freq: Normal<f64>,
}

impl Candidates {
    /// The candidate draws of run `run` under `seed` (seeded from the pair alone).
    pub fn new(gen: &Generator, seed: u64, run: u64) -> Result<Candidates> {
        let bad = |f: &str| Error::field(f, "a finite variance >= 0");
        let amp = Normal::new(0.0, gen.amplitude_var.sqrt()).map_err(|_| bad("amplitudeVar"))?;
        let freq = Normal::new(0.0, gen.frequency_var.sqrt()).map_err(|_| bad("frequencyVar"))?;
        Ok(Candidates { rng: rand::rngs::StdRng::seed_from_u64(run_seed(seed, run)), amp, freq })
    }
    fn map(&mut self) -> SensorMap {
        let mut m = SensorMap { a: [0.0; N_SINES], b: [0.0; N_SINES], omega: [0.0; N_SINES] };
        for k in 0..N_SINES {
            m.a[k] = self.amp.sample(&mut self.rng);
            m.b[k] = self.amp.sample(&mut self.rng);
            m.omega[k] = self.freq.sample(&mut self.rng);
        }
        m
    }
}

impl Iterator for Candidates {
    type Item = (SensorMap, SensorMap);
    fn next(&mut self) -> Option<Self::Item> {
        let g2 = self.map();
        let g1 = self.map();
        Some((g2, g1))
    }
}

/// Simulate run `run` of Case 2.1/2.2 under `seed` (eq. 2.38) with N1 = `n1` points in D1.
pub fn simulate_case2(case: Case, seed: u64, run: u64, n1: usize) -> Result<Case2Data> {
    simulate_case2_with(&Generator::default(), case, seed, run, n1)
}

/// [`simulate_case2`] with other generator variances (tests of the rejection step).
pub fn simulate_case2_with(
    gen: &Generator,
    case: Case,
    seed: u64,
    run: u64,
    n1: usize,
) -> Result<Case2Data> {
    if n1 < 3 {
        return Err(Error::field("n1", format!("at least 3 points in D1 (got {n1})")));
    }
    if n1 > MAX_N1 {
        return Err(Error::field("n1", format!("at most {MAX_N1} points in D1 (got {n1})")));
    }
    let mut cands = Candidates::new(gen, seed, run)?;
    let eps = Normal::new(0.0, gen.noise_var.sqrt())
        .map_err(|_| Error::field("noiseVar", "a finite variance >= 0"))?;
    let mut rejections = 0;
    let (g2, g1) = loop {
        let (g2, g1) = cands.next().expect("an endless stream");
        if g2.is_strictly_increasing() && g1.is_strictly_increasing() {
            break (g2, g1);
        }
        rejections += 1;
        if rejections >= MAX_DRAWS {
            return Err(Error::Numerical {
                what: format!(
                    "run {run}: no strictly increasing pair of maps in {MAX_DRAWS} draws"
                ),
            });
        }
    };
    // The noise continues the same generator stream, after the accepted maps.
    let rng = &mut cands.rng;
    let grid2 = case.d2_grid();
    let mut d2_y2 = Vec::with_capacity(grid2.len());
    let mut d2_y3 = Vec::with_capacity(grid2.len());
    for &ys in &grid2 {
        d2_y2.push(g2.eval(ys) + eps.sample(rng));
        d2_y3.push(ys + eps.sample(rng));
    }
    let mut d1_y1 = Vec::with_capacity(n1);
    let mut d1_y2 = Vec::with_capacity(n1);
    for k in 0..n1 {
        let ys = k as f64 / (n1 - 1) as f64;
        d1_y1.push(g1.eval(ys) + eps.sample(rng));
        d1_y2.push(g2.eval(ys) + eps.sample(rng));
    }
    Ok(Case2Data { case, g2, g1, d2_y2, d2_y3, d1_y1, d1_y2, rejections })
}

impl Case2Data {
    /// The J grid: 2000 equidistant y1 on [g1(0), g1(1)] and the true f_{1→3}(y1) = g1⁻¹(y1).
    pub fn j_grid(&self) -> (Vec<f64>, Vec<f64>) {
        let (a, b) = (self.g1.eval(0.0), self.g1.eval(1.0));
        let y1: Vec<f64> =
            (0..J_POINTS).map(|i| a + (b - a) * i as f64 / (J_POINTS - 1) as f64).collect();
        let mut guess = 0.0;
        let truth = y1
            .iter()
            .map(|&y| {
                guess = self.g1.inverse(y, guess);
                guess
            })
            .collect();
        (y1, truth)
    }
}

impl Case2Data {
    /// The same run with D2 extended by readings at the positions `ystar` (ȳ2 = g2(y*) + ε,
    /// ȳ3 = y* + ε, ε ~ N(0, `noise_var`) drawn independently from a generator seeded by
    /// `seed`), appended after the case's own D2: a run whose calibration design was
    /// extended, e.g. by the measurement planner into Case 2.2's gaps.
    pub fn with_d2_points(&self, ystar: &[f64], noise_var: f64, seed: u64) -> Result<Case2Data> {
        let eps = Normal::new(0.0, noise_var.sqrt())
            .map_err(|_| Error::field("noiseVar", "a finite variance >= 0"))?;
        let mut rng = rand::rngs::StdRng::seed_from_u64(mix(seed));
        let mut out = self.clone();
        for &ys in ystar {
            out.d2_y2.push(self.g2.eval(ys) + eps.sample(&mut rng));
            out.d2_y3.push(ys + eps.sample(&mut rng));
        }
        Ok(out)
    }
}

/// Cost J of eq. (2.27) as an RMS over the grid.
pub fn cost_j(estimate: &[f64], truth: &[f64]) -> f64 {
    let s: f64 = estimate.iter().zip(truth).map(|(e, t)| (e - t) * (e - t)).sum();
    (s / truth.len() as f64).sqrt()
}

/// The methods compared in §2.5: GP cascades with each propagation mode (Algorithm 1 =
/// `Full`, Alternative 1 = `None`) and the lookup table (Alternative 2).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// A GP cascade (Algorithm 1) with this propagation mode.
    Gp(Propagation),
    /// The lookup table (Alternative 2).
    Lookup,
}

impl Method {
    /// The method's name (`full`, `literal`, `diagonal`, `none`, `lookup`).
    pub fn name(self) -> &'static str {
        match self {
            Method::Gp(p) => p.name(),
            Method::Lookup => "lookup",
        }
    }
    /// Parse a method name; `field` names it in errors.
    pub fn parse(s: &str, field: &str) -> Result<Method> {
        if s == "lookup" {
            return Ok(Method::Lookup);
        }
        Propagation::parse(s, field).map(Method::Gp).map_err(|_| {
            Error::field(
                field,
                format!("one of full, literal, diagonal, none, lookup (got \"{s}\")"),
            )
        })
    }
    /// The thesis's comparison: Algorithm 1, Alternative 1 and Alternative 2.
    pub const DEFAULT: [Method; 3] =
        [Method::Gp(Propagation::Full), Method::Gp(Propagation::None), Method::Lookup];
}

/// Optimiser effort per run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FitEffort {
    /// Random restarts of the stage-0 optimiser.
    pub restarts0: usize,
    /// Random restarts of the stage-1 optimiser.
    pub restarts1: usize,
    /// L-BFGS iterations per start.
    pub max_iter: u64,
}

impl Default for FitEffort {
    fn default() -> Self {
        FitEffort { restarts0: 2, restarts1: 0, max_iter: 200 }
    }
}

fn se_kernel(variance: f64, lengthscale: f64) -> Box<dyn crate::kernels::Kernel> {
    parse_kernel(&json!({"type": "se", "variance": variance, "lengthscale": lengthscale,
        "bounds": {"variance": [1e-8, 1.0], "lengthscale": [1e-2, 10.0]}}))
    .expect("a valid built-in spec")
}

fn sim_noise() -> Noise {
    let mut n = Noise::gaussian(1e-6);
    if let Some(l) = n.learned.as_mut() {
        l.bounds = (1e-12, 1e-2);
    }
    n
}

/// The predictive mean m(q) + Σ_i σ² exp(−(q − x_i)²/2ℓ²) α_i of a 1-D SE model with mean
/// m(q) = q on the equidistant grid q_j = a + jΔ, j < m — the J grid of eq. 2.27 — with the
/// Gaussian factors advanced by the exact recurrence e_{j+1} = e_j R_j, R_{j+1} = R_j e^{−Δ²/ℓ²}
/// outwards from each x_i and re-anchored with a fresh exp every 32 steps (relative rounding
/// ≲ 1e−13 per term instead of one exp per grid point: 200 000 exps per run become ~6 000).
/// Terms are dropped once e_j < 1e−40 (outwards from the peak they only shrink). `None` when
/// the model is not of that form.
fn se_mean_on_grid(model: &crate::gp::GpModel, a: f64, step: f64, m: usize) -> Option<Vec<f64>> {
    let KernelNode::Leaf(leaf) = model.kernel().node() else { return None };
    if leaf.kind != LeafKind::Se
        || model.mean() != Mean::Input(0)
        || model.train_x().dims() != 1
        || !(step > 0.0)
    {
        return None;
    }
    let s2 = leaf.value("variance");
    // one lengthscale for the one input; a per-dimension list is left to the general path
    let lengthscale = leaf.core.param("lengthscale");
    if lengthscale.per_dim {
        return None;
    }
    let l = lengthscale.values[0];
    let c = 0.5 / (l * l);
    let mut acc: Vec<f64> = (0..m).map(|j| a + j as f64 * step).collect();
    let x = model.train_x().data();
    let v = (-2.0 * c * step * step).exp();
    const ANCHOR: usize = 32;
    const TINY: f64 = 1e-40;
    for (&xi, &ai) in x.iter().zip(model.as_dense()?.alpha()) {
        let w = s2 * ai;
        let j0 = ((xi - a) / step).round().clamp(0.0, (m - 1) as f64) as usize;
        // forward: j = j0, j0+1, …
        let mut j = j0;
        while j < m {
            let d = a + j as f64 * step - xi;
            let mut e = (-c * d * d).exp();
            let mut r = (-c * (2.0 * d * step + step * step)).exp();
            let end = (j + ANCHOR).min(m);
            while j < end {
                acc[j] += w * e;
                e *= r;
                r *= v;
                j += 1;
            }
            if e < TINY && d >= 0.0 {
                break;
            }
        }
        // backward: j = j0−1, j0−2, …
        let mut j = j0 as isize - 1;
        while j >= 0 {
            let d = a + j as f64 * step - xi;
            let mut e = (-c * d * d).exp();
            let mut r = (-c * (-2.0 * d * step + step * step)).exp();
            let end = (j - ANCHOR as isize).max(-1);
            while j > end {
                acc[j as usize] += w * e;
                e *= r;
                r *= v;
                j -= 1;
            }
            if e < TINY && d <= 0.0 {
                break;
            }
        }
    }
    Some(acc)
}

/// Sort (x, y) pairs by x, so noisy readings of a monotone map form a lookup table.
fn sorted_pairs(x: &[f64], y: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let mut idx: Vec<usize> = (0..x.len()).collect();
    idx.sort_by(|&a, &b| x[a].total_cmp(&x[b]));
    (idx.iter().map(|&i| x[i]).collect(), idx.iter().map(|&i| y[i]).collect())
}

/// The fitted models of one run: the stage-0 fit (shared by every GP method, fitted once,
/// lazily) and each method's final stage.
struct RunFits<'a> {
    data: &'a Case2Data,
    effort: FitEffort,
    opt_seed: u64,
    stage0: Option<Result<Cascade>>,
}

impl RunFits<'_> {
    fn options(&self, restarts: usize, salt: u64) -> FitOptions {
        FitOptions {
            optimize: Some(OptimizeOptions {
                restarts,
                max_iter: self.effort.max_iter,
                seed: mix(self.opt_seed ^ salt),
                ..OptimizeOptions::default()
            }),
            jitter: JitterPolicy::default(),
            ..FitOptions::default()
        }
    }

    /// f̂_{1→3} of GP method `p` (Algorithm 1 with propagation `p`).
    fn gp(&mut self, p: Propagation) -> Result<crate::gp::GpModel> {
        let d = self.data;
        let x2 = Points::from_column(d.d2_y2.clone(), "d2.y2")?;
        let x1 = Points::from_column(d.d1_y1.clone(), "d1.y1")?;
        let r1 = Points::from_column(d.d1_y2.clone(), "d1.y2")?;
        let o0 = self.options(self.effort.restarts0, 1);
        let o1 = self.options(self.effort.restarts1, 2);
        let s0 = self.stage0.get_or_insert_with(|| fit_stage0_with(x2, d, o0));
        let s0 = s0.as_ref().map_err(Clone::clone)?;
        let prev = &s0.stages()[0].model;
        let spec1 = StageSpec {
            input: x1,
            data: StageData::Reference(r1),
            kernel: se_kernel(1e-3, 0.3),
            mean: Mean::Input(0),
            noise: sim_noise(),
            options: o1,
        };
        Cascade::fit_stage_after(prev, spec1, p, true)
    }
}

/// The stage-0 fit f̂_{2→3} on D2 (the one every GP method of a run shares).
fn fit_stage0_with(x2: Points, d: &Case2Data, o0: FitOptions) -> Result<Cascade> {
    let spec = StageSpec {
        input: x2,
        data: StageData::Target(d.d2_y3.clone()),
        kernel: se_kernel(1e-3, 0.3),
        mean: Mean::Input(0),
        noise: sim_noise(),
        options: o0,
    };
    Cascade::fit(vec![spec], Propagation::Full, false)
}

/// The fitted stage-0 model f̂_{2→3} of a run, exactly as [`evaluate_run`] fits it with the
/// same `effort` and `opt_seed` (for planning where D2 should be extended).
pub fn fit_stage0(
    data: &Case2Data,
    effort: FitEffort,
    opt_seed: u64,
) -> Result<crate::gp::GpModel> {
    let fits = RunFits { data, effort, opt_seed, stage0: None };
    let x2 = Points::from_column(data.d2_y2.clone(), "d2.y2")?;
    let c = fit_stage0_with(x2, data, fits.options(effort.restarts0, 1))?;
    Ok(c.stages()[0].model.clone())
}

/// J of every method in `methods` for one simulated run; per-method errors are returned as
/// such so one failed fit does not lose the others.
pub fn evaluate_run(
    data: &Case2Data,
    methods: &[Method],
    effort: FitEffort,
    opt_seed: u64,
) -> Vec<Result<f64>> {
    let (y1q, truth) = data.j_grid();
    let q = Points::from_column(y1q.clone(), "y1").expect("finite grid");
    let mut fits = RunFits { data, effort, opt_seed, stage0: None };
    let mut out = Vec::with_capacity(methods.len());
    for &m in methods {
        let r = match m {
            Method::Lookup => {
                let (a, b) = sorted_pairs(&data.d2_y2, &data.d2_y3);
                let (c, d) = sorted_pairs(&data.d1_y1, &data.d1_y2);
                let stages = [
                    LookupStage { input: a, target_or_reference: b },
                    LookupStage { input: c, target_or_reference: d },
                ];
                LookupCascade::fit(&stages, data.case.lookup_interpolation())
                    .map(|lc| cost_j(&lc.predict(&y1q), &truth))
            }
            Method::Gp(p) => fits.gp(p).and_then(|model| {
                let est = match se_mean_on_grid(
                    &model,
                    y1q[0],
                    (y1q[J_POINTS - 1] - y1q[0]) / (J_POINTS - 1) as f64,
                    J_POINTS,
                ) {
                    Some(v) => v,
                    None => model.predict_mean(&q)?,
                };
                Ok(cost_j(&est, &truth))
            }),
        };
        out.push(r.and_then(|j| {
            if j.is_finite() {
                Ok(j)
            } else {
                Err(Error::Numerical { what: format!("{}: non-finite J", m.name()) })
            }
        }));
    }
    out
}

/// Two-sided 99 % quantile of the standard normal.
pub const Z99: f64 = 2.575_829_303_548_901;

/// How well a band describes one run's error on the J grid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BandCoverage {
    /// Fraction of the grid where the truth lies inside mean ± z·σ.
    pub coverage: f64,
    /// RMS over the grid of the band's σ.
    pub band_rms: f64,
    /// RMS over the grid of the actual error (mean − truth).
    pub error_rms: f64,
}

/// Honest uncertainty: for each GP method of one run, how the cascade's pointwise band
/// mean ± `z`·σ of f̂_{1→3} (`Cascade::predict`: latent + noise + upstream; `z` = [`Z99`] for
/// the 99 % band) covers the true map on the J grid, and the band's RMS σ beside the actual
/// error's RMS. The lookup table has no band (an error).
pub fn band_coverage_run(
    data: &Case2Data,
    methods: &[Method],
    effort: FitEffort,
    opt_seed: u64,
    z: f64,
) -> Vec<Result<BandCoverage>> {
    let (y1q, truth) = data.j_grid();
    let q = Points::from_column(y1q, "y1").expect("finite grid");
    let mut fits = RunFits { data, effort, opt_seed, stage0: None };
    methods
        .iter()
        .map(|&m| match m {
            Method::Lookup => {
                Err(Error::field("methods", "GP methods (a lookup table has no predictive band)"))
            }
            Method::Gp(p) => fits.gp(p).and_then(|model| {
                let first =
                    fits.stage0.as_ref().expect("fitted by gp()").as_ref().map_err(Clone::clone)?;
                let cascade = Cascade::with_stage(
                    first,
                    model,
                    Points::from_column(data.d1_y2.clone(), "d1.y2")?,
                    p,
                )?;
                let pr = cascade.predict(&q, false)?;
                let n = truth.len() as f64;
                let inside = (0..truth.len())
                    .filter(|&i| {
                        (pr.mean[i] - truth[i]).abs() <= z * pr.variance[i].max(0.0).sqrt()
                    })
                    .count();
                let band_rms = (pr.variance.iter().sum::<f64>() / n).sqrt();
                let error_rms =
                    ((0..truth.len()).map(|i| (pr.mean[i] - truth[i]).powi(2)).sum::<f64>() / n)
                        .sqrt();
                Ok(BandCoverage { coverage: inside as f64 / n, band_rms, error_rms })
            }),
        })
        .collect()
}

/// Monte Carlo options (`monteCarloCase2`).
#[derive(Clone, Debug, PartialEq)]
pub struct McOptions {
    /// Case 2.1 or 2.2.
    pub case: Case,
    /// Number of runs M_C.
    pub runs: usize,
    /// Global index of the first run (for sharded studies).
    pub first_run: u64,
    /// Seed of the whole study.
    pub seed: u64,
    /// Number of D1 points N1.
    pub n1: usize,
    /// The methods to compare.
    pub methods: Vec<Method>,
    /// Optimiser effort per run.
    pub effort: FitEffort,
}

/// Largest N1 (D1 points) a run accepts: the simulator's limit ([`simulate_case2`]).
pub const MAX_N1: usize = 100_000;
/// Largest number of runs per call (a shard; split larger studies with `firstRun`).
pub const MAX_RUNS: usize = 10_000_000;
/// Largest number of random optimiser restarts per stage.
pub const MAX_RESTARTS: usize = 100;

/// The D1 size as given, out of range.
fn n1_out_of_range(got: impl std::fmt::Display) -> Error {
    Error::field("n1", format!("a number of D1 points between 3 and {MAX_N1} (got {got})"))
}

impl McOptions {
    /// `runs` runs of `case` under `seed` with the default N1, methods and effort.
    pub fn new(case: Case, runs: usize, seed: u64) -> Self {
        McOptions {
            case,
            runs,
            first_run: 0,
            seed,
            n1: 100,
            methods: Method::DEFAULT.to_vec(),
            effort: FitEffort::default(),
        }
    }

    /// `{case, runs, firstRun?, seed, n1?, methods?, restarts0?, restarts1?, maxIter?}`,
    /// range-checked by [`McOptions::validate`].
    pub fn from_json(v: &Value) -> Result<McOptions> {
        let obj = v.as_object().ok_or_else(|| {
            Error::field("options", "an object {case, runs, firstRun?, seed, n1?, methods?}")
        })?;
        const KEYS: &[&str] = &[
            "case",
            "runs",
            "firstRun",
            "seed",
            "n1",
            "methods",
            "restarts0",
            "restarts1",
            "maxIter",
        ];
        if let Some(k) = obj.keys().find(|k| !KEYS.contains(&k.as_str())) {
            return Err(Error::field(
                crate::error::key(k),
                format!("no such option; use {}", KEYS.join(", ")),
            ));
        }
        let case = Case::parse(
            obj.get("case")
                .and_then(Value::as_str)
                .ok_or_else(|| Error::field("case", "\"2.1\" or \"2.2\""))?,
            "case",
        )?;
        let int = |k: &str, default: Option<u64>| -> Result<u64> {
            match obj.get(k) {
                None | Some(Value::Null) => {
                    default.ok_or_else(|| Error::field(k, "a non-negative integer"))
                }
                Some(v) => v
                    .as_u64()
                    .ok_or_else(|| Error::field(k, format!("a non-negative integer (got {v})"))),
            }
        };
        // Sizes are compared as given (u64) before they become usize, which is 32 bits on
        // wasm32: a huge value is reported as such, never truncated or clamped.
        let at_most = |k: &str, n: u64, max: usize, what: &str| -> Result<usize> {
            if n > max as u64 {
                return Err(Error::field(k, format!("at most {max} {what} (got {n})")));
            }
            Ok(n as usize)
        };
        let runs = at_most(
            "runs",
            int("runs", None)?,
            MAX_RUNS,
            "runs per call; split larger studies into shards with firstRun",
        )?;
        let mut o = McOptions::new(case, runs, int("seed", None)?);
        o.first_run = int("firstRun", Some(0))?;
        let n1 = int("n1", Some(o.n1 as u64))?;
        if n1 > MAX_N1 as u64 {
            return Err(n1_out_of_range(n1));
        }
        o.n1 = n1 as usize;
        o.effort.restarts0 = at_most(
            "restarts0",
            int("restarts0", Some(o.effort.restarts0 as u64))?,
            MAX_RESTARTS,
            "random restarts",
        )?;
        o.effort.restarts1 = at_most(
            "restarts1",
            int("restarts1", Some(o.effort.restarts1 as u64))?,
            MAX_RESTARTS,
            "random restarts",
        )?;
        o.effort.max_iter = int("maxIter", Some(o.effort.max_iter))?;
        if let Some(m) = obj.get("methods").filter(|m| !m.is_null()) {
            let list = m
                .as_array()
                .filter(|l| !l.is_empty())
                .ok_or_else(|| Error::field("methods", METHODS_EXPECTED))?;
            o.methods = list
                .iter()
                .enumerate()
                .map(|(i, v)| Method::parse(v.as_str().unwrap_or(""), &format!("methods[{i}]")))
                .collect::<Result<Vec<_>>>()?;
        }
        o.validate()?;
        Ok(o)
    }

    /// The range checks of every entry point (`monteCarloCase2`, `cascal mc`), with the JS
    /// field names (`n1`, `runs`, `firstRun`, `restarts0`, `restarts1`, `methods`):
    /// - `n1` in 3..=[`MAX_N1`] (the simulator's D1 limit), and, when a GP method is asked
    ///   for, small enough for the stage-1 GP on D1 — its training covariance is 3 dense
    ///   N1 × N1 copies (the check `GpModel` fits make), so at the default budget N1 ≤ 6688
    ///   in wasm (1 GiB) and ≤ 18918 natively (8 GiB). Past that every run would fail with
    ///   the same memory error; this reports it once, before any run.
    /// - `runs` ≤ [`MAX_RUNS`] and `firstRun + runs` within u64 (run indices do not wrap);
    /// - `restarts0`, `restarts1` ≤ [`MAX_RESTARTS`];
    /// - `methods` non-empty, each method once.
    pub fn validate(&self) -> Result<()> {
        if self.runs > MAX_RUNS {
            return Err(Error::field("runs", format!("at most {MAX_RUNS} runs per call; split larger studies into shards with firstRun (got {})", self.runs)));
        }
        if self.first_run.checked_add(self.runs as u64).is_none() {
            return Err(Error::field(
                "firstRun",
                format!(
                    "a first run index with firstRun + runs ≤ {} (got {} + {})",
                    u64::MAX,
                    self.first_run,
                    self.runs
                ),
            ));
        }
        if !(3..=MAX_N1).contains(&self.n1) {
            return Err(n1_out_of_range(self.n1));
        }
        for (k, r) in [("restarts0", self.effort.restarts0), ("restarts1", self.effort.restarts1)] {
            if r > MAX_RESTARTS {
                return Err(Error::field(
                    k,
                    format!("at most {MAX_RESTARTS} random restarts (got {r})"),
                ));
            }
        }
        if self.methods.is_empty() {
            return Err(Error::field("methods", METHODS_EXPECTED));
        }
        for (i, m) in self.methods.iter().enumerate() {
            if self.methods[..i].contains(m) {
                return Err(Error::field(
                    format!("methods[{i}]"),
                    format!("each method once (\"{}\" repeats)", m.name()),
                ));
            }
        }
        if self.methods.iter().any(|m| matches!(m, Method::Gp(_))) {
            if let Err(Error::TooLarge { bytes, budget, .. }) =
                crate::linalg::check_dense("the stage-1 training covariance", self.n1, self.n1, 3)
            {
                let max = max_square(budget / 24);
                return Err(Error::field(
                    "n1",
                    format!(
                        "at most {max} D1 points with the GP methods (got {}): the stage-1 GP on D1 holds 3 dense N1 × N1 matrices, \
                         about {:.1} MB, over the dense-memory budget of {:.1} MB; use fewer points, or methods: [\"lookup\"]",
                        self.n1,
                        bytes as f64 / 1e6,
                        budget as f64 / 1e6
                    ),
                ));
            }
        }
        Ok(())
    }
}

const METHODS_EXPECTED: &str = "a non-empty list of full, literal, diagonal, none, lookup";

/// The largest m with m² ≤ x.
fn max_square(x: u64) -> u64 {
    let mut m = (x as f64).sqrt() as u64;
    while m.checked_mul(m).is_none_or(|mm| mm > x) {
        m -= 1;
    }
    while (m + 1).checked_mul(m + 1).is_some_and(|mm| mm <= x) {
        m += 1;
    }
    m
}

/// One run's outcome.
#[derive(Clone, Debug)]
pub struct RunOutcome {
    /// The run's global index.
    pub run: u64,
    /// Draws discarded for violating Assumption 1.
    pub rejections: usize,
    /// J (eq. 2.27) per method, or why that method's fit failed.
    pub j: Vec<Result<f64>>,
}

/// Simulate and evaluate run `run` (global index) under `opts`.
pub fn run_one(opts: &McOptions, run: u64) -> RunOutcome {
    match simulate_case2(opts.case, opts.seed, run, opts.n1) {
        Ok(data) => {
            let j = evaluate_run(&data, &opts.methods, opts.effort, run_seed(opts.seed, run));
            RunOutcome { run, rejections: data.rejections, j }
        }
        Err(e) => RunOutcome {
            run,
            rejections: 0,
            j: opts.methods.iter().map(|_| Err(e.clone())).collect(),
        },
    }
}

/// Monte Carlo over runs `first_run .. first_run + runs`, one after the other, calling
/// `progress(done, total)` after each run (the wasm path; shards go to Web Workers).
pub fn monte_carlo_case2(opts: &McOptions, progress: &mut dyn FnMut(usize, usize)) -> McResult {
    let mut outcomes = Vec::with_capacity(opts.runs);
    for i in 0..opts.runs {
        outcomes.push(run_one(opts, opts.first_run + i as u64));
        progress(i + 1, opts.runs);
    }
    McResult::collect(opts, outcomes)
}

/// The same on all cores (native only). `progress` may be called from any thread.
#[cfg(not(target_arch = "wasm32"))]
pub fn monte_carlo_case2_parallel(
    opts: &McOptions,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> McResult {
    use rayon::prelude::*;
    use std::sync::atomic::{AtomicUsize, Ordering};
    let done = AtomicUsize::new(0);
    let outcomes: Vec<RunOutcome> = (0..opts.runs as u64)
        .into_par_iter()
        .map(|i| {
            let o = run_one(opts, opts.first_run + i);
            progress(done.fetch_add(1, Ordering::Relaxed) + 1, opts.runs);
            o
        })
        .collect();
    McResult::collect(opts, outcomes)
}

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
    fn collect(opts: &McOptions, outcomes: Vec<RunOutcome>) -> McResult {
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
