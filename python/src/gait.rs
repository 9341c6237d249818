//! Gait cycles of a C3D trial and their time normalisation (`kid3d::gait`).

use pyo3::prelude::*;

use kid3d::gait::cycles::cycles;
use kid3d::gait::events::file_events;
use kid3d::gait::normalise::normalise;
use kid3d::gait::pipeline::GaitOptions;
use kid3d::model::Side;

use crate::arrays::{self, input};
use crate::errors::{self, guard};
use crate::model::c3d_arg;

/// gait_cycles(c3d, side) -> list[tuple[float, float, float]]
///
/// The gait cycles of `side` ("right" or "left") from the foot strikes and foot offs of
/// the file's EVENT group: one (start, foot_off, end) a cycle, 0-based (fractional) frame
/// indices from one foot strike to the next of the same foot, cycles of implausible
/// duration (0.4 to 3 s) or without one foot off left out. `c3d` is a path or a
/// kid3d.C3d. ValueError when the file holds no foot event of that side.
#[pyfunction]
pub fn gait_cycles(
    py: Python<'_>,
    c3d: &Bound<'_, PyAny>,
    side: &str,
) -> PyResult<Vec<(f64, f64, f64)>> {
    let what = "gait_cycles";
    guard(what, || {
        let side = match side.trim().to_ascii_lowercase().as_str() {
            "right" | "r" => Side::Right,
            "left" | "l" => Side::Left,
            _ => {
                return Err(errors::value(format!(
                    "{what}: side = {side:?}: expected \"right\" or \"left\""
                )));
            }
        };
        let c = c3d_arg(py, c3d, what)?;
        let (events, _) = file_events(&c);
        if !events.iter().any(|e| e.side == side) {
            return Err(errors::value(format!(
                "{what}: the file holds no foot strike or foot off of the {side} side"
            )));
        }
        let (found, _) = cycles(
            &events,
            side,
            c.point_rate,
            GaitOptions::default().cycle_durations,
        );
        Ok(found.iter().map(|c| (c.start, c.foot_off, c.end)).collect())
    })
}

/// normalise_cycles(values, cycles, points=101) -> numpy.ndarray
///
/// Each cycle of `values` (frames first, any trailing shape) resampled by linear
/// interpolation to `points` points from its start to its end (0 to 100 %): an array
/// (n_cycles, points, ...). `cycles` holds (start, end) or (start, foot_off, end) frame
/// indices, as gait_cycles gives them. NaN frames give NaN where they are used. ValueError
/// naming the cycle when it lies outside the frames or is empty.
#[pyfunction]
#[pyo3(signature = (values, cycles, points=101))]
pub fn normalise_cycles<'py>(
    py: Python<'py>,
    values: &Bound<'py, PyAny>,
    cycles: Vec<Vec<f64>>,
    points: usize,
) -> PyResult<Bound<'py, numpy::PyArrayDyn<f64>>> {
    let what = "normalise_cycles";
    guard(what, || {
        let v = input(values, &format!("{what}: values"))?;
        let shape = v.shape().to_vec();
        let Some((&n, rest)) = shape.split_first() else {
            return Err(errors::value(format!(
                "{what}: values must have a frame axis"
            )));
        };
        let width: usize = rest.iter().product();
        let data = v.data();
        let mut spans = Vec::with_capacity(cycles.len());
        for (k, c) in cycles.iter().enumerate() {
            let (start, end) = match c.as_slice() {
                [a, b] | [a, _, b] => (*a, *b),
                _ => {
                    return Err(errors::value(format!(
                        "{what}: cycle {k} has {} values; expected (start, end) or (start, foot_off, end)",
                        c.len()
                    )));
                }
            };
            spans.push((start, end));
        }
        let mut out = Vec::with_capacity(cycles.len() * points * width);
        for (k, &(start, end)) in spans.iter().enumerate() {
            let mut block = vec![0.0; points * width];
            for col in 0..width {
                let series: Vec<f64> = (0..n).map(|i| data[i * width + col]).collect();
                let y = normalise(&series, start, end, points)
                    .map_err(|e| errors::value(format!("{what}: cycle {k}: {e}")))?;
                for (p, yv) in y.into_iter().enumerate() {
                    block[p * width + col] = yv;
                }
            }
            out.extend(block);
        }
        let mut out_shape = vec![cycles.len(), points];
        out_shape.extend_from_slice(rest);
        arrays::from_values(py, &out_shape, out)
    })
}
