//! Per-particle operator evaluations (Eqs. 4-6).

use crate::boundary::{SurfaceFoot, WallModel, boundary_velocity};
use glam::{DMat2, DVec2};
use mps_core::{ParticleKind, ReferenceConstants, weight};
use mps_neighbours::{Neighbour, NeighbourList};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Pair form of the pressure gradient (Eq. 5 with `Phi = P`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub enum GradientForm {
    /// `(P_j - P_hat_i)` with `P_hat_i` the minimum pressure over `i` and its neighbours (Koshizuka
    /// & Oka's stabilised form). Every pair force is repulsive, which keeps particles from clumping; not momentum
    /// conserving. The robust default.
    #[default]
    MinimumPressure,
    /// `(P_j - P_i)`, Eq. 5 as printed in the paper.
    Difference,
    /// `(P_i + P_j)`, antisymmetric in the pair (momentum conserving) but biased: the prototype's
    /// hydrostatic column came out 7.5 % too high with it.
    Symmetric,
    /// `(P_i + P_j) - (P_hat_i + P_hat_j)`, Khayyer & Gotoh's CMPS form: antisymmetric in the pair
    /// (momentum conserving, as `Symmetric`) and never attracting (as `MinimumPressure`), so the exact
    /// pair reaction is the body's whole pressure force. Not exact for a linear pressure on the lattice.
    Conservative,
    /// `(P_j - P_i) + stabilisation (P_i - P_hat_i)`: the difference form (exact for a linear pressure on
    /// any arrangement with the corrective matrix) plus a fraction of the minimum-pressure form's
    /// repulsion `(P_i - P_hat_i) sum_j r_ij w_ij / |r_ij|^2`, which vanishes on the lattice and pushes a
    /// particle away from crowded neighbours in proportion to the local pressure range. 1 is
    /// `MinimumPressure` (up to rounding), 0 is `Difference`; the fraction in between measures how much of
    /// that repulsion the scheme needs for stability and how much of the wake's dissipation it causes.
    Blended {
        /// Fraction of the repulsion kept, in [0, 1].
        stabilisation: f64,
    },
}

impl GradientForm {
    /// Whether the pair factor needs `P_hat` ([`Operators::minimum_pressure`]).
    pub fn uses_minimum(self) -> bool {
        matches!(
            self,
            GradientForm::MinimumPressure | GradientForm::Conservative | GradientForm::Blended { .. }
        )
    }
}

/// Read-only view of what every operator needs: positions, kinds, the neighbour list and the lattice
/// reference constants.
#[derive(Clone, Copy)]
pub struct Operators<'a> {
    /// Positions (m), wrapped.
    pub positions: &'a [DVec2],
    /// Particle kinds.
    pub kinds: &'a [ParticleKind],
    /// Neighbour list built for these positions (within its skin).
    pub neighbours: &'a NeighbourList,
    /// Reference constants of the initial lattice.
    pub constants: &'a ReferenceConstants,
    /// Whether dummy particles carry pressure in [`Operators::minimum_pressure`] and
    /// [`Operators::pressure_gradient`] (values from [`Operators::dummy_pressure`]). Off unless
    /// [`Operators::with_dummy_pressure`] turns it on: the seed paper leaves dummies out.
    pub dummies_carry_pressure: bool,
    /// Per particle, whether it may have a boundary neighbour of a body ([`Operators::body_neighbourhood`]
    /// of the same neighbour list), so that the body-force and reaction sums skip the rest without a walk.
    /// `None`: every particle is walked.
    pub near_bodies: Option<&'a [bool]>,
}

impl<'a> Operators<'a> {
    /// Bundles the inputs.
    pub fn new(
        positions: &'a [DVec2],
        kinds: &'a [ParticleKind],
        neighbours: &'a NeighbourList,
        constants: &'a ReferenceConstants,
    ) -> Self {
        debug_assert_eq!(positions.len(), kinds.len());
        Self { positions, kinds, neighbours, constants, dummies_carry_pressure: false, near_bodies: None }
    }

