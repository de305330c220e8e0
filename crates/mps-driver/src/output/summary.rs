//! `summary.json`: what a run did, rewritten (atomically) when the run starts and when it ends, and read
//! back by the same type ([`Summary::read`]) by the tools that gather a study's runs.

use super::Status;
use crate::simulation::PhaseTimes;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Particle counts by kind.
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize)]
pub struct Counts {
    /// Fluid particles.
    pub fluid: usize,
    /// First-layer wall particles.
    pub wall: usize,
    /// Dummy particles.
    pub dummy: usize,
    /// All particles.
    pub total: usize,
}

/// Why a run's time loop ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// It reached `time.end`.
    EndTime,
    /// The stopping rule `setup.stop_when_converged` found St and the mean Cd (and every elastic body's
    /// settled amplitude) settled (details in `metrics.settling`).
    Converged,
    /// An interrupt (Ctrl-C, SIGTERM) stopped it; it can be resumed.
    Interrupted,
    /// The simulation failed or an output could not be written (`status` says why).
    Failed,
}

/// Contents of `summary.json`.
///
/// Fields that older programs did not write (`wall_pushes`, `notes`, ...) read as their defaults, so the
/// summaries of earlier runs still parse.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Summary {
    /// "running", "ok", "interrupted", or "error: ...".
    pub status: Status,
    /// Scene name.
    pub scene: String,
    /// Program version and the commit it was built from.
    pub program: String,
    /// Particle counts by kind.
    pub particles: Counts,
    /// Steps taken.
    pub steps: u64,
    /// Simulated time reached (s).
    pub simulated_time: f64,
    /// Wall-clock seconds of the time loop.
    pub wall_seconds: f64,
    /// Mean PCG iterations per step.
    pub pressure_iterations_mean: f64,
    /// Largest PCG iteration count of a step.
    pub pressure_iterations_max: usize,
    /// Steps whose pressure solve missed the tolerance.
    #[serde(default)]
    pub pressure_unconverged_steps: u64,
    /// Particle moves of the wall-penetration guard over the run (`collision.penetration_limit`; per step in
    /// `series.csv`). Zero in a healthy run: each one is a fluid particle that had slipped into a wall.
    /// `None` only in a summary read back from a build before the guard, which did not count them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wall_pushes: Option<u64>,
    /// Particle-steps per second of wall time.
    pub particle_steps_per_second: f64,
    /// Time step (s).
    pub dt: f64,
    /// Phase timings (s).
    pub timings: PhaseTimes,
    /// Peak resident memory of the process (MB, `VmHWM` of `/proc/self/status`; null where unavailable).
    #[serde(default)]
    pub peak_memory_mb: Option<f64>,
    /// What a resume could not check or was told to accept: a checkpoint without a scene fingerprint, one
    /// written by another program version, a scene changed with `--force-scene`. Absent when empty.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub notes: Vec<String>,
    /// Why the time loop ended; absent while running and in summaries of builds before it was recorded.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stop_reason: Option<StopReason>,
    /// The setup's figures.
    #[serde(default)]
    pub metrics: crate::setups::Metrics,
}

impl Summary {
    /// The summary of a run of scene `name` with time step `dt` that has not started.
    pub fn new(name: &str, dt: f64) -> Self {
        Self {
            status: Status::Running,
            scene: name.to_string(),
            program: format!("mps-driver {}", crate::recording::BUILD),
            particles: Counts::default(),
            steps: 0,
            simulated_time: 0.0,
            wall_seconds: 0.0,
            pressure_iterations_mean: 0.0,
            pressure_iterations_max: 0,
            pressure_unconverged_steps: 0,
            wall_pushes: Some(0),
            particle_steps_per_second: 0.0,
            dt,
            timings: PhaseTimes::default(),
            peak_memory_mb: None,
            notes: Vec::new(),
            stop_reason: None,
            metrics: crate::setups::Metrics::default(),
        }
    }

    /// Reads `dir/summary.json`.
    pub fn read(dir: &Path) -> Result<Self, SummaryError> {
        let path = dir.join("summary.json");
        let text = std::fs::read_to_string(&path)
            .map_err(|source| SummaryError::Read { path: path.clone(), source })?;
        serde_json::from_str(&text).map_err(|source| SummaryError::Parse { path, source })
    }

