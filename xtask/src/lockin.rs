//! `cargo xtask lockin`: the forced-oscillation study. The cylinder of `cases/oscillating.ron` forced
//! across the stream at one amplitude `A/D` and at each frequency ratio `f / f_St0`, one `mps-driver run`
//! each through the sweep's launchers ([`crate::viv::MotionStudy`]), collected into `lockin.csv`,
//! `lockin.md` and the plot `lockin.svg` / `lockin.png`: per case the lift's wake peak
//! (`metrics.bodies[0].motion.wake_peak`, `mps_analysis::lock_in`), its ratio to the forced peak, the
//! lock-in verdict, Cd and Cl rms.
//!
//! `f_St0` is the fixed cylinder's shedding frequency in the same tunnel and resolution, given by
//! `--shedding-frequency` (default 0.616 Hz: the paper tunnel at Re 100, D/dp 10 with the default scheme,
//! measured in session 21, docs/validation.md "Moving bodies"; the seed scheme's was 0.564 Hz); at another
//! resolution, tunnel or scheme measure it with a fixed-body run first and pass it.
//!
//! Reference lock-in boundaries: an optional file (`--reference FILE`, default
//! `docs/data/lockin_reference.csv` when it exists) with the header
//! `source,amplitude_over_d,reynolds,frequency_ratio_low,frequency_ratio_high,how`: the lower and upper
//! edges of the lock-in band in `f / f_St0` at an amplitude. Rows within 0.05 of the study's `A/D` are drawn
//! as a shaded band and listed in `lockin.md`; none is committed yet (no published boundary was at hand).

use anyhow::{Context, Result, anyhow};
use mps_driver::setups::{BodyMotionSpec, MotionAxis};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

use crate::runner::{self, read_summary};
use crate::viv::{MotionStudy, label};
use crate::{batch, launch, plot, tables};

/// The fixed cylinder's shedding frequency in the paper tunnel at Re 100, D/dp 10, with the tunnel
/// cylinder's default scheme (Hz; St 0.205, session 21).
const PAPER_TUNNEL_SHEDDING: f64 = 0.616;

/// The same cylinder's lift amplitude (`cl_amplitude` of its summary, Cl; session 21).
const PAPER_TUNNEL_LIFT: f64 = 0.371;

/// `|A/D - reference A/D|` below which a reference row belongs to the study's amplitude.
const AMPLITUDE_TOLERANCE: f64 = 0.05;

#[derive(clap::Args)]
pub(crate) struct LockinArgs {
    /// CI preset: D/dp = 5, f / f_St0 = 0.6 and 1.0, 1.5 s simulated, the motion from 0.3 s (checks the
    /// pipeline; too short for a spectrum, so the wake-peak cells stay empty).
    #[arg(long)]
    quick: bool,
    /// Resolution D/dp (default 10; 5 with --quick).
    #[arg(long)]
    resolution: Option<f64>,
    /// Frequency ratios f / f_St0 (default 0.6 0.8 0.9 1.0 1.1 1.2 1.4; 0.6 1.0 with --quick).
    #[arg(long, num_args = 1.., value_delimiter = ',')]
    frequency_ratio: Vec<f64>,
    /// Amplitude A/D of the transverse oscillation.
    #[arg(long, default_value_t = 0.25)]
    amplitude: f64,
    /// The fixed cylinder's shedding frequency f_St0 (Hz). Default 0.616: the paper tunnel at Re 100,
    /// D/dp 10 with the default scheme of cases/oscillating.ron (docs/validation.md); measure it at
    /// another resolution or scheme.
    #[arg(long, default_value_t = PAPER_TUNNEL_SHEDDING)]
    shedding_frequency: f64,
    /// The fixed cylinder's lift amplitude (Cl: `metrics.cl_amplitude` of its summary). Default 0.371: the
    /// same run as the default `--shedding-frequency`. Each wake peak is also read against it, and a case
    /// counts as locked in only if its wake peak is below the threshold of both the forced peak and this:
    /// above about 1.2 f_St0 the forced peak holds an inertial reaction growing as f^2, which alone would
    /// make any wake peak look small.
    #[arg(long, default_value_t = PAPER_TUNNEL_LIFT)]
    shedding_lift: f64,
    /// Simulated time per case (s). Default 30 (the motion from 3 s with a 2-s ramp, the analysis window
    /// from 8 s: 12 cycles at 0.6 f_St0); 1.5 with --quick.
    #[arg(long)]
    end: Option<f64>,
    /// Reference lock-in boundaries (default docs/data/lockin_reference.csv, if it exists).
    #[arg(long)]
    reference: Option<PathBuf>,
    /// The base scene: a tunnel scene whose first body the study moves (default cases/oscillating.ron).
    #[arg(long, value_name = "FILE")]
    scene: Option<PathBuf>,
    /// Extra scene overrides for every case, as for `mps-driver run --set PATH=VALUE` (repeatable).
    #[arg(long = "set", value_name = "PATH=VALUE")]
    set: Vec<String>,
    #[command(flatten)]
    batch: batch::BatchArgs,
    #[command(flatten)]
    slurm: launch::SlurmArgs,
    /// Results folder (default results/lockin/dRES).
    #[arg(long)]
    out: Option<PathBuf>,
}

