//! Pair terms that act between particles: the collision safety net and the reaction of the fluid on bodies.

use crate::fields::{Boundary, Operators};
use glam::DVec2;
use mps_core::{ParticleKind, weight};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Collision safety net (the classical MPS collision model; provenance in docs/method.md): a pair closer than
/// `distance_ratio * l0` that is still approaching exchanges an inelastic impulse along the line of centres.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CollisionModel {
    /// Fluid pairs closer than this many spacings collide. Default 0.5: only near-overlaps, so the net stays
    /// out of the way of the resolved flow; 0.85 is also in use (docs/method.md).
    pub distance_ratio: f64,
    /// Fluid-boundary pairs closer than this many spacings collide. Default 0.85: a lattice-cut
    /// body leaves diagonal gaps of `sqrt(2) l0` between its wall particles, which a fluid particle allowed
    /// within 0.707 l0 of both can slip through; with 0.5 one particle crossed all three layers of a
    /// D/dp = 10 cylinder within 2000 steps at Re = 100.
    pub boundary_distance_ratio: f64,
    /// Coefficient of restitution. Default 0.2.
    pub restitution: f64,
    /// Wall-penetration guard: a fluid particle found deeper than this many spacings below a boundary
    /// surface at the end of a step is put back at that depth and loses its velocity into the wall
    /// ([`CollisionModel::wall_penetrations`]). `None` turns it off. Default `Some(0.5)`: fluid particles
    /// sit at or above the surface (the deepest seen in developed D/dp 20 wakes is about 0.1 l0), so the
    /// guard acts only on a particle that has already slipped into the wall layer. There the dummy
    /// particles, which carry no pressure, cannot push it back, and the pressure of the fluid behind it
    /// drives it deeper every step until it collapses onto a dummy (the blow-up of the paper tunnel at
    /// Re = 50,000, D/dp = 20, step 12,573, without the guard).
    pub penetration_limit: Option<f64>,
}

impl Default for CollisionModel {
    fn default() -> Self {
        Self {
            distance_ratio: 0.5,
            boundary_distance_ratio: 0.85,
            restitution: 0.2,
            penetration_limit: Some(0.5),
        }
    }
}

/// No boundary neighbour in [`CollisionModel::velocity_changes`]'s `nearest_boundary`.
pub const NO_NEIGHBOUR: u32 = u32::MAX;

/// What the wall-penetration guard does to one fluid particle in a step (zero when it does nothing).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WallPush {
    /// Displacement back to the allowed depth (m).
    pub position: DVec2,
    /// Velocity change (m/s): the removed velocity into the wall.
    pub velocity: DVec2,
    /// Body of the boundary particle the surface was taken from ([`mps_core::NO_BODY`] if none).
    pub body: u32,
}

impl Default for WallPush {
    fn default() -> Self {
        Self { position: DVec2::ZERO, velocity: DVec2::ZERO, body: mps_core::NO_BODY }
    }
}

