//! Time-averaged velocity over thin slabs of a tunnel: the cross-section profile of the stream (mean
//! speed, non-uniformity, transverse velocity) and the centreline of the wake (the recirculation length).
//!
//! A [`SlabAverage`] accumulates, sample after sample, the velocities of the particles inside a box,
//! binned along one axis; its bin means are particle averages over all samples. The statistics are pure
//! functions of the bin means, so they can be tested on synthetic profiles.

use serde::{Deserialize, Serialize};

use crate::{AnalysisError, CylinderCoefficients};

/// Most bins a [`Slab`] may have: a bin count derived from absurd lengths must not exhaust the memory.
pub const MAX_BINS: usize = 1 << 20;

/// The axis a [`Slab`] is binned along.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum BinAxis {
    /// Bins along x (a centreline).
    X,
    /// Bins along y (a cross-section).
    Y,
}

/// A box `[x_min, x_max) x [y_min, y_max)` (m) cut into `bins` equal bins along `along`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Slab {
    /// Lower x edge (m).
    pub x_min: f64,
    /// Upper x edge (m, excluded).
    pub x_max: f64,
    /// Lower y edge (m).
    pub y_min: f64,
    /// Upper y edge (m, excluded).
    pub y_max: f64,
    /// Number of bins, at least 1.
    pub bins: usize,
    /// The binned axis.
    pub along: BinAxis,
}

impl Slab {
    /// The binned interval `(low, high)` (m).
    fn binned_range(&self) -> (f64, f64) {
        match self.along {
            BinAxis::X => (self.x_min, self.x_max),
            BinAxis::Y => (self.y_min, self.y_max),
        }
    }

    /// The bin of a point, `None` outside the box.
    #[inline]
    fn bin_of(&self, x: f64, y: f64) -> Option<usize> {
        let inside = x >= self.x_min && x < self.x_max && y >= self.y_min && y < self.y_max;
        if !inside {
            return None;
        }
        let (low, high) = self.binned_range();
        let s = match self.along {
            BinAxis::X => x,
            BinAxis::Y => y,
        };
        let k = ((s - low) / (high - low) * self.bins as f64) as usize;
        Some(k.min(self.bins - 1))
    }
}

/// One particle's position (m) and velocity (m/s), as fed to [`SlabAverage::add_sample`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VelocitySample {
    /// x (m).
    pub x: f64,
    /// y (m).
    pub y: f64,
    /// Streamwise velocity u_x (m/s).
    pub u: f64,
    /// Transverse velocity u_y (m/s).
    pub v: f64,
}

/// The mean velocity of one bin over every sample.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BinMean {
    /// Lower edge of the bin along the binned axis (m).
    pub lower: f64,
    /// Upper edge (m).
    pub upper: f64,
    /// Mean streamwise velocity (m/s); NaN-free: bins without particles are left out by
    /// [`SlabAverage::bin_means`].
    pub u: f64,
    /// Mean transverse velocity (m/s).
    pub v: f64,
    /// Particle visits summed over the samples.
    pub visits: u64,
}

impl BinMean {
    /// Centre of the bin (m).
    pub fn centre(&self) -> f64 {
        0.5 * (self.lower + self.upper)
    }
}

/// Per-bin sums of the velocities seen in a [`Slab`] over many samples (serialisable: it is part of a
/// checkpoint, and the sums restore exactly).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SlabAverage {
    slab: Slab,
    sum_u: Vec<f64>,
    sum_v: Vec<f64>,
    visits: Vec<u64>,
    samples: u64,
}

