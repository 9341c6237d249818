//! Throughput of the inverse dynamics, the four methods side by side, on the gait trial
//! (131 frames) and on the gait trial tiled to 100,000 frames:
//!
//! * `inverse_dynamics_filtered`: the full pipeline from `Q` (kinematics with the toolbox's
//!   filtering at f = 100 Hz, fc = 6 Hz, recursive dynamics, JCS components);
//! * `inverse_dynamics_unfiltered`: the same without filtering;
//! * `recursive_dynamics`: the recursive dynamics alone, from precomputed kinematics;
//! * `zero_phase_filter`: the toolbox's filter on 100,000 frames of `Vector3`: one series
//!   allocating its result (`filtfilt`) against four series at once in place
//!   (`filtfilt_in_place_with`, what the WQ kinematics do), two series of `Vector3` (the VE
//!   use) and two of `Matrix3x4` (the HM use), in component-frames per second.
//!
//! The first three run on one thread (a one-thread rayon pool): the targets are per core. Two
//! more groups run the 100,000-frame trial on every core (`*_all_threads`): from
//! `PARALLEL_MIN_FRAMES` frames the segments' kinematics, blocks of frames of the recursion
//! and the joints' projections run in parallel.
//!
//! Results are written into reused outputs (`*_into`), as a stream of trials would be
//! processed, except in `allocating_vs_into`: the API a user calls once per trial
//! (`inverse_dynamics`, fresh outputs every call, `fresh`) beside `inverse_dynamics_into`
//! (`into`), the four methods at 131, 10,000 and 100,000 frames, on one thread
//! (`allocating_vs_into`) and on every core (`allocating_vs_into_all_threads`, 10,000 and
//! 100,000 frames). Needs `../shared/data/gait`; prints a message and measures nothing
//! without it.

// criterion_group! generates an undocumented function
#![allow(missing_docs)]

mod support;

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};

use kid3d::Trial;
use kid3d::invdyn::{
    InverseDynamics, Kinematics, Method, Options, dynamics_into, inverse_dynamics,
    inverse_dynamics_into, segment_kinematics_into,
};
use kid3d::rigid::signal::Butterworth;

/// A rayon pool of `threads` threads (`None`: one a core).
fn pool(threads: Option<usize>) -> rayon::ThreadPool {
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(t) = threads {
        builder = builder.num_threads(t);
    }
    builder.build().expect("a thread pool")
}

fn pipeline(
    c: &mut Criterion,
    name: &str,
    options: &Options,
    trials: &[(&str, &Trial)],
    pool: &rayon::ThreadPool,
) {
    let mut group = c.benchmark_group(name);
    for (label, trial) in trials {
        let n = trial.n_frames();
        group.throughput(Throughput::Elements(n as u64));
        if n > 10_000 {
            group.sample_size(10);
        }
        for method in Method::ALL {
            let mut out = InverseDynamics::default();
            group.bench_with_input(BenchmarkId::new(method.name(), label), trial, |b, t| {
                pool.install(|| {
                    b.iter(|| {
                        inverse_dynamics_into(black_box(t), method, options, &mut out)
                            .expect("inverse dynamics");
                        black_box(&out);
                    })
                });
            });
        }
    }
    group.finish();
}

/// The allocating API (fresh outputs each call) beside the `_into` one (reused outputs),
/// each method and trial length side by side.
fn allocating(
    c: &mut Criterion,
    name: &str,
    options: &Options,
    trials: &[(&str, &Trial)],
    pool: &rayon::ThreadPool,
) {
    let mut group = c.benchmark_group(name);
    for (label, trial) in trials {
        let n = trial.n_frames();
        group.throughput(Throughput::Elements(n as u64));
        group.sample_size(if n > 10_000 { 10 } else { 30 });
        for method in Method::ALL {
            let fresh = BenchmarkId::new(format!("{}/fresh", method.name()), label);
            group.bench_with_input(fresh, trial, |b, t| {
                pool.install(|| {
                    b.iter(|| {
                        black_box(inverse_dynamics(black_box(t), method, options))
                            .expect("inverse dynamics")
                    })
                });
            });
            let mut out = InverseDynamics::default();
            let into = BenchmarkId::new(format!("{}/into", method.name()), label);
            group.bench_with_input(into, trial, |b, t| {
                pool.install(|| {
                    b.iter(|| {
                        inverse_dynamics_into(black_box(t), method, options, &mut out)
                            .expect("inverse dynamics");
                        black_box(&out);
                    })
                });
            });
        }
    }
    group.finish();
}

