//! The verification setups: how each builds its particles and what it measures.

use crate::scene::{
    CylinderSetup, HydrostaticSetup, PoiseuilleSetup, Scene, SceneError, Setup, ShearWaveSetup, SideWalls,
    Tunnel,
};
use crate::simulation::{RegionForcing, Simulation};
use glam::DVec2;
use mps_analysis::{Shedding, SheddingParams, force_statistics, shedding};
use mps_conditioner::Recirculation;
use mps_core::{Domain, ParticleKind, Particles};
use mps_geometry::{ChannelSpec, Geometry, TankSpec, channel, ids, periodic_box, tank};
use mps_geometry::{TunnelSpec, tunnel};
use mps_operators::WallModel;
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value, json};
use std::f64::consts::PI;
use std::io::Write;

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
    /// Recirculation (tunnel scenes).
    pub recirculation: Option<Recirculation>,
    /// Symmetry-breaking push (cylinder scenes).
    pub forcing: Option<RegionForcing>,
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
            let mut geometry = tank(&TankSpec::new(h.width, h.depth, wall_height, l0))
                .map_err(|e| geometry_error("setup", e))?;
            if let Some(c) = h.cylinder {
                let circle = mps_geometry::Circle::new(c.center, 0.5 * c.diameter);
                geometry
                    .add_body(&circle, c.construction, ids::FIRST_BODY)
                    .map_err(|e| geometry_error("setup.cylinder", e))?;
            }
            let g = scene.gravity.length();
            Ok(Built {
                particles: geometry.particles.clone(),
                domain: geometry.domain,
                wall_models: vec![WallModel::NoSlip; 5],
                velocity_scale: (2.0 * g * l0).sqrt().max(1e-3),
                geometry,
                recirculation: None,
                forcing: None,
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
                recirculation: None,
                forcing: None,
            })
        }
        Setup::ShearWave(s) | Setup::TaylorGreen(s) => {
            let mut geometry = periodic_box(s.cells, s.cells, l0).map_err(|e| geometry_error("setup", e))?;
            let k = 2.0 * PI / (s.cells as f64 * l0);
            let taylor_green = matches!(scene.setup, Setup::TaylorGreen(_));
            let p = &mut geometry.particles;
            for i in 0..p.len() {
                let x = p.position[i];
                if taylor_green {
                    p.velocity[i] = s.amplitude
                        * DVec2::new(-(k * x.x).cos() * (k * x.y).sin(), (k * x.x).sin() * (k * x.y).cos());
                    // The analytic pressure, so that the first step starts from the right field.
                    p.pressure[i] = -0.25
                        * scene.density
                        * s.amplitude
                        * s.amplitude
                        * ((2.0 * k * x.x).cos() + (2.0 * k * x.y).cos());
                } else {
                    p.velocity[i] = DVec2::new(s.amplitude * (k * x.y).sin(), 0.0);
                }
            }
            Ok(Built {
                particles: geometry.particles.clone(),
                domain: geometry.domain,
                wall_models: Vec::new(),
                velocity_scale: s.amplitude,
                geometry,
                recirculation: None,
                forcing: None,
            })
        }
        Setup::Cylinder(c) => build_cylinder(scene, c),
    }
}

/// The tunnel specification of a cylinder setup.
pub fn tunnel_spec(scene: &Scene, c: &CylinderSetup) -> TunnelSpec {
    let l0 = scene.spacing;
    let mut spec = match c.tunnel {
        Tunnel::Paper => TunnelSpec::paper(l0),
        Tunnel::Open => TunnelSpec::open(l0),
        Tunnel::Custom { length, height, center } => TunnelSpec {
            length,
            height,
            spacing: l0,
            cylinder_center: center,
            diameter: c.diameter,
            construction: c.construction,
        },
    };
    spec.diameter = c.diameter;
    spec.construction = c.construction;
    spec
}

