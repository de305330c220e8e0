//! The scratch buffers of the step, sized once: nothing allocates in the time loop.

use glam::{DMat2, DVec2};
use mps_core::PermuteScratch;
use mps_operators::{Operators, WallPush};

use crate::StepParameters;

/// Per-particle scratch fields of the step. The optional models' buffers stay empty when the model is off.
#[derive(Default)]
pub struct Workspace {
    /// Velocity Laplacian (1/(m s)).
    pub(crate) laplacian: Vec<DVec2>,
    /// Explicit acceleration (m/s^2).
    pub(crate) acceleration: Vec<DVec2>,
    /// Pressure gradient (Pa/m).
    pub(crate) gradient: Vec<DVec2>,
    /// Collision velocity changes (m/s).
    pub(crate) delta_velocity: Vec<DVec2>,
    /// Positions at the start of the step, for the recirculation's crossing test.
    pub(crate) old_positions: Vec<DVec2>,
    /// Neighbourhood minimum pressure `P_hat` (Pa).
    pub(crate) minimum: Vec<f64>,
    /// The pressure field with the dummies' extrapolated values, swapped with the particles' pressure.
    pub(crate) dummy_pressure: Vec<f64>,
    /// Velocity divergence at `r*` (1/s), for the mixed source term.
    pub(crate) divergence: Vec<f64>,
    /// Free-surface (Dirichlet) flags of the step.
    pub(crate) dirichlet: Vec<bool>,
    /// Shifting direction.
    pub(crate) shift: Vec<DVec2>,
    /// Wall-guard moves.
    pub(crate) wall_push: Vec<WallPush>,
    /// Nearest boundary neighbour of each fluid particle, from the collision pass.
    pub(crate) nearest_boundary: Vec<u32>,
    /// Velocity gradient (corrected Laplacian, shifting correction).
    pub(crate) velocity_gradient: Vec<DMat2>,
    /// Cell order of the last reordering.
    pub(crate) order: Vec<u32>,
    /// Scratch of `Particles::permute`.
    pub(crate) permute: PermuteScratch,
    /// `Operators::body_neighbourhood` of the current neighbour list (recomputed at every build), or
    /// empty in a scene without body particles.
    pub(crate) near_bodies: Vec<bool>,
}

impl Workspace {
    /// `ops` with the body sums' mask of the current neighbour list, where the scene has bodies.
    pub(crate) fn with_near_bodies<'a>(&'a self, ops: Operators<'a>) -> Operators<'a> {
        if self.near_bodies.is_empty() { ops } else { ops.with_body_neighbourhood(&self.near_bodies) }
    }

    /// Buffers for `n` particles and the models `parameters` switch on.
    pub fn new(n: usize, parameters: &StepParameters) -> Self {
        let mut s = Self::default();
        s.laplacian.resize(n, DVec2::ZERO);
        s.acceleration.resize(n, DVec2::ZERO);
        s.gradient.resize(n, DVec2::ZERO);
        s.delta_velocity.resize(n, DVec2::ZERO);
        s.old_positions.resize(n, DVec2::ZERO);
        s.minimum.resize(n, 0.0);
        s.divergence.resize(n, 0.0);
        s.dirichlet.resize(n, false);
        if parameters.pressure.dummy_pressure {
            s.dummy_pressure.resize(n, 0.0);
        }
        if parameters.collision.is_some() {
            s.nearest_boundary.resize(n, 0);
        }
        if parameters.collision.is_some_and(|c| c.penetration_limit.is_some()) {
            s.wall_push.resize(n, WallPush::default());
        }
        if parameters.shifting.is_some() || parameters.corrected_laplacian {
            s.shift.resize(n, DVec2::ZERO);
            s.velocity_gradient.resize(n, DMat2::ZERO);
        }
        s
    }
}
