//! Moving bodies: the rigid motion of a body's wall and dummy particles ([`RigidMotion`]), prescribed as
//! a function of time or integrated from the fluid force on an elastic mount ([`ElasticMount`]), and the
//! step's `move_bodies` phase that sets every particle of a moving body from its pose.
//!
//! A body moves as a rigid whole: particle `i` of a body with rest centre `c0` and rest offset `o_i`
//! (recorded when the motions are set, in the minimum image) sits at `wrap(c0 + d(t) + R(theta(t)) o_i)`
//! with velocity `v(t) + omega(t) x R(theta(t)) o_i`, and its wall normal turns with it. Positions are set
//! from the pose, never accumulated, so a run resumed at `t` moves the walls exactly as an unbroken one.
//!
//! Timing in the step: the walls are moved after the fluid's prediction, to their pose at `t + dt`, so the
//! pressure solve at `r*` sees the walls where the fluid is going (the density source pushes the fluid out
//! of the space the body enters, and the mixed source's divergence reads the wall velocity), and the next
//! step's viscous term at `r^{n+1}` sees walls and fluid at the same time level.
//!
//! The fluid force on a moving body needs no inertia correction: the tunnel frame is inertial, and the
//! body's own particles carry no momentum of the fluid. The elastic mount's equation uses the structural
//! mass only: the added mass is in the fluid force, which is either the surface integral the run reports
//! or the pair reactions ([`DrivingForce`]; the two differ, see there).

use glam::DVec2;
use mps_core::ParticleKind;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::{Simulation, SimulationError};

/// Where a body is and how fast it moves at one time: its displacement from the rest centre, its turn about
/// the centre, and their rates.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// Displacement of the centre from its rest position (m).
    pub displacement: DVec2,
    /// Counter-clockwise turn about the centre (rad).
    pub angle: f64,
    /// Velocity of the centre (m/s).
    pub velocity: DVec2,
    /// Angular velocity (rad/s, counter-clockwise).
    pub angular_velocity: f64,
    /// Acceleration of the centre (m/s^2): what the dummy layers' pressure extrapolation needs
    /// (`Operators::dummy_pressure`).
    pub acceleration: DVec2,
    /// Angular acceleration (rad/s^2).
    pub angular_acceleration: f64,
}

impl Pose {
    /// The acceleration of the body point at `arm` from the centre (turned with the body):
    /// `a + alpha x arm - omega^2 arm`.
    pub fn acceleration_at(&self, arm: DVec2) -> DVec2 {
        self.acceleration + self.angular_acceleration * arm.perp()
            - self.angular_velocity * self.angular_velocity * arm
    }
}

/// One point of a [`RigidMotion::Table`]: the pose at time `t`, between points linearly interpolated.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TablePoint {
    /// Time (s).
    pub t: f64,
    /// Displacement of the centre (m).
    pub displacement: DVec2,
    /// Turn about the centre (rad).
    pub angle: f64,
}

/// The degrees of freedom of an elastic mount.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Freedom {
    /// Across the stream (y) only.
    #[default]
    Transverse,
    /// Along the stream (x) only.
    InLine,
    /// Both, with the same mass, stiffness and damping in x and y.
    Both,
}

impl Freedom {
    /// Which axes (x, y) move.
    fn axes(self) -> [bool; 2] {
        match self {
            Freedom::Transverse => [false, true],
            Freedom::InLine => [true, false],
            Freedom::Both => [true, true],
        }
    }
}