fn build_cylinder(scene: &Scene, c: &CylinderSetup) -> Result<Built, SceneError> {
    let spec = tunnel_spec(scene, c);
    let mut geometry = tunnel(&spec).map_err(|e| geometry_error("setup.tunnel", e))?;
    let side = match c.side_walls {
        SideWalls::FreeSlip => WallModel::FreeSlip,
        SideWalls::CoMoving | SideWalls::NoSlip => WallModel::NoSlip,
    };
    if c.side_walls == SideWalls::CoMoving {
        geometry.set_body_velocity(ids::BOTTOM_WALL, DVec2::new(c.velocity, 0.0));
        geometry.set_body_velocity(ids::TOP_WALL, DVec2::new(c.velocity, 0.0));
    }
    let mut wall_models = vec![side, side, WallModel::NoSlip, WallModel::NoSlip];
    wall_models.push(c.body_wall);
    let recirculation = Recirculation::new(&c.recirculation, &geometry.domain)
        .map_err(|e| SceneError::invalid("setup.recirculation", "(conditioner)", e.to_string()))?;
    recirculation
        .check_time_step(scene.time.dt)
        .map_err(|e| SceneError::invalid("time.dt", scene.time.dt, e.to_string()))?;
    let target = recirculation.conditioner.target().max_velocity();
    if (target - c.velocity).abs() > 1e-9 * c.velocity {
        return Err(SceneError::invalid(
            "setup.recirculation.conditioner.target",
            target,
            format!("the conditioner's target speed must equal setup.velocity = {} m/s", c.velocity),
        ));
    }
    let (x0, x1) = (recirculation.conditioner.start(), recirculation.conditioner.end());
    let (xc, yc) = (spec.cylinder_center.x, spec.cylinder_center.y);
    let r = 0.5 * c.diameter;
    if x1 > xc - r - 3.1 * scene.spacing && x0 < xc + r + 3.1 * scene.spacing {
        return Err(SceneError::invalid(
            "setup.recirculation.conditioner",
            format!("[{x0}, {x1}]"),
            format!(
                "the conditioner region overlaps the cylinder [{}, {}] (plus its 3.1 l0 neighbourhood): move it upstream",
                xc - r,
                xc + r
            ),
        ));
    }
    let forcing = c.perturbation.map(|p| {
        let start = p.start.unwrap_or(recirculation.warm_up.duration);
        RegionForcing {
            min: DVec2::new(xc + r, yc),
            max: DVec2::new(xc + 5.0 * r, yc + c.diameter),
            acceleration: DVec2::new(
                0.0,
                p.acceleration.unwrap_or(0.2 * c.velocity * c.velocity / c.diameter),
            ),
            start,
            end: start + p.duration,
        }
    });
    Ok(Built {
        particles: geometry.particles.clone(),
        domain: geometry.domain,
        wall_models,
        // Potential flow peaks at 2 U on the cylinder shoulders; MPS runs peak at about 5/3 U (the seed
        // paper: "maximum velocity around 5 m/s" for U = 3 m/s).
        velocity_scale: 5.0 / 3.0 * c.velocity,
        geometry,
        recirculation: Some(recirculation),
        forcing,
    })
}

