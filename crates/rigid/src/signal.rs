//! Time-series tools as the toolbox applies them: zero-phase Butterworth low-pass filtering
//! (`Vfilt_array3`, `Mfilt_array3`) and the time derivative (`Derive_array3`).
//!
//! Series are slices of fixed-size matrices (`SMatrix<f64, R, C>`: vectors, 3×3 or 4×4
//! matrices, natural coordinates as 12×1), one per frame; each component is filtered or
//! differentiated independently along the frames.

use nalgebra::SMatrix;

use crate::RigidError;

/// Order of the toolbox's Butterworth design.
pub const BUTTER_ORDER: usize = 4;
/// Samples of odd (point-reflection) padding at each end in the zero-phase filter:
/// `3 (max(len a, len b) − 1) = 12`.
pub const FILTFILT_PAD: usize = 3 * BUTTER_ORDER;

/// A digital IIR filter `b(z)/a(z)` of order 4, `a[0] = 1`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Butterworth {
    /// Numerator coefficients `b0..b4`.
    pub b: [f64; 5],
    /// Denominator coefficients `a0..a4` (`a0 = 1`).
    pub a: [f64; 5],
}

impl Butterworth {
    /// 4th-order low-pass Butterworth of cut-off `fc` at sampling rate `f` (as MATLAB
    /// `butter(4, fc/(f/2))`): analog prototype poles `s_k = V e^{iπ(2k+n−1)/(2n)}`,
    /// `k = 1..n`, with the pre-warped cut-off `V = tan(π fc / f)`, mapped by the bilinear
    /// transform `z = (1 + s)/(1 − s)`; zeros at `z = −1`; gain `Vⁿ / Π(1 − s_k)` so that
    /// the DC gain is 1.
    ///
    /// # Errors
    /// [`RigidError::InvalidParameter`] unless `f > 0` and `0 < fc < f/2` (finite).
    ///
    /// ```
    /// use kid3d_rigid::signal::Butterworth;
    /// let bw = Butterworth::lowpass(100.0, 6.0).unwrap();
    /// // unit gain at DC
    /// let dc = bw.b.iter().sum::<f64>() / bw.a.iter().sum::<f64>();
    /// approx::assert_relative_eq!(dc, 1.0, epsilon = 1e-12);
    /// ```
    pub fn lowpass(f: f64, fc: f64) -> Result<Self, RigidError> {
        if !(f.is_finite() && f > 0.0) {
            return Err(RigidError::InvalidParameter {
                name: "f",
                value: f,
                reason: "the sampling frequency must be positive and finite",
            });
        }
        if !(fc.is_finite() && fc > 0.0 && fc < f / 2.0) {
            return Err(RigidError::InvalidParameter {
                name: "fc",
                value: fc,
                reason: "the cut-off frequency must lie strictly between 0 and f/2",
            });
        }
        let n = BUTTER_ORDER;
        let v = (std::f64::consts::PI * fc / f).tan();
        // Complex arithmetic on (re, im) pairs.
        let mul = |a: (f64, f64), b: (f64, f64)| (a.0 * b.0 - a.1 * b.1, a.0 * b.1 + a.1 * b.0);
        let div = |a: (f64, f64), b: (f64, f64)| {
            let d = b.0 * b.0 + b.1 * b.1;
            ((a.0 * b.0 + a.1 * b.1) / d, (a.1 * b.0 - a.0 * b.1) / d)
        };
        // poly(z) = Π (x − z_k) built coefficient by coefficient.
        let mut poly = [(0.0, 0.0); 5];
        poly[0] = (1.0, 0.0);
        let mut prod_one_minus_s = (1.0, 0.0);
        for k in 1..=n {
            let ang = std::f64::consts::PI * (2 * k + n - 1) as f64 / (2 * n) as f64;
            let s = (v * ang.cos(), v * ang.sin());
            prod_one_minus_s = mul(prod_one_minus_s, (1.0 - s.0, -s.1));
            let z = div((1.0 + s.0, s.1), (1.0 - s.0, -s.1));
            for j in (1..=k).rev() {
                let t = mul(poly[j - 1], z);
                poly[j] = (poly[j].0 - t.0, poly[j].1 - t.1);
            }
        }
        let gain = div((v.powi(n as i32), 0.0), prod_one_minus_s).0;
        let binom = [1.0, 4.0, 6.0, 4.0, 1.0];
        let mut b = [0.0; 5];
        let mut a = [0.0; 5];
        for i in 0..5 {
            b[i] = gain * binom[i];
            a[i] = poly[i].0;
        }
        Ok(Self { b, a })
    }

