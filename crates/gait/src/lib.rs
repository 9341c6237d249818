//! From a C3D trial to joint moments per gait cycle.
//!
//! * [`plate`]: a force plate's geometry and load at the point rate;
//! * [`contact`]: contact on a plate, with hysteresis;
//! * [`assign`]: plates assigned to feet, each foot's summed wrench, ambiguous frames;
//! * [`wrench`]: a foot's wrench as the toolbox's segment 0 and `Joint(1)` in a side's
//!   model frame;
//! * [`forces`]: the plates given to the feet as the pipeline does it, each side's segment
//!   0 and ground wrench;
//! * [`events`]: foot strikes and foot offs from the file, the plates or the markers;
//! * [`cycles`]: gait cycles and what was left out;
//! * [`normalise`]: time normalisation to 101 points, mean ± SD;
//! * [`power`]: joint power;
//! * [`options`]: the pipeline's settings;
//! * [`pipeline`]: the whole job on a trial whose sides the marker model has built;
//! * [`output`]: the results as point channels of a copy of the C3D file;
//! * [`synthesize`]: a force plate made from a known ground reaction.

pub mod assign;
pub mod contact;
pub mod cycles;
pub mod error;
pub mod events;
pub mod forces;
pub mod normalise;
pub mod options;
pub mod output;
pub mod pipeline;
pub mod plate;
pub mod power;
pub mod synthesize;
pub mod wrench;

pub use error::{GaitError, Result};
