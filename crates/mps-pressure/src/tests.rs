//! PCG against a dense direct solve on small systems.

use super::*;
use glam::DVec2;
use mps_core::{Domain, KernelRadii, ParticleKind, ReferenceConstants};
use mps_neighbours::NeighbourList;
use mps_operators::Operators;

struct Case {
    positions: Vec<DVec2>,
    kinds: Vec<ParticleKind>,
    list: NeighbourList,
    constants: ReferenceConstants,
    number_density: Vec<f64>,
}

/// A perturbed lattice (deterministic perturbation) so that the source is not trivially zero.
fn case(nx: usize, ny: usize, periodic: [bool; 2]) -> Case {
    moved_case(nx, ny, periodic, 0.0)
}

/// [`case`] with every particle moved further by up to `shift` l0 (another deterministic pattern).
fn moved_case(nx: usize, ny: usize, periodic: [bool; 2], shift: f64) -> Case {
    let l0 = 0.1;
    let domain = Domain::new(DVec2::ZERO, DVec2::new(nx as f64 * l0, ny as f64 * l0), periodic).unwrap();
    let mut positions = Vec::new();
    for j in 0..ny {
        for i in 0..nx {
            let k = (i * 31 + j * 17) as f64;
            let jitter = 0.08 * l0 * DVec2::new((k * 1.3).sin(), (k * 0.7).cos())
                + shift * l0 * DVec2::new((k * 2.1).sin(), (k * 0.4).cos());
            positions.push(domain.wrap(DVec2::new((i as f64 + 0.5) * l0, (j as f64 + 0.5) * l0) + jitter));
        }
    }
    let constants = ReferenceConstants::from_lattice(l0, KernelRadii::default());
    let mut list = NeighbourList::new(domain, constants.max_radius(), 0.0).unwrap();
    list.build(&positions).unwrap();
    let kinds = vec![ParticleKind::Fluid; positions.len()];
    let mut number_density = vec![0.0; positions.len()];
    Operators::new(&positions, &kinds, &list, &constants).number_density(&mut number_density);
    Case { positions, kinds, list, constants, number_density }
}

/// Dense Gaussian elimination with partial pivoting.
#[allow(clippy::needless_range_loop, reason = "row operations index two rows of the matrix at once")]
fn dense_solve(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Vec<f64> {
    let n = b.len();
    for c in 0..n {
        let p = (c..n).max_by(|&x, &y| a[x][c].abs().total_cmp(&a[y][c].abs())).unwrap();
        a.swap(c, p);
        b.swap(c, p);
        for r in c + 1..n {
            let f = a[r][c] / a[c][c];
            for k in c..n {
                a[r][k] -= f * a[c][k];
            }
            b[r] -= f * b[c];
        }
    }
    let mut x = vec![0.0; n];
    for r in (0..n).rev() {
        let s: f64 = (r + 1..n).map(|k| a[r][k] * x[k]).sum();
        x[r] = (b[r] - s) / a[r][r];
    }
    x
}

fn dense(system: &PressureSystem) -> Vec<Vec<f64>> {
    let m = system.matrix();
    let mut a = vec![vec![0.0; m.cols()]; m.rows()];
    for (v, (r, c)) in m.iter() {
        a[r][c] = *v;
    }
    a
}

fn solve_case(
    c: &Case,
    dirichlet: &[bool],
    preconditioner: Preconditioner,
    compressibility: f64,
) -> (PressureSystem, Vec<f64>) {
    let settings =
        SolverSettings { tolerance: 1e-12, max_iterations: 5000, preconditioner, ..Default::default() };
    let mut system = PressureSystem::new(settings);
    let (pressure, _) = solve_in(&mut system, c, dirichlet, compressibility);
    (system, pressure)
}

/// The assembly inputs of `c` (water, no divergence: the density source only) with `source` at step `dt`.
fn inputs<'a>(
    c: &'a Case,
    dirichlet: &'a [bool],
    source: SourceTerm,
    dt: f64,
    compressibility: f64,
) -> PressureInputs<'a> {
    PressureInputs {
        number_density: &c.number_density,
        divergence: None,
        dirichlet,
        density: 1000.0,
        dt,
        source,
        compressibility,
    }
}

