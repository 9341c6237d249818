//! From a C3D file to the model (`kid3d_model::c3d`), by construction: C3D files made from
//! the synthetic walker (in memory and through the writer and the reader), the subject
//! parameters as several lab programs store them, subject prefixes, the marker-set guess,
//! and bad input.

use kid3d_c3d::{C3d, Parameter, PointKind, ReadOptions, from_bytes, to_bytes};
use kid3d_model::c3d::{C3dRequest, Sides, trial_from_c3d, trial_from_c3d_path};
use kid3d_model::testing::{LAB_FROM_ICS, walk};
use kid3d_model::{
    LabAxis, MarkerSet, MarkerTrajectories, ModelError, Options, Sex, Side, build_both,
    guess_markerset,
};

/// A C3D of `m`'s markers (in memory: the points keep their f64 values).
fn c3d_of(m: &MarkerTrajectories) -> C3d {
    let mut c = C3d::new(m.rate, m.n_frames()).unwrap();
    for (k, label) in m.labels.iter().enumerate() {
        let xyz: Vec<[f64; 3]> = m.trajectory(k).iter().map(|p| [p.x, p.y, p.z]).collect();
        c.add_point(label, PointKind::Marker, &xyz).unwrap();
    }
    c
}

fn through_file(c: &C3d) -> C3d {
    from_bytes(&to_bytes(c).unwrap(), &ReadOptions::default()).unwrap()
}

fn max_q_diff(a: &kid3d_model::SideTrial, b: &kid3d_model::SideTrial) -> f64 {
    let mut d: f64 = 0.0;
    for i in 1..5 {
        for (x, y) in a.trial.segments[i].q.iter().zip(&b.trial.segments[i].q) {
            let (x, y) = (x.to_array(), y.to_array());
            for k in 0..12 {
                d = d.max((x[k] - y[k]).abs());
            }
        }
    }
    d
}

#[test]
fn a_c3d_of_the_walker_builds_what_its_markers_build() {
    let w = walk(150, false);
    let mut c = c3d_of(&w.markers);
    c.parameters
        .set("PROCESSING", Parameter::floats("Bodymass", &[72.0]));
    c.parameters
        .set("POINT", Parameter::string("Y_SCREEN", "+Z"));
    // a model output stored as a point is not a marker
    c.add_point("RKneeAngles", PointKind::Angle, &vec![[0.1, 0.0, 0.0]; 150])
        .unwrap();
    let m = MarkerTrajectories::from_c3d(&c).unwrap();
    assert_eq!(m.labels, w.markers.labels);
    assert_eq!(m.positions, w.markers.positions); // bit for bit (in memory)
    assert_eq!(m.vertical, Some(LabAxis::Z));
    assert_eq!(m.rate, 100.0);
    let set = MarkerSet::bundled("hbm2").unwrap();
    let direct = build_both(&w.markers, &set, &Options::default().body_mass(72.0)).unwrap();
    let built = trial_from_c3d(&c, &C3dRequest::default()).unwrap();
    assert_eq!(built.len(), 2);
    for (a, b) in built.iter().zip(&direct) {
        assert_eq!(a.side, b.side);
        assert_eq!(a.trial.segments, b.trial.segments, "{} side", a.side);
        assert_eq!(a.report.body_mass, (72.0, "trial"));
        assert!(a.report.notes[0].starts_with("marker set guessed from the labels: hbm2"));
        assert!(
            a.report
                .notes
                .iter()
                .any(|n| n == "vertical +Z from POINT:Y_SCREEN")
        );
    }
    // one side only
    for (sides, side) in [(Sides::Right, Side::Right), (Sides::Left, Side::Left)] {
        let one = trial_from_c3d(&c, &C3dRequest::default().sides(sides)).unwrap();
        assert_eq!(one.len(), 1);
        assert_eq!(one[0].side, side);
        assert_eq!(one[0].trial, direct[(side == Side::Left) as usize].trial);
    }
}

