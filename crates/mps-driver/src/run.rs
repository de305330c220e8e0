//! Running a scene to its end: setup, checks, the time loop, outputs and `summary.json`.

use crate::output::{
    Checkpoint, CheckpointCheck, Fingerprint, RunLock, SERIES_HEADER, Status, StepRow, StopReason,
    clear_previous_run, previous_run, row_writer, series_through_step, truncated_csv,
};
pub use crate::output::{Counts, Summary};
use crate::recording::RunRecording;
use crate::scene::{Scene, SceneError};
use crate::setups::{Observer, TimeStepMetrics, build};
use crate::simulation::{Simulation, SimulationError, StepParameters, StepReport};
use anyhow::Context;
use mps_core::{ParticleKind, ReferenceConstants};
use mps_geometry::counts;
use serde::{Deserialize, Serialize};
use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// A progress report of a running scene (one JSON line of `--progress json`, read back by the xtask).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Progress {
    /// Steps taken so far.
    pub step: u64,
    /// Steps the run will take.
    pub steps_total: u64,
    /// Simulated time (s).
    pub time: f64,
    /// Steps per second of wall time since this process started the run.
    pub steps_per_second: f64,
    /// Estimated wall seconds to the end at that rate.
    pub eta_seconds: f64,
    /// PCG iterations of the last pressure solve.
    pub pcg_iterations: usize,
    /// Whether this is the last report (the loop has ended).
    pub done: bool,
}

/// Receives [`Progress`] reports: about four a second of wall time, and one when the loop ends.
pub type ProgressSink = Arc<dyn Fn(&Progress) + Send + Sync>;

/// Options of a run that are not part of the scene.
#[derive(Clone, Default)]
pub struct RunOptions {
    /// Where progress reports go (none by default; the binary draws a bar or prints lines).
    pub progress: Option<ProgressSink>,
    /// Set to stop the run after the current step (Ctrl-C).
    pub interrupt: Option<Arc<AtomicBool>>,
    /// Replace the run an output folder holds (`--force`): its files are deleted first.
    pub force: bool,
    /// Resume although the scene differs from the checkpoint's (`--force-scene`; noted in the summary).
    pub force_scene: bool,
    /// Refuse a scene whose memory estimate exceeds this (MB, `--max-memory`); `None`: half the machine's.
    pub max_memory_mb: Option<f64>,
}

/// Checks the physical and numerical settings of a scene before anything runs.
pub(crate) fn validate(scene: &Scene, velocity_scale: f64) -> Result<(), SceneError> {
    scene.check()?;
    let l0 = scene.spacing;
    let dt = scene.time.dt;
    if let Some(a) = scene.time.adaptive {
        // The step adapts to the limits, so only the targets themselves are checked.
        let fraction = |field: &str, v: f64, max: f64| {
            if v > 0.0 && v <= max {
                Ok(())
            } else {
                Err(SceneError::invalid(field, v, format!("must lie in (0, {max}]")))
            }
        };
        fraction("time.adaptive.courant", a.courant, scene.time.max_courant)?;
        fraction("time.adaptive.diffusion_number", a.diffusion_number, scene.time.max_diffusion_number)?;
        fraction("time.adaptive.min_fraction", a.min_fraction, 1.0)?;
    }
    let courant = velocity_scale * dt / l0;
    if scene.time.adaptive.is_none() && courant > scene.time.max_courant {
        return Err(SceneError::invalid(
            "time.dt",
            dt,
            format!(
                "Courant number {courant:.3} for the velocity scale {velocity_scale:.4} m/s exceeds the limit {} \
                 (time.max_courant): use dt <= {:.3e} s",
                scene.time.max_courant,
                scene.time.max_courant * l0 / velocity_scale
            ),
        ));
    }
    let diffusion = scene.viscosity * dt / (l0 * l0);
    if scene.time.adaptive.is_none() && diffusion > scene.time.max_diffusion_number {
        return Err(SceneError::invalid(
            "time.dt",
            dt,
            format!(
                "diffusion number nu dt / l0^2 = {diffusion:.3} exceeds the limit {} (time.max_diffusion_number): \
                 use dt <= {:.3e} s",
                scene.time.max_diffusion_number,
                scene.time.max_diffusion_number * l0 * l0 / scene.viscosity
            ),
        ));
    }
    if let Some(fs) = scene.free_surface
        && !(fs.threshold > 0.0 && fs.threshold < 1.0)
    {
        return Err(SceneError::invalid("free_surface.threshold", fs.threshold, "must lie in (0, 1)"));
    }
    validate_relaxation(scene.pressure.source, dt)
}

