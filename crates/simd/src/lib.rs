//! Four `f64` lanes for kid3d's kernels, and the one place where they meet the processor.
//!
//! A kernel is written once, generic over [`Lanes`] (four `f64` with lane-wise IEEE
//! arithmetic: `+ − × ÷ √`, comparisons, selects; never a fused multiply-add), and run
//! through [`dispatch`] (or the [`kernel!`] macro, which writes the call), which picks one
//! of three copies at run time:
//!
//! * AVX-512 (F and VL): the AVX operations on [`Ymm`], compiled with AVX-512 enabled (32
//!   vector registers: fewer spills);
//! * AVX: the same operations on [`Ymm`], compiled with AVX enabled;
//! * portable: [`Arr4`], plain arrays the compiler vectorises as it can.
//!
//! Every copy performs the same IEEE operations in the same order, so a kernel gives the
//! same bits whichever runs: the choice changes speed, not results.
//!
//! # Soundness
//!
//! An AVX instruction on a processor without AVX is undefined behaviour, so no safe code
//! can reach one without proof that the processor has it. The proof is a token: [`Avx`]
//! and [`Avx512`] have a private field and are made only by [`Avx::try_new`] /
//! [`Avx512::try_new`], which detect the feature at run time (or by their `unsafe`
//! constructors). A [`Ymm`] (and its comparison mask [`YmmMask`]) is made only from an
//! [`Avx`] token (or from other `Ymm` values), so holding one proves AVX: its operations
//! are safe methods. The copies compiled for a feature are entered through one trampoline
//! each ([`Avx::run`], [`Avx512::run`]), which takes the token. Every `unsafe` block of kid3d's
//! SIMD lives in this crate's `x86` module (the trampolines, and the intrinsics behind the
//! type invariant of `Ymm`) and `prefetch` module (the cache hint); the [`memory`]
//! module holds the other hint kid3d gives the machine (huge pages for long series, one
//! `madvise`).
//!
//! # Choosing a copy
//!
//! [`Level`] says which copies may run: the best the processor has (the default), at most
//! AVX, or the portable one. It is an ordinary value in the options of the crates' entry
//! points (`kid3d_invdyn::Options::level`, `kid3d_rigid::signal::Butterworth::level`), so
//! a test picks a copy by passing it, and the work sent to other threads carries it.
//!
//! ```
//! use kid3d_simd::{Lanes, Level, kernel};
//!
//! kernel! {
//!     /// `√(a b) + 1` in each lane.
//!     fn root_of_product<L>(t; a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
//!         let (a, b) = (L::from_array(t, a), L::from_array(t, b));
//!         ((a * b).sqrt() + 1.0).to_array()
//!     }
//! }
//!
//! let (a, b) = ([1.0, 2.0, 3.0, 4.0], [4.0, 8.0, 12.0, 0.25]);
//! let best = root_of_product(Level::Best, a, b);
//! // the same bits on every copy
//! assert_eq!(best, root_of_product(Level::Portable, a, b));
//! assert_eq!(best, [3.0, 5.0, 7.0, 2.0]);
//! ```

mod lanes;
pub mod memory;
mod prefetch;
#[cfg(target_arch = "x86_64")]
mod x86;

pub use lanes::{Arr4, Lanes, Portable, WIDTH};
pub use prefetch::Prefetch;
#[cfg(target_arch = "x86_64")]
pub use x86::{Avx, Avx512, Ymm, YmmMask};

/// Which copies of a kernel may run (see the crate docs). Whatever the level, the results
/// are the same bits; only the speed differs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Level {
    /// The best copy the processor runs: AVX-512 where it has AVX-512F and AVX-512VL, else
    /// AVX where it has AVX, else portable. The default.
    #[default]
    Best,
    /// The AVX copy where the processor has AVX, else the portable one.
    Avx,
    /// The portable copy.
    Portable,
}

impl Level {
    /// Every level, best first (for tests that run each copy).
    pub const ALL: [Level; 3] = [Level::Best, Level::Avx, Level::Portable];

