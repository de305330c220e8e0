//! `cargo xtask bench`: every phase of the time step beside its floor, measured in the same process.
//!
//! For the periodic channels of `crates/mps-solver/benches/step.rs` at 26k and 100k particles and for a
//! developed cylinder wake (the default scene after `--wake-steps` steps), each repeat runs a few full
//! steps, reads `Simulation::timings`, and then measures the floors on the state those steps left:
//!
//! - a streaming read (rayon, the same pool as the step) of as many bytes as the phase must touch at the
//!   least: the particle arrays it reads or writes once, one pass over the neighbour candidate rows, and
//!   for the assembly the matrix it writes ([`TRAFFIC`]);
//! - for the solve, the PCG iterations of the step times one SpMV of the step's pressure matrix on one
//!   core (a 1-thread pool).
//!
//! The tracked figure is the ratio time / floor, which the noise of a shared machine moves much less than
//! the milliseconds: both are measured within a second of each other. The report (markdown on stdout, the
//! medians over `--repeats`) names the commit, the machine and the load average before and after.

use anyhow::{Context, Result};
use clap::ValueEnum;
use glam::DVec2;
use mps_core::{KernelRadii, ParticleKind, ReferenceConstants};
use mps_geometry::{ChannelSpec, channel};
use mps_operators::{CollisionModel, WallModel};
use mps_pressure::SolverSettings;
use mps_solver::{Numerics, PressureModel, Simulation, StepParameters};
use rayon::prelude::*;
use std::f64::consts::TAU;
use std::hint::black_box;
use std::time::Instant;

#[derive(clap::Args)]
pub(crate) struct BenchArgs {
    /// Cases to measure (comma-separated; default all three).
    #[arg(long, value_enum, num_args = 1.., value_delimiter = ',')]
    cases: Vec<BenchCase>,
    /// Measurements of each case; the report gives the medians.
    #[arg(long, default_value_t = 5)]
    repeats: usize,
    /// Steps the default cylinder scene runs before its wake is measured (dt 4 ms: 1,500 steps = 6 s,
    /// past the 3 s warm-up and the 1 s push behind the body).
    #[arg(long, default_value_t = 1500)]
    wake_steps: usize,
    /// Neighbour-list skin in l0 for every case (default: the scene's, `numerics.skin`). It changes the
    /// cost, never the results.
    #[arg(long)]
    skin: Option<f64>,
    /// Pressure-solver settings to compare, as RON in the form of a scene's `pressure.solver` (for example
    /// `(tolerance: 1e-6)` or `(multigrid: (split_sums: true))`); repeat the flag for several. Each case
    /// then measures the case's own settings and every variant in turn, interleaved repeat by repeat on the
    /// same flow, so their ratios come from the same run. The variants change the trajectory at solver
    /// tolerance, so the states they are measured on part slowly.
    #[arg(long = "solver", value_parser = parse_solver)]
    solvers: Vec<SolverSettings>,
}

fn parse_solver(text: &str) -> Result<SolverSettings, String> {
    ron::from_str(text)
        .map_err(|e| format!("not a `pressure.solver` RON value ({e}); example: (tolerance: 1e-6)"))
}

/// A measured case.
#[derive(Clone, Copy, Debug, PartialEq, ValueEnum)]
enum BenchCase {
    /// The 14.8 m x 4.2 m periodic channel at l0 = 0.05 m (26,640 particles), sheared flow, dt 2 ms.
    Channel26k,
    /// The same channel at l0 = 0.025 m (103,008 particles), dt 1 ms.
    Channel100k,
    /// The default scene (`cases/cylinder.ron`, 7,092 particles) after `--wake-steps` steps.
    Wake,
}

impl BenchCase {
    /// Steps per measurement and warm-up steps before the first (channels only; the wake has its own).
    fn steps(self) -> (usize, usize) {
        match self {
            BenchCase::Channel26k => (20, 20),
            BenchCase::Channel100k => (5, 10),
            BenchCase::Wake => (50, 0),
        }
    }
}

