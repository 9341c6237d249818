//! The `kid3d` program's commands: the processing chain ([`pipeline`]), its CSV output
//! ([`csv`]), PNG plots ([`plot`]) and printed report ([`report`]), and the `demo`
//! ([`demo`]) and `run` ([`run`]) commands.

pub mod csv;
pub mod demo;
pub mod pipeline;
pub mod plot;
pub mod report;
pub mod run;