/// The source's relaxation: a fraction, and at the run's step `dt` still one when it is given for a
/// reference step.
fn validate_relaxation(source: mps_pressure::SourceTerm, dt: f64) -> Result<(), SceneError> {
    // The relaxation coefficients are fractions; outside [0, 1] the source changes sign or overshoots.
    let (gamma, reference_dt) = source.relaxation();
    let lower_ok = match source {
        mps_pressure::SourceTerm::Density { .. } => gamma > 0.0,
        mps_pressure::SourceTerm::Mixed { .. } => gamma >= 0.0,
    };
    if !(lower_ok && gamma <= 1.0) {
        return Err(SceneError::invalid(
            "pressure.source.relaxation",
            gamma,
            "must lie in (0, 1] for Density and [0, 1] for Mixed (typical: 0.01-0.2)",
        ));
    }
    if let Some(reference) = reference_dt {
        if !(reference.is_finite() && reference > 0.0) {
            return Err(SceneError::invalid(
                "pressure.source.reference_dt",
                reference,
                "must be a positive time step (s), or left out for a relaxation per step of the run",
            ));
        }
        // Unclamped: `relaxation_at` caps at 1 for adaptive steps, which this check cannot see.
        let at_dt = gamma * (dt / reference);
        if at_dt > 1.0 {
            return Err(SceneError::invalid(
                "pressure.source.reference_dt",
                reference,
                format!(
                    "gives the relaxation {at_dt:.3} at time.dt = {dt:e} s, above 1: use reference_dt >= {:.3e} s \
                     (relaxation x time.dt)",
                    gamma * dt
                ),
            ));
        }
    }
    Ok(())
}

/// A set-up simulation with its observer, ready to run.
pub struct Prepared {
    /// The simulation.
    pub simulation: Simulation,
    /// Its observer.
    pub observer: Observer,
    /// Particle counts.
    pub counts: Counts,
}

/// Builds and checks everything for a scene.
pub fn prepare(scene: &Scene) -> Result<Prepared, SceneError> {
    scene.check()?;
    let mut built = build(scene)?;
    validate(scene, built.velocity_scale)?;
    let observer = Observer::new(scene, &built);
    let k = counts(&built.particles);
    let counts = Counts { fluid: k.fluid, wall: k.wall, dummy: k.dummy, total: k.total };
    let constants = ReferenceConstants::from_lattice(scene.spacing, scene.kernel);
    let parameters = StepParameters {
        dt: scene.time.dt,
        density: scene.density,
        viscosity: scene.viscosity,
        body_acceleration: scene.gravity + scene.body_force,
        pressure: scene.pressure,
        free_surface_threshold: scene.free_surface.map(|f| f.threshold),
        collision: scene.collision,
        shifting: scene.shifting,
        corrected_laplacian: scene.corrected_laplacian,
        wall_models: std::mem::take(&mut built.wall_models).into(),
        numerics: scene.numerics,
    };
    let mut simulation = Simulation::new(
        std::mem::take(&mut built.particles),
        built.domain,
        constants,
        parameters,
        built.recirculation,
    )
    .map_err(|e| SceneError::invalid("setup", "(initial state)", e.to_string()))?;
    simulation.set_forcing(built.forcing);
    simulation
        .track_bodies(observer.tracked_bodies())
        .map_err(|e| SceneError::invalid("setup", "(tracked bodies)", e.to_string()))?;
    simulation
        .set_body_motions(std::mem::take(&mut built.motions))
        .map_err(|e| SceneError::invalid("setup.bodies", "(motion)", e.to_string()))?;
    Ok(Prepared { simulation, observer, counts })
}

