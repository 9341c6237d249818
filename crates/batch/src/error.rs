//! The error type of the batch crate: what stops a batch before or after its trials run.
//!
//! What goes wrong in one trial is not an error of the batch: it is a row of the report
//! table ([`crate::TrialFailure`]) and the batch goes on.

use std::path::PathBuf;

use thiserror::Error;

/// What stops a batch: its inputs cannot be found or read, the manifest is malformed, or a
/// table cannot be written or read back.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum BatchError {
    /// An input (directory, file or glob pattern) matched no C3D file or is malformed.
    #[error("input {input:?}: {reason}")]
    Input {
        /// The input as given.
        input: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A file or directory could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// The manifest is malformed (a line, 1-based with the header as line 1).
    #[error("manifest {}, line {line}: {reason}", path.display())]
    Manifest {
        /// The manifest file.
        path: PathBuf,
        /// The line (1-based; the header is line 1; 0 for the file as a whole).
        line: usize,
        /// What is wrong.
        reason: String,
    },
    /// Two files give the same trial key (subject, session, trial), which the tables and
    /// reruns identify trials by.
    #[error("{} and {} are both trial {trial:?} of subject {subject:?}, session {session:?}", first.display(), second.display())]
    DuplicateTrial {
        /// The subject.
        subject: String,
        /// The session.
        session: String,
        /// The trial.
        trial: String,
        /// The first file.
        first: PathBuf,
        /// The second file.
        second: PathBuf,
    },
    /// A table read back (a previous run's output) is malformed: the file, the row (1-based,
    /// header = row 1) and the column.
    #[error("table {}, row {row}, column {column:?}: {reason}", path.display())]
    Table {
        /// The file.
        path: PathBuf,
        /// The row (1-based, the header is row 1; 0 for the file as a whole).
        row: usize,
        /// The column.
        column: String,
        /// What is wrong.
        reason: String,
    },
    /// An option is out of range.
    #[error("option {name}: {reason}")]
    InvalidOption {
        /// The option.
        name: &'static str,
        /// Why.
        reason: String,
    },
    /// Writing a Parquet file failed.
    #[error("Parquet {}: {reason}", path.display())]
    Parquet {
        /// The file.
        path: PathBuf,
        /// The writer's error.
        reason: String,
    },
    /// The thread pool could not be built.
    #[error("thread pool of {threads} threads: {reason}")]
    ThreadPool {
        /// Threads asked for.
        threads: usize,
        /// Rayon's error.
        reason: String,
    },
}

/// `Result` with [`BatchError`].
pub type Result<T> = std::result::Result<T, BatchError>;

pub(crate) fn io(path: impl Into<PathBuf>) -> impl FnOnce(std::io::Error) -> BatchError {
    let path = path.into();
    move |source| BatchError::Io { path, source }
}
