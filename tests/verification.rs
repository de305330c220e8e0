//! Verification of the MPS core against analytic solutions, run through the driver exactly as a user runs
//! a scene: each test loads a scene from `cases/`, runs it into a scratch folder and reads the figures from
//! that folder's `summary.json`.

mod bad_input;
mod fuzz;

use mps_driver::{RunOptions, Scene, run};
use serde_json::Value;
use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("mps-verification-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// Loads `cases/NAME.ron` with overrides, runs it and returns its `summary.json`.
/// The seed paper's wall and pressure scheme, set on `cases/cylinder.ron` (whose default is the scheme
/// without the collision net): the density source relaxed by 0.075, the wall particles at the wall
/// velocity, dummies without pressure, the plain gradient and the collision net with its guard.
const PAPER_SCHEME: [&str; 5] = [
    r#"pressure.source={"Density":{"relaxation":0.075}}"#,
    "setup.body_wall=NoSlip",
    "pressure.dummy_pressure=false",
    "pressure.corrected_gradient=false",
    "collision={}",
];

fn run_case(name: &str, overrides: &[&str], tag: &str) -> Value {
    run_scene_file(&repo().join("cases").join(format!("{name}.ron")), overrides, tag).0
}

/// Loads a scene file with overrides, runs it into a scratch folder and returns its `summary.json` and the
/// folder.
fn run_scene_file(path: &Path, overrides: &[&str], tag: &str) -> (Value, PathBuf) {
    let scene = Scene::load(path)
        .unwrap()
        .with_overrides(&overrides.iter().map(|s| s.to_string()).collect::<Vec<_>>())
        .unwrap();
    let out = scratch(tag);
    run(&scene, &out, &RunOptions::default()).unwrap();
    let text = std::fs::read_to_string(out.join("summary.json")).unwrap();
    (serde_json::from_str(&text).unwrap(), out)
}

fn metric(summary: &Value, key: &str) -> f64 {
    summary["metrics"][key].as_f64().unwrap_or_else(|| panic!("metric {key} missing in {summary}"))
}

#[test]
fn shear_wave_decays_at_the_viscous_rate() {
    // Analytic: KE ~ exp(-8 pi^2 nu t / L^2). The lattice Laplacian's error at k l0 = 2 pi / 50 is
    // (k l0)^2 / 12 ~ 0.13 % for the plain second difference, and the prototype measured -0.7 % at 50 x 50;
    // the issue's bound is 2 %.
    let s = run_case("shear_wave", &[], "shear");
    assert_eq!(s["status"], "ok", "{s}");
    let e = metric(&s, "decay_rate_error");
    assert!(e.abs() < 0.02, "decay-rate error {e}");
    assert_eq!(s["particles"]["fluid"], 2500);
}

#[test]
fn taylor_green_vortex_decays_at_the_viscous_rate_with_the_stabilised_scheme() {
    // Analytic reference (reference-data.md): kinetic energy ~ exp(-16 pi^2 t / Re), fitted over the first
    // e-fold of the amplitude. The issue's target at 50 x 50 is 10 %; the stabilised scheme of
    // cases/taylor_green.ron measured +2.8 % (docs/validation.md). Standard MPS blows up before the e-fold,
    // so surviving the window is part of the test.
    let s = run_case("taylor_green", &[], "taylor-green");
    assert_eq!(s["status"], "ok", "{}", s["status"]);
    assert_eq!(metric(&s, "fit_window_covered"), 1.0);
    let e = metric(&s, "decay_rate_error");
    assert!(e.abs() < 0.10, "decay rate error {e}");
    assert!((metric(&s, "mean_density_ratio") - 1.0).abs() < 0.02);
}

#[test]
fn hydrostatic_bottom_pressure_matches_rho_g_h() {
    // rho g (H + l0/2) at the bottom wall layer, time-averaged over the 2 s after settling. The issue's bound
    // is 5 % (the prototype gave +2-3 %: the free-surface particles at P = 0 sit half a spacing below the
    // nominal surface, and the relaxed source lets the column compress by ~1 %).
    // The same bound with the dummies' extrapolated pressure in the gradient (`pressure.dummy_pressure`),
    // the one wall treatment that adds the hydrostatic term rho g . r itself: measured +1.8 % without it and
    // +1.1 % with it.
    for (overrides, out) in
        [(&[][..], "hydrostatic"), (&["pressure.dummy_pressure=true"][..], "hydrostatic-dummy")]
    {
        let s = run_case("hydrostatic", overrides, out);
        assert_eq!(s["status"], "ok", "{out}: {s}");
        let e = metric(&s, "bottom_pressure_error");
        assert!(e.abs() < 0.05, "{out}: bottom pressure error {e}");
        assert!(metric(&s, "samples") >= 1000.0, "{out}: fewer than 1 s of samples");
    }
}

#[test]
fn poiseuille_with_mirrored_wall_velocity_is_within_two_percent() {
    // Extrapolated (mirrored) wall velocity puts the no-slip plane on the nominal wall surface; the
    // prototype reached about 1 % at 20 particles across, and we measured 1.0 %. 2 % leaves room for the
    // first-order error of the staircase-free flat wall and the pressure noise of sliding rows.
    let s = run_case(
        "poiseuille",
        &[r#"setup.wall_model={"NoSlipMirror":{"beta_max":6.0}}"#],
        "poiseuille-mirror",
    );
    assert_eq!(s["status"], "ok", "{s}");
    let e = metric(&s, "velocity_l2_error");
    assert!(e < 0.02, "L2 error {e}");
    for sample in s["metrics"]["velocity_l2_error_at"].as_array().unwrap() {
        assert!(sample["error"].as_f64().unwrap() < 0.02, "{sample}");
    }
}

#[test]
fn poiseuille_with_zero_wall_velocity_converges_at_first_order() {
    // Zero-velocity wall and dummy particles, wall taken at the wall-particle layer: first order in the
    // wall position. The issue expects under 3 % at 40 particles across; we measure 2.6 % (and 5.0 % at 20
    // across, the factor 1.93 of a first-order error). Half a diffusion time is enough: the metric compares
    // with the transient series, not the steady profile.
    let s = run_case("poiseuille", &["spacing=0.025", "time.dt=0.0025", "time.end=10.0"], "poiseuille-40");
    assert_eq!(s["status"], "ok", "{s}");
    let e = metric(&s, "velocity_l2_error");
    assert!(e < 0.03, "L2 error {e}");
}

#[test]
fn couette_start_up_profile_and_wall_shear_follow_the_series() {
    // Start-up plane Couette flow (cases/couette.ron, 20 particles across, l0 / h = 0.05) against the
    // separation-of-variables series (Schlichting & Gersten, Boundary-Layer Theory; in
    // mps_analysis::couette_velocity and couette_wall_shear). The wall shear is the reaction of the step's
    // pair terms on each plate per unit length, against the nominal channel (no-slip planes on the wall
    // surfaces), relative to the larger plate's exact shear at that time.
    // - NoSlip is first order in the wall position: its no-slip planes sit l0/2 beyond each surface, so the
    //   steady shear is rho nu U / (h + l0), l0/h = 5 % low, and the thinner start-up layer at the moving
    //   plate doubles that at most: bound 2 l0/h (measured 4.5, 9.3 and 6.9 % at t = 2, 4 and 10 s). The
    //   profile, compared with its own planes (width h + l0), within l0/h (measured 2.1-3.2 %).
    // - NoSlipMirror extrapolates the fluid velocity to the surface, exact for a linear profile; it must
    //   do at least as well as the first-order bound l0/h on the shear (measured 1.7 and 2.5 % at 2 and 4 s;
    //   it does not converge below about 3 % at the moving plate, docs/validation.md) and l0/(2h) on the
    //   profile (measured 0.3-0.8 %).
    let l0_over_h = 0.05;
    for (model, shear_bound, profile_bound, tag) in [
        ("NoSlip", 2.0 * l0_over_h, l0_over_h, "couette-noslip"),
        (r#"{"NoSlipMirror":{"beta_max":6.0}}"#, l0_over_h, 0.5 * l0_over_h, "couette-mirror"),
    ] {
        let wall = format!("setup.wall_model={model}");
        let s = run_case("couette", &[&wall, "time.end=4.0", "setup.sample_times=[1.0,2.0]"], tag);
        assert_eq!(s["status"], "ok", "{tag}: {s}");
        let samples = s["metrics"]["wall_shear_at"].as_array().unwrap();
        assert_eq!(samples.len(), 3, "{tag}: the two sample times and the end");
        for sample in samples {
            let e = sample["error"].as_f64().unwrap();
            assert!(e < shear_bound, "{tag}: wall shear error {e} at {sample}");
            // The moving plate is held back, the fixed one dragged forward.
            assert!(sample["top"].as_f64().unwrap() < 0.0 && sample["bottom"].as_f64().unwrap() > 0.0);
        }
        let end = metric(&s, "velocity_l2_error");
        assert!(end < profile_bound, "{tag}: profile error {end}");
        for sample in s["metrics"]["velocity_l2_error_at"].as_array().unwrap() {
            let e = sample["error"].as_f64().unwrap();
            assert!(e < profile_bound, "{tag}: profile error {e} at {sample}");
        }
    }
}

#[test]
fn the_mirrored_wall_shear_of_a_thin_layer_converges_at_second_order_in_its_thickness() {
    // The Poiseuille start-up at a fiftieth of cases/poiseuille.ron's viscosity (nu = 0.002, 20 across):
    // while the core accelerates, each wall carries a layer sqrt(nu t) thick, one, two and four spacings at
    // t = 1.25, 5 and 20 s: the regime of the cylinder's front boundary layer at Re 100 (sqrt(nu D / 4U) =
    // 0.05 D, one spacing at D/dp 20). Against the series (Morris et al. 1997; mps_analysis). The mirror is
    // exact for a linear profile, so its error is the profile's curvature over the kernel: second order in
    // l0 / sqrt(nu t). Measured (docs/validation.md, "The wall shear of a thin layer"): -10.9 %, -2.3 %,
    // and a viscous part of +0.3 % at four spacings (the total there, +3.1 %, adds the pressure pairs of
    // rows sliding over the wall lattice). Bounds: 1.5 times those magnitudes at one and two spacings, the
    // l0 / (2h) of the profile bounds above at four, and at least the factor 3 of a second-order error per
    // doubling of the thickness (4 for an exact power law) between one and two spacings.
    let s = run_case(
        "poiseuille",
        &[
            "viscosity=0.002",
            "time.dt=0.01",
            "time.end=20.0",
            r#"setup.wall_model={"NoSlipMirror":{"beta_max":6.0}}"#,
            "setup.sample_times=[1.25,5.0]",
        ],
        "poiseuille-thin-layer",
    );
    assert_eq!(s["status"], "ok", "{s}");
    let samples = s["metrics"]["wall_shear_at"].as_array().unwrap();
    assert_eq!(samples.len(), 3, "two sample times and the end");
    let error = |k: usize, part: &str| {
        let w = &samples[k];
        let measured =
            0.5 * (w[format!("bottom{part}")].as_f64().unwrap() + w[format!("top{part}")].as_f64().unwrap());
        measured / w["bottom_exact"].as_f64().unwrap() - 1.0
    };
    let (one, two, four) = (error(0, ""), error(1, ""), error(2, "_viscous"));
    assert!(one.abs() < 0.165, "one spacing: {one}");
    assert!(two.abs() < 0.035, "two spacings: {two}");
    assert!(four.abs() < 0.025, "four spacings, viscous part: {four}");
    assert!(one.abs() > 3.0 * two.abs(), "not second order: {one} at one spacing, {two} at two");
}

#[test]
fn a_tenth_of_the_time_step_keeps_the_channel_profile_with_a_relaxation_time() {
    // The cylinder's pressure scheme (mixed source, dummy pressure, corrective matrix) on the Poiseuille
    // start-up (cases/poiseuille.ron, NoSlip plates, 20 across), to 4 s at its step 0.005 s and at a tenth
    // of it with the relaxation given for 0.005 s (`reference_dt`): the same correction per second. The
    // profile error at 20 across is the NoSlip wall's first-order l0/h (5 %; measured 3.5 % at both steps),
    // and a tenth of the step of a first-order scheme at diffusion number 0.1 moves it by well under 0.5 %
    // (measured 0.02 points). With the per-step fraction at the tenth step the run is noise (31 % at 0.0005 s,
    // docs/validation.md, "A smaller time step").
    let scheme = [
        "pressure.source=Mixed(relaxation: 0.05, reference_dt: Some(0.005))",
        "pressure.dummy_pressure=true",
        "pressure.corrected_gradient=true",
        "time.end=4.0",
    ];
    let mut errors = Vec::new();
    for (dt, tag) in [("time.dt=0.005", "poiseuille-dt"), ("time.dt=0.0005", "poiseuille-dt-tenth")] {
        let overrides: Vec<&str> = scheme.iter().copied().chain([dt]).collect();
        let s = run_case("poiseuille", &overrides, tag);
        assert_eq!(s["status"], "ok", "{tag}: {s}");
        let e = metric(&s, "velocity_l2_error");
        assert!(e < 0.05, "{tag}: L2 error {e}");
        errors.push(e);
    }
    assert!((errors[1] - errors[0]).abs() < 0.005, "profile errors {errors:?} at dt and dt / 10");
}

#[test]
fn the_momentum_budget_of_a_periodic_tunnel_closes_to_rounding() {
    // A small periodic tunnel (4 m x 2 m, D = 0.6 m, l0 = 0.1, Re 20, 1,040 particles) past its warm-up.
    // Every term of the fluid's streamwise momentum budget is measured on the pairs the step applies
    // (the conditioner's force, the exact reaction of the pressure and viscous pair terms on the body and
    // on both side walls, the collisions, the net force of the fluid-fluid pairs), so the conditioner's
    // input minus what the body and walls take, plus the fluid pairs, is the momentum change to
    // rounding: about (particles x steps) eps = 1e3 x 2e2 x 1.1e-16 = 2e-11 of the input, bound 1e-9.
    // The fluid-fluid term is not zero because the minimum-pressure gradient does not conserve momentum
    // (a third of the input or more here): without it the conditioner's input does not equal body + walls,
    // and the test checks that it is really there. Three schemes: the seed paper's, its walls with the
    // dummy pressure and without the collision net (the collision and guard terms then vanish), and the
    // case's default (mirrored wall velocity, dummy pressure, corrective matrix, mixed source, no net).
    let tunnel = r#"setup.tunnel={"Custom":{"length":4.0,"height":2.0,"center":[2.6,1.0]}}"#;
    let target = r#"setup.recirculation.conditioner.target={"Uniform":{"velocity":1.0}}"#;
    let base = [
        tunnel,
        target,
        "setup.diameter=0.6",
        "setup.velocity=1.0",
        "viscosity=0.03",
        "setup.recirculation.conditioner.start=0.5",
        "setup.recirculation.conditioner.end=1.5",
        "time.dt=0.01",
        "time.end=6.0",
        "setup.analysis_start=4.0",
        "output.recording=false",
    ];
    let paper_dummy: Vec<&str> =
        PAPER_SCHEME.iter().copied().chain(["pressure.dummy_pressure=true", "collision=null"]).collect();
    for (extra, tag) in
        [(&PAPER_SCHEME[..], "budget-paper"), (&paper_dummy[..], "budget-dummy"), (&[][..], "budget-mixed")]
    {
        let overrides: Vec<&str> = base.iter().chain(extra).copied().collect();
        let s = run_case("cylinder", &overrides, tag);
        assert_eq!(s["status"], "ok", "{tag}: {s}");
        let b = &s["metrics"]["momentum_budget"];
        let term = |k: &str| b[k].as_f64().unwrap_or_else(|| panic!("{tag}: {k} missing in {b}"));
        let conditioner = metric(&s, "cd_conditioner");
        assert!(conditioner > 1.0, "{tag}: the conditioner drives the flow: {conditioner}");
        let unexplained = term("unexplained");
        assert!(unexplained.abs() < 1e-9, "{tag}: unexplained {unexplained} of the input: {b}");
        assert!(term("cd_fluid_pairs").abs() > 0.1 * conditioner, "{tag}: {b}");
        // The side walls are tracked and reported.
        let side_walls = metric(&s, "cd_side_walls");
        assert!(side_walls.is_finite());
        assert!(metric(&s, "momentum_imbalance").is_finite());
        if tag == "budget-mixed" {
            // Free-slip walls carry no shear, and a flat wall's pressure has no streamwise part: 0.2 % of
            // the input here. The mixed source's divergence taken with the raw wall velocity read the
            // fluid sliding past the wall lattice as compression and drew 4.6 % (docs/validation.md).
            assert!(side_walls.abs() < 0.02 * conditioner, "{tag}: side walls {side_walls} of {conditioner}");
        }
    }
}

#[test]
fn a_blow_up_stops_the_run_and_names_step_and_particles() {
    // A step 20 times the stable one (the scene's Courant check switched off) must end with an error that
    // names the step and the particles, recorded in summary.json, not with NaNs in the outputs.
    let s = run_case(
        "hydrostatic",
        &["time.dt=0.02", "time.max_courant=100.0", "time.end=10.0", "collision=null"],
        "blow-up",
    );
    let status = s["status"].as_str().unwrap();
    assert!(status.starts_with("error:"), "{status}");
    assert!(status.contains("step"), "{status}");
    assert!(status.contains("id "), "{status}");
}

#[test]
fn same_scene_gives_the_same_numbers() {
    let a = run_case("shear_wave", &["time.end=0.5"], "determinism-a");
    let b = run_case("shear_wave", &["time.end=0.5"], "determinism-b");
    assert_eq!(a["metrics"], b["metrics"]);
}

#[test]
fn scene_errors_name_the_place_and_the_field() {
    let err = Scene::from_ron("Scene(name: \"x\", spacing: 0.1,\n  viscosity: oops)", "bad.ron").unwrap_err();
    assert!(err.to_string().starts_with("bad.ron:2:"), "{err}");
    let text = std::fs::read_to_string(repo().join("cases/shear_wave.ron"))
        .unwrap()
        .replace("viscosity:", "viscosty:");
    let err = Scene::from_ron(&text, "typo.ron").unwrap_err().to_string();
    assert!(err.contains("viscosty") && err.contains("viscosity"), "{err}");
    let scene = Scene::load(&repo().join("cases/shear_wave.ron")).unwrap();
    let err = scene.with_overrides(&["setup.celss=10".to_string()]).unwrap_err().to_string();
    assert!(err.contains("celss") && err.contains("cells"), "{err}");
}

#[test]
fn unstable_time_steps_are_refused_before_the_run() {
    let scene = Scene::load(&repo().join("cases/shear_wave.ron")).unwrap();
    let bad = scene.clone().with_overrides(&["time.dt=0.05".to_string()]).unwrap();
    let err = mps_driver::run::prepare(&bad).err().expect("refused").to_string();
    assert!(err.contains("time.dt") && err.contains("diffusion number"), "{err}");
    let bad = scene.with_overrides(&["viscosity=-1".to_string()]).unwrap();
    let err = mps_driver::run::prepare(&bad).err().expect("refused").to_string();
    assert!(err.contains("viscosity"), "{err}");
}

#[test]
fn impossible_or_unstable_settings_are_refused_with_the_field_and_the_limit() {
    // Each bad setting must be refused before the run starts, with a message that names the field (or the
    // body) and says what would be acceptable.
    let scene = Scene::load(&repo().join("tests/scenes/small_tunnel.ron")).unwrap();
    let cases: [(&str, &[&str]); 11] = [
        ("spacing=0", &["spacing = 0", "positive"]),
        ("density=-1", &["density = -1", "positive"]),
        ("viscosity=0", &["viscosity = 0", "positive"]),
        ("time.dt=0", &["time.dt = 0", "positive"]),
        // Body and walls: the cylinder (D = 1) pushed into the bottom wall, then out of the 8 m period.
        ("setup.tunnel.center=(3.5, 0.3)", &["body 4", "wall 0", "clearance", "move the body away"]),
        ("setup.tunnel.center=(9.0, 1.5)", &["body 4", "inside the domain"]),
        // Conditioner region beyond the outlet, and over the body.
        (
            "setup.recirculation.conditioner.end=9.0",
            &["conditioner.end = 9", "outside the domain's x extent"],
        ),
        (
            "setup.recirculation.conditioner=(start: 2.5, end: 4.0, intensity: 10.0)",
            &["conditioner", "overlaps the cylinder", "move it upstream"],
        ),
        // The periodic length must hold a whole number of particles.
        ("setup.tunnel.length=8.05", &["8.05", "not an integer multiple of the spacing 0.1", "8 m or 8.1 m"]),
        // Courant 5 m/s x 0.05 s / 0.1 m = 2.5 against 0.5; diffusion 3 x 0.004 / 0.01 = 1.2 against 0.25.
        ("time.dt=0.05", &["time.dt", "Courant number 2.500", "limit 0.5", "use dt <= 1.000e-2 s"]),
        ("viscosity=3", &["time.dt", "diffusion number nu dt / l0^2 = 1.200", "limit 0.25"]),
    ];
    for (assignment, expected) in cases {
        let err = match scene.clone().with_overrides(&[assignment.to_string()]) {
            Ok(bad) => {
                mps_driver::run::prepare(&bad).err().unwrap_or_else(|| panic!("{assignment} accepted"))
            }
            Err(e) => e,
        }
        .to_string();
        for part in expected {
            assert!(err.contains(part), "{assignment}: {part:?} missing in {err:?}");
        }
    }
}

#[test]
fn a_time_step_beyond_the_courant_limit_is_refused_or_adapted() {
    // dt = 0.02 s at D/dp = 10 is Courant 1.0 at the 5 m/s velocity scale (limit 0.5): refused as it is;
    // with adaptive stepping the run completes and every step stays near the 0.2 target (the step is
    // chosen on the speed before it, checked here on the speed after it).
    let scene = repo().join("tests/scenes/small_tunnel.ron");
    let fixed = Scene::load(&scene).unwrap().with_overrides(&["time.dt=0.02".to_string()]).unwrap();
    let err = mps_driver::run::prepare(&fixed).err().expect("refused").to_string();
    assert!(err.contains("Courant number 1.000"), "{err}");
    let (summary, out) =
        run_scene_file(&scene, &["time.dt=0.02", "time.adaptive=Some(())", "time.end=1.0"], "adaptive");
    assert_eq!(summary["status"], "ok");
    assert!((summary["simulated_time"].as_f64().unwrap() - 1.0).abs() < 1e-12);
    let series = std::fs::read_to_string(out.join("series.csv")).unwrap();
    let mut previous = 0.0;
    for line in series.lines().skip(1) {
        let f: Vec<f64> = line.split(',').map(|v| v.parse().unwrap()).collect();
        let (time, max_speed) = (f[1], f[6]);
        let courant = max_speed * (time - previous) / 0.1;
        assert!(courant < 0.25, "Courant {courant} at t = {time}");
        previous = time;
    }
    assert!(metric(&summary, "time_step_smallest") < 0.01, "the step never adapted");
}

#[test]
fn both_ends_of_the_reynolds_range_hold_the_invariants() {
    // Re = 50 (nu = 0.06, viscosity-limited) and Re = 100,000 (nu = 3e-5, nearly inviscid) in the small
    // tunnel for 4 s (the warm-up and about three flow-throughs): no blow-up, no particle lost or inside
    // the body, the mean number density within 6 % of n0 (a disordered arrangement raises it, the weight
    // being convex: 3.7 % and 4.3 % were measured after 8 s), and the kinetic energy bounded by twice
    // that of the uniform stream at U = 3 m/s.
    for re in ["50", "100000"] {
        let scene = repo().join("tests/scenes/small_tunnel.ron");
        let mut s = Scene::load(&scene).unwrap().with_overrides(&["time.end=4.0".to_string()]).unwrap();
        s.viscosity = 3.0 / re.parse::<f64>().unwrap();
        let out = scratch(&format!("extreme-re{re}"));
        let summary = run(&s, &out, &RunOptions::default()).unwrap();
        assert_eq!(summary.status, mps_driver::Status::Ok, "Re {re}");
        let m = serde_json::to_value(&summary.metrics).unwrap();
        let fluid = summary.particles.fluid as u64;
        assert_eq!(m["fluid_particles_final"].as_u64(), Some(fluid), "Re {re}: particles lost");
        assert_eq!(m["fluid_inside_body"].as_u64(), Some(0), "Re {re}");
        let density = m["mean_density_ratio"].as_f64().unwrap();
        assert!((density - 1.0).abs() < 0.06, "Re {re}: mean density ratio {density}");
        let uniform = 0.5 * 1000.0 * 0.01 * fluid as f64 * 9.0;
        let series = std::fs::read_to_string(out.join("series.csv")).unwrap();
        let peak = series
            .lines()
            .skip(1)
            .map(|l| l.split(',').nth(2).unwrap().parse::<f64>().unwrap())
            .fold(0.0, f64::max);
        assert!(peak < 2.0 * uniform, "Re {re}: kinetic energy {peak} against {uniform}");
        // The wall-penetration guard's count in summary.json is the sum of its per-step column.
        let pushes: u64 =
            series.lines().skip(1).map(|l| l.split(',').nth(8).unwrap().parse::<u64>().unwrap()).sum();
        assert_eq!(summary.wall_pushes, Some(pushes), "Re {re}");
    }
}

#[test]
fn dummy_pressure_keeps_fluid_out_of_the_body_without_the_collision_net() {
    // The paper cylinder at Re 100, D/dp 10, with the collision net off (docs/validation.md, stability
    // section). With the paper's wall the dummies carry no pressure, a fluid particle is driven into the body
    // and the run blows up at step 772 (t = 3.09 s); with their extrapolated pressure in the gradient the
    // same run held every invariant to 25 s. 5 s covers the failure point and the end of the warm-up.
    let common: Vec<&str> = PAPER_SCHEME
        .iter()
        .copied()
        .chain(["collision=None", "time.end=5.0", "output.recording=false"])
        .collect();
    let paper = run_case("cylinder", &common, "no-net-paper-wall");
    let status = paper["status"].as_str().unwrap();
    assert!(status.starts_with("error:") && status.contains("step"), "the paper's wall survived: {status}");
    let s = run_case("cylinder", &[&common[..], &["pressure.dummy_pressure=true"]].concat(), "no-net-dummy");
    assert_eq!(s["status"], "ok", "{}", s["status"]);
    assert_eq!(metric(&s, "fluid_inside_body"), 0.0);
    assert_eq!(s["metrics"]["fluid_particles_final"], s["particles"]["fluid"]);
    assert!((metric(&s, "mean_density_ratio") - 1.0).abs() < 0.06);
}

#[test]
fn recirculation_tunnel_keeps_every_particle_and_records_forces() {
    // 2000 steps at U = 3 m/s through an 8 m period: every particle is re-injected at the inlet several
    // times. Nothing may be lost, nothing may enter the body, and forces.csv has one row a step.
    let (s, out) = run_scene_file(&repo().join("tests/scenes/small_tunnel.ron"), &[], "tunnel");
    assert_eq!(s["status"], "ok", "{s}");
    assert_eq!(s["steps"], 2000);
    assert_eq!(s["metrics"]["fluid_particles_final"], s["particles"]["fluid"]);
    assert_eq!(s["metrics"]["fluid_inside_body"], 0);
    let forces = std::fs::read_to_string(out.join("forces.csv")).unwrap();
    assert_eq!(forces.lines().count(), 2001);
    // A bluff body at Re = 100 with blockage 1/3: drag well above the unconfined 1.33 is expected, and
    // certainly positive and finite; a sign or factor error in the force evaluation would break this.
    let cd = metric(&s, "cd_mean");
    assert!(cd > 1.0 && cd < 3.0, "Cd {cd}");
    let density = metric(&s, "mean_density_ratio");
    assert!((density - 1.0).abs() < 0.05, "mean number density ratio {density}");
}

/// Every figure of a cylinder summary reads back through the typed contract the tools use, also for a
/// run whose analysis window lies in the warm-up. There the recirculation's input is the warm-up's
/// uniform acceleration, and from rest nearly all of it goes into accelerating the fluid: the budget's
/// momentum rate is most of the input (measured 96 % over the first 0.1 s, the rest the body's drag and
/// the non-conservative fluid pairs) and nothing is unexplained (the cap at U does not act yet).
#[test]
fn a_cylinder_summary_of_the_warm_up_reads_back_as_cylinder_metrics() {
    let (s, out) = run_scene_file(
        &repo().join("tests/scenes/small_tunnel.ron"),
        &["time.end=0.1", "setup.analysis_start=0.0"],
        "warm-up-summary",
    );
    assert_eq!(s["status"], "ok", "{s}");
    let b = &s["metrics"]["momentum_budget"];
    let term = |k: &str| b[k].as_f64().unwrap_or_else(|| panic!("{k} missing in {b}"));
    let input = metric(&s, "cd_conditioner");
    assert!(term("cd_momentum_rate") > 0.9 * input, "the warm-up accelerates the fluid: {b}");
    assert!(term("unexplained").abs() < 1e-9, "{b}");
    let summary = mps_driver::Summary::read(&out).unwrap();
    let c = summary.metrics.cylinder().expect("the summary reads back as a cylinder's metrics");
    assert_eq!(c.fluid_inside_body, 0);
}

#[test]
fn submerged_cylinder_feels_its_buoyancy() {
    // A cylinder held in still water: rho g pi D^2 / 4 upward, nothing sideways. At D/dp = 10 the
    // lattice-cut circle's area and the interpolated wall pressure are each within a few per cent; we
    // measured +1.5 % at D/dp = 20. The bound 5 % is the issue's "within a few per cent".
    let s = run_case(
        "buoyancy",
        &[
            "spacing=0.1",
            "time.dt=0.002",
            "setup.width=3.0",
            "setup.depth=2.0",
            r#"setup.cylinder={"center":[1.5,1.0],"diameter":1.0}"#,
        ],
        "buoyancy",
    );
    assert_eq!(s["status"], "ok", "{s}");
    let e = metric(&s, "buoyancy_error");
    assert!(e.abs() < 0.05, "buoyancy error {e}");
    let h = metric(&s, "horizontal_force_ratio");
    assert!(h.abs() < 0.02, "horizontal force ratio {h}");
}

#[test]
fn a_ring_body_reports_the_momentum_the_fluid_loses_in_a_square_array() {
    // cases/cylinder_array.ron (a square array of cylinders, c = 0.049, driven by a uniform body force, Re
    // 8.7, D/dp = 10) with the body laid as rings, run to 60 s with the window from 40 s (2.5 settling
    // times; the case file's 80 s and 50 s are for the tables). In the steady state the drag is exactly
    // the body force on the fluid less the fluid's momentum change and the side walls' share, all in the
    // summary's budget (the warm-up's acceleration, held for the whole run, counted as the input).
    // - The budget closes to rounding: (particles x steps) eps = 2e3 x 6e3 x 1.1e-16 = 1e-9, bound 1e-8.
    // - The force the run reports (surface-integral pressure plus the viscous pair reaction) must agree with
    //   the momentum the fluid loses within the 3 % that issue 17 asks of the budget (measured +1.3 %;
    //   the lattice cut of the same circle reads 5.6 % low, docs/validation.md).
    let s = run_case(
        "cylinder_array",
        &[r#"setup.construction={"Rings":{}}"#, "time.end=60.0", "setup.analysis_start=40.0"],
        "array-rings",
    );
    assert_eq!(s["status"], "ok", "{s}");
    let b = &s["metrics"]["momentum_budget"];
    let term = |k: &str| b[k].as_f64().unwrap_or_else(|| panic!("{k} missing in {b}"));
    assert!(term("unexplained").abs() < 1e-8, "unexplained {b}");
    let input = metric(&s, "cd_conditioner");
    let drag = input - term("cd_momentum_rate") - metric(&s, "cd_side_walls");
    assert!((drag / input - 1.0).abs() < 0.02, "the flow has settled: drag {drag} of the input {input}");
    let reported = metric(&s, "cd_mean");
    assert!((reported / drag - 1.0).abs() < 0.03, "reported {reported} against the momentum {drag}");
    assert_eq!(metric(&s, "cd_collision"), 0.0);
}

#[test]
fn ctrl_c_finishes_the_step_and_keeps_every_output() {
    // The binary under SIGINT: it must stop after the current step, flush series.csv and write
    // summary.json with status "interrupted", and exit with 130.
    let out = scratch("interrupt");
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_mps-driver"))
        .args(["run", "--quiet", "--out"])
        .arg(&out)
        .arg(repo().join("cases/poiseuille.ron"))
        .args(["--set", "time.end=100000"])
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let series = out.join("series.csv");
    let started = std::time::Instant::now();
    while std::fs::read_to_string(&series).map(|s| s.lines().count()).unwrap_or(0) < 2 {
        assert!(started.elapsed().as_secs() < 60, "the run did not start");
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    let status = std::process::Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
    assert!(status.success());
    let exit = child.wait().unwrap();
    assert_eq!(exit.code(), Some(130));
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "interrupted");
    let rows = std::fs::read_to_string(&series).unwrap().lines().count() as u64;
    assert_eq!(rows, summary["steps"].as_u64().unwrap() + 1, "series.csv lost rows");
}

#[test]
fn thread_count_does_not_change_the_numbers() {
    // Reductions are chunked in a fixed order (mps_core::deterministic_sum) and the solver's vector kernels
    // are serial, so one and two worker threads must give the same figures to the last bit.
    let scene = Scene::load(&repo().join("tests/scenes/small_tunnel.ron"))
        .unwrap()
        .with_overrides(&["time.end=1.0".to_string()])
        .unwrap();
    let mut results = Vec::new();
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        let out = scratch(&format!("threads-{threads}"));
        pool.install(|| run(&scene, &out, &RunOptions::default())).unwrap();
        results.push(std::fs::read_to_string(out.join("forces.csv")).unwrap());
    }
    assert_eq!(results[0], results[1], "forces.csv differs between 1 and 2 threads");
}

#[test]
fn a_killed_run_resumes_to_identical_results() {
    // SIGKILL after the first checkpoint, `run --resume`, and the outputs must equal those of a run that was
    // never interrupted, bit for bit (the state, the observer history and the solver counters are all in
    // the checkpoint; JSON numbers round-trip exactly). 300 steps with a checkpoint every 75: the kill
    // comes at the first checkpoint, the resumed run crosses three more and its recording continues from the
    // checkpoint's step, as the 600-step version of this test did at twice the CPU (31 s of 2 loaded cores).
    let scene = repo().join("tests/scenes/small_tunnel.ron");
    let args = [
        "--set",
        "time.end=1.2",
        "--set",
        "output.checkpoint_every=75",
        "--set",
        "output.recording_frames_every=25",
        "--quiet",
    ];
    let driver = env!("CARGO_BIN_EXE_mps-driver");
    let whole = scratch("resume-whole");
    let status = std::process::Command::new(driver)
        .arg("run")
        .arg(&scene)
        .arg("--out")
        .arg(&whole)
        .args(args)
        .status()
        .unwrap();
    assert!(status.success());

    let killed = scratch("resume-killed");
    let child = std::process::Command::new(driver)
        .arg("run")
        .arg(&scene)
        .arg("--out")
        .arg(&killed)
        .args(args)
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    kill_after_checkpoint(child, &killed);
    // The killed run's MCAP recording lacks its summary and footer, but every chunk flushed before the
    // checkpoint (the recording is flushed first) reads back: steps 1..=k in order on /solver and /forces.
    let (solver, forces, frames) = read_recording(&killed.join("recording.mcap"), true);
    let checkpoint: Value =
        serde_json::from_str(&std::fs::read_to_string(killed.join("checkpoint.json")).unwrap()).unwrap();
    let k = checkpoint["step"].as_u64().unwrap();
    assert!(solver.len() as u64 >= k, "{} solver messages before the checkpoint at step {k}", solver.len());
    assert_eq!(solver, (1..=solver.len() as u64).collect::<Vec<_>>());
    assert_eq!(forces, solver.len());
    assert!(frames as u64 > k / 25, "{frames} particle frames up to step {k}");
    let status = std::process::Command::new(driver)
        .args(["run", "--quiet", "--resume"])
        .arg(&killed)
        .stdout(std::process::Stdio::null())
        .status()
        .unwrap();
    assert!(status.success());
    let a = std::fs::read(whole.join("forces.csv")).unwrap();
    let b = std::fs::read(killed.join("forces.csv")).unwrap();
    assert!(a == b, "forces.csv differs after resume");
    let read = |d: &Path, f: &str| -> Value {
        serde_json::from_str(&std::fs::read_to_string(d.join(f)).unwrap()).unwrap()
    };
    // The final checkpoints hold the whole particle state: equal to the last bit (wall time aside).
    let (a, b) = (read(&whole, "checkpoint.json"), read(&killed, "checkpoint.json"));
    assert!(a["particles"] == b["particles"], "particle state differs after resume");
    let read = |d: &Path| read(d, "summary.json");
    let (a, b) = (read(&whole), read(&killed));
    assert_eq!(a["metrics"], b["metrics"]);
    assert_eq!(a["steps"], b["steps"]);
    assert_eq!(a["pressure_iterations_mean"], b["pressure_iterations_mean"]);
    // The uninterrupted run's recording is complete (summary and end magic): every step, frames at 0, 25,
    // ..., 300; the resumed run continued in a second file from the checkpoint's step.
    let (solver, forces, frames) = read_recording(&whole.join("recording.mcap"), false);
    assert_eq!((solver.len(), forces, frames), (300, 300, 13));
    assert!(killed.join(format!("recording-from-{k}.mcap")).exists());
}

/// SIGKILLs `child` as soon as its run folder `dir` holds a checkpoint.
fn kill_after_checkpoint(mut child: std::process::Child, dir: &Path) {
    let started = std::time::Instant::now();
    while !dir.join("checkpoint.json").exists() {
        assert!(started.elapsed().as_secs() < 120, "no checkpoint was written");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.kill().unwrap();
    child.wait().unwrap();
}

/// Reads an MCAP recording: the `step` of every `/solver` message, the number of `/forces` messages and of
/// `/particles` frames. `truncated`: the file may lack its end (read up to the first unreadable record).
fn read_recording(path: &Path, truncated: bool) -> (Vec<u64>, usize, usize) {
    let bytes = std::fs::read(path).unwrap();
    let options = if truncated { mcap::read::Options::IgnoreEndMagic.into() } else { Default::default() };
    let (mut solver, mut forces, mut frames) = (Vec::new(), 0, 0);
    for message in mcap::MessageStream::new_with_options(&bytes, options).unwrap() {
        let message = match message {
            Ok(m) => m,
            Err(e) if truncated => {
                eprintln!("recording ends: {e}");
                break;
            }
            Err(e) => panic!("{}: {e}", path.display()),
        };
        match message.channel.topic.as_str() {
            "/solver" => {
                let v: Value = serde_json::from_slice(&message.data).unwrap();
                solver.push(v["step"].as_f64().unwrap() as u64);
            }
            "/forces" => forces += 1,
            "/particles" => frames += 1,
            other => panic!("unexpected topic {other}"),
        }
    }
    (solver, forces, frames)
}

/// `mps-driver study`: the case index comes from `--index` or SLURM_ARRAY_TASK_ID (as in a Slurm job
/// array), a finished case is not rerun, a killed case continues from its checkpoint to the same numbers
/// as an uninterrupted run, and a bad index names the valid range.
#[test]
fn study_cases_run_by_index_skip_finished_ones_and_resume_killed_ones() {
    use mps_driver::study::{Study, StudyCase, StudyKind};
    let driver = env!("CARGO_BIN_EXE_mps-driver");
    let scene = repo().join("tests/scenes/small_tunnel.ron").display().to_string();
    let dir = scratch("study");
    std::fs::create_dir_all(&dir).unwrap();
    let case = |name: &str| StudyCase {
        label: name.into(),
        dir: name.into(),
        args: [&scene, "--set", "time.end=1.2", "--set", "output.checkpoint_every=100"]
            .map(String::from)
            .to_vec(),
    };
    let file = dir.join("study.ron");
    Study { kind: StudyKind::Convergence { quick: true }, cases: vec![case("whole"), case("killed")] }
        .save(&file)
        .unwrap();
    let study = |index: Option<&str>, env: Option<&str>| {
        let mut c = std::process::Command::new(driver);
        c.arg("study").arg(&file).args(["--progress", "none"]).env_remove("SLURM_ARRAY_TASK_ID");
        if let Some(i) = index {
            c.args(["--index", i]);
        }
        if let Some(e) = env {
            c.env("SLURM_ARRAY_TASK_ID", e);
        }
        c
    };
    // Case 0 through the Slurm variable.
    let out = study(None, Some("0")).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let summary = dir.join("whole/summary.json");
    let before = std::fs::metadata(&summary).unwrap().modified().unwrap();
    let out = study(Some("0"), None).output().unwrap();
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("already finished"));
    assert_eq!(std::fs::metadata(&summary).unwrap().modified().unwrap(), before, "a finished case was rerun");

    // Case 1: killed after its first checkpoint, then started again the same way.
    let child = study(Some("1"), None).stdout(std::process::Stdio::null()).spawn().unwrap();
    let killed = dir.join("killed");
    kill_after_checkpoint(child, &killed);
    let out = study(Some("1"), None).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stderr).contains("continuing from"), "the killed case restarted");
    let a = std::fs::read(dir.join("whole/forces.csv")).unwrap();
    let b = std::fs::read(killed.join("forces.csv")).unwrap();
    assert!(a == b, "forces.csv of the resumed case differs from the uninterrupted one");

    // Errors name the range or the missing variable.
    let out = study(Some("2"), None).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("case index 2 is out of range") && err.contains("(0 to 1)"),
        "{err}"
    );
    let out = study(None, None).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("SLURM_ARRAY_TASK_ID not set"), "{err}");
    let out = study(None, Some("x")).output().unwrap();
    assert!(String::from_utf8_lossy(&out.stderr).contains("SLURM_ARRAY_TASK_ID = \"x\""));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_collapsing_column_spreads_like_martin_and_moyces() {
    // The dam break of cases/dam_break.ron at a / l0 = 10 (200 fluid particles) to T = t sqrt(2 g / a) = 3.1,
    // against the surge front Martin & Moyce (1952) measured for the n^2 = 2 column (in
    // mps_analysis::MARTIN_MOYCE_SURGE). The simulated column is released at once, the experiment's gate took
    // time to clear: the simulated front leads by a delay the comparison fits (measured 0.20, 0.26, 0.28
    // and 0.33 at a / l0 = 10, 20, 40 and 80, docs/validation.md). Delayed by it, the front is a particle
    // position, resolved to l0 / a = 10 % of Z: bound 10 % (measured 3.1 %). The delay must be positive
    // (the release) and under 0.5, 1.5 times the finest run's and short of the 0.8 the fit may reach, so
    // that a stalled or racing front fails.
    let s = run_case("dam_break", &["spacing=0.1", "time.dt=0.002", "time.end=0.7"], "dam-break");
    assert_eq!(s["status"], "ok", "{s}");
    assert_eq!(s["particles"]["fluid"], 200);
    assert_eq!(metric(&s, "fluid_particles_final"), 200.0, "no particle is lost");
    let front = &s["metrics"]["surge_front"];
    assert_eq!(front["points"].as_array().unwrap().len(), 4, "the points before the far wall at Z = 4");
    let delay = front["time_offset"].as_f64().unwrap();
    assert!(delay > 0.0 && delay < 0.5, "delay {delay}");
    let e = front["mean_abs_error_delayed"].as_f64().unwrap();
    assert!(e < 0.1, "delayed front error {e}: {front}");
    assert!(front["mean_error"].as_f64().unwrap() > 0.0, "released at once, the front leads: {front}");
}
