//! The AVX lanes [`Ymm`], the tokens that prove the features ([`Avx`], [`Avx512`]) and the
//! trampolines into the copies compiled for them ([`Avx::run`], [`Avx512::run`]).
//!
//! The invariant every `unsafe` block below relies on: **a `Ymm` or a `YmmMask` exists only
//! on a processor that has AVX**. It holds because their field is private and every way
//! to make one starts from an [`Avx`] token, or from other `Ymm`/`YmmMask` values; an
//! `Avx` token is made only after `is_x86_feature_detected!("avx")` (or by the caller of
//! the `unsafe` [`Avx::new_unchecked`], who promises it). Neither type implements
//! `Default`, `Zeroable` or any other way to conjure a value.

#![allow(unsafe_code)]

use std::arch::x86_64::*;
use std::ops::{Add, Div, Mul, Neg, Sub};

use crate::{Kernel, Lanes, WIDTH};

/// Proof that the processor has AVX (and the operating system saves its registers).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Avx {
    _private: (),
}

impl Avx {
    /// The token, if the processor has AVX (detected at run time, cached by the standard
    /// library).
    #[inline(always)]
    pub fn try_new() -> Option<Self> {
        std::arch::is_x86_feature_detected!("avx").then_some(Self { _private: () })
    }

    /// The token without detection.
    ///
    /// # Safety
    /// The processor must have AVX.
    #[inline(always)]
    pub unsafe fn new_unchecked() -> Self {
        Self { _private: () }
    }

    /// Runs `kernel` with [`Ymm`] lanes in a copy compiled with AVX.
    #[inline(always)]
    pub fn run<K: Kernel>(self, kernel: K) -> K::Output {
        #[target_feature(enable = "avx")]
        fn avx<K: Kernel>(t: Avx, kernel: K) -> K::Output {
            kernel.run::<Ymm>(t)
        }
        // SAFETY: `self` proves that the processor has AVX, the one requirement of a
        // function compiled with `target_feature(enable = "avx")`.
        unsafe { avx(self, kernel) }
    }
}

/// Proof that the processor has AVX-512F and AVX-512VL (and AVX).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Avx512 {
    _private: (),
}

impl Avx512 {
    /// The token, if the processor has AVX-512F, AVX-512VL and AVX (detected at run time,
    /// cached by the standard library).
    #[inline(always)]
    pub fn try_new() -> Option<Self> {
        (std::arch::is_x86_feature_detected!("avx512f")
            && std::arch::is_x86_feature_detected!("avx512vl")
            && std::arch::is_x86_feature_detected!("avx"))
        .then_some(Self { _private: () })
    }

    /// The token without detection.
    ///
    /// # Safety
    /// The processor must have AVX-512F, AVX-512VL and AVX.
    #[inline(always)]
    pub unsafe fn new_unchecked() -> Self {
        Self { _private: () }
    }

    /// The AVX token the AVX-512 one implies.
    #[inline(always)]
    pub fn avx(self) -> Avx {
        Avx { _private: () }
    }

    /// Runs `kernel` with [`Ymm`] lanes (256-bit operations) in a copy compiled with
    /// AVX-512F and AVX-512VL: the same instructions as [`Avx::run`]'s, with 32 vector
    /// registers instead of 16, so that fewer values are spilled to the stack.
    #[inline(always)]
    pub fn run<K: Kernel>(self, kernel: K) -> K::Output {
        #[target_feature(enable = "avx,avx512f,avx512vl")]
        fn avx512<K: Kernel>(t: Avx, kernel: K) -> K::Output {
            kernel.run::<Ymm>(t)
        }
        // SAFETY: `self` proves that the processor has AVX, AVX-512F and AVX-512VL, the
        // requirement of a function compiled with these target features.
        unsafe { avx512(self.avx(), kernel) }
    }
}

/// Four lanes in one AVX register (see the module docs for its invariant).
#[derive(Clone, Copy, Debug)]
pub struct Ymm(__m256d);

/// The lanes of an AVX comparison: all bits set where true (the module's invariant).
#[derive(Clone, Copy, Debug)]
pub struct YmmMask(__m256d);

/// An AVX intrinsic on values that prove AVX.
macro_rules! avx {
    ($e:expr) => {
        // SAFETY: the processor has AVX: the operands (or the token) of the enclosing
        // operation exist (the module's invariant), and the intrinsic reads or writes no
        // memory but its operands.
        unsafe { $e }
    };
}

macro_rules! ymm_op {
    ($trait:ident, $method:ident, $intrinsic:ident) => {
        impl $trait for Ymm {
            type Output = Ymm;
            #[inline(always)]
            fn $method(self, rhs: Ymm) -> Ymm {
                Ymm(avx!($intrinsic(self.0, rhs.0)))
            }
        }
        impl $trait<f64> for Ymm {
            type Output = Ymm;
            #[inline(always)]
            fn $method(self, rhs: f64) -> Ymm {
                self.$method(Ymm::splat(self.token(), rhs))
            }
        }
    };
}
ymm_op!(Add, add, _mm256_add_pd);
ymm_op!(Sub, sub, _mm256_sub_pd);
ymm_op!(Mul, mul, _mm256_mul_pd);
ymm_op!(Div, div, _mm256_div_pd);

