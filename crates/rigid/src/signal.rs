//! Time-series tools as the toolbox applies them: zero-phase Butterworth low-pass filtering
//! (`Vfilt_array3`, `Mfilt_array3`) and the time derivative (`Derive_array3`).
//!
//! Series are slices of fixed-size matrices (`SMatrix<f64, R, C>`: vectors, 3×3 or 4×4
//! matrices, natural coordinates as 12×1), one per frame; each component is filtered or
//! differentiated independently along the frames.

use nalgebra::SMatrix;

use kid3d_simd::{Kernel, Lanes, Level, Prefetch};

use crate::RigidError;

/// Order of the toolbox's Butterworth design.
pub const BUTTER_ORDER: usize = 4;
/// Samples of odd (point-reflection) padding at each end in the zero-phase filter:
/// `3 (max(len a, len b) − 1) = 12`.
pub const FILTFILT_PAD: usize = 3 * BUTTER_ORDER;

/// A digital IIR filter `b(z)/a(z)` of order 4, `a[0] = 1`, and the copies of the filtering
/// kernels it may run ([`Level`]; the results are the same bits whichever runs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Butterworth {
    /// Numerator coefficients `b0..b4`.
    pub b: [f64; 5],
    /// Denominator coefficients `a0..a4` (`a0 = 1`).
    pub a: [f64; 5],
    /// Which copies of the kernels may run ([`Level::Best`] from
    /// [`Butterworth::lowpass`]).
    pub level: Level,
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
        Ok(Self {
            b,
            a,
            level: Level::Best,
        })
    }

    /// The same filter, its kernels run with the copies `level` allows.
    pub fn with_level(mut self, level: Level) -> Self {
        self.level = level;
        self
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
    /// caller-owned work buffer (no allocation once it has grown; its size depends on
    /// `N·R·C` only, not on the length of the series).
    ///
    /// The series are grouped into planes
    /// of at most 12 lanes (whole series side by side, 4 Vector3 or one 3×4 matrix a plane,
    /// lanes padded to a multiple of 4); a plane is filtered forward, then backward, all its
    /// lanes side by side in the same loop iteration: independent recursions whose latencies
    /// overlap, in vector registers of 4 lanes (AVX; with AVX-512VL, 32 of them, when the
    /// processor has it; never fused multiply-add). Each pass goes over the 12 reflected
    /// samples of the plane's padding and over the frames, 128 frames at a time: gathered
    /// from the series into the plane, filtered, scattered back in place. A plane of one
    /// series whose frames are whole blocks of 4 lanes (3×4, 4×4 matrices, 12×1 vectors)
    /// is filtered in place without copies. Series of 3 components (`Vector3`) are filtered
    /// in place too, up to four side by side, each frame read as a window of four values
    /// (its three and a neighbour's, whose lane is discarded) and its three values written
    /// back. Each component gets exactly the arithmetic of the one-series algorithm
    /// (transposed direct form II, `y = b₀x + z₁, z_i = b_i x + z_{i+1} − a_i y`, in this
    /// order), hence bitwise the same result as [`Butterworth::filtfilt`].
    ///
    /// The values are checked for NaN and infinity tile by tile as the forward pass reaches
    /// them (no separate pass over the series). On [`RigidError::NonFinite`] the series hold
    /// partly filtered values; on the other errors they are unchanged.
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
        let len = Planes::new(R * C, N).size();
        // every value of `work[..len]` is written before it is read
        if work.len() < len {
            work.resize(len, 0.0);
        }
        let taps = Taps::new(self);
        kid3d_simd::dispatch(
            self.level,
            Filtfilt {
                taps: &taps,
                series,
                work: &mut work[..len],
            },
        )
    }
}

/// The coefficients and steady state of a [`Butterworth`] as the passes use them.
#[derive(Clone, Copy, Debug)]
struct Taps {
    /// Numerator `b0..b4`.
    b: [f64; 5],
    /// Denominator `a0..a4`.
    a: [f64; 5],
    /// Steady-state initial conditions for a unit input.
    zi: [f64; 4],
}

