//! The model by construction: synthetic walkers whose joint centres are known exactly
//! (`kid3d_model::testing`), built back; mirror symmetry; the chord construction; static
//! calibration; missing data and bad input.

#![allow(clippy::needless_range_loop, clippy::single_range_in_vec_init)]

use approx::assert_relative_eq;
use kid3d_model::centres::HipRegression;
use kid3d_model::testing::{LAB_FROM_ICS, walk};
use kid3d_model::{
    HipMethod, Landmark, MarkerSet, MarkerTrajectories, ModelError, Options, PerSide, Side,
    SideTrial, build_both, build_side, build_side_with_static, functional::functional_hip,
};
use kid3d_rigid::Compat;
use nalgebra::Vector3;

type V = Vector3<f64>;

/// Largest distance between a built centre (taken back to the lab) and the truth (ICS,
/// taken to the lab): the direction of progression found from a walker that yaws is not
/// exactly its ICS X, so centres are compared where both are defined, in the lab.
fn lab_dist(b: &SideTrial, name: &str, truth: &[V]) -> f64 {
    b.centre(name)
        .unwrap()
        .iter()
        .zip(truth)
        .map(|(x, y)| (b.vector_to_lab(x) - LAB_FROM_ICS * y).norm())
        .fold(0.0, f64::max)
}

fn hbm2() -> MarkerSet {
    MarkerSet::bundled("hbm2").unwrap()
}

/// The `hbm2` set without medial knee and ankle markers: Plug-in Gait's situation.
fn lateral_only() -> MarkerSet {
    let text = kid3d_model::markerset::BUNDLED[0]
        .1
        .replace("medial_malleolus = \"{side}MM\"\n", "")
        .replace("medial_epicondyle = \"{side}MEK\"\n", "")
        .replace(", \"{side}MM\"]", "]")
        .replace(", \"{side}MEK\"]", "]")
        .replace("[clusters]", "[nothing]")
        .split("[nothing]")
        .next()
        .unwrap()
        .to_string();
    MarkerSet::from_toml_str(&text, "lateral only").unwrap()
}

fn without(m: &MarkerTrajectories, drop: &[&str]) -> MarkerTrajectories {
    let keep: Vec<usize> = (0..m.labels.len())
        .filter(|&k| !drop.contains(&m.labels[k].as_str()))
        .collect();
    let n = m.n_frames();
    let mut out = m.clone();
    out.labels = keep.iter().map(|&k| m.labels[k].clone()).collect();
    out.positions = (0..n)
        .flat_map(|f| keep.iter().map(move |&k| (f, k)))
        .map(|(f, k)| m.position(f, k))
        .collect();
    out
}

#[test]
fn walker_builds_back_its_true_joint_centres_on_both_sides() {
    let w = walk(120, false);
    let [right, left] = build_both(&w.markers, &hbm2(), &Options::default()).unwrap();
    // the lab axes are found: vertical +Z, progression −Y (within the walker's mean yaw)
    assert!((right.rotation - LAB_FROM_ICS.transpose()).amax() < 0.02);
    assert_eq!(right.rotation, left.rotation);
    for (side, built) in [(Side::Right, &right), (Side::Left, &left)] {
        // Harrington et al. 2007 made the walker's hips: the same regression finds them
        assert!(lab_dist(built, "hip", w.hip.get_ref(side)) < 1e-12);
        assert!(lab_dist(built, "knee", w.knee.get_ref(side)) < 1e-12);
        assert!(lab_dist(built, "ankle", w.ankle.get_ref(side)) < 1e-12);
        let s = &built.trial.segments;
        for f in 0..120 {
            // endpoints at the joint centres, shared between segments
            assert_eq!(s[1].q[f].rp, s[2].q[f].rd);
            assert_eq!(s[2].q[f].rp, s[3].q[f].rd);
            // u of shank and thigh normal to v, unit u and w
            for i in 1..5 {
                assert_relative_eq!(s[i].q[f].u.norm(), 1.0, epsilon = 1e-14);
                assert_relative_eq!(s[i].q[f].w.norm(), 1.0, epsilon = 1e-14);
            }
            for i in [2, 3] {
                assert!(s[i].q[f].u.dot(&s[i].q[f].v()).abs() < 1e-14);
            }
            // right-limb orientation on both sides: w to the right (+Z), u forward (+X)
            for i in 1..5 {
                assert!(s[i].q[f].w.z > 0.5, "segment {i} frame {f} side {side}");
                assert!(s[i].q[f].u.x > 0.5, "segment {i} frame {f} side {side}");
            }
            assert!(s[4].q[f].u.dot(&s[4].q[f].w).abs() < 1e-14);
        }
    }
    let r = &right.report;
    assert!(r.missing.is_empty() && r.incomplete.is_empty());
    assert!(r.substitutions[0].starts_with("first_metatarsal_head ← second_metatarsal_head"));
    assert!(r.constructions.iter().any(|c| c.contains("no fibula head")));
    // segments are rigid: constant lengths
    assert!(
        r.length_range.iter().all(|&d| d < 1e-12),
        "{:?}",
        r.length_range
    );
}

