//! The lock-in reading of a body in prescribed harmonic motion: the wake's own shedding as a spectral
//! peak of the lift apart from the forcing frequency and its harmonics.
//!
//! Why a separate peak and not the dominant frequency: the lift of a forced body holds its inertial
//! (added-mass) reaction at the forcing frequency, which dominates the spectrum in and out of lock-in. A
//! wake that is not locked keeps shedding at its own frequency beside it; a locked wake sheds at the
//! forcing frequency, so the rest of the spectrum holds no comparable peak.

use realfft::RealFftPlanner;
use serde::{Deserialize, Serialize};

use crate::AnalysisError;
use crate::series::{check_band, check_positive, check_series, resample_uniform};
use crate::signal::mean_unchecked;

/// Zero padding of the spectrum: the peaks are read on a grid of `1 / (8 T)`, so a tone lies at most
/// half a padded bin, `delta = 1/16` of an unpadded bin, from a grid point, where the Hann window's
/// response is `sinc(delta) / (1 - delta^2) = 0.9975` of its peak: a scalloping loss below 0.25 %.
const ZERO_PAD_FACTOR: usize = 8;

/// Half-width of the Hann window's main lobe in unpadded bins `1 / T`: its first null. Everything a
/// pure tone puts outside it is side lobe, at most [`HANN_SIDE_LOBE`] of the tone's amplitude.
const MAIN_LOBE_BINS: f64 = 2.0;

/// The Hann window's highest side lobe relative to its main lobe, -31.5 dB (Harris 1978, "On the use of
/// windows for harmonic analysis with the discrete Fourier transform", Table 1): the most a pure tone
/// leaves anywhere outside its main lobe, as a fraction of its amplitude.
pub const HANN_SIDE_LOBE: f64 = 0.0266;

/// Default lock-in threshold on [`WakePeak::ratio_to_forced`]: below it the wake counts as locked.
///
/// Why 0.4: a pure forced response (tone plus harmonics) leaves at most [`HANN_SIDE_LOBE`] = 0.027 of
/// its amplitude outside the main lobes, so any ratio much above that is content of the flow, not of the
/// window. In the flow, a locked wake still has off-forcing content (the tunnel's slow stream
/// oscillation, combination tones, the method's pressure noise): in the forced runs at 1.0 and 0.85
/// f_St0 of docs/validation.md ("Moving bodies", window 8-30 s) the largest such peak is 0.19 and 0.29 of
/// the forced one, at 0.49 and 0.37 f_St0, far from the wake's own frequency. The unlocked wake at 0.6
/// f_St0 sheds at its own frequency (0.95 f_St0) with 0.53 of the forced amplitude. A free wake's shedding
/// lift (Cl amplitude about 0.3 at Re 100) is comparable to the forced peak (0.2-0.5 at A/D 0.25), so an
/// unlocked wake reads at about 0.5 or more. 0.4 lies midway between the largest locked reading (0.29)
/// and the unlocked one (0.53). It is a reading of three runs, not a universal constant: the margins are
/// about 0.1 on each side, and the frequency of the peak should be read with it.
pub const LOCK_IN_THRESHOLD: f64 = 0.4;

/// The search of [`lock_in`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LockInParams {
    /// The forcing frequency (Hz).
    pub forcing_hz: f64,
    /// Lower end of the wake-peak search (Hz). [`LockInParams::new`]: a quarter of the forcing frequency,
    /// above the slow drift of the tunnel's stream and below any wake frequency of a forcing up to four
    /// times the natural shedding frequency.
    pub min_frequency_hz: f64,
    /// Upper end of the wake-peak search (Hz). [`LockInParams::new`]: four times the forcing frequency,
    /// which holds the natural shedding frequency for any forcing down to a quarter of it and keeps the
    /// method's high-frequency pressure noise out.
    pub max_frequency_hz: f64,
    /// `ratio_to_forced` below which the wake counts as locked ([`LOCK_IN_THRESHOLD`]).
    pub threshold: f64,
    /// The same body's lift amplitude when it is held fixed in the same flow (its free shedding), if
    /// known. With it a wake peak also has to stay below `threshold` of this to read as locked: the forced
    /// peak holds the body's inertial reaction, which grows as `f^2`, so above the natural frequency the
    /// ratio to it alone reads a wake that sheds at its own frequency with most of its free lift as
    /// locked (docs/validation.md, "Forced oscillation with the default scheme"). [`LockInParams::new`]:
    /// none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub natural_amplitude: Option<f64>,
}

