//! The synthetic subject: landmark geometry of the right lower limb and pelvis, the
//! construction of natural coordinates from landmarks (the user guide's table), and body
//! segment inertial parameters from scaling equations.
//!
//! # Subject
//! An adult male, 75 kg, 1.75 m. Segment lengths from de Leva (1996, *J Biomech*
//! 29(9):1223–30, Table 1, males: stature 1741 mm; thigh, hip to knee joint centre,
//! 422.2 mm; shank, knee joint centre to lateral malleolus, 434.0 mm; foot, heel to toe tip,
//! 258.1 mm) scaled by stature; pelvis breadth and hip joint centres from Bell, Pedersen &
//! Brand (1990, *Hum Mov Sci* 9:39–47, hip joint centre at `(−0.19, −0.30, ±0.36)` times the
//! inter-ASIS distance from the mid-ASIS); the remaining landmark offsets (knee and ankle
//! widths, malleolar torsion, foot landmarks) are chosen to be anatomically plausible and
//! are listed in [`Subject::standard`].
//!
//! # Inertial parameters
//! Dumas, Chèze & Verriest (2007), "Adjustments to McConville et al. and Young et al. body
//! segment inertial parameters", *J Biomech* 40(3):543–53, Table 2, males: mass as a
//! percentage of body mass, centre of mass and radii of gyration as percentages of the
//! segment length `L = |rP − rD|`, in the segment frame with origin at the proximal joint
//! centre, X anterior, Y proximal, Z to the right — for these segments the `Tuv` frame of the
//! natural coordinates, as the toolbox's data use them. The foot (centre of mass and
//! radii for the frame with origin at the ankle and `L` from the ankle to the metatarsal
//! heads) as tabulated for males by Dumas & Wojtusch (2018), "Estimation of the body segment
//! inertial parameters for the rigid body biomechanical models used in motion analysis",
//! *Handbook of Human Motion*, Springer. Products of inertia are signed (`r²` negative for
//! the papers' imaginary radii):
//!
//! ```text
//! m = p_m M,   rCs = p_C L,   Is = m L² [[r_xx², ±r_xy², ±r_xz²], [·, r_yy², ±r_yz²], [·, ·, r_zz²]]
//! ```
//!
//! | segment | p_m % | p_C % (X, Y, Z) | r_xx, r_yy, r_zz % | r_xy, r_xz, r_yz % |
//! |---|---|---|---|---|
//! | foot   | 1.2  | 50.2, −19.9, 3.4 | 22, 49, 48 | 17, 11i, 0 |
//! | leg    | 4.8  | −4.8, −41.0, 0.7 | 28, 10, 28 | 4i, 2i, 4 |
//! | thigh  | 12.3 | −4.1, −42.9, 3.3 | 29, 15, 30 | 7, 2i, 7i |
//! | pelvis | 14.2 | 2.8, −28.0, −0.6 | 101, 106, 95 | 25i, 12i, 8i |

use nalgebra::{Matrix3, Vector3};

use kid3d_natcoord::{InertialParameters, NaturalCoordinates};

/// de Leva (1996), Table 1, males: stature (mm).
const DE_LEVA_STATURE: f64 = 1741.0;
/// de Leva (1996): thigh length, hip to knee joint centre (mm).
const DE_LEVA_THIGH: f64 = 422.2;
/// de Leva (1996): shank length, knee joint centre to lateral malleolus (mm).
const DE_LEVA_SHANK: f64 = 434.0;
/// de Leva (1996): foot length, heel to toe tip (mm).
const DE_LEVA_FOOT: f64 = 258.1;

/// Scaling coefficients of one segment (percentages, see the module table).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScalingCoefficients {
    /// Mass, % of body mass.
    pub mass: f64,
    /// Centre of mass `(X, Y, Z)`, % of `L`.
    pub com: [f64; 3],
    /// Radii of gyration `r_xx, r_yy, r_zz`, % of `L`.
    pub radii: [f64; 3],
    /// Products `r_xy, r_xz, r_yz`, % of `L`, signed: negative for the papers' imaginary
    /// values (`i`), i.e. a negative product term of the tensor.
    pub products: [f64; 3],
}

