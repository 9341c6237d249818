//! `kid3d run TRIAL.c3d`: the outputs of the gait pipeline ([`kid3d::gait`]) — CSV tables
//! per frame and per normalised cycle, PNG cycle plots (mean ± SD per joint and plane, left
//! red and right green, the stance/swing boundary marked), the results C3D — and the
//! printed summary.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use kid3d::gait::pipeline::{Curve, GaitResult, JOINTS, PLANES, Quantity, SideResult};
use kid3d::model::Side;

use super::csv::{self, Column, Table};
use super::plot::{Band, Figure, Mark, Panel, Rgb, Series, Style};

/// Right side: green, as gait reports draw it.
pub const RIGHT: Rgb = Rgb(20, 150, 60);
/// Left side: red.
pub const LEFT: Rgb = Rgb(210, 30, 40);

fn side_name(s: Side) -> &'static str {
    match s {
        Side::Right => "right",
        Side::Left => "left",
    }
}

fn side_color(s: Side) -> Rgb {
    match s {
        Side::Right => RIGHT,
        Side::Left => LEFT,
    }
}

/// The column unit of a quantity, SI, and per kg for the kinetics.
fn unit_tag(q: Quantity, per_kg: bool) -> &'static str {
    match (q, per_kg) {
        (Quantity::Angle, _) => "rad",
        (Quantity::Moment, false) => "Nm",
        (Quantity::Moment, true) => "Nm_per_kg",
        (Quantity::Force, false) => "N",
        (Quantity::Force, true) => "N_per_kg",
        (Quantity::Power, false) => "W",
        (Quantity::Power, true) => "W_per_kg",
    }
}

fn curve_name(c: &Curve, per_kg: bool) -> String {
    format!(
        "{}_{}_{}_{}",
        JOINTS[c.joint - 1],
        c.quantity.name(),
        c.plane,
        unit_tag(c.quantity, per_kg)
    )
}

/// Per frame: time, the validity flags, angles (rad), moments (N m), forces (N) and
/// powers (W) per joint and plane, and the ground wrench (`Joint(1)`, model frame).
pub fn frames_table(s: &SideResult, rate: f64) -> Table {
    let n = s.angles[0].len();
    let time: Vec<f64> = (0..n).map(|i| i as f64 / rate).collect();
    let mut t = Table::new();
    csv::frame_columns(&mut t, &time);
    let flag = |v: &[bool]| Column::Integer(v.iter().map(|&b| usize::from(b)).collect());
    t.push("kinematics_valid", flag(&s.kinematics_valid));
    t.push("kinetics_valid", flag(&s.kinetics_valid));
    t.push("contact", flag(&s.ground.contact));
    t.push("flagged", flag(&s.ground.flagged));
    for (j, joint) in JOINTS.iter().enumerate() {
        let comps = kid3d::gait::pipeline::plane_components(j + 1);
        for (series, q) in [
            (&s.angles[j], Quantity::Angle),
            (&s.moments[j], Quantity::Moment),
            (&s.forces[j], Quantity::Force),
        ] {
            for (plane, &c) in PLANES.iter().zip(&comps) {
                t.numbers(
                    format!("{joint}_{}_{plane}_{}", q.name(), unit_tag(q, false)),
                    series.iter().map(|v| v[c]).collect(),
                );
            }
        }
        t.numbers(format!("{joint}_power_total_W"), s.power[j].clone());
    }
    t.vectors("grf_joint1_force", ["x", "y", "z"], "N", &s.ground.force);
    t.vectors("grf_joint1_moment", ["x", "y", "z"], "Nm", &s.ground.moment);
    t
}

