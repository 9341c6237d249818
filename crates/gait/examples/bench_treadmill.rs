//! The whole gait pipeline ([`analyse_c3d`]) on the treadmill trial of `../shared/c3d` and
//! on it tiled to a long trial, with the time per stage (wall-clock; the sides are computed
//! together in each stage):
//!
//! ```text
//! cargo run --release -p kid3d-gait --example bench_treadmill [FRAMES [TILED.c3d]]
//! ```
//!
//! With a second argument, the tiled trial is also written there, for timing the whole
//! `kid3d run TILED.c3d` (its CSV, plots and results C3D) on it.
//!
//! The long trial is run twice: as `kid3d run` does by default, then with
//! [`GaitOptions::warm_start`](kid3d_gait::pipeline::GaitOptions::warm_start).
//!
//! Tiling repeats the trial's markers, plates and events end to end (each copy shifted in
//! time); the points jump back at each seam, where the optimisation and the filter see a
//! step, as a long session with a few resets would.

use std::time::Instant;

use kid3d_c3d::C3d;
use kid3d_gait::pipeline::{GaitRequest, Silent, analyse_c3d};

fn tile(c: &C3d, frames: usize) -> C3d {
    let n = c.n_frames;
    let copies = frames.div_ceil(n);
    let mut t = c.clone();
    t.n_frames = copies * n;
    let rep =
        |v: &[[f64; 3]]| -> Vec<[f64; 3]> { (0..copies).flat_map(|_| v.iter().copied()).collect() };
    t.points = rep(&c.points);
    t.residuals = (0..copies)
        .flat_map(|_| c.residuals.iter().copied())
        .collect();
    t.cameras = (0..copies)
        .flat_map(|_| c.cameras.iter().copied())
        .collect();
    t.analogs = (0..copies)
        .flat_map(|_| c.analogs.iter().copied())
        .collect();
    for p in &mut t.force_plates {
        p.force = rep(&p.force);
        p.moment = rep(&p.moment);
        p.cop = rep(&p.cop);
        p.free_moment = rep(&p.free_moment);
    }
    let span = n as f64 / c.point_rate;
    t.events = (0..copies)
        .flat_map(|k| {
            c.events.iter().map(move |e| {
                let mut e = e.clone();
                e.time += k as f64 * span;
                e.frame += (k * n) as i64;
                e
            })
        })
        .collect();
    t
}

/// The process's CPU time (user and system, s) from `/proc/self/stat`, where there is one:
/// on a shared machine, the wall-clock time depends on the other processes, this less so.
fn cpu_time() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    let after = &stat[stat.rfind(')')? + 2..];
    let f: Vec<&str> = after.split_whitespace().collect();
    let ticks: f64 = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

fn run(c: &C3d, warm_start: bool) {
    let mut request = GaitRequest::default();
    request.options.warm_start = warm_start;
    let cpu0 = cpu_time();
    let start = Instant::now();
    let r = analyse_c3d(c, &request, &Silent).expect("the pipeline");
    let total = start.elapsed().as_secs_f64();
    let cpu = match (cpu0, cpu_time()) {
        (Some(a), Some(b)) => format!(
            ", CPU time {:.2} s on {} threads",
            b - a,
            rayon::current_num_threads()
        ),
        _ => String::new(),
    };
    let cycles: usize = r.sides.iter().map(|s| s.cycles.len()).sum();
    println!(
        "{} frames, both legs, {cycles} cycles{}: {total:.3} s ({:.0} frames/s{cpu})",
        c.n_frames,
        if warm_start { ", warm start" } else { "" },
        c.n_frames as f64 / total
    );
    for s in &r.times {
        println!(
            "  {:<18} {:>8.1} ms ({:.0} %)",
            s.stage,
            s.elapsed.as_secs_f64() * 1e3,
            100.0 * s.elapsed.as_secs_f64() / total
        );
    }
    let staged: f64 = r.times.iter().map(|s| s.elapsed.as_secs_f64()).sum();
    println!(
        "  {:<18} {:>8.1} ms (between the stages)",
        "rest",
        (total - staged) * 1e3
    );
}

fn main() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/c3d/gaitalytics_treadmill_events.c3d");
    let Ok(c) = kid3d_c3d::read(&path) else {
        eprintln!("{} not found", path.display());
        return;
    };
    let frames: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(100_000);
    run(&c, false);
    let tiled = tile(&c, frames);
    run(&tiled, false);
    run(&tiled, true);
    if let Some(out) = std::env::args().nth(2) {
        // a C3D holds at most 255 events: the file's cycles come from the plates' contacts
        let mut file = tiled;
        file.events.clear();
        kid3d_c3d::write(&file, &out).expect("the tiled trial written");
        println!("tiled trial written to {out} (without its events)");
    }
}
