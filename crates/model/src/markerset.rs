//! Marker sets as data: which of a file's labels stands for which anatomical point, per side,
//! and what stands in for a point the set does not have.
//!
//! A marker set is a TOML file (read with serde). Labels are templates in which `{side}` is
//! replaced by the set's `right` or `left` prefix; a point may list several spellings (the
//! first the trial has is used). Every key is checked: an unknown one is an error naming it.
//!
//! ```toml
//! name = "my-lab"
//! description = "lateral and medial markers"
//! limb = "lower"            # or "upper"
//! right = "R"
//! left = "L"
//!
//! [points]                  # anatomical point = label template(s)
//! calcaneus = "{side}HEE"
//! second_metatarsal_head = ["{side}MT2", "{side}TOE"]
//! fifth_metatarsal_head = "{side}MT5"
//! lateral_malleolus = "{side}LM"
//! medial_malleolus = "{side}MM"
//! lateral_epicondyle = "{side}LEK"
//! medial_epicondyle = "{side}MEK"
//! asis = "{side}ASIS"       # pelvis points are looked up on both sides
//! psis = "{side}PSIS"
//!
//! [substitutes]             # a point the set lacks = the point standing in for it
//! first_metatarsal_head = "second_metatarsal_head"
//!
//! [segments]                # markers attached to each segment of the Trial (default: its points)
//! thigh = ["{side}LTHI", "{side}LEK", "{side}MEK"]
//!
//! [clusters]                # tracking markers for static calibration (3 or more per segment);
//! shank = ["{side}LSHA", "{side}LM", "@knee_centre"]   # "@…" = a computed joint centre
//! ```
//!
//! Bundled sets ([`MarkerSet::bundled`], [`BUNDLED`]): `hbm2` (Motek's Human Body Model 2,
//! medial and lateral knee and ankle markers), `plug-in-gait` (Vicon Plug-in Gait lower body,
//! lateral markers only), `toolbox-gait` and `toolbox-wheelchair` (the markers of the
//! toolbox's example datasets, `Segment(i).rM`).
//!
//! ```
//! use kid3d_model::{Landmark, MarkerSet};
//! let set = MarkerSet::bundled("hbm2")?;
//! assert_eq!(set.label_templates(Landmark::Calcaneus), ["{side}HEE"]);
//! assert_eq!(set.substitute(Landmark::FirstMetatarsalHead), Some(Landmark::SecondMetatarsalHead));
//! assert!(MarkerSet::from_toml_str("name = 1", "inline").is_err());
//! # Ok::<(), kid3d_model::ModelError>(())
//! ```

use std::collections::BTreeMap;
use std::fmt;
use std::path::Path;

use serde::Deserialize;

use crate::error::ModelError;
use crate::input::{MarkerTrajectories, Side};

/// The anatomical points a construction table can use.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Deserialize)]
#[serde(rename_all = "snake_case")]
#[repr(u8)]
pub enum Landmark {
    /// Calcaneus (heel).
    Calcaneus,
    /// Head of the 1st metatarsal.
    FirstMetatarsalHead,
    /// Head of the 2nd metatarsal (Plug-in Gait's toe marker).
    SecondMetatarsalHead,
    /// Head of the 5th metatarsal.
    FifthMetatarsalHead,
    /// Fibula head.
    FibulaHead,
    /// Tibial tuberosity.
    TibialTuberosity,
    /// Lateral malleolus.
    LateralMalleolus,
    /// Medial malleolus.
    MedialMalleolus,
    /// Lateral femoral (or humeral) epicondyle.
    LateralEpicondyle,
    /// Medial femoral (or humeral) epicondyle.
    MedialEpicondyle,
    /// Greater trochanter.
    GreaterTrochanter,
    /// Anterior superior iliac spine (looked up on both sides).
    Asis,
    /// Posterior superior iliac spine (looked up on both sides).
    Psis,
    /// Sacrum (stands in for the middle of the PSIS).
    Sacrum,
    /// A lateral thigh marker (Plug-in Gait `THI`), used by the knee chord construction.
    ThighWand,
    /// A lateral shank marker (Plug-in Gait `TIB`), used by the ankle chord construction.
    ShankWand,
    /// Head of the 2nd metacarpal.
    SecondMetacarpalHead,
    /// Head of the 5th metacarpal.
    FifthMetacarpalHead,
    /// Radial styloid.
    RadialStyloid,
    /// Ulnar styloid.
    UlnarStyloid,
    /// Greater tubercle of the humerus.
    GreaterTubercle,
    /// Acromion (for the shoulder regression).
    Acromion,
    /// 7th cervical vertebra.
    C7,
    /// Incisura jugularis (suprasternal notch).
    IncisuraJugularis,
    /// Processus xiphoideus.
    Xiphoid,
    /// 8th thoracic vertebra.
    T8,
    /// A shoulder joint centre the lab software exported as a point.
    ShoulderCentre,
}

