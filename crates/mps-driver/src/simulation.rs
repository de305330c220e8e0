//! The semi-implicit MPS time step (paper section 2, Fig. 1): explicit viscosity and forces, prediction,
//! number density, implicit pressure, pressure-gradient correction.

use glam::{DMat2, DVec2};
use mps_conditioner::Recirculation;
use mps_core::{Domain, ParticleKind, Particles, PermuteScratch, ReferenceConstants};
use mps_neighbours::{NeighbourError, NeighbourList};
use mps_operators::{Boundary, CollisionModel, GradientForm, Operators, ShiftingModel, WallModel, WallPush};
use mps_pressure::{PressureError, PressureInputs, PressureSystem, SolveReport, SourceTerm};
use rayon::prelude::*;
use serde::Serialize;
use std::time::Instant;
use thiserror::Error;

use crate::scene::{AdaptiveStep, Numerics, PressureModel};

/// Why a run stopped before its end time.
#[derive(Debug, Error)]
pub enum SimulationError {
    /// The neighbour search failed (a particle left the domain, or a NaN position).
    #[error("step {step} (t = {time:.6} s): {source}")]
    Neighbours {
        /// Step.
        step: u64,
        /// Time.
        time: f64,
        /// Cause.
        source: NeighbourError,
    },
    /// The pressure solve failed.
    #[error("step {step} (t = {time:.6} s): {source}")]
    Pressure {
        /// Step.
        step: u64,
        /// Time.
        time: f64,
        /// Cause.
        source: PressureError,
    },
    /// The state is no longer physical: NaN, runaway velocity, or a collapsed pair.
    #[error("blow-up at step {step} (t = {time:.6} s): {reason}; particles involved: {particles}")]
    BlowUp {
        /// Step.
        step: u64,
        /// Time.
        time: f64,
        /// What was detected.
        reason: String,
        /// Ids and states of the particles involved.
        particles: String,
    },
}

/// Physical and numerical parameters of the time step, resolved from a scene.
#[derive(Clone, Debug)]
pub struct StepParameters {
    /// Time step (s).
    pub dt: f64,
    /// Density (kg/m^3).
    pub density: f64,
    /// Kinematic viscosity (m^2/s).
    pub viscosity: f64,
    /// Gravity plus any body acceleration on the fluid (m/s^2).
    pub body_acceleration: DVec2,
    /// Pressure model.
    pub pressure: PressureModel,
    /// Free-surface threshold (fraction of `n0`), if the scene has a free surface.
    pub free_surface_threshold: Option<f64>,
    /// Collision model, if enabled.
    pub collision: Option<CollisionModel>,
    /// Particle shifting after the correction, if any.
    pub shifting: Option<ShiftingModel>,
    /// First-order corrected velocity Laplacian (see `Operators::velocity_laplacian_corrected`).
    pub corrected_laplacian: bool,
    /// Wall model by body id (shared: the step reads it while the particles change).
    pub wall_models: std::sync::Arc<[WallModel]>,
    /// Housekeeping.
    pub numerics: Numerics,
}

/// Wall-clock seconds spent in each phase, accumulated over the run.
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct PhaseTimes {
    /// Neighbour-list rebuilds and reordering.
    pub neighbours: f64,
    /// Viscosity, forces, prediction, collisions.
    pub explicit: f64,
    /// Number density, surface flags, divergence and matrix assembly.
    pub assembly: f64,
    /// Pressure solve.
    pub solve: f64,
    /// Pressure gradient and correction.
    pub correction: f64,
    /// Blow-up checks.
    pub checks: f64,
}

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
    /// Extra neighbour rebuilds triggered by the skin.
    pub extra_rebuilds: usize,
}

/// A uniform acceleration on the fluid inside a box during a time window (the symmetry-breaking push of
/// the cylinder scenes).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RegionForcing {
    /// Lower corner of the box (m).
    pub min: DVec2,
    /// Upper corner of the box (m).
    pub max: DVec2,
    /// Acceleration (m/s^2).
    pub acceleration: DVec2,
    /// Window start (s).
    pub start: f64,
    /// Window end (s).
    pub end: f64,
}

