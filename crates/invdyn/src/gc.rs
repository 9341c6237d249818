//! Generalized (natural) coordinates (`Inverse_Dynamics_GC`; Dumas & Chèze 2007, *Med Biol
//! Eng Comput* 45(3):315–22; Kamman & Huston 1984 for the null-space projection).
//!
//! A segment's natural coordinates `Q = [u; rP; rD; w]` (12×1) move under the six
//! rigid-body constraints `Φʳ(Q) = [u·u − 1; u·v − L cos γ; u·w − cos β; v·v − L²;
//! v·w − L cos α; w·w − 1] = 0` (`v = rP − rD`) of Jacobian `Kʳ`. With the constant
//! geometry `(L, α, β, γ)` (means over the trial) and `Buv` (see
//! [`kid3d_natcoord::basis`]):
//!
//! * centre of mass `rC = N^C Q`, `N^C = [n_u E, (1 + n_v) E, −n_v E, n_w E]`,
//!   `n^C = Buv⁻¹ rCˢ`;
//! * generalized mass matrix `G = g ⊗ E₃` with the 4×4 `g` of [`SegmentModel::g`], built
//!   from `m`, `n^C` and the pseudo-inertia `J = Buv⁻¹ J_P Buv⁻ᵀ` in `(u, v, w)`;
//! * joint force at `rP`: `Nᴾᵀ = [0; E; 0; 0]`; joint moment by the pseudo-interpolation
//!   `N*ᵀ = [0, v, 0; 0, 0, −w; 0, 0, w; u, 0, 0] B*⁻¹`, `B* = [w × u, u × v, −v × w]`;
//!
//! and per frame, with `b = G Q̈ − N^Cᵀ m g − Nᴾᵀ(−F_{i−1}) − N*ᵀ(−M_{i−1} +
//! (r_{P,i−1} − r_{P,i}) × (−F_{i−1}))`:
//!
//! ```text
//! (F_i; M_i; λʳ) = [Nᴾᵀ, N*ᵀ, −Kʳᵀ]⁻¹ b                 (GcSolver::Direct)
//! (F_i; M_i)     = [Zᵀ Nᴾᵀ, Zᵀ N*ᵀ]⁻¹ Zᵀ b               (GcSolver::NullSpace)
//! ```
//!
//! `Z` a basis of the null space of `Kʳ` (`Kʳ` and its rigid-motion null space are
//! [`kid3d_natcoord::constraints`]'s; the solution does not depend on the basis). `J_P` is the second moment of mass about `rP`,
//! `tr(I_P)/2 E − I_P` with `I_P = Iˢ + m (rCˢᵀ rCˢ E − rCˢ rCˢᵀ)` the inertia about `rP`;
//! with [`Compat::Toolbox2016`] `J_P = I_P`, as the toolbox (defect 2).
//!
//! Kinematics: `Q̈ = filt(d/dt filt(d/dt Q))` (the toolbox differentiates, filters,
//! differentiates, filters); `a = N^C Q̈`; `α` the axial vector of the antisymmetric part of
//! `R̈ R⁻¹`, `R = [u v w] Buv⁻¹`.

use nalgebra::{Matrix3, Matrix4, SMatrix, SVector, Vector3};

use kid3d_natcoord::basis::SegmentParameters;
use kid3d_natcoord::constraints::{block, rigid_jacobian};
use kid3d_natcoord::{InertialParameters, NaturalCoordinates};
use kid3d_rigid::Compat;

use crate::common::{Ctx, Ground, SegmentScratch, axial, stage};
use crate::lanes::{self, Lanes, M3, V3, WIDTH};
use crate::trig::acos_lanes;
use crate::{GcSolver, InvDynError};
use kid3d_simd::memory::FrameBuffer;
use kid3d_simd::{Level, kernel};

/// 12-vector of natural coordinates (or their derivatives): [`kid3d_natcoord`]'s.
pub use kid3d_natcoord::constraints::Vector12;

/// The same 12 contiguous values (`NaturalCoordinates` is `#[repr(C)]` `[u, rP, rD, w]`).
#[inline]
fn to12(q: &NaturalCoordinates) -> Vector12 {
    *bytemuck::cast_ref::<NaturalCoordinates, Vector12>(q)
}

/// The natural coordinates of a 12-vector (the inverse of [`to12`]).
#[cfg(test)]
#[inline]
fn from12(x: &Vector12) -> NaturalCoordinates {
    *bytemuck::cast_ref::<Vector12, NaturalCoordinates>(x)
}

#[inline]
fn add_block(x: &mut Vector12, b: usize, v: &Vector3<f64>) {
    x[3 * b] += v.x;
    x[3 * b + 1] += v.y;
    x[3 * b + 2] += v.z;
}

/// The kinematics of one body segment by GC (module docs), in ICS.
#[derive(Clone, Debug, Default, PartialEq)]
#[non_exhaustive]
pub struct SegmentKinematics {
    /// Rotation `R` (SCS → ICS) of the segment's `Tuv` frame (`Extend_Segment_Fields`).
    pub r: Vec<Matrix3<f64>>,
    /// Proximal endpoint `rP` (m).
    pub rp: Vec<Vector3<f64>>,
    /// `Q̈`, the filtered second derivative of the natural coordinates.
    pub qdd: Vec<NaturalCoordinates>,
    /// Angular acceleration `α` (rad/s²), from the filtered `Q̈`.
    pub alpha: Vec<Vector3<f64>>,
    /// Linear acceleration of the centre of mass `a = N^C Q̈` (m/s²).
    pub a: Vec<Vector3<f64>>,
    /// The segment's constant model (mean geometry, mass matrix).
    pub model: SegmentModel,
}

/// The constant model of one segment in natural coordinates (all zeros by default: a
/// placeholder until [`SegmentModel::new`] makes one).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[non_exhaustive]
pub struct SegmentModel {
    /// Mean segment length `L = mean |rP − rD|` (m).
    pub length: f64,
    /// Mean angles `[α, β, γ]` (rad): `α = mean acos(v̂·w)`, `β = mean acos(w·u)`,
    /// `γ = mean acos(u·v̂)`.
    pub angles: Vector3<f64>,
    /// `Buv` of the mean geometry.
    pub buv: Matrix3<f64>,
    /// `Buv⁻¹`.
    pub buv_inv: Matrix3<f64>,
    /// Mass `m` (kg).
    pub mass: f64,
    /// Centre of mass in `(u, v, w)`: `n^C = Buv⁻¹ rCˢ`.
    pub nc: Vector3<f64>,
    /// Pseudo-inertia in `(u, v, w)`: `J = Buv⁻¹ J_P Buv⁻ᵀ` (module docs for `J_P`).
    pub j: Matrix3<f64>,
    /// The 4×4 coefficients of the generalized mass matrix, `G = g ⊗ E₃` (blocks ordered
    /// `u, rP, rD, w`):
    /// `g = [J_uu, m n_u + J_uv, −J_uv, J_uw; ·, m + 2 m n_v + J_vv, −(m n_v + J_vv),
    /// m n_w + J_vw; ·, ·, J_vv, −J_vw; ·, ·, ·, J_ww]`, symmetric.
    pub g: Matrix4<f64>,
}

