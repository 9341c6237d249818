//! Re-encoding a file in another processor format and storage: what tests use to make the
//! DEC, MIPS and integer files the writer does not produce, from the Intel float files it
//! does.
//!
//! The input must be an Intel file with float storage (as [`crate::to_bytes`] writes); the
//! output has the same header, parameter section and data, every 16-bit word and float
//! re-encoded for `processor` (VAX F floats for DEC, big-endian for MIPS). For
//! [`Storage::Int16`] the point coordinates are divided by `|POINT:SCALE|` and rounded, the
//! fourth words and analog samples must be whole numbers, and the scale's sign flips.

use crate::error::{C3dError, Result};
use crate::processor::{Processor, to_vax_f};
use crate::read::BLOCK;
use crate::trial::Storage;

fn err(reason: String) -> C3dError {
    C3dError::InvalidInput {
        what: "file to transcode".into(),
        reason,
    }
}

fn put16(out: &mut Vec<u8>, p: Processor, v: i16) {
    match p {
        Processor::Mips => out.extend_from_slice(&v.to_be_bytes()),
        _ => out.extend_from_slice(&v.to_le_bytes()),
    }
}

fn put32(out: &mut Vec<u8>, p: Processor, v: f32) {
    match p {
        Processor::Intel => out.extend_from_slice(&v.to_le_bytes()),
        Processor::Mips => out.extend_from_slice(&v.to_be_bytes()),
        Processor::Dec => out.extend_from_slice(&to_vax_f(v)),
    }
}

fn get16(b: &[u8], o: usize) -> i16 {
    i16::from_le_bytes([b[o], b[o + 1]])
}

fn get32(b: &[u8], o: usize) -> f32 {
    f32::from_le_bytes([b[o], b[o + 1], b[o + 2], b[o + 3]])
}

