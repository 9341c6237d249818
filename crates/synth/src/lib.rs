//! Synthetic trials with exact answers, made by the project itself, and the project's one
//! random generator ([`rng::SplitMix64`]). Every scenario returns a [`SyntheticTrial`]: the
//! trial as measured and its [`Truth`] (series a scenario does not define are empty).
//!
//! | scenario | what | for |
//! |---|---|---|
//! | [`synthetic_gait`], [`generate`] | a walking subject: anatomical markers with soft-tissue artefact and noise, a force plate, exact joint angles and wrenches (jets of Fourier series, [`jet`], [`model`], [`subject`]) | the embedded trial in `data/synthetic_gait/`, the demo, end-to-end tests |
//! | [`chain::chain_trial`] | a 4-segment chain of any geometry moving by harmonic Euler angles (optionally spinning through ±π), exact kinematics and wrenches, no markers | inverse dynamics against the truth, long trials |
//! | [`sss::sss_trial`] | a 4-segment limb that satisfies spherical joints exactly, noisy markers and a perturbed initial `Q` | multibody optimisation |
//!
//! The exact wrenches of every scenario come from one Newton–Euler recursion
//! ([`newton_euler`]). The MAT-file saving of the gait trial is in the facade (`kid3d::synth`),
//! which re-exports this crate; the gait trial as a C3D file's content is [`c3d::gait_c3d`].
//!
//! # The gait trial
//! A synthetic gait trial with exact ground truth: four consecutive gait cycles, varying
//! from stride to stride, of a right lower limb (foot, shank, thigh, pelvis) and a force
//! plate, in the toolbox's data format, with the true natural coordinates, joint angles and
//! joint wrenches beside it.
//!
//! ```
//! use kid3d_synth::synthetic_gait;
//! use kid3d_natcoord::joints::joint_kinematics;
//! let s = synthetic_gait(kid3d_synth::DEFAULT_SEED);
//! assert_eq!(s.trial.n_frames(), 441); // 4 × 1.1 s at 100 Hz, heel strikes at both ends
//! assert_eq!(s.truth.heel_strikes.len(), 5);
//! // the toolbox's joint kinematics of the true trial gives back the design angles
//! let jk = joint_kinematics(&s.true_trial()).unwrap();
//! let knee = &s.truth.joints[2];
//! for (got, exact) in jk[1].angles.iter().zip(&knee.angles) {
//!     assert!((got - exact).amax() < 1e-10);
//! }
//! ```
//!
//! # What is simulated
//! * **Subject** ([`subject`]): male, 75 kg, 1.75 m; segment lengths from de Leva (1996),
//!   hip joint centres from Bell et al. (1990), inertial parameters from the scaling
//!   equations of Dumas, Chèze & Verriest (2007).
//! * **Joints**: the ankle is a universal joint and the knee a hinge, on the axes the
//!   toolbox's UHS model derives from the segments' geometry ([`model::uhs_joint_angles`]:
//!   ankle θ₂ ≡ β_shank − 90° = 15.7°, the 16° of tibial torsion of the malleoli; knee θ₂ ≡
//!   3.0°, θ₃ ≡ 0°), the hip spherical, every joint centre coincident: each of the NNN, SSS
//!   and UHS models can represent the subject's true joints.
//! * **Motion** ([`model`]): hip, knee and ankle JCS angles (the toolbox's sequences: ZYX
//!   at the ankle between `Twu` of the shank and `Tuw` of the foot, ZXY at the knee and hip
//!   between `Twu` of the proximal and `Tuv` of the distal segment) and the pelvis trajectory
//!   (progression along +X at 1.15 m/s, vertical and lateral oscillations) as finite
//!   Fourier series of the 1.1 s cycle, sampled over four cycles through a gait clock whose
//!   cadence varies by ±3 % (strides of 1.08–1.12 s) with the angles' excursions varying by
//!   ±3 % ([`model::Variation`]); the segment poses follow by construction, so
//!   `Joint_Kinematics` of the true natural coordinates gives the design angles exactly.
//! * **Markers**: the anatomical landmarks of the user guide's construction table (foot:
//!   calcaneus, 1st and 5th metatarsal heads; shank: tibial tuberosity, fibula head,
//!   lateral and medial malleoli; thigh: great trochanter, lateral and medial epicondyles;
//!   pelvis: right and left anterior and posterior superior iliac spines), fixed in their
//!   segment, plus a soft-tissue-like artefact — per marker and coordinate, a random
//!   3-harmonic periodic displacement in the segment frame, RMS 1.5 mm (foot), 3 mm
//!   (shank, pelvis), 8 mm (thigh) — and white noise (0.5 mm per coordinate, ICS).
//! * **Natural coordinates of the trial**: built from the noisy markers by the guide's
//!   rules ([`subject::construct_q`]), as from measured data; the true ones are in
//!   [`Truth`] ([`SyntheticTrial::true_trial`] makes a trial of them).
//! * **Force plate**: the ground wrench of every stance (60 % of each cycle) with a double-hump
//!   vertical force of 1.1 body weights, braking–propulsion shear, a small free moment, and
//!   the centre of pressure rolling from heel to toe under the foot; `Joint(1).F`, `.M` the
//!   action of the foot on the plate at `rP₀` (the centre of pressure; zeros in swing).
//! * **Exact wrenches**: Newton–Euler with the analytic velocities and accelerations
//!   (second-order jets of the Fourier series, [`jet`]), see [`model`].
//!
//! # What the measured trial allows
//! Measured markers → SSS → inverse dynamics (any method, 100 Hz, 6 Hz cut-off) recovers
//! the exact joint moments within, as a fraction of each joint's amplitude, about 1 %
//! (ankle), 4–5 % (knee) and 5–7.5 % (hip) RMS over the interior cycles (max 2, 10, 14 %),
//! 15–26 % at the knee and hip in the first and last few frames (`tests/synth_invdyn.rs`,
//! with the breakdown); UHS does as well (its fixed ankle θ₂ and knee θ₂, θ₃ within 0.3°
//! and 0.7° of the truth's). The sources, none a defect of the truth (on the true motion
//! without filtering every method recovers the exact wrenches to O(dt²)): the residual
//! joint-centre error of the artefact under the ground force (the knee's largest part);
//! the 6 Hz filter, which takes away part of the motion's 4th–6th harmonics (3.6–5.5 Hz;
//! about 2 % at the knee, 4.5 % at the hip, more with GC), about half of it from the
//! 5th–6th harmonics of the fitted pelvis translation; at the ends, one-sided differences
//! and the marker noise through the filter's end transient (the heel strikes inside the
//! trial cause nothing extra).
//!
//! The first design of this subject (before 2026-12) had a realistic ankle θ₂ of −5°…0°
//! and knee ab/adduction and rotation curves, which the UHS model cannot represent (its
//! universal ankle holds θ₂ = β_shank − 90°, its hinge knee θ₂ and θ₃ fixed): UHS then
//! looked broken. The ankle's θ₁ and θ₃ were refitted so that the sole keeps the first
//! design's attitude (`make_synthetic --fit-ankle`), and the pelvis translation refitted
//! (`--fit`).
//!
//! # Randomness
//! [`rng::SplitMix64`] seeded with the seed; the artefact coefficients are drawn first
//! (segment 1..=4, marker, coordinate, harmonic, cosine then sine; the artefact is a
//! function of the gait phase, the same in every cycle), then the noise (frame-major:
//! frame, segment, marker, coordinate). The motion does not depend on the seed.
//!
//! # Files
//! `data/synthetic_gait/` holds `Segment.mat` and `Joint.mat` (the toolbox's format) and
//! `truth.mat` (`kid3d::synth::truth_arrays`) for [`DEFAULT_SEED`] at 100 Hz,
//! regenerated by `cargo run --release --example make_synthetic`.

