//! Inverse dynamics on the embedded synthetic gait trial against its exact wrenches: what
//! each source of error contributes, and the error of the realistic pipeline (measured
//! markers → SSS multibody optimisation → the four methods with the default options,
//! f = 100 Hz, fc = 6 Hz).
//!
//! Errors are per frame `|M − M_true|` (N m, norm of the ICS moment; forces likewise), as a
//! percentage of the joint's amplitude `max |M_true|` (ankle 92.7, knee 39.6, hip 81.4 N m;
//! forces 826, 797, 744 N), split into the **interior** frames (`EDGE..n − EDGE`, 91 of
//! 111) and the **ends** (the first and last `EDGE` = 10 frames, where the differences are
//! one-sided and the zero-phase filter runs on its reflected padding; both ends are heel
//! strikes).
//!
//! What was measured (seed 2007, `cargo test --release --test synth_invdyn -- --nocapture`),
//! moment RMS / max over the interior (VE; GC in brackets where it differs), max at the ends:
//!
//! | case | ankle | knee | hip |
//! |---|---|---|---|
//! | true Q, unfiltered | 0.0 / 0.0, ends 0.5 | 0.3 / 0.7, ends 12 | 0.6 / 0.9, ends 8 |
//! | true Q, 6 Hz | 0.1 / 0.2 | 2.5 / 4.8 (4.1 / 7.3) | 4.5 / 7.4 (7.1 / 10.7) |
//! | true Q, 3 cycles, 6 Hz, middle cycle | same | same, ends 2.6 | same, ends 5.1 |
//! | noise only → SSS, 6 Hz | 0.2 / 0.5 | 2.6 / 4.8, ends 20 | 4.5 / 7.1, ends 24 |
//! | artefact only → SSS, 6 Hz | 1.0 / 1.9 | 6.0 / 11.4 | 5.2 / 8.8 (7.5 / 11.1) |
//! | measured → SSS, 6 Hz | 1.0 / 2.1, ends 0.8 | 6.1/12.1 (6.9/13.4), ends 20 | 5.1/8.7 (7.5/11.2), ends 24 |
//! | measured, no MBO, 6 Hz | 1.7 / 3.0 | 10.0 / 19.7 | 6.2 / 13.5, ends 39 |
//!
//! Hence (no defect of the generator: on the true motion without filtering the methods
//! recover the exact wrenches to O(dt²) in the interior, the truth being consistent with
//! Newton–Euler, gravity and the centre of pressure):
//! * **ends**: the one-sided differences of the first and last frames (12 % at the knee on the
//!   true motion, gone on three cycles) and, with marker noise, the filter's end effect on
//!   the reflected padding (20–24 % at the knee and hip in the first and last 3 frames);
//! * **interior, filtering**: the 6 Hz low-pass removes part of the motion itself — its
//!   4th–6th harmonics (3.6–5.5 Hz; the gain of the zero-phase 4th-order Butterworth is
//!   0.98, 0.91, 0.69 there), which carry much of the accelerations (k² weighting) — a
//!   bias of 2.5–4.5 % RMS (up to 7 %) at the knee and hip, largest near toe-off, larger
//!   for GC (4 and 7 %), which filters the natural coordinates' `Q̇` component-wise and
//!   differentiates it again instead of filtering `ω`, `α`, `v`, `a`. Half of this bias
//!   comes from the 5th and 6th harmonics of the pelvis translation (2–3 mm each, what the
//!   design-time fit needs to keep the stance foot on the floor; the pelvis acceleration
//!   peaks at 7 m/s² vertically and 5.5 m/s² laterally): truncated to 4 harmonics the
//!   hip's bias falls from 4.5 to 2.2 % RMS, and with the joint angles truncated too, to
//!   0.6 % (measured once, on three cycles of a modified motion). The ground wrench is not filtered
//!   (continuous, with a change of slope at heel strike and toe-off), and the motion being
//!   smooth there is no heel-strike transient for the filter to smear: on three cycles the
//!   middle cycle shows no extra error at its heel strikes;
//! * **interior, artefact**: the joint centres stay a few mm off after SSS (knee 4 mm RMS,
//!   6 mm max, `tests/synth_mbo.rs`), and a lever-arm error `Δr` under the ground force
//!   (≈ 800 N) moves the moment by `|Δr × F|`: 6 mm × 800 N ≈ 5 N m = 12 % of the knee's
//!   amplitude, the knee's worst interior frame (mid-stance, 46). The multibody optimisation
//!   halves the knee error against the segment-wise `Q` (19.7 % max).

