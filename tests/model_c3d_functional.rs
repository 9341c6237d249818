//! The functional hip on the BTK functional session of `../shared/c3d`: SCoRE over
//! `btk_FunctionalLHip.c3d` (star-arc movements of the left hip; thigh cluster `LF01`…
//! `LF05`), the centre compared with the lab's own functional centres stored in
//! `btk_FunctionalWalk.c3d` (`LeftHipCenterScore`, `…Gamage`, `…NM`) and with Plug-in
//! Gait's regression hip (`LFEP`, fixed in the pelvis), then used to build the walk and the
//! static trial of the same subject.

mod common;

use nalgebra::{Matrix3, Vector3};

use kid3d::c3d::C3d;
use kid3d::model::centres::{PelvicAxes, pelvic_frame};
use kid3d::model::functional::{FunctionalHip, functional_hip};
use kid3d::model::{
    C3dRequest, HipMethod, MarkerSet, MarkerTrajectories, Options, Side, Sides, trial_from_c3d,
};
use kid3d::natcoord::joints::joint_kinematics;

type V = Vector3<f64>;

/// Plug-in Gait's lateral markers with the session's thigh clusters (`{side}F01`…`F05`):
/// what SCoRE fits the thigh with.
const SET: &str = r#"
name = "plug-in-gait-thigh-clusters"
description = "Plug-in Gait lower body with five-marker thigh clusters"
limb = "lower"
right = "R"
left = "L"

[points]
calcaneus = "{side}HEE"
second_metatarsal_head = "{side}TOE"
lateral_malleolus = "{side}ANK"
lateral_epicondyle = "{side}KNE"
asis = "{side}ASI"
psis = "{side}PSI"
thigh_wand = "{side}THI"
shank_wand = "{side}TIB"

[substitutes]
first_metatarsal_head = "second_metatarsal_head"

[segments]
foot = ["{side}HEE", "{side}TOE"]
shank = ["{side}TIB", "{side}ANK"]
thigh = ["{side}THI", "{side}KNE"]
pelvis = ["RASI", "LASI", "RPSI", "LPSI"]

[clusters]
thigh = ["{side}F01", "{side}F02", "{side}F03", "{side}F04", "{side}F05"]
"#;

fn read(name: &str) -> Option<C3d> {
    let path = common::shared_dir()?.join("c3d").join(name);
    Some(kid3d::c3d::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display())))
}

fn point(c: &C3d, label: &str, f: usize) -> V {
    V::from(c.points[f * c.n_points() + c.point_index(label).unwrap()])
}

/// The ISB pelvic frame of frame `f` (origin mid-ASIS, lab axes as columns).
fn pelvis(c: &C3d, f: usize) -> Option<(V, Matrix3<f64>)> {
    let back = (point(c, "RPSI", f) + point(c, "LPSI", f)) / 2.0;
    pelvic_frame(
        point(c, "RASI", f),
        point(c, "LASI", f),
        back,
        PelvicAxes::Isb,
    )
}

/// A lab point of frame `f` in the left side's pelvic frame: the ISB frame's coordinates
/// with `z` mirrored (as [`FunctionalHip::centre`] of a left hip).
fn in_left_pelvis(c: &C3d, p: V, f: usize) -> Option<V> {
    let (o, r) = pelvis(c, f)?;
    let x = r.transpose() * (p - o);
    Some(V::new(x.x, x.y, -x.z)).filter(|x| x.iter().all(|v| v.is_finite()))
}

/// The mean over the frames of a point channel in the left pelvic frame, and the RMS of
/// its distance to that mean.
fn mean_in_pelvis(c: &C3d, label: &str) -> (V, f64) {
    let pts: Vec<V> = (0..c.n_frames)
        .filter_map(|f| in_left_pelvis(c, point(c, label, f), f))
        .collect();
    assert!(pts.len() > c.n_frames / 2, "{label}: {} frames", pts.len());
    let mean = pts.iter().sum::<V>() / pts.len() as f64;
    let rms =
        (pts.iter().map(|p| (p - mean).norm_squared()).sum::<f64>() / pts.len() as f64).sqrt();
    (mean, rms)
}

fn functional() -> Option<(FunctionalHip, FunctionalHip)> {
    let c = read("btk_FunctionalLHip.c3d")?;
    let set = MarkerSet::from_toml_str(SET, "test").unwrap();
    let m = MarkerTrajectories::from_c3d(&c).unwrap();
    let left = functional_hip(&m, &set, Side::Left, &Options::default()).unwrap();
    let right = functional_hip(&m, &set, Side::Right, &Options::default()).unwrap();
    Some((left, right))
}