impl SegmentModel {
    /// The model of a segment from its natural coordinates over the trial (mean geometry)
    /// and inertial parameters.
    ///
    /// # Errors
    /// [`InvDynError::DegenerateBasis`] (frame 0) when the mean `Buv` is not invertible.
    pub fn new(
        q: &[NaturalCoordinates],
        p: &InertialParameters,
        compat: Compat,
        segment: usize,
    ) -> Result<Self, InvDynError> {
        Self::new_at(Level::Best, q, p, compat, segment)
    }

    /// [`SegmentModel::new`], its sums over the frames computed by the copy of the kernel
    /// `level` picks (the same bits whichever).
    pub(crate) fn new_at(
        level: Level,
        q: &[NaturalCoordinates],
        p: &InertialParameters,
        compat: Compat,
        segment: usize,
    ) -> Result<Self, InvDynError> {
        let n = q.len() as f64;
        let [l, a, b, c] = geometry_sums(level, q);
        let (l, a, b, c) = (l / n, a / n, b / n, c / n);
        let buv = SegmentParameters::from_angles(l, a, b, c).buv();
        let buv_inv = buv
            .try_inverse()
            .filter(|m| m.iter().all(|x| x.is_finite()))
            .ok_or(InvDynError::DegenerateBasis {
                segment,
                frame: 0,
                reason: "the mean geometry gives a singular Buv",
            })?;
        let m = p.mass;
        let nc = buv_inv * p.com;
        let rc = &p.com;
        let ip = p.inertia + (Matrix3::identity() * rc.dot(rc) - rc * rc.transpose()) * m;
        let jp = match compat {
            Compat::Toolbox2016 => ip,
            _ => Matrix3::identity() * (ip.trace() / 2.0) - ip,
        };
        let j = buv_inv * jp * buv_inv.transpose();
        let (nu, nv, nw) = (nc.x, nc.y, nc.z);
        let g12 = m * nu + j[(0, 1)];
        let g22 = m + 2.0 * m * nv + j[(1, 1)];
        let g23 = -(m * nv + j[(1, 1)]);
        let g24 = m * nw + j[(1, 2)];
        #[rustfmt::skip]
        let g = Matrix4::new(
            j[(0, 0)], g12,       -j[(0, 1)], j[(0, 2)],
            g12,       g22,       g23,        g24,
            -j[(0, 1)], g23,      j[(1, 1)],  -j[(1, 2)],
            j[(0, 2)], g24,       -j[(1, 2)], j[(2, 2)],
        );
        Ok(Self {
            length: l,
            angles: Vector3::new(a, b, c),
            buv,
            buv_inv,
            mass: m,
            nc,
            j,
            g,
        })
    }

    /// The coefficients of `N^C = [c₀ E, c₁ E, c₂ E, c₃ E]`: `[n_u, 1 + n_v, −n_v, n_w]`.
    #[inline]
    pub fn nc_coefficients(&self) -> [f64; 4] {
        [self.nc.x, 1.0 + self.nc.y, -self.nc.y, self.nc.z]
    }

    /// The 12×12 generalized mass matrix `G = g ⊗ E₃`.
    pub fn mass_matrix(&self) -> SMatrix<f64, 12, 12> {
        let mut big = SMatrix::<f64, 12, 12>::zeros();
        for a in 0..4 {
            for b in 0..4 {
                for k in 0..3 {
                    big[(3 * a + k, 3 * b + k)] = self.g[(a, b)];
                }
            }
        }
        big
    }

    /// `N^C x` for `x` a 12-vector of natural coordinates (or derivatives): the centre of
    /// mass (or its derivative).
    #[inline]
    pub fn com_of(&self, x: &Vector12) -> Vector3<f64> {
        let c = self.nc_coefficients();
        block(x, 0) * c[0] + block(x, 1) * c[1] + block(x, 2) * c[2] + block(x, 3) * c[3]
    }

    /// `G x` without forming `G`.
    #[inline]
    pub fn mass_times(&self, x: &Vector12) -> Vector12 {
        let mut out = Vector12::zeros();
        let xb = [block(x, 0), block(x, 1), block(x, 2), block(x, 3)];
        for a in 0..4 {
            let s = xb[0] * self.g[(a, 0)]
                + xb[1] * self.g[(a, 1)]
                + xb[2] * self.g[(a, 2)]
                + xb[3] * self.g[(a, 3)];
            add_block(&mut out, a, &s);
        }
        out
    }
}

/// `Zₒᵀ y` for `Zₒ` the rigid motions as rotations about the origin and translations
/// (columns `(t, ω)`: `Zₒ = [0, −ũ; E, −r̃P; E, −r̃D; 0, −w̃]`, the null space of
/// [`rigid_null_space`](kid3d_natcoord::constraints::rigid_null_space)'s `Z` in another basis, `Zₒ = Z [0, E; E, −r̃P]`):
/// `[y_P + y_D; u × y_u + rP × y_P + rD × y_D + w × y_w]`, the resultant force and moment
/// (about the origin) of generalized forces.
#[inline]
fn zt(q: &NaturalCoordinates, y: &Vector12) -> SVector<f64, 6> {
    let (yu, yp, yd, yw) = (block(y, 0), block(y, 1), block(y, 2), block(y, 3));
    let f = yp + yd;
    let m = q.u.cross(&yu) + q.rp.cross(&yp) + q.rd.cross(&yd) + q.w.cross(&yw);
    SVector::<f64, 6>::new(f.x, f.y, f.z, m.x, m.y, m.z)
}

/// The pseudo-interpolation matrix of a moment at `rP`, `N*ᵀ` (12×3, module docs).
/// `None` when `B*` is singular (coplanar `u`, `v`, `w`).
pub fn moment_interpolation_t(q: &NaturalCoordinates) -> Option<SMatrix<f64, 12, 3>> {
    let (u, v, w) = (q.u, q.v(), q.w);
    let bstar = Matrix3::from_columns(&[w.cross(&u), u.cross(&v), -v.cross(&w)]);
    let bi = bstar.try_inverse()?;
    let mut raw = SMatrix::<f64, 12, 3>::zeros();
    raw.fixed_view_mut::<3, 1>(0, 1).copy_from(&v);
    raw.fixed_view_mut::<3, 1>(3, 2).copy_from(&(-w));
    raw.fixed_view_mut::<3, 1>(6, 2).copy_from(&w);
    raw.fixed_view_mut::<3, 1>(9, 0).copy_from(&u);
    let n = raw * bi;
    n.iter().all(|x| x.is_finite()).then_some(n)
}

