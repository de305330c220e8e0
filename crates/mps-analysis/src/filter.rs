//! Zero-phase low-pass filtering and a centred moving average.

use std::f64::consts::PI;

use crate::AnalysisError;
use crate::series::{check_finite, check_len, check_positive};

/// Quality factors of the two second-order sections of the 4th-order Butterworth low-pass:
/// `Q = 1 / (2 cos theta)` for the prototype pole angles `theta = 22.5 deg` and `67.5 deg`.
const BUTTERWORTH4_Q: [f64; 2] = [0.541_196_100_146_197, 1.306_562_964_876_376_4];

/// Pad length in multiples of the filter's longest time constant. The filter starts from the steady
/// state of the first padded value, and the start transient must die out inside the pad. Measured on a
/// 0.5 Hz sine and a ramp (100 Hz sampling, cutoffs 1-2.5 Hz), the largest end error falls from 3.4e-3
/// (sine) and 1.5e-2 (ramp, 0.02 per sample) at 3 time constants to 3.2e-4 and 5.6e-4 at 6, beyond which
/// the sine's error stays at its odd-reflection floor of ~3.4e-4.
const PAD_TIME_CONSTANTS: f64 = 6.0;

/// Samples at each end of a filtered series that the analysis discards, in multiples of the filter's
/// longest time constant. Odd reflection makes the zero-phase output pass through the end samples
/// themselves, so an error in an end sample (noise, the MPS oscillation) leaks into the output near the
/// end. Measured: the response to a unit error in the last sample stays below 1.1e-2 beyond 3 time
/// constants, 8.3e-4 beyond 6 and 1.3e-4 beyond 8; 6 makes the leak < 1e-3 of the end error.
const EDGE_TIME_CONSTANTS: f64 = 6.0;

/// One second-order section `H(z) = b0 (1 + 2 z^-1 + z^-2) / (1 + a1 z^-1 + a2 z^-2)`, run in
/// transposed direct form II.
#[derive(Clone, Copy, Debug)]
struct Biquad {
    b0: f64,
    a1: f64,
    a2: f64,
}

impl Biquad {
    /// Low-pass section of quality factor `q` for the pre-warped cutoff `k = tan(pi fc dt)` (bilinear
    /// transform of `1 / (s^2 + s/q + 1)` with `s = (1 - z^-1) / (k (1 + z^-1))`).
    fn lowpass(k: f64, q: f64) -> Self {
        let norm = 1.0 / (1.0 + k / q + k * k);
        Self { b0: k * k * norm, a1: 2.0 * (k * k - 1.0) * norm, a2: (1.0 - k / q + k * k) * norm }
    }

    /// Decay time of the section's impulse response, in samples: the poles have radius `sqrt(a2)`,
    /// so the envelope falls by `e` every `-1 / ln sqrt(a2)` samples.
    fn time_constant_samples(&self) -> f64 {
        -1.0 / (0.5 * self.a2.ln())
    }

    /// Filters `x` in place, starting from the steady state of a constant input equal to `x[0]`
    /// (DC gain is one, so the state is `z1 = (1 - b0) x0`, `z2 = (b2 - a2) x0`).
    fn run(&self, x: &mut [f64]) {
        let (b0, b1, b2) = (self.b0, 2.0 * self.b0, self.b0);
        let x0 = x.first().copied().unwrap_or(0.0);
        let mut z1 = (1.0 - b0) * x0;
        let mut z2 = (b2 - self.a2) * x0;
        for v in x.iter_mut() {
            let input = *v;
            let y = b0 * input + z1;
            z1 = b1 * input - self.a1 * y + z2;
            z2 = b2 * input - self.a2 * y;
            *v = y;
        }
    }
}

