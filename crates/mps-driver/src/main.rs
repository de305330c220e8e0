//! Command-line driver. With no arguments it runs the embedded default scene (`cases/cylinder.ron`: a
//! cylinder at Re = 100, D/dp = 10, in the paper's tunnel).

use anyhow::{Context, Result};
use clap::{Args, CommandFactory, Parser, Subcommand};
use mps_driver::scene::Setup;
use mps_driver::{Progress, ProgressSink, RunOptions, Scene, Status, run};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

mod template;

/// `--version`: the crate version and the commit it was built from (`MPS_GIT_COMMIT`, see build.rs).
const VERSION: &str = concat!(env!("CARGO_PKG_VERSION"), " (commit ", env!("MPS_GIT_COMMIT"), ")");

#[derive(Parser)]
#[command(name = "mps-driver", version = VERSION, about = "MPS particle simulation of flows around bodies")]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scene.
    Run(RunArgs),
    /// Recompute a cylinder run's force analysis from its folder (scene.ron and forces.csv) and write
    /// analysis.json there; the run's summary.json is left as it was.
    Analyse {
        /// The run's output folder.
        dir: PathBuf,
        /// Also replay the stopping rule over the recorded forces (the scene's `setup.stop_when_converged`,
        /// or the defaults): where `run --until-converged` would have stopped, and the analysis up to
        /// there (`settling_replay` in analysis.json). The forces are read from forces.csv (7 significant
        /// digits), so a verdict within rounding of the tolerance can differ by one check from the run's.
        #[arg(long)]
        until_converged: bool,
    },
    /// Check a scene without running it and print what the run will be.
    Check {
        #[command(flatten)]
        scene: SceneArgs,
        /// Print one JSON object (particles, steps, memory and time estimates) instead of the text; the
        /// xtask's Slurm launcher sizes its requests from it.
        #[arg(long)]
        json: bool,
    },
    /// Run case N of a study file (`study.ron`, written by `cargo xtask sweep` and `cargo xtask
    /// convergence`) into the case's folder. A case that finished is left alone (unless --force); one
    /// whose folder holds a checkpoint of the same scene (a killed or preempted run) continues from it.
    Study {
        /// The study file.
        file: PathBuf,
        /// Case number, from 0; default: the environment's SLURM_ARRAY_TASK_ID (a Slurm job array).
        #[arg(long)]
        index: Option<usize>,
        /// Run the case from the start even if it finished or left a checkpoint.
        #[arg(long)]
        force: bool,
        /// Progress display on stderr (as for `run`).
        #[arg(long, value_enum)]
        progress: Option<ProgressMode>,
    },
    /// Print a scene to start a new one from (every field of the RON scene format is documented in
    /// docs/scenes.md).
    Scene {
        /// Print the complete scene of a case, every field written out (defaults filled in) with a comment
        /// above each: `mps-driver scene --print-default cylinder > my.ron`.
        #[arg(long, value_enum, value_name = "CASE")]
        print_default: template::Case,
    },
    /// Print a shell completion script: `mps-driver completions bash > ~/.local/share/bash-completion/
    /// completions/mps-driver` (zsh: a file `_mps-driver` in a folder of `$fpath`; fish:
    /// `~/.config/fish/completions/mps-driver.fish`).
    Completions {
        /// The shell.
        #[arg(value_enum)]
        shell: clap_complete::Shell,
    },
}

