//! Small geometric constructions on one frame: checked unit vectors, the Plug-in Gait chord
//! construction, and the least-squares rigid fit of a marker cluster.

use nalgebra::{Matrix3, Matrix4, SymmetricEigen, UnitQuaternion, Vector3, Vector4};

type V = Vector3<f64>;

/// Relative tolerance under which a vector is taken as zero (two points coincide, or two
/// directions are parallel): `1e-7` (0.1 µm on a 1 m scale, 1e-7 rad between directions).
pub const DEGENERATE: f64 = 1e-7;

/// Why a unit vector could not be made.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Degenerate;

/// `v / |v|` when `v` is finite and `|v| > DEGENERATE · scale`; a NaN vector when `v` is not
/// finite (missing data propagate, and are reported by the caller); `Err` when finite but
/// (relatively) zero.
#[inline]
pub(crate) fn unit(v: V, scale: f64) -> Result<V, Degenerate> {
    let n = v.norm();
    if !n.is_finite() {
        return Ok(V::repeat(f64::NAN));
    }
    if n <= DEGENERATE * scale {
        return Err(Degenerate);
    }
    Ok(v / n)
}

/// `a × b / |a × b|`, checked against `|a| |b|` (parallel or zero inputs are degenerate).
#[inline]
pub(crate) fn unit_cross(a: V, b: V) -> Result<V, Degenerate> {
    let c = a.cross(&b);
    let scale = a.norm() * b.norm();
    if scale.is_finite() && scale <= DEGENERATE * DEGENERATE {
        return Err(Degenerate);
    }
    unit(c, scale)
}

/// The Plug-in Gait chord construction (Davis et al. 1991; Vicon's *Plug-in Gait* reference):
/// the joint centre `J` that lies in the plane of the lateral marker `m`, the proximal joint
/// centre `p` and the wand marker `w`, at distance `offset` from `m` (half the joint width
/// plus the marker radius), with a right angle at `J` between `J→p` and `J→m`, on the side of
/// the line `m→p` opposite the wand:
///
/// ```text
/// ĥ = (p − m)/|p − m|,  cos α = offset/|p − m|,
/// n̂ = −(d − (d·ĥ) ĥ)/|…|  with d = w − m,
/// J = m + offset (cos α ĥ + sin α n̂).
/// ```
///
/// NaN when an input is NaN; `Err` when `m`, `p` and `w` are collinear or `offset ≥ |p − m|`.
pub(crate) fn chord(offset: f64, m: V, p: V, w: V) -> Result<V, Degenerate> {
    let h = p - m;
    let l = h.norm();
    if !l.is_finite() || !(w - m).norm().is_finite() {
        return Ok(V::repeat(f64::NAN));
    }
    if l <= offset || l <= DEGENERATE {
        return Err(Degenerate);
    }
    let hu = h / l;
    let d = w - m;
    let n = unit(-(d - hu * d.dot(&hu)), d.norm())?;
    let cos = offset / l;
    let sin = (1.0 - cos * cos).sqrt();
    Ok(m + offset * (cos * hu + sin * n))
}

/// The rotation nearest to `m` in the sense of `max tr(Rᵀ m)` (for `m = Σ bₖ aₖᵀ` the
/// rotation of the least-squares fit `bₖ ≈ R aₖ`), by Horn's quaternion method (Horn 1987,
/// J Opt Soc Am A 4:629–642): the eigenvector of the largest eigenvalue of the symmetric 4×4
/// matrix built from `m`. `None` when that eigenvalue is not simple (markers collinear: the
/// rotation about their line is not determined) or `m` is not finite.
pub(crate) fn nearest_rotation(m: &Matrix3<f64>) -> Option<Matrix3<f64>> {
    if !m.iter().all(|x| x.is_finite()) {
        return None;
    }
    // Horn's S with S_xy = Σ a_x b_y is mᵀ.
    let s = m.transpose();
    let (sxx, sxy, sxz) = (s[(0, 0)], s[(0, 1)], s[(0, 2)]);
    let (syx, syy, syz) = (s[(1, 0)], s[(1, 1)], s[(1, 2)]);
    let (szx, szy, szz) = (s[(2, 0)], s[(2, 1)], s[(2, 2)]);
    let n = Matrix4::new(
        sxx + syy + szz,
        syz - szy,
        szx - sxz,
        sxy - syx,
        syz - szy,
        sxx - syy - szz,
        sxy + syx,
        szx + sxz,
        szx - sxz,
        sxy + syx,
        -sxx + syy - szz,
        syz + szy,
        sxy - syx,
        szx + sxz,
        syz + szy,
        -sxx - syy + szz,
    );
    let eig = SymmetricEigen::new(n);
    let mut order = [0usize, 1, 2, 3];
    order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
    let (l0, l1) = (eig.eigenvalues[order[0]], eig.eigenvalues[order[1]]);
    let scale = m.norm().max(f64::MIN_POSITIVE);
    if l0 - l1 <= 1e-10 * scale {
        return None;
    }
    let q: Vector4<f64> = eig.eigenvectors.column(order[0]).into_owned();
    let uq = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[0], q[1], q[2], q[3]));
    Some(uq.to_rotation_matrix().into_inner())
}

