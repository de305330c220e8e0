//! The motion of a tunnel body (`setup.bodies[i].motion`): the scene description ([`BodyMotionSpec`]), its
//! checks, the solver's [`RigidMotion`] it becomes, and the history of a moving body's pose (its
//! `forces.csv` columns and `metrics.bodies[i].motion`).

use crate::scene::SceneError;
use glam::DVec2;
use mps_analysis::{Shedding, SheddingParams, shedding};
use mps_solver::{ElasticMount, Freedom, RigidMotion, Simulation, TablePoint};
use serde::{Deserialize, Serialize};

/// The columns of a moving body in `forces.csv`, each prefixed `NAME_`, after every body's force columns.
pub(crate) const MOTION_COLUMNS: [&str; 5] = ["dx", "dy", "angle", "vx", "vy"];

/// How a body moves. Angles in degrees, frequencies in Hz, times in seconds.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum BodyMotionSpec {
    /// The body stays where it is placed (the default).
    #[default]
    Fixed,
    /// Forced oscillation `A r sin(2 pi f (t - start) + phase)` along `direction`, with the amplitude ramp
    /// `r = min(1, (t - start) / ramp)`; at rest before `start`.
    Harmonic {
        /// Amplitude `A` (m).
        amplitude: f64,
        /// Frequency `f` (Hz).
        frequency: f64,
        /// Phase (degrees). Default 0.
        #[serde(default)]
        phase: f64,
        /// `Transverse` (y, across the stream) or `InLine` (x). Default `Transverse`.
        #[serde(default)]
        direction: MotionAxis,
        /// Time the oscillation starts (s). Default 0.
        #[serde(default)]
        start: f64,
        /// Duration of the linear amplitude ramp after `start` (s); 0 for none. Default 0.
        #[serde(default)]
        ramp: f64,
        /// The fixed body's lift coefficient amplitude in this flow (`metrics.cl_amplitude` of a fixed
        /// run) for the lock-in reading: with it a wake peak must also stay below 0.4 of this to count as
        /// locked (`mps_analysis::LockInParams::natural_amplitude`; without it a forcing well above the
        /// natural frequency reads as locked whatever the wake does). Default `None`.
        #[serde(default)]
        shedding_lift: Option<f64>,
    },
    /// A constant rotation about the placement point from t = 0.
    Rotation {
        /// Angular velocity (rad/s, counter-clockwise; the surface speed ratio is `rate L / (2 U)`).
        rate: f64,
    },
    /// A time table of poses, linearly interpolated; the first pose before its time, the last after.
    Table {
        /// The points, at strictly increasing times, at least one.
        points: Vec<MotionPoint>,
    },
    /// An elastically mounted rigid body driven by the fluid force, `m y'' + c y' + k y = F`, explicitly
    /// coupled (the force of the previous step). Only the first two bodies of a scene can be elastic
    /// (the step's tracked bodies).
    Elastic {
        /// `m* = m / (rho pi L^2 / 4)`: the body's mass per unit span over the mass of the fluid a circle
        /// of the reference length `L` displaces. Above 1: the explicit coupling is unstable below
        /// (added mass over body mass above 1).
        mass_ratio: f64,
        /// `U* = U / (f_n L)` with `U` = `setup.velocity` and the natural frequency in vacuum `f_n =
        /// sqrt(k / m) / (2 pi)`.
        reduced_velocity: f64,
        /// `zeta = c / (2 sqrt(k m))`. Default 0.
        #[serde(default)]
        damping_ratio: f64,
        /// `Transverse`, `InLine` or `Both`. Default `Transverse`.
        #[serde(default)]
        dof: MotionDof,
    },
}

/// The axis of a harmonic motion.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum MotionAxis {
    /// Across the stream (y).
    #[default]
    Transverse,
    /// Along the stream (x).
    InLine,
}

/// The degrees of freedom of an elastic body.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum MotionDof {
    /// Across the stream (y) only.
    #[default]
    Transverse,
    /// Along the stream (x) only.
    InLine,
    /// Both, with the same mass, natural frequency and damping.
    Both,
}

/// One point of a motion table.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotionPoint {
    /// Time (s).
    pub t: f64,
    /// Displacement of the placement point along x (m).
    pub x: f64,
    /// Displacement along y (m).
    pub y: f64,
    /// Turn about the placement point (degrees, counter-clockwise). Default 0.
    #[serde(default)]
    pub angle: f64,
}

impl BodyMotionSpec {
    /// Whether the body stays put.
    pub(crate) fn is_fixed(&self) -> bool {
        matches!(self, BodyMotionSpec::Fixed)
    }