/// The phases of `PhaseTimes`, in its order.
const PHASES: [&str; 6] = ["neighbours", "explicit", "assembly", "solve", "correction", "checks"];

/// The least a phase must touch in one step: each named particle array once, the candidate rows once
/// (`list`), and the matrix it writes. The solve's floor is the SpMV instead.
struct PhaseTraffic {
    /// Bytes per particle: positions and velocities 16 each, pressure or number density 8, kind 1.
    particle_bytes: usize,
    /// Whether the phase walks the neighbour candidates.
    list: bool,
    /// Whether the phase writes the pressure matrix.
    matrix: bool,
}

/// One entry per phase of [`PHASES`].
const TRAFFIC: [PhaseTraffic; 6] = [
    // Neighbours: the positions and the positions of the last build (the skin test), the rows it hands on.
    PhaseTraffic { particle_bytes: 32, list: true, matrix: false },
    // Explicit: read r, u, kind; write u*, r* (the viscous walk, the prediction and the collisions fused).
    PhaseTraffic { particle_bytes: 65, list: true, matrix: false },
    // Assembly: read r*, kind; write n*; write the matrix.
    PhaseTraffic { particle_bytes: 25, list: true, matrix: true },
    // Solve: the SpMV floor instead.
    PhaseTraffic { particle_bytes: 0, list: false, matrix: false },
    // Correction: read r*, u*, P, kind; write r, u (gradient and correction fused).
    PhaseTraffic { particle_bytes: 73, list: true, matrix: false },
    // Checks: read r, u, kind and walk the closest pairs.
    PhaseTraffic { particle_bytes: 33, list: true, matrix: false },
];

/// One measurement: per-step seconds of each phase and its floor.
struct Sample {
    time: [f64; 6],
    floor: [f64; 6],
    bytes: [usize; 6],
    spmv: f64,
    /// The one-core product with the solver's u32 columns (NaN before a solve).
    solver_product: f64,
    iterations: f64,
    builds: f64,
    /// The solve's parts, seconds a step: setup, products, preconditioner on the finest level and below
    /// it, vector work.
    solve_parts: [f64; 5],
}

/// `cargo xtask bench`.
pub(crate) fn bench(args: BenchArgs) -> Result<()> {
    let cases = if args.cases.is_empty() {
        vec![BenchCase::Channel26k, BenchCase::Channel100k, BenchCase::Wake]
    } else {
        args.cases.clone()
    };
    let load_before = load_average();
    println!("# Phase floors (`cargo xtask bench`)\n");
    println!("- commit: {}", commit());
    println!(
        "- machine: {}, {} cores; rayon threads {}",
        cpu_model(),
        num_cores(),
        rayon::current_num_threads()
    );
    println!("- load average before: {load_before}");
    println!(
        "- repeats: {} (medians below); skin: {}\n",
        args.repeats,
        args.skin.map_or("the scenes'".into(), |s| format!("{s} l0"))
    );
    for case in cases {
        let mut sim = simulation(case, args.wake_steps, args.skin)?;
        let (steps, _) = case.steps();
        let own = sim.parameters().pressure.solver;
        let variants: Vec<SolverSettings> =
            std::iter::once(own).chain(args.solvers.iter().copied()).collect();
        let mut samples: Vec<Vec<Sample>> = variants.iter().map(|_| Vec::new()).collect();
        for _ in 0..args.repeats.max(1) {
            for (settings, samples) in variants.iter().zip(&mut samples) {
                sim.set_solver_settings(*settings);
                samples.push(measure(&mut sim, steps)?);
            }
        }
        for (k, (settings, samples)) in variants.iter().zip(&samples).enumerate() {
            if variants.len() > 1 {
                let label = if k == 0 { "the case's own".to_string() } else { format!("variant {k}") };
                println!("### Solver: {label}, `{}`\n", ron::to_string(settings).unwrap_or_default());
            }
            report(case, &sim, steps, samples);
        }
        if variants.len() > 1 {
            frozen_solves(&mut sim, &variants, 4 * args.repeats.max(1))?;
        }
    }
    println!("- load average after: {}", load_average());
    Ok(())
}

