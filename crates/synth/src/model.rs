//! The analytic gait model: pelvis trajectory and joint angles as finite Fourier series of
//! time, the pose of every segment by construction from the joint coordinate systems, the
//! ground wrench, and the exact Newton–Euler joint wrenches.
//!
//! # Poses
//! Each segment `i` has a design frame (see [`super::subject`]) and, from its design
//! natural coordinates `Qᵢ`, the constant frames `Fᵢᵘᵛ`, `Fᵢᵘʷ`, `Fᵢʷᵘ` (`Tuv`, `Tuw`, `Twu`
//! of `Qᵢ` in the design frame). With `Aᵢ(t)` the pose of the design frame in ICS:
//!
//! ```text
//! A₄ = [Ry(ρ) Rz(τ) Rx(ο), p(t)]                                        pelvis
//! A₃ = A₄ F₄ʷᵘ [R_ZXY(θ_hip),  F₄ʷᵘ⁻¹ r_RHJC] F₃ᵘᵛ⁻¹                      thigh
//! A₂ = A₃ F₃ʷᵘ [R_ZXY(θ_knee), 0]            F₂ᵘᵛ⁻¹                      shank
//! A₁ = A₂ F₂ʷᵘ [R_ZYX(θ_ankle), 0]           F₁ᵘʷ⁻¹                      foot
//! ```
//!
//! with `R_ZXY(θ) = Rz(θ₁) Rx(θ₂) Ry(θ₃)` and `R_ZYX(θ) = Rz(θ₁) Ry(θ₂) Rx(θ₃)`, so that
//! `Twu(Q_{j+1})⁻¹ T^d(Q_j)` — what `Joint_Kinematics` computes — is the joint matrix in
//! brackets: the JCS angles are `θ` exactly and, the joint centres coinciding (thigh `rD` =
//! shank `rP`, shank `rD` = foot `rP`, thigh `rP` = the pelvis' right hip joint centre), the
//! joint displacements are zero (at the hip, once the trial mean is removed). The natural
//! coordinates are `Qᵢ(t) = Aᵢ(t) Qᵢ` (points transformed, directions rotated).
//!
//! # Exact kinematics
//! Every pose is a product of elementary rotations of Fourier series and constant matrices,
//! evaluated with second-order jets ([`super::jet`]): `R`, `Ṙ`, `R̈`, `rP`, `ṙP`, `r̈P` are
//! exact, and for the `Tuv` frame of each segment (rotation `R`, origin `rP`)
//! `ω̃ = Ṙ Rᵀ`, `α = vee(R̈ Rᵀ − (R̈ Rᵀ)ᵀ)/2`, `r_C = rP + R rCs`, `a_C = r̈P + R̈ rCs`.
//!
//! # Ground wrench
//! During stance (`0 ≤ s < s_TO`, `s = (t mod T)/T`, `τ = s/s_TO`) the ground acts on the foot
//! with, `W = M g` the body weight,
//!
//! ```text
//! F_y = W (1.153 sin πτ + 0.403 sin 3πτ)      double hump, 1.1 W at the peaks, 0.75 W between
//! F_x = F_y (p_x − c_x) / (p_y − c_y)          the force points at p: braking, then propulsion
//! F_z = F_y (p_z − c_z) / (p_y − c_y)          (and medially)
//! T_y = −3 sin 2πτ  (N m)                      free moment about the vertical
//! ```
//!
//! at the centre of pressure `c`, the ground projection (`y = 0`) of the foot point
//! `H + λ(τ) (E − H)` (foot design frame; `H` under the heel, `E` under the first toe,
//! `λ = τ + 0.1 sin 2πτ`), `p` a point fixed in the pelvis near the body's centre of mass
//! (so that the reaction points at it, as in walking). The trial stores the opposite, the action of the foot on the
//! plate (`Joint(1).F = −F`, `Joint(1).M = −T`), as the toolbox does; zero in swing.
//!
//! # Exact wrenches
//! Newton–Euler from the foot up with `g = [0, −9.81, 0]` ([`crate::newton_euler`]): the
//! action of the proximal segment on each segment at its `r_P`, in ICS.

use std::f64::consts::PI;

use nalgebra::{Matrix3, Matrix4, Vector3};