impl Taps {
    /// The taps of `bw`.
    fn new(bw: &Butterworth) -> Self {
        Self {
            b: bw.b,
            a: bw.a,
            zi: bw.unit_state(),
        }
    }

    /// Whether `b₀ = b₄` and `b₁ = b₃` bitwise (so that `b₀x = b₄x` and `b₁x = b₃x`).
    fn symmetric(&self) -> bool {
        let b = self.b.map(f64::to_bits);
        b[0] == b[4] && b[1] == b[3]
    }
}

/// Lanes are padded to a multiple of this (the lanes of one vector register with AVX).
const LANES: usize = 4;
/// Lanes of a plane, filtered in the same loop iteration (a matrix wider than this gets a
/// plane of its own).
const GROUP: usize = 12;

/// How the series are laid out in the planes of the work buffer: whole series side by
/// side, `per_plane` of them a plane, lanes padded to a multiple of [`LANES`]. A plane has
/// [`FILTFILT_PAD`] rows for the leading padding, as many for the trailing padding, then
/// [`TILE`] rows for the tile of frames being filtered.
#[derive(Clone, Copy, Debug)]
struct Planes {
    /// Components of a series (`R·C`).
    len: usize,
    /// Number of series.
    series: usize,
    /// Series a plane (all planes but the last are full).
    per_plane: usize,
}

impl Planes {
    /// Rows of a plane.
    const ROWS: usize = 2 * FILTFILT_PAD + TILE;

    /// The layout of `series` series of `len` components.
    #[inline(always)]
    fn new(len: usize, series: usize) -> Self {
        Self {
            len,
            series,
            per_plane: (GROUP / len).clamp(1, series),
        }
    }

    /// Lanes of a full plane.
    #[inline(always)]
    fn full(&self) -> usize {
        (self.per_plane * self.len).div_ceil(LANES) * LANES
    }

    /// Number of planes.
    #[inline(always)]
    fn count(&self) -> usize {
        self.series.div_ceil(self.per_plane)
    }

    /// The series of plane `g`.
    #[inline(always)]
    fn part(&self, g: usize) -> std::ops::Range<usize> {
        g * self.per_plane..self.series.min((g + 1) * self.per_plane)
    }

    /// Lanes of plane `g`.
    #[inline(always)]
    fn lanes(&self, g: usize) -> usize {
        (self.part(g).len() * self.len).div_ceil(LANES) * LANES
    }

    /// The values of plane `g` in the work buffer.
    #[inline(always)]
    fn range(&self, g: usize) -> std::ops::Range<usize> {
        let start = g * self.full() * Self::ROWS;
        start..start + self.lanes(g) * Self::ROWS
    }

    /// Values of the work buffer.
    #[inline(always)]
    fn size(&self) -> usize {
        self.range(self.count() - 1).end
    }
}

/// [`Butterworth::filtfilt_in_place_with`]'s work as a [`Kernel`]: [`filtfilt_lanes`] for
/// general or symmetric numerators, in the copy [`kid3d_simd::dispatch`] picks (with
/// AVX-512VL, 32 vector registers, so that the states of all the blocks of a plane stay in
/// registers).
struct Filtfilt<'a, const R: usize, const C: usize, const N: usize> {
    taps: &'a Taps,
    series: [&'a mut [SMatrix<f64, R, C>]; N],
    work: &'a mut [f64],
}

impl<const R: usize, const C: usize, const N: usize> Kernel for Filtfilt<'_, R, C, N> {
    type Output = Result<(), RigidError>;
    #[inline(always)]
    fn run<L: Lanes>(self, t: L::Token) -> Self::Output {
        let Self { taps, series, work } = self;
        if taps.symmetric() {
            filtfilt_lanes::<L, true, R, C, N>(t, taps, series, work)
        } else {
            filtfilt_lanes::<L, false, R, C, N>(t, taps, series, work)
        }
    }
}