/// One case: its frequency ratio and run folder.
struct Case {
    frequency_ratio: f64,
    dir: PathBuf,
}

/// `cargo xtask lockin`.
pub(crate) fn lockin(args: LockinArgs) -> Result<()> {
    let resolution = args.resolution.unwrap_or(if args.quick { 5.0 } else { 10.0 });
    let ratios = if !args.frequency_ratio.is_empty() {
        args.frequency_ratio.clone()
    } else if args.quick {
        vec![0.6, 1.0]
    } else {
        vec![0.6, 0.8, 0.9, 1.0, 1.1, 1.2, 1.4]
    };
    anyhow::ensure!(
        args.shedding_frequency.is_finite() && args.shedding_frequency > 0.0,
        "--shedding-frequency {} must be a positive frequency in Hz",
        args.shedding_frequency
    );
    anyhow::ensure!(
        args.shedding_lift.is_finite() && args.shedding_lift > 0.0,
        "--shedding-lift {} must be a positive lift coefficient amplitude",
        args.shedding_lift
    );
    let end = args.end.unwrap_or(if args.quick { 1.5 } else { 30.0 });
    let out = runner::results_folder(args.out.as_deref(), &format!("results/lockin/d{resolution}"))?;
    let study =
        MotionStudy::new(args.scene.as_deref(), "cases/oscillating.ron", &out, resolution, end, &args.set)?;
    let (phase, start, ramp) = match study.base_motion()? {
        BodyMotionSpec::Harmonic { phase, start, ramp, .. } => (*phase, *start, *ramp),
        _ => (0.0, 3.0, 2.0),
    };
    let (start, ramp) = if args.quick { (0.3, 0.2) } else { (start, ramp) };
    let mut cases = Vec::new();
    let mut runs = Vec::new();
    for &r in &ratios {
        let motion = BodyMotionSpec::Harmonic {
            amplitude: args.amplitude,
            frequency: r * args.shedding_frequency,
            phase,
            direction: MotionAxis::Transverse,
            start,
            ramp,
            shedding_lift: Some(args.shedding_lift),
        };
        let name = format!("lockin-f{}", label(r));
        let run = study.case(&name, &format!("f{}", label(r)), format!("f/f_St0 {r}"), motion)?;
        cases.push(Case { frequency_ratio: r, dir: run.dir.clone() });
        runs.push(run);
    }
    eprintln!(
        "lockin: D/dp = {resolution}, A/D = {}, f_St0 = {} Hz, {end} s each",
        args.amplitude, args.shedding_frequency
    );
    let kind = mps_driver::study::StudyKind::LockIn {
        resolution,
        end,
        amplitude: args.amplitude,
        shedding_frequency: args.shedding_frequency,
        shedding_lift: Some(args.shedding_lift),
        frequency_ratio: ratios,
    };
    let reference = args.reference.clone();
    let settings = Settings {
        amplitude: args.amplitude,
        shedding_frequency: args.shedding_frequency,
        shedding_lift: Some(args.shedding_lift),
    };
    launch::run_study(&out, kind, &runs, &args.batch, &args.slurm, "lockin", || {
        collect(&cases, &out, &settings, reference.as_deref())
    })
}

