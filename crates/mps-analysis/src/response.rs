//! The settled amplitude of an oscillation that builds up: how large a body's steady cycles are once its
//! response has stopped growing, and whether it has.
//!
//! A body on springs passes through a growth of many cycles before it settles (tens of seconds at the edges
//! of the lock-in range), so the largest excursion over an analysis window and its rms both mix the growth
//! in. Here each whole cycle gets its own amplitude, only the cycles of the window's late half count, and a
//! trend compares the later of those cycles with the earlier ones.

use serde::{Deserialize, Serialize};

use crate::AnalysisError;
use crate::series::{check_series, resample_uniform};
use crate::signal::{mean_unchecked, upward_crossings};
use crate::stats::{extreme_indices, refined_extreme};

/// Fewest whole cycles the late half of a window must hold for [`settled_amplitude`] to give a figure.
pub const SETTLED_MIN_CYCLES: usize = 2;

/// The late cycles of an oscillating signal ([`settled_amplitude`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SettledAmplitude {
    /// Mean cycle amplitude over the late half of the window, in the signal's units: `(max - min) / 2` of
    /// each whole cycle between successive upward zero crossings of the mean-removed signal whose start
    /// lies in the second half of the window's time span.
    pub amplitude: f64,
    /// Smallest of those cycle amplitudes.
    pub least: f64,
    /// Largest of those cycle amplitudes.
    pub largest: f64,
    /// Number of those cycles (0 for a signal that does not move at all).
    pub cycles: usize,
    /// `(mean of the later half of those cycles - mean of the earlier half) / amplitude` (an odd middle
    /// cycle belongs to neither): near zero once the response has settled, positive while it still grows,
    /// negative while it decays.
    pub trend: f64,
}