impl SlabAverage {
    /// An empty average over `slab`. Errors: a box with non-finite or inverted edges, or no bins.
    pub fn new(slab: Slab) -> Result<Self, AnalysisError> {
        let edges = [slab.x_min, slab.x_max, slab.y_min, slab.y_max];
        if let Some(&value) = edges.iter().find(|e| !e.is_finite()) {
            return Err(AnalysisError::InvalidParameter {
                name: "slab edge",
                value,
                requirement: "the slab's edges must be finite (m)",
            });
        }
        if slab.x_min >= slab.x_max || slab.y_min >= slab.y_max {
            return Err(AnalysisError::InvalidParameter {
                name: "slab width",
                value: (slab.x_max - slab.x_min).min(slab.y_max - slab.y_min),
                requirement: "each upper edge must lie above its lower edge",
            });
        }
        if slab.bins == 0 || slab.bins > MAX_BINS {
            return Err(AnalysisError::InvalidParameter {
                name: "slab bins",
                value: slab.bins as f64,
                requirement: "a slab needs at least one bin and at most 2^20",
            });
        }
        let n = slab.bins;
        Ok(Self { slab, sum_u: vec![0.0; n], sum_v: vec![0.0; n], visits: vec![0; n], samples: 0 })
    }

    /// The box.
    pub fn slab(&self) -> &Slab {
        &self.slab
    }

    /// Samples taken.
    pub fn samples(&self) -> u64 {
        self.samples
    }

    /// Adds one sample: every point inside the box, in the order given (sums in a fixed order, so the
    /// result does not depend on threads).
    pub fn add_sample(&mut self, points: impl IntoIterator<Item = VelocitySample>) {
        for p in points {
            if let Some(k) = self.slab.bin_of(p.x, p.y) {
                self.sum_u[k] += p.u;
                self.sum_v[k] += p.v;
                self.visits[k] += 1;
            }
        }
        self.samples += 1;
    }

    /// The mean of every bin that saw a particle, in the order of the binned axis.
    pub fn bin_means(&self) -> Vec<BinMean> {
        let (low, high) = self.slab.binned_range();
        let width = (high - low) / self.slab.bins as f64;
        (0..self.slab.bins)
            .filter(|&k| self.visits[k] > 0)
            .map(|k| {
                let n = self.visits[k] as f64;
                BinMean {
                    lower: low + k as f64 * width,
                    upper: low + (k + 1) as f64 * width,
                    u: self.sum_u[k] / n,
                    v: self.sum_v[k] / n,
                    visits: self.visits[k],
                }
            })
            .collect()
    }
}

/// The stream over a cross-section: its mean over the whole section, its spread over the core.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SectionStatistics {
    /// Mean streamwise velocity `U_mean` (m/s): the mean of every bin's mean (equal widths, so the area
    /// average over the section: the flux per height, the bulk speed of blockage corrections). A core
    /// mean would not do: next to a body the centre is slowed and the sides are sped up.
    pub mean_u: f64,
    /// Mean transverse velocity (m/s) over the section.
    pub mean_v: f64,
    /// `max_j |u_j - U_mean| / U_mean` over the core bins (`None` when `U_mean <= 0`).
    pub nonuniformity: Option<f64>,
    /// Core bins used for the non-uniformity.
    pub core_bins: usize,
}

/// The statistics of a cross-section profile `bins`: the mean over all of them, the non-uniformity over
/// the core, the bins lying wholly inside `[core_low, core_high]` (m), which leaves out the layers next to
/// the walls. `None` when no bin is in the core.
pub fn section_statistics(bins: &[BinMean], core_low: f64, core_high: f64) -> Option<SectionStatistics> {
    let core: Vec<&BinMean> = bins.iter().filter(|b| b.lower >= core_low && b.upper <= core_high).collect();
    if core.is_empty() {
        return None;
    }
    let n = bins.len() as f64;
    let mean_u = bins.iter().map(|b| b.u).sum::<f64>() / n;
    let mean_v = bins.iter().map(|b| b.v).sum::<f64>() / n;
    let nonuniformity =
        (mean_u > 0.0).then(|| core.iter().map(|b| (b.u - mean_u).abs()).fold(0.0, f64::max) / mean_u);
    Some(SectionStatistics { mean_u, mean_v, nonuniformity, core_bins: core.len() })
}