/// The arguments of `mps-driver run` (also what `mps-driver` alone runs: the default scene).
#[derive(Args, Default)]
struct RunArgs {
    #[command(flatten)]
    scene: SceneArgs,
    /// Output folder (default results/NAME).
    #[arg(long)]
    out: Option<PathBuf>,
    /// No progress output (same as --progress none).
    #[arg(long)]
    quiet: bool,
    /// Progress display on stderr: `bar` (default on a terminal), `lines` (a line every 10 s; default
    /// otherwise), `json` (one JSON object a second: step, steps_total, time, steps_per_second,
    /// eta_seconds, pcg_iterations, done) or `none`.
    #[arg(long, value_enum)]
    progress: Option<ProgressMode>,
    /// Continue the killed or finished run in DIR from its checkpoint.json (the scene comes from
    /// DIR/scene.ron; SCENE and the overrides must not be given).
    #[arg(long, value_name = "DIR", conflicts_with_all = ["out", "reynolds", "resolution", "set", "until_converged"])]
    resume: Option<PathBuf>,
    /// With --resume: a new end time (s), to extend a finished run.
    #[arg(long, requires = "resume")]
    end: Option<f64>,
    /// Replace the run the --out folder holds (its outputs are deleted first); without it such a folder
    /// is refused.
    #[arg(long, conflicts_with = "resume")]
    force: bool,
    /// With --resume: continue although DIR/scene.ron differs from the scene the checkpoint was written
    /// for (a deliberate change; the summary records it).
    #[arg(long, requires = "resume")]
    force_scene: bool,
    /// For scripts: print the run's summary.json on stdout at the end and nothing else there (the
    /// human-readable report goes to stderr with the progress).
    #[arg(long)]
    json: bool,
}

/// The scene arguments of a study case, parsed as `mps-driver run` would.
#[derive(Parser)]
#[command(name = "mps-driver run", no_binary_name = true)]
struct CaseArgs {
    #[command(flatten)]
    scene: SceneArgs,
}

/// How progress is shown.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
enum ProgressMode {
    /// A progress bar with simulated time, steps per second, ETA and PCG iterations.
    Bar,
    /// A plain line every 10 s (logs, CI).
    Lines,
    /// One JSON object a second (tools).
    Json,
    /// Nothing.
    None,
}

/// The progress sink of a run named `name`.
fn progress_sink(mode: ProgressMode, name: &str) -> Option<ProgressSink> {
    use std::io::IsTerminal;
    let mode = match mode {
        ProgressMode::Bar if !std::io::stderr().is_terminal() => ProgressMode::Lines,
        m => m,
    };
    let name = name.to_string();
    match mode {
        ProgressMode::None => None,
        ProgressMode::Bar => {
            let bar = indicatif::ProgressBar::new(0);
            bar.set_style(
                indicatif::ProgressStyle::with_template(
                    "{prefix} [{bar:30}] {pos}/{len} steps, {msg}, ETA {eta} (elapsed {elapsed})",
                )
                .expect("valid template")
                .progress_chars("=> "),
            );
            bar.set_prefix(name);
            Some(Arc::new(move |p: &Progress| {
                bar.set_length(p.steps_total);
                bar.set_position(p.step);
                bar.set_message(format!(
                    "t = {:.3} s, {:.1} steps/s, PCG {}",
                    p.time, p.steps_per_second, p.pcg_iterations
                ));
                if p.done {
                    bar.finish();
                }
            }))
        }
        ProgressMode::Lines | ProgressMode::Json => {
            let every = if mode == ProgressMode::Json { 1.0 } else { 10.0 };
            let last = std::sync::Mutex::new(None::<std::time::Instant>);
            Some(Arc::new(move |p: &Progress| {
                let mut last = last.lock().expect("progress lock");
                if !p.done && last.is_some_and(|t| t.elapsed().as_secs_f64() < every) {
                    return;
                }
                *last = Some(std::time::Instant::now());
                if mode == ProgressMode::Json {
                    eprintln!("{}", serde_json::to_string(p).expect("progress serialises"));
                } else {
                    eprintln!(
                        "[{name}] step {}/{} t = {:.4} s, {:.1} steps/s, ETA {:.0} s, PCG {}",
                        p.step, p.steps_total, p.time, p.steps_per_second, p.eta_seconds, p.pcg_iterations
                    );
                }
            }))
        }
    }
}

