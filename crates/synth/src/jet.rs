//! Exact time derivatives by second-order jets: a quantity together with its first and second
//! time derivatives at one instant, propagated through products by Leibniz's rule.
//!
//! For `A(t)`, `B(t)` (scalars, vectors, 3×3 matrices):
//!
//! ```text
//! (A B)'  = A' B + A B'
//! (A B)'' = A'' B + 2 A' B' + A B''
//! ```
//!
//! These rules are exact (no truncation), so a pose built from finite Fourier series of time
//! by products of elementary rotations carries its exact velocity and acceleration. For a
//! rotation `R(t)` in ICS, the angular velocity and acceleration follow from
//! `ω̃ = Ṙ Rᵀ` and `α̃ = d(Ṙ Rᵀ)/dt = R̈ Rᵀ + Ṙ Ṙᵀ`, the last term symmetric: `α` is the
//! axial vector of the antisymmetric part of `R̈ Rᵀ`.

use std::f64::consts::PI;

use nalgebra::{Matrix3, Vector3};

/// A scalar function of time at one instant: `[x, ẋ, ẍ]`.
pub type ScalarJet = [f64; 3];

/// A truncated Fourier series of the gait cycle with a linear trend:
/// `x(t) = c₀ + s t + Σₖ₌₁ᴷ (aₖ cos kΩt + bₖ sin kΩt)`, `Ω = 2π/T`, times a unit factor.
///
/// Coefficients are stored as the design tables write them, `[c₀, a₁, b₁, a₂, b₂, …]`, with
/// `scale` converting them to SI (`π/180` for tables in degrees, 1 for metres).
#[derive(Clone, Debug, PartialEq)]
pub struct Fourier {
    /// `[c₀, a₁, b₁, a₂, b₂, …]` in table units.
    pub coefficients: Vec<f64>,
    /// Linear trend `s` (table units per second).
    pub slope: f64,
    /// Factor from table units to SI.
    pub scale: f64,
}

impl Fourier {
    /// A periodic series (no trend) with coefficients in degrees.
    pub fn degrees(coefficients: &[f64]) -> Self {
        Self {
            coefficients: coefficients.to_vec(),
            slope: 0.0,
            scale: PI / 180.0,
        }
    }

    /// A series in metres with trend `slope` (m/s).
    pub fn metres(coefficients: &[f64], slope: f64) -> Self {
        Self {
            coefficients: coefficients.to_vec(),
            slope,
            scale: 1.0,
        }
    }

    /// `[x, ẋ, ẍ]` at time `t` (s) for the period `period` (s), derivatives termwise:
    /// `ẋ = s + Σ kΩ (bₖ cos kΩt − aₖ sin kΩt)`, `ẍ = −Σ (kΩ)² (aₖ cos kΩt + bₖ sin kΩt)`.
    ///
    /// ```
    /// use kid3d_synth::jet::Fourier;
    /// // x = 0.1 t + 2 sin(2πt/T), T = 2 s
    /// let f = Fourier::metres(&[0.0, 0.0, 2.0], 0.1);
    /// let [x, dx, ddx] = f.eval(0.5, 2.0);
    /// let w = std::f64::consts::PI;
    /// approx::assert_relative_eq!(x, 0.05 + 2.0, epsilon = 1e-15);
    /// approx::assert_relative_eq!(dx, 0.1, epsilon = 1e-15);
    /// approx::assert_relative_eq!(ddx, -2.0 * w * w, epsilon = 1e-13);
    /// ```
    pub fn eval(&self, t: f64, period: f64) -> ScalarJet {
        let w = 2.0 * PI / period;
        let c = &self.coefficients;
        let mut x = c.first().copied().unwrap_or(0.0) + self.slope * t;
        let mut dx = self.slope;
        let mut ddx = 0.0;
        for (k, ab) in c.get(1..).unwrap_or(&[]).chunks(2).enumerate() {
            let (a, b) = (ab[0], ab.get(1).copied().unwrap_or(0.0));
            let kw = (k + 1) as f64 * w;
            let (s, co) = (kw * t).sin_cos();
            x += a * co + b * s;
            dx += kw * (b * co - a * s);
            ddx -= kw * kw * (a * co + b * s);
        }
        [x * self.scale, dx * self.scale, ddx * self.scale]
    }
}

/// A vector function of time at one instant: value, first and second derivatives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VecJet {
    /// `p`.
    pub p: Vector3<f64>,
    /// `ṗ`.
    pub d1: Vector3<f64>,
    /// `p̈`.
    pub d2: Vector3<f64>,
}

impl VecJet {
    /// A constant vector.
    pub fn constant(p: Vector3<f64>) -> Self {
        Self {
            p,
            d1: Vector3::zeros(),
            d2: Vector3::zeros(),
        }
    }

    /// From three scalar jets (the components).
    pub fn from_components(x: ScalarJet, y: ScalarJet, z: ScalarJet) -> Self {
        Self {
            p: Vector3::new(x[0], y[0], z[0]),
            d1: Vector3::new(x[1], y[1], z[1]),
            d2: Vector3::new(x[2], y[2], z[2]),
        }
    }

    /// `a + b`.
    pub fn add(&self, b: &VecJet) -> VecJet {
        VecJet {
            p: self.p + b.p,
            d1: self.d1 + b.d1,
            d2: self.d2 + b.d2,
        }
    }
}

/// A rotation matrix function of time at one instant: `R`, `Ṙ`, `R̈`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RotJet {
    /// `R`.
    pub r: Matrix3<f64>,
    /// `Ṙ`.
    pub d1: Matrix3<f64>,
    /// `R̈`.
    pub d2: Matrix3<f64>,
}

