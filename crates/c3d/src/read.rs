//! The reader: header, parameters, then the data section decoded in one pass.

use std::path::Path;

use crate::error::{C3dError, Result};
use crate::events::read_events;
use crate::header::Header;
use crate::parameter::Parameters;
use crate::params_io;
use crate::plates::force_plates;
use crate::processor::{Processor, vax_f};
use crate::trial::{AnalogFormat, C3d, ReadOptions, Storage};
use crate::units::{PointKind, si_factor};
use crate::warning::{WarningCode, Warnings};

/// Block size of C3D files.
pub(crate) const BLOCK: usize = 512;

/// Reads a C3D file with the default options (baseline removed, 10 N contact threshold).
///
/// # Errors
/// [`C3dError::Io`] when the file cannot be read (its `is_not_found()` tells a missing
/// file); otherwise [`C3dError::File`] wrapping what [`from_bytes`] reports.
pub fn read(path: impl AsRef<Path>) -> Result<C3d> {
    read_with(path, &ReadOptions::default())
}

/// Reads a C3D file with `options` (see [`read`]).
///
/// # Errors
/// As [`read`].
pub fn read_with(path: impl AsRef<Path>, options: &ReadOptions) -> Result<C3d> {
    let path = path.as_ref();
    let bytes = std::fs::read(path).map_err(|source| C3dError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    from_bytes(&bytes, options).map_err(|e| e.in_file(path))
}

/// How the data section is laid out.
#[derive(Clone, Copy, Debug)]
struct Layout {
    n_points: usize,
    n_channels: usize,
    spf: usize,
    frame_bytes: usize,
}

/// Decodes a whole C3D file held in memory.
///
/// The header and the parameters are read first; the data section's layout is taken from
/// the parameters (`POINT:USED`, `POINT:SCALE`, `POINT:RATE`, `ANALOG:USED` …), the header
/// standing in where one is missing or unusable, with a warning. Frames are counted from
/// `TRIAL:ACTUAL_START_FIELD`/`ACTUAL_END_FIELD`, `POINT:LONG_FRAMES` or `POINT:FRAMES` when
/// they say more than the header can (over 65,535 frames), else from the header; only the
/// complete frames the file holds are read.
///
/// # Errors
/// A typed [`C3dError`] naming the offset or the parameter: an empty or non-C3D input, a
/// truncated header or parameter section, an unknown processor, a malformed parameter
/// chain, a missing or invalid scale or rate, a data section holding no complete frame.
pub fn from_bytes(b: &[u8], options: &ReadOptions) -> Result<C3d> {
    let mut warn = Warnings::default();
    let len = b.len();
    if len == 0 {
        return Err(C3dError::Empty);
    }
    if len >= 2 && b[1] != 0x50 {
        return Err(C3dError::NotC3d { found: b[1] });
    }
    if len < BLOCK {
        return Err(truncated("the header block", 0, BLOCK, len));
    }
    let pblock = usize::from(b[0]);
    if pblock == 0 {
        return Err(C3dError::Header {
            field: "parameter start block (byte 0)",
            offset: 0,
            reason: "0 (blocks are numbered from 1)".into(),
        });
    }
    let pstart = (pblock - 1) * BLOCK;
    if pstart + 4 > len {
        return Err(truncated(
            "the parameter section header",
            pstart,
            pstart + 4,
            len,
        ));
    }
    let code = b[pstart + 3];
    let processor = Processor::from_code(code).ok_or(C3dError::UnknownProcessor {
        code,
        offset: pstart as u64 + 3,
    })?;
    let hb: &[u8; 512] = b[..BLOCK].try_into().expect("512 bytes");
    let header = Header::parse(hb, processor);
    if usize::try_from(header.event_count).map_or(true, |n| n > 18) {
        warn.push(
            WarningCode::Events,
            format!(
                "the header's event count (offset 300) is {}, not in 0..=18; header events ignored",
                header.event_count
            ),
        );
    }
    let hdata = usize::from(header.data_block).saturating_sub(1) * BLOCK;
    let limit = if hdata > pstart { hdata } else { len };
    let declared_end = pstart + usize::from(b[pstart + 2]).max(1) * BLOCK;
    let parameters = params_io::parse(b, pstart + 4, limit, declared_end, processor, &mut warn)?;
    let mut c3d = decode(b, processor, header, parameters, &mut warn)?;
    c3d.events = read_events(&c3d, &mut warn);
    c3d.force_plates = force_plates(&c3d, options, b.len(), &mut warn)?;
    c3d.warnings = warn.0;
    Ok(c3d)
}

fn truncated(what: &str, offset: usize, end: usize, len: usize) -> C3dError {
    C3dError::Truncated {
        what: what.to_string(),
        offset: offset as u64,
        end: end as u64,
        len: len as u64,
    }
}

fn invalid(group: &str, name: &str, reason: String) -> C3dError {
    C3dError::InvalidParameter {
        group: group.into(),
        name: name.into(),
        reason,
    }
}

/// A count parameter (`USED`): a non-negative integer.
fn count(params: &Parameters, group: &str, name: &str) -> Result<Option<usize>> {
    let Some(p) = params.get(group, name) else {
        return Ok(None);
    };
    let v = p.u16s().and_then(|v| v.first().copied()).ok_or_else(|| {
        invalid(
            group,
            name,
            format!("{p} is not a non-negative whole number"),
        )
    })?;
    Ok(Some(v as usize))
}

/// The frames the parameters declare for long trials, and the first frame they give.
struct FrameSources {
    header: Option<u64>,
    trial: Option<(u64, u64)>,
    long: Option<u64>,
    point: Option<u64>,
}

fn two_words(p: &crate::parameter::Parameter) -> Option<u64> {
    match &p.data {
        crate::parameter::ParameterData::Int16(v) if v.len() >= 2 => {
            Some(u64::from(v[0] as u16) | (u64::from(v[1] as u16) << 16))
        }
        crate::parameter::ParameterData::Int16(v) if v.len() == 1 => Some(u64::from(v[0] as u16)),
        _ => p.i64().and_then(|x| u64::try_from(x).ok()),
    }
}

fn frame_sources(h: &Header, params: &Parameters) -> FrameSources {
    // `last = first − 1` is an empty trial.
    let (first, last) = (u64::from(h.first_frame), u64::from(h.last_frame));
    let header = (last + 1 >= first && first > 0).then(|| last + 1 - first);
    let trial = match (
        params
            .get("TRIAL", "ACTUAL_START_FIELD")
            .and_then(two_words),
        params.get("TRIAL", "ACTUAL_END_FIELD").and_then(two_words),
    ) {
        (Some(s), Some(e)) if e >= s && s > 0 => Some((s, e - s + 1)),
        _ => None,
    };
    let long = params.get("POINT", "LONG_FRAMES").and_then(two_words);
    let point = params
        .get("POINT", "FRAMES")
        .and_then(|p| p.u16s())
        .and_then(|v| v.first().copied());
    FrameSources {
        header,
        trial,
        long,
        point,
    }
}

fn decode(
    b: &[u8],
    processor: Processor,
    header: Header,
    parameters: Parameters,
    warn: &mut Warnings,
) -> Result<C3d> {
    let len = b.len();
    let params = &parameters;

    // --- number of points
    let n_points = match count(params, "POINT", "USED")? {
        Some(n) => {
            if n != usize::from(header.n_points) {
                warn.push(
                    WarningCode::HeaderMismatch,
                    format!(
                        "POINT:USED is {n}, the header (word 2) says {}; POINT:USED is used",
                        header.n_points
                    ),
                );
            }
            n
        }
        None => {
            if params.group("POINT").is_some() {
                warn.push(
                    WarningCode::HeaderMismatch,
                    format!(
                        "no POINT:USED; the header's {} points are used",
                        header.n_points
                    ),
                );
            }
            usize::from(header.n_points)
        }
    };

    // --- frame rate
    let point_rate = match params.get("POINT", "RATE").and_then(|p| p.f64()) {
        Some(r) => {
            if (r - f64::from(header.frame_rate)).abs() > 1e-3 * r.abs().max(1.0) {
                warn.push(
                    WarningCode::Rate,
                    format!(
                        "POINT:RATE is {r} Hz, the header (words 11-12) says {} Hz; POINT:RATE is used",
                        header.frame_rate
                    ),
                );
            }
            r
        }
        None => {
            if params.group("POINT").is_some() {
                warn.push(
                    WarningCode::Rate,
                    format!(
                        "no POINT:RATE; the header's rate {} Hz is used",
                        header.frame_rate
                    ),
                );
            }
            f64::from(header.frame_rate)
        }
    };
    if !(point_rate.is_finite() && point_rate > 0.0) {
        return Err(invalid(
            "POINT",
            "RATE",
            format!(
                "the frame rate is {point_rate} Hz (the header's: {})",
                header.frame_rate
            ),
        ));
    }

    // --- analog channels and samples per frame
    let analog_rate_param = params.get("ANALOG", "RATE").and_then(|p| p.f64());
    let mut spf = usize::from(header.analog_per_frame);
    let n_channels = match count(params, "ANALOG", "USED")? {
        Some(n) => n,
        None if spf > 0 => usize::from(header.n_analog_words) / spf,
        None => 0,
    };
    if let Some(ar) = analog_rate_param
        && n_channels > 0
    {
        let ratio = ar / point_rate;
        // At most 65,535 samples a frame (the header's word); a larger ratio is no layout.
        if ratio.is_finite() && (0.5..65_535.5).contains(&ratio) {
            let r = ratio.round() as usize;
            if spf == 0 {
                spf = r;
            } else if r != spf || (ratio - ratio.round()).abs() > 1e-3 {
                warn.push(
                    WarningCode::Rate,
                    format!(
                        "ANALOG:RATE / POINT:RATE = {ar} / {point_rate} = {ratio}, the header says {spf} analog samples a frame; the header is used"
                    ),
                );
            }
        }
    }
    if n_channels > 0 && spf == 0 {
        return Err(invalid(
            "ANALOG",
            "RATE",
            format!(
                "{n_channels} analog channels but no samples a frame (header word 10 is 0, ANALOG:RATE {})",
                analog_rate_param.map_or("absent".to_string(), |r| format!("{r}"))
            ),
        ));
    }
    if n_channels * spf != usize::from(header.n_analog_words) {
        warn.push(
            WarningCode::HeaderMismatch,
            format!(
                "the header (word 3) says {} analog values a frame, the parameters {n_channels} channels x {spf} samples; the parameters are used",
                header.n_analog_words
            ),
        );
    }
    let analog_rate = point_rate * spf as f64;
    match analog_rate_param {
        Some(ar) if n_channels > 0 && (ar - analog_rate).abs() > 1e-6 * analog_rate => {
            warn.push(
                WarningCode::Rate,
                format!(
                    "ANALOG:RATE is {ar} Hz but {spf} samples a frame at {point_rate} Hz make {analog_rate} Hz; {analog_rate} Hz is used"
                ),
            )
        }
        None if n_channels > 0 => warn.push(
            WarningCode::Rate,
            format!(
                "no ANALOG:RATE; {spf} samples a frame at {point_rate} Hz give {analog_rate} Hz"
            ),
        ),
        _ => {}
    }

    // --- frames declared
    let fs = frame_sources(&header, params);
    let big = fs.trial.map(|t| t.1).or(fs.long).or(fs.point);
    let (declared, first_frame) = match (big, fs.header) {
        (Some(n), _) if n > 65_535 => {
            let first = fs.trial.map_or(u64::from(header.first_frame), |t| t.0);
            (n, first)
        }
        (_, Some(h)) => {
            if let Some(n) = big
                && n != h
            {
                warn.push(
                    WarningCode::FrameCount,
                    format!(
                        "the header gives {h} frames (frames {} to {}), the parameters {n} (POINT:FRAMES {:?}, TRIAL fields {:?}); the header is used",
                        header.first_frame,
                        header.last_frame,
                        fs.point,
                        fs.trial.map(|t| t.1)
                    ),
                );
            }
            (h, u64::from(header.first_frame))
        }
        (Some(n), None) => {
            warn.push(
                WarningCode::FrameCount,
                format!(
                    "the header's frames {} to {} are not a range; the parameters' {n} frames are used",
                    header.first_frame, header.last_frame
                ),
            );
            (n, fs.trial.map_or(u64::from(header.first_frame), |t| t.0))
        }
        (None, None) => {
            if header.first_frame == 0 && header.last_frame == 0 {
                (0, 1)
            } else {
                return Err(C3dError::Header {
                    field: "first and last frame (words 4-5)",
                    offset: 6,
                    reason: format!(
                        "frames {} to {} are not a range and no parameter gives the frame count",
                        header.first_frame, header.last_frame
                    ),
                });
            }
        }
    };

    // --- storage (scale sign), data start
    let hscale = f64::from(header.scale);
    let pscale = params.get("POINT", "SCALE").and_then(|p| p.f64());
    let data_offset = data_start(&header, params, len, warn)?;
    let word_of = |s: f64| if s < 0.0 { 4 } else { 2 };
    let frame_bytes_of = |word: usize| (4 * n_points + spf * n_channels) * word;
    let available = len.saturating_sub(data_offset) as u64;
    let scale = match pscale {
        Some(ps) if ps.is_nan() => return Err(invalid("POINT", "SCALE", "NaN".into())),
        Some(ps) if (ps < 0.0) != (hscale < 0.0) && hscale != 0.0 && !hscale.is_nan() => {
            // Which storage does the data section fit?
            let fits = |s: f64| {
                let fb = frame_bytes_of(word_of(s)) as u64;
                let need = declared.saturating_mul(fb);
                need <= available && available - need < fb.max(BLOCK as u64) * 2
            };
            let chosen = if fits(hscale) && !fits(ps) {
                hscale
            } else {
                ps
            };
            warn.push(
                WarningCode::HeaderMismatch,
                format!(
                    "POINT:SCALE is {ps}, the header's scale (words 7-8) is {hscale}: they disagree on the storage; {chosen} ({}) is used, as the data section's size says",
                    if chosen < 0.0 { "float" } else { "int16" }
                ),
            );
            chosen
        }
        Some(ps) => {
            if (ps - hscale).abs() > 1e-6 * ps.abs() {
                warn.push(
                    WarningCode::HeaderMismatch,
                    format!(
                        "POINT:SCALE is {ps}, the header's scale (words 7-8) {hscale}; POINT:SCALE is used"
                    ),
                );
            }
            ps
        }
        None => {
            if params.group("POINT").is_some() {
                warn.push(
                    WarningCode::HeaderMismatch,
                    format!("no POINT:SCALE; the header's scale {hscale} is used"),
                );
            }
            hscale
        }
    };
    if !(scale.is_finite() && scale != 0.0) {
        return Err(invalid(
            "POINT",
            "SCALE",
            format!("the point scale is {scale} (it must be finite and non-zero)"),
        ));
    }
    let storage = if scale < 0.0 {
        Storage::Float
    } else {
        Storage::Int16
    };
    let word = word_of(scale);
    let layout = Layout {
        n_points,
        n_channels,
        spf,
        frame_bytes: frame_bytes_of(word),
    };

    // --- frames held
    let n_frames = if layout.frame_bytes == 0 {
        declared
    } else {
        let held = available / layout.frame_bytes as u64;
        if declared > held {
            if held == 0 {
                return Err(C3dError::NoFrames {
                    offset: data_offset as u64,
                    claimed: declared,
                    frame_bytes: layout.frame_bytes as u64,
                    len: len as u64,
                });
            }
            warn.push(
                WarningCode::TruncatedData,
                format!(
                    "{declared} frames declared but the data section (offset {data_offset}) holds {held} complete frames of {} bytes; {held} are read",
                    layout.frame_bytes
                ),
            );
            held
        } else {
            let extra = available - declared * layout.frame_bytes as u64;
            if extra >= layout.frame_bytes as u64 && extra >= BLOCK as u64 {
                warn.push(
                    WarningCode::TrailingData,
                    format!(
                        "{extra} bytes after the {declared} declared frames (at least {} more frames); they are not read",
                        extra / layout.frame_bytes as u64
                    ),
                );
            }
            declared
        }
    };
    let n_frames = usize::try_from(n_frames).map_err(|_| C3dError::Header {
        field: "frame count",
        offset: 6,
        reason: format!("{n_frames} frames do not fit this machine's memory"),
    })?;
    let first_frame = u32::try_from(first_frame).unwrap_or(u32::MAX);

    // --- with no frame the data cannot confirm the counts: points and channels without a
    // label would cost memory the file does not justify, so they are left out.
    let (n_points, n_channels) = if n_frames == 0 {
        let cap = |n: usize, group: &str, what: &str, warn: &mut Warnings| {
            let l = params.string_list(group, "LABELS").len();
            if n > l {
                warn.push(
                    WarningCode::Labels,
                    format!("{n} {what} declared, no frame and {l} labels: {l} are kept"),
                );
                l
            } else {
                n
            }
        };
        (
            cap(n_points, "POINT", "points", warn),
            cap(n_channels, "ANALOG", "analog channels", warn),
        )
    } else {
        (n_points, n_channels)
    };
    let layout = Layout {
        n_points,
        n_channels,
        ..layout
    };

    // --- labels, kinds, units
    let point_labels = labels(params, "POINT", n_points, "points", warn);
    let mut point_descriptions = params.string_list("POINT", "DESCRIPTIONS");
    point_descriptions.resize(n_points, String::new());
    let (point_kinds, point_units, factors, length) = point_units(params, &point_labels, warn);

    let analog_labels = labels(params, "ANALOG", n_channels, "analog channels", warn);
    let mut analog_descriptions = params.string_list("ANALOG", "DESCRIPTIONS");
    analog_descriptions.resize(n_channels, String::new());
    let mut analog_units = params.string_list("ANALOG", "UNITS");
    analog_units.resize(n_channels, String::new());
    let (analog_format, mut analog_offsets, analog_scales) =
        analog_scaling(params, n_channels, warn)?;

    // --- data
    let data = &b[data_offset.min(len)..];
    if storage == Storage::Float && analog_format == AnalogFormat::Signed && n_channels > 0 {
        unsigned_offsets_for_unsigned_data(
            data,
            processor,
            &layout,
            n_frames,
            params,
            &mut analog_offsets,
            warn,
        );
    }
    let res_scale = scale.abs() as f32;
    let mut out = Decoded::new(n_frames, &layout);
    match (processor, storage) {
        (Processor::Intel, Storage::Float) => decode_float::<Intel>(
            data,
            &layout,
            &factors,
            length,
            res_scale,
            &analog_offsets,
            &analog_scales,
            &mut out,
        ),
        (Processor::Mips, Storage::Float) => decode_float::<Mips>(
            data,
            &layout,
            &factors,
            length,
            res_scale,
            &analog_offsets,
            &analog_scales,
            &mut out,
        ),
        (Processor::Dec, Storage::Float) => decode_float::<Dec>(
            data,
            &layout,
            &factors,
            length,
            res_scale,
            &analog_offsets,
            &analog_scales,
            &mut out,
        ),
        (Processor::Mips, Storage::Int16) => decode_int::<Mips>(
            data,
            &layout,
            &factors,
            length,
            scale as f32,
            analog_format,
            &analog_offsets,
            &analog_scales,
            &mut out,
        ),
        (_, Storage::Int16) => decode_int::<Intel>(
            data,
            &layout,
            &factors,
            length,
            scale as f32,
            analog_format,
            &analog_offsets,
            &analog_scales,
            &mut out,
        ),
    }

    Ok(C3d {
        processor,
        storage,
        header,
        point_rate,
        first_frame,
        n_frames,
        point_labels,
        point_descriptions,
        point_kinds,
        point_units,
        points: out.points,
        residuals: out.residuals,
        cameras: out.cameras,
        analog_rate,
        analog_samples_per_frame: spf,
        analog_labels,
        analog_descriptions,
        analog_units,
        analog_format,
        analog_offsets,
        analog_scales,
        analogs: out.analogs,
        events: Vec::new(),
        force_plates: Vec::new(),
        warnings: Vec::new(),
        parameters,
    })
}

/// The data section's byte offset: the header's block (word 9), else `POINT:DATA_START`.
fn data_start(h: &Header, params: &Parameters, len: usize, warn: &mut Warnings) -> Result<usize> {
    let pblock = usize::from(h.parameter_block);
    let hblock = usize::from(h.data_block);
    let pdata = params
        .get("POINT", "DATA_START")
        .and_then(|p| p.u16s())
        .and_then(|v| v.first().copied())
        .map(|v| v as usize);
    let valid = |blk: usize| blk > pblock && (blk - 1) * BLOCK <= len;
    let block = if valid(hblock) {
        if pdata.is_none() && params.group("POINT").is_some() {
            warn.push(
                WarningCode::HeaderMismatch,
                format!("no POINT:DATA_START; the header's data block {hblock} is used"),
            );
        }
        if let Some(pd) = pdata
            && pd != hblock
        {
            warn.push(
                WarningCode::HeaderMismatch,
                format!(
                    "POINT:DATA_START is {pd}, the header (word 9) says block {hblock}; the header is used"
                ),
            );
        }
        hblock
    } else if let Some(pd) = pdata.filter(|&pd| valid(pd)) {
        warn.push(
            WarningCode::HeaderMismatch,
            format!(
                "the header's data block (word 9) is {hblock}, not after the parameters; POINT:DATA_START {pd} is used"
            ),
        );
        pd
    } else {
        return Err(C3dError::Header {
            field: "data start block (word 9)",
            offset: 16,
            reason: format!(
                "block {hblock} (POINT:DATA_START {pdata:?}) is not after the parameter block {pblock} inside a file of {len} bytes"
            ),
        });
    };
    Ok((block - 1) * BLOCK)
}

/// `n` labels from `GROUP:LABELS`, `LABELS2` …; missing ones are empty strings.
fn labels(
    params: &Parameters,
    group: &str,
    n: usize,
    what: &str,
    warn: &mut Warnings,
) -> Vec<String> {
    let mut l = params.string_list(group, "LABELS");
    if l.len() < n {
        warn.push(
            WarningCode::Labels,
            format!(
                "{n} {what} but {}:LABELS holds {} labels; the others are empty",
                group,
                l.len()
            ),
        );
    }
    l.resize(n, String::new());
    let mut sorted: Vec<&String> = l.iter().filter(|s| !s.is_empty()).collect();
    sorted.sort();
    let mut dups: Vec<&str> = sorted
        .windows(2)
        .filter(|w| w[0] == w[1])
        .map(|w| w[0].as_str())
        .collect();
    dups.dedup();
    if !dups.is_empty() {
        warn.push(
            WarningCode::Labels,
            format!("{group}:LABELS repeats {dups:?}; lookups by label find the first"),
        );
    }
    l
}

/// Each point's kind, SI unit and factor, and the length factor of `POINT:UNITS`.
pub(crate) fn point_units(
    params: &Parameters,
    labels: &[String],
    warn: &mut Warnings,
) -> (Vec<PointKind>, Vec<String>, Vec<f64>, f64) {
    let mut table: Vec<(PointKind, f64, String)> = Vec::new();
    for kind in PointKind::ALL {
        let unit_p = kind.units_parameter();
        let stored = params.get("POINT", unit_p).and_then(|p| p.string_value());
        let entry = match stored.as_deref().map(|u| (u, si_factor(kind, u))) {
            Some((_, Some((f, si)))) => (kind, f, si),
            Some((u, None)) => {
                let (f, si) = si_factor(kind, kind.default_file_unit()).expect("default unit");
                if kind == PointKind::Marker || point_kind_used(params, kind, labels) {
                    warn.push(
                        WarningCode::UnknownUnits,
                        format!(
                            "POINT:{unit_p} is {u:?}, not a unit kid3d knows; {} is assumed",
                            kind.default_file_unit()
                        ),
                    );
                }
                (kind, f, si)
            }
            None => {
                let (f, si) = si_factor(kind, kind.default_file_unit()).expect("default unit");
                if kind == PointKind::Marker && !labels.is_empty() {
                    warn.push(
                        WarningCode::MissingUnits,
                        "no POINT:UNITS; millimetres are assumed",
                    );
                } else if kind != PointKind::Marker && point_kind_used(params, kind, labels) {
                    warn.push(
                        WarningCode::MissingUnits,
                        format!(
                            "no POINT:{unit_p}; {} is assumed for the {} points",
                            kind.default_file_unit(),
                            kind.as_str()
                        ),
                    );
                }
                (kind, f, si)
            }
        };
        table.push(entry);
    }
    let length = table[0].1;
    // Label → kind, from the lists (the first list naming a label wins): one pass over
    // each list, so that long label lists cost linear time.
    let mut kind_of: std::collections::HashMap<&str, PointKind> = std::collections::HashMap::new();
    let lists: Vec<(PointKind, Vec<String>)> = PointKind::ALL[1..]
        .iter()
        .map(|&k| {
            (
                k,
                params.string_list("POINT", k.list_parameter().expect("model output")),
            )
        })
        .collect();
    for (k, list) in &lists {
        for l in list {
            if !l.is_empty() {
                kind_of.entry(l.as_str()).or_insert(*k);
            }
        }
    }
    let mut kinds = Vec::with_capacity(labels.len());
    let mut units = Vec::with_capacity(labels.len());
    let mut factors = Vec::with_capacity(labels.len());
    for l in labels {
        let kind = kind_of
            .get(l.as_str())
            .copied()
            .unwrap_or(PointKind::Marker);
        let (_, f, si) = table
            .iter()
            .find(|(k, _, _)| *k == kind)
            .expect("every kind");
        kinds.push(kind);
        units.push(si.clone());
        factors.push(*f);
    }
    (kinds, units, factors, length)
}

fn point_kind_used(params: &Parameters, kind: PointKind, labels: &[String]) -> bool {
    let list: std::collections::HashSet<String> = params
        .string_list("POINT", kind.list_parameter().unwrap_or("LABELS"))
        .into_iter()
        .filter(|l| !l.is_empty())
        .collect();
    labels.iter().any(|l| list.contains(l))
}

/// `ANALOG:FORMAT`, the offsets read as it says and the scales `SCALE × GEN_SCALE`.
pub(crate) fn analog_scaling(
    params: &Parameters,
    n: usize,
    warn: &mut Warnings,
) -> Result<(AnalogFormat, Vec<f64>, Vec<f64>)> {
    if n == 0 {
        return Ok((AnalogFormat::Signed, Vec::new(), Vec::new()));
    }
    let format = match params
        .get("ANALOG", "FORMAT")
        .and_then(|p| p.string_value())
    {
        Some(f) if f.to_ascii_uppercase().starts_with("UNSIGNED") => AnalogFormat::Unsigned,
        Some(f) if f.is_empty() || f.to_ascii_uppercase().starts_with("SIGNED") => {
            AnalogFormat::Signed
        }
        Some(f) => {
            warn.push(
                WarningCode::Analog,
                format!("ANALOG:FORMAT is {f:?}; SIGNED is assumed"),
            );
            AnalogFormat::Signed
        }
        None => AnalogFormat::Signed,
    };
    let gscale = match params.get("ANALOG", "GEN_SCALE").and_then(|p| p.f64()) {
        Some(g) => g,
        None => {
            warn.push(WarningCode::Analog, "no ANALOG:GEN_SCALE; 1 is assumed");
            1.0
        }
    };
    if !(gscale.is_finite() && gscale != 0.0) {
        return Err(invalid(
            "ANALOG",
            "GEN_SCALE",
            format!("{gscale} (it must be finite and non-zero)"),
        ));
    }
    let mut scales = match params.number_list("ANALOG", "SCALE") {
        Some(s) => s,
        None => {
            warn.push(
                WarningCode::Analog,
                "no ANALOG:SCALE; 1 is assumed for every channel",
            );
            vec![1.0; n]
        }
    };
    if scales.len() < n {
        warn.push(
            WarningCode::Analog,
            format!(
                "ANALOG:SCALE has {} values for {n} channels; 1 is assumed for the others",
                scales.len()
            ),
        );
        scales.resize(n, 1.0);
    }
    scales.truncate(n);
    for (c, s) in scales.iter_mut().enumerate() {
        if !(s.is_finite() && *s != 0.0) {
            return Err(invalid(
                "ANALOG",
                "SCALE",
                format!(
                    "channel {} has scale {s} (it must be finite and non-zero)",
                    c + 1
                ),
            ));
        }
        *s *= gscale;
    }
    let raw_offsets = params.number_list("ANALOG", "OFFSET");
    let offset_is_float = matches!(
        params.get("ANALOG", "OFFSET").map(|p| &p.data),
        Some(crate::parameter::ParameterData::Float(_))
    );
    let mut offsets = match raw_offsets {
        Some(o) => o,
        None => {
            warn.push(
                WarningCode::Analog,
                "no ANALOG:OFFSET; 0 is assumed for every channel",
            );
            vec![0.0; n]
        }
    };
    if offsets.len() < n {
        warn.push(
            WarningCode::Analog,
            format!(
                "ANALOG:OFFSET has {} values for {n} channels; 0 is assumed for the others",
                offsets.len()
            ),
        );
        offsets.resize(n, 0.0);
    }
    offsets.truncate(n);
    if offsets.iter().any(|o| !o.is_finite()) {
        return Err(invalid("ANALOG", "OFFSET", "a non-finite offset".into()));
    }
    if format == AnalogFormat::Unsigned && !offset_is_float {
        for o in &mut offsets {
            if *o < 0.0 {
                *o += 65_536.0;
            }
        }
    }
    Ok((format, offsets, scales))
}

/// Float files marked SIGNED whose negative offsets only make sense read unsigned: every
/// raw sample of such a channel is ≥ 0 (unsigned ADC counts), so `raw − offset` with a
/// negative offset would double the counts. Those offsets are read unsigned, with a warning.
fn unsigned_offsets_for_unsigned_data(
    data: &[u8],
    p: Processor,
    l: &Layout,
    n_frames: usize,
    params: &Parameters,
    offsets: &mut [f64],
    warn: &mut Warnings,
) {
    let int_offsets = matches!(
        params.get("ANALOG", "OFFSET").map(|p| &p.data),
        Some(crate::parameter::ParameterData::Int16(_))
    );
    if !int_offsets || !offsets.iter().any(|&o| o < 0.0) || l.frame_bytes == 0 {
        return;
    }
    let nch = l.n_channels;
    let mut all_nonneg = vec![true; nch];
    let mut any = vec![false; nch];
    for frame in data.chunks_exact(l.frame_bytes).take(n_frames) {
        let an = &frame[l.n_points * 16..];
        for (j, w) in an.chunks_exact(4).enumerate() {
            let c = j % nch;
            if offsets[c] < 0.0 {
                let v = p.f32([w[0], w[1], w[2], w[3]]);
                any[c] = true;
                if v.is_nan() || v < 0.0 {
                    all_nonneg[c] = false;
                }
            }
        }
    }
    let mut changed = Vec::new();
    for c in 0..nch {
        if offsets[c] < 0.0 && any[c] && all_nonneg[c] && offsets[c] >= -32_768.0 {
            offsets[c] += 65_536.0;
            changed.push(c + 1);
        }
    }
    if !changed.is_empty() {
        warn.push(
            WarningCode::Analog,
            format!(
                "ANALOG:FORMAT is SIGNED but channels {changed:?} have negative offsets and only non-negative samples (unsigned counts); their offsets are read unsigned"
            ),
        );
    }
}

/// The decoded arrays.
struct Decoded {
    n_frames: usize,
    points: Vec<[f64; 3]>,
    residuals: Vec<f64>,
    cameras: Vec<u8>,
    analogs: Vec<f64>,
}

impl Decoded {
    fn new(n_frames: usize, l: &Layout) -> Decoded {
        let np = n_frames * l.n_points;
        // Filled by `extend` in one pass (each value written once, no zeroing first).
        Decoded {
            n_frames,
            points: Vec::with_capacity(np),
            residuals: Vec::with_capacity(np),
            cameras: Vec::with_capacity(np),
            analogs: Vec::with_capacity(n_frames * l.spf * l.n_channels),
        }
    }
}

/// Word decoders of the three processors, monomorphised into the decoding loops.
trait Words {
    fn i16(b: &[u8]) -> i16;
    fn f32(b: &[u8]) -> f32;
}

struct Intel;
struct Mips;
struct Dec;

impl Words for Intel {
    #[inline(always)]
    fn i16(b: &[u8]) -> i16 {
        i16::from_le_bytes([b[0], b[1]])
    }
    #[inline(always)]
    fn f32(b: &[u8]) -> f32 {
        f32::from_le_bytes([b[0], b[1], b[2], b[3]])
    }
}

impl Words for Mips {
    #[inline(always)]
    fn i16(b: &[u8]) -> i16 {
        i16::from_be_bytes([b[0], b[1]])
    }
    #[inline(always)]
    fn f32(b: &[u8]) -> f32 {
        f32::from_be_bytes([b[0], b[1], b[2], b[3]])
    }
}

impl Words for Dec {
    #[inline(always)]
    fn i16(b: &[u8]) -> i16 {
        i16::from_le_bytes([b[0], b[1]])
    }
    #[inline(always)]
    fn f32(b: &[u8]) -> f32 {
        vax_f([b[0], b[1], b[2], b[3]]) as f32
    }
}

/// The fourth word of a point: residual (file units, as a single) and camera mask, `None`
/// when negative (missing).
#[inline(always)]
fn fourth(word: i32, res_scale: f32) -> Option<(f32, u8)> {
    (word >= 0).then_some(((word & 0xFF) as f32 * res_scale, ((word >> 8) & 0x7F) as u8))
}

/// Whether a float fourth word is a valid 16-bit word: `0 ≤ w < 32768` (see
/// [`C3d::points`]); NaN is not.
#[inline(always)]
fn valid_float_word(fw: f32) -> bool {
    (0.0..32_768.0).contains(&fw)
}

#[allow(clippy::too_many_arguments)]
fn decode_float<W: Words>(
    data: &[u8],
    l: &Layout,
    factors: &[f64],
    length: f64,
    res_scale: f32,
    offsets: &[f64],
    scales: &[f64],
    out: &mut Decoded,
) {
    let np = l.n_points;
    let nch = l.n_channels;
    let pbytes = np * 16;
    let abytes = l.spf * nch * 4;
    if l.frame_bytes == 0 {
        return;
    }
    for frame in data.chunks_exact(l.frame_bytes).take(out.n_frames) {
        let pts = &frame[..pbytes];
        // Three passes over the frame's points (in the cache): each output written once.
        out.points
            .extend(pts.chunks_exact(16).zip(factors).map(|(w, &f)| {
                if valid_float_word(W::f32(&w[12..16])) {
                    [
                        f64::from(W::f32(&w[0..4])) * f,
                        f64::from(W::f32(&w[4..8])) * f,
                        f64::from(W::f32(&w[8..12])) * f,
                    ]
                } else {
                    [f64::NAN; 3]
                }
            }));
        out.residuals.extend(pts.chunks_exact(16).map(|w| {
            let fw = W::f32(&w[12..16]);
            if valid_float_word(fw) {
                f64::from((fw as i32 & 0xFF) as f32 * res_scale) * length
            } else {
                f64::NAN
            }
        }));
        out.cameras.extend(pts.chunks_exact(16).map(|w| {
            let fw = W::f32(&w[12..16]);
            if valid_float_word(fw) {
                ((fw as i32 >> 8) & 0x7F) as u8
            } else {
                0
            }
        }));
        if nch > 0 {
            for row in frame[pbytes..pbytes + abytes].chunks_exact(nch * 4) {
                out.analogs.extend(
                    row.chunks_exact(4)
                        .zip(offsets)
                        .zip(scales)
                        .map(|((w, off), k)| (f64::from(W::f32(w)) - off) * k),
                );
            }
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn decode_int<W: Words>(
    data: &[u8],
    l: &Layout,
    factors: &[f64],
    length: f64,
    scale: f32,
    format: AnalogFormat,
    offsets: &[f64],
    scales: &[f64],
    out: &mut Decoded,
) {
    let np = l.n_points;
    let nch = l.n_channels;
    let pbytes = np * 8;
    let abytes = l.spf * nch * 2;
    let res_scale = scale.abs();
    if l.frame_bytes == 0 {
        return;
    }
    for frame in data.chunks_exact(l.frame_bytes).take(out.n_frames) {
        let pts = &frame[..pbytes];
        // Scaled in single precision: the value in file units is a float, as a float file
        // would store it (so that the writer's float copy reads back bit for bit).
        out.points
            .extend(pts.chunks_exact(8).zip(factors).map(|(w, &f)| {
                if W::i16(&w[6..8]) >= 0 {
                    [
                        f64::from(f32::from(W::i16(&w[0..2])) * scale) * f,
                        f64::from(f32::from(W::i16(&w[2..4])) * scale) * f,
                        f64::from(f32::from(W::i16(&w[4..6])) * scale) * f,
                    ]
                } else {
                    [f64::NAN; 3]
                }
            }));
        out.residuals.extend(pts.chunks_exact(8).map(|w| {
            match fourth(i32::from(W::i16(&w[6..8])), res_scale) {
                Some((res, _)) => f64::from(res) * length,
                None => f64::NAN,
            }
        }));
        out.cameras.extend(
            pts.chunks_exact(8)
                .map(|w| fourth(i32::from(W::i16(&w[6..8])), res_scale).map_or(0, |(_, c)| c)),
        );
        if nch > 0 {
            for row in frame[pbytes..pbytes + abytes].chunks_exact(nch * 2) {
                let raw = row.chunks_exact(2).map(|w| match format {
                    AnalogFormat::Signed => f64::from(W::i16(w)),
                    AnalogFormat::Unsigned => f64::from(W::i16(w) as u16),
                });
                out.analogs.extend(
                    raw.zip(offsets)
                        .zip(scales)
                        .map(|((r, off), k)| (r - off) * k),
                );
            }
        }
    }
}