impl Landmark {
    /// Every landmark, in declaration order.
    pub const ALL: [Landmark; 27] = [
        Landmark::Calcaneus,
        Landmark::FirstMetatarsalHead,
        Landmark::SecondMetatarsalHead,
        Landmark::FifthMetatarsalHead,
        Landmark::FibulaHead,
        Landmark::TibialTuberosity,
        Landmark::LateralMalleolus,
        Landmark::MedialMalleolus,
        Landmark::LateralEpicondyle,
        Landmark::MedialEpicondyle,
        Landmark::GreaterTrochanter,
        Landmark::Asis,
        Landmark::Psis,
        Landmark::Sacrum,
        Landmark::ThighWand,
        Landmark::ShankWand,
        Landmark::SecondMetacarpalHead,
        Landmark::FifthMetacarpalHead,
        Landmark::RadialStyloid,
        Landmark::UlnarStyloid,
        Landmark::GreaterTubercle,
        Landmark::Acromion,
        Landmark::C7,
        Landmark::IncisuraJugularis,
        Landmark::Xiphoid,
        Landmark::T8,
        Landmark::ShoulderCentre,
    ];

    /// Number of landmarks.
    pub const COUNT: usize = Self::ALL.len();

    /// The snake-case name used in marker-set files.
    pub fn name(self) -> &'static str {
        match self {
            Landmark::Calcaneus => "calcaneus",
            Landmark::FirstMetatarsalHead => "first_metatarsal_head",
            Landmark::SecondMetatarsalHead => "second_metatarsal_head",
            Landmark::FifthMetatarsalHead => "fifth_metatarsal_head",
            Landmark::FibulaHead => "fibula_head",
            Landmark::TibialTuberosity => "tibial_tuberosity",
            Landmark::LateralMalleolus => "lateral_malleolus",
            Landmark::MedialMalleolus => "medial_malleolus",
            Landmark::LateralEpicondyle => "lateral_epicondyle",
            Landmark::MedialEpicondyle => "medial_epicondyle",
            Landmark::GreaterTrochanter => "greater_trochanter",
            Landmark::Asis => "asis",
            Landmark::Psis => "psis",
            Landmark::Sacrum => "sacrum",
            Landmark::ThighWand => "thigh_wand",
            Landmark::ShankWand => "shank_wand",
            Landmark::SecondMetacarpalHead => "second_metacarpal_head",
            Landmark::FifthMetacarpalHead => "fifth_metacarpal_head",
            Landmark::RadialStyloid => "radial_styloid",
            Landmark::UlnarStyloid => "ulnar_styloid",
            Landmark::GreaterTubercle => "greater_tubercle",
            Landmark::Acromion => "acromion",
            Landmark::C7 => "c7",
            Landmark::IncisuraJugularis => "incisura_jugularis",
            Landmark::Xiphoid => "xiphoid",
            Landmark::T8 => "t8",
            Landmark::ShoulderCentre => "shoulder_centre",
        }
    }

    /// Whether the point is looked up on both sides (the pelvis' spines, the acromion).
    pub fn bilateral(self) -> bool {
        matches!(self, Landmark::Asis | Landmark::Psis | Landmark::Acromion)
    }
}

