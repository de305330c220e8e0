//! `cargo xtask viv`: the vortex-induced-vibration sweep, the VIV analogue of the St-Re diagram. The
//! elastically mounted cylinder of `cases/viv.ron` (one transverse degree of freedom) at each reduced
//! velocity `U* = U / (f_n D)`, one `mps-driver run` each through the sweep's launchers, collected into
//! `viv.csv` and `viv.md` (the amplitude `A/D` and the frequency ratio `f / f_n` against `U*`) and the plot
//! `viv.svg` / `viv.png`.
//!
//! A scene override cannot reach into the body list, so every case is a scene file of its own, written
//! into the study folder from `cases/viv.ron` with the motion of its first body replaced
//! ([`MotionStudy`], shared with `cargo xtask lockin`).
//!
//! Reference points: an optional file (`--reference FILE`, default `docs/data/viv_reference.csv` when it
//! exists) with the header
//! `source,mass_ratio,damping_ratio,reynolds,reduced_velocity,amplitude_over_d,frequency_ratio,how`
//! (`frequency_ratio` may be empty; `how` is `table`, `plot` or `text`: how the number was read from its
//! source). The rows whose mass ratio is within 10 % of the study's and whose damping ratio is within
//! 0.005 of it ([`matches_run`]) are drawn as markers labelled by source and listed in `viv.md` beside the
//! simulated values at the nearest U*; `viv.md` says so plainly when none match. A parse error names the
//! file, line and column.

use anyhow::{Context, Result, anyhow};
use mps_driver::setups::{BodyMotionSpec, MotionDof};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

use crate::runner::{self, RunCase, read_summary};
use crate::{batch, launch, plot, tables};

#[derive(clap::Args)]
pub(crate) struct VivArgs {
    /// CI preset: D/dp = 5, U* = 4 and 6, 2 s simulated (checks the pipeline, too short for figures).
    #[arg(long)]
    quick: bool,
    /// Resolution D/dp (default 10; 5 with --quick).
    #[arg(long)]
    resolution: Option<f64>,
    /// Reduced velocities U* (default 3 4 5 6 7 8 10; 4 6 with --quick).
    #[arg(long, num_args = 1.., value_delimiter = ',')]
    reduced_velocity: Vec<f64>,
    /// Mass ratio m* = m / (rho pi D^2 / 4) (default 10).
    #[arg(long, default_value_t = 10.0)]
    mass_ratio: f64,
    /// Damping ratio zeta (default 0).
    #[arg(long, default_value_t = 0.0)]
    damping_ratio: f64,
    /// Simulated time per case (s). Default 40 (the warm-up 3 s, 15 D/U settling 5 s, then 32 s: about 18
    /// cycles at f / f_n = 1 for U* = 5); 2 with --quick.
    #[arg(long)]
    end: Option<f64>,
    /// Reference points (default docs/data/viv_reference.csv, if it exists).
    #[arg(long)]
    reference: Option<PathBuf>,
    /// The base scene: a tunnel scene whose first body is the one the study mounts (default
    /// cases/viv.ron, the paper tunnel; cases/viv_open.ron is the low-blockage tunnel with the default
    /// wall scheme, Shiels et al.'s mass ratio).
    #[arg(long, value_name = "FILE")]
    scene: Option<PathBuf>,
    /// Extra scene overrides for every case, as for `mps-driver run --set PATH=VALUE` (repeatable).
    #[arg(long = "set", value_name = "PATH=VALUE")]
    set: Vec<String>,
    #[command(flatten)]
    batch: batch::BatchArgs,
    #[command(flatten)]
    slurm: launch::SlurmArgs,
    /// Results folder (default results/viv/dRES).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Nothing runs: redraw the plot (viv.png, viv.svg) from a finished study's table (its viv.csv, or a
    /// copy committed to docs/data), with the reference points of --mass-ratio and --damping-ratio, into
    /// --out (default: the table's folder).
    #[arg(long, value_name = "TABLE")]
    replot: Option<PathBuf>,
}

/// A study of one moving body: every case is the base scene with its first body's motion replaced,
/// written as a scene file of its own into the study folder (a scene override cannot reach into the
/// body list). Shared by `viv` and `lockin`.
pub(crate) struct MotionStudy<'a> {
    base: mps_driver::Scene,
    base_path: PathBuf,
    out: &'a Path,
    resolution: f64,
    end: f64,
    set: &'a [String],
}

