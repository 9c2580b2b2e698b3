//! Exact Gaussian-process regression (thesis eq. 2.26, 2.37).

mod evidence;
mod mean;
mod model;
mod noise;

pub use evidence::{lml_gradient, posterior, posterior_with_gradient, Posterior};
pub use mean::Mean;
pub use model::{FitOptions, FitReport, GpModel, Prediction};
pub use noise::{FixedNoise, LearnedNoise, Noise, DEFAULT_NOISE_BOUNDS};
