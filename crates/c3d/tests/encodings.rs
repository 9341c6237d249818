//! Processor formats and storage: Intel, DEC and MIPS copies of the same data give the same
//! numbers (files the tests generate, and the c3d.org sets s01 and s02), and long trials
//! (over 65,535 frames) are counted right from each parameter that can carry their length.

mod support;

use kid3d_c3d::{
    C3d, Processor, ReadOptions, Storage, from_bytes, read, to_bytes, transcode::transcode,
};
use support::{flat, same_bits};

fn opts() -> ReadOptions {
    ReadOptions::default()
}

fn all_encodings() -> Vec<(Processor, Storage)> {
    let mut v = Vec::new();
    for p in [Processor::Intel, Processor::Dec, Processor::Mips] {
        for s in [Storage::Float, Storage::Int16] {
            v.push((p, s));
        }
    }
    v
}

#[test]
fn every_encoding_of_a_built_trial_reads_the_same() {
    let built = support::trial(40, 3, false, 4, 2);
    let intel = to_bytes(&built).unwrap();
    let reference = from_bytes(&intel, &opts()).unwrap();
    for (p, s) in all_encodings() {
        let bytes = transcode(&intel, p, s).unwrap();
        let c = from_bytes(&bytes, &opts()).unwrap_or_else(|e| panic!("{p:?} {s:?}: {e}"));
        assert_eq!(c.processor, p);
        assert_eq!(c.storage, s);
        assert!(c.warnings.is_empty(), "{p:?} {s:?}: {:?}", c.warnings);
        assert_eq!(c.point_labels, reference.point_labels);
        assert_eq!(c.events, reference.events, "{p:?} {s:?}");
        // Floats: the same bits. 16-bit storage: the same values within half a count of
        // 0.1 mm (the markers are multiples of 0.1 mm, so in fact within rounding).
        match s {
            Storage::Float => assert!(
                same_bits(&flat(&c.points), &flat(&reference.points)),
                "{p:?}"
            ),
            Storage::Int16 => {
                let d = support::max_diff(&c.points, &reference.points);
                assert!(d < 1e-6, "{p:?} int16: points differ by {d} m");
            }
        }
        let missing = |c: &C3d| c.residuals.iter().map(|r| r.is_nan()).collect::<Vec<_>>();
        assert_eq!(
            missing(&c),
            missing(&reference),
            "{p:?} {s:?}: missing flags"
        );
        assert!(
            same_bits(&c.analogs, &reference.analogs),
            "{p:?} {s:?}: analogs"
        );
    }
}

/// How two copies of a trial must agree.
#[derive(Clone, Copy)]
enum Agree {
    /// The same values (to a millionth of a count).
    Exactly,
    /// Within one count, and differing at all in at most `max_share` of the coordinates.
    WithinOneCount { max_share: f64 },
}

/// Reads two copies of a c3d.org trial and compares them; returns the share of
/// coordinates that differ.
fn compare(a_name: &str, b_name: &str, agree: Agree) -> f64 {
    let Some(dir) = support::shared_c3d() else {
        return 0.0;
    };
    let base = read(dir.join(a_name)).unwrap_or_else(|e| panic!("{a_name}: {e}"));
    let c = read(dir.join(b_name)).unwrap_or_else(|e| panic!("{b_name}: {e}"));
    let name = format!("{b_name} against {a_name}");
    let count = base
        .parameter("POINT", "SCALE")
        .and_then(|p| p.f64())
        .unwrap()
        .abs()
        * 1e-3; // one count, in metres
    assert_eq!(c.n_frames, base.n_frames, "{name}");
    assert_eq!(c.point_labels, base.point_labels, "{name}");
    assert_eq!(c.analog_labels, base.analog_labels, "{name}");
    let mb = |c: &C3d| c.residuals.iter().map(|r| r.is_nan()).collect::<Vec<_>>();
    assert_eq!(mb(&c), mb(&base), "{name}: missing flags");
    let (mut worst, mut differ) = (0.0f64, 0usize);
    let coords = flat(&base.points);
    for (x, y) in flat(&c.points).iter().zip(&coords) {
        if x.is_nan() || y.is_nan() {
            continue;
        }
        let d = (x - y).abs();
        worst = worst.max(d);
        if d > 1e-3 * count {
            differ += 1;
        }
    }
    let finite = coords.iter().filter(|x| !x.is_nan()).count();
    let share = differ as f64 / finite as f64;
    match agree {
        Agree::Exactly => assert!(
            worst <= 1e-6 * count,
            "{name}: points differ by {worst} m ({differ} coordinates)"
        ),
        Agree::WithinOneCount { max_share } => {
            assert!(
                worst <= count * 1.000_001,
                "{name}: {worst} m > one count {count} m"
            );
            assert!(
                share <= max_share,
                "{name}: {differ} of {finite} coordinates ({:.2} %) differ",
                100.0 * share
            );
        }
    }
    // Analogs: the same counts times the same scales.
    let ad = c
        .analogs
        .iter()
        .zip(&base.analogs)
        .map(|(x, y)| (x - y).abs() / y.abs().max(1.0))
        .fold(0.0, f64::max);
    assert!(ad < 1e-6, "{name}: analogs differ by {ad} (relative)");
    // Events: the same ones (DEC_INT's header has 8 of pc_int's 9: each must be found).
    if matches!(agree, Agree::Exactly) {
        assert_eq!(c.events.len(), base.events.len(), "{name}: events");
    }
    for e in &c.events {
        assert!(
            base.events
                .iter()
                .any(|f| f.label == e.label && (e.time - f.time).abs() < 1e-6),
            "{name}: event {} at {} s not in {a_name}",
            e.label,
            e.time
        );
    }
    assert_eq!(
        c.force_plates.len(),
        base.force_plates.len(),
        "{name}: plates"
    );
    for (p, q) in c.force_plates.iter().zip(&base.force_plates) {
        let fd = support::max_diff(&p.force, &q.force);
        assert!(
            fd < 1e-3,
            "{name}: plate {} force differs by {fd} N",
            p.index
        );
    }
    share
}