#[derive(Args, Default)]
struct SceneArgs {
    /// Scene file (RON); the embedded default cylinder scene if left out.
    scene: Option<PathBuf>,
    /// Override a scene field: --set path.to.field=value (repeatable).
    #[arg(long = "set", value_name = "PATH=VALUE")]
    set: Vec<String>,
    /// Cylinder scenes: Reynolds number U D / nu (sets the viscosity).
    #[arg(long)]
    reynolds: Option<f64>,
    /// Cylinder scenes: resolution D / dp (sets the spacing and scales time.dt with it, keeping the
    /// Courant number).
    #[arg(long)]
    resolution: Option<f64>,
    /// Refuse a scene whose memory estimate exceeds this many MB (default: half of this machine's memory).
    #[arg(long, value_name = "MB")]
    max_memory: Option<f64>,
    /// Cylinder scenes: stop once St and the mean Cd (and every elastic body's settled amplitude) have
    /// settled (`setup.stop_when_converged`, with the defaults unless the scene sets it); time.end stays
    /// the longest the run may last.
    #[arg(long)]
    until_converged: bool,
}

impl SceneArgs {
    fn load(&self) -> Result<Scene> {
        let mut scene = match &self.scene {
            Some(path) => Scene::load(path)?,
            // The default scene, compiled in so that `cargo run -p mps-driver` needs no arguments.
            None => template::Case::Cylinder.scene()?,
        };
        // `--reynolds` sets the viscosity and `--resolution` the spacing: a `--set` of the same field would
        // silently win (Re = 6 instead of 100), so both together are refused.
        let sets =
            |field: &str| self.set.iter().any(|a| a.split_once('=').is_some_and(|(p, _)| p.trim() == field));
        if let Some(re) = self.reynolds
            && let Some(a) =
                self.set.iter().find(|a| a.split_once('=').is_some_and(|(p, _)| p.trim() == "viscosity"))
        {
            anyhow::bail!("--reynolds {re} and --set {a} both set the viscosity: give one of them");
        }
        if let Some(n) = self.resolution
            && sets("spacing")
        {
            anyhow::bail!("--resolution {n} and --set spacing=... both set the spacing: give one of them");
        }
        if let Some(mb) = self.max_memory {
            anyhow::ensure!(mb.is_finite() && mb > 0.0, "--max-memory {mb}: must be a positive number of MB");
        }
        if self.reynolds.is_some() || self.resolution.is_some() {
            let Setup::Cylinder(c) = &scene.setup else {
                anyhow::bail!("--reynolds and --resolution apply to cylinder scenes only");
            };
            let (d, u) = (c.reference_length(&scene)?, c.velocity);
            if let Some(re) = self.reynolds {
                anyhow::ensure!(re > 0.0 && re.is_finite(), "--reynolds {re}: must be a positive number");
                scene.viscosity = u * d / re;
            }
            if let Some(n) = self.resolution {
                anyhow::ensure!(n > 0.0 && n.is_finite(), "--resolution {n}: must be a positive number");
                let spacing = d / n;
                scene.time.dt *= spacing / scene.spacing;
                scene.spacing = spacing;
            }
        }
        if self.until_converged {
            let Setup::Cylinder(c) = &mut scene.setup else {
                anyhow::bail!(
                    "--until-converged applies to cylinder scenes only (it reads the lift and drag)"
                );
            };
            c.stop_when_converged.get_or_insert_with(mps_analysis::SettlingRule::default);
        }
        Ok(scene.with_overrides(&self.set)?)
    }
}

/// Throughput measured on the reference 2-core machine (docs/performance.md): about 2.6e5 particle-steps
/// per second at 26k particles with the multigrid-preconditioned solve (2.2e5 to 2.9e5 from 7k to 82k).
const PARTICLE_STEPS_PER_SECOND: f64 = 2.5e5;

/// What `check` predicts for a run.
struct Estimate {
    steps: u64,
    /// Peak resident memory ([`mps_driver::estimate::memory_mb`]).
    memory_mb: f64,
    /// Wall time on 2 cores.
    seconds: f64,
}

impl Estimate {
    fn of(scene: &Scene, particles: usize) -> Self {
        let steps = (scene.time.end / scene.time.dt).round().max(0.0) as u64;
        Self {
            steps,
            memory_mb: mps_driver::estimate::memory_mb(particles as f64),
            seconds: particles as f64 * steps as f64 / PARTICLE_STEPS_PER_SECOND,
        }
    }
}

/// Exits with the run's status: 0 for ok, 130 for interrupted (as a shell does for Ctrl-C), 1 otherwise.
fn exit_with(status: &Status) -> Result<()> {
    match status {
        Status::Ok => Ok(()),
        Status::Interrupted => std::process::exit(130),
        Status::Running | Status::Error(_) => std::process::exit(1),
    }
}

