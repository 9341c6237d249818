//! Synthetic trials with exact answers: the crate `kid3d-synth` re-exported (the embedded
//! gait trial, the harmonic chains, the noisy SSS trials, the one random generator), plus
//! the saving of a synthetic trial and its truth as MAT files.
//!
//! ```
//! use kid3d::synth::synthetic_gait;
//! use kid3d::natcoord::joints::joint_kinematics;
//! let s = synthetic_gait(kid3d::synth::DEFAULT_SEED);
//! // the toolbox's joint kinematics of the true trial gives back the design angles
//! let jk = joint_kinematics(&s.true_trial()).unwrap();
//! for (got, exact) in jk[1].angles.iter().zip(&s.truth.joints[2].angles) {
//!     assert!((got - exact).amax() < 1e-10);
//! }
//! // the truth as MAT arrays, as `data/synthetic_gait/truth.mat` holds them
//! let arrays = kid3d::synth::truth_arrays(&s);
//! assert!(arrays.iter().any(|(name, _)| name == "Joint3__M"));
//! ```

use std::path::Path;

pub use kid3d_synth::*;

use crate::mat::{MatArray, MatError, save_trial, write_arrays};
use nalgebra::Vector3;

/// The truth of `s` as named MAT arrays (MATLAB shapes, 1-based indices as the toolbox);
/// series the scenario leaves empty are left out:
///
/// | name | shape | content |
/// |---|---|---|
/// | `f`, `seed` | 1x1 | sampling frequency (Hz), seed |
/// | `t` | 1xn | frame times (s) |
/// | `heel_strikes` | 1x(N+1) | frames (1-based) nearest the right heel strikes, first and last frame included |
/// | `Segment{i}__Q`, i = 1..5 | 12x1xn | true natural coordinates (1 = force plate) |
/// | `Segment{i}__rM`, i = 2..5 | 3 x markers x n | markers without artefact or noise |
/// | `Segment{i}__Omega`, `__Alpha`, i = 2..5 | 3x1xn | angular velocity, acceleration (ICS) |
/// | `Segment{i}__V`, `__A`, i = 2..5 | 3x1xn | velocity, acceleration of the centre of mass |
/// | `Joint{j}__Euler`, j = 2..4 | 1x3xn | JCS angles (rad; ankle ZYX, knee and hip ZXY) |
/// | `Joint{j}__dj`, j = 2..4 | 3x1xn | JCS displacements (m; zero) |
/// | `Joint{j}__F`, `__M`, j = 1..4 | 3x1xn | exact wrenches (N, N m, ICS): 1 the foot on the plate at the centre of pressure, 2..4 the proximal on the distal segment at its `rP` |
pub fn truth_arrays(s: &SyntheticTrial) -> Vec<(String, MatArray)> {
    let t = &s.truth;
    let n = t.time.len();
    let mut out = vec![
        ("f".to_string(), MatArray::scalar(t.rate)),
        ("seed".to_string(), MatArray::scalar(t.seed as f64)),
        ("t".to_string(), MatArray::new(vec![1, n], t.time.clone())),
    ];
    if !t.heel_strikes.is_empty() {
        let frames = t.heel_strikes.iter().map(|&k| (k + 1) as f64).collect();
        out.push((
            "heel_strikes".to_string(),
            MatArray::new(vec![1, t.heel_strikes.len()], frames),
        ));
    }
    let vectors = |out: &mut Vec<(String, MatArray)>, name: String, v: &[Vector3<f64>]| {
        if !v.is_empty() {
            out.push((name, MatArray::from_vectors3(v)));
        }
    };
    for (i, s) in t.segments.iter().enumerate() {
        let name = |f: &str| format!("Segment{}__{f}", i + 1);
        out.push((name("Q"), MatArray::from_coordinates(&s.q)));
        if i == 0 {
            continue;
        }
        if s.markers.n_markers > 0 {
            out.push((name("rM"), MatArray::from_markers(&s.markers)));
        }
        vectors(&mut out, name("Omega"), &s.omega);
        vectors(&mut out, name("Alpha"), &s.alpha);
        vectors(&mut out, name("V"), &s.v_com);
        vectors(&mut out, name("A"), &s.a_com);
    }
    for (j, w) in t.joints.iter().enumerate() {
        let name = |f: &str| format!("Joint{}__{f}", j + 1);
        if j > 0 && !w.angles.is_empty() {
            let data = w.angles.iter().flat_map(|a| a.iter().copied()).collect();
            out.push((name("Euler"), MatArray::new(vec![1, 3, n], data)));
        }
        if j > 0 {
            vectors(&mut out, name("dj"), &w.displacements);
        }
        vectors(&mut out, name("F"), &w.force);
        vectors(&mut out, name("M"), &w.moment);
    }
    out
}

/// Writes `dir/Segment.mat`, `dir/Joint.mat` ([`crate::mat::save_trial`]) and
/// `dir/truth.mat` ([`truth_arrays`]) of `s`; the directory must exist.
///
/// # Errors
/// As [`crate::mat::save_trial`] and [`crate::mat::write_arrays`].
pub fn save(s: &SyntheticTrial, dir: impl AsRef<Path>) -> Result<(), MatError> {
    let dir = dir.as_ref();
    save_trial(&s.trial, dir.join("Segment.mat"), dir.join("Joint.mat"))?;
    let arrays = truth_arrays(s);
    let refs: Vec<(&str, &MatArray)> = arrays.iter().map(|(n, a)| (n.as_str(), a)).collect();
    write_arrays(dir.join("truth.mat"), &refs)
}
