//! The batch's tables, as columns: the per-trial report ([`TrialTable`]), the long table of
//! normalised cycles ([`CycleTable`]), per-cycle scalars ([`ScalarTable`]) and per-curve
//! peaks ([`PeakTable`]). Text columns that repeat (subject, joint …) are [`Categorical`]:
//! each distinct value stored once, a 32-bit code per row (as Arrow's dictionary arrays and
//! pandas' categoricals hold them).
//!
//! The schema (column, type, unit) is [`TrialTable::COLUMNS`], [`CycleTable::COLUMNS`],
//! [`ScalarTable::COLUMNS`] and [`PeakTable::COLUMNS`]; the crate docs print it.

use std::collections::HashMap;
use std::fmt;
use std::ops::Range;

use crate::job::{FailureKind, TrialRows};

/// A text column of few distinct values: the values (levels) once each, a code per row.
#[derive(Clone, Debug, Default)]
pub struct Categorical {
    levels: Vec<String>,
    lookup: HashMap<String, u32>,
    codes: Vec<u32>,
}

impl Categorical {
    /// An empty column.
    pub fn new() -> Self {
        Self::default()
    }

    fn code(&mut self, value: &str) -> u32 {
        if let Some(&c) = self.lookup.get(value) {
            return c;
        }
        let c = u32::try_from(self.levels.len()).expect("fewer than 2^32 distinct values");
        self.levels.push(value.to_string());
        self.lookup.insert(value.to_string(), c);
        c
    }

    /// Appends `value`.
    pub fn push(&mut self, value: &str) {
        let c = self.code(value);
        self.codes.push(c);
    }

    /// Appends `value` `n` times.
    pub fn push_n(&mut self, value: &str, n: usize) {
        let c = self.code(value);
        self.codes.resize(self.codes.len() + n, c);
    }

    /// The value of row `i`.
    ///
    /// # Panics
    /// If `i` is out of range.
    pub fn get(&self, i: usize) -> &str {
        &self.levels[self.codes[i] as usize]
    }

    /// The distinct values, in order of first appearance.
    pub fn levels(&self) -> &[String] {
        &self.levels
    }

    /// Each row's index into [`Categorical::levels`].
    pub fn codes(&self) -> &[u32] {
        &self.codes
    }

    /// Rows.
    pub fn len(&self) -> usize {
        self.codes.len()
    }

    /// Whether it has no row.
    pub fn is_empty(&self) -> bool {
        self.codes.is_empty()
    }

    /// The values, row by row.
    pub fn iter(&self) -> impl Iterator<Item = &str> + '_ {
        self.codes.iter().map(|&c| self.levels[c as usize].as_str())
    }
}

impl PartialEq for Categorical {
    /// Equal when the values are, row by row (whatever the codes).
    fn eq(&self, other: &Self) -> bool {
        self.len() == other.len() && self.iter().eq(other.iter())
    }
}

impl<S: AsRef<str>> FromIterator<S> for Categorical {
    fn from_iter<I: IntoIterator<Item = S>>(iter: I) -> Self {
        let mut c = Categorical::new();
        for v in iter {
            c.push(v.as_ref());
        }
        c
    }
}

/// The type of a column, as the writers store it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ColumnType {
    /// UTF-8 text.
    Text,
    /// UTF-8 text, dictionary-encoded (pandas: `category`).
    Category,
    /// Unsigned 32-bit integer.
    U32,
    /// Unsigned 64-bit integer.
    U64,
    /// 64-bit float.
    F64,
    /// Boolean.
    Bool,
}

/// A column of a table's schema.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Column {
    /// Its name.
    pub name: &'static str,
    /// Its type.
    pub ty: ColumnType,
    /// Whether it may be null (empty in CSV).
    pub nullable: bool,
    /// Its unit, or what it holds.
    pub doc: &'static str,
}

const fn col(name: &'static str, ty: ColumnType, nullable: bool, doc: &'static str) -> Column {
    Column {
        name,
        ty,
        nullable,
        doc,
    }
}

/// What happened to a file of the batch.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Status {
    /// Processed now; its rows are in the tables.
    Ok,
    /// Failed as a whole (see the error columns); no rows.
    Failed,
    /// Done by a previous run with the same content, static and config: its rows are carried
    /// over from that run's tables.
    Skipped,
    /// A static trial, used for the motion trials of its session and not processed itself.
    Static,
}

