//! Fast inverse trigonometric functions of the kernels: a two-argument arctangent for the
//! per-frame Euler angles of the VE kinematics, an arccosine for the GC model.
//!
//! `atan2` from the C library costs ~90 instructions a call; the VE kinematics needs three
//! a segment a frame. This one reduces `t = min(|x|,|y|)/max(|x|,|y|) ∈ [0, 1]` to
//! `r = (t − c)/(1 + t c)` about the nearest `c = k/8`, so that `atan t = atan c + atan r`
//! with `|r| ≤ 1/16`, and sums the Taylor series of `atan r` to `r¹³/13` (the first term
//! left out is below `(1/16)¹⁵/15 ≈ 6e-20`); the octant is restored with `π/2 − a`,
//! `π − a` and the sign of `y`, the constants split in two parts to keep their rounding
//! out of the result. Absolute error a few units of 1e-16 (tested against the C library).
//!
//! With it, [`acos`] for the mean geometry of the GC model (three a segment a frame), by
//! a polynomial of `asin` and no division.

use crate::lanes::Lanes;
#[cfg(test)]
use crate::lanes::WIDTH;

/// `atan(k/8)`, `k = 0..=8`, correctly rounded.
const ATAN_EIGHTHS: [f64; 9] = [
    0.0,
    0.124_354_994_546_761_44,
    0.244_978_663_126_864_14,
    0.358_770_670_270_572_25,
    0.463_647_609_000_806_1,
    0.558_599_315_343_562_4,
    0.643_501_108_793_284_4,
    0.718_829_999_621_624_5,
    std::f64::consts::FRAC_PI_4,
];
/// `π/2 − FRAC_PI_2`, the rounding left in `FRAC_PI_2`.
const FRAC_PI_2_LO: f64 = 6.123_233_995_736_766e-17;
/// `π − PI`, the rounding left in `PI`.
const PI_LO: f64 = 1.224_646_799_147_353_2e-16;

/// `atan2(y, x)` (radians, in `[−π, π]`), as [`f64::atan2`] to a few units of 1e-16;
/// zeros, infinities and NaN are passed to [`f64::atan2`].
///
/// The kernels use [`atan2_lanes`], the same arithmetic on four lanes.
#[inline]
pub(crate) fn atan2(y: f64, x: f64) -> f64 {
    let (ax, ay) = (x.abs(), y.abs());
    let swap = ay > ax;
    let (num, den) = if swap { (ax, ay) } else { (ay, ax) };
    if !(den > 0.0 && den < f64::INFINITY) || num == 0.0 {
        return y.atan2(x);
    }
    let t = num / den;
    let k = (t * 8.0 + 0.5) as usize;
    let c = k as f64 * 0.125;
    let r = (t - c) / (1.0 + t * c);
    let r2 = r * r;
    let series = r + r
        * r2
        * (-1.0 / 3.0
            + r2 * (1.0 / 5.0
                + r2 * (-1.0 / 7.0 + r2 * (1.0 / 9.0 + r2 * (-1.0 / 11.0 + r2 * (1.0 / 13.0))))));
    let mut a = ATAN_EIGHTHS[k.min(8)] + series;
    if swap {
        a = (std::f64::consts::FRAC_PI_2 - a) + FRAC_PI_2_LO;
    }
    if x < 0.0 {
        a = (std::f64::consts::PI - a) + PI_LO;
    }
    if y < 0.0 { -a } else { a }
}

/// The polynomial `p(z)` of [`acos`], highest degree first: `asin s = s + s z p(z)` with
/// `z = s²`, `s ∈ [0, ½]` (a degree-12 Chebyshev fit of `(asin √z / √z − 1)/z` on
/// `[0, ¼]`, error below 2e-17; `p(0) = 1/6`).
const ASIN_POLY: [f64; 13] = [
    0.028_757_851_367_421_566,
    -0.014_851_887_071_247_204,
    0.017_400_879_442_694_02,
    0.005_457_506_718_640_358,
    0.010_322_814_350_185_78,
    0.011_479_177_415_184_906,
    0.013_971_212_973_552_933,
    0.017_352_392_720_869_973,
    0.022_372_172_942_149_89,
    0.030_381_944_138_531_247,
    0.044_642_857_146_355_43,
    0.074_999_999_999_984_33,
    0.166_666_666_666_666_69,
];

