//! The `kid3d` program end to end: `demo` writes its CSV files and PNG plots; `run` on the toolbox's gait
//! data reproduces the toolbox's joint angles and GC moments (from the CSV output); bad
//! input gives a non-zero exit and a message naming the culprit.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use kid3d::mat::{MatArray, read_arrays};

mod cli_common;
mod common;

use cli_common::{kid3d, ok};
use common::{shared_dir as shared, temp_dir};

const JOINTS: [&str; 3] = ["ankle", "knee", "hip"];

/// A CSV file's columns by name.
fn read_csv(path: &Path) -> BTreeMap<String, Vec<String>> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let names: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let mut cols: Vec<Vec<String>> = vec![Vec::new(); names.len()];
    for line in lines {
        let cells: Vec<&str> = line.split(',').collect();
        assert_eq!(cells.len(), names.len(), "{}: {line}", path.display());
        for (c, cell) in cols.iter_mut().zip(cells) {
            c.push(cell.to_string());
        }
    }
    names.into_iter().zip(cols).collect()
}

fn numbers(csv: &BTreeMap<String, Vec<String>>, name: &str) -> Vec<f64> {
    csv.get(name)
        .unwrap_or_else(|| panic!("no column {name}"))
        .iter()
        .map(|s| {
            s.parse()
                .unwrap_or_else(|_| panic!("{name}: bad number {s}"))
        })
        .collect()
}

/// `max |got − want| ≤ rel · max(1, max |want|)`.
fn assert_close(name: &str, got: &[f64], want: &[f64], rel: f64) {
    assert_eq!(got.len(), want.len(), "{name}: length");
    let scale = want.iter().fold(1.0_f64, |m, x| m.max(x.abs()));
    let (i, err) = got
        .iter()
        .zip(want)
        .map(|(g, w)| (g - w).abs())
        .enumerate()
        .fold((0, 0.0), |(bi, be), (i, e)| {
            if e > be || e.is_nan() {
                (i, e)
            } else {
                (bi, be)
            }
        });
    assert!(
        err <= rel * scale,
        "{name}: max error {err:e} > {:e} at {i}: got {}, want {}",
        rel * scale,
        got[i],
        want[i]
    );
}

/// Component `c` over frames of a `3 x 1 x n` or `1 x 3 x n` reference array.
fn component(a: &MatArray, c: usize) -> Vec<f64> {
    a.data.iter().skip(c).step_by(3).copied().collect()
}

/// Compares the angles (deg in the CSV, rad in the reference `<prefix>Joint{2,3,4}__Euler`)
/// and, if `moments` is given, the ICS moments with `<moments>Joint{2,3,4}__M`.
fn check_against(
    kin: &Path,
    dynamics: &Path,
    refs: &BTreeMap<String, MatArray>,
    angles: &str,
    moments: &str,
    rel_angles: f64,
    rel_moments: f64,
) {
    let kin = read_csv(kin);
    let dyn_ = read_csv(dynamics);
    for (k, joint) in JOINTS.iter().enumerate() {
        let euler = &refs[&format!("{angles}Joint{}__Euler", k + 2)];
        let m = &refs[&format!("{moments}Joint{}__M", k + 2)];
        for c in 0..3 {
            let name = format!("{joint}_theta{}_deg", c + 1);
            let got: Vec<f64> = numbers(&kin, &name)
                .into_iter()
                .map(f64::to_radians)
                .collect();
            assert_close(&name, &got, &component(euler, c), rel_angles);
            let name = format!("{joint}_M_{}_Nm", ["x", "y", "z"][c]);
            assert_close(&name, &numbers(&dyn_, &name), &component(m, c), rel_moments);
        }
    }
}

#[test]
fn help_lists_the_commands() {
    let help = ok(&["--help"]);
    for word in ["demo", "run", "kinematics", "Usage"] {
        assert!(help.contains(word), "{word} not in --help:\n{help}");
    }
    let help = ok(&["run", "--help"]);
    for word in [
        "--model",
        "--method",
        "--fc",
        "--no-filter",
        "--compat",
        "--out",
    ] {
        assert!(help.contains(word), "{word} not in run --help:\n{help}");
    }
}

/// Width, height and RGB pixels of a PNG file.
fn read_png(path: &Path) -> (u32, u32, Vec<u8>) {
    let file = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let decoder = png::Decoder::new(std::io::BufReader::new(file));
    let mut reader = decoder
        .read_info()
        .unwrap_or_else(|e| panic!("{}: not a PNG: {e}", path.display()));
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb, "{}", path.display());
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

