//! The core's error type. One enum, mapped once to Python exceptions by the bindings crate.
//!
//! Infeasible tasks and invalid configurations are *values* (see `validity::Reason`), not
//! errors: an `Error` means the input itself is wrong (a bad file, a bad argument).

use std::path::PathBuf;

/// Every way a core call can refuse its input.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be read at all.
    #[error("{path}: cannot read: {message}")]
    Io { path: PathBuf, message: String },

    /// A file was read but a field is missing, mistyped or out of range.
    /// `field` is a dotted path such as `obstacle[2].size` or `joint[l_knee].limit`.
    #[error("{path}: {field}: {message}")]
    Parse { path: PathBuf, field: String, message: String },

    /// The model is inconsistent (a URDF and its limb map disagree, a joint is missing...).
    #[error("model {model}: {message}")]
    Model { model: String, message: String },

    /// A call received an argument of the wrong shape or value.
    #[error("{0}")]
    InvalidArgument(String),
}

impl Error {
    pub(crate) fn parse(path: impl Into<PathBuf>, field: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Parse { path: path.into(), field: field.into(), message: message.into() }
    }
    pub(crate) fn io(path: impl Into<PathBuf>, err: impl std::fmt::Display) -> Self {
        Error::Io { path: path.into(), message: err.to_string() }
    }
}

pub type Result<T, E = Error> = std::result::Result<T, E>;

/// A text file's contents. Text that is not UTF-8 is a parse error naming the line and the
/// byte offset of the first bad byte (issue #19: "stream did not contain valid UTF-8" left
/// the user searching the file).
pub fn read_text(path: &std::path::Path) -> Result<String> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let bytes = e.as_bytes();
        let line = 1 + bytes[..at].iter().filter(|&&b| b == b'\n').count();
        Error::parse(path, format!("line {line}"), format!("not UTF-8 text (byte {at}: 0x{:02x})", bytes[at]))
    })
}
