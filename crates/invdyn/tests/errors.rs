//! Bad input gives a typed error naming the segment, frame or parameter; valid edge cases
//! (zero ground wrench, NaN in the plate's unused fields) run.

use kid3d_invdyn::{
    InvDynError, InverseDynamics, Method, Options, inverse_dynamics, inverse_dynamics_into,
};
use kid3d_natcoord::{NatCoordError, Trial};
use kid3d_synth::chain::{ChainSpec, chain_trial};
use nalgebra::{Matrix3, Vector3};

fn trial(n: usize) -> Trial {
    chain_trial(&ChainSpec::default(), n, 100.0).trial
}

fn all_methods(t: &Trial, options: &Options) -> Vec<Result<InverseDynamics, InvDynError>> {
    Method::ALL
        .iter()
        .map(|&m| inverse_dynamics(t, m, options))
        .collect()
}

fn expect_all(t: &Trial, options: &Options, want: &InvDynError) {
    for (m, r) in Method::ALL.iter().zip(all_methods(t, options)) {
        assert_eq!(r.err().as_ref(), Some(want), "{m:?}");
    }
}

#[test]
fn nan_in_q_names_segment_frame_and_field() {
    let mut t = trial(40);
    t.segments[2].q[7].rd.y = f64::NAN;
    let want = InvDynError::Coordinates {
        source: NatCoordError::NonFinite {
            segment: 2,
            frame: 7,
            field: "rD",
        },
    };
    expect_all(&t, &Options::default(), &want);
    let mut t = trial(40);
    t.segments[4].q[0].w.x = f64::INFINITY;
    let want = InvDynError::Coordinates {
        source: NatCoordError::NonFinite {
            segment: 4,
            frame: 0,
            field: "w",
        },
    };
    expect_all(&t, &Options::default(), &want);
}

#[test]
fn nan_in_the_centre_of_pressure_is_an_error_but_not_in_the_plate_axes() {
    let mut t = trial(40);
    t.segments[0].q[3].rp.x = f64::NAN;
    let want = InvDynError::NonFinite {
        segment: 0,
        frame: 3,
        field: "rP",
    };
    expect_all(&t, &Options::default(), &want);
    // the wheel has rD = NaN, the gait plate u = w = 0: not used, valid
    let mut t = trial(40);
    for q in &mut t.segments[0].q {
        q.rd = Vector3::repeat(f64::NAN);
        q.u = Vector3::zeros();
        q.w = Vector3::zeros();
    }
    for r in all_methods(&t, &Options::default()) {
        r.expect("plate axes are not used");
    }
}

#[test]
fn nan_in_the_ground_wrench_names_frame_and_field() {
    let mut t = trial(40);
    t.grf_force[5].z = f64::NAN;
    let want = InvDynError::NonFiniteWrench {
        frame: 5,
        field: "force",
    };
    expect_all(&t, &Options::default(), &want);
    let mut t = trial(40);
    t.grf_moment[39].x = f64::NEG_INFINITY;
    let want = InvDynError::NonFiniteWrench {
        frame: 39,
        field: "moment",
    };
    expect_all(&t, &Options::default(), &want);
}

#[test]
fn zero_ground_wrench_frames_are_valid() {
    let mut t = trial(40);
    for k in 20..40 {
        t.grf_force[k] = Vector3::zeros();
        t.grf_moment[k] = Vector3::zeros();
        t.segments[0].q[k].rp = Vector3::zeros();
    }
    for r in all_methods(&t, &Options::default()) {
        let id = r.expect("swing phase is valid input");
        assert!(
            id.joints[3]
                .moment
                .iter()
                .all(|m| m.iter().all(|x| x.is_finite()))
        );
    }
}

#[test]
fn invalid_mass_names_the_segment() {
    for mass in [0.0, -1.0, f64::NAN] {
        let mut t = trial(40);
        t.segments[3].inertial.as_mut().unwrap().mass = mass;
        for (m, r) in Method::ALL.iter().zip(all_methods(&t, &Options::default())) {
            match r {
                Err(InvDynError::InvalidMass { segment: 3, .. }) => {}
                other => panic!("{m:?}, mass {mass}: {other:?}"),
            }
        }
    }
}

#[test]
fn missing_inertia_names_the_segment() {
    let mut t = trial(40);
    t.segments[1].inertial = None;
    expect_all(
        &t,
        &Options::default(),
        &InvDynError::MissingInertia { segment: 1 },
    );
}

