//! From a C3D file to the model's input and to a `Trial` per side.
//!
//! [`MarkerTrajectories::from_c3d`] takes the marker points of a [`C3d`] (in metres, NaN
//! where missing, as the reader gives them; model outputs stored as points — angles,
//! forces, moments, powers — are left out), the point rate, the laboratory's vertical from
//! `POINT:Y_SCREEN` (the axis pointing up on the screen, which is how Vicon, Motek and
//! Qualisys say which lab axis is up; else `None`, and the build takes `+Z`), and the subject
//! parameters the file carries, where lab software stores them:
//!
//! | parameter | looked for (group: names, case, spaces and `_` ignored) |
//! | --- | --- |
//! | body mass (kg) | `PROCESSING`, `SUBJECT`, `SUBJECTS`: `Bodymass`, `Body_Mass`, `Mass`, `Weight` |
//! | height | the same groups: `Height` |
//! | leg length | `LLegLength`/`RLegLength`, `Left Leg`/`Right Leg`, `LeftLegLength`/`RightLegLength` |
//! | knee width | `LKneeWidth`/`RKneeWidth`, `Left Knee`/`Right Knee`, `LeftKneeWidth`/`RightKneeWidth` |
//! | ankle width | the same with `Ankle` |
//! | ASIS–trochanter distance | `LAsisTrocanterDistance` (Vicon's spelling), `LAsisTrochanterDistance`, `R…` |
//! | inter-ASIS distance | `InterAsisDistance` |
//! | marker diameter | `MarkerDiameter`, `Marker Diameter`, `SEG:MARKER_DIAMETER` |
//! | sex | `Sex`, `Gender`: `M`, `male`, `F`, `female` (numeric codes are not interpreted) |
//!
//! These parameters carry no units in the file. Vicon (Plug-in Gait, Nexus, Workstation),
//! Motek and BTS/Elite store lengths in millimetres; other writers in metres or, for the
//! height, in centimetres. A length is read as millimetres when it is larger than any
//! plausible value in metres (leg length above 2.5, a width, distance or diameter above
//! 0.5, a height above 3, or above 300 for centimetres), and the unit assumed is written
//! in [`MarkerTrajectories::notes`], which every build report repeats. A value of 0 is what
//! Vicon writes for a parameter that was never entered: lengths of 0 are left out (noted),
//! a body mass of 0 is kept, so that the build rejects it by name unless the caller gives
//! one.
//!
//! [`trial_from_c3d`] (and [`trial_from_c3d_path`]) then build the sides asked for with a
//! marker set (bundled, from a file, or guessed from the labels: [`guess_markerset`]) and
//! an optional static trial.
//!
//! ```
//! use kid3d_c3d::{C3d, Parameter, PointKind};
//! use kid3d_model::c3d::{C3dRequest, Sides, trial_from_c3d};
//! use kid3d_model::{MarkerTrajectories, Side};
//! use kid3d_model::testing::walk;
//!
//! // A C3D of the synthetic walker: its markers, in millimetres as labs store them, and a
//! // body mass in PROCESSING.
//! let w = walk(50, false);
//! let m = &w.markers;
//! let mut c3d = C3d::new(m.rate, m.n_frames())?;
//! for (k, label) in m.labels.iter().enumerate() {
//!     let xyz: Vec<[f64; 3]> = m.trajectory(k).iter().map(|p| [p.x, p.y, p.z]).collect();
//!     c3d.add_point(label, PointKind::Marker, &xyz)?;
//! }
//! c3d.parameters.set("PROCESSING", Parameter::floats("Bodymass", &[72.0]));
//! c3d.parameters.set("POINT", Parameter::string("Y_SCREEN", "+Z"));
//! let c3d = kid3d_c3d::from_bytes(&kid3d_c3d::to_bytes(&c3d)?, &Default::default())?;
//!
//! let markers = MarkerTrajectories::from_c3d(&c3d)?;
//! assert_eq!(markers.subject.body_mass, Some(72.0));
//! // the marker set is guessed from the labels (hbm2), both sides are built
//! let built = trial_from_c3d(&c3d, &C3dRequest::default())?;
//! assert_eq!(built.len(), 2);
//! assert_eq!((built[0].side, built[1].side), (Side::Right, Side::Left));
//! assert_eq!(built[0].report.marker_set, "hbm2");
//! // the knee centre of the C3D (float32 storage) is the truth to within a few micrometres
//! let knee = built[0].vector_to_lab(&built[0].centre("knee").unwrap()[10]);
//! let truth = kid3d_model::testing::LAB_FROM_ICS * w.knee.right[10];
//! assert!((knee - truth).norm() < 1e-5);
//! # let _ = Sides::Both;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::path::Path;