/// Per kept cycle and normalised point: the cycle's number, events (frames), stance (%),
/// the point (% of the cycle), then every curve (SI; kinetics also per kg); kinetics are
/// NaN in cycles kept for the kinematics only.
pub fn cycles_table(s: &SideResult, mass: f64, points: usize) -> Table {
    let kept: Vec<usize> = (0..s.cycles.len()).filter(|&k| s.kept[k].0).collect();
    let rows = kept.len() * points;
    let mut t = Table::new();
    let per = |f: &dyn Fn(usize) -> f64| -> Vec<f64> {
        kept.iter()
            .flat_map(|&k| std::iter::repeat_n(f(k), points))
            .collect()
    };
    t.push(
        "cycle",
        Column::Integer(
            kept.iter()
                .flat_map(|&k| std::iter::repeat_n(k, points))
                .collect(),
        ),
    );
    t.numbers("start_frame", per(&|k| s.cycles[k].start));
    t.numbers("foot_off_frame", per(&|k| s.cycles[k].foot_off));
    t.numbers("end_frame", per(&|k| s.cycles[k].end));
    t.numbers("stance_percent", per(&|k| s.cycles[k].stance_percent()));
    t.numbers(
        "percent",
        (0..rows)
            .map(|r| 100.0 * (r % points) as f64 / (points - 1) as f64)
            .collect(),
    );
    for c in &s.curves {
        let mut col = vec![f64::NAN; rows];
        for (y, k) in c.per_cycle.iter().zip(&c.cycles) {
            if let Some(row) = kept.iter().position(|x| x == k) {
                col[row * points..(row + 1) * points].copy_from_slice(y);
            }
        }
        if c.quantity.is_kinetic() {
            t.numbers(curve_name(c, true), col.iter().map(|v| v / mass).collect());
        }
        t.numbers(curve_name(c, false), col);
    }
    t
}

/// Mean and SD over the cycles, per side and normalised point: `<curve>_mean`, `_sd`, and
/// `_n` (cycles) columns; kinetics per kg as well.
pub fn mean_sd_table(r: &GaitResult, points: usize) -> Table {
    let mass = r.summary.body_mass;
    let sides = &r.sides;
    let rows = sides.len() * points;
    let mut t = Table::new();
    t.push(
        "side",
        Column::Text(
            sides
                .iter()
                .flat_map(|s| std::iter::repeat_n(side_name(s.side).to_string(), points))
                .collect(),
        ),
    );
    t.numbers(
        "percent",
        (0..rows)
            .map(|r| 100.0 * (r % points) as f64 / (points - 1) as f64)
            .collect(),
    );
    let Some(first) = sides.first() else {
        return t;
    };
    for (ci, c0) in first.curves.iter().enumerate() {
        let scales: &[(bool, f64)] = if c0.quantity.is_kinetic() {
            &[(false, 1.0), (true, 1.0 / mass)]
        } else {
            &[(false, 1.0)]
        };
        for &(per_kg, k) in scales {
            let mut mean = vec![f64::NAN; rows];
            let mut sd = vec![f64::NAN; rows];
            let mut n = vec![0; rows];
            for (si, s) in sides.iter().enumerate() {
                let c = &s.curves[ci];
                for p in 0..points {
                    let row = si * points + p;
                    n[row] = c.mean_sd.n;
                    if c.mean_sd.n > 0 {
                        mean[row] = c.mean_sd.mean[p] * k;
                        sd[row] = c.mean_sd.sd[p] * k;
                    }
                }
            }
            let name = curve_name(c0, per_kg);
            t.numbers(format!("{name}_mean"), mean);
            t.numbers(format!("{name}_sd"), sd);
            if !per_kg {
                t.push(format!("{name}_n"), Column::Integer(n));
            }
        }
    }
    t
}

