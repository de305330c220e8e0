//! Preconditioned conjugate gradient on a CSR matrix.

use crate::PressureError;
use crate::linalg::{columns_u32, dot, project_out_mean, spmv_u32, spmv_u32_split};
use crate::multigrid::{MultigridOptions, PreconditionerState};
use serde::{Deserialize, Serialize};
use sprs::CsMat;
use std::time::Instant;

/// Preconditioner of the conjugate-gradient solve.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Preconditioner {
    /// No preconditioning (plain CG); for comparison only.
    None,
    /// Diagonal scaling. Robust and fully parallel.
    Jacobi,
    /// Aggregation multigrid W-cycle (unsmoothed aggregation, symmetric Gauss-Seidel smoothing, dense
    /// coarsest solve), rebuilt every step from the matrix: iteration counts nearly independent of the
    /// particle count. The default: 11 iterations a step against 140 (DIC) and 290 (Jacobi) at 26k
    /// particles in the cylinder tunnel.
    #[default]
    Multigrid,
    /// Diagonal-based incomplete Cholesky (DIC, Meijerink & van der Vorst 1977 as used by OpenFOAM):
    /// `M = (D + L) D^-1 (D + L^T)` with `D` chosen so that the diagonal of `M` equals that of `A`. Same
    /// sparsity as the matrix, factorised in one serial sweep; the triangular solves are serial.
    IncompleteCholesky,
}

/// Settings of the pressure solve.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SolverSettings {
    /// Convergence when `||b - A x|| <= tolerance * ||b||`. Default 1e-8.
    pub tolerance: f64,
    /// Iteration cap; reaching it is reported as a non-converged step. Default 2000.
    pub max_iterations: usize,
    /// Preconditioner. Default [`Preconditioner::Multigrid`].
    pub preconditioner: Preconditioner,
    /// Options of [`Preconditioner::Multigrid`] (reuse of the hierarchy across steps, cycle shape, row
    /// sums); the defaults rebuild it every step. `split_sums` also applies to the conjugate-gradient
    /// product.
    pub multigrid: MultigridOptions,
}

impl Default for SolverSettings {
    fn default() -> Self {
        Self {
            tolerance: 1e-8,
            max_iterations: 2000,
            preconditioner: Preconditioner::default(),
            multigrid: MultigridOptions::default(),
        }
    }
}

/// Outcome of one solve.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SolveReport {
    /// Iterations used.
    pub iterations: usize,
    /// Final relative residual `||b - A x|| / ||b||` (0 when `b = 0`).
    pub relative_residual: f64,
    /// Whether the tolerance was met.
    pub converged: bool,
}

/// Wall-clock seconds of the parts of the solves, accumulated until reset: what a PCG iteration's time is
/// made of (the benchmark's floors read them, docs/performance.md).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SolveTimes {
    /// Building (or refreshing) the preconditioner: for the multigrid the aggregation, the Galerkin
    /// products, the block splits and the coarsest factor.
    pub setup: f64,
    /// The conjugate gradient's matrix-vector products.
    pub products: f64,
    /// Applying the preconditioner on the finest level (for the multigrid: its sweeps, residual and
    /// transfers, without the levels below).
    pub preconditioner_finest: f64,
    /// Applying the multigrid below the finest level (zero for the other preconditioners).
    pub preconditioner_coarse: f64,
    /// Everything else: the vector updates, dot products and projections.
    pub vectors: f64,
    /// Solves accumulated.
    pub solves: u64,
    /// PCG iterations accumulated.
    pub iterations: u64,
}

