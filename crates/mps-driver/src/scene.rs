//! Scene files: what a run simulates and with which numerical models. RON in `cases/`, every field
//! documented with its unit and default; unknown fields are refused.

use glam::DVec2;
use mps_core::KernelRadii;
use mps_operators::{CollisionModel, WallModel};
pub use mps_solver::{AdaptiveStep, Numerics, PressureModel};
use serde::{Deserialize, Serialize};
use std::path::Path;
use thiserror::Error;

/// Errors while reading or checking a scene.
#[derive(Debug, Error)]
pub enum SceneError {
    /// The file could not be read.
    #[error("cannot read scene {path}: {source}")]
    Io {
        /// Path.
        path: String,
        /// Cause.
        source: std::io::Error,
    },
    /// RON syntax or type error, with line and column.
    #[error("{path}:{line}:{column}: {message}")]
    Parse {
        /// Path.
        path: String,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What is wrong.
        message: String,
    },
    /// A `--set` override could not be applied.
    #[error("--set {assignment}: {message}")]
    Override {
        /// The `path=value` text.
        assignment: String,
        /// What is wrong.
        message: String,
    },
    /// A physically impossible or numerically unstable setting.
    #[error("{field} = {value}: {message}")]
    Invalid {
        /// Dotted path of the field.
        field: String,
        /// The offending value.
        value: String,
        /// The limit and the fix.
        message: String,
    },
}

impl SceneError {
    /// An [`SceneError::Invalid`] for `field` with `value`.
    pub fn invalid(field: &str, value: impl std::fmt::Display, message: impl Into<String>) -> Self {
        SceneError::Invalid { field: field.to_string(), value: value.to_string(), message: message.into() }
    }
}

/// A simulation scene.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Name used in outputs.
    pub name: String,
    /// Initial particle spacing `l0` (m). Required, positive.
    pub spacing: f64,
    /// Fluid density `rho` (kg/m^3). Default 1000.
    #[serde(default = "default_density")]
    pub density: f64,
    /// Kinematic viscosity `nu` (m^2/s). Required, positive.
    pub viscosity: f64,
    /// Gravitational acceleration (m/s^2). Default zero: no gravity term is evaluated.
    #[serde(default)]
    pub gravity: DVec2,
    /// Uniform body acceleration on the fluid (m/s^2), e.g. the driving force of a Poiseuille flow.
    /// Default zero.
    #[serde(default)]
    pub body_force: DVec2,
    /// Time stepping.
    pub time: TimeControl,
    /// What is simulated: geometry, initial state and the figures measured.
    pub setup: Setup,
    /// Influence radii in units of `l0`. Default 2.1 / 2.1 / 3.1.
    #[serde(default)]
    pub kernel: KernelRadii,
    /// Pressure model and solver.
    #[serde(default)]
    pub pressure: PressureModel,
    /// Free-surface detection; `None` (the default) for submerged scenes, where a false surface particle
    /// would put `P = 0` inside the flow.
    #[serde(default)]
    pub free_surface: Option<FreeSurface>,
    /// Collision safety net, with its wall-penetration guard (`penetration_limit`, default 0.5 l0 below the
    /// surface; see `CollisionModel`); `None` (the default) disables both.
    #[serde(default)]
    pub collision: Option<CollisionModel>,
    /// Particle shifting with the velocity correction (`Some(())` for the defaults: coefficient 0.04, cap
    /// 0.1 l0); `None` (the default) disables it. Free-surface particles never shift.
    #[serde(default)]
    pub shifting: Option<mps_operators::ShiftingModel>,
    /// First-order corrected Laplacian in the viscous term: each pair contributes `u_j - u_i - (grad u)_i
    /// r_ij`, with the corrected velocity gradient, so a disordered neighbourhood does not bias the
    /// viscous force. Default false (the paper's Eq. 6). Costs one more neighbour sweep a step.
    #[serde(default)]
    pub corrected_laplacian: bool,
    /// Numerical housekeeping and blow-up limits.
    #[serde(default)]
    pub numerics: Numerics,
    /// Output settings.
    #[serde(default)]
    pub output: OutputSettings,
}

fn default_density() -> f64 {
    1000.0
}

