//! Inverse dynamics against the toolbox's outputs: `gait_VE/HM/WQ/GC` and `gait_MQ4` with
//! `Compat::Toolbox2016`, the corrected `gait_*fix` with the default options. Every array of
//! each file is checked (an array this test does not know is a failure):
//! max abs error ≤ 1e-8 · max(1, max |reference|).

mod common;

use std::collections::BTreeMap;

use kid3d::Trial;
use kid3d::invdyn::hm::{pseudo_inertia, wrench_matrix};
use kid3d::invdyn::{Expression, InverseDynamics, Method, Options, inverse_dynamics};
use kid3d::mat::MatArray;
use kid3d::natcoord::fields::segment_frames;
use kid3d::rigid::Compat;
use nalgebra::{Matrix3x4, Matrix4, SMatrix};

const TOL: f64 = 1e-8;

fn flat<const R: usize, const C: usize>(x: &[SMatrix<f64, R, C>]) -> Vec<f64> {
    x.iter().flat_map(|m| m.iter().copied()).collect()
}

/// 4×4 matrices from their top three rows (the fourth row of `W` and `H` is zero).
fn homogeneous(x: &[Matrix3x4<f64>]) -> Vec<Matrix4<f64>> {
    x.iter()
        .map(|m| {
            let mut h = Matrix4::zeros();
            h.fixed_view_mut::<3, 4>(0, 0).copy_from(m);
            h
        })
        .collect()
}

/// `(kind, MATLAB index, field)` of `<dataset>__<step>__<Kind><index>__<field>`.
fn parse(name: &str) -> (String, usize, String) {
    let parts: Vec<&str> = name.split("__").collect();
    let (kind_idx, field) = (parts[parts.len() - 2], parts[parts.len() - 1]);
    let split = kind_idx
        .find(|c: char| c.is_ascii_digit())
        .expect("indexed name");
    (
        kind_idx[..split].to_string(),
        kind_idx[split..].parse().expect("index"),
        field.to_string(),
    )
}

/// What `id` computed for the array `name` (MATLAB indices), if anything.
fn computed(id: &InverseDynamics, trial: &Trial, name: &str) -> Option<Vec<f64>> {
    let (kind, i, field) = parse(name);
    let k = i - 1;
    match kind.as_str() {
        "Joint" => {
            let j = id.joints.get(k)?;
            match field.as_str() {
                "F" => Some(flat(&j.force)),
                "M" => Some(flat(&j.moment)),
                "Fj" => Some(flat(&j.force_jcs)),
                "Mj" => Some(flat(&j.moment_jcs)),
                // Φ at the ICS origin, from the wrench at the distal segment's rP
                "phi" => {
                    let rp = id.segments[k].rp();
                    let phi: Vec<Matrix4<f64>> = (0..rp.len())
                        .map(|f| wrench_matrix(&j.force[f], &j.moment[f], &rp[f]))
                        .collect();
                    Some(flat(&phi))
                }
                _ => None,
            }
        }
        "Segment" => {
            if field == "Js" {
                let p = trial.segments[k].inertial.as_ref()?;
                return Some(
                    pseudo_inertia(p, id.options.compat)
                        .iter()
                        .copied()
                        .collect(),
                );
            }
            if field == "q" && k == 0 {
                let f = segment_frames(&trial.segments[0].q, 0, id.options.compat).ok()?;
                return Some(flat(&f.q));
            }
            let s = id.segments.get(k)?;
            let v = match field.as_str() {
                "Omega" => flat(s.omega()?),
                "Alpha" => flat(s.alpha()?),
                "V" => flat(s.v()?),
                "A" => flat(s.a()?),
                "Euler" => flat(s.euler()?),
                "W" => flat(&homogeneous(s.w()?)),
                "H" => flat(&homogeneous(s.h()?)),
                "q" => flat(s.q()?),
                _ => return None,
            };
            (!v.is_empty()).then_some(v)
        }
        _ => None,
    }
}

