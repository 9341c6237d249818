//! The native module `kid3d._kid3d` of the `kid3d` Python package.
//!
//! A thin layer over the Rust crate `kid3d`: it converts and checks NumPy arrays (zero copy
//! for C-contiguous float64 input), releases the GIL around every computation, maps errors
//! onto the exception classes of `kid3d._errors` and turns a Rust panic into
//! `kid3d.InternalError`. It holds no biomechanics. Conventions: frames first, float64,
//! C-contiguous out; Python indices are MATLAB's minus one.

mod arrays;
mod batch;
mod bench;
mod c3d;
mod dynamics;
mod errors;
mod functional;
mod gait;
mod kinematics;
mod landmarks;
mod mbo;
mod model;
mod signal;
mod trial;

use pyo3::prelude::*;

/// _panic_for_testing(detached) -> None
///
/// Panics in Rust, with the GIL held or released: the test that a panic reaches Python as
/// kid3d.InternalError, never as pyo3's PanicException.
#[pyfunction]
fn _panic_for_testing(py: Python<'_>, detached: bool) -> PyResult<()> {
    errors::guard("_panic_for_testing", || {
        if detached {
            errors::detach(py, "_panic_for_testing", || {
                panic!("deliberate panic (GIL released)")
            })
        } else {
            panic!("deliberate panic (GIL held)")
        }
    })
}

#[pymodule]
fn _kid3d(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<trial::PySegment>()?;
    m.add_class::<trial::PyTrial>()?;
    m.add_class::<kinematics::SegmentFrames>()?;
    m.add_class::<kinematics::JointKinematics>()?;
    m.add_class::<landmarks::LandmarkKinematics>()?;
    m.add_class::<dynamics::PyInverseDynamics>()?;
    m.add_class::<mbo::PyReport>()?;
    m.add_class::<c3d::PyC3d>()?;
    m.add_class::<c3d::PyForcePlate>()?;
    m.add_class::<c3d::PyPlateSeries>()?;
    m.add_class::<c3d::PyEvent>()?;
    m.add_function(wrap_pyfunction!(c3d::read_c3d, m)?)?;
    m.add_function(wrap_pyfunction!(gait::gait_cycles, m)?)?;
    m.add_function(wrap_pyfunction!(gait::normalise_cycles, m)?)?;
    m.add_function(wrap_pyfunction!(gait::analyse_gait, m)?)?;
    m.add_function(wrap_pyfunction!(c3d::write_c3d, m)?)?;
    m.add_function(wrap_pyfunction!(trial::load_mat, m)?)?;
    m.add_function(wrap_pyfunction!(trial::save_mat, m)?)?;
    m.add_function(wrap_pyfunction!(trial::read_mat_arrays, m)?)?;
    m.add_function(wrap_pyfunction!(trial::write_mat_arrays, m)?)?;
    m.add_function(wrap_pyfunction!(kinematics::q2tuv, m)?)?;
    m.add_function(wrap_pyfunction!(kinematics::q2tuw, m)?)?;
    m.add_function(wrap_pyfunction!(kinematics::q2twu, m)?)?;
    m.add_function(wrap_pyfunction!(kinematics::segment_frames, m)?)?;
    m.add_function(wrap_pyfunction!(kinematics::joint_kinematics, m)?)?;
    m.add_function(wrap_pyfunction!(signal::lowpass, m)?)?;
    m.add_function(wrap_pyfunction!(signal::derivative, m)?)?;
    m.add_function(wrap_pyfunction!(functional::score, m)?)?;
    m.add_function(wrap_pyfunction!(functional::sara, m)?)?;
    m.add_function(wrap_pyfunction!(landmarks::landmark_kinematics, m)?)?;
    m.add_function(wrap_pyfunction!(dynamics::inverse_dynamics, m)?)?;
    m.add_function(wrap_pyfunction!(dynamics::_eager_reference, m)?)?;
    m.add_function(wrap_pyfunction!(mbo::optimise, m)?)?;
    m.add_function(wrap_pyfunction!(model::markersets, m)?)?;
    m.add_function(wrap_pyfunction!(model::trial_from_markers, m)?)?;
    m.add_function(wrap_pyfunction!(model::trial_from_c3d, m)?)?;
    m.add_function(wrap_pyfunction!(model::guess_markerset_py, m)?)?;
    m.add_function(wrap_pyfunction!(batch::_batch_run, m)?)?;
    m.add_function(wrap_pyfunction!(batch::_batch_plan, m)?)?;
    m.add_function(wrap_pyfunction!(batch::_batch_trial, m)?)?;
    m.add_function(wrap_pyfunction!(batch::generate_trials_py, m)?)?;
    m.add_function(wrap_pyfunction!(_panic_for_testing, m)?)?;
    m.add_function(wrap_pyfunction!(bench::_bench, m)?)?;
    Ok(())
}
