//! Gaussian-process regression (thesis eq. 2.26, 2.37): one model type ([`GpModel`]) that owns
//! the data, the prior and the likelihood ([`Noise`]), on interchangeable [`engines`] (dense,
//! Fourier, state-space) chosen per fit ([`Engine`], [`plan_engine`]).

mod bounds;
pub mod engines;
mod evidence;
mod fit;
mod mean;
mod model;
mod noise;
mod request;
mod same_model;
pub mod select;
mod starts;
mod validation;

pub use bounds::{data_scaled_bounds, widen_unset_bounds};
pub(crate) use engines::dense::{optimizer_warnings, validate};
pub use engines::dense::{theta_names, DenseGp};
pub use engines::{plan_engine, CostModel, EnginePlan, COST_MODEL};
pub use evidence::{
    lml_gradient, posterior, posterior_with_gradient, posterior_with_gradient_in, EvidenceScratch,
    Posterior,
};
pub use fit::{
    Band, Conditioned, CostEstimate, Engine, EngineChoice, FitOptions, FitReport, FourierOptions,
    Prediction, Problem, Samples,
};
pub use mean::Mean;
pub use model::GpModel;
pub use noise::{FixedNoise, LearnedNoise, Noise, NoiseForm, DEFAULT_NOISE_BOUNDS};
pub use request::{FitRequest, KernelChoice, CV_BY_DEFAULT_MAX_ROWS};
pub use same_model::{same_covariance, SAME_MODEL_NATS};
pub use starts::{informed_starts, DataScales};
pub use validation::{
    band_scale, coverage, gapless_variance, interpolation_error_parts, white_variance,
    CrossValidation, Folds, HeldOut, Z90, Z99,
};
