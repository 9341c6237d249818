//! Force platforms (C3D user guide, "The FORCE_PLATFORM group"; types 1–4).
//!
//! Each plate's analog channels (`FORCE_PLATFORM:CHANNEL`), after removing the `ZERO`
//! baseline, give the force `F` and the moment `M_O` about the plate's measurement origin
//! in the plate's frame:
//!
//! * type 1: `Fx Fy Fz Px Py Tz`: the centre of pressure `(Px, Py)` on the surface,
//!   relative to its centre, and the free moment `Tz`; `M_C = (Px, Py, 0) × F + (0, 0, Tz)`;
//! * type 2: `Fx Fy Fz Mx My Mz` about the origin;
//! * type 3 (Kistler, 8 channels): `fx12 fx34 fy14 fy23 fz1 fz2 fz3 fz4`, with `a`, `b` the
//!   sensor offsets `ORIGIN(1)`, `ORIGIN(2)`: `F = (fx12 + fx34, fy14 + fy23, Σ fz)`,
//!   `Mx = b (fz1 + fz2 − fz3 − fz4)`, `My = a (−fz1 + fz2 + fz3 − fz4)`,
//!   `Mz = b (fx34 − fx12) + a (fy14 − fy23)`;
//! * type 4: type 2 after the 6 × 6 calibration matrix: `[F; M] = CAL_MATRIX · s`.
//!
//! For types 2–4 the moment about the centre of the working surface is
//! `M_C = M_O − o × F`, where `o` (plate frame) locates the surface centre from the
//! measurement origin: `ORIGIN` for types 2 and 4, `(0, 0, ORIGIN(3))` for type 3. The
//! guide's `ORIGIN` has a negative z (the origin is below the surface and z points down);
//! a positive z is the older AMTI convention (the vector from the surface centre to the
//! origin, which Vicon writes too) and is reversed, with a
//! [`WarningCode::PlateOrigin`](crate::WarningCode::PlateOrigin) warning, as ezc3d and
//! BTK do. The
//! plate frame's axes in the laboratory come from the corners (numbered in the quadrants
//! `+x+y, −x+y, −x−y, +x−y` of the plate frame): `x ∥ c1 + c4 − c2 − c3`,
//! `y ∥ c1 + c2 − c3 − c4`, `z = x × y`, made orthonormal. The surface centre `C` is the
//! mean of the corners. With `R` the plate-to-laboratory rotation:
//!
//! * force `R F`, moment about `C` `R M_C`;
//! * centre of pressure `C + R (−M_Cy / Fz, M_Cx / Fz, 0)` and free moment
//!   `R (0, 0, M_Cz − (x Fy − y Fx))` about it, NaN while `|Fz|` is below the contact
//!   threshold.
//!
//! Lengths are converted from `POINT:UNITS` to metres; moment channels are read in the unit
//! their `ANALOG:UNITS` names (`Nmm`, `Nm` …), else in N × `POINT:UNITS` (so that
//! `ORIGIN × F` and the moments agree).

/// A force platform's geometry and its load, in the laboratory frame, at the analog rate.
#[derive(Clone, Debug, PartialEq)]
pub struct ForcePlate {
    /// The plate's 0-based number in `FORCE_PLATFORM` (plates that cannot be processed
    /// are left out, so this may differ from the position in [`C3d::force_plates`](crate::C3d::force_plates)).
    pub index: usize,
    /// `FORCE_PLATFORM:TYPE` (1 to 4).
    pub plate_type: u8,
    /// The corners (m, laboratory frame), in the plate's quadrant order.
    pub corners: [[f64; 3]; 4],
    /// `FORCE_PLATFORM:ORIGIN` (m, plate frame), as stored.
    pub origin: [f64; 3],
    /// The centre of the working surface, the mean of the corners (m).
    pub centre: [f64; 3],
    /// The plate frame's axes in the laboratory frame (unit vectors: `axes[0]` is the
    /// plate's x axis …): the columns of the plate-to-laboratory rotation.
    pub axes: [[f64; 3]; 3],
    /// The analog channels (0-based) the plate's signals are on.
    pub channels: Vec<usize>,
    /// The calibration matrix of a type-4 plate (row-major: `cal[r][c]` multiplies channel
    /// `c` into output `r`).
    pub cal_matrix: Option<[[f64; 6]; 6]>,
    /// The frames (1-based, inclusive, counted from the first stored frame) whose mean was
    /// removed from each channel, when a baseline was removed.
    pub zero: Option<[usize; 2]>,
    /// The contact threshold (N) used for [`ForcePlate::cop`] and
    /// [`ForcePlate::free_moment`].
    pub contact_threshold: f64,
    /// Analog samples a point frame (for [`ForcePlate::at_point_rate`]).
    pub samples_per_frame: usize,
    /// Force measured by the plate (N), laboratory frame, one a sample.
    pub force: Vec<[f64; 3]>,
    /// Moment about the surface centre (N m), laboratory frame.
    pub moment: Vec<[f64; 3]>,
    /// Centre of pressure (m), laboratory frame; NaN below the contact threshold.
    pub cop: Vec<[f64; 3]>,
    /// Free moment about the centre of pressure (N m), along the plate's normal; NaN below
    /// the contact threshold.
    pub free_moment: Vec<[f64; 3]>,
}

