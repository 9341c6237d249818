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
    if args.iter().any(|a| a == "--fit-ankle") {
        fit_ankle();
        return Ok(());
    }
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

/// The joint angles of the first design (before the universal ankle and hinge knee) that
/// differ from today's: the ankle's θ₁, θ₂, θ₃ and the knee's θ₂, θ₃ (degrees,
/// `[c₀, a₁, b₁, …]`).
const FIRST_DESIGN: [&[f64]; 5] = [
    &[
        1.43, 0.61, 7.12, -3.64, -5.14, -0.64, 1.40, 1.55, -0.48, -0.12, -0.78, 0.41, 0.10,
    ],
    &[-2.31, 0.97, 1.96, -0.60, -0.51, -0.05, 0.05],
    &[1.60, -0.46, -4.90, 1.15, 0.66, 1.50, -0.53, 0.06, -0.32],
    &[0.19, 1.18, 2.70, -0.13, -0.31, -0.16, -0.07],
    &[2.60, -2.33, -0.91, -2.63, 2.09, 0.26, 0.38],
];

/// The first design's motion (one cycle, no variation).
fn first_design(mut m: Motion) -> Motion {
    for (k, (j, c)) in [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2)]
        .into_iter()
        .enumerate()
    {
        m.angles[j][c] = Fourier::degrees(FIRST_DESIGN[k]);
    }
    m
}

/// Least-squares Fourier coefficients `[c₀, a₁, b₁, …]` (`h` harmonics) of samples `y` at the
/// phases `s` (one cycle).
fn fourier_fit(s: &[f64], y: &[f64], h: usize) -> Vec<f64> {
    let a = DMatrix::from_fn(s.len(), 1 + 2 * h, |i, j| {
        if j == 0 {
            1.0
        } else {
            let k = j.div_ceil(2) as f64 * 2.0 * std::f64::consts::PI * s[i];
            if j % 2 == 1 { k.cos() } else { k.sin() }
        }
    });
    let x = a
        .svd(true, true)
        .solve(&DVector::from_column_slice(y), 1e-12)
        .expect("SVD solve");
    x.iter().copied().collect()
}

/// `--fit-ankle`: with the ankle's θ₂ and the knee's θ₂, θ₃ now fixed (the universal ankle
/// and hinge knee of the UHS model), the ankle's θ₁ and θ₃ that give the foot's sole the
/// attitude it had in the first design (its normal, the foot's `Y` axis, in ICS; the yaw
/// about it is what changes), phase by phase (Newton on the two angles), fitted by Fourier
/// series: the coefficients hard-coded in `Motion::standard_for`.
fn fit_ankle() {
    let subject = Subject::standard();
    let mut new = Motion::standard_for(&subject);
    new.variation = kid3d::synth::model::Variation::NONE;
    new.cycles = 1;
    let old = first_design(new.clone());
    let old_model = GaitModel::new(subject.clone(), old);
    let period = new.period;
    let n = 400;
    let phases: Vec<f64> = (0..n).map(|k| k as f64 / n as f64).collect();
    let deg = 180.0 / std::f64::consts::PI;
    let mut theta = [Vec::new(), Vec::new()];
    let (mut a1, mut a3) = (0.0, 0.0);
    let mut worst = 0.0_f64;
    for (k, &s) in phases.iter().enumerate() {
        let t = s * period;
        let target = old_model.design_poses(t)[1].rot.r * Vector3::y();
        let base = &new.angles[0];
        if k == 0 {
            a1 = base[0].eval(t, period)[0];
            a3 = base[2].eval(t, period)[0];
        }
        let sole = |a1: f64, a3: f64| {
            let mut m = new.clone();
            m.angles[0][0] = Fourier::degrees(&[a1 * deg]);
            m.angles[0][2] = Fourier::degrees(&[a3 * deg]);
            GaitModel::new(subject.clone(), m).design_poses(t)[1].rot.r * Vector3::y()
        };
        for _ in 0..20 {
            let f = sole(a1, a3) - target;
            let h = 1e-7;
            let j1 = (sole(a1 + h, a3) - sole(a1 - h, a3)) / (2.0 * h);
            let j3 = (sole(a1, a3 + h) - sole(a1, a3 - h)) / (2.0 * h);
            let jac = nalgebra::Matrix3x2::from_columns(&[j1, j3]);
            let step =
                (jac.transpose() * jac).try_inverse().expect("regular") * (jac.transpose() * f);
            a1 -= step[0];
            a3 -= step[1];
            if step.norm() < 1e-13 {
                break;
            }
        }
        worst = worst.max((sole(a1, a3) - target).norm());
        theta[0].push(a1 * deg);
        theta[1].push(a3 * deg);
    }
    println!("sole normal matched to {worst:.1e} at worst");
    for (name, y, h) in [("ankle θ1", &theta[0], 12), ("ankle θ3", &theta[1], 8)] {
        let c = fourier_fit(&phases, y, h);
        let fitted: Vec<f64> = phases
            .iter()
            .map(|&s| Fourier::degrees(&c).eval(s * period, period)[0] * deg)
            .collect();
        let err = fitted
            .iter()
            .zip(y.iter())
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        let text: Vec<String> = c.iter().map(|x| format!("{x:.2}")).collect();
        println!("{name}: [{}] (fit within {err:.2}°)", text.join(", "));
    }
}

fn fit() {
    let standard = Motion::standard();
    let speed = standard.pelvis_position[0].slope;
    let mut motion = if std::env::var_os("KID3D_FIT_FIRST_DESIGN").is_some() {
        first_design(standard)
    } else {
        standard
    };
    // one cycle without stride variation: the fit is of the periodic design
    motion.variation = kid3d::synth::model::Variation::NONE;
    motion.cycles = 1;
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
    let (a2, k2, k3) = kid3d::synth::model::uhs_joint_angles(&model.subject);
    println!(
        "UHS-consistent joints: ankle θ2 = {:.2}°, knee θ2 = {:.2}°, θ3 = {:.2}°",
        a2.to_degrees(),
        k2.to_degrees(),
        k3.to_degrees()
    );
    let hs = model.heel_strikes();
    let strides: Vec<String> = hs
        .windows(2)
        .map(|w| format!("{:.3}", w[1] - w[0]))
        .collect();
    println!(
        "{} cycles, stride times (s): {}",
        model.motion.cycles,
        strides.join(" ")
    );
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
