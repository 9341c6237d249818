//! Regenerates `data/synthetic_gait/` (the synthetic gait trial of `kid3d::synth` for the
//! default seed at 100 Hz): `Segment.mat`, `Joint.mat` (the toolbox's format) and `truth.mat`.
//!
//! ```text
//! cargo run --release --example make_synthetic             # write the files
//! cargo run --release --example make_synthetic -- --report # print diagnostics only
//! cargo run --release --example make_synthetic -- --fit    # redo the design-time fit of
//!                                                          # the pelvis translation
//! ```
//!
//! `--fit` prints the least-squares coefficients of the pelvis translation that keep the
//! stance foot on the floor with little sliding (the values hard-coded in
//! `kid3d::synth::model::Motion::standard`): with the pelvis translation `p(t)` a Fourier
//! series, every foot point is `p(t) + f(t)` with `f` independent of `p`, so asking the
//! point under the heel (`0 ≤ s ≤ 0.45`) and the point under the metatarsal heads
//! (`0.1 ≤ s ≤ 0.6`) to stay still on the floor (`y = 0`) is linear in the coefficients.

use std::path::Path;

use nalgebra::{DMatrix, DVector, Vector3};

use kid3d::synth::jet::Fourier;
use kid3d::synth::model::{GaitModel, Motion};
use kid3d::synth::subject::Subject;
use kid3d::synth::{DEFAULT_SEED, synthetic_gait};

/// Harmonics of the fitted pelvis translation.
const HARMONICS: usize = 6;
/// Heel on the floor until this phase.
const HEEL_OFF: f64 = 0.45;
/// Forefoot on the floor from this phase.
const FOOT_FLAT: f64 = 0.1;
/// Point under the metatarsal heads (foot design frame).
const FOREFOOT: [f64; 3] = [0.13, -0.07, 0.0];
/// Minimum height of the heel, forefoot and toe points in swing (m).
const CLEARANCE: f64 = 0.012;
/// Weight on the harmonics of the pelvis translation (times the harmonic order `k`).
const SMOOTHING: f64 = 1.0;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.iter().any(|a| a == "--fit") {
        fit();
        return Ok(());
    }
    report(&GaitModel::standard());
    if args.iter().any(|a| a == "--report") {
        return Ok(());
    }
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/synthetic_gait");
    std::fs::create_dir_all(&dir)?;
    let s = synthetic_gait(DEFAULT_SEED);
    kid3d::synth::save(&s, &dir)?;
    for f in ["Segment.mat", "Joint.mat", "truth.mat"] {
        let len = std::fs::metadata(dir.join(f))?.len();
        println!("wrote {} ({len} bytes)", dir.join(f).display());
    }
    Ok(())
}

/// Foot points (heel, forefoot, toe) relative to the pelvis translation, at `t`.
fn relative_points(model: &GaitModel, t: f64) -> [Vector3<f64>; 3] {
    let poses = model.design_poses(t);
    let g = &model.motion.ground;
    [g.cop_start, Vector3::from(FOREFOOT), g.cop_end].map(|p| poses[1].point(&p).p)
}