/// Assembles `c` into `system` (keeping its solver state) and solves it to its tolerance.
fn solve_in(
    system: &mut PressureSystem,
    c: &Case,
    dirichlet: &[bool],
    compressibility: f64,
) -> (Vec<f64>, SolveReport) {
    let ops = Operators::new(&c.positions, &c.kinds, &c.list, &c.constants);
    let inputs = inputs(c, dirichlet, SourceTerm::density(0.2), 1e-3, compressibility);
    system.assemble(&ops, &inputs).unwrap();
    let mut pressure = vec![0.0; c.positions.len()];
    let report = system.solve(&mut pressure, dirichlet, &c.kinds).unwrap();
    assert!(report.converged, "{report:?}");
    (pressure, report)
}

fn multigrid_settings(options: MultigridOptions) -> SolverSettings {
    SolverSettings {
        tolerance: 1e-12,
        max_iterations: 5000,
        preconditioner: Preconditioner::Multigrid,
        multigrid: options,
    }
}

/// Largest difference from `reference`, relative to its largest magnitude.
fn relative_difference(x: &[f64], reference: &[f64]) -> f64 {
    let scale = reference.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    x.iter().zip(reference).fold(0.0f64, |m, (a, b)| m.max((a - b).abs())) / scale
}

#[test]
fn matrix_is_symmetric_with_sorted_rows() {
    let c = case(10, 10, [true, true]);
    let (system, _) = solve_case(&c, &[false; 100], Preconditioner::Jacobi, 0.0);
    let a = dense(&system);
    for r in 0..a.len() {
        for k in 0..a.len() {
            assert!((a[r][k] - a[k][r]).abs() < 1e-9 * a[r][r].abs(), "asymmetric at {r},{k}");
        }
        // Row sums vanish: the constant is in the null space of the periodic system.
        let s: f64 = a[r].iter().sum();
        assert!(s.abs() < 1e-9 * a[r][r], "row {r} sums to {s}");
    }
}

#[test]
fn pcg_matches_a_dense_solve_with_dirichlet_rows() {
    let c = case(12, 10, [true, false]);
    // Top row is a free surface.
    let dirichlet: Vec<bool> = c.positions.iter().map(|p| p.y > 0.9).collect();
    for pre in [
        Preconditioner::None,
        Preconditioner::Jacobi,
        Preconditioner::IncompleteCholesky,
        Preconditioner::Multigrid,
    ] {
        let (system, pressure) = solve_case(&c, &dirichlet, pre, 0.0);
        assert!(!system.is_singular());
        let x = dense_solve(dense(&system), system.rhs().to_vec());
        let scale = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for (r, &i) in system.unknowns().iter().enumerate() {
            // Tolerance 1e-12 relative residual; the condition number of this 100-row system is ~1e3, so
            // the solution error is below 1e-8 of its scale.
            assert!((pressure[i as usize] - x[r]).abs() < 1e-8 * scale, "{pre:?} row {r}");
        }
        for (i, &d) in dirichlet.iter().enumerate() {
            if d {
                assert_eq!(pressure[i], 0.0);
            }
        }
    }
}

#[test]
fn singular_periodic_system_gives_the_zero_mean_solution() {
    let c = case(10, 10, [true, true]);
    let dirichlet = vec![false; 100];
    for pre in [Preconditioner::Jacobi, Preconditioner::IncompleteCholesky, Preconditioner::Multigrid] {
        let (system, pressure) = solve_case(&c, &dirichlet, pre, 0.0);
        assert!(system.is_singular());
        // Dense reference: (A + 1 1^T) x = b has, for a mean-free b, exactly the zero-mean solution.
        let mut a = dense(&system);
        for row in a.iter_mut() {
            row.iter_mut().for_each(|v| *v += 1.0);
        }
        let x = dense_solve(a, system.rhs().to_vec());
        let scale = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let mean: f64 = pressure.iter().sum::<f64>() / pressure.len() as f64;
        assert!(mean.abs() < 1e-9 * scale, "mean {mean}");
        for (r, &i) in system.unknowns().iter().enumerate() {
            assert!(
                (pressure[i as usize] - x[r]).abs() < 1e-7 * scale,
                "{pre:?} row {r}: {} vs {}",
                pressure[i as usize],
                x[r]
            );
        }
    }
}

