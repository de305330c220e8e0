//! The warm-up of section 3.3: a uniform streamwise acceleration over the whole domain that brings the
//! fluid from rest to the target velocity, with the streamwise velocity capped at U.

use glam::DVec2;
use mps_core::ParticleKind;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::ConditionerError;

/// Time (s) a particle at rest takes to reach U under the default warm-up acceleration: the default
/// acceleration is `U / DEFAULT_RAMP_TIME` (1.5 m/s^2 for U = 3 m/s).
///
/// Why 2 s: it keeps the velocity increment per step tiny (`a dt / U = dt / 2 s`, 5e-4 at dt = 1e-3 s), so the
/// impulsive pressure response of the start is weak, while the whole warm-up (1.5 x 2 s = 3 s) stays below
/// one flow-through time of the ~15 m tunnels of the scenes (about 5 s at 3 m/s).
pub const DEFAULT_RAMP_TIME: f64 = 2.0;

/// Ratio of the default warm-up duration to the time a particle at rest needs to reach U (section 3.3:
/// "1.5 times the necessary time to a particle in rest acquires velocity U").
pub const DURATION_FACTOR: f64 = 1.5;

/// Scene-file configuration of the warm-up (section 3.3). Both fields may be left out.
///
/// In a RON scene: `(acceleration: Some(1.5), duration: None)` or `()`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WarmUpConfig {
    /// Uniform streamwise acceleration a (m/s^2) applied to every fluid particle during the warm-up.
    /// Default `None`: `U / 2 s` ([`DEFAULT_RAMP_TIME`]), i.e. 1.5 m/s^2 for U = 3 m/s.
    pub acceleration: Option<f64>,
    /// Duration of the warm-up (s), counted from t = 0. Default `None`: `1.5 U / a` ([`DURATION_FACTOR`]).
    /// `Some(0.0)` disables the warm-up: the conditioner acts from the first step.
    pub duration: Option<f64>,
}

/// The resolved warm-up: built by [`WarmUp::new`] from a [`WarmUpConfig`] and the target velocity U.
///
/// While `t < duration` only the periodic boundary works (the conditioner is off): every fluid particle is
/// accelerated by `a` along x and its streamwise velocity is capped at U.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct WarmUp {
    /// Uniform streamwise acceleration a (m/s^2).
    pub acceleration: f64,
    /// Duration (s): the warm-up is active for `0 <= t < duration`.
    pub duration: f64,
    /// Upper bound U (m/s) of the streamwise velocity during the warm-up.
    pub velocity_cap: f64,
}

impl WarmUp {
    /// Resolves `config` for target velocity `target_velocity` (U, m/s; for a sheared profile the largest
    /// target velocity, [`crate::TargetProfile::max_velocity`]).
    ///
    /// Checks: U positive and finite; the acceleration, if given, positive and finite; the duration, if
    /// given, non-negative and finite.
    pub fn new(config: &WarmUpConfig, target_velocity: f64) -> Result<Self, ConditionerError> {
        if !(target_velocity.is_finite() && target_velocity > 0.0) {
            return Err(ConditionerError::InvalidWarmUp {
                field: "conditioner.target (largest velocity)",
                value: target_velocity,
                requirement: "the warm-up accelerates the fluid from rest in +x up to the target velocity, \
                              which must therefore be positive and finite",
            });
        }
        let acceleration = match config.acceleration {
            Some(a) if a.is_finite() && a > 0.0 => a,
            Some(a) => {
                return Err(ConditionerError::InvalidWarmUp {
                    field: "warm_up.acceleration",
                    value: a,
                    requirement: "must be positive and finite (m/s^2); leave it out for the default U / 2 s",
                });
            }
            None => target_velocity / DEFAULT_RAMP_TIME,
        };
        let duration = match config.duration {
            Some(d) if d.is_finite() && d >= 0.0 => d,
            Some(d) => {
                return Err(ConditionerError::InvalidWarmUp {
                    field: "warm_up.duration",
                    value: d,
                    requirement: "must be non-negative and finite (s); 0 disables the warm-up, and leaving it \
                                  out gives 1.5 U / acceleration",
                });
            }
            None => DURATION_FACTOR * target_velocity / acceleration,
        };
        Ok(Self { acceleration, duration, velocity_cap: target_velocity })
    }

    /// Whether the warm-up is active at time `t` (s): `t < duration`.
    #[inline]
    pub fn is_active(&self, t: f64) -> bool {
        t < self.duration
    }

    /// Streamwise warm-up acceleration (m/s^2) at time `t` (s): `a` while active, zero afterwards.
    #[inline]
    pub fn acceleration_at(&self, t: f64) -> f64 {
        if self.is_active(t) { self.acceleration } else { 0.0 }
    }

    /// The paper's constraint: limits the streamwise velocity to U, `u_x = min(u_x, U)`. Returns whether
    /// the velocity was changed. The transverse component is left alone.
    #[inline]
    pub fn cap(&self, velocity: &mut DVec2) -> bool {
        if velocity.x > self.velocity_cap {
            velocity.x = self.velocity_cap;
            true
        } else {
            false
        }
    }

    /// [`WarmUp::cap`] on every fluid particle, in parallel; returns the number capped.
    ///
    /// # Panics
    /// If the slices have different lengths.
    pub fn cap_all(&self, velocities: &mut [DVec2], kinds: &[ParticleKind]) -> usize {
        assert_eq!(velocities.len(), kinds.len(), "cap_all: slice lengths differ");
        velocities
            .par_iter_mut()
            .zip(kinds.par_iter())
            .map(|(u, &kind)| usize::from(kind == ParticleKind::Fluid && self.cap(u)))
            .sum()
    }
}
