//! The `kid3d` program's commands: the processing chain ([`pipeline`]), its CSV output
//! ([`csv`]), PNG plots ([`plot`]), figures of merit against the truth ([`metrics`]) and
//! printed report ([`report`]), and the `demo` ([`demo`]) and `run` ([`run`]) commands.
//!
//! Imports point one way: the commands (`demo`, `run`) use the others; `report` uses
//! `metrics` and `pipeline`; `metrics` uses `pipeline`; `csv`, `plot` and `pipeline` use
//! none of them.

pub mod batch;
pub mod csv;
pub mod demo;
pub mod demo_gait;
pub mod gait;
pub mod metrics;
pub mod pipeline;
pub mod plot;
pub mod report;
pub mod run;
