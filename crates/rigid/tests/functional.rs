//! SCoRE and SARA on synthetic motion built by construction: a known centre (a known axis),
//! segment poses about it, with and without noise; against a slow normal-equations oracle;
//! and the errors for poor excitation and bad input.
//!
//! The comparison with the toolbox's own outputs (`gait_FUNC.mat`) is the facade test
//! `tests/functional_reference.rs`.

use kid3d_rigid::functional::{
    AxisOfRotation, AxisSign, FunctionalError, SaraOptions, ScoreOptions, SegmentRole, sara,
    sara_with, score, score_with,
};
use kid3d_synth::rng::SplitMix64;
use nalgebra::{
    Isometry3, Matrix4, Matrix6, Point3, Translation3, UnitQuaternion, Vector3, Vector6,
};

/// Test-data draws on the project's generator.
struct Rng(SplitMix64);

impl Rng {
    fn new(seed: u64) -> Self {
        Self(SplitMix64::new(seed))
    }
    /// Uniform in [lo, hi).
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * (0.5 + 0.5 * self.0.symmetric())
    }
    fn vector(&mut self, half_width: f64) -> Vector3<f64> {
        Vector3::new(
            self.range(-half_width, half_width),
            self.range(-half_width, half_width),
            self.range(-half_width, half_width),
        )
    }
    fn normal_vector(&mut self, sigma: f64) -> Vector3<f64> {
        self.0.vector(sigma)
    }
    fn unit(&mut self) -> Vector3<f64> {
        self.normal_vector(1.0).normalize()
    }
    fn rotation(&mut self) -> UnitQuaternion<f64> {
        UnitQuaternion::from_scaled_axis(self.unit() * self.range(0.0, std::f64::consts::PI))
    }
}

/// A pose of segment i that wanders over the trial (smooth, large rotations).
fn wandering_pose(rng: &mut Rng, n: usize) -> Vec<Isometry3<f64>> {
    let (r0, w, p0, v) = (
        rng.rotation(),
        rng.normal_vector(0.02),
        rng.vector(1.0),
        rng.vector(0.01),
    );
    (0..n)
        .map(|f| {
            let f = f as f64;
            Isometry3::from_parts(
                Translation3::from(p0 + v * f),
                r0 * UnitQuaternion::from_scaled_axis(w * f),
            )
        })
        .collect()
}

/// Adds independent noise to a pose: a rotation of RMS `sigma_rot` (rad) per axis and a
/// translation of RMS `sigma_pos` (m) per coordinate.
fn noisy(rng: &mut Rng, pose: &Isometry3<f64>, sigma_rot: f64, sigma_pos: f64) -> Matrix4<f64> {
    let rot = UnitQuaternion::from_scaled_axis(rng.normal_vector(sigma_rot));
    let mut p = *pose;
    p.rotation = rot * p.rotation;
    p.translation.vector += rng.normal_vector(sigma_pos);
    p.to_homogeneous()
}

/// A ball-joint motion: random centre (`ci` in segment i, `cj` in segment j), segment i
/// wandering, the relative rotation a random 3-D trajectory of amplitudes 10–40° per axis.
struct Ball {
    ci: Vector3<f64>,
    cj: Vector3<f64>,
    pi: Vec<Isometry3<f64>>,
    pj: Vec<Isometry3<f64>>,
}

fn ball(rng: &mut Rng, n: usize) -> Ball {
    let (ci, cj) = (rng.vector(0.5), rng.vector(0.5));
    let pi = wandering_pose(rng, n);
    let amp = Vector3::new(
        rng.range(0.17, 0.7),
        rng.range(0.17, 0.7),
        rng.range(0.17, 0.7),
    );
    let (phase, r0) = (rng.vector(3.0), rng.rotation());
    let pj = pi
        .iter()
        .enumerate()
        .map(|(f, pose_i)| {
            let t = std::f64::consts::TAU * f as f64 / n as f64;
            let rel = r0
                * UnitQuaternion::from_scaled_axis(Vector3::new(
                    amp.x * (t + phase.x).sin(),
                    amp.y * (2.0 * t + phase.y).sin(),
                    amp.z * (3.0 * t + phase.z).sin(),
                ));
            let rot = pose_i.rotation * rel;
            let centre = pose_i * Point3::from(ci);
            Isometry3::from_parts(Translation3::from(centre.coords - rot * cj), rot)
        })
        .collect();
    Ball { ci, cj, pi, pj }
}