/// Time stepping.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimeControl {
    /// Time step (s). Required, positive; checked against the Courant and viscous limits.
    pub dt: f64,
    /// Simulated end time (s). Required, positive.
    pub end: f64,
    /// Largest accepted Courant number `u dt / l0` for the scene's velocity scale. Default 0.5.
    #[serde(default = "default_courant")]
    pub max_courant: f64,
    /// Largest accepted diffusion number `nu dt / l0^2`. Default 0.25 (the forward-Euler bound of the
    /// lattice Laplacian is lambda / (2 d l0^2) = 0.61; the margin covers disorder).
    #[serde(default = "default_diffusion")]
    pub max_diffusion_number: f64,
    /// Adaptive stepping: `None` (the default) keeps `dt` fixed, as the paper did; `Some(())` takes each
    /// step as the largest one the limits below allow, with `dt` as the upper bound.
    #[serde(default)]
    pub adaptive: Option<AdaptiveStep>,
}

fn default_courant() -> f64 {
    0.5
}
fn default_diffusion() -> f64 {
    0.25
}

/// Free-surface detection by the number-density threshold.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FreeSurface {
    /// A fluid or wall particle with `n* < threshold n0` is a surface particle (`P = 0`). Default 0.97.
    pub threshold: f64,
}

impl Default for FreeSurface {
    fn default() -> Self {
        Self { threshold: 0.97 }
    }
}

/// Output settings.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OutputSettings {
    /// Write a row of `series.csv` every this many steps. Default 1.
    pub series_every: usize,
    /// Flush the outputs every this many steps. Default 100.
    pub flush_every: usize,
    /// Write a ParaView particle frame (`frames/particles_STEP.vtp`, listed in `particles.pvd`) every this
    /// many steps, plus the initial and the final state (also after a failure: the last frame is then the
    /// diagnostic state). Default 0: no frames (a 26k-particle frame is about 3 MB).
    pub frames_every: usize,
    /// Write `checkpoint.json` (atomically: temporary file, then rename) every this many steps and at the
    /// end, so that `mps-driver run --resume DIR` can continue a killed run with bit-identical results.
    /// Default 1000; 0 for none.
    pub checkpoint_every: usize,
    /// Write the MCAP recording `recording.mcap` for Foxglove: run metadata, the solver statistics and the
    /// setup's time series (forces and probes) every step, and particle point clouds (see
    /// `recording_frames_every`). Its chunks are flushed with the other outputs (`flush_every`, every
    /// particle frame and every checkpoint), so a killed run leaves a file readable up to the last flush.
    /// Default true.
    pub recording: bool,
    /// Particle point clouds in the recording every this many steps, plus the initial and the final state.
    /// Default 100 (about 40 bytes a particle before compression); 0 for time series only.
    pub recording_frames_every: usize,
}

impl Default for OutputSettings {
    fn default() -> Self {
        Self {
            series_every: 1,
            flush_every: 100,
            frames_every: 0,
            checkpoint_every: 1000,
            recording: true,
            recording_frames_every: 100,
        }
    }
}

/// What is simulated.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[allow(clippy::large_enum_variant, reason = "one scene per run, built once: its size is irrelevant")]
pub enum Setup {
    /// A still water column in an open-top tank under gravity (needs `gravity` and `free_surface`).
    /// Metric `bottom_pressure_error`.
    Hydrostatic(HydrostaticSetup),
    /// A water column collapsing on the dry floor of a tank, the dam break of Martin & Moyce (1952) (needs
    /// `gravity` and `free_surface`). Metric `surge_front` against the experiment's leading edge.
    DamBreak(DamBreakSetup),
    /// Flow between two plates driven by `body_force`, periodic in x, from rest. Metric
    /// `velocity_l2_error` against the transient series solution.
    Poiseuille(PoiseuilleSetup),
    /// Start-up plane Couette flow: fluid at rest between plates, the top one moving at `wall_speed` from
    /// the start, periodic in x. Metrics `velocity_l2_error` and `wall_shear_error` against the series.
    Couette(CouetteSetup),
    /// Decaying shear wave `u = U sin(2 pi y / L)` in a doubly periodic box. Metric `decay_rate_error`.
    ShearWave(ShearWaveSetup),
    /// The 2-D Taylor-Green vortex `u = -U cos(2 pi x / L) sin(2 pi y / L)`, `v = U sin(2 pi x / L)
    /// cos(2 pi y / L)` in a doubly periodic box, the stabilisation benchmark. Metric `decay_rate_error` of
    /// the kinetic energy against `16 pi^2 nu / L^2`, fitted over the first e-fold of the amplitude.
    TaylorGreen(ShearWaveSetup),
    /// Flow past a fixed circular cylinder in a recirculation tunnel (seed paper sections 3-4). Metrics
    /// `strouhal`, `cd_mean`, `cl_rms`, `cl_amplitude`, the pressure and viscous drag parts and the base
    /// pressure.
    Cylinder(CylinderSetup),
}

