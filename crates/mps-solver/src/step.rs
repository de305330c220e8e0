//! One time step, `Simulation::advance`, as a sequence of named phases (paper Fig. 1). Each phase is a
//! method (or, where it needs the particle fields borrowed apart, a function) of its own.

use glam::DVec2;
use mps_operators::{Boundary, GradientForm, Operators, ShiftingModel, free_surface_flags};
use mps_pressure::{PressureError, PressureInputs, PressureSystem, SolveReport, SourceTerm};
use rayon::prelude::*;
use serde::Serialize;

use crate::integrate::move_fluid;
use crate::simulation::boundary_of;
use crate::timing::PhaseTimer;
use crate::{Simulation, SimulationError, StepParameters, Workspace};

/// What one step did.
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct StepReport {
    /// Pressure solve outcome.
    pub solve: SolveReport,
    /// Colliding pairs.
    pub collisions: usize,
    /// Fluid particles the wall-penetration guard put back above a wall (`CollisionModel::penetration_limit`).
    pub wall_pushes: usize,
    /// Largest fluid speed after the step (m/s).
    pub max_speed: f64,
    /// Neighbour-list rebuilds because the particles' displacements since the last build had spread by
    /// more than the skin (the reorder's rebuilds every `numerics.reorder_every` steps not counted).
    pub rebuilds: usize,
}

impl Simulation {
    /// Advances one time step: neighbours, explicit forces, prediction, collision, pressure (assembly and
    /// solve), correction, shifting, wall guard, recirculation bookkeeping, checks.
    pub fn advance(&mut self) -> Result<StepReport, SimulationError> {
        let dt = self.parameters.dt;
        let mut report = StepReport::default();
        let mut timer = PhaseTimer::start();
        report.rebuilds += self.find_neighbours()?;
        timer.lap(&mut self.timings.neighbours);

        self.explicit_forces();
        timer.lap(&mut self.timings.explicit);
        self.viscous_reactions();
        timer.lap(&mut self.timings.reactions);
        self.predict();
        timer.lap(&mut self.timings.explicit);
        if self.move_bodies() {
            timer.lap(&mut self.timings.move_bodies);
        }
        // At r*, where number density, pressure and gradient are evaluated: the list is rebuilt only when
        // the skin has run out (about every 1 / (2 Courant / skin) steps). Which valid list answers a
        // query does not change the answer (sorted rows, filtered by the current distance), so the
        // results do not depend on when it was built.
        report.rebuilds += self.revalidate_neighbours()?;
        timer.lap(&mut self.timings.neighbours);
        report.collisions = self.collide();
        timer.lap(&mut self.timings.explicit);
        report.rebuilds += self.revalidate_neighbours()?;
        timer.lap(&mut self.timings.neighbours);

        report.solve = self.pressure(&mut timer)?;
        timer.lap(&mut self.timings.correction);
        self.pressure_reactions();
        timer.lap(&mut self.timings.reactions);
        self.correct();
        report.rebuilds += self.shift()?;
        report.wall_pushes = self.guard_walls();
        self.finish_recirculation();
        // After the conditioner's update, so an elastic body is driven by the state the run reports.
        self.latch_body_forces();
        timer.lap(&mut self.timings.correction);

        self.time += dt;
        self.step += 1;
        report.max_speed = self.check_state()?;
        timer.lap(&mut self.timings.checks);
        Ok(report)
    }

    /// Builds the neighbour list at the current positions.
    pub(crate) fn rebuild_neighbours(&mut self) -> Result<(), SimulationError> {
        let (step, time) = (self.step, self.time);
        self.neighbours.build(&self.particles.position).map_err(|source| SimulationError::Neighbours {
            step,
            time,
            source,
        })?;
        let (p, w) = (&self.particles, &mut self.workspace);
        if !w.near_bodies.is_empty() {
            let ops = Operators::new(&p.position, &p.kind, &self.neighbours, &self.constants);
            ops.body_neighbourhood(&p.body, &mut w.near_bodies);
        }
        Ok(())
    }

    /// Rebuilds the neighbour list if it is no longer valid (`NeighbourList::is_valid_for`). Returns
    /// the rebuilds (0 or 1).
    fn revalidate_neighbours(&mut self) -> Result<usize, SimulationError> {
        if self.neighbours.is_valid_for(&self.particles.position) {
            return Ok(0);
        }
        self.rebuild_neighbours()?;
        Ok(1)
    }