/// Dumas, Chèze & Verriest 2007 (Table 2, males; foot as Dumas & Wojtusch 2018) for
/// segments 1..=4 (foot, leg, thigh, pelvis); index 0 (the force plate) unused.
pub const DUMAS_2007_MALE: [ScalingCoefficients; 5] = [
    ScalingCoefficients {
        mass: 0.0,
        com: [0.0; 3],
        radii: [0.0; 3],
        products: [0.0; 3],
    },
    ScalingCoefficients {
        mass: 1.2,
        com: [50.2, -19.9, 3.4],
        radii: [22.0, 49.0, 48.0],
        products: [17.0, -11.0, 0.0],
    },
    ScalingCoefficients {
        mass: 4.8,
        com: [-4.8, -41.0, 0.7],
        radii: [28.0, 10.0, 28.0],
        products: [-4.0, -2.0, 4.0],
    },
    ScalingCoefficients {
        mass: 12.3,
        com: [-4.1, -42.9, 3.3],
        radii: [29.0, 15.0, 30.0],
        products: [7.0, -2.0, -7.0],
    },
    ScalingCoefficients {
        mass: 14.2,
        com: [2.8, -28.0, -0.6],
        radii: [101.0, 106.0, 95.0],
        products: [-25.0, -12.0, -8.0],
    },
];

impl ScalingCoefficients {
    /// The inertial parameters for body mass `body_mass` (kg) and segment length `length`
    /// (m): `m = p_m M / 100`, `rCs = p_C L / 100`,
    /// `Is = m L² [r_ab |r_ab| / 100²]` (signed squares).
    ///
    /// ```
    /// use kid3d_synth::subject::DUMAS_2007_MALE;
    /// let thigh = DUMAS_2007_MALE[3].inertial(75.0, 0.4244);
    /// approx::assert_relative_eq!(thigh.mass, 9.225, epsilon = 1e-12);
    /// approx::assert_relative_eq!(thigh.com.y, -0.429 * 0.4244, epsilon = 1e-15);
    /// // I_xx = m (0.29 L)², I_xz = −m (0.02 L)² (an imaginary radius in the paper)
    /// approx::assert_relative_eq!(thigh.inertia[(0, 0)], 9.225 * (0.29f64 * 0.4244).powi(2), epsilon = 1e-15);
    /// approx::assert_relative_eq!(thigh.inertia[(0, 2)], -9.225 * (0.02f64 * 0.4244).powi(2), epsilon = 1e-15);
    /// ```
    pub fn inertial(&self, body_mass: f64, length: f64) -> InertialParameters {
        let m = self.mass * body_mass / 100.0;
        let com = Vector3::from(self.com) * (length / 100.0);
        let sq = |r: f64| r * r.abs() / 1e4;
        let [xx, yy, zz] = self.radii.map(sq);
        let [xy, xz, yz] = self.products.map(sq);
        let inertia = Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz) * (m * length * length);
        InertialParameters {
            mass: m,
            com,
            inertia,
        }
    }
}

/// Landmarks of one body segment in its design frame (m): X anterior, Y superior, Z to the
/// right (lateral for the right limb), origin at the segment's proximal joint centre (pelvis:
/// at the middle of the anterior superior iliac spines).
#[derive(Clone, Debug, PartialEq)]
pub struct SegmentGeometry {
    /// Segment name.
    pub name: &'static str,
    /// Marker names, in the order of `rM`.
    pub marker_names: Vec<&'static str>,
    /// Marker (skin landmark) positions, design frame.
    pub markers: Vec<Vector3<f64>>,
    /// The proximal joint centre `rP` (design frame).
    pub rp: Vector3<f64>,
    /// Natural coordinates built from the landmarks by [`construct_q`] (design frame).
    pub q: NaturalCoordinates,
}

/// The subject: body mass, stature and the landmark geometry of segments 1..=4 (foot,
/// shank, thigh, pelvis).
#[derive(Clone, Debug, PartialEq)]
pub struct Subject {
    /// Body mass `M` (kg).
    pub mass: f64,
    /// Stature `H` (m).
    pub stature: f64,
    /// Geometry of segments 1..=4 (index 0, the force plate, has no geometry and is a
    /// placeholder with no markers).
    pub segments: Vec<SegmentGeometry>,
    /// Scaling coefficients of the inertial parameters (index = segment).
    pub scaling: [ScalingCoefficients; 5],
}

