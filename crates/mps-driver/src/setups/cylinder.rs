//! The cylinder in the recirculation tunnel: the builder (tunnel, walls, conditioner, perturbation), the
//! per-step force and probe record (`forces.csv`, [`ForceRow`]) and its metrics.

use crate::output::csv_format::{exp6, fixed6};
use glam::DVec2;
use mps_analysis::{CylinderAnalysis, CylinderFlow, SettlingCheck, SettlingRule, SettlingVerdict};
use mps_conditioner::{Recirculation, RegionForcing};
use mps_core::ParticleKind;
use mps_geometry::{ChannelSpec, SignedDistance, TunnelSpec, channel, ids, tunnel};
use mps_operators::WallModel;
use mps_solver::Simulation;
use serde::{Deserialize, Serialize};
use std::io::Write;

use super::bodies::{PlacedBody, placed_bodies};
use super::body_history::{BODY_COLUMNS, BodyHistory, BodyLabel, BodyMetrics, fluid_against};
use super::budget::{BodyForceMethod, BudgetHistory, BudgetSeries, MomentumBudget};
use super::motion::{MOTION_COLUMNS, MotionHistory};
use super::stream::{StreamMetrics, StreamSampler, resolve_stream_mean};
use super::{Built, body_force, geometry_error};
use crate::scene::{CylinderSetup, Scene, SceneError, SideWalls, Tunnel};

/// The tunnel specification of a cylinder setup.
pub(crate) fn tunnel_spec(scene: &Scene, c: &CylinderSetup) -> TunnelSpec {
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

/// The tunnel specification with the first body standing in for the cylinder: its centre and reference
/// length (the same spec for a setup without a body list).
fn first_body_spec(scene: &Scene, c: &CylinderSetup) -> Result<(TunnelSpec, Vec<PlacedBody>), SceneError> {
    let mut spec = tunnel_spec(scene, c);
    let bodies = placed_bodies(c, &spec)?;
    spec.cylinder_center = bodies[0].center;
    spec.diameter = bodies[0].reference_length;
    Ok((spec, bodies))
}

/// The recirculation of a cylinder setup, checked against the time step, the stream speed and the body.
fn recirculation(
    scene: &Scene,
    c: &CylinderSetup,
    spec: &TunnelSpec,
    built: &Built,
) -> Result<Recirculation, SceneError> {
    let recirculation = Recirculation::new(&resolve_stream_mean(&c.recirculation, spec), &built.domain)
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
    let xc = spec.cylinder_center.x;
    let r = 0.5 * spec.diameter;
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
    Ok(recirculation)
}

pub(super) fn build(scene: &Scene, c: &CylinderSetup) -> Result<Built, SceneError> {
    let (spec, bodies) = first_body_spec(scene, c)?;
    let mut geometry = if c.bodies.is_empty() {
        tunnel(&spec).map_err(|e| geometry_error("setup.tunnel", e))?
    } else {
        let mut g = channel(&ChannelSpec::new(spec.length, spec.height, spec.spacing))
            .map_err(|e| geometry_error("setup.tunnel", e))?;
        for (i, b) in bodies.iter().enumerate() {
            g.add_body(&b.shape, c.construction, ids::FIRST_BODY + i as u32)
                .map_err(|e| geometry_error(&format!("setup.bodies[{i}]"), e))?;
        }
        g
    };
    let side = match c.side_walls {
        SideWalls::FreeSlip => WallModel::FreeSlip,
        SideWalls::CoMoving | SideWalls::NoSlip => WallModel::NoSlip,
    };
    if c.side_walls == SideWalls::CoMoving {
        geometry.set_body_velocity(ids::BOTTOM_WALL, DVec2::new(c.velocity, 0.0));
        geometry.set_body_velocity(ids::TOP_WALL, DVec2::new(c.velocity, 0.0));
    }
    let mut wall_models = vec![side, side, WallModel::NoSlip, WallModel::NoSlip];
    wall_models.extend(bodies.iter().map(|_| c.body_wall));
    // Potential flow peaks at 2 U on the cylinder shoulders; MPS runs peak at about 5/3 U (the seed
    // paper: "maximum velocity around 5 m/s" for U = 3 m/s).
    let mut built = Built::plain(geometry, wall_models, 5.0 / 3.0 * c.velocity);
    let recirculation = recirculation(scene, c, &spec, &built)?;
    let (xc, yc, d) = (spec.cylinder_center.x, spec.cylinder_center.y, spec.diameter);
    let r = 0.5 * d;
    built.forcing = c.perturbation.map(|p| {
        let start = p.start.unwrap_or(recirculation.warm_up.duration);
        RegionForcing {
            min: DVec2::new(xc + r, yc),
            max: DVec2::new(xc + 5.0 * r, yc + d),
            acceleration: DVec2::new(0.0, p.acceleration.unwrap_or(0.2 * c.velocity * c.velocity / d)),
            start,
            end: start + p.duration,
        }
    });
    built.recirculation = Some(recirculation);
    built.motions = bodies
        .iter()
        .enumerate()
        .filter(|(_, b)| !b.motion.is_fixed())
        .map(|(i, b)| {
            let body = ids::FIRST_BODY + i as u32;
            // An elastic body is driven by the force the run reports (`body_force`), not necessarily the
            // pair reaction: see `mps_solver::DrivingForce` for why they differ.
            let force = match c.body_force {
                BodyForceMethod::PairReaction => mps_solver::DrivingForce::PairReaction,
                BodyForceMethod::SurfaceIntegral => mps_solver::DrivingForce::SurfaceIntegral {
                    perimeter: built.geometry.body(body).map_or(0.0, |g| g.segment_lengths.iter().sum()),
                },
            };
            mps_solver::BodyMotion {
                body,
                center: b.center,
                motion: b.motion.rigid_motion(b.reference_length, c.velocity, scene.density),
                force,
            }
        })
        .collect();
    built.bodies = bodies;
    built.tunnel = Some(spec);
    Ok(built)
}

/// One row of `forces.csv`: time, total force, coefficients (over `q D`) and probe pressures. Written with
/// six decimals for the time and six significant digits (scientific) for the rest.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ForceRow {
    /// Time (s).
    #[serde(serialize_with = "fixed6")]
    pub time: f64,
    /// Total streamwise force (N/m).
    #[serde(serialize_with = "exp6")]
    pub fx: f64,
    /// Total transverse force (N/m).
    #[serde(serialize_with = "exp6")]
    pub fy: f64,
    /// Drag coefficient.
    #[serde(serialize_with = "exp6")]
    pub cd: f64,
    /// Lift coefficient.
    #[serde(serialize_with = "exp6")]
    pub cl: f64,
    /// Pressure drag coefficient.
    #[serde(serialize_with = "exp6")]
    pub cd_pressure: f64,
    /// Viscous drag coefficient.
    #[serde(serialize_with = "exp6")]
    pub cd_viscous: f64,
    /// Pressure lift coefficient.
    #[serde(serialize_with = "exp6")]
    pub cl_pressure: f64,
    /// Viscous lift coefficient.
    #[serde(serialize_with = "exp6")]
    pub cl_viscous: f64,
    /// Base pressure (Pa).
    #[serde(serialize_with = "exp6")]
    pub p_base: f64,
    /// Front pressure (Pa).
    #[serde(serialize_with = "exp6")]
    pub p_front: f64,
    /// Free-stream reference pressure (Pa).
    #[serde(serialize_with = "exp6")]
    pub p_reference: f64,
    /// Collision drag coefficient (absent, read as zero, in files from before it was recorded).
    #[serde(serialize_with = "exp6", default)]
    pub cd_collision: f64,
    /// Collision lift coefficient (idem).
    #[serde(serialize_with = "exp6", default)]
    pub cl_collision: f64,
}

