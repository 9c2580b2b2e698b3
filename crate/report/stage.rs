//! One stage's sections of the report: the fitted model (engine, kernel, hyperparameters with
//! those at a bound flagged, σ², log marginal likelihood of eq. 2.37), its residuals at the
//! training inputs, and the estimated inaccuracy η̂(x) = f̂(x) − x_d with its 99 % band over
//! the domain (thesis §2.4.4), drawn as line plots (1-D) or heat maps (2-D).

use super::svg::{Heatmap, Layer, LinePlot, Scale, BLUE, GREY, ORANGE};
use super::Z99;
use crate::error::Result;
use crate::export::BandGrid;
use crate::gp::{GpModel, Mean};
use crate::kernels::KernelExt;
use crate::points::Points;
use serde::{Deserialize, Serialize};
use serde_json::Value;

/// One fitted hyperparameter.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct HyperparameterReport {
    /// Path inside the kernel spec.
    pub path: String,
    /// Fitted value, natural units.
    pub value: f64,
    /// Bounds [lo, hi].
    pub bounds: [f64; 2],
    /// Held fixed by the fit.
    pub fixed: bool,
    /// Within 0.1 % (log space) of a bound: "lower" or "upper".
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub at_bound: Option<String>,
}

/// One stage of a subject.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct StageReport {
    /// Stage index, 0 = first-stage regression.
    pub index: usize,
    /// Training rows.
    pub rows: usize,
    /// Input dimensions.
    pub input_dims: usize,
    /// The engine that fitted the stage (why it was chosen: `engine_reason`).
    pub engine: crate::gp::Engine,
    /// Why the engine was chosen.
    pub engine_reason: String,
    /// The kernel spec with fitted values.
    pub kernel: Value,
    /// The mean function's spec.
    pub mean: Value,
    /// Fitted hyperparameters.
    pub hyperparameters: Vec<HyperparameterReport>,
    /// Learned homoscedastic σ².
    pub noise_variance: f64,
    /// log p(y | X, θ).
    pub log_marginal_likelihood: f64,
    /// Jitter added to the diagonal.
    pub jitter: f64,
    /// Likelihood evaluations and starts of the optimiser (None: hyperparameters kept).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub optimizer: Option<[usize; 2]>,
    /// Wall seconds of the fit, as a cascade file records them (a model file does not).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seconds: Option<f64>,
    /// Rank of the propagated upstream covariance in the likelihood.
    pub propagated_rank: usize,
    /// The fit's warnings.
    pub warnings: Vec<String>,
    /// RMS of y − f̂(X) at the training inputs.
    pub residual_rms: f64,
    /// Largest |y − f̂(X)|.
    pub residual_max: f64,
    /// Input dimension the error is measured against (m(x) = x_d), when the mean is one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reading_dim: Option<usize>,
    /// RMS of the estimated inaccuracy η̂ over the plotted domain.
    pub eta_rms: f64,
    /// Largest half-width of the 99 % band over the plotted domain.
    pub band99_max: f64,
    /// What the band includes.
    pub band: String,
    /// k-fold cross-validation: folds and RMS.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cross_validation: Option<(usize, f64)>,
    /// What `kernel: "auto"` compared and chose for the stage, when it chose.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub selection: Option<crate::gp::select::Selection>,
    /// The calibrated band's factor and floor (s, floor) when the band is calibrated.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub calibrated_band: Option<(f64, f64)>,
    /// The stage's figures (inline SVG).
    pub figures: Vec<String>,
}

/// A 2-D stage draws its training inputs over the surface up to this many.
const MAX_SURFACE_MARKERS: usize = 400;
/// A hyperparameter within this fraction of a bound (in log space: |ln v − ln b| ≤ 1e-3) is
/// flagged as at its bound.
const AT_BOUND: f64 = 1e-3;