/// Bell, Pedersen & Brand (1990): the right and left hip joint centres from the anterior
/// and posterior superior iliac spines, `mid-ASIS + PW (−0.19 X − 0.30 Y ± 0.36 Z)`, with
/// `PW = |RASIS − LASIS|`, `Z = unit(RASIS − LASIS)`, `X` the unit component of
/// `mid-ASIS − mid-PSIS` normal to `Z`, `Y = Z × X`.
///
/// Markers in the order `[RASIS, LASIS, RPSIS, LPSIS]`; returns `(right, left)`.
///
/// ```
/// use nalgebra::Vector3;
/// use kid3d_synth::subject::hip_joint_centres;
/// let v = Vector3::new;
/// let pelvis = [v(0.0, 0.0, 0.12), v(0.0, 0.0, -0.12), v(-0.16, 0.0, 0.045), v(-0.16, 0.0, -0.045)];
/// let (r, l) = hip_joint_centres(&pelvis);
/// approx::assert_relative_eq!(r, v(-0.19 * 0.24, -0.30 * 0.24, 0.36 * 0.24), epsilon = 1e-15);
/// approx::assert_relative_eq!(l, v(-0.19 * 0.24, -0.30 * 0.24, -0.36 * 0.24), epsilon = 1e-15);
/// ```
pub fn hip_joint_centres(pelvis: &[Vector3<f64>]) -> (Vector3<f64>, Vector3<f64>) {
    let (ra, la, rps, lps) = (pelvis[0], pelvis[1], pelvis[2], pelvis[3]);
    let mid_asis = (ra + la) / 2.0;
    let mid_psis = (rps + lps) / 2.0;
    let pw = (ra - la).norm();
    let z = (ra - la) / pw;
    let d = mid_asis - mid_psis;
    let x = (d - z * z.dot(&d)).normalize();
    let y = z.cross(&x);
    let base = mid_asis + (x * -0.19 + y * -0.30) * pw;
    (base + z * (0.36 * pw), base - z * (0.36 * pw))
}

/// Natural coordinates of segment `segment` (1 = foot, 2 = shank, 3 = thigh, 4 = pelvis)
/// from its markers and its proximal joint centre `rp` (foot: the ankle joint centre, the
/// shank's `rD`; shank: the knee joint centre, the thigh's `rD`; thigh: the right hip joint
/// centre; pelvis: ignored, the lumbar joint centre is the middle of the PSIS), by the
/// construction rules of the user guide ("Example of construction of segment parameters Q"):
///
/// | segment | markers | `rD` | `u` | `w` |
/// |---|---|---|---|---|
/// | foot | CAL, MH1, MH5 | `(MH1 + MH5)/2` | `unit(rD − CAL)` | `unit(MH5 − MH1)` |
/// | shank | TT, FH, LM, MM | `(LM + MM)/2` | `unit((FH − rP) × (rD − rP))` | `unit(LM − MM)` |
/// | thigh | GT, LE, ME | `(LE + ME)/2` | `unit((rP − rD) × (LE − ME))` | `unit(LE − ME)` |
/// | pelvis | RASIS, LASIS, RPSIS, LPSIS | mid-HJC | `unit(mid-ASIS − mid-PSIS)` | `unit(RHJC − LHJC)` |
///
/// (right limb: the cross products give `u` anterior, normal to the plane of the joint
/// centres and the lateral landmark; hip joint centres by [`hip_joint_centres`]).
///
/// # Panics
/// If `markers` holds fewer markers than the table lists.
///
/// ```
/// use nalgebra::Vector3;
/// use kid3d_synth::subject::construct_q;
/// let v = Vector3::new;
/// // thigh: GT, LE, ME; hip joint centre 0.42 m above the knee
/// let q = construct_q(3, &[v(0.0, 0.4, 0.08), v(0.0, 0.0, 0.05), v(0.0, 0.0, -0.05)], &v(0.0, 0.42, 0.0));
/// assert_eq!((q.u, q.rd, q.w), (Vector3::x(), Vector3::zeros(), Vector3::z()));
/// ```
pub fn construct_q(
    segment: usize,
    markers: &[Vector3<f64>],
    rp: &Vector3<f64>,
) -> NaturalCoordinates {
    match segment {
        1 => {
            let (cal, mh1, mh5) = (markers[0], markers[1], markers[2]);
            let rd = (mh1 + mh5) / 2.0;
            NaturalCoordinates::new((rd - cal).normalize(), *rp, rd, (mh5 - mh1).normalize())
        }
        2 => {
            let (fh, lm, mm) = (markers[1], markers[2], markers[3]);
            let rd = (lm + mm) / 2.0;
            let u = (fh - rp).cross(&(rd - rp)).normalize();
            NaturalCoordinates::new(u, *rp, rd, (lm - mm).normalize())
        }
        3 => {
            let (le, me) = (markers[1], markers[2]);
            let rd = (le + me) / 2.0;
            let u = (rp - rd).cross(&(le - me)).normalize();
            NaturalCoordinates::new(u, *rp, rd, (le - me).normalize())
        }
        _ => {
            let mid_asis = (markers[0] + markers[1]) / 2.0;
            let mid_psis = (markers[2] + markers[3]) / 2.0;
            let (rhjc, lhjc) = hip_joint_centres(markers);
            NaturalCoordinates::new(
                (mid_asis - mid_psis).normalize(),
                mid_psis,
                (rhjc + lhjc) / 2.0,
                (rhjc - lhjc).normalize(),
            )
        }
    }
}

