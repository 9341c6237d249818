//! The embedded synthetic trial against its ground truth: how close the multibody
//! optimisation brings the joint centres, from markers with soft-tissue artefact and noise.

use kid3d::mbo::{Chain, multibody_optimisation};
use kid3d::synth::{DEFAULT_SEED, synthetic_gait};
use nalgebra::Vector3;

/// RMS and max distance (m) over frames between estimated and true points.
fn distance(est: &[Vector3<f64>], truth: &[Vector3<f64>]) -> (f64, f64) {
    let d: Vec<f64> = est.iter().zip(truth).map(|(a, b)| (a - b).norm()).collect();
    let rms = (d.iter().map(|x| x * x).sum::<f64>() / d.len() as f64).sqrt();
    (rms, d.iter().copied().fold(0.0, f64::max))
}

/// Joint centres (ankle = shank rD, knee = thigh rD, hip = thigh rP) of a trial.
fn centres(t: &kid3d::Trial) -> [Vec<Vector3<f64>>; 3] {
    [
        t.segments[2].q.iter().map(|q| q.rd).collect(),
        t.segments[3].q.iter().map(|q| q.rd).collect(),
        t.segments[3].q.iter().map(|q| q.rp).collect(),
    ]
}

#[test]
fn sss_recovers_the_true_joint_centres_within_the_artefact_level() {
    let synth = synthetic_gait(DEFAULT_SEED);
    let sol = multibody_optimisation(&synth.trial, Chain::Sss).unwrap();
    assert_eq!(sol.report.n_failed(), 0, "{}", sol.report);
    let true_q: Vec<Vec<_>> = synth.truth.segments.iter().map(|s| s.q.clone()).collect();
    let truth = [
        true_q[2].iter().map(|q| q.rd).collect::<Vec<_>>(),
        true_q[3].iter().map(|q| q.rd).collect(),
        true_q[3].iter().map(|q| q.rp).collect(),
    ];
    let before = centres(&synth.trial);
    let after = centres(&sol.trial);
    for (k, name) in ["ankle", "knee", "hip"].iter().enumerate() {
        let (rms0, max0) = distance(&before[k], &truth[k]);
        let (rms, max) = distance(&after[k], &truth[k]);
        eprintln!(
            "{name}: joint centre error before MBO {:.1} mm RMS ({:.1} max), after SSS {:.1} mm RMS ({:.1} max)",
            rms0 * 1e3,
            max0 * 1e3,
            rms * 1e3,
            max * 1e3
        );
        // The artefact is a few mm (largest on the thigh) plus 0.5 mm of noise. Measured
        // with seed DEFAULT_SEED (four cycles): 2.8/4.1 (ankle), 4.0/5.9 (knee), 4.5/8.3
        // (hip) mm RMS/max after SSS, against 3.7/6.3, 8.4/14.0, 6.6/11.8 before. Bounds: 6 mm RMS and
        // 10 mm max, and the optimisation must bring every centre closer to the truth.
        assert!(
            rms < 0.006 && max < 0.010,
            "{name}: {rms} m RMS, {max} m max"
        );
        assert!(
            rms < rms0,
            "{name}: SSS should improve on the segment-wise Q"
        );
    }
}
