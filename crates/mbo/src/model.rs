//! The model of a kinematic chain, built from a trial as the toolbox does
//! (`Multibody_Optimisation_*`, section "Model parameters"): per segment the constant
//! parameters `(L, α, β, γ)` and the markers' non-orthogonal coordinates `nM`, per joint the
//! constraint equations with their constants, all from the **mean over frames of the input
//! `Q`** (REFERENCE.md, defect 6).
//!
//! For segment `i` over the `n` frames of the initial guess:
//!
//! * `L = mean |rP − rD|`, `α = mean acosd(v·w/|v|)`, `β = mean acosd(u·w)`,
//!   `γ = mean acosd(u·v/|v|)` (degrees, then `cos α = cosd(α)` etc.);
//! * `nM_j = mean Vnop(r_j − rP; u, v, w)`, the marker in the basis `(u, v, w)` with origin
//!   `rP`, averaged over the frames where the marker is present (no NaN);
//! * for a virtual-marker joint centre (the hip/shoulder):
//!   `nV = mean Vnop(rP_d − rP_p; u_p, v_p, w_p)`.
//!
//! The chain is the trial's segments `1, 2, …` (segment 0, the force plate or wheel, is not
//! part of it); joint `k` (1 = ankle/wrist) articulates segment `k + 1` (proximal) with
//! segment `k` (distal).

use std::sync::Arc;

use nalgebra::{Matrix3, Vector3};

use kid3d_natcoord::basis::{self, FrameKind, SegmentParameters};
use kid3d_natcoord::{NatCoordError, NaturalCoordinates, Trial};
use kid3d_rigid::vector::vnop;

use crate::MboError;
use crate::joint_model::{
    Axis, DotConstraint, JointCentre, JointConstraint, JointModel, StandardJoint,
};

/// The joint models of the toolbox's four functions, for the 4-segment chains (foot/hand,
/// shank/forearm, thigh/arm, pelvis/thorax).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Chain {
    /// `Multibody_Optimisation_NNN`: no joint constraint (6 DoF at each joint).
    Nnn,
    /// `Multibody_Optimisation_SSS`: spherical ankle/wrist (at `rD` of the shank/forearm),
    /// knee/elbow (at `rD` of the thigh/arm) and hip/shoulder (at the virtual marker).
    Sss,
    /// `Multibody_Optimisation_UHS` (lower limb): universal ankle (`w₃·u₂ = cos β₃`), hinge knee
    /// (`w₄·v₃ = L₃ cos α₄`, `w₄·u₃ = cos β₄`), spherical hip.
    Uhs,
    /// `Multibody_Optimisation_UUS` (upper limb): universal wrist (`w₃·u₂ = cos β₃`), universal
    /// elbow (`w₄·v₃ = L₃ cos α₄`), spherical shoulder.
    Uus,
}

impl Chain {
    /// The joint models, distal to proximal.
    pub fn joint_models(self) -> [JointModel; 3] {
        match self {
            Chain::Nnn => [JointModel::Free, JointModel::Free, JointModel::Free],
            Chain::Sss => [
                JointModel::spherical(),
                JointModel::spherical(),
                JointModel::spherical_virtual(),
            ],
            Chain::Uhs => [
                JointModel::toolbox_universal_ankle(),
                JointModel::toolbox_hinge_knee(),
                JointModel::spherical_virtual(),
            ],
            Chain::Uus => [
                JointModel::toolbox_universal_ankle(),
                JointModel::toolbox_universal_elbow(),
                JointModel::spherical_virtual(),
            ],
        }
    }

    /// `"NNN"`, `"SSS"`, `"UHS"` or `"UUS"`.
    pub fn name(self) -> &'static str {
        match self {
            Chain::Nnn => "NNN",
            Chain::Sss => "SSS",
            Chain::Uhs => "UHS",
            Chain::Uus => "UUS",
        }
    }
}

/// The constant geometry of one segment of the chain.
#[derive(Clone, Debug, PartialEq)]
pub struct SegmentModel {
    /// The trial's segment index.
    pub segment: usize,
    /// `L` and the cosines of `α, β, γ` (from the mean angles).
    pub parameters: SegmentParameters,
    /// The mean angles `[α, β, γ]` in degrees, as the toolbox stores them.
    pub angles_deg: [f64; 3],
    /// The markers' coordinates `nM_j` in `(u, v, w)` with origin `rP`.
    pub markers: Vec<Vector3<f64>>,
    /// The weight of each marker in the objective (default 1).
    pub weights: Vec<f64>,
}