/// [`ASIN_POLY`] at `z` by Estrin's scheme (`aₖ` the coefficient of `zᵏ`): pairs
/// `aₖ + aₖ₊₁ z`, then pairs of those with `z²`, `z⁴` and `z⁸`: four dependent steps where
/// Horner's rule takes twelve, so that the three `acos` of a frame overlap better.
#[inline(always)]
fn asin_poly(z: f64) -> f64 {
    let a = |k: usize| ASIN_POLY[12 - k];
    let (z2, z4) = (z * z, (z * z) * (z * z));
    let z8 = z4 * z4;
    let q = |k: usize| a(k) + a(k + 1) * z;
    let (r0, r1, r2) = (q(0) + q(2) * z2, q(4) + q(6) * z2, q(8) + q(10) * z2);
    (r0 + r1 * z4) + (r2 + a(12) * z4) * z8
}

/// [`asin_poly`] on four lanes (the same operations).
#[inline(always)]
fn asin_poly_lanes<L: Lanes>(z: L) -> L {
    let t = z.token();
    // aₖ by index (no closure: lane operations stay in the caller's AVX code)
    let mut a = [L::splat(t, 0.0); 13];
    for (ak, &c) in a.iter_mut().zip(ASIN_POLY.iter().rev()) {
        *ak = L::splat(t, c);
    }
    let (z2, z4) = (z * z, (z * z) * (z * z));
    let z8 = z4 * z4;
    let (q0, q2, q4) = (a[0] + a[1] * z, a[2] + a[3] * z, a[4] + a[5] * z);
    let (q6, q8, q10) = (a[6] + a[7] * z, a[8] + a[9] * z, a[10] + a[11] * z);
    let (r0, r1, r2) = (q0 + q2 * z2, q4 + q6 * z2, q8 + q10 * z2);
    (r0 + r1 * z4) + (r2 + a[12] * z4) * z8
}

/// `acos x` for `x ∈ [−1, 1]` (NaN for NaN), within 1e-15 of [`f64::acos`] (tested; about
/// 5e-16), without division: for `|x| ≤ ½`, `π/2 − asin x`; above, with `z = (1 − |x|)/2`
/// (exact), `2 asin √z` for `x > 0` and `π − 2 asin √z` for `x < 0`; `asin s` from
/// [`ASIN_POLY`], `π` and `π/2` in two parts. The definition [`acos_lanes`] computes on
/// four lanes (bitwise its result in each lane, tested).
#[cfg_attr(not(test), allow(dead_code))]
#[inline]
pub(crate) fn acos(x: f64) -> f64 {
    let a = x.abs();
    let big = 0.5 < a;
    let z = if big { (1.0 - a) * 0.5 } else { a * a };
    let s = if big { z.sqrt() } else { a };
    let r = s + s * (z * asin_poly(z));
    if big {
        let t = r + r;
        if x < 0.0 {
            (std::f64::consts::PI - t) + PI_LO
        } else {
            t
        }
    } else {
        let y = if x < 0.0 { -r } else { r };
        (std::f64::consts::FRAC_PI_2 - y) + FRAC_PI_2_LO
    }
}

/// [`acos`] on four lanes: the same operations lane by lane, the branches as selects.
#[inline(always)]
pub(crate) fn acos_lanes<L: Lanes>(x: L) -> L {
    let tk = x.token();
    let one = L::splat(tk, 1.0);
    let a = x.abs();
    let big = L::splat(tk, 0.5).lt(a);
    let z = L::select(big, (one - a) * 0.5, a * a);
    let s = L::select(big, z.sqrt(), a);
    let r = s + s * (z * asin_poly_lanes(z));
    let negative = x.lt(L::splat(tk, 0.0));
    let t = r + r;
    let above = L::select(
        negative,
        (L::splat(tk, std::f64::consts::PI) - t) + PI_LO,
        t,
    );
    let y = L::select(negative, -r, r);
    let below = (L::splat(tk, std::f64::consts::FRAC_PI_2) - y) + FRAC_PI_2_LO;
    L::select(big, above, below)
}

