//! CSV tables: named columns, one row per frame, numbers printed so that they read back
//! exactly (shortest round-trip representation), written by the `csv` crate (which quotes
//! a field holding a comma, a quote or a line break).
//!
//! Tables of long trials run to millions of cells (100,000 frames of a dynamics table are
//! 7.4 million numbers), so a cell is formatted into one reused byte buffer, with no
//! allocation: the shortest digits by `ryu` (Ulf Adams, "Ryū: fast float-to-string
//! conversion", PLDI 2018; several times faster than `core::fmt`'s float formatting), laid
//! out as `{}` lays them out (checked against `format!` in the tests: the same text but for
//! the last digit of a value exactly halfway between two shortest decimals, which both read
//! back as the value), and the fields handed to the `csv` writer as bytes.

use std::fs;
use std::io;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use nalgebra::Vector3;

use kid3d::invdyn::InverseDynamics;
use kid3d::mbo::Report;
use kid3d::natcoord::joints::JointKinematics;

/// One column of a [`Table`].
pub enum Column {
    /// Numbers (written in shortest round-trip form).
    Number(Vec<f64>),
    /// Counts.
    Integer(Vec<usize>),
    /// Words (quoted in the file where they hold a comma, a quote or a line break).
    Text(Vec<String>),
}

impl Column {
    fn len(&self) -> usize {
        match self {
            Column::Number(v) => v.len(),
            Column::Integer(v) => v.len(),
            Column::Text(v) => v.len(),
        }
    }

    /// The text of the cell at `row` into `out` (cleared first).
    fn cell(&self, row: usize, out: &mut Vec<u8>, digits: &mut ryu::Buffer) {
        out.clear();
        match self {
            Column::Number(v) => push_number(v[row], out, digits),
            Column::Integer(v) => {
                let _ = write!(out, "{}", v[row]);
            }
            Column::Text(v) => out.extend_from_slice(v[row].as_bytes()),
        }
    }
}

/// A table of named columns of equal length.
#[derive(Default)]
pub struct Table {
    columns: Vec<(String, Column)>,
}

impl Table {
    /// An empty table.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a column.
    pub fn push(&mut self, name: impl Into<String>, column: Column) {
        self.columns.push((name.into(), column));
    }

    /// Adds a column of numbers.
    pub fn numbers(&mut self, name: impl Into<String>, values: Vec<f64>) {
        self.push(name, Column::Number(values));
    }

    /// Adds three columns `<prefix>_<c>_<unit>` from a vector series, `c` in `labels`.
    pub fn vectors(&mut self, prefix: &str, labels: [&str; 3], unit: &str, v: &[Vector3<f64>]) {
        self.vectors_scaled(prefix, labels, unit, v, 1.0);
    }

    /// As [`Table::vectors`] with every value multiplied by `scale`.
    pub fn vectors_scaled(
        &mut self,
        prefix: &str,
        labels: [&str; 3],
        unit: &str,
        v: &[Vector3<f64>],
        scale: f64,
    ) {
        for (c, label) in labels.iter().enumerate() {
            self.numbers(
                format!("{prefix}_{label}_{unit}"),
                v.iter().map(|x| x[c] * scale).collect(),
            );
        }
    }

    /// Writes the table as CSV to `out`: a header line, then one line per row.
    ///
    /// # Errors
    /// `out` fails.
    ///
    /// # Panics
    /// If the columns differ in length.
    pub fn write_csv<W: io::Write>(&self, out: W) -> csv::Result<()> {
        let rows = self.columns.first().map_or(0, |(_, c)| c.len());
        assert!(
            self.columns.iter().all(|(_, c)| c.len() == rows),
            "CSV columns of unequal length"
        );
        let mut w = csv::Writer::from_writer(out);
        w.write_record(self.columns.iter().map(|(n, _)| n.as_str()))?;
        let mut cell = Vec::with_capacity(32);
        let mut digits = ryu::Buffer::new();
        for r in 0..rows {
            for (_, c) in &self.columns {
                c.cell(r, &mut cell, &mut digits);
                w.write_field(&cell)?;
            }
            w.write_record(None::<&[u8]>)?;
        }
        w.flush()?;
        Ok(())
    }

    /// The table as CSV text ([`Table::write_csv`]).
    ///
    /// # Panics
    /// If the columns differ in length.
    #[cfg(test)]
    pub fn to_csv(&self) -> String {
        let mut out = Vec::new();
        self.write_csv(&mut out).expect("writing to memory");
        String::from_utf8(out).expect("UTF-8 fields")
    }

