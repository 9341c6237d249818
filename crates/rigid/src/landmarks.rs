//! Rigid-body kinematics from landmark motion, after H.J. Sommer III's `lm2kin3d`.
//!
//! At one instant, the positions `rₖ`, velocities `ṙₖ`, accelerations `r̈ₖ` and jerks `r⃛ₖ`
//! of `K` landmarks `k` of one rigid body, each with a weight `fₖ ≥ 0` (`fₖ = 0`: landmark not
//! available at this instant, its data are never read), give the angular velocity `ω`,
//! acceleration `α = ω̇` and jerk `ζ = ω̈` of the body by weighted least squares, and from them
//! the instantaneous screw axis (ISA), the instantaneous acceleration pole (IAP), the
//! instantaneous jerk pole (IJP) and the second-order screw axis (the motion of the ISA along
//! its axode). [`landmark_kinematics`] does one instant, [`landmark_kinematics_batch`] a time
//! series in parallel.
//!
//! # Method (Sommer's notes; Sommer 1992; Angeles 1986)
//!
//! With `F = Σ fₖ` and weighted means `r̄ = Σ fₖ rₖ / F` (likewise `v̄`, `ā`, `j̄` for the
//! velocities, accelerations and jerks), the centred positions `pₖ = rₖ − r̄` give
//!
//! ```text
//! X = Σ fₖ pₖ pₖᵀ / F            (second moment of the landmarks about their centroid)
//! M = tr(X) I − X                 (their inertia tensor for masses fₖ / F)
//! ```
//!
//! For a rigid body every landmark satisfies `ṙₖ = v̄ + ω × pₖ`,
//! `r̈ₖ = ā + (α̃ + ω̃²) pₖ` and `r⃛ₖ = j̄ + η pₖ` (`ã` is the skew matrix of `a`,
//! `ã b = a × b`), with
//!
//! ```text
//! β = α̃ + ω̃²
//! η = dβ/dt + β ω̃ = ζ̃ + 2 α̃ ω̃ + ω̃ α̃ + ω̃³
//! ```
//!
//! Sommer's `[V] = Σ fₖ ṙₖ pₖᵀ / F` has the antisymmetric part `vee(V − Vᵀ) = Σ fₖ pₖ × ṙₖ / F`
//! (the angular momentum of the landmarks about their centroid), and
//! `vee(ω̃ X + X ω̃) = M ω`. The three rates are therefore the solutions of
//!
//! ```text
//! M ω = Σ fₖ pₖ × (ṙₖ − v̄) / F
//! M α = Σ fₖ pₖ × (r̈ₖ − ā) / F + ω × (X ω)            (= vee(B − Bᵀ), B = A − ω̃² X)
//! M ζ = Σ fₖ pₖ × (r⃛ₖ − j̄) / F − vee(N X − X Nᵀ),     N = η − ζ̃   (= vee(H − Hᵀ))
//! ```
//!
//! which are exact for rigid data and the least-squares fit otherwise. With
//! `ã b̃ = b aᵀ − (a · b) I` and `ω̃³ = −|ω|² ω̃`, `N = 2 ω αᵀ + α ωᵀ − 3 (α · ω) I − |ω|² ω̃`,
//! so `vee(N X − X Nᵀ) = 2 (X α) × ω + (X ω) × α − |ω|² M ω` and
//! `ζ = M⁻¹ (Σ fₖ pₖ × (r⃛ₖ − j̄) / F − 2 (X α) × ω − (X ω) × α) + |ω|² ω`, which is how it is
//! computed (no 3 × 3 products). Subtracting the means inside the cross products changes
//! nothing mathematically (`Σ fₖ pₖ = 0`) and removes the rounding error of a large common
//! translation.
//!
//! # Derived quantities (all in the global frame of the data)
//!
//! * ISA, `u = ω / |ω|`: point at the foot of the perpendicular from the centroid
//!   `r_ISA = r̄ + ω × v̄ / |ω|²`, sliding speed `ṡ = u · v̄`, sliding velocity `ṡ u`; every body
//!   point moves as `ṙ = ṡ u + ω × (r − r_ISA)`. For a pure translation (`ω = 0`, the
//!   listing's special case) `r_ISA = r̄` and the sliding velocity is `v̄`, along
//!   `u = v̄ / |v̄|` (no direction for a body at rest).
//! * IAP: the acceleration field is `r̈(r) = ā + β (r − r̄)` and `det β = −|ω × α|²`. In the
//!   general case (`ω × α ≠ 0`) the pole `r_IAP = r̄ − β⁻¹ ā` is the one body point of zero
//!   acceleration. When `ω ∥ α` (one of them zero, or both parallel) but not both zero, `β`
//!   annihilates the common direction `e` and is invertible on the plane normal to it: the
//!   points of least acceleration form a line along `e`; the pole is its point nearest the
//!   centroid, `r_IAP = r̄ + (α_e e × ā + |ω|² ā⊥) / (α_e² + |ω|⁴)` with `α_e = e · α`,
//!   `ā⊥ = ā − (e · ā) e`, and its acceleration is `(e · ā) e`. For `ω = 0`, `α ≠ 0` this is
//!   `r̄ + α × ā / |α|²`; for `ω ≠ 0`, `α = 0` it is `r̄ + ā⊥ / |ω|²`; for `ω ∥ α`, both
//!   non-zero, it is the listing's `r̄ + (|ω|² I − α̃)⁻¹ ā⊥`. When `ω = α = 0` the field is
//!   uniform: `r_IAP = r̄` with the acceleration `ā` there. These are the listing's special
//!   cases 1 to 4, and each is the least-squares pole `r̄ − β⁺ ā` (`β⁺` the pseudo-inverse).
//! * IJP: the jerk field is `r⃛(r) = j̄ + η (r − r̄)`; the pole is `r_IJP = r̄ − η⁺ j̄` with the
//!   jerk `(I − η η⁺) j̄` there (`η⁺` = `η⁻¹` when `η` is regular, the pseudo-inverse with the
//!   singular values below the tolerance dropped otherwise). `η` is singular whenever `α = 0`:
//!   then `η = (ζ − |ω|² ω)~` and the jerk field is itself a screw field whose pole is a line.
//!   A uniform jerk field (`η = 0`) has `r_IJP = r̄` and the jerk `j̄`, as the IAP of a
//!   uniform acceleration field.
//! * Second-order screw axis (`ω ≠ 0`): `Ω = ω × α / |ω|²` (the rotation rate of the
//!   ISA, `Ω = u × u̇`), the zero vector when `ω ∥ α`; for `Ω ≠ 0`, `t = Ω / |Ω|`. The ISA moves as a line by a screw about the axis of
//!   direction `t` through the central point `c = r_ISA + d u` (the striction point of the ISA
//!   on its fixed axode), with `d = t · r̈(r_ISA) / (|ω| |Ω|)` (the notes' `d = tᵀ β (r_IAP −
//!   r_ISA) / (tᵀ β u)`, which is the same number) and sliding velocity `Ṡ t`,
//!   `Ṡ = t · (ω × r̈(c)) / |ω|² − ṡ |Ω| / |ω|`.
//!
//! # Tolerances and degenerate motions
//!
//! Every threshold is relative to the data's own scale, so a motion and the same motion in
//! other units of length and time give correspondingly scaled answers and the same special
//! cases (see [`LandmarkTolerances`]). The special motions have the answers the listing
//! defines (above); only what the listing itself leaves undefined is `None`, never NaN: the
//! second-order screw when `ω = 0` (it divides by `|ω|²`), its central point and sliding
//! velocity when `Ω = 0` (`ω ∥ α`: they divide by `|Ω|`), and the ISA's direction of a body
//! at rest. Data so large that a result overflows are [`LandmarkError::Overflow`].
//!
//! # Differences from the published listing
//!
//! * The jerk pole uses the mean jerk `j̄` (the listing passes the whole `3 × n` jerk array).
//! * The `ω ≠ 0, α = 0` pole is `r̄ + ā⊥ / |ω|²` (the listing's `/ w*w` divides and multiplies
//!   by `|ω|`).
//! * Landmarks of weight 0 are skipped, not multiplied by 0, so NaN placeholders cannot leak.
//! * The fixed threshold `1e-14` (and the absolute `|det β|` test) is replaced by the relative
//!   tests of [`LandmarkTolerances`]. Where the listing divides by zero (the second-order
//!   block with `ω = 0`, its `t = Ω / |Ω|` with `Ω = 0`) kid3d gives `None`; where it
//!   inverts a singular `η`, the pseudo-inverse pole (the listing's own rule for the IAP's
//!   special cases).
//! * Typesetting slips of the notes: `[J]` is built from the jerks `r⃛ₖ` (printed `r̈ₖ`), and
//!   the last term of the `Ṡ` equation is the ISA sliding speed `ṡ` (printed `Ṡ`), as in the
//!   listing.
//!
//! # References
//!
//! * H.J. Sommer III, *Three-Dimensional Experimental Kinematics* (course notes) and
//!   `lm2kin3d.m` / `t_lm2kin3d.m` (HJSIII, 14.01.14), with the CRSP and RSUR examples.
//! * H.J. Sommer III (1992), Determination of first and second order instant screw parameters
//!   from landmark trajectories, *ASME J. Mech. Des.* 114(2):274–282.
//! * J. Angeles (1986), Automatic computation of the screw parameters of rigid-body motions,
//!   Part II: infinitesimally-separated positions, *ASME J. Dyn. Syst. Meas. Control*
//!   108:39–43.
//! * O. Bottema, B. Roth (1979), *Theoretical Kinematics*, North-Holland (axodes, poles).
//!
//! # Example
//!
//! A body spinning at 2 rad/s about the vertical line through `(1, 2, 0)` while sliding up it
//! at 0.5 (uniform screw motion, so `α = ζ = 0`):
//!
//! ```
//! use approx::assert_relative_eq;
//! use kid3d_rigid::landmarks::landmark_kinematics;
//! use nalgebra::Vector3;
//!
//! let omega = Vector3::new(0.0, 0.0, 2.0);
//! let on_axis = Vector3::new(1.0, 2.0, 0.0);
//! let slide = Vector3::new(0.0, 0.0, 0.5);
//! let r = [
//!     Vector3::new(0.0, 0.0, 0.0),
//!     Vector3::new(1.0, 0.0, 0.0),
//!     Vector3::new(0.0, 1.0, 0.0),
//!     Vector3::new(0.0, 0.0, 1.0),
//! ];
//! let rd = r.map(|r| slide + omega.cross(&(r - on_axis)));
//! let rdd = r.map(|r| omega.cross(&omega.cross(&(r - on_axis))));
//! let rddd = r.map(|r| omega.cross(&omega.cross(&omega.cross(&(r - on_axis)))));
//!
//! let kin = landmark_kinematics(&[1.0; 4], &r, &rd, &rdd, &rddd)?;
//! assert_relative_eq!(kin.omega, omega, epsilon = 1e-12);
//! let isa = kin.isa;
//! // foot of the perpendicular from the centroid (0.25, 0.25, 0.25) to the axis
//! assert_relative_eq!(isa.point, Vector3::new(1.0, 2.0, 0.25), epsilon = 1e-12);
//! assert_relative_eq!(isa.sliding_velocity, slide, epsilon = 1e-12);
//! assert_relative_eq!(kin.alpha.norm(), 0.0, epsilon = 1e-12);
//! // ω ∥ α: the ISA does not turn (Ω = 0), so the second-order axis has no central point
//! let so = kin.second_order.expect("ω ≠ 0");
//! assert_eq!(so.omega, Vector3::zeros());
//! assert!(so.central_point.is_none() && so.sliding_velocity.is_none());
//! // the points of least acceleration are the axis itself
//! assert_relative_eq!(kin.iap.point, Vector3::new(1.0, 2.0, 0.25), epsilon = 1e-12);
//! assert_relative_eq!(kin.iap.value.norm(), 0.0, epsilon = 1e-12);
//! # Ok::<(), kid3d_rigid::landmarks::LandmarkError>(())
//! ```