/// Zero-phase 4th-order Butterworth low-pass of a uniformly sampled signal (sample interval `dt`,
/// cutoff `cutoff_hz`, where the single-pass gain is `1/sqrt 2`).
///
/// Two cascaded biquads designed by the bilinear transform with the cutoff pre-warped, run forward and
/// then backward ("filtfilt"): the phase cancels exactly, so peaks and zero crossings stay where they
/// are, and the magnitude response is the square of the single pass (`-6 dB` at the cutoff, 8th-order
/// roll-off). Before filtering, the signal is extended at both ends by odd reflection about the end
/// values (`2 x[0] - x[i]`), six times the filter's longest time constant long (capped at `len - 1`; the
/// time constant is `0.42 / cutoff_hz` seconds), and the filter starts from the steady state of the first
/// padded value, so the start transient dies out inside the pad and the ends do not ring.
///
/// A property of odd reflection to keep in mind: the output passes through the first and last samples
/// themselves, so a noisy end sample pulls the output near that end (its influence falls below 1e-3 after
/// six time constants). [`crate::shedding`] and [`crate::force_statistics`] discard that much at each end
/// of the filtered series.
///
/// This is what removes the MPS method's spurious high-frequency pressure oscillation from the force
/// signals (seed paper, Fig. 8: filtered vs unfiltered lift). Choose the cutoff a few times above the
/// shedding frequency.
///
/// # Errors
/// Empty or non-finite `values`, a non-positive `dt` or `cutoff_hz`, or a cutoff not below the Nyquist
/// frequency `1 / (2 dt)`.
pub fn lowpass_zero_phase(values: &[f64], dt: f64, cutoff_hz: f64) -> Result<Vec<f64>, AnalysisError> {
    check_len("values", values.len(), 1)?;
    check_finite("values", values)?;
    let (sections, tau) = design(dt, cutoff_hz)?;
    let n = values.len();
    let pad = ((PAD_TIME_CONSTANTS * tau).ceil() as usize).min(n - 1);
    let (first, last) = (values[0], values[n - 1]);
    let mut ext = Vec::with_capacity(n + 2 * pad);
    ext.extend((1..=pad).rev().map(|i| 2.0 * first - values[i]));
    ext.extend_from_slice(values);
    ext.extend((1..=pad).map(|i| 2.0 * last - values[n - 1 - i]));

    for s in &sections {
        s.run(&mut ext);
    }
    ext.reverse();
    for s in &sections {
        s.run(&mut ext);
    }
    ext.reverse();
    Ok(ext[pad..pad + n].to_vec())
}

/// The two biquads for `cutoff_hz` at sample interval `dt`, and the longest time constant in samples.
fn design(dt: f64, cutoff_hz: f64) -> Result<([Biquad; 2], f64), AnalysisError> {
    check_positive("dt", dt, "the sample interval must be positive and finite")?;
    check_positive("cutoff_hz", cutoff_hz, "the filter cutoff must be a positive, finite frequency")?;
    let nyquist_hz = 0.5 / dt;
    if cutoff_hz >= nyquist_hz {
        return Err(AnalysisError::CutoffAboveNyquist { cutoff_hz, nyquist_hz });
    }
    let k = (PI * cutoff_hz * dt).tan();
    let sections = BUTTERWORTH4_Q.map(|q| Biquad::lowpass(k, q));
    let tau = sections.iter().map(Biquad::time_constant_samples).fold(0.0, f64::max);
    // A cutoff so low that round-off puts the poles on the unit circle: treat the memory as unbounded
    // (the pad and the discarded edges are then capped by the signal length).
    let tau = if tau.is_finite() && tau > 0.0 { tau } else { f64::INFINITY };
    Ok((sections, tau))
}

/// Number of samples at each end of a [`lowpass_zero_phase`] output that are affected by the end
/// samples (see `EDGE_TIME_CONSTANTS`).
pub(crate) fn edge_samples(dt: f64, cutoff_hz: f64) -> Result<usize, AnalysisError> {
    let (_, tau) = design(dt, cutoff_hz)?;
    Ok((EDGE_TIME_CONSTANTS * tau).ceil() as usize)
}

