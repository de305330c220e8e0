//! Assembly of the pressure Poisson equation.

use crate::PressureError;
use crate::linalg::{project_out_mean, spmv};
use crate::multigrid::PreconditionerState;
use crate::pcg::{Pcg, Preconditioner, SolveReport, SolveTimes, SolverSettings};
use mps_core::{ParticleKind, weight};
use mps_operators::Operators;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use sprs::CsMat;

/// Source term of the pressure Poisson equation.
///
/// Both relaxation coefficients are fractions of the density deviation corrected per step. With
/// `reference_dt: Some(dt_ref)` the fraction is the one for a step of `dt_ref` and scales as `dt /
/// dt_ref` at the run's step (a relaxation time `dt_ref / gamma`, the same correction per second at any
/// step). Why: a disordered arrangement holds a number-density deviation `eps` of order 1e-3 that no
/// displacement removes, and a per-step fraction pushes the particles by `gamma eps l0` every step, a
/// velocity `gamma eps l0 / dt` that grows as the step shrinks (docs/validation.md, "A smaller time
/// step"): with the per-step fraction a channel flow at a tenth of its step is noise.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum SourceTerm {
    /// Eq. 8 with a relaxation coefficient `gamma` on the right-hand side (usual values 0.01-0.2, default
    /// 0.2; below 1 it suppresses pressure oscillation, because only a fraction of the density error is
    /// corrected per step). The seed paper's "pressure smooth coefficient 0.075" is most likely this
    /// coefficient.
    Density {
        /// `gamma`, in (0, 1].
        relaxation: f64,
        /// The step (s) `relaxation` is given for; `None` (the default): the run's own step.
        #[serde(default)]
        reference_dt: Option<f64>,
    },
    /// Tanaka & Masunaga (2010): the divergence of `u*` weighted by `1 - gamma` plus the relaxed density
    /// term weighted by `gamma` (0.01-0.05 in the literature). The divergence part controls noise; the
    /// density part stops the long-run drift of the volume.
    Mixed {
        /// `gamma`, in [0, 1].
        relaxation: f64,
        /// The step (s) `relaxation` is given for; `None` (the default): the run's own step.
        #[serde(default)]
        reference_dt: Option<f64>,
    },
}

impl SourceTerm {
    /// The seed paper's source, Eq. 8 relaxed by `relaxation` per step.
    pub fn density(relaxation: f64) -> Self {
        SourceTerm::Density { relaxation, reference_dt: None }
    }

    /// The mixed source with `relaxation` per step.
    pub fn mixed(relaxation: f64) -> Self {
        SourceTerm::Mixed { relaxation, reference_dt: None }
    }

    /// The relaxation coefficient as given, and its reference step.
    pub fn relaxation(self) -> (f64, Option<f64>) {
        match self {
            SourceTerm::Density { relaxation, reference_dt }
            | SourceTerm::Mixed { relaxation, reference_dt } => (relaxation, reference_dt),
        }
    }

    /// The fraction of the density deviation corrected in a step of `dt`: `relaxation`, times `dt /
    /// reference_dt` when a reference step is given, at most 1 (a whole correction; an adaptive step
    /// longer than the scene's could otherwise ask for more, which the scene check cannot see).
    pub fn relaxation_at(self, dt: f64) -> f64 {
        match self.relaxation() {
            (gamma, Some(reference)) => (gamma * (dt / reference)).min(1.0),
            (gamma, None) => gamma,
        }
    }
}

impl Default for SourceTerm {
    fn default() -> Self {
        SourceTerm::Density { relaxation: 0.2, reference_dt: None }
    }
}

/// Per-step inputs of the assembly.
pub struct PressureInputs<'a> {
    /// Number density `n*` at the predicted positions, per particle.
    pub number_density: &'a [f64],
    /// Divergence of the predicted velocity, per particle (needed by [`SourceTerm::Mixed`] only).
    pub divergence: Option<&'a [f64]>,
    /// Dirichlet (`P = 0`, free-surface) flag per particle.
    pub dirichlet: &'a [bool],
    /// Fluid density `rho` (kg/m^3).
    pub density: f64,
    /// Time step (s).
    pub dt: f64,
    /// Source term.
    pub source: SourceTerm,
    /// Artificial compressibility `alpha` (1/Pa) added to the diagonal as `alpha rho / dt^2`; 0 for none.
    pub compressibility: f64,
}

