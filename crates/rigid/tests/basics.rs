//! Round trips and identities of the rigid-body basics, with random inputs.

use approx::assert_relative_eq;
use kid3d_rigid::Compat;
use kid3d_rigid::RigidError;
use kid3d_rigid::euler::{GIMBAL_TOLERANCE, Sequence};
use kid3d_rigid::homogeneous::{from_parts, tinv};
use kid3d_rigid::quaternion::{q2r, qinv, qlog, qprod, r2q, r2q_series, vexp};
use kid3d_rigid::signal::{Butterworth, derivative, lowpass};
use kid3d_rigid::vector::{skew, unit, vnop, vnop_checked};
use nalgebra::{Matrix3, Matrix3x4, Matrix4, Rotation3, SMatrix, Unit, Vector1, Vector3, Vector4};
use proptest::prelude::*;

fn rotation() -> impl Strategy<Value = Matrix3<f64>> {
    (
        prop::array::uniform3(-1.0f64..1.0),
        -std::f64::consts::PI..std::f64::consts::PI,
    )
        .prop_filter_map("non-zero axis", |(a, angle)| {
            let axis = Unit::try_new(Vector3::from(a), 1e-3)?;
            Some(Rotation3::from_axis_angle(&axis, angle).into_inner())
        })
}

fn vec3() -> impl Strategy<Value = Vector3<f64>> {
    prop::array::uniform3(-10.0f64..10.0).prop_map(Vector3::from)
}

proptest! {
    #[test]
    fn r_to_q_to_r(r in rotation()) {
        let q = r2q(&r);
        assert_relative_eq!(q.norm(), 1.0, epsilon = 1e-14);
        assert_relative_eq!(q2r(&q), r, epsilon = 1e-13);
    }

    #[test]
    fn q2r_is_a_homomorphism(a in rotation(), b in rotation()) {
        let (p, q) = (r2q(&a), r2q(&b));
        assert_relative_eq!(q2r(&qprod(&p, &q)), a * b, epsilon = 1e-13);
        assert_relative_eq!(q2r(&qinv(&p)), a.transpose(), epsilon = 1e-13);
    }

    #[test]
    fn log_exp_round_trip(h in prop::array::uniform3(-1.5f64..1.5)) {
        let h = Vector3::from(h);
        prop_assume!(h.norm() < std::f64::consts::FRAC_PI_2 * 0.999);
        assert_relative_eq!(qlog(&vexp(&h)), h, epsilon = 1e-13);
    }

    #[test]
    fn euler_round_trips_away_from_gimbal_lock(a1 in -3.1f64..3.1, a2 in -1.5f64..1.5, a3 in -3.1f64..3.1) {
        let a = Vector3::new(a1, a2, a3);
        for s in [Sequence::MobileZXY, Sequence::MobileZYX, Sequence::MobileXZY, Sequence::FixedZYX] {
            let r = s.matrix(&a);
            let back = s.angles_checked(&r, GIMBAL_TOLERANCE).unwrap();
            assert_relative_eq!(back, a, epsilon = 1e-10);
            assert_relative_eq!(s.matrix(&back), r, epsilon = 1e-13);
        }
    }

    #[test]
    fn euler_from_any_rotation_gives_it_back(r in rotation()) {
        for s in [Sequence::MobileZXY, Sequence::MobileZYX, Sequence::MobileXZY, Sequence::FixedZYX] {
            if let Ok(a) = s.angles_checked(&r, 1e-4) {
                assert_relative_eq!(s.matrix(&a), r, epsilon = 1e-11);
            }
        }
    }

    #[test]
    fn homogeneous_inverse(r in rotation(), t in vec3()) {
        let m = from_parts(&r, &t);
        assert_relative_eq!(tinv(&m) * m, Matrix4::identity(), epsilon = 1e-12);
    }

    #[test]
    fn skew_is_the_cross_product(a in vec3(), b in vec3()) {
        assert_relative_eq!(skew(&a) * b, a.cross(&b), epsilon = 1e-12);
    }

    #[test]
    fn vnop_recovers_components(e1 in vec3(), e2 in vec3(), e3 in vec3(), c in vec3()) {
        let d = e1.cross(&e2).dot(&e3);
        prop_assume!(d.abs() > 1e-2 * e1.norm() * e2.norm() * e3.norm());
        let v = c.x * e1 + c.y * e2 + c.z * e3;
        assert_relative_eq!(vnop(&v, &e1, &e2, &e3), c, epsilon = 1e-8, max_relative = 1e-8);
    }
}