/// The tunnel around the cylinder.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Tunnel {
    /// The seed paper's closed channel, inferred from Table 1: 14.8 m x 4.2 m, cylinder at (5.5, 2.1),
    /// blockage 0.238 (see `mps_geometry::TunnelSpec::paper`).
    Paper,
    /// Low-blockage tunnel: 20 m x 10 m, cylinder at (6, 5), blockage 0.1.
    Open,
    /// Any channel.
    Custom {
        /// Period in x (m), a multiple of `spacing`.
        length: f64,
        /// Wall-to-wall height (m), a multiple of `spacing`.
        height: f64,
        /// Cylinder centre (m).
        center: DVec2,
    },
}

/// Side (top and bottom) wall treatment of the tunnel.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum SideWalls {
    /// No shear: no boundary layer grows against the uniform stream (default).
    #[default]
    FreeSlip,
    /// No-slip walls moving with the stream at `U`: no shear against the uniform stream either, and the
    /// confinement of a towing tank.
    CoMoving,
    /// Fixed no-slip walls (a closed channel with growing boundary layers).
    NoSlip,
}

/// A transverse push in the near wake that breaks the symmetry of the start so that shedding begins within
/// a few `D/U` instead of tens. It acts on the fluid in `[xc + D/2, xc + 5D/2] x [yc, yc + D]` (upper half
/// only) for `duration` seconds from `start`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Perturbation {
    /// Start time (s). Default: the end of the warm-up.
    #[serde(default)]
    pub start: Option<f64>,
    /// Duration (s). Default 1.
    #[serde(default = "one")]
    pub duration: f64,
    /// Transverse acceleration (m/s^2). Default `0.2 U^2 / D`.
    #[serde(default)]
    pub acceleration: Option<f64>,
}

/// Flow past a circular cylinder.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CylinderSetup {
    /// The tunnel. Default `Paper`.
    #[serde(default = "default_tunnel")]
    pub tunnel: Tunnel,
    /// Cylinder diameter `D` (m). Default 1.
    #[serde(default = "one")]
    pub diameter: f64,
    /// Free-stream speed `U` (m/s): the conditioner's target and the warm-up cap. Default 3. `Re = U D /
    /// viscosity`.
    #[serde(default = "three")]
    pub velocity: f64,
    /// How the cylinder's particles are laid. Default lattice cut (as the paper's code).
    #[serde(default)]
    pub construction: mps_geometry::BodyConstruction,
    /// Tunnel side walls. Default `FreeSlip`.
    #[serde(default)]
    pub side_walls: SideWalls,
    /// Wall-velocity model of the cylinder surface. Default `NoSlip`.
    #[serde(default)]
    pub body_wall: WallModel,
    /// Flow conditioner and warm-up (paper Eqs. 10-13, section 3.3). The target profile defaults to a
    /// uniform 3 m/s; keep it equal to `velocity`.
    pub recirculation: mps_conditioner::RecirculationConfig,
    /// Symmetry-breaking push; `None` (default) starts symmetric as the paper did.
    #[serde(default)]
    pub perturbation: Option<Perturbation>,
    /// Start of the force analysis (s): everything before is transient. Default: the warm-up duration plus
    /// `15 D / U`.
    #[serde(default)]
    pub analysis_start: Option<f64>,
    /// Stop the run once its Strouhal number and mean drag (and every elastic body's settled amplitude)
    /// have settled ([`mps_analysis::SettlingRule`]: at least `min_cycles` shedding cycles in the analysis
    /// window, and the estimates within `tolerance` over the last `settled_cycles` cycles); `time.end` stays the
    /// longest the run may last. `None` (default) runs to `time.end`; `mps-driver run --until-converged`
    /// sets `Some(())`, all defaults. Why a run stopped is `stop_reason` in `summary.json`.
    #[serde(default)]
    pub stop_when_converged: Option<mps_analysis::SettlingRule>,
    /// How the body force is evaluated. Default `SurfaceIntegral` (docs/validation.md, "Momentum budget",
    /// for the measurement behind the choice). An elastically mounted body is driven by the same force.
    #[serde(default)]
    pub body_force: crate::setups::BodyForceMethod,
    /// The bodies in the tunnel, each with a name, a shape and a placement, for example `[(name: "riser",
    /// shape: Circle(diameter: 1.0), center: (5.5, 2.1))]`. Default empty: one circle of `diameter` at the
    /// tunnel's cylinder centre, named `cylinder`, as before the list existed. With a list, `diameter` and
    /// the centre of a `Custom` tunnel are unused: the first body stands in for the cylinder (its reference
    /// length is the `D` of the Reynolds number, the perturbation, the analysis start and the top-level
    /// metrics, its centre the wake sampler's), and `construction` and `body_wall` apply to every body.
    /// Every body has its own columns in `forces.csv` and its entry in `metrics.bodies`.
    #[serde(default)]
    pub bodies: Vec<crate::setups::BodySpec>,
}

