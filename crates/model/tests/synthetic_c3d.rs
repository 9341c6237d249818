//! The embedded synthetic gait trial (`kid3d_synth`, four cycles) written as a C3D
//! (`kid3d_synth::c3d::gait_c3d`) and built back by the model: the same construction table,
//! Bell et al.'s hip (the regression the generator used) and the lumbar centre at mid-PSIS
//! give back the true natural coordinates to 1e-9 from noise-free markers held in f64, to
//! float32 storage through the file, and within the marker noise from the measured markers.

use nalgebra::Vector3;

use kid3d_c3d::{C3d, ReadOptions, from_bytes, to_bytes};
use kid3d_model::c3d::{C3dRequest, Sides, trial_from_c3d};
use kid3d_model::centres::HipRegression;
use kid3d_model::{HipMethod, LumbarMethod, Options, Orientation, SideTrial};
use kid3d_natcoord::NaturalCoordinates;
use kid3d_synth::c3d::{GaitMarkers, gait_c3d};
use kid3d_synth::model::GaitModel;
use kid3d_synth::subject::hip_joint_centres;
use kid3d_synth::{SynthOptions, SyntheticTrial, synthetic_gait, synthetic_gait_with};

/// The options that reproduce the generator's construction: Bell's hip, mid-PSIS lumbar
/// centre, the data already in the ICS.
fn generator_options() -> Options {
    Options::default()
        .hip(HipMethod::Regression(HipRegression::Bell))
        .lumbar(LumbarMethod::MidPsis)
        .orientation(Orientation::Ics)
}

fn build(c3d: &C3d, options: Options) -> SideTrial {
    let request = C3dRequest::default().sides(Sides::Right).options(options);
    let mut built = trial_from_c3d(c3d, &request).unwrap();
    assert_eq!(built.len(), 1);
    built.remove(0)
}

fn through_file(c3d: &C3d) -> C3d {
    from_bytes(&to_bytes(c3d).unwrap(), &ReadOptions::default()).unwrap()
}

/// Largest difference between the built and the expected `Q` of segments 1..=4, over the
/// frames: `(positions rP, rD in m, unit vectors u, w)`.
fn q_error(built: &SideTrial, want: impl Fn(usize, usize) -> NaturalCoordinates) -> (f64, f64) {
    let (mut pos, mut dir): (f64, f64) = (0.0, 0.0);
    for i in 1..=4 {
        for (f, q) in built.trial.segments[i].q.iter().enumerate() {
            let w = want(i, f);
            pos = pos.max((q.rp - w.rp).amax()).max((q.rd - w.rd).amax());
            dir = dir.max((q.u - w.u).amax()).max((q.w - w.w).amax());
        }
    }
    (pos, dir)
}

fn noise_free() -> SyntheticTrial {
    synthetic_gait_with(&SynthOptions {
        artefact_scale: 0.0,
        noise_sd: 0.0,
        ..SynthOptions::default()
    })
}

#[test]
fn noise_free_markers_in_a_c3d_give_back_the_true_q_to_1e_9() {
    let model = GaitModel::standard();
    let s = noise_free();
    let c3d = gait_c3d(&model, &s, GaitMarkers::True).unwrap();
    let built = build(&c3d, generator_options());
    // what the file said: the marker set from the labels, the subject's mass and sex
    assert_eq!(built.report.marker_set, "toolbox-gait");
    assert!(
        built.report.notes[0].starts_with("marker set guessed from the labels: toolbox-gait"),
        "{:?}",
        built.report.notes
    );
    assert_eq!(built.report.body_mass.0, 75.0);
    assert_eq!(built.trial.n_frames(), 441);
    let (pos, dir) = q_error(&built, |i, f| s.truth.segments[i].q[f]);
    assert!(pos < 1e-9 && dir < 1e-9, "in memory: {pos:e} m, {dir:e}");
    // the hip centre is the truth's (the thigh's rP), the knee and ankle centres rD
    let hip = built.centre("hip").unwrap();
    for (f, h) in hip.iter().enumerate() {
        assert!((h - s.truth.segments[3].q[f].rp).amax() < 1e-9);
    }
    // Through the file (float32 millimetres, ~6e-8 m at 1 m from the origin): the
    // positions within 1e-6 m, the unit vectors within 1e-5 (a marker spacing of 5 cm).
    let read = through_file(&c3d);
    let built = build(&read, generator_options());
    let (pos, dir) = q_error(&built, |i, f| s.truth.segments[i].q[f]);
    assert!(
        pos < 1e-6 && dir < 1e-5,
        "through the file: {pos:e} m, {dir:e}"
    );
    // and on the markers as stored, the model's construction is the generator's to 1e-9
    let stored = |label: &str, f: usize| -> Vector3<f64> {
        Vector3::from(read.points[f * read.n_points() + read.point_index(label).unwrap()])
    };
    for f in [0, 137, 440] {
        let p = ["RASIS", "LASIS", "RPSIS", "LPSIS"].map(|l| stored(l, f));
        let (rh, _) = hip_joint_centres(&p);
        // Bell's PW is averaged over the frames by the model: rigid markers, one PW to
        // float32 noise
        assert!((built.centre("hip").unwrap()[f] - rh).amax() < 1e-6);
        let thigh = ["RGT", "RLE", "RME"].map(|l| stored(l, f));
        let q = kid3d_synth::subject::construct_q(3, &thigh, &built.trial.segments[3].q[f].rp);
        let got = built.trial.segments[3].q[f];
        assert!((q.u - got.u).amax() < 1e-9 && (q.rd - got.rd).amax() < 1e-9);
    }
}