/// The study's amplitude, `f_St0` and the fixed cylinder's lift amplitude, for the tables, the verdict and
/// the reference rows.
pub(crate) struct Settings {
    pub(crate) amplitude: f64,
    pub(crate) shedding_frequency: f64,
    pub(crate) shedding_lift: Option<f64>,
}

/// `cargo xtask collect` of a lock-in study.
pub(crate) fn collect_study(
    dir: &Path,
    frequency_ratio: &[f64],
    settings: Settings,
    cases: &[mps_driver::study::StudyCase],
) -> Result<()> {
    anyhow::ensure!(
        frequency_ratio.len() == cases.len(),
        "{}: {} frequency ratios for {} cases",
        dir.display(),
        frequency_ratio.len(),
        cases.len()
    );
    let cases: Vec<Case> = frequency_ratio
        .iter()
        .zip(cases)
        .map(|(&r, c)| Case { frequency_ratio: r, dir: dir.join(&c.dir) })
        .collect();
    collect(&cases, dir, &settings, None)
}

/// One row of `lockin.csv` (and `lockin.md`); empty cells are figures a run did not reach.
#[derive(Debug, serde::Serialize, serde::Deserialize)]
struct LockinRow {
    #[serde(serialize_with = "tables::fixed::<3, _>")]
    frequency_ratio: f64,
    #[serde(serialize_with = "tables::fixed::<4, _>")]
    forcing_frequency: f64,
    #[serde(serialize_with = "tables::fixed_or_empty::<4, _>")]
    forced_lift_amplitude: Option<f64>,
    #[serde(serialize_with = "tables::fixed_or_empty::<4, _>")]
    wake_frequency: Option<f64>,
    #[serde(serialize_with = "tables::fixed_or_empty::<4, _>")]
    wake_frequency_ratio: Option<f64>,
    #[serde(serialize_with = "tables::fixed_or_empty::<3, _>")]
    wake_peak_ratio: Option<f64>,
    /// The wake peak's amplitude over the fixed cylinder's lift amplitude.
    #[serde(default, serialize_with = "tables::fixed_or_empty::<3, _>")]
    wake_to_natural: Option<f64>,
    locked_in: String,
    #[serde(serialize_with = "tables::fixed_or_empty::<4, _>")]
    cd_mean: Option<f64>,
    #[serde(serialize_with = "tables::fixed_or_empty::<4, _>")]
    cl_rms: Option<f64>,
    steps: u64,
    #[serde(serialize_with = "tables::fixed::<2, _>")]
    simulated_time: f64,
    #[serde(serialize_with = "tables::fixed::<1, _>")]
    wall_seconds: f64,
    status: String,
}

impl LockinRow {
    const HEADER: [&str; 14] = [
        "frequency_ratio",
        "forcing_frequency",
        "forced_lift_amplitude",
        "wake_frequency",
        "wake_frequency_ratio",
        "wake_peak_ratio",
        "wake_to_natural",
        "locked_in",
        "cd_mean",
        "cl_rms",
        "steps",
        "simulated_time",
        "wall_seconds",
        "status",
    ];
}

/// A published lock-in band at one amplitude (a row of the reference file).
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
pub(crate) struct LockinReference {
    source: String,
    amplitude_over_d: f64,
    reynolds: f64,
    frequency_ratio_low: f64,
    frequency_ratio_high: f64,
    how: crate::viv::How,
}