/// A rigid body on springs and dampers per unit span: `m d'' + c d' + k d = F` on each free axis, with `F`
/// the fluid force of the previous step (explicit staggered coupling).
///
/// The structure is integrated with the trapezoidal rule (Crank-Nicolson: `v1 - v0 = dt/m (F - c vbar -
/// k dbar)`, `d1 - d0 = dt vbar`, bars the means of the end values), which is unconditionally stable for
/// the structure and keeps the discrete energy balance exactly: `dKE + dPE + c dt vbar^2 = F (d1 - d0)`.
/// The coupling is explicit: the force lags the motion by one step. A body whose added mass `m_a` (`rho pi
/// D^2 / 4` per unit span for a circle, so `m_a / m = 1 / m*`) responds to its acceleration through the
/// lagged force obeys `a^{n+1} = -(m_a / m) a^n` in the limit of a stiff fluid response, which grows
/// unless `m_a < m`: the explicit coupling needs `m* > 1` (well above 1 in practice, as the MPS pressure
/// is noisy).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ElasticMount {
    /// Mass per unit span (kg/m).
    pub mass: f64,
    /// Stiffness per unit span (N/m per m).
    pub stiffness: f64,
    /// Damping per unit span (N s/m per m).
    pub damping: f64,
    /// Axes that move.
    pub freedom: Freedom,
}

/// The state of an elastic body: where it is, how fast it moves, the fluid force it will be driven with
/// next, and the energy bookkeeping since the start (part of a checkpoint).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ElasticState {
    /// Displacement (m).
    pub displacement: DVec2,
    /// Velocity (m/s).
    pub velocity: DVec2,
    /// Fluid force of the last step (N/m), as [`BodyMotion::force`] evaluates it, plus the collision force.
    pub force: DVec2,
    /// Work done by the fluid force on the body since the start (J/m): `sum F . (d1 - d0)`.
    pub work: f64,
    /// Energy the damper took since the start (J/m): `sum c dt vbar^2`.
    pub dissipated: f64,
}

impl ElasticMount {
    /// The acceleration the mount's equation gives in `state` under its latched force: `(F - c v - k d) /
    /// m` on each free axis.
    pub fn acceleration(&self, state: &ElasticState) -> DVec2 {
        let axes = self.freedom.axes();
        let a =
            (state.force - self.damping * state.velocity - self.stiffness * state.displacement) / self.mass;
        DVec2::new(if axes[0] { a.x } else { 0.0 }, if axes[1] { a.y } else { 0.0 })
    }

    /// Kinetic plus spring energy of `state` (J/m).
    pub fn energy(&self, state: &ElasticState) -> f64 {
        0.5 * self.mass * state.velocity.length_squared()
            + 0.5 * self.stiffness * state.displacement.length_squared()
    }

    /// Advances `state` by `dt` under the constant force `state.force` (trapezoidal rule, see the type).
    pub fn advance(&self, state: &mut ElasticState, dt: f64) {
        let (m, c, k) = (self.mass, self.damping, self.stiffness);
        let axes = self.freedom.axes();
        let mut d = state.displacement.to_array();
        let mut v = state.velocity.to_array();
        let f = state.force.to_array();
        for a in 0..2 {
            if !axes[a] {
                continue;
            }
            let (d0, v0) = (d[a], v[a]);
            // v1 (m + c dt/2 + k dt^2/4) = m v0 + dt (F - c v0/2 - k d0 - k dt v0 / 4), from substituting
            // d1 = d0 + dt (v0 + v1)/2 into the velocity update.
            let v1 = (m * v0 + dt * (f[a] - 0.5 * c * v0 - k * d0 - 0.25 * k * dt * v0))
                / (m + 0.5 * c * dt + 0.25 * k * dt * dt);
            let vbar = 0.5 * (v0 + v1);
            let d1 = d0 + dt * vbar;
            state.work += f[a] * (d1 - d0);
            state.dissipated += c * dt * vbar * vbar;
            d[a] = d1;
            v[a] = v1;
        }
        state.displacement = DVec2::from_array(d);
        state.velocity = DVec2::from_array(v);
    }
}

