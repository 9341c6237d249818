//! `kid3d run`: the chain on the user's `Segment.mat` and `Joint.mat`.

use std::path::{Path, PathBuf};

use kid3d::invdyn::{Method, Options};
use kid3d::mbo::Chain;
use kid3d::rigid::Compat;

use super::csv;
use super::pipeline::{self, Progress};
use super::report;

/// Joint names of a lower limb (joints 1..=3).
pub const LOWER: [&str; 3] = ["ankle", "knee", "hip"];
/// Joint names of an upper limb (joints 1..=3).
pub const UPPER: [&str; 3] = ["wrist", "elbow", "shoulder"];

/// What `kid3d run` was asked to do.
pub struct RunRequest {
    /// `Segment.mat`.
    pub segment: PathBuf,
    /// `Joint.mat`.
    pub joint: PathBuf,
    /// Joint models of the multibody optimisation (`None`: no optimisation).
    pub chain: Option<Chain>,
    /// Inverse-dynamics methods.
    pub methods: Vec<Method>,
    /// Sampling frequency (Hz).
    pub f: f64,
    /// Cut-off frequency (Hz), `None` for no filtering.
    pub fc: Option<f64>,
    /// Correct or toolbox-compatible formulas.
    pub compat: Compat,
    /// Joint names for the CSV columns.
    pub names: [&'static str; 3],
    /// Output folder.
    pub out: PathBuf,
}

fn check_file(what: &str, path: &Path) -> Result<(), String> {
    if path.is_file() {
        Ok(())
    } else if path.exists() {
        Err(format!("{what} {} is not a file", path.display()))
    } else {
        Err(format!("{what} {} does not exist", path.display()))
    }
}

/// Runs the chain, writes the CSV files and prints the summary.
///
/// # Errors
/// Bad options, a missing or unreadable file, a failed step, an unwritable output.
pub fn run(req: &RunRequest, progress: &Progress) -> Result<(), String> {
    let options = Options::default()
        .with_f(req.f)
        .with_fc(req.fc)
        .with_compat(req.compat);
    options.validate().map_err(|e| e.to_string())?;
    if req.methods.is_empty() {
        return Err("no inverse-dynamics method given".into());
    }
    check_file("segment file", &req.segment)?;
    check_file("joint file", &req.joint)?;
    let (trial, _) = progress.step("reading the trial", || {
        kid3d::mat::load_trial(&req.segment, &req.joint)
    });
    let trial = trial.map_err(|e| format!("cannot read the trial: {e}"))?;
    let output = pipeline::run(trial, req.chain, &req.methods, &options, progress)
        .map_err(|e| e.to_string())?;

    let time: Vec<f64> = (0..output.trial.n_frames())
        .map(|k| k as f64 / req.f)
        .collect();
    csv::ensure_dir(&req.out)?;
    let (files, _) = progress.step("writing the CSV files", || {
        let mut files = vec![csv::write_in(
            &req.out,
            &format!("kinematics_{}.csv", output.model),
            &csv::kinematics_table(&time, &req.names, &output.kinematics),
        )?];
        for m in &output.dynamics {
            files.push(csv::write_in(
                &req.out,
                &format!("dynamics_{}_{}.csv", output.model, m.method.name()),
                &csv::dynamics_table(&time, &req.names, &m.result),
            )?);
        }
        if let Some(mbo) = &output.mbo {
            files.push(csv::write_in(
                &req.out,
                &format!("mbo_{}.csv", output.model),
                &csv::mbo_table(&time, &mbo.report),
            )?);
        }
        Ok::<_, String>(files)
    });
    let files = files?;
    report::print_run(&output, &req.names);
    report::print_files(&req.out, &files);
    Ok(())
}