impl<'a> MotionStudy<'a> {
    /// The study on the scene `scene` (a path as given, or `default` relative to the workspace), written
    /// into `out`, every case at D/dp `resolution` for `end` seconds with the extra overrides `set`.
    pub(crate) fn new(
        scene: Option<&Path>,
        default: &str,
        out: &'a Path,
        resolution: f64,
        end: f64,
        set: &'a [String],
    ) -> Result<Self> {
        let base_path = scene.map_or_else(|| crate::workspace_root().join(default), Path::to_path_buf);
        let base = mps_driver::Scene::load(&base_path)
            .with_context(|| format!("reading {}", base_path.display()))?;
        Ok(Self { base, base_path, out, resolution, end, set })
    }

    /// The first body's motion in the base scene.
    pub(crate) fn base_motion(&self) -> Result<&BodyMotionSpec> {
        let mps_driver::scene::Setup::Cylinder(c) = &self.base.setup else {
            return Err(anyhow!("{} is not a tunnel scene", self.base_path.display()));
        };
        let body = c.bodies.first().ok_or_else(|| anyhow!("{} has no body", self.base_path.display()))?;
        Ok(&body.motion)
    }

    /// The case `name` (scene `out/NAME.ron`, run folder `out/DIR`) with the first body moving as
    /// `motion`.
    pub(crate) fn case(
        &self,
        name: &str,
        dir: &str,
        label: String,
        motion: BodyMotionSpec,
    ) -> Result<RunCase> {
        let mut scene = self.base.clone();
        let mps_driver::scene::Setup::Cylinder(c) = &mut scene.setup else {
            return Err(anyhow!("{} is not a tunnel scene", self.base_path.display()));
        };
        let body = c.bodies.first_mut().ok_or_else(|| anyhow!("{} has no body", self.base_path.display()))?;
        body.motion = motion;
        scene.name = name.to_string();
        let file = self.out.join(format!("{name}.ron"));
        tables::write(&file, scene.to_ron().as_bytes())?;
        Ok(RunCase {
            label,
            dir: self.out.join(dir),
            args: [
                file.display().to_string(),
                "--resolution".into(),
                self.resolution.to_string(),
                "--set".into(),
                format!("time.end={}", self.end),
            ]
            .into_iter()
            .chain(self.set.iter().flat_map(|s| ["--set".to_string(), s.clone()]))
            .collect(),
        })
    }
}

/// One case: its reduced velocity and run folder.
struct Case {
    reduced_velocity: f64,
    dir: PathBuf,
}

pub(crate) fn label(u: f64) -> String {
    format!("{u}").replace('.', "p")
}

/// `cargo xtask viv`.
pub(crate) fn viv(args: VivArgs) -> Result<()> {
    let mount = Mount { mass_ratio: args.mass_ratio, damping_ratio: args.damping_ratio, reynolds: None };
    if let Some(table) = &args.replot {
        return replot(table, args.out.as_deref(), mount, args.reference.as_deref());
    }
    let resolution = args.resolution.unwrap_or(if args.quick { 5.0 } else { 10.0 });
    let reduced = if !args.reduced_velocity.is_empty() {
        args.reduced_velocity.clone()
    } else if args.quick {
        vec![4.0, 6.0]
    } else {
        vec![3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 10.0]
    };
    let end = args.end.unwrap_or(if args.quick { 2.0 } else { 40.0 });
    let out = runner::results_folder(args.out.as_deref(), &format!("results/viv/d{resolution}"))?;
    let study = MotionStudy::new(args.scene.as_deref(), "cases/viv.ron", &out, resolution, end, &args.set)?;
    let mut cases = Vec::new();
    let mut runs = Vec::new();
    for &u in &reduced {
        let motion = BodyMotionSpec::Elastic {
            mass_ratio: args.mass_ratio,
            reduced_velocity: u,
            damping_ratio: args.damping_ratio,
            dof: MotionDof::Transverse,
        };
        let run = study.case(
            &format!("viv-u{}", label(u)),
            &format!("u{}", label(u)),
            format!("U* {u}"),
            motion,
        )?;
        cases.push(Case { reduced_velocity: u, dir: run.dir.clone() });
        runs.push(run);
    }
    eprintln!(
        "viv: D/dp = {resolution}, m* = {}, zeta = {}, {end} s each",
        args.mass_ratio, args.damping_ratio
    );
    let kind = mps_driver::study::StudyKind::Viv {
        resolution,
        end,
        mass_ratio: args.mass_ratio,
        damping_ratio: args.damping_ratio,
        reduced_velocity: reduced.clone(),
    };
    let reference = args.reference.clone();
    launch::run_study(&out, kind, &runs, &args.batch, &args.slurm, "viv", || {
        collect(&cases, &out, mount, reference.as_deref())
    })
}