    /// The same operators with the dummy layers carrying pressure in the pressure gradient (`on`).
    pub fn with_dummy_pressure(self, on: bool) -> Self {
        Self { dummies_carry_pressure: on, ..self }
    }

    /// The same operators with the mask of [`Operators::body_neighbourhood`], which must have been
    /// computed from this neighbour list (the same build) and these kinds and body ids.
    pub fn with_body_neighbourhood(self, near_bodies: &'a [bool]) -> Self {
        debug_assert_eq!(near_bodies.len(), self.positions.len());
        Self { near_bodies: Some(near_bodies), ..self }
    }

    /// Marks in `out` the fluid particles with a wall or dummy particle of any body (`body[j] !=
    /// NO_BODY`) among their neighbour-list candidates. The candidates are every particle within the list's
    /// radius plus skin at its build, so while the list stays valid no unmarked particle has a body
    /// particle within any query radius: the body sums ([`Operators::viscous_body_force`], the reactions)
    /// get exactly zero from it and may skip it. Depends only on the list's rows, kinds and body ids, so it
    /// is computed once per build.
    ///
    /// Why: a few hundred fluid particles touch a body; without the mask each body sum tests every
    /// candidate of every fluid particle.
    pub fn body_neighbourhood(&self, body: &[u32], out: &mut [bool]) {
        let on_body = |j: u32| {
            let j = j as usize;
            self.kinds[j] != ParticleKind::Fluid && body[j] != mps_core::NO_BODY
        };
        out.par_iter_mut().enumerate().for_each(|(i, near)| {
            *near = self.kinds[i] == ParticleKind::Fluid
                && self.neighbours.candidates(i).iter().any(|&j| on_body(j));
        });
    }

    /// Whether particle `i` may have a body neighbour (always, without the mask).
    #[inline]
    pub(crate) fn may_touch_body(&self, i: usize) -> bool {
        self.near_bodies.is_none_or(|m| m[i])
    }

    /// Whether neighbours of this kind take part in the pressure gradient.
    #[inline]
    pub(crate) fn carries_pressure(&self, kind: ParticleKind) -> bool {
        self.dummies_carry_pressure || kind.has_pressure()
    }

    /// Pressure of the dummy layers, extrapolated from the pressure unknowns (fluid and first wall layer)
    /// around each within the gradient radius, with the pressure gradient the wall's motion implies:
    /// `P_d = sum_j (P_j + rho (g - a_d) . (r_d - r_j)) w_dj / sum_j w_dj`, `g` the body acceleration and
    /// `a_d = wall_acceleration(d)` the acceleration of the dummy's own wall (zero for walls at rest). A
    /// Shepard average with the momentum equation's normal gradient at a wall the fluid moves with,
    /// `grad P = rho (g - a_wall)`, so a wall at rest under gravity, or a body accelerating through fluid
    /// at rest, sees no spurious gradient. `out` gets this for dummies and `pressure` for every other
    /// particle. A dummy with no pressure unknown in reach gets 0; no fluid particle's gradient reaches it
    /// either (the neighbour relation is symmetric).
    ///
    /// Why: without it, a fluid particle that slips below the first wall layer only has pressure-carrying
    /// neighbours above it, so the pressure gradient pushes it deeper into the wall. Why the wall's
    /// acceleration: an oscillating or vibrating body at 3-6 m/s^2 makes `rho a` over the two dummy rows
    /// a tenth of the dynamic pressure at D/dp 10, which the gradient would otherwise feel as a force
    /// pulling the fluid off (or into) the accelerating side.
    pub fn dummy_pressure(
        &self,
        pressure: &[f64],
        density: f64,
        g: DVec2,
        wall_acceleration: impl Fn(usize) -> DVec2 + Sync,
        out: &mut [f64],
    ) {
        let re = self.constants.gradient_radius;
        out.par_iter_mut().enumerate().for_each(|(i, o)| {
            if self.kinds[i] != ParticleKind::Dummy {
                *o = pressure[i];
                return;
            }
            let (mut sum, mut weights) = (0.0, 0.0);
            let unknown = |j: usize| self.kinds[j].has_pressure();
            let apparent = g - wall_acceleration(i);
            for nb in self.neighbours.neighbours_where(i, self.positions, re, unknown) {
                let w = weight(nb.distance, re);
                // nb.displacement = r_j - r_d.
                sum += w * (pressure[nb.j] - density * apparent.dot(nb.displacement));
                weights += w;
            }
            *o = if weights > 0.0 { sum / weights } else { 0.0 };
        });
    }