/// A running simulation: particles, the neighbour list, the pressure system and every scratch buffer.
pub struct Simulation {
    /// Particle state.
    pub particles: Particles,
    /// Domain.
    pub domain: Domain,
    /// Lattice reference constants.
    pub constants: ReferenceConstants,
    /// Step parameters.
    pub parameters: StepParameters,
    /// Recirculation (flow conditioner and warm-up), for tunnel scenes.
    pub recirculation: Option<Recirculation>,
    /// Extra forcing in a region, if any.
    pub forcing: Option<RegionForcing>,
    /// Simulated time (s).
    pub time: f64,
    /// Steps taken.
    pub step: u64,
    /// Accumulated phase timings.
    pub timings: PhaseTimes,
    /// Bodies whose collision forces are recorded each step ([`Simulation::collision_forces`]).
    pub tracked_bodies: Vec<u32>,
    collision_forces: Vec<DVec2>,
    neighbours: NeighbourList,
    pressure: PressureSystem,
    scratch: Scratch,
}

#[derive(Default)]
struct Scratch {
    laplacian: Vec<DVec2>,
    acceleration: Vec<DVec2>,
    gradient: Vec<DVec2>,
    delta_velocity: Vec<DVec2>,
    old_positions: Vec<DVec2>,
    minimum: Vec<f64>,
    /// The pressure field with the dummies' extrapolated values, swapped with the particles' pressure.
    dummy_pressure: Vec<f64>,
    divergence: Vec<f64>,
    dirichlet: Vec<bool>,
    shift: Vec<DVec2>,
    wall_push: Vec<WallPush>,
    nearest_boundary: Vec<u32>,
    velocity_gradient: Vec<DMat2>,
    order: Vec<u32>,
    permute: PermuteScratch,
}

impl Simulation {
    /// A simulation of `particles` in `domain`.
    pub fn new(
        particles: Particles,
        domain: Domain,
        constants: ReferenceConstants,
        parameters: StepParameters,
        recirculation: Option<Recirculation>,
    ) -> Result<Self, SimulationError> {
        let skin = parameters.numerics.skin * constants.spacing;
        let neighbours = NeighbourList::new(domain, constants.max_radius(), skin)
            .map_err(|source| SimulationError::Neighbours { step: 0, time: 0.0, source })?;
        let n = particles.len();
        let pressure = PressureSystem::new(parameters.pressure.solver);
        let mut sim = Self {
            particles,
            domain,
            constants,
            parameters,
            recirculation,
            forcing: None,
            time: 0.0,
            step: 0,
            timings: PhaseTimes::default(),
            tracked_bodies: Vec::new(),
            collision_forces: Vec::new(),
            neighbours,
            pressure,
            scratch: Scratch::default(),
        };
        let s = &mut sim.scratch;
        s.laplacian.resize(n, DVec2::ZERO);
        s.acceleration.resize(n, DVec2::ZERO);
        s.gradient.resize(n, DVec2::ZERO);
        s.delta_velocity.resize(n, DVec2::ZERO);
        s.old_positions.resize(n, DVec2::ZERO);
        s.minimum.resize(n, 0.0);
        s.divergence.resize(n, 0.0);
        s.dirichlet.resize(n, false);
        if sim.parameters.pressure.dummy_pressure {
            s.dummy_pressure.resize(n, 0.0);
        }
        if sim.parameters.collision.is_some() {
            s.nearest_boundary.resize(n, 0);
        }
        if sim.parameters.collision.is_some_and(|c| c.penetration_limit.is_some()) {
            s.wall_push.resize(n, WallPush::default());
        }
        if sim.parameters.shifting.is_some() || sim.parameters.corrected_laplacian {
            s.shift.resize(n, DVec2::ZERO);
            s.velocity_gradient.resize(n, DMat2::ZERO);
        }
        // Initial number density (for outputs and the first diagnostics).
        sim.rebuild_neighbours()?;
        let ops =
            Operators::new(&sim.particles.position, &sim.particles.kind, &sim.neighbours, &sim.constants);
        ops.number_density(&mut sim.particles.number_density);
        Ok(sim)
    }