impl fmt::Display for Landmark {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The limb a marker set builds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Limb {
    /// Foot, shank, thigh, pelvis.
    Lower,
    /// Hand, forearm, arm, thorax.
    Upper,
}

/// One or several spellings of a label.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(untagged)]
enum Labels {
    One(String),
    Many(Vec<String>),
}

impl Labels {
    fn templates(&self) -> Vec<String> {
        match self {
            Labels::One(s) => vec![s.clone()],
            Labels::Many(v) => v.clone(),
        }
    }
}

/// The segments of a limb, as named in marker-set files.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct SegmentLists {
    foot: Option<Vec<String>>,
    shank: Option<Vec<String>>,
    thigh: Option<Vec<String>>,
    pelvis: Option<Vec<String>>,
    hand: Option<Vec<String>>,
    forearm: Option<Vec<String>>,
    arm: Option<Vec<String>>,
    thorax: Option<Vec<String>>,
}

impl SegmentLists {
    fn get(&self, i: usize, limb: Limb) -> Option<&Vec<String>> {
        match (limb, i) {
            (Limb::Lower, 1) => self.foot.as_ref(),
            (Limb::Lower, 2) => self.shank.as_ref(),
            (Limb::Lower, 3) => self.thigh.as_ref(),
            (Limb::Lower, 4) => self.pelvis.as_ref(),
            (Limb::Upper, 1) => self.hand.as_ref(),
            (Limb::Upper, 2) => self.forearm.as_ref(),
            (Limb::Upper, 3) => self.arm.as_ref(),
            (Limb::Upper, 4) => self.thorax.as_ref(),
            _ => None,
        }
    }

    fn wrong_limb(&self, limb: Limb) -> Option<&'static str> {
        let lower = [
            ("foot", &self.foot),
            ("shank", &self.shank),
            ("thigh", &self.thigh),
            ("pelvis", &self.pelvis),
        ];
        let upper = [
            ("hand", &self.hand),
            ("forearm", &self.forearm),
            ("arm", &self.arm),
            ("thorax", &self.thorax),
        ];
        let other = if limb == Limb::Lower { upper } else { lower };
        other.iter().find(|(_, v)| v.is_some()).map(|(n, _)| *n)
    }
}

#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct MarkerSetFile {
    name: String,
    #[serde(default)]
    description: String,
    limb: Limb,
    #[serde(default = "default_right")]
    right: String,
    #[serde(default = "default_left")]
    left: String,
    points: BTreeMap<Landmark, Labels>,
    #[serde(default)]
    substitutes: BTreeMap<Landmark, Landmark>,
    #[serde(default)]
    segments: SegmentLists,
    #[serde(default)]
    clusters: SegmentLists,
}

fn default_right() -> String {
    "R".into()
}

fn default_left() -> String {
    "L".into()
}

/// A computed point that a calibration cluster may use as a tracking point.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ComputedPoint {
    /// The hip (lower limb) or shoulder (upper limb) joint centre.
    ProximalCentre,
    /// The knee or elbow joint centre.
    MiddleCentre,
    /// The ankle or wrist joint centre.
    DistalCentre,
}

/// An entry of a cluster: a marker label or a computed joint centre.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ClusterEntry {
    /// A marker label template.
    Label(String),
    /// A computed joint centre (`@hip_centre`, `@knee_centre`, `@ankle_centre`, and the upper
    /// limb's `@shoulder_centre`, `@elbow_centre`, `@wrist_centre`).
    Computed(ComputedPoint),
}

/// A marker set (see the [module docs](self) for the file format).
#[derive(Clone, Debug, PartialEq)]
pub struct MarkerSet {
    file: MarkerSetFile,
}

