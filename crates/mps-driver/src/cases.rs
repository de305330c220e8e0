//! The verification setups: how each builds its particles and what it measures.

use crate::scene::{HydrostaticSetup, PoiseuilleSetup, Scene, SceneError, Setup, ShearWaveSetup};
use crate::simulation::Simulation;
use glam::DVec2;
use mps_core::{Domain, ParticleKind, Particles};
use mps_geometry::{ChannelSpec, Geometry, TankSpec, channel, ids, periodic_box, tank};
use mps_operators::WallModel;
use serde_json::{Map, Value, json};
use std::f64::consts::PI;

/// What a setup builds: the particles, the domain, the wall model of each body id and the velocity scale
/// used by the time-step checks.
pub struct Built {
    /// Particles.
    pub particles: Particles,
    /// Domain.
    pub domain: Domain,
    /// Wall model by body id.
    pub wall_models: Vec<WallModel>,
    /// Largest velocity expected in the run (m/s), for the Courant check.
    pub velocity_scale: f64,
    /// The geometry (bodies, surfaces).
    pub geometry: Geometry,
}

fn geometry_error(field: &str, e: mps_geometry::GeometryError) -> SceneError {
    SceneError::invalid(field, "(geometry)", e.to_string())
}

/// Builds the particles of a scene.
pub fn build(scene: &Scene) -> Result<Built, SceneError> {
    let l0 = scene.spacing;
    match &scene.setup {
        Setup::Hydrostatic(h) => {
            let wall_height = h.wall_height.unwrap_or(h.depth + 4.0 * l0);
            let geometry = tank(&TankSpec::new(h.width, h.depth, wall_height, l0))
                .map_err(|e| geometry_error("setup", e))?;
            let g = scene.gravity.length();
            Ok(Built {
                particles: geometry.particles.clone(),
                domain: geometry.domain,
                wall_models: vec![WallModel::NoSlip; 4],
                velocity_scale: (2.0 * g * l0).sqrt().max(1e-3),
                geometry,
            })
        }
        Setup::Poiseuille(s) => {
            let geometry =
                channel(&ChannelSpec::new(s.length, s.width, l0)).map_err(|e| geometry_error("setup", e))?;
            let force = scene.body_force.x;
            let u_max = force.abs() * s.width * s.width / (8.0 * scene.viscosity);
            Ok(Built {
                particles: geometry.particles.clone(),
                domain: geometry.domain,
                wall_models: vec![s.wall_model; 2],
                velocity_scale: u_max,
                geometry,
            })
        }
        Setup::ShearWave(s) => {
            let mut geometry = periodic_box(s.cells, s.cells, l0).map_err(|e| geometry_error("setup", e))?;
            let side = s.cells as f64 * l0;
            for (x, u) in geometry.particles.position.iter().zip(geometry.particles.velocity.iter_mut()) {
                *u = DVec2::new(s.amplitude * (2.0 * PI * x.y / side).sin(), 0.0);
            }
            Ok(Built {
                particles: geometry.particles.clone(),
                domain: geometry.domain,
                wall_models: Vec::new(),
                velocity_scale: s.amplitude,
                geometry,
            })
        }
    }
}

/// Per-setup measurements, fed every step and turned into the summary's `metrics`.
pub enum Observer {
    /// Bottom pressure samples.
    Hydrostatic {
        /// Setup.
        setup: HydrostaticSetup,
        /// Mean bottom wall-layer pressure at each sampled step.
        samples: Vec<f64>,
        /// Expected pressure at the wall layer.
        expected: f64,
    },
    /// Profile errors at the sample times.
    Poiseuille {
        /// Setup.
        setup: PoiseuilleSetup,
        /// Force per unit mass.
        force: f64,
        /// Viscosity.
        viscosity: f64,
        /// Measured (time, error) pairs.
        errors: Vec<(f64, f64)>,
        /// Next sample time index.
        next: usize,
    },
    /// Kinetic energy history.
    ShearWave {
        /// Setup.
        setup: ShearWaveSetup,
        /// (t, KE).
        history: Vec<(f64, f64)>,
        /// Viscosity.
        viscosity: f64,
        /// Box side.
        side: f64,
    },
}

