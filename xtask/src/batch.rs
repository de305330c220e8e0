//! The vocabulary every batch command shares: where the cases run ([`Launcher`]), how many at once and
//! with which driver ([`BatchArgs`]), and what a launch leaves to the caller ([`Launched`]). The lowest
//! module of the launchers: the local pool ([`crate::runner`]), the Slurm scripts ([`crate::launch`]) and
//! the MPI ranks (`mpi_launch`) all build on it.

use anyhow::{Context, Result, bail};
use std::path::{Path, PathBuf};
use std::process::Command;

/// Where the cases run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum Launcher {
    /// Processes on this machine, `--jobs` at a time.
    #[default]
    Local,
    /// A Slurm job array (one task per case) and a dependent collect job.
    Slurm,
    /// MPI ranks (build with `--features mpi` and start with `mpirun -n K`).
    Mpi,
}

/// How a batch runs: shared by the commands that run many cases.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct BatchArgs {
    /// Cases run at once (default: the core count).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Rerun cases that already finished.
    #[arg(long)]
    pub force: bool,
    /// Where the cases run: `local` (this machine, `--jobs` at a time), `slurm` (a job array) or `mpi`
    /// (over the ranks of `mpirun`; needs `--features mpi`).
    #[arg(long, value_enum, default_value = "local")]
    pub launcher: Launcher,
    /// Use this mps-driver binary instead of building one (`cargo build --release -p mps-driver`): e.g. a
    /// copy that later builds cannot replace while a long study runs.
    #[arg(long)]
    pub driver: Option<PathBuf>,
    /// Every case stops once its St and mean Cd (and every elastic body's settled amplitude) have settled
    /// (`mps-driver run --until-converged`; the case's end time stays the longest it may run). Each
    /// summary's `stop_reason` says which stopped.
    #[arg(long)]
    pub until_converged: bool,
}

impl BatchArgs {
    /// The driver binary: `--driver`, else a fresh release build.
    pub fn driver(&self, root: &Path) -> Result<PathBuf> {
        match &self.driver {
            Some(d) => Ok(d.clone()),
            None => build_driver(root),
        }
    }

    /// Cases at once: `--jobs`, else the core count.
    pub fn jobs(&self) -> usize {
        self.jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get())).max(1)
    }
}

/// What a launch leaves to the caller.
pub enum Launched {
    /// The cases ran here: collect now. The batch wall time in seconds.
    Collect(f64),
    /// The cases run elsewhere (Slurm) or this process is not the collecting rank: nothing to collect.
    Elsewhere,
}

/// Builds the driver once (release profile) and returns its path.
pub fn build_driver(root: &Path) -> Result<PathBuf> {
    let status = Command::new(env!("CARGO"))
        .args(["build", "--release", "-p", "mps-driver"])
        .current_dir(root)
        .status()
        .context("cannot run cargo build")?;
    if !status.success() {
        bail!("building mps-driver failed");
    }
    Ok(root.join("target/release/mps-driver"))
}