/// The study's mass and damping ratios and its Reynolds number (read from the cases once they ran), which
/// select the reference points.
#[derive(Clone, Copy, Debug)]
struct Mount {
    mass_ratio: f64,
    damping_ratio: f64,
    reynolds: Option<f64>,
}

impl Mount {
    /// This mount at the Reynolds number its cases ran at (the first case that reports one; all cases of
    /// a study share it). A table from before the column leaves it unknown, and then Re selects nothing.
    fn at_reynolds_of(self, rows: &[VivRow]) -> Self {
        Self { reynolds: rows.iter().find_map(|r| r.reynolds), ..self }
    }
}

/// `cargo xtask collect` of a VIV study.
pub(crate) fn collect_study(
    dir: &Path,
    reduced_velocity: &[f64],
    mass_ratio: f64,
    damping_ratio: f64,
    cases: &[mps_driver::study::StudyCase],
) -> Result<()> {
    anyhow::ensure!(
        reduced_velocity.len() == cases.len(),
        "{}: {} reduced velocities for {} cases",
        dir.display(),
        reduced_velocity.len(),
        cases.len()
    );
    let cases: Vec<Case> = reduced_velocity
        .iter()
        .zip(cases)
        .map(|(&u, c)| Case { reduced_velocity: u, dir: dir.join(&c.dir) })
        .collect();
    collect(&cases, dir, Mount { mass_ratio, damping_ratio, reynolds: None }, None)
}

/// How a reference number was read from its source.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub(crate) enum How {
    /// From a table.
    Table,
    /// Read off a plot (approximate).
    Plot,
    /// From the text.
    Text,
}

/// A published VIV response point (a row of the reference file).
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
struct VivReference {
    source: String,
    mass_ratio: f64,
    damping_ratio: f64,
    reynolds: f64,
    reduced_velocity: f64,
    amplitude_over_d: f64,
    frequency_ratio: Option<f64>,
    how: How,
}

/// A reference row belongs to the study when its mass ratio is within 10 % of the study's (the response
/// changes slowly with m* at fixed m* zeta, and published runs quote m* to two digits) and its damping
/// ratio within 0.005 (zero damping is usually quoted as 0; 0.005 keeps lightly damped rigs apart from
/// moderately damped ones), and, once the study's Reynolds number is known, its Re within 5 % (the
/// laminar response changes with Re: Re 150 benchmarks are no reference for a run at Re 100).
fn matches_run(r: &VivReference, mount: Mount) -> bool {
    (r.mass_ratio - mount.mass_ratio).abs() <= 0.1 * mount.mass_ratio.abs()
        && (r.damping_ratio - mount.damping_ratio).abs() <= 0.005
        && mount.reynolds.is_none_or(|re| (r.reynolds - re).abs() <= 0.05 * re)
}

/// The rows of a reference CSV file with a header; an error names the file, the line and the column.
pub(crate) fn read_reference_csv<T: serde::de::DeserializeOwned>(path: &Path) -> Result<Vec<T>> {
    let text = std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let mut reader = csv::ReaderBuilder::new().trim(csv::Trim::All).from_reader(text.as_bytes());
    let headers =
        reader.headers().with_context(|| format!("{}: line 1: unreadable header", path.display()))?.clone();
    let mut rows = Vec::new();
    for record in reader.records() {
        let record = record.map_err(|e| anyhow!("{}: {}", path.display(), csv_position(&e, &headers)))?;
        let line = record.position().map_or(0, |p| p.line());
        let row = record
            .deserialize(Some(&headers))
            .map_err(|e| anyhow!("{}: line {line}: {}", path.display(), csv_position(&e, &headers)))?;
        rows.push(row);
    }
    Ok(rows)
}

/// A csv error with the column (1-based, and its name) it names, if any.
fn csv_position(e: &csv::Error, headers: &csv::StringRecord) -> String {
    match e.kind() {
        csv::ErrorKind::Deserialize { err, .. } => match err.field() {
            Some(f) => {
                format!("column {} ({}): {}", f + 1, headers.get(f as usize).unwrap_or("?"), err.kind())
            }
            None => err.to_string(),
        },
        _ => e.to_string(),
    }
}

