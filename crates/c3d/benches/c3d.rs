//! Read throughput of the C3D reader, in MB/s and frames/s, through the allocating API
//! users call (`from_bytes` on the file's bytes, and `read` from the file): on the treadmill
//! trial of ../shared (3.6 MB, Intel float, 124 markers, 24 channels x 10, two plates) and
//! on a long generated trial (20,000 frames of 60 markers, float, no analog: the point
//! decoding alone). Also the writer on the generated trial.

// criterion's macros generate undocumented public functions.
#![allow(missing_docs)]

use std::hint::black_box;
use std::path::PathBuf;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};

use kid3d_c3d::{C3d, PointKind, ReadOptions, from_bytes, read, to_bytes};

fn generated(frames: usize, markers: usize) -> Vec<u8> {
    let mut c = C3d::new(200.0, frames).expect("trial");
    for k in 0..markers {
        let v: Vec<[f64; 3]> = (0..frames)
            .map(|i| {
                if (i + k) % 50 == 0 {
                    [f64::NAN; 3]
                } else {
                    let t = i as f64 * 0.005;
                    [0.1 * k as f64 + t.sin(), 0.5 + 0.2 * t.cos(), 0.9]
                }
            })
            .collect();
        c.add_point(&format!("M{k}"), PointKind::Marker, &v)
            .expect("marker");
    }
    to_bytes(&c).expect("write")
}

fn bench(c: &mut Criterion) {
    let options = ReadOptions::default();
    let mut g = c.benchmark_group("c3d_read");
    g.sample_size(30);
    let treadmill = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/c3d/gaitalytics_treadmill_events.c3d");
    let mut inputs: Vec<(String, Vec<u8>, Option<PathBuf>)> = Vec::new();
    match std::fs::read(&treadmill) {
        Ok(b) => inputs.push(("treadmill".into(), b, Some(treadmill.clone()))),
        Err(e) => eprintln!(
            "c3d bench: {} ({e}); the treadmill trial is not measured",
            treadmill.display()
        ),
    }
    let long = generated(20_000, 60);
    let long_path = std::env::temp_dir().join(format!("kid3d-bench-{}.c3d", std::process::id()));
    std::fs::write(&long_path, &long).expect("write the generated trial");
    inputs.push((
        "generated_20k_frames_60_markers".into(),
        long,
        Some(long_path.clone()),
    ));
    for (name, bytes, path) in &inputs {
        let frames = from_bytes(bytes, &options).expect("readable").n_frames as u64;
        g.throughput(Throughput::Bytes(bytes.len() as u64));
        g.bench_with_input(
            BenchmarkId::new("from_bytes_MBps", name),
            bytes,
            |b, bytes| b.iter(|| from_bytes(black_box(bytes), &options).unwrap()),
        );
        g.throughput(Throughput::Elements(frames));
        g.bench_with_input(
            BenchmarkId::new("from_bytes_frames_per_s", name),
            bytes,
            |b, bytes| b.iter(|| from_bytes(black_box(bytes), &options).unwrap()),
        );
        if let Some(path) = path {
            g.throughput(Throughput::Bytes(bytes.len() as u64));
            g.bench_with_input(BenchmarkId::new("read_file_MBps", name), path, |b, path| {
                b.iter(|| read(black_box(path)).unwrap())
            });
        }
    }
    g.finish();
    let mut w = c.benchmark_group("c3d_write");
    w.sample_size(20);
    let trial = from_bytes(&inputs.last().expect("generated").1, &options).expect("readable");
    let n = to_bytes(&trial).expect("write").len() as u64;
    w.throughput(Throughput::Bytes(n));
    w.bench_function("to_bytes_generated_20k_frames_60_markers", |b| {
        b.iter(|| to_bytes(black_box(&trial)).unwrap())
    });
    w.finish();
    std::fs::remove_file(&long_path).ok();
}

criterion_group!(benches, bench);
criterion_main!(benches);