use kid3d_natcoord::basis::{FrameKind, SegmentParameters, q2t};
use kid3d_rigid::homogeneous::tinv;

use kid3d_natcoord::{InertialParameters, NaturalCoordinates};

use crate::jet::{Fourier, PoseJet, RotJet, VecJet};
pub use crate::newton_euler::SegmentState;
use crate::newton_euler::joint_wrenches;
use crate::subject::{Subject, hip_joint_centres};

/// Gravity `g` (m/s², ICS, Y up), as the toolbox's `Dynamics_*`.
pub const GRAVITY: [f64; 3] = [0.0, -9.81, 0.0];

/// The ground reaction's shape (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct GroundSpec {
    /// Vertical force, coefficients of `sin πτ` and `sin 3πτ` (body weights).
    pub vertical: [f64; 2],
    /// The point `p` the reaction points at (pelvis design frame, m).
    pub aim: Vector3<f64>,
    /// Free moment `T_y = −free_moment sin 2πτ` (N m).
    pub free_moment: f64,
    /// Centre-of-pressure path, start `H` (foot design frame, m).
    pub cop_start: Vector3<f64>,
    /// Centre-of-pressure path, end `E` (foot design frame, m).
    pub cop_end: Vector3<f64>,
    /// Plate centre `rD₀` (ICS, m).
    pub plate_centre: Vector3<f64>,
}

/// The motion: gait cycle timing, pelvis trajectory and the joint angles of the toolbox's
/// joint coordinate systems (rad after scaling; tables in degrees and metres).
#[derive(Clone, Debug, PartialEq)]
pub struct Motion {
    /// Gait cycle period `T` (s); heel strike at `t = 0` and `t = T`.
    pub period: f64,
    /// Toe-off, as a fraction `s_TO` of the cycle.
    pub toe_off: f64,
    /// Pelvis design-frame origin (mid-ASIS) `[x, y, z]` (m, ICS).
    pub pelvis_position: [Fourier; 3],
    /// Pelvis attitude `[ρ, τ, ο]`: `R = Ry(ρ) Rz(τ) Rx(ο)` (rotation, tilt, obliquity).
    pub pelvis_attitude: [Fourier; 3],
    /// JCS angles `[θ₁, θ₂, θ₃]` of joint `j + 1` (0 ankle ZYX, 1 knee ZXY, 2 hip ZXY), as
    /// functions of the gait clock `τ` (see [`Variation`]).
    pub angles: [[Fourier; 3]; 3],
    /// Ground reaction.
    pub ground: GroundSpec,
    /// Number `N` of consecutive gait cycles sampled (heel strike at both ends).
    pub cycles: usize,
    /// Stride-to-stride variation.
    pub variation: Variation,
}

/// Smooth stride-to-stride variation of the motion, exact to the second derivative.
///
/// * Cadence: every series is a function of the gait clock
///   `τ(t) = t + a sin(3π t / (N T))`, `a = δ N T / (3π)`, so that `τ̇ = 1 + δ cos(3πt/(NT))`:
///   the strides last `T / (1 ± δ)` or so, the trial still spans exactly `N` cycles
///   (`τ(0) = 0`, `τ(NT) = NT`), and the body covers the same path at the varying pace
///   (the progression is `1.15 τ` m: the stride length is kept, the speed follows the
///   cadence, and the stance foot stays where the design put it).
/// * Excursion: the joint angles and the pelvis attitude swing about their means by the
///   factor `g(t) = 1 + ε sin(2π t / (P T) + φ)`, `y = c₀ + g (x(τ) − c₀)` (an angle held
///   constant stays so).
///
/// `δ = ε = 0` gives the same cycle repeated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Variation {
    /// Relative amplitude `δ` of the cadence variation.
    pub cadence: f64,
    /// Relative amplitude `ε` of the excursion variation.
    pub excursion: f64,
    /// Period `P` of the excursion variation, in gait cycles.
    pub excursion_period: f64,
    /// Phase `φ` of the excursion variation (rad).
    pub excursion_phase: f64,
}

impl Variation {
    /// No variation: every cycle the same.
    pub const NONE: Variation = Variation {
        cadence: 0.0,
        excursion: 0.0,
        excursion_period: 1.0,
        excursion_phase: 0.0,
    };
}