/// A plate's load at one rate.
#[derive(Clone, Debug, PartialEq)]
pub struct PlateSeries {
    /// Force (N).
    pub force: Vec<[f64; 3]>,
    /// Moment about the surface centre (N m).
    pub moment: Vec<[f64; 3]>,
    /// Centre of pressure (m), NaN below the contact threshold.
    pub cop: Vec<[f64; 3]>,
    /// Free moment (N m), NaN below the contact threshold.
    pub free_moment: Vec<[f64; 3]>,
}

pub(crate) type V3 = [f64; 3];

pub(crate) fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
pub(crate) fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
pub(crate) fn scale(a: V3, s: f64) -> V3 {
    [a[0] * s, a[1] * s, a[2] * s]
}
pub(crate) fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
pub(crate) fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
pub(crate) fn unit(a: V3) -> Option<V3> {
    let n = dot(a, a).sqrt();
    (n > 0.0 && n.is_finite()).then(|| scale(a, 1.0 / n))
}

impl ForcePlate {
    /// `R v`: a plate-frame vector in the laboratory frame.
    pub(crate) fn to_lab(&self, v: V3) -> V3 {
        let [x, y, z] = self.axes;
        add(add(scale(x, v[0]), scale(y, v[1])), scale(z, v[2]))
    }

    /// `Rᵀ v`: a laboratory vector in the plate frame.
    fn to_plate(&self, v: V3) -> V3 {
        [
            dot(self.axes[0], v),
            dot(self.axes[1], v),
            dot(self.axes[2], v),
        ]
    }

    /// Centre of pressure and free moment of the load `(force, moment about the centre)`
    /// in the laboratory frame; NaN below the threshold.
    pub fn cop_of(&self, force: V3, moment: V3) -> (V3, V3) {
        let f = self.to_plate(force);
        let m = self.to_plate(moment);
        // NaN forces count as no contact.
        if f[2]
            .abs()
            .partial_cmp(&self.contact_threshold)
            .is_none_or(|o| o.is_lt())
        {
            return ([f64::NAN; 3], [f64::NAN; 3]);
        }
        let x = -m[1] / f[2];
        let y = m[0] / f[2];
        let tz = m[2] - (x * f[1] - y * f[0]);
        (
            add(self.centre, self.to_lab([x, y, 0.0])),
            self.to_lab([0.0, 0.0, tz]),
        )
    }

    /// The load at the point rate: force and moment are the means of each point frame's
    /// analog samples; the centre of pressure and the free moment are those of that mean
    /// load (the mean of the samples' centres of pressure is not a centre of pressure, and
    /// is undefined where some samples are below the threshold).
    pub fn at_point_rate(&self) -> PlateSeries {
        let r = self.samples_per_frame.max(1);
        let mean = |v: &[V3]| -> Vec<V3> {
            v.chunks_exact(r)
                .map(|c| {
                    let s = c.iter().fold([0.0; 3], |a, &b| add(a, b));
                    scale(s, 1.0 / r as f64)
                })
                .collect()
        };
        let force = mean(&self.force);
        let moment = mean(&self.moment);
        let (cop, free_moment) = force
            .iter()
            .zip(&moment)
            .map(|(&f, &m)| self.cop_of(f, m))
            .unzip();
        PlateSeries {
            force,
            moment,
            cop,
            free_moment,
        }
    }
}
