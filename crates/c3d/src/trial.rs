//! The content of a C3D file as kid3d uses it: [`C3d`].

use crate::forceplate::ForcePlate;
use crate::header::Header;
use crate::parameter::{Parameter, Parameters};
use crate::processor::Processor;
use crate::units::PointKind;
use crate::warning::Warning;

/// How the point and analog data are stored (the sign of `POINT:SCALE`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Storage {
    /// 16-bit integers scaled by `POINT:SCALE` (positive).
    Int16,
    /// 32-bit floats (`POINT:SCALE` negative).
    Float,
}

/// Whether 16-bit analog samples are signed or unsigned (`ANALOG:FORMAT`); the offsets are
/// read the same way.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum AnalogFormat {
    /// `SIGNED` (the default).
    #[default]
    Signed,
    /// `UNSIGNED`.
    Unsigned,
}

/// An event: from the `EVENT` group (C3D user guide, "The EVENT group") or, without it,
/// from the header's event section.
#[derive(Clone, Debug, PartialEq)]
pub struct Event {
    /// Its context (`"Left"`, `"Right"`, `"General"` …; empty for header events).
    pub context: String,
    /// Its label (`"Foot Strike"` …).
    pub label: String,
    /// Its description (may be empty).
    pub description: String,
    /// Time from the start of the recording, in s (`EVENT:TIMES` is minutes and seconds:
    /// `60 m + s`).
    pub time: f64,
    /// The frame, numbered as the file numbers them (the first stored frame is
    /// [`C3d::first_frame`]): `round(time × point_rate) + 1`.
    pub frame: i64,
}

impl Event {
    /// The 0-based index of the event's frame in the stored frames (`frame − first_frame`),
    /// `None` when it falls outside them.
    pub fn index(&self, c3d: &C3d) -> Option<usize> {
        usize::try_from(self.frame - i64::from(c3d.first_frame))
            .ok()
            .filter(|&i| i < c3d.n_frames)
    }
}

/// Options of [`crate::read`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReadOptions {
    /// Remove each force platform's baseline, the mean of its channels over the frames
    /// `FORCE_PLATFORM:ZERO` names (default `true`).
    pub zero_baseline: bool,
    /// Vertical force (N, along the plate's normal) below which the centre of pressure and
    /// the free moment are NaN (default 10 N).
    pub contact_threshold: f64,
}

impl Default for ReadOptions {
    fn default() -> Self {
        ReadOptions {
            zero_baseline: true,
            contact_threshold: 10.0,
        }
    }
}

/// A C3D file's content: points in metres (NaN where missing), analog channels scaled to
/// their units, force platforms in the laboratory frame, events, every parameter, and the
/// warnings of the reader.
///
/// Layouts are frame-major: point `k` of frame `i` is `points[i * n_points + k]`, channel
/// `c` of analog sample `j` is `analogs[j * n_channels + c]`.
#[derive(Clone, Debug)]
pub struct C3d {
    /// The processor format the file was stored in.
    pub processor: Processor,
    /// How points and analogs were stored.
    pub storage: Storage,
    /// The header as stored.
    pub header: Header,
    /// Every group and parameter, as stored.
    pub parameters: Parameters,
    /// The 3D frame rate (Hz): `POINT:RATE`, else the header's.
    pub point_rate: f64,
    /// The first frame's number as the file stores it (header word 4, or
    /// `TRIAL:ACTUAL_START_FIELD` for long trials), 1-based.
    pub first_frame: u32,
    /// The number of frames read.
    pub n_frames: usize,
    /// Point labels, trimmed (`POINT:LABELS`, `LABELS2` …); empty strings where the file
    /// has none.
    pub point_labels: Vec<String>,
    /// Point descriptions (`POINT:DESCRIPTIONS` …), empty where absent.
    pub point_descriptions: Vec<String>,
    /// What each point holds (markers, or model outputs listed in `POINT:ANGLES` …).
    pub point_kinds: Vec<PointKind>,
    /// The SI unit of each point's values (`"m"`, `"rad"`, `"N m/kg"` …).
    pub point_units: Vec<String>,
    /// Points, frame-major (`n_frames × n_points`), in SI units (metres for markers); NaN
    /// where the point is missing: its fourth word is negative as a 16-bit integer (for
    /// float storage: the float is not in `0 ≤ w < 32768`, which makes 65535, the unsigned
    /// form of −1 some writers store, missing too).
    pub points: Vec<[f64; 3]>,
    /// Residuals (`n_frames × n_points`) in metres: the fourth word's low byte times
    /// `|POINT:SCALE|`; NaN where missing.
    pub residuals: Vec<f64>,
    /// Camera masks (`n_frames × n_points`): the fourth word's high byte (bit `c` set when
    /// camera `c + 1` saw the point); 0 where missing.
    pub cameras: Vec<u8>,
    /// The analog sampling rate (Hz): `point_rate × analog_samples_per_frame`.
    pub analog_rate: f64,
    /// Analog samples a point frame.
    pub analog_samples_per_frame: usize,
    /// Analog channel labels (`ANALOG:LABELS`, `LABELS2` …).
    pub analog_labels: Vec<String>,
    /// Analog channel descriptions.
    pub analog_descriptions: Vec<String>,
    /// Analog channel units (`ANALOG:UNITS`), as stored (`"V"`, `"N"`, `"Nmm"` …).
    pub analog_units: Vec<String>,
    /// 16-bit analog samples signed or unsigned (`ANALOG:FORMAT`).
    pub analog_format: AnalogFormat,
    /// Each channel's offset (`ANALOG:OFFSET`, read as the format says).
    pub analog_offsets: Vec<f64>,
    /// Each channel's scale, `ANALOG:SCALE × ANALOG:GEN_SCALE`.
    pub analog_scales: Vec<f64>,
    /// Analog values, frame-major (`n_frames × samples a frame` rows, `n_channels`
    /// columns): `(raw − OFFSET) × SCALE × GEN_SCALE` in the channels' units.
    pub analogs: Vec<f64>,
    /// Events, in file order.
    pub events: Vec<Event>,
    /// Force platforms, processed (see [`ForcePlate`]); plates that cannot be processed are
    /// left out with a warning.
    pub force_plates: Vec<ForcePlate>,
    /// What the reader found questionable.
    pub warnings: Vec<Warning>,
}

