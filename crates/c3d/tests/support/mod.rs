//! Support shared by the C3D tests (and the fuzz seed generator): synthetic trials built by
//! construction, where `../shared/c3d` is, and comparisons that name what differs.

#![allow(dead_code)]

use std::path::PathBuf;

use kid3d_c3d::{C3d, Event, Parameter, ParameterData, PointKind};

/// `<crate>/../../../shared/c3d`, if it exists.
///
/// # Panics
/// When it is missing and `KID3D_REQUIRE_SHARED=1` (CI).
pub fn shared_c3d() -> Option<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/c3d");
    if let Ok(dir) = dir.canonicalize()
        && dir.is_dir()
    {
        return Some(dir);
    }
    if std::env::var("KID3D_REQUIRE_SHARED").is_ok_and(|v| v == "1") {
        panic!(
            "../shared/c3d is required in CI (KID3D_REQUIRE_SHARED=1) but {} does not exist",
            dir.display()
        );
    }
    let name = std::thread::current()
        .name()
        .unwrap_or("this test")
        .to_string();
    eprintln!("SKIPPED {name}: {} not found", dir.display());
    None
}

/// Every `.c3d` file of `../shared/c3d`, sorted.
pub fn shared_files() -> Option<Vec<PathBuf>> {
    let dir = shared_c3d()?;
    let mut v: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("read ../shared/c3d")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "c3d"))
        .collect();
    v.sort();
    Some(v)
}

/// A marker trajectory by construction: smooth, in metres, a multiple of 0.1 mm (exact in
/// 16-bit storage with `POINT:SCALE` 0.1), missing every 7th frame of odd markers.
pub fn marker(k: usize, i: usize) -> [f64; 3] {
    if k % 2 == 1 && i % 7 == 3 {
        return [f64::NAN; 3];
    }
    let t = i as f64;
    let q = |x: f64| (x * 1e4).round() / 1e4; // 0.1 mm
    [
        q(0.1 * k as f64 + 0.001 * (t % 1000.0)),
        q(0.5 + 0.2 * (0.05 * t + k as f64).sin()),
        q(0.9 - 0.01 * k as f64),
    ]
}

/// A trial of `n` frames at 100 Hz with `markers` markers ([`marker`]), `model` model
/// outputs (an angle, a moment, a force, a power), `channels` analog channels of `spf`
/// samples a frame holding whole-number raw counts with offsets and scales, and two
/// events.
pub fn trial(n: usize, markers: usize, model: bool, channels: usize, spf: usize) -> C3d {
    let mut c = C3d::new(100.0, n).expect("trial");
    for k in 0..markers {
        let v: Vec<[f64; 3]> = (0..n).map(|i| marker(k, i)).collect();
        c.add_point(&format!("M{k:02}"), PointKind::Marker, &v)
            .expect("marker");
    }
    if model {
        let deg = std::f64::consts::PI / 180.0;
        let angle: Vec<[f64; 3]> = (0..n)
            .map(|i| [10.0 * deg, -5.0 * deg, (i % 90) as f64 * deg])
            .collect();
        c.add_point("LKneeAngles", PointKind::Angle, &angle)
            .expect("angle");
        let moment: Vec<[f64; 3]> = (0..n).map(|i| [0.5 * i as f64, -2.0, 40.0]).collect();
        c.add_point("LKneeMoment", PointKind::Moment, &moment)
            .expect("moment");
        let force: Vec<[f64; 3]> = (0..n).map(|i| [1.0, 2.0, 700.0 + i as f64]).collect();
        c.add_point("LKneeForce", PointKind::Force, &force)
            .expect("force");
        let power: Vec<[f64; 3]> = (0..n).map(|i| [0.0, 0.0, 0.25 * i as f64]).collect();
        c.add_point("LKneePower", PointKind::Power, &power)
            .expect("power");
    }
    if channels > 0 {
        let labels: Vec<String> = (0..channels).map(|c| format!("A{c}")).collect();
        let units = vec!["V".to_string(); channels];
        let raw = |j: usize, ch: usize| ((j * 7 + ch * 13) % 2001) as f64 - 1000.0;
        let values: Vec<f64> = (0..n * spf * channels)
            .map(|x| raw(x / channels, x % channels))
            .collect();
        c.set_analogs(spf, &labels, &units, values)
            .expect("analogs");
        // Offsets and scales: value = (raw - offset) * scale.
        let scales: Vec<f32> = (0..channels).map(|c| 0.5 + 0.25 * c as f32).collect();
        let offsets: Vec<i16> = (0..channels).map(|c| (c as i16) * 3 - 2).collect();
        let g = c.parameters.group_mut("ANALOG");
        g.set(Parameter::new(
            "SCALE",
            vec![channels],
            ParameterData::Float(scales.clone()),
        ));
        g.set(Parameter::new(
            "OFFSET",
            vec![channels],
            ParameterData::Int16(offsets.clone()),
        ));
        c.analog_scales = scales.iter().map(|&s| f64::from(s)).collect();
        c.analog_offsets = offsets.iter().map(|&o| f64::from(o)).collect();
        // The raw counts stay whole numbers: raw = value / scale + offset.
        for (x, v) in c.analogs.iter_mut().enumerate() {
            let ch = x % channels;
            let raw = raw(x / channels, ch) + c.analog_offsets[ch];
            *v = (raw - c.analog_offsets[ch]) * c.analog_scales[ch];
        }
    }
    if n > 0 {
        c.events = vec![
            Event {
                context: "Left".into(),
                label: "Foot Strike".into(),
                description: "heel contact".into(),
                time: 0.5,
                frame: 51,
            },
            Event {
                context: "Right".into(),
                label: "Foot Off".into(),
                description: String::new(),
                time: 0.25,
                frame: 26,
            },
        ];
    }
    c
}

/// The largest difference between two slices of points (NaN equal to NaN; NaN against a
/// number is infinite).
pub fn max_diff(a: &[[f64; 3]], b: &[[f64; 3]]) -> f64 {
    assert_eq!(a.len(), b.len(), "lengths differ");
    a.iter()
        .flatten()
        .zip(b.iter().flatten())
        .map(|(x, y)| {
            if x.is_nan() && y.is_nan() {
                0.0
            } else if x.is_nan() || y.is_nan() {
                f64::INFINITY
            } else {
                (x - y).abs()
            }
        })
        .fold(0.0, f64::max)
}

/// Bit-for-bit equality of two float slices (NaN payloads aside: NaN equals NaN).
pub fn same_bits(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(x, y)| x.to_bits() == y.to_bits() || x.is_nan() && y.is_nan())
}

/// The points as a flat slice.
pub fn flat(p: &[[f64; 3]]) -> Vec<f64> {
    p.iter().flatten().copied().collect()
}