use std::fmt;

use nalgebra::{Matrix3, Unit, Vector3};
use rayon::prelude::*;
use thiserror::Error;

/// Which input array of [`LandmarkInput`] an error refers to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum LandmarkField {
    /// The landmark weights `fₖ`.
    Weights,
    /// The landmark positions `rₖ`.
    Positions,
    /// The landmark velocities `ṙₖ`.
    Velocities,
    /// The landmark accelerations `r̈ₖ`.
    Accelerations,
    /// The landmark jerks `r⃛ₖ`.
    Jerks,
}

impl fmt::Display for LandmarkField {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Weights => "weights",
            Self::Positions => "positions",
            Self::Velocities => "velocities",
            Self::Accelerations => "accelerations",
            Self::Jerks => "jerks",
        })
    }
}

/// Invalid input to the landmark kinematics; one variant per cause. Landmark indices are
/// 0-based and, in a batch, counted within the instant (the instant is the index of the
/// result).
#[derive(Debug, Clone, Copy, PartialEq, Error)]
#[non_exhaustive]
pub enum LandmarkError {
    /// An input array does not have the length the others require.
    #[error("{input} has {got} entries, expected {expected}")]
    ShapeMismatch {
        /// The array at fault.
        input: LandmarkField,
        /// The length required: the number of weights, or for the weights of a batch the
        /// largest multiple of the landmark count not above `got`.
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// A weight is negative, NaN or infinite.
    #[error("weight of landmark {landmark} is {weight}; weights must be finite and non-negative")]
    InvalidWeight {
        /// The landmark.
        landmark: usize,
        /// The weight given.
        weight: f64,
    },
    /// A landmark with positive weight has a NaN or infinite coordinate.
    #[error("non-finite value in the {input} of landmark {landmark}")]
    NonFinite {
        /// The landmark.
        landmark: usize,
        /// The array holding the value.
        input: LandmarkField,
    },
    /// Fewer than three landmarks have a positive weight.
    #[error("only {positive} landmarks have a positive weight; at least 3 are needed")]
    TooFewLandmarks {
        /// Number of landmarks with positive weight.
        positive: usize,
    },
    /// A result is NaN or infinite although the data are finite: the data's magnitudes
    /// overflow double precision in the rates or the poles.
    #[error("the {what} overflows double precision (data too large)")]
    Overflow {
        /// The first output that overflowed.
        what: &'static str,
    },
    /// The landmarks with positive weight are collinear or coincident: their isotropy
    /// `27 det(M) / tr(M)³` is below [`LandmarkTolerances::min_isotropy`].
    #[error(
        "landmarks are collinear or coincident (isotropy {isotropy:.3e} below {min_isotropy:.1e})"
    )]
    Collinear {
        /// Isotropy found (0 for coincident landmarks).
        isotropy: f64,
        /// The tolerance used.
        min_isotropy: f64,
    },
}

