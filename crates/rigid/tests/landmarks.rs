//! Tests of `kid3d_rigid::landmarks`: Sommer's published examples, exact rigid motions built
//! two independent ways, the degenerate motions with their analytic answers, invariance to
//! the units, missing landmarks, every error variant and the batch.

use kid3d_rigid::landmarks::{
    LandmarkError, LandmarkField, LandmarkInput, LandmarkKinematics, LandmarkTolerances,
    landmark_kinematics, landmark_kinematics_batch, landmark_kinematics_with,
};
use nalgebra::{Matrix3, Vector3};
use proptest::prelude::*;
use serde_json::Value;

type V3 = Vector3<f64>;

fn v(x: f64, y: f64, z: f64) -> V3 {
    V3::new(x, y, z)
}

fn skew(w: &V3) -> Matrix3<f64> {
    Matrix3::new(0.0, -w.z, w.y, w.z, 0.0, -w.x, -w.y, w.x, 0.0)
}

/// Rotation `exp(t w̃)` by Rodrigues' formula.
fn expm(w: &V3, t: f64) -> Matrix3<f64> {
    let th = w.norm() * t;
    if th == 0.0 {
        return Matrix3::identity();
    }
    let k = skew(&(w / w.norm()));
    Matrix3::identity() + th.sin() * k + (1.0 - th.cos()) * k * k
}

fn centroid(w: &[f64], r: &[V3]) -> V3 {
    let sw: f64 = w.iter().sum();
    r.iter().zip(w).map(|(r, f)| *f * r).sum::<V3>() / sw
}

/// Isotropy `27 det M / tr(M)³` recomputed here for the generators.
fn isotropy(w: &[f64], r: &[V3]) -> f64 {
    let rm = centroid(w, r);
    let sw: f64 = w.iter().sum();
    let x = r
        .iter()
        .zip(w)
        .map(|(r, f)| *f * (r - rm) * (r - rm).transpose())
        .sum::<Matrix3<f64>>()
        / sw;
    let m = Matrix3::from_diagonal_element(x.trace()) - x;
    27.0 * m.determinant() / m.trace().powi(3)
}

fn rms_radius(w: &[f64], r: &[V3]) -> f64 {
    let rm = centroid(w, r);
    let sw: f64 = w.iter().sum();
    (r.iter()
        .zip(w)
        .map(|(r, f)| *f * (r - rm).norm_squared())
        .sum::<f64>()
        / sw)
        .sqrt()
}

#[track_caller]
fn assert_close(what: &str, got: &V3, expected: &V3, scale: f64, rel: f64) {
    let err = (got - expected).norm();
    assert!(
        err <= rel * scale,
        "{what}: got {got:?}, expected {expected:?}, error {err:.3e} > {rel:.0e} × {scale:.3e}"
    );
}

// ---------------------------------------------------------------------------------------
// Exact rigid motion: reference point c0 with velocity v0, acceleration a0, jerk j0, and
// angular velocity ω, acceleration α, jerk ζ.
//
// A body point is r(t) = c(t) + R(t) b, Ṙ = W R with W = ω̃. Differentiating R^(n) = Dₙ R gives
// D₁ = W and Dₙ₊₁ = Ḋₙ + Dₙ W, so D₂ = Ẇ + W², D₃ = Ẅ + Ẇ W + W Ẇ + D₂ W, and the landmark
// fields are ṙ = v0 + D₁ (r − c0), r̈ = a0 + D₂ (r − c0), r⃛ = j0 + D₃ (r − c0).

#[derive(Debug, Clone, Copy)]
struct Motion {
    c0: V3,
    v0: V3,
    a0: V3,
    j0: V3,
    omega: V3,
    alpha: V3,
    zeta: V3,
}

impl Motion {
    fn operators(&self) -> (Matrix3<f64>, Matrix3<f64>, Matrix3<f64>) {
        let w = skew(&self.omega);
        let wd = skew(&self.alpha);
        let wdd = skew(&self.zeta);
        let d2 = wd + w * w;
        let d3 = wdd + wd * w + w * wd + d2 * w;
        (w, d2, d3)
    }

    fn vel(&self, r: &V3) -> V3 {
        self.v0 + self.operators().0 * (r - self.c0)
    }

    fn acc(&self, r: &V3) -> V3 {
        self.a0 + self.operators().1 * (r - self.c0)
    }

    fn jrk(&self, r: &V3) -> V3 {
        self.j0 + self.operators().2 * (r - self.c0)
    }

    fn sample(&self, r: &[V3]) -> (Vec<V3>, Vec<V3>, Vec<V3>) {
        (
            r.iter().map(|r| self.vel(r)).collect(),
            r.iter().map(|r| self.acc(r)).collect(),
            r.iter().map(|r| self.jrk(r)).collect(),
        )
    }

    fn kinematics(&self, w: &[f64], r: &[V3]) -> LandmarkKinematics {
        let (rd, rdd, rddd) = self.sample(r);
        landmark_kinematics(w, r, &rd, &rdd, &rddd).expect("valid input")
    }
}

/// Checks every output of a general motion (ω × α ≠ 0, η regular) against the motion,
/// computed by routes other than the library's.
fn check_general(m: &Motion, w: &[f64], r: &[V3], k: &LandmarkKinematics, rel: f64) {
    let rm = centroid(w, r);
    let rho = rms_radius(w, r);
    let (wt, d2, d3) = m.operators();
    let pt_scale = |p: &V3| (p - rm).norm() + rho;

    assert_close("centroid", &k.centroid, &rm, pt_scale(&rm), rel);
    assert_close("omega", &k.omega, &m.omega, m.omega.norm(), rel);
    assert_close("alpha", &k.alpha, &m.alpha, m.alpha.norm(), rel);
    assert_close("jerk", &k.jerk, &m.zeta, m.zeta.norm(), rel);

    // ISA from the reference point: (q − c0)⊥ = ω × v0 / |ω|², then slid to the foot of the
    // perpendicular from the centroid.
    let w2 = m.omega.norm_squared();
    let u = m.omega / w2.sqrt();
    let q0 = m.c0 + m.omega.cross(&m.v0) / w2;
    let q = q0 + u * u.dot(&(rm - q0));
    let isa = k.isa;
    assert_close("isa point", &isa.point, &q, pt_scale(&q), rel);
    let dir = isa.direction.expect("ISA direction exists");
    assert_close("isa direction", &dir.into_inner(), &u, 1.0, rel);
    let vq = m.vel(&q);
    assert_close(
        "isa sliding",
        &isa.sliding_velocity,
        &vq,
        vq.norm() + w2.sqrt() * rho,
        rel,
    );

    // IAP and IJP from the reference point.
    let r_iap = m.c0 - d2.lu().solve(&m.a0).unwrap();
    let iap = k.iap;
    assert_close("iap point", &iap.point, &r_iap, pt_scale(&r_iap), rel);
    assert_eq!(iap.value, V3::zeros());
    let r_ijp = m.c0 - d3.lu().solve(&m.j0).unwrap();
    let ijp = k.ijp;
    assert_close("ijp point", &ijp.point, &r_ijp, pt_scale(&r_ijp), rel);
    assert_eq!(ijp.value, V3::zeros());

    // Second-order screw with the notes' formulas (through the IAP).
    let big = m.omega.cross(&m.alpha) / w2;
    let t = big / big.norm();
    let d = t.dot(&(d2 * (r_iap - q))) / t.dot(&(d2 * u));
    let c = q + d * u;
    let sd = u.dot(&vq);
    let s2 = t.dot(&(wt * d2 * (c - r_iap))) / w2 - sd * big.norm() / w2.sqrt();
    let so = k.second_order.expect("second-order axis exists");
    assert_close("Omega", &so.omega, &big, big.norm(), rel);
    let central = so.central_point.expect("central point exists");
    assert_close("central point", &central, &c, pt_scale(&c), rel);
    assert_close(
        "second-order sliding",
        &so.sliding_velocity.expect("second-order sliding exists"),
        &(s2 * t),
        s2.abs() + vq.norm() + w2.sqrt() * rho,
        rel,
    );
}