impl C3d {
    /// The number of points a frame.
    pub fn n_points(&self) -> usize {
        self.point_labels.len()
    }

    /// The number of analog channels.
    pub fn n_channels(&self) -> usize {
        self.analog_labels.len()
    }

    /// The number of analog samples (rows of [`C3d::analogs`]).
    pub fn n_analog_frames(&self) -> usize {
        self.n_frames * self.analog_samples_per_frame
    }

    /// The parameter `group:name` (case-insensitive), e.g.
    /// `c3d.parameter("PROCESSING", "Bodymass")`.
    pub fn parameter(&self, group: &str, name: &str) -> Option<&Parameter> {
        self.parameters.get(group, name)
    }

    /// Index of the point labelled `label`: an exact match first, then a match ignoring
    /// case and a subject prefix (`"Subject:LASI"` matches `"LASI"` and the other way
    /// round). `None` when absent or when the tolerant match is ambiguous.
    pub fn point_index(&self, label: &str) -> Option<usize> {
        if let Some(i) = self.point_labels.iter().position(|l| l == label) {
            return Some(i);
        }
        let bare = |s: &str| -> String {
            s.rsplit(':')
                .next()
                .unwrap_or(s)
                .trim()
                .to_ascii_uppercase()
        };
        let want = bare(label);
        let mut found = self
            .point_labels
            .iter()
            .enumerate()
            .filter(|(_, l)| bare(l) == want)
            .map(|(i, _)| i);
        let first = found.next()?;
        found.next().is_none().then_some(first)
    }

    /// The trajectory (`n_frames` positions, SI, NaN where missing) of the point labelled
    /// `label` (see [`C3d::point_index`]).
    pub fn point(&self, label: &str) -> Option<Vec<[f64; 3]>> {
        let k = self.point_index(label)?;
        let n = self.n_points();
        Some((0..self.n_frames).map(|i| self.points[i * n + k]).collect())
    }

    /// Index of the analog channel labelled `label` (exact, then ignoring case).
    pub fn analog_index(&self, label: &str) -> Option<usize> {
        self.analog_labels
            .iter()
            .position(|l| l == label)
            .or_else(|| {
                self.analog_labels
                    .iter()
                    .position(|l| l.eq_ignore_ascii_case(label))
            })
    }

    /// The samples of analog channel `c` (`n_analog_frames` values).
    pub fn analog(&self, c: usize) -> Option<Vec<f64>> {
        let n = self.n_channels();
        (c < n).then(|| self.analogs.iter().skip(c).step_by(n).copied().collect())
    }

    /// Whether point `k` is missing in frame `i`.
    pub fn is_missing(&self, i: usize, k: usize) -> bool {
        self.residuals[i * self.n_points() + k].is_nan()
    }
}
