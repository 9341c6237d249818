//! The exact joint wrenches of the chain foot → shank → thigh from exact kinematics and the
//! ground wrench, shared by every scenario of the crate.
//!
//! Newton–Euler from the foot up (segments `i = 1, 2, 3`), `(F_{i−1}, M_{i−1})` the action
//! of segment `i` on segment `i − 1` at `r_{P,i−1}` (for `i = 1` the foot on the plate at the
//! centre of pressure), Euler's equation about each centre of mass:
//!
//! ```text
//! F_i = m_i (a_{C,i} − g) + F_{i−1}
//! M_i = I_i α_i + ω_i × (I_i ω_i) − (r_{P,i} − r_{C,i}) × F_i + M_{i−1}
//!       + (r_{P,i−1} − r_{C,i}) × F_{i−1},          I_i = R_i Iˢ_i R_iᵀ
//! ```
//!
//! the action of the proximal segment on segment `i` at `r_{P,i}`, in ICS.

use nalgebra::{Matrix3, Vector3};

use kid3d_natcoord::{InertialParameters, NaturalCoordinates};

/// Exact state of one body segment at one instant (ICS).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SegmentState {
    /// Natural coordinates `Q`.
    pub q: NaturalCoordinates,
    /// Rotation `R` of the `Tuv` frame.
    pub r: Matrix3<f64>,
    /// Angular velocity `ω` (rad/s).
    pub omega: Vector3<f64>,
    /// Angular acceleration `α` (rad/s²).
    pub alpha: Vector3<f64>,
    /// Centre of mass `r_C` (m).
    pub com: Vector3<f64>,
    /// Its velocity `v_C` (m/s).
    pub v_com: Vector3<f64>,
    /// Its acceleration `a_C` (m/s²).
    pub a_com: Vector3<f64>,
}

impl SegmentState {
    /// All zeros (the placeholder of the force plate).
    pub fn zeros() -> Self {
        let zero = Vector3::zeros();
        Self {
            q: NaturalCoordinates::from_array([0.0; 12]),
            r: Matrix3::zeros(),
            omega: zero,
            alpha: zero,
            com: zero,
            v_com: zero,
            a_com: zero,
        }
    }
}

/// Joint forces and moments (index `j` = joint `j`; 0 the ground wrench as given).
pub type Wrenches = ([Vector3<f64>; 4], [Vector3<f64>; 4]);

/// The exact wrenches of joints 1..=3 (module docs) from the states of segments 1..=3
/// (`segments[0]` and `segments[4]` unused), their inertial parameters (`inertial[i]`,
/// `Iˢ` in the `Tuv` frame), the action `(force, moment)` of the foot on the plate at
/// `cop`, and gravity.
///
/// ```
/// use nalgebra::{Matrix3, Vector3};
/// use kid3d_natcoord::InertialParameters;
/// use kid3d_synth::newton_euler::{SegmentState, joint_wrenches};
/// // a foot at rest, no ground contact: the ankle carries its weight
/// let mut s = [SegmentState::zeros(); 5];
/// s[1].r = Matrix3::identity();
/// let p = InertialParameters { mass: 1.0, com: Vector3::zeros(), inertia: Matrix3::identity() };
/// let g = Vector3::new(0.0, -9.81, 0.0);
/// let (f, _) = joint_wrenches(&s, &[p; 5], Vector3::zeros(), Vector3::zeros(), Vector3::zeros(), g);
/// assert_eq!(f[1], Vector3::new(0.0, 9.81, 0.0));
/// ```
pub fn joint_wrenches(
    segments: &[SegmentState; 5],
    inertial: &[InertialParameters],
    force: Vector3<f64>,
    moment: Vector3<f64>,
    cop: Vector3<f64>,
    gravity: Vector3<f64>,
) -> Wrenches {
    let zero = Vector3::zeros();
    let mut f_out = [force, zero, zero, zero];
    let mut m_out = [moment, zero, zero, zero];
    let mut rp_prev = cop;
    for i in 1..=3 {
        let s = &segments[i];
        let p = &inertial[i];
        let inertia = s.r * p.inertia * s.r.transpose();
        let f = (s.a_com - gravity) * p.mass + f_out[i - 1];
        let m = inertia * s.alpha + s.omega.cross(&(inertia * s.omega))
            - (s.q.rp - s.com).cross(&f)
            + m_out[i - 1]
            + (rp_prev - s.com).cross(&f_out[i - 1]);
        f_out[i] = f;
        m_out[i] = m;
        rp_prev = s.q.rp;
    }
    (f_out, m_out)
}