/// The constant JCS angles that make the subject's true ankle the universal joint and its
/// knee the hinge of the toolbox's UHS model, on the axes that model derives from the
/// segments' geometry: `(ankle θ₂, knee θ₂, knee θ₃)` (rad).
///
/// * Ankle (ZYX between `Twu` of the shank and `Tuw` of the foot): UHS holds
///   `w_shank · u_foot = cos β_shank`; the foot's `u` is the `X` axis of its `Tuw` frame, whose
///   `Z` component in the shank's `Twu` frame is `−sin θ₂`, so `θ₂ = −asin(cos β_shank)`
///   (`= β_shank − 90°`), `θ₁` (about `w_shank`) and `θ₃` (about `u_foot`) free.
/// * Knee (ZXY between `Twu` of the thigh and `Tuv` of the shank): UHS holds
///   `w_thigh · v_shank = L_shank cos α_thigh` and `w_thigh · u_shank = cos β_thigh`, i.e.
///   `w_thigh` has the fixed coordinates `d = (cos β_t, (cos α_t − cos γ_s cos β_t)/sin γ_s,
///   √(1 − d₁² − d₂²))` in the shank's `Tuv` frame; with `R = Rz(θ₁) Rx(θ₂) Ry(θ₃)`,
///   `Rᵀ e_z = (−cos θ₂ sin θ₃, sin θ₂, cos θ₂ cos θ₃) = d`, so `θ₂ = asin d₂`,
///   `θ₃ = atan2(−d₁, d₃)`, and `θ₁` (about `w_thigh`) free.
///
/// The geometry is that of the subject's design natural coordinates (the toolbox's UHS
/// takes the mean over frames of the measured ones, close to it).
pub fn uhs_joint_angles(subject: &Subject) -> (f64, f64, f64) {
    let shank = SegmentParameters::from_q(&subject.segments[2].q);
    let thigh = SegmentParameters::from_q(&subject.segments[3].q);
    let ankle_theta2 = -shank.cos_beta.asin();
    let sin_gamma = (1.0 - shank.cos_gamma * shank.cos_gamma).sqrt();
    let d1 = thigh.cos_beta;
    let d2 = (thigh.cos_alpha - shank.cos_gamma * thigh.cos_beta) / sin_gamma;
    let d3 = (1.0 - d1 * d1 - d2 * d2).sqrt();
    (ankle_theta2, d2.asin(), (-d1).atan2(d3))
}

/// Knee flexion (deg) of the standard motion; `θ₁ = −flexion` in the toolbox's convention.
const KNEE_FLEXION: [f64; 13] = [
    21.88, -3.77, -18.95, -13.55, 9.24, 0.47, 2.99, -0.58, 0.07, -0.34, 0.12, -0.03, 0.26,
];

impl Motion {
    /// The standard motion (for [`Subject::standard`]): gait cycles of `T = 1.1` s from right
    /// heel strike, toe-off at 60 %, curves shaped after normal adult gait (Perry 1992, *Gait
    /// analysis: normal and pathological function*; Winter 1991, *The biomechanics and motor
    /// control of human gait*) as 6-harmonic Fourier series (coefficients in degrees,
    /// `[c₀, a₁, b₁, …]`): hip flexion +32°…−5°, knee flexion 3°…60° with an 18°
    /// loading-response bump, ankle dorsiflexion +11°…−15°, hip ab/adduction and rotation
    /// within ±6°; the ankle's θ₂ and the knee's θ₂, θ₃ fixed (a universal ankle and a hinge
    /// knee, [`uhs_joint_angles`]).
    ///
    /// Design (done once, off line): the stance part of the hip curve was solved, in the
    /// sagittal plane, for the pelvis to progress at a uniform 1.15 m/s over a foot that
    /// rolls on its heel, lies flat and rolls on its forefoot; the ankle curve followed from a
    /// foot-pitch profile (+14° at heel strike, flat from 9 % to 30 %, −60° at toe-off). When
    /// the ankle became the universal joint and the knee the hinge, the ankle's θ₁ and θ₃
    /// were refitted so that the sole's normal keeps that design's attitude phase by phase
    /// (`cargo run --example make_synthetic -- --fit-ankle`). The pelvis translation
    /// (progression 1.15 m/s, harmonics within 1.5 cm) is fitted by least squares on the full
    /// 3-D model so that the points under the heel and the metatarsal heads stay on the floor
    /// in stance (residual sliding 0.8 mm RMS along the progression, 7 mm across) and the
    /// foot clears it in swing: `cargo run --example make_synthetic -- --fit`. The pelvis
    /// attitude is set by hand: rotation ±5°, anterior tilt 10° ± 1.5°, obliquity ±4°.
    pub fn standard() -> Self {
        Self::standard_for(&Subject::standard())
    }

