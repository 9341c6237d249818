//! Joint power: the rate of work of a joint moment, `P = M · (ω_d − ω_p)` (W), with `M` the
//! moment of the proximal segment on the distal one and `ω_d`, `ω_p` the angular velocities
//! of the distal and proximal segments (Winter 2009, *Biomechanics and Motor Control of
//! Human Movement*, ch. 6). Positive power is generated (concentric), negative absorbed.
//!
//! The angular velocity of a segment comes from its rotation `R` over frames:
//! `ω̃ = Ṙ Rᵀ`, with `Ṙ` by central differences (MATLAB's `gradient`, one-sided at the
//! ends) and the skew-symmetric part taken, then low-pass filtered as the toolbox filters
//! the angular velocity of its VE and WQ methods. Power is frame-independent (a dot
//! product), and the same for a mirrored limb (both factors change sign).

use nalgebra::{Matrix3, Vector3};

use kid3d_rigid::signal::{Butterworth, derivative};

use crate::error::{GaitError, Result};

type V = Vector3<f64>;

/// The angular velocity (rad/s, in the frame `R` maps into) of a rotation series sampled at
/// `rate` Hz, filtered by `filter` when given.
///
/// # Errors
/// [`GaitError::InvalidOption`] for a bad rate or fewer than 2 frames;
/// [`GaitError::Shape`] when the series is too short for the filter.
///
/// ```
/// use nalgebra::{Matrix3, Rotation3, Vector3};
/// use kid3d_gait::power::angular_velocity;
/// // a steady spin of 2 rad/s about Y
/// let r: Vec<Matrix3<f64>> = (0..50)
///     .map(|i| Rotation3::from_axis_angle(&Vector3::y_axis(), 2.0 * i as f64 / 100.0).into_inner())
///     .collect();
/// let w = angular_velocity(&r, 100.0, None)?;
/// approx::assert_relative_eq!(w[20], Vector3::new(0.0, 2.0, 0.0), epsilon = 1e-3);
/// # Ok::<(), kid3d_gait::GaitError>(())
/// ```
pub fn angular_velocity(
    r: &[Matrix3<f64>],
    rate: f64,
    filter: Option<&Butterworth>,
) -> Result<Vec<V>> {
    if !(rate.is_finite() && rate > 0.0) || r.len() < 2 {
        return Err(GaitError::InvalidOption {
            name: "angular velocity rate or frames",
            value: if r.len() < 2 { r.len() as f64 } else { rate },
            reason: "needs a finite positive rate and at least 2 frames",
        });
    }
    let rd = derivative(r, 1.0 / rate).map_err(|_| GaitError::InvalidOption {
        name: "rate",
        value: rate,
        reason: "must be finite and positive",
    })?;
    let w: Vec<V> = rd
        .iter()
        .zip(r)
        .map(|(d, r)| {
            let s = d * r.transpose();
            V::new(
                s[(2, 1)] - s[(1, 2)],
                s[(0, 2)] - s[(2, 0)],
                s[(1, 0)] - s[(0, 1)],
            ) * 0.5
        })
        .collect();
    match filter {
        None => Ok(w),
        Some(bw) => bw.filtfilt(&w).map_err(|_| GaitError::Shape {
            what: "angular velocity (too few frames for the filter)".into(),
            expected: kid3d_rigid::signal::FILTFILT_PAD + 1,
            got: w.len(),
        }),
    }
}

/// `P = M · (ω_d − ω_p)` frame by frame (W).
///
/// ```
/// use nalgebra::Vector3;
/// use kid3d_gait::power::joint_power;
/// let m = [Vector3::new(0.0, 0.0, 50.0)];
/// let p = joint_power(&m, &[Vector3::new(0.0, 0.0, 3.0)], &[Vector3::new(0.0, 0.0, 1.0)]);
/// assert_eq!(p, vec![100.0]);
/// ```
pub fn joint_power(moment: &[V], omega_distal: &[V], omega_proximal: &[V]) -> Vec<f64> {
    moment
        .iter()
        .zip(omega_distal.iter().zip(omega_proximal))
        .map(|(m, (d, p))| m.dot(&(d - p)))
        .collect()
}
