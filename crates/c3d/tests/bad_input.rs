//! Bad input: every malformed file gives a typed error naming the offset or the parameter
//! (or, when only the end of the data is damaged, the good frames with a warning), within
//! a time limit and without allocating more than the file could hold; never a panic.
//! Property tests truncate and corrupt generated files in every encoding; the regression
//! files of the fuzzers (`fuzz/regressions/`) are read too.

mod support;

use std::time::{Duration, Instant};

use kid3d_c3d::{
    C3dError, Processor, ReadOptions, Storage, WarningCode, from_bytes, to_bytes,
    transcode::transcode,
};
use proptest::prelude::*;

fn opts() -> ReadOptions {
    ReadOptions::default()
}

/// Reads `bytes`, asserting no panic, a bounded time, and output no larger than the input
/// justifies (at most ~5 output bytes a stored byte, the int16 worst case being 4.1).
fn read_bounded(bytes: &[u8]) -> Result<kid3d_c3d::C3d, C3dError> {
    let t = Instant::now();
    let r = std::panic::catch_unwind(|| from_bytes(bytes, &opts()))
        .unwrap_or_else(|_| panic!("panic on {} bytes", bytes.len()));
    assert!(
        t.elapsed() < Duration::from_secs(2),
        "took {:?}",
        t.elapsed()
    );
    if let Ok(c) = &r {
        let out =
            c.points.len() * 24 + c.residuals.len() * 8 + c.cameras.len() + c.analogs.len() * 8;
        let plates: usize = c.force_plates.iter().map(|p| p.force.len() * 96).sum();
        let samples = c.analogs.len() / c.n_channels().max(1);
        assert!(
            out <= 5 * bytes.len() + 4096,
            "{out} output bytes from {} input bytes",
            bytes.len()
        );
        assert!(
            plates <= 32 * bytes.len() + samples * 96,
            "{plates} bytes of plate series from {} input bytes",
            bytes.len()
        );
    }
    r
}

fn base_files() -> Vec<Vec<u8>> {
    let mut v = Vec::new();
    let c = support::trial(9, 3, true, 3, 2);
    let intel = to_bytes(&c).unwrap();
    for p in [Processor::Intel, Processor::Dec, Processor::Mips] {
        v.push(transcode(&intel, p, Storage::Float).unwrap());
    }
    let c = support::trial(9, 3, false, 3, 2);
    let intel = to_bytes(&c).unwrap();
    v.push(transcode(&intel, Processor::Mips, Storage::Int16).unwrap());
    v.push(transcode(&intel, Processor::Dec, Storage::Int16).unwrap());
    v
}