use nalgebra::Vector3;

use kid3d_c3d::{C3d, Parameter, PointKind};

use crate::build::{SideTrial, build_side, build_side_with_static};
use crate::error::ModelError;
use crate::input::{LabAxis, MarkerTrajectories, PerSide, Sex, Side, SubjectParameters};
use crate::markerset::{MarkerSet, guess_markerset_for};
use crate::options::Options;

pub use crate::markerset::MarkerSetGuess;

/// The groups searched for subject parameters, in order.
const SUBJECT_GROUPS: [&str; 3] = ["PROCESSING", "SUBJECT", "SUBJECTS"];

/// `name` lowercased without spaces, underscores and hyphens.
fn normalise(name: &str) -> String {
    name.chars()
        .filter(|c| !matches!(c, ' ' | '_' | '-'))
        .map(|c| c.to_ascii_lowercase())
        .collect()
}

/// The first parameter of `groups` whose normalised name is one of `names`.
fn find<'a>(c3d: &'a C3d, groups: &[&str], names: &[&str]) -> Option<(String, &'a Parameter)> {
    for g in groups {
        let Some(group) = c3d.parameters.group(g) else {
            continue;
        };
        for p in &group.parameters {
            let n = normalise(&p.name);
            if names.iter().any(|w| *w == n) {
                return Some((format!("{}:{}", group.name, p.name), p));
            }
        }
    }
    None
}

/// How a length parameter is scaled: values above `metres_below` are millimetres.
#[derive(Clone, Copy)]
enum LengthKind {
    /// Leg length: metres below 2.5.
    Leg,
    /// Widths, distances, diameters: metres below 0.5.
    Short,
    /// Height: metres below 3, centimetres below 300, else millimetres.
    Height,
}

/// A length parameter in metres, with a note saying what unit was assumed.
fn length(
    c3d: &C3d,
    groups: &[&str],
    names: &[&str],
    kind: LengthKind,
    notes: &mut Vec<String>,
) -> Option<f64> {
    let (name, p) = find(c3d, groups, names)?;
    let Some(v) = p.f64() else {
        notes.push(format!("{name} is not a number: left out"));
        return None;
    };
    if v == 0.0 {
        notes.push(format!("{name} = 0 (not entered): left out"));
        return None;
    }
    let (metres, unit) = match kind {
        LengthKind::Leg if v.abs() < 2.5 => (v, "m"),
        LengthKind::Short if v.abs() < 0.5 => (v, "m"),
        LengthKind::Height if v.abs() < 3.0 => (v, "m"),
        LengthKind::Height if v.abs() < 300.0 => (v / 100.0, "cm"),
        _ => (v / 1000.0, "mm"),
    };
    notes.push(format!("{name} = {v} read as {unit}"));
    Some(metres)
}

/// A length per side: the `L…`/`R…` spellings and `Left …`/`Right …`.
fn per_side(
    c3d: &C3d,
    what: &[&str],
    kind: LengthKind,
    notes: &mut Vec<String>,
) -> PerSide<Option<f64>> {
    let names = |short: &str, long: &str| -> Vec<String> {
        what.iter()
            .flat_map(|w| [format!("{short}{w}"), format!("{long}{w}")])
            .collect()
    };
    let get = |short: &str, long: &str, notes: &mut Vec<String>| {
        let n = names(short, long);
        let refs: Vec<&str> = n.iter().map(String::as_str).collect();
        length(c3d, &SUBJECT_GROUPS, &refs, kind, notes)
    };
    PerSide {
        right: get("r", "right", notes),
        left: get("l", "left", notes),
    }
}

