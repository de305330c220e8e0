//! The target streamwise velocity profile `U(y)` the conditioner drives the flow towards.

use serde::{Deserialize, Serialize};

use crate::ConditionerError;

/// Default uniform target velocity U (m/s): the far-field velocity of every scene of the seed paper
/// (section 4.2, "uniform with U = 3 m/s").
pub const DEFAULT_TARGET_VELOCITY: f64 = 3.0;

/// Target streamwise velocity `U(y)` (m/s) of Eq. 12, `epsilon(u_x) = U - u_x`.
///
/// The seed paper only uses [`TargetProfile::Uniform`]; the other variants are extensions. In a RON scene:
/// `target: Uniform(velocity: 3.0)` or
/// `target: Linear(velocity_at_bottom: 2.0, velocity_at_top: 4.0, bottom: 0.0, top: 4.0)`.
///
/// Default: `Uniform { velocity: 3.0 }` ([`DEFAULT_TARGET_VELOCITY`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum TargetProfile {
    /// The same velocity at every height: `U(y) = velocity` (m/s).
    Uniform {
        /// Target streamwise velocity U (m/s).
        velocity: f64,
    },
    /// A sheared profile varying linearly between two heights and constant beyond them:
    /// `U(y) = velocity_at_bottom + (velocity_at_top - velocity_at_bottom) (y - bottom)/(top - bottom)` for
    /// `bottom <= y <= top`, `velocity_at_bottom` below `bottom` and `velocity_at_top` above `top`.
    Linear {
        /// Target velocity at `y = bottom` and below (m/s).
        velocity_at_bottom: f64,
        /// Target velocity at `y = top` and above (m/s).
        velocity_at_top: f64,
        /// Height where the ramp starts (m).
        bottom: f64,
        /// Height where the ramp ends (m); must be greater than `bottom`.
        top: f64,
    },
}

impl Default for TargetProfile {
    fn default() -> Self {
        TargetProfile::Uniform { velocity: DEFAULT_TARGET_VELOCITY }
    }
}

impl TargetProfile {
    /// Target streamwise velocity `U(y)` (m/s) at height `y` (m).
    #[inline]
    pub fn velocity_at(&self, y: f64) -> f64 {
        match *self {
            TargetProfile::Uniform { velocity } => velocity,
            TargetProfile::Linear { velocity_at_bottom, velocity_at_top, bottom, top } => {
                let s = ((y - bottom) / (top - bottom)).clamp(0.0, 1.0);
                velocity_at_bottom + (velocity_at_top - velocity_at_bottom) * s
            }
        }
    }

    /// The largest target velocity of the profile (m/s): the `U` of the warm-up (section 3.3), which uses a
    /// single velocity for its duration estimate and its cap.
    pub fn max_velocity(&self) -> f64 {
        match *self {
            TargetProfile::Uniform { velocity } => velocity,
            TargetProfile::Linear { velocity_at_bottom, velocity_at_top, .. } => {
                velocity_at_bottom.max(velocity_at_top)
            }
        }
    }

    /// Checks that every field is finite and, for [`TargetProfile::Linear`], that `top > bottom`.
    /// Negative or zero velocities are allowed here (the conditioner can hold fluid at rest); the warm-up
    /// checks separately that its velocity is positive.
    pub fn validate(&self) -> Result<(), ConditionerError> {
        const FINITE: &str = "must be a finite number (m/s or m)";
        let check = |field: &'static str, value: f64| {
            if value.is_finite() {
                Ok(())
            } else {
                Err(ConditionerError::InvalidProfile { field, value, requirement: FINITE })
            }
        };
        match *self {
            TargetProfile::Uniform { velocity } => check("conditioner.target.velocity", velocity),
            TargetProfile::Linear { velocity_at_bottom, velocity_at_top, bottom, top } => {
                check("conditioner.target.velocity_at_bottom", velocity_at_bottom)?;
                check("conditioner.target.velocity_at_top", velocity_at_top)?;
                check("conditioner.target.bottom", bottom)?;
                check("conditioner.target.top", top)?;
                if top > bottom {
                    Ok(())
                } else {
                    Err(ConditionerError::InvalidProfile {
                        field: "conditioner.target.top",
                        value: top,
                        requirement: "must be greater than conditioner.target.bottom: the linear profile ramps \
                                      from bottom up to top; swap the two heights",
                    })
                }
            }
        }
    }
}
