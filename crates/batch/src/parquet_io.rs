//! The tables as Parquet files (`trials.parquet`, `cycles.parquet`, `scalars.parquet`,
//! `peaks.parquet`; feature `parquet`), written through Apache Arrow's crates with Snappy
//! compression, in row groups of [`ROW_GROUP`] rows.
//!
//! Arrow types: text `Utf8`, categorical text `Dictionary(UInt32, Utf8)` (pandas reads it as
//! `category`), `UInt32`, `UInt64`, `Float64`, `Boolean`; the nullable columns of the schema
//! are nullable (null where the CSV has an empty field).

use std::fs::File;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use arrow_array::types::UInt32Type;
use arrow_array::{
    ArrayRef, BooleanArray, DictionaryArray, Float64Array, RecordBatch, StringArray, UInt32Array,
    UInt64Array,
};
use arrow_schema::{DataType, Field, Schema};
use parquet::arrow::ArrowWriter;
use parquet::basic::Compression;
use parquet::file::properties::WriterProperties;

use crate::columns::ColumnData;
use crate::error::{BatchError, Result, io};
use crate::tables::Tables;

/// Rows of a row group (and of each Arrow record batch written).
pub const ROW_GROUP: usize = 1 << 20;

fn data_type(c: &ColumnData<'_>) -> DataType {
    match c {
        ColumnData::Text(_)
        | ColumnData::OptText(_)
        | ColumnData::Status(_)
        | ColumnData::Kind(_) => DataType::Utf8,
        ColumnData::Category(_) => {
            DataType::Dictionary(Box::new(DataType::UInt32), Box::new(DataType::Utf8))
        }
        ColumnData::U32(_) => DataType::UInt32,
        ColumnData::OptU64(_) => DataType::UInt64,
        ColumnData::F64(_) | ColumnData::OptF64(_) => DataType::Float64,
        ColumnData::Bool(_) => DataType::Boolean,
    }
}

fn nullable(c: &ColumnData<'_>) -> bool {
    matches!(
        c,
        ColumnData::OptText(_)
            | ColumnData::Kind(_)
            | ColumnData::OptU64(_)
            | ColumnData::OptF64(_)
    )
}

/// Rows `r` of column `c` as an Arrow array.
fn array(c: &ColumnData<'_>, r: std::ops::Range<usize>) -> std::result::Result<ArrayRef, String> {
    Ok(match c {
        ColumnData::Text(v) => Arc::new(StringArray::from_iter_values(v[r].iter())),
        ColumnData::OptText(v) => {
            Arc::new(v[r].iter().map(|s| s.as_deref()).collect::<StringArray>())
        }
        ColumnData::Status(v) => {
            Arc::new(StringArray::from_iter_values(v[r].iter().map(|s| s.name())))
        }
        ColumnData::Kind(v) => Arc::new(
            v[r].iter()
                .map(|k| k.map(|k| k.name()))
                .collect::<StringArray>(),
        ),
        ColumnData::Category(v) => {
            let keys = UInt32Array::from(v.codes()[r].to_vec());
            let values: ArrayRef = Arc::new(StringArray::from_iter_values(v.levels().iter()));
            Arc::new(
                DictionaryArray::<UInt32Type>::try_new(keys, values).map_err(|e| e.to_string())?,
            )
        }
        ColumnData::U32(v) => Arc::new(UInt32Array::from(v[r].to_vec())),
        ColumnData::OptU64(v) => Arc::new(UInt64Array::from(v[r].to_vec())),
        ColumnData::F64(v) => Arc::new(Float64Array::from(v[r].to_vec())),
        ColumnData::OptF64(v) => Arc::new(Float64Array::from(v[r].to_vec())),
        ColumnData::Bool(v) => Arc::new(BooleanArray::from(v[r].to_vec())),
    })
}

/// The file of table `name` in `dir`.
pub fn parquet_path(dir: &Path, name: &str) -> PathBuf {
    dir.join(format!("{name}.parquet"))
}

/// Writes table `name` of `tables` as a Parquet file at `path`.
///
/// # Errors
/// [`BatchError::Io`] when the file cannot be created; [`BatchError::Parquet`] for the
/// writer's errors.
pub fn write_table_parquet(tables: &Tables, name: &str, path: &Path) -> Result<()> {
    let fail = |reason: String| BatchError::Parquet {
        path: path.to_path_buf(),
        reason,
    };
    let columns = tables
        .columns(name)
        .ok_or_else(|| fail(format!("no table {name:?}")))?;
    let schema = Arc::new(Schema::new(
        columns
            .iter()
            .map(|(n, c)| Field::new(*n, data_type(c), nullable(c)))
            .collect::<Vec<_>>(),
    ));
    let file = File::create(path).map_err(io(path))?;
    let props = WriterProperties::builder()
        .set_compression(Compression::SNAPPY)
        .set_max_row_group_row_count(Some(ROW_GROUP))
        .build();
    let mut w =
        ArrowWriter::try_new(file, schema.clone(), Some(props)).map_err(|e| fail(e.to_string()))?;
    let rows = columns.first().map_or(0, |c| c.1.len());
    let mut start = 0;
    loop {
        let end = (start + ROW_GROUP).min(rows);
        let arrays = columns
            .iter()
            .map(|(_, c)| array(c, start..end))
            .collect::<std::result::Result<Vec<_>, _>>()
            .map_err(fail)?;
        let batch =
            RecordBatch::try_new(schema.clone(), arrays).map_err(|e| fail(e.to_string()))?;
        w.write(&batch).map_err(|e| fail(e.to_string()))?;
        start = end;
        if start >= rows {
            break;
        }
    }
    w.close().map_err(|e| fail(e.to_string()))?;
    Ok(())
}

/// Writes every table as `DIR/<name>.parquet` (the directory is created).
///
/// # Errors
/// As [`write_table_parquet`].
pub fn write_parquet(tables: &Tables, dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    for name in Tables::NAMES {
        write_table_parquet(tables, name, &parquet_path(dir, name))?;
    }
    Ok(())
}