impl ForceRow {
    /// Header of `forces.csv` (the field names).
    pub(crate) const HEADER: &'static str = "time,fx,fy,cd,cl,cd_pressure,cd_viscous,cl_pressure,cl_viscous,p_base,\
                                      p_front,p_reference,cd_collision,cl_collision";

    /// The values in the order of `ForceRow::HEADER`, at full precision.
    pub fn values(&self) -> [f64; 14] {
        [
            self.time,
            self.fx,
            self.fy,
            self.cd,
            self.cl,
            self.cd_pressure,
            self.cd_viscous,
            self.cl_pressure,
            self.cl_viscous,
            self.p_base,
            self.p_front,
            self.p_reference,
            self.cd_collision,
            self.cl_collision,
        ]
    }

    /// Writes the row as one CSV line.
    pub fn write<W: Write>(&self, w: &mut csv::Writer<W>) -> std::io::Result<()> {
        w.serialize(self).map_err(std::io::Error::other)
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
    /// The stopping rule's running estimates (`setup.stop_when_converged`), one per check; empty without
    /// the rule. Kept in the checkpoint so a resumed run stops at the same step.
    #[serde(default)]
    settling: Vec<SettlingCheck>,
    /// The rule's verdict at the newest check.
    #[serde(default)]
    settling_verdict: Option<SettlingVerdict>,
    /// How the body force is evaluated (absent in checkpoints from before the choice: the surface integral).
    #[serde(default)]
    body_force: BodyForceMethod,
    /// The momentum budget terms, per step.
    #[serde(default)]
    budget: BudgetHistory,
    /// The stream and wake sampler (absent in checkpoints from before it: no stream metrics then).
    #[serde(default)]
    stream: Option<StreamSampler>,
    /// Name and shape of the first body (absent in checkpoints from before body lists: the cylinder).
    #[serde(default)]
    label: BodyLabel,
    /// The further bodies of a multi-body scene, in scene order (absent or empty with one body).
    #[serde(default)]
    others: Vec<BodyHistory>,
    /// The moving bodies' pose histories, in scene order (absent or empty without moving bodies).
    #[serde(default)]
    motions: Vec<MotionHistory>,
}

/// The stream sampler of a tunnel with a conditioner: the sections' core leaves out the kernel's reach
/// from each wall (where the wall particles enter the operators).
fn stream_sampler(
    scene: &Scene,
    spec: &TunnelSpec,
    built: &Built,
    analysis_start: f64,
) -> Option<StreamSampler> {
    let conditioner = built.recirculation?.conditioner;
    let margin = mps_core::ReferenceConstants::from_lattice(scene.spacing, scene.kernel).max_radius();
    StreamSampler::new(spec, conditioner.end(), margin, analysis_start).ok()
}

/// The figures of a cylinder run.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct CylinderMetrics {
    /// Fluid particles inside the body's wall layer at the end (an invariant: zero).
    pub fluid_inside_body: usize,
    /// Kinematic viscosity (m^2/s).
    pub viscosity: f64,
    /// Diameter (m).
    pub diameter: f64,
    /// Stream speed (m/s).
    pub velocity: f64,
    /// The recirculation's mean streamwise force on the fluid over the analysis window (the conditioner's, or
    /// the warm-up's uniform acceleration while warming up), as a drag coefficient.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cd_conditioner: Option<f64>,
    /// The side walls' mean streamwise force over the analysis window (exact reaction of the pair terms
    /// plus collisions), as a drag coefficient.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cd_side_walls: Option<f64>,
    /// `(cd_conditioner - body drag - cd_side_walls) / cd_conditioner` with the body drag as reported
    /// (the mean of `forces.csv`'s `cd` over the window).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub momentum_imbalance: Option<f64>,
    /// Every term of the momentum budget ([`MomentumBudget`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub momentum_budget: Option<MomentumBudget>,
    /// Smallest distance of a fluid centre from the surface at the end (l0; negative inside).
    pub closest_approach_to_body: f64,
    /// The stopping rule's verdict at its newest check (runs with `setup.stop_when_converged`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub settling: Option<SettlingVerdict>,
    /// The force analysis.
    #[serde(flatten)]
    pub analysis: CylinderAnalysis,
    /// The stream the body saw and its wake bubble (absent when no sample fell into the analysis window).
    #[serde(flatten)]
    pub stream: Option<StreamMetrics>,
    /// The integral conditioner law's raise of the target at the end (m/s; absent for the paper's law).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub conditioner_target_raise: Option<f64>,
    /// Every body's figures, in scene order, each on its own reference length: the first repeats the
    /// top-level figures (absent in summaries from before body lists, which rewrite unchanged).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub bodies: Vec<BodyMetrics>,
}

