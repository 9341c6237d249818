//! Force plates assigned to feet, frame by frame, and each foot's wrench.
//!
//! In each frame where a plate is in contact ([`crate::contact`]), its load belongs to the
//! foot standing on it. A foot is a *candidate* for a plate in a frame when
//!
//! * it is **over** the plate: one of its points (markers and joint centres, laboratory
//!   frame) projects inside the plate's outline grown by [`AssignOptions::over_margin`]
//!   (the sole reaches beyond the markers);
//! * it is **low**: its lowest point is within [`AssignOptions::max_height`] of the surface;
//! * it **may be in stance**, when the caller knows the stance phases (from the file's
//!   events or from the markers; [`Foot::stance`]); without them, the plate's centre of
//!   pressure must also lie within [`AssignOptions::cop_margin`] of the foot's footprint
//!   (the convex hull of its points projected on the surface), since a swinging foot passes
//!   over a treadmill's belts.
//!
//! One candidate takes the load. Two candidates make the frame **ambiguous** — both feet on
//! one plate (or one belt): the plate's load is the sum of two unknown parts — unless the
//! centre of pressure is within `cop_margin` of one footprint and the other foot is only
//! within the margin of the plate, not over its surface itself (two feet on neighbouring
//! plates). No candidate leaves the load **unassigned**, which is reported: it reaches no
//! foot.
//!
//! A foot may stand on several plates at once (a split-belt treadmill's two belts): its
//! wrench is their sum, forces added and moments taken about one point, and resolved at the
//! centre of pressure of the sum ([`crate::plate::centre_of_pressure`]). In a frame where a
//! foot is a candidate of an ambiguous plate its load is unknown: the frame is **flagged**
//! and the foot carries no wrench there (zero), so that no joint moment is computed from
//! part of the force.

use std::ops::Range;

use nalgebra::Vector3;

use kid3d_model::Side;

use crate::contact::{ContactOptions, Contacts, contacts, ranges};
use crate::error::{GaitError, Result};
use crate::plate::{PlateLoad, centre_of_pressure};

type V = Vector3<f64>;

/// The points of one foot over the frames, in the laboratory frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Foot {
    /// The side.
    pub side: Side,
    /// Points a frame.
    pub n_points: usize,
    /// `n_frames × n_points` positions (m), frame-major; NaN where missing.
    pub points: Vec<V>,
    /// Frames where the foot may be on the ground (its stance phases, widened by a
    /// tolerance), when known.
    pub stance: Option<Vec<bool>>,
}

impl Foot {
    /// The points of frame `i`.
    pub fn frame(&self, i: usize) -> &[V] {
        &self.points[i * self.n_points..(i + 1) * self.n_points]
    }

    /// Number of frames.
    pub fn n_frames(&self) -> usize {
        self.points.len().checked_div(self.n_points).unwrap_or(0)
    }
}

/// Settings of [`assign`], with documented defaults.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AssignOptions {
    /// Contact detection.
    pub contact: ContactOptions,
    /// How far (m) outside a plate's outline a foot point may project and still count as
    /// over it (default 0.03 m).
    pub over_margin: f64,
    /// How far (m) from a foot's footprint the centre of pressure may be for the foot to
    /// count as near it (default 0.08 m: the toes reach beyond the metatarsal heads).
    pub cop_margin: f64,
    /// The height (m) of a foot's lowest point above the surface beyond which it is not on
    /// the plate (default 0.25 m).
    pub max_height: f64,
    /// How much nearer (m) the centre of pressure must be to one candidate's footprint than
    /// to the other's for the nearer to take the load (default 0.05 m).
    pub separation: f64,
}

impl Default for AssignOptions {
    fn default() -> Self {
        AssignOptions {
            contact: ContactOptions::default(),
            over_margin: 0.03,
            cop_margin: 0.08,
            max_height: 0.25,
            separation: 0.05,
        }
    }
}

