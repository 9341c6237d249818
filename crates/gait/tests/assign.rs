//! Plates assigned to feet, by construction: two split-belt plates and two feet whose loads
//! are made part by part, so that what each plate measures and what each foot should get
//! are known independently of the assignment's own arithmetic.

use approx::assert_relative_eq;
use nalgebra::{Matrix3, Vector3};

use kid3d_gait::assign::{AssignOptions, Foot, Owner, assign};
use kid3d_gait::plate::PlateLoad;
use kid3d_gait::wrench::ground_wrench;
use kid3d_model::Side;

type V = Vector3<f64>;

/// A ground reaction (the floor's force `f` on the foot) at `at` (z = 0), free moment `t`
/// about the vertical.
#[derive(Clone, Copy)]
struct Part {
    f: V,
    at: V,
    t: f64,
}

/// A belt of the treadmill: `x` from `x0` to `x0 + 0.5`, `y` from −0.85 to 0.85, z down.
fn belt(index: usize, x0: f64, parts: &[Vec<Part>]) -> PlateLoad {
    let c = |x: f64, y: f64| V::new(x, y, 0.0);
    let (x1, x2) = (x0, x0 + 0.5);
    let corners = [c(x1, 0.85), c(x2, 0.85), c(x2, -0.85), c(x1, -0.85)];
    let centre = V::new(x0 + 0.25, 0.0, 0.0);
    let inside = |p: &V| p.x >= x1 && p.x < x2;
    let (mut force, mut moment) = (Vec::new(), Vec::new());
    for frame in parts {
        let mut f = V::zeros();
        let mut m = V::zeros();
        for p in frame.iter().filter(|p| inside(&p.at)) {
            f += p.f;
            m += (p.at - centre).cross(&p.f) + V::new(0.0, 0.0, p.t);
        }
        force.push(f);
        moment.push(m);
    }
    PlateLoad::new(index, corners, force, moment).unwrap()
}

/// Foot points (heel, 2nd and 5th metatarsal heads, ankle) of a foot whose heel is at
/// `(x, y)`, pointing +Y, its lateral side towards `lateral` (±1 in x), `lift` m up.
fn foot_points(x: f64, y: f64, lateral: f64, lift: f64) -> [V; 4] {
    [
        V::new(x, y, 0.03 + lift),
        V::new(x, y + 0.17, 0.03 + lift),
        V::new(x + lateral * 0.035, y + 0.15, 0.025 + lift),
        V::new(x, y + 0.05, 0.08 + lift),
    ]
}

struct Scene {
    plates: Vec<PlateLoad>,
    feet: Vec<Foot>,
    /// Per foot and frame, the true total force and moment about the origin.
    truth: Vec<Vec<(V, V)>>,
}

/// `n` frames. Right foot lane at x = +0.12 (belt 0: x ∈ [0, 0.5]), left foot at x = −0.12
/// (belt 1: x ∈ [−0.5, 0]). `plan(i)` gives, per frame, each foot's heel position, lift
/// and load parts.
fn scene(n: usize, plan: impl Fn(usize) -> [(V, f64, Vec<Part>); 2], stance: bool) -> Scene {
    let mut parts_all: Vec<Vec<Part>> = Vec::new();
    let mut pts: [Vec<V>; 2] = Default::default();
    let mut masks: [Vec<bool>; 2] = Default::default();
    let mut truth = vec![Vec::new(), Vec::new()];
    for i in 0..n {
        let p = plan(i);
        let mut frame = Vec::new();
        for (k, (heel, lift, parts)) in p.iter().enumerate() {
            let lateral = if k == 0 { 1.0 } else { -1.0 };
            pts[k].extend(foot_points(heel.x, heel.y, lateral, *lift));
            masks[k].push(!parts.is_empty());
            let f: V = parts.iter().map(|q| q.f).sum();
            let m: V = parts
                .iter()
                .map(|q| q.at.cross(&q.f) + V::new(0.0, 0.0, q.t))
                .sum();
            truth[k].push((f, m));
            frame.extend(parts.iter().copied());
        }
        parts_all.push(frame);
    }
    let plates = vec![belt(0, 0.0, &parts_all), belt(1, -0.5, &parts_all)];
    let [pr, pl] = pts;
    let [mr, ml] = masks;
    let feet = vec![
        Foot {
            side: Side::Right,
            n_points: 4,
            points: pr,
            stance: stance.then_some(mr),
        },
        Foot {
            side: Side::Left,
            n_points: 4,
            points: pl,
            stance: stance.then_some(ml),
        },
    ];
    Scene {
        plates,
        feet,
        truth,
    }
}

/// A ground reaction of `w` N up with a shear, at `at`.
fn load(w: f64, shear: f64, at: V) -> Part {
    Part {
        f: V::new(0.1 * shear, shear, w),
        at,
        t: 0.8,
    }
}