/// What [`CylinderObserver::replay_settling`] found: the stopping rule applied afterwards to a recorded
/// history (`mps-driver analyse --until-converged`).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SettlingReplay {
    /// The time at which the rule would have stopped the run (s); `None` if it never settled.
    pub stopped_at: Option<f64>,
    /// Samples up to the stop (all of them if it never settled).
    pub samples_used: usize,
    /// Samples recorded.
    pub samples: usize,
    /// The rule's verdict at its last check.
    pub verdict: Option<SettlingVerdict>,
    /// The analysis of the samples up to the stop.
    pub analysis: CylinderAnalysis,
    /// Every elastic body's settled response up to the stop, by name (absent without one).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub settled: Vec<(String, mps_analysis::SettledAmplitude)>,
}

/// `analysis.json` of `mps-driver analyse`: the analysis of a run's `forces.csv`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ForcesAnalysis {
    /// The analysis.
    #[serde(flatten)]
    pub analysis: CylinderAnalysis,
    /// Rows read.
    pub rows: usize,
    /// With `--until-converged`: where the stopping rule would have stopped the run, and the analysis
    /// up to there.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub settling_replay: Option<SettlingReplay>,
    /// The further bodies of a multi-body run, by name, each on its own reference length (absent with one
    /// body).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub bodies: Vec<(String, CylinderAnalysis)>,
    /// The lock-in reading of every body in prescribed harmonic motion, by name (absent without one).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub lock_in: Vec<(String, mps_analysis::LockIn)>,
    /// Every elastic body's settled response over the analysis window, by name (absent without one, or
    /// while the window's late half holds too few cycles).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub settled: Vec<(String, mps_analysis::SettledAmplitude)>,
}