#[test]
fn intel_dec_and_mips_copies_of_s01_agree() {
    for other in ["vi", "si"] {
        compare(
            "c3dorg_s01_Eb015pi.c3d",
            &format!("c3dorg_s01_Eb015{other}.c3d"),
            Agree::Exactly,
        );
    }
    for other in ["pr", "vr", "sr"] {
        compare(
            "c3dorg_s01_Eb015pi.c3d",
            &format!("c3dorg_s01_Eb015{other}.c3d"),
            Agree::Exactly,
        );
    }
}

#[test]
fn intel_dec_and_mips_copies_of_s02_agree_and_dec_int_is_within_one_count() {
    // Same storage, other processor: the same numbers.
    compare(
        "c3dorg_s02_pc_int.c3d",
        "c3dorg_s02_sgi_int.c3d",
        Agree::Exactly,
    );
    compare(
        "c3dorg_s02_pc_real.c3d",
        "c3dorg_s02_Dec_real.c3d",
        Agree::Exactly,
    );
    compare(
        "c3dorg_s02_pc_real.c3d",
        "c3dorg_s02_sgi_real.c3d",
        Agree::Exactly,
    );
    // The float copies were rounded differently from the int16 ones: one count at most.
    compare(
        "c3dorg_s02_pc_int.c3d",
        "c3dorg_s02_pc_real.c3d",
        Agree::WithinOneCount { max_share: 0.02 },
    );
    // The c3d.org README: DEC_INT differs from pc_int by one count in 0.6 % of the
    // coordinates. Within one count, and some but few coordinates differ.
    let share = compare(
        "c3dorg_s02_pc_int.c3d",
        "c3dorg_s02_DEC_INT.c3d",
        Agree::WithinOneCount { max_share: 0.02 },
    );
    if support::shared_c3d().is_some() {
        assert!(share > 0.0, "DEC_INT is said to differ in some coordinates");
        eprintln!(
            "DEC_INT differs from pc_int in {:.2} % of the coordinates",
            100.0 * share
        );
    }
}

/// A long trial written by the writer (Intel float, `POINT:FRAMES` float, `LONG_FRAMES`,
/// `TRIAL` fields), with its header's last frame saturated at 65,535.
fn long_trial(n: usize) -> Vec<u8> {
    let mut c = support::trial(n, 2, false, 1, 1);
    c.first_frame = 1;
    to_bytes(&c).unwrap()
}

/// Replaces `from` by `to` (same length) in the parameter section: a way to hide a
/// parameter from the reader (`LONG_FRAMES` → `XONG_FRAMES`).
fn rename(bytes: &mut [u8], from: &str, to: &str) {
    assert_eq!(from.len(), to.len());
    let end = bytes.len().min(512 * 20);
    let at = bytes[..end]
        .windows(from.len())
        .position(|w| w == from.as_bytes())
        .unwrap_or_else(|| panic!("{from} not found"));
    bytes[at..at + from.len()].copy_from_slice(to.as_bytes());
}