use std::ops::Range;

use nalgebra::Vector3;

use kid3d::invdyn::{InverseDynamics, Method, Options, inverse_dynamics};
use kid3d::mbo::{Chain, multibody_optimisation};
use kid3d::natcoord::joints::joint_kinematics;
use kid3d::synth::model::GaitModel;
use kid3d::synth::{DEFAULT_SEED, SynthOptions, Truth, synthetic_gait, synthetic_gait_with};
use kid3d::{Markers, Segment, Trial};

/// Frames at each end counted as "ends" (the filter's transient on its padding and the
/// one-sided differences fade within about 8 frames at 100 Hz and 6 Hz).
const EDGE: usize = 10;

const JOINTS: [&str; 3] = ["ankle", "knee", "hip"];

fn rms(v: &[f64]) -> f64 {
    (v.iter().map(|x| x * x).sum::<f64>() / v.len().max(1) as f64).sqrt()
}

fn amax(v: &[f64]) -> f64 {
    v.iter().copied().fold(0.0, f64::max)
}

fn peak_norm(v: &[Vector3<f64>]) -> f64 {
    v.iter().map(|x| x.norm()).fold(0.0, f64::max)
}

/// Errors of one method at one joint (% of the amplitude).
#[derive(Clone, Copy, Debug)]
struct Errors {
    /// Moment: RMS and max over the interior frames, max over the ends.
    moment: [f64; 3],
    /// Force: the same.
    force: [f64; 3],
}

fn split(e: &[f64], amp: f64) -> [f64; 3] {
    let n = e.len();
    let inner = &e[EDGE..n - EDGE];
    let ends: Vec<f64> = e[..EDGE].iter().chain(&e[n - EDGE..]).copied().collect();
    [rms(inner), amax(inner), amax(&ends)].map(|x| 100.0 * x / amp)
}

/// Inverse dynamics of `trial` by the four methods at 100 Hz with cut-off `fc`.
fn dynamics(trial: &Trial, fc: Option<f64>) -> Vec<InverseDynamics> {
    let options = Options::default().with_f(100.0).with_fc(fc);
    Method::ALL
        .iter()
        .map(|&m| inverse_dynamics(trial, m, &options).unwrap())
        .collect()
}

/// `errors[method][joint − 1]` of `results` over `frames` against the truth (frame
/// `frames.start` of the results = truth frame 0).
fn errors(results: &[InverseDynamics], truth: &Truth, frames: Range<usize>) -> Vec<[Errors; 3]> {
    results
        .iter()
        .map(|id| {
            [1, 2, 3].map(|j| {
                let exact = &truth.joints[j];
                let err = |got: &[Vector3<f64>], want: &[Vector3<f64>]| -> Vec<f64> {
                    frames
                        .clone()
                        .map(|k| (got[k] - want[k - frames.start]).norm())
                        .collect()
                };
                Errors {
                    moment: split(
                        &err(&id.joints[j].moment, &exact.moment),
                        peak_norm(&exact.moment),
                    ),
                    force: split(
                        &err(&id.joints[j].force, &exact.force),
                        peak_norm(&exact.force),
                    ),
                }
            })
        })
        .collect()
}