    /// Writes the table to `path` (buffered).
    ///
    /// # Errors
    /// The file cannot be written.
    pub fn write(&self, path: &Path) -> io::Result<()> {
        let file = io::BufWriter::new(fs::File::create(path)?);
        self.write_csv(file).map_err(io::Error::other)
    }
}

/// `x` in its shortest round-trip form: plain for `1e-4 ≤ |x| < 1e15` (and 0), scientific
/// otherwise (as `format!("{x}")` and `format!("{x:e}")` write them); `NaN`, `inf`, `-inf`
/// for the non-finite.
fn push_number(x: f64, out: &mut Vec<u8>, digits: &mut ryu::Buffer) {
    let a = x.abs();
    if (1e-4..1e15).contains(&a) {
        // ryu writes this range plainly, an integral value with ".0", which `{}` omits
        let s = digits.format_finite(x).as_bytes();
        out.extend_from_slice(s.strip_suffix(b".0").unwrap_or(s));
    } else if x == 0.0 || !x.is_finite() {
        let _ = write!(out, "{x}");
    } else {
        let _ = write!(out, "{x:e}");
    }
}

/// Frame number and time columns.
pub fn frame_columns(table: &mut Table, time: &[f64]) {
    table.push("frame", Column::Integer((0..time.len()).collect()));
    table.numbers("time_s", time.to_vec());
}

/// Joint angles (deg) and displacements (m) per joint: `<joint>_theta{1,2,3}_deg`,
/// `<joint>_d{1,2,3}_m`.
pub fn kinematics_table(time: &[f64], names: &[&str; 3], kin: &[JointKinematics]) -> Table {
    let mut t = Table::new();
    frame_columns(&mut t, time);
    for (name, jk) in names.iter().zip(kin) {
        t.vectors_scaled(
            name,
            ["theta1", "theta2", "theta3"],
            "deg",
            &jk.angles,
            180.0 / std::f64::consts::PI,
        );
        t.vectors(name, ["d1", "d2", "d3"], "m", &jk.displacements);
    }
    t
}

/// Joint forces and moments of joints 1..=3 per joint, in ICS (`<joint>_F_x_N`, …,
/// `<joint>_M_z_Nm`) and JCS (`<joint>_Fjcs_1_N`, …, `<joint>_Mjcs_3_Nm`).
pub fn dynamics_table(time: &[f64], names: &[&str; 3], id: &InverseDynamics) -> Table {
    let mut t = Table::new();
    frame_columns(&mut t, time);
    let xyz = ["x", "y", "z"];
    let jcs = ["1", "2", "3"];
    for (name, w) in names.iter().zip(&id.joints[1..]) {
        t.vectors(&format!("{name}_F"), xyz, "N", &w.force);
        t.vectors(&format!("{name}_M"), xyz, "Nm", &w.moment);
        t.vectors(&format!("{name}_Fjcs"), jcs, "N", &w.force_jcs);
        t.vectors(&format!("{name}_Mjcs"), jcs, "Nm", &w.moment_jcs);
    }
    t
}

/// The multibody optimisation report, one row per frame.
pub fn mbo_table(time: &[f64], report: &Report) -> Table {
    let mut t = Table::new();
    frame_columns(&mut t, time);
    let f = &report.frames;
    t.push(
        "iterations",
        Column::Integer(f.iter().map(|r| r.iterations).collect()),
    );
    t.push(
        "status",
        Column::Text(
            f.iter()
                .map(|r| r.termination.to_string().replace(' ', "_"))
                .collect(),
        ),
    );
    t.numbers("marker_rms_m", f.iter().map(|r| r.marker_rms).collect());
    t.numbers(
        "max_constraint_violation",
        f.iter().map(|r| r.max_constraint_violation).collect(),
    );
    t.numbers("kkt_residual", f.iter().map(|r| r.kkt_residual).collect());
    t.push(
        "markers_used",
        Column::Integer(f.iter().map(|r| r.markers_used).collect()),
    );
    t.push(
        "markers_missing",
        Column::Integer(f.iter().map(|r| r.markers_missing).collect()),
    );
    t
}

/// Creates `dir` (and its parents) if needed.
///
/// # Errors
/// The folder cannot be created.
pub fn ensure_dir(dir: &Path) -> Result<(), String> {
    fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))
}