/// How a body moves. Angles in radians, frequencies in Hz.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub enum RigidMotion {
    /// It does not.
    #[default]
    Fixed,
    /// `d(t) = A r(tau) sin(2 pi f tau + phase) direction` with `tau = t - start` (nothing before `start`)
    /// and the amplitude ramp `r = min(1, tau / ramp)` (1 for `ramp = 0`), velocity and acceleration its
    /// exact derivatives (the ramp's kinks left out of the acceleration).
    Harmonic {
        /// Amplitude `A` (m).
        amplitude: f64,
        /// Frequency `f` (Hz).
        frequency: f64,
        /// Phase (rad).
        phase: f64,
        /// Unit direction of the displacement.
        direction: DVec2,
        /// Start time (s).
        start: f64,
        /// Duration of the linear amplitude ramp (s); 0 for none.
        ramp: f64,
    },
    /// A constant rotation rate about the centre from `t = 0`.
    Rotation {
        /// Angular velocity (rad/s, counter-clockwise).
        rate: f64,
    },
    /// A time table, linearly interpolated (the velocity is the slope of the segment, the acceleration zero
    /// between points); before the first point the body holds the first pose, after the last the last, at
    /// rest. Times strictly increasing.
    Table(Vec<TablePoint>),
    /// An elastically mounted body driven by the fluid force.
    Elastic(ElasticMount),
}

impl RigidMotion {
    /// The prescribed pose at time `t` (for [`RigidMotion::Elastic`] the rest pose: its pose is its state).
    pub fn pose_at(&self, t: f64) -> Pose {
        match self {
            RigidMotion::Fixed | RigidMotion::Elastic(_) => Pose::default(),
            RigidMotion::Harmonic { amplitude, frequency, phase, direction, start, ramp } => {
                let tau = t - start;
                if tau <= 0.0 {
                    return Pose::default();
                }
                let (r, dr) = if *ramp > 0.0 && tau < *ramp { (tau / ramp, 1.0 / ramp) } else { (1.0, 0.0) };
                let w = 2.0 * std::f64::consts::PI * frequency;
                let (s, c) = (w * tau + phase).sin_cos();
                Pose {
                    displacement: amplitude * r * s * *direction,
                    velocity: amplitude * (dr * s + r * w * c) * *direction,
                    acceleration: amplitude * w * (2.0 * dr * c - r * w * s) * *direction,
                    ..Pose::default()
                }
            }
            RigidMotion::Rotation { rate } => {
                Pose { angle: rate * t, angular_velocity: *rate, ..Pose::default() }
            }
            RigidMotion::Table(points) => table_pose(points, t),
        }
    }
}

/// The pose of a time table at `t` (see [`RigidMotion::Table`]).
fn table_pose(points: &[TablePoint], t: f64) -> Pose {
    let (Some(first), Some(last)) = (points.first(), points.last()) else { return Pose::default() };
    let at = |p: &TablePoint| Pose { displacement: p.displacement, angle: p.angle, ..Pose::default() };
    if t <= first.t {
        return at(first);
    }
    if t >= last.t {
        return at(last);
    }
    let k = points.partition_point(|p| p.t <= t);
    let (a, b) = (&points[k - 1], &points[k]);
    let span = b.t - a.t;
    let s = (t - a.t) / span;
    Pose {
        displacement: a.displacement + s * (b.displacement - a.displacement),
        angle: a.angle + s * (b.angle - a.angle),
        velocity: (b.displacement - a.displacement) / span,
        angular_velocity: (b.angle - a.angle) / span,
        ..Pose::default()
    }
}

/// The fluid force that drives an elastic body ([`BodyMotion::force`]), evaluated after each step.
///
/// Why the choice matters: with the minimum-pressure gradient the fluid's pair terms do not conserve
/// momentum (the fluid-fluid pairs carry a net force), so the body's pair reaction is not the fluid force
/// a surface sees. Measured in the paper tunnel at Re 100, D/dp 10: the pair reaction's pressure drag is
/// 0.30 against the surface integral's 1.03, and on a body oscillating at its natural frequency the pair
/// reaction carries almost none of the added-mass force, so an elastic body driven by it hardly feels the
/// fluid (`docs/validation.md`, "Moving bodies").
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum DrivingForce {
    /// The exact reaction of the pair terms the fluid receives from the body's particles
    /// ([`Simulation::reaction_forces`]) plus the collision force: the momentum the fluid loses to the body.
    #[default]
    PairReaction,
    /// The surface integral of the pressure interpolated to the body's surface
    /// (`Operators::surface_pressure_force` over `perimeter`, m) plus the viscous reaction on the state
    /// after the step (`Operators::viscous_body_force`) and the collision force: the force a tunnel run
    /// reports by default (`forces.csv`).
    SurfaceIntegral {
        /// Length of the body's surface (m).
        perimeter: f64,
    },
}

