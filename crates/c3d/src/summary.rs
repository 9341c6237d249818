//! A printable summary of a file's content (what `kid3d c3d info FILE` prints).

use std::fmt;

use crate::trial::C3d;

/// What a file holds, for people: rates, frames, labels and units, analog channels, force
/// platforms, events, subject parameters and the reader's warnings. Made by
/// [`C3d::summary`]; printed with `{}`.
pub struct Summary<'a> {
    c3d: &'a C3d,
}

impl C3d {
    /// The summary of this file (see [`Summary`]).
    pub fn summary(&self) -> Summary<'_> {
        Summary { c3d: self }
    }
}

fn list(f: &mut fmt::Formatter<'_>, items: &[String]) -> fmt::Result {
    let mut line = String::from("   ");
    for (i, s) in items.iter().enumerate() {
        let item = format!(" {}:{}", i, if s.is_empty() { "\"\"" } else { s });
        if line.len() + item.len() > 96 {
            writeln!(f, "{line}")?;
            line = String::from("   ");
        }
        line.push_str(&item);
    }
    if line.trim().is_empty() {
        Ok(())
    } else {
        writeln!(f, "{line}")
    }
}

impl fmt::Display for Summary<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let c = self.c3d;
        let storage = match c.storage {
            crate::Storage::Int16 => "int16",
            crate::Storage::Float => "float",
        };
        writeln!(
            f,
            "format: {} processor, {storage} data",
            c.processor.name()
        )?;
        let duration = c.n_frames as f64 / c.point_rate;
        writeln!(
            f,
            "points: {} at {} Hz, {} frames (first frame {}), {duration:.3} s",
            c.n_points(),
            c.point_rate,
            c.n_frames,
            c.first_frame
        )?;
        if c.n_points() > 0 {
            let units = c
                .parameter("POINT", "UNITS")
                .and_then(|p| p.string_value())
                .unwrap_or_else(|| "(none: mm assumed)".into());
            let missing = c.residuals.iter().filter(|r| r.is_nan()).count();
            writeln!(
                f,
                "  POINT:UNITS {units:?} (read in metres); {missing} of {} point samples missing",
                c.residuals.len()
            )?;
            let mut kinds: Vec<(&str, usize, &str)> = Vec::new();
            for (k, u) in c.point_kinds.iter().zip(&c.point_units) {
                match kinds.iter_mut().find(|(n, _, _)| *n == k.as_str()) {
                    Some(e) => e.1 += 1,
                    None => kinds.push((k.as_str(), 1, u)),
                }
            }
            let kinds: Vec<String> = kinds
                .iter()
                .map(|(n, count, u)| format!("{count} {n} ({u})"))
                .collect();
            writeln!(f, "  kinds: {}", kinds.join(", "))?;
            writeln!(f, "  labels:")?;
            list(f, &c.point_labels)?;
        }
        writeln!(
            f,
            "analogs: {} channels at {} Hz ({} samples a frame, {} samples)",
            c.n_channels(),
            c.analog_rate,
            c.analog_samples_per_frame,
            c.n_analog_frames()
        )?;
        if c.n_channels() > 0 {
            let labelled: Vec<String> = c
                .analog_labels
                .iter()
                .zip(&c.analog_units)
                .map(|(l, u)| {
                    if u.is_empty() {
                        l.clone()
                    } else {
                        format!("{l} [{u}]")
                    }
                })
                .collect();
            list(f, &labelled)?;
        }
        writeln!(f, "force platforms: {}", c.force_plates.len())?;
        for p in &c.force_plates {
            let ch: Vec<String> = p
                .channels
                .iter()
                .map(|&k| c.analog_labels[k].clone())
                .collect();
            writeln!(
                f,
                "  plate {} type {}: centre [{:.4}, {:.4}, {:.4}] m, channels {:?} ({})",
                p.index,
                p.plate_type,
                p.centre[0],
                p.centre[1],
                p.centre[2],
                p.channels,
                ch.join(", ")
            )?;
            let corners: Vec<String> = p
                .corners
                .iter()
                .map(|q| format!("[{:.4}, {:.4}, {:.4}]", q[0], q[1], q[2]))
                .collect();
            writeln!(f, "    corners (m): {}", corners.join(" "))?;
            let peak = p
                .force
                .iter()
                .map(|v| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt())
                .fold(0.0, f64::max);
            let zero = p
                .zero
                .map_or("none".to_string(), |z| format!("frames {}-{}", z[0], z[1]));
            writeln!(f, "    peak |force| {peak:.1} N; baseline {zero}")?;
        }
        writeln!(f, "events: {}", c.events.len())?;
        for e in &c.events {
            writeln!(
                f,
                "  {:>9.4} s  frame {:>6}  {} {}",
                e.time,
                e.frame,
                if e.context.is_empty() {
                    "-"
                } else {
                    &e.context
                },
                e.label
            )?;
        }
        for group in ["SUBJECTS", "PROCESSING"] {
            if let Some(g) = c.parameters.group(group) {
                writeln!(f, "{group}:")?;
                for p in &g.parameters {
                    let mut v = p.to_string();
                    if v.chars().count() > 80 {
                        // By characters: Latin-1 text is several bytes a character in UTF-8
                        // (a byte offset could split one, found by the fuzz target).
                        v = v.chars().take(77).collect::<String>() + "...";
                    }
                    writeln!(f, "  {} = {v}", p.name)?;
                }
            }
        }
        writeln!(f, "warnings: {}", c.warnings.len())?;
        for w in &c.warnings {
            writeln!(f, "  {w}")?;
        }
        Ok(())
    }
}