    /// The short name of the motion kind, for the summary.
    pub(crate) fn kind(&self) -> &'static str {
        match self {
            BodyMotionSpec::Fixed => "Fixed",
            BodyMotionSpec::Harmonic { .. } => "Harmonic",
            BodyMotionSpec::Rotation { .. } => "Rotation",
            BodyMotionSpec::Table { .. } => "Table",
            BodyMotionSpec::Elastic { .. } => "Elastic",
        }
    }

    /// Refuses values that cannot move a body; `field` is the motion's dotted path, `index` the body's
    /// place in the list (only the first two can be elastic).
    pub(crate) fn check(&self, field: &str, index: usize) -> Result<(), SceneError> {
        let finite = |name: &str, v: f64, lo: f64, what: &str| {
            if v.is_finite() && v >= lo {
                Ok(())
            } else {
                Err(SceneError::invalid(&format!("{field}.{name}"), v, what.to_string()))
            }
        };
        match self {
            BodyMotionSpec::Fixed => Ok(()),
            BodyMotionSpec::Harmonic { amplitude, frequency, phase, start, ramp, shedding_lift, .. } => {
                if let Some(lift) = shedding_lift {
                    finite(
                        "shedding_lift",
                        *lift,
                        f64::MIN_POSITIVE,
                        "must be a positive lift coefficient amplitude (or left out)",
                    )?;
                }
                finite("amplitude", *amplitude, 0.0, "must be a finite length >= 0 (m)")?;
                finite(
                    "frequency",
                    *frequency,
                    f64::MIN_POSITIVE,
                    "must be a positive finite frequency (Hz)",
                )?;
                finite("phase", phase.abs(), 0.0, "must be a finite angle (degrees)")?;
                finite("start", *start, 0.0, "must be a finite time >= 0 (s)")?;
                finite("ramp", *ramp, 0.0, "must be a finite duration >= 0 (s)")
            }
            BodyMotionSpec::Rotation { rate } => finite("rate", rate.abs(), 0.0, "must be finite (rad/s)"),
            BodyMotionSpec::Table { points } => {
                if points.is_empty() {
                    return Err(SceneError::invalid(
                        &format!("{field}.points"),
                        "[]",
                        "needs at least one point",
                    ));
                }
                for (k, p) in points.iter().enumerate() {
                    let ok = [p.t, p.x, p.y, p.angle].iter().all(|v| v.is_finite());
                    if !ok || (k > 0 && p.t <= points[k - 1].t) {
                        return Err(SceneError::invalid(
                            &format!("{field}.points[{k}]"),
                            format!("(t: {}, x: {}, y: {}, angle: {})", p.t, p.x, p.y, p.angle),
                            "every value must be finite and the times strictly increasing",
                        ));
                    }
                }
                Ok(())
            }
            BodyMotionSpec::Elastic { mass_ratio, reduced_velocity, damping_ratio, .. } => {
                if index > 1 {
                    return Err(SceneError::invalid(
                        field,
                        "Elastic",
                        "only setup.bodies[0] and setup.bodies[1] can be elastic (the step tracks the force of \
                         two bodies): move this body to the front of the list",
                    ));
                }
                if !(mass_ratio.is_finite() && *mass_ratio > 1.0) {
                    return Err(SceneError::invalid(
                        &format!("{field}.mass_ratio"),
                        mass_ratio,
                        "must exceed 1: the explicit coupling with the force of the previous step grows as \
                         (added mass / body mass)^n = (1 / m*)^n for a circle, so m* <= 1 is unstable (use m* of \
                         2 or more: the MPS force is noisy)",
                    ));
                }
                finite(
                    "reduced_velocity",
                    *reduced_velocity,
                    f64::MIN_POSITIVE,
                    "must be positive and finite",
                )?;
                finite("damping_ratio", *damping_ratio, 0.0, "must be finite and >= 0 (0 for none)")
            }
        }
    }

    /// The largest displacement along x and y a prescribed motion reaches (m), for the clearance checks;
    /// zero for a fixed, rotating or elastic body (an elastic body's response is not known beforehand).
    pub(crate) fn reach(&self) -> DVec2 {
        match self {
            BodyMotionSpec::Harmonic { amplitude, direction, .. } => match direction {
                MotionAxis::Transverse => DVec2::new(0.0, *amplitude),
                MotionAxis::InLine => DVec2::new(*amplitude, 0.0),
            },
            BodyMotionSpec::Table { points } => {
                points.iter().fold(DVec2::ZERO, |r, p| r.max(DVec2::new(p.x.abs(), p.y.abs())))
            }
            _ => DVec2::ZERO,
        }
    }

    /// The solver's motion for a body of reference length `length` (m) in a stream of speed `velocity`
    /// (m/s) and fluid density `density` (kg/m^3).
    pub(crate) fn rigid_motion(&self, length: f64, velocity: f64, density: f64) -> RigidMotion {
        match self {
            BodyMotionSpec::Fixed => RigidMotion::Fixed,
            BodyMotionSpec::Harmonic { amplitude, frequency, phase, direction, start, ramp, .. } => {
                RigidMotion::Harmonic {
                    amplitude: *amplitude,
                    frequency: *frequency,
                    phase: phase.to_radians(),
                    direction: match direction {
                        MotionAxis::Transverse => DVec2::Y,
                        MotionAxis::InLine => DVec2::X,
                    },
                    start: *start,
                    ramp: *ramp,
                }
            }
            BodyMotionSpec::Rotation { rate } => RigidMotion::Rotation { rate: *rate },
            BodyMotionSpec::Table { points } => RigidMotion::Table(
                points
                    .iter()
                    .map(|p| TablePoint {
                        t: p.t,
                        displacement: DVec2::new(p.x, p.y),
                        angle: p.angle.to_radians(),
                    })
                    .collect(),
            ),
            BodyMotionSpec::Elastic { mass_ratio, reduced_velocity, damping_ratio, dof } => {
                let mass = mass_ratio * density * std::f64::consts::PI * length * length / 4.0;
                let w = 2.0 * std::f64::consts::PI * velocity / (reduced_velocity * length);
                RigidMotion::Elastic(ElasticMount {
                    mass,
                    stiffness: mass * w * w,
                    damping: 2.0 * damping_ratio * mass * w,
                    freedom: match dof {
                        MotionDof::Transverse => Freedom::Transverse,
                        MotionDof::InLine => Freedom::InLine,
                        MotionDof::Both => Freedom::Both,
                    },
                })
            }
        }
    }

    /// The forcing frequency of a harmonic motion (Hz).
    fn forcing_frequency(&self) -> Option<f64> {
        match self {
            BodyMotionSpec::Harmonic { frequency, .. } => Some(*frequency),
            _ => None,
        }
    }
}

