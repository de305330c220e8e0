//! Core types of the MPS solver: structure-of-arrays particle storage, particle kinds, the computational
//! domain with its periodic axes, the weight function and the reference constants taken from the initial
//! lattice.
//!
//! What it is for: the data every other crate agrees on. What it is not for: physics loops (those live in
//! `mps-operators`), neighbour search (`mps-neighbours`) or files (the driver).
//!
//! Equations of the seed paper implemented here (Bellezi et al., "Flow conditioning modeling and application
//! to particle method"):
//! - Eq. 3, the weight function [`weight`]: `w(r) = re/r - 1` for `0 < r < re`, else 0.
//! - Eq. 4 evaluated on a perfect lattice, the reference particle number density `n0`
//!   ([`ReferenceConstants::number_density`]).
//! - Eq. 7, the Laplacian constant `lambda`, **as a lattice sum** rather than the paper's continuous integral
//!   ([`ReferenceConstants::lambda`]). Only the lattice value makes the Laplacian of `|r|^2` equal `2d` on the
//!   initial lattice; the integral is 35-50 % smaller and would scale viscosity and pressure by that factor.

mod domain;
mod kernel;
mod particles;

pub use domain::{Axis, Domain, DomainError};
pub use kernel::{KernelRadii, ReferenceConstants, weight};
pub use particles::{NO_BODY, ParticleKind, Particles, PermuteScratch, gather};

/// Number of spatial dimensions (`d` in Eqs. 5-7). The solver is two-dimensional.
pub const DIMENSIONS: usize = 2;

pub use glam::DVec2;