/// A demo figure is 1200 x 900, mostly white, with black text and frames, and curves in
/// each of `colours` in every row of panels.
fn check_figure(path: &Path, colours: &[[u8; 3]]) {
    let name = path.display();
    let (w, h, rgb) = read_png(path);
    assert_eq!((w, h), (1200, 900), "{name}");
    let pixels: Vec<[u8; 3]> = rgb.chunks_exact(3).map(|p| [p[0], p[1], p[2]]).collect();
    let white = pixels.iter().filter(|p| **p == [255; 3]).count();
    assert!(
        white > pixels.len() / 2 && white < pixels.len() * 19 / 20,
        "{name}: {white} white pixels"
    );
    let dark = pixels.iter().filter(|p| p.iter().all(|&c| c < 60)).count();
    assert!(
        dark > 20_000,
        "{name}: {dark} dark pixels (text, frames, truth)"
    );
    // below the title and legend (the top 100 rows): each series' colour, and curves in
    // every row of panels
    let count = |rows: std::ops::Range<usize>, colour: &[u8; 3]| {
        rows.flat_map(|y| pixels[y * w as usize..(y + 1) * w as usize].iter())
            .filter(|p| *p == colour)
            .count()
    };
    for colour in colours {
        let n = count(100..h as usize, colour);
        assert!(n > 150, "{name}: {n} pixels of {colour:?}");
    }
    let cell = (h as usize - 100) / 3;
    for row in 0..3 {
        let rows = 100 + row * cell..100 + (row + 1) * cell;
        // coloured: neither white, grey nor black
        let n = rows
            .flat_map(|y| pixels[y * w as usize..(y + 1) * w as usize].iter())
            .filter(|p| p.iter().max().unwrap() - p.iter().min().unwrap() > 60)
            .count();
        assert!(
            n > 2000,
            "{name}: {n} coloured pixels in row of panels {row}"
        );
    }
}

#[test]
fn demo_runs_and_writes_csv_and_png() {
    let out = temp_dir("demo");
    let stdout = ok(&["demo", "--quiet", "--out", out.to_str().unwrap()]);
    for text in [
        "Joint angles",
        "Joint moments",
        "SSS",
        "UHS",
        "CSV files (24) written to",
        "PNG plots (5) written to",
        "angles.png",
        "moments_UHS.png",
    ] {
        assert!(stdout.contains(text), "{text} not in:\n{stdout}");
    }
    assert!(!stdout.contains("not drawn"), "{stdout}");
    assert!(stdout.contains(&out.display().to_string()));
    let mut files = vec!["truth.csv".to_string()];
    for model in ["none", "NNN", "SSS", "UHS"] {
        files.push(format!("kinematics_{model}.csv"));
        for method in ["VE", "HM", "WQ", "GC"] {
            files.push(format!("dynamics_{model}_{method}.csv"));
        }
        if model != "none" {
            files.push(format!("mbo_{model}.csv"));
        }
    }
    for f in &files {
        let csv = read_csv(&out.join(f));
        assert_eq!(csv["frame"].len(), 441, "{f}");
        assert!(csv.contains_key("time_s"), "{f}");
    }
    // several cycles, the moment errors split into interior cycles and ends
    assert!(stdout.contains("4 gait cycles, 441 frames"), "{stdout}");
    assert!(stdout.contains("over the interior cycles 2..3"), "{stdout}");
    // UHS follows the subject's universal ankle: its θ₂ error within a few degrees, and no
    // model is reported unable to follow a joint of the truth
    let row = |model: &str, joint: &str| -> Vec<String> {
        let line = stdout
            .lines()
            .find(|l| l.starts_with(&format!("{model:<5} {joint:<6}")) && l.contains('|'))
            .unwrap_or_else(|| panic!("no {model} {joint} row in:\n{stdout}"));
        line.split('|').map(|c| c.trim().to_string()).collect()
    };
    let ankle = row("UHS", "ankle");
    let errors: Vec<f64> = ankle[1]
        .split_whitespace()
        .map(|x| x.parse().unwrap())
        .collect();
    assert!(
        errors[1] < 3.0,
        "UHS ankle θ2 error {}°: {ankle:?}",
        errors[1]
    );
    assert!(
        ankle[2].starts_with("θ2"),
        "UHS holds the ankle's θ2: {ankle:?}"
    );
    for model in ["none", "NNN", "SSS", "UHS"] {
        for joint in ["ankle", "knee", "hip"] {
            let cells = row(model, joint);
            assert!(cells[2].ends_with(" -"), "{model} {joint}: {cells:?}");
        }
    }
    let kin = read_csv(&out.join("kinematics_SSS.csv"));
    assert!(kin.contains_key("ankle_theta1_deg") && kin.contains_key("hip_d3_m"));
    let dynamics = read_csv(&out.join("dynamics_SSS_GC.csv"));
    assert!(dynamics.contains_key("knee_Mjcs_1_Nm") && dynamics.contains_key("hip_F_y_N"));
    let mbo = read_csv(&out.join("mbo_SSS.csv"));
    assert!(mbo["status"].iter().all(|s| s == "converged"));
    // the measured knee flexion is close to the truth (a few degrees of artefact)
    let truth = read_csv(&out.join("truth.csv"));
    let (got, want) = (
        numbers(&kin, "knee_theta1_deg"),
        numbers(&truth, "knee_theta1_deg"),
    );
    let worst = got
        .iter()
        .zip(&want)
        .map(|(g, w)| (g - w).abs())
        .fold(0.0, f64::max);
    assert!(worst < 10.0, "knee flexion error {worst} deg");
    // the plots: the four models' colours in angles.png, the four methods' in each
    // moments_<model>.png (the palette of src/cli/plot.rs, in order)
    let palette = [[31, 100, 200], [235, 120, 10], [20, 150, 70], [200, 30, 40]];
    check_figure(&out.join("angles.png"), &palette);
    for model in ["none", "NNN", "SSS", "UHS"] {
        // GC is drawn last and thinnest, on top of the three others: not counted
        check_figure(&out.join(format!("moments_{model}.png")), &palette[..3]);
    }
    std::fs::remove_dir_all(&out).unwrap();
}