#[test]
fn long_trials_are_counted_from_each_parameter_in_each_encoding() {
    const N: usize = 70_000;
    let intel = long_trial(N);
    // Which parameters remain: all; only TRIAL fields; only LONG_FRAMES; only POINT:FRAMES
    // as a float.
    let variants: [(&str, &[(&str, &str)]); 4] = [
        ("all", &[]),
        (
            "trial fields",
            &[("LONG_FRAMES", "XONG_FRAMES"), ("FRAMES", "XRAMES")],
        ),
        (
            "LONG_FRAMES",
            &[
                ("ACTUAL_END_FIELD", "XCTUAL_END_FIELD"),
                ("FRAMES", "XRAMES"),
            ],
        ),
        (
            "POINT:FRAMES float",
            &[
                ("ACTUAL_END_FIELD", "XCTUAL_END_FIELD"),
                ("LONG_FRAMES", "XONG_FRAMES"),
            ],
        ),
    ];
    for (what, renames) in variants {
        let mut b = intel.clone();
        for (from, to) in renames {
            rename(&mut b, from, to);
        }
        for (p, s) in all_encodings() {
            let bytes = transcode(&b, p, s).unwrap();
            let c =
                from_bytes(&bytes, &opts()).unwrap_or_else(|e| panic!("{what} {p:?} {s:?}: {e}"));
            assert_eq!(c.n_frames, N, "{what}, {p:?} {s:?}");
            assert_eq!(c.first_frame, 1, "{what}, {p:?} {s:?}");
            // The last frame's data is the last frame written (no frame lost or shifted).
            let last = c.points[(N - 1) * 2];
            let want = support::marker(0, N - 1);
            assert!(
                (0..3).all(|k| (last[k] - want[k]).abs() < 1e-6),
                "{what}, {p:?} {s:?}: last frame {last:?}, want {want:?}"
            );
            assert_eq!(c.analogs.len(), N);
        }
    }
}

#[test]
fn point_frames_above_32767_are_read_unsigned() {
    // 40,000 frames fit the header and an int16 POINT:FRAMES, which then reads negative if
    // taken as signed. Hide the header's count so that POINT:FRAMES is what counts.
    const N: usize = 40_000;
    let c = support::trial(N, 1, false, 0, 0);
    let intel = to_bytes(&c).unwrap();
    let frames = from_bytes(&intel, &opts()).unwrap();
    let p = frames.parameter("POINT", "FRAMES").unwrap();
    assert_eq!(
        p.data,
        kid3d_c3d::ParameterData::Int16(vec![N as u16 as i16])
    );
    for (pr, s) in all_encodings() {
        let mut bytes = transcode(&intel, pr, s).unwrap();
        // Header words 4-5 (first, last frame) to 0: not a range.
        bytes[6..10].fill(0);
        let c = from_bytes(&bytes, &opts()).unwrap_or_else(|e| panic!("{pr:?} {s:?}: {e}"));
        assert_eq!(c.n_frames, N, "{pr:?} {s:?}");
        assert!(
            c.warnings
                .iter()
                .any(|w| w.code == kid3d_c3d::WarningCode::FrameCount)
        );
    }
}

#[test]
fn a_long_trial_round_trips() {
    let b = long_trial(66_000);
    let a = from_bytes(&b, &opts()).unwrap();
    let again = from_bytes(&to_bytes(&a).unwrap(), &opts()).unwrap();
    assert_eq!(again.n_frames, 66_000);
    assert!(same_bits(&flat(&a.points), &flat(&again.points)));
    assert_eq!(a.header.last_frame, 65_535, "the header saturates");
}

#[test]
fn a_float_fourth_word_of_65535_is_missing_and_32767_is_valid() {
    // The fourth word of a float file is a 16-bit word held as a float: 65535.0 is −1
    // (missing), 32767.0 is camera mask 0x7F and residual byte 255.
    let c = support::trial(2, 2, false, 0, 0);
    let mut b = to_bytes(&c).unwrap();
    let data = (usize::from(b[16]) | usize::from(b[17]) << 8) - 1;
    let at = data * 512;
    b[at + 12..at + 16].copy_from_slice(&65535.0f32.to_le_bytes()); // frame 0, point 0
    b[at + 28..at + 32].copy_from_slice(&32767.0f32.to_le_bytes()); // frame 0, point 1
    let r = from_bytes(&b, &opts()).unwrap();
    assert!(r.points[0][0].is_nan() && r.residuals[0].is_nan() && r.cameras[0] == 0);
    assert!(!r.points[1][0].is_nan());
    assert_eq!(r.cameras[1], 0x7F);
    let scale = 0.1e-3f64; // POINT:SCALE -0.1, millimetres
    assert!(
        (r.residuals[1] - 255.0 * scale).abs() < 1e-9,
        "{}",
        r.residuals[1]
    );
}