    /// The copy that runs at this level on this processor.
    ///
    /// ```
    /// use kid3d_simd::{Isa, Level};
    /// assert_eq!(Level::Portable.isa(), Isa::Portable);
    /// assert!(Level::Best.isa() >= Level::Avx.isa());
    /// ```
    pub fn isa(self) -> Isa {
        #[cfg(target_arch = "x86_64")]
        match self {
            Level::Best if Avx512::try_new().is_some() => return Isa::Avx512,
            Level::Best | Level::Avx if Avx::try_new().is_some() => return Isa::Avx,
            _ => {}
        }
        let _ = self;
        Isa::Portable
    }
}

/// A copy of a kernel, in increasing order of the instructions it uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Isa {
    /// [`Arr4`] compiled for the baseline target.
    Portable,
    /// [`Ymm`] compiled with AVX.
    Avx,
    /// [`Ymm`] compiled with AVX-512F and AVX-512VL.
    Avx512,
}

/// A kernel: work generic over the lane type, given the token its lanes need. [`dispatch`]
/// runs it with the copy a [`Level`] picks; [`kernel!`] writes the type and the call.
pub trait Kernel {
    /// What the kernel returns.
    type Output;
    /// The work with lanes `L`, `t` the proof of the features `L` needs. Mark it
    /// `#[inline(always)]`, so that it is compiled into each copy with that copy's
    /// features (and call lane operations only from `#[inline(always)]` helpers: a closure
    /// or a generic adapter such as `array::map` is compiled without them).
    fn run<L: Lanes>(self, t: L::Token) -> Self::Output;
}

/// Runs `kernel` with the copy `level` picks on this processor ([`Level::isa`]): the one
/// place where the choice is made.
#[inline]
pub fn dispatch<K: Kernel>(level: Level, kernel: K) -> K::Output {
    #[cfg(target_arch = "x86_64")]
    match level {
        Level::Best => {
            if let Some(t) = Avx512::try_new() {
                return t.run(kernel);
            }
            if let Some(t) = Avx::try_new() {
                return t.run(kernel);
            }
        }
        Level::Avx => {
            if let Some(t) = Avx::try_new() {
                return t.run(kernel);
            }
        }
        Level::Portable => {}
    }
    let _ = level;
    kernel.run::<Arr4>(Portable)
}