/// The bundled marker sets: `(name, TOML text)`.
pub const BUNDLED: [(&str, &str); 4] = [
    ("hbm2", include_str!("../markersets/hbm2.toml")),
    (
        "plug-in-gait",
        include_str!("../markersets/plug-in-gait.toml"),
    ),
    (
        "toolbox-gait",
        include_str!("../markersets/toolbox-gait.toml"),
    ),
    (
        "toolbox-wheelchair",
        include_str!("../markersets/toolbox-wheelchair.toml"),
    ),
];

impl MarkerSet {
    /// Parses a marker set from TOML text; `source` names it in errors.
    ///
    /// # Errors
    /// [`ModelError::MarkerSetParse`] (with the parser's line and column) when the text is
    /// not valid TOML or does not match the schema (unknown keys included);
    /// [`ModelError::MarkerSetInvalid`] when it parses but is inconsistent (a segment of the
    /// other limb, a substitute that substitutes itself, an empty label, a cluster entry
    /// `@…` that is not a joint centre).
    pub fn from_toml_str(text: &str, source: &str) -> Result<Self, ModelError> {
        let file: MarkerSetFile = toml::from_str(text).map_err(|e| ModelError::MarkerSetParse {
            source_name: source.into(),
            message: e.to_string().trim_end().to_string(),
        })?;
        let set = Self { file };
        set.check()?;
        Ok(set)
    }