impl CylinderSetup {
    /// The `D` of the setup: the first body's reference length (`setup.diameter` without a body list).
    pub fn reference_length(&self, scene: &Scene) -> Result<f64, SceneError> {
        let spec = crate::setups::tunnel_spec(scene, self);
        Ok(crate::setups::placed_bodies(self, &spec)?[0].reference_length)
    }
}

fn default_tunnel() -> Tunnel {
    Tunnel::Paper
}
fn three() -> f64 {
    3.0
}

/// Hydrostatic tank.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HydrostaticSetup {
    /// Inner tank width (m), a multiple of `spacing`.
    pub width: f64,
    /// Water depth `H` (m), a multiple of `spacing`.
    pub depth: f64,
    /// Side-wall height (m), a multiple of `spacing`, at least `depth`. Default `depth + 4 spacing`.
    #[serde(default)]
    pub wall_height: Option<f64>,
    /// Start of the averaging window (s): the pressure is averaged from here to the end. Default 1.0.
    #[serde(default = "one")]
    pub settle_time: f64,
    /// A fixed cylinder held in the water (the buoyancy check of the force evaluation); `None` (default)
    /// for the plain column. Metric `buoyancy_error` against `rho g pi D^2 / 4`.
    #[serde(default)]
    pub cylinder: Option<SubmergedCylinder>,
}

/// A water column of width `a` against the left wall of a tank, released from rest (Martin & Moyce 1952;
/// Koshizuka & Oka 1996 for MPS). The tank's bottom surface is y = 0 and its left wall surface x = 0.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DamBreakSetup {
    /// Column width `a` (m), a multiple of `spacing`. Required.
    pub column_width: f64,
    /// Column height (m), a multiple of `spacing`. Default `2 a`: the experiment's `n^2 = 2` column, the
    /// one its measured front (`mps_analysis::MARTIN_MOYCE_SURGE`) belongs to.
    #[serde(default)]
    pub column_height: Option<f64>,
    /// Inner tank width (m), a multiple of `spacing`, more than `a`. Default `4 a` (Koshizuka & Oka's tank):
    /// the front meets the far wall at `Z = 4`, after the first four measured points.
    #[serde(default)]
    pub tank_width: Option<f64>,
    /// Side-wall height (m), a multiple of `spacing`, at least the column height. Default twice the column
    /// height, so that the run-up on the far wall after the impact stays inside the walls.
    #[serde(default)]
    pub wall_height: Option<f64>,
}

impl DamBreakSetup {
    /// Column height (m).
    pub fn height(&self) -> f64 {
        self.column_height.unwrap_or(2.0 * self.column_width)
    }
    /// Inner tank width (m).
    pub fn tank(&self) -> f64 {
        self.tank_width.unwrap_or(4.0 * self.column_width)
    }
    /// Side-wall height (m).
    pub fn walls(&self) -> f64 {
        self.wall_height.unwrap_or(2.0 * self.height())
    }
}

