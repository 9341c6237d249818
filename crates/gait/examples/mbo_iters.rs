//! scratch: iterations of SSS on the treadmill sides, cold vs warm
use kid3d_mbo::{Chain, Model, Options, Solver};
use kid3d_model::c3d::{C3dRequest, trial_from_c3d};
use std::time::Instant;
fn main() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/c3d/gaitalytics_treadmill_events.c3d");
    let c = kid3d_c3d::read(&path).unwrap();
    let sides = trial_from_c3d(&c, &C3dRequest::default()).unwrap();
    for s in &sides {
        let t = &s.trial;
        let n = t.n_frames();
        let known: Vec<usize> = (0..n)
            .filter(|&i| t.segments[1..].iter().all(|g| g.q[i].is_finite()))
            .collect();
        println!("{:?}: {} frames, {} known", s.side, n, known.len());
        let model = Model::toolbox(t, Chain::Sss).unwrap();
        for (name, o) in [
            ("cold", Options::default()),
            ("cold serial", Options::default().parallel(false)),
            ("warm", Options::default().warm_start(true)),
        ] {
            let solver = Solver::new(&model, o).unwrap();
            let st = Instant::now();
            let sol = match solver.solve(t) {
                Ok(s) => s,
                Err(e) => {
                    println!("{name}: {e}");
                    continue;
                }
            };
            let el = st.elapsed().as_secs_f64();
            let mut hist = [0usize; 22];
            for f in &sol.report.frames {
                hist[f.iterations.min(21)] += 1;
            }
            println!(
                "  {name}: {:.1} ms, {:.0} frames/s, failed {}, iter hist {:?}",
                el * 1e3,
                n as f64 / el,
                sol.report.n_failed(),
                &hist[..]
            );
        }
    }
}
