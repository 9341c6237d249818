//! The quaternion series of WQ in one pass, four frames at a time: Shepperd's quaternion of
//! each rotation matrix, its sign made continuous from frame to frame
//! ([`r2q_series_into`]), and the components of `q⁻¹` ([`qinv`]) as series.
//!
//! Per frame (`R = [rᵢⱼ]`, terms `M = [tr R, r₁₁, r₂₂, r₃₃]`, `k` the index of the
//! largest, the first one on ties):
//!
//! ```text
//! p = |√(1 + 2 M_k − tr R)|            (Compat::Correct)
//! p = √|1 + 2 M⁰_k − tr R|             (Compat::Toolbox2016, M⁰ the terms of frame 0)
//! k = 0: q̃ = [p, (r₃₂ − r₂₃)/p, (r₁₃ − r₃₁)/p, (r₂₁ − r₁₂)/p] / 2
//! k = 1: q̃ = [(r₃₂ − r₂₃)/p, p, (r₂₁ + r₁₂)/p, (r₁₃ + r₃₁)/p] / 2
//! k = 2: q̃ = [(r₁₃ − r₃₁)/p, (r₂₁ + r₁₂)/p, p, (r₃₂ + r₂₃)/p] / 2
//! k = 3: q̃ = [(r₂₁ − r₁₂)/p, (r₁₃ + r₃₁)/p, (r₃₂ + r₂₃)/p, p] / 2
//! q̂ = q̃ / ‖q̃‖,   qᵢ = −q̂ᵢ when qᵢ₋₁ · q̂ᵢ < 0 (i > 0), q̂ᵢ otherwise
//! q⁻¹ = [q₀, −q₁, −q₂, −q₃] / ‖q‖²
//! ```
//!
//! with nalgebra's orders of summation: `tr R = ((0 + r₁₁) + r₂₂) + r₃₃`, and for
//! 4-vectors `a·b = (a₀b₀ + a₂b₂) + (a₁b₁ + a₃b₃)`, `‖a‖² = 0 + a·a`, `a/‖a‖` component by
//! component. The lanes perform these IEEE operations in this order, so the results are
//! bitwise those of [`r2q_series_into`] followed by the component copy and [`qinv`].

use kid3d_rigid::Compat;
use kid3d_rigid::quaternion::Quat;
#[cfg(doc)]
use kid3d_rigid::quaternion::{qinv, r2q_series_into};
use nalgebra::{Matrix3, Vector4};

use crate::lanes::{Lanes, M3, WIDTH};
use kid3d_simd::kernel;

/// The four components `[s, x, y, z]` of a quaternion, each in lanes.
type Components<L> = [L; 4];

/// `a·b` of 4-vectors in nalgebra's order, `(a₀b₀ + a₂b₂) + (a₁b₁ + a₃b₃)`.
#[inline(always)]
fn dot4<L: Lanes>(a: &Components<L>, b: &Components<L>) -> L {
    (a[0] * b[0] + a[2] * b[2]) + (a[1] * b[1] + a[3] * b[3])
}