/// The assembled system and the solver state, reused from step to step.
pub struct PressureSystem {
    row_of: Vec<u32>,
    particle_of_row: Vec<u32>,
    matrix: CsMat<f64>,
    rhs: Vec<f64>,
    solution: Vec<f64>,
    singular: bool,
    pcg: Pcg,
    settings: SolverSettings,
    scratch_indptr: Vec<usize>,
    scratch_indices: Vec<usize>,
    scratch_data: Vec<f64>,
    /// The rows before packing ([`PressureSystem::fill_matrix`]).
    wide: WideRows,
}

/// Matrix rows in slots of an upper bound of their length: row `r` is `cols`/`vals` from `start[r]`,
/// `len[r]` entries.
#[derive(Default)]
struct WideRows {
    start: Vec<usize>,
    cols: Vec<usize>,
    vals: Vec<f64>,
    len: Vec<usize>,
}

/// Marks a particle that is not a pressure unknown.
const NOT_UNKNOWN: u32 = u32::MAX;

impl PressureSystem {
    /// Empty system with the given solver settings.
    pub fn new(settings: SolverSettings) -> Self {
        Self {
            row_of: Vec::new(),
            particle_of_row: Vec::new(),
            matrix: CsMat::zero((0, 0)),
            rhs: Vec::new(),
            solution: Vec::new(),
            singular: false,
            pcg: Pcg::default(),
            settings,
            scratch_indptr: Vec::new(),
            scratch_indices: Vec::new(),
            scratch_data: Vec::new(),
            wide: WideRows::default(),
        }
    }

    /// Solver settings in use.
    pub fn settings(&self) -> &SolverSettings {
        &self.settings
    }

    /// The assembled matrix (rows and columns are the unknowns in [`PressureSystem::unknowns`] order).
    pub fn matrix(&self) -> &CsMat<f64> {
        &self.matrix
    }

    /// Right-hand side of the assembled system (after projection if singular).
    pub fn rhs(&self) -> &[f64] {
        &self.rhs
    }

    /// Particle index of each unknown.
    pub fn unknowns(&self) -> &[u32] {
        &self.particle_of_row
    }

    /// Whether the assembled system has the constant null space (no Dirichlet row, no compressibility).
    pub fn is_singular(&self) -> bool {
        self.singular
    }

    /// Assembles the system for the current positions. Returns an error if a source is not finite.
    pub fn assemble(
        &mut self,
        ops: &Operators<'_>,
        inputs: &PressureInputs<'_>,
    ) -> Result<(), PressureError> {
        let n = ops.positions.len();
        let kinds = ops.kinds;
        // Unknown numbering in particle order: deterministic and cache-friendly after cell reordering.
        self.row_of.clear();
        self.row_of.resize(n, NOT_UNKNOWN);
        self.particle_of_row.clear();
        for (i, kind) in kinds.iter().enumerate() {
            if kind.has_pressure() && !inputs.dirichlet[i] {
                self.row_of[i] = self.particle_of_row.len() as u32;
                self.particle_of_row.push(i as u32);
            }
        }
        let rows = self.particle_of_row.len();
        let has_dirichlet = (0..n).any(|i| kinds[i].has_pressure() && inputs.dirichlet[i]);
        self.singular = !has_dirichlet && inputs.compressibility == 0.0;

        let c = ops.constants;
        let re = c.laplacian_radius;
        let coefficient = c.laplacian_coefficient();
        let diagonal_shift = inputs.compressibility * inputs.density / (inputs.dt * inputs.dt);

        self.fill_matrix(ops, re, coefficient, diagonal_shift);

        // Right-hand side.
        let particle_of_row = &self.particle_of_row;
        let n0 = c.number_density;
        let rho = inputs.density;
        let dt = inputs.dt;
        self.rhs.clear();
        self.rhs.resize(rows, 0.0);
        let density_part =
            |i: usize, gamma: f64| gamma * rho / (dt * dt) * (inputs.number_density[i] - n0) / n0;
        let relaxation = inputs.source.relaxation_at(dt);
        match inputs.source {
            SourceTerm::Density { .. } => {
                self.rhs.par_iter_mut().enumerate().for_each(|(r, b)| {
                    *b = density_part(particle_of_row[r] as usize, relaxation);
                });
            }
            SourceTerm::Mixed { .. } => {
                let div = inputs.divergence.expect("the mixed source needs the velocity divergence");
                self.rhs.par_iter_mut().enumerate().for_each(|(r, b)| {
                    let i = particle_of_row[r] as usize;
                    *b = -(1.0 - relaxation) * rho / dt * div[i] + density_part(i, relaxation);
                });
            }
        }
        if let Some(r) = self.rhs.iter().position(|b| !b.is_finite()) {
            return Err(PressureError::NonFiniteSource {
                particle: particle_of_row[r] as usize,
                value: self.rhs[r],
            });
        }
        if self.singular {
            project_out_mean(&mut self.rhs);
        }
        Ok(())
    }

