//! Time normalisation of a cycle to a fixed number of points (101: 0, 1, …, 100 % of the
//! cycle), and the mean and standard deviation over cycles.
//!
//! A series sampled at frames `0, 1, …, n − 1` is read at `x_k = s + k (e − s)/(P − 1)`,
//! `k = 0 … P − 1`, between the cycle's start `s` and end `e` (fractional frames), by
//! linear interpolation between the two frames around `x_k`; a NaN on either frame gives
//! NaN (nothing is made up).

use nalgebra::Vector3;

use crate::error::{GaitError, Result};

/// Default number of points of a normalised cycle (0 to 100 % in steps of 1 %).
pub const POINTS: usize = 101;

fn check(n: usize, start: f64, end: f64, points: usize) -> Result<()> {
    let bad = |reason| {
        Err(GaitError::BadCycle {
            start,
            end,
            foot_off: f64::NAN,
            reason,
        })
    };
    if points < 2 {
        return Err(GaitError::InvalidOption {
            name: "points",
            value: points as f64,
            reason: "a normalised cycle needs at least 2 points",
        });
    }
    if !(start.is_finite() && end.is_finite()) {
        return bad("the start and end must be finite");
    }
    if start < 0.0 || end > (n as f64 - 1.0) {
        return bad("the cycle lies outside the series' frames");
    }
    if end <= start {
        return bad("the cycle ends before it starts");
    }
    Ok(())
}

/// The linear-interpolation weights of the `points` samples of `[start, end]`.
fn samples(start: f64, end: f64, points: usize, n: usize) -> impl Iterator<Item = (usize, f64)> {
    (0..points).map(move |k| {
        let x = if k + 1 == points {
            end
        } else {
            start + (end - start) * k as f64 / (points - 1) as f64
        };
        let i = (x.floor() as usize).min(n - 1);
        (i, x - i as f64)
    })
}

/// `series` between frames `start` and `end`, at `points` equally spaced instants (see the
/// module docs).
///
/// # Errors
/// [`GaitError::BadCycle`] when the cycle lies outside the series or is reversed;
/// [`GaitError::InvalidOption`] for fewer than 2 points.
///
/// ```
/// use kid3d_gait::normalise::normalise;
/// let x: Vec<f64> = (0..11).map(|i| (i * i) as f64).collect();
/// let y = normalise(&x, 2.0, 4.0, 5)?; // 2, 2.5, 3, 3.5, 4
/// assert_eq!(y, vec![4.0, 6.5, 9.0, 12.5, 16.0]);
/// # Ok::<(), kid3d_gait::GaitError>(())
/// ```
pub fn normalise(series: &[f64], start: f64, end: f64, points: usize) -> Result<Vec<f64>> {
    let n = series.len();
    check(n, start, end, points)?;
    Ok(samples(start, end, points, n)
        .map(|(i, t)| {
            if t == 0.0 {
                series[i]
            } else {
                series[i] * (1.0 - t) + series[i + 1] * t
            }
        })
        .collect())
}

/// [`normalise`] of each component of a series of vectors.
///
/// # Errors
/// As [`normalise`].
pub fn normalise_vectors(
    series: &[Vector3<f64>],
    start: f64,
    end: f64,
    points: usize,
) -> Result<Vec<Vector3<f64>>> {
    let n = series.len();
    check(n, start, end, points)?;
    Ok(samples(start, end, points, n)
        .map(|(i, t)| {
            if t == 0.0 {
                series[i]
            } else {
                series[i] * (1.0 - t) + series[i + 1] * t
            }
        })
        .collect())
}

/// The mean and sample standard deviation, point by point, of curves of equal length.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MeanSd {
    /// The mean at each point.
    pub mean: Vec<f64>,
    /// The sample standard deviation (`n − 1` in the denominator; 0 for one curve).
    pub sd: Vec<f64>,
    /// The number of curves.
    pub n: usize,
}

/// The mean ± SD of `curves` (each of the same length); NaN where a curve is NaN, empty
/// for no curves.
///
/// ```
/// use kid3d_gait::normalise::mean_sd;
/// let m = mean_sd(&[vec![1.0, 2.0], vec![3.0, 2.0]]);
/// assert_eq!(m.mean, vec![2.0, 2.0]);
/// assert_eq!(m.sd, vec![2f64.sqrt(), 0.0]);
/// ```
pub fn mean_sd(curves: &[Vec<f64>]) -> MeanSd {
    let n = curves.len();
    let Some(len) = curves.first().map(Vec::len) else {
        return MeanSd::default();
    };
    let mut mean = vec![0.0; len];
    let mut sd = vec![0.0; len];
    for k in 0..len {
        let m = curves
            .iter()
            .map(|c| c.get(k).copied().unwrap_or(f64::NAN))
            .sum::<f64>()
            / n as f64;
        mean[k] = m;
        sd[k] = if n > 1 {
            (curves
                .iter()
                .map(|c| (c.get(k).copied().unwrap_or(f64::NAN) - m).powi(2))
                .sum::<f64>()
                / (n - 1) as f64)
                .sqrt()
        } else {
            0.0
        };
    }
    MeanSd { mean, sd, n }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_linear_series_normalises_exactly_and_ends_on_the_events() {
        let x: Vec<f64> = (0..200).map(|i| 3.0 * i as f64 - 7.0).collect();
        let y = normalise(&x, 12.4, 131.9, 101).unwrap();
        assert_eq!(y.len(), 101);
        for (k, v) in y.iter().enumerate() {
            let t = 12.4 + (131.9 - 12.4) * k as f64 / 100.0;
            approx::assert_relative_eq!(*v, 3.0 * t - 7.0, epsilon = 1e-10);
        }
        approx::assert_relative_eq!(y[100], 3.0 * 131.9 - 7.0, epsilon = 1e-12);
    }

    #[test]
    fn nan_frames_give_nan_and_bad_cycles_are_errors() {
        let mut x = vec![1.0; 20];
        x[10] = f64::NAN;
        let y = normalise(&x, 0.0, 19.0, 20).unwrap();
        assert!(y[10].is_nan() && y[9].is_finite());
        assert!(normalise(&x, 5.0, 5.0, 101).is_err());
        assert!(normalise(&x, -0.5, 5.0, 101).is_err());
        assert!(normalise(&x, 0.0, 19.5, 101).is_err());
        assert!(normalise(&x, 0.0, 5.0, 1).is_err());
    }
}