    /// Particle number density, Eq. 4, with the number-density radius, for every particle (all kinds take
    /// part as neighbours: the dummy layers exist for this).
    pub fn number_density(&self, out: &mut [f64]) {
        let re = self.constants.number_density_radius;
        out.par_iter_mut().enumerate().for_each(|(i, n)| {
            *n = self.neighbours.neighbours(i, self.positions, re).map(|nb| weight(nb.distance, re)).sum();
        });
    }

    /// Number density with the Laplacian radius, for every particle.
    pub fn laplacian_number_density(&self, out: &mut [f64]) {
        let re = self.constants.laplacian_radius;
        out.par_iter_mut().enumerate().for_each(|(i, n)| {
            *n = self.neighbours.neighbours(i, self.positions, re).map(|nb| weight(nb.distance, re)).sum();
        });
    }

    /// Gradient of a scalar field, Eq. 5, for every particle, with all neighbours taking part.
    pub fn gradient(&self, field: &[f64], out: &mut [DVec2]) {
        let re = self.constants.gradient_radius;
        let c = self.constants.gradient_coefficient();
        out.par_iter_mut().enumerate().for_each(|(i, g)| {
            let mut sum = DVec2::ZERO;
            for nb in self.neighbours.neighbours(i, self.positions, re) {
                sum += (field[nb.j] - field[i]) * nb.displacement * weight(nb.distance, re)
                    / (nb.distance * nb.distance);
            }
            *g = c * sum;
        });
    }

    /// `P_hat_i`: the minimum pressure over particle `i` and its pressure-carrying neighbours (fluid and
    /// wall; dummies too with [`Operators::with_dummy_pressure`]) within the gradient radius. Zero for
    /// particles that carry no pressure (dummies, unless they do).
    pub fn minimum_pressure(&self, pressure: &[f64], out: &mut [f64]) {
        let re = self.constants.gradient_radius;
        out.par_iter_mut().enumerate().for_each(|(i, m)| {
            // A dummy's own `P_hat` enters only the conservative form's pairs, but where dummies carry
            // pressure they need one.
            if !self.carries_pressure(self.kinds[i]) {
                *m = 0.0;
                return;
            }
            let mut min = pressure[i];
            let carries = |j: usize| self.carries_pressure(self.kinds[j]);
            for nb in self.neighbours.neighbours_where(i, self.positions, re, carries) {
                min = min.min(pressure[nb.j]);
            }
            *m = min;
        });
    }

    /// Pressure gradient on fluid particles (zero elsewhere), Eq. 5 with the pair form `form`; dummies take
    /// part only with [`Operators::with_dummy_pressure`] (in the paper they carry no pressure). `minimum` is [`Operators::minimum_pressure`] of `pressure`
    /// (ignored unless [`GradientForm::uses_minimum`]).
    ///
    /// `corrected`: multiply by the corrective matrix `C_i = [(d/n0) sum_j w r_ij (x) r_ij / |r_ij|^2]^-1`
    /// over the same neighbours (Khayyer & Gotoh 2011), which makes the
    /// gradient of a linear field exact on any particle arrangement, not only on the lattice. Where the
    /// moment matrix is near singular (fewer than four neighbours, or a determinant below 1e-3 of the
    /// lattice value) the plain gradient is used.
    pub fn pressure_gradient(
        &self,
        pressure: &[f64],
        minimum: &[f64],
        form: GradientForm,
        corrected: bool,
        out: &mut [DVec2],
    ) {
        let re = self.constants.gradient_radius;
        out.par_iter_mut().enumerate().for_each(|(i, g)| {
            if self.kinds[i] != ParticleKind::Fluid {
                *g = DVec2::ZERO;
                return;
            }
            let carries = |j: usize| self.carries_pressure(self.kinds[j]);
            let pairs = self.neighbours.neighbours_where(i, self.positions, re, carries);
            *g = self.gradient_over(pairs, pressure, i, (minimum[i], |j| minimum[j]), form, corrected);
        });
    }