fn check_all(refs: &BTreeMap<String, MatArray>, id: &InverseDynamics, trial: &Trial) {
    let mut check = common::Checker::new(TOL);
    for (name, want) in refs {
        match computed(id, trial, name) {
            Some(got) => check.array(name, &got, want),
            None => check.fail(format!("{name}: not computed")),
        }
    }
    assert!(check.checked() > 0, "no arrays checked");
    check.finish();
}

fn run(file: &str, method: Method, compat: Compat) {
    let (Some(refs), Some(trial)) = (common::reference(file), common::gait_trial()) else {
        return;
    };
    let options = Options::default().with_compat(compat);
    let id = inverse_dynamics(&trial, method, &options)
        .unwrap_or_else(|e| panic!("{file}: inverse dynamics failed: {e}"));
    check_all(&refs, &id, &trial);
}

#[test]
fn gait_ve_matches_toolbox() {
    run("gait_VE", Method::VE, Compat::Toolbox2016);
}

#[test]
fn gait_hm_matches_toolbox() {
    run("gait_HM", Method::HM, Compat::Toolbox2016);
}

#[test]
fn gait_wq_matches_toolbox() {
    run("gait_WQ", Method::WQ, Compat::Toolbox2016);
}

#[test]
fn gait_gc_matches_toolbox() {
    run("gait_GC", Method::GC, Compat::Toolbox2016);
}

#[test]
fn gait_vefix_matches_default() {
    run("gait_VEfix", Method::VE, Compat::Correct);
}

#[test]
fn gait_hmfix_matches_default() {
    run("gait_HMfix", Method::HM, Compat::Correct);
}

#[test]
fn gait_wqfix_matches_default() {
    run("gait_WQfix", Method::WQ, Compat::Correct);
}

#[test]
fn gait_gcfix_matches_default() {
    run("gait_GCfix", Method::GC, Compat::Correct);
}

#[test]
fn gait_mq4_matches_toolbox() {
    let (Some(refs), Some(trial)) = (common::reference("gait_MQ4"), common::gait_trial()) else {
        return;
    };
    let options = Options::default().with_compat(Compat::Toolbox2016);
    let id = inverse_dynamics(&trial, Method::HM, &options).expect("HM");
    let mut check = common::Checker::new(TOL);
    for (name, want) in &refs {
        let parts: Vec<&str> = name.split("__").collect();
        let expression = match parts[2] {
            "JCSnop" => Expression::JcsNonOrthogonal,
            "JCSorth" => Expression::JcsOrthogonal,
            "SCSprox" => Expression::ProximalScs,
            "SCSdist" => Expression::DistalScs,
            other => {
                check.fail(format!("{name}: unknown expression {other}"));
                continue;
            }
        };
        let (_, j, field) = parse(name);
        let (f, m) = id
            .express(&trial, j - 1, expression)
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        match field.as_str() {
            "Fj" => check.array(name, &flat(&f), want),
            "Mj" => check.array(name, &flat(&m), want),
            _ => check.fail(format!("{name}: not computed")),
        }
    }
    check.finish();
}

#[test]
fn wheelchair_runs_with_every_method() {
    let Some(trial) = common::wheelchair_trial() else {
        return;
    };
    for compat in [Compat::Correct, Compat::Toolbox2016] {
        for method in Method::ALL {
            let options = Options::default().with_compat(compat);
            let id = inverse_dynamics(&trial, method, &options)
                .unwrap_or_else(|e| panic!("wheelchair {method:?} {compat:?}: {e}"));
            for j in 1..=3 {
                let w = &id.joints[j];
                assert_eq!(w.force.len(), trial.n_frames());
                let finite = w
                    .force
                    .iter()
                    .chain(&w.moment)
                    .all(|v| v.iter().all(|x| x.is_finite()));
                assert!(
                    finite,
                    "wheelchair {method:?} {compat:?}: joint {j} not finite"
                );
            }
        }
    }
}