fn hyperparameters(model: &GpModel) -> Vec<HyperparameterReport> {
    model
        .kernel()
        .hyperparameter_list()
        .into_iter()
        .map(|h| {
            let near = |b: f64| (h.value.ln() - b.ln()).abs() <= AT_BOUND;
            let at_bound = (!h.fixed)
                .then(|| {
                    if near(h.bounds[0]) {
                        Some("lower".to_string())
                    } else if near(h.bounds[1]) {
                        Some("upper".to_string())
                    } else {
                        None
                    }
                })
                .flatten();
            HyperparameterReport {
                path: h.path,
                value: h.value,
                bounds: h.bounds,
                fixed: h.fixed,
                at_bound,
            }
        })
        .collect()
}

fn reading(mean: Mean, x: &[f64]) -> f64 {
    match mean {
        Mean::Input(d) => x[d],
        _ => 0.0,
    }
}

/// What a stage's band includes: the cascade's honest band for its final stage, else the
/// stage's latent band.
pub(super) const HONEST: &str = "honest (latent + σ² + upstream)";
/// See [`HONEST`].
pub(super) const LATENT: &str = "latent";

fn axis_label(dim: usize, dims: usize) -> String {
    if dims == 1 {
        "reading x (rad or input unit)".into()
    } else {
        format!("reading x{dim}")
    }
}

/// One stage's sections; `band` is its mean and band on the band grid of its domain (for the
/// final stage the one its correction was exported with).
#[allow(clippy::too_many_arguments)]
pub(super) fn stage_report(
    index: usize,
    model: &GpModel,
    band: &BandGrid,
    band_label: &str,
    seconds: Option<f64>,
    propagated_rank: usize,
    cross_validation: Option<(usize, f64)>,
) -> Result<StageReport> {
    let x = model.train_x();
    let y = model.train_y();
    let mean = model.mean();
    let fit = model.predict_mean(x)?;
    let n = x.len();
    let res: Vec<f64> = (0..n).map(|i| y[i] - fit[i]).collect();
    let residual_rms = (res.iter().map(|r| r * r).sum::<f64>() / n as f64).sqrt();
    let residual_max = res.iter().fold(0.0_f64, |m, r| m.max(r.abs()));
    let reading_dim = match mean {
        Mean::Input(d) => Some(d),
        _ => None,
    };
    let quantity = if reading_dim.is_some() { "η̂ = f̂ − reading" } else { "f̂" };
    let dims = x.dims();
    let (grid, axes, f, var) = (&band.points, &band.axes, &band.mean, &band.variance);
    let eta: Vec<f64> = (0..grid.len()).map(|i| f[i] - reading(mean, grid.row(i))).collect();
    let half: Vec<f64> = var.iter().map(|v| Z99 * v.max(0.0).sqrt()).collect();
    let eta_rms = (eta.iter().map(|e| e * e).sum::<f64>() / eta.len() as f64).sqrt();
    let band99_max = half.iter().fold(0.0_f64, |m, h| m.max(*h));
    let figures = if dims <= 2 {
        let field = Field {
            index,
            title: &format!("stage {index}: {quantity}"),
            quantity,
            axes,
            eta: &eta,
            half: &half,
        };
        if dims == 1 {
            let measured: Vec<f64> = (0..n).map(|i| y[i] - reading(mean, x.row(i))).collect();
            line_figures(&field, x, &measured, &res)
        } else {
            surface_figures(&field, x, band_label)
        }
    } else {
        Vec::new()
    };
    let r = model.report();
    Ok(StageReport {
        index,
        rows: n,
        input_dims: dims,
        engine: r.engine.name,
        engine_reason: r.engine.reason.clone(),
        kernel: model.kernel().to_spec(),
        mean: mean.to_spec(),
        hyperparameters: hyperparameters(model),
        noise_variance: model.noise().homoscedastic_variance(),
        log_marginal_likelihood: r.log_marginal_likelihood,
        jitter: r.jitter,
        optimizer: r
            .optimizer
            .as_ref()
            .map(|o| [o.starts.iter().map(|s| s.evaluations).sum(), o.starts.len()]),
        seconds,
        propagated_rank,
        warnings: r.warnings.clone(),
        residual_rms,
        residual_max,
        reading_dim,
        eta_rms,
        band99_max,
        band: band_label.into(),
        cross_validation,
        selection: model.report().selection.clone(),
        calibrated_band: (model.band_scale() != 1.0 || model.band_floor() != 0.0)
            .then(|| (model.band_scale(), model.band_floor())),
        figures,
    })
}

