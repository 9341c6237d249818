//! Four frames at a time: a lane type for kernels that run the same per-frame arithmetic on
//! four consecutive frames side by side (structure of arrays inside registers), and the
//! runtime dispatch that compiles such a kernel for AVX where the processor has it.
//!
//! [`F4`] holds four `f64`, one a frame; its operations are lane-wise IEEE operations
//! (`+ − × ÷ √`, no fused multiply-add), so a kernel written on [`F4`] gives, lane by
//! lane, bitwise the result of the same expression on `f64`. Compiled inside an AVX
//! function ([`avx_kernel!`](crate::avx_kernel)) each operation is one 256-bit instruction;
//! elsewhere the compiler uses what the target has (two SSE2 instructions on baseline
//! x86-64).
//!
//! [`V3`] and [`M3`] are 3-vectors and 3×3 matrices of lanes, loaded from and stored to
//! series of nalgebra types (`&[Vector3<f64>]`, `&[Matrix3<f64>]`) four frames at a time;
//! a last, partial block repeats the last frame in its spare lanes on loading and stores
//! only the frames that exist.

use std::ops::{Add, Div, Mul, Neg, Sub};

use nalgebra::{Matrix3, SMatrix, Vector3};

/// Frames per [`F4`].
pub const WIDTH: usize = 4;

/// Four `f64` lanes, one a frame (see the module docs).
///
/// ```
/// use kid3d_rigid::lanes::F4;
/// let a = F4([1.0, 4.0, 9.0, 16.0]);
/// assert_eq!((a.sqrt() * 2.0).0, [2.0, 4.0, 6.0, 8.0]);
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C, align(32))]
pub struct F4(pub [f64; WIDTH]);

/// Lane-wise comparison results of [`F4`] (`true` where the comparison holds).
pub type Mask = [bool; WIDTH];

impl F4 {
    /// All lanes `x`.
    #[inline(always)]
    pub fn splat(x: f64) -> Self {
        Self([x; WIDTH])
    }

    /// Lane `l` is `f(l)`.
    #[inline(always)]
    pub fn from_fn(f: impl FnMut(usize) -> f64) -> Self {
        Self(std::array::from_fn(f))
    }

    /// Frames `first..first + 4` of a series of `n` frames read through `at(frame)`, the
    /// last frame repeated past the end.
    #[inline(always)]
    pub fn gather(first: usize, n: usize, at: impl Fn(usize) -> f64) -> Self {
        Self::from_fn(|l| at(frame_of(first, l, n)))
    }

    /// Writes the lanes to `out[first..]`, as many as exist.
    #[inline(always)]
    pub fn store(&self, out: &mut [f64], first: usize) {
        for (l, o) in out[first..].iter_mut().take(WIDTH).enumerate() {
            *o = self.0[l];
        }
    }

    /// Lanes `first..first + 4` of a slice holding at least that many.
    ///
    /// # Panics
    /// When the slice is shorter.
    #[inline(always)]
    pub fn load(s: &[f64], first: usize) -> Self {
        let block: &[f64; WIDTH] = s[first..first + WIDTH].try_into().expect("four lanes");
        Self(*block)
    }

    /// `f` applied lane by lane.
    #[inline(always)]
    pub fn map(self, f: impl Fn(f64) -> f64) -> Self {
        Self(self.0.map(f))
    }

    /// `f(self_l, other_l)` lane by lane.
    #[inline(always)]
    pub fn zip(self, other: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        Self(std::array::from_fn(|l| f(self.0[l], other.0[l])))
    }

    /// Square root of each lane (IEEE, correctly rounded).
    #[inline(always)]
    pub fn sqrt(self) -> Self {
        self.map(f64::sqrt)
    }

    /// Absolute value of each lane.
    #[inline(always)]
    pub fn abs(self) -> Self {
        self.map(f64::abs)
    }

    /// `self < other`, lane by lane.
    #[inline(always)]
    pub fn lt(self, other: Self) -> Mask {
        std::array::from_fn(|l| self.0[l] < other.0[l])
    }

    /// `if mask { a } else { b }`, lane by lane.
    #[inline(always)]
    pub fn select(mask: Mask, a: Self, b: Self) -> Self {
        Self::from_fn(|l| if mask[l] { a.0[l] } else { b.0[l] })
    }

    /// The smaller of `self` and `other` in each lane (`other` when they compare unordered).
    #[inline(always)]
    pub fn min(self, other: Self) -> Self {
        Self::select(self.lt(other), self, other)
    }

