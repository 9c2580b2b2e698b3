//! One typed error for every fallible path in cascal.
//!
//! Each variant carries where the problem is (a file, a row and column, or a JSON field path)
//! and what was expected, so the message that reaches a user (CLI stderr or a JS `Error`)
//! names the place at fault.

use std::fmt;

/// Every error cascal returns.
#[derive(Debug, Clone, PartialEq)]
pub enum Error {
    /// A spec or option field is missing, has the wrong type or an invalid value.
    /// `field` is a path such as `kernel.factors[0].lengthscale[1]`.
    InvalidField {
        /// Path of the field at fault.
        field: String,
        /// What a valid value looks like.
        expected: String,
    },
    /// A CSV cell or line could not be read. `line` and `column` are 1-based as in an editor;
    /// `column` is 0 when the whole line is at fault.
    Csv {
        /// The file name (or other label) the text came from.
        source: String,
        /// 1-based line.
        line: usize,
        /// 1-based column, 0 for the whole line.
        column: usize,
        /// What is wrong there.
        message: String,
    },
    /// Arrays that must agree in length or dimension do not.
    ShapeMismatch {
        /// Path of the array at fault.
        field: String,
        /// The shape it must have.
        expected: String,
        /// The shape it has.
        found: String,
    },
    /// A matrix that must be positive definite is not, even after the allowed jitter.
    NotPositiveDefinite {
        /// Which matrix (e.g. `K + Σ`).
        what: String,
        /// The largest absolute jitter tried on the diagonal.
        max_jitter: f64,
    },
    /// A request whose dense memory would exceed the budget.
    TooLarge {
        /// What would be allocated.
        what: String,
        /// Its size in bytes.
        bytes: u64,
        /// The memory budget in bytes.
        budget: u64,
    },
    /// A numerical procedure produced a non-finite value it cannot recover from.
    Numerical {
        /// Which procedure and what went wrong.
        what: String,
    },
}

/// The result of every fallible cascal function.
pub type Result<T> = std::result::Result<T, Error>;

/// A JSON key as it appears in a field path: the key itself, or `""` for the empty key, which
/// would otherwise vanish from the path (`{"": 0}` → `"": expected no such field; ...`).
pub fn key(k: &str) -> String {
    if k.is_empty() {
        "\"\"".to_string()
    } else {
        k.to_string()
    }
}

impl Error {
    /// An [`Error::InvalidField`]: `field` (a path) expected `expected`.
    pub fn field(field: impl Into<String>, expected: impl Into<String>) -> Self {
        Error::InvalidField { field: field.into(), expected: expected.into() }
    }

    /// An [`Error::ShapeMismatch`]: `field` should be `expected` but is `found`.
    pub fn shape(
        field: impl Into<String>,
        expected: impl Into<String>,
        found: impl Into<String>,
    ) -> Self {
        Error::ShapeMismatch { field: field.into(), expected: expected.into(), found: found.into() }
    }

    /// The error's kind, for programs that branch on it: `invalidField`, `csv`,
    /// `shapeMismatch`, `notPositiveDefinite`, `tooLarge`, `numerical`.
    pub fn kind(&self) -> &'static str {
        match self {
            Error::InvalidField { .. } => "invalidField",
            Error::Csv { .. } => "csv",
            Error::ShapeMismatch { .. } => "shapeMismatch",
            Error::NotPositiveDefinite { .. } => "notPositiveDefinite",
            Error::TooLarge { .. } => "tooLarge",
            Error::Numerical { .. } => "numerical",
        }
    }

    /// The field path at fault (`stages[1].reference`), the CSV source, or what was being
    /// computed.
    pub fn field_path(&self) -> &str {
        match self {
            Error::InvalidField { field, .. } | Error::ShapeMismatch { field, .. } => field,
            Error::Csv { source, .. } => source,
            Error::NotPositiveDefinite { what, .. }
            | Error::TooLarge { what, .. }
            | Error::Numerical { what } => what,
        }
    }

    /// Prefix the field path of an `InvalidField`/`ShapeMismatch` with `parent`, so errors
    /// raised deep inside a spec name their full location (`kernel.terms[1].variance`).
    pub fn within(self, parent: &str) -> Self {
        let join = |f: String| {
            if f.is_empty() {
                parent.to_string()
            } else if f.starts_with('[') {
                format!("{parent}{f}")
            } else {
                format!("{parent}.{f}")
            }
        };
        match self {
            Error::InvalidField { field, expected } => {
                Error::InvalidField { field: join(field), expected }
            }
            Error::ShapeMismatch { field, expected, found } => {
                Error::ShapeMismatch { field: join(field), expected, found }
            }
            other => other,
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::InvalidField { field, expected } => write!(f, "{field}: expected {expected}"),
            Error::Csv { source, line, column, message } => {
                if *column == 0 {
                    write!(f, "{source}: line {line}: {message}")
                } else {
                    write!(f, "{source}: line {line}, column {column}: {message}")
                }
            }
            Error::ShapeMismatch { field, expected, found } => write!(f, "{field}: expected {expected}, found {found}"),
            Error::NotPositiveDefinite { what, max_jitter } => write!(
                f,
                "{what} is not positive definite even with jitter {max_jitter:.3e} added to its diagonal; \
                 check for duplicate inputs with different targets, or raise the noise lower bound"
            ),
            Error::TooLarge { what, bytes, budget } => write!(
                f,
                "{what} needs about {:.1} MB of dense memory, over the budget of {:.1} MB; \
                 use fewer points (a subset, or one model per region), skip the full covariance, or, \
                 for periodic kernels (products or sums of periodic leaves with fixed periods), the \
                 structured Fourier-feature engine (fitCpa; crate::gp::engines::fourier), whose memory grows \
                 with N × features instead of N²",
                *bytes as f64 / 1e6,
                *budget as f64 / 1e6
            ),
            Error::Numerical { what } => write!(f, "numerical failure: {what}"),
        }
    }
}

impl std::error::Error for Error {}
