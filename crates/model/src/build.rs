//! Building a `Trial` of one side from marker trajectories: the construction table of the
//! user guide ("Example of construction of segment parameters Q"), its substitutes, the
//! joint centres, the inertial parameters, and the report of what was done.
//!
//! # Axes and sides
//!
//! The result is expressed in the toolbox's ICS: `X` the direction of progression, `Y` up,
//! `Z` to the right, so the inverse dynamics' default gravity `[0, −9.81, 0]` applies. The
//! rotation lab → ICS ([`SideTrial::rotation`]) comes from [`Orientation`].
//!
//! **A left limb is mirrored through the sagittal plane before it is built**: every marker
//! of the trial is taken to `M R p` with `M = diag(1, 1, −1)` (ICS `Z → −Z`), the left
//! markers then play the right markers' parts, and the right-limb construction table builds
//! it. Its `u`, `w` and every joint coordinate system therefore have the orientation of a
//! right limb's, and joint angles and moments computed from it carry the same clinical
//! meaning and sign as the right side's (flexion, adduction and internal rotation positive,
//! as in the toolbox's JCS conventions). The mirroring is kept on the result
//! ([`SideTrial::mirrored`], [`SideTrial::to_model`]): a point or a force goes back to the
//! lab as `Rᵀ M x`; a moment (a pseudovector) as `−Rᵀ M x`. A trial whose left side is the
//! mirror image of its right side gives identical `Q` for both (tested).
//!
//! # Missing data
//!
//! A frame where a marker a segment needs is missing (NaN) gets a NaN `Q` for that segment
//! (and for the segments that depend on it through a joint centre); both are reported
//! ([`BuildReport::missing`], [`BuildReport::incomplete`]), never silently. Finite markers
//! that coincide or are collinear are an error ([`ModelError::Degenerate`]) naming the
//! segment and the frame.

use std::ops::Range;

use nalgebra::{Matrix3, Vector3};

use kid3d_natcoord::{Markers, NaturalCoordinates, Segment, Trial};
use kid3d_rigid::Compat;

use crate::centres::{
    HipRegression, PelvicAxes, PelvicDimensions, cervical_dumas, lumbar_dumas, pelvic_frame,
    shoulder_dumas, thorax_frame,
};
use crate::error::ModelError;
use crate::geometry::{Degenerate, nearest_rotation, rigid_fit, unit, unit_cross};
use crate::inertia::{SegmentKind, dumas2007, rotate};
use crate::input::{LabAxis, MarkerTrajectories, Sex, Side};
use crate::markerset::{
    ComputedPoint, Landmark, Limb, MarkerSet, ResolvedEntry, ResolvedSet, segment_name,
};
use crate::memory::{filled, with_frames};
use crate::options::{
    CervicalMethod, HipMethod, LumbarMethod, Options, Orientation, PelvicPoints, ShoulderMethod,
};

type V = Vector3<f64>;

const NAN3: V = V::new(f64::NAN, f64::NAN, f64::NAN);

/// A marker that is missing on some frames.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MissingMarker {
    /// Its label.
    pub label: String,
    /// The frames where it is missing, as half-open ranges.
    pub frames: Vec<Range<usize>>,
}

/// A segment whose `Q` is NaN on some frames.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct IncompleteSegment {
    /// Segment index (1–4).
    pub segment: usize,
    /// Its name.
    pub name: &'static str,
    /// The frames, as half-open ranges.
    pub frames: Vec<Range<usize>>,
}

