//! The [`Lanes`] trait and its portable implementation [`Arr4`].

use std::ops::{Add, Div, Mul, Neg, Sub};

/// Values a lane type holds (frames a kernel handles at a time).
pub const WIDTH: usize = 4;

/// Four `f64` lanes with lane-wise IEEE arithmetic, each operation correctly rounded as the
/// same operation on `f64` (no fused multiply-add), so that a kernel gives, lane by lane,
/// bitwise the result of the same expression on `f64`, whichever type runs it.
///
/// Values are made from a token ([`Lanes::Token`], the proof of the processor features the
/// operations need) or from other values; [`Lanes::token`] gives a value's token back.
pub trait Lanes:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
{
    /// The proof that the operations can run ([`Portable`] for [`Arr4`], [`crate::Avx`]
    /// for [`crate::Ymm`]).
    type Token: Copy;
    /// Lane-wise comparison results.
    type Mask: Copy;
    /// The token of the lanes (a value exists only where its token does).
    fn token(self) -> Self::Token;
    /// All lanes `x`.
    fn splat(t: Self::Token, x: f64) -> Self;
    /// The lanes of an array.
    fn from_array(t: Self::Token, a: [f64; WIDTH]) -> Self;
    /// The lanes as an array.
    fn to_array(self) -> [f64; WIDTH];
    /// `s[i..i + 4]`.
    ///
    /// # Panics
    /// When `s` has fewer than `i + 4` values.
    fn load(t: Self::Token, s: &[f64], i: usize) -> Self;
    /// `√x` in each lane.
    fn sqrt(self) -> Self;
    /// `|x|` in each lane.
    fn abs(self) -> Self;
    /// `⌊x⌋` in each lane.
    fn floor(self) -> Self;
    /// `self < other` in each lane (false when unordered).
    fn lt(self, other: Self) -> Self::Mask;
    /// `if mask { a } else { b }` in each lane.
    fn select(mask: Self::Mask, a: Self, b: Self) -> Self;
    /// `a && b` in each lane.
    fn and(a: Self::Mask, b: Self::Mask) -> Self::Mask;
    /// Whether every lane of `mask` is set.
    fn all(mask: Self::Mask) -> bool;
    /// The lanes of `mask`.
    fn mask_array(mask: Self::Mask) -> [bool; WIDTH];
    /// Four 3-vectors stored side by side (`x₀ y₀ z₀ x₁ … z₃`) as the lanes of their `x`,
    /// `y` and `z`.
    fn load_xyz(t: Self::Token, s: &[f64; 3 * WIDTH]) -> [Self; 3];
    /// The inverse of [`Lanes::load_xyz`].
    fn store_xyz(v: [Self; 3], out: &mut [f64; 3 * WIDTH]);
    /// The 4×4 transpose: lane `j` of vector `i` becomes lane `i` of vector `j`.
    fn transpose4(v: [Self; WIDTH]) -> [Self; WIDTH];

    /// Lanes `first..` of `out`, as many as exist.
    #[inline(always)]
    fn store(self, out: &mut [f64], first: usize) {
        if let Some(block) = out.get_mut(first..first + WIDTH) {
            let block: &mut [f64; WIDTH] = block.try_into().expect("four lanes");
            *block = self.to_array();
        } else {
            let a = self.to_array();
            for (o, x) in out[first..].iter_mut().zip(a) {
                *o = x;
            }
        }
    }

    /// Lane `l` is `f(l)`.
    #[inline(always)]
    fn from_fn(t: Self::Token, mut f: impl FnMut(usize) -> f64) -> Self {
        Self::from_array(t, [f(0), f(1), f(2), f(3)])
    }

    /// `0` when every lane is finite, NaN otherwise (`Σ x·0`; cheap to accumulate).
    #[inline(always)]
    fn nan_if_not_finite(self) -> f64 {
        let a = (self * 0.0).to_array();
        (a[0] + a[1]) + (a[2] + a[3])
    }
}

/// The token of [`Arr4`]: plain arithmetic needs no proof, so anyone can make it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Portable;

/// Four lanes as a plain array: the portable [`Lanes`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C, align(32))]
pub struct Arr4(pub [f64; WIDTH]);