    /// Reads a marker-set file.
    ///
    /// # Errors
    /// [`ModelError::Io`] when it cannot be read; otherwise as
    /// [`MarkerSet::from_toml_str`].
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self, ModelError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| ModelError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        Self::from_toml_str(&text, &path.display().to_string())
    }

    /// A bundled marker set by name (see [`BUNDLED`]).
    ///
    /// # Errors
    /// [`ModelError::UnknownMarkerSet`] listing the bundled names.
    pub fn bundled(name: &str) -> Result<Self, ModelError> {
        let Some((n, text)) = BUNDLED.iter().find(|(n, _)| n.eq_ignore_ascii_case(name)) else {
            return Err(ModelError::UnknownMarkerSet {
                name: name.into(),
                available: bundled_names().join(", "),
            });
        };
        Self::from_toml_str(text, &format!("bundled marker set {n}"))
    }

    /// A bundled name, else a file path.
    ///
    /// # Errors
    /// As [`MarkerSet::bundled`] or [`MarkerSet::from_file`]: a name that is neither bundled
    /// nor an existing file gives [`ModelError::UnknownMarkerSet`].
    pub fn named_or_file(name_or_path: &str) -> Result<Self, ModelError> {
        if BUNDLED
            .iter()
            .any(|(n, _)| n.eq_ignore_ascii_case(name_or_path))
        {
            return Self::bundled(name_or_path);
        }
        if Path::new(name_or_path).is_file() {
            return Self::from_file(name_or_path);
        }
        Self::bundled(name_or_path)
    }

    fn check(&self) -> Result<(), ModelError> {
        let invalid = |reason: String| ModelError::MarkerSetInvalid {
            set: self.file.name.clone(),
            reason,
        };
        for (lm, labels) in &self.file.points {
            let t = labels.templates();
            if t.is_empty() || t.iter().any(|s| s.trim().is_empty()) {
                return Err(invalid(format!("point {lm} has an empty label")));
            }
        }
        for (a, b) in &self.file.substitutes {
            if a == b {
                return Err(invalid(format!("point {a} substitutes itself")));
            }
        }
        for lists in [&self.file.segments, &self.file.clusters] {
            if let Some(seg) = lists.wrong_limb(self.file.limb) {
                return Err(invalid(format!(
                    "segment {seg} does not belong to a {:?} limb set",
                    self.file.limb
                )));
            }
        }
        for i in 1..=4 {
            if let Some(c) = self.file.clusters.get(i, self.file.limb) {
                for e in c {
                    parse_cluster_entry(e, self.file.limb).map_err(|r| invalid(r.to_string()))?;
                }
                if c.len() < 3 {
                    return Err(invalid(format!(
                        "the {} cluster has {} entries; a technical frame needs 3 or more",
                        segment_name(self.file.limb, i),
                        c.len()
                    )));
                }
            }
        }
        Ok(())
    }

    /// The set's name.
    pub fn name(&self) -> &str {
        &self.file.name
    }

    /// The set's description.
    pub fn description(&self) -> &str {
        &self.file.description
    }

    /// The limb it builds.
    pub fn limb(&self) -> Limb {
        self.file.limb
    }

    /// The label prefix of `side` (replaces `{side}`).
    pub fn prefix(&self, side: Side) -> &str {
        match side {
            Side::Right => &self.file.right,
            Side::Left => &self.file.left,
        }
    }

    /// The label templates of `lm` (empty when the set does not have it).
    pub fn label_templates(&self, lm: Landmark) -> Vec<String> {
        self.file
            .points
            .get(&lm)
            .map(Labels::templates)
            .unwrap_or_default()
    }

    /// Whether the set names `lm` itself (not through a substitute).
    pub fn has(&self, lm: Landmark) -> bool {
        self.file.points.contains_key(&lm)
    }

    /// The point that stands in for `lm`, if the set says.
    pub fn substitute(&self, lm: Landmark) -> Option<Landmark> {
        self.file.substitutes.get(&lm).copied()
    }

    /// `template` with `{side}` replaced by the prefix of `side`.
    pub fn label(&self, template: &str, side: Side) -> String {
        template.replace("{side}", self.prefix(side))
    }

    /// The marker label templates attached to segment `i` (1–4), if the set lists them.
    pub fn segment_markers(&self, i: usize) -> Option<&[String]> {
        self.file.segments.get(i, self.file.limb).map(Vec::as_slice)
    }

    /// The calibration cluster of segment `i` (1–4), if the set has one.
    pub fn cluster(&self, i: usize) -> Option<Vec<ClusterEntry>> {
        self.file.clusters.get(i, self.file.limb).map(|c| {
            c.iter()
                .map(|e| parse_cluster_entry(e, self.file.limb).expect("checked at parse time"))
                .collect()
        })
    }

    /// Resolves the set against a trial's labels for one side.
    ///
    /// # Errors
    /// [`ModelError::NoMarkersForSide`] when none of the side's labels exist;
    /// [`ModelError::MissingLabel`] naming the first point whose labels all are absent.
    pub fn resolve(
        &self,
        trial: &MarkerTrajectories,
        side: Side,
    ) -> Result<ResolvedSet, ModelError> {
        self.resolve_with(trial, side, false)
    }

    /// As [`MarkerSet::resolve`]; with `lenient`, points and segment markers whose labels the
    /// trial lacks are left out instead of being an error (a motion trial whose anatomical
    /// markers were removed after a static trial). Cluster markers are always required.
    ///
    /// # Errors
    /// As [`MarkerSet::resolve`].
    pub fn resolve_with(
        &self,
        trial: &MarkerTrajectories,
        side: Side,
        lenient: bool,
    ) -> Result<ResolvedSet, ModelError> {
        let find = |templates: &[String], s: Side| {
            templates
                .iter()
                .find_map(|t| trial.index(&self.label(t, s)))
        };
        let sided: Vec<(Landmark, Vec<String>)> = self
            .file
            .points
            .iter()
            .map(|(lm, l)| (*lm, l.templates()))
            .filter(|(lm, t)| !lm.bilateral() && t.iter().any(|s| s.contains("{side}")))
            .collect();
        let ambiguous = |label: String| -> Option<ModelError> {
            let m = trial.prefixed_matches(&label);
            (m.len() > 1).then(|| ModelError::AmbiguousLabel {
                set: self.file.name.clone(),
                candidates: m.join(", "),
                label,
            })
        };
        if !sided.is_empty() && !sided.iter().any(|(_, t)| find(t, side).is_some()) {
            if let Some(e) = sided
                .iter()
                .find_map(|(_, t)| ambiguous(self.label(&t[0], side)))
            {
                return Err(e);
            }
            return Err(ModelError::NoMarkersForSide {
                set: self.file.name.clone(),
                side,
            });
        }
        let mut ipsi = [None; Landmark::COUNT];
        let mut contra = [None; Landmark::COUNT];
        let mut labels = vec![String::new(); Landmark::COUNT];
        for (lm, l) in &self.file.points {
            let t = l.templates();
            let Some(k) = find(&t, side) else {
                if lenient {
                    continue;
                }
                if let Some(e) = ambiguous(self.label(&t[0], side)) {
                    return Err(e);
                }
                return Err(ModelError::MissingLabel {
                    set: self.file.name.clone(),
                    label: self.label(&t[0], side),
                    point: lm.to_string(),
                    side,
                });
            };
            ipsi[*lm as usize] = Some(k);
            labels[*lm as usize] = trial.labels[k].clone();
            if lm.bilateral() && t.iter().any(|s| s.contains("{side}")) {
                let other = side.other();
                let Some(k) = find(&t, other) else {
                    if lenient {
                        ipsi[*lm as usize] = None;
                        continue;
                    }
                    return Err(ModelError::MissingLabel {
                        set: self.file.name.clone(),
                        label: self.label(&t[0], other),
                        point: lm.to_string(),
                        side: other,
                    });
                };
                contra[*lm as usize] = Some(k);
            }
        }
        let mut substituted = Vec::new();
        for (lm, by) in &self.file.substitutes {
            if ipsi[*lm as usize].is_none()
                && let Some(k) = ipsi[*by as usize]
            {
                ipsi[*lm as usize] = Some(k);
                contra[*lm as usize] = contra[*by as usize];
                labels[*lm as usize] = trial.labels[k].clone();
                substituted.push((*lm, *by));
            }
        }
        let resolve_list = |templates: &[String], what: &str| -> Result<Vec<usize>, ModelError> {
            templates
                .iter()
                .map(|t| {
                    let l = self.label(t, side);
                    trial.index(&l).ok_or_else(|| ModelError::MissingLabel {
                        set: self.file.name.clone(),
                        label: l,
                        point: what.into(),
                        side,
                    })
                })
                .collect()
        };
        let mut segment_markers: [Option<Vec<usize>>; 4] = Default::default();
        let mut clusters: [Option<Vec<ResolvedEntry>>; 4] = Default::default();
        for i in 1..=4 {
            let name = segment_name(self.file.limb, i);
            if let Some(list) = self.file.segments.get(i, self.file.limb) {
                segment_markers[i - 1] = Some(if lenient {
                    list.iter()
                        .filter_map(|t| trial.index(&self.label(t, side)))
                        .collect()
                } else {
                    resolve_list(list, &format!("a marker of the {name}"))?
                });
            }
            if let Some(c) = self.cluster(i) {
                let mut v = Vec::with_capacity(c.len());
                for e in c {
                    v.push(match e {
                        ClusterEntry::Computed(p) => ResolvedEntry::Computed(p),
                        ClusterEntry::Label(t) => ResolvedEntry::Marker(
                            resolve_list(&[t], &format!("a {name} cluster marker"))?[0],
                        ),
                    });
                }
                clusters[i - 1] = Some(v);
            }
        }
        Ok(ResolvedSet {
            side,
            ipsi,
            contra,
            labels,
            substituted,
            segment_markers,
            clusters,
        })
    }
}