/// The simulation of a case, advanced to where it is measured.
fn simulation(case: BenchCase, wake_steps: usize, skin: Option<f64>) -> Result<Simulation> {
    let (spacing, dt) = match case {
        BenchCase::Channel26k => (0.05, 2e-3),
        BenchCase::Channel100k => (0.025, 1e-3),
        BenchCase::Wake => {
            let path = crate::workspace_root().join("cases/cylinder.ron");
            let mut scene = mps_driver::Scene::load(&path)?;
            scene.numerics.skin = skin.unwrap_or(scene.numerics.skin);
            let mut sim = mps_driver::run::prepare(&scene)?.simulation;
            eprintln!("wake: {} particles, {wake_steps} steps first", sim.particles.len());
            for _ in 0..wake_steps {
                sim.advance().context("wake warm-up step")?;
            }
            return Ok(sim);
        }
    };
    let (length, height) = (14.8, 4.2);
    let mut geometry = channel(&ChannelSpec::new(length, height, spacing))?;
    let p = &mut geometry.particles;
    // Sheared and divergence-free, Courant about 0.13: `u = (3 + 0.3 sin(2 pi y / H), 0.1 cos(2 pi x / L))`.
    for (v, (r, kind)) in p.velocity.iter_mut().zip(p.position.iter().zip(&p.kind)) {
        if *kind == ParticleKind::Fluid {
            *v = DVec2::new(3.0 + 0.3 * (TAU * r.y / height).sin(), 0.1 * (TAU * r.x / length).cos());
        }
    }
    let parameters = StepParameters {
        dt,
        density: 1000.0,
        viscosity: 3e-2,
        body_acceleration: DVec2::ZERO,
        pressure: PressureModel::default(),
        free_surface_threshold: None,
        collision: Some(CollisionModel::default()),
        shifting: None,
        corrected_laplacian: false,
        wall_models: [WallModel::FreeSlip; 2].into(),
        numerics: Numerics { skin: skin.unwrap_or(Numerics::default().skin), ..Numerics::default() },
    };
    let constants = ReferenceConstants::from_lattice(spacing, KernelRadii::default());
    let mut sim = Simulation::new(geometry.particles, geometry.domain, constants, parameters, None)?;
    for _ in 0..case.steps().1 {
        sim.advance().context("channel warm-up step")?;
    }
    Ok(sim)
}

/// Runs `steps` steps of `sim`, then measures the floors on the state they left.
fn measure(sim: &mut Simulation, steps: usize) -> Result<Sample> {
    sim.reset_timings();
    let builds_before = sim.neighbours().builds();
    let mut iterations = 0;
    for _ in 0..steps {
        iterations += sim.advance().context("measured step")?.solve.iterations;
    }
    let t = sim.timings();
    let per_step = |s: f64| s / steps as f64;
    let time = [t.neighbours, t.explicit, t.assembly, t.solve, t.correction, t.checks].map(per_step);
    let iterations = iterations as f64 / steps as f64;
    let p = sim.pressure_system().solve_times();
    let solve_parts =
        [p.setup, p.products, p.preconditioner_finest, p.preconditioner_coarse, p.vectors].map(per_step);
    let builds = (sim.neighbours().builds() - builds_before) as f64 / steps as f64;

    let n = sim.particles.len();
    let list_bytes = 4 * (sim.neighbours().mean_candidates() * n as f64) as usize + 4 * n;
    let system = sim.pressure_system();
    let rows = system.unknowns().len();
    let matrix_bytes = 12 * system.matrix().nnz() + 8 * (rows + 1);
    let bytes = TRAFFIC.map(|t| {
        t.particle_bytes * n + if t.list { list_bytes } else { 0 } + if t.matrix { matrix_bytes } else { 0 }
    });
    let spmv = one_core_spmv(sim);
    let solver_product = one_core_solver_product(sim).unwrap_or(f64::NAN);
    let buffer = vec![1u64; bytes.iter().max().copied().unwrap_or(0) / 8 + 1];
    let mut floor = bytes.map(|b| streaming_read(&buffer[..b / 8 + 1]));
    floor[3] = iterations * spmv;
    Ok(Sample { time, floor, bytes, spmv, solver_product, iterations, builds, solve_parts })
}

