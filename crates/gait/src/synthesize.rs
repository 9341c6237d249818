//! A force plate synthesized from a known ground reaction, for trials made by construction
//! (the embedded synthetic trial as a C3D file, whose markers the marker model writes).
//!
//! [`add_force_plate`] adds one type-2 plate (`Fx Fy Fz Mx My Mz` about its measurement
//! origin, C3D user guide, "The FORCE_PLATFORM group") lying flat under the given centres
//! of pressure, its channels made so that the C3D reader's processing gives back the
//! ground reaction: with the plate's axes `R` (columns `x`, `y`, `z` in the laboratory), its
//! surface centre `C` and `o` the surface centre from the measurement origin (plate
//! frame), the channels are `Rᵀ F` and `Rᵀ M_C + o × Rᵀ F`, where
//! `M_C = T + (P − C) × F` is the moment about `C` of the force `F` at the centre of
//! pressure `P` with the free moment `T`.

use nalgebra::{Matrix3, Vector3};

use kid3d_c3d::{C3d, Parameter, ParameterData, length_factor};
use kid3d_model::build::{BuildReport, SideTrial};
use kid3d_model::{Limb, Sex, Side};
use kid3d_natcoord::{NaturalCoordinates, Trial};

use crate::error::{GaitError, Result};

type V = Vector3<f64>;

/// The ground reaction to synthesize, in the laboratory frame (SI), one value a point
/// frame: the force of the plate on the foot, its centre of pressure and the free moment
/// about it. Frames without contact hold a zero force (their centre of pressure is not
/// used).
#[derive(Clone, Debug, PartialEq)]
pub struct GroundReaction {
    /// Force (N).
    pub force: Vec<V>,
    /// Centre of pressure (m).
    pub cop: Vec<V>,
    /// Free moment about the centre of pressure (N m).
    pub free_moment: Vec<V>,
}

/// The measurement origin of the plates made here: 20 mm below the surface centre, a few
/// millimetres off its axis (plate frame, mm, as `FORCE_PLATFORM:ORIGIN` stores it).
pub const ORIGIN_MM: [f64; 3] = [3.0, -2.0, -20.0];

