//! The demonstration's figures of merit: each model's joint angles and each method's joint
//! moments against the synthetic trial's exact answers (computed here, printed by
//! [`super::report`]). A leaf: it reads the chain's output and the truth, nothing else of
//! the program.

use std::f64::consts::PI;
use std::time::Duration;

use nalgebra::Vector3;

use kid3d::invdyn::Method;
use kid3d::synth::Truth;

use super::pipeline::PipelineOutput;

/// Joint names of the synthetic trial (joints 1..=3).
pub const JOINTS: [&str; 3] = ["ankle", "knee", "hip"];

/// One method at one joint, against the truth.
pub struct MethodMetrics {
    /// The method.
    pub method: Method,
    /// Largest `|M|` over frames (N m, norm of the ICS moment).
    pub peak: f64,
    /// RMS of `|M − M_true|` (N m) over the interior cycles and near the ends
    /// ([`Split`]).
    pub rms: [f64; 2],
}

/// How long the ends are (s): about the transient of the zero-phase 6 Hz filter on its
/// padding, `1 / f_c`.
pub const END_SECONDS: f64 = 0.15;

/// Two parts of the trial: the interior cycles (all but the first and the last gait cycle)
/// and the ends (the first and the last [`END_SECONDS`], where the differences are
/// one-sided and the zero-phase filter starts on its padding). A trial of fewer than three
/// cycles has no interior cycles: its interior is every frame but the ends.
#[derive(Clone, Debug, PartialEq)]
pub struct Split {
    /// Frames of the interior cycles.
    pub interior: std::ops::Range<usize>,
    /// Frames at each end.
    pub end: usize,
    /// Number of frames.
    pub frames: usize,
    /// Number of gait cycles.
    pub cycles: usize,
}

impl Split {
    /// The split of `truth` (its heel strikes and rate).
    pub fn of(truth: &Truth) -> Self {
        let n = truth.time.len();
        let hs = &truth.heel_strikes;
        let cycles = hs.len().saturating_sub(1);
        let end = ((END_SECONDS * truth.rate).round() as usize).min(n / 2);
        let interior = if cycles >= 3 {
            hs[1]..hs[cycles - 1]
        } else {
            end..n - end
        };
        Self {
            interior,
            end,
            frames: n,
            cycles,
        }
    }

    /// Whether frame `k` is near an end.
    pub fn is_end(&self, k: usize) -> bool {
        k < self.end || k + self.end >= self.frames
    }
}

/// The tolerance (deg) below which an angle's range counts as a fixed angle.
const FIXED_DEG: f64 = 1e-3;

/// The angles a model holds fixed while the truth moves them (more than 0.1°).
fn cannot_follow(model: &[[f64; 2]; 3], truth: &[[f64; 2]; 3]) -> Vec<usize> {
    (0..3)
        .filter(|&c| model[c][1] - model[c][0] < FIXED_DEG && truth[c][1] - truth[c][0] > 0.1)
        .collect()
}

/// One joint of one model, against the truth.
pub struct JointMetrics {
    /// Range `[min, max]` of each JCS angle (deg).
    pub range_deg: [[f64; 2]; 3],
    /// The truth's range of each JCS angle (deg).
    pub true_range_deg: [[f64; 2]; 3],
    /// The JCS angles (0-based) the model holds fixed (a range below 0.001°).
    pub fixed: Vec<usize>,
    /// Of those, the ones the truth moves: what the model cannot follow.
    pub cannot_follow: Vec<usize>,
    /// RMS error of each JCS angle (deg).
    pub angle_rms_deg: [f64; 3],
    /// Largest exact `|M|` (N m), the amplitude for the percentages.
    pub true_peak: f64,
    /// Per method, in the order run.
    pub methods: Vec<MethodMetrics>,
    /// Per frame the largest difference between two methods' moments (N m, norm): its RMS
    /// and its maximum over frames.
    pub spread: [f64; 2],
}

/// One model's outcome.
pub struct ModelMetrics {
    /// `"none"`, `"NNN"`, …
    pub model: &'static str,
    /// The optimisation: `(max iterations, failed frames, marker RMS m)`.
    pub mbo: Option<(usize, usize, f64)>,
    /// Joints 1..=3, or the error that stopped the chain.
    pub joints: Result<Vec<JointMetrics>, String>,
    /// Time per step: `(label, duration)`.
    pub times: Vec<(String, Duration)>,
}

/// `a − b` wrapped into `(−π, π]`.
fn angle_diff(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(2.0 * PI);
    if d > PI { d - 2.0 * PI } else { d }
}

fn rms(values: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = values.fold((0.0, 0usize), |(s, n), x| (s + x * x, n + 1));
    (s / n.max(1) as f64).sqrt()
}

fn peak_norm(v: &[Vector3<f64>]) -> f64 {
    v.iter().map(|x| x.norm()).fold(0.0, f64::max)
}