    /// The matrix rows in one walk of the neighbour rows: each row is written into a slot of its
    /// particle's candidate count plus one (an upper bound of its length), then the rows are packed into
    /// the CSR arrays. The same entries in the same order as a count pass followed by a fill pass,
    /// without the second walk (its minimum images and distances).
    fn fill_matrix(&mut self, ops: &Operators<'_>, re: f64, coefficient: f64, diagonal_shift: f64) {
        let rows = self.particle_of_row.len();
        let (mut indptr, mut indices, mut data) = {
            let old = std::mem::replace(&mut self.matrix, CsMat::zero((0, 0)));
            if old.rows() > 0 {
                old.into_raw_storage()
            } else {
                (
                    std::mem::take(&mut self.scratch_indptr),
                    std::mem::take(&mut self.scratch_indices),
                    std::mem::take(&mut self.scratch_data),
                )
            }
        };
        let (row_of, particle_of_row, kinds) = (&self.row_of, &self.particle_of_row, ops.kinds);
        let w = &mut self.wide;
        w.start.clear();
        w.start.push(0);
        let mut total = 0;
        for &i in particle_of_row {
            total += ops.neighbours.candidates(i as usize).len() + 1;
            w.start.push(total);
        }
        w.cols.resize(total, 0);
        w.vals.resize(total, 0.0);
        w.len.resize(rows, 0);
        let fill_row = |r: usize, cols: &mut [usize], vals: &mut [f64]| -> usize {
            let i = particle_of_row[r] as usize;
            let mut diagonal = diagonal_shift;
            let mut k = 0;
            let mut diagonal_slot = usize::MAX;
            let unknown = |j: usize| kinds[j].has_pressure();
            for nb in ops.neighbours.neighbours_where(i, ops.positions, re, unknown) {
                let a = coefficient * weight(nb.distance, re);
                diagonal += a;
                let col = row_of[nb.j];
                if col != NOT_UNKNOWN {
                    if diagonal_slot == usize::MAX && col as usize > r {
                        diagonal_slot = k;
                        k += 1;
                    }
                    cols[k] = col as usize;
                    vals[k] = -a;
                    k += 1;
                }
            }
            if diagonal_slot == usize::MAX {
                diagonal_slot = k;
                k += 1;
            }
            cols[diagonal_slot] = r;
            vals[diagonal_slot] = diagonal;
            // Neighbour rows are sorted by particle index and unknowns are numbered in particle order,
            // so columns are already increasing except where the diagonal was slotted in.
            debug_assert!(cols[..k].windows(2).all(|w| w[0] < w[1]), "row {r} not sorted");
            k
        };
        fill_rows(0..rows, &w.start, &mut w.cols, &mut w.vals, &mut w.len, &fill_row);
        indptr.clear();
        indptr.push(0);
        let mut nnz = 0;
        for &len in &w.len {
            nnz += len;
            indptr.push(nnz);
        }
        indices.resize(nnz, 0);
        data.resize(nnz, 0.0);
        let (start, wide_cols, wide_vals) = (&w.start, &w.cols, &w.vals);
        let pack = |r: usize, cols: &mut [usize], vals: &mut [f64]| -> usize {
            let from = start[r];
            cols.copy_from_slice(&wide_cols[from..from + cols.len()]);
            vals.copy_from_slice(&wide_vals[from..from + vals.len()]);
            cols.len()
        };
        fill_rows(0..rows, &indptr, &mut indices, &mut data, &mut w.len, &pack);
        self.matrix = CsMat::new((rows, rows), indptr, indices, data);
    }

    /// Solves the assembled system, warm-started from `pressure` (per particle), and writes the result back
    /// into `pressure` (Dirichlet particles get 0, dummies are left untouched).
    pub fn solve(
        &mut self,
        pressure: &mut [f64],
        dirichlet: &[bool],
        kinds: &[ParticleKind],
    ) -> Result<SolveReport, PressureError> {
        let rows = self.particle_of_row.len();
        self.solution.clear();
        self.solution.extend(self.particle_of_row.iter().map(|&i| pressure[i as usize]));
        if self.singular {
            project_out_mean(&mut self.solution);
        }
        debug_assert_eq!(self.solution.len(), rows);
        let report =
            self.pcg.solve(&self.matrix, &self.rhs, &mut self.solution, self.singular, &self.settings)?;
        for (r, &i) in self.particle_of_row.iter().enumerate() {
            pressure[i as usize] = self.solution[r];
        }
        for i in 0..pressure.len() {
            if kinds[i].has_pressure() && dirichlet[i] {
                pressure[i] = 0.0;
            }
        }
        Ok(report)
    }