/// The size check before anything is allocated, then [`prepare`].
fn prepare_sized(scene: &Scene, options: &RunOptions) -> Result<Prepared, SceneError> {
    scene.check()?;
    crate::estimate::check_size(scene, options.max_memory_mb)?;
    prepare(scene)
}

/// Runs a scene into `out`, writing `summary.json` (also on failure), `series.csv`, `scene.ron`, the
/// setup's time series (`forces.csv` for bodies), optional ParaView frames and periodic checkpoints.
/// A folder that holds another run (its `scene.ron`, `summary.json` or `checkpoint.json`) is refused
/// unless `options.force`, which deletes that run's files first; a folder another process writes into
/// (its `run.lock`) is refused always. Returns the summary; an `Err` for problems before the run starts,
/// with the output folder, or with writing an output (the summary then says why, where the disk allows).
pub fn run(scene: &Scene, out: &Path, options: &RunOptions) -> anyhow::Result<Summary> {
    std::fs::create_dir_all(out).with_context(|| format!("cannot create output folder {}", out.display()))?;
    let _lock = RunLock::acquire(out)?;
    if let Some(marker) = previous_run(out) {
        if !options.force {
            anyhow::bail!(
                "{} holds another run (its {marker} exists): give another --out, continue it with --resume {}, \
                 or replace it with --force",
                out.display(),
                out.display()
            );
        }
        clear_previous_run(out)?;
    }
    mps_io::write_atomic(&out.join("scene.ron"), scene.to_ron().as_bytes())?;
    let mut summary = Summary::new(&scene.name, scene.time.dt);
    let prepared = match prepare_sized(scene, options) {
        Ok(p) => p,
        Err(e) => {
            summary.status = Status::Error(e.to_string());
            summary.write(out)?;
            return Err(e.into());
        }
    };
    summary.particles = prepared.counts;
    run_loop(scene, out, options, prepared, summary, Carried::default())
}

/// Continues the run in `dir` from its `checkpoint.json`, with the scene it was started with
/// (`dir/scene.ron`; `end` overrides its end time). The continued run gives the same numbers, bit for bit,
/// as one that was never interrupted. Everything is checked before the folder is touched: the scene (with
/// `end`), its size, the checkpoint's counters, particles and scene fingerprint (a changed scene only with
/// `options.force_scene`, noted in the summary) and the CSV files the run continues; a refused resume
/// leaves every file as it was.
pub fn resume(dir: &Path, end: Option<f64>, options: &RunOptions) -> anyhow::Result<Summary> {
    let refused = || format!("cannot resume the run in {}", dir.display());
    anyhow::ensure!(dir.is_dir(), "cannot resume: {} is not a run folder", dir.display());
    let _lock = RunLock::acquire(dir)?;
    let mut scene = Scene::load(&dir.join("scene.ron")).with_context(refused)?;
    if let Some(end) = end {
        scene.time.end = end;
    }
    let checkpoint = Checkpoint::<mps_core::Particles, Observer>::read(dir).with_context(refused)?;
    let mut prepared = prepare_sized(&scene, options).with_context(refused)?;
    let check = CheckpointCheck {
        scene: &scene,
        built: &prepared.simulation.particles,
        force_scene: options.force_scene,
    };
    let notes = checkpoint.check(&check).with_context(refused)?;
    let csv_files = resumed_csv_files(dir, &prepared.observer, checkpoint.step).with_context(refused)?;
    let mut summary = Summary::new(&scene.name, scene.time.dt);
    summary.particles = prepared.counts;
    summary.notes = notes;
    summary.pressure_iterations_max = checkpoint.iterations_max;
    summary.pressure_unconverged_steps = checkpoint.unconverged;
    summary.wall_pushes = Some(checkpoint.wall_pushes);
    let carried = Carried {
        iterations_sum: checkpoint.iterations_sum,
        wall_before: checkpoint.wall_seconds,
        resumed_at: Some(checkpoint.step),
    };
    prepared
        .simulation
        .restore(checkpoint.particles, checkpoint.time, checkpoint.step)
        .with_context(refused)?;
    prepared.simulation.restore_conditioner_state(checkpoint.conditioner.unwrap_or_default());
    if let Some(states) = checkpoint.bodies {
        prepared.simulation.restore_motion_states(states).with_context(refused)?;
    }
    if let Some(state) = checkpoint.preconditioner {
        prepared
            .simulation
            .restore_preconditioner_state(state)
            .context("checkpoint.json")
            .with_context(refused)?;
    }
    prepared.observer = checkpoint.observer;
    // Everything checked: from here on the folder changes.
    if end.is_some() {
        mps_io::write_atomic(&dir.join("scene.ron"), scene.to_ron().as_bytes())?;
    }
    for (path, text) in csv_files {
        mps_io::write_atomic(&path, text.as_bytes())?;
    }
    run_loop(&scene, dir, options, prepared, summary, carried)
}