/// [`atan2`] on four lanes: the same operations lane by lane, the branches as selects, so
/// bitwise its result in every lane; lanes the scalar function passes to [`f64::atan2`]
/// (zeros, infinities, NaN) are passed to it here too, one by one.
#[inline(always)]
pub(crate) fn atan2_lanes<L: Lanes>(y: L, x: L) -> L {
    let tk = y.token();
    let (ax, ay) = (x.abs(), y.abs());
    let swap = ax.lt(ay);
    let num = L::select(swap, ax, ay);
    let den = L::select(swap, ay, ax);
    let t = num / den;
    // k = ⌊8t + ½⌋ (the scalar truncation: 8t + ½ > 0), then atan(k/8) by selects
    let k = (t * 8.0 + 0.5).floor();
    let c = k * 0.125;
    let r = (t - c) / (L::splat(tk, 1.0) + t * c);
    let r2 = r * r;
    let series = r + r
        * r2
        * (L::splat(tk, -1.0 / 3.0)
            + r2 * (L::splat(tk, 1.0 / 5.0)
                + r2 * (L::splat(tk, -1.0 / 7.0)
                    + r2 * (L::splat(tk, 1.0 / 9.0)
                        + r2 * (L::splat(tk, -1.0 / 11.0) + r2 * (1.0 / 13.0))))));
    let mut base = L::splat(tk, ATAN_EIGHTHS[0]);
    for (j, &v) in ATAN_EIGHTHS.iter().enumerate().skip(1) {
        base = L::select(k.lt(L::splat(tk, j as f64)), base, L::splat(tk, v));
    }
    let mut a = base + series;
    a = L::select(
        swap,
        (L::splat(tk, std::f64::consts::FRAC_PI_2) - a) + FRAC_PI_2_LO,
        a,
    );
    a = L::select(
        x.lt(L::splat(tk, 0.0)),
        (L::splat(tk, std::f64::consts::PI) - a) + PI_LO,
        a,
    );
    a = L::select(y.lt(L::splat(tk, 0.0)), -a, a);
    // the lanes the scalar function hands to the C library: den not in (0, ∞) or num = 0
    let regular = L::and(
        L::and(
            L::splat(tk, 0.0).lt(den),
            den.lt(L::splat(tk, f64::INFINITY)),
        ),
        L::splat(tk, 0.0).lt(num),
    );
    if !L::all(regular) {
        let (mut out, ya, xa) = (a.to_array(), y.to_array(), x.to_array());
        for (l, ok) in L::mask_array(regular).into_iter().enumerate() {
            if !ok {
                out[l] = ya[l].atan2(xa[l]);
            }
        }
        a = L::from_array(tk, out);
    }
    a
}

#[cfg(test)]
mod tests {
    use super::{WIDTH, acos, acos_lanes, atan2, atan2_lanes};
    use kid3d_simd::kernel;
    use kid3d_simd::{Arr4, Level};
    use kid3d_synth::rng::SplitMix64;

    kernel! {
        /// `atan2_lanes`, dispatched.
        fn dispatched<L>(t; y: [f64; 4], x: [f64; 4]) -> [f64; 4] {
            atan2_lanes(L::from_array(t, y), L::from_array(t, x)).to_array()
        }
    }

    kernel! {
        /// [`acos_lanes`] of four values, dispatched.
        fn acos_dispatched<L>(t; x: [f64; 4]) -> [f64; 4] {
            acos_lanes(L::from_array(t, x)).to_array()
        }
    }

    /// Values of `[−1, 1]` to test `acos` on: a dense grid, points crowding at `±1` and
    /// `±½` (where the formula switches), zeros, and random values.
    fn acos_arguments() -> Vec<f64> {
        let mut x: Vec<f64> = (0..=200_000).map(|i| -1.0 + i as f64 / 100_000.0).collect();
        for k in 1..=60 {
            let d = 2f64.powi(-k);
            x.extend([
                1.0 - d,
                -1.0 + d,
                0.5 + d,
                0.5 - d,
                -0.5 + d,
                -0.5 - d,
                d,
                -d,
            ]);
        }
        x.extend([-1.0, 1.0, 0.5, -0.5, 0.0, -0.0, f64::MIN_POSITIVE, 5e-324]);
        let mut rng = SplitMix64::new(3);
        x.extend((0..100_000).map(|_| rng.symmetric()));
        x
    }

