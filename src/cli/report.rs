//! The printed tables.

use std::path::{Path, PathBuf};

use kid3d::invdyn::Method;

use super::metrics::{JOINTS, ModelMetrics, Split};
use super::pipeline::{PipelineOutput, ms};

fn range_cell([lo, hi]: [f64; 2]) -> String {
    format!("{lo:7.1} ..{hi:6.1}")
}

/// `θ1`, `θ2`, `θ3` of the 0-based components `c`, or `-`.
fn angle_names(c: &[usize]) -> String {
    if c.is_empty() {
        "-".to_string()
    } else {
        c.iter()
            .map(|c| format!("θ{}", c + 1))
            .collect::<Vec<_>>()
            .join(",")
    }
}

/// The three tables of `kid3d demo`, the moment errors split by `split`.
pub fn print_demo(metrics: &[ModelMetrics], split: &Split) {
    let methods: Vec<Method> = metrics
        .iter()
        .find_map(|m| m.joints.as_ref().ok())
        .and_then(|j| j.first())
        .map(|j| j.methods.iter().map(|m| m.method).collect())
        .unwrap_or_default();

    println!(
        "Joint angles (JCS, deg): range over the trial; RMS error against the truth; the angles \
         the model holds fixed, and those of them the truth moves (what the model cannot follow)"
    );
    println!(
        "{:<5} {:<6}{:>17}{:>17}{:>17} | {:>6}{:>6}{:>6} | {:>8} {:>13}",
        "model",
        "joint",
        "theta1",
        "theta2",
        "theta3",
        "err1",
        "err2",
        "err3",
        "fixed",
        "cannot follow"
    );
    if let Some(truth) = metrics.iter().find_map(|m| m.joints.as_ref().ok()) {
        for (name, j) in JOINTS.iter().zip(truth) {
            let r = j.true_range_deg.map(range_cell);
            let fixed: Vec<usize> = (0..3)
                .filter(|&c| j.true_range_deg[c][1] - j.true_range_deg[c][0] < 1e-3)
                .collect();
            println!(
                "{:<5} {name:<6}{:>17}{:>17}{:>17} | {:>18} | {:>8} {:>13}",
                "truth",
                r[0],
                r[1],
                r[2],
                "",
                angle_names(&fixed),
                ""
            );
        }
    }
    for m in metrics {
        match &m.joints {
            Err(e) => println!("{:<5} failed: {e}", m.model),
            Ok(joints) => {
                for (name, j) in JOINTS.iter().zip(joints) {
                    let r = j.range_deg.map(range_cell);
                    let e = j.angle_rms_deg;
                    println!(
                        "{:<5} {name:<6}{:>17}{:>17}{:>17} | {:>6.2}{:>6.2}{:>6.2} | {:>8} {:>13}",
                        m.model,
                        r[0],
                        r[1],
                        r[2],
                        e[0],
                        e[1],
                        e[2],
                        angle_names(&j.fixed),
                        angle_names(&j.cannot_follow)
                    );
                }
            }
        }
    }

    println!();
    let ends = format!("near the ends (the first and last {} frames)", split.end);
    let parts = if split.cycles >= 3 {
        format!(
            "over the interior cycles 2..{} (frames {}..{}) / {ends}",
            split.cycles - 1,
            split.interior.start,
            split.interior.end
        )
    } else {
        format!("over the frames between the ends / {ends}")
    };
    println!(
        "Joint moments (N m): |M| = norm of the ICS moment at the distal segment's rP; peak \
         |M| per method; spread = per frame the largest |M_a - M_b| between two methods, its \
         RMS / max over the frames; error = RMS of |M - M_true|, % of the true peak, {parts}"
    );
    let mut header = format!("{:<5} {:<6}{:>7}", "model", "joint", "true");
    for m in &methods {
        header += &format!("{:>7}", m.name());
    }
    header += &format!("{:>12} |", "spread");
    for m in &methods {
        header += &format!("{:>13}", format!("err {}", m.name()));
    }
    println!("{:<13}{:>7}", "", "peak |M|");
    println!("{header}");
    for m in metrics {
        let Ok(joints) = &m.joints else { continue };
        for (name, j) in JOINTS.iter().zip(joints) {
            let mut line = format!("{:<5} {name:<6}{:>7.1}", m.model, j.true_peak);
            for mm in &j.methods {
                line += &format!("{:>7.1}", mm.peak);
            }
            line += &format!("{:>12} |", format!("{:.2}/{:.1}", j.spread[0], j.spread[1]));
            for mm in &j.methods {
                let [inner, ends] = mm.rms.map(|e| 100.0 * e / j.true_peak);
                line += &format!("{:>13}", format!("{inner:.1} / {ends:.1}"));
            }
            println!("{line}");
        }
    }

    println!();
    println!(
        "Multibody optimisation and time per step (ms): MBO, joint kinematics (JK), inverse \
         dynamics per method"
    );
    let mut header = format!(
        "{:<5} {:>5} {:>7} {:>10} |",
        "model", "iter", "failed", "marker mm"
    );
    for label in ["MBO", "JK"]
        .into_iter()
        .chain(methods.iter().map(|m| m.name()))
    {
        header += &format!("{label:>8}");
    }
    println!("{header}");
    for m in metrics {
        let mut line = match m.mbo {
            Some((iter, failed, rms)) => {
                format!("{:<5} {iter:>5} {failed:>7} {:>10.3} |", m.model, rms * 1e3)
            }
            None => format!("{:<5} {:>5} {:>7} {:>10} |", m.model, "-", "-", "-"),
        };
        if m.mbo.is_none() {
            line += &format!("{:>8}", "-");
        }
        for (_, d) in &m.times {
            line += &format!("{:>8.1}", ms(*d));
        }
        println!("{line}");
    }
}