/// What [`crate::c3d::guess_markerset`] found: the bundled set chosen and how every
/// bundled set fared against the trial's labels.
#[derive(Clone, Debug, PartialEq)]
pub struct MarkerSetGuess {
    /// The bundled set chosen.
    pub name: String,
    /// Every bundled set: `(name, labels found, labels needed)`, both sides counted, in
    /// the order of [`BUNDLED`].
    pub scores: Vec<(String, usize, usize)>,
    /// The sides of the chosen set whose labels are all in the trial (right first): both,
    /// or one for a trial of one leg.
    pub complete_sides: Vec<Side>,
}

impl MarkerSetGuess {
    /// A one-line account: `"marker set guessed from the labels: hbm2 (44 of 44 labels;
    /// also complete: plug-in-gait)"`.
    pub fn describe(&self) -> String {
        let (found, needed) = self
            .scores
            .iter()
            .find(|s| s.0 == self.name)
            .map_or((0, 0), |s| (s.1, s.2));
        let others: Vec<&str> = self
            .scores
            .iter()
            .filter(|s| s.0 != self.name && s.1 == s.2)
            .map(|s| s.0.as_str())
            .collect();
        let also = if others.is_empty() {
            String::new()
        } else {
            format!("; also complete: {}", others.join(", "))
        };
        let one = match self.complete_sides.as_slice() {
            [s] => format!("; the {s} side only"),
            _ => String::new(),
        };
        format!(
            "marker set guessed from the labels: {} ({found} of {needed} labels{one}{also})",
            self.name
        )
    }
}

