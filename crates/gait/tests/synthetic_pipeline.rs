//! By construction: the embedded synthetic trial as a C3D file (its markers and events, and
//! a type-2 force plate synthesized from its true ground reaction), read back by the reader and
//! run through [`analyse`], gives the joint moments of the MAT route (the same `Trial`
//! with its ground wrench, through the same optimisation and inverse dynamics).
//!
//! The C3D route loses the load below the contact threshold (the plate's first and last
//! newtons of each stance): with the MAT trial's wrench zeroed on the same frames the two
//! routes agree to the single-float rounding of the file; with the full wrench, to what the
//! 6 Hz filter spreads of those few newtons.

#![allow(clippy::needless_range_loop)] // frame-by-frame comparisons of parallel series

use nalgebra::Vector3;

use kid3d_c3d::{C3d, PointKind, ReadOptions};
use kid3d_gait::output::{SUFFIX, results_c3d};
use kid3d_gait::pipeline::{GaitOptions, Silent, analyse, plane_components};
use kid3d_gait::synthesize::{GroundReaction, add_force_plate, known_right_side};
use kid3d_invdyn::{Method, inverse_dynamics};
use kid3d_mbo::{Chain, multibody_optimisation};
use kid3d_model::{MarkerSet, MarkerTrajectories};
use kid3d_natcoord::Trial;
use kid3d_synth::c3d::{GaitMarkers, gait_c3d};
use kid3d_synth::model::GaitModel;
use kid3d_synth::{DEFAULT_SEED, SyntheticTrial, synthetic_gait};

type V = Vector3<f64>;

/// The synthetic trial as a C3D file as the project writes it
/// ([`kid3d_synth::c3d::gait_c3d`]: its markers, ICS axes, subject, events) with one large
/// type-2 plate under the walk synthesized from its ground reaction, read back from its
/// bytes.
fn synthetic_c3d(s: &SyntheticTrial) -> C3d {
    let mut c = gait_c3d(&GaitModel::standard(), s, GaitMarkers::Measured).unwrap();
    let t = &s.trial;
    // the ground reaction: the opposite of Joint(1), at the CoP
    let load = GroundReaction {
        force: t.grf_force.iter().map(|f| -f).collect(),
        cop: t.segments[0].q.iter().map(|q| q.rp).collect(),
        free_moment: t.grf_moment.iter().map(|m| -m).collect(),
    };
    // a stride (1.4 m) beyond the last stance: the last strike, whose stance the trial does
    // not hold, lands on the plate
    add_force_plate(&mut c, &load, &V::y(), &V::x(), 1.6).unwrap();
    let bytes = kid3d_c3d::to_bytes(&c).unwrap();
    kid3d_c3d::from_bytes(&bytes, &ReadOptions::default()).unwrap()
}

fn mat_route(trial: &Trial, rate: f64) -> Vec<Vec<V>> {
    let opt = multibody_optimisation(trial, Chain::Sss).unwrap().trial;
    let options = kid3d_invdyn::Options::default()
        .with_f(rate)
        .with_fc(Some(6.0));
    let id = inverse_dynamics(&opt, Method::GC, &options).unwrap();
    (1..=3).map(|j| id.joints[j].moment.clone()).collect()
}

