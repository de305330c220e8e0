//! The simulation state: particles, domain, parameters, the neighbour list, the pressure system and the
//! workspace, with the diagnostics read off them. The step itself is in `step.rs`.

use glam::DVec2;
use mps_conditioner::{ConditionerState, Recirculation, RegionForcing};
use mps_core::{Domain, NO_BODY, ParticleKind, Particles, ReferenceConstants};
use mps_neighbours::NeighbourList;
use mps_operators::{BodyForce, Boundary, MAX_REACTION_BODIES, Operators, WallModel};
use mps_pressure::PressureSystem;
use rayon::prelude::*;

use crate::{AdaptiveStep, PhaseTimes, SimulationError, StepParameters, Workspace};

/// A running simulation: particles, the neighbour list, the pressure system and every scratch buffer.
pub struct Simulation {
    /// Particle state.
    pub particles: Particles,
    /// Simulated time (s).
    pub time: f64,
    /// Steps taken.
    pub step: u64,
    pub(crate) domain: Domain,
    pub(crate) constants: ReferenceConstants,
    pub(crate) parameters: StepParameters,
    pub(crate) recirculation: Option<Recirculation>,
    pub(crate) forcing: Option<RegionForcing>,
    pub(crate) timings: PhaseTimes,
    pub(crate) tracked_bodies: Vec<u32>,
    pub(crate) collision_forces: Vec<DVec2>,
    pub(crate) reaction_forces: Vec<BodyForce>,
    pub(crate) fluid_forces: BodyForce,
    pub(crate) neighbours: NeighbourList,
    pub(crate) pressure: PressureSystem,
    pub(crate) workspace: Workspace,
    pub(crate) motions: crate::motion::Motions,
}

