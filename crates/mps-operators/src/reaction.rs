//! The exact reaction on bodies of the pair terms the fluid receives from their wall and dummy particles
//! in a step: the momentum the fluid loses to each body.
//!
//! Each pair term of the step's pressure gradient and viscous Laplacian between a fluid particle `i` and
//! a boundary particle `j` is a force on `i`; the body of `j` takes its opposite. Summing those over a
//! body gives the force it feels as the fluid's momentum balance sees it, whatever the pair form: with
//! these reactions, `d(fluid momentum)/dt = external forces - sum of reactions + the fluid-fluid pair
//! terms` holds to rounding. The fluid-fluid pairs cancel only for antisymmetric pair forms (the viscous
//! Laplacian, the symmetric gradient); the minimum-pressure and difference forms leave a net force
//! ([`Operators::fluid_pressure_force`] minus the reactions measures it).

use crate::GradientForm;
use crate::fields::{Boundary, Operators, corrective, outer, pair_pressure};
use glam::{DMat2, DVec2};
use mps_core::{ParticleKind, weight};

/// The most bodies one reaction pass accumulates.
pub const MAX_REACTION_BODIES: usize = 4;

/// One force per reaction slot (the order of the `bodies` argument), addable for
/// [`mps_core::deterministic_sum`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PerBody(pub [DVec2; MAX_REACTION_BODIES]);

impl std::ops::Add for PerBody {
    type Output = PerBody;
    fn add(mut self, o: PerBody) -> PerBody {
        for (a, b) in self.0.iter_mut().zip(o.0) {
            *a += b;
        }
        self
    }
}

/// The slot of body `id` among `bodies`.
#[inline]
fn slot(bodies: &[u32], id: u32) -> Option<usize> {
    bodies.iter().position(|&b| b == id)
}

