//! Running a planned batch: one trial per rayon task, panics caught, results checked,
//! trials done by a previous run skipped, the tables assembled in the plan's order.

use std::collections::HashMap;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::time::Instant;

use rayon::prelude::*;

use crate::error::{BatchError, Result};
use crate::job::{FailureKind, TrialFailure, TrialJob, TrialRows};
use crate::plan::{Plan, PlanOptions, PlannedFile, plan};
use crate::tables::{PreviousIndex, Status, Tables, TrialKey, TrialReport};

/// Settings of a batch.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BatchOptions {
    /// Trials processed at once (rayon threads); `None`: one per core.
    pub jobs: Option<usize>,
    /// Redo every trial, even those a previous run has done.
    pub force: bool,
    /// The planning's settings (manifest, static trials).
    pub plan: PlanOptions,
}

/// Hears of the batch's progress (from the worker threads); the default does nothing. The
/// library prints nothing: the command line draws its progress bar with this.
pub trait Observer: Sync {
    /// The plan is made: `files` files, of which `to_run` trials will run.
    fn planned(&self, _files: usize, _to_run: usize) {}
    /// A file is done (its report row).
    fn finished(&self, _report: &TrialReport) {}
}

/// An observer that does nothing.
pub struct Silent;

impl Observer for Silent {}

/// Checks a job's results: names non-empty, no two cycles with the same side and number, no
/// curve twice in a cycle, every curve at least 2 points and as long as the cycle's others,
/// every number finite, durations positive.
///
/// # Errors
/// A [`TrialFailure`] of kind [`FailureKind::InvalidResult`] naming the cycle and curve.
pub fn validate_rows(rows: &TrialRows) -> std::result::Result<(), TrialFailure> {
    let bad = |m: String| Err(TrialFailure::new(FailureKind::InvalidResult, m));
    let mut cycles = std::collections::HashSet::new();
    for c in &rows.cycles {
        let at = format!("{} cycle {}", c.side, c.cycle);
        if c.side.is_empty() {
            return bad(format!("{at}: empty side"));
        }
        if !cycles.insert((c.side.as_str(), c.cycle)) {
            return bad(format!("{at} is given twice"));
        }
        for (name, v) in [
            ("start", c.start),
            ("duration", c.duration),
            ("stance percent", c.stance_percent),
        ] {
            if !v.is_finite() {
                return bad(format!("{at}: {name} is {v}"));
            }
        }
        if c.duration <= 0.0 {
            return bad(format!("{at}: duration {} s", c.duration));
        }
        if let Some(s) = c.speed
            && !s.is_finite()
        {
            return bad(format!("{at}: speed is {s}"));
        }
        let mut curves = std::collections::HashSet::new();
        let points = c.curves.first().map(|k| k.values.len());
        for k in &c.curves {
            let name = format!("{at}, {} {} {}", k.joint, k.quantity, k.plane);
            if k.joint.is_empty() || k.quantity.is_empty() || k.plane.is_empty() {
                return bad(format!("{name}: empty joint, quantity or plane"));
            }
            if !curves.insert((&k.joint, &k.quantity, &k.plane)) {
                return bad(format!("{name} is given twice"));
            }
            if k.values.len() < 2 || Some(k.values.len()) != points {
                return bad(format!(
                    "{name}: {} points (the cycle's first curve has {})",
                    k.values.len(),
                    points.unwrap_or(0)
                ));
            }
            if let Some(i) = k.values.iter().position(|v| !v.is_finite()) {
                return bad(format!("{name}: point {i} is {}", k.values[i]));
            }
        }
    }
    Ok(())
}

/// The text of a panic's payload.
fn panic_text(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        s.to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "a panic without a message".to_string()
    }
}