/// Dimensionless tolerances of the landmark kinematics.
///
/// * Geometry. The isotropy `q = 27 det(M) / tr(M)³` of the landmark set lies in `[0, 1]`: 1
///   for an isotropic set (cube corners, regular tetrahedron; an equilateral triangle has
///   0.84), 0 for collinear or coincident landmarks. It brackets the condition number of `M`:
///   `1 / (2q) ≤ cond(M) ≤ 27 / q`. Landmarks with `q < min_isotropy` are rejected as
///   [`LandmarkError::Collinear`]. Default `1e-9`.
/// * Motion. With the RMS landmark radius `ρ = √tr(X)`, the RMS landmark speed, acceleration
///   and jerk `S_v`, `S_r̈`, `S_r⃛` (`S_v² = Σ fₖ |ṙₖ|² / F`, …), and `τ = zero_rate / q` (the
///   rounding error of the rates grows with `cond(M) ≤ 27 / q`), a rate is zero when its
///   contribution to the landmark data is below `τ` times the data's own scale, the scales
///   being what the rounding error of each rate is proportional to:
///   - `ω = 0` when `|ω| ρ ≤ τ S_v`, and then the translation `v̄ = 0` (a body at rest, no
///     ISA direction) when `|v̄| ≤ τ S_v`;
///   - `α = 0` when `|α| ρ ≤ τ S_a`, `S_a² = S_r̈² + |ω|² S_v²`;
///   - `ω ∥ α` (`β` singular, `Ω = 0`) when
///     `|ω × α| ρ ≤ τ √(|ω|² S_a² + |α|² S_v²)`;
///   - a singular value `σ` of `η` is zero when `σ ρ ≤ τ S_j`,
///     `S_j² = S_r⃛² + |ω|² S_a² + |α|² S_v²` (all of them zero: uniform jerk field, no IJP).
///
///   Default `zero_rate = 1e-12` (about 4500 ε).
///
/// All tests are homogeneous in the units of length and time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LandmarkTolerances {
    min_isotropy: f64,
    zero_rate: f64,
}

impl LandmarkTolerances {
    /// Default of [`min_isotropy`](Self::min_isotropy).
    pub const DEFAULT_MIN_ISOTROPY: f64 = 1e-9;
    /// Default of [`zero_rate`](Self::zero_rate).
    pub const DEFAULT_ZERO_RATE: f64 = 1e-12;

    /// The defaults: `min_isotropy = 1e-9`, `zero_rate = 1e-12`.
    pub const fn new() -> Self {
        Self {
            min_isotropy: Self::DEFAULT_MIN_ISOTROPY,
            zero_rate: Self::DEFAULT_ZERO_RATE,
        }
    }

    /// Sets the least isotropy `27 det(M) / tr(M)³` accepted.
    ///
    /// # Panics
    /// If `min_isotropy` is not in `[0, 1]` (NaN included).
    #[must_use]
    pub fn with_min_isotropy(mut self, min_isotropy: f64) -> Self {
        assert!(
            (0.0..=1.0).contains(&min_isotropy),
            "min_isotropy must be in [0, 1], got {min_isotropy}"
        );
        self.min_isotropy = min_isotropy;
        self
    }

    /// Sets the relative threshold below which a rate counts as zero (before division by the
    /// isotropy).
    ///
    /// # Panics
    /// If `zero_rate` is negative, NaN or infinite.
    #[must_use]
    pub fn with_zero_rate(mut self, zero_rate: f64) -> Self {
        assert!(
            zero_rate.is_finite() && zero_rate >= 0.0,
            "zero_rate must be finite and non-negative, got {zero_rate}"
        );
        self.zero_rate = zero_rate;
        self
    }

