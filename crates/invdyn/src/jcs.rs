//! Joint forces and moments expressed in the joint coordinate system (JCS), as the
//! toolbox's demonstrations do (`Main_Question_3`/`_6`: non-orthogonal projection;
//! `Main_Question_4`: the orthogonal alternatives); Desroches, Chèze & Dumas 2010 for the
//! non-orthogonal projection, Dumas, Robert, Pomero & Chèze 2012 for the axes.
//!
//! Joint `j` (1 = ankle/wrist, 2 = knee/elbow, 3 = hip/shoulder) links the proximal segment
//! `j + 1` to the distal segment `j`. Its JCS axes, in ICS:
//!
//! * `e1 = w_{j+1}`, the `w` of the proximal segment (`Z` of its `Twu` frame);
//! * `e3` = `X` (`= u_j`) of the distal segment's `Tuv` frame at the ankle/wrist, `Y` of it
//!   at the knee/elbow and hip/shoulder;
//! * the floating axis `e2 = unit(e1 × e3)` at the ankle/wrist (mobile sequence ZYX),
//!   `unit(e3 × e1)` elsewhere (ZXY), as in [`kid3d_natcoord::joints`].

use nalgebra::{Matrix3, Vector3};

use kid3d_natcoord::NaturalCoordinates;
use kid3d_rigid::vector::vnop;

use crate::InvDynError;
use crate::lanes::{self, Lanes, V3, WIDTH};
use kid3d_simd::memory::FrameBuffer;
use kid3d_simd::{Level, kernel};

/// Below this norm of `e1 × e3` (unit vectors; `|e1 × e3| ≤ 1e-9 |e1| |e3|`, tested on the
/// squares) the floating axis is undefined.
pub const FLOATING_AXIS_TOLERANCE: f64 = 1e-9;
/// [`FLOATING_AXIS_TOLERANCE`]², the test as the code applies it (on squared norms).
const TOLERANCE_SQUARED: f64 = FLOATING_AXIS_TOLERANCE * FLOATING_AXIS_TOLERANCE;

/// The JCS axes `(e1, e2, e3)` of a joint at one frame, in ICS.
pub type Axes = (Vector3<f64>, Vector3<f64>, Vector3<f64>);

/// How a joint force or moment is expressed (`Main_Question_4`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Expression {
    /// Components on the JCS axes by non-orthogonal projection
    /// ([`kid3d_rigid::vector::vnop`]): `V = V₁ e1 + V₂ e2 + V₃ e3`. The default, as
    /// `Main_Question_3`/`_6`.
    #[default]
    JcsNonOrthogonal,
    /// Orthogonal projections (dot products) on the JCS axes: `[V·e1, V·e2, V·e3]`.
    JcsOrthogonal,
    /// Components in the proximal segment's `Tuv` frame, `R_{j+1}ᵀ V`, reordered `[Z, Y, X]`
    /// at the ankle/wrist and `[Z, X, Y]` elsewhere (to follow the JCS axes' order).
    ProximalScs,
    /// Components in the distal segment's `Tuv` frame, `R_jᵀ V`, reordered as
    /// [`Expression::ProximalScs`].
    DistalScs,
}

/// The JCS axes `(e1, e2, e3)` in ICS of joint `joint` (1..=3) from the proximal segment's
/// natural coordinates and the distal segment's `Tuv` rotation (module docs).
///
/// # Errors
/// [`InvDynError::DegenerateJcs`] (with `frame`) when `e1` and `e3` are parallel.
///
/// ```
/// use nalgebra::{Matrix3, Vector3};
/// use kid3d_natcoord::NaturalCoordinates;
/// use kid3d_invdyn::jcs::axes;
/// let prox = NaturalCoordinates::new(Vector3::x(), Vector3::zeros(), -Vector3::y(), Vector3::z());
/// let (e1, e2, e3) = axes(2, &prox, &Matrix3::identity(), 0).unwrap();
/// assert_eq!((e1, e3), (Vector3::z(), Vector3::y()));
/// approx::assert_relative_eq!(e2, Vector3::x(), epsilon = 1e-15); // e3 × e1 = y × z
/// ```
#[inline]
pub fn axes(
    joint: usize,
    proximal: &NaturalCoordinates,
    distal_r: &Matrix3<f64>,
    frame: usize,
) -> Result<Axes, InvDynError> {
    let e1 = proximal.w;
    let (e3, e2) = if joint == 1 {
        let e3 = distal_r.column(0).into_owned();
        (e3, e1.cross(&e3))
    } else {
        let e3 = distal_r.column(1).into_owned();
        (e3, e3.cross(&e1))
    };
    // |e1 × e3| ≤ tol |e1| |e3|, squared (no square roots but the one of the result)
    let n2 = e2.norm_squared();
    if n2.is_nan() || n2 <= TOLERANCE_SQUARED * (e1.norm_squared() * e3.norm_squared()) {
        return Err(InvDynError::DegenerateJcs { joint, frame });
    }
    Ok((e1, e2 * (1.0 / n2.sqrt()), e3))
}

