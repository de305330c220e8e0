//! `cargo xtask convergence`: the speed-accuracy trade. The paper's resolution study (its Tables 1-2:
//! D/dp = 10, 20, 40 at Re = 1000 in the `paper` tunnel) and the same at Re = 100 in the `open` tunnel,
//! plus the other axes a user can turn at a fixed resolution: the time step (Courant number), the
//! pressure-solver tolerance and the boundary construction (lattice-cut against ring cylinder).
//!
//! Every case is a driver run (through [`crate::runner`]); the figures come from each run's
//! `summary.json`. Writes `convergence.csv`, `convergence.md` and `convergence.svg`/`.png` (error against
//! wall time, log-log) into the output folder, and marks the runs on the speed-accuracy frontier (no other
//! run is both cheaper and more accurate).

use crate::runner::{self, RunCase, Status, Summary, read_summary};
use crate::tables;
use anyhow::{Context, Result, anyhow};
use plotters::coord::Shift;
use plotters::coord::combinators::IntoLogRange;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// Unconfined 2-D consensus at Re = 100 (reference-data.md): St 0.1645, Cd 1.32-1.34.
const OPEN_RE100_STROUHAL: f64 = 0.1645;
const OPEN_RE100_DRAG: f64 = 1.33;

#[derive(clap::Args)]
pub struct ConvergenceArgs {
    /// Smoke preset: D/dp = 10 (and 5 for the resolution axis), 12 s simulated with the analysis from 5 s;
    /// the paper tunnel at Re = 1000 only. About 8 minutes on 2 cores.
    #[arg(long)]
    quick: bool,
    #[command(flatten)]
    batch: crate::batch::BatchArgs,
    #[command(flatten)]
    slurm: crate::launch::SlurmArgs,
    /// Results folder (default results/convergence, or results/convergence-quick).
    #[arg(long)]
    out: Option<PathBuf>,
}

/// A study axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Axis {
    /// D/dp in the paper tunnel at Re = 1000 (Table 2's columns).
    ResolutionPaper,
    /// D/dp in the open tunnel at Re = 100 (against the unconfined literature).
    ResolutionOpen,
    /// Time step at fixed D/dp.
    TimeStep,
    /// Relative tolerance of the pressure solve.
    Tolerance,
    /// Lattice-cut against ring cylinder.
    Construction,
}

impl Axis {
    fn name(self) -> &'static str {
        match self {
            Axis::ResolutionPaper => "resolution (paper, Re 1000)",
            Axis::ResolutionOpen => "resolution (open, Re 100)",
            Axis::TimeStep => "time step",
            Axis::Tolerance => "solver tolerance",
            Axis::Construction => "boundary construction",
        }
    }
}

/// One run of the study, with the axes it belongs to (a base case is shared by several).
struct StudyCase {
    run: RunCase,
    axes: Vec<Axis>,
    /// The setting along each axis, for the table.
    setting: String,
    /// Cost-free reference of an axis: the finest or most accurate run of that axis.
    reference_of: Vec<Axis>,
}