#[test]
fn compressibility_makes_the_periodic_system_regular() {
    let c = case(10, 10, [true, true]);
    let (system, pressure) = solve_case(&c, &[false; 100], Preconditioner::IncompleteCholesky, 1e-6);
    assert!(!system.is_singular());
    let x = dense_solve(dense(&system), system.rhs().to_vec());
    let scale = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for (r, &i) in system.unknowns().iter().enumerate() {
        assert!((pressure[i as usize] - x[r]).abs() < 1e-6 * scale);
    }
}

#[test]
fn non_finite_source_is_reported() {
    let mut c = case(8, 8, [true, true]);
    c.number_density[5] = f64::NAN;
    let ops = Operators::new(&c.positions, &c.kinds, &c.list, &c.constants);
    let mut system = PressureSystem::new(SolverSettings::default());
    let dirichlet = vec![false; 64];
    let inputs = inputs(&c, &dirichlet, SourceTerm::default(), 1e-3, 0.0);
    let err = system.assemble(&ops, &inputs).unwrap_err();
    assert!(matches!(err, PressureError::NonFiniteSource { particle: 5, .. }), "{err}");
    assert!(err.to_string().contains("particle 5"));
}

#[test]
fn multigrid_hierarchy_solves_larger_systems_like_dic() {
    // 2400 unknowns: several multigrid levels (the coarsest is solved directly below 96 unknowns), both
    // with a free surface and in the singular periodic case. Both solvers stop at a 1e-12 relative
    // residual, so their solutions agree to ~1e-9 of the scale (condition number ~1e3).
    for periodic_y in [false, true] {
        let c = case(60, 40, [true, periodic_y]);
        let dirichlet: Vec<bool> = c.positions.iter().map(|p| !periodic_y && p.y > 3.9).collect();
        let (_, reference) = solve_case(&c, &dirichlet, Preconditioner::IncompleteCholesky, 0.0);
        let (system, pressure) = solve_case(&c, &dirichlet, Preconditioner::Multigrid, 0.0);
        assert_eq!(system.is_singular(), periodic_y);
        let scale = reference.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for (a, b) in pressure.iter().zip(&reference) {
            assert!((a - b).abs() < 1e-7 * scale, "{a} vs {b}");
        }
    }
}

#[test]
fn block_smoother_gives_the_same_bits_on_one_and_two_threads() {
    // 12,000 unknowns: the finest level (over 8,192 rows) uses the block-parallel Gauss-Seidel smoother.
    // Its blocks are fixed and read only their own fresh values and the sweep's snapshot, so the solution
    // must not depend on the thread count, to the last bit; it must also still match DIC.
    let c = case(120, 100, [true, false]);
    let dirichlet: Vec<bool> = c.positions.iter().map(|p| p.y > 9.9).collect();
    let solve = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| solve_case(&c, &dirichlet, Preconditioner::Multigrid, 0.0).1)
    };
    let (one, two) = (solve(1), solve(2));
    assert!(one == two, "the multigrid solution differs between 1 and 2 threads");
    let (_, reference) = solve_case(&c, &dirichlet, Preconditioner::IncompleteCholesky, 0.0);
    let scale = reference.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for (a, b) in one.iter().zip(&reference) {
        assert!((a - b).abs() < 1e-7 * scale, "{a} vs {b}");
    }
}