fn arb_v3(lo: f64, hi: f64) -> impl Strategy<Value = V3> {
    prop::array::uniform3(lo..hi).prop_map(|a| v(a[0], a[1], a[2]))
}

fn arb_motion() -> impl Strategy<Value = Motion> {
    (
        arb_v3(-2.0, 2.0),
        arb_v3(-2.0, 2.0),
        arb_v3(-2.0, 2.0),
        arb_v3(-2.0, 2.0),
        arb_v3(-3.0, 3.0),
        arb_v3(-3.0, 3.0),
        arb_v3(-3.0, 3.0),
    )
        .prop_map(|(c0, v0, a0, j0, omega, alpha, zeta)| Motion {
            c0,
            v0,
            a0,
            j0,
            omega,
            alpha,
            zeta,
        })
}

/// `K ∈ 3..=8` landmarks in a box around an offset, weights in `[0.5, 2]`.
fn arb_landmarks() -> impl Strategy<Value = (Vec<f64>, Vec<V3>)> {
    (3usize..=8, arb_v3(-5.0, 5.0)).prop_flat_map(|(k, offset)| {
        (
            prop::collection::vec(0.5f64..2.0, k),
            prop::collection::vec(arb_v3(-1.0, 1.0).prop_map(move |p| p + offset), k),
        )
    })
}

/// Excludes nearly degenerate draws so that 1e-9 is a fair relative bound.
fn well_posed(m: &Motion, w: &[f64], r: &[V3]) -> bool {
    let (_, d2, d3) = m.operators();
    let (wn, an) = (m.omega.norm(), m.alpha.norm());
    isotropy(w, r) > 1e-2
        && wn > 0.2
        && an > 0.2
        && m.omega.cross(&m.alpha).norm() > 0.2 * wn * an
        && d2.determinant().abs() > 1e-2 * d2.norm().powi(3)
        && d3.determinant().abs() > 1e-2 * d3.norm().powi(3)
}

/// Scales lengths by `l` and time by `t`.
fn scaled(w: &[f64], r: &[V3], m: &Motion, l: f64, t: f64) -> LandmarkKinematics {
    let (rd, rdd, rddd) = m.sample(r);
    let sc = |x: &[V3], f: f64| x.iter().map(|x| x * f).collect::<Vec<_>>();
    landmark_kinematics(
        w,
        &sc(r, l),
        &sc(&rd, l / t),
        &sc(&rdd, l / (t * t)),
        &sc(&rddd, l / (t * t * t)),
    )
    .expect("valid input")
}

/// `b` must be `a` with lengths scaled by `l` and time by `t` (same special cases).
fn check_scaled(a: &LandmarkKinematics, b: &LandmarkKinematics, l: f64, t: f64, rel: f64) {
    let pt = |what: &str, x: &V3, y: &V3| {
        let s = (x - a.centroid).norm() + 1.0;
        assert_close(what, &(y / l), x, s, rel);
    };
    let vec = |what: &str, x: &V3, y: &V3, f: f64, s: f64| {
        assert_close(what, &(y / f), x, x.norm() + s, rel);
    };
    pt("centroid", &a.centroid, &b.centroid);
    // the data are O(1) in the original units, so 1 is their scale
    vec("omega", &a.omega, &b.omega, 1.0 / t, 1.0);
    vec("alpha", &a.alpha, &b.alpha, 1.0 / (t * t), 1.0);
    vec("jerk", &a.jerk, &b.jerk, 1.0 / (t * t * t), 1.0);
    assert_eq!(
        a.isa.direction.is_some(),
        b.isa.direction.is_some(),
        "ISA direction presence"
    );
    assert_eq!(
        a.second_order.is_some(),
        b.second_order.is_some(),
        "second-order presence"
    );
    assert_eq!(
        a.central_point().is_some(),
        b.central_point().is_some(),
        "central point presence"
    );
    pt("isa point", &a.isa.point, &b.isa.point);
    vec(
        "isa sliding",
        &a.isa.sliding_velocity,
        &b.isa.sliding_velocity,
        l / t,
        1.0,
    );
    if let (Some(x), Some(y)) = (a.isa_direction(), b.isa_direction()) {
        assert_close("isa direction", &y, &x, 1.0, 1e-9);
    }
    pt("iap point", &a.iap.point, &b.iap.point);
    vec("iap value", &a.iap.value, &b.iap.value, l / (t * t), 1.0);
    pt("ijp point", &a.ijp.point, &b.ijp.point);
    vec(
        "ijp value",
        &a.ijp.value,
        &b.ijp.value,
        l / (t * t * t),
        1.0,
    );
    if let (Some(x), Some(y)) = (a.second_order, b.second_order) {
        vec("Omega", &x.omega, &y.omega, 1.0 / t, 1.0);
    }
    if let (Some(x), Some(y)) = (a.central_point(), b.central_point()) {
        pt("central point", &x, &y);
    }
    if let (Some(x), Some(y)) = (
        a.second_order_sliding_velocity(),
        b.second_order_sliding_velocity(),
    ) {
        vec("Sd", &x, &y, l / t, 1.0);
    }
}

proptest! {
    // about half the draws are rejected by `well_posed`
    #![proptest_config(ProptestConfig {
        cases: 256,
        max_global_rejects: 8192,
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    #[test]
    fn exact_rigid_motion_recovers_every_output(m in arb_motion(), (w, r) in arb_landmarks()) {
        prop_assume!(well_posed(&m, &w, &r));
        let k = m.kinematics(&w, &r);
        check_general(&m, &w, &r, &k, 1e-9);
    }

    #[test]
    fn scale_invariance_random_motion(m in arb_motion(), (w, r) in arb_landmarks()) {
        prop_assume!(well_posed(&m, &w, &r));
        let a = m.kinematics(&w, &r);
        for (l, t) in [(1e-3, 1e3), (1e3, 1e-3), (1e-6, 1e2)] {
            check_scaled(&a, &scaled(&w, &r, &m, l, t), l, t, 1e-9);
        }
    }
}

