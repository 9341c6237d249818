//! The model (`kid3d::model`): building both legs (segments 1–4 with `Q`, markers, inertial
//! parameters, joint centres, report) from the markers of a synthetic walker, frames per
//! second, at 1,000 and 100,000 frames — the allocating API a user calls once per trial.
//!
//! Run: `cargo bench --bench model -- --warm-up-time 1 --measurement-time 5`.

// criterion's macros generate undocumented public functions.
#![allow(missing_docs)]

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use kid3d::model::testing::walk;
use kid3d::model::{MarkerSet, Options, build_both};
use kid3d::rigid::Compat;

fn bench(c: &mut Criterion) {
    let set = MarkerSet::bundled("hbm2").unwrap();
    let mut g = c.benchmark_group("model_two_legs");
    g.sample_size(10);
    for n in [1_000usize, 100_000] {
        let markers = walk(n, false).markers;
        g.throughput(Throughput::Elements(n as u64));
        for (name, compat) in [
            ("default", Compat::Correct),
            ("toolbox_inertia", Compat::Toolbox2016),
        ] {
            let options = Options::default().compat(compat);
            g.bench_with_input(BenchmarkId::new(name, n), &markers, |b, m| {
                b.iter(|| black_box(build_both(m, &set, &options).unwrap()))
            });
        }
    }
    g.finish();
    // The same frames through the model and through the inverse dynamics, measured side by
    // side (the target: building is never the slow step).
    let mut g = c.benchmark_group("model_vs_inverse_dynamics");
    g.sample_size(10);
    let n = 100_000;
    let markers = walk(n, false).markers;
    let options = Options::default();
    let built =
        kid3d::model::build_side(&markers, &set, kid3d::model::Side::Right, &options).unwrap();
    g.throughput(Throughput::Elements(n as u64));
    g.bench_function("build_one_side/100000", |b| {
        b.iter(|| {
            black_box(
                kid3d::model::build_side(&markers, &set, kid3d::model::Side::Right, &options)
                    .unwrap(),
            )
        })
    });
    g.bench_function("inverse_dynamics_gc_one_side/100000", |b| {
        b.iter(|| {
            black_box(
                kid3d::invdyn::inverse_dynamics(
                    &built.trial,
                    kid3d::invdyn::Method::GC,
                    &kid3d::invdyn::Options::default(),
                )
                .unwrap(),
            )
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