impl CylinderObserver {
    /// The observer of a cylinder scene.
    pub fn new(scene: &Scene, c: &CylinderSetup, built: &Built) -> Self {
        let spec = built.tunnel.unwrap_or_else(|| tunnel_spec(scene, c));
        let body = built.geometry.body(ids::FIRST_BODY).expect("the tunnel has its cylinder");
        let warm_up = built.recirculation.map(|r| r.warm_up.duration).unwrap_or(0.0);
        let d = spec.diameter;
        let analysis_start = c.analysis_start.unwrap_or(warm_up + 15.0 * d / c.velocity);
        let others = built.bodies.iter().enumerate().skip(1).filter_map(|(i, b)| {
            let info = built.geometry.body(ids::FIRST_BODY + i as u32)?;
            Some(BodyHistory::new(b, info, spec.height))
        });
        Self {
            body: ids::FIRST_BODY,
            center: spec.cylinder_center,
            perimeter: body.segment_lengths.iter().sum(),
            diameter: d,
            velocity: c.velocity,
            density: scene.density,
            viscosity: scene.viscosity,
            blockage: spec.blockage(),
            base_point: body.base_point,
            front_point: body.front_point,
            // Free-stream reference: 3 D upstream of the centre on the centre line, where potential flow
            // gives Cp = 1 - (1 - (R/x)^2)^2 = 0.055.
            reference_point: spec.cylinder_center - DVec2::new(3.0 * d, 0.0),
            analysis_start,
            time: Vec::new(),
            force_pressure: Vec::new(),
            force_viscous: Vec::new(),
            base_pressure: Vec::new(),
            front_pressure: Vec::new(),
            reference_pressure: Vec::new(),
            conditioner_force: Vec::new(),
            force_collision: Vec::new(),
            settling: Vec::new(),
            settling_verdict: None,
            body_force: c.body_force,
            budget: BudgetHistory::default(),
            stream: stream_sampler(scene, &spec, built, analysis_start),
            label: built.bodies.first().map(BodyLabel::of).unwrap_or_default(),
            others: others.collect(),
            motions: built
                .bodies
                .iter()
                .enumerate()
                .filter(|(_, b)| !b.motion.is_fixed())
                .map(|(i, b)| {
                    MotionHistory::new(
                        &b.name,
                        ids::FIRST_BODY + i as u32,
                        &b.motion,
                        b.reference_length,
                        c.velocity,
                    )
                })
                .collect(),
        }
    }