impl SegmentModel {
    /// The toolbox's `B` (the matrix `Buv` of the mean parameters).
    pub fn basis(&self) -> Matrix3<f64> {
        self.parameters.buv()
    }
}

/// One joint of the model.
#[derive(Clone, Debug)]
pub struct ModelJoint {
    /// The model chosen.
    pub model: JointModel,
    /// The constraint equations (`None` for [`JointModel::Free`]).
    pub constraint: Option<Arc<dyn JointConstraint>>,
    /// The joint centre's coordinates in the proximal basis (`nV` for a virtual marker,
    /// `(0, −1, 0)` for the proximal endpoint; `None` when there is no point constraint).
    pub centre: Option<Vector3<f64>>,
}

/// A kinematic chain: segment geometry and joint constraints.
///
/// ```
/// # fn trial() -> kid3d_natcoord::Trial { kid3d_synth::sss::sss_trial(3, 0.0, 1).trial }
/// use kid3d_mbo::{Chain, Model};
/// let model = Model::toolbox(&trial(), Chain::Sss).unwrap();
/// assert_eq!(model.segments().len(), 4);
/// assert_eq!(model.n_joint_equations(), 9);
/// ```
#[derive(Clone, Debug)]
pub struct Model {
    segments: Vec<SegmentModel>,
    joints: Vec<ModelJoint>,
}

/// Octave's `acosd`: `acos(x) · 180 / π` (argument clamped to `[−1, 1]`).
#[inline]
fn acosd(x: f64) -> f64 {
    x.clamp(-1.0, 1.0).acos() * 180.0 / std::f64::consts::PI
}

/// Octave's `cosd`: `cos(x/180 · π)`, exactly 0 at odd multiples of 90°.
#[inline]
pub(crate) fn cosd(x: f64) -> f64 {
    let i = x / 180.0;
    let h = i + 0.5;
    if h.is_finite() && h == h.trunc() {
        0.0
    } else {
        (i * std::f64::consts::PI).cos()
    }
}

fn basis_error(e: NatCoordError) -> MboError {
    match e {
        NatCoordError::NonFinite {
            segment,
            frame,
            field,
        } => MboError::NonFinite {
            segment,
            frame,
            field,
        },
        NatCoordError::DegenerateBasis {
            segment,
            frame,
            reason,
        } => MboError::DegenerateBasis {
            segment,
            frame,
            reason,
        },
        other => MboError::NatCoord(other),
    }
}

/// Validates the shapes and the initial `Q` of the chain's segments of `trial`; returns the
/// number of frames.
pub(crate) fn validate_trial(trial: &Trial, n_segments: usize) -> Result<usize, MboError> {
    if trial.segments.len() != n_segments + 1 {
        return Err(MboError::SegmentCount {
            expected: n_segments + 1,
            got: trial.segments.len(),
        });
    }
    let n = trial.segments[1].q.len();
    if n == 0 {
        return Err(MboError::NoFrames);
    }
    for (i, s) in trial.segments.iter().enumerate().skip(1) {
        if s.q.len() != n {
            return Err(MboError::ShapeMismatch {
                field: format!("segment {i} Q"),
                expected: n,
                got: s.q.len(),
            });
        }
        if s.markers.positions.len() != n * s.markers.n_markers {
            return Err(MboError::ShapeMismatch {
                field: format!("segment {i} markers"),
                expected: n * s.markers.n_markers,
                got: s.markers.positions.len(),
            });
        }
        for (f, q) in s.q.iter().enumerate() {
            basis::check(q, FrameKind::Uv, i, f).map_err(basis_error)?;
        }
    }
    Ok(n)
}

/// `(L, [α, β, γ] in degrees)` of a segment: means over frames.
fn mean_parameters(q: &[NaturalCoordinates]) -> (f64, [f64; 3]) {
    let n = q.len() as f64;
    let (mut l, mut a, mut b, mut g) = (0.0, 0.0, 0.0, 0.0);
    for q in q {
        let v = q.v();
        let lv = v.norm();
        l += lv;
        a += acosd(v.dot(&q.w) / lv);
        b += acosd(q.w.dot(&q.u));
        g += acosd(q.u.dot(&v) / lv);
    }
    (l / n, [a / n, b / n, g / n])
}