    /// [`Operators::minimum_pressure`] into `minimum` and [`Operators::pressure_gradient`] of the
    /// minimum-pressure form into `gradient`, in one neighbour walk: both run over the same neighbours
    /// (the pressure carriers within the gradient radius), so the pairs the minimum visits are kept and
    /// summed again for the gradient. The same sums in the same order: the same bits as the two calls.
    pub fn minimum_pressure_and_gradient(
        &self,
        pressure: &[f64],
        corrected: bool,
        minimum: &mut [f64],
        gradient: &mut [DVec2],
    ) {
        /// Particles a task takes (one pair buffer each).
        const CHUNK: usize = 256;
        /// Pairs a buffer holds; a particle with more (a collapse) walks its neighbours again.
        const CAPACITY: usize = 64;
        let re = self.constants.gradient_radius;
        let form = GradientForm::MinimumPressure;
        let carries = |j: usize| self.carries_pressure(self.kinds[j]);
        minimum.par_chunks_mut(CHUNK).zip(gradient.par_chunks_mut(CHUNK)).enumerate().for_each(
            |(chunk, (mins, grads))| {
                let empty = Neighbour { j: 0, displacement: DVec2::ZERO, distance: 0.0 };
                let mut kept = [empty; CAPACITY];
                for (k, (m, g)) in mins.iter_mut().zip(grads.iter_mut()).enumerate() {
                    let i = chunk * CHUNK + k;
                    *g = DVec2::ZERO;
                    if !self.carries_pressure(self.kinds[i]) {
                        *m = 0.0;
                        continue;
                    }
                    let mut min = pressure[i];
                    let mut count = 0;
                    for nb in self.neighbours.neighbours_where(i, self.positions, re, carries) {
                        min = min.min(pressure[nb.j]);
                        if count < CAPACITY {
                            kept[count] = nb;
                        }
                        count += 1;
                    }
                    *m = min;
                    if self.kinds[i] != ParticleKind::Fluid {
                        continue;
                    }
                    *g = if count <= CAPACITY {
                        self.gradient_over(
                            kept[..count].iter().copied(),
                            pressure,
                            i,
                            (min, |_| 0.0),
                            form,
                            corrected,
                        )
                    } else {
                        let pairs = self.neighbours.neighbours_where(i, self.positions, re, carries);
                        self.gradient_over(pairs, pressure, i, (min, |_| 0.0), form, corrected)
                    };
                }
            },
        );
    }

    /// The pressure gradient of fluid particle `i` (Eq. 5, pair form `form`, with the corrective matrix
    /// when `corrected`) over `pairs`, its pressure-carrying neighbours within the gradient radius.
    /// `min_i` is `P_hat` of `i` and `min_j` gives a neighbour's; the minimum-pressure form reads only
    /// `min_i`, which lets the fused walk call this before the neighbours' minima exist.
    #[inline]
    fn gradient_over(
        &self,
        pairs: impl Iterator<Item = Neighbour>,
        pressure: &[f64],
        i: usize,
        (min_i, min_j): (f64, impl Fn(usize) -> f64),
        form: GradientForm,
        corrected: bool,
    ) -> DVec2 {
        let re = self.constants.gradient_radius;
        let c = self.constants.gradient_coefficient();
        let mut sum = DVec2::ZERO;
        let mut moment = DMat2::ZERO;
        let mut count = 0;
        for nb in pairs {
            let pair = pair_pressure(form, (pressure[i], min_i), (pressure[nb.j], min_j(nb.j)));
            let w = weight(nb.distance, re) / (nb.distance * nb.distance);
            sum += pair * nb.displacement * w;
            if corrected {
                let r = nb.displacement;
                moment += outer(r, r, w);
                count += 1;
            }
        }
        if corrected { corrective(c * moment, count) * (c * sum) } else { c * sum }
    }

