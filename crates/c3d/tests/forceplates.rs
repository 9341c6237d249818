//! Force platforms by construction: a known load (force, centre of pressure, free moment)
//! on a plate whose frame is turned in the laboratory is turned into each type's channels
//! (types 1 to 4, by the inverse of each type's formulas), written, read, and must come
//! back: force, moment about the surface centre, centre of pressure and free moment, at the
//! analog and the point rate; the baseline (`ZERO`) and the contact threshold are checked,
//! and on ../shared the TYPE-2 and TYPE-4 copies of c3d.org's s10 against each other.

mod support;

use kid3d_c3d::{
    C3d, Parameter, ParameterData, PlateSeries, ReadOptions, from_bytes, read_with, to_bytes,
};

type V3 = [f64; 3];

fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// The plate: surface centre C (m), axes (plate x = lab +Y, y = lab +X, z = lab −Z, the
/// usual floor plate with z down), half sizes, ORIGIN (mm, plate frame).
const C: V3 = [0.5, 0.3, 0.0];
const AXES: [V3; 3] = [[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]];
const HALF: (f64, f64) = (0.2, 0.3);
const ORIGIN_MM: V3 = [2.0, -3.0, -40.0];
const N_FRAMES: usize = 20;
const SPF: usize = 4;

fn to_plate(v: V3) -> V3 {
    [dot(AXES[0], v), dot(AXES[1], v), dot(AXES[2], v)]
}

/// The load of sample `j` (lab frame): no load in the first frames (the baseline), then
/// a stance: force (N), centre of pressure (m, on the surface), free moment about the
/// vertical (N m).
fn load(j: usize) -> (V3, V3, f64) {
    let frame = j / SPF;
    if frame < 3 {
        return ([0.0; 3], [f64::NAN; 3], 0.0);
    }
    let s = j as f64 / (N_FRAMES * SPF) as f64;
    let force = [20.0 * s - 5.0, -30.0 + 10.0 * s, -(200.0 + 600.0 * s)];
    let cop = [C[0] + 0.1 * s - 0.05, C[1] + 0.15 * (1.0 - s) - 0.07, 0.0];
    (force, cop, 1.5 * s - 0.5)
}

/// Plate channels (plate frame) of the load, per type; the moments in N mm.
fn channels(t: u8, j: usize, cal_inv: &[[f64; 6]; 6]) -> Vec<f64> {
    let (f_lab, cop, tz) = load(j);
    let f = to_plate(f_lab);
    let r = if cop[0].is_nan() {
        [0.0; 3]
    } else {
        to_plate([cop[0] - C[0], cop[1] - C[1], cop[2] - C[2]])
    };
    // Moment about the surface centre, plate frame (the free moment is about the plate's
    // z, which is lab −Z: −tz).
    let mc = add(cross(r, f), [0.0, 0.0, -tz]);
    let o = ORIGIN_MM.map(|x| x * 1e-3);
    match t {
        1 => vec![f[0], f[1], f[2], r[0] * 1e3, r[1] * 1e3, -tz * 1e3],
        2 | 4 => {
            let o_used = o;
            let mo = add(mc, cross(o_used, f)); // M_O = M_C + o × F
            let s = [f[0], f[1], f[2], mo[0] * 1e3, mo[1] * 1e3, mo[2] * 1e3];
            if t == 2 {
                s.to_vec()
            } else {
                (0..6)
                    .map(|r| (0..6).map(|c| cal_inv[r][c] * s[c]).sum())
                    .collect()
            }
        }
        _ => {
            let (a, b) = (o[0], o[1]);
            let mo = add(mc, cross([0.0, 0.0, o[2]], f));
            // Σ fz = Fz, b(fz1 + fz2 − fz3 − fz4) = Mx, a(−fz1 + fz2 + fz3 − fz4) = My,
            // fz1 − fz2 + fz3 − fz4 = 0 (the free choice).
            let (p, q) = (mo[0] / b, mo[1] / a);
            let fz1 = (f[2] + p - q) / 4.0;
            let fz2 = (f[2] + p + q) / 4.0;
            let fz3 = (f[2] - p + q) / 4.0;
            let fz4 = (f[2] - p - q) / 4.0;
            // fx12 + fx34 = Fx, fy14 = fy23 = Fy / 2, b (fx34 − fx12) = Mz.
            let d = mo[2] / b;
            vec![
                (f[0] - d) / 2.0,
                (f[0] + d) / 2.0,
                f[1] / 2.0,
                f[1] / 2.0,
                fz1,
                fz2,
                fz3,
                fz4,
            ]
        }
    }
}

