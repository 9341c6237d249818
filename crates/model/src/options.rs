//! How a trial is built: the joint-centre methods, the subject, the axes.

use nalgebra::{Matrix3, Vector3};

use kid3d_rigid::Compat;

use crate::centres::{HipRegression, PelvicAxes};
use crate::input::{LabAxis, Sex, SubjectParameters};

/// Points fixed in the pelvis, in a pelvic frame (see [`crate::centres`]) of the side being
/// built: a right limb as it is, a left limb after mirroring (so the ipsilateral point has
/// `z > 0` on both sides). What a functional method or a user's own regression gives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PelvicPoints {
    /// The hip centre of the side built (m).
    pub ipsilateral: Vector3<f64>,
    /// The other hip centre (m).
    pub contralateral: Vector3<f64>,
    /// The axes of the pelvic frame the coordinates are in.
    pub axes: PelvicAxes,
}

/// How the hip joint centres are found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum HipMethod {
    /// A published regression (default: Harrington et al. 2007), the contralateral hip by
    /// the same regression with that side's parameters.
    Regression(HipRegression),
    /// Given pelvis-fixed points (e.g. from [`crate::functional::functional_hip`]).
    InPelvis(PelvicPoints),
}

impl Default for HipMethod {
    fn default() -> Self {
        HipMethod::Regression(HipRegression::Harrington)
    }
}

/// How the lumbar joint centre (`rP` of the pelvis) is found.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum LumbarMethod {
    /// Dumas, Chèze & Verriest 2007 after Reed et al. 1999 (the default).
    #[default]
    Dumas2007,
    /// The middle of the posterior superior iliac spines (the guide's alternative).
    MidPsis,
    /// A given pelvis-fixed point (m) in a pelvic frame with origin at mid-ASIS.
    InPelvis {
        /// The point.
        point: Vector3<f64>,
        /// The frame's axes.
        axes: PelvicAxes,
    },
}

/// How the cervical joint centre (`rP` of the thorax) is found.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum CervicalMethod {
    /// The middle of C7 and the incisura jugularis (the guide's alternative; the default).
    #[default]
    MidC7Jugular,
    /// Dumas et al. 2007 ([`crate::centres::cervical_dumas`]).
    Dumas2007,
}

/// How the shoulder joint centre (`rP` of the arm) is found.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ShoulderMethod {
    /// Dumas et al. 2007 from the acromion ([`crate::centres::shoulder_dumas`]; the default).
    #[default]
    Dumas2007,
    /// A point the marker set names `shoulder_centre` (a lab software's output).
    Marker,
}

/// How the laboratory frame is turned into the toolbox's ICS (X = direction of
/// progression, Y up, Z to the right).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Orientation {
    /// Vertical from the trial ([`crate::MarkerTrajectories::vertical`], else `+Z`), the
    /// direction of progression from the markers: the mean over frames of mid-PSIS →
    /// mid-ASIS (lower limb) or C7 → incisura jugularis (upper limb), projected on the
    /// horizontal plane (which works on a treadmill as well as overground in one
    /// direction).
    #[default]
    Auto,
    /// The data are already in the ICS.
    Ics,
    /// Given lab axes: the vertical, and the direction of progression (else from the
    /// markers as in `Auto`).
    Lab {
        /// The lab's upward axis.
        vertical: LabAxis,
        /// The lab's direction of progression.
        progression: Option<LabAxis>,
    },
    /// A given rotation `R`, `p_ICS = R p_lab` (checked orthonormal and right-handed).
    Rotation(Matrix3<f64>),
}

/// The options of [`crate::build_side`], with documented defaults.
///
/// ```
/// use kid3d_model::{Options, HipMethod, Sex};
/// use kid3d_model::centres::HipRegression;
/// let o = Options::default().hip(HipMethod::Regression(HipRegression::Hara)).sex(Sex::Female).body_mass(61.0);
/// assert_eq!(o.body_mass, Some(61.0));
/// ```
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Options {
    /// Hip joint centres (default Harrington et al. 2007).
    pub hip: HipMethod,
    /// Lumbar joint centre (default Dumas et al. 2007).
    pub lumbar: LumbarMethod,
    /// Cervical joint centre (default middle of C7 and incisura jugularis).
    pub cervical: CervicalMethod,
    /// Shoulder joint centre (default Dumas et al. 2007).
    pub shoulder: ShoulderMethod,
    /// Sex for the regressions and inertial tables (default: the trial's, else male, said in
    /// the report).
    pub sex: Option<Sex>,
    /// Body mass (kg); default the trial's subject parameter. Required one way or the other.
    pub body_mass: Option<f64>,
    /// Subject parameters that take precedence over the trial's (any field set).
    pub subject: SubjectParameters,
    /// Lab → ICS.
    pub orientation: Orientation,
    /// `Toolbox2016`: inertial parameters put in `Tuv` as the paper's numbers stand (as the
    /// toolbox's datasets did); default: re-expressed from the paper's frames.
    pub compat: Compat,
}

impl Options {
    /// Sets the hip method.
    pub fn hip(mut self, hip: HipMethod) -> Self {
        self.hip = hip;
        self
    }

    /// Sets the lumbar method.
    pub fn lumbar(mut self, lumbar: LumbarMethod) -> Self {
        self.lumbar = lumbar;
        self
    }

    /// Sets the sex.
    pub fn sex(mut self, sex: Sex) -> Self {
        self.sex = Some(sex);
        self
    }

    /// Sets the body mass (kg).
    pub fn body_mass(mut self, kg: f64) -> Self {
        self.body_mass = Some(kg);
        self
    }

    /// Sets the orientation.
    pub fn orientation(mut self, o: Orientation) -> Self {
        self.orientation = o;
        self
    }

    /// Sets the compatibility mode.
    pub fn compat(mut self, c: Compat) -> Self {
        self.compat = c;
        self
    }

    /// Sets the shoulder method.
    pub fn shoulder(mut self, s: ShoulderMethod) -> Self {
        self.shoulder = s;
        self
    }

    /// Sets the cervical method.
    pub fn cervical(mut self, c: CervicalMethod) -> Self {
        self.cervical = c;
        self
    }

    /// Sets subject parameters that take precedence over the trial's.
    pub fn subject(mut self, s: SubjectParameters) -> Self {
        self.subject = s;
        self
    }
}
