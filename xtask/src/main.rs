//! Project automation.
//!
//! `cargo xtask render DIR` draws a run folder's pictures (particles coloured by speed, pressure and
//! vorticity, streamlines of the instantaneous or mean velocity, and the force time series raw and
//! filtered) into `DIR/pictures` (see `render/mod.rs`).
//!
//! `cargo xtask sweep` runs the cylinder at the Reynolds numbers of the seed paper's
//! Table 4 (plus 200), each case as its own `mps-driver run` with its own output folder, concurrently up to
//! the core count, and collects every case's `summary.json` into `sweep.csv` and `sweep.md`.
//!
//! Resumable: a case whose `summary.json` says `"status": "ok"` is not run again unless `--force`; a killed
//! case continues from its checkpoint. A failed case is reported and does not stop the others. Results are
//! read from `summary.json` only, never from a run's standard output.
//!
//! `cargo xtask bench` prints every phase of the time step beside its floor measured in the same run
//! (`bench.rs`).
//!
//! Both studies are written as a `study.ron` case list into their results folder and run by a launcher
//! (`--launcher local|slurm|mpi`, see `launch.rs`); `cargo xtask collect DIR` rebuilds the tables and
//! plots of a study folder from its cases' `summary.json`, wherever they ran.

use anyhow::{Context, Result};
use clap::{Parser, Subcommand, ValueEnum};
use std::path::{Path, PathBuf};

mod batch;
mod bench;
mod conditioner;
mod convergence;
mod launch;
mod lockin;
#[cfg(feature = "mpi")]
mod mpi_launch;
mod plot;
mod render;
mod runner;
mod scenes;
mod stability;
mod tables;
mod viv;

use runner::{RunCase, read_summary};

#[derive(Parser)]
#[command(name = "xtask", about = "Project automation for the MPS recirculation code")]
struct Cli {
    #[command(subcommand)]
    command: Task,
}

#[derive(Subcommand)]
enum Task {
    /// The Strouhal-versus-Reynolds sweep of the seed paper (Table 4 plus Re = 200).
    Sweep(SweepArgs),
    /// PNG pictures of a run folder: particles coloured by speed, pressure and vorticity, streamlines
    /// near the body, and the drag and lift series raw and filtered.
    Render(render::RenderArgs),
    /// The speed-accuracy study: resolution (the paper's Tables 1-2), time step, solver tolerance and
    /// boundary construction, with the error against wall time.
    Convergence(convergence::ConvergenceArgs),
    /// Numerical stability at the extremes (Re 50 and 1e5 in both tunnels, the invariants checked at every
    /// step) and the cost of each stabilising model in accuracy and speed at Re 100.
    Stability(stability::StabilityArgs),
    /// The minimal conditioning region: the exit non-uniformity for each region length and intensity at
    /// Re 50, 100, 1000 and 1e5, and the shortest region that reaches 1 %.
    Conditioner(conditioner::ConditionerArgs),
    /// Gather a study folder's case results (`study.ron` and every case's `summary.json`) into its tables
    /// and plots; missing and failed cases are named. Used by the Slurm collect job; works on any copy of
    /// the results folder.
    Collect {
        /// The study's results folder (the one holding study.ron).
        dir: PathBuf,
    },
    /// Several sweeps on one St-Re plot (e.g. the paper and the open tunnel): each sweep folder's
    /// stream-normalised and blockage-corrected Strouhal numbers, labelled, beside the references.
    StPlot {
        /// Sweep results folders (each holding study.ron and sweep.csv), drawn in this order.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Output path without extension: STEM.png and STEM.svg are written.
        #[arg(long, default_value = "results/st_vs_re")]
        out: PathBuf,
    },
    /// Regenerate the scene reference docs/scenes.md (and the field comments of `mps-driver scene
    /// --print-default`) from the doc comments and serde attributes of the scene types.
    Scenes {
        /// Only check that both files are up to date (exit 1 if not).
        #[arg(long)]
        check: bool,
    },
    /// Each phase of the step beside its floor measured in the same process (a streaming read of the
    /// bytes it must touch; the one-core SpMV for the solve), on the 26k and 100k channels and a
    /// developed cylinder wake: the report of docs/performance.md.
    Bench(bench::BenchArgs),
    /// The vortex-induced-vibration sweep: the elastically mounted cylinder of cases/viv.ron at each
    /// reduced velocity U*, with the amplitude A/D and the frequency ratio f / f_n against U*.
    Viv(viv::VivArgs),
    /// The forced-oscillation (lock-in) study: the cylinder of cases/oscillating.ron forced across the
    /// stream at each frequency ratio f / f_St0, with the lift's wake peak and the lock-in verdict.
    Lockin(lockin::LockinArgs),
}

