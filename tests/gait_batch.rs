//! The gait pipeline through the batch, on generated trials: the broken files reported and
//! nothing else lost (the tables hold every cycle the pipeline kept, curve for curve, value
//! for value), the generator deterministic, perturbations as asked.

use std::path::{Path, PathBuf};

use kid3d::batch::{
    BatchOptions, FailureKind, Silent, Status, Tables, TrialInput, TrialJob, batch,
};
use kid3d::gait_batch::{GaitJob, GenOptions, Made, generate_trials};

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("kid3d-gait-batch-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn input(path: &Path) -> TrialInput {
    TrialInput {
        path: path.to_path_buf(),
        static_path: None,
        subject: String::new(),
        session: String::new(),
        trial: String::new(),
    }
}

#[test]
fn generated_trials_go_through_the_gait_pipeline_and_nothing_is_lost() {
    let dir = scratch("pipeline");
    let options = GenOptions {
        trials: 4,
        subjects: 2,
        gap_every: 2,
        broken_every: 3,
        ..GenOptions::default()
    };
    let made = generate_trials(&dir, &options).unwrap();
    assert_eq!(made.len(), 4);
    assert!(matches!(made[2], Made::Broken(_)));
    assert!(matches!(made[1], Made::Gap(..)));
    let job = GaitJob::default();
    let o = BatchOptions {
        jobs: Some(2),
        ..BatchOptions::default()
    };
    let t = batch(&[dir.to_str().unwrap()], &job, &o, &Silent, None).unwrap();
    assert_eq!(t.trials.len(), 4);
    let mut expect = Tables::default();
    let mut clean = None; // the cycles of a trial without a gap
    for (i, m) in made.iter().enumerate() {
        let path = m.path().display().to_string();
        let r = t
            .trials
            .row(t.trials.path.iter().position(|p| *p == path).unwrap());
        match m {
            Made::Broken(_) => {
                assert_eq!(r.subject, "S1", "unreadable: the directory's name");
                assert_eq!(r.status, Status::Failed);
                assert_eq!(r.error_kind, Some(FailureKind::Read), "{r:?}");
            }
            _ => {
                assert_eq!(r.subject, format!("P{:03}", i % 2 + 1), "SUBJECTS:NAMES");
                assert_eq!(r.status, Status::Ok, "{r:?}");
                // the job on its own gives the rows the tables hold
                let rows = job.run(&input(m.path())).unwrap();
                match m {
                    // the synthetic trial's right leg (it has no left markers): its cycles
                    Made::Trial(_) => {
                        assert!(rows.cycles.len() >= 3, "{path}: {rows:?}");
                        assert_eq!(*clean.get_or_insert(rows.cycles.len()), rows.cycles.len());
                    }
                    // a gap: every cycle is kept or left out with its reason (a gap longer
                    // than the 0.1 s that may be filled, in a marker the model needs)
                    Made::Gap(_, label, first, len) => {
                        let out = rows
                            .left_out
                            .iter()
                            .filter(|l| l.cycle.is_some() && !l.kinetics_only)
                            .inspect(|l| assert!(l.reason.starts_with("missing markers"), "{l:?}"))
                            .count();
                        let n = clean.expect("walk0001 has no gap");
                        assert_eq!(rows.cycles.len() + out, n, "{path}: {label} {first}+{len}");
                        if out > 0 {
                            assert!(*len > 10, "{path}: {label} {first}+{len}");
                        }
                    }
                    Made::Broken(_) => unreachable!(),
                }
                assert!(r.notes.contains("left side not built"), "{r:?}");
                assert_eq!(r.cycles_kept as usize, rows.cycles.len());
                assert_eq!(r.frames, Some(441));
                let key = kid3d::batch::TrialKey {
                    subject: &r.subject,
                    session: &r.session,
                    trial: &r.trial,
                };
                expect.append_rows(&key, &rows);
            }
        }
    }
    // every value, in the same order (the plan's: sorted by path, here P001 then P002)
    let mut got_sorted = (0..t.scalars.len())
        .map(|i| {
            (
                t.scalars.keys.trial.get(i).to_string(),
                t.scalars.duration[i].to_bits(),
            )
        })
        .collect::<Vec<_>>();
    let mut exp_sorted = (0..expect.scalars.len())
        .map(|i| {
            (
                expect.scalars.keys.trial.get(i).to_string(),
                expect.scalars.duration[i].to_bits(),
            )
        })
        .collect::<Vec<_>>();
    got_sorted.sort();
    exp_sorted.sort();
    assert_eq!(got_sorted, exp_sorted);
    assert_eq!(t.cycles.len(), expect.cycles.len());
    assert_eq!(t.peaks.len(), expect.peaks.len());
    let mut a: Vec<u64> = t.cycles.value.iter().map(|v| v.to_bits()).collect();
    let mut b: Vec<u64> = expect.cycles.value.iter().map(|v| v.to_bits()).collect();
    a.sort_unstable();
    b.sort_unstable();
    assert_eq!(a, b);

    // what the long table holds: angles, moments, forces of 3 joints in 3 planes, power
    let quantities: std::collections::BTreeSet<&str> = t.cycles.quantity.iter().collect();
    assert_eq!(
        quantities.into_iter().collect::<Vec<_>>(),
        ["angle", "force", "moment", "power"]
    );
    let joints: std::collections::BTreeSet<&str> = t.cycles.joint.iter().collect();
    assert_eq!(
        joints.into_iter().collect::<Vec<_>>(),
        ["ankle", "hip", "knee"]
    );
    // a walk over ground: speeds near the synthetic subject's 1.15 m/s
    for s in t.scalars.speed.iter() {
        let s = s.expect("a speed over ground");
        assert!((s - 1.15).abs() < 0.1, "speed {s}");
    }
    for (d, st) in t.scalars.duration.iter().zip(&t.scalars.stance_percent) {
        assert!((1.0..1.2).contains(d), "duration {d}");
        assert!((55.0..65.0).contains(st), "stance {st} %");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_generator_is_deterministic_by_seed() {
    let (a, b, c) = (scratch("gen-a"), scratch("gen-b"), scratch("gen-c"));
    let o = GenOptions {
        trials: 3,
        broken_every: 2,
        gap_every: 1,
        ..GenOptions::default()
    };
    let ma = generate_trials(&a, &o).unwrap();
    let mb = generate_trials(&b, &o).unwrap();
    generate_trials(
        &c,
        &GenOptions {
            seed: 2,
            ..o.clone()
        },
    )
    .unwrap();
    for (x, y) in ma.iter().zip(&mb) {
        let rel = x.path().strip_prefix(&a).unwrap();
        assert_eq!(rel, y.path().strip_prefix(&b).unwrap());
        assert_eq!(
            std::fs::read(x.path()).unwrap(),
            std::fs::read(y.path()).unwrap()
        );
        if !matches!(x, Made::Broken(_)) {
            assert_ne!(
                std::fs::read(x.path()).unwrap(),
                std::fs::read(c.join(rel)).unwrap()
            );
        }
    }
    // the gap is where the generator says
    let Made::Gap(path, label, first, len) = &ma[0] else {
        panic!("{:?}", ma[0])
    };
    let c3d = kid3d::c3d::read(path).unwrap();
    let k = c3d.point_index(label).unwrap();
    let missing: Vec<usize> = (0..c3d.n_frames)
        .filter(|&i| c3d.is_missing(i, k))
        .collect();
    assert_eq!(missing, (*first..first + len).collect::<Vec<_>>());
    assert!((5..=30).contains(len));
    // broken files are unreadable
    assert!(matches!(ma[1], Made::Broken(_)));
    assert!(kid3d::c3d::read(ma[1].path()).is_err());
    for d in [a, b, c] {
        std::fs::remove_dir_all(d).unwrap();
    }
}
