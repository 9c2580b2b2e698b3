//! Kinematic chains of the CPA and the PTB (thesis eq. D.1–D.4) and the world-frame mirror
//! planes they carry (eq. D.8–D.12), with the derivatives of the PTB plane with respect to the
//! PTB angles that the analytic optical gain needs.

use super::geometry::OpsGeometry;
use nalgebra::{Matrix3, Vector3};

/// Rotation about z by `t` (upper-left block of T_φz, T_θz in eq. D.2, D.4).
pub fn rot_z(t: f64) -> Matrix3<f64> {
    let (s, c) = t.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// Rotation about x by `t` (upper-left block of T_φx, T_θx).
pub fn rot_x(t: f64) -> Matrix3<f64> {
    let (s, c) = t.sin_cos();
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}

/// d rot_z / dt.
pub fn rot_z_prime(t: f64) -> Matrix3<f64> {
    let (s, c) = t.sin_cos();
    Matrix3::new(-s, -c, 0.0, c, -s, 0.0, 0.0, 0.0, 0.0)
}

/// d rot_x / dt.
pub fn rot_x_prime(t: f64) -> Matrix3<f64> {
    let (s, c) = t.sin_cos();
    Matrix3::new(0.0, 0.0, 0.0, 0.0, -s, -c, 0.0, c, -s)
}

/// A mirror plane in the world frame: a point on it (the mirror centre), its unit normal and
/// its radius.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlaneWorld {
    /// The mirror centre, metres.
    pub center: Vector3<f64>,
    /// Unit normal of the reflecting face.
    pub normal: Vector3<f64>,
    /// The mirror radius, metres.
    pub radius: f64,
}

/// The PTB mirror plane and its derivatives with respect to (θ_z, θ_x).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PtbPlane {
    /// The plane at the current (θ_z, θ_x).
    pub plane: PlaneWorld,
    /// ∂centre/∂θ_z and ∂centre/∂θ_x.
    pub d_center: [Vector3<f64>; 2],
    /// ∂normal/∂θ_z and ∂normal/∂θ_x.
    pub d_normal: [Vector3<f64>; 2],
}

/// CPA azimuth mirror: centre m_1,a = translation of T_φz, normal R_1,a(φ_z) n_ca (eq. D.10).
pub fn azimuth_mirror(g: &OpsGeometry, phi_z: f64) -> PlaneWorld {
    PlaneWorld {
        center: g.azimuth_offset,
        normal: rot_z(phi_z) * g.azimuth_mirror.normal,
        radius: g.azimuth_mirror.radius,
    }
}

/// CPA elevation mirror: T_1,b = T_φz T_φx (eq. D.1), so m_1,b = R_z(φ_z)·offset_x + offset_z
/// and n_ce,0 = R_z(φ_z) R_x(φ_x) n_ce (eq. D.9).
pub fn elevation_mirror(g: &OpsGeometry, phi_z: f64, phi_x: f64) -> PlaneWorld {
    let rz = rot_z(phi_z);
    PlaneWorld {
        center: rz * g.elevation_offset + g.azimuth_offset,
        normal: rz * rot_x(phi_x) * g.elevation_mirror.normal,
        radius: g.elevation_mirror.radius,
    }
}

/// PTB mirror: T_2,m = T_θz T_θx T_m (eq. D.3), so m_2,m = R_z R_x·offset_m and
/// n_ptb,0 = R_z(θ_z) R_x(θ_x) n_ptb (eq. D.8); with ∂/∂θ_z and ∂/∂θ_x of both.
pub fn ptb_mirror(g: &OpsGeometry, theta_z: f64, theta_x: f64) -> PtbPlane {
    let (rz, rx) = (rot_z(theta_z), rot_x(theta_x));
    let (drz, drx) = (rot_z_prime(theta_z), rot_x_prime(theta_x));
    let (m, n) = (g.ptb_offset, g.ptb_mirror.normal);
    PtbPlane {
        plane: PlaneWorld { center: rz * rx * m, normal: rz * rx * n, radius: g.ptb_mirror.radius },
        d_center: [drz * rx * m, rz * drx * m],
        d_normal: [drz * rx * n, rz * drx * n],
    }
}

/// Static fold mirror (eq. D.11): fixed in the world.
pub fn static_mirror(g: &OpsGeometry) -> PlaneWorld {
    PlaneWorld {
        center: g.static_center,
        normal: g.static_mirror.normal,
        radius: g.static_mirror.radius,
    }
}