    /// Neighbours phase, at r^n: the list stays valid until the particles' displacements since it was
    /// built spread by more than the skin. Every `numerics.reorder_every` steps the particles are reordered by cell.
    /// Returns the rebuilds the skin asked for.
    fn find_neighbours(&mut self) -> Result<usize, SimulationError> {
        let every = self.parameters.numerics.reorder_every;
        if every > 0 && self.step.is_multiple_of(every as u64) {
            // The cell order must depend on the current positions only (not on when the list was last
            // built), so that a run resumed from a checkpoint reorders exactly as the original did.
            let (step, time) = (self.step, self.time);
            let order = self
                .neighbours
                .sort_by_cell(&self.particles.position)
                .map_err(|source| SimulationError::Neighbours { step, time, source })?;
            let w = &mut self.workspace;
            w.order.clear();
            w.order.extend_from_slice(order);
            self.particles.permute(&w.order, &mut w.permute);
            // A multigrid hierarchy kept across steps was aggregated in the old numbering.
            self.pressure.invalidate_preconditioner();
            self.rebuild_neighbours()?;
            return Ok(0);
        }
        self.revalidate_neighbours()
    }

    /// Explicit forces phase (Eq. 9, Eq. 10 with a recirculation): `a = g + body force + nu lap u`, plus the
    /// recirculation's acceleration and the region forcing, at r^n, into the workspace.
    fn explicit_forces(&mut self) {
        let Self { particles: p, parameters: prm, workspace: w, neighbours, constants, .. } = self;
        let ops = Operators::new(&p.position, &p.kind, neighbours, constants);
        let boundary =
            Boundary { body: &p.body, normal: &p.normal, depth: &p.depth, models: &prm.wall_models };
        let acc = &mut w.acceleration;
        if prm.viscosity > 0.0 {
            if prm.corrected_laplacian {
                ops.velocity_gradient(&p.velocity, true, &mut w.velocity_gradient);
                ops.velocity_laplacian_corrected(
                    &p.velocity,
                    &boundary,
                    Some(&w.velocity_gradient),
                    &mut w.laplacian,
                );
            } else {
                ops.velocity_laplacian(&p.velocity, &boundary, &mut w.laplacian);
            }
            let (nu, g) = (prm.viscosity, prm.body_acceleration);
            acc.par_iter_mut().zip(w.laplacian.par_iter()).for_each(|(a, l)| *a = g + nu * *l);
        } else {
            acc.iter_mut().for_each(|a| *a = prm.body_acceleration);
        }
        if let Some(rec) = &mut self.recirculation {
            rec.add_explicit_acceleration(self.time, &p.position, &p.velocity, &p.kind, acc);
            // The law's state follows the same start-of-step velocities, after they were used.
            rec.integrate_law(self.time, prm.dt, &p.position, &p.velocity, &p.kind);
        }
        if let Some(f) = &self.forcing {
            f.add_acceleration(self.time, &p.position, &p.kind, acc);
        }
    }

    /// Prediction phase: `u* = u + dt a`, `r* = wrap(r + dt u*)` on the fluid; remembers r^n for the
    /// recirculation's crossing test.
    fn predict(&mut self) {
        let dt = self.parameters.dt;
        let p = &mut self.particles;
        self.workspace.old_positions.copy_from_slice(&p.position);
        let acc = &self.workspace.acceleration;
        move_fluid(&self.domain, &p.kind, &mut p.velocity, &mut p.position, |i, u| {
            *u += dt * acc[i];
            Some(dt * *u)
        });
    }

    /// Collision phase (optional [`mps_operators::CollisionModel`]) at r*: the velocity changes of close
    /// pairs, applied with their displacement `dt du`; the reaction on each tracked body is recorded.
    /// Returns the colliding pairs.
    fn collide(&mut self) -> usize {
        let Some(collision) = self.parameters.collision else { return 0 };
        let dt = self.parameters.dt;
        let mass = self.particle_mass();
        let (p, w) = (&mut self.particles, &mut self.workspace);
        let ops = Operators::new(&p.position, &p.kind, &self.neighbours, &self.constants);
        let collisions =
            collision.velocity_changes(&ops, &p.velocity, &mut w.delta_velocity, &mut w.nearest_boundary);
        for (k, &body) in self.tracked_bodies.iter().enumerate() {
            self.collision_forces[k] = if collisions > 0 {
                mass / dt * collision.boundary_impulse(&ops, &p.velocity, &w.delta_velocity, &p.body, body)
            } else {
                DVec2::ZERO
            };
        }
        if collisions > 0 {
            let du = &w.delta_velocity;
            move_fluid(&self.domain, &p.kind, &mut p.velocity, &mut p.position, |i, u| {
                (du[i] != DVec2::ZERO).then(|| {
                    *u += du[i];
                    dt * du[i]
                })
            });
        }
        collisions
    }