#[derive(Clone, Copy, ValueEnum, Debug, PartialEq)]
pub(crate) enum Geometry {
    /// The seed paper's closed channel (blockage 0.238).
    Paper,
    /// The low-blockage tunnel (blockage 0.1).
    Open,
}

impl Geometry {
    /// The scene's spelling (`setup.tunnel=...`).
    pub(crate) fn scene_name(self) -> &'static str {
        match self {
            Geometry::Paper => "Paper",
            Geometry::Open => "Open",
        }
    }
}

#[derive(clap::Args)]
struct SweepArgs {
    /// Smoke preset: D/dp = 10, Re = 100 and 1000 only, 25 s simulated.
    #[arg(long)]
    quick: bool,
    /// Tunnel geometry (default paper; with --scene the scene's own tunnel unless given).
    #[arg(long, value_enum)]
    geometry: Option<Geometry>,
    /// The base scene (default: the built-in tunnel cylinder of `cases/cylinder.ron`): any tunnel scene,
    /// e.g. cases/square_cylinder.ron; each case sets its viscosity from Re on its first body's reference
    /// length (`mps-driver run --reynolds`), and the sweep's St and Cd are that body's.
    #[arg(long, value_name = "FILE")]
    scene: Option<PathBuf>,
    /// Resolution D/dp (default 20; 10 with --quick).
    #[arg(long)]
    resolution: Option<f64>,
    /// Reynolds numbers (default: 50 100 200 500 1000 5000 10000 50000 100000; 100 1000 with --quick).
    #[arg(long, num_args = 1.., value_delimiter = ',')]
    reynolds: Vec<f64>,
    /// Simulated time per case (s). Default: the warm-up (3 s) + 15 D/U settling (5 s) + 12 cycles at St =
    /// 0.16 (25 s) = 33 s, i.e. at least 10 shedding cycles after the transient; 25 s with --quick.
    #[arg(long)]
    end: Option<f64>,
    /// Extra scene overrides for every case, as for `mps-driver run --set PATH=VALUE` (repeatable), e.g.
    /// `--set output.recording=false` or `--set setup.analysis_start=10`.
    #[arg(long = "set", value_name = "PATH=VALUE")]
    set: Vec<String>,
    #[command(flatten)]
    batch: batch::BatchArgs,
    #[command(flatten)]
    slurm: launch::SlurmArgs,
    /// Results folder (default results/sweep/GEOMETRY-dRES).
    #[arg(long)]
    out: Option<PathBuf>,
}

struct Case {
    reynolds: f64,
    dir: PathBuf,
}

fn main() -> Result<()> {
    match Cli::parse().command {
        Task::Sweep(args) => sweep(args),
        Task::Render(args) => render::render(args),
        Task::Convergence(args) => convergence::convergence(args),
        Task::Stability(args) => stability::stability(args),
        Task::Conditioner(args) => conditioner::conditioner(args),
        Task::Collect { dir } => collect_study(&dir),
        Task::StPlot { dirs, out } => st_plot(&dirs, &out),
        Task::Scenes { check } => scenes::scenes(check),
        Task::Bench(args) => bench::bench(args),
        Task::Viv(args) => viv::viv(args),
        Task::Lockin(args) => lockin::lockin(args),
    }
}