/// The pose history of a moving body.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(crate) struct MotionHistory {
    /// Name of the body.
    pub name: String,
    /// Body id.
    pub id: u32,
    /// The motion as the scene gives it.
    pub spec: BodyMotionSpec,
    /// Reference length of the body (m).
    pub reference_length: f64,
    /// Natural frequency in vacuum of an elastic body (Hz).
    pub natural_frequency: Option<f64>,
    /// Displacement per sample (m).
    pub displacement: Vec<DVec2>,
    /// Turn per sample (rad).
    pub angle: Vec<f64>,
    /// Velocity per sample (m/s).
    pub velocity: Vec<DVec2>,
}

/// The motion figures of a moving body (`metrics.bodies[i].motion`), over the analysis window.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MotionMetrics {
    /// `Harmonic`, `Rotation`, `Table` or `Elastic`.
    pub kind: String,
    /// Largest `|dy| / L` in the window.
    pub amplitude_max: f64,
    /// `sqrt(2) rms(dy - mean dy) / L` in the window: the amplitude of a sinusoid with that rms.
    pub amplitude_rms: f64,
    /// Mean `dx / L` in the window (the in-line offset of an elastic body under the mean drag).
    pub inline_mean: f64,
    /// `sqrt(2) rms(dx - mean dx) / L` in the window.
    pub inline_amplitude_rms: f64,
    /// An elastic body's settled response ([`mps_analysis::settled_amplitude`], in `L`): the mean amplitude of
    /// the whole cycles of `dy` (of `dx` for an in-line mount) in the window's late half, their spread and
    /// trend (near zero once the response has stopped growing). Absent for other motions and while the late
    /// half holds fewer than two cycles. The figure to compare with a published steady-state amplitude.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub settled: Option<mps_analysis::SettledAmplitude>,
    /// Dominant frequency of `dy` in the window (Hz), when it oscillates.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frequency: Option<f64>,
    /// The elastic body's natural frequency in vacuum `f_n` (Hz).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub natural_frequency: Option<f64>,
    /// `frequency / natural_frequency`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frequency_ratio: Option<f64>,
    /// The forcing frequency of a harmonic motion (Hz).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub forcing_frequency: Option<f64>,
    /// The lift's dominant frequency (Hz, from the body's Strouhal number).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lift_frequency: Option<f64>,
    /// `lift_frequency / forcing_frequency`. Not a lock-in test on its own: a forced body's lift holds its
    /// inertial (added-mass) reaction at the forcing frequency, which dominates the spectrum whether or not
    /// the wake locks; lock-in shows as the absence of a second peak near the wake's own frequency
    /// (docs/validation.md, "Moving bodies").
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lift_frequency_ratio: Option<f64>,
    /// A harmonic body's forced lift peak: the lift coefficient amplitude within `1 / T` of the forcing
    /// frequency (Hann-windowed spectrum over the window, `mps_analysis::lock_in`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub forced_lift_amplitude: Option<f64>,
    /// A harmonic body's wake peak: the largest peak of the lift spectrum in `[0.25, 4]` x the forcing
    /// frequency and farther than the Hann main lobe `2 / T` from every harmonic of it (absent when there
    /// is none). Out of lock-in it is the wake's own shedding.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wake_peak: Option<mps_analysis::WakePeak>,
    /// `wake_peak.ratio_to_forced < mps_analysis::LOCK_IN_THRESHOLD` (0.4; its justification is in its
    /// doc and in docs/validation.md, "Moving bodies") and, when the motion gives the fixed body's lift
    /// (`shedding_lift`), `wake_peak.ratio_to_natural` below it too: the wake sheds at the forcing
    /// frequency.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub locked_in: Option<bool>,
    /// An elastic body's energy balance since the start: work of the fluid force, damper loss, kinetic
    /// plus spring energy (J/m) and the residual `(work - dissipated - energy) / max(|work|, energy)`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub energy: Option<EnergyBalance>,
}