    /// Least isotropy accepted.
    pub const fn min_isotropy(&self) -> f64 {
        self.min_isotropy
    }

    /// Relative threshold for zero rates.
    pub const fn zero_rate(&self) -> f64 {
        self.zero_rate
    }
}

impl Default for LandmarkTolerances {
    fn default() -> Self {
        Self::new()
    }
}

/// Landmark data, borrowed: for one instant, `K` entries in each slice; for a batch,
/// `T × K` entries, instant-major (entry `t K + k` is landmark `k` at instant `t`).
///
/// Units are free but must be consistent (length `L`, time `T`): positions in `L`,
/// velocities `L/T`, accelerations `L/T²`, jerks `L/T³`. Pass zeros for derivatives you do
/// not have; the outputs that depend on them are then those of a motion with zero
/// acceleration or jerk.
#[derive(Debug, Clone, Copy)]
pub struct LandmarkInput<'a> {
    /// Weights `fₖ ≥ 0`; 0 marks a landmark missing at that instant (its data are ignored and
    /// may be NaN).
    pub weights: &'a [f64],
    /// Positions `rₖ`.
    pub positions: &'a [Vector3<f64>],
    /// Velocities `ṙₖ`.
    pub velocities: &'a [Vector3<f64>],
    /// Accelerations `r̈ₖ`.
    pub accelerations: &'a [Vector3<f64>],
    /// Jerks `r⃛ₖ`.
    pub jerks: &'a [Vector3<f64>],
}

impl<'a> LandmarkInput<'a> {
    /// Bundles the five slices (Sommer's `f, r, rd, rdd, rddd`).
    pub const fn new(
        weights: &'a [f64],
        positions: &'a [Vector3<f64>],
        velocities: &'a [Vector3<f64>],
        accelerations: &'a [Vector3<f64>],
        jerks: &'a [Vector3<f64>],
    ) -> Self {
        Self {
            weights,
            positions,
            velocities,
            accelerations,
            jerks,
        }
    }

    /// Checks that every data slice has as many entries as there are weights.
    fn check_lengths(&self) -> Result<(), LandmarkError> {
        let expected = self.weights.len();
        for (input, got) in [
            (LandmarkField::Positions, self.positions.len()),
            (LandmarkField::Velocities, self.velocities.len()),
            (LandmarkField::Accelerations, self.accelerations.len()),
            (LandmarkField::Jerks, self.jerks.len()),
        ] {
            if got != expected {
                return Err(LandmarkError::ShapeMismatch {
                    input,
                    expected,
                    got,
                });
            }
        }
        Ok(())
    }

    /// The sub-input of instant `t` of a batch of `k` landmarks per instant.
    fn instant(&self, t: usize, k: usize) -> Self {
        let s = t * k..(t + 1) * k;
        Self {
            weights: &self.weights[s.clone()],
            positions: &self.positions[s.clone()],
            velocities: &self.velocities[s.clone()],
            accelerations: &self.accelerations[s.clone()],
            jerks: &self.jerks[s],
        }
    }
}

/// Instantaneous screw axis (ISA): the line of body points whose velocity is parallel to `ω`.
///
/// Every body point moves as `ṙ(r) = ṡ u + ω × (r − point)`. For a pure translation
/// (`ω = 0`) it is Sommer's special case: the point is the landmark centroid and the sliding
/// velocity the translation velocity `v̄`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScrewAxis {
    /// Foot of the perpendicular from the landmark centroid, `r̄ + ω × v̄ / |ω|²` (`rISA`);
    /// the centroid `r̄` itself when `ω = 0`.
    pub point: Vector3<f64>,
    /// Unit direction `u = ω / |ω|`; when `ω = 0` the direction of the translation,
    /// `v̄ / |v̄|` (the listing's `u`), and `None` for a body at rest (`ω = 0`, `v̄ = 0`).
    pub direction: Option<Unit<Vector3<f64>>>,
    /// Sliding velocity along the axis, `(u · v̄) u` (`sISA`), in `L/T`; `v̄` when `ω = 0`.
    pub sliding_velocity: Vector3<f64>,
}

/// A pole of the acceleration or jerk field: the body point of least acceleration (jerk)
/// nearest the landmark centroid, and the acceleration (jerk) of the body point there.
///
/// `value` is zero in the general case where the pole is unique; otherwise the least
/// acceleration (jerk) is reached on a line through `point` and `value` is what is left, and
/// for a uniform field (`ω = α = 0`; `η = 0`) `point` is the centroid and `value` the mean
/// acceleration (jerk), Sommer's convention for a pure translation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pole {
    /// Location of the pole (`rIAP` or `rIJP`), in `L`.
    pub point: Vector3<f64>,
    /// Acceleration (`rdd_at_IAP`, `L/T²`) or jerk (`rddd_at_IJP`, `L/T³`) of the body point at
    /// the pole.
    pub value: Vector3<f64>,
}

/// Second-order screw axis: the instantaneous screw by which the ISA moves (as a line) along
/// its axodes. Defined whenever `ω ≠ 0`; when `ω ∥ α` (`ω × α = 0`, `α = 0` included) the
/// ISA does not turn, `Ω` is the zero vector and the axis itself (its central point and the
/// sliding along it) does not exist.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SecondOrderAxis {
    /// `Ω = ω × α / |ω|²` (`OMEGA_vec`), rotation rate of the ISA about this axis, in `rad/T`;
    /// its direction `t = Ω / |Ω|` is the axis direction, normal to the ISA. Exactly zero when
    /// `ω ∥ α`.
    pub omega: Vector3<f64>,
    /// Central point `c = r_ISA + d u` where the axis meets the ISA (striction point of the
    /// ISA on its fixed axode), `d = t · r̈(r_ISA) / (|ω| |Ω|)`; `None` when `Ω = 0`.
    pub central_point: Option<Vector3<f64>>,
    /// Sliding velocity `Ṡ t` of the ISA along the axis (`Sd_vec`), in `L/T`,
    /// `Ṡ = t · (ω × r̈(c)) / |ω|² − ṡ |Ω| / |ω|`; `None` when `Ω = 0`.
    pub sliding_velocity: Option<Vector3<f64>>,
}

