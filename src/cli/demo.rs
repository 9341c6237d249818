//! `kid3d demo`: the whole chain on the embedded synthetic gait trial, for every joint model
//! and inverse-dynamics method, against the exact answers.

use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use nalgebra::Vector3;

use kid3d::invdyn::{Method, Options};
use kid3d::mbo::Chain;
use kid3d::synth::{DEFAULT_SEED, Truth, synthetic_gait};

use super::csv::{self, Table};
use super::metrics::{JOINTS, ModelMetrics, Split, evaluate};
use super::pipeline::{self, PipelineOutput, Progress, ms};
use super::plot::{Figure, PALETTE, Panel, Rgb, Series, Style};
use super::report;

/// The model choices of the demonstration, in order.
pub const MODELS: [Option<Chain>; 4] = [None, Some(Chain::Nnn), Some(Chain::Sss), Some(Chain::Uhs)];

/// Runs the demonstration and prints its report; CSV files and PNG plots go to `out`.
///
/// # Errors
/// The output folder or a file cannot be written.
pub fn demo(out: &Path, progress: &Progress) -> Result<(), String> {
    let (synthetic, synth_time) =
        progress.step("synthetic gait trial", || synthetic_gait(DEFAULT_SEED));
    let truth = &synthetic.truth;
    let options = Options::default().with_f(truth.rate);
    csv::ensure_dir(out)?;
    let mut files = vec![csv::write_in(out, "truth.csv", &truth_table(truth))?];
    let mut metrics = Vec::new();
    let mut outputs = Vec::new();
    for chain in MODELS {
        let run = pipeline::run(
            synthetic.trial.clone(),
            chain,
            &Method::ALL,
            &options,
            progress,
        );
        match run {
            Ok(output) => {
                files.extend(write_outputs(out, &truth.time, &output)?);
                metrics.push(evaluate(&output, truth));
                outputs.push(output);
            }
            Err(e) => {
                eprintln!("kid3d: warning: {e}");
                metrics.push(ModelMetrics {
                    model: pipeline::model_name(chain),
                    mbo: None,
                    joints: Err(e.to_string()),
                    times: Vec::new(),
                });
            }
        }
    }
    let (plots, plot_time) = progress.step("plots", || write_plots(out, truth, &outputs));
    files.extend(plots?);
    println!(
        "Synthetic gait trial (seed {DEFAULT_SEED}): {} gait cycles, {} frames at {} Hz, made \
         in {:.1} ms; inverse dynamics with fc = {} Hz, correct (non-toolbox) formulas.",
        truth.heel_strikes.len().saturating_sub(1),
        truth.time.len(),
        truth.rate,
        ms(synth_time),
        options.fc.unwrap_or(f64::NAN),
    );
    println!(
        "The subject's true joints: a universal ankle and a hinge knee on the axes the UHS \
         model derives (their fixed angles in the truth's rows below), a spherical hip; \
         every joint centre coincident."
    );
    println!();
    report::print_demo(&metrics, &Split::of(truth));
    println!();
    report::print_files(out, &files);
    println!("(plots drawn in {:.0} ms)", ms(plot_time));
    println!();
    // the C3D route, against the MAT route's SSS/GC moments
    let mat: Option<[Vec<Vector3<f64>>; 3]> = outputs
        .iter()
        .find(|o| o.model == "SSS")
        .and_then(|o| o.dynamics.iter().find(|m| m.method == Method::GC))
        .map(|m| std::array::from_fn(|j| m.result.joints[j + 1].moment.clone()));
    let (dir, gait_files) = super::demo_gait::gait_route(out, &synthetic, mat.as_ref(), progress)?;
    println!();
    report::print_files(&dir, &gait_files);
    Ok(())
}

/// Kinematics, dynamics per method and MBO report of one model, as CSV files in `out`.
fn write_outputs(out: &Path, time: &[f64], o: &PipelineOutput) -> Result<Vec<PathBuf>, String> {
    let mut files = vec![csv::write_in(
        out,
        &format!("kinematics_{}.csv", o.model),
        &csv::kinematics_table(time, &JOINTS, &o.kinematics),
    )?];
    for m in &o.dynamics {
        files.push(csv::write_in(
            out,
            &format!("dynamics_{}_{}.csv", o.model, m.method.name()),
            &csv::dynamics_table(time, &JOINTS, &m.result),
        )?);
    }
    if let Some(mbo) = &o.mbo {
        files.push(csv::write_in(
            out,
            &format!("mbo_{}.csv", o.model),
            &csv::mbo_table(time, &mbo.report),
        )?);
    }
    Ok(files)
}

/// Image size of the figures (pixels).
const FIGURE_SIZE: (usize, usize) = (1200, 900);

/// The truth's curve in every panel: black, dashed, on top.
const TRUTH_STYLE: Style = Style {
    color: Rgb::BLACK,
    width: 2.0,
    dashed: true,
};

