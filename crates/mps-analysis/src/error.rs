//! The single error type of the crate.

use thiserror::Error;

/// Everything that can go wrong while analysing a force time series.
///
/// Every message says what is wrong and what to do about it. A steady wake is **not** an error: it is
/// reported as [`crate::Shedding::Steady`].
#[derive(Debug, Error, Clone, PartialEq)]
pub enum AnalysisError {
    /// The series has fewer samples than the operation needs.
    #[error(
        "{series} has {len} samples (need at least {needed}): record more samples or analyse a longer \
         stretch of the run"
    )]
    TooShort {
        /// Which input series ("times", "lift", ...).
        series: &'static str,
        /// Number of samples given.
        len: usize,
        /// Minimum number of samples required.
        needed: usize,
    },

    /// Two series that must be sampled at the same instants have different lengths.
    #[error(
        "{series} has {len} samples but times has {times_len}: pass one value per time sample (the columns \
         of the force file are probably misaligned)"
    )]
    LengthMismatch {
        /// Which series does not match the times.
        series: &'static str,
        /// Its length.
        len: usize,
        /// Length of the times.
        times_len: usize,
    },

    /// A sample is NaN or infinite.
    #[error(
        "{series}[{index}] is {value} (not finite): the run probably blew up there; drop the bad samples or \
         end the analysis before them"
    )]
    NonFinite {
        /// Which series contains the bad value.
        series: &'static str,
        /// Index of the first bad sample.
        index: usize,
        /// The bad value itself.
        value: f64,
    },

    /// The times are not strictly increasing.
    #[error(
        "times are not strictly increasing at index {index} ({current} follows {previous}): sort the samples \
         and remove duplicates (e.g. the overlap left by a restart) before analysis"
    )]
    NonIncreasingTime {
        /// Index of the offending sample.
        index: usize,
        /// Time of the sample before it.
        previous: f64,
        /// Time of the offending sample.
        current: f64,
    },

    /// Resampling to the median interval would create far more samples than were given, because the
    /// sample intervals vary by orders of magnitude.
    #[error(
        "resampling {len_in} samples to their median interval {dt} would create {len_out} samples: the \
         sample intervals vary too much; resample the series to a uniform grid yourself or drop the densely \
         sampled stretch"
    )]
    IrregularSampling {
        /// Number of input samples.
        len_in: usize,
        /// Number of uniform samples that would be created.
        len_out: usize,
        /// The median sample interval.
        dt: f64,
    },

    /// A parameter is out of its valid range.
    #[error("invalid {name} = {value}: {requirement}")]
    InvalidParameter {
        /// Name of the parameter.
        name: &'static str,
        /// The value given.
        value: f64,
        /// What the value must satisfy (phrased as the fix).
        requirement: &'static str,
    },

    /// The low-pass cutoff is not below the Nyquist frequency of the (resampled) series.
    #[error(
        "filter cutoff {cutoff_hz} Hz is not below the Nyquist frequency {nyquist_hz} Hz of the series: lower \
         the cutoff or write the forces more often"
    )]
    CutoffAboveNyquist {
        /// The requested cutoff.
        cutoff_hz: f64,
        /// Half the sampling frequency.
        nyquist_hz: f64,
    },

    /// No sample lies at or after the requested start time.
    #[error(
        "no samples at or after t_start = {t_start} (the series ends at {t_end}): lower t_start or run longer"
    )]
    NothingAfterTransient {
        /// The requested start of the analysis window.
        t_start: f64,
        /// Time of the last sample.
        t_end: f64,
    },

    /// The frequency search band contains no frequency bin of the spectrum.
    #[error(
        "the search band [{min_hz}, {max_hz}] Hz contains no spectral bin (Nyquist frequency {nyquist_hz} Hz): \
         widen the band or sample faster"
    )]
    EmptyBand {
        /// Lower end of the search band.
        min_hz: f64,
        /// Upper end of the search band.
        max_hz: f64,
        /// Half the sampling frequency.
        nyquist_hz: f64,
    },

    /// The largest spectral magnitude in the band sits on its edge and rises outside it, so the true peak
    /// lies outside the band.
    #[error(
        "the spectral maximum at {frequency_hz} Hz is on the edge of the search band [{min_hz}, {max_hz}] Hz \
         and the spectrum keeps rising outside it: widen the band (or remove a drift from the signal)"
    )]
    PeakAtBandEdge {
        /// Frequency of the edge bin.
        frequency_hz: f64,
        /// Lower end of the search band.
        min_hz: f64,
        /// Upper end of the search band.
        max_hz: f64,
    },

    /// The series covers fewer shedding cycles than required for a trustworthy frequency.
    #[error(
        "only {cycles:.1} shedding cycles after the transient (need at least {needed}): run longer or start \
         the analysis earlier"
    )]
    TooFewCycles {
        /// Cycles available (duration times spectral frequency).
        cycles: f64,
        /// Cycles required ([`crate::SheddingParams::min_cycles`]).
        needed: f64,
    },

    /// The filtered lift has fewer than two upward zero crossings, so the zero-crossing cross-check of the
    /// frequency is impossible.
    #[error(
        "the filtered lift has {found} upward zero crossings (need at least 2 for the cross-check): run longer, \
         or raise filter_cutoff_hz if the filter removes the shedding itself"
    )]
    TooFewZeroCrossings {
        /// Number of upward crossings found.
        found: usize,
    },
}