/// Runs `job` on one trial: the panic caught, the results checked, the time taken.
fn run_one(
    job: &dyn TrialJob,
    file: &PlannedFile,
) -> (std::result::Result<TrialRows, TrialFailure>, f64) {
    let start = Instant::now();
    let out = match catch_unwind(AssertUnwindSafe(|| job.run(&file.input))) {
        Ok(Ok(rows)) => validate_rows(&rows).map(|()| rows),
        Ok(Err(f)) => Err(f),
        Err(payload) => Err(TrialFailure::new(
            FailureKind::Panic,
            format!(
                "the job panicked on {}: {}",
                file.input.path.display(),
                panic_text(payload.as_ref())
            ),
        )),
    };
    (out, start.elapsed().as_secs_f64())
}

fn base_report(file: &PlannedFile, config: &str) -> TrialReport {
    TrialReport {
        path: file.input.path.display().to_string(),
        subject: file.input.subject.clone(),
        session: file.input.session.clone(),
        trial: file.input.trial.clone(),
        is_static: file.is_static,
        static_path: file
            .input
            .static_path
            .as_ref()
            .map(|p| p.display().to_string()),
        hash: file.hash.clone(),
        static_hash: file.static_hash.clone(),
        config: config.to_string(),
        status: Status::Ok,
        error_kind: None,
        error: None,
        frames: file.frames.map(|n| n as u64),
        cycles_kept: 0,
        left_out: 0,
        left_out_reasons: String::new(),
        notes: file.notes.join("; "),
        seconds: 0.0,
    }
}

fn failed(mut r: TrialReport, f: &TrialFailure) -> TrialReport {
    r.status = Status::Failed;
    r.error_kind = Some(f.kind);
    r.error = Some(f.message.clone());
    r
}

fn left_out_text(rows: &TrialRows) -> String {
    rows.left_out
        .iter()
        .map(|l| {
            let what = match l.cycle {
                Some(c) => format!("{} cycle {c}", l.side),
                None => l.side.clone(),
            };
            let only = if l.kinetics_only { " (kinetics)" } else { "" };
            format!("{what}{only}: {}", l.reason)
        })
        .collect::<Vec<_>>()
        .join("; ")
}

/// What each file of the plan comes to.
enum Outcome {
    Report(TrialReport),
    Rows(TrialReport, TrialRows),
    Carry(TrialReport),
}

/// Runs a planned batch: each motion trial that is not failed already, nor done by
/// `previous` with the same hash, static hash and [`TrialJob::config`] (unless
/// [`BatchOptions::force`]), goes to `job`, in parallel, one trial per task; the tables hold
/// the files in the plan's order, each trial's rows in the job's order. A failed,
/// erroneous or panicking trial is a report row, and the batch goes on.
///
/// # Errors
/// [`BatchError::ThreadPool`] when the thread pool cannot be built;
/// [`BatchError::InvalidOption`] for `jobs = Some(0)`.
pub fn run_plan(
    plan: &Plan,
    job: &dyn TrialJob,
    options: &BatchOptions,
    observer: &dyn Observer,
    previous: Option<&Tables>,
) -> Result<Tables> {
    let pool = pool(options.jobs)?;
    pool.install(|| run_in_pool(plan, job, options, observer, previous))
}

fn pool(jobs: Option<usize>) -> Result<rayon::ThreadPool> {
    if jobs == Some(0) {
        return Err(BatchError::InvalidOption {
            name: "jobs",
            reason: "at least 1".into(),
        });
    }
    let threads = jobs.unwrap_or(0);
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| BatchError::ThreadPool {
            threads,
            reason: e.to_string(),
        })
}

