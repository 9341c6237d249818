//! The writers: CSV written and read back bit for bit (with text that needs quoting, nulls,
//! awkward floats), a malformed table named by row and column, and (feature `parquet`)
//! Parquet read back by the parquet crate's own Arrow reader.

use std::path::Path;

use kid3d_batch::{
    BatchError, BatchOptions, CurveRows, CycleRows, FailureKind, LeftOutRow, Silent, Tables,
    TrialFailure, TrialInput, TrialRows, batch, read_csv, write_csv,
};

mod common;
use common::{scratch, write_c3d};

const AWKWARD: [f64; 8] = [
    0.1 + 0.2,
    -0.0,
    1e-300,
    5e-324,
    1.7976931348623157e308,
    -2.5,
    1.0 / 3.0,
    123456.789,
];

fn job(input: &TrialInput) -> Result<TrialRows, TrialFailure> {
    if input.trial == "bad" {
        return Err(TrialFailure::new(
            FailureKind::Markers,
            "marker \"LHEE\", frames 10..20: missing,\nand another line",
        ));
    }
    let cycles = (0..3u32)
        .map(|c| CycleRows {
            side: if c == 1 { "left" } else { "right" }.into(),
            cycle: c,
            start: AWKWARD[c as usize],
            duration: 1.0 / 3.0 + c as f64,
            stance_percent: 61.25,
            speed: (c != 1).then_some(0.1 + 0.2),
            kinetics: c == 0,
            curves: ["ankle", "knee", "hip"]
                .iter()
                .map(|j| CurveRows {
                    joint: (*j).into(),
                    quantity: "moment".into(),
                    plane: "sagittal".into(),
                    values: (0..AWKWARD.len())
                        .map(|i| AWKWARD[(i + c as usize) % AWKWARD.len()])
                        .collect(),
                })
                .collect(),
        })
        .collect();
    Ok(TrialRows {
        frames: 120,
        cycles,
        left_out: vec![LeftOutRow {
            side: "left".into(),
            cycle: None,
            kinetics_only: true,
            reason: "plate 1, frames 3..9: both feet, \"ambiguous\"".into(),
        }],
        notes: vec!["a note, with a comma".into()],
    })
}

fn tables(dir: &Path) -> Tables {
    for t in ["walk1", "walk2", "bad"] {
        write_c3d(
            &dir.join(format!("in/S1/{t}.c3d")),
            120,
            1.0,
            Some("Zoe, \"Z\""),
        );
    }
    std::fs::write(dir.join("in/S1/broken.c3d"), b"").unwrap();
    let input = dir.join("in");
    batch(
        &[input.to_str().unwrap()],
        &job,
        &BatchOptions::default(),
        &Silent,
        None,
    )
    .unwrap()
}

#[test]
fn csv_tables_read_back_bit_for_bit() {
    let dir = scratch("csv");
    let t = tables(&dir);
    assert_eq!(t.cycles.len(), 2 * 3 * 3 * AWKWARD.len());
    write_csv(&t, &dir.join("out")).unwrap();
    let back = read_csv(&dir.join("out")).unwrap().expect("a previous run");
    assert_eq!(back, t);
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(
        bits(&back.cycles.value),
        bits(&t.cycles.value),
        "-0.0 and subnormals too"
    );
    assert_eq!(bits(&back.trials.seconds), bits(&t.trials.seconds));
    assert!(
        back.trials
            .error
            .iter()
            .flatten()
            .any(|e| e.contains("\nand another line"))
    );
    assert_eq!(back.scalars.speed[1], None);
    assert_eq!(back.trials.subject[0], "Zoe, \"Z\"");
    // a directory without a previous run
    assert!(read_csv(&dir.join("nowhere")).unwrap().is_none());
}

#[test]
fn a_malformed_table_is_named_by_row_and_column() {
    let dir = scratch("csv-bad");
    let t = tables(&dir);
    let out = dir.join("out");
    write_csv(&t, &out).unwrap();
    let path = out.join("scalars.csv");
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    lines[2] = lines[2].replacen("61.25", "sixty", 1);
    std::fs::write(&path, lines.join("\n")).unwrap();
    match read_csv(&out) {
        Err(BatchError::Table {
            row,
            column,
            reason,
            ..
        }) => {
            assert_eq!((row, column.as_str()), (3, "stance_percent"));
            assert!(reason.contains("sixty"), "{reason}");
        }
        other => panic!("{other:?}"),
    }
    std::fs::write(&path, "subject,session\nA,B\n").unwrap();
    assert!(matches!(
        read_csv(&out),
        Err(BatchError::Table { row: 1, .. })
    ));
}

#[cfg(feature = "parquet")]
#[test]
fn parquet_tables_read_back_with_the_parquet_crate() {
    use arrow_array::cast::AsArray;
    use arrow_array::types::Float64Type;
    use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;

    let dir = scratch("parquet");
    let t = tables(&dir);
    kid3d_batch::write_parquet(&t, &dir.join("out")).unwrap();
    for (name, rows) in [
        ("trials", t.trials.len()),
        ("cycles", t.cycles.len()),
        ("scalars", t.scalars.len()),
        ("peaks", t.peaks.len()),
    ] {
        let file = std::fs::File::open(dir.join(format!("out/{name}.parquet"))).unwrap();
        let reader = ParquetRecordBatchReaderBuilder::try_new(file)
            .unwrap()
            .build()
            .unwrap();
        let batches: Vec<_> = reader.map(Result::unwrap).collect();
        let n: usize = batches.iter().map(|b| b.num_rows()).sum();
        assert_eq!(n, rows, "{name}");
        let columns = t.columns(name).unwrap();
        let schema = batches[0].schema();
        let names: Vec<&str> = schema.fields().iter().map(|f| f.name().as_str()).collect();
        assert_eq!(
            names,
            columns.iter().map(|c| c.0).collect::<Vec<_>>(),
            "{name}"
        );
        if name == "cycles" {
            let v: Vec<u64> = batches
                .iter()
                .flat_map(|b| {
                    b.column_by_name("value")
                        .unwrap()
                        .as_primitive::<Float64Type>()
                        .values()
                        .iter()
                        .map(|x| x.to_bits())
                        .collect::<Vec<_>>()
                })
                .collect();
            assert_eq!(
                v,
                t.cycles
                    .value
                    .iter()
                    .map(|x| x.to_bits())
                    .collect::<Vec<_>>()
            );
        }
        if name == "scalars" {
            let speed = batches[0].column_by_name("speed").unwrap();
            assert_eq!(
                speed.null_count(),
                t.scalars.speed.iter().filter(|s| s.is_none()).count()
            );
        }
    }
}
