//! Particle shifting: the stabilising rearrangement of Xu, Stansby & Laurence (2009), with the Taylor
//! velocity correction.

use serde::{Deserialize, Serialize};

/// Settings of particle shifting. After each step every fluid particle that is not a free-surface particle
/// moves by `dr_i = coefficient * U_max * dt * s_i` ([`crate::Operators::shifting_direction`]: away from
/// crowded neighbours, zero on the lattice), capped at `max_ratio * l0`; with `velocity_correction` its
/// velocity is carried along to first order, `u_i += (grad u)_i dr_i`, so the shift does not smear the
/// velocity field (Xu 2009 Eq. 34; PySPH `CorrectVelocities`).
///
/// What it costs: two more neighbour sweeps a step (direction and velocity gradient), and an added
/// diffusion of order `coefficient U dt l0` (measure it: `cases/taylor_green.ron`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ShiftingModel {
    /// Xu's `beta`. Default 0.04 (Xu et al. give 0.01-0.1).
    pub coefficient: f64,
    /// Largest shift in spacings. Default 0.1.
    pub max_ratio: f64,
    /// Correct the velocity by its gradient over the shift. Default true.
    pub velocity_correction: bool,
}

impl Default for ShiftingModel {
    fn default() -> Self {
        Self { coefficient: 0.04, max_ratio: 0.1, velocity_correction: true }
    }
}
