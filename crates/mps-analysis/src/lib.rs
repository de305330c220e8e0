//! Analysis of force time series from the flow past a cylinder: zero-phase filtering, transient removal,
//! force statistics and the shedding frequency / Strouhal number from the lift; the whole cylinder-run
//! analysis as a typed result; and the analytic references of the verification setups.
//!
//! What it is for: turning the drag and lift coefficients that a run writes out into the numbers that are
//! compared with experiments (mean drag, lift rms and amplitude, Strouhal number `St = f D / U`). It has no
//! dependency on the other workspace crates and works on any sampled signal.
//!
//! What it is not for: it runs no simulation and reads or writes no files; the caller passes slices of
//! times and values.
//!
//! What it implements:
//! - [`resample_uniform`]: linear interpolation onto a uniform grid with the median sample interval
//!   (the solver's time step may be adaptive);
//! - [`lowpass_zero_phase`]: 4th-order Butterworth low-pass (two biquads, bilinear transform with
//!   pre-warping) run forward and backward with odd-reflection padding, which removes the MPS method's
//!   spurious high-frequency pressure oscillation without shifting the signal (seed paper, Fig. 8);
//!   [`moving_average_centred`] as a cruder alternative;
//! - [`after_time`]: removal of the start-up transient;
//! - [`shedding`]: shedding frequency from the peak of the Hann-windowed, zero-padded lift spectrum with
//!   parabolic interpolation, cross-checked by upward zero crossings; a steady wake is a result
//!   ([`Shedding::Steady`]), too few cycles an error;
//! - [`lock_in`]: the lock-in reading of a body in prescribed harmonic motion, the largest peak of the
//!   Hann-windowed lift spectrum apart from the forcing frequency and its harmonics ([`WakePeak`]), its
//!   amplitude against the forced peak's and [`LOCK_IN_THRESHOLD`];
//! - [`mean`], [`std_dev`], [`rms_about_mean`] and [`force_statistics`] (mean drag, drag standard deviation,
//!   lift rms and lift amplitude; for a sinusoid the amplitude is `sqrt(2)` times the rms);
//! - [`cylinder_analysis`]: the analysis of a cylinder run's record ([`CylinderRecord`]) into a
//!   [`CylinderAnalysis`] (mean coefficients, base and front pressure coefficients, statistics, Strouhal
//!   number), in two passes: [`lift_filter_cutoff`] sets the lift filter to twice the shedding frequency of a
//!   first pass; [`lift_noise_ratio`] (the raw lift's standard deviation over the filtered amplitude, the
//!   measure of the method's pressure noise);
//! - [`settled_amplitude`]: the settled amplitude of a response that builds up (a body on springs): the
//!   mean amplitude of the whole cycles in the window's late half and its trend;
//! - [`SettlingRule`]: the stopping rule of a force-analysis run: the running St and mean Cd (and the
//!   settled amplitude of every elastic body) have stayed within a relative tolerance over the last cycles
//!   of a window that holds enough of them;
//! - [`SlabAverage`]: time-averaged velocity in the bins of a thin slab, and its statistics:
//!   [`section_statistics`] (mean stream speed, transverse velocity and non-uniformity
//!   `max |u_j - U_mean| / U_mean` of a cross-section's core) and [`recirculation_length`] (the mean
//!   wake bubble from the centreline velocity);
//! - [`BlockageCorrected`]: the classical slip-wall blockage correction of St, Cd and the lift (solid
//!   blockage `(pi^2/12) beta^2`, wake blockage `(Cd/4) beta`);
//! - analytic references: [`poiseuille_velocity`] (the transient series of Morris et al. 1997) and its
//!   wall shear [`poiseuille_wall_shear`], the start-up Couette series [`couette_velocity`] and its wall
//!   shear [`couette_wall_shear`], [`decay_rate`] (least-squares slope of `-ln KE`), and the decay rates of the shear wave
//!   ([`shear_wave_decay_rate`]) and the Taylor-Green vortex ([`taylor_green_decay_rate`]);
//! - the measured surge front of a collapsing water column ([`MARTIN_MOYCE_SURGE`], Martin & Moyce 1952)
//!   and [`compare_surge_front`], the dam-break check of a free-surface run.
//!
//! Module layering: `series` and `filter` at the bottom, `signal` (unchecked mean and rms, filtered
//! signal, zero crossings) above them, then `stats` and `shedding`, then `cylinder`.
//!
//! All functions validate their input (empty, mismatched lengths, NaN, non-increasing times) and return
//! an [`AnalysisError`] whose message says what is wrong and what to do; none panics on bad input.
//!
//! The Strouhal number of a lift signal shedding at 0.6 Hz behind a cylinder of `D = 1 m` in a stream of
//! `U = 3 m/s` (`St = f D / U = 0.2`), after its first 5 s are dropped as the transient:
//!
//! ```
//! use mps_analysis::{Shedding, SheddingParams, after_time, shedding};
//!
//! let times: Vec<f64> = (0..3000).map(|i| i as f64 * 0.01).collect();
//! let lift: Vec<f64> = times.iter().map(|t| 0.3 * (2.0 * std::f64::consts::PI * 0.6 * t).sin()).collect();
//! let (times, lift) = after_time(&times, &lift, 5.0)?;
//! let Shedding::Periodic(result) = shedding(&times, &lift, &SheddingParams::new(1.0, 3.0))? else {
//!     panic!("a 0.3-amplitude lift is not steady");
//! };
//! assert!((result.strouhal - 0.2).abs() < 0.002, "St = {}", result.strouhal);
//! assert!(result.cycles > 10.0);
//! // Bad input is an error that says what is wrong, not a panic.
//! assert!(shedding(&times, &lift[..10], &SheddingParams::new(1.0, 3.0)).is_err());
//! # Ok::<(), mps_analysis::AnalysisError>(())
//! ```

mod blockage;
mod cylinder;
mod error;
mod filter;
mod lockin;
mod reference;
mod response;
mod series;
mod settling;
mod shedding;
mod signal;
mod stats;
mod stream;
mod surge;

pub use blockage::BlockageCorrected;
pub use cylinder::{
    CylinderAnalysis, CylinderCoefficients, CylinderFlow, CylinderRecord, WakeKind, WakeSummary,
    cylinder_analysis, lift_filter_cutoff, lift_noise_ratio,
};
pub use error::AnalysisError;
pub use filter::{lowpass_zero_phase, moving_average_centred};
pub use lockin::{HANN_SIDE_LOBE, LOCK_IN_THRESHOLD, LockIn, LockInParams, SpectralPeak, WakePeak, lock_in};
pub use reference::{
    couette_velocity, couette_wall_shear, decay_rate, poiseuille_velocity, poiseuille_wall_shear,
    shear_wave_decay_rate, taylor_green_decay_rate, taylor_green_fit_window,
};
pub use response::{SETTLED_MIN_CYCLES, SettledAmplitude, settled_amplitude};
pub use series::{after_time, resample_uniform};
pub use settling::{REFERENCE_STROUHAL, SettlingCheck, SettlingRule, SettlingVerdict};
pub use shedding::{Shedding, SheddingParams, SheddingResult, shedding};
pub use stats::{ForceStatistics, force_statistics, mean, rms_about_mean, std_dev};
pub use stream::{
    BinAxis, BinMean, SectionStatistics, Slab, SlabAverage, StreamNormalised, VelocitySample,
    recirculation_length, section_statistics,
};
pub use surge::{MARTIN_MOYCE_SURGE, OFFSET_STEP, SurgeComparison, SurgePoint, compare_surge_front};