impl CollisionModel {
    /// Velocity changes of fluid particles (Jacobi-style: every pair sees the velocities before the
    /// collision). Boundary neighbours act as rigid mirrors (the impulse on the fluid particle is doubled:
    /// the wall does not move, so the fluid particle alone takes the whole exchange). Returns the changes in `delta_velocity`; the number of colliding pairs is returned.
    ///
    /// The same walk records, for each fluid particle, its nearest wall or dummy neighbour within
    /// `max(distance_ratio, boundary_distance_ratio) l0` in `nearest_boundary` ([`NO_NEIGHBOUR`] if none;
    /// ties go to the lower index): the wall guard ([`CollisionModel::wall_penetrations`]) takes the local
    /// surface from it at the end of the step without a second neighbour walk.
    pub fn velocity_changes(
        &self,
        ops: &Operators<'_>,
        velocity: &[DVec2],
        delta_velocity: &mut [DVec2],
        nearest_boundary: &mut [u32],
    ) -> usize {
        let limit = self.distance_ratio * ops.constants.spacing;
        let boundary_limit = self.boundary_distance_ratio * ops.constants.spacing;
        let reach = limit.max(boundary_limit);
        let e = self.restitution;
        delta_velocity
            .par_iter_mut()
            .zip(nearest_boundary.par_iter_mut())
            .enumerate()
            .map(|(i, (du, nearest))| {
                *du = DVec2::ZERO;
                *nearest = NO_NEIGHBOUR;
                if ops.kinds[i] != ParticleKind::Fluid {
                    return 0;
                }
                let mut pairs = 0;
                let mut nearest_distance = f64::INFINITY;
                for nb in ops.neighbours.neighbours(i, ops.positions, reach) {
                    let fluid_pair = ops.kinds[nb.j] == ParticleKind::Fluid;
                    if !fluid_pair
                        && (nb.distance < nearest_distance
                            || (nb.distance == nearest_distance && (nb.j as u32) < *nearest))
                    {
                        nearest_distance = nb.distance;
                        *nearest = nb.j as u32;
                    }
                    if nb.distance >= if fluid_pair { limit } else { boundary_limit } {
                        continue;
                    }
                    let unit = nb.displacement / nb.distance;
                    let approach = (velocity[i] - velocity[nb.j]).dot(unit);
                    if approach > 0.0 {
                        // Equal masses: the reduced mass is m/2; a rigid boundary has infinite mass.
                        let share = if fluid_pair { 0.5 } else { 1.0 };
                        *du -= (1.0 + e) * share * approach * unit;
                        pairs += 1;
                    }
                }
                pairs
            })
            .sum()
    }
}

impl CollisionModel {
    /// The wall-penetration guard (see [`CollisionModel::penetration_limit`]) on the state at the end of a
    /// step: for each fluid particle, the boundary particle `k` that [`CollisionModel::velocity_changes`]
    /// found nearest earlier in the step (`nearest_boundary`) gives the local surface (its outward normal
    /// `n_k` and depth `d_k`), so the particle's height above the surface is
    /// `s = (x_i - x_k) . n_k - d_k`, with the current positions. A particle more than `limit l0` below a
    /// surface always has a wall or dummy particle within `l0 / sqrt 2` (the wall layers are a full
    /// lattice), and the correction moves it far less than the remaining `0.85 l0 - l0 / sqrt 2` in a step,
    /// so that neighbour is always found. Where `s < -limit l0` the particle is moved back along `n_k` to
    /// `s = -limit l0` and its velocity relative to the boundary loses its component into the wall
    /// (restitution 0). Writes one [`WallPush`] per particle into `out` and returns how many particles it
    /// moved. Deterministic (each particle is independent).
    pub fn wall_penetrations(
        &self,
        ops: &Operators<'_>,
        boundary: &Boundary<'_>,
        velocity: &[DVec2],
        nearest_boundary: &[u32],
        out: &mut [WallPush],
    ) -> usize {
        let Some(limit) = self.penetration_limit else {
            out.iter_mut().for_each(|w| *w = WallPush::default());
            return 0;
        };
        let allowed = -limit * ops.constants.spacing;
        let domain = ops.neighbours.domain();
        out.par_iter_mut()
            .enumerate()
            .map(|(i, push)| {
                *push = WallPush::default();
                if ops.kinds[i] != ParticleKind::Fluid {
                    return 0;
                }
                let k = nearest_boundary[i];
                if k == NO_NEIGHBOUR {
                    return 0;
                }
                let k = k as usize;
                let normal = boundary.normal[k];
                if normal == DVec2::ZERO {
                    return 0;
                }
                let from_wall = domain.minimum_image(ops.positions[i] - ops.positions[k]);
                let height = from_wall.dot(normal) - boundary.depth[k];
                if height >= allowed {
                    return 0;
                }
                let into_wall = (velocity[i] - velocity[k]).dot(normal).min(0.0);
                *push = WallPush {
                    position: (allowed - height) * normal,
                    velocity: -into_wall * normal,
                    body: boundary.body[k],
                };
                1
            })
            .sum()
    }

