//! Joint centres by regression: the hip (Harrington et al. 2007, Bell et al. 1990, Hara et
//! al. 2016, Davis et al. 1991, Dumas et al. 2007), the lumbar joint centre (Reed et al. 1999
//! as adjusted by Dumas et al. 2007), the cervical and shoulder joint centres (Dumas et al.
//! 2007), each in the coordinate system of its paper.
//!
//! # The pelvic coordinate system (Wu et al. 2002, the ISB recommendation)
//!
//! Origin at the middle of the ASIS; `Z` from the left to the right ASIS; `Y` normal to the
//! plane of the two ASIS and the middle of the PSIS, pointing up
//! (`Y = Z × (mid-ASIS − mid-PSIS)`, normalised); `X = Y × Z`, pointing forward. Every hip
//! regression below gives the right hip in this frame; a left hip is its mirror image
//! (`z → −z`), which is how the model builds a left limb anyway (see
//! [`crate::build`]). Pelvic width `PW` is the distance between the ASIS, pelvic depth `PD`
//! the distance between the middles of the ASIS and of the PSIS, both averaged over the
//! frames of the trial (of the static trial, when there is one), and leg length `LL` is the
//! subject parameter (ASIS to medial malleolus).
//!
//! Davis et al. 1991 use axes `X` forward, `Y` to the left, `Z` up, with the same origin and
//! the same plane: `x_ISB = X`, `y_ISB = Z`, `z_ISB = −Y`.
//!
//! # Worked example
//! ```
//! use kid3d_model::centres::{HipRegression, PelvicDimensions};
//! use kid3d_model::Sex;
//! let d = PelvicDimensions { width: 0.25, depth: 0.16, leg_length: Some(0.9),
//!     marker_radius: Some(0.007), asis_trochanter: None, inter_asis: None };
//! // Harrington et al. 2007: x = −0.24 PD − 9.9, y = −0.30 PW − 10.9, z = 0.33 PW + 7.3 (mm)
//! let h = HipRegression::Harrington.right_hip(&d, Sex::Male)?;
//! approx::assert_relative_eq!(h.x, (-0.24 * 160.0 - 9.9) / 1000.0, epsilon = 1e-15);
//! approx::assert_relative_eq!(h.y, (-0.30 * 250.0 - 10.9) / 1000.0, epsilon = 1e-15);
//! approx::assert_relative_eq!(h.z, (0.33 * 250.0 + 7.3) / 1000.0, epsilon = 1e-15);
//! # Ok::<(), kid3d_model::ModelError>(())
//! ```

use nalgebra::{Matrix3, Vector3};

use crate::error::ModelError;
use crate::input::Sex;

type V = Vector3<f64>;

/// The trial-level pelvic dimensions (m) the regressions use.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PelvicDimensions {
    /// Pelvic width `PW`: distance between the ASIS markers (m).
    pub width: f64,
    /// Pelvic depth `PD`: distance between the middles of the ASIS and PSIS markers (m).
    pub depth: f64,
    /// Leg length `LL` of the side (m), when known.
    pub leg_length: Option<f64>,
    /// Marker radius (m), when known (Davis et al. 1991).
    pub marker_radius: Option<f64>,
    /// ASIS-to-trochanter distance of the side (m), when measured (Davis et al. 1991).
    pub asis_trochanter: Option<f64>,
    /// Inter-ASIS distance measured on the subject (m), when given (Davis et al. 1991;
    /// otherwise `width`).
    pub inter_asis: Option<f64>,
}

/// Which axes a pelvic frame is built with.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum PelvicAxes {
    /// Wu et al. 2002 (ISB): `Z` along the ASIS line first, `X` in the plane, orthogonal to
    /// it (the frame every published regression uses).
    #[default]
    Isb,
    /// `X` along mid-PSIS → mid-ASIS first, `Z` orthogonal to it towards the right ASIS
    /// (the direction the guide's construction table gives `u` of the pelvis).
    AnteriorFirst,
}