impl Operators<'_> {
    /// Reaction on each of `bodies` (at most [`MAX_REACTION_BODIES`]; the rest are ignored) of the viscous
    /// pair terms, N/m: `R_b = -sum_{i fluid} m nu (2d/(n0 lambda)) sum_{j in b} (u_j,eff - u_i - G_i r_ij)
    /// w_ij`, `m = rho l0^2`, with `G_i` the velocity gradient of the corrected Laplacian (`gradient`,
    /// [`Operators::velocity_laplacian_corrected`]) or none. The same pairs, radius and wall model as the
    /// step's viscous term. Deterministic.
    pub fn viscous_reaction(
        &self,
        bodies: &[u32],
        velocity: &[DVec2],
        boundary: &Boundary<'_>,
        gradient: Option<&[DMat2]>,
        density: f64,
        viscosity: f64,
    ) -> PerBody {
        let c = self.constants;
        let scale = density * c.spacing * c.spacing * viscosity * c.laplacian_coefficient();
        let re = c.laplacian_radius;
        let bodies = &bodies[..bodies.len().min(MAX_REACTION_BODIES)];
        mps_core::deterministic_sum(self.positions.len(), |i| {
            let mut out = PerBody::default();
            if self.kinds[i] != ParticleKind::Fluid || viscosity <= 0.0 || !self.may_touch_body(i) {
                return out;
            }
            let ui = velocity[i];
            let g = gradient.map(|g| g[i]);
            // Only the boundary neighbours of the bodies count: the others are dropped before their
            // distance is computed (the same pairs in the same order).
            let of_a_body =
                |j: usize| self.kinds[j] != ParticleKind::Fluid && slot(bodies, boundary.body[j]).is_some();
            let mut foot = None;
            for nb in self.neighbours.neighbours_where(i, self.positions, re, of_a_body) {
                let Some(k) = slot(bodies, boundary.body[nb.j]) else { continue };
                // Only the particles next to a body need their foot: found at their first body pair.
                let foot = *foot.get_or_insert_with(|| self.surface_foot(i, boundary));
                let uj = boundary.velocity_seen_by(nb.j, ui, velocity[nb.j], nb.displacement, foot);
                let linear = g.map_or(DVec2::ZERO, |g| g * nb.displacement);
                out.0[k] -= scale * (uj - ui - linear) * weight(nb.distance, re);
            }
            out
        })
    }

    /// Reaction on each of `bodies` (at most [`MAX_REACTION_BODIES`]) of the pressure-gradient pair terms,
    /// N/m: `R_b = (m / rho) sum_{i fluid} C_i (d/n0) sum_{j in b} p_ij r_ij w_ij / |r_ij|^2` with the pair
    /// factor `p_ij` of `form` (`P_j - P_hat_i` for the minimum-pressure form, `minimum` =
    /// [`Operators::minimum_pressure`]), `C_i` the corrective matrix when `corrected`, and the
    /// pressure-carrying kinds of these operators (dummies only [`Operators::with_dummy_pressure`]): term
    /// for term what [`Operators::pressure_gradient`] gives the fluid. Deterministic.
    pub fn pressure_reaction(
        &self,
        bodies: &[u32],
        body: &[u32],
        pressure: &[f64],
        minimum: &[f64],
        form: GradientForm,
        corrected: bool,
    ) -> PerBody {
        let c = self.constants;
        // m / rho = l0^2: the acceleration -grad P / rho times the mass.
        let volume = c.spacing * c.spacing;
        let coefficient = c.gradient_coefficient();
        let re = c.gradient_radius;
        let bodies = &bodies[..bodies.len().min(MAX_REACTION_BODIES)];
        mps_core::deterministic_sum(self.positions.len(), |i| {
            let mut out = PerBody::default();
            if self.kinds[i] != ParticleKind::Fluid || !self.may_touch_body(i) {
                return out;
            }
            // Most fluid particles have no boundary neighbour of a body: they are told apart by kinds and
            // body ids before any distance is computed (the same test as `touched` below).
            let on_a_body = |j: usize| {
                self.kinds[j] != ParticleKind::Fluid
                    && self.carries_pressure(self.kinds[j])
                    && slot(bodies, body[j]).is_some()
            };
            if self.neighbours.neighbours_where(i, self.positions, re, on_a_body).next().is_none() {
                return out;
            }
            let mut moment = DMat2::ZERO;
            let mut count = 0;
            let mut touched = false;
            let carries = |j: usize| self.carries_pressure(self.kinds[j]);
            for nb in self.neighbours.neighbours_where(i, self.positions, re, carries) {
                let w = weight(nb.distance, re) / (nb.distance * nb.distance);
                if corrected {
                    moment += outer(nb.displacement, nb.displacement, w);
                    count += 1;
                }
                if self.kinds[nb.j] == ParticleKind::Fluid {
                    continue;
                }
                let Some(k) = slot(bodies, body[nb.j]) else { continue };
                let pair = pair_pressure(form, (pressure[i], minimum[i]), (pressure[nb.j], minimum[nb.j]));
                out.0[k] += pair * nb.displacement * w;
                touched = true;
            }
            if !touched {
                return out;
            }
            let matrix = if corrected { corrective(coefficient * moment, count) } else { DMat2::IDENTITY };
            for f in &mut out.0 {
                *f = volume * (matrix * (coefficient * *f));
            }
            out
        })
    }

    /// Total force of the pressure gradient on the fluid (N/m), `-sum_{i fluid} l0^2 grad P_i` over the
    /// gradient the step applied (`gradient`, Pa/m). Minus the reactions on every body, it is the net force
    /// of the fluid-fluid pair terms: zero for the symmetric form, not for the minimum-pressure one.
    pub fn fluid_pressure_force(&self, gradient: &[DVec2]) -> DVec2 {
        let volume = self.constants.spacing * self.constants.spacing;
        mps_core::deterministic_sum(self.positions.len(), |i| {
            if self.kinds[i] == ParticleKind::Fluid { -volume * gradient[i] } else { DVec2::ZERO }
        })
    }
}

#[cfg(test)]
mod tests;