/// `[Z, Y, X]` (ankle/wrist) or `[Z, X, Y]` (other joints) of the components `c`.
#[inline]
fn reorder(joint: usize, c: &Vector3<f64>) -> Vector3<f64> {
    if joint == 1 {
        Vector3::new(c.z, c.y, c.x)
    } else {
        Vector3::new(c.z, c.x, c.y)
    }
}

/// Expresses the series `v` (ICS) of joint `joint` (1..=3) as `expression` says, from the
/// proximal segment's natural coordinates and the `Tuv` rotations of the proximal and
/// distal segments, frame by frame.
///
/// # Errors
/// [`InvDynError::DegenerateJcs`] for a JCS expression at a frame where the floating axis
/// is undefined; [`InvDynError::FrameCount`] when the series differ in length.
pub fn express(
    joint: usize,
    v: &[Vector3<f64>],
    proximal_q: &[NaturalCoordinates],
    proximal_r: &[Matrix3<f64>],
    distal_r: &[Matrix3<f64>],
    expression: Expression,
) -> Result<Vec<Vector3<f64>>, InvDynError> {
    let mut out = Vec::new();
    express_into(
        joint, v, proximal_q, proximal_r, distal_r, expression, &mut out,
    )?;
    Ok(out)
}

/// [`express`] into `out` (cleared first), reusing its allocation.
///
/// # Errors
/// As [`express`].
pub fn express_into(
    joint: usize,
    v: &[Vector3<f64>],
    proximal_q: &[NaturalCoordinates],
    proximal_r: &[Matrix3<f64>],
    distal_r: &[Matrix3<f64>],
    expression: Expression,
    out: &mut Vec<Vector3<f64>>,
) -> Result<(), InvDynError> {
    let n = v.len();
    for (field, len) in [
        ("proximal Q", proximal_q.len()),
        ("proximal R", proximal_r.len()),
        ("distal R", distal_r.len()),
    ] {
        if len != n {
            return Err(InvDynError::FrameCount {
                field: format!("joint {joint} {field}"),
                expected: n,
                got: len,
            });
        }
    }
    out.clear();
    out.reserve(n);
    match expression {
        Expression::JcsNonOrthogonal | Expression::JcsOrthogonal => {
            for k in 0..n {
                let (e1, e2, e3) = axes(joint, &proximal_q[k], &distal_r[k], k)?;
                out.push(if expression == Expression::JcsNonOrthogonal {
                    vnop(&v[k], &e1, &e2, &e3)
                } else {
                    Vector3::new(v[k].dot(&e1), v[k].dot(&e2), v[k].dot(&e3))
                });
            }
        }
        Expression::ProximalScs => {
            out.extend((0..n).map(|k| reorder(joint, &(proximal_r[k].transpose() * v[k]))));
        }
        Expression::DistalScs => {
            out.extend((0..n).map(|k| reorder(joint, &(distal_r[k].transpose() * v[k]))));
        }
    }
    Ok(())
}

/// The non-orthogonal projections of two series (a joint's force and moment) on the JCS
/// axes, the axes computed once per frame (as [`express_into`] with
/// [`Expression::JcsNonOrthogonal`], by the reciprocal basis
/// `(e2 × e3, e3 × e1, e1 × e2) / ((e1 × e2)·e3)`), four frames at a time
/// (lane kernels; bitwise the per-frame result).
///
/// # Errors
/// As [`express`]; at a degenerate frame, the outputs hold the frames before it.
pub(crate) fn project_pair_into(
    level: Level,
    joint: usize,
    v: [&[Vector3<f64>]; 2],
    proximal_q: &[NaturalCoordinates],
    distal_r: &[Matrix3<f64>],
    out: [&mut Vec<Vector3<f64>>; 2],
) -> Result<(), InvDynError> {
    let n = v[0].len();
    if v[1].len() != n || proximal_q.len() != n || distal_r.len() != n {
        return Err(InvDynError::FrameCount {
            field: format!("joint {joint} JCS inputs"),
            expected: n,
            got: v[1].len().min(proximal_q.len()).min(distal_r.len()),
        });
    }
    // every frame is overwritten below: no need to clear what a reused output holds
    let [o0, o1] = out;
    o0.resize_frames(n);
    o1.resize_frames(n);
    let result = project_blocks(level, joint, v[0], v[1], proximal_q, distal_r, o0, o1);
    if let Err(InvDynError::DegenerateJcs { frame, .. }) = result {
        o0.truncate(frame);
        o1.truncate(frame);
    }
    result
}

