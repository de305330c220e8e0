//! End-to-end checks of the public API on synthetic lift and drag signals.

use std::f64::consts::{PI, SQRT_2};

use mps_analysis::{
    AnalysisError, Shedding, SheddingParams, SheddingResult, after_time, force_statistics, rms_about_mean,
    shedding,
};

/// Knuth's MMIX linear congruential generator with Box-Muller normals: deterministic white noise.
struct Rng(u64);

impl Rng {
    fn new(seed: u64) -> Self {
        Self(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ 0x2545_F491_4F6C_DD1D)
    }

    /// Uniform in (0, 1).
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
        ((self.0 >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }

    fn normal(&mut self) -> f64 {
        let (u1, u2) = (self.uniform(), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (2.0 * PI * u2).cos()
    }
}

/// Shedding frequency of the synthetic wakes: 0.5 Hz. With D = 1 and U = 2.5 this is St = 0.2.
const F: f64 = 0.5;
const D: f64 = 1.0;
const U: f64 = 2.5;

fn uniform_times(seconds: f64, dt: f64) -> Vec<f64> {
    (0..(seconds / dt).round() as usize).map(|i| i as f64 * dt).collect()
}

fn periodic(result: Shedding) -> SheddingResult {
    match result {
        Shedding::Periodic(r) => r,
        Shedding::Steady { lift_rms } => panic!("expected shedding, got a steady wake (rms {lift_rms})"),
    }
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn pure_sine() {
    // 0.5 Hz sampled at 100 Hz for 40 s. The spectral estimate's error for pure tones is below 2e-3 padded
    // bins (measured 1.4e-3, see `spectral_peak_pure_tone_error_bound`), i.e. a relative error < 1.3e-5
    // at 20 cycles; the zero crossings of a sine are located by linear interpolation where its curvature
    // vanishes, so their intervals are exact to ~1e-9. Measured: 2.4e-7 (spectral) and 3e-11 (crossings).
    // The brief's 0.2 % is therefore far above both; it is what the tests assert.
    let times = uniform_times(40.0, 0.01);
    let lift: Vec<f64> = times.iter().map(|t| 0.8 * (2.0 * PI * F * t).sin()).collect();
    let r = periodic(shedding(&times, &lift, &SheddingParams::new(D, U)).unwrap());
    assert!(rel(r.frequency_hz, F) < 2e-3, "{r:?}");
    assert!(rel(r.frequency_zero_crossing_hz, F) < 2e-3, "{r:?}");
    // St = f D / U, exactly as computed from the frequencies.
    assert!(rel(r.strouhal, r.frequency_hz * D / U) < 1e-12);
    assert!(rel(r.strouhal_zero_crossing, r.frequency_zero_crossing_hz * D / U) < 1e-12);
    assert!(rel(r.strouhal, 0.2) < 2e-3, "{r:?}");
    // Duration 39.99 s x 0.5 Hz.
    assert!((r.cycles - 19.995).abs() < 0.01, "{r:?}");
    assert!(r.relative_disagreement < 2e-3, "{r:?}");
}

#[test]
fn noisy_sine_with_spurious_oscillation() {
    // Unit sine + white noise (std 0.3) + the MPS-like spurious oscillation at 40 Hz with amplitude 2.
    // Filter cutoff U / D = 2.5 Hz (default). After filtfilt the 40 Hz part is at round-off level and the
    // noise variance is 0.09 x (2.5 / 50) x 0.96 (noise bandwidth of |H|^4) = 4.3e-3, so the filtered rms
    // is sqrt(0.5 + 0.0043) / sqrt(0.5) = 1.0043 of the clean sine's (0.43 %), plus the scatter of a
    // finite record (the sine-noise cross term): measured 0.85 %, tested at 2 % ("within a few per cent").
    // The amplitude (mean of per-cycle (max - min) / 2) is biased up by the residual noise at the
    // extremes: measured 0.98 %, tested at 3 %. The frequency tolerance is the brief's 1 %; measured
    // errors are 1.5e-4 (spectral) and 4.8e-4 (crossings).
    let times = uniform_times(40.0, 0.01);
    let mut rng = Rng::new(42);
    let lift: Vec<f64> = times
        .iter()
        .map(|t| (2.0 * PI * F * t).sin() + 0.3 * rng.normal() + 2.0 * (2.0 * PI * 40.0 * t).sin())
        .collect();
    let params = SheddingParams::new(D, U);
    let r = periodic(shedding(&times, &lift, &params).unwrap());
    assert!(rel(r.frequency_hz, F) < 0.01, "{r:?}");
    assert!(rel(r.frequency_zero_crossing_hz, F) < 0.01, "{r:?}");
    assert!(r.relative_disagreement < 0.01, "{r:?}");

    let cd = vec![1.3; times.len()];
    let stats = force_statistics(&times, &cd, &lift, &params).unwrap();
    let clean_rms = 1.0 / SQRT_2;
    assert!(rel(stats.cl_rms, clean_rms) < 0.02, "filtered rms {} vs {clean_rms}", stats.cl_rms);
    assert!(rel(stats.cl_amplitude, 1.0) < 0.03, "{stats:?}");
    // Unfiltered, the rms is dominated by the spurious oscillation: sqrt(0.5 + 0.09 + 2) = 1.61.
    let raw_rms = rms_about_mean(&lift).unwrap();
    assert!(raw_rms > 2.0 * clean_rms, "raw rms {raw_rms}");
}

#[test]
fn jittered_sampling() {
    // Sample times jittered by up to +-30 % of the nominal 0.01 s interval (adaptive time steps). The
    // linear interpolation onto the median interval has an error below dt_max^2 / 8 x |x''| =
    // (0.016^2 / 8) x (pi)^2 = 3e-4 of the amplitude, which barely perturbs the frequency; the brief's
    // 0.5 % is tested. Measured errors: below 1e-6 for both methods and both samplings.
    let mut rng = Rng::new(3);
    let times: Vec<f64> = (0..4000).map(|i| (i as f64 + 0.6 * (rng.uniform() - 0.5)) * 0.01).collect();
    let lift: Vec<f64> = times.iter().map(|t| 0.5 * (2.0 * PI * F * t + 1.0).sin()).collect();
    let r = periodic(shedding(&times, &lift, &SheddingParams::new(D, U)).unwrap());
    assert!(rel(r.frequency_hz, F) < 5e-3, "{r:?}");
    assert!(rel(r.frequency_zero_crossing_hz, F) < 5e-3, "{r:?}");

    // A smoothly varying step (0.006 s to 0.014 s) as from an adaptive time step, same tolerance.
    let mut t = 0.0;
    let mut times = Vec::new();
    while t < 40.0 {
        times.push(t);
        t += 0.01 + 0.004 * (2.0 * PI * t / 7.3).sin();
    }
    let lift: Vec<f64> = times.iter().map(|t| (2.0 * PI * F * t).sin()).collect();
    let r = periodic(shedding(&times, &lift, &SheddingParams::new(D, U)).unwrap());
    assert!(rel(r.frequency_hz, F) < 5e-3, "{r:?}");
    assert!(rel(r.frequency_zero_crossing_hz, F) < 5e-3, "{r:?}");
}

#[test]
fn steady_wake() {
    // Constant lift plus noise of std 1e-5: the rms is 1e-5, two orders below the 1e-3 threshold.
    let times = uniform_times(40.0, 0.01);
    let mut rng = Rng::new(9);
    let lift: Vec<f64> = times.iter().map(|_| 0.05 + 1e-5 * rng.normal()).collect();
    match shedding(&times, &lift, &SheddingParams::new(D, U)).unwrap() {
        Shedding::Steady { lift_rms } => assert!(lift_rms < 1e-4, "rms {lift_rms}"),
        other => panic!("expected a steady wake, got {other:?}"),
    }
}

#[test]
fn too_few_cycles() {
    // 6 s of a 0.5 Hz sine: 3 cycles. With only 3 cycles the Hann main lobe (half-width 2 / T) and the
    // negative-frequency image (6 bins away) bias the peak; measured cycles = 2.9987 (duration 5.99 s),
    // tested at +-0.01.
    let times = uniform_times(6.0, 0.01);
    let lift: Vec<f64> = times.iter().map(|t| (2.0 * PI * F * t).sin()).collect();
    let err = shedding(&times, &lift, &SheddingParams::new(D, U)).unwrap_err();
    match err {
        AnalysisError::TooFewCycles { cycles, needed } => {
            assert!((cycles - 3.0).abs() < 0.01, "cycles {cycles}");
            assert_eq!(needed, 5.0);
        }
        other => panic!("expected TooFewCycles, got {other:?}"),
    }
    let msg = err.to_string();
    assert!(msg.contains("only 3.0 shedding cycles") && msg.contains("run longer"), "{msg}");
    // The same series is accepted when fewer cycles are allowed.
    let lenient = SheddingParams { min_cycles: 2.5, ..SheddingParams::new(D, U) };
    assert!(matches!(shedding(&times, &lift, &lenient), Ok(Shedding::Periodic(_))));
}

#[test]
fn bad_input_gives_clear_errors() {
    let params = SheddingParams::new(D, U);
    let times = uniform_times(40.0, 0.01);
    let lift: Vec<f64> = times.iter().map(|t| (2.0 * PI * F * t).sin()).collect();

    let mut nan = lift.clone();
    nan[123] = f64::NAN;
    let err = shedding(&times, &nan, &params).unwrap_err();
    assert!(matches!(err, AnalysisError::NonFinite { series: "lift", index: 123, .. }), "{err:?}");
    assert!(err.to_string().contains("lift[123] is NaN"), "{err}");

    let err = shedding(&times[..100], &lift, &params).unwrap_err();
    assert!(matches!(err, AnalysisError::LengthMismatch { len: 4000, times_len: 100, .. }), "{err:?}");
    assert!(err.to_string().contains("one value per time sample"), "{err}");

    let mut back = times.clone();
    back[50] = back[49];
    let err = shedding(&back, &lift, &params).unwrap_err();
    assert!(matches!(err, AnalysisError::NonIncreasingTime { index: 50, .. }), "{err:?}");
    assert!(err.to_string().contains("not strictly increasing at index 50"), "{err}");

    let err = shedding(&[], &[], &params).unwrap_err();
    assert!(matches!(err, AnalysisError::TooShort { len: 0, .. }), "{err:?}");

    let bad = SheddingParams { diameter: 0.0, ..params };
    assert!(matches!(
        shedding(&times, &lift, &bad),
        Err(AnalysisError::InvalidParameter { name: "diameter", .. })
    ));
    let bad = SheddingParams { max_frequency_hz: 0.01, ..params };
    assert!(matches!(
        shedding(&times, &lift, &bad),
        Err(AnalysisError::InvalidParameter { name: "max_frequency_hz", .. })
    ));
    // Cutoff above the Nyquist frequency of 50 Hz.
    let bad = SheddingParams { filter_cutoff_hz: Some(60.0), ..params };
    assert!(matches!(shedding(&times, &lift, &bad), Err(AnalysisError::CutoffAboveNyquist { .. })));
}

#[test]
fn transient_then_shedding() {
    // A growing start-up (first 10 s) followed by saturated shedding; after_time removes the transient.
    let times = uniform_times(50.0, 0.01);
    let lift: Vec<f64> = times
        .iter()
        .map(|&t| {
            (1.0 - (-t / 2.0).exp()) * 0.4 * (2.0 * PI * F * t).sin() + if t < 10.0 { 0.3 } else { 0.0 }
        })
        .collect();
    let (t, l) = after_time(&times, &lift, 10.0).unwrap();
    assert!(t[0] >= 10.0);
    let r = periodic(shedding(&t, &l, &SheddingParams::new(D, U)).unwrap());
    // Envelope within 0.7 % of saturation after 10 s; same 0.2 % tolerance as the pure sine (measured
    // 2.4e-7).
    assert!(rel(r.frequency_hz, F) < 2e-3, "{r:?}");
}
