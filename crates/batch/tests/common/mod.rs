//! Helpers of the batch tests: scratch directories, small C3D files.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use kid3d_c3d::{C3d, Parameter, PointKind};

/// A fresh scratch directory under the system's temporary directory.
pub fn scratch(name: &str) -> PathBuf {
    static N: AtomicUsize = AtomicUsize::new(0);
    let d = std::env::temp_dir().join(format!(
        "kid3d-batch-{name}-{}-{}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Writes a C3D file of `frames` frames with one marker (its x = `seed`), optionally with
/// `SUBJECTS:NAMES`.
pub fn write_c3d(path: &Path, frames: usize, seed: f64, subject: Option<&str>) {
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    let mut c = C3d::new(100.0, frames).unwrap();
    let pts: Vec<[f64; 3]> = (0..frames).map(|i| [seed, i as f64 * 1e-3, 0.0]).collect();
    c.add_point("M", PointKind::Marker, &pts).unwrap();
    if let Some(s) = subject {
        c.parameters
            .set("SUBJECTS", Parameter::strings("NAMES", &[s], 1));
    }
    kid3d_c3d::write(&c, path).unwrap();
}