/// The GC kinematics of one segment (module docs), `k.r` and `k.rp` computed: fills `qdd`,
/// `a`, `alpha`, `model`.
///
/// `Q̇` is differentiated into the scratch, `Q̈` straight into `k.qdd` (the same memory
/// as a series of [`Vector12`]), both over the flat values ([`gradient_kernel`]) and
/// filtered in place; `α` and `a` come from one pass over `Q̈` ([`alpha_kernel`]).
pub(crate) fn kinematics(
    k: &mut SegmentKinematics,
    q: &[NaturalCoordinates],
    p: &InertialParameters,
    ctx: &Ctx,
    segment: usize,
    scratch: &mut SegmentScratch,
) -> Result<(), InvDynError> {
    let n = q.len();
    let h = ctx.inv_dt;
    let model = SegmentModel::new_at(ctx.level, q, p, ctx.compat, segment)?;
    let dq = &mut scratch.v12;
    let work = &mut scratch.filter;
    // every value is written by the gradient: resizing a reused buffer of the same length
    // fills nothing
    dq.resize_frames(n);
    gradient_kernel(
        ctx.level,
        NaturalCoordinates::as_flat(q),
        bytemuck::cast_slice_mut(dq.as_mut_slice()),
        h,
    );
    ctx.smooth([dq.as_mut_slice()], work, segment, "first derivative of Q")?;
    k.qdd.resize_frames(n);
    let qdd: &mut [Vector12] = bytemuck::cast_slice_mut(k.qdd.as_mut_slice());
    gradient_kernel(
        ctx.level,
        bytemuck::cast_slice(dq.as_slice()),
        bytemuck::cast_slice_mut(&mut *qdd),
        h,
    );
    ctx.smooth([&mut *qdd], work, segment, "second derivative of Q")?;
    k.alpha.resize_frames(n);
    k.a.resize_frames(n);
    let nc = model.nc_coefficients();
    let singular = alpha_kernel(
        ctx.level,
        q,
        qdd,
        &model.buv_inv,
        &nc,
        &mut k.alpha,
        &mut k.a,
    );
    if singular != usize::MAX {
        return Err(InvDynError::Singular {
            segment,
            frame: singular,
            what: "[u, rP - rD, w] Buv⁻¹",
        });
    }
    k.model = model;
    Ok(())
}

/// Values a frame of natural coordinates (or their derivatives).
const STRIDE: usize = 12;

kernel! {
    /// MATLAB's `gradient` over frames ([`crate::common::grad`], element by element)
    /// of a series of frames of [`STRIDE`] contiguous values, `x` flat, into `out` (as
    /// long): one-sided `(x₁ − x₀) f` and `(x_{n−1} − x_{n−2}) f` at the ends,
    /// `(x_{i+1} − x_{i−1}) (f/2)` inside, four values at a time (a frame is three blocks
    /// of four).
    ///
    /// # Panics
    /// When the lengths differ or are not a multiple of [`STRIDE`], or for a single frame.
    fn gradient_kernel<L>(t; x: &[f64], out: &mut [f64], inv_dt: f64) {
        let (xs, x_rest) = x.as_chunks::<STRIDE>();
        let (os, out_rest) = out.as_chunks_mut::<STRIDE>();
        let n = xs.len();
        assert!(
            x_rest.is_empty() && out_rest.is_empty() && os.len() == n,
            "two series of {STRIDE} values a frame, of the same length"
        );
        if n == 0 {
            return;
        }
        assert!(n >= 2, "a gradient needs two frames");
        let f = L::splat(t, inv_dt);
        frame_difference(&mut os[0], &xs[1], &xs[0], f);
        frame_difference(&mut os[n - 1], &xs[n - 1], &xs[n - 2], f);
        let h2 = L::splat(t, 0.5 * inv_dt);
        let inside = os[1..n - 1].iter_mut().zip(&xs[2..]).zip(&xs[..n - 2]);
        for ((o, next), previous) in inside {
            frame_difference(o, next, previous, h2);
        }
    }
}

/// `out = (a − b) k` for the [`STRIDE`] values of one frame, in three blocks of four lanes.
#[inline(always)]
fn frame_difference<L: Lanes>(out: &mut [f64; STRIDE], a: &[f64; STRIDE], b: &[f64; STRIDE], k: L) {
    let t = k.token();
    for j in [0, WIDTH, 2 * WIDTH] {
        ((L::load(t, a, j) - L::load(t, b, j)) * k).store(out, j);
    }
}

/// `min(max(x, −1), 1)` in lanes (`f64::clamp`'s comparisons; NaN stays NaN).
#[inline(always)]
fn clamp_unit<L: Lanes>(x: L) -> L {
    let t = x.token();
    let (lo, hi) = (L::splat(t, -1.0), L::splat(t, 1.0));
    let x = L::select(x.lt(lo), lo, x);
    L::select(hi.lt(x), hi, x)
}

kernel! {
    /// The sums over the frames of `L = |rP − rD|` and of the angles `α = acos(v̂·w)`,
    /// `β = acos(w·u)`, `γ = acos(u·v̂)` (`v̂ = (rP − rD)/L`), four frames at a time (one
    /// partial sum a lane, added up at the end), with [`acos_lanes`] (so the sums of
    /// [`acos`], within a few units of 1e-16 a frame of [`f64::acos`]).
    fn geometry_sums<L>(t; q: &[NaturalCoordinates]) -> [f64; 4] {
        let n = q.len();
        let zero = L::splat(t, 0.0);
        let mut sums = [zero; 4];
        for first in (0..n).step_by(WIDTH) {
            lanes::prefetch_ahead(q, first);
            let b = lanes::block(q, first);
            let u = V3::<L>::of_block(t, b, |q| &q.u);
            let w = V3::<L>::of_block(t, b, |q| &q.w);
            let v = V3::<L>::of_block(t, b, |q| &q.rp) - V3::<L>::of_block(t, b, |q| &q.rd);
            let len = v.norm_squared().sqrt();
            let vn = v.div(len);
            let terms = [
                len,
                acos_lanes(clamp_unit(vn.dot(&w))),
                acos_lanes(clamp_unit(w.dot(&u))),
                acos_lanes(clamp_unit(u.dot(&vn))),
            ];
            // the spare lanes of a last, partial block count nothing
            let real = L::from_fn(t, |l| if first + l < n { 1.0 } else { 0.0 });
            let keep = zero.lt(real);
            for (s, t) in sums.iter_mut().zip(terms) {
                *s = *s + L::select(keep, t, zero);
            }
        }
        let mut out = [0.0; 4];
        for (o, s) in out.iter_mut().zip(sums) {
            let a = s.to_array();
            *o = (a[0] + a[1]) + (a[2] + a[3]);
        }
        out
    }
}

/// `α` of one frame: the axial vector of the antisymmetric part of `R̈ R⁻¹`, with
/// `R = [u, v, w] Buv⁻¹` and `R̈ = [ü, v̈, ẅ] Buv⁻¹` (`None` when `R` is singular): the
/// definition [`alpha_kernel`] computes four frames at a time, its reference in the tests.
#[cfg_attr(not(test), allow(dead_code))]
#[inline(always)]
fn alpha_frame(
    qi: &NaturalCoordinates,
    x: &Vector12,
    buv_inv: &Matrix3<f64>,
) -> Option<Vector3<f64>> {
    let r = Matrix3::from_columns(&[qi.u, qi.v(), qi.w]) * buv_inv;
    let rdd =
        Matrix3::from_columns(&[block(x, 0), block(x, 1) - block(x, 2), block(x, 3)]) * buv_inv;
    let ri = r.try_inverse()?;
    let g = rdd * ri;
    let s = (g - g.transpose()) * 0.5;
    Some(axial(&s))
}

