//! The writer: read → write → read gives the same values and parameters (bit for bit), on
//! trials built by construction and on every file of `../shared/c3d`; model outputs stored as
//! point channels come back in SI units with their label lists and units.

mod support;

use kid3d_c3d::{C3d, ParameterData, PointKind, ReadOptions, from_bytes, to_bytes};
use support::{flat, same_bits};

fn reread(c: &C3d) -> C3d {
    from_bytes(&to_bytes(c).expect("write"), &ReadOptions::default()).expect("read back")
}

/// Compares everything the reader gives; `Err` names the first difference.
fn same_content(a: &C3d, b: &C3d) -> Result<(), String> {
    let check = |ok: bool, what: &str| if ok { Ok(()) } else { Err(what.to_string()) };
    check(a.n_frames == b.n_frames, "n_frames")?;
    check(a.first_frame == b.first_frame, "first_frame")?;
    check(a.point_rate == b.point_rate, "point_rate")?;
    check(a.point_labels == b.point_labels, "point_labels")?;
    check(
        a.point_descriptions == b.point_descriptions,
        "point_descriptions",
    )?;
    check(a.point_kinds == b.point_kinds, "point_kinds")?;
    check(a.point_units == b.point_units, "point_units")?;
    check(same_bits(&flat(&a.points), &flat(&b.points)), "points")?;
    check(same_bits(&a.residuals, &b.residuals), "residuals")?;
    check(a.cameras == b.cameras, "cameras")?;
    check(a.analog_rate == b.analog_rate, "analog_rate")?;
    check(a.analog_labels == b.analog_labels, "analog_labels")?;
    check(a.analog_units == b.analog_units, "analog_units")?;
    if !same_bits(&a.analogs, &b.analogs) {
        let i = (0..a.analogs.len().min(b.analogs.len()))
            .find(|&i| a.analogs[i].to_bits() != b.analogs[i].to_bits())
            .unwrap_or(0);
        return Err(format!(
            "analogs: {} against {} values; first difference at {i}: {:?} against {:?}",
            a.analogs.len(),
            b.analogs.len(),
            a.analogs.get(i),
            b.analogs.get(i)
        ));
    }
    check(a.events == b.events, "events")?;
    check(
        a.force_plates.len() == b.force_plates.len(),
        "force plate count",
    )?;
    for (p, q) in a.force_plates.iter().zip(&b.force_plates) {
        check(same_bits(&flat(&p.force), &flat(&q.force)), "plate force")?;
        check(same_bits(&flat(&p.cop), &flat(&q.cop)), "plate cop")?;
        check(p.corners == q.corners, "plate corners")?;
    }
    Ok(())
}

/// The parameters the writer owns (structure of the data section); the others must come
/// back unchanged.
const STRUCTURAL: &[(&str, &str)] = &[
    ("POINT", "DATA_START"),
    ("POINT", "SCALE"),
    ("POINT", "FRAMES"),
    ("POINT", "USED"),
    ("POINT", "RATE"),
    ("ANALOG", "RATE"),
];

fn same_parameters(a: &C3d, b: &C3d) -> Result<(), String> {
    for g in &a.parameters.groups {
        for p in &g.parameters {
            if STRUCTURAL
                .iter()
                .any(|(gn, pn)| g.name.eq_ignore_ascii_case(gn) && p.name.eq_ignore_ascii_case(pn))
            {
                continue;
            }
            let q = b
                .parameter(&g.name, &p.name)
                .ok_or_else(|| format!("{}:{} lost", g.name, p.name))?;
            let eq = match (&p.data, &q.data) {
                (ParameterData::Float(x), ParameterData::Float(y)) => {
                    x.len() == y.len()
                        && x.iter()
                            .zip(y)
                            .all(|(u, v)| u.to_bits() == v.to_bits() || u.is_nan() && v.is_nan())
                }
                (x, y) => x == y,
            };
            if !eq || p.dimensions != q.dimensions || p.description != q.description {
                return Err(format!("{}:{} differs: {p} against {q}", g.name, p.name));
            }
        }
    }
    Ok(())
}

