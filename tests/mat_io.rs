//! MAT-file input/output: the toolbox's datasets load as they are, match the flat reference
//! copies of the inputs exactly, survive a save/load round trip bit for bit, and every kind
//! of bad file gives the right error, naming the file, without a panic.

mod common;

use std::path::{Path, PathBuf};

use kid3d::mat::{
    MatArray, MatError, MatValue, load_trial, load_trial_dir, read_arrays, read_value, read_values,
    save_trial, save_trial_dir, write_arrays, write_values, write_values_uncompressed,
};
use kid3d::{InertialParameters, Markers, NaturalCoordinates, Segment, Trial};
use nalgebra::{Matrix3, Vector3};
use proptest::prelude::*;

/// A scratch directory removed when dropped.
struct Scratch(PathBuf);

impl Scratch {
    fn new(tag: &str) -> Self {
        Self(common::temp_dir(tag))
    }
    fn path(&self, name: &str) -> PathBuf {
        self.0.join(name)
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

// ---------------------------------------------------------------------------------------
// The toolbox's datasets.

fn marker_counts(t: &Trial) -> Vec<usize> {
    t.segments.iter().map(|s| s.markers.n_markers).collect()
}

#[test]
fn gait_loads() {
    let Some(t) = common::gait_trial() else {
        return;
    };
    assert_eq!(t.n_frames(), 131);
    assert_eq!(t.segments.len(), 5);
    assert_eq!(marker_counts(&t), [0, 3, 4, 3, 4]);
    assert!(t.segments[0].inertial.is_none());
    assert!(t.segments[1..].iter().all(|s| s.inertial.is_some()));
    assert!(t.segments.iter().all(|s| s.q.len() == 131));
    assert_eq!(t.grf_moment.len(), 131);
    // The plate's u and w are zero; the foot's u is a unit vector.
    assert_eq!(t.segments[0].q[0].u, Vector3::zeros());
    assert!((t.segments[1].q[0].u.norm() - 1.0).abs() < 1e-6);
}

#[test]
fn wheelchair_loads_with_nan_wheel() {
    let Some(t) = common::wheelchair_trial() else {
        return;
    };
    assert_eq!(t.n_frames(), 79);
    assert_eq!(marker_counts(&t), [0, 2, 2, 3, 4]);
    assert!(t.segments[0].inertial.is_none());
    assert!(t.segments[1..].iter().all(|s| s.inertial.is_some()));
    assert!(
        t.segments[0]
            .q
            .iter()
            .all(|q| q.rd.iter().all(|x| x.is_nan()))
    );
    assert!(t.segments[1].q.iter().all(|q| q.is_finite()));
}

/// Equal dimensions and values, NaN equal to NaN.
fn exactly_equal(got: &MatArray, want: &MatArray) -> bool {
    got.dims == want.dims
        && got
            .data
            .iter()
            .zip(&want.data)
            .all(|(a, b)| a == b || a.is_nan() && b.is_nan())
}

/// The loaded trial's version of one `<dataset>__input__...` array.
fn input_array(t: &Trial, key: &str) -> Option<MatArray> {
    let mut parts = key.split("__").skip(2);
    let (what, field) = (parts.next()?, parts.next());
    if what == "n" {
        return Some(MatArray::scalar(t.n_frames() as f64));
    }
    if let Some(i) = what.strip_prefix("Segment") {
        let s = &t.segments[i.parse::<usize>().ok()? - 1];
        let p = s.inertial.as_ref();
        return Some(match field? {
            "Q" => MatArray::from_coordinates(&s.q),
            "m" => MatArray::scalar(p?.mass),
            "rCs" => MatArray::from_matrix(&p?.com),
            "Is" => MatArray::from_matrix(&p?.inertia),
            "rM" => {
                let data = s.markers.positions.iter().flat_map(|v| v.iter().copied());
                MatArray::new(vec![3, s.markers.n_markers, t.n_frames()], data.collect())
            }
            _ => return None,
        });
    }
    if what == "Joint1" {
        return Some(match field? {
            "F" => MatArray::from_vectors3(&t.grf_force),
            "M" => MatArray::from_vectors3(&t.grf_moment),
            _ => return None,
        });
    }
    None
}

fn check_inputs(dataset: &str, trial: Option<Trial>) {
    let (Some(refs), Some(t)) = (common::reference(&format!("{dataset}_input")), trial) else {
        return;
    };
    let mut compared = 0;
    let mut check = common::Checker::new(0.0);
    for (key, want) in &refs {
        if key.ends_with("__f") || key.ends_with("__fc") {
            continue; // sampling and cut-off frequencies: not part of the trial
        }
        match input_array(&t, key) {
            Some(got) if exactly_equal(&got, want) => compared += 1,
            Some(got) => check.fail(format!(
                "{key}: differs (dimensions {:?} against {:?})",
                got.dims, want.dims
            )),
            None => check.fail(format!("{key}: not found in the loaded trial")),
        }
    }
    check.finish();
    // 5 Q + 4 x (m, rCs, Is, rM) + F, M + n
    assert_eq!(compared, 5 + 16 + 2 + 1, "{dataset}: arrays compared");
}

#[test]
fn gait_matches_flat_reference_inputs_exactly() {
    check_inputs("gait", common::gait_trial());
}

#[test]
fn wheelchair_matches_flat_reference_inputs_exactly() {
    check_inputs("wheelchair", common::wheelchair_trial());
}

#[test]
fn reference_arrays_read_uncompressed_v6() {
    let Some(refs) = common::reference("gait_ESF") else {
        return;
    };
    let t = refs["gait__ESF__Segment2__T"]
        .to_matrices4()
        .expect("4x4xn");
    assert_eq!(t.len(), 131);
    assert_eq!(t[0][(3, 3)], 1.0);
    assert!(refs.values().all(|a| !a.dims.is_empty()));
}

fn round_trip(trial: &Trial, tag: &str) {
    let dir = Scratch::new(tag);
    save_trial_dir(trial, &dir.0).unwrap();
    let back = load_trial_dir(&dir.0).unwrap();
    if let Err(e) = common::trials_bit_equal(trial, &back) {
        panic!("{tag}: round trip: {e}");
    }
}

#[test]
fn gait_round_trip_is_bit_exact() {
    if let Some(t) = common::gait_trial() {
        round_trip(&t, "gait-rt");
    }
}

#[test]
fn wheelchair_round_trip_is_bit_exact() {
    if let Some(t) = common::wheelchair_trial() {
        round_trip(&t, "wheelchair-rt");
    }
}

#[test]
fn saved_format_is_the_toolbox_format() {
    let dir = Scratch::new("format");
    save_trial_dir(&small_trial(4), &dir.0).unwrap();
    let seg = read_value(dir.path("Segment.mat"), "Segment").unwrap();
    let MatValue::Struct {
        dims,
        fields,
        elements,
    } = &seg
    else {
        panic!("Segment is not a struct: {seg:?}");
    };
    assert_eq!(dims, &[1, 3]);
    assert_eq!(fields, &["Q", "m", "rCs", "Is", "rM"]);
    assert_eq!(elements.len(), 3);
    let dims_of = |i: usize, f: &str| seg.field(i, f).unwrap().as_array().unwrap().dims.clone();
    assert_eq!(dims_of(0, "Q"), [12, 1, 4]);
    for f in ["m", "rCs", "Is", "rM"] {
        assert_eq!(dims_of(0, f), [0, 0], "Segment(1).{f}");
    }
    assert_eq!(dims_of(1, "m"), [1, 1]);
    assert_eq!(dims_of(1, "rCs"), [3, 1]);
    assert_eq!(dims_of(1, "Is"), [3, 3]);
    assert_eq!(dims_of(1, "rM"), [3, 2, 4]);
    let joint = read_values(dir.path("Joint.mat")).unwrap();
    let j = &joint["Joint"];
    assert_eq!(j.field(0, "F").unwrap().as_array().unwrap().dims, [3, 1, 4]);
    assert_eq!(j.field(0, "M").unwrap().as_array().unwrap().dims, [3, 1, 4]);
}

// ---------------------------------------------------------------------------------------
// Plain arrays.

#[test]
fn arrays_round_trip_and_convert() {
    let dir = Scratch::new("arrays");
    let v: Vec<Vector3<f64>> = (0..5)
        .map(|k| Vector3::new(k as f64, -0.5, f64::NAN))
        .collect();
    let r: Vec<Matrix3<f64>> = (0..5)
        .map(|k| Matrix3::from_fn(|i, j| (i + 3 * j + 9 * k) as f64))
        .collect();
    let va = MatArray::from_vectors3(&v);
    let ra = MatArray::from_matrices3(&r);
    let one = MatArray::from_vectors3(&v[..1]);
    assert_eq!(va.dims, [3, 1, 5]);
    assert_eq!(
        one.dims,
        [3, 1],
        "trailing singleton dropped as MATLAB does"
    );
    let empty = MatArray::new(vec![0, 0], vec![]);
    let path = dir.path("a.mat");
    write_arrays(
        &path,
        &[("v", &va), ("R", &ra), ("one", &one), ("e", &empty)],
    )
    .unwrap();
    let back = read_arrays(&path).unwrap();
    assert_eq!(back.len(), 4);
    assert!(back["v"].bits_eq(&va));
    assert!(back["R"].bits_eq(&ra));
    assert!(back["e"].bits_eq(&empty));
    let v2 = back["v"].to_vectors3().unwrap();
    assert!(v2.iter().zip(&v).all(|(a, b)| a.x == b.x && a.z.is_nan()));
    assert_eq!(back["R"].to_matrices3().unwrap(), r);
    assert_eq!(back["one"].to_vectors3().unwrap().len(), 1);
    // Element (r, c, k) of R at r + 3 (c + 3 k): R[2](1, 2) = 1 + 6 + 18.
    assert_eq!(back["R"].data[1 + 3 * (2 + 3 * 2)], 25.0);
    assert!(back["R"].to_matrices4().is_none());
    assert!(back["R"].to_coordinates().is_none());
}

#[test]
fn array_conversions_accept_matlab_shapes() {
    let a = |dims: Vec<usize>| {
        let n = dims.iter().product();
        MatArray::new(dims, (0..n).map(|x| x as f64).collect())
    };
    assert_eq!(a(vec![1, 3, 7]).to_vectors3().unwrap().len(), 7);
    assert_eq!(
        a(vec![3, 7]).to_vectors3().unwrap()[1],
        Vector3::new(3.0, 4.0, 5.0)
    );
    assert_eq!(a(vec![4, 1, 2]).to_vec4().unwrap().len(), 2);
    assert_eq!(a(vec![4, 4, 3]).to_matrices4().unwrap().len(), 3);
    assert_eq!(a(vec![4, 4]).to_matrices4().unwrap().len(), 1);
    assert_eq!(a(vec![12, 1, 2]).to_coordinates().unwrap()[1].w.z, 23.0);
    assert_eq!(a(vec![12, 2]).to_coordinates().unwrap().len(), 2);
    assert_eq!(a(vec![1, 1, 5]).to_scalars().unwrap().len(), 5);
    assert_eq!(a(vec![1, 1]).to_scalar(), Some(0.0));
    assert!(a(vec![3, 3, 2]).to_vectors3().is_none());
    assert!(a(vec![2, 3]).to_matrices3().is_none());
    assert!(MatArray::try_new(vec![2, 2], vec![0.0; 3]).is_none());
    assert_eq!(MatArray::new(vec![3, 1, 1], vec![0.0; 3]).dims, [3, 1]);
}

#[test]
fn invalid_names_and_data_are_refused_on_write() {
    let dir = Scratch::new("invalid");
    let path = dir.path("x.mat");
    let bad = MatArray {
        dims: vec![2, 2],
        data: vec![0.0; 3],
    };
    let err = write_arrays(&path, &[("x", &bad)]).unwrap_err();
    assert!(matches!(err, MatError::Invalid { .. }), "{err}");
    let ok = MatArray::scalar(1.0);
    for name in ["1x", "a b", "", "_x"] {
        let err = write_arrays(&path, &[(name, &ok)]).unwrap_err();
        assert!(matches!(err, MatError::Invalid { .. }), "{name}: {err}");
        assert!(err.to_string().contains("x.mat"));
    }
}

// ---------------------------------------------------------------------------------------
// Round trip of random trials.

fn small_trial(n: usize) -> Trial {
    let q = |s: usize| {
        (0..n)
            .map(|k| {
                NaturalCoordinates::from_array(std::array::from_fn(|c| (c + 12 * k + s) as f64))
            })
            .collect::<Vec<_>>()
    };
    let inertial = Some(InertialParameters {
        mass: 2.5,
        com: Vector3::new(0.1, -0.2, 0.0),
        inertia: Matrix3::from_diagonal(&Vector3::new(0.01, 0.02, 0.03)),
    });
    let markers = |m: usize| Markers {
        n_markers: m,
        positions: (0..n * m)
            .map(|i| Vector3::new(i as f64, 0.5, -1.0))
            .collect(),
    };
    let segments = vec![
        Segment {
            q: q(0),
            inertial: None,
            markers: Markers::empty(),
        },
        Segment {
            q: q(1),
            inertial,
            markers: markers(2),
        },
        Segment {
            q: q(2),
            inertial,
            markers: markers(3),
        },
    ];
    let f = (0..n).map(|k| Vector3::new(k as f64, 700.0, 1.0)).collect();
    let m = (0..n).map(|k| Vector3::new(0.0, k as f64, 0.25)).collect();
    Trial::new(segments, f, m).unwrap()
}

fn arb_f64s(len: usize) -> impl Strategy<Value = Vec<f64>> {
    proptest::collection::vec(proptest::num::f64::ANY, len)
}

fn arb_segment(n: usize) -> impl Strategy<Value = Segment> {
    (0usize..4, any::<bool>()).prop_flat_map(move |(m, has_inertial)| {
        (
            arb_f64s(12 * n),
            arb_f64s(if has_inertial { 13 } else { 0 }),
            arb_f64s(3 * m * n),
        )
            .prop_map(move |(q, p, rm)| Segment {
                q: q.chunks_exact(12)
                    .map(NaturalCoordinates::from_slice)
                    .collect(),
                inertial: has_inertial.then(|| InertialParameters {
                    mass: p[0],
                    com: Vector3::from_column_slice(&p[1..4]),
                    inertia: Matrix3::from_column_slice(&p[4..13]),
                }),
                markers: if m == 0 {
                    Markers::empty()
                } else {
                    Markers {
                        n_markers: m,
                        positions: rm.chunks_exact(3).map(Vector3::from_column_slice).collect(),
                    }
                },
            })
    })
}

fn arb_trial() -> impl Strategy<Value = Trial> {
    (1usize..5, 0usize..5).prop_flat_map(|(n_segments, n)| {
        (
            proptest::collection::vec(arb_segment(n), n_segments),
            arb_f64s(3 * n),
            arb_f64s(3 * n),
        )
            .prop_map(|(segments, f, m)| {
                let v = |x: Vec<f64>| x.chunks_exact(3).map(Vector3::from_column_slice).collect();
                Trial::new(segments, v(f), v(m)).unwrap()
            })
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 16, ..ProptestConfig::default() })]

    #[test]
    fn random_trials_round_trip_bit_exact(trial in arb_trial()) {
        let dir = Scratch::new("prop");
        save_trial_dir(&trial, &dir.0).unwrap();
        let back = load_trial_dir(&dir.0).unwrap();
        prop_assert!(common::trials_bit_equal(&trial, &back).is_ok(),
            "{:?}", common::trials_bit_equal(&trial, &back));
    }
}

// ---------------------------------------------------------------------------------------
// Bad files.

/// Asserts that `err` is of the expected variant (checked by `ok`) and that its message
/// names `file`.
#[track_caller]
fn expect_err(err: MatError, file: &Path, what: &str, ok: impl Fn(&MatError) -> bool) {
    let msg = err.to_string();
    assert!(ok(&err), "{what}: wrong error: {msg} ({err:?})");
    let name = file.file_name().unwrap().to_string_lossy();
    assert!(
        msg.contains(name.as_ref()),
        "{what}: message does not name {name}: {msg}"
    );
}

/// A saved small trial, its Segment and Joint values, and a scratch directory.
struct Fixture {
    dir: Scratch,
    segment: MatValue,
    joint: MatValue,
}

impl Fixture {
    fn new(tag: &str) -> Self {
        let dir = Scratch::new(tag);
        save_trial_dir(&small_trial(4), &dir.0).unwrap();
        let segment = read_value(dir.path("Segment.mat"), "Segment").unwrap();
        let joint = read_value(dir.path("Joint.mat"), "Joint").unwrap();
        Self {
            dir,
            segment,
            joint,
        }
    }