#[test]
fn every_multigrid_option_solves_like_dic() {
    // The V-cycle and the split row sums, on several levels with a free surface, singular periodic, and
    // with the block smoother (12,000 rows). Both solvers stop at a 1e-12 relative residual and the
    // condition number is ~1e3 (as in multigrid_hierarchy_solves_larger_systems_like_dic), so the
    // solutions agree to ~1e-9 of the scale; 1e-7 leaves room for the larger systems.
    let options = [
        MultigridOptions { cycle: Cycle::V, ..Default::default() },
        MultigridOptions { split_sums: true, ..Default::default() },
        MultigridOptions { cycle: Cycle::V, split_sums: true, ..Default::default() },
        MultigridOptions { precision: Precision::Single, ..Default::default() },
        MultigridOptions { residual: Residual::FromSweep, ..Default::default() },
        MultigridOptions {
            precision: Precision::Single,
            residual: Residual::FromSweep,
            split_sums: true,
            ..Default::default()
        },
    ];
    for (nx, ny, periodic_y) in [(60, 40, false), (60, 40, true), (120, 100, false)] {
        let c = case(nx, ny, [true, periodic_y]);
        let top = ny as f64 * 0.1 - 0.1;
        let dirichlet: Vec<bool> = c.positions.iter().map(|p| !periodic_y && p.y > top).collect();
        let (_, reference) = solve_case(&c, &dirichlet, Preconditioner::IncompleteCholesky, 0.0);
        for option in options {
            let mut system = PressureSystem::new(multigrid_settings(option));
            let (pressure, _) = solve_in(&mut system, &c, &dirichlet, 0.0);
            let difference = relative_difference(&pressure, &reference);
            assert!(difference < 1e-7, "{option:?} {nx} x {ny}: {difference}");
        }
    }
}

#[test]
fn split_sums_give_the_same_bits_on_one_and_two_threads() {
    // The four partial sums have a fixed order, and the block smoother's blocks do not depend on the
    // thread count (block_smoother_gives_the_same_bits_on_one_and_two_threads); nor do the f32 copy and
    // the residual from the sweep, on the parallel finest level (12,000 rows) and on a serial one (2,400).
    let options = [
        MultigridOptions { split_sums: true, ..Default::default() },
        MultigridOptions {
            precision: Precision::Single,
            residual: Residual::FromSweep,
            ..Default::default()
        },
    ];
    for (nx, ny) in [(120, 100), (60, 40)] {
        let c = case(nx, ny, [true, false]);
        let top = ny as f64 * 0.1 - 0.1;
        let dirichlet: Vec<bool> = c.positions.iter().map(|p| p.y > top).collect();
        for option in options {
            let solve = |threads: usize| {
                let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
                let mut system = PressureSystem::new(multigrid_settings(option));
                pool.install(|| solve_in(&mut system, &c, &dirichlet, 0.0).0)
            };
            assert!(solve(1) == solve(2), "{option:?} {nx} x {ny}: differs between 1 and 2 threads");
        }
    }
}

#[test]
fn the_cheaper_cycles_need_no_more_iterations() {
    // The f32 copy rounds the finest matrix at 6e-8 relative and the residual from the sweep drops a
    // rounding residual: either leaves the cycle the same preconditioner to far better than its
    // contraction (about 0.2 an iteration), so the iteration count to 1e-12 may differ by one at most.
    for (nx, ny) in [(60, 40), (120, 100)] {
        let c = case(nx, ny, [true, false]);
        let top = ny as f64 * 0.1 - 0.1;
        let dirichlet: Vec<bool> = c.positions.iter().map(|p| p.y > top).collect();
        let iterations = |option: MultigridOptions| {
            solve_in(&mut PressureSystem::new(multigrid_settings(option)), &c, &dirichlet, 0.0).1.iterations
        };
        let default = iterations(MultigridOptions::default());
        for option in [
            MultigridOptions { precision: Precision::Single, ..Default::default() },
            MultigridOptions { residual: Residual::FromSweep, ..Default::default() },
        ] {
            let cheaper = iterations(option);
            assert!(cheaper.abs_diff(default) <= 1, "{option:?} {nx} x {ny}: {cheaper} against {default}");
        }
    }
}