#[test]
fn to_c3d_and_back_through_the_writer_keeps_markers_and_subject_within_float32() {
    let mut w = walk(80, false);
    w.markers.subject.sex = Some(Sex::Female);
    w.markers.subject.inter_asis_distance = Some(0.245);
    w.markers.subject.asis_trochanter_distance.left = Some(0.07);
    let c = through_file(&w.markers.to_c3d().unwrap());
    let back = MarkerTrajectories::from_c3d(&c).unwrap();
    assert_eq!(back.labels, w.markers.labels);
    assert_eq!(back.vertical, w.markers.vertical);
    let worst = back
        .positions
        .iter()
        .zip(&w.markers.positions)
        .map(|(a, b)| (a - b).norm())
        .fold(0.0, f64::max);
    // float32 millimetres of coordinates up to a few metres: below a micrometre
    assert!(worst < 1e-6, "{worst}");
    let (a, b) = (&back.subject, &w.markers.subject);
    let close = |x: Option<f64>, y: Option<f64>| match (x, y) {
        (Some(x), Some(y)) => (x - y).abs() < 1e-7,
        (None, None) => true,
        _ => false,
    };
    assert!(close(a.body_mass, b.body_mass));
    assert!(close(a.height, b.height));
    assert!(close(a.marker_diameter, b.marker_diameter));
    assert!(close(a.inter_asis_distance, b.inter_asis_distance));
    for s in [Side::Right, Side::Left] {
        assert!(close(a.leg_length.get(s), b.leg_length.get(s)));
        assert!(close(a.knee_width.get(s), b.knee_width.get(s)));
        assert!(close(a.ankle_width.get(s), b.ankle_width.get(s)));
        assert!(close(
            a.asis_trochanter_distance.get(s),
            b.asis_trochanter_distance.get(s)
        ));
    }
    assert_eq!(a.sex, Some(Sex::Female));
    // and the trial built from the file is the one built from the markers, within float32
    let set = MarkerSet::bundled("hbm2").unwrap();
    let direct = build_both(&w.markers, &set, &Options::default()).unwrap();
    let built = trial_from_c3d(&c, &C3dRequest::default().markerset("hbm2")).unwrap();
    for (a, b) in built.iter().zip(&direct) {
        let d = max_q_diff(a, b);
        assert!(d < 1e-5, "{} side: {d}", a.side);
        assert!(d > 0.0, "float32 storage must show");
        assert_eq!(a.report.sex, (Sex::Female, "trial"));
    }
}

/// Subject parameters as Vicon, BTS/Elite and the c3d.org samples store them.
#[test]
fn subject_parameters_are_read_in_each_labs_spelling_and_units() {
    let base = || c3d_of(&walk(3, false).markers);
    // Vicon: PROCESSING, kg and mm, "Marker Diameter" with a space, 0 = not entered
    let mut v = base();
    for (n, x) in [
        ("Bodymass", 66.5f32),
        ("Height", 1790.0),
        ("LLegLength", 940.0),
        ("RLegLength", 935.0),
        ("LKneeWidth", 110.0),
        ("RKneeWidth", 120.0),
        ("LAnkleWidth", 70.0),
        ("RAnkleWidth", 71.0),
        ("LAsisTrocanterDistance", 72.5),
        ("RAsisTrocanterDistance", 0.0),
        ("InterAsisDistance", 227.0),
        ("Marker Diameter", 14.0),
    ] {
        v.parameters.set("PROCESSING", Parameter::floats(n, &[x]));
    }
    let m = MarkerTrajectories::from_c3d(&v).unwrap();
    let s = &m.subject;
    assert_eq!(s.body_mass, Some(66.5));
    assert_eq!(s.height, Some(1.79));
    assert_eq!(s.leg_length.left, Some(0.94));
    assert_eq!(s.leg_length.right, Some(0.935));
    assert_eq!(s.knee_width.right, Some(0.12));
    assert_eq!(s.ankle_width.right, Some(0.071));
    assert_eq!(s.asis_trochanter_distance.left, Some(0.0725));
    assert_eq!(s.asis_trochanter_distance.right, None);
    assert_eq!(s.inter_asis_distance, Some(0.227));
    assert_eq!(s.marker_diameter, Some(0.014));
    assert!(
        m.notes
            .iter()
            .any(|n| n == "PROCESSING:RAsisTrocanterDistance = 0 (not entered): left out")
    );
    assert!(
        m.notes
            .iter()
            .any(|n| n == "PROCESSING:LKneeWidth = 110 read as mm")
    );
    // BTS / Elite: SUBJECT, height in cm, "Right Knee" for the knee width, numeric sex
    let mut b = base();
    for (n, x) in [
        ("Weight", 59.0f32),
        ("Height", 166.0),
        ("Right Knee", 95.0),
        ("Left Ankle", 59.0),
        ("Right Leg", 860.0),
        ("Sex", 0.0),
    ] {
        b.parameters.set("SUBJECT", Parameter::floats(n, &[x]));
    }
    b.parameters
        .set("SEG", Parameter::floats("MARKER_DIAMETER", &[25.0]));
    let m = MarkerTrajectories::from_c3d(&b).unwrap();
    let s = &m.subject;
    assert_eq!(s.body_mass, Some(59.0));
    assert_eq!(s.height, Some(1.66));
    assert_eq!(s.knee_width.right, Some(0.095));
    assert_eq!(s.knee_width.left, None);
    assert_eq!(s.ankle_width.left, Some(0.059));
    assert_eq!(s.leg_length.right, Some(0.86));
    assert_eq!(s.marker_diameter, Some(0.025));
    assert_eq!(s.sex, None);
    assert!(m.notes.iter().any(|n| n.contains("numeric code")));
    assert!(
        m.notes
            .iter()
            .any(|n| n == "SUBJECT:Height = 166 read as cm")
    );
    // c3d.org samples: SUBJECT:WEIGHT, HEIGHT in metres, GENDER "f"
    let mut o = base();
    o.parameters
        .set("SUBJECT", Parameter::floats("WEIGHT", &[82.5]));
    o.parameters
        .set("SUBJECT", Parameter::floats("HEIGHT", &[1.625]));
    o.parameters
        .set("SUBJECT", Parameter::string("GENDER", "f"));
    let m = MarkerTrajectories::from_c3d(&o).unwrap();
    assert_eq!(m.subject.body_mass, Some(82.5));
    assert_eq!(m.subject.height, Some(1.625));
    assert_eq!(m.subject.sex, Some(Sex::Female));
    // nothing at all: every field None, the vertical unknown
    let m = MarkerTrajectories::from_c3d(&base()).unwrap();
    assert_eq!(m.subject, kid3d_model::SubjectParameters::default());
    assert_eq!(m.vertical, None);
}

