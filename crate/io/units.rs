//! Angle units accepted at the edges. Everything inside cascal is in radians.

use crate::error::{Error, Result};
use std::f64::consts::PI;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AngleUnit {
    Rad,
    Mrad,
    Urad,
    Deg,
    Arcsec,
}

impl AngleUnit {
    pub fn parse(s: &str, field: &str) -> Result<Self> {
        Ok(match s.trim() {
            "rad" => AngleUnit::Rad,
            "mrad" => AngleUnit::Mrad,
            "urad" | "µrad" | "μrad" => AngleUnit::Urad,
            "deg" | "°" => AngleUnit::Deg,
            "arcsec" | "\"" => AngleUnit::Arcsec,
            other => return Err(Error::field(field, format!("one of rad, mrad, urad (µrad), deg, arcsec (got \"{other}\")"))),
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
