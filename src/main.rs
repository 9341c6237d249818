//! The `kid3d` command-line program.

mod cli;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand, ValueEnum};

use kid3d::invdyn::Method;
use kid3d::mbo::Chain;
use kid3d::natcoord::joints::joint_kinematics;
use kid3d::rigid::Compat;

use cli::pipeline::Progress;
use cli::run::{LOWER, RunRequest, UPPER};

/// Kinematics and inverse dynamics in 3D for human limbs (natural coordinates).
#[derive(Parser)]
#[command(name = "kid3d", version, about, long_about = None)]
struct Cli {
    /// No progress lines on stderr.
    #[arg(short, long, global = true)]
    quiet: bool,
    #[command(subcommand)]
    command: Command,
}

/// Joint models of the multibody optimisation.
#[derive(Clone, Copy, ValueEnum)]
enum ModelArg {
    /// No optimisation: the input natural coordinates as they are.
    #[value(name = "none")]
    None,
    /// No joint constraint.
    #[value(name = "NNN")]
    Nnn,
    /// Spherical ankle/wrist, knee/elbow, hip/shoulder.
    #[value(name = "SSS")]
    Sss,
    /// Universal ankle, hinge knee, spherical hip (lower limb).
    #[value(name = "UHS")]
    Uhs,
    /// Universal wrist and elbow, spherical shoulder (upper limb).
    #[value(name = "UUS")]
    Uus,
}

impl ModelArg {
    fn chain(self) -> Option<Chain> {
        match self {
            ModelArg::None => None,
            ModelArg::Nnn => Some(Chain::Nnn),
            ModelArg::Sss => Some(Chain::Sss),
            ModelArg::Uhs => Some(Chain::Uhs),
            ModelArg::Uus => Some(Chain::Uus),
        }
    }
}

/// Inverse-dynamics methods.
#[derive(Clone, Copy, ValueEnum)]
enum MethodArg {
    /// Generalized (natural) coordinates.
    #[value(name = "GC")]
    Gc,
    /// Vectors and Euler angles.
    #[value(name = "VE")]
    Ve,
    /// Homogeneous matrices.
    #[value(name = "HM")]
    Hm,
    /// Wrenches and quaternions.
    #[value(name = "WQ")]
    Wq,
}

impl MethodArg {
    fn method(self) -> Method {
        match self {
            MethodArg::Gc => Method::GC,
            MethodArg::Ve => Method::VE,
            MethodArg::Hm => Method::HM,
            MethodArg::Wq => Method::WQ,
        }
    }
}

/// Which formulas the inverse dynamics uses.
#[derive(Clone, Copy, ValueEnum)]
enum CompatArg {
    /// The correct formulas.
    Correct,
    /// Reproduce the July 2016 toolbox, defects included.
    Toolbox,
}

/// Limb, for the joint names of the output.
#[derive(Clone, Copy, ValueEnum)]
enum Limb {
    /// Ankle, knee, hip.
    Lower,
    /// Wrist, elbow, shoulder.
    Upper,
}

