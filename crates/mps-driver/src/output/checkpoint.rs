//! `checkpoint.json`: everything the time loop needs to continue bit for bit, with a fingerprint of the
//! scene it was written for, and the checks a resume makes before it touches the folder.

use crate::scene::{MAX_STEPS, Scene};
use anyhow::{Context, bail};
use mps_core::Particles;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The scene a checkpoint was written for and the program that wrote it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) struct Fingerprint {
    /// FNV-1a 64 (hex) of the scene's RON with `time.end` zeroed: `--end` legitimately changes the end.
    pub scene_hash: String,
    /// `mps-driver VERSION (COMMIT)`.
    pub program: String,
    /// The scene as run, as RON, so that a refused resume can name the fields that differ.
    pub scene: String,
}

impl Fingerprint {
    /// The fingerprint of `scene` as run by this program.
    pub fn of(scene: &Scene) -> Self {
        Self {
            scene_hash: scene_hash(scene),
            program: format!("mps-driver {}", crate::recording::BUILD),
            scene: scene.to_ron(),
        }
    }
}

/// FNV-1a 64 of the scene's RON without its end time: stable across runs, platforms and processes (the
/// standard library's hasher is randomly keyed).
fn scene_hash(scene: &Scene) -> String {
    let mut canonical = scene.clone();
    canonical.time.end = 0.0;
    let hash = canonical
        .to_ron()
        .bytes()
        .fold(0xcbf2_9ce4_8422_2325u64, |h, b| (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3));
    format!("{hash:016x}")
}

/// A checkpoint (JSON, whose shortest-round-trip number format restores every f64 exactly).
#[derive(Serialize, Deserialize)]
pub(crate) struct Checkpoint<P, O> {
    /// Steps taken.
    pub step: u64,
    /// Simulated time (s).
    pub time: f64,
    /// The particle state.
    pub particles: P,
    /// The observer with its history.
    pub observer: O,
    /// Sum of PCG iterations so far.
    pub iterations_sum: u64,
    /// Largest PCG iteration count of a step so far.
    pub iterations_max: usize,
    /// Steps whose solve missed the tolerance so far.
    pub unconverged: u64,
    /// Wall seconds of the time loop so far.
    pub wall_seconds: f64,
    /// Absent in checkpoints written before the guard existed.
    #[serde(default)]
    pub wall_pushes: u64,
    /// Absent in checkpoints written before fingerprints: they resume unchecked, with a note in the summary.
    #[serde(default)]
    pub fingerprint: Option<Fingerprint>,
    /// The state of the conditioner's law (the integral law's target raise). Absent in checkpoints written
    /// before the law existed, all of the paper's law, whose state is the default (zero); absent also for
    /// scenes without a conditioner.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub conditioner: Option<mps_conditioner::ConditionerState>,
    /// The state of each moving body in the simulation's order (an elastic body's displacement, velocity,
    /// force and energy bookkeeping; a prescribed one's is a function of time). Absent without moving
    /// bodies and in checkpoints from before them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bodies: Option<Vec<mps_solver::ElasticState>>,
    /// The multigrid hierarchy the next solve adapts (`pressure.solver.multigrid.rebuild_every` above 1),
    /// so that the resumed run's solves are the unbroken run's. Absent with the default settings (rebuilt
    /// every step) and in checkpoints from before it; a resume without it aggregates afresh, which changes
    /// the results at rounding level only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub preconditioner: Option<mps_pressure::PreconditionerState>,
}

impl<P: Serialize, O: Serialize> Checkpoint<P, O> {
    /// Replaces `dir/checkpoint.json` atomically and durably.
    pub fn write(&self, dir: &Path) -> anyhow::Result<()> {
        let text = serde_json::to_string(self).context("cannot serialise the checkpoint")?;
        mps_io::write_atomic(&dir.join("checkpoint.json"), text.as_bytes())?;
        Ok(())
    }
}

/// What a resume asks of a checkpoint.
pub(crate) struct CheckpointCheck<'a> {
    /// The scene the resume will run (from `scene.ron`, with `--end` applied).
    pub scene: &'a Scene,
    /// The particles that scene builds.
    pub built: &'a Particles,
    /// `--force-scene`: continue although the scene differs from the checkpoint's.
    pub force_scene: bool,
}