/// Defines `fn $name(level: Level, args) -> ret` from a body generic over `L: Lanes` with
/// the token `t` of its lanes ([`Kernel`], [`dispatch`]): the arguments are packed, and the
/// body is compiled into each copy and run with the one `level` picks. The arguments are
/// plain `name: Type` pairs (references with elided lifetimes are fine); the token's name
/// comes first, before a semicolon.
///
/// ```
/// use kid3d_simd::{Lanes, Level, kernel};
/// kernel! {
///     /// Doubles every value of `x` four at a time (`x.len()` a multiple of 4).
///     pub fn double<L>(t; x: &mut [f64]) {
///         for i in (0..x.len()).step_by(4) {
///             (L::load(t, x, i) * 2.0).store(x, i);
///         }
///     }
/// }
/// let mut x = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0];
/// double(Level::Best, &mut x);
/// assert_eq!(x[7], 16.0);
/// ```
#[macro_export]
macro_rules! kernel {
    (@out) => { () };
    (@out $ret:ty) => { $ret };
    ($(#[$meta:meta])* $vis:vis fn $name:ident<$l:ident>($t:ident; $($arg:ident : $ty:ty),* $(,)?) $(-> $ret:ty)? $body:block) => {
        $(#[$meta])*
        #[allow(clippy::too_many_arguments)]
        $vis fn $name(level: $crate::Level, $($arg: $ty),*) $(-> $ret)? {
            struct Args<A>(A);
            impl $crate::Kernel for Args<($($ty,)*)> {
                type Output = $crate::kernel!(@out $($ret)?);
                #[inline(always)]
                #[allow(unused_variables, clippy::unused_unit)]
                fn run<$l: $crate::Lanes>(self, $t: <$l as $crate::Lanes>::Token) -> Self::Output {
                    let ($($arg,)*) = self.0;
                    $body
                }
            }
            $crate::dispatch(level, Args(($($arg,)*)))
        }
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    kernel! {
        /// An expression of every operation, in lanes.
        fn expression<L>(t; a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
            let (a, b) = (L::from_array(t, a), L::from_array(t, b));
            let r = ((a * b - a / b) + a * 2.0).abs().sqrt() - (-b);
            let r = L::select(a.lt(b), r, L::select(b.lt(a), b, a));
            (r + (r * 0.5).floor() / 4.0 - 1.0).to_array()
        }
    }

    kernel! {
        /// The lane type the dispatch picked.
        fn picked<L>(t;) -> &'static str {
            std::any::type_name::<L>()
        }
    }

    fn scalar(x: f64, y: f64) -> f64 {
        let r = ((x * y - x / y) + x * 2.0).abs().sqrt() - (-y);
        let r = if x < y {
            r
        } else if y < x {
            y
        } else {
            x
        };
        r + (r * 0.5).floor() / 4.0 - 1.0
    }

    #[test]
    fn every_copy_rounds_as_the_scalars() {
        let a = [1.1, -2.3, 3.7, 1e-3];
        let b = [0.3, 7.9, -0.2, 5.5];
        for level in Level::ALL {
            let got = expression(level, a, b);
            for l in 0..WIDTH {
                let s = scalar(a[l], b[l]);
                assert_eq!(got[l].to_bits(), s.to_bits(), "{level:?}, lane {l}");
            }
        }
    }

    #[test]
    fn the_levels_pick_the_copies() {
        assert!(picked(Level::Portable).ends_with("Arr4"));
        assert_eq!(Level::Portable.isa(), Isa::Portable);
        #[cfg(target_arch = "x86_64")]
        {
            let avx = Avx::try_new().is_some();
            let avx512 = Avx512::try_new().is_some();
            assert_eq!(avx, std::arch::is_x86_feature_detected!("avx"));
            assert_eq!(
                avx512,
                std::arch::is_x86_feature_detected!("avx512f")
                    && std::arch::is_x86_feature_detected!("avx512vl")
            );
            let want = |on: bool| if on { "Ymm" } else { "Arr4" };
            assert!(picked(Level::Avx).ends_with(want(avx)));
            assert!(picked(Level::Best).ends_with(want(avx)));
            let isa = |a: bool, b: bool, i: Isa| {
                if a {
                    i
                } else if b {
                    Isa::Avx
                } else {
                    Isa::Portable
                }
            };
            assert_eq!(Level::Best.isa(), isa(avx512, avx, Isa::Avx512));
            assert_eq!(Level::Avx.isa(), isa(avx, false, Isa::Avx));
        }
    }

    #[test]
    fn masks_and_shuffles_are_the_same_on_every_copy() {
        kernel! {
            fn shuffles<L>(t; s: &[f64; 12]) -> ([f64; 12], [[f64; 4]; 4], [bool; 4], bool) {
                let xyz = L::load_xyz(t, s);
                let mut back = [0.0; 12];
                L::store_xyz(xyz, &mut back);
                let m = L::transpose4([
                    L::load(t, s, 0),
                    L::load(t, s, 4),
                    L::load(t, s, 8),
                    L::from_fn(t, |l| l as f64),
                ]);
                let mask = L::and(xyz[0].lt(xyz[1]), L::splat(t, 0.0).lt(xyz[2]));
                (back, m.map(|x| x.to_array()), L::mask_array(mask), L::all(mask))
            }
        }
        let s: [f64; 12] = std::array::from_fn(|i| (i as f64 * 0.7).sin());
        let portable = shuffles(Level::Portable, &s);
        assert_eq!(portable.0, s);
        assert_eq!(portable.1[1], [s[1], s[5], s[9], 1.0]);
        // x₀ y₀ z₀ x₁ … : lane l of x is s[3l]
        let want: [bool; 4] =
            std::array::from_fn(|l| s[3 * l] < s[3 * l + 1] && s[3 * l + 2] > 0.0);
        assert_eq!(portable.2, want);
        for level in Level::ALL {
            assert_eq!(shuffles(level, &s), portable, "{level:?}");
        }
    }
}