/// Gathers every case's `summary.json` into `lockin.csv`, `lockin.md` and the plot.
fn collect(cases: &[Case], out: &Path, settings: &Settings, reference: Option<&Path>) -> Result<()> {
    let mut rows = Vec::new();
    for case in cases {
        let forcing_frequency = case.frequency_ratio * settings.shedding_frequency;
        let Some(s) = read_summary(&case.dir) else {
            eprintln!(
                "lockin: f/f_St0 {}: missing summary.json in {}",
                case.frequency_ratio,
                case.dir.display()
            );
            continue;
        };
        let motion = s.metrics.cylinder().and_then(|c| c.bodies.first()).and_then(|b| b.motion.as_ref());
        let wake = motion.and_then(|m| m.wake_peak);
        // The summary's own reading where the case's scene gave the fixed lift (studies since session 22),
        // else the study's.
        let wake_to_natural = wake.and_then(|w| {
            w.ratio_to_natural.or_else(|| settings.shedding_lift.map(|natural| w.amplitude / natural))
        });
        let k = runner::cylinder_coefficients(&s);
        if !s.status.is_ok() {
            eprintln!("lockin: f/f_St0 {}: {}", case.frequency_ratio, s.status);
        }
        rows.push(LockinRow {
            frequency_ratio: case.frequency_ratio,
            forcing_frequency,
            forced_lift_amplitude: motion.and_then(|m| m.forced_lift_amplitude),
            wake_frequency: wake.map(|w| w.frequency),
            wake_frequency_ratio: wake.map(|w| w.frequency / settings.shedding_frequency),
            wake_peak_ratio: wake.map(|w| w.ratio_to_forced),
            wake_to_natural,
            locked_in: verdict(motion.and_then(|m| m.locked_in), wake_to_natural),
            cd_mean: k.map(|k| k.cd_mean),
            cl_rms: k.and_then(|k| k.cl_rms),
            steps: s.steps,
            simulated_time: s.simulated_time,
            wall_seconds: s.wall_seconds,
            status: s.status.to_string().replace(',', ";"),
        });
    }
    let default = crate::workspace_root().join("docs/data/lockin_reference.csv");
    let path = reference.map(Path::to_path_buf).or_else(|| default.exists().then_some(default));
    let all: Vec<LockinReference> = match &path {
        Some(p) => crate::viv::read_reference_csv(p)?,
        None => Vec::new(),
    };
    let matching: Vec<LockinReference> = all
        .into_iter()
        .filter(|r| (r.amplitude_over_d - settings.amplitude).abs() <= AMPLITUDE_TOLERANCE)
        .collect();
    let natural = settings.shedding_lift.map_or_else(
        || "no fixed-cylinder lift given".to_string(),
        |l| {
            format!(
                "and below {} of the fixed cylinder's lift amplitude {l}",
                mps_analysis::LOCK_IN_THRESHOLD
            )
        },
    );
    let mut md = format!(
        "A/D = {}, f_St0 = {} Hz. Lock-in: the largest lift peak apart from the forcing and its harmonics is \
         below {} of the forced peak (mps_analysis::LOCK_IN_THRESHOLD; the summary's `locked_in`) {natural}.\n\n\
         | f / f_St0 | forcing Hz | forced Cl amplitude | wake peak Hz | wake f / f_St0 | wake / forced | wake / fixed lift | locked in | Cd mean | Cl rms | steps | simulated s | wall s | status |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
        settings.amplitude,
        settings.shedding_frequency,
        mps_analysis::LOCK_IN_THRESHOLD
    );
    for row in &rows {
        md.push_str(&tables::markdown_line(&tables::cells(row)?));
    }
    md.push_str(&reference_section(&matching, path.as_deref(), settings.amplitude));
    tables::write(&out.join("lockin.csv"), &tables::csv_bytes(&LockinRow::HEADER, &rows)?)?;
    tables::write(&out.join("lockin.md"), md.as_bytes())?;
    eprintln!("lockin: wrote {} and {}", out.join("lockin.csv").display(), out.join("lockin.md").display());
    draw_files(&rows, &matching, out)
}