    /// Velocity gradient tensor on fluid particles (zero elsewhere): column `b` is `d u / d x_b`, Eq. 5 per
    /// component over all neighbours (boundary particles present their prescribed velocity), with the
    /// corrective matrix when `corrected` (see [`Operators::pressure_gradient`]). `grad * dr` is then the
    /// first-order change of the velocity over a displacement `dr`.
    pub fn velocity_gradient(&self, velocity: &[DVec2], corrected: bool, out: &mut [DMat2]) {
        let re = self.constants.gradient_radius;
        let c = self.constants.gradient_coefficient();
        out.par_iter_mut().enumerate().for_each(|(i, g)| {
            if self.kinds[i] != ParticleKind::Fluid {
                *g = DMat2::ZERO;
                return;
            }
            let mut sum = DMat2::ZERO;
            let mut moment = DMat2::ZERO;
            let mut count = 0;
            for nb in self.neighbours.neighbours(i, self.positions, re) {
                let w = weight(nb.distance, re) / (nb.distance * nb.distance);
                let (r, du) = (nb.displacement, velocity[nb.j] - velocity[i]);
                sum += outer(du, r, w);
                if corrected {
                    moment += outer(r, r, w);
                    count += 1;
                }
            }
            *g = if corrected { (c * sum) * corrective(c * moment, count) } else { c * sum };
        });
    }

    /// Particle-shifting direction (Xu, Stansby & Laurence 2009): `l0^2 sum_j (r_i - r_j) / |r_ij|^3` over
    /// all neighbours within the number-density radius, on fluid particles (zero elsewhere). It vanishes on
    /// the lattice and points away from crowded neighbours; boundary particles take part, so fluid is
    /// pushed away from walls it crowds. The displacement is `beta U_max dt` times this.
    pub fn shifting_direction(&self, out: &mut [DVec2]) {
        let re = self.constants.number_density_radius;
        let l0 = self.constants.spacing;
        out.par_iter_mut().enumerate().for_each(|(i, s)| {
            if self.kinds[i] != ParticleKind::Fluid {
                *s = DVec2::ZERO;
                return;
            }
            let mut sum = DVec2::ZERO;
            for nb in self.neighbours.neighbours(i, self.positions, re) {
                sum -= nb.displacement / (nb.distance * nb.distance * nb.distance);
            }
            *s = l0 * l0 * sum;
        });
    }

    /// Velocity divergence (the Eq. 5 form applied to a vector) on fluid and wall particles, over fluid and
    /// wall neighbours; zero on dummies. A pair with a free-slip wall particle counts only the relative
    /// velocity along that particle's normal: fluid sliding along the wall lattice would otherwise read as
    /// compression ahead of each wall particle and expansion behind it, and the mixed source turns that
    /// into a pressure pattern locked to the lattice that drags on a wall that should carry no shear.
    pub fn divergence(&self, velocity: &[DVec2], boundary: &Boundary<'_>, out: &mut [f64]) {
        let re = self.constants.gradient_radius;
        let c = self.constants.gradient_coefficient();
        out.par_iter_mut().enumerate().for_each(|(i, d)| {
            if !self.kinds[i].has_pressure() {
                *d = 0.0;
                return;
            }
            let mut sum = 0.0;
            let unknown = |j: usize| self.kinds[j].has_pressure();
            let normal_i = self.free_slip_normal(boundary, i);
            for nb in self.neighbours.neighbours_where(i, self.positions, re, unknown) {
                sum += self.divergence_term(velocity, boundary, i, normal_i, &nb, weight(nb.distance, re));
            }
            *d = c * sum;
        });
    }

