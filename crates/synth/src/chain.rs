//! A 4-segment chain (foot, shank, thigh, pelvis) plus a force plate, moving by smooth
//! analytic functions of time, with the exact kinematics and the exact Newton–Euler joint
//! wrenches ([`crate::newton_euler`]): for validating the inverse-dynamics methods against
//! the truth, on trials of any length and any geometry.
//!
//! Each body segment has a constant geometry `(L, α, β, γ)` (its `Buv`) and attitude
//! `R(t) = Rx(ψ(t)) Ry(θ(t)) Rz(φ(t))` (fixed ZYX); the pelvis' `rP(t)` is given and the
//! chain is closed (`rP` of segment `i − 1` = `rD` of segment `i`). Velocities and
//! accelerations are analytic: `ω̃ = Ṙ Rᵀ`, `α` the axial vector of the antisymmetric part
//! of `R̈ Rᵀ` (second-order jets, [`crate::jet`]), `r̈D = r̈P − α × v − ω × (ω × v)` down the
//! chain. The exact wrenches follow from the ground wrench `(F_0, M_0)` at the centre of
//! pressure `r_{P,0}` by Euler's equation about each centre of mass.
//!
//! ```
//! use kid3d_synth::chain::{ChainSpec, chain_trial};
//! let s = chain_trial(&ChainSpec::default(), 200, 100.0);
//! assert_eq!(s.trial.n_frames(), 200);
//! // the chain is closed: the foot's rP is the shank's rD
//! let q = &s.trial.segments;
//! assert_eq!(q[1].q[17].rp, q[2].q[17].rd);
//! // Newton for the foot: F_ankle = m (a_C − g) + F_0
//! let m = q[1].inertial.unwrap().mass;
//! let (f, a) = (s.truth.joints[1].force[17], s.truth.segments[1].a_com[17]);
//! let f0 = s.truth.joints[0].force[17];
//! approx::assert_relative_eq!(f, (a - ChainSpec::default().gravity) * m + f0, epsilon = 1e-12);
//! ```

use std::f64::consts::PI;

use nalgebra::{Matrix3, Vector3};

use kid3d_natcoord::basis::SegmentParameters;
use kid3d_natcoord::{InertialParameters, Markers, NaturalCoordinates, Segment, Trial};

use crate::jet::RotJet;
use crate::newton_euler::{SegmentState, joint_wrenches};
use crate::{JointTruth, SegmentTruth, SyntheticTrial, Truth};

/// `x(t) = offset + drift t + amplitude sin(2π frequency t + phase)`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Harmonic {
    /// Constant term.
    pub offset: f64,
    /// Linear rate (units per second).
    pub drift: f64,
    /// Amplitude of the sine.
    pub amplitude: f64,
    /// Frequency (Hz).
    pub frequency: f64,
    /// Phase (rad).
    pub phase: f64,
}

impl Harmonic {
    /// A harmonic without drift.
    pub const fn new(offset: f64, amplitude: f64, frequency: f64, phase: f64) -> Self {
        Self {
            offset,
            drift: 0.0,
            amplitude,
            frequency,
            phase,
        }
    }

    /// `[x(t), ẋ(t), ẍ(t)]`.
    pub fn eval(&self, t: f64) -> [f64; 3] {
        let w = 2.0 * PI * self.frequency;
        let (s, c) = (w * t + self.phase).sin_cos();
        [
            self.offset + self.drift * t + self.amplitude * s,
            self.drift + self.amplitude * w * c,
            -self.amplitude * w * w * s,
        ]
    }
}

fn eval3(h: &[Harmonic; 3], t: f64) -> [Vector3<f64>; 3] {
    let [a, b, c] = [h[0].eval(t), h[1].eval(t), h[2].eval(t)];
    [
        Vector3::new(a[0], b[0], c[0]),
        Vector3::new(a[1], b[1], c[1]),
        Vector3::new(a[2], b[2], c[2]),
    ]
}

/// One body segment of the chain.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SegmentSpec {
    /// Length `L` (m) and angles `α, β, γ` (rad) of the natural coordinates.
    pub geometry: SegmentParameters,
    /// Inertial parameters (in the `Tuv` frame).
    pub inertial: InertialParameters,
    /// Fixed-ZYX Euler angles `[φ, θ, ψ]` of the attitude over time.
    pub attitude: [Harmonic; 3],
}

/// The whole chain: segments 1..=4 (foot, shank, thigh, pelvis), the pelvis' `rP`, the
/// centre of pressure and the ground wrench over time, gravity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChainSpec {
    /// Foot, shank, thigh, pelvis.
    pub segments: [SegmentSpec; 4],
    /// `rP` of the pelvis (m).
    pub pelvis_origin: [Harmonic; 3],
    /// Centre of pressure (m).
    pub cop: [Harmonic; 3],
    /// Ground force (N): action of the foot on the plate.
    pub force: [Harmonic; 3],
    /// Ground moment at the centre of pressure (N m).
    pub moment: [Harmonic; 3],
    /// Gravity (m/s²).
    pub gravity: Vector3<f64>,
}