#[test]
fn a_kept_hierarchy_solves_the_next_system_to_tolerance() {
    // The hierarchy of one system preconditions the next (particles moved by up to 0.02 l0, so the values
    // change and possibly a few entries): the solution must be that of a fresh solve, to the tolerance
    // (1e-12 relative residual, condition ~1e3: agreement to ~1e-9, 1e-7 as above). Rows over 8,192 (the
    // 120 x 100 case) take the block smoother, whose split matrix must follow the new values.
    for (nx, ny) in [(60, 40), (120, 100)] {
        let (first, next) = (case(nx, ny, [true, false]), moved_case(nx, ny, [true, false], 0.02));
        let top = ny as f64 * 0.1 - 0.1;
        let dirichlet: Vec<bool> = first.positions.iter().map(|p| p.y > top).collect();
        let mut fresh = PressureSystem::new(multigrid_settings(MultigridOptions::default()));
        let (reference, fresh_report) = solve_in(&mut fresh, &next, &dirichlet, 0.0);
        for refresh in [Refresh::Galerkin, Refresh::Nothing] {
            let option = MultigridOptions { rebuild_every: 3, refresh, ..Default::default() };
            let mut system = PressureSystem::new(multigrid_settings(option));
            solve_in(&mut system, &first, &dirichlet, 0.0);
            let (pressure, report) = solve_in(&mut system, &next, &dirichlet, 0.0);
            assert_eq!(system.matrix().data(), fresh.matrix().data(), "not the same system");
            let difference = relative_difference(&pressure, &reference);
            assert!(difference < 1e-7, "{refresh:?} {nx} x {ny}: {difference}");
            if refresh == Refresh::Nothing {
                // The stale coarse matrices make a different preconditioner: not the fresh solve's bits.
                assert_ne!(report, fresh_report, "{nx} x {ny}: the hierarchy was rebuilt");
            }
            // A renumbering forces a rebuild: then the solve is the fresh one, to the bit.
            system.invalidate_preconditioner();
            let (again, _) = solve_in(&mut system, &next, &dirichlet, 0.0);
            assert!(again == reference, "{refresh:?} {nx} x {ny}: not rebuilt after invalidation");
        }
    }
}

#[test]
fn a_stored_hierarchy_preconditions_the_next_solves_as_the_kept_one() {
    // A run resumed from a checkpoint installs the hierarchy the unbroken run kept (rebuild_every 4): the
    // solves after the restore must be the unbroken run's to the bit, with both refreshes, on the serial
    // (60 x 40) and the block-parallel (120 x 100, over 8,192 rows) smoother, after a JSON round trip as
    // in checkpoint.json.
    for (nx, ny) in [(60, 40), (120, 100)] {
        let cases = [case(nx, ny, [true, false]), moved_case(nx, ny, [true, false], 0.01)];
        let later = moved_case(nx, ny, [true, false], 0.02);
        let top = ny as f64 * 0.1 - 0.1;
        let dirichlet: Vec<bool> = cases[0].positions.iter().map(|p| p.y > top).collect();
        for refresh in [Refresh::Galerkin, Refresh::Nothing] {
            let settings =
                multigrid_settings(MultigridOptions { rebuild_every: 4, refresh, ..Default::default() });
            let mut unbroken = PressureSystem::new(settings);
            for c in &cases {
                solve_in(&mut unbroken, c, &dirichlet, 0.0);
            }
            let state = unbroken.preconditioner_state().expect("a kept hierarchy");
            assert_eq!(state.age, 1, "aggregated by the first solve, adapted by the second");
            assert!(!state.levels.is_empty(), "{nx} x {ny}: coarse levels");
            let json = serde_json::to_string(&state).unwrap();
            let mut resumed = PressureSystem::new(settings);
            resumed.restore_preconditioner_state(serde_json::from_str(&json).unwrap()).unwrap();
            let (expected, expected_report) = solve_in(&mut unbroken, &later, &dirichlet, 0.0);
            let (got, report) = solve_in(&mut resumed, &later, &dirichlet, 0.0);
            assert!(
                got == expected && report == expected_report,
                "{refresh:?} {nx} x {ny}: not the unbroken bits"
            );
            if refresh == Refresh::Nothing {
                // Without the state the resumed run aggregates afresh: other bits (else the test shows nothing).
                let (fresh, _) = solve_in(&mut PressureSystem::new(settings), &later, &dirichlet, 0.0);
                assert!(fresh != expected, "{nx} x {ny}: a fresh hierarchy gives the kept one's bits");
            }
            // The resumed system counts on from the stored age, as the unbroken one does.
            assert_eq!(resumed.preconditioner_state().map(|s| s.age), Some(2));
            assert_eq!(unbroken.preconditioner_state().map(|s| s.age), Some(2));
        }
    }
    // The default settings rebuild every solve: nothing to store.
    let c = case(30, 20, [true, false]);
    let dirichlet = vec![false; c.positions.len()];
    let mut system = PressureSystem::new(multigrid_settings(MultigridOptions::default()));
    solve_in(&mut system, &c, &dirichlet, 0.0);
    assert!(system.preconditioner_state().is_none());
}

