//! The bad-input matrix: the built binary on a table of broken scenes, `--set` abuse, reused, locked and
//! full output folders, and damaged or edited run folders. For each: the exit code (1 for a refusal, never
//! 101 for a panic), no panic message, and an error that names the field or the file. Every row runs in
//! well under a second (the scenes are checked, or run for a few steps of the 50 x 50 shear wave).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn driver() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_mps-driver"));
    // Error messages without backtraces, whatever the environment of the test run.
    c.env("RUST_BACKTRACE", "0").env("RUST_LIB_BACKTRACE", "0");
    c
}

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn case(name: &str) -> String {
    repo().join("cases").join(format!("{name}.ron")).display().to_string()
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("mps-bad-input-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs the driver with `args` and checks the refusal: exit code `code`, no panic, every `needle` in
/// stderr.
fn expect(label: &str, args: &[&str], code: i32, needles: &[&str]) -> Output {
    let out = driver().args(args).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{label}: panicked: {err}");
    assert_eq!(out.status.code(), Some(code), "{label}: exit code; stderr: {err}");
    for needle in needles {
        assert!(err.contains(needle), "{label}: the message does not name {needle:?}: {err}");
    }
    out
}

/// A short finished shear-wave run (4 steps, a checkpoint at the end) in `dir`.
fn finished_run(dir: &Path) {
    let d = dir.display().to_string();
    let args = ["run", &case("shear_wave"), "--set", "time.end=0.02", "--out", &d, "--quiet"];
    expect("base run", &args, 0, &[]);
}

/// Every file of a folder with its contents, to show that a refused command changed nothing.
fn snapshot(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file())
        .map(|p| (p.file_name().unwrap().to_string_lossy().into_owned(), std::fs::read(&p).unwrap()))
        .collect();
    files.sort();
    files
}

#[test]
fn broken_scene_files_are_refused_with_the_place_and_the_field() {
    let dir = scratch("scenes");
    let shear = std::fs::read_to_string(case("shear_wave")).unwrap();
    let cylinder = std::fs::read_to_string(case("cylinder")).unwrap();
    let couette = std::fs::read_to_string(case("couette")).unwrap();
    let oscillating = std::fs::read_to_string(case("oscillating")).unwrap();
    let viv = std::fs::read_to_string(case("viv")).unwrap();
    let rows: Vec<(&str, String, Vec<&str>)> = vec![
        ("syntax", "Scene(name: \"x\", spacing: 0.02,, )".into(), vec!["syntax.ron:1:"]),
        ("empty", String::new(), vec!["empty.ron:"]),
        (
            "unknown field",
            shear.replace("viscosity: 0.01,", "viscosity: 0.01, viscosityy: 1.0,"),
            vec!["viscosityy"],
        ),
        ("missing field", shear.replace("spacing: 0.02,", ""), vec!["spacing"]),
        ("nan spacing", shear.replace("spacing: 0.02,", "spacing: NaN,"), vec!["spacing", "finite"]),
        ("inf viscosity", shear.replace("viscosity: 0.01,", "viscosity: inf,"), vec!["viscosity", "finite"]),
        ("nan velocity", cylinder.replace("velocity: 3.0,", "velocity: NaN,"), vec!["setup.velocity"]),
        (
            "nan perturbation",
            cylinder.replace("perturbation: Some(()),", "perturbation: Some((duration: NaN)),"),
            vec!["setup.perturbation.duration"],
        ),
        (
            "nan analysis start",
            cylinder.replace("perturbation: Some(()),", "analysis_start: Some(NaN),"),
            vec!["setup.analysis_start"],
        ),
        ("still plate", couette.replace("wall_speed: 0.05,", "wall_speed: 0.0,"), vec!["setup.wall_speed"]),
        (
            "negative fixed lift",
            oscillating.replace("shedding_lift: Some(0.371)", "shedding_lift: Some(-0.3)"),
            vec!["setup.bodies[0].motion.shedding_lift", "positive"],
        ),
        (
            "light body",
            viv.replace("mass_ratio: 10.0", "mass_ratio: 0.5"),
            vec!["setup.bodies[0].motion.mass_ratio", "exceed 1"],
        ),
        ("name ..", shear.replace("\"shear_wave\"", "\"../x\""), vec!["name", "folder"]),
        ("name absolute", shear.replace("\"shear_wave\"", "\"/abs\""), vec!["name", "folder"]),
        ("not a scene", "[1, 2, 3]".into(), vec!["not a scene.ron:"]),
    ];
    for (label, text, needles) in rows {
        let path = dir.join(format!("{label}.ron"));
        std::fs::write(&path, text).unwrap();
        expect(label, &["check", &path.display().to_string()], 1, &needles);
    }
    std::fs::write(dir.join("binary.ron"), [0xff, 0xfe, 0x00, 0x81]).unwrap();
    expect("binary", &["check", &dir.join("binary.ron").display().to_string()], 1, &["binary.ron"]);
    expect(
        "missing",
        &["check", &dir.join("nope.ron").display().to_string()],
        1,
        &["cannot read scene", "nope.ron"],
    );
    // A name leading out of results/ is refused before anything is written.
    let name = dir.join("name ...ron");
    std::fs::write(&name, shear.replace("\"shear_wave\"", "\"../escaped\"")).unwrap();
    let out =
        driver().current_dir(&dir).args(["run", &name.display().to_string(), "--quiet"]).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(!dir.join("escaped").exists() && !dir.join("results").exists(), "a run wrote outside results/");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn nonsense_overrides_and_options_are_refused_with_the_field() {
    let shear = case("shear_wave");
    let cylinder = case("cylinder");
    let rows: &[(&str, &[&str], &[&str])] = &[
        ("end nan", &["time.end=NaN"], &["time.end"]),
        ("end huge", &["time.end=1e308"], &["time.end", "steps"]),
        ("dt tiny", &["time.dt=1e-300"], &["time.dt", "steps"]),
        ("courant nan", &["time.max_courant=NaN"], &["time.max_courant"]),
        ("diffusion nan", &["time.max_diffusion_number=NaN"], &["time.max_diffusion_number"]),
        ("courant zero", &["time.max_courant=0"], &["time.max_courant"]),
        ("no pressure solve", &["pressure.solver.max_iterations=0"], &["pressure.solver.max_iterations"]),
        ("tolerance", &["pressure.solver.tolerance=-1"], &["pressure.solver.tolerance"]),
        ("huge kernel", &["kernel.laplacian=1e6"], &["kernel.laplacian"]),
        ("tiny kernel", &["kernel.gradient=0.5"], &["kernel.gradient"]),
        ("negative skin", &["numerics.skin=-1"], &["numerics.skin"]),
        ("huge box", &["setup.cells=100000"], &["setup.cells", "MB", "--max-memory"]),
        ("no field", &["time.nope=1"], &["no field `nope`"]),
        ("no =", &["time.end"], &["expected path.to.field=value"]),
        ("wrong type", &["spacing=\"abc\""], &["--set spacing"]),
        ("not a structure", &["spacing.x=1"], &["spacing"]),
        (
            "reference step zero",
            &["pressure.source=Mixed(relaxation: 0.05, reference_dt: Some(0.0))"],
            &["pressure.source.reference_dt", "positive"],
        ),
        (
            "reference step too short",
            &["pressure.source=Density(relaxation: 0.5, reference_dt: Some(1e-6))"],
            &["pressure.source.reference_dt", "above 1"],
        ),
    ];
    for (label, sets, needles) in rows {
        let mut args = vec!["check", shear.as_str()];
        for s in *sets {
            args.extend(["--set", s]);
        }
        expect(label, &args, 1, needles);
    }
    let cylinder_rows: &[(&str, &[&str], &[&str])] = &[
        ("resolution huge", &["--resolution", "100000"], &["spacing", "MB"]),
        ("spacing tiny", &["--set", "spacing=1e-3"], &["spacing", "MB"]),
        ("velocity nan", &["--set", "setup.velocity=NaN"], &["setup.velocity"]),
        ("analysis start", &["--set", "setup.analysis_start=-1"], &["setup.analysis_start"]),
        (
            "reynolds and viscosity",
            &["--reynolds", "100", "--set", "viscosity=0.5"],
            &["--reynolds", "viscosity"],
        ),
        (
            "resolution and spacing",
            &["--resolution", "20", "--set", "spacing=0.1"],
            &["--resolution", "spacing"],
        ),
        ("reynolds nan", &["--reynolds", "nan"], &["--reynolds"]),
        ("memory limit", &["--max-memory", "5"], &["spacing", "5 MB"]),
        ("memory nan", &["--max-memory", "nan"], &["--max-memory"]),
        (
            "settling tolerance",
            &["--set", "setup.stop_when_converged={\"tolerance\":0}"],
            &["setup.stop_when_converged.tolerance"],
        ),
        (
            "settling cycles",
            &["--until-converged", "--set", "setup.stop_when_converged.min_cycles=1"],
            &["setup.stop_when_converged.min_cycles"],
        ),
    ];
    for (label, extra, needles) in cylinder_rows {
        let mut args = vec!["check", cylinder.as_str()];
        args.extend(*extra);
        expect(label, &args, 1, needles);
    }
    expect("until converged", &["check", &shear, "--until-converged"], 1, &["--until-converged", "cylinder"]);
    // clap's own refusals exit with 2.
    expect("unknown option", &["check", &shear, "--frobnicate"], 2, &["--frobnicate"]);
    expect("force-scene without resume", &["run", &shear, "--force-scene"], 2, &["--resume"]);
}

#[test]
fn output_folders_are_protected_and_locked() {
    let dir = scratch("folders");
    let shear = case("shear_wave");
    let run = dir.join("run");
    finished_run(&run);
    let r = run.display().to_string();
    let before = snapshot(&run);
    // Reused --out: refused, nothing changes; --force replaces the run.
    let args = ["run", &shear, "--set", "time.end=0.01", "--out", &r, "--quiet"];
    expect("reused out", &args, 1, &["holds another run", "--force"]);
    assert_eq!(snapshot(&run), before, "a refused run changed the folder");
    let mut forced = args.to_vec();
    forced.push("--force");
    expect("forced", &forced, 0, &[]);
    let series = std::fs::read_to_string(run.join("series.csv")).unwrap();
    assert_eq!(series.lines().count(), 1 + 2, "the replaced run's rows remain: {series}");
    // A folder another live process holds (here: this test process) is refused, even with --force.
    std::fs::write(run.join("run.lock"), format!("{}\n", std::process::id())).unwrap();
    expect("locked", &forced, 1, &["another run", "run.lock"]);
    expect("locked resume", &["run", "--resume", &r, "--quiet"], 1, &["another run"]);
    // A lock of a process that no longer runs (a SIGKILLed run) is taken over.
    std::fs::write(run.join("run.lock"), "4294967\n").unwrap();
    expect("stale lock", &forced, 0, &[]);
    assert!(!run.join("run.lock").exists(), "the lock outlived its run");
    // --out naming a file.
    let file = dir.join("file");
    std::fs::write(&file, "x").unwrap();
    let f = file.display().to_string();
    expect("out is a file", &["run", &shear, "--set", "time.end=0.01", "--out", &f, "--quiet"], 1, &["file"]);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Two runs into one folder at once: the second is refused, the first ends ok with its own rows only.
#[test]
fn a_concurrent_run_into_the_same_folder_is_refused() {
    let dir = scratch("concurrent");
    let out = dir.join("run");
    let o = out.display().to_string();
    let shear = case("shear_wave");
    let args = ["run", &shear, "--set", "time.end=1.0", "--out", &o, "--quiet"];
    let first = driver().args(args).stdout(std::process::Stdio::null()).spawn().unwrap();
    let started = std::time::Instant::now();
    while !out.join("scene.ron").exists() {
        assert!(started.elapsed().as_secs() < 30, "the first run did not start");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let mut forced = args.to_vec();
    forced.push("--force");
    let second = driver().args(&forced).output().unwrap();
    let first = first.wait_with_output().unwrap();
    assert!(first.status.success());
    let err = String::from_utf8_lossy(&second.stderr);
    assert_eq!(second.status.code(), Some(1), "{err}");
    assert!(err.contains("another run") && !err.contains("panicked"), "{err}");
    let series = std::fs::read_to_string(out.join("series.csv")).unwrap();
    let steps: Vec<u64> =
        series.lines().skip(1).map(|l| l.split(',').next().unwrap().parse().unwrap()).collect();
    assert_eq!(steps, (1..=200).collect::<Vec<_>>(), "interleaved or missing rows");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn damaged_or_edited_run_folders_refuse_the_resume_and_stay_as_they_were() {
    let dir = scratch("resume");
    let base = dir.join("base");
    finished_run(&base);
    let copy = |name: &str| {
        let to = dir.join(name);
        std::fs::create_dir_all(&to).unwrap();
        for (file, bytes) in snapshot(&base) {
            std::fs::write(to.join(file), bytes).unwrap();
        }
        to
    };
    let edit = |d: &Path, file: &str, f: &dyn Fn(String) -> String| {
        let path = d.join(file);
        std::fs::write(&path, f(std::fs::read_to_string(&path).unwrap())).unwrap();
    };
    let checkpoint_edit = |d: &Path, f: &dyn Fn(&mut serde_json::Value)| {
        edit(d, "checkpoint.json", &|t| {
            let mut v: serde_json::Value = serde_json::from_str(&t).unwrap();
            f(&mut v);
            v.to_string()
        })
    };
    type Prepare<'a> = Box<dyn Fn(&Path) + 'a>;
    let rows: Vec<(&str, Vec<&str>, Prepare, Vec<&str>)> = vec![
        ("end nan", vec!["--end", "nan"], Box::new(|_| {}), vec!["time.end", "finite"]),
        ("end negative", vec!["--end=-1"], Box::new(|_| {}), vec!["time.end"]),
        (
            "series missing",
            vec![],
            Box::new(|d| std::fs::remove_file(d.join("series.csv")).unwrap()),
            vec!["series.csv"],
        ),
        (
            "edited viscosity",
            vec![],
            Box::new(|d| edit(d, "scene.ron", &|t| t.replace("viscosity: 0.01", "viscosity: 0.02"))),
            vec!["viscosity", "--force-scene"],
        ),
        (
            "edited spacing",
            vec![],
            Box::new(|d| edit(d, "scene.ron", &|t| t.replace("spacing: 0.02", "spacing: 0.025"))),
            vec!["spacing"],
        ),
        (
            // A checkpoint of the starting version (no fingerprint) of another particle count: the resume
            // panicked in Simulation::restore.
            "particle count",
            vec![],
            Box::new(|d| {
                checkpoint_edit(d, &|v| {
                    v.as_object_mut().unwrap().remove("fingerprint");
                });
                edit(d, "scene.ron", &|t| {
                    t.replace("cells: 50", "cells: 40").replace("spacing: 0.02", "spacing: 0.025")
                });
            }),
            vec!["checkpoint.json holds 2500 particles", "builds 1600"],
        ),
        (
            "step huge",
            vec![],
            Box::new(|d| checkpoint_edit(d, &|v| v["step"] = 1_000_000_000_000_000u64.into())),
            vec!["step"],
        ),
        ("time huge", vec![], Box::new(|d| checkpoint_edit(d, &|v| v["time"] = 1e308.into())), vec!["time"]),
        (
            "short field",
            vec![],
            Box::new(|d| {
                checkpoint_edit(d, &|v| {
                    v["particles"]["velocity"].as_array_mut().unwrap().pop();
                })
            }),
            vec!["particles.velocity"],
        ),
        (
            // A kept multigrid hierarchy whose aggregate names a row its coarse level does not have: it
            // would index out of bounds in the first cycle.
            "damaged hierarchy",
            vec![],
            Box::new(|d| {
                checkpoint_edit(d, &|v| {
                    v["preconditioner"] = serde_json::json!({"age": 0, "rows": 3, "singular": false, "levels": [
                        {"aggregate": [0, 0, 7], "indptr": [0, 1], "indices": [0], "data": [1.0], "diagonal": [0]}
                    ]});
                })
            }),
            vec!["multigrid hierarchy", "level 1", "aggregate"],
        ),
        (
            "truncated checkpoint",
            vec![],
            Box::new(|d| edit(d, "checkpoint.json", &|t| t[..t.len() / 2].to_string())),
            vec!["checkpoint.json is damaged"],
        ),
        (
            "no checkpoint",
            vec![],
            Box::new(|d| std::fs::remove_file(d.join("checkpoint.json")).unwrap()),
            vec!["checkpoint.json"],
        ),
        (
            "no scene",
            vec![],
            Box::new(|d| std::fs::remove_file(d.join("scene.ron")).unwrap()),
            vec!["scene.ron"],
        ),
    ];
    for (label, extra, prepare, needles) in rows {
        let d = copy(label);
        prepare(&d);
        let before = snapshot(&d);
        let ds = d.display().to_string();
        let mut args = vec!["run", "--quiet", "--resume", &ds];
        args.extend(extra);
        expect(label, &args, 1, &needles);
        assert_eq!(snapshot(&d), before, "{label}: the refused resume changed the folder");
    }
    expect("not a folder", &["run", "--resume", &dir.join("nope").display().to_string()], 1, &["nope"]);
    // A deliberate scene change resumes with --force-scene, and the summary records it.
    let d = copy("forced scene");
    edit(&d, "scene.ron", &|t| t.replace("viscosity: 0.01", "viscosity: 0.02"));
    let ds = d.display().to_string();
    expect("force-scene", &["run", "--quiet", "--resume", &ds, "--force-scene", "--end", "0.03"], 0, &[]);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "ok");
    assert!(
        summary["notes"].to_string().contains("--force-scene")
            && summary["notes"].to_string().contains("viscosity")
    );
    // A checkpoint of the starting version (no fingerprint) still resumes, with a note in the summary.
    let d = copy("old checkpoint");
    checkpoint_edit(&d, &|v| {
        v.as_object_mut().unwrap().remove("fingerprint");
    });
    let ds = d.display().to_string();
    expect("old checkpoint", &["run", "--quiet", "--resume", &ds, "--end", "0.03"], 0, &[]);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("summary.json")).unwrap()).unwrap();
    assert_eq!((summary["status"].as_str(), summary["steps"].as_u64()), (Some("ok"), Some(6)));
    assert!(summary["notes"].to_string().contains("no scene fingerprint"), "{}", summary["notes"]);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A full disk (`series.csv` opened on /dev/full, which fails every write with ENOSPC): the run stops with
/// an error naming the file, the summary says why, and no temporary file is left.
#[test]
fn a_full_disk_stops_the_run_and_the_summary_says_why() {
    if !Path::new("/dev/full").exists() {
        eprintln!("skipped: no /dev/full on this system");
        return;
    }
    let dir = scratch("full");
    let out = dir.join("run");
    std::fs::create_dir_all(&out).unwrap();
    std::os::unix::fs::symlink("/dev/full", out.join("series.csv")).unwrap();
    let o = out.display().to_string();
    let args = ["run", &case("shear_wave"), "--set", "time.end=0.02", "--out", &o, "--quiet"];
    expect("full disk", &args, 1, &["series.csv", "No space left"]);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let status = summary["status"].as_str().unwrap();
    assert!(status.starts_with("error:") && status.contains("series.csv"), "{status}");
    let temporary: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".tmp") || n == "run.lock")
        .collect();
    assert!(temporary.is_empty(), "left behind: {temporary:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn study_cases_stay_inside_the_study_folder_and_a_changed_scene_is_not_skipped() {
    use mps_driver::study::{Study, StudyCase, StudyKind};
    let dir = scratch("study");
    let study_dir = dir.join("study");
    std::fs::create_dir_all(&study_dir).unwrap();
    let file = study_dir.join("study.ron");
    let case_with = |d: &str, end: &str| StudyCase {
        label: d.into(),
        dir: d.into(),
        args: [case("shear_wave"), "--set".into(), format!("time.end={end}")].to_vec(),
    };
    let save = |cases| Study { kind: StudyKind::Convergence { quick: true }, cases }.save(&file).unwrap();
    save(vec![case_with("../escaped", "0.02"), case_with("/abs", "0.02"), case_with("ok", "0.02")]);
    let f = file.display().to_string();
    expect("dir ..", &["study", &f, "--index", "0", "--progress", "none"], 1, &["dir = \"../escaped\""]);
    expect("dir absolute", &["study", &f, "--index", "1", "--progress", "none"], 1, &["dir = \"/abs\""]);
    assert!(!dir.join("escaped").exists());
    expect("case", &["study", &f, "--index", "2", "--progress", "none"], 0, &[]);
    // The study file changed the case's scene: the finished run is not skipped as done, nor replaced.
    save(vec![case_with("x", "0.02"), case_with("y", "0.02"), case_with("ok", "0.03")]);
    let before = snapshot(&study_dir.join("ok"));
    expect("changed", &["study", &f, "--index", "2", "--progress", "none"], 1, &["another scene", "--force"]);
    assert_eq!(snapshot(&study_dir.join("ok")), before);
    expect("changed forced", &["study", &f, "--index", "2", "--force", "--progress", "none"], 0, &[]);
    let _ = std::fs::remove_dir_all(&dir);
}

/// The conveniences for scripts and shells: `--version` names the commit, `run --json` puts the summary
/// and nothing else on stdout, completions for each shell, and `scene --print-default` prints a scene that
/// `check` accepts; their wrong arguments are refused with the valid ones.
#[test]
fn version_json_summary_completions_and_printed_scenes() {
    let version = driver().arg("--version").output().unwrap();
    let text = String::from_utf8_lossy(&version.stdout);
    assert!(text.starts_with(&format!("mps-driver {} (commit ", env!("CARGO_PKG_VERSION"))), "{text}");
    assert!(!text.contains("(commit )"), "{text}");

    let dir = scratch("json");
    let d = dir.join("run").display().to_string();
    let args =
        ["run", &case("shear_wave"), "--set", "time.end=0.02", "--out", &d, "--progress", "lines", "--json"];
    let out = expect("run --json", &args, 0, &["status ok"]);
    let stdout = String::from_utf8(out.stdout).unwrap();
    let file = std::fs::read_to_string(dir.join("run/summary.json")).unwrap();
    assert_eq!(stdout.trim_end(), file.trim_end(), "stdout is summary.json and nothing else");
    let summary: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(summary["status"], "ok");

    for shell in ["bash", "zsh", "fish", "elvish", "powershell"] {
        let out = expect(shell, &["completions", shell], 0, &[]);
        let script = String::from_utf8_lossy(&out.stdout);
        assert!(script.contains("mps-driver") && script.contains("print-default"), "{shell}: {script}");
    }
    expect("unknown shell", &["completions", "tcsh"], 2, &["possible values", "bash"]);

    for name in ["cylinder", "hydrostatic", "buoyancy", "poiseuille", "shear_wave", "taylor_green"] {
        let out = expect(name, &["scene", "--print-default", name], 0, &[]);
        let path = dir.join(format!("{name}.ron"));
        std::fs::write(&path, &out.stdout).unwrap();
        let checked = expect(name, &["check", &path.display().to_string()], 0, &[]);
        assert!(String::from_utf8_lossy(&checked.stdout).contains(&format!("scene {name}: OK")));
    }
    expect("unknown case", &["scene", "--print-default", "box"], 2, &["possible values", "taylor_green"]);
    std::fs::remove_dir_all(&dir).ok();
}