#[test]
fn the_lab_vertical_comes_from_y_screen() {
    let w = walk(100, false);
    for (screen, want) in [
        ("+Z", Some(LabAxis::Z)),
        ("+Y", Some(LabAxis::Y)),
        ("-X", Some(LabAxis { index: 0, sign: -1 })),
        ("up", None),
    ] {
        let mut c = c3d_of(&w.markers);
        c.parameters
            .set("POINT", Parameter::string("Y_SCREEN", screen));
        let m = MarkerTrajectories::from_c3d(&c).unwrap();
        assert_eq!(m.vertical, want, "{screen}");
        if want.is_none() {
            assert!(m.notes.iter().any(|n| n.contains("is not an axis")));
        }
    }
    // the walker's lab has Z up: a file claiming +Y up makes another rotation
    let mut c = c3d_of(&w.markers);
    c.parameters
        .set("POINT", Parameter::string("Y_SCREEN", "+Y"));
    let r = C3dRequest::default().options(Options::default().body_mass(70.0));
    let wrong = trial_from_c3d(&c, &r).unwrap();
    assert!((wrong[0].rotation - LAB_FROM_ICS.transpose()).amax() > 0.5);
    c.parameters
        .set("POINT", Parameter::string("Y_SCREEN", "+Z"));
    let right = trial_from_c3d(&c, &r).unwrap();
    assert!((right[0].rotation - LAB_FROM_ICS.transpose()).amax() < 0.02);
}