/// Shepperd's unit quaternion (module docs, before the sign test) of the four rotations of
/// `m`, with `m0` the terms `[tr R, r₁₁, r₂₂, r₃₃]` of frame 0 under Toolbox2016.
///
/// The lanes may take different branches: the argmax carries, by selects, the branch `k`,
/// the pivot term (`M_k`, or `M⁰_k` with `m0`) and the three numerators of the components
/// other than the pivot, in the order of the components (slots `a, b, c`, table below), so
/// three divisions by `p` serve every branch; the components are then placed by selects
/// on `k ≥ 1`, `k ≥ 2`, `k = 3`:
///
/// ```text
/// k   a          b          c          q̃ · 2
/// 0   r₃₂ − r₂₃  r₁₃ − r₃₁  r₂₁ − r₁₂  [p, a/p, b/p, c/p]
/// 1   r₃₂ − r₂₃  r₂₁ + r₁₂  r₁₃ + r₃₁  [a/p, p, b/p, c/p]
/// 2   r₁₃ − r₃₁  r₂₁ + r₁₂  r₃₂ + r₂₃  [a/p, b/p, p, c/p]
/// 3   r₂₁ − r₁₂  r₁₃ + r₃₁  r₃₂ + r₂₃  [a/p, b/p, c/p, p]
/// ```
#[inline(always)]
fn shepperd_lanes<L: Lanes>(m: &M3<L>, m0: Option<&[f64; 4]>) -> Components<L> {
    let t = m.cols[0].x.token();
    let (r11, r12, r13) = (m.at(0, 0), m.at(0, 1), m.at(0, 2));
    let (r21, r22, r23) = (m.at(1, 0), m.at(1, 1), m.at(1, 2));
    let (r31, r32, r33) = (m.at(2, 0), m.at(2, 1), m.at(2, 2));
    let zero = L::splat(t, 0.0);
    // nalgebra's trace: 0 + r11 + r22 + r33, left to right
    let tr = ((zero + r11) + r22) + r33;
    let terms = [tr, r11, r22, r33];
    let (d1, d2, d3) = (r32 - r23, r13 - r31, r21 - r12);
    let (s1, s2, s3) = (r32 + r23, r13 + r31, r21 + r12);
    // the slots a, b, c of branch k (table above)
    let slots = [[d1, d2, d3], [d1, s3, s2], [d2, s3, s1], [d3, s2, s1]];
    // argmax, first on ties: k replaces the best when M_k > M_best (false for NaN)
    let mut best = tr;
    let mut branch = zero;
    let mut num = slots[0];
    let mut pivot_term = match m0 {
        Some(m0) => L::splat(t, m0[0]),
        None => tr,
    };
    for k in 1..4 {
        let take = best.lt(terms[k]);
        best = L::select(take, terms[k], best);
        branch = L::select(take, L::splat(t, k as f64), branch);
        for j in 0..3 {
            num[j] = L::select(take, slots[k][j], num[j]);
        }
        if let Some(m0) = m0 {
            pivot_term = L::select(take, L::splat(t, m0[k]), pivot_term);
        }
    }
    if m0.is_none() {
        pivot_term = best;
    }
    let arg = L::splat(t, 1.0) + L::splat(t, 2.0) * pivot_term - tr;
    let p = match m0 {
        None => arg.sqrt().abs(),
        Some(_) => arg.abs().sqrt(),
    };
    let (a, b, c) = (num[0] / p, num[1] / p, num[2] / p);
    // k ≥ 1, k ≥ 2, k = 3 (k a whole number)
    let ge1 = L::splat(t, 0.5).lt(branch);
    let ge2 = L::splat(t, 1.5).lt(branch);
    let is3 = L::splat(t, 2.5).lt(branch);
    let half = 0.5;
    let mut q = [
        L::select(ge1, a, p) * half,
        L::select(ge2, b, L::select(ge1, p, a)) * half,
        L::select(is3, c, L::select(ge2, p, b)) * half,
        L::select(is3, p, c) * half,
    ];
    // normalize(): q / √(0 + q·q)
    let norm = (zero + dot4(&q, &q)).sqrt();
    for x in &mut q {
        *x = *x / norm;
    }
    q
}

/// Frames `first..` (as many as exist, up to four) of the outputs of
/// [`quaternion_columns_kernel`] from their unsigned quaternions `raw`: `q⁻¹` of `raw`, the
/// dot products with the unsigned quaternions of the frames before (`prev` the last one of
/// the previous block, `prev_flipped` whether it was negated; both updated), the signs, and
/// the signed `q`, `q⁻¹` stored.
#[inline(always)]
fn signed_block<L: Lanes>(
    first: usize,
    raw: &Components<L>,
    prev: &mut [f64; 4],
    prev_flipped: &mut bool,
    q: &mut [Quat],
    out_inv: &mut [&mut [f64]; 4],
) {
    let t = raw[0].token();
    // q⁻¹ = [s, −x, −y, −z] / (0 + q·q) (0 + x is x for x ≥ 0), of the unsigned
    // quaternion: negating q negates q⁻¹ exactly, so it is signed with q below and
    // the divisions do not wait for the signs
    let n2 = dot4(raw, raw);
    let inv_raw = [raw[0] / n2, -raw[1] / n2, -raw[2] / n2, -raw[3] / n2];
    let a = [
        raw[0].to_array(),
        raw[1].to_array(),
        raw[2].to_array(),
        raw[3].to_array(),
    ];
    // lane l: the unsigned quaternion of frame first + l − 1
    let mut shifted = [L::splat(t, 0.0); 4];
    for c in 0..4 {
        shifted[c] = L::from_array(t, [prev[c], a[c][0], a[c][1], a[c][2]]);
    }
    let d = dot4(&shifted, raw);
    let zero = L::splat(t, 0.0);
    let (pos, neg) = (L::mask_array(zero.lt(d)), L::mask_array(d.lt(zero)));
    let mut flip = [0.0; WIDTH];
    for l in 0..WIDTH {
        let f = first + l > 0 && if *prev_flipped { pos[l] } else { neg[l] };
        flip[l] = if f { 1.0 } else { 0.0 };
        *prev_flipped = f;
    }
    for c in 0..4 {
        prev[c] = a[c][WIDTH - 1];
    }
    let flip = L::splat(t, 0.5).lt(L::from_array(t, flip));
    let mut s = *raw;
    let mut inv = inv_raw;
    for c in 0..4 {
        s[c] = L::select(flip, -raw[c], raw[c]);
        inv[c] = L::select(flip, -inv_raw[c], inv_raw[c]);
        inv[c].store(out_inv[c], first);
    }
    if let Some(b) = q.get_mut(first..first + WIDTH) {
        // frame by frame: a 4×4 transpose
        let flat: &mut [f64] = bytemuck::cast_slice_mut(b);
        for (l, row) in L::transpose4(s).into_iter().enumerate() {
            row.store(flat, 4 * l);
        }
    } else {
        let v = [
            s[0].to_array(),
            s[1].to_array(),
            s[2].to_array(),
            s[3].to_array(),
        ];
        for (l, x) in q[first..].iter_mut().take(WIDTH).enumerate() {
            *x = Vector4::new(v[0][l], v[1][l], v[2][l], v[3][l]);
        }
    }
}