fn print(label: &str, e: &[[Errors; 3]]) {
    for (j, name) in JOINTS.iter().enumerate() {
        let mut line = format!("{label:26} {name:5} M rms/max|ends %:");
        for (m, row) in Method::ALL.iter().zip(e) {
            let x = row[j].moment;
            line += &format!(" {} {:4.1}/{:4.1}|{:4.1}", m.name(), x[0], x[1], x[2]);
        }
        line += "  F:";
        for (m, row) in Method::ALL.iter().zip(e) {
            let x = row[j].force;
            line += &format!(" {} {:4.1}/{:4.1}|{:4.1}", m.name(), x[0], x[1], x[2]);
        }
        eprintln!("{line}");
    }
}

/// The true trial over `cycles` gait cycles from `t0`, at `rate` (the generator's model
/// sampled beyond the one committed cycle: the motion is periodic but for the progression).
fn true_trial_over(model: &GaitModel, t0: f64, cycles: usize, rate: f64) -> Trial {
    let n = (model.motion.period * rate).round() as usize * cycles + 1;
    let states: Vec<_> = (0..n).map(|k| model.state(t0 + k as f64 / rate)).collect();
    let segments = (0..5)
        .map(|i| Segment {
            q: states.iter().map(|s| s.segments[i].q).collect(),
            inertial: (i > 0).then(|| *model.inertial(i)),
            markers: Markers {
                n_markers: if i == 0 {
                    0
                } else {
                    model.subject.segments[i].markers.len()
                },
                positions: states.iter().flat_map(|s| s.markers[i].clone()).collect(),
            },
        })
        .collect();
    let f = states.iter().map(|s| s.force[0]).collect();
    let m = states.iter().map(|s| s.moment[0]).collect();
    Trial::new(segments, f, m).unwrap()
}

#[test]
fn error_sources_on_the_true_motion() {
    let s = synthetic_gait(DEFAULT_SEED);
    let n = s.trial.n_frames();
    let truth = &s.truth;
    let true_trial = s.true_trial();

    // 1. no filter: central differences at 100 Hz, O(dt²) in the interior; one-sided at the
    //    first and last frames
    let e = errors(&dynamics(&true_trial, None), truth, 0..n);
    print("true Q, unfiltered", &e);
    for row in &e {
        for (j, x) in row.iter().enumerate() {
            assert!(x.moment[1] < 1.5, "{}: {:?}", JOINTS[j], x.moment);
            assert!(x.force[1] < 1.0, "{}: {:?}", JOINTS[j], x.force);
        }
    }

    // 2. the default 6 Hz filter on the true motion: the bias of removing part of the
    //    motion's 4th–6th harmonics (GC, which filters Q̇ only, more)
    let filtered = errors(&dynamics(&true_trial, Some(6.0)), truth, 0..n);
    print("true Q, 6 Hz", &filtered);
    // per joint [RMS, max] interior bounds (%), VE/HM/WQ then GC; measured 0.1/0.2,
    // 2.5/4.8, 4.5/7.4 and GC 0.1/0.2, 4.1/7.3, 7.1/10.7
    let bounds = [
        [[0.5, 1.0], [3.5, 6.5], [6.0, 10.0]],
        [[0.5, 1.0], [5.5, 10.0], [9.5, 14.0]],
    ];
    for (m, row) in Method::ALL.iter().zip(&filtered) {
        let b = &bounds[usize::from(*m == Method::GC)];
        for (j, x) in row.iter().enumerate() {
            assert!(
                x.moment[0] < b[j][0] && x.moment[1] < b[j][1],
                "{} {}: {:?}",
                m.name(),
                JOINTS[j],
                x.moment
            );
        }
    }

    // 3. the same on three cycles, the middle one compared: the heel strikes (both ends of
    //    the committed cycle) are not what makes its end frames worse, the trial's ends are
    let model = GaitModel::standard();
    let long = true_trial_over(&model, -model.motion.period, 3, 100.0);
    let middle = n - 1..2 * n - 1;
    let e3 = errors(&dynamics(&long, Some(6.0)), truth, middle);
    print("true Q, 3 cycles, 6 Hz", &e3);
    for (row3, row1) in e3.iter().zip(&filtered) {
        for j in 0..3 {
            // interior unchanged (it is the filter's bias, not an end effect) ...
            assert!((row3[j].moment[0] - row1[j].moment[0]).abs() < 0.3);
            // ... and at the heel strikes no worse than in the interior
            assert!(
                row3[j].moment[2] <= row3[j].moment[1] + 0.1,
                "{:?}",
                row3[j]
            );
        }
    }
}

