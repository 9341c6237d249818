//! Four frames at a time, on the lanes of [`kid3d_simd`]: [`V3`] and [`M3`], 3-vectors and
//! 3×3 matrices of lanes loaded from and stored to series of nalgebra types four frames at
//! a time (a last, partial block repeats the last frame in its spare lanes on loading and
//! stores only the frames that exist), and the block helpers the kernels share.
//!
//! Kernels are written once on `L: Lanes` and defined by [`kid3d_simd::kernel!`], which
//! compiles them for AVX-512, for AVX and portably and runs the copy the
//! [`crate::Options::level`] picks. Values of lanes are made from the kernel's token `t`
//! (`L::splat(t, t, x)`, `V3::load(t, t, s, i)`) or from other values.
//!
//! Kernels must not call lane operations from closures or through generic helpers that
//! are not `#[inline(always)]` (`array::map`, iterator adapters): those are compiled
//! without AVX, and the instructions inside them become calls.

use std::ops::{Add, Sub};

use nalgebra::{Matrix3, Matrix3x4, Vector3};

pub(crate) use kid3d_simd::{Lanes, Prefetch, WIDTH};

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

/// Asks the cache for the lines of frames `first..first + 4` of `s` (a hint: no effect on
/// results; frames past the end are ignored).
#[inline(always)]
pub(crate) fn prefetch_block<T>(s: &[T], first: usize) {
    Prefetch::series(s, first, WIDTH);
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
pub(crate) fn load_m34<L: Lanes>(t: L::Token, s: &[Matrix3x4<f64>], first: usize) -> [L; 12] {
    let mut out = [L::splat(t, 0.0); 12];
    match s.get(first..first + WIDTH) {
        Some(b) => {
            let flat: &[f64] = bytemuck::cast_slice(b);
            for q in 0..3 {
                let rows = [
                    L::load(t, flat, 4 * q),
                    L::load(t, flat, 12 + 4 * q),
                    L::load(t, flat, 24 + 4 * q),
                    L::load(t, flat, 36 + 4 * q),
                ];
                let [c0, c1, c2, c3] = L::transpose4(rows);
                out[4 * q..4 * q + 4].copy_from_slice(&[c0, c1, c2, c3]);
            }
        }
        None => {
            let b = block(s, first);
            for (k, o) in out.iter_mut().enumerate() {
                *o = L::from_array(t, [b[0][k], b[1][k], b[2][k], b[3][k]]);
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
    pub fn splat(t: L::Token, v: &Vector3<f64>) -> Self {
        Self::new(L::splat(t, v.x), L::splat(t, v.y), L::splat(t, v.z))
    }

    /// The vectors `part(b[l])` of a block (see [`block`]) in lanes.
    #[inline(always)]
    pub fn of_block<T>(t: L::Token, b: [&T; WIDTH], part: impl Fn(&T) -> &Vector3<f64>) -> Self {
        let v = [part(b[0]), part(b[1]), part(b[2]), part(b[3])];
        Self::new(
            L::from_array(t, [v[0].x, v[1].x, v[2].x, v[3].x]),
            L::from_array(t, [v[0].y, v[1].y, v[2].y, v[3].y]),
            L::from_array(t, [v[0].z, v[1].z, v[2].z, v[3].z]),
        )
    }

    /// Frames `first..first + 4` of `s` (the last frame repeated past the end).
    #[inline(always)]
    pub fn load(t: L::Token, s: &[Vector3<f64>], first: usize) -> Self {
        match s.get(first..first + WIDTH) {
            Some(b) => {
                let flat: &[f64; 3 * WIDTH] = bytemuck::cast_slice(b).try_into().expect("12");
                let [x, y, z] = L::load_xyz(t, flat);
                Self::new(x, y, z)
            }
            None => Self::of_block(t, block(s, first), |v| v),
        }
    }

    /// Frames `i..i + 4` of three component series.
    #[inline(always)]
    pub fn load_columns(t: L::Token, c: &[&[f64]; 3], i: usize) -> Self {
        Self::new(
            L::load(t, c[0], i),
            L::load(t, c[1], i),
            L::load(t, c[2], i),
        )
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
    pub fn differences(t: L::Token, c: &[&[f64]; 3], i: usize, h2: f64) -> (Self, Self) {
        let x = [
            Self::load_columns(t, c, i - 2),
            Self::load_columns(t, c, i - 1),
            Self::load_columns(t, c, i),
            Self::load_columns(t, c, i + 1),
            Self::load_columns(t, c, i + 2),
        ];
        Self::central_differences([&x[0], &x[1], &x[2], &x[3], &x[4]], L::splat(t, h2))
    }

    /// [`V3::central_differences`] of a series of vectors at frames `i..i + 4`.
    #[inline(always)]
    pub fn differences_of(t: L::Token, s: &[Vector3<f64>], i: usize, h2: f64) -> (Self, Self) {
        let x = [
            Self::load(t, s, i - 2),
            Self::load(t, s, i - 1),
            Self::load(t, s, i),
            Self::load(t, s, i + 1),
            Self::load(t, s, i + 2),
        ];
        Self::central_differences([&x[0], &x[1], &x[2], &x[3], &x[4]], L::splat(t, h2))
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
    pub fn load(t: L::Token, s: &[Matrix3<f64>], first: usize) -> Self {
        if let Some(b) = s.get(first..first + WIDTH) {
            let flat: &[f64] = bytemuck::cast_slice(b);
            let [e0, e1, e2, e3] = L::transpose4([
                L::load(t, flat, 0),
                L::load(t, flat, 9),
                L::load(t, flat, 18),
                L::load(t, flat, 27),
            ]);
            let [e4, e5, e6, e7] = L::transpose4([
                L::load(t, flat, 4),
                L::load(t, flat, 13),
                L::load(t, flat, 22),
                L::load(t, flat, 31),
            ]);
            let e8 = L::from_array(t, [flat[8], flat[17], flat[26], flat[35]]);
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
                L::from_array(t, [b0[($r, $c)], b1[($r, $c)], b2[($r, $c)], b3[($r, $c)]])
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

#[cfg(test)]
mod tests {
    use super::*;
    use kid3d_simd::{Arr4, Level, Portable, kernel};

    #[test]
    fn vectors_and_matrices_match_nalgebra() {
        let t = Portable;
        let vs: Vec<Vector3<f64>> = (0..6)
            .map(|i| Vector3::new(0.3 * i as f64 - 1.0, 1.7 / (i + 1) as f64, 0.11 * i as f64))
            .collect();
        let ms: Vec<Matrix3<f64>> = (0..6)
            .map(|i| Matrix3::from_fn(|r, c| ((r * 3 + c + i) as f64 * 0.37).sin()))
            .collect();
        for first in [0, 4] {
            let (v, m) = (
                V3::<Arr4>::load(t, &vs, first),
                M3::<Arr4>::load(t, &ms, first),
            );
            let w = V3::<Arr4>::load(t, &vs, 1);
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

    kernel! {
        /// `V3::load` of every block of `s` stored into a copy (frames in their lanes,
        /// through the shuffles of `load_xyz` / `store_xyz` for whole blocks), and each
        /// frame's lanes back as arrays.
        fn load_store_vectors<L>(t; s: &[Vector3<f64>], out: &mut [Vector3<f64>]) -> Vec<[[f64; WIDTH]; 3]> {
            let mut lanes = Vec::new();
            for first in (0..s.len()).step_by(WIDTH) {
                let v = V3::<L>::load(t, s, first);
                v.store(out, first);
                lanes.push([v.x.to_array(), v.y.to_array(), v.z.to_array()]);
            }
            lanes
        }
    }

    #[test]
    fn vectors_load_and_store_by_shuffles_as_by_frames() {
        for level in Level::ALL {
            {
                for n in 1..=13 {
                    let s: Vec<Vector3<f64>> = (0..n)
                        .map(|i| Vector3::new(i as f64, 100.0 + i as f64, -(i as f64) - 0.5))
                        .collect();
                    let mut out = vec![Vector3::repeat(f64::NAN); n];
                    let lanes = load_store_vectors(level, &s, &mut out);
                    assert_eq!(out, s, "n {n}, {level:?}");
                    for (b, [x, y, z]) in lanes.iter().enumerate() {
                        for (lane, got) in x.iter().zip(y).zip(z).enumerate() {
                            // a partial block repeats its last frame
                            let k = (b * WIDTH + lane).min(n - 1);
                            assert_eq!(got, ((&s[k].x, &s[k].y), &s[k].z));
                        }
                    }
                }
            }
        }
    }

    kernel! {
        /// `load_m34` of every block of `s` stored into a copy by `store_m34`, and each
        /// block's lanes back as arrays.
        fn load_store_matrices<L>(t; s: &[Matrix3x4<f64>], out: &mut [Matrix3x4<f64>]) -> Vec<[[f64; WIDTH]; 12]> {
            let mut lanes = Vec::new();
            for first in (0..s.len()).step_by(WIDTH) {
                let m = load_m34::<L>(t, s, first);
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
        for level in Level::ALL {
            {
                for n in 1..=13 {
                    let s: Vec<Matrix3x4<f64>> = (0..n)
                        .map(|i| Matrix3x4::from_fn(|r, c| (100 * i + 10 * r + c) as f64))
                        .collect();
                    let mut out = vec![Matrix3x4::repeat(f64::NAN); n];
                    let lanes = load_store_matrices(level, &s, &mut out);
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
            }
        }
    }

    kernel! {
        /// `M3::load` of every block of `s` stored into a copy by `M3::store`, and each
        /// block's lanes back as arrays (column-major elements).
        fn load_store_rotations<L>(t; s: &[Matrix3<f64>], out: &mut [Matrix3<f64>]) -> Vec<[[f64; WIDTH]; 9]> {
            let mut lanes = Vec::new();
            for first in (0..s.len()).step_by(WIDTH) {
                let m = M3::<L>::load(t, s, first);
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
        for level in Level::ALL {
            {
                for n in 1..=13 {
                    let s: Vec<Matrix3<f64>> = (0..n)
                        .map(|i| Matrix3::from_fn(|r, c| (100 * i + 10 * r + c) as f64))
                        .collect();
                    let mut out = vec![Matrix3::repeat(f64::NAN); n];
                    let lanes = load_store_rotations(level, &s, &mut out);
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
            }
        }
    }
}