fn cases(quick: bool, out: &Path) -> Vec<StudyCase> {
    // The paper tunnel's 14.8 m period holds a whole number of particles for D/dp a multiple of 5.
    let (base, resolutions): (f64, Vec<f64>) =
        if quick { (10.0, vec![5.0, 10.0]) } else { (20.0, vec![10.0, 20.0, 40.0]) };
    let (end, start) = if quick { (12.0, 5.0) } else { (40.0, 8.0) };
    let common = |tunnel: &str, re: f64, d: f64| -> Vec<String> {
        vec![
            "--reynolds".into(),
            re.to_string(),
            "--resolution".into(),
            d.to_string(),
            "--set".into(),
            format!("setup.tunnel={tunnel}"),
            "--set".into(),
            format!("time.end={end}"),
            "--set".into(),
            format!("setup.analysis_start={start}"),
            "--set".into(),
            "output.recording=false".into(),
            // Every axis is measured at the tight tolerance, the reference of the tolerance axis (the
            // cylinder case itself solves to 1e-6 since session 18: that choice is read off this axis).
            "--set".into(),
            "pressure.solver.tolerance=1e-8".into(),
        ]
    };
    let mut list = Vec::new();
    let last = *resolutions.last().expect("non-empty");
    for &d in &resolutions {
        let mut axes = vec![Axis::ResolutionPaper];
        let mut reference_of = Vec::new();
        if d == base {
            axes.extend([Axis::TimeStep, Axis::Tolerance, Axis::Construction]);
            reference_of.push(Axis::Construction);
        }
        if d == last {
            reference_of.push(Axis::ResolutionPaper);
        }
        list.push(StudyCase {
            run: RunCase {
                label: format!("paper d{d}"),
                dir: out.join(format!("paper-re1000-d{d}")),
                args: common("Paper", 1000.0, d),
            },
            axes,
            setting: format!("D/dp = {d}, Courant 0.2, tol 1e-8, lattice cut"),
            reference_of,
        });
    }
    if !quick {
        for &d in &resolutions {
            list.push(StudyCase {
                run: RunCase {
                    label: format!("open d{d}"),
                    dir: out.join(format!("open-re100-d{d}")),
                    args: common("Open", 100.0, d),
                },
                axes: vec![Axis::ResolutionOpen],
                setting: format!("D/dp = {d}"),
                reference_of: Vec::new(),
            });
        }
    }
    // Time step: the scenes' dt is Courant 0.2 at 5 m/s; halve it (the reference) and double it.
    let dt_base = 0.004 * 10.0 / base;
    for (factor, reference) in [(0.5, true), (2.0, false)] {
        let mut args = common("Paper", 1000.0, base);
        args.extend(["--set".into(), format!("time.dt={}", dt_base * factor)]);
        list.push(StudyCase {
            run: RunCase {
                label: format!("dt x{factor}"),
                dir: out.join(format!("paper-re1000-d{base}-dt{factor}")),
                args,
            },
            axes: vec![Axis::TimeStep],
            setting: format!("D/dp = {base}, Courant {:.1}", 0.2 * factor),
            reference_of: if reference { vec![Axis::TimeStep] } else { Vec::new() },
        });
    }
    // Solver tolerance: the default 1e-8 is the reference; looser ones cost fewer iterations.
    for tol in [1e-4, 1e-6] {
        let mut args = common("Paper", 1000.0, base);
        args.extend(["--set".into(), format!("pressure.solver.tolerance={tol:e}")]);
        list.push(StudyCase {
            run: RunCase {
                label: format!("tol {tol:e}"),
                dir: out.join(format!("paper-re1000-d{base}-tol{tol:e}")),
                args,
            },
            axes: vec![Axis::Tolerance],
            setting: format!("D/dp = {base}, tolerance {tol:e}"),
            reference_of: Vec::new(),
        });
    }
    let mut args = common("Paper", 1000.0, base);
    args.extend(["--set".into(), "setup.construction=Rings(clearance: 1.0)".into()]);
    list.push(StudyCase {
        run: RunCase { label: "rings".into(), dir: out.join(format!("paper-re1000-d{base}-rings")), args },
        axes: vec![Axis::Construction],
        setting: format!("D/dp = {base}, ring cylinder"),
        reference_of: Vec::new(),
    });
    // The base case is the tolerance axis' reference (tightest) too.
    for c in &mut list {
        if c.axes.contains(&Axis::Tolerance) && c.run.label == format!("paper d{base}") {
            c.reference_of.push(Axis::Tolerance);
        }
    }
    list
}

/// Figures of one finished run.
#[derive(Clone, Debug, Default)]
struct Figures {
    strouhal: Option<f64>,
    cd: Option<f64>,
    cl_rms: Option<f64>,
    base_mean: Option<f64>,
    base_std: Option<f64>,
    particles: u64,
    steps: u64,
    wall: f64,
    status: Status,
}

fn figures(summary: &Summary) -> Figures {
    let k = runner::cylinder_coefficients(summary);
    Figures {
        strouhal: k.and_then(|k| k.wake.strouhal),
        cd: k.map(|k| k.cd_mean),
        cl_rms: k.and_then(|k| k.cl_rms),
        base_mean: k.map(|k| k.base_pressure_mean),
        base_std: k.map(|k| k.base_pressure_std),
        particles: summary.particles.total as u64,
        steps: summary.steps,
        wall: summary.wall_seconds,
        status: summary.status.clone(),
    }
}