/// `A B` in lanes, `B` the same for every lane: column `j` is `A b_j`, row by row
/// `((a_i0 b_0j + a_i1 b_1j) + a_i2 b_2j)` (nalgebra's order).
#[inline(always)]
fn times_constant<L: Lanes>(a: &M3<L>, b: &Matrix3<f64>) -> M3<L> {
    let t = a.cols[0].x.token();
    let (b0, b1, b2) = (
        V3::splat(t, &b.column(0).into_owned()),
        V3::splat(t, &b.column(1).into_owned()),
        V3::splat(t, &b.column(2).into_owned()),
    );
    M3 {
        cols: [a.mul_vec(&b0), a.mul_vec(&b1), a.mul_vec(&b2)],
    }
}

kernel! {
    /// [`alpha_frame`] of every frame into `alpha` and the centre of mass's acceleration
    /// `N^C Q̈` ([`SegmentModel::com_of`], its order: `((c₀ ü + c₁ r̈P) + c₂ r̈D) + c₃ ẅ`,
    /// `nc` the coefficients of [`SegmentModel::nc_coefficients`]) into `a`, four frames at
    /// a time (nalgebra's operations in its order: cofactor inverse, products); the first
    /// frame whose `R` is singular (determinant zero), or `usize::MAX`.
    fn alpha_kernel<L>(t; q: &[NaturalCoordinates],
        qdd: &[Vector12],
        buv_inv: &Matrix3<f64>,
        nc: &[f64; 4],
        alpha: &mut [Vector3<f64>],
        a: &mut [Vector3<f64>],
    ) -> usize {
        let (c0, c1, c2, c3) = (L::splat(t, nc[0]), L::splat(t, nc[1]), L::splat(t, nc[2]), L::splat(t, nc[3]));
        for first in (0..q.len()).step_by(WIDTH) {
            lanes::prefetch_ahead(q, first);
            lanes::prefetch_ahead(qdd, first);
            let b = lanes::block(q, first);
            let x = lanes::block(qdd, first);
            let u = V3::<L>::of_block(t, b, |q| &q.u);
            let rp = V3::<L>::of_block(t, b, |q| &q.rp);
            let rd = V3::<L>::of_block(t, b, |q| &q.rd);
            let w = V3::<L>::of_block(t, b, |q| &q.w);
            let xu = V3::new(L::from_fn(t, |l| x[l][0]), L::from_fn(t, |l| x[l][1]), L::from_fn(t, |l| x[l][2]));
            let xp = V3::new(L::from_fn(t, |l| x[l][3]), L::from_fn(t, |l| x[l][4]), L::from_fn(t, |l| x[l][5]));
            let xd = V3::new(L::from_fn(t, |l| x[l][6]), L::from_fn(t, |l| x[l][7]), L::from_fn(t, |l| x[l][8]));
            let xw = V3::new(L::from_fn(t, |l| x[l][9]), L::from_fn(t, |l| x[l][10]), L::from_fn(t, |l| x[l][11]));
            (((xu.scale(c0) + xp.scale(c1)) + xd.scale(c2)) + xw.scale(c3)).store(a, first);
            let r = times_constant(&M3 { cols: [u, rp - rd, w] }, buv_inv);
            let rdd = times_constant(&M3 { cols: [xu, xp - xd, xw] }, buv_inv);
            let m = |i: usize, j: usize| r.at(i - 1, j - 1);
            let (m11, m12, m13) = (m(1, 1), m(1, 2), m(1, 3));
            let (m21, m22, m23) = (m(2, 1), m(2, 2), m(2, 3));
            let (m31, m32, m33) = (m(3, 1), m(3, 2), m(3, 3));
            let minor_12_23 = m22 * m33 - m32 * m23;
            let minor_11_23 = m21 * m33 - m31 * m23;
            let minor_11_22 = m21 * m32 - m31 * m22;
            let det = m11 * minor_12_23 - m12 * minor_11_23 + m13 * minor_11_22;
            // nalgebra's test: a determinant of exactly zero
            if let Some(l) = det.to_array().iter().position(|&d| d == 0.0) {
                return first + l;
            }
            // ri by rows: (row, col)
            let ri = [
                [minor_12_23 / det, (m13 * m32 - m33 * m12) / det, (m12 * m23 - m22 * m13) / det],
                [-minor_11_23 / det, (m11 * m33 - m31 * m13) / det, (m13 * m21 - m23 * m11) / det],
                [minor_11_22 / det, (m12 * m31 - m32 * m11) / det, (m11 * m22 - m21 * m12) / det],
            ];
            let ri = M3 {
                cols: [
                    V3::new(ri[0][0], ri[1][0], ri[2][0]),
                    V3::new(ri[0][1], ri[1][1], ri[2][1]),
                    V3::new(ri[0][2], ri[1][2], ri[2][2]),
                ],
            };
            // g = rdd ri, column j = rdd (column j of ri)
            let g = M3 {
                cols: [rdd.mul_vec(&ri.cols[0]), rdd.mul_vec(&ri.cols[1]), rdd.mul_vec(&ri.cols[2])],
            };
            // s = (g − gᵀ)/2, then `axial(s)`
            let (s01, s10) = ((g.at(0, 1) - g.at(1, 0)) * 0.5, (g.at(1, 0) - g.at(0, 1)) * 0.5);
            let (s02, s20) = ((g.at(0, 2) - g.at(2, 0)) * 0.5, (g.at(2, 0) - g.at(0, 2)) * 0.5);
            let (s12, s21) = ((g.at(1, 2) - g.at(2, 1)) * 0.5, (g.at(2, 1) - g.at(1, 2)) * 0.5);
            V3::new(
                (-s12 + s21) / 2.0,
                (s02 - s20) / 2.0,
                (-s01 + s10) / 2.0,
            )
            .store(alpha, first);
        }
        usize::MAX
    }
}

/// Per-frame result of [`wrench_step`]: force, moment and (direct solver only) the
/// Lagrange multipliers of the six rigid-body constraints.
pub type StepResult = (Vector3<f64>, Vector3<f64>, Option<SVector<f64, 6>>);