/// Adds to `c3d` (a trial without analog channels or force plates)
/// one type-2 plate carrying `load`, one analog sample a frame, lying in the horizontal
/// plane (`up` the laboratory's upward unit vertical, `forward` a horizontal direction: the
/// plate's `x`) at the height of the loaded frames' lowest centre of pressure, and
/// `margin` metres larger on every side than the centres of pressure of the frames loaded
/// above 1 N. Returns the plate's centre (m).
///
/// # Errors
/// [`GaitError::Shape`] when the series do not have the trial's frames;
/// [`GaitError::InvalidOption`] when the trial already has analog channels or plates,
/// when no frame is loaded, or when `up` and `forward` are not orthonormal.
pub fn add_force_plate(
    c3d: &mut C3d,
    load: &GroundReaction,
    up: &V,
    forward: &V,
    margin: f64,
) -> Result<V> {
    let n = c3d.n_frames;
    for (what, len) in [
        ("ground reaction force", load.force.len()),
        ("centre of pressure", load.cop.len()),
        ("free moment", load.free_moment.len()),
    ] {
        if len != n {
            return Err(GaitError::Shape {
                what: what.into(),
                expected: n,
                got: len,
            });
        }
    }
    let bad = |name, value, reason| {
        Err(GaitError::InvalidOption {
            name,
            value,
            reason,
        })
    };
    if !c3d.analog_labels.is_empty() || !c3d.force_plates.is_empty() {
        return bad(
            "analog channels",
            c3d.analog_labels.len() as f64,
            "the plate is added to a trial without analog channels or plates",
        );
    }
    if (up.norm() - 1.0).abs() > 1e-9
        || (forward.norm() - 1.0).abs() > 1e-9
        || up.dot(forward).abs() > 1e-9
    {
        return bad("up", up.norm(), "up and forward must be orthonormal");
    }
    if !(margin.is_finite() && margin >= 0.0) {
        return bad("margin", margin, "must be finite and not negative");
    }
    // plate axes: x forward, y = z × x, z down
    let z = -up;
    let x = *forward;
    let y = z.cross(&x);
    let axes = Matrix3::from_columns(&[x, y, z]);
    let loaded: Vec<usize> = (0..n)
        .filter(|&i| load.force[i].norm() > 1.0 && load.cop[i].iter().all(|c| c.is_finite()))
        .collect();
    if loaded.is_empty() {
        return bad("ground reaction", 0.0, "no frame is loaded above 1 N");
    }
    let local: Vec<V> = loaded
        .iter()
        .map(|&i| axes.transpose() * load.cop[i])
        .collect();
    let (mut lo, mut hi) = (V::repeat(f64::INFINITY), V::repeat(f64::NEG_INFINITY));
    for p in &local {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    // z points down: the lowest centre of pressure has the largest z
    let centre = axes * V::new((lo.x + hi.x) / 2.0, (lo.y + hi.y) / 2.0, hi.z);
    let half = ((hi.x - lo.x) / 2.0 + margin, (hi.y - lo.y) / 2.0 + margin);
    let o = V::from(ORIGIN_MM) / 1000.0;
    let mut values = Vec::with_capacity(6 * n);
    for i in 0..n {
        let f = load.force[i];
        let (m_c, f_p) = if f.norm() == 0.0 {
            (V::zeros(), V::zeros())
        } else {
            (
                load.free_moment[i] + (load.cop[i] - centre).cross(&f),
                axes.transpose() * f,
            )
        };
        let m_o = axes.transpose() * m_c + o.cross(&f_p);
        values.extend_from_slice(&[f_p.x, f_p.y, f_p.z]);
        values.extend(m_o.iter().map(|v| v * 1000.0));
    }
    let labels: Vec<String> = ["Fx1", "Fy1", "Fz1", "Mx1", "My1", "Mz1"]
        .map(String::from)
        .to_vec();
    let units: Vec<String> = ["N", "N", "N", "Nmm", "Nmm", "Nmm"]
        .map(String::from)
        .to_vec();
    c3d.set_analogs(1, &labels, &units, values)
        .map_err(|source| GaitError::C3d {
            path: "synthesized plate".into(),
            source,
        })?;
    // corners and origin in POINT:UNITS
    let unit = c3d
        .parameters
        .get("POINT", "UNITS")
        .and_then(|p| p.string_value())
        .and_then(|u| length_factor(&u))
        .unwrap_or(1e-3);
    let corner = |sx: f64, sy: f64| -> [f32; 3] {
        let p = centre + x * (sx * half.0) + y * (sy * half.1);
        [0, 1, 2].map(|k| (p[k] / unit) as f32)
    };
    let corners: Vec<f32> = [(1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0)]
        .iter()
        .flat_map(|&(a, b)| corner(a, b))
        .collect();
    let g = c3d.parameters.group_mut("FORCE_PLATFORM");
    g.set(Parameter::ints("USED", &[1]));
    g.set(Parameter::ints("TYPE", &[2]));
    g.set(Parameter::new(
        "CORNERS",
        vec![3, 4, 1],
        ParameterData::Float(corners),
    ));
    g.set(Parameter::new(
        "ORIGIN",
        vec![3, 1],
        ParameterData::Float(ORIGIN_MM.map(|v| (v * 1e-3 / unit) as f32).to_vec()),
    ));
    g.set(Parameter::new(
        "CHANNEL",
        vec![6, 1],
        ParameterData::Int16((1..=6).collect()),
    ));
    Ok(centre)
}

/// A right lower limb handed to [`crate::pipeline::analyse`] by construction, as the marker
/// model would hand it over: segments 1–4 of `trial` (already in the model frame: the
/// laboratory → model rotation is the identity, nothing mirrored), segment 0 and the ground
/// wrench unknown (NaN, so that nothing of `trial`'s own wrench can reach the results: the
/// pipeline gives them from the plates), a male subject of `mass` kg (for the outputs per
/// kg), `source` saying where the mass and sex come from.
///
/// ```
/// use kid3d_gait::synthesize::known_right_side;
/// let trial = kid3d_synth::synthetic_gait(kid3d_synth::DEFAULT_SEED).trial;
/// let side = known_right_side(&trial, 75.0, "the synthetic subject");
/// assert!(side.trial.grf_force.iter().all(|f| f.iter().all(|x| x.is_nan())));
/// assert_eq!(side.trial.segments[1].q, trial.segments[1].q);
/// ```
pub fn known_right_side(trial: &Trial, mass: f64, source: &'static str) -> SideTrial {
    let mut trial = trial.clone();
    let n = trial.n_frames();
    trial.segments[0].q = vec![NaturalCoordinates::from_array([f64::NAN; 12]); n];
    trial.grf_force = vec![V::repeat(f64::NAN); n];
    trial.grf_moment = vec![V::repeat(f64::NAN); n];
    SideTrial {
        side: Side::Right,
        trial,
        rotation: Matrix3::identity(),
        mirrored: false,
        centres: Vec::new(),
        report: BuildReport {
            marker_set: "toolbox-gait".into(),
            side: Side::Right,
            limb: Limb::Lower,
            n_frames: n,
            substitutions: Vec::new(),
            constructions: Vec::new(),
            missing: Vec::new(),
            incomplete: Vec::new(),
            pelvic_dimensions: None,
            body_mass: (mass, source),
            sex: (Sex::Male, source),
            segment_length: [0.0; 4],
            length_range: [0.0; 4],
            inertia_rotation: [0.0; 4],
            calibrated: Vec::new(),
            orientation: "by construction: the trial's own axes".into(),
            notes: Vec::new(),
        },
    }
}