#[test]
fn a_foot_across_both_belts_gets_the_sum_of_both_plates_about_one_point() {
    // the right foot straddles the boundary (x = 0): a medial part of its load on belt 1;
    // the left foot swings above belt 1 (its stance mask is off, it is 5 cm up)
    let n = 30;
    let s = scene(
        n,
        |i| {
            let y = -0.1 - 0.01 * i as f64;
            let heel = V::new(0.02, y, 0.0);
            let lateral = load(450.0, 40.0, V::new(0.04, y + 0.08, 0.0));
            let medial = load(150.0, 10.0, V::new(-0.02, y + 0.1, 0.0));
            [
                (heel, 0.0, vec![lateral, medial]),
                (V::new(-0.12, 0.3, 0.0), 0.05, Vec::new()),
            ]
        },
        true,
    );
    let a = assign(&s.plates, &s.feet, 100.0, &AssignOptions::default()).unwrap();
    for p in &a.plates {
        assert!(
            p.owner.iter().all(|o| *o == Owner::Foot(Side::Right)),
            "plate {}: {:?}",
            p.plate,
            p.owner
        );
    }
    let right = &a.feet[0];
    for i in 0..n {
        assert_eq!(right.plates[i], 0b11, "frame {i}: both plates");
        let (f, m) = s.truth[0][i];
        assert_relative_eq!(right.force[i], f, epsilon = 1e-9);
        // the wrench about the origin from the foot's centre of pressure and free moment
        let m_back = right.cop[i].cross(&right.force[i]) + right.free_moment[i];
        assert_relative_eq!(m_back, m, epsilon = 1e-9);
        assert_relative_eq!(right.cop[i].z, 0.0, epsilon = 1e-12);
        assert!(!right.flagged[i]);
    }
    // pure vertical parts: the centre of pressure is the force-weighted mean of the parts'
    let s2 = scene(
        1,
        |_| {
            let parts = vec![
                Part {
                    f: V::new(0.0, 0.0, 300.0),
                    at: V::new(0.05, 0.1, 0.0),
                    t: 0.0,
                },
                Part {
                    f: V::new(0.0, 0.0, 100.0),
                    at: V::new(-0.03, 0.2, 0.0),
                    t: 0.0,
                },
            ];
            [
                (V::new(0.02, 0.05, 0.0), 0.0, parts),
                (V::new(-0.12, 0.8, 0.0), 0.1, vec![]),
            ]
        },
        true,
    );
    let a2 = assign(
        &s2.plates,
        &s2.feet,
        100.0,
        &AssignOptions {
            contact: kid3d_gait::contact::ContactOptions {
                min_duration: 0.0,
                ..Default::default()
            },
            ..Default::default()
        },
    )
    .unwrap();
    let expect = (V::new(0.05, 0.1, 0.0) * 300.0 + V::new(-0.03, 0.2, 0.0) * 100.0) / 400.0;
    assert_relative_eq!(a2.feet[0].cop[0], expect, epsilon = 1e-12);
    assert_eq!(a.lost_frames(), vec![]);
}

#[test]
fn both_feet_on_one_belt_are_flagged_and_carry_no_wrench() {
    // double support with the left foot crossed over onto the right belt
    let n = 20;
    let s = scene(
        n,
        |_| {
            let r = load(400.0, -30.0, V::new(0.15, 0.3, 0.0));
            let l = load(300.0, 30.0, V::new(0.08, -0.25, 0.0));
            [
                (V::new(0.15, 0.2, 0.0), 0.0, vec![r]),
                (V::new(0.08, -0.35, 0.0), 0.0, vec![l]),
            ]
        },
        true,
    );
    let a = assign(&s.plates, &s.feet, 100.0, &AssignOptions::default()).unwrap();
    assert!(a.plates[0].owner.iter().all(|o| *o == Owner::Ambiguous));
    assert!(a.plates[1].owner.iter().all(|o| *o == Owner::NoContact));
    for f in &a.feet {
        assert!(f.flagged.iter().all(|&x| x), "{} foot flagged", f.side);
        assert!(f.force.iter().all(|x| *x == V::zeros()));
        assert_eq!(f.flagged_ranges(), vec![0..n]);
    }
    // the ground wrench of a flagged frame is zero and marked
    let g = ground_wrench(&a.feet[0], &s.plates, &Matrix3::identity());
    assert!(g.flagged.iter().all(|&x| x) && g.contact.iter().all(|&x| !x));
}

