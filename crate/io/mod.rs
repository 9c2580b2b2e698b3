//! Reading user files: CSV tables of sensor readings (the data sets D_i of thesis §2.4.1), with
//! unit conversion at the edge.

mod csv;
mod units;

pub use self::csv::{parse_csv, CsvOptions, Table};
pub use units::{angle_span_warning, AngleUnit, ANGLE_COLUMN_NAMES, MAX_ANGLE_SPAN};