#[test]
fn empty_and_non_c3d_inputs_are_named() {
    assert!(matches!(from_bytes(&[], &opts()), Err(C3dError::Empty)));
    assert!(matches!(
        from_bytes(b"GIF89a, not a C3D file", &opts()),
        Err(C3dError::NotC3d { found: b'I' })
    ));
    let e = from_bytes(&[2, 0x50, 0, 0], &opts()).unwrap_err();
    assert!(
        matches!(
            e,
            C3dError::Truncated {
                offset: 0,
                end: 512,
                len: 4,
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("header"), "{e}");
}

#[test]
fn a_missing_file_is_io_not_found() {
    let e = kid3d_c3d::read("/nonexistent/trial.c3d").unwrap_err();
    assert!(e.is_not_found(), "{e}");
    assert!(e.to_string().contains("/nonexistent/trial.c3d"));
}

#[test]
fn truncation_anywhere_is_an_error_or_the_complete_frames() {
    for b in base_files() {
        let data_start = (usize::from(b[16]) | usize::from(b[17]) << 8).max(1);
        // MIPS stores word 9 big-endian.
        let data_start = if b[512 + 3] == 86 {
            usize::from(b[16]) << 8 | usize::from(b[17])
        } else {
            data_start
        };
        let data_at = (data_start - 1) * 512;
        for cut in 0..b.len() {
            match read_bounded(&b[..cut]) {
                Ok(c) => {
                    assert!(cut > data_at, "cut at {cut} (data at {data_at}) read as Ok");
                    assert!(c.n_frames >= 1 && c.n_frames < 9 || cut >= b.len() - 511);
                    if c.n_frames < 9 {
                        assert!(
                            c.warnings
                                .iter()
                                .any(|w| w.code == WarningCode::TruncatedData)
                        );
                    }
                }
                Err(e) => {
                    let msg = e.to_string();
                    assert!(
                        msg.contains("offset")
                            || msg.contains("bytes")
                            || msg.contains(':')
                            || msg.contains("empty"),
                        "cut at {cut}: {msg}"
                    );
                }
            }
        }
    }
}

/// Sets the 16-bit header word `n` (1-based) of an Intel file.
fn set_word(b: &mut [u8], n: usize, v: u16) {
    b[2 * (n - 1)..2 * n].copy_from_slice(&v.to_le_bytes());
}

fn intel() -> Vec<u8> {
    to_bytes(&support::trial(9, 3, false, 3, 2)).unwrap()
}

/// Offset of the data of parameter `group:name` (an Intel file of the writer).
fn param_data(b: &[u8], name: &str) -> usize {
    let at = b[512..]
        .windows(name.len())
        .position(|w| w == name.as_bytes())
        .map(|p| p + 512)
        .unwrap_or_else(|| panic!("{name}"));
    let nd = usize::from(b[at + name.len() + 3]);
    at + name.len() + 4 + nd
}

#[test]
fn pointers_past_the_end_and_bad_blocks_are_errors() {
    let mut b = intel();
    b[0] = 200; // parameters at block 200
    let e = from_bytes(&b, &opts()).unwrap_err();
    assert!(matches!(e, C3dError::Truncated { .. }), "{e}");
    let mut b = intel();
    b[0] = 0;
    assert!(matches!(
        from_bytes(&b, &opts()),
        Err(C3dError::Header { offset: 0, .. })
    ));
    let mut b = intel();
    set_word(&mut b, 9, 60_000); // data start far past the end
    // POINT:DATA_START still names the right block: read with a warning.
    let c = from_bytes(&b, &opts()).unwrap();
    assert!(
        c.warnings
            .iter()
            .any(|w| w.code == WarningCode::HeaderMismatch)
    );
    let at = param_data(&b, "DATA_START");
    b[at..at + 2].copy_from_slice(&60_000u16.to_le_bytes());
    let e = from_bytes(&b, &opts()).unwrap_err();
    assert!(matches!(e, C3dError::Header { offset: 16, .. }), "{e}");
    let mut b = intel();
    b[512 + 3] = 99;
    assert!(matches!(
        from_bytes(&b, &opts()),
        Err(C3dError::UnknownProcessor {
            code: 99,
            offset: 515
        })
    ));
}

#[test]
fn counts_claiming_more_than_the_file_holds_read_what_it_holds_or_fail() {
    // A frame count of 65,535: the file holds 9 frames and the padding of its last block
    // (as many frames as fit, here 14 in all); those are read, with a warning.
    let mut b = intel();
    set_word(&mut b, 5, 65_535);
    let at = param_data(&b, "FRAMES");
    b[at..at + 2].copy_from_slice(&65_535u16.to_le_bytes());
    let c = read_bounded(&b).unwrap();
    let data = (usize::from(b[16]) - 1) * 512;
    let frame = (4 * 3 + 3 * 2) * 4;
    assert_eq!(c.n_frames, (b.len() - data) / frame);
    assert!(
        c.warnings
            .iter()
            .any(|w| w.code == WarningCode::TruncatedData)
    );
    // 30,000 points a frame: not even one frame is held.
    let mut b = intel();
    let at = param_data(&b, "USED");
    b[at..at + 2].copy_from_slice(&30_000u16.to_le_bytes());
    let e = read_bounded(&b).unwrap_err();
    assert!(matches!(e, C3dError::NoFrames { claimed: 9, .. }), "{e}");
    // A parameter whose dimensions claim more than its item holds is skipped, named.
    let mut b = intel();
    let at = param_data(&b, "LABELS");
    b[at - 3] = 255; // dimensions [255, 3]
    let c = read_bounded(&b).unwrap();
    let w = c
        .warnings
        .iter()
        .find(|w| w.code == WarningCode::MalformedParameter)
        .unwrap();
    assert!(
        w.message.contains("LABELS") && w.message.contains("offset"),
        "{w}"
    );
}

#[test]
fn a_backward_parameter_chain_is_a_named_error() {
    let mut b = intel();
    // The first item (POINT group) at 516: name length 5, id, "POINT", then the offset.
    assert_eq!(&b[518..523], b"POINT");
    b[523..525].copy_from_slice(&(-12i16).to_le_bytes());
    let e = from_bytes(&b, &opts()).unwrap_err();
    assert!(
        matches!(e, C3dError::ParameterChain { offset: 516, .. }),
        "{e}"
    );
    assert!(e.to_string().contains("cyclic"), "{e}");
}

#[test]
fn an_unterminated_chain_ends_at_the_data_with_a_warning() {
    let mut b = intel();
    // Remove the terminator: the last item's offset points at the data section.
    let data = (usize::from(b[16]) - 1) * 512;
    // The last item's offset (0) made to point past the start of the data section.
    let c = from_bytes(&b, &opts()).unwrap();
    assert!(c.warnings.is_empty());
    let last_desc_end = {
        let mut pos = 516;
        loop {
            let nl = usize::from((b[pos] as i8).unsigned_abs());
            let off = i16::from_le_bytes([b[pos + 2 + nl], b[pos + 3 + nl]]);
            if off == 0 {
                break pos;
            }
            pos += 2 + nl + off as usize;
        }
    };
    let nl = usize::from((b[last_desc_end] as i8).unsigned_abs());
    let off_at = last_desc_end + 2 + nl;
    let to_data = (data - off_at + 100) as i16;
    b[off_at..off_at + 2].copy_from_slice(&to_data.to_le_bytes());
    let c = read_bounded(&b).unwrap();
    assert!(
        c.warnings
            .iter()
            .any(|w| w.code == WarningCode::ParameterChain),
        "{:?}",
        c.warnings
    );
    assert_eq!(c.n_frames, 9);
}

#[test]
fn nan_and_zero_scales_and_rates_are_named_errors() {
    for (name, bad) in [
        ("SCALE", f32::NAN),
        ("SCALE", 0.0),
        ("RATE", 0.0),
        ("RATE", f32::NAN),
        ("RATE", -5.0),
    ] {
        let mut b = intel();
        let at = param_data(&b, name); // the first is POINT's
        b[at..at + 4].copy_from_slice(&bad.to_le_bytes());
        let e = read_bounded(&b).unwrap_err();
        let msg = e.to_string();
        assert!(
            matches!(e, C3dError::InvalidParameter { .. }),
            "{name} {bad}: {msg}"
        );
        assert!(msg.contains(&format!("POINT:{name}")), "{msg}");
    }
    // An analog scale of NaN.
    let mut b = intel();
    let at = param_data(&b, "GEN_SCALE");
    b[at..at + 4].copy_from_slice(&f32::NAN.to_le_bytes());
    let e = read_bounded(&b).unwrap_err();
    assert!(e.to_string().contains("ANALOG:GEN_SCALE"), "{e}");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 600, ..ProptestConfig::default() })]

    #[test]
    fn flipped_bytes_never_panic(which in 0usize..5, flips in prop::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..12)) {
        let mut b = base_files().swap_remove(which);
        for (i, v) in flips {
            let k = i.index(b.len());
            b[k] ^= v | 1;
        }
        let _ = read_bounded(&b);
    }

    #[test]
    fn header_and_parameter_bytes_set_to_extremes_never_panic(which in 0usize..5, at in 0usize..1536, v in prop::sample::select(vec![0u8, 0x7F, 0x80, 0xFF, 1, 0x50])) {
        let mut b = base_files().swap_remove(which);
        let k = at.min(b.len() - 1);
        b[k] = v;
        let _ = read_bounded(&b);
    }
}