impl LockInParams {
    /// The default search for a forcing at `forcing_hz`: `[0.25, 4] x forcing_hz`, [`LOCK_IN_THRESHOLD`].
    pub fn new(forcing_hz: f64) -> Self {
        Self {
            forcing_hz,
            min_frequency_hz: 0.25 * forcing_hz,
            max_frequency_hz: 4.0 * forcing_hz,
            threshold: LOCK_IN_THRESHOLD,
            natural_amplitude: None,
        }
    }

    fn validate(&self) -> Result<(), AnalysisError> {
        check_positive("forcing_hz", self.forcing_hz, "the forcing frequency must be positive and finite")?;
        check_band(
            self.min_frequency_hz,
            self.max_frequency_hz,
            "the lower end of the wake-peak search must be finite and non-negative",
            "the upper end of the wake-peak search must exceed min_frequency_hz",
        )?;
        check_positive("threshold", self.threshold, "the lock-in threshold must be positive (default 0.4)")?;
        match self.natural_amplitude {
            Some(a) => check_positive(
                "natural_amplitude",
                a,
                "the fixed body's lift amplitude must be positive and finite (or left out)",
            ),
            None => Ok(()),
        }
    }
}

/// A peak of the Hann-windowed amplitude spectrum, scaled so a sinusoid of amplitude `a` reads `a`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SpectralPeak {
    /// Frequency (Hz), on the zero-padded grid.
    pub frequency: f64,
    /// Amplitude, in the signal's units.
    pub amplitude: f64,
}

/// The largest spectral peak apart from the forcing and its harmonics.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct WakePeak {
    /// Frequency (Hz).
    pub frequency: f64,
    /// Amplitude, in the signal's units.
    pub amplitude: f64,
    /// `amplitude` over the forced peak's amplitude.
    pub ratio_to_forced: f64,
    /// `amplitude` over [`LockInParams::natural_amplitude`], when it is given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ratio_to_natural: Option<f64>,
}

/// What [`lock_in`] read.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LockIn {
    /// The largest spectral value within `1 / T` (half the Hann main lobe) of the forcing frequency.
    pub forced: SpectralPeak,
    /// The largest local maximum in the search band outside every forcing harmonic's main lobe (none when
    /// the band holds no local maximum).
    pub wake: Option<WakePeak>,
    /// `wake.ratio_to_forced < threshold` and, when the fixed body's lift is given, `wake.ratio_to_natural
    /// < threshold` (true when there is no wake peak).
    pub locked_in: bool,
    /// The half-width of the excluded band around each harmonic (Hz): the Hann main lobe `2 / T`, `T`
    /// the duration. A wake peak closer than this to a harmonic cannot be told from it.
    pub exclusion_hz: f64,
}

