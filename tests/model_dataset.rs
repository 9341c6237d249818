//! The model (`kid3d::model`) on the toolbox's own datasets: built from the datasets'
//! markers (`Segment(i).rM`, labelled by the bundled `toolbox-gait` and `toolbox-wheelchair`
//! sets), the segments' `Q` reproduce the datasets' where the datasets were made by the
//! guide's construction table; where they were made otherwise (the gait thigh's `u`, the
//! joint centres, some inertial parameters) the tests measure and state the difference.

mod common;

use kid3d::Trial;
use kid3d::model::centres::{HipRegression, PelvicAxes, pelvic_frame};
use kid3d::model::{
    HipMethod, Landmark, LumbarMethod, MarkerSet, MarkerTrajectories, Options, Orientation,
    PelvicPoints, ShoulderMethod, Side, build_side,
};
use kid3d::rigid::Compat;
use nalgebra::Vector3;

type V = Vector3<f64>;

/// Labels of the dataset's markers, in the order of `Segment(2..5).rM` (see the
/// `toolbox-gait` marker set).
const GAIT_LABELS: [&str; 14] = [
    "RCAL", "RMH1", "RMH5", "RTT", "RFH", "RLM", "RMM", "RGT", "RLE", "RME", "RASIS", "LASIS",
    "RPSIS", "LPSIS",
];
const WHEELCHAIR_LABELS: [&str; 11] = [
    "RMC2", "RMC5", "RUS", "RRS", "RGTU", "RLE", "RME", "C7", "IJ", "T8", "PX",
];

/// The dataset's markers as labelled trajectories (segments 1–4 in order), plus `extra`
/// points per frame.
fn trajectories(t: &Trial, labels: &[&str], extra: &[(&str, Vec<V>)]) -> MarkerTrajectories {
    let n = t.n_frames();
    let mut positions = Vec::with_capacity(n * (labels.len() + extra.len()));
    for f in 0..n {
        for s in &t.segments[1..5] {
            positions.extend_from_slice(s.markers.frame(f));
        }
        for (_, e) in extra {
            positions.push(e[f]);
        }
    }
    let mut l: Vec<String> = labels.iter().map(|s| s.to_string()).collect();
    l.extend(extra.iter().map(|(s, _)| s.to_string()));
    MarkerTrajectories::new(l, positions, 100.0).unwrap()
}

/// Max |a − b| over the 12 coordinates and frames of two `Q` series.
fn max_q_diff(a: &[kid3d::NaturalCoordinates], b: &[kid3d::NaturalCoordinates]) -> f64 {
    a.iter()
        .zip(b)
        .flat_map(|(x, y)| {
            let (x, y) = (x.to_array(), y.to_array());
            (0..12).map(move |i| (x[i] - y[i]).abs())
        })
        .fold(0.0, f64::max)
}

/// The dataset's hip and lumbar centres in its pelvis, expressed in a pelvic frame of the
/// given axes: the mean over frames, and the largest deviation from it (m).
fn pelvic_points(t: &Trial, axes: PelvicAxes) -> ([V; 3], f64) {
    let n = t.n_frames();
    let mut all: Vec<[V; 3]> = Vec::with_capacity(n);
    for f in 0..n {
        let m = t.segments[4].markers.frame(f);
        let (o, r) = pelvic_frame(m[0], m[1], (m[2] + m[3]) * 0.5, axes).unwrap();
        let q3 = t.segments[3].q[f];
        let q4 = t.segments[4].q[f];
        let right = q3.rp;
        let left = 2.0 * q4.rd - q3.rp;
        all.push([right, left, q4.rp].map(|p| r.transpose() * (p - o)));
    }
    let mean = [0, 1, 2].map(|k| all.iter().map(|p| p[k]).sum::<V>() / n as f64);
    let dev = all
        .iter()
        .flat_map(|p| (0..3).map(move |k| (p[k] - mean[k]).norm()))
        .fold(0.0, f64::max);
    (mean, dev)
}

