//! Contact on a force plate: where its normal load is on, with hysteresis so that noise
//! around a threshold does not split a contact.
//!
//! A contact is a maximal run of frames whose normal load is at least the *off* threshold
//! and which reaches the *on* threshold somewhere (a Schmitt trigger, extended back to where
//! the load rose above *off*). Runs separated by fewer than `max_gap` seconds are merged;
//! runs shorter than `min_duration` are rejected (reported, not used). A frame whose load is
//! not finite (a channel out of range) is never in contact and is reported.

use std::ops::Range;

use crate::error::{GaitError, Result};

/// Thresholds and durations of contact detection, with documented defaults.
///
/// ```
/// use kid3d_gait::contact::ContactOptions;
/// let o = ContactOptions::default();
/// assert_eq!((o.on, o.off), (20.0, 10.0));
/// assert!(o.validate().is_ok());
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactOptions {
    /// Load (N) that starts a contact (default 20 N).
    pub on: f64,
    /// Load (N) below which a contact ends (default 10 N; at most `on`).
    pub off: f64,
    /// Contacts shorter than this (s) are rejected (default 0.05 s).
    pub min_duration: f64,
    /// Contacts separated by less than this (s) are one (default 0.02 s).
    pub max_gap: f64,
}

impl Default for ContactOptions {
    fn default() -> Self {
        ContactOptions {
            on: 20.0,
            off: 10.0,
            min_duration: 0.05,
            max_gap: 0.02,
        }
    }
}

impl ContactOptions {
    /// Checks the options.
    ///
    /// # Errors
    /// [`GaitError::InvalidOption`] unless `0 < off ≤ on` and the durations are finite and
    /// not negative.
    pub fn validate(&self) -> Result<()> {
        let bad = |name, value, reason| {
            Err(GaitError::InvalidOption {
                name,
                value,
                reason,
            })
        };
        if !(self.off.is_finite() && self.off > 0.0) {
            return bad(
                "contact off threshold",
                self.off,
                "must be finite and positive",
            );
        }
        if !(self.on.is_finite() && self.on >= self.off) {
            return bad(
                "contact on threshold",
                self.on,
                "must be finite and at least the off threshold",
            );
        }
        if !(self.min_duration.is_finite() && self.min_duration >= 0.0) {
            return bad(
                "minimum contact duration",
                self.min_duration,
                "must be finite, ≥ 0",
            );
        }
        if !(self.max_gap.is_finite() && self.max_gap >= 0.0) {
            return bad("maximum contact gap", self.max_gap, "must be finite, ≥ 0");
        }
        Ok(())
    }
}

/// Why a run of loaded frames is not used as a contact.
#[derive(Clone, Debug, PartialEq)]
pub enum Rejection {
    /// Shorter than [`ContactOptions::min_duration`].
    TooShort {
        /// Its duration (s).
        duration: f64,
    },
}

/// The contacts of one plate.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Contacts {
    /// The contacts, as half-open frame ranges, in order.
    pub runs: Vec<Range<usize>>,
    /// Loaded runs that were rejected, and why.
    pub rejected: Vec<(Range<usize>, Rejection)>,
    /// Frames whose load is not finite, as ranges.
    pub non_finite: Vec<Range<usize>>,
}

impl Contacts {
    /// Whether frame `i` is in a contact.
    pub fn contains(&self, i: usize) -> bool {
        // runs are sorted and disjoint
        let k = self.runs.partition_point(|r| r.end <= i);
        self.runs.get(k).is_some_and(|r| r.contains(&i))
    }

    /// A mask of the contact frames over `n` frames.
    pub fn mask(&self, n: usize) -> Vec<bool> {
        let mut m = vec![false; n];
        for r in &self.runs {
            m[r.start.min(n)..r.end.min(n)].fill(true);
        }
        m
    }
}

/// Ranges of the frames where `pred` holds.
pub(crate) fn ranges(n: usize, pred: impl Fn(usize) -> bool) -> Vec<Range<usize>> {
    let mut out: Vec<Range<usize>> = Vec::new();
    for i in 0..n {
        if pred(i) {
            match out.last_mut() {
                Some(r) if r.end == i => r.end = i + 1,
                _ => out.push(i..i + 1),
            }
        }
    }
    out
}

