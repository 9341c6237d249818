//! Events: the `EVENT` group (`USED`, `CONTEXTS`, `LABELS`, `DESCRIPTIONS`, `TIMES` as
//! minutes and seconds), else the header's event section (C3D user guide, "The EVENT
//! group", "Header events").

use crate::parameter::{Parameter, ParameterData, Parameters};
use crate::trial::{C3d, Event};
use crate::warning::{WarningCode, Warnings};

/// The events of a file: the `EVENT` group when it has any, else the header's.
pub(crate) fn read_events(c3d: &C3d, warn: &mut Warnings) -> Vec<Event> {
    let from_group = group_events(&c3d.parameters, c3d.point_rate, warn);
    if !from_group.is_empty() {
        return from_group;
    }
    c3d.header
        .events
        .iter()
        .map(|e| Event {
            context: String::new(),
            label: e.label.clone(),
            description: String::new(),
            time: f64::from(e.time),
            frame: frame_of(f64::from(e.time), c3d.point_rate),
        })
        .collect()
}

/// `round(time × rate) + 1`, saturating.
pub(crate) fn frame_of(time: f64, rate: f64) -> i64 {
    let f = (time * rate).round();
    if f.is_finite() {
        (f as i64).saturating_add(1)
    } else {
        i64::MIN
    }
}

/// The events the `EVENT` group describes.
pub(crate) fn group_events(params: &Parameters, rate: f64, warn: &mut Warnings) -> Vec<Event> {
    let Some(g) = params.group("EVENT") else {
        return Vec::new();
    };
    let Some(times) = g.get("TIMES").and_then(Parameter::f64s) else {
        if g.get("USED").and_then(Parameter::i64).unwrap_or(0) > 0 {
            warn.push(
                WarningCode::Events,
                "EVENT:USED is positive but EVENT:TIMES is missing or not numeric; no events",
            );
        }
        return Vec::new();
    };
    let pairs = times.len() / 2;
    let used = match g.get("USED").and_then(Parameter::i64) {
        Some(u) if u >= 0 => {
            let u = u as usize;
            if u > pairs {
                warn.push(
                    WarningCode::Events,
                    format!(
                        "EVENT:USED is {u} but EVENT:TIMES holds {pairs} times; {pairs} are read"
                    ),
                );
            }
            u.min(pairs)
        }
        _ => pairs,
    };
    if let Some(t) = g.get("TIMES")
        && t.dimensions.len() == 1
        && used > 0
    {
        warn.push(
            WarningCode::Events,
            format!(
                "EVENT:TIMES has dimensions {:?} instead of [2, {used}]; read as (minutes, seconds) pairs",
                t.dimensions
            ),
        );
    }
    let list = |name: &str| params.string_list("EVENT", name);
    let (labels, contexts, descriptions) = (list("LABELS"), list("CONTEXTS"), list("DESCRIPTIONS"));
    if labels.len() < used || contexts.len() < used {
        warn.push(
            WarningCode::Events,
            format!(
                "{used} events but {} labels and {} contexts; the others are empty",
                labels.len(),
                contexts.len()
            ),
        );
    }
    (0..used)
        .map(|i| {
            let time = 60.0 * times[2 * i] + times[2 * i + 1];
            Event {
                context: contexts.get(i).cloned().unwrap_or_default(),
                label: labels.get(i).cloned().unwrap_or_default(),
                description: descriptions.get(i).cloned().unwrap_or_default(),
                time,
                frame: frame_of(time, rate),
            }
        })
        .collect()
}

/// Writes `events` into the `EVENT` group (replacing `USED`, `CONTEXTS`, `LABELS`,
/// `DESCRIPTIONS`, `TIMES`, and keeping its other parameters).
pub(crate) fn set_group_events(params: &mut Parameters, events: &[Event]) {
    let n = events.len();
    let used = i16::try_from(n).unwrap_or(i16::MAX);
    let g = params.group_mut("EVENT");
    g.set(Parameter::new(
        "USED",
        vec![],
        ParameterData::Int16(vec![used]),
    ));
    let contexts: Vec<&str> = events.iter().map(|e| e.context.as_str()).collect();
    let labels: Vec<&str> = events.iter().map(|e| e.label.as_str()).collect();
    let descriptions: Vec<&str> = events.iter().map(|e| e.description.as_str()).collect();
    g.set(Parameter::strings("CONTEXTS", &contexts, 1));
    g.set(Parameter::strings("LABELS", &labels, 1));
    g.set(Parameter::strings("DESCRIPTIONS", &descriptions, 1));
    let mut times = Vec::with_capacity(2 * n);
    for e in events {
        let minutes = (e.time / 60.0).floor();
        // Whole minutes only when the seconds part stays exact in single precision.
        let (m, s) = if minutes > 0.0
            && f64::from((e.time - 60.0 * minutes) as f32) + 60.0 * minutes == e.time
        {
            (minutes, e.time - 60.0 * minutes)
        } else {
            (0.0, e.time)
        };
        times.push(m as f32);
        times.push(s as f32);
    }
    g.set(Parameter::new(
        "TIMES",
        vec![2, n],
        ParameterData::Float(times),
    ));
}