/// The settled amplitude of `values` sampled at `times` (already cut to the analysis window): the cycles of
/// the window's late half, their mean amplitude and trend. `None` when the late half holds fewer than
/// [`SETTLED_MIN_CYCLES`] whole cycles (the oscillation has not built up, or the window is too short); a
/// signal that never leaves its mean has amplitude 0 and no cycles.
///
/// The series is resampled to a uniform grid first (an adaptive time step); maxima and minima are refined
/// by a parabola through the three samples around them; crossings use the hysteresis of
/// [`crate::shedding`] (half the rms), so a small ripple on a large cycle is not a cycle of its own. The
/// signal is not filtered: it is meant for a body's displacement, which the pressure noise does not reach.
///
/// # Errors
/// Fewer than 3 samples, mismatched lengths, NaN/infinite values, non-increasing times.
pub fn settled_amplitude(times: &[f64], values: &[f64]) -> Result<Option<SettledAmplitude>, AnalysisError> {
    check_series(times, "displacement", values, 3)?;
    let (dt, y) = resample_uniform(times, values)?;
    let m = mean_unchecked(&y);
    let y: Vec<f64> = y.iter().map(|v| v - m).collect();
    if y.iter().all(|v| *v == 0.0) {
        return Ok(Some(SettledAmplitude {
            amplitude: 0.0,
            least: 0.0,
            largest: 0.0,
            cycles: 0,
            trend: 0.0,
        }));
    }
    let half_span = 0.5 * (y.len() - 1) as f64 * dt;
    let amplitudes: Vec<f64> = upward_crossings(&y)
        .windows(2)
        .filter(|w| w[0].position * dt >= half_span)
        .map(|w| {
            let (i_max, i_min) = extreme_indices(&y, w[0].index, w[1].index + 1);
            0.5 * (refined_extreme(&y, i_max) - refined_extreme(&y, i_min))
        })
        .collect();
    let n = amplitudes.len();
    if n < SETTLED_MIN_CYCLES {
        return Ok(None);
    }
    let amplitude = mean_unchecked(&amplitudes);
    let h = n / 2;
    let trend = (mean_unchecked(&amplitudes[n - h..]) - mean_unchecked(&amplitudes[..h])) / amplitude;
    Ok(Some(SettledAmplitude {
        amplitude,
        least: amplitudes.iter().copied().fold(f64::INFINITY, f64::min),
        largest: amplitudes.iter().copied().fold(0.0, f64::max),
        cycles: n,
        trend,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// `a(t) sin(2 pi f t)` sampled every `dt` from 0 to `end`.
    fn signal(a: impl Fn(f64) -> f64, f: f64, dt: f64, end: f64) -> (Vec<f64>, Vec<f64>) {
        let times: Vec<f64> = (0..=(end / dt).round() as usize).map(|i| i as f64 * dt).collect();
        let values = times.iter().map(|&t| a(t) * (2.0 * PI * f * t).sin()).collect();
        (times, values)
    }

    #[test]
    fn a_steady_sinusoid_gives_its_amplitude_and_no_trend() {
        // A/D 0.43 at 0.55 Hz over 60 s sampled at the VIV case's 4 ms step: the late half (30-60 s) holds
        // 16 whole cycles; the parabola through the samples at a peak is exact to (2 pi f dt)^4.
        let (t, y) = signal(|_| 0.43, 0.55, 0.004, 60.0);
        let s = settled_amplitude(&t, &y).unwrap().expect("cycles");
        assert!((s.amplitude - 0.43).abs() < 1e-9 && (s.largest - s.least) < 1e-9, "{s:?}");
        assert!(s.trend.abs() < 1e-9, "{s:?}");
        assert!((15..=17).contains(&s.cycles), "{s:?}");
    }

    #[test]
    fn a_growing_response_shows_its_growth_as_the_trend() {
        // a(t) = e^(t / 40): a(t) sin(2 pi f t) repeats itself scaled by r = e^(T / 40) every period T, so the
        // late cycles' amplitudes are a geometric series a_k = a_0 r^k; with n of them and h = n / 2 in each
        // half the trend is (mean of the last h - mean of the first h) / mean of all
        // = (r^(n - h) - 1) (r^h - 1) n / (h (r^n - 1)), and largest / least = r^(n - 1).
        let f = 0.55;
        let (t, y) = signal(|t| (t / 40.0).exp(), f, 0.004, 60.0);
        let s = settled_amplitude(&t, &y).unwrap().expect("cycles");
        let r = (1.0 / (40.0 * f)).exp();
        let (n, h) = (s.cycles as i32, (s.cycles / 2) as i32);
        let expected =
            (r.powi(n - h) - 1.0) * (r.powi(h) - 1.0) * f64::from(n) / (f64::from(h) * (r.powi(n) - 1.0));
        assert!((s.trend - expected).abs() < 1e-6 * expected, "trend {} against {expected}", s.trend);
        assert!((s.largest / s.least - r.powi(n - 1)).abs() < 1e-6, "{s:?}");
        assert!(s.trend > 0.3, "a response growing by e over 40 s is not settled: {s:?}");
    }

    #[test]
    fn a_response_that_grew_and_settled_has_no_trend_over_its_late_half() {
        // Growth to 0.43 over the first 20 s, then steady: the late half (from 30 s) sees only the steady
        // cycles, unlike the window's largest excursion or rms, which hold the growth.
        let a = |t: f64| 0.43 * (1.0 - (-t / 5.0).exp()).min(1.0);
        let (t, y) = signal(a, 0.55, 0.004, 60.0);
        let s = settled_amplitude(&t, &y).unwrap().expect("cycles");
        assert!((s.amplitude - 0.43).abs() < 0.43 * 1e-2, "{s:?}");
        assert!(s.trend.abs() < 1e-3, "{s:?}");
    }

    #[test]
    fn too_few_late_cycles_or_a_body_at_rest() {
        // Two cycles in a 4 s window at 0.55 Hz: the late half holds at most one whole cycle.
        let (t, y) = signal(|_| 0.4, 0.55, 0.004, 4.0);
        assert_eq!(settled_amplitude(&t, &y).unwrap(), None);
        let rest = vec![0.25; t.len()];
        let s = settled_amplitude(&t, &rest).unwrap().expect("a body at rest has amplitude 0");
        assert_eq!((s.amplitude, s.cycles, s.trend), (0.0, 0, 0.0));
    }

    #[test]
    fn bad_input_is_an_error_not_a_panic() {
        let (t, mut y) = signal(|_| 0.4, 0.55, 0.004, 10.0);
        assert!(matches!(settled_amplitude(&t, &y[..5]), Err(AnalysisError::LengthMismatch { .. })));
        assert!(matches!(settled_amplitude(&t[..2], &y[..2]), Err(AnalysisError::TooShort { .. })));
        y[7] = f64::NAN;
        assert!(matches!(settled_amplitude(&t, &y), Err(AnalysisError::NonFinite { .. })));
    }
}