/// Solves the last step's system again with every variant in turn, `reps` times each, interleaved, from
/// the same zero start: the same matrix and right-hand side for all, so the medians compare the settings
/// alone (the flow measurements above also move the state the variants see).
fn frozen_solves(sim: &mut Simulation, variants: &[SolverSettings], reps: usize) -> Result<()> {
    let kinds = sim.particles.kind.clone();
    let dirichlet = sim.dirichlet().to_vec();
    let spmv = one_core_spmv(sim);
    let mut pressure = vec![0.0; kinds.len()];
    let mut times: Vec<Vec<(f64, mps_pressure::SolveTimes)>> = variants.iter().map(|_| Vec::new()).collect();
    for _ in 0..reps {
        for (settings, times) in variants.iter().zip(&mut times) {
            let system = sim.pressure_system_mut();
            system.set_settings(*settings);
            system.reset_solve_times();
            pressure.iter_mut().for_each(|p| *p = 0.0);
            let start = Instant::now();
            system.solve(&mut pressure, &dirichlet, &kinds).context("re-solving the last system")?;
            times.push((start.elapsed().as_secs_f64(), system.solve_times()));
        }
    }
    println!(
        "The last step's system solved again from zero, {reps} times a variant (interleaved), medians:\n"
    );
    println!(
        "| solver | iterations | solve ms | setup | products | finest | coarse | vectors | in one-core SpMVs |"
    );
    println!("|---|---:|---:|---:|---:|---:|---:|---:|---:|");
    for (k, samples) in times.iter().enumerate() {
        let med = |f: &dyn Fn(&(f64, mps_pressure::SolveTimes)) -> f64| {
            median(&mut samples.iter().map(f).collect::<Vec<_>>())
        };
        let label = if k == 0 { "own".to_string() } else { format!("variant {k}") };
        println!(
            "| {label} | {:.0} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.1} |",
            med(&|s| s.1.iterations as f64),
            1e3 * med(&|s| s.0),
            1e3 * med(&|s| s.1.setup),
            1e3 * med(&|s| s.1.products),
            1e3 * med(&|s| s.1.preconditioner_finest),
            1e3 * med(&|s| s.1.preconditioner_coarse),
            1e3 * med(&|s| s.1.vectors),
            med(&|s| s.0) / spmv,
        );
    }
    println!();
    sim.set_solver_settings(variants[0]);
    Ok(())
}

/// Median seconds of one SpMV of the step's pressure matrix in a 1-thread pool: the historical floor
/// (`PressureSystem::apply`, usize columns), the one every ratio here and in docs/performance.md divides by.
fn one_core_spmv(sim: &Simulation) -> f64 {
    let system = sim.pressure_system();
    one_core_product(system.unknowns().len(), |x, y| system.apply(x, y))
}

/// Median seconds of one product as the solver's iterations compute it (u32 columns), in a 1-thread pool;
/// `None` when the system has not been solved.
fn one_core_solver_product(sim: &Simulation) -> Option<f64> {
    let system = sim.pressure_system();
    let rows = system.unknowns().len();
    system.apply_as_solved(&vec![0.0; rows], &mut vec![0.0; rows])?;
    Some(one_core_product(rows, |x, y| _ = system.apply_as_solved(x, y)))
}

/// Median seconds of `product(x, y)` over `rows` unknowns in a 1-thread pool.
fn one_core_product(rows: usize, product: impl Fn(&[f64], &mut [f64]) + Sync) -> f64 {
    let x: Vec<f64> = (0..rows).map(|r| (r as f64 * 0.37).sin()).collect();
    let mut y = vec![0.0; rows];
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().expect("a 1-thread pool");
    median_seconds(9, || pool.install(|| product(black_box(&x), &mut y)))
}

/// Median seconds of a parallel read of every word of `words`.
fn streaming_read(words: &[u64]) -> f64 {
    median_seconds(9, || {
        let sum = words.par_chunks(4096).map(|c| c.iter().fold(0u64, |a, &w| a.wrapping_add(w))).sum::<u64>();
        black_box(sum);
    })
}

