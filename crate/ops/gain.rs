//! The optical gain G_opt(φ*) = ∂(x_ops, y_ops)/∂Δθ* at Δθ* = 0 (thesis eq. 4.7–4.10), its
//! determinant and condition number, the inverse F_opt = G_opt⁻¹ (eq. 4.11–4.12), the
//! determinant map of Figure 4.8 and the principal cases A–D of §4.3.2 (Figure 4.5).

use super::forward::{spot_at, trace};
use super::geometry::{Mat2, OpsGeometry};
use super::trace::TraceFailure;
use crate::error::{Error, Result};
use std::f64::consts::PI;

/// Central-difference step for G_opt: h = ε^(1/3) ≈ 6.1e−6 rad balances the truncation error
/// (h²/6·|∂³spot|, spot ~ metres) against rounding (ε·|spot|/h) for angles of order one.
pub const CENTRAL_STEP: f64 = 6.055454452393343e-6;

/// Above this condition number F_opt is not returned (the 1/det in eq. 4.11 would amplify
/// OPS noise by more than 10⁶ relative to the well-conditioned direction).
pub const DEFAULT_MAX_COND: f64 = 1e6;

/// The optical gain G_opt at one CPA orientation (eq. 4.7–4.8) and its inverse where it exists.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
#[serde(rename_all = "camelCase")]
pub struct OpticalGain {
    /// G_opt, rows (x_ops, y_ops), columns (Δθ_z, Δθ_x); metres per radian.
    pub g: Mat2,
    /// det G_opt (eq. 4.10).
    pub det: f64,
    /// σ_max / σ_min (∞ at a singular point).
    pub cond: f64,
    /// Singular values, largest first.
    pub singular_values: [f64; 2],
    /// F_opt = G_opt⁻¹ (eq. 4.11), absent when cond > maxCond.
    pub inverse: Option<Mat2>,
    /// Why `inverse` is absent.
    pub reason: Option<String>,
    /// Rx path length from the PTB mirror to the OPS at alignment (metres).
    pub return_length: f64,
}

/// How G_opt is obtained.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GainMethod {
    /// Forward-mode derivatives carried through the trace (exact to rounding).
    Analytic,
    /// Central differences in Δθ* with the given step (radians).
    Central(f64),
}

fn failure_error(phi: [f64; 2], f: &TraceFailure) -> Error {
    Error::Numerical {
        what: format!("the aligned trace at phi = [{}, {}] fails: {f}", phi[0], phi[1]),
    }
}

/// G_opt at CPA orientation φ* by the chosen method.
pub fn gain_matrix(g: &OpsGeometry, phi: [f64; 2], method: GainMethod) -> Result<(Mat2, f64)> {
    let aligned = trace(g, phi, phi).map_err(|e| failure_error(phi, &e.failure))?;
    match method {
        GainMethod::Analytic => Ok((aligned.jacobian, aligned.return_length)),
        GainMethod::Central(h) => {
            let mut m = [[0.0; 2]; 2];
            for k in 0..2 {
                let mut plus = [0.0; 2];
                plus[k] = h;
                let minus = [-plus[0], -plus[1]];
                let sp = spot_at(g, phi, plus).map_err(|f| failure_error(phi, &f))?;
                let sm = spot_at(g, phi, minus).map_err(|f| failure_error(phi, &f))?;
                for r in 0..2 {
                    m[r][k] = (sp[r] - sm[r]) / (2.0 * h);
                }
            }
            Ok((m, aligned.return_length))
        }
    }
}

/// Singular values of a 2 × 2 matrix, largest first (closed form).
pub fn singular_values(m: &Mat2) -> [f64; 2] {
    let (a, b, c, d) = (m[0][0], m[0][1], m[1][0], m[1][1]);
    let s1 = ((a + d).powi(2) + (b - c).powi(2)).sqrt();
    let s2 = ((a - d).powi(2) + (b + c).powi(2)).sqrt();
    [0.5 * (s1 + s2), 0.5 * (s1 - s2).abs()]
}

