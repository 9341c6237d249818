//! The batch with fake jobs behind the seam: discovery, static trials, failures (an error, a
//! panic, a broken file, invalid results), row counts against what the jobs gave, reruns.

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use kid3d_batch::{
    BatchError, BatchOptions, CurveRows, CycleRows, FailureKind, LeftOutRow, Observer, PlanOptions,
    Silent, Status, Tables, TrialFailure, TrialInput, TrialJob, TrialReport, TrialRows, batch,
    discover, plan,
};

mod common;
use common::{scratch, write_c3d};

/// A lab's folder: two subjects, one with two sessions; statics by name and by frames;
/// a broken file.
fn lab() -> PathBuf {
    let d = scratch("lab");
    write_c3d(&d.join("P01/S1/walk01.c3d"), 120, 1.0, Some("Alice"));
    write_c3d(&d.join("P01/S1/walk02.c3d"), 130, 2.0, Some("Alice"));
    write_c3d(&d.join("P01/S1/Static01.c3d"), 50, 3.0, Some("Alice"));
    write_c3d(&d.join("P01/S2/walk01.c3d"), 140, 4.0, Some("Alice"));
    write_c3d(&d.join("P01/S2/stand.c3d"), 3, 5.0, Some("Alice")); // static by its frames
    write_c3d(&d.join("P02/S1/walk_error.c3d"), 150, 6.0, None);
    write_c3d(&d.join("P02/S1/walk_panic.c3d"), 160, 7.0, None);
    write_c3d(&d.join("P02/S1/walk_nan.c3d"), 170, 8.0, None);
    write_c3d(&d.join("P02/S1/walk03.c3d"), 180, 9.0, None);
    std::fs::write(d.join("P02/S1/broken.c3d"), b"\x02\x50 not a C3D file").unwrap();
    std::fs::write(d.join("P02/S1/notes.txt"), b"not a trial").unwrap();
    d
}

/// The fake job: cycles and curves from the trial's name and frames, so that every trial
/// gives different rows; errors, panics or gives a NaN on the trials named so.
struct Fake {
    calls: AtomicUsize,
    config: String,
}

impl Fake {
    fn new() -> Self {
        Fake {
            calls: AtomicUsize::new(0),
            config: "fake v1".into(),
        }
    }
}

fn fake_rows(input: &TrialInput) -> TrialRows {
    let bytes = std::fs::read(&input.path).unwrap();
    let frames = kid3d_c3d::from_bytes(&bytes, &Default::default())
        .unwrap()
        .n_frames;
    let n_cycles = 1 + frames / 60; // 3 for 120–179 frames, 4 for 180
    let mut cycles = Vec::new();
    for side in ["right", "left"] {
        for c in 0..n_cycles as u32 {
            if side == "left" && c == 1 {
                continue; // left out, below
            }
            let kinetics = c % 2 == 0;
            let mut curves = Vec::new();
            for (q, planes) in [
                ("angle", &["sagittal", "frontal"][..]),
                ("moment", &["sagittal"][..]),
            ] {
                if q == "moment" && !kinetics {
                    continue;
                }
                for plane in planes {
                    for joint in ["knee", "hip"] {
                        let values = (0..51)
                            .map(|i| (i as f64 * 0.1 + c as f64 + frames as f64).sin())
                            .collect();
                        curves.push(CurveRows {
                            joint: joint.into(),
                            quantity: q.into(),
                            plane: (*plane).into(),
                            values,
                        });
                    }
                }
            }
            cycles.push(CycleRows {
                side: side.into(),
                cycle: c,
                start: 0.1 * c as f64,
                duration: 1.0 + 0.01 * c as f64,
                stance_percent: 60.0,
                speed: (side == "right").then_some(1.2),
                kinetics,
                curves,
            });
        }
    }
    TrialRows {
        frames,
        cycles,
        left_out: vec![LeftOutRow {
            side: "left".into(),
            cycle: Some(1),
            kinetics_only: false,
            reason: "missing markers".into(),
        }],
        notes: vec![format!(
            "static {}",
            input
                .static_path
                .as_ref()
                .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
                .unwrap_or_else(|| "none".into())
        )],
    }
}

impl TrialJob for Fake {
    fn run(&self, input: &TrialInput) -> Result<TrialRows, TrialFailure> {
        self.calls.fetch_add(1, Ordering::Relaxed);
        match input.trial.as_str() {
            "walk_error" => Err(TrialFailure::new(
                FailureKind::Plates,
                "plate 0: no contact",
            )),
            "walk_panic" => panic!("the fake job panics on purpose"),
            "walk_nan" => {
                let mut rows = fake_rows(input);
                rows.cycles[0].curves[1].values[7] = f64::NAN;
                Ok(rows)
            }
            _ => Ok(fake_rows(input)),
        }
    }