#[test]
fn gait_foot_shank_and_pelvis_q_reproduce_the_dataset_from_its_markers() {
    let Some(t) = common::gait_trial() else {
        return;
    };
    let set = MarkerSet::bundled("toolbox-gait").unwrap();
    // The dataset's hip and lumbar centres are fixed in its pelvis in a frame whose X is
    // mid-PSIS → mid-ASIS (the guide's u of the pelvis) — not in the ISB frame, where they
    // move by up to 2 mm over the trial: that is how they were made. Given those points (the
    // mean over frames, found here from the dataset), the construction table reproduces the
    // dataset's pelvis, shank and foot.
    let ([rh, lh, lj], dev) = pelvic_points(&t, PelvicAxes::AnteriorFirst);
    let (_, dev_isb) = pelvic_points(&t, PelvicAxes::Isb);
    println!(
        "gait dataset: hip and lumbar centres fixed in the anterior-first pelvic frame to \
         {dev:.1e} m; in the ISB frame they move by {:.2} mm",
        dev_isb * 1000.0
    );
    assert!(dev < 1e-12, "{dev}");
    assert!(dev_isb > 1e-3);
    let markers = trajectories(&t, &GAIT_LABELS, &[]);
    let options = Options::default()
        .orientation(Orientation::Ics)
        .body_mass(90.0)
        .hip(HipMethod::InPelvis(PelvicPoints {
            ipsilateral: rh,
            contralateral: lh,
            axes: PelvicAxes::AnteriorFirst,
        }))
        .lumbar(LumbarMethod::InPelvis {
            point: lj,
            axes: PelvicAxes::AnteriorFirst,
        });
    let built = build_side(&markers, &set, Side::Right, &options).unwrap();
    let b = &built.trial.segments;
    for (i, name) in [(1, "foot"), (2, "shank"), (4, "pelvis")] {
        let d = max_q_diff(&b[i].q, &t.segments[i].q);
        println!("gait {name} Q: max |built − dataset| = {d:.2e}");
        assert!(d < 1e-12, "{name}: {d:e}");
    }
    // Thigh: rP (hip), rD (knee) and w (medial → lateral epicondyle) are the dataset's; its u
    // is not normal to the plane of the epicondyles and the hip centre as the guide says (the
    // dataset's u · v is up to 0.07): measure the angle.
    let (mut d_points, mut d_w, mut angle) = (0.0f64, 0.0f64, 0.0f64);
    let mut dataset_u_dot_v = 0.0f64;
    for (qb, qd) in b[3].q.iter().zip(&t.segments[3].q) {
        d_points = d_points
            .max((qb.rp - qd.rp).amax())
            .max((qb.rd - qd.rd).amax());
        d_w = d_w.max((qb.w - qd.w).amax());
        angle = angle.max(qb.u.dot(&qd.u).clamp(-1.0, 1.0).acos());
        dataset_u_dot_v = dataset_u_dot_v.max(qd.u.dot(&qd.v().normalize()).abs());
    }
    println!(
        "gait thigh: rP, rD to {d_points:.1e}, w to {d_w:.1e}; u differs by up to {:.2}° (the \
         dataset's u is not normal to its own v: |u·v/|v|| up to {dataset_u_dot_v:.3})",
        angle.to_degrees()
    );
    assert!(d_points < 1e-12 && d_w < 1e-12);
    assert!(
        angle.to_degrees() > 0.5 && angle.to_degrees() < 6.0,
        "{}",
        angle.to_degrees()
    );
    // Segment 0 is the force plate, zero until the forces fill it.
    assert!(b[0].q.iter().all(|q| q.to_array() == [0.0; 12]));
}

