//! The synthetic gait trial (`kid3d::synth`): determinism, exactness of its ground truth
//! against independent computations, and the committed files in `data/synthetic_gait/`.

use std::path::{Path, PathBuf};

use nalgebra::{Cholesky, Matrix3, SymmetricEigen, Vector3};

use kid3d::invdyn::{Method, Options, inverse_dynamics};
use kid3d::mat::{MatArray, load_trial, read_arrays};
use kid3d::natcoord::basis::q2tuv;
use kid3d::natcoord::joints::joint_kinematics;
use kid3d::synth::model::{GaitModel, State};
use kid3d::synth::subject::construct_q;
use kid3d::synth::{DEFAULT_SEED, SynthOptions, synthetic_gait, synthetic_gait_with};
use kid3d::{NaturalCoordinates, Trial};

fn data_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("data/synthetic_gait")
}

fn amax3(v: &[Vector3<f64>]) -> f64 {
    v.iter().map(|x| x.amax()).fold(0.0, f64::max)
}

fn q_diff(a: &[NaturalCoordinates], b: &[NaturalCoordinates]) -> f64 {
    a.iter()
        .zip(b)
        .flat_map(|(x, y)| {
            x.to_array()
                .into_iter()
                .zip(y.to_array())
                .map(|(p, q)| (p - q).abs())
        })
        .fold(0.0, f64::max)
}

#[test]
fn deterministic_and_seed_only_changes_the_measurement() {
    let a = synthetic_gait(DEFAULT_SEED);
    let b = synthetic_gait(DEFAULT_SEED);
    assert_eq!(a, b, "same seed, same trial and truth");
    let c = synthetic_gait(DEFAULT_SEED + 1);
    assert_eq!(
        a.truth.segments, c.truth.segments,
        "truth does not depend on the seed"
    );
    assert_eq!(a.truth.joints, c.truth.joints);
    assert_ne!(a.trial.segments[3].markers, c.trial.segments[3].markers);
    // four cycles of 1.1 s on average, a heel strike at both ends
    assert_eq!(a.trial.n_frames(), 441);
    assert_eq!(a.truth.time[440], 4.4);
    assert_eq!(a.truth.heel_strikes.len(), 5);
    assert_eq!((a.truth.heel_strikes[0], a.truth.heel_strikes[4]), (0, 440));
    let markers: Vec<usize> = a
        .trial
        .segments
        .iter()
        .map(|s| s.markers.n_markers)
        .collect();
    assert_eq!(markers, [0, 3, 4, 3, 4], "the toolbox's gait marker counts");
}

#[test]
fn joint_kinematics_of_the_true_trial_gives_the_design_angles() {
    let s = synthetic_gait(DEFAULT_SEED);
    let jk = joint_kinematics(&s.true_trial()).unwrap();
    for (j, k) in jk.iter().enumerate() {
        let truth = &s.truth.joints[j + 1];
        for (frame, (got, exact)) in k.angles.iter().zip(&truth.angles).enumerate() {
            let e = (got - exact).amax();
            assert!(
                e < 1e-10,
                "joint {} frame {frame}: angle error {e:e}",
                j + 1
            );
        }
        let d = amax3(&k.displacements);
        assert!(
            d < 1e-10,
            "joint {}: displacement {d:e} (exactly zero by design)",
            j + 1
        );
    }
    // the angles are gait-like: hip flexion, knee flexion (θ1 < 0), ankle ranges in degrees
    let range = |j: usize, c: usize| {
        let a = &s.truth.joints[j].angles;
        let deg = a.iter().map(|v| v[c].to_degrees());
        (
            deg.clone().fold(f64::INFINITY, f64::min),
            deg.fold(f64::NEG_INFINITY, f64::max),
        )
    };
    let (lo, hi) = range(3, 0);
    assert!(lo < -3.0 && hi > 30.0, "hip flexion {lo}..{hi}");
    let (lo, hi) = range(2, 0);
    assert!(lo < -58.0 && hi > -6.0, "knee θ1 {lo}..{hi}");
    let (lo, hi) = range(1, 0);
    assert!(lo < -10.0 && hi > 10.0, "ankle θ1 {lo}..{hi}");
}