    /// [`Motion::standard`] for `subject`: its ankle θ₂ and knee θ₂, θ₃ held at
    /// [`uhs_joint_angles`] of the subject (a universal ankle and a hinge knee on the UHS
    /// model's axes), four cycles with the standard [`Variation`] (cadence ±3 %, excursions
    /// ±3 % over 3.1 cycles).
    pub fn standard_for(subject: &Subject) -> Self {
        let knee_theta1: Vec<f64> = KNEE_FLEXION.iter().map(|c| -c).collect();
        let (ankle_theta2, knee_theta2, knee_theta3) = uhs_joint_angles(subject);
        let fixed = |a: f64| Fourier::degrees(&[a.to_degrees()]);
        Self {
            cycles: 4,
            variation: Variation {
                cadence: 0.03,
                excursion: 0.03,
                excursion_period: 3.1,
                excursion_phase: 0.7,
            },
            period: 1.1,
            toe_off: 0.6,
            pelvis_position: [
                Fourier::metres(
                    &[
                        0.0, 0.0001, 0.0026, 0.0010, -0.0026, -0.0003, 0.0001, -0.0002, 0.0000,
                        -0.0004, -0.0009, -0.0010, -0.0009,
                    ],
                    1.15,
                ),
                Fourier::metres(
                    &[
                        0.9712, 0.0045, -0.0002, -0.0057, -0.0041, -0.0049, -0.0007, 0.0034,
                        0.0031, 0.0005, -0.0007, 0.0020, -0.0018,
                    ],
                    0.0,
                ),
                Fourier::metres(
                    &[
                        0.0, 0.0023, -0.0140, 0.0134, -0.0003, -0.0026, 0.0042, -0.0001, -0.0010,
                        0.0009, -0.0010, -0.0017, -0.0012,
                    ],
                    0.0,
                ),
            ],
            pelvis_attitude: [
                Fourier::degrees(&[0.0, 5.0, 0.0]),
                Fourier::degrees(&[-10.0, 0.0, 0.0, -1.5, 0.0]),
                Fourier::degrees(&[0.0, 0.0, -4.0]),
            ],
            angles: [
                [
                    Fourier::degrees(&[
                        0.04, 0.95, 6.29, -3.15, -5.38, -0.34, 1.12, 1.65, -0.57, -0.10, -0.84,
                        0.40, 0.10,
                    ]),
                    fixed(ankle_theta2),
                    Fourier::degrees(&[
                        -2.53, 0.94, -1.72, 0.77, -0.04, 1.22, -0.52, 0.31, -0.29, -0.04, -0.10,
                        -0.02, 0.05,
                    ]),
                ],
                [
                    Fourier::degrees(&knee_theta1),
                    fixed(knee_theta2),
                    fixed(knee_theta3),
                ],
                [
                    Fourier::degrees(&[
                        15.18, 18.12, -5.11, -2.16, 0.20, -0.76, 0.45, -0.28, 0.25, -0.10, -0.15,
                        -0.09, 0.16,
                    ]),
                    Fourier::degrees(&[1.03, 0.55, 5.59, 0.86, -0.16, -0.56, 0.29, 0.09, 0.06]),
                    Fourier::degrees(&[1.83, 3.77, 1.73, -2.04, -0.72, -0.48, 0.30]),
                ],
            ],
            ground: GroundSpec {
                vertical: [1.153, 0.403],
                aim: Vector3::new(-0.03, 0.08, 0.0),
                free_moment: 3.0,
                cop_start: Vector3::new(-0.03, -0.07, 0.0),
                cop_end: Vector3::new(0.19, -0.07, -0.02),
                plate_centre: Vector3::new(0.25, 0.0, 0.08),
            },
        }
    }
}