pub mod c3d;
pub mod chain;
pub mod jet;
pub mod model;
pub mod newton_euler;
pub mod rng;
pub mod sss;
pub mod subject;

use std::f64::consts::PI;

use nalgebra::Vector3;

use kid3d_natcoord::{Markers, NaturalCoordinates, Segment, Trial};

use model::{GaitModel, State};
use rng::SplitMix64;
use subject::{construct_q, hip_joint_centres};

/// The seed of the committed files in `data/synthetic_gait/`.
pub const DEFAULT_SEED: u64 = 2007;

/// Default sampling frequency (Hz), as the toolbox's gait data.
pub const DEFAULT_RATE: f64 = 100.0;

/// Soft-tissue artefact RMS per coordinate (m) of segments 0..=4 at `artefact_scale = 1`.
pub const ARTEFACT_RMS: [f64; 5] = [0.0, 0.0015, 0.003, 0.008, 0.003];

/// Number of harmonics of the gait cycle in the soft-tissue artefact.
pub const ARTEFACT_HARMONICS: usize = 3;

/// Settings of [`synthetic_gait_with`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SynthOptions {
    /// Seed of the artefact and noise.
    pub seed: u64,
    /// Sampling frequency (Hz); frames at `t = k / rate`, `k = 0..=round(N T rate)` (`N` the
    /// motion's cycles).
    pub rate: f64,
    /// Factor on [`ARTEFACT_RMS`] (0 for none).
    pub artefact_scale: f64,
    /// White-noise standard deviation per coordinate (m; 0 for none).
    pub noise_sd: f64,
}