/// One frame of `Inverse_Dynamics_GC` for one segment (module docs): the joint force and
/// moment at `q.rp` (ICS) from the model, `Q`, `Q̈`, the distal wrench `(f_d, m_d)` (action
/// of this segment on the distal one, at `rp_d`) and gravity `g`.
///
/// [`GcSolver::NullSpace`] uses the null-space basis `Zₒ = [0, −ũ; E, −r̃P; E, −r̃D; 0, −w̃]`
/// of the rigid motions as translations and rotations about the origin (the basis
/// [`kid3d_natcoord::constraints::rigid_null_space`] times `[0, E; E, −r̃P]`), for which `Zₒᵀ y` is the
/// resultant force and moment about the origin of the generalized forces `y`:
/// `Zₒᵀ Nᴾᵀ = [E; r̃P]` and `Zₒᵀ N*ᵀ = [0; B* B*⁻¹] = [0; E]` identically, so the 6×6 system
/// is solved in closed form, `F = (Zₒᵀ b)_F`, `M = (Zₒᵀ b)_M − rP × F`, with
/// `Zₒᵀ b = Zₒᵀ (G Q̈ − N^Cᵀ m g) + [F_{i−1}; r_{P,i−1} × F_{i−1} + M_{i−1}]`
/// (no `B*⁻¹` needed). [`GcSolver::Direct`] forms `Nᴾᵀ`, `N*ᵀ` and `Kʳᵀ` and solves the
/// 12×12 system by LU.
///
/// # Errors
/// The name of the singular system (`B*` or the 12×12 matrix) as `Err` (direct solver).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn wrench_step(
    model: &SegmentModel,
    q: &NaturalCoordinates,
    qdd: &NaturalCoordinates,
    f_d: &Vector3<f64>,
    m_d: &Vector3<f64>,
    rp_d: &Vector3<f64>,
    g: &Vector3<f64>,
    solver: GcSolver,
) -> Result<StepResult, &'static str> {
    // y = G Q̈ − N^Cᵀ m g
    let mut y = model.mass_times(&to12(qdd));
    let c = model.nc_coefficients();
    let mg = g * model.mass;
    for (k, ck) in c.iter().enumerate() {
        add_block(&mut y, k, &(-mg * *ck));
    }
    match solver {
        GcSolver::NullSpace => {
            let zy = zt(q, &y);
            let f = Vector3::new(zy[0], zy[1], zy[2]) + f_d;
            let mo = Vector3::new(zy[3], zy[4], zy[5]) + rp_d.cross(f_d) + m_d;
            Ok((f, mo - q.rp.cross(&f), None))
        }
        GcSolver::Direct => {
            let nstar = moment_interpolation_t(q).ok_or("B* = [w × u, u × v, −v × w]")?;
            let mut b = y;
            add_block(&mut b, 1, f_d);
            b += nstar * (m_d + (rp_d - q.rp).cross(f_d));
            let mut a = SMatrix::<f64, 12, 12>::zeros();
            a.fixed_view_mut::<3, 3>(3, 0)
                .copy_from(&Matrix3::identity());
            a.fixed_view_mut::<12, 3>(0, 3).copy_from(&nstar);
            a.fixed_view_mut::<12, 6>(0, 6)
                .copy_from(&(-rigid_jacobian(q).transpose()));
            let x = a.lu().solve(&b).ok_or("[Nᴾᵀ, N*ᵀ, −Kʳᵀ]")?;
            Ok((
                Vector3::new(x[0], x[1], x[2]),
                Vector3::new(x[3], x[4], x[5]),
                Some(SVector::<f64, 6>::from_iterator(x.iter().skip(6).copied())),
            ))
        }
    }
}

/// [`wrench_step`] with [`GcSolver::NullSpace`] on four frames in lanes (its operations in
/// its order), so bitwise its result in each lane: `q`, `qdd` blocks of frames
/// ([`lanes::block`]), the distal wrench `(f_d, m_d)` at `rp_d`, gravity `g`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(crate) fn null_space_step_lanes<L: Lanes>(
    model: &SegmentModel,
    q: [&NaturalCoordinates; WIDTH],
    qdd: [&NaturalCoordinates; WIDTH],
    f_d: &V3<L>,
    m_d: &V3<L>,
    rp_d: &V3<L>,
    g: &Vector3<f64>,
) -> (V3<L>, V3<L>) {
    let t = f_d.x.token();
    let x = [
        V3::<L>::of_block(t, qdd, |q| &q.u),
        V3::<L>::of_block(t, qdd, |q| &q.rp),
        V3::<L>::of_block(t, qdd, |q| &q.rd),
        V3::<L>::of_block(t, qdd, |q| &q.w),
    ];
    let c = model.nc_coefficients();
    let mg = g * model.mass;
    let zero = V3::splat(t, &Vector3::zeros());
    // y = G Q̈ − N^Cᵀ m g, block by block (`mass_times`, then the weight)
    let mut y = [zero; 4];
    for (a, ya) in y.iter_mut().enumerate() {
        let (g0, g1, g2, g3) = (
            L::splat(t, model.g[(a, 0)]),
            L::splat(t, model.g[(a, 1)]),
            L::splat(t, model.g[(a, 2)]),
            L::splat(t, model.g[(a, 3)]),
        );
        let s = ((x[0].scale(g0) + x[1].scale(g1)) + x[2].scale(g2)) + x[3].scale(g3);
        *ya = (zero + s) + V3::splat(t, &(-mg * c[a]));
    }
    let u = V3::<L>::of_block(t, q, |q| &q.u);
    let rp = V3::<L>::of_block(t, q, |q| &q.rp);
    let rd = V3::<L>::of_block(t, q, |q| &q.rd);
    let w = V3::<L>::of_block(t, q, |q| &q.w);
    // Zᵀ y (`zt`)
    let f = y[1] + y[2];
    let m = ((u.cross(&y[0]) + rp.cross(&y[1])) + rd.cross(&y[2])) + w.cross(&y[3]);
    let f = f + *f_d;
    let mo = (m + rp_d.cross(f_d)) + *m_d;
    (f, mo - rp.cross(&f))
}