#[test]
fn score_on_the_functional_trial_finds_the_labs_functional_hip() {
    let Some((left, right)) = functional() else {
        return;
    };
    let Some(walk) = read("btk_FunctionalWalk.c3d") else {
        return;
    };
    // The moving hip is well excited, the standing one not (measured: conditioning
    // s₆/s₁ 0.106 left, 0.025 right; SCoRE's residual 5.8 mm, the thigh cluster's skin
    // motion).
    assert_eq!(left.frames, 1577);
    assert!(left.conditioning > 0.05, "{left:?}");
    assert!(right.conditioning < left.conditioning / 2.0, "{right:?}");
    assert!(left.residual_rms < 0.01, "{left:?}");
    // A hip centre: behind, below and lateral to mid-ASIS.
    let c = left.centre;
    assert!(c.x < -0.03 && c.y < -0.05 && c.z > 0.06, "{c:?}");
    // The lab's functional centres of the same hip, fixed in the pelvis of the walk
    // (Gamage & Lasenby, "NM", within 2 mm RMS of their mean; its SCoRE point moves by
    // 5 mm RMS: it is not pelvis-fixed). Measured distances of kid3d's SCoRE centre to
    // their means: SCoRE 8.2 mm, Gamage 5.0 mm, NM 8.7 mm; they are 4–9 mm apart from one
    // another.
    for (label, sd_bound) in [
        ("LeftHipCenterScore", 8e-3),
        ("LeftHipCenterGamage", 3e-3),
        ("LeftHipCenterNM", 3e-3),
    ] {
        let (mean, sd) = mean_in_pelvis(&walk, label);
        let d = (mean - c).norm();
        assert!(sd < sd_bound, "{label}: {sd:e} m about its mean");
        assert!(d < 0.012, "{label}: {d:e} m from kid3d's SCoRE centre");
    }
    // Plug-in Gait's regression hip (LFEP, the femur's proximal point, fixed in the
    // pelvis to float precision): some 25 mm from every functional centre (measured
    // 26 mm), much more than they are from one another.
    let (pig, sd) = mean_in_pelvis(&walk, "LFEP");
    assert!(sd < 1e-6, "LFEP moves in the pelvis: {sd:e}");
    let d = (pig - c).norm();
    assert!(
        d > 0.015 && d < 0.04,
        "Plug-in Gait's hip {d:e} m from SCoRE's"
    );
}

#[test]
fn the_functional_centre_builds_the_walk_and_the_static_trial() {
    let Some((left, _)) = functional() else {
        return;
    };
    let Some(walk) = read("btk_FunctionalWalk.c3d") else {
        return;
    };
    let Some(stat) = read("btk_FunctionalStatic.c3d") else {
        return;
    };
    let set = MarkerSet::from_toml_str(SET, "test").unwrap();
    let options = Options::default().hip(HipMethod::InPelvis(left.symmetric()));
    // Plug-in Gait's chord on every frame, the subject's widths and marker diameter
    // (`PROCESSING:Marker Diameter`) from the files.
    for (what, trial, request) in [
        (
            "walk",
            &walk,
            C3dRequest::default()
                .markerset_of(set.clone())
                .sides(Sides::Left)
                .options(options.clone()),
        ),
        (
            "walk calibrated on the static trial",
            &walk,
            C3dRequest::default()
                .markerset_of(set.clone())
                .sides(Sides::Left)
                .options(options.clone())
                .static_c3d(&stat)
                .unwrap(),
        ),
        (
            "static",
            &stat,
            C3dRequest::default()
                .markerset_of(set.clone())
                .sides(Sides::Left)
                .options(options.clone()),
        ),
    ] {
        let built = trial_from_c3d(trial, &request).unwrap();
        let s = &built[0];
        assert_eq!(s.side, Side::Left);
        assert!(
            s.report.notes.iter().any(|n| n.contains("Marker Diameter")),
            "{what}: {:?}",
            s.report.notes
        );
        // the hip centre of every frame is the functional centre in that frame's pelvis
        let hip = s.centre("hip").unwrap();
        let mut n = 0;
        for (f, h) in hip.iter().enumerate() {
            let Some(x) = in_left_pelvis(trial, s.vector_to_lab(h), f) else {
                continue;
            };
            n += 1;
            assert!((x - left.centre).norm() < 1e-9, "{what} frame {f}: {x:?}");
        }
        assert!(n > trial.n_frames / 2, "{what}: {n} frames");
        // and the thigh starts there: joint kinematics run, the hip flexing in the walk
        assert!(
            s.trial.segments[3]
                .q
                .iter()
                .zip(hip)
                .all(|(q, h)| (q.rp - h).norm() < 1e-12 || !q.rp[0].is_finite())
        );
        let jk = joint_kinematics(&s.trial).unwrap();
        let flexion: Vec<f64> = jk[2]
            .angles
            .iter()
            .map(|a| a[0])
            .filter(|a| a.is_finite())
            .collect();
        let range = flexion.iter().cloned().fold(f64::MIN, f64::max)
            - flexion.iter().cloned().fold(f64::MAX, f64::min);
        if what.starts_with("walk") {
            assert!(
                range.to_degrees() > 25.0,
                "{what}: hip flexion range {range}"
            );
        } else {
            assert!(
                range.to_degrees() < 10.0,
                "{what}: hip flexion range {range}"
            );
        }
    }
}
