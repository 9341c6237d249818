//! Reads a file N times (for profiling the reader): `read_loop FILE N [--no-plates]`.

fn main() {
    let mut args = std::env::args().skip(1);
    let path = args.next().expect("FILE");
    let n: usize = args.next().map_or(100, |s| s.parse().expect("N"));
    let bytes = std::fs::read(&path).expect("read");
    let options = kid3d_c3d::ReadOptions::default();
    let mut frames = 0;
    for _ in 0..n {
        frames += kid3d_c3d::from_bytes(&bytes, &options)
            .expect("C3D")
            .n_frames;
    }
    println!("{frames}");
}
