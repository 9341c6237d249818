//! The project's one random number generator, for test data and synthetic trials alike:
//! SplitMix64 (Steele, Lea & Flood 2014,
//! "Fast splittable pseudorandom number generators", OOPSLA) for uniform 64-bit integers and
//! the Box–Muller transform (Box & Muller 1958) for standard normal deviates.
//!
//! Not for cryptography. Written here rather than taken from `rand`: it is twenty lines with
//! published reference outputs (tested below), has no dependency, gives the same sequence on
//! every platform and every version (integer arithmetic; the normals go through `ln`,
//! `sqrt`, `sin_cos`, whose results may differ by an ulp between math libraries), and it is
//! the generator the committed data files of `data/synthetic_gait/` were drawn with.

use std::f64::consts::PI;

use nalgebra::Vector3;

/// SplitMix64 with a cached second Box–Muller deviate.
#[derive(Clone, Debug)]
pub struct SplitMix64 {
    state: u64,
    spare: Option<f64>,
}

impl SplitMix64 {
    /// A generator seeded with `seed`.
    ///
    /// ```
    /// use kid3d_synth::rng::SplitMix64;
    /// let (mut a, mut b) = (SplitMix64::new(7), SplitMix64::new(7));
    /// assert_eq!(a.next_u64(), b.next_u64());
    /// let u = a.uniform();
    /// assert!(u > 0.0 && u <= 1.0);
    /// assert!(a.normal().is_finite());
    /// ```
    pub fn new(seed: u64) -> Self {
        Self {
            state: seed,
            spare: None,
        }
    }

    /// The next 64-bit value: `s ← s + 0x9E3779B97F4A7C15`, then the mixing function
    /// `z ← (z ⊕ z≫30)·0xBF58476D1CE4E5B9`, `z ← (z ⊕ z≫27)·0x94D049BB133111EB`, `z ⊕ z≫31`.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// A uniform deviate in `(0, 1]`: the top 53 bits, plus one, times `2⁻⁵³`.
    pub fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 1.0) * (1.0 / (1u64 << 53) as f64)
    }

    /// A uniform deviate in `[−1, 1)`: `2 u − 1` with `u` the top 53 bits times `2⁻⁵³`.
    ///
    /// ```
    /// use kid3d_synth::rng::SplitMix64;
    /// let mut g = SplitMix64::new(3);
    /// assert!((0..1000).map(|_| g.symmetric()).all(|x| (-1.0..1.0).contains(&x)));
    /// ```
    pub fn symmetric(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 52) as f64) - 1.0
    }

    /// An index uniform in `0..n` (Lemire's multiply-shift of the next 64-bit value: the
    /// high word of `x · n`).
    ///
    /// # Panics
    /// If `n` is zero.
    pub fn below(&mut self, n: usize) -> usize {
        assert!(n > 0, "SplitMix64::below: empty range");
        ((u128::from(self.next_u64()) * n as u128) >> 64) as usize
    }

    /// A vector of three independent normal deviates of standard deviation `sigma`
    /// (drawn x, y, z in this order).
    pub fn vector(&mut self, sigma: f64) -> Vector3<f64> {
        let x = self.normal();
        let y = self.normal();
        let z = self.normal();
        Vector3::new(x, y, z) * sigma
    }

    /// A standard normal deviate (Box–Muller: from uniforms `u₁, u₂`,
    /// `√(−2 ln u₁) cos 2πu₂` and, kept for the next call, `√(−2 ln u₁) sin 2πu₂`).
    pub fn normal(&mut self) -> f64 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        let (u1, u2) = (self.uniform(), self.uniform());
        let r = (-2.0 * u1.ln()).sqrt();
        let (s, c) = (2.0 * PI * u2).sin_cos();
        self.spare = Some(r * s);
        r * c
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix64_reference_values() {
        // First outputs for seed 0 of the published algorithm.
        let mut g = SplitMix64::new(0);
        assert_eq!(g.next_u64(), 0xE220_A839_7B1D_CDAF);
        assert_eq!(g.next_u64(), 0x6E78_9E6A_A1B9_65F4);
    }

    #[test]
    fn normal_moments() {
        let mut g = SplitMix64::new(42);
        let n = 200_000;
        let x: Vec<f64> = (0..n).map(|_| g.normal()).collect();
        let mean = x.iter().sum::<f64>() / n as f64;
        let var = x.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n as f64;
        assert!(mean.abs() < 0.01, "mean {mean}");
        assert!((var - 1.0).abs() < 0.01, "variance {var}");
    }
}
