//! Four frames at a time: the lane types of the kinematics kernels, which run the same
//! per-frame arithmetic on four consecutive frames side by side, and [`lane_kernel!`], which
//! compiles a kernel for AVX-512 and for AVX (256-bit operations either way) and for the
//! baseline target and picks one at run time.
//!
//! A kernel is generic over [`Lanes`], four `f64` in one value with lane-wise IEEE
//! operations (`+ − × ÷ √`, comparisons, selects; never a fused multiply-add). Two types
//! implement it: [`Arr4`], plain arrays the compiler vectorises as it can, and, on x86-64,
//! `Ymm`, one AVX register, whose operations are the AVX instructions. Both round exactly
//! as `f64` arithmetic, so a kernel gives, lane by lane, bitwise the result of the same
//! expression on `f64`, whichever type runs: the choice changes speed, not results.
//!
//! Kernels must not call lane operations from closures or through generic helpers that
//! are not `#[inline(always)]` (`array::map`, iterator adapters): those are compiled
//! without AVX, and the instructions inside them become calls.
//!
//! [`V3`] and [`M3`] are 3-vectors and 3×3 matrices of lanes, loaded from and stored to
//! series of nalgebra types four frames at a time; a last, partial block repeats the last
//! frame in its spare lanes on loading and stores only the frames that exist.

use std::ops::{Add, Div, Mul, Neg, Sub};

use nalgebra::{Matrix3, Matrix3x4, Vector3};

/// Frames a kernel handles at a time.
pub(crate) const WIDTH: usize = 4;

/// Four `f64` lanes with lane-wise IEEE arithmetic (see the module docs).
pub(crate) trait Lanes:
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
    /// Lane-wise comparison results.
    type Mask: Copy;
    /// All lanes `x`.
    fn splat(x: f64) -> Self;
    /// The lanes of an array.
    fn from_array(a: [f64; WIDTH]) -> Self;
    /// The lanes as an array.
    fn to_array(self) -> [f64; WIDTH];
    /// `s[i..i + 4]`.
    ///
    /// # Panics
    /// When `s` has fewer than `i + 4` values.
    fn load(s: &[f64], i: usize) -> Self;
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
    fn load_xyz(s: &[f64; 3 * WIDTH]) -> [Self; 3];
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
    fn from_fn(mut f: impl FnMut(usize) -> f64) -> Self {
        Self::from_array([f(0), f(1), f(2), f(3)])
    }

    /// `0` when every lane is finite, NaN otherwise (`Σ x·0`; cheap to accumulate).
    #[inline(always)]
    fn nan_if_not_finite(self) -> f64 {
        let a = (self * 0.0).to_array();
        (a[0] + a[1]) + (a[2] + a[3])
    }
}

/// Four lanes as a plain array: the portable [`Lanes`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C, align(32))]
pub(crate) struct Arr4(pub [f64; WIDTH]);

