//! The synthetic gait trial as a C3D file's content ([`gait_c3d`]), the way a lab's
//! software would store the measured session: the skin markers (as [`kid3d_c3d::C3d`]
//! holds them, in metres; the writer stores millimetres), the lab axes, the subject
//! parameters and the gait events. Write it with [`kid3d_c3d::write`] (or
//! [`kid3d_c3d::to_bytes`]); add analog channels or force platforms to it first.
//!
//! | content | where |
//! | --- | --- |
//! | markers, one point each: `RCAL`, `RMH1`, `RMH5` (foot), `RTT`, `RFH`, `RLM`, `RMM` (shank), `RGT`, `RLE`, `RME` (thigh), `RASIS`, `LASIS`, `RPSIS`, `LPSIS` (pelvis) | `POINT` (the labels of the bundled marker set `toolbox-gait`: [`marker_labels`]) |
//! | the lab axes: the data are in the toolbox's ICS (X forward, Y up, Z right) | `POINT:X_SCREEN = "+X"`, `POINT:Y_SCREEN = "+Y"` |
//! | body mass (kg), height (mm), sex | `PROCESSING:Bodymass`, `PROCESSING:Height`, `SUBJECT:SEX = "M"` |
//! | right heel strikes and toe-offs at their exact times ([`GaitModel::heel_strikes`], [`GaitModel::toe_offs`]) | `EVENT` (context `Right`, labels `Foot Strike`, `Foot Off`) |
//!
//! The markers are the measured ones (soft-tissue artefact and noise) or the true ones
//! ([`GaitMarkers`]). The force plate is not written (its wrench is in the trial and its
//! truth: a caller adds the plate's channels and `FORCE_PLATFORM` parameters).
//!
//! ```
//! use kid3d_synth::c3d::{GaitMarkers, gait_c3d};
//! use kid3d_synth::{model::GaitModel, synthetic_gait};
//! let s = synthetic_gait(kid3d_synth::DEFAULT_SEED);
//! let c3d = gait_c3d(&GaitModel::standard(), &s, GaitMarkers::Measured)?;
//! assert_eq!((c3d.n_frames, c3d.n_points()), (441, 14));
//! // through the writer and the reader: the markers within float32 storage of millimetres
//! let back = kid3d_c3d::from_bytes(&kid3d_c3d::to_bytes(&c3d)?, &Default::default())?;
//! let k = back.point_index("RLE").unwrap();
//! let stored = back.points[200 * back.n_points() + k];
//! let thigh = &s.trial.segments[3].markers; // GT, LE, ME
//! let le = thigh.positions[200 * thigh.n_markers + 1];
//! assert!((0..3).all(|c| (stored[c] - le[c]).abs() < 1e-7));
//! assert_eq!(back.events.len(), 5 + 4); // the heel strikes at both ends, the 4 toe-offs
//! # Ok::<(), kid3d_c3d::C3dError>(())
//! ```

use kid3d_c3d::{C3d, C3dError, Event, Parameter, PointKind};

use crate::SyntheticTrial;
use crate::model::GaitModel;

/// Which markers [`gait_c3d`] writes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum GaitMarkers {
    /// The trial's markers: with soft-tissue artefact and noise (as measured; the default).
    #[default]
    Measured,
    /// The truth's markers: rigidly attached, without artefact or noise.
    True,
}

/// The point labels of the markers of segments 1..=4 of `model`, in the order of the
/// segments (foot, shank, thigh, pelvis) and of each segment's `rM`: the side letter `R`
/// before the limb's marker names, the pelvis's names as they are (`RASIS`, `LASIS`,
/// `RPSIS`, `LPSIS`) — the labels of the bundled marker set `toolbox-gait`.
pub fn marker_labels(model: &GaitModel) -> Vec<String> {
    (1..=4)
        .flat_map(|i| {
            model.subject.segments[i].marker_names.iter().map(move |n| {
                if i == 4 {
                    n.to_string()
                } else {
                    format!("R{n}")
                }
            })
        })
        .collect()
}

/// The synthetic trial `s` of `model` (from [`crate::generate`]; for the embedded trial
/// [`GaitModel::standard`] and [`crate::synthetic_gait`]) as a C3D file's content: see the
/// [module docs](self).
///
/// # Errors
/// [`C3dError::InvalidInput`] when the trial's rate is not positive or its markers do not
/// match `model`'s (a trial of another model).
pub fn gait_c3d(
    model: &GaitModel,
    s: &SyntheticTrial,
    markers: GaitMarkers,
) -> Result<C3d, C3dError> {
    let n = s.trial.n_frames();
    let rate = s.truth.rate;
    let mut c = C3d::new(rate, n)?;
    let labels = marker_labels(model);
    let mut label = labels.iter();
    for i in 1..=4 {
        let m = match markers {
            GaitMarkers::Measured => &s.trial.segments[i].markers,
            GaitMarkers::True => &s.truth.segments[i].markers,
        };
        let names = &model.subject.segments[i].marker_names;
        if m.n_markers != names.len() || m.positions.len() != n * m.n_markers {
            return Err(C3dError::InvalidInput {
                what: format!("synthetic trial, segment {i}"),
                reason: format!(
                    "{} markers over {} positions, the model names {} markers over {n} frames",
                    m.n_markers,
                    m.positions.len(),
                    names.len()
                ),
            });
        }
        for j in 0..m.n_markers {
            let xyz: Vec<[f64; 3]> = (0..n)
                .map(|f| {
                    let p = m.positions[f * m.n_markers + j];
                    [p.x, p.y, p.z]
                })
                .collect();
            let l = label.next().expect("one label a marker");
            c.add_point(l, PointKind::Marker, &xyz)?;
        }
    }
    let what = match markers {
        GaitMarkers::Measured => "synthetic marker (soft-tissue artefact and noise)",
        GaitMarkers::True => "synthetic marker (true, rigidly attached)",
    };
    c.point_descriptions = vec![what.to_string(); c.n_points()];
    c.parameters
        .set("POINT", Parameter::string("X_SCREEN", "+X"));
    c.parameters
        .set("POINT", Parameter::string("Y_SCREEN", "+Y"));
    c.parameters.set(
        "PROCESSING",
        Parameter::floats("Bodymass", &[model.subject.mass as f32]),
    );
    c.parameters.set(
        "PROCESSING",
        Parameter::floats("Height", &[(model.subject.stature * 1000.0) as f32]),
    );
    c.parameters.set("SUBJECT", Parameter::string("SEX", "M"));
    let event = |label: &str, time: f64| Event {
        context: "Right".into(),
        label: label.into(),
        description: String::new(),
        time,
        frame: (time * rate).round() as i64 + 1,
    };
    let mut events: Vec<Event> = model
        .heel_strikes()
        .into_iter()
        .map(|t| event("Foot Strike", t))
        .chain(model.toe_offs().into_iter().map(|t| event("Foot Off", t)))
        .collect();
    events.sort_by(|a, b| a.time.total_cmp(&b.time));
    c.events = events;
    Ok(c)
}
