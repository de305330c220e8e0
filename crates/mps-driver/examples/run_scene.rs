//! Runs a scene from Rust through the driver's library API, not the binary: a scene from RON text, a
//! `--set`-style override, the checks, the run into a folder, and its `summary.json` read back with
//! the typed [`Summary`].
//!
//! `cargo run --release -p mps-driver --example run_scene [OUT]` runs a short decaying shear wave (a
//! 30 x 30 doubly periodic box, 0.2 s) into `OUT` (default: a new folder under the system's temporary
//! folder) and prints the kinetic-energy decay rate against the analytic `8 pi^2 nu / L^2`.

use anyhow::{Context, Result, ensure};
use mps_driver::setups::SetupMetrics;
use mps_driver::{RunOptions, Scene, Status, Summary};
use std::path::PathBuf;

/// The scene, as a file in `cases/` would hold it; fields left out take their defaults (docs/scenes.md).
const SCENE: &str = r#"
Scene(
    name: "shear_wave_example",
    spacing: 0.02,
    viscosity: 0.01,
    time: (dt: 0.005, end: 0.2),
    setup: ShearWave((cells: 30, amplitude: 0.1)),
    output: (recording: false, checkpoint_every: 0),
)
"#;

fn main() -> Result<()> {
    let out = match std::env::args_os().nth(1) {
        Some(dir) => PathBuf::from(dir),
        None => std::env::temp_dir().join(format!("mps-run-scene-{}", std::process::id())),
    };
    // Overrides are the command line's `--set PATH=VALUE`.
    let scene = Scene::from_ron(SCENE, "run_scene.rs")?.with_overrides(&["viscosity=0.02".to_string()])?;
    scene.check()?;
    // `force`: this example may be run again into the same folder.
    let options = RunOptions { force: true, ..RunOptions::default() };
    let summary = mps_driver::run(&scene, &out, &options).context("the run failed")?;
    ensure!(summary.status == Status::Ok, "run ended with status {}", summary.status);

    // What a script would do later: read the run folder's summary.json.
    let read = Summary::read(&out)?;
    ensure!(read.steps == summary.steps, "summary.json says {} steps, the run {}", read.steps, summary.steps);
    let Some(SetupMetrics::ShearWave(m)) = &read.metrics.setup else {
        anyhow::bail!("{}: no shear-wave metrics", out.join("summary.json").display());
    };
    println!(
        "{}: {} particles, {} steps to t = {} s in {:.2} s",
        read.scene, read.particles.total, read.steps, read.simulated_time, read.wall_seconds
    );
    println!(
        "decay rate {:.4} 1/s, analytic {:.4} 1/s, relative error {:.4}",
        m.decay_rate, m.decay_rate_expected, m.decay_rate_error
    );
    println!("outputs in {}", out.display());
    Ok(())
}
