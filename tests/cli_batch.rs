//! `kid3d batch` end to end on generated trials (`kid3d batch-gen`): the summary, the four
//! tables as CSV and Parquet, a rerun that skips what is done, `--force`, and bad input
//! named in the error.

mod cli_common;
mod common;

use cli_common::{kid3d, ok};
use common::temp_dir;

#[test]
fn batch_writes_the_tables_and_a_rerun_skips_what_is_done() {
    let dir = temp_dir("run");
    let (input, out) = (dir.join("in"), dir.join("out"));
    let (i, o) = (input.to_str().unwrap(), out.to_str().unwrap());
    let made = ok(&[
        "batch-gen",
        i,
        "--trials",
        "3",
        "--subjects",
        "1",
        "--broken-every",
        "3",
        "--gap-every",
        "0",
    ]);
    assert!(made.starts_with("3 trials in"), "{made}");

    let first = ok(&["--quiet", "batch", i, "--out", o, "--jobs", "2"]);
    assert!(
        first.contains("3 files: 3 motion trials (2 ok, 1 failed, 0 skipped as done), 0 static"),
        "{first}"
    );
    assert!(first.contains("failed (read): 1"), "{first}");
    assert!(first.contains("walk0003.c3d"), "{first}");
    for name in ["trials", "cycles", "scalars", "peaks"] {
        for ext in ["csv", "parquet"] {
            let f = out.join(format!("{name}.{ext}"));
            assert!(f.metadata().unwrap().len() > 0, "{}", f.display());
        }
    }
    let cycles = std::fs::read_to_string(out.join("cycles.csv")).unwrap();
    assert_eq!(
        cycles.lines().next().unwrap(),
        "subject,session,trial,side,cycle,joint,quantity,plane,percent,value"
    );
    let rows = cycles.lines().count() - 1;
    assert!(first.contains(&format!("rows: cycles {rows},")), "{first}");

    let second = ok(&["--quiet", "batch", i, "--out", o]);
    assert!(
        second.contains("(0 ok, 1 failed, 2 skipped as done)"),
        "{second}"
    );
    assert_eq!(
        std::fs::read_to_string(out.join("cycles.csv")).unwrap(),
        cycles
    );

    let forced = ok(&["--quiet", "batch", i, "--out", o, "--force", "--no-parquet"]);
    assert!(
        forced.contains("(2 ok, 1 failed, 0 skipped as done)"),
        "{forced}"
    );
    assert_eq!(
        std::fs::read_to_string(out.join("cycles.csv")).unwrap(),
        cycles,
        "the same numbers"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_batch_input_is_named() {
    let dir = temp_dir("bad");
    let missing = dir.join("nowhere");
    let out = kid3d(&[
        "batch",
        missing.to_str().unwrap(),
        "--out",
        dir.join("o").to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("nowhere") && err.contains("no such file or directory"),
        "{err}"
    );
    let out = kid3d(&[
        "batch",
        dir.to_str().unwrap(),
        "--out",
        dir.join("o").to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("matched no C3D file"), "{err}");
    let out = kid3d(&["batch", dir.to_str().unwrap(), "--out", "o", "--jobs", "0"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("option jobs: at least 1"), "{err}");
}
