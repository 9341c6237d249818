//! The Plug-in Gait motion files of `../shared/c3d` with their static trials end to end
//! (`btk_PiG_Motion*` + `btk_PiG_Calibration*`): the `plug-in-gait` marker set, Vicon's
//! 14 mm markers and its hip regression; both sides built and analysed, every cycle of the
//! file's events kept for the kinematics, kinetics on the plates, the results C3D read back.

use std::path::PathBuf;

use kid3d_gait::output::{SUFFIX, results_c3d};
use kid3d_gait::pipeline::{GaitRequest, Silent, analyse_c3d};
use kid3d_model::centres::HipRegression;
use kid3d_model::{C3dRequest, HipMethod, Options, Sides};

fn shared(name: &str) -> Option<PathBuf> {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/c3d")
        .join(name);
    if p.is_file() {
        return Some(p);
    }
    if std::env::var("KID3D_REQUIRE_SHARED").is_ok_and(|v| v == "1") {
        panic!("KID3D_REQUIRE_SHARED=1 but {} does not exist", p.display());
    }
    eprintln!("SKIPPED: {} not found", p.display());
    None
}

#[test]
fn plug_in_gait_motion_with_its_static_trial_end_to_end() {
    for (stat, motion) in [
        ("btk_PiG_Calibration3_FF_N18.c3d", "btk_PiG_Motion3_FF.c3d"),
        (
            "btk_PiG_Calibration-FlatFoot-One.c3d",
            "btk_PiG_Motion-FlatFoot-Hole.c3d",
        ),
    ] {
        let (Some(sp), Some(mp)) = (shared(stat), shared(motion)) else {
            return;
        };
        let mut options = Options::default().hip(HipMethod::Regression(HipRegression::PlugInGait));
        options.subject.marker_diameter = Some(0.014);
        let model = C3dRequest::default()
            .markerset("plug-in-gait")
            .sides(Sides::Both)
            .options(options)
            .static_path(&sp)
            .unwrap();
        let c3d = kid3d_c3d::read(&mp).unwrap();
        let request = GaitRequest {
            model,
            ..GaitRequest::default()
        };
        let r = analyse_c3d(&c3d, &request, &Silent).unwrap();
        assert_eq!(r.sides.len(), 2, "{motion}: {:?}", r.summary.failed_sides);
        let mut kinetic = 0;
        for s in &r.sides {
            assert!(!s.cycles.is_empty(), "{motion} {}", s.side);
            assert!(
                s.kept.iter().all(|k| k.0),
                "{motion} {}: {:?}",
                s.side,
                s.left_out
            );
            kinetic += s.kept.iter().filter(|k| k.1).count();
            // where the kinetics are known, every value is finite, and the ankle's sagittal
            // moment in stance is a plantarflexor one of a walking adult's size
            for i in 0..s.kinetics_valid.len() {
                if s.kinetics_valid[i] {
                    assert!(s.moments.iter().all(|m| m[i].iter().all(|x| x.is_finite())));
                }
            }
            for (c, k) in s.cycles.iter().zip(&s.kept) {
                if !k.1 {
                    continue;
                }
                let frames = c.start.ceil() as usize..c.foot_off.floor() as usize;
                let peak = frames
                    .map(|i| -s.moments[0][i][0] / r.summary.body_mass)
                    .fold(f64::NEG_INFINITY, f64::max);
                assert!(
                    (0.8..2.5).contains(&peak),
                    "{motion} {}: {peak} N m/kg",
                    s.side
                );
            }
        }
        assert!(kinetic >= 2, "{motion}: {kinetic} cycles with kinetics");
        // the results C3D through the writer and the reader, labelled
        let (out, channels) = results_c3d(&c3d, &r).unwrap();
        let back = kid3d_c3d::from_bytes(&kid3d_c3d::to_bytes(&out).unwrap(), &Default::default())
            .unwrap();
        for ch in &channels {
            assert!(back.point_index(&ch.label).is_some(), "{}", ch.label);
        }
        assert!(back.point_index(&format!("LKneeMoment{SUFFIX}")).is_some());
        assert_eq!(back.n_points(), c3d.n_points() + channels.len());
    }
}