    /// The velocity the collisions take from the fluid on boundary particles of body `body_id` (m/s, summed
    /// over the fluid particles, before multiplying by their mass): `sum (1 + e) approach e_ij` over the
    /// fluid-boundary pairs that [`CollisionModel::velocity_changes`] treats as colliding, with the same
    /// state. `mass * this / dt` is the force the collisions exert on the body (N/m), the reaction of the
    /// impulses the fluid receives; it belongs to the momentum-consistent body force. Deterministic.
    ///
    /// `delta_velocity` is the output of that [`CollisionModel::velocity_changes`] call: only particles it
    /// changed can have a colliding pair, so the others are skipped without a neighbour search (the pass
    /// runs every step on the hot path, and only a few dozen particles collide).
    pub fn boundary_impulse(
        &self,
        ops: &Operators<'_>,
        velocity: &[DVec2],
        delta_velocity: &[DVec2],
        body: &[u32],
        body_id: u32,
    ) -> DVec2 {
        let boundary_limit = self.boundary_distance_ratio * ops.constants.spacing;
        let e = self.restitution;
        mps_core::deterministic_sum(ops.positions.len(), |i| {
            if ops.kinds[i] != ParticleKind::Fluid || delta_velocity[i] == DVec2::ZERO {
                return DVec2::ZERO;
            }
            let mut sum = DVec2::ZERO;
            for nb in ops.neighbours.neighbours(i, ops.positions, boundary_limit) {
                if ops.kinds[nb.j] == ParticleKind::Fluid || body[nb.j] != body_id {
                    continue;
                }
                let unit = nb.displacement / nb.distance;
                let approach = (velocity[i] - velocity[nb.j]).dot(unit);
                if approach > 0.0 {
                    sum += (1.0 + e) * approach * unit;
                }
            }
            sum
        })
    }
}

/// Force per unit span on one body (N/m), split into the pressure and viscous parts.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct BodyForce {
    /// Pressure part.
    pub pressure: DVec2,
    /// Viscous part.
    pub viscous: DVec2,
}

impl BodyForce {
    /// Total force.
    pub fn total(&self) -> DVec2 {
        self.pressure + self.viscous
    }
}

impl std::ops::Add for BodyForce {
    type Output = BodyForce;
    fn add(self, o: BodyForce) -> BodyForce {
        BodyForce { pressure: self.pressure + o.pressure, viscous: self.viscous + o.viscous }
    }
}

impl Operators<'_> {
    /// Viscous force per unit span of the fluid on body `body_id` (N/m): the reaction of the viscous pair
    /// terms the fluid feels, `F = -sum_{i fluid} m_i sum_{j in body} nu (2d/(n0 lambda)) (u_j,eff - u_i)
    /// w_ij` with `m_i = rho l0^2`. The pair terms are antisymmetric, so this is momentum consistent.
    /// (The pressure part is [`Operators::surface_pressure_force`]: the pair terms of the minimum-pressure
    /// gradient are pressure differences, not pressures.) Summed in a fixed order (deterministic).
    pub fn viscous_body_force(
        &self,
        body_id: u32,
        velocity: &[DVec2],
        boundary: &Boundary<'_>,
        density: f64,
        viscosity: f64,
    ) -> DVec2 {
        if viscosity <= 0.0 {
            return DVec2::ZERO;
        }
        let c = self.constants;
        let mass = density * c.spacing * c.spacing;
        let re = c.laplacian_radius;
        let lap = c.laplacian_coefficient();
        mps_core::deterministic_sum(self.positions.len(), |i| {
            if self.kinds[i] != ParticleKind::Fluid || !self.may_touch_body(i) {
                return DVec2::ZERO;
            }
            let mut f = DVec2::ZERO;
            let mut foot = None;
            // Kind and body first: most fluid particles have no neighbour on this body, and the test
            // spares them every candidate's distance (the same pairs in the same order as a full walk).
            let on_body = |j: usize| self.kinds[j] != ParticleKind::Fluid && boundary.body[j] == body_id;
            for nb in self.neighbours.neighbours_where(i, self.positions, re, on_body) {
                let foot = *foot.get_or_insert_with(|| self.surface_foot(i, boundary));
                let uj = boundary.velocity_seen_by(nb.j, velocity[i], velocity[nb.j], nb.displacement, foot);
                f -= mass * viscosity * lap * (uj - velocity[i]) * weight(nb.distance, re);
            }
            f
        })
    }
}