/// The CSV files a resumed run continues, cut back to the checkpoint's step (the resumed run writes the
/// later rows again): read and cut in memory, so that a missing file refuses the resume before anything is
/// written.
fn resumed_csv_files(dir: &Path, observer: &Observer, step: u64) -> anyhow::Result<Vec<(PathBuf, String)>> {
    let mut files = vec![("series.csv", SERIES_HEADER.to_string())];
    files.extend(observer.csv());
    files
        .into_iter()
        .map(|(file, header)| {
            let path = dir.join(file);
            let text = std::fs::read_to_string(&path).with_context(|| {
                format!(
                    "{} is missing or unreadable; a resumed run continues the outputs of the run it resumes, so \
                     keep them beside checkpoint.json (or start a fresh run)",
                    path.display()
                )
            })?;
            let kept = if file == "series.csv" {
                series_through_step(&text, step)
            } else {
                truncated_csv(&text, &header, |k, _| k as u64 <= step)
            };
            Ok((path, kept))
        })
        .collect()
}

/// What a run carries over from the checkpoint it resumes (defaults for a fresh run).
#[derive(Default)]
struct Carried {
    iterations_sum: u64,
    wall_before: f64,
    resumed_at: Option<u64>,
}

/// The streams a run appends to: `series.csv`, the setup's CSV file, the ParaView collection and the
/// recording.
struct Outputs {
    series: csv::Writer<File>,
    observer_csv: Option<(&'static str, csv::Writer<File>)>,
    frames: Option<mps_io::PvdSeries>,
    frame_vorticity: Vec<f64>,
    recording: Option<RunRecording>,
}

impl Outputs {
    /// Opens the streams (appending after the checkpoint's rows for a resumed run) and writes the
    /// initial frames.
    fn open(
        scene: &Scene,
        out: &Path,
        observer: &Observer,
        simulation: &Simulation,
        resumed_at: Option<u64>,
    ) -> anyhow::Result<Self> {
        // The header is written once, apart; the rows go through one buffered csv writer per file.
        let csv_writer = |file: &str, header: &str| -> anyhow::Result<csv::Writer<File>> {
            let path = out.join(file);
            let cannot = || format!("cannot write {}", path.display());
            if resumed_at.is_some() {
                let f = std::fs::OpenOptions::new().append(true).open(&path).with_context(cannot)?;
                return Ok(row_writer(f));
            }
            let mut f = File::create(&path).with_context(cannot)?;
            writeln!(f, "{header}").with_context(cannot)?;
            Ok(row_writer(f))
        };
        let series = csv_writer("series.csv", SERIES_HEADER)?;
        let observer_csv = match observer.csv() {
            Some((file, header)) => Some((file, csv_writer(file, &header)?)),
            None => None,
        };
        let mut frame_vorticity = Vec::new();
        let frames = if scene.output.frames_every > 0 {
            // A resumed run starts a collection of its own, so the first one stays as it was.
            let name = match resumed_at {
                None => "particles".to_string(),
                Some(step) => format!("particles-from-{step}"),
            };
            let mut series =
                mps_io::PvdSeries::create(out, &name).context("cannot start the .pvd collection")?;
            write_frame(&mut series, simulation, &mut frame_vorticity)?;
            Some(series)
        } else {
            None
        };
        let recording = if scene.output.recording {
            let mut r = RunRecording::create(out, scene, observer, resumed_at)
                .context("cannot start the MCAP recording")?;
            r.record_frame(simulation)?;
            Some(r)
        } else {
            None
        };
        Ok(Self { series, observer_csv, frames, frame_vorticity, recording })
    }