    /// Steady-state initial conditions of the transposed direct form for a unit input:
    /// `z_i = Σ_{j ≥ i} (b_j − k a_j)`, `i = 1..4`, with `k = Σb/Σa` the DC gain.
    fn unit_state(&self) -> [f64; 4] {
        let k = self.b.iter().sum::<f64>() / self.a.iter().sum::<f64>();
        let mut z = [0.0; 4];
        let mut acc = 0.0;
        for i in (1..5).rev() {
            acc += self.b[i] - k * self.a[i];
            z[i - 1] = acc;
        }
        z
    }

    /// Zero-phase filtering (MATLAB/Octave `filtfilt`) of a series, each component
    /// independently: the series is extended at both ends by point reflection of
    /// [`FILTFILT_PAD`] samples (`2 x₁ − x_{1+k}` and `2 x_n − x_{n−k}`), filtered forward
    /// from steady-state initial conditions, reversed, filtered again likewise, reversed,
    /// and the padding removed. The magnitude response is `|H|²`: an 8th-order response
    /// with −6 dB at `fc`.
    ///
    /// Allocates the result; [`Butterworth::filtfilt_in_place`] does not.
    ///
    /// # Errors
    /// [`RigidError::TooShort`] when the series has no more than [`FILTFILT_PAD`] frames;
    /// [`RigidError::NonFinite`] at the first frame holding NaN or infinity.
    pub fn filtfilt<const R: usize, const C: usize>(
        &self,
        x: &[SMatrix<f64, R, C>],
    ) -> Result<Vec<SMatrix<f64, R, C>>, RigidError> {
        let mut y = x.to_vec();
        self.filtfilt_in_place([y.as_mut_slice()])?;
        Ok(y)
    }

    /// [`Butterworth::filtfilt`] of `N` series of equal length at once, in place (see
    /// [`Butterworth::filtfilt_in_place_with`]; this one allocates its work buffer).
    ///
    /// # Errors
    /// As [`Butterworth::filtfilt_in_place_with`].
    ///
    /// ```
    /// use nalgebra::Vector3;
    /// use kid3d_rigid::signal::Butterworth;
    /// let bw = Butterworth::lowpass(100.0, 6.0).unwrap();
    /// let x: Vec<Vector3<f64>> = (0..50).map(|i| Vector3::repeat((i as f64 * 0.3).sin())).collect();
    /// let (mut a, mut b) = (x.clone(), x.clone());
    /// bw.filtfilt_in_place([a.as_mut_slice(), b.as_mut_slice()]).unwrap();
    /// assert_eq!(a, bw.filtfilt(&x).unwrap());
    /// assert_eq!(a, b);
    /// ```
    pub fn filtfilt_in_place<const R: usize, const C: usize, const N: usize>(
        &self,
        series: [&mut [SMatrix<f64, R, C>]; N],
    ) -> Result<(), RigidError> {
        self.filtfilt_in_place_with(series, &mut Vec::new())
    }