/// A 6 × 6 calibration matrix and its inverse (a unit upper triangle scaled per row).
#[allow(clippy::needless_range_loop)] // matrix indices read as the formulas do
fn cal() -> ([[f64; 6]; 6], [[f64; 6]; 6]) {
    let mut m = [[0.0; 6]; 6];
    for r in 0..6 {
        m[r][r] = 2.0 + r as f64;
        if r < 5 {
            m[r][r + 1] = 0.25;
        }
    }
    // Inverse by solving m x = e_c for each column (upper triangular).
    let mut inv = [[0.0; 6]; 6];
    for c in 0..6 {
        let mut x = [0.0; 6];
        for r in (0..6).rev() {
            let mut s = if r == c { 1.0 } else { 0.0 };
            for k in r + 1..6 {
                s -= m[r][k] * x[k];
            }
            x[r] = s / m[r][r];
        }
        for r in 0..6 {
            inv[r][c] = x[r];
        }
    }
    (m, inv)
}

/// A trial with one plate of type `t`, its channels from [`load`], plus `offset` added to
/// every channel (a baseline for `ZERO` to remove).
fn plate_trial(t: u8, offset: f64) -> C3d {
    let rows = if t == 3 { 8 } else { 6 };
    let (m, inv) = cal();
    let mut c = C3d::new(100.0, N_FRAMES).unwrap();
    let labels: Vec<String> = (0..rows).map(|k| format!("FP{k}")).collect();
    let mut units = vec!["N".to_string(); rows];
    if t == 2 {
        units[3..6].iter_mut().for_each(|u| *u = "Nmm".into());
    }
    if t == 4 {
        units.iter_mut().for_each(|u| *u = "V".into());
    }
    let mut values = Vec::new();
    for j in 0..N_FRAMES * SPF {
        values.extend(channels(t, j, &inv).into_iter().map(|x| x + offset));
    }
    c.set_analogs(SPF, &labels, &units, values).unwrap();
    // Corners in mm, in the plate's quadrant order.
    let corner = |sx: f64, sy: f64| {
        add(
            C,
            add(
                AXES[0].map(|v| v * sx * HALF.0),
                AXES[1].map(|v| v * sy * HALF.1),
            ),
        )
        .map(|x| (x * 1e3) as f32)
    };
    let corners: Vec<f32> = [
        corner(1.0, 1.0),
        corner(-1.0, 1.0),
        corner(-1.0, -1.0),
        corner(1.0, -1.0),
    ]
    .iter()
    .flatten()
    .copied()
    .collect();
    let g = c.parameters.group_mut("FORCE_PLATFORM");
    g.set(Parameter::ints("USED", &[1]));
    g.set(Parameter::ints("TYPE", &[i16::from(t)]));
    g.set(Parameter::new(
        "ZERO",
        vec![2],
        ParameterData::Int16(vec![1, 3]),
    ));
    g.set(Parameter::new(
        "CORNERS",
        vec![3, 4, 1],
        ParameterData::Float(corners),
    ));
    g.set(Parameter::new(
        "ORIGIN",
        vec![3, 1],
        ParameterData::Float(ORIGIN_MM.iter().map(|&x| x as f32).collect()),
    ));
    g.set(Parameter::new(
        "CHANNEL",
        vec![rows, 1],
        ParameterData::Int16((1..=rows as i16).collect()),
    ));
    if t == 4 {
        let mut v = vec![0.0f32; 36];
        for r in 0..6 {
            for col in 0..6 {
                v[r + 6 * col] = m[r][col] as f32;
            }
        }
        g.set(Parameter::new(
            "CAL_MATRIX",
            vec![6, 6, 1],
            ParameterData::Float(v),
        ));
    }
    c
}

fn read_back(c: &C3d, options: &ReadOptions) -> C3d {
    from_bytes(&to_bytes(c).unwrap(), options).unwrap()
}

