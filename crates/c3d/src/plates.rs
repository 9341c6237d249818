//! Processing the `FORCE_PLATFORM` group into [`ForcePlate`]s (the formulas are in
//! [`crate::forceplate`]'s documentation).

use crate::error::Result;
use crate::forceplate::{ForcePlate, V3, add, cross, scale, sub, unit};
use crate::parameter::Parameter;
use crate::trial::{C3d, ReadOptions};
use crate::units::{PointKind, length_factor, si_factor};
use crate::warning::{WarningCode, Warnings};

fn skip(warn: &mut Warnings, i: usize, why: String) {
    warn.push(
        WarningCode::ForcePlate,
        format!(
            "force platform {} (0-based {i}): {why}; it is left out",
            i + 1
        ),
    );
}

/// The plates of `FORCE_PLATFORM` that can be processed.
pub(crate) fn force_plates(
    c3d: &C3d,
    options: &ReadOptions,
    file_len: usize,
    warn: &mut Warnings,
) -> Result<Vec<ForcePlate>> {
    let params = &c3d.parameters;
    let Some(g) = params.group("FORCE_PLATFORM") else {
        return Ok(Vec::new());
    };
    let used = g.get("USED").and_then(Parameter::i64).unwrap_or(0);
    if used <= 0 {
        return Ok(Vec::new());
    }
    let used = used as usize;
    let types = g.get("TYPE").and_then(Parameter::i64s).unwrap_or_default();
    let corners = g
        .get("CORNERS")
        .and_then(Parameter::f64s)
        .unwrap_or_default();
    let origins = g
        .get("ORIGIN")
        .and_then(Parameter::f64s)
        .unwrap_or_default();
    let channel_p = g.get("CHANNEL");
    let channels = channel_p.and_then(Parameter::i64s).unwrap_or_default();
    let rows = channel_p
        .and_then(|p| p.dimensions.first().copied())
        .filter(|&r| r > 0)
        .unwrap_or(6);
    let cal = g.get("CAL_MATRIX");
    let cal_values = cal.and_then(Parameter::f64s).unwrap_or_default();
    let zero = g.get("ZERO").and_then(Parameter::i64s).unwrap_or_default();
    let length = c3d
        .parameters
        .get("POINT", "UNITS")
        .and_then(|p| p.string_value())
        .and_then(|u| length_factor(&u))
        .unwrap_or(1e-3);
    let nch = c3d.n_channels();
    let spf = c3d.analog_samples_per_frame;
    let n_samples = c3d.n_analog_frames();

    // The ZERO range, in analog samples.
    let zero_range = if options.zero_baseline && zero.len() >= 2 && zero[0] > 0 && zero[1] > 0 {
        let (a, b) = (zero[0] as usize, zero[1] as usize);
        if a > b || a > c3d.n_frames {
            warn.push(
                WarningCode::ZeroBaseline,
                format!(
                    "FORCE_PLATFORM:ZERO is [{a}, {b}] but the trial has {} frames; no baseline is removed",
                    c3d.n_frames
                ),
            );
            None
        } else {
            Some([a, b.min(c3d.n_frames)])
        }
    } else {
        None
    };

    // Each plate's series take 96 bytes a sample; a damaged USED, CHANNEL and CORNERS could
    // make thousands of plates out of the same few channels. The plates processed are
    // bounded so that their series stay within 32 times the file's size (real files hold
    // a handful of plates whose series are about the size of the file).
    let per_plate = (n_samples * 96).max(1);
    let max_plates = (32 * file_len / per_plate).max(1);
    let mut plates = Vec::new();
    for i in 0..used {
        if plates.len() == max_plates {
            warn.push(
                WarningCode::ForcePlate,
                format!(
                    "FORCE_PLATFORM:USED is {used}; only the first {max_plates} plates processed fit 32 times the file's size; the others are left out"
                ),
            );
            break;
        }
        let Some(&t) = types.get(i) else {
            skip(warn, i, "FORCE_PLATFORM:TYPE has no value for it".into());
            continue;
        };
        let need = match t {
            1 | 2 | 4 => 6,
            3 => 8,
            _ => {
                skip(warn, i, format!("type {t} is not supported (types 1 to 4)"));
                continue;
            }
        };
        if rows < need || channels.len() < rows * (i + 1) {
            skip(
                warn,
                i,
                format!(
                    "FORCE_PLATFORM:CHANNEL has {rows} rows and {} values; type {t} needs {need} channels",
                    channels.len()
                ),
            );
            continue;
        }
        let chans = &channels[rows * i..rows * i + need];
        if let Some(bad) = chans.iter().find(|&&c| c < 1 || c as usize > nch) {
            skip(
                warn,
                i,
                format!("its channels {chans:?} include {bad}, outside the {nch} analog channels"),
            );
            continue;
        }
        let chans: Vec<usize> = chans.iter().map(|&c| c as usize - 1).collect();
        if corners.len() < 12 * (i + 1) {
            skip(
                warn,
                i,
                "FORCE_PLATFORM:CORNERS has no corners for it".into(),
            );
            continue;
        }
        let cs: Vec<V3> = (0..4)
            .map(|k| {
                let o = 12 * i + 3 * k;
                [
                    corners[o] * length,
                    corners[o + 1] * length,
                    corners[o + 2] * length,
                ]
            })
            .collect();
        let cs = [cs[0], cs[1], cs[2], cs[3]];
        let origin = if origins.len() >= 3 * (i + 1) {
            [
                origins[3 * i] * length,
                origins[3 * i + 1] * length,
                origins[3 * i + 2] * length,
            ]
        } else {
            skip(warn, i, "FORCE_PLATFORM:ORIGIN has no value for it".into());
            continue;
        };
        if cs.iter().flatten().chain(&origin).any(|x| !x.is_finite()) {
            skip(warn, i, "its corners or origin are not finite".into());
            continue;
        }
        let centre = scale(add(add(cs[0], cs[1]), add(cs[2], cs[3])), 0.25);
        let xdir = sub(add(cs[0], cs[3]), add(cs[1], cs[2]));
        let ydir = sub(add(cs[0], cs[1]), add(cs[2], cs[3]));
        let axes = match (unit(xdir), unit(ydir)) {
            (Some(x), Some(y)) => match unit(cross(x, y)) {
                Some(z) => [x, cross(z, x), z],
                None => {
                    skip(warn, i, "its corners are collinear".into());
                    continue;
                }
            },
            _ => {
                skip(warn, i, "its corners are degenerate (coincident)".into());
                continue;
            }
        };
        let cal_matrix = if t == 4 {
            let dims = cal.map(|p| p.dimensions.clone()).unwrap_or_default();
            if dims.len() < 2 || dims[0] != 6 || dims[1] != 6 || cal_values.len() < 36 * (i + 1) {
                skip(
                    warn,
                    i,
                    format!(
                        "type 4 needs FORCE_PLATFORM:CAL_MATRIX of 6 x 6 for it (dimensions {dims:?})"
                    ),
                );
                continue;
            }
            // Stored column-major (the first dimension fastest): element (r, c) at r + 6 c.
            let mut m = [[0.0; 6]; 6];
            for (r, row) in m.iter_mut().enumerate() {
                for (c, x) in row.iter_mut().enumerate() {
                    *x = cal_values[36 * i + r + 6 * c];
                }
            }
            Some(m)
        } else {
            None
        };

        // Moment units: the channels' ANALOG:UNITS if they name a moment unit, else N × the
        // point unit.
        let moment_factor = |c: usize| {
            c3d.analog_units
                .get(c)
                .and_then(|u| si_factor(PointKind::Moment, u))
                .map_or(length, |(f, _)| f)
        };

        // Baseline.
        let baseline: Vec<f64> = match zero_range {
            Some([a, b]) => chans
                .iter()
                .map(|&c| {
                    let (s, e) = ((a - 1) * spf, b * spf);
                    let sum: f64 = (s..e).map(|j| c3d.analogs[j * nch + c]).sum();
                    sum / (e - s).max(1) as f64
                })
                .collect(),
            None => vec![0.0; need],
        };
        let mut plate = ForcePlate {
            index: i,
            plate_type: t as u8,
            corners: cs,
            origin,
            centre,
            axes,
            channels: chans.clone(),
            cal_matrix,
            zero: zero_range,
            contact_threshold: options.contact_threshold,
            samples_per_frame: spf,
            force: Vec::with_capacity(n_samples),
            moment: Vec::with_capacity(n_samples),
            cop: Vec::with_capacity(n_samples),
            free_moment: Vec::with_capacity(n_samples),
        };
        let mfac: Vec<f64> = chans.iter().map(|&c| moment_factor(c)).collect();
        let (a, b) = (origin[0], origin[1]);
        // The surface centre from the measurement origin, plate frame. The guide's ORIGIN
        // points from the origin (below the surface, z down) up to the surface centre, so
        // its z is negative; a positive z is the older AMTI (and Vicon) convention of the
        // vector from the surface centre to the origin, read reversed.
        let reversed = origin[2] > 0.0 && t != 1;
        if reversed {
            warn.push(
                WarningCode::PlateOrigin,
                format!(
                    "force platform {} (0-based {i}): ORIGIN {:?} mm has a positive z; read as the vector from the surface centre to the origin (reversed)",
                    i + 1,
                    origin.map(|x| x / length)
                ),
            );
        }
        let o = match (t, reversed) {
            (3, false) => [0.0, 0.0, origin[2]],
            (3, true) => [0.0, 0.0, -origin[2]],
            (_, false) => origin,
            (_, true) => origin.map(|x| -x),
        };
        let thr = options.contact_threshold;
        let cm = plate.cal_matrix;
        let mut s = [0.0f64; 8];
        for row in c3d.analogs.chunks_exact(nch.max(1)).take(n_samples) {
            for (k, &c) in chans.iter().enumerate() {
                s[k] = row[c] - baseline[k];
            }
            // Force and moment about the surface centre, plate frame.
            let (f, mc) = match t {
                1 => {
                    let f = [s[0], s[1], s[2]];
                    let r = [s[3] * length, s[4] * length, 0.0];
                    (f, add(cross(r, f), [0.0, 0.0, s[5] * mfac[5]]))
                }
                2 => {
                    let f = [s[0], s[1], s[2]];
                    let m = [s[3] * mfac[3], s[4] * mfac[4], s[5] * mfac[5]];
                    (f, sub(m, cross(o, f)))
                }
                3 => {
                    let f = [s[0] + s[1], s[2] + s[3], s[4] + s[5] + s[6] + s[7]];
                    let m = [
                        b * (s[4] + s[5] - s[6] - s[7]),
                        a * (-s[4] + s[5] + s[6] - s[7]),
                        b * (s[1] - s[0]) + a * (s[2] - s[3]),
                    ];
                    (f, sub(m, cross(o, f)))
                }
                _ => {
                    let cm = cm.as_ref().expect("type 4 has a matrix");
                    let mut v = [0.0; 6];
                    for (out, row) in v.iter_mut().zip(cm) {
                        *out = row.iter().zip(&s[..6]).map(|(x, y)| x * y).sum();
                    }
                    let f = [v[0], v[1], v[2]];
                    let m = [v[3] * length, v[4] * length, v[5] * length];
                    (f, sub(m, cross(o, f)))
                }
            };
            plate.force.push(plate.to_lab(f));
            plate.moment.push(plate.to_lab(mc));
            // The centre of pressure from the plate-frame load directly (as `cop_of` does
            // from the laboratory one).
            if f[2].abs() >= thr {
                let x = -mc[1] / f[2];
                let y = mc[0] / f[2];
                let tz = mc[2] - (x * f[1] - y * f[0]);
                plate.cop.push(add(plate.centre, plate.to_lab([x, y, 0.0])));
                plate.free_moment.push(plate.to_lab([0.0, 0.0, tz]));
            } else {
                plate.cop.push([f64::NAN; 3]);
                plate.free_moment.push([f64::NAN; 3]);
            }
        }
        plates.push(plate);
    }
    Ok(plates)
}
