//! The treadmill trial of `../shared/c3d` (gaitalytics, HBM2 markers, Vicon Nexus outputs
//! beside them) built by `kid3d::model::trial_from_c3d`: both legs on every frame, the
//! segment lengths' constancy, joint kinematics and inverse dynamics run on them, and
//! kid3d's sagittal joint angles against the lab software's own (`RHipAngles` …).

mod common;

use kid3d::c3d::{C3d, PointKind};
use kid3d::invdyn::{Method, Options as IdOptions, inverse_dynamics};
use kid3d::model::{C3dRequest, MarkerSet, MarkerTrajectories, Side, SideTrial, trial_from_c3d};
use kid3d::natcoord::joints::joint_kinematics;

fn treadmill() -> Option<C3d> {
    let path = common::shared_dir()?.join("c3d/gaitalytics_treadmill_events.c3d");
    Some(kid3d::c3d::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display())))
}

/// Mean and standard deviation.
fn mean_sd(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    (
        m,
        (x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / n).sqrt(),
    )
}

/// Pearson's correlation.
fn correlation(a: &[f64], b: &[f64]) -> f64 {
    let (ma, sa) = mean_sd(a);
    let (mb, sb) = mean_sd(b);
    let c = a
        .iter()
        .zip(b)
        .map(|(x, y)| (x - ma) * (y - mb))
        .sum::<f64>()
        / a.len() as f64;
    c / (sa * sb)
}

fn built() -> Option<(C3d, Vec<SideTrial>)> {
    let c3d = treadmill()?;
    let sides = trial_from_c3d(&c3d, &C3dRequest::default()).unwrap();
    Some((c3d, sides))
}

#[test]
fn both_legs_are_built_on_every_frame_that_has_the_markers() {
    let Some((c3d, sides)) = built() else { return };
    assert_eq!(sides.len(), 2);
    let markers = MarkerTrajectories::from_c3d(&c3d).unwrap();
    let set = MarkerSet::bundled("hbm2").unwrap();
    for s in &sides {
        assert_eq!(s.report.marker_set, "hbm2", "guessed from the labels");
        assert!(s.report.notes[0].contains("also complete: plug-in-gait"));
        assert!(
            s.report
                .notes
                .iter()
                .any(|n| n.contains("from PROCESSING:Bodymass")),
            "{:?}",
            s.report.notes
        );
        let mass = c3d
            .parameter("PROCESSING", "Bodymass")
            .and_then(|p| p.f64());
        assert_eq!(Some(s.report.body_mass.0), mass);
        assert_eq!(s.trial.n_frames(), c3d.n_frames);
        // the frames with every marker of the side's segments
        let labels: Vec<String> = (1..=4)
            .flat_map(|i| set.segment_markers(i).unwrap_or_default().to_vec())
            .map(|t| set.label(&t, s.side))
            .collect();
        let cols: Vec<usize> = labels.iter().map(|l| markers.index(l).unwrap()).collect();
        let complete: Vec<bool> = (0..c3d.n_frames)
            .map(|f| {
                cols.iter()
                    .all(|&k| markers.position(f, k).iter().all(|v| v.is_finite()))
            })
            .collect();
        assert!(complete.iter().filter(|&&c| c).count() > 1000);
        for i in 1..=4 {
            for (f, q) in s.trial.segments[i].q.iter().enumerate() {
                let finite = q.to_array().iter().all(|v| v.is_finite());
                assert_eq!(finite, complete[f], "{} segment {i} frame {f}", s.side);
            }
        }
    }
}

#[test]
fn segment_lengths_are_constant_within_the_skin_markers_motion() {
    // |rP − rD| over the frames (the hip centre fixed in the pelvis, the knee and ankle
    // centres between the epicondyles and malleoli). Measured (right; left): standard
    // deviation foot 1.3; 1.6 mm, shank 2.9; 2.8 mm, thigh 6.4; 6.1 mm (the thigh's
    // markers move over the knee: range 21; 24 mm); the pelvis's lumbar and hip centres
    // are fixed in its frame (0 to rounding).
    let Some((_, sides)) = built() else { return };
    let bound_sd = [2.5e-3, 4.5e-3, 9e-3, 1e-9];
    let bound_range = [1e-2, 2e-2, 3.5e-2, 1e-9];
    for s in &sides {
        for i in 1..=4 {
            let l: Vec<f64> = s.trial.segments[i]
                .q
                .iter()
                .map(|q| (q.rp - q.rd).norm())
                .filter(|l| l.is_finite())
                .collect();
            let (m, sd) = mean_sd(&l);
            let range = l.iter().cloned().fold(f64::MIN, f64::max)
                - l.iter().cloned().fold(f64::MAX, f64::min);
            assert!(
                sd < bound_sd[i - 1] && range < bound_range[i - 1],
                "{} segment {i}: length {m:.4} m, sd {sd:e}, range {range:e}",
                s.side
            );
            assert!((m - s.report.segment_length[i - 1]).abs() < 1e-12);
        }
        // plausible lengths for a 1.72 m subject (foot heel–metatarsals, shank, thigh)
        let [foot, shank, thigh, _] = s.report.segment_length;
        assert!((0.10..0.18).contains(&foot) && (0.35..0.45).contains(&shank));
        assert!((0.38..0.48).contains(&thigh), "{thigh}");
    }
}