/// A cylinder held at rest in the tank.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SubmergedCylinder {
    /// Centre (m); the tank's bottom surface is y = 0 and its left wall surface x = 0.
    pub center: DVec2,
    /// Diameter (m).
    pub diameter: f64,
    /// How its particles are laid. Default lattice cut.
    #[serde(default)]
    pub construction: mps_geometry::BodyConstruction,
}

fn one() -> f64 {
    1.0
}

/// Body-force-driven Poiseuille flow.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoiseuilleSetup {
    /// Distance between the wall surfaces (m), a multiple of `spacing`.
    pub width: f64,
    /// Period in x (m), a multiple of `spacing`, at least `2 (3.1 + skin) l0`. Required.
    pub length: f64,
    /// Wall-velocity model of the two plates. Default `NoSlip`.
    #[serde(default)]
    pub wall_model: WallModel,
    /// Times (s) at which the profile error is measured besides the end time. Default none.
    #[serde(default)]
    pub sample_times: Vec<f64>,
}

/// Start-up plane Couette flow.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CouetteSetup {
    /// Distance between the wall surfaces (m), a multiple of `spacing`.
    pub width: f64,
    /// Period in x (m), a multiple of `spacing`, at least `2 (3.1 + skin) l0`.
    pub length: f64,
    /// Speed of the top plate in +x (m/s).
    pub wall_speed: f64,
    /// Wall-velocity model of the two plates. Default `NoSlip`.
    #[serde(default)]
    pub wall_model: WallModel,
    /// Times (s) at which the profile error and the wall shear are measured besides the end time.
    #[serde(default)]
    pub sample_times: Vec<f64>,
}

/// Decaying shear wave or Taylor-Green vortex.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShearWaveSetup {
    /// Particles per side of the square box; the box side is `cells * spacing`.
    pub cells: usize,
    /// Velocity amplitude `U` (m/s).
    pub amplitude: f64,
}

/// The most steps a run may take (`time.end / time.dt`): 10^9 steps of even the smallest scene take weeks
/// on the reference machine, so more is a mistyped `end` or `dt`, not a run.
pub(crate) const MAX_STEPS: f64 = 1e9;

/// The kernel radii (in `l0`) a scene may use: below one the nearest neighbours drop out; the reference
/// lattice sums and the neighbour search grow with the square of the radius, and beyond ten a step costs
/// hundreds of times the usual 3.1 for no accuracy.
const KERNEL_RADII: (f64, f64) = (1.0, 10.0);

/// `Ok` if `v` (of `field`) is positive; NaN fails too.
fn positive(field: &str, v: f64) -> Result<(), SceneError> {
    if v > 0.0 { Ok(()) } else { Err(SceneError::invalid(field, v, "must be a positive finite number")) }
}

/// `Ok` if `v` (of `field`) is zero or positive; NaN fails too.
fn non_negative(field: &str, v: f64) -> Result<(), SceneError> {
    if v >= 0.0 { Ok(()) } else { Err(SceneError::invalid(field, v, "must not be negative")) }
}

/// A scene name must be a plain folder name: it is the default output folder `results/NAME` and must not
/// lead out of it.
fn check_name(name: &str) -> Result<(), SceneError> {
    let plain = !name.is_empty()
        && name != "."
        && name != ".."
        && !name.contains(['/', '\\', '\0'])
        && !name.starts_with('-')
        && name.len() <= 200;
    if plain {
        Ok(())
    } else {
        Err(SceneError::invalid(
            "name",
            format!("{name:?}"),
            "must be a plain folder name (no `/`, `\\`, `..`, leading `-`; at most 200 bytes): it names the \
             output folder results/NAME",
        ))
    }
}

impl Scene {
    /// Parses a scene from RON text; `path` names the source in error messages.
    pub fn from_ron(text: &str, path: &str) -> Result<Self, SceneError> {
        ron::from_str(text).map_err(|e| SceneError::Parse {
            path: path.to_string(),
            line: e.span.start.line,
            column: e.span.start.col,
            message: e.code.to_string(),
        })
    }

