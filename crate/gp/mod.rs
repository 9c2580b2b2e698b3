//! Gaussian-process regression (thesis eq. 2.26, 2.37): one model type ([`GpModel`]) on
//! interchangeable engines ([`Engine`]: dense, Fourier), one likelihood type ([`Noise`]).

mod bounds;
mod dense;
mod evidence;
mod mean;
mod model;
mod noise;
mod same_model;
mod starts;

pub use bounds::{data_scaled_bounds, widen_unset_bounds};
pub(crate) use dense::{optimizer_warnings, validate};
pub use dense::{theta_names, DenseGp};
pub use evidence::{
    lml_gradient, posterior, posterior_with_gradient, posterior_with_gradient_in, EvidenceScratch,
    Posterior,
};
pub use mean::Mean;
pub use model::{
    plan_engine, CostEstimate, CostModel, CrossValidation, Engine, EngineChoice, EnginePlan,
    FitOptions, FitReport, FourierOptions, GpModel, NoiseForm, Prediction, Samples, COST_MODEL,
};
pub use noise::{FixedNoise, LearnedNoise, Noise, DEFAULT_NOISE_BOUNDS};
pub use same_model::{same_covariance, SAME_MODEL_NATS};
pub use starts::{informed_starts, DataScales};