/// `cargo xtask collect DIR`.
pub(crate) fn collect_study(dir: &Path) -> Result<()> {
    let study = mps_driver::study::Study::load(&dir.join(mps_driver::study::STUDY_FILE))?;
    match study.kind {
        mps_driver::study::StudyKind::Sweep { reynolds, resolution, geometry, .. } => {
            anyhow::ensure!(
                reynolds.len() == study.cases.len(),
                "{}: {} Reynolds numbers for {} cases",
                dir.display(),
                reynolds.len(),
                study.cases.len()
            );
            let cases: Vec<Case> = reynolds
                .iter()
                .zip(&study.cases)
                .map(|(&re, c)| Case { reynolds: re, dir: dir.join(&c.dir) })
                .collect();
            collect(&cases, dir, resolution, &sweep_name(&geometry, resolution))
        }
        mps_driver::study::StudyKind::Convergence { quick } => convergence::collect(dir, quick),
        mps_driver::study::StudyKind::Stability {
            models_end,
            extremes_end,
            analysis_start,
            resolutions,
            tunnels,
        } => stability::collect(
            dir,
            &stability::Preset { models_end, extremes_end, analysis_start, resolutions, tunnels },
        ),
        kind @ mps_driver::study::StudyKind::Conditioner { .. } => {
            let preset = conditioner::Preset::from_kind(&kind).context("a conditioner study")?;
            conditioner::collect(dir, &preset)
        }
        mps_driver::study::StudyKind::Viv { reduced_velocity, mass_ratio, damping_ratio, .. } => {
            viv::collect_study(dir, &reduced_velocity, mass_ratio, damping_ratio, &study.cases)
        }
        mps_driver::study::StudyKind::LockIn {
            frequency_ratio,
            shedding_frequency,
            shedding_lift,
            amplitude,
            ..
        } => lockin::collect_study(
            dir,
            &frequency_ratio,
            lockin::Settings { amplitude, shedding_frequency, shedding_lift },
            &study.cases,
        ),
    }
}

pub(crate) fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("xtask lives in the workspace").to_path_buf()
}

fn sweep(args: SweepArgs) -> Result<()> {
    let resolution = args.resolution.unwrap_or(if args.quick { 10.0 } else { 20.0 });
    let reynolds = if !args.reynolds.is_empty() {
        args.reynolds.clone()
    } else if args.quick {
        vec![100.0, 1000.0]
    } else {
        vec![50.0, 100.0, 200.0, 500.0, 1000.0, 5000.0, 10000.0, 50000.0, 100000.0]
    };
    let end = args.end.unwrap_or(if args.quick { 25.0 } else { 33.0 });
    let (geometry, base) = sweep_base(args.scene.as_deref(), args.geometry)?;
    let out = runner::results_folder(
        args.out.as_deref(),
        &format!("results/sweep/{}-d{}", geometry.to_lowercase(), resolution),
    )?;

    let cases: Vec<Case> = reynolds
        .iter()
        .map(|&re| Case { reynolds: re, dir: out.join(format!("re{}", format_re(re))) })
        .collect();
    let runs: Vec<RunCase> = cases
        .iter()
        .map(|case| RunCase {
            label: format!("Re {}", format_re(case.reynolds)),
            dir: case.dir.clone(),
            args: base
                .scene
                .iter()
                .map(|p| p.display().to_string())
                .chain([
                    "--reynolds".into(),
                    case.reynolds.to_string(),
                    "--resolution".into(),
                    resolution.to_string(),
                ])
                .chain(base.tunnel.iter().flat_map(|t| ["--set".to_string(), format!("setup.tunnel={t}")]))
                .chain([
                    "--set".into(),
                    format!("time.end={end}"),
                    "--set".into(),
                    format!("name={}-re{}", base.name, format_re(case.reynolds)),
                ])
                .chain(args.set.iter().flat_map(|s| ["--set".to_string(), s.clone()]))
                .collect(),
        })
        .collect();
    eprintln!("sweep: D/dp = {resolution}, {geometry} tunnel, {end} s each");
    let kind = mps_driver::study::StudyKind::Sweep {
        geometry: geometry.to_string(),
        resolution,
        end,
        reynolds: reynolds.clone(),
    };
    launch::run_study(&out, kind, &runs, &args.batch, &args.slurm, "sweep", || {
        collect(&cases, &out, resolution, &sweep_name(geometry, resolution))
    })
}

/// What every case of a sweep starts from: the scene file (none: the driver's built-in tunnel cylinder), the
/// tunnel it is set to (none: the scene's own), and the name the cases are called by.
struct SweepBase {
    scene: Option<PathBuf>,
    tunnel: Option<&'static str>,
    name: String,
}

/// The sweep's tunnel name (for folders and plots) and its base: `--geometry` or the paper tunnel without
/// a scene; with `--scene FILE`, the scene's tunnel unless `--geometry` is given. A scene that is not a
/// tunnel scene, or does not read, is refused here, before anything runs.
fn sweep_base(scene: Option<&Path>, geometry: Option<Geometry>) -> Result<(&'static str, SweepBase)> {
    let Some(path) = scene else {
        let g = geometry.unwrap_or(Geometry::Paper).scene_name();
        return Ok((g, SweepBase { scene: None, tunnel: Some(g), name: "cylinder".into() }));
    };
    let loaded = mps_driver::Scene::load(path).with_context(|| format!("--scene {}", path.display()))?;
    let mps_driver::scene::Setup::Cylinder(c) = &loaded.setup else {
        anyhow::bail!("--scene {}: not a tunnel scene (its setup must be Cylinder(...))", path.display());
    };
    let tunnel = geometry.map(Geometry::scene_name);
    let own = match c.tunnel {
        mps_driver::scene::Tunnel::Paper => "Paper",
        mps_driver::scene::Tunnel::Open => "Open",
        mps_driver::scene::Tunnel::Custom { .. } => "Custom",
    };
    Ok((
        tunnel.unwrap_or(own),
        SweepBase { scene: Some(path.to_path_buf()), tunnel, name: loaded.name.clone() },
    ))
}