#[test]
fn gimbal_lock_is_reported() {
    for s in [
        Sequence::MobileZXY,
        Sequence::MobileZYX,
        Sequence::MobileXZY,
        Sequence::FixedZYX,
    ] {
        let r = s.matrix(&Vector3::new(0.3, std::f64::consts::FRAC_PI_2, -0.2));
        assert!(matches!(
            s.angles_checked(&r, GIMBAL_TOLERANCE),
            Err(RigidError::GimbalLock { .. })
        ));
    }
}

#[test]
fn degenerate_vectors_are_reported() {
    assert_eq!(unit(&Vector3::zeros(), 1e-12), Err(RigidError::ZeroLength));
    assert!(unit(&Vector3::new(f64::NAN, 0.0, 1.0), 1e-12).is_err());
    let (e1, e2) = (Vector3::x(), Vector3::y());
    assert!(matches!(
        vnop_checked(&Vector3::z(), &e1, &e2, &(e1 + e2), 1e-9),
        Err(RigidError::CoplanarBasis { .. })
    ));
}

/// Series through a half-turn: the sign-continuous quaternions never jump, the default ones
/// represent R in every frame, and the toolbox mode departs from R after frame 1 (defect 1).
#[test]
fn quaternion_series_continuity_and_toolbox_defect() {
    let axis = Unit::new_normalize(Vector3::new(0.2, 1.0, -0.3));
    let rs: Vec<Matrix3<f64>> = (0..200)
        .map(|i| Rotation3::from_axis_angle(&axis, -3.0 + 0.03 * i as f64).into_inner())
        .collect();
    let qs = r2q_series(&rs, Compat::Correct);
    for (k, (q, r)) in qs.iter().zip(&rs).enumerate() {
        assert_relative_eq!(q2r(q), *r, epsilon = 1e-13);
        if k > 0 {
            assert!(q.dot(&qs[k - 1]) > 0.9, "frame {k}: jump");
        }
    }
    let tb = r2q_series(&rs, Compat::Toolbox2016);
    assert_relative_eq!(tb[0], qs[0], epsilon = 1e-15);
    let worst = tb
        .iter()
        .zip(&rs)
        .map(|(q, r)| (q2r(q) - r).abs().max())
        .fold(0.0, f64::max);
    assert!(worst > 1e-2, "{worst}");
}

#[test]
fn shepperd_covers_all_four_branches() {
    // identity (trace branch) and half-turns about X, Y, Z (diagonal branches)
    for (r, q) in [
        (Matrix3::identity(), Vector4::new(1.0, 0.0, 0.0, 0.0)),
        (
            Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, -1.0)),
            Vector4::new(0.0, 1.0, 0.0, 0.0),
        ),
        (
            Matrix3::from_diagonal(&Vector3::new(-1.0, 1.0, -1.0)),
            Vector4::new(0.0, 0.0, 1.0, 0.0),
        ),
        (
            Matrix3::from_diagonal(&Vector3::new(-1.0, -1.0, 1.0)),
            Vector4::new(0.0, 0.0, 0.0, 1.0),
        ),
    ] {
        assert_relative_eq!(r2q(&r), q, epsilon = 1e-15);
    }
}

