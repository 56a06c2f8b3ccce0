//! The engine's one error type.

use std::fmt;

/// Everything that can go wrong in the engine, with structured fields.
#[derive(Debug, Clone, PartialEq)]
pub enum Error {
    /// A model (file or built in code) that cannot be used.
    Model {
        /// File name, or `<string>` for text, or `<model>` for a model built in code.
        file: String,
        /// 1-based line in the file, where known.
        line: Option<usize>,
        /// Dotted path of the offending field, e.g. `link[2].mass`.
        field: String,
        /// What is wrong with it.
        message: String,
    },
    /// An argument of the wrong size.
    Shape {
        /// Argument name.
        arg: String,
        /// What was expected, e.g. `(3,)`.
        expected: String,
        /// What was given.
        got: String,
    },
    /// An argument with a bad value (non-finite, out of range).
    Value {
        /// Argument name.
        arg: String,
        /// What is wrong with it.
        message: String,
    },
    /// A simulation that could not go on.
    Simulation {
        /// Simulated time at which it stopped, s.
        time: f64,
        /// What happened.
        message: String,
    },
}

impl Error {
    /// A model error for a field, without file or line (filled in by the loader).
    pub fn model(field: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Model { file: "<model>".into(), line: None, field: field.into(), message: message.into() }
    }
    /// A size error.
    pub fn shape(arg: impl Into<String>, expected: impl Into<String>, got: impl Into<String>) -> Self {
        Error::Shape { arg: arg.into(), expected: expected.into(), got: got.into() }
    }
    /// A value error.
    pub fn value(arg: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Value { arg: arg.into(), message: message.into() }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Model { file, line: Some(line), field, message } if field.is_empty() => {
                write!(f, "{file}:{line}: {message}")
            }
            Error::Model { file, line: Some(line), field, message } => write!(f, "{file}:{line}: {field}: {message}"),
            Error::Model { file, line: None, field, message } if field.is_empty() => write!(f, "{file}: {message}"),
            Error::Model { file, line: None, field, message } => write!(f, "{file}: {field}: {message}"),
            Error::Shape { arg, expected, got } => write!(f, "{arg}: expected shape {expected}, got {got}"),
            Error::Value { arg, message } => write!(f, "{arg}: {message}"),
            Error::Simulation { time, message } => write!(f, "simulation stopped at t = {time:.6} s: {message}"),
        }
    }
}

impl std::error::Error for Error {}

/// Result with the engine's error.
pub type Result<T> = std::result::Result<T, Error>;
