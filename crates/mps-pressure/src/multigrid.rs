//! Aggregation multigrid preconditioner (unsmoothed aggregation, Galerkin coarse operators, one
//! Gauss-Seidel sweep before (forward) and after (backward) the coarse correction, a W-cycle (each coarse
//! level visited twice: unsmoothed aggregation's V-cycle degrades with depth), dense Cholesky on the
//! coarsest level). Rebuilt from the matrix every step, so it follows the particles without any geometry.
//!
//! Why: the MPS pressure matrix is a weighted graph Laplacian whose condition number grows like
//! `(L / l0)^2`; Jacobi- or DIC-preconditioned CG then needs hundreds of iterations at 1e4-1e5 particles,
//! and the noisy density source changes the solution completely every step, so a warm start does not
//! help. A multigrid cycle removes the smooth error components that CG struggles with.

use crate::linalg::{split_dot, split_dot_by};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use sprs::CsMat;

/// Shape of the multigrid cycle.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Cycle {
    /// Every coarse level below the finest visited twice (the default): unsmoothed aggregation's
    /// V-cycle degrades with depth.
    #[default]
    W,
    /// Every level visited once: about half the coarse-level work of a W-cycle per application, at more
    /// PCG iterations.
    V,
}

/// What the multigrid keeps between the steps on which it is rebuilt
/// ([`MultigridOptions::rebuild_every`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Refresh {
    /// Keep the aggregates of every level and recompute the coarse matrices from the new matrix
    /// (Galerkin products): the aggregation passes are saved, the coarse operators stay exact.
    #[default]
    Galerkin,
    /// Keep the whole coarse hierarchy (aggregates, coarse matrices, coarsest factor) of the step it was
    /// built on; only the finest level's smoother and residual take the new matrix.
    Nothing,
}

/// The values the smoother and the residuals of the cycle read.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Precision {
    /// The matrix's own f64 values (the default).
    #[default]
    Double,
    /// The finest level (and any coarse level of at least `PARALLEL_ROWS` = 8,192 rows) keeps its
    /// block-ordered copy of the matrix with f32 values (8 bytes a nonzero against 12 with the u32
    /// column), which its smoother and residual read: the cycle is then a multigrid cycle of the rounded
    /// matrix there, still symmetric positive definite, and the conjugate gradient keeps the f64 matrix
    /// and its f64 tolerance. Measured in docs/performance.md (session 18).
    Single,
}

/// How the cycle forms the residual after the pre-smoothing sweep.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Residual {
    /// `r = b - A x`, one pass over the whole matrix (the default).
    #[default]
    Full,
    /// From the entries the forward Gauss-Seidel sweep did not use: the sweep leaves every row's
    /// equation satisfied for the values it read, so `r_i` is the change of the values it did not read
    /// (the rows after `i` in its block and every row outside it) times their entries. The sweep and
    /// the residual then read each nonzero once between them, against one and a half passes; the
    /// dropped part, `s_i - a_ii x_i`, is a rounding residual, so results change at rounding level.
    FromSweep,
}

/// Options of the multigrid preconditioner. The defaults are the hierarchy rebuilt every step and the
/// W-cycle, with every row sum in column order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MultigridOptions {
    /// The hierarchy is aggregated afresh on one solve out of this many (1: every solve, the default);
    /// the solves in between adapt the previous one as [`MultigridOptions::refresh`] says. A change of the
    /// number of unknowns or of singularity, and a reordering of the particles
    /// ([`crate::PressureSystem::invalidate_preconditioner`]), also rebuild it. With more than 1 the
    /// checkpoint stores the kept hierarchy ([`PreconditionerState`]), so that a resumed run gives the
    /// unbroken run's numbers. 0 is read as 1.
    pub rebuild_every: usize,
    /// What the solves between rebuilds keep. Default [`Refresh::Galerkin`].
    pub refresh: Refresh,
    /// Cycle shape. Default [`Cycle::W`].
    pub cycle: Cycle,
    /// Sum every matrix row of the cycle (smoother sweeps and residuals) and of the conjugate-gradient
    /// product in four interleaved partial sums instead of one running sum: the row sums are a chain of
    /// dependent additions that bounds these loops by the addition latency, and four chains run in
    /// parallel. The summation order is fixed (independent of the thread count), but it is not column
    /// order, so results change at rounding level. Default false.
    pub split_sums: bool,
    /// Values of the cycle's matrices. Default [`Precision::Double`].
    pub precision: Precision,
    /// The residual after the pre-smoothing sweep. Default [`Residual::Full`].
    pub residual: Residual,
}

impl Default for MultigridOptions {
    fn default() -> Self {
        Self {
            rebuild_every: 1,
            refresh: Refresh::default(),
            cycle: Cycle::default(),
            split_sums: false,
            precision: Precision::default(),
            residual: Residual::default(),
        }
    }
}

impl MultigridOptions {
    /// Whether the finest level reads a block-ordered copy ([`BlockSplit`]) even when it is too small to be
    /// smoothed in parallel (one serial block): the two non-default forms need that copy.
    fn every_level_split(&self) -> bool {
        self.precision == Precision::Single || self.residual == Residual::FromSweep
    }
}

/// Aggregation strength threshold: an off-diagonal counts as strong when it is at least this fraction of
/// the row's largest. With the MPS weight at 3.1 l0, 0.5 keeps the eight lattice neighbours within
/// `sqrt(2) l0` (3 x 3 aggregates, a coarsening factor of about 9 in 2-D).
const STRENGTH: f64 = 0.5;
/// The coarsest level is solved directly once it has at most this many unknowns.
const COARSEST: usize = 96;
/// Scale of the coarse-grid correction. Piecewise-constant prolongation under-corrects smooth errors (its
/// energy is too high by a factor near 2 per level); scaling the correction is the standard remedy for
/// unsmoothed aggregation (Braess 1995; Vanek et al.). Tuned by measurement with the W-cycle (PCG
/// iterations a step in the developed wake at 26k particles: 1.5: 13.5, 1.7: 12.1, 2.0: 11.1, 2.3: 11.1,
/// 2.6: 11.8), see docs/performance.md. Any positive scale keeps the preconditioner symmetric positive
/// definite: the smoothed error propagation stays below 1.
const OVER_CORRECTION: f64 = 2.0;
/// Level cap.
const MAX_LEVELS: usize = 12;
/// Levels with at least this many rows are smoothed block-parallel ([`block_gauss_seidel`]); smaller ones
/// serially, where a fork-join would cost more than the sweep.
const PARALLEL_ROWS: usize = 8192;
/// Rows per block of the parallel smoother and residual: fixed, so the result does not depend on the
/// number of threads. With the particles in cell order a block is a compact patch of the domain.
const BLOCK: usize = 1024;