kernel! {
    /// [`r2q_series_into`] of `r` under `compat` into `q`, and the components `s, x, y, z`
    /// of each `q⁻¹` into `out_inv` (module docs), four frames
    /// at a time: Shepperd's quaternions in lanes ([`shepperd_lanes`], two blocks of four
    /// frames before the rest of the work on them), then [`signed_block`]: `q⁻¹` of the
    /// unsigned quaternions, the dot products of consecutive unsigned quaternions in lanes,
    /// the signs resolved frame by frame from them (negation is exact: with the previous
    /// quaternion negated, `qᵢ₋₁ · q̂ᵢ < 0` is `q̂ᵢ₋₁ · q̂ᵢ > 0`), and `q`, `q⁻¹` negated
    /// where they must be. Bitwise the results of the per-frame definitions (but for the
    /// sign and payload of NaNs, where they are NaN).
    ///
    /// # Panics
    /// When `q` or a component series is not as long as `r`.
    pub(crate) fn quaternion_columns_kernel<L>(t; r: &[Matrix3<f64>],
        compat: Compat,
        q: &mut [Quat],
        out_inv: [&mut [f64]; 4],
    ) {
        let mut out_inv = out_inv;
        let n = r.len();
        assert_eq!(q.len(), n, "quaternions");
        for (c, o) in out_inv.iter().enumerate() {
            assert_eq!(o.len(), n, "component {c} of q⁻¹");
        }
        let m0 = match (compat, r.first()) {
            (Compat::Toolbox2016, Some(r0)) => {
                Some([r0.trace(), r0[(0, 0)], r0[(1, 1)], r0[(2, 2)]])
            }
            _ => None,
        };
        // the last frame of the previous block: unsigned quaternion, and whether negated
        let mut prev = [0.0; 4];
        let mut prev_flipped = false;
        // BLOCKS blocks at a time, their Shepperd quaternions first: the divisions of one
        // overlap the latencies of the other
        for group in (0..n).step_by(BLOCKS * WIDTH) {
            let mut raw = [[L::splat(t, 0.0); 4]; BLOCKS];
            for (b, raw) in raw.iter_mut().enumerate() {
                let first = group + b * WIDTH;
                crate::lanes::prefetch_ahead(r, first);
                if first < n {
                    *raw = shepperd_lanes(&M3::<L>::load(t, r, first), m0.as_ref());
                }
            }
            for (b, raw) in raw.iter().enumerate() {
                let first = group + b * WIDTH;
                if first < n {
                    let (p, f) = (&mut prev, &mut prev_flipped);
                    signed_block(first, raw, p, f, q, &mut out_inv);
                }
            }
        }
    }
}

/// Blocks of four frames [`quaternion_columns_kernel`] handles at a time.
const BLOCKS: usize = 2;

#[cfg(test)]
mod tests {
    use super::*;
    use kid3d_rigid::quaternion::{qinv, r2q, r2q_series_into};
    use kid3d_simd::Level;
    use kid3d_synth::rng::SplitMix64;
    use nalgebra::Rotation3;
    use std::f64::consts::PI;