/// Relative error of `value` against `reference`, if both are there.
fn relative(value: Option<f64>, reference: Option<f64>) -> Option<f64> {
    match (value, reference) {
        (Some(v), Some(r)) if r != 0.0 => Some((v - r).abs() / r.abs()),
        _ => None,
    }
}

/// One row of the result table: a run on one axis with its errors.
#[derive(Clone, Debug)]
struct Row {
    axis: Axis,
    label: String,
    setting: String,
    figures: Figures,
    error_st: Option<f64>,
    error_cd: Option<f64>,
    frontier: bool,
}

/// Errors against each axis' reference (the literature for the open-tunnel resolution axis).
fn rows(study: &[StudyCase], found: &[Option<Figures>]) -> Vec<Row> {
    let axes =
        [Axis::ResolutionPaper, Axis::ResolutionOpen, Axis::TimeStep, Axis::Tolerance, Axis::Construction];
    let mut rows = Vec::new();
    for axis in axes {
        let reference = study
            .iter()
            .zip(found)
            .find(|(c, _)| c.reference_of.contains(&axis))
            .and_then(|(_, f)| f.clone());
        for (c, f) in study.iter().zip(found) {
            let Some(f) = f else { continue };
            if !c.axes.contains(&axis) {
                continue;
            }
            let (error_st, error_cd) = if axis == Axis::ResolutionOpen {
                (relative(f.strouhal, Some(OPEN_RE100_STROUHAL)), relative(f.cd, Some(OPEN_RE100_DRAG)))
            } else if c.reference_of.contains(&axis) {
                (None, None)
            } else {
                let r = reference.clone().unwrap_or_default();
                (relative(f.strouhal, r.strouhal), relative(f.cd, r.cd))
            };
            rows.push(Row {
                axis,
                label: c.run.label.clone(),
                setting: c.setting.clone(),
                figures: f.clone(),
                error_st,
                error_cd,
                frontier: false,
            });
        }
    }
    // The frontier over every run with a measured error: nothing else is both cheaper and more accurate
    // (accuracy = the larger of the St and Cd errors).
    let score = |r: &Row| match (r.error_st, r.error_cd) {
        (None, None) => None,
        (a, b) => Some(a.unwrap_or(0.0).max(b.unwrap_or(0.0))),
    };
    let scored: Vec<(f64, f64)> =
        rows.iter().map(|r| (r.figures.wall, score(r).unwrap_or(f64::NAN))).collect();
    for (k, r) in rows.iter_mut().enumerate() {
        let (wall, err) = scored[k];
        r.frontier = err.is_finite()
            && !scored.iter().enumerate().any(|(j, &(w, e))| {
                j != k && e.is_finite() && w <= wall && e <= err && (w < wall || e < err)
            });
    }
    rows
}

pub fn convergence(args: ConvergenceArgs) -> Result<()> {
    let out = runner::results_folder(
        args.out.as_deref(),
        if args.quick { "results/convergence-quick" } else { "results/convergence" },
    )?;
    let study = cases(args.quick, &out);
    let runs: Vec<RunCase> = study.iter().map(|c| c.run.clone()).collect();
    let kind = mps_driver::study::StudyKind::Convergence { quick: args.quick };
    crate::launch::run_study(&out, kind, &runs, &args.batch, &args.slurm, "convergence", || {
        collect(&out, args.quick)
    })
}

/// Tables and plot of the convergence study in `out` from its cases' `summary.json` (the batch wall time
/// from `wall_seconds.txt` when the local or MPI launcher wrote one).
pub fn collect(out: &Path, quick: bool) -> Result<()> {
    let study = cases(quick, out);
    let wall = std::fs::read_to_string(out.join("wall_seconds.txt")).ok().and_then(|t| t.trim().parse().ok());
    let found: Vec<Option<Figures>> =
        study.iter().map(|c| read_summary(&c.run.dir).map(|s| figures(&s))).collect();
    for (c, f) in study.iter().zip(&found) {
        if f.as_ref().is_none_or(|f| !f.status.is_ok()) {
            eprintln!(
                "convergence: {} ({}): {}",
                c.run.label,
                c.run.dir.display(),
                f.as_ref().map_or("no summary.json".to_string(), |f| f.status.to_string())
            );
        }
    }
    let rows = rows(&study, &found);
    write_tables(&rows, out, wall)?;
    plot(&rows, out)?;
    eprintln!(
        "convergence: wrote convergence.csv, convergence.md and convergence.svg/.png in {}",
        out.display()
    );
    Ok(())
}