/// Evaluates `$body` with `$data` bound to the values a [`BlockSplit`] keeps (f64 or f32).
macro_rules! with_values {
    ($split:expr, $data:ident => $body:expr) => {
        if $split.data32.is_empty() {
            let $data = &$split.data[..];
            $body
        } else {
            let $data = &$split.data32[..];
            $body
        }
    };
}

/// One coarse level of a [`PreconditionerState`]: the aggregation that made it from the level above
/// (`aggregate`: the row of this level every row of the level above belongs to) and its Galerkin matrix,
/// in compressed rows (`indptr`, `indices`, `data`, `diagonal`, stored beside it in the checkpoint).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CoarseLevel {
    pub(crate) aggregate: Vec<u32>,
    #[serde(flatten)]
    pub(crate) matrix: Csr,
}

/// The multigrid hierarchy that the solves between two rebuilds share
/// ([`MultigridOptions::rebuild_every`] above 1), as a checkpoint stores it. A run resumed from a
/// checkpoint installs it ([`crate::PressureSystem::restore_preconditioner_state`]) and preconditions its
/// next solves exactly as the unbroken run did; without it the resumed run would aggregate afresh where
/// the unbroken one adapted the kept hierarchy, and the two would part at rounding level. The finest
/// level is not stored: it is the next step's matrix. What is derived from the stored levels (the block
/// splits of the smoother, the coarsest level's factor) is recomputed by the same code from the same
/// values, so it carries the same bits.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PreconditionerState {
    /// Solves that adapted the hierarchy since it was aggregated (0: the last solve aggregated it).
    pub age: usize,
    /// Rows of the finest level: the pressure unknowns of the matrix it was built for.
    pub rows: usize,
    /// Whether that matrix had the constant null space.
    pub singular: bool,
    /// Levels 1, 2, ... (an empty list: a hierarchy of the finest level alone).
    pub levels: Vec<CoarseLevel>,
}

impl PreconditionerState {
    /// Checks that the levels fit together (every aggregate names a row of the next level, every matrix
    /// is a square CSR matrix with its diagonal where `diagonal` says and finite values), so that a
    /// damaged checkpoint is refused with a message instead of failing inside a cycle.
    pub fn check(&self) -> Result<(), String> {
        let mut rows_above = self.rows;
        for (k, level) in self.levels.iter().enumerate() {
            let (depth, m) = (k + 1, &level.matrix);
            let rows = m.indptr.len().checked_sub(1).ok_or(format!("level {depth}: no row starts"))?;
            if level.aggregate.len() != rows_above {
                return Err(format!(
                    "level {depth}: {} aggregates for the {rows_above} rows of the level above",
                    level.aggregate.len()
                ));
            }
            if level.aggregate.iter().any(|&a| a as usize >= rows) {
                return Err(format!("level {depth}: an aggregate beyond its {rows} rows"));
            }
            let nnz = m.indices.len();
            if m.indptr[0] != 0
                || m.indptr[rows] != nnz
                || m.data.len() != nnz
                || m.indptr.windows(2).any(|w| w[0] > w[1])
            {
                return Err(format!("level {depth}: the row starts do not match the {nnz} entries"));
            }
            if m.diagonal.len() != rows {
                return Err(format!(
                    "level {depth}: {} diagonal positions for {rows} rows",
                    m.diagonal.len()
                ));
            }
            for r in 0..rows {
                let (start, end) = (m.indptr[r], m.indptr[r + 1]);
                let d = m.diagonal[r];
                let columns = &m.indices[start..end];
                if !(start..end).contains(&d)
                    || m.indices[d] as usize != r
                    || columns.windows(2).any(|w| w[0] >= w[1])
                    || columns.iter().any(|&c| c as usize >= rows)
                {
                    return Err(format!(
                        "level {depth}: row {r} is not a row of a square matrix with its diagonal"
                    ));
                }
            }
            if m.data.iter().any(|v| !v.is_finite()) {
                return Err(format!("level {depth}: a value is not finite"));
            }
            rows_above = rows;
        }
        Ok(())
    }
}

/// A CSR matrix owned by a coarse level.
#[derive(Default, Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) struct Csr {
    pub(crate) indptr: Vec<usize>,
    pub(crate) indices: Vec<u32>,
    pub(crate) data: Vec<f64>,
    pub(crate) diagonal: Vec<usize>,
}

impl Csr {
    fn rows(&self) -> usize {
        self.indptr.len().saturating_sub(1)
    }
}

/// Borrowed CSR view (level 0 is the caller's matrix).
#[derive(Clone, Copy)]
struct View<'a> {
    indptr: &'a [usize],
    indices: &'a [u32],
    data: &'a [f64],
    diagonal: &'a [usize],
}

impl<'a> View<'a> {
    fn of(c: &'a Csr) -> Self {
        View { indptr: &c.indptr, indices: &c.indices, data: &c.data, diagonal: &c.diagonal }
    }
    fn rows(&self) -> usize {
        self.indptr.len() - 1
    }
}

#[derive(Default)]
struct Level {
    /// Matrix of this level (empty for level 0, whose matrix belongs to the caller).
    matrix: Csr,
    /// Aggregate (coarse row) of every row of this level.
    aggregate: Vec<u32>,
    /// Work vectors.
    x: Vec<f64>,
    b: Vec<f64>,
    r: Vec<f64>,
    /// The iterate before a block smoother sweep.
    snapshot: Vec<f64>,
    /// This level's matrix with every row split by block, for [`block_gauss_seidel`] (levels with at
    /// least [`PARALLEL_ROWS`] rows).
    blocks: BlockSplit,
}