    fn config(&self) -> String {
        self.config.clone()
    }
}

fn opts(jobs: usize) -> BatchOptions {
    BatchOptions {
        jobs: Some(jobs),
        ..BatchOptions::default()
    }
}

fn run(dir: &Path, job: &Fake, o: &BatchOptions, previous: Option<&Tables>) -> Tables {
    batch(&[dir.to_str().unwrap()], job, o, &Silent, previous).unwrap()
}

fn row(t: &Tables, trial: &str, session: &str) -> TrialReport {
    let i = (0..t.trials.len())
        .find(|&i| t.trials.trial[i] == trial && t.trials.session[i] == session)
        .unwrap_or_else(|| panic!("no report row for {session}/{trial}"));
    t.trials.row(i)
}

/// The tables with the times zeroed (they differ from run to run).
fn timeless(t: &Tables) -> Tables {
    let mut t = t.clone();
    t.trials.seconds.iter_mut().for_each(|s| *s = 0.0);
    t
}

#[test]
fn every_file_is_reported_and_failures_do_not_stop_the_batch() {
    let dir = lab();
    let job = Fake::new();
    let t = run(&dir, &job, &opts(2), None);
    assert_eq!(
        t.trials.len(),
        10,
        "9 C3D files and the broken one; not notes.txt"
    );
    // sorted by path
    let mut paths = t.trials.path.clone();
    paths.sort();
    assert_eq!(paths, t.trials.path);

    let e = row(&t, "walk_error", "S1");
    assert_eq!(e.status, Status::Failed);
    assert_eq!(e.error_kind, Some(FailureKind::Plates));
    assert_eq!(e.error.as_deref(), Some("plate 0: no contact"));

    let p = row(&t, "walk_panic", "S1");
    assert_eq!(p.status, Status::Failed);
    assert_eq!(p.error_kind, Some(FailureKind::Panic));
    assert!(p.error.unwrap().contains("the fake job panics on purpose"));

    let n = row(&t, "walk_nan", "S1");
    assert_eq!(n.error_kind, Some(FailureKind::InvalidResult));
    assert!(
        n.error
            .as_ref()
            .unwrap()
            .contains("right cycle 0, hip angle sagittal: point 7 is NaN"),
        "{n:?}"
    );

    let b = row(&t, "broken", "S1");
    assert_eq!(b.status, Status::Failed);
    assert_eq!(b.error_kind, Some(FailureKind::Read));
    assert!(b.error.as_ref().unwrap().contains("broken.c3d"), "{b:?}");
    assert_eq!(
        b.hash,
        kid3d_batch::content_hash(b"\x02\x50 not a C3D file")
    );

    // the job ran on the 7 motion trials that could be read (not the statics, not broken)
    assert_eq!(job.calls.load(Ordering::Relaxed), 7);
    assert_eq!(t.trials.count(Status::Ok), 4);
    assert_eq!(t.trials.count(Status::Static), 2);
    assert_eq!(t.trials.count(Status::Failed), 4);
}

#[test]
fn row_counts_equal_what_the_jobs_gave() {
    let dir = lab();
    let t = run(&dir, &Fake::new(), &opts(2), None);
    let (mut points, mut curves, mut cycles) = (0, 0, 0);
    for i in 0..t.trials.len() {
        if t.trials.status[i] != Status::Ok {
            assert_eq!(t.trials.cycles_kept[i], 0);
            continue;
        }
        let input = TrialInput {
            path: PathBuf::from(&t.trials.path[i]),
            static_path: None,
            subject: String::new(),
            session: String::new(),
            trial: String::new(),
        };
        let rows = fake_rows(&input);
        assert_eq!(t.trials.cycles_kept[i] as usize, rows.cycles.len());
        assert_eq!(t.trials.frames[i], Some(rows.frames as u64));
        cycles += rows.cycles.len();
        for c in &rows.cycles {
            curves += c.curves.len();
            points += c.curves.iter().map(|k| k.values.len()).sum::<usize>();
        }
    }
    assert!(points > 0);
    assert_eq!(t.cycles.len(), points);
    assert_eq!(t.scalars.len(), cycles);
    assert_eq!(t.peaks.len(), curves);
    // every column of a table has its rows
    for len in [
        t.cycles.keys.subject.len(),
        t.cycles.keys.cycle.len(),
        t.cycles.joint.len(),
        t.cycles.quantity.len(),
        t.cycles.plane.len(),
        t.cycles.percent.len(),
    ] {
        assert_eq!(len, points);
    }
    assert_eq!(t.scalars.speed.len(), cycles);
    assert_eq!(t.peaks.percent_at_min.len(), curves);
}