/// Largest relative difference, NaN equal to NaN.
fn rel(a: &[V3], b: &[V3], scale: f64) -> f64 {
    support::max_diff(a, b) / scale
}

#[test]
fn each_type_gives_back_the_load_it_was_built_from() {
    for t in 1..=4u8 {
        let c = read_back(&plate_trial(t, 0.0), &ReadOptions::default());
        assert_eq!(c.force_plates.len(), 1, "type {t}: {:?}", c.warnings);
        let p = &c.force_plates[0];
        assert_eq!(p.plate_type, t);
        assert!((p.centre[0] - C[0]).abs() < 1e-6 && (p.centre[1] - C[1]).abs() < 1e-6);
        for (a, b) in p.axes.iter().zip(AXES) {
            assert!(
                a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-6),
                "type {t}: axes {:?}",
                p.axes
            );
        }
        let n = N_FRAMES * SPF;
        let mut force = Vec::new();
        let mut moment = Vec::new();
        let mut cop = Vec::new();
        let mut free = Vec::new();
        for j in 0..n {
            let (f, q, tz) = load(j);
            force.push(f);
            let r = if q[0].is_nan() {
                [0.0; 3]
            } else {
                [q[0] - C[0], q[1] - C[1], 0.0]
            };
            moment.push(add(cross(r, f), [0.0, 0.0, tz]));
            let loaded = f[2].abs() >= 10.0;
            cop.push(if loaded { q } else { [f64::NAN; 3] });
            free.push(if loaded {
                [0.0, 0.0, tz]
            } else {
                [f64::NAN; 3]
            });
        }
        // Channels are stored as single floats: 1e-6 of the largest value.
        assert!(rel(&p.force, &force, 800.0) < 1e-6, "type {t}: force");
        assert!(
            rel(&p.moment, &moment, 400.0) < 1e-6,
            "type {t}: moment {}",
            rel(&p.moment, &moment, 400.0)
        );
        assert!(
            rel(&p.cop, &cop, 1.0) < 1e-6,
            "type {t}: cop {}",
            rel(&p.cop, &cop, 1.0)
        );
        assert!(
            rel(&p.free_moment, &free, 1.0) < 1e-5,
            "type {t}: free moment {}",
            rel(&p.free_moment, &free, 1.0)
        );
        // At the point rate: means of each frame's samples.
        let pr: PlateSeries = p.at_point_rate();
        assert_eq!(pr.force.len(), N_FRAMES);
        for i in 0..N_FRAMES {
            let m = (0..SPF)
                .fold([0.0; 3], |a, k| add(a, force[i * SPF + k]))
                .map(|x| x / SPF as f64);
            assert!(
                support::max_diff(&[pr.force[i]], &[m]) < 1e-3,
                "type {t}: frame {i}"
            );
        }
    }
}

#[test]
fn the_zero_baseline_is_removed_unless_turned_off() {
    for t in [2u8, 3] {
        let trial = plate_trial(t, 7.0);
        let on = read_back(&trial, &ReadOptions::default());
        let off = read_back(
            &trial,
            &ReadOptions {
                zero_baseline: false,
                ..ReadOptions::default()
            },
        );
        let clean = read_back(&plate_trial(t, 0.0), &ReadOptions::default());
        let p = &on.force_plates[0];
        assert_eq!(p.zero, Some([1, 3]));
        assert!(
            support::max_diff(&p.force, &clean.force_plates[0].force) < 1e-3,
            "type {t}"
        );
        let q = &off.force_plates[0];
        assert_eq!(q.zero, None);
        // Without the baseline each force channel keeps its 7 N: Fz is off by 7 (type 2)
        // or 28 (type 3's four sensors).
        let dz = (q.force[40][2] - p.force[40][2]).abs();
        assert!(
            (dz - if t == 2 { 7.0 } else { 28.0 }).abs() < 1e-3,
            "type {t}: {dz}"
        );
    }
}