/// A matrix with the entries of every row reordered for the block smoother: first the columns outside the
/// row's block (read from the snapshot, global index), then those inside it (read from the block's fresh
/// values, index relative to the block start). The smoother's inner loops then run without a branch per
/// entry, which a per-entry "is this column in my block" test costs (a third of the step at 26k particles
/// before this split, see docs/performance.md).
#[derive(Default)]
struct BlockSplit {
    /// Row starts (the matrix's own `indptr`: a row keeps its length).
    indptr: Vec<usize>,
    /// First in-block entry of every row.
    split: Vec<usize>,
    /// The diagonal entry of every row (among its in-block entries, which keep the row's column order:
    /// those before it are the block's lower triangle).
    diagonal: Vec<usize>,
    columns: Vec<u32>,
    /// The values ([`Precision::Double`]; empty with [`Precision::Single`]).
    data: Vec<f64>,
    /// The values rounded to f32 ([`Precision::Single`]; empty otherwise).
    data32: Vec<f32>,
    inverse_diagonal: Vec<f64>,
    /// Rows per block: [`BLOCK`] on levels smoothed in parallel, all rows (one serial block) otherwise.
    block: usize,
}

impl BlockSplit {
    fn is_built(&self) -> bool {
        self.block > 0
    }

    fn clear(&mut self) {
        self.block = 0;
    }

    /// Splits `a` into blocks of `block` rows, keeping f32 values when `single`.
    fn build(&mut self, a: View<'_>, block: usize, single: bool) {
        let n = a.rows();
        let nnz = a.indptr[n];
        self.block = block.max(1);
        let block = self.block;
        self.indptr.clear();
        self.indptr.extend_from_slice(a.indptr);
        self.split.resize(n, 0);
        self.diagonal.resize(n, 0);
        self.columns.resize(nnz, 0);
        let mut wide = std::mem::take(&mut self.data);
        wide.resize(nnz, 0.0);
        self.inverse_diagonal.resize(n, 0.0);
        // Cut the entry arrays at the block boundaries so that each block fills its own rows in parallel.
        let mut parts = Vec::with_capacity(n.div_ceil(block));
        let (mut columns, mut data) = (&mut self.columns[..], &mut wide[..]);
        let mut split = &mut self.split[..];
        let mut diagonal = &mut self.diagonal[..];
        let mut inverse_diagonal = &mut self.inverse_diagonal[..];
        for b in 0..n.div_ceil(block) {
            let (start, end) = (b * block, ((b + 1) * block).min(n));
            let len = a.indptr[end] - a.indptr[start];
            let (c, c_rest) = std::mem::take(&mut columns).split_at_mut(len);
            let (d, d_rest) = std::mem::take(&mut data).split_at_mut(len);
            let (s, s_rest) = std::mem::take(&mut split).split_at_mut(end - start);
            let (g, g_rest) = std::mem::take(&mut diagonal).split_at_mut(end - start);
            let (v, v_rest) = std::mem::take(&mut inverse_diagonal).split_at_mut(end - start);
            (columns, data, split, diagonal, inverse_diagonal) = (c_rest, d_rest, s_rest, g_rest, v_rest);
            parts.push((start, end, c, d, s, g, v));
        }
        parts.into_par_iter().for_each(|(start, end, columns, data, split, diagonal, inverse_diagonal)| {
            let base = a.indptr[start];
            for i in start..end {
                let mut out = a.indptr[i] - base;
                let inside = |j: usize| (start..end).contains(&j);
                for pass_inside in [false, true] {
                    if pass_inside {
                        split[i - start] = out + base;
                    }
                    for k in a.indptr[i]..a.indptr[i + 1] {
                        let j = a.indices[k] as usize;
                        if inside(j) == pass_inside {
                            if j == i {
                                diagonal[i - start] = out + base;
                            }
                            columns[out] = if pass_inside { (j - start) as u32 } else { j as u32 };
                            data[out] = a.data[k];
                            out += 1;
                        }
                    }
                }
                let d = a.data[a.diagonal[i]];
                inverse_diagonal[i - start] = 1.0 / if single { d as f32 as f64 } else { d };
            }
        });
        if single {
            self.data32.clear();
            self.data32.par_extend(wide.par_iter().with_min_len(4096).map(|&v| v as f32));
            wide.clear();
        } else {
            self.data32.clear();
        }
        self.data = wide;
    }
}

/// The multigrid hierarchy and its work space.
#[derive(Default)]
pub(crate) struct Multigrid {
    levels: Vec<Level>,
    level0_diagonal: Vec<usize>,
    coarse_factor: Vec<f64>,
    coarse_n: usize,
    singular: bool,
    scratch: Scratch,
    /// Cycle shape and row sums of [`Multigrid::apply`], set by [`Multigrid::configure`].
    options: MultigridOptions,
    /// Seconds spent below the finest level since [`Multigrid::take_coarse_seconds`].
    coarse_seconds: f64,
    /// The coarse levels were installed from a [`PreconditionerState`]: their block splits and the
    /// coarsest factor are still to be derived, which the next refresh does.
    installed: bool,
}

/// Buffers of the setup, reused from step to step.
#[derive(Default)]
struct Scratch {
    start: Vec<usize>,
    members: Vec<usize>,
    cursor: Vec<usize>,
    first_pass: Vec<u32>,
    /// The Galerkin product's coarse rows, [`GALERKIN_ROWS`] to a part, computed in parallel.
    parts: Vec<GalerkinPart>,
}

/// Coarse rows of one part of the Galerkin product, before they are joined into the level's matrix.
#[derive(Default)]
struct GalerkinPart {
    indices: Vec<u32>,
    data: Vec<f64>,
    /// Entries of every row of the part.
    lens: Vec<usize>,
    /// The diagonal's position in every row, from the row's start.
    diagonal: Vec<usize>,
    /// Slot of every coarse column in the row being built (`usize::MAX`: not in it).
    marker: Vec<usize>,
    row: Vec<(usize, f64)>,
}

/// Coarse rows a part of the parallel Galerkin product computes. Every row is computed by the same
/// sequential code whatever the parts, so the product's bits do not depend on this or on the threads.
const GALERKIN_ROWS: usize = 1024;