    /// Checks every value of the scene that is not checked against the built geometry: the name, that every
    /// floating-point field (limits and solver settings included) is finite, the signs and ranges of the
    /// settings, and the number of steps. `run::validate` adds the stability limits.
    pub fn check(&self) -> Result<(), SceneError> {
        check_name(&self.name)?;
        if let Some((field, v)) = crate::floats::floats_of(self).into_iter().find(|(_, v)| !v.is_finite()) {
            return Err(SceneError::invalid(&field, v, "must be a finite number"));
        }
        positive("spacing", self.spacing)?;
        positive("density", self.density)?;
        positive("viscosity", self.viscosity)?;
        positive("time.dt", self.time.dt)?;
        positive("time.end", self.time.end)?;
        positive("time.max_courant", self.time.max_courant)?;
        positive("time.max_diffusion_number", self.time.max_diffusion_number)?;
        positive("numerics.blow_up_courant", self.numerics.blow_up_courant)?;
        non_negative("numerics.skin", self.numerics.skin)?;
        non_negative("numerics.collapse_distance", self.numerics.collapse_distance)?;
        non_negative("pressure.compressibility", self.pressure.compressibility)?;
        let (lo, hi) = KERNEL_RADII;
        for (field, r) in [
            ("kernel.number_density", self.kernel.number_density),
            ("kernel.gradient", self.kernel.gradient),
            ("kernel.laplacian", self.kernel.laplacian),
        ] {
            if !(lo..=hi).contains(&r) {
                return Err(SceneError::invalid(
                    field,
                    r,
                    format!("must lie in [{lo}, {hi}] (in l0; typical 2.1-3.1)"),
                ));
            }
        }
        let solver = &self.pressure.solver;
        if solver.max_iterations == 0 {
            return Err(SceneError::invalid(
                "pressure.solver.max_iterations",
                0,
                "must be at least 1: with 0 the pressure is never solved (default 2000)",
            ));
        }
        if !(solver.tolerance > 0.0 && solver.tolerance < 1.0) {
            return Err(SceneError::invalid(
                "pressure.solver.tolerance",
                solver.tolerance,
                "must lie in (0, 1) (default 1e-8)",
            ));
        }
        let steps = self.time.end / self.time.dt;
        if steps > MAX_STEPS {
            return Err(SceneError::invalid(
                "time.end",
                self.time.end,
                format!(
                    "time.end / time.dt = {steps:.3e} steps (time.dt = {}) exceeds the limit of {MAX_STEPS:.0e} \
                     steps: check both values",
                    self.time.dt
                ),
            ));
        }
        self.check_setup()
    }

    /// The signs of the cylinder and Couette setups' settings (the geometry builders check the lengths).
    fn check_setup(&self) -> Result<(), SceneError> {
        if let Setup::Couette(c) = &self.setup
            && c.wall_speed == 0.0
        {
            return Err(SceneError::invalid(
                "setup.wall_speed",
                c.wall_speed,
                "must be non-zero: the plate's motion is what drives the flow (e.g. 0.05)",
            ));
        }
        if let Setup::DamBreak(d) = &self.setup {
            self.check_dam_break(d)?;
        }
        if let Setup::Cylinder(c) = &self.setup {
            positive("setup.velocity", c.velocity)?;
            positive("setup.diameter", c.diameter)?;
            if let Some(t) = c.analysis_start {
                non_negative("setup.analysis_start", t)?;
            }
            if let Some((field, value, allowed)) = c.stop_when_converged.and_then(|r| r.invalid_field()) {
                let field = format!("setup.stop_when_converged.{field}");
                return Err(SceneError::invalid(&field, value, format!("must be {allowed}")));
            }
            if let Some(p) = c.perturbation {
                non_negative("setup.perturbation.duration", p.duration)?;
                if let Some(t) = p.start {
                    non_negative("setup.perturbation.start", t)?;
                }
            }
            crate::setups::check_bodies(self, c)?;
        }
        Ok(())
    }