/// A moving body: its id, its rest centre, its motion and (for an elastic one) the force that drives it.
#[derive(Clone, Debug, PartialEq)]
pub struct BodyMotion {
    /// Body id of its particles (`Particles::body`).
    pub body: u32,
    /// Rest position of the centre the body turns about (m).
    pub center: DVec2,
    /// The motion.
    pub motion: RigidMotion,
    /// The fluid force that drives a [`RigidMotion::Elastic`] body (unused for the others).
    pub force: DrivingForce,
}

/// The moving bodies of a simulation and what `move_bodies` needs: the rest frame of every particle (by
/// particle id, as storage is reordered) and the elastic states.
#[derive(Clone, Debug, Default)]
pub(crate) struct Motions {
    bodies: Vec<BodyMotion>,
    /// Rest offset from its body's centre of each particle, by id (zero for particles of no moving body).
    offset: Vec<DVec2>,
    /// Rest normal, by id.
    normal: Vec<DVec2>,
    /// Elastic state per body (default for prescribed ones).
    states: Vec<ElasticState>,
    /// Current pose per body.
    poses: Vec<Pose>,
}

impl Motions {
    fn slot(&self, body: u32) -> Option<usize> {
        self.bodies.iter().position(|b| b.body == body)
    }

    /// The acceleration of the particle at storage index `i` as a point of its moving body, from the
    /// current pose (zero for a particle of no moving body), over the particles' `body` and `id` columns.
    pub(crate) fn wall_acceleration<'a>(
        &'a self,
        body: &'a [u32],
        id: &'a [u32],
    ) -> impl Fn(usize) -> DVec2 + Sync + 'a {
        move |i| {
            let Some(k) = self.slot(body[i]) else { return DVec2::ZERO };
            let pose = self.poses[k];
            pose.acceleration_at(DVec2::from_angle(pose.angle).rotate(self.offset[id[i] as usize]))
        }
    }
}

impl Simulation {
    /// Makes these bodies move from now on (replacing any earlier list; [`RigidMotion::Fixed`] entries are
    /// dropped). The particles' current positions and normals are taken as the rest frame, so call it on
    /// the state as built, before a checkpoint is restored; the bodies are put at their pose at the current
    /// time. An elastic body must be tracked ([`Simulation::track_bodies`]) for its fluid force, and every
    /// body must own particles: otherwise [`SimulationError::Motion`] and nothing changes.
    pub fn set_body_motions(&mut self, motions: Vec<BodyMotion>) -> Result<(), SimulationError> {
        let bodies: Vec<BodyMotion> =
            motions.into_iter().filter(|m| !matches!(m.motion, RigidMotion::Fixed)).collect();
        for b in &bodies {
            if !self.particles.body.contains(&b.body) {
                return Err(SimulationError::Motion { body: b.body, reason: "no particle has this body id" });
            }
            if matches!(b.motion, RigidMotion::Elastic(_)) && !self.tracked_bodies.contains(&b.body) {
                return Err(SimulationError::Motion {
                    body: b.body,
                    reason: "an elastic body must be tracked for its fluid force",
                });
            }
        }
        let p = &self.particles;
        let n = p.len();
        let mut m = Motions {
            offset: vec![DVec2::ZERO; n],
            normal: vec![DVec2::ZERO; n],
            states: vec![ElasticState::default(); bodies.len()],
            poses: vec![Pose::default(); bodies.len()],
            bodies,
        };
        if !m.bodies.is_empty() {
            for i in 0..n {
                if let Some(k) = m.slot(p.body[i]) {
                    let id = p.id[i] as usize;
                    m.offset[id] = self.domain.minimum_image(p.position[i] - m.bodies[k].center);
                    m.normal[id] = p.normal[i];
                }
            }
        }
        self.motions = m;
        if !self.motions.bodies.is_empty() {
            self.place_bodies(self.time);
            self.rebuild_neighbours()?;
        }
        Ok(())
    }