impl AssignOptions {
    /// Checks the options.
    ///
    /// # Errors
    /// [`GaitError::InvalidOption`] for a negative or non-finite distance, or bad contact
    /// options.
    pub fn validate(&self) -> Result<()> {
        self.contact.validate()?;
        for (name, v) in [
            ("over margin", self.over_margin),
            ("centre-of-pressure margin", self.cop_margin),
            ("maximum foot height", self.max_height),
            ("separation", self.separation),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(GaitError::InvalidOption {
                    name,
                    value: v,
                    reason: "must be finite and not negative",
                });
            }
        }
        Ok(())
    }
}

/// Who a plate's load belongs to in one frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Owner {
    /// The plate is not in contact.
    NoContact,
    /// One foot.
    Foot(Side),
    /// Two feet may be on the plate: the load is not given to either.
    Ambiguous,
    /// In contact, but no foot is over the plate (or the feet's markers are missing): the
    /// load reaches no foot.
    Unassigned,
}

/// One plate's contacts and the owner of its load, frame by frame.
#[derive(Clone, Debug, PartialEq)]
pub struct PlateAssignment {
    /// The plate's number in the file.
    pub plate: usize,
    /// Its contacts.
    pub contacts: Contacts,
    /// The owner in each frame.
    pub owner: Vec<Owner>,
    /// Frames given to one foot although the centre of pressure lies farther than
    /// [`AssignOptions::cop_margin`] from it (the stance phases said only that foot could
    /// be on the plate).
    pub far: Vec<Range<usize>>,
}

impl PlateAssignment {
    /// The frames whose owner is `owner`, as ranges.
    pub fn frames_of(&self, owner: Owner) -> Vec<Range<usize>> {
        ranges(self.owner.len(), |i| self.owner[i] == owner)
    }
}

/// One foot's ground wrench over the frames, laboratory frame.
#[derive(Clone, Debug, PartialEq)]
pub struct FootWrench {
    /// The side.
    pub side: Side,
    /// Ground reaction force on the foot (N): the sum over the plates it stands on; zero
    /// where it stands on none or the frame is flagged.
    pub force: Vec<V>,
    /// Centre of pressure (m) of that force on the surface; NaN where there is none.
    pub cop: Vec<V>,
    /// Free moment (N m) about the centre of pressure, along the surface's normal; zero
    /// where there is no force.
    pub free_moment: Vec<V>,
    /// The surface's normal (unit) at each frame's centre of pressure (the first plate's);
    /// zero where there is no force.
    pub normal: Vec<V>,
    /// Plates contributing, a bit per position in the plate list given to [`assign`].
    pub plates: Vec<u64>,
    /// Frames where a plate under the foot is ambiguous: the foot's load is unknown and it
    /// carries none.
    pub flagged: Vec<bool>,
}

impl FootWrench {
    /// Whether the foot carries a load at frame `i`.
    pub fn loaded(&self, i: usize) -> bool {
        self.plates[i] != 0
    }

    /// The flagged frames as ranges.
    pub fn flagged_ranges(&self) -> Vec<Range<usize>> {
        ranges(self.flagged.len(), |i| self.flagged[i])
    }
}

/// The assignment of every plate, and every foot's wrench.
#[derive(Clone, Debug, PartialEq)]
pub struct Assignment {
    /// Per plate, in the order given.
    pub plates: Vec<PlateAssignment>,
    /// Per foot, in the order given.
    pub feet: Vec<FootWrench>,
}

impl Assignment {
    /// The frames where some plate in contact is [`Owner::Unassigned`]: load that reaches
    /// no foot.
    pub fn lost_frames(&self) -> Vec<Range<usize>> {
        let n = self.plates.first().map_or(0, |p| p.owner.len());
        ranges(n, |i| {
            self.plates.iter().any(|p| p.owner[i] == Owner::Unassigned)
        })
    }
}