impl Multigrid {
    /// Builds the hierarchy for `a`, whose column indices are also given as `indices` (u32: a quarter less
    /// matrix traffic than sprs's usize in every pass). `singular` marks a matrix with the constant null
    /// space.
    pub(crate) fn setup(&mut self, a: &CsMat<f64>, indices: &[u32], diagonal: &[usize], singular: bool) {
        self.singular = singular;
        // A fresh hierarchy derives everything itself.
        self.installed = false;
        self.level0_diagonal.clear();
        self.level0_diagonal.extend_from_slice(diagonal);
        let indptr = a.indptr();
        let indptr = indptr.raw_storage();
        let mut depth = 0;
        if self.levels.is_empty() {
            self.levels.push(Level::default());
        }
        // Build level by level: level k's matrix lives in levels[k].matrix for k >= 1.
        loop {
            let n = if depth == 0 { a.rows() } else { self.levels[depth].matrix.rows() };
            if n <= COARSEST || depth + 1 >= MAX_LEVELS {
                break;
            }
            let coarse = {
                let current = std::mem::take(&mut self.levels[depth].matrix);
                let view = if depth == 0 {
                    View { indptr, indices, data: a.data(), diagonal: &self.level0_diagonal }
                } else {
                    View::of(&current)
                };
                let mut aggregate = std::mem::take(&mut self.levels[depth].aggregate);
                let nc = aggregate_rows(view, &mut aggregate, &mut self.scratch.first_pass);
                let mut next = if self.levels.len() > depth + 1 {
                    std::mem::take(&mut self.levels[depth + 1].matrix)
                } else {
                    Csr::default()
                };
                galerkin(view, &aggregate, nc, &mut next, &mut self.scratch);
                self.levels[depth].aggregate = aggregate;
                self.levels[depth].matrix = current;
                (nc, next)
            };
            let (nc, matrix) = coarse;
            if nc as f64 > 0.8 * n as f64 {
                // Aggregation stalled; solve what we have directly if small, else stop coarsening here.
                break;
            }
            if self.levels.len() <= depth + 1 {
                self.levels.push(Level::default());
            }
            self.levels[depth + 1].matrix = matrix;
            depth += 1;
        }
        self.levels.truncate(depth + 1);
        self.finish(a, indices, 0..self.levels.len());
        self.factor_coarsest(a, indices);
    }

    /// Sizes the work vectors of the levels `range` and splits them for the block smoother.
    fn finish(&mut self, a: &CsMat<f64>, indices: &[u32], range: std::ops::Range<usize>) {
        let indptr = a.indptr();
        let indptr = indptr.raw_storage();
        let last = self.levels.len() - 1;
        for (k, level) in self.levels.iter_mut().enumerate().take(range.end).skip(range.start) {
            let n = if k == 0 { a.rows() } else { level.matrix.rows() };
            level.x.resize(n, 0.0);
            level.b.resize(n, 0.0);
            level.r.resize(n, 0.0);
            // The non-default forms act on the finest level, which carries most of the cycle's traffic
            // (the coarse levels below PARALLEL_ROWS keep the serial sweep over their own matrix).
            let parallel = n >= PARALLEL_ROWS;
            if k < last && (parallel || (k == 0 && self.options.every_level_split())) {
                let view = if k == 0 {
                    View { indptr, indices, data: a.data(), diagonal: &self.level0_diagonal }
                } else {
                    View::of(&level.matrix)
                };
                let single = self.options.precision == Precision::Single;
                level.blocks.build(view, if parallel { BLOCK } else { n }, single);
            } else {
                level.blocks.clear();
            }
        }
    }

    /// Sets the options of the next setup or refresh and of later cycles (the precision and the residual
    /// form decide which levels the next setup splits into blocks).
    pub(crate) fn configure(&mut self, options: MultigridOptions) {
        self.options = options;
    }

    /// The seconds the cycles spent below the finest level since the last call.
    pub(crate) fn take_coarse_seconds(&mut self) -> f64 {
        std::mem::take(&mut self.coarse_seconds)
    }

    /// Whether a hierarchy for a matrix of `rows` rows (singular or not) is in place for
    /// [`Multigrid::refresh`].
    pub(crate) fn fits(&self, rows: usize, singular: bool) -> bool {
        !self.levels.is_empty() && self.levels[0].x.len() == rows && self.singular == singular
    }

    /// Adapts the hierarchy of an earlier step to `a` (the same number of rows, see [`Multigrid::fits`])
    /// without aggregating again: with [`Refresh::Galerkin`] the aggregates of every level are kept and
    /// the coarse matrices recomputed from `a`; with [`Refresh::Nothing`] the coarse levels stay as they
    /// were and only the finest level (smoother and residual) takes `a`. Either way the cycle stays a
    /// symmetric positive definite operator (a symmetric smoother pair around a symmetric positive
    /// definite coarse correction), so PCG stays correct; only its iteration count can rise.
    pub(crate) fn refresh(&mut self, a: &CsMat<f64>, indices: &[u32], diagonal: &[usize], refresh: Refresh) {
        self.level0_diagonal.clear();
        self.level0_diagonal.extend_from_slice(diagonal);
        if refresh == Refresh::Nothing && self.levels.len() > 1 {
            if std::mem::take(&mut self.installed) {
                self.finish(a, indices, 0..self.levels.len());
                self.factor_coarsest(a, indices);
            } else {
                self.finish(a, indices, 0..1);
            }
            return;
        }
        self.installed = false;
        let indptr = a.indptr();
        let indptr = indptr.raw_storage();
        for depth in 0..self.levels.len() - 1 {
            let current = std::mem::take(&mut self.levels[depth].matrix);
            let view = if depth == 0 {
                View { indptr, indices, data: a.data(), diagonal: &self.level0_diagonal }
            } else {
                View::of(&current)
            };
            let mut next = std::mem::take(&mut self.levels[depth + 1].matrix);
            let nc = next.rows();
            galerkin(view, &self.levels[depth].aggregate, nc, &mut next, &mut self.scratch);
            self.levels[depth].matrix = current;
            self.levels[depth + 1].matrix = next;
        }
        self.finish(a, indices, 0..self.levels.len());
        self.factor_coarsest(a, indices);
    }

    /// The coarse levels and aggregates, for a checkpoint (`age` is the caller's count).
    pub(crate) fn state(&self, age: usize) -> PreconditionerState {
        let levels = (1..self.levels.len())
            .map(|k| CoarseLevel {
                aggregate: self.levels[k - 1].aggregate.clone(),
                matrix: self.levels[k].matrix.clone(),
            })
            .collect();
        PreconditionerState { age, rows: self.levels[0].x.len(), singular: self.singular, levels }
    }