#[test]
fn subject_prefixed_labels_are_matched_and_a_subject_can_be_chosen() {
    let w = walk(30, false);
    let mut one = w.markers.clone();
    one.labels = one.labels.iter().map(|l| format!("Matt:{l}")).collect();
    let set = MarkerSet::bundled("hbm2").unwrap();
    let opts = Options::default().body_mass(70.0);
    let plain = build_both(&w.markers, &set, &opts).unwrap();
    let prefixed = build_both(&one, &set, &opts).unwrap();
    assert_eq!(plain[0].trial, prefixed[0].trial);
    assert_eq!(plain[1].trial, prefixed[1].trial);
    // two subjects: the labels without prefix are ambiguous until one is chosen
    let mut two = one.clone();
    let n = w.markers.n_frames();
    let k = w.markers.labels.len();
    two.labels
        .extend(w.markers.labels.iter().map(|l| format!("Anna:{l}")));
    two.positions = (0..n)
        .flat_map(|f| {
            let row = &w.markers.positions[f * k..(f + 1) * k];
            row.iter()
                .copied()
                .chain(
                    row.iter()
                        .map(|p| p + nalgebra::Vector3::new(2.0, 0.0, 0.0)),
                )
                .collect::<Vec<_>>()
        })
        .collect();
    let c = c3d_of(&two);
    let r = C3dRequest::default().markerset("hbm2").options(opts);
    match trial_from_c3d(&c, &r) {
        Err(ModelError::AmbiguousLabel {
            label, candidates, ..
        }) => {
            assert_eq!(label, "RHEE");
            assert_eq!(candidates, "Matt:RHEE, Anna:RHEE");
        }
        other => panic!("expected an ambiguous label, got {other:?}"),
    }
    let matt = trial_from_c3d(&c, &r.clone().subject("Matt")).unwrap();
    let anna = trial_from_c3d(&c, &r.subject("anna")).unwrap();
    assert_eq!(matt[0].trial, plain[0].trial);
    // Anna is Matt moved by 2 m along the lab X: the same segments, moved
    let d = anna[0].trial.segments[3].q[5].rp - matt[0].trial.segments[3].q[5].rp;
    assert!((d - matt[0].rotation * nalgebra::Vector3::new(2.0, 0.0, 0.0)).norm() < 1e-9);
    let m = MarkerTrajectories::from_c3d_subject(&c, Some("Anna")).unwrap();
    assert_eq!(m.labels, w.markers.labels);
    assert!(matches!(
        MarkerTrajectories::from_c3d_subject(&c, Some("Nobody")),
        Err(ModelError::NoUsableFrame { .. })
    ));
}

#[test]
fn the_marker_set_is_guessed_from_the_labels() {
    let w = walk(10, false);
    let g = guess_markerset(&w.markers).unwrap();
    assert_eq!(g.name, "hbm2");
    // Plug-in Gait labels (the walker's markers renamed): plug-in-gait
    let rename = [
        ("ASIS", "ASI"),
        ("PSIS", "PSI"),
        ("LTHI", "THI"),
        ("LEK", "KNE"),
        ("LSHA", "TIB"),
        ("LM", "ANK"),
        ("MT2", "TOE"),
    ];
    let mut pig = w.markers.clone();
    pig.labels = pig
        .labels
        .iter()
        .map(|l| {
            let (s, rest) = l.split_at(1);
            rename
                .iter()
                .find(|(a, _)| *a == rest)
                .map_or(l.clone(), |(_, b)| format!("{s}{b}"))
        })
        .collect();
    assert_eq!(guess_markerset(&pig).unwrap().name, "plug-in-gait");
    // both sets complete: the one naming more points (hbm2's medial markers) wins
    // (labels only: the guess reads no position)
    let both = MarkerTrajectories {
        labels: w
            .markers
            .labels
            .iter()
            .cloned()
            .chain(
                pig.labels
                    .iter()
                    .filter(|l| !w.markers.labels.contains(l))
                    .cloned(),
            )
            .collect(),
        positions: Vec::new(),
        ..w.markers.clone()
    };
    let g = guess_markerset(&both).unwrap();
    assert_eq!(g.name, "hbm2");
    assert!(
        g.describe().contains("also complete: plug-in-gait"),
        "{}",
        g.describe()
    );
    // a walker without its medial knee markers matches none, and the error says what lacks
    let mut lat = w.markers.clone();
    lat.labels = lat
        .labels
        .iter()
        .map(|l| {
            if l.ends_with("MEK") {
                format!("{l}x")
            } else {
                l.clone()
            }
        })
        .collect();
    match guess_markerset(&lat) {
        Err(ModelError::NoMarkerSetMatches {
            closest, missing, ..
        }) => {
            assert_eq!(closest, "hbm2");
            assert!(
                missing.contains("RMEK") && missing.contains("LMEK"),
                "{missing}"
            );
        }
        other => panic!("{other:?}"),
    }
    // a trial of the right leg only (the left leg's markers gone, the pelvis's kept): hbm2,
    // said to be of the right side; without the right medial knee marker, none
    let one_leg = |drop: &dyn Fn(&str) -> bool| MarkerTrajectories {
        labels: w
            .markers
            .labels
            .iter()
            .filter(|l| !drop(l))
            .cloned()
            .collect(),
        positions: Vec::new(),
        ..w.markers.clone()
    };
    let pelvis = ["LASIS", "RASIS", "LPSIS", "RPSIS"];
    let right = one_leg(&|l: &str| l.starts_with('L') && !pelvis.contains(&l));
    let g = guess_markerset(&right).unwrap();
    assert_eq!(g.name, "hbm2");
    assert_eq!(g.complete_sides, vec![Side::Right]);
    assert!(
        g.describe().contains("the right side only"),
        "{}",
        g.describe()
    );
    assert_eq!(guess_markerset(&w.markers).unwrap().complete_sides.len(), 2);
    let none = one_leg(&|l: &str| (l.starts_with('L') && !pelvis.contains(&l)) || l == "RMEK");
    assert!(matches!(
        guess_markerset(&none),
        Err(ModelError::NoMarkerSetMatches { .. })
    ));
}

