//! Body segment inertial parameters after Dumas, Chèze & Verriest 2007 (Adjustments to
//! McConville et al. and Young et al. body segment inertial parameters, J Biomech
//! 40:543–553), for men and women, scaled by the body mass and each segment's length, and
//! expressed as the toolbox's `m`, `rCs`, `Is` in the segment's `Tuv` frame.
//!
//! # The table
//! For each segment: mass in percent of body mass; centre of mass in percent of the segment
//! length `L`, in the paper's segment coordinate system (SCS); radii of gyration `r` in
//! percent of `L`, with `I_aa = m (r_aa L)²` on the diagonal and the products of inertia
//! `I_ab = ± m (r_ab L)²` off it (the paper's "i" — an imaginary radius — is the negative
//! sign). The values are the paper's for the right side; a left limb is built mirrored (see
//! [`crate::build`]), so the right-side values apply to it. `L` is the mean over the trial of
//! `|rP − rD|`: hip to knee, knee to ankle, ankle to the middle of the metatarsal heads, the
//! lumbar joint centre to the middle of the hip centres (the paper's pelvis length), shoulder
//! to elbow, elbow to wrist, wrist to the middle of the metacarpal heads, the cervical to the
//! thoracic joint centre.
//!
//! # From the paper's SCS to `Tuv`
//! Every SCS of the paper has its origin at the segment's proximal joint centre, which is
//! `rP`, the origin of `Tuv` (`X = u`, `Z = u × v/|u × v|`, `Y = Z × X`). The axes may differ
//! by a rotation `R = Tuvᵀ · SCS` that is constant in a rigid segment:
//! * thigh, shank, arm, forearm, hand: the paper's `X` is normal to the plane of the proximal
//!   joint centre and the two distal landmarks (epicondyles, or knee and ankle centres with
//!   the fibula head, or the styloids, or the metacarpal heads), `Y` joins the joint centres:
//!   that is `u` and `v` of the construction table, so `R = E` exactly;
//! * foot: the paper's `X` runs from the calcaneus to the middle of the 1st and 5th
//!   metatarsal heads (`u`) and `Y` is normal to the plane of those three points; `Tuv`'s `Y`
//!   is in the plane of `u` and the ankle centre: `R` is a rotation about `X` (24° on the
//!   toolbox's gait dataset). Without a 5th metatarsal head `R = E`;
//! * pelvis: the paper's axes are the ISB pelvic axes (see [`crate::centres`]), origin at the
//!   lumbar joint centre; `Tuv`'s `X = u` is mid-PSIS → mid-ASIS made normal to the hip axis
//!   and its `XY` plane contains `v`: with hip and lumbar centres symmetric in the ISB frame
//!   this is the ISB frame (`R = E`), otherwise `R` is the small rotation between the hip
//!   axis and the ASIS line (0.9° on the toolbox's gait dataset, whose centres were placed
//!   in another pelvic frame);
//! * thorax: the paper's torso runs from the cervical to the lumbar joint centre; the
//!   guide's thorax stops at the thoracic joint centre. The torso's percentages are applied
//!   to the thorax' own length with `R = E` — an approximation, stated in the report.
//!
//! `R` is the rotation nearest to the mean over frames of `Tuv(f)ᵀ SCS(f)`; the report gives
//! its angle. With [`kid3d_rigid::Compat::Toolbox2016`] `R = E` for every segment, which is
//! what the toolbox's example datasets did (their thigh and pelvis `rCs` and `Is` are the
//! paper's numbers as they stand).
//!
//! ```
//! use kid3d_model::inertia::{dumas2007, SegmentKind};
//! use kid3d_model::Sex;
//! let thigh = dumas2007(SegmentKind::Thigh, Sex::Male);
//! assert_eq!(thigh.mass_fraction, 0.123);
//! let p = thigh.scaled(80.0, 0.4);
//! approx::assert_relative_eq!(p.mass, 9.84);
//! approx::assert_relative_eq!(p.com.y, -0.429 * 0.4);
//! approx::assert_relative_eq!(p.inertia[(0, 0)], 9.84 * (0.29f64 * 0.4).powi(2));
//! approx::assert_relative_eq!(p.inertia[(0, 1)], 9.84 * (0.07f64 * 0.4).powi(2));
//! ```

use nalgebra::{Matrix3, Vector3};

use kid3d_natcoord::InertialParameters;

use crate::input::Sex;

/// The segments the table covers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SegmentKind {
    /// Foot.
    Foot,
    /// Shank (leg).
    Shank,
    /// Thigh.
    Thigh,
    /// Pelvis.
    Pelvis,
    /// Hand.
    Hand,
    /// Forearm.
    Forearm,
    /// Arm.
    Arm,
    /// Torso (used for the thorax).
    Torso,
}

/// One row of the table: fractions of body mass and of segment length.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TableRow {
    /// Segment mass / body mass.
    pub mass_fraction: f64,
    /// Centre of mass / `L`, in the paper's SCS.
    pub com: [f64; 3],
    /// Radii of gyration / `L`: `xx, yy, zz` and the signed products `xy, xz, yz`.
    pub radii: [f64; 6],
}

impl TableRow {
    /// The parameters of a segment of length `length` (m) for a body mass `body_mass` (kg),
    /// in the paper's SCS.
    pub fn scaled(&self, body_mass: f64, length: f64) -> InertialParameters {
        let m = self.mass_fraction * body_mass;
        let i = |r: f64| r.signum() * m * (r * length).powi(2);
        let [xx, yy, zz, xy, xz, yz] = self.radii;
        InertialParameters {
            mass: m,
            com: Vector3::from(self.com) * length,
            inertia: Matrix3::new(
                i(xx),
                i(xy),
                i(xz),
                i(xy),
                i(yy),
                i(yz),
                i(xz),
                i(yz),
                i(zz),
            ),
        }
    }
}

