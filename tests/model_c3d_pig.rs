//! The Plug-in Gait pairs of `../shared/c3d` (`btk_PiG_Calibration*` + `btk_PiG_Motion*`)
//! built with the `plug-in-gait` marker set (lateral markers only, the chord construction
//! from the knee and ankle widths of `PROCESSING`), against Vicon's own outputs stored in
//! the files: the segment origins (`RFEO` the knee centre, `RTIO` the ankle centre), the
//! femur's proximal axis (`RFEO → RFEP`, through the hip centre) and the joint angles.

mod common;

use nalgebra::Vector3;

use kid3d::c3d::C3d;
use kid3d::model::centres::HipRegression;
use kid3d::model::{
    C3dRequest, HipMethod, Options, Side, SideTrial, Sides, SubjectParameters, trial_from_c3d,
};
use kid3d::natcoord::joints::joint_kinematics;

type V = Vector3<f64>;

/// The pairs: (static, motion).
const PAIRS: [(&str, &str); 2] = [
    (
        "btk_PiG_Calibration-FlatFoot-One.c3d",
        "btk_PiG_Motion-FlatFoot-Hole.c3d",
    ),
    ("btk_PiG_Calibration3_FF_N18.c3d", "btk_PiG_Motion3_FF.c3d"),
];

/// The marker sizes sold for motion capture (m). The files do not store the subject's
/// marker diameter (Vicon's default is 14 mm): [`marker_diameter`] finds it.
const MARKER_SIZES: [f64; 5] = [0.0095, 0.014, 0.016, 0.019, 0.025];

fn read(name: &str) -> Option<C3d> {
    let path = common::shared_dir()?.join("c3d").join(name);
    Some(kid3d::c3d::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display())))
}

fn point(c: &C3d, label: &str, f: usize) -> V {
    V::from(c.points[f * c.n_points() + c.point_index(label).unwrap()])
}

fn letter(side: Side) -> &'static str {
    if side == Side::Right { "R" } else { "L" }
}

fn request(hip: HipRegression, diameter: f64) -> C3dRequest {
    let subject = SubjectParameters {
        marker_diameter: Some(diameter),
        ..SubjectParameters::default()
    };
    C3dRequest::default()
        .markerset("plug-in-gait")
        .sides(Sides::Both)
        .options(
            Options::default()
                .hip(HipMethod::Regression(hip))
                .subject(subject),
        )
}

/// Distances (m) over the frames where both are finite: kid3d's knee centre to Vicon's
/// `FEO`, ankle centre to `TIO`, hip centre to the line `FEO → FEP`.
fn centre_distances(c: &C3d, s: &SideTrial) -> [Vec<f64>; 3] {
    let l = letter(s.side);
    let lab = |name: &str| -> Vec<V> {
        s.centre(name)
            .unwrap()
            .iter()
            .map(|p| s.vector_to_lab(p))
            .collect()
    };
    let (knee, ankle, hip) = (lab("knee"), lab("ankle"), lab("hip"));
    let mut out = [Vec::new(), Vec::new(), Vec::new()];
    for f in 0..c.n_frames {
        let (feo, fep, tio) = (
            point(c, &format!("{l}FEO"), f),
            point(c, &format!("{l}FEP"), f),
            point(c, &format!("{l}TIO"), f),
        );
        let axis = (fep - feo).normalize();
        let h = hip[f] - feo;
        let d = [
            (knee[f] - feo).norm(),
            (ankle[f] - tio).norm(),
            (h - axis * axis.dot(&h)).norm(),
        ];
        for (o, d) in out.iter_mut().zip(d) {
            if d.is_finite() {
                o.push(d);
            }
        }
    }
    out
}

/// The marker size that brings the right knee centre (the chord: `(width + diameter) / 2`
/// from the lateral marker) nearest Vicon's, on average over the frames. The hip and ankle
/// centres and the angles are then checked independently.
fn marker_diameter(c: &C3d) -> f64 {
    let score = |d: f64| {
        let s = trial_from_c3d(
            c,
            &request(HipRegression::PlugInGait, d).sides(Sides::Right),
        )
        .unwrap();
        mean_sd(&centre_distances(c, &s[0])[0]).0
    };
    MARKER_SIZES
        .into_iter()
        .map(|d| (d, score(d)))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap()
        .0
}

fn max(x: &[f64]) -> f64 {
    x.iter().cloned().fold(0.0, f64::max)
}

fn mean_sd(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    (
        m,
        (x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / n).sqrt(),
    )
}

/// Vicon's angles of `joint` (`RHipAngles`, or `RHipAnglesV` as one of the files names them).
fn vicon_angles(c: &C3d, side: Side, joint: &str) -> Vec<[f64; 3]> {
    let l = letter(side);
    c.point(&format!("{l}{joint}Angles"))
        .or_else(|| c.point(&format!("{l}{joint}AnglesV")))
        .unwrap_or_else(|| panic!("{l}{joint}Angles"))
}

/// kid3d's angle `k` of joint `j` (0 ankle, 1 knee, 2 hip) times `sign` minus Vicon's
/// component `v`, in degrees, over the frames where both are finite; and the two series.
fn angle_differences(
    s: &SideTrial,
    vicon: &[[f64; 3]],
    j: usize,
    k: usize,
    v: usize,
    sign: f64,
) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let jk = joint_kinematics(&s.trial).unwrap();
    let (mut d, mut a, mut b) = (Vec::new(), Vec::new(), Vec::new());
    for (g, w) in jk[j].angles.iter().zip(vicon) {
        if g[k].is_finite() && w[v].is_finite() {
            a.push(sign * g[k].to_degrees());
            b.push(w[v].to_degrees());
            d.push(sign * g[k].to_degrees() - w[v].to_degrees());
        }
    }
    (d, a, b)
}

