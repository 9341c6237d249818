//! Many trials at once: the C3D files of directories or glob patterns, static trials
//! recognised and paired with the motion trials of their session, one trial per parallel
//! task, and every cycle of every trial in one long table.
//!
//! The work done on one trial is behind one seam, the [`TrialJob`] trait: a function from a
//! [`TrialInput`] (the file, its static trial, subject, session, trial) to [`TrialRows`]
//! (cycles, their normalised curves and scalars, what was left out and why) or a
//! [`TrialFailure`] (kind and text). The gait pipeline is such a job (`kid3d::batch`); the
//! crate knows no biomechanics.
//!
//! ```
//! use kid3d_batch::{BatchOptions, CurveRows, CycleRows, Silent, TrialInput, TrialRows, batch};
//!
//! // two trials of one session, written as C3D files of 50 frames
//! let dir = std::env::temp_dir().join(format!("kid3d-batch-doc-{}", std::process::id()));
//! std::fs::create_dir_all(dir.join("S01"))?;
//! for name in ["walk1", "walk2"] {
//!     let mut c3d = kid3d_c3d::C3d::new(100.0, 50)?;
//!     c3d.add_point("M", kid3d_c3d::PointKind::Marker, &vec![[0.0; 3]; 50])?;
//!     kid3d_c3d::write(&c3d, dir.join("S01").join(format!("{name}.c3d")))?;
//! }
//! // a job that gives one cycle with one curve of 101 points
//! let job = |input: &TrialInput| {
//!     Ok(TrialRows {
//!         frames: 50,
//!         cycles: vec![CycleRows {
//!             side: "right".into(),
//!             cycle: 0,
//!             start: 0.0,
//!             duration: 0.49,
//!             stance_percent: 60.0,
//!             speed: None,
//!             kinetics: false,
//!             curves: vec![CurveRows {
//!                 joint: "knee".into(),
//!                 quantity: "angle".into(),
//!                 plane: "sagittal".into(),
//!                 values: (0..101).map(|i| i as f64 * 0.01).collect(),
//!             }],
//!         }],
//!         ..TrialRows::default()
//!     })
//! };
//! let tables = batch(&[dir.to_str().unwrap()], &job, &BatchOptions::default(), &Silent, None)?;
//! assert_eq!(tables.trials.len(), 2);
//! assert_eq!(tables.cycles.len(), 2 * 101); // trials × cycles × curves × points
//! assert_eq!(tables.cycles.keys.session.get(0), "S01");
//! assert_eq!(tables.peaks.max[0], 1.0);
//! # std::fs::remove_dir_all(&dir)?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! # Tables
//! Four tables (the schema: each table's `COLUMNS`, printed in the facade's README):
//! * `trials` ([`TrialTable`]): one row per file — path, names, content hash (XXH3-128 of
//!   the bytes), the static trial and its hash, the job's config, status (`ok`, `failed`,
//!   `skipped`, `static`), the error's kind and text, frames, cycles kept and left out and
//!   why, notes, time;
//! * `cycles` ([`CycleTable`]): the long table, one row per cycle, curve and point —
//!   subject, session, trial, side, cycle, joint, quantity, plane, percent, value (SI);
//! * `scalars` ([`ScalarTable`]): per cycle — start, duration, stance %, speed, kinetics;
//! * `peaks` ([`PeakTable`]): per cycle and curve — largest and smallest value and where.
//!
//! Row counts follow from the jobs' results: `cycles` has Σ over trials, cycles and curves
//! of the curve's points; `scalars` one row per cycle; `peaks` one per curve.
//!
//! # Reruns
//! A trial whose previous report row (same subject, session, trial) says `ok` or `skipped`
//! with the same content hash, static hash and config is not run again: its rows are
//! carried over from the previous tables and its status is `skipped`
//! ([`BatchOptions::force`] redoes everything). Failed trials are always redone.
//!
//! # Panics in a job
//! A job that panics is caught ([`std::panic::catch_unwind`]) and reported as failed
//! (kind `panic`); the batch goes on. The panic hook still runs (by default it prints the
//! panic's message on stderr); the command line installs a quiet one.

mod columns;
pub mod csv_io;
mod error;
mod job;
#[cfg(feature = "parquet")]
pub mod parquet_io;
pub mod plan;
mod run;
mod tables;

pub use columns::ColumnData;
pub use csv_io::{read_csv, write_csv};
pub use error::{BatchError, Result};
pub use job::{
    CurveRows, CycleRows, FailureKind, LeftOutRow, TrialFailure, TrialInput, TrialJob, TrialRows,
};
#[cfg(feature = "parquet")]
pub use parquet_io::write_parquet;
pub use plan::{Plan, PlanOptions, PlannedFile, content_hash, discover, plan};
pub use run::{BatchOptions, Observer, Silent, batch, run_plan, validate_rows};
pub use tables::{
    Categorical, Column, ColumnType, CycleKeys, CycleTable, PeakTable, ScalarTable, Status, Tables,
    TrialKey, TrialReport, TrialTable, percent,
};