    /// The dam break's lengths are ordered and the scene has what a free-surface collapse needs.
    fn check_dam_break(&self, d: &DamBreakSetup) -> Result<(), SceneError> {
        positive("setup.column_width", d.column_width)?;
        positive("setup.column_height", d.height())?;
        if d.tank() <= d.column_width {
            return Err(SceneError::invalid(
                "setup.tank_width",
                d.tank(),
                format!(
                    "must exceed setup.column_width = {}: the column needs a dry floor to spread on",
                    d.column_width
                ),
            ));
        }
        if d.walls() < d.height() {
            return Err(SceneError::invalid(
                "setup.wall_height",
                d.walls(),
                format!("must be at least the column height {} (default twice it)", d.height()),
            ));
        }
        if self.gravity.y >= 0.0 {
            return Err(SceneError::invalid(
                "gravity",
                format!("({}, {})", self.gravity.x, self.gravity.y),
                "must point down (-y) for the column to collapse, e.g. (0.0, -9.81)",
            ));
        }
        if self.free_surface.is_none() {
            return Err(SceneError::invalid(
                "free_surface",
                "None",
                "must be set: the collapsing column is bounded by a free surface, e.g. Some((threshold: 0.97))",
            ));
        }
        Ok(())
    }

    /// The stopping rule of a cylinder scene, if it has one (`setup.stop_when_converged`).
    pub fn stop_rule(&self) -> Option<&mps_analysis::SettlingRule> {
        match &self.setup {
            Setup::Cylinder(c) => c.stop_when_converged.as_ref(),
            _ => None,
        }
    }

    /// Reads a scene file.
    pub fn load(path: &Path) -> Result<Self, SceneError> {
        let text = std::fs::read_to_string(path)
            .map_err(|source| SceneError::Io { path: path.display().to_string(), source })?;
        let mut scene = Self::from_ron(&text, &path.display().to_string())?;
        // Outline files are named relative to the scene file; the scene saved in a run folder keeps them.
        if let (Setup::Cylinder(c), Some(folder)) = (&mut scene.setup, path.parent()) {
            let folder = if folder.as_os_str().is_empty() { Path::new(".") } else { folder };
            let folder = std::path::absolute(folder).unwrap_or_else(|_| folder.to_path_buf());
            c.bodies.iter_mut().for_each(|b| b.resolve_paths(&folder));
        }
        Ok(scene)
    }

    /// Applies `path.to.field=value` overrides. The value is read as JSON (numbers, booleans, arrays such
    /// as `[0,-9.81]`, objects such as `{"Mixed":{"relaxation":0.01}}`) or, failing that, as a bare
    /// string (enum variants such as `Jacobi`). Paths may skip the variant name of the setup
    /// (`setup.width` for `setup.Hydrostatic.width`).
    pub fn with_overrides(self, assignments: &[String]) -> Result<Self, SceneError> {
        if assignments.is_empty() {
            return Ok(self);
        }
        let mut tree = serde_json::to_value(&self).expect("a scene always serialises");
        for assignment in assignments {
            let fail = |message: String| SceneError::Override { assignment: assignment.clone(), message };
            let (path, value) =
                assignment.split_once('=').ok_or_else(|| fail("expected path.to.field=value".into()))?;
            let value = override_value(value);
            let mut node = &mut tree;
            let keys: Vec<&str> = path.split('.').collect();
            for (depth, key) in keys.iter().enumerate() {
                let last = depth + 1 == keys.len();
                // Descend through an enum variant (`{"Variant": {...}}`) unless the key names the variant.
                let is_variant = |v: &serde_json::Value| {
                    v.as_object().is_some_and(|m| {
                        m.len() == 1
                            && m.keys().all(|k| k.chars().next().is_some_and(char::is_uppercase) && k != key)
                            && m.values().all(serde_json::Value::is_object)
                    })
                };
                if is_variant(node) {
                    node = node.as_object_mut().and_then(|m| m.values_mut().next()).expect("checked");
                }
                let object = match node {
                    serde_json::Value::Object(map) => map,
                    other => {
                        return Err(fail(format!(
                            "`{}` is not a structure (it is {other})",
                            keys[..depth].join(".")
                        )));
                    }
                };
                if !object.contains_key(*key) {
                    let mut valid: Vec<&str> = object.keys().map(String::as_str).collect();
                    valid.sort_unstable();
                    return Err(fail(format!("no field `{key}` here; valid fields: {}", valid.join(", "))));
                }
                if last {
                    object.insert(key.to_string(), value.clone());
                    break;
                }
                node = object.get_mut(*key).expect("checked above");
            }
        }
        serde_json::from_value(tree)
            .map_err(|e| SceneError::Override { assignment: assignments.join(" "), message: e.to_string() })
    }

