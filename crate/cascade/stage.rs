//! One stage's fit: the engine plan followed with progress events, and a later stage's
//! virtual regression on the stage above's predictive distribution (eq. 2.33–2.35).

use super::*;

/// The cost model's seconds for the engine a plan chose.
pub(super) fn plan_seconds(choice: &crate::gp::EngineChoice) -> f64 {
    let c = &choice.cost;
    if choice.name == Engine::Fourier {
        c.fourier.unwrap_or(0.0)
    } else if choice.name == Engine::StateSpace {
        c.statespace.unwrap_or(0.0)
    } else {
        c.dense.unwrap_or(0.0)
    }
}

pub(super) fn over_budget_advice(
    k: usize,
    n: usize,
    bytes: u64,
    engine: Engine,
    reason: &str,
) -> String {
    let gb = |b: u64| format!("{:.1} GB", b as f64 / 1e9);
    format!(
        "stages[{k}]: the {engine} engine needs about {} for {n} rows, over the memory budget of {} ({reason}). Use a kernel the Fourier engine fits exactly (products of periodic kernels with fixed periods, or sums of them, with gaussian noise and propagation \"none\" or \"full\"), or fewer rows (thin the sweep)",
        gb(bytes),
        gb(crate::linalg::dense_budget())
    )
}

/// Counts one stage's likelihood evaluations and reports them.
struct Observer<'a> {
    event: std::cell::RefCell<ProgressEvent>,
    on_progress: &'a dyn Fn(&ProgressEvent),
}

impl<'a> Observer<'a> {
    fn new(
        stage: usize,
        stages: usize,
        engine: Engine,
        estimated_seconds: f64,
        options: &FitOptions,
        subsampled: Option<usize>,
        on_progress: &'a dyn Fn(&ProgressEvent),
    ) -> Self {
        let event = ProgressEvent {
            stage,
            stages,
            evaluation: 0,
            expected_evaluations: options.expected_evaluations(),
            max_evaluations: options.max_evaluations(subsampled),
            engine,
            estimated_seconds,
        };
        Observer { event: std::cell::RefCell::new(event), on_progress }
    }
    fn tick(&self) {
        let mut e = self.event.borrow_mut();
        e.evaluation += 1;
        (self.on_progress)(&e);
    }
}

/// Fit stage `k` of `n_stages` on the engine `plan` chose, reporting every likelihood
/// evaluation to `on_progress`; errors are named under `stages[k]`.
#[allow(clippy::too_many_arguments)]
pub(super) fn fit_on_plan(
    k: usize,
    n_stages: usize,
    plan: crate::gp::EnginePlan,
    problem: Problem,
    options: &FitOptions,
    on_progress: &dyn Fn(&ProgressEvent),
) -> Result<GpModel> {
    let subsampled = plan
        .subsample_default()
        .and_then(|rows| options.subset_rows(problem.x.len(), rows))
        .map(|_| problem.kernel.n_theta() + problem.noise.n_theta());
    let observer = Observer::new(
        k,
        n_stages,
        plan.choice.name,
        plan_seconds(&plan.choice),
        options,
        subsampled,
        on_progress,
    );
    GpModel::fit_planned(plan, problem, options, &|| observer.tick())
        .map_err(|e| e.within(&format!("stages[{k}]")))
}

/// A later stage before its fit (eq. 2.33–2.35).
pub(super) struct VirtualStage {
    pub(super) k: usize,
    pub(super) n_stages: usize,
    pub(super) input: Points,
    pub(super) kernel: Box<dyn Kernel>,
    pub(super) mean: Mean,
    pub(super) learned: Option<LearnedNoise>,
    pub(super) options: FitOptions,
}

impl VirtualStage {
    /// Targets and likelihood covariance from the stage above's predictive distribution at
    /// the reference readings, then the fit; returns the model and the propagated rank.
    pub(super) fn fit(
        self,
        prev: &GpModel,
        reference: &Points,
        propagation: Propagation,
        warm_start: bool,
        on_progress: &dyn Fn(&ProgressEvent),
    ) -> Result<(GpModel, usize)> {
        let VirtualStage { k, n_stages, input, mut kernel, mean, learned, options } = self;
        let at = format!("stages[{k}]");
        let n = input.len();
        let mut learned = learned;
        if warm_start && kernel.n_theta() == prev.kernel().n_theta() {
            kernel.set_theta(&prev.kernel().theta_vec());
            if let (Some(l), Some(pl)) = (learned.as_mut(), prev.noise().learned.as_ref()) {
                if !l.fixed {
                    l.variance = pl.variance.clamp(l.bounds.0, l.bounds.1);
                }
            }
        }
        if propagation != Propagation::Literal && learned.is_none() {
            return Err(Error::field(
                format!("{at}.noise"),
                format!("a gaussian noise (σ²) for propagation \"{}\"", propagation.name()),
            ));
        }
        let in_reference = |e: Error| e.within(&format!("{at}.reference"));
        // Mode full on a stage another engine than the dense one can take with a low-rank
        // likelihood: the propagated covariance as a compressed factor, when the stage above
        // has one of low rank, with the stage above's mean at the references from the same pass.
        let mut factor = None;
        if propagation == Propagation::Full
            && takes_low_rank_exactly(kernel.as_ref(), input.dims(), &options)?
        {
            let (mean, f) = prev
                .predictive_mean_and_factor(reference, PROPAGATED_RANK_TOL, MAX_PROPAGATED_RANK)
                .map_err(in_reference)?;
            if let Some(f) = f {
                factor = Some((compress_factor(&f, PROPAGATED_RANK_TOL)?, mean));
            }
        }
        let plan_for = |noise: &Noise| {
            plan_engine(kernel.as_ref(), input.dims(), n, NoiseForm::of(noise), &options)
                .map_err(|e| e.within(&at))
        };
        let full = |learned| -> Result<(Vec<f64>, Noise)> {
            let p = prev.predict(reference, true).map_err(in_reference)?;
            Ok((p.mean, Noise::full(n, p.cov.expect("asked for covariance"), learned)))
        };
        let (targets, noise, rank, plan) = match (propagation, factor) {
            (Propagation::Full, Some((f, targets))) => {
                let rank = f.ncols();
                let noise = Noise { fixed: FixedNoise::LowRank(f), learned };
                let plan = plan_for(&noise)?;
                if plan.choice.name != Engine::Dense {
                    (targets, noise, rank, plan)
                } else {
                    // the dense engine is cheaper here: it takes the exact covariance
                    let (targets, noise) = full(noise.learned)?;
                    let plan = plan_for(&noise)?;
                    (targets, noise, 0, plan)
                }
            }
            (propagation, _) => {
                let (targets, noise) = match propagation {
                    Propagation::Full => full(learned)?,
                    Propagation::Literal => full(None)?,
                    Propagation::Diagonal => {
                        let p = prev.predict(reference, false).map_err(in_reference)?;
                        (p.mean, Noise { fixed: FixedNoise::PerPoint(p.variance), learned })
                    }
                    Propagation::None => (
                        prev.predict_mean(reference).map_err(in_reference)?,
                        Noise { fixed: FixedNoise::None, learned },
                    ),
                };
                let plan = plan_for(&noise)?;
                (targets, noise, 0, plan)
            }
        };
        let model = fit_on_plan(
            k,
            n_stages,
            plan,
            Problem { x: input, y: targets, kernel, mean, noise },
            &options,
            on_progress,
        )?;
        Ok((model, rank))
    }
}