/// Re-encodes an Intel float C3D file for `processor` with `storage` (see the module
/// documentation).
///
/// # Errors
/// [`C3dError::InvalidInput`] when the input is not an Intel float file of this crate's
/// layout, or a value does not fit 16-bit storage.
pub fn transcode(b: &[u8], processor: Processor, storage: Storage) -> Result<Vec<u8>> {
    if b.len() < 2 * BLOCK || b[1] != 0x50 {
        return Err(err("not a C3D file".into()));
    }
    let pstart = (usize::from(b[0]).max(1) - 1) * BLOCK;
    if b.get(pstart + 3) != Some(&Processor::Intel.code()) {
        return Err(err("not an Intel file".into()));
    }
    let scale = get32(b, 12);
    if scale >= 0.0 {
        return Err(err("not float storage".into()));
    }
    let int = storage == Storage::Int16;
    let p = processor;
    let mut out = Vec::with_capacity(b.len());

    // Header: words 1-6, 9-10, 148-151 integers (word 1 is two bytes), floats at words 7
    // and 11 and the event times; display flags and labels as they are.
    out.extend_from_slice(&b[0..2]);
    for w in 2..=6 {
        put16(&mut out, p, get16(b, 2 * (w - 1)));
    }
    put32(&mut out, p, if int { -scale } else { scale });
    for w in 9..=10 {
        put16(&mut out, p, get16(b, 2 * (w - 1)));
    }
    put32(&mut out, p, get32(b, 20));
    out.extend_from_slice(&b[24..294]);
    for w in 148..=152 {
        put16(&mut out, p, get16(b, 2 * (w - 1)));
    }
    for i in 0..18 {
        put32(&mut out, p, get32(b, 304 + 4 * i));
    }
    out.extend_from_slice(&b[376..BLOCK]);
    debug_assert_eq!(out.len(), BLOCK);
    out.extend_from_slice(&b[BLOCK..pstart]);

    // Parameter section.
    out.extend_from_slice(&b[pstart..pstart + 3]);
    out.push(p.code());
    let mut pos = pstart + 4;
    let n_points = usize::from(get16(b, 2) as u16);
    let data_block = usize::from(get16(b, 16) as u16);
    let data = (data_block.max(1) - 1) * BLOCK;
    let mut groups: Vec<(i8, String)> = Vec::new();
    loop {
        let nl = b[pos] as i8;
        if nl == 0 {
            out.extend_from_slice(&b[pos..pos + 2]);
            pos += 2;
            break;
        }
        let id = b[pos + 1] as i8;
        let n = usize::from(nl.unsigned_abs());
        let name = String::from_utf8_lossy(&b[pos + 2..pos + 2 + n]).to_string();
        out.extend_from_slice(&b[pos..pos + 2 + n]);
        let off_pos = pos + 2 + n;
        let offset = get16(b, off_pos);
        put16(&mut out, p, offset);
        let mut q = off_pos + 2;
        if id < 0 {
            groups.push((-id, name.clone()));
            let dl = usize::from(b[q]);
            out.extend_from_slice(&b[q..q + 1 + dl]);
            q += 1 + dl;
        } else {
            let group = groups
                .iter()
                .find(|(g, _)| *g == id)
                .map_or("", |(_, n)| n.as_str());
            let t = b[q] as i8;
            let nd = usize::from(b[q + 1]);
            out.extend_from_slice(&b[q..q + 2 + nd]);
            let count: usize = b[q + 2..q + 2 + nd]
                .iter()
                .map(|&d| usize::from(d))
                .product();
            q += 2 + nd;
            match t {
                2 => {
                    for k in 0..count {
                        put16(&mut out, p, get16(b, q + 2 * k));
                    }
                    q += 2 * count;
                }
                4 => {
                    let flip = int && group == "POINT" && name == "SCALE";
                    for k in 0..count {
                        let v = get32(b, q + 4 * k);
                        put32(&mut out, p, if flip { -v } else { v });
                    }
                    q += 4 * count;
                }
                _ => {
                    out.extend_from_slice(&b[q..q + count]);
                    q += count;
                }
            }
            let dl = usize::from(b[q]);
            out.extend_from_slice(&b[q..q + 1 + dl]);
            q += 1 + dl;
        }
        if offset == 0 {
            pos = q;
            break;
        }
        pos = off_pos + offset as usize;
        if q != pos {
            return Err(err(format!(
                "item {name} at {off_pos} is not laid out as the writer does"
            )));
        }
    }
    out.extend_from_slice(&b[pos..data]);
    debug_assert_eq!(out.len(), data);

    // Data: floats; for int16 storage the frames halve in size.
    let res_scale = scale.abs();
    let floats = (b.len() - data) / 4;
    let np4 = 4 * n_points;
    let analog_words = usize::from(get16(b, 4) as u16);
    let frame_words = np4 + analog_words;
    let n_frames = floats.checked_div(frame_words).unwrap_or(0);
    for f in 0..n_frames {
        for w in 0..frame_words {
            let v = get32(b, data + 4 * (f * frame_words + w));
            if !int {
                put32(&mut out, p, v);
                continue;
            }
            let x = if w < np4 && w % 4 != 3 {
                // A coordinate: scaled; missing points (fourth word < 0) are written as 0.
                let fourth = get32(b, data + 4 * (f * frame_words + w - w % 4 + 3));
                if fourth < 0.0 {
                    0.0
                } else {
                    (v / res_scale).round()
                }
            } else {
                v
            };
            if x.fract() != 0.0 || !(-32_768.0..=65_535.0).contains(&x) {
                return Err(err(format!(
                    "frame {f}, word {w}: {v} does not fit 16-bit storage"
                )));
            }
            let i = if x > 32_767.0 {
                (x as i32 - 65_536) as i16
            } else {
                x as i16
            };
            put16(&mut out, p, i);
        }
    }
    out.resize(out.len().div_ceil(BLOCK) * BLOCK, 0);
    Ok(out)
}