#[test]
fn a_built_trial_round_trips_bit_for_bit() {
    let c = support::trial(37, 4, true, 5, 3);
    let a = reread(&c);
    let b = reread(&a);
    same_content(&a, &b).unwrap();
    same_parameters(&a, &b).unwrap();
    // And the first read gives what was built (markers exact in f32 millimetres? no: the
    // built values are f64 metres; within half a single-precision step).
    let worst = support::max_diff(&a.points, &c.points);
    assert!(worst < 1e-7, "points moved by {worst} m");
    assert_eq!(a.events.len(), 2);
    assert_eq!(a.events[0].label, "Foot Strike");
    assert_eq!(a.events[0].frame, 51);
}

/// Labels beyond ASCII: the writer writes UTF-8 and the reader reads it back; a file's
/// Latin-1 byte (an older file's "é" = 0xE9, not UTF-8) reads as that character.
#[test]
fn labels_beyond_ascii_round_trip() {
    let mut c = support::trial(6, 3, false, 0, 0);
    c.point_labels = vec!["Genou_é".into(), "膝".into(), "L.Ankle".into()];
    let a = reread(&c);
    assert_eq!(a.point_labels, c.point_labels);
    assert_eq!(
        a.parameter("POINT", "LABELS")
            .and_then(|p| p.strings_value()),
        Some(c.point_labels.clone())
    );
    let mut bytes = to_bytes(&c).unwrap();
    let at = bytes
        .windows("Genou_é".len())
        .position(|w| w == "Genou_é".as_bytes())
        .expect("the label in the file");
    // "é" in UTF-8 is two bytes; as Latin-1 it is one: write 0xE9 and a space
    bytes[at + 6] = 0xE9;
    bytes[at + 7] = b' ';
    let b = from_bytes(&bytes, &ReadOptions::default()).unwrap();
    assert_eq!(b.point_labels[0], "Genou_é");
}

#[test]
fn model_outputs_are_points_in_their_groups_and_units() {
    let c = support::trial(10, 1, true, 0, 0);
    let a = reread(&c);
    let strings = |name: &str| {
        a.parameter("POINT", name)
            .and_then(|p| p.strings_value())
            .unwrap()
    };
    assert_eq!(strings("ANGLES"), ["LKneeAngles"]);
    assert_eq!(strings("MOMENTS"), ["LKneeMoment"]);
    assert_eq!(strings("FORCES"), ["LKneeForce"]);
    assert_eq!(strings("POWERS"), ["LKneePower"]);
    assert_eq!(strings("ANGLE_UNITS"), ["deg"]);
    assert_eq!(strings("MOMENT_UNITS"), ["Nmm"]);
    assert_eq!(
        a.point_kinds,
        [
            PointKind::Marker,
            PointKind::Angle,
            PointKind::Moment,
            PointKind::Force,
            PointKind::Power
        ]
    );
    assert_eq!(a.point_units, ["m", "rad", "N m", "N", "W"]);
    // Stored in the file's units: 40 N m is 40,000 N mm, 10° is 10.
    let bytes = to_bytes(&c).unwrap();
    let raw = |needle: f32| bytes.windows(4).any(|w| w == needle.to_le_bytes());
    assert!(
        raw(40_000.0) && raw(10.0),
        "moments in N mm and angles in degrees in the file"
    );
    let moment = a.point("LKneeMoment").unwrap();
    assert!((moment[3][2] - 40.0).abs() < 1e-9 && (moment[4][0] - 2.0).abs() < 1e-9);
    let angle = a.point("LKneeAngles").unwrap();
    assert!((angle[0][0] - 10f64.to_radians()).abs() < 1e-7);
}

