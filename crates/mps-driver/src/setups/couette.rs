//! Start-up plane Couette flow: fluid at rest between two plates, the top one moving at `U` from the
//! start. The velocity profile and both plates' wall shear stress against the analytic series.

use glam::DVec2;
use mps_analysis::{couette_velocity, couette_wall_shear};
use mps_geometry::{ChannelSpec, channel, ids};
use mps_solver::Simulation;
use serde::{Deserialize, Serialize};

use super::wall_shear::WallShearSample;
use super::{Built, ErrorSample, geometry_error};
use crate::scene::{CouetteSetup, Scene, SceneError};

pub(super) fn build(scene: &Scene, s: &CouetteSetup) -> Result<Built, SceneError> {
    let mut geometry = channel(&ChannelSpec::new(s.length, s.width, scene.spacing))
        .map_err(|e| geometry_error("setup", e))?;
    // The plates are infinite and uniform in x (the lattice continues across the seam), so the moving one
    // needs only its velocity, not a displacement.
    geometry.set_body_velocity(ids::TOP_WALL, DVec2::new(s.wall_speed, 0.0));
    Ok(Built::plain(geometry, vec![s.wall_model; 2], s.wall_speed.abs()))
}

/// Profile errors and wall shear at the sample times.
#[derive(Serialize, Deserialize)]
pub struct CouetteObserver {
    /// Setup (sample times sorted).
    setup: CouetteSetup,
    /// Density (kg/m^3).
    density: f64,
    /// Kinematic viscosity (m^2/s).
    viscosity: f64,
    /// Profile errors at the sample times.
    errors: Vec<ErrorSample>,
    /// Wall shear at the sample times.
    shear: Vec<WallShearSample>,
    /// Next sample time index.
    next: usize,
}

/// The figures of a Couette run.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct CouetteMetrics {
    /// Speed of the top plate (m/s).
    pub wall_speed: f64,
    /// Relative L2 error of the velocity profile at the end.
    pub velocity_l2_error: f64,
    /// At the sample times.
    pub velocity_l2_error_at: Vec<ErrorSample>,
    /// The larger relative wall shear error of the two plates at the end.
    pub wall_shear_error: f64,
    /// Wall shear at the sample times and at the end.
    pub wall_shear_at: Vec<WallShearSample>,
    /// Where the no-slip planes are taken for the profile (the shear is always against the nominal
    /// channel).
    pub wall_convention: String,
}

impl CouetteObserver {
    pub(super) fn new(scene: &Scene, s: &CouetteSetup) -> Self {
        let mut setup = s.clone();
        setup.sample_times.sort_by(f64::total_cmp);
        Self {
            setup,
            density: scene.density,
            viscosity: scene.viscosity,
            errors: Vec::new(),
            shear: Vec::new(),
            next: 0,
        }
    }

    pub(super) fn observe(&mut self, sim: &Simulation) {
        let times = &self.setup.sample_times;
        while self.next < times.len() && sim.time + 0.5 * sim.parameters().dt >= times[self.next] {
            self.errors.push(ErrorSample { time: sim.time, error: self.error(sim) });
            self.shear.push(self.wall_shear(sim));
            self.next += 1;
        }
    }

    pub(super) fn metrics(&self, sim: &Simulation) -> CouetteMetrics {
        let end = self.wall_shear(sim);
        let mut wall_shear_at = self.shear.clone();
        wall_shear_at.push(end);
        CouetteMetrics {
            wall_speed: self.setup.wall_speed,
            velocity_l2_error: self.error(sim),
            velocity_l2_error_at: self.errors.clone(),
            wall_shear_error: end.error,
            wall_shear_at,
            wall_convention: super::poiseuille::wall_convention(self.setup.wall_model).to_string(),
        }
    }

    /// The plates' shear of the last step against the series for the nominal channel: the fluid drags
    /// the fixed bottom plate forward and holds the moving top plate back.
    fn wall_shear(&self, sim: &Simulation) -> WallShearSample {
        let s = &self.setup;
        WallShearSample::measure(sim, s.length, |t| {
            let (fixed, moving) = couette_wall_shear(t, s.width, s.wall_speed, self.viscosity, self.density);
            (fixed, -moving)
        })
    }

    /// Relative L2 error of the fluid velocity profile against the series, with the no-slip planes placed
    /// according to the wall model (as the Poiseuille setup does).
    fn error(&self, sim: &Simulation) -> f64 {
        let (u, nu) = (self.setup.wall_speed, self.viscosity);
        super::poiseuille::profile_error(sim, self.setup.wall_model, self.setup.width, |y, width| {
            couette_velocity(y, sim.time, width, u, nu)
        })
    }
}