/// An elastic body's energy balance (J/m per unit span).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct EnergyBalance {
    /// Work of the fluid force on the body.
    pub work: f64,
    /// Energy the damper took.
    pub dissipated: f64,
    /// Kinetic plus spring energy now.
    pub energy: f64,
    /// `(work - dissipated - energy) / max(|work|, energy)` (zero for a body at rest).
    pub residual: f64,
}

impl MotionHistory {
    /// The history of body `id` named `name` moving as `spec`, in a stream of speed `velocity`.
    pub(crate) fn new(
        name: &str,
        id: u32,
        spec: &BodyMotionSpec,
        reference_length: f64,
        velocity: f64,
    ) -> Self {
        let natural_frequency = match spec {
            BodyMotionSpec::Elastic { reduced_velocity, .. } => {
                Some(velocity / (reduced_velocity * reference_length))
            }
            _ => None,
        };
        Self {
            name: name.to_string(),
            id,
            spec: spec.clone(),
            reference_length,
            natural_frequency,
            displacement: Vec::new(),
            angle: Vec::new(),
            velocity: Vec::new(),
        }
    }

    /// Records the body's pose after a step.
    pub(crate) fn observe(&mut self, sim: &Simulation) {
        let pose = sim.body_pose(self.id).unwrap_or_default();
        self.displacement.push(pose.displacement);
        self.angle.push(pose.angle);
        self.velocity.push(pose.velocity);
    }

    /// Appends the values of sample `k` in the order of [`MOTION_COLUMNS`] (the angle in degrees).
    pub(crate) fn row_into(&self, k: usize, out: &mut Vec<f64>) {
        let (d, v) = (self.displacement[k], self.velocity[k]);
        out.extend([d.x, d.y, self.angle[k].to_degrees(), v.x, v.y]);
    }

    /// Refills a sample from the values of [`MOTION_COLUMNS`] (a `forces.csv` row).
    pub(crate) fn push_row(&mut self, values: &[f64]) {
        self.displacement.push(DVec2::new(values[0], values[1]));
        self.angle.push(values[2].to_radians());
        self.velocity.push(DVec2::new(values[3], values[4]));
    }

    /// Whether the fluid drives this body (an elastic mount).
    pub(crate) fn is_elastic(&self) -> bool {
        matches!(self.spec, BodyMotionSpec::Elastic { .. })
    }

    /// An elastic body's settled response over the samples `window` of `time`, on the axis its mount
    /// moves along (`dy`, or `dx` for an in-line mount), in reference lengths; `None` for other motions and
    /// while the window's late half holds too few cycles.
    pub(crate) fn settled_amplitude(
        &self,
        time: &[f64],
        window: std::ops::Range<usize>,
    ) -> Option<mps_analysis::SettledAmplitude> {
        let BodyMotionSpec::Elastic { dof, .. } = &self.spec else { return None };
        let window = clamped(window, self.displacement.len().min(time.len()));
        let l = self.reference_length;
        let along: Vec<f64> = self.displacement[window.clone()]
            .iter()
            .map(|d| if *dof == MotionDof::InLine { d.x / l } else { d.y / l })
            .collect();
        mps_analysis::settled_amplitude(&time[window], &along).ok().flatten()
    }