/// The cycle plots of `quantity`: one panel per joint (rows) and plane (columns; the power
/// one column), mean ± SD of each side in its colour against % gait cycle, each side's
/// mean stance duration marked (dashed). Angles in degrees, kinetics per kg.
pub fn cycle_figure(r: &GaitResult, quantity: Quantity, title: &str) -> Figure {
    let mass = r.summary.body_mass;
    let (scale, unit) = match quantity {
        Quantity::Angle => (180.0 / std::f64::consts::PI, "deg"),
        Quantity::Moment => (1.0 / mass, "N m/kg"),
        Quantity::Force => (1.0 / mass, "N/kg"),
        Quantity::Power => (1.0 / mass, "W/kg"),
    };
    let planes: Vec<&str> = if quantity == Quantity::Power {
        vec!["total"]
    } else {
        PLANES.to_vec()
    };
    let mut panels = Vec::new();
    for (j, joint) in JOINTS.iter().enumerate() {
        for plane in &planes {
            let mut panel = Panel {
                title: format!("{joint} {} ({plane})", quantity.name()),
                x_label: "gait cycle (%)".into(),
                y_label: format!("{} ({unit})", quantity.name()),
                ..Panel::default()
            };
            for s in &r.sides {
                let Some(c) = s.curve(j + 1, quantity, plane) else {
                    continue;
                };
                if c.mean_sd.n == 0 {
                    continue;
                }
                let color = side_color(s.side);
                let points = c.mean_sd.mean.len();
                let x: Vec<f64> = (0..points)
                    .map(|p| 100.0 * p as f64 / (points - 1) as f64)
                    .collect();
                let mean: Vec<f64> = c.mean_sd.mean.iter().map(|v| v * scale).collect();
                let sd: Vec<f64> = c.mean_sd.sd.iter().map(|v| v * scale).collect();
                panel.bands.push(Band {
                    color,
                    opacity: 0.22,
                    x: x.clone(),
                    lo: mean.iter().zip(&sd).map(|(m, s)| m - s).collect(),
                    hi: mean.iter().zip(&sd).map(|(m, s)| m + s).collect(),
                });
                let stance: Vec<f64> = c
                    .cycles
                    .iter()
                    .map(|&k| s.cycles[k].stance_percent())
                    .collect();
                if !stance.is_empty() {
                    panel.marks.push(Mark {
                        x: stance.iter().sum::<f64>() / stance.len() as f64,
                        style: Style {
                            color,
                            width: 1.5,
                            dashed: true,
                        },
                    });
                }
                panel.series.push(Series {
                    label: format!("{} (mean ± SD, {} cycles)", side_name(s.side), c.mean_sd.n),
                    style: Style {
                        color,
                        width: 2.5,
                        dashed: false,
                    },
                    x,
                    y: mean,
                });
            }
            panels.push(panel);
        }
    }
    Figure {
        width: if planes.len() == 1 { 700 } else { 1500 },
        height: 1100,
        title: title.to_string(),
        legend: true,
        rows: 3,
        cols: planes.len(),
        panels,
    }
}

