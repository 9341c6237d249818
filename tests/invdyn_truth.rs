//! Inverse dynamics against the truth: a trial built by construction
//! (`kid3d::invdyn::synthetic`: a smooth analytic motion of foot, shank, thigh and pelvis
//! plus a force plate, the exact Newton–Euler wrenches from the analytic accelerations).
//!
//! Error measure, per joint `j` (1..=3): `max_k |M_jk − M*_jk| / max_k |M*_jk|` over the
//! frames `k` compared (the joint moment error relative to the moment amplitude), the worst
//! joint reported. The end frames are left out: MATLAB's `gradient` is one-sided there
//! (`gradient(gradient(x))` is `x''/2` at the first frame) and the zero-phase filter has
//! transients.
//!
//! Figures reached (printed by the tests):
//! * default methods, no filtering, 1 kHz: ≤ 1e-3 required; VE, HM, WQ, GC reach about
//!   1e-6 (moments) and 4e-6 (forces), 2 frames left out at each end;
//! * default methods, toolbox filtering (fc = 6 Hz) at 100 Hz: ≤ 5e-3 required, 1.5e-3 to
//!   1.9e-3 reached (10 frames left out);
//! * `Compat::Toolbox2016`, no filtering, 1 kHz: every method misses the 1e-3 bound (each
//!   defect is seen: VE 2.7e-3 (Euler-angle rates), HM 5.3e-3 (parallel-axis term),
//!   WQ 4.4e-3 (quaternions), GC 4.7e-3 (pseudo-inertia)).

use kid3d::invdyn::{GcSolver, InverseDynamics, Method, Options, inverse_dynamics};
use kid3d::rigid::Compat;
use kid3d::synth::SyntheticTrial;
use kid3d::synth::chain::{ChainSpec, chain_trial};
use nalgebra::Vector3;

/// The bound for unfiltered data at 1 kHz.
const EXACT_BOUND: f64 = 1e-3;
/// The bound with the toolbox's filtering at 100 Hz.
const FILTERED_BOUND: f64 = 5e-3;

/// Worst error of joints 1..=3 relative to each joint's amplitude, frames `skip..n-skip`,
/// of the series `pick` selects (force or moment).
fn relative_error<'a>(
    skip: usize,
    pick: impl Fn(usize) -> (&'a [Vector3<f64>], &'a [Vector3<f64>]),
) -> f64 {
    (1..=3)
        .map(|j| {
            let (got, want) = pick(j);
            let amplitude = want.iter().map(|m| m.norm()).fold(0.0, f64::max);
            let n = want.len();
            let err = (skip..n - skip)
                .map(|k| (got[k] - want[k]).norm())
                .fold(0.0, f64::max);
            err / amplitude
        })
        .fold(0.0, f64::max)
}

/// Worst joint moment error relative to the moment amplitude, frames `skip..n-skip`.
fn moment_error(id: &InverseDynamics, truth: &SyntheticTrial, skip: usize) -> f64 {
    relative_error(skip, |j| {
        (&id.joints[j].moment, &truth.truth.joints[j].moment)
    })
}

/// Worst joint force error relative to the force amplitude, frames `skip..n-skip`.
fn force_error(id: &InverseDynamics, truth: &SyntheticTrial, skip: usize) -> f64 {
    relative_error(skip, |j| {
        (&id.joints[j].force, &truth.truth.joints[j].force)
    })
}

fn unfiltered_1khz() -> (SyntheticTrial, Options) {
    let truth = chain_trial(&ChainSpec::default(), 1300, 1000.0);
    (truth, Options::default().with_f(1000.0).with_fc(None))
}

#[test]
fn default_methods_reach_the_exact_wrenches_unfiltered_at_1khz() {
    let (truth, options) = unfiltered_1khz();
    for method in Method::ALL {
        let id = inverse_dynamics(&truth.trial, method, &options).expect("inverse dynamics");
        let (em, ef) = (moment_error(&id, &truth, 2), force_error(&id, &truth, 2));
        println!("{method:?} default, unfiltered 1 kHz: moment {em:.2e}, force {ef:.2e}");
        assert!(em < EXACT_BOUND, "{method:?}: moment error {em:.3e}");
        assert!(ef < EXACT_BOUND, "{method:?}: force error {ef:.3e}");
    }
}

#[test]
fn default_methods_with_toolbox_filtering_at_100hz_stay_within_bound() {
    let truth = chain_trial(&ChainSpec::default(), 131, 100.0);
    for method in Method::ALL {
        let id = inverse_dynamics(&truth.trial, method, &Options::default()).expect("ID");
        let em = moment_error(&id, &truth, 10);
        println!("{method:?} default, filtered 100 Hz: moment {em:.2e}");
        assert!(em < FILTERED_BOUND, "{method:?}: moment error {em:.3e}");
    }
}

#[test]
fn toolbox2016_misses_the_bound_with_every_method() {
    let (truth, options) = unfiltered_1khz();
    let options = options.with_compat(Compat::Toolbox2016);
    for method in Method::ALL {
        let id = inverse_dynamics(&truth.trial, method, &options).expect("inverse dynamics");
        let em = moment_error(&id, &truth, 2);
        println!("{method:?} Toolbox2016, unfiltered 1 kHz: moment {em:.2e}");
        assert!(
            em > EXACT_BOUND,
            "{method:?}: the defect is not seen ({em:.3e})"
        );
    }
}