#[test]
fn the_centre_of_pressure_is_nan_below_the_contact_threshold() {
    let trial = plate_trial(2, 0.0);
    let c = read_back(
        &trial,
        &ReadOptions {
            contact_threshold: 500.0,
            ..ReadOptions::default()
        },
    );
    let p = &c.force_plates[0];
    for (j, (f, q)) in p.force.iter().zip(&p.cop).enumerate() {
        assert_eq!(q[0].is_nan(), f[2].abs() < 500.0, "sample {j}: Fz {}", f[2]);
    }
    assert!(p.cop.iter().any(|q| q[0].is_nan()) && p.cop.iter().any(|q| !q[0].is_nan()));
}

#[test]
fn s10_type_2_and_type_4_copies_give_the_same_load() {
    // Reference: each other. The two files hold the same raw counts; TYPE-4 calibrates them
    // with a full 6 x 6 matrix (cross-talk included), TYPE-2 with one scale a channel, and
    // those scales are not the matrix's diagonal, so the two agree to the cross-talk: about
    // 2 % of the peak force and 5 % of the moment. A transposed matrix (the other reading
    // of its storage order) would put 1.7 x the Fy signal into Fx: far outside these.
    let Some(dir) = support::shared_c3d() else {
        return;
    };
    let o = ReadOptions::default();
    let a = read_with(dir.join("c3dorg_s10_TYPE-2.c3d"), &o).unwrap();
    let b = read_with(dir.join("c3dorg_s10_TYPE-4.c3d"), &o).unwrap();
    let (p, q) = (&a.force_plates[0], &b.force_plates[0]);
    assert_eq!((p.plate_type, q.plate_type), (2, 4));
    let peak = p.force.iter().map(|f| f[2].abs()).fold(0.0, f64::max);
    assert!(peak > 100.0, "a loaded plate ({peak} N)");
    let df = support::max_diff(&p.force, &q.force) / peak;
    let dm = support::max_diff(&p.moment, &q.moment) / (peak * 0.3);
    eprintln!("s10 TYPE-2 against TYPE-4: force {df:.2e}, moment {dm:.2e} of the peak");
    assert!(df < 0.03, "force differs by {df} of the peak");
    assert!(dm < 0.07, "moment differs by {dm}");
    // Centres of pressure where the plate carries a fifth of the peak or more (near the
    // threshold a centre of pressure is the ratio of two small numbers).
    let both: Vec<(V3, V3)> = p
        .cop
        .iter()
        .zip(&q.cop)
        .zip(&p.force)
        .filter(|((x, y), f)| !x[0].is_nan() && !y[0].is_nan() && f[2].abs() > 0.2 * peak)
        .map(|((x, y), _)| (*x, *y))
        .collect();
    assert!(!both.is_empty());
    let dc = both
        .iter()
        .map(|(x, y)| ((x[0] - y[0]).powi(2) + (x[1] - y[1]).powi(2)).sqrt())
        .fold(0.0, f64::max);
    eprintln!("centres of pressure within {dc:.4} m");
    // The moments' 5 % over the vertical force: about 2 cm.
    assert!(dc < 0.03, "centres of pressure differ by {dc} m");
}

#[test]
fn an_origin_with_a_positive_z_is_read_reversed_with_a_warning() {
    for t in [2u8, 3, 4] {
        let mut trial = plate_trial(t, 0.0);
        let straight = read_back(&trial, &ReadOptions::default());
        let g = trial.parameters.group_mut("FORCE_PLATFORM");
        // Type 3: only z is a vector component (x and y are the sensor offsets a and b).
        let reversed: Vec<f32> = if t == 3 {
            vec![
                ORIGIN_MM[0] as f32,
                ORIGIN_MM[1] as f32,
                -ORIGIN_MM[2] as f32,
            ]
        } else {
            ORIGIN_MM.iter().map(|&x| -x as f32).collect()
        };
        g.set(Parameter::new(
            "ORIGIN",
            vec![3, 1],
            ParameterData::Float(reversed),
        ));
        let c = read_back(&trial, &ReadOptions::default());
        assert!(
            c.warnings
                .iter()
                .any(|w| w.code == kid3d_c3d::WarningCode::PlateOrigin),
            "type {t}"
        );
        let (p, q) = (&c.force_plates[0], &straight.force_plates[0]);
        assert!(support::max_diff(&p.moment, &q.moment) < 1e-9, "type {t}");
        assert!(support::max_diff(&p.cop, &q.cop) < 1e-12, "type {t}");
    }
}