impl Status {
    /// `"ok"`, `"failed"`, `"skipped"`, `"static"`.
    pub fn name(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Failed => "failed",
            Status::Skipped => "skipped",
            Status::Static => "static",
        }
    }

    /// The status of a name given by [`Status::name`].
    pub fn from_name(name: &str) -> Option<Status> {
        [Status::Ok, Status::Failed, Status::Skipped, Status::Static]
            .into_iter()
            .find(|s| s.name() == name)
    }
}

impl fmt::Display for Status {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// One row of the report: one file of the batch.
#[derive(Clone, Debug, PartialEq)]
pub struct TrialReport {
    /// The file, as found.
    pub path: String,
    /// Subject.
    pub subject: String,
    /// Session.
    pub session: String,
    /// Trial.
    pub trial: String,
    /// Whether it is a static trial.
    pub is_static: bool,
    /// The static trial used (motion trials).
    pub static_path: Option<String>,
    /// The content hash of the file (XXH3-128, 32 hexadecimal digits); empty when the file
    /// cannot be read.
    pub hash: String,
    /// The static trial's content hash.
    pub static_hash: Option<String>,
    /// The job's config ([`crate::TrialJob::config`]).
    pub config: String,
    /// What happened.
    pub status: Status,
    /// The kind of failure.
    pub error_kind: Option<FailureKind>,
    /// The error's text.
    pub error: Option<String>,
    /// Frames of the trial, where known.
    pub frames: Option<u64>,
    /// Cycles kept (rows of the scalar table).
    pub cycles_kept: u32,
    /// Cycles, stretches or kinetics left out.
    pub left_out: u32,
    /// What was left out and why (`"right cycle 2: …; left: …"`).
    pub left_out_reasons: String,
    /// Notes, `"; "`-separated.
    pub notes: String,
    /// Wall-clock time of the job on the trial (s); 0 when it did not run.
    pub seconds: f64,
}

/// The report table: one row per file (motion and static trials), in the plan's order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TrialTable {
    /// See [`TrialReport::path`].
    pub path: Vec<String>,
    /// See [`TrialReport::subject`].
    pub subject: Vec<String>,
    /// See [`TrialReport::session`].
    pub session: Vec<String>,
    /// See [`TrialReport::trial`].
    pub trial: Vec<String>,
    /// See [`TrialReport::is_static`].
    pub is_static: Vec<bool>,
    /// See [`TrialReport::static_path`].
    pub static_path: Vec<Option<String>>,
    /// See [`TrialReport::hash`].
    pub hash: Vec<String>,
    /// See [`TrialReport::static_hash`].
    pub static_hash: Vec<Option<String>>,
    /// See [`TrialReport::config`].
    pub config: Vec<String>,
    /// See [`TrialReport::status`].
    pub status: Vec<Status>,
    /// See [`TrialReport::error_kind`].
    pub error_kind: Vec<Option<FailureKind>>,
    /// See [`TrialReport::error`].
    pub error: Vec<Option<String>>,
    /// See [`TrialReport::frames`].
    pub frames: Vec<Option<u64>>,
    /// See [`TrialReport::cycles_kept`].
    pub cycles_kept: Vec<u32>,
    /// See [`TrialReport::left_out`].
    pub left_out: Vec<u32>,
    /// See [`TrialReport::left_out_reasons`].
    pub left_out_reasons: Vec<String>,
    /// See [`TrialReport::notes`].
    pub notes: Vec<String>,
    /// See [`TrialReport::seconds`].
    pub seconds: Vec<f64>,
}