/// One case of `convergence.csv` (and of `convergence.md`, from the same cells).
#[derive(Debug, serde::Serialize, serde::Deserialize)]
struct TableRow {
    axis: String,
    case: String,
    setting: String,
    particles: u64,
    steps: u64,
    #[serde(serialize_with = "tables::fixed::<0, _>")]
    wall_seconds: f64,
    #[serde(serialize_with = "tables::fixed_or_empty::<4, _>")]
    strouhal: Option<f64>,
    #[serde(serialize_with = "tables::fixed_or_empty::<3, _>")]
    cd_mean: Option<f64>,
    #[serde(serialize_with = "tables::fixed_or_empty::<3, _>")]
    cl_rms: Option<f64>,
    #[serde(serialize_with = "tables::fixed_or_empty::<0, _>")]
    base_pressure_mean: Option<f64>,
    #[serde(serialize_with = "tables::fixed_or_empty::<0, _>")]
    base_pressure_std: Option<f64>,
    #[serde(serialize_with = "tables::fixed_or_empty::<3, _>")]
    error_strouhal: Option<f64>,
    #[serde(serialize_with = "tables::fixed_or_empty::<3, _>")]
    error_cd: Option<f64>,
    /// `yes` on the cost-accuracy frontier, else empty.
    frontier: String,
    status: String,
}

impl TableRow {
    const HEADER: [&str; 15] = [
        "axis",
        "case",
        "setting",
        "particles",
        "steps",
        "wall_seconds",
        "strouhal",
        "cd_mean",
        "cl_rms",
        "base_pressure_mean",
        "base_pressure_std",
        "error_strouhal",
        "error_cd",
        "frontier",
        "status",
    ];

    fn new(r: &Row) -> Self {
        let f = &r.figures;
        TableRow {
            axis: r.axis.name().to_string(),
            case: r.label.clone(),
            setting: r.setting.replace(',', ";"),
            particles: f.particles,
            steps: f.steps,
            wall_seconds: f.wall,
            strouhal: f.strouhal,
            cd_mean: f.cd,
            cl_rms: f.cl_rms,
            base_pressure_mean: f.base_mean,
            base_pressure_std: f.base_std,
            error_strouhal: r.error_st,
            error_cd: r.error_cd,
            frontier: if r.frontier { "yes".into() } else { String::new() },
            status: f.status.to_string().replace(',', ";"),
        }
    }
}

fn write_tables(rows: &[Row], out: &Path, wall: Option<f64>) -> Result<()> {
    let table: Vec<TableRow> = rows.iter().map(TableRow::new).collect();
    let mut md = format!(
        "Errors are relative to the finest / most accurate run of each axis (the open-tunnel resolution \
         axis: to the unconfined literature, St {OPEN_RE100_STROUHAL}, Cd {OPEN_RE100_DRAG}). Batch wall time \
         {}.\n\n| axis | case | setting | particles | steps | wall s | St | Cd | Cl rms | p_base mean (Pa) | p_base std (Pa) | St error | Cd error | frontier | status |\n|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|---|\n",
        wall.map_or("not recorded (the cases ran through Slurm)".to_string(), |w| format!("{w:.0} s"))
    );
    for row in &table {
        md.push_str(&tables::markdown_line(&tables::cells(row)?));
    }
    tables::write(&out.join("convergence.csv"), &tables::csv_bytes(&TableRow::HEADER, &table)?)?;
    tables::write(&out.join("convergence.md"), md.as_bytes())?;
    Ok(())
}

