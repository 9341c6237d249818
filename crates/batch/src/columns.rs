//! The tables as lists of named, typed columns (borrowed), for the writers and the Python
//! bindings, and typed column buffers for reading tables back.

use crate::job::FailureKind;
use crate::tables::{
    Categorical, CycleKeys, CycleTable, PeakTable, ScalarTable, Status, Tables, TrialTable,
};

/// A borrowed column of a table.
#[derive(Clone, Copy, Debug)]
pub enum ColumnData<'a> {
    /// Text.
    Text(&'a [String]),
    /// Text or null.
    OptText(&'a [Option<String>]),
    /// Dictionary-encoded text.
    Category(&'a Categorical),
    /// Report statuses (text).
    Status(&'a [Status]),
    /// Failure kinds or null (text).
    Kind(&'a [Option<FailureKind>]),
    /// Unsigned integers.
    U32(&'a [u32]),
    /// Unsigned integers or null.
    OptU64(&'a [Option<u64>]),
    /// Floats.
    F64(&'a [f64]),
    /// Floats or null.
    OptF64(&'a [Option<f64>]),
    /// Booleans.
    Bool(&'a [bool]),
}

impl ColumnData<'_> {
    /// Rows.
    pub fn len(&self) -> usize {
        match self {
            ColumnData::Text(v) => v.len(),
            ColumnData::OptText(v) => v.len(),
            ColumnData::Category(v) => v.len(),
            ColumnData::Status(v) => v.len(),
            ColumnData::Kind(v) => v.len(),
            ColumnData::U32(v) => v.len(),
            ColumnData::OptU64(v) => v.len(),
            ColumnData::F64(v) => v.len(),
            ColumnData::OptF64(v) => v.len(),
            ColumnData::Bool(v) => v.len(),
        }
    }

    /// Whether it has no row.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Row `i` as CSV text (`""` for null; floats in their shortest round-trip form).
    pub fn text(&self, i: usize, out: &mut String) {
        use std::fmt::Write;
        out.clear();
        match self {
            ColumnData::Text(v) => out.push_str(&v[i]),
            ColumnData::OptText(v) => out.push_str(v[i].as_deref().unwrap_or("")),
            ColumnData::Category(v) => out.push_str(v.get(i)),
            ColumnData::Status(v) => out.push_str(v[i].name()),
            ColumnData::Kind(v) => out.push_str(v[i].map_or("", FailureKind::name)),
            ColumnData::U32(v) => write!(out, "{}", v[i]).expect("to a string"),
            ColumnData::OptU64(v) => {
                if let Some(x) = v[i] {
                    write!(out, "{x}").expect("to a string");
                }
            }
            ColumnData::F64(v) => write!(out, "{}", v[i]).expect("to a string"),
            ColumnData::OptF64(v) => {
                if let Some(x) = v[i] {
                    write!(out, "{x}").expect("to a string");
                }
            }
            ColumnData::Bool(v) => out.push_str(if v[i] { "true" } else { "false" }),
        }
    }
}

fn keys(k: &CycleKeys) -> [(&'static str, ColumnData<'_>); 5] {
    [
        ("subject", ColumnData::Category(&k.subject)),
        ("session", ColumnData::Category(&k.session)),
        ("trial", ColumnData::Category(&k.trial)),
        ("side", ColumnData::Category(&k.side)),
        ("cycle", ColumnData::U32(&k.cycle)),
    ]
}

impl TrialTable {
    /// The columns, in [`TrialTable::COLUMNS`]'s order.
    pub fn columns(&self) -> Vec<(&'static str, ColumnData<'_>)> {
        vec![
            ("path", ColumnData::Text(&self.path)),
            ("subject", ColumnData::Text(&self.subject)),
            ("session", ColumnData::Text(&self.session)),
            ("trial", ColumnData::Text(&self.trial)),
            ("is_static", ColumnData::Bool(&self.is_static)),
            ("static_path", ColumnData::OptText(&self.static_path)),
            ("hash", ColumnData::Text(&self.hash)),
            ("static_hash", ColumnData::OptText(&self.static_hash)),
            ("config", ColumnData::Text(&self.config)),
            ("status", ColumnData::Status(&self.status)),
            ("error_kind", ColumnData::Kind(&self.error_kind)),
            ("error", ColumnData::OptText(&self.error)),
            ("frames", ColumnData::OptU64(&self.frames)),
            ("cycles_kept", ColumnData::U32(&self.cycles_kept)),
            ("left_out", ColumnData::U32(&self.left_out)),
            ("left_out_reasons", ColumnData::Text(&self.left_out_reasons)),
            ("notes", ColumnData::Text(&self.notes)),
            ("seconds", ColumnData::F64(&self.seconds)),
        ]
    }
}

impl CycleTable {
    /// The columns, in [`CycleTable::COLUMNS`]'s order.
    pub fn columns(&self) -> Vec<(&'static str, ColumnData<'_>)> {
        let mut c = keys(&self.keys).to_vec();
        c.extend([
            ("joint", ColumnData::Category(&self.joint)),
            ("quantity", ColumnData::Category(&self.quantity)),
            ("plane", ColumnData::Category(&self.plane)),
            ("percent", ColumnData::F64(&self.percent)),
            ("value", ColumnData::F64(&self.value)),
        ]);
        c
    }
}

impl ScalarTable {
    /// The columns, in [`ScalarTable::COLUMNS`]'s order.
    pub fn columns(&self) -> Vec<(&'static str, ColumnData<'_>)> {
        let mut c = keys(&self.keys).to_vec();
        c.extend([
            ("start", ColumnData::F64(&self.start)),
            ("duration", ColumnData::F64(&self.duration)),
            ("stance_percent", ColumnData::F64(&self.stance_percent)),
            ("speed", ColumnData::OptF64(&self.speed)),
            ("kinetics", ColumnData::Bool(&self.kinetics)),
        ]);
        c
    }
}

impl PeakTable {
    /// The columns, in [`PeakTable::COLUMNS`]'s order.
    pub fn columns(&self) -> Vec<(&'static str, ColumnData<'_>)> {
        let mut c = keys(&self.keys).to_vec();
        c.extend([
            ("joint", ColumnData::Category(&self.joint)),
            ("quantity", ColumnData::Category(&self.quantity)),
            ("plane", ColumnData::Category(&self.plane)),
            ("max", ColumnData::F64(&self.max)),
            ("percent_at_max", ColumnData::F64(&self.percent_at_max)),
            ("min", ColumnData::F64(&self.min)),
            ("percent_at_min", ColumnData::F64(&self.percent_at_min)),
        ]);
        c
    }
}

impl Tables {
    /// The columns of the table `name` (one of [`Tables::NAMES`]).
    pub fn columns(&self, name: &str) -> Option<Vec<(&'static str, ColumnData<'_>)>> {
        match name {
            "trials" => Some(self.trials.columns()),
            "cycles" => Some(self.cycles.columns()),
            "scalars" => Some(self.scalars.columns()),
            "peaks" => Some(self.peaks.columns()),
            _ => None,
        }
    }
}

/// A growing column, filled from text (reading a table back).
#[derive(Clone, Debug)]
pub(crate) enum ColumnBuf {
    Text(Vec<String>),
    OptText(Vec<Option<String>>),
    Category(Categorical),
    Status(Vec<Status>),
    Kind(Vec<Option<FailureKind>>),
    U32(Vec<u32>),
    OptU64(Vec<Option<u64>>),
    F64(Vec<f64>),
    OptF64(Vec<Option<f64>>),
    Bool(Vec<bool>),
}

impl ColumnBuf {
    /// An empty buffer of `like`'s type.
    pub(crate) fn like(like: &ColumnData<'_>) -> ColumnBuf {
        match like {
            ColumnData::Text(_) => ColumnBuf::Text(Vec::new()),
            ColumnData::OptText(_) => ColumnBuf::OptText(Vec::new()),
            ColumnData::Category(_) => ColumnBuf::Category(Categorical::new()),
            ColumnData::Status(_) => ColumnBuf::Status(Vec::new()),
            ColumnData::Kind(_) => ColumnBuf::Kind(Vec::new()),
            ColumnData::U32(_) => ColumnBuf::U32(Vec::new()),
            ColumnData::OptU64(_) => ColumnBuf::OptU64(Vec::new()),
            ColumnData::F64(_) => ColumnBuf::F64(Vec::new()),
            ColumnData::OptF64(_) => ColumnBuf::OptF64(Vec::new()),
            ColumnData::Bool(_) => ColumnBuf::Bool(Vec::new()),
        }
    }

    /// Appends the value written as `s`.
    pub(crate) fn push(&mut self, s: &str) -> Result<(), String> {
        fn float(s: &str) -> Result<f64, String> {
            s.parse::<f64>().map_err(|e| format!("{s:?}: {e}"))
        }
        let opt = |s: &str| (!s.is_empty()).then(|| s.to_string());
        match self {
            ColumnBuf::Text(v) => v.push(s.to_string()),
            ColumnBuf::OptText(v) => v.push(opt(s)),
            ColumnBuf::Category(v) => v.push(s),
            ColumnBuf::Status(v) => {
                v.push(Status::from_name(s).ok_or(format!("unknown status {s:?}"))?)
            }
            ColumnBuf::Kind(v) => v.push(if s.is_empty() {
                None
            } else {
                Some(FailureKind::from_name(s).ok_or(format!("unknown error kind {s:?}"))?)
            }),
            ColumnBuf::U32(v) => v.push(s.parse().map_err(|e| format!("{s:?}: {e}"))?),
            ColumnBuf::OptU64(v) => v.push(if s.is_empty() {
                None
            } else {
                Some(s.parse().map_err(|e| format!("{s:?}: {e}"))?)
            }),
            ColumnBuf::F64(v) => v.push(float(s)?),
            ColumnBuf::OptF64(v) => v.push(if s.is_empty() { None } else { Some(float(s)?) }),
            ColumnBuf::Bool(v) => v.push(match s {
                "true" => true,
                "false" => false,
                _ => return Err(format!("{s:?}: not true or false")),
            }),
        }
        Ok(())
    }
}

macro_rules! take {
    ($it:expr, $variant:ident) => {
        match $it.next() {
            Some(ColumnBuf::$variant(v)) => v,
            _ => unreachable!("the buffers follow the table's columns"),
        }
    };
}

fn take_keys(it: &mut impl Iterator<Item = ColumnBuf>) -> CycleKeys {
    CycleKeys {
        subject: take!(it, Category),
        session: take!(it, Category),
        trial: take!(it, Category),
        side: take!(it, Category),
        cycle: take!(it, U32),
    }
}

/// Builds table `name` from buffers made by [`ColumnBuf::like`] of its columns, in order.
pub(crate) fn assemble(tables: &mut Tables, name: &str, bufs: Vec<ColumnBuf>) {
    let mut it = bufs.into_iter();
    match name {
        "trials" => {
            tables.trials = TrialTable {
                path: take!(it, Text),
                subject: take!(it, Text),
                session: take!(it, Text),
                trial: take!(it, Text),
                is_static: take!(it, Bool),
                static_path: take!(it, OptText),
                hash: take!(it, Text),
                static_hash: take!(it, OptText),
                config: take!(it, Text),
                status: take!(it, Status),
                error_kind: take!(it, Kind),
                error: take!(it, OptText),
                frames: take!(it, OptU64),
                cycles_kept: take!(it, U32),
                left_out: take!(it, U32),
                left_out_reasons: take!(it, Text),
                notes: take!(it, Text),
                seconds: take!(it, F64),
            }
        }
        "cycles" => {
            tables.cycles = CycleTable {
                keys: take_keys(&mut it),
                joint: take!(it, Category),
                quantity: take!(it, Category),
                plane: take!(it, Category),
                percent: take!(it, F64),
                value: take!(it, F64),
            }
        }
        "scalars" => {
            tables.scalars = ScalarTable {
                keys: take_keys(&mut it),
                start: take!(it, F64),
                duration: take!(it, F64),
                stance_percent: take!(it, F64),
                speed: take!(it, OptF64),
                kinetics: take!(it, Bool),
            }
        }
        "peaks" => {
            tables.peaks = PeakTable {
                keys: take_keys(&mut it),
                joint: take!(it, Category),
                quantity: take!(it, Category),
                plane: take!(it, Category),
                max: take!(it, F64),
                percent_at_max: take!(it, F64),
                min: take!(it, F64),
                percent_at_min: take!(it, F64),
            }
        }
        _ => unreachable!("one of Tables::NAMES"),
    }
}