    /// [`Butterworth::filtfilt`] of `N` series of equal length at once, in place, with a
    /// caller-owned work buffer (no allocation once it has grown).
    ///
    /// The `N·R·C` components are gathered frame by frame into rows of `work` (padded to a
    /// multiple of 4 lanes, with the [`FILTFILT_PAD`] reflected samples at both ends), both
    /// passes run over the rows four lanes at a time — independent recursions side by side,
    /// which the compiler maps to vector instructions — and the rows are scattered back.
    /// Each component gets exactly the arithmetic of the one-series algorithm (transposed
    /// direct form II, `y = b₀x + z₁, z_i = b_i x + z_{i+1} − a_i y`), hence bitwise the
    /// same result as [`Butterworth::filtfilt`].
    ///
    /// On error the series are unchanged.
    ///
    /// # Errors
    /// [`RigidError::InvalidParameter`] when the series differ in length;
    /// [`RigidError::TooShort`] when they have no more than [`FILTFILT_PAD`] frames;
    /// [`RigidError::NonFinite`] at the first frame (of any series) holding NaN or infinity.
    pub fn filtfilt_in_place_with<const R: usize, const C: usize, const N: usize>(
        &self,
        series: [&mut [SMatrix<f64, R, C>]; N],
        work: &mut Vec<f64>,
    ) -> Result<(), RigidError> {
        const P: usize = FILTFILT_PAD;
        if N == 0 {
            return Ok(());
        }
        let n = series[0].len();
        if series.iter().any(|s| s.len() != n) {
            return Err(RigidError::InvalidParameter {
                name: "series",
                value: n as f64,
                reason: "series filtered together must have the same length",
            });
        }
        if n <= P {
            return Err(RigidError::TooShort {
                got: n,
                needed: P + 1,
                why: "zero-phase filtering pads 12 frames at each end",
            });
        }
        let l = R * C;
        let width = (N * l).div_ceil(LANES) * LANES;
        let rows = n + 2 * P;
        // every lane used is written below; spare lanes are never read back
        if work.len() < rows * width {
            work.resize(rows * width, 0.0);
        }
        let work = &mut work[..rows * width];
        // check, then gather: frame i of series s goes to row P + i, lanes s·l..(s+1)·l
        let first_bad = series
            .iter()
            .filter_map(|x| {
                let flat: &[f64] = bytemuck::cast_slice(x);
                if flat.iter().fold(false, |bad, v| bad | !v.is_finite()) {
                    flat.iter().position(|v| !v.is_finite()).map(|p| p / l)
                } else {
                    None
                }
            })
            .min();
        if let Some(frame) = first_bad {
            return Err(RigidError::NonFinite {
                what: "filter input",
                frame,
            });
        }
        for (s, x) in series.iter().enumerate() {
            let flat: &[f64] = bytemuck::cast_slice(x);
            let rows = work[P * width..].chunks_exact_mut(width);
            for (row, m) in rows.zip(flat.chunks_exact(R * C)) {
                row[s * l..(s + 1) * l].copy_from_slice(m);
            }
        }
        // odd reflection: row j < P is 2 x₀ − x_{P−j}; row P + n + j is 2 x_{n−1} − x_{n−2−j}
        for j in 0..P {
            for c in 0..width {
                let first = work[P * width + c];
                let last = work[(P + n - 1) * width + c];
                work[j * width + c] = first * 2.0 - work[(2 * P - j) * width + c];
                work[(P + n + j) * width + c] = last * 2.0 - work[(P + n - 2 - j) * width + c];
            }
        }
        let zi = self.unit_state();
        for block in (0..width).step_by(LANES) {
            for backward in [false, true] {
                self.pass_block(work, width, block, &zi, backward);
            }
        }
        for (s, x) in series.into_iter().enumerate() {
            let flat: &mut [f64] = bytemuck::cast_slice_mut(x);
            let rows = work[P * width..].chunks_exact(width);
            for (row, m) in rows.zip(flat.chunks_exact_mut(R * C)) {
                m.copy_from_slice(&row[s * l..(s + 1) * l]);
            }
        }
        Ok(())
    }