/// One row of `viv.csv` (and `viv.md`); empty cells are figures a run did not reach.
#[derive(Debug, serde::Serialize, serde::Deserialize)]
struct VivRow {
    #[serde(serialize_with = "tables::fixed::<2, _>")]
    reduced_velocity: f64,
    /// The settled amplitude (`metrics.bodies[0].motion.settled`: the mean cycle amplitude of the
    /// window's late half), the figure the plot draws and the reference is compared with.
    #[serde(default, serialize_with = "tables::fixed_or_empty::<4, _>")]
    amplitude_settled: Option<f64>,
    /// Its trend (later cycles against earlier ones, relative): near zero once the response has settled.
    #[serde(default, serialize_with = "tables::fixed_or_empty::<3, _>")]
    amplitude_trend: Option<f64>,
    #[serde(serialize_with = "tables::fixed_or_empty::<4, _>")]
    amplitude_max: Option<f64>,
    #[serde(serialize_with = "tables::fixed_or_empty::<4, _>")]
    amplitude_rms: Option<f64>,
    #[serde(serialize_with = "tables::fixed_or_empty::<4, _>")]
    frequency_ratio: Option<f64>,
    #[serde(serialize_with = "tables::fixed_or_empty::<4, _>")]
    strouhal: Option<f64>,
    #[serde(serialize_with = "tables::fixed_or_empty::<4, _>")]
    cd_mean: Option<f64>,
    #[serde(serialize_with = "tables::fixed_or_empty::<3, _>")]
    energy_residual: Option<f64>,
    steps: u64,
    #[serde(serialize_with = "tables::fixed::<2, _>")]
    simulated_time: f64,
    #[serde(serialize_with = "tables::fixed::<1, _>")]
    wall_seconds: f64,
    status: String,
    /// The case's Reynolds number (`metrics.reynolds`), which selects the reference points.
    #[serde(default, serialize_with = "tables::fixed_or_empty::<1, _>")]
    reynolds: Option<f64>,
}

impl VivRow {
    /// The amplitude the plot draws: the settled one, else (a case whose late window half held fewer than
    /// two cycles, or a table from before the settled column) the largest excursion.
    fn plotted_amplitude(&self) -> Option<f64> {
        self.amplitude_settled.or(self.amplitude_max)
    }

    /// `viv.md`'s header: one column per field of [`VivRow::HEADER`], in its order.
    const MARKDOWN_HEADER: &str = "| U* | A/D settled | trend | A/D max | A/D (rms x sqrt 2) | f / f_n | St | Cd mean | energy residual | steps | simulated s | wall s | status | Re |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";

    const HEADER: [&str; 14] = [
        "reduced_velocity",
        "amplitude_settled",
        "amplitude_trend",
        "amplitude_max",
        "amplitude_rms",
        "frequency_ratio",
        "strouhal",
        "cd_mean",
        "energy_residual",
        "steps",
        "simulated_time",
        "wall_seconds",
        "status",
        "reynolds",
    ];
}

/// Gathers every case's `summary.json` into `viv.csv`, `viv.md` and the plot; missing or failed cases are
/// named.
fn collect(cases: &[Case], out: &Path, mount: Mount, reference: Option<&Path>) -> Result<()> {
    let mut rows = Vec::new();
    for case in cases {
        let Some(s) = read_summary(&case.dir) else {
            eprintln!("viv: U* {}: missing summary.json in {}", case.reduced_velocity, case.dir.display());
            continue;
        };
        let cylinder = s.metrics.cylinder();
        let motion = cylinder.and_then(|c| c.bodies.first()).and_then(|b| b.motion.as_ref());
        let k = runner::cylinder_coefficients(&s);
        if !s.status.is_ok() {
            eprintln!("viv: U* {}: {}", case.reduced_velocity, s.status);
        }
        rows.push(VivRow {
            reduced_velocity: case.reduced_velocity,
            amplitude_settled: motion.and_then(|m| m.settled).map(|s| s.amplitude),
            amplitude_trend: motion.and_then(|m| m.settled).map(|s| s.trend),
            amplitude_max: motion.map(|m| m.amplitude_max),
            amplitude_rms: motion.map(|m| m.amplitude_rms),
            frequency_ratio: motion.and_then(|m| m.frequency_ratio),
            strouhal: k.and_then(|k| k.wake.strouhal),
            cd_mean: k.map(|k| k.cd_mean),
            energy_residual: motion.and_then(|m| m.energy).map(|e| e.residual),
            steps: s.steps,
            simulated_time: s.simulated_time,
            wall_seconds: s.wall_seconds,
            status: s.status.to_string().replace(',', ";"),
            reynolds: cylinder.map(|c| c.analysis.reynolds),
        });
    }
    let mount = mount.at_reynolds_of(&rows);
    let mut md = String::from(VivRow::MARKDOWN_HEADER);
    for row in &rows {
        md.push_str(&tables::markdown_line(&tables::cells(row)?));
    }
    let (path, matching) = matching_reference(reference, mount)?;
    md.push_str(&reference_section(&matching, &rows, path.as_deref(), mount));
    tables::write(&out.join("viv.csv"), &tables::csv_bytes(&VivRow::HEADER, &rows)?)?;
    tables::write(&out.join("viv.md"), md.as_bytes())?;
    eprintln!("viv: wrote {} and {}", out.join("viv.csv").display(), out.join("viv.md").display());
    let points: Vec<(f64, Option<f64>, Option<f64>)> =
        rows.iter().map(|r| (r.reduced_velocity, r.plotted_amplitude(), r.frequency_ratio)).collect();
    draw_files(&points, &matching, out)
}