#[test]
fn the_measured_markers_give_back_the_true_q_within_the_marker_noise() {
    let model = GaitModel::standard();
    let s = synthetic_gait(kid3d_synth::DEFAULT_SEED);
    let c3d = through_file(&gait_c3d(&model, &s, GaitMarkers::Measured).unwrap());
    let built = build(&c3d, generator_options());
    let stored = |label: &str, f: usize| -> Vector3<f64> {
        Vector3::from(c3d.points[f * c3d.n_points() + c3d.point_index(label).unwrap()])
    };
    // The hip: Bell et al. in the ISB frame of each frame's spines with the pelvic width
    // averaged over the trial (the model's rule, see `centres`); the generator takes each
    // frame's width, 3.4 mm RMS away with this artefact (5.9 mm at worst).
    let pw = built.report.pelvic_dimensions.unwrap().width;
    let hip = built.centre("hip").unwrap();
    let (mut to_gen, mut worst) = (0.0, 0.0_f64);
    for (f, h) in hip.iter().enumerate() {
        let [ra, la, rp, lp] = ["RASIS", "LASIS", "RPSIS", "LPSIS"].map(|l| stored(l, f));
        let z = (ra - la).normalize();
        let d = (ra + la) / 2.0 - (rp + lp) / 2.0;
        let x = (d - z * z.dot(&d)).normalize();
        let bell = (ra + la) / 2.0 + (x * -0.19 + z.cross(&x) * -0.30 + z * 0.36) * pw;
        worst = worst.max((h - bell).amax());
        let g = (h - s.trial.segments[3].q[f].rp).norm();
        to_gen += g * g;
    }
    let to_gen = (to_gen / hip.len() as f64).sqrt();
    assert!(worst < 1e-6, "hip vs Bell with the mean width: {worst:e} m");
    assert!(
        to_gen > 1e-3 && to_gen < 5e-3,
        "hip vs the generator's: {to_gen:e} m RMS"
    );
    // The other joint centres and the distal segments are the generator's construction
    // (float32 storage); the pelvis's u is the generator's made normal to w.
    for i in 1..=2 {
        for (q, g) in built.trial.segments[i].q.iter().zip(&s.trial.segments[i].q) {
            assert!((q.rp - g.rp).amax() < 1e-6 && (q.rd - g.rd).amax() < 1e-6);
            assert!((q.u - g.u).amax() < 1e-4 && (q.w - g.w).amax() < 1e-4);
        }
    }
    for (q, g) in built.trial.segments[4].q.iter().zip(&s.trial.segments[4].q) {
        let u = (g.u - g.w * g.u.dot(&g.w)).normalize();
        assert!((q.u - u).amax() < 1e-4 && (q.w - g.w).amax() < 1e-4);
        assert!((q.rp - g.rp).amax() < 1e-6);
    }
    // Against the truth: the model's error is the generator's own (the artefact, 1.5–8 mm
    // RMS a coordinate, and 0.5 mm of noise), segment by segment, RMS over the frames of
    // the positions rP, rD (m) and of the unit vectors u, w. Measured (seed 2007): foot
    // 2.9 mm, 0.026; shank 6.5 mm, 0.066; thigh 7.0 mm, 0.139 (the generator's 7.6 mm, its
    // per-frame hip); pelvis 4.1 mm, 0.032 (the generator's 0.033, its u not normal to w).
    let rms = |qs: &[NaturalCoordinates], i: usize| -> (f64, f64) {
        let t = &s.truth.segments[i].q;
        let n = qs.len() as f64;
        let p = qs
            .iter()
            .zip(t)
            .map(|(q, t)| (q.rp - t.rp).norm_squared() + (q.rd - t.rd).norm_squared());
        let d = qs
            .iter()
            .zip(t)
            .map(|(q, t)| (q.u - t.u).norm_squared() + (q.w - t.w).norm_squared());
        (
            (p.sum::<f64>() / (2.0 * n)).sqrt(),
            (d.sum::<f64>() / (2.0 * n)).sqrt(),
        )
    };
    for i in 1..=4 {
        let (mp, md) = rms(&built.trial.segments[i].q, i);
        let (gp, gd) = rms(&s.trial.segments[i].q, i);
        assert!(
            mp < 1.25 * gp + 1e-3 && md < 1.25 * gd + 1e-3,
            "segment {i}"
        );
        assert!(mp < 0.012 && md < 0.15, "segment {i}");
    }
}

#[test]
fn the_default_orientation_and_hip_differ_from_the_generator_by_stated_amounts() {
    // From the file alone (vertical +Y from Y_SCREEN, the progression from the pelvis, the
    // default Harrington hip): the ICS the model makes is the generator's within the mean
    // pelvic rotation, and Harrington's hip within a centimetre of Bell's.
    let model = GaitModel::standard();
    let s = noise_free();
    let c3d = gait_c3d(&model, &s, GaitMarkers::True).unwrap();
    let auto = build(
        &c3d,
        Options::default()
            .hip(HipMethod::Regression(HipRegression::Bell))
            .lumbar(LumbarMethod::MidPsis),
    );
    let r = auto.rotation;
    let angle = ((r.trace() - 1.0) / 2.0).clamp(-1.0, 1.0).acos();
    assert!(r[(1, 1)] > 1.0 - 1e-12, "the vertical is Y: {r}");
    assert!(
        angle < 2f64.to_radians(),
        "progression {:.3}°",
        angle.to_degrees()
    );
    let harrington = build(&c3d, generator_options().hip(HipMethod::default()));
    let d = harrington
        .centre("hip")
        .unwrap()
        .iter()
        .zip(&s.truth.segments[3].q)
        .map(|(h, q)| (h - q.rp).norm())
        .fold(0.0, f64::max);
    assert!(d > 1e-3 && d < 0.03, "Harrington vs Bell: {d:e} m");
}