    /// The lock-in reading of a harmonic body's lift coefficient `lift` (one value per sample of `time`)
    /// over the samples `window`; none for other motions or when the window is too short for it (fewer
    /// than four forcing cycles).
    pub(crate) fn lock_in(
        &self,
        time: &[f64],
        window: std::ops::Range<usize>,
        lift: &[f64],
    ) -> Option<mps_analysis::LockIn> {
        let f0 = self.spec.forcing_frequency()?;
        let natural_amplitude = match self.spec {
            BodyMotionSpec::Harmonic { shedding_lift, .. } => shedding_lift,
            _ => None,
        };
        let window = clamped(window, time.len().min(lift.len()));
        let params = mps_analysis::LockInParams { natural_amplitude, ..mps_analysis::LockInParams::new(f0) };
        mps_analysis::lock_in(&time[window.clone()], &lift[window], &params).ok()
    }

    /// The figures over the samples `window` of `time`, with the body's Strouhal number `strouhal` (from
    /// its lift), its lift coefficient `lift` per sample and stream speed `velocity`; the energy balance
    /// from the simulation's state.
    pub(crate) fn metrics(
        &self,
        time: &[f64],
        window: std::ops::Range<usize>,
        strouhal: Option<f64>,
        lift: &[f64],
        velocity: f64,
        sim: &Simulation,
    ) -> MotionMetrics {
        let l = self.reference_length;
        let window = clamped(window, self.displacement.len().min(time.len()));
        let dy: Vec<f64> = self.displacement[window.clone()].iter().map(|d| d.y / l).collect();
        let dx: Vec<f64> = self.displacement[window.clone()].iter().map(|d| d.x / l).collect();
        let mean = |v: &[f64]| if v.is_empty() { 0.0 } else { v.iter().sum::<f64>() / v.len() as f64 };
        let amplitude = |v: &[f64]| {
            let m = mean(v);
            (2.0 * mean(&v.iter().map(|x| (x - m) * (x - m)).collect::<Vec<_>>())).sqrt()
        };
        let params = SheddingParams { min_cycles: 3.0, ..SheddingParams::new(l, velocity) };
        let frequency = match shedding(&time[window.clone()], &dy, &params) {
            Ok(Shedding::Periodic(r)) => Some(r.frequency_hz),
            _ => None,
        };
        let forcing_frequency = self.spec.forcing_frequency();
        let lift_frequency = strouhal.map(|st| st * velocity / l);
        let lock_in = self.lock_in(time, window.clone(), lift);
        let energy = sim.elastic_body(self.id).map(|(mount, s)| {
            let energy = mount.energy(&s);
            let scale = s.work.abs().max(energy);
            let residual = if scale > 0.0 { (s.work - s.dissipated - energy) / scale } else { 0.0 };
            EnergyBalance { work: s.work, dissipated: s.dissipated, energy, residual }
        });
        MotionMetrics {
            kind: self.spec.kind().to_string(),
            amplitude_max: dy.iter().fold(0.0f64, |a, v| a.max(v.abs())),
            amplitude_rms: amplitude(&dy),
            inline_mean: mean(&dx),
            inline_amplitude_rms: amplitude(&dx),
            settled: self.settled_amplitude(time, window.clone()),
            frequency,
            natural_frequency: self.natural_frequency,
            frequency_ratio: frequency.zip(self.natural_frequency).map(|(f, f_n)| f / f_n),
            forcing_frequency,
            lift_frequency,
            lift_frequency_ratio: lift_frequency.zip(forcing_frequency).map(|(f, f0)| f / f0),
            forced_lift_amplitude: lock_in.map(|l| l.forced.amplitude),
            wake_peak: lock_in.and_then(|l| l.wake),
            locked_in: lock_in.map(|l| l.locked_in),
            energy,
        }
    }
}

/// `window` cut to the first `n` samples (the series a window indexes may be shorter than the time axis
/// while a run is being reloaded).
fn clamped(window: std::ops::Range<usize>, n: usize) -> std::ops::Range<usize> {
    window.start.min(n)..window.end.min(n)
}

#[cfg(test)]
mod tests {
    use crate::run::{RunOptions, prepare, resume, run};
    use crate::scene::Scene;
    use glam::DVec2;
    use mps_core::ParticleKind;
    use mps_geometry::ids;

    /// An 8 m x 6 m periodic tunnel at D/dp = 10, Re = 100 (U = 3 m/s, nu = 0.03) with a circle of D = 1 at
    /// (4, 3) moving as `motion` (RON), with the scene format's defaults (the seed paper's scheme).
    fn tunnel(motion: &str, end: f64) -> Scene {
        tunnel_with(motion, end, Scheme::Paper)
    }

