//! Ray tracing by plane–line intersection (thesis eq. D.5–D.7) and specular reflection, with
//! optional first-order tangents (forward-mode derivatives) carried along, so the optical
//! gain can be computed exactly rather than by differences.
//!
//! Every way a trace can fail is a [`TraceFailure`] with a readable reason; nothing returns
//! NaN.

use nalgebra::Vector3;
use std::fmt;

/// Number of tangent directions carried (∂/∂θ_z, ∂/∂θ_x).
pub const TANGENTS: usize = 2;

/// A ray p(d) = l₀ + d·l (eq. D.6) with unit direction, and its derivatives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    /// Start point l₀, metres.
    pub origin: Vector3<f64>,
    /// Unit direction l.
    pub dir: Vector3<f64>,
    /// ∂l₀ per tangent direction.
    pub d_origin: [Vector3<f64>; TANGENTS],
    /// ∂l per tangent direction.
    pub d_dir: [Vector3<f64>; TANGENTS],
}

impl Ray {
    /// A ray from `origin` along `dir` with zero tangents.
    pub fn new(origin: Vector3<f64>, dir: Vector3<f64>) -> Self {
        Ray {
            origin,
            dir,
            d_origin: [Vector3::zeros(); TANGENTS],
            d_dir: [Vector3::zeros(); TANGENTS],
        }
    }
}

/// A plane (p − p₀)·n = 0 (eq. D.5) with its derivatives (zero for fixed surfaces).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plane {
    /// A point on the plane, metres.
    pub point: Vector3<f64>,
    /// Unit normal n.
    pub normal: Vector3<f64>,
    /// ∂point per tangent direction.
    pub d_point: [Vector3<f64>; TANGENTS],
    /// ∂n per tangent direction.
    pub d_normal: [Vector3<f64>; TANGENTS],
}

impl Plane {
    /// A plane that does not move with the PTB (zero tangents).
    pub fn fixed(point: Vector3<f64>, normal: Vector3<f64>) -> Self {
        Plane {
            point,
            normal,
            d_point: [Vector3::zeros(); TANGENTS],
            d_normal: [Vector3::zeros(); TANGENTS],
        }
    }
}

/// Why a ray did not reach the OPS.
#[derive(Clone, Debug, PartialEq)]
pub enum TraceFailure {
    /// |l·n| is below 1e−12: the ray runs along the surface plane.
    Parallel {
        /// The surface's name.
        surface: String,
    },
    /// The ray travels along the face normal, so it would meet the back of the surface.
    FromBehind {
        /// The surface's name.
        surface: String,
        /// l·n, the cosine between the ray and the face normal (> 0).
        cosine: f64,
    },
    /// The plane lies behind the ray's start (d ≤ 0 in eq. D.7).
    PlaneBehind {
        /// The surface's name.
        surface: String,
        /// The ray parameter d of the intersection (≤ 0), metres.
        distance: f64,
    },
    /// The ray meets the plane outside the mirror's radius.
    MissedMirror {
        /// The mirror's name.
        surface: String,
        /// Distance of the hit from the mirror centre, metres.
        offset: f64,
        /// The mirror's radius, metres.
        radius: f64,
    },
    /// The ray meets the sensor plane outside the sensitive square.
    OffSensor {
        /// The spot's x_ops, metres.
        x: f64,
        /// The spot's y_ops, metres.
        y: f64,
        /// Half the side of the sensitive square, metres.
        half_width: f64,
    },
}

impl fmt::Display for TraceFailure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TraceFailure::Parallel { surface } => {
                write!(f, "the ray is parallel to the {surface} plane")
            }
            TraceFailure::FromBehind { surface, cosine } => {
                write!(
                    f,
                    "the ray hits the {surface} from behind (direction·normal = {cosine:.3e} > 0)"
                )
            }
            TraceFailure::PlaneBehind { surface, distance } => {
                write!(f, "the {surface} plane lies behind the ray (intersection at d = {distance:.3e} m)")
            }
            TraceFailure::MissedMirror { surface, offset, radius } => {
                write!(f, "the ray misses the {surface}: it meets its plane {:.3} mm from the centre, radius {:.3} mm", offset * 1e3, radius * 1e3)
            }
            TraceFailure::OffSensor { x, y, half_width } => write!(
                f,
                "the spot ({:.3}, {:.3}) mm falls outside the OPS sensitive area (±{:.3} mm)",
                x * 1e3,
                y * 1e3,
                half_width * 1e3
            ),
        }
    }
}

/// The point where the ray meets the plane, d (eq. D.7) and their derivatives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Intersection point, metres.
    pub point: Vector3<f64>,
    /// Ray parameter d at the intersection (eq. D.7), metres.
    pub distance: f64,
    /// ∂point per tangent direction.
    pub d_point: [Vector3<f64>; TANGENTS],
}

/// Intersect `ray` with `plane` (eq. D.7: d = (p₀ − l₀)·n / (l·n)). The ray must approach the
/// face the normal points to and the plane must lie ahead of it.
pub fn intersect(ray: &Ray, plane: &Plane, surface: &str) -> Result<Hit, TraceFailure> {
    let den = ray.dir.dot(&plane.normal);
    if den.abs() < 1e-12 {
        return Err(TraceFailure::Parallel { surface: surface.to_string() });
    }
    if den > 0.0 {
        return Err(TraceFailure::FromBehind { surface: surface.to_string(), cosine: den });
    }
    let gap = plane.point - ray.origin;
    let num = gap.dot(&plane.normal);
    let d = num / den;
    if d <= 0.0 {
        return Err(TraceFailure::PlaneBehind { surface: surface.to_string(), distance: d });
    }
    let point = ray.origin + d * ray.dir;
    let mut d_point = [Vector3::zeros(); TANGENTS];
    for k in 0..TANGENTS {
        // Quotient rule on eq. D.7, then the product rule on eq. D.6.
        let d_num =
            (plane.d_point[k] - ray.d_origin[k]).dot(&plane.normal) + gap.dot(&plane.d_normal[k]);
        let d_den = ray.d_dir[k].dot(&plane.normal) + ray.dir.dot(&plane.d_normal[k]);
        let dd = (d_num - d * d_den) / den;
        d_point[k] = ray.d_origin[k] + dd * ray.dir + d * ray.d_dir[k];
    }
    Ok(Hit { point, distance: d, d_point })
}

/// Reflect at a hit: r = l − 2(l·n)n, starting at the hit point.
pub fn reflect(ray: &Ray, plane: &Plane, hit: &Hit) -> Ray {
    let n = plane.normal;
    let ln = ray.dir.dot(&n);
    let dir = ray.dir - 2.0 * ln * n;
    let mut d_dir = [Vector3::zeros(); TANGENTS];
    for k in 0..TANGENTS {
        let d_ln = ray.d_dir[k].dot(&n) + ray.dir.dot(&plane.d_normal[k]);
        d_dir[k] = ray.d_dir[k] - 2.0 * (d_ln * n + ln * plane.d_normal[k]);
    }
    Ray { origin: hit.point, dir, d_origin: hit.d_point, d_dir }
}

/// Intersect and check that the hit lies on the circular mirror.
pub fn hit_mirror(
    ray: &Ray,
    plane: &Plane,
    radius: f64,
    surface: &str,
) -> Result<Hit, TraceFailure> {
    let hit = intersect(ray, plane, surface)?;
    let offset = (hit.point - plane.point).norm();
    if offset > radius {
        return Err(TraceFailure::MissedMirror { surface: surface.to_string(), offset, radius });
    }
    Ok(hit)
}