/// Kinematics of a rigid body at one instant, from [`landmark_kinematics`].
///
/// The flat accessors (`isa_point`, `iap_acceleration`, …) give the fields under the names of
/// the Python interface.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct LandmarkKinematics {
    /// Weighted centroid `r̄` of the landmarks, in `L`.
    pub centroid: Vector3<f64>,
    /// Angular velocity `ω`, `M ω = Σ fₖ pₖ × (ṙₖ − v̄) / F`, in `rad/T` (`w_vec`).
    pub omega: Vector3<f64>,
    /// Instantaneous screw axis (for a pure translation, `ω = 0`: the centroid and `v̄`).
    pub isa: ScrewAxis,
    /// Angular acceleration `α`, `M α = Σ fₖ pₖ × (r̈ₖ − ā) / F + ω × X ω`, in `rad/T²`
    /// (`wd_vec`).
    pub alpha: Vector3<f64>,
    /// Instantaneous acceleration pole (for `ω = α = 0`: the centroid and `ā`).
    pub iap: Pole,
    /// Angular jerk `ζ = ω̈`, `M ζ = Σ fₖ pₖ × (r⃛ₖ − j̄) / F − vee(N X − X Nᵀ)`, in `rad/T³`
    /// (`wdd_vec`).
    pub jerk: Vector3<f64>,
    /// Instantaneous jerk pole (for a uniform jerk field, `η = 0`: the centroid and `j̄`).
    pub ijp: Pole,
    /// Second-order screw axis; `None` when `ω = 0` (the listing divides by `|ω|²`).
    pub second_order: Option<SecondOrderAxis>,
}

impl LandmarkKinematics {
    /// ISA point `r_ISA` (Python `isa_point`).
    pub fn isa_point(&self) -> Vector3<f64> {
        self.isa.point
    }

    /// ISA direction `u` (Python `isa_direction`); `None` for a body at rest.
    pub fn isa_direction(&self) -> Option<Vector3<f64>> {
        self.isa.direction.map(Unit::into_inner)
    }

    /// ISA sliding velocity `ṡ u` (Python `isa_sliding_velocity`).
    pub fn isa_sliding_velocity(&self) -> Vector3<f64> {
        self.isa.sliding_velocity
    }

    /// Acceleration pole `r_IAP` (Python `iap_point`).
    pub fn iap_point(&self) -> Vector3<f64> {
        self.iap.point
    }

    /// Acceleration of the body point at the IAP (Python `iap_acceleration`).
    pub fn iap_acceleration(&self) -> Vector3<f64> {
        self.iap.value
    }

    /// Jerk pole `r_IJP` (Python `ijp_point`).
    pub fn ijp_point(&self) -> Vector3<f64> {
        self.ijp.point
    }

    /// Jerk of the body point at the IJP (Python `ijp_jerk`).
    pub fn ijp_jerk(&self) -> Vector3<f64> {
        self.ijp.value
    }

    /// `Ω = ω × α / |ω|²` of the second-order screw (Python `second_order_axis`); `None`
    /// when `ω = 0`.
    pub fn second_order_axis(&self) -> Option<Vector3<f64>> {
        self.second_order.map(|s| s.omega)
    }

    /// Central point `c` of the second-order screw (Python `central_point`); `None` when
    /// `Ω = 0`.
    pub fn central_point(&self) -> Option<Vector3<f64>> {
        self.second_order.and_then(|s| s.central_point)
    }

    /// Sliding velocity `Ṡ t` along the second-order screw (Python
    /// `second_order_sliding_velocity`); `None` when `Ω = 0`.
    pub fn second_order_sliding_velocity(&self) -> Option<Vector3<f64>> {
        self.second_order.and_then(|s| s.sliding_velocity)
    }
}

/// Rigid-body kinematics at one instant from `K` landmarks, with the default
/// [`LandmarkTolerances`] (Sommer's `lm2kin3d(f, r, rd, rdd, rddd)`).
///
/// Solves `M ω = Σ fₖ pₖ × (ṙₖ − v̄) / F`, `M α = Σ fₖ pₖ × (r̈ₖ − ā) / F + ω × X ω`,
/// `M ζ = Σ fₖ pₖ × (r⃛ₖ − j̄) / F − vee(N X − X Nᵀ)` and derives the ISA, the IAP, the IJP and
/// the second-order screw axis as described in the [module documentation](self). No heap
/// allocation.
///
/// # Errors
/// [`LandmarkError::ShapeMismatch`] if the slices differ in length,
/// [`LandmarkError::InvalidWeight`] for a negative or non-finite weight,
/// [`LandmarkError::NonFinite`] for NaN or infinite data at a landmark of positive weight,
/// [`LandmarkError::TooFewLandmarks`] if fewer than three weights are positive,
/// [`LandmarkError::Collinear`] if those landmarks are collinear or coincident.
///
/// # Example
/// A cube of side 2 centred at `(10, 0, 9)` spinning at `ω` about its centre, which moves
/// at `v₀`: every landmark's velocity is `v₀ + ω × (r − c)`, and `ω` comes back.
/// ```
/// use approx::assert_relative_eq;
/// use kid3d_rigid::landmarks::landmark_kinematics;
/// use nalgebra::Vector3;
///
/// let v = |x: f64, y: f64, z: f64| Vector3::new(x, y, z);
/// let (c, v0, omega) = (v(10., 0., 9.), v(0.5, -1.0, 0.2), v(0.4, -3.5, 2.5));
/// let r = [v(11., 1., 10.), v(9., 1., 10.), v(9., -1., 10.), v(11., -1., 10.),
///          v(11., 1., 8.), v(9., 1., 8.), v(9., -1., 8.), v(11., -1., 8.)];
/// let rd = r.map(|r| v0 + omega.cross(&(r - c)));
/// let zero = [Vector3::zeros(); 8];
/// let kin = landmark_kinematics(&[1.0; 8], &r, &rd, &zero, &zero)?;
/// assert_relative_eq!(kin.omega, omega, epsilon = 1e-12);
/// # Ok::<(), kid3d_rigid::landmarks::LandmarkError>(())
/// ```
pub fn landmark_kinematics(
    weights: &[f64],
    r: &[Vector3<f64>],
    rd: &[Vector3<f64>],
    rdd: &[Vector3<f64>],
    rddd: &[Vector3<f64>],
) -> Result<LandmarkKinematics, LandmarkError> {
    landmark_kinematics_with(
        &LandmarkInput::new(weights, r, rd, rdd, rddd),
        &LandmarkTolerances::new(),
    )
}