fn inertia(mass: f64, com: [f64; 3], principal: [f64; 3], tilt: f64) -> InertialParameters {
    // principal moments about axes tilted by `tilt` about Z and X
    let rz = nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), tilt);
    let rx = nalgebra::Rotation3::from_axis_angle(&Vector3::x_axis(), 0.5 * tilt);
    let r = (rz * rx).into_inner();
    InertialParameters {
        mass,
        com: Vector3::from(com),
        inertia: r * Matrix3::from_diagonal(&Vector3::from(principal)) * r.transpose(),
    }
}

impl Default for ChainSpec {
    /// A gait-like lower limb over about one second: masses 1.1, 3.5, 9 and 12 kg, flexion
    /// (about Z) of up to 0.6 rad at about 1 Hz, smaller rotations about Y and X, the pelvis
    /// walking forward at 1.2 m/s, a vertical ground force of 700 ± 150 N.
    fn default() -> Self {
        let d = |deg: f64| deg.to_radians();
        let h = Harmonic::new;
        Self {
            segments: [
                SegmentSpec {
                    geometry: SegmentParameters::from_angles(0.16, d(86.0), d(92.0), d(118.0)),
                    inertial: inertia(1.1, [0.07, -0.03, 0.005], [0.0008, 0.003, 0.0028], 0.2),
                    attitude: [
                        h(0.1, 0.35, 1.1, 0.3),
                        h(0.05, 0.12, 0.9, 1.0),
                        h(-0.03, 0.1, 1.3, 2.0),
                    ],
                },
                SegmentSpec {
                    geometry: SegmentParameters::from_angles(0.40, d(88.0), d(90.5), d(95.0)),
                    inertial: inertia(3.5, [-0.02, -0.18, 0.004], [0.05, 0.006, 0.049], 0.1),
                    attitude: [
                        h(-0.4, 0.6, 0.95, 0.7),
                        h(0.1, 0.15, 1.2, 0.2),
                        h(0.02, 0.08, 0.8, 1.5),
                    ],
                },
                SegmentSpec {
                    geometry: SegmentParameters::from_angles(0.42, d(92.0), d(91.0), d(86.0)),
                    inertial: inertia(9.0, [-0.016, -0.17, 0.013], [0.15, 0.04, 0.16], -0.15),
                    attitude: [
                        h(0.2, 0.5, 0.9, 0.1),
                        h(-0.05, 0.1, 1.1, 2.2),
                        h(0.04, 0.07, 0.7, 0.4),
                    ],
                },
                SegmentSpec {
                    geometry: SegmentParameters::from_angles(0.10, d(89.0), d(93.0), d(100.0)),
                    inertial: inertia(12.0, [0.004, -0.04, -0.001], [0.28, 0.31, 0.25], 0.05),
                    attitude: [
                        h(0.02, 0.05, 1.0, 0.0),
                        h(0.0, 0.1, 1.0, 1.2),
                        h(0.0, 0.05, 2.0, 0.5),
                    ],
                },
            ],
            pelvis_origin: [
                Harmonic {
                    drift: 1.2,
                    ..h(0.1, 0.02, 1.0, 0.0)
                },
                h(0.95, 0.02, 2.0, 0.3),
                h(0.08, 0.01, 1.0, 0.9),
            ],
            cop: [
                h(0.25, 0.1, 0.8, -0.5),
                h(0.0, 0.0, 0.0, 0.0),
                h(0.1, 0.01, 1.0, 0.0),
            ],
            force: [
                h(0.0, 60.0, 1.2, 0.4),
                h(700.0, 150.0, 1.6, 0.0),
                h(10.0, 20.0, 1.0, 1.1),
            ],
            moment: [
                h(0.0, 0.0, 0.0, 0.0),
                h(0.0, 5.0, 1.3, 0.2),
                h(0.0, 0.0, 0.0, 0.0),
            ],
            gravity: Vector3::new(0.0, -9.81, 0.0),
        }
    }
}

impl ChainSpec {
    /// The chain with a steady rotation of `rate` rad/s added to every segment's first
    /// Euler angle `φ` (about Z), so that the angles cross ±π during long trials.
    pub fn with_spin(mut self, rate: f64) -> Self {
        for s in &mut self.segments {
            s.attitude[0].drift = rate;
        }
        self
    }
}