/// The components of `a` and `b` on the JCS axes of joint `joint` at frame `k`, one frame
/// at a time: the reference [`project_blocks`] reproduces lane by lane.
#[inline]
fn project_frame(
    joint: usize,
    a: &Vector3<f64>,
    b: &Vector3<f64>,
    proximal: &NaturalCoordinates,
    distal_r: &Matrix3<f64>,
    k: usize,
) -> Result<(Vector3<f64>, Vector3<f64>), InvDynError> {
    let (e1, e2, e3) = axes(joint, proximal, distal_r, k)?;
    let c3 = e1.cross(&e2);
    let inv_d = 1.0 / c3.dot(&e3);
    let (c1, c2, c3) = (e2.cross(&e3) * inv_d, e3.cross(&e1) * inv_d, c3 * inv_d);
    Ok((
        Vector3::new(c1.dot(a), c2.dot(a), c3.dot(a)),
        Vector3::new(c1.dot(b), c2.dot(b), c3.dot(b)),
    ))
}

/// Whether some lane may fail [`axes`]' test (`norm` NaN or `norm ≤ bound`, both squared):
/// `true` unless `bound < norm` in every lane. It also holds where `bound` is NaN and `norm` is not, which
/// [`axes`] accepts: such a block only takes the per-frame path, with the same result.
#[inline(always)]
fn any_degenerate<L: Lanes>(norm: L, bound: L) -> bool {
    !L::all(bound.lt(norm))
}

/// [`project_frame`]'s arithmetic on four frames (the proximal coordinates `q`, distal
/// rotations `r`, vectors `a` and `b`) in lanes, for the ankle/wrist (`ANKLE`: `e3` the
/// distal `X`, `e2 ∝ e1 × e3`) or another joint (`e3` the distal `Y`, `e2 ∝ e3 × e1`);
/// `None` when a frame's floating axis is undefined ([`axes`]' test).
#[inline(always)]
fn project_lanes<L: Lanes, const ANKLE: bool>(
    q: [&NaturalCoordinates; WIDTH],
    r: [&Matrix3<f64>; WIDTH],
    a: V3<L>,
    b: V3<L>,
) -> Option<[V3<L>; 2]> {
    let t = a.x.token();
    let c = if ANKLE { 0 } else { 1 };
    let e1 = V3::<L>::of_block(t, q, |q| &q.w);
    let e3 = V3::new(
        L::from_array(t, [r[0][(0, c)], r[1][(0, c)], r[2][(0, c)], r[3][(0, c)]]),
        L::from_array(t, [r[0][(1, c)], r[1][(1, c)], r[2][(1, c)], r[3][(1, c)]]),
        L::from_array(t, [r[0][(2, c)], r[1][(2, c)], r[2][(2, c)], r[3][(2, c)]]),
    );
    let e2 = if ANKLE { e1.cross(&e3) } else { e3.cross(&e1) };
    let n2 = e2.norm_squared();
    let bound = L::splat(t, TOLERANCE_SQUARED) * (e1.norm_squared() * e3.norm_squared());
    if any_degenerate(n2, bound) {
        return None;
    }
    let e2 = e2.scale(L::splat(t, 1.0) / n2.sqrt());
    let c3 = e1.cross(&e2);
    let inv_d = L::splat(t, 1.0) / c3.dot(&e3);
    let (c1, c2, c3) = (
        e2.cross(&e3).scale(inv_d),
        e3.cross(&e1).scale(inv_d),
        c3.scale(inv_d),
    );
    Some([
        V3::new(c1.dot(&a), c2.dot(&a), c3.dot(&a)),
        V3::new(c1.dot(&b), c2.dot(&b), c3.dot(&b)),
    ])
}