/// The length (in units of `diameter`) of the time-averaged recirculation bubble behind a body whose
/// rear is at `rear_x` (m), from the mean streamwise velocity of centreline bins ordered in x: the
/// distance from the rear to where the mean u_x, negative in the first reversed bin, turns back to
/// non-negative, linearly interpolated between the two bin centres around the sign change.
///
/// `None` when no bin has reversed flow, or when the flow is still reversed in the last bin (the bubble
/// is longer than the sampled range).
pub fn recirculation_length(centreline: &[BinMean], rear_x: f64, diameter: f64) -> Option<f64> {
    let first_reversed = centreline.iter().position(|b| b.u < 0.0)?;
    let rest = &centreline[first_reversed..];
    let k = rest.iter().position(|b| b.u >= 0.0)?;
    let (a, b) = (&rest[k - 1], &rest[k]);
    let (xa, xb) = (a.centre(), b.centre());
    let crossing = xa + (0.0 - a.u) * (xb - xa) / (b.u - a.u);
    Some((crossing - rear_x) / diameter)
}

/// A cylinder run's coefficients normalised by the measured stream speed `U_s` instead of the target
/// speed `U` the other coefficients use: forces over `rho U_s^2 D / 2` (each coefficient times
/// `(U / U_s)^2`), `St = f D / U_s` (times `U / U_s`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct StreamNormalised {
    /// `U_s / U`: the measured stream over the target.
    pub stream_to_target: f64,
    /// Mean drag coefficient.
    pub cd_mean: f64,
    /// Mean pressure drag coefficient.
    pub cd_pressure: f64,
    /// Mean viscous drag coefficient.
    pub cd_viscous: f64,
    /// Mean collision drag coefficient.
    pub cd_collision: f64,
    /// Lift rms about the mean (filtered).
    pub cl_rms: Option<f64>,
    /// Lift amplitude.
    pub cl_amplitude: Option<f64>,
    /// Strouhal number from the lift spectrum.
    pub strouhal: Option<f64>,
}

