//! The tables as CSV files (`trials.csv`, `cycles.csv`, `scalars.csv`, `peaks.csv`), written
//! by the `csv` crate (quoting what needs it), read back for reruns. Floats are written in
//! their shortest round-trip form, so that reading gives the same values bit for bit; null
//! is an empty field, booleans `true`/`false`.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use crate::columns::{ColumnBuf, assemble};
use crate::error::{BatchError, Result, io};
use crate::tables::Tables;

fn csv_error(path: &Path, e: csv::Error) -> BatchError {
    let row = e.position().map_or(0, |p| p.line() as usize);
    match e.into_kind() {
        csv::ErrorKind::Io(source) => BatchError::Io {
            path: path.to_path_buf(),
            source,
        },
        kind => BatchError::Table {
            path: path.to_path_buf(),
            row,
            column: String::new(),
            reason: format!("{kind:?}"),
        },
    }
}

/// The file of table `name` in `dir`.
pub fn csv_path(dir: &Path, name: &str) -> PathBuf {
    dir.join(format!("{name}.csv"))
}

/// Writes table `name` of `tables` (one of [`Tables::NAMES`]) as CSV to `out`.
///
/// # Errors
/// The writer's I/O error.
pub fn write_table_csv<W: Write>(tables: &Tables, name: &str, out: W) -> std::io::Result<()> {
    let columns = tables
        .columns(name)
        .ok_or_else(|| std::io::Error::other(format!("no table {name:?}")))?;
    let mut w = csv::Writer::from_writer(out);
    w.write_record(columns.iter().map(|(n, _)| *n))?;
    let rows = columns.first().map_or(0, |c| c.1.len());
    let mut cells = vec![String::new(); columns.len()];
    for i in 0..rows {
        for (cell, (_, c)) in cells.iter_mut().zip(&columns) {
            c.text(i, cell);
        }
        w.write_record(&cells)?;
    }
    w.flush()
}

/// Writes every table as `DIR/<name>.csv` (the directory is created).
///
/// # Errors
/// [`BatchError::Io`] naming the file.
pub fn write_csv(tables: &Tables, dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    for name in Tables::NAMES {
        let path = csv_path(dir, name);
        let file = File::create(&path).map_err(io(&path))?;
        write_table_csv(tables, name, BufWriter::with_capacity(1 << 20, file))
            .map_err(io(&path))?;
    }
    Ok(())
}

/// Reads back the tables [`write_csv`] wrote in `dir`; `None` when `dir` holds no
/// `trials.csv` (no previous run).
///
/// # Errors
/// [`BatchError::Io`] for a file that cannot be read; [`BatchError::Table`] naming the
/// file, row and column of a value that does not parse or a header that is not the
/// table's.
pub fn read_csv(dir: &Path) -> Result<Option<Tables>> {
    if !csv_path(dir, "trials").is_file() {
        return Ok(None);
    }
    let mut tables = Tables::default();
    for name in Tables::NAMES {
        let path = csv_path(dir, name);
        let file = File::open(&path).map_err(io(&path))?;
        let template = Tables::default();
        let columns = template.columns(name).expect("one of the names");
        let mut reader = csv::ReaderBuilder::new()
            .buffer_capacity(1 << 20)
            .from_reader(file);
        let header = reader.headers().map_err(|e| csv_error(&path, e))?.clone();
        let expected: Vec<&str> = columns.iter().map(|c| c.0).collect();
        if header.iter().ne(expected.iter().copied()) {
            return Err(BatchError::Table {
                path,
                row: 1,
                column: String::new(),
                reason: format!(
                    "the header is {:?}, the table's columns are {expected:?}",
                    header.iter().collect::<Vec<_>>()
                ),
            });
        }
        let mut bufs: Vec<ColumnBuf> = columns.iter().map(|c| ColumnBuf::like(&c.1)).collect();
        let mut record = csv::StringRecord::new();
        let mut row = 1;
        while reader
            .read_record(&mut record)
            .map_err(|e| csv_error(&path, e))?
        {
            row += 1;
            for (k, (buf, cell)) in bufs.iter_mut().zip(record.iter()).enumerate() {
                buf.push(cell).map_err(|reason| BatchError::Table {
                    path: path.clone(),
                    row,
                    column: expected[k].to_string(),
                    reason,
                })?;
            }
        }
        assemble(&mut tables, name, bufs);
    }
    Ok(Some(tables))
}