impl Neg for Ymm {
    type Output = Ymm;
    #[inline(always)]
    fn neg(self) -> Ymm {
        Ymm(avx!(_mm256_xor_pd(self.0, _mm256_set1_pd(-0.0))))
    }
}

impl Lanes for Ymm {
    type Token = Avx;
    type Mask = YmmMask;
    #[inline(always)]
    fn token(self) -> Avx {
        Avx { _private: () }
    }
    #[inline(always)]
    fn splat(_: Avx, x: f64) -> Self {
        Ymm(avx!(_mm256_set1_pd(x)))
    }
    #[inline(always)]
    fn from_array(_: Avx, a: [f64; WIDTH]) -> Self {
        Ymm(bytemuck::cast(a))
    }
    #[inline(always)]
    fn to_array(self) -> [f64; WIDTH] {
        bytemuck::cast(self.0)
    }
    #[inline(always)]
    fn load(t: Avx, s: &[f64], i: usize) -> Self {
        let block: [f64; WIDTH] = s[i..i + WIDTH].try_into().expect("four lanes");
        Self::from_array(t, block)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        Ymm(avx!(_mm256_sqrt_pd(self.0)))
    }
    #[inline(always)]
    fn abs(self) -> Self {
        Ymm(avx!(_mm256_andnot_pd(_mm256_set1_pd(-0.0), self.0)))
    }
    #[inline(always)]
    fn floor(self) -> Self {
        Ymm(avx!(_mm256_round_pd::<
            { _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC },
        >(self.0)))
    }
    #[inline(always)]
    fn lt(self, other: Self) -> YmmMask {
        YmmMask(avx!(_mm256_cmp_pd::<_CMP_LT_OQ>(self.0, other.0)))
    }
    #[inline(always)]
    fn select(mask: YmmMask, a: Self, b: Self) -> Self {
        Ymm(avx!(_mm256_blendv_pd(b.0, a.0, mask.0)))
    }
    #[inline(always)]
    fn and(a: YmmMask, b: YmmMask) -> YmmMask {
        YmmMask(avx!(_mm256_and_pd(a.0, b.0)))
    }
    #[inline(always)]
    fn all(mask: YmmMask) -> bool {
        avx!(_mm256_movemask_pd(mask.0)) == 0b1111
    }
    #[inline(always)]
    fn mask_array(mask: YmmMask) -> [bool; WIDTH] {
        let bits = avx!(_mm256_movemask_pd(mask.0));
        [bits & 1 != 0, bits & 2 != 0, bits & 4 != 0, bits & 8 != 0]
    }
    /// Three loads and six shuffles: `[x₀ y₀ x₂ y₂]`, `[z₀ x₁ z₂ x₃]`, `[y₁ z₁ y₃ z₃]`
    /// by blends and a swap of halves, then pairs of those.
    #[inline(always)]
    fn load_xyz(t: Avx, s: &[f64; 3 * WIDTH]) -> [Self; 3] {
        let (a, b, c) = (
            Self::load(t, s, 0).0,
            Self::load(t, s, 4).0,
            Self::load(t, s, 8).0,
        );
        avx!({
            let m1 = _mm256_blend_pd::<0b1100>(a, b);
            let m2 = _mm256_permute2f128_pd::<0x21>(a, c);
            let m3 = _mm256_blend_pd::<0b1100>(b, c);
            [
                Ymm(_mm256_shuffle_pd::<0b1010>(m1, m2)),
                Ymm(_mm256_shuffle_pd::<0b0101>(m1, m3)),
                Ymm(_mm256_shuffle_pd::<0b1010>(m2, m3)),
            ]
        })
    }
    /// The shuffles of [`Lanes::load_xyz`] undone, then three stores.
    #[inline(always)]
    fn store_xyz(v: [Self; 3], out: &mut [f64; 3 * WIDTH]) {
        let [x, y, z] = v;
        let (a, b, c) = avx!({
            let m1 = _mm256_shuffle_pd::<0b0000>(x.0, y.0);
            let m2 = _mm256_shuffle_pd::<0b1010>(z.0, x.0);
            let m3 = _mm256_shuffle_pd::<0b1111>(y.0, z.0);
            (
                Ymm(_mm256_permute2f128_pd::<0x20>(m1, m2)),
                Ymm(_mm256_blend_pd::<0b1100>(m3, m1)),
                Ymm(_mm256_permute2f128_pd::<0x31>(m2, m3)),
            )
        });
        a.store(out, 0);
        b.store(out, 4);
        c.store(out, 8);
    }
    /// Pairs interleaved within halves, then halves exchanged (eight shuffles).
    #[inline(always)]
    fn transpose4(v: [Self; WIDTH]) -> [Self; WIDTH] {
        let [a, b, c, d] = v;
        avx!({
            let (t0, t1) = (_mm256_unpacklo_pd(a.0, b.0), _mm256_unpackhi_pd(a.0, b.0));
            let (t2, t3) = (_mm256_unpacklo_pd(c.0, d.0), _mm256_unpackhi_pd(c.0, d.0));
            [
                Ymm(_mm256_permute2f128_pd::<0x20>(t0, t2)),
                Ymm(_mm256_permute2f128_pd::<0x20>(t1, t3)),
                Ymm(_mm256_permute2f128_pd::<0x31>(t0, t2)),
                Ymm(_mm256_permute2f128_pd::<0x31>(t1, t3)),
            ]
        })
    }
}