    /// Replaces `dir/summary.json` atomically and durably: a crash while writing never leaves a half or an
    /// empty summary.
    pub fn write(&self, dir: &Path) -> Result<(), mps_io::IoError> {
        let text = serde_json::to_string_pretty(self).expect("a summary always serialises");
        mps_io::write_atomic(&dir.join("summary.json"), text.as_bytes())
    }
}

/// Why [`Summary::read`] failed.
#[derive(Debug, thiserror::Error)]
pub enum SummaryError {
    /// The file is missing or unreadable.
    #[error("cannot read {}: {source}", path.display())]
    Read {
        /// The file.
        path: std::path::PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The file is not a summary this program understands.
    #[error("{} is not a run summary: {source} (rerun the case, or read it with the program that wrote it)", path.display())]
    Parse {
        /// The file.
        path: std::path::PathBuf,
        /// The cause.
        source: serde_json::Error,
    },
}

#[cfg(test)]
mod tests {
    use super::Summary;
    use crate::setups::SetupMetrics;

    /// Summaries written by the program at commit fc05d78 (before these types could be read back).
    const OLDER: [(&str, &str); 6] = [
        ("cylinder_adaptive", include_str!("fc05d78/cylinder_adaptive.json")),
        ("cylinder_resumed", include_str!("fc05d78/cylinder_resumed.json")),
        ("buoyancy", include_str!("fc05d78/buoyancy.json")),
        ("poiseuille", include_str!("fc05d78/poiseuille.json")),
        ("shear_wave", include_str!("fc05d78/shear_wave.json")),
        ("taylor_green", include_str!("fc05d78/taylor_green.json")),
    ];

    #[test]
    fn older_summaries_read_back_to_their_setup_and_rewrite_to_the_same_json() {
        for (name, text) in OLDER {
            let summary: Summary = serde_json::from_str(text).unwrap_or_else(|e| panic!("{name}: {e}"));
            let setup = summary.metrics.setup.as_ref().unwrap_or_else(|| panic!("{name}: no setup metrics"));
            let expected = match setup {
                SetupMetrics::Cylinder(_) => name.starts_with("cylinder"),
                SetupMetrics::Hydrostatic(h) => name == "buoyancy" && h.buoyancy.is_some(),
                SetupMetrics::Poiseuille(_) => name == "poiseuille",
                SetupMetrics::Couette(_) | SetupMetrics::DamBreak(_) => false,
                SetupMetrics::TaylorGreen(_) => name == "taylor_green",
                SetupMetrics::ShearWave(_) => name == "shear_wave",
            };
            assert!(expected, "{name} read as {setup:?}");
            // Everything is written again key for key, value for value.
            let original: serde_json::Value = serde_json::from_str(text).unwrap();
            let again = serde_json::to_value(&summary).unwrap();
            assert_eq!(again, original, "{name}");
        }
    }

    #[test]
    fn a_cylinder_summary_has_its_coefficients_and_time_steps() {
        let resumed: Summary = serde_json::from_str(OLDER[1].1).unwrap();
        let c = resumed.metrics.cylinder().expect("cylinder metrics");
        assert!(c.analysis.coefficients.as_ref().is_some_and(|k| k.cd_mean.is_finite()));
        assert!(resumed.status.is_ok() && resumed.metrics.time_step.is_none());
        let adaptive: Summary = serde_json::from_str(OLDER[0].1).unwrap();
        assert!(adaptive.metrics.time_step.is_some() && adaptive.metrics.cylinder().is_some());
    }

    #[test]
    fn a_running_summary_has_no_metrics_and_a_broken_one_names_the_file() {
        let dir = std::env::temp_dir().join(format!("mps-summary-read-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let running = Summary::new("cylinder", 0.004);
        running.write(&dir).unwrap();
        let back = Summary::read(&dir).unwrap();
        assert_eq!(back.status, crate::Status::Running);
        assert!(back.metrics.setup.is_none() && back.metrics.fluid_particles_final.is_none());
        std::fs::write(dir.join("summary.json"), "{\"status\": \"finished\"}").unwrap();
        let e = Summary::read(&dir).unwrap_err().to_string();
        assert!(e.contains("summary.json") && e.contains("finished"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