    /// The current two steps: [`r2q_series_into`], then the components of `q` and `qinv(q)`.
    fn reference(r: &[Matrix3<f64>], compat: Compat) -> (Vec<Quat>, [Vec<f64>; 8]) {
        let mut q = Vec::new();
        r2q_series_into(r, compat, &mut q);
        let cols = std::array::from_fn(|c| {
            q.iter()
                .map(|x| if c < 4 { x[c] } else { qinv(x)[c - 4] })
                .collect()
        });
        (q, cols)
    }

    /// The kernel's quaternions and component series of `r`.
    fn kernel(level: Level, r: &[Matrix3<f64>], compat: Compat) -> (Vec<Quat>, [Vec<f64>; 8]) {
        let n = r.len();
        let mut q = vec![Quat::zeros(); n];
        let mut cols: [Vec<f64>; 8] = std::array::from_fn(|_| vec![f64::NAN; n]);
        {
            let [_, _, _, _, i0, i1, i2, i3] = &mut cols;
            quaternion_columns_kernel(level, r, compat, &mut q, [i0, i1, i2, i3]);
        }
        // the components of q, from the quaternions written
        for (c, col) in cols.iter_mut().take(4).enumerate() {
            *col = q.iter().map(|x| x[c]).collect();
        }
        (q, cols)
    }

    /// Shepperd's branch of `r` (the largest of `tr R, r₁₁, r₂₂, r₃₃`, first on ties).
    fn branch(r: &Matrix3<f64>) -> usize {
        let m = [r.trace(), r[(0, 0)], r[(1, 1)], r[(2, 2)]];
        (1..4).fold(0, |k, j| if m[j] > m[k] { j } else { k })
    }

    /// Smooth motion: slowly varying Euler angles.
    fn smooth(n: usize) -> Vec<Matrix3<f64>> {
        (0..n)
            .map(|i| {
                let t = i as f64 * 0.05;
                Rotation3::from_euler_angles(0.3 + t, -0.2 + 0.7 * t.sin(), 1.1 * (0.8 * t).cos())
                    .into_inner()
            })
            .collect()
    }

    /// Rotations in any direction: the lanes of a block in different branches, and many
    /// sign flips.
    fn scattered(n: usize, seed: u64) -> Vec<Matrix3<f64>> {
        let mut s = SplitMix64::new(seed);
        (0..n)
            .map(|_| {
                let (a, b, c) = (s.uniform(), s.uniform(), s.uniform());
                Rotation3::from_euler_angles(PI * (2.0 * a - 1.0), PI * (b - 0.5), PI * c)
                    .into_inner()
            })
            .collect()
    }

    /// Rotations near 180° about axes that wander between x, y and z: the branch changes
    /// between neighbours and Shepperd's outputs change sign.
    fn near_half_turns(n: usize) -> Vec<Matrix3<f64>> {
        (0..n)
            .map(|i| {
                let t = i as f64 * 0.37;
                let axis = nalgebra::Unit::new_normalize(nalgebra::Vector3::new(
                    t.cos(),
                    t.sin(),
                    0.3 * (1.7 * t).sin(),
                ));
                Rotation3::from_axis_angle(&axis, PI + 0.2 * (2.3 * t).sin()).into_inner()
            })
            .collect()
    }

    /// Exact matrices (identity, half turns, quarter turns, axis permutations, signed zeros)
    /// in a pseudo-random order: ties of the terms, dot products exactly zero.
    fn special(n: usize, seed: u64) -> Vec<Matrix3<f64>> {
        let z = -0.0;
        let set = [
            Matrix3::identity(),
            Matrix3::new(1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0),
            Matrix3::new(-1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, -1.0),
            Matrix3::new(-1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 1.0),
            Matrix3::new(1.0, z, 0.0, 0.0, z, -1.0, z, 1.0, z),
            Matrix3::new(z, 0.0, 1.0, z, 1.0, z, -1.0, 0.0, z),
            Matrix3::new(z, -1.0, 0.0, 1.0, z, 0.0, 0.0, 0.0, 1.0),
            Matrix3::new(0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0),
            Matrix3::new(z, 1.0, z, z, z, 1.0, 1.0, z, z),
            Matrix3::new(z, 1.0, 0.0, 1.0, z, 0.0, 0.0, 0.0, -1.0),
            Matrix3::new(0.0, -1.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, -1.0),
        ];
        let mut s = SplitMix64::new(seed);
        (0..n).map(|_| set[s.below(set.len())]).collect()
    }