/// Frames filtered at a time: a tile is gathered from the series into a plane, filtered and
/// scattered back while it stays in the L1 cache.
const TILE: usize = 128;

/// The index of the first of `values` that is NaN or infinite (all values checked without
/// early exit, so that the check is vectorised; then the one found).
#[inline(always)]
fn first_bad(values: &[f64]) -> Option<usize> {
    let mut bad = false;
    for v in values {
        bad |= !v.is_finite();
    }
    if !bad {
        return None;
    }
    values.iter().position(|v| !v.is_finite())
}

/// The first of `rows` holding NaN or infinity ([`first_bad`]).
#[inline(always)]
fn first_bad_row<const G: usize>(rows: &[[[f64; LANES]; G]]) -> Option<usize> {
    first_bad(rows.as_flattened().as_flattened()).map(|i| i / (G * LANES))
}

/// [`Butterworth::filtfilt_in_place_with`] on `N ≥ 1` series of equal length
/// `n > FILTFILT_PAD`, `work` of exactly the planes' size: the forward pass of every plane
/// (each stopping at its first tile holding a non-finite value), then, when every value was
/// finite, the backward pass of every plane (last plane first, whose last frames are still
/// in the cache).
#[inline(always)]
fn filtfilt_lanes<L: Lanes, const SYM: bool, const R: usize, const C: usize, const N: usize>(
    t: L::Token,
    taps: &Taps,
    mut series: [&mut [SMatrix<f64, R, C>]; N],
    work: &mut [f64],
) -> Result<(), RigidError> {
    let k = &Coefs::<L>::new(t, taps);
    let planes = Planes::new(R * C, N);
    // the first non-finite frame of any series, found by the forward passes (`usize::MAX`
    // for none: `min` keeps the earliest)
    let mut first_bad = usize::MAX;
    let non_finite = |frame| {
        Err(RigidError::NonFinite {
            what: "filter input",
            frame,
        })
    };
    if R * C == 3 {
        // 3-vectors: each series filtered in place through windows of four values
        for part in series.chunks_mut(LANES) {
            let bad = match part.len() {
                1 => strided::<L, SYM, R, C, 1>(k, part, work),
                2 => strided::<L, SYM, R, C, 2>(k, part, work),
                3 => strided::<L, SYM, R, C, 3>(k, part, work),
                _ => strided::<L, SYM, R, C, 4>(k, part, work),
            };
            first_bad = first_bad.min(bad);
        }
        return if first_bad == usize::MAX {
            Ok(())
        } else {
            non_finite(first_bad)
        };
    }
    if (R * C).is_multiple_of(LANES) && planes.per_plane == 1 {
        // one series a plane, whole blocks: the frames are the rows, filtered in place
        for (x, plane) in series
            .iter_mut()
            .zip(work.chunks_exact_mut(planes.full() * Planes::ROWS))
        {
            let bad = match R * C / LANES {
                1 => direct::<L, SYM, R, C, 1>(k, x, plane),
                2 => direct::<L, SYM, R, C, 2>(k, x, plane),
                3 => direct::<L, SYM, R, C, 3>(k, x, plane),
                _ => direct::<L, SYM, R, C, 4>(k, x, plane),
            };
            first_bad = first_bad.min(bad);
        }
        return if first_bad == usize::MAX {
            Ok(())
        } else {
            non_finite(first_bad)
        };
    }
    for g in 0..planes.count() {
        let part = &mut series[planes.part(g)];
        let plane = &mut work[planes.range(g)];
        let bad = match planes.lanes(g) / LANES {
            1 => forward::<L, SYM, R, C, 1>(k, part, plane),
            2 => forward::<L, SYM, R, C, 2>(k, part, plane),
            3 => forward::<L, SYM, R, C, 3>(k, part, plane),
            _ => forward::<L, SYM, R, C, 4>(k, part, plane),
        };
        first_bad = first_bad.min(bad);
    }
    if first_bad != usize::MAX {
        return non_finite(first_bad);
    }
    for g in (0..planes.count()).rev() {
        let part = &mut series[planes.part(g)];
        let plane = &mut work[planes.range(g)];
        match planes.lanes(g) / LANES {
            1 => backward::<L, SYM, R, C, 1>(k, part, plane),
            2 => backward::<L, SYM, R, C, 2>(k, part, plane),
            3 => backward::<L, SYM, R, C, 3>(k, part, plane),
            _ => backward::<L, SYM, R, C, 4>(k, part, plane),
        }
    }
    Ok(())
}