/// A data field for `k` landmarks: arbitrary (non-rigid), all zero, or uniform.
fn arb_field(k: usize) -> impl Strategy<Value = Vec<V3>> {
    prop_oneof![
        prop::collection::vec(arb_v3(-1.0, 1.0), k),
        Just(vec![V3::zeros(); k]),
        arb_v3(-1.0, 1.0).prop_map(move |x| vec![x; k]),
    ]
}

fn all_finite(k: &LandmarkKinematics) -> bool {
    let mut vs = vec![
        k.centroid,
        k.omega,
        k.alpha,
        k.jerk,
        k.isa.point,
        k.isa.sliding_velocity,
        k.iap.point,
        k.iap.value,
        k.ijp.point,
        k.ijp.value,
    ];
    vs.extend(k.isa_direction());
    vs.extend(k.second_order_axis());
    vs.extend(k.central_point());
    vs.extend(k.second_order_sliding_velocity());
    vs.iter().all(|v| v.iter().all(|x| x.is_finite()))
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 512,
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    /// Arbitrary finite data, rigid or not, static or translating: an error or finite outputs,
    /// never NaN.
    #[test]
    fn arbitrary_data_never_gives_nan(
        (w, r, rd, rdd, rddd, scale) in (3usize..=6).prop_flat_map(|k| (
            prop::collection::vec(prop_oneof![Just(0.0), 0.1f64..3.0], k),
            prop::collection::vec(arb_v3(-1.0, 1.0), k),
            arb_field(k),
            arb_field(k),
            arb_field(k),
            prop_oneof![Just(1.0), Just(1e-9), Just(1e9)],
        ))
    ) {
        let sc = |x: &[V3]| x.iter().map(|x| x * scale).collect::<Vec<_>>();
        if let Ok(k) = landmark_kinematics(&w, &sc(&r), &sc(&rd), &sc(&rdd), &sc(&rddd)) {
            prop_assert!(all_finite(&k), "{k:?}");
        }
    }
}

// ---------------------------------------------------------------------------------------
// Independent oracle: R(t) = exp(t ω̃₁) exp(t ω̃₂) R0, c(t) cubic. Then ω = ω₁ + E₁ ω₂,
// α = ω₁ × E₁ω₂, ζ = ω₁ × (ω₁ × E₁ω₂), and the landmark derivatives follow from the
// product rule with Ė₁ = ω̃₁ E₁, Ė₂ = ω̃₂ E₂ (no use of the field formulas).

struct TwoSpin {
    w1: V3,
    w2: V3,
    r0: Matrix3<f64>,
    c: [V3; 4],
    body: Vec<V3>,
}

struct Sampled {
    r: Vec<V3>,
    rd: Vec<V3>,
    rdd: Vec<V3>,
    rddd: Vec<V3>,
    omega: V3,
    alpha: V3,
    zeta: V3,
}

impl TwoSpin {
    fn example() -> Self {
        let base = [
            v(0.3, -0.2, 0.1),
            v(-0.4, 0.5, 0.2),
            v(0.1, 0.3, -0.6),
            v(0.5, 0.4, 0.4),
            v(-0.2, -0.5, -0.1),
        ];
        Self {
            w1: v(0.7, -1.1, 0.4),
            w2: v(-0.3, 0.5, 1.6),
            r0: expm(&v(0.2, 0.9, -0.4), 1.0),
            c: [
                v(0.4, 1.2, -0.3),
                v(0.8, -0.2, 0.5),
                v(-0.6, 0.3, 0.9),
                v(0.2, -0.7, 0.1),
            ],
            body: base.to_vec(),
        }
    }

    fn at(&self, t: f64) -> Sampled {
        let (w1, w2) = (skew(&self.w1), skew(&self.w2));
        let p = expm(&self.w1, t);
        let q = expm(&self.w2, t) * self.r0;
        let (p1, p2, p3) = (w1 * p, w1 * w1 * p, w1 * w1 * w1 * p);
        let (q1, q2, q3) = (w2 * q, w2 * w2 * q, w2 * w2 * w2 * q);
        let rot = p * q;
        let rot1 = p1 * q + p * q1;
        let rot2 = p2 * q + 2.0 * p1 * q1 + p * q2;
        let rot3 = p3 * q + 3.0 * p2 * q1 + 3.0 * p1 * q2 + p * q3;
        let [c0, c1, c2, c3] = self.c;
        let c = c0 + c1 * t + c2 * t * t + c3 * t * t * t;
        let cd = c1 + 2.0 * c2 * t + 3.0 * c3 * t * t;
        let cdd = 2.0 * c2 + 6.0 * c3 * t;
        let cddd = 6.0 * c3;
        let e1w2 = p * self.w2;
        Sampled {
            r: self.body.iter().map(|b| c + rot * b).collect(),
            rd: self.body.iter().map(|b| cd + rot1 * b).collect(),
            rdd: self.body.iter().map(|b| cdd + rot2 * b).collect(),
            rddd: self.body.iter().map(|b| cddd + rot3 * b).collect(),
            omega: self.w1 + e1w2,
            alpha: self.w1.cross(&e1w2),
            zeta: self.w1.cross(&self.w1.cross(&e1w2)),
        }
    }

    /// The ISA at `t` as (point, unit direction), found from the exact velocity field.
    fn isa(&self, t: f64) -> (V3, V3) {
        let s = self.at(t);
        let w2 = s.omega.norm_squared();
        let q = s.r[0] + s.omega.cross(&s.rd[0]) / w2;
        (q, s.omega / w2.sqrt())
    }
}

#[test]
fn two_spin_oracle_rates_and_poles() {
    let ts = TwoSpin::example();
    let w = vec![1.0; ts.body.len()];
    for t in [0.0, 0.37, -1.2] {
        let s = ts.at(t);
        let k = landmark_kinematics(&w, &s.r, &s.rd, &s.rdd, &s.rddd).unwrap();
        assert_close("omega", &k.omega, &s.omega, s.omega.norm(), 1e-12);
        assert_close("alpha", &k.alpha, &s.alpha, s.alpha.norm(), 1e-12);
        assert_close("jerk", &k.jerk, &s.zeta, s.zeta.norm(), 1e-12);
        // velocity at the ISA point is along ω; acceleration and jerk vanish at the poles
        // (evaluated from the landmarks by the rigid-body relation relative to landmark 0,
        // with the known rates)
        let isa = k.isa;
        let v_at = s.rd[0] + s.omega.cross(&(isa.point - s.r[0]));
        assert_close("v at ISA", &v_at, &isa.sliding_velocity, v_at.norm(), 1e-12);
        assert!(v_at.cross(&s.omega).norm() <= 1e-12 * v_at.norm() * s.omega.norm());
        let beta = skew(&s.alpha) + skew(&s.omega) * skew(&s.omega);
        let iap = k.iap;
        let a_at = s.rdd[0] + beta * (iap.point - s.r[0]);
        assert!(a_at.norm() <= 1e-11 * s.rdd[0].norm(), "a at IAP {a_at:?}");
    }
}