macro_rules! arr4_op {
    ($trait:ident, $method:ident, $op:tt) => {
        impl $trait for Arr4 {
            type Output = Arr4;
            #[inline(always)]
            fn $method(self, rhs: Arr4) -> Arr4 {
                Arr4(std::array::from_fn(|l| self.0[l] $op rhs.0[l]))
            }
        }
        impl $trait<f64> for Arr4 {
            type Output = Arr4;
            #[inline(always)]
            fn $method(self, rhs: f64) -> Arr4 {
                Arr4(std::array::from_fn(|l| self.0[l] $op rhs))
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
        Arr4(self.0.map(|x| -x))
    }
}

impl Lanes for Arr4 {
    type Mask = [bool; WIDTH];
    #[inline(always)]
    fn splat(x: f64) -> Self {
        Self([x; WIDTH])
    }
    #[inline(always)]
    fn from_array(a: [f64; WIDTH]) -> Self {
        Self(a)
    }
    #[inline(always)]
    fn to_array(self) -> [f64; WIDTH] {
        self.0
    }
    #[inline(always)]
    fn load(s: &[f64], i: usize) -> Self {
        Self(s[i..i + WIDTH].try_into().expect("four lanes"))
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        Self(self.0.map(f64::sqrt))
    }
    #[inline(always)]
    fn abs(self) -> Self {
        Self(self.0.map(f64::abs))
    }
    #[inline(always)]
    fn floor(self) -> Self {
        Self(self.0.map(f64::floor))
    }
    #[inline(always)]
    fn lt(self, other: Self) -> [bool; WIDTH] {
        std::array::from_fn(|l| self.0[l] < other.0[l])
    }
    #[inline(always)]
    fn select(mask: [bool; WIDTH], a: Self, b: Self) -> Self {
        Self(std::array::from_fn(
            |l| if mask[l] { a.0[l] } else { b.0[l] },
        ))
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
    fn load_xyz(s: &[f64; 3 * WIDTH]) -> [Self; 3] {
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
        let [a, b, c, d] = v.map(|x| x.0);
        [
            Self([a[0], b[0], c[0], d[0]]),
            Self([a[1], b[1], c[1], d[1]]),
            Self([a[2], b[2], c[2], d[2]]),
            Self([a[3], b[3], c[3], d[3]]),
        ]
    }
}

#[cfg(target_arch = "x86_64")]
pub(crate) use avx::Ymm;

/// The AVX [`Lanes`].
///
/// Invariant: a `Ymm` is only ever made and used inside the AVX or AVX-512 copy of a
/// [`lane_kernel!`] kernel, which runs only after the processor was found to have AVX
/// (AVX-512F implies it); every operation below relies on it (and checks it in debug
/// builds where a value is made).
#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code)]
mod avx {
    use std::arch::x86_64::*;
    use std::ops::{Add, Div, Mul, Neg, Sub};

    use super::{Lanes, WIDTH};

    /// Four lanes in one AVX register.
    #[derive(Clone, Copy, Debug)]
    pub(crate) struct Ymm(__m256d);

    #[inline(always)]
    fn debug_check() {
        debug_assert!(std::arch::is_x86_feature_detected!("avx"));
    }

    macro_rules! ymm_op {
        ($trait:ident, $method:ident, $intrinsic:ident) => {
            impl $trait for Ymm {
                type Output = Ymm;
                #[inline(always)]
                fn $method(self, rhs: Ymm) -> Ymm {
                    // SAFETY: the processor has AVX (the type's invariant)
                    Ymm(unsafe { $intrinsic(self.0, rhs.0) })
                }
            }
            impl $trait<f64> for Ymm {
                type Output = Ymm;
                #[inline(always)]
                fn $method(self, rhs: f64) -> Ymm {
                    self.$method(Ymm::splat(rhs))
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
            // SAFETY: the processor has AVX (the type's invariant)
            Ymm(unsafe { _mm256_xor_pd(self.0, _mm256_set1_pd(-0.0)) })
        }
    }

    impl Lanes for Ymm {
        type Mask = __m256d;
        #[inline(always)]
        fn splat(x: f64) -> Self {
            debug_check();
            // SAFETY: the processor has AVX (the type's invariant)
            Ymm(unsafe { _mm256_set1_pd(x) })
        }
        #[inline(always)]
        fn from_array(a: [f64; WIDTH]) -> Self {
            debug_check();
            // SAFETY: AVX (the type's invariant); the array holds the four values read
            Ymm(unsafe { _mm256_loadu_pd(a.as_ptr()) })
        }
        #[inline(always)]
        fn to_array(self) -> [f64; WIDTH] {
            let mut a = [0.0; WIDTH];
            // SAFETY: AVX (the type's invariant); the array has room for the four values
            unsafe { _mm256_storeu_pd(a.as_mut_ptr(), self.0) };
            a
        }
        #[inline(always)]
        fn load(s: &[f64], i: usize) -> Self {
            let block = &s[i..i + WIDTH];
            debug_check();
            // SAFETY: AVX (the type's invariant); `block` holds the four values read
            Ymm(unsafe { _mm256_loadu_pd(block.as_ptr()) })
        }
        #[inline(always)]
        fn sqrt(self) -> Self {
            // SAFETY: the processor has AVX (the type's invariant)
            Ymm(unsafe { _mm256_sqrt_pd(self.0) })
        }
        #[inline(always)]
        fn abs(self) -> Self {
            // SAFETY: the processor has AVX (the type's invariant)
            Ymm(unsafe { _mm256_andnot_pd(_mm256_set1_pd(-0.0), self.0) })
        }
        #[inline(always)]
        fn floor(self) -> Self {
            // SAFETY: the processor has AVX (the type's invariant)
            Ymm(unsafe { _mm256_round_pd::<{ _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC }>(self.0) })
        }
        #[inline(always)]
        fn lt(self, other: Self) -> __m256d {
            // SAFETY: the processor has AVX (the type's invariant)
            unsafe { _mm256_cmp_pd::<_CMP_LT_OQ>(self.0, other.0) }
        }
        #[inline(always)]
        fn select(mask: __m256d, a: Self, b: Self) -> Self {
            // SAFETY: the processor has AVX (the type's invariant)
            Ymm(unsafe { _mm256_blendv_pd(b.0, a.0, mask) })
        }
        #[inline(always)]
        fn and(a: __m256d, b: __m256d) -> __m256d {
            // SAFETY: the processor has AVX (the type's invariant)
            unsafe { _mm256_and_pd(a, b) }
        }
        #[inline(always)]
        fn all(mask: __m256d) -> bool {
            // SAFETY: the processor has AVX (the type's invariant)
            unsafe { _mm256_movemask_pd(mask) == 0b1111 }
        }
        #[inline(always)]
        fn mask_array(mask: __m256d) -> [bool; WIDTH] {
            // SAFETY: the processor has AVX (the type's invariant)
            let bits = unsafe { _mm256_movemask_pd(mask) };
            std::array::from_fn(|l| bits & (1 << l) != 0)
        }
        /// Three loads and six shuffles: `[x₀ y₀ x₂ y₂]`, `[z₀ x₁ z₂ x₃]`, `[y₁ z₁ y₃ z₃]`
        /// by blends and a swap of halves, then pairs of those.
        #[inline(always)]
        fn load_xyz(s: &[f64; 3 * WIDTH]) -> [Self; 3] {
            debug_check();
            // SAFETY: AVX (the type's invariant); `s` holds the twelve values read
            unsafe {
                let p = s.as_ptr();
                let (a, b, c) = (
                    _mm256_loadu_pd(p),
                    _mm256_loadu_pd(p.add(4)),
                    _mm256_loadu_pd(p.add(8)),
                );
                let m1 = _mm256_blend_pd::<0b1100>(a, b);
                let m2 = _mm256_permute2f128_pd::<0x21>(a, c);
                let m3 = _mm256_blend_pd::<0b1100>(b, c);
                [
                    Ymm(_mm256_shuffle_pd::<0b1010>(m1, m2)),
                    Ymm(_mm256_shuffle_pd::<0b0101>(m1, m3)),
                    Ymm(_mm256_shuffle_pd::<0b1010>(m2, m3)),
                ]
            }
        }
        /// The shuffles of [`Lanes::load_xyz`] undone, then three stores.
        #[inline(always)]
        fn store_xyz(v: [Self; 3], out: &mut [f64; 3 * WIDTH]) {
            let [x, y, z] = v;
            // SAFETY: AVX (the type's invariant); `out` has room for the twelve values
            unsafe {
                let m1 = _mm256_shuffle_pd::<0b0000>(x.0, y.0);
                let m2 = _mm256_shuffle_pd::<0b1010>(z.0, x.0);
                let m3 = _mm256_shuffle_pd::<0b1111>(y.0, z.0);
                let p = out.as_mut_ptr();
                _mm256_storeu_pd(p, _mm256_permute2f128_pd::<0x20>(m1, m2));
                _mm256_storeu_pd(p.add(4), _mm256_blend_pd::<0b1100>(m3, m1));
                _mm256_storeu_pd(p.add(8), _mm256_permute2f128_pd::<0x31>(m2, m3));
            }
        }
        /// Pairs interleaved within halves, then halves exchanged (eight shuffles).
        #[inline(always)]
        fn transpose4(v: [Self; WIDTH]) -> [Self; WIDTH] {
            let [a, b, c, d] = v;
            // SAFETY: the processor has AVX (the type's invariant)
            unsafe {
                let (t0, t1) = (_mm256_unpacklo_pd(a.0, b.0), _mm256_unpackhi_pd(a.0, b.0));
                let (t2, t3) = (_mm256_unpacklo_pd(c.0, d.0), _mm256_unpackhi_pd(c.0, d.0));
                [
                    Ymm(_mm256_permute2f128_pd::<0x20>(t0, t2)),
                    Ymm(_mm256_permute2f128_pd::<0x20>(t1, t3)),
                    Ymm(_mm256_permute2f128_pd::<0x31>(t0, t2)),
                    Ymm(_mm256_permute2f128_pd::<0x31>(t1, t3)),
                ]
            }
        }
    }
}

/// References to frames `first..first + 4` of `s`, the last frame repeated past the end
/// (one bounds check for a full block).
///
/// # Panics
/// When `first` is not a frame of `s`.
#[inline(always)]
pub(crate) fn block<T>(s: &[T], first: usize) -> [&T; WIDTH] {
    match s.get(first..first + WIDTH) {
        Some(b) => [&b[0], &b[1], &b[2], &b[3]],
        None => {
            let n = s.len();
            assert!(first < n, "frame {first} of {n}");
            std::array::from_fn(|l| &s[(first + l).min(n - 1)])
        }
    }
}

/// How a series of `n` frames splits for the kernels that read frames `i − 2 ..= i + 2`
/// (central `gradient` and `gradient(gradient)`): blocks of four frames from frame 2 up to
/// the returned end (every frame of a block with two neighbours on each side), and the
/// frames left over at both ends, to be done one by one with the one-sided formulas.
pub(crate) fn interior_blocks(n: usize) -> (usize, impl Iterator<Item = usize>) {
    let end = if n >= 4 {
        2 + (n - 4) / WIDTH * WIDTH
    } else {
        2
    };
    (end, (0..2.min(n)).chain(end.min(n)..n))
}

/// Frames ahead of the block being computed whose lines the kernels ask the cache for
/// ([`prefetch_ahead`]): at 100,000 frames the series stream from memory, and the passes
/// read several series at once, more streams than the hardware prefetchers follow in
/// time (VE's recursion at 100,000 frames: 55 → 42 ns a frame with it). 16 to 64 frames
/// serve the recursion alike; over the whole pipeline 16–32 do best (HM 310 → 294 ns a
/// frame from 64 to 32), farther prefetches evicting lines still in use.
pub(crate) const PREFETCH_AHEAD: usize = 32;

/// Asks the cache for the lines of frames `i + PREFETCH_AHEAD ..` (four frames) of `s`, a
/// series the caller will read there soon ([`prefetch_block`]).
#[inline(always)]
pub(crate) fn prefetch_ahead<T>(s: &[T], i: usize) {
    prefetch_block(s, i.saturating_add(PREFETCH_AHEAD));
}

/// The bytes, counted from the start of a series of `len` values of `size` bytes, that
/// [`prefetch_block`] asks the cache for: those of frames `first..first + 4`, or none when
/// the block is not all in the series (a block past the end, or overflowing `usize`).
#[inline(always)]
fn prefetch_span(len: usize, first: usize, size: usize) -> Option<std::ops::Range<usize>> {
    (first.saturating_add(WIDTH) <= len).then(|| first * size..(first + WIDTH) * size)
}

/// Asks the cache for the lines of frames `first..first + 4` of `s` (a hint: no effect on
/// results; frames past the end are ignored), one every 64 bytes of [`prefetch_span`].
#[inline(always)]
pub(crate) fn prefetch_block<T>(s: &[T], first: usize) {
    #[cfg(target_arch = "x86_64")]
    if let Some(span) = prefetch_span(s.len(), first, std::mem::size_of::<T>()) {
        let p = s.as_ptr().cast::<i8>();
        for at in span.step_by(64) {
            // SAFETY: `p + at` lies inside `s` (`prefetch_span` is within the series, tested
            // by `prefetches_stay_inside_the_series`); a prefetch reads nothing into the
            // program and cannot fault
            #[allow(unsafe_code)]
            unsafe {
                std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>(p.add(at));
            }
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (s, first);
}

/// A 3-vector of lanes: four frames of a `Vector3<f64>`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct V3<L> {
    pub x: L,
    pub y: L,
    pub z: L,
}

/// Frames `first..first + 4` of a series of 3×4 matrices in lanes, component `k` the
/// column-major index `3c + r` of element `(r, c)` (the last frame repeated past the end):
/// for a whole block, each frame's three rows of four values loaded and transposed.
#[inline(always)]
pub(crate) fn load_m34<L: Lanes>(s: &[Matrix3x4<f64>], first: usize) -> [L; 12] {
    let mut out = [L::splat(0.0); 12];
    match s.get(first..first + WIDTH) {
        Some(b) => {
            let flat: &[f64] = bytemuck::cast_slice(b);
            for q in 0..3 {
                let rows = [
                    L::load(flat, 4 * q),
                    L::load(flat, 12 + 4 * q),
                    L::load(flat, 24 + 4 * q),
                    L::load(flat, 36 + 4 * q),
                ];
                let [c0, c1, c2, c3] = L::transpose4(rows);
                out[4 * q..4 * q + 4].copy_from_slice(&[c0, c1, c2, c3]);
            }
        }
        None => {
            let b = block(s, first);
            for (k, o) in out.iter_mut().enumerate() {
                *o = L::from_array([b[0][k], b[1][k], b[2][k], b[3][k]]);
            }
        }
    }
    out
}

/// Writes lanes as [`load_m34`] gives them to frames `first..` of `s`, as many as exist.
#[inline(always)]
pub(crate) fn store_m34<L: Lanes>(v: &[L; 12], s: &mut [Matrix3x4<f64>], first: usize) {
    match s.get_mut(first..first + WIDTH) {
        Some(b) => {
            let flat: &mut [f64] = bytemuck::cast_slice_mut(b);
            for q in 0..3 {
                let rows = L::transpose4([v[4 * q], v[4 * q + 1], v[4 * q + 2], v[4 * q + 3]]);
                for (f, r) in rows.into_iter().enumerate() {
                    r.store(flat, 12 * f + 4 * q);
                }
            }
        }
        None => {
            let mut a = [[0.0; WIDTH]; 12];
            for (ak, vk) in a.iter_mut().zip(v) {
                *ak = vk.to_array();
            }
            for (l, m) in s[first..].iter_mut().take(WIDTH).enumerate() {
                for (k, x) in m.iter_mut().enumerate() {
                    *x = a[k][l];
                }
            }
        }
    }
}

impl<L: Lanes> V3<L> {
    #[inline(always)]
    pub fn new(x: L, y: L, z: L) -> Self {
        Self { x, y, z }
    }

    /// Every lane `v`.
    #[inline(always)]
    pub fn splat(v: &Vector3<f64>) -> Self {
        Self::new(L::splat(v.x), L::splat(v.y), L::splat(v.z))
    }

    /// The vectors `part(b[l])` of a block (see [`block`]) in lanes.
    #[inline(always)]
    pub fn of_block<T>(b: [&T; WIDTH], part: impl Fn(&T) -> &Vector3<f64>) -> Self {
        let v = [part(b[0]), part(b[1]), part(b[2]), part(b[3])];
        Self::new(
            L::from_array([v[0].x, v[1].x, v[2].x, v[3].x]),
            L::from_array([v[0].y, v[1].y, v[2].y, v[3].y]),
            L::from_array([v[0].z, v[1].z, v[2].z, v[3].z]),
        )
    }

    /// Frames `first..first + 4` of `s` (the last frame repeated past the end).
    #[inline(always)]
    pub fn load(s: &[Vector3<f64>], first: usize) -> Self {
        match s.get(first..first + WIDTH) {
            Some(b) => {
                let flat: &[f64; 3 * WIDTH] = bytemuck::cast_slice(b).try_into().expect("12");
                let [x, y, z] = L::load_xyz(flat);
                Self::new(x, y, z)
            }
            None => Self::of_block(block(s, first), |v| v),
        }
    }

    /// Frames `i..i + 4` of three component series.
    #[inline(always)]
    pub fn load_columns(c: &[&[f64]; 3], i: usize) -> Self {
        Self::new(L::load(c[0], i), L::load(c[1], i), L::load(c[2], i))
    }

    /// The central first and second differences at the middle one of five consecutive
    /// values `x₋₂ … x₊₂` (`gradient` and `gradient(gradient)` inside a series, `k = f/2`):
    /// `(x₊₁ − x₋₁) k` and `((x₊₂ − x₀) k − (x₀ − x₋₂) k) k`.
    #[inline(always)]
    pub fn central_differences(x: [&Self; 5], k: L) -> (Self, Self) {
        let [m2, m1, x0, p1, p2] = x;
        let d1 = (*p1 - *m1).scale(k);
        let d2 = ((*p2 - *x0).scale(k) - (*x0 - *m2).scale(k)).scale(k);
        (d1, d2)
    }

    /// [`V3::central_differences`] of three component series at frames `i..i + 4`
    /// (`h2 = f/2`).
    #[inline(always)]
    pub fn differences(c: &[&[f64]; 3], i: usize, h2: f64) -> (Self, Self) {
        let x = [
            Self::load_columns(c, i - 2),
            Self::load_columns(c, i - 1),
            Self::load_columns(c, i),
            Self::load_columns(c, i + 1),
            Self::load_columns(c, i + 2),
        ];
        Self::central_differences([&x[0], &x[1], &x[2], &x[3], &x[4]], L::splat(h2))
    }

    /// [`V3::central_differences`] of a series of vectors at frames `i..i + 4`.
    #[inline(always)]
    pub fn differences_of(s: &[Vector3<f64>], i: usize, h2: f64) -> (Self, Self) {
        let x = [
            Self::load(s, i - 2),
            Self::load(s, i - 1),
            Self::load(s, i),
            Self::load(s, i + 1),
            Self::load(s, i + 2),
        ];
        Self::central_differences([&x[0], &x[1], &x[2], &x[3], &x[4]], L::splat(h2))
    }

    /// Writes the lanes to frames `first..` of three component series.
    #[inline(always)]
    pub fn store_columns(&self, c: &mut [&mut [f64]; 3], first: usize) {
        self.x.store(c[0], first);
        self.y.store(c[1], first);
        self.z.store(c[2], first);
    }

    /// Writes the lanes to frames `first..` of `s`, as many as exist.
    #[inline(always)]
    pub fn store(&self, s: &mut [Vector3<f64>], first: usize) {
        if let Some(b) = s.get_mut(first..first + WIDTH) {
            let flat: &mut [f64; 3 * WIDTH] = bytemuck::cast_slice_mut(b).try_into().expect("12");
            L::store_xyz([self.x, self.y, self.z], flat);
        } else {
            let (x, y, z) = (self.x.to_array(), self.y.to_array(), self.z.to_array());
            for (l, v) in s[first..].iter_mut().take(WIDTH).enumerate() {
                *v = Vector3::new(x[l], y[l], z[l]);
            }
        }
    }

    /// `((aₓbₓ + a_y b_y) + a_z b_z)` (nalgebra's order for 3-vectors).
    #[inline(always)]
    pub fn dot(&self, b: &Self) -> L {
        self.x * b.x + self.y * b.y + self.z * b.z
    }

    /// `a·a`.
    #[inline(always)]
    pub fn norm_squared(&self) -> L {
        self.dot(self)
    }

    /// `a × b` (nalgebra's formula).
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
    pub fn scale(&self, k: L) -> Self {
        Self::new(self.x * k, self.y * k, self.z * k)
    }

    /// Each component divided by `k`.
    #[inline(always)]
    pub fn div(&self, k: L) -> Self {
        Self::new(self.x / k, self.y / k, self.z / k)
    }

    /// `0` when every value is finite, NaN otherwise.
    #[inline(always)]
    pub fn nan_if_not_finite(&self) -> f64 {
        (self.x * 0.0 + self.y * 0.0 + self.z * 0.0).nan_if_not_finite()
    }
}

impl<L: Lanes> Add for V3<L> {
    type Output = Self;
    #[inline(always)]
    fn add(self, b: Self) -> Self {
        Self::new(self.x + b.x, self.y + b.y, self.z + b.z)
    }
}

impl<L: Lanes> Sub for V3<L> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, b: Self) -> Self {
        Self::new(self.x - b.x, self.y - b.y, self.z - b.z)
    }
}

/// A 3×3 matrix of lanes, by columns: four frames of a `Matrix3<f64>`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct M3<L> {
    pub cols: [V3<L>; 3],
}

impl<L: Lanes> M3<L> {
    /// Frames `first..first + 4` of `s` (the last frame repeated past the end): for a whole
    /// block, elements 0–3 and 4–7 of each frame (column-major) by 4×4 transposes, the
    /// ninth gathered.
    #[inline(always)]
    pub fn load(s: &[Matrix3<f64>], first: usize) -> Self {
        if let Some(b) = s.get(first..first + WIDTH) {
            let flat: &[f64] = bytemuck::cast_slice(b);
            let [e0, e1, e2, e3] = L::transpose4([
                L::load(flat, 0),
                L::load(flat, 9),
                L::load(flat, 18),
                L::load(flat, 27),
            ]);
            let [e4, e5, e6, e7] = L::transpose4([
                L::load(flat, 4),
                L::load(flat, 13),
                L::load(flat, 22),
                L::load(flat, 31),
            ]);
            let e8 = L::from_array([flat[8], flat[17], flat[26], flat[35]]);
            return Self {
                cols: [
                    V3::new(e0, e1, e2),
                    V3::new(e3, e4, e5),
                    V3::new(e6, e7, e8),
                ],
            };
        }
        let b = block(s, first);
        let [b0, b1, b2, b3] = b;
        macro_rules! at {
            ($r:expr, $c:expr) => {
                L::from_array([b0[($r, $c)], b1[($r, $c)], b2[($r, $c)], b3[($r, $c)]])
            };
        }
        Self {
            cols: [
                V3::new(at!(0, 0), at!(1, 0), at!(2, 0)),
                V3::new(at!(0, 1), at!(1, 1), at!(2, 1)),
                V3::new(at!(0, 2), at!(1, 2), at!(2, 2)),
            ],
        }
    }

    /// Writes the lanes to frames `first..` of `s`, as many as exist (a whole block by the
    /// transposes of [`M3::load`]).
    #[inline(always)]
    pub fn store(&self, s: &mut [Matrix3<f64>], first: usize) {
        if let Some(b) = s.get_mut(first..first + WIDTH) {
            let flat: &mut [f64] = bytemuck::cast_slice_mut(b);
            let [c0, c1, c2] = &self.cols;
            let low = L::transpose4([c0.x, c0.y, c0.z, c1.x]);
            let high = L::transpose4([c1.y, c1.z, c2.x, c2.y]);
            let last = c2.z.to_array();
            for f in 0..WIDTH {
                low[f].store(flat, 9 * f);
                high[f].store(flat, 9 * f + 4);
                flat[9 * f + 8] = last[f];
            }
            return;
        }
        let mut a = [[[0.0; WIDTH]; 3]; 3];
        for (a, c) in a.iter_mut().zip(&self.cols) {
            *a = [c.x.to_array(), c.y.to_array(), c.z.to_array()];
        }
        for (l, m) in s[first..].iter_mut().take(WIDTH).enumerate() {
            *m = Matrix3::new(
                a[0][0][l], a[1][0][l], a[2][0][l], //
                a[0][1][l], a[1][1][l], a[2][1][l], //
                a[0][2][l], a[1][2][l], a[2][2][l],
            );
        }
    }

    /// Element `(r, c)`.
    #[inline(always)]
    pub fn at(&self, r: usize, c: usize) -> L {
        let col = &self.cols[c];
        match r {
            0 => col.x,
            1 => col.y,
            _ => col.z,
        }
    }

    /// `M v`, row by row `((m_r0 v₀ + m_r1 v₁) + m_r2 v₂)` (nalgebra's order).
    #[inline(always)]
    pub fn mul_vec(&self, v: &V3<L>) -> V3<L> {
        let [c0, c1, c2] = &self.cols;
        V3::new(
            c0.x * v.x + c1.x * v.y + c2.x * v.z,
            c0.y * v.x + c1.y * v.y + c2.y * v.z,
            c0.z * v.x + c1.z * v.y + c2.z * v.z,
        )
    }

    /// `M B`, column `j` the product `M b_j` ([`M3::mul_vec`]; nalgebra's order).
    #[inline(always)]
    pub fn mul(&self, b: &Self) -> Self {
        Self {
            cols: [
                self.mul_vec(&b.cols[0]),
                self.mul_vec(&b.cols[1]),
                self.mul_vec(&b.cols[2]),
            ],
        }
    }

    /// `Mᵀ v`: the dot products of the columns with `v`.
    #[inline(always)]
    pub fn tr_mul_vec(&self, v: &V3<L>) -> V3<L> {
        let [c0, c1, c2] = &self.cols;
        V3::new(c0.dot(v), c1.dot(v), c2.dot(v))
    }
}

/// The copies of a kernel a test may pick ([`with_level`]): the best one the processor
/// runs, the AVX copy, or the portable one.
#[cfg(test)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Level {
    /// The AVX-512 copy where the processor has AVX-512F and AVX-512VL, else as `Avx`.
    Best,
    /// The AVX copy where the processor has AVX, else the portable one.
    Avx,
    /// The portable copy.
    Portable,
}

/// Tests: every [`Level`], to run a kernel test with each copy.
#[cfg(test)]
pub(crate) const LEVELS: [Level; 3] = [Level::Best, Level::Avx, Level::Portable];

#[cfg(test)]
thread_local! {
    /// Tests: the copy of every kernel run on this thread.
    static LEVEL: std::cell::Cell<Level> = const { std::cell::Cell::new(Level::Best) };
    /// Tests: the copy the last kernel run on this thread was (`"avx512"`, `"avx"`,
    /// `"portable"`).
    pub(crate) static LAST_COPY: std::cell::Cell<&'static str> = const { std::cell::Cell::new("") };
}

/// Whether the AVX-512 copy of a kernel may run (always, except in tests run through
/// [`with_level`]).
#[inline(always)]
pub(crate) fn avx512_allowed() -> bool {
    #[cfg(test)]
    if LEVEL.with(std::cell::Cell::get) != Level::Best {
        return false;
    }
    true
}

/// Whether the AVX copy of a kernel may run (always, except in tests run through
/// [`with_level`]).
#[inline(always)]
pub(crate) fn avx_allowed() -> bool {
    #[cfg(test)]
    if LEVEL.with(std::cell::Cell::get) == Level::Portable {
        return false;
    }
    true
}

/// Whether the processor has AVX-512F and AVX-512VL (detected at run time, cached by the
/// standard library).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
pub(crate) fn has_avx512() -> bool {
    std::arch::is_x86_feature_detected!("avx512f")
        && std::arch::is_x86_feature_detected!("avx512vl")
}

/// Tests: runs `f` with the copies of the kernels that `level` picks.
#[cfg(test)]
pub(crate) fn with_level<T>(level: Level, f: impl FnOnce() -> T) -> T {
    LEVEL.with(|p| p.set(level));
    let out = f();
    LEVEL.with(|p| p.set(Level::Best));
    out
}

/// Defines `fn $name(args) -> ret` from a body generic over `L: Lanes`: the body is
/// compiled with `L = Ymm` twice, for AVX-512 (F and VL: the same 256-bit operations, with
/// 32 vector registers instead of 16, so that fewer values are spilled to the stack) and
/// for AVX, and with `L = Arr4` for the baseline target; the best copy the processor runs
/// is picked at run time (detected, cached by the standard library). The results are the
/// same either way (module docs). The function's arguments are plain `name: Type` pairs.
macro_rules! lane_kernel {
    ($(#[$meta:meta])* $vis:vis fn $name:ident<$l:ident>($($arg:ident : $ty:ty),* $(,)?) $(-> $ret:ty)? $body:block) => {
        $(#[$meta])*
        #[allow(clippy::too_many_arguments)]
        $vis fn $name($($arg: $ty),*) $(-> $ret)? {
            #[inline(always)]
            #[allow(clippy::too_many_arguments)]
            fn generic<$l: $crate::lanes::Lanes>($($arg: $ty),*) $(-> $ret)? $body

            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx512f,avx512vl")]
            #[allow(clippy::too_many_arguments)]
            fn avx512($($arg: $ty),*) $(-> $ret)? {
                generic::<$crate::lanes::Ymm>($($arg),*)
            }

            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx")]
            #[allow(clippy::too_many_arguments)]
            fn avx($($arg: $ty),*) $(-> $ret)? {
                generic::<$crate::lanes::Ymm>($($arg),*)
            }

            #[cfg(target_arch = "x86_64")]
            if $crate::lanes::avx512_allowed() && $crate::lanes::has_avx512() {
                // SAFETY: the processor has AVX-512F and AVX-512VL (checked just above),
                // the requirement of a function compiled with these target features, which
                // imply AVX, the requirement of `Ymm`.
                #[cfg(test)]
                $crate::lanes::LAST_COPY.with(|c| c.set("avx512"));
                #[allow(unsafe_code)]
                return unsafe { avx512($($arg),*) };
            }
            #[cfg(target_arch = "x86_64")]
            if $crate::lanes::avx_allowed() && std::arch::is_x86_feature_detected!("avx") {
                // SAFETY: the processor has AVX (checked just above), the requirement of a
                // function compiled with `target_feature(enable = "avx")` and of `Ymm`.
                #[cfg(test)]
                $crate::lanes::LAST_COPY.with(|c| c.set("avx"));
                #[allow(unsafe_code)]
                return unsafe { avx($($arg),*) };
            }
            #[cfg(test)]
            $crate::lanes::LAST_COPY.with(|c| c.set("portable"));
            generic::<$crate::lanes::Arr4>($($arg),*)
        }
    };
}
pub(crate) use lane_kernel;

#[cfg(test)]
mod tests {
    use super::*;

    lane_kernel! {
        /// An expression of every operation, in lanes.
        fn expression<L>(a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
            let (a, b) = (L::from_array(a), L::from_array(b));
            let r = ((a * b - a / b) + a * 2.0).abs().sqrt() - (-b);
            L::select(a.lt(b), r, L::select(b.lt(a), b, a)).to_array()
        }
    }

    lane_kernel! {
        /// The lane type the dispatch picked.
        fn picked<L>() -> &'static str {
            std::any::type_name::<L>()
        }
    }

    #[test]
    fn the_portable_switch_picks_the_portable_lanes() {
        assert!(with_level(Level::Portable, picked).ends_with("Arr4"));
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx") {
            assert!(picked().ends_with("Ymm"));
            assert!(with_level(Level::Avx, picked).ends_with("Ymm"));
        }
    }

    #[test]
    fn prefetches_stay_inside_the_series() {
        // the bytes asked for are exactly those of a whole block inside the series, and none
        // for a block that is not all there (past the end, or an index overflowing usize)
        for size in [8, 24, 72, 96] {
            for len in [0, 1, 3, 4, 5, 69, 70] {
                for first in [0, 1, 3, 62, 65, 66, 67, 70, usize::MAX - 3, usize::MAX] {
                    let span = prefetch_span(len, first, size);
                    if first <= len.saturating_sub(WIDTH) && len >= WIDTH {
                        assert_eq!(span, Some(first * size..(first + WIDTH) * size));
                        let span = span.unwrap();
                        assert!(span.end <= len * size, "{len} {first} {size}");
                    } else {
                        assert_eq!(span, None, "{len} {first} {size}");
                    }
                }
            }
        }
        // and the prefetches themselves accept any index, the results untouched
        let s = vec![Matrix3::<f64>::identity(); 70];
        for first in [0, 3, 62, 66, 67, 70, usize::MAX - 1] {
            prefetch_block(&s, first);
        }
        prefetch_ahead(&s, usize::MAX);
        assert!(s.iter().all(|m| *m == Matrix3::identity()));
    }

    #[test]
    #[cfg(target_arch = "x86_64")]
    fn the_levels_pick_the_copies() {
        let copy = |level| {
            with_level(level, || {
                expression([1.0; 4], [2.0; 4]);
                LAST_COPY.with(std::cell::Cell::get)
            })
        };
        assert_eq!(copy(Level::Portable), "portable");
        let avx = std::arch::is_x86_feature_detected!("avx");
        assert_eq!(copy(Level::Avx), if avx { "avx" } else { "portable" });
        assert_eq!(
            copy(Level::Best),
            if has_avx512() {
                "avx512"
            } else if avx {
                "avx"
            } else {
                "portable"
            }
        );
    }

    fn scalar(x: f64, y: f64) -> f64 {
        let r = ((x * y - x / y) + x * 2.0).abs().sqrt() - (-y);
        if x < y {
            r
        } else if y < x {
            y
        } else {
            x
        }
    }

    #[test]
    fn lanes_round_as_scalars() {
        let a = [1.1, -2.3, 3.7, 1e-3];
        let b = [0.3, 7.9, -0.2, 5.5];
        let dispatched = expression(a, b);
        assert_eq!(with_level(Level::Portable, || expression(a, b)), dispatched);
        let portable = {
            let (a, b) = (Arr4(a), Arr4(b));
            let r = ((a * b - a / b) + a * 2.0).abs().sqrt() - (-b);
            Arr4::select(a.lt(b), r, Arr4::select(b.lt(a), b, a)).0
        };
        for l in 0..WIDTH {
            let s = scalar(a[l], b[l]);
            assert_eq!(dispatched[l].to_bits(), s.to_bits(), "lane {l}");
            assert_eq!(portable[l].to_bits(), s.to_bits(), "lane {l}");
        }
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
            let (v, m) = (V3::<Arr4>::load(&vs, first), M3::<Arr4>::load(&ms, first));
            let w = V3::<Arr4>::load(&vs, 1);
            let (mut pv, mut cr) = (vec![Vector3::zeros(); 6], vec![Vector3::zeros(); 6]);
            m.mul_vec(&v).store(&mut pv, first);
            v.cross(&w).store(&mut cr, first);
            for l in 0..WIDTH.min(6 - first) {
                let k = first + l;
                assert_eq!(pv[k], ms[k] * vs[k]);
                assert_eq!(cr[k], vs[k].cross(&vs[1 + l]));
                assert_eq!(m.tr_mul_vec(&v).x.0[l], (ms[k].transpose() * vs[k]).x);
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

    lane_kernel! {
        /// `V3::load` of every block of `s` stored into a copy (frames in their lanes,
        /// through the shuffles of `load_xyz` / `store_xyz` for whole blocks), and each
        /// frame's lanes back as arrays.
        fn load_store_vectors<L>(s: &[Vector3<f64>], out: &mut [Vector3<f64>]) -> Vec<[[f64; WIDTH]; 3]> {
            let mut lanes = Vec::new();
            for first in (0..s.len()).step_by(WIDTH) {
                let v = V3::<L>::load(s, first);
                v.store(out, first);
                lanes.push([v.x.to_array(), v.y.to_array(), v.z.to_array()]);
            }
            lanes
        }
    }

    #[test]
    fn vectors_load_and_store_by_shuffles_as_by_frames() {
        for level in crate::lanes::LEVELS {
            with_level(level, || {
                for n in 1..=13 {
                    let s: Vec<Vector3<f64>> = (0..n)
                        .map(|i| Vector3::new(i as f64, 100.0 + i as f64, -(i as f64) - 0.5))
                        .collect();
                    let mut out = vec![Vector3::repeat(f64::NAN); n];
                    let lanes = load_store_vectors(&s, &mut out);
                    assert_eq!(out, s, "n {n}, {level:?}");
                    for (b, [x, y, z]) in lanes.iter().enumerate() {
                        for (lane, got) in x.iter().zip(y).zip(z).enumerate() {
                            // a partial block repeats its last frame
                            let k = (b * WIDTH + lane).min(n - 1);
                            assert_eq!(got, ((&s[k].x, &s[k].y), &s[k].z));
                        }
                    }
                }
            });
        }
    }

    lane_kernel! {
        /// `load_m34` of every block of `s` stored into a copy by `store_m34`, and each
        /// block's lanes back as arrays.
        fn load_store_matrices<L>(s: &[Matrix3x4<f64>], out: &mut [Matrix3x4<f64>]) -> Vec<[[f64; WIDTH]; 12]> {
            let mut lanes = Vec::new();
            for first in (0..s.len()).step_by(WIDTH) {
                let m = load_m34::<L>(s, first);
                store_m34(&m, out, first);
                let mut a = [[0.0; WIDTH]; 12];
                for (ak, mk) in a.iter_mut().zip(&m) {
                    *ak = mk.to_array();
                }
                lanes.push(a);
            }
            lanes
        }
    }

    #[test]
    fn matrices_load_and_store_by_transposes_as_by_frames() {
        for level in crate::lanes::LEVELS {
            with_level(level, || {
                for n in 1..=13 {
                    let s: Vec<Matrix3x4<f64>> = (0..n)
                        .map(|i| Matrix3x4::from_fn(|r, c| (100 * i + 10 * r + c) as f64))
                        .collect();
                    let mut out = vec![Matrix3x4::repeat(f64::NAN); n];
                    let lanes = load_store_matrices(&s, &mut out);
                    assert_eq!(out, s, "n {n}, {level:?}");
                    for (b, a) in lanes.iter().enumerate() {
                        for (k, lane_values) in a.iter().enumerate() {
                            for (lane, x) in lane_values.iter().enumerate() {
                                // column-major component k; a partial block repeats its
                                // last frame
                                let f = (b * WIDTH + lane).min(n - 1);
                                assert_eq!(*x, s[f][k], "n {n}, block {b}, component {k}");
                            }
                        }
                    }
                }
            });
        }
    }

    lane_kernel! {
        /// `M3::load` of every block of `s` stored into a copy by `M3::store`, and each
        /// block's lanes back as arrays (column-major elements).
        fn load_store_rotations<L>(s: &[Matrix3<f64>], out: &mut [Matrix3<f64>]) -> Vec<[[f64; WIDTH]; 9]> {
            let mut lanes = Vec::new();
            for first in (0..s.len()).step_by(WIDTH) {
                let m = M3::<L>::load(s, first);
                m.store(out, first);
                let mut a = [[0.0; WIDTH]; 9];
                for (c, col) in m.cols.iter().enumerate() {
                    a[3 * c] = col.x.to_array();
                    a[3 * c + 1] = col.y.to_array();
                    a[3 * c + 2] = col.z.to_array();
                }
                lanes.push(a);
            }
            lanes
        }
    }

    #[test]
    fn rotations_load_and_store_by_transposes_as_by_frames() {
        for level in crate::lanes::LEVELS {
            with_level(level, || {
                for n in 1..=13 {
                    let s: Vec<Matrix3<f64>> = (0..n)
                        .map(|i| Matrix3::from_fn(|r, c| (100 * i + 10 * r + c) as f64))
                        .collect();
                    let mut out = vec![Matrix3::repeat(f64::NAN); n];
                    let lanes = load_store_rotations(&s, &mut out);
                    assert_eq!(out, s, "n {n}, {level:?}");
                    for (b, a) in lanes.iter().enumerate() {
                        for (k, lane_values) in a.iter().enumerate() {
                            for (lane, x) in lane_values.iter().enumerate() {
                                let f = (b * WIDTH + lane).min(n - 1);
                                assert_eq!(*x, s[f][k], "n {n}, block {b}, element {k}");
                            }
                        }
                    }
                }
            });
        }
    }
}