/// The Butterworth design has its analytic magnitude `1/√(1 + (tan(πf/fs)/tan(πfc/fs))^8)`.
#[test]
fn butterworth_magnitude_is_analytic() {
    let (fs, fc) = (100.0, 6.0);
    let bw = Butterworth::lowpass(fs, fc).unwrap();
    for f in [0.5, 3.0, 6.0, 12.0, 30.0] {
        let w = 2.0 * std::f64::consts::PI * f / fs;
        let eval = |c: &[f64; 5]| {
            let (mut re, mut im) = (0.0, 0.0);
            for (k, ck) in c.iter().enumerate() {
                re += ck * (k as f64 * w).cos();
                im -= ck * (k as f64 * w).sin();
            }
            (re * re + im * im).sqrt()
        };
        let h = eval(&bw.b) / eval(&bw.a);
        let ratio = (std::f64::consts::PI * f / fs).tan() / (std::f64::consts::PI * fc / fs).tan();
        assert_relative_eq!(h, 1.0 / (1.0 + ratio.powi(8)).sqrt(), epsilon = 1e-12);
    }
    assert!(Butterworth::lowpass(100.0, 50.0).is_err());
    assert!(Butterworth::lowpass(100.0, 0.0).is_err());
    assert!(Butterworth::lowpass(-1.0, 6.0).is_err());
}

/// A constant passes the zero-phase filter unchanged (steady-state initial conditions), a
/// line does away from the ends (the ends carry the start-up transient the padding does not
/// fully absorb, as in MATLAB/Octave), a fast sine is removed; NaN and short series are
/// reported.
#[test]
fn filtfilt_behaviour() {
    let constant = vec![Vector1::new(-3.25); 30];
    for v in lowpass(&constant, 100.0, 6.0).unwrap() {
        assert_relative_eq!(v[0], -3.25, epsilon = 1e-12);
    }
    let line: Vec<Vector1<f64>> = (0..200)
        .map(|i| Vector1::new(0.5 + 0.01 * i as f64))
        .collect();
    let y = lowpass(&line, 100.0, 6.0).unwrap();
    for (a, b) in y.iter().zip(&line).skip(60).take(80) {
        assert_relative_eq!(a[0], b[0], epsilon = 1e-6);
    }
    let fast: Vec<Vector1<f64>> = (0..400)
        .map(|i| Vector1::new((2.0 * std::f64::consts::PI * 40.0 * i as f64 / 100.0).sin()))
        .collect();
    let y = lowpass(&fast, 100.0, 6.0).unwrap();
    let worst = y[100..300].iter().map(|v| v[0].abs()).fold(0.0, f64::max);
    assert!(worst < 1e-6, "{worst}");
    let mut bad = line.clone();
    bad[7][0] = f64::NAN;
    assert_eq!(
        lowpass(&bad, 100.0, 6.0),
        Err(RigidError::NonFinite {
            what: "filter input",
            frame: 7
        })
    );
    assert!(matches!(
        lowpass(&line[..12], 100.0, 6.0),
        Err(RigidError::TooShort { .. })
    ));
    assert!(lowpass(&line[..13], 100.0, 6.0).is_ok());
}

/// `filtfilt` written out plainly: a padded copy, a forward pass, a backward pass over the
/// reversed copy, the padding cut off.
fn plain_filtfilt<const R: usize, const C: usize>(
    bw: &Butterworth,
    x: &[SMatrix<f64, R, C>],
) -> Vec<SMatrix<f64, R, C>> {
    let (n, p) = (x.len(), 12);
    let mut buf: Vec<SMatrix<f64, R, C>> = (1..=p).rev().map(|k| x[0] * 2.0 - x[k]).collect();
    buf.extend_from_slice(x);
    buf.extend((1..=p).map(|k| x[n - 1] * 2.0 - x[n - 1 - k]));
    let k = bw.b.iter().sum::<f64>() / bw.a.iter().sum::<f64>();
    let mut zi = [0.0; 4];
    let mut acc = 0.0;
    for i in (1..5).rev() {
        acc += bw.b[i] - k * bw.a[i];
        zi[i - 1] = acc;
    }
    let pass = |buf: &mut Vec<SMatrix<f64, R, C>>| {
        let x0 = buf[0];
        let mut z = zi.map(|c| x0 * c);
        for xi in buf.iter_mut() {
            let xin = *xi;
            let y = xin * bw.b[0] + z[0];
            z[0] = xin * bw.b[1] + z[1] - y * bw.a[1];
            z[1] = xin * bw.b[2] + z[2] - y * bw.a[2];
            z[2] = xin * bw.b[3] + z[3] - y * bw.a[3];
            z[3] = xin * bw.b[4] - y * bw.a[4];
            *xi = y;
        }
    };
    pass(&mut buf);
    buf.reverse();
    pass(&mut buf);
    buf.reverse();
    buf[p..p + n].to_vec()
}