#[derive(Subcommand)]
#[allow(clippy::large_enum_variant)] // parsed once
enum Command {
    /// The whole chain on the embedded synthetic gait trial, against its exact answers.
    ///
    /// Every joint model (none, NNN, SSS, UHS) and inverse-dynamics method (VE, HM, WQ, GC);
    /// prints angle ranges, peak moments, spreads, errors and timings; writes CSV files and
    /// PNG plots (joint angles by model, joint moments by method, against the truth).
    Demo {
        /// Output folder of the CSV files and PNG plots.
        #[arg(long, default_value = "kid3d-out")]
        out: PathBuf,
    },
    /// Multibody optimisation, joint kinematics and inverse dynamics of a trial, to CSV.
    ///
    /// `kid3d run TRIAL.c3d`: the gait pipeline on a C3D trial (markers to segments, force
    /// plates to feet, events and cycles, optimisation, inverse dynamics, joint power):
    /// CSV files per frame and per normalised cycle, PNG cycle plots, and a copy of the C3D
    /// with the results as point channels.
    ///
    /// `kid3d run SEGMENT.mat JOINT.mat`: the toolbox's Segment.mat and Joint.mat; the CSV
    /// files hold the joint angles and displacements, the joint forces and moments (ICS
    /// and JCS) per method and the optimisation's per-frame report.
    Run {
        /// The C3D trial, or the toolbox's Segment.mat (struct array `Segment`).
        segment: PathBuf,
        /// The toolbox's Joint.mat (struct array `Joint`); not with a C3D trial.
        joint: Option<PathBuf>,
        /// C3D: the marker set, a bundled name or a TOML file (default: guessed from the
        /// labels).
        #[arg(long)]
        markerset: Option<String>,
        /// C3D: a static trial (C3D) for the calibration of the segments.
        #[arg(long = "static")]
        static_trial: Option<PathBuf>,
        /// C3D: the body mass (kg), else the file's.
        #[arg(long)]
        mass: Option<f64>,
        /// C3D: the sides analysed (right, left, both).
        #[arg(long, default_value = "both")]
        side: String,
        /// C3D: the subject whose markers are used (labels `subject:…`).
        #[arg(long)]
        subject: Option<String>,
        /// C3D: the marker diameter (m), when the file does not give it (Plug-in Gait's
        /// knee and ankle centres need it; Vicon's default markers are 0.014 m).
        #[arg(long)]
        marker_diameter: Option<f64>,
        /// C3D: the hip joint centre method: harrington (default), davis, plug-in-gait.
        #[arg(long)]
        hip: Option<String>,
        /// Joint models of the multibody optimisation.
        #[arg(long, value_enum, ignore_case = true, default_value = "SSS")]
        model: ModelArg,
        /// Inverse-dynamics methods (comma-separated).
        #[arg(
            long,
            value_enum,
            ignore_case = true,
            value_delimiter = ',',
            default_value = "GC"
        )]
        method: Vec<MethodArg>,
        /// Sampling frequency (Hz) of the MAT trial (a C3D file gives its own).
        #[arg(long, default_value_t = 100.0)]
        f: f64,
        /// Cut-off frequency of the low-pass filter (Hz), below f/2.
        #[arg(long, default_value_t = 6.0, conflicts_with = "no_filter")]
        fc: f64,
        /// No low-pass filtering (data already smooth).
        #[arg(long)]
        no_filter: bool,
        /// C3D: start each frame's optimisation from the previous frame's optimum (the same
        /// optimum within the solver's tolerance, in fewer iterations; default: from the
        /// marker model's, as the toolbox).
        #[arg(long)]
        warm_start: bool,
        /// `toolbox` reproduces the July 2016 toolbox, defects included.
        #[arg(long, value_enum, default_value = "correct")]
        compat: CompatArg,
        /// Joint names in the output (default: upper with --model UUS, lower otherwise).
        #[arg(long, value_enum)]
        limb: Option<Limb>,
        /// Output folder of the CSV files.
        #[arg(long, default_value = "kid3d-out")]
        out: PathBuf,
    },
    /// The range of each JCS angle (deg) of a trial folder's Segment.mat and Joint.mat.
    Kinematics {
        /// Folder holding Segment.mat and Joint.mat.
        dir: PathBuf,
    },
    /// The gait pipeline over many C3D trials, into one table of cycles.
    ///
    /// Every C3D file under the directories (or matching the glob patterns) is a trial;
    /// static trials (by a manifest, `SUBJECTS:IS_STATIC`, "static" in the name, or fewer
    /// frames than --static-frames) calibrate the motion trials of their session. The
    /// trials run in parallel; a trial that fails is reported in trials.csv and the batch
    /// goes on; a rerun into the same --out skips the trials already done (same content,
    /// static and settings) unless --force. Writes trials, cycles (long format), scalars
    /// and peaks as CSV and Parquet.
    Batch {
        /// Directories, C3D files or glob patterns (quote them: "data/**/*.c3d").
        #[arg(required = true)]
        inputs: Vec<String>,
        /// Output folder of the tables (and of the previous run, for reruns).
        #[arg(long)]
        out: PathBuf,
        /// Trials at once (default: one per core).
        #[arg(long)]
        jobs: Option<usize>,
        /// Redo every trial, even those the previous run in --out has done.
        #[arg(long)]
        force: bool,
        /// CSV manifest: columns path, kind (motion/static), static, subject, session.
        #[arg(long)]
        manifest: Option<PathBuf>,
        /// Files with fewer frames than this are static trials.
        #[arg(long, default_value_t = 10)]
        static_frames: usize,
        /// Marker set: a bundled name or a TOML file (default: guessed from each file).
        #[arg(long)]
        markerset: Option<String>,
        /// Joint models of the multibody optimisation.
        #[arg(long, value_enum, ignore_case = true, default_value = "SSS")]
        model: ModelArg,
        /// Inverse-dynamics method.
        #[arg(long, value_enum, ignore_case = true, default_value = "GC")]
        method: MethodArg,
        /// Cut-off frequency of the low-pass filter (Hz).
        #[arg(long, default_value_t = 6.0, conflicts_with = "no_filter")]
        fc: f64,
        /// No low-pass filtering.
        #[arg(long)]
        no_filter: bool,
        /// CSV files only (no Parquet).
        #[arg(long)]
        no_parquet: bool,
    },
    /// Writes generated trials for scale tests of `kid3d batch`: copies of the embedded
    /// synthetic trial as C3D files, perturbed, some broken.
    #[command(hide = true)]
    BatchGen {
        /// Output folder.
        out: PathBuf,
        /// Trials.
        #[arg(long, default_value_t = 1000)]
        trials: usize,
        /// Seed of the perturbations.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Subjects (directories P001 …).
        #[arg(long, default_value_t = 10)]
        subjects: usize,
        /// Marker noise (m, standard deviation).
        #[arg(long, default_value_t = 0.0005)]
        noise: f64,
        /// Every k-th trial has a marker gap (0: none).
        #[arg(long, default_value_t = 3)]
        gap_every: usize,
        /// Every k-th trial is broken (0: none).
        #[arg(long, default_value_t = 50)]
        broken_every: usize,
    },
    /// C3D motion-capture files.
    C3d {
        #[command(subcommand)]
        action: C3dAction,
    },
}