/// The study's lock-in cell: the summary's `locked_in`, overruled when the wake peak holds the threshold's
/// share of the fixed cylinder's lift or more. The cases' scenes give that lift (`shedding_lift`), so the
/// summaries of studies since session 22 already read it and this changes nothing there; a study run
/// before (whose summaries read the wake against the forced peak alone) is corrected on collection.
fn verdict(locked_in: Option<bool>, wake_to_natural: Option<f64>) -> String {
    match locked_in {
        Some(true) if wake_to_natural.is_some_and(|r| r >= mps_analysis::LOCK_IN_THRESHOLD) => {
            "no (wake peak against the fixed lift)".into()
        }
        Some(true) => "yes".into(),
        Some(false) => "no".into(),
        None => String::new(),
    }
}

/// The reference part of `lockin.md`.
fn reference_section(matching: &[LockinReference], path: Option<&Path>, amplitude: f64) -> String {
    let Some(path) = path else {
        return "\nNo reference lock-in boundaries: docs/data/lockin_reference.csv does not exist (see \
                xtask/src/lockin.rs for its format).\n"
            .into();
    };
    if matching.is_empty() {
        return format!(
            "\nNo reference row of {} is within {AMPLITUDE_TOLERANCE} of A/D = {amplitude}.\n",
            path.display()
        );
    }
    let mut s = format!(
        "\nReference lock-in bands ({}, rows within {AMPLITUDE_TOLERANCE} of A/D = {amplitude}):\n\n\
         | source | A/D | Re | f / f_St0 low | f / f_St0 high | how |\n|---|---|---|---|---|---|\n",
        path.display()
    );
    for r in matching {
        s.push_str(&format!(
            "| {} | {} | {} | {} | {} | {:?} |\n",
            r.source, r.amplitude_over_d, r.reynolds, r.frequency_ratio_low, r.frequency_ratio_high, r.how
        ));
    }
    s
}

const WIDTH: u32 = 1100;
const HEIGHT: u32 = 600;

/// `lockin.svg` and `lockin.png`.
fn draw_files(rows: &[LockinRow], reference: &[LockinReference], out: &Path) -> Result<()> {
    plot::register_fonts();
    let svg = out.join("lockin.svg");
    let png = out.join("lockin.png");
    {
        let root = SVGBackend::new(&svg, (WIDTH, HEIGHT)).into_drawing_area();
        draw(&root, rows, reference)?;
        root.present().map_err(|e| anyhow!("{e}")).with_context(|| format!("writing {}", svg.display()))?;
    }
    let root = BitMapBackend::new(&png, (WIDTH, HEIGHT)).into_drawing_area();
    draw(&root, rows, reference)?;
    root.present().map_err(|e| anyhow!("{e}")).with_context(|| format!("writing {}", png.display()))?;
    Ok(())
}