    /// Replaces the state with a checkpointed one (particles, time, step) and rebuilds what derives from it.
    pub fn restore(&mut self, particles: Particles, time: f64, step: u64) -> Result<(), SimulationError> {
        assert_eq!(particles.len(), self.particles.len(), "checkpoint particle count");
        self.particles = particles;
        self.time = time;
        self.step = step;
        self.rebuild_neighbours()
    }

    /// Records the collision force on these bodies from now on (see [`Simulation::collision_forces`]).
    pub fn track_bodies(&mut self, bodies: &[u32]) {
        self.tracked_bodies = bodies.to_vec();
        self.collision_forces = vec![DVec2::ZERO; bodies.len()];
    }

    /// The neighbour list of the last step.
    pub fn neighbours(&self) -> &NeighbourList {
        &self.neighbours
    }

    /// Operators over the current state.
    pub fn operators(&self) -> Operators<'_> {
        Operators::new(&self.particles.position, &self.particles.kind, &self.neighbours, &self.constants)
    }

    /// The force (N/m) the collision step of the last step exerted on each body of
    /// [`Simulation::tracked_bodies`], in that order (zero when nothing collided).
    pub fn collision_forces(&self) -> &[DVec2] {
        &self.collision_forces
    }

    /// Largest fluid speed of the current state (m/s) and the particle that has it (deterministic: ties go
    /// to the lower storage index).
    pub fn max_fluid_speed(&self) -> (f64, Option<usize>) {
        let p = &self.particles;
        let (i, speed) = (0..p.len())
            .into_par_iter()
            .filter(|&i| p.kind[i] == ParticleKind::Fluid)
            .map(|i| (i, p.velocity[i].length()))
            .reduce(|| (usize::MAX, 0.0), |a, b| if b.1 > a.1 || (b.1 == a.1 && b.0 < a.0) { b } else { a });
        (speed, (i != usize::MAX).then_some(i))
    }

    /// The adaptive time step for the current state (see [`AdaptiveStep`]): `min(dt_max, courant l0 /
    /// u_max, diffusion l0^2 / nu, remaining)`, or an error when it falls below `min_fraction dt_max`.
    pub fn adaptive_dt(
        &self,
        adaptive: AdaptiveStep,
        dt_max: f64,
        remaining: f64,
    ) -> Result<f64, SimulationError> {
        let l0 = self.constants.spacing;
        let (u_max, fastest) = self.max_fluid_speed();
        let mut dt = dt_max;
        if u_max > 0.0 {
            dt = dt.min(adaptive.courant * l0 / u_max);
        }
        if self.parameters.viscosity > 0.0 {
            dt = dt.min(adaptive.diffusion_number * l0 * l0 / self.parameters.viscosity);
        }
        let limit = adaptive.min_fraction * dt_max;
        if dt < limit {
            let p = &self.particles;
            return Err(SimulationError::BlowUp {
                step: self.step,
                time: self.time,
                reason: format!(
                    "the adaptive time step fell to {dt:.3e} s, below time.adaptive.min_fraction x dt = {limit:.3e} s \
                     (fluid speed {u_max:.4e} m/s)"
                ),
                particles: fastest.map_or(String::new(), |i| {
                    format!("id {} at ({:.4}, {:.4})", p.id[i], p.position[i].x, p.position[i].y)
                }),
            });
        }
        // Land on the end time instead of overshooting it (but never take a sliver of a step).
        if remaining > 0.0 && remaining < 1.5 * dt {
            dt = if remaining <= dt { remaining } else { 0.5 * remaining };
        }
        Ok(dt)
    }

    /// Vorticity of the current state on fluid particles (zero elsewhere) into `out` (resized), for output.
    pub fn vorticity_into(&self, out: &mut Vec<f64>) {
        out.resize(self.particles.len(), 0.0);
        self.operators().vorticity(&self.particles.velocity, &self.boundary(), out);
    }

    /// Boundary data over the current state.
    pub fn boundary(&self) -> Boundary<'_> {
        Boundary {
            body: &self.particles.body,
            normal: &self.particles.normal,
            depth: &self.particles.depth,
            models: &self.parameters.wall_models,
        }
    }

    /// Dirichlet (free-surface) flags of the last step.
    pub fn dirichlet(&self) -> &[bool] {
        &self.scratch.dirichlet
    }

    fn rebuild_neighbours(&mut self) -> Result<(), SimulationError> {
        let (step, time) = (self.step, self.time);
        self.neighbours.build(&self.particles.position).map_err(|source| SimulationError::Neighbours {
            step,
            time,
            source,
        })
    }

    /// Advances one time step.
    pub fn advance(&mut self) -> Result<StepReport, SimulationError> {
        let parameters = self.parameters.clone();
        let p = &parameters;
        let dt = p.dt;
        let mut report = StepReport::default();

        // Neighbours at r^n: the list built at the previous step's r* stays valid unless the correction
        // moved a particle by more than half the skin. Reordered by cell from time to time.
        let t0 = Instant::now();
        if !self.neighbours.is_valid_for(&self.particles.position) {
            self.rebuild_neighbours()?;
            report.extra_rebuilds += 1;
        }
        if p.numerics.reorder_every > 0 && self.step.is_multiple_of(p.numerics.reorder_every as u64) {
            // The cell order must depend on the current positions only (not on when the list was last
            // built), so that a run resumed from a checkpoint reorders exactly as the original did.
            self.rebuild_neighbours()?;
            self.scratch.order.clear();
            self.scratch.order.extend_from_slice(self.neighbours.cell_order());
            self.particles.permute(&self.scratch.order, &mut self.scratch.permute);
            self.rebuild_neighbours()?;
        }
        let t1 = Instant::now();
        self.timings.neighbours += (t1 - t0).as_secs_f64();

        // Explicit part: viscosity, gravity and body force, recirculation; prediction u*, r*.
        self.scratch.old_positions.copy_from_slice(&self.particles.position);
        {
            let ops = Operators::new(
                &self.particles.position,
                &self.particles.kind,
                &self.neighbours,
                &self.constants,
            );
            let boundary = Boundary {
                body: &self.particles.body,
                normal: &self.particles.normal,
                depth: &self.particles.depth,
                models: &p.wall_models,
            };
            let acc = &mut self.scratch.acceleration;
            if p.viscosity > 0.0 {
                if p.corrected_laplacian {
                    ops.velocity_gradient(
                        &self.particles.velocity,
                        true,
                        &mut self.scratch.velocity_gradient,
                    );
                    ops.velocity_laplacian_corrected(
                        &self.particles.velocity,
                        &boundary,
                        Some(&self.scratch.velocity_gradient),
                        &mut self.scratch.laplacian,
                    );
                } else {
                    ops.velocity_laplacian(&self.particles.velocity, &boundary, &mut self.scratch.laplacian);
                }
                let nu = p.viscosity;
                let g = p.body_acceleration;
                acc.par_iter_mut().zip(self.scratch.laplacian.par_iter()).for_each(|(a, l)| *a = g + nu * *l);
            } else {
                acc.iter_mut().for_each(|a| *a = p.body_acceleration);
            }
            if let Some(rec) = &self.recirculation {
                rec.add_explicit_acceleration(
                    self.time,
                    &self.particles.position,
                    &self.particles.velocity,
                    &self.particles.kind,
                    acc,
                );
            }
            if let Some(f) = self.forcing.filter(|f| self.time >= f.start && self.time < f.end) {
                let x = &self.particles.position;
                let kinds = &self.particles.kind;
                acc.par_iter_mut().enumerate().for_each(|(i, a)| {
                    let p = x[i];
                    if kinds[i] == ParticleKind::Fluid && p.cmpge(f.min).all() && p.cmplt(f.max).all() {
                        *a += f.acceleration;
                    }
                });
            }
        }
        let domain = self.domain;
        {
            let kinds = &self.particles.kind;
            let acc = &self.scratch.acceleration;
            self.particles
                .velocity
                .par_iter_mut()
                .zip(self.particles.position.par_iter_mut())
                .enumerate()
                .for_each(|(i, (u, x))| {
                    if kinds[i] == ParticleKind::Fluid {
                        *u += dt * acc[i];
                        *x = domain.wrap(*x + dt * *u);
                    }
                });
        }
        // The one regular rebuild of the step: at r*, where number density, pressure and gradient are
        // evaluated (and, after the small correction move, the next step's viscosity).
        let tn = Instant::now();
        self.rebuild_neighbours()?;
        let rebuild_seconds = tn.elapsed().as_secs_f64();
        self.timings.neighbours += rebuild_seconds;
        if let Some(collision) = p.collision {
            let ops = Operators::new(
                &self.particles.position,
                &self.particles.kind,
                &self.neighbours,
                &self.constants,
            );
            report.collisions = collision.velocity_changes(
                &ops,
                &self.particles.velocity,
                &mut self.scratch.delta_velocity,
                &mut self.scratch.nearest_boundary,
            );
            let mass = self.particle_mass();
            for (k, &body) in self.tracked_bodies.iter().enumerate() {
                self.collision_forces[k] = if report.collisions > 0 {
                    mass / dt
                        * collision.boundary_impulse(
                            &ops,
                            &self.particles.velocity,
                            &self.scratch.delta_velocity,
                            &self.particles.body,
                            body,
                        )
                } else {
                    DVec2::ZERO
                };
            }
            if report.collisions > 0 {
                let du = &self.scratch.delta_velocity;
                self.particles
                    .velocity
                    .par_iter_mut()
                    .zip(self.particles.position.par_iter_mut())
                    .enumerate()
                    .for_each(|(i, (u, x))| {
                        if du[i] != DVec2::ZERO {
                            *u += du[i];
                            *x = domain.wrap(*x + dt * du[i]);
                        }
                    });
            }
        }
        if !self.neighbours.is_valid_for(&self.particles.position) {
            self.rebuild_neighbours()?;
            report.extra_rebuilds += 1;
        }
        let t2 = Instant::now();
        self.timings.explicit += (t2 - t1).as_secs_f64() - rebuild_seconds;

        // Implicit part: number density at r*, Poisson equation, solve.
        {
            let ops = Operators::new(
                &self.particles.position,
                &self.particles.kind,
                &self.neighbours,
                &self.constants,
            );
            ops.number_density(&mut self.particles.number_density);
            let n0 = self.constants.number_density;
            match p.free_surface_threshold {
                Some(beta) => {
                    let kinds = &self.particles.kind;
                    let n = &self.particles.number_density;
                    self.scratch
                        .dirichlet
                        .par_iter_mut()
                        .enumerate()
                        .for_each(|(i, d)| *d = kinds[i].has_pressure() && n[i] < beta * n0);
                }
                None => self.scratch.dirichlet.iter_mut().for_each(|d| *d = false),
            }
            let mixed = matches!(p.pressure.source, SourceTerm::Mixed { .. });
            if mixed {
                ops.divergence(&self.particles.velocity, &mut self.scratch.divergence);
            }
            let inputs = PressureInputs {
                number_density: &self.particles.number_density,
                divergence: mixed.then_some(&self.scratch.divergence[..]),
                dirichlet: &self.scratch.dirichlet,
                density: p.density,
                dt,
                source: p.pressure.source,
                compressibility: p.pressure.compressibility,
            };
            let (step, time) = (self.step, self.time);
            self.pressure.assemble(&ops, &inputs).map_err(|source| SimulationError::Pressure {
                step,
                time,
                source,
            })?;
        }
        let t3 = Instant::now();
        self.timings.assembly += (t3 - t2).as_secs_f64();
        let (step, time) = (self.step, self.time);
        report.solve = self
            .pressure
            .solve(&mut self.particles.pressure, &self.scratch.dirichlet, &self.particles.kind)
            .map_err(|source| SimulationError::Pressure { step, time, source })?;
        if p.pressure.clamp_negative {
            self.particles.pressure.par_iter_mut().for_each(|v| *v = v.max(0.0));
        }
        let t4 = Instant::now();
        self.timings.solve += (t4 - t3).as_secs_f64();

        // Correction: u^{n+1} = u* - dt grad P / rho, r^{n+1} = r* - dt^2 grad P / rho.
        {
            let ops = Operators::new(
                &self.particles.position,
                &self.particles.kind,
                &self.neighbours,
                &self.constants,
            )
            .with_dummy_pressure(p.pressure.dummy_pressure);
            if p.pressure.dummy_pressure {
                ops.dummy_pressure(
                    &self.particles.pressure,
                    p.density,
                    p.body_acceleration,
                    &mut self.scratch.dummy_pressure,
                );
                std::mem::swap(&mut self.particles.pressure, &mut self.scratch.dummy_pressure);
            }
            let form = p.pressure.gradient;
            if form == GradientForm::MinimumPressure {
                ops.minimum_pressure(&self.particles.pressure, &mut self.scratch.minimum);
            }
            ops.pressure_gradient(
                &self.particles.pressure,
                &self.scratch.minimum,
                form,
                p.pressure.corrected_gradient,
                &mut self.scratch.gradient,
            );
        }
        {
            let kinds = &self.particles.kind;
            let grad = &self.scratch.gradient;
            let rho = p.density;
            self.particles
                .velocity
                .par_iter_mut()
                .zip(self.particles.position.par_iter_mut())
                .enumerate()
                .for_each(|(i, (u, x))| {
                    if kinds[i] == ParticleKind::Fluid {
                        let a = -grad[i] / rho;
                        *u += dt * a;
                        *x = domain.wrap(*x + dt * dt * a);
                    }
                });
        }
        if let Some(shift) = p.shifting {
            report.extra_rebuilds += self.shift_particles(shift)?;
        }
        if let Some(collision) = p.collision.filter(|c| c.penetration_limit.is_some()) {
            report.wall_pushes = self.guard_walls(collision);
        }
        // Recirculation bookkeeping on the completed step (paper sections 3.2-3.3): the warm-up cap
        // u_x <= U, or the transverse reset of particles that crossed x0 during the step.
        if let Some(rec) = &self.recirculation {
            rec.finish_step(
                self.time,
                &self.scratch.old_positions,
                &self.particles.position,
                &mut self.particles.velocity,
                &self.particles.kind,
            );
        }
        let t5 = Instant::now();
        self.timings.correction += (t5 - t4).as_secs_f64();

        self.time += dt;
        self.step += 1;
        report.max_speed = self.check_state()?;
        self.timings.checks += t5.elapsed().as_secs_f64();
        Ok(report)
    }

    /// The wall-penetration guard ([`CollisionModel::wall_penetrations`]) on the corrected state; the
    /// velocity it removes goes into the bodies' collision forces (it is part of the same safety net).
    /// Uses the nearest boundary neighbours the step's collision pass recorded, so it needs no neighbour
    /// walk of its own. Returns the particles it moved.
    fn guard_walls(&mut self, collision: CollisionModel) -> usize {
        let p = &mut self.particles;
        let pushes = {
            let ops = Operators::new(&p.position, &p.kind, &self.neighbours, &self.constants);
            let boundary = Boundary {
                body: &p.body,
                normal: &p.normal,
                depth: &p.depth,
                models: &self.parameters.wall_models,
            };
            collision.wall_penetrations(
                &ops,
                &boundary,
                &p.velocity,
                &self.scratch.nearest_boundary,
                &mut self.scratch.wall_push,
            )
        };
        if pushes == 0 {
            return 0;
        }
        let push = &self.scratch.wall_push;
        let domain = self.domain;
        p.position.par_iter_mut().zip(p.velocity.par_iter_mut()).enumerate().for_each(|(i, (x, u))| {
            if push[i].position != DVec2::ZERO {
                *x = domain.wrap(*x + push[i].position);
                *u += push[i].velocity;
            }
        });
        let mass = self.particle_mass();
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

    /// Particle shifting with the velocity correction ([`ShiftingModel`]) on the corrected state. Returns
    /// the number of extra neighbour rebuilds it needed.
    fn shift_particles(&mut self, shift: ShiftingModel) -> Result<usize, SimulationError> {
        let mut rebuilds = 0;
        if !self.neighbours.is_valid_for(&self.particles.position) {
            self.rebuild_neighbours()?;
            rebuilds += 1;
        }
        let u_max = self.max_fluid_speed().0;
        let p = &mut self.particles;
        let ops = Operators::new(&p.position, &p.kind, &self.neighbours, &self.constants);
        ops.shifting_direction(&mut self.scratch.shift);
        if shift.velocity_correction {
            let corrected = self.parameters.pressure.corrected_gradient;
            ops.velocity_gradient(&p.velocity, corrected, &mut self.scratch.velocity_gradient);
        }
        let kinds = &p.kind;
        let scale = shift.coefficient * u_max * self.parameters.dt;
        let cap = shift.max_ratio * self.constants.spacing;
        let (direction, gradient, surface) =
            (&self.scratch.shift, &self.scratch.velocity_gradient, &self.scratch.dirichlet);
        let domain = self.domain;
        let correct = shift.velocity_correction;
        p.position.par_iter_mut().zip(p.velocity.par_iter_mut()).enumerate().for_each(|(i, (x, u))| {
            if kinds[i] != ParticleKind::Fluid || surface[i] {
                return;
            }
            let dr = (scale * direction[i]).clamp_length_max(cap);
            *x = domain.wrap(*x + dr);
            if correct {
                *u += gradient[i] * dr;
            }
        });
        Ok(rebuilds)
    }

    /// Blow-up checks after a step: non-finite state, runaway velocity, collapsed pairs. Returns the
    /// largest fluid speed.
    fn check_state(&self) -> Result<f64, SimulationError> {
        let p = &self.particles;
        let describe = |i: usize| {
            format!(
                "id {} at ({:.4}, {:.4}) u = ({:.4e}, {:.4e}) P = {:.4e}",
                p.id[i], p.position[i].x, p.position[i].y, p.velocity[i].x, p.velocity[i].y, p.pressure[i]
            )
        };
        let blow_up = |reason: String, ids: Vec<usize>| SimulationError::BlowUp {
            step: self.step,
            time: self.time,
            reason,
            particles: ids.into_iter().take(5).map(describe).collect::<Vec<_>>().join("; "),
        };
        let bad: Vec<usize> = (0..p.len())
            .into_par_iter()
            .filter(|&i| {
                !(p.position[i].is_finite() && p.velocity[i].is_finite() && p.pressure[i].is_finite())
            })
            .collect();
        if !bad.is_empty() {
            return Err(blow_up(format!("{} particles with NaN or infinite state", bad.len()), bad));
        }
        let (max_speed, fastest) = self.max_fluid_speed();
        let courant = max_speed * self.parameters.dt / self.constants.spacing;
        if courant > self.parameters.numerics.blow_up_courant {
            return Err(blow_up(
                format!(
                    "runaway velocity {max_speed:.4e} m/s (Courant {courant:.3} > limit {})",
                    self.parameters.numerics.blow_up_courant
                ),
                fastest.into_iter().collect(),
            ));
        }
        let limit = self.parameters.numerics.collapse_distance * self.constants.spacing;
        if let Some((i, j)) = (0..p.len())
            .into_par_iter()
            .filter(|&i| p.kind[i] == ParticleKind::Fluid)
            .find_map_first(|i| self.neighbours.neighbours(i, &p.position, limit).next().map(|nb| (i, nb.j)))
        {
            return Err(blow_up(
                format!("collapsed pair closer than {} l0", self.parameters.numerics.collapse_distance),
                vec![i, j],
            ));
        }
        Ok(max_speed)
    }

    /// Mass of one particle per unit span (kg/m), `rho l0^2`.
    pub fn particle_mass(&self) -> f64 {
        self.parameters.density * self.constants.spacing * self.constants.spacing
    }

    /// Kinetic energy of the fluid per unit span (J/m), `sum 1/2 rho l0^2 |u|^2`.
    pub fn kinetic_energy(&self) -> f64 {
        let p = &self.particles;
        let m = self.particle_mass();
        mps_core::deterministic_sum(p.len(), |i| {
            if p.kind[i] == ParticleKind::Fluid { 0.5 * m * p.velocity[i].length_squared() } else { 0.0 }
        })
    }

    /// Mean number density of the fluid relative to `n0`.
    pub fn mean_density_ratio(&self) -> f64 {
        let p = &self.particles;
        let fluid = p.count(ParticleKind::Fluid).max(1) as f64;
        mps_core::deterministic_sum(p.len(), |i| {
            if p.kind[i] == ParticleKind::Fluid { p.number_density[i] } else { 0.0 }
        }) / fluid
            / self.constants.number_density
    }
}
