//! Mean, standard deviation, rms and the force-coefficient summary.

use serde::{Deserialize, Serialize};

use crate::AnalysisError;
use crate::series::{check_finite, check_len, check_series, resample_uniform};
use crate::shedding::SheddingParams;
use crate::signal::{filtered_about_mean, mean_unchecked, rms_unchecked, upward_crossings};

fn check_values(values: &[f64]) -> Result<(), AnalysisError> {
    check_len("values", values.len(), 1)?;
    check_finite("values", values)
}

/// Arithmetic mean of the samples (unweighted: resample adaptive-step series first, see
/// [`crate::resample_uniform`]).
///
/// # Errors
/// Empty input or a NaN/infinite value.
pub fn mean(values: &[f64]) -> Result<f64, AnalysisError> {
    check_values(values)?;
    Ok(mean_unchecked(values))
}

/// Population standard deviation `sqrt(mean((x - mean)^2))` (divides by `n`, not `n - 1`).
///
/// # Errors
/// Empty input or a NaN/infinite value.
pub fn std_dev(values: &[f64]) -> Result<f64, AnalysisError> {
    check_values(values)?;
    Ok(rms_unchecked(values))
}

/// Rms of the fluctuation about the mean, `sqrt(mean((x - mean)^2))`. Numerically the same as
/// [`std_dev`]; the name is the one used for the lift coefficient, whose mean is (nearly) zero.
///
/// # Errors
/// Empty input or a NaN/infinite value.
pub fn rms_about_mean(values: &[f64]) -> Result<f64, AnalysisError> {
    std_dev(values)
}

/// Summary statistics of the drag and lift coefficients over the analysed (transient-free) window.
///
/// Beware the usual factor-1.41 error: for a pure sinusoid the lift **amplitude** is `sqrt(2)` times the
/// lift **rms**. Papers quote either; compare like with like.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ForceStatistics {
    /// Time-averaged drag coefficient.
    pub cd_mean: f64,
    /// Population standard deviation of the (filtered) drag coefficient.
    pub cd_std: f64,
    /// Time-averaged lift coefficient (zero for a symmetric wake).
    pub cl_mean: f64,
    /// Rms of the (filtered) lift coefficient about its mean.
    pub cl_rms: f64,
    /// Lift amplitude: the mean over shedding cycles of `(max - min) / 2` of the filtered, mean-removed
    /// lift between successive upward zero crossings; `sqrt(2) * cl_rms` when there are fewer than two
    /// crossings (`amplitude_cycles == 0`).
    pub cl_amplitude: f64,
    /// Number of cycles averaged for `cl_amplitude`; 0 when the `sqrt(2) * rms` fallback was used.
    pub amplitude_cycles: usize,
}

/// Statistics of drag `cd` and lift `cl` sampled at `times` (already trimmed of the transient with
/// [`crate::after_time`]).
///
/// Both series are resampled to a uniform grid first, so the averages are time averages even with an
/// adaptive time step. Only [`SheddingParams::filter_cutoff_hz`] of `params` is used: when set, the
/// fluctuation statistics (`cd_std`, `cl_rms`, `cl_amplitude`) are taken from the zero-phase low-passed
/// series, so the MPS pressure oscillation does not inflate them, with the edges discarded as in
/// [`crate::shedding`]; the means are taken from the whole unfiltered series. Maxima and minima for the amplitude are refined by a parabola through the three
/// samples around them. Zero crossings use the same hysteresis as [`crate::shedding`].
///
/// For a pure sinusoid `cl_amplitude = sqrt(2) * cl_rms`; mixing the two is the usual factor-1.41 error.
///
/// # Errors
/// Fewer than 2 samples, mismatched lengths, NaN/infinite values, non-increasing times, an invalid
/// filter cutoff or one at or above the Nyquist frequency.
pub fn force_statistics(
    times: &[f64],
    cd: &[f64],
    cl: &[f64],
    params: &SheddingParams,
) -> Result<ForceStatistics, AnalysisError> {
    params.validate_filter()?;
    check_series(times, "cd", cd, 2)?;
    check_series(times, "cl", cl, 2)?;
    let (dt, cd_u) = resample_uniform(times, cd)?;
    let (_, cl_u) = resample_uniform(times, cl)?;
    let cd_mean = mean_unchecked(&cd_u);
    let cl_mean = mean_unchecked(&cl_u);
    let cd_f = filtered_about_mean(&cd_u, dt, params.filter_cutoff_hz)?;
    let cl_f = filtered_about_mean(&cl_u, dt, params.filter_cutoff_hz)?;
    let cd_std = rms_unchecked(&cd_f);
    let cl_rms = rms_unchecked(&cl_f);

    let crossings = upward_crossings(&cl_f);
    let amplitudes: Vec<f64> = crossings
        .windows(2)
        .map(|w| {
            let (lo, hi) = (w[0].index, w[1].index + 1);
            let (i_max, i_min) = extreme_indices(&cl_f, lo, hi);
            0.5 * (refined_extreme(&cl_f, i_max) - refined_extreme(&cl_f, i_min))
        })
        .collect();
    let (cl_amplitude, amplitude_cycles) = if amplitudes.is_empty() {
        (std::f64::consts::SQRT_2 * cl_rms, 0)
    } else {
        (mean_unchecked(&amplitudes), amplitudes.len())
    };
    Ok(ForceStatistics { cd_mean, cd_std, cl_mean, cl_rms, cl_amplitude, amplitude_cycles })
}