impl StreamNormalised {
    /// Renormalises `c` (normalised by `target`, m/s) by `stream` (m/s); `None` unless both are positive.
    pub fn new(c: &CylinderCoefficients, target: f64, stream: f64) -> Option<Self> {
        if !(target > 0.0 && stream > 0.0 && target.is_finite() && stream.is_finite()) {
            return None;
        }
        let ratio = target / stream;
        let force = ratio * ratio;
        Some(Self {
            stream_to_target: stream / target,
            cd_mean: c.cd_mean * force,
            cd_pressure: c.cd_pressure * force,
            cd_viscous: c.cd_viscous * force,
            cd_collision: c.cd_collision * force,
            cl_rms: c.cl_rms.map(|v| v * force),
            cl_amplitude: c.cl_amplitude.map(|v| v * force),
            strouhal: c.wake.strouhal.map(|st| st * ratio),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn section(bins: usize) -> SlabAverage {
        SlabAverage::new(Slab { x_min: 4.0, x_max: 4.5, y_min: 0.0, y_max: 4.0, bins, along: BinAxis::Y })
            .unwrap()
    }

    fn point(x: f64, y: f64, u: f64, v: f64) -> VelocitySample {
        VelocitySample { x, y, u, v }
    }

    #[test]
    fn the_nonuniformity_is_exact_on_a_synthetic_profile() {
        // Eight 0.5 m bins; the outer bin on each side is the wall layer (core [0.5, 3.5]). The bin means,
        // 2.5 | 2.75, 3.0, 3.25, 3.0, 3.0, 3.0 | 3.5, are exact in binary, so U_mean = 24 / 8 = 3 exactly and
        // the largest core deviation is 0.25: the metric must be 0.25 / 3 to the last bit (the wall bins'
        // 0.5 stays out of it).
        let core = [2.75, 3.0, 3.25, 3.0, 3.0, 3.0];
        let mut avg = section(8);
        for sample in 0..3 {
            let mut points = vec![point(4.2, 0.1, 2.5, 0.0), point(4.2, 3.9, 3.5, 0.0)];
            for (j, &u) in core.iter().enumerate() {
                let y = 0.5 + 0.5 * j as f64 + 0.25;
                // Two particles whose mean is the bin value, and a transverse velocity of zero mean.
                let d = 0.125 * f64::from(sample + 1);
                points.push(point(4.1, y - 0.1, u - d, 0.5));
                points.push(point(4.4, y + 0.1, u + d, -0.5));
            }
            // Outside the slab: ignored.
            points.push(point(3.9, 2.0, 100.0, 7.0));
            points.push(point(4.5, 2.0, 100.0, 7.0));
            avg.add_sample(points);
        }
        assert_eq!(avg.samples(), 3);
        let bins = avg.bin_means();
        assert_eq!(bins.len(), 8);
        assert_eq!(bins[0].u, 2.5);
        assert_eq!(bins[3].u, 3.25);
        let stats = section_statistics(&bins, 0.5, 3.5).unwrap();
        assert_eq!(stats.core_bins, 6);
        assert_eq!(stats.mean_u, 3.0);
        assert_eq!(stats.mean_v, 0.0);
        assert_eq!(stats.nonuniformity, Some(0.25 / 3.0));
        // With the wall layers in the core their 0.5 deviation dominates: the core margin matters.
        let all = section_statistics(&bins, 0.0, 4.0).unwrap();
        assert_eq!(all.mean_u, 3.0);
        assert_eq!(all.nonuniformity, Some(0.5 / 3.0));
    }

    #[test]
    fn a_uniform_profile_has_zero_nonuniformity_and_no_core_gives_none() {
        let mut avg = section(4);
        avg.add_sample((0..4).map(|j| point(4.25, 0.5 + j as f64, 3.0, 0.0)));
        let bins = avg.bin_means();
        assert_eq!(section_statistics(&bins, 0.0, 4.0).unwrap().nonuniformity, Some(0.0));
        assert!(section_statistics(&bins, 1.2, 1.8).is_none());
        let mut backwards = section(2);
        backwards.add_sample([point(4.25, 1.0, -1.0, 0.0)]);
        assert_eq!(section_statistics(&backwards.bin_means(), 0.0, 4.0).unwrap().nonuniformity, None);
    }

    #[test]
    fn bad_slabs_are_refused() {
        let good = Slab { x_min: 0.0, x_max: 1.0, y_min: 0.0, y_max: 1.0, bins: 2, along: BinAxis::X };
        assert!(SlabAverage::new(Slab { bins: 0, ..good }).is_err());
        assert!(SlabAverage::new(Slab { bins: usize::MAX, ..good }).is_err());
        assert!(SlabAverage::new(Slab { x_max: 0.0, ..good }).is_err());
        assert!(SlabAverage::new(Slab { y_min: f64::NAN, ..good }).is_err());
    }

    fn centreline(u: impl Fn(f64) -> f64) -> Vec<BinMean> {
        // Bins of 0.1 m from the rear at x = 6 to x = 10, sampled at their centres.
        let mut avg = SlabAverage::new(Slab {
            x_min: 6.0,
            x_max: 10.0,
            y_min: 4.9,
            y_max: 5.1,
            bins: 40,
            along: BinAxis::X,
        })
        .unwrap();
        avg.add_sample((0..40).map(|k| {
            let x = 6.05 + 0.1 * k as f64;
            point(x, 5.0, u(x), 0.0)
        }));
        avg.bin_means()
    }

    #[test]
    fn the_recirculation_length_is_where_a_synthetic_centreline_turns_positive() {
        // Linear in x with its zero at x = 7.5: the interpolation is exact, so L/D = 1.5 (D = 1 m).
        let bins = centreline(|x| 0.8 * (x - 7.5));
        let l = recirculation_length(&bins, 6.0, 1.0).unwrap();
        assert!((l - 1.5).abs() < 1e-12, "{l}");
        // The same bubble behind a 2 m body is 0.75 D long.
        assert!((recirculation_length(&bins, 6.0, 2.0).unwrap() - 0.75).abs() < 1e-12);
        // A bubble starting downstream of a small attached forward-flow zone still counts from the rear.
        let detached = centreline(|x| if x < 6.3 { 0.2 } else { 0.8 * (x - 7.5) });
        assert!((recirculation_length(&detached, 6.0, 1.0).unwrap() - 1.5).abs() < 1e-12);
    }

    #[test]
    fn no_reversed_flow_or_a_bubble_beyond_the_range_gives_none() {
        assert_eq!(recirculation_length(&centreline(|x| 0.1 * (x - 5.0)), 6.0, 1.0), None);
        assert_eq!(recirculation_length(&centreline(|_| -0.5), 6.0, 1.0), None);
    }
}
