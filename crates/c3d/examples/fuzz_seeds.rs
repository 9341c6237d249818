//! Writes the seed corpus of the C3D fuzz target: small files the project makes itself
//! (every processor format and storage, model outputs, analogs, events, a force plate of
//! each type), never copies of third-party files. Usage: `fuzz_seeds DIR`.

#[path = "../tests/support/mod.rs"]
mod support;

use kid3d_c3d::{Parameter, ParameterData, Processor, Storage, to_bytes, transcode::transcode};

fn main() {
    let dir = std::env::args().nth(1).expect("usage: fuzz_seeds DIR");
    std::fs::create_dir_all(&dir).expect("create the corpus folder");
    let mut n = 0;
    let mut save = |name: &str, bytes: &[u8]| {
        std::fs::write(format!("{dir}/{name}.c3d"), bytes).expect("write a seed");
        n += 1;
    };
    for (tag, frames, markers, model, ch, spf) in [
        ("empty", 0, 0, false, 0, 0),
        ("markers", 5, 3, false, 0, 0),
        ("model", 4, 1, true, 0, 0),
        ("analog", 3, 2, false, 3, 2),
    ] {
        let mut c = support::trial(frames, markers, model, ch, spf);
        if tag == "analog" {
            for t in 1..=4u8 {
                let rows = if t == 3 { 8 } else { 6 };
                let mut c = support::trial(frames, markers, model, rows, spf);
                let g = c.parameters.group_mut("FORCE_PLATFORM");
                g.set(Parameter::ints("USED", &[1]));
                g.set(Parameter::ints("TYPE", &[i16::from(t)]));
                g.set(Parameter::new(
                    "ZERO",
                    vec![2],
                    ParameterData::Int16(vec![1, 2]),
                ));
                let corners = [
                    300.0, 200.0, 0.0, -300.0, 200.0, 0.0, -300.0, -200.0, 0.0, 300.0, -200.0, 0.0,
                ];
                g.set(Parameter::new(
                    "CORNERS",
                    vec![3, 4, 1],
                    ParameterData::Float(corners.to_vec()),
                ));
                g.set(Parameter::new(
                    "ORIGIN",
                    vec![3, 1],
                    ParameterData::Float(vec![1.0, 2.0, -40.0]),
                ));
                let chans: Vec<i16> = (1..=rows as i16).collect();
                g.set(Parameter::new(
                    "CHANNEL",
                    vec![rows, 1],
                    ParameterData::Int16(chans),
                ));
                if t == 4 {
                    let mut cal = vec![0.0f32; 36];
                    for k in 0..6 {
                        cal[k * 7] = 2.0;
                    }
                    g.set(Parameter::new(
                        "CAL_MATRIX",
                        vec![6, 6, 1],
                        ParameterData::Float(cal),
                    ));
                }
                let bytes = to_bytes(&c).expect("write");
                save(&format!("plate_type{t}"), &bytes);
            }
        }
        c.parameters
            .set("SUBJECTS", Parameter::strings("NAMES", &["Subject"], 1));
        let bytes = to_bytes(&c).expect("write");
        for p in [Processor::Intel, Processor::Dec, Processor::Mips] {
            for s in [Storage::Float, Storage::Int16] {
                if let Ok(b) = transcode(&bytes, p, s) {
                    save(&format!("{tag}_{}_{s:?}", p.name()), &b);
                }
            }
        }
    }
    println!("{n} seeds in {dir}");
}
