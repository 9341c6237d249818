//! From markers to segments: the natural coordinates, joint centres and inertial parameters
//! of a trial, built from its skin markers as the user guide of R. Dumas' toolbox describes
//! ("Dealing with natural coordinates", "Example of construction of segment parameters Q").
//!
//! * [`markerset`]: marker sets as data (TOML), with substitutes; bundled sets;
//! * [`centres`]: hip, lumbar, cervical and shoulder joint centres by regression, each in
//!   its paper's coordinate system;
//! * [`functional`]: the hip centre by SCoRE from a functional trial;
//! * [`c3d`]: from a C3D file (`kid3d-c3d`) to the input and to a `Trial` per side, the
//!   marker set guessed from the labels;
//! * [`build`]: the construction table (lower and upper limb), the Plug-in Gait chord
//!   construction, static calibration, mirroring of a left limb, the report;
//! * [`inertia`]: Dumas, Chèze & Verriest 2007, re-expressed in each segment's `Tuv` frame;
//! * [`input`]: the input, labelled marker trajectories with subject parameters;
//! * [`testing`]: synthetic walkers made by construction.
//!
//! ```
//! use kid3d_model::{build_both, MarkerSet, Options};
//! use kid3d_model::testing::walk;
//!
//! let walk = walk(100, false);
//! let set = MarkerSet::bundled("hbm2")?;
//! let [right, left] = build_both(&walk.markers, &set, &Options::default())?;
//! // The right knee centre is the middle of the epicondyles, in the ICS.
//! let knee = right.centre("knee").unwrap();
//! approx::assert_relative_eq!(knee[40], walk.knee.right[40], epsilon = 1e-12);
//! // The left limb is built mirrored (ICS Z → −Z): its knee, taken back, is the true one.
//! let back = nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::new(1.0, 1.0, -1.0));
//! approx::assert_relative_eq!(back * left.centre("knee").unwrap()[40], walk.knee.left[40], epsilon = 1e-12);
//! assert!(left.mirrored && left.report.incomplete.is_empty());
//! # Ok::<(), kid3d_model::ModelError>(())
//! ```

pub mod build;
pub mod c3d;
pub mod centres;
pub mod error;
pub mod functional;
mod geometry;
pub mod inertia;
pub mod input;
pub mod markerset;
use kid3d_simd::memory;
pub mod options;
mod side;
pub mod testing;

pub use build::{
    BuildReport, CentreSeries, IncompleteSegment, MissingMarker, SideTrial, build_both, build_side,
    build_side_with_static, lab_to_ics,
};
pub use c3d::{
    C3dRequest, MarkerSetChoice, Sides, build_request, guess_markerset, trial_from_c3d,
    trial_from_c3d_path,
};
pub use error::ModelError;
pub use geometry::DEGENERATE;
pub use input::{LabAxis, MarkerTrajectories, PerSide, Sex, Side, SubjectParameters};
pub use markerset::{Landmark, Limb, MarkerSet, MarkerSetGuess, bundled_names};
pub use options::{
    CervicalMethod, HipMethod, LumbarMethod, Options, Orientation, PelvicPoints, ShoulderMethod,
};