#[test]
fn two_spin_oracle_second_order_axis_by_finite_differences() {
    let ts = TwoSpin::example();
    let w = vec![1.0; ts.body.len()];
    let t0 = 0.37;
    let s = ts.at(t0);
    let k = landmark_kinematics(&w, &s.r, &s.rd, &s.rdd, &s.rddd).unwrap();
    let so = k.second_order.unwrap();
    let (q, u) = ts.isa(t0);

    let h = 1e-4;
    let (qp, up) = ts.isa(t0 + h);
    let (qm, um) = ts.isa(t0 - h);
    let omega_fd = u.cross(&((up - um) / (2.0 * h)));
    assert_close("Omega (FD)", &so.omega, &omega_fd, omega_fd.norm(), 1e-6);

    // Foot on ISA(t0) of the common perpendicular with ISA(t0 ± h), and the signed distance
    // between the two lines along the common normal oriented as Ω.
    let foot_and_gap = |q2: V3, u2: V3, sign: f64| {
        let n = u.cross(&u2) * sign;
        let n = n / n.norm();
        let d = q2 - q;
        // q + λ u + μ n = q2 + κ u2 ⇒ take the component system in (u, u2, n)
        let m = Matrix3::from_columns(&[u, -u2, n]);
        let sol = m.lu().solve(&d).unwrap();
        (q + sol[0] * u, sol[2])
    };
    let (fp, gp) = foot_and_gap(qp, up, 1.0);
    let (fm, gm) = foot_and_gap(qm, um, -1.0);
    let c_fd = (fp + fm) / 2.0;
    assert_close(
        "central point (FD)",
        &so.central_point.expect("Ω ≠ 0"),
        &c_fd,
        1.0 + c_fd.norm(),
        1e-6,
    );
    let sdot_fd = (gp - gm) / (2.0 * h);
    let t_hat = so.omega / so.omega.norm();
    assert_close(
        "second-order sliding (FD)",
        &so.sliding_velocity.expect("Ω ≠ 0"),
        &(sdot_fd * t_hat),
        1.0 + sdot_fd.abs(),
        1e-6,
    );
}

// ---------------------------------------------------------------------------------------
// Special cases, each with its analytic answer.

fn tetra() -> (Vec<f64>, Vec<V3>) {
    (
        vec![1.0, 2.0, 0.5, 1.5, 1.0],
        vec![
            v(1.2, 0.1, -0.3),
            v(0.4, 1.3, 0.2),
            v(-0.5, 0.2, 1.1),
            v(0.3, -0.9, 0.6),
            v(0.9, 0.8, 1.0),
        ],
    )
}

fn base_motion() -> Motion {
    Motion {
        c0: v(0.3, -0.4, 0.8),
        v0: v(0.7, -1.3, 0.4),
        a0: v(-2.1, 0.6, 1.7),
        j0: v(3.3, -0.8, -1.9),
        omega: V3::zeros(),
        alpha: V3::zeros(),
        zeta: V3::zeros(),
    }
}

/// Unit-changed copies must give the same special case and scaled answers.
fn check_units(m: &Motion, w: &[f64], r: &[V3]) {
    let a = m.kinematics(w, r);
    for (l, t) in [(1e-3, 1e3), (1e3, 1e-3), (1e-6, 1e4)] {
        check_scaled(&a, &scaled(w, r, m, l, t), l, t, 1e-9);
    }
}

/// The acceleration pole as the listing computes it when `det β = 0` (its special cases 1 to
/// 4, written from the listing's branches with case 3's `/ w*w` read as `/ (w*w)`), from the
/// known rates and the mean acceleration: `(rIAP, rdd_at_IAP)`.
fn listing_iap(rm: &V3, am: &V3, omega: &V3, alpha: &V3) -> (V3, V3) {
    let (w, wd) = (omega.norm(), alpha.norm());
    if w == 0.0 && wd == 0.0 {
        // case 1: pure translation
        (*rm, *am)
    } else if w == 0.0 {
        // case 2: pure angular acceleration
        let e = alpha / wd;
        let sdd = e.dot(am);
        (rm + skew(alpha) * am / (wd * wd), sdd * e)
    } else if wd == 0.0 {
        // case 3: pure angular velocity
        let e = omega / w;
        let at = e.dot(am) * e;
        (rm + (am - at) / (w * w), at)
    } else {
        // case 4: ω parallel to α
        let e = alpha / wd;
        let at = e.dot(am) * e;
        let w2ia = Matrix3::identity() * (w * w) - skew(alpha);
        (rm + w2ia.lu().solve(&(am - at)).unwrap(), at)
    }
}

#[test]
fn pure_translation_has_the_listings_axis_and_poles() {
    // ω = α = ζ = 0: Sommer's special case, the ISA point at the centroid with the mean
    // (translation) velocity, the IAP at the centroid with the mean acceleration (case 1),
    // the uniform jerk field likewise; Ω needs |ω|² ≠ 0 and does not exist.
    let (w, r) = tetra();
    let m = base_motion();
    let k = m.kinematics(&w, &r);
    for (what, x, s) in [
        ("omega", k.omega, m.v0.norm()),
        ("alpha", k.alpha, m.a0.norm()),
        ("jerk", k.jerk, m.j0.norm()),
    ] {
        assert!(x.norm() <= 1e-14 * s, "{what} = {x:?}");
    }
    let rm = centroid(&w, &r);
    assert_close("isa point", &k.isa_point(), &rm, 1.0, 1e-15);
    assert_close(
        "isa sliding",
        &k.isa_sliding_velocity(),
        &m.v0,
        m.v0.norm(),
        1e-14,
    );
    let u = k
        .isa_direction()
        .expect("a translating body has a direction");
    assert_close("isa direction", &u, &(m.v0 / m.v0.norm()), 1.0, 1e-14);
    let (p, a) = listing_iap(&rm, &m.a0, &V3::zeros(), &V3::zeros());
    assert_close("iap point", &k.iap_point(), &p, 1.0, 1e-15);
    assert_close("iap value", &k.iap_acceleration(), &a, a.norm(), 1e-14);
    assert_close("ijp point", &k.ijp_point(), &rm, 1.0, 1e-15);
    assert_close("ijp value", &k.ijp_jerk(), &m.j0, m.j0.norm(), 1e-14);
    assert!(k.second_order.is_none());
    assert!(k.second_order_axis().is_none() && k.central_point().is_none());
    check_units(&m, &w, &r);

    // a body at rest: everything zero, the poles at the centroid, no direction, no NaN
    let zero = vec![V3::zeros(); r.len()];
    let k = landmark_kinematics(&w, &r, &zero, &zero, &zero).unwrap();
    assert_eq!(
        (k.omega, k.alpha, k.jerk),
        (V3::zeros(), V3::zeros(), V3::zeros())
    );
    assert_eq!(k.isa.point, k.centroid);
    assert_eq!(k.isa.sliding_velocity, V3::zeros());
    assert!(k.isa.direction.is_none());
    assert_eq!((k.iap.point, k.iap.value), (k.centroid, V3::zeros()));
    assert_eq!((k.ijp.point, k.ijp.value), (k.centroid, V3::zeros()));
    assert!(k.second_order.is_none());
}