impl TrialTable {
    /// The schema.
    pub const COLUMNS: [Column; 18] = [
        col("path", ColumnType::Text, false, "the C3D file"),
        col("subject", ColumnType::Text, false, "subject"),
        col("session", ColumnType::Text, false, "session"),
        col(
            "trial",
            ColumnType::Text,
            false,
            "trial (file name without extension)",
        ),
        col("is_static", ColumnType::Bool, false, "a static trial"),
        col(
            "static_path",
            ColumnType::Text,
            true,
            "the static trial used",
        ),
        col(
            "hash",
            ColumnType::Text,
            false,
            "XXH3-128 of the file's bytes (hex)",
        ),
        col(
            "static_hash",
            ColumnType::Text,
            true,
            "XXH3-128 of the static trial",
        ),
        col("config", ColumnType::Text, false, "the job's settings"),
        col(
            "status",
            ColumnType::Text,
            false,
            "ok, failed, skipped, static",
        ),
        col(
            "error_kind",
            ColumnType::Text,
            true,
            "read, static, markers, plates, events, computation, invalid result, panic, other",
        ),
        col("error", ColumnType::Text, true, "the error's text"),
        col("frames", ColumnType::U64, true, "frames of the trial"),
        col(
            "cycles_kept",
            ColumnType::U32,
            false,
            "cycles in the tables",
        ),
        col(
            "left_out",
            ColumnType::U32,
            false,
            "cycles, stretches or kinetics left out",
        ),
        col(
            "left_out_reasons",
            ColumnType::Text,
            false,
            "what was left out and why",
        ),
        col("notes", ColumnType::Text, false, "notes, '; '-separated"),
        col(
            "seconds",
            ColumnType::F64,
            false,
            "time of the job on the trial (s)",
        ),
    ];

    /// Rows.
    pub fn len(&self) -> usize {
        self.path.len()
    }

    /// Whether it has no row.
    pub fn is_empty(&self) -> bool {
        self.path.is_empty()
    }

    /// Appends a row.
    pub fn push(&mut self, r: TrialReport) {
        self.path.push(r.path);
        self.subject.push(r.subject);
        self.session.push(r.session);
        self.trial.push(r.trial);
        self.is_static.push(r.is_static);
        self.static_path.push(r.static_path);
        self.hash.push(r.hash);
        self.static_hash.push(r.static_hash);
        self.config.push(r.config);
        self.status.push(r.status);
        self.error_kind.push(r.error_kind);
        self.error.push(r.error);
        self.frames.push(r.frames);
        self.cycles_kept.push(r.cycles_kept);
        self.left_out.push(r.left_out);
        self.left_out_reasons.push(r.left_out_reasons);
        self.notes.push(r.notes);
        self.seconds.push(r.seconds);
    }

    /// Row `i`.
    ///
    /// # Panics
    /// If `i` is out of range.
    pub fn row(&self, i: usize) -> TrialReport {
        TrialReport {
            path: self.path[i].clone(),
            subject: self.subject[i].clone(),
            session: self.session[i].clone(),
            trial: self.trial[i].clone(),
            is_static: self.is_static[i],
            static_path: self.static_path[i].clone(),
            hash: self.hash[i].clone(),
            static_hash: self.static_hash[i].clone(),
            config: self.config[i].clone(),
            status: self.status[i],
            error_kind: self.error_kind[i],
            error: self.error[i].clone(),
            frames: self.frames[i],
            cycles_kept: self.cycles_kept[i],
            left_out: self.left_out[i],
            left_out_reasons: self.left_out_reasons[i].clone(),
            notes: self.notes[i].clone(),
            seconds: self.seconds[i],
        }
    }

    /// Rows with `status`.
    pub fn count(&self, status: Status) -> usize {
        self.status.iter().filter(|s| **s == status).count()
    }
}

/// The key columns of the per-cycle tables.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CycleKeys {
    /// Subject.
    pub subject: Categorical,
    /// Session.
    pub session: Categorical,
    /// Trial.
    pub trial: Categorical,
    /// `"right"` or `"left"`.
    pub side: Categorical,
    /// The cycle's number within its side and trial.
    pub cycle: Vec<u32>,
}

impl CycleKeys {
    fn push_n(&mut self, key: &TrialKey<'_>, side: &str, cycle: u32, n: usize) {
        self.subject.push_n(key.subject, n);
        self.session.push_n(key.session, n);
        self.trial.push_n(key.trial, n);
        self.side.push_n(side, n);
        self.cycle.resize(self.cycle.len() + n, cycle);
    }

    fn copy_rows(&mut self, from: &CycleKeys, rows: Range<usize>) {
        for i in rows {
            self.subject.push(from.subject.get(i));
            self.session.push(from.session.get(i));
            self.trial.push(from.trial.get(i));
            self.side.push(from.side.get(i));
            self.cycle.push(from.cycle[i]);
        }
    }

    /// Rows.
    pub fn len(&self) -> usize {
        self.cycle.len()
    }