    /// The normal of a free-slip wall particle `k`, whose pairs count only the normal relative velocity.
    #[inline]
    fn free_slip_normal(&self, boundary: &Boundary<'_>, k: usize) -> Option<DVec2> {
        (self.kinds[k] != ParticleKind::Fluid && boundary.model_of(k) == WallModel::FreeSlip)
            .then(|| boundary.normal[k])
    }

    /// One pair's term of [`Operators::divergence`] (before the coefficient), with the pair's weight `w`
    /// and `normal_i` = [`Operators::free_slip_normal`] of `i`.
    #[inline]
    fn divergence_term(
        &self,
        velocity: &[DVec2],
        boundary: &Boundary<'_>,
        i: usize,
        normal_i: Option<DVec2>,
        nb: &Neighbour,
        w: f64,
    ) -> f64 {
        let mut du = velocity[nb.j] - velocity[i];
        if let Some(n) = normal_i.or_else(|| self.free_slip_normal(boundary, nb.j)) {
            du = du.dot(n) * n;
        }
        du.dot(nb.displacement) * w / (nb.distance * nb.distance)
    }

    /// [`Operators::number_density`] into `density` and [`Operators::divergence`] into `divergence` in
    /// one neighbour walk (both run over the neighbours within the same radius, the divergence over those
    /// that carry pressure): each sum gets the same terms in the same order as from its own walk, so the
    /// bits are those of the two calls. Only with the number-density radius equal to the gradient radius
    /// (the default); otherwise it makes the two calls.
    pub fn number_density_and_divergence(
        &self,
        velocity: &[DVec2],
        boundary: &Boundary<'_>,
        density: &mut [f64],
        divergence: &mut [f64],
    ) {
        let re = self.constants.gradient_radius;
        if self.constants.number_density_radius != re {
            self.number_density(density);
            self.divergence(velocity, boundary, divergence);
            return;
        }
        let c = self.constants.gradient_coefficient();
        density.par_iter_mut().zip(divergence.par_iter_mut()).enumerate().for_each(|(i, (n, d))| {
            if !self.kinds[i].has_pressure() {
                *n =
                    self.neighbours.neighbours(i, self.positions, re).map(|nb| weight(nb.distance, re)).sum();
                *d = 0.0;
                return;
            }
            let normal_i = self.free_slip_normal(boundary, i);
            // `sum` of the number density starts from -0.0 as `Iterator::sum` of f64 does.
            let (mut weights, mut sum) = (-0.0, 0.0);
            for nb in self.neighbours.neighbours(i, self.positions, re) {
                let w = weight(nb.distance, re);
                weights += w;
                if self.kinds[nb.j].has_pressure() {
                    sum += self.divergence_term(velocity, boundary, i, normal_i, &nb, w);
                }
            }
            *n = weights;
            *d = c * sum;
        });
    }

    /// Vorticity `dv/dx - du/dy` (1/s) on fluid particles (zero elsewhere): the curl of the Eq. 5 gradient
    /// applied to each velocity component, over all neighbours. Boundary particles present the velocity of
    /// their wall model, as in the viscous term: a no-slip wall shows its boundary-layer vorticity, a free-slip
    /// wall none. For output only; the time step does not use it.
    pub fn vorticity(&self, velocity: &[DVec2], boundary: &Boundary<'_>, out: &mut [f64]) {
        let re = self.constants.gradient_radius;
        let c = self.constants.gradient_coefficient();
        out.par_iter_mut().enumerate().for_each(|(i, w)| {
            if self.kinds[i] != ParticleKind::Fluid {
                *w = 0.0;
                return;
            }
            let mut sum = 0.0;
            // Looked up at the first boundary pair: particles away from walls never walk for it.
            let mut foot = None;
            for nb in self.neighbours.neighbours(i, self.positions, re) {
                let uj = if self.kinds[nb.j] == ParticleKind::Fluid {
                    velocity[nb.j]
                } else {
                    let foot = *foot.get_or_insert_with(|| self.surface_foot(i, boundary));
                    boundary.velocity_seen_by(nb.j, velocity[i], velocity[nb.j], nb.displacement, foot)
                };
                let du = uj - velocity[i];
                sum += (du.y * nb.displacement.x - du.x * nb.displacement.y) * weight(nb.distance, re)
                    / (nb.distance * nb.distance);
            }
            *w = c * sum;
        });
    }