    #[test]
    fn acos_is_within_1e_15_of_the_c_library() {
        let mut worst = (0.0_f64, 0.0);
        for x in acos_arguments() {
            let e = (acos(x) - x.acos()).abs();
            if e > worst.0 {
                worst = (e, x);
            }
        }
        assert!(worst.0 <= 1e-15, "{worst:?}");
        assert!(acos(f64::NAN).is_nan());
        assert_eq!(acos(1.0), 0.0);
        assert_eq!(acos(-1.0), std::f64::consts::PI);
        assert_eq!(acos(0.0), std::f64::consts::FRAC_PI_2);
    }

    #[test]
    fn lane_acos_is_the_scalar_acos_bit_for_bit() {
        let mut x = acos_arguments();
        x.extend([f64::NAN, -f64::NAN, 0.3, f64::NAN]);
        for level in kid3d_simd::Level::ALL {
            for chunk in x.chunks(4) {
                let mut a = [chunk[0]; 4];
                a[..chunk.len()].copy_from_slice(chunk);
                let got = acos_dispatched(level, a);
                for (g, v) in got.iter().zip(a) {
                    // NaN for NaN (its sign and payload left to the operations)
                    let same = g.to_bits() == acos(v).to_bits() || (g.is_nan() && v.is_nan());
                    assert!(same, "acos({v}) = {g}, {level:?}");
                }
            }
        }
    }

    #[test]
    fn four_lanes_are_the_scalar_function_bit_for_bit() {
        let mut rng = SplitMix64::new(1);
        let mut next = || rng.symmetric() * 2.0;
        let specials = [
            0.0,
            -0.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            1.0,
            -1.0,
        ];
        for i in 0..20_000 {
            let mut y: [f64; WIDTH] = std::array::from_fn(|_| next());
            let mut x: [f64; WIDTH] = std::array::from_fn(|_| next());
            if i % 5 == 0 {
                y[i % WIDTH] = specials[i % specials.len()];
                x[(i / 7) % WIDTH] = specials[(i / 3) % specials.len()];
            }
            let a = dispatched(Level::Best, y, x);
            let p = atan2_lanes(Arr4(y), Arr4(x)).0;
            for l in 0..WIDTH {
                let s = atan2(y[l], x[l]);
                for v in [a[l], p[l]] {
                    assert!(
                        v.to_bits() == s.to_bits() || (v.is_nan() && s.is_nan()),
                        "atan2({}, {})",
                        y[l],
                        x[l]
                    );
                }
            }
        }
    }

    #[test]
    fn agrees_with_the_c_library() {
        // a deterministic sweep of directions and magnitudes, octant edges included
        let mut worst = 0.0_f64;
        let mut rng = SplitMix64::new(2);
        let mut next = || rng.uniform();
        for i in 0..200_000 {
            let angle = (next() * 2.0 - 1.0) * std::f64::consts::PI;
            let scale = 10f64.powf(next() * 12.0 - 6.0);
            let (y, x) = (angle.sin() * scale, angle.cos() * scale);
            let (y, x) = match i % 7 {
                0 => (y, y),
                1 => (y, -y),
                2 => (x / 8.0 * 3.0, x),
                _ => (y, x),
            };
            let e = (atan2(y, x) - y.atan2(x)).abs();
            worst = worst.max(e);
        }
        assert!(worst <= 4.5e-16, "worst absolute error {worst:e}");
        for (y, x) in [
            (0.0, 1.0),
            (-0.0, 1.0),
            (0.0, -1.0),
            (-0.0, -1.0),
            (1.0, 0.0),
            (-1.0, 0.0),
            (0.0, 0.0),
            (f64::NAN, 1.0),
            (f64::INFINITY, 1.0),
            (1.0, f64::NEG_INFINITY),
        ] {
            let (a, b) = (atan2(y, x), y.atan2(x));
            assert!(
                a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()),
                "{y}, {x}"
            );
        }
    }
}