fn correlation(a: &[f64], b: &[f64]) -> f64 {
    let (ma, sa) = mean_sd(a);
    let (mb, sb) = mean_sd(b);
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - ma) * (y - mb))
        .sum::<f64>()
        / a.len() as f64
        / (sa * sb)
}

#[test]
fn the_chord_construction_and_plug_in_gaits_hip_give_vicons_joint_centres_and_angles() {
    for (_, motion) in PAIRS {
        let Some(c) = read(motion) else { return };
        let diameter = marker_diameter(&c);
        let sides = trial_from_c3d(&c, &request(HipRegression::PlugInGait, diameter)).unwrap();
        for s in &sides {
            let what = format!("{motion} {} (marker diameter {diameter} m)", s.side);
            assert!(s.report.calibrated.is_empty());
            // Centres (measured: knee and ankle within 1 µm, the hip on the femur's axis
            // within 4 µm: the files' float32 storage).
            let [knee, ankle, hip] = centre_distances(&c, s);
            assert!(knee.len() == c.n_frames && ankle.len() == c.n_frames);
            assert!(max(&knee) < 1e-5, "{what}: knee {:e} m", max(&knee));
            assert!(max(&ankle) < 1e-5, "{what}: ankle {:e} m", max(&ankle));
            assert!(
                max(&hip) < 1e-5,
                "{what}: hip off the femur axis {:e} m",
                max(&hip)
            );
            // Hip angles, the three of them (the same JCS, ZXY): within 0.01°.
            let vicon = vicon_angles(&c, s.side, "Hip");
            for k in 0..3 {
                let (d, _, _) = angle_differences(s, &vicon, 2, k, k, 1.0);
                assert!(d.len() == c.n_frames);
                assert!(
                    max(&d.iter().map(|x| x.abs()).collect::<Vec<_>>()) < 0.01,
                    "{what}: hip θ{}",
                    k + 1
                );
            }
            // Knee flexion (the toolbox's θ₁ is extension: the opposite sign) and
            // ab/adduction (the same sign) within 0.01°; its axial rotation is 0 by
            // construction (no medial marker: the shank's u is normal to the thigh's w).
            let vicon = vicon_angles(&c, s.side, "Knee");
            for (k, sign) in [(0, -1.0), (1, 1.0)] {
                let (d, _, _) = angle_differences(s, &vicon, 1, k, k, sign);
                assert!(
                    max(&d.iter().map(|x| x.abs()).collect::<Vec<_>>()) < 0.01,
                    "{what}: knee θ{}",
                    k + 1
                );
            }
            // Ankle flexion: Plug-in Gait's foot is the ankle centre → toe axis with the
            // static trial's plantar-flexion and rotation offsets (`PROCESSING:RStaticPlantFlex`
            // …), kid3d's the heel → toe marker: r ≥ 0.99, an offset of up to 3°, 1.5°
            // about it (measured 0.26–1.45°).
            let vicon = vicon_angles(&c, s.side, "Ankle");
            let (d, a, b) = angle_differences(s, &vicon, 0, 0, 0, 1.0);
            let (mean, about) = mean_sd(&d);
            let r = correlation(&a, &b);
            assert!(
                r > 0.99 && mean.abs() < 4.0 && about < 2.0,
                "{what}: ankle r {r} mean {mean} about {about}"
            );
        }
        // The paper's Davis angles (28.4°, 18°) put the hip 0.3–0.4 mm off Vicon's femur
        // axis: the files tell them from Plug-in Gait's 0.5 and 0.314 rad.
        let davis = trial_from_c3d(&c, &request(HipRegression::Davis, diameter)).unwrap();
        for s in &davis {
            let [_, _, hip] = centre_distances(&c, s);
            let (m, _) = mean_sd(&hip);
            assert!(m > 2e-4 && m < 6e-4, "{motion} {}: Davis {m:e} m", s.side);
        }
    }
}

#[test]
fn static_calibration_fixes_the_centres_in_the_technical_frames() {
    // With the static trial kid3d fixes each joint centre in the technical frame of the
    // next segment's markers (the hip's regression on the static pelvis), where Plug-in
    // Gait recomputes the chord on every motion frame: the centres then differ by the
    // markers' motion relative to each other, 1.4–4.9 mm RMS (measured), and the hip and
    // knee flexion by 0.1–0.4° about a mean within 0.3°.
    for (calibration, motion) in PAIRS {
        let (Some(st), Some(c)) = (read(calibration), read(motion)) else {
            return;
        };
        let diameter = marker_diameter(&c);
        let req = request(HipRegression::PlugInGait, diameter)
            .static_c3d(&st)
            .unwrap();
        let sides = trial_from_c3d(&c, &req).unwrap();
        for s in &sides {
            let what = format!("{motion} {}", s.side);
            assert!(
                !s.report.calibrated.is_empty(),
                "{what}: {:?}",
                s.report.notes
            );
            for (name, d) in ["knee", "ankle", "hip"].iter().zip(centre_distances(&c, s)) {
                let rms = (d.iter().map(|x| x * x).sum::<f64>() / d.len() as f64).sqrt();
                assert!(rms > 5e-4 && rms < 6e-3, "{what}: {name} {rms:e} m RMS");
            }
            for (j, joint, sign) in [(2, "Hip", 1.0), (1, "Knee", -1.0)] {
                let vicon = vicon_angles(&c, s.side, joint);
                let (d, _, _) = angle_differences(s, &vicon, j, 0, 0, sign);
                let (mean, about) = mean_sd(&d);
                assert!(
                    mean.abs() < 0.5 && about < 0.6,
                    "{what}: {joint} {mean} {about}"
                );
            }
        }
    }
}