#[test]
fn feet_on_neighbouring_belts_in_double_support_each_get_their_own_plate() {
    // both feet in stance, each in its lane
    let n = 20;
    let s = scene(
        n,
        |_| {
            let r = load(350.0, 50.0, V::new(0.07, 0.35, 0.0));
            let l = load(330.0, -40.0, V::new(-0.12, -0.2, 0.0));
            [
                (V::new(0.06, 0.25, 0.0), 0.0, vec![r]),
                (V::new(-0.12, -0.3, 0.0), 0.0, vec![l]),
            ]
        },
        true,
    );
    let a = assign(&s.plates, &s.feet, 100.0, &AssignOptions::default()).unwrap();
    assert!(
        a.plates[0]
            .owner
            .iter()
            .all(|o| *o == Owner::Foot(Side::Right))
    );
    assert!(
        a.plates[1]
            .owner
            .iter()
            .all(|o| *o == Owner::Foot(Side::Left))
    );
    for (k, f) in a.feet.iter().enumerate() {
        for i in 0..n {
            assert_relative_eq!(f.force[i], s.truth[k][i].0, epsilon = 1e-9);
        }
    }
    // the right foot's edge reaches over the left belt (two of its four points inside) and
    // puts a little load on it: the left foot near the belt's centre of pressure takes
    // the belt's load, as the centre of pressure says (the right foot's part is lost to it:
    // what no rule can see)
    let s = scene(
        n,
        |_| {
            let r = load(350.0, 50.0, V::new(0.03, 0.35, 0.0));
            let l = load(330.0, -40.0, V::new(-0.12, -0.2, 0.0));
            [
                (V::new(0.0, 0.25, 0.0), 0.0, vec![r]),
                (V::new(-0.12, -0.3, 0.0), 0.0, vec![l]),
            ]
        },
        true,
    );
    let a = assign(&s.plates, &s.feet, 100.0, &AssignOptions::default()).unwrap();
    assert!(
        a.plates[1]
            .owner
            .iter()
            .all(|o| *o == Owner::Foot(Side::Left))
    );
    // when the centre of pressure lies between the feet, it is ambiguous
    let s = scene(
        n,
        |_| {
            let r = load(350.0, 50.0, V::new(0.03, 0.35, 0.0));
            let r_medial = load(250.0, 0.0, V::new(-0.03, 0.33, 0.0));
            let l = load(250.0, -40.0, V::new(-0.12, -0.2, 0.0));
            [
                (V::new(0.0, 0.25, 0.0), 0.0, vec![r, r_medial]),
                (V::new(-0.12, -0.3, 0.0), 0.0, vec![l]),
            ]
        },
        true,
    );
    let a = assign(&s.plates, &s.feet, 100.0, &AssignOptions::default()).unwrap();
    assert!(a.plates[1].owner.iter().all(|o| *o == Owner::Ambiguous));
    assert!(a.feet.iter().all(|f| f.flagged.iter().all(|&x| x)));
}

#[test]
fn without_stance_phases_a_swinging_foot_over_a_loaded_belt_is_not_a_candidate() {
    // no events: the left foot swings over belt 0, 4 cm up, 40 cm from the right foot's
    // centre of pressure; the centre-of-pressure rule keeps it out
    let n = 20;
    let s = scene(
        n,
        |i| {
            let r = load(600.0, 0.0, V::new(0.12, 0.1, 0.0));
            [
                (V::new(0.12, 0.0, 0.0), 0.0, vec![r]),
                (V::new(0.05, 0.4 + 0.01 * i as f64, 0.0), 0.04, vec![]),
            ]
        },
        false,
    );
    let a = assign(&s.plates, &s.feet, 100.0, &AssignOptions::default()).unwrap();
    assert!(
        a.plates[0]
            .owner
            .iter()
            .all(|o| *o == Owner::Foot(Side::Right))
    );
}

