//! The optical forward model (thesis Appendix D.3): the Tx beam is traced from the laser
//! over the static mirror, the CPA azimuth and elevation mirrors to the PTB mirror, and the
//! reflected Rx beam back over the same mirrors to the OPS, whose reading (x_ops, y_ops) is
//! the spot in the sensor's in-plane axes. The same trace carries the derivatives of the spot
//! with respect to the PTB angles, which at Δθ* = 0 is the optical gain G_opt (eq. 4.7).

use super::geometry::{Mat2, OpsGeometry};
use super::kinematics::{azimuth_mirror, elevation_mirror, ptb_mirror, static_mirror, PlaneWorld};
use super::trace::{hit_mirror, intersect, reflect, Plane, Ray, TraceFailure, TANGENTS};
use nalgebra::Vector3;

/// One vertex of the traced path (for plotting): which surface, where.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct PathPoint {
    /// The surface's name (`laser`, a mirror, `ops`).
    pub surface: &'static str,
    /// Where the beam meets it (world frame, metres).
    pub point: [f64; 3],
}

/// A complete trace: the spot, ∂spot/∂(θ_z, θ_x) (rows x, y), the path and the Rx path
/// length from the PTB mirror to the OPS.
#[derive(Clone, Debug, PartialEq)]
pub struct Trace {
    /// Spot x_ops, metres.
    pub x: f64,
    /// Spot y_ops, metres.
    pub y: f64,
    /// ∂(x_ops, y_ops)/∂(θ_z, θ_x), metres per radian (G_opt at Δθ* = 0, eq. 4.7).
    pub jacobian: [[f64; 2]; 2],
    /// Every vertex of the traced path.
    pub path: Vec<PathPoint>,
    /// Rx path length from the PTB mirror to the OPS, metres.
    pub return_length: f64,
}

/// A failed trace: why, and the path up to the failure.
#[derive(Clone, Debug, PartialEq)]
pub struct TraceError {
    /// Why the trace failed.
    pub failure: TraceFailure,
    /// The path up to the failure.
    pub path: Vec<PathPoint>,
}

fn fixed(p: &PlaneWorld) -> Plane {
    Plane::fixed(p.center, p.normal)
}

fn vertex(surface: &'static str, p: &Vector3<f64>) -> PathPoint {
    PathPoint { surface, point: [p.x, p.y, p.z] }
}

/// Trace at CPA orientation `phi = [φ_z, φ_x]` and PTB orientation `theta = [θ_z, θ_x]`
/// (true angles, radians).
pub fn trace(g: &OpsGeometry, phi: [f64; 2], theta: [f64; 2]) -> Result<Trace, TraceError> {
    let mut path = vec![vertex("laser", &g.laser_position)];
    match trace_inner(g, phi, theta, &mut path) {
        Ok((x, y, jacobian, return_length)) => Ok(Trace { x, y, jacobian, path, return_length }),
        Err(failure) => Err(TraceError { failure, path }),
    }
}

fn trace_inner(
    g: &OpsGeometry,
    phi: [f64; 2],
    theta: [f64; 2],
    path: &mut Vec<PathPoint>,
) -> Result<(f64, f64, Mat2, f64), TraceFailure> {
    let stat = static_mirror(g);
    let az = azimuth_mirror(g, phi[0]);
    let el = elevation_mirror(g, phi[0], phi[1]);
    let ptb = ptb_mirror(g, theta[0], theta[1]);
    let ptb_plane = Plane {
        point: ptb.plane.center,
        normal: ptb.plane.normal,
        d_point: ptb.d_center,
        d_normal: ptb.d_normal,
    };
    let surfaces: [(&'static str, Plane, f64); 3] = [
        ("static mirror", fixed(&stat), stat.radius),
        ("CPA azimuth mirror", fixed(&az), az.radius),
        ("CPA elevation mirror", fixed(&el), el.radius),
    ];

    let mut ray = Ray::new(g.laser_position, g.laser_direction);
    // Tx: laser → static → azimuth → elevation → PTB.
    for (name, plane, radius) in &surfaces {
        let hit = hit_mirror(&ray, plane, *radius, name)?;
        path.push(vertex(name, &hit.point));
        ray = reflect(&ray, plane, &hit);
    }
    let hit = hit_mirror(&ray, &ptb_plane, ptb.plane.radius, "PTB mirror")?;
    path.push(vertex("PTB mirror", &hit.point));
    ray = reflect(&ray, &ptb_plane, &hit);
    // Rx: PTB → elevation → azimuth → static → OPS.
    let mut return_length = 0.0;
    for (name, plane, radius) in surfaces.iter().rev() {
        let hit = hit_mirror(&ray, plane, *radius, name)?;
        return_length += hit.distance;
        path.push(vertex(name, &hit.point));
        ray = reflect(&ray, plane, &hit);
    }
    let sensor = Plane::fixed(g.ops_center, g.ops_normal);
    let hit = intersect(&ray, &sensor, "OPS")?;
    return_length += hit.distance;
    path.push(vertex("OPS", &hit.point));
    let (ex, ey) = (g.ops_x_axis, g.ops_y_axis());
    let rel = hit.point - g.ops_center;
    let (x, y) = (rel.dot(&ex), rel.dot(&ey));
    if x.abs() > g.ops_half_width || y.abs() > g.ops_half_width {
        return Err(TraceFailure::OffSensor { x, y, half_width: g.ops_half_width });
    }
    let mut jac = [[0.0; 2]; 2];
    for k in 0..TANGENTS {
        jac[0][k] = hit.d_point[k].dot(&ex);
        jac[1][k] = hit.d_point[k].dot(&ey);
    }
    Ok((x, y, jac, return_length))
}

/// The OPS reading only (`Err` carries the reason).
pub fn spot(g: &OpsGeometry, phi: [f64; 2], theta: [f64; 2]) -> Result<[f64; 2], TraceFailure> {
    trace(g, phi, theta).map(|t| [t.x, t.y]).map_err(|e| e.failure)
}

/// The OPS reading for a misalignment Δθ* = θ* − φ* at CPA orientation φ*.
pub fn spot_at(
    g: &OpsGeometry,
    phi: [f64; 2],
    delta_theta: [f64; 2],
) -> Result<[f64; 2], TraceFailure> {
    spot(g, phi, [phi[0] + delta_theta[0], phi[1] + delta_theta[1]])
}
