//! Gait cycles: from one foot strike to the next of the same foot, with the foot off
//! between them that ends the stance phase.

use std::fmt;
use std::ops::Range;

use kid3d_model::Side;

use crate::events::{EventKind, EventSource, GaitEvent};

/// One gait cycle of one side (fractional 0-based frame indices).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cycle {
    /// The side.
    pub side: Side,
    /// The foot strike that starts it.
    pub start: f64,
    /// The foot off that ends its stance phase.
    pub foot_off: f64,
    /// The next foot strike of the same foot, which ends it.
    pub end: f64,
    /// Where the start and end events come from (the start's, when they differ).
    pub source: EventSource,
}

impl Cycle {
    /// The stance phase as a percentage of the cycle, `100 (foot_off − start)/(end − start)`.
    pub fn stance_percent(&self) -> f64 {
        100.0 * (self.foot_off - self.start) / (self.end - self.start)
    }

    /// The cycle's duration (s) at `rate` Hz.
    pub fn duration(&self, rate: f64) -> f64 {
        (self.end - self.start) / rate
    }

    /// The frames the cycle touches: `floor(start) .. ceil(end) + 1`.
    pub fn frames(&self) -> Range<usize> {
        self.start.floor().max(0.0) as usize..self.end.ceil().max(0.0) as usize + 1
    }
}

/// Why a stretch between two foot strikes is not a cycle, or a cycle is left out of the
/// results.
#[derive(Clone, Debug, PartialEq)]
pub enum LeftOutReason {
    /// No foot off between the two foot strikes.
    NoFootOff,
    /// Several foot offs between the two foot strikes (events out of order).
    SeveralFootOffs(usize),
    /// The two foot strikes are implausibly close or far apart.
    Duration {
        /// The duration (s).
        seconds: f64,
    },
    /// Frames of the cycle lack a segment (missing markers beyond what may be filled).
    MissingMarkers {
        /// The segment names and the frames (0-based, half-open), e.g. `"foot 120..131"`.
        detail: String,
    },
    /// The kinetics of the cycle are left out: frames of its stance phase are flagged (an
    /// ambiguous plate), have no foot load, or had load that reached no foot.
    Kinetics {
        /// What and where.
        detail: String,
    },
    /// The optimisation or inverse dynamics failed on frames of the cycle.
    Computation {
        /// The step's error.
        detail: String,
    },
}

impl fmt::Display for LeftOutReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LeftOutReason::NoFootOff => f.write_str("no foot off between the foot strikes"),
            LeftOutReason::SeveralFootOffs(k) => {
                write!(
                    f,
                    "{k} foot offs between the foot strikes (events out of order)"
                )
            }
            LeftOutReason::Duration { seconds } => {
                write!(f, "the foot strikes are {seconds:.3} s apart (implausible)")
            }
            LeftOutReason::MissingMarkers { detail } => write!(f, "missing markers: {detail}"),
            LeftOutReason::Kinetics { detail } => write!(f, "kinetics left out: {detail}"),
            LeftOutReason::Computation { detail } => write!(f, "{detail}"),
        }
    }
}

/// A stretch left out, and why.
#[derive(Clone, Debug, PartialEq)]
pub struct LeftOut {
    /// The side.
    pub side: Side,
    /// Its start (fractional frame).
    pub start: f64,
    /// Its end.
    pub end: f64,
    /// Why.
    pub reason: LeftOutReason,
}

impl fmt::Display for LeftOut {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} cycle at frames {:.1}..{:.1}: {}",
            self.side, self.start, self.end, self.reason
        )
    }
}

/// The cycles of `side` from `events`: each foot strike to the next one of the same side,
/// with exactly one foot off of that side between them and a duration within
/// `durations` (s) at `rate` Hz. The stretches that fail are returned with the reason.
///
/// ```
/// use kid3d_gait::cycles::cycles;
/// use kid3d_gait::events::{EventKind::*, EventSource, GaitEvent};
/// use kid3d_model::Side;
/// let e = |kind, frame| GaitEvent { side: Side::Right, kind, frame, source: EventSource::File };
/// let ev = [e(FootStrike, 10.0), e(FootOff, 76.0), e(FootStrike, 120.0), e(FootStrike, 230.0)];
/// let (c, left_out) = cycles(&ev, Side::Right, 100.0, (0.4, 3.0));
/// assert_eq!(c.len(), 1);
/// assert_eq!((c[0].start, c[0].foot_off, c[0].end), (10.0, 76.0, 120.0));
/// assert_eq!(c[0].stance_percent(), 60.0);
/// assert_eq!(left_out.len(), 1); // 120 → 230 has no foot off
/// ```
pub fn cycles(
    events: &[GaitEvent],
    side: Side,
    rate: f64,
    durations: (f64, f64),
) -> (Vec<Cycle>, Vec<LeftOut>) {
    let mut ev: Vec<&GaitEvent> = events.iter().filter(|e| e.side == side).collect();
    ev.sort_by(|a, b| a.frame.total_cmp(&b.frame));
    let strikes: Vec<usize> = (0..ev.len())
        .filter(|&k| ev[k].kind == EventKind::FootStrike)
        .collect();
    let mut out = Vec::new();
    let mut left_out = Vec::new();
    for w in strikes.windows(2) {
        let (a, b) = (ev[w[0]], ev[w[1]]);
        let offs: Vec<&&GaitEvent> = ev[w[0] + 1..w[1]]
            .iter()
            .filter(|e| e.kind == EventKind::FootOff)
            .collect();
        let seconds = (b.frame - a.frame) / rate;
        let reason = if !(durations.0..=durations.1).contains(&seconds) {
            Some(LeftOutReason::Duration { seconds })
        } else if offs.is_empty() {
            Some(LeftOutReason::NoFootOff)
        } else if offs.len() > 1 {
            Some(LeftOutReason::SeveralFootOffs(offs.len()))
        } else {
            None
        };
        match reason {
            Some(reason) => left_out.push(LeftOut {
                side,
                start: a.frame,
                end: b.frame,
                reason,
            }),
            None => out.push(Cycle {
                side,
                start: a.frame,
                foot_off: offs[0].frame,
                end: b.frame,
                source: a.source,
            }),
        }
    }
    (out, left_out)
}