fn recursion(c: &mut Criterion, name: &str, trials: &[(&str, &Trial)], pool: &rayon::ThreadPool) {
    let mut group = c.benchmark_group(name);
    for (label, trial) in trials {
        let n = trial.n_frames();
        group.throughput(Throughput::Elements(n as u64));
        if n > 10_000 {
            group.sample_size(10);
        }
        for method in Method::ALL {
            let mut kin = Kinematics::default();
            segment_kinematics_into(trial, method, &Options::default(), &mut kin)
                .expect("kinematics");
            let mut joints = Vec::new();
            group.bench_with_input(BenchmarkId::new(method.name(), label), trial, |b, t| {
                pool.install(|| {
                    b.iter(|| {
                        dynamics_into(black_box(t), &kin, &mut joints).expect("dynamics");
                        black_box(&joints);
                    })
                });
            });
        }
    }
    group.finish();
}

fn bench(c: &mut Criterion) {
    let Some(gait) = support::gait("inverse_dynamics") else {
        return;
    };
    let big = gait.repeat_frames(100_000);
    let mid = gait.repeat_frames(10_000);
    let trials = [("gait_131", &gait), ("tiled_100k", &big)];
    let (one, all) = (pool(Some(1)), pool(None));
    let filtered = Options::default();
    let unfiltered = Options::default().with_fc(None);
    // what a user calls once per trial, beside the reused outputs
    let three = [
        ("gait_131", &gait),
        ("tiled_10k", &mid),
        ("tiled_100k", &big),
    ];
    allocating(c, "allocating_vs_into", &filtered, &three, &one);
    let two = [("tiled_10k", &mid), ("tiled_100k", &big)];
    allocating(c, "allocating_vs_into_all_threads", &filtered, &two, &all);
    // one core: the targets
    pipeline(c, "inverse_dynamics_filtered", &filtered, &trials, &one);
    pipeline(c, "inverse_dynamics_unfiltered", &unfiltered, &trials, &one);
    recursion(c, "recursive_dynamics", &trials, &one);
    // every core (long trials run segments, blocks of frames and joints in parallel)
    let long = [("tiled_100k", &big)];
    pipeline(
        c,
        "inverse_dynamics_filtered_all_threads",
        &filtered,
        &long,
        &all,
    );
    recursion(c, "recursive_dynamics_all_threads", &long, &all);
}

fn filter(c: &mut Criterion) {
    let n = 100_000;
    let bw = Butterworth::lowpass(100.0, 6.0).expect("filter design");
    let series: Vec<Vec<nalgebra::Vector3<f64>>> = (0..4)
        .map(|s| {
            (0..n)
                .map(|i| {
                    let t = i as f64 * 0.01 + s as f64;
                    nalgebra::Vector3::new(t.sin(), (2.0 * t).cos(), (0.5 * t).sin())
                })
                .collect()
        })
        .collect();
    let mut group = c.benchmark_group("zero_phase_filter");
    group.sample_size(10);
    group.throughput(Throughput::Elements(3 * n as u64));
    group.bench_function("filtfilt_1_series", |b| {
        b.iter(|| black_box(bw.filtfilt(black_box(&series[0])).expect("filter")));
    });
    group.throughput(Throughput::Elements(4 * 3 * n as u64));
    let mut work = series.clone();
    let mut buffer = Vec::new();
    group.bench_function("in_place_4_series", |b| {
        b.iter(|| {
            let [s0, s1, s2, s3] = &mut work[..] else {
                unreachable!("four series")
            };
            bw.filtfilt_in_place_with([s0, s1, s2, s3].map(|s| s.as_mut_slice()), &mut buffer)
                .expect("filter");
            black_box(&work);
        });
    });
    group.throughput(Throughput::Elements(2 * 3 * n as u64));
    let mut pair = [series[0].clone(), series[1].clone()];
    group.bench_function("in_place_2_series_vector3", |b| {
        b.iter(|| {
            let [s0, s1] = &mut pair;
            bw.filtfilt_in_place_with([s0.as_mut_slice(), s1.as_mut_slice()], &mut buffer)
                .expect("filter");
            black_box(&pair);
        });
    });
    group.throughput(Throughput::Elements(2 * 12 * n as u64));
    let mut matrices = [0, 2].map(|s| matrix_series(&series[s], &series[s + 1]));
    group.bench_function("in_place_2_series_matrix3x4", |b| {
        b.iter(|| {
            let [s0, s1] = &mut matrices;
            bw.filtfilt_in_place_with([s0.as_mut_slice(), s1.as_mut_slice()], &mut buffer)
                .expect("filter");
            black_box(&matrices);
        });
    });
    group.finish();
}

/// A series of 3×4 matrices built from two series of vectors (columns `u`, `v`, `u × v`,
/// `u − v`), as the HM kinematics filter them.
fn matrix_series(
    u: &[nalgebra::Vector3<f64>],
    v: &[nalgebra::Vector3<f64>],
) -> Vec<nalgebra::Matrix3x4<f64>> {
    u.iter()
        .zip(v)
        .map(|(u, v)| nalgebra::Matrix3x4::from_columns(&[*u, *v, u.cross(v), u - v]))
        .collect()
}

criterion_group!(benches, bench, filter);
criterion_main!(benches);
