//! The output folder of a run: one run at a time (the lock file), and no new run over an old one's files.

use anyhow::{Context, bail};
use std::path::{Path, PathBuf};

/// Name of the lock file a run holds in its folder while it writes there.
pub(crate) const LOCK_FILE: &str = "run.lock";

/// Files whose presence means a folder holds a run: every run writes `scene.ron` first.
const RUN_MARKERS: [&str; 3] = ["scene.ron", "summary.json", "checkpoint.json"];

/// The exclusive right to write into a run folder, released (the lock file removed) on drop. The lock
/// file holds the process id; a lock whose process no longer runs (a killed run) is taken over.
pub(crate) struct RunLock {
    path: PathBuf,
}

impl RunLock {
    /// Takes the lock of `dir` (which must exist), or says which process holds it.
    pub(crate) fn acquire(dir: &Path) -> anyhow::Result<Self> {
        let path = dir.join(LOCK_FILE);
        for _ in 0..2 {
            match std::fs::OpenOptions::new().write(true).create_new(true).open(&path) {
                Ok(mut file) => {
                    use std::io::Write;
                    writeln!(file, "{}", std::process::id())
                        .with_context(|| format!("cannot write {}", path.display()))?;
                    return Ok(Self { path });
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    let holder =
                        std::fs::read_to_string(&path).ok().and_then(|t| t.trim().parse::<u32>().ok());
                    if holder.is_some_and(process_runs) {
                        bail!(
                            "another run (process {}) is writing into {}: wait for it to end, or use another \
                             --out (if no such run is active, delete {})",
                            holder.unwrap_or_default(),
                            dir.display(),
                            path.display()
                        );
                    }
                    // The holder was killed: its lock is stale.
                    let _ = std::fs::remove_file(&path);
                }
                Err(e) => return Err(e).with_context(|| format!("cannot create {}", path.display())),
            }
        }
        bail!("cannot take {}: another process keeps creating it", path.display())
    }
}

impl Drop for RunLock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

/// Whether process `pid` runs. Where `/proc` is missing the answer is yes, so that a lock is never
/// broken on a guess (the message says how to remove it).
fn process_runs(pid: u32) -> bool {
    if !Path::new("/proc/self").exists() {
        return true;
    }
    // A zombie (killed, not yet reaped by its parent) writes nothing any more.
    match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
        Ok(stat) => stat.rsplit_once(')').is_none_or(|(_, rest)| !rest.trim_start().starts_with(['Z', 'X'])),
        Err(_) => false,
    }
}

/// The first file that shows `dir` holds a run (its `scene.ron`, `summary.json` or `checkpoint.json`).
pub(crate) fn previous_run(dir: &Path) -> Option<&'static str> {
    RUN_MARKERS.into_iter().find(|f| dir.join(f).exists())
}

/// Whether `name` is a file a run writes into its folder (and `--force` may delete).
fn is_run_output(name: &str) -> bool {
    const FILES: [&str; 7] = [
        "scene.ron",
        "summary.json",
        "checkpoint.json",
        "series.csv",
        "forces.csv",
        "analysis.json",
        "stream_profile.csv",
    ];
    FILES.contains(&name)
        || name == mps_io::FRAMES_DIR
        || (name.starts_with("recording") && name.ends_with(".mcap"))
        || (name.starts_with("particles") && name.ends_with(".pvd"))
        || name.ends_with(".tmp")
}

/// Deletes the files of an earlier run from `dir` (for `--force`), and nothing else: a folder given as
/// `--out` may hold the user's own files.
pub(crate) fn clear_previous_run(dir: &Path) -> anyhow::Result<()> {
    for entry in std::fs::read_dir(dir).with_context(|| format!("cannot list {}", dir.display()))? {
        let entry = entry?;
        let name = entry.file_name().to_string_lossy().into_owned();
        if !is_run_output(&name) {
            continue;
        }
        let path = entry.path();
        let removed = if entry.file_type()?.is_dir() {
            std::fs::remove_dir_all(&path)
        } else {
            std::fs::remove_file(&path)
        };
        removed.with_context(|| format!("--force: cannot remove {} of the earlier run", path.display()))?;
    }
    Ok(())
}