/// Range `[min, max]` (deg) of each component of `angles`.
pub fn ranges_deg(angles: &[Vector3<f64>]) -> [[f64; 2]; 3] {
    let mut range = [[f64::INFINITY, f64::NEG_INFINITY]; 3];
    for a in angles {
        for (c, r) in range.iter_mut().enumerate() {
            let x = a[c].to_degrees();
            *r = [r[0].min(x), r[1].max(x)];
        }
    }
    range
}

/// The metrics of one model's output against the truth.
pub fn evaluate(o: &PipelineOutput, truth: &Truth) -> ModelMetrics {
    let split = Split::of(truth);
    let joints = (0..3)
        .map(|k| {
            let exact = &truth.joints[k + 1];
            let angles = &o.kinematics[k].angles;
            let range_deg = ranges_deg(angles);
            let true_range_deg = ranges_deg(&exact.angles);
            let fixed = (0..3)
                .filter(|&c| range_deg[c][1] - range_deg[c][0] < FIXED_DEG)
                .collect();
            let mut angle_rms_deg = [0.0; 3];
            for c in 0..3 {
                angle_rms_deg[c] = rms(angles
                    .iter()
                    .zip(&exact.angles)
                    .map(|(a, e)| angle_diff(a[c], e[c]).to_degrees()));
            }
            let methods = o
                .dynamics
                .iter()
                .map(|m| {
                    let moment = &m.result.joints[k + 1].moment;
                    let err = |keep: &dyn Fn(usize) -> bool| {
                        rms(moment
                            .iter()
                            .zip(&exact.moment)
                            .enumerate()
                            .filter(|(f, _)| keep(*f))
                            .map(|(_, (a, e))| (a - e).norm()))
                    };
                    MethodMetrics {
                        method: m.method,
                        peak: peak_norm(moment),
                        rms: [
                            err(&|f| split.interior.contains(&f)),
                            err(&|f| split.is_end(f)),
                        ],
                    }
                })
                .collect();
            let per_frame: Vec<f64> = (0..o.trial.n_frames())
                .map(|f| {
                    let mut d = 0.0_f64;
                    for (i, a) in o.dynamics.iter().enumerate() {
                        for b in &o.dynamics[i + 1..] {
                            let (x, y) = (
                                a.result.joints[k + 1].moment[f],
                                b.result.joints[k + 1].moment[f],
                            );
                            d = d.max((x - y).norm());
                        }
                    }
                    d
                })
                .collect();
            let spread = [
                rms(per_frame.iter().copied()),
                per_frame.iter().copied().fold(0.0, f64::max),
            ];
            JointMetrics {
                range_deg,
                true_range_deg,
                fixed,
                cannot_follow: cannot_follow(&range_deg, &true_range_deg),
                angle_rms_deg,
                true_peak: peak_norm(&exact.moment),
                methods,
                spread,
            }
        })
        .collect();
    let mut times = Vec::new();
    if let Some(m) = &o.mbo {
        times.push(("MBO".to_string(), m.elapsed));
    }
    times.push(("JK".to_string(), o.kinematics_elapsed));
    for m in &o.dynamics {
        times.push((m.method.name().to_string(), m.elapsed));
    }
    ModelMetrics {
        model: o.model,
        mbo: o.mbo.as_ref().map(|m| {
            (
                m.report.iterations(),
                m.report.n_failed(),
                m.report.marker_rms(),
            )
        }),
        joints: Ok(joints),
        times,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_angle_held_where_the_truth_moves_is_reported() {
        let moving = [[-10.0, 20.0], [15.7, 15.7], [-5.0, 3.0]];
        // held at the truth's own fixed value: followed
        assert!(cannot_follow(&[[-9.0, 19.0], [16.0, 16.0], [-4.0, 2.0]], &moving).is_empty());
        // held where the truth moves: θ₂ and θ₃ reported
        let truth = [[-10.0, 20.0], [11.0, 20.0], [-5.0, 3.0]];
        assert_eq!(
            cannot_follow(&[[-9.0, 19.0], [16.0, 16.0], [0.0, 0.0]], &truth),
            vec![1, 2]
        );
    }

    #[test]
    fn the_split_keeps_the_first_and_last_cycles_apart() {
        let truth = Truth {
            seed: 0,
            rate: 100.0,
            time: (0..441).map(|k| k as f64 / 100.0).collect(),
            heel_strikes: vec![0, 109, 221, 329, 440],
            segments: Vec::new(),
            joints: Vec::new(),
        };
        let s = Split::of(&truth);
        assert_eq!((s.interior.clone(), s.cycles, s.end), (109..329, 4, 15));
        assert!(s.is_end(14) && !s.is_end(15) && !s.is_end(425) && s.is_end(426));
        let one = Truth {
            heel_strikes: vec![0, 110],
            ..truth
        };
        assert_eq!(Split::of(&one).interior, 15..426);
    }

    #[test]
    fn angle_difference_wraps() {
        assert!((angle_diff(PI - 0.1, -PI + 0.1) + 0.2).abs() < 1e-12);
        assert!((angle_diff(0.3, 0.1) - 0.2).abs() < 1e-12);
    }
}