impl Subject {
    /// The standard subject: male, 75 kg, 1.75 m (module docs for the sources).
    ///
    /// Design frames (m; X anterior, Y superior, Z right):
    ///
    /// * pelvis, origin mid-ASIS: inter-ASIS distance `PW = 0.1371 H` (0.24 m),
    ///   ASIS `(0, 0, ±PW/2)`, PSIS `(−0.16, 0, ±0.045)`; hip joint centres by Bell et al.
    ///   (`(−0.0456, −0.072, ±0.0864)`), lumbar joint centre = mid-PSIS;
    /// * thigh, origin hip joint centre: knee joint centre `(0, −L_t, 0)`,
    ///   `L_t = 422.2/1741 H`; epicondyles at `±0.05` m lateral with the lateral one 2.6 mm
    ///   higher (epicondylar axis 3° from horizontal); great trochanter `(−0.01, −0.02, 0.085)`;
    /// * shank, origin knee joint centre: ankle joint centre `(0, −L_s, 0)`,
    ///   `L_s = 434.0/1741 H`; fibula head `(0, −0.04, 0.045)` (in the frontal plane, so
    ///   `u = X`); malleoli `AJC ± (−0.01, −0.006, 0.035)` (lateral lower and posterior:
    ///   16° of external torsion, 10° of inclination); tibial tuberosity `(0.035, −0.07, 0)`;
    /// * foot, origin ankle joint centre, sole at `y = −0.07`: calcaneus `(−0.055, −0.035, 0)`,
    ///   first metatarsal head `(0.145, −0.045, −0.04)`, fifth `(0.115, −0.05, 0.045)`
    ///   (heel-to-toe length `258.1/1741 H` = 0.259 m with the heel at `x = −0.05`).
    pub fn standard() -> Self {
        let h = 1.75;
        let mass = 75.0;
        let v = Vector3::new;
        let lt = DE_LEVA_THIGH / DE_LEVA_STATURE * h;
        let ls = DE_LEVA_SHANK / DE_LEVA_STATURE * h;
        let _foot_length = DE_LEVA_FOOT / DE_LEVA_STATURE * h;
        let pw = 0.1371 * h;

        let pelvis_markers = vec![
            v(0.0, 0.0, pw / 2.0),
            v(0.0, 0.0, -pw / 2.0),
            v(-0.16, 0.0, 0.045),
            v(-0.16, 0.0, -0.045),
        ];
        let thigh_markers = vec![
            v(-0.01, -0.02, 0.085),
            v(0.0, -lt + 0.0026, 0.05),
            v(0.0, -lt - 0.0026, -0.05),
        ];
        let ajc = v(0.0, -ls, 0.0);
        let shank_markers = vec![
            v(0.035, -0.07, 0.0),
            v(0.0, -0.04, 0.045),
            ajc + v(-0.01, -0.006, 0.035),
            ajc - v(-0.01, -0.006, 0.035),
        ];
        let foot_markers = vec![
            v(-0.055, -0.035, 0.0),
            v(0.145, -0.045, -0.04),
            v(0.115, -0.05, 0.045),
        ];
        let seg = |i: usize, name, names: Vec<&'static str>, markers: Vec<Vector3<f64>>, rp| {
            let q = construct_q(i, &markers, &rp);
            SegmentGeometry {
                name,
                marker_names: names,
                markers,
                rp: q.rp,
                q,
            }
        };
        let plate = SegmentGeometry {
            name: "force plate",
            marker_names: Vec::new(),
            markers: Vec::new(),
            rp: Vector3::zeros(),
            q: NaturalCoordinates::from_array([0.0; 12]),
        };
        let pelvis = seg(
            4,
            "pelvis",
            vec!["RASIS", "LASIS", "RPSIS", "LPSIS"],
            pelvis_markers,
            Vector3::zeros(),
        );
        Self {
            mass,
            stature: h,
            segments: vec![
                plate,
                seg(
                    1,
                    "foot",
                    vec!["CAL", "MH1", "MH5"],
                    foot_markers,
                    Vector3::zeros(),
                ),
                seg(
                    2,
                    "shank",
                    vec!["TT", "FH", "LM", "MM"],
                    shank_markers,
                    Vector3::zeros(),
                ),
                seg(
                    3,
                    "thigh",
                    vec!["GT", "LE", "ME"],
                    thigh_markers,
                    Vector3::zeros(),
                ),
                pelvis,
            ],
            scaling: DUMAS_2007_MALE,
        }
    }

    /// Segment length `L = |rP − rD|` of segment `i` (1..=4).
    pub fn length(&self, i: usize) -> f64 {
        self.segments[i].q.v().norm()
    }

    /// Inertial parameters of segment `i` (1..=4) from the scaling equations (module docs),
    /// `rCs` and `Is` in the segment's `Tuv` frame.
    pub fn inertial(&self, i: usize) -> InertialParameters {
        self.scaling[i].inertial(self.mass, self.length(i))
    }
}
