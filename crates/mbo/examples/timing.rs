//! Rough timing (one thread, or all with `par`) of the four joint models and the three linear solvers on a
//! synthetic 4-segment trial: `cargo run --release -p kid3d-mbo --example timing`.

use std::time::Instant;

use kid3d_mbo::{Chain, LinearSolver, Model, Options, Solver};
use kid3d_synth::sss::sss_trial;

fn main() {
    // `timing [reduced|sparse|dense] [nnn|sss|uhs|uus] [frames] [par]` restricts what is measured.
    let arg = |i: usize| std::env::args().nth(i);
    let only = arg(1);
    let only_chain = arg(2);
    let frames = arg(3).and_then(|f| f.parse().ok()).unwrap_or(2000);
    let parallel = arg(4).is_some_and(|p| p == "par");
    let trial = sss_trial(frames, 0.004, 3).trial;
    for chain in [Chain::Nnn, Chain::Sss, Chain::Uhs, Chain::Uus] {
        if only_chain
            .as_ref()
            .is_some_and(|c| !c.eq_ignore_ascii_case(chain.name()))
        {
            continue;
        }
        let model = Model::toolbox(&trial, chain).unwrap();
        for ls in [
            LinearSolver::Reduced,
            LinearSolver::SparseLu,
            LinearSolver::DenseLu,
        ] {
            let name = format!("{ls:?}").to_lowercase();
            if only.as_ref().is_some_and(|o| !name.starts_with(o.as_str())) {
                continue;
            }
            let solver = Solver::new(
                &model,
                Options::default().parallel(parallel).linear_solver(ls),
            )
            .unwrap();
            let mut best = f64::INFINITY;
            let mut its = 0;
            for _ in 0..3 {
                let t = Instant::now();
                let sol = solver.solve(&trial).unwrap();
                best = best.min(t.elapsed().as_secs_f64());
                its = sol
                    .report
                    .frames
                    .iter()
                    .map(|f| f.iterations)
                    .sum::<usize>();
                assert!(sol.report.all_converged(), "{}", sol.report);
            }
            let n = trial.n_frames() as f64;
            println!(
                "{:3} {:8?}: {:8.2} us/frame, {:9.0} frames/s, {:.2} iterations/frame",
                chain.name(),
                ls,
                best / n * 1e6,
                n / best,
                its as f64 / n
            );
        }
    }
}
