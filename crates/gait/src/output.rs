//! The results as lab software stores model outputs: a copy of the trial's C3D with point
//! channels added for each side analysed — joint centres (markers, laboratory frame),
//! joint angles, forces, moments and powers.
//!
//! Labels follow Plug-in Gait's (`RHipAngles`, `LKneeMoment`, `RAnklePower`, `RHJC` …)
//! with the suffix [`SUFFIX`], so that they never collide with the outputs the file may
//! already hold. Angles, forces and moments hold their (sagittal, frontal, transverse)
//! components in `x`, `y`, `z` ([`crate::pipeline::plane_components`]); a power holds the
//! joint power in `z` (`x`, `y` zero), as Plug-in Gait stores it. Each channel is stored in
//! the unit the file uses for its kind (`POINT:ANGLE_UNITS` …): when that unit is per
//! kilogram (`Nmm/kg`, `W/kg`), the values are divided by the body mass. Frames where a
//! value is unknown (the load unknown, markers missing) are missing points.

use nalgebra::Vector3;

use kid3d_c3d::{C3d, PointKind, si_factor};
use kid3d_model::Side;

use crate::error::{GaitError, Result};
use crate::pipeline::{GaitResult, JOINTS, SideResult, plane_components};

type V = Vector3<f64>;

/// The suffix of every channel kid3d adds.
pub const SUFFIX: &str = "_kid3d";

/// A channel of [`results_c3d`]: its label, kind and description.
#[derive(Clone, Debug, PartialEq)]
pub struct Channel {
    /// The point label (`RKneeMoment_kid3d`).
    pub label: String,
    /// Its kind.
    pub kind: PointKind,
    /// What it holds.
    pub description: String,
}

fn capital(s: &str) -> String {
    let mut c = s.chars();
    c.next()
        .map(|f| f.to_ascii_uppercase().to_string() + c.as_str())
        .unwrap_or_default()
}

/// Whether the file stores `kind` per kilogram of body mass.
fn per_kg(c3d: &C3d, kind: PointKind) -> bool {
    c3d.parameters
        .get("POINT", kind.units_parameter())
        .and_then(|p| p.string_value())
        .and_then(|u| si_factor(kind, &u))
        .is_some_and(|(_, si)| si.ends_with("/kg"))
}

/// The side's channels and their values (SI, per kg where the file wants it).
fn side_channels(c3d: &C3d, s: &SideResult, mass: f64) -> Result<Vec<(Channel, Vec<[f64; 3]>)>> {
    let p = match s.side {
        Side::Right => "R",
        Side::Left => "L",
    };
    let n = s.angles[0].len();
    let mut out = Vec::new();
    let t = if s.mirrored {
        Vector3::new(1.0, 1.0, -1.0)
    } else {
        V::repeat(1.0)
    };
    let to_lab = |x: &V| s.rotation.transpose() * x.component_mul(&t);
    for (name, label) in [("ankle", "AJC"), ("knee", "KJC"), ("hip", "HJC")] {
        if let Some(c) = s.centres.iter().find(|c| c.name == name) {
            let v: Vec<[f64; 3]> = c.points.iter().map(|x| to_lab(x).into()).collect();
            if v.len() == n {
                out.push((
                    Channel {
                        label: format!("{p}{label}{SUFFIX}"),
                        kind: PointKind::Marker,
                        description: format!("kid3d {} {name} joint centre", s.side),
                    },
                    v,
                ));
            }
        }
    }
    for (j, joint) in JOINTS.iter().enumerate() {
        let comps = plane_components(j + 1);
        let planes = |v: &[V], scale: f64| -> Vec<[f64; 3]> {
            v.iter().map(|x| comps.map(|c| x[c] * scale)).collect()
        };
        let scale = |kind| {
            if per_kg(c3d, kind) {
                if !(mass.is_finite() && mass > 0.0) {
                    return Err(GaitError::InvalidOption {
                        name: "body mass",
                        value: mass,
                        reason: "the file stores its model outputs per kilogram and the body mass is not positive",
                    });
                }
                Ok(1.0 / mass)
            } else {
                Ok(1.0)
            }
        };
        let j_name = capital(joint);
        out.push((
            Channel {
                label: format!("{p}{j_name}Angles{SUFFIX}"),
                kind: PointKind::Angle,
                description: format!(
                    "kid3d {} {joint} angles (sagittal, frontal, transverse)",
                    s.side
                ),
            },
            planes(&s.angles[j], 1.0),
        ));
        out.push((
            Channel {
                label: format!("{p}{j_name}Force{SUFFIX}"),
                kind: PointKind::Force,
                description: format!("kid3d {} {joint} force on the JCS axes", s.side),
            },
            planes(&s.forces[j], scale(PointKind::Force)?),
        ));
        out.push((
            Channel {
                label: format!("{p}{j_name}Moment{SUFFIX}"),
                kind: PointKind::Moment,
                description: format!("kid3d {} {joint} moment on the JCS axes", s.side),
            },
            planes(&s.moments[j], scale(PointKind::Moment)?),
        ));
        let k = scale(PointKind::Power)?;
        out.push((
            Channel {
                label: format!("{p}{j_name}Power{SUFFIX}"),
                kind: PointKind::Power,
                description: format!("kid3d {} {joint} power (z)", s.side),
            },
            s.power[j].iter().map(|&w| [0.0, 0.0, w * k]).collect(),
        ));
    }
    Ok(out)
}

/// A copy of `c3d` (the file the result was computed from) with the result's channels
/// added (module docs); returns it and the channels added, in order.
///
/// # Errors
/// [`GaitError::Shape`] when the result does not have the file's frames;
/// [`GaitError::InvalidOption`] when the file stores outputs per kilogram and the body
/// mass is unknown; [`GaitError::C3d`] when a label is already taken.
pub fn results_c3d(c3d: &C3d, result: &GaitResult) -> Result<(C3d, Vec<Channel>)> {
    let mut out = c3d.clone();
    let mut all = Vec::new();
    for s in &result.sides {
        if s.angles[0].len() != c3d.n_frames {
            return Err(GaitError::Shape {
                what: format!("{} side results", s.side),
                expected: c3d.n_frames,
                got: s.angles[0].len(),
            });
        }
        all.extend(side_channels(c3d, s, result.summary.body_mass)?);
    }
    // every channel at once: the interleaved points are rebuilt once
    let list: Vec<(&str, PointKind, &[[f64; 3]])> = all
        .iter()
        .map(|(ch, values)| (ch.label.as_str(), ch.kind, values.as_slice()))
        .collect();
    let index = out.add_points(&list).map_err(|source| GaitError::C3d {
        path: "results".into(),
        source,
    })?;
    let mut channels = Vec::with_capacity(all.len());
    for (k, (ch, _)) in index.into_iter().zip(all) {
        out.point_descriptions[k] = ch.description.clone();
        channels.push(ch);
    }
    Ok((out, channels))
}