    /// Installs a checkpoint's hierarchy ([`PreconditionerState::check`]ed by the caller) for the next
    /// [`Multigrid::refresh`], which derives the rest.
    pub(crate) fn install(&mut self, state: PreconditionerState) {
        let depth = state.levels.len() + 1;
        self.levels.resize_with(depth, Level::default);
        self.levels.truncate(depth);
        self.levels[0].x.resize(state.rows, 0.0);
        for (k, level) in state.levels.into_iter().enumerate() {
            self.levels[k].aggregate = level.aggregate;
            self.levels[k + 1].matrix = level.matrix;
        }
        self.singular = state.singular;
        self.installed = true;
    }

    fn factor_coarsest(&mut self, a: &CsMat<f64>, indices: &[u32]) {
        let last = self.levels.len() - 1;
        let indptr_owned;
        let view = if last == 0 {
            indptr_owned = a.indptr().raw_storage().to_vec();
            View { indptr: &indptr_owned, indices, data: a.data(), diagonal: &self.level0_diagonal }
        } else {
            View::of(&self.levels[last].matrix)
        };
        let n = view.rows();
        self.coarse_n = n;
        let f = &mut self.coarse_factor;
        f.clear();
        f.resize(n * n, 0.0);
        for r in 0..n {
            for k in view.indptr[r]..view.indptr[r + 1] {
                f[r * n + view.indices[k] as usize] += view.data[k];
            }
        }
        if self.singular && n > 0 {
            // A + c 1 1^T is regular and, for a right-hand side orthogonal to the constant, has the
            // zero-mean solution of A x = b.
            let c = (0..n).map(|r| f[r * n + r]).sum::<f64>() / n as f64;
            f.iter_mut().for_each(|v| *v += c / n as f64);
        }
        // In-place Cholesky (lower triangle).
        for j in 0..n {
            let mut d = f[j * n + j];
            for k in 0..j {
                d -= f[j * n + k] * f[j * n + k];
            }
            let d = if d > 0.0 { d.sqrt() } else { f64::MIN_POSITIVE.sqrt() };
            f[j * n + j] = d;
            for i in j + 1..n {
                let mut s = f[i * n + j];
                for k in 0..j {
                    s -= f[i * n + k] * f[j * n + k];
                }
                f[i * n + j] = s / d;
            }
        }
    }

    /// `z = M^-1 r`: one W-cycle from a zero initial guess.
    pub(crate) fn apply(&mut self, a: &CsMat<f64>, indices: &[u32], r: &[f64], z: &mut [f64]) {
        let indptr = a.indptr();
        let indptr = indptr.raw_storage();
        let diagonal = std::mem::take(&mut self.level0_diagonal);
        let l0 = View { indptr, indices, data: a.data(), diagonal: &diagonal };
        self.levels[0].b.copy_from_slice(r);
        self.cycle(0, l0, true);
        z.copy_from_slice(&self.levels[0].x);
        self.level0_diagonal = diagonal;
    }

    fn cycle(&mut self, depth: usize, level0: View<'_>, zero_start: bool) {
        let last = self.levels.len() - 1;
        let split = self.options.split_sums;
        if depth == last {
            self.solve_coarsest(depth);
            return;
        }
        {
            let (head, tail) = self.levels.split_at_mut(depth + 1);
            let level = &mut head[depth];
            let view = if depth == 0 { level0 } else { View::of(&level.matrix) };
            let sweep = if zero_start {
                level.x.iter_mut().for_each(|v| *v = 0.0);
                Sweep::ForwardFromZero
            } else {
                Sweep::Forward
            };
            gauss_seidel(view, &level.blocks, &level.b, &mut level.x, &mut level.snapshot, sweep, split);
            let (blocks, r) = (&level.blocks, &mut level.r);
            match (self.options.residual, self.options.precision) {
                _ if !blocks.is_built() => residual(view, &level.b, &level.x, r, split),
                (Residual::FromSweep, _) => with_values!(blocks, data => {
                    residual_from_sweep(blocks, data, &level.x, &level.snapshot, zero_start, r, split)
                }),
                (Residual::Full, Precision::Single) => {
                    with_values!(blocks, data => block_residual(blocks, data, &level.b, &level.x, r, split))
                }
                (Residual::Full, Precision::Double) => residual(view, &level.b, &level.x, r, split),
            }
            let coarse = &mut tail[0];
            coarse.b.iter_mut().for_each(|v| *v = 0.0);
            for (i, &agg) in level.aggregate.iter().enumerate() {
                coarse.b[agg as usize] += level.r[i];
            }
        }
        // W-cycle: every coarse level below the finest is visited twice (the second visit continues from
        // the first one's result), unless it is the directly solved coarsest.
        let clock = (depth == 0).then(std::time::Instant::now);
        self.cycle(depth + 1, level0, true);
        if depth + 1 < last && self.options.cycle == Cycle::W {
            self.cycle(depth + 1, level0, false);
        }
        if let Some(clock) = clock {
            self.coarse_seconds += clock.elapsed().as_secs_f64();
        }
        let (head, tail) = self.levels.split_at_mut(depth + 1);
        let level = &mut head[depth];
        let coarse = &tail[0];
        let scale = OVER_CORRECTION;
        for (i, &agg) in level.aggregate.iter().enumerate() {
            level.x[i] += scale * coarse.x[agg as usize];
        }
        let view = if depth == 0 { level0 } else { View::of(&level.matrix) };
        gauss_seidel(
            view,
            &level.blocks,
            &level.b,
            &mut level.x,
            &mut level.snapshot,
            Sweep::Backward,
            split,
        );
    }

    fn solve_coarsest(&mut self, depth: usize) {
        let n = self.coarse_n;
        let f = &self.coarse_factor;
        let level = &mut self.levels[depth];
        let x = &mut level.x;
        x.copy_from_slice(&level.b);
        if self.singular {
            let mean = x.iter().sum::<f64>() / n.max(1) as f64;
            x.iter_mut().for_each(|v| *v -= mean);
        }
        for i in 0..n {
            let mut s = x[i];
            for k in 0..i {
                s -= f[i * n + k] * x[k];
            }
            x[i] = s / f[i * n + i];
        }
        for i in (0..n).rev() {
            let mut s = x[i];
            for k in i + 1..n {
                s -= f[k * n + i] * x[k];
            }
            x[i] = s / f[i * n + i];
        }
    }
}