/// The reference file (`reference`, else docs/data/viv_reference.csv if it exists) and its rows at the
/// study's mount.
fn matching_reference(
    reference: Option<&Path>,
    mount: Mount,
) -> Result<(Option<PathBuf>, Vec<VivReference>)> {
    let default = crate::workspace_root().join("docs/data/viv_reference.csv");
    let path = reference.map(Path::to_path_buf).or_else(|| default.exists().then_some(default));
    let all: Vec<VivReference> = match &path {
        Some(p) => read_reference_csv(p)?,
        None => Vec::new(),
    };
    Ok((path, all.into_iter().filter(|r| matches_run(r, mount)).collect()))
}

/// `cargo xtask viv --replot TABLE`: the plot of a finished study redrawn from its table.
fn replot(table: &Path, out: Option<&Path>, mount: Mount, reference: Option<&Path>) -> Result<()> {
    let rows: Vec<VivRow> = read_reference_csv(table)?;
    anyhow::ensure!(!rows.is_empty(), "{}: the table has no rows to plot", table.display());
    let out = match out {
        Some(dir) => dir.to_path_buf(),
        None => table.parent().map_or_else(|| PathBuf::from("."), Path::to_path_buf),
    };
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    let (_, matching) = matching_reference(reference, mount.at_reynolds_of(&rows))?;
    let points: Vec<(f64, Option<f64>, Option<f64>)> =
        rows.iter().map(|r| (r.reduced_velocity, r.plotted_amplitude(), r.frequency_ratio)).collect();
    draw_files(&points, &matching, &out)?;
    eprintln!("viv: wrote {} and {}", out.join("viv.png").display(), out.join("viv.svg").display());
    Ok(())
}

/// Largest `|U* - reference U*|` at which `viv.md` sets a simulated case beside a reference point: a
/// response changes by a factor across a unit of U* at the edges of the lock-in range, so a farther
/// case is no comparison.
const NEAREST_REDUCED_VELOCITY: f64 = 0.25;

/// The reference part of `viv.md`: the matching points beside the simulated values at the nearest U*.
fn reference_section(
    matching: &[VivReference],
    rows: &[VivRow],
    path: Option<&Path>,
    mount: Mount,
) -> String {
    let run = match mount.reynolds {
        Some(re) => format!("m* = {}, zeta = {}, Re = {re}", mount.mass_ratio, mount.damping_ratio),
        None => format!("m* = {}, zeta = {}", mount.mass_ratio, mount.damping_ratio),
    };
    let Some(path) = path else {
        return format!(
            "\nNo reference points: docs/data/viv_reference.csv does not exist, so none is compared with {run}.\n"
        );
    };
    if matching.is_empty() {
        return format!(
            "\nNo reference point of {} matches {run} (mass ratio within 10 %, damping ratio within 0.005, Re \
             within 5 %): nothing is compared.\n",
            path.display()
        );
    }
    let mut s = format!(
        "\nReference points of {} matching {run} (mass ratio within 10 %, damping ratio within 0.005, Re within 5 %), beside \
         the simulated case at the nearest U* (within {NEAREST_REDUCED_VELOCITY}; blank when none is):\n\n\
         | source | m* | zeta | Re | U* | A/D | f / f_n | how | simulated U* | simulated A/D settled | trend | simulated A/D max | simulated f / f_n |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
        path.display()
    );
    let cell = |v: Option<f64>| v.map_or(String::new(), |v| format!("{v:.4}"));
    for r in matching {
        let nearest = rows
            .iter()
            .min_by(|a, b| {
                (a.reduced_velocity - r.reduced_velocity)
                    .abs()
                    .total_cmp(&(b.reduced_velocity - r.reduced_velocity).abs())
            })
            .filter(|n| (n.reduced_velocity - r.reduced_velocity).abs() <= NEAREST_REDUCED_VELOCITY);
        s.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} | {:?} | {} | {} | {} | {} | {} |\n",
            r.source,
            r.mass_ratio,
            r.damping_ratio,
            r.reynolds,
            r.reduced_velocity,
            r.amplitude_over_d,
            r.frequency_ratio.map_or(String::new(), |f| f.to_string()),
            r.how,
            nearest.map_or(String::new(), |n| format!("{:.2}", n.reduced_velocity)),
            cell(nearest.and_then(|n| n.amplitude_settled)),
            nearest.and_then(|n| n.amplitude_trend).map_or(String::new(), |t| format!("{t:+.3}")),
            cell(nearest.and_then(|n| n.amplitude_max)),
            cell(nearest.and_then(|n| n.frequency_ratio)),
        ));
    }
    s
}

