//! A force plate's geometry and load at the point rate, in the laboratory frame: what the
//! assignment to feet works on.
//!
//! The load is the **ground reaction**, the action of the plate on what stands on it: its
//! force `F` (upward in stance) and its moment `M_C` about the centre `C` of the working
//! surface; for another point `O`, `M_O = M_C + (C − O) × F`. The C3D reader gives each
//! plate's load as its channels and corners define it, which in every file of `../shared`
//! is this reaction; since a foot can only push down on a plate, the sign is checked
//! against the laboratory's vertical ([`PlateLoad::from_plate`]) rather than assumed. The
//! toolbox's `Joint(1)`, the action of the foot on the plate, is its opposite
//! ([`crate::wrench`]).

use nalgebra::Vector3;

use kid3d_c3d::ForcePlate;

use crate::error::{GaitError, Result};

type V = Vector3<f64>;

/// One force plate at the point rate (laboratory frame, SI units).
#[derive(Clone, Debug, PartialEq)]
pub struct PlateLoad {
    /// The plate's 0-based number in the file's `FORCE_PLATFORM` group.
    pub index: usize,
    /// The corners (m), in the plate's quadrant order (`+x+y, −x+y, −x−y, +x−y`).
    pub corners: [V; 4],
    /// The centre of the working surface, the mean of the corners (m).
    pub centre: V,
    /// The plate's axes in the laboratory (unit vectors `x`, `y`, `z`; `z` is the surface's
    /// normal, usually pointing down into the plate).
    pub axes: [V; 3],
    /// Ground reaction force (N), one a point frame.
    pub force: Vec<V>,
    /// Ground reaction moment about [`PlateLoad::centre`] (N m), one a point frame.
    pub moment: Vec<V>,
}

impl PlateLoad {
    /// The plate of a C3D file at the point rate: force and moment are the means of each
    /// frame's analog samples ([`ForcePlate::at_point_rate`]), as the ground reaction. `up`
    /// is the laboratory's upward vertical: when the plate's normal force points down over
    /// the frames where it is loaded (above 20 N), the file's channels give the action on
    /// the plate and the load is negated; the second value says so.
    pub fn from_plate(plate: &ForcePlate, up: &V) -> (Self, bool) {
        let series = plate.at_point_rate();
        let v = |a: &[f64; 3]| V::from(*a);
        let mut p = PlateLoad {
            index: plate.index,
            corners: plate.corners.map(|c| v(&c)),
            centre: v(&plate.centre),
            axes: plate.axes.map(|a| v(&a)),
            force: series.force.iter().map(v).collect(),
            moment: series.moment.iter().map(v).collect(),
        };
        let n = p.normal();
        let upward: f64 = p
            .force
            .iter()
            .filter(|f| f.dot(&n).abs() > 20.0)
            .map(|f| f.dot(up))
            .filter(|x| x.is_finite())
            .sum();
        let flip = upward < 0.0;
        if flip {
            p.force.iter_mut().for_each(|f| *f = -*f);
            p.moment.iter_mut().for_each(|m| *m = -*m);
        }
        (p, flip)
    }

    /// A plate from its corners (the quadrant order of the C3D guide) and its load, its axes
    /// made as the C3D reader makes them: `x ∥ c1 + c4 − c2 − c3`, `y ∥ c1 + c2 − c3 − c4`,
    /// `z = x × y`, orthonormalised.
    ///
    /// # Errors
    /// [`GaitError::Shape`] when force and moment differ in length;
    /// [`GaitError::InvalidOption`] when the corners are degenerate or not finite.
    pub fn new(index: usize, corners: [V; 4], force: Vec<V>, moment: Vec<V>) -> Result<Self> {
        if force.len() != moment.len() {
            return Err(GaitError::Shape {
                what: format!("plate {index} moment"),
                expected: force.len(),
                got: moment.len(),
            });
        }
        let [c1, c2, c3, c4] = corners;
        let bad = |v: f64| GaitError::InvalidOption {
            name: "plate corners",
            value: v,
            reason: "the corners must be finite and span a surface",
        };
        if let Some(x) = corners
            .iter()
            .flat_map(|c| c.iter())
            .find(|x| !x.is_finite())
        {
            return Err(bad(*x));
        }
        let x = (c1 + c4 - c2 - c3)
            .try_normalize(1e-12)
            .ok_or_else(|| bad(0.0))?;
        let y0 = c1 + c2 - c3 - c4;
        let z = x.cross(&y0).try_normalize(1e-12).ok_or_else(|| bad(0.0))?;
        let y = z.cross(&x);
        Ok(PlateLoad {
            index,
            corners,
            centre: (c1 + c2 + c3 + c4) * 0.25,
            axes: [x, y, z],
            force,
            moment,
        })
    }

    /// Number of frames.
    pub fn n_frames(&self) -> usize {
        self.force.len()
    }

    /// The surface normal (unit).
    pub fn normal(&self) -> V {
        self.axes[2]
    }

    /// The load along the normal at frame `i`: `|F · z|` (N), NaN when the force is.
    pub fn normal_load(&self, i: usize) -> f64 {
        self.force[i].dot(&self.axes[2]).abs()
    }

    /// The coordinates `(x, y)` of `p` projected on the surface, in the plate's axes about
    /// its centre (m).
    pub fn surface_coordinates(&self, p: &V) -> [f64; 2] {
        let d = p - self.centre;
        [d.dot(&self.axes[0]), d.dot(&self.axes[1])]
    }

