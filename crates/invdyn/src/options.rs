//! The inverse-dynamics method and its settings.

use nalgebra::Vector3;

use kid3d_rigid::Compat;
use kid3d_rigid::signal::Butterworth;
use kid3d_simd::Level;

use crate::InvDynError;

/// Default sampling frequency `f` (Hz), as the toolbox's demonstrations.
pub const DEFAULT_SAMPLING_FREQUENCY: f64 = 100.0;
/// Default cut-off frequency `fc` (Hz) of the low-pass filter, as the demonstrations.
pub const DEFAULT_CUTOFF_FREQUENCY: f64 = 6.0;
/// Default gravity `g` (m/s², ICS with Y up), as `Dynamics_*`.
pub const DEFAULT_GRAVITY: [f64; 3] = [0.0, -9.81, 0.0];

/// The four inverse-dynamics methods of the toolbox (Dumas, Nicol & Chèze 2007, *J Biomech
/// Eng* 129(5):786–90, compare them).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Method {
    /// Vectors and Euler angles (`Inverse_Dynamics_VE`): Newton–Euler equations in the
    /// segment frame (Kadaba et al. 1989; Davis et al. 1991; Vaughan, Davis & O'Connor 1999).
    VE,
    /// Homogeneous matrices (`Inverse_Dynamics_HM`): `Φ_i = Φ_{i−1} + (H_i − H_g) J_i −
    /// J_i (H_i − H_g)ᵀ` (Legnani et al. 1996; Doriot & Chèze 2004).
    HM,
    /// Wrenches and quaternions (`Inverse_Dynamics_WQ`; Dumas, Aissaoui & de Guise 2004).
    WQ,
    /// Generalized (natural) coordinates (`Inverse_Dynamics_GC`; Dumas & Chèze 2007,
    /// *Med Biol Eng Comput* 45(3):315–22).
    GC,
}

impl Method {
    /// All four, in the toolbox's order.
    pub const ALL: [Method; 4] = [Method::VE, Method::HM, Method::WQ, Method::GC];

    /// The toolbox's short name (`"VE"`, `"HM"`, `"WQ"`, `"GC"`).
    pub fn name(self) -> &'static str {
        match self {
            Method::VE => "VE",
            Method::HM => "HM",
            Method::WQ => "WQ",
            Method::GC => "GC",
        }
    }
}

/// How the generalized-coordinates method solves each frame (both give the same joint
/// wrench to rounding; the user guide gives both).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum GcSolver {
    /// Projection on the null space of the rigid-body constraint Jacobian `Kʳ`
    /// (`(F; M) = [Zᵀ Nᴾᵀ, Zᵀ N*ᵀ]⁻¹ Zᵀ b`, a 6×6 system per frame), as the toolbox since
    /// 2010. The null-space basis `Z` is the rigid-body velocity basis
    /// `[0, −ũ; E, −r̃P; E, −r̃D; 0, −w̃]` (translations and rotations about the origin: the
    /// rigid motions of [`kid3d_natcoord::constraints::rigid_null_space`] in another
    /// basis), exact for any `Q`; the toolbox takes the
    /// eigenvectors of `Kʳᵀ Kʳ` of null eigenvalue, which span the same space. No Lagrange
    /// multipliers are computed. The default.
    #[default]
    NullSpace,
    /// The direct form `(F; M; λʳ) = [Nᴾᵀ, N*ᵀ, −Kʳᵀ]⁻¹ b` (a 12×12 system per frame),
    /// which also gives the Lagrange multipliers `λʳ` of the six rigid-body constraints.
    Direct,
}