impl Default for SynthOptions {
    /// [`DEFAULT_SEED`], 100 Hz, artefact scale 1, noise 0.5 mm.
    fn default() -> Self {
        Self {
            seed: DEFAULT_SEED,
            rate: DEFAULT_RATE,
            artefact_scale: 1.0,
            noise_sd: 0.0005,
        }
    }
}

/// Ground truth of one body segment over frames (index 0, the force plate: `q` only, the
/// rest empty).
#[derive(Clone, Debug, PartialEq)]
pub struct SegmentTruth {
    /// True natural coordinates (before artefact).
    pub q: Vec<NaturalCoordinates>,
    /// Markers without artefact or noise (rigidly attached).
    pub markers: Markers,
    /// Angular velocity `ω` of the segment (rad/s, ICS).
    pub omega: Vec<Vector3<f64>>,
    /// Angular acceleration `α` (rad/s², ICS).
    pub alpha: Vec<Vector3<f64>>,
    /// Velocity of the centre of mass (m/s, ICS).
    pub v_com: Vec<Vector3<f64>>,
    /// Acceleration of the centre of mass (m/s², ICS).
    pub a_com: Vec<Vector3<f64>>,
}

/// Ground truth of one joint over frames; index `j` = joint `j` (0 the ground: angles and
/// displacements empty).
#[derive(Clone, Debug, PartialEq)]
pub struct JointTruth {
    /// JCS angles `[θ₁, θ₂, θ₃]` (rad), the toolbox's sequences.
    pub angles: Vec<Vector3<f64>>,
    /// JCS displacements (m): zero by construction (joint centres coincide; the hip's trial
    /// mean removed).
    pub displacements: Vec<Vector3<f64>>,
    /// Force (N, ICS): joint 0 the foot on the plate; 1..=3 the proximal segment on the distal
    /// one.
    pub force: Vec<Vector3<f64>>,
    /// Moment (N m, ICS) at the distal segment's `rP` (joint 0: at the centre of pressure).
    pub moment: Vec<Vector3<f64>>,
}

/// The exact answers of a synthetic trial.
#[derive(Clone, Debug, PartialEq)]
pub struct Truth {
    /// Seed used (0 for a scenario that draws nothing).
    pub seed: u64,
    /// Sampling frequency (Hz).
    pub rate: f64,
    /// Frame times (s).
    pub time: Vec<f64>,
    /// The frames nearest the right heel strikes, from the first frame (0) to the last
    /// (`n − 1`): gait cycle `c` spans frames `heel_strikes[c]..heel_strikes[c + 1]` (empty
    /// for a scenario without gait cycles).
    pub heel_strikes: Vec<usize>,
    /// Segments 0..=4.
    pub segments: Vec<SegmentTruth>,
    /// Joints 0..=3 (empty for a scenario without dynamics).
    pub joints: Vec<JointTruth>,
}

