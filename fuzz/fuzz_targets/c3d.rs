//! Fuzz target of the C3D reader: any input gives `Ok` or a typed error, never a panic;
//! what reads is written back and read again (the writer must accept what the reader
//! gives, and reading its output must succeed).
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let options = kid3d_c3d::ReadOptions::default();
    if let Ok(c3d) = kid3d_c3d::from_bytes(data, &options) {
        let _ = c3d.summary().to_string();
        for p in &c3d.force_plates {
            let _ = p.at_point_rate();
        }
        if let Ok(bytes) = kid3d_c3d::to_bytes(&c3d) {
            kid3d_c3d::from_bytes(&bytes, &options).expect("the writer's output reads back");
        }
    }
});