fn plot(rows: &[Row], out: &Path) -> Result<()> {
    crate::plot::register_fonts();
    let svg = out.join("convergence.svg");
    let png = out.join("convergence.png");
    // The SVG is drawn into memory and replaced whole; the PNG is encoded to its path by plotters itself.
    let mut svg_text = String::new();
    {
        let root = SVGBackend::with_string(&mut svg_text, (1000, 700)).into_drawing_area();
        draw(&root, rows)?;
        root.present().map_err(|e| anyhow!("{e}")).with_context(|| format!("drawing {}", svg.display()))?;
    }
    tables::write(&svg, svg_text.as_bytes())?;
    let root = BitMapBackend::new(&png, (1000, 700)).into_drawing_area();
    draw(&root, rows)?;
    root.present().map_err(|e| anyhow!("{e}")).with_context(|| format!("writing {}", png.display()))?;
    Ok(())
}

fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, rows: &[Row]) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let e = |err: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("plotting failed: {err}");
    root.fill(&WHITE).map_err(e)?;
    let points: Vec<(f64, f64)> = rows
        .iter()
        .flat_map(|r| [r.error_st, r.error_cd].into_iter().flatten().map(move |v| (r.figures.wall, v)))
        .filter(|(w, v)| *w > 0.0 && *v > 0.0)
        .collect();
    let (mut w0, mut w1, mut e0, mut e1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(w, v) in &points {
        (w0, w1, e0, e1) = (w0.min(w), w1.max(w), e0.min(v), e1.max(v));
    }
    if points.is_empty() {
        (w0, w1, e0, e1) = (1.0, 10.0, 1e-3, 1.0);
    }
    let mut chart = ChartBuilder::on(root)
        .caption("Speed-accuracy trade: error against wall time", ("sans-serif", 24))
        .margin(16)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d((w0 / 1.5..w1 * 1.5).log_scale(), (e0 / 2.0..e1 * 2.0).log_scale())
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc("wall time per run (s)")
        .y_desc("relative error (filled: Cd, hollow: St)")
        .axis_desc_style(("sans-serif", 17))
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(e)?;
    let palette = [
        RGBColor(31, 119, 180),
        RGBColor(214, 39, 40),
        RGBColor(44, 160, 44),
        RGBColor(148, 103, 189),
        RGBColor(255, 127, 14),
    ];
    let axes =
        [Axis::ResolutionPaper, Axis::ResolutionOpen, Axis::TimeStep, Axis::Tolerance, Axis::Construction];
    for (axis, colour) in axes.iter().zip(palette) {
        let mine: Vec<&Row> = rows.iter().filter(|r| r.axis == *axis).collect();
        let cd: Vec<(f64, f64)> = mine
            .iter()
            .filter_map(|r| r.error_cd.map(|v| (r.figures.wall, v)))
            .filter(|p| p.0 > 0.0 && p.1 > 0.0)
            .collect();
        let st: Vec<(f64, f64)> = mine
            .iter()
            .filter_map(|r| r.error_st.map(|v| (r.figures.wall, v)))
            .filter(|p| p.0 > 0.0 && p.1 > 0.0)
            .collect();
        if cd.is_empty() && st.is_empty() {
            continue;
        }
        chart
            .draw_series(cd.iter().map(|&p| Circle::new(p, 6, colour.filled())))
            .map_err(e)?
            .label(axis.name())
            .legend(move |(x, y)| Circle::new((x + 10, y), 6, colour.filled()));
        chart.draw_series(st.iter().map(|&p| Circle::new(p, 6, colour.stroke_width(2)))).map_err(e)?;
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(e)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// convergence.csv reads back into its row type, with today's header and cells, also without rows.
    #[test]
    fn convergence_table_round_trips_through_its_row_type() {
        let row = |frontier: bool| TableRow {
            // An axis name with a comma is quoted (the string-joined table had one column too many there).
            axis: "resolution (paper, Re 1000)".into(),
            case: "tol 1e-6".into(),
            setting: "pressure.tolerance=1e-6".into(),
            particles: 4000,
            steps: 2500,
            wall_seconds: 89.6,
            strouhal: Some(0.16543),
            cd_mean: Some(1.4567),
            cl_rms: None,
            base_pressure_mean: Some(-1234.4),
            base_pressure_std: None,
            error_strouhal: Some(0.0126),
            error_cd: None,
            frontier: if frontier { "yes".into() } else { String::new() },
            status: "ok".into(),
        };
        let rows = [row(true), row(false)];
        tables::tests::assert_round_trip(&TableRow::HEADER, &rows);
        assert_eq!(tables::cells(&rows[0]).unwrap()[0], "resolution (paper, Re 1000)", "the Markdown cell");
        let text = String::from_utf8(tables::csv_bytes(&TableRow::HEADER, &rows).unwrap()).unwrap();
        assert_eq!(
            text.lines().nth(1).unwrap(),
            "\"resolution (paper, Re 1000)\",tol 1e-6,pressure.tolerance=1e-6,4000,2500,90,0.1654,1.457,,-1234,,0.013,,yes,ok"
        );
    }

    fn figures(st: f64, cd: f64, wall: f64) -> Option<Figures> {
        Some(Figures { strouhal: Some(st), cd: Some(cd), wall, status: Status::Ok, ..Default::default() })
    }

    #[test]
    fn errors_are_against_each_axis_reference_and_the_frontier_is_pareto() {
        let out = std::env::temp_dir().join(format!("xtask-convergence-{}", std::process::id()));
        let study = cases(true, &out);
        // Quick preset: paper d5, paper d10 (the base of the time-step, tolerance and construction axes,
        // and the finest: the reference of the resolution, tolerance and construction axes), dt x0.5 (the
        // time-step reference), dt x2, tol 1e-4, tol 1e-6, rings.
        let labels: Vec<&str> = study.iter().map(|c| c.run.label.as_str()).collect();
        assert_eq!(labels, ["paper d5", "paper d10", "dt x0.5", "dt x2", "tol 1e-4", "tol 1e-6", "rings"]);
        let found = vec![
            figures(0.22, 1.10, 30.0),
            figures(0.20, 1.00, 100.0),
            figures(0.21, 1.05, 200.0),
            figures(0.19, 0.90, 50.0),
            figures(0.20, 1.20, 60.0),
            figures(0.20, 1.01, 90.0),
            figures(0.25, 1.00, 100.0),
        ];
        let rows = rows(&study, &found);
        let find =
            |axis: Axis, label: &str| rows.iter().find(|r| r.axis == axis && r.label == label).unwrap();
        // Resolution: d5 against d10.
        let r = find(Axis::ResolutionPaper, "paper d5");
        assert!((r.error_cd.unwrap() - 0.1).abs() < 1e-12 && (r.error_st.unwrap() - 0.1).abs() < 1e-12);
        assert!(find(Axis::ResolutionPaper, "paper d10").error_cd.is_none());
        // Time step: against dt x0.5; the base d10 is a member of the axis.
        assert!((find(Axis::TimeStep, "dt x2").error_cd.unwrap() - 0.15 / 1.05).abs() < 1e-12);
        assert!((find(Axis::TimeStep, "paper d10").error_cd.unwrap() - 0.05 / 1.05).abs() < 1e-12);
        // Tolerance and construction: against the base.
        assert!((find(Axis::Tolerance, "tol 1e-4").error_cd.unwrap() - 0.2).abs() < 1e-12);
        assert!((find(Axis::Construction, "rings").error_st.unwrap() - 0.25).abs() < 1e-12);
        // d5 (30 s, 10 %) is the cheapest; tol 1e-6 (90 s, 1 %) is on the frontier; tol 1e-4 (60 s, 20 %)
        // and dt x2 (50 s, 14.3 %) are beaten by d5.
        assert!(find(Axis::ResolutionPaper, "paper d5").frontier);
        assert!(find(Axis::Tolerance, "tol 1e-6").frontier);
        assert!(!find(Axis::Tolerance, "tol 1e-4").frontier);
        assert!(!find(Axis::TimeStep, "dt x2").frontier);
        std::fs::create_dir_all(&out).unwrap();
        write_tables(&rows, &out, Some(1.0)).unwrap();
        plot(&rows, &out).unwrap();
        assert!(out.join("convergence.png").exists() && out.join("convergence.svg").exists());
        let md = std::fs::read_to_string(out.join("convergence.md")).unwrap();
        assert!(md.contains("| solver tolerance | tol 1e-6 |"), "{md}");
        let _ = std::fs::remove_dir_all(&out);
    }
}