/// The rotation jet of `Rx(ψ) Ry(θ) Rz(φ)` for angle harmonics `[φ, θ, ψ]`.
fn attitude(h: &[Harmonic; 3], t: f64) -> RotJet {
    RotJet::elementary(0, h[2].eval(t))
        .mul(&RotJet::elementary(1, h[1].eval(t)))
        .mul(&RotJet::elementary(2, h[0].eval(t)))
}

/// Samples `spec` at `n` frames `t_k = k/f`: the trial (plate `u = X`, `w = Z`, `rD = 0`,
/// `rP` the centre of pressure; no markers) and its truth (per segment `q`, `ω`, `α`, the
/// velocity and acceleration of the centre of mass; per joint the force and moment;
/// no JCS angles; seed 0).
///
/// # Panics
/// If `spec` gives a degenerate segment geometry.
pub fn chain_trial(spec: &ChainSpec, n: usize, f: f64) -> SyntheticTrial {
    let bases: Vec<Matrix3<f64>> = spec.segments.iter().map(|s| s.geometry.buv()).collect();
    assert!(
        bases.iter().all(|b| b.iter().all(|x| x.is_finite())),
        "degenerate geometry"
    );
    let inertial: Vec<InertialParameters> = std::iter::once(InertialParameters {
        mass: 0.0,
        com: Vector3::zeros(),
        inertia: Matrix3::zeros(),
    })
    .chain(spec.segments.iter().map(|s| s.inertial))
    .collect();
    let time: Vec<f64> = (0..n).map(|k| k as f64 / f).collect();
    let mut states: Vec<[SegmentState; 5]> = Vec::with_capacity(n);
    let mut wrenches = Vec::with_capacity(n);
    for &t in &time {
        // pelvis down to the foot
        let [mut rp, mut vp, mut ap] = eval3(&spec.pelvis_origin, t);
        let mut state = [SegmentState::zeros(); 5];
        for i in (1..=4).rev() {
            let s = &spec.segments[i - 1];
            let rot = attitude(&s.attitude, t);
            let (r, w, al) = (rot.r, rot.omega(), rot.alpha());
            let b = bases[i - 1];
            let (u, v, wz) = (r * b.column(0), r * b.column(1), r * b.column(2));
            let rd = rp - v;
            let c = r * s.inertial.com;
            state[i] = SegmentState {
                q: NaturalCoordinates::new(u, rp, rd, wz),
                r,
                omega: w,
                alpha: al,
                com: rp + c,
                v_com: vp + w.cross(&c),
                a_com: ap + al.cross(&c) + w.cross(&w.cross(&c)),
            };
            // next (distal) segment's rP = this rD
            let vd = vp - w.cross(&v);
            let ad = ap - al.cross(&v) - w.cross(&w.cross(&v));
            rp = rd;
            vp = vd;
            ap = ad;
        }
        let [cop, _, _] = eval3(&spec.cop, t);
        let [f0, _, _] = eval3(&spec.force, t);
        let [m0, _, _] = eval3(&spec.moment, t);
        state[0].q = NaturalCoordinates::new(Vector3::x(), cop, Vector3::zeros(), Vector3::z());
        wrenches.push(joint_wrenches(&state, &inertial, f0, m0, cop, spec.gravity));
        states.push(state);
    }
    let segments = (0..5)
        .map(|i| Segment {
            q: states.iter().map(|s| s[i].q).collect(),
            inertial: (i > 0).then(|| inertial[i]),
            markers: Markers::empty(),
        })
        .collect();
    let joints: Vec<JointTruth> = (0..4)
        .map(|j| JointTruth {
            angles: Vec::new(),
            displacements: Vec::new(),
            force: wrenches.iter().map(|w| w.0[j]).collect(),
            moment: wrenches.iter().map(|w| w.1[j]).collect(),
        })
        .collect();
    let trial = Trial::new(segments, joints[0].force.clone(), joints[0].moment.clone())
        .expect("consistent synthetic trial");
    let segments = (0..5)
        .map(|i| {
            let pick = |f: fn(&SegmentState) -> Vector3<f64>| -> Vec<Vector3<f64>> {
                if i == 0 {
                    Vec::new()
                } else {
                    states.iter().map(|s| f(&s[i])).collect()
                }
            };
            SegmentTruth {
                q: states.iter().map(|s| s[i].q).collect(),
                markers: Markers::empty(),
                omega: pick(|s| s.omega),
                alpha: pick(|s| s.alpha),
                v_com: pick(|s| s.v_com),
                a_com: pick(|s| s.a_com),
            }
        })
        .collect();
    SyntheticTrial {
        trial,
        truth: Truth {
            seed: 0,
            rate: f,
            time,
            heel_strikes: Vec::new(),
            segments,
            joints,
        },
    }
}