#[test]
fn fuzz_regressions_give_ok_or_error_within_the_time_limit() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/regressions/c3d");
    let Ok(entries) = std::fs::read_dir(&dir) else {
        panic!("{} is missing", dir.display());
    };
    let mut n = 0;
    for e in entries {
        let path = e.unwrap().path();
        let bytes = std::fs::read(&path).unwrap();
        if let Ok(c) = read_bounded(&bytes) {
            let _ = c.summary().to_string();
            for p in &c.force_plates {
                let _ = p.at_point_rate();
            }
            // What reads must write and read back.
            if let Ok(w) = to_bytes(&c) {
                from_bytes(&w, &opts()).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            }
        }
        n += 1;
    }
    assert!(n > 0, "no regression file in {}", dir.display());
}

#[test]
fn thousands_of_plates_on_the_same_channels_are_bounded() {
    use kid3d_c3d::{Parameter, ParameterData};
    let mut c = support::trial(200, 1, false, 6, 10);
    let n = 600usize;
    let g = c.parameters.group_mut("FORCE_PLATFORM");
    g.set(Parameter::ints("USED", &[n as i16]));
    g.set(Parameter::new(
        "TYPE",
        vec![3, 200],
        ParameterData::Int16(vec![2; n]),
    ));
    let one = [
        300.0f32, 200.0, 0.0, -300.0, 200.0, 0.0, -300.0, -200.0, 0.0, 300.0, -200.0, 0.0,
    ];
    let corners: Vec<f32> = (0..n).flat_map(|_| one).collect();
    // CORNERS is (3, 4, n): at most 255 a dimension, so n = 3 x 200.
    g.set(Parameter::new(
        "CORNERS",
        vec![3, 4, 3, 200],
        ParameterData::Float(corners),
    ));
    g.set(Parameter::new(
        "ORIGIN",
        vec![3, 3, 200],
        ParameterData::Float(vec![0.0; 3 * n]),
    ));
    let chans: Vec<i16> = (0..n).flat_map(|_| 1..=6).collect();
    g.set(Parameter::new(
        "CHANNEL",
        vec![6, 3, 200],
        ParameterData::Int16(chans),
    ));
    let b = to_bytes(&c).unwrap();
    let r = read_bounded(&b).unwrap();
    assert!(r.force_plates.len() < n, "{} plates", r.force_plates.len());
    assert!(
        r.warnings
            .iter()
            .any(|w| w.code == WarningCode::ForcePlate && w.message.contains("32 times"))
    );
}