impl MarkerSet {
    /// The labels a build of `side` reads, each with its alternative spellings: the points
    /// (bilateral ones on both sides), the segment lists and the clusters. A point that has
    /// a substitute the trial may use instead is not listed.
    fn needed_labels(&self, side: Side) -> Vec<Vec<String>> {
        let mut out: Vec<Vec<String>> = Vec::new();
        let mut push = |v: Vec<String>| {
            if !out.contains(&v) {
                out.push(v);
            }
        };
        for (lm, l) in &self.file.points {
            let t = l.templates();
            push(t.iter().map(|x| self.label(x, side)).collect());
            if lm.bilateral() && t.iter().any(|x| x.contains("{side}")) {
                push(t.iter().map(|x| self.label(x, side.other())).collect());
            }
        }
        for lists in [&self.file.segments, &self.file.clusters] {
            for i in 1..=4 {
                for t in lists.get(i, self.file.limb).into_iter().flatten() {
                    if !t.starts_with('@') {
                        push(vec![self.label(t, side)]);
                    }
                }
            }
        }
        out
    }
}

/// See [`crate::c3d::guess_markerset`].
pub(crate) fn guess_markerset_for(
    trial: &MarkerTrajectories,
) -> Result<MarkerSetGuess, ModelError> {
    let mut scores = Vec::with_capacity(BUNDLED.len());
    // (index, complete sides, number of points) of a set complete on at least one side
    let mut best: Option<(usize, Vec<Side>, usize)> = None;
    let mut closest: Option<(usize, f64, Vec<String>)> = None;
    for (i, (name, _)) in BUNDLED.iter().enumerate() {
        let set = MarkerSet::bundled(name)?;
        let (mut found, mut needed, mut missing) = (0, 0, Vec::new());
        let mut complete = Vec::new();
        for side in [Side::Right, Side::Left] {
            let mut side_complete = true;
            for alts in set.needed_labels(side) {
                needed += 1;
                if alts.iter().any(|l| trial.index(l).is_some()) {
                    found += 1;
                } else {
                    side_complete = false;
                    if !missing.contains(&alts[0]) {
                        missing.push(alts[0].clone());
                    }
                }
            }
            if side_complete {
                complete.push(side);
            }
        }
        scores.push((name.to_string(), found, needed));
        if !complete.is_empty() {
            // both sides before one, then the set naming the most points
            let points = set.file.points.len();
            let rank = (complete.len(), points);
            if best.as_ref().is_none_or(|(_, c, p)| rank > (c.len(), *p)) {
                best = Some((i, complete, points));
            }
        } else {
            let frac = found as f64 / needed.max(1) as f64;
            if closest.as_ref().is_none_or(|(_, f, _)| frac > *f) {
                closest = Some((i, frac, missing));
            }
        }
    }
    match best {
        Some((i, complete_sides, _)) => Ok(MarkerSetGuess {
            name: BUNDLED[i].0.to_string(),
            scores,
            complete_sides,
        }),
        None => {
            let (i, _, missing) = closest.expect("at least one bundled set");
            let (found, needed) = (scores[i].1, scores[i].2);
            Err(ModelError::NoMarkerSetMatches {
                closest: BUNDLED[i].0.to_string(),
                found,
                needed,
                missing: missing.into_iter().take(12).collect::<Vec<_>>().join(", "),
            })
        }
    }
}

