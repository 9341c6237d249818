//! The demo's C3D route: the embedded synthetic trial written as a C3D file (its markers,
//! events and subject, and a force plate synthesized from its true ground reaction,
//! [`kid3d::gait_batch::synthetic_c3d`]), read back and run through the gait pipeline
//! ([`analyse`]: the plates given to the foot, events and cycles from the file, SSS, GC,
//! joint power, cycles normalised) into the files `kid3d run TRIAL.c3d` writes (the same
//! writers: [`super::gait::write_outputs`]), and the cycle-mean sagittal joint moments
//! against the truth and the MAT route.
//!
//! By construction, as `crates/gait/tests/synthetic_pipeline.rs`: segments 1–4 are the
//! embedded trial's (its `Q` and inertial parameters, what the MAT route reads), so that
//! the two routes differ only by what the file carries (the markers for the feet, the
//! events, the plate's load in single floats, its contact threshold). The marker model
//! would estimate the inertial parameters by regression instead of the synthetic
//! subject's own, and the table would measure that estimate rather than the route.

use std::path::{Path, PathBuf};

use nalgebra::Vector3;

use kid3d::gait::normalise::{mean_sd, normalise};
use kid3d::gait::pipeline::{GaitOptions, GaitResult, JOINTS, Silent, analyse};
use kid3d::gait::synthesize::known_right_side;
use kid3d::model::{MarkerSet, MarkerTrajectories};
use kid3d::synth::{DEFAULT_SEED, SyntheticTrial, Truth};

use super::csv;
use super::pipeline::{Progress, ms};

/// The points of a normalised cycle.
const POINTS: usize = 101;

/// One joint's row of the table: the C3D route's cycle-mean sagittal moment (ICS `z`,
/// N m) against the truth's over the same cycles, and the C3D route against the MAT route
/// frame by frame.
#[derive(Clone, Debug, PartialEq)]
pub struct GaitRow {
    /// `"ankle"`, `"knee"`, `"hip"`.
    pub joint: &'static str,
    /// The joint's amplitude `max |M_true|` over the frames (N m, the norm of the ICS
    /// moment): the scale of the percentages, as in `tests/synth_invdyn.rs`.
    pub peak: f64,
    /// RMS over the normalised points of C3D route − truth (cycle means, N m).
    pub rms: f64,
    /// Its largest absolute value (N m).
    pub max: f64,
    /// `max |M_C3D − M_MAT|` over frames and components (ICS, N m), when the MAT route's
    /// SSS/GC moments are given.
    pub vs_mat: Option<f64>,
    /// The MAT route's `max |M|` (N m), the scale of `vs_mat`.
    pub mat_peak: Option<f64>,
}

fn cycle_mean(series: &[f64], cycles: &[(f64, f64)]) -> Vec<f64> {
    let curves: Vec<Vec<f64>> = cycles
        .iter()
        .filter_map(|&(a, b)| normalise(series, a, b, POINTS).ok())
        .collect();
    mean_sd(&curves).mean
}

/// The table's rows from the C3D route's result `r` (right side), the truth, and the MAT
/// route's ICS moments per joint (1..=3) when given.
pub fn gait_rows(
    r: &GaitResult,
    truth: &Truth,
    mat: Option<&[Vec<Vector3<f64>>; 3]>,
) -> Vec<GaitRow> {
    let Some(side) = r.sides.first() else {
        return Vec::new();
    };
    let cycles: Vec<(f64, f64)> = side.kinetic_cycles().map(|c| (c.start, c.end)).collect();
    (0..3)
        .map(|j| {
            let ours: Vec<f64> = side.moments_ics[j].iter().map(|m| m.z).collect();
            let exact: Vec<f64> = truth.joints[j + 1].moment.iter().map(|m| m.z).collect();
            let (a, b) = (cycle_mean(&ours, &cycles), cycle_mean(&exact, &cycles));
            let d: Vec<f64> = a.iter().zip(&b).map(|(x, y)| x - y).collect();
            let rms = (d.iter().map(|x| x * x).sum::<f64>() / d.len().max(1) as f64).sqrt();
            let max = d.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            let peak = truth.joints[j + 1]
                .moment
                .iter()
                .fold(0.0f64, |m, x| m.max(x.norm()));
            let (vs_mat, mat_peak) = match mat {
                Some(m) => {
                    let e = side.moments_ics[j]
                        .iter()
                        .zip(&m[j])
                        .filter(|(x, _)| x.iter().all(|v| v.is_finite()))
                        .fold(0.0f64, |e, (x, y)| e.max((x - y).amax()));
                    let p = m[j].iter().fold(0.0f64, |p, y| p.max(y.amax()));
                    (Some(e), Some(p))
                }
                None => (None, None),
            };
            GaitRow {
                joint: JOINTS[j],
                peak,
                rms,
                max,
                vs_mat,
                mat_peak,
            }
        })
        .collect()
}