/// A Ctrl-C flag: the run finishes its step, flushes every output and writes summary.json with status
/// "interrupted"; nothing already written is lost.
fn interrupt_flag() -> Result<Arc<AtomicBool>> {
    let interrupt = Arc::new(AtomicBool::new(false));
    let flag = interrupt.clone();
    ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst))
        .context("cannot install the Ctrl-C handler")?;
    Ok(interrupt)
}

/// `mps-driver study`: runs, continues or skips case `index` of the study file.
fn study(file: &std::path::Path, index: Option<usize>, force: bool, mode: ProgressMode) -> Result<()> {
    use mps_driver::study::{Plan, Study, plan};
    let study = Study::load(file)?;
    let index = study.index(index)?;
    let case = study.case(index, file)?;
    let dir = Study::case_dir(file, case);
    let args = CaseArgs::try_parse_from(&case.args).map_err(|e| {
        anyhow::anyhow!("{}: case {index} ({}): bad arguments: {e}", file.display(), case.label)
    })?;
    let scene =
        args.scene.load().with_context(|| format!("{}: case {index} ({})", file.display(), case.label))?;
    let mut options = RunOptions {
        progress: progress_sink(mode, &case.label),
        interrupt: Some(interrupt_flag()?),
        max_memory_mb: args.scene.max_memory,
        ..RunOptions::default()
    };
    let summary = match plan(&scene, &dir, force) {
        Plan::Changed(what) => anyhow::bail!(
            "{}: case {index} ({}): {} holds a finished run of another scene ({what}); --force runs the case \
             again and replaces it",
            file.display(),
            case.label,
            dir.display()
        ),
        Plan::Finished => {
            println!(
                "case {index} ({}): already finished in {}; --force runs it again",
                case.label,
                dir.display()
            );
            return Ok(());
        }
        Plan::Resume => {
            eprintln!(
                "case {index} ({}): continuing from {}",
                case.label,
                dir.join("checkpoint.json").display()
            );
            mps_driver::run::resume(&dir, None, &options)?
        }
        Plan::Fresh => {
            // The case folder belongs to the study: what an unfinished or forced earlier attempt left goes.
            options.force = true;
            run(&scene, &dir, &options).with_context(|| format!("run of {} failed", scene.name))?
        }
    };
    println!(
        "case {index} ({}): status {}, {} steps, {:.2} s simulated; outputs in {}",
        case.label,
        summary.status,
        summary.steps,
        summary.simulated_time,
        dir.display()
    );
    exit_with(&summary.status)
}

/// `mps-driver run`: a fresh run, or with `--resume` the continuation of one.
fn run_command(args: RunArgs) -> Result<()> {
    let mode = if args.quiet { ProgressMode::None } else { args.progress.unwrap_or(ProgressMode::Bar) };
    // With --json stdout carries the summary only; the report goes where the progress goes.
    let mut report: Box<dyn Write> =
        if args.json { Box::new(std::io::stderr()) } else { Box::new(std::io::stdout()) };
    let options = |name: &str| -> Result<RunOptions> {
        Ok(RunOptions {
            progress: progress_sink(mode, name),
            interrupt: Some(interrupt_flag()?),
            force: args.force,
            force_scene: args.force_scene,
            max_memory_mb: args.scene.max_memory,
        })
    };
    let (summary, out) = if let Some(dir) = &args.resume {
        anyhow::ensure!(
            args.scene.scene.is_none(),
            "--resume takes the scene from DIR/scene.ron: give no SCENE"
        );
        let name = dir.file_name().map_or("run".into(), |n| n.to_string_lossy().into_owned());
        let summary = mps_driver::run::resume(dir, args.end, &options(&name)?)?;
        writeln!(
            report,
            "{}: status {}, {} steps, {:.2} s simulated; outputs in {}",
            summary.scene,
            summary.status,
            summary.steps,
            summary.simulated_time,
            dir.display()
        )?;
        (summary, dir.clone())
    } else {
        let scene = args.scene.load()?;
        scene.check()?;
        let out = args.out.clone().unwrap_or_else(|| mps_driver::run::default_out(&scene));
        let summary = run(&scene, &out, &options(&scene.name)?)
            .with_context(|| format!("run of {} failed", scene.name))?;
        report_run(&mut report, &scene, &summary, &out)?;
        (summary, out)
    };
    if args.json {
        let path = out.join("summary.json");
        let text =
            std::fs::read_to_string(&path).with_context(|| format!("cannot read {}", path.display()))?;
        let mut stdout = std::io::stdout().lock();
        stdout.write_all(text.as_bytes())?;
        if !text.ends_with('\n') {
            writeln!(stdout)?;
        }
        stdout.flush()?;
    }
    exit_with(&summary.status)
}