/// Settings of [`crate::inverse_dynamics`], with documented defaults
/// ([`Options::default`]): `f = 100` Hz, `fc = Some(6)` Hz, `g = [0, −9.81, 0]` m/s²,
/// [`Compat::Correct`], [`GcSolver::NullSpace`], [`Level::Best`].
///
/// Fields are public; [`Options::validate`] (called by every entry point) checks them.
///
/// ```
/// use kid3d_invdyn::{Options, GcSolver};
/// use kid3d_rigid::Compat;
/// let o = Options::default().with_f(1000.0).with_fc(None).with_compat(Compat::Toolbox2016);
/// assert!(o.validate().is_ok());
/// assert!(Options::default().with_f(10.0).validate().is_err()); // fc = 6 >= f/2
/// assert_eq!(Options::default().gc_solver, GcSolver::NullSpace);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct Options {
    /// Sampling frequency `f` (Hz), finite and positive; the time step is `dt = 1/f`.
    pub f: f64,
    /// Cut-off frequency `fc` (Hz) of the zero-phase 4th-order Butterworth low-pass
    /// (`Vfilt_array3`/`Mfilt_array3`), `0 < fc < f/2`; `None` for no filtering (data that
    /// are already smooth).
    pub fc: Option<f64>,
    /// Gravity `g` (m/s², ICS).
    pub gravity: Vector3<f64>,
    /// Correct results, or the July 2016 toolbox's (defects 1, 2, 3, 9 of `REFERENCE.md`).
    pub compat: Compat,
    /// The per-frame solver of [`Method::GC`].
    pub gc_solver: GcSolver,
    /// Which copies of the four-frame kernels may run (AVX-512, AVX, portable: the same
    /// bits whichever runs; [`Level::Best`], the fastest the processor has, by default).
    /// Tests pick a copy here; the work done on rayon's threads follows it.
    pub level: Level,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            f: DEFAULT_SAMPLING_FREQUENCY,
            fc: Some(DEFAULT_CUTOFF_FREQUENCY),
            gravity: Vector3::from(DEFAULT_GRAVITY),
            compat: Compat::Correct,
            gc_solver: GcSolver::NullSpace,
            level: Level::Best,
        }
    }
}

impl Options {
    /// The defaults (see [`Options`]).
    pub fn new() -> Self {
        Self::default()
    }

    /// Sets the sampling frequency `f` (Hz).
    pub fn with_f(mut self, f: f64) -> Self {
        self.f = f;
        self
    }

    /// Sets the cut-off frequency (`None`: no filtering).
    pub fn with_fc(mut self, fc: Option<f64>) -> Self {
        self.fc = fc;
        self
    }

    /// Sets gravity (m/s², ICS).
    pub fn with_gravity(mut self, g: Vector3<f64>) -> Self {
        self.gravity = g;
        self
    }

    /// Sets the compatibility mode.
    pub fn with_compat(mut self, compat: Compat) -> Self {
        self.compat = compat;
        self
    }

    /// Sets the solver of the generalized-coordinates method.
    pub fn with_gc_solver(mut self, solver: GcSolver) -> Self {
        self.gc_solver = solver;
        self
    }

    /// Sets which copies of the kernels may run.
    pub fn with_level(mut self, level: Level) -> Self {
        self.level = level;
        self
    }

    /// Time step `dt = 1/f` (s).
    pub fn dt(&self) -> f64 {
        1.0 / self.f
    }

    /// Checks the settings.
    ///
    /// # Errors
    /// [`InvDynError::InvalidOption`] unless `f` is finite and positive, `fc` (when given)
    /// is finite with `0 < fc < f/2`, and `gravity` is finite.
    pub fn validate(&self) -> Result<(), InvDynError> {
        self.filter().map(|_| ())
    }

    /// The low-pass filter of these options (`None` without filtering), after
    /// [`Options::validate`]'s checks.
    pub(crate) fn filter(&self) -> Result<Option<Butterworth>, InvDynError> {
        if !(self.f.is_finite() && self.f > 0.0) {
            return Err(InvDynError::InvalidOption {
                name: "f",
                value: self.f,
                reason: "the sampling frequency must be positive and finite",
            });
        }
        if let Some(&g) = self.gravity.iter().find(|g| !g.is_finite()) {
            return Err(InvDynError::InvalidOption {
                name: "gravity",
                value: g,
                reason: "gravity must be finite",
            });
        }
        match self.fc {
            None => Ok(None),
            Some(fc) => {
                if !(fc.is_finite() && fc > 0.0 && fc < self.f / 2.0) {
                    return Err(InvDynError::InvalidOption {
                        name: "fc",
                        value: fc,
                        reason: "the cut-off frequency must lie strictly between 0 and f/2",
                    });
                }
                Butterworth::lowpass(self.f, fc)
                    .map(|bw| Some(bw.with_level(self.level)))
                    .map_err(|_| InvDynError::InvalidOption {
                        name: "fc",
                        value: fc,
                        reason: "the cut-off frequency must lie strictly between 0 and f/2",
                    })
            }
        }
    }
}