    /// The moving bodies' ids and current poses, in the order they were set.
    pub fn body_poses(&self) -> impl Iterator<Item = (u32, Pose)> + '_ {
        self.motions.bodies.iter().zip(&self.motions.poses).map(|(b, p)| (b.body, *p))
    }

    /// The current pose of `body` (`None` for a body that does not move).
    pub fn body_pose(&self, body: u32) -> Option<Pose> {
        self.motions.slot(body).map(|k| self.motions.poses[k])
    }

    /// The elastic state of `body` and its mount (`None` unless it is elastic).
    pub fn elastic_body(&self, body: u32) -> Option<(ElasticMount, ElasticState)> {
        let k = self.motions.slot(body)?;
        match self.motions.bodies[k].motion {
            RigidMotion::Elastic(mount) => Some((mount, self.motions.states[k])),
            _ => None,
        }
    }

    /// The elastic states of the moving bodies in their order (for a checkpoint; empty without motions).
    pub fn motion_states(&self) -> Vec<ElasticState> {
        self.motions.states.clone()
    }

    /// Restores the elastic states of a checkpoint (after [`Simulation::restore`]) and the poses they
    /// give. A list of another length than the moving bodies is refused ([`SimulationError::Motion`]).
    pub fn restore_motion_states(&mut self, states: Vec<ElasticState>) -> Result<(), SimulationError> {
        if states.len() != self.motions.bodies.len() {
            return Err(SimulationError::Motion {
                body: self.motions.bodies.first().map_or(u32::MAX, |b| b.body),
                reason: "the checkpoint's body states do not match the scene's moving bodies",
            });
        }
        self.motions.states = states;
        self.refresh_poses();
        Ok(())
    }

    /// Recomputes the poses at the current time from the motions and the elastic states (after a restore:
    /// the particles come from the checkpoint, the poses are a function of time and state).
    pub(crate) fn refresh_poses(&mut self) {
        let (m, t) = (&mut self.motions, self.time);
        for (k, b) in m.bodies.iter().enumerate() {
            m.poses[k] = pose_of(b, &m.states[k], t);
        }
    }

    /// Move-bodies phase, after the prediction: the elastic bodies advance over the step under the last
    /// step's force, then every moving body's particles go to their pose at `t + dt`. Returns whether
    /// anything moved.
    pub(crate) fn move_bodies(&mut self) -> bool {
        if self.motions.bodies.is_empty() {
            return false;
        }
        let dt = self.parameters.dt;
        for (b, s) in self.motions.bodies.iter().zip(self.motions.states.iter_mut()) {
            if let RigidMotion::Elastic(mount) = &b.motion {
                mount.advance(s, dt);
            }
        }
        self.place_bodies(self.time + dt);
        true
    }

    /// After the step's forces: the fluid force each elastic body will be driven with in the next step
    /// (the pair reactions plus the collision force and the wall guard's share).
    pub(crate) fn latch_body_forces(&mut self) {
        for slot in 0..self.motions.bodies.len() {
            let b = &self.motions.bodies[slot];
            if !matches!(b.motion, RigidMotion::Elastic(_)) {
                continue;
            }
            let Some(k) = self.tracked_bodies.iter().position(|&t| t == b.body) else { continue };
            let fluid = match b.force {
                DrivingForce::PairReaction => {
                    let r = self.reaction_forces[k];
                    r.pressure + r.viscous
                }
                DrivingForce::SurfaceIntegral { perimeter } => self.surface_force(b.body, perimeter),
            };
            self.motions.states[slot].force = fluid + self.collision_forces[k];
        }
    }

    /// The surface-integral pressure force plus the viscous reaction on `body` in the current state.
    fn surface_force(&self, body: u32, perimeter: f64) -> DVec2 {
        let (ops, boundary, prm) = (self.operators(), self.boundary(), &self.parameters);
        let p = &self.particles;
        ops.surface_pressure_force(body, &p.pressure, &boundary, perimeter)
            + ops.viscous_body_force(body, &p.velocity, &boundary, prm.density, prm.viscosity)
    }

    /// Puts every moving body's particles at its pose at time `t` (positions, velocities, normals).
    fn place_bodies(&mut self, t: f64) {
        let m = &mut self.motions;
        for (k, b) in m.bodies.iter().enumerate() {
            m.poses[k] = pose_of(b, &m.states[k], t);
        }
        let (m, domain) = (&self.motions, self.domain);
        let p = &mut self.particles;
        let (body, kind, id) = (&p.body, &p.kind, &p.id);
        p.position
            .par_iter_mut()
            .zip(p.velocity.par_iter_mut())
            .zip(p.normal.par_iter_mut())
            .enumerate()
            .for_each(|(i, ((x, u), n))| {
                if kind[i] == ParticleKind::Fluid {
                    return;
                }
                let Some(k) = m.slot(body[i]) else { return };
                let (pose, centre) = (m.poses[k], m.bodies[k].center);
                let id = id[i] as usize;
                let turn = DVec2::from_angle(pose.angle);
                let arm = turn.rotate(m.offset[id]);
                *x = domain.wrap(centre + pose.displacement + arm);
                *u = pose.velocity + pose.angular_velocity * arm.perp();
                *n = turn.rotate(m.normal[id]);
            });
    }
}

