//! Prints the summary of each C3D file given on the command line (or, with `--brief`, one
//! status line a file: frames, points, channels, plates, events, warnings).

fn main() {
    let (mut brief, mut params) = (false, false);
    for arg in std::env::args().skip(1) {
        if arg == "--brief" {
            brief = true;
            continue;
        }
        if arg == "--params" {
            params = true;
            continue;
        }
        match kid3d_c3d::read(&arg) {
            Ok(c) if brief => {
                let codes: Vec<&str> = c.warnings.iter().map(|w| w.code.as_str()).collect();
                println!(
                    "{arg}: OK {} frames, {} points, {} channels, {} plates, {} events, warnings {codes:?}",
                    c.n_frames,
                    c.n_points(),
                    c.n_channels(),
                    c.force_plates.len(),
                    c.events.len()
                );
            }
            Ok(c) if params => {
                for g in &c.parameters.groups {
                    for p in &g.parameters {
                        println!(
                            "{}:{} {:?} {:?} = {p}",
                            g.name,
                            p.name,
                            p.data.type_name(),
                            p.dimensions
                        );
                    }
                }
            }
            Ok(c) => println!("== {arg}\n{}", c.summary()),
            Err(e) => println!("{arg}: ERROR {e}"),
        }
    }
}