#[test]
fn gait_hip_regressions_against_the_datasets_hip_centres() {
    let Some(t) = common::gait_trial() else {
        return;
    };
    let set = MarkerSet::bundled("toolbox-gait").unwrap();
    let markers = trajectories(&t, &GAIT_LABELS, &[]);
    let mut report = Vec::new();
    for r in [
        HipRegression::Harrington,
        HipRegression::Bell,
        HipRegression::Dumas,
    ] {
        // (Hara, Davis and Harrington with leg length need a leg length the dataset lacks.)
        let options = Options::default()
            .orientation(Orientation::Ics)
            .body_mass(90.0)
            .hip(HipMethod::Regression(r));
        let built = build_side(&markers, &set, Side::Right, &options).unwrap();
        let hip = built.centre("hip").unwrap();
        let d = hip
            .iter()
            .zip(&t.segments[3].q)
            .map(|(h, q)| (h - q.rp).norm())
            .fold(0.0, f64::max);
        report.push(format!("{}: {:.1} mm", r.name(), d * 1000.0));
        // The published regressions put this hip within 5 cm of the dataset's (Bell's is
        // the farthest: 4.0 cm, Harrington 3.1 cm, Dumas 0.6 cm).
        assert!(d < 0.05, "{}: {d}", r.name());
        if r == HipRegression::Dumas {
            // the dataset's centres are close to Dumas et al. 2007's (men) but not equal
            assert!(d > 1e-3 && d < 0.01, "dumas: {d}");
        }
    }
    println!(
        "gait: largest distance from the dataset's hip centre: {}",
        report.join(", ")
    );
}

#[test]
fn gait_inertial_parameters_against_the_dataset() {
    let Some(t) = common::gait_trial() else {
        return;
    };
    let set = MarkerSet::bundled("toolbox-gait").unwrap();
    let markers = trajectories(&t, &GAIT_LABELS, &[]);
    let ([rh, lh, lj], _) = pelvic_points(&t, PelvicAxes::AnteriorFirst);
    let base = Options::default()
        .orientation(Orientation::Ics)
        .body_mass(90.0)
        .hip(HipMethod::InPelvis(PelvicPoints {
            ipsilateral: rh,
            contralateral: lh,
            axes: PelvicAxes::AnteriorFirst,
        }))
        .lumbar(LumbarMethod::InPelvis {
            point: lj,
            axes: PelvicAxes::AnteriorFirst,
        });
    // As the toolbox's datasets did: the paper's numbers put in Tuv as they stand.
    let toolbox = build_side(
        &markers,
        &set,
        Side::Right,
        &base.clone().compat(Compat::Toolbox2016),
    )
    .unwrap();
    let correct = build_side(&markers, &set, Side::Right, &base).unwrap();
    for i in 1..5 {
        let got = toolbox.trial.segments[i].inertial.unwrap();
        let want = t.segments[i].inertial.unwrap();
        // masses: Dumas et al. 2007, men, 90 kg
        assert!((got.mass - want.mass).abs() < 1e-12, "segment {i} mass");
        let dc = (got.com - want.com).amax();
        let di = (got.inertia - want.inertia).amax() / want.inertia.amax();
        println!(
            "gait segment {i}: rCs differs by {dc:.2e} m, Is by {:.1} % of its largest element",
            di * 100.0
        );
        match i {
            // shank, thigh and pelvis centres of mass, thigh and pelvis tensors: the paper's
            2 => assert!(dc < 1e-12),
            3 | 4 => assert!(dc < 1e-12 && di < 1e-12, "segment {i}: {dc} {di}"),
            // the dataset's foot is not the paper's (centre of mass 53 % of the length from
            // the ankle instead of 44 %), nor its foot and shank tensors
            _ => assert!(dc > 1e-3),
        }
        let rot = correct.report.inertia_rotation[i - 1].to_degrees();
        println!("   re-expressed from the paper's frame: rotation {rot:.1}°");
    }
    // thigh and shank frames are the paper's: no rotation; the pelvis' Tuv differs from the
    // ISB pelvic frame (0.9° here), the foot's from the paper's foot frame (24°: Tuv's Y is
    // towards the ankle, the paper's normal to the plane of the heel and metatarsal heads)
    assert_eq!(correct.report.inertia_rotation[1], 0.0);
    assert_eq!(correct.report.inertia_rotation[2], 0.0);
    assert!(correct.report.inertia_rotation[3].to_degrees() > 0.1);
    assert!(correct.report.inertia_rotation[0].to_degrees() > 10.0);
}

