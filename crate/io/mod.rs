//! Reading user files: CSV tables of sensor readings, with unit conversion at the edge.

mod csv;
mod units;

pub use self::csv::{parse_csv, CsvOptions, Table};
pub use units::{angle_span_warning, AngleUnit, ANGLE_COLUMN_NAMES, MAX_ANGLE_SPAN};