    /// Writes what is due after a step: the rows, the recording, a frame, and a flush.
    fn after_step(
        &mut self,
        scene: &Scene,
        simulation: &Simulation,
        report: &StepReport,
        observer: &Observer,
    ) -> anyhow::Result<()> {
        if let Some((file, w)) = self.observer_csv.as_mut() {
            observer.write_row(w).with_context(|| format!("cannot write {file}"))?;
        }
        let series_due = simulation.step.is_multiple_of(scene.output.series_every.max(1) as u64);
        if series_due || self.recording.is_some() {
            let row = StepRow::of(simulation, report);
            if let Some(r) = self.recording.as_mut() {
                r.record_step(simulation, &row, observer)?;
            }
            if series_due {
                row.write_csv(&mut self.series).context("cannot write series.csv")?;
            }
        }
        if let Some(f) = self.frames.as_mut()
            && simulation.step.is_multiple_of(scene.output.frames_every as u64)
        {
            write_frame(f, simulation, &mut self.frame_vorticity)?;
        }
        if simulation.step.is_multiple_of(scene.output.flush_every.max(1) as u64) {
            self.flush_csv()?;
            if let Some(r) = self.recording.as_mut() {
                r.flush()?;
            }
        }
        Ok(())
    }

    /// Flushes the CSV files: before a checkpoint exists they must hold every row up to it.
    fn flush_csv(&mut self) -> anyhow::Result<()> {
        self.series.flush().context("cannot write series.csv")?;
        if let Some((file, w)) = self.observer_csv.as_mut() {
            w.flush().with_context(|| format!("cannot write {file}"))?;
        }
        Ok(())
    }

    /// Writes the final (or, after a failure, diagnostic) state and closes the streams.
    fn finish(&mut self, scene: &Scene, simulation: &Simulation) -> anyhow::Result<()> {
        self.flush_csv()?;
        if let Some(f) = self.frames.as_mut()
            && !simulation.step.is_multiple_of(scene.output.frames_every as u64)
        {
            write_frame(f, simulation, &mut self.frame_vorticity)?;
        }
        if let Some(mut r) = self.recording.take() {
            if !r.frame_due(simulation.step) {
                r.record_frame(simulation)?;
            }
            r.finish()?;
        }
        Ok(())
    }
}

/// The state of the time loop besides the simulation.
struct Loop<'a> {
    scene: &'a Scene,
    out: &'a Path,
    observer: Observer,
    summary: Summary,
    carried: Carried,
    start: Instant,
}