/// The pose of body `b` with elastic state `s` at time `t`.
fn pose_of(b: &BodyMotion, s: &ElasticState, t: f64) -> Pose {
    match b.motion {
        RigidMotion::Elastic(mount) => Pose {
            displacement: s.displacement,
            velocity: s.velocity,
            acceleration: mount.acceleration(s),
            ..Pose::default()
        },
        _ => b.motion.pose_at(t),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Free decay of an undamped and a lightly damped mount, no force: the trapezoidal rule keeps the
    /// amplitude of an undamped oscillator exactly (its amplification factor has modulus 1) and shifts the
    /// frequency to `(2/dt) atan(w dt / 2)`, a relative error `(w dt)^2 / 12` to leading order; with damping
    /// the decay `exp(-zeta w t)` is kept to the same order. Here `w dt = 2 pi / 200`, so the phase error
    /// after 5 periods is `5 x 2 pi x (w dt)^2 / 12 = 2.6e-3` rad: the tolerance 5e-3 of the amplitude.
    #[test]
    fn free_decay_follows_the_damped_oscillator() {
        let (m, fn_hz) = (2.0, 0.5);
        let w = 2.0 * std::f64::consts::PI * fn_hz;
        for zeta in [0.0, 0.02] {
            let mount = ElasticMount {
                mass: m,
                stiffness: m * w * w,
                damping: 2.0 * zeta * m * w,
                freedom: Freedom::Transverse,
            };
            let mut s = ElasticState { displacement: DVec2::new(0.0, 0.1), ..ElasticState::default() };
            let dt = 1.0 / fn_hz / 200.0;
            let steps = 1000;
            for _ in 0..steps {
                mount.advance(&mut s, dt);
            }
            let t = steps as f64 * dt;
            let wd = w * (1.0 - zeta * zeta).sqrt();
            let exact = 0.1
                * (-zeta * w * t).exp()
                * ((wd * t).cos() + zeta / (1.0 - zeta * zeta).sqrt() * (wd * t).sin());
            assert!(
                (s.displacement.y - exact).abs() < 5e-3 * 0.1,
                "zeta {zeta}: {} vs {exact}",
                s.displacement.y
            );
            assert_eq!(s.displacement.x, 0.0, "the in-line axis is locked");
            // The discrete energy balance holds to rounding (no force: energy lost = dissipated).
            let e0 = 0.5 * mount.stiffness * 0.01;
            let residual = mount.energy(&s) + s.dissipated - s.work - e0;
            assert!(residual.abs() < 1e-12 * e0 * steps as f64, "residual {residual:e}");
        }
    }

    #[test]
    fn prescribed_poses_and_their_rates() {
        let harmonic = |ramp: f64| RigidMotion::Harmonic {
            amplitude: 0.2,
            frequency: 0.5,
            phase: 0.0,
            direction: DVec2::Y,
            start: 1.0,
            ramp,
        };
        assert_eq!(harmonic(0.0).pose_at(0.5), Pose::default());
        let p = harmonic(0.0).pose_at(1.5);
        assert!((p.displacement.y - 0.2 * (std::f64::consts::PI * 0.5).sin()).abs() < 1e-15);
        // The velocity is the derivative of the displacement: a central difference with step e is off by
        // about e^2 w^3 A / 6 = 1e-10 x 31 x 0.2 / 6, far below the tolerance, and rounding adds eps A / e.
        for motion in [harmonic(0.0), harmonic(2.0)] {
            for t in [1.3, 2.1, 3.7] {
                let e = 1e-5;
                let fd =
                    (motion.pose_at(t + e).displacement - motion.pose_at(t - e).displacement) / (2.0 * e);
                assert!((fd - motion.pose_at(t).velocity).length() < 1e-8, "{motion:?} at {t}");
                // The same for the acceleration from the velocity (e^2 w^4 A / 6 and eps w A / e).
                let fd = (motion.pose_at(t + e).velocity - motion.pose_at(t - e).velocity) / (2.0 * e);
                assert!((fd - motion.pose_at(t).acceleration).length() < 1e-8, "{motion:?} at {t}");
            }
        }
        let table = RigidMotion::Table(vec![
            TablePoint { t: 0.0, displacement: DVec2::ZERO, angle: 0.0 },
            TablePoint { t: 2.0, displacement: DVec2::new(0.0, 0.4), angle: 0.2 },
        ]);
        let p = table.pose_at(0.5);
        assert!((p.displacement.y - 0.1).abs() < 1e-15 && (p.velocity.y - 0.2).abs() < 1e-15);
        assert!((p.angle - 0.05).abs() < 1e-15 && (p.angular_velocity - 0.1).abs() < 1e-15);
        assert_eq!(table.pose_at(3.0).velocity, DVec2::ZERO);
        let r = RigidMotion::Rotation { rate: 0.5 }.pose_at(2.0);
        assert_eq!((r.angle, r.angular_velocity), (1.0, 0.5));
        // A point 2 m from the centre of a steady turn accelerates towards it at omega^2 r = 0.5 m/s^2.
        assert_eq!(r.acceleration_at(DVec2::new(2.0, 0.0)), DVec2::new(-0.5, 0.0));
    }

    #[test]
    fn the_mount_acceleration_is_its_equation_of_motion() {
        let mount = ElasticMount { mass: 2.0, stiffness: 8.0, damping: 0.5, freedom: Freedom::Transverse };
        let state = ElasticState {
            displacement: DVec2::new(0.0, 0.1),
            velocity: DVec2::new(0.0, -0.4),
            force: DVec2::new(3.0, 1.0),
            ..ElasticState::default()
        };
        // (F - c v - k d) / m = (1 + 0.2 - 0.8) / 2 across; nothing along the fixed axis.
        let a = mount.acceleration(&state);
        assert_eq!(a.x, 0.0);
        assert!((a.y - 0.2).abs() < 1e-15, "{a}");
    }
}