/// Work vectors of the solver, reused between solves.
#[derive(Default)]
pub(crate) struct Pcg {
    r: Vec<f64>,
    z: Vec<f64>,
    p: Vec<f64>,
    q: Vec<f64>,
    inverse_diagonal: Vec<f64>,
    /// Position of the diagonal entry in each CSR row (for DIC).
    diagonal_position: Vec<usize>,
    /// The matrix's column indices as u32, for the products and the multigrid's finest level.
    columns: Vec<u32>,
    multigrid: crate::multigrid::Multigrid,
    singular: bool,
    /// Solves since the multigrid hierarchy was last aggregated; `None` when it must be rebuilt (none
    /// yet, another preconditioner in between, or the particles were reordered).
    hierarchy_age: Option<usize>,
    /// Time of the solves since [`Pcg::reset_times`].
    pub(crate) times: SolveTimes,
}

impl Pcg {
    /// `y = a x` as the iterations compute it, with the u32 columns of the last solve (`None` if they are not
    /// `a`'s: no solve of `a` yet).
    pub(crate) fn product(
        &self,
        a: &CsMat<f64>,
        settings: &SolverSettings,
        x: &[f64],
        y: &mut [f64],
    ) -> Option<()> {
        if self.columns.len() != a.nnz() {
            return None;
        }
        let product = if settings.multigrid.split_sums { spmv_u32_split } else { spmv_u32 };
        product(a, &self.columns, x, y);
        Some(())
    }

    /// Zeroes the accumulated [`SolveTimes`].
    pub(crate) fn reset_times(&mut self) {
        self.times = SolveTimes::default();
    }

    /// Forces the next multigrid solve to aggregate afresh (the unknowns were renumbered).
    pub(crate) fn invalidate_preconditioner(&mut self) {
        self.hierarchy_age = None;
    }

    /// The multigrid hierarchy the next solve would adapt rather than rebuild (`None` when it rebuilds
    /// anyway: every solve aggregates with `rebuild_every` 1, or none is kept).
    pub(crate) fn preconditioner_state(&self, settings: &SolverSettings) -> Option<PreconditionerState> {
        let age = self.hierarchy_age?;
        (settings.preconditioner == Preconditioner::Multigrid && settings.multigrid.rebuild_every > 1)
            .then(|| self.multigrid.state(age))
    }

    /// Installs a checkpoint's hierarchy for the next solve to adapt.
    pub(crate) fn restore_preconditioner_state(&mut self, state: PreconditionerState) {
        self.hierarchy_age = Some(state.age);
        self.multigrid.install(state);
    }

    fn setup_preconditioner(&mut self, a: &CsMat<f64>, settings: &SolverSettings) {
        let kind = settings.preconditioner;
        let n = a.rows();
        let indptr = a.indptr();
        let indptr = indptr.raw_storage();
        let indices = a.indices();
        let data = a.data();
        self.diagonal_position.clear();
        self.diagonal_position.extend((0..n).map(|r| {
            (indptr[r]..indptr[r + 1]).find(|&k| indices[k] == r).expect("every row has its diagonal")
        }));
        self.inverse_diagonal.clear();
        columns_u32(a, &mut self.columns);
        if kind != Preconditioner::Multigrid {
            self.hierarchy_age = None;
        }
        match kind {
            Preconditioner::Multigrid => {
                let (singular, options) = (self.singular, settings.multigrid);
                self.multigrid.configure(options);
                let age = self.hierarchy_age.map_or(usize::MAX, |age| age + 1);
                if age < options.rebuild_every.max(1) && self.multigrid.fits(n, singular) {
                    self.multigrid.refresh(a, &self.columns, &self.diagonal_position, options.refresh);
                    self.hierarchy_age = Some(age);
                } else {
                    self.multigrid.setup(a, &self.columns, &self.diagonal_position, singular);
                    self.hierarchy_age = Some(0);
                }
            }
            Preconditioner::None => self.inverse_diagonal.resize(n, 1.0),
            Preconditioner::Jacobi => {
                self.inverse_diagonal.extend(self.diagonal_position.iter().map(|&k| 1.0 / data[k]));
            }
            Preconditioner::IncompleteCholesky => {
                // d_r = a_rr - sum_{k<r} a_rk^2 / d_k, stored as 1/d_r.
                self.inverse_diagonal.resize(n, 0.0);
                // The work vector q doubles as the running pivots (it is overwritten before use in solve).
                let mut d = std::mem::take(&mut self.q);
                d.clear();
                d.extend(self.diagonal_position.iter().map(|&k| data[k]));
                for r in 0..n {
                    let dr = d[r];
                    let inv = 1.0 / dr;
                    self.inverse_diagonal[r] = inv;
                    // Update the later rows this row couples to (upper part of row r = lower part of theirs).
                    for k in self.diagonal_position[r] + 1..indptr[r + 1] {
                        let c = indices[k];
                        d[c] -= data[k] * data[k] * inv;
                    }
                }
                // A non-positive pivot means the factorisation broke down; fall back to Jacobi there.
                for r in 0..n {
                    if !(self.inverse_diagonal[r] > 0.0 && self.inverse_diagonal[r].is_finite()) {
                        self.inverse_diagonal[r] = 1.0 / data[self.diagonal_position[r]];
                    }
                }
                std::mem::swap(&mut d, &mut self.q);
            }
        }
    }