/// A plane of `G` blocks of [`LANES`] lanes a row, split into its leading padding, its
/// trailing padding and its tile (see [`Planes`]); the spare lanes of the tile are zeroed.
#[inline(always)]
fn split_plane<const G: usize>(plane: &mut [f64], used: usize) -> [&mut [[[f64; LANES]; G]]; 3] {
    const P: usize = FILTFILT_PAD;
    let (blocks, []) = plane.as_chunks_mut::<LANES>() else {
        unreachable!("rows of whole blocks")
    };
    let (rows, []) = blocks.as_chunks_mut::<G>() else {
        unreachable!("rows of G blocks")
    };
    let (head, rest) = rows.split_at_mut(P);
    let (tail, tile) = rest.split_at_mut(P);
    if used < G * LANES {
        for row in tile.iter_mut() {
            row.as_flattened_mut()[used..].fill(0.0);
        }
    }
    [head, tail, tile]
}

/// Writes the matrices of a row, series after series, and zeroes the spare lanes.
#[inline(always)]
fn put_row<const R: usize, const C: usize, const G: usize>(
    row: &mut [[f64; LANES]; G],
    matrices: impl Iterator<Item = SMatrix<f64, R, C>>,
) {
    let flat = row.as_flattened_mut();
    let mut used = 0;
    for m in matrices {
        flat[used..used + R * C].copy_from_slice(m.as_slice());
        used += R * C;
    }
    flat[used..].fill(0.0);
}

/// Frames `t0..t0 + tile.len()` of the series `part` into the rows of `tile` (the lanes of
/// series `s` from `s·R·C`).
#[inline(always)]
fn gather<const R: usize, const C: usize, const G: usize>(
    part: &[&mut [SMatrix<f64, R, C>]],
    t0: usize,
    tile: &mut [[[f64; LANES]; G]],
) {
    let (l, t1) = (R * C, t0 + tile.len());
    for (s, x) in part.iter().enumerate() {
        for (row, m) in tile.iter_mut().zip(&x[t0..t1]) {
            row.as_flattened_mut()[s * l..(s + 1) * l].copy_from_slice(m.as_slice());
        }
    }
}

/// The rows of `tile` into frames `t0..t0 + tile.len()` of the series `part`.
#[inline(always)]
fn scatter<const R: usize, const C: usize, const G: usize>(
    tile: &[[[f64; LANES]; G]],
    part: &mut [&mut [SMatrix<f64, R, C>]],
    t0: usize,
) {
    let l = R * C;
    for (s, x) in part.iter_mut().enumerate() {
        for (m, row) in x[t0..t0 + tile.len()].iter_mut().zip(tile) {
            m.as_mut_slice()
                .copy_from_slice(&row.as_flattened()[s * l..(s + 1) * l]);
        }
    }
}