/// `Inverse_Dynamics_GC`'s recursion over segments 1..=3 and the frames of `ground`
/// (module docs), `q` the segments' natural coordinates (every frame), into the joint
/// outputs indexed from `ground.start`; with [`GcSolver::Direct`] the multipliers are
/// appended to `lagrange` when given. Segment by segment over the frames: with
/// [`GcSolver::NullSpace`] four frames at a time ([`null_space_step_lanes`], bitwise
/// [`wrench_step`]; the null-space form has no singular system), with the direct solver
/// frame by frame.
///
/// # Errors
/// [`InvDynError::Singular`] (direct solver) at the lowest segment with a singular system,
/// at its first such frame.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(crate) fn recurse<L: Lanes>(
    t: L::Token,
    ground: &Ground<'_>,
    q: [&[NaturalCoordinates]; 3],
    s: [&SegmentKinematics; 3],
    solver: GcSolver,
    mut out_f: [&mut [Vector3<f64>]; 3],
    mut out_m: [&mut [Vector3<f64>]; 3],
    mut lagrange: Option<[&mut Vec<SVector<f64, 6>>; 3]>,
) -> Result<(), InvDynError> {
    let (start, n) = (ground.start, out_f[0].len());
    let g = ground.g;
    if let Some(lagrange) = lagrange.as_mut() {
        for l in lagrange.iter_mut() {
            l.reserve(n);
        }
    }
    let points = [ground.cop, &s[0].rp[..], &s[1].rp[..]];
    for i in 0..3 {
        let (fd, md, pd, of, om) = stage(i, &mut out_f, &mut out_m, ground, points);
        let (q, qdd, model) = (q[i], &s[i].qdd, &s[i].model);
        if solver == GcSolver::NullSpace {
            for o in (0..n).step_by(WIDTH) {
                let k = start + o;
                lanes::prefetch_ahead(q, k);
                lanes::prefetch_ahead(qdd, k);
                lanes::prefetch_ahead(pd, k);
                lanes::prefetch_ahead(fd, o);
                lanes::prefetch_ahead(md, o);
                let (f, m) = null_space_step_lanes::<L>(
                    model,
                    lanes::block(q, k),
                    lanes::block(qdd, k),
                    &V3::load(t, fd, o),
                    &V3::load(t, md, o),
                    &V3::load(t, pd, k),
                    &g,
                );
                f.store(of, o);
                m.store(om, o);
            }
            continue;
        }
        for (o, k) in (start..start + n).enumerate() {
            let (fd, md, pd) = (fd[o], md[o], pd[k]);
            let (f, m, l) =
                wrench_step(model, &q[k], &qdd[k], &fd, &md, &pd, &g, solver).map_err(|what| {
                    InvDynError::Singular {
                        segment: i + 1,
                        frame: k,
                        what,
                    }
                })?;
            of[o] = f;
            om[o] = m;
            if let (Some(l), Some(lagrange)) = (l, lagrange.as_mut()) {
                lagrange[i].push(l);
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod lane_tests {
    use super::*;
    use crate::trig::acos;
    use kid3d_synth::rng::SplitMix64;

    /// Inertial parameters of a shank-like segment.
    fn inertial() -> InertialParameters {
        InertialParameters {
            mass: 3.2,
            com: Vector3::new(0.01, -0.17, 0.015),
            inertia: Matrix3::new(0.04, 0.001, 0.0, 0.001, 0.008, -0.002, 0.0, -0.002, 0.038),
        }
    }

    /// Whether two matrices hold the same bits (NaN and the sign of zero included).
    fn same_bits<const R: usize, const C: usize>(
        a: &SMatrix<f64, R, C>,
        b: &SMatrix<f64, R, C>,
    ) -> bool {
        a.iter()
            .zip(b.iter())
            .all(|(x, y)| x.to_bits() == y.to_bits())
    }

    /// Whether two series of matrices hold the same bits.
    fn same_series<const R: usize, const C: usize>(
        a: &[SMatrix<f64, R, C>],
        b: &[SMatrix<f64, R, C>],
    ) -> bool {
        a.len() == b.len() && a.iter().zip(b).all(|(x, y)| same_bits(x, y))
    }

    /// The GC kinematics as they were first written, frame by frame on [`Vector12`]s:
    /// [`grad`] of `Q`, filtered, [`grad`] of that, filtered, then [`alpha_frame`],
    /// [`SegmentModel::com_of`] and [`from12`] of each frame; the reference of
    /// [`kinematics`].
    fn reference_kinematics(
        k: &mut SegmentKinematics,
        q: &[NaturalCoordinates],
        p: &InertialParameters,
        ctx: &Ctx,
        segment: usize,
    ) -> Result<(), InvDynError> {
        use crate::common::grad;
        let n = q.len();
        let h = ctx.inv_dt;
        let model = SegmentModel::new_at(ctx.level, q, p, ctx.compat, segment)?;
        let mut work = Vec::new();
        let aq = |j: usize| to12(&q[j]);
        let mut dq: Vec<Vector12> = (0..n).map(|i| grad(n, i, h, aq)).collect();
        ctx.smooth(
            [dq.as_mut_slice()],
            &mut work,
            segment,
            "first derivative of Q",
        )?;
        let adq = |j: usize| dq[j];
        let mut qdd: Vec<Vector12> = (0..n).map(|i| grad(n, i, h, adq)).collect();
        let what = "second derivative of Q";
        ctx.smooth([qdd.as_mut_slice()], &mut work, segment, what)?;
        k.alpha.clear();
        for (i, (qi, x)) in q.iter().zip(&qdd).enumerate() {
            let alpha = alpha_frame(qi, x, &model.buv_inv).ok_or(InvDynError::Singular {
                segment,
                frame: i,
                what: "[u, rP - rD, w] Buv⁻¹",
            })?;
            k.alpha.push(alpha);
        }
        k.a = qdd.iter().map(|x| model.com_of(x)).collect();
        k.qdd = qdd.iter().map(from12).collect();
        k.model = model;
        Ok(())
    }

    /// [`kinematics`] and [`reference_kinematics`] of `q` give bitwise the same series, or
    /// the same error; with `reused`, [`kinematics`] writes over the outputs and scratch of
    /// an earlier run. The result of [`kinematics`].
    fn check_against_reference(
        q: &[NaturalCoordinates],
        ctx: &Ctx,
        reused: bool,
        what: &str,
    ) -> Result<(), InvDynError> {
        let p = inertial();
        let mut expected = SegmentKinematics::default();
        let want = reference_kinematics(&mut expected, q, &p, ctx, 2);
        let mut got = SegmentKinematics::default();
        let mut scratch = SegmentScratch::default();
        if reused {
            let mut other = q.to_vec();
            for x in other.iter_mut() {
                x.rp.x += 0.5;
                x.u.y *= 0.9;
            }
            kinematics(&mut got, &other, &p, ctx, 2, &mut scratch).unwrap();
        }
        let result = kinematics(&mut got, q, &p, ctx, 2, &mut scratch);
        assert_eq!(result, want, "{what}");
        if want.is_ok() {
            let (gq, eq) = (
                bytemuck::cast_slice::<_, Vector12>(&got.qdd),
                bytemuck::cast_slice::<_, Vector12>(&expected.qdd),
            );
            assert!(same_series(gq, eq), "{what}: Q''");
            assert!(same_series(&got.a, &expected.a), "{what}: a");
            assert!(same_series(&got.alpha, &expected.alpha), "{what}: alpha");
            assert_eq!(got.model, expected.model, "{what}: model");
        }
        result
    }

    #[test]
    fn zt_is_the_projection_on_natcoords_null_space() {
        use kid3d_natcoord::constraints::rigid_null_space;
        // Zₒ = Z [0, E; E, −r̃P]: the same space, rotations about the origin
        let q = NaturalCoordinates::new(
            Vector3::new(0.9, 0.3, -0.2),
            Vector3::new(0.1, 0.9, 0.2),
            Vector3::new(0.15, 0.5, 0.25),
            Vector3::new(0.2, -0.1, 0.95),
        );
        let mut t = SMatrix::<f64, 6, 6>::zeros();
        t.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&Matrix3::identity());
        t.fixed_view_mut::<3, 3>(3, 0)
            .copy_from(&Matrix3::identity());
        t.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(-q.rp.cross_matrix()));
        let zo = rigid_null_space(&q) * t;
        assert!((rigid_jacobian(&q) * zo).amax() < 1e-15);
        let mut state = SplitMix64::new(3);
        for _ in 0..5 {
            let y = Vector12::from_fn(|_, _| state.symmetric() * 10.0);
            let (got, want) = (zt(&q, &y), zo.transpose() * y);
            assert!((got - want).amax() < 1e-13, "{got} vs {want}");
        }
    }

    #[test]
    fn gradient_kernel_is_grad_bit_for_bit() {
        use crate::common::grad;
        let mut state = SplitMix64::new(7);
        for level in kid3d_simd::Level::ALL {
            for n in [2, 3, 4, 5, 6, 9, 17] {
                let x: Vec<Vector12> = (0..n)
                    .map(|_| Vector12::from_fn(|_, _| state.symmetric() * 3.0))
                    .collect();
                let mut out = vec![Vector12::repeat(f64::NAN); n];
                let h = 100.0 + state.symmetric();
                gradient_kernel(
                    level,
                    bytemuck::cast_slice(&x),
                    bytemuck::cast_slice_mut(&mut out),
                    h,
                );
                let expected: Vec<Vector12> = (0..n).map(|i| grad(n, i, h, |j| x[j])).collect();
                assert!(same_series(&out, &expected), "n {n}, {level:?}");
            }
        }
    }

    #[test]
    fn kinematics_are_the_frame_by_frame_formulation_bit_for_bit() {
        use kid3d_synth::chain::{ChainSpec, chain_trial};
        let trial = chain_trial(&ChainSpec::default(), 101, 100.0).trial;
        let mut state = SplitMix64::new(11);
        for level in kid3d_simd::Level::ALL {
            {
                let options = crate::Options::default().with_level(level);
                let filtered = Ctx::new(&options).unwrap();
                let unfiltered = Ctx::new(&options.with_fc(None)).unwrap();
                for (c, ctx) in [&filtered, &unfiltered].into_iter().enumerate() {
                    for (i, s) in trial.segments.iter().enumerate().take(4).skip(1) {
                        let what = format!("synthetic segment {i}, ctx {c}, {level:?}");
                        check_against_reference(&s.q, ctx, i == 2, &what).unwrap();
                    }
                    for n in [13, 14, 15, 16, 30, 57] {
                        // the synthetic foot, its values perturbed at random
                        let q: Vec<NaturalCoordinates> = trial.segments[1].q[..n]
                            .iter()
                            .map(|x| {
                                let mut a = x.to_array();
                                for v in a.iter_mut() {
                                    *v += 0.01 * state.symmetric();
                                }
                                NaturalCoordinates::from_array(a)
                            })
                            .collect();
                        let what = format!("random, {n} frames, ctx {c}, {level:?}");
                        check_against_reference(&q, ctx, n == 30, &what).unwrap();
                        // a NaN: the same error at the same frame
                        let mut bad = q.clone();
                        bad[n / 2].rd.z = f64::NAN;
                        check_against_reference(&bad, ctx, false, &format!("NaN, {what}"))
                            .unwrap_err();
                        // a huge value: the geometry finite, a derivative not
                        for (big, d) in [(f64::MAX, "first"), (1e306, "second")] {
                            let mut bad = q.clone();
                            bad[n / 2].u.x = big;
                            let e =
                                check_against_reference(&bad, ctx, false, &format!("{d}, {what}"));
                            // unfiltered, the non-finite derivative itself is the error
                            if c == 1 {
                                let expected = format!("{d} derivative of Q");
                                let named = match &e {
                                    Err(InvDynError::NonFiniteResult { what, .. }) => *what,
                                    _ => "",
                                };
                                assert_eq!(named, expected, "{e:?}");
                            }
                        }
                    }
                }
                // without filtering, a Q̈ of only two frames
                let q = &trial.segments[3].q[..2];
                check_against_reference(q, &unfiltered, false, "two frames").unwrap();
            };
        }
    }

    #[test]
    fn a_singular_frame_is_the_same_error() {
        let trial =
            kid3d_synth::chain::chain_trial(&kid3d_synth::chain::ChainSpec::default(), 20, 100.0)
                .trial;
        for level in kid3d_simd::Level::ALL {
            {
                let options = crate::Options::default().with_fc(None).with_level(level);
                let unfiltered = Ctx::new(&options).unwrap();
                let mut q = trial.segments[2].q.clone();
                // `u = w = 0` at frame 9: the first column of `R` is zero, its determinant
                // exactly zero (`Buv⁻¹` is upper triangular)
                q[9].u = Vector3::zeros();
                q[9].w = Vector3::zeros();
                let p = inertial();
                let mut k = SegmentKinematics::default();
                let err = kinematics(
                    &mut k,
                    &q,
                    &p,
                    &unfiltered,
                    2,
                    &mut SegmentScratch::default(),
                );
                assert!(
                    matches!(
                        err,
                        Err(InvDynError::Singular {
                            segment: 2,
                            frame: 9,
                            ..
                        })
                    ),
                    "{err:?}"
                );
                check_against_reference(&q, &unfiltered, false, "singular").unwrap_err();
            };
        }
    }

    #[test]
    fn lane_null_space_step_is_the_scalar_step_bit_for_bit() {
        use kid3d_simd::{Arr4, Portable};
        let t = Portable;
        let q: Vec<NaturalCoordinates> = (0..6)
            .map(|i| {
                let t = i as f64 * 0.29;
                let u = Vector3::new(t.cos(), t.sin(), 0.1).normalize();
                let rp = Vector3::new(0.1 * t, 0.85, -0.03);
                let rd = rp - Vector3::new(0.03 * t.sin(), 0.4, 0.02);
                let w = Vector3::new(-0.1, 0.05 * t, 1.0).normalize();
                NaturalCoordinates { u, rp, rd, w }
            })
            .collect();
        let qdd: Vec<NaturalCoordinates> = q
            .iter()
            .enumerate()
            .map(|(i, x)| NaturalCoordinates {
                u: x.w * (0.3 * i as f64),
                rp: x.u * -1.7,
                rd: x.rp * 0.4,
                w: x.rd * (0.1 - i as f64),
            })
            .collect();
        let p = InertialParameters {
            mass: 4.1,
            com: Vector3::new(0.01, -0.18, 0.02),
            inertia: Matrix3::new(0.06, 0.002, 0.0, 0.002, 0.012, -0.001, 0.0, -0.001, 0.05),
        };
        let model = SegmentModel::new(&q, &p, Compat::Correct, 2).unwrap();
        let v = |s: f64| -> Vec<Vector3<f64>> {
            (0..6)
                .map(|i| Vector3::new((s * i as f64).sin(), s, s.cos() - 0.1 * i as f64))
                .collect()
        };
        let (fd, md, pd) = (v(1.3), v(-0.7), v(0.4));
        let g = Vector3::new(0.0, -9.81, 0.0);
        for first in [0, 4] {
            let (f, m) = null_space_step_lanes::<Arr4>(
                &model,
                lanes::block(&q, first),
                lanes::block(&qdd, first),
                &V3::load(t, &fd, first),
                &V3::load(t, &md, first),
                &V3::load(t, &pd, first),
                &g,
            );
            let (mut fo, mut mo) = (vec![Vector3::zeros(); 6], vec![Vector3::zeros(); 6]);
            f.store(&mut fo, first);
            m.store(&mut mo, first);
            for k in first..(first + 4).min(6) {
                let (fs, ms, l) = wrench_step(
                    &model,
                    &q[k],
                    &qdd[k],
                    &fd[k],
                    &md[k],
                    &pd[k],
                    &g,
                    GcSolver::NullSpace,
                )
                .unwrap();
                assert_eq!((fo[k], mo[k], l), (fs, ms, None), "frame {k}");
            }
        }
    }

    /// [`geometry_sums`] as scalars: lane `l` of a block sums the terms of frames
    /// `l, l + 4, …` with [`acos`], the partial sums added up as the kernel does.
    fn geometry_sums_reference(q: &[NaturalCoordinates]) -> [f64; 4] {
        let mut lanes = [[0.0; 4]; WIDTH];
        for (i, qi) in q.iter().enumerate() {
            let (u, w, v) = (qi.u, qi.w, qi.rp - qi.rd);
            let dot = |a: &Vector3<f64>, b: &Vector3<f64>| a.x * b.x + a.y * b.y + a.z * b.z;
            let len = dot(&v, &v).sqrt();
            let vn = Vector3::new(v.x / len, v.y / len, v.z / len);
            let terms = [
                len,
                acos(dot(&vn, &w).clamp(-1.0, 1.0)),
                acos(dot(&w, &u).clamp(-1.0, 1.0)),
                acos(dot(&u, &vn).clamp(-1.0, 1.0)),
            ];
            for (s, t) in lanes[i % WIDTH].iter_mut().zip(terms) {
                *s += t;
            }
        }
        // spare lanes of a last, partial block add zeros
        if !q.len().is_multiple_of(WIDTH) {
            for lane in lanes.iter_mut().skip(q.len() % WIDTH) {
                for s in lane.iter_mut() {
                    *s += 0.0;
                }
            }
        }
        std::array::from_fn(|k| (lanes[0][k] + lanes[1][k]) + (lanes[2][k] + lanes[3][k]))
    }

    #[test]
    fn geometry_sums_are_the_scalar_sums_bit_for_bit() {
        let mut state = SplitMix64::new(5);
        for n in [1, 2, 3, 4, 5, 6, 9, 17, 40] {
            let q: Vec<NaturalCoordinates> = (0..n)
                .map(|_| {
                    let mut a = [0.0; 12];
                    for v in a.iter_mut() {
                        *v = state.symmetric();
                    }
                    let mut x = NaturalCoordinates::from_array(a);
                    x.u = x.u.normalize();
                    x.w = x.w.normalize();
                    x
                })
                .collect();
            let expected = geometry_sums_reference(&q);
            for level in kid3d_simd::Level::ALL {
                let sums = geometry_sums(level, &q);
                for (s, e) in sums.iter().zip(expected) {
                    assert_eq!(s.to_bits(), e.to_bits(), "n {n}: {s} vs {e}");
                }
            }
        }
    }

    #[test]
    fn geometry_sums_are_the_frame_sums() {
        for n in [1, 3, 4, 6, 17] {
            let q: Vec<NaturalCoordinates> = (0..n)
                .map(|i| {
                    let t = i as f64 * 0.31;
                    let u = Vector3::new(t.cos(), t.sin(), 0.2).normalize();
                    let rp = Vector3::new(0.1, 0.8 + 0.01 * t, 0.0);
                    let rd = rp - Vector3::new(0.05 * t.sin(), 0.4, 0.02);
                    NaturalCoordinates {
                        u,
                        rp,
                        rd,
                        w: Vector3::new(0.1, 0.2 * t.cos(), 1.0).normalize(),
                    }
                })
                .collect();
            let mut expected = [0.0; 4];
            for qi in &q {
                let v = qi.v();
                let vn = v / v.norm();
                expected[0] += v.norm();
                expected[1] += vn.dot(&qi.w).clamp(-1.0, 1.0).acos();
                expected[2] += qi.w.dot(&qi.u).clamp(-1.0, 1.0).acos();
                expected[3] += qi.u.dot(&vn).clamp(-1.0, 1.0).acos();
            }
            for level in kid3d_simd::Level::ALL {
                let sums = geometry_sums(level, &q);
                for (s, e) in sums.iter().zip(expected) {
                    assert!(
                        (s - e).abs() <= 1e-14 * e.abs().max(1.0),
                        "n {n}: {s} vs {e}"
                    );
                }
            }
        }
    }

    #[test]
    fn lane_alpha_is_the_frame_formula_bit_for_bit() {
        // the AVX-512, AVX and portable kernels
        for level in kid3d_simd::Level::ALL {
            {
                for n in [1, 3, 4, 5, 9, 14] {
                    let q: Vec<NaturalCoordinates> = (0..n)
                        .map(|i| {
                            let t = i as f64 * 0.23;
                            let u = Vector3::new(t.cos(), t.sin(), 0.04).normalize();
                            let rp = Vector3::new(0.1 * t, 0.9, -0.05);
                            let rd = rp - Vector3::new(0.02 * t.sin(), 0.41, 0.03);
                            let w = Vector3::new(-0.1 * t.sin(), 0.07, 1.0).normalize();
                            NaturalCoordinates { u, rp, rd, w }
                        })
                        .collect();
                    let qdd: Vec<Vector12> = (0..n)
                        .map(|i| Vector12::from_fn(|k, _| ((i * 12 + k) as f64 * 0.37).sin()))
                        .collect();
                    let buv_inv = Matrix3::new(1.0, 0.1, -0.02, 0.0, 2.4, 0.03, 0.0, 0.0, 1.01);
                    let model = SegmentModel::new(&q, &inertial(), Compat::Correct, 1).unwrap();
                    let nc = model.nc_coefficients();
                    let mut alpha = vec![Vector3::zeros(); n];
                    let mut a = vec![Vector3::zeros(); n];
                    let singular = alpha_kernel(level, &q, &qdd, &buv_inv, &nc, &mut alpha, &mut a);
                    assert_eq!(singular, usize::MAX);
                    for i in 0..n {
                        let expected = alpha_frame(&q[i], &qdd[i], &buv_inv);
                        assert_eq!(Some(alpha[i]), expected, "n {n}, frame {i}");
                        assert!(same_bits(&a[i], &model.com_of(&qdd[i])), "n {n}, frame {i}");
                    }
                    if n > 3 {
                        let mut bad = q.clone();
                        // a zero R: a determinant of exactly zero
                        bad[n - 2].u = Vector3::zeros();
                        bad[n - 2].w = Vector3::zeros();
                        bad[n - 2].rd = bad[n - 2].rp;
                        assert_eq!(alpha_frame(&bad[n - 2], &qdd[n - 2], &buv_inv), None);
                        let singular =
                            alpha_kernel(level, &bad, &qdd, &buv_inv, &nc, &mut alpha, &mut a);
                        assert_eq!(singular, n - 2);
                    }
                }
            };
        }
    }
}