impl Operators<'_> {
    /// Pressure force per unit span on body `body_id` (N/m) as the surface integral
    /// `F = -sum_w P_s(w) n_w ds`, over the body's first-layer wall particles `w`, with `ds = perimeter /
    /// (number of wall particles)` and `P_s(w)` the pressure interpolated to the surface point
    /// `x_w + depth_w n_w` (a Shepard average with the MPS weight over the fluid and wall particles within
    /// the gradient radius of `w`).
    ///
    /// Why not the pair reaction of the minimum-pressure gradient: its pair terms are differences
    /// `P_j - P_hat_i`, not pressures, so the body would feel only the local pressure *variation* (a
    /// submerged body would lose almost all of its buoyancy). The viscous pair terms are antisymmetric and
    /// stay in [`Operators::viscous_body_force`].
    pub fn surface_pressure_force(
        &self,
        body_id: u32,
        pressure: &[f64],
        boundary: &Boundary<'_>,
        perimeter: f64,
    ) -> DVec2 {
        let re = self.constants.gradient_radius;
        let is_wall = |i: usize| self.kinds[i] == ParticleKind::Wall && boundary.body[i] == body_id;
        let count = mps_core::deterministic_sum(self.positions.len(), |i| usize::from(is_wall(i)));
        if count == 0 {
            return DVec2::ZERO;
        }
        let ds = perimeter / count as f64;
        mps_core::deterministic_sum(self.positions.len(), |w| {
            if !is_wall(w) {
                return DVec2::ZERO;
            }
            let surface = boundary.depth[w] * boundary.normal[w];
            let mut acc = 0.0;
            let mut wsum = 0.0;
            let own = weight(surface.length().max(1e-6 * re), re);
            acc += own * pressure[w];
            wsum += own;
            // The surface point lies `depth` outside the wall particle: search that much further.
            let reach = (re + surface.length()).min(self.neighbours.radius());
            for nb in self.neighbours.neighbours(w, self.positions, reach) {
                if !self.kinds[nb.j].has_pressure() {
                    continue;
                }
                let r = (nb.displacement - surface).length();
                if r >= re {
                    continue;
                }
                let wt = weight(r.max(1e-6 * re), re);
                acc += wt * pressure[nb.j];
                wsum += wt;
            }
            let p_surface = if wsum > 0.0 { acc / wsum } else { pressure[w] };
            -p_surface * boundary.normal[w] * ds
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::boundary::WallModel;
    use mps_core::{Domain, KernelRadii, ReferenceConstants};
    use mps_neighbours::NeighbourList;

    /// A flat wall under fluid on a lattice: rows 0-2 dummy, row 3 wall (its surface at y = 4 l0, normal
    /// +y), rows 4 and up fluid.
    struct WallScene {
        x: Vec<DVec2>,
        kind: Vec<ParticleKind>,
        normal: Vec<DVec2>,
        depth: Vec<f64>,
        body: Vec<u32>,
    }

    fn wall_and_fluid(l0: f64) -> WallScene {
        let (mut x, mut kind, mut normal, mut depth, mut body) = (vec![], vec![], vec![], vec![], vec![]);
        for j in 0..10 {
            for i in 0..16 {
                x.push(DVec2::new((i as f64 + 0.5) * l0, (j as f64 + 0.5) * l0));
                let boundary = j < 4;
                kind.push(match j {
                    0..=2 => ParticleKind::Dummy,
                    3 => ParticleKind::Wall,
                    _ => ParticleKind::Fluid,
                });
                normal.push(if boundary { DVec2::Y } else { DVec2::ZERO });
                depth.push(if boundary { (4.0 - (j as f64 + 0.5)) * l0 } else { 0.0 });
                body.push(if boundary { 7 } else { mps_core::NO_BODY });
            }
        }
        WallScene { x, kind, normal, depth, body }
    }

    #[test]
    fn the_wall_guard_puts_back_only_a_particle_deeper_than_the_limit() {
        let l0 = 0.05;
        let WallScene { mut x, kind, normal, depth, body } = wall_and_fluid(l0);
        let surface = 4.0 * l0;
        // Two fluid particles of row 4 pushed between the wall particles (half a column over): one 0.8 l0
        // below the surface (past the 0.5 l0 limit), one 0.3 l0 below (within it).
        let (deep, shallow) = (4 * 16 + 5, 4 * 16 + 10);
        x[deep] = DVec2::new(6.0 * l0, surface - 0.8 * l0);
        x[shallow] = DVec2::new(11.0 * l0, surface - 0.3 * l0);
        let mut velocity = vec![DVec2::ZERO; x.len()];
        velocity[deep] = DVec2::new(1.0, -2.0);
        velocity[shallow] = DVec2::new(1.0, -2.0);
        let domain = Domain::new(DVec2::ZERO, DVec2::new(16.0 * l0, 10.0 * l0), [true, false]).unwrap();
        let constants = ReferenceConstants::from_lattice(l0, KernelRadii::default());
        let mut list = NeighbourList::new(domain, constants.max_radius(), 0.1 * l0).unwrap();
        list.build(&x).unwrap();
        let ops = Operators::new(&x, &kind, &list, &constants);
        let models = [WallModel::NoSlip];
        let boundary = Boundary { body: &body, normal: &normal, depth: &depth, models: &models };
        let mut out = vec![WallPush::default(); x.len()];

        let guard = CollisionModel::default();
        let mut delta_velocity = vec![DVec2::ZERO; x.len()];
        let mut nearest = vec![0; x.len()];
        guard.velocity_changes(&ops, &velocity, &mut delta_velocity, &mut nearest);
        for i in [deep, shallow] {
            let k = nearest[i] as usize;
            assert!(k != NO_NEIGHBOUR as usize && kind[k] == ParticleKind::Wall, "particle {i}: {k}");
        }
        assert!(nearest.iter().zip(&kind).all(|(&k, &t)| t == ParticleKind::Fluid || k == NO_NEIGHBOUR));
        assert_eq!(guard.wall_penetrations(&ops, &boundary, &velocity, &nearest, &mut out), 1);
        // Back to 0.5 l0 below the surface, straight up; the velocity into the wall removed, the
        // tangential part kept; the body of the wall recorded.
        assert!((out[deep].position - DVec2::new(0.0, 0.3 * l0)).length() < 1e-12, "{:?}", out[deep]);
        assert!((out[deep].velocity - DVec2::new(0.0, 2.0)).length() < 1e-12);
        assert_eq!(out[deep].body, 7);
        for (i, push) in out.iter().enumerate().filter(|(i, _)| *i != deep) {
            assert_eq!(*push, WallPush::default(), "particle {i} was moved");
        }
        // Moving away from the wall keeps the velocity, only the position is restored.
        velocity[deep] = DVec2::new(1.0, 0.5);
        guard.wall_penetrations(&ops, &boundary, &velocity, &nearest, &mut out);
        assert_eq!(out[deep].velocity, DVec2::ZERO);
        assert!(out[deep].position.y > 0.0);

        let off = CollisionModel { penetration_limit: None, ..guard };
        assert_eq!(off.wall_penetrations(&ops, &boundary, &velocity, &nearest, &mut out), 0);
        assert!(out.iter().all(|p| *p == WallPush::default()));
    }
}