/// Greedy aggregation over strong connections; returns the number of aggregates.
fn aggregate_rows(a: View<'_>, aggregate: &mut Vec<u32>, first_pass: &mut Vec<u32>) -> usize {
    const NONE: u32 = u32::MAX;
    let n = a.rows();
    aggregate.clear();
    aggregate.resize(n, NONE);
    let strong_limit = |i: usize| {
        let mut max = 0.0f64;
        for k in a.indptr[i]..a.indptr[i + 1] {
            if a.indices[k] as usize != i {
                max = max.max(a.data[k].abs());
            }
        }
        STRENGTH * max
    };
    let mut count = 0u32;
    // Pass 1: roots whose strong neighbourhood is still free take it whole.
    for i in 0..n {
        if aggregate[i] != NONE {
            continue;
        }
        let limit = strong_limit(i);
        let free = (a.indptr[i]..a.indptr[i + 1]).all(|k| {
            let j = a.indices[k] as usize;
            j == i || a.data[k].abs() < limit || aggregate[j] == NONE
        });
        if !free {
            continue;
        }
        aggregate[i] = count;
        for k in a.indptr[i]..a.indptr[i + 1] {
            let j = a.indices[k] as usize;
            if j != i && a.data[k].abs() >= limit {
                aggregate[j] = count;
            }
        }
        count += 1;
    }
    // Pass 2: leftovers join the aggregate of their strongest aggregated neighbour.
    first_pass.clear();
    first_pass.extend_from_slice(aggregate);
    for i in 0..n {
        if first_pass[i] != NONE {
            continue;
        }
        let mut best = (0.0, NONE);
        for k in a.indptr[i]..a.indptr[i + 1] {
            let j = a.indices[k] as usize;
            if j != i && first_pass[j] != NONE && a.data[k].abs() > best.0 {
                best = (a.data[k].abs(), first_pass[j]);
            }
        }
        if best.1 != NONE {
            aggregate[i] = best.1;
        } else {
            aggregate[i] = count;
            count += 1;
        }
    }
    count as usize
}

/// `A_c = P^T A P` for the piecewise-constant prolongation of `aggregate`: each coarse row sums the rows of
/// its members, columns merged by aggregate in the order met and then sorted; the rows are built in
/// parallel parts of [`GALERKIN_ROWS`] and joined in order.
fn galerkin(a: View<'_>, aggregate: &[u32], nc: usize, out: &mut Csr, scratch: &mut Scratch) {
    // Members of each aggregate (counting sort).
    let n = a.rows();
    let Scratch { start, members, cursor, parts, .. } = scratch;
    start.clear();
    start.resize(nc + 1, 0);
    for &g in aggregate {
        start[g as usize + 1] += 1;
    }
    for c in 0..nc {
        start[c + 1] += start[c];
    }
    members.clear();
    members.resize(n, 0);
    cursor.clear();
    cursor.extend_from_slice(start);
    for (i, &g) in aggregate.iter().enumerate() {
        members[cursor[g as usize]] = i;
        cursor[g as usize] += 1;
    }
    let count = nc.div_ceil(GALERKIN_ROWS);
    if parts.len() < count {
        parts.resize_with(count, GalerkinPart::default);
    }
    let (start, members) = (&start[..], &members[..]);
    parts[..count].par_iter_mut().enumerate().for_each(|(p, part)| {
        let rows = p * GALERKIN_ROWS..((p + 1) * GALERKIN_ROWS).min(nc);
        galerkin_rows(a, aggregate, start, members, rows, nc, part);
    });
    out.indptr.clear();
    out.indices.clear();
    out.data.clear();
    out.diagonal.clear();
    out.indptr.push(0);
    for part in &parts[..count] {
        for (&len, &diagonal) in part.lens.iter().zip(&part.diagonal) {
            out.diagonal.push(out.indptr[out.indptr.len() - 1] + diagonal);
            out.indptr.push(out.indptr[out.indptr.len() - 1] + len);
        }
        out.indices.extend_from_slice(&part.indices);
        out.data.extend_from_slice(&part.data);
    }
}

/// The coarse rows `rows` of [`galerkin`] into `part`.
fn galerkin_rows(
    a: View<'_>,
    aggregate: &[u32],
    start: &[usize],
    members: &[usize],
    rows: std::ops::Range<usize>,
    nc: usize,
    part: &mut GalerkinPart,
) {
    let GalerkinPart { indices, data, lens, diagonal, marker, row } = part;
    indices.clear();
    data.clear();
    lens.clear();
    diagonal.clear();
    marker.clear();
    marker.resize(nc, usize::MAX);
    for c in rows {
        let row_start = indices.len();
        for &i in &members[start[c]..start[c + 1]] {
            for k in a.indptr[i]..a.indptr[i + 1] {
                let g = aggregate[a.indices[k] as usize] as usize;
                if marker[g] == usize::MAX {
                    marker[g] = indices.len();
                    indices.push(g as u32);
                    data.push(a.data[k]);
                } else {
                    data[marker[g]] += a.data[k];
                }
            }
        }
        // Sort the row by column.
        row.clear();
        row.extend(indices[row_start..].iter().map(|&c| c as usize).zip(data[row_start..].iter().copied()));
        row.sort_unstable_by_key(|e| e.0);
        for (k, &(col, val)) in row.iter().enumerate() {
            indices[row_start + k] = col as u32;
            data[row_start + k] = val;
            if col == c {
                diagonal.push(k);
            }
        }
        // Reset the markers of this row.
        for &g in &indices[row_start..] {
            marker[g as usize] = usize::MAX;
        }
        lens.push(indices.len() - row_start);
        debug_assert_eq!(diagonal.len(), lens.len(), "coarse row {c} without its diagonal");
    }
}

/// The direction of a Gauss-Seidel sweep, and whether it starts from a zero iterate.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Sweep {
    Forward,
    /// Forward from `x = 0`: when row `i` is relaxed, only the block's rows before it are nonzero, so the
    /// sweep reads only the (block's) lower triangle and no snapshot. The terms it skips are products with
    /// an exact zero: removing them from the running sum leaves its bits unchanged (`s - 0 = s`, and a
    /// zero of either sign gives the same `x_i = 0 + s / a_ii`), so the result is bit-identical to the
    /// full sweep at half its matrix traffic.
    ForwardFromZero,
    Backward,
}