    /// Pressure phase at r*: assembly (number density, surface flags, divergence, Eq. 8) and solve, then
    /// the pressure gradient for the correction, all with one set of operators (the positions do not move
    /// in between). Charges assembly and solve to their timers.
    fn pressure(&mut self, timer: &mut PhaseTimer) -> Result<SolveReport, SimulationError> {
        let Self {
            particles: p, parameters: prm, workspace: w, neighbours, constants, timings, motions, ..
        } = self;
        let (step, time) = (self.step, self.time);
        let error = |source| SimulationError::Pressure { step, time, source };
        let ops = Operators::new(&p.position, &p.kind, neighbours, constants);
        let boundary =
            Boundary { body: &p.body, normal: &p.normal, depth: &p.depth, models: &prm.wall_models };
        assemble_pressure(&ops, &boundary, &mut self.pressure, &mut p.number_density, &p.velocity, w, prm)
            .map_err(error)?;
        timer.lap(&mut timings.assembly);
        let report = self.pressure.solve(&mut p.pressure, &w.dirichlet, &p.kind).map_err(error)?;
        if prm.pressure.clamp_negative {
            p.pressure.par_iter_mut().for_each(|v| *v = v.max(0.0));
        }
        timer.lap(&mut timings.solve);
        let ops = ops.with_dummy_pressure(prm.pressure.dummy_pressure);
        let wall_acceleration = motions.wall_acceleration(&p.body, &p.id);
        pressure_gradient(&ops, &mut p.pressure, wall_acceleration, w, prm);
        Ok(report)
    }

    /// Correction phase: `u^{n+1} = u* - dt grad P / rho`, `r^{n+1} = wrap(r* - dt^2 grad P / rho)`.
    fn correct(&mut self) {
        let (dt, rho) = (self.parameters.dt, self.parameters.density);
        let p = &mut self.particles;
        let grad = &self.workspace.gradient;
        move_fluid(&self.domain, &p.kind, &mut p.velocity, &mut p.position, |i, u| {
            let a = -grad[i] / rho;
            *u += dt * a;
            Some(dt * dt * a)
        });
    }

    /// Shifting phase (optional [`ShiftingModel`]) on the corrected state: fluid particles off the free
    /// surface move by `beta U_max dt s_i` (capped at `max_ratio l0`) and, with the velocity correction,
    /// carry their velocity along to first order. Returns the extra neighbour rebuilds it needed.
    fn shift(&mut self) -> Result<usize, SimulationError> {
        let Some(shift) = self.parameters.shifting else { return Ok(0) };
        let rebuilds = self.revalidate_neighbours()?;
        let u_max = self.max_fluid_speed().0;
        let (p, w) = (&mut self.particles, &mut self.workspace);
        let ops = Operators::new(&p.position, &p.kind, &self.neighbours, &self.constants);
        ops.shifting_direction(&mut w.shift);
        if shift.velocity_correction {
            let corrected = self.parameters.pressure.corrected_gradient;
            ops.velocity_gradient(&p.velocity, corrected, &mut w.velocity_gradient);
        }
        shift_fluid(self, shift, u_max);
        Ok(rebuilds)
    }

    /// Wall-guard phase: with a `CollisionModel` whose `penetration_limit` is set, fluid particles found
    /// deeper than the limit below a wall's surface ([`mps_operators::CollisionModel::wall_penetrations`])
    /// are put back; the velocity removed goes into the bodies' collision forces (it is part of the same
    /// safety net). Uses the nearest boundary neighbours the collision phase recorded, so it needs no
    /// neighbour walk of its own. Returns the particles it moved.
    fn guard_walls(&mut self) -> usize {
        let Some(collision) = self.parameters.collision.filter(|c| c.penetration_limit.is_some()) else {
            return 0;
        };
        let (p, w) = (&mut self.particles, &mut self.workspace);
        let ops = Operators::new(&p.position, &p.kind, &self.neighbours, &self.constants);
        let boundary = boundary_of(p, &self.parameters.wall_models);
        let pushes =
            collision.wall_penetrations(&ops, &boundary, &p.velocity, &w.nearest_boundary, &mut w.wall_push);
        if pushes == 0 {
            return 0;
        }
        let push = &w.wall_push;
        move_fluid(&self.domain, &p.kind, &mut p.velocity, &mut p.position, |i, u| {
            (push[i].position != DVec2::ZERO).then(|| {
                *u += push[i].velocity;
                push[i].position
            })
        });
        let mass = self.parameters.density * self.constants.spacing * self.constants.spacing;
        let dt = self.parameters.dt;
        for (k, &body) in self.tracked_bodies.iter().enumerate() {
            let taken = mps_core::deterministic_sum(push.len(), |i| {
                if push[i].body == body { push[i].velocity } else { DVec2::ZERO }
            });
            // The fluid gains `mass * du`; the body takes the reaction.
            self.collision_forces[k] -= mass / dt * taken;
        }
        pushes
    }