/// Determinant of a 2 × 2 matrix (eq. 4.10).
pub fn det2(m: &Mat2) -> f64 {
    m[0][0] * m[1][1] - m[0][1] * m[1][0]
}

/// Eq. 4.11.
pub fn inverse2(m: &Mat2) -> Mat2 {
    let det = det2(m);
    [[m[1][1] / det, -m[0][1] / det], [-m[1][0] / det, m[0][0] / det]]
}

/// G_opt, det, cond and (when cond ≤ `max_cond`) F_opt at φ*.
pub fn optical_gain(
    g: &OpsGeometry,
    phi: [f64; 2],
    method: GainMethod,
    max_cond: f64,
) -> Result<OpticalGain> {
    check_angles(&phi, "phi")?;
    let (m, return_length) = gain_matrix(g, phi, method)?;
    let sv = singular_values(&m);
    let cond = if sv[1] > 0.0 { sv[0] / sv[1] } else { f64::INFINITY };
    let det = det2(&m);
    let (inverse, reason) = if cond <= max_cond {
        (Some(inverse2(&m)), None)
    } else {
        (None, Some(format!("G_opt is singular to working precision here (condition number {cond:.3e} > {max_cond:.1e}); the elevation axis points to zenith or nadir, where Δθ_z does not move the spot")))
    };
    Ok(OpticalGain { g: m, det, cond, singular_values: sv, inverse, reason, return_length })
}

/// Check that both angles are finite; `field` names them in errors.
pub fn check_angles(v: &[f64; 2], field: &str) -> Result<()> {
    for (i, x) in v.iter().enumerate() {
        if !x.is_finite() {
            return Err(Error::field(format!("{field}[{i}]"), "a finite angle in radians"));
        }
    }
    Ok(())
}

/// det G_opt over the grid φ_z × φ_x, row-major with φ_z outer (Figure 4.8). Grid points
/// where the aligned trace fails are listed, with their reason, and left NaN in `det`.
#[derive(Clone, Debug, PartialEq)]
pub struct DeterminantMap {
    /// The φ_z grid, radians.
    pub phi_z: Vec<f64>,
    /// The φ_x grid, radians.
    pub phi_x: Vec<f64>,
    /// det G_opt per grid point, row-major with φ_z outer (NaN where the trace failed).
    pub det: Vec<f64>,
    /// Failed grid points: (φ_z index, φ_x index, reason).
    pub failures: Vec<(usize, usize, String)>,
}

/// det G_opt over the grid `phi_z` × `phi_x` (Figure 4.8).
pub fn determinant_map(g: &OpsGeometry, phi_z: &[f64], phi_x: &[f64]) -> Result<DeterminantMap> {
    for (name, v) in [("phiZ", phi_z), ("phiX", phi_x)] {
        if v.is_empty() {
            return Err(Error::field(name, "at least one angle"));
        }
        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
            return Err(Error::field(format!("{name}[{i}]"), "a finite angle in radians"));
        }
    }
    crate::linalg::check_dense("gainDeterminantMap", phi_z.len(), phi_x.len(), 1)?;
    let mut det = Vec::with_capacity(phi_z.len() * phi_x.len());
    let mut failures = Vec::new();
    for (i, &z) in phi_z.iter().enumerate() {
        for (j, &x) in phi_x.iter().enumerate() {
            match trace(g, [z, x], [z, x]) {
                Ok(t) => det.push(det2(&t.jacobian)),
                Err(e) => {
                    det.push(f64::NAN);
                    failures.push((i, j, e.failure.to_string()));
                }
            }
        }
    }
    Ok(DeterminantMap { phi_z: phi_z.to_vec(), phi_x: phi_x.to_vec(), det, failures })
}

/// One principal case of §4.3.2.
#[derive(Clone, Debug, PartialEq)]
pub struct PrincipalCase {
    /// CPA azimuth per sample, radians.
    pub phi_z: Vec<f64>,
    /// CPA elevation per sample, radians.
    pub phi_x: Vec<f64>,
    /// The fixed PTB misalignment Δθ* of the case, radians.
    pub delta_theta: [f64; 2],
    /// Spot x_ops per sample, metres.
    pub x: Vec<f64>,
    /// Spot y_ops per sample, metres.
    pub y: Vec<f64>,
    /// How often the closed spot curve winds around its own centroid: the number of
    /// periods the thesis counts in Figure 4.5.
    pub winding: f64,
}

