//! Support shared by the tests of the `kid3d` program (the `cli` feature's binary): running
//! it and requiring it to succeed. Kept apart from `tests/common`, which the library's tests
//! include without the binary.

#![allow(dead_code)]

use std::process::{Command, Output};

/// The `kid3d` binary cargo built for these tests.
pub const BIN: &str = env!("CARGO_BIN_EXE_kid3d");

/// Runs `kid3d args…` and returns what it did.
pub fn kid3d(args: &[&str]) -> Output {
    Command::new(BIN).args(args).output().expect("run kid3d")
}

/// Runs `kid3d args…`, which must succeed; its standard output.
///
/// # Panics
/// When the program fails (with its standard error) or prints other than UTF-8.
pub fn ok(args: &[&str]) -> String {
    let out = kid3d(args);
    assert!(
        out.status.success(),
        "kid3d {args:?} failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("kid3d prints UTF-8")
}