/// A sweep's name on the plot: `MPS, Paper tunnel, D/dp 20`.
fn sweep_name(geometry: &str, resolution: f64) -> String {
    format!("MPS, {geometry} tunnel, D/dp {resolution}")
}

/// `cargo xtask st-plot DIR... --out STEM`: the sweeps of several results folders (each with its
/// `study.ron` and `sweep.csv`, e.g. a paper-tunnel and an open-tunnel sweep) on one St-Re plot, each
/// sweep in its own colour, its stream-normalised and blockage-corrected points labelled.
fn st_plot(dirs: &[PathBuf], stem: &Path) -> Result<()> {
    anyhow::ensure!(
        !dirs.is_empty(),
        "st-plot: name at least one sweep results folder (with study.ron and sweep.csv)"
    );
    let mut series = Vec::new();
    for (dir, colour) in dirs.iter().zip(plot::PALETTE.iter().cycle()) {
        let study = mps_driver::study::Study::load(&dir.join(mps_driver::study::STUDY_FILE))?;
        let mps_driver::study::StudyKind::Sweep { geometry, resolution, .. } = study.kind else {
            anyhow::bail!(
                "{}: study.ron is not a sweep's (st-plot draws `cargo xtask sweep` folders)",
                dir.display()
            );
        };
        let path = dir.join("sweep.csv");
        let table = std::fs::read_to_string(&path).with_context(|| {
            format!("reading {} (run `cargo xtask collect {}` first)", path.display(), dir.display())
        })?;
        series.extend(plot::sweep_series(&table, &sweep_name(&geometry, resolution), *colour));
    }
    if let Some(parent) = stem.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent).with_context(|| format!("creating {}", parent.display()))?;
    }
    plot::st_vs_re_files(&series, stem)?;
    eprintln!(
        "st-plot: wrote {} and {}",
        stem.with_extension("png").display(),
        stem.with_extension("svg").display()
    );
    Ok(())
}

fn format_re(re: f64) -> String {
    if re.fract() == 0.0 { format!("{}", re as u64) } else { format!("{re}") }
}

/// One case of `sweep.csv` (and of `sweep.md`, from the same cells); empty cells are the figures a run
/// did not reach.
#[derive(Debug, serde::Serialize, serde::Deserialize)]
struct SweepRow {
    #[serde(serialize_with = "reynolds_cell")]
    reynolds: f64,
    #[serde(serialize_with = "scientific_cell")]
    nu: f64,
    #[serde(serialize_with = "tables::fixed_or_empty::<4, _>")]
    strouhal: Option<f64>,
    #[serde(serialize_with = "tables::fixed_or_empty::<4, _>")]
    cd_mean: Option<f64>,
    #[serde(serialize_with = "tables::fixed_or_empty::<4, _>")]
    cl_rms: Option<f64>,
    #[serde(serialize_with = "tables::fixed_or_empty::<4, _>")]
    cl_amplitude: Option<f64>,
    /// The measured stream `U_s` at the reference section (m/s, `metrics.stream_velocity`).
    #[serde(serialize_with = "tables::fixed_or_empty::<4, _>")]
    stream_velocity: Option<f64>,
    /// `metrics.exit_nonuniformity` (a fraction) at the conditioner's exit.
    #[serde(serialize_with = "tables::fixed_or_empty::<4, _>")]
    exit_nonuniformity: Option<f64>,
    /// St, Cd and Cl rms normalised by `U_s` (the columns `strouhal`, `cd_mean`, `cl_rms` use the target U).
    #[serde(serialize_with = "tables::fixed_or_empty::<4, _>")]
    strouhal_stream: Option<f64>,
    #[serde(serialize_with = "tables::fixed_or_empty::<4, _>")]
    cd_stream: Option<f64>,
    #[serde(serialize_with = "tables::fixed_or_empty::<4, _>")]
    cl_rms_stream: Option<f64>,
    /// `D / H`.
    #[serde(serialize_with = "tables::fixed_or_empty::<4, _>")]
    blockage: Option<f64>,
    /// The stream-normalised figures with the classical blockage correction
    /// ([`mps_analysis::BlockageCorrected::classical`]).
    #[serde(serialize_with = "tables::fixed_or_empty::<4, _>")]
    strouhal_corrected: Option<f64>,
    #[serde(serialize_with = "tables::fixed_or_empty::<4, _>")]
    cd_corrected: Option<f64>,
    #[serde(serialize_with = "tables::fixed_or_empty::<4, _>")]
    cl_rms_corrected: Option<f64>,
    particles: usize,
    steps: u64,
    /// Simulated time reached (s): short of the case's end when the stopping rule stopped it.
    #[serde(serialize_with = "tables::fixed::<2, _>")]
    simulated_time: f64,
    #[serde(serialize_with = "tables::fixed::<4, _>")]
    wall_seconds: f64,
    status: String,
    /// `end_time`, `converged`, ... (`summary.json`'s `stop_reason`); empty for older summaries.
    stop_reason: String,
    #[serde(serialize_with = "tables::fixed_or_empty::<1, _>")]
    shedding_cycles: Option<f64>,
    /// Empty for a summary of a build that did not count them.
    wall_pushes: String,
    invariants: String,
}