/// The forward pass over the series `part` of one plane of `G` blocks of [`LANES`] lanes:
/// writes the [`FILTFILT_PAD`] samples of odd reflection at each end of the plane
/// (`2 x₀ − x_{P−j}` before, `2 x_{n−1} − x_{n−2−j}` after), then filters the leading
/// padding from the steady state `zi · x_first`, the frames tile by tile (gathered into the
/// plane, checked, filtered, scattered back into the series in place), and the trailing
/// padding (whose outputs stay in the plane for [`backward`]). Returns the first frame
/// holding NaN or infinity (the pass stops at its tile), else `usize::MAX`.
#[inline(always)]
fn forward<L: Lanes, const SYM: bool, const R: usize, const C: usize, const G: usize>(
    k: &Coefs<L>,
    part: &mut [&mut [SMatrix<f64, R, C>]],
    plane: &mut [f64],
) -> usize {
    const P: usize = FILTFILT_PAD;
    let n = part[0].len();
    let [head, tail, tile] = split_plane::<G>(plane, part.len() * R * C);
    for j in 0..P {
        put_row(&mut head[j], part.iter().map(|x| x[0] * 2.0 - x[P - j]));
        put_row(
            &mut tail[j],
            part.iter().map(|x| x[n - 1] * 2.0 - x[n - 2 - j]),
        );
    }
    let mut z = steady(k, &head[0]);
    for row in head.iter_mut() {
        step::<L, G, SYM>(row, &mut z, k);
    }
    for t0 in (0..n).step_by(TILE) {
        let tile = &mut tile[..TILE.min(n - t0)];
        gather(part, t0, tile);
        if let Some(row) = first_bad_row(tile) {
            return t0 + row;
        }
        for row in tile.iter_mut() {
            step::<L, G, SYM>(row, &mut z, k);
        }
        scatter(tile, part, t0);
    }
    for row in tail.iter_mut() {
        step::<L, G, SYM>(row, &mut z, k);
    }
    usize::MAX
}

/// Both passes over one series whose frames are whole blocks of [`LANES`] values (`G`
/// blocks a frame), in place: the padding is written into the plane as in [`forward`],
/// the frames are the rows. Returns the first frame holding NaN or infinity (found by the
/// forward pass, which stops there; no backward pass), else `usize::MAX`.
#[inline(always)]
fn direct<L: Lanes, const SYM: bool, const R: usize, const C: usize, const G: usize>(
    k: &Coefs<L>,
    x: &mut [SMatrix<f64, R, C>],
    plane: &mut [f64],
) -> usize {
    const P: usize = FILTFILT_PAD;
    let n = x.len();
    let [head, tail, _] = split_plane::<G>(plane, G * LANES);
    for j in 0..P {
        put_row(&mut head[j], std::iter::once(x[0] * 2.0 - x[P - j]));
        put_row(&mut tail[j], std::iter::once(x[n - 1] * 2.0 - x[n - 2 - j]));
    }
    let (blocks, []) = bytemuck::cast_slice_mut::<_, f64>(x).as_chunks_mut::<LANES>() else {
        unreachable!("frames of whole blocks")
    };
    let (frames, []) = blocks.as_chunks_mut::<G>() else {
        unreachable!("frames of G blocks")
    };
    let mut z = steady(k, &head[0]);
    for row in head.iter_mut() {
        step::<L, G, SYM>(row, &mut z, k);
    }
    let rows = Prefetch::of(frames);
    // the frames checked a tile at a time, just before they are filtered
    for (t, tile) in frames.chunks_mut(TILE).enumerate() {
        if let Some(row) = first_bad_row(tile) {
            return t * TILE + row;
        }
        for (r, row) in tile.iter_mut().enumerate() {
            // the next tile, a row at a time, while this one is filtered
            rows.frame((t + 1) * TILE + r);
            step::<L, G, SYM>(row, &mut z, k);
        }
    }
    for row in tail.iter_mut() {
        step::<L, G, SYM>(row, &mut z, k);
    }
    let mut z = steady(k, &tail[P - 1]);
    for row in tail.iter_mut().rev() {
        step::<L, G, SYM>(row, &mut z, k);
    }
    for (r, row) in frames.iter_mut().enumerate().rev() {
        rows.frame(r.wrapping_sub(PREFETCH_ROWS));
        step::<L, G, SYM>(row, &mut z, k);
    }
    usize::MAX
}