#[test]
fn zero_omega_nonzero_alpha() {
    // ω = 0, α ≠ 0, ζ ≠ 0: the ISA is the listing's pure-translation answer (centroid, v̄);
    // a(r) = ā + α × (r − r̄) and r⃛(r) = j̄ + ζ × (r − r̄), both like a velocity screw: the
    // IAP is r̄ + α × ā / |α|² with (α̂·ā) α̂ left (the listing's case 2), the IJP
    // r̄ + ζ × j̄ / |ζ|² with (ζ̂·j̄) ζ̂ left.
    let (w, r) = tetra();
    let m = Motion {
        alpha: v(0.8, -1.7, 0.6),
        zeta: v(-0.5, 0.4, 1.3),
        ..base_motion()
    };
    let k = m.kinematics(&w, &r);
    let rm = centroid(&w, &r);
    let (vm, am, jm) = (m.vel(&rm), m.acc(&rm), m.jrk(&rm));
    assert!(k.omega.norm() <= 1e-14 * m.v0.norm());
    assert_close("alpha", &k.alpha, &m.alpha, m.alpha.norm(), 1e-12);
    assert_close("jerk", &k.jerk, &m.zeta, m.zeta.norm(), 1e-12);
    assert_close("isa point", &k.isa.point, &rm, 1.0, 1e-14);
    assert_close(
        "isa sliding",
        &k.isa.sliding_velocity,
        &vm,
        vm.norm(),
        1e-14,
    );
    assert!(k.second_order.is_none(), "Ω = ω × α / |ω|² needs ω ≠ 0");

    let e = m.alpha / m.alpha.norm();
    let iap = k.iap;
    let p = rm + m.alpha.cross(&am) / m.alpha.norm_squared();
    assert_close("iap point", &iap.point, &p, 1.0, 1e-12);
    assert_close("iap value", &iap.value, &(e.dot(&am) * e), am.norm(), 1e-12);
    assert_close("a at iap", &m.acc(&iap.point), &iap.value, am.norm(), 1e-12);
    let (lp, la) = listing_iap(&rm, &am, &V3::zeros(), &m.alpha);
    assert_close("iap point (listing)", &iap.point, &lp, 1.0, 1e-12);
    assert_close("iap value (listing)", &iap.value, &la, am.norm(), 1e-12);

    let h = m.zeta / m.zeta.norm();
    let ijp = k.ijp;
    let p = rm + m.zeta.cross(&jm) / m.zeta.norm_squared();
    assert_close("ijp point", &ijp.point, &p, 1.0, 1e-12);
    assert_close("ijp value", &ijp.value, &(h.dot(&jm) * h), jm.norm(), 1e-12);
    assert_close("j at ijp", &m.jrk(&ijp.point), &ijp.value, jm.norm(), 1e-12);
    check_units(&m, &w, &r);
}

#[test]
fn nonzero_omega_zero_alpha() {
    // ω ≠ 0 (|ω| = 2.5, so the listing's `/ w*w` would be visibly wrong), α = 0:
    // a(r) = ā − |ω|² (r − r̄)⊥, so the IAP is r̄ + ā⊥ / |ω|² with (u·ā) u left (case 3);
    // Ω = ω × α / |ω|² is the zero vector, and its axis (c, Ṡ) does not exist.
    let (w, r) = tetra();
    let omega = v(1.5, -2.0, 0.0);
    for zeta in [v(0.9, 0.3, -1.2), V3::zeros()] {
        let m = Motion {
            omega,
            zeta,
            ..base_motion()
        };
        let k = m.kinematics(&w, &r);
        let rm = centroid(&w, &r);
        let (am, jm) = (m.acc(&rm), m.jrk(&rm));
        let w2 = omega.norm_squared();
        let u = omega / w2.sqrt();
        assert_close("omega", &k.omega, &omega, 2.5, 1e-12);
        assert!(k.alpha.norm() <= 1e-13 * w2);
        assert_close("isa direction", &k.isa_direction().unwrap(), &u, 1.0, 1e-12);
        let so = k.second_order.expect("Ω is defined for ω ≠ 0");
        assert_eq!(so.omega, V3::zeros());
        assert!(so.central_point.is_none() && so.sliding_velocity.is_none());
        let iap = k.iap;
        let a_perp = am - u.dot(&am) * u;
        assert_close("iap point", &iap.point, &(rm + a_perp / w2), 1.0, 1e-12);
        assert_close("iap value", &iap.value, &(u.dot(&am) * u), am.norm(), 1e-12);
        assert_close("a at iap", &m.acc(&iap.point), &iap.value, am.norm(), 1e-12);
        let (lp, la) = listing_iap(&rm, &am, &omega, &V3::zeros());
        assert_close("iap point (listing)", &iap.point, &lp, 1.0, 1e-12);
        assert_close("iap value (listing)", &iap.value, &la, am.norm(), 1e-12);
        // α = 0 makes η = ζ̃ + ω̃³ = g̃ with g = ζ − |ω|² ω: the jerk field is itself a
        // screw field, its pole the line along g through r̄ + g × j̄ / |g|², (ĝ·j̄) ĝ left.
        let g = zeta - w2 * omega;
        let gh = g / g.norm();
        let ijp = k.ijp;
        let p = rm + g.cross(&jm) / g.norm_squared();
        assert_close("ijp point", &ijp.point, &p, 1.0, 1e-12);
        assert_close(
            "ijp value",
            &ijp.value,
            &(gh.dot(&jm) * gh),
            jm.norm(),
            1e-12,
        );
        assert_close("j at ijp", &m.jrk(&ijp.point), &ijp.value, jm.norm(), 1e-12);
        check_units(&m, &w, &r);
    }
}