    /// The sum `x·0` over the lanes: `0` when every lane is finite, NaN otherwise (a cheap
    /// finiteness test to accumulate over many values).
    #[inline(always)]
    pub fn nan_if_not_finite(self) -> f64 {
        (self.0[0] * 0.0 + self.0[1] * 0.0) + (self.0[2] * 0.0 + self.0[3] * 0.0)
    }
}

macro_rules! lane_op {
    ($trait:ident, $method:ident, $op:tt) => {
        impl $trait for F4 {
            type Output = F4;
            #[inline(always)]
            fn $method(self, rhs: F4) -> F4 {
                F4(std::array::from_fn(|l| self.0[l] $op rhs.0[l]))
            }
        }
        impl $trait<f64> for F4 {
            type Output = F4;
            #[inline(always)]
            fn $method(self, rhs: f64) -> F4 {
                F4(std::array::from_fn(|l| self.0[l] $op rhs))
            }
        }
        impl $trait<F4> for f64 {
            type Output = F4;
            #[inline(always)]
            fn $method(self, rhs: F4) -> F4 {
                F4(std::array::from_fn(|l| self $op rhs.0[l]))
            }
        }
    };
}
lane_op!(Add, add, +);
lane_op!(Sub, sub, -);
lane_op!(Mul, mul, *);
lane_op!(Div, div, /);

impl Neg for F4 {
    type Output = F4;
    #[inline(always)]
    fn neg(self) -> F4 {
        self.map(|x| -x)
    }
}

/// A 3-vector of lanes: four frames of a `Vector3<f64>`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct V3 {
    /// First component.
    pub x: F4,
    /// Second component.
    pub y: F4,
    /// Third component.
    pub z: F4,
}

/// The frame of lane `l` in the block starting at frame `first` of a series of `n` frames:
/// `first + l`, or the last frame for lanes past the end.
#[inline(always)]
fn frame_of(first: usize, l: usize, n: usize) -> usize {
    (first + l).min(n - 1)
}

/// References to frames `first..first + 4` of `s`, the last frame repeated past the end
/// (one bounds check for a full block).
///
/// # Panics
/// When `first` is not a frame of `s`.
#[inline(always)]
pub fn block<T>(s: &[T], first: usize) -> [&T; WIDTH] {
    match s.get(first..first + WIDTH) {
        Some(b) => std::array::from_fn(|l| &b[l]),
        None => {
            assert!(first < s.len(), "frame {first} of {}", s.len());
            std::array::from_fn(|l| &s[frame_of(first, l, s.len())])
        }
    }
}

impl V3 {
    /// From three components.
    #[inline(always)]
    pub fn new(x: F4, y: F4, z: F4) -> Self {
        Self { x, y, z }
    }

    /// Frames `first..first + 4` of `s` (the last frame repeated past the end).
    ///
    /// # Panics
    /// When `first` is not a frame of `s`.
    #[inline(always)]
    pub fn load(s: &[Vector3<f64>], first: usize) -> Self {
        Self::of_block(block(s, first), |v| v)
    }

    /// The vectors `part(b[l])` of a block (see [`block`]) in lanes.
    #[inline(always)]
    pub fn of_block<T>(b: [&T; WIDTH], part: impl Fn(&T) -> &Vector3<f64>) -> Self {
        let v = b.map(part);
        Self::new(
            F4::from_fn(|l| v[l].x),
            F4::from_fn(|l| v[l].y),
            F4::from_fn(|l| v[l].z),
        )
    }

    /// Writes the lanes to frames `first..` of `s`, as many as exist.
    #[inline(always)]
    pub fn store(&self, s: &mut [Vector3<f64>], first: usize) {
        for (l, v) in s[first..].iter_mut().take(WIDTH).enumerate() {
            *v = self.lane(l);
        }
    }

    /// Frames `first..first + 4` of a series of `n` frames read through `at(frame)`, the
    /// last frame repeated past the end.
    #[inline(always)]
    pub fn gather(first: usize, n: usize, at: impl Fn(usize) -> Vector3<f64>) -> Self {
        let v: [Vector3<f64>; WIDTH] = std::array::from_fn(|l| at(frame_of(first, l, n)));
        Self::new(
            F4::from_fn(|l| v[l].x),
            F4::from_fn(|l| v[l].y),
            F4::from_fn(|l| v[l].z),
        )
    }

    /// Lane `l` as a `Vector3`.
    #[inline(always)]
    pub fn lane(&self, l: usize) -> Vector3<f64> {
        Vector3::new(self.x.0[l], self.y.0[l], self.z.0[l])
    }