#[derive(Subcommand)]
enum C3dAction {
    /// What a C3D file holds: rates, frames, labels and units, analog channels, force
    /// platforms (type, corners, channels), events, subject parameters, and the reader's
    /// warnings.
    Info {
        /// The C3D file.
        file: PathBuf,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("kid3d: error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> Result<(), Box<dyn std::error::Error>> {
    let progress = Progress { quiet: cli.quiet };
    match cli.command {
        Command::Demo { out } => Ok(cli::demo::demo(&out, &progress)?),
        Command::Run {
            segment,
            joint,
            markerset,
            static_trial,
            mass,
            side,
            subject,
            marker_diameter,
            hip,
            model,
            method,
            f,
            fc,
            no_filter,
            warm_start,
            compat,
            limb,
            out,
        } => {
            let is_c3d = segment
                .extension()
                .is_some_and(|e| e.eq_ignore_ascii_case("c3d"));
            if is_c3d {
                if let Some(j) = joint {
                    return Err(format!(
                        "a C3D trial takes no second file ({} given)",
                        j.display()
                    )
                    .into());
                }
                let [method] = method[..] else {
                    return Err("the gait pipeline takes one inverse-dynamics method".into());
                };
                let sides = kid3d::model::Sides::parse(&side)
                    .ok_or_else(|| format!("--side {side}: expected right, left or both"))?;
                let mut model_request = kid3d::model::C3dRequest::default().sides(sides);
                if let Some(m) = &markerset {
                    model_request = model_request.markerset(m);
                }
                if let Some(sub) = &subject {
                    model_request = model_request.subject(sub);
                }
                if let Some(kg) = mass {
                    let o = model_request.options.clone().body_mass(kg);
                    model_request = model_request.options(o);
                }
                if let Some(d) = marker_diameter {
                    let mut o = model_request.options.clone();
                    o.subject.marker_diameter = Some(d);
                    model_request = model_request.options(o);
                }
                if let Some(h) = &hip {
                    use kid3d::model::centres::HipRegression;
                    let method = match h.to_ascii_lowercase().as_str() {
                        "harrington" => HipRegression::Harrington,
                        "davis" => HipRegression::Davis,
                        "plug-in-gait" | "pig" => HipRegression::PlugInGait,
                        _ => {
                            return Err(format!(
                                "--hip {h}: expected harrington, davis or plug-in-gait"
                            )
                            .into());
                        }
                    };
                    let o = model_request
                        .options
                        .clone()
                        .hip(kid3d::model::HipMethod::Regression(method));
                    model_request = model_request.options(o);
                }
                if let Some(st) = &static_trial {
                    model_request = model_request.static_path(st)?;
                }
                let options = kid3d::gait::pipeline::GaitOptions {
                    chain: model.chain(),
                    method: method.method(),
                    fc: (!no_filter).then_some(fc),
                    compat: match compat {
                        CompatArg::Correct => Compat::Correct,
                        CompatArg::Toolbox => Compat::Toolbox2016,
                    },
                    warm_start,
                    ..Default::default()
                };
                let run = cli::gait::C3dRun {
                    trial: segment,
                    request: kid3d::gait::pipeline::GaitRequest {
                        model: model_request,
                        options,
                    },
                    out,
                };
                return Ok(cli::gait::run_c3d(&run, &progress)?);
            }
            let Some(joint) = joint else {
                return Err("kid3d run takes TRIAL.c3d, or SEGMENT.mat JOINT.mat".into());
            };
            let upper = match limb {
                Some(l) => matches!(l, Limb::Upper),
                None => matches!(model, ModelArg::Uus),
            };
            let request = RunRequest {
                segment,
                joint,
                chain: model.chain(),
                methods: method.into_iter().map(MethodArg::method).collect(),
                f,
                fc: (!no_filter).then_some(fc),
                compat: match compat {
                    CompatArg::Correct => Compat::Correct,
                    CompatArg::Toolbox => Compat::Toolbox2016,
                },
                names: if upper { UPPER } else { LOWER },
                out,
            };
            Ok(cli::run::run(&request, &progress)?)
        }
        Command::Batch {
            inputs,
            out,
            jobs,
            force,
            manifest,
            static_frames,
            markerset,
            model,
            method,
            fc,
            no_filter,
            no_parquet,
        } => {
            let job = kid3d::gait_batch::GaitJob {
                markerset: match markerset {
                    Some(m) => kid3d::model::c3d::MarkerSetChoice::Named(m),
                    None => kid3d::model::c3d::MarkerSetChoice::Guess,
                },
                options: kid3d::gait::pipeline::GaitOptions {
                    chain: model.chain(),
                    method: method.method(),
                    fc: (!no_filter).then_some(fc),
                    ..Default::default()
                },
            };
            let request = cli::batch::BatchRequest {
                inputs,
                out,
                jobs,
                force,
                manifest,
                static_frames,
                parquet: !no_parquet,
                job,
                quiet: cli.quiet,
            };
            Ok(cli::batch::run(&request)?)
        }
        Command::BatchGen {
            out,
            trials,
            seed,
            subjects,
            noise,
            gap_every,
            broken_every,
        } => {
            let options = kid3d::gait_batch::GenOptions {
                trials,
                seed,
                subjects,
                noise,
                gap_every,
                broken_every,
            };
            Ok(cli::batch::generate(&out, &options)?)
        }
        Command::Kinematics { dir } => kinematics(&dir),
        Command::C3d {
            action: C3dAction::Info { file },
        } => {
            let c3d = kid3d::c3d::read(&file)?;
            println!("{}", file.display());
            print!("{}", c3d.summary());
            Ok(())
        }
    }
}

fn kinematics(dir: &std::path::Path) -> Result<(), Box<dyn std::error::Error>> {
    let trial = kid3d::mat::load_trial_dir(dir)?;
    let joints = joint_kinematics(&trial)?;
    println!(
        "{} frames from {}; JCS angle ranges (deg):",
        trial.n_frames(),
        dir.display()
    );
    println!(
        "{:<16} {:>20} {:>20} {:>20}",
        "joint", "theta1", "theta2", "theta3"
    );
    let names = ["ankle/wrist", "knee/elbow", "hip/shoulder"];
    for (jk, name) in joints.iter().zip(names) {
        let mut cells = Vec::new();
        for c in 0..3 {
            let (lo, hi) = jk
                .angles
                .iter()
                .map(|a| a[c].to_degrees())
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
                    (lo.min(x), hi.max(x))
                });
            cells.push(format!("{lo:8.2} .. {hi:8.2}"));
        }
        println!(
            "{name:<16} {:>20} {:>20} {:>20}",
            cells[0], cells[1], cells[2]
        );
    }
    Ok(())
}