#[test]
fn omega_parallel_to_alpha() {
    // α = λ ω: β u = 0 and, on the plane normal to u, β = α_u u× − |ω|², so the IAP is
    // r̄ + (α_u u × ā + |ω|² ā⊥) / (α_u² + |ω|⁴) with (u·ā) u left, the listing's case 4
    // r̄ + (|ω|² I − α̃)⁻¹ ā⊥; Ω = 0 and no second-order axis line.
    let (w, r) = tetra();
    let omega = v(0.6, 1.1, -1.4);
    for lambda in [-0.7, 1.9] {
        let m = Motion {
            omega,
            alpha: lambda * omega,
            zeta: v(0.2, -1.0, 0.5),
            ..base_motion()
        };
        let k = m.kinematics(&w, &r);
        let rm = centroid(&w, &r);
        let am = m.acc(&rm);
        let w2 = omega.norm_squared();
        let u = omega / w2.sqrt();
        let au = lambda * w2.sqrt();
        assert_close("alpha", &k.alpha, &m.alpha, m.alpha.norm(), 1e-12);
        let so = k.second_order.expect("Ω is defined for ω ≠ 0");
        assert_eq!(so.omega, V3::zeros());
        assert!(so.central_point.is_none() && so.sliding_velocity.is_none());
        let iap = k.iap;
        let a_perp = am - u.dot(&am) * u;
        let p = rm + (au * u.cross(&am) + w2 * a_perp) / (au * au + w2 * w2);
        assert_close("iap point", &iap.point, &p, 1.0, 1e-12);
        assert_close("iap value", &iap.value, &(u.dot(&am) * u), am.norm(), 1e-12);
        let (lp, la) = listing_iap(&rm, &am, &omega, &m.alpha);
        assert_close("iap point (listing)", &iap.point, &lp, 1.0, 1e-12);
        assert_close("iap value (listing)", &iap.value, &la, am.norm(), 1e-12);
        // defining properties: least acceleration there, foot of the line from the centroid
        assert_close("a at iap", &m.acc(&iap.point), &iap.value, am.norm(), 1e-12);
        assert!((iap.point - rm).dot(&u).abs() <= 1e-12);
        check_units(&m, &w, &r);
    }
}

#[test]
fn special_cases_are_decided_relative_to_the_datas_scale() {
    // The same pure translation in metres and seconds, in millimetres, and a thousand
    // times slower: the same special case (the centroid and v̄), never a general-case answer
    // from a rounding-level ω; and a rotation as slow as 1e-9 of the data's own rate is
    // still a rotation, whatever the units.
    let (w, r) = tetra();
    for (l, t) in [(1.0, 1.0), (1e3, 1.0), (1.0, 1e3), (1e-6, 1e-6)] {
        let m = base_motion();
        let k = scaled(&w, &r, &m, l, t);
        let rm: V3 = centroid(&w, &r) * l;
        assert_close("isa point", &k.isa.point, &rm, l, 1e-14);
        assert_close(
            "isa sliding",
            &k.isa.sliding_velocity,
            &(m.v0 * (l / t)),
            l / t,
            1e-13,
        );
        assert!(k.second_order.is_none());
        let slow = Motion {
            omega: v(0.0, 0.0, 1e-9),
            ..m
        };
        let k = scaled(&w, &r, &slow, l, t);
        let so = k.second_order.expect("a slow rotation is a rotation");
        assert_eq!(so.omega, V3::zeros()); // α = 0
        assert_close("omega", &k.omega, &(slow.omega / t), 1e-9 / t, 1e-5);
    }
}

// ---------------------------------------------------------------------------------------
// Sommer's published examples.

/// The field `key` of the JSON object `v` (panics naming the key if it is missing).
fn field<'a>(v: &'a Value, key: &str) -> &'a Value {
    v.get(key)
        .unwrap_or_else(|| panic!("sommer_examples.json: no field {key:?}"))
}

/// The JSON array `v` (panics if it is not one).
fn array(v: &Value) -> &[Value] {
    v.as_array()
        .unwrap_or_else(|| panic!("sommer_examples.json: {v} is not an array"))
}

/// The JSON number `v` (panics if it is not one).
fn number(v: &Value) -> f64 {
    v.as_f64()
        .unwrap_or_else(|| panic!("sommer_examples.json: {v} is not a number"))
}

fn read_examples() -> Option<Value> {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../../shared/lm2kin3d/sommer_examples.json"
    );
    match std::fs::read_to_string(path) {
        Ok(text) => Some(serde_json::from_str(&text).expect("sommer_examples.json is valid JSON")),
        Err(e) => {
            if std::env::var("KID3D_REQUIRE_SHARED").as_deref() == Ok("1") {
                panic!("KID3D_REQUIRE_SHARED=1 but {path} cannot be read: {e}");
            }
            eprintln!("skipping: {path} not readable ({e})");
            None
        }
    }
}

/// A 3 × n nested list as n vectors.
fn columns(a: &Value) -> Vec<V3> {
    let rows: Vec<Vec<f64>> = array(a)
        .iter()
        .map(|row| array(row).iter().map(number).collect())
        .collect();
    assert_eq!(rows.len(), 3);
    (0..rows[0].len())
        .map(|k| v(rows[0][k], rows[1][k], rows[2][k]))
        .collect()
}

#[test]
fn sommer_published_examples() {
    let Some(doc) = read_examples() else { return };
    let examples = array(field(&doc, "examples"));
    assert_eq!(examples.len(), 2);
    for ex in examples {
        let name = field(ex, "name")
            .as_str()
            .expect("the example's name is a string");
        let inp = field(ex, "inputs");
        let f: Vec<f64> = array(field(inp, "f")).iter().map(number).collect();
        let [r, rd, rdd, rddd] = ["r", "rd", "rdd", "rddd"].map(|key| columns(field(inp, key)));
        let k =
            landmark_kinematics(&f, &r, &rd, &rdd, &rddd).unwrap_or_else(|e| panic!("{name}: {e}"));
        let (isa, iap, ijp) = (k.isa, k.iap, k.ijp);
        let so = k
            .second_order
            .unwrap_or_else(|| panic!("{name}: no second-order axis"));
        let got = [
            ("vel_test", [k.omega, isa.point, isa.sliding_velocity]),
            ("accel_test", [k.alpha, iap.point, iap.value]),
            ("jerk_test", [k.jerk, ijp.point, ijp.value]),
            (
                "axode_test",
                [
                    so.omega,
                    so.central_point
                        .unwrap_or_else(|| panic!("{name}: no central point")),
                    so.sliding_velocity
                        .unwrap_or_else(|| panic!("{name}: no second-order sliding")),
                ],
            ),
        ];
        for (block, cols) in got {
            let expected = columns(field(field(ex, "expected"), block));
            let tol: Vec<f64> = array(field(field(ex, "abs_tol_per_column"), block))
                .iter()
                .map(number)
                .collect();
            for (c, (g, e)) in cols.iter().zip(&expected).enumerate() {
                let err = (g - e).amax();
                assert!(
                    err <= tol[c],
                    "{name} {block} column {c}: got {g:?}, expected {e:?}, max error {err:.2e} > {:.1e}",
                    tol[c]
                );
            }
        }
    }
}

/// Weights, positions, velocities, accelerations, jerks.
type Data = (Vec<f64>, Vec<V3>, Vec<V3>, Vec<V3>, Vec<V3>);

/// A motion of the project's own (not one of the published examples): a 2 × 2 × 2 box of
/// landmarks centred at (10, 0, 9), in a general motion (ω × α ≠ 0, every pole regular).
fn box_motion() -> Motion {
    Motion {
        c0: v(10.0, 0.0, 9.0),
        v0: v(0.7, -1.1, 0.4),
        a0: v(-2.0, 0.5, 1.5),
        j0: v(0.3, 4.0, -2.5),
        omega: v(0.4, -3.5, 2.5),
        alpha: v(8.75, 6.5, -5.5),
        zeta: v(1.5, -5.0, 6.0),
    }
}