/// A hinge: axis through `p` along `a` in segment i; segment j's frame is `offset` from segment
/// i's when the flexion angle is 0; flexion a random range within 10–90°.
struct Hinge {
    a: Vector3<f64>,
    p: Vector3<f64>,
    offset: Isometry3<f64>,
    pi: Vec<Isometry3<f64>>,
    pj: Vec<Isometry3<f64>>,
}

impl Hinge {
    /// The axis in segment j's frame: direction and the foot of the perpendicular from j's
    /// origin.
    fn in_j(&self) -> (Vector3<f64>, Vector3<f64>) {
        let inv = self.offset.inverse();
        let a = inv.rotation * self.a;
        let p = (inv * Point3::from(self.p)).coords;
        (a, p - p.dot(&a) * a)
    }
    /// The foot of the perpendicular from i's origin.
    fn foot_i(&self) -> Vector3<f64> {
        self.p - self.p.dot(&self.a) * self.a
    }
}

fn hinge(rng: &mut Rng, n: usize) -> Hinge {
    let (a, p) = (rng.unit(), rng.vector(0.5));
    let offset = Isometry3::from_parts(Translation3::from(rng.vector(0.5)), rng.rotation());
    let pi = wandering_pose(rng, n);
    let (lo, range) = (rng.range(-0.5, 0.5), rng.range(0.17, 1.4));
    let pj = pi
        .iter()
        .enumerate()
        .map(|(f, pose_i)| {
            let t = std::f64::consts::TAU * f as f64 / n as f64;
            let angle = lo + 0.5 * range * (1.0 - t.cos());
            let rot = UnitQuaternion::from_scaled_axis(a * angle);
            let about_axis = Translation3::from(p) * rot * Translation3::from(-p);
            pose_i * about_axis * offset
        })
        .collect();
    Hinge {
        a,
        p,
        offset,
        pi,
        pj,
    }
}

fn to_h(p: &[Isometry3<f64>]) -> Vec<Matrix4<f64>> {
    p.iter().map(|x| x.to_homogeneous()).collect()
}

/// Distance of point `q` from the line through `p` along unit `a`.
fn line_distance(q: &Vector3<f64>, p: &Vector3<f64>, a: &Vector3<f64>) -> f64 {
    let d = q - p;
    (d - d.dot(a) * a).norm()
}

/// Angle between two lines (sign-free), rad; `atan2` keeps it accurate near 0.
fn line_angle(u: &Vector3<f64>, v: &Vector3<f64>) -> f64 {
    u.cross(v).norm().atan2(u.dot(v).abs())
}

#[test]
fn score_recovers_centre_noiseless_to_1e_10() {
    let mut rng = Rng::new(1);
    for _ in 0..20 {
        let b = ball(&mut rng, 100);
        let (ti, tj) = (to_h(&b.pi), to_h(&b.pj));
        let c = score(&ti, &tj).unwrap();
        assert!((c.rc_i - b.ci).norm() < 1e-10, "{}", (c.rc_i - b.ci).norm());
        assert!((c.rc_j - b.cj).norm() < 1e-10, "{}", (c.rc_j - b.cj).norm());
        for (f, rc) in c.rc.iter().enumerate() {
            let truth = b.pi[f] * Point3::from(b.ci);
            assert!((rc - truth.coords).norm() < 1e-10);
        }
        assert!(c.residual_rms < 1e-12);
        assert!(c.conditioning() > 0.05, "{}", c.conditioning());
    }
}