/// `[e]×` for the unit axis `axis` (0 = X, 1 = Y, 2 = Z).
fn axis_skew(axis: usize) -> Matrix3<f64> {
    let mut e = Vector3::zeros();
    e[axis] = 1.0;
    kid3d_rigid::vector::skew(&e)
}

impl RotJet {
    /// A constant rotation.
    pub fn constant(r: Matrix3<f64>) -> Self {
        Self {
            r,
            d1: Matrix3::zeros(),
            d2: Matrix3::zeros(),
        }
    }

    /// The elementary rotation `Rₐ(θ(t))` about axis `axis` (0 = X, 1 = Y, 2 = Z):
    /// with `K = [eₐ]×`, `dRₐ/dθ = Rₐ K`, so `Ṙ = θ̇ Rₐ K` and `R̈ = θ̈ Rₐ K + θ̇² Rₐ K²`.
    pub fn elementary(axis: usize, theta: ScalarJet) -> Self {
        let (s, c) = theta[0].sin_cos();
        let r = match axis {
            0 => Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c),
            1 => Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c),
            _ => Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0),
        };
        let k = axis_skew(axis);
        let rk = r * k;
        Self {
            r,
            d1: rk * theta[1],
            d2: rk * theta[2] + rk * k * (theta[1] * theta[1]),
        }
    }

    /// The product `self · b` (Leibniz).
    pub fn mul(&self, b: &RotJet) -> RotJet {
        RotJet {
            r: self.r * b.r,
            d1: self.d1 * b.r + self.r * b.d1,
            d2: self.d2 * b.r + (self.d1 * b.d1) * 2.0 + self.r * b.d2,
        }
    }

    /// `R(t) x(t)` (Leibniz).
    pub fn apply(&self, x: &VecJet) -> VecJet {
        VecJet {
            p: self.r * x.p,
            d1: self.d1 * x.p + self.r * x.d1,
            d2: self.d2 * x.p + (self.d1 * x.d1) * 2.0 + self.r * x.d2,
        }
    }

    /// `R(t) c` for a constant `c`.
    pub fn apply_const(&self, c: &Vector3<f64>) -> VecJet {
        VecJet {
            p: self.r * c,
            d1: self.d1 * c,
            d2: self.d2 * c,
        }
    }

    /// Angular velocity `ω` (ICS): the axial vector of the antisymmetric part of `Ṙ Rᵀ`
    /// (which is antisymmetric exactly; the part is taken to be robust to rounding).
    ///
    /// ```
    /// use nalgebra::Vector3;
    /// use kid3d_synth::jet::RotJet;
    /// // Rz(θ) Rx(φ) with constant rates: ω = θ̇ Z + φ̇ Rz(θ) X, α = θ̇ Z × φ̇ Rz(θ) X
    /// let (t, f) = ([0.3, 2.0, 0.0], [0.1, -1.0, 0.0]);
    /// let r = RotJet::elementary(2, t).mul(&RotJet::elementary(0, f));
    /// let x = Vector3::new(0.3f64.cos(), 0.3f64.sin(), 0.0);
    /// approx::assert_relative_eq!(r.omega(), Vector3::z() * 2.0 - x, epsilon = 1e-14);
    /// approx::assert_relative_eq!(r.alpha(), (Vector3::z() * 2.0).cross(&-x), epsilon = 1e-14);
    /// ```
    pub fn omega(&self) -> Vector3<f64> {
        vee_antisymmetric(&(self.d1 * self.r.transpose()))
    }

    /// Angular acceleration `α = ω̇` (ICS): the axial vector of the antisymmetric part of
    /// `R̈ Rᵀ` (`d(Ṙ Rᵀ)/dt = R̈ Rᵀ + Ṙ Ṙᵀ`, the second term symmetric).
    pub fn alpha(&self) -> Vector3<f64> {
        vee_antisymmetric(&(self.d2 * self.r.transpose()))
    }
}

/// The axial vector of the antisymmetric part of `m`: `½ [m₃₂ − m₂₃, m₁₃ − m₃₁, m₂₁ − m₁₂]`.
pub fn vee_antisymmetric(m: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(
        0.5 * (m[(2, 1)] - m[(1, 2)]),
        0.5 * (m[(0, 2)] - m[(2, 0)]),
        0.5 * (m[(1, 0)] - m[(0, 1)]),
    )
}

/// A rigid motion `x ↦ R(t) x + p(t)` at one instant, with derivatives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PoseJet {
    /// Rotation `R` and its derivatives.
    pub rot: RotJet,
    /// Translation `p` and its derivatives.
    pub pos: VecJet,
}

impl PoseJet {
    /// A constant pose from a homogeneous matrix.
    pub fn constant(t: &nalgebra::Matrix4<f64>) -> Self {
        Self {
            rot: RotJet::constant(kid3d_rigid::homogeneous::rotation(t)),
            pos: VecJet::constant(kid3d_rigid::homogeneous::translation(t)),
        }
    }

    /// The composition `self ∘ b`: `(R_a R_b, p_a + R_a p_b)`.
    pub fn compose(&self, b: &PoseJet) -> PoseJet {
        PoseJet {
            rot: self.rot.mul(&b.rot),
            pos: self.pos.add(&self.rot.apply(&b.pos)),
        }
    }

    /// The image `R c + p` of a point `c` fixed in the moving frame.
    pub fn point(&self, c: &Vector3<f64>) -> VecJet {
        self.pos.add(&self.rot.apply_const(c))
    }

    /// The homogeneous matrix of the pose's value.
    pub fn matrix(&self) -> nalgebra::Matrix4<f64> {
        kid3d_rigid::homogeneous::from_parts(&self.rot.r, &self.pos.p)
    }
}