/// The C3D route into `out/gait`: writes the synthesized C3D, the pipeline's CSV files,
/// plots, summary and results C3D, prints the table; returns the folder and its files.
///
/// # Errors
/// A file cannot be written, or the pipeline fails on the trial (neither happens on the
/// embedded trial).
pub fn gait_route(
    out: &Path,
    synthetic: &SyntheticTrial,
    mat: Option<&[Vec<Vector3<f64>>; 3]>,
    progress: &Progress,
) -> Result<(PathBuf, Vec<PathBuf>), String> {
    let truth = &synthetic.truth;
    let dir = out.join("gait");
    csv::ensure_dir(&dir)?;
    let (c3d, made) = progress.step("synthetic C3D with a force plate", || {
        kid3d::gait_batch::synthetic_c3d(DEFAULT_SEED)
    });
    let c3d = c3d.map_err(|e| format!("the synthetic C3D: {e}"))?;
    let input = dir.join("synthetic_gait.c3d");
    kid3d::c3d::write(&c3d, &input).map_err(|e| format!("{}: {e}", input.display()))?;
    // the route a user's file takes: read from the disk
    let c3d = kid3d::c3d::read(&input).map_err(|e| format!("{}: {e}", input.display()))?;
    let options = GaitOptions::default();
    let (r, took) = progress.step("gait pipeline on the C3D", || {
        let set = MarkerSet::bundled("toolbox-gait").map_err(|e| e.to_string())?;
        let motion = MarkerTrajectories::from_c3d(&c3d).map_err(|e| e.to_string())?;
        analyse(
            &c3d,
            &motion,
            vec![known_right_side(
                &synthetic.trial,
                // the subject's whole mass (the file's PROCESSING:Bodymass), for the outputs per kg
                kid3d::synth::model::GaitModel::standard().subject.mass,
                "the synthetic subject",
            )],
            &set,
            &options,
            &Silent,
        )
        .map_err(|e| e.to_string())
    });
    let r = r.map_err(|e| format!("{}: {e}", input.display()))?;
    let mut files = vec![input];
    files.extend(super::gait::write_outputs(
        &r,
        "synthetic_gait",
        options.points,
        &dir,
    )?);
    let (results, _) =
        kid3d::gait::output::results_c3d(&c3d, &r).map_err(|e| format!("results C3D: {e}"))?;
    let path = dir.join("synthetic_gait_kid3d.c3d");
    kid3d::c3d::write(&results, &path).map_err(|e| format!("{}: {e}", path.display()))?;
    files.push(path);

    let (found, kinetic) = r
        .summary
        .cycles
        .first()
        .map_or((0, 0), |&(_, found, _, kinetic)| (found, kinetic));
    println!(
        "The same trial as a C3D file (its markers and events, and a force plate synthesized \
         from its true ground reaction; made in {:.0} ms) through the gait pipeline of `kid3d \
         run` (SSS, GC, fc = 6 Hz; segments 1-4 the MAT route's, by construction) in {:.0} \
         ms: {found} cycles, {kinetic} kept for the kinetics. Cycle-mean sagittal moment (ICS z, N m) against the truth over those \
         cycles (% of the joint's amplitude max |M_true|), and the C3D route against the MAT \
         route (SSS, GC) frame by frame (% of its max |M|):",
        ms(made),
        ms(took)
    );
    println!(
        "{:<10} {:>11} | {:>20} | {:>20} | {:>22}",
        "joint", "amplitude", "RMS vs truth", "max vs truth", "max vs MAT route"
    );
    for row in gait_rows(&r, truth, mat) {
        let pct = |x: f64| 100.0 * x / row.peak.max(f64::MIN_POSITIVE);
        let mat = match (row.vs_mat, row.mat_peak) {
            (Some(e), Some(p)) => format!("{e:.3} N m ({:.2} %)", 100.0 * e / p),
            _ => "-".into(),
        };
        println!(
            "gait {:<5} {:>7.1} N m | {:>9.2} N m ({:>4.1} %) | {:>9.2} N m ({:>4.1} %) | {mat:>22}",
            row.joint,
            row.peak,
            row.rms,
            pct(row.rms),
            row.max,
            pct(row.max),
        );
    }
    Ok((dir, files))
}