impl<O: for<'de> Deserialize<'de>> Checkpoint<Particles, O> {
    /// Reads `dir/checkpoint.json`.
    pub fn read(dir: &Path) -> anyhow::Result<Self> {
        let path = dir.join("checkpoint.json");
        let text = std::fs::read_to_string(&path)
            .with_context(|| format!("no checkpoint to resume from: cannot read {}", path.display()))?;
        serde_json::from_str(&text).with_context(|| format!("{} is damaged", path.display()))
    }

    /// Checks that the checkpoint can continue `check.scene`: its counters are sane, its particles are
    /// those the scene builds, and its scene is the same (unless `force_scene`). Returns the notes for the
    /// summary; the error names the file and what differs.
    pub fn check(&self, check: &CheckpointCheck) -> anyhow::Result<Vec<String>> {
        let file = "checkpoint.json";
        let scene = check.scene;
        let mut notes = Vec::new();
        match &self.fingerprint {
            None => notes.push(format!(
                "{file} carries no scene fingerprint (written by a version before fingerprints): the scene \
                 was not checked against it"
            )),
            Some(f) => {
                let now = Fingerprint::of(scene);
                // The checkpoint's scene, read by this program: a field added since (with its default)
                // changes the RON but not the scene, so an older run still resumes without --force-scene.
                let same_scene = f.scene_hash == now.scene_hash
                    || Scene::from_ron(&f.scene, "checkpoint.json (fingerprint)")
                        .is_ok_and(|before| scene_hash(&before) == now.scene_hash);
                if !same_scene {
                    let changed = differences(&f.scene, scene);
                    if !check.force_scene {
                        bail!(
                            "{file} was written for another scene than scene.ron holds now (changed: {changed}; \
                             fingerprint {} -> {}): scene.ron was edited or another run wrote this folder; \
                             resume with --force-scene to continue with the changed scene deliberately",
                            f.scene_hash,
                            now.scene_hash
                        );
                    }
                    notes.push(format!(
                        "resumed with --force-scene: the scene differs from the checkpoint's (changed: \
                         {changed}; fingerprint {} -> {})",
                        f.scene_hash, now.scene_hash
                    ));
                }
                if f.program != now.program {
                    notes.push(format!("{file} was written by {}; resumed by {}", f.program, now.program));
                }
            }
        }
        self.check_counters(scene, check.force_scene)?;
        check_particles(&self.particles, check.built)?;
        Ok(notes)
    }

    fn check_counters(&self, scene: &Scene, force_scene: bool) -> anyhow::Result<()> {
        let file = "checkpoint.json";
        if self.step as f64 > MAX_STEPS {
            bail!(
                "{file}: step = {} exceeds the limit of {MAX_STEPS:.0e} steps: the file is damaged",
                self.step
            );
        }
        if !(self.time.is_finite() && self.time >= 0.0) {
            bail!("{file}: time = {} is not a non-negative finite number: the file is damaged", self.time);
        }
        // Each step is at most `dt` long (fixed or adaptive); a changed `dt` (`--force-scene`) voids the bound.
        let bound = self.step as f64 * scene.time.dt * (1.0 + 1e-6) + 1e-12;
        if !force_scene && self.time > bound {
            bail!(
                "{file}: time = {} s after step {} is more than step x time.dt = {} s: the file is damaged",
                self.time,
                self.step,
                self.step as f64 * scene.time.dt
            );
        }
        if !(self.wall_seconds.is_finite() && self.wall_seconds >= 0.0) {
            bail!("{file}: wall_seconds = {} is not a non-negative finite number", self.wall_seconds);
        }
        Ok(())
    }
}

/// The checkpoint's particles must be the ones the scene builds (same count and kinds), with one entry per
/// particle in every field and a finite state.
fn check_particles(p: &Particles, built: &Particles) -> anyhow::Result<()> {
    let file = "checkpoint.json";
    let n = p.position.len();
    let lengths = [
        ("velocity", p.velocity.len()),
        ("pressure", p.pressure.len()),
        ("number_density", p.number_density.len()),
        ("kind", p.kind.len()),
        ("body", p.body.len()),
        ("normal", p.normal.len()),
        ("depth", p.depth.len()),
        ("id", p.id.len()),
    ];
    if let Some((field, len)) = lengths.iter().find(|(_, len)| *len != n) {
        bail!(
            "{file}: particles.{field} has {len} entries but particles.position has {n}: the file is damaged"
        );
    }
    if n != built.len() {
        let k = mps_geometry::counts(built);
        bail!(
            "{file} holds {n} particles but scene.ron builds {} ({} fluid, {} wall, {} dummy): the spacing or the \
             setup differs from the run that wrote the checkpoint (an edited scene.ron, or another run into this \
             folder); start a fresh run, or restore the scene it was written with",
            built.len(),
            k.fluid,
            k.wall,
            k.dummy
        );
    }
    let finite = |v: &glam::DVec2| v.is_finite();
    if let Some(i) = (0..n).find(|&i| !finite(&p.position[i]) || !finite(&p.velocity[i])) {
        bail!("{file}: particle {i} has a non-finite position or velocity: the file is damaged");
    }
    Ok(())
}

