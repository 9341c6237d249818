//! The model's input: labelled marker trajectories of one trial, with the subject
//! parameters a file may carry.

use std::fmt;

use nalgebra::Vector3;

use crate::error::ModelError;

/// A body side (defined in a leaf module, which the error type reads too).
pub use crate::side::Side;

/// Sex, for the sex-specific regressions (Dumas, Chèze & Verriest 2007).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Sex {
    /// Male tables.
    Male,
    /// Female tables.
    Female,
}

/// A value per side.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PerSide<T> {
    /// Right side.
    pub right: T,
    /// Left side.
    pub left: T,
}

impl<T: Copy> PerSide<T> {
    /// The same value on both sides.
    pub fn both(v: T) -> Self {
        Self { right: v, left: v }
    }

    /// The value of side `side`.
    pub fn get(&self, side: Side) -> T {
        match side {
            Side::Right => self.right,
            Side::Left => self.left,
        }
    }
}

impl<T> PerSide<T> {
    /// A reference to the value of side `side`.
    pub fn get_ref(&self, side: Side) -> &T {
        match side {
            Side::Right => &self.right,
            Side::Left => &self.left,
        }
    }
}

/// Subject parameters (SI units: kg, m), each optional: what a lab file may carry (e.g. a
/// C3D's `PROCESSING:Bodymass`, `Height`, `LLegLength`, `RKneeWidth`, `MarkerDiameter`, …).
///
/// Values given by the user to the build functions take precedence over these.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SubjectParameters {
    /// Body mass (kg).
    pub body_mass: Option<f64>,
    /// Standing height (m).
    pub height: Option<f64>,
    /// Leg length (m): ASIS to medial malleolus, as Plug-in Gait measures it.
    pub leg_length: PerSide<Option<f64>>,
    /// Knee width (m): distance between the femoral epicondyles.
    pub knee_width: PerSide<Option<f64>>,
    /// Ankle width (m): distance between the malleoli.
    pub ankle_width: PerSide<Option<f64>>,
    /// ASIS-to-greater-trochanter distance (m), Davis et al. 1991's `xdis`.
    pub asis_trochanter_distance: PerSide<Option<f64>>,
    /// Inter-ASIS distance measured on the subject (m).
    pub inter_asis_distance: Option<f64>,
    /// Marker diameter (m).
    pub marker_diameter: Option<f64>,
    /// Sex, when the file says.
    pub sex: Option<Sex>,
}

/// A signed axis of the laboratory frame (`+X`, `-Z`, …).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct LabAxis {
    /// 0 = X, 1 = Y, 2 = Z.
    pub index: usize,
    /// `+1` or `-1`.
    pub sign: i8,
}

impl LabAxis {
    /// `+X`.
    pub const X: LabAxis = LabAxis { index: 0, sign: 1 };
    /// `+Y`.
    pub const Y: LabAxis = LabAxis { index: 1, sign: 1 };
    /// `+Z`.
    pub const Z: LabAxis = LabAxis { index: 2, sign: 1 };

    /// Parses `"+X"`, `"-y"`, `"Z"` (the C3D `POINT:X_SCREEN` / `Y_SCREEN` format).
    pub fn parse(s: &str) -> Option<LabAxis> {
        let s = s.trim();
        let (sign, rest) = match s.as_bytes().first()? {
            b'+' => (1, &s[1..]),
            b'-' => (-1, &s[1..]),
            _ => (1, s),
        };
        let index = match rest.trim().to_ascii_uppercase().as_str() {
            "X" => 0,
            "Y" => 1,
            "Z" => 2,
            _ => return None,
        };
        Some(LabAxis { index, sign })
    }

    /// The unit vector.
    pub fn vector(self) -> Vector3<f64> {
        let mut v = Vector3::zeros();
        v[self.index] = f64::from(self.sign);
        v
    }
}

impl fmt::Display for LabAxis {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = if self.sign > 0 { '+' } else { '-' };
        write!(f, "{s}{}", ['X', 'Y', 'Z'][self.index])
    }
}

