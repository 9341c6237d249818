//! Inverse dynamics on the embedded synthetic gait trial against its exact wrenches: what
//! each source of error contributes, and the error of the realistic pipeline (measured
//! markers → SSS multibody optimisation → the four methods with the default options,
//! f = 100 Hz, fc = 6 Hz); and which joint model follows which of the subject's joints.
//!
//! Errors are per frame `|M − M_true|` (N m, norm of the ICS moment; forces likewise), as a
//! percentage of the joint's amplitude `max |M_true|` (ankle 94.9, knee 54.1, hip 84.8 N m),
//! over the **interior cycles** (cycles 2 and 3 of the four: frames 109..329) and at the
//! **ends** (the first and last `EDGE` = 15 frames, where the differences are one-sided and
//! the zero-phase filter runs on its reflected padding; both ends are heel strikes).
//!
//! What was measured (seed 2007, `cargo test --release --test synth_invdyn -- --nocapture`),
//! moment RMS / max over the interior cycles (VE; GC in brackets where it differs), max at
//! the ends:
//!
//! | case | ankle | knee | hip |
//! |---|---|---|---|
//! | true Q, unfiltered | 0.0 / 0.0, ends 0.6 | 0.2 / 0.5, ends 11 | 0.6 / 1.1, ends 11 |
//! | true Q, 6 Hz | 0.1 / 0.2 | 1.9 / 4.3 (3.0 / 6.4) | 4.5 / 8.9 (7.0 / 13.0) |
//! | noise only → SSS, 6 Hz | 0.2 / 0.6 | 2.0 / 4.5, ends 15 | 4.6 / 9.1, ends 26 |
//! | artefact only → SSS, 6 Hz | 0.9 / 2.1 | 4.2 / 8.7 | 5.1 / 9.7 (7.4 / 13.7) |
//! | measured → SSS, 6 Hz | 0.9 / 2.3, ends 1.4 | 4.2/9.2 (4.8/10.3), ends 15 | 5.2/9.8 (7.4/13.9), ends 26 |
//! | measured, no MBO, 6 Hz | 1.5 / 3.3 | 6.7 / 13.8 | 6.0 / 12.7, ends 38 |
//!
//! Hence (no defect of the generator: on the true motion without filtering the methods
//! recover the exact wrenches to O(dt²) in the interior, the truth being consistent with
//! Newton–Euler, gravity and the centre of pressure):
//! * **ends**: the one-sided differences of the first and last frames (11 % at the knee and
//!   hip on the true motion) and, with marker noise, the filter's end effect on the
//!   reflected padding (15–26 % at the knee and hip in the first and last frames);
//! * **interior, filtering**: the 6 Hz low-pass removes part of the motion itself — its
//!   4th–6th harmonics (3.6–5.5 Hz; the gain of the zero-phase 4th-order Butterworth is
//!   0.98, 0.91, 0.69 there), which carry much of the accelerations (k² weighting) — a
//!   bias of 2–4.5 % RMS (up to 9 %) at the knee and hip, largest near toe-off, larger
//!   for GC (3 and 7 %), which filters the natural coordinates' `Q̇` component-wise and
//!   differentiates it again instead of filtering `ω`, `α`, `v`, `a`. About half of the
//!   hip's comes from the 5th and 6th harmonics of the pelvis translation (a few mm each,
//!   what the design-time fit needs to keep the stance foot on the floor). The ground
//!   wrench is not filtered (continuous, with a change of slope at heel strike and toe-off),
//!   and the motion being smooth there is no heel-strike transient for the filter to smear:
//!   the interior cycles hold two heel strikes and show nothing extra there;
//! * **interior, artefact**: the joint centres stay a few mm off after SSS
//!   (`tests/synth_mbo.rs`), and a lever-arm error `Δr` under the ground force (≈ 800 N)
//!   moves the moment by `|Δr × F|`: 5 mm × 800 N ≈ 4 N m = 7 % of the knee's amplitude.
//!   The multibody optimisation brings the knee's interior error from 6.7 % (segment-wise
//!   `Q`) to 4.2 % RMS.

use std::ops::Range;

use nalgebra::Vector3;

use kid3d::Trial;
use kid3d::invdyn::{InverseDynamics, Method, Options, inverse_dynamics};
use kid3d::mbo::{Chain, multibody_optimisation};
use kid3d::natcoord::joints::joint_kinematics;
use kid3d::synth::{DEFAULT_SEED, SynthOptions, Truth, synthetic_gait, synthetic_gait_with};

/// Frames at each end counted as "ends" (the filter's transient on its padding and the
/// one-sided differences fade within about 8 frames at 100 Hz and 6 Hz; the demo's 0.15 s).
const EDGE: usize = 15;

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