/// The fields in which the scene RON `before` and `after` differ (`time.end` aside), for the message of a
/// refused resume: `viscosity 0.01 -> 0.02`.
fn differences(before: &str, after: &Scene) -> String {
    let Ok(before) = Scene::from_ron(before, "checkpoint.json (fingerprint)") else {
        return "the checkpoint's scene cannot be read".into();
    };
    let (Ok(a), Ok(b)) = (serde_json::to_value(&before), serde_json::to_value(after)) else {
        return "unknown".into();
    };
    let mut out = Vec::new();
    diff_values("", &a, &b, &mut out);
    out.retain(|d| !d.starts_with("time.end "));
    if out.is_empty() {
        return "no field; the program's scene format changed".into();
    }
    let more = out.len().saturating_sub(5);
    out.truncate(5);
    let mut text = out.join(", ");
    if more > 0 {
        text.push_str(&format!(" and {more} more"));
    }
    text
}

fn diff_values(path: &str, a: &serde_json::Value, b: &serde_json::Value, out: &mut Vec<String>) {
    use serde_json::Value;
    match (a, b) {
        (Value::Object(x), Value::Object(y)) if x.keys().eq(y.keys()) => {
            for (k, v) in x {
                let p = if path.is_empty() { k.clone() } else { format!("{path}.{k}") };
                diff_values(&p, v, &y[k], out);
            }
        }
        (Value::Array(x), Value::Array(y)) if x.len() == y.len() => {
            for (k, (v, w)) in x.iter().zip(y).enumerate() {
                diff_values(&format!("{path}[{k}]"), v, w, out);
            }
        }
        _ if a != b => out.push(format!("{path} {a} -> {b}")),
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene() -> Scene {
        Scene::from_ron(include_str!("../../../../cases/shear_wave.ron"), "shear_wave").unwrap()
    }

    #[test]
    fn the_fingerprint_ignores_the_end_time_and_nothing_else() {
        let a = Fingerprint::of(&scene());
        let mut longer = scene();
        longer.time.end *= 3.0;
        assert_eq!(Fingerprint::of(&longer).scene_hash, a.scene_hash);
        let mut other = scene();
        other.viscosity *= 1.0 + 1e-12;
        assert_ne!(Fingerprint::of(&other).scene_hash, a.scene_hash);
        assert_eq!(a.scene_hash.len(), 16);
        assert_eq!(differences(&a.scene, &other), format!("viscosity 0.01 -> {}", other.viscosity));
    }

    /// A checkpoint of an older build stores the scene without the fields added since; read by this
    /// program it is the same scene, so the resume is not refused.
    #[test]
    fn a_scene_written_before_a_field_was_added_is_the_same_scene() {
        let text = include_str!("../../../../cases/cylinder.ron");
        let scene = Scene::from_ron(text, "cylinder").unwrap();
        assert!(!text.contains("stop_when_converged") && scene.to_ron().contains("stop_when_converged"));
        let old =
            Fingerprint { scene_hash: "0000000000000000".into(), program: "old".into(), scene: text.into() };
        let particles = crate::run::prepare(&scene).unwrap().simulation.particles;
        let checkpoint = Checkpoint {
            step: 0,
            time: 0.0,
            particles,
            observer: (),
            iterations_sum: 0,
            iterations_max: 0,
            unconverged: 0,
            wall_seconds: 0.0,
            wall_pushes: 0,
            fingerprint: Some(old),
            conditioner: None,
            bodies: None,
            preconditioner: None,
        };
        let built = checkpoint.particles.clone();
        let check = CheckpointCheck { scene: &scene, built: &built, force_scene: false };
        let notes = checkpoint.check(&check).expect("the same scene");
        assert!(notes.iter().any(|n| n.contains("written by old")), "{notes:?}");
        let mut other = scene.clone();
        other.viscosity *= 2.0;
        let check = CheckpointCheck { scene: &other, built: &built, force_scene: false };
        assert!(checkpoint.check(&check).is_err());
    }
}
