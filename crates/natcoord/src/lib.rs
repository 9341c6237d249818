//! Natural coordinates of body segments (Dumas & Chèze 2007): `Q = [u, rP, rD, w]`, the
//! basis matrices `Buv`, `Buw`, `Bwu`, the homogeneous matrices `Tuv`, `Tuw`, `Twu`, the
//! derived segment fields (`Extend_Segment_Fields`), joint kinematics (`Joint_Kinematics`)
//! and the trial data model.

pub mod basis;
pub mod constraints;
pub mod coordinates;
pub mod error;
pub mod fields;
pub mod joints;
pub mod trial;

pub use coordinates::NaturalCoordinates;
pub use error::NatCoordError;
pub use trial::{InertialParameters, Markers, Segment, Trial};