#[test]
fn points_can_be_added_to_a_file_that_was_read() {
    let a = reread(&support::trial(12, 3, false, 2, 2));
    let mut b = a.clone();
    let centre: Vec<[f64; 3]> = (0..12).map(|i| [0.1 * i as f64, 0.2, 0.9]).collect();
    b.add_point("LKJC", PointKind::Marker, &centre).unwrap();
    let c = reread(&b);
    assert_eq!(c.n_points(), 4);
    assert_eq!(c.point_index("LKJC"), Some(3));
    // The points that were there are unchanged, bit for bit.
    for i in 0..12 {
        for k in 0..3 {
            assert_eq!(
                flat(&[c.points[i * 4 + k]])
                    .iter()
                    .map(|x| x.to_bits())
                    .collect::<Vec<_>>(),
                flat(&[a.points[i * 3 + k]])
                    .iter()
                    .map(|x| x.to_bits())
                    .collect::<Vec<_>>()
            );
        }
    }
    assert!(support::max_diff(&c.point("LKJC").unwrap(), &centre) < 1e-7);
    assert!(same_bits(&c.analogs, &a.analogs));
}

#[test]
fn every_shared_file_round_trips() {
    let Some(files) = support::shared_files() else {
        return;
    };
    let mut failures = Vec::new();
    for f in &files {
        let name = f.file_name().unwrap().to_string_lossy().to_string();
        let a = kid3d_c3d::read(f).unwrap_or_else(|e| panic!("{name}: {e}"));
        let b = match to_bytes(&a).map(|bytes| from_bytes(&bytes, &ReadOptions::default())) {
            Ok(Ok(b)) => b,
            Ok(Err(e)) => {
                failures.push(format!("{name}: reading the written file: {e}"));
                continue;
            }
            Err(e) => {
                failures.push(format!("{name}: writing: {e}"));
                continue;
            }
        };
        if let Err(e) = same_content(&a, &b).and_then(|()| same_parameters(&a, &b)) {
            failures.push(format!("{name}: {e}"));
        }
    }
    assert!(
        failures.is_empty(),
        "{} files:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

/// Several points added at once are the points added one after the other, bit for bit
/// (values, residuals, camera masks, labels, kinds, units), and a bad channel adds nothing.
#[test]
fn points_added_at_once_equal_points_added_one_by_one() {
    let a = reread(&support::trial(12, 3, false, 2, 2));
    let mut centre: Vec<[f64; 3]> = (0..12).map(|i| [0.1 * i as f64, 0.2, 0.9]).collect();
    centre[4] = [f64::NAN; 3];
    let moment: Vec<[f64; 3]> = (0..12).map(|i| [0.5 * i as f64, -2.0, 40.0]).collect();
    let mut one = a.clone();
    one.add_point("LKJC", PointKind::Marker, &centre).unwrap();
    one.add_point("LKneeMoment", PointKind::Moment, &moment)
        .unwrap();
    let mut all = a.clone();
    let index = all
        .add_points(&[
            ("LKJC", PointKind::Marker, &centre),
            ("LKneeMoment", PointKind::Moment, &moment),
        ])
        .unwrap();
    assert_eq!(index, vec![3, 4]);
    let bits =
        |c: &kid3d_c3d::C3d| -> Vec<u64> { flat(&c.points).iter().map(|x| x.to_bits()).collect() };
    assert_eq!(bits(&one), bits(&all));
    let rbits =
        |c: &kid3d_c3d::C3d| -> Vec<u64> { c.residuals.iter().map(|x| x.to_bits()).collect() };
    assert_eq!(rbits(&one), rbits(&all));
    assert_eq!(one.cameras, all.cameras);
    assert_eq!(one.point_labels, all.point_labels);
    assert_eq!(one.point_kinds, all.point_kinds);
    assert_eq!(one.point_units, all.point_units);
    // a label given twice, or a wrong length: an error, and nothing added
    let mut bad = a.clone();
    assert!(
        bad.add_points(&[
            ("X", PointKind::Marker, &centre),
            ("X", PointKind::Marker, &centre)
        ])
        .is_err()
    );
    assert!(
        bad.add_points(&[
            ("Y", PointKind::Marker, &centre),
            ("Z", PointKind::Marker, &centre[1..])
        ])
        .is_err()
    );
    assert_eq!(bad.n_points(), 3);
    assert_eq!(bad.points.len(), a.points.len());
}
