//! The treadmill trial of `../shared/c3d` (`gaitalytics_treadmill_events.c3d`: two belts,
//! contacts throughout, 43 events, the lab software's own outputs stored as points) end to
//! end for both legs: every cycle between its events, no plate load lost, and kid3d's
//! sagittal angles and moments against the lab's over the stance phases in which both give
//! the foot the same load, the lab's curves low-passed as kid3d's kinematics are (4th-order
//! zero-phase Butterworth at the same 6 Hz) so that like is compared with like.

#![allow(clippy::needless_range_loop)] // frame-by-frame comparisons of parallel series

use std::path::PathBuf;

use nalgebra::Vector3;

use kid3d_gait::assign::Owner;
use kid3d_gait::events::EventKind;
use kid3d_gait::pipeline::{GaitRequest, SideResult, Silent, analyse_c3d};
use kid3d_model::Side;
use kid3d_rigid::signal::Butterworth;

type V = Vector3<f64>;

fn shared(name: &str) -> Option<PathBuf> {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/c3d")
        .join(name);
    if p.is_file() {
        return Some(p);
    }
    if std::env::var("KID3D_REQUIRE_SHARED").is_ok_and(|v| v == "1") {
        panic!("KID3D_REQUIRE_SHARED=1 but {} does not exist", p.display());
    }
    eprintln!("SKIPPED: {} not found", p.display());
    None
}

/// Pearson's correlation and the RMS difference of `a` and `b`.
fn agreement(a: &[f64], b: &[f64]) -> (f64, f64) {
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let (mut sab, mut saa, mut sbb, mut se) = (0.0, 0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma).powi(2);
        sbb += (y - mb).powi(2);
        se += (x - y).powi(2);
    }
    (sab / (saa * sbb).sqrt(), (se / n).sqrt())
}

/// A point channel of the file (SI as the reader gives it), low-passed over each run of
/// finite frames.
fn channel(c3d: &kid3d_c3d::C3d, label: &str, bw: &Butterworth) -> Vec<V> {
    let k = c3d
        .point_index(label)
        .unwrap_or_else(|| panic!("{label} in the file"));
    let np = c3d.n_points();
    let raw: Vec<V> = (0..c3d.n_frames)
        .map(|i| V::from(c3d.points[i * np + k]))
        .collect();
    let mut out = raw.clone();
    let n = raw.len();
    let mut i = 0;
    while i < n {
        if !raw[i].iter().all(|x| x.is_finite()) {
            i += 1;
            continue;
        }
        let s = i;
        while i < n && raw[i].iter().all(|x| x.is_finite()) {
            i += 1;
        }
        if i - s > 20 {
            out[s..i].copy_from_slice(&bw.filtfilt(&raw[s..i]).unwrap());
        }
    }
    out
}

struct Figure {
    name: String,
    sign: f64,
    r_median: f64,
    r_min: f64,
    rms_mean: f64,
    cycles: usize,
    frames: usize,
}

/// Per cycle (its stance frames in `mask`), the agreement of ours (`sign` times) with the
/// lab's; the median and least correlation and the mean RMS.
fn compare(
    name: String,
    s: &SideResult,
    ours: &[f64],
    lab: &[f64],
    mask: &[bool],
    sign: f64,
) -> Figure {
    let mut rs = Vec::new();
    let mut rms = Vec::new();
    let mut frames = 0;
    for c in &s.cycles {
        let idx: Vec<usize> = (c.start.ceil() as usize..=c.foot_off.floor() as usize)
            .filter(|&i| mask[i] && ours[i].is_finite() && lab[i].is_finite())
            .collect();
        if idx.len() < 20 {
            continue;
        }
        frames += idx.len();
        let a: Vec<f64> = idx.iter().map(|&i| sign * ours[i]).collect();
        let b: Vec<f64> = idx.iter().map(|&i| lab[i]).collect();
        let (r, e) = agreement(&a, &b);
        rs.push(r);
        rms.push(e);
    }
    rs.sort_by(f64::total_cmp);
    Figure {
        name,
        sign,
        r_median: rs.get(rs.len() / 2).copied().unwrap_or(f64::NAN),
        r_min: rs.first().copied().unwrap_or(f64::NAN),
        rms_mean: rms.iter().sum::<f64>() / rms.len().max(1) as f64,
        cycles: rs.len(),
        frames,
    }
}