    /// Whether it has no row.
    pub fn is_empty(&self) -> bool {
        self.cycle.is_empty()
    }

    /// The runs of consecutive rows of each trial (subject, session, trial).
    fn trial_runs(&self) -> HashMap<(String, String, String), Vec<Range<usize>>> {
        let mut out: HashMap<(String, String, String), Vec<Range<usize>>> = HashMap::new();
        let codes = |i: usize| {
            (
                self.subject.codes()[i],
                self.session.codes()[i],
                self.trial.codes()[i],
            )
        };
        let mut start = 0;
        for i in 1..=self.len() {
            if i == self.len() || codes(i) != codes(start) {
                let key = (
                    self.subject.get(start).to_string(),
                    self.session.get(start).to_string(),
                    self.trial.get(start).to_string(),
                );
                out.entry(key).or_default().push(start..i);
                start = i;
            }
        }
        out
    }
}

/// The key columns' schema.
const KEY_COLUMNS: [Column; 5] = [
    col("subject", ColumnType::Category, false, "subject"),
    col("session", ColumnType::Category, false, "session"),
    col("trial", ColumnType::Category, false, "trial"),
    col("side", ColumnType::Category, false, "right or left"),
    col(
        "cycle",
        ColumnType::U32,
        false,
        "cycle number within side and trial (0-based)",
    ),
];

/// The long table of normalised cycles: one row per cycle, curve and point.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CycleTable {
    /// Subject, session, trial, side, cycle.
    pub keys: CycleKeys,
    /// The joint.
    pub joint: Categorical,
    /// The quantity.
    pub quantity: Categorical,
    /// The plane.
    pub plane: Categorical,
    /// Percentage of the cycle (0–100).
    pub percent: Vec<f64>,
    /// The value (SI unit of the quantity: rad, N m, N, W).
    pub value: Vec<f64>,
}

impl CycleTable {
    /// The schema.
    pub const COLUMNS: [Column; 10] = [
        KEY_COLUMNS[0],
        KEY_COLUMNS[1],
        KEY_COLUMNS[2],
        KEY_COLUMNS[3],
        KEY_COLUMNS[4],
        col("joint", ColumnType::Category, false, "ankle, knee, hip"),
        col(
            "quantity",
            ColumnType::Category,
            false,
            "angle (rad), moment (N m), force (N), power (W)",
        ),
        col(
            "plane",
            ColumnType::Category,
            false,
            "sagittal, frontal, transverse; total for a power",
        ),
        col(
            "percent",
            ColumnType::F64,
            false,
            "% of the cycle, 100 i/(n − 1)",
        ),
        col("value", ColumnType::F64, false, "SI unit of the quantity"),
    ];

    /// Rows.
    pub fn len(&self) -> usize {
        self.value.len()
    }

    /// Whether it has no row.
    pub fn is_empty(&self) -> bool {
        self.value.is_empty()
    }
}

/// Per-cycle scalars: one row per cycle kept.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ScalarTable {
    /// Subject, session, trial, side, cycle.
    pub keys: CycleKeys,
    /// Time of the starting foot strike (s from the trial's first frame).
    pub start: Vec<f64>,
    /// Duration (s).
    pub duration: Vec<f64>,
    /// Stance phase (% of the cycle).
    pub stance_percent: Vec<f64>,
    /// Walking speed (m/s), where known.
    pub speed: Vec<Option<f64>>,
    /// Whether the cycle's kinetics are in the tables.
    pub kinetics: Vec<bool>,
}

impl ScalarTable {
    /// The schema.
    pub const COLUMNS: [Column; 10] = [
        KEY_COLUMNS[0],
        KEY_COLUMNS[1],
        KEY_COLUMNS[2],
        KEY_COLUMNS[3],
        KEY_COLUMNS[4],
        col(
            "start",
            ColumnType::F64,
            false,
            "time of the starting foot strike (s)",
        ),
        col("duration", ColumnType::F64, false, "s"),
        col("stance_percent", ColumnType::F64, false, "% of the cycle"),
        col(
            "speed",
            ColumnType::F64,
            true,
            "walking speed (m/s), where known",
        ),
        col(
            "kinetics",
            ColumnType::Bool,
            false,
            "moments, forces and powers are in the tables",
        ),
    ];

    /// Rows.
    pub fn len(&self) -> usize {
        self.start.len()
    }

