//! Body-force Poiseuille flow between plates: the velocity profile against the transient series.

use mps_analysis::{poiseuille_velocity, poiseuille_wall_shear};
use mps_core::ParticleKind;
use mps_geometry::{ChannelSpec, channel};
use mps_operators::WallModel;
use mps_solver::Simulation;
use serde::{Deserialize, Serialize};

use super::wall_shear::WallShearSample;
use super::{Built, geometry_error};
use crate::scene::{PoiseuilleSetup, Scene, SceneError};

pub(super) fn build(scene: &Scene, s: &PoiseuilleSetup) -> Result<Built, SceneError> {
    let geometry = channel(&ChannelSpec::new(s.length, s.width, scene.spacing))
        .map_err(|e| geometry_error("setup", e))?;
    let u_max = scene.body_force.x.abs() * s.width * s.width / (8.0 * scene.viscosity);
    Ok(Built::plain(geometry, vec![s.wall_model; 2], u_max))
}

/// Profile errors at the sample times.
#[derive(Serialize, Deserialize)]
pub struct PoiseuilleObserver {
    /// Setup (sample times sorted).
    setup: PoiseuilleSetup,
    /// Force per unit mass.
    force: f64,
    /// Viscosity.
    viscosity: f64,
    /// Measured (time, error) pairs.
    errors: Vec<(f64, f64)>,
    /// Next sample time index.
    next: usize,
    /// Density (absent in checkpoints from before the wall shear was measured).
    #[serde(default)]
    density: f64,
    /// Wall shear at the sample times.
    #[serde(default)]
    shear: Vec<WallShearSample>,
}

/// The profile error at one sample time.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
pub struct ErrorSample {
    /// Time (s).
    pub time: f64,
    /// Relative L2 error of the velocity profile.
    pub error: f64,
}

/// The figures of a Poiseuille run.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct PoiseuilleMetrics {
    /// Relative L2 error at the end.
    pub velocity_l2_error: f64,
    /// At the sample times.
    pub velocity_l2_error_at: Vec<ErrorSample>,
    /// Where the no-slip planes are.
    pub wall_convention: String,
    /// The larger relative wall shear error of the two plates at the end, against the nominal channel
    /// (absent in summaries from before it was measured).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wall_shear_error: Option<f64>,
    /// Wall shear at the sample times and at the end.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wall_shear_at: Option<Vec<WallShearSample>>,
}

impl PoiseuilleObserver {
    pub(super) fn new(scene: &Scene, s: &PoiseuilleSetup) -> Self {
        let mut setup = s.clone();
        setup.sample_times.sort_by(f64::total_cmp);
        Self {
            setup,
            force: scene.body_force.x,
            viscosity: scene.viscosity,
            errors: Vec::new(),
            next: 0,
            density: scene.density,
            shear: Vec::new(),
        }
    }

    pub(super) fn observe(&mut self, sim: &Simulation) {
        let times = &self.setup.sample_times;
        while self.next < times.len() && sim.time + 0.5 * sim.parameters().dt >= times[self.next] {
            self.errors.push((sim.time, self.error(sim)));
            self.shear.push(self.wall_shear(sim));
            self.next += 1;
        }
    }

    pub(super) fn metrics(&self, sim: &Simulation) -> PoiseuilleMetrics {
        let end = self.wall_shear(sim);
        let mut wall_shear_at = self.shear.clone();
        wall_shear_at.push(end);
        PoiseuilleMetrics {
            wall_shear_error: Some(end.error),
            wall_shear_at: Some(wall_shear_at),
            velocity_l2_error: self.error(sim),
            velocity_l2_error_at: self
                .errors
                .iter()
                .map(|&(time, error)| ErrorSample { time, error })
                .collect(),
            wall_convention: wall_convention(self.setup.wall_model).to_string(),
        }
    }

    /// The plates' shear of the last step against the series for the nominal channel (both plates are
    /// dragged forward).
    fn wall_shear(&self, sim: &Simulation) -> WallShearSample {
        let (w, f, nu, rho) = (self.setup.width, self.force, self.viscosity, self.density);
        WallShearSample::measure(sim, self.setup.length, |t| {
            let tau = poiseuille_wall_shear(t, w, f, nu, rho);
            (tau, tau)
        })
    }

    /// Relative L2 error of the fluid velocity profile against the series solution, with the no-slip
    /// planes placed according to the wall model.
    fn error(&self, sim: &Simulation) -> f64 {
        profile_error(sim, self.setup.wall_model, self.setup.width, |y, width| {
            poiseuille_velocity(y, sim.time, width, self.force, self.viscosity)
        })
    }
}

/// Relative L2 error of the fluid's streamwise velocity against `exact(y, width)` for a channel of
/// nominal `width`, with the no-slip planes placed according to the wall model: NoSlip at the
/// wall-particle layers (`y` shifted by l0/2, width + l0), the others at the nominal surfaces.
pub(super) fn profile_error(
    sim: &Simulation,
    model: WallModel,
    width: f64,
    exact: impl Fn(f64, f64) -> f64,
) -> f64 {
    let l0 = sim.constants().spacing;
    let (offset, width) = match model {
        WallModel::NoSlip => (0.5 * l0, width + l0),
        _ => (0.0, width),
    };
    let p = &sim.particles;
    let (mut num, mut den) = (0.0, 0.0);
    for i in 0..p.len() {
        if p.kind[i] == ParticleKind::Fluid {
            let exact = exact(p.position[i].y + offset, width);
            num += (p.velocity[i].x - exact).powi(2);
            den += exact * exact;
        }
    }
    (num / den.max(1e-300)).sqrt()
}

pub(super) fn wall_convention(model: WallModel) -> &'static str {
    match model {
        WallModel::NoSlip => "walls at the wall-particle layers (width + l0 between the no-slip planes)",
        _ => "walls at the nominal surfaces, half a spacing beyond the last fluid rows",
    }
}
