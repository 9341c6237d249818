//! `kid3d c3d info FILE`: on a file the test writes (every section of the summary), on the
//! treadmill trial of ../shared (its plates and events), and on bad input (a non-zero exit
//! and a message naming the file and what is wrong).

use std::path::PathBuf;

use kid3d::c3d::{C3d, Event, Parameter, PointKind};

mod cli_common;

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("kid3d-cli-c3d-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn info(path: &std::path::Path) -> (bool, String, String) {
    let out = cli_common::kid3d(&["c3d", "info", path.to_str().expect("a UTF-8 path")]);
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).to_string(),
        String::from_utf8_lossy(&out.stderr).to_string(),
    )
}

#[test]
fn info_prints_what_a_written_file_holds() {
    let mut c = C3d::new(120.0, 10).unwrap();
    let heel: Vec<[f64; 3]> = (0..10).map(|i| [0.01 * i as f64, 0.2, 0.05]).collect();
    c.add_point("Subject:RHEE", PointKind::Marker, &heel)
        .unwrap();
    c.add_point("RKneeAngles", PointKind::Angle, &heel).unwrap();
    c.set_analogs(2, &["EMG1".to_string()], &["V".to_string()], vec![0.5; 20])
        .unwrap();
    c.events.push(Event {
        context: "Right".into(),
        label: "Foot Strike".into(),
        description: String::new(),
        time: 0.05,
        frame: 7,
    });
    c.parameters
        .set("PROCESSING", Parameter::floats("Bodymass", &[71.5]));
    let path = temp("info.c3d");
    kid3d::c3d::write(&c, &path).unwrap();
    let (ok, out, err) = info(&path);
    assert!(ok, "{err}");
    for want in [
        "points: 2 at 120 Hz, 10 frames (first frame 1)",
        "Subject:RHEE",
        "1 marker (m), 1 angle (rad)",
        "analogs: 1 channels at 240 Hz (2 samples a frame, 20 samples)",
        "EMG1 [V]",
        "force platforms: 0",
        "events: 1",
        "Right Foot Strike",
        "Bodymass = 71.5",
        "warnings: 0",
    ] {
        assert!(out.contains(want), "{want:?} not in:\n{out}");
    }
    std::fs::remove_file(&path).ok();
}

#[test]
fn info_on_the_treadmill_trial_lists_plates_and_events() {
    let path = PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../shared/c3d/gaitalytics_treadmill_events.c3d"
    ));
    if !path.exists() {
        assert!(
            std::env::var("KID3D_REQUIRE_SHARED").as_deref() != Ok("1"),
            "KID3D_REQUIRE_SHARED=1 but {} is missing",
            path.display()
        );
        eprintln!("skipped: {} is missing", path.display());
        return;
    }
    let (ok, out, err) = info(&path);
    assert!(ok, "{err}");
    for want in [
        "1206 frames (first frame 45)",
        "force platforms: 2",
        "plate 0 type 2",
        "corners (m)",
        "events: 43",
        "plate_origin",
    ] {
        assert!(out.contains(want), "{want:?} not in:\n{out}");
    }
}

#[test]
fn info_on_a_bad_file_fails_naming_the_file_and_the_problem() {
    let path = temp("bad.c3d");
    std::fs::write(&path, b"GIF89a: not a motion-capture file").unwrap();
    let (ok, _, err) = info(&path);
    assert!(!ok);
    assert!(
        err.contains("bad.c3d") && err.contains("not a C3D file"),
        "{err}"
    );
    let (ok, _, err) = info(&temp("absent.c3d"));
    assert!(!ok);
    assert!(err.contains("absent.c3d"), "{err}");
    std::fs::remove_file(&path).ok();
}