/// Both passes over `G ≤ 4` series of 3-vectors, in place, without copies: a frame's three
/// components and one neighbouring value are loaded as one vector of [`LANES`] lanes (a
/// window `[x, y, z, next x]` going forward, `[previous z, x, y, z]` going backward, so
/// that a window never overlaps the values stored just before it), the three components
/// are stored back, and the fourth lane computes nothing that is used. The first frame
/// going backward and the last going forward, whose windows would leave the series, are
/// copied. The padding rows (`2 x₀ − x_{P−j}`, `2 x_{n−1} − x_{n−2−j}`) are in `work`.
/// Each component gets the arithmetic of [`forward`] and [`backward`] (hence of the plain
/// algorithm). Returns the first frame holding NaN or infinity (the forward pass stops at
/// its tile; no backward pass), else `usize::MAX`.
#[inline(always)]
fn strided<L: Lanes, const SYM: bool, const R: usize, const C: usize, const G: usize>(
    k: &Coefs<L>,
    part: &mut [&mut [SMatrix<f64, R, C>]],
    work: &mut [f64],
) -> usize {
    const P: usize = FILTFILT_PAD;
    let n = part[0].len();
    let mut series = part.iter_mut();
    let mut flat: [&mut [f64]; G] = std::array::from_fn(|_| {
        let x = series.next().expect("G series");
        bytemuck::cast_slice_mut::<_, f64>(x)
    });
    let (blocks, _) = work[..2 * P * G * LANES].as_chunks_mut::<LANES>();
    let (rows, _) = blocks.as_chunks_mut::<G>();
    let (head, tail) = rows.split_at_mut(P);
    let frame = |f: &[f64], t: usize| [f[3 * t], f[3 * t + 1], f[3 * t + 2]];
    let reflect =
        |a: [f64; 3], b: [f64; 3]| [a[0] * 2.0 - b[0], a[1] * 2.0 - b[1], a[2] * 2.0 - b[2], 0.0];
    for j in 0..P {
        for (g, f) in flat.iter().enumerate() {
            head[j][g] = reflect(frame(f, 0), frame(f, P - j));
            tail[j][g] = reflect(frame(f, n - 1), frame(f, n - 2 - j));
        }
    }
    let mut z = steady(k, &head[0]);
    for row in head.iter_mut() {
        step::<L, G, SYM>(row, &mut z, k);
    }
    let mut row = [[0.0; LANES]; G];
    for t0 in (0..n).step_by(TILE) {
        let t1 = (t0 + TILE).min(n);
        // a plain loop: adapters with closures would be compiled without the caller's
        // vector instructions
        let mut bad = usize::MAX;
        for f in flat.iter() {
            if let Some(b) = first_bad(&f[3 * t0..3 * t1]).map(|i| i / 3) {
                bad = bad.min(t0 + b);
            }
        }
        if bad != usize::MAX {
            return bad;
        }
        for t in t0..t1.min(n - 1) {
            for (r, f) in row.iter_mut().zip(flat.iter()) {
                *r = f[3 * t..3 * t + 4].try_into().expect("a window of four");
            }
            step::<L, G, SYM>(&mut row, &mut z, k);
            for (r, f) in row.iter().zip(flat.iter_mut()) {
                f[3 * t..3 * t + 3].copy_from_slice(&r[..3]);
            }
        }
    }
    // the last frame, whose window would end past the series
    let t = n - 1;
    for (r, f) in row.iter_mut().zip(flat.iter()) {
        let [x, y, zc] = frame(f, t);
        *r = [x, y, zc, 0.0];
    }
    step::<L, G, SYM>(&mut row, &mut z, k);
    for (r, f) in row.iter().zip(flat.iter_mut()) {
        f[3 * t..3 * t + 3].copy_from_slice(&r[..3]);
    }
    for row in tail.iter_mut() {
        step::<L, G, SYM>(row, &mut z, k);
    }
    // backward: the trailing padding's forward outputs in the backward windows' lanes
    for row in tail.iter_mut() {
        for b in row.iter_mut() {
            *b = [0.0, b[0], b[1], b[2]];
        }
    }
    let mut z = steady(k, &tail[P - 1]);
    for row in tail.iter_mut().rev() {
        step::<L, G, SYM>(row, &mut z, k);
    }
    for t in (1..n).rev() {
        for (r, f) in row.iter_mut().zip(flat.iter()) {
            *r = f[3 * t - 1..3 * t + 3]
                .try_into()
                .expect("a window of four");
        }
        step::<L, G, SYM>(&mut row, &mut z, k);
        for (r, f) in row.iter().zip(flat.iter_mut()) {
            f[3 * t..3 * t + 3].copy_from_slice(&r[1..]);
        }
    }
    // the first frame, whose window would start before the series
    for (r, f) in row.iter_mut().zip(flat.iter()) {
        let [x, y, zc] = frame(f, 0);
        *r = [0.0, x, y, zc];
    }
    step::<L, G, SYM>(&mut row, &mut z, k);
    for (r, f) in row.iter().zip(flat.iter_mut()) {
        f[..3].copy_from_slice(&r[1..]);
    }
    usize::MAX
}