/// [`landmark_kinematics`] with explicit tolerances.
///
/// # Errors
/// As [`landmark_kinematics`].
pub fn landmark_kinematics_with(
    input: &LandmarkInput<'_>,
    tol: &LandmarkTolerances,
) -> Result<LandmarkKinematics, LandmarkError> {
    input.check_lengths()?;
    solve_instant(input, tol)
}

/// Landmark kinematics of a time series, instants in parallel (rayon).
///
/// `input` holds `T × K` entries per slice, instant-major: entry `t K + k` of each slice is
/// landmark `k` (`k < landmarks`) at instant `t`, so an array of shape `(T, K, 3)` in C order
/// is the same memory as the `Vector3<f64>` slice. Weights are per instant (a landmark may be
/// missing at some instants only). Result `t` is that of [`landmark_kinematics_with`] on
/// instant `t`: one bad instant gives its own error and does not affect the others.
///
/// # Errors
/// The outer `Err` is for the batch as a whole: [`LandmarkError::TooFewLandmarks`] if
/// `landmarks == 0`, [`LandmarkError::ShapeMismatch`] if the number of weights is not a
/// multiple of `landmarks` or the slices differ in length.
///
/// # Example
/// ```
/// use kid3d_rigid::landmarks::{landmark_kinematics_batch, LandmarkInput, LandmarkTolerances};
/// use nalgebra::Vector3;
///
/// // two instants of three landmarks, the second with a missing landmark
/// let r = [Vector3::x(), Vector3::y(), Vector3::z(), Vector3::x(), Vector3::y(), Vector3::z()];
/// let w = [1.0, 1.0, 1.0, 1.0, 0.0, 1.0];
/// let zero = [Vector3::zeros(); 6];
/// let input = LandmarkInput::new(&w, &r, &zero, &zero, &zero);
/// let out = landmark_kinematics_batch(3, &input, &LandmarkTolerances::default())?;
/// assert!(out[0].is_ok());
/// assert!(out[1].is_err()); // only two landmarks left
/// # Ok::<(), kid3d_rigid::landmarks::LandmarkError>(())
/// ```
pub fn landmark_kinematics_batch(
    landmarks: usize,
    input: &LandmarkInput<'_>,
    tol: &LandmarkTolerances,
) -> Result<Vec<Result<LandmarkKinematics, LandmarkError>>, LandmarkError> {
    if landmarks == 0 {
        return Err(LandmarkError::TooFewLandmarks { positive: 0 });
    }
    let n = input.weights.len();
    let instants = n / landmarks;
    if instants * landmarks != n {
        return Err(LandmarkError::ShapeMismatch {
            input: LandmarkField::Weights,
            expected: instants * landmarks,
            got: n,
        });
    }
    input.check_lengths()?;
    Ok((0..instants)
        .into_par_iter()
        .with_min_len(BATCH_MIN_LEN)
        .map(|t| solve_instant(&input.instant(t, landmarks), tol))
        .collect())
}

/// Least number of instants per rayon task (an instant takes 0.1 to 0.5 µs).
const BATCH_MIN_LEN: usize = 256;

#[inline]
fn skew(w: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -w.z, w.y, w.z, 0.0, -w.x, -w.y, w.x, 0.0)
}

/// Adjugate (transposed cofactor matrix) and determinant of a 3 × 3 matrix, so that
/// `m⁻¹ = adj / det`.
#[inline]
fn adjugate(m: &Matrix3<f64>) -> (Matrix3<f64>, f64) {
    let c = |i: usize, j: usize, k: usize, l: usize| m[(i, j)] * m[(k, l)] - m[(i, l)] * m[(k, j)];
    let adj = Matrix3::new(
        c(1, 1, 2, 2),
        c(0, 2, 2, 1),
        c(0, 1, 1, 2),
        c(1, 2, 2, 0),
        c(0, 0, 2, 2),
        c(0, 2, 1, 0),
        c(1, 0, 2, 1),
        c(0, 1, 2, 0),
        c(0, 0, 1, 1),
    );
    let det = m[(0, 0)] * adj[(0, 0)] + m[(0, 1)] * adj[(1, 0)] + m[(0, 2)] * adj[(2, 0)];
    (adj, det)
}

/// `x ≤ bound`, also when either is NaN (after an overflow): the rate then counts as zero
/// and is never divided by.
#[inline]
fn negligible(x: f64, bound: f64) -> bool {
    x.partial_cmp(&bound) != Some(std::cmp::Ordering::Greater)
}

#[inline]
fn finite3(x: &Vector3<f64>) -> bool {
    x.x.is_finite() & x.y.is_finite() & x.z.is_finite()
}

/// The first invalid weight or non-finite datum at a landmark of positive weight, in landmark
/// order (slow path, run only when the fast scan has seen a negative weight or a non-finite
/// sum).
fn first_invalid(input: &LandmarkInput<'_>) -> Result<(), LandmarkError> {
    for (k, &f) in input.weights.iter().enumerate() {
        if !(f.is_finite() && f >= 0.0) {
            return Err(LandmarkError::InvalidWeight {
                landmark: k,
                weight: f,
            });
        }
        if f == 0.0 {
            continue;
        }
        for (input, x) in [
            (LandmarkField::Positions, &input.positions[k]),
            (LandmarkField::Velocities, &input.velocities[k]),
            (LandmarkField::Accelerations, &input.accelerations[k]),
            (LandmarkField::Jerks, &input.jerks[k]),
        ] {
            if !finite3(x) {
                return Err(LandmarkError::NonFinite { landmark: k, input });
            }
        }
    }
    Ok(())
}