/// [`project_frame`] over frames `first..first + 4` (as many as exist), for a block with a
/// degenerate frame, so that the error is the per-frame one.
#[cold]
#[inline(never)]
#[allow(clippy::too_many_arguments)]
fn project_block_scalar(
    joint: usize,
    a: &[Vector3<f64>],
    b: &[Vector3<f64>],
    proximal_q: &[NaturalCoordinates],
    distal_r: &[Matrix3<f64>],
    oa: &mut [Vector3<f64>],
    ob: &mut [Vector3<f64>],
    first: usize,
) -> Result<(), InvDynError> {
    for k in first..(first + WIDTH).min(a.len()) {
        (oa[k], ob[k]) = project_frame(joint, &a[k], &b[k], &proximal_q[k], &distal_r[k], k)?;
    }
    Ok(())
}

/// [`project_blocks`] for the ankle/wrist (`ANKLE`) or another joint, the joint fixed at
/// compile time so that each block is straight-line code; the last, partial block repeats
/// its last frame in the spare lanes.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn project_blocks_of<L: Lanes, const ANKLE: bool>(
    t: L::Token,
    joint: usize,
    a: &[Vector3<f64>],
    b: &[Vector3<f64>],
    proximal_q: &[NaturalCoordinates],
    distal_r: &[Matrix3<f64>],
    oa: &mut [Vector3<f64>],
    ob: &mut [Vector3<f64>],
) -> Result<(), InvDynError> {
    let n = a.len();
    // all of length `n`, so that the blocks below need no further bounds checks
    let (b, proximal_q, distal_r) = (&b[..n], &proximal_q[..n], &distal_r[..n]);
    let (oa, ob) = (&mut oa[..n], &mut ob[..n]);
    for first in (0..n).step_by(WIDTH) {
        lanes::prefetch_ahead(proximal_q, first);
        lanes::prefetch_ahead(distal_r, first);
        let result = project_lanes::<L, ANKLE>(
            lanes::block(proximal_q, first),
            lanes::block(distal_r, first),
            V3::load(t, a, first),
            V3::load(t, b, first),
        );
        match result {
            Some([va, vb]) => {
                va.store(oa, first);
                vb.store(ob, first);
            }
            None => project_block_scalar(joint, a, b, proximal_q, distal_r, oa, ob, first)?,
        }
    }
    Ok(())
}