    /// Recirculation bookkeeping on the completed step (paper sections 3.2-3.3): the warm-up cap
    /// `u_x <= U`, or the transverse reset of particles that crossed x0 during the step.
    fn finish_recirculation(&mut self) {
        if let Some(rec) = &self.recirculation {
            let p = &mut self.particles;
            rec.finish_step(self.time, &self.workspace.old_positions, &p.position, &mut p.velocity, &p.kind);
        }
    }
}

/// The assembly half of the pressure phase: `n*` (Eq. 4), the free-surface flags, the divergence for the
/// mixed source, and the Poisson system (Eq. 8).
fn assemble_pressure(
    ops: &Operators<'_>,
    boundary: &Boundary<'_>,
    system: &mut PressureSystem,
    number_density: &mut [f64],
    velocity: &[DVec2],
    w: &mut Workspace,
    prm: &StepParameters,
) -> Result<(), PressureError> {
    let mixed = matches!(prm.pressure.source, SourceTerm::Mixed { .. });
    if mixed {
        ops.number_density_and_divergence(velocity, boundary, number_density, &mut w.divergence);
    } else {
        ops.number_density(number_density);
    }
    let n0 = ops.constants.number_density;
    free_surface_flags(ops.kinds, number_density, prm.free_surface_threshold, n0, &mut w.dirichlet);
    let inputs = PressureInputs {
        number_density,
        divergence: mixed.then_some(&w.divergence[..]),
        dirichlet: &w.dirichlet,
        density: prm.density,
        dt: prm.dt,
        source: prm.pressure.source,
        compressibility: prm.pressure.compressibility,
    };
    system.assemble(ops, &inputs)
}

/// The pressure gradient of the correction into the workspace: with `dummy_pressure` the dummies'
/// extrapolated pressure (with their walls' acceleration) is swapped into `pressure` first, and the
/// minimum-pressure form needs `P_hat`.
fn pressure_gradient(
    ops: &Operators<'_>,
    pressure: &mut Vec<f64>,
    wall_acceleration: impl Fn(usize) -> DVec2 + Sync,
    w: &mut Workspace,
    prm: &StepParameters,
) {
    if prm.pressure.dummy_pressure {
        let g = prm.body_acceleration;
        ops.dummy_pressure(pressure, prm.density, g, wall_acceleration, &mut w.dummy_pressure);
        std::mem::swap(pressure, &mut w.dummy_pressure);
    }
    let (form, corrected) = (prm.pressure.gradient, prm.pressure.corrected_gradient);
    if form == GradientForm::MinimumPressure {
        ops.minimum_pressure_and_gradient(pressure, corrected, &mut w.minimum, &mut w.gradient);
    } else {
        if form.uses_minimum() {
            ops.minimum_pressure(pressure, &mut w.minimum);
        }
        ops.pressure_gradient(pressure, &w.minimum, form, corrected, &mut w.gradient);
    }
}

/// The move of the shifting phase, from the direction and velocity gradient in the workspace.
fn shift_fluid(sim: &mut Simulation, shift: ShiftingModel, u_max: f64) {
    let scale = shift.coefficient * u_max * sim.parameters.dt;
    let cap = shift.max_ratio * sim.constants.spacing;
    let w = &sim.workspace;
    let (direction, gradient, surface) = (&w.shift, &w.velocity_gradient, &w.dirichlet);
    let p = &mut sim.particles;
    move_fluid(&sim.domain, &p.kind, &mut p.velocity, &mut p.position, |i, u| {
        if surface[i] {
            return None;
        }
        let dr = (scale * direction[i]).clamp_length_max(cap);
        if shift.velocity_correction {
            *u += gradient[i] * dr;
        }
        Some(dr)
    });
}