impl Observer {
    /// The observer of a scene.
    pub fn new(scene: &Scene) -> Self {
        match &scene.setup {
            Setup::Hydrostatic(h) => Observer::Hydrostatic {
                setup: *h,
                samples: Vec::new(),
                // Wall convention: the bottom wall-layer row sits at y = -l0/2, half a spacing below the
                // wall surface y = 0; the free surface is at y = H (half a spacing above the top row).
                expected: scene.density * scene.gravity.length() * (h.depth + 0.5 * scene.spacing),
            },
            Setup::Poiseuille(s) => {
                let mut s = s.clone();
                s.sample_times.sort_by(f64::total_cmp);
                Observer::Poiseuille {
                    setup: s,
                    force: scene.body_force.x,
                    viscosity: scene.viscosity,
                    errors: Vec::new(),
                    next: 0,
                }
            }
            Setup::ShearWave(s) => Observer::ShearWave {
                setup: *s,
                history: Vec::new(),
                viscosity: scene.viscosity,
                side: s.cells as f64 * scene.spacing,
            },
        }
    }

    /// Called after every step (and once before the first with the initial state).
    pub fn observe(&mut self, sim: &Simulation) {
        match self {
            Observer::Hydrostatic { setup, samples, .. } => {
                if sim.time >= setup.settle_time {
                    samples.push(bottom_pressure(sim, setup.width));
                }
            }
            Observer::Poiseuille { setup, force, viscosity, errors, next } => {
                while *next < setup.sample_times.len()
                    && sim.time + 0.5 * sim.parameters.dt >= setup.sample_times[*next]
                {
                    errors.push((sim.time, poiseuille_error(sim, setup, *force, *viscosity)));
                    *next += 1;
                }
            }
            Observer::ShearWave { history, .. } => history.push((sim.time, sim.kinetic_energy())),
        }
    }

    /// The figures of the run, for `summary.json`.
    pub fn metrics(&self, sim: &Simulation) -> Map<String, Value> {
        let mut m = Map::new();
        match self {
            Observer::Hydrostatic { samples, expected, .. } => {
                let n = samples.len().max(1) as f64;
                let mean = samples.iter().sum::<f64>() / n;
                let std = (samples.iter().map(|p| (p - mean).powi(2)).sum::<f64>() / n).sqrt();
                m.insert("bottom_pressure_mean".into(), json!(mean));
                m.insert("bottom_pressure_expected".into(), json!(expected));
                m.insert("bottom_pressure_error".into(), json!((mean - expected) / expected));
                m.insert("bottom_pressure_oscillation".into(), json!(std / expected));
                m.insert("samples".into(), json!(samples.len()));
                m.insert(
                    "wall_convention".into(),
                    json!("pressure of the bottom wall-layer particles (y = -l0/2) in the middle half of the tank, against rho g (H + l0/2)"),
                );
            }
            Observer::Poiseuille { setup, force, viscosity, errors, .. } => {
                let final_error = poiseuille_error(sim, setup, *force, *viscosity);
                m.insert("velocity_l2_error".into(), json!(final_error));
                m.insert(
                    "velocity_l2_error_at".into(),
                    Value::Array(errors.iter().map(|(t, e)| json!({"time": t, "error": e})).collect()),
                );
                m.insert("wall_convention".into(), json!(wall_convention(setup.wall_model)));
            }
            Observer::ShearWave { history, viscosity, side, .. } => {
                let rate = decay_rate(history);
                let expected = 8.0 * PI * PI * viscosity / (side * side);
                m.insert("decay_rate".into(), json!(rate));
                m.insert("decay_rate_expected".into(), json!(expected));
                m.insert("decay_rate_error".into(), json!((rate - expected) / expected));
            }
        }
        m.insert("mean_density_ratio".into(), json!(sim.mean_density_ratio()));
        m
    }
}