#[test]
fn the_trial_holds_several_cycles_that_differ_from_stride_to_stride() {
    let model = GaitModel::standard();
    let s = synthetic_gait(DEFAULT_SEED);
    let hs = &s.truth.heel_strikes;
    assert!(hs.len() >= 4, "at least three cycles: {hs:?}");
    // the heel strikes are where the model's phase wraps, and the gait clock is exact there
    for (c, (&k, t)) in hs.iter().zip(model.heel_strikes()).enumerate() {
        assert!(
            (s.truth.time[k] - t).abs() <= 0.005 + 1e-12,
            "cycle {c}: {k} vs {t}"
        );
        let tau = model.clock(t)[0];
        assert!((tau - c as f64 * model.motion.period).abs() < 1e-12);
    }
    // stride times vary by a few per cent ...
    let strides: Vec<f64> = model
        .heel_strikes()
        .windows(2)
        .map(|w| w[1] - w[0])
        .collect();
    let (lo, hi) = strides
        .iter()
        .fold((f64::MAX, f64::MIN), |(l, h), &x| (l.min(x), h.max(x)));
    assert!(hi - lo > 0.02 && hi - lo < 0.1, "stride times {strides:?}");
    // ... and so do the curves: the knee's peak flexion and the peak knee moment per cycle
    let per_cycle = |f: &dyn Fn(usize) -> f64| -> Vec<f64> {
        hs.windows(2)
            .map(|w| (w[0]..w[1]).map(f).fold(f64::MIN, f64::max))
            .collect()
    };
    let flexion = per_cycle(&|k| -s.truth.joints[2].angles[k][0].to_degrees());
    let moment = per_cycle(&|k| s.truth.joints[2].moment[k].norm());
    let spread = |v: &[f64]| {
        v.iter().copied().fold(f64::MIN, f64::max) - v.iter().copied().fold(f64::MAX, f64::min)
    };
    eprintln!(
        "stride times {strides:.3?}; peak knee flexion {flexion:.2?}°; peak |M| {moment:.1?} N m"
    );
    assert!(spread(&flexion) > 0.5, "peak flexion per cycle {flexion:?}");
    assert!(
        spread(&moment) > 0.5,
        "peak knee moment per cycle {moment:?}"
    );
}

#[test]
fn the_true_joints_are_the_uhs_models_universal_ankle_and_hinge_knee() {
    // What UHS constrains, on the true Q of every frame with the segments' own (constant)
    // geometry: w_shank · u_foot = cos β_shank (universal ankle), w_thigh · v_shank =
    // L_shank cos α_thigh and w_thigh · u_shank = cos β_thigh (hinge knee); and the JCS
    // angles those leave fixed are constant in the truth.
    use kid3d::natcoord::basis::SegmentParameters;
    let s = synthetic_gait(DEFAULT_SEED);
    let q = |i: usize| &s.truth.segments[i].q;
    let shank = SegmentParameters::from_q(&q(2)[0]);
    let thigh = SegmentParameters::from_q(&q(3)[0]);
    let mut worst = 0.0_f64;
    for k in 0..s.trial.n_frames() {
        let (foot, sh, th) = (&q(1)[k], &q(2)[k], &q(3)[k]);
        worst = worst
            .max((sh.w.dot(&foot.u) - shank.cos_beta).abs())
            .max((th.w.dot(&sh.v()) - shank.length * thigh.cos_alpha).abs())
            .max((th.w.dot(&sh.u) - thigh.cos_beta).abs());
    }
    assert!(
        worst < 1e-13,
        "UHS constraints off by {worst:e} on the true Q"
    );
    let (a2, k2, k3) = kid3d::synth::model::uhs_joint_angles(&GaitModel::standard().subject);
    for (j, c, value) in [(1, 1, a2), (2, 1, k2), (2, 2, k3)] {
        for a in &s.truth.joints[j].angles {
            assert!((a[c] - value).abs() < 1e-14, "joint {j} θ{}", c + 1);
        }
    }
    // the ankle's θ₂ = β_shank − 90° (16° of tibial torsion in the malleoli)
    assert!((a2.to_degrees() - (shank.angles()[1].to_degrees() - 90.0)).abs() < 1e-9);
}