    /// Serialises the scene as RON (for the run metadata).
    pub fn to_ron(&self) -> String {
        ron::ser::to_string_pretty(self, ron::ser::PrettyConfig::default())
            .expect("a scene always serialises")
    }
}

/// The value of a `--set path=value` override: JSON (`3`, `true`, `[1, 2]`, `null`), else RON with enum
/// variants kept at every depth (`(3.5, 0.3)`, `(start: 0.5, end: 3.0)`, `Custom(length: 20.0, height:
/// 5.0, center: (6.0, 2.5))`, `Integral(gain: None, mean: Section(start: 4.0, end: 4.5))`, `Some(...)`,
/// `None`, a unit variant such as `Open`; [`crate::ron_json`]), else the text as a string (a path).
fn override_value(text: &str) -> serde_json::Value {
    if let Ok(v) = serde_json::from_str(text) {
        return v;
    }
    crate::ron_json::ron_to_json(text).unwrap_or_else(|_| serde_json::Value::String(text.trim().to_string()))
}

#[cfg(test)]
mod tests {
    use super::{Scene, Setup, override_value};
    use crate::setups::BodyForceMethod;
    use serde_json::json;

    #[test]
    fn the_body_force_method_defaults_to_the_surface_integral_and_can_be_set() {
        let scene = Scene::from_ron(include_str!("../../../cases/cylinder.ron"), "cylinder.ron").unwrap();
        assert!(scene.to_ron().contains("body_force: SurfaceIntegral"), "the default is written");
        let set = scene.with_overrides(&["setup.body_force=PairReaction".to_string()]).unwrap();
        let Setup::Cylinder(c) = &set.setup else { panic!("a cylinder") };
        assert_eq!(c.body_force, BodyForceMethod::PairReaction);
        let again = Scene::from_ron(&set.to_ron(), "again.ron").unwrap();
        assert_eq!(again, set);
    }

    #[test]
    fn override_values_read_json_ron_and_enum_variants() {
        assert_eq!(override_value("0.5"), json!(0.5));
        assert_eq!(override_value("[1, 2]"), json!([1, 2]));
        assert_eq!(override_value("(3.5, 0.3)"), json!([3.5, 0.3]));
        assert_eq!(override_value("(start: 2.5, end: 4.0)"), json!({"start": 2.5, "end": 4.0}));
        assert_eq!(
            override_value("Custom(length: 20.0, height: 5.0, center: (6.0, 2.5))"),
            json!({"Custom": {"length": 20.0, "height": 5.0, "center": [6.0, 2.5]}})
        );
        assert_eq!(override_value("Open"), json!("Open"));
        assert_eq!(override_value("None"), json!(null));
        assert_eq!(override_value("Some((amplitude: 0.1))"), json!({"amplitude": 0.1}));
        assert_eq!(override_value("Some(())"), json!({}));
        assert_eq!(override_value("results/x"), json!("results/x"));
    }

    /// A nested variant set on the command line reaches the scene: the integral law's mean section.
    #[test]
    fn a_nested_enum_variant_can_be_set() {
        use mps_conditioner::{ConditionerLaw, IntegralMean};
        let scene = Scene::from_ron(include_str!("../../../cases/cylinder.ron"), "cylinder.ron").unwrap();
        let law = "setup.recirculation.conditioner.law=Integral(gain: Some(0.5), mean: Section(start: 4.0, end: 4.5))";
        let set = scene.clone().with_overrides(&[law.to_string()]).unwrap();
        let Setup::Cylinder(c) = &set.setup else { panic!("a cylinder") };
        let ConditionerLaw::Integral { gain, mean } = c.recirculation.conditioner.law else {
            panic!("integral")
        };
        assert_eq!((gain, mean), (Some(0.5), IntegralMean::Section { start: 4.0, end: 4.5 }));
        let set = scene
            .with_overrides(&["setup.recirculation.conditioner.law=Integral(mean: Region)".to_string()])
            .unwrap();
        let Setup::Cylinder(c) = &set.setup else { panic!("a cylinder") };
        assert!(matches!(
            c.recirculation.conditioner.law,
            ConditionerLaw::Integral { mean: IntegralMean::Region, .. }
        ));
    }
}