#[test]
fn sagittal_angles_agree_with_the_lab_softwares_own() {
    // kid3d's JCS θ₁ (ankle ZYX, knee and hip ZXY, the toolbox's) against Vicon's X
    // component (flexion positive, its knee flexion the opposite of the toolbox's θ₁),
    // read in rad from the file's point channels (`POINT:ANGLE_UNITS` = deg).
    // Measured (right; left), kid3d − Vicon:
    //   ankle r 0.992; 0.990, mean −1.1; +2.3°, RMS 2.0; 3.5°, RMS about the mean 1.6; 2.6°
    //   knee  r 0.998; 0.998, mean −4.7; −6.1°, RMS 5.0; 6.3°, about the mean 1.6; 1.6°
    //   hip   r 1.000; 0.999, mean −5.1; −3.0°, RMS 5.2; 3.1°, about the mean 0.8; 0.9°
    // The offsets come from the segment definitions: Plug-in Gait's knee and ankle centres
    // by the chord from the lateral markers and the knee/ankle widths (kid3d's: the middle
    // of the epicondyles and malleoli), its thigh and shank axes through them, its Davis
    // hip (kid3d's default Harrington), and its foot axis ankle centre → toe marker
    // (kid3d's calcaneus → metatarsal heads; with the shank's flexion axis along the
    // malleoli, the ankle's amplitude ratios kid3d/Vicon are 0.86 right, 1.31 left; knee
    // 1.06; 1.04, hip 0.95; 0.95). The other side's curve correlates at −0.18 to −0.89, the
    // wrong sign at −0.99, kid3d's other components at |r| < 0.53.
    // HBM2 has no fibula-head marker: the shank's u is then normal to the epicondyles'
    // axis, the thigh's w, and the knee's θ₃ (axial rotation) is 0 by construction.
    let Some((c3d, sides)) = built() else { return };
    assert_eq!(
        c3d.parameter("POINT", "ANGLE_UNITS")
            .and_then(|p| p.string_value())
            .as_deref(),
        Some("deg")
    );
    let sign = [1.0, -1.0, 1.0];
    for s in &sides {
        let jk = joint_kinematics(&s.trial).unwrap();
        let letter = if s.side == Side::Right { "R" } else { "L" };
        for (j, joint) in ["Ankle", "Knee", "Hip"].iter().enumerate() {
            let label = format!("{letter}{joint}Angles");
            let k = c3d.point_index(&label).unwrap();
            assert_eq!(c3d.point_kinds[k], PointKind::Angle);
            assert_eq!(c3d.point_units[k], "rad");
            let vicon = c3d.point(&label).unwrap();
            let (mut a, mut b) = (Vec::new(), Vec::new());
            for (f, ang) in jk[j].angles.iter().enumerate() {
                if ang[0].is_finite() && vicon[f][0].is_finite() {
                    a.push(sign[j] * ang[0].to_degrees());
                    b.push(vicon[f][0].to_degrees());
                }
            }
            assert!(a.len() > 1000, "{label}: {} frames", a.len());
            let r = correlation(&a, &b);
            let d: Vec<f64> = a.iter().zip(&b).map(|(x, y)| x - y).collect();
            let (mean, about) = mean_sd(&d);
            let rms = (mean * mean + about * about).sqrt();
            // the amplitudes agree (a unit slip, deg read as rad, would be a factor 57)
            let ratio = mean_sd(&a).1 / mean_sd(&b).1;
            assert!(
                r > 0.98 && rms < 8.0 && about < 3.5 && (0.7..1.45).contains(&ratio),
                "{label}: r {r:.4}, mean {mean:.2}°, RMS {rms:.2}°, about the mean {about:.2}°, \
                 amplitude ratio {ratio:.3}"
            );
            if j == 1 {
                assert!(jk[1].angles.iter().all(|a| a[2].abs() < 1e-9), "knee θ₃");
            }
            // the other components of kid3d do not match Vicon's flexion
            for other in 1..3 {
                let x: Vec<f64> = jk[j]
                    .angles
                    .iter()
                    .zip(&vicon)
                    .filter(|(g, v)| g[0].is_finite() && v[0].is_finite())
                    .map(|(g, _)| g[other])
                    .collect();
                if mean_sd(&x).1 > 1e-9 {
                    assert!(correlation(&x, &b).abs() < 0.6, "{label} θ{}", other + 1);
                }
            }
        }
    }
}

#[test]
fn inverse_dynamics_runs_on_both_legs_with_a_zero_ground_wrench() {
    // The plates' forces are not assigned to the feet yet: segment 0 is zero and the joint
    // wrenches are those of the swing-like motion (no ground reaction).
    let Some((c3d, sides)) = built() else { return };
    for s in &sides {
        assert!(
            s.trial.segments[0]
                .q
                .iter()
                .all(|q| q.to_array() == [0.0; 12])
        );
        for method in [Method::VE, Method::WQ] {
            let options = IdOptions::new().with_f(c3d.point_rate).with_fc(Some(6.0));
            let id = inverse_dynamics(&s.trial, method, &options).unwrap();
            for j in 1..=3 {
                let m = &id.joints[j].moment;
                assert_eq!(m.len(), c3d.n_frames);
                assert!(m.iter().all(|v| v.iter().all(|x| x.is_finite())));
                // gravity and the segments' accelerations: the hip carries the whole leg
                let peak = m.iter().map(|v| v.norm()).fold(0.0, f64::max);
                assert!(
                    peak > 0.05 && peak < 100.0,
                    "{} joint {j}: {peak} N m",
                    s.side
                );
            }
        }
    }
}
