//! The writer: Intel processor format, float points and analogs, every parameter kept.
//!
//! Values go back to the file's units (each point kind's unit parameter, the analog
//! channels' `OFFSET`, `SCALE` and `GEN_SCALE`), so that reading the written file gives
//! the values that were written, bit for bit: the reader's values in file units are single
//! floats and each conversion to SI is one multiplication by a constant, which the writer
//! inverts and rounds back to the same float.

use std::path::Path;

use crate::error::{C3dError, Result};
use crate::events::{group_events, set_group_events};
use crate::header::Header;
use crate::parameter::{Parameter, ParameterData, Parameters};
use crate::params_io;
use crate::read::BLOCK;
use crate::trial::{AnalogFormat, C3d, Event, Storage};
use crate::units::{PointKind, si_factor};
use crate::warning::Warnings;

fn bad(what: &str, reason: String) -> C3dError {
    C3dError::InvalidInput {
        what: what.to_string(),
        reason,
    }
}

/// Writes `c3d` to `path` (see [`to_bytes`]).
///
/// # Errors
/// As [`to_bytes`], and [`C3dError::Io`] when the file cannot be written.
pub fn write(c3d: &C3d, path: impl AsRef<Path>) -> Result<()> {
    let path = path.as_ref();
    let bytes = to_bytes(c3d).map_err(|e| e.in_file(path))?;
    std::fs::write(path, bytes).map_err(|source| C3dError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Splits a list over `NAME`, `NAME2` … (255 entries each), replacing the old parts.
fn set_list(params: &mut Parameters, group: &str, name: &str, values: &[String]) {
    let g = params.group_mut(group);
    for k in 2.. {
        if g.remove(&format!("{name}{k}")).is_none() {
            break;
        }
    }
    if values.is_empty() {
        g.set(Parameter::strings(name, &[] as &[&str], 1));
        // An empty [len, 0] array: keep a length of 1 so that the dimensions are valid.
        return;
    }
    for (k, chunk) in values.chunks(255).enumerate() {
        let n = if k == 0 {
            name.to_string()
        } else {
            format!("{name}{}", k + 1)
        };
        g.set(Parameter::strings(&n, chunk, 1));
    }
}

fn set_list_if_changed(params: &mut Parameters, group: &str, name: &str, values: &[String]) {
    let old = params.string_list(group, name);
    let absent = params.get(group, name).is_none();
    // The reader pads short lists with empty strings and ignores extra entries: the list
    // is unchanged when it agrees with the stored one on the stored entries.
    let k = old.len().min(values.len());
    let same = old[..k] == values[..k] && values[k..].iter().all(String::is_empty);
    if absent && values.iter().all(String::is_empty) || !absent && same {
        return;
    }
    set_list(params, group, name, values);
}

fn set_if_different(params: &mut Parameters, group: &str, p: Parameter) {
    if params.get(group, &p.name).map(|q| (&q.dimensions, &q.data))
        != Some((&p.dimensions, &p.data))
    {
        params.set(group, p);
    }
}

fn u16_param(name: &str, v: usize) -> Parameter {
    Parameter::new(name, vec![], ParameterData::Int16(vec![v as u16 as i16]))
}

fn two_words(name: &str, v: u64) -> Parameter {
    Parameter::new(
        name,
        vec![2],
        ParameterData::Int16(vec![
            (v & 0xFFFF) as u16 as i16,
            ((v >> 16) & 0xFFFF) as u16 as i16,
        ]),
    )
}

/// Encodes `c3d` as a C3D file: Intel, float storage, its parameters with the structural
/// ones (`POINT:USED`, `SCALE`, `RATE`, `FRAMES`, `DATA_START`, labels and unit lists,
/// `ANALOG:USED`, `RATE`, scaling, `EVENT` …) brought up to date, the others as they are.
/// Missing points (NaN residual or coordinate) are written with a fourth word of −1.
/// Trials over 65,535 frames get `POINT:FRAMES` as a float, `POINT:LONG_FRAMES` and
/// `TRIAL:ACTUAL_START_FIELD`/`ACTUAL_END_FIELD`.
///
/// # Errors
/// [`C3dError::InvalidInput`] when the arrays disagree with the counts (points, residuals,
/// cameras, analogs, labels), a rate or scale is not finite and positive, or a count
/// exceeds what the format holds.
pub fn to_bytes(c3d: &C3d) -> Result<Vec<u8>> {
    let np = c3d.point_labels.len();
    let n = c3d.n_frames;
    let nch = c3d.analog_labels.len();
    let spf = c3d.analog_samples_per_frame;
    let check = |what: &str, got: usize, want: usize| {
        if got == want {
            Ok(())
        } else {
            Err(bad(what, format!("{got} values, {want} expected")))
        }
    };
    check("points", c3d.points.len(), n * np)?;
    check("residuals", c3d.residuals.len(), n * np)?;
    check("cameras", c3d.cameras.len(), n * np)?;
    check("point_kinds", c3d.point_kinds.len(), np)?;
    check("analogs", c3d.analogs.len(), n * spf * nch)?;
    check("analog_offsets", c3d.analog_offsets.len(), nch)?;
    check("analog_scales", c3d.analog_scales.len(), nch)?;
    if !(c3d.point_rate.is_finite() && c3d.point_rate > 0.0) {
        return Err(bad("point_rate", format!("{} Hz", c3d.point_rate)));
    }
    if nch > 0 && spf == 0 {
        return Err(bad(
            "analog_samples_per_frame",
            "0 with analog channels".into(),
        ));
    }
    if np > 65_535 || nch > 65_535 || nch.checked_mul(spf).is_none_or(|w| w > 65_535) {
        return Err(bad(
            "counts",
            format!("{np} points, {nch} channels x {spf} samples: the header holds at most 65,535"),
        ));
    }
    if let Some(c) = c3d
        .analog_scales
        .iter()
        .position(|k| !(k.is_finite() && *k != 0.0))
    {
        return Err(bad(
            "analog_scales",
            format!("channel {c}: {}", c3d.analog_scales[c]),
        ));
    }

    let mut params = c3d.parameters.clone();
    // POINT
    let old_scale = params.get("POINT", "SCALE").and_then(Parameter::f64);
    let scale_mag = old_scale
        .map(f64::abs)
        .filter(|s| s.is_finite() && *s > 0.0)
        .unwrap_or(0.1) as f32;
    set_if_different(&mut params, "POINT", u16_param("USED", np));
    set_if_different(
        &mut params,
        "POINT",
        Parameter::floats("SCALE", &[-scale_mag]),
    );
    let rate32 = c3d.point_rate as f32;
    if params.get("POINT", "RATE").and_then(Parameter::f64) != Some(f64::from(rate32))
        || f64::from(rate32) != c3d.point_rate
    {
        set_if_different(&mut params, "POINT", Parameter::floats("RATE", &[rate32]));
    }
    if n <= 65_535 {
        let p = params.get("POINT", "FRAMES");
        let same = p.and_then(Parameter::u16s).and_then(|v| v.first().copied()) == Some(n as u64);
        if !same {
            params.set("POINT", u16_param("FRAMES", n));
        }
    } else {
        params.set("POINT", Parameter::floats("FRAMES", &[n as f32]));
        params.set("POINT", Parameter::floats("LONG_FRAMES", &[n as f32]));
        let first = u64::from(c3d.first_frame.max(1));
        params.set("TRIAL", two_words("ACTUAL_START_FIELD", first));
        params.set("TRIAL", two_words("ACTUAL_END_FIELD", first + n as u64 - 1));
    }
    set_list_if_changed(&mut params, "POINT", "LABELS", &c3d.point_labels);
    let mut descriptions = c3d.point_descriptions.clone();
    descriptions.resize(np, String::new());
    set_list_if_changed(&mut params, "POINT", "DESCRIPTIONS", &descriptions);
    for kind in PointKind::ALL {
        let used: Vec<String> = c3d
            .point_labels
            .iter()
            .zip(&c3d.point_kinds)
            .filter(|(_, k)| **k == kind)
            .map(|(l, _)| l.clone())
            .collect();
        let unit_ok = params
            .get("POINT", kind.units_parameter())
            .and_then(|p| p.string_value())
            .is_some_and(|u| si_factor(kind, &u).is_some());
        if !used.is_empty() && !unit_ok {
            params.set(
                "POINT",
                Parameter::string(kind.units_parameter(), kind.default_file_unit()),
            );
        }
        if let Some(list) = kind.list_parameter() {
            let old = params.string_list("POINT", list);
            let old_in_file: Vec<&String> = old
                .iter()
                .filter(|l| c3d.point_labels.contains(l))
                .collect();
            let same = old_in_file.len() == used.len()
                && old_in_file.iter().zip(&used).all(|(a, b)| *a == b);
            if !same {
                set_list(&mut params, "POINT", list, &used);
            }
        }
    }
    // The factors of the written file, exactly as the reader will compute them.
    let mut w = Warnings::default();
    let (kinds, _, factors, length) = crate::read::point_units(&params, &c3d.point_labels, &mut w);
    if kinds != c3d.point_kinds {
        return Err(bad(
            "point_kinds",
            "two points share a label but have different kinds".into(),
        ));
    }

    // ANALOG
    if nch > 0 || params.group("ANALOG").is_some() {
        set_if_different(&mut params, "ANALOG", u16_param("USED", nch));
        set_list_if_changed(&mut params, "ANALOG", "LABELS", &c3d.analog_labels);
        let mut d = c3d.analog_descriptions.clone();
        d.resize(nch, String::new());
        set_list_if_changed(&mut params, "ANALOG", "DESCRIPTIONS", &d);
        let mut u = c3d.analog_units.clone();
        u.resize(nch, String::new());
        set_list_if_changed(&mut params, "ANALOG", "UNITS", &u);
        let ar = (c3d.point_rate * spf as f64) as f32;
        if params.get("ANALOG", "RATE").and_then(Parameter::f64) != Some(f64::from(ar)) {
            params.set("ANALOG", Parameter::floats("RATE", &[ar]));
        }
        // Scaling: keep the file's parameters when they give the same scales and offsets.
        let (_, offsets, scales) =
            crate::read::analog_scaling(&params, nch, &mut w).unwrap_or_default();
        if scales != c3d.analog_scales {
            let s: Vec<f32> = c3d.analog_scales.iter().map(|&k| k as f32).collect();
            if s.iter()
                .zip(&c3d.analog_scales)
                .any(|(a, b)| f64::from(*a) != *b)
            {
                return Err(bad(
                    "analog_scales",
                    "scales must be single-precision floats".into(),
                ));
            }
            let g = params.group_mut("ANALOG");
            for k in 2.. {
                if g.remove(&format!("SCALE{k}")).is_none() {
                    break;
                }
            }
            g.set(Parameter::new("SCALE", vec![nch], ParameterData::Float(s)));
            g.set(Parameter::floats("GEN_SCALE", &[1.0]));
        }
        let unsigned = c3d.analog_format == AnalogFormat::Unsigned;
        let same_offsets = offsets.len() == nch
            && offsets
                .iter()
                .zip(&c3d.analog_offsets)
                .all(|(a, b)| a == b || (a + 65_536.0 == *b && !unsigned));
        if !same_offsets {
            let ints: Option<Vec<i16>> = c3d
                .analog_offsets
                .iter()
                .map(|&o| {
                    (o.fract() == 0.0 && (-32_768.0..=65_535.0).contains(&o)).then(|| {
                        if o > 32_767.0 {
                            (o as i64 - 65_536) as i16
                        } else {
                            o as i16
                        }
                    })
                })
                .collect();
            let g = params.group_mut("ANALOG");
            for k in 2.. {
                if g.remove(&format!("OFFSET{k}")).is_none() {
                    break;
                }
            }
            match ints {
                Some(v) if !unsigned || c3d.analog_offsets.iter().all(|&o| o >= 0.0) => {
                    g.set(Parameter::new("OFFSET", vec![nch], ParameterData::Int16(v)))
                }
                _ => {
                    let f: Vec<f32> = c3d.analog_offsets.iter().map(|&o| o as f32).collect();
                    g.set(Parameter::new("OFFSET", vec![nch], ParameterData::Float(f)))
                }
            }
        }
    }

    // EVENT: rewritten only when the events differ from what the parameters say.
    let header_events: Vec<Event> = c3d
        .header
        .events
        .iter()
        .map(|e| Event {
            context: String::new(),
            label: e.label.clone(),
            description: String::new(),
            time: f64::from(e.time),
            frame: crate::events::frame_of(f64::from(e.time), c3d.point_rate),
        })
        .collect();
    let from_group = group_events(&params, c3d.point_rate, &mut w);
    let implied = if from_group.is_empty() {
        header_events
    } else {
        from_group
    };
    let strip = |v: &[Event]| -> Vec<(String, String, String, f64)> {
        v.iter()
            .map(|e| {
                (
                    e.context.clone(),
                    e.label.clone(),
                    e.description.clone(),
                    e.time,
                )
            })
            .collect()
    };
    if strip(&implied) != strip(&c3d.events) {
        set_group_events(&mut params, &c3d.events);
    }

    // Parameter section, with DATA_START.
    params.set("POINT", u16_param("DATA_START", 0));
    let section = params_io::encode(&params)?;
    let data_block = 2 + section.len() / BLOCK;
    if data_block > 65_535 {
        return Err(bad(
            "parameters",
            "too large for the header's data block".into(),
        ));
    }
    params.set("POINT", u16_param("DATA_START", data_block));
    let section = params_io::encode(&params)?;

    let first = c3d.first_frame.clamp(1, 65_535) as u16;
    let last = (u64::from(first) + n as u64).saturating_sub(1).min(65_535) as u16;
    let header = Header {
        parameter_block: 2,
        n_points: np as u16,
        n_analog_words: (nch * spf) as u16,
        first_frame: first,
        last_frame: if n == 0 { 0 } else { last },
        max_gap: c3d.header.max_gap,
        scale: -scale_mag,
        data_block: data_block as u16,
        analog_per_frame: spf as u16,
        frame_rate: rate32,
        label_range_key: 0,
        label_range_block: 0,
        event_key: 12_345,
        event_count: c3d.header.events.len().min(18) as i16,
        events: c3d.header.events.iter().take(18).cloned().collect(),
    };

    let frame_bytes = (4 * np + nch * spf) * 4;
    let mut out = Vec::with_capacity(BLOCK + section.len() + n * frame_bytes + BLOCK);
    out.extend_from_slice(&header.to_intel());
    out.extend_from_slice(&section);
    debug_assert_eq!(out.len(), (data_block - 1) * BLOCK);
    let inv_res = 1.0 / (f64::from(scale_mag) * length);
    for i in 0..n {
        for (k, &f) in factors.iter().enumerate() {
            let j = i * np + k;
            let p = c3d.points[j];
            let r = c3d.residuals[j];
            if r.is_nan() || p.iter().any(|x| x.is_nan()) {
                for v in [0.0f32, 0.0, 0.0, -1.0] {
                    out.extend_from_slice(&v.to_le_bytes());
                }
            } else {
                for x in p {
                    out.extend_from_slice(&((x / f) as f32).to_le_bytes());
                }
                let res = (r * inv_res).round().clamp(0.0, 255.0) as i32;
                let word = (i32::from(c3d.cameras[j] & 0x7F) << 8) | res;
                out.extend_from_slice(&(word as f32).to_le_bytes());
            }
        }
        let row0 = i * spf * nch;
        for (j, v) in c3d.analogs[row0..row0 + spf * nch].iter().enumerate() {
            let c = j % nch;
            let off = c3d.analog_offsets[c];
            // Adding a zero offset would turn −0 into +0.
            let raw = if off == 0.0 {
                v / c3d.analog_scales[c]
            } else {
                v / c3d.analog_scales[c] + off
            };
            out.extend_from_slice(&(raw as f32).to_le_bytes());
        }
    }
    out.resize(out.len().div_ceil(BLOCK) * BLOCK, 0);
    Ok(out)
}

impl C3d {
    /// An empty trial: `n_frames` frames at `point_rate` Hz, no point, no analog channel,
    /// the minimal `POINT`, `ANALOG` and `TRIAL` groups. Add channels with
    /// [`C3d::add_point`] and [`C3d::set_analogs`].
    ///
    /// # Errors
    /// [`C3dError::InvalidInput`] when the rate is not finite and positive.
    pub fn new(point_rate: f64, n_frames: usize) -> Result<C3d> {
        if !(point_rate.is_finite() && point_rate > 0.0) {
            return Err(bad("point_rate", format!("{point_rate} Hz")));
        }
        let mut parameters = Parameters::default();
        parameters.set("POINT", u16_param("USED", 0));
        parameters.set("POINT", Parameter::floats("SCALE", &[-0.1]));
        parameters.set("POINT", Parameter::floats("RATE", &[point_rate as f32]));
        parameters.set("POINT", Parameter::string("UNITS", "mm"));
        parameters.set("ANALOG", u16_param("USED", 0));
        parameters.set("ANALOG", Parameter::floats("GEN_SCALE", &[1.0]));
        parameters.set("ANALOG", Parameter::string("FORMAT", "SIGNED"));
        Ok(C3d {
            processor: crate::Processor::Intel,
            storage: Storage::Float,
            header: Header {
                parameter_block: 2,
                n_points: 0,
                n_analog_words: 0,
                first_frame: 1,
                last_frame: 0,
                max_gap: 0,
                scale: -0.1,
                data_block: 0,
                analog_per_frame: 0,
                frame_rate: point_rate as f32,
                label_range_key: 0,
                label_range_block: 0,
                event_key: 12_345,
                event_count: 0,
                events: Vec::new(),
            },
            parameters,
            point_rate,
            first_frame: 1,
            n_frames,
            point_labels: Vec::new(),
            point_descriptions: Vec::new(),
            point_kinds: Vec::new(),
            point_units: Vec::new(),
            points: Vec::new(),
            residuals: Vec::new(),
            cameras: Vec::new(),
            analog_rate: 0.0,
            analog_samples_per_frame: 0,
            analog_labels: Vec::new(),
            analog_descriptions: Vec::new(),
            analog_units: Vec::new(),
            analog_format: AnalogFormat::Signed,
            analog_offsets: Vec::new(),
            analog_scales: Vec::new(),
            analogs: Vec::new(),
            events: Vec::new(),
            force_plates: Vec::new(),
            warnings: Vec::new(),
        })
    }

    /// Appends a point channel of `kind` (a marker, or a model output stored as a point, as
    /// lab software does: angles, forces, moments, powers): `values` in SI units (m, rad, N,
    /// N m, W; NaN where missing), one a frame. Its residual is 0 (NaN where missing) and
    /// its camera mask 0. The writer stores it in the unit the file uses for the kind
    /// (`POINT:ANGLE_UNITS` …, or mm, deg, N, Nmm, W) and lists it in `POINT:ANGLES`,
    /// `FORCES`, `MOMENTS` or `POWERS`. Returns the point's index.
    ///
    /// # Errors
    /// [`C3dError::InvalidInput`] when `values` does not have `n_frames` entries, or the
    /// label is empty or already taken.
    pub fn add_point(
        &mut self,
        label: &str,
        kind: PointKind,
        values: &[[f64; 3]],
    ) -> Result<usize> {
        Ok(self.add_points(&[(label, kind, values)])?[0])
    }

    /// Appends several point channels as [`C3d::add_point`] would one after the other
    /// (labels, kinds and values in SI units), rebuilding the interleaved points once rather
    /// than once a channel. Returns the points' indices.
    ///
    /// # Errors
    /// As [`C3d::add_point`], for the first channel at fault (nothing is added then); a
    /// label given twice is already used.
    pub fn add_points(
        &mut self,
        channels: &[(&str, PointKind, &[[f64; 3]])],
    ) -> Result<Vec<usize>> {
        for (k, &(label, _, values)) in channels.iter().enumerate() {
            if values.len() != self.n_frames {
                return Err(bad(
                    &format!("point {label}"),
                    format!("{} values for {} frames", values.len(), self.n_frames),
                ));
            }
            if label.trim().is_empty()
                || self.point_labels.iter().any(|l| l == label)
                || channels[..k].iter().any(|c| c.0 == label)
            {
                return Err(bad(
                    &format!("point {label:?}"),
                    "the label is empty or already used".into(),
                ));
            }
        }
        let np = self.point_labels.len();
        let added = channels.len();
        let n = self.n_frames;
        let mut points = Vec::with_capacity(n * (np + added));
        let mut residuals = Vec::with_capacity(n * (np + added));
        let mut cameras = Vec::with_capacity(n * (np + added));
        for i in 0..n {
            points.extend_from_slice(&self.points[i * np..(i + 1) * np]);
            residuals.extend_from_slice(&self.residuals[i * np..(i + 1) * np]);
            cameras.extend_from_slice(&self.cameras[i * np..(i + 1) * np]);
            for &(_, _, values) in channels {
                let v = &values[i];
                let missing = v.iter().any(|x| x.is_nan());
                points.push(if missing { [f64::NAN; 3] } else { *v });
                residuals.push(if missing { f64::NAN } else { 0.0 });
                cameras.push(0);
            }
        }
        self.points = points;
        self.residuals = residuals;
        self.cameras = cameras;
        for &(label, kind, _) in channels {
            let unit = self
                .parameters
                .get("POINT", kind.units_parameter())
                .and_then(|p| p.string_value())
                .and_then(|u| si_factor(kind, &u))
                .or_else(|| si_factor(kind, kind.default_file_unit()))
                .map(|(_, si)| si)
                .unwrap_or_default();
            self.point_labels.push(label.to_string());
            self.point_descriptions.push(String::new());
            self.point_kinds.push(kind);
            self.point_units.push(unit);
        }
        Ok((np..np + added).collect())
    }

    /// Replaces the analog channels: `samples_per_frame` samples a point frame, one label
    /// and unit a channel, `values` frame-major (`n_frames × samples_per_frame` rows of
    /// `labels.len()` values) in the channels' units. Offsets become 0 and scales 1.
    ///
    /// # Errors
    /// [`C3dError::InvalidInput`] when the sizes disagree.
    pub fn set_analogs(
        &mut self,
        samples_per_frame: usize,
        labels: &[String],
        units: &[String],
        values: Vec<f64>,
    ) -> Result<()> {
        let nch = labels.len();
        if units.len() != nch || values.len() != self.n_frames * samples_per_frame * nch {
            return Err(bad(
                "analogs",
                format!(
                    "{} labels, {} units, {} values for {} frames x {samples_per_frame} samples",
                    nch,
                    units.len(),
                    values.len(),
                    self.n_frames
                ),
            ));
        }
        if nch > 0 && samples_per_frame == 0 {
            return Err(bad("analogs", "0 samples a frame".into()));
        }
        self.analog_samples_per_frame = samples_per_frame;
        self.analog_rate = self.point_rate * samples_per_frame as f64;
        self.analog_labels = labels.to_vec();
        self.analog_units = units.to_vec();
        self.analog_descriptions = vec![String::new(); nch];
        self.analog_offsets = vec![0.0; nch];
        self.analog_scales = vec![1.0; nch];
        self.analogs = values;
        let g = self.parameters.group_mut("ANALOG");
        for name in ["SCALE", "OFFSET", "GEN_SCALE"] {
            g.remove(name);
        }
        g.set(Parameter::floats("GEN_SCALE", &[1.0]));
        g.set(Parameter::new(
            "SCALE",
            vec![nch],
            ParameterData::Float(vec![1.0; nch]),
        ));
        g.set(Parameter::new(
            "OFFSET",
            vec![nch],
            ParameterData::Int16(vec![0; nch]),
        ));
        Ok(())
    }
}
