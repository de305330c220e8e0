//! Wall shear stress of the plane-channel setups, measured as the exact reaction of the step's pair terms
//! on each plate (`Simulation::reaction_forces`) per unit length, against an analytic value.

use mps_geometry::ids;
use mps_solver::Simulation;
use serde::{Deserialize, Serialize};

/// The bodies a channel run tracks, in slot order.
pub(crate) const CHANNEL_TRACKED: [u32; 2] = [ids::BOTTOM_WALL, ids::TOP_WALL];

/// Wall shear stresses at one time, in the +x direction (the force per unit length the fluid exerts on
/// each plate; a plate that moves faster than the fluid next to it feels a negative one).
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
pub struct WallShearSample {
    /// Time of the state the step's viscous terms used (s).
    pub time: f64,
    /// Measured on the bottom plate (Pa).
    pub bottom: f64,
    /// Measured on the top plate (Pa).
    pub top: f64,
    /// The viscous pair terms' part of `bottom` (Pa); the rest is the pressure pairs' (absent in
    /// checkpoints from before it was recorded).
    #[serde(default)]
    pub bottom_viscous: f64,
    /// The viscous pair terms' part of `top` (Pa).
    #[serde(default)]
    pub top_viscous: f64,
    /// Analytic, bottom plate (Pa), for the nominal channel (no-slip planes on the wall surfaces).
    pub bottom_exact: f64,
    /// Analytic, top plate (Pa).
    pub top_exact: f64,
    /// The larger of the two plates' errors, relative to the larger exact magnitude of the two (the shear
    /// scale of the channel at that time: the fixed plate of a Couette flow starts from zero shear).
    pub error: f64,
}

impl WallShearSample {
    /// The sample of the step just taken: the reactions on [`CHANNEL_TRACKED`] over the channel `length`,
    /// against `exact(t)` = (bottom, top) at the time of the step's start, where its viscous terms were
    /// evaluated.
    pub(crate) fn measure(sim: &Simulation, length: f64, exact: impl Fn(f64) -> (f64, f64)) -> Self {
        let r = sim.reaction_forces();
        // Per unit length, in +x: the whole reaction and its viscous pairs' part.
        let force = |k: usize| r.get(k).map_or(0.0, |f| f.total().x) / length;
        let viscous = |k: usize| r.get(k).map_or(0.0, |f| f.viscous.x) / length;
        let time = sim.time - sim.parameters().dt;
        let (bottom_exact, top_exact) = exact(time);
        let (bottom, top) = (force(0), force(1));
        let scale = bottom_exact.abs().max(top_exact.abs()).max(1e-300);
        let error = (bottom - bottom_exact).abs().max((top - top_exact).abs()) / scale;
        let (bottom_viscous, top_viscous) = (viscous(0), viscous(1));
        Self { time, bottom, top, bottom_viscous, top_viscous, bottom_exact, top_exact, error }
    }
}
