//! Angle units accepted at the edges. Everything inside cascal is in radians.

use crate::error::{Error, Result};
use std::f64::consts::PI;

/// Column names that hold angles in radians by default (the CSV conventions of the JS API and the CLI):
/// an undeclared column with one of these names is checked like a declared angle.
pub const ANGLE_COLUMN_NAMES: &[&str] = &[
    "ptb_z", "ptb_x", "theo_z", "theo_x", "cpa_z", "cpa_x", "y1", "y2", "y3", "phi_z", "phi_x",
    "dtheta_z", "dtheta_x",
];

/// Largest span (max − min, in radians) an angle column may have before it is reported as a
/// probable unit mistake: 4π, two full turns. A calibration sweeps at most about one turn
/// (plus wrap-around margin), whereas degrees read as radians span up to 360 "rad" ≈ 57
/// turns, and arcseconds or microradians read as radians even more.
pub const MAX_ANGLE_SPAN: f64 = 4.0 * PI;

/// A warning when angle column `column`, read in `unit` (None: radians, undeclared), spans
/// more than [`MAX_ANGLE_SPAN`] after conversion to radians; `values` are in radians. Names
/// the column, its span in turns, and the smaller units in which the span would be plausible.
pub fn angle_span_warning(column: &str, values: &[f64], unit: Option<AngleUnit>) -> Option<String> {
    let (lo, hi) = values
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| (lo.min(v), hi.max(v)));
    let span = hi - lo;
    if !(span > MAX_ANGLE_SPAN) {
        return None;
    }
    let read = unit.unwrap_or(AngleUnit::Rad);
    let raw = span / read.to_rad();
    // Smaller units in which the span would be at most two turns, the likeliest (largest
    // resulting span) first; at most two are named.
    let mut plausible: Vec<AngleUnit> =
        [AngleUnit::Deg, AngleUnit::Mrad, AngleUnit::Arcsec, AngleUnit::Urad]
            .into_iter()
            .filter(|u| u.to_rad() < read.to_rad() && raw * u.to_rad() <= MAX_ANGLE_SPAN)
            .collect();
    plausible.sort_by(|a, b| b.to_rad().total_cmp(&a.to_rad()));
    let plausible: Vec<&str> = plausible.into_iter().take(2).map(AngleUnit::name).collect();
    let how = if unit.is_some() {
        format!("read as {}", read.name())
    } else {
        "read as rad (no unit given)".to_string()
    };
    let hint = match plausible.first() {
        Some(u) => format!(
            "if it was recorded in {}, declare its unit (units: {{\"{column}\": \"{u}\"}})",
            plausible.join(" or ")
        ),
        None => "check the column's unit".to_string(),
    };
    Some(format!("column \"{column}\": the angles span {span:.4e} rad ({:.1} turns) {how}, more than 2 turns; {hint}", span / (2.0 * PI)))
}

/// A unit of angle that CSV columns may be recorded in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AngleUnit {
    /// Radians (the unit used internally).
    Rad,
    /// Milliradians.
    Mrad,
    /// Microradians.
    Urad,
    /// Degrees.
    Deg,
    /// Arcseconds.
    Arcsec,
}

impl AngleUnit {
    /// Parse a unit name (`rad`, `mrad`, `urad`, `deg`, `arcsec`); `field` names it in errors.
    pub fn parse(s: &str, field: &str) -> Result<Self> {
        Ok(match s.trim() {
            "rad" => AngleUnit::Rad,
            "mrad" => AngleUnit::Mrad,
            "urad" | "µrad" | "μrad" => AngleUnit::Urad,
            "deg" | "°" => AngleUnit::Deg,
            "arcsec" | "\"" => AngleUnit::Arcsec,
            other => {
                return Err(Error::field(
                    field,
                    format!("one of rad, mrad, urad (µrad), deg, arcsec (got \"{other}\")"),
                ))
            }
        })
    }

    /// Radians per one of this unit.
    pub fn to_rad(self) -> f64 {
        match self {
            AngleUnit::Rad => 1.0,
            AngleUnit::Mrad => 1e-3,
            AngleUnit::Urad => 1e-6,
            AngleUnit::Deg => PI / 180.0,
            AngleUnit::Arcsec => PI / (180.0 * 3600.0),
        }
    }

    /// The unit's name as [`AngleUnit::parse`] reads it.
    pub fn name(self) -> &'static str {
        match self {
            AngleUnit::Rad => "rad",
            AngleUnit::Mrad => "mrad",
            AngleUnit::Urad => "urad",
            AngleUnit::Deg => "deg",
            AngleUnit::Arcsec => "arcsec",
        }
    }
}