/// The backward pass over the series `part` of one plane after [`forward`]: filters from
/// the last row of the trailing padding down to the first frame (the outputs of the leading
/// padding are not used) from the steady state `zi · x_last`, the frames tile by tile from
/// the last one (gathered, filtered, scattered back in place).
#[inline(always)]
fn backward<L: Lanes, const SYM: bool, const R: usize, const C: usize, const G: usize>(
    k: &Coefs<L>,
    part: &mut [&mut [SMatrix<f64, R, C>]],
    plane: &mut [f64],
) {
    let n = part[0].len();
    let [_, tail, tile] = split_plane::<G>(plane, part.len() * R * C);
    let mut z = steady(k, &tail[tail.len() - 1]);
    for row in tail.iter_mut().rev() {
        step::<L, G, SYM>(row, &mut z, k);
    }
    let mut t1 = n;
    while t1 > 0 {
        let t0 = t1.saturating_sub(TILE);
        let tile = &mut tile[..t1 - t0];
        gather(part, t0, tile);
        for row in tile.iter_mut().rev() {
            step::<L, G, SYM>(row, &mut z, k);
        }
        scatter(tile, part, t0);
        t1 = t0;
    }
}

/// Rows ahead of the one being filtered that the backward pass of [`direct`] asks the
/// cache for (the forward pass asks for the next tile, a row at a time).
const PREFETCH_ROWS: usize = 64;

/// The coefficients and the unit steady state of a [`Butterworth`] in every lane.
#[derive(Clone, Copy)]
struct Coefs<L> {
    /// Numerator `b0..b4`.
    b: [L; 5],
    /// Denominator `a0..a4`.
    a: [L; 5],
    /// Steady-state initial conditions for a unit input.
    zi: [L; 4],
}

impl<L: Lanes> Coefs<L> {
    /// The coefficients of `taps` in every lane.
    #[inline(always)]
    fn new(t: L::Token, taps: &Taps) -> Self {
        Self {
            b: taps.b.map(|x| L::splat(t, x)),
            a: taps.a.map(|x| L::splat(t, x)),
            zi: taps.zi.map(|x| L::splat(t, x)),
        }
    }

    /// The token of the lanes.
    #[inline(always)]
    fn token(&self) -> L::Token {
        self.b[0].token()
    }
}