/// 2-D convex hull (Andrew's monotone chain), counter-clockwise, without repeated points.
fn hull(mut p: Vec<[f64; 2]>) -> Vec<[f64; 2]> {
    p.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    p.dedup();
    if p.len() < 3 {
        return p;
    }
    let cross = |o: [f64; 2], a: [f64; 2], b: [f64; 2]| {
        (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    };
    let mut h: Vec<[f64; 2]> = Vec::with_capacity(2 * p.len());
    for pass in 0..2 {
        let start = h.len();
        let pts: Box<dyn Iterator<Item = &[f64; 2]>> = if pass == 0 {
            Box::new(p.iter())
        } else {
            Box::new(p.iter().rev())
        };
        for &q in pts {
            while h.len() >= start + 2 && cross(h[h.len() - 2], h[h.len() - 1], q) <= 0.0 {
                h.pop();
            }
            h.push(q);
        }
        h.pop();
    }
    h
}

/// Distance (m) from `q` to the convex polygon `h` (counter-clockwise): 0 inside.
fn polygon_distance(h: &[[f64; 2]], q: [f64; 2]) -> f64 {
    let seg = |a: [f64; 2], b: [f64; 2]| {
        let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
        let l2 = ex * ex + ey * ey;
        let t = if l2 > 0.0 {
            (((q[0] - a[0]) * ex + (q[1] - a[1]) * ey) / l2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let (dx, dy) = (q[0] - a[0] - t * ex, q[1] - a[1] - t * ey);
        (dx * dx + dy * dy).sqrt()
    };
    match h.len() {
        0 => f64::INFINITY,
        1 => seg(h[0], h[0]),
        2 => seg(h[0], h[1]),
        k => {
            let inside = (0..k).all(|e| {
                let (a, b) = (h[e], h[(e + 1) % k]);
                (b[0] - a[0]) * (q[1] - a[1]) - (b[1] - a[1]) * (q[0] - a[0]) >= 0.0
            });
            if inside {
                0.0
            } else {
                (0..k)
                    .map(|e| seg(h[e], h[(e + 1) % k]))
                    .fold(f64::INFINITY, f64::min)
            }
        }
    }
}

/// How a foot stands relative to a plate in one frame.
struct Relation {
    over: bool,
    stands: bool,
    low: bool,
    cop_distance: f64,
}

fn relation(plate: &PlateLoad, pts: &[V], cop: Option<&V>, o: &AssignOptions) -> Option<Relation> {
    let pts: Vec<&V> = pts
        .iter()
        .filter(|p| p.iter().all(|x| x.is_finite()))
        .collect();
    if pts.is_empty() {
        return None;
    }
    let dist: Vec<f64> = pts.iter().map(|p| plate.outside_distance(p)).collect();
    let outside = dist.iter().copied().fold(f64::INFINITY, f64::min);
    let inside = dist.iter().filter(|&&d| d < 0.0).count();
    let height = pts
        .iter()
        .map(|p| plate.height(p))
        .fold(f64::INFINITY, f64::min);
    let cop_distance = match cop {
        Some(c) => {
            let h = hull(pts.iter().map(|p| plate.surface_coordinates(p)).collect());
            polygon_distance(&h, plate.surface_coordinates(c))
        }
        None => f64::INFINITY,
    };
    Some(Relation {
        over: outside <= o.over_margin,
        stands: 2 * inside > dist.len(),
        low: height <= o.max_height,
        cop_distance,
    })
}

/// Assigns each plate's load to the feet, frame by frame, and sums each foot's wrench (see
/// the module documentation for the rules).
///
/// `plates` and `feet` must have the same number of frames (at `rate` Hz); at most 64
/// plates.
///
/// # Errors
/// [`GaitError::Shape`] when the frame counts differ or there are more than 64 plates;
/// [`GaitError::InvalidOption`] for invalid options.
///
/// ```
/// use nalgebra::Vector3;
/// use kid3d_gait::assign::{assign, AssignOptions, Foot, Owner};
/// use kid3d_gait::plate::PlateLoad;
/// use kid3d_model::Side;
/// // one 0.5 m square plate at the origin, loaded by 700 N at (0.05, 0.1) over 20 frames
/// let c = |x: f64, y: f64| Vector3::new(x, y, 0.0);
/// let n = 20;
/// let f = Vector3::new(0.0, 0.0, 700.0); // the ground reaction, up
/// let m = Vector3::new(0.05, 0.1, 0.0).cross(&f);
/// let plate = PlateLoad::new(0, [c(0.25, 0.25), c(-0.25, 0.25), c(-0.25, -0.25), c(0.25, -0.25)],
///     vec![f; n], vec![m; n])?;
/// // the right foot stands on it (heel and toe markers), the left one is 1 m away
/// let foot = |side, x: f64| Foot { side, n_points: 2, stance: None,
///     points: (0..n).flat_map(|_| [Vector3::new(x, 0.0, 0.03), Vector3::new(x, 0.2, 0.03)]).collect() };
/// let a = assign(&[plate], &[foot(Side::Right, 0.05), foot(Side::Left, 1.05)], 100.0, &AssignOptions::default())?;
/// assert!(a.plates[0].owner.iter().all(|o| *o == Owner::Foot(Side::Right)));
/// approx::assert_relative_eq!(a.feet[0].cop[5], Vector3::new(0.05, 0.1, 0.0), epsilon = 1e-12);
/// assert!(a.feet[1].force.iter().all(|f| f.norm() == 0.0));
/// # Ok::<(), kid3d_gait::GaitError>(())
/// ```
pub fn assign(
    plates: &[PlateLoad],
    feet: &[Foot],
    rate: f64,
    options: &AssignOptions,
) -> Result<Assignment> {
    options.validate()?;
    if plates.len() > 64 {
        return Err(GaitError::Shape {
            what: "force plates (at most 64)".into(),
            expected: 64,
            got: plates.len(),
        });
    }
    let n = plates
        .first()
        .map(PlateLoad::n_frames)
        .or_else(|| feet.first().map(Foot::n_frames))
        .unwrap_or(0);
    for p in plates {
        if p.n_frames() != n {
            return Err(GaitError::Shape {
                what: format!("plate {} frames", p.index),
                expected: n,
                got: p.n_frames(),
            });
        }
    }
    for f in feet {
        if f.n_frames() != n || f.stance.as_ref().is_some_and(|s| s.len() != n) {
            return Err(GaitError::Shape {
                what: format!("{} foot frames", f.side),
                expected: n,
                got: f.n_frames(),
            });
        }
    }
    let stance_known = !feet.is_empty() && feet.iter().all(|f| f.stance.is_some());

    let mut out_plates = Vec::with_capacity(plates.len());
    // candidates of ambiguous plates, a bit per foot, per frame
    let mut ambiguous_feet = vec![0u64; n];
    for plate in plates {
        let load: Vec<f64> = (0..n).map(|i| plate.normal_load(i)).collect();
        let c = contacts(&load, rate, &options.contact)?;
        let mut owner = vec![Owner::NoContact; n];
        let mut far = vec![false; n];
        for r in &c.runs {
            for i in r.clone() {
                let cop = centre_of_pressure(
                    &plate.force[i],
                    &plate.moment[i],
                    &plate.centre,
                    &plate.normal(),
                )
                .map(|(c, _)| c);
                let rel: Vec<Option<Relation>> = feet
                    .iter()
                    .map(|f| relation(plate, f.frame(i), cop.as_ref(), options))
                    .collect();
                let mut cand: Vec<usize> = Vec::new();
                for (k, (f, r)) in feet.iter().zip(&rel).enumerate() {
                    let Some(r) = r else { continue };
                    let stance = f.stance.as_ref().is_none_or(|s| s[i]);
                    let near = r.cop_distance <= options.cop_margin;
                    if r.over && r.low && stance && (stance_known || near) {
                        cand.push(k);
                    }
                }
                owner[i] = match cand.as_slice() {
                    [] => Owner::Unassigned,
                    [k] => {
                        let r = rel[*k].as_ref().expect("a candidate has a relation");
                        far[i] = r.cop_distance > options.cop_margin;
                        Owner::Foot(feet[*k].side)
                    }
                    many => {
                        let stands = |k: usize| rel[k].as_ref().is_some_and(|r| r.stands);
                        let d =
                            |k: usize| rel[k].as_ref().map_or(f64::INFINITY, |r| r.cop_distance);
                        let mut by_distance = many.to_vec();
                        by_distance.sort_by(|&a, &b| d(a).total_cmp(&d(b)));
                        let (a, rest) = (by_distance[0], &by_distance[1..]);
                        let clear = d(a) <= options.cop_margin
                            && rest
                                .iter()
                                .all(|&b| !stands(b) && d(b) - d(a) >= options.separation);
                        if clear {
                            Owner::Foot(feet[a].side)
                        } else {
                            for &k in many {
                                ambiguous_feet[i] |= 1 << k;
                            }
                            Owner::Ambiguous
                        }
                    }
                };
            }
        }
        out_plates.push(PlateAssignment {
            plate: plate.index,
            far: ranges(n, |i| far[i]),
            contacts: c,
            owner,
        });
    }

    let out_feet = feet
        .iter()
        .enumerate()
        .map(|(k, foot)| {
            let mut w = FootWrench {
                side: foot.side,
                force: vec![V::zeros(); n],
                cop: vec![V::repeat(f64::NAN); n],
                free_moment: vec![V::zeros(); n],
                normal: vec![V::zeros(); n],
                plates: vec![0; n],
                flagged: (0..n).map(|i| ambiguous_feet[i] & (1 << k) != 0).collect(),
            };
            for i in 0..n {
                if w.flagged[i] {
                    continue;
                }
                let mine: Vec<usize> = (0..plates.len())
                    .filter(|&p| out_plates[p].owner[i] == Owner::Foot(foot.side))
                    .collect();
                let Some(&first) = mine.first() else { continue };
                let origin = plates[first].centre;
                let normal = plates[first].normal();
                let mut f = V::zeros();
                let mut m = V::zeros();
                for &p in &mine {
                    let pl = &plates[p];
                    f += pl.force[i];
                    m += pl.moment[i] + (pl.centre - origin).cross(&pl.force[i]);
                    w.plates[i] |= 1 << p;
                }
                if let Some((cop, free)) = centre_of_pressure(&f, &m, &origin, &normal) {
                    w.force[i] = f;
                    w.cop[i] = cop;
                    w.free_moment[i] = free;
                    w.normal[i] = normal;
                } else {
                    // a contact whose normal load is zero cannot happen (on > 0); a
                    // non-finite one is never in contact
                    w.plates[i] = 0;
                }
            }
            w
        })
        .collect();
    Ok(Assignment {
        plates: out_plates,
        feet: out_feet,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn hull_and_distance() {
        let h = hull(vec![
            [0.0, 0.0],
            [1.0, 0.0],
            [0.5, 0.2],
            [1.0, 1.0],
            [0.0, 1.0],
        ]);
        assert_eq!(h.len(), 4);
        assert_eq!(polygon_distance(&h, [0.5, 0.5]), 0.0);
        assert_relative_eq!(polygon_distance(&h, [1.5, 0.5]), 0.5);
        assert_relative_eq!(polygon_distance(&h, [2.0, 2.0]), 2f64.sqrt());
        let line = hull(vec![[0.0, 0.0], [0.0, 1.0]]);
        assert_relative_eq!(polygon_distance(&line, [0.3, 0.5]), 0.3);
    }
}