    /// Whether it has no row.
    pub fn is_empty(&self) -> bool {
        self.start.is_empty()
    }
}

/// The extreme values of each curve of each cycle.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PeakTable {
    /// Subject, session, trial, side, cycle.
    pub keys: CycleKeys,
    /// The joint.
    pub joint: Categorical,
    /// The quantity.
    pub quantity: Categorical,
    /// The plane.
    pub plane: Categorical,
    /// The largest value.
    pub max: Vec<f64>,
    /// Where (% of the cycle; the first point if several).
    pub percent_at_max: Vec<f64>,
    /// The smallest value.
    pub min: Vec<f64>,
    /// Where (% of the cycle; the first point if several).
    pub percent_at_min: Vec<f64>,
}

impl PeakTable {
    /// The schema.
    pub const COLUMNS: [Column; 12] = [
        KEY_COLUMNS[0],
        KEY_COLUMNS[1],
        KEY_COLUMNS[2],
        KEY_COLUMNS[3],
        KEY_COLUMNS[4],
        CycleTable::COLUMNS[5],
        CycleTable::COLUMNS[6],
        CycleTable::COLUMNS[7],
        col("max", ColumnType::F64, false, "largest value (SI unit)"),
        col("percent_at_max", ColumnType::F64, false, "% of the cycle"),
        col("min", ColumnType::F64, false, "smallest value (SI unit)"),
        col("percent_at_min", ColumnType::F64, false, "% of the cycle"),
    ];

    /// Rows.
    pub fn len(&self) -> usize {
        self.max.len()
    }

    /// Whether it has no row.
    pub fn is_empty(&self) -> bool {
        self.max.is_empty()
    }
}

/// A trial's key in the tables.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TrialKey<'a> {
    /// Subject.
    pub subject: &'a str,
    /// Session.
    pub session: &'a str,
    /// Trial.
    pub trial: &'a str,
}

/// `100 i / (n − 1)`: the percentage of the cycle of point `i` of `n`.
pub fn percent(i: usize, n: usize) -> f64 {
    100.0 * i as f64 / (n - 1) as f64
}

/// Every table of a batch.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Tables {
    /// The report: one row per file.
    pub trials: TrialTable,
    /// The long table of normalised cycles.
    pub cycles: CycleTable,
    /// Per-cycle scalars.
    pub scalars: ScalarTable,
    /// Per-curve extremes.
    pub peaks: PeakTable,
}