/// The lock-in reading of `signal` (e.g. the lift coefficient) of a body forced at
/// `params.forcing_hz`, over the whole series (trim the transient first, [`crate::after_time`]).
///
/// Method: resample to the median interval and remove the mean; Hann window, 8x zero padding, amplitude
/// spectrum `2 |X| / sum(w)`; the forced peak is the largest value within `1 / T` of the forcing
/// frequency (a second tone more than `3 / T` away does not reach it with its main lobe); the wake peak is the largest strict local maximum in `[min_frequency_hz,
/// max_frequency_hz]` farther than `2 / T` from every multiple `k f` (`k >= 1`) of the forcing frequency.
///
/// # Errors
/// Invalid parameters; a series that is too short, misaligned, not finite or not increasing; fewer than
/// four forcing cycles (the main lobes of the harmonics would cover the band); a forcing frequency above
/// the Nyquist frequency.
pub fn lock_in(times: &[f64], signal: &[f64], params: &LockInParams) -> Result<LockIn, AnalysisError> {
    params.validate()?;
    check_series(times, "signal", signal, 16)?;
    let (dt, mut x) = resample_uniform(times, signal)?;
    let m = mean_unchecked(&x);
    x.iter_mut().for_each(|v| *v -= m);
    let n = x.len();
    let duration = n as f64 * dt;
    let cycles = duration * params.forcing_hz;
    if cycles < 4.0 {
        return Err(AnalysisError::TooFewCycles { cycles, needed: 4.0 });
    }
    let nyquist_hz = 0.5 / dt;
    if params.forcing_hz >= nyquist_hz {
        return Err(AnalysisError::EmptyBand {
            min_hz: params.forcing_hz,
            max_hz: params.forcing_hz,
            nyquist_hz,
        });
    }
    let (df, amplitude) = amplitude_spectrum(&x, dt);
    let exclusion_hz = MAIN_LOBE_BINS / duration;
    let f0 = params.forcing_hz;
    let bin = |k: usize| k as f64 * df;
    let last = amplitude.len() - 1;

    // Half the main lobe: a second tone more than 3 / T away keeps its own main lobe out of this search.
    let forced = (0..=last)
        .filter(|&k| (bin(k) - f0).abs() < 0.5 * exclusion_hz)
        .map(|k| SpectralPeak { frequency: bin(k), amplitude: amplitude[k] })
        .fold(
            SpectralPeak { frequency: f0, amplitude: 0.0 },
            |a, b| if b.amplitude > a.amplitude { b } else { a },
        );

    let near_harmonic = |f: f64| {
        let k = (f / f0).round().max(1.0);
        (f - k * f0).abs() < exclusion_hz
    };
    let k_lo = ((params.min_frequency_hz / df).ceil() as usize).max(1);
    let k_hi = ((params.max_frequency_hz.min(nyquist_hz) / df).floor() as usize).min(last - 1);
    let wake = (k_lo..=k_hi)
        .filter(|&k| amplitude[k] > amplitude[k - 1] && amplitude[k] >= amplitude[k + 1])
        .filter(|&k| !near_harmonic(bin(k)))
        .fold(None::<usize>, |best, k| match best {
            Some(b) if amplitude[b] >= amplitude[k] => Some(b),
            _ => Some(k),
        })
        .filter(|_| forced.amplitude > 0.0)
        .map(|k| WakePeak {
            frequency: bin(k),
            amplitude: amplitude[k],
            ratio_to_forced: amplitude[k] / forced.amplitude,
            ratio_to_natural: params.natural_amplitude.map(|a| amplitude[k] / a),
        });
    let locked_in = wake.is_none_or(|w| {
        w.ratio_to_forced < params.threshold && w.ratio_to_natural.is_none_or(|r| r < params.threshold)
    });
    Ok(LockIn { forced, wake, locked_in, exclusion_hz })
}

/// The bin spacing and the Hann-windowed amplitude spectrum of `x` (8x zero padded), scaled so a
/// sinusoid of amplitude `a` at a bin reads `a`: `2 |X_k| / sum(w)`.
fn amplitude_spectrum(x: &[f64], dt: f64) -> (f64, Vec<f64>) {
    let n = x.len();
    let nfft = n.saturating_mul(ZERO_PAD_FACTOR).next_power_of_two();
    let mut planner = RealFftPlanner::<f64>::new();
    let fft = planner.plan_fft_forward(nfft);
    let mut input = fft.make_input_vec();
    let mut spectrum = fft.make_output_vec();
    // Periodic Hann over the n samples, so the window's sum is exactly n / 2.
    let mut sum = 0.0;
    for (i, (slot, v)) in input.iter_mut().zip(x).enumerate() {
        let w = 0.5 - 0.5 * (2.0 * std::f64::consts::PI * i as f64 / n as f64).cos();
        sum += w;
        *slot = w * v;
    }
    // The buffers come from the plan itself, so their lengths always match and this cannot fail.
    fft.process(&mut input, &mut spectrum).expect("FFT buffers are created by the plan");
    let scale = 2.0 / sum;
    (1.0 / (nfft as f64 * dt), spectrum.iter().map(|c| c.norm() * scale).collect())
}

#[cfg(test)]
mod tests {
    use std::f64::consts::PI;

    use super::*;

    /// 100 Hz samples over `seconds`.
    fn series(seconds: f64, f: impl Fn(f64) -> f64) -> (Vec<f64>, Vec<f64>) {
        let t: Vec<f64> = (0..(seconds * 100.0) as usize).map(|i| i as f64 * 0.01).collect();
        let y = t.iter().map(|&t| f(t)).collect();
        (t, y)
    }

