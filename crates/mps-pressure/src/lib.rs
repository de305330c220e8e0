//! The implicit pressure step of MPS: assembly of the pressure Poisson equation (Eq. 8 of the seed paper,
//! with the relaxed density source of Koshizuka & Oka 1996 and the mixed divergence-plus-density source of
//! Tanaka & Masunaga 2010) into a `sprs` CSR matrix, and its solution by preconditioned conjugate gradient.
//!
//! What it is for: turning the number density `n*` (and optionally the divergence of `u*`) into pressure.
//! What it is not for: deciding which particles are free-surface (Dirichlet) particles, or applying the
//! pressure gradient: the driver does both with `mps-operators`.
//!
//! Sign convention: the system is written positive (semi-)definite,
//! `sum_j a_ij (P_i - P_j) + (alpha rho / dt^2) P_i = b_i`, `a_ij = (2d / (n0_lap lambda)) w(r_ij, re_lap)`,
//! i.e. `-Laplacian(P) = b`, over the pressure unknowns (fluid and first-layer wall particles that are not
//! Dirichlet). Dummy particles are not unknowns and do not couple; Dirichlet neighbours (`P = 0`) add to
//! the diagonal only. Sources (see [`SourceTerm`]):
//! - density (Eq. 8 relaxed): `b_i = gamma (rho / dt^2) (n*_i - n0) / n0`;
//! - mixed: `b_i = -(1 - gamma) (rho / dt) div(u*)_i + gamma (rho / dt^2) (n*_i - n0) / n0`.
//!
//! A system with no Dirichlet row and no compressibility (closed or periodic domain) is singular with the
//! constant as null space. Its pressure level is fixed by projecting the constant out of the right-hand side
//! and of every residual, and returning the zero-mean solution. Pinning one particle instead was measured to
//! blow up in every prototype test (density drift piles up at the pinned particle), so it is not offered.
//!
//! # Example
//!
//! A jittered periodic box of fluid (so that `n*` differs from `n0`) has no Dirichlet row: the system is
//! singular, and the solve returns the zero-mean pressure to the default tolerance:
//!
//! ```
//! use mps_core::{DVec2, Domain, KernelRadii, ParticleKind, ReferenceConstants};
//! use mps_neighbours::NeighbourList;
//! use mps_operators::Operators;
//! use mps_pressure::{PressureInputs, PressureSystem, SolverSettings, SourceTerm};
//!
//! let (l0, n) = (0.1, 12);
//! let domain = Domain::new(DVec2::ZERO, DVec2::splat(n as f64 * l0), [true, true])?;
//! let positions: Vec<DVec2> = (0..n * n)
//!     .map(|k| {
//!         let (i, j) = ((k % n) as f64, (k / n) as f64);
//!         let jitter = 0.05 * l0 * DVec2::new((1.3 * k as f64).sin(), (0.7 * k as f64).cos());
//!         domain.wrap(DVec2::new(i + 0.5, j + 0.5) * l0 + jitter)
//!     })
//!     .collect();
//! let kinds = vec![ParticleKind::Fluid; positions.len()];
//! let constants = ReferenceConstants::from_lattice(l0, KernelRadii::default());
//! let mut list = NeighbourList::new(domain, constants.max_radius(), 0.0)?;
//! list.build(&positions)?;
//! let ops = Operators::new(&positions, &kinds, &list, &constants);
//! let mut number_density = vec![0.0; positions.len()];
//! ops.number_density(&mut number_density);
//! let dirichlet = vec![false; positions.len()];
//! let inputs = PressureInputs {
//!     number_density: &number_density,
//!     divergence: None,
//!     dirichlet: &dirichlet,
//!     density: 1000.0,
//!     dt: 1e-3,
//!     source: SourceTerm::density(0.2),
//!     compressibility: 0.0,
//! };
//! let mut system = PressureSystem::new(SolverSettings::default());
//! system.assemble(&ops, &inputs)?;
//! assert!(system.is_singular());
//! let mut pressure = vec![0.0; positions.len()];
//! let report = system.solve(&mut pressure, &dirichlet, &kinds)?;
//! assert!(report.converged && report.relative_residual <= 1e-8);
//! let mean = pressure.iter().sum::<f64>() / pressure.len() as f64;
//! let largest = pressure.iter().fold(0.0f64, |m, p| m.max(p.abs()));
//! assert!(largest > 0.0 && mean.abs() < 1e-9 * largest);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod linalg;
mod multigrid;
mod pcg;
mod system;

pub use multigrid::{
    CoarseLevel, Cycle, MultigridOptions, Precision, PreconditionerState, Refresh, Residual,
};
pub use pcg::{Preconditioner, SolveReport, SolveTimes, SolverSettings};
pub use system::{PressureInputs, PressureSystem, SourceTerm};

use thiserror::Error;

/// Errors of the pressure solve.
#[derive(Debug, Error, PartialEq)]
pub enum PressureError {
    /// The solve produced a NaN or infinite residual: the inputs were already broken (a collapsed pair, a
    /// NaN position) or the matrix is not positive definite.
    #[error("pressure solve diverged at iteration {iteration}: residual {residual}")]
    Diverged {
        /// Iteration at which it was seen.
        iteration: usize,
        /// The residual.
        residual: f64,
    },
    /// A right-hand side entry is not finite.
    #[error("pressure source of particle {particle} is not finite ({value}): the step has blown up")]
    NonFiniteSource {
        /// Particle index.
        particle: usize,
        /// The value.
        value: f64,
    },
    /// A stored multigrid hierarchy ([`PreconditionerState`], from a checkpoint) does not fit together.
    #[error("the stored multigrid hierarchy is damaged ({0}): resume from an undamaged checkpoint")]
    DamagedHierarchy(String),
}

#[cfg(test)]
mod tests;