/// What the build did, and with what.
#[derive(Clone, Debug, PartialEq)]
pub struct BuildReport {
    /// The marker set's name.
    pub marker_set: String,
    /// The side built.
    pub side: Side,
    /// The limb.
    pub limb: Limb,
    /// Frames built.
    pub n_frames: usize,
    /// Point substitutions made (`"first_metatarsal_head ← second_metatarsal_head (RMT2)"`).
    pub substitutions: Vec<String>,
    /// Constructions chosen for want of a point, and the joint-centre methods.
    pub constructions: Vec<String>,
    /// Markers the build uses that are missing on some frames.
    pub missing: Vec<MissingMarker>,
    /// Segments whose `Q` is NaN on some frames.
    pub incomplete: Vec<IncompleteSegment>,
    /// Pelvic dimensions used by the regressions (lower limb).
    pub pelvic_dimensions: Option<PelvicDimensions>,
    /// Body mass (kg) and where it came from (`"options"`, `"trial"`).
    pub body_mass: (f64, &'static str),
    /// Sex and where it came from (`"options"`, `"trial"`, `"default"`).
    pub sex: (Sex, &'static str),
    /// Mean length `|rP − rD|` of segments 1–4 (m).
    pub segment_length: [f64; 4],
    /// Largest minus smallest length over the frames, segments 1–4 (m).
    pub length_range: [f64; 4],
    /// Angle (rad) of the rotation from the inertial table's frame to `Tuv`, segments 1–4.
    pub inertia_rotation: [f64; 4],
    /// Segments (1–4) built by static calibration.
    pub calibrated: Vec<usize>,
    /// How the lab → ICS rotation was found.
    pub orientation: String,
    /// Anything else worth knowing.
    pub notes: Vec<String>,
}

/// A joint centre (or another constructed point) over frames, in the trial's frame.
#[derive(Clone, Debug, PartialEq)]
pub struct CentreSeries {
    /// Name (`"hip"`, `"knee"`, `"ankle"`, `"lumbar"`, `"contralateral hip"`, `"shoulder"`,
    /// `"elbow"`, `"wrist"`, `"cervical"`, `"thoracic"`).
    pub name: &'static str,
    /// One point per frame (m).
    pub points: Vec<V>,
}

/// One side built: the `Trial` (segments 1–4, segment 0 zero until the forces fill it) and
/// what is needed to go back to the laboratory.
#[derive(Clone, Debug, PartialEq)]
pub struct SideTrial {
    /// The side.
    pub side: Side,
    /// The trial, in the ICS (mirrored for a left limb).
    pub trial: Trial,
    /// Rotation lab → ICS, `p_ICS = R p_lab` (before mirroring).
    pub rotation: Matrix3<f64>,
    /// Whether the trial is mirrored (`Z → −Z` after `R`): a left limb.
    pub mirrored: bool,
    /// Joint centres over frames (trial frame).
    pub centres: Vec<CentreSeries>,
    /// What the build did.
    pub report: BuildReport,
}

impl SideTrial {
    /// `T = M R`, lab → trial frame (`M = diag(1, 1, −1)` for a left limb, `E` otherwise).
    pub fn to_model(&self) -> Matrix3<f64> {
        mirror(self.mirrored) * self.rotation
    }

    /// A point or a force of the trial frame in the laboratory: `Tᵀ x` (`T` is orthogonal).
    pub fn vector_to_lab(&self, x: &V) -> V {
        self.to_model().transpose() * x
    }

    /// A moment or angular velocity (a pseudovector) of the trial frame in the laboratory:
    /// `det(T) Tᵀ x`.
    pub fn pseudovector_to_lab(&self, x: &V) -> V {
        let s = if self.mirrored { -1.0 } else { 1.0 };
        s * self.vector_to_lab(x)
    }

    /// A joint centre series by name.
    pub fn centre(&self, name: &str) -> Option<&[V]> {
        self.centres
            .iter()
            .find(|c| c.name == name)
            .map(|c| c.points.as_slice())
    }
}

fn mirror(m: bool) -> Matrix3<f64> {
    Matrix3::from_diagonal(&V::new(1.0, 1.0, if m { -1.0 } else { 1.0 }))
}

/// Builds one side of a trial.
///
/// # Errors
/// Every [`ModelError`] naming what is at fault: a label the set names that the trial lacks,
/// a side without markers, a missing or invalid subject parameter (body mass, leg length,
/// knee width, …), degenerate marker geometry on a frame, an orientation that cannot be
/// found.
///
/// ```
/// use kid3d_model::{build_side, MarkerSet, MarkerTrajectories, Options, Side};
/// use kid3d_model::testing::standing_lower_limbs;
/// let trial: MarkerTrajectories = standing_lower_limbs(20);
/// let set = MarkerSet::bundled("hbm2")?;
/// let right = build_side(&trial, &set, Side::Right, &Options::default().body_mass(70.0))?;
/// assert_eq!(right.trial.n_frames(), 20);
/// assert!(right.report.incomplete.is_empty());
/// // the knee centre is the middle of the epicondyles: the thigh's rD is the shank's rP
/// let s = &right.trial.segments;
/// assert_eq!(s[3].q[5].rd, s[2].q[5].rp);
/// # Ok::<(), kid3d_model::ModelError>(())
/// ```
pub fn build_side(
    motion: &MarkerTrajectories,
    set: &MarkerSet,
    side: Side,
    options: &Options,
) -> Result<SideTrial, ModelError> {
    build(motion, None, set, side, options)
}

/// Builds one side of a motion trial with the anatomical points calibrated in a static
/// trial (the calibrated anatomical system technique, Cappozzo, Catani, Della Croce &
/// Leardini 1995, Clin Biomech 10:171–178).
///
/// In the static trial every point of a segment that has a calibration cluster in the
/// marker set (its landmarks and joint centres) is expressed in the cluster's technical
/// frame, averaged over the static frames; in each motion frame the cluster is fitted by
/// least squares (Horn's quaternion method) and the points are put back. Segments without
/// a cluster are built from the motion markers directly. The hip regressions use the static
/// trial's pelvic dimensions.
///
/// # Errors
/// As [`build_side`], for either trial, and [`ModelError::Calibration`] when a cluster is
/// never complete in the static trial.
pub fn build_side_with_static(
    motion: &MarkerTrajectories,
    static_trial: &MarkerTrajectories,
    set: &MarkerSet,
    side: Side,
    options: &Options,
) -> Result<SideTrial, ModelError> {
    build(motion, Some(static_trial), set, side, options)
}

/// Both sides of a trial: `[right, left]`, built in parallel (rayon's pool).
///
/// # Errors
/// As [`build_side`].
pub fn build_both(
    motion: &MarkerTrajectories,
    set: &MarkerSet,
    options: &Options,
) -> Result<[SideTrial; 2], ModelError> {
    let (right, left) = rayon::join(
        || build_side(motion, set, Side::Right, options),
        || build_side(motion, set, Side::Left, options),
    );
    Ok([right?, left?])
}

// ---------------------------------------------------------------------------------------------
// Orientation

/// The rotation lab → ICS for `trial` (see [`Orientation`]).
///
/// # Errors
/// [`ModelError::Orientation`] when the direction of progression is vertical, not found
/// (no frame with the markers), or a given rotation is not a proper rotation.
pub fn lab_to_ics(
    trial: &MarkerTrajectories,
    set: &MarkerSet,
    orientation: &Orientation,
) -> Result<(Matrix3<f64>, String), ModelError> {
    let (vertical, progression) = match *orientation {
        Orientation::Ics => return Ok((Matrix3::identity(), "data already in the ICS".into())),
        Orientation::Rotation(r) => {
            let ok = r.iter().all(|x| x.is_finite())
                && (r.transpose() * r - Matrix3::identity()).amax() < 1e-9
                && (r.determinant() - 1.0).abs() < 1e-9;
            if !ok {
                return Err(ModelError::Orientation {
                    reason: "the rotation given is not orthonormal and right-handed".into(),
                });
            }
            return Ok((r, "rotation given".into()));
        }
        Orientation::Auto => (trial.vertical.unwrap_or(LabAxis::Z), None),
        Orientation::Lab {
            vertical,
            progression,
        } => (vertical, progression),
    };
    let y = vertical.vector();
    let (dir, how) = match progression {
        Some(p) => (p.vector(), format!("progression {p} given")),
        None => (
            progression_from_markers(trial, set)?,
            "progression from the markers".to_string(),
        ),
    };
    let h = dir - y * dir.dot(&y);
    let x = unit(h, dir.norm()).map_err(|_| ModelError::Orientation {
        reason: "the direction of progression is vertical".into(),
    })?;
    let z = x.cross(&y);
    Ok((
        Matrix3::from_rows(&[x.transpose(), y.transpose(), z.transpose()]),
        format!("vertical {vertical}, {how}"),
    ))
}

fn progression_from_markers(trial: &MarkerTrajectories, set: &MarkerSet) -> Result<V, ModelError> {
    let find = |lm: Landmark, side: Side| -> Option<usize> {
        set.label_templates(lm)
            .iter()
            .find_map(|t| trial.index(&set.label(t, side)))
    };
    let pairs: Vec<(Vec<usize>, Vec<usize>, &str)> = match set.limb() {
        Limb::Lower => {
            let asis: Vec<usize> = [Side::Right, Side::Left]
                .iter()
                .filter_map(|&s| find(Landmark::Asis, s))
                .collect();
            let mut back: Vec<usize> = [Side::Right, Side::Left]
                .iter()
                .filter_map(|&s| find(Landmark::Psis, s))
                .collect();
            if back.len() < 2 {
                back = find(Landmark::Sacrum, Side::Right).into_iter().collect();
            }
            vec![(asis, back, "mid-PSIS to mid-ASIS")]
        }
        Limb::Upper => vec![(
            find(Landmark::IncisuraJugularis, Side::Right)
                .into_iter()
                .collect(),
            find(Landmark::C7, Side::Right).into_iter().collect(),
            "C7 to incisura jugularis",
        )],
    };
    let (front, back, what) = &pairs[0];
    if front.is_empty() || back.is_empty() {
        return Err(ModelError::Orientation {
            reason: format!(
                "the direction of progression is taken from {what}, and the marker set or the \
                 trial lacks them: give it"
            ),
        });
    }
    let mut sum = V::zeros();
    let mut n = 0usize;
    for f in 0..trial.n_frames() {
        let mean = |cols: &[usize]| {
            cols.iter().map(|&k| trial.position(f, k)).sum::<V>() / cols.len() as f64
        };
        let d = mean(front) - mean(back);
        if d.iter().all(|x| x.is_finite()) {
            sum += d;
            n += 1;
        }
    }
    if n == 0 {
        return Err(ModelError::NoUsableFrame {
            what: "direction of progression".into(),
            markers: (*what).into(),
        });
    }
    Ok(sum / n as f64)
}

// ---------------------------------------------------------------------------------------------
// Per-frame points

/// Points of the lower limb at one frame, in the trial frame, grouped by the segment that
/// carries them (the order of each array is the order used by calibration).
#[derive(Clone, Copy, Debug)]
struct LowerPoints {
    /// asis (ipsilateral), asis (contralateral), mid-PSIS, hip, contralateral hip, lumbar.
    pelvis: [V; 6],
    /// lateral epicondyle, medial epicondyle, knee centre.
    thigh: [V; 3],
    /// lateral malleolus, medial malleolus, ankle centre, fibula head.
    shank: [V; 4],
    /// calcaneus, 1st metatarsal head, 5th metatarsal head.
    foot: [V; 3],
    /// The ISB pelvic axes when the pelvis was built from its markers with them (NaN
    /// otherwise), for the inertia mapping.
    pelvis_isb: Matrix3<f64>,
}

/// Points of the upper limb at one frame.
#[derive(Clone, Copy, Debug)]
struct UpperPoints {
    /// C7, incisura jugularis, T8, xiphoid, cervical centre, thoracic centre.
    thorax: [V; 6],
    /// lateral epicondyle, medial epicondyle, elbow centre, shoulder centre.
    arm: [V; 4],
    /// ulnar styloid, radial styloid, wrist centre.
    forearm: [V; 3],
    /// 2nd and 5th metacarpal heads.
    hand: [V; 2],
}

/// A segment calibrated in a static trial.
#[derive(Clone, Debug)]
struct Calibrated {
    cluster: Vec<ResolvedEntry>,
    reference: Vec<V>,
    points: Vec<V>,
}

impl Calibrated {
    /// The segment's points at a frame from its cluster positions (NaN when the fit fails).
    fn apply(&self, cluster: &[V], out: &mut [V]) {
        match rigid_fit(&self.reference, cluster) {
            Some((r, t)) => {
                for (o, p) in out.iter_mut().zip(&self.points) {
                    *o = r * p + t;
                }
            }
            None => out.iter_mut().for_each(|o| *o = NAN3),
        }
    }
}

/// Columns and constants of the lower-limb construction.
#[derive(Clone, Debug)]
struct LowerPlan {
    asis: Option<(usize, usize)>,
    psis: Option<(usize, usize)>,
    sacrum: Option<usize>,
    hip: PelvicPoints,
    lumbar: LumbarLocal,
    le: Option<usize>,
    me: Option<usize>,
    thigh_wand: Option<usize>,
    knee_offset: f64,
    lm: Option<usize>,
    mm: Option<usize>,
    shank_wand: Option<usize>,
    ankle_offset: f64,
    fh: Option<usize>,
    cal: Option<usize>,
    mh1: Option<usize>,
    mh5: Option<usize>,
    /// Segments 1–4 (index 0–3) calibrated in a static trial.
    calibrated: [Option<Calibrated>; 4],
}

#[derive(Clone, Copy, Debug)]
enum LumbarLocal {
    MidPsis,
    InPelvis(V, PelvicAxes),
}

#[derive(Clone, Copy, Debug)]
struct FrameError {
    segment: &'static str,
    reason: &'static str,
}

fn fe(segment: &'static str, reason: &'static str) -> impl Fn(Degenerate) -> FrameError {
    move |_| FrameError { segment, reason }
}

/// The markers of one frame in the trial frame: the columns a build reads, transformed
/// once per frame ([`Source::load`]) into a small row that every use then reads.
struct Source<'a> {
    traj: &'a MarkerTrajectories,
    t: Matrix3<f64>,
    cols: Vec<usize>,
    slot: Vec<u32>,
    row: Vec<V>,
    frame: usize,
}

impl<'a> Source<'a> {
    /// A source reading the columns `cols` of `traj`, transformed by `t`.
    fn new(traj: &'a MarkerTrajectories, t: Matrix3<f64>, cols: &[usize]) -> Self {
        let mut cols = cols.to_vec();
        cols.sort_unstable();
        cols.dedup();
        let mut slot = vec![u32::MAX; traj.labels.len()];
        for (j, &k) in cols.iter().enumerate() {
            slot[k] = j as u32;
        }
        Self {
            traj,
            t,
            row: vec![NAN3; cols.len()],
            cols,
            slot,
            frame: usize::MAX,
        }
    }

