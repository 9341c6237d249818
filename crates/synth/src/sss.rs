//! A trial for multibody optimisation: a 4-segment lower limb whose true poses satisfy the
//! SSS joints exactly (spherical hip, knee and ankle), with marker noise and a perturbed
//! initial guess.
//!
//! ```
//! use kid3d_synth::sss::sss_trial;
//! let s = sss_trial(20, 0.002, 1);
//! assert_eq!(s.trial.n_frames(), 20);
//! // the true knee is spherical: the shank's rP is the thigh's rD
//! let q = &s.truth.segments;
//! assert_eq!(q[2].q[5].rp, q[3].q[5].rd);
//! // the trial's initial guess is not
//! assert_ne!(s.trial.segments[2].q[5].rp, s.trial.segments[3].q[5].rd);
//! ```

use nalgebra::{Matrix3, Rotation3, Vector3};

use kid3d_natcoord::{Markers, NaturalCoordinates, Segment, Trial};

use crate::rng::SplitMix64;
use crate::{SegmentTruth, SyntheticTrial, Truth};

/// `N(n) Q = n₁ u + (1 + n₂) rP − n₂ rD + n₃ w`, the point of non-orthogonal coordinates `n`
/// in the segment of coordinates `q` (Dumas & Chèze 2007).
fn interpolate(n: &Vector3<f64>, q: &NaturalCoordinates) -> Vector3<f64> {
    q.u * n.x + q.rp * (1.0 + n.y) - q.rd * n.y + q.w * n.z
}

/// Local geometry of a segment: `u`, `v`, `w` in its own frame and the markers'
/// non-orthogonal coordinates.
struct Local {
    u: Vector3<f64>,
    v: Vector3<f64>,
    w: Vector3<f64>,
    markers: &'static [[f64; 3]],
}

fn locals() -> [Local; 4] {
    let unit = |x: f64, y: f64, z: f64| Vector3::new(x, y, z).normalize();
    [
        // foot: u forward, v mostly backward-up
        Local {
            u: unit(1.0, 0.02, 0.0),
            v: unit(-0.3, 0.95, 0.05) * 0.12,
            w: unit(0.03, 0.0, 1.0),
            markers: &[[0.05, -1.2, 0.02], [0.12, -0.9, -0.03], [-0.04, -0.5, 0.05]],
        },
        // shank
        Local {
            u: unit(1.0, 0.0, 0.02),
            v: unit(0.02, 1.0, 0.0) * 0.40,
            w: unit(0.0, 0.05, 1.0),
            markers: &[
                [0.03, -0.2, 0.05],
                [-0.02, -0.6, 0.06],
                [0.06, -0.4, -0.04],
                [0.0, -0.8, 0.03],
            ],
        },
        // thigh
        Local {
            u: unit(1.0, 0.03, 0.0),
            v: unit(0.0, 1.0, -0.03) * 0.42,
            w: unit(0.02, 0.0, 1.0),
            markers: &[[0.06, -0.3, 0.05], [-0.03, -0.7, 0.07], [0.05, -0.5, -0.05]],
        },
        // pelvis
        Local {
            u: unit(1.0, 0.0, 0.0),
            v: unit(0.0, 1.0, 0.1) * 0.10,
            w: unit(0.0, 0.0, 1.0),
            markers: &[
                [0.1, 0.3, 0.12],
                [0.1, 0.3, -0.12],
                [-0.08, 0.6, 0.05],
                [-0.08, 0.6, -0.05],
            ],
        },
    ]
}

/// Hip centre in the pelvis basis (non-orthogonal coordinates).
const HIP: [f64; 3] = [-0.02, -1.5, 0.08];

fn rotation(a: f64, b: f64, c: f64) -> Matrix3<f64> {
    *Rotation3::from_euler_angles(a, b, c).matrix()
}

