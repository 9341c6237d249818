//! Fuzz target of the MAT reader (`kid3d::mat`): any input gives `Ok` or a typed error,
//! never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = kid3d::mat::read_values_from_bytes(data, "fuzz.mat");
});