    /// Every lane `v`.
    #[inline(always)]
    pub fn splat(v: &Vector3<f64>) -> Self {
        Self::new(F4::splat(v.x), F4::splat(v.y), F4::splat(v.z))
    }

    /// `x·x + y·y + z·z` in that order (as nalgebra's `norm_squared`).
    #[inline(always)]
    pub fn norm_squared(&self) -> F4 {
        self.dot(self)
    }

    /// `a·b = ((aₓbₓ + a_y b_y) + a_z b_z)` (nalgebra's order).
    #[inline(always)]
    pub fn dot(&self, b: &Self) -> F4 {
        self.x * b.x + self.y * b.y + self.z * b.z
    }

    /// `a × b`.
    #[inline(always)]
    pub fn cross(&self, b: &Self) -> Self {
        Self::new(
            self.y * b.z - self.z * b.y,
            self.z * b.x - self.x * b.z,
            self.x * b.y - self.y * b.x,
        )
    }

    /// Each component times `k`.
    #[inline(always)]
    pub fn scale(&self, k: F4) -> Self {
        Self::new(self.x * k, self.y * k, self.z * k)
    }

    /// Each component divided by `k`.
    #[inline(always)]
    pub fn div(&self, k: F4) -> Self {
        Self::new(self.x / k, self.y / k, self.z / k)
    }

    /// The sum over lanes and components of `x·0`: zero exactly when every value is
    /// finite (see [`F4::nan_if_not_finite`]).
    #[inline(always)]
    pub fn nan_if_not_finite(&self) -> f64 {
        (self.x * 0.0 + self.y * 0.0 + self.z * 0.0).nan_if_not_finite()
    }
}

impl Add for V3 {
    type Output = V3;
    #[inline(always)]
    fn add(self, b: V3) -> V3 {
        V3::new(self.x + b.x, self.y + b.y, self.z + b.z)
    }
}

impl Sub for V3 {
    type Output = V3;
    #[inline(always)]
    fn sub(self, b: V3) -> V3 {
        V3::new(self.x - b.x, self.y - b.y, self.z - b.z)
    }
}

/// A 3×3 matrix of lanes, by columns: four frames of a `Matrix3<f64>`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct M3 {
    /// The three columns.
    pub cols: [V3; 3],
}

impl M3 {
    /// Frames `first..first + 4` of `s` (the last frame repeated past the end).
    ///
    /// # Panics
    /// When `first` is not a frame of `s`.
    #[inline(always)]
    pub fn load(s: &[Matrix3<f64>], first: usize) -> Self {
        let b = block(s, first);
        let at = |l: usize| b[l];
        let col = |c: usize| {
            V3::new(
                F4::from_fn(|l| at(l)[(0, c)]),
                F4::from_fn(|l| at(l)[(1, c)]),
                F4::from_fn(|l| at(l)[(2, c)]),
            )
        };
        Self {
            cols: [col(0), col(1), col(2)],
        }
    }

    /// Writes the lanes to frames `first..` of `s`, as many as exist.
    #[inline(always)]
    pub fn store(&self, s: &mut [Matrix3<f64>], first: usize) {
        for (l, m) in s[first..].iter_mut().take(WIDTH).enumerate() {
            *m = Matrix3::from_columns(&[
                self.cols[0].lane(l),
                self.cols[1].lane(l),
                self.cols[2].lane(l),
            ]);
        }
    }

    /// Element `(r, c)`.
    #[inline(always)]
    pub fn at(&self, r: usize, c: usize) -> F4 {
        let col = &self.cols[c];
        match r {
            0 => col.x,
            1 => col.y,
            _ => col.z,
        }
    }

    /// `M v = v₀ c₀ + v₁ c₁ + v₂ c₂` row by row, `((m_r0 v₀ + m_r1 v₁) + m_r2 v₂)`
    /// (nalgebra's order for a fixed-size product).
    #[inline(always)]
    pub fn mul_vec(&self, v: &V3) -> V3 {
        let [c0, c1, c2] = &self.cols;
        V3::new(
            c0.x * v.x + c1.x * v.y + c2.x * v.z,
            c0.y * v.x + c1.y * v.y + c2.y * v.z,
            c0.z * v.x + c1.z * v.y + c2.z * v.z,
        )
    }

    /// `Mᵀ v`: the dot products of the columns with `v`.
    #[inline(always)]
    pub fn tr_mul_vec(&self, v: &V3) -> V3 {
        let [c0, c1, c2] = &self.cols;
        V3::new(c0.dot(v), c1.dot(v), c2.dot(v))
    }
}