#[test]
fn sss_inverse_dynamics_recovers_the_exact_wrenches_within_the_artefact_level() {
    let s = synthetic_gait(DEFAULT_SEED);
    let n = s.trial.n_frames();
    let sol = multibody_optimisation(&s.trial, Chain::Sss).unwrap();
    assert_eq!(sol.report.n_failed(), 0, "{}", sol.report);
    // the demo's options: defaults (fc = 6 Hz, correct formulas) at the trial's rate
    let options = Options::default().with_f(s.truth.rate);
    assert_eq!(options.fc, Some(6.0));
    let results: Vec<InverseDynamics> = Method::ALL
        .iter()
        .map(|&m| inverse_dynamics(&sol.trial, m, &options).unwrap())
        .collect();
    let e = errors(&results, &s.truth, 0..n);
    print("measured → SSS, 6 Hz", &e);
    let e0 = errors(&dynamics(&s.trial, Some(6.0)), &s.truth, 0..n);
    print("measured, no MBO, 6 Hz", &e0);
    // the two parts of the measurement apart (printed only)
    for (label, artefact_scale, noise_sd) in [
        (
            "noise only → SSS, 6 Hz",
            0.0,
            SynthOptions::default().noise_sd,
        ),
        ("artefact only → SSS, 6 Hz", 1.0, 0.0),
    ] {
        let part = synthetic_gait_with(&SynthOptions {
            artefact_scale,
            noise_sd,
            ..SynthOptions::default()
        });
        let q = multibody_optimisation(&part.trial, Chain::Sss)
            .unwrap()
            .trial;
        print(label, &errors(&dynamics(&q, Some(6.0)), &s.truth, 0..n));
    }

    // Moment bounds (% of the joint's amplitude), per joint [RMS interior, max interior,
    // max at the ends], from the measured values (module docs) with a margin of about 1.3:
    // ankle 1.0/2.2/0.8, knee 6.9/13.4/19.8 (GC; VE 6.1/12.1), hip 7.5/11.2/23.5 (GC; VE
    // 5.1/8.7). Interior: the filter's bias (knee 2.5 %, hip 4.5 % RMS; GC 4 %, 7 %) plus
    // the residual joint-centre error after SSS under the ground force (knee 6 mm × 800 N
    // ≈ 12 %); ends: marker noise through the filter's end transient.
    let moment_bounds = [[1.5, 3.0, 2.0], [9.0, 17.0, 26.0], [10.0, 15.0, 30.0]];
    // Force bounds (% of the amplitude, 744–826 N): the ground force is exact and unfiltered,
    // the errors are the segments' m (a − g) through the filter, growing up the chain:
    // measured ankle 0.2/0.3/1.1, knee 1.0/1.5/3.1 (GC), hip 3.2/4.4/7.2 (GC; VE 2.1/3.0).
    let force_bounds = [[0.5, 1.0, 2.0], [1.5, 2.5, 4.5], [4.5, 6.0, 10.0]];
    for (m, row) in Method::ALL.iter().zip(&e) {
        for (j, x) in row.iter().enumerate() {
            for k in 0..3 {
                assert!(
                    x.moment[k] < moment_bounds[j][k],
                    "{} {} moment: {:?} (bounds {:?})",
                    m.name(),
                    JOINTS[j],
                    x.moment,
                    moment_bounds[j]
                );
                assert!(
                    x.force[k] < force_bounds[j][k],
                    "{} {} force: {:?} (bounds {:?})",
                    m.name(),
                    JOINTS[j],
                    x.force,
                    force_bounds[j]
                );
            }
        }
    }
    // the optimisation helps: the knee's interior RMS error is below the segment-wise Q's
    for (a, b) in e.iter().zip(&e0) {
        assert!(a[1].moment[0] < b[1].moment[0], "{:?} vs {:?}", a[1], b[1]);
    }

    // The four methods share the kinematics: their moments agree to a tighter bound than
    // their error. Per frame the largest pairwise |ΔM| (% of the amplitude), RMS and max
    // over the interior: VE, HM, WQ among themselves, and all four (GC filters Q̇, not ω
    // and v, and takes α and a from the filtered Q̈).
    for (j, name) in JOINTS.iter().enumerate() {
        let amp = peak_norm(&s.truth.joints[j + 1].moment);
        let spread = |methods: &[usize]| -> [f64; 2] {
            let d: Vec<f64> = (EDGE..n - EDGE)
                .map(|f| {
                    let mut d = 0.0_f64;
                    for (a, &i) in methods.iter().enumerate() {
                        for &k in &methods[a + 1..] {
                            let (x, y) = (
                                results[i].joints[j + 1].moment[f],
                                results[k].joints[j + 1].moment[f],
                            );
                            d = d.max((x - y).norm());
                        }
                    }
                    d
                })
                .collect();
            [100.0 * rms(&d) / amp, 100.0 * amax(&d) / amp]
        };
        let three = spread(&[0, 1, 2]);
        let four = spread(&[0, 1, 2, 3]);
        eprintln!(
            "{name}: spread VE/HM/WQ {:.2} % RMS, {:.2} % max; with GC {:.2} % RMS, {:.2} % max",
            three[0], three[1], four[0], four[1]
        );
        let (b3, b4) = SPREAD_BOUNDS[j];
        assert!(three[0] < b3[0] && three[1] < b3[1], "{name}: {three:?}");
        assert!(four[0] < b4[0] && four[1] < b4[1], "{name}: {four:?}");
    }
}