/// The pelvic frame: origin at mid-ASIS, columns `X`, `Y`, `Z` (see the module docs).
/// NaN when a marker is NaN; `None` when the spines are collinear or coincide.
pub fn pelvic_frame(
    asis_right: V,
    asis_left: V,
    psis_mid: V,
    axes: PelvicAxes,
) -> Option<(V, Matrix3<f64>)> {
    use crate::geometry::{unit, unit_cross};
    let o = (asis_right + asis_left) * 0.5;
    let across = asis_right - asis_left;
    let fwd = o - psis_mid;
    let (x, y, z) = match axes {
        PelvicAxes::Isb => {
            let z = unit(across, 1.0).ok()?;
            let y = unit_cross(z, fwd).ok()?;
            (y.cross(&z), y, z)
        }
        PelvicAxes::AnteriorFirst => {
            let x = unit(fwd, 1.0).ok()?;
            let y = unit_cross(across, x).ok()?;
            (x, y, x.cross(&y))
        }
    };
    Some((o, Matrix3::from_columns(&[x, y, z])))
}

/// A hip-joint-centre regression.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum HipRegression {
    /// Harrington, Zavatsky, Lawson, Yuan & Theologis 2007 (J Biomech 40:595–602), the
    /// equations in pelvic width and depth (mm): `x = −0.24 PD − 9.9`,
    /// `y = −0.30 PW − 10.9`, `z = 0.33 PW + 7.3`.
    #[default]
    Harrington,
    /// Harrington et al. 2007, the equations with leg length (mm): `x = −0.24 PD − 9.9`,
    /// `y = −0.16 PW − 0.04 LL − 7.1`, `z = 0.28 PD + 0.16 PW + 7.9`.
    HarringtonLegLength,
    /// Bell, Pedersen & Brand 1990 (J Biomech 23:617–621), in percent of pelvic width:
    /// `x = −19 %`, `y = −30 %`, `z = 36 %`.
    Bell,
    /// Hara, McGinley, Briggs, Baker & Sangeux 2016 (Sci Rep 6:37707), from leg length (mm):
    /// `x = 11 − 0.063 LL`, `y = −9 − 0.078 LL`, `z = 8 + 0.086 LL`.
    Hara,
    /// Davis, Õunpuu, Tyburski & Gage 1991 (Hum Mov Sci 10:575–587), the paper's angles
    /// (mm, Davis axes `X` forward, `Y` left, `Z` up): `C = 0.115 LL − 15.3`, `θ = 28.4°`,
    /// `β = 18°`, `xdis` the ASIS–trochanter distance (measured, or `0.1288 LL − 48.56`),
    /// `r` the marker radius, `aa` half the inter-ASIS distance;
    /// `X = C cos θ sin β − (xdis + r) cos β`, `Y = −(C sin θ − aa)` (right hip),
    /// `Z = −C cos θ cos β − (xdis + r) sin β`.
    Davis,
    /// Dumas, Chèze & Verriest 2007 (J Biomech 40:543–553, after Reed et al. 1999), in
    /// percent of pelvic width: men `(−9.5, −37.0, 36.1) %`, women `(−13.9, −33.6, 37.2) %`.
    Dumas,
    /// Davis et al. 1991 as Vicon's Plug-in Gait computes it: the same equations with
    /// `θ = 0.5 rad` (28.65°) and `β = 0.314 rad` (17.99°), which move the hip by about
    /// 0.4 mm. The Plug-in Gait files of `../shared/c3d` agree with these to within their
    /// storage (`tests/model_c3d_pig.rs`: the hip on Vicon's femur axis), not with the
    /// paper's.
    PlugInGait,
}

impl HipRegression {
    /// Every regression.
    pub const ALL: [HipRegression; 7] = [
        HipRegression::Harrington,
        HipRegression::HarringtonLegLength,
        HipRegression::Bell,
        HipRegression::Hara,
        HipRegression::Davis,
        HipRegression::Dumas,
        HipRegression::PlugInGait,
    ];