/// `cos∠(a, b)` of the mean parameters of a segment.
fn cos_angle(p: &SegmentParameters, a: Axis, b: Axis) -> f64 {
    use Axis::*;
    match (a, b) {
        (U, U) | (V, V) | (W, W) => 1.0,
        (U, W) | (W, U) => p.cos_beta,
        (V, W) | (W, V) => p.cos_alpha,
        (U, V) | (V, U) => p.cos_gamma,
    }
}

impl Model {
    /// The model of the toolbox's function `chain` from the initial guess of `trial` (a
    /// 5-segment trial, segment 0 = force plate / wheel).
    ///
    /// # Errors
    /// As [`Model::from_trial`].
    pub fn toolbox(trial: &Trial, chain: Chain) -> Result<Self, MboError> {
        Self::from_trial(trial, &chain.joint_models())
    }

    /// The model of the chain of segments `1..trial.segments.len()` with the given joint
    /// models (one per pair of adjacent segments, distal to proximal), from the mean over
    /// frames of the trial's `Q` (module docs).
    ///
    /// # Errors
    /// [`MboError::JointCount`], [`MboError::NoFrames`], [`MboError::ShapeMismatch`];
    /// [`MboError::NonFinite`] / [`MboError::DegenerateBasis`] for a bad initial `Q` (naming
    /// segment and frame); [`MboError::MarkerNeverVisible`]; [`MboError::TooFewMarkers`].
    pub fn from_trial(trial: &Trial, joints: &[JointModel]) -> Result<Self, MboError> {
        let ns = joints.len() + 1;
        if trial.segments.len() < 2 {
            return Err(MboError::SegmentCount {
                expected: 2,
                got: trial.segments.len(),
            });
        }
        if trial.segments.len() != ns + 1 {
            return Err(MboError::JointCount {
                expected: trial.segments.len() - 2,
                got: joints.len(),
            });
        }
        let n = validate_trial(trial, ns)?;
        let mut segments = Vec::with_capacity(ns);
        for i in 1..=ns {
            let s = &trial.segments[i];
            let (length, angles_deg) = mean_parameters(&s.q);
            let parameters = SegmentParameters {
                length,
                cos_alpha: cosd(angles_deg[0]),
                cos_beta: cosd(angles_deg[1]),
                cos_gamma: cosd(angles_deg[2]),
            };
            let m = s.markers.n_markers;
            let mut markers = Vec::with_capacity(m);
            for j in 0..m {
                let (mut sum, mut count) = (Vector3::zeros(), 0usize);
                for f in 0..n {
                    let r = s.markers.positions[f * m + j];
                    if r.iter().all(|x| x.is_finite()) {
                        let q = &s.q[f];
                        sum += vnop(&(r - q.rp), &q.u, &q.v(), &q.w);
                        count += 1;
                    }
                }
                if count == 0 {
                    return Err(MboError::MarkerNeverVisible {
                        segment: i,
                        marker: j,
                    });
                }
                markers.push(sum / count as f64);
            }
            segments.push(SegmentModel {
                segment: i,
                parameters,
                angles_deg,
                weights: vec![1.0; m],
                markers,
            });
        }
        let mut built = Vec::with_capacity(joints.len());
        for (k, jm) in joints.iter().enumerate() {
            let (pi, di) = (k + 2, k + 1);
            let (constraint, centre): (Option<Arc<dyn JointConstraint>>, _) = match jm {
                JointModel::Free => (None, None),
                JointModel::Custom(c) => (Some(c.clone()), None),
                _ => {
                    let (centre_kind, axes) = jm.parts().expect("built-in joint");
                    let centre = match centre_kind {
                        JointCentre::ProximalEndpoint => Vector3::new(0.0, -1.0, 0.0),
                        JointCentre::VirtualMarker => {
                            let (p, d) = (&trial.segments[pi].q, &trial.segments[di].q);
                            p.iter()
                                .zip(d)
                                .map(|(p, d)| vnop(&(d.rp - p.rp), &p.u, &p.v(), &p.w))
                                .sum::<Vector3<f64>>()
                                / n as f64
                        }
                    };
                    let (pp, dp) = (&segments[pi - 1].parameters, &segments[di - 1].parameters);
                    let dots = axes
                        .iter()
                        .map(|a| {
                            let norm = if a.distal == Axis::V { dp.length } else { 1.0 };
                            DotConstraint {
                                axes: *a,
                                value: norm * cos_angle(pp, a.proximal, a.distal),
                            }
                        })
                        .collect();
                    let name = match jm {
                        JointModel::Spherical { .. } => "spherical",
                        JointModel::Universal { .. } => "universal",
                        _ => "hinge",
                    };
                    let c: Arc<dyn JointConstraint> =
                        Arc::new(StandardJoint::new(name, Some(centre), dots));
                    (Some(c), Some(centre))
                }
            };
            built.push(ModelJoint {
                model: jm.clone(),
                constraint,
                centre,
            });
        }
        let model = Self {
            segments,
            joints: built,
        };
        model.check_marker_counts()?;
        Ok(model)
    }