macro_rules! arr4_op {
    ($trait:ident, $method:ident, $op:tt) => {
        impl $trait for Arr4 {
            type Output = Arr4;
            #[inline(always)]
            fn $method(self, rhs: Arr4) -> Arr4 {
                let (a, b) = (self.0, rhs.0);
                Arr4([a[0] $op b[0], a[1] $op b[1], a[2] $op b[2], a[3] $op b[3]])
            }
        }
        impl $trait<f64> for Arr4 {
            type Output = Arr4;
            #[inline(always)]
            fn $method(self, rhs: f64) -> Arr4 {
                let a = self.0;
                Arr4([a[0] $op rhs, a[1] $op rhs, a[2] $op rhs, a[3] $op rhs])
            }
        }
    };
}
arr4_op!(Add, add, +);
arr4_op!(Sub, sub, -);
arr4_op!(Mul, mul, *);
arr4_op!(Div, div, /);

impl Neg for Arr4 {
    type Output = Arr4;
    #[inline(always)]
    fn neg(self) -> Arr4 {
        let a = self.0;
        Arr4([-a[0], -a[1], -a[2], -a[3]])
    }
}

impl Lanes for Arr4 {
    type Token = Portable;
    type Mask = [bool; WIDTH];
    #[inline(always)]
    fn token(self) -> Portable {
        Portable
    }
    #[inline(always)]
    fn splat(_: Portable, x: f64) -> Self {
        Self([x; WIDTH])
    }
    #[inline(always)]
    fn from_array(_: Portable, a: [f64; WIDTH]) -> Self {
        Self(a)
    }
    #[inline(always)]
    fn to_array(self) -> [f64; WIDTH] {
        self.0
    }
    #[inline(always)]
    fn load(_: Portable, s: &[f64], i: usize) -> Self {
        Self(s[i..i + WIDTH].try_into().expect("four lanes"))
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        let a = self.0;
        Self([a[0].sqrt(), a[1].sqrt(), a[2].sqrt(), a[3].sqrt()])
    }
    #[inline(always)]
    fn abs(self) -> Self {
        let a = self.0;
        Self([a[0].abs(), a[1].abs(), a[2].abs(), a[3].abs()])
    }
    #[inline(always)]
    fn floor(self) -> Self {
        let a = self.0;
        Self([a[0].floor(), a[1].floor(), a[2].floor(), a[3].floor()])
    }
    #[inline(always)]
    fn lt(self, other: Self) -> [bool; WIDTH] {
        let (a, b) = (self.0, other.0);
        [a[0] < b[0], a[1] < b[1], a[2] < b[2], a[3] < b[3]]
    }
    #[inline(always)]
    fn select(mask: [bool; WIDTH], a: Self, b: Self) -> Self {
        let pick = |l: usize| if mask[l] { a.0[l] } else { b.0[l] };
        Self([pick(0), pick(1), pick(2), pick(3)])
    }
    #[inline(always)]
    fn and(a: [bool; WIDTH], b: [bool; WIDTH]) -> [bool; WIDTH] {
        [a[0] & b[0], a[1] & b[1], a[2] & b[2], a[3] & b[3]]
    }
    #[inline(always)]
    fn all(mask: [bool; WIDTH]) -> bool {
        (mask[0] & mask[1]) & (mask[2] & mask[3])
    }
    #[inline(always)]
    fn mask_array(mask: [bool; WIDTH]) -> [bool; WIDTH] {
        mask
    }
    #[inline(always)]
    fn load_xyz(_: Portable, s: &[f64; 3 * WIDTH]) -> [Self; 3] {
        [
            Self([s[0], s[3], s[6], s[9]]),
            Self([s[1], s[4], s[7], s[10]]),
            Self([s[2], s[5], s[8], s[11]]),
        ]
    }
    #[inline(always)]
    fn store_xyz(v: [Self; 3], out: &mut [f64; 3 * WIDTH]) {
        for l in 0..WIDTH {
            out[3 * l] = v[0].0[l];
            out[3 * l + 1] = v[1].0[l];
            out[3 * l + 2] = v[2].0[l];
        }
    }
    #[inline(always)]
    fn transpose4(v: [Self; WIDTH]) -> [Self; WIDTH] {
        let [a, b, c, d] = [v[0].0, v[1].0, v[2].0, v[3].0];
        [
            Self([a[0], b[0], c[0], d[0]]),
            Self([a[1], b[1], c[1], d[1]]),
            Self([a[2], b[2], c[2], d[2]]),
            Self([a[3], b[3], c[3], d[3]]),
        ]
    }
}
