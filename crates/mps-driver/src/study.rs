//! Studies: a list of driver runs that belong together (a Strouhal-Reynolds sweep, a convergence study),
//! written by the xtask as `study.ron` in the study's results folder and read back by every launcher.
//!
//! Why a file: the same study must run on this machine (a pool of processes), as a Slurm job array (one
//! task per case, `SLURM_ARRAY_TASK_ID` picks the case) and over MPI ranks, and be resumable by any of
//! them. Each launcher only needs "run case N of this file" (`mps-driver study FILE --index
//! N`); the collect step needs only the file and the case folders' `summary.json`.
//!
//! Format (RON, every field required):
//! ```ron
//! (
//!     kind: Sweep(geometry: "Paper", resolution: 20.0, end: 33.0, reynolds: [50.0, 100.0]),
//!     cases: [
//!         (label: "Re 50", dir: "re50", args: ["--reynolds", "50", "--resolution", "20"]),
//!         (label: "Re 100", dir: "re100", args: ["--reynolds", "100", "--resolution", "20"]),
//!     ],
//! )
//! ```

use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Name of the study file in a study's results folder.
pub const STUDY_FILE: &str = "study.ron";

/// Errors of reading, writing or indexing a study.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// The file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// Path.
        path: String,
        /// Cause.
        source: std::io::Error,
    },
    /// RON syntax or type error, with line and column.
    #[error("{path}:{line}:{column}: {message}")]
    Parse {
        /// Path.
        path: String,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What is wrong.
        message: String,
    },
    /// No case index was given and `SLURM_ARRAY_TASK_ID` is not set (or not a number).
    #[error(
        "no case index: give --index N (0 to {last}) or run inside a Slurm job array (SLURM_ARRAY_TASK_ID{env})"
    )]
    NoIndex {
        /// Highest valid index.
        last: usize,
        /// What the environment held, if anything.
        env: String,
    },
    /// A case folder that would lead out of the study folder.
    #[error(
        "{path}: case {index}: dir = {dir:?} must be a relative path inside the study folder (no `..`, no \
         absolute path)"
    )]
    Dir {
        /// The case index.
        index: usize,
        /// The folder as written.
        dir: String,
        /// The study file.
        path: String,
    },
    /// The index is past the last case.
    #[error("case index {index} is out of range: {path} has {count} cases (0 to {last})", last = count.saturating_sub(1))]
    Index {
        /// The index asked for.
        index: usize,
        /// Number of cases.
        count: usize,
        /// The study file.
        path: String,
    },
}

/// What a study is, for its collect step.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum StudyKind {
    /// `cargo xtask sweep`: the cylinder at each Reynolds number (one case each, in this order).
    Sweep {
        /// Tunnel geometry (`Paper` or `Open`).
        geometry: String,
        /// D/dp.
        resolution: f64,
        /// Simulated time per case (s).
        end: f64,
        /// Reynolds number of each case.
        reynolds: Vec<f64>,
    },
    /// `cargo xtask convergence`; the case list follows from the preset.
    Convergence {
        /// The quick preset.
        quick: bool,
    },
    /// `cargo xtask stability`; the case list follows from these settings.
    Stability {
        /// Simulated time of the stabilising-model runs (s); `None`: no model runs.
        models_end: Option<f64>,
        /// Simulated time of the extreme-Reynolds runs (s).
        extremes_end: f64,
        /// Start of the force analysis (s), if not the scene's default.
        analysis_start: Option<f64>,
        /// Resolutions D/dp of the extreme runs.
        resolutions: Vec<f64>,
        /// Tunnels of the extreme runs (`Paper`, `Open`); both when left out (study files before this field).
        #[serde(default = "both_tunnels")]
        tunnels: Vec<String>,
    },
    /// `cargo xtask conditioner`: the cylinder with each conditioning region (length x intensity) at each
    /// Reynolds number; the case list follows from these settings.
    Conditioner {
        /// The CI preset.
        quick: bool,
        /// Reynolds numbers.
        reynolds: Vec<f64>,
        /// Region lengths (m).
        lengths: Vec<f64>,
        /// Intensities a0 (1/s).
        intensities: Vec<f64>,
        /// D/dp.
        resolution: f64,
        /// Simulated time per case (s).
        end: f64,
        /// Extra `--set` overrides of every case.
        set: Vec<String>,
    },
    /// `cargo xtask viv`: the elastically mounted cylinder at each reduced velocity (one case each, in this
    /// order).
    Viv {
        /// D/dp.
        resolution: f64,
        /// Simulated time per case (s).
        end: f64,
        /// Mass ratio m*.
        mass_ratio: f64,
        /// Damping ratio zeta.
        damping_ratio: f64,
        /// Reduced velocity U* of each case.
        reduced_velocity: Vec<f64>,
    },
    /// `cargo xtask lockin`: the cylinder forced to oscillate across the stream at each frequency ratio
    /// `f / f_St0` (one case each, in this order).
    LockIn {
        /// D/dp.
        resolution: f64,
        /// Simulated time per case (s).
        end: f64,
        /// Amplitude A/D.
        amplitude: f64,
        /// The fixed cylinder's shedding frequency f_St0 (Hz) the ratios are taken of.
        shedding_frequency: f64,
        /// The fixed cylinder's lift amplitude (Cl) each wake peak is compared with (absent in studies
        /// written before it existed).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        shedding_lift: Option<f64>,
        /// Frequency ratio f / f_St0 of each case.
        frequency_ratio: Vec<f64>,
    },
}

