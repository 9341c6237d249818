//! A foot's ground wrench as the toolbox's segment 0 and `Joint(1)`, in a side's model
//! frame.
//!
//! The user guide's construction table ("Example of construction of segment parameters Q")
//! makes segment 0 of a lower limb from the force plate: `rP` the centre of pressure, `rD`
//! the centre of the plate, `u` the plate's X axis (the direction of progression) and `w`
//! its Z axis. `Joint(1)` is the action of the foot on the plate at the centre of pressure:
//! the opposite of the ground reaction ([`crate::plate`]), the force `−F` and the moment
//! `−T n`, the free moment about the normal (the moment about the centre of pressure has no
//! other component).
//!
//! The model builds a side in the ICS (`X` forward, `Y` up, `Z` right) through
//! `T = M R` ([`kid3d_model::SideTrial::to_model`]: `R` lab → ICS, `M = diag(1, 1, −1)` for
//! a mirrored left limb). Points and forces go through `T` exactly as the markers do
//! (`rP = T c`, `F' = T F`); the moment, a pseudovector, through `det(T) T` (so that
//! `r' × F' = det(T) T (r × F)`: the mirrored world is a mechanically valid one, and the
//! left limb's moments carry the right limb's clinical signs). Frames without contact,
//! and flagged frames, hold zeros, as the toolbox's data do.

use nalgebra::{Matrix3, Vector3};

use kid3d_natcoord::NaturalCoordinates;

use crate::assign::FootWrench;
use crate::plate::PlateLoad;

type V = Vector3<f64>;

/// Segment 0 and the ground wrench of one side, in its model frame, one value a frame.
#[derive(Clone, Debug, PartialEq)]
pub struct GroundWrench {
    /// Segment 0's natural coordinates (`u`, `rP` = centre of pressure, `rD` = plate
    /// centre, `w`); zeros without contact.
    pub q: Vec<NaturalCoordinates>,
    /// `Joint(1).F`: the force of the foot on the plates (N).
    pub force: Vec<V>,
    /// `Joint(1).M`: the moment of the foot on the plates about the centre of pressure
    /// (N m), the free moment.
    pub moment: Vec<V>,
    /// Frames where the foot carries a load.
    pub contact: Vec<bool>,
    /// Frames where the load is unknown (an ambiguous plate under the foot).
    pub flagged: Vec<bool>,
}

/// The plate axis (`±x` or `±y` of the surface, in the model frame) nearest `target`, with
/// the sign that points along it.
fn nearest_axis(t: &Matrix3<f64>, plate: &PlateLoad, target: &V) -> V {
    let cands = [t * plate.axes[0], t * plate.axes[1]];
    let best = if cands[0].dot(target).abs() >= cands[1].dot(target).abs() {
        cands[0]
    } else {
        cands[1]
    };
    if best.dot(target) < 0.0 { -best } else { best }
}

/// Segment 0 and `Joint(1)` (`−T F`, `−det(T) T T_free`) of `foot` (its ground reaction in
/// the laboratory frame, from [`crate::assign::assign`], whose `plates` it refers to) in
/// the model frame of `to_model` (`T = M R`).
///
/// ```
/// use nalgebra::{Matrix3, Vector3};
/// use kid3d_gait::assign::{assign, AssignOptions, Foot};
/// use kid3d_gait::plate::PlateLoad;
/// use kid3d_gait::wrench::ground_wrench;
/// use kid3d_model::Side;
/// // a plate in a Z-up laboratory; the ICS is X forward = lab Y, Y up = lab Z, Z = lab X
/// let r = Matrix3::new(0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0);
/// let c = |x: f64, y: f64| Vector3::new(x, y, 0.0);
/// let f = Vector3::new(10.0, 50.0, 600.0); // the ground reaction: up, forward, right
/// let cop = Vector3::new(0.1, 0.2, 0.0);
/// let m = cop.cross(&f) + Vector3::new(0.0, 0.0, 1.5);
/// let plate = PlateLoad::new(0, [c(0.3, 0.3), c(-0.3, 0.3), c(-0.3, -0.3), c(0.3, -0.3)], vec![f; 5], vec![m; 5])?;
/// let foot = Foot { side: Side::Right, n_points: 1, stance: None, points: vec![Vector3::new(0.1, 0.2, 0.04); 5] };
/// let a = assign(&[plate.clone()], &[foot], 100.0, &AssignOptions::default())?;
/// let g = ground_wrench(&a.feet[0], &[plate], &r);
/// approx::assert_relative_eq!(g.force[2], -(r * f), epsilon = 1e-12); // the foot on the plate
/// approx::assert_relative_eq!(g.q[2].rp, r * cop, epsilon = 1e-12);
/// approx::assert_relative_eq!(g.moment[2], Vector3::new(0.0, -1.5, 0.0), epsilon = 1e-12); // about the vertical
/// # Ok::<(), kid3d_gait::GaitError>(())
/// ```
pub fn ground_wrench(
    foot: &FootWrench,
    plates: &[PlateLoad],
    to_model: &Matrix3<f64>,
) -> GroundWrench {
    let n = foot.force.len();
    let det = to_model.determinant().signum();
    let zero = NaturalCoordinates::from_array([0.0; 12]);
    let mut out = GroundWrench {
        q: vec![zero; n],
        force: vec![V::zeros(); n],
        moment: vec![V::zeros(); n],
        contact: vec![false; n],
        flagged: foot.flagged.clone(),
    };
    for i in 0..n {
        if !foot.loaded(i) {
            continue;
        }
        let first = foot.plates[i].trailing_zeros() as usize;
        let plate = &plates[first];
        out.q[i] = NaturalCoordinates::new(
            nearest_axis(to_model, plate, &V::x()),
            to_model * foot.cop[i],
            to_model * plate.centre,
            nearest_axis(to_model, plate, &V::z()),
        );
        out.force[i] = -(to_model * foot.force[i]);
        out.moment[i] = -(to_model * foot.free_moment[i] * det);
        out.contact[i] = true;
    }
    out
}