/// Exact state of the model at one instant.
#[derive(Clone, Debug, PartialEq)]
pub struct State {
    /// Time `t` (s).
    pub time: f64,
    /// Segments 0..=4; segment 0 (the force plate) holds only its `Q`
    /// (`u₀ = X`, `rP₀` = centre of pressure or zeros, `rD₀` = plate centre, `w₀ = Z`), its
    /// other fields zero.
    pub segments: [SegmentState; 5],
    /// Marker positions without artefact or noise, per segment (design order).
    pub markers: [Vec<Vector3<f64>>; 5],
    /// JCS angles of joints 1, 2, 3 (index 0..3) (rad).
    pub angles: [Vector3<f64>; 3],
    /// Joint forces, index `j` = joint `j`: 0 the foot on the plate at the centre of
    /// pressure, 1..=3 the proximal on the distal segment at the distal `rP` (N, ICS).
    pub force: [Vector3<f64>; 4],
    /// Joint moments, as `force` (N m, ICS).
    pub moment: [Vector3<f64>; 4],
    /// Whether the foot is on the plate.
    pub contact: bool,
}

/// The analytic model: subject, motion and the constant frames derived from them.
#[derive(Clone, Debug, PartialEq)]
pub struct GaitModel {
    /// The subject.
    pub subject: Subject,
    /// The motion.
    pub motion: Motion,
    /// Gravity (m/s², ICS).
    pub gravity: Vector3<f64>,
    /// `[Fᵘᵛ, Fᵘʷ, Fʷᵘ]` per segment (index 0 unused).
    frames: Vec<[Matrix4<f64>; 3]>,
    /// Inertial parameters per segment (index 0 unused).
    inertial: Vec<InertialParameters>,
    /// The right hip joint centre in the pelvis' `Twu` frame.
    hip_offset: Vector3<f64>,
}

fn point(t: &Matrix4<f64>, p: &Vector3<f64>) -> Vector3<f64> {
    t.fixed_view::<3, 3>(0, 0) * p + t.fixed_view::<3, 1>(0, 3)
}

impl GaitModel {
    /// The model of [`Subject::standard`] walking with [`Motion::standard`].
    pub fn standard() -> Self {
        Self::new(Subject::standard(), Motion::standard())
    }

    /// The model of `subject` walking with `motion`.
    pub fn new(subject: Subject, motion: Motion) -> Self {
        let mut frames = vec![[Matrix4::identity(); 3]];
        let mut inertial = vec![InertialParameters {
            mass: 0.0,
            com: Vector3::zeros(),
            inertia: Matrix3::zeros(),
        }];
        for i in 1..=4 {
            let q = &subject.segments[i].q;
            frames.push([
                q2t(q, FrameKind::Uv),
                q2t(q, FrameKind::Uw),
                q2t(q, FrameKind::Wu),
            ]);
            inertial.push(subject.inertial(i));
        }
        let (rhjc, _) = hip_joint_centres(&subject.segments[4].markers);
        let hip_offset = point(&tinv(&frames[4][2]), &rhjc);
        Self {
            subject,
            motion,
            gravity: Vector3::from(GRAVITY),
            frames,
            inertial,
            hip_offset,
        }
    }

    /// Inertial parameters of segment `i` (1..=4).
    pub fn inertial(&self, i: usize) -> &InertialParameters {
        &self.inertial[i]
    }

    /// The gait clock `τ(t)` and its derivatives ([`Variation`]).
    pub fn clock(&self, t: f64) -> [f64; 3] {
        let m = &self.motion;
        let span = m.cycles as f64 * m.period;
        let k = 3.0 * PI / span;
        let a = m.variation.cadence / k;
        let (s, c) = (k * t).sin_cos();
        [t + a * s, 1.0 + a * k * c, -a * k * k * s]
    }

    /// The excursion factor `g(t)` and its derivatives ([`Variation`]).
    fn excursion(&self, t: f64) -> [f64; 3] {
        let v = &self.motion.variation;
        let w = 2.0 * PI / (v.excursion_period * self.motion.period);
        let (s, c) = (w * t + v.excursion_phase).sin_cos();
        let e = v.excursion;
        [1.0 + e * s, e * w * c, -e * w * w * s]
    }

