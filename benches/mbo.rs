//! Throughput of the multibody optimisation (frames per second): the four joint models on
//! the gait trial (131 frames) and on a 10,000-frame trial (the gait trial tiled, 1 mm of
//! Gaussian noise added to every marker coordinate and to the initial `rP`, `rD`), one thread
//! and all threads; the three linear solvers on one thread; and what reusing the symbolic
//! analysis of the sparse KKT matrix saves (a new analysis per frame instead of one per
//! model). Needs `../shared/data/gait` (or `$KID3D_SHARED/data/gait`); measures nothing
//! without it.

// criterion's macros generate undocumented public functions.
#![allow(missing_docs)]

mod support;

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};

use kid3d::mbo::{Chain, LinearSolver, Model, Options, Solver, Workspace};
use kid3d::synth::rng::SplitMix64;
use kid3d::{NaturalCoordinates, Trial};

/// The trial repeated to `n` frames, with noise of standard deviation `sigma` (m) on the
/// markers and on the initial endpoints, so that no two frames are the same problem.
fn tiled(t: &Trial, n: usize, sigma: f64) -> Trial {
    let mut rng = SplitMix64::new(42);
    let mut big = t.repeat_frames(n);
    for s in big.segments.iter_mut().skip(1) {
        for q in &mut s.q {
            q.rp += rng.vector(sigma);
            q.rd += rng.vector(sigma);
        }
        for r in &mut s.markers.positions {
            *r += rng.vector(sigma);
        }
    }
    big
}

fn bench(c: &mut Criterion) {
    let Some(gait) = support::gait("mbo") else {
        return;
    };
    let big = tiled(&gait, 10_000, 0.001);
    let chains = [Chain::Nnn, Chain::Sss, Chain::Uhs, Chain::Uus];

    let mut g = c.benchmark_group("mbo");
    g.sample_size(10);
    for chain in chains {
        for (name, trial) in [("gait131", &gait), ("tiled10k", &big)] {
            let model = Model::toolbox(trial, chain).unwrap();
            g.throughput(Throughput::Elements(trial.n_frames() as u64));
            for (mode, parallel) in [("1thread", false), ("parallel", true)] {
                let solver = Solver::new(&model, Options::default().parallel(parallel)).unwrap();
                let id = BenchmarkId::new(format!("{}/{mode}", chain.name()), name);
                g.bench_with_input(id, trial, |b, t| {
                    b.iter(|| solver.solve(black_box(t)).unwrap())
                });
            }
        }
    }
    g.finish();

    // The same Newton iterates by the three linear solvers, one thread, 1000 frames.
    let part = tiled(&gait, 1000, 0.001);
    let mut g = c.benchmark_group("mbo_linear_solver");
    g.sample_size(10);
    g.throughput(Throughput::Elements(part.n_frames() as u64));
    for chain in chains {
        let model = Model::toolbox(&part, chain).unwrap();
        for ls in [
            LinearSolver::Reduced,
            LinearSolver::SparseLu,
            LinearSolver::DenseLu,
        ] {
            let options = Options::default().parallel(false).linear_solver(ls);
            let solver = Solver::new(&model, options).unwrap();
            let id = BenchmarkId::new(chain.name(), format!("{ls:?}"));
            g.bench_with_input(id, &part, |b, t| {
                b.iter(|| solver.solve(black_box(t)).unwrap())
            });
        }
    }
    g.finish();

    // Symbolic reuse: one analysis (pattern + COLAMD ordering) for every frame, against a
    // new solver (new analysis, new buffers) per frame.
    let mut g = c.benchmark_group("mbo_symbolic_reuse");
    g.sample_size(10);
    let few = tiled(&gait, 200, 0.001);
    g.throughput(Throughput::Elements(few.n_frames() as u64));
    let model = Model::toolbox(&few, Chain::Sss).unwrap();
    let options = Options::default()
        .parallel(false)
        .linear_solver(LinearSolver::SparseLu);
    let solver = Solver::new(&model, options).unwrap();
    g.bench_function("SSS/SparseLu/reused", |b| {
        b.iter(|| {
            let mut ws = Workspace::new(&solver);
            let mut q = [NaturalCoordinates::from_array([0.0; 12]); 4];
            for f in 0..few.n_frames() {
                black_box(solver.solve_frame(&mut ws, &few, f, None, &mut q));
            }
        })
    });
    g.bench_function("SSS/SparseLu/per_frame", |b| {
        b.iter(|| {
            let mut q = [NaturalCoordinates::from_array([0.0; 12]); 4];
            for f in 0..few.n_frames() {
                let s = Solver::new(&model, options).unwrap();
                let mut ws = Workspace::new(&s);
                black_box(s.solve_frame(&mut ws, &few, f, None, &mut q));
            }
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