impl SweepRow {
    const HEADER: [&str; 24] = [
        "reynolds",
        "nu",
        "strouhal",
        "cd_mean",
        "cl_rms",
        "cl_amplitude",
        "stream_velocity",
        "exit_nonuniformity",
        "strouhal_stream",
        "cd_stream",
        "cl_rms_stream",
        "blockage",
        "strouhal_corrected",
        "cd_corrected",
        "cl_rms_corrected",
        "particles",
        "steps",
        "simulated_time",
        "wall_seconds",
        "status",
        "stop_reason",
        "shedding_cycles",
        "wall_pushes",
        "invariants",
    ];
}

/// A tunnel run's stream metrics and its stream-normalised figures corrected for blockage (computed here
/// from the summary's stream-normalised figures and `D / H`, so that summaries written before the driver
/// reported `blockage_corrected` get the same cells).
fn stream_figures(
    s: &runner::Summary,
) -> (Option<&mps_driver::setups::StreamMetrics>, Option<mps_analysis::BlockageCorrected>) {
    let Some(c) = s.metrics.cylinder() else { return (None, None) };
    let stream = c.stream.as_ref();
    let corrected = stream.and_then(|m| m.stream_normalised).and_then(|n| {
        mps_analysis::BlockageCorrected::classical(c.analysis.blockage, n.cd_mean, n.cl_rms, n.strouhal)
    });
    (stream, corrected)
}

/// The `stop_reason` cell: the name `summary.json` uses.
fn stop_reason_cell(reason: mps_driver::StopReason) -> String {
    serde_json::to_value(reason).ok().and_then(|v| v.as_str().map(str::to_string)).unwrap_or_default()
}

fn reynolds_cell<S: serde::Serializer>(re: &f64, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(&format_re(*re))
}

/// The viscosity's cell: three decimals in scientific notation (`3.000e-2`).
fn scientific_cell<S: serde::Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(&format!("{v:.3e}"))
}