    /// The jet of `f` at `t` through the gait clock (chain rule), its excursion about its
    /// mean scaled by [`GaitModel::excursion`] if `swing`.
    fn eval(&self, f: &Fourier, t: f64, swing: bool) -> [f64; 3] {
        let [tau, d1, d2] = self.clock(t);
        let [x, xs, xss] = f.eval(tau, self.motion.period);
        let (x1, x2) = (xs * d1, xss * d1 * d1 + xs * d2);
        if !swing {
            return [x, x1, x2];
        }
        let c0 = f.coefficients.first().copied().unwrap_or(0.0) * f.scale;
        let [g0, g1, g2] = self.excursion(t);
        let d = x - c0;
        [
            c0 + g0 * d,
            g1 * d + g0 * x1,
            g2 * d + 2.0 * g1 * x1 + g0 * x2,
        ]
    }

    /// The JCS angle jets of joint `j` (1..=3) at `t`.
    fn angle_jets(&self, j: usize, t: f64) -> [[f64; 3]; 3] {
        let a = &self.motion.angles[j - 1];
        [0, 1, 2].map(|k| self.eval(&a[k], t, true))
    }

    /// Times of the right heel strikes `τ(t) = kT`, `k = 0..=N` (Newton's method on the
    /// monotone clock).
    pub fn heel_strikes(&self) -> Vec<f64> {
        self.clock_times(0.0, self.motion.cycles + 1)
    }

    /// Times of the right toe-offs `τ(t) = (k + s_TO) T`, `k = 0..N` (the `N` stances of
    /// the trial; [`Motion::toe_off`]).
    pub fn toe_offs(&self) -> Vec<f64> {
        self.clock_times(self.motion.toe_off, self.motion.cycles)
    }

    /// The times `t` where the clock reads `τ(t) = (k + fraction) T`, `k = 0..count`.
    fn clock_times(&self, fraction: f64, count: usize) -> Vec<f64> {
        let m = &self.motion;
        (0..count)
            .map(|k| {
                let target = (k as f64 + fraction) * m.period;
                let mut t = target;
                for _ in 0..50 {
                    let [tau, d1, _] = self.clock(t);
                    let step = (tau - target) / d1;
                    t -= step;
                    if step.abs() < 1e-15 * m.period {
                        break;
                    }
                }
                t
            })
            .collect()
    }

    /// The joint rotation jet of joint `j` (ankle ZYX, knee and hip ZXY).
    fn joint_rotation(&self, j: usize, t: f64) -> RotJet {
        let [t1, t2, t3] = self.angle_jets(j, t);
        let (second, third) = if j == 1 { (1, 0) } else { (0, 1) };
        RotJet::elementary(2, t1)
            .mul(&RotJet::elementary(second, t2))
            .mul(&RotJet::elementary(third, t3))
    }

    /// Poses `Aᵢ(t)` of the design frames of segments 1..=4 (index 0: identity).
    pub fn design_poses(&self, t: f64) -> [PoseJet; 5] {
        let m = &self.motion;
        let [px, py, pz] = [0, 1, 2].map(|k| self.eval(&m.pelvis_position[k], t, false));
        let [rho, tau, obl] = [0, 1, 2].map(|k| self.eval(&m.pelvis_attitude[k], t, true));
        let pelvis = PoseJet {
            rot: RotJet::elementary(1, rho)
                .mul(&RotJet::elementary(2, tau))
                .mul(&RotJet::elementary(0, obl)),
            pos: VecJet::from_components(px, py, pz),
        };
        let c = |m: &Matrix4<f64>| PoseJet::constant(m);
        let f = &self.frames;
        let joint = |j: usize, offset: Vector3<f64>| PoseJet {
            rot: self.joint_rotation(j, t),
            pos: VecJet::constant(offset),
        };
        let thigh = pelvis
            .compose(&c(&f[4][2]))
            .compose(&joint(3, self.hip_offset))
            .compose(&c(&tinv(&f[3][0])));
        let shank = thigh
            .compose(&c(&f[3][2]))
            .compose(&joint(2, Vector3::zeros()))
            .compose(&c(&tinv(&f[2][0])));
        let foot = shank
            .compose(&c(&f[2][2]))
            .compose(&joint(1, Vector3::zeros()))
            .compose(&c(&tinv(&f[1][1])));
        let identity = c(&Matrix4::identity());
        [identity, foot, shank, thigh, pelvis]
    }