#[test]
fn default_methods_agree_with_each_other_on_consistent_kinematics() {
    let (truth, options) = unfiltered_1khz();
    let results: Vec<_> = Method::ALL
        .iter()
        .map(|&m| inverse_dynamics(&truth.trial, m, &options).expect("ID"))
        .collect();
    let n = truth.trial.n_frames();
    for j in 1..=3 {
        let amplitude = truth.truth.joints[j]
            .moment
            .iter()
            .map(|m| m.norm())
            .fold(0.0, f64::max);
        for a in 0..4 {
            for b in a + 1..4 {
                let err = (2..n - 2)
                    .map(|k| {
                        (results[a].joints[j].moment[k] - results[b].joints[j].moment[k]).norm()
                    })
                    .fold(0.0, f64::max)
                    / amplitude;
                assert!(
                    err < 1e-4,
                    "joint {j}: {:?} vs {:?} differ by {err:.3e} of the amplitude",
                    Method::ALL[a],
                    Method::ALL[b]
                );
            }
        }
    }
}

#[test]
fn gc_direct_and_null_space_solutions_agree() {
    for (truth, options) in [
        unfiltered_1khz(),
        (
            chain_trial(&ChainSpec::default(), 131, 100.0),
            Options::default(),
        ),
    ] {
        for compat in [Compat::Correct, Compat::Toolbox2016] {
            let o = options.with_compat(compat);
            let ns = inverse_dynamics(&truth.trial, Method::GC, &o).expect("null space");
            let direct = inverse_dynamics(
                &truth.trial,
                Method::GC,
                &o.with_gc_solver(GcSolver::Direct),
            )
            .expect("direct");
            for j in 1..=3 {
                let (a, b) = (&ns.joints[j], &direct.joints[j]);
                assert_eq!(b.lagrange.len(), truth.trial.n_frames());
                assert!(a.lagrange.is_empty());
                let scale_f = a.force.iter().map(|f| f.norm()).fold(1.0, f64::max);
                let scale_m = a.moment.iter().map(|m| m.norm()).fold(1.0, f64::max);
                for k in 0..a.force.len() {
                    assert!(
                        (a.force[k] - b.force[k]).norm() <= 1e-9 * scale_f,
                        "F joint {j} frame {k}"
                    );
                    assert!(
                        (a.moment[k] - b.moment[k]).norm() <= 1e-9 * scale_m,
                        "M joint {j} frame {k}"
                    );
                }
            }
        }
    }
}

#[test]
fn ve_unwraps_euler_angles_that_cross_pi() {
    // every segment spins about Z at 5 rad/s: φ crosses ±π within the trial
    let truth = chain_trial(&ChainSpec::default().with_spin(5.0), 1300, 1000.0);
    let options = Options::default().with_f(1000.0).with_fc(None);
    let id = inverse_dynamics(&truth.trial, Method::VE, &options).expect("VE");
    let em = moment_error(&id, &truth, 2);
    println!("VE default, spinning chain: moment {em:.2e}");
    assert!(
        em < EXACT_BOUND,
        "VE default with wrapping angles: {em:.3e}"
    );
    let wrapped = id.segments[1]
        .euler()
        .expect("VE's Euler angles")
        .windows(2)
        .any(|w| (w[1][(0, 0)] - w[0][(0, 0)]).abs() > 1.0);
    assert!(!wrapped, "angles must be unwrapped");
    let toolbox = inverse_dynamics(
        &truth.trial,
        Method::VE,
        &options.with_compat(Compat::Toolbox2016),
    )
    .expect("VE toolbox");
    let et = moment_error(&toolbox, &truth, 2);
    assert!(
        et > 10.0 * EXACT_BOUND,
        "the toolbox's VE should spike here ({et:.3e})"
    );
}

#[test]
fn kinematics_match_the_analytic_ones_unfiltered() {
    let (truth, options) = unfiltered_1khz();
    for method in [Method::VE, Method::HM, Method::WQ] {
        let id = inverse_dynamics(&truth.trial, method, &options).expect("ID");
        for i in 1..=4 {
            let (got, want) = (&id.segments[i], &truth.truth.segments[i]);
            let n = want.omega.len();
            let rel = |a: &[nalgebra::Vector3<f64>], b: &[nalgebra::Vector3<f64>]| {
                let amp = b.iter().map(|x| x.norm()).fold(0.0, f64::max);
                (2..n - 2).map(|k| (a[k] - b[k]).norm()).fold(0.0, f64::max) / amp
            };
            for (name, e) in [
                ("omega", rel(got.omega().expect("ω"), &want.omega)),
                ("alpha", rel(got.alpha().expect("α"), &want.alpha)),
                ("v", rel(got.v().expect("v"), &want.v_com)),
                ("a", rel(got.a().expect("a"), &want.a_com)),
            ] {
                assert!(e < 1e-4, "{method:?} segment {i} {name}: {e:.3e}");
            }
        }
    }
}
