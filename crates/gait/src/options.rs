//! The gait pipeline's settings ([`GaitOptions`], re-exported by [`crate::pipeline`]),
//! shared by [`crate::forces`] and [`crate::pipeline`].

use kid3d_invdyn::Method;
use kid3d_mbo::Chain;
use kid3d_rigid::Compat;

use crate::assign::AssignOptions;
use crate::error::{GaitError, Result};
use crate::normalise::POINTS;

/// Settings of the gait pipeline, with documented defaults.
///
/// ```
/// use kid3d_gait::pipeline::GaitOptions;
/// let o = GaitOptions::default();
/// assert_eq!(o.fc, Some(6.0));
/// assert_eq!(o.points, 101);
/// assert!(o.validate().is_ok());
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GaitOptions {
    /// Joint models of the multibody optimisation (default SSS); `None` for none.
    pub chain: Option<Chain>,
    /// Inverse-dynamics method (default GC).
    pub method: Method,
    /// Cut-off frequency (Hz) of the low-pass filter of the inverse dynamics and of the
    /// angular velocities of the joint power (default 6 Hz); `None` for no filter.
    pub fc: Option<f64>,
    /// Correct formulas (default) or the July 2016 toolbox's.
    pub compat: Compat,
    /// Contacts and assignment of the plates.
    pub assign: AssignOptions,
    /// The longest gap (s) of a segment filled by interpolation (default 0.1 s); longer
    /// gaps cut the trial, and cycles across them are left out.
    pub max_gap: f64,
    /// How far (s) the stance phases of the events are widened for the assignment (default
    /// 0.04 s from the file's events, three times that from the markers').
    pub stance_tolerance: f64,
    /// Half-width (s) of the window of the markers' events (default 0.25 s).
    pub zeni_window: f64,
    /// Plausible cycle durations (s), default 0.4 to 3 s.
    pub cycle_durations: (f64, f64),
    /// Points of a normalised cycle (default 101: 0 to 100 %).
    pub points: usize,
    /// The largest fraction of a cycle's frames whose load may be unknown (flagged: two
    /// feet on one plate; load that reached no foot; stance without plate load) for the
    /// cycle to be kept for the kinetics, with gaps there (default 0.25); beyond, it is left
    /// out of the kinetics. 0 keeps only cycles whose every frame has its load.
    pub max_unknown_load: f64,
    /// Start the optimisation of each frame from the previous frame's optimum when that
    /// converged ([`kid3d_mbo::Options::warm_start`]; default `false`: every frame starts
    /// from the marker model's `Q`, as the toolbox). It reaches the same optimum within the
    /// solver's tolerance in fewer iterations (tests `warm_start_*`: the treadmill and the
    /// synthetic trial, `Q` and joint moments against the cold start).
    pub warm_start: bool,
}

impl Default for GaitOptions {
    fn default() -> Self {
        GaitOptions {
            chain: Some(Chain::Sss),
            method: Method::GC,
            fc: Some(6.0),
            compat: Compat::Correct,
            assign: AssignOptions::default(),
            max_gap: 0.1,
            stance_tolerance: 0.04,
            zeni_window: 0.25,
            cycle_durations: (0.4, 3.0),
            points: POINTS,
            max_unknown_load: 0.25,
            warm_start: false,
        }
    }
}

impl GaitOptions {
    /// Checks the options.
    ///
    /// # Errors
    /// [`GaitError::InvalidOption`] naming the option out of range.
    pub fn validate(&self) -> Result<()> {
        self.assign.validate()?;
        let bad = |name, value, reason| {
            Err(GaitError::InvalidOption {
                name,
                value,
                reason,
            })
        };
        if let Some(fc) = self.fc
            && !(fc.is_finite() && fc > 0.0)
        {
            return bad(
                "fc",
                fc,
                "the cut-off frequency must be finite and positive",
            );
        }
        for (name, v) in [
            ("max gap", self.max_gap),
            ("stance tolerance", self.stance_tolerance),
            ("Zeni window", self.zeni_window),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(name, v, "must be finite and not negative");
            }
        }
        let (a, b) = self.cycle_durations;
        if !(a.is_finite() && b.is_finite() && 0.0 <= a && a < b) {
            return bad("cycle durations", a, "need 0 ≤ shortest < longest");
        }
        if !(0.0..=1.0).contains(&self.max_unknown_load) {
            return bad(
                "max unknown load",
                self.max_unknown_load,
                "a fraction of the cycle, 0 to 1",
            );
        }
        if self.points < 2 {
            return bad("points", self.points as f64, "need at least 2");
        }
        Ok(())
    }
}