    /// One pass over lanes `block..block + LANES` of the rows of `work` (row-major, `width`
    /// lanes a row): forward over every row, or backward from the last row down to the
    /// first kept one (row [`FILTFILT_PAD`]; the outputs of the leading padding are not
    /// used), from the steady state `zi · x_first`. On x86-64 processors with AVX the same
    /// code is compiled for AVX (wider registers, three-operand instructions; no fused
    /// multiply-add, so the rounding is that of the portable code).
    #[inline]
    fn pass_block(
        &self,
        work: &mut [f64],
        width: usize,
        block: usize,
        zi: &[f64; 4],
        backward: bool,
    ) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: the processor supports AVX (checked just above), the only
            // requirement of a function compiled with `target_feature(enable = "avx")`.
            #[allow(unsafe_code)]
            unsafe {
                pass_block_avx(&self.b, &self.a, work, width, block, zi, backward);
            }
            return;
        }
        pass_block_portable(&self.b, &self.a, work, width, block, zi, backward);
    }
}

/// [`Butterworth::pass_block`] compiled for AVX.
///
/// # Safety
/// The processor must support AVX.
#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code)]
#[target_feature(enable = "avx")]
unsafe fn pass_block_avx(
    b: &[f64; 5],
    a: &[f64; 5],
    work: &mut [f64],
    width: usize,
    block: usize,
    zi: &[f64; 4],
    backward: bool,
) {
    pass_block_portable(b, a, work, width, block, zi, backward);
}

/// [`Butterworth::pass_block`] in portable code (inlined into the AVX variant).
#[inline(always)]
fn pass_block_portable(
    b: &[f64; 5],
    a: &[f64; 5],
    work: &mut [f64],
    width: usize,
    block: usize,
    zi: &[f64; 4],
    backward: bool,
) {
    let rows = work.len() / width;
    let first = if backward { rows - 1 } else { 0 };
    let x0: [f64; LANES] = std::array::from_fn(|c| work[first * width + block + c]);
    let mut z = [zi[0], zi[1], zi[2], zi[3]].map(|k| x0.map(|x| x * k));
    if backward {
        for row in work[FILTFILT_PAD * width..].chunks_exact_mut(width).rev() {
            step_lanes(lanes_of(row, block), &mut z, b, a);
        }
    } else {
        for row in work.chunks_exact_mut(width) {
            step_lanes(lanes_of(row, block), &mut z, b, a);
        }
    }
}

/// Lanes `block..block + LANES` of a row.
#[inline(always)]
fn lanes_of(row: &mut [f64], block: usize) -> &mut [f64; LANES] {
    (&mut row[block..block + LANES])
        .try_into()
        .expect("a block of LANES lanes")
}

/// One sample of the transposed direct form II on `LANES` independent lanes:
/// `y = b₀x + z₁; z_i = b_i x + z_{i+1} − a_i y; z₄ = b₄ x − a₄ y`, `x ← y`.
#[inline(always)]
fn step_lanes(x: &mut [f64; LANES], z: &mut [[f64; LANES]; 4], b: &[f64; 5], a: &[f64; 5]) {
    let xin = *x;
    let mut y = [0.0; LANES];
    for c in 0..LANES {
        y[c] = xin[c] * b[0] + z[0][c];
    }
    for c in 0..LANES {
        z[0][c] = xin[c] * b[1] + z[1][c] - y[c] * a[1];
        z[1][c] = xin[c] * b[2] + z[2][c] - y[c] * a[2];
        z[2][c] = xin[c] * b[3] + z[3][c] - y[c] * a[3];
        z[3][c] = xin[c] * b[4] - y[c] * a[4];
    }
    *x = y;
}

/// Lanes filtered side by side in [`Butterworth::filtfilt_in_place_with`].
const LANES: usize = 4;

