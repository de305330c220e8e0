//! Command-line driver: `mps-driver run SCENE --out DIR`.

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use mps_driver::{RunOptions, Scene, run};
use std::path::PathBuf;

#[derive(Parser)]
#[command(name = "mps-driver", version, about = "MPS particle simulation of flows around bodies")]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scene.
    Run {
        /// Scene file (RON).
        scene: PathBuf,
        /// Output folder (default results/NAME).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Override a scene field: --set path.to.field=value (repeatable).
        #[arg(long = "set", value_name = "PATH=VALUE")]
        set: Vec<String>,
        /// No progress output.
        #[arg(long)]
        quiet: bool,
    },
}

fn main() -> Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Some(Command::Run { scene, out, set, quiet }) => {
            let scene = Scene::load(&scene)?.with_overrides(&set)?;
            let out = out.unwrap_or_else(|| mps_driver::run::default_out(&scene));
            let summary = run(&scene, &out, &RunOptions { progress: !quiet, interrupt: None })
                .with_context(|| format!("run of {} failed", scene.name))?;
            println!(
                "{}: status {}, {} steps in {:.1} s",
                scene.name, summary.status, summary.steps, summary.wall_seconds
            );
            println!("metrics: {}", serde_json::to_string_pretty(&summary.metrics)?);
            println!("outputs in {}", out.display());
            if summary.status != "ok" {
                std::process::exit(1);
            }
            Ok(())
        }
        None => {
            anyhow::bail!("no default scene yet: use `mps-driver run cases/NAME.ron`");
        }
    }
}