fn fit() {
    let standard = Motion::standard();
    let speed = standard.pelvis_position[0].slope;
    let mut motion = standard;
    for c in &mut motion.pelvis_position {
        *c = Fourier::metres(&[0.0], 0.0);
    }
    let model = GaitModel::new(Subject::standard(), motion);
    let period = model.motion.period;
    let toe_off = model.motion.toe_off;
    let w = 2.0 * std::f64::consts::PI / period;
    let grid: Vec<f64> = (0..1000).map(|k| k as f64 / 1000.0).collect();
    let points: Vec<[Vector3<f64>; 3]> = grid
        .iter()
        .map(|s| relative_points(&model, s * period))
        .collect();
    let harmonics = |t: f64| -> Vec<f64> {
        (1..=HARMONICS)
            .flat_map(|k| {
                let (s, c) = (k as f64 * w * t).sin_cos();
                [c, s]
            })
            .collect()
    };
    let nh = 2 * HARMONICS;
    println!("pelvis speed {speed} m/s (fixed); smoothing weight {SMOOTHING} x harmonic order");
    for axis in 0..3 {
        // unknowns: [constant, harmonics..., X_heel, X_forefoot] (y: the floor is y = 0,
        // no X_*; x, z: the constant is fixed to zero, the contact positions free)
        let extra = if axis == 1 { 0 } else { 2 };
        let nu = 1 + nh + extra;
        let mut rows: Vec<Vec<f64>> = Vec::new();
        let mut rhs: Vec<f64> = Vec::new();
        for (s, f) in grid.iter().zip(&points) {
            let t = s * period;
            for (p, active) in [(0, *s <= HEEL_OFF), (1, *s >= FOOT_FLAT && *s <= toe_off)] {
                if !active {
                    continue;
                }
                let mut row = vec![0.0; nu];
                row[0] = if axis == 1 { 1.0 } else { 0.0 };
                row[1..1 + nh].copy_from_slice(&harmonics(t));
                if extra > 0 {
                    row[1 + nh + p] = -1.0;
                }
                rows.push(row);
                let trend = if axis == 0 { speed * t } else { 0.0 };
                rhs.push(-f[p][axis] - trend);
            }
        }
        let n_eq = rows.len();
        for k in 0..nh {
            let mut row = vec![0.0; nu];
            row[1 + k] = SMOOTHING * (k / 2 + 1) as f64;
            rows.push(row);
            rhs.push(0.0);
        }
        if axis != 1 {
            let mut row = vec![0.0; nu];
            row[0] = 1.0;
            rows.push(row);
            rhs.push(0.0);
        }
        // heights: swing clearance by an active set (points below CLEARANCE held at it)
        let mut held = vec![false; grid.len() * 3];
        let x = loop {
            let a = DMatrix::from_fn(rows.len(), nu, |i, j| rows[i][j]);
            let b = DVector::from_vec(rhs.clone());
            let x = a.svd(true, true).solve(&b, 1e-12).expect("SVD solve");
            if axis != 1 {
                break x;
            }
            let mut added = false;
            for (g, (s, f)) in grid.iter().zip(&points).enumerate() {
                if *s <= toe_off + 0.02 || *s >= 0.98 {
                    continue;
                }
                let t = s * period;
                let h: f64 = x[0]
                    + harmonics(t)
                        .iter()
                        .zip(&x.as_slice()[1..1 + nh])
                        .map(|(c, y)| c * y)
                        .sum::<f64>();
                for p in 0..3 {
                    if !held[3 * g + p] && h + f[p].y < CLEARANCE - 1e-6 {
                        held[3 * g + p] = true;
                        let mut row = vec![0.0; nu];
                        row[0] = 1.0;
                        row[1..1 + nh].copy_from_slice(&harmonics(t));
                        rows.push(row);
                        rhs.push(CLEARANCE - f[p].y);
                        added = true;
                    }
                }
            }
            if !added {
                break x;
            }
        };
        let a = DMatrix::from_fn(rows.len(), nu, |i, j| rows[i][j]);
        let b = DVector::from_vec(rhs.clone());
        let r = (&a * &x - &b).rows(0, n_eq).into_owned();
        let coeffs: Vec<String> = x.as_slice()[1..1 + nh]
            .iter()
            .map(|c| format!("{c:.4}"))
            .collect();
        println!(
            "axis {axis}: constant {:.4}; harmonics [{}]; contact points {:.4?}; \
             sliding/height residual RMS {:.4} m, max {:.4} m",
            x[0],
            coeffs.join(", "),
            &x.as_slice()[1 + nh..],
            (r.norm_squared() / n_eq as f64).sqrt(),
            r.amax()
        );
    }
}

fn report(model: &GaitModel) {
    let period = model.motion.period;
    println!("segment lengths and masses:");
    for i in 1..=4 {
        let p = model.inertial(i);
        println!(
            "  {:6} L = {:.4} m, m = {:.3} kg, rCs = {:.4?}",
            model.subject.segments[i].name,
            model.subject.length(i),
            p.mass,
            p.com.as_slice()
        );
    }
    println!(
        "phase  heel(x,y)        forefoot(x,y)    pitch  roll   cop_x   Fy/BW  ankle_Mz knee_Mz hip_Mz"
    );
    let bw = model.subject.mass * 9.81;
    let mut min_clear = f64::INFINITY;
    for k in 0..=50 {
        let s = k as f64 / 50.0;
        let t = s * period;
        let st = model.state(t);
        let poses = model.design_poses(t);
        let heel = poses[1].point(&model.motion.ground.cop_start).p;
        let fore = poses[1].point(&Vector3::from(FOREFOOT)).p;
        let r = poses[1].rot.r;
        let pitch = r[(1, 0)].atan2(r[(0, 0)]).to_degrees();
        let roll = (-r[(1, 2)]).atan2(r[(1, 1)]).to_degrees();
        if s > model.motion.toe_off + 0.02 && s < 0.98 {
            min_clear = min_clear.min(heel.y.min(fore.y));
        }
        println!(
            "{s:5.2}  ({:6.3},{:6.3})  ({:6.3},{:6.3})  {pitch:6.1} {roll:6.1} {:7.3} {:6.2} {:8.1} {:7.1} {:7.1}",
            heel.x,
            heel.y,
            fore.x,
            fore.y,
            st.segments[0].q.rp.x,
            -st.force[0].y / bw,
            st.moment[1].z,
            st.moment[2].z,
            st.moment[3].z
        );
    }
    println!("minimum swing clearance of the heel/forefoot points: {min_clear:.3} m");
}