/// The wake peak's ratio to the forced peak against `f / f_St0`: filled markers locked, hollow unlocked,
/// the threshold as a dashed line, reference bands shaded.
fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    rows: &[LockinRow],
    reference: &[LockinReference],
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let e = |err: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("plotting failed: {err}");
    root.fill(&WHITE).map_err(e)?;
    let (main, foot) = root.split_vertically(HEIGHT - 46);
    let x_max = rows.iter().map(|r| r.frequency_ratio).fold(1.5f64, f64::max) + 0.1;
    let y_max = rows.iter().filter_map(|r| r.wake_peak_ratio).fold(1.0f64, f64::max) * 1.1;
    let mut chart = ChartBuilder::on(&main)
        .caption("Wake peak / forced peak of the lift spectrum against f / f_St0", ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(56)
        .build_cartesian_2d(0.0..x_max, 0.0..y_max)
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc("f / f_St0")
        .y_desc("wake / forced")
        .axis_desc_style(("sans-serif", 16))
        .label_style(("sans-serif", 14))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(e)?;
    let band = RGBColor(255, 200, 120).mix(0.35);
    for r in reference {
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(r.frequency_ratio_low, 0.0), (r.frequency_ratio_high, y_max)],
                band.filled(),
            )))
            .map_err(e)?;
    }
    let t = mps_analysis::LOCK_IN_THRESHOLD;
    let grey = RGBColor(120, 120, 120);
    chart
        .draw_series(DashedLineSeries::new(vec![(0.0, t), (x_max, t)], 6, 4, grey.stroke_width(1)))
        .map_err(e)?;
    let blue = RGBColor(31, 119, 180);
    for r in rows {
        let Some(v) = r.wake_peak_ratio.filter(|v| v.is_finite()) else { continue };
        let style = if r.locked_in == "yes" { blue.filled() } else { blue.stroke_width(2) };
        chart.draw_series(std::iter::once(Circle::new((r.frequency_ratio, v), 6, style))).map_err(e)?;
    }
    let note = if reference.is_empty() {
        "MPS, Re = 100. Filled: locked in (below the dashed line, and below it against the fixed lift). \
         No reference band (docs/data/lockin_reference.csv absent or no row at this A/D)."
    } else {
        "MPS, Re = 100. Filled: locked in (below the dashed line, and below it against the fixed lift). \
         Shaded: reference lock-in bands at this A/D (lockin.md lists them)."
    };
    foot.draw(&Text::new(note, (14, 14), ("sans-serif", 14))).map_err(e)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_header_names_the_row_fields() {
        let row = LockinRow {
            frequency_ratio: 0.6,
            forcing_frequency: 0.3384,
            forced_lift_amplitude: Some(0.23),
            wake_frequency: Some(0.52),
            wake_frequency_ratio: Some(0.92),
            wake_peak_ratio: Some(0.62),
            wake_to_natural: Some(0.61),
            locked_in: "no".into(),
            cd_mean: None,
            cl_rms: None,
            steps: 1,
            simulated_time: 1.0,
            wall_seconds: 1.0,
            status: "ok".into(),
        };
        let mut w = csv::Writer::from_writer(Vec::new());
        w.serialize(&row).unwrap();
        let text = String::from_utf8(w.into_inner().unwrap()).unwrap();
        assert_eq!(text.lines().next().unwrap(), LockinRow::HEADER.join(","));
        assert_eq!(tables::cells(&row).unwrap()[5], "0.620");
    }

    /// The 1.4 f_St0 case of session 21: a wake peak at 0.12 of the forced peak (which holds the inertial
    /// reaction) but 0.61 of the fixed cylinder's lift is not lock-in; 0.16 of that lift is.
    #[test]
    fn a_wake_peak_as_large_as_the_fixed_lift_is_not_lock_in() {
        assert_eq!(verdict(Some(true), Some(0.61)), "no (wake peak against the fixed lift)");
        assert_eq!(verdict(Some(true), Some(0.16)), "yes");
        assert_eq!(verdict(Some(true), None), "yes");
        assert_eq!(verdict(Some(false), Some(0.1)), "no");
        assert_eq!(verdict(None, None), "");
    }

    #[test]
    fn reference_bands_read_and_match_the_amplitude() {
        let dir = std::env::temp_dir().join(format!("xtask-lockin-ref-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("lockin_reference.csv");
        // Synthetic rows (not published data): one at the study's amplitude, one far from it.
        std::fs::write(
            &file,
            "source,amplitude_over_d,reynolds,frequency_ratio_low,frequency_ratio_high,how\n\
             synthetic A,0.25,100,0.8,1.1,table\nsynthetic B,0.5,100,0.7,1.3,plot\n",
        )
        .unwrap();
        let rows: Vec<LockinReference> = crate::viv::read_reference_csv(&file).unwrap();
        assert_eq!(rows.len(), 2);
        let text = reference_section(&rows[..1], Some(&file), 0.25);
        assert!(text.contains("| synthetic A | 0.25 | 100 | 0.8 | 1.1 | Table |"), "{text}");
        assert!(reference_section(&[], Some(&file), 0.25).contains("No reference row"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