/// One instant; the slice lengths are already checked equal.
fn solve_instant(
    input: &LandmarkInput<'_>,
    tol: &LandmarkTolerances,
) -> Result<LandmarkKinematics, LandmarkError> {
    let n = input.weights.len();
    let w = input.weights;
    let (r, v, a, j) = (
        &input.positions[..n],
        &input.velocities[..n],
        &input.accelerations[..n],
        &input.jerks[..n],
    );

    // Pass 1: weighted sums and mean squares. A NaN or infinite weight or datum at a
    // landmark of positive weight makes a sum non-finite (f x with f > 0 keeps x's
    // non-finiteness), so validity is checked on the sums and the offending entry located
    // afterwards, off the fast path.
    let mut non_negative = true;
    let mut positive = 0usize;
    let mut sum_f = 0.0;
    let (mut sr, mut sv, mut sa, mut sj) = (
        Vector3::zeros(),
        Vector3::zeros(),
        Vector3::zeros(),
        Vector3::zeros(),
    );
    let (mut qv, mut qa, mut qj) = (0.0, 0.0, 0.0);
    for k in 0..n {
        let f = w[k];
        non_negative &= f >= 0.0; // false for NaN
        if f > 0.0 {
            let (vk, ak, jk) = (&v[k], &a[k], &j[k]);
            positive += 1;
            sum_f += f;
            sr += f * r[k];
            sv += f * vk;
            sa += f * ak;
            sj += f * jk;
            qv += f * vk.norm_squared();
            qa += f * ak.norm_squared();
            qj += f * jk.norm_squared();
        }
    }
    let sums_finite = sum_f.is_finite() & finite3(&sr) & finite3(&sv) & finite3(&sa) & finite3(&sj);
    if !(non_negative && sums_finite) {
        // Finds the culprit; finds none only if finite data overflowed.
        first_invalid(input)?;
    }
    if positive < 3 {
        return Err(LandmarkError::TooFewLandmarks { positive });
    }
    let inv_f = 1.0 / sum_f;
    let (rm, vm, am, jm) = (sr * inv_f, sv * inv_f, sa * inv_f, sj * inv_f);

    // Pass 2: second moment and the antisymmetric parts, about the means.
    let (mut x00, mut x11, mut x22, mut x01, mut x02, mut x12) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    let (mut hv, mut ha, mut hj) = (Vector3::zeros(), Vector3::zeros(), Vector3::zeros());
    for k in 0..n {
        let f = w[k];
        if f > 0.0 {
            let p = r[k] - rm;
            let fp = f * p;
            x00 += fp.x * p.x;
            x11 += fp.y * p.y;
            x22 += fp.z * p.z;
            x01 += fp.x * p.y;
            x02 += fp.x * p.z;
            x12 += fp.y * p.z;
            hv += fp.cross(&(v[k] - vm));
            ha += fp.cross(&(a[k] - am));
            hj += fp.cross(&(j[k] - jm));
        }
    }
    let x = Matrix3::new(x00, x01, x02, x01, x11, x12, x02, x12, x22) * inv_f;
    hv *= inv_f;
    ha *= inv_f;
    hj *= inv_f;

    // Geometry: M = tr(X) I − X and its isotropy 27 det M / tr(M)³.
    let tr_x = x.trace();
    let m = Matrix3::from_diagonal_element(tr_x) - x;
    let (m_adj, m_det) = adjugate(&m);
    let tr_m = 2.0 * tr_x;
    let isotropy = if tr_x > 0.0 {
        27.0 * m_det / (tr_m * tr_m * tr_m)
    } else {
        0.0
    };
    if !(isotropy > 0.0 && isotropy >= tol.min_isotropy) {
        return Err(LandmarkError::Collinear {
            isotropy,
            min_isotropy: tol.min_isotropy,
        });
    }
    let m_inv = m_adj * (1.0 / m_det);

    // Rates: M ω = h_v, M α = h_a + ω × X ω, and, with vee(N X − X Nᵀ) =
    // 2 (X α) × ω + (X ω) × α − |ω|² M ω, M ζ = h_j − 2 (X α) × ω − (X ω) × α + |ω|² M ω.
    let omega = m_inv * hv;
    let x_omega = x * omega;
    let alpha = m_inv * (ha + omega.cross(&x_omega));
    let w2 = omega.norm_squared();
    let x_alpha = x * alpha;
    let jerk = m_inv * (hj - 2.0 * x_alpha.cross(&omega) - x_omega.cross(&alpha)) + w2 * omega;

    // Scales and the zero tests, squared (see `LandmarkTolerances`).
    let rho2 = tr_x;
    let tau = tol.zero_rate / isotropy;
    let tau2 = tau * tau;
    let a2 = alpha.norm_squared();
    let sv2 = qv * inv_f;
    let sa2 = qa * inv_f + w2 * sv2;
    let sj2 = qj * inv_f + w2 * sa2 + a2 * sv2;
    let omega_zero = negligible(w2 * rho2, tau2 * sv2);
    let alpha_zero = negligible(a2 * rho2, tau2 * sa2);
    let w_x_a = omega.cross(&alpha);
    let parallel = negligible(w_x_a.norm_squared() * rho2, tau2 * (w2 * sa2 + a2 * sv2));
    let wn = w2.sqrt();
    // 1/|ω|², 1/|ω|: used only when ω ≠ 0
    let inv_w2 = 1.0 / w2;
    let inv_wn = wn * inv_w2;

    // Instantaneous screw axis; for a pure translation the listing's special case, the
    // centroid and the translation velocity (its direction unless the body is at rest).
    let isa = if omega_zero {
        let v2 = vm.norm_squared();
        ScrewAxis {
            point: rm,
            direction: (!negligible(v2, tau2 * sv2)).then(|| Unit::new_unchecked(vm / v2.sqrt())),
            sliding_velocity: vm,
        }
    } else {
        let u = Unit::new_unchecked(omega * inv_wn);
        ScrewAxis {
            point: rm + omega.cross(&vm) * inv_w2,
            direction: Some(u),
            sliding_velocity: u.dot(&vm) * u.into_inner(),
        }
    };

    // Acceleration pole: β = α̃ + ω ωᵀ − |ω|² I.
    let beta = skew(&alpha) + omega * omega.transpose() - Matrix3::from_diagonal_element(w2);
    let general_iap = if parallel {
        None
    } else {
        let (adj, det) = adjugate(&beta);
        (det != 0.0).then(|| Pole {
            point: rm - adj * am * (1.0 / det),
            value: Vector3::zeros(),
        })
    };
    let iap = match general_iap {
        Some(pole) => pole,
        // uniform acceleration field (the listing's special case 1)
        None if omega_zero && alpha_zero => Pole {
            point: rm,
            value: am,
        },
        // ω ∥ α (its cases 2 to 4)
        None => {
            // ω ∥ α: the common direction e, ω̃² = −|ω|² on the plane normal to e.
            let (e, w2e) = if omega_zero {
                (alpha / a2.sqrt(), 0.0)
            } else {
                (omega * inv_wn, w2)
            };
            let alpha_e = if alpha_zero { 0.0 } else { e.dot(&alpha) };
            let a_par = e.dot(&am);
            let a_perp = am - a_par * e;
            Pole {
                point: rm
                    + (alpha_e * e.cross(&am) + w2e * a_perp) / (alpha_e * alpha_e + w2e * w2e),
                value: a_par * e,
            }
        }
    };

    // Jerk pole: η = (ζ − |ω|² ω)~ + 2 ω αᵀ + α ωᵀ − 3 (α·ω) I.
    let eta =
        skew(&(jerk - w2 * omega)) + 2.0 * omega * alpha.transpose() + alpha * omega.transpose()
            - Matrix3::from_diagonal_element(3.0 * alpha.dot(&omega));
    let ijp = jerk_pole(&eta, &rm, &jm, tau2 * sj2, rho2)?;

    // Second-order screw axis: Ω whenever ω ≠ 0, zero when ω ∥ α; its central point and
    // sliding velocity only when Ω ≠ 0.
    let second_order = (!omega_zero).then(|| {
        let big_omega = if parallel {
            Vector3::zeros()
        } else {
            w_x_a * inv_w2
        };
        let on = big_omega.norm();
        let axis = (on > 0.0).then(|| {
            let inv_on = 1.0 / on;
            let t = big_omega * inv_on;
            let u = omega * inv_wn;
            let acc_at = |p: &Vector3<f64>| am + beta * (p - rm);
            let a_isa = acc_at(&isa.point);
            let d = t.dot(&a_isa) * inv_wn * inv_on;
            let c = isa.point + d * u;
            let sd = u.dot(&vm);
            let s2 = t.dot(&omega.cross(&acc_at(&c))) * inv_w2 - sd * on * inv_wn;
            (c, s2 * t)
        });
        SecondOrderAxis {
            omega: big_omega,
            central_point: axis.map(|a| a.0),
            sliding_velocity: axis.map(|a| a.1),
        }
    });

    let kin = LandmarkKinematics {
        centroid: rm,
        omega,
        isa,
        alpha,
        iap,
        jerk,
        ijp,
        second_order,
    };
    match first_non_finite(&kin) {
        Some(what) => Err(LandmarkError::Overflow { what }),
        None => Ok(kin),
    }
}