/// The steady state `zi · x₀` of `G` blocks.
#[inline(always)]
fn steady<L: Lanes, const G: usize>(k: &Coefs<L>, x0: &[[f64; LANES]; G]) -> [[L; 4]; G] {
    let t = k.token();
    x0.map(|x| {
        let x = L::from_array(t, x);
        k.zi.map(|c| x * c)
    })
}

/// One sample of the transposed direct form II on `G` blocks of [`LANES`] independent lanes:
/// `y = b₀x + z₁; z_i = b_i x + z_{i+1} − a_i y; z₄ = b₄ x − a₄ y`, `x ← y`. With `SYM`
/// (`b₀ = b₄` and `b₁ = b₃` bitwise, as for [`Butterworth::lowpass`]) the products
/// `b₀x` and `b₁x` serve twice.
#[inline(always)]
fn step<L: Lanes, const G: usize, const SYM: bool>(
    x: &mut [[f64; LANES]; G],
    z: &mut [[L; 4]; G],
    k: &Coefs<L>,
) {
    let t = k.token();
    for (x, z) in x.iter_mut().zip(z.iter_mut()) {
        let xin = L::from_array(t, *x);
        let xb0 = xin * k.b[0];
        let xb1 = xin * k.b[1];
        let xb3 = if SYM { xb1 } else { xin * k.b[3] };
        let xb4 = if SYM { xb0 } else { xin * k.b[4] };
        let y = xb0 + z[0];
        z[0] = (xb1 + z[1]) - y * k.a[1];
        z[1] = (xin * k.b[2] + z[2]) - y * k.a[2];
        z[2] = (xb3 + z[3]) - y * k.a[3];
        z[3] = xb4 - y * k.a[4];
        *x = y.to_array();
    }
}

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

    /// `N` series of `R×C` matrices, deterministic pseudo-random values in `[-0.5, 0.5)`.
    fn data<const R: usize, const C: usize, const N: usize>(
        n: usize,
    ) -> [Vec<SMatrix<f64, R, C>>; N] {
        std::array::from_fn(|s| {
            (0..n)
                .map(|i| {
                    SMatrix::from_fn(|r, c| {
                        let k = ((i * R + r) * C + c) * N + s;
                        ((k * 7919) % 1000) as f64 * 1e-3 - 0.5
                    })
                })
                .collect()
        })
    }

    /// Every copy of the passes ([`Level`]: AVX-512, AVX, portable, each the processor
    /// has) gives the bits of the portable one on `N` series of `R×C` matrices, whatever
    /// the work buffer held.
    fn agree<const R: usize, const C: usize, const N: usize>() {
        let bw = Butterworth::lowpass(100.0, 6.0).unwrap();
        for n in [13, 61] {
            let x = data::<R, C, N>(n);
            let len = Planes::new(R * C, N).size();
            let mut portable = x.clone();
            let mut work = vec![f64::NAN; len];
            bw.with_level(Level::Portable)
                .filtfilt_in_place_with(portable.each_mut().map(|s| s.as_mut_slice()), &mut work)
                .unwrap();
            assert_ne!(portable, x);
            for level in Level::ALL {
                let mut other = x.clone();
                let mut work = vec![f64::NAN; len + 5];
                bw.with_level(level)
                    .filtfilt_in_place_with(other.each_mut().map(|s| s.as_mut_slice()), &mut work)
                    .unwrap();
                assert_eq!(
                    portable, other,
                    "{level:?}: {R}×{C}, {N} series, {n} frames"
                );
            }
        }
    }

    #[test]
    fn the_avx_and_portable_passes_agree_bit_for_bit() {
        agree::<3, 1, 1>();
        agree::<3, 1, 2>();
        agree::<3, 1, 3>();
        agree::<3, 1, 4>();
        agree::<3, 1, 8>();
        agree::<3, 1, 25>();
        agree::<12, 1, 1>();
        agree::<3, 4, 2>();
        agree::<4, 4, 1>();
    }
}