/// 1 mm RMS noise on every coordinate of every pose and 0.5° RMS on every rotation axis
/// (both segments, independently), 200 frames, centres within ±0.5 m of the origins, relative
/// rotations of 10–40° amplitude per axis, 50 random trials. Measured (seeded, so exactly
/// reproducible): worst centre error 4.95 mm (mean 2.0 mm) in the segments' frames, worst RMS
/// over frames of the ICS error 7.6 mm (mostly the per-frame pose noise, 0.5° at up to 0.87 m);
/// asserted with margin at 7.5 mm, 3 mm mean, 10 mm.
#[test]
fn score_recovers_centre_with_noise() {
    let mut rng = Rng::new(2);
    let (mut worst, mut sum, mut worst_ics) = (0.0f64, 0.0, 0.0f64);
    let trials = 50;
    for _ in 0..trials {
        let b = ball(&mut rng, 200);
        let ti: Vec<_> =
            b.pi.iter()
                .map(|p| noisy(&mut rng, p, 0.0087, 1e-3))
                .collect();
        let tj: Vec<_> =
            b.pj.iter()
                .map(|p| noisy(&mut rng, p, 0.0087, 1e-3))
                .collect();
        let c = score(&ti, &tj).unwrap();
        let e = (c.rc_i - b.ci).norm().max((c.rc_j - b.cj).norm());
        worst = worst.max(e);
        sum += e;
        let ics: f64 =
            c.rc.iter()
                .zip(&b.pi)
                .map(|(rc, p)| (rc - (p * Point3::from(b.ci)).coords).norm_squared())
                .sum::<f64>()
                / c.rc.len() as f64;
        worst_ics = worst_ics.max(ics.sqrt());
    }
    println!(
        "SCoRE noise: worst {worst:.2e} m, mean {:.2e} m, worst ICS RMS {worst_ics:.2e} m",
        sum / trials as f64
    );
    assert!(worst < 7.5e-3, "worst centre error {worst}");
    assert!(sum / (trials as f64) < 3e-3);
    assert!(worst_ics < 1e-2);
}

fn check_hinge(aor: &AxisOfRotation, h: &Hinge, pi: &[Isometry3<f64>], tol: f64, tol_angle: f64) {
    let (aj, foot_j) = h.in_j();
    assert!(line_angle(&aor.a_i, &h.a) < tol_angle);
    assert!(line_angle(&aor.a_j, &aj) < tol_angle);
    // Same sign in both frames (they come from one singular vector).
    assert!(aor.a_i.dot(&h.a) * aor.a_j.dot(&aj) > 0.0);
    assert!(
        (aor.ra_i - h.foot_i()).norm() < tol,
        "{}",
        (aor.ra_i - h.foot_i()).norm()
    );
    assert!((aor.ra_j - foot_j).norm() < tol);
    for (f, (ra, a)) in aor.ra.iter().zip(&aor.a).enumerate() {
        let (p, axis) = (pi[f] * Point3::from(h.p), pi[f].rotation * h.a);
        assert!(line_distance(ra, &p.coords, &axis) < tol);
        assert!(line_angle(a, &axis) < tol_angle);
    }
}

#[test]
fn sara_recovers_axis_noiseless_to_1e_10() {
    let mut rng = Rng::new(3);
    for _ in 0..20 {
        let h = hinge(&mut rng, 100);
        let (ti, tj) = (to_h(&h.pi), to_h(&h.pj));
        let aor = sara(&ti, &tj).unwrap();
        check_hinge(&aor, &h, &h.pi, 1e-10, 1e-10);
        for a in &aor.a {
            assert!((a.norm() - 1.0).abs() < 1e-12);
        }
        assert!(aor.residual_rms < 1e-10, "{}", aor.residual_rms);
        // The exact hinge makes s₆ vanish.
        assert!(
            aor.singular_values[5] < 1e-12 * aor.singular_values[0],
            "{:?}",
            aor.singular_values
        );
    }
}