    fn seg(&self) -> PathBuf {
        self.dir.path("Segment.mat")
    }

    fn joint(&self) -> PathBuf {
        self.dir.path("Joint.mat")
    }

    /// Writes `value` as `Segment` into `name` and loads it with the good Joint file.
    fn load_segment(&self, name: &str, value: &MatValue) -> (PathBuf, MatError) {
        let p = self.dir.path(name);
        write_values(&p, &[("Segment", value)]).unwrap();
        (p.clone(), load_trial(&p, self.joint()).unwrap_err())
    }

    /// Writes `value` as `Joint` into `name` and loads it with the good Segment file.
    fn load_joint(&self, name: &str, value: &MatValue) -> (PathBuf, MatError) {
        let p = self.dir.path(name);
        write_values(&p, &[("Joint", value)]).unwrap();
        (p.clone(), load_trial(self.seg(), &p).unwrap_err())
    }
}

/// Sets field `field` of struct element `index` to `value`.
fn with_field(v: &MatValue, index: usize, field: &str, value: MatValue) -> MatValue {
    let mut v = v.clone();
    if let MatValue::Struct {
        fields, elements, ..
    } = &mut v
    {
        let j = fields.iter().position(|f| f == field).unwrap();
        elements[index][j] = value;
    }
    v
}

/// Removes field `field`.
fn without_field(v: &MatValue, field: &str) -> MatValue {
    let mut v = v.clone();
    if let MatValue::Struct {
        fields, elements, ..
    } = &mut v
    {
        let j = fields.iter().position(|f| f == field).unwrap();
        fields.remove(j);
        for e in elements.iter_mut() {
            e.remove(j);
        }
    }
    v
}

fn zeros(dims: &[usize]) -> MatValue {
    MatValue::Array(MatArray::new(
        dims.to_vec(),
        vec![0.0; dims.iter().product()],
    ))
}

/// Deterministic pseudo-random bytes (the project's generator, one byte per draw).
fn noise(len: usize, seed: u64) -> Vec<u8> {
    let mut rng = kid3d::synth::rng::SplitMix64::new(seed);
    (0..len).map(|_| (rng.next_u64() >> 56) as u8).collect()
}

fn not_mat(e: &MatError) -> bool {
    matches!(e, MatError::NotMat { .. })
}

#[test]
fn unreadable_files_are_not_mat() {
    let fx = Fixture::new("notmat");
    let good = std::fs::read(fx.seg()).unwrap();
    let header = good[..128].to_vec();
    let mut cases: Vec<(&str, Vec<u8>)> = vec![
        ("empty.mat", Vec::new()),
        (
            "text.mat",
            b"Segment = struct('Q', zeros(12, 1, 4));\n".repeat(20),
        ),
        ("random.mat", noise(4096, 0x9e37_79b9_7f4a_7c15)),
        ("short.mat", good[..60].to_vec()),
        (
            "header_only_garbage.mat",
            [header.clone(), noise(300, 7)].concat(),
        ),
        ("truncated_tag.mat", good[..132].to_vec()),
        ("truncated_half.mat", good[..good.len() / 2].to_vec()),
        ("truncated_last_byte.mat", good[..good.len() - 1].to_vec()),
    ];
    let mut v73 = good.clone();
    v73[124..126].copy_from_slice(&0x0200u16.to_le_bytes());
    cases.push(("v73.mat", v73));
    let mut endian = good.clone();
    endian[126..128].copy_from_slice(b"XX");
    cases.push(("endian.mat", endian));
    let mut corrupt = good.clone();
    let mid = 128 + 8 + (good.len() - 136) / 2;
    for b in &mut corrupt[mid..mid + 16] {
        *b ^= 0x5a;
    }
    cases.push(("corrupt_zlib.mat", corrupt));
    for (name, bytes) in cases {
        let p = fx.dir.path(name);
        std::fs::write(&p, bytes).unwrap();
        let err = load_trial(&p, fx.joint()).unwrap_err();
        expect_err(err, &p, name, not_mat);
        let err = read_arrays(&p).unwrap_err();
        expect_err(err, &p, name, not_mat);
    }
    let err = load_trial(fx.seg(), fx.dir.path("v73.mat")).unwrap_err();
    assert!(err.to_string().contains("7.3"), "{err}");
}

#[test]
fn missing_file_is_io() {
    let fx = Fixture::new("io");
    let p = fx.dir.path("nonexistent.mat");
    expect_err(
        load_trial(&p, fx.joint()).unwrap_err(),
        &p,
        "missing",
        |e| matches!(e, MatError::Io { .. }),
    );
    let err = load_trial_dir(fx.dir.path("nowhere")).unwrap_err();
    assert!(matches!(err, MatError::Io { .. }), "{err}");
}

#[test]
fn wrong_variables_are_reported() {
    let fx = Fixture::new("vars");
    let p = fx.dir.path("other.mat");
    write_values(&p, &[("Foo", &zeros(&[1, 1]))]).unwrap();
    expect_err(
        load_trial(&p, fx.joint()).unwrap_err(),
        &p,
        "missing variable",
        |e| matches!(e, MatError::MissingVariable { name, .. } if name == "Segment"),
    );
    expect_err(
        load_trial(fx.seg(), &p).unwrap_err(),
        &p,
        "missing Joint",
        |e| matches!(e, MatError::MissingVariable { name, .. } if name == "Joint"),
    );
    let (p, err) = fx.load_segment("double.mat", &zeros(&[12, 1, 4]));
    expect_err(err, &p, "not a struct", |e| {
        matches!(e, MatError::Type { .. })
    });
}

#[test]
fn missing_fields_are_reported() {
    let fx = Fixture::new("fields");
    let (p, err) = fx.load_segment("no_rcs.mat", &without_field(&fx.segment, "rCs"));
    assert!(err.to_string().contains("Segment(1)"), "{err}");
    expect_err(err, &p, "no rCs", |e| {
        matches!(e, MatError::MissingField { variable, index: 0, field, .. }
            if variable == "Segment" && field == "rCs")
    });
    let (p, err) = fx.load_joint("no_m.mat", &without_field(&fx.joint, "M"));
    expect_err(
        err,
        &p,
        "no M",
        |e| matches!(e, MatError::MissingField { field, .. } if field == "M"),
    );
}

#[test]
fn wrong_shapes_are_reported() {
    let fx = Fixture::new("shapes");
    let shape = |field: &'static str| move |e: &MatError| matches!(e, MatError::Shape { field: f, .. } if f == field);
    let (p, err) = fx.load_segment(
        "q11.mat",
        &with_field(&fx.segment, 1, "Q", zeros(&[11, 1, 4])),
    );
    assert!(err.to_string().contains("11x1x4"), "{err}");
    expect_err(err, &p, "Q 11x1x4", shape("Segment(2).Q"));
    let (p, err) = fx.load_segment("is.mat", &with_field(&fx.segment, 2, "Is", zeros(&[3, 1])));
    expect_err(err, &p, "Is 3x1", shape("Segment(3).Is"));
    let (p, err) = fx.load_segment(
        "rm.mat",
        &with_field(&fx.segment, 1, "rM", zeros(&[2, 2, 4])),
    );
    expect_err(err, &p, "rM 2x2x4", shape("Segment(2).rM"));
    let partial = with_field(&fx.segment, 1, "m", zeros(&[0, 0]));
    let (p, err) = fx.load_segment("partial.mat", &partial);
    assert!(
        err.to_string().contains("all empty or all present"),
        "{err}"
    );
    expect_err(err, &p, "partial inertial", shape("Segment(2).m"));
    let (p, err) = fx.load_joint("f.mat", &with_field(&fx.joint, 0, "F", zeros(&[4, 1, 4])));
    expect_err(err, &p, "F 4x1x4", shape("Joint(1).F"));
    let empty = MatValue::Struct {
        dims: vec![0, 0],
        fields: vec!["Q".into()],
        elements: vec![],
    };
    let (p, err) = fx.load_segment("empty_struct.mat", &empty);
    expect_err(err, &p, "empty Segment", shape("Segment"));
}

#[test]
fn mismatched_frame_counts_are_reported() {
    let fx = Fixture::new("frames");
    let frames = |field: &'static str, want: usize, n: usize| {
        move |e: &MatError| {
            matches!(e, MatError::FrameCount { field: f, expected, got, .. }
                if f == field && *expected == want && *got == n)
        }
    };
    let (p, err) = fx.load_segment(
        "q5.mat",
        &with_field(&fx.segment, 2, "Q", zeros(&[12, 1, 5])),
    );
    expect_err(err, &p, "Q frames", frames("Segment(3).Q", 4, 5));
    let (p, err) = fx.load_segment(
        "rm3.mat",
        &with_field(&fx.segment, 1, "rM", zeros(&[3, 2, 3])),
    );
    expect_err(err, &p, "rM frames", frames("Segment(2).rM", 4, 3));
    let (p, err) = fx.load_joint("m6.mat", &with_field(&fx.joint, 0, "M", zeros(&[3, 1, 6])));
    expect_err(err, &p, "Joint frames", frames("Joint(1).M", 4, 6));
}