    /// Short name (`"harrington"`, `"harrington-ll"`, `"bell"`, `"hara"`, `"davis"`,
    /// `"dumas"`, `"plug-in-gait"`).
    pub fn name(self) -> &'static str {
        match self {
            HipRegression::Harrington => "harrington",
            HipRegression::HarringtonLegLength => "harrington-ll",
            HipRegression::Bell => "bell",
            HipRegression::Hara => "hara",
            HipRegression::Davis => "davis",
            HipRegression::Dumas => "dumas",
            HipRegression::PlugInGait => "plug-in-gait",
        }
    }

    /// Parses [`HipRegression::name`] (case-insensitive).
    pub fn from_name(s: &str) -> Option<Self> {
        Self::ALL
            .into_iter()
            .find(|r| r.name().eq_ignore_ascii_case(s.trim()))
    }

    /// The right hip centre in the ISB pelvic frame (m).
    ///
    /// # Errors
    /// [`ModelError::MissingParameter`] when the regression needs the leg length (Hara,
    /// Davis, Harrington with leg length) or the marker radius (Davis) and it is unknown;
    /// [`ModelError::InvalidParameter`] for a non-positive or non-finite dimension.
    pub fn right_hip(self, d: &PelvicDimensions, sex: Sex) -> Result<V, ModelError> {
        positive("pelvic width", d.width)?;
        positive("pelvic depth", d.depth)?;
        let mm = 1000.0;
        let (pw, pd) = (d.width * mm, d.depth * mm);
        let ll = || -> Result<f64, ModelError> {
            let l = d.leg_length.ok_or_else(|| ModelError::MissingParameter {
                parameter: "leg length".into(),
                needed_by: format!("the {} hip regression", self.name()),
            })?;
            positive("leg length", l)?;
            Ok(l * mm)
        };
        let v = match self {
            HipRegression::Harrington => {
                V::new(-0.24 * pd - 9.9, -0.30 * pw - 10.9, 0.33 * pw + 7.3)
            }
            HipRegression::HarringtonLegLength => {
                let ll = ll()?;
                V::new(
                    -0.24 * pd - 9.9,
                    -0.16 * pw - 0.04 * ll - 7.1,
                    0.28 * pd + 0.16 * pw + 7.9,
                )
            }
            HipRegression::Bell => V::new(-0.19 * pw, -0.30 * pw, 0.36 * pw),
            HipRegression::Hara => {
                let ll = ll()?;
                V::new(11.0 - 0.063 * ll, -9.0 - 0.078 * ll, 8.0 + 0.086 * ll)
            }
            HipRegression::Davis | HipRegression::PlugInGait => {
                let ll = ll()?;
                let r = d
                    .marker_radius
                    .ok_or_else(|| ModelError::MissingParameter {
                        parameter: "marker diameter".into(),
                        needed_by: "the davis hip regression".into(),
                    })?
                    * mm;
                if !(r.is_finite() && r >= 0.0) {
                    return Err(ModelError::InvalidParameter {
                        parameter: "marker radius".into(),
                        value: r / mm,
                        reason: "must be finite and non-negative",
                    });
                }
                let xdis = match d.asis_trochanter {
                    Some(x) if x > 0.0 => x * mm,
                    _ => 0.1288 * ll - 48.56,
                };
                let aa = d.inter_asis.filter(|&a| a > 0.0).map_or(pw, |a| a * mm) / 2.0;
                let c = 0.115 * ll - 15.3;
                let (theta, beta) = if self == HipRegression::Davis {
                    (28.4_f64.to_radians(), 18.0_f64.to_radians())
                } else {
                    (0.5, 0.314)
                };
                let x = c * theta.cos() * beta.sin() - (xdis + r) * beta.cos();
                let y_left = -(c * theta.sin() - aa);
                let z_up = -c * theta.cos() * beta.cos() - (xdis + r) * beta.sin();
                // Davis' Y points left: the right hip's Y is negative, i.e. z_ISB = −Y.
                V::new(x, z_up, y_left)
            }
            HipRegression::Dumas => match sex {
                Sex::Male => V::new(-0.095, -0.370, 0.361) * pw,
                Sex::Female => V::new(-0.139, -0.336, 0.372) * pw,
            },
        };
        Ok(v / mm)
    }
}

/// The lumbar joint centre (L5/S1) of Dumas et al. 2007 (adjusted from Reed et al. 1999) in
/// the ISB pelvic frame (m): men `(−33.5, −3.2, 0) % PW`, women `(−34.0, 4.9, 0) % PW`.
///
/// # Errors
/// [`ModelError::InvalidParameter`] when `width` is not finite and positive.
pub fn lumbar_dumas(width: f64, sex: Sex) -> Result<V, ModelError> {
    positive("pelvic width", width)?;
    Ok(match sex {
        Sex::Male => V::new(-0.335, -0.032, 0.0),
        Sex::Female => V::new(-0.340, 0.049, 0.0),
    } * width)
}