/// `kid3d run` on the toolbox's gait trial with `model`, GC, toolbox compatibility, into a
/// fresh folder: (folder, standard output).
fn run_gait(shared: &Path, model: &str) -> (PathBuf, String) {
    let gait = shared.join("data/gait");
    let out = temp_dir(&format!("run-{model}"));
    let (seg, joint) = (gait.join("Segment.mat"), gait.join("Joint.mat"));
    let args = [
        "run",
        "-q",
        seg.to_str().unwrap(),
        joint.to_str().unwrap(),
        "--model",
        model,
        "--method",
        "GC",
        "--compat",
        "toolbox",
        "--out",
        out.to_str().unwrap(),
    ];
    let stdout = ok(&args);
    (out, stdout)
}

#[test]
fn run_without_optimisation_reproduces_the_toolbox() {
    let Some(shared) = shared() else { return };
    let (out, stdout) = run_gait(&shared, "none");
    assert!(stdout.contains("131 frames"), "{stdout}");
    let reference = shared.join("reference");
    let mut refs = read_arrays(reference.join("gait_JK.mat")).unwrap();
    refs.extend(read_arrays(reference.join("gait_GC.mat")).unwrap());
    check_against(
        &out.join("kinematics_none.csv"),
        &out.join("dynamics_none_GC.csv"),
        &refs,
        "gait__JK__",
        "gait__GC__",
        1e-9,
        1e-8,
    );
    assert!(!out.join("mbo_none.csv").exists());
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn run_sss_reproduces_the_toolbox() {
    let Some(shared) = shared() else { return };
    let (out, _) = run_gait(&shared, "SSS");
    let refs = read_arrays(shared.join("reference/gait_MBO_SSS.mat")).unwrap();
    check_against(
        &out.join("kinematics_SSS.csv"),
        &out.join("dynamics_SSS_GC.csv"),
        &refs,
        "gait__SSS__JK__",
        "gait__SSS__GC__",
        1e-8,
        1e-8,
    );
    let mbo = read_csv(&out.join("mbo_SSS.csv"));
    assert_eq!(mbo["status"].len(), 131);
    assert!(mbo["status"].iter().all(|s| s == "converged"));
    let iterations = numbers(&mbo, "iterations");
    assert_eq!(iterations.iter().copied().fold(0.0, f64::max), 5.0);
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn bad_input_fails_with_a_message() {
    let out = temp_dir("bad");
    let missing = out.join("no-such-Segment.mat");
    let not_mat = out.join("Joint.mat");
    std::fs::write(&not_mat, "not a MAT-file").unwrap();
    let dir = out.join("csv");
    let (m, n, d) = (
        missing.to_str().unwrap(),
        not_mat.to_str().unwrap(),
        dir.to_str().unwrap(),
    );
    let cases: [(Vec<&str>, &str); 4] = [
        (vec!["run", m, n, "--out", d], "no-such-Segment.mat"),
        (vec!["run", n, n, "--model", "none", "--out", d], n),
        (
            vec!["run", n, n, "--f", "100", "--fc", "50", "--out", d],
            "fc",
        ),
        (vec!["run", n, n, "--model", "XYZ", "--out", d], "XYZ"),
    ];
    for (args, needle) in cases {
        let o = kid3d(&args);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{args:?} succeeded");
        assert!(
            stderr.contains(needle),
            "{args:?}: {needle} not in {stderr}"
        );
    }
    std::fs::remove_dir_all(&out).unwrap();
}