    /// `z = M^-1 r`; returns `r . z`.
    fn precondition(&mut self, a: &CsMat<f64>, kind: Preconditioner) -> f64 {
        let clock = Instant::now();
        let rz = self.apply_preconditioner(a, kind);
        self.times.preconditioner_finest += clock.elapsed().as_secs_f64();
        rz
    }

    fn apply_preconditioner(&mut self, a: &CsMat<f64>, kind: Preconditioner) -> f64 {
        let n = a.rows();
        match kind {
            Preconditioner::Multigrid => {
                self.multigrid.apply(a, &self.columns, &self.r, &mut self.z);
                dot(&self.r, &self.z)
            }
            Preconditioner::None | Preconditioner::Jacobi => {
                let mut rz = 0.0;
                for i in 0..n {
                    let z = self.r[i] * self.inverse_diagonal[i];
                    self.z[i] = z;
                    rz += self.r[i] * z;
                }
                rz
            }
            Preconditioner::IncompleteCholesky => {
                let indptr = a.indptr();
                let indptr = indptr.raw_storage();
                let indices = a.indices();
                let data = a.data();
                let inv = &self.inverse_diagonal;
                let z = &mut self.z;
                // Forward: (D + L) y = r, where the lower part of row r holds L.
                for row in 0..n {
                    let mut s = self.r[row];
                    for k in indptr[row]..self.diagonal_position[row] {
                        s -= data[k] * z[indices[k]];
                    }
                    z[row] = s * inv[row];
                }
                // Backward: (I + D^-1 L^T) z = y.
                for row in (0..n).rev() {
                    let mut s = 0.0;
                    for k in self.diagonal_position[row] + 1..indptr[row + 1] {
                        s += data[k] * z[indices[k]];
                    }
                    z[row] -= s * inv[row];
                }
                dot(&self.r, &self.z)
            }
        }
    }

    /// Solves `a x = b` from the start in `x` to `settings.tolerance`, adding its parts to [`SolveTimes`].
    pub(crate) fn solve(
        &mut self,
        a: &CsMat<f64>,
        b: &[f64],
        x: &mut [f64],
        singular: bool,
        settings: &SolverSettings,
    ) -> Result<SolveReport, PressureError> {
        // Vector kernels are serial and fused: at 1e4-1e5 unknowns a rayon fork-join per vector operation
        // costs more than the operation on 2 cores; only the matrix-vector product is parallel.
        let n = b.len();
        for v in [&mut self.r, &mut self.z, &mut self.p, &mut self.q] {
            v.clear();
            v.resize(n, 0.0);
        }
        let b_norm = dot(b, b).sqrt();
        if n == 0 || b_norm == 0.0 {
            x.iter_mut().for_each(|v| *v = 0.0);
            return Ok(SolveReport { iterations: 0, relative_residual: 0.0, converged: true });
        }
        // `iterate` charges the setup, the products and the whole preconditioner application; the
        // multigrid's own clock splits off its coarse levels, and the rest of the solve is vector work.
        let (started, before) = (Instant::now(), self.times);
        let report = self.iterate(a, b, b_norm, x, singular, settings);
        let total = started.elapsed().as_secs_f64();
        let coarse = self.multigrid.take_coarse_seconds();
        let t = &mut self.times;
        let charged = (t.setup - before.setup)
            + (t.products - before.products)
            + (t.preconditioner_finest - before.preconditioner_finest);
        t.preconditioner_finest -= coarse;
        t.preconditioner_coarse += coarse;
        t.vectors += (total - charged).max(0.0);
        t.solves += 1;
        if let Ok(r) = &report {
            t.iterations += r.iterations as u64;
        }
        report
    }