/// Writes `table` to `dir/name` and returns the path.
///
/// # Errors
/// The file cannot be written (the message names it).
pub fn write_in(dir: &Path, name: &str, table: &Table) -> Result<PathBuf, String> {
    let path = dir.join(name);
    table
        .write(&path)
        .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn number(x: f64) -> String {
        let mut out = Vec::new();
        push_number(x, &mut out, &mut ryu::Buffer::new());
        String::from_utf8(out).unwrap()
    }

    #[test]
    fn numbers_round_trip() {
        for x in [0.0, 1.0, -0.1, 1.0 / 3.0, 1e-300, -2.5e20, 123.456, 9.99e-5] {
            let s = number(x);
            assert_eq!(s.parse::<f64>().unwrap(), x, "{s}");
        }
        assert_eq!(number(f64::NAN), "NaN");
        assert_eq!(number(f64::NEG_INFINITY), "-inf");
    }

    /// The fast path writes exactly what `format!` writes: the range's ends, integers,
    /// negatives, subnormals, and half a million values spread over every exponent (SplitMix64).
    #[test]
    fn numbers_are_written_as_format_writes_them() {
        let reference = |x: f64| {
            let a = x.abs();
            if x == 0.0 || !x.is_finite() || (1e-4..1e15).contains(&a) {
                format!("{x}")
            } else {
                format!("{x:e}")
            }
        };
        let mut special = vec![
            0.0,
            -0.0,
            1.0,
            -1.0,
            1e-4,
            -1e-4,
            1e-4 - 1e-20,
            1e15,
            1e15 - 0.125,
            999_999_999_999_999.9,
            0.1,
            0.3,
            2.0f64.powi(52),
            123_456_789.0,
            5e-324,
            f64::MAX,
            f64::MIN_POSITIVE,
            f64::NAN,
            f64::INFINITY,
        ];
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut next = || {
            state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = state;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            z ^ (z >> 31)
        };
        for _ in 0..250_000 {
            let bits = next();
            // half any bit pattern, half a value of gait-like size with few digits
            let x = if bits & 1 == 0 {
                f64::from_bits(bits)
            } else {
                ((bits >> 11) as f64 / (1u64 << 53) as f64 - 0.5)
                    * 10f64.powi((bits % 13) as i32 - 4)
            };
            special.push(x);
            special.push((x * 1e3).round() / 1e3);
        }
        let (mut ties, total) = (0, special.len());
        for x in special {
            let (got, want) = (number(x), reference(x));
            if got == want {
                continue;
            }
            // both shortest: only where the value lies exactly halfway between two
            // shortest decimals may the last digit differ (ryu and core round such a tie
            // differently); it reads back as the same value
            let n = got.len();
            assert!(
                n == want.len() && got[..n - 1] == want[..n - 1] && got.parse::<f64>() == Ok(x),
                "{:#x}: {got} against {want}",
                x.to_bits()
            );
            ties += 1;
        }
        // about one value in 10,000 here
        assert!(
            ties * 1000 < total,
            "{ties} of {total} values written otherwise than by format!"
        );
    }

    #[test]
    fn table_layout() {
        let mut t = Table::new();
        frame_columns(&mut t, &[0.0, 0.01]);
        t.vectors("a", ["x", "y", "z"], "m", &[Vector3::zeros(), Vector3::x()]);
        assert_eq!(
            t.to_csv(),
            "frame,time_s,a_x_m,a_y_m,a_z_m\n0,0,0,0,0\n1,0.01,1,0,0\n"
        );
    }

    #[test]
    fn text_with_commas_and_quotes_is_quoted() {
        let mut t = Table::new();
        t.push(
            "status",
            Column::Text(vec!["ok".into(), "a, b".into(), "say \"x\"".into()]),
        );
        t.numbers("x, m", vec![1.0, 2.0, 3.0]);
        let text = t.to_csv();
        assert_eq!(
            text,
            "status,\"x, m\"\nok,1\n\"a, b\",2\n\"say \"\"x\"\"\",3\n"
        );
        // and reads back as the same fields
        let mut r = csv::Reader::from_reader(text.as_bytes());
        assert_eq!(r.headers().unwrap(), vec!["status", "x, m"]);
        let rows: Vec<Vec<String>> = r
            .records()
            .map(|x| x.unwrap().iter().map(String::from).collect())
            .collect();
        assert_eq!(rows[1], ["a, b", "2"]);
        assert_eq!(rows[2], ["say \"x\"", "3"]);
    }
}