#[test]
fn a_left_side_that_mirrors_the_right_gives_identical_results() {
    let w = walk(60, true);
    let [right, left] = build_both(&w.markers, &hbm2(), &Options::default()).unwrap();
    // a walker in the ICS sagittal plane: the lab axes are found exactly
    assert_relative_eq!(right.rotation, LAB_FROM_ICS.transpose(), epsilon = 1e-15);
    for i in 0..5 {
        let (a, b) = (&right.trial.segments[i], &left.trial.segments[i]);
        for (qa, qb) in a.q.iter().zip(&b.q) {
            for (x, y) in qa.to_array().iter().zip(qb.to_array()) {
                assert!((x - y).abs() < 1e-13, "segment {i}: {x} vs {y}");
            }
        }
        assert_eq!(a.inertial.is_some(), b.inertial.is_some());
        if let (Some(p), Some(q)) = (a.inertial, b.inertial) {
            assert_relative_eq!(p.mass, q.mass, epsilon = 1e-12);
            assert_relative_eq!(p.com, q.com, epsilon = 1e-12);
            assert_relative_eq!(p.inertia, q.inertia, epsilon = 1e-12);
        }
        for (x, y) in a.markers.positions.iter().zip(&b.markers.positions) {
            // the pelvis lists the same labels on both sides: its markers are mirrored
            if i != 4 {
                assert_relative_eq!(x, y, epsilon = 1e-13);
            }
        }
    }
    let (ka, kb) = (
        kid3d_natcoord::joints::joint_kinematics(&right.trial).unwrap(),
        kid3d_natcoord::joints::joint_kinematics(&left.trial).unwrap(),
    );
    for j in 0..3 {
        for (a, b) in ka[j].angles.iter().zip(&kb[j].angles) {
            assert_relative_eq!(a, b, epsilon = 1e-12);
        }
    }
    // back to the lab: the left knee is the true one
    let knee = left.centre("knee").unwrap();
    for f in 0..60 {
        assert_relative_eq!(
            left.vector_to_lab(&knee[f]),
            LAB_FROM_ICS * w.knee.left[f],
            epsilon = 1e-12
        );
    }
}