    /// Transforms the columns of frame `f`.
    #[inline]
    fn load(&mut self, f: usize) {
        let nl = self.traj.labels.len();
        let row = &self.traj.positions[f * nl..(f + 1) * nl];
        for (r, &k) in self.row.iter_mut().zip(&self.cols) {
            *r = self.t * row[k];
        }
        self.frame = f;
    }

    /// Marker column `k` of the loaded frame `f` (which must be the one loaded).
    #[inline]
    fn p(&self, f: usize, k: usize) -> V {
        debug_assert_eq!(f, self.frame, "frame not loaded");
        self.row[self.slot[k] as usize]
    }

    #[inline]
    fn opt(&self, f: usize, k: Option<usize>) -> V {
        k.map_or(NAN3, |k| self.p(f, k))
    }
}

#[inline]
fn finite(v: &V) -> bool {
    v.iter().all(|x| x.is_finite())
}

#[inline]
fn finite_m(m: &Matrix3<f64>) -> bool {
    m.iter().all(|x| x.is_finite())
}

impl LowerPlan {
    fn pelvis_frame(
        asis: V,
        asis_c: V,
        psis_mid: V,
        axes: PelvicAxes,
    ) -> Result<(V, Matrix3<f64>), FrameError> {
        if !(finite(&asis) && finite(&asis_c) && finite(&psis_mid)) {
            return Ok((NAN3, Matrix3::repeat(f64::NAN)));
        }
        pelvic_frame(asis, asis_c, psis_mid, axes).ok_or(FrameError {
            segment: "pelvis",
            reason: "the iliac spines are collinear or coincide",
        })
    }

    fn points(&self, src: &Source<'_>, f: usize) -> Result<LowerPoints, FrameError> {
        let mut pts = LowerPoints {
            pelvis: [NAN3; 6],
            thigh: [NAN3; 3],
            shank: [NAN3; 4],
            foot: [NAN3; 3],
            pelvis_isb: Matrix3::repeat(f64::NAN),
        };
        // Pelvis (segment 4).
        if let Some(c) = &self.calibrated[3] {
            let cl = self.cluster(src, f, &c.cluster, &pts);
            c.apply(&cl, &mut pts.pelvis);
        } else {
            let (ka, kac) = self.asis.expect("checked");
            let (asis, asis_c) = (src.p(f, ka), src.p(f, kac));
            let psis_mid = match (self.psis, self.sacrum) {
                (Some((a, b)), _) => (src.p(f, a) + src.p(f, b)) * 0.5,
                (None, Some(s)) => src.p(f, s),
                (None, None) => unreachable!("checked"),
            };
            let frame = |axes| Self::pelvis_frame(asis, asis_c, psis_mid, axes);
            let (o, r) = frame(self.hip.axes)?;
            if self.hip.axes == PelvicAxes::Isb {
                pts.pelvis_isb = r;
            }
            let hip = o + r * self.hip.ipsilateral;
            let hip_c = o + r * self.hip.contralateral;
            let lumbar = match self.lumbar {
                LumbarLocal::MidPsis => psis_mid,
                LumbarLocal::InPelvis(p, axes) => {
                    let (o, r) = if axes == self.hip.axes {
                        (o, r)
                    } else {
                        frame(axes)?
                    };
                    o + r * p
                }
            };
            pts.pelvis = [asis, asis_c, psis_mid, hip, hip_c, lumbar];
        }
        // Thigh (segment 3).
        if let Some(c) = &self.calibrated[2] {
            let cl = self.cluster(src, f, &c.cluster, &pts);
            c.apply(&cl, &mut pts.thigh);
        } else {
            let le = src.opt(f, self.le);
            let (me, kjc) = match self.me {
                Some(k) => {
                    let me = src.p(f, k);
                    (me, (le + me) * 0.5)
                }
                None => {
                    let kjc = crate::geometry::chord(
                        self.knee_offset,
                        le,
                        pts.pelvis[3],
                        src.opt(f, self.thigh_wand),
                    )
                    .map_err(fe(
                        "thigh",
                        "knee chord: hip centre, knee and thigh markers collinear, or knee width too large",
                    ))?;
                    (2.0 * kjc - le, kjc)
                }
            };
            pts.thigh = [le, me, kjc];
        }
        // Shank (segment 2).
        if let Some(c) = &self.calibrated[1] {
            let cl = self.cluster(src, f, &c.cluster, &pts);
            c.apply(&cl, &mut pts.shank);
        } else {
            let lm = src.opt(f, self.lm);
            let (mm, ajc) = match self.mm {
                Some(k) => {
                    let mm = src.p(f, k);
                    (mm, (lm + mm) * 0.5)
                }
                None => {
                    let ajc = crate::geometry::chord(
                        self.ankle_offset,
                        lm,
                        pts.thigh[2],
                        src.opt(f, self.shank_wand),
                    )
                    .map_err(fe(
                        "shank",
                        "ankle chord: knee centre, ankle and shank markers collinear, or ankle width too large",
                    ))?;
                    (2.0 * ajc - lm, ajc)
                }
            };
            pts.shank = [lm, mm, ajc, src.opt(f, self.fh)];
        }
        // Foot (segment 1).
        if let Some(c) = &self.calibrated[0] {
            let cl = self.cluster(src, f, &c.cluster, &pts);
            c.apply(&cl, &mut pts.foot);
        } else {
            pts.foot = [
                src.opt(f, self.cal),
                src.opt(f, self.mh1),
                src.opt(f, self.mh5),
            ];
        }
        Ok(pts)
    }

    fn cluster(
        &self,
        src: &Source<'_>,
        f: usize,
        entries: &[ResolvedEntry],
        pts: &LowerPoints,
    ) -> Vec<V> {
        entries
            .iter()
            .map(|e| match *e {
                ResolvedEntry::Marker(k) => src.p(f, k),
                ResolvedEntry::Computed(ComputedPoint::ProximalCentre) => pts.pelvis[3],
                ResolvedEntry::Computed(ComputedPoint::MiddleCentre) => pts.thigh[2],
                ResolvedEntry::Computed(ComputedPoint::DistalCentre) => pts.shank[2],
            })
            .collect()
    }

