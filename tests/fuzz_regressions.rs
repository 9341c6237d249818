//! The fuzzers' findings, on stable: every file of `fuzz/regressions/mat/` (inputs that once
//! crashed or hung the MAT reader, and malformed files made from the project's own) gives
//! `Ok` or a typed error, without a panic, within 2 s. The C3D reader's regressions are read
//! by `crates/c3d/tests/bad_input.rs`.

use std::time::{Duration, Instant};

#[test]
fn mat_fuzz_regressions_give_ok_or_an_error_within_the_time_limit() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/regressions/mat");
    let entries = std::fs::read_dir(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
    let mut n = 0;
    for e in entries {
        let path = e.unwrap().path();
        let bytes = std::fs::read(&path).unwrap();
        let t = Instant::now();
        let r = std::panic::catch_unwind(|| kid3d::mat::read_values_from_bytes(&bytes, &path));
        assert!(r.is_ok(), "{}: panic", path.display());
        assert!(
            t.elapsed() < Duration::from_secs(2),
            "{}: {:?}",
            path.display(),
            t.elapsed()
        );
        n += 1;
    }
    assert!(n > 0, "no regression file in {}", dir.display());
}
