//! The hip joint centre by a functional method: SCoRE (Ehrig et al. 2006, as the project's
//! [`kid3d_rigid::functional::score`]) between the pelvis and the thigh over a functional
//! trial (e.g. star-arc movements of the hip).
//!
//! The pelvis pose at each frame is its ISB pelvic frame (see [`crate::centres`]); the thigh
//! pose is the least-squares rigid fit of its markers (3 or more: the marker set's thigh
//! cluster when it has one without computed points, else its thigh markers, else the
//! epicondyles, the thigh wand and the greater trochanter that the set names) to their
//! positions at the first complete frame. SCoRE's centre in the pelvis' frame is the hip
//! centre, ready for [`crate::HipMethod::InPelvis`]. Frames with a missing marker are left
//! out.
//!
//! ```
//! use kid3d_model::{functional::functional_hip, MarkerSet, Options, Side};
//! use kid3d_model::testing::{walk, pelvic_dimensions};
//! use kid3d_model::centres::HipRegression;
//! let trial = walk(200, false).markers;
//! let set = MarkerSet::bundled("hbm2")?;
//! let f = functional_hip(&trial, &set, Side::Right, &Options::default())?;
//! // the walker's hips are where Harrington et al. 2007 put them
//! let truth = HipRegression::Harrington.right_hip(&pelvic_dimensions(), kid3d_model::Sex::Male)?;
//! assert!((f.centre - truth).norm() < 1e-9);
//! # Ok::<(), kid3d_model::ModelError>(())
//! ```

use nalgebra::{Matrix4, Vector3};

use kid3d_rigid::functional::score;

use crate::build::lab_to_ics;
use crate::centres::{PelvicAxes, pelvic_frame};
use crate::error::ModelError;
use crate::geometry::rigid_fit;
use crate::input::{MarkerTrajectories, Side};
use crate::markerset::{Landmark, Limb, MarkerSet, ResolvedEntry};
use crate::options::{Options, PelvicPoints};

type V = Vector3<f64>;

/// A functional hip centre.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FunctionalHip {
    /// The side.
    pub side: Side,
    /// The centre in the side's ISB pelvic frame (m; a left hip mirrored, `z > 0`).
    pub centre: V,
    /// SCoRE's residual RMS (m): how far the motion is from a ball joint's.
    pub residual_rms: f64,
    /// SCoRE's conditioning `s₆/s₁`.
    pub conditioning: f64,
    /// Frames used.
    pub frames: usize,
}

impl FunctionalHip {
    /// Hip points with this centre on the side built and its mirror image on the other.
    pub fn symmetric(&self) -> PelvicPoints {
        PelvicPoints {
            ipsilateral: self.centre,
            contralateral: V::new(self.centre.x, self.centre.y, -self.centre.z),
            axes: PelvicAxes::Isb,
        }
    }
}

/// Hip points from the functional centres of both sides, for building side `side`.
pub fn both_functional(right: &FunctionalHip, left: &FunctionalHip, side: Side) -> PelvicPoints {
    let (i, c) = match side {
        Side::Right => (right.centre, left.centre),
        Side::Left => (left.centre, right.centre),
    };
    PelvicPoints {
        ipsilateral: i,
        contralateral: V::new(c.x, c.y, -c.z),
        axes: PelvicAxes::Isb,
    }
}