/// Median wall seconds of `reps` calls of `f`, after one untimed call.
fn median_seconds(reps: usize, mut f: impl FnMut()) -> f64 {
    f();
    let mut times: Vec<f64> = (0..reps)
        .map(|_| {
            let start = Instant::now();
            f();
            start.elapsed().as_secs_f64()
        })
        .collect();
    median(&mut times)
}

fn median(values: &mut [f64]) -> f64 {
    values.sort_by(f64::total_cmp);
    let m = values.len() / 2;
    if values.len() % 2 == 1 { values[m] } else { 0.5 * (values[m - 1] + values[m]) }
}

/// Prints one case's table.
fn report(case: BenchCase, sim: &Simulation, steps: usize, samples: &[Sample]) {
    let med = |f: &dyn Fn(&Sample) -> f64| median(&mut samples.iter().map(f).collect::<Vec<_>>());
    let ms = 1e3;
    println!(
        "## {case:?}: {} particles, {:.1} candidates a particle, {steps} steps a measurement\n",
        sim.particles.len(),
        sim.neighbours().mean_candidates()
    );
    println!("| phase | ms / step | floor ms / step | floor bytes | time / floor |");
    println!("|---|---:|---:|---:|---:|");
    for (k, name) in PHASES.iter().enumerate() {
        let floor = if k == 3 {
            "PCG iterations x SpMV".to_string()
        } else {
            format!("{:.2} MB", samples[0].bytes[k] as f64 / 1e6)
        };
        println!(
            "| {name} | {:.2} | {:.3} | {floor} | {:.1} |",
            ms * med(&|s| s.time[k]),
            ms * med(&|s| s.floor[k]),
            med(&|s| s.time[k] / s.floor[k]),
        );
    }
    let step = |s: &Sample| s.time.iter().sum::<f64>();
    println!(
        "| **step** | {:.2} | {:.3} | | {:.1} |\n",
        ms * med(&step),
        ms * med(&|s| s.floor.iter().sum::<f64>()),
        med(&|s| step(s) / s.floor.iter().sum::<f64>()),
    );
    println!(
        "One-core SpMV {:.3} ms (the solver's own product, u32 columns: {:.3} ms); step / SpMV {:.0}; PCG \
         iterations {:.1} a step, solve / iterations = {:.1} SpMVs an iteration; neighbour builds {:.2} a step.\n",
        ms * med(&|s| s.spmv),
        ms * med(&|s| s.solver_product),
        med(&|s| step(s) / s.spmv),
        med(&|s| s.iterations),
        med(&|s| s.time[3] / (s.iterations * s.spmv)),
        med(&|s| s.builds),
    );
    println!("The solve's parts, in one-core SpMVs a step (and per PCG iteration where they recur):\n");
    println!("| setup | products | preconditioner, finest level | preconditioner, coarse levels | vectors |");
    println!("|---:|---:|---:|---:|---:|");
    let part = |k: usize| med(&|s| s.solve_parts[k] / s.spmv);
    let per_iteration = |k: usize| med(&|s| s.solve_parts[k] / (s.spmv * s.iterations.max(1.0)));
    println!(
        "| {:.1} | {:.1} ({:.2}) | {:.1} ({:.2}) | {:.1} ({:.2}) | {:.1} ({:.2}) |\n",
        part(0),
        part(1),
        per_iteration(1),
        part(2),
        per_iteration(2),
        part(3),
        per_iteration(3),
        part(4),
        per_iteration(4)
    );
}

fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg").map_or_else(|_| "unknown".into(), |s| s.trim().to_string())
}

fn cpu_model() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into())
}

fn num_cores() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

fn commit() -> String {
    std::process::Command::new("git")
        .args(["describe", "--always", "--dirty", "--abbrev=12"])
        .current_dir(crate::workspace_root())
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map_or_else(|| "unknown".into(), |o| String::from_utf8_lossy(&o.stdout).trim().to_string())
}