/// The names of the bundled marker sets.
pub fn bundled_names() -> Vec<&'static str> {
    BUNDLED.iter().map(|(n, _)| *n).collect()
}

/// Name of segment `i` (1–4) of a limb.
pub fn segment_name(limb: Limb, i: usize) -> &'static str {
    match (limb, i) {
        (_, 0) => "force plate",
        (Limb::Lower, 1) => "foot",
        (Limb::Lower, 2) => "shank",
        (Limb::Lower, 3) => "thigh",
        (Limb::Lower, 4) => "pelvis",
        (Limb::Upper, 1) => "hand",
        (Limb::Upper, 2) => "forearm",
        (Limb::Upper, 3) => "arm",
        (Limb::Upper, 4) => "thorax",
        _ => "segment",
    }
}

fn parse_cluster_entry(e: &str, limb: Limb) -> Result<ClusterEntry, &'static str> {
    let Some(name) = e.strip_prefix('@') else {
        return Ok(ClusterEntry::Label(e.to_string()));
    };
    let p = match (limb, name) {
        (Limb::Lower, "hip_centre") | (Limb::Upper, "shoulder_centre") => {
            ComputedPoint::ProximalCentre
        }
        (Limb::Lower, "knee_centre") | (Limb::Upper, "elbow_centre") => ComputedPoint::MiddleCentre,
        (Limb::Lower, "ankle_centre") | (Limb::Upper, "wrist_centre") => {
            ComputedPoint::DistalCentre
        }
        _ => {
            return Err(
                "a cluster entry starting with @ must be @hip_centre, @knee_centre or @ankle_centre \
                 (lower limb), @shoulder_centre, @elbow_centre or @wrist_centre (upper limb)",
            );
        }
    };
    Ok(ClusterEntry::Computed(p))
}

/// A resolved cluster entry.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ResolvedEntry {
    /// A marker column.
    Marker(usize),
    /// A computed joint centre.
    Computed(ComputedPoint),
}

/// A marker set resolved against one trial's labels for one side.
#[derive(Clone, Debug, PartialEq)]
pub struct ResolvedSet {
    /// The side.
    pub side: Side,
    /// Column of each landmark on the side built (index = `Landmark as usize`).
    pub ipsi: [Option<usize>; Landmark::COUNT],
    /// Column of each bilateral landmark on the other side.
    pub contra: [Option<usize>; Landmark::COUNT],
    /// The label used for each landmark (empty when absent).
    pub labels: Vec<String>,
    /// `(point, stood in for by)` substitutions made.
    pub substituted: Vec<(Landmark, Landmark)>,
    /// Marker columns attached to segments 1–4, when the set lists them.
    pub segment_markers: [Option<Vec<usize>>; 4],
    /// Calibration clusters of segments 1–4.
    pub clusters: [Option<Vec<ResolvedEntry>>; 4],
}

impl ResolvedSet {
    /// Column of `lm` on the side built.
    pub fn get(&self, lm: Landmark) -> Option<usize> {
        self.ipsi[lm as usize]
    }

    /// Column of `lm` on the other side.
    pub fn get_contra(&self, lm: Landmark) -> Option<usize> {
        self.contra[lm as usize]
    }
}