    /// Phase `s ∈ [0, 1)` of time `t` in its gait cycle (of the clock `τ(t)`).
    pub fn phase(&self, t: f64) -> f64 {
        let x = self.clock(t)[0] / self.motion.period;
        x - x.floor()
    }

    /// The ground reaction on the foot at `t`: `(F, T_y ŷ, centre of pressure)`, or `None`
    /// in swing. `foot` and `pelvis` are the design poses at `t`.
    pub fn ground_reaction(
        &self,
        t: f64,
        foot: &PoseJet,
        pelvis: &PoseJet,
    ) -> Option<(Vector3<f64>, Vector3<f64>, Vector3<f64>)> {
        let s = self.phase(t);
        let g = &self.motion.ground;
        if s >= self.motion.toe_off {
            return None;
        }
        let tau = s / self.motion.toe_off;
        let w = self.subject.mass * self.gravity.norm();
        let fy = w * (g.vertical[0] * (PI * tau).sin() + g.vertical[1] * (3.0 * PI * tau).sin());
        let ty = -g.free_moment * (2.0 * PI * tau).sin();
        let lambda = tau + 0.1 * (2.0 * PI * tau).sin();
        let local = g.cop_start + (g.cop_end - g.cop_start) * lambda;
        let mut cop = foot.point(&local).p;
        cop.y = 0.0;
        let d = pelvis.point(&g.aim).p - cop;
        let (fx, fz) = (fy * d.x / d.y, fy * d.z / d.y);
        Some((Vector3::new(fx, fy, fz), Vector3::new(0.0, ty, 0.0), cop))
    }

    /// The exact state at time `t` (s): poses, natural coordinates, markers, exact
    /// kinematics of the `Tuv` frames and the exact joint wrenches (module docs).
    ///
    /// ```
    /// use kid3d_synth::model::GaitModel;
    /// let model = GaitModel::standard();
    /// let s = model.state(0.2);
    /// assert!(s.contact);
    /// // the shank's proximal endpoint is the thigh's distal one
    /// approx::assert_relative_eq!(s.segments[2].q.rp, s.segments[3].q.rd, epsilon = 1e-14);
    /// // Newton for the foot: F_ankle = m (a_C − g) + F_0
    /// let m = model.inertial(1).mass;
    /// let f = (s.segments[1].a_com - model.gravity) * m + s.force[0];
    /// approx::assert_relative_eq!(s.force[1], f, epsilon = 1e-12);
    /// ```
    pub fn state(&self, t: f64) -> State {
        let poses = self.design_poses(t);
        let zero = Vector3::zeros();
        let mut segments = [SegmentState::zeros(); 5];
        let mut markers: [Vec<Vector3<f64>>; 5] = Default::default();
        for i in 1..=4 {
            let a = &poses[i];
            let geo = &self.subject.segments[i];
            let q = &geo.q;
            let design = a.matrix();
            let world_q = NaturalCoordinates::new(
                a.rot.r * q.u,
                point(&design, &q.rp),
                point(&design, &q.rd),
                a.rot.r * q.w,
            );
            let tuv = a.compose(&PoseJet::constant(&self.frames[i][0]));
            let c = tuv.point(&self.inertial[i].com);
            segments[i] = SegmentState {
                q: world_q,
                r: tuv.rot.r,
                omega: tuv.rot.omega(),
                alpha: tuv.rot.alpha(),
                com: c.p,
                v_com: c.d1,
                a_com: c.d2,
            };
            markers[i] = geo.markers.iter().map(|m| point(&design, m)).collect();
        }
        let ground = self.ground_reaction(t, &poses[1], &poses[4]);
        let (f0, m0, cop) = match ground {
            Some((f, m, cop)) => (-f, -m, cop),
            None => (zero, zero, zero),
        };
        segments[0].q = NaturalCoordinates::new(
            Vector3::x(),
            cop,
            self.motion.ground.plate_centre,
            Vector3::z(),
        );
        let (force, moment) = joint_wrenches(&segments, &self.inertial, f0, m0, cop, self.gravity);
        let angles = [1, 2, 3].map(|j| {
            let a = self.angle_jets(j, t);
            Vector3::new(a[0][0], a[1][0], a[2][0])
        });
        State {
            time: t,
            segments,
            markers,
            angles,
            force,
            moment,
            contact: ground.is_some(),
        }
    }
}