    /// The construction table (lower limb), segments foot, shank, thigh, pelvis.
    fn q(&self, p: &LowerPoints) -> Result<[NaturalCoordinates; 4], FrameError> {
        let [asis, asis_c, psis_mid, hip, hip_c, lumbar] = p.pelvis;
        let [le, me, kjc] = p.thigh;
        let [lm, mm, ajc, fh] = p.shank;
        let [cal, mh1, mh5] = p.foot;
        let has_mh5 = self.mh5.is_some() || self.calibrated[0].is_some() && finite(&mh5);
        let has_fh = self.fh.is_some() || self.calibrated[1].is_some() && finite(&fh);
        // Foot: calcaneus to the middle of the metatarsal heads, 1st to 5th metatarsal head.
        let rd1 = if has_mh5 { (mh1 + mh5) * 0.5 } else { mh1 };
        let u1 =
            unit(rd1 - cal, 1.0).map_err(fe("foot", "calcaneus and metatarsal heads coincide"))?;
        let w2 = unit(lm - mm, 1.0).map_err(fe("shank", "the malleoli coincide"))?;
        let w1 = if has_mh5 {
            unit(mh5 - mh1, 1.0).map_err(fe("foot", "the metatarsal heads coincide"))?
        } else {
            w2
        };
        let foot = NaturalCoordinates::new(u1, ajc, rd1, w1);
        // Shank: normal to the plane of the fibula head and the knee and ankle centres (or of
        // the femoral epicondyles and the ankle centre), medial to lateral malleolus.
        let v2 = kjc - ajc;
        let u2 = if has_fh {
            unit_cross(v2, fh - ajc)
                .map_err(fe("shank", "fibula head, knee and ankle centres collinear"))?
        } else {
            unit_cross(v2, le - me).map_err(fe("shank", "knee axis parallel to the shank"))?
        };
        let shank = NaturalCoordinates::new(u2, kjc, ajc, w2);
        // Thigh: normal to the plane of the epicondyles and the hip centre, medial to lateral
        // epicondyle.
        let w3 = unit(le - me, 1.0).map_err(fe("thigh", "the epicondyles coincide"))?;
        let u3 = unit_cross(hip - kjc, le - me)
            .map_err(fe("thigh", "hip centre and epicondyles collinear"))?;
        let thigh = NaturalCoordinates::new(u3, hip, kjc, w3);
        // Pelvis: lumbar centre to the middle of the hip centres, mid-PSIS to mid-ASIS (normal
        // to w), left to right hip centre.
        let w4 = unit(hip - hip_c, 1.0).map_err(fe("pelvis", "the hip centres coincide"))?;
        let a = (asis + asis_c) * 0.5 - psis_mid;
        let u4 = unit(a - w4 * a.dot(&w4), a.norm()).map_err(fe(
            "pelvis",
            "mid-PSIS to mid-ASIS parallel to the hip axis",
        ))?;
        let pelvis = NaturalCoordinates::new(u4, lumbar, (hip + hip_c) * 0.5, w4);
        Ok([foot, shank, thigh, pelvis])
    }
}

/// Columns and constants of the upper-limb construction.
#[derive(Clone, Debug)]
struct UpperPlan {
    c7: usize,
    ij: usize,
    t8: usize,
    px: usize,
    cervical: CervicalMethod,
    shoulder: ShoulderSource,
    le: usize,
    me: usize,
    us: usize,
    rs: usize,
    mc2: usize,
    mc5: usize,
    sex: Sex,
    thorax_width: f64,
}

#[derive(Clone, Copy, Debug)]
enum ShoulderSource {
    Marker(usize),
    Acromion(usize),
}

impl UpperPlan {
    fn points(&self, src: &Source<'_>, f: usize) -> Result<UpperPoints, FrameError> {
        let (c7, ij, t8, px) = (
            src.p(f, self.c7),
            src.p(f, self.ij),
            src.p(f, self.t8),
            src.p(f, self.px),
        );
        let tjc = (t8 + px) * 0.5;
        let frame = || -> Result<Matrix3<f64>, FrameError> {
            if !(finite(&c7) && finite(&ij) && finite(&tjc)) {
                return Ok(Matrix3::repeat(f64::NAN));
            }
            thorax_frame(c7, ij, tjc).ok_or(FrameError {
                segment: "thorax",
                reason: "C7, incisura jugularis and T8/xiphoid collinear",
            })
        };
        let cjc = match self.cervical {
            CervicalMethod::MidC7Jugular => (c7 + ij) * 0.5,
            CervicalMethod::Dumas2007 => {
                c7 + frame()? * cervical_dumas(self.thorax_width, self.sex)
            }
        };
        let sjc = match self.shoulder {
            ShoulderSource::Marker(k) => src.p(f, k),
            ShoulderSource::Acromion(k) => {
                src.p(f, k) + frame()? * shoulder_dumas(self.thorax_width, self.sex)
            }
        };
        let (le, me) = (src.p(f, self.le), src.p(f, self.me));
        let (us, rs) = (src.p(f, self.us), src.p(f, self.rs));
        Ok(UpperPoints {
            thorax: [c7, ij, t8, px, cjc, tjc],
            arm: [le, me, (le + me) * 0.5, sjc],
            forearm: [us, rs, (us + rs) * 0.5],
            hand: [src.p(f, self.mc2), src.p(f, self.mc5)],
        })
    }

    /// The construction table (upper limb), segments hand, forearm, arm, thorax.
    fn q(p: &UpperPoints) -> Result<[NaturalCoordinates; 4], FrameError> {
        let [c7, ij, t8, px, cjc, tjc] = p.thorax;
        let [le, me, ejc, sjc] = p.arm;
        let [us, rs, wjc] = p.forearm;
        let [mc2, mc5] = p.hand;
        // Hand: normal to the plane of the wrist centre and the metacarpal heads, 5th to 2nd.
        let u1 = unit_cross(mc2 - wjc, mc5 - wjc)
            .map_err(fe("hand", "wrist centre and metacarpal heads collinear"))?;
        let w1 = unit(mc2 - mc5, 1.0).map_err(fe("hand", "the metacarpal heads coincide"))?;
        let hand = NaturalCoordinates::new(u1, wjc, (mc2 + mc5) * 0.5, w1);
        // Forearm: normal to the plane of the elbow centre and the styloids, ulnar to radial.
        let u2 = unit_cross(rs - ejc, us - ejc)
            .map_err(fe("forearm", "elbow centre and styloids collinear"))?;
        let w2 = unit(rs - us, 1.0).map_err(fe("forearm", "the styloids coincide"))?;
        let forearm = NaturalCoordinates::new(u2, ejc, wjc, w2);
        // Arm: normal to the plane of the epicondyles and the shoulder centre, medial to
        // lateral epicondyle.
        let u3 = unit_cross(sjc - ejc, le - me)
            .map_err(fe("arm", "shoulder centre and epicondyles collinear"))?;
        let w3 = unit(le - me, 1.0).map_err(fe("arm", "the epicondyles coincide"))?;
        let arm = NaturalCoordinates::new(u3, sjc, ejc, w3);
        // Thorax: w normal to the plane of C7, the incisura and the middle of T8 and the
        // xiphoid; u normal to rP − rD and w.
        let mid = (t8 + px) * 0.5;
        let w4 = unit_cross(ij - mid, c7 - mid).map_err(fe(
            "thorax",
            "C7, incisura jugularis and T8/xiphoid collinear",
        ))?;
        let u4 = unit_cross(cjc - tjc, w4).map_err(fe("thorax", "thorax axis parallel to w"))?;
        let thorax = NaturalCoordinates::new(u4, cjc, tjc, w4);
        Ok([hand, forearm, arm, thorax])
    }
}

// ---------------------------------------------------------------------------------------------
// The build

struct Resolved {
    res: ResolvedSet,
    t: Matrix3<f64>,
    rotation: Matrix3<f64>,
    orientation: String,
}

fn prepare(
    trial: &MarkerTrajectories,
    set: &MarkerSet,
    side: Side,
    options: &Options,
    lenient: bool,
) -> Result<Resolved, ModelError> {
    trial.validate()?;
    let res = set.resolve_with(trial, side, lenient)?;
    let (rotation, orientation) = lab_to_ics(trial, set, &options.orientation)?;
    Ok(Resolved {
        t: mirror(side == Side::Left) * rotation,
        res,
        rotation,
        orientation,
    })
}

fn subject_value(opt: Option<f64>, file: Option<f64>) -> Option<f64> {
    opt.or(file)
}

fn require(
    res: &ResolvedSet,
    set: &MarkerSet,
    lm: Landmark,
    needed_by: &str,
) -> Result<usize, ModelError> {
    res.get(lm).ok_or_else(|| ModelError::MarkerSetInvalid {
        set: set.name().into(),
        reason: format!("{needed_by} needs the point {lm}, which the set does not name"),
    })
}

fn mean_over_frames(
    trial: &MarkerTrajectories,
    what: &str,
    markers: &str,
    mut f: impl FnMut(usize) -> f64,
) -> Result<f64, ModelError> {
    let (mut s, mut n) = (0.0, 0usize);
    for i in 0..trial.n_frames() {
        let x = f(i);
        if x.is_finite() {
            s += x;
            n += 1;
        }
    }
    if n == 0 {
        return Err(ModelError::NoUsableFrame {
            what: what.into(),
            markers: markers.into(),
        });
    }
    Ok(s / n as f64)
}

fn sex_of(options: &Options, trial: &MarkerTrajectories) -> (Sex, &'static str) {
    if let Some(s) = options.sex.or(options.subject.sex) {
        (s, "options")
    } else if let Some(s) = trial.subject.sex {
        (s, "trial")
    } else {
        (Sex::Male, "default")
    }
}

fn body_mass_of(
    options: &Options,
    trial: &MarkerTrajectories,
) -> Result<(f64, &'static str), ModelError> {
    let (m, src) = if let Some(m) = options.body_mass.or(options.subject.body_mass) {
        (m, "options")
    } else if let Some(m) = trial.subject.body_mass {
        (m, "trial")
    } else {
        return Err(ModelError::MissingParameter {
            parameter: "body mass".into(),
            needed_by: "the inertial parameters (Dumas et al. 2007)".into(),
        });
    };
    if !(m.is_finite() && m > 0.0) {
        return Err(ModelError::InvalidParameter {
            parameter: format!("body mass (from {src})"),
            value: m,
            reason: "must be finite and positive",
        });
    }
    Ok((m, src))
}

/// Pelvic dimensions of `trial` for `side`.
fn pelvic_dimensions(
    trial: &MarkerTrajectories,
    res: &ResolvedSet,
    set: &MarkerSet,
    side: Side,
    options: &Options,
) -> Result<PelvicDimensions, ModelError> {
    let (a, ac) = (
        require(res, set, Landmark::Asis, "the pelvis")?,
        res.get_contra(Landmark::Asis).expect("bilateral"),
    );
    let back: Vec<usize> = match (res.get(Landmark::Psis), res.get_contra(Landmark::Psis)) {
        (Some(p), Some(pc)) => vec![p, pc],
        _ => vec![require(
            res,
            set,
            Landmark::Sacrum,
            "the pelvis (without PSIS)",
        )?],
    };
    let names = format!(
        "{}, {}",
        res.labels[Landmark::Asis as usize],
        set.label(&set.label_templates(Landmark::Asis)[0], side.other())
    );
    // one pass for both: mean width and depth over the frames that have the markers
    let (mut sw, mut sd, mut count) = (0.0, 0.0, 0usize);
    for f in 0..trial.n_frames() {
        let (pa, pc) = (trial.position(f, a), trial.position(f, ac));
        let rear = back.iter().map(|&k| trial.position(f, k)).sum::<V>() / back.len() as f64;
        let (w, d) = ((pa - pc).norm(), ((pa + pc) * 0.5 - rear).norm());
        if w.is_finite() && d.is_finite() {
            sw += w;
            sd += d;
            count += 1;
        }
    }
    if count == 0 {
        return Err(ModelError::NoUsableFrame {
            what: "pelvic width and depth".into(),
            markers: names,
        });
    }
    let (width, depth) = (sw / count as f64, sd / count as f64);
    let s = &options.subject;
    let fs = &trial.subject;
    Ok(PelvicDimensions {
        width,
        depth,
        leg_length: subject_value(s.leg_length.get(side), fs.leg_length.get(side)),
        marker_radius: subject_value(s.marker_diameter, fs.marker_diameter).map(|d| d / 2.0),
        asis_trochanter: subject_value(
            s.asis_trochanter_distance.get(side),
            fs.asis_trochanter_distance.get(side),
        ),
        inter_asis: subject_value(s.inter_asis_distance, fs.inter_asis_distance),
    })
}

/// The other side's dimensions: the same pelvis, that side's subject parameters.
fn contra_dimensions(
    d: &PelvicDimensions,
    trial: &MarkerTrajectories,
    side: Side,
    options: &Options,
) -> PelvicDimensions {
    let (s, fs, o) = (&options.subject, &trial.subject, side.other());
    PelvicDimensions {
        leg_length: subject_value(s.leg_length.get(o), fs.leg_length.get(o)),
        asis_trochanter: subject_value(
            s.asis_trochanter_distance.get(o),
            fs.asis_trochanter_distance.get(o),
        ),
        ..*d
    }
}

fn hip_points(
    method: &HipMethod,
    dims: &PelvicDimensions,
    dims_contra: &PelvicDimensions,
    sex: Sex,
) -> Result<PelvicPoints, ModelError> {
    Ok(match *method {
        HipMethod::InPelvis(p) => p,
        HipMethod::Regression(r) => {
            let i = r.right_hip(dims, sex)?;
            let c = r.right_hip(dims_contra, sex)?;
            PelvicPoints {
                ipsilateral: i,
                contralateral: V::new(c.x, c.y, -c.z),
                axes: PelvicAxes::Isb,
            }
        }
    })
}

fn hip_description(method: &HipMethod) -> String {
    match method {
        HipMethod::Regression(r) => format!(
            "hip centres: {} regression ({})",
            r.name(),
            regression_paper(*r)
        ),
        HipMethod::InPelvis(p) => format!(
            "hip centres: given in the pelvis ({:?} axes): ipsilateral {:.4?} m, contralateral {:.4?} m",
            p.axes,
            p.ipsilateral.as_slice(),
            p.contralateral.as_slice()
        ),
    }
}

fn regression_paper(r: HipRegression) -> &'static str {
    match r {
        HipRegression::Harrington => "Harrington et al. 2007, pelvic width and depth",
        HipRegression::HarringtonLegLength => "Harrington et al. 2007, with leg length",
        HipRegression::Bell => "Bell et al. 1990",
        HipRegression::Hara => "Hara et al. 2016",
        HipRegression::Davis => "Davis et al. 1991",
        HipRegression::PlugInGait => "Davis et al. 1991 with Plug-in Gait's angles",
        HipRegression::Dumas => "Dumas et al. 2007",
    }
}