#[test]
fn other_toolbox_shapes_are_accepted() {
    // Q as a 2-D 12xn array; extra fields ignored; fields in another order; Joint(1..4).
    let fx = Fixture::new("lenient");
    let trial = small_trial(4);
    let MatValue::Struct {
        dims,
        mut fields,
        mut elements,
    } = fx.segment.clone()
    else {
        unreachable!()
    };
    fields.reverse();
    fields.push("Omega".into());
    for (i, e) in elements.iter_mut().enumerate() {
        e.reverse();
        e.push(zeros(&[3, 1, 4]));
        let q = MatArray::from_coordinates(&trial.segments[i].q);
        let j = fields.iter().position(|f| f == "Q").unwrap();
        e[j] = MatValue::Array(MatArray::new(vec![12, 4], q.data));
    }
    let seg = MatValue::Struct {
        dims,
        fields,
        elements,
    };
    let MatValue::Struct {
        fields: jf,
        elements: je,
        ..
    } = fx.joint.clone()
    else {
        unreachable!()
    };
    let mut je4 = je.clone();
    je4.extend((0..3).map(|_| vec![zeros(&[3, 1, 4]), zeros(&[3, 1, 4])]));
    let joint = MatValue::Struct {
        dims: vec![1, 4],
        fields: jf,
        elements: je4,
    };
    let (sp, jp) = (fx.dir.path("S.mat"), fx.dir.path("J.mat"));
    write_values_uncompressed(&sp, &[("Segment", &seg)]).unwrap();
    write_values(&jp, &[("x", &zeros(&[2, 2])), ("Joint", &joint)]).unwrap();
    let back = load_trial(&sp, &jp).unwrap();
    common::trials_bit_equal(&trial, &back).unwrap();
}