    /// Laplacian of a scalar field, Eq. 6 with the Laplacian radius and lattice `lambda`, for every particle
    /// with all neighbours.
    pub fn laplacian(&self, field: &[f64], out: &mut [f64]) {
        let re = self.constants.laplacian_radius;
        let c = self.constants.laplacian_coefficient();
        out.par_iter_mut().enumerate().for_each(|(i, l)| {
            let mut sum = 0.0;
            for nb in self.neighbours.neighbours(i, self.positions, re) {
                sum += (field[nb.j] - field[i]) * weight(nb.distance, re);
            }
            *l = c * sum;
        });
    }

    /// Laplacian of the velocity on fluid particles (zero elsewhere), Eq. 6, with boundary neighbours
    /// presenting the velocity of their body's [`WallModel`] (`models[body]`). The viscous acceleration is
    /// `nu` times this.
    pub fn velocity_laplacian(&self, velocity: &[DVec2], boundary: &Boundary<'_>, out: &mut [DVec2]) {
        self.velocity_laplacian_corrected(velocity, boundary, None, out);
    }

    /// [`Operators::velocity_laplacian`] with the first-order correction when `gradient` (the velocity
    /// gradient tensor, [`Operators::velocity_gradient`]) is given: each pair contributes
    /// `(u_j - u_i - (grad u)_i r_ij) w_ij`, which removes the error a disordered neighbourhood makes
    /// from the linear part of the field (Souto-Iglesias et al. 2013; mps_operators `lapCorrection`). On
    /// the lattice `sum r_ij w_ij = 0` and the two agree.
    pub fn velocity_laplacian_corrected(
        &self,
        velocity: &[DVec2],
        boundary: &Boundary<'_>,
        gradient: Option<&[DMat2]>,
        out: &mut [DVec2],
    ) {
        let re = self.constants.laplacian_radius;
        let c = self.constants.laplacian_coefficient();
        out.par_iter_mut().enumerate().for_each(|(i, l)| {
            if self.kinds[i] != ParticleKind::Fluid {
                *l = DVec2::ZERO;
                return;
            }
            let ui = velocity[i];
            let g = gradient.map(|g| g[i]);
            let mut sum = DVec2::ZERO;
            // Looked up at the first boundary pair: particles away from walls never walk for it.
            let mut foot = None;
            for nb in self.neighbours.neighbours(i, self.positions, re) {
                let uj = if self.kinds[nb.j] == ParticleKind::Fluid {
                    velocity[nb.j]
                } else {
                    let foot = *foot.get_or_insert_with(|| self.surface_foot(i, boundary));
                    boundary.velocity_seen_by(nb.j, ui, velocity[nb.j], nb.displacement, foot)
                };
                let linear = g.map_or(DVec2::ZERO, |g| g * nb.displacement);
                sum += (uj - ui - linear) * weight(nb.distance, re);
            }
            *l = c * sum;
        });
    }
}

/// The boundary data the viscous term and the force evaluation need: per-particle body id, normal and
/// depth, and the wall model of each body id.
#[derive(Clone, Copy)]
pub struct Boundary<'a> {
    /// Body id per particle.
    pub body: &'a [u32],
    /// Outward normal per particle.
    pub normal: &'a [DVec2],
    /// Depth below the surface per particle (m).
    pub depth: &'a [f64],
    /// Wall model by body id; ids beyond the slice use [`WallModel::NoSlip`].
    pub models: &'a [WallModel],
}