    /// The conjugate-gradient iterations of [`Pcg::solve`], which times them.
    #[allow(clippy::needless_range_loop, reason = "each fused loop walks four vectors at once by index")]
    fn iterate(
        &mut self,
        a: &CsMat<f64>,
        b: &[f64],
        b_norm: f64,
        x: &mut [f64],
        singular: bool,
        settings: &SolverSettings,
    ) -> Result<SolveReport, PressureError> {
        let n = b.len();
        self.singular = singular;
        let clock = Instant::now();
        self.setup_preconditioner(a, settings);
        self.times.setup += clock.elapsed().as_secs_f64();
        let split = settings.multigrid.split_sums;
        let product = if split { spmv_u32_split } else { spmv_u32 };
        let clock = Instant::now();
        product(a, &self.columns, x, &mut self.q);
        self.times.products += clock.elapsed().as_secs_f64();
        for i in 0..n {
            self.r[i] = b[i] - self.q[i];
        }
        if singular {
            project_out_mean(&mut self.r);
        }
        let mut residual = dot(&self.r, &self.r).sqrt() / b_norm;
        if residual <= settings.tolerance {
            return Ok(SolveReport { iterations: 0, relative_residual: residual, converged: true });
        }
        let mut rz = self.precondition(a, settings.preconditioner);
        self.p.copy_from_slice(&self.z);
        for iteration in 1..=settings.max_iterations {
            let clock = Instant::now();
            product(a, &self.columns, &self.p, &mut self.q);
            self.times.products += clock.elapsed().as_secs_f64();
            let pq = dot(&self.p, &self.q);
            let alpha = rz / pq;
            if !alpha.is_finite() {
                return Err(PressureError::Diverged { iteration, residual });
            }
            let mut rr = 0.0;
            let mut r_sum = 0.0;
            for i in 0..n {
                x[i] += alpha * self.p[i];
                let r = self.r[i] - alpha * self.q[i];
                self.r[i] = r;
                rr += r * r;
                r_sum += r;
            }
            if singular {
                // Keep the residual in the range of the matrix (orthogonal to the constant).
                let mean = r_sum / n as f64;
                rr = 0.0;
                for r in self.r.iter_mut() {
                    *r -= mean;
                    rr += *r * *r;
                }
            }
            residual = rr.sqrt() / b_norm;
            if !residual.is_finite() {
                return Err(PressureError::Diverged { iteration, residual });
            }
            if residual <= settings.tolerance {
                if singular {
                    project_out_mean(x);
                }
                return Ok(SolveReport {
                    iterations: iteration,
                    relative_residual: residual,
                    converged: true,
                });
            }
            let rz_new = self.precondition(a, settings.preconditioner);
            let beta = rz_new / rz;
            rz = rz_new;
            for i in 0..n {
                self.p[i] = self.z[i] + beta * self.p[i];
            }
        }
        if singular {
            project_out_mean(x);
        }
        Ok(SolveReport { iterations: settings.max_iterations, relative_residual: residual, converged: false })
    }
}