    /// The bodies the step tracks for this observer: the first body and the side walls, and a second
    /// body when there is one (the reaction pass holds four; further bodies have no collision part).
    pub(super) fn tracked_bodies(&self) -> &'static [u32] {
        if self.others.is_empty() {
            &super::budget::TUNNEL_TRACKED
        } else {
            &super::budget::TUNNEL_TRACKED_TWO
        }
    }

    /// Header of `forces.csv`: the first body's columns, then `NAME_COLUMN` for each further body.
    pub(super) fn csv_header(&self) -> String {
        let mut header = ForceRow::HEADER.to_string();
        for o in &self.others {
            for column in BODY_COLUMNS {
                header.push_str(&format!(",{}_{column}", o.name()));
            }
        }
        for m in &self.motions {
            for column in MOTION_COLUMNS {
                header.push_str(&format!(",{}_{column}", m.name));
            }
        }
        header
    }

    /// The last row at full precision, in the header's order, into `out` (cleared first).
    pub(super) fn last_values(&self, out: &mut Vec<f64>) {
        out.clear();
        out.extend(self.last_row().values());
        let (k, q) = (self.time.len() - 1, self.dynamic_pressure());
        self.others.iter().for_each(|o| o.row_into(k, q, out));
        self.motions.iter().for_each(|m| m.row_into(k, out));
    }

    /// Writes the last row of `forces.csv`: the first body's [`ForceRow`] as ever, then the further bodies'
    /// columns in the same six-significant-digit format.
    pub(super) fn write_last_row<W: Write>(&self, w: &mut csv::Writer<W>) -> std::io::Result<()> {
        if self.others.is_empty() && self.motions.is_empty() {
            return self.last_row().write(w);
        }
        let mut values = Vec::with_capacity(14 + BODY_COLUMNS.len() * self.others.len());
        self.last_values(&mut values);
        let mut field = String::with_capacity(16);
        for (k, v) in values.iter().enumerate() {
            field.clear();
            if k == 0 {
                std::fmt::Write::write_fmt(&mut field, format_args!("{v:.6}"))
                    .map_err(std::io::Error::other)?;
            } else {
                std::fmt::Write::write_fmt(&mut field, format_args!("{v:.6e}"))
                    .map_err(std::io::Error::other)?;
            }
            w.write_field(&field).map_err(std::io::Error::other)?;
        }
        w.write_record(None::<&[u8]>).map_err(std::io::Error::other)
    }

    /// After a step: when a check of `rule` is due ([`SettlingRule::check_due`]) and the analysis window
    /// has begun, analyses the history so far, records the estimate and returns the rule's verdict.
    pub(super) fn settling_check(&mut self, rule: &SettlingRule) -> Option<SettlingVerdict> {
        self.settling_check_at(self.time.len(), rule)
    }

    /// [`CylinderObserver::settling_check`] as it was after the first `n` samples.
    fn settling_check_at(&mut self, n: usize, rule: &SettlingRule) -> Option<SettlingVerdict> {
        let (previous, now) = (*self.time.get(n.checked_sub(2)?)?, *self.time.get(n - 1)?);
        if now < self.analysis_start || !SettlingRule::check_due(previous, now, self.diameter, self.velocity)
        {
            return None;
        }
        let c = self.analysis_of(n).coefficients?;
        let window = self.window_of(n);
        let amplitudes = self
            .motions
            .iter()
            .filter(|m| m.is_elastic())
            .map(|m| m.settled_amplitude(&self.time, window.clone()).map(|s| s.amplitude))
            .collect();
        self.settling.push(SettlingCheck {
            time: now,
            window: now - self.analysis_start,
            wake: c.wake.shedding,
            strouhal: c.wake.strouhal,
            cycles: c.wake.shedding_cycles.unwrap_or(0.0),
            cd_mean: c.cd_mean,
            amplitudes,
        });
        let verdict = rule.verdict(&self.settling, self.diameter, self.velocity);
        self.settling_verdict = Some(verdict);
        Some(verdict)
    }

    /// `stream_profile.csv`, once the sampler has a sample.
    pub(super) fn stream_profile_csv(&self) -> Option<String> {
        self.stream.as_ref()?.profile_csv()
    }

    /// Body id of the cylinder.
    pub fn body(&self) -> u32 {
        self.body
    }

    fn flow(&self) -> CylinderFlow {
        CylinderFlow {
            diameter: self.diameter,
            velocity: self.velocity,
            density: self.density,
            viscosity: self.viscosity,
            blockage: self.blockage,
            analysis_start: self.analysis_start,
        }
    }

    fn dynamic_pressure(&self) -> f64 {
        self.flow().dynamic_pressure()
    }

    pub(super) fn observe(&mut self, sim: &Simulation) {
        let f = match self.body_force {
            BodyForceMethod::SurfaceIntegral => body_force(sim, self.body, self.perimeter),
            BodyForceMethod::PairReaction => sim.reaction_forces().first().copied().unwrap_or_default(),
        };
        self.budget.observe(sim, self.time.len());
        self.time.push(sim.time);
        self.force_pressure.push(f.pressure);
        self.force_viscous.push(f.viscous);
        self.base_pressure.push(sim.probe_pressure(self.base_point));
        self.front_pressure.push(sim.probe_pressure(self.front_point));
        self.reference_pressure.push(sim.probe_pressure(self.reference_point));
        // A history restored from an older checkpoint lacks these series: pad them to the same length.
        self.conditioner_force.resize(self.time.len() - 1, 0.0);
        self.force_collision.resize(self.time.len() - 1, DVec2::ZERO);
        self.conditioner_force.push(sim.conditioner_force());
        let k = sim.tracked_bodies().iter().position(|&b| b == self.body);
        self.force_collision.push(k.map_or(DVec2::ZERO, |k| sim.collision_forces()[k]));
        if let Some(s) = self.stream.as_mut() {
            s.observe(sim);
        }
        let method = self.body_force;
        self.others.iter_mut().for_each(|o| o.observe(sim, method));
        self.motions.iter_mut().for_each(|m| m.observe(sim));
    }

    /// The row of history index `k`.
    fn row(&self, k: usize) -> ForceRow {
        let scale = 1.0 / (self.dynamic_pressure() * self.diameter);
        let (p, v, c) = (self.force_pressure[k], self.force_viscous[k], self.collision(k));
        let total = p + v + c;
        ForceRow {
            time: self.time[k],
            fx: total.x,
            fy: total.y,
            cd: total.x * scale,
            cl: total.y * scale,
            cd_pressure: p.x * scale,
            cd_viscous: v.x * scale,
            cl_pressure: p.y * scale,
            cl_viscous: v.y * scale,
            p_base: self.base_pressure[k],
            p_front: self.front_pressure[k],
            p_reference: self.reference_pressure[k],
            cd_collision: c.x * scale,
            cl_collision: c.y * scale,
        }
    }

    /// The last observed row.
    pub(super) fn last_row(&self) -> ForceRow {
        self.row(self.time.len() - 1)
    }

    /// Collision force at history index `k` (zero for histories from before it was recorded).
    fn collision(&self, k: usize) -> DVec2 {
        self.force_collision.get(k).copied().unwrap_or(DVec2::ZERO)
    }

    /// Fluid particles that have passed the cylinder's wall-particle layer (closer to the centre than
    /// `R - l0/2`, where the wall particles sit): an invariant, must stay zero. Fluid centres between the
    /// wall layer and the nominal surface `R` are allowed (the collision distance is 0.5 l0).
    fn fluid_inside_body(&self, sim: &Simulation) -> usize {
        let pose = sim.body_pose(self.body).unwrap_or_default();
        if let Some(shape) = self.label.shape.as_ref().filter(|s| s.as_circle().is_none()) {
            return fluid_against(sim, shape, self.center, pose).0;
        }
        let p = &sim.particles;
        let limit = 0.5 * self.diameter - 0.5 * sim.constants().spacing;
        let center = self.center + pose.displacement;
        (0..p.len())
            .filter(|&i| {
                p.kind[i] == ParticleKind::Fluid
                    && sim.domain().minimum_image(p.position[i] - center).length() < limit
            })
            .count()
    }

    /// Smallest distance of a fluid centre from the nominal surface, in spacings (negative inside).
    fn closest_approach(&self, sim: &Simulation) -> f64 {
        let pose = sim.body_pose(self.body).unwrap_or_default();
        if let Some(shape) = self.label.shape.as_ref().filter(|s| s.as_circle().is_none()) {
            return fluid_against(sim, shape, self.center, pose).1;
        }
        let p = &sim.particles;
        let center = self.center + pose.displacement;
        (0..p.len())
            .filter(|&i| p.kind[i] == ParticleKind::Fluid)
            .map(|i| sim.domain().minimum_image(p.position[i] - center).length() - 0.5 * self.diameter)
            .fold(f64::INFINITY, f64::min)
            / sim.constants().spacing
    }

    pub(super) fn metrics(&self, sim: &Simulation) -> CylinderMetrics {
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
        let cd_conditioner = (!window.is_empty()).then(|| {
            let mean = window.iter().sum::<f64>() / window.len() as f64;
            mean / (self.dynamic_pressure() * self.diameter)
        });
        let budget = self.momentum_budget();
        let analysis = self.analysis();
        let stream = self
            .stream
            .as_ref()
            .and_then(|s| s.metrics(analysis.coefficients.as_ref(), self.velocity, analysis.blockage));
        let fluid_inside_body = self.fluid_inside_body(sim);
        let closest_approach_to_body = self.closest_approach(sim);
        let mut bodies = vec![BodyMetrics {
            name: self.label.name.clone(),
            shape: self.label.kind.clone(),
            reference_length: self.diameter,
            center: self.center,
            fluid_inside_body,
            closest_approach_to_body,
            analysis: analysis.clone(),
            motion: None,
        }];
        let flow = self.flow();
        bodies.extend(self.others.iter().map(|o| {
            let analysis = o.analysis(&flow, &self.time, &self.reference_pressure);
            o.metrics(sim, analysis)
        }));
        let ids = std::iter::once(self.body).chain(self.others.iter().map(BodyHistory::id));
        for (b, id) in bodies.iter_mut().zip(ids) {
            let Some(m) = self.motions.iter().find(|m| m.id == id) else { continue };
            let strouhal = b.analysis.coefficients.as_ref().and_then(|c| c.wake.strouhal);
            let lift = self.lift_of(id);
            b.motion = Some(m.metrics(&self.time, self.window(), strouhal, &lift, self.velocity, sim));
        }
        CylinderMetrics {
            fluid_inside_body,
            viscosity: self.viscosity,
            diameter: self.diameter,
            velocity: self.velocity,
            cd_conditioner,
            cd_side_walls: self
                .budget
                .side_walls(self.window(), 1.0 / (self.dynamic_pressure() * self.diameter)),
            momentum_imbalance: budget.map(|b| b.imbalance_reported),
            momentum_budget: budget,
            closest_approach_to_body,
            settling: self.settling_verdict,
            analysis,
            stream,
            conditioner_target_raise: sim
                .recirculation()
                .filter(|r| r.conditioner.integral_gain().is_some())
                .map(|r| r.state().target_raise),
            bodies,
        }
    }

    /// Indices of the history in the analysis window.
    fn window(&self) -> std::ops::Range<usize> {
        self.window_of(self.time.len())
    }

    /// The analysis window's samples among the first `n`.
    fn window_of(&self, n: usize) -> std::ops::Range<usize> {
        let n = n.min(self.time.len());
        self.time[..n].partition_point(|t| *t < self.analysis_start)..n
    }

    /// The momentum budget over the analysis window ([`super::budget`]).
    fn momentum_budget(&self) -> Option<MomentumBudget> {
        let n = self.time.len();
        let conditioner: Vec<f64> =
            (0..n).map(|k| self.conditioner_force.get(k).copied().unwrap_or(0.0)).collect();
        let body_collision: Vec<f64> = (0..n).map(|k| self.collision(k).x).collect();
        let reported: Vec<f64> =
            (0..n).map(|k| (self.force_pressure[k] + self.force_viscous[k] + self.collision(k)).x).collect();
        let series =
            BudgetSeries { conditioner: &conditioner, body_collision: &body_collision, reported: &reported };
        self.budget.budget(
            self.window(),
            &self.time,
            &series,
            1.0 / (self.dynamic_pressure() * self.diameter),
        )
    }

    /// Refills the history from a run's `forces.csv` (for re-analysis without rerunning). Files from
    /// before the collision columns (12 columns) read with a zero collision part; a multi-body file has
    /// the further bodies' columns after the first body's. Returns the rows.
    pub fn load_forces_csv(&mut self, text: &str) -> Result<usize, String> {
        let header = text.lines().next().ok_or("forces.csv is empty")?.trim();
        let expected = self.csv_header();
        let first: String = header
            .split(',')
            .take(if self.others.is_empty() && self.motions.is_empty() { usize::MAX } else { 14 })
            .collect::<Vec<_>>()
            .join(",");
        let first = first.as_str();
        let known = header == expected
            || (self.others.is_empty()
                && ForceRow::HEADER.starts_with(first)
                && first.split(',').count() == 12);
        if !known {
            return Err(format!("unexpected forces.csv header: {header} (expected {expected})"));
        }
        let columns = first.split(',').count();
        let q = self.dynamic_pressure();
        let scale = q * self.diameter;
        let mut reader = csv::ReaderBuilder::new().trim(csv::Trim::All).from_reader(text.as_bytes());
        let names = csv::StringRecord::from(first.split(',').collect::<Vec<_>>());
        let mut extra = Vec::with_capacity(BODY_COLUMNS.len());
        for (n, record) in reader.records().enumerate() {
            let line = n + 2;
            let record = record.map_err(|e| format!("forces.csv line {line}: {e}"))?;
            let head = csv::StringRecord::from(record.iter().take(columns).collect::<Vec<_>>());
            let r: ForceRow =
                head.deserialize(Some(&names)).map_err(|e| format!("forces.csv line {line}: {e}"))?;
            self.time.push(r.time);
            self.force_pressure.push(DVec2::new(r.cd_pressure, r.cl_pressure) * scale);
            self.force_viscous.push(DVec2::new(r.cd_viscous, r.cl_viscous) * scale);
            self.base_pressure.push(r.p_base);
            self.front_pressure.push(r.p_front);
            self.reference_pressure.push(r.p_reference);
            self.force_collision.push(DVec2::new(r.cd_collision, r.cl_collision) * scale);
            let mut fields = record.iter().skip(columns);
            for o in &mut self.others {
                extra.clear();
                for f in fields.by_ref().take(BODY_COLUMNS.len()) {
                    extra.push(f.parse::<f64>().map_err(|e| format!("forces.csv line {line}: {f:?}: {e}"))?);
                }
                if extra.len() < BODY_COLUMNS.len() {
                    return Err(format!("forces.csv line {line}: too few columns for body {:?}", o.name()));
                }
                o.push_row(&extra, q);
            }
            for m in &mut self.motions {
                extra.clear();
                for f in fields.by_ref().take(MOTION_COLUMNS.len()) {
                    extra.push(f.parse::<f64>().map_err(|e| format!("forces.csv line {line}: {f:?}: {e}"))?);
                }
                if extra.len() < MOTION_COLUMNS.len() {
                    return Err(format!(
                        "forces.csv line {line}: too few motion columns for body {:?}",
                        m.name
                    ));
                }
                m.push_row(&extra);
            }
        }
        Ok(self.time.len())
    }

    /// Replays the stopping rule over the recorded history (for example one loaded from `forces.csv`),
    /// as the run would have applied it: where it would have stopped, and the analysis up to there.
    pub fn replay_settling(&mut self, rule: &SettlingRule) -> SettlingReplay {
        self.settling.clear();
        let samples = self.time.len();
        let mut verdict = None;
        for n in 2..=samples {
            if let Some(v) = self.settling_check_at(n, rule) {
                verdict = Some(v);
                if v.settled {
                    return SettlingReplay {
                        stopped_at: Some(self.time[n - 1]),
                        samples_used: n,
                        samples,
                        verdict,
                        analysis: self.analysis_of(n),
                        settled: self.settled_amplitudes(n),
                    };
                }
            }
        }
        SettlingReplay {
            stopped_at: None,
            samples_used: samples,
            samples,
            verdict,
            analysis: self.analysis(),
            settled: self.settled_amplitudes(samples),
        }
    }

    /// The analyses of the further bodies of a multi-body run, by name, each on its own reference length.
    pub fn further_analyses(&self) -> Vec<(String, CylinderAnalysis)> {
        let flow = self.flow();
        self.others
            .iter()
            .map(|o| (o.name().to_string(), o.analysis(&flow, &self.time, &self.reference_pressure)))
            .collect()
    }

    /// The force and probe analysis of the recorded history ([`mps_analysis::cylinder_analysis`]).
    pub fn analysis(&self) -> CylinderAnalysis {
        self.analysis_of(self.time.len())
    }

    /// The analysis of the first `n` samples of the history.
    fn analysis_of(&self, n: usize) -> CylinderAnalysis {
        let n = n.min(self.time.len());
        self.force_history().analyse(&self.flow(), &self.time[..n], &self.reference_pressure[..n])
    }

    fn force_history(&self) -> super::body_history::ForceHistory<'_> {
        super::body_history::ForceHistory {
            pressure: &self.force_pressure,
            viscous: &self.force_viscous,
            collision: &self.force_collision,
            base_pressure: &self.base_pressure,
            front_pressure: &self.front_pressure,
        }
    }

    /// The total lift coefficient of body `id` over the whole history, on its own reference length.
    fn lift_of(&self, id: u32) -> Vec<f64> {
        let n = self.time.len();
        if id == self.body {
            return self.force_history().lift_coefficient(&self.flow(), n);
        }
        let flow = self.flow();
        self.others.iter().find(|o| o.id() == id).map_or_else(Vec::new, |o| o.lift_coefficient(&flow, n))
    }

    /// Every elastic body's settled response over the analysis window of the first `n` samples, by name
    /// (the bodies whose late window half holds too few cycles left out).
    pub fn settled_amplitudes(&self, n: usize) -> Vec<(String, mps_analysis::SettledAmplitude)> {
        let window = self.window_of(n);
        self.motions
            .iter()
            .filter_map(|m| Some((m.name.clone(), m.settled_amplitude(&self.time, window.clone())?)))
            .collect()
    }

    /// The lock-in reading of every body in prescribed harmonic motion, by name
    /// ([`mps_analysis::lock_in`] of its lift over the analysis window).
    pub fn lock_in_readings(&self) -> Vec<(String, mps_analysis::LockIn)> {
        self.motions
            .iter()
            .filter_map(|m| {
                Some((m.name.clone(), m.lock_in(&self.time, self.window(), &self.lift_of(m.id))?))
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_row_is_written_in_the_header_order_with_the_fixed_formats() {
        let row = ForceRow { time: 1.5, fx: -2.0, cd: 1.25e-7, cl_collision: 3.0, ..ForceRow::default() };
        let mut w = crate::output::row_writer(Vec::new());
        row.write(&mut w).unwrap();
        let line = String::from_utf8(w.into_inner().unwrap()).unwrap();
        assert_eq!(
            line,
            "1.500000,-2.000000e0,0.000000e0,1.250000e-7,0.000000e0,0.000000e0,0.000000e0,0.000000e0,\
             0.000000e0,0.000000e0,0.000000e0,0.000000e0,0.000000e0,3.000000e0\n"
        );
        // The header names the serialised fields, in order.
        let mut with_header = csv::Writer::from_writer(Vec::new());
        with_header.serialize(row).unwrap();
        let text = String::from_utf8(with_header.into_inner().unwrap()).unwrap();
        assert_eq!(text.lines().next(), Some(ForceRow::HEADER));
    }

    #[test]
    fn rows_read_back_and_old_files_without_collision_columns_read_as_zero() {
        let row =
            ForceRow { time: 0.25, cd_pressure: 1.5, p_base: -3.0, cd_collision: 0.5, ..ForceRow::default() };
        let mut text = format!("{}\n", ForceRow::HEADER);
        let mut w = crate::output::row_writer(Vec::new());
        row.write(&mut w).unwrap();
        text.push_str(std::str::from_utf8(&w.into_inner().unwrap()).unwrap());
        let parsed: Vec<ForceRow> =
            csv::Reader::from_reader(text.as_bytes()).deserialize().collect::<Result<_, _>>().unwrap();
        assert_eq!(parsed, vec![row]);
        let old = "time,fx,fy,cd,cl,cd_pressure,cd_viscous,cl_pressure,cl_viscous,p_base,p_front,p_reference\n\
                   1,2,3,4,5,6,7,8,9,10,11,12\n";
        let parsed: Vec<ForceRow> =
            csv::Reader::from_reader(old.as_bytes()).deserialize().collect::<Result<_, _>>().unwrap();
        assert_eq!((parsed[0].p_reference, parsed[0].cd_collision, parsed[0].cl_collision), (12.0, 0.0, 0.0));
    }

    /// An observer with no history, for a cylinder of D = 1 m in a 3 m/s stream (rho = 1000, Re = 100),
    /// analysed from t = 5 s.
    fn empty_observer() -> CylinderObserver {
        serde_json::from_value(serde_json::json!({
            "body": 0, "center": [0.0, 0.0], "perimeter": 3.0, "diameter": 1.0, "velocity": 3.0,
            "density": 1000.0, "viscosity": 0.03, "blockage": 0.1, "base_point": [0.5, 0.0],
            "front_point": [-0.5, 0.0], "reference_point": [-3.0, 0.0], "analysis_start": 5.0, "time": [],
            "force_pressure": [], "force_viscous": [], "base_pressure": [], "front_pressure": [],
            "reference_pressure": [],
        }))
        .expect("an observer")
    }

    /// The stopping rule reads the observer's own analysis: a clean shedding signal at St = 0.2 (f = 0.6 Hz)
    /// with a constant drag settles once the window holds 8 cycles (13.3 s after the start at 5 s, plus the
    /// 2-cycle span being covered, which it is by then), at a check every 5/6 s; before the window starts
    /// nothing is checked.
    #[test]
    fn the_stopping_rule_stops_a_clean_shedding_record_after_the_minimum_cycles() {
        let mut o = empty_observer();
        let rule = SettlingRule::default();
        let q_d = 0.5 * 1000.0 * 9.0;
        let dt = 0.004;
        let mut stopped = None;
        for k in 0..20_000 {
            let t = k as f64 * dt;
            o.time.push(t);
            let lift = 0.3 * (2.0 * std::f64::consts::PI * 0.6 * t).sin();
            o.force_pressure.push(DVec2::new(1.3, lift) * q_d);
            o.force_viscous.push(DVec2::ZERO);
            o.base_pressure.push(-1000.0);
            o.front_pressure.push(4500.0);
            o.reference_pressure.push(0.0);
            if let Some(v) = o.settling_check(&rule) {
                assert!(t >= 5.0);
                if v.settled {
                    stopped = Some((t, v));
                    break;
                }
            }
        }
        let (t, v) = stopped.expect("a clean signal settles");
        assert!((18.3..20.0).contains(&t), "stopped at {t} s");
        assert!(v.cycles >= 8.0 && v.cd_change.unwrap() <= 0.005 && v.st_change.unwrap() <= 0.005, "{v:?}");
        // Checks fall every 5/6 s from the analysis start on.
        assert!(o.settling.windows(2).all(|w| (w[1].time - w[0].time - 5.0 / 6.0).abs() < 2.0 * dt));
        // Replayed afterwards over the same history, the rule stops at the same sample.
        let live = o.settling.clone();
        let replay = o.replay_settling(&rule);
        assert_eq!((replay.stopped_at, replay.samples_used), (Some(t), o.time.len()));
        assert_eq!(o.settling, live);
        assert_eq!(replay.analysis, o.analysis());
    }
}