    /// The height of `p` above the surface plane, `|(p − C) · z|` (m).
    pub fn height(&self, p: &V) -> f64 {
        (p - self.centre).dot(&self.axes[2]).abs()
    }

    /// The signed distance (m) from `p`'s projection to the surface's outline: negative
    /// inside (the depth), positive outside (the distance to the nearest edge line of the
    /// convex outline; exact for points whose nearest feature is an edge).
    pub fn outside_distance(&self, p: &V) -> f64 {
        let q = self.surface_coordinates(p);
        let c: Vec<[f64; 2]> = self
            .corners
            .iter()
            .map(|c| self.surface_coordinates(c))
            .collect();
        // orientation of the outline (corners in either turning order)
        let area: f64 = (0..4)
            .map(|k| {
                let (a, b) = (c[k], c[(k + 1) % 4]);
                a[0] * b[1] - b[0] * a[1]
            })
            .sum();
        let s = if area >= 0.0 { 1.0 } else { -1.0 };
        (0..4)
            .map(|k| {
                let (a, b) = (c[k], c[(k + 1) % 4]);
                let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
                let len = (ex * ex + ey * ey).sqrt().max(1e-12);
                // outward normal of a counter-clockwise edge: (ey, −ex)
                s * (ey * (q[0] - a[0]) - ex * (q[1] - a[1])) / len
            })
            .fold(f64::NEG_INFINITY, f64::max)
    }
}

/// A wrench (force `F`, moment `M_O` about a point `O`) resolved at its centre of pressure on
/// a plane of normal `n` through `O`: the point `r = O + d` of the plane where the moment has
/// no component across `n`, and the free moment `T n` about it:
///
/// `d = (n × M_O) / (n · F)`, `T = n · (M_O − d × F)`.
///
/// `None` when `n · F` is zero or any input is not finite.
///
/// ```
/// use nalgebra::Vector3;
/// use kid3d_gait::plate::centre_of_pressure;
/// // 700 N straight up at (0.1, 0.2, 0) with a free moment of 2 N m, seen from the origin
/// let (f, r, t) = (Vector3::new(0.0, 0.0, 700.0), Vector3::new(0.1, 0.2, 0.0), Vector3::new(0.0, 0.0, 2.0));
/// let m_o = r.cross(&f) + t;
/// let (cop, free) = centre_of_pressure(&f, &m_o, &Vector3::zeros(), &Vector3::z()).unwrap();
/// approx::assert_relative_eq!(cop, r, epsilon = 1e-12);
/// approx::assert_relative_eq!(free, t, epsilon = 1e-12);
/// ```
pub fn centre_of_pressure(force: &V, moment: &V, origin: &V, normal: &V) -> Option<(V, V)> {
    let fn_ = normal.dot(force);
    if fn_ == 0.0 || !fn_.is_finite() || !moment.iter().all(|x| x.is_finite()) {
        return None;
    }
    let d = normal.cross(moment) / fn_;
    let t = normal.dot(&(moment - d.cross(force)));
    Some((origin + d, normal * t))
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn square(cx: f64) -> PlateLoad {
        // corners of a 0.5 x 0.6 plate, z down (C3D habit)
        let c = |x: f64, y: f64| V::new(cx + x, y, 0.0);
        PlateLoad::new(
            0,
            [c(-0.25, 0.3), c(0.25, 0.3), c(0.25, -0.3), c(-0.25, -0.3)],
            vec![V::zeros()],
            vec![V::zeros()],
        )
        .unwrap()
    }

    #[test]
    fn outline_distance_is_negative_inside_and_the_edge_distance_outside() {
        let p = square(1.0);
        assert_relative_eq!(p.outside_distance(&V::new(1.0, 0.0, 0.3)), -0.25);
        assert_relative_eq!(
            p.outside_distance(&V::new(1.3, 0.0, 0.0)),
            0.05,
            epsilon = 1e-12
        );
        assert_relative_eq!(
            p.outside_distance(&V::new(1.0, -0.4, 0.0)),
            0.1,
            epsilon = 1e-12
        );
        assert_relative_eq!(p.height(&V::new(1.0, 0.0, 0.3)), 0.3);
        // its axes: x = -X, y = +Y, z = -Z for these corners
        assert_relative_eq!(p.axes[2], V::new(0.0, 0.0, -1.0));
    }

    #[test]
    fn degenerate_corners_are_an_error() {
        let z = V::zeros();
        assert!(PlateLoad::new(0, [z; 4], vec![], vec![]).is_err());
        let n = V::new(f64::NAN, 0.0, 0.0);
        assert!(PlateLoad::new(0, [n, z, z, z], vec![], vec![]).is_err());
    }

    #[test]
    fn centre_of_pressure_of_a_shifted_origin_is_the_same_point() {
        let f = V::new(30.0, -20.0, -650.0);
        let r = V::new(0.3, -0.1, 0.0);
        let t = V::new(0.0, 0.0, -1.5);
        for o in [V::zeros(), V::new(1.0, 2.0, 0.0)] {
            let m = (r - o).cross(&f) + t;
            let (cop, free) = centre_of_pressure(&f, &m, &o, &V::z()).unwrap();
            assert_relative_eq!(cop, r, epsilon = 1e-12);
            assert_relative_eq!(free, t, epsilon = 1e-12);
        }
        assert!(centre_of_pressure(&V::x(), &V::zeros(), &V::zeros(), &V::z()).is_none());
    }
}