impl Tables {
    /// The tables' names, as the files are named (`trials.csv` …).
    pub const NAMES: [&'static str; 4] = ["trials", "cycles", "scalars", "peaks"];

    /// Appends the rows of one trial's results (validated by
    /// [`crate::validate_rows`]): a scalar row per cycle, a cycle row per curve point,
    /// a peak row per curve.
    pub fn append_rows(&mut self, key: &TrialKey<'_>, rows: &TrialRows) {
        for c in &rows.cycles {
            self.scalars.keys.push_n(key, &c.side, c.cycle, 1);
            self.scalars.start.push(c.start);
            self.scalars.duration.push(c.duration);
            self.scalars.stance_percent.push(c.stance_percent);
            self.scalars.speed.push(c.speed);
            self.scalars.kinetics.push(c.kinetics);
            for curve in &c.curves {
                let n = curve.values.len();
                self.cycles.keys.push_n(key, &c.side, c.cycle, n);
                self.cycles.joint.push_n(&curve.joint, n);
                self.cycles.quantity.push_n(&curve.quantity, n);
                self.cycles.plane.push_n(&curve.plane, n);
                self.cycles.percent.extend((0..n).map(|i| percent(i, n)));
                self.cycles.value.extend_from_slice(&curve.values);

                self.peaks.keys.push_n(key, &c.side, c.cycle, 1);
                self.peaks.joint.push(&curve.joint);
                self.peaks.quantity.push(&curve.quantity);
                self.peaks.plane.push(&curve.plane);
                let (imax, imin) = extremes(&curve.values);
                self.peaks.max.push(curve.values[imax]);
                self.peaks.percent_at_max.push(percent(imax, n));
                self.peaks.min.push(curve.values[imin]);
                self.peaks.percent_at_min.push(percent(imin, n));
            }
        }
    }

    /// Appends the rows of trial `key` from `previous` (a rerun's skipped trial).
    pub(crate) fn append_from(
        &mut self,
        previous: &Tables,
        index: &PreviousIndex,
        key: &TrialKey<'_>,
    ) {
        let k = (
            key.subject.to_string(),
            key.session.to_string(),
            key.trial.to_string(),
        );
        for r in index.scalars.get(&k).into_iter().flatten() {
            let p = &previous.scalars;
            self.scalars.keys.copy_rows(&p.keys, r.clone());
            self.scalars.start.extend_from_slice(&p.start[r.clone()]);
            self.scalars
                .duration
                .extend_from_slice(&p.duration[r.clone()]);
            self.scalars
                .stance_percent
                .extend_from_slice(&p.stance_percent[r.clone()]);
            self.scalars.speed.extend_from_slice(&p.speed[r.clone()]);
            self.scalars
                .kinetics
                .extend_from_slice(&p.kinetics[r.clone()]);
        }
        for r in index.cycles.get(&k).into_iter().flatten() {
            let p = &previous.cycles;
            self.cycles.keys.copy_rows(&p.keys, r.clone());
            for i in r.clone() {
                self.cycles.joint.push(p.joint.get(i));
                self.cycles.quantity.push(p.quantity.get(i));
                self.cycles.plane.push(p.plane.get(i));
            }
            self.cycles.percent.extend_from_slice(&p.percent[r.clone()]);
            self.cycles.value.extend_from_slice(&p.value[r.clone()]);
        }
        for r in index.peaks.get(&k).into_iter().flatten() {
            let p = &previous.peaks;
            self.peaks.keys.copy_rows(&p.keys, r.clone());
            for i in r.clone() {
                self.peaks.joint.push(p.joint.get(i));
                self.peaks.quantity.push(p.quantity.get(i));
                self.peaks.plane.push(p.plane.get(i));
            }
            self.peaks.max.extend_from_slice(&p.max[r.clone()]);
            self.peaks
                .percent_at_max
                .extend_from_slice(&p.percent_at_max[r.clone()]);
            self.peaks.min.extend_from_slice(&p.min[r.clone()]);
            self.peaks
                .percent_at_min
                .extend_from_slice(&p.percent_at_min[r.clone()]);
        }
    }
}

/// Where each trial's rows are in a previous run's tables.
pub(crate) struct PreviousIndex {
    cycles: HashMap<(String, String, String), Vec<Range<usize>>>,
    scalars: HashMap<(String, String, String), Vec<Range<usize>>>,
    peaks: HashMap<(String, String, String), Vec<Range<usize>>>,
}

impl PreviousIndex {
    pub(crate) fn new(t: &Tables) -> Self {
        PreviousIndex {
            cycles: t.cycles.keys.trial_runs(),
            scalars: t.scalars.keys.trial_runs(),
            peaks: t.peaks.keys.trial_runs(),
        }
    }
}

/// The indices of the largest and smallest values (the first of equal ones).
fn extremes(v: &[f64]) -> (usize, usize) {
    let (mut imax, mut imin) = (0, 0);
    for (i, x) in v.iter().enumerate() {
        if *x > v[imax] {
            imax = i;
        }
        if *x < v[imin] {
            imin = i;
        }
    }
    (imax, imin)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn categorical_stores_each_value_once_and_compares_by_value() {
        let a: Categorical = ["hip", "knee", "hip", "hip"].into_iter().collect();
        assert_eq!(a.levels(), ["hip", "knee"]);
        assert_eq!(a.codes(), [0, 1, 0, 0]);
        let mut b = Categorical::new();
        b.push("knee"); // another first value: other codes, the same column
        b.push_n("hip", 0);
        let mut b2 = Categorical::new();
        for v in ["hip", "knee", "hip", "hip"] {
            b2.push(v);
        }
        assert_eq!(a, b2);
        assert_ne!(a, b);
        let mut c = Categorical::new();
        c.push("knee");
        c.push_n("hip", 2);
        assert_eq!(c.iter().collect::<Vec<_>>(), ["knee", "hip", "hip"]);
        assert_eq!(c.levels(), ["knee", "hip"]);
    }

    #[test]
    fn extremes_take_the_first_of_equal_values() {
        assert_eq!(extremes(&[1.0, 3.0, 3.0, -2.0, -2.0]), (1, 3));
        assert_eq!(percent(50, 101), 50.0);
    }
}