const WIDTH: u32 = 1100;
const HEIGHT: u32 = 760;

/// `viv.svg` and `viv.png`: A/D and f/f_n against U*.
fn draw_files(
    points: &[(f64, Option<f64>, Option<f64>)],
    reference: &[VivReference],
    out: &Path,
) -> Result<()> {
    plot::register_fonts();
    let svg = out.join("viv.svg");
    let png = out.join("viv.png");
    {
        let root = SVGBackend::new(&svg, (WIDTH, HEIGHT)).into_drawing_area();
        draw(&root, points, reference)?;
        root.present().map_err(|e| anyhow!("{e}")).with_context(|| format!("writing {}", svg.display()))?;
    }
    let root = BitMapBackend::new(&png, (WIDTH, HEIGHT)).into_drawing_area();
    draw(&root, points, reference)?;
    root.present().map_err(|e| anyhow!("{e}")).with_context(|| format!("writing {}", png.display()))?;
    Ok(())
}

/// The reference sources in drawing order; a source's colour is its index in this list.
fn reference_sources(reference: &[VivReference]) -> Vec<&str> {
    let mut sources: Vec<&str> = reference.iter().map(|r| r.source.as_str()).collect();
    sources.sort_unstable();
    sources.dedup();
    sources
}

const REFERENCE_COLOURS: [RGBColor; 4] =
    [RGBColor(214, 39, 40), RGBColor(44, 160, 44), RGBColor(148, 103, 189), RGBColor(140, 86, 75)];
const MPS_BLUE: RGBColor = RGBColor(31, 119, 180);
/// Height of one legend row in the footer (px).
const LEGEND_ROW: u32 = 20;

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    points: &[(f64, Option<f64>, Option<f64>)],
    reference: &[VivReference],
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let e = |err: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("plotting failed: {err}");
    root.fill(&WHITE).map_err(e)?;
    let sources = reference_sources(reference);
    // The legend sits under the panels, not over them: the published points and the MPS curve fill
    // the panels' whole U* range, so any corner of a panel hides some of them.
    let foot_height = 26 + LEGEND_ROW * (sources.len() as u32 + 1);
    let (main, foot) = root.split_vertically(HEIGHT - foot_height);
    let (top, bottom) = main.split_vertically((HEIGHT - foot_height) / 2);
    let u_max = points.iter().map(|p| p.0).fold(10.0f64, f64::max) + 1.0;
    for (area, caption, y_max, pick) in [
        (
            &top,
            "Amplitude A/D (settled: late-half cycles; else largest |y|/D) against U* = U / (f_n D)",
            1.0,
            1usize,
        ),
        (&bottom, "Frequency ratio f / f_n of the displacement against U*", 2.0, 2usize),
    ] {
        let mut chart = ChartBuilder::on(area)
            .caption(caption, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(56)
            .build_cartesian_2d(0.0..u_max, 0.0..y_max)
            .map_err(e)?;
        chart
            .configure_mesh()
            .x_desc("U*")
            .axis_desc_style(("sans-serif", 16))
            .label_style(("sans-serif", 14))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(e)?;
        // In U* order: a study lists its cases in the order they were asked for.
        let mut series: Vec<(f64, f64)> = points
            .iter()
            .filter_map(|p| Some((p.0, if pick == 1 { p.1? } else { p.2? })))
            .filter(|(_, v)| v.is_finite() && *v <= y_max)
            .collect();
        series.sort_by(|a, b| a.0.total_cmp(&b.0));
        chart.draw_series(LineSeries::new(series.clone(), MPS_BLUE.stroke_width(2))).map_err(e)?;
        chart.draw_series(series.iter().map(|&p| Circle::new(p, 5, MPS_BLUE.filled()))).map_err(e)?;
        draw_reference(&mut chart, reference, &sources, pick, y_max).map_err(e)?;
        if pick == 2 {
            let grey = RGBColor(120, 120, 120);
            chart
                .draw_series(LineSeries::new(vec![(0.0, 1.0), (u_max, 1.0)], grey.stroke_width(1)))
                .map_err(e)?;
        }
    }
    draw_legend(&foot, &sources).map_err(e)?;
    Ok(())
}