/// Indices of the largest and smallest sample of `y[lo..=hi]` (`hi` clamped to the end).
pub(crate) fn extreme_indices(y: &[f64], lo: usize, hi: usize) -> (usize, usize) {
    let hi = hi.min(y.len() - 1);
    let mut i_max = lo;
    let mut i_min = lo;
    for i in lo..=hi {
        if y[i] > y[i_max] {
            i_max = i;
        }
        if y[i] < y[i_min] {
            i_min = i;
        }
    }
    (i_max, i_min)
}

/// Value at the vertex of the parabola through samples `j - 1, j, j + 1` (the sample itself at the ends
/// or when the three points are collinear).
pub(crate) fn refined_extreme(y: &[f64], j: usize) -> f64 {
    if j == 0 || j + 1 >= y.len() {
        return y[j];
    }
    let (a, b, c) = (y[j - 1], y[j], y[j + 1]);
    let curvature = a - 2.0 * b + c;
    if curvature == 0.0 { b } else { b - (c - a) * (c - a) / (8.0 * curvature) }
}

#[cfg(test)]
mod tests {
    use std::f64::consts::{PI, SQRT_2};

    use super::*;

    #[test]
    fn basic_statistics() {
        let x = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(mean(&x).unwrap(), 2.5);
        // Population variance of 1..4 is 1.25.
        assert!((std_dev(&x).unwrap() - 1.25f64.sqrt()).abs() < 1e-15);
        assert_eq!(rms_about_mean(&x).unwrap(), std_dev(&x).unwrap());
        assert!(matches!(mean(&[]), Err(AnalysisError::TooShort { .. })));
        assert!(matches!(std_dev(&[1.0, f64::INFINITY]), Err(AnalysisError::NonFinite { index: 1, .. })));
    }

    #[test]
    fn force_statistics_of_sinusoids() {
        // cd = 1.33 + 0.01 sin(2 w t), cl = 0.33 sin(w t), f = 0.5 Hz, 100 Hz sampling, 40 s = 20 cycles.
        // Whole cycles, so mean and rms are exact up to round-off; the filter (cutoff 5 Hz) changes the
        // 0.5 Hz and 1 Hz components by less than 1 / (1 + 0.2^8) - 1 = -2.6e-6; the three-point parabola
        // through a peak sampled 200 times per period is accurate to ~(pi/100)^4 / 24 = 4e-8. So 1 % is a
        // generous bound; the tests use it as the brief asks.
        let (dt, f) = (0.01, 0.5);
        let w = 2.0 * PI * f;
        let times: Vec<f64> = (0..4000).map(|i| i as f64 * dt).collect();
        let cd: Vec<f64> = times.iter().map(|t| 1.33 + 0.01 * (2.0 * w * t).sin()).collect();
        let cl: Vec<f64> = times.iter().map(|t| 0.33 * (w * t).sin()).collect();
        let params = SheddingParams { filter_cutoff_hz: Some(5.0), ..SheddingParams::new(1.0, 2.5) };
        let s = force_statistics(&times, &cd, &cl, &params).unwrap();
        let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
        assert!(rel(s.cd_mean, 1.33) < 0.01, "{s:?}");
        assert!(rel(s.cd_std, 0.01 / SQRT_2) < 0.01, "{s:?}");
        assert!(s.cl_mean.abs() < 1e-3, "{s:?}");
        assert!(rel(s.cl_rms, 0.33 / SQRT_2) < 0.01, "{s:?}");
        assert!(rel(s.cl_amplitude, 0.33) < 0.01, "{s:?}");
        assert!(s.amplitude_cycles >= 18, "{s:?}");
        // The factor sqrt(2) between amplitude and rms of a sinusoid.
        assert!(rel(s.cl_amplitude, SQRT_2 * s.cl_rms) < 0.01);
    }

    #[test]
    fn amplitude_falls_back_to_rms() {
        // Less than one cycle: no two upward crossings, so the amplitude is sqrt(2) * rms exactly.
        let times: Vec<f64> = (0..100).map(|i| i as f64 * 0.01).collect();
        let cl: Vec<f64> = times.iter().map(|t| (2.0 * PI * 0.7 * t).sin()).collect();
        let cd = vec![1.0; times.len()];
        let params = SheddingParams { filter_cutoff_hz: None, ..SheddingParams::default() };
        let s = force_statistics(&times, &cd, &cl, &params).unwrap();
        assert_eq!(s.amplitude_cycles, 0);
        assert_eq!(s.cl_amplitude, SQRT_2 * s.cl_rms);
        assert_eq!(s.cd_std, 0.0);
    }

    #[test]
    fn force_statistics_rejects_bad_input() {
        let times = [0.0, 1.0, 2.0];
        let p = SheddingParams::default();
        assert!(matches!(
            force_statistics(&times, &[1.0, 1.0], &[0.0, 0.0, 0.0], &p),
            Err(AnalysisError::LengthMismatch { series: "cd", .. })
        ));
        assert!(matches!(
            force_statistics(&times, &[1.0; 3], &[0.0, f64::NAN, 0.0], &p),
            Err(AnalysisError::NonFinite { series: "cl", index: 1, .. })
        ));
        let bad = SheddingParams { filter_cutoff_hz: Some(0.0), ..p };
        assert!(matches!(
            force_statistics(&times, &[1.0; 3], &[0.0; 3], &bad),
            Err(AnalysisError::InvalidParameter { name: "filter_cutoff_hz", .. })
        ));
    }
}