    /// Asserts that the kernel gives bitwise the reference on `r`, both modes, both lanes.
    fn assert_bitwise(r: &[Matrix3<f64>], what: &str) {
        for compat in [Compat::Correct, Compat::Toolbox2016] {
            let (qr, cr) = reference(r, compat);
            for level in kid3d_simd::Level::ALL {
                let (qk, ck) = kernel(level, r, compat);
                let ctx = format!("{what}, n {}, {compat:?}, {level:?}", r.len());
                for i in 0..r.len() {
                    for c in 0..4 {
                        assert_eq!(qk[i][c].to_bits(), qr[i][c].to_bits(), "{ctx}: q[{i}][{c}]");
                    }
                    for (c, (k, e)) in ck.iter().zip(&cr).enumerate() {
                        assert_eq!(
                            k[i].to_bits(),
                            e[i].to_bits(),
                            "{ctx}: column {c}, frame {i}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn the_kernel_is_the_series_and_columns_bit_for_bit() {
        let series = [
            ("smooth", smooth(43)),
            ("scattered", scattered(43, 7)),
            ("near half turns", near_half_turns(43)),
            ("special", special(43, 11)),
        ];
        for (what, r) in &series {
            for n in 1..=40 {
                for start in [0, 3] {
                    assert_bitwise(&r[start..start + n], what);
                }
            }
        }
    }

    #[test]
    fn the_test_series_cover_branches_and_flips() {
        let series = [scattered(43, 7), near_half_turns(43), special(43, 11)];
        for r in &series {
            // blocks whose lanes take different branches
            let mut mixed = r
                .chunks(WIDTH)
                .filter(|b| b.iter().any(|m| branch(m) != branch(&b[0])));
            assert!(mixed.next().is_some());
        }
        // frames negated after a frame kept and after a frame negated, frames kept after a
        // frame negated
        let (mut kept_negated, mut negated_negated, mut negated_kept) = (0, 0, 0);
        for r in &series {
            let (q, _) = reference(r, Compat::Correct);
            let flipped: Vec<bool> = r.iter().zip(&q).map(|(m, q)| r2q(m) != *q).collect();
            for w in flipped.windows(2) {
                match (w[0], w[1]) {
                    (false, true) => kept_negated += 1,
                    (true, true) => negated_negated += 1,
                    (true, false) => negated_kept += 1,
                    _ => {}
                }
            }
        }
        assert!(kept_negated > 0 && negated_negated > 0 && negated_kept > 0);
        // the exact matrices give dot products of exactly zero between neighbours, after a
        // negated frame too
        let r = special(43, 11);
        let (q, _) = reference(&r, Compat::Correct);
        let zero_after = |negated: bool| {
            (1..r.len())
                .any(|i| q[i - 1].dot(&q[i]) == 0.0 && (r2q(&r[i - 1]) != q[i - 1]) == negated)
        };
        assert!(zero_after(false) && zero_after(true));
    }

    #[test]
    fn non_finite_frames_are_nan_where_the_series_is() {
        let mut r = smooth(23);
        r[3] = Matrix3::from_element(f64::NAN);
        r[6][(1, 2)] = f64::NAN;
        r[9][(0, 0)] = f64::INFINITY;
        r[10] = Matrix3::from_diagonal_element(-2.0);
        r[17][(2, 1)] = f64::NEG_INFINITY;
        for compat in [Compat::Correct, Compat::Toolbox2016] {
            let (qr, cr) = reference(&r, compat);
            assert!(qr.iter().any(|q| q.iter().any(|x| x.is_nan())));
            for level in kid3d_simd::Level::ALL {
                let (qk, ck) = kernel(level, &r, compat);
                let same = |a: f64, b: f64| a.to_bits() == b.to_bits() || a.is_nan() && b.is_nan();
                for i in 0..r.len() {
                    for c in 0..4 {
                        assert!(same(qk[i][c], qr[i][c]), "{compat:?}: q[{i}][{c}]");
                    }
                    for (c, (k, e)) in ck.iter().zip(&cr).enumerate() {
                        assert!(same(k[i], e[i]), "{compat:?}: column {c}, frame {i}");
                    }
                }
            }
        }
    }

    #[test]
    fn an_empty_series_is_fine() {
        assert_bitwise(&[], "empty");
    }
}