/// The contacts of a normal-load series `load` (N, one a frame at `rate` Hz).
///
/// # Errors
/// [`GaitError::InvalidOption`] for invalid options or rate.
///
/// ```
/// use kid3d_gait::contact::{contacts, ContactOptions};
/// // a stance of 30 frames whose load dips to 15 N (between off and on) in its middle,
/// // and a 2-frame spike of noise
/// let mut load = vec![0.0; 100];
/// for i in 10..40 { load[i] = if i == 25 { 15.0 } else { 600.0 }; }
/// load[70] = 50.0; load[71] = 50.0;
/// let c = contacts(&load, 100.0, &ContactOptions::default()).unwrap();
/// assert_eq!(c.runs, vec![10..40]);          // one contact, not split at 25
/// assert_eq!(c.rejected.len(), 1);            // the spike: too short
/// ```
pub fn contacts(load: &[f64], rate: f64, options: &ContactOptions) -> Result<Contacts> {
    options.validate()?;
    if !(rate.is_finite() && rate > 0.0) {
        return Err(GaitError::InvalidOption {
            name: "point rate",
            value: rate,
            reason: "must be finite and positive",
        });
    }
    let n = load.len();
    let non_finite = ranges(n, |i| !load[i].is_finite());
    // runs at or above `off` (NaN is below)
    let above = ranges(n, |i| load[i] >= options.off);
    let mut runs: Vec<Range<usize>> = above
        .into_iter()
        .filter(|r| load[r.clone()].iter().any(|&x| x >= options.on))
        .collect();
    // merge short gaps
    let max_gap = (options.max_gap * rate).round() as usize;
    let mut merged: Vec<Range<usize>> = Vec::with_capacity(runs.len());
    for r in runs.drain(..) {
        match merged.last_mut() {
            Some(last)
                if r.start - last.end <= max_gap
                    && (last.end..r.start).all(|i| load[i].is_finite()) =>
            {
                last.end = r.end
            }
            _ => merged.push(r),
        }
    }
    let mut out = Contacts {
        non_finite,
        ..Contacts::default()
    };
    for r in merged {
        let duration = r.len() as f64 / rate;
        if duration < options.min_duration {
            out.rejected.push((r, Rejection::TooShort { duration }));
        } else {
            out.runs.push(r);
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noise_around_one_threshold_does_not_split_a_contact() {
        // a load that hovers around 15 N (between off and on) with noise, inside a stance
        let mut load = vec![0.0; 200];
        for (i, x) in load.iter_mut().enumerate().take(150).skip(20) {
            *x = 400.0 * ((i - 20) as f64 / 130.0 * std::f64::consts::PI).sin() + 15.0;
        }
        for x in &mut load[20..30] {
            *x = 15.0 + 4.0 * (*x * 7.0).sin(); // wobbles 11..19 N
        }
        let c = contacts(&load, 100.0, &ContactOptions::default()).unwrap();
        assert_eq!(c.runs, vec![20..150]);
        assert!(c.contains(20) && c.contains(149) && !c.contains(150) && !c.contains(19));
    }

    #[test]
    fn a_single_threshold_would_split_it_and_the_gap_rule_merges_short_drops() {
        let mut load = vec![0.0; 100];
        load[10..50].fill(300.0);
        load[30] = 5.0; // one frame below off: a 0.01 s gap
        let c = contacts(&load, 100.0, &ContactOptions::default()).unwrap();
        assert_eq!(c.runs, vec![10..50]);
        let strict = ContactOptions {
            max_gap: 0.0,
            ..ContactOptions::default()
        };
        let c = contacts(&load, 100.0, &strict).unwrap();
        assert_eq!(c.runs, vec![10..30, 31..50]);
    }

    #[test]
    fn non_finite_loads_are_reported_and_never_contact() {
        let mut load = vec![500.0; 40];
        load[20] = f64::NAN;
        let c = contacts(&load, 100.0, &ContactOptions::default()).unwrap();
        assert_eq!(c.non_finite, vec![20..21]);
        assert_eq!(c.runs, vec![0..20, 21..40]);
    }

    #[test]
    fn bad_options_are_errors() {
        let o = ContactOptions {
            on: 5.0,
            ..ContactOptions::default()
        };
        assert!(contacts(&[0.0], 100.0, &o).is_err());
        assert!(contacts(&[0.0], 0.0, &ContactOptions::default()).is_err());
    }
}