/// The thorax frame of Dumas et al. 2007 for the cervical and shoulder regressions: `X` from
/// C7 to the incisura jugularis, `Z = X × (C7 − L)` normalised (to the right), `Y = Z × X`,
/// where `L` is the lumbar joint centre (or, without a pelvis, a lower point of the trunk:
/// the model uses the middle of T8 and the xiphoid).
pub fn thorax_frame(c7: V, ij: V, lower: V) -> Option<Matrix3<f64>> {
    use crate::geometry::{unit, unit_cross};
    let x = unit(ij - c7, 1.0).ok()?;
    let z = unit_cross(x, c7 - lower).ok()?;
    Some(Matrix3::from_columns(&[x, z.cross(&x), z]))
}

/// The cervical joint centre of Dumas et al. 2007: `C7 + k TW (cos θ X + sin θ Y)` in the
/// [`thorax_frame`], `TW` the C7–incisura distance (m); men `θ = 8°`, `k = 0.55`, women
/// `θ = 14°`, `k = 0.53`. Returns the offset from C7 in the thorax frame.
pub fn cervical_dumas(tw: f64, sex: Sex) -> V {
    let (deg, k) = match sex {
        Sex::Male => (8.0_f64, 0.55),
        Sex::Female => (14.0, 0.53),
    };
    let a = deg.to_radians();
    V::new(a.cos(), a.sin(), 0.0) * (k * tw)
}

/// The shoulder joint centre of Dumas et al. 2007: `acromion + k TW (cos θ X + sin θ Y)` in
/// the [`thorax_frame`]; men `θ = −11°`, `k = 0.33`, women `θ = −5°`, `k = 0.36`. Returns the
/// offset from the acromion in the thorax frame.
pub fn shoulder_dumas(tw: f64, sex: Sex) -> V {
    let (deg, k) = match sex {
        Sex::Male => (-11.0_f64, 0.33),
        Sex::Female => (-5.0, 0.36),
    };
    let a = deg.to_radians();
    V::new(a.cos(), a.sin(), 0.0) * (k * tw)
}

