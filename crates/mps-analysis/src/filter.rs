//! Zero-phase low-pass filtering and a centred moving average.

use std::f64::consts::PI;

use crate::AnalysisError;
use crate::series::{check_finite, check_len, check_positive};

/// Quality factors of the two second-order sections of the 4th-order Butterworth low-pass:
/// `Q = 1 / (2 cos theta)` for the prototype pole angles `theta = 22.5 deg` and `67.5 deg`.
const BUTTERWORTH4_Q: [f64; 2] = [0.541_196_100_146_197, 1.306_562_964_876_376_4];

/// Pad length in multiples of the filter's longest time constant.
const PAD_TIME_CONSTANTS: f64 = 3.0;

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
/// values (`2 x[0] - x[i]`), three times the filter's longest time constant long (capped at `len - 1`),
/// and the filter starts from the steady state of the first padded value, so the ends do not ring.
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
    check_positive("dt", dt, "the sample interval must be positive and finite")?;
    check_positive("cutoff_hz", cutoff_hz, "the filter cutoff must be a positive, finite frequency")?;
    let nyquist_hz = 0.5 / dt;
    if cutoff_hz >= nyquist_hz {
        return Err(AnalysisError::CutoffAboveNyquist { cutoff_hz, nyquist_hz });
    }
    let k = (PI * cutoff_hz * dt).tan();
    let sections = BUTTERWORTH4_Q.map(|q| Biquad::lowpass(k, q));
    let tau = sections.iter().map(Biquad::time_constant_samples).fold(0.0, f64::max);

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
    if window % 2 == 0 {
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
        // 40 Hz at cutoff 2.5 Hz: the single-pass gain is 1/sqrt(1 + 16^8) = 2.3e-5, squared by filtfilt
        // to 5.4e-10; the transient of the odd-reflected ends is bounded by the same order. Test at 1e-6.
        let dt = 0.01;
        let x = sine(4000, dt, 40.0, 2.0);
        let y = lowpass_zero_phase(&x, dt, 2.5).unwrap();
        let worst = y.iter().map(|v| v.abs()).fold(0.0, f64::max);
        assert!(worst < 1e-6, "residual {worst}");
    }

    #[test]
    fn constant_and_linear_signals_pass_unchanged() {
        // Odd reflection continues a straight line exactly and the filter has unit DC gain and zero phase,
        // so a ramp passes to round-off (tolerance 1e-9 on values of order 10).
        let x: Vec<f64> = (0..500).map(|i| 3.0 + 0.02 * i as f64).collect();
        let y = lowpass_zero_phase(&x, 0.01, 1.0).unwrap();
        for (a, b) in x.iter().zip(&y) {
            assert!((a - b).abs() < 1e-9, "{a} vs {b}");
        }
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