/// A synthetic trial and its truth.
#[derive(Clone, Debug, PartialEq)]
pub struct SyntheticTrial {
    /// The trial as measured: natural coordinates from the markers (artefact and noise),
    /// inertial parameters, markers, ground wrench.
    pub trial: Trial,
    /// The exact answers.
    pub truth: Truth,
}

/// The synthetic gait trial for `seed` with the default options ([`SynthOptions`]).
pub fn synthetic_gait(seed: u64) -> SyntheticTrial {
    synthetic_gait_with(&SynthOptions {
        seed,
        ..SynthOptions::default()
    })
}

/// The synthetic gait trial of [`GaitModel::standard`] with `options`.
///
/// ```
/// use kid3d_synth::{SynthOptions, synthetic_gait_with};
/// // 1 kHz, no artefact, no noise: the measured natural coordinates are the true ones
/// let s = synthetic_gait_with(&SynthOptions {
///     rate: 1000.0,
///     artefact_scale: 0.0,
///     noise_sd: 0.0,
///     ..SynthOptions::default()
/// });
/// assert_eq!(s.trial.n_frames(), 4401);
/// let (a, b) = (&s.trial.segments[3].q[2500], &s.truth.segments[3].q[2500]);
/// approx::assert_relative_eq!(a.rd, b.rd, epsilon = 1e-12);
/// ```
///
/// # Panics
/// If `options.rate` is not finite and positive.
pub fn synthetic_gait_with(options: &SynthOptions) -> SyntheticTrial {
    generate(&GaitModel::standard(), options)
}

/// Per marker and coordinate, the artefact coefficients `[a₁, b₁, …]` (m, design frame).
type Artefact = Vec<Vec<[[f64; 2 * ARTEFACT_HARMONICS]; 3]>>;

fn draw_artefact(model: &GaitModel, rng: &mut SplitMix64, scale: f64) -> Artefact {
    let sd = |i: usize| ARTEFACT_RMS[i] * scale / (ARTEFACT_HARMONICS as f64).sqrt();
    (0..5)
        .map(|i| {
            (0..model.subject.segments[i].markers.len())
                .map(|_| {
                    [0; 3].map(|_| [0.0; 2 * ARTEFACT_HARMONICS].map(|_| rng.normal() * sd(i)))
                })
                .collect()
        })
        .collect()
}

fn artefact_at(coefficients: &[[f64; 2 * ARTEFACT_HARMONICS]; 3], s: f64) -> Vector3<f64> {
    Vector3::from(coefficients.map(|c| {
        (0..ARTEFACT_HARMONICS)
            .map(|h| {
                let (sn, cs) = (2.0 * PI * (h + 1) as f64 * s).sin_cos();
                c[2 * h] * cs + c[2 * h + 1] * sn
            })
            .sum::<f64>()
    }))
}