/// One Gauss-Seidel sweep (on the zero iterate for [`Sweep::ForwardFromZero`]).
fn gauss_seidel(
    a: View<'_>,
    blocks: &BlockSplit,
    b: &[f64],
    x: &mut [f64],
    snapshot: &mut Vec<f64>,
    sweep: Sweep,
    split: bool,
) {
    let n = a.rows();
    if blocks.is_built() {
        block_gauss_seidel(blocks, b, x, snapshot, sweep, split);
        return;
    }
    let mut relax = |i: usize| {
        let mut s = b[i];
        let end = if sweep == Sweep::ForwardFromZero { a.diagonal[i] } else { a.indptr[i + 1] };
        let (start, entries) = (a.indptr[i], a.indptr[i]..end);
        if split {
            s -= split_dot(&a.indices[entries.clone()], &a.data[entries], x);
        } else {
            for k in start..end {
                s -= a.data[k] * x[a.indices[k] as usize];
            }
        }
        let d = a.data[a.diagonal[i]];
        x[i] += s / d;
    };
    if sweep == Sweep::Backward {
        for i in (0..n).rev() {
            relax(i);
        }
    } else {
        for i in 0..n {
            relax(i);
        }
    }
}

/// A stored matrix value of the cycle: f64, or f32 widened on load ([`Precision::Single`]).
trait Value: Copy + Send + Sync + Into<f64> {}
impl Value for f64 {}
impl Value for f32 {}

/// Hybrid (block) Gauss-Seidel: the rows are cut into fixed blocks of [`BlockSplit::block`] consecutive
/// rows ([`BLOCK`] on the levels smoothed in parallel), swept in parallel; inside a block the sweep is
/// Gauss-Seidel, across blocks it reads the values from before the sweep (`snapshot`), i.e. Jacobi.
/// Because the blocks do not depend on the thread count and every block reads only its own fresh values
/// and the snapshot, the result is the same on any number of threads. The backward sweep is the
/// transpose of the forward one, so the cycle stays a symmetric preconditioner; for the weakly diagonally
/// dominant pressure matrix the block smoother converges (its splitting `D - |off-block part|` is
/// non-negative).
fn block_gauss_seidel(
    a: &BlockSplit,
    b: &[f64],
    x: &mut [f64],
    snapshot: &mut Vec<f64>,
    sweep: Sweep,
    split: bool,
) {
    if sweep != Sweep::ForwardFromZero {
        snapshot.clear();
        snapshot.extend_from_slice(x);
    }
    with_values!(a, data => block_sweep(a, data, b, x, snapshot, sweep, split));
}

/// [`block_gauss_seidel`] over the values `data` (`a.data` or `a.data32`).
fn block_sweep<T: Value>(
    a: &BlockSplit,
    data: &[T],
    b: &[f64],
    x: &mut [f64],
    snapshot: &[f64],
    sweep: Sweep,
    split_sums: bool,
) {
    let from_zero = sweep == Sweep::ForwardFromZero;
    x.par_chunks_mut(a.block).enumerate().for_each(|(block, xs)| {
        let start = block * a.block;
        let end = start + xs.len();
        let mut relax = |i: usize| {
            let mut s = b[i];
            let (row_start, split, row_end) = (a.indptr[i], a.split[i], a.indptr[i + 1]);
            // From zero the snapshot is zero and so is the block after row i (the skipped terms are exact
            // zeros, see [`Sweep::ForwardFromZero`]).
            let (outside, inside_end) =
                if from_zero { (split..split, a.diagonal[i]) } else { (row_start..split, row_end) };
            if split_sums {
                s -= split_dot(&a.columns[outside.clone()], &data[outside], snapshot);
                s -= split_dot(&a.columns[split..inside_end], &data[split..inside_end], xs);
            } else {
                for (&c, &v) in a.columns[outside.clone()].iter().zip(&data[outside]) {
                    s -= v.into() * snapshot[c as usize];
                }
                for (&c, &v) in a.columns[split..inside_end].iter().zip(&data[split..inside_end]) {
                    s -= v.into() * xs[c as usize];
                }
            }
            xs[i - start] += s * a.inverse_diagonal[i];
        };
        if sweep == Sweep::Backward {
            (start..end).rev().for_each(&mut relax);
        } else {
            (start..end).for_each(&mut relax);
        }
    });
}

/// `sum_k values[k] x(columns[k])`, in one running sum or in [`split_dot`]'s four.
#[inline]
fn row_dot<T: Value>(columns: &[u32], values: &[T], split: bool, x: impl Fn(usize) -> f64) -> f64 {
    if split {
        return split_dot_by(columns, values, x);
    }
    columns.iter().zip(values).fold(0.0, |s, (&c, &v)| s + v.into() * x(c as usize))
}

/// The residual `r = b - A x` of a level read from its block split with its values `data` (the matrix the
/// smoother used), as [`Residual::Full`] does with [`Precision::Single`].
fn block_residual<T: Value>(a: &BlockSplit, data: &[T], b: &[f64], x: &[f64], r: &mut [f64], split: bool) {
    r.par_chunks_mut(a.block).enumerate().for_each(|(block, rs)| {
        let start = block * a.block;
        for (k, out) in rs.iter_mut().enumerate() {
            let i = start + k;
            let (row_start, inside, row_end) = (a.indptr[i], a.split[i], a.indptr[i + 1]);
            let mut s = b[i];
            s -= row_dot(&a.columns[row_start..inside], &data[row_start..inside], split, |c| x[c]);
            s -= row_dot(&a.columns[inside..row_end], &data[inside..row_end], split, |c| x[start + c]);
            *out = s;
        }
    });
}