/// The human-readable end of a fresh run: status, the cylinder's coefficients (or the metrics), the files.
fn report_run(
    report: &mut dyn Write,
    scene: &Scene,
    summary: &mps_driver::Summary,
    out: &Path,
) -> Result<()> {
    let converged = if summary.stop_reason == Some(mps_driver::StopReason::Converged) {
        " (stopped early: St and Cd settled)"
    } else {
        ""
    };
    writeln!(
        report,
        "{}: status {}, {} steps, {:.2} s simulated in {:.1} s{converged}",
        scene.name, summary.status, summary.steps, summary.simulated_time, summary.wall_seconds
    )?;
    let m = &summary.metrics;
    let cylinder = match &m.setup {
        Some(mps_driver::setups::SetupMetrics::Cylinder(c)) => Some(&c.analysis),
        _ => None,
    };
    if let Some(a) = cylinder.filter(|a| a.coefficients.is_some()) {
        let f = |v: Option<f64>| v.map_or("n/a".to_string(), |v| format!("{v:.4}"));
        let c = a.coefficients.as_ref();
        writeln!(
            report,
            "Re = {}  St = {}  Cd = {}  Cl rms = {}  Cl amplitude = {}",
            f(Some(a.reynolds)),
            f(c.and_then(|c| c.wake.strouhal)),
            f(c.map(|c| c.cd_mean)),
            f(c.and_then(|c| c.cl_rms)),
            f(c.and_then(|c| c.cl_amplitude))
        )?;
        if let Some(e) = &a.analysis_error {
            writeln!(report, "analysis: {e:?}")?;
        }
    } else {
        writeln!(report, "metrics: {}", serde_json::to_string_pretty(m)?)?;
    }
    // The files this run wrote, not the ones a run can write.
    let written: Vec<&str> = [
        "summary.json",
        "series.csv",
        "forces.csv",
        "stream_profile.csv",
        "recording.mcap",
        "particles.pvd",
        "checkpoint.json",
    ]
    .into_iter()
    .filter(|f| out.join(f).exists())
    .collect();
    let frames_hint = if scene.output.frames_every == 0 {
        " (ParaView frames with --set output.frames_every=N)"
    } else {
        ""
    };
    writeln!(report, "outputs in {}: {}{frames_hint}", out.display(), written.join(", "))?;
    Ok(())
}