fn width_offset(
    options: &Options,
    trial: &MarkerTrajectories,
    side: Side,
    knee: bool,
) -> Result<f64, ModelError> {
    let (what, opt, file) = if knee {
        (
            "knee width",
            options.subject.knee_width.get(side),
            trial.subject.knee_width.get(side),
        )
    } else {
        (
            "ankle width",
            options.subject.ankle_width.get(side),
            trial.subject.ankle_width.get(side),
        )
    };
    let name = format!("{side} {what}");
    let needed_by = format!(
        "the {} centre chord construction (no medial {})",
        if knee { "knee" } else { "ankle" },
        if knee { "epicondyle" } else { "malleolus" }
    );
    let w = subject_value(opt, file).ok_or_else(|| ModelError::MissingParameter {
        parameter: name.clone(),
        needed_by: needed_by.clone(),
    })?;
    if !(w.is_finite() && w > 0.0) {
        return Err(ModelError::InvalidParameter {
            parameter: name,
            value: w,
            reason: "must be finite and positive",
        });
    }
    let d = subject_value(
        options.subject.marker_diameter,
        trial.subject.marker_diameter,
    )
    .ok_or_else(|| ModelError::MissingParameter {
        parameter: "marker diameter".into(),
        needed_by,
    })?;
    if !(d.is_finite() && d >= 0.0) {
        return Err(ModelError::InvalidParameter {
            parameter: "marker diameter".into(),
            value: d,
            reason: "must be finite and non-negative",
        });
    }
    Ok(w / 2.0 + d / 2.0)
}

struct LowerSetup {
    plan: LowerPlan,
    constructions: Vec<String>,
    dims: PelvicDimensions,
}

#[allow(clippy::too_many_arguments)]
fn lower_plan(
    trial: &MarkerTrajectories,
    r: &Resolved,
    set: &MarkerSet,
    side: Side,
    options: &Options,
    sex: Sex,
    dims_override: Option<(PelvicDimensions, PelvicDimensions)>,
    calibrated: [bool; 4],
) -> Result<LowerSetup, ModelError> {
    let res = &r.res;
    let mut constructions = Vec::new();
    let need = |lm: Landmark, by: &str| require(res, set, lm, by);
    let (dims, dims_c) = match dims_override {
        Some(d) => d,
        None => (
            pelvic_dimensions(trial, res, set, side, options)?,
            pelvic_dimensions(trial, res, set, side.other(), options)
                .or_else(|_| pelvic_dimensions(trial, res, set, side, options))?,
        ),
    };
    let hip = hip_points(&options.hip, &dims, &dims_c, sex)?;
    constructions.push(hip_description(&options.hip));
    let lumbar = match options.lumbar {
        LumbarMethod::Dumas2007 => {
            constructions.push("lumbar centre: Dumas et al. 2007 (after Reed et al. 1999)".into());
            LumbarLocal::InPelvis(lumbar_dumas(dims.width, sex)?, PelvicAxes::Isb)
        }
        LumbarMethod::MidPsis => {
            constructions.push("lumbar centre: middle of the PSIS".into());
            LumbarLocal::MidPsis
        }
        LumbarMethod::InPelvis { point, axes } => {
            constructions.push(format!(
                "lumbar centre: given in the pelvis ({axes:?} axes)"
            ));
            LumbarLocal::InPelvis(point, axes)
        }
    };
    let mut plan = LowerPlan {
        asis: None,
        psis: None,
        sacrum: None,
        hip,
        lumbar,
        le: None,
        me: None,
        thigh_wand: None,
        knee_offset: 0.0,
        lm: None,
        mm: None,
        shank_wand: None,
        ankle_offset: 0.0,
        fh: None,
        cal: None,
        mh1: None,
        mh5: None,
        calibrated: Default::default(),
    };
    if !calibrated[3] {
        plan.asis = Some((
            need(Landmark::Asis, "the pelvis")?,
            res.get_contra(Landmark::Asis).expect("bilateral"),
        ));
        match (res.get(Landmark::Psis), res.get_contra(Landmark::Psis)) {
            (Some(a), Some(b)) => plan.psis = Some((a, b)),
            _ => {
                plan.sacrum = Some(need(Landmark::Sacrum, "the pelvis (no PSIS)")?);
                constructions
                    .push("pelvis: the sacrum stands in for the middle of the PSIS".into());
            }
        }
    } else if matches!(plan.lumbar, LumbarLocal::MidPsis) {
        // the calibrated pelvis carries mid-PSIS as one of its points: fine
    }
    if !calibrated[2] {
        plan.le = Some(need(Landmark::LateralEpicondyle, "the thigh")?);
        plan.me = res.get(Landmark::MedialEpicondyle);
        if plan.me.is_none() {
            plan.thigh_wand = Some(need(Landmark::ThighWand, "the knee chord construction")?);
            plan.knee_offset = width_offset(options, trial, side, true)?;
            constructions.push(format!(
                "knee centre: chord construction (Plug-in Gait) from {} and {}, {:.4} m from the marker",
                res.labels[Landmark::LateralEpicondyle as usize],
                res.labels[Landmark::ThighWand as usize],
                plan.knee_offset
            ));
        } else {
            constructions.push("knee centre: middle of the epicondyles".into());
        }
    }
    if !calibrated[1] {
        plan.lm = Some(need(Landmark::LateralMalleolus, "the shank")?);
        plan.mm = res.get(Landmark::MedialMalleolus);
        if plan.mm.is_none() {
            plan.shank_wand = Some(need(Landmark::ShankWand, "the ankle chord construction")?);
            plan.ankle_offset = width_offset(options, trial, side, false)?;
            constructions.push(format!(
                "ankle centre: chord construction (Plug-in Gait) from {} and {}, {:.4} m from the marker",
                res.labels[Landmark::LateralMalleolus as usize],
                res.labels[Landmark::ShankWand as usize],
                plan.ankle_offset
            ));
        } else {
            constructions.push("ankle centre: middle of the malleoli".into());
        }
        plan.fh = res.get(Landmark::FibulaHead);
        if plan.fh.is_none() {
            constructions.push(
                "shank u: normal to the plane of the knee axis (epicondyles) and the ankle centre (no fibula head)".into(),
            );
        }
    }
    if !calibrated[0] {
        plan.cal = Some(need(Landmark::Calcaneus, "the foot")?);
        plan.mh1 = Some(need(Landmark::FirstMetatarsalHead, "the foot")?);
        plan.mh5 = res.get(Landmark::FifthMetatarsalHead);
        if plan.mh5.is_none() {
            constructions.push(
                "foot: rD at the toe marker, w along the ankle axis (no 5th metatarsal head)"
                    .into(),
            );
        }
    }
    Ok(LowerSetup {
        plan,
        constructions,
        dims,
    })
}

