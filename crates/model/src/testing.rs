//! Synthetic marker trajectories made by construction, with their true joint centres: for
//! tests, examples and benchmarks.
//!
//! A walker in the ICS (X forward at 1.2 m/s, Y up, Z right) whose pelvis sways and tilts,
//! whose hips, knees and ankles flex and the hips also abduct and rotate; the markers are
//! those of the bundled `hbm2` set (plus a fibula head `{side}FH`), placed on each segment
//! at fixed positions, the knee and ankle markers symmetric about the joint centres. The
//! hip centres are where Harrington et al. 2007 puts them for this pelvis. The lateral thigh
//! and shank markers lie in the planes of the Plug-in Gait chord construction, so that the
//! chord gives the true knee and ankle centres back. Positions are
//! given in a laboratory frame whose vertical is `+Z` and whose direction of progression is
//! `−Y` ([`LAB_FROM_ICS`]).

use nalgebra::{Matrix3, Rotation3, Vector3};

use crate::centres::{HipRegression, PelvicAxes, PelvicDimensions, pelvic_frame};
use crate::input::{LabAxis, MarkerTrajectories, PerSide, Sex, SubjectParameters};

type V = Vector3<f64>;

/// The laboratory axes of the synthetic trials: `p_lab = LAB_FROM_ICS p_ICS` (ICS `X` = lab
/// `−Y`, ICS `Y` = lab `Z`, ICS `Z` = lab `−X`).
pub const LAB_FROM_ICS: Matrix3<f64> = Matrix3::new(0.0, 0.0, -1.0, -1.0, 0.0, 0.0, 0.0, 1.0, 0.0);

/// A synthetic trial and its truth (ICS, m).
#[derive(Clone, Debug)]
pub struct SyntheticWalk {
    /// The markers, in the laboratory frame.
    pub markers: MarkerTrajectories,
    /// Hip centres (ICS).
    pub hip: PerSide<Vec<V>>,
    /// Knee centres (ICS).
    pub knee: PerSide<Vec<V>>,
    /// Ankle centres (ICS).
    pub ankle: PerSide<Vec<V>>,
}

fn rz(a: f64) -> Matrix3<f64> {
    Rotation3::from_axis_angle(&V::z_axis(), a).into_inner()
}
fn rx(a: f64) -> Matrix3<f64> {
    Rotation3::from_axis_angle(&V::x_axis(), a).into_inner()
}
fn ry(a: f64) -> Matrix3<f64> {
    Rotation3::from_axis_angle(&V::y_axis(), a).into_inner()
}

/// Pelvis markers in the pelvis' body frame (right, left ASIS; right, left PSIS).
const PELVIS: [[f64; 3]; 4] = [
    [0.0, 0.0, 0.125],
    [0.0, 0.0, -0.125],
    [-0.160, 0.020, 0.045],
    [-0.160, 0.020, -0.045],
];

/// Lateral epicondyle − knee centre in the thigh's body frame (the medial one is opposite);
/// normal to the thigh's long axis, in the plane of the hip centre and the thigh marker.
pub const EPICONDYLE: V = V::new(0.004, 0.0, 0.05);
/// Lateral malleolus − ankle centre in the shank's body frame (the medial one is opposite).
pub const MALLEOLUS: V = V::new(-0.006, 0.0, 0.036);

/// The walk's pelvic dimensions (width 0.25 m, depth |(0.16, −0.02)|).
pub fn pelvic_dimensions() -> PelvicDimensions {
    PelvicDimensions {
        width: 0.25,
        depth: (0.16f64 * 0.16 + 0.02 * 0.02).sqrt(),
        leg_length: Some(0.90),
        marker_radius: Some(0.007),
        asis_trochanter: None,
        inter_asis: None,
    }
}

