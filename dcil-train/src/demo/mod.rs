//! Demonstrations: state-only trajectories, one state per row, in time order.
//!
//! An environment makes its own (the maze's RRT); [`files`] reads them from CSV, JSON or NumPy
//! `.npy`, with errors that name the file and the line.

use std::fmt;
use std::path::{Path, PathBuf};

pub mod files;

pub use files::{load, parse_csv, parse_json, parse_npy};

/// A state-only demonstration.
#[derive(Debug, Clone, PartialEq)]
pub struct Demo<const S: usize> {
    /// The states, in time order (at least two).
    pub states: Vec<[f32; S]>,
}

impl<const S: usize> Demo<S> {
    /// Arc length in goal space: the sum of goal distances between consecutive states.
    pub fn arc_length<const G: usize>(&self, space: &dcil_core::GoalSpace<S, G>) -> f32 {
        self.states
            .windows(2)
            .map(|w| space.distance(&space.project(&w[0]), &space.project(&w[1])))
            .sum()
    }

    /// Writes the demonstration as CSV under a header of the state's `names`; every value is
    /// written so that it reads back to the same bits.
    pub fn to_csv(&self, names: &[&str; S]) -> String {
        let mut out = names.join(",");
        out.push('\n');
        for s in &self.states {
            let row: Vec<String> = s.iter().map(|v| format!("{v:?}")).collect();
            out.push_str(&row.join(","));
            out.push('\n');
        }
        out
    }
}

/// What is wrong with a demonstration file.
#[derive(Debug, Clone, PartialEq)]
pub enum DemoErrorKind {
    /// The file could not be read.
    Io(String),
    /// A value is not a number.
    NotANumber(String),
    /// A value is NaN or infinite.
    NonFinite,
    /// A state has the wrong number of values.
    WrongDimension {
        /// Values a state needs.
        expected: usize,
        /// Values found.
        found: usize,
    },
    /// Fewer states than a demonstration needs.
    TooFewStates {
        /// States found.
        found: usize,
        /// States needed.
        min: usize,
    },
    /// The JSON is malformed or has the wrong shape.
    Json(String),
    /// The `.npy` file is not a 2-D array of f32 or f64 (or a value in it is bad).
    Npy(String),
    /// The file extension is not `.csv`, `.json` or `.npy`.
    UnknownFormat,
    /// A CSV header that does not name the state's coordinates.
    Header(String),
    /// The demonstration is not a possible trajectory of the environment (outside it, in a
    /// wall, not moving).
    Invalid(String),
}

/// A refused demonstration file, naming the file and (where it applies) the line.
#[derive(Debug, Clone, PartialEq)]
pub struct DemoError {
    /// The file.
    pub path: PathBuf,
    /// 1-based line number, when the problem is on one line.
    pub line: Option<usize>,
    /// The problem.
    pub kind: DemoErrorKind,
}

impl fmt::Display for DemoError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.path.display())?;
        if let Some(l) = self.line {
            write!(f, ":{l}")?;
        }
        match &self.kind {
            DemoErrorKind::Io(e) => write!(f, ": cannot read: {e}"),
            DemoErrorKind::NotANumber(v) => write!(f, ": '{v}' is not a number"),
            DemoErrorKind::NonFinite => write!(f, ": NaN or infinite value"),
            DemoErrorKind::WrongDimension { expected, found } => {
                write!(f, ": a state has {found} values, expected {expected}")
            }
            DemoErrorKind::TooFewStates { found, min } => {
                write!(f, ": {found} states, a demonstration needs at least {min}")
            }
            DemoErrorKind::Json(e) => write!(f, ": invalid JSON: {e}"),
            DemoErrorKind::Npy(e) => write!(f, ": invalid .npy demonstration: {e}"),
            DemoErrorKind::Header(e) => write!(f, ": CSV header: {e}"),
            DemoErrorKind::Invalid(e) => write!(f, ": {e}"),
            DemoErrorKind::UnknownFormat => {
                write!(
                    f,
                    ": unknown demonstration format (use .csv, .json or .npy)"
                )
            }
        }
    }
}

impl std::error::Error for DemoError {}

/// Why a demonstration cannot be a trajectory of its environment: the first state that is
/// not (an environment's `check_demo` says which and why).
#[derive(Debug, Clone, PartialEq)]
pub struct BadDemo {
    /// The state's index (0-based).
    pub index: usize,
    /// What is wrong with it.
    pub why: &'static str,
}

impl fmt::Display for BadDemo {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "state {} (row {}): {}",
            self.index,
            self.index + 1,
            self.why
        )
    }
}

impl std::error::Error for BadDemo {}

/// Fewest states a demonstration may have.
pub const MIN_STATES: usize = 2;

pub(crate) fn err(path: &Path, line: Option<usize>, kind: DemoErrorKind) -> DemoError {
    DemoError {
        path: path.to_path_buf(),
        line,
        kind,
    }
}
