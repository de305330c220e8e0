//! Fuzzing of the scene parser, `--set` and the scene checks with proptest (a bounded number of cases, so
//! it runs in every `cargo test`): no input may panic. Inputs are arbitrary text, the scenes of `cases/`
//! with random edits (deleted and inserted characters, numbers replaced by extreme values), and `--set`
//! assignments of known and unknown fields to extreme or malformed values. Whatever parses goes through
//! the checks, the size estimate and, when it is small, the geometry build.

use mps_driver::Scene;
use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};

const SCENES: [&str; 7] = [
    include_str!("../cases/cylinder.ron"),
    include_str!("../cases/shear_wave.ron"),
    include_str!("../cases/taylor_green.ron"),
    include_str!("../cases/hydrostatic.ron"),
    include_str!("../cases/poiseuille.ron"),
    include_str!("../cases/buoyancy.ron"),
    include_str!("../cases/couette.ron"),
];

/// Values that break parsers and checks.
const VALUES: [&str; 24] = [
    "NaN",
    "inf",
    "-inf",
    "0",
    "-0",
    "-1",
    "1e308",
    "-1e308",
    "1e-300",
    "5e-324",
    "18446744073709551616",
    "-9223372036854775809",
    "\"\"",
    "\"x\"",
    "[]",
    "[1,2,3]",
    "{}",
    "()",
    "Some(())",
    "None",
    "(",
    "Open",
    "Custom(length: 1e308, height: NaN, center: (0.0, 0.0))",
    "true",
];

/// Field paths of `--set`, valid and not.
const PATHS: [&str; 22] = [
    "spacing",
    "viscosity",
    "density",
    "time.dt",
    "time.end",
    "time.max_courant",
    "time.adaptive",
    "kernel.laplacian",
    "pressure.solver.max_iterations",
    "pressure.solver.tolerance",
    "pressure.source",
    "setup.cells",
    "setup.velocity",
    "setup.diameter",
    "setup.tunnel",
    "setup.perturbation",
    "setup.recirculation.warm_up",
    "numerics.skin",
    "output.checkpoint_every",
    "name",
    "",
    "a.b.c.d",
];

fn config(cases: u32) -> Config {
    Config { cases, failure_persistence: None, ..Config::default() }
}

/// The checks a driver command runs on a parsed scene; the build only for small scenes (it allocates).
fn exercise(scene: Scene) {
    if scene.check().is_err() {
        return;
    }
    if let Ok(particles) = mps_driver::estimate::check_size(&scene, Some(64.0))
        && particles < 3.0e4
    {
        let _ = mps_driver::run::prepare(&scene);
    }
}

#[test]
fn arbitrary_text_never_panics_the_scene_parser() {
    let mut runner = TestRunner::new(config(512));
    let text =
        proptest::collection::vec(any::<char>(), 0..300).prop_map(|c| c.into_iter().collect::<String>());
    runner
        .run(&text, |t| {
            if let Ok(scene) = Scene::from_ron(&t, "fuzz.ron") {
                exercise(scene);
            }
            Ok(())
        })
        .unwrap();
}

/// An edit of a scene text: at a relative position, delete some characters, insert a token, or replace the
/// number that starts there with an extreme value.
#[derive(Clone, Debug)]
enum Edit {
    Delete(f64, usize),
    Insert(f64, usize),
    Number(f64, usize),
}

fn apply(text: &str, edit: &Edit) -> String {
    let at = |f: f64| {
        let mut i = ((text.len() as f64) * f) as usize;
        while !text.is_char_boundary(i) {
            i -= 1;
        }
        i
    };
    let tokens = ["(", ")", ",", ":", "Some(", "\"", "[", "]", "-", ".", "e", "0", "//", "/*"];
    match *edit {
        Edit::Delete(f, n) => {
            let i = at(f);
            let mut j = (i + n % 8).min(text.len());
            while !text.is_char_boundary(j) {
                j += 1;
            }
            format!("{}{}", &text[..i], &text[j..])
        }
        Edit::Insert(f, k) => {
            let i = at(f);
            format!("{}{}{}", &text[..i], tokens[k % tokens.len()], &text[i..])
        }
        Edit::Number(f, k) => {
            let i = at(f);
            let Some(start) = text[i..].find(|c: char| c.is_ascii_digit()).map(|s| s + i) else {
                return text.to_string();
            };
            let end = text[start..]
                .find(|c: char| !(c.is_ascii_digit() || c == '.' || c == 'e'))
                .map_or(text.len(), |e| e + start);
            format!("{}{}{}", &text[..start], VALUES[k % 12], &text[end..])
        }
    }
}

#[test]
fn edited_scene_files_never_panic_the_parser_or_the_checks() {
    let edit = prop_oneof![
        (0.0..1.0f64, any::<usize>()).prop_map(|(f, n)| Edit::Delete(f, n)),
        (0.0..1.0f64, any::<usize>()).prop_map(|(f, k)| Edit::Insert(f, k)),
        (0.0..1.0f64, any::<usize>()).prop_map(|(f, k)| Edit::Number(f, k)),
    ];
    let strategy = (0..SCENES.len(), proptest::collection::vec(edit, 1..4));
    TestRunner::new(config(384))
        .run(&strategy, |(k, edits)| {
            let text = edits.iter().fold(SCENES[k].to_string(), |t, e| apply(&t, e));
            if let Ok(scene) = Scene::from_ron(&text, "fuzz.ron") {
                exercise(scene);
            }
            Ok(())
        })
        .unwrap();
}

#[test]
fn set_overrides_never_panic() {
    let assignment = prop_oneof![
        (0..PATHS.len(), 0..VALUES.len()).prop_map(|(p, v)| format!("{}={}", PATHS[p], VALUES[v])),
        proptest::collection::vec(any::<char>(), 0..40).prop_map(|c| c.into_iter().collect::<String>()),
    ];
    let strategy = (0..SCENES.len(), proptest::collection::vec(assignment, 1..4));
    TestRunner::new(config(512))
        .run(&strategy, |(k, sets)| {
            let scene = Scene::from_ron(SCENES[k], "case.ron").expect("the cases parse");
            if let Ok(scene) = scene.with_overrides(&sets) {
                exercise(scene);
            }
            Ok(())
        })
        .unwrap();
}