impl Loop<'_> {
    /// Writes `checkpoint.json` after flushing the CSV files (and the recording) up to this step.
    fn checkpoint(&self, simulation: &Simulation, outputs: &mut Outputs) -> anyhow::Result<()> {
        if let Some(r) = outputs.recording.as_mut() {
            r.flush()?;
        }
        outputs.flush_csv()?;
        let c = Checkpoint {
            step: simulation.step,
            time: simulation.time,
            particles: &simulation.particles,
            observer: &self.observer,
            iterations_sum: self.carried.iterations_sum,
            iterations_max: self.summary.pressure_iterations_max,
            unconverged: self.summary.pressure_unconverged_steps,
            wall_seconds: self.carried.wall_before + self.start.elapsed().as_secs_f64(),
            wall_pushes: self.summary.wall_pushes.unwrap_or(0),
            fingerprint: Some(Fingerprint::of(self.scene)),
            conditioner: simulation.conditioner_state(),
            bodies: Some(simulation.motion_states()).filter(|s| !s.is_empty()),
            preconditioner: simulation.preconditioner_state(),
        };
        c.write(self.out)
    }

    /// Steps until the end, an interrupt or a failure of the simulation (`Ok(Err)`); an output that cannot
    /// be written is an `Err`.
    fn steps(
        &mut self,
        simulation: &mut Simulation,
        outputs: &mut Outputs,
        options: &RunOptions,
    ) -> anyhow::Result<Result<(), SimulationError>> {
        let scene = self.scene;
        let mut steps_total = (scene.time.end / scene.time.dt).round() as u64;
        let (mut dt_smallest, mut dt_largest) = (f64::INFINITY, 0.0f64);
        let first_step = simulation.step;
        let mut last_progress = Instant::now();
        let mut last_iterations = 0;
        let start = self.start;
        let progress = |simulation: &Simulation, steps_total: u64, pcg_iterations: usize, done: bool| {
            let rate = (simulation.step - first_step) as f64 / start.elapsed().as_secs_f64().max(1e-9);
            Progress {
                step: simulation.step,
                steps_total,
                time: simulation.time,
                steps_per_second: rate,
                eta_seconds: steps_total.saturating_sub(simulation.step) as f64 / rate.max(1e-9),
                pcg_iterations,
                done,
            }
        };
        let outcome = loop {
            let finished = match scene.time.adaptive {
                None => simulation.step >= steps_total,
                Some(_) => simulation.time >= scene.time.end - 1e-9 * scene.time.dt,
            };
            if finished {
                break Ok(());
            }
            if let Some(a) = scene.time.adaptive {
                let remaining = scene.time.end - simulation.time;
                match simulation.adaptive_dt(a, scene.time.dt, remaining) {
                    Ok(dt) => {
                        simulation.set_dt(dt);
                        dt_smallest = dt_smallest.min(dt);
                        dt_largest = dt_largest.max(dt);
                        steps_total = simulation.step + 1 + ((remaining - dt) / dt).max(0.0).ceil() as u64;
                    }
                    Err(e) => break Err(e),
                }
            }
            if options.interrupt.as_ref().is_some_and(|f| f.load(Ordering::SeqCst)) {
                self.summary.status = Status::Interrupted;
                break Ok(());
            }
            let report = match simulation.advance() {
                Ok(r) => r,
                Err(e) => break Err(e),
            };
            self.account(&report);
            self.observer.observe(simulation);
            outputs.after_step(scene, simulation, &report, &self.observer)?;
            if scene.output.checkpoint_every > 0
                && simulation.step.is_multiple_of(scene.output.checkpoint_every as u64)
            {
                self.checkpoint(simulation, outputs)?;
            }
            if let Some(rule) = scene.stop_rule()
                && self.observer.settling_check(rule).is_some_and(|v| v.settled)
            {
                self.summary.stop_reason = Some(StopReason::Converged);
                break Ok(());
            }
            last_iterations = report.solve.iterations;
            if let Some(sink) = &options.progress
                && last_progress.elapsed().as_secs_f64() > 0.25
            {
                last_progress = Instant::now();
                sink(&progress(simulation, steps_total, last_iterations, false));
            }
        };
        if let Some(sink) = &options.progress {
            sink(&progress(simulation, steps_total, last_iterations, true));
        }
        if scene.time.adaptive.is_some() && dt_largest > 0.0 {
            self.summary.metrics.time_step = Some(TimeStepMetrics {
                time_step_smallest: dt_smallest,
                time_step_largest: dt_largest,
                time_step_mean: simulation.time / simulation.step.max(1) as f64,
            });
        }
        Ok(outcome)
    }

    /// Adds a step's solver figures to the run's counters.
    fn account(&mut self, report: &StepReport) {
        self.carried.iterations_sum += report.solve.iterations as u64;
        let summary = &mut self.summary;
        summary.wall_pushes = Some(summary.wall_pushes.unwrap_or(0) + report.wall_pushes as u64);
        summary.pressure_iterations_max = summary.pressure_iterations_max.max(report.solve.iterations);
        if !report.solve.converged {
            summary.pressure_unconverged_steps += 1;
        }
    }

    /// The summary's figures of the state reached.
    fn conclude(&mut self, simulation: &Simulation, counts: Counts) {
        let wall = self.carried.wall_before + self.start.elapsed().as_secs_f64();
        let summary = &mut self.summary;
        summary.steps = simulation.step;
        summary.simulated_time = simulation.time;
        summary.wall_seconds = wall;
        summary.pressure_iterations_mean = self.carried.iterations_sum as f64 / simulation.step.max(1) as f64;
        summary.particle_steps_per_second = (counts.total as f64 * simulation.step as f64) / wall.max(1e-12);
        summary.timings = simulation.timings();
        summary.peak_memory_mb = peak_memory_mb();
        // The adaptive-step figures were set by the loop.
        let time_step = summary.metrics.time_step.take();
        summary.metrics = self.observer.metrics(simulation);
        summary.metrics.time_step = time_step;
        summary.metrics.fluid_particles_final = Some(simulation.particles.count(ParticleKind::Fluid));
    }
}