#[test]
fn markers_without_noise_are_rigid_and_give_the_true_q() {
    let s = synthetic_gait(DEFAULT_SEED);
    let t = &s.truth;
    let n = t.time.len();
    for i in 1..=4 {
        let m = &t.segments[i].markers;
        for a in 0..m.n_markers {
            for b in a + 1..m.n_markers {
                let d0 = (m.frame(0)[a] - m.frame(0)[b]).norm();
                for k in 1..n {
                    let d = (m.frame(k)[a] - m.frame(k)[b]).norm();
                    assert!(
                        (d - d0).abs() < 1e-12,
                        "segment {i} markers {a},{b} frame {k}"
                    );
                }
            }
        }
    }
    // the guide's construction on the true markers gives the true Q
    let mut built: Vec<Vec<NaturalCoordinates>> = vec![Vec::new(); 5];
    for k in 0..n {
        let f = |i: usize| t.segments[i].markers.frame(k);
        let pelvis = construct_q(4, f(4), &Vector3::zeros());
        let (rhjc, _) = kid3d::synth::subject::hip_joint_centres(f(4));
        let thigh = construct_q(3, f(3), &rhjc);
        let shank = construct_q(2, f(2), &thigh.rd);
        let foot = construct_q(1, f(1), &shank.rd);
        for (i, q) in [(1, foot), (2, shank), (3, thigh), (4, pelvis)] {
            built[i].push(q);
        }
    }
    for (i, (b, truth)) in built.iter().zip(&t.segments).enumerate().skip(1) {
        let e = q_diff(b, &truth.q);
        assert!(
            e < 1e-12,
            "segment {i}: construction from true markers differs by {e:e}"
        );
    }
    // without artefact and noise the measured trial is the true one
    let clean = synthetic_gait_with(&SynthOptions {
        artefact_scale: 0.0,
        noise_sd: 0.0,
        ..SynthOptions::default()
    });
    for i in 0..=4 {
        let e = q_diff(&clean.trial.segments[i].q, &clean.truth.segments[i].q);
        assert!(e < 1e-12, "segment {i}: clean measured Q differs by {e:e}");
    }
}

#[test]
fn measured_markers_carry_artefact_and_noise_of_the_stated_size() {
    let s = synthetic_gait(DEFAULT_SEED);
    let rms = |i: usize| {
        let (a, b) = (
            &s.trial.segments[i].markers.positions,
            &s.truth.segments[i].markers.positions,
        );
        let sum: f64 = a.iter().zip(b).map(|(x, y)| (x - y).norm_squared()).sum();
        (sum / (3 * a.len()) as f64).sqrt()
    };
    let (foot, thigh) = (rms(1), rms(3));
    assert!(
        foot > 0.0005 && foot < 0.004,
        "foot artefact+noise RMS {foot}"
    );
    assert!(
        thigh > 0.003 && thigh < 0.015,
        "thigh artefact+noise RMS {thigh}"
    );
    assert!(thigh > 2.0 * foot, "the thigh's artefact is the largest");
}

#[test]
fn inertial_parameters_are_physical_and_in_the_tuv_frame() {
    let model = GaitModel::standard();
    let mut total = 0.0;
    for i in 1..=4 {
        let p = model.inertial(i);
        total += p.mass;
        assert!(p.mass > 0.0);
        assert_eq!(
            p.inertia,
            p.inertia.transpose(),
            "segment {i}: Is symmetric"
        );
        assert!(
            Cholesky::new(p.inertia).is_some(),
            "segment {i}: Is positive definite"
        );
        let e = SymmetricEigen::new(p.inertia).eigenvalues;
        for k in 0..3 {
            assert!(
                e[k] <= e[(k + 1) % 3] + e[(k + 2) % 3],
                "segment {i}: principal moments violate the triangle inequality"
            );
        }
    }
    // Dumas, Chèze & Verriest 2007: 1.2 + 4.8 + 12.3 + 14.2 % of 75 kg
    assert!((total - 0.325 * 75.0).abs() < 1e-12);
    assert!((model.inertial(3).mass - 9.225).abs() < 1e-12);
    // rC = rP + R rCs with R the toolbox's Tuv frame of the true Q
    let st = model.state(0.37);
    for i in 1..=4 {
        let s = &st.segments[i];
        let t = q2tuv(&s.q);
        let r: Matrix3<f64> = t.fixed_view::<3, 3>(0, 0).into_owned();
        assert!(
            (r - s.r).amax() < 1e-13,
            "segment {i}: dynamics frame is Tuv"
        );
        let c = s.q.rp + r * model.inertial(i).com;
        assert!((c - s.com).amax() < 1e-13, "segment {i}: centre of mass");
    }
}