    /// The wall and pressure scheme of a test tunnel.
    #[derive(Clone, Copy, Debug)]
    enum Scheme {
        /// The scene format's defaults: the seed paper's walls, the collision net.
        Paper,
        /// `cases/cylinder.ron`'s: mirrored no-slip wall, dummy pressure, corrected gradient, mixed
        /// source, no collision net.
        Tunnel,
    }

    fn tunnel_with(motion: &str, end: f64, scheme: Scheme) -> Scene {
        let (wall, rest) = match scheme {
            Scheme::Paper => ("", ""),
            Scheme::Tunnel => (
                "body_wall: NoSlipMirror(beta_max: 6.0),",
                ", pressure: (source: Mixed(relaxation: 0.05), dummy_pressure: true, corrected_gradient: true,
                   solver: (tolerance: 1e-6)), collision: None",
            ),
        };
        let text = format!(
            "Scene(name: \"moving\", spacing: 0.1, viscosity: 0.03, time: (dt: 0.004, end: {end}),
             output: (recording: false, checkpoint_every: 25),
             setup: Cylinder((tunnel: Custom(length: 8.0, height: 6.0, center: (4.0, 3.0)),
               recirculation: (conditioner: (start: 0.5, end: 2.0, intensity: 10.0)), {wall}
               bodies: [(name: \"c\", shape: Circle(diameter: 1.0), center: (4.0, 3.0), motion: {motion})])){rest})"
        );
        Scene::from_ron(&text, "moving.ron").unwrap()
    }

    /// Fluid particles deeper than half a spacing inside the moved circle (the wall-particle layer sits
    /// half a spacing inside the surface; the metrics' invariant).
    fn fluid_inside(sim: &mps_solver::Simulation, center: DVec2) -> usize {
        let p = &sim.particles;
        (0..p.len())
            .filter(|&i| p.kind[i] == ParticleKind::Fluid && (p.position[i] - center).length() < 0.5 - 0.05)
            .count()
    }

    /// The "done when": a body forced through a full transverse cycle of A = 0.25 D at 2.5 Hz (the
    /// wall speed peaks at 3.9 m/s, above the stream's 3 m/s: the hardest case for the fluid next to it)
    /// keeps every particle of every kind, and no fluid particle is ever inside its wall layer. The wall
    /// particles sit where the pose puts them, at the pose's velocity. With the seed paper's scheme (its
    /// collision net) and with the tunnel cases' scheme, which has no net: there the dummies' pressure
    /// alone keeps the fluid out, at wall accelerations up to 62 m/s^2 (it does so with or without the
    /// wall's acceleration in their extrapolation; measured when that term came in).
    #[test]
    fn an_oscillating_circle_keeps_its_particles_and_never_lets_fluid_inside() {
        for scheme in [Scheme::Paper, Scheme::Tunnel] {
            oscillate_and_count(scheme);
        }
    }

    fn oscillate_and_count(scheme: Scheme) {
        let scene = tunnel_with("Harmonic(amplitude: 0.25, frequency: 2.5)", 0.4, scheme);
        let mut p = prepare(&scene).unwrap();
        let count = |s: &mps_solver::Simulation, k: ParticleKind| {
            s.particles.kind.iter().filter(|&&x| x == k).count()
        };
        let kinds = [ParticleKind::Fluid, ParticleKind::Wall, ParticleKind::Dummy];
        let before: Vec<usize> = kinds.iter().map(|&k| count(&p.simulation, k)).collect();
        let mut largest = 0.0f64;
        for step in 0..100 {
            p.simulation.advance().unwrap();
            p.observer.observe(&p.simulation);
            let sim = &p.simulation;
            let pose = sim.body_pose(ids::FIRST_BODY).expect("the body moves");
            let t = sim.time;
            let expected = 0.25 * (2.0 * std::f64::consts::PI * 2.5 * t).sin();
            assert!((pose.displacement.y - expected).abs() < 1e-12, "step {step}: {pose:?} at t = {t}");
            largest = largest.max(pose.displacement.y.abs());
            let center = DVec2::new(4.0, 3.0) + pose.displacement;
            assert_eq!(
                fluid_inside(sim, center),
                0,
                "{scheme:?}: fluid inside the body at step {step} (t = {t})"
            );
            let ps = &sim.particles;
            for i in (0..ps.len()).filter(|&i| ps.body[i] == ids::FIRST_BODY) {
                assert_eq!(ps.velocity[i], pose.velocity, "wall particle {i} at step {step}");
                assert!((ps.position[i] - center).length() < 0.5, "wall particle {i} left the body");
            }
        }
        assert!(largest > 0.24, "the body went through its amplitude: {largest}");
        let after: Vec<usize> = kinds.iter().map(|&k| count(&p.simulation, k)).collect();
        assert_eq!(before, after);
        let mut values = Vec::new();
        assert!(p.observer.last_row_into(&mut values));
        let (_, header) = p.observer.csv().unwrap();
        assert!(header.ends_with(",c_dx,c_dy,c_angle,c_vx,c_vy"), "{header}");
        assert_eq!(values.len(), 14 + 5);
    }

    /// A run stopped at a checkpoint and resumed gives the bit-identical `forces.csv` and final state of an
    /// unbroken run: a prescribed pose is a function of time and the elastic state is in the checkpoint.
    #[test]
    fn moving_bodies_resume_bit_identically() {
        for (name, motion) in [
            ("harmonic", "Harmonic(amplitude: 0.2, frequency: 1.5, phase: 30.0, start: 0.04, ramp: 0.1)"),
            ("elastic", "Elastic(mass_ratio: 3.0, reduced_velocity: 1.0, damping_ratio: 0.01, dof: Both)"),
        ] {
            let root = std::env::temp_dir().join(format!("mps-motion-resume-{name}-{}", std::process::id()));
            let _ = std::fs::remove_dir_all(&root);
            let options = RunOptions::default();
            let whole = root.join("whole");
            run(&tunnel(motion, 0.2), &whole, &options).unwrap();
            let broken = root.join("broken");
            run(&tunnel(motion, 0.1), &broken, &options).unwrap();
            resume(&broken, Some(0.2), &options).unwrap();
            let read = |d: &std::path::Path, f: &str| std::fs::read_to_string(d.join(f)).unwrap();
            assert_eq!(read(&whole, "forces.csv"), read(&broken, "forces.csv"), "{name}: forces.csv");
            let state = |d: &std::path::Path| {
                let v: serde_json::Value = serde_json::from_str(&read(d, "checkpoint.json")).unwrap();
                (v["particles"].clone(), v["bodies"].clone())
            };
            let (a, b) = (state(&whole), state(&broken));
            assert!(a == b, "{name}: the final state differs");
            // The last row's dx and dy: the harmonic body across the stream, the elastic one pushed by the
            // drag of the accelerating stream.
            let last = read(&whole, "forces.csv").lines().last().unwrap().to_string();
            let moved: Vec<f64> = last.split(',').skip(14).take(2).map(|v| v.parse().unwrap()).collect();
            assert!(moved[0].abs().max(moved[1].abs()) > 1e-5, "{name}: the body did not move ({last})");
            std::fs::remove_dir_all(&root).unwrap();
        }
    }

    /// A multigrid hierarchy kept across steps (`rebuild_every` 7, coarse levels kept) is in the
    /// checkpoint: the run stopped at step 25 (three solves after the last aggregation at step 22) and
    /// resumed gives the unbroken run's `forces.csv` to the bit, and the same resume with the hierarchy
    /// taken out of checkpoint.json does not (it aggregates afresh), which shows that the stored hierarchy
    /// is what carries the bits.
    #[test]
    fn a_kept_multigrid_hierarchy_resumes_bit_identically() {
        let root = std::env::temp_dir().join(format!("mps-hierarchy-resume-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        let scene = |end: f64| {
            let mut s = tunnel("Fixed", end);
            let m = &mut s.pressure.solver.multigrid;
            (m.rebuild_every, m.refresh) = (7, mps_pressure::Refresh::Nothing);
            s
        };
        let options = RunOptions::default();
        let whole = root.join("whole");
        run(&scene(0.2), &whole, &options).unwrap();
        let (broken, stripped) = (root.join("broken"), root.join("stripped"));
        run(&scene(0.1), &broken, &options).unwrap();
        let read = |d: &std::path::Path, f: &str| std::fs::read_to_string(d.join(f)).unwrap();
        let mut checkpoint: serde_json::Value =
            serde_json::from_str(&read(&broken, "checkpoint.json")).unwrap();
        assert_eq!(checkpoint["preconditioner"]["age"], 3, "the state written at step 25");
        std::fs::create_dir_all(&stripped).unwrap();
        for f in ["scene.ron", "forces.csv", "series.csv", "summary.json", "stream_profile.csv"] {
            if broken.join(f).exists() {
                std::fs::copy(broken.join(f), stripped.join(f)).unwrap();
            }
        }
        checkpoint.as_object_mut().unwrap().remove("preconditioner");
        std::fs::write(stripped.join("checkpoint.json"), checkpoint.to_string()).unwrap();
        resume(&broken, Some(0.2), &options).unwrap();
        resume(&stripped, Some(0.2), &options).unwrap();
        assert_eq!(read(&whole, "forces.csv"), read(&broken, "forces.csv"), "forces.csv after the resume");
        assert_ne!(read(&whole, "forces.csv"), read(&stripped, "forces.csv"), "without the stored hierarchy");
        std::fs::remove_dir_all(&root).unwrap();
    }

    /// The elastic body's energy balance over a short run in the flow: the work of the fluid force on the
    /// body equals the change of its kinetic plus spring energy plus the damper's loss. The trapezoidal
    /// rule keeps this balance exactly in exact arithmetic (see `mps_solver::ElasticMount`), so what is
    /// left is rounding: each step adds at most a few ulps of the largest term (about 8 eps of the energy
    /// scale from the handful of products and sums per axis), so after n = 100 steps the residual is below
    /// n x 8 eps = 1.8e-13 of the scale; the tolerance is 1e-12. The work is also summed here from outside
    /// the solver (the force before each step times the displacement change of the step) and must agree
    /// with the solver's own sum to the same rounding.
    #[test]
    fn the_elastic_body_energy_balance_closes() {
        let scene = tunnel("Elastic(mass_ratio: 3.0, reduced_velocity: 1.0, damping_ratio: 0.05)", 0.4);
        let mut p = prepare(&scene).unwrap();
        let mut work = 0.0;
        for _ in 0..100 {
            let (_, before) = p.simulation.elastic_body(ids::FIRST_BODY).unwrap();
            p.simulation.advance().unwrap();
            p.observer.observe(&p.simulation);
            let (_, after) = p.simulation.elastic_body(ids::FIRST_BODY).unwrap();
            work += before.force.y * (after.displacement.y - before.displacement.y);
            assert_eq!(after.displacement.x, 0.0, "the in-line axis is locked");
            // The body is driven by the force the run reports (`body_force`, default the surface
            // integral; not the pair reaction, see `mps_solver::DrivingForce`): the force latched after
            // the step is that step's `fy` of forces.csv, bit for bit.
            let mut row = Vec::new();
            assert!(p.observer.last_row_into(&mut row));
            assert_eq!(after.force.y, row[2], "the elastic body's force against the reported fy");
        }
        let (mount, s) = p.simulation.elastic_body(ids::FIRST_BODY).unwrap();
        let energy = mount.energy(&s);
        let scale = s.work.abs().max(energy);
        assert!(
            energy > 0.0 && s.dissipated > 0.0,
            "the body moved: energy {energy}, damper {}",
            s.dissipated
        );
        let residual = (s.work - s.dissipated - energy) / scale;
        assert!(residual.abs() < 1e-12, "energy balance residual {residual:e}");
        assert!(((work - s.work) / scale).abs() < 1e-12, "work {work} against the solver's {}", s.work);
        // The summary carries the same balance.
        let Some(crate::setups::SetupMetrics::Cylinder(m)) = p.observer.metrics(&p.simulation).setup else {
            panic!("a tunnel")
        };
        let e = m.bodies[0].motion.as_ref().unwrap().energy.unwrap();
        assert!(e.residual.abs() < 1e-12 && e.work == s.work, "{e:?}");
    }

    /// An elastic body's settled response is read on the axis its mount moves along, in reference
    /// lengths; other motions have none. Synthetic poses: a transverse cycle of 0.6 m on a body of L = 2
    /// (0.3 L) and an in-line one of 0.1 m beside it.
    #[test]
    fn the_settled_amplitude_is_read_along_the_mount_in_reference_lengths() {
        use super::{BodyMotionSpec, MotionDof, MotionHistory};
        let elastic =
            |dof| BodyMotionSpec::Elastic { mass_ratio: 3.0, reduced_velocity: 5.0, damping_ratio: 0.0, dof };
        let time: Vec<f64> = (0..=6000).map(|i| i as f64 * 0.005).collect();
        let pose = |t: f64| {
            let phase = 2.0 * std::f64::consts::PI * 0.5 * t;
            DVec2::new(0.05 + 0.1 * phase.cos(), 0.6 * phase.sin())
        };
        for (spec, expected) in [
            (elastic(MotionDof::Transverse), Some(0.3)),
            (elastic(MotionDof::Both), Some(0.3)),
            (elastic(MotionDof::InLine), Some(0.05)),
            (BodyMotionSpec::Rotation { rate: 1.0 }, None),
        ] {
            let mut h = MotionHistory::new("c", ids::FIRST_BODY, &spec, 2.0, 3.0);
            h.displacement = time.iter().map(|&t| pose(t)).collect();
            let settled = h.settled_amplitude(&time, 1000..time.len()).map(|s| s.amplitude);
            match (settled, expected) {
                (Some(a), Some(e)) => assert!((a - e).abs() < 1e-9, "{spec:?}: {a} against {e}"),
                (a, e) => assert_eq!(a, e, "{spec:?}"),
            }
        }
    }
}
