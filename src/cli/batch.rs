//! `kid3d batch`: the gait pipeline over many C3D trials ([`kid3d::batch`] with
//! [`kid3d::gait_batch::GaitJob`]), with a progress bar on stderr, the tables as CSV and
//! Parquet in the output folder, and a summary on stdout; and the hidden `kid3d batch-gen`,
//! which writes generated trials for scale ([`kid3d::gait_batch::generate_trials`]).

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use kid3d::batch::{
    BatchOptions, Observer, PlanOptions, Status, Tables, TrialReport, batch, read_csv, write_csv,
    write_parquet,
};
use kid3d::gait_batch::{GaitJob, GenOptions, Made, generate_trials};

/// What `kid3d batch` was asked to do.
pub struct BatchRequest {
    /// Directories, files or glob patterns.
    pub inputs: Vec<String>,
    /// Output folder of the tables.
    pub out: PathBuf,
    /// Trials at once (`None`: one per core).
    pub jobs: Option<usize>,
    /// Redo the trials a previous run in `out` has done.
    pub force: bool,
    /// Manifest file.
    pub manifest: Option<PathBuf>,
    /// Files with fewer frames are static trials.
    pub static_frames: usize,
    /// Write Parquet files beside the CSV files.
    pub parquet: bool,
    /// The per-trial job.
    pub job: GaitJob,
    /// No progress bar.
    pub quiet: bool,
}

/// The progress bar, as an observer of the batch.
struct Bar {
    bar: ProgressBar,
    failed: std::sync::atomic::AtomicUsize,
}

impl Observer for Bar {
    fn planned(&self, files: usize, to_run: usize) {
        self.bar.set_length(files as u64);
        self.bar.set_message(format!("{to_run} to run"));
    }

    fn finished(&self, r: &TrialReport) {
        if r.status == Status::Failed {
            let n = self
                .failed
                .fetch_add(1, std::sync::atomic::Ordering::Relaxed)
                + 1;
            self.bar
                .set_message(format!("{n} failed, last: {}", r.trial));
        }
        self.bar.inc(1);
    }
}

/// Runs the batch, writes the tables and prints the summary.
///
/// # Errors
/// Bad inputs or options, a malformed manifest or previous table, an unwritable output.
pub fn run(req: &BatchRequest) -> Result<(), String> {
    let start = Instant::now();
    let previous = if req.force {
        None
    } else {
        read_csv(&req.out).map_err(|e| format!("the previous run's tables: {e}"))?
    };
    let read_time = start.elapsed();
    let options = BatchOptions {
        jobs: req.jobs,
        force: req.force,
        plan: PlanOptions {
            manifest: req.manifest.clone(),
            static_max_frames: req.static_frames,
        },
    };
    let bar = ProgressBar::with_draw_target(
        None,
        if req.quiet {
            ProgressDrawTarget::hidden()
        } else {
            ProgressDrawTarget::stderr()
        },
    );
    bar.set_style(
        ProgressStyle::with_template(
            "{bar:40} {pos}/{len} files  {elapsed_precise} elapsed, ETA {eta_precise}  {msg}",
        )
        .expect("a valid template"),
    );
    bar.enable_steady_tick(Duration::from_millis(250));
    let observer = Bar {
        bar,
        failed: 0.into(),
    };
    // a job's panic is a row of the report: keep the default hook from printing it
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let run_start = Instant::now();
    let result = batch(
        &req.inputs,
        &req.job,
        &options,
        &observer,
        previous.as_ref(),
    );
    let run_time = run_start.elapsed();
    std::panic::set_hook(hook);
    observer.bar.finish_and_clear();
    let tables = result.map_err(|e| e.to_string())?;

    let write_start = Instant::now();
    write_csv(&tables, &req.out).map_err(|e| e.to_string())?;
    if req.parquet {
        write_parquet(&tables, &req.out).map_err(|e| e.to_string())?;
    }
    let write_time = write_start.elapsed();
    print_summary(
        &tables,
        req,
        read_time,
        run_time,
        write_time,
        previous.is_some(),
    );
    Ok(())
}

fn print_summary(
    t: &Tables,
    req: &BatchRequest,
    read_time: Duration,
    run_time: Duration,
    write_time: Duration,
    rerun: bool,
) {
    let r = &t.trials;
    let motion = r.is_static.iter().filter(|s| !**s).count();
    println!(
        "{} files: {motion} motion trials ({} ok, {} failed, {} skipped as done), {} static",
        r.len(),
        r.count(Status::Ok),
        (0..r.len())
            .filter(|&i| r.status[i] == Status::Failed && !r.is_static[i])
            .count(),
        r.count(Status::Skipped),
        r.is_static.iter().filter(|s| **s).count(),
    );
    let ran: Vec<f64> = (0..r.len())
        .filter(|&i| r.seconds[i] > 0.0)
        .map(|i| r.seconds[i])
        .collect();
    let left_out: u32 = r.left_out.iter().sum();
    println!(
        "cycles kept: {} ({} with kinetics); left out (cycles, stretches or kinetics): {left_out}",
        t.scalars.len(),
        t.scalars.kinetics.iter().filter(|k| **k).count()
    );
    println!(
        "rows: cycles {}, scalars {}, peaks {}, trials {}",
        t.cycles.len(),
        t.scalars.len(),
        t.peaks.len(),
        r.len()
    );
    let mut kinds: BTreeMap<String, Vec<usize>> = BTreeMap::new();
    for i in 0..r.len() {
        if let Some(k) = r.error_kind[i] {
            kinds.entry(k.name().to_string()).or_default().push(i);
        }
    }
    for (kind, rows) in &kinds {
        println!("failed ({kind}): {}", rows.len());
        for &i in rows.iter().take(3) {
            println!("  {}: {}", r.path[i], r.error[i].as_deref().unwrap_or(""));
        }
        if rows.len() > 3 {
            println!("  … ({} more in trials.csv)", rows.len() - 3);
        }
    }
    let per_trial = if ran.is_empty() {
        String::new()
    } else {
        format!(
            "; per trial {:.3} s of job time (mean of {}), {:.3} s of wall time",
            ran.iter().sum::<f64>() / ran.len() as f64,
            ran.len(),
            run_time.as_secs_f64() / ran.len() as f64
        )
    };
    println!(
        "time: {:.2} s running the batch{per_trial}; {:.2} s writing the tables{}",
        run_time.as_secs_f64(),
        write_time.as_secs_f64(),
        if rerun {
            format!(
                ", {:.2} s reading the previous run's",
                read_time.as_secs_f64()
            )
        } else {
            String::new()
        }
    );
    println!(
        "tables: {}/{{trials,cycles,scalars,peaks}}.{}",
        req.out.display(),
        if req.parquet { "{csv,parquet}" } else { "csv" }
    );
}

/// `kid3d batch-gen`: writes generated trials and says what it made.
///
/// # Errors
/// The generator's errors.
pub fn generate(out: &std::path::Path, options: &GenOptions) -> Result<(), String> {
    let start = Instant::now();
    let made = generate_trials(out, options).map_err(|e| e.to_string())?;
    let gaps = made.iter().filter(|m| matches!(m, Made::Gap(..))).count();
    let broken = made.iter().filter(|m| matches!(m, Made::Broken(_))).count();
    println!(
        "{} trials in {} ({gaps} with a marker gap, {broken} broken) in {:.2} s",
        made.len(),
        out.display(),
        start.elapsed().as_secs_f64()
    );
    Ok(())
}