fn both_tunnels() -> Vec<String> {
    vec!["Paper".into(), "Open".into()]
}

/// One run of a study.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyCase {
    /// Short name for progress and reports, e.g. `Re 100`.
    pub label: String,
    /// Output folder, relative to the folder that holds the study file.
    pub dir: String,
    /// Arguments of `mps-driver run` (scene file, `--set`, `--reynolds`, `--resolution`), without `--out`.
    pub args: Vec<String>,
}

/// A study file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Study {
    /// What the study is.
    pub kind: StudyKind,
    /// The runs, in index order.
    pub cases: Vec<StudyCase>,
}

impl Study {
    /// Reads a study file.
    pub fn load(path: &Path) -> Result<Self, StudyError> {
        let text = std::fs::read_to_string(path)
            .map_err(|source| StudyError::Io { path: path.display().to_string(), source })?;
        ron::from_str(&text).map_err(|e| StudyError::Parse {
            path: path.display().to_string(),
            line: e.span.start.line,
            column: e.span.start.col,
            message: e.code.to_string(),
        })
    }

    /// Writes the study file atomically (a temporary file, then a rename), so that a task starting while
    /// it is rewritten never reads half a file.
    pub fn save(&self, path: &Path) -> Result<(), StudyError> {
        let text = ron::ser::to_string_pretty(self, ron::ser::PrettyConfig::default())
            .expect("a study always serialises");
        // Under `mpirun` every rank writes the same study file at once: the helper's temporary names are
        // each writer's own, so no rank's rename takes another's file away.
        mps_io::write_atomic(path, (text + "\n").as_bytes()).map_err(|e| StudyError::Io {
            path: path.display().to_string(),
            source: std::io::Error::other(e.to_string()),
        })
    }

    /// The case at `index`, with an error naming the valid range; its folder must lie inside the study
    /// folder.
    pub fn case(&self, index: usize, path: &Path) -> Result<&StudyCase, StudyError> {
        let case = self.cases.get(index).ok_or_else(|| StudyError::Index {
            index,
            count: self.cases.len(),
            path: path.display().to_string(),
        })?;
        let dir = Path::new(&case.dir);
        let inside = !case.dir.is_empty()
            && dir
                .components()
                .all(|c| matches!(c, std::path::Component::Normal(_) | std::path::Component::CurDir));
        if !inside {
            return Err(StudyError::Dir { index, dir: case.dir.clone(), path: path.display().to_string() });
        }
        Ok(case)
    }

    /// The output folder of `case` for the study file at `path`.
    pub fn case_dir(path: &Path, case: &StudyCase) -> PathBuf {
        path.parent().unwrap_or(Path::new(".")).join(&case.dir)
    }

    /// The case index: `index` if given, else `SLURM_ARRAY_TASK_ID`.
    pub fn index(&self, index: Option<usize>) -> Result<usize, StudyError> {
        if let Some(i) = index {
            return Ok(i);
        }
        let env = std::env::var("SLURM_ARRAY_TASK_ID");
        env.as_deref().ok().and_then(|v| v.trim().parse().ok()).ok_or_else(|| StudyError::NoIndex {
            last: self.cases.len().saturating_sub(1),
            env: match env {
                Ok(v) => format!(" = {v:?}"),
                Err(_) => " not set".into(),
            },
        })
    }
}