#[test]
fn the_c3d_route_gives_the_mat_routes_joint_moments() {
    let s = synthetic_gait(DEFAULT_SEED);
    let rate = s.truth.rate;
    let n = s.trial.n_frames();
    let mass: f64 = (1..=4)
        .map(|k| s.trial.segments[k].inertial.unwrap().mass)
        .sum();
    let c3d = synthetic_c3d(&s);
    assert_eq!(c3d.force_plates.len(), 1, "{:?}", c3d.warnings);
    let set = MarkerSet::bundled("toolbox-gait").unwrap();
    let motion = MarkerTrajectories::from_c3d(&c3d).unwrap();
    let r = analyse(
        &c3d,
        &motion,
        vec![known_right_side(&s.trial, mass, "options")],
        &set,
        &GaitOptions::default(),
        &Silent,
    )
    .unwrap();
    assert_eq!(r.sides.len(), 1);
    let side = &r.sides[0];

    // the plate's load reached the foot on every loaded frame
    assert!(r.summary.lost.is_empty(), "{:?}", r.summary.lost);
    let truth_f: Vec<V> = s.trial.grf_force.clone();
    for i in 0..n {
        if truth_f[i].norm() > 25.0 {
            assert!(
                side.ground.contact[i],
                "frame {i}: {} N not in contact",
                truth_f[i].norm()
            );
        }
        if side.ground.contact[i] {
            // Joint(1) and the centre of pressure, back through the file (single floats)
            let e = (side.ground.force[i] - truth_f[i]).norm();
            assert!(e < 1e-3, "frame {i}: force off by {e} N");
            let e = (side.ground.q[i].rp - s.trial.segments[0].q[i].rp).norm();
            assert!(e < 1e-5, "frame {i}: CoP off by {e} m");
            let e = (side.ground.moment[i] - s.trial.grf_moment[i]).norm();
            assert!(e < 1e-3, "frame {i}: free moment off by {e} N m");
        }
    }

    // the cycles are the trial's, from the file's events
    let strikes: Vec<(f64, f64)> = side.cycles.iter().map(|c| (c.start, c.end)).collect();
    let hs = &s.truth.heel_strikes;
    assert_eq!(side.cycles.len(), hs.len() - 1, "{strikes:?} vs {hs:?}");
    for c in &side.cycles {
        let near = |x: f64| hs.iter().any(|&h| (h as f64 - x).abs() <= 2.0);
        assert!(
            near(c.start) && near(c.end),
            "cycle {c:?} vs heel strikes {hs:?}"
        );
    }
    assert!(side.kept.iter().all(|k| k.0 && k.1), "{:?}", side.left_out);

    // the MAT route with the wrench zeroed where the plate saw no contact: equal
    let mut zeroed = s.trial.clone();
    for i in 0..n {
        if !side.ground.contact[i] {
            zeroed.grf_force[i] = V::zeros();
            zeroed.grf_moment[i] = V::zeros();
        }
    }
    let strict = mat_route(&zeroed, rate);
    let full = mat_route(&s.trial, rate);
    for j in 0..3 {
        let peak = full[j].iter().map(|m| m.amax()).fold(0.0, f64::max);
        let (mut e_strict, mut e_full) = (0.0f64, 0.0f64);
        for i in 0..n {
            assert!(side.kinetics_valid[i], "frame {i}");
            let got = side.moments_ics[j][i];
            e_strict = e_strict.max((got - strict[j][i]).amax());
            e_full = e_full.max((got - full[j][i]).amax());
        }
        eprintln!(
            "joint {}: peak {peak:.1} N m, |C3D − MAT (zeroed below contact)| ≤ {e_strict:.2e}, |C3D − MAT| ≤ {e_full:.2e} N m",
            j + 1
        );
        assert!(e_strict < 1e-3, "joint {}: {e_strict} N m", j + 1);
        assert!(
            e_full < 0.005 * peak,
            "joint {}: {e_full} N m of {peak}",
            j + 1
        );
    }

    // the results C3D: read back, the knee moment in (sagittal, frontal, transverse) order
    let (out, channels) = results_c3d(&c3d, &r).unwrap();
    assert_eq!(channels.len(), 12);
    let back = kid3d_c3d::from_bytes(&kid3d_c3d::to_bytes(&out).unwrap(), &ReadOptions::default())
        .unwrap();
    let k = back
        .point_index(&format!("RKneeMoment{SUFFIX}"))
        .expect("the knee moment channel");
    assert_eq!(back.point_kinds[k], PointKind::Moment);
    let np = back.n_points();
    let comps = plane_components(2);
    for i in 0..n {
        let got = back.points[i * np + k];
        for (c, &q) in comps.iter().enumerate() {
            let want = side.moments[1][i][q];
            assert!(
                (got[c] - want).abs() < 1e-5 * (1.0 + want.abs()),
                "frame {i}: {got:?}"
            );
        }
    }
}

/// The warm start of the optimisation reaches the cold start's optimum within the solver's
/// tolerance on the synthetic trial through the C3D route: the same frames converge, `Q`
/// within 1e-12 and the joint moments within 1e-8 N m (measured: some 1.3e-14 and 3e-12 N m).
#[test]
fn warm_start_gives_the_cold_starts_result_on_the_synthetic_trial() {
    let s = synthetic_gait(DEFAULT_SEED);
    let mass: f64 = (1..=4)
        .map(|k| s.trial.segments[k].inertial.unwrap().mass)
        .sum();
    let c3d = synthetic_c3d(&s);
    let set = MarkerSet::bundled("toolbox-gait").unwrap();
    let motion = MarkerTrajectories::from_c3d(&c3d).unwrap();
    let run = |warm_start: bool| {
        let options = GaitOptions {
            warm_start,
            ..GaitOptions::default()
        };
        analyse(
            &c3d,
            &motion,
            vec![known_right_side(&s.trial, mass, "options")],
            &set,
            &options,
            &Silent,
        )
        .unwrap()
    };
    let (cold, warm) = (run(false), run(true));
    let (a, b) = (&cold.sides[0], &warm.sides[0]);
    assert_eq!(a.mbo_failed, b.mbo_failed);
    assert_eq!(a.kinetics_valid, b.kinetics_valid);
    let mut dq = 0.0f64;
    for k in 1..=4 {
        for (x, y) in a.trial.segments[k].q.iter().zip(&b.trial.segments[k].q) {
            for (x, y) in x.to_array().iter().zip(y.to_array()) {
                assert!(x.is_finite() && y.is_finite());
                dq = dq.max((x - y).abs());
            }
        }
    }
    let mut dm = 0.0f64;
    for j in 0..3 {
        for (x, y) in a.moments_ics[j].iter().zip(&b.moments_ics[j]) {
            let d = (x - y).amax();
            assert!(d.is_finite());
            dm = dm.max(d);
        }
    }
    eprintln!("warm vs cold start: max |ΔQ| = {dq:.1e}, max |Δ moment| = {dm:.1e} N m");
    assert!(dq < 1e-12, "|ΔQ| = {dq:e}");
    assert!(dm < 1e-8, "|Δ moment| = {dm:e} N m");
}