fn subject_parameters(c3d: &C3d, notes: &mut Vec<String>) -> SubjectParameters {
    let body_mass = find(
        c3d,
        &SUBJECT_GROUPS,
        &["bodymass", "mass", "weight", "bodyweight"],
    )
    .and_then(|(name, p)| {
        let v = p.f64();
        match v {
            Some(v) => notes.push(format!("body mass {v} kg from {name}")),
            None => notes.push(format!("{name} is not a number: left out")),
        }
        v
    });
    let height = length(
        c3d,
        &SUBJECT_GROUPS,
        &["height", "bodyheight"],
        LengthKind::Height,
        notes,
    );
    let sex = find(c3d, &SUBJECT_GROUPS, &["sex", "gender"]).and_then(|(name, p)| {
        let Some(s) = p.string_value() else {
            notes.push(format!(
                "{name} is a numeric code ({}): not interpreted",
                p.f64().unwrap_or(f64::NAN)
            ));
            return None;
        };
        match s.trim().to_ascii_lowercase().as_str() {
            "m" | "male" | "man" | "h" | "homme" => Some(Sex::Male),
            "f" | "female" | "woman" | "w" | "femme" => Some(Sex::Female),
            _ => {
                notes.push(format!("{name} = {s:?}: not interpreted"));
                None
            }
        }
    });
    let mut diameter_groups = SUBJECT_GROUPS.to_vec();
    diameter_groups.push("SEG");
    SubjectParameters {
        body_mass,
        height,
        leg_length: per_side(c3d, &["leglength", "leg"], LengthKind::Leg, notes),
        knee_width: per_side(c3d, &["kneewidth", "knee"], LengthKind::Short, notes),
        ankle_width: per_side(c3d, &["anklewidth", "ankle"], LengthKind::Short, notes),
        asis_trochanter_distance: per_side(
            c3d,
            &["asistrocanterdistance", "asistrochanterdistance"],
            LengthKind::Short,
            notes,
        ),
        inter_asis_distance: length(
            c3d,
            &SUBJECT_GROUPS,
            &["interasisdistance", "interasis"],
            LengthKind::Short,
            notes,
        ),
        marker_diameter: length(
            c3d,
            &diameter_groups,
            &["markerdiameter"],
            LengthKind::Short,
            notes,
        ),
        sex,
    }
}

impl MarkerTrajectories {
    /// The markers of a C3D file, with its rate, vertical and subject parameters (see the
    /// [module docs](self)). Every point the file lists as a marker is kept, with its label
    /// as stored (subject prefixes included: [`MarkerTrajectories::index`] matches labels
    /// with or without them).
    ///
    /// # Errors
    /// [`ModelError::InvalidParameter`] when the point rate is not finite and positive;
    /// [`ModelError::NoUsableFrame`] when the file holds no marker point.
    pub fn from_c3d(c3d: &C3d) -> Result<MarkerTrajectories, ModelError> {
        Self::from_c3d_subject(c3d, None)
    }

    /// As [`MarkerTrajectories::from_c3d`], keeping only the markers of one subject when
    /// `subject` is given: those whose label starts with `subject:` (the prefix removed).
    ///
    /// # Errors
    /// As [`MarkerTrajectories::from_c3d`]; [`ModelError::NoUsableFrame`] also when no label
    /// carries the subject's prefix.
    pub fn from_c3d_subject(
        c3d: &C3d,
        subject: Option<&str>,
    ) -> Result<MarkerTrajectories, ModelError> {
        let n = c3d.n_points();
        let mut cols = Vec::new();
        let mut labels = Vec::new();
        for (k, l) in c3d.point_labels.iter().enumerate() {
            if c3d.point_kinds.get(k) != Some(&PointKind::Marker) {
                continue;
            }
            let label = match subject {
                None => l.clone(),
                Some(s) => match l.split_once(':') {
                    Some((p, rest)) if p.trim().eq_ignore_ascii_case(s.trim()) => {
                        rest.trim().to_string()
                    }
                    _ => continue,
                },
            };
            cols.push(k);
            labels.push(label);
        }
        if cols.is_empty() {
            return Err(ModelError::NoUsableFrame {
                what: "the C3D file's markers".into(),
                markers: match subject {
                    Some(s) => format!("no marker label with the prefix {s:?}:"),
                    None => "no point is a marker".into(),
                },
            });
        }
        let mut positions = Vec::with_capacity(c3d.n_frames * cols.len());
        for f in 0..c3d.n_frames {
            let row = &c3d.points[f * n..(f + 1) * n];
            positions.extend(cols.iter().map(|&k| Vector3::from(row[k])));
        }
        let mut notes = Vec::new();
        let vertical = match c3d
            .parameter("POINT", "Y_SCREEN")
            .and_then(Parameter::string_value)
        {
            Some(s) => match LabAxis::parse(&s) {
                Some(a) => {
                    notes.push(format!("vertical {a} from POINT:Y_SCREEN"));
                    Some(a)
                }
                None => {
                    notes.push(format!("POINT:Y_SCREEN = {s:?} is not an axis: ignored"));
                    None
                }
            },
            None => None,
        };
        let prefixes: Vec<String> = c3d
            .parameters
            .string_list("SUBJECTS", "LABEL_PREFIXES")
            .into_iter()
            .filter(|p| !p.trim().is_empty())
            .collect();
        if subject.is_none() && prefixes.len() > 1 {
            notes.push(format!(
                "the file holds several subjects ({}): labels matched without a prefix are \
                 ambiguous; choose one",
                prefixes.join(", ")
            ));
        }
        let subject_parameters = subject_parameters(c3d, &mut notes);
        let m = MarkerTrajectories {
            labels,
            positions,
            rate: c3d.point_rate,
            subject: subject_parameters,
            vertical,
            notes,
        };
        m.validate()?;
        Ok(m)
    }
}