#[test]
fn the_treadmill_trial_end_to_end_against_the_labs_outputs() {
    let Some(path) = shared("gaitalytics_treadmill_events.c3d") else {
        return;
    };
    let c3d = kid3d_c3d::read(&path).unwrap();
    let r = analyse_c3d(&c3d, &GaitRequest::default(), &Silent).unwrap();
    eprint!("{}", r.summary.notes.join("\n"));
    eprintln!();
    assert_eq!(r.summary.marker_set, "hbm2");
    assert_eq!(r.sides.len(), 2);
    let mass = r.summary.body_mass;
    let n = c3d.n_frames;

    // every cycle between the file's events: one per pair of successive foot strikes
    for s in &r.sides {
        let strikes: Vec<f64> = s
            .events
            .iter()
            .filter(|e| e.kind == EventKind::FootStrike)
            .map(|e| e.frame)
            .collect();
        assert_eq!(s.cycles.len(), strikes.len() - 1, "{} side", s.side);
        for (c, w) in s.cycles.iter().zip(strikes.windows(2)) {
            assert_eq!((c.start, c.end), (w[0], w[1]));
        }
        assert!(
            s.kept.iter().all(|k| k.0 && k.1),
            "{} side: {:?}",
            s.side,
            s.left_out
        );
    }
    let total_events: usize = r.sides.iter().map(|s| s.events.len()).sum();
    // every foot strike and foot off of the file is used
    assert_eq!(total_events, c3d.events.len());

    // no plate load lost: in every loaded frame, the plates' vertical force not on an
    // ambiguous plate reaches the feet
    let up = V::z();
    let mut worst = 0.0f64;
    let mut checked = 0;
    for i in 0..n {
        if r.assignment.feet.iter().any(|f| f.flagged[i]) {
            continue;
        }
        checked += 1;
        let mut plates = 0.0;
        for (p, a) in r.plates.iter().zip(&r.assignment.plates) {
            if matches!(a.owner[i], Owner::Foot(_)) {
                plates += p.force[i].dot(&up);
            }
            assert_ne!(a.owner[i], Owner::Unassigned, "plate {} frame {i}", p.index);
        }
        let feet: f64 = r.assignment.feet.iter().map(|f| f.force[i].dot(&up)).sum();
        worst = worst.max((plates - feet).abs());
    }
    assert!(worst < 1e-9, "{worst} N of plate load lost");
    eprintln!("{checked} of {n} frames unflagged, their plates' load on the feet to {worst:.1e} N");
    assert!(checked > n * 3 / 4);
    assert!(r.summary.lost.is_empty());

    // against the lab's outputs
    let bw = Butterworth::lowpass(c3d.point_rate, 6.0).unwrap();
    let raw = |label: &str| {
        let k = c3d.point_index(label).unwrap();
        let np = c3d.n_points();
        (0..n)
            .map(|i| V::from(c3d.points[i * np + k]))
            .collect::<Vec<V>>()
    };
    let mut figures = Vec::new();
    let mut disagree = Vec::new();
    for s in &r.sides {
        let p = if s.side == Side::Right { "R" } else { "L" };
        // the lab stores its ground reaction per kg of body mass
        let lab_grf = raw(&format!("{p}GroundReactionForce"));
        let ours_grf: Vec<f64> = s.ground.force.iter().map(|f| f.norm() / mass).collect();
        let same: Vec<bool> = (0..n)
            .map(|i| {
                let l = lab_grf[i].norm();
                s.kinetics_valid[i] && l.is_finite() && (ours_grf[i] - l).abs() < 0.25
            })
            .collect();
        // frames of stance where the lab gives this foot a load it does not carry, or none
        let stance_frames =
            |c: &kid3d_gait::cycles::Cycle| c.start.ceil() as usize..=c.foot_off.floor() as usize;
        let mut bad = 0;
        let mut stance_n = 0;
        for c in &s.cycles {
            for i in stance_frames(c) {
                stance_n += 1;
                let l = lab_grf[i].norm();
                if s.kinetics_valid[i] && l.is_finite() && (ours_grf[i] - l).abs() >= 0.25 {
                    bad += 1;
                }
            }
        }
        disagree.push((s.side, bad, stance_n));
        for (j, joint, a_sign, m_sign) in [
            (0, "Ankle", 1.0, -1.0),
            (1, "Knee", -1.0, 1.0),
            (2, "Hip", 1.0, -1.0),
        ] {
            let lab_a = channel(&c3d, &format!("{p}{joint}Angles"), &bw);
            let lab_m = channel(&c3d, &format!("{p}{joint}Moment"), &bw);
            let ours_a: Vec<f64> = s.angles[j].iter().map(|v| v[0].to_degrees()).collect();
            let ours_m: Vec<f64> = s.moments[j].iter().map(|v| v[0] / mass).collect();
            let lab_a: Vec<f64> = lab_a.iter().map(|v| v.x.to_degrees()).collect();
            // the lab's moments are N mm/kg, which the reader's N mm → N m makes N m/kg
            let lab_m: Vec<f64> = lab_m.iter().map(|v| v.x).collect();
            figures.push(compare(
                format!("{} {joint} angle (deg)", s.side),
                s,
                &ours_a,
                &lab_a,
                &same,
                a_sign,
            ));
            figures.push(compare(
                format!("{} {joint} moment (N m/kg)", s.side),
                s,
                &ours_m,
                &lab_m,
                &same,
                m_sign,
            ));
        }
    }
    for (side, bad, total) in &disagree {
        eprintln!(
            "{side}: lab and kid3d differ on the foot's load (> 0.25 N/kg) in {bad} of {total} stance frames"
        );
    }
    eprintln!(
        "{:<28} {:>5} {:>8} {:>8} {:>9} {:>7} {:>7}",
        "curve", "sign", "r med", "r min", "RMS mean", "cycles", "frames"
    );
    for f in &figures {
        eprintln!(
            "{:<28} {:>5} {:>8.3} {:>8.3} {:>9.3} {:>7} {:>7}",
            f.name, f.sign, f.r_median, f.r_min, f.rms_mean, f.cycles, f.frames
        );
    }
    // the agreement: the signs are the conventions' (kid3d's knee angle is extension-positive,
    // its moments the proximal segment's on the distal one about the JCS axes, the lab's
    // Plug-in Gait flexion-positive with plantarflexor and hip extensor moments positive);
    // the angles differ by the models' anatomical frames (offsets of a few degrees), the
    // knee moment most by the knee centres
    for f in &figures {
        let (r_min_median, rms_max) = match () {
            _ if f.name.contains("angle") => (0.97, 8.0),
            _ if f.name.contains("Knee") => (0.7, 0.4),
            _ => (0.97, 0.3),
        };
        assert!(f.cycles >= 7, "{}: {} cycles compared", f.name, f.cycles);
        assert!(f.r_median > r_min_median, "{}: r = {}", f.name, f.r_median);
        assert!(f.rms_mean < rms_max, "{}: RMS = {}", f.name, f.rms_mean);
    }
}