#[test]
fn values_and_peaks_are_the_jobs_own() {
    let dir = lab();
    let t = run(&dir, &Fake::new(), &opts(1), None);
    let walk02 = row(&t, "walk02", "S1");
    let rows = fake_rows(&TrialInput {
        path: PathBuf::from(&walk02.path),
        static_path: None,
        subject: String::new(),
        session: String::new(),
        trial: String::new(),
    });
    // the rows of walk02, left cycle 2, hip moment sagittal
    let c = rows
        .cycles
        .iter()
        .find(|c| c.side == "left" && c.cycle == 2)
        .unwrap();
    let k = c
        .curves
        .iter()
        .find(|k| k.joint == "hip" && k.quantity == "moment")
        .unwrap();
    let got: Vec<(f64, f64)> = (0..t.cycles.len())
        .filter(|&i| {
            t.cycles.keys.trial.get(i) == "walk02"
                && t.cycles.keys.session.get(i) == "S1"
                && t.cycles.keys.side.get(i) == "left"
                && t.cycles.keys.cycle[i] == 2
                && t.cycles.joint.get(i) == "hip"
                && t.cycles.quantity.get(i) == "moment"
        })
        .map(|i| (t.cycles.percent[i], t.cycles.value[i]))
        .collect();
    assert_eq!(got.len(), 51);
    for (i, (p, v)) in got.iter().enumerate() {
        assert_eq!(*p, 2.0 * i as f64);
        assert_eq!(*v, k.values[i]);
    }
    let j = (0..t.peaks.len())
        .find(|&i| {
            t.peaks.keys.trial.get(i) == "walk02"
                && t.peaks.keys.side.get(i) == "left"
                && t.peaks.keys.cycle[i] == 2
                && t.peaks.joint.get(i) == "hip"
                && t.peaks.quantity.get(i) == "moment"
        })
        .unwrap();
    let max = k.values.iter().cloned().fold(f64::MIN, f64::max);
    let min = k.values.iter().cloned().fold(f64::MAX, f64::min);
    assert_eq!(t.peaks.max[j], max);
    assert_eq!(t.peaks.min[j], min);
    let imax = k.values.iter().position(|v| *v == max).unwrap();
    assert_eq!(t.peaks.percent_at_max[j], 2.0 * imax as f64);
    // the subject from SUBJECTS:NAMES, else the directory
    assert_eq!(walk02.subject, "Alice");
    assert_eq!(row(&t, "walk03", "S1").subject, "S1");
    // scalars
    let s = (0..t.scalars.len())
        .find(|&i| t.scalars.keys.trial.get(i) == "walk02" && t.scalars.keys.side.get(i) == "left")
        .unwrap();
    assert_eq!(t.scalars.speed[s], None);
    assert_eq!(t.scalars.keys.cycle[s], 0);
    assert!(
        walk02
            .left_out_reasons
            .contains("left cycle 1: missing markers")
    );
}

#[test]
fn static_trials_are_recognised_and_paired_by_session() {
    let dir = lab();
    let t = run(&dir, &Fake::new(), &opts(2), None);
    assert!(row(&t, "Static01", "S1").is_static, "by its name");
    assert!(row(&t, "stand", "S2").is_static, "by its 3 frames");
    let w = row(&t, "walk01", "S1");
    assert!(w.static_path.as_ref().unwrap().ends_with("Static01.c3d"));
    assert!(
        w.notes.contains("static Static01.c3d"),
        "the job got it: {w:?}"
    );
    assert_eq!(w.static_hash, Some(row(&t, "Static01", "S1").hash));
    let w2 = row(&t, "walk01", "S2");
    assert!(w2.static_path.unwrap().ends_with("stand.c3d"));
    // P02 has no static
    assert_eq!(row(&t, "walk03", "S1").static_path, None);
}

#[test]
fn the_tables_do_not_depend_on_the_number_of_threads() {
    let dir = lab();
    let a = run(&dir, &Fake::new(), &opts(1), None);
    let b = run(&dir, &Fake::new(), &opts(2), None);
    assert_eq!(timeless(&a), timeless(&b));
}