impl MarkerTrajectories {
    /// The trajectories as a C3D file's content, the way Vicon stores them, so that
    /// [`MarkerTrajectories::from_c3d`] reads them back: the markers (stored by the writer
    /// in millimetres), the rate, `POINT:Y_SCREEN` from the vertical (with an `X_SCREEN`
    /// normal to it) and the subject parameters in `PROCESSING` (`Bodymass` in kg, lengths
    /// in mm: `Height`, `LLegLength`, `RKneeWidth`, `LAnkleWidth`, `RAsisTrocanterDistance`,
    /// `InterAsisDistance`, `MarkerDiameter`) and the sex in `SUBJECT:SEX` (`"M"`, `"F"`).
    /// Write it with `kid3d_c3d::write`; add analog channels, plates or events to it
    /// before.
    ///
    /// # Errors
    /// [`ModelError::C3d`] when the C3D writer rejects the content (a label used twice, a
    /// count too large for the format).
    pub fn to_c3d(&self) -> Result<C3d, ModelError> {
        let e = |e: kid3d_c3d::C3dError| ModelError::C3d {
            path: "(trajectories being converted)".into(),
            message: e.to_string(),
        };
        self.validate()?;
        let n = self.n_frames();
        let mut c = C3d::new(self.rate, n).map_err(e)?;
        for (k, label) in self.labels.iter().enumerate() {
            let xyz: Vec<[f64; 3]> = (0..n)
                .map(|f| {
                    let p = self.position(f, k);
                    [p.x, p.y, p.z]
                })
                .collect();
            c.add_point(label, PointKind::Marker, &xyz).map_err(e)?;
        }
        if let Some(v) = self.vertical {
            let screen_x = LabAxis {
                index: if v.index == 0 { 1 } else { 0 },
                sign: 1,
            };
            c.parameters.set(
                "POINT",
                Parameter::string("X_SCREEN", &screen_x.to_string()),
            );
            c.parameters
                .set("POINT", Parameter::string("Y_SCREEN", &v.to_string()));
        }
        let s = &self.subject;
        let mut put = |name: &str, v: Option<f64>, scale: f64| {
            if let Some(v) = v {
                c.parameters
                    .set("PROCESSING", Parameter::floats(name, &[(v * scale) as f32]));
            }
        };
        put("Bodymass", s.body_mass, 1.0);
        put("Height", s.height, 1000.0);
        for (side, p) in [(Side::Left, "L"), (Side::Right, "R")] {
            put(&format!("{p}LegLength"), s.leg_length.get(side), 1000.0);
            put(&format!("{p}KneeWidth"), s.knee_width.get(side), 1000.0);
            put(&format!("{p}AnkleWidth"), s.ankle_width.get(side), 1000.0);
            put(
                &format!("{p}AsisTrocanterDistance"),
                s.asis_trochanter_distance.get(side),
                1000.0,
            );
        }
        put("InterAsisDistance", s.inter_asis_distance, 1000.0);
        put("MarkerDiameter", s.marker_diameter, 1000.0);
        if let Some(sex) = s.sex {
            let v = if sex == Sex::Male { "M" } else { "F" };
            c.parameters.set("SUBJECT", Parameter::string("SEX", v));
        }
        Ok(c)
    }
}