/// Writes every output of `r` into `out`: `frames_<side>.csv`, `cycles_<side>.csv`,
/// `cycles_mean_sd.csv`, `summary.txt`, `cycles_{angles,moments,powers}.png`; returns the
/// files written.
///
/// # Errors
/// A file cannot be written (the message names it).
pub fn write_outputs(
    r: &GaitResult,
    name: &str,
    points: usize,
    out: &Path,
) -> Result<Vec<PathBuf>, String> {
    csv::ensure_dir(out)?;
    // the tables are independent: built and written on their own threads (the per-frame
    // tables of a long trial are large), listed in order
    let mut jobs: Vec<(String, Box<dyn Fn() -> csv::Table + Send + Sync + '_>)> = Vec::new();
    for s in &r.sides {
        let side = side_name(s.side);
        jobs.push((
            format!("frames_{side}.csv"),
            Box::new(move || frames_table(s, r.summary.rate)),
        ));
        jobs.push((
            format!("cycles_{side}.csv"),
            Box::new(move || cycles_table(s, r.summary.body_mass, points)),
        ));
    }
    jobs.push((
        "cycles_mean_sd.csv".into(),
        Box::new(move || mean_sd_table(r, points)),
    ));
    let written: Vec<Result<PathBuf, String>> = std::thread::scope(|scope| {
        let handles: Vec<_> = jobs
            .iter()
            .map(|(name, table)| scope.spawn(move || csv::write_in(out, name, &table())))
            .collect();
        handles
            .into_iter()
            .map(|h| {
                h.join()
                    .unwrap_or_else(|_| Err("a CSV writer panicked".into()))
            })
            .collect()
    });
    let mut files = written.into_iter().collect::<Result<Vec<_>, _>>()?;
    for (q, file, what) in [
        (Quantity::Angle, "cycles_angles.png", "joint angles"),
        (Quantity::Moment, "cycles_moments.png", "joint moments"),
        (Quantity::Power, "cycles_powers.png", "joint powers"),
    ] {
        let path = out.join(file);
        cycle_figure(r, q, &format!("{name}: {what} per gait cycle (mean ± SD)"))
            .save_png(&path)?;
        files.push(path);
    }
    let path = out.join("summary.txt");
    std::fs::write(&path, summary_text(r))
        .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    files.push(path);
    Ok(files)
}

/// The summary: frames, marker set, mass, per side the events and cycles, per plate the
/// contacts and frames, the stage times, then every note.
pub fn summary_text(r: &GaitResult) -> String {
    let s = &r.summary;
    let mut t = String::new();
    let _ = writeln!(
        t,
        "{} frames at {} Hz, marker set {}, body mass {:.1} kg",
        s.n_frames, s.rate, s.marker_set, s.body_mass
    );
    for (side, found, kin, kinetic) in &s.cycles {
        let events = s
            .events
            .iter()
            .find(|(x, _)| x == side)
            .map(|(_, e)| {
                e.iter()
                    .map(|(src, n)| format!("{n} from the {}", src.name()))
                    .collect::<Vec<_>>()
                    .join(", ")
            })
            .unwrap_or_default();
        let _ = writeln!(
            t,
            "{} side: events {events}; {found} cycles, {kin} kept for the kinematics, {kinetic} for the kinetics",
            side_name(*side)
        );
    }
    for p in &s.plates {
        let _ = writeln!(
            t,
            "plate {}: {} contacts ({} rejected), frames right {} left {} ambiguous {} unassigned {}{}",
            p.plate,
            p.contacts,
            p.rejected,
            p.frames[0],
            p.frames[1],
            p.frames[2],
            p.frames[3],
            if p.negated { ", load negated" } else { "" }
        );
    }
    let total: f64 = r.times.iter().map(|x| x.elapsed.as_secs_f64()).sum();
    let stages: Vec<String> = r
        .times
        .iter()
        .map(|x| format!("{} {:.1} ms", x.stage, x.elapsed.as_secs_f64() * 1e3))
        .collect();
    let _ = writeln!(
        t,
        "stages: {} (total {:.1} ms)",
        stages.join(", "),
        total * 1e3
    );
    for n in &s.notes {
        let _ = writeln!(t, "note: {n}");
    }
    t
}

/// What `kid3d run TRIAL.c3d` was asked to do.
pub struct C3dRun {
    /// The trial.
    pub trial: PathBuf,
    /// The request: marker set, sides, static trial, mass, pipeline options.
    pub request: kid3d::gait::pipeline::GaitRequest,
    /// Output folder.
    pub out: PathBuf,
}

/// Progress lines on stderr, one per stage.
struct Stderr;

impl kid3d::gait::pipeline::Observer for Stderr {
    fn stage(&self, stage: &str, elapsed: std::time::Duration) {
        eprintln!("kid3d: {stage}: {:.1} ms", elapsed.as_secs_f64() * 1e3);
    }
}

/// Runs the gait pipeline on the trial, writes the outputs and the results C3D, prints the
/// summary.
///
/// # Errors
/// The trial cannot be read or analysed, an output cannot be written.
pub fn run_c3d(req: &C3dRun, progress: &super::pipeline::Progress) -> Result<(), String> {
    let (c3d, _) = progress.step("reading the C3D", || kid3d::c3d::read(&req.trial));
    let c3d = c3d.map_err(|e| format!("cannot read {}: {e}", req.trial.display()))?;
    let observer: &dyn kid3d::gait::pipeline::Observer = if progress.quiet {
        &kid3d::gait::pipeline::Silent
    } else {
        &Stderr
    };
    let result = kid3d::gait::pipeline::analyse_c3d(&c3d, &req.request, observer)
        .map_err(|e| format!("{}: {e}", req.trial.display()))?;
    let name = req
        .trial
        .file_stem()
        .map_or_else(|| "trial".into(), |s| s.to_string_lossy().into_owned());
    let (files, _) = progress.step("writing CSV files and plots", || {
        write_outputs(&result, &name, req.request.options.points, &req.out)
    });
    let mut files = files?;
    let (written, _) = progress.step("writing the results C3D", || {
        let (out, _) =
            kid3d::gait::output::results_c3d(&c3d, &result).map_err(|e| e.to_string())?;
        let path = req.out.join(format!("{name}_kid3d.c3d"));
        kid3d::c3d::write(&out, &path).map_err(|e| e.to_string())?;
        Ok::<_, String>(path)
    });
    files.push(written?);
    print!("{}", summary_text(&result));
    super::report::print_files(&req.out, &files);
    Ok(())
}