/// Boundary data of `particles` with these wall models (a free function so that a phase can borrow the
/// particles' fields apart).
pub(crate) fn boundary_of<'a>(particles: &'a Particles, models: &'a [WallModel]) -> Boundary<'a> {
    Boundary { body: &particles.body, normal: &particles.normal, depth: &particles.depth, models }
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
        // Short rows for the number-density and gradient radius (2.1 l0 by default), whose walks (number
        // density, gradient, minimum pressure, collisions, checks) outnumber the Laplacian's.
        let neighbours = NeighbourList::new(domain, constants.max_radius(), skin)
            .map_err(|source| SimulationError::Neighbours { step: 0, time: 0.0, source })?
            .with_inner_radius(constants.number_density_radius.max(constants.gradient_radius));
        let mut workspace = Workspace::new(particles.len(), &parameters);
        // The body sums' mask exists only where there are bodies to sum over.
        let body_particles = particles
            .kind
            .iter()
            .zip(&particles.body)
            .any(|(&k, &b)| k != ParticleKind::Fluid && b != NO_BODY);
        if body_particles {
            workspace.near_bodies.resize(particles.len(), false);
        }
        let pressure = PressureSystem::new(parameters.pressure.solver);
        let mut sim = Self {
            particles,
            time: 0.0,
            step: 0,
            domain,
            constants,
            parameters,
            recirculation,
            forcing: None,
            timings: PhaseTimes::default(),
            tracked_bodies: Vec::new(),
            collision_forces: Vec::new(),
            reaction_forces: Vec::new(),
            fluid_forces: BodyForce::default(),
            neighbours,
            pressure,
            workspace,
            motions: Default::default(),
        };
        // Initial number density (for outputs and the first diagnostics).
        sim.rebuild_neighbours()?;
        let p = &mut sim.particles;
        Operators::new(&p.position, &p.kind, &sim.neighbours, &sim.constants)
            .number_density(&mut p.number_density);
        Ok(sim)
    }

    /// Replaces the state with a checkpointed one (particles, time, step) and rebuilds what derives from it.
    /// A checkpoint with another particle count is refused ([`SimulationError::ParticleCount`]) and the
    /// state is left as it was.
    pub fn restore(&mut self, particles: Particles, time: f64, step: u64) -> Result<(), SimulationError> {
        if particles.len() != self.particles.len() {
            return Err(SimulationError::ParticleCount {
                checkpoint: particles.len(),
                scene: self.particles.len(),
            });
        }
        self.particles = particles;
        self.time = time;
        self.step = step;
        self.refresh_poses();
        self.rebuild_neighbours()
    }

    /// The domain.
    pub fn domain(&self) -> &Domain {
        &self.domain
    }

    /// The lattice reference constants.
    pub fn constants(&self) -> &ReferenceConstants {
        &self.constants
    }

    /// The step parameters.
    pub fn parameters(&self) -> &StepParameters {
        &self.parameters
    }

    /// Sets the time step of the next steps (s), for adaptive stepping.
    pub fn set_dt(&mut self, dt: f64) {
        self.parameters.dt = dt;
    }

    /// Sets the pressure solver's settings of the next steps (for benchmarks that compare solver options
    /// on the same flow).
    pub fn set_solver_settings(&mut self, settings: mps_pressure::SolverSettings) {
        self.parameters.pressure.solver = settings;
        self.pressure.set_settings(settings);
    }

    /// The recirculation (flow conditioner and warm-up), for tunnel scenes.
    pub fn recirculation(&self) -> Option<&Recirculation> {
        self.recirculation.as_ref()
    }

    /// The state of the conditioner's law (for a checkpoint), `None` without a recirculation.
    pub fn conditioner_state(&self) -> Option<ConditionerState> {
        self.recirculation.as_ref().map(Recirculation::state)
    }

    /// Restores the state of the conditioner's law from a checkpoint (nothing without a recirculation).
    pub fn restore_conditioner_state(&mut self, state: ConditionerState) {
        if let Some(r) = self.recirculation.as_mut() {
            r.restore_state(state);
        }
    }

    /// The multigrid hierarchy the next pressure solve would adapt rather than rebuild, for a checkpoint
    /// (`None` with the default solver settings, which rebuild it every step).
    pub fn preconditioner_state(&self) -> Option<mps_pressure::PreconditionerState> {
        self.pressure.preconditioner_state()
    }

    /// Installs a checkpoint's multigrid hierarchy, so that a resumed run's solves are the unbroken run's
    /// to the bit; refuses a damaged one.
    pub fn restore_preconditioner_state(
        &mut self,
        state: mps_pressure::PreconditionerState,
    ) -> Result<(), mps_pressure::PressureError> {
        self.pressure.restore_preconditioner_state(state)
    }

    /// The region forcing, if any.
    pub fn forcing(&self) -> Option<&RegionForcing> {
        self.forcing.as_ref()
    }

    /// Adds (or removes) the forcing in a region from the next step on.
    pub fn set_forcing(&mut self, forcing: Option<RegionForcing>) {
        self.forcing = forcing;
    }

    /// Phase timings accumulated since the start (or the last [`Simulation::reset_timings`]).
    pub fn timings(&self) -> PhaseTimes {
        self.timings
    }

    /// Sets the phase timings back to zero, and the pressure solve's parts
    /// ([`PressureSystem::solve_times`]).
    pub fn reset_timings(&mut self) {
        self.timings = PhaseTimes::default();
        self.pressure.reset_solve_times();
    }

    /// Records the collision force ([`Simulation::collision_forces`]) and the reaction of the pair terms
    /// ([`Simulation::reaction_forces`]) on these bodies from now on. At most [`MAX_REACTION_BODIES`]:
    /// more is refused ([`SimulationError::TooManyTrackedBodies`]) and the tracking is left as it was.
    pub fn track_bodies(&mut self, bodies: &[u32]) -> Result<(), SimulationError> {
        if bodies.len() > MAX_REACTION_BODIES {
            return Err(SimulationError::TooManyTrackedBodies {
                requested: bodies.len(),
                limit: MAX_REACTION_BODIES,
            });
        }
        self.tracked_bodies = bodies.to_vec();
        self.collision_forces = vec![DVec2::ZERO; bodies.len()];
        self.reaction_forces = vec![BodyForce::default(); bodies.len()];
        Ok(())
    }

    /// The force (N/m) on each body of [`Simulation::tracked_bodies`] (in that order) that the fluid lost to
    /// it in the last step: the exact reaction of the pressure-gradient pair terms (at `r*`, with the
    /// step's gradient form, dummy pressure and `P_hat`) and of the viscous pair terms (at `r^n`) between
    /// the fluid and the body's wall and dummy particles. The collision part is
    /// [`Simulation::collision_forces`].
    pub fn reaction_forces(&self) -> &[BodyForce] {
        &self.reaction_forces
    }

    /// Total pressure-gradient and viscous force on the fluid in the last step (N/m), measured only while
    /// bodies are tracked. Plus the reactions on every body, it is the net force of the fluid-fluid pair
    /// terms, which the minimum-pressure gradient does not conserve.
    pub fn fluid_forces(&self) -> BodyForce {
        self.fluid_forces
    }

    /// Total momentum of the fluid per unit span (kg m/s per m), `sum rho l0^2 u_i`.
    pub fn fluid_momentum(&self) -> DVec2 {
        let p = &self.particles;
        let m = self.particle_mass();
        mps_core::deterministic_sum(p.len(), |i| {
            if p.kind[i] == ParticleKind::Fluid { m * p.velocity[i] } else { DVec2::ZERO }
        })
    }

    /// Bodies whose collision forces are recorded each step.
    pub fn tracked_bodies(&self) -> &[u32] {
        &self.tracked_bodies
    }

    /// The force (N/m) the collision step of the last step exerted on each body of
    /// [`Simulation::tracked_bodies`], in that order (zero when nothing collided).
    pub fn collision_forces(&self) -> &[DVec2] {
        &self.collision_forces
    }

    /// The neighbour list of the last step.
    pub fn neighbours(&self) -> &NeighbourList {
        &self.neighbours
    }

    /// The pressure system of the last step (its matrix and product, for the benches' SpMV floor).
    pub fn pressure_system(&self) -> &PressureSystem {
        &self.pressure
    }

    /// The pressure system of the last step, to solve it again (benchmarks comparing solver settings on one
    /// system). A solve changes nothing the next step reads except a multigrid hierarchy kept across
    /// steps (`rebuild_every` above 1), which it ages by one solve.
    pub fn pressure_system_mut(&mut self) -> &mut PressureSystem {
        &mut self.pressure
    }

    /// Operators over the current state.
    pub fn operators(&self) -> Operators<'_> {
        let ops =
            Operators::new(&self.particles.position, &self.particles.kind, &self.neighbours, &self.constants);
        self.workspace.with_near_bodies(ops)
    }

    /// Boundary data over the current state.
    pub fn boundary(&self) -> Boundary<'_> {
        boundary_of(&self.particles, &self.parameters.wall_models)
    }

    /// Dirichlet (free-surface) flags of the last step.
    pub fn dirichlet(&self) -> &[bool] {
        &self.workspace.dirichlet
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

    /// Pressure at `point` of the current state ([`mps_operators::probe_pressure`] within the gradient
    /// radius).
    pub fn probe_pressure(&self, point: DVec2) -> f64 {
        let p = &self.particles;
        mps_operators::probe_pressure(
            &p.position,
            &p.kind,
            &p.pressure,
            &self.domain,
            self.constants.gradient_radius,
            point,
        )
    }

    /// Streamwise force per unit span the recirculation applies to the fluid at the current state (N/m):
    /// the conditioner's, or the warm-up's uniform acceleration while warming up; zero without a
    /// recirculation ([`Recirculation::conditioner_force`]).
    pub fn conditioner_force(&self) -> f64 {
        let p = &self.particles;
        self.recirculation.as_ref().map_or(0.0, |r| {
            r.conditioner_force(self.time, &p.position, &p.velocity, &p.kind, self.particle_mass())
        })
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
