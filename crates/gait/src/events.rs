//! Gait events: foot strikes and foot offs of each side, from the file's `EVENT` group, from
//! the force-plate contacts of each foot, or from the markers (Zeni, Richards & Higginson
//! 2008, *Gait Posture* 27(4):710–714).
//!
//! Event positions are fractional, 0-based frame indices into the stored frames (a file
//! event at time `t` s, with the file's first frame numbered `f₀`, is at `t · rate + 1 − f₀`),
//! so that cycles can be normalised between the events' own times.

use std::fmt;

use nalgebra::Vector3;

use kid3d_c3d::C3d;
use kid3d_model::Side;

use crate::assign::FootWrench;

type V = Vector3<f64>;

/// What happens at an event.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum EventKind {
    /// Initial contact (foot strike, heel strike).
    FootStrike,
    /// Foot off (toe off).
    FootOff,
}

impl EventKind {
    /// `"Foot Strike"` or `"Foot Off"`, as Vicon names them.
    pub fn label(self) -> &'static str {
        match self {
            EventKind::FootStrike => "Foot Strike",
            EventKind::FootOff => "Foot Off",
        }
    }
}

/// Where an event comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum EventSource {
    /// The file's `EVENT` group (or header events).
    File,
    /// The start or end of a foot's load on the force plates.
    Plates,
    /// The markers (Zeni et al. 2008).
    Markers,
}

impl EventSource {
    /// `"file"`, `"plates"` or `"markers"`.
    pub fn name(self) -> &'static str {
        match self {
            EventSource::File => "file",
            EventSource::Plates => "plates",
            EventSource::Markers => "markers",
        }
    }
}