#[test]
fn chord_construction_gives_the_true_knee_and_ankle_centres_from_lateral_markers() {
    let w = walk(80, false);
    let m = without(&w.markers, &["RMEK", "LMEK", "RMM", "LMM"]);
    let [right, left] = build_both(&m, &lateral_only(), &Options::default()).unwrap();
    for (side, b) in [(Side::Right, &right), (Side::Left, &left)] {
        let dk = lab_dist(b, "knee", w.knee.get_ref(side));
        let da = lab_dist(b, "ankle", w.ankle.get_ref(side));
        assert!(
            dk < 1e-12 && da < 1e-12,
            "{side}: knee {dk:e}, ankle {da:e}"
        );
        assert!(
            b.report
                .constructions
                .iter()
                .any(|c| c.starts_with("knee centre: chord"))
        );
    }
    // without the knee width the chord cannot be made: named
    let mut no_width = m.clone();
    no_width.subject.knee_width = PerSide::both(None);
    match build_side(&no_width, &lateral_only(), Side::Right, &Options::default()) {
        Err(ModelError::MissingParameter { parameter, .. }) => {
            assert_eq!(parameter, "right knee width")
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn static_calibration_rebuilds_the_medial_markers_removed_from_the_motion_trial() {
    let st = walk(25, false).markers;
    let w = walk(90, false);
    let motion = without(&w.markers, &["RMEK", "LMEK", "RMM", "LMM"]);
    // without the static trial the hbm2 set cannot build the motion trial
    assert!(matches!(
        build_side(&motion, &hbm2(), Side::Right, &Options::default()),
        Err(ModelError::MissingLabel { .. })
    ));
    for side in [Side::Right, Side::Left] {
        let b = build_side_with_static(&motion, &st, &hbm2(), side, &Options::default()).unwrap();
        assert_eq!(b.report.calibrated, vec![1, 2, 3, 4]);
        for (name, truth) in [
            ("hip", w.hip.get_ref(side)),
            ("knee", w.knee.get_ref(side)),
            ("ankle", w.ankle.get_ref(side)),
        ] {
            let d = lab_dist(&b, name, truth);
            assert!(d < 1e-9, "{side} {name}: {d:e}");
        }
        // and the Q are those of the full build
        let full = build_side(&w.markers, &hbm2(), side, &Options::default()).unwrap();
        for i in 1..5 {
            for (a, c) in b.trial.segments[i].q.iter().zip(&full.trial.segments[i].q) {
                for (x, y) in a.to_array().iter().zip(c.to_array()) {
                    assert!((x - y).abs() < 1e-9, "segment {i}");
                }
            }
        }
    }
}

#[test]
fn functional_hip_finds_the_true_centre_and_builds_with_it() {
    let w = walk(150, false);
    let set = hbm2();
    let f = functional_hip(&w.markers, &set, Side::Left, &Options::default()).unwrap();
    let truth = HipRegression::Harrington
        .right_hip(
            &kid3d_model::testing::pelvic_dimensions(),
            kid3d_model::Sex::Male,
        )
        .unwrap();
    assert!((f.centre - truth).norm() < 1e-9);
    assert!(f.residual_rms < 1e-9 && f.frames == 150);
    let b = build_side(
        &w.markers,
        &set,
        Side::Left,
        &Options::default().hip(HipMethod::InPelvis(f.symmetric())),
    )
    .unwrap();
    assert!(lab_dist(&b, "hip", &w.hip.left) < 1e-9);
}

#[test]
fn missing_markers_are_reported_with_their_frames_and_only_their_segments_are_nan() {
    let w = walk(40, false);
    let mut m = w.markers.clone();
    let k = m.index("RLEK").unwrap();
    let nl = m.labels.len();
    for f in 10..15 {
        m.positions[f * nl + k] = V::repeat(f64::NAN);
    }
    let b = build_side(&m, &hbm2(), Side::Right, &Options::default()).unwrap();
    assert_eq!(b.report.missing.len(), 1);
    assert_eq!(b.report.missing[0].label, "RLEK");
    assert_eq!(b.report.missing[0].frames, vec![10..15]);
    let names: Vec<(&str, Vec<std::ops::Range<usize>>)> = b
        .report
        .incomplete
        .iter()
        .map(|s| (s.name, s.frames.clone()))
        .collect();
    // the knee centre needs RLEK: thigh and shank (rP) lose those frames; foot and pelvis do not
    assert_eq!(
        names,
        vec![("shank", vec![10..15]), ("thigh", vec![10..15])]
    );
    let s = &b.trial.segments;
    for f in 0..40 {
        let bad = (10..15).contains(&f);
        assert_eq!(!s[3].q[f].is_finite(), bad);
        assert!(s[1].q[f].is_finite() && s[4].q[f].is_finite());
    }
    // the left side does not use RLEK
    let l = build_side(&m, &hbm2(), Side::Left, &Options::default()).unwrap();
    assert!(l.report.missing.is_empty() && l.report.incomplete.is_empty());
}

#[test]
fn bad_input_is_a_typed_error_naming_what_and_where() {
    let w = walk(10, false);
    let set = hbm2();
    let o = Options::default();
    // a label the set names that the trial lacks
    match build_side(&without(&w.markers, &["RMT5"]), &set, Side::Right, &o) {
        Err(ModelError::MissingLabel {
            label, point, side, ..
        }) => {
            assert_eq!(
                (label.as_str(), point.as_str(), side),
                ("RMT5", "fifth_metatarsal_head", Side::Right)
            )
        }
        other => panic!("{other:?}"),
    }
    // a side with no markers
    let left: Vec<&str> = w
        .markers
        .labels
        .iter()
        .filter(|l| l.starts_with('L') && !l.ends_with("ASIS") && !l.ends_with("PSIS"))
        .map(|s| s.as_str())
        .collect();
    match build_side(&without(&w.markers, &left), &set, Side::Left, &o) {
        Err(ModelError::NoMarkersForSide {
            side: Side::Left, ..
        }) => {}
        other => panic!("{other:?}"),
    }
    // a marker set that does not parse: the parser's line is in the message
    match MarkerSet::from_toml_str(
        "name = \"x\"\nlimb = \"lower\"\n[points]\ncalcaneus = 3\n",
        "bad.toml",
    ) {
        Err(ModelError::MarkerSetParse {
            source_name,
            message,
        }) => {
            assert_eq!(source_name, "bad.toml");
            assert!(message.contains("line 4"), "{message}");
        }
        other => panic!("{other:?}"),
    }
    match MarkerSet::from_toml_str(
        "name = \"x\"\nlimb = \"lower\"\n[points]\nkneecap = \"K\"\n",
        "typo.toml",
    ) {
        Err(ModelError::MarkerSetParse { message, .. }) => {
            assert!(message.contains("kneecap"), "{message}")
        }
        other => panic!("{other:?}"),
    }
    assert!(matches!(
        MarkerSet::bundled("nope"),
        Err(ModelError::UnknownMarkerSet { .. })
    ));
    // markers that coincide: the segment and the frame are named
    let mut m = w.markers.clone();
    let (h, t) = (m.index("RHEE").unwrap(), m.index("RMT2").unwrap());
    let nl = m.labels.len();
    m.positions[3 * nl + t] = m.positions[3 * nl + h];
    let t5 = m.index("RMT5").unwrap();
    m.positions[3 * nl + t5] = m.positions[3 * nl + h];
    match build_side(&m, &set, Side::Right, &o) {
        Err(ModelError::Degenerate {
            segment: "foot",
            frame: 3,
            ..
        }) => {}
        other => panic!("{other:?}"),
    }
    // collinear iliac spines
    let mut m = w.markers.clone();
    let [ra, la, rp, lp] = ["RASIS", "LASIS", "RPSIS", "LPSIS"].map(|l| m.index(l).unwrap());
    let (a, b) = (m.positions[5 * nl + ra], m.positions[5 * nl + la]);
    m.positions[5 * nl + rp] = a + (a - b) * 0.5;
    m.positions[5 * nl + lp] = a + (a - b) * 0.5;
    match build_side(&m, &set, Side::Right, &o) {
        Err(ModelError::Degenerate {
            segment: "pelvis",
            frame: 5,
            ..
        }) => {}
        other => panic!("{other:?}"),
    }
    // body mass missing, zero, negative
    let mut m = w.markers.clone();
    m.subject.body_mass = None;
    assert!(
        matches!(build_side(&m, &set, Side::Right, &o), Err(ModelError::MissingParameter { parameter, .. }) if parameter == "body mass")
    );
    for bad in [0.0, -70.0, f64::NAN] {
        match build_side(&m, &set, Side::Right, &o.clone().body_mass(bad)) {
            Err(ModelError::InvalidParameter { parameter, .. }) => {
                assert!(parameter.starts_with("body mass"))
            }
            other => panic!("{bad}: {other:?}"),
        }
    }
    // the shape of the input
    assert!(matches!(
        MarkerTrajectories::new(vec!["A".into(), "B".into()], vec![V::zeros(); 3], 100.0),
        Err(ModelError::Shape { .. })
    ));
}

#[test]
fn inertial_parameters_scale_with_mass_and_length_and_reexpress_the_papers_frames() {
    let w = walk(50, false);
    let set = hbm2();
    let correct = build_side(&w.markers, &set, Side::Right, &Options::default()).unwrap();
    let toolbox = build_side(
        &w.markers,
        &set,
        Side::Right,
        &Options::default().compat(Compat::Toolbox2016),
    )
    .unwrap();
    let (m, _) = correct.report.body_mass;
    assert_eq!(m, 72.0);
    for i in 1..5 {
        let (a, b) = (
            correct.trial.segments[i].inertial.unwrap(),
            toolbox.trial.segments[i].inertial.unwrap(),
        );
        assert_eq!(a.mass, b.mass);
        // the rotation keeps the distance of the centre of mass and the tensor's invariants
        assert_relative_eq!(a.com.norm(), b.com.norm(), epsilon = 1e-12);
        assert_relative_eq!(a.inertia.trace(), b.inertia.trace(), epsilon = 1e-12);
        assert_relative_eq!(
            a.inertia.determinant(),
            b.inertia.determinant(),
            epsilon = 1e-18
        );
    }
    // shank and thigh: the paper's frames are Tuv
    assert_eq!(correct.report.inertia_rotation[1], 0.0);
    assert_eq!(correct.report.inertia_rotation[2], 0.0);
    // foot: the paper's Y is normal to the plane of the heel and metatarsal heads, Tuv's in
    // the plane of u and the ankle centre (12° here); pelvis: Tuv is the ISB pelvic frame
    // when the hip centres are symmetric in it (u = ISB X, the plane of u and v = ISB XY)
    assert!(
        correct.report.inertia_rotation[0] > 0.1,
        "{:?}",
        correct.report.inertia_rotation
    );
    assert!(
        correct.report.inertia_rotation[3] < 1e-7,
        "{:?}",
        correct.report.inertia_rotation
    );
    // thigh: 12.3 % of the body mass, centre of mass 42.9 % of the length below the hip
    let thigh = correct.trial.segments[3].inertial.unwrap();
    assert_relative_eq!(thigh.mass, 0.123 * 72.0, epsilon = 1e-12);
    assert_relative_eq!(thigh.com.y, -0.429 * 0.42, epsilon = 1e-12);
    let female = build_side(
        &w.markers,
        &set,
        Side::Right,
        &Options::default().sex(kid3d_model::Sex::Female),
    )
    .unwrap();
    assert_relative_eq!(
        female.trial.segments[3].inertial.unwrap().mass,
        0.146 * 72.0,
        epsilon = 1e-12
    );
    assert_eq!(correct.report.sex.1, "default");
    let _ = Landmark::ALL;
}