/// The time loop of a prepared (and, for a resume, restored) simulation, with its outputs. An output
/// that cannot be written (a full disk) stops the run: the summary then says why, if it can be written.
fn run_loop(
    scene: &Scene,
    out: &Path,
    options: &RunOptions,
    prepared: Prepared,
    summary: Summary,
    carried: Carried,
) -> anyhow::Result<Summary> {
    let Prepared { mut simulation, mut observer, counts } = prepared;
    let resumed_at = carried.resumed_at;
    summary.write(out)?;
    if resumed_at.is_none() {
        observer.observe(&simulation);
    }
    let mut state = Loop { scene, out, observer, summary, carried, start: Instant::now() };
    let result = (|| -> anyhow::Result<Result<(), SimulationError>> {
        let mut outputs = Outputs::open(scene, out, &state.observer, &simulation, resumed_at)?;
        let outcome = state.steps(&mut simulation, &mut outputs, options)?;
        outputs.finish(scene, &simulation)?;
        if outcome.is_ok() && scene.output.checkpoint_every > 0 {
            state.checkpoint(&simulation, &mut outputs)?;
        }
        Ok(outcome)
    })();
    state.conclude(&simulation, counts);
    let mut result = result;
    if let Some((file, text)) = state.observer.final_table() {
        let written = mps_io::write_atomic(&out.join(file), text.as_bytes());
        if let (Err(e), Ok(_)) = (written, &result) {
            result = Err(anyhow::Error::from(e).context(format!("cannot write {file}")));
        }
    }
    let mut summary = state.summary;
    match result {
        Ok(Ok(())) => {
            if summary.status == Status::Running {
                summary.status = Status::Ok;
            }
            let reason = match summary.status {
                Status::Interrupted => StopReason::Interrupted,
                _ => StopReason::EndTime,
            };
            summary.stop_reason.get_or_insert(reason);
        }
        Ok(Err(e)) => {
            summary.status = Status::Error(e.to_string());
            summary.stop_reason = Some(StopReason::Failed);
        }
        Err(e) => {
            summary.status = Status::Error(format!("{e:#}"));
            summary.stop_reason = Some(StopReason::Failed);
            // Where the disk allows it, the summary says why the run stopped.
            let _ = summary.write(out);
            return Err(e);
        }
    }
    summary.write(out)?;
    Ok(summary)
}

/// The default output folder of a scene: `results/NAME`.
pub fn default_out(scene: &Scene) -> PathBuf {
    PathBuf::from("results").join(&scene.name)
}

/// Writes the current state as a ParaView frame, with the vorticity (computed into `vorticity`) as extra point
/// data.
fn write_frame(
    series: &mut mps_io::PvdSeries,
    simulation: &Simulation,
    vorticity: &mut Vec<f64>,
) -> Result<(), mps_io::IoError> {
    simulation.vorticity_into(vorticity);
    let extra = [mps_io::PointField { name: "vorticity", values: vorticity }];
    series.write_frame_with(simulation.step, simulation.time, &simulation.particles, &extra)?;
    Ok(())
}

/// Peak resident set size of this process in MB, from `/proc/self/status` (Linux).
fn peak_memory_mb() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}