    /// A forced response alone (a tone with its 2nd and 3rd harmonics, as the inertial reaction and the
    /// wake's locked shedding give) leaves only Hann side lobes outside the main lobes: at most
    /// `HANN_SIDE_LOBE` of the largest tone, so the ratio stays below 0.027 + the few-percent side lobes
    /// of the harmonics and the wake counts as locked.
    #[test]
    fn a_forced_tone_with_harmonics_is_locked() {
        for (f0, seconds) in [(0.564, 22.0), (0.338, 22.0), (1.3, 9.0)] {
            let (t, y) = series(seconds, |t| {
                0.4 * (2.0 * PI * f0 * t).sin()
                    + 0.15 * (2.0 * PI * 2.0 * f0 * t + 0.3).sin()
                    + 0.05 * (2.0 * PI * 3.0 * f0 * t + 1.0).cos()
                    + 1.7
            });
            let r = lock_in(&t, &y, &LockInParams::new(f0)).unwrap();
            assert!(r.locked_in, "{f0}: {r:?}");
            let ratio = r.wake.map_or(0.0, |w| w.ratio_to_forced);
            // Side lobes of the three tones, each at most HANN_SIDE_LOBE of its own amplitude.
            let bound = HANN_SIDE_LOBE * (0.4 + 0.15 + 0.05) / 0.4;
            assert!(ratio < bound, "{f0}: side-lobe ratio {ratio} above the leakage bound {bound}");
            // The forced amplitude within the scalloping loss (0.25 %) and the others' leakage.
            assert!((r.forced.amplitude - 0.4).abs() < 0.0025 * 0.4 + HANN_SIDE_LOBE * 0.2, "{r:?}");
        }
    }

    /// Two incommensurate tones: the second one's frequency and amplitude ratio are read within the
    /// bounds of the method. Frequency: the peak is read on the padded grid, within half a padded bin
    /// `1 / (16 T)` of a tone, shifted by the other tone's leakage by less than another half; tested at
    /// one padded bin `1 / (8 T)`. Amplitude: each tone reads within the scalloping loss (0.25 %) plus the
    /// other tone's side lobe (at most `HANN_SIDE_LOBE` of its amplitude), which bounds the ratio.
    #[test]
    fn two_incommensurate_tones_give_the_second_one() {
        let seconds = 22.0;
        for (f0, f1, a1) in [(0.338, 0.52, 0.145), (0.338, 0.52 * 3f64.sqrt(), 0.3), (0.75, 0.564, 0.6)] {
            let a0 = 0.232;
            let (t, y) =
                series(seconds, |t| a0 * (2.0 * PI * f0 * t).sin() + a1 * (2.0 * PI * f1 * t + 0.7).cos());
            let r = lock_in(&t, &y, &LockInParams::new(f0)).unwrap();
            let w = r.wake.expect("a wake peak");
            let padded_bin = 1.0 / (8.0 * seconds);
            assert!((w.frequency - f1).abs() < padded_bin, "{f0}/{f1}: {w:?}");
            let (lo0, hi0) = (a0 * 0.9975 - HANN_SIDE_LOBE * a1, a0 + HANN_SIDE_LOBE * a1);
            let (lo1, hi1) = (a1 * 0.9975 - HANN_SIDE_LOBE * a0, a1 + HANN_SIDE_LOBE * a0);
            assert!(w.ratio_to_forced > lo1 / hi0 && w.ratio_to_forced < hi1 / lo0, "{f0}/{f1}: {w:?}");
            assert_eq!(r.locked_in, a1 / a0 < LOCK_IN_THRESHOLD, "{f0}/{f1}: {r:?}");
        }
    }

