//! Long trials run their inverse dynamics in parallel (segments, blocks of frames, joints;
//! `kid3d::invdyn::kinematics::PARALLEL_MIN_FRAMES`): the results must be bitwise those of
//! one thread, a frame's wrench must not depend on which block computed it, and an error
//! must be the one a sequential run reports.

use kid3d::invdyn::kinematics::PARALLEL_MIN_FRAMES;
use kid3d::invdyn::{
    InvDynError, Method, Options, SegmentKinematics, dynamics, inverse_dynamics, segment_kinematics,
};
use kid3d::natcoord::NatCoordError;
use kid3d::synth::SyntheticTrial;
use kid3d::synth::chain::{ChainSpec, chain_trial};

fn long_trial() -> SyntheticTrial {
    chain_trial(&ChainSpec::default(), PARALLEL_MIN_FRAMES + 1500, 1000.0)
}

fn one_thread<R: Send>(f: impl FnOnce() -> R + Send) -> R {
    rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("a one-thread pool")
        .install(f)
}

#[test]
fn parallel_and_one_thread_results_are_bitwise_equal() {
    let s = long_trial();
    for method in Method::ALL {
        for options in [
            Options::default().with_f(1000.0),
            Options::default().with_f(1000.0).with_fc(None),
        ] {
            let parallel = inverse_dynamics(&s.trial, method, &options).unwrap();
            let single = one_thread(|| inverse_dynamics(&s.trial, method, &options).unwrap());
            assert_eq!(parallel, single, "{}", method.name());
        }
    }
}

#[test]
fn a_frames_wrench_does_not_depend_on_its_block() {
    // the recursion of a long trial (parallel, blocks of frames) against the same
    // kinematics cut to a short window (sequential), frame by frame
    let s = long_trial();
    let n = s.trial.n_frames();
    let window = 2000..2100; // across the boundary of two blocks
    for method in Method::ALL {
        let options = Options::default().with_f(1000.0);
        let kin = segment_kinematics(&s.trial, method, &options).unwrap();
        let long = dynamics(&s.trial, &kin).unwrap();
        let mut trial = s.trial.clone();
        for seg in &mut trial.segments {
            seg.q = seg.q[window.clone()].to_vec();
        }
        trial.grf_force = trial.grf_force[window.clone()].to_vec();
        trial.grf_moment = trial.grf_moment[window.clone()].to_vec();
        let mut short = kin.clone();
        for k in &mut short.segments {
            // every series of the segment's kinematics, whatever its method
            let series: Vec<&mut dyn Cut> = match k {
                SegmentKinematics::Plate { rp } => vec![rp],
                SegmentKinematics::Frames(k) => vec![&mut k.r, &mut k.rp],
                SegmentKinematics::Ve(k) => {
                    let mut s: Vec<&mut dyn Cut> = vec![
                        &mut k.r,
                        &mut k.rp,
                        &mut k.omega,
                        &mut k.alpha,
                        &mut k.euler,
                    ];
                    s.extend(
                        k.com
                            .iter_mut()
                            .flat_map(|c| [&mut c.v as &mut dyn Cut, &mut c.a]),
                    );
                    s
                }
                SegmentKinematics::Hm(k) => {
                    let mut s: Vec<&mut dyn Cut> = vec![
                        &mut k.r,
                        &mut k.rp,
                        &mut k.omega,
                        &mut k.alpha,
                        &mut k.w,
                        &mut k.h,
                    ];
                    s.extend(
                        k.com
                            .iter_mut()
                            .flat_map(|c| [&mut c.v as &mut dyn Cut, &mut c.a]),
                    );
                    s
                }
                SegmentKinematics::Wq(k) => {
                    let mut s: Vec<&mut dyn Cut> =
                        vec![&mut k.r, &mut k.rp, &mut k.omega, &mut k.alpha, &mut k.q];
                    s.extend(
                        k.com
                            .iter_mut()
                            .flat_map(|c| [&mut c.v as &mut dyn Cut, &mut c.a]),
                    );
                    s
                }
                SegmentKinematics::Gc(k) => {
                    vec![&mut k.r, &mut k.rp, &mut k.alpha, &mut k.a, &mut k.qdd]
                }
                _ => unreachable!("a method's kinematics"),
            };
            for s in series {
                s.cut(window.clone(), n);
            }
        }
        let short = dynamics(&trial, &short).unwrap();
        for j in 1..=3 {
            assert_eq!(
                short[j].force,
                long[j].force[window.clone()],
                "{} joint {j} force",
                method.name()
            );
            assert_eq!(
                short[j].moment,
                long[j].moment[window.clone()],
                "{} joint {j} moment",
                method.name()
            );
        }
    }
}

/// Cuts a per-frame series to a window (empty series stay empty).
trait Cut {
    fn cut(&mut self, window: std::ops::Range<usize>, n: usize);
}

impl<T: Clone> Cut for Vec<T> {
    fn cut(&mut self, window: std::ops::Range<usize>, n: usize) {
        if self.len() == n {
            *self = self[window].to_vec();
        }
    }
}

#[test]
fn the_first_error_in_segment_order_is_reported() {
    let s = long_trial();
    let mut trial = s.trial.clone();
    trial.segments[3].q[3000].u.x = f64::NAN;
    trial.segments[1].q[3100].rd.y = f64::NAN;
    for method in Method::ALL {
        let e = inverse_dynamics(&trial, method, &Options::default().with_f(1000.0)).unwrap_err();
        assert_eq!(
            e,
            InvDynError::Coordinates {
                source: NatCoordError::NonFinite {
                    segment: 1,
                    frame: 3100,
                    field: "rD"
                }
            },
            "{}",
            method.name()
        );
    }
}