/// The summary of `kid3d run`.
pub fn print_run(o: &PipelineOutput, names: &[&str; 3]) {
    println!("{} frames; model {}", o.trial.n_frames(), o.model);
    if let Some(mbo) = &o.mbo {
        println!("multibody optimisation: {}", mbo.report);
    }
    println!();
    println!("Joint angles (JCS, deg): range over the trial");
    println!(
        "{:<9}{:>17}{:>17}{:>17}",
        "joint", "theta1", "theta2", "theta3"
    );
    for (name, jk) in names.iter().zip(&o.kinematics) {
        let mut r = [[f64::INFINITY, f64::NEG_INFINITY]; 3];
        for a in &jk.angles {
            for (c, rc) in r.iter_mut().enumerate() {
                let x = a[c].to_degrees();
                *rc = [rc[0].min(x), rc[1].max(x)];
            }
        }
        let r = r.map(range_cell);
        println!("{name:<9}{:>17}{:>17}{:>17}", r[0], r[1], r[2]);
    }
    println!();
    println!("Joint moments (N m): largest |component| of the JCS moment over the trial");
    println!(
        "{:<7}{:<9}{:>10}{:>10}{:>10}",
        "method", "joint", "M1", "M2", "M3"
    );
    for m in &o.dynamics {
        for (name, w) in names.iter().zip(&m.result.joints[1..]) {
            let mut peak = [0.0_f64; 3];
            for v in &w.moment_jcs {
                for (c, p) in peak.iter_mut().enumerate() {
                    *p = p.max(v[c].abs());
                }
            }
            println!(
                "{:<7}{name:<9}{:>10.2}{:>10.2}{:>10.2}",
                m.method.name(),
                peak[0],
                peak[1],
                peak[2]
            );
        }
    }
    println!();
    let mut times = Vec::new();
    if let Some(m) = &o.mbo {
        times.push(format!("MBO {:.1}", ms(m.elapsed)));
    }
    times.push(format!("JK {:.1}", ms(o.kinematics_elapsed)));
    for m in &o.dynamics {
        times.push(format!("{} {:.1}", m.method.name(), ms(m.elapsed)));
    }
    println!("Time per step (ms): {}", times.join(", "));
}

/// Where the files went: the CSV files, then the PNG plots (if any), by name.
pub fn print_files(dir: &Path, files: &[PathBuf]) {
    let dir = dir.canonicalize().unwrap_or_else(|_| dir.to_path_buf());
    let kind_of = |f: &PathBuf| match f.extension().and_then(|e| e.to_str()) {
        Some("png") => "PNG plots",
        Some("csv") => "CSV files",
        Some("c3d") => "C3D files",
        _ => "Other files",
    };
    for kind in ["CSV files", "C3D files", "Other files", "PNG plots"] {
        let names: Vec<String> = files
            .iter()
            .filter(|f| kind_of(f) == kind)
            .map(|f| {
                f.file_name()
                    .map_or_else(|| f.display().to_string(), |n| n.to_string_lossy().into())
            })
            .collect();
        if names.is_empty() && kind != "CSV files" {
            continue;
        }
        println!("{kind} ({}) written to {}:", names.len(), dir.display());
        for chunk in names.chunks(4) {
            println!("  {}", chunk.join("  "));
        }
    }
}