#[test]
fn ground_wrench_and_force_plate_layout() {
    let s = synthetic_gait(DEFAULT_SEED);
    let model = GaitModel::standard();
    let bw = 75.0 * 9.81;
    let tr = &s.trial;
    let mut peak: f64 = 0.0;
    for k in 0..tr.n_frames() {
        let q = &tr.segments[0].q[k];
        assert_eq!(q.u, Vector3::x());
        assert_eq!(q.w, Vector3::z());
        let stance = model.phase(s.truth.time[k]) < 0.6;
        let (f, m) = (tr.grf_force[k], tr.grf_moment[k]);
        if stance && k > 0 && k < tr.n_frames() - 1 {
            assert!(f.y < 0.0, "frame {k}: the foot pushes down on the plate");
            assert_eq!(q.rp.y, 0.0, "centre of pressure on the plate surface");
            assert_eq!(
                (m.x, m.z),
                (0.0, 0.0),
                "only a free moment at the centre of pressure"
            );
            // under the foot: between the heel (calcaneus) and beyond the metatarsal heads
            let foot = s.truth.segments[1].markers.frame(k);
            let (heel_x, toe_x) = (foot[0].x, foot[1].x.max(foot[2].x));
            assert!(
                q.rp.x > heel_x - 0.01 && q.rp.x < toe_x + 0.08,
                "frame {k}: COP off the foot"
            );
        } else if !stance {
            assert_eq!(f, Vector3::zeros());
            assert_eq!(q.rp, Vector3::zeros(), "no contact: rP₀ zeros");
        }
        peak = peak.max(-f.y / bw);
    }
    assert!(
        (peak - 1.1).abs() < 0.02,
        "vertical peak {peak} body weights"
    );
}

/// States at `t + k h`, `k = −2..=2`.
fn stencil(model: &GaitModel, t: f64, h: f64) -> Vec<State> {
    (-2..=2).map(|k| model.state(t + k as f64 * h)).collect()
}

/// Total external force and moment about the ICS origin on segments `1..=top`, and the
/// rate of change of their linear and angular momentum about the origin from central finite
/// differences of positions and rotations only (step `h`).
fn momentum_balance(
    model: &GaitModel,
    st: &[State],
    top: usize,
    h: f64,
) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>, Vector3<f64>) {
    let g = model.gravity;
    let c = &st[2];
    // external wrench at t: gravity, the plate on the foot, the proximal joint on `top`
    let mut f = -c.force[0] + c.force[top];
    let mut m = c.segments[0].q.rp.cross(&(-c.force[0])) - c.moment[0]
        + c.segments[top].q.rp.cross(&c.force[top])
        + c.moment[top];
    for i in 1..=top {
        let w = g * model.inertial(i).mass;
        f += w;
        m += c.segments[i].com.cross(&w);
    }
    // momenta at t − h, t + h from differences at t − 2h..t + 2h
    let momenta = |k: usize| {
        let mut p = Vector3::zeros();
        let mut l = Vector3::zeros();
        for i in 1..=top {
            let p_i = model.inertial(i);
            let v = (st[k + 1].segments[i].com - st[k - 1].segments[i].com) / (2.0 * h);
            let r = st[k].segments[i].r;
            let dr = (st[k + 1].segments[i].r - st[k - 1].segments[i].r) / (2.0 * h);
            let wt = dr * r.transpose();
            let omega = Vector3::new(
                wt[(2, 1)] - wt[(1, 2)],
                wt[(0, 2)] - wt[(2, 0)],
                wt[(1, 0)] - wt[(0, 1)],
            ) / 2.0;
            let inertia = r * p_i.inertia * r.transpose();
            p += v * p_i.mass;
            l += st[k].segments[i].com.cross(&(v * p_i.mass)) + inertia * omega;
        }
        (p, l)
    };
    let (p0, l0) = momenta(1);
    let (p1, l1) = momenta(3);
    (f, (p1 - p0) / (2.0 * h), m, (l1 - l0) / (2.0 * h))
}

#[test]
fn exact_wrenches_satisfy_the_momentum_balance_by_finite_differences() {
    // 10 kHz central differences of the analytic positions and rotations only; tolerance
    // 1e-5 of the amplitude of the joint force (N) and moment (N m) of the chain's top joint
    let model = GaitModel::standard();
    let h = 1e-4;
    let times: Vec<f64> = (0..=110).map(|k| k as f64 * 0.01 + 0.0013).collect();
    for top in 1..=3 {
        let states: Vec<Vec<State>> = times.iter().map(|&t| stencil(&model, t, h)).collect();
        let f_amp = states
            .iter()
            .map(|s| s[2].force[top].norm())
            .fold(0.0, f64::max);
        let m_amp = states
            .iter()
            .map(|s| s[2].moment[top].norm())
            .fold(0.0, f64::max);
        let (mut ef, mut em) = (0.0_f64, 0.0_f64);
        for st in &states {
            let (f, dp, m, dl) = momentum_balance(&model, st, top, h);
            ef = ef.max((f - dp).norm());
            em = em.max((m - dl).norm());
        }
        println!(
            "chain 1..={top}: force residual {ef:.2e} N of {f_amp:.0}, moment {em:.2e} N m of {m_amp:.0}"
        );
        assert!(
            ef < 1e-5 * f_amp,
            "chain 1..={top}: force balance off by {ef:e} N"
        );
        assert!(
            em < 1e-5 * m_amp,
            "chain 1..={top}: moment balance off by {em:e} N m"
        );
    }
}