    /// Matrix-vector product with the assembled matrix (for tests and diagnostics).
    pub fn apply(&self, x: &[f64], y: &mut [f64]) {
        spmv(&self.matrix, x, y);
    }

    /// The product the conjugate gradient's iterations compute (the matrix's columns as u32, 12 bytes a
    /// nonzero against [`PressureSystem::apply`]'s 16, and the settings' row sums), for benchmarks; `None`
    /// before the current matrix has been solved once.
    pub fn apply_as_solved(&self, x: &[f64], y: &mut [f64]) -> Option<()> {
        self.pcg.product(&self.matrix, &self.settings, x, y)
    }

    /// Makes the next solve rebuild its preconditioner from scratch: to be called when the particles (and
    /// so the unknowns) were renumbered, which a multigrid hierarchy kept across steps
    /// ([`crate::MultigridOptions::rebuild_every`]) cannot see from the matrix alone.
    pub fn invalidate_preconditioner(&mut self) {
        self.pcg.invalidate_preconditioner();
    }

    /// The multigrid hierarchy that the next solve would adapt instead of rebuilding
    /// ([`crate::MultigridOptions::rebuild_every`] above 1), for a checkpoint; `None` when the next solve
    /// rebuilds anyway (the default settings, or no hierarchy kept).
    pub fn preconditioner_state(&self) -> Option<PreconditionerState> {
        self.pcg.preconditioner_state(&self.settings)
    }

    /// Installs a checkpoint's hierarchy ([`PressureSystem::preconditioner_state`]), so that the next
    /// solves adapt it as the run that wrote the checkpoint did. Refuses a state whose levels do not fit
    /// together, naming the level; a state that does not fit the next matrix (another number of unknowns)
    /// is dropped by that solve, which then aggregates afresh. Call it after any change of the settings,
    /// which forgets a kept hierarchy.
    pub fn restore_preconditioner_state(&mut self, state: PreconditionerState) -> Result<(), PressureError> {
        state.check().map_err(PressureError::DamagedHierarchy)?;
        self.pcg.restore_preconditioner_state(state);
        Ok(())
    }

    /// Changes the preconditioner used by later solves.
    pub fn set_preconditioner(&mut self, preconditioner: Preconditioner) {
        self.settings.preconditioner = preconditioner;
    }

    /// The accumulated time of the solves' parts since [`PressureSystem::reset_solve_times`].
    pub fn solve_times(&self) -> SolveTimes {
        self.pcg.times
    }

    /// Zeroes [`PressureSystem::solve_times`].
    pub fn reset_solve_times(&mut self) {
        self.pcg.reset_times();
    }

    /// Changes the settings of later solves (tolerance, preconditioner and its options). A hierarchy kept
    /// across steps is rebuilt at the next solve, so that it never mixes two option sets.
    pub fn set_settings(&mut self, settings: SolverSettings) {
        self.settings = settings;
        self.pcg.invalidate_preconditioner();
    }
}

/// Fills the rows `rows` of row-major storage (row `r` is `indices`/`data` from `indptr[r]` to
/// `indptr[r + 1]`, relative to `indptr[rows.start]`) with `fill(row, columns, values)`, which returns
/// the entries it wrote, into `lens` (one a row, from `rows.start`), splitting the row range in halves with
/// `rayon::join`: parallel, and with no per-step allocation of row slices.
fn fill_rows<F>(
    rows: std::ops::Range<usize>,
    indptr: &[usize],
    indices: &mut [usize],
    data: &mut [f64],
    lens: &mut [usize],
    fill: &F,
) where
    F: Fn(usize, &mut [usize], &mut [f64]) -> usize + Sync,
{
    const SERIAL_ROWS: usize = 512;
    if rows.len() <= SERIAL_ROWS {
        let base = indptr[rows.start];
        for (r, len) in rows.clone().zip(lens.iter_mut()) {
            let (lo, hi) = (indptr[r] - base, indptr[r + 1] - base);
            *len = fill(r, &mut indices[lo..hi], &mut data[lo..hi]);
        }
        return;
    }
    let mid = rows.start + rows.len() / 2;
    let split = indptr[mid] - indptr[rows.start];
    let (left_indices, right_indices) = indices.split_at_mut(split);
    let (left_data, right_data) = data.split_at_mut(split);
    let (left_lens, right_lens) = lens.split_at_mut(mid - rows.start);
    rayon::join(
        || fill_rows(rows.start..mid, indptr, left_indices, left_data, left_lens, fill),
        || fill_rows(mid..rows.end, indptr, right_indices, right_data, right_lens, fill),
    );
}