/// A trial of `n_frames` frames at 100 Hz (segment 0 is a dummy force plate; no inertial
/// parameters, zero ground wrench): true poses of a walking limb consistent with spherical
/// joints, markers at fixed local coordinates plus Gaussian noise of standard deviation
/// `noise` (m, [`SplitMix64`] seeded with `seed`), and an initial guess `Q` equal to the true
/// poses perturbed by `noise / 2` (so that neither the rigid-body nor the joint constraints
/// hold). The truth holds the true `Q` and markers (no kinematics, no joints).
pub fn sss_trial(n_frames: usize, noise: f64, seed: u64) -> SyntheticTrial {
    let mut rng = SplitMix64::new(seed);
    let loc = locals();
    let mut q: Vec<Vec<NaturalCoordinates>> =
        (0..5).map(|_| Vec::with_capacity(n_frames)).collect();
    let mut m: Vec<Vec<Vector3<f64>>> = vec![Vec::new(); 5];
    let mut true_q: Vec<Vec<NaturalCoordinates>> =
        (0..5).map(|_| Vec::with_capacity(n_frames)).collect();
    let mut true_m: Vec<Vec<Vector3<f64>>> = vec![Vec::new(); 5];
    for f in 0..n_frames {
        let t = f as f64 / 100.0;
        let ph = 2.0 * std::f64::consts::PI * t;
        let rot = [
            rotation(
                0.1 * ph.sin(),
                0.05 * ph.cos(),
                -0.4 + 0.3 * (ph + 1.0).sin(),
            ),
            rotation(
                0.05 * ph.cos(),
                0.1 * ph.sin(),
                -0.3 + 0.5 * (ph + 0.5).sin(),
            ),
            rotation(0.08 * ph.sin(), 0.12 * ph.cos(), 0.2 + 0.4 * ph.sin()),
            rotation(0.05 * ph.sin(), 0.08 * ph.cos(), 0.05 * ph.sin()),
        ];
        let mut truth = [NaturalCoordinates::from_array([0.0; 12]); 4];
        let pelvis_rp = Vector3::new(1.2 * t, 0.95 + 0.02 * (2.0 * ph).sin(), 0.01 * ph.sin());
        let make = |r: &Matrix3<f64>, l: &Local, rp: Vector3<f64>| {
            let v = r * l.v;
            NaturalCoordinates::new(r * l.u, rp, rp - v, r * l.w)
        };
        truth[3] = make(&rot[3], &loc[3], pelvis_rp);
        let hip = interpolate(&Vector3::from(HIP), &truth[3]);
        truth[2] = make(&rot[2], &loc[2], hip);
        truth[1] = make(&rot[1], &loc[1], truth[2].rd);
        truth[0] = make(&rot[0], &loc[0], truth[1].rd);
        q[0].push(NaturalCoordinates::from_array([0.0; 12]));
        true_q[0].push(NaturalCoordinates::from_array([0.0; 12]));
        for i in 0..4 {
            let tq = &truth[i];
            true_q[i + 1].push(*tq);
            for n in loc[i].markers {
                let exact = interpolate(&Vector3::from(*n), tq);
                true_m[i + 1].push(exact);
                m[i + 1].push(exact + rng.vector(noise));
            }
            let e = noise * 0.5;
            let u = (tq.u + rng.vector(e)).normalize();
            let w = (tq.w + rng.vector(e)).normalize();
            q[i + 1].push(NaturalCoordinates::new(
                u,
                tq.rp + rng.vector(e),
                tq.rd + rng.vector(e),
                w,
            ));
        }
    }
    let markers_of = |i: usize, positions: Vec<Vector3<f64>>| {
        if i == 0 {
            Markers::empty()
        } else {
            Markers {
                n_markers: loc[i - 1].markers.len(),
                positions,
            }
        }
    };
    let segments = (0..5)
        .map(|i| Segment {
            q: std::mem::take(&mut q[i]),
            inertial: None,
            markers: markers_of(i, std::mem::take(&mut m[i])),
        })
        .collect();
    let trial = Trial::new(
        segments,
        vec![Vector3::zeros(); n_frames],
        vec![Vector3::zeros(); n_frames],
    )
    .expect("consistent synthetic trial");
    let segments = (0..5)
        .map(|i| SegmentTruth {
            q: std::mem::take(&mut true_q[i]),
            markers: markers_of(i, std::mem::take(&mut true_m[i])),
            omega: Vec::new(),
            alpha: Vec::new(),
            v_com: Vec::new(),
            a_com: Vec::new(),
        })
        .collect();
    SyntheticTrial {
        trial,
        truth: Truth {
            seed,
            rate: 100.0,
            time: (0..n_frames).map(|k| k as f64 / 100.0).collect(),
            heel_strikes: Vec::new(),
            segments,
            joints: Vec::new(),
        },
    }
}