/// Which sides to build.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Sides {
    /// The right side only.
    Right,
    /// The left side only.
    Left,
    /// Both, right first (the default).
    #[default]
    Both,
}

impl Sides {
    /// The sides, right first.
    pub fn list(self) -> &'static [Side] {
        match self {
            Sides::Right => &[Side::Right],
            Sides::Left => &[Side::Left],
            Sides::Both => &[Side::Right, Side::Left],
        }
    }

    /// Parses `"right"`, `"left"`, `"both"` (or `r`, `l`, `b`; case-insensitive).
    pub fn parse(s: &str) -> Option<Sides> {
        match s.trim().to_ascii_lowercase().as_str() {
            "right" | "r" => Some(Sides::Right),
            "left" | "l" => Some(Sides::Left),
            "both" | "b" => Some(Sides::Both),
            _ => None,
        }
    }
}

impl From<Side> for Sides {
    fn from(s: Side) -> Sides {
        match s {
            Side::Right => Sides::Right,
            Side::Left => Sides::Left,
        }
    }
}

/// The marker set a C3D trial is built with.
#[derive(Clone, Debug, Default, PartialEq)]
pub enum MarkerSetChoice {
    /// Guessed from the file's labels ([`guess_markerset`]; the default).
    #[default]
    Guess,
    /// A bundled name or a TOML file ([`MarkerSet::named_or_file`]).
    Named(String),
    /// A set already read.
    Set(Box<MarkerSet>),
}

/// What [`trial_from_c3d`] builds, with what: a builder with documented defaults (both
/// sides, the marker set guessed, no static trial, [`Options::default`], every subject).
///
/// ```
/// use kid3d_model::c3d::{C3dRequest, Sides};
/// use kid3d_model::{HipMethod, centres::HipRegression};
/// let r = C3dRequest::default()
///     .markerset("plug-in-gait")
///     .sides(Sides::Left)
///     .options(kid3d_model::Options::default().body_mass(70.0).hip(HipMethod::Regression(HipRegression::Davis)));
/// assert_eq!(r.sides, Sides::Left);
/// ```
#[derive(Clone, Debug, Default, PartialEq)]
pub struct C3dRequest {
    /// The marker set.
    pub markerset: MarkerSetChoice,
    /// The sides built.
    pub sides: Sides,
    /// A static trial for calibration (its markers, see [`C3dRequest::static_c3d`]).
    pub static_trial: Option<MarkerTrajectories>,
    /// Joint-centre methods, mass, sex, axes (values given here take precedence over the
    /// file's subject parameters).
    pub options: Options,
    /// Keep only the markers of this subject (labels `subject:…`).
    pub subject: Option<String>,
}

impl C3dRequest {
    /// Uses the bundled set or TOML file `name_or_path`.
    pub fn markerset(mut self, name_or_path: &str) -> Self {
        self.markerset = MarkerSetChoice::Named(name_or_path.into());
        self
    }

    /// Uses the set `set`.
    pub fn markerset_of(mut self, set: MarkerSet) -> Self {
        self.markerset = MarkerSetChoice::Set(Box::new(set));
        self
    }

    /// Builds `sides`.
    pub fn sides(mut self, sides: impl Into<Sides>) -> Self {
        self.sides = sides.into();
        self
    }

    /// Sets the build options.
    pub fn options(mut self, options: Options) -> Self {
        self.options = options;
        self
    }

    /// Keeps the markers of `subject` only.
    pub fn subject(mut self, subject: &str) -> Self {
        self.subject = Some(subject.into());
        self
    }

    /// Calibrates with the static trial `c3d`.
    ///
    /// # Errors
    /// As [`MarkerTrajectories::from_c3d_subject`] for the static file.
    pub fn static_c3d(mut self, c3d: &C3d) -> Result<Self, ModelError> {
        self.static_trial = Some(MarkerTrajectories::from_c3d_subject(
            c3d,
            self.subject.as_deref(),
        )?);
        Ok(self)
    }

