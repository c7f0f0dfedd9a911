//! Errors that name the file, the line and the key.

use std::fmt;

/// What is wrong with a parameter.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ParamErrorKind {
    /// The file could not be read.
    #[error("cannot read: {0}")]
    Io(String),
    /// The file is not valid YAML, or not in the `<node>: ros__parameters:` form.
    #[error("{0}")]
    Syntax(String),
    /// A required key is absent.
    #[error("missing (no default: every physical quantity must be stated)")]
    Missing,
    /// A key no node reads: most often a typo.
    #[error("unknown key")]
    Unknown,
    /// The value has the wrong ROS 2 type.
    #[error("expected {expected}, found {found}")]
    WrongType {
        /// Type the key must have.
        expected: &'static str,
        /// Type it has.
        found: String,
    },
    /// NaN or ±inf.
    #[error("must be finite, found {0}")]
    NonFinite(String),
    /// Outside the documented range.
    #[error("= {value}: must be in {range}")]
    OutOfRange {
        /// The offending value, in the unit of the key.
        value: String,
        /// The allowed range.
        range: String,
    },
    /// A rule relating several values is broken, or a value is not one of a set.
    #[error("{0}")]
    Invalid(String),
}

/// A parameter error with its location: `file:line: key: reason`.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamError {
    /// Parameter file, or `<command line>` / `<set_parameters>` for overrides.
    pub file: String,
    /// 1-based line in `file`, when known.
    pub line: Option<usize>,
    /// Full parameter name (dotted), or the node section for file-level errors.
    pub key: String,
    /// What is wrong.
    pub kind: ParamErrorKind,
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file)?;
        if let Some(l) = self.line {
            write!(f, ":{l}")?;
        }
        if self.key.is_empty() {
            write!(f, ": {}", self.kind)
        } else if matches!(self.kind, ParamErrorKind::OutOfRange { .. }) {
            write!(f, ": {} {}", self.key, self.kind)
        } else {
            write!(f, ": {}: {}", self.key, self.kind)
        }
    }
}

impl std::error::Error for ParamError {}