fn positive(name: &str, v: f64) -> Result<(), ModelError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(ModelError::InvalidParameter {
            parameter: name.into(),
            value: v,
            reason: "must be finite and positive",
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn dims() -> PelvicDimensions {
        PelvicDimensions {
            width: 0.240,
            depth: 0.150,
            leg_length: Some(0.880),
            marker_radius: Some(0.007),
            asis_trochanter: None,
            inter_asis: None,
        }
    }

    /// Worked cases computed by hand from each paper's equations (PW 240, PD 150, LL 880,
    /// marker radius 7 mm).
    #[test]
    fn each_regression_gives_the_hand_computed_right_hip() {
        let d = dims();
        let mm = |x: f64, y: f64, z: f64| V::new(x, y, z) / 1000.0;
        let cases = [
            // Harrington: −0.24·150 − 9.9 = −45.9; −0.30·240 − 10.9 = −82.9; 0.33·240 + 7.3 = 86.5
            (HipRegression::Harrington, mm(-45.9, -82.9, 86.5)),
            // with LL: −45.9; −0.16·240 − 0.04·880 − 7.1 = −80.7; 0.28·150 + 0.16·240 + 7.9 = 88.3
            (HipRegression::HarringtonLegLength, mm(-45.9, -80.7, 88.3)),
            // Bell: −0.19·240 = −45.6; −0.30·240 = −72; 0.36·240 = 86.4
            (HipRegression::Bell, mm(-45.6, -72.0, 86.4)),
            // Hara: 11 − 0.063·880 = −44.44; −9 − 0.078·880 = −77.64; 8 + 0.086·880 = 83.68
            (HipRegression::Hara, mm(-44.44, -77.64, 83.68)),
            // Dumas (men): −0.095·240 = −22.8; −0.37·240 = −88.8; 0.361·240 = 86.64
            (HipRegression::Dumas, mm(-22.8, -88.8, 86.64)),
        ];
        for (r, want) in cases {
            let got = r.right_hip(&d, Sex::Male).unwrap();
            assert_relative_eq!(got, want, epsilon = 1e-12);
        }
        // Davis: C = 0.115·880 − 15.3 = 85.9; xdis = 0.1288·880 − 48.56 = 64.784; r = 7;
        // θ = 28.4°, β = 18°; aa = 120.
        let (c, xr, aa) = (85.9_f64, 64.784 + 7.0, 120.0);
        let (ct, st) = (28.4_f64.to_radians().cos(), 28.4_f64.to_radians().sin());
        let (cb, sb) = (18.0_f64.to_radians().cos(), 18.0_f64.to_radians().sin());
        let davis = mm(c * ct * sb - xr * cb, -c * ct * cb - xr * sb, aa - c * st);
        assert_relative_eq!(
            HipRegression::Davis.right_hip(&d, Sex::Male).unwrap(),
            davis,
            epsilon = 1e-12
        );
        // numerically: X = −44.92, Z (up) = −94.05, lateral 79.14 mm
        assert_relative_eq!(
            davis * 1000.0,
            V::new(-44.92, -94.05, 79.14),
            epsilon = 0.01
        );
        // Plug-in Gait's angles, θ = 0.5 rad, β = 0.314 rad: within 0.5 mm of the paper's
        let (ct, st) = (0.5_f64.cos(), 0.5_f64.sin());
        let (cb, sb) = (0.314_f64.cos(), 0.314_f64.sin());
        let pig = mm(c * ct * sb - xr * cb, -c * ct * cb - xr * sb, aa - c * st);
        let got = HipRegression::PlugInGait.right_hip(&d, Sex::Male).unwrap();
        assert_relative_eq!(got, pig, epsilon = 1e-12);
        let shift = (got - davis).norm();
        assert!(shift > 2e-4 && shift < 5e-4, "{shift}");
        assert_eq!(
            HipRegression::from_name("Plug-in-Gait"),
            Some(HipRegression::PlugInGait)
        );
    }

    #[test]
    fn regressions_needing_leg_length_or_marker_size_name_the_missing_parameter() {
        let mut d = dims();
        d.leg_length = None;
        for r in [
            HipRegression::Hara,
            HipRegression::Davis,
            HipRegression::HarringtonLegLength,
        ] {
            match r.right_hip(&d, Sex::Male) {
                Err(ModelError::MissingParameter { parameter, .. }) => {
                    assert_eq!(parameter, "leg length")
                }
                other => panic!("{r:?}: {other:?}"),
            }
        }
        let mut d = dims();
        d.marker_radius = None;
        assert!(matches!(
            HipRegression::Davis.right_hip(&d, Sex::Male),
            Err(ModelError::MissingParameter { .. })
        ));
        let mut d = dims();
        d.width = -0.1;
        assert!(matches!(
            HipRegression::Bell.right_hip(&d, Sex::Male),
            Err(ModelError::InvalidParameter { .. })
        ));
        assert_eq!(
            HipRegression::from_name("Harrington"),
            Some(HipRegression::Harrington)
        );
        assert_eq!(HipRegression::from_name("nope"), None);
    }

    #[test]
    fn pelvic_frames_are_orthonormal_and_agree_on_a_symmetric_pelvis() {
        let ra = V::new(0.05, 1.0, 0.12);
        let la = V::new(0.05, 1.0, -0.12);
        let mp = V::new(-0.11, 1.02, 0.0);
        let (o, a) = pelvic_frame(ra, la, mp, PelvicAxes::Isb).unwrap();
        let (_, b) = pelvic_frame(ra, la, mp, PelvicAxes::AnteriorFirst).unwrap();
        assert_relative_eq!(o, V::new(0.05, 1.0, 0.0));
        assert_relative_eq!(a.transpose() * a, Matrix3::identity(), epsilon = 1e-15);
        assert_relative_eq!(a.determinant(), 1.0, epsilon = 1e-15);
        assert_relative_eq!(a, b, epsilon = 1e-15);
        assert_relative_eq!(a.column(2).into_owned(), V::z(), epsilon = 1e-15);
        assert!(pelvic_frame(ra, la, (ra + la) * 0.5 + (ra - la), PelvicAxes::Isb).is_none());
        let t = thorax_frame(
            V::new(-0.1, 1.4, 0.0),
            V::new(0.05, 1.38, 0.0),
            V::new(-0.08, 1.1, 0.0),
        )
        .unwrap();
        assert_relative_eq!(t.column(2).into_owned(), V::z(), epsilon = 1e-15);
        assert_relative_eq!(
            cervical_dumas(0.15, Sex::Male),
            V::new(8f64.to_radians().cos(), 8f64.to_radians().sin(), 0.0) * 0.0825,
            epsilon = 1e-15
        );
        assert_relative_eq!(
            lumbar_dumas(0.25, Sex::Female).unwrap(),
            V::new(-0.085, 0.01225, 0.0),
            epsilon = 1e-15
        );
    }
}