/// What a stage's figures draw: `quantity` (η̂ or f̂) and the 99 % band's half-width on the
/// band grid with coordinates `axes`.
struct Field<'a> {
    index: usize,
    title: &'a str,
    quantity: &'a str,
    axes: &'a [Vec<f64>],
    eta: &'a [f64],
    half: &'a [f64],
}

/// A 1-D stage's figures: η̂ with its band over the measured errors `measured`, and the
/// residuals `res` at the training inputs `x`.
fn line_figures(field: &Field, x: &Points, measured: &[f64], res: &[f64]) -> Vec<String> {
    let mut figures = Vec::new();
    let lo: Vec<f64> = field.eta.iter().zip(field.half).map(|(e, h)| e - h).collect();
    let hi: Vec<f64> = field.eta.iter().zip(field.half).map(|(e, h)| e + h).collect();
    let xs = x.column(0);
    figures.push(
        LinePlot {
            title: field.title,
            x_label: &axis_label(0, 1),
            y_label: field.quantity,
            log_x: false,
            log_y: false,
            layers: vec![
                Layer::Band {
                    x: &field.axes[0],
                    lo: &lo,
                    hi: &hi,
                    color: BLUE,
                    label: "99 % band",
                },
                Layer::Points {
                    x: &xs, y: measured, color: ORANGE, label: "measured y − reading"
                },
                Layer::Line {
                    x: &field.axes[0],
                    y: field.eta,
                    color: BLUE,
                    dashed: false,
                    label: field.quantity,
                },
            ],
        }
        .render(),
    );
    figures.push(
        LinePlot {
            title: &format!("stage {}: residuals y − f̂(x)", field.index),
            x_label: &axis_label(0, 1),
            y_label: "y − f̂(x)",
            log_x: false,
            log_y: false,
            layers: vec![Layer::Points { x: &xs, y: res, color: GREY, label: "" }],
        }
        .render(),
    );
    figures
}

/// A 2-D stage's figures: heat maps of η̂ and of the band's half-width (`band_label` says what
/// it includes), with the training inputs `x` marked when there are few enough.
fn surface_figures(field: &Field, x: &Points, band_label: &str) -> Vec<String> {
    // the grid lays dimension 1 fastest: transpose to rows of constant x1
    let (nx, ny) = (field.axes[0].len(), field.axes[1].len());
    let at = |values: &[f64]| -> Vec<f64> {
        let mut out = vec![0.0; nx * ny];
        for i in 0..nx {
            for j in 0..ny {
                out[j * nx + i] = values[i * ny + j];
            }
        }
        out
    };
    let markers: Vec<[f64; 2]> = if x.len() <= MAX_SURFACE_MARKERS {
        (0..x.len()).map(|i| [x.row(i)[0], x.row(i)[1]]).collect()
    } else {
        Vec::new()
    };
    let heatmap = |title: &str, values: &[f64], scale: Scale| {
        Heatmap {
            title,
            x_label: &axis_label(0, 2),
            y_label: &axis_label(1, 2),
            x: &field.axes[0],
            y: &field.axes[1],
            values: &at(values),
            scale,
            markers: &markers,
        }
        .render()
    };
    vec![
        heatmap(field.title, field.eta, Scale::Diverging),
        heatmap(
            &format!("stage {}: 99 % band half-width ({band_label})", field.index),
            field.half,
            Scale::Sequential,
        ),
    ]
}