#[test]
fn no_input_corruption_panics() {
    // Every truncation and many byte corruptions of a compressed and an uncompressed file:
    // an error or a trial, never a panic.
    let fx = Fixture::new("fuzz");
    let plain = fx.dir.path("plain.mat");
    write_values_uncompressed(&plain, &[("Segment", &fx.segment)]).unwrap();
    let p = fx.dir.path("fuzz.mat");
    for source in [fx.seg(), plain] {
        let good = std::fs::read(&source).unwrap();
        let step = (good.len() / 300).max(1);
        for len in (0..good.len()).step_by(step) {
            std::fs::write(&p, &good[..len]).unwrap();
            assert!(load_trial(&p, fx.joint()).is_err(), "truncated at {len}");
        }
        let flips = noise(2 * 400, 42);
        for k in 0..400 {
            let mut bad = good.clone();
            let at = 128
                + (usize::from(flips[2 * k]) << 8 | usize::from(flips[2 * k + 1]))
                    % (good.len() - 128);
            bad[at] ^= 1 << (k % 8);
            std::fs::write(&p, &bad).unwrap();
            let _ = load_trial(&p, fx.joint());
            let _ = read_values(&p);
        }
    }
}

#[test]
fn save_refuses_inconsistent_trials() {
    let dir = Scratch::new("save-bad");
    let mut t = small_trial(3);
    t.segments[1].q.pop();
    let err = save_trial(&t, dir.path("S.mat"), dir.path("J.mat")).unwrap_err();
    expect_err(
        err,
        &dir.path("S.mat"),
        "short Q",
        |e| matches!(e, MatError::FrameCount { field, .. } if field == "Segment(2).Q"),
    );
    let err = save_trial(
        &small_trial(2),
        dir.path("S.mat"),
        dir.path("no/such/J.mat"),
    );
    assert!(matches!(err, Err(MatError::Io { .. })), "{err:?}");
}