/// Samples `model` with `options`: exact states, markers with artefact and noise, natural
/// coordinates from the markers, the trial and its truth.
///
/// # Panics
/// If `options.rate` is not finite and positive.
pub fn generate(model: &GaitModel, options: &SynthOptions) -> SyntheticTrial {
    assert!(
        options.rate.is_finite() && options.rate > 0.0,
        "synthetic_gait: rate must be finite and positive, got {}",
        options.rate
    );
    let span = model.motion.cycles as f64 * model.motion.period;
    let n = (span * options.rate).round() as usize + 1;
    let time: Vec<f64> = (0..n).map(|k| k as f64 / options.rate).collect();
    let heel_strikes = model
        .heel_strikes()
        .iter()
        .map(|t| ((t * options.rate).round() as usize).min(n - 1))
        .collect();
    let states: Vec<State> = time.iter().map(|&t| model.state(t)).collect();
    let mut rng = SplitMix64::new(options.seed);
    let artefact = draw_artefact(model, &mut rng, options.artefact_scale);

    // measured markers: design position + artefact (segment frame), posed, + noise (ICS)
    let mut measured: Vec<Vec<Vector3<f64>>> = vec![Vec::new(); 5];
    for t in &time {
        let poses = model.design_poses(*t);
        let s = model.phase(*t);
        for i in 1..=4 {
            let a = poses[i].matrix();
            let r = a.fixed_view::<3, 3>(0, 0);
            for (m, local) in model.subject.segments[i].markers.iter().enumerate() {
                let p = local + artefact_at(&artefact[i][m], s);
                let noise = Vector3::from([0; 3].map(|_| rng.normal() * options.noise_sd));
                measured[i].push(r * p + a.fixed_view::<3, 1>(0, 3) + noise);
            }
        }
    }
    let markers_of = |i: usize, positions: Vec<Vector3<f64>>| Markers {
        n_markers: if i == 0 {
            0
        } else {
            model.subject.segments[i].markers.len()
        },
        positions,
    };

    // natural coordinates from the measured markers (the guide's construction)
    let mut q_meas: Vec<Vec<NaturalCoordinates>> = (0..5).map(|_| Vec::with_capacity(n)).collect();
    for k in 0..n {
        let frame = |i: usize| {
            let m = model.subject.segments[i].markers.len();
            &measured[i][k * m..(k + 1) * m]
        };
        let pelvis = construct_q(4, frame(4), &Vector3::zeros());
        let (rhjc, _) = hip_joint_centres(frame(4));
        let thigh = construct_q(3, frame(3), &rhjc);
        let shank = construct_q(2, frame(2), &thigh.rd);
        let foot = construct_q(1, frame(1), &shank.rd);
        q_meas[0].push(states[k].segments[0].q);
        q_meas[1].push(foot);
        q_meas[2].push(shank);
        q_meas[3].push(thigh);
        q_meas[4].push(pelvis);
    }

    let grf_force: Vec<Vector3<f64>> = states.iter().map(|s| s.force[0]).collect();
    let grf_moment: Vec<Vector3<f64>> = states.iter().map(|s| s.moment[0]).collect();
    let segments: Vec<Segment> = q_meas
        .into_iter()
        .zip(measured)
        .enumerate()
        .map(|(i, (q, m))| Segment {
            q,
            inertial: (i > 0).then(|| *model.inertial(i)),
            markers: markers_of(i, m),
        })
        .collect();
    let trial = Trial::new(segments, grf_force.clone(), grf_moment.clone())
        .expect("synthetic series have one value per frame");

    let seg_truth = (0..5)
        .map(|i| {
            let pick = |f: fn(&model::SegmentState) -> Vector3<f64>| -> Vec<Vector3<f64>> {
                if i == 0 {
                    Vec::new()
                } else {
                    states.iter().map(|s| f(&s.segments[i])).collect()
                }
            };
            SegmentTruth {
                q: states.iter().map(|s| s.segments[i].q).collect(),
                markers: markers_of(
                    i,
                    states.iter().flat_map(|s| s.markers[i].clone()).collect(),
                ),
                omega: pick(|s| s.omega),
                alpha: pick(|s| s.alpha),
                v_com: pick(|s| s.v_com),
                a_com: pick(|s| s.a_com),
            }
        })
        .collect();
    let joints = (0..4)
        .map(|j| JointTruth {
            angles: if j == 0 {
                Vec::new()
            } else {
                states.iter().map(|s| s.angles[j - 1]).collect()
            },
            displacements: if j == 0 {
                Vec::new()
            } else {
                vec![Vector3::zeros(); n]
            },
            force: states.iter().map(|s| s.force[j]).collect(),
            moment: states.iter().map(|s| s.moment[j]).collect(),
        })
        .collect();
    SyntheticTrial {
        trial,
        truth: Truth {
            seed: options.seed,
            rate: options.rate,
            time,
            heel_strikes,
            segments: seg_truth,
            joints,
        },
    }
}

impl SyntheticTrial {
    /// The trial with the true natural coordinates and the markers without artefact or
    /// noise (same inertial parameters and ground wrench).
    pub fn true_trial(&self) -> Trial {
        let segments = self
            .trial
            .segments
            .iter()
            .zip(&self.truth.segments)
            .map(|(s, t)| Segment {
                q: t.q.clone(),
                inertial: s.inertial,
                markers: t.markers.clone(),
            })
            .collect();
        Trial {
            segments,
            grf_force: self.trial.grf_force.clone(),
            grf_moment: self.trial.grf_moment.clone(),
        }
    }
}