#[test]
fn a_damaged_stored_hierarchy_is_refused_by_level() {
    let c = case(60, 40, [true, false]);
    let dirichlet = vec![false; c.positions.len()];
    let settings = multigrid_settings(MultigridOptions { rebuild_every: 4, ..Default::default() });
    let mut system = PressureSystem::new(settings);
    solve_in(&mut system, &c, &dirichlet, 0.0);
    let state = system.preconditioner_state().unwrap();
    type Damage = fn(&mut PreconditionerState);
    let damage: [(&str, Damage); 4] = [
        ("aggregate", |s| s.levels[0].aggregate[0] = u32::MAX),
        ("diagonal", |s| s.levels[0].matrix.diagonal[0] += 1),
        ("value", |s| s.levels[0].matrix.data[0] = f64::NAN),
        ("rows", |s| s.rows += 1),
    ];
    for (what, damage) in damage {
        let mut bad = state.clone();
        damage(&mut bad);
        let error = PressureSystem::new(settings).restore_preconditioner_state(bad).unwrap_err();
        assert!(
            matches!(&error, PressureError::DamagedHierarchy(m) if m.contains("level 1")),
            "{what}: {error}"
        );
    }
    PressureSystem::new(settings).restore_preconditioner_state(state).unwrap();
}

/// The right-hand side of `c` assembled with `source` at step `dt`.
fn rhs_with(c: &Case, source: SourceTerm, dt: f64) -> Vec<f64> {
    let ops = Operators::new(&c.positions, &c.kinds, &c.list, &c.constants);
    let dirichlet = vec![false; c.positions.len()];
    let inputs = inputs(c, &dirichlet, source, dt, 0.0);
    let mut system = PressureSystem::new(SolverSettings::default());
    system.assemble(&ops, &inputs).unwrap();
    system.rhs().to_vec()
}

#[test]
fn a_reference_step_scales_the_relaxation_with_the_step() {
    // A relaxation given for a reference step corrects the same fraction per second at any step: at half
    // the reference step the fraction halves, so the right-hand side is half the per-step source at that
    // step (the mean projection of the periodic system is linear). At the reference step itself it is the
    // per-step source to the bit.
    let c = moved_case(8, 8, [true, true], 0.05);
    let per_step = rhs_with(&c, SourceTerm::density(0.2), 1e-3);
    assert!(per_step.iter().any(|b| b.abs() > 0.0), "the moved lattice must have a density deviation");
    let timed = |reference| SourceTerm::Density { relaxation: 0.2, reference_dt: Some(reference) };
    assert_eq!(rhs_with(&c, timed(1e-3), 1e-3), per_step);
    let half = rhs_with(&c, timed(2e-3), 1e-3);
    for (h, p) in half.iter().zip(&per_step) {
        assert!((h - 0.5 * p).abs() <= 1e-12 * p.abs(), "{h} against half of {p}");
    }
    assert_eq!(timed(2e-3).relaxation_at(1e-3), 0.1);
    // An adaptive step longer than the reference cannot ask for more than the whole deviation.
    assert_eq!(timed(1e-3).relaxation_at(1e-2), 1.0);
}

#[test]
fn a_source_without_a_reference_step_reads_as_a_relaxation_per_step() {
    let source: SourceTerm = ron::from_str("Mixed(relaxation: 0.05)").unwrap();
    assert_eq!(source, SourceTerm::mixed(0.05));
    assert_eq!(source.relaxation_at(0.123), 0.05);
    let written: SourceTerm = ron::from_str(&ron::to_string(&source).unwrap()).unwrap();
    assert_eq!(written, source);
    let timed: SourceTerm = ron::from_str("Mixed(relaxation: 0.05, reference_dt: Some(0.004))").unwrap();
    assert_eq!(timed.relaxation(), (0.05, Some(0.004)));
}