/// Mean pressure of the bottom wall-layer particles in the middle half of the tank.
fn bottom_pressure(sim: &Simulation, width: f64) -> f64 {
    let p = &sim.particles;
    let (mut sum, mut count) = (0.0, 0usize);
    for i in 0..p.len() {
        if p.kind[i] == ParticleKind::Wall
            && p.body[i] == ids::BOTTOM_WALL
            && (p.position[i].x - 0.5 * width).abs() < 0.25 * width
        {
            sum += p.pressure[i];
            count += 1;
        }
    }
    sum / count.max(1) as f64
}

fn wall_convention(model: WallModel) -> &'static str {
    match model {
        WallModel::NoSlip => "walls at the wall-particle layers (width + l0 between the no-slip planes)",
        _ => "walls at the nominal surfaces, half a spacing beyond the last fluid rows",
    }
}

/// Morris et al. (1997) transient series for body-force Poiseuille flow between plates at 0 and `width`.
pub fn poiseuille_velocity(y: f64, t: f64, width: f64, force: f64, viscosity: f64) -> f64 {
    let steady = force / (2.0 * viscosity) * y * (width - y);
    let mut transient = 0.0;
    for n in 0..200 {
        let k = (2 * n + 1) as f64;
        let term = 4.0 * force * width * width / (viscosity * PI.powi(3) * k.powi(3))
            * (k * PI * y / width).sin()
            * (-(k * k) * PI * PI * viscosity * t / (width * width)).exp();
        transient += term;
        if term.abs() < 1e-16 * steady.abs().max(1e-300) {
            break;
        }
    }
    steady - transient
}

/// Relative L2 error of the fluid velocity profile against the series solution, with the no-slip planes
/// placed according to the wall model.
fn poiseuille_error(sim: &Simulation, setup: &PoiseuilleSetup, force: f64, viscosity: f64) -> f64 {
    let l0 = sim.constants.spacing;
    let (offset, width) = match setup.wall_model {
        WallModel::NoSlip => (0.5 * l0, setup.width + l0),
        _ => (0.0, setup.width),
    };
    let p = &sim.particles;
    let (mut num, mut den) = (0.0, 0.0);
    for i in 0..p.len() {
        if p.kind[i] == ParticleKind::Fluid {
            let exact = poiseuille_velocity(p.position[i].y + offset, sim.time, width, force, viscosity);
            num += (p.velocity[i].x - exact).powi(2);
            den += exact * exact;
        }
    }
    (num / den.max(1e-300)).sqrt()
}

/// Least-squares slope of `-ln KE` against time.
fn decay_rate(history: &[(f64, f64)]) -> f64 {
    let pts: Vec<(f64, f64)> = history.iter().filter(|(_, e)| *e > 0.0).map(|&(t, e)| (t, e.ln())).collect();
    let n = pts.len() as f64;
    if n < 2.0 {
        return f64::NAN;
    }
    let mt = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let me = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let cov: f64 = pts.iter().map(|p| (p.0 - mt) * (p.1 - me)).sum();
    let var: f64 = pts.iter().map(|p| (p.0 - mt).powi(2)).sum();
    -cov / var
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn series_solution_starts_at_rest_and_reaches_the_parabola() {
        // At t = 0 the series cancels the parabola (to its truncation); at large t only the parabola is left.
        let (w, f, nu) = (1.0, 0.02, 0.05);
        for y in [0.1, 0.5, 0.9] {
            // 200 terms leave a tail below 4/(pi^3 2 400^2) of F L^2/nu, i.e. 3e-6 of the peak velocity.
            assert!(poiseuille_velocity(y, 0.0, w, f, nu).abs() < 1e-5 * f * w * w / (8.0 * nu));
            let steady = f / (2.0 * nu) * y * (w - y);
            assert!((poiseuille_velocity(y, 1e4, w, f, nu) - steady).abs() < 1e-12);
        }
    }
}