#[test]
fn a_rerun_skips_what_is_done_and_redoes_what_changed() {
    let dir = lab();
    let first = run(&dir, &Fake::new(), &opts(2), None);
    // nothing changed: the ok trials are skipped, the failed ones redone
    let job = Fake::new();
    let second = run(&dir, &job, &opts(2), Some(&first));
    assert_eq!(
        job.calls.load(Ordering::Relaxed),
        3,
        "walk_error, walk_panic, walk_nan"
    );
    assert_eq!(second.trials.count(Status::Skipped), 4);
    assert_eq!(second.cycles, first.cycles);
    assert_eq!(second.scalars, first.scalars);
    assert_eq!(second.peaks, first.peaks);
    let s = row(&second, "walk02", "S1");
    assert_eq!(s.cycles_kept, row(&first, "walk02", "S1").cycles_kept);
    // a rerun of a rerun still carries the rows
    let third = run(&dir, &Fake::new(), &opts(1), Some(&second));
    assert_eq!(third.cycles, first.cycles);

    // one file changes: only it is redone, and its rows change
    write_c3d(&dir.join("P01/S1/walk02.c3d"), 179, 2.5, Some("Alice"));
    let job = Fake::new();
    let fourth = run(&dir, &job, &opts(2), Some(&third));
    assert_eq!(job.calls.load(Ordering::Relaxed), 4);
    assert_eq!(row(&fourth, "walk02", "S1").status, Status::Ok);
    assert_eq!(row(&fourth, "walk01", "S1").status, Status::Skipped);
    let fresh = run(&dir, &Fake::new(), &opts(2), None);
    assert_ne!(fresh.cycles, first.cycles);
    assert_eq!(fourth.cycles, fresh.cycles);

    // a changed static redoes its session's trials
    write_c3d(&dir.join("P01/S1/Static01.c3d"), 51, 3.0, Some("Alice"));
    let job = Fake::new();
    let fifth = run(&dir, &job, &opts(2), Some(&fourth));
    assert_eq!(row(&fifth, "walk01", "S1").status, Status::Ok);
    assert_eq!(row(&fifth, "walk01", "S2").status, Status::Skipped);
    assert_eq!(job.calls.load(Ordering::Relaxed), 5);

    // another config, or force: everything is redone
    let mut job = Fake::new();
    job.config = "fake v2".into();
    run(&dir, &job, &opts(2), Some(&fifth));
    assert_eq!(job.calls.load(Ordering::Relaxed), 7);
    let job = Fake::new();
    let forced = BatchOptions {
        force: true,
        ..opts(2)
    };
    let t = run(&dir, &job, &forced, Some(&fifth));
    assert_eq!(job.calls.load(Ordering::Relaxed), 7);
    assert_eq!(t.trials.count(Status::Skipped), 0);
}

#[test]
fn the_observer_hears_of_every_file_once() {
    struct Count(Mutex<Vec<String>>, AtomicUsize);
    impl Observer for Count {
        fn planned(&self, files: usize, to_run: usize) {
            assert_eq!((files, to_run), (10, 7));
            self.1.fetch_add(1, Ordering::Relaxed);
        }
        fn finished(&self, r: &TrialReport) {
            self.0.lock().unwrap().push(r.path.clone());
        }
    }
    let dir = lab();
    let count = Count(Mutex::new(Vec::new()), AtomicUsize::new(0));
    let t = batch(
        &[dir.to_str().unwrap()],
        &Fake::new(),
        &opts(2),
        &count,
        None,
    )
    .unwrap();
    assert_eq!(count.1.load(Ordering::Relaxed), 1);
    let mut heard = count.0.into_inner().unwrap();
    heard.sort();
    assert_eq!(heard, t.trials.path);
}

#[test]
fn inputs_are_directories_files_or_glob_patterns() {
    let dir = lab();
    let all = discover(&[dir.to_str().unwrap()]).unwrap();
    assert_eq!(all.len(), 10);
    let pattern = format!("{}/P01/*/walk*.c3d", dir.display());
    let walks = discover(&[pattern.as_str()]).unwrap();
    assert_eq!(walks.len(), 3);
    let deep = format!("{}/**/*.c3d", dir.display());
    assert_eq!(discover(&[deep.as_str()]).unwrap(), all);
    // the same file twice is one file
    let one = dir.join("P01/S1/walk01.c3d");
    let twice = discover(&[one.to_str().unwrap(), pattern.as_str()]).unwrap();
    assert_eq!(twice.len(), 3);
    // bad inputs name themselves
    let missing = dir.join("nowhere");
    match discover(&[missing.to_str().unwrap()]) {
        Err(BatchError::Input { input, reason }) => {
            assert!(input.ends_with("nowhere"));
            assert_eq!(reason, "no such file or directory");
        }
        other => panic!("{other:?}"),
    }
    let none = format!("{}/*.trc", dir.display());
    assert!(matches!(
        discover(&[none.as_str()]),
        Err(BatchError::Input { reason, .. }) if reason == "matched no C3D file"
    ));
    assert!(matches!(
        discover(&["[unclosed"]),
        Err(BatchError::Input { reason, .. }) if reason.starts_with("not a valid pattern")
    ));
}