/// `n` frames at 100 Hz. With `symmetric` the left side is the exact mirror image of the
/// right (ICS `Z → −Z`) at every frame; otherwise the left leg moves half a cycle later and
/// with other amplitudes.
pub fn walk(n: usize, symmetric: bool) -> SyntheticWalk {
    let p: Vec<V> = PELVIS.iter().map(|a| V::from(*a)).collect();
    let (o, r_isb) =
        pelvic_frame(p[0], p[1], (p[2] + p[3]) * 0.5, PelvicAxes::Isb).expect("pelvis");
    let h = HipRegression::Harrington
        .right_hip(&pelvic_dimensions(), Sex::Male)
        .expect("hip");
    let hip_body = [o + r_isb * h, o + r_isb * V::new(h.x, h.y, -h.z)];
    let sides = ["R", "L"];
    let mut labels: Vec<String> = vec!["RASIS", "LASIS", "RPSIS", "LPSIS"]
        .into_iter()
        .map(String::from)
        .collect();
    for s in sides {
        for m in [
            "LTHI", "LEK", "MEK", "LSHA", "FH", "LM", "MM", "HEE", "MT2", "MT5",
        ] {
            labels.push(format!("{s}{m}"));
        }
    }
    let k = labels.len();
    let mut positions = Vec::with_capacity(n * k);
    let mut truth: [[Vec<V>; 2]; 3] = Default::default();
    let mirror = Matrix3::from_diagonal(&V::new(1.0, 1.0, -1.0));
    for f in 0..n {
        let t = f as f64 / 100.0;
        let w = std::f64::consts::TAU; // one stride a second
        let tilt = rz(0.05 + 0.03 * (2.0 * w * t).sin());
        // a symmetric walker's pelvis only tilts and stays in the ICS sagittal plane
        let (rp, side_sway) = if symmetric {
            (tilt, 0.0)
        } else {
            (
                ry(0.08 * (w * t).sin()) * tilt * rx(0.04 * (w * t).cos()),
                0.01 * (w * t).sin(),
            )
        };
        let tp = V::new(1.2 * t, 0.95 + 0.02 * (2.0 * w * t).cos(), side_sway);
        let pelvis: Vec<V> = p.iter().map(|x| rp * x + tp).collect();
        let mut frame = pelvis.clone();
        let mut legs = Vec::with_capacity(2);
        #[allow(clippy::needless_range_loop)]
        for side in 0..2 {
            let (phase, amp) = if symmetric || side == 0 {
                (0.0, 1.0)
            } else {
                (std::f64::consts::PI, 0.9)
            };
            let a = w * t + phase;
            let hip_flex = amp * (0.35 * a.sin() + 0.1);
            let knee_flex = amp * (0.55 * (0.5 - 0.5 * (a + 0.8).cos()) + 0.05);
            let ankle = amp * 0.2 * (a - 0.5).sin();
            // right-leg kinematics in the body frame of a right leg
            let r_thigh = rz(hip_flex) * rx(-0.05 * amp * a.cos()) * ry(0.06 * (a + 0.3).sin());
            let r_shank = r_thigh * rz(-knee_flex) * ry(0.03 * a.cos());
            let r_foot = r_shank * rz(ankle) * rx(0.04 * a.sin());
            let hjc_local = V::new(hip_body[0].x, hip_body[0].y, hip_body[0].z);
            let kjc = hjc_local + r_thigh * V::new(0.0, -0.42, 0.0);
            let ajc = kjc + r_shank * V::new(0.0, -0.40, 0.0);
            let epi = r_thigh * EPICONDYLE;
            let mal = r_shank * MALLEOLUS;
            let leg = [
                hjc_local + r_thigh * V::new(0.006, -0.21, 0.075),
                kjc + epi,
                kjc - epi,
                kjc + r_shank * V::new(-0.009, -0.20, 0.054),
                kjc + r_shank * V::new(-0.02, -0.05, 0.045),
                ajc + mal,
                ajc - mal,
                ajc + r_foot * V::new(-0.05, -0.045, 0.0),
                ajc + r_foot * V::new(0.15, -0.06, -0.012),
                ajc + r_foot * V::new(0.125, -0.065, 0.04),
            ];
            // a right leg's points in the pelvis body frame; the left is the mirror image
            let to_ics = |x: V| {
                let x = if side == 0 { x } else { mirror * x };
                rp * x + tp
            };
            legs.push(leg.iter().map(|&x| to_ics(x)).collect::<Vec<V>>());
            truth[0][side].push(to_ics(hjc_local));
            truth[1][side].push(to_ics(kjc));
            truth[2][side].push(to_ics(ajc));
        }
        for leg in legs {
            frame.extend(leg);
        }
        positions.extend(frame.into_iter().map(|x| LAB_FROM_ICS * x));
    }
    let mut subject = SubjectParameters {
        body_mass: Some(72.0),
        height: Some(1.78),
        marker_diameter: Some(0.014),
        ..SubjectParameters::default()
    };
    // widths such that the chord construction's offset (half width plus marker radius) is
    // the distance from the lateral marker to the joint centre
    subject.knee_width = PerSide::both(Some(2.0 * EPICONDYLE.norm() - 0.014));
    subject.ankle_width = PerSide::both(Some(2.0 * MALLEOLUS.norm() - 0.014));
    subject.leg_length = PerSide::both(Some(0.90));
    let [hip, knee, ankle] = truth;
    let ps = |[r, l]: [Vec<V>; 2]| PerSide { right: r, left: l };
    SyntheticWalk {
        markers: MarkerTrajectories {
            labels,
            positions,
            rate: 100.0,
            subject,
            vertical: Some(LabAxis::Z),
            notes: Vec::new(),
        },
        hip: ps(hip),
        knee: ps(knee),
        ankle: ps(ankle),
    }
}

/// The markers of [`walk`]`(n, true)`: a mirror-symmetric walker with the `hbm2` labels.
pub fn standing_lower_limbs(n: usize) -> MarkerTrajectories {
    walk(n, true).markers
}