/// Zero-phase low-pass of a series as the toolbox does (`Vfilt_array3`, `Mfilt_array3`):
/// [`Butterworth::lowpass`]`(f, fc)` then [`Butterworth::filtfilt`].
///
/// # Errors
/// As [`Butterworth::lowpass`] and [`Butterworth::filtfilt`].
///
/// ```
/// use nalgebra::Vector3;
/// use kid3d_rigid::signal::lowpass;
/// // a constant passes unchanged
/// let x = vec![Vector3::new(1.0, -2.0, 0.5); 40];
/// let y = lowpass(&x, 100.0, 6.0).unwrap();
/// approx::assert_relative_eq!(y[20], x[20], epsilon = 1e-12);
/// ```
pub fn lowpass<const R: usize, const C: usize>(
    x: &[SMatrix<f64, R, C>],
    f: f64,
    fc: f64,
) -> Result<Vec<SMatrix<f64, R, C>>, RigidError> {
    Butterworth::lowpass(f, fc)?.filtfilt(x)
}

/// Time derivative of a series as MATLAB `gradient(x, dt)` along the frames
/// (`Derive_array3`): central differences `(x_{i+1} − x_{i−1}) / (2 dt)` inside, one-sided
/// `(x_2 − x_1)/dt` and `(x_n − x_{n−1})/dt` at the ends.
///
/// # Errors
/// [`RigidError::TooShort`] for fewer than 2 frames; [`RigidError::InvalidParameter`] unless
/// `dt` is positive and finite.
///
/// ```
/// use nalgebra::Vector1;
/// use kid3d_rigid::signal::derivative;
/// let x: Vec<Vector1<f64>> = (0..5).map(|i| Vector1::new((i * i) as f64)).collect();
/// let d = derivative(&x, 1.0).unwrap();
/// assert_eq!(d.iter().map(|v| v[0]).collect::<Vec<_>>(), vec![1.0, 2.0, 4.0, 6.0, 7.0]);
/// ```
pub fn derivative<const R: usize, const C: usize>(
    x: &[SMatrix<f64, R, C>],
    dt: f64,
) -> Result<Vec<SMatrix<f64, R, C>>, RigidError> {
    let mut out = Vec::new();
    derivative_into(x, dt, &mut out)?;
    Ok(out)
}

/// [`derivative`] into a caller-owned buffer (cleared first), to avoid an allocation per
/// call in loops.
///
/// # Errors
/// As [`derivative`].
pub fn derivative_into<const R: usize, const C: usize>(
    x: &[SMatrix<f64, R, C>],
    dt: f64,
    out: &mut Vec<SMatrix<f64, R, C>>,
) -> Result<(), RigidError> {
    let n = x.len();
    if !(dt.is_finite() && dt > 0.0) {
        return Err(RigidError::InvalidParameter {
            name: "dt",
            value: dt,
            reason: "the time step must be positive and finite",
        });
    }
    if n < 2 {
        return Err(RigidError::TooShort {
            got: n,
            needed: 2,
            why: "a derivative needs two frames",
        });
    }
    out.clear();
    out.reserve(n);
    out.push((x[1] - x[0]) / dt);
    let h2 = 2.0 * dt;
    out.extend(x.windows(3).map(|w| (w[2] - w[0]) / h2));
    out.push((x[n - 1] - x[n - 2]) / dt);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_avx_and_portable_passes_agree_bit_for_bit() {
        let bw = Butterworth::lowpass(100.0, 6.0).unwrap();
        let zi = bw.unit_state();
        let width = 8;
        let data: Vec<f64> = (0..width * 60)
            .map(|i| ((i * 7919) % 1000) as f64 * 1e-3 - 0.5)
            .collect();
        for backward in [false, true] {
            for block in [0, 4] {
                let mut portable = data.clone();
                pass_block_portable(&bw.b, &bw.a, &mut portable, width, block, &zi, backward);
                assert_ne!(portable, data);
                let mut dispatched = data.clone();
                bw.pass_block(&mut dispatched, width, block, &zi, backward);
                assert_eq!(portable, dispatched, "block {block}, backward {backward}");
            }
        }
    }
}