/// The name of the first output of `k` that is NaN or infinite, if any.
fn first_non_finite(k: &LandmarkKinematics) -> Option<&'static str> {
    let zero = Vector3::zeros();
    let so = k.second_order;
    [
        ("angular velocity", k.omega),
        ("ISA", k.isa.point),
        ("ISA", k.isa.sliding_velocity),
        ("angular acceleration", k.alpha),
        ("IAP", k.iap.point),
        ("IAP", k.iap.value),
        ("angular jerk", k.jerk),
        ("IJP", k.ijp.point),
        ("IJP", k.ijp.value),
        ("second-order axis", so.map_or(zero, |s| s.omega)),
        (
            "second-order axis",
            so.and_then(|s| s.central_point).unwrap_or(zero),
        ),
        (
            "second-order axis",
            so.and_then(|s| s.sliding_velocity).unwrap_or(zero),
        ),
    ]
    .into_iter()
    .find(|(_, v)| !finite3(v))
    .map(|(what, _)| what)
}

/// Jerk pole `r̄ − η⁺ j̄` and the jerk `(I − η η⁺) j̄` there; singular values of `η` with
/// `σ² ρ² ≤ s2` (`s2 = τ² S_j²`, `rho2 = ρ²`) count as zero (if all do, a uniform jerk
/// field, the centroid and `j̄`).
///
/// # Errors
/// [`LandmarkError::Overflow`] if `η` is not finite (the SVD would not converge).
fn jerk_pole(
    eta: &Matrix3<f64>,
    rm: &Vector3<f64>,
    jm: &Vector3<f64>,
    s2: f64,
    rho2: f64,
) -> Result<Pole, LandmarkError> {
    // Fast path: |det η| ≤ σ_min ‖η‖_F², so det² ρ² > s2 ‖η‖_F⁴ means σ_min² ρ² > s2.
    let (adj, det) = adjugate(eta);
    let fro2 = eta.norm_squared();
    if det * det * rho2 > s2 * fro2 * fro2 {
        return Ok(Pole {
            point: rm - adj * jm * (1.0 / det),
            value: Vector3::zeros(),
        });
    }
    let overflow = LandmarkError::Overflow {
        what: "jerk pole matrix",
    };
    if !fro2.is_finite() {
        return Err(overflow);
    }
    let thr2 = s2 / rho2;
    let svd = eta.try_svd(true, true, f64::EPSILON, 0).ok_or(overflow)?;
    let (u, v_t) = (svd.u.ok_or(overflow)?, svd.v_t.ok_or(overflow)?);
    let mut shift = Vector3::zeros();
    let mut value = Vector3::zeros();
    let mut rank = 0;
    for i in 0..3 {
        let ui = u.column(i);
        let proj = ui.dot(jm);
        let sigma = svd.singular_values[i];
        if sigma * sigma > thr2 {
            shift += v_t.row(i).transpose() * (proj / sigma);
            rank += 1;
        } else {
            value += ui * proj;
        }
    }
    if rank == 0 {
        // a uniform jerk field: η⁺ = 0, exactly the centroid and the mean jerk
        return Ok(Pole {
            point: *rm,
            value: *jm,
        });
    }
    Ok(Pole {
        point: rm - shift,
        value,
    })
}