/// Same noise as the SCoRE test (1 mm, 0.5° RMS), 200 frames, flexion ranges of 10–80°, 50
/// random trials. Measured (seeded): worst axis angle 1.86° (mean 0.36°) in the segments'
/// frames, worst distance of `rAᵢ`, `rAⱼ` from the true axis 38 mm (mean 5.3 mm; the worst
/// cases are the 10° ranges); asserted with margin at 2.5°, 0.5° mean, 50 mm, 8 mm mean.
#[test]
fn sara_recovers_axis_with_noise() {
    let mut rng = Rng::new(4);
    let trials = 50;
    let (mut worst_angle, mut worst_dist, mut sum_angle, mut sum_dist) = (0.0f64, 0.0f64, 0.0, 0.0);
    for _ in 0..trials {
        let h = hinge(&mut rng, 200);
        let ti: Vec<_> =
            h.pi.iter()
                .map(|p| noisy(&mut rng, p, 0.0087, 1e-3))
                .collect();
        let tj: Vec<_> =
            h.pj.iter()
                .map(|p| noisy(&mut rng, p, 0.0087, 1e-3))
                .collect();
        let aor = sara(&ti, &tj).unwrap();
        let (aj, foot_j) = h.in_j();
        let angle = line_angle(&aor.a_i, &h.a).max(line_angle(&aor.a_j, &aj));
        let dist = line_distance(&aor.ra_i, &h.p, &h.a).max(line_distance(&aor.ra_j, &foot_j, &aj));
        worst_angle = worst_angle.max(angle);
        worst_dist = worst_dist.max(dist);
        sum_angle += angle;
        sum_dist += dist;
    }
    let (mean_angle, mean_dist) = (sum_angle / trials as f64, sum_dist / trials as f64);
    println!(
        "SARA noise: worst angle {:.3}°, mean {:.3}°; worst distance {worst_dist:.2e} m, mean {mean_dist:.2e} m",
        worst_angle.to_degrees(),
        mean_angle.to_degrees()
    );
    assert!(worst_angle.to_degrees() < 2.5);
    assert!(mean_angle.to_degrees() < 0.5);
    assert!(worst_dist < 5e-2);
    assert!(mean_dist < 8e-3);
}

/// The slow, obvious oracle: the normal equations `AᵀA x = Aᵀb` built frame by frame and
/// diagonalised by a symmetric eigen-decomposition (a different algorithm from the QR + SVD of
/// the implementation).
struct Oracle {
    s: Vector6<f64>,
    v: Matrix6<f64>,
    atb: Vector6<f64>,
}

fn oracle(ti: &[Matrix4<f64>], tj: &[Matrix4<f64>]) -> Oracle {
    let (mut ata, mut atb) = (Matrix6::zeros(), Vector6::zeros());
    for (a, b) in ti.iter().zip(tj) {
        for r in 0..3 {
            let row = Vector6::new(
                a[(r, 0)],
                a[(r, 1)],
                a[(r, 2)],
                -b[(r, 0)],
                -b[(r, 1)],
                -b[(r, 2)],
            );
            ata += row * row.transpose();
            atb += row * (b[(r, 3)] - a[(r, 3)]);
        }
    }
    let eig = ata.symmetric_eigen();
    let mut order: Vec<usize> = (0..6).collect();
    order.sort_by(|&x, &y| eig.eigenvalues[y].total_cmp(&eig.eigenvalues[x]));
    let s = Vector6::from_iterator(order.iter().map(|&k| eig.eigenvalues[k].max(0.0).sqrt()));
    let v = Matrix6::from_columns(
        &order
            .iter()
            .map(|&k| eig.eigenvectors.column(k))
            .collect::<Vec<_>>(),
    );
    Oracle { s, v, atb }
}

impl Oracle {
    fn solution(&self, rank: usize) -> Vector6<f64> {
        (0..rank).fold(Vector6::zeros(), |x, k| {
            x + self.v.column(k) * (self.v.column(k).dot(&self.atb) / (self.s[k] * self.s[k]))
        })
    }
}