/// The footer: one row for the MPS curve, one per reference source, and a closing note.
fn draw_legend<DB: DrawingBackend>(
    foot: &DrawingArea<DB, Shift>,
    sources: &[&str],
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let font = ("sans-serif", 14);
    let row_y = |i: usize| 10 + (LEGEND_ROW as i32) * i as i32;
    foot.draw(&Circle::new((30, row_y(0) + 7), 5, MPS_BLUE.filled()))?;
    foot.draw(&Text::new("MPS, Re = 100, D/dp as run", (46, row_y(0)), font))?;
    for (i, source) in sources.iter().enumerate() {
        let colour = REFERENCE_COLOURS[i % REFERENCE_COLOURS.len()];
        foot.draw(&TriangleMarker::new((30, row_y(i + 1) + 7), 6, colour.filled()))?;
        foot.draw(&Text::new(source.to_string(), (46, row_y(i + 1)), font))?;
    }
    let note = if sources.is_empty() {
        "No reference points drawn: none in docs/data/viv_reference.csv matches this m* and zeta (viv.md \
         says which file was read)."
    } else {
        "Triangles: published points at this m*, zeta and Re, by source (viv.md lists them with how each was read)."
    };
    foot.draw(&Text::new(note, (14, row_y(sources.len() + 1)), ("sans-serif", 13)))
}

