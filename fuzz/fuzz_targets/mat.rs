//! Fuzz target of the MAT reader (`kid3d::mat`): any input gives `Ok` or a typed error and
//! no panic reaches the caller.
//!
//! `kid3d::mat` hands validated elements to the `matrw` crate inside `catch_unwind` (matrw
//! panics on some malformed matrices it cannot parse, see `src/mat/container.rs`); such a
//! contained panic is an error return, not a defect, so the default panic hook (which
//! libfuzzer-sys makes abort on every panic, caught or not) is replaced by a silent one. A
//! panic that escapes `read_values_from_bytes` still reaches libfuzzer-sys's own guard and
//! is reported as a crash.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(
    init: {
        std::panic::set_hook(Box::new(|_| {}));
    },
    |data: &[u8]| {
        let _ = kid3d::mat::read_values_from_bytes(data, "fuzz.mat");
    }
);