#[test]
fn score_and_sara_match_the_normal_equations_oracle() {
    let mut rng = Rng::new(5);
    for _ in 0..20 {
        // General motion, neither a ball joint nor a hinge: each pose independent.
        let n = 30;
        let ti: Vec<_> = (0..n)
            .map(|_| {
                Isometry3::from_parts(Translation3::from(rng.vector(1.0)), rng.rotation())
                    .to_homogeneous()
            })
            .collect();
        let tj: Vec<_> = (0..n)
            .map(|_| {
                Isometry3::from_parts(Translation3::from(rng.vector(1.0)), rng.rotation())
                    .to_homogeneous()
            })
            .collect();
        let o = oracle(&ti, &tj);
        let c = score(&ti, &tj).unwrap();
        let aor = sara(&ti, &tj).unwrap();
        for k in 0..6 {
            assert!((c.singular_values[k] - o.s[k]).abs() < 1e-10 * o.s[0]);
        }
        let x = o.solution(6);
        assert!((c.rc_i - Vector3::new(x[0], x[1], x[2])).norm() < 1e-10);
        assert!((c.rc_j - Vector3::new(x[3], x[4], x[5])).norm() < 1e-10);
        let v6 = o.v.column(5);
        let (ai, aj) = (
            Vector3::new(v6[0], v6[1], v6[2]).normalize(),
            Vector3::new(v6[3], v6[4], v6[5]).normalize(),
        );
        let sign = ai.dot(&aor.a_i).signum();
        assert!((aor.a_i - sign * ai).norm() < 1e-9);
        assert!((aor.a_j - sign * aj).norm() < 1e-9);
        let x = o.solution(5);
        let (xi, xj) = (
            Vector3::new(x[0], x[1], x[2]),
            Vector3::new(x[3], x[4], x[5]),
        );
        assert!((aor.ra_i - (xi - xi.dot(&ai) * ai)).norm() < 1e-9);
        assert!((aor.ra_j - (xj - xj.dot(&aj) * aj)).norm() < 1e-9);
    }
}

/// SCoRE treats the two segments alike, and a change of the ICS moves only the ICS outputs.
#[test]
fn score_is_symmetric_and_invariant_to_the_ics() {
    let mut rng = Rng::new(6);
    let b = ball(&mut rng, 80);
    let ti: Vec<_> =
        b.pi.iter()
            .map(|p| noisy(&mut rng, p, 0.01, 2e-3))
            .collect();
    let tj: Vec<_> =
        b.pj.iter()
            .map(|p| noisy(&mut rng, p, 0.01, 2e-3))
            .collect();
    let c = score(&ti, &tj).unwrap();
    let swapped = score(&tj, &ti).unwrap();
    assert!((c.rc_i - swapped.rc_j).norm() < 1e-12);
    assert!((c.rc_j - swapped.rc_i).norm() < 1e-12);
    let g =
        Isometry3::from_parts(Translation3::new(3.0, -1.0, 2.0), rng.rotation()).to_homogeneous();
    let moved = |t: &[Matrix4<f64>]| t.iter().map(|m| g * m).collect::<Vec<_>>();
    let cg = score(&moved(&ti), &moved(&tj)).unwrap();
    assert!((c.rc_i - cg.rc_i).norm() < 1e-12);
    assert!((c.rc_j - cg.rc_j).norm() < 1e-12);
    for (a, b) in c.rc.iter().zip(&cg.rc) {
        assert!((g.transform_point(&Point3::from(*a)).coords - b).norm() < 1e-12);
    }
    assert!((c.residual_rms - cg.residual_rms).abs() < 1e-12);
}

#[test]
fn pure_translation_is_poor_excitation() {
    let mut rng = Rng::new(7);
    let (ri, rj) = (rng.rotation(), rng.rotation());
    let (ti, tj): (Vec<_>, Vec<_>) = (0..50)
        .map(|_| {
            (
                Isometry3::from_parts(Translation3::from(rng.vector(1.0)), ri).to_homogeneous(),
                Isometry3::from_parts(Translation3::from(rng.vector(1.0)), rj).to_homogeneous(),
            )
        })
        .unzip();
    match score(&ti, &tj) {
        Err(FunctionalError::PoorExcitation {
            method: "SCoRE",
            index: 6,
            ratio,
            singular_values,
            ..
        }) => {
            assert!(ratio < 1e-14, "{ratio}");
            assert!(singular_values[3] < 1e-14 * singular_values[0]);
        }
        other => panic!("expected PoorExcitation, got {other:?}"),
    }
    assert!(matches!(
        sara(&ti, &tj),
        Err(FunctionalError::PoorExcitation {
            method: "SARA",
            index: 5,
            ..
        })
    ));
}

