//! C3D motion-capture files: a reader and a writer, with force-platform processing.
//!
//! This crate follows the C3D specification (c3d.org, *The C3D File Format User Guide*):
//! the header block, the parameter section (groups of typed parameters) and the data
//! section, in the three processor formats (Intel, DEC with VAX floats, MIPS big-endian),
//! points stored as scaled 16-bit integers or floats, analog channels signed, unsigned or
//! float, events, long trials (over 65,535 frames) and force platforms of types 1 to 4.
//! It holds no biomechanics.
//!
//! Everything comes out in SI units: points in metres (NaN where missing), model outputs
//! stored as points in rad, N, N m and W, analog channels scaled to their units, plates in
//! the laboratory frame. Arrays are frame-major. What a file does not say or says wrongly
//! is reported as a typed [`Warning`]; a file that cannot be read gives a typed
//! [`C3dError`] naming the offset or parameter, never a panic.
//!
//! ```
//! use kid3d_c3d::{C3d, PointKind, from_bytes, to_bytes, ReadOptions};
//!
//! // A 100 Hz trial of 3 frames with one marker, written and read back.
//! let mut trial = C3d::new(100.0, 3)?;
//! let heel = [[0.1, 0.2, 0.0], [0.11, 0.2, 0.0], [f64::NAN; 3]];
//! trial.add_point("RHEE", PointKind::Marker, &heel)?;
//! let bytes = to_bytes(&trial)?;
//! let back = from_bytes(&bytes, &ReadOptions::default())?;
//! assert_eq!(back.point_labels, ["RHEE"]);
//! assert_eq!(back.point("RHEE").unwrap()[1], [0.11, 0.2, 0.0]); // metres, bit for bit
//! assert!(back.is_missing(2, 0) && back.points[2][0].is_nan());
//! assert_eq!(back.parameter("POINT", "UNITS").unwrap().string_value().unwrap(), "mm");
//! # Ok::<(), kid3d_c3d::C3dError>(())
//! ```
//!
//! Reading a file: [`read`] (or [`read_with`] for the force-plate options), then the fields
//! of [`C3d`] and [`C3d::parameter`]; [`C3d::summary`] prints what the file holds.

mod error;
mod events;
mod forceplate;
mod header;
mod parameter;
mod params_io;
mod plates;
mod processor;
mod read;
mod summary;
pub mod transcode;
mod trial;
mod units;
mod warning;
mod write;

pub use error::{C3dError, Result};
pub use forceplate::{ForcePlate, PlateSeries};
pub use header::{HEADER_EVENTS, Header, HeaderEvent};
pub use parameter::{Group, Parameter, ParameterData, Parameters};
pub use processor::{Processor, to_vax_f, vax_f};
pub use read::{from_bytes, read, read_with};
pub use summary::Summary;
pub use trial::{AnalogFormat, C3d, Event, ReadOptions, Storage};
pub use units::{PointKind, length_factor, si_factor};
pub use warning::{Warning, WarningCode};
pub use write::{to_bytes, write};