fn max_rel_diff(a: &MatArray, b: &MatArray) -> f64 {
    assert_eq!(a.dims, b.dims);
    let scale = b
        .data
        .iter()
        .fold(0.0_f64, |m, x| m.max(x.abs()))
        .max(1e-300);
    a.data
        .iter()
        .zip(&b.data)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
        / scale
}

#[test]
fn committed_files_are_what_the_generator_makes() {
    let dir = data_dir();
    let s = synthetic_gait(DEFAULT_SEED);
    let loaded = load_trial(dir.join("Segment.mat"), dir.join("Joint.mat"))
        .expect("data/synthetic_gait: run `cargo run --release --example make_synthetic`");
    // bit-exact on the machine that wrote them; 1e-13 of each array's scale elsewhere
    // (the math library's sin/cos/ln may differ by an ulp)
    let trial_arrays = |t: &Trial| -> Vec<MatArray> {
        let mut v = Vec::new();
        for seg in &t.segments {
            v.push(MatArray::from_coordinates(&seg.q));
            v.push(MatArray::from_vectors3(&seg.markers.positions));
        }
        v.push(MatArray::from_vectors3(&t.grf_force));
        v.push(MatArray::from_vectors3(&t.grf_moment));
        v
    };
    let mut trial_exact = 0;
    for (k, (a, b)) in trial_arrays(&loaded)
        .iter()
        .zip(trial_arrays(&s.trial))
        .enumerate()
    {
        trial_exact += usize::from(a.bits_eq(&b));
        let e = max_rel_diff(a, &b);
        assert!(e < 1e-13, "trial array {k} differs by {e:e} (relative)");
    }
    println!("trial: {trial_exact} of 12 arrays bit-exact");
    for (a, b) in loaded.segments.iter().zip(&s.trial.segments) {
        assert_eq!(a.inertial, b.inertial);
    }
    let truth = read_arrays(dir.join("truth.mat")).unwrap();
    let expected = kid3d::synth::truth_arrays(&s);
    assert_eq!(truth.len(), expected.len(), "truth.mat variables");
    let mut bit_exact = 0;
    for (name, a) in &expected {
        let got = truth
            .get(name)
            .unwrap_or_else(|| panic!("truth.mat lacks {name}"));
        bit_exact += usize::from(got.bits_eq(a));
        let e = max_rel_diff(got, a);
        assert!(e < 1e-13, "truth.mat {name} differs by {e:e} (relative)");
    }
    println!(
        "truth.mat: {bit_exact} of {} arrays bit-exact",
        expected.len()
    );
    let total: u64 = ["Segment.mat", "Joint.mat", "truth.mat", "README.md"]
        .iter()
        .map(|f| std::fs::metadata(dir.join(f)).map(|m| m.len()).unwrap_or(0))
        .sum();
    assert!(total < 1_000_000, "data/synthetic_gait is {total} bytes");
}

#[test]
fn every_inverse_dynamics_method_recovers_the_exact_wrenches() {
    // true Q (no artefact), no filtering, 1 kHz: what is left is the central differences of
    // the methods (O(dt²)); the two frames at each end (one-sided differences) are skipped
    let s = synthetic_gait_with(&SynthOptions {
        rate: 1000.0,
        ..SynthOptions::default()
    });
    let trial = s.true_trial();
    let n = trial.n_frames();
    let options = Options::default().with_f(1000.0).with_fc(None);
    for method in Method::ALL {
        let id = inverse_dynamics(&trial, method, &options).unwrap();
        for j in 1..=3 {
            let truth = &s.truth.joints[j];
            let f_amp = amax3(&truth.force);
            let m_amp = amax3(&truth.moment);
            let (mut ef, mut em) = (0.0_f64, 0.0_f64);
            for k in 2..n - 2 {
                ef = ef.max((id.joints[j].force[k] - truth.force[k]).amax());
                em = em.max((id.joints[j].moment[k] - truth.moment[k]).amax());
            }
            println!(
                "{} joint {j}: force {:.2e} of {f_amp:.0} N, moment {:.2e} of {m_amp:.1} N m",
                method.name(),
                ef / f_amp,
                em / m_amp
            );
            assert!(
                ef < 1e-3 * f_amp,
                "{} joint {j}: force off by {ef} N",
                method.name()
            );
            assert!(
                em < 1e-3 * m_amp,
                "{} joint {j}: moment off by {em} N m",
                method.name()
            );
        }
    }
}