#[test]
fn wheelchair_hand_forearm_arm_and_thorax_q_reproduce_the_dataset() {
    let Some(t) = common::wheelchair_trial() else {
        return;
    };
    // The dataset has no acromion: its shoulder centre (rP of the arm) is taken as given,
    // as a point the marker set names.
    let text = format!(
        "{}\n",
        kid3d::model::markerset::BUNDLED
            .iter()
            .find(|(n, _)| *n == "toolbox-wheelchair")
            .unwrap()
            .1
            .replace("[points]", "[points]\nshoulder_centre = \"{side}SJC\"")
    );
    let set = MarkerSet::from_toml_str(&text, "wheelchair with SJC").unwrap();
    assert!(set.has(Landmark::ShoulderCentre));
    let sjc: Vec<V> = t.segments[3].q.iter().map(|q| q.rp).collect();
    let markers = trajectories(&t, &WHEELCHAIR_LABELS, &[("RSJC", sjc)]);
    let options = Options::default()
        .orientation(Orientation::Ics)
        .body_mass(82.0)
        .shoulder(ShoulderMethod::Marker);
    let built = build_side(&markers, &set, Side::Right, &options).unwrap();
    for (i, name) in [(1, "hand"), (2, "forearm"), (3, "arm"), (4, "thorax")] {
        let d = max_q_diff(&built.trial.segments[i].q, &t.segments[i].q);
        println!("wheelchair {name} Q: max |built − dataset| = {d:.2e}");
        assert!(d < 1e-12, "{name}: {d:e}");
    }
    // masses: Dumas et al. 2007 with 82 kg, men for the limb; the dataset's thorax is the
    // women's torso fraction (30.4 %), the men's is 33.3 %
    let m: Vec<f64> = (1..5)
        .map(|i| built.trial.segments[i].inertial.unwrap().mass)
        .collect();
    let md: Vec<f64> = (1..5)
        .map(|i| t.segments[i].inertial.unwrap().mass)
        .collect();
    for k in 0..3 {
        assert!((m[k] - md[k]).abs() < 1e-12, "segment {}", k + 1);
    }
    println!(
        "wheelchair thorax mass: built {:.3} kg (men), dataset {:.3} kg",
        m[3], md[3]
    );
    assert!((md[3] - 0.304 * 82.0).abs() < 1e-9);
}

/// The built trial goes unchanged through joint kinematics, the optimisation and the
/// inverse dynamics.
#[test]
fn gait_model_trial_is_accepted_by_kinematics_optimisation_and_dynamics() {
    let Some(t) = common::gait_trial() else {
        return;
    };
    let set = MarkerSet::bundled("toolbox-gait").unwrap();
    let markers = trajectories(&t, &GAIT_LABELS, &[]);
    let built = build_side(
        &markers,
        &set,
        Side::Right,
        &Options::default()
            .orientation(Orientation::Ics)
            .body_mass(90.0),
    )
    .unwrap();
    let trial = &built.trial;
    let jk = kid3d::natcoord::joints::joint_kinematics(trial).unwrap();
    let knee_max = jk[1].angles.iter().map(|a| a[0]).fold(f64::MIN, f64::max);
    let knee_ref = kid3d::natcoord::joints::joint_kinematics(&t).unwrap()[1]
        .angles
        .iter()
        .map(|a| a[0])
        .fold(f64::MIN, f64::max);
    println!(
        "peak knee flexion: model {:.1}°, dataset {:.1}°",
        knee_max.to_degrees(),
        knee_ref.to_degrees()
    );
    assert!((knee_max - knee_ref).abs().to_degrees() < 3.0);
    let solution = kid3d::mbo::multibody_optimisation(trial, kid3d::mbo::Chain::Sss).unwrap();
    assert!(solution.report.all_converged());
    for method in kid3d::invdyn::Method::ALL {
        let dynamics = kid3d::invdyn::inverse_dynamics(
            &solution.trial,
            method,
            &kid3d::invdyn::Options::default(),
        )
        .unwrap();
        assert_eq!(dynamics.joints.len(), 4);
        assert!(
            dynamics.joints[3]
                .moment
                .iter()
                .all(|m| m.iter().all(|x| x.is_finite()))
        );
    }
}