#[test]
fn a_manifest_names_static_trials_subjects_and_sessions() {
    let dir = scratch("manifest");
    write_c3d(&dir.join("day1/trial_a.c3d"), 120, 1.0, None);
    write_c3d(&dir.join("day1/trial_b.c3d"), 120, 2.0, None);
    write_c3d(&dir.join("day1/calib.c3d"), 120, 3.0, None); // not static by any rule
    write_c3d(&dir.join("extra/walk9.c3d"), 120, 4.0, None); // only in the manifest
    let m = dir.join("manifest.csv");
    std::fs::write(
        &m,
        "path,kind,static,subject,session\n\
         day1/trial_a.c3d,,day1/calib.c3d,P7,pre\n\
         day1/calib.c3d,static,,P7,pre\n\
         extra/walk9.c3d,motion,,P7,post\n",
    )
    .unwrap();
    let options = PlanOptions {
        manifest: Some(m.clone()),
        ..PlanOptions::default()
    };
    let p = plan(&[dir.join("day1").to_str().unwrap()], &options).unwrap();
    assert_eq!(p.files.len(), 4);
    let get = |t: &str| p.files.iter().find(|f| f.input.trial == t).unwrap();
    assert!(get("calib").is_static);
    assert_eq!(get("trial_a").input.subject, "P7");
    assert_eq!(get("trial_a").input.session, "pre");
    assert!(
        get("trial_a")
            .input
            .static_path
            .as_ref()
            .unwrap()
            .ends_with("calib.c3d")
    );
    assert_eq!(get("walk9").input.session, "post");
    // trial_b has no manifest row: its directory's names, no static of its session "day1"
    assert_eq!(get("trial_b").input.session, "day1");
    assert_eq!(get("trial_b").input.static_path, None);

    // malformed manifests name the line
    std::fs::write(&m, "path,kind\nday1/trial_a.c3d,dynamic\n").unwrap();
    match plan(&[dir.to_str().unwrap()], &options) {
        Err(BatchError::Manifest { line, reason, .. }) => {
            assert_eq!(line, 2);
            assert!(reason.contains("dynamic"), "{reason}");
        }
        other => panic!("{other:?}"),
    }
    std::fs::write(&m, "file\nday1/trial_a.c3d\n").unwrap();
    assert!(matches!(
        plan(&[dir.to_str().unwrap()], &options),
        Err(BatchError::Manifest { line: 1, .. })
    ));
    std::fs::write(&m, "path\nday1/missing.c3d\n").unwrap();
    assert!(matches!(
        plan(&[dir.to_str().unwrap()], &options),
        Err(BatchError::Manifest { line: 2, reason, .. }) if reason.contains("missing.c3d")
    ));
}

#[test]
fn two_files_with_one_key_are_an_error() {
    let dir = scratch("dup");
    write_c3d(&dir.join("a/S1/walk.c3d"), 120, 1.0, Some("X"));
    write_c3d(&dir.join("b/S1/walk.c3d"), 120, 2.0, Some("X"));
    assert!(matches!(
        plan(&[dir.to_str().unwrap()], &PlanOptions::default()),
        Err(BatchError::DuplicateTrial { trial, .. }) if trial == "walk"
    ));
}

#[test]
fn a_closure_is_a_job_and_zero_threads_is_refused() {
    let dir = scratch("closure");
    write_c3d(&dir.join("S/w.c3d"), 120, 1.0, None);
    let job = |_: &TrialInput| Ok(TrialRows::default());
    let t = batch(&[dir.to_str().unwrap()], &job, &opts(1), &Silent, None).unwrap();
    assert_eq!(t.trials.status, [Status::Ok]);
    assert!(t.cycles.is_empty());
    assert!(matches!(
        batch(&[dir.to_str().unwrap()], &job, &opts(0), &Silent, None),
        Err(BatchError::InvalidOption { name: "jobs", .. })
    ));
}