fn box_data() -> Data {
    let r: Vec<V3> = [
        (11., 1., 10.),
        (9., 1., 10.),
        (9., -1., 10.),
        (11., -1., 10.),
        (11., 1., 8.),
        (9., 1., 8.),
        (9., -1., 8.),
        (11., -1., 8.),
    ]
    .iter()
    .map(|&(x, y, z)| v(x, y, z))
    .collect();
    let (rd, rdd, rddd) = box_motion().sample(&r);
    (vec![1.0; 8], r, rd, rdd, rddd)
}

#[test]
fn box_motion_every_output() {
    let (f, r, rd, rdd, rddd) = box_data();
    let k = landmark_kinematics(&f, &r, &rd, &rdd, &rddd).unwrap();
    check_general(&box_motion(), &f, &r, &k, 1e-11);
    // the accessors mirror the grouped fields
    assert_eq!(k.isa_sliding_velocity(), k.isa.sliding_velocity);
    assert_eq!(k.isa_direction(), k.isa.direction.map(|u| u.into_inner()));
    assert_eq!(k.iap_point(), k.iap.point);
    assert_eq!(k.iap_acceleration(), k.iap.value);
    assert_eq!(k.ijp_jerk(), k.ijp.value);
    assert_eq!(k.second_order_axis(), k.second_order.map(|s| s.omega));
    assert_eq!(
        k.second_order_sliding_velocity(),
        k.second_order.and_then(|s| s.sliding_velocity)
    );
}

#[test]
fn box_scale_invariance() {
    let (f, r, rd, rdd, rddd) = box_data();
    let a = landmark_kinematics(&f, &r, &rd, &rdd, &rddd).unwrap();
    for (l, t) in [(1e-3, 1e3), (1e3, 1e-3)] {
        let sc = |x: &[V3], s: f64| x.iter().map(|x| x * s).collect::<Vec<_>>();
        let b = landmark_kinematics(
            &f,
            &sc(&r, l),
            &sc(&rd, l / t),
            &sc(&rdd, l / (t * t)),
            &sc(&rddd, l / (t * t * t)),
        )
        .unwrap();
        check_scaled(&a, &b, l, t, 1e-12);
    }
}

// ---------------------------------------------------------------------------------------
// Weights.

#[test]
fn weight_zero_landmark_with_nan_is_ignored() {
    let (f, r, rd, rdd, rddd) = box_data();
    let reference = landmark_kinematics(&f, &r, &rd, &rdd, &rddd).unwrap();
    let nan = V3::repeat(f64::NAN);
    for at in [0, 3, 8] {
        let ins = |x: &[V3], y: V3| {
            let mut x = x.to_vec();
            x.insert(at, y);
            x
        };
        let mut f2 = f.clone();
        f2.insert(at, 0.0);
        let k = landmark_kinematics(
            &f2,
            &ins(&r, nan),
            &ins(&rd, nan),
            &ins(&rdd, V3::repeat(f64::INFINITY)),
            &ins(&rddd, nan),
        )
        .unwrap();
        assert_eq!(k, reference, "NaN landmark at {at} leaked");
    }
}

#[test]
fn weights_act_as_multiplicities() {
    let (_, r) = tetra();
    let m = Motion {
        omega: v(0.4, -0.9, 1.2),
        alpha: v(1.1, 0.2, -0.7),
        zeta: v(-0.3, 0.8, 0.5),
        ..base_motion()
    };
    // noisy (non-rigid) data, so that the weights matter
    let (mut rd, mut rdd, mut rddd) = m.sample(&r);
    for (i, x) in rd.iter_mut().chain(&mut rdd).chain(&mut rddd).enumerate() {
        *x += 0.05
            * v(
                (i as f64).sin(),
                (2.0 * i as f64).cos(),
                (3.0 * i as f64).sin(),
            );
    }
    let ints = [1.0, 2.0, 1.0, 3.0, 1.0];
    let a = landmark_kinematics(&ints, &r, &rd, &rdd, &rddd).unwrap();
    // the same landmarks repeated as often as their weight
    let rep = |x: &[V3]| -> Vec<V3> {
        x.iter()
            .zip(ints)
            .flat_map(|(x, n)| std::iter::repeat_n(*x, n as usize))
            .collect()
    };
    let ones = vec![1.0; 8];
    let b = landmark_kinematics(&ones, &rep(&r), &rep(&rd), &rep(&rdd), &rep(&rddd)).unwrap();
    check_scaled(&a, &b, 1.0, 1.0, 1e-12);
    // and scaling all weights changes nothing
    let big: Vec<f64> = ints.iter().map(|x| x * 1e6).collect();
    let c = landmark_kinematics(&big, &r, &rd, &rdd, &rddd).unwrap();
    check_scaled(&a, &c, 1.0, 1.0, 1e-12);
}

// ---------------------------------------------------------------------------------------
// Errors, one per cause.

#[test]
fn error_shape_mismatch() {
    let (f, r, rd, rdd, rddd) = box_data();
    let e = landmark_kinematics(&f, &r, &rd[..7], &rdd, &rddd).unwrap_err();
    assert_eq!(
        e,
        LandmarkError::ShapeMismatch {
            input: LandmarkField::Velocities,
            expected: 8,
            got: 7
        }
    );
    let e = landmark_kinematics(&f[..7], &r[..7], &rd[..7], &rdd[..7], &rddd).unwrap_err();
    assert_eq!(
        e,
        LandmarkError::ShapeMismatch {
            input: LandmarkField::Jerks,
            expected: 7,
            got: 8
        }
    );
    assert!(e.to_string().contains("jerks"));
}

#[test]
fn error_invalid_weight() {
    let (f, r, rd, rdd, rddd) = box_data();
    for bad in [-1.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let mut f2 = f.clone();
        f2[5] = bad;
        match landmark_kinematics(&f2, &r, &rd, &rdd, &rddd) {
            Err(LandmarkError::InvalidWeight {
                landmark: 5,
                weight,
            }) => {
                assert!(weight.is_nan() && bad.is_nan() || weight == bad)
            }
            other => panic!("weight {bad}: {other:?}"),
        }
    }
}

#[test]
fn overflowing_data_are_an_error_not_nan() {
    // finite data whose squares overflow double precision (|r̈| ~ 1e200, |r⃛| ~ 1e300): a
    // typed error, no NaN, no hang in the SVD of the jerk-pole matrix
    let (w, r) = tetra();
    for omega in [v(1e100, 0.0, 0.0), v(6e99, -6e99, 3e99)] {
        let m = Motion {
            omega,
            ..base_motion()
        };
        let (rd, rdd, rddd) = m.sample(&r);
        assert!(
            [&rd, &rdd, &rddd]
                .iter()
                .all(|x| x.iter().all(|p| p.iter().all(|c| c.is_finite()))),
            "the data themselves are finite"
        );
        match landmark_kinematics(&w, &r, &rd, &rdd, &rddd) {
            Err(LandmarkError::Overflow { what }) => assert!(!what.is_empty()),
            other => panic!("expected an overflow error, got {other:?}"),
        }
    }
}