/// A hand-built big-endian MAT 5 file: `x` = [1.5; -2] (double) and `s`, a 1x1 struct with
/// field `F` = int16 [7 8 9] and field `e` = [], names in the small element format.
fn big_endian_file() -> Vec<u8> {
    fn tag(out: &mut Vec<u8>, ty: u32, data: &[u8]) {
        out.extend_from_slice(&ty.to_be_bytes());
        out.extend_from_slice(&(data.len() as u32).to_be_bytes());
        out.extend_from_slice(data);
        out.resize(out.len().next_multiple_of(8), 0);
    }
    fn small(out: &mut Vec<u8>, ty: u32, data: &[u8]) {
        out.extend_from_slice(&(((data.len() as u32) << 16) | ty).to_be_bytes());
        let mut d = data.to_vec();
        d.resize(4, 0);
        out.extend_from_slice(&d);
    }
    fn i32s(v: &[i32]) -> Vec<u8> {
        v.iter().flat_map(|x| x.to_be_bytes()).collect()
    }
    fn matrix(body: Vec<u8>) -> Vec<u8> {
        let mut m = Vec::new();
        tag(&mut m, 14, &body);
        m
    }
    let flags = |class: u32| [class.to_be_bytes(), 0u32.to_be_bytes()].concat();
    let mut x = Vec::new();
    tag(&mut x, 6, &flags(6));
    tag(&mut x, 5, &i32s(&[2, 1]));
    small(&mut x, 1, b"x");
    let vals: Vec<u8> = [1.5f64, -2.0]
        .iter()
        .flat_map(|v| v.to_be_bytes())
        .collect();
    tag(&mut x, 9, &vals);
    let mut f = Vec::new();
    tag(&mut f, 6, &flags(10));
    tag(&mut f, 5, &i32s(&[1, 3]));
    tag(&mut f, 1, b"");
    let vals: Vec<u8> = [7i16, 8, 9].iter().flat_map(|v| v.to_be_bytes()).collect();
    tag(&mut f, 3, &vals);
    let mut e = Vec::new();
    tag(&mut e, 6, &flags(6));
    tag(&mut e, 5, &i32s(&[0, 0]));
    tag(&mut e, 1, b"");
    tag(&mut e, 9, b"");
    let mut s = Vec::new();
    tag(&mut s, 6, &flags(2));
    tag(&mut s, 5, &i32s(&[1, 1]));
    small(&mut s, 1, b"s");
    small(&mut s, 5, &2i32.to_be_bytes());
    small(&mut s, 1, b"F\0e\0");
    s.extend(matrix(f));
    s.extend(matrix(e));
    let mut file = b"MATLAB 5.0 MAT-file, big-endian, hand-built".to_vec();
    file.resize(116, b' ');
    file.resize(124, 0);
    file.extend_from_slice(&0x0100u16.to_be_bytes());
    file.extend_from_slice(b"MI");
    file.extend(matrix(x));
    file.extend(matrix(s));
    file
}

