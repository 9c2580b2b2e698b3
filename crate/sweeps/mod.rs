//! Sweeps of an axis and their ISO 230-2 statistics.
//!
//! Calibration measurements of an axis are taken in sweeps, forward and backward and often
//! repeated; where the sensor lags the reference while moving (a resolver read against a
//! stepper's counter: a reversal offset of about a degree), a map fitted on one direction
//! makes the other worse than no map. This module finds the sweeps of a record and says how
//! far the directions differ, in the terms of ISO 230-2:2014 (Test code for machine tools —
//! Determination of accuracy and repeatability of positioning of numerically controlled
//! axes).
//!
//! - [`direction`](mod@crate::sweeps::direction): the direction of travel at each sample
//!   (+1, −1, 0) from a velocity column or from the differences of the reference readings,
//!   with a dead band.
//! - [`segments`](crate::sweeps::segments): the run rules (blips, hiccups, standstills) and
//!   the record's sweeps, numbered as runs 1, 2, … of each direction, and standstills.
//! - [`iso230`](crate::sweeps::iso230): ISO 230-2's statistics from deviations at target
//!   positions (x̄↑, x̄↓, B_i, B, B̄, s, R, E, M, A), with the standard's formulas.
//! - [`targets`](crate::sweeps::targets): the targets of continuous sweeps and each sweep's
//!   error interpolated at them.
//! - [`calibrate`](mod@crate::sweeps::calibrate): the sensor → reference map fitted per
//!   direction and with the direction as an input (one pooled map on request), compared by
//!   cross-validation, the samples at rest or turning left out;
//! - [`analysis`](crate::sweeps::analysis): one call, with warnings;
//!   [`request`](crate::sweeps::request): the `analyzeSweeps` request.
//!
//! The module is unit-agnostic: it works on the numbers it is given (radians by cascal's
//! convention, but degrees, millimetres or counts as well), and every result is in the units
//! of the input: positions and deviations in the reference's units, durations in the time
//! column's.

pub mod analysis;
pub mod calibrate;
pub mod direction;
pub mod iso230;
pub mod request;
pub mod segments;
pub mod targets;

pub use analysis::{analyze, SweepAnalysis};
pub use calibrate::{
    calibrate, CalibrationOptions, DirectedPrediction, DirectionMaps, DirectionModel,
    DirectionScore, SweepCalibration, SweepCalibrationReport,
};
pub use direction::{Basis, Detection, DetectionOptions, Direction};
pub use iso230::{positioning_statistics, Bidirectional, Iso230, Unidirectional};
pub use request::{CalibrateRequest, Columns, SweepsRequest};
pub use segments::{segment, Record, Segmentation, Standstill, Sweep};
pub use targets::{iso230_2, target_grid, IsoOptions};