    /// Calibrates with the static trial in the C3D file `path`.
    ///
    /// # Errors
    /// [`ModelError::C3d`] when it cannot be read; as [`C3dRequest::static_c3d`].
    pub fn static_path(self, path: impl AsRef<Path>) -> Result<Self, ModelError> {
        let c3d = read(path.as_ref())?;
        self.static_c3d(&c3d)
    }
}

fn read(path: &Path) -> Result<C3d, ModelError> {
    kid3d_c3d::read(path).map_err(|e| ModelError::C3d {
        path: path.display().to_string(),
        message: e.to_string(),
    })
}

/// The bundled marker set whose labels a trial holds (see [`MarkerSetGuess`]): a set
/// every one of whose labels for a side (the pelvis's on both sides) the trial has; sets
/// complete on both sides before sets complete on one (a trial of one leg), and among
/// those the one that names the most points (the treadmill trial of `../shared/c3d` holds
/// the `hbm2` markers and the Plug-in Gait markers Nexus derived from them: `hbm2`, with
/// its medial markers, wins). The guess reads labels only, no position.
///
/// # Errors
/// [`ModelError::NoMarkerSetMatches`] naming, for the closest set, the labels the trial
/// lacks.
pub fn guess_markerset(trial: &MarkerTrajectories) -> Result<MarkerSetGuess, ModelError> {
    guess_markerset_for(trial)
}

/// Builds the sides `request` asks for from a C3D file's markers: the right side first.
///
/// The marker set is the one asked for, or the guess from the labels (said in the report's
/// notes); the body mass, leg lengths, knee and ankle widths and marker diameter come from
/// the options, else from the file (see the [module docs](self)); the vertical from the
/// options, else `POINT:Y_SCREEN`, else `+Z`. Segment 0 (the force plate) is zero, to be
/// filled by the forces.
///
/// # Errors
/// As [`MarkerTrajectories::from_c3d_subject`], [`guess_markerset`],
/// [`MarkerSet::named_or_file`], and [`crate::build_side`] /
/// [`crate::build_side_with_static`] for each side (a missing label, a missing or invalid
/// body mass, degenerate markers …).
pub fn trial_from_c3d(c3d: &C3d, request: &C3dRequest) -> Result<Vec<SideTrial>, ModelError> {
    let motion = MarkerTrajectories::from_c3d_subject(c3d, request.subject.as_deref())?;
    build_request(&motion, request)
}

/// As [`trial_from_c3d`], reading the C3D file `path` first.
///
/// # Errors
/// [`ModelError::C3d`] when the file cannot be read; as [`trial_from_c3d`].
pub fn trial_from_c3d_path(
    path: impl AsRef<Path>,
    request: &C3dRequest,
) -> Result<Vec<SideTrial>, ModelError> {
    let c3d = read(path.as_ref())?;
    trial_from_c3d(&c3d, request)
}

/// Builds the sides of `request` from trajectories already converted.
///
/// # Errors
/// As [`trial_from_c3d`].
pub fn build_request(
    motion: &MarkerTrajectories,
    request: &C3dRequest,
) -> Result<Vec<SideTrial>, ModelError> {
    let (set, guess_note) = match &request.markerset {
        MarkerSetChoice::Guess => {
            let g = guess_markerset(motion)?;
            let note = g.describe();
            (MarkerSet::bundled(&g.name)?, Some(note))
        }
        MarkerSetChoice::Named(n) => (MarkerSet::named_or_file(n)?, None),
        MarkerSetChoice::Set(s) => ((**s).clone(), None),
    };
    let one = |side: Side| -> Result<SideTrial, ModelError> {
        let mut built = match &request.static_trial {
            Some(st) => build_side_with_static(motion, st, &set, side, &request.options),
            None => build_side(motion, &set, side, &request.options),
        }?;
        if let Some(n) = &guess_note {
            built.report.notes.insert(0, n.clone());
        }
        Ok(built)
    };
    match request.sides.list() {
        [a, b] => {
            let (x, y) = rayon::join(|| one(*a), || one(*b));
            Ok(vec![x?, y?])
        }
        sides => sides.iter().map(|&s| one(s)).collect(),
    }
}