fn run_in_pool(
    plan: &Plan,
    job: &dyn TrialJob,
    options: &BatchOptions,
    observer: &dyn Observer,
    previous: Option<&Tables>,
) -> Result<Tables> {
    let config = job.config();
    // previous run: key → row
    let done: HashMap<(&str, &str, &str), usize> = match previous {
        Some(p) if !options.force => (0..p.trials.len())
            .filter(|&i| matches!(p.trials.status[i], Status::Ok | Status::Skipped))
            .map(|i| {
                (
                    (
                        p.trials.subject[i].as_str(),
                        p.trials.session[i].as_str(),
                        p.trials.trial[i].as_str(),
                    ),
                    i,
                )
            })
            .collect(),
        _ => HashMap::new(),
    };
    let skip_row = |f: &PlannedFile| -> Option<usize> {
        let p = previous?;
        let &i = done.get(&(
            f.input.subject.as_str(),
            f.input.session.as_str(),
            f.input.trial.as_str(),
        ))?;
        (p.trials.hash[i] == f.hash
            && p.trials.static_hash[i] == f.static_hash
            && p.trials.config[i] == config)
            .then_some(i)
    };
    let runs = |f: &PlannedFile| !f.is_static && f.failure.is_none() && skip_row(f).is_none();
    observer.planned(
        plan.files.len(),
        plan.files.iter().filter(|f| runs(f)).count(),
    );

    let outcomes: Vec<Outcome> = plan
        .files
        .par_iter()
        .map(|f| {
            let base = base_report(f, &config);
            let out = if f.is_static {
                match &f.failure {
                    Some(e) => Outcome::Report(failed(base, e)),
                    None => Outcome::Report(TrialReport {
                        status: Status::Static,
                        ..base
                    }),
                }
            } else if let Some(e) = &f.failure {
                Outcome::Report(failed(base, e))
            } else if let Some(i) = skip_row(f) {
                let p = &previous.expect("a skipped trial has a previous run").trials;
                Outcome::Carry(TrialReport {
                    status: Status::Skipped,
                    frames: p.frames[i],
                    cycles_kept: p.cycles_kept[i],
                    left_out: p.left_out[i],
                    left_out_reasons: p.left_out_reasons[i].clone(),
                    notes: p.notes[i].clone(),
                    ..base
                })
            } else {
                let (result, seconds) = run_one(job, f);
                match result {
                    Err(e) => Outcome::Report(TrialReport {
                        seconds,
                        ..failed(base, &e)
                    }),
                    Ok(rows) => {
                        let notes =
                            std::iter::once(base.notes.clone()).chain(rows.notes.iter().cloned());
                        let report = TrialReport {
                            frames: Some(rows.frames as u64),
                            cycles_kept: rows.cycles.len() as u32,
                            left_out: rows.left_out.len() as u32,
                            left_out_reasons: left_out_text(&rows),
                            notes: notes
                                .filter(|n| !n.is_empty())
                                .collect::<Vec<_>>()
                                .join("; "),
                            seconds,
                            ..base
                        };
                        Outcome::Rows(report, rows)
                    }
                }
            };
            let report = match &out {
                Outcome::Report(r) | Outcome::Rows(r, _) | Outcome::Carry(r) => r,
            };
            observer.finished(report);
            out
        })
        .collect();

    let index = previous.map(PreviousIndex::new);
    let mut tables = Tables::default();
    for out in outcomes {
        match out {
            Outcome::Report(r) => tables.trials.push(r),
            Outcome::Rows(r, rows) => {
                let key = TrialKey {
                    subject: &r.subject,
                    session: &r.session,
                    trial: &r.trial,
                };
                tables.append_rows(&key, &rows);
                tables.trials.push(r);
            }
            Outcome::Carry(r) => {
                let key = TrialKey {
                    subject: &r.subject,
                    session: &r.session,
                    trial: &r.trial,
                };
                let (p, index) = (
                    previous.expect("a skipped trial has a previous run"),
                    index.as_ref().expect("an index of the previous run"),
                );
                tables.append_from(p, index, &key);
                tables.trials.push(r);
            }
        }
    }
    Ok(tables)
}

/// Plans and runs a batch over `inputs` (directories, files, glob patterns): [`plan`]
/// then [`run_plan`], on a pool of [`BatchOptions::jobs`] threads.
///
/// # Errors
/// As [`plan`] and [`run_plan`].
pub fn batch<S: AsRef<str> + Sync>(
    inputs: &[S],
    job: &dyn TrialJob,
    options: &BatchOptions,
    observer: &dyn Observer,
    previous: Option<&Tables>,
) -> Result<Tables> {
    let pool = pool(options.jobs)?;
    pool.install(|| {
        let plan = plan(inputs, &options.plan)?;
        run_in_pool(&plan, job, options, observer, previous)
    })
}