impl fmt::Display for EventSource {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A gait event.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GaitEvent {
    /// The side.
    pub side: Side,
    /// Foot strike or foot off.
    pub kind: EventKind,
    /// Fractional 0-based frame index into the stored frames.
    pub frame: f64,
    /// Where it comes from.
    pub source: EventSource,
}

/// Recognises a foot event from its context and label: the context names the side
/// (`Left`, `Right`, or `L`/`R`), the label the event (`Foot Strike`, `Heel Strike`,
/// `Initial Contact`, `FS`, `HS`, `IC`; `Foot Off`, `Toe Off`, `FO`, `TO`); without a
/// context a label may carry the side as its first letter (`RHS`, `LTO`, as header events
/// do).
pub fn parse_event(context: &str, label: &str) -> Option<(Side, EventKind)> {
    let side_of = |s: &str| -> Option<Side> {
        let s = s.trim().to_ascii_lowercase();
        match s.as_str() {
            "left" | "l" => Some(Side::Left),
            "right" | "r" => Some(Side::Right),
            _ => None,
        }
    };
    let kind_of = |s: &str| -> Option<EventKind> {
        let s = s.trim().to_ascii_lowercase();
        let compact: String = s.chars().filter(|c| c.is_ascii_alphanumeric()).collect();
        match compact.as_str() {
            "fs" | "hs" | "ic" | "footstrike" | "heelstrike" | "initialcontact" | "footcontact"
            | "heelcontact" => Some(EventKind::FootStrike),
            "fo" | "to" | "footoff" | "toeoff" => Some(EventKind::FootOff),
            _ => None,
        }
    };
    if let Some(side) = side_of(context) {
        return kind_of(label).map(|k| (side, k));
    }
    if context.trim().is_empty() || context.trim().eq_ignore_ascii_case("general") {
        let l = label.trim();
        let mut chars = l.chars();
        let first = chars.next()?;
        let side = side_of(&first.to_string())?;
        return kind_of(chars.as_str()).map(|k| (side, k));
    }
    None
}

/// The foot events of a C3D file, and what was left out: events outside the stored frames
/// (named with their time and frame) and events that are not foot events.
pub fn file_events(c3d: &C3d) -> (Vec<GaitEvent>, Vec<String>) {
    let mut out = Vec::new();
    let mut notes = Vec::new();
    let rate = c3d.point_rate;
    let n = c3d.n_frames;
    let last = i64::from(c3d.first_frame) + n as i64 - 1;
    for e in &c3d.events {
        let Some((side, kind)) = parse_event(&e.context, &e.label) else {
            notes.push(format!(
                "event {:?} {:?} at {:.3} s is not a foot strike or foot off; not used",
                e.context, e.label, e.time
            ));
            continue;
        };
        let frame = e.time * rate + 1.0 - f64::from(c3d.first_frame);
        if !(frame.is_finite() && frame >= 0.0 && frame <= (n as f64 - 1.0)) {
            notes.push(format!(
                "event {side} {} at {:.3} s (frame {}) lies outside the trial's frames {}..={last}; not used",
                kind.label(),
                e.time,
                e.frame,
                c3d.first_frame,
            ));
            continue;
        }
        out.push(GaitEvent {
            side,
            kind,
            frame,
            source: EventSource::File,
        });
    }
    out.sort_by(|a, b| a.frame.total_cmp(&b.frame));
    (out, notes)
}

/// Events from a foot's load on the plates: a foot strike where a run of loaded frames
/// begins, a foot off where it ends, for runs of at least `min_frames` frames. Ends that
/// touch the trial's ends, a flagged frame or a frame where load reached no foot
/// (`lost[i]`) are not events (the load may have started earlier, or on another foot).
pub fn plate_events(foot: &FootWrench, lost: &[bool], min_frames: usize) -> Vec<GaitEvent> {
    let n = foot.force.len();
    let loaded: Vec<bool> = (0..n).map(|i| foot.loaded(i)).collect();
    let bad = |i: usize| foot.flagged[i] || lost.get(i).copied().unwrap_or(false);
    let mut out = Vec::new();
    let mut i = 0;
    while i < n {
        if !loaded[i] {
            i += 1;
            continue;
        }
        let start = i;
        while i < n && loaded[i] {
            i += 1;
        }
        let end = i; // exclusive
        if end - start < min_frames {
            continue;
        }
        let clean_start = start > 0 && !bad(start - 1) && !bad(start);
        let clean_end = end < n && !bad(end) && !bad(end - 1);
        let ev = |kind, frame: usize| GaitEvent {
            side: foot.side,
            kind,
            frame: frame as f64,
            source: EventSource::Plates,
        };
        if clean_start {
            out.push(ev(EventKind::FootStrike, start));
        }
        if clean_end {
            out.push(ev(EventKind::FootOff, end));
        }
    }
    out
}

/// Local extrema of `x` that are the largest (`max`) or smallest value within `half`
/// frames on each side, strictly beyond both ends of the window, on runs of finite values.
fn extrema(x: &[f64], half: usize, max: bool) -> Vec<usize> {
    let n = x.len();
    let mut out = Vec::new();
    if half == 0 {
        return out;
    }
    for i in half..n.saturating_sub(half) {
        let w = &x[i - half..=i + half];
        if w.iter().any(|v| !v.is_finite()) {
            continue;
        }
        let better = |a: f64, b: f64| if max { a > b } else { a < b };
        let is_ext = w
            .iter()
            .enumerate()
            .all(|(k, &v)| k == half || better(x[i], v) || (v == x[i] && k > half));
        if is_ext {
            out.push(i);
        }
    }
    out
}

/// Gait events from the markers (Zeni et al. 2008): a foot strike where the heel is
/// farthest ahead of the pelvis along the direction of progression, a foot off where the
/// toe is farthest behind it. `heel`, `toe` and `pelvis` are positions over frames (any
/// pelvis-fixed point; NaN where missing), `progression` the direction of progression
/// (the ICS `X`). Extrema are taken within ±`window` s (default in the pipeline 0.25 s),
/// on the positions as given (low-pass them first).
pub fn zeni_events(
    side: Side,
    heel: &[V],
    toe: &[V],
    pelvis: &[V],
    progression: &V,
    rate: f64,
    window: f64,
) -> Vec<GaitEvent> {
    let along = |p: &[V]| -> Vec<f64> {
        p.iter()
            .zip(pelvis)
            .map(|(a, o)| (a - o).dot(progression))
            .collect()
    };
    let half = (window * rate).round().max(1.0) as usize;
    let mut out: Vec<GaitEvent> = extrema(&along(heel), half, true)
        .into_iter()
        .map(|i| (i, EventKind::FootStrike))
        .chain(
            extrema(&along(toe), half, false)
                .into_iter()
                .map(|i| (i, EventKind::FootOff)),
        )
        .map(|(i, kind)| GaitEvent {
            side,
            kind,
            frame: i as f64,
            source: EventSource::Markers,
        })
        .collect();
    out.sort_by(|a, b| a.frame.total_cmp(&b.frame));
    out
}

/// The events of `primary` (e.g. from the plates) completed by those of `fallback` (e.g.
/// from the markers) that are not within `tolerance` frames of a primary event of the same
/// side and kind.
pub fn merge_events(
    primary: &[GaitEvent],
    fallback: &[GaitEvent],
    tolerance: f64,
) -> Vec<GaitEvent> {
    let mut out: Vec<GaitEvent> = primary.to_vec();
    for e in fallback {
        let covered = primary.iter().any(|p| {
            p.side == e.side && p.kind == e.kind && (p.frame - e.frame).abs() <= tolerance
        });
        if !covered {
            out.push(*e);
        }
    }
    out.sort_by(|a, b| a.frame.total_cmp(&b.frame));
    out
}

/// The frames where a side's foot may be on the ground: from each foot strike to the next
/// foot off of that side, widened by `tolerance` frames on both ends; before the first
/// event and after the last, as the first event's or the last event's kind implies (before
/// a foot strike the foot swings, before a foot off it stands). `None` without events for
/// the side.
pub fn stance_mask(
    events: &[GaitEvent],
    side: Side,
    n: usize,
    tolerance: f64,
) -> Option<Vec<bool>> {
    let mut ev: Vec<&GaitEvent> = events.iter().filter(|e| e.side == side).collect();
    if ev.is_empty() {
        return None;
    }
    ev.sort_by(|a, b| a.frame.total_cmp(&b.frame));
    let mut mask = vec![false; n];
    let mut mark = |a: f64, b: f64| {
        let lo = (a - tolerance).floor().max(0.0) as usize;
        let hi = ((b + tolerance).ceil().max(0.0) as usize).min(n.saturating_sub(1));
        if lo <= hi && n > 0 {
            mask[lo..=hi].fill(true);
        }
    };
    // before the first event
    if ev[0].kind == EventKind::FootOff {
        mark(0.0, ev[0].frame);
    }
    for (k, e) in ev.iter().enumerate() {
        if e.kind != EventKind::FootStrike {
            continue;
        }
        let end = ev[k + 1..]
            .iter()
            .find(|x| x.kind == EventKind::FootOff)
            .map_or((n as f64 - 1.0).max(0.0), |x| x.frame);
        mark(e.frame, end);
    }
    Some(mask)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_and_contexts_of_several_vendors_are_recognised() {
        use EventKind::*;
        assert_eq!(
            parse_event("Left", "Foot Strike"),
            Some((Side::Left, FootStrike))
        );
        assert_eq!(
            parse_event("Right", "Foot Off"),
            Some((Side::Right, FootOff))
        );
        assert_eq!(parse_event("", "RHS"), Some((Side::Right, FootStrike)));
        assert_eq!(parse_event("", "LTO"), Some((Side::Left, FootOff)));
        assert_eq!(
            parse_event("right", "heel strike"),
            Some((Side::Right, FootStrike))
        );
        assert_eq!(parse_event("General", "Event"), None);
        assert_eq!(parse_event("Left", "Heel Off"), None);
        assert_eq!(parse_event("", "RIC"), Some((Side::Right, FootStrike)));
    }

    #[test]
    fn zeni_finds_the_extrema_of_a_sinusoidal_walk() {
        // heel and toe oscillate about the pelvis with a 1 s period at 100 Hz
        let n = 400;
        let pelvis: Vec<V> = (0..n)
            .map(|i| V::new(1.2 * i as f64 / 100.0, 0.9, 0.0))
            .collect();
        let wave = |phase: f64| -> Vec<V> {
            (0..n)
                .map(|i| {
                    let t = i as f64 / 100.0;
                    pelvis[i]
                        + V::new(
                            0.3 * (2.0 * std::f64::consts::PI * (t - phase)).cos(),
                            -0.9,
                            0.0,
                        )
                })
                .collect()
        };
        let (heel, toe) = (wave(0.5), wave(0.1)); // heel max at t = 0.5, 1.5 …; toe min at 0.6 …
        let ev = zeni_events(Side::Right, &heel, &toe, &pelvis, &V::x(), 100.0, 0.25);
        let fs: Vec<f64> = ev
            .iter()
            .filter(|e| e.kind == EventKind::FootStrike)
            .map(|e| e.frame)
            .collect();
        let fo: Vec<f64> = ev
            .iter()
            .filter(|e| e.kind == EventKind::FootOff)
            .map(|e| e.frame)
            .collect();
        assert_eq!(fs, vec![50.0, 150.0, 250.0, 350.0]);
        assert_eq!(fo, vec![60.0, 160.0, 260.0, 360.0]);
    }

    #[test]
    fn the_stance_mask_runs_from_strike_to_off() {
        let e = |kind, frame| GaitEvent {
            side: Side::Left,
            kind,
            frame,
            source: EventSource::File,
        };
        let ev = [
            e(EventKind::FootOff, 5.0),
            e(EventKind::FootStrike, 20.0),
            e(EventKind::FootOff, 40.0),
            e(EventKind::FootStrike, 60.0),
        ];
        let m = stance_mask(&ev, Side::Left, 80, 1.0).unwrap();
        let on: Vec<usize> = (0..80).filter(|&i| m[i]).collect();
        let expect: Vec<usize> = (0..=6).chain(19..=41).chain(59..80).collect();
        assert_eq!(on, expect);
        assert!(stance_mask(&ev, Side::Right, 80, 1.0).is_none());
    }
}