/// Per joint, bounds (% of the amplitude, [RMS, max] over the interior) on the spread of
/// VE/HM/WQ and of all four methods. Measured: ankle 0.05/0.15 and 0.06/0.15, knee
/// 0.54/1.37 and 2.06/5.28, hip 0.95/3.53 and 3.01/6.49; GC's different filtering (it
/// filters `Q̇`, the others `ω`, `v`, `α`, `a` or `W`, `H`) makes most of the spread, as its
/// larger filter bias on the true motion (`error_sources_on_the_true_motion`).
const SPREAD_BOUNDS: [([f64; 2], [f64; 2]); 3] = [
    ([0.1, 0.3], [0.15, 0.3]),
    ([0.8, 2.0], [3.0, 7.0]),
    ([1.3, 4.5], [4.0, 8.5]),
];

#[test]
fn uhs_holds_the_ankle_second_angle_at_the_shank_beta() {
    // The toolbox's universal ankle keeps w(shank) · u(foot) = cos β(shank), β the mean
    // angle between the shank's own u and w (not the mean angle between the two axes of
    // the joint): with the ankle's ZYX sequence −sin θ₂ = w · u, so θ₂ = β − 90° at every
    // frame. The synthetic shank's malleoli carry 16° of external tibial torsion (w out of
    // the plane of u), so β ≈ 106° and UHS forces θ₂ ≈ 15.8°, while the subject's ankle θ₂
    // is −5.0°…0.2° (mean −2.3°: a foot that follows the torsion). UHS mis-models this
    // subject's ankle by ≈ 18° of axial rotation — an offset, not the 5° variation: a
    // generator driving a true universal joint at a realistic constant θ₂ would be as far
    // off; only θ₂ ≡ β − 90° (a foot turned 16° inwards from the malleoli, or a shank
    // without torsion and θ₂ ≡ 0) would suit the toolbox's model. The subject is kept as
    // it is (realistic, and SSS/NNN leave it its θ₂); the hinge knee likewise removes the
    // subject's knee ab/adduction and axial rotation.
    let s = synthetic_gait(DEFAULT_SEED);
    let shank = &s.trial.segments[2].q;
    let beta = shank
        .iter()
        .map(|q| q.w.dot(&q.u).clamp(-1.0, 1.0).acos().to_degrees())
        .sum::<f64>()
        / shank.len() as f64;
    let sol = multibody_optimisation(&s.trial, Chain::Uhs).unwrap();
    assert_eq!(sol.report.n_failed(), 0, "{}", sol.report);
    let jk = joint_kinematics(&sol.trial).unwrap();
    let theta2: Vec<f64> = jk[0].angles.iter().map(|a| a[1].to_degrees()).collect();
    let truth: Vec<f64> = s.truth.joints[1]
        .angles
        .iter()
        .map(|a| a[1].to_degrees())
        .collect();
    let dev = theta2
        .iter()
        .map(|x| (x - (beta - 90.0)).abs())
        .fold(0.0, f64::max);
    let (lo, hi) = truth
        .iter()
        .fold((f64::MAX, f64::MIN), |(l, h), &x| (l.min(x), h.max(x)));
    let off = theta2
        .iter()
        .zip(&truth)
        .map(|(a, b)| a - b)
        .collect::<Vec<_>>();
    eprintln!(
        "shank β = {beta:.2}°; UHS ankle θ₂ within {dev:.1e}° of β − 90° = {:.2}°; true θ₂ \
         {lo:.1}°…{hi:.1}°; UHS − true: RMS {:.1}°",
        beta - 90.0,
        rms(&off)
    );
    assert!(dev < 1e-3, "UHS ankle θ₂ is not held at β − 90°: {dev}°");
    assert!((beta - 105.8).abs() < 0.5, "shank β = {beta}°");
    assert!(hi - lo > 3.0, "the subject's ankle θ₂ varies");
    assert!(
        (rms(&off) - 18.0).abs() < 1.5,
        "UHS − true θ₂ RMS {}°",
        rms(&off)
    );

    // the hinge knee holds θ₂ and θ₃ constant (the subject's vary over 6.3° and 10.9°) ...
    let range = |v: &[f64]| {
        v.iter().copied().fold(f64::MIN, f64::max) - v.iter().copied().fold(f64::MAX, f64::min)
    };
    for c in [1, 2] {
        let x: Vec<f64> = jk[1].angles.iter().map(|a| a[c].to_degrees()).collect();
        let t: Vec<f64> = s.truth.joints[2]
            .angles
            .iter()
            .map(|a| a[c].to_degrees())
            .collect();
        eprintln!(
            "UHS knee θ{}: range {:.1e}° (true {:.1}°)",
            c + 1,
            range(&x),
            range(&t)
        );
        assert!(range(&x) < 1e-3 && range(&t) > 3.0);
    }
    // ... whereas SSS leaves the ankle its θ₂: within a few degrees of the truth (the
    // artefact), against UHS's 18°
    let sss = multibody_optimisation(&s.trial, Chain::Sss).unwrap();
    let jk = joint_kinematics(&sss.trial).unwrap();
    let off: Vec<f64> = jk[0]
        .angles
        .iter()
        .zip(&truth)
        .map(|(a, b)| a[1].to_degrees() - b)
        .collect();
    eprintln!("SSS ankle θ₂ − true: RMS {:.1}°", rms(&off));
    assert!(rms(&off) < 3.0, "SSS ankle θ₂ off by {}° RMS", rms(&off));
}