#[test]
fn no_load_is_lost_and_load_without_a_foot_is_reported() {
    // a gait-like sequence: alternating stances with double support, straddles now and
    // then; every loaded, unflagged frame's total normal force reaches the feet
    let n = 400;
    let s = scene(
        n,
        |i| {
            let phase = |off: usize| ((i + off) % 100) as f64 / 100.0;
            let foot = |k: usize, ph: f64| {
                let lane = if k == 0 { 0.12 } else { -0.12 };
                // straddle in part of the right foot's stances
                let straddle = k == 0 && (i / 100) % 2 == 1;
                let x = if straddle { 0.015 } else { lane };
                if ph < 0.6 {
                    let y = 0.3 - ph;
                    let w = 700.0 * (std::f64::consts::PI * ph / 0.6).sin() + 30.0;
                    let mut parts = vec![load(
                        w * 0.8,
                        20.0,
                        V::new(x + 0.02 * (k as f64 * -2.0 + 1.0), y + 0.08, 0.0),
                    )];
                    let second = if straddle {
                        V::new(-0.02, y + 0.1, 0.0)
                    } else {
                        V::new(x, y + 0.12, 0.0)
                    };
                    parts.push(load(w * 0.2, 5.0, second));
                    (V::new(x, y, 0.0), 0.0, parts)
                } else {
                    (V::new(lane, -0.3 + (ph - 0.6) * 1.5, 0.0), 0.06, vec![])
                }
            };
            [foot(0, phase(0)), foot(1, phase(50))]
        },
        true,
    );
    let a = assign(&s.plates, &s.feet, 100.0, &AssignOptions::default()).unwrap();
    assert_eq!(a.lost_frames(), vec![], "no load may be lost");
    // a straddle in double support puts part of the right foot's load on the left foot's
    // belt: where the belt's centre of pressure stays clearly under the left foot that part
    // goes with it (no rule can see it), where it does not the frame is flagged
    let shared = |i: usize| (i / 100) % 2 == 1 && i % 100 < 60 && (i + 50) % 100 < 60;
    let mut flagged = 0;
    for i in 0..n {
        if a.feet.iter().any(|f| f.flagged[i]) {
            assert!(shared(i), "frame {i} flagged");
            flagged += 1;
            continue;
        }
        let plates: f64 = a
            .plates
            .iter()
            .zip(&s.plates)
            .filter(|(p, _)| p.owner[i] != Owner::NoContact)
            .map(|(_, pl)| pl.force[i].z)
            .sum();
        let feet: f64 = a.feet.iter().map(|f| f.force[i].z).sum();
        assert_relative_eq!(feet, plates, epsilon = 1e-9);
        // (a part under the contact threshold on its own plate is not load)
        let all_in_contact = a
            .plates
            .iter()
            .zip(&s.plates)
            .all(|(p, pl)| p.owner[i] != Owner::NoContact || pl.force[i].z == 0.0);
        for (k, f) in a.feet.iter().enumerate() {
            if f.loaded(i) && all_in_contact && !shared(i) {
                assert_relative_eq!(f.force[i], s.truth[k][i].0, epsilon = 1e-9);
            }
        }
    }
    assert!(flagged > 0);

    // the same loads with the left foot's markers missing: its belt's load is lost
    let mut s2 = s;
    s2.feet[1].points.fill(V::repeat(f64::NAN));
    let a2 = assign(&s2.plates, &s2.feet, 100.0, &AssignOptions::default()).unwrap();
    assert!(!a2.lost_frames().is_empty());
    assert!(a2.plates[1].owner.contains(&Owner::Unassigned));
}

#[test]
fn a_mirrored_left_foot_has_the_right_foots_wrench_in_its_model_frame() {
    // the left foot's scene is the mirror image (lab x → −x) of the right foot's: in their
    // model frames (ICS through R, and M = diag(1, 1, −1) for the left) the wrenches agree
    let n = 12;
    let make = |mirror: f64| {
        scene(
            n,
            move |i| {
                let y = 0.1 - 0.01 * i as f64;
                let at = V::new(mirror * 0.12, y + 0.06, 0.0);
                let p = Part {
                    f: V::new(mirror * 25.0, 60.0, 500.0),
                    at,
                    t: mirror * 1.2,
                };
                let stand = (V::new(mirror * 0.12, y, 0.0), 0.0, vec![p]);
                let away = (V::new(-mirror * 0.12, 0.6, 0.0), 0.08, vec![]);
                if mirror > 0.0 {
                    [stand, away]
                } else {
                    [away, stand]
                }
            },
            true,
        )
    };
    let (sr, sl) = (make(1.0), make(-1.0));
    let ar = assign(&sr.plates, &sr.feet, 100.0, &AssignOptions::default()).unwrap();
    let al = assign(&sl.plates, &sl.feet, 100.0, &AssignOptions::default()).unwrap();
    // lab: Z up, progression +Y, lab x to the right: ICS X = lab Y, Y = lab Z, Z = lab X
    let r = Matrix3::new(0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0);
    let m = Matrix3::from_diagonal(&V::new(1.0, 1.0, -1.0));
    let gr = ground_wrench(&ar.feet[0], &sr.plates, &r);
    let gl = ground_wrench(&al.feet[1], &sl.plates, &(m * r));
    for i in 0..n {
        assert_relative_eq!(gr.force[i], gl.force[i], epsilon = 1e-9);
        assert_relative_eq!(gr.moment[i], gl.moment[i], epsilon = 1e-9);
        assert_relative_eq!(gr.q[i].rp, gl.q[i].rp, epsilon = 1e-12);
        assert_relative_eq!(gr.q[i].u, V::x(), epsilon = 1e-12);
        assert_relative_eq!(gl.q[i].w, V::z(), epsilon = 1e-12);
    }
    // Joint(1): the foot on the plate, the opposite of the reaction; its free moment is
    // about the vertical (ICS Y): −1.2 N m for the right foot
    assert_relative_eq!(gr.moment[3], V::new(0.0, -1.2, 0.0), epsilon = 1e-9);
    assert!(gr.force[3].y < 0.0);
}