/// Case A/B: φ_x* = 0, φ_z* over one turn; C/D: φ_z* = 0, φ_x* over one turn; A and C with
/// Δθ* = [10⁻², 0], B and D with [0, 10⁻²]. `n` samples on [0, 2π) (n divisible by 4 puts
/// the singular elevations π/2 and 3π/2 on the sweep).
pub fn principal_case(g: &OpsGeometry, case: &str, n: usize) -> Result<PrincipalCase> {
    let (sweep_azimuth, dtheta) = match case {
        "A" => (true, [1e-2, 0.0]),
        "B" => (true, [0.0, 1e-2]),
        "C" => (false, [1e-2, 0.0]),
        "D" => (false, [0.0, 1e-2]),
        _ => return Err(Error::field("case", "\"A\", \"B\", \"C\" or \"D\" (thesis §4.3.2)")),
    };
    if !(4..=1_000_000).contains(&n) {
        return Err(Error::field("n", "a number of samples between 4 and 1000000"));
    }
    let mut out = PrincipalCase {
        phi_z: vec![],
        phi_x: vec![],
        delta_theta: dtheta,
        x: vec![],
        y: vec![],
        winding: 0.0,
    };
    for k in 0..n {
        let t = 2.0 * PI * k as f64 / n as f64;
        let phi = if sweep_azimuth { [t, 0.0] } else { [0.0, t] };
        let s = spot_at(g, phi, dtheta).map_err(|f| Error::Numerical {
            what: format!("principal case {case} at phi = [{}, {}]: {f}", phi[0], phi[1]),
        })?;
        out.phi_z.push(phi[0]);
        out.phi_x.push(phi[1]);
        out.x.push(s[0]);
        out.y.push(s[1]);
    }
    let cx = out.x.iter().sum::<f64>() / n as f64;
    let cy = out.y.iter().sum::<f64>() / n as f64;
    out.winding = winding_number(&out.x, &out.y, cx, cy);
    Ok(out)
}

/// Winding number of the closed polygon (x, y) around (cx, cy): the summed turning of the
/// position angle over the closed curve, divided by 2π.
pub fn winding_number(x: &[f64], y: &[f64], cx: f64, cy: f64) -> f64 {
    let n = x.len();
    let mut total = 0.0;
    for k in 0..n {
        let j = (k + 1) % n;
        let a0 = (y[k] - cy).atan2(x[k] - cx);
        let a1 = (y[j] - cy).atan2(x[j] - cx);
        let mut d = a1 - a0;
        while d > PI {
            d -= 2.0 * PI;
        }
        while d < -PI {
            d += 2.0 * PI;
        }
        total += d;
    }
    total / (2.0 * PI)
}

/// Linearisation error of eq. 4.7 at φ* for a misalignment Δθ*:
/// |spot(Δθ*) − G_opt Δθ*| / (σ_max(G_opt)·|Δθ*|), with the spot itself.
pub fn linearisation_error(
    g: &OpsGeometry,
    phi: [f64; 2],
    dtheta: [f64; 2],
) -> Result<(f64, [f64; 2])> {
    let (m, _) = gain_matrix(g, phi, GainMethod::Analytic)?;
    let s = spot_at(g, phi, dtheta).map_err(|f| failure_error(phi, &f))?;
    let lin =
        [m[0][0] * dtheta[0] + m[0][1] * dtheta[1], m[1][0] * dtheta[0] + m[1][1] * dtheta[1]];
    let err = ((s[0] - lin[0]).powi(2) + (s[1] - lin[1]).powi(2)).sqrt();
    let scale = singular_values(&m)[0] * (dtheta[0].hypot(dtheta[1]));
    Ok((if scale > 0.0 { err / scale } else { 0.0 }, s))
}