#[test]
fn filtfilt_in_place_is_the_plain_algorithm_bit_for_bit() {
    let bw = Butterworth::lowpass(100.0, 6.0).unwrap();
    let series = |phase: f64, n: usize| -> Vec<Vector3<f64>> {
        (0..n)
            .map(|i| {
                let t = i as f64 * 0.01 + phase;
                Vector3::new((7.0 * t).sin(), (3.0 * t).cos() * 2.0, t * t - 0.3)
            })
            .collect()
    };
    for n in [13, 14, 25, 131, 1000] {
        let (x0, x1, x2) = (series(0.0, n), series(0.4, n), series(1.3, n));
        let plain = [
            plain_filtfilt(&bw, &x0),
            plain_filtfilt(&bw, &x1),
            plain_filtfilt(&bw, &x2),
        ];
        assert_eq!(bw.filtfilt(&x0).unwrap(), plain[0], "n = {n}");
        let (mut y0, mut y1, mut y2) = (x0.clone(), x1.clone(), x2.clone());
        bw.filtfilt_in_place([y0.as_mut_slice(), y1.as_mut_slice(), y2.as_mut_slice()])
            .unwrap();
        assert_eq!([y0, y1, y2], plain, "n = {n}: three series in lock-step");
    }
    // 1, 2, 3, 8 and 25 series of 3 components (3 to 75 lanes, one to seven planes), with
    // a work buffer reused across widths (stale values from the previous call)
    fn many<const N: usize>(bw: &Butterworth, work: &mut Vec<f64>, n: usize) {
        let xs: [Vec<Vector3<f64>>; N] = std::array::from_fn(|k| {
            (0..n)
                .map(|i| {
                    let t = i as f64 * 0.01 + 0.1 * k as f64;
                    Vector3::new((7.0 * t).sin(), (3.0 * t).cos() * 2.0, t * t - 0.3)
                })
                .collect()
        });
        let mut ys = xs.clone();
        bw.filtfilt_in_place_with(ys.each_mut().map(|y| y.as_mut_slice()), work)
            .unwrap();
        for (k, (x, y)) in xs.iter().zip(&ys).enumerate() {
            assert_eq!(*y, plain_filtfilt(bw, x), "series {k} of {N}, n = {n}");
        }
    }
    let mut work = Vec::new();
    // a numerator without the symmetry of the Butterworth design (the general kernel)
    let general = Butterworth {
        b: [0.1, 0.2, 0.3, 0.25, 0.05],
        ..bw
    };
    many::<3>(&general, &mut work, 200);
    many::<2>(&general, &mut work, 200);
    for n in [13, 60, 257] {
        many::<25>(&bw, &mut work, n);
        many::<1>(&bw, &mut work, n);
        many::<8>(&bw, &mut work, n);
        many::<2>(&bw, &mut work, n);
        many::<3>(&bw, &mut work, n);
    }
    // a pair of 3×4 matrices: 24 lanes, two planes
    for n in [13, 100] {
        let xs: [Vec<Matrix3x4<f64>>; 2] = std::array::from_fn(|k| {
            (0..n)
                .map(|i| {
                    Matrix3x4::from_fn(|r, c| {
                        let t = i as f64 * 0.01 + 0.2 * (k * 12 + r * 4 + c) as f64;
                        (3.0 * t).sin() + t * (r as f64 - c as f64)
                    })
                })
                .collect()
        });
        let mut ys = xs.clone();
        bw.filtfilt_in_place_with(ys.each_mut().map(|y| y.as_mut_slice()), &mut work)
            .unwrap();
        for (k, (x, y)) in xs.iter().zip(&ys).enumerate() {
            assert_eq!(*y, plain_filtfilt(&bw, x), "matrix series {k}, n = {n}");
        }
    }
    // errors: unequal lengths (inputs untouched), too short, NaN in the second series
    let (mut a, mut b) = (series(0.0, 40), series(0.0, 41));
    let before = a.clone();
    assert!(matches!(
        bw.filtfilt_in_place([a.as_mut_slice(), b.as_mut_slice()]),
        Err(RigidError::InvalidParameter { name: "series", .. })
    ));
    assert_eq!(a, before);
    let mut short = series(0.0, 12);
    assert!(matches!(
        bw.filtfilt_in_place([short.as_mut_slice()]),
        Err(RigidError::TooShort { got: 12, .. })
    ));
    let (mut a, mut b) = (series(0.0, 40), series(0.0, 40));
    b[21].y = f64::INFINITY;
    a[30].x = f64::NAN;
    assert_eq!(
        bw.filtfilt_in_place([a.as_mut_slice(), b.as_mut_slice()]),
        Err(RigidError::NonFinite {
            what: "filter input",
            frame: 21
        })
    );
    assert_eq!(a[30].x.to_bits(), f64::NAN.to_bits());
    assert_eq!(b[21].y, f64::INFINITY);
    // the first bad frame over all series (planes of four), at either end, in any tile
    // (of 128 frames), any width; the values are checked as the forward pass reaches them,
    // so the series hold partly filtered values after the error
    let clean: [Vec<Vector3<f64>>; 8] = std::array::from_fn(|k| series(0.3 * k as f64, 300));
    for (bad, expected) in [
        (vec![(0, 0, f64::NAN)], 0),
        (vec![(7, 299, f64::NEG_INFINITY), (3, 298, f64::NAN)], 298),
        (vec![(5, 130, f64::INFINITY), (2, 131, f64::NAN)], 130),
    ] {
        let mut xs = clean.clone();
        for &(s, i, v) in &bad {
            xs[s][i].z = v;
        }
        assert_eq!(
            bw.filtfilt_in_place_with(xs.each_mut().map(|x| x.as_mut_slice()), &mut work),
            Err(RigidError::NonFinite {
                what: "filter input",
                frame: expected
            })
        );
    }
    let mut m = [
        vec![Matrix3x4::repeat(1.0); 50],
        vec![Matrix3x4::repeat(2.0); 50],
    ];
    m[1][17][(2, 3)] = f64::INFINITY;
    assert_eq!(
        bw.filtfilt_in_place_with(m.each_mut().map(|x| x.as_mut_slice()), &mut work),
        Err(RigidError::NonFinite {
            what: "filter input",
            frame: 17
        })
    );
}

#[test]
fn derivative_is_exact_on_quadratics_inside() {
    let dt = 0.01;
    let x: Vec<Vector1<f64>> = (0..50)
        .map(|i| Vector1::new(3.0 * (i as f64 * dt).powi(2)))
        .collect();
    let d = derivative(&x, dt).unwrap();
    for (i, v) in d.iter().enumerate().take(49).skip(1) {
        assert_relative_eq!(v[0], 6.0 * i as f64 * dt, epsilon = 1e-10);
    }
    assert_relative_eq!(d[0][0], (x[1][0] - x[0][0]) / dt);
    assert!(derivative(&x[..1], dt).is_err());
    assert!(derivative(&x, 0.0).is_err());
}