/// A curve of `component` of `values` over `time`, scaled by `scale`.
fn curve(
    label: &str,
    style: Style,
    time: &[f64],
    values: &[Vector3<f64>],
    component: usize,
    scale: f64,
) -> Series {
    Series {
        label: label.to_string(),
        style,
        x: time.to_vec(),
        y: values.iter().map(|v| v[component] * scale).collect(),
    }
}

/// The 3 x 3 figure `title`, a panel per joint (rows) and component (columns, named by
/// `components`), each with the curves `curves(joint, component)` and last the truth's
/// `truth(joint)` scaled by `scale`, against `time`.
fn joint_figure<'t>(
    title: String,
    components: [&str; 3],
    y_label: &str,
    time: &[f64],
    scale: f64,
    truth: impl Fn(usize) -> &'t [Vector3<f64>],
    curves: impl Fn(usize, usize) -> Vec<Series>,
) -> Figure {
    let mut panels = Vec::new();
    for (k, joint) in JOINTS.iter().enumerate() {
        let exact = truth(k);
        for (c, name) in components.iter().enumerate() {
            let mut series = curves(k, c);
            series.push(curve("truth", TRUTH_STYLE, time, exact, c, scale));
            panels.push(Panel {
                title: format!("{joint} {name}"),
                x_label: "time (s)".to_string(),
                y_label: y_label.to_string(),
                series,
                ..Panel::default()
            });
        }
    }
    Figure {
        width: FIGURE_SIZE.0,
        height: FIGURE_SIZE.1,
        title,
        legend: true,
        rows: 3,
        cols: 3,
        panels,
    }
}

/// The figures, as PNG files in `out`: `angles.png`, the JCS angles of every model against
/// the truth, and per model `moments_<model>.png`, the ICS moments of every method against
/// the truth.
///
/// # Errors
/// A file cannot be written.
pub fn write_plots(
    out: &Path,
    truth: &Truth,
    outputs: &[PipelineOutput],
) -> Result<Vec<PathBuf>, String> {
    let time = &truth.time;
    let deg = 180.0 / PI;
    let model_styles: Vec<(String, Style)> = outputs
        .iter()
        .enumerate()
        .map(|(i, o)| {
            let style = Style {
                color: PALETTE[i % PALETTE.len()],
                width: 2.0,
                dashed: false,
            };
            (o.model.to_string(), style)
        })
        .collect();
    let angles = joint_figure(
        "Synthetic gait: joint angles (JCS) by joint model, against the truth".to_string(),
        ["theta1", "theta2", "theta3"],
        "angle (deg)",
        time,
        deg,
        |k| &truth.joints[k + 1].angles,
        |k, c| {
            outputs
                .iter()
                .zip(&model_styles)
                .map(|(o, (label, style))| {
                    curve(label, *style, time, &o.kinematics[k].angles, c, deg)
                })
                .collect()
        },
    );
    let mut figures = vec![(out.join("angles.png"), angles)];
    for o in outputs {
        // the methods agree closely: wide to narrow, so that each stays visible
        let method_styles: Vec<(String, Style)> = o
            .dynamics
            .iter()
            .enumerate()
            .map(|(i, m)| {
                let style = Style {
                    color: PALETTE[i % PALETTE.len()],
                    width: (7.5 - 2.0 * i as f64).max(1.5),
                    dashed: false,
                };
                (m.method.name().to_string(), style)
            })
            .collect();
        let figure = joint_figure(
            format!(
                "Synthetic gait, model {}: joint moments (ICS, at rP of the distal segment) by method",
                o.model
            ),
            ["M_x", "M_y", "M_z"],
            "moment (N m)",
            time,
            1.0,
            |k| &truth.joints[k + 1].moment,
            |k, c| {
                o.dynamics
                    .iter()
                    .zip(&method_styles)
                    .map(|(m, (label, style))| {
                        curve(label, *style, time, &m.result.joints[k + 1].moment, c, 1.0)
                    })
                    .collect()
            },
        );
        figures.push((out.join(format!("moments_{}.png", o.model)), figure));
    }
    // drawn and encoded in parallel
    std::thread::scope(|scope| {
        let jobs: Vec<_> = figures
            .iter()
            .map(|(path, figure)| scope.spawn(move || figure.save_png(path)))
            .collect();
        jobs.into_iter().try_for_each(|job| {
            job.join()
                .map_err(|_| "drawing a figure panicked".to_string())?
        })
    })?;
    Ok(figures.into_iter().map(|(path, _)| path).collect())
}

/// The exact joint angles, displacements, forces and moments (ICS) per frame.
fn truth_table(truth: &Truth) -> Table {
    let mut t = Table::new();
    csv::frame_columns(&mut t, &truth.time);
    for (name, j) in JOINTS.iter().zip(&truth.joints[1..]) {
        t.vectors_scaled(
            name,
            ["theta1", "theta2", "theta3"],
            "deg",
            &j.angles,
            180.0 / PI,
        );
        t.vectors(name, ["d1", "d2", "d3"], "m", &j.displacements);
        t.vectors(&format!("{name}_F"), ["x", "y", "z"], "N", &j.force);
        t.vectors(&format!("{name}_M"), ["x", "y", "z"], "Nm", &j.moment);
    }
    t
}