#[test]
fn non_positive_definite_or_asymmetric_inertia_is_rejected() {
    let cases = [
        (
            Matrix3::from_diagonal(&Vector3::new(0.1, -0.01, 0.1)),
            "not positive definite",
        ),
        (Matrix3::zeros(), "not positive definite"),
        (
            Matrix3::new(0.1, 0.01, 0.0, 0.0, 0.1, 0.0, 0.0, 0.0, 0.1),
            "not symmetric",
        ),
    ];
    for (inertia, reason) in cases {
        let mut t = trial(40);
        t.segments[2].inertial.as_mut().unwrap().inertia = inertia;
        let want = InvDynError::InvalidInertia {
            segment: 2,
            field: "inertia tensor",
            reason,
        };
        expect_all(&t, &Options::default(), &want);
    }
}

#[test]
fn invalid_options_name_the_parameter() {
    let t = trial(40);
    for (options, name) in [
        (Options::default().with_fc(Some(50.0)), "fc"),
        (Options::default().with_fc(Some(0.0)), "fc"),
        (Options::default().with_fc(Some(f64::NAN)), "fc"),
        (Options::default().with_f(0.0), "f"),
        (Options::default().with_f(-100.0), "f"),
        (
            Options::default().with_gravity(Vector3::new(0.0, f64::NAN, 0.0)),
            "gravity",
        ),
    ] {
        for (m, r) in Method::ALL.iter().zip(all_methods(&t, &options)) {
            match r {
                Err(InvDynError::InvalidOption { name: got, .. }) if got == name => {}
                other => panic!("{m:?} {options:?}: {other:?}"),
            }
        }
    }
}

#[test]
fn too_few_frames_for_the_filter_padding() {
    let t = trial(12);
    let want = InvDynError::TooFewFrames {
        got: 12,
        needed: 13,
        why: "zero-phase filtering pads 12 frames at each end",
    };
    expect_all(&t, &Options::default(), &want);
    // without filtering 12 frames are enough, 13 with
    for r in all_methods(&t, &Options::default().with_fc(None)) {
        r.expect("unfiltered");
    }
    for r in all_methods(&trial(13), &Options::default()) {
        r.expect("13 frames filtered");
    }
}

#[test]
fn degenerate_basis_names_segment_and_frame() {
    let mut t = trial(40);
    let q = &mut t.segments[3].q[11];
    q.u = q.v().normalize();
    for (m, r) in Method::ALL.iter().zip(all_methods(&t, &Options::default())) {
        match r {
            Err(InvDynError::Coordinates {
                source:
                    NatCoordError::DegenerateBasis {
                        segment: 3,
                        frame: 11,
                        ..
                    },
            }) => {}
            other => panic!("{m:?}: {other:?}"),
        }
    }
}

#[test]
fn shape_errors() {
    let mut t = trial(40);
    t.segments.truncate(4);
    expect_all(
        &t,
        &Options::default(),
        &InvDynError::SegmentCount {
            expected: 5,
            got: 4,
        },
    );
    let mut t = trial(40);
    t.grf_moment.pop();
    let want = InvDynError::FrameCount {
        field: "ground moment".into(),
        expected: 40,
        got: 39,
    };
    expect_all(&t, &Options::default(), &want);
}

#[test]
fn reuse_gives_the_same_results_and_runs_are_deterministic() {
    let t = trial(80);
    let small = trial(30);
    for m in Method::ALL {
        let fresh = inverse_dynamics(&t, m, &Options::default()).unwrap();
        let again = inverse_dynamics(&t, m, &Options::default()).unwrap();
        assert_eq!(fresh, again, "{m:?}");
        let mut reused = InverseDynamics::default();
        for other in Method::ALL {
            inverse_dynamics_into(&small, other, &Options::default(), &mut reused).unwrap();
        }
        inverse_dynamics_into(&t, m, &Options::default(), &mut reused).unwrap();
        assert_eq!(fresh.joints, reused.joints, "{m:?}");
        assert_eq!(fresh.segments, reused.segments, "{m:?}");
    }
}

#[test]
fn recycled_series_give_the_bits_of_fresh_ones() {
    // `inverse_dynamics` writes into the series of the last result dropped (longer or
    // shorter, of another method): poisoned with NaN before the drop, any value not
    // overwritten would show
    let t = trial(80);
    let options = Options::default();
    for m in Method::ALL {
        let mut want = InverseDynamics::default();
        inverse_dynamics_into(&t, m, &options, &mut want).unwrap();
        for (other, n) in Method::ALL.into_iter().zip([120, 30, 80, 200]) {
            let mut old = inverse_dynamics(&trial(n), other, &options).unwrap();
            for j in &mut old.joints {
                for s in [
                    &mut j.force,
                    &mut j.moment,
                    &mut j.force_jcs,
                    &mut j.moment_jcs,
                ] {
                    s.fill(Vector3::repeat(f64::NAN));
                }
            }
            drop(old);
            let got = inverse_dynamics(&t, m, &options).unwrap();
            assert_eq!(got, want, "{m:?} after {other:?} on {n} frames");
        }
    }
}