#[test]
fn a_static_trial_in_a_c3d_calibrates_the_motion() {
    let w = walk(60, false);
    let stat = c3d_of(&walk(20, false).markers);
    // the motion trial without its medial markers (removed after the static trial)
    let keep: Vec<usize> = (0..w.markers.labels.len())
        .filter(|&k| !w.markers.labels[k].ends_with("MEK") && !w.markers.labels[k].ends_with("MM"))
        .collect();
    let mut motion = w.markers.clone();
    motion.labels = keep.iter().map(|&k| w.markers.labels[k].clone()).collect();
    motion.positions = (0..60)
        .flat_map(|f| keep.iter().map(move |&k| (f, k)))
        .map(|(f, k)| w.markers.position(f, k))
        .collect();
    let r = C3dRequest::default()
        .markerset("hbm2")
        .options(Options::default().body_mass(70.0))
        .static_c3d(&stat)
        .unwrap();
    let built = trial_from_c3d(&c3d_of(&motion), &r).unwrap();
    for b in &built {
        assert_eq!(b.report.calibrated, vec![1, 2, 3, 4]);
        let truth = w.knee.get_ref(b.side);
        for f in [0, 30, 59] {
            let d =
                (b.vector_to_lab(&b.centre("knee").unwrap()[f]) - LAB_FROM_ICS * truth[f]).norm();
            assert!(d < 1e-9, "{} side frame {f}: {d}", b.side);
        }
    }
}

#[test]
fn bad_c3d_input_is_a_typed_error_naming_it() {
    // a file that does not exist
    match trial_from_c3d_path("no/such/file.c3d", &C3dRequest::default()) {
        Err(ModelError::C3d { path, .. }) => assert_eq!(path, "no/such/file.c3d"),
        other => panic!("{other:?}"),
    }
    // a file without markers
    let mut c = C3d::new(100.0, 5).unwrap();
    c.add_point("LKneeAngles", PointKind::Angle, &[[0.0; 3]; 5])
        .unwrap();
    assert!(matches!(
        trial_from_c3d(&c, &C3dRequest::default()),
        Err(ModelError::NoUsableFrame { .. })
    ));
    // a body mass of 0 (Vicon's "not entered") is rejected by name unless one is given
    let w = walk(10, false);
    let mut c = c3d_of(&w.markers);
    c.parameters
        .set("PROCESSING", Parameter::floats("Bodymass", &[0.0]));
    match trial_from_c3d(&c, &C3dRequest::default()) {
        Err(ModelError::InvalidParameter {
            parameter, value, ..
        }) => {
            assert!(parameter.contains("body mass"), "{parameter}");
            assert_eq!(value, 0.0);
        }
        other => panic!("{other:?}"),
    }
    let r = C3dRequest::default().options(Options::default().body_mass(70.0));
    assert!(trial_from_c3d(&c, &r).is_ok());
    // no body mass at all
    let c = c3d_of(&w.markers);
    assert!(matches!(
        trial_from_c3d(&c, &C3dRequest::default()),
        Err(ModelError::MissingParameter { .. })
    ));
    // a marker set that does not exist, and one whose labels the file lacks
    assert!(matches!(
        trial_from_c3d(&c, &r.clone().markerset("no-such-set")),
        Err(ModelError::UnknownMarkerSet { .. })
    ));
    match trial_from_c3d(&c, &r.markerset("plug-in-gait")) {
        Err(ModelError::MissingLabel { label, .. }) => assert!(label.starts_with('R')),
        other => panic!("{other:?}"),
    }
}