impl Boundary<'_> {
    /// The wall model of boundary particle `j`'s body.
    #[inline]
    pub fn model_of(&self, j: usize) -> WallModel {
        self.models.get(self.body[j] as usize).copied().unwrap_or_default()
    }

    /// Effective velocity of boundary particle `j` for fluid particle `i`, whose nearest surface point is
    /// `foot` ([`Operators::surface_foot`]).
    #[inline]
    pub fn velocity_seen_by(
        &self,
        j: usize,
        fluid_velocity: DVec2,
        wall_velocity: DVec2,
        displacement: DVec2,
        foot: Option<SurfaceFoot>,
    ) -> DVec2 {
        boundary_velocity(
            self.model_of(j),
            fluid_velocity,
            wall_velocity,
            displacement,
            self.normal[j],
            self.depth[j],
            foot,
        )
    }

    /// Whether any wall model measures heights from a [`SurfaceFoot`].
    pub fn uses_surface_foot(&self) -> bool {
        self.models.iter().any(|m| m.uses_surface_foot())
    }
}

impl Operators<'_> {
    /// Fluid particle `i`'s nearest surface point among the surface points `x_k + d_k n_k` of its boundary
    /// neighbours within the Laplacian radius whose wall model uses one
    /// ([`crate::MirrorHeight::NearestSurface`]), or `None` (no such neighbour, or no such model). The
    /// first of equally near points in the neighbour order wins, so the answer is deterministic.
    pub fn surface_foot(&self, i: usize, boundary: &Boundary<'_>) -> Option<SurfaceFoot> {
        if !boundary.uses_surface_foot() {
            return None;
        }
        let re = self.constants.laplacian_radius;
        let keep =
            |k: usize| self.kinds[k] != ParticleKind::Fluid && boundary.model_of(k).uses_surface_foot();
        let mut best: Option<(f64, SurfaceFoot)> = None;
        for nb in self.neighbours.neighbours_where(i, self.positions, re, keep) {
            let (n, d) = (boundary.normal[nb.j], boundary.depth[nb.j]);
            // From the fluid particle to the surface point of k.
            let to_surface = nb.displacement + d * n;
            let distance2 = to_surface.length_squared();
            if best.is_none_or(|(b, _)| distance2 < b) {
                best = Some((distance2, SurfaceFoot { height: -nb.displacement.dot(n) - d, normal: n }));
            }
        }
        best.map(|(_, f)| f)
    }
}

/// `w a b^T` (column `k` is `a b_k w`): the pair term of the moment matrix and of the velocity gradient.
#[inline]
pub(crate) fn outer(a: DVec2, b: DVec2, w: f64) -> DMat2 {
    DMat2::from_cols(a * b.x * w, a * b.y * w)
}

/// The inverse of the gradient moment matrix, or the identity where it is near singular (too few
/// neighbours, or a determinant below 1e-3: on the lattice the matrix is the identity).
#[inline]
pub(crate) fn corrective(moment: DMat2, count: usize) -> DMat2 {
    if count < 4 || moment.determinant() < 1e-3 { DMat2::IDENTITY } else { moment.inverse() }
}

/// The scalar pair factor of the pressure gradient for the given form, from `(P, P_hat)` of `i` and `j`.
#[inline]
pub(crate) fn pair_pressure(form: GradientForm, (p_i, min_i): (f64, f64), (p_j, min_j): (f64, f64)) -> f64 {
    match form {
        GradientForm::MinimumPressure => p_j - min_i,
        GradientForm::Difference => p_j - p_i,
        GradientForm::Symmetric => p_j + p_i,
        GradientForm::Conservative => (p_i + p_j) - (min_i + min_j),
        GradientForm::Blended { stabilisation } => (p_j - p_i) + stabilisation * (p_i - min_i),
    }
}

#[cfg(test)]
mod tests;