/// The reference points of panel `pick` (1: A/D, 2: f / f_n), one colour per source of `sources`.
fn draw_reference<'a, DB: DrawingBackend + 'a>(
    chart: &mut ChartContext<
        'a,
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
    reference: &[VivReference],
    sources: &[&str],
    pick: usize,
    y_max: f64,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    for (i, source) in sources.iter().enumerate() {
        let colour = REFERENCE_COLOURS[i % REFERENCE_COLOURS.len()];
        let points: Vec<(f64, f64)> = reference
            .iter()
            .filter(|r| r.source == *source)
            .filter_map(|r| {
                Some((r.reduced_velocity, if pick == 1 { r.amplitude_over_d } else { r.frequency_ratio? }))
            })
            .filter(|(_, v)| v.is_finite() && *v <= y_max)
            .collect();
        chart.draw_series(points.iter().map(|&p| TriangleMarker::new(p, 7, colour.filled())))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_header_names_the_row_fields() {
        let row = row(5.0, 0.5);
        let mut w = csv::Writer::from_writer(Vec::new());
        w.serialize(&row).unwrap();
        let text = String::from_utf8(w.into_inner().unwrap()).unwrap();
        assert_eq!(text.lines().next().unwrap(), VivRow::HEADER.join(","));
        assert_eq!(tables::cells(&row).unwrap()[1], "0.5000");
        assert_eq!(tables::cells(&row).unwrap()[2], "0.010");
        let columns = |line: &str| line.matches('|').count() - 1;
        let mut md = VivRow::MARKDOWN_HEADER.lines();
        assert_eq!(columns(md.next().unwrap()), VivRow::HEADER.len());
        assert_eq!(columns(md.next().unwrap()), VivRow::HEADER.len());
        assert_eq!(columns(&tables::markdown_line(&tables::cells(&row).unwrap())), VivRow::HEADER.len());
    }

    /// A table written before the settled amplitude existed still replots, from its largest excursion;
    /// a new row plots its settled amplitude.
    #[test]
    fn the_plot_draws_the_settled_amplitude_and_old_tables_their_largest_excursion() {
        let dir = std::env::temp_dir().join(format!("xtask-viv-old-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let table = dir.join("viv.csv");
        std::fs::write(
            &table,
            "reduced_velocity,amplitude_max,amplitude_rms,frequency_ratio,strouhal,cd_mean,energy_residual,\
             steps,simulated_time,wall_seconds,status\n4.47,0.4700,0.4100,0.9040,0.1770,2.0400,0.000,7500,30.00,900.0,ok\n",
        )
        .unwrap();
        let rows: Vec<VivRow> = read_reference_csv(&table).unwrap();
        assert_eq!((rows[0].amplitude_settled, rows[0].plotted_amplitude()), (None, Some(0.47)));
        assert_eq!(row(5.0, 0.4).plotted_amplitude(), Some(0.4));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// A case at `u` whose late cycles settled at `a` (trend 0.01), with a larger excursion `1.2 a` during
    /// its growth.
    fn row(u: f64, a: f64) -> VivRow {
        VivRow {
            reduced_velocity: u,
            amplitude_settled: Some(a),
            amplitude_trend: Some(0.01),
            amplitude_max: Some(1.2 * a),
            amplitude_rms: None,
            frequency_ratio: Some(1.0),
            strouhal: None,
            cd_mean: None,
            energy_residual: None,
            steps: 1,
            simulated_time: 1.0,
            wall_seconds: 1.0,
            status: "ok".into(),
            reynolds: Some(100.0),
        }
    }

    /// A synthetic reference file (made-up numbers, not published data): the rows at the study's m* and
    /// zeta are kept and listed beside the nearest simulated U*, the others dropped; a file with none
    /// says so; a bad cell is an error naming its line and column.
    #[test]
    fn reference_points_match_the_mount_and_bad_cells_name_their_place() {
        let dir = std::env::temp_dir().join(format!("xtask-viv-ref-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("viv_reference.csv");
        std::fs::write(
            &file,
            "source,mass_ratio,damping_ratio,reynolds,reduced_velocity,amplitude_over_d,frequency_ratio,how\n\
             synthetic A,10,0,100,5.1,0.55,0.98,table\n\
             synthetic A,10.5,0.004,100,8,0.1,,plot\n\
             synthetic B,2,0,100,5,0.6,1.2,text\n\
             synthetic C,10,0.05,100,5,0.3,,text\n",
        )
        .unwrap();
        let all: Vec<VivReference> = read_reference_csv(&file).unwrap();
        assert_eq!(all.len(), 4);
        assert_eq!(all[1].frequency_ratio, None);
        let mount = Mount { mass_ratio: 10.0, damping_ratio: 0.0, reynolds: None };
        // A study at Re 150 has none of these Re 100 points; at Re 100 (or Re unknown) two match.
        let at_150 = Mount { reynolds: Some(150.0), ..mount };
        assert!(!all.iter().any(|r| matches_run(r, at_150)));
        assert_eq!(mount.at_reynolds_of(&[row(5.0, 0.4)]).reynolds, Some(100.0));
        let mount = mount.at_reynolds_of(&[row(5.0, 0.4)]);
        let matching: Vec<VivReference> = all.into_iter().filter(|r| matches_run(r, mount)).collect();
        assert_eq!(matching.len(), 2, "{matching:?}");
        assert!(matching.iter().all(|r| r.source == "synthetic A"));
        let rows = [row(5.0, 0.4), row(7.0, 0.05)];
        let text = reference_section(&matching, &rows, Some(&file), mount);
        assert!(
            text.contains(
                "| synthetic A | 10 | 0 | 100 | 5.1 | 0.55 | 0.98 | Table | 5.00 | 0.4000 | +0.010 | 0.4800 | 1.0000 |"
            ),
            "{text}"
        );
        // U* 8 has no simulated case within 0.25 (the nearest is 7): its simulated cells stay blank.
        assert!(text.contains("| 8 | 0.1 |  | Plot |  |  |  |  |  |"), "{text}");
        let none = reference_section(&[], &rows, Some(&file), mount);
        assert!(none.contains("No reference point") && none.contains("m* = 10, zeta = 0"), "{none}");
        // A drawing with reference points goes through (both panels, the legend).
        draw_files(&[(5.0, Some(0.4), Some(1.0))], &matching, &dir).unwrap();
        assert!(std::fs::read_to_string(dir.join("viv.svg")).unwrap().contains("synthetic A"));
        // The same plot redrawn from a written table (`--replot`), with this file's reference points.
        let table = dir.join("viv.csv");
        std::fs::write(&table, tables::csv_bytes(&VivRow::HEADER, &rows).unwrap()).unwrap();
        std::fs::remove_file(dir.join("viv.svg")).unwrap();
        replot(&table, None, mount, Some(&file)).unwrap();
        let svg = std::fs::read_to_string(dir.join("viv.svg")).unwrap();
        assert!(svg.contains("synthetic A") && !svg.contains("synthetic B"), "{svg}");
        std::fs::write(&table, VivRow::HEADER.join(",") + "\n").unwrap();
        assert!(replot(&table, None, mount, Some(&file)).unwrap_err().to_string().contains("no rows"));

        std::fs::write(
            &file,
            "source,mass_ratio,damping_ratio,reynolds,reduced_velocity,amplitude_over_d,frequency_ratio,how\n\
             synthetic A,10,0,100,5,0.5,,table\n\
             synthetic A,10,zero,100,6,0.5,,table\n",
        )
        .unwrap();
        let err = read_reference_csv::<VivReference>(&file).unwrap_err().to_string();
        assert!(err.contains("line 3") && err.contains("column 3 (damping_ratio)"), "{err}");
        std::fs::write(&file, "source,mass_ratio\nsynthetic,10,0\n").unwrap();
        assert!(read_reference_csv::<VivReference>(&file).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