/// Centred moving average over `window` samples (`window` odd). Near the ends the window shrinks
/// symmetrically to the samples available, so the average stays centred (zero phase) everywhere; the
/// first and last values are therefore unchanged.
///
/// A cruder alternative to [`lowpass_zero_phase`]: its frequency response has large side lobes, so it
/// only damps, rather than removes, an oscillation that is not a multiple of the window.
///
/// # Errors
/// Empty or non-finite `values`, or an even or zero `window`.
pub fn moving_average_centred(values: &[f64], window: usize) -> Result<Vec<f64>, AnalysisError> {
    check_len("values", values.len(), 1)?;
    check_finite("values", values)?;
    if window.is_multiple_of(2) {
        return Err(AnalysisError::InvalidParameter {
            name: "window",
            value: window as f64,
            requirement: "a centred moving average needs an odd number of samples (1, 3, 5, ...)",
        });
    }
    let n = values.len();
    let half = window / 2;
    // Prefix sums of the deviation from the first value keep the round-off small for offset signals.
    let base = values[0];
    let mut prefix = Vec::with_capacity(n + 1);
    prefix.push(0.0);
    let mut acc = 0.0;
    for v in values {
        acc += v - base;
        prefix.push(acc);
    }
    Ok((0..n)
        .map(|i| {
            let h = half.min(i).min(n - 1 - i);
            let (lo, hi) = (i - h, i + h + 1);
            base + (prefix[hi] - prefix[lo]) / (hi - lo) as f64
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sine(n: usize, dt: f64, f: f64, amp: f64) -> Vec<f64> {
        (0..n).map(|i| amp * (2.0 * PI * f * i as f64 * dt).sin()).collect()
    }

    /// Index of the largest sample in `x[lo..hi]`.
    fn argmax(x: &[f64], lo: usize, hi: usize) -> usize {
        (lo..hi).fold(lo, |best, i| if x[i] > x[best] { i } else { best })
    }

    #[test]
    fn filtfilt_is_zero_phase_and_passes_low_frequencies() {
        // 0.5 Hz sine, 100 Hz sampling, cutoff 5 Hz. filtfilt gain at f/fc = 0.1 is
        // 1 / (1 + 0.1^8) = 1 - 1e-8, and its phase is exactly zero, so the peaks must sit on the same
        // sample (tolerance: one sample, the resolution of an arg-max) and the amplitude must agree within
        // 1 % (the expected deviation is ~1e-8 in the interior; at the ends the odd reflection and
        // steady-state start keep it far below 1 %, checked on the whole record).
        let (dt, f) = (0.01, 0.5);
        let x = sine(4000, dt, f, 1.0);
        let y = lowpass_zero_phase(&x, dt, 5.0).unwrap();
        let period = (1.0 / (f * dt)).round() as usize;
        for c in 0..(x.len() / period) {
            let (lo, hi) = (c * period, (c + 1) * period);
            let (ix, iy) = (argmax(&x, lo, hi), argmax(&y, lo, hi));
            assert!(ix.abs_diff(iy) <= 1, "cycle {c}: peak at {ix} vs {iy}");
            assert!((y[iy] / x[ix] - 1.0).abs() < 0.01, "cycle {c}: amplitude ratio {}", y[iy] / x[ix]);
        }
        let worst = x.iter().zip(&y).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert!(worst < 0.01, "largest pointwise deviation {worst} (ends must not ring)");
    }

    #[test]
    fn filtfilt_removes_high_frequency() {
        // 40 Hz at cutoff 2.5 Hz, 100 Hz sampling: with the pre-warped bilinear design each section's gain
        // there is 6.5e-4, so the cascade's is 4.3e-7 and filtfilt's 1.8e-13 (round-off level). Away from
        // the ends (beyond `edge_samples`) the residual of the amplitude-2 oscillation must be at most the
        // end leak 1e-3 x 2: tested at 2e-3. At the very ends the output passes through the end samples
        // (odd reflection), which is why the analysis discards the edges.
        let dt = 0.01;
        let x = sine(4000, dt, 40.0, 2.0);
        let y = lowpass_zero_phase(&x, dt, 2.5).unwrap();
        let edge = edge_samples(dt, 2.5).unwrap();
        let worst = y[edge..4000 - edge].iter().map(|v| v.abs()).fold(0.0, f64::max);
        assert!(worst < 2e-3, "residual {worst}");
        let middle = y[1000..3000].iter().map(|v| v.abs()).fold(0.0, f64::max);
        assert!(middle < 1e-10, "residual in the middle {middle}");
        // Up to the kernel tail beyond the pad (measured 6e-6), the output passes through the end sample.
        assert!((y[3999] - x[3999]).abs() < 1e-4, "end {} vs {}", y[3999], x[3999]);
    }

    #[test]
    fn constant_and_linear_signals_pass_unchanged() {
        // A constant passes to round-off (unit DC gain, steady-state start).
        let c = vec![2.5; 300];
        let y = lowpass_zero_phase(&c, 0.01, 1.0).unwrap();
        assert!(y.iter().all(|v| (v - 2.5).abs() < 1e-12));
        // A ramp: odd reflection continues it exactly, but the filter starts from the steady state of a
        // constant, so a start transient of (group delay 42 samples) x (slope 0.02) = 0.83 must decay inside
        // the pad of 6 time constants (e^-6 = 2.5e-3, times the overshoot of the Q = 1.31 section). The
        // measured largest error is 5.6e-4; tested at 1e-3.
        let x: Vec<f64> = (0..500).map(|i| 3.0 + 0.02 * i as f64).collect();
        let y = lowpass_zero_phase(&x, 0.01, 1.0).unwrap();
        let worst = x.iter().zip(&y).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert!(worst < 1e-3, "largest ramp error {worst}");
        assert_eq!(lowpass_zero_phase(&[4.0], 0.01, 1.0).unwrap(), vec![4.0]);
    }

    #[test]
    fn filter_rejects_bad_input() {
        assert!(matches!(lowpass_zero_phase(&[], 0.01, 1.0), Err(AnalysisError::TooShort { .. })));
        assert!(matches!(
            lowpass_zero_phase(&[0.0, f64::NAN], 0.01, 1.0),
            Err(AnalysisError::NonFinite { index: 1, .. })
        ));
        assert!(matches!(
            lowpass_zero_phase(&[0.0, 1.0], 0.01, 50.0),
            Err(AnalysisError::CutoffAboveNyquist { .. })
        ));
        assert!(matches!(
            lowpass_zero_phase(&[0.0, 1.0], 0.0, 1.0),
            Err(AnalysisError::InvalidParameter { name: "dt", .. })
        ));
        assert!(matches!(
            lowpass_zero_phase(&[0.0, 1.0], 0.01, -1.0),
            Err(AnalysisError::InvalidParameter { name: "cutoff_hz", .. })
        ));
    }

    #[test]
    fn moving_average() {
        let x = [1.0, 2.0, 3.0, 10.0, 5.0];
        let y = moving_average_centred(&x, 3).unwrap();
        let expected = [1.0, 2.0, 5.0, 6.0, 5.0];
        for (a, b) in y.iter().zip(&expected) {
            assert!((a - b).abs() < 1e-12, "{y:?}");
        }
        assert_eq!(moving_average_centred(&x, 1).unwrap(), x.to_vec());
        assert!(matches!(
            moving_average_centred(&x, 4),
            Err(AnalysisError::InvalidParameter { name: "window", .. })
        ));
        assert!(matches!(
            moving_average_centred(&x, 0),
            Err(AnalysisError::InvalidParameter { name: "window", .. })
        ));
        // A window of exactly one period removes a sine in the interior (to round-off).
        let s = sine(1000, 0.01, 1.0, 1.0);
        let m = moving_average_centred(&s, 101).unwrap();
        // 101 samples cover 1.01 periods; the residual is at most 1/101 of the amplitude.
        assert!(m[100..900].iter().all(|v| v.abs() < 1.0 / 101.0 + 1e-12));
    }
}