fn check_limb_points(set: &MarkerSet) -> Result<(), ModelError> {
    let _ = set;
    Ok(())
}

fn build(
    motion: &MarkerTrajectories,
    static_trial: Option<&MarkerTrajectories>,
    set: &MarkerSet,
    side: Side,
    options: &Options,
) -> Result<SideTrial, ModelError> {
    check_limb_points(set)?;
    let (mass, mass_src) = body_mass_of(options, motion)?;
    let sex = sex_of(options, motion);
    let mut built = match set.limb() {
        Limb::Lower => build_lower(
            motion,
            static_trial,
            set,
            side,
            options,
            (mass, mass_src),
            sex,
        ),
        Limb::Upper => {
            if static_trial.is_some() {
                return Err(ModelError::MarkerSetInvalid {
                    set: set.name().into(),
                    reason: "static calibration is implemented for the lower limb only".into(),
                });
            }
            build_upper(motion, set, side, options, (mass, mass_src), sex)
        }
    }?;
    // what the conversion from a file assumed comes first
    if !motion.notes.is_empty() {
        let mut notes = motion.notes.clone();
        notes.append(&mut built.report.notes);
        built.report.notes = notes;
    }
    Ok(built)
}

/// Runs the per-frame construction over the frames of `src`.
fn run_frames<P: Copy>(
    src: &mut Source<'_>,
    mut points: impl FnMut(&Source<'_>, usize) -> Result<P, FrameError>,
    mut q: impl FnMut(&P) -> Result<[NaturalCoordinates; 4], FrameError>,
    mut sink: impl FnMut(usize, &Source<'_>, &P, &[NaturalCoordinates; 4]),
) -> Result<(), ModelError> {
    for f in 0..src.traj.n_frames() {
        let to_err = |e: FrameError| ModelError::Degenerate {
            segment: e.segment,
            frame: f,
            reason: e.reason,
        };
        src.load(f);
        let p = points(src, f).map_err(to_err)?;
        let qs = q(&p).map_err(to_err)?;
        sink(f, src, &p, &qs);
    }
    Ok(())
}

fn build_lower(
    motion: &MarkerTrajectories,
    static_trial: Option<&MarkerTrajectories>,
    set: &MarkerSet,
    side: Side,
    options: &Options,
    mass: (f64, &'static str),
    sex: (Sex, &'static str),
) -> Result<SideTrial, ModelError> {
    let mut notes = Vec::new();
    // With a static trial: build it first, then calibrate the segments that have clusters.
    let mut calibrated: [Option<Calibrated>; 4] = Default::default();
    let mut dims_static = None;
    if let Some(st) = static_trial {
        let rs = prepare(st, set, side, options, false)?;
        let setup = lower_plan(st, &rs, set, side, options, sex.0, None, [false; 4])?;
        let dims_c = contra_dimensions(&setup.dims, st, side, options);
        dims_static = Some((setup.dims, dims_c));
        let mut cols = used_columns_lower(&setup.plan);
        cols.extend(
            rs.res
                .clusters
                .iter()
                .flatten()
                .flatten()
                .filter_map(|e| match e {
                    ResolvedEntry::Marker(k) => Some(*k),
                    ResolvedEntry::Computed(_) => None,
                }),
        );
        let mut src = Source::new(st, rs.t, &cols);
        let mut frames: Vec<LowerPoints> = Vec::with_capacity(st.n_frames());
        let mut clusters_at: Vec<Vec<Vec<V>>> = vec![Vec::new(); 4];
        run_frames(
            &mut src,
            |s, f| setup.plan.points(s, f),
            |p| setup.plan.q(p),
            |f, s, p, _| {
                frames.push(*p);
                for (i, c) in clusters_at.iter_mut().enumerate() {
                    if let Some(cl) = &rs.res.clusters[i] {
                        c.push(setup.plan.cluster(s, f, cl, p));
                    }
                }
            },
        )?;
        for (i, slot) in calibrated.iter_mut().enumerate() {
            let Some(cluster) = rs.res.clusters[i].clone() else {
                continue;
            };
            let seg = segment_name(Limb::Lower, i + 1);
            let pts_of = |p: &LowerPoints| -> Vec<V> {
                match i {
                    0 => p.foot.to_vec(),
                    1 => p.shank.to_vec(),
                    2 => p.thigh.to_vec(),
                    _ => p.pelvis.to_vec(),
                }
            };
            let _ = &cluster;
            let clusters = std::mem::take(&mut clusters_at[i]);
            *slot = Some(calibrate(
                seg,
                &clusters,
                &frames.iter().map(pts_of).collect::<Vec<_>>(),
            )?);
        }
        notes.push(format!(
            "static calibration on {} frames; hip regression with the static trial's pelvic dimensions",
            st.n_frames()
        ));
    }
    let is_cal = [0, 1, 2, 3].map(|i| calibrated[i].is_some());
    let r = prepare(motion, set, side, options, is_cal.iter().any(|&c| c))?;
    let mut setup = lower_plan(motion, &r, set, side, options, sex.0, dims_static, is_cal)?;
    for (i, c) in calibrated.into_iter().enumerate() {
        if let Some(mut c) = c {
            // cluster markers of the motion trial (the static's columns differ)
            c.cluster = r.res.clusters[i].clone().ok_or(ModelError::Calibration {
                segment: segment_name(Limb::Lower, i + 1),
                reason: "no cluster in the motion trial".into(),
            })?;
            setup.plan.calibrated[i] = Some(c);
        }
    }
    let n = motion.n_frames();
    // Markers attached to each segment.
    let default_markers: [Vec<Landmark>; 4] = [
        vec![
            Landmark::Calcaneus,
            Landmark::FirstMetatarsalHead,
            Landmark::FifthMetatarsalHead,
        ],
        vec![
            Landmark::FibulaHead,
            Landmark::LateralMalleolus,
            Landmark::MedialMalleolus,
            Landmark::ShankWand,
        ],
        vec![
            Landmark::GreaterTrochanter,
            Landmark::LateralEpicondyle,
            Landmark::MedialEpicondyle,
            Landmark::ThighWand,
        ],
        vec![Landmark::Asis, Landmark::Psis],
    ];
    let seg_cols: Vec<Vec<usize>> = (0..4)
        .map(|i| {
            r.res.segment_markers[i].clone().unwrap_or_else(|| {
                let mut v = Vec::new();
                for &lm in &default_markers[i] {
                    if let Some(k) = r.res.get(lm)
                        && !v.contains(&k)
                    {
                        v.push(k);
                    }
                    if lm.bilateral()
                        && let Some(k) = r.res.get_contra(lm)
                    {
                        v.push(k);
                    }
                }
                v
            })
        })
        .collect();
    let names = ["hip", "knee", "ankle", "lumbar", "contralateral hip"];
    let used: Vec<usize> = used_columns_lower(&setup.plan);
    let cols: Vec<usize> = used
        .iter()
        .chain(seg_cols.iter().flatten())
        .copied()
        .collect();
    let mut src = Source::new(motion, r.t, &cols);
    let mut out = Outputs::new(n, 5, seg_cols, used);
    out.check_always = setup.plan.calibrated.iter().any(Option::is_some);
    let compat = options.compat;
    let mut scs_sum = [Matrix3::<f64>::zeros(); 4];
    let has_mh5 = setup.plan.mh5.is_some() || setup.plan.calibrated[0].is_some();
    // the inertia mapping's mean rotation, from up to about 1,000 evenly spaced frames
    let stride = n.div_ceil(1024).max(1);
    run_frames(
        &mut src,
        |s, f| setup.plan.points(s, f),
        |p| setup.plan.q(p),
        |f, s, p, q| {
            out.frame(
                f,
                s,
                q,
                &[
                    p.pelvis[3],
                    p.thigh[2],
                    p.shank[2],
                    p.pelvis[5],
                    p.pelvis[4],
                ],
            );
            if compat == Compat::Correct && f % stride == 0 {
                // the paper's pelvic axes (ISB) and foot axes, for the inertia mapping
                let rp = if finite_m(&p.pelvis_isb) {
                    Some(p.pelvis_isb)
                } else {
                    pelvic_frame(p.pelvis[0], p.pelvis[1], p.pelvis[2], PelvicAxes::Isb)
                        .map(|f| f.1)
                };
                if let Some(rp) = rp
                    && let Some(t) = tuv_rotation(&q[3])
                {
                    scs_sum[3] += t.transpose() * rp;
                }
                let [cal, mh1, mh5] = p.foot;
                if has_mh5
                    && let Ok(y) = unit_cross(mh5 - cal, mh1 - cal)
                    && let Some(t) = tuv_rotation(&q[0])
                {
                    let x = q[0].u;
                    if let Ok(y) = unit(y - x * x.dot(&y), 1.0) {
                        let scs = Matrix3::from_columns(&[x, y, x.cross(&y)]);
                        scs_sum[0] += t.transpose() * scs;
                    }
                }
            }
        },
    )?;
    finish(
        motion,
        set,
        side,
        Limb::Lower,
        &r,
        out,
        names,
        [
            SegmentKind::Foot,
            SegmentKind::Shank,
            SegmentKind::Thigh,
            SegmentKind::Pelvis,
        ],
        scs_sum,
        mass,
        sex,
        compat,
        setup.constructions,
        Some(setup.dims),
        is_cal,
        notes,
    )
}

fn used_columns_lower(p: &LowerPlan) -> Vec<usize> {
    let mut v: Vec<usize> = [
        p.asis.map(|a| a.0),
        p.asis.map(|a| a.1),
        p.psis.map(|a| a.0),
        p.psis.map(|a| a.1),
        p.sacrum,
        p.le,
        p.me,
        p.thigh_wand,
        p.lm,
        p.mm,
        p.shank_wand,
        p.fh,
        p.cal,
        p.mh1,
        p.mh5,
    ]
    .into_iter()
    .flatten()
    .collect();
    for c in p.calibrated.iter().flatten() {
        for e in &c.cluster {
            if let ResolvedEntry::Marker(k) = e {
                v.push(*k);
            }
        }
    }
    v.sort_unstable();
    v.dedup();
    v
}

/// Static calibration of one segment: mean local coordinates of its points in the
/// cluster's technical frame (the cluster of the first complete frame, refined to the mean
/// shape).
fn calibrate(
    segment: &'static str,
    clusters: &[Vec<V>],
    points: &[Vec<V>],
) -> Result<Calibrated, ModelError> {
    let complete = |c: &Vec<V>| c.iter().all(finite);
    let Some(first) = clusters.iter().position(complete) else {
        return Err(ModelError::Calibration {
            segment,
            reason: "its cluster is never complete in the static trial".into(),
        });
    };
    let mut reference = clusters[first].clone();
    let mut local = vec![V::zeros(); points[first].len()];
    for _pass in 0..2 {
        let mut sum_ref = vec![V::zeros(); reference.len()];
        let mut sum_pts = vec![V::zeros(); local.len()];
        let mut count = vec![0usize; local.len()];
        let mut n = 0usize;
        for (c, p) in clusters.iter().zip(points) {
            if !complete(c) {
                continue;
            }
            let Some((r, t)) = rigid_fit(&reference, c) else {
                return Err(ModelError::Calibration {
                    segment,
                    reason: "its cluster markers are collinear".into(),
                });
            };
            n += 1;
            for (s, x) in sum_ref.iter_mut().zip(c) {
                *s += r.transpose() * (x - t);
            }
            for ((s, k), x) in sum_pts.iter_mut().zip(count.iter_mut()).zip(p) {
                if finite(x) {
                    *s += r.transpose() * (x - t);
                    *k += 1;
                }
            }
        }
        reference = sum_ref.into_iter().map(|s| s / n as f64).collect();
        local = sum_pts
            .into_iter()
            .zip(&count)
            .map(|(s, &k)| if k > 0 { s / k as f64 } else { NAN3 })
            .collect();
    }
    Ok(Calibrated {
        cluster: Vec::new(),
        reference,
        points: local,
    })
}

fn tuv_rotation(q: &NaturalCoordinates) -> Option<Matrix3<f64>> {
    let x = q.u;
    let z = unit_cross(x, q.v()).ok()?;
    if !finite(&z) {
        return None;
    }
    Some(Matrix3::from_columns(&[x, z.cross(&x), z]))
}

/// Everything the per-frame pass produces, filled frame by frame in one pass over the
/// markers (the trajectories are read once, row by row).
struct Outputs {
    q: [Vec<NaturalCoordinates>; 4],
    centres: Vec<Vec<V>>,
    markers: [Vec<V>; 4],
    seg_cols: Vec<Vec<usize>>,
    used: Vec<usize>,
    open: Vec<Option<usize>>,
    missing: Vec<Vec<Range<usize>>>,
    q_open: [Option<usize>; 4],
    incomplete: [Vec<Range<usize>>; 4],
    /// Check every used marker on every frame (calibrated segments: a cluster fit skips a
    /// missing marker, so a finite `Q` does not prove all markers were there). Otherwise
    /// only frames with a NaN `Q` are checked: every used marker enters a `Q`, and NaN
    /// propagates.
    check_always: bool,
}

impl Outputs {
    fn new(n: usize, n_centres: usize, seg_cols: Vec<Vec<usize>>, used: Vec<usize>) -> Self {
        let markers = [0, 1, 2, 3].map(|i| with_frames(n * seg_cols[i].len()));
        Self {
            q: [0, 1, 2, 3].map(|_| with_frames(n)),
            centres: (0..n_centres).map(|_| with_frames(n)).collect(),
            markers,
            open: vec![None; used.len()],
            missing: vec![Vec::new(); used.len()],
            q_open: [None; 4],
            incomplete: Default::default(),
            check_always: false,
            seg_cols,
            used,
        }
    }

    #[inline]
    fn frame(&mut self, f: usize, src: &Source<'_>, q: &[NaturalCoordinates; 4], centres: &[V]) {
        let mut all_finite = true;
        for (i, (s, q)) in self.q.iter_mut().zip(q).enumerate() {
            s.push(*q);
            // NaN and infinities propagate through the sum
            let bad = !q.to_array().iter().sum::<f64>().is_finite();
            all_finite &= !bad;
            match (bad, self.q_open[i]) {
                (true, None) => self.q_open[i] = Some(f),
                (false, Some(s)) => {
                    self.incomplete[i].push(s..f);
                    self.q_open[i] = None;
                }
                _ => {}
            }
        }
        for (c, v) in self.centres.iter_mut().zip(centres) {
            c.push(*v);
        }
        for (m, cols) in self.markers.iter_mut().zip(&self.seg_cols) {
            for &k in cols {
                m.push(src.p(f, k));
            }
        }
        if all_finite && !self.check_always && self.open.iter().all(Option::is_none) {
            return;
        }
        for (j, &k) in self.used.iter().enumerate() {
            let bad = !finite(&src.traj.position(f, k));
            match (bad, self.open[j]) {
                (true, None) => self.open[j] = Some(f),
                (false, Some(s)) => {
                    self.missing[j].push(s..f);
                    self.open[j] = None;
                }
                _ => {}
            }
        }
    }

    fn close(&mut self, n: usize) {
        for (j, o) in self.open.iter_mut().enumerate() {
            if let Some(s) = o.take() {
                self.missing[j].push(s..n);
            }
        }
        for (i, o) in self.q_open.iter_mut().enumerate() {
            if let Some(s) = o.take() {
                self.incomplete[i].push(s..n);
            }
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn finish(
    motion: &MarkerTrajectories,
    set: &MarkerSet,
    side: Side,
    limb: Limb,
    r: &Resolved,
    mut out: Outputs,
    names: [&'static str; 5],
    kinds: [SegmentKind; 4],
    scs_sum: [Matrix3<f64>; 4],
    (mass, mass_src): (f64, &'static str),
    (sex, sex_src): (Sex, &'static str),
    compat: Compat,
    mut constructions: Vec<String>,
    dims: Option<PelvicDimensions>,
    calibrated: [bool; 4],
    mut notes: Vec<String>,
) -> Result<SideTrial, ModelError> {
    let n = motion.n_frames();
    out.close(n);
    let qs = std::mem::take(&mut out.q);
    // Missing markers and incomplete segments.
    let missing: Vec<MissingMarker> = out
        .used
        .iter()
        .zip(std::mem::take(&mut out.missing))
        .filter(|(_, frames)| !frames.is_empty())
        .map(|(&k, frames)| MissingMarker {
            label: motion.labels[k].clone(),
            frames,
        })
        .collect();
    let incomplete: Vec<IncompleteSegment> = std::mem::take(&mut out.incomplete)
        .into_iter()
        .enumerate()
        .filter_map(|(i, frames)| {
            (!frames.is_empty()).then(|| IncompleteSegment {
                segment: i + 1,
                name: segment_name(limb, i + 1),
                frames,
            })
        })
        .collect();
    // Lengths.
    let mut segment_length = [0.0; 4];
    let mut length_range = [0.0; 4];
    for i in 0..4 {
        let (mut s, mut k, mut lo, mut hi) = (0.0, 0usize, f64::INFINITY, f64::NEG_INFINITY);
        for q in &qs[i] {
            let l = q.v().norm();
            if l.is_finite() {
                s += l;
                k += 1;
                lo = lo.min(l);
                hi = hi.max(l);
            }
        }
        if k == 0 {
            return Err(ModelError::NoUsableFrame {
                what: format!(
                    "the {} (every frame has a missing marker)",
                    segment_name(limb, i + 1)
                ),
                markers: "see the marker set".into(),
            });
        }
        segment_length[i] = s / k as f64;
        length_range[i] = hi - lo;
    }
    // Inertial parameters.
    let mut inertia_rotation = [0.0; 4];
    let mut inertial = Vec::with_capacity(4);
    for i in 0..4 {
        let p = dumas2007(kinds[i], sex).scaled(mass, segment_length[i]);
        let rot = if compat == Compat::Correct && scs_sum[i] != Matrix3::zeros() {
            nearest_rotation(&scs_sum[i]).unwrap_or_else(Matrix3::identity)
        } else {
            Matrix3::identity()
        };
        inertia_rotation[i] = ((rot.trace() - 1.0) / 2.0).clamp(-1.0, 1.0).acos();
        inertial.push(rotate(&p, &rot));
    }
    if limb == Limb::Upper {
        notes.push("thorax inertia: the torso row of Dumas et al. 2007 scaled by the thorax length (cervical to thoracic centre)".into());
    }
    // Segments.
    let mut segments = Vec::with_capacity(5);
    segments.push(Segment {
        q: filled(n, NaturalCoordinates::from_array([0.0; 12])),
        inertial: None,
        markers: Markers::empty(),
    });
    for (i, (q, positions)) in qs
        .into_iter()
        .zip(std::mem::take(&mut out.markers))
        .enumerate()
    {
        segments.push(Segment {
            q,
            inertial: Some(inertial[i]),
            markers: Markers {
                n_markers: out.seg_cols[i].len(),
                positions,
            },
        });
    }
    let trial = Trial::new(segments, filled(n, V::zeros()), filled(n, V::zeros()))?;
    let substitutions = r
        .res
        .substituted
        .iter()
        .map(|(a, b)| format!("{a} ← {b} ({})", r.res.labels[*a as usize]))
        .collect();
    if sex_src == "default" {
        notes.push("sex not given: the male tables are used".into());
    }
    constructions.shrink_to_fit();
    Ok(SideTrial {
        side,
        trial,
        rotation: r.rotation,
        mirrored: side == Side::Left,
        centres: names
            .into_iter()
            .zip(out.centres)
            .map(|(name, points)| CentreSeries { name, points })
            .collect(),
        report: BuildReport {
            marker_set: set.name().into(),
            side,
            limb,
            n_frames: n,
            substitutions,
            constructions,
            missing,
            incomplete,
            pelvic_dimensions: dims,
            body_mass: (mass, mass_src),
            sex: (sex, sex_src),
            segment_length,
            length_range,
            inertia_rotation,
            calibrated: (0..4).filter(|&i| calibrated[i]).map(|i| i + 1).collect(),
            orientation: r.orientation.clone(),
            notes,
        },
    })
}

fn build_upper(
    motion: &MarkerTrajectories,
    set: &MarkerSet,
    side: Side,
    options: &Options,
    mass: (f64, &'static str),
    sex: (Sex, &'static str),
) -> Result<SideTrial, ModelError> {
    let r = prepare(motion, set, side, options, false)?;
    let res = &r.res;
    let need = |lm: Landmark, by: &str| require(res, set, lm, by);
    let mut constructions = Vec::new();
    let (c7, ij) = (
        need(Landmark::C7, "the thorax")?,
        need(Landmark::IncisuraJugularis, "the thorax")?,
    );
    let shoulder = match options.shoulder {
        ShoulderMethod::Marker => {
            constructions.push("shoulder centre: the marker set's shoulder_centre point".into());
            ShoulderSource::Marker(need(
                Landmark::ShoulderCentre,
                "the shoulder centre (ShoulderMethod::Marker)",
            )?)
        }
        ShoulderMethod::Dumas2007 => {
            constructions.push(
                "shoulder centre: Dumas et al. 2007 from the acromion (thorax frame with the middle of T8 and the xiphoid for the lumbar centre)".into(),
            );
            ShoulderSource::Acromion(need(
                Landmark::Acromion,
                "the shoulder centre (Dumas et al. 2007)",
            )?)
        }
    };
    constructions.push(match options.cervical {
        CervicalMethod::MidC7Jugular => {
            "cervical centre: middle of C7 and incisura jugularis".into()
        }
        CervicalMethod::Dumas2007 => "cervical centre: Dumas et al. 2007".into(),
    });
    let thorax_width = mean_over_frames(motion, "thorax width", "C7, incisura jugularis", |f| {
        (motion.position(f, c7) - motion.position(f, ij)).norm()
    })?;
    let plan = UpperPlan {
        c7,
        ij,
        t8: need(Landmark::T8, "the thorax")?,
        px: need(Landmark::Xiphoid, "the thorax")?,
        cervical: options.cervical,
        shoulder,
        le: need(Landmark::LateralEpicondyle, "the arm")?,
        me: need(Landmark::MedialEpicondyle, "the arm")?,
        us: need(Landmark::UlnarStyloid, "the forearm")?,
        rs: need(Landmark::RadialStyloid, "the forearm")?,
        mc2: need(Landmark::SecondMetacarpalHead, "the hand")?,
        mc5: need(Landmark::FifthMetacarpalHead, "the hand")?,
        sex: sex.0,
        thorax_width,
    };
    let n = motion.n_frames();
    let mut used = vec![
        plan.c7, plan.ij, plan.t8, plan.px, plan.le, plan.me, plan.us, plan.rs, plan.mc2, plan.mc5,
    ];
    used.push(match plan.shoulder {
        ShoulderSource::Marker(k) | ShoulderSource::Acromion(k) => k,
    });
    used.sort_unstable();
    used.dedup();
    let default_markers: [Vec<usize>; 4] = [
        vec![plan.mc2, plan.mc5],
        vec![plan.us, plan.rs],
        [
            res.get(Landmark::GreaterTubercle),
            Some(plan.le),
            Some(plan.me),
        ]
        .into_iter()
        .flatten()
        .collect(),
        vec![plan.c7, plan.ij, plan.t8, plan.px],
    ];
    let seg_cols: Vec<Vec<usize>> = (0..4)
        .map(|i| {
            res.segment_markers[i]
                .clone()
                .unwrap_or_else(|| default_markers[i].clone())
        })
        .collect();
    let names = ["shoulder", "elbow", "wrist", "cervical", "thoracic"];
    let cols: Vec<usize> = used
        .iter()
        .chain(seg_cols.iter().flatten())
        .copied()
        .collect();
    let mut src = Source::new(motion, r.t, &cols);
    let mut out = Outputs::new(n, 5, seg_cols, used);
    run_frames(
        &mut src,
        |s, f| plan.points(s, f),
        UpperPlan::q,
        |f, s, p, q| {
            out.frame(
                f,
                s,
                q,
                &[p.arm[3], p.arm[2], p.forearm[2], p.thorax[4], p.thorax[5]],
            )
        },
    )?;
    finish(
        motion,
        set,
        side,
        Limb::Upper,
        &r,
        out,
        names,
        [
            SegmentKind::Hand,
            SegmentKind::Forearm,
            SegmentKind::Arm,
            SegmentKind::Torso,
        ],
        [Matrix3::zeros(); 4],
        mass,
        sex,
        options.compat,
        constructions,
        None,
        [false; 4],
        Vec::new(),
    )
}