const fn row(mass: f64, com: [f64; 3], radii: [f64; 6]) -> TableRow {
    TableRow {
        mass_fraction: mass,
        com,
        radii,
    }
}

/// The row of Dumas, Chèze & Verriest 2007 (right side) for `segment` and `sex`.
pub fn dumas2007(segment: SegmentKind, sex: Sex) -> TableRow {
    use SegmentKind::*;
    match (sex, segment) {
        (Sex::Male, Foot) => row(
            0.012,
            [0.436, -0.025, -0.007],
            [0.11, 0.25, 0.25, 0.09, -0.06, 0.0],
        ),
        (Sex::Male, Shank) => row(
            0.048,
            [-0.048, -0.410, 0.007],
            [0.28, 0.10, 0.28, -0.04, -0.02, 0.05],
        ),
        (Sex::Male, Thigh) => row(
            0.123,
            [-0.041, -0.429, 0.033],
            [0.29, 0.15, 0.30, 0.07, -0.02, -0.07],
        ),
        (Sex::Male, Pelvis) => row(
            0.142,
            [0.028, -0.280, -0.006],
            [1.01, 1.06, 0.95, -0.25, -0.12, -0.08],
        ),
        (Sex::Male, Hand) => row(
            0.006,
            [0.035, -0.357, 0.032],
            [0.26, 0.16, 0.24, 0.09, 0.07, -0.08],
        ),
        (Sex::Male, Forearm) => row(
            0.017,
            [0.010, -0.417, 0.014],
            [0.28, 0.11, 0.27, 0.03, 0.02, -0.08],
        ),
        (Sex::Male, Arm) => row(
            0.024,
            [0.017, -0.452, -0.026],
            [0.31, 0.14, 0.32, 0.06, 0.05, 0.02],
        ),
        (Sex::Male, Torso) => row(
            0.333,
            [-0.036, -0.420, -0.002],
            [0.27, 0.25, 0.28, 0.18, 0.02, -0.04],
        ),
        (Sex::Female, Foot) => row(
            0.010,
            [0.443, 0.044, -0.025],
            [0.12, 0.25, 0.25, -0.07, 0.05, -0.03],
        ),
        (Sex::Female, Shank) => row(
            0.045,
            [-0.049, -0.404, 0.031],
            [0.28, 0.10, 0.28, 0.02, 0.01, 0.06],
        ),
        (Sex::Female, Thigh) => row(
            0.146,
            [-0.077, -0.377, 0.009],
            [0.31, 0.19, 0.32, 0.07, -0.02, -0.07],
        ),
        (Sex::Female, Pelvis) => row(
            0.146,
            [-0.009, -0.232, 0.002],
            [0.91, 1.00, 0.79, -0.34, -0.01, -0.01],
        ),
        (Sex::Female, Hand) => row(
            0.005,
            [0.033, -0.327, 0.021],
            [0.27, 0.18, 0.25, 0.12, 0.10, -0.12],
        ),
        (Sex::Female, Forearm) => row(
            0.013,
            [0.021, -0.411, 0.019],
            [0.26, 0.14, 0.25, 0.10, 0.04, -0.13],
        ),
        (Sex::Female, Arm) => row(
            0.022,
            [-0.073, -0.454, -0.028],
            [0.33, 0.17, 0.33, 0.03, -0.05, -0.14],
        ),
        (Sex::Female, Torso) => row(
            0.304,
            [-0.016, -0.436, -0.006],
            [0.29, 0.27, 0.29, 0.22, 0.05, -0.05],
        ),
    }
}

/// Re-expresses parameters given in a frame `S` in the frame `T` when `r = Tᵀ S` (both
/// frames with the same origin): `com_T = r com_S`, `I_T = r I_S rᵀ`.
pub fn rotate(p: &InertialParameters, r: &Matrix3<f64>) -> InertialParameters {
    InertialParameters {
        mass: p.mass,
        com: r * p.com,
        inertia: r * p.inertia * r.transpose(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn mass_fractions_of_the_lower_limbs_and_pelvis_are_the_papers() {
        // men: foot 1.2, shank 4.8, thigh 12.3, pelvis 14.2 % (women 1.0, 4.5, 14.6, 14.6)
        let sum = |s| {
            let f = |k| dumas2007(k, s).mass_fraction;
            2.0 * (f(SegmentKind::Foot) + f(SegmentKind::Shank) + f(SegmentKind::Thigh))
                + f(SegmentKind::Pelvis)
        };
        assert_relative_eq!(sum(Sex::Male), 0.508, epsilon = 1e-12);
        assert_relative_eq!(sum(Sex::Female), 0.548, epsilon = 1e-12);
    }

    #[test]
    fn scaled_tensor_is_symmetric_and_rotation_preserves_its_invariants() {
        let p = dumas2007(SegmentKind::Pelvis, Sex::Female).scaled(60.0, 0.15);
        assert_relative_eq!(p.inertia, p.inertia.transpose());
        assert_relative_eq!(p.inertia[(0, 1)], -60.0 * 0.146 * (0.34f64 * 0.15).powi(2));
        let r = nalgebra::Rotation3::from_euler_angles(0.2, -0.1, 0.4).into_inner();
        let q = rotate(&p, &r);
        assert_relative_eq!(q.inertia.trace(), p.inertia.trace(), epsilon = 1e-15);
        assert_relative_eq!(q.com.norm(), p.com.norm(), epsilon = 1e-15);
    }
}