fn main() -> Result<()> {
    let cli = Cli::parse();
    match cli.command.unwrap_or_else(|| Command::Run(RunArgs::default())) {
        Command::Study { file, index, force, progress } => {
            study(&file, index, force, progress.unwrap_or(ProgressMode::Bar))
        }
        Command::Run(args) => run_command(args),
        Command::Scene { print_default } => {
            print!("{}", template::print_default(print_default)?);
            Ok(())
        }
        Command::Completions { shell } => {
            clap_complete::generate(shell, &mut Cli::command(), "mps-driver", &mut std::io::stdout());
            Ok(())
        }
        Command::Analyse { dir, until_converged } => {
            let scene = Scene::load(&dir.join("scene.ron"))?;
            let Setup::Cylinder(c) = &scene.setup else {
                anyhow::bail!("{}: analyse works on cylinder runs only", dir.display());
            };
            scene.check()?;
            mps_driver::estimate::check_size(&scene, None)?;
            let built = mps_driver::setups::build(&scene)?;
            let mut observer = mps_driver::setups::CylinderObserver::new(&scene, c, &built);
            let forces = std::fs::read_to_string(dir.join("forces.csv"))
                .with_context(|| format!("cannot read {}", dir.join("forces.csv").display()))?;
            let rows = observer.load_forces_csv(&forces).map_err(anyhow::Error::msg)?;
            let settling_replay =
                until_converged.then(|| observer.replay_settling(&c.stop_when_converged.unwrap_or_default()));
            let analysis = mps_driver::setups::ForcesAnalysis {
                analysis: observer.analysis(),
                rows,
                settling_replay,
                bodies: observer.further_analyses(),
                lock_in: observer.lock_in_readings(),
                settled: observer.settled_amplitudes(usize::MAX),
            };
            let text = serde_json::to_string_pretty(&analysis)?;
            mps_io::write_atomic(&dir.join("analysis.json"), text.as_bytes())?;
            println!("{text}");
            Ok(())
        }
        Command::Check { scene, json } => {
            let max_memory_mb = scene.max_memory;
            let scene = scene.load()?;
            scene.check()?;
            mps_driver::estimate::check_size(&scene, max_memory_mb)?;
            let prepared = mps_driver::run::prepare(&scene)?;
            let c = prepared.counts;
            let l0 = scene.spacing;
            let estimate = Estimate::of(&scene, c.total);
            if json {
                let report = mps_driver::estimate::CheckReport {
                    dt: scene.time.dt,
                    end: scene.time.end,
                    memory_mb_estimate: estimate.memory_mb,
                    particles: c,
                    scene: scene.name.clone(),
                    seconds_estimate: estimate.seconds,
                    steps: estimate.steps,
                };
                println!("{}", serde_json::to_string(&report)?);
                return Ok(());
            }
            println!("scene {}: OK", scene.name);
            println!("particles: {} fluid, {} wall, {} dummy ({} total)", c.fluid, c.wall, c.dummy, c.total);
            println!(
                "spacing {l0} m, dt {} s, end {} s ({} steps)",
                scene.time.dt,
                scene.time.end,
                (scene.time.end / scene.time.dt).round()
            );
            println!(
                "diffusion number nu dt / l0^2 = {:.4} (limit {})",
                scene.viscosity * scene.time.dt / (l0 * l0),
                scene.time.max_diffusion_number
            );
            if let (gamma, Some(reference)) = scene.pressure.source.relaxation() {
                println!(
                    "pressure relaxation {:.4} a step ({gamma} at the reference step {reference} s)",
                    scene.pressure.source.relaxation_at(scene.time.dt)
                );
            }
            if let Setup::Cylinder(cyl) = &scene.setup {
                println!("Re = U D / nu = {:.1}", cyl.velocity * cyl.diameter / scene.viscosity);
                println!(
                    "Courant number at 5/3 U: {:.3} (limit {})",
                    5.0 / 3.0 * cyl.velocity * scene.time.dt / l0,
                    scene.time.max_courant
                );
                let r =
                    prepared.simulation.recirculation().copied().expect("cylinder scenes have a conditioner");
                println!(
                    "conditioner [{}, {}] m, intensity {} 1/s; warm-up {:.2} m/s^2 for {:.2} s",
                    r.conditioner.start(),
                    r.conditioner.end(),
                    r.conditioner.intensity(),
                    r.warm_up.acceleration,
                    r.warm_up.duration
                );
            }
            println!("memory estimate: {:.0} MB", estimate.memory_mb);
            println!(
                "time estimate: {:.0} min at {PARTICLE_STEPS_PER_SECOND:.1e} particle-steps/s (2 cores; see \
                 docs/performance.md)",
                estimate.seconds / 60.0
            );
            let outputs = if scene.output.recording { "recording.mcap, " } else { "" };
            println!(
                "outputs: summary.json, series.csv, {outputs}checkpoint.json every {} steps{}",
                scene.output.checkpoint_every,
                if scene.output.frames_every > 0 {
                    format!(", ParaView frames every {} steps", scene.output.frames_every)
                } else {
                    String::new()
                }
            );
            Ok(())
        }
    }
}
