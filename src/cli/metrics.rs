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
    /// RMS over frames of `|M − M_true|` (N m).
    pub rms: f64,
}

/// One joint of one model, against the truth.
pub struct JointMetrics {
    /// Range `[min, max]` of each JCS angle (deg).
    pub range_deg: [[f64; 2]; 3],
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

/// The metrics of one model's output against the truth.
pub fn evaluate(o: &PipelineOutput, truth: &Truth) -> ModelMetrics {
    let joints = (0..3)
        .map(|k| {
            let exact = &truth.joints[k + 1];
            let angles = &o.kinematics[k].angles;
            let mut range_deg = [[f64::INFINITY, f64::NEG_INFINITY]; 3];
            let mut angle_rms_deg = [0.0; 3];
            for c in 0..3 {
                for a in angles {
                    let x = a[c].to_degrees();
                    range_deg[c] = [range_deg[c][0].min(x), range_deg[c][1].max(x)];
                }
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
                    MethodMetrics {
                        method: m.method,
                        peak: peak_norm(moment),
                        rms: rms(moment
                            .iter()
                            .zip(&exact.moment)
                            .map(|(a, e)| (a - e).norm())),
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
    fn angle_difference_wraps() {
        assert!((angle_diff(PI - 0.1, -PI + 0.1) + 0.2).abs() < 1e-12);
        assert!((angle_diff(0.3, 0.1) - 0.2).abs() < 1e-12);
    }
}