#[test]
fn error_non_finite_data() {
    let (f, r, rd, rdd, rddd) = box_data();
    let cases = [
        (LandmarkField::Positions, 0),
        (LandmarkField::Velocities, 2),
        (LandmarkField::Accelerations, 7),
        (LandmarkField::Jerks, 4),
    ];
    for (field, at) in cases {
        let (mut r2, mut rd2, mut rdd2, mut rddd2) =
            (r.clone(), rd.clone(), rdd.clone(), rddd.clone());
        let target = match field {
            LandmarkField::Positions => &mut r2,
            LandmarkField::Velocities => &mut rd2,
            LandmarkField::Accelerations => &mut rdd2,
            _ => &mut rddd2,
        };
        target[at].y = if at % 2 == 0 { f64::NAN } else { f64::INFINITY };
        let e = landmark_kinematics(&f, &r2, &rd2, &rdd2, &rddd2).unwrap_err();
        assert_eq!(
            e,
            LandmarkError::NonFinite {
                landmark: at,
                input: field
            }
        );
        assert!(e.to_string().contains(&format!("landmark {at}")));
    }
}

#[test]
fn error_too_few_landmarks() {
    let (mut f, r, rd, rdd, rddd) = box_data();
    f.iter_mut().skip(2).for_each(|x| *x = 0.0);
    let e = landmark_kinematics(&f, &r, &rd, &rdd, &rddd).unwrap_err();
    assert_eq!(e, LandmarkError::TooFewLandmarks { positive: 2 });
    let e = landmark_kinematics(&[], &[], &[], &[], &[]).unwrap_err();
    assert_eq!(e, LandmarkError::TooFewLandmarks { positive: 0 });
}

#[test]
fn error_collinear_or_coincident() {
    let w = [1.0; 4];
    let zero = [V3::zeros(); 4];
    let d = v(0.3, -1.2, 0.7);
    let line = [0.0, 1.0, 2.5, -4.0].map(|s| v(1.0, 2.0, 3.0) + s * d);
    let e = landmark_kinematics(&w, &line, &zero, &zero, &zero).unwrap_err();
    assert!(matches!(e, LandmarkError::Collinear { isotropy, .. } if isotropy < 1e-12));
    let same = [v(1.0, 2.0, 3.0); 4];
    let e = landmark_kinematics(&w, &same, &zero, &zero, &zero).unwrap_err();
    assert!(matches!(e, LandmarkError::Collinear { isotropy, .. } if isotropy == 0.0));
    // a thin triangle passes the default and fails a stricter tolerance
    let thin = [
        v(0.0, 0.0, 0.0),
        v(1.0, 0.0, 0.0),
        v(0.5, 1e-3, 0.0),
        v(0.2, 0.0, 0.0),
    ];
    let input = LandmarkInput::new(&w, &thin, &zero, &zero, &zero);
    assert!(landmark_kinematics_with(&input, &LandmarkTolerances::default()).is_ok());
    let strict = LandmarkTolerances::new().with_min_isotropy(1e-3);
    assert!(matches!(
        landmark_kinematics_with(&input, &strict),
        Err(LandmarkError::Collinear { .. })
    ));
}

#[test]
#[should_panic(expected = "zero_rate")]
fn tolerance_rejects_negative_zero_rate() {
    let _ = LandmarkTolerances::new().with_zero_rate(-1.0);
}

#[test]
#[should_panic(expected = "min_isotropy")]
fn tolerance_rejects_nan_isotropy() {
    let _ = LandmarkTolerances::new().with_min_isotropy(f64::NAN);
}

// ---------------------------------------------------------------------------------------
// Batch.

#[test]
fn batch_matches_single_instants_and_isolates_bad_instants() {
    let ts = TwoSpin::example();
    let k = ts.body.len();
    let instants = 1500;
    let (mut w, mut r, mut rd, mut rdd, mut rddd) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for i in 0..instants {
        let s = ts.at(i as f64 * 1e-3);
        w.extend((0..k).map(|l| if (i + l) % 7 == 0 { 0.0 } else { 1.0 }));
        r.extend(s.r);
        rd.extend(s.rd);
        rdd.extend(s.rdd);
        rddd.extend(s.rddd);
    }
    r[100 * k + 2].x = f64::NAN; // instant 100, landmark 2 (weight 1)
    w[200 * k + 1] = -0.5; // instant 200, landmark 1
    let input = LandmarkInput::new(&w, &r, &rd, &rdd, &rddd);
    let tol = LandmarkTolerances::default();
    let out = landmark_kinematics_batch(k, &input, &tol).unwrap();
    assert_eq!(out.len(), instants);
    for (i, res) in out.iter().enumerate() {
        let s = i * k..(i + 1) * k;
        let single = landmark_kinematics(
            &w[s.clone()],
            &r[s.clone()],
            &rd[s.clone()],
            &rdd[s.clone()],
            &rddd[s],
        );
        assert_eq!(res, &single, "instant {i}");
        match i {
            100 => assert_eq!(
                res,
                &Err(LandmarkError::NonFinite {
                    landmark: 2,
                    input: LandmarkField::Positions
                })
            ),
            200 => assert!(matches!(
                res,
                Err(LandmarkError::InvalidWeight { landmark: 1, .. })
            )),
            _ => {
                let kin = res.as_ref().unwrap();
                let exact = ts.at(i as f64 * 1e-3);
                assert_close("omega", &kin.omega, &exact.omega, 1.0, 1e-12);
            }
        }
    }
}

#[test]
fn batch_shape_errors() {
    let (f, r, rd, rdd, rddd) = box_data();
    let tol = LandmarkTolerances::default();
    let input = LandmarkInput::new(&f, &r, &rd, &rdd, &rddd);
    assert_eq!(
        landmark_kinematics_batch(3, &input, &tol).unwrap_err(),
        LandmarkError::ShapeMismatch {
            input: LandmarkField::Weights,
            expected: 6,
            got: 8
        }
    );
    assert_eq!(
        landmark_kinematics_batch(0, &input, &tol).unwrap_err(),
        LandmarkError::TooFewLandmarks { positive: 0 }
    );
    let short = LandmarkInput::new(&f, &r, &rd, &rdd[..4], &rddd);
    assert_eq!(
        landmark_kinematics_batch(4, &short, &tol).unwrap_err(),
        LandmarkError::ShapeMismatch {
            input: LandmarkField::Accelerations,
            expected: 8,
            got: 4
        }
    );
    // two instants of four landmarks each: both fine
    let out = landmark_kinematics_batch(4, &input, &tol).unwrap();
    assert_eq!(out.len(), 2);
    assert!(out.iter().all(Result::is_ok));
    let empty = LandmarkInput::new(&[], &[], &[], &[], &[]);
    assert!(
        landmark_kinematics_batch(4, &empty, &tol)
            .unwrap()
            .is_empty()
    );
}
