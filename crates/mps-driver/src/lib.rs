//! The MPS driver: scenes (RON files in `cases/`), the run loop, the verification setups with their typed
//! metrics, and the outputs (`summary.json`, `series.csv`, `forces.csv`, recordings, checkpoints).
//!
//! What it is for: running a scene end to end, from the command line (`mps-driver run`) or as a library
//! ([`run::run`]): `scene.rs` reads the scene, `setups/` builds each setup's particles and observes it
//! (one file per setup), `run.rs` drives the time loop and writes the outputs. What it is not for: the
//! numerics. The time step ([`Simulation::advance`], the algorithm of the seed paper's Fig. 1) is in
//! `mps-solver` (re-exported in [`simulation`]); operators, pressure, geometry, conditioner and the force
//! analysis are in their layer crates (`mps-operators`, `mps-pressure`, `mps-geometry`, `mps-conditioner`,
//! `mps-analysis`). It implements no equation of its own beyond the setups' initial fields.

pub mod estimate;
mod floats;
pub mod output;
pub(crate) mod recording;
pub mod run;
pub mod scene;
pub mod setups;
pub mod simulation;
pub mod study;

pub use output::{Status, StopReason};
pub use run::{Progress, ProgressSink, RunOptions, Summary, run};
pub use scene::{Scene, SceneError};
pub use simulation::{Simulation, SimulationError};