/// Per-setup measurements, fed every step and turned into the summary's `metrics`. Serialisable: it is
/// part of a checkpoint.
#[derive(Serialize, Deserialize)]
pub enum Observer {
    /// Bottom pressure samples.
    Hydrostatic {
        /// Setup.
        setup: HydrostaticSetup,
        /// Mean bottom wall-layer pressure at each sampled step.
        samples: Vec<f64>,
        /// Expected pressure at the wall layer.
        expected: f64,
        /// Force on the submerged cylinder at each sampled step (pressure + viscous).
        forces: Vec<DVec2>,
        /// Perimeter of the cylinder (m).
        perimeter: f64,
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
    /// Force and probe history of a cylinder run.
    Cylinder(Box<CylinderObserver>),
    /// Kinetic energy history of the Taylor-Green vortex.
    TaylorGreen {
        /// Setup.
        setup: ShearWaveSetup,
        /// (t, KE).
        history: Vec<(f64, f64)>,
        /// Viscosity.
        viscosity: f64,
        /// Box side.
        side: f64,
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
    pub fn new(scene: &Scene, built: &Built) -> Self {
        match &scene.setup {
            Setup::Cylinder(c) => Observer::Cylinder(Box::new(CylinderObserver::new(scene, c, built))),
            Setup::Hydrostatic(h) => Observer::Hydrostatic {
                setup: *h,
                samples: Vec::new(),
                forces: Vec::new(),
                perimeter: built
                    .geometry
                    .body(ids::FIRST_BODY)
                    .map(|b| b.segment_lengths.iter().sum())
                    .unwrap_or(0.0),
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
            Setup::TaylorGreen(s) => Observer::TaylorGreen {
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
            Observer::Hydrostatic { setup, samples, forces, perimeter, .. } => {
                if sim.time >= setup.settle_time {
                    samples.push(bottom_pressure(sim, setup.width));
                    if setup.cylinder.is_some() {
                        forces.push(body_force(sim, ids::FIRST_BODY, *perimeter).total());
                    }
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
            Observer::ShearWave { history, .. } | Observer::TaylorGreen { history, .. } => {
                history.push((sim.time, sim.kinetic_energy()))
            }
            Observer::Cylinder(c) => c.observe(sim),
        }
    }

    /// Header of the per-step time series this observer writes (`forces.csv`), if any.
    pub fn csv(&self) -> Option<(&'static str, &'static str)> {
        match self {
            Observer::Cylinder(_) => Some(("forces.csv", CylinderObserver::HEADER)),
            _ => None,
        }
    }

    /// The last observed row of the time series, in the order of the columns of [`Observer::csv`], at full
    /// precision (for the MCAP recording).
    pub fn last_row(&self) -> Option<[f64; 14]> {
        match self {
            Observer::Cylinder(c) => Some(c.last_row()),
            _ => None,
        }
    }

    /// Writes the last observed row of the time series.
    pub fn write_row(&self, w: &mut impl Write) -> std::io::Result<()> {
        match self {
            Observer::Cylinder(c) => c.write_row(w),
            _ => Ok(()),
        }
    }

    /// The figures of the run, for `summary.json`.
    pub fn metrics(&self, sim: &Simulation) -> Map<String, Value> {
        let mut m = Map::new();
        match self {
            Observer::Hydrostatic { setup, samples, expected, forces, .. } => {
                if let Some(c) = setup.cylinder {
                    let n = forces.len().max(1) as f64;
                    let mean = forces.iter().fold(DVec2::ZERO, |a, f| a + *f) / n;
                    let buoyancy = sim.parameters.density
                        * sim.parameters.body_acceleration.length()
                        * PI
                        * c.diameter
                        * c.diameter
                        / 4.0;
                    m.insert("buoyancy_expected".into(), json!(buoyancy));
                    m.insert("force_mean".into(), json!([mean.x, mean.y]));
                    m.insert("buoyancy_error".into(), json!((mean.y - buoyancy) / buoyancy));
                    m.insert("horizontal_force_ratio".into(), json!(mean.x / buoyancy));
                }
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
            Observer::TaylorGreen { history, viscosity, side, setup } => {
                // Analytic (reference-data.md): KE ~ exp(2 b t), b = -8 pi^2 nu / L^2; the amplitude falls by
                // e at t = L^2 / (8 pi^2 nu) = Re / (8 pi^2) for L = U = 1: the fit window.
                let expected = 16.0 * PI * PI * viscosity / (side * side);
                let window = side * side / (8.0 * PI * PI * viscosity);
                let fitted: Vec<(f64, f64)> = history.iter().copied().filter(|(t, _)| *t <= window).collect();
                let rate = decay_rate(&fitted);
                let reached = history.last().map_or(0.0, |h| h.0);
                m.insert("reynolds".into(), json!(setup.amplitude * *side / *viscosity));
                m.insert("decay_rate".into(), json!(rate));
                m.insert("decay_rate_expected".into(), json!(expected));
                m.insert("decay_rate_error".into(), json!((rate - expected) / expected));
                m.insert("fit_window_end".into(), json!(window));
                m.insert("fit_window_covered".into(), json!((reached / window).min(1.0)));
                if let Some(&(_, e0)) = history.first() {
                    let (t, e) = *history.last().expect("non-empty");
                    m.insert("kinetic_energy_ratio_final".into(), json!(e / e0));
                    m.insert("kinetic_energy_ratio_expected".into(), json!((-expected * t).exp()));
                }
            }
            Observer::Cylinder(c) => c.metrics(sim, &mut m),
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

/// Force and probe history of a cylinder run, and its analysis.
#[derive(Serialize, Deserialize)]
pub struct CylinderObserver {
    body: u32,
    center: DVec2,
    perimeter: f64,
    diameter: f64,
    velocity: f64,
    density: f64,
    viscosity: f64,
    blockage: f64,
    base_point: DVec2,
    front_point: DVec2,
    reference_point: DVec2,
    analysis_start: f64,
    time: Vec<f64>,
    force_pressure: Vec<DVec2>,
    force_viscous: Vec<DVec2>,
    base_pressure: Vec<f64>,
    front_pressure: Vec<f64>,
    reference_pressure: Vec<f64>,
    /// Streamwise force the flow conditioner puts into the fluid each step (N/m): in a statistically steady
    /// periodic tunnel with slip side walls it balances the drag, an independent check of the body force.
    #[serde(default)]
    conditioner_force: Vec<f64>,
    /// Force of the collision safety net on the body (N/m): the reaction of the impulses it gives the fluid.
    #[serde(default)]
    force_collision: Vec<DVec2>,
}

impl CylinderObserver {
    /// Header of `forces.csv`.
    pub const HEADER: &'static str = "time,fx,fy,cd,cl,cd_pressure,cd_viscous,cl_pressure,cl_viscous,p_base,\
                                      p_front,p_reference,cd_collision,cl_collision";

    /// The observer of a cylinder scene.
    pub fn new(scene: &Scene, c: &CylinderSetup, built: &Built) -> Self {
        let spec = tunnel_spec(scene, c);
        let body = built.geometry.body(ids::FIRST_BODY).expect("the tunnel has its cylinder");
        let warm_up = built.recirculation.map(|r| r.warm_up.duration).unwrap_or(0.0);
        Self {
            body: ids::FIRST_BODY,
            center: spec.cylinder_center,
            perimeter: body.segment_lengths.iter().sum(),
            diameter: c.diameter,
            velocity: c.velocity,
            density: scene.density,
            viscosity: scene.viscosity,
            blockage: spec.blockage(),
            base_point: body.base_point,
            front_point: body.front_point,
            // Free-stream reference: 3 D upstream of the centre on the centre line, where potential flow
            // gives Cp = 1 - (1 - (R/x)^2)^2 = 0.055.
            reference_point: spec.cylinder_center - DVec2::new(3.0 * c.diameter, 0.0),
            analysis_start: c.analysis_start.unwrap_or(warm_up + 15.0 * c.diameter / c.velocity),
            time: Vec::new(),
            force_pressure: Vec::new(),
            force_viscous: Vec::new(),
            base_pressure: Vec::new(),
            front_pressure: Vec::new(),
            reference_pressure: Vec::new(),
            conditioner_force: Vec::new(),
            force_collision: Vec::new(),
        }
    }

    /// Body id of the cylinder.
    pub fn body(&self) -> u32 {
        self.body
    }

    fn dynamic_pressure(&self) -> f64 {
        0.5 * self.density * self.velocity * self.velocity
    }

    fn observe(&mut self, sim: &Simulation) {
        let f = body_force(sim, self.body, self.perimeter);
        self.time.push(sim.time);
        self.force_pressure.push(f.pressure);
        self.force_viscous.push(f.viscous);
        self.base_pressure.push(probe_pressure(sim, self.base_point));
        self.front_pressure.push(probe_pressure(sim, self.front_point));
        self.reference_pressure.push(probe_pressure(sim, self.reference_point));
        // A history restored from an older checkpoint lacks these series: pad them to the same length.
        self.conditioner_force.resize(self.time.len() - 1, 0.0);
        self.force_collision.resize(self.time.len() - 1, DVec2::ZERO);
        self.conditioner_force.push(conditioner_force(sim));
        let k = sim.tracked_bodies.iter().position(|&b| b == self.body);
        self.force_collision.push(k.map_or(DVec2::ZERO, |k| sim.collision_forces()[k]));
    }

    /// The last observed row, in the order of [`CylinderObserver::HEADER`].
    fn last_row(&self) -> [f64; 14] {
        let k = self.time.len() - 1;
        let scale = 1.0 / (self.dynamic_pressure() * self.diameter);
        let (p, v, c) = (self.force_pressure[k], self.force_viscous[k], self.collision(k));
        let total = p + v + c;
        [
            self.time[k],
            total.x,
            total.y,
            total.x * scale,
            total.y * scale,
            p.x * scale,
            v.x * scale,
            p.y * scale,
            v.y * scale,
            self.base_pressure[k],
            self.front_pressure[k],
            self.reference_pressure[k],
            c.x * scale,
            c.y * scale,
        ]
    }

    /// Collision force at history index `k` (zero for histories from before it was recorded).
    fn collision(&self, k: usize) -> DVec2 {
        self.force_collision.get(k).copied().unwrap_or(DVec2::ZERO)
    }

    fn write_row(&self, w: &mut impl Write) -> std::io::Result<()> {
        let r = self.last_row();
        writeln!(
            w,
            "{:.6},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e}",
            r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8], r[9], r[10], r[11], r[12], r[13]
        )
    }

    /// Fluid particles that have passed the cylinder's wall-particle layer (closer to the centre than
    /// `R - l0/2`, where the wall particles sit): an invariant, must stay zero. Fluid centres between the
    /// wall layer and the nominal surface `R` are allowed (the collision distance is 0.5 l0).
    fn fluid_inside_body(&self, sim: &Simulation) -> usize {
        let p = &sim.particles;
        let limit = 0.5 * self.diameter - 0.5 * sim.constants.spacing;
        (0..p.len())
            .filter(|&i| {
                p.kind[i] == ParticleKind::Fluid
                    && sim.domain.minimum_image(p.position[i] - self.center).length() < limit
            })
            .count()
    }

    /// Smallest distance of a fluid centre from the nominal surface, in spacings (negative inside).
    fn closest_approach(&self, sim: &Simulation) -> f64 {
        let p = &sim.particles;
        (0..p.len())
            .filter(|&i| p.kind[i] == ParticleKind::Fluid)
            .map(|i| sim.domain.minimum_image(p.position[i] - self.center).length() - 0.5 * self.diameter)
            .fold(f64::INFINITY, f64::min)
            / sim.constants.spacing
    }

    fn metrics(&self, sim: &Simulation, m: &mut Map<String, Value>) {
        m.insert("fluid_inside_body".into(), json!(self.fluid_inside_body(sim)));
        m.insert("viscosity".into(), json!(self.viscosity));
        m.insert("diameter".into(), json!(self.diameter));
        m.insert("velocity".into(), json!(self.velocity));
        // The momentum the conditioner feeds in over the analysis window, as a drag coefficient. It balances
        // the body's drag only if nothing else exchanges momentum: the minimum-pressure gradient is not
        // momentum conserving and wall collisions are not in the body force, so the two can differ.
        let window: Vec<f64> = self
            .time
            .iter()
            .zip(&self.conditioner_force)
            .filter(|(t, _)| **t >= self.analysis_start)
            .map(|(_, f)| *f)
            .collect();
        if !window.is_empty() {
            let mean = window.iter().sum::<f64>() / window.len() as f64;
            m.insert("cd_conditioner".into(), json!(mean / (self.dynamic_pressure() * self.diameter)));
        }
        m.insert("closest_approach_to_body".into(), json!(self.closest_approach(sim)));
        self.analysis(m);
    }

    /// Refills the history from a run's `forces.csv` (for re-analysis without rerunning).
    pub fn load_forces_csv(&mut self, text: &str) -> Result<usize, String> {
        let scale = self.dynamic_pressure() * self.diameter;
        let mut lines = text.lines();
        let header = lines.next().ok_or("forces.csv is empty")?;
        // Files from before the collision columns (12 columns) read with a zero collision part.
        let columns = match header.trim() {
            h if h == Self::HEADER => 14,
            h if Self::HEADER.starts_with(h) && h.split(',').count() == 12 => 12,
            _ => return Err(format!("unexpected forces.csv header: {header}")),
        };
        for (n, line) in lines.enumerate() {
            let v: Vec<f64> = line
                .split(',')
                .map(|x| x.trim().parse::<f64>())
                .collect::<Result<_, _>>()
                .map_err(|e| format!("forces.csv line {}: {e}", n + 2))?;
            if v.len() != columns {
                return Err(format!("forces.csv line {}: {} columns, expected {columns}", n + 2, v.len()));
            }
            self.time.push(v[0]);
            self.force_pressure.push(DVec2::new(v[5], v[7]) * scale);
            self.force_viscous.push(DVec2::new(v[6], v[8]) * scale);
            self.base_pressure.push(v[9]);
            self.front_pressure.push(v[10]);
            self.reference_pressure.push(v[11]);
            self.force_collision.push(if columns == 14 {
                DVec2::new(v[12], v[13]) * scale
            } else {
                DVec2::ZERO
            });
        }
        Ok(self.time.len())
    }

    /// The force and probe analysis of the recorded history.
    pub fn analysis(&self, m: &mut Map<String, Value>) {
        let q = self.dynamic_pressure();
        let scale = 1.0 / (q * self.diameter);
        let keep: Vec<usize> =
            (0..self.time.len()).filter(|&k| self.time[k] >= self.analysis_start).collect();
        m.insert("blockage".into(), json!(self.blockage));
        m.insert("reynolds".into(), json!(self.velocity * self.diameter / self.viscosity));
        m.insert("analysis_start".into(), json!(self.analysis_start));
        if keep.len() < 16 {
            m.insert(
                "analysis_error".into(),
                json!(format!(
                    "the run ended at t = {:.3} s, before or just after the analysis start {:.3} s: run longer",
                    self.time.last().copied().unwrap_or(0.0),
                    self.analysis_start
                )),
            );
            return;
        }
        let t: Vec<f64> = keep.iter().map(|&k| self.time[k]).collect();
        let total = |k: usize| self.force_pressure[k] + self.force_viscous[k] + self.collision(k);
        let cd: Vec<f64> = keep.iter().map(|&k| total(k).x * scale).collect();
        let cl: Vec<f64> = keep.iter().map(|&k| total(k).y * scale).collect();
        let mean = |v: &mut dyn Iterator<Item = f64>| {
            let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
            s / n.max(1) as f64
        };
        m.insert(
            "cd_pressure".into(),
            json!(mean(&mut keep.iter().map(|&k| self.force_pressure[k].x * scale))),
        );
        m.insert(
            "cd_viscous".into(),
            json!(mean(&mut keep.iter().map(|&k| self.force_viscous[k].x * scale))),
        );
        m.insert("cd_collision".into(), json!(mean(&mut keep.iter().map(|&k| self.collision(k).x * scale))));
        let base: Vec<f64> = keep.iter().map(|&k| self.base_pressure[k]).collect();
        let base_mean = mean(&mut base.iter().copied());
        let base_std = (mean(&mut base.iter().map(|p| (p - base_mean).powi(2)))).sqrt();
        let reference_mean = mean(&mut keep.iter().map(|&k| self.reference_pressure[k]));
        m.insert("base_pressure_mean".into(), json!(base_mean));
        m.insert("base_pressure_std".into(), json!(base_std));
        m.insert("base_pressure_coefficient".into(), json!((base_mean - reference_mean) / q));
        m.insert(
            "front_pressure_coefficient".into(),
            json!((mean(&mut keep.iter().map(|&k| self.front_pressure[k])) - reference_mean) / q),
        );
        let mut params = SheddingParams::new(self.diameter, self.velocity);
        // Two passes: the spectral peak does not depend on the filter, so a first pass finds the shedding
        // frequency f, and the zero crossings and fluctuation statistics then use a low-pass at 2 f, which
        // removes far more of the method's pressure noise than the generic U / D cutoff.
        if let Ok(Shedding::Periodic(first)) = shedding(&t, &cl, &params) {
            params.filter_cutoff_hz = Some(2.0 * first.frequency_hz);
        }
        m.insert("lift_filter_cutoff_hz".into(), json!(params.filter_cutoff_hz));
        // The base pressure low-passed with the lift's filter: the unfiltered per-step value is dominated by
        // the method's pressure oscillation; the paper does not say how its Table 2 figure was sampled.
        if let Some(cutoff) = params.filter_cutoff_hz
            && let Ok((step, uniform)) = mps_analysis::resample_uniform(&t, &base)
            && let Ok(filtered) = mps_analysis::lowpass_zero_phase(&uniform, step, cutoff)
        {
            let fm = mean(&mut filtered.iter().copied());
            let fs = (mean(&mut filtered.iter().map(|p| (p - fm).powi(2)))).sqrt();
            m.insert("base_pressure_std_filtered".into(), json!(fs));
        }
        match force_statistics(&t, &cd, &cl, &params) {
            Ok(s) => {
                m.insert("cd_mean".into(), json!(s.cd_mean));
                m.insert("cd_std".into(), json!(s.cd_std));
                m.insert("cl_mean".into(), json!(s.cl_mean));
                m.insert("cl_rms".into(), json!(s.cl_rms));
                m.insert("cl_amplitude".into(), json!(s.cl_amplitude));
            }
            Err(e) => {
                m.insert("cd_mean".into(), json!(mean(&mut cd.iter().copied())));
                m.insert("statistics_error".into(), json!(e.to_string()));
            }
        }
        match shedding(&t, &cl, &params) {
            Ok(Shedding::Periodic(r)) => {
                m.insert("shedding".into(), json!("periodic"));
                m.insert("strouhal".into(), json!(r.strouhal));
                m.insert("strouhal_zero_crossing".into(), json!(r.strouhal_zero_crossing));
                m.insert("shedding_cycles".into(), json!(r.cycles));
            }
            Ok(Shedding::Steady { lift_rms }) => {
                m.insert("shedding".into(), json!("steady"));
                m.insert("strouhal".into(), Value::Null);
                m.insert("shedding_cycles".into(), json!(0.0));
                m.insert("steady_lift_rms".into(), json!(lift_rms));
            }
            Err(e) => {
                m.insert("shedding".into(), json!("undetermined"));
                m.insert("strouhal".into(), Value::Null);
                m.insert("analysis_error".into(), json!(e.to_string()));
            }
        }
    }
}

/// Pressure at a point: the weight-averaged pressure of the fluid and wall particles within the gradient
/// radius (a Shepard interpolation with the MPS weight). O(N): three probes a step cost far less than the
/// pressure solve.
fn probe_pressure(sim: &Simulation, point: DVec2) -> f64 {
    let re = sim.constants.gradient_radius;
    let p = &sim.particles;
    let domain = sim.domain;
    let (sum, weight_sum) = mps_core::deterministic_sum(p.len(), |i| {
        if !p.kind[i].has_pressure() {
            return Pair(0.0, 0.0);
        }
        let r = domain.minimum_image(p.position[i] - point).length();
        let w = mps_core::weight(r.max(1e-3 * re), re);
        Pair(w * p.pressure[i], w)
    })
    .into();
    if weight_sum > 0.0 { sum / weight_sum } else { f64::NAN }
}

#[derive(Clone, Copy, Default)]
struct Pair(f64, f64);
impl std::ops::Add for Pair {
    type Output = Pair;
    fn add(self, o: Pair) -> Pair {
        Pair(self.0 + o.0, self.1 + o.1)
    }
}
impl From<Pair> for (f64, f64) {
    fn from(p: Pair) -> (f64, f64) {
        (p.0, p.1)
    }
}

/// Force on a body: the pressure part as the surface integral of the interpolated wall pressure, the
/// viscous part as the reaction of the (antisymmetric) viscous pair terms.
fn body_force(sim: &Simulation, body: u32, perimeter: f64) -> mps_operators::BodyForce {
    let ops = sim.operators();
    let boundary = sim.boundary();
    mps_operators::BodyForce {
        pressure: ops.surface_pressure_force(body, &sim.particles.pressure, &boundary, perimeter),
        viscous: ops.viscous_body_force(
            body,
            &sim.particles.velocity,
            &boundary,
            sim.parameters.density,
            sim.parameters.viscosity,
        ),
    }
}

/// Streamwise force per unit span the flow conditioner applies to the fluid at the current state (N/m):
/// `sum_i m_i a_x,i` over the fluid, with `m = rho l0^2`; zero during the warm-up and without a conditioner.
fn conditioner_force(sim: &Simulation) -> f64 {
    let Some(rec) = &sim.recirculation else { return 0.0 };
    if rec.is_warming_up(sim.time) {
        return 0.0;
    }
    let p = &sim.particles;
    let mass = sim.particle_mass();
    mps_core::deterministic_sum(p.len(), |i| {
        if p.kind[i] != ParticleKind::Fluid {
            return 0.0;
        }
        mass * rec.conditioner.acceleration(p.position[i], p.velocity[i]).x
    })
}