/// Loads lane `l` of component `(r, c)` of frames `first..first + 4` of a series of any
/// fixed-size matrix (the last frame repeated past the end).
///
/// # Panics
/// When `first` is not a frame of `s`.
#[inline(always)]
pub fn load_component<const R: usize, const C: usize>(
    s: &[SMatrix<f64, R, C>],
    first: usize,
    r: usize,
    c: usize,
) -> F4 {
    assert!(first < s.len(), "frame {first} of {}", s.len());
    F4::from_fn(|l| s[frame_of(first, l, s.len())][(r, c)])
}

/// Defines `fn $name(args) -> ret { body }` so that the body is compiled twice, for the
/// target's baseline and for AVX, and the AVX copy runs when the processor has AVX
/// (detected at run time, cached by the standard library). No fused multiply-add is
/// enabled, so both copies round alike: the choice changes speed, not results.
///
/// The function may not be generic; its arguments are plain `name: Type` pairs.
///
/// ```
/// kid3d_rigid::avx_kernel! {
///     /// Sum of squares.
///     fn sum_sq(x: &[f64]) -> f64 {
///         x.iter().map(|v| v * v).sum()
///     }
/// }
/// assert_eq!(sum_sq(&[1.0, 2.0]), 5.0);
/// ```
#[macro_export]
macro_rules! avx_kernel {
    ($(#[$meta:meta])* $vis:vis fn $name:ident($($arg:ident : $ty:ty),* $(,)?) $(-> $ret:ty)? $body:block) => {
        $(#[$meta])*
        #[allow(clippy::too_many_arguments)]
        $vis fn $name($($arg: $ty),*) $(-> $ret)? {
            #[inline(always)]
            #[allow(clippy::too_many_arguments)]
            fn portable($($arg: $ty),*) $(-> $ret)? $body

            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx")]
            #[allow(clippy::too_many_arguments)]
            fn avx($($arg: $ty),*) $(-> $ret)? {
                portable($($arg),*)
            }

            #[cfg(target_arch = "x86_64")]
            if std::arch::is_x86_feature_detected!("avx") {
                // SAFETY: the processor has AVX (checked just above), the only requirement
                // of a function compiled with `target_feature(enable = "avx")`.
                #[allow(unsafe_code)]
                return unsafe { avx($($arg),*) };
            }
            portable($($arg),*)
        }
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lanes_round_as_scalars() {
        let a = F4([1.1, -2.3, 3.7, 1e-3]);
        let b = F4([0.3, 7.9, -0.2, 5.5]);
        let r = ((a * b - a / b) + 2.0 * a).sqrt();
        for l in 0..WIDTH {
            let (x, y) = (a.0[l], b.0[l]);
            let s = ((x * y - x / y) + 2.0 * x).sqrt();
            assert_eq!(r.0[l].to_bits(), s.to_bits(), "lane {l}");
        }
        assert_eq!(a.min(b).0, [0.3, -2.3, -0.2, 1e-3]);
        assert_eq!(a.nan_if_not_finite(), 0.0);
        assert!(
            F4([1.0, f64::INFINITY, 0.0, 0.0])
                .nan_if_not_finite()
                .is_nan()
        );
    }

    #[test]
    fn vectors_and_matrices_match_nalgebra() {
        let vs: Vec<Vector3<f64>> = (0..6)
            .map(|i| Vector3::new(0.3 * i as f64 - 1.0, 1.7 / (i + 1) as f64, 0.11 * i as f64))
            .collect();
        let ms: Vec<Matrix3<f64>> = (0..6)
            .map(|i| Matrix3::from_fn(|r, c| ((r * 3 + c + i) as f64 * 0.37).sin()))
            .collect();
        for first in [0, 4] {
            let (v, m) = (V3::load(&vs, first), M3::load(&ms, first));
            let w = V3::load(&vs, 1);
            for l in 0..WIDTH {
                let k = (first + l).min(5);
                assert_eq!(v.lane(l), vs[k]);
                assert_eq!(m.mul_vec(&v).lane(l), ms[k] * vs[k]);
                assert_eq!(m.tr_mul_vec(&v).lane(l), ms[k].transpose() * vs[k]);
                assert_eq!(v.cross(&w).lane(l), vs[k].cross(&vs[1 + l]));
                assert_eq!(v.dot(&w).0[l], vs[k].dot(&vs[1 + l]));
            }
            let mut out = vec![Matrix3::zeros(); 6];
            m.store(&mut out, first);
            assert_eq!(
                &out[first..(first + 4).min(6)],
                &ms[first..(first + 4).min(6)]
            );
        }
    }
}
