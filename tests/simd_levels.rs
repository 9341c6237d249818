//! Every copy of the four-frame kernels (AVX-512, AVX, portable: `kid3d_simd::Level`, picked
//! in `invdyn::Options::level` and `rigid::signal::Butterworth::level`) gives the same bits
//! through the public API: the whole inverse-dynamics pipeline on one thread and on rayon's
//! workers (long trials), and the zero-phase filter. Copies the processor lacks fall back to
//! the next one, so on any machine every level runs and must agree.

use nalgebra::{Matrix3x4, SMatrix, Vector3};

use kid3d::invdyn::kinematics::PARALLEL_MIN_FRAMES;
use kid3d::invdyn::{GcSolver, InverseDynamics, Level, Method, Options, inverse_dynamics};
use kid3d::rigid::signal::Butterworth;
use kid3d::synth::chain::{ChainSpec, chain_trial};

/// The bits of a series of matrices.
fn bits<const R: usize, const C: usize>(s: &[SMatrix<f64, R, C>]) -> Vec<u64> {
    s.iter()
        .flat_map(|m| m.iter().map(|x| x.to_bits()))
        .collect()
}

/// Asserts that two results hold the same bits in every series.
fn same_bits(a: &InverseDynamics, b: &InverseDynamics, what: &str) {
    assert_eq!(a.joints.len(), b.joints.len(), "{what}");
    for (j, (x, y)) in a.joints.iter().zip(&b.joints).enumerate() {
        assert_eq!(bits(&x.force), bits(&y.force), "{what}: joint {j} force");
        assert_eq!(bits(&x.moment), bits(&y.moment), "{what}: joint {j} moment");
        assert_eq!(bits(&x.force_jcs), bits(&y.force_jcs), "{what}: joint {j}");
        assert_eq!(
            bits(&x.moment_jcs),
            bits(&y.moment_jcs),
            "{what}: joint {j}"
        );
        assert_eq!(bits(&x.lagrange), bits(&y.lagrange), "{what}: joint {j} λ");
    }
    assert_eq!(a.segments.len(), b.segments.len(), "{what}");
    for (i, (x, y)) in a.segments.iter().zip(&b.segments).enumerate() {
        let w = format!("{what}: segment {i}");
        assert_eq!(x.method(), y.method(), "{w} method");
        let o = |s: Option<&[Vector3<f64>]>| bits(s.unwrap_or_default());
        assert_eq!(bits(x.rp()), bits(y.rp()), "{w} rP");
        assert_eq!(
            bits(x.r().unwrap_or_default()),
            bits(y.r().unwrap_or_default()),
            "{w} R"
        );
        assert_eq!(o(x.omega()), o(y.omega()), "{w} ω");
        assert_eq!(o(x.alpha()), o(y.alpha()), "{w} α");
        assert_eq!(o(x.v()), o(y.v()), "{w} v");
        assert_eq!(o(x.a()), o(y.a()), "{w} a");
        let m = |s: Option<&[nalgebra::Matrix3<f64>]>| bits(s.unwrap_or_default());
        assert_eq!(m(x.euler()), m(y.euler()), "{w} Euler");
        let q = |s: Option<&[nalgebra::Vector4<f64>]>| bits(s.unwrap_or_default());
        assert_eq!(q(x.q()), q(y.q()), "{w} q");
        let h = |s: Option<&[Matrix3x4<f64>]>| bits(s.unwrap_or_default());
        assert_eq!(h(x.w()), h(y.w()), "{w} W");
        assert_eq!(h(x.h()), h(y.h()), "{w} H");
        let flat = |s: Option<&[kid3d::NaturalCoordinates]>| -> Vec<u64> {
            s.unwrap_or_default()
                .iter()
                .flat_map(|q| q.to_array().map(f64::to_bits))
                .collect()
        };
        assert_eq!(flat(x.qdd()), flat(y.qdd()), "{w} Q''");
        assert_eq!(x.gc_model(), y.gc_model(), "{w} GC model");
    }
}

fn in_pool<R: Send>(threads: usize, f: impl FnOnce() -> R + Send) -> R {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("a thread pool")
        .install(f)
}

#[test]
fn every_copy_of_the_pipeline_gives_the_same_bits_on_one_thread_and_on_workers() {
    for (n, threads) in [(157, 1), (PARALLEL_MIN_FRAMES + 300, 2)] {
        let s = chain_trial(&ChainSpec::default(), n, 1000.0);
        for method in Method::ALL {
            let solvers: &[GcSolver] = if method == Method::GC {
                &[GcSolver::NullSpace, GcSolver::Direct]
            } else {
                &[GcSolver::NullSpace]
            };
            for &solver in solvers {
                for fc in [Some(6.0), None] {
                    let options = Options::default()
                        .with_f(1000.0)
                        .with_fc(fc)
                        .with_gc_solver(solver);
                    let run = |level| {
                        let o = options.with_level(level);
                        in_pool(threads, || inverse_dynamics(&s.trial, method, &o)).unwrap()
                    };
                    let portable = run(Level::Portable);
                    for level in Level::ALL {
                        let what =
                            format!("{method:?} {solver:?} fc {fc:?}, {n} frames, {level:?}");
                        same_bits(&portable, &run(level), &what);
                    }
                }
            }
        }
    }
}

#[test]
fn every_copy_of_the_filter_gives_the_same_bits() {
    let bw = Butterworth::lowpass(100.0, 6.0).unwrap();
    assert_eq!(bw.level, Level::Best);
    for n in [13, 14, 129, 300] {
        let v: Vec<Vector3<f64>> = (0..n)
            .map(|i| {
                let t = i as f64 * 0.01;
                Vector3::new((7.0 * t).sin(), (3.0 * t).cos() * t, 0.1 * i as f64)
            })
            .collect();
        let m: Vec<Matrix3x4<f64>> = (0..n)
            .map(|i| Matrix3x4::from_fn(|r, c| ((i * 12 + r * 4 + c) as f64 * 0.37).sin()))
            .collect();
        let portable = bw.with_level(Level::Portable);
        let (pv, pm) = (
            portable.filtfilt(&v).unwrap(),
            portable.filtfilt(&m).unwrap(),
        );
        for level in Level::ALL {
            let f = bw.with_level(level);
            assert_eq!(bits(&f.filtfilt(&v).unwrap()), bits(&pv), "{level:?} {n}");
            assert_eq!(bits(&f.filtfilt(&m).unwrap()), bits(&pm), "{level:?} {n}");
            let (mut a, mut b, mut c) = (v.clone(), v.clone(), m.clone());
            f.filtfilt_in_place([a.as_mut_slice(), b.as_mut_slice()])
                .unwrap();
            f.filtfilt_in_place([c.as_mut_slice()]).unwrap();
            assert_eq!((bits(&a), bits(&b)), (bits(&pv), bits(&pv)), "{level:?}");
            assert_eq!(bits(&c), bits(&pm), "{level:?}");
        }
    }
}