    /// The necessary counting condition of [`MboError::TooFewMarkers`].
    fn check_marker_counts(&self) -> Result<(), MboError> {
        for (i, s) in self.segments.iter().enumerate() {
            let c: usize = self
                .joints
                .iter()
                .enumerate()
                .filter(|(k, _)| *k == i || *k + 1 == i)
                .map(|(_, j)| j.constraint.as_ref().map_or(0, |c| c.n_equations()))
                .sum();
            let needed = 6usize.saturating_sub(c).div_ceil(3);
            if s.markers.len() < needed {
                return Err(MboError::TooFewMarkers {
                    segment: s.segment,
                    needed,
                    got: s.markers.len(),
                });
            }
        }
        Ok(())
    }

    /// The segments of the chain, distal to proximal (`segments()[k].segment == k + 1`).
    pub fn segments(&self) -> &[SegmentModel] {
        &self.segments
    }

    /// The joints, distal to proximal (`joints()[k]` articulates chain segments `k` and
    /// `k + 1`, i.e. trial segments `k + 1` and `k + 2`).
    pub fn joints(&self) -> &[ModelJoint] {
        &self.joints
    }

    /// Total number of joint equations.
    pub fn n_joint_equations(&self) -> usize {
        self.joints
            .iter()
            .map(|j| j.constraint.as_ref().map_or(0, |c| c.n_equations()))
            .sum()
    }

    /// The toolbox name of the joint models, e.g. `"UHS"`.
    pub fn name(&self) -> String {
        self.joints.iter().map(|j| j.model.letter()).collect()
    }

    /// Sets the weights of the markers of trial segment `segment` (one per marker, finite,
    /// ≥ 0; the objective is `½ Σ_j w_j |r_j − N_j Q|²`).
    ///
    /// # Errors
    /// [`MboError::InvalidParameter`] for a segment outside the chain or a bad weight;
    /// [`MboError::ShapeMismatch`] for the wrong number of weights.
    pub fn set_marker_weights(&mut self, segment: usize, weights: &[f64]) -> Result<(), MboError> {
        let s = segment
            .checked_sub(1)
            .and_then(|i| self.segments.get_mut(i))
            .ok_or_else(|| MboError::InvalidParameter {
                name: "segment",
                reason: format!("{segment} is not in the chain"),
            })?;
        if weights.len() != s.markers.len() {
            return Err(MboError::ShapeMismatch {
                field: format!("segment {segment} marker weights"),
                expected: s.markers.len(),
                got: weights.len(),
            });
        }
        if let Some(w) = weights.iter().find(|w| !w.is_finite() || **w < 0.0) {
            return Err(MboError::InvalidParameter {
                name: "marker weight",
                reason: format!("{w} (must be finite and ≥ 0)"),
            });
        }
        s.weights.copy_from_slice(weights);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cosd_is_exact_at_right_angles() {
        assert_eq!(cosd(90.0), 0.0);
        assert_eq!(cosd(-270.0), 0.0);
        assert_eq!(cosd(0.0), 1.0);
        assert!((cosd(60.0) - 0.5).abs() < 1e-15);
    }
}
