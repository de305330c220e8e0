//! The reaction phases of the step: the force each tracked body takes from the fluid's pair terms
//! ([`Simulation::reaction_forces`]), evaluated on exactly the pairs, states and forms the step applies,
//! and the total pressure and viscous force on the fluid ([`Simulation::fluid_forces`]). They read the
//! step's state and write only these diagnostics: the motion does not depend on them.

use glam::DVec2;
use mps_operators::Operators;

use crate::Simulation;
use crate::simulation::boundary_of;

impl Simulation {
    /// After the explicit forces, at `r^n` with `u^n`: the viscous reactions and the fluid's total viscous
    /// force `m nu sum lap u`. Nothing without tracked bodies.
    pub(crate) fn viscous_reactions(&mut self) {
        if self.tracked_bodies.is_empty() {
            return;
        }
        let Self { particles: p, parameters: prm, workspace: w, neighbours, constants, .. } = self;
        let ops = w.with_near_bodies(Operators::new(&p.position, &p.kind, neighbours, constants));
        let boundary = boundary_of(p, &prm.wall_models);
        let gradient = prm.corrected_laplacian.then_some(&w.velocity_gradient[..]);
        let viscous = if prm.viscosity > 0.0 {
            ops.viscous_reaction(
                &self.tracked_bodies,
                &p.velocity,
                &boundary,
                gradient,
                prm.density,
                prm.viscosity,
            )
        } else {
            Default::default()
        };
        for (k, f) in self.reaction_forces.iter_mut().enumerate() {
            f.viscous = viscous.0[k];
        }
        let m = prm.density * constants.spacing * constants.spacing;
        self.fluid_forces.viscous = if prm.viscosity > 0.0 {
            let (lap, kind) = (&w.laplacian, &p.kind);
            m * prm.viscosity
                * mps_core::deterministic_sum(lap.len(), |i| {
                    if kind[i] == mps_core::ParticleKind::Fluid { lap[i] } else { DVec2::ZERO }
                })
        } else {
            DVec2::ZERO
        };
    }

    /// After the pressure phase, at `r*` with the solved pressure (the dummies' extrapolated values in it
    /// with `pressure.dummy_pressure`) and `P_hat`: the pressure reactions and the fluid's total pressure
    /// force. Nothing without tracked bodies.
    pub(crate) fn pressure_reactions(&mut self) {
        if self.tracked_bodies.is_empty() {
            return;
        }
        let Self { particles: p, parameters: prm, workspace: w, neighbours, constants, .. } = self;
        let ops = w
            .with_near_bodies(Operators::new(&p.position, &p.kind, neighbours, constants))
            .with_dummy_pressure(prm.pressure.dummy_pressure);
        let form = prm.pressure.gradient;
        let corrected = prm.pressure.corrected_gradient;
        let pressure =
            ops.pressure_reaction(&self.tracked_bodies, &p.body, &p.pressure, &w.minimum, form, corrected);
        for (k, f) in self.reaction_forces.iter_mut().enumerate() {
            f.pressure = pressure.0[k];
        }
        self.fluid_forces.pressure = ops.fluid_pressure_force(&w.gradient);
    }
}