/// The largest difference of `Q` (segments 1–4) and of the ICS joint moments (N m, frames
/// whose kinetics are known) between two results of one side, which must agree on which
/// frames are known, optimised and loaded.
fn q_and_moment_difference(a: &SideResult, b: &SideResult) -> (f64, f64) {
    assert_eq!(a.mbo_failed, b.mbo_failed, "{} side", a.side);
    assert_eq!(a.kinematics_valid, b.kinematics_valid, "{} side", a.side);
    assert_eq!(a.kinetics_valid, b.kinetics_valid, "{} side", a.side);
    let mut dq = 0.0f64;
    for k in 1..=4 {
        for (i, (x, y)) in a.trial.segments[k]
            .q
            .iter()
            .zip(&b.trial.segments[k].q)
            .enumerate()
        {
            let (x, y) = (x.to_array(), y.to_array());
            for c in 0..12 {
                assert_eq!(
                    x[c].is_finite(),
                    y[c].is_finite(),
                    "segment {k} frame {i} known in one result only"
                );
                if x[c].is_finite() {
                    dq = dq.max((x[c] - y[c]).abs());
                }
            }
        }
    }
    let mut dm = 0.0f64;
    for j in 0..3 {
        for (i, &known) in a.kinetics_valid.iter().enumerate() {
            if known {
                let d = (a.moments_ics[j][i] - b.moments_ics[j][i]).amax();
                assert!(d.is_finite(), "joint {} frame {i}", j + 1);
                dm = dm.max(d);
            }
        }
    }
    (dq, dm)
}

/// The warm start of the optimisation (each frame from the previous frame's optimum) reaches
/// the cold start's optimum within the solver's tolerance on the treadmill trial, both
/// legs: the same frames converge, `Q` within 1e-12 and the joint moments within 1e-8 N m
/// (measured: some 3e-15 and 1.5e-12 N m).
#[test]
fn warm_start_gives_the_cold_starts_result_on_the_treadmill_trial() {
    let Some(path) = shared("gaitalytics_treadmill_events.c3d") else {
        return;
    };
    let c3d = kid3d_c3d::read(&path).unwrap();
    let cold = analyse_c3d(&c3d, &GaitRequest::default(), &Silent).unwrap();
    let mut request = GaitRequest::default();
    request.options.warm_start = true;
    let warm = analyse_c3d(&c3d, &request, &Silent).unwrap();
    assert_eq!(cold.sides.len(), 2);
    assert_eq!(warm.sides.len(), 2);
    for (a, b) in cold.sides.iter().zip(&warm.sides) {
        let (dq, dm) = q_and_moment_difference(a, b);
        eprintln!(
            "{} side: warm vs cold start, max |ΔQ| = {dq:.1e}, max |Δ moment| = {dm:.1e} N m",
            a.side
        );
        assert!(dq < 1e-12, "{} side: |ΔQ| = {dq:e}", a.side);
        assert!(dm < 1e-8, "{} side: |Δ moment| = {dm:e} N m", a.side);
    }
}