/// The frames of the interior cycles (all but the first and the last) of the trial.
fn interior(truth: &Truth) -> Range<usize> {
    let hs = &truth.heel_strikes;
    assert!(hs.len() >= 4, "three cycles or more");
    hs[1]..hs[hs.len() - 2]
}

/// `[RMS, max]` over the interior cycles and the max over the first and last `EDGE` frames
/// of the errors `e` (% of `amp`).
fn split(e: &[f64], amp: f64, inner: &Range<usize>) -> [f64; 3] {
    let n = e.len();
    let inside = &e[inner.clone()];
    let ends: Vec<f64> = e[..EDGE].iter().chain(&e[n - EDGE..]).copied().collect();
    [rms(inside), amax(inside), amax(&ends)].map(|x| 100.0 * x / amp)
}

/// Inverse dynamics of `trial` by the four methods at 100 Hz with cut-off `fc`.
fn dynamics(trial: &Trial, fc: Option<f64>) -> Vec<InverseDynamics> {
    let options = Options::default().with_f(100.0).with_fc(fc);
    Method::ALL
        .iter()
        .map(|&m| inverse_dynamics(trial, m, &options).unwrap())
        .collect()
}

/// `errors[method][joint − 1]` of `results` against the truth.
fn errors(results: &[InverseDynamics], truth: &Truth) -> Vec<[Errors; 3]> {
    let inner = interior(truth);
    results
        .iter()
        .map(|id| {
            [1, 2, 3].map(|j| {
                let exact = &truth.joints[j];
                let err = |got: &[Vector3<f64>], want: &[Vector3<f64>]| -> Vec<f64> {
                    got.iter().zip(want).map(|(a, b)| (a - b).norm()).collect()
                };
                Errors {
                    moment: split(
                        &err(&id.joints[j].moment, &exact.moment),
                        peak_norm(&exact.moment),
                        &inner,
                    ),
                    force: split(
                        &err(&id.joints[j].force, &exact.force),
                        peak_norm(&exact.force),
                        &inner,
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

#[test]
fn error_sources_on_the_true_motion() {
    let s = synthetic_gait(DEFAULT_SEED);
    let truth = &s.truth;
    let true_trial = s.true_trial();

    // 1. no filter: central differences at 100 Hz, O(dt²) in the interior; one-sided at the
    //    first and last frames
    let e = errors(&dynamics(&true_trial, None), truth);
    print("true Q, unfiltered", &e);
    for row in &e {
        for (j, x) in row.iter().enumerate() {
            assert!(x.moment[1] < 1.5, "{}: {:?}", JOINTS[j], x.moment);
            assert!(x.force[1] < 1.0, "{}: {:?}", JOINTS[j], x.force);
        }
    }

    // 2. the default 6 Hz filter on the true motion: the bias of removing part of the
    //    motion's 4th–6th harmonics (GC, which filters Q̇ only, more)
    let filtered = errors(&dynamics(&true_trial, Some(6.0)), truth);
    print("true Q, 6 Hz", &filtered);
    // per joint [RMS, max] interior bounds (%), VE/HM/WQ then GC; measured 0.1/0.2,
    // 1.9/4.3, 4.5/8.9 and GC 0.1/0.3, 3.0/6.4, 7.0/13.0
    let bounds = [
        [[0.5, 1.0], [2.5, 5.5], [6.0, 11.5]],
        [[0.5, 1.0], [4.0, 8.5], [9.0, 17.0]],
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
}

#[test]
fn sss_inverse_dynamics_recovers_the_exact_wrenches_within_the_artefact_level() {
    let s = synthetic_gait(DEFAULT_SEED);
    let sol = multibody_optimisation(&s.trial, Chain::Sss).unwrap();
    assert_eq!(sol.report.n_failed(), 0, "{}", sol.report);
    // the demo's options: defaults (fc = 6 Hz, correct formulas) at the trial's rate
    let options = Options::default().with_f(s.truth.rate);
    assert_eq!(options.fc, Some(6.0));
    let results: Vec<InverseDynamics> = Method::ALL
        .iter()
        .map(|&m| inverse_dynamics(&sol.trial, m, &options).unwrap())
        .collect();
    let e = errors(&results, &s.truth);
    print("measured → SSS, 6 Hz", &e);
    let e0 = errors(&dynamics(&s.trial, Some(6.0)), &s.truth);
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
        print(label, &errors(&dynamics(&q, Some(6.0)), &s.truth));
    }

    // Moment bounds (% of the joint's amplitude), per joint [RMS interior, max interior,
    // max at the ends], from the measured values (module docs) with a margin of about 1.3:
    // ankle 0.9/2.3/1.4, knee 4.8/10.3/15.5 (GC; VE 4.2/9.2), hip 7.4/13.9/26.0 (GC; VE
    // 5.2/9.8). Interior: the filter's bias (knee 2 %, hip 4.5 % RMS; GC 3 %, 7 %) plus
    // the residual joint-centre error after SSS under the ground force; ends: marker noise
    // through the filter's end transient.
    let moment_bounds = [[1.2, 3.0, 2.0], [6.5, 13.5, 20.0], [9.5, 18.0, 33.0]];
    // Force bounds (% of the amplitude): the ground force is exact and unfiltered, the
    // errors are the segments' m (a − g) through the filter, growing up the chain:
    // measured ankle 0.2/0.4/1.2, knee 1.1/1.8/3.4 (GC), hip 3.4/5.1/7.2 (GC; VE 2.2/3.7).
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
            let d: Vec<f64> = interior(&s.truth)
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
/// VE/HM/WQ and of all four methods. Measured: ankle 0.03/0.10 and 0.06/0.14, knee
/// 0.33/0.91 and 1.24/2.58, hip 0.55/1.14 and 2.68/4.53; GC's different filtering (it
/// filters `Q̇`, the others `ω`, `v`, `α`, `a` or `W`, `H`) makes most of the spread, as its
/// larger filter bias on the true motion (`error_sources_on_the_true_motion`).
const SPREAD_BOUNDS: [([f64; 2], [f64; 2]); 3] = [
    ([0.1, 0.3], [0.1, 0.3]),
    ([0.5, 1.3], [1.7, 3.5]),
    ([0.8, 1.6], [3.5, 6.0]),
];

#[test]
fn each_joint_model_follows_the_joints_it_can_represent() {
    // The subject's true ankle is the universal joint of the toolbox's UHS model and its
    // knee the hinge, on the axes UHS derives (the shank's and thigh's mean geometry): UHS
    // holds the ankle's θ₂ and the knee's θ₂, θ₃ fixed, at values within a few tenths of a
    // degree of the truth's (the mean geometry of the measured Q differs a little from the
    // true one), and follows the free angles as closely as SSS.
    let s = synthetic_gait(DEFAULT_SEED);
    let deg = |a: &[Vector3<f64>], c: usize| -> Vec<f64> {
        a.iter().map(|x| x[c].to_degrees()).collect()
    };
    let range = |v: &[f64]| {
        v.iter().copied().fold(f64::MIN, f64::max) - v.iter().copied().fold(f64::MAX, f64::min)
    };
    let rms_diff =
        |a: &[f64], b: &[f64]| rms(&a.iter().zip(b).map(|(x, y)| x - y).collect::<Vec<_>>());
    let mut errors = Vec::new();
    for chain in [Chain::Sss, Chain::Uhs] {
        let sol = multibody_optimisation(&s.trial, chain).unwrap();
        assert_eq!(sol.report.n_failed(), 0, "{}", sol.report);
        let jk = joint_kinematics(&sol.trial).unwrap();
        let mut per_angle = [[0.0; 3]; 3];
        for (j, row) in per_angle.iter_mut().enumerate() {
            for (c, cell) in row.iter_mut().enumerate() {
                let got = deg(&jk[j].angles, c);
                let want = deg(&s.truth.joints[j + 1].angles, c);
                *cell = rms_diff(&got, &want);
                let held = range(&got) < 1e-3;
                let fixed_in_truth = range(&want) < 1e-9;
                // what a model holds fixed the truth holds fixed too
                assert!(
                    !held || fixed_in_truth,
                    "{} joint {j} θ{}",
                    chain.name(),
                    c + 1
                );
                if chain == Chain::Uhs {
                    let expect_held = (j == 0 && c == 1) || (j == 1 && c > 0);
                    assert_eq!(held, expect_held, "UHS joint {j} θ{}", c + 1);
                }
            }
        }
        eprintln!(
            "{}: RMS angle error (deg) ankle {:.2?}, knee {:.2?}, hip {:.2?}",
            chain.name(),
            per_angle[0],
            per_angle[1],
            per_angle[2]
        );
        errors.push(per_angle);
    }
    let (sss, uhs) = (&errors[0], &errors[1]);
    // UHS: the ankle's second angle within a degree of the truth (was 18° RMS on the first
    // design's subject, whose ankle was not this joint), the hinge knee's two fixed angles
    // too
    assert!(uhs[0][1] < 1.0, "UHS ankle θ₂: {}°", uhs[0][1]);
    assert!(uhs[1][1] < 1.0 && uhs[1][2] < 1.0, "UHS knee: {:?}", uhs[1]);
    // and no worse than SSS anywhere by more than a degree (better where it constrains)
    for j in 0..3 {
        for c in 0..3 {
            assert!(
                uhs[j][c] < sss[j][c] + 1.0,
                "joint {j} θ{}: UHS {} vs SSS {}",
                c + 1,
                uhs[j][c],
                sss[j][c]
            );
        }
    }
    assert!(uhs[0][1] < sss[0][1] && uhs[1][1] < sss[1][1] && uhs[1][2] < sss[1][2]);
}