/// [`Residual::FromSweep`]: the residual after a forward sweep of [`block_gauss_seidel`], from the entries
/// the sweep did not read with their final values. When row `i` was relaxed its equation was solved
/// exactly for the values then in place: the snapshot outside the block (zero from a zero start) and the
/// block's rows after `i` (their values before the sweep: the snapshot's, or zero). So
/// `r_i = -sum_j a_ij (x_j - x_j^before)` over those entries only (the rounding residual of row `i`'s own
/// update dropped). `data` are the split's values.
fn residual_from_sweep<T: Value>(
    a: &BlockSplit,
    data: &[T],
    x: &[f64],
    snapshot: &[f64],
    from_zero: bool,
    r: &mut [f64],
    split: bool,
) {
    r.par_chunks_mut(a.block).enumerate().for_each(|(block, rs)| {
        let start = block * a.block;
        for (k, out) in rs.iter_mut().enumerate() {
            let i = start + k;
            let (outside, after) = (a.indptr[i]..a.split[i], a.diagonal[i] + 1..a.indptr[i + 1]);
            let (cols_out, vals_out) = (&a.columns[outside.clone()], &data[outside]);
            let (cols_after, vals_after) = (&a.columns[after.clone()], &data[after]);
            let mut s = 0.0;
            if from_zero {
                s -= row_dot(cols_out, vals_out, split, |c| x[c]);
                s -= row_dot(cols_after, vals_after, split, |c| x[start + c]);
            } else {
                s -= row_dot(cols_out, vals_out, split, |c| x[c] - snapshot[c]);
                s -= row_dot(cols_after, vals_after, split, |c| x[start + c] - snapshot[start + c]);
            }
            *out = s;
        }
    });
}

/// `r = b - A x`.
fn residual(a: View<'_>, b: &[f64], x: &[f64], r: &mut [f64], split: bool) {
    let row = |i: usize| {
        let mut s = b[i];
        let entries = a.indptr[i]..a.indptr[i + 1];
        if split {
            return s - split_dot(&a.indices[entries.clone()], &a.data[entries], x);
        }
        for k in entries {
            s -= a.data[k] * x[a.indices[k] as usize];
        }
        s
    };
    if a.rows() >= PARALLEL_ROWS {
        r.par_chunks_mut(BLOCK).enumerate().for_each(|(block, rs)| {
            for (k, v) in rs.iter_mut().enumerate() {
                *v = row(block * BLOCK + k);
            }
        });
    } else {
        for (i, v) in r.iter_mut().enumerate() {
            *v = row(i);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 9-point graph Laplacian on an `nx` x `ny` grid (weights 1 and 0.5, diagonal their sum plus a
    /// small shift), rows sorted by column.
    fn grid_matrix(nx: usize, ny: usize) -> Csr {
        let mut m = Csr { indptr: vec![0], ..Csr::default() };
        for r in 0..nx * ny {
            let (x, y) = ((r % nx) as i64, (r / nx) as i64);
            let mut row = Vec::new();
            for (dx, dy) in (-1..=1).flat_map(|dy| (-1..=1).map(move |dx| (dx, dy))) {
                let (cx, cy) = (x + dx, y + dy);
                if (dx, dy) != (0, 0) && (0..nx as i64).contains(&cx) && (0..ny as i64).contains(&cy) {
                    let w = if dx == 0 || dy == 0 { 1.0 } else { 0.5 };
                    row.push(((cy * nx as i64 + cx) as usize, -w));
                }
            }
            let diagonal = 1e-3 - row.iter().map(|e| e.1).sum::<f64>();
            row.push((r, diagonal));
            row.sort_by_key(|e| e.0);
            for (c, v) in row {
                if c == r {
                    m.diagonal.push(m.indices.len());
                }
                m.indices.push(c as u32);
                m.data.push(v);
            }
            m.indptr.push(m.indices.len());
        }
        m
    }

    #[test]
    fn the_sweep_from_zero_gives_the_bits_of_the_full_sweep() {
        // Serial (1,600 rows) and block-parallel (10,000 rows, over PARALLEL_ROWS) smoothers.
        for (nx, ny) in [(40, 40), (100, 100)] {
            let m = grid_matrix(nx, ny);
            let view = View::of(&m);
            let mut blocks = BlockSplit::default();
            if nx * ny >= PARALLEL_ROWS {
                blocks.build(view, BLOCK, false);
            }
            let b: Vec<f64> = (0..nx * ny).map(|i| ((i * 7919) % 1013) as f64 / 1013.0 - 0.5).collect();
            let mut snapshot = Vec::new();
            let sweep = |kind: Sweep, snapshot: &mut Vec<f64>| {
                let mut x = vec![0.0; nx * ny];
                gauss_seidel(view, &blocks, &b, &mut x, snapshot, kind, false);
                x
            };
            let full = sweep(Sweep::Forward, &mut snapshot);
            let from_zero = sweep(Sweep::ForwardFromZero, &mut snapshot);
            assert!(full.iter().any(|&v| v != 0.0));
            let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&from_zero), bits(&full), "{nx} x {ny}");
        }
    }

    #[test]
    fn the_residual_from_the_sweep_is_the_full_residual_to_rounding() {
        // After a forward sweep, from zero or from an iterate, the residual of the entries the sweep did
        // not read equals b - A x up to the rounding of each row's update (relative 1e-13 of the largest
        // entry); for one serial block and for blocks of BLOCK rows, with f64 and f32 values.
        let (nx, ny) = (100, 100);
        let m = grid_matrix(nx, ny);
        let view = View::of(&m);
        let n = nx * ny;
        let b: Vec<f64> = (0..n).map(|i| ((i * 7919) % 1013) as f64 / 1013.0 - 0.5).collect();
        let start: Vec<f64> = (0..n).map(|i| ((i * 104729) % 997) as f64 / 997.0 - 0.5).collect();
        for (block, single) in [(n, false), (BLOCK, false), (BLOCK, true)] {
            let mut blocks = BlockSplit::default();
            blocks.build(view, block, single);
            for from_zero in [true, false] {
                let mut x = if from_zero { vec![0.0; n] } else { start.clone() };
                let mut snapshot = Vec::new();
                let sweep = if from_zero { Sweep::ForwardFromZero } else { Sweep::Forward };
                gauss_seidel(view, &blocks, &b, &mut x, &mut snapshot, sweep, false);
                let (mut full, mut cheap) = (vec![0.0; n], vec![0.0; n]);
                with_values!(blocks, data => block_residual(&blocks, data, &b, &x, &mut full, false));
                with_values!(blocks, data => {
                    residual_from_sweep(&blocks, data, &x, &snapshot, from_zero, &mut cheap, false)
                });
                let scale = full.iter().fold(0.0f64, |s, v| s.max(v.abs()));
                assert!(scale > 1e-3, "the sweep left no residual to compare");
                let worst = full.iter().zip(&cheap).fold(0.0f64, |s, (f, c)| s.max((f - c).abs()));
                assert!(
                    worst <= 1e-13 * 4.0,
                    "block {block}, single {single}, from zero {from_zero}: {worst}"
                );
            }
        }
    }
}