/// Gathers every case's `summary.json` into `sweep.csv` and `sweep.md`; missing or failed cases are listed
/// by name. Each case is also checked against the stability invariants over its whole `series.csv`
/// ([`stability::invariants`]; `resolution` is D/dp, for the uniform stream's energy), and the number of
/// shedding cycles in its analysis window is shown, so a case too short for 10 cycles is visible, and the
/// moves of the wall-penetration guard (`wall_pushes`), so a case that needed the safety net is visible too.
fn collect(cases: &[Case], out: &Path, resolution: f64, name: &str) -> Result<()> {
    let mut rows = Vec::new();
    let mut problems = Vec::new();
    for case in cases {
        let Some(s) = read_summary(&case.dir) else {
            problems.push(format!(
                "Re {}: missing summary.json in {}",
                format_re(case.reynolds),
                case.dir.display()
            ));
            continue;
        };
        let k = runner::cylinder_coefficients(&s);
        let status = s.status.to_string();
        if !s.status.is_ok() {
            problems.push(format!("Re {}: {status}", format_re(case.reynolds)));
        }
        let series = std::fs::read_to_string(case.dir.join("series.csv")).unwrap_or_default();
        let inv = stability::invariants(&s, &series, resolution);
        let (stream, corrected) = stream_figures(&s);
        rows.push(SweepRow {
            reynolds: case.reynolds,
            // The viscosity the run used (a run that has not ended has no metrics: then the default U D = 3 m^2/s).
            nu: s.metrics.cylinder().map_or(3.0 / case.reynolds, |c| c.viscosity),
            strouhal: k.and_then(|k| k.wake.strouhal),
            cd_mean: k.map(|k| k.cd_mean),
            cl_rms: k.and_then(|k| k.cl_rms),
            cl_amplitude: k.and_then(|k| k.cl_amplitude),
            stream_velocity: stream.map(|m| m.stream_velocity),
            exit_nonuniformity: stream.and_then(|m| m.exit_nonuniformity),
            strouhal_stream: stream.and_then(|m| m.stream_normalised?.strouhal),
            cd_stream: stream.and_then(|m| Some(m.stream_normalised?.cd_mean)),
            cl_rms_stream: stream.and_then(|m| m.stream_normalised?.cl_rms),
            blockage: s.metrics.cylinder().map(|c| c.analysis.blockage),
            strouhal_corrected: corrected.and_then(|c| c.strouhal),
            cd_corrected: corrected.map(|c| c.cd_mean),
            cl_rms_corrected: corrected.and_then(|c| c.cl_rms),
            particles: s.particles.total,
            steps: s.steps,
            simulated_time: s.simulated_time,
            wall_seconds: s.wall_seconds,
            status: status.replace(',', ";"),
            stop_reason: s.stop_reason.map(stop_reason_cell).unwrap_or_default(),
            shedding_cycles: k.and_then(|k| k.wake.shedding_cycles),
            wall_pushes: runner::wall_pushes_cell(&s),
            invariants: if inv.failures.is_empty() {
                "ok".into()
            } else {
                inv.failures.join("; ").replace(',', ";")
            },
        });
    }
    let mut md = String::from(
        "| Re | nu (m^2/s) | St (U) | Cd mean (U) | Cl rms (U) | Cl amplitude (U) | U_s (m/s) | exit non-uniformity | St (U_s) | Cd (U_s) | Cl rms (U_s) | D/H | St (corrected) | Cd (corrected) | Cl rms (corrected) | particles | steps | simulated s | wall s | status | stopped by | cycles | wall pushes | invariants |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for row in &rows {
        md.push_str(&tables::markdown_line(&tables::cells(row)?));
    }
    tables::write(&out.join("sweep.csv"), &tables::csv_bytes(&SweepRow::HEADER, &rows)?)?;
    tables::write(&out.join("sweep.md"), md.as_bytes())?;
    eprintln!("sweep: wrote {} and {}", out.join("sweep.csv").display(), out.join("sweep.md").display());
    for p in &problems {
        eprintln!("sweep: {p}");
    }
    let table = std::fs::read_to_string(out.join("sweep.csv"))?;
    plot::st_vs_re(&plot::sweep_series(&table, name, plot::PALETTE[0]), out)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// sweep.csv reads back into its row type, with today's header and cells, also without rows.
    #[test]
    fn sweep_table_round_trips_through_its_row_type() {
        let row = |reynolds: f64, strouhal: Option<f64>| SweepRow {
            reynolds,
            nu: 3.0 / reynolds,
            strouhal,
            cd_mean: Some(1.23456),
            cl_rms: None,
            cl_amplitude: Some(0.5),
            stream_velocity: strouhal.map(|_| 2.9987),
            exit_nonuniformity: None,
            strouhal_stream: strouhal.map(|st| st * 3.0 / 2.9987),
            cd_stream: None,
            cl_rms_stream: None,
            blockage: Some(0.238),
            strouhal_corrected: None,
            cd_corrected: None,
            cl_rms_corrected: None,
            particles: 1234,
            steps: 5000,
            simulated_time: 20.5,
            wall_seconds: 12.345678,
            status: "ok".into(),
            stop_reason: "converged".into(),
            shedding_cycles: strouhal.map(|_| 10.26),
            wall_pushes: String::new(),
            invariants: "ok".into(),
        };
        let rows = [row(100.0, None), row(47.5, Some(0.16789))];
        tables::tests::assert_round_trip(&SweepRow::HEADER, &rows);
        let text = String::from_utf8(tables::csv_bytes(&SweepRow::HEADER, &rows).unwrap()).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(
            lines[1],
            "100,3.000e-2,,1.2346,,0.5000,,,,,,0.2380,,,,1234,5000,20.50,12.3457,ok,converged,,,ok"
        );
        assert_eq!(
            lines[2],
            "47.5,6.316e-2,0.1679,1.2346,,0.5000,2.9987,,0.1680,,,0.2380,,,,1234,5000,20.50,12.3457,ok,converged,10.3,,ok"
        );
    }

    /// The quick path end to end on one Reynolds number, shortened to 1 s (too short for a Strouhal number,
    /// which the table then leaves empty; the pipeline does not depend on the length, and 2 s ran twice the
    /// steps): the driver runs, sweep.csv and the plots are written, and a second call does not rerun the
    /// finished case.
    /// `--scene` sweeps any tunnel scene's first body: the case runs that scene (here the square column,
    /// its tunnel kept) with the viscosity of its Re on the body's reference length; a scene that is not a
    /// tunnel is refused before anything runs.
    #[test]
    fn a_sweep_of_a_scene_runs_its_body() {
        let driver = runner::test_driver();
        let out = std::env::temp_dir().join(format!("xtask-scene-sweep-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&out);
        let args = |scene: &str| SweepArgs {
            quick: false,
            geometry: None,
            scene: Some(workspace_root().join(scene)),
            resolution: Some(5.0),
            reynolds: vec![200.0],
            end: Some(0.2),
            set: vec!["output.recording=false".into()],
            batch: batch::BatchArgs { jobs: Some(1), driver: Some(driver.clone()), ..Default::default() },
            slurm: launch::SlurmArgs::default(),
            out: Some(out.clone()),
        };
        sweep(args("cases/square_cylinder.ron")).unwrap();
        let ran = mps_driver::Scene::load(&out.join("re200/scene.ron")).unwrap();
        assert_eq!(ran.name, "square_cylinder-re200");
        // U D / Re with the square's cross-flow side D = 1 m.
        assert!((ran.viscosity - 3.0 / 200.0).abs() < 1e-15, "{}", ran.viscosity);
        let mps_driver::scene::Setup::Cylinder(c) = &ran.setup else { panic!("not a tunnel") };
        assert_eq!(c.tunnel, mps_driver::scene::Tunnel::Paper);
        assert_eq!(c.bodies.len(), 1);
        assert_eq!(c.bodies[0].name, "square");
        assert!(out.join("sweep.csv").exists());
        let refused = sweep(args("cases/dam_break.ron")).unwrap_err();
        assert!(format!("{refused:#}").contains("not a tunnel scene"), "{refused:#}");
        let _ = std::fs::remove_dir_all(&out);
    }

    #[test]
    fn quick_sweep_runs_a_case_and_collects_it() {
        // `cargo test --workspace` builds the driver binary next to this test's directory.
        let driver = runner::test_driver();
        let out = std::env::temp_dir().join(format!("xtask-quick-sweep-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&out);
        let args = || SweepArgs {
            quick: true,
            geometry: Some(Geometry::Paper),
            scene: None,
            resolution: None,
            reynolds: vec![100.0],
            end: Some(1.0),
            set: Vec::new(),
            batch: batch::BatchArgs { jobs: Some(1), driver: Some(driver.clone()), ..Default::default() },
            slurm: launch::SlurmArgs::default(),
            out: Some(out.clone()),
        };
        sweep(args()).unwrap();
        let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
        let row = csv.lines().nth(1).expect("one case");
        assert!(row.starts_with("100,3.000e-2,,"), "{row}");
        assert!(
            row.contains(",1.00,") && row.ends_with(",ok,end_time,,0,ok"),
            "1 s simulated, status ok, stopped by the end time, no cycles in 1 s, no wall pushes, invariants ok: \
             {row}"
        );
        assert!(out.join("st_vs_re.png").exists());
        let summary = out.join("re100/summary.json");
        let before = std::fs::metadata(&summary).unwrap().modified().unwrap();
        sweep(args()).unwrap();
        assert_eq!(
            std::fs::metadata(&summary).unwrap().modified().unwrap(),
            before,
            "a finished case was rerun"
        );
        let _ = std::fs::remove_dir_all(&out);
    }

    /// The stream cells come from the summary's stream metrics, and the corrected ones are the classical
    /// correction of the stream-normalised figures at the summary's blockage: Cd 1.5491, St 0.1920 at
    /// beta = 0.238 (the paper tunnel's D/dp 20 Re 100 case of docs/validation.md) give U_c / U = 1 +
    /// 0.0466 + 0.0922 and St 0.1686, Cd 1.194, the figures validation.md quotes.
    #[test]
    fn the_sweep_corrects_the_stream_normalised_figures_for_blockage() {
        let mut s = runner::cylinder_summary(runner::Status::Ok, Some(0.1920), 1.5491, 0.1378);
        let Some(mps_driver::setups::SetupMetrics::Cylinder(c)) = &mut s.metrics.setup else {
            unreachable!()
        };
        c.analysis.blockage = 0.238;
        let coefficients = c.analysis.coefficients.clone().unwrap();
        c.stream = Some(mps_driver::setups::StreamMetrics {
            stream_section_x: 4.25,
            stream_velocity: 3.0,
            stream_nonuniformity: Some(0.01),
            stream_transverse_velocity: 0.0,
            exit_velocity: 3.0,
            exit_nonuniformity: Some(0.016),
            exit_transverse_velocity: 0.0,
            stream_samples: 100,
            recirculation_length: None,
            stream_normalised: mps_analysis::StreamNormalised::new(&coefficients, 3.0, 3.0),
            blockage_corrected: None,
        });
        let (stream, corrected) = stream_figures(&s);
        assert_eq!(stream.unwrap().exit_nonuniformity, Some(0.016));
        let corrected = corrected.unwrap();
        assert!((corrected.stream_factor - 1.1388).abs() < 1e-4, "{}", corrected.stream_factor);
        assert!((corrected.strouhal.unwrap() - 0.1686).abs() < 1e-4, "{:?}", corrected.strouhal);
        assert!((corrected.cd_mean - 1.1945).abs() < 1e-3, "{}", corrected.cd_mean);
    }

    /// collect() reads only summary.json files: a finished case, a failed case and a missing case give the
    /// table rows, the failure and the absence by name, and the plot files.
    #[test]
    fn collect_tabulates_summaries_and_names_missing_and_failed_cases() {
        let out = std::env::temp_dir().join(format!("xtask-collect-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&out);
        let cases: Vec<Case> = [100.0, 1000.0, 5000.0]
            .iter()
            .map(|&re| Case { reynolds: re, dir: out.join(format!("re{}", format_re(re))) })
            .collect();
        let summary = |status, st| runner::cylinder_summary(status, st, 1.19, 0.16);
        let failed = runner::Status::Error("blow-up at step 7".into());
        for (case, s) in cases.iter().zip([summary(runner::Status::Ok, Some(0.188)), summary(failed, None)]) {
            std::fs::create_dir_all(&case.dir).unwrap();
            s.write(&case.dir).unwrap();
        }
        collect(&cases, &out, 10.0, "test").unwrap();
        let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines.len(), 3, "header plus the two cases with a summary: {csv}");
        // nu = U D / Re with the default U = 3 m/s, D = 1 m.
        assert!(
            lines[1].starts_with(
                "100,3.000e-2,0.1880,1.1900,0.1600,0.2000,,,,,,0.1000,,,,7092,10000,0.00,400.0000,ok,,12.0,0,"
            ),
            "{}",
            lines[1]
        );
        assert!(lines[2].contains(",error: blow-up at step 7,"), "{}", lines[2]);
        // No series.csv and no invariant metrics in these summaries: the check says so.
        assert!(lines[1].ends_with("lacks fluid_particles_final or fluid_inside_body; series.csv lacks kinetic_energy or mean_density_ratio"), "{}", lines[1]);
        let md = std::fs::read_to_string(out.join("sweep.md")).unwrap();
        assert!(md.contains("| 1000 |"));
        // The markdown header has a column for every cell of the csv.
        let columns = |line: &str| line.matches('|').count() - 1;
        let md_lines: Vec<&str> = md.lines().collect();
        assert_eq!(columns(md_lines[0]), SweepRow::HEADER.len(), "{}", md_lines[0]);
        assert_eq!(columns(md_lines[2]), SweepRow::HEADER.len(), "{}", md_lines[2]);
        assert!(out.join("st_vs_re.svg").exists() && out.join("st_vs_re.png").exists());
        assert_eq!(runner::status_of(&cases[0].dir), Some(runner::Status::Ok));
        assert_eq!(runner::status_of(&cases[2].dir), None);
        let _ = std::fs::remove_dir_all(&out);
    }
}