kernel! {
    /// [`project_frame`] over all frames into `oa` and `ob` (of the frames' length), four
    /// frames at a time in the same operation order; a block with a degenerate frame goes
    /// frame by frame, to report the first one.
    pub(crate) fn project_blocks<L>(t; joint: usize,
        a: &[Vector3<f64>],
        b: &[Vector3<f64>],
        proximal_q: &[NaturalCoordinates],
        distal_r: &[Matrix3<f64>],
        oa: &mut [Vector3<f64>],
        ob: &mut [Vector3<f64>],
    ) -> Result<(), InvDynError> {
        if joint == 1 {
            project_blocks_of::<L, true>(t, joint, a, b, proximal_q, distal_r, oa, ob)
        } else {
            project_blocks_of::<L, false>(t, joint, a, b, proximal_q, distal_r, oa, ob)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use kid3d_synth::rng::SplitMix64;

    /// Three uniform deviates of `[−1, 1)`.
    fn random_vector(rng: &mut SplitMix64) -> Vector3<f64> {
        let (x, y, z) = (rng.symmetric(), rng.symmetric(), rng.symmetric());
        Vector3::new(x, y, z)
    }

    /// Forces, moments, proximal natural coordinates and distal rotations.
    type Inputs = (
        Vec<Vector3<f64>>,
        Vec<Vector3<f64>>,
        Vec<NaturalCoordinates>,
        Vec<Matrix3<f64>>,
    );

    /// The two projected series.
    type Projected = (Vec<Vector3<f64>>, Vec<Vector3<f64>>);

    /// `n` frames of forces, moments, proximal coordinates and distal rotations (valid:
    /// unit `w` near the ICS `Z`, rotations of at most 0.6 rad about random axes: far from
    /// degenerate).
    fn inputs(n: usize, seed: u64) -> Inputs {
        let mut s = SplitMix64::new(seed);
        let mut f = Vec::new();
        let mut m = Vec::new();
        let mut q = Vec::new();
        let mut r = Vec::new();
        for _ in 0..n {
            f.push(random_vector(&mut s) * 800.0);
            m.push(random_vector(&mut s) * 90.0);
            let (u, rp) = (random_vector(&mut s), random_vector(&mut s));
            let w = (Vector3::new(0.1, 0.2, 1.0) + random_vector(&mut s) * 0.3).normalize();
            q.push(NaturalCoordinates::new(u, rp, rp - Vector3::z() * 0.4, w));
            let axis = nalgebra::Unit::new_normalize(random_vector(&mut s));
            let rot = nalgebra::Rotation3::from_axis_angle(&axis, 0.6 * s.symmetric());
            r.push(*rot.matrix());
        }
        (f, m, q, r)
    }

    /// The per-frame reference: [`axes`] and the projection, frame by frame.
    fn scalar(
        joint: usize,
        f: &[Vector3<f64>],
        m: &[Vector3<f64>],
        q: &[NaturalCoordinates],
        r: &[Matrix3<f64>],
    ) -> Result<Projected, InvDynError> {
        let (mut a, mut b) = (Vec::new(), Vec::new());
        for k in 0..f.len() {
            let (x, y) = project_frame(joint, &f[k], &m[k], &q[k], &r[k], k)?;
            a.push(x);
            b.push(y);
        }
        Ok((a, b))
    }

    fn bits(v: &[Vector3<f64>]) -> Vec<[u64; 3]> {
        v.iter()
            .map(|x| [x.x.to_bits(), x.y.to_bits(), x.z.to_bits()])
            .collect()
    }

    #[test]
    fn blocks_match_frames_bitwise() {
        // the AVX-512, AVX and portable kernels
        for level in kid3d_simd::Level::ALL {
            {
                for n in [1, 3, 4, 5, 17] {
                    for joint in 1..=3 {
                        let (f, m, q, r) =
                            inputs(n, 0x9e37_79b9_7f4a_7c15 ^ (n * 7 + joint) as u64);
                        let (ea, eb) = scalar(joint, &f, &m, &q, &r).unwrap();
                        // the non-orthogonal projection of `express` too
                        let ex =
                            express(joint, &f, &q, &r, &r, Expression::JcsNonOrthogonal).unwrap();
                        for (x, y) in ex.iter().zip(&ea) {
                            approx::assert_relative_eq!(x, y, max_relative = 1e-12, epsilon = 1e-9);
                        }
                        // `a` reused (longer than the series), `b` empty
                        let (mut a, mut b) = (vec![Vector3::x(); 20], Vec::new());
                        project_pair_into(level, joint, [&f, &m], &q, &r, [&mut a, &mut b])
                            .unwrap();
                        assert_eq!(bits(&a), bits(&ea), "force, joint {joint}, {n} frames");
                        assert_eq!(bits(&b), bits(&eb), "moment, joint {joint}, {n} frames");
                    }
                }
            };
        }
    }

    #[test]
    fn degenerate_frame_reported_as_per_frame() {
        // the AVX-512, AVX and portable kernels
        for level in kid3d_simd::Level::ALL {
            {
                for joint in 1..=3 {
                    for bad in [5, 6, 16] {
                        let (f, m, mut q, r) = inputs(17, 42 + joint as u64);
                        // e1 along e3, the floating axis undefined at frame `bad` (and `bad + 2`)
                        for k in [bad, bad + 2] {
                            if k < 17 {
                                q[k].w = r[k].column(if joint == 1 { 0 } else { 1 }).into_owned();
                            }
                        }
                        let expected = scalar(joint, &f, &m, &q, &r).unwrap_err();
                        assert!(
                            matches!(expected, InvDynError::DegenerateJcs { frame, .. } if frame == bad)
                        );
                        let (mut a, mut b) = (Vec::new(), Vec::new());
                        let got =
                            project_pair_into(level, joint, [&f, &m], &q, &r, [&mut a, &mut b])
                                .unwrap_err();
                        assert_eq!(got, expected);
                        let (ea, eb) =
                            scalar(joint, &f[..bad], &m[..bad], &q[..bad], &r[..bad]).unwrap();
                        assert_eq!(bits(&a), bits(&ea));
                        assert_eq!(bits(&b), bits(&eb));
                    }
                }
                // a NaN axis is degenerate too
                let (f, m, mut q, r) = inputs(9, 7);
                q[2].w.y = f64::NAN;
                let (mut a, mut b) = (Vec::new(), Vec::new());
                let got =
                    project_pair_into(level, 2, [&f, &m], &q, &r, [&mut a, &mut b]).unwrap_err();
                assert_eq!(got, InvDynError::DegenerateJcs { joint: 2, frame: 2 });
            };
        }
    }
}