/// Labelled marker trajectories of one trial, in the laboratory frame.
///
/// Positions are frame-major: marker `k` of frame `i` is `positions[i * labels.len() + k]`,
/// in metres; a missing marker is NaN.
///
/// ```
/// use kid3d_model::MarkerTrajectories;
/// use nalgebra::Vector3;
/// let m = MarkerTrajectories::new(
///     vec!["A".into(), "B".into()],
///     vec![Vector3::new(0.0, 0.0, 1.0), Vector3::new(f64::NAN, 0.0, 0.0)],
///     100.0,
/// )?;
/// assert_eq!(m.n_frames(), 1);
/// assert_eq!(m.index("B"), Some(1));
/// assert!(m.position(0, 1).x.is_nan());
/// # Ok::<(), kid3d_model::ModelError>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct MarkerTrajectories {
    /// Marker labels, one per column.
    pub labels: Vec<String>,
    /// Positions (m, laboratory frame), `n_frames * labels.len()`, frame-major; NaN = missing.
    pub positions: Vec<Vector3<f64>>,
    /// Point rate (Hz).
    pub rate: f64,
    /// Subject parameters carried by the file.
    pub subject: SubjectParameters,
    /// The laboratory's vertical axis, when the file says (e.g. C3D `POINT:Y_SCREEN`).
    pub vertical: Option<LabAxis>,
    /// What the conversion from a file assumed (units of the subject parameters, values
    /// left out, the vertical's source …): carried into every [`crate::BuildReport`]'s
    /// notes.
    pub notes: Vec<String>,
}

impl MarkerTrajectories {
    /// Builds trajectories without subject parameters or vertical axis.
    ///
    /// # Errors
    /// [`ModelError::Shape`] when `positions` is not a whole number of frames of
    /// `labels.len()` markers; [`ModelError::InvalidParameter`] when `rate` is not finite
    /// and positive.
    pub fn new(
        labels: Vec<String>,
        positions: Vec<Vector3<f64>>,
        rate: f64,
    ) -> Result<Self, ModelError> {
        let m = Self {
            labels,
            positions,
            rate,
            subject: SubjectParameters::default(),
            vertical: None,
            notes: Vec::new(),
        };
        m.validate()?;
        Ok(m)
    }

    /// Checks the shape and the rate.
    ///
    /// # Errors
    /// As [`MarkerTrajectories::new`].
    pub fn validate(&self) -> Result<(), ModelError> {
        let k = self.labels.len();
        if k == 0 && !self.positions.is_empty() || k > 0 && !self.positions.len().is_multiple_of(k)
        {
            return Err(ModelError::Shape {
                what: "marker positions (a multiple of the number of labels)".into(),
                expected: k * self.positions.len().div_ceil(k.max(1)),
                got: self.positions.len(),
            });
        }
        if !(self.rate.is_finite() && self.rate > 0.0) {
            return Err(ModelError::InvalidParameter {
                parameter: "point rate".into(),
                value: self.rate,
                reason: "must be finite and positive",
            });
        }
        Ok(())
    }

    /// Number of frames.
    pub fn n_frames(&self) -> usize {
        self.positions
            .len()
            .checked_div(self.labels.len())
            .unwrap_or(0)
    }

    /// Column of `label`: an exact match, then ASCII case-insensitive, then ignoring a
    /// subject prefix on either side (`"Subject:LASI"` matches `"LASI"` and the other way
    /// round, as C3D files of several subjects spell labels). `None` when absent, or when
    /// the prefix-tolerant match is ambiguous (two subjects with the label).
    pub fn index(&self, label: &str) -> Option<usize> {
        if let Some(k) = self.labels.iter().position(|l| l == label) {
            return Some(k);
        }
        if let Some(k) = self
            .labels
            .iter()
            .position(|l| l.eq_ignore_ascii_case(label))
        {
            return Some(k);
        }
        let want = bare_label(label);
        let mut found = self
            .labels
            .iter()
            .enumerate()
            .filter(|(_, l)| bare_label(l).eq_ignore_ascii_case(want))
            .map(|(k, _)| k);
        let first = found.next()?;
        found.next().is_none().then_some(first)
    }

    /// The labels that match `label` once subject prefixes are ignored (several when the
    /// trial holds several subjects: then [`MarkerTrajectories::index`] is `None`).
    pub fn prefixed_matches(&self, label: &str) -> Vec<&str> {
        let want = bare_label(label);
        self.labels
            .iter()
            .filter(|l| bare_label(l).eq_ignore_ascii_case(want))
            .map(String::as_str)
            .collect()
    }

    /// Marker `k` at frame `frame`.
    ///
    /// # Panics
    /// When out of range.
    #[inline]
    pub fn position(&self, frame: usize, k: usize) -> Vector3<f64> {
        self.positions[frame * self.labels.len() + k]
    }

    /// The trajectory of marker `k` (one vector per frame).
    pub fn trajectory(&self, k: usize) -> Vec<Vector3<f64>> {
        (0..self.n_frames()).map(|f| self.position(f, k)).collect()
    }
}

/// A label without its subject prefix (`"Subject:LASI"` → `"LASI"`), trimmed.
pub(crate) fn bare_label(label: &str) -> &str {
    label.rsplit(':').next().unwrap_or(label).trim()
}