#[test]
fn big_endian_and_small_format_files_are_read() {
    let dir = Scratch::new("be");
    let p = dir.path("be.mat");
    std::fs::write(&p, big_endian_file()).unwrap();
    let arrays = read_arrays(&p).unwrap();
    assert_eq!(arrays.len(), 1, "the struct is not a plain array");
    assert!(arrays["x"].bits_eq(&MatArray::new(vec![2, 1], vec![1.5, -2.0])));
    let s = read_value(&p, "s").unwrap();
    let f = s.field(0, "F").and_then(MatValue::as_array).unwrap();
    assert!(f.bits_eq(&MatArray::new(vec![1, 3], vec![7.0, 8.0, 9.0])));
    let e = s.field(0, "e").and_then(MatValue::as_array).unwrap();
    assert_eq!(e.dims, [0, 0]);
}

#[test]
fn headers_of_other_writers_are_accepted() {
    // scipy writes "MATLAB 5.0 MAT-file Platform: ..." (no comma), Octave pads the
    // subsystem offset with spaces.
    let dir = Scratch::new("headers");
    let p = dir.path("h.mat");
    write_arrays(&p, &[("a", &MatArray::scalar(3.0))]).unwrap();
    let mut bytes = std::fs::read(&p).unwrap();
    let text = b"MATLAB 5.0 MAT-file Platform: posix, Created on: Sun Dec 13 12:30:29 2026";
    bytes[..116].fill(0);
    bytes[..text.len()].copy_from_slice(text);
    bytes[116..124].fill(b' ');
    std::fs::write(&p, &bytes).unwrap();
    assert_eq!(read_arrays(&p).unwrap()["a"].to_scalar(), Some(3.0));
}