/// The [`Status`](crate::Status) of a run folder's `summary.json`, if it has a readable one. Only the
/// `status` field is read, so a summary whose metrics this build cannot parse still tells how its run ended.
pub fn status_of(dir: &Path) -> Option<crate::Status> {
    #[derive(serde::Deserialize)]
    struct StatusOnly {
        status: crate::Status,
    }
    let text = std::fs::read_to_string(dir.join("summary.json")).ok()?;
    serde_json::from_str::<StatusOnly>(&text).ok().map(|s| s.status)
}

/// What [`plan`] decided for a case.
#[derive(Clone, Debug, PartialEq)]
pub enum Plan {
    /// The case finished before (its `summary.json` says `ok`) with the same scene: nothing to do.
    Finished,
    /// The folder holds a finished run of another scene (the study file changed): not to be replaced
    /// without `--force`. The text says what differs.
    Changed(String),
    /// A killed or preempted run of the same scene left a checkpoint: continue from it.
    Resume,
    /// Run from the start.
    Fresh,
}

/// Decides how to run a case whose scene is `scene` in `dir`: skip it if it finished (unless `force`),
/// continue it if its folder holds a checkpoint of the same scene (a preempted Slurm task, a killed
/// local run), else start it afresh.
pub fn plan(scene: &crate::Scene, dir: &Path, force: bool) -> Plan {
    if force {
        return Plan::Fresh;
    }
    let same_scene = crate::Scene::load(&dir.join("scene.ron")).is_ok_and(|s| &s == scene);
    let finished = status_of(dir).is_some_and(|s| s.is_ok());
    if finished {
        return if same_scene {
            Plan::Finished
        } else {
            Plan::Changed("its scene.ron differs from the case's scene".into())
        };
    }
    if same_scene && dir.join("checkpoint.json").exists() { Plan::Resume } else { Plan::Fresh }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn study() -> Study {
        Study {
            kind: StudyKind::Sweep {
                geometry: "Paper".into(),
                resolution: 10.0,
                end: 2.0,
                reynolds: vec![100.0, 1000.0],
            },
            cases: vec![
                StudyCase {
                    label: "Re 100".into(),
                    dir: "re100".into(),
                    args: vec!["--reynolds".into(), "100".into()],
                },
                StudyCase { label: "Re 1000".into(), dir: "re1000".into(), args: vec![] },
            ],
        }
    }

    /// Every MPI rank writes the study file at the start; concurrent writers must not take each other's
    /// temporary file away (they did with one shared temporary name: "No such file or directory").
    #[test]
    fn concurrent_saves_of_the_same_study_all_succeed() {
        let dir = std::env::temp_dir().join(format!("mps-study-concurrent-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(STUDY_FILE);
        std::thread::scope(|s| {
            for _ in 0..4 {
                s.spawn(|| {
                    for _ in 0..200 {
                        study().save(&path).unwrap();
                    }
                });
            }
        });
        assert_eq!(Study::load(&path).unwrap(), study());
        let left: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(left.len(), 1, "temporary files left behind: {left:?}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn round_trips_and_resolves_case_folders() {
        let dir = std::env::temp_dir().join(format!("mps-study-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(STUDY_FILE);
        study().save(&path).unwrap();
        let back = Study::load(&path).unwrap();
        assert_eq!(back, study());
        assert_eq!(Study::case_dir(&path, back.case(1, &path).unwrap()), dir.join("re1000"));
        let err = back.case(2, &path).unwrap_err().to_string();
        assert!(err.contains("case index 2 is out of range") && err.contains("2 cases (0 to 1)"), "{err}");
        assert_eq!(back.index(Some(1)).unwrap(), 1);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn parse_errors_name_line_and_column() {
        let dir = std::env::temp_dir().join(format!("mps-study-bad-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(STUDY_FILE);
        std::fs::write(
            &path,
            "(\n    kind: Convergence(quick: true),\n    cases: [(label: \"a\", dir: 3, args: [])],\n)\n",
        )
        .unwrap();
        let err = Study::load(&path).unwrap_err().to_string();
        assert!(err.contains(&format!("{}:3:", path.display())), "{err}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