/// Least-squares rigid fit `current[k] ≈ R reference[k] + t` over the markers present
/// (finite) in `current` (Kabsch / Horn): `None` when fewer than 3 are present or they are
/// collinear.
pub(crate) fn rigid_fit(reference: &[V], current: &[V]) -> Option<(Matrix3<f64>, V)> {
    let mut n = 0usize;
    let (mut ca, mut cb) = (V::zeros(), V::zeros());
    for (a, b) in reference.iter().zip(current) {
        if b.iter().all(|x| x.is_finite()) && a.iter().all(|x| x.is_finite()) {
            ca += a;
            cb += b;
            n += 1;
        }
    }
    if n < 3 {
        return None;
    }
    ca /= n as f64;
    cb /= n as f64;
    let mut h = Matrix3::zeros();
    for (a, b) in reference.iter().zip(current) {
        if b.iter().all(|x| x.is_finite()) && a.iter().all(|x| x.is_finite()) {
            h += (b - cb) * (a - ca).transpose();
        }
    }
    let r = nearest_rotation(&h)?;
    Some((r, cb - r * ca))
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use nalgebra::Rotation3;

    #[test]
    fn rigid_fit_recovers_a_known_pose_and_rejects_collinear_markers() {
        let r = Rotation3::from_euler_angles(0.3, -1.1, 2.5).into_inner();
        let t = V::new(0.4, -0.2, 1.3);
        let a = [
            V::new(0.1, 0.0, 0.0),
            V::new(0.0, 0.2, 0.0),
            V::new(0.0, 0.0, 0.15),
            V::new(0.05, 0.05, 0.02),
        ];
        let b: Vec<V> = a.iter().map(|p| r * p + t).collect();
        let (rf, tf) = rigid_fit(&a, &b).unwrap();
        assert_relative_eq!(rf, r, epsilon = 1e-12);
        assert_relative_eq!(tf, t, epsilon = 1e-12);
        // three coplanar markers suffice; a missing one is skipped
        let mut b3 = b.clone();
        b3[3] = V::repeat(f64::NAN);
        let (rf, _) = rigid_fit(&a, &b3).unwrap();
        assert_relative_eq!(rf, r, epsilon = 1e-12);
        // a rotation of 180° (the quaternion's scalar part 0) is found too
        let r180 = Rotation3::from_axis_angle(&V::y_axis(), std::f64::consts::PI).into_inner();
        let b180: Vec<V> = a.iter().map(|p| r180 * p).collect();
        assert_relative_eq!(rigid_fit(&a, &b180).unwrap().0, r180, epsilon = 1e-12);
        let line = [V::zeros(), V::x(), 2.0 * V::x()];
        assert!(rigid_fit(&line, &line).is_none());
        assert!(rigid_fit(&a[..2], &b[..2]).is_none());
    }

    #[test]
    fn chord_point_is_at_the_offset_with_a_right_angle_away_from_the_wand() {
        let m = V::new(0.08, 0.0, 0.0);
        let p = V::new(0.0, 0.4, 0.0);
        let w = V::new(0.09, 0.2, 0.0);
        let j = chord(0.05, m, p, w).unwrap();
        assert_relative_eq!((j - m).norm(), 0.05, epsilon = 1e-15);
        assert_relative_eq!((p - j).dot(&(m - j)), 0.0, epsilon = 1e-15);
        assert_relative_eq!(j.z, 0.0, epsilon = 1e-15);
        // medial of the marker (x smaller), the wand being lateral
        assert!(j.x < m.x);
        assert!(chord(0.5, m, p, w).is_err());
        assert!(chord(0.05, m, p, m + 2.0 * (p - m)).is_err());
        assert!(chord(0.05, m, V::repeat(f64::NAN), w).unwrap().x.is_nan());
    }

    #[test]
    fn unit_vectors_reject_zero_and_parallel_inputs_and_propagate_nan() {
        assert!(unit(V::zeros(), 1.0).is_err());
        assert!(unit_cross(V::x(), 2.0 * V::x()).is_err());
        assert!(unit_cross(V::x(), V::zeros()).is_err());
        assert!(unit(V::repeat(f64::NAN), 1.0).unwrap().x.is_nan());
        assert_relative_eq!(unit_cross(V::x(), V::y()).unwrap(), V::z());
    }
}