    /// White noise of standard deviation `s` over N samples gives a Hann amplitude spectrum whose bins
    /// have an rms of `2 s sqrt(sum w^2) / sum w = s sqrt(6 / N)`; the largest of the ~N/2 bins is a
    /// Rayleigh maximum, about `sqrt(ln(N/2))` times that: 0.3 x 0.055 x 2.8 = 0.046 at N = 2000, s = 0.3,
    /// i.e. 0.12 of a 0.4 forced tone. Tested: noise alone stays well below the threshold (locked), and a
    /// second tone at the threshold's double is still found beside the noise.
    #[test]
    fn noise_does_not_unlock_and_does_not_hide_a_wake() {
        // A deterministic pseudo-random sequence (xorshift), mapped to a uniform [-sqrt 3, sqrt 3] s.
        let mut state = 0x9E37_79B9_7F4A_7C15u64;
        let mut noise = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state as f64 / u64::MAX as f64 - 0.5) * 2.0 * 3f64.sqrt()
        };
        let (f0, s) = (0.5, 0.3);
        let noisy: Vec<f64> = (0..2000).map(|_| s * noise()).collect();
        let (t, mut y) = series(20.0, |t| 0.4 * (2.0 * PI * f0 * t).sin());
        y.iter_mut().zip(&noisy).for_each(|(y, n)| *y += n);
        let r = lock_in(&t, &y, &LockInParams::new(f0)).unwrap();
        let ratio = r.wake.unwrap().ratio_to_forced;
        assert!(r.locked_in && ratio < 0.25, "noise alone reads {ratio}");
        let (_, mut y2) =
            series(20.0, |t| 0.4 * (2.0 * PI * f0 * t).sin() + 0.4 * (2.0 * PI * 0.81 * t).sin());
        y2.iter_mut().zip(&noisy).for_each(|(y, n)| *y += n);
        let r = lock_in(&t, &y2, &LockInParams::new(f0)).unwrap();
        let w = r.wake.unwrap();
        assert!(
            !r.locked_in && (w.frequency - 0.81).abs() < 0.05 && (w.ratio_to_forced - 1.0).abs() < 0.2,
            "{r:?}"
        );
    }

    #[test]
    fn bad_input_is_an_error() {
        let (t, y) = series(20.0, |t| (2.0 * PI * 0.5 * t).sin());
        assert!(lock_in(&t, &y, &LockInParams::new(0.0)).is_err());
        assert!(lock_in(&t, &y, &LockInParams::new(f64::NAN)).is_err());
        // 20 s at 0.1 Hz: two cycles.
        assert!(matches!(lock_in(&t, &y, &LockInParams::new(0.1)), Err(AnalysisError::TooFewCycles { .. })));
        // Above the Nyquist frequency of 50 Hz.
        assert!(matches!(lock_in(&t, &y, &LockInParams::new(60.0)), Err(AnalysisError::EmptyBand { .. })));
        let mut bad = y.clone();
        bad[7] = f64::NAN;
        assert!(matches!(lock_in(&t, &bad, &LockInParams::new(0.5)), Err(AnalysisError::NonFinite { .. })));
        let params = LockInParams { max_frequency_hz: 0.1, ..LockInParams::new(0.5) };
        assert!(lock_in(&t, &y, &params).is_err());
        // A silent signal: no peak at all, so nothing unlocks it.
        let r = lock_in(&t, &vec![0.0; t.len()], &LockInParams::new(0.5)).unwrap();
        assert!(r.wake.is_none() && r.locked_in);
    }

    /// A strong forced peak (the inertial reaction of a forcing above the natural frequency, here 1.9 at
    /// 0.86 Hz) beside a wake that sheds at its own 0.6 Hz with 0.23, 61 % of the fixed body's lift of
    /// 0.371 (the 1.4 f_St0 case of docs/validation.md): the ratio to the forced peak alone (0.12) reads
    /// locked; with the fixed lift given the wake reads unlocked. A wake peak well below the fixed lift
    /// stays locked either way; a bad fixed lift is an error.
    #[test]
    fn a_wake_shedding_with_most_of_its_free_lift_is_not_locked_whatever_the_forced_peak() {
        let (f0, fw) = (0.862, 0.603);
        let natural = 0.371;
        for (wake, locked) in [(0.61 * natural, false), (0.16 * natural, true)] {
            let (t, y) =
                series(22.0, |t| 1.909 * (2.0 * PI * f0 * t).sin() + wake * (2.0 * PI * fw * t).cos());
            let alone = lock_in(&t, &y, &LockInParams::new(f0)).unwrap();
            assert!(alone.locked_in && alone.wake.unwrap().ratio_to_natural.is_none(), "{alone:?}");
            let params = LockInParams { natural_amplitude: Some(natural), ..LockInParams::new(f0) };
            let r = lock_in(&t, &y, &params).unwrap();
            let w = r.wake.unwrap();
            // The wake peak within the scalloping loss and the forced tone's side lobe.
            let bound = (0.0025 * wake + HANN_SIDE_LOBE * 1.909) / natural;
            assert!((w.ratio_to_natural.unwrap() - wake / natural).abs() < bound, "{w:?}");
            assert_eq!(r.locked_in, locked, "{r:?}");
        }
        let (t, y) = series(22.0, |t| (2.0 * PI * f0 * t).sin());
        for bad in [0.0, -1.0, f64::NAN] {
            let params = LockInParams { natural_amplitude: Some(bad), ..LockInParams::new(f0) };
            assert!(lock_in(&t, &y, &params).is_err(), "{bad}");
        }
    }
}