/// A ball motion shrunk by `scale`: relative rotations of 0.001–0.004° (1e-4) and
/// 0.005–0.02° (5e-4), exact data otherwise.
#[test]
fn tiny_rotation_is_poor_excitation() {
    let mut rng = Rng::new(8);
    for scale in [1e-4, 5e-4] {
        let b = ball(&mut rng, 100);
        let pj: Vec<_> =
            b.pi.iter()
                .zip(&b.pj)
                .map(|(pi, pj)| {
                    let rel = (pi.inverse() * pj).rotation.scaled_axis() * scale;
                    let rot = pi.rotation * UnitQuaternion::from_scaled_axis(rel);
                    let centre = pi * Point3::from(b.ci);
                    Isometry3::from_parts(Translation3::from(centre.coords - rot * b.cj), rot)
                        .to_homogeneous()
                })
                .collect();
        let ti = to_h(&b.pi);
        let c = score(&ti, &pj);
        let a = sara(&ti, &pj);
        println!("scale {scale}: {c:?}\n    {a:?}");
        assert!(matches!(
            c,
            Err(FunctionalError::PoorExcitation { ratio, threshold, .. }) if ratio < threshold && threshold == 1e-3
        ));
        assert!(matches!(
            a,
            Err(FunctionalError::PoorExcitation { index: 5, .. })
                | Err(FunctionalError::AmbiguousAxis { .. })
        ));
        // Exact data, so a caller who lowers the threshold gets the centre back.
        let o = ScoreOptions::default().with_min_singular_ratio(1e-8);
        let c = score_with(&ti, &pj, &o).unwrap();
        assert!((c.rc_i - b.ci).norm() < 1e-9);
    }
}

#[test]
fn hinge_is_poor_excitation_for_score() {
    let mut rng = Rng::new(9);
    let h = hinge(&mut rng, 100);
    let (ti, tj) = (to_h(&h.pi), to_h(&h.pj));
    assert!(matches!(
        score(&ti, &tj),
        Err(FunctionalError::PoorExcitation {
            method: "SCoRE",
            ..
        })
    ));
}

/// Rotations of ±0.5 rad about each axis of segment i and the identity: symmetric, so
/// `s₄ = s₅ = s₆` and no axis is preferred.
#[test]
fn isotropic_motion_gives_ambiguous_axis() {
    let mut rels = vec![UnitQuaternion::identity()];
    for axis in [Vector3::x(), Vector3::y(), Vector3::z()] {
        for s in [0.5, -0.5] {
            rels.push(UnitQuaternion::from_scaled_axis(axis * s));
        }
    }
    let c = Vector3::new(0.1, 0.2, -0.3);
    let ti = vec![Matrix4::identity(); rels.len()];
    let tj: Vec<_> = rels
        .iter()
        .map(|r| Isometry3::from_parts(Translation3::from(c - r * c), *r).to_homogeneous())
        .collect();
    match sara(&ti, &tj) {
        Err(FunctionalError::AmbiguousAxis {
            gap,
            singular_values,
            ..
        }) => {
            assert!(gap < 1e-12);
            assert!(singular_values[5] > 0.1 * singular_values[0]);
        }
        other => panic!("expected AmbiguousAxis, got {other:?}"),
    }
    // SCoRE is well posed on the same motion.
    assert!((score(&ti, &tj).unwrap().rc_i - c).norm() < 1e-12);
}