/// The hip centre of `side` by SCoRE over `trial` (see the module docs).
///
/// # Errors
/// [`ModelError::MarkerSetInvalid`] for a set that is not a lower-limb set or has fewer
/// than 3 thigh markers; [`ModelError::MissingLabel`] for a label the trial lacks;
/// [`ModelError::Functional`] when SCoRE fails (too few frames, poor excitation).
pub fn functional_hip(
    trial: &MarkerTrajectories,
    set: &MarkerSet,
    side: Side,
    options: &Options,
) -> Result<FunctionalHip, ModelError> {
    if set.limb() != Limb::Lower {
        return Err(ModelError::MarkerSetInvalid {
            set: set.name().into(),
            reason: "a functional hip needs a lower-limb set".into(),
        });
    }
    trial.validate()?;
    let res = set.resolve_with(trial, side, true)?;
    let (rotation, _) = lab_to_ics(trial, set, &options.orientation)?;
    let m = nalgebra::Matrix3::from_diagonal(&V::new(
        1.0,
        1.0,
        if side == Side::Left { -1.0 } else { 1.0 },
    ));
    let t = m * rotation;
    let missing = |lm: Landmark| ModelError::MarkerSetInvalid {
        set: set.name().into(),
        reason: format!("a functional hip needs the point {lm}"),
    };
    let asis = res
        .get(Landmark::Asis)
        .ok_or_else(|| missing(Landmark::Asis))?;
    let asis_c = res
        .get_contra(Landmark::Asis)
        .ok_or_else(|| missing(Landmark::Asis))?;
    let back: Vec<usize> = match (res.get(Landmark::Psis), res.get_contra(Landmark::Psis)) {
        (Some(a), Some(b)) => vec![a, b],
        _ => vec![
            res.get(Landmark::Sacrum)
                .ok_or_else(|| missing(Landmark::Psis))?,
        ],
    };
    let thigh: Vec<usize> = match &res.clusters[2] {
        Some(c) if c.iter().all(|e| matches!(e, ResolvedEntry::Marker(_))) => c
            .iter()
            .map(|e| match e {
                ResolvedEntry::Marker(k) => *k,
                ResolvedEntry::Computed(_) => unreachable!(),
            })
            .collect(),
        _ => match &res.segment_markers[2] {
            Some(v) if v.len() >= 3 => v.clone(),
            _ => [
                Landmark::LateralEpicondyle,
                Landmark::MedialEpicondyle,
                Landmark::ThighWand,
                Landmark::GreaterTrochanter,
            ]
            .iter()
            .filter_map(|&lm| res.get(lm))
            .collect(),
        },
    };
    if thigh.len() < 3 {
        return Err(ModelError::MarkerSetInvalid {
            set: set.name().into(),
            reason: format!(
                "a functional hip needs 3 thigh markers, the set gives {}",
                thigh.len()
            ),
        });
    }
    let p = |f: usize, k: usize| t * trial.position(f, k);
    let finite = |v: &V| v.iter().all(|x| x.is_finite());
    let mut reference: Option<Vec<V>> = None;
    let (mut ti, mut tj) = (Vec::new(), Vec::new());
    for f in 0..trial.n_frames() {
        let cl: Vec<V> = thigh.iter().map(|&k| p(f, k)).collect();
        let rear = back.iter().map(|&k| p(f, k)).sum::<V>() / back.len() as f64;
        let (a, ac) = (p(f, asis), p(f, asis_c));
        if !cl.iter().all(finite) || !finite(&rear) || !finite(&a) || !finite(&ac) {
            continue;
        }
        let Some((o, r)) = pelvic_frame(a, ac, rear, PelvicAxes::Isb) else {
            continue;
        };
        let reference = reference.get_or_insert_with(|| cl.clone());
        let Some((rt, tt)) = rigid_fit(reference, &cl) else {
            continue;
        };
        ti.push(pose(&r, &o));
        tj.push(pose(&rt, &tt));
    }
    let frames = ti.len();
    let c = score(&ti, &tj).map_err(|source| ModelError::Functional {
        joint: "hip",
        source,
    })?;
    Ok(FunctionalHip {
        side,
        centre: c.rc_i,
        residual_rms: c.residual_rms,
        conditioning: c.conditioning(),
        frames,
    })
}

fn pose(r: &nalgebra::Matrix3<f64>, t: &V) -> Matrix4<f64> {
    kid3d_rigid::homogeneous::from_parts(r, t)
}