#[test]
fn bad_input_is_rejected() {
    let mut rng = Rng::new(10);
    let b = ball(&mut rng, 10);
    let (ti, mut tj) = (to_h(&b.pi), to_h(&b.pj));
    assert_eq!(
        score(&ti, &tj[..9]).unwrap_err(),
        FunctionalError::LengthMismatch { ti: 10, tj: 9 }
    );
    assert_eq!(
        sara(&ti[..9], &tj).unwrap_err(),
        FunctionalError::LengthMismatch { ti: 9, tj: 10 }
    );
    assert_eq!(
        score(&ti[..2], &tj[..2]).unwrap_err(),
        FunctionalError::TooFewFrames {
            method: "SCoRE",
            needed: 3,
            got: 2
        }
    );
    assert_eq!(
        sara(&ti[..1], &tj[..1]).unwrap_err(),
        FunctionalError::TooFewFrames {
            method: "SARA",
            needed: 2,
            got: 1
        }
    );
    assert_eq!(
        score(&[], &[]).unwrap_err(),
        FunctionalError::TooFewFrames {
            method: "SCoRE",
            needed: 3,
            got: 0
        }
    );
    tj[7][(1, 3)] = f64::NAN;
    let nan = FunctionalError::NonFinite {
        segment: SegmentRole::J,
        frame: 7,
    };
    assert_eq!(score(&ti, &tj).unwrap_err(), nan);
    assert_eq!(sara(&ti, &tj).unwrap_err(), nan);
    assert_eq!(
        nan.to_string(),
        "non-finite element in the pose of segment j at frame 7"
    );
    let mut ti2 = ti.clone();
    ti2[4][(0, 0)] = f64::INFINITY;
    assert_eq!(
        score(&ti2, &tj).unwrap_err(),
        FunctionalError::NonFinite {
            segment: SegmentRole::I,
            frame: 4
        }
    );
    let tj = to_h(&b.pj);
    for bad in [f64::NAN, -1e-3, 1.0] {
        let o = ScoreOptions::default().with_min_singular_ratio(bad);
        assert!(matches!(
            score_with(&ti, &tj, &o),
            Err(FunctionalError::InvalidOption { .. })
        ));
        let o = SaraOptions::default().with_min_singular_ratio(bad);
        assert!(matches!(
            sara_with(&ti, &tj, &o),
            Err(FunctionalError::InvalidOption { .. })
        ));
    }
    for d in [Vector3::zeros(), Vector3::new(f64::NAN, 0.0, 1.0)] {
        for sign in [AxisSign::AlongIcs(d), AxisSign::AlongSegmentI(d)] {
            let o = SaraOptions::default().with_sign(sign);
            assert!(matches!(
                sara_with(&ti, &tj, &o),
                Err(FunctionalError::InvalidOption { name: "sign", .. })
            ));
        }
    }
}

/// The sign conventions: the default makes the largest component of `aᵢ` positive whatever
/// sign the axis was built with; the references override it; nothing else changes.
#[test]
fn sara_sign_conventions() {
    let mut rng = Rng::new(11);
    for _ in 0..10 {
        let h = hinge(&mut rng, 60);
        let (ti, tj) = (to_h(&h.pi), to_h(&h.pj));
        let aor = sara(&ti, &tj).unwrap();
        let k = aor.a_i.iamax();
        assert!(aor.a_i[k] > 0.0);
        let truth = if h.a[k] > 0.0 { h.a } else { -h.a };
        assert!((aor.a_i - truth).norm() < 1e-10);

        for d in [aor.a_i, -aor.a_i, rng.unit()] {
            let s = sara_with(
                &ti,
                &tj,
                &SaraOptions::default().with_sign(AxisSign::AlongSegmentI(d)),
            )
            .unwrap();
            assert!(s.a_i.dot(&d) >= 0.0);
            let flip = s.a_i.dot(&aor.a_i);
            assert!((flip.abs() - 1.0).abs() < 1e-12);
            assert!((s.a_j - flip * aor.a_j).norm() < 1e-12);
            assert!((s.a[5] - flip * aor.a[5]).norm() < 1e-12);
            assert_eq!(s.ra_i, aor.ra_i);
            assert_eq!(s.ra, aor.ra);

            let s = sara_with(
                &ti,
                &tj,
                &SaraOptions::default().with_sign(AxisSign::AlongIcs(d)),
            )
            .unwrap();
            assert!(s.a.iter().map(|a| a.dot(&d)).sum::<f64>() >= 0.0);
            assert_eq!(s.ra_j, aor.ra_j);
        }
    }
}
