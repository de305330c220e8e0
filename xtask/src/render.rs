//! `cargo xtask render DIR`: PNG pictures of a run's output folder.
//!
//! What it is for: looking at a run without ParaView, and figures for reports. From the frames of
//! `DIR/particles.pvd` (written with `--set output.frames_every=N`) it draws the particles coloured by
//! speed, pressure and vorticity (seed paper, Fig. 7), and streamlines of the instantaneous or mean velocity
//! near the body (Fig. 10); from `DIR/forces.csv` it draws the drag and lift coefficients, raw and
//! zero-phase low-pass filtered (Fig. 8).
//!
//! What it is not for: quantitative post-processing (the numbers are in `summary.json`, computed by the
//! driver with `mps-analysis`), 3-D data, or animations (render single frames with `--frame`). Streamlines
//! are drawn from the particle velocities binned onto a regular grid, so they show the flow pattern, not a
//! solution of the discrete equations.
//!
//! Everything is deterministic: the same folder and options give the same pixels. Text uses the DejaVu Sans
//! bundled with the xtask ([`crate::plot::register_fonts`]).

use crate::plot::register_fonts;
use anyhow::{Context, Result, anyhow, bail};
use glam::DVec2;
use mps_analysis::{Shedding, SheddingParams, after_time, lowpass_zero_phase, resample_uniform, shedding};
use mps_io::{Frame, read_pvd, read_vtp};
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use serde_json::Value;
use std::collections::VecDeque;
use std::path::{Path, PathBuf};

/// First body id: ids 0-3 are the tunnel and tank walls (`mps_geometry::ids::FIRST_BODY`).
const FIRST_BODY: f64 = 4.0;
/// `kind` of fluid particles in the frames.
const KIND_FLUID: f64 = 0.0;
/// `kind` of wall particles in the frames.
const KIND_WALL: f64 = 1.0;

/// Height of the title strip of every picture, a title line and a smaller subtitle line (px).
const TITLE_H: u32 = 84;
/// Margin around the plot (px).
const MARGIN: u32 = 18;
/// Width of the y-axis label area (px).
const LEFT: u32 = 78;
/// Height of the x-axis label area (px).
const BOTTOM: u32 = 62;
/// Width of the colour-bar strip on the right (px).
const BAR_W: u32 = 150;
/// Font sizes (px): title, axis descriptions, tick labels.
const FONT_TITLE: u32 = 26;
const FONT_DESC: u32 = 21;
const FONT_TICK: u32 = 17;

/// The pictures `render` can draw.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, clap::ValueEnum)]
pub(crate) enum Picture {
    /// `speed.png`: particles coloured by the speed |u|.
    Speed,
    /// `pressure.png`: particles coloured by the pressure relative to the free-stream probe.
    Pressure,
    /// `vorticity.png`: particles coloured by the vorticity (needs the `vorticity` point array).
    Vorticity,
    /// `streamlines.png`: evenly spaced streamlines of the (mean) velocity near the body.
    Streamlines,
    /// `forces.png`: drag and lift coefficients against time, raw and filtered.
    Forces,
}

impl Picture {
    const ALL: [Picture; 5] =
        [Picture::Speed, Picture::Pressure, Picture::Vorticity, Picture::Streamlines, Picture::Forces];

    fn file_name(self) -> &'static str {
        match self {
            Picture::Speed => "speed.png",
            Picture::Pressure => "pressure.png",
            Picture::Vorticity => "vorticity.png",
            Picture::Streamlines => "streamlines.png",
            Picture::Forces => "forces.png",
        }
    }
}

/// A rectangle of the plane, `[x0, x1] x [y0, y1]` (m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Window {
    /// Left edge.
    pub x0: f64,
    /// Right edge.
    pub x1: f64,
    /// Bottom edge.
    pub y0: f64,
    /// Top edge.
    pub y1: f64,
}

impl Window {
    fn width(&self) -> f64 {
        self.x1 - self.x0
    }

    fn height(&self) -> f64 {
        self.y1 - self.y0
    }

    fn contains(&self, p: DVec2) -> bool {
        p.x >= self.x0 && p.x <= self.x1 && p.y >= self.y0 && p.y <= self.y1
    }

    fn grown(&self, d: f64) -> Window {
        Window { x0: self.x0 - d, x1: self.x1 + d, y0: self.y0 - d, y1: self.y1 + d }
    }

    /// The part of `self` inside `other`, or `self` if they do not overlap.
    fn clipped_to(&self, other: &Window) -> Window {
        let w = Window {
            x0: self.x0.max(other.x0),
            x1: self.x1.min(other.x1),
            y0: self.y0.max(other.y0),
            y1: self.y1.min(other.y1),
        };
        if w.x1 > w.x0 && w.y1 > w.y0 { w } else { *self }
    }
}

/// Parses `xmin,xmax,ymin,ymax`.
fn parse_window(s: &str) -> Result<Window, String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|t| t.trim().parse::<f64>().map_err(|_| format!("{t:?} is not a number")))
        .collect::<Result<_, _>>()?;
    let [x0, x1, y0, y1] = v[..] else {
        return Err(format!("expected 4 numbers xmin,xmax,ymin,ymax, got {}", v.len()));
    };
    if !(v.iter().all(|x| x.is_finite()) && x1 > x0 && y1 > y0) {
        return Err("need finite numbers with xmin < xmax and ymin < ymax".into());
    }
    Ok(Window { x0, x1, y0, y1 })
}

/// Which frame of the collection to draw.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum FrameChoice {
    /// The last frame listed.
    Last,
    /// The frame at this position in the collection (0 = first).
    Index(usize),
}

fn parse_frame_choice(s: &str) -> Result<FrameChoice, String> {
    match s {
        "last" => Ok(FrameChoice::Last),
        _ => s.parse().map(FrameChoice::Index).map_err(|_| format!("{s:?} is neither `last` nor an index")),
    }
}

/// Options of `cargo xtask render`.
#[derive(clap::Args, Debug)]
pub(crate) struct RenderArgs {
    /// Run folder: the --out folder of `mps-driver run`.
    dir: PathBuf,
    /// Frame to draw: its position in the collection (0 = first) or `last`.
    #[arg(long, default_value = "last", value_parser = parse_frame_choice)]
    frame: FrameChoice,
    /// Folder for the PNG files (default DIR/pictures).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Pictures to draw, comma-separated (default: every one the data allows).
    #[arg(long, value_enum, value_delimiter = ',')]
    what: Vec<Picture>,
    /// Window xmin,xmax,ymin,ymax (m) of the particle and streamline pictures. Default: the whole domain
    /// for the particle pictures, [-2D, 8D] x [-3D, 3D] around the body for the streamlines.
    #[arg(long, value_parser = parse_window, allow_hyphen_values = true)]
    window: Option<Window>,
    /// Streamlines of the velocity averaged over the last --mean-frames frames up to --frame, instead of
    /// the velocity of that frame alone.
    #[arg(long)]
    mean: bool,
    /// Number of frames averaged with --mean.
    #[arg(long, default_value_t = 20)]
    mean_frames: usize,
    /// Low-pass cutoff (Hz) of the filtered forces. Default: summary.json metrics.lift_filter_cutoff_hz,
    /// else twice the shedding frequency (summary.json metrics.strouhal, or estimated from the lift), else
    /// U / D.
    #[arg(long)]
    cutoff: Option<f64>,
    /// Collection file in DIR (a resumed run also writes particles-from-STEP.pvd).
    #[arg(long, default_value = "particles.pvd")]
    pvd: String,
    /// Width of the pictures (px); the height of the particle pictures follows from the window.
    #[arg(long, default_value_t = 1600)]
    width: u32,
}

/// What is known about the run from `scene.ron` and `summary.json` (each optional).
#[derive(Clone, Debug, Default)]
struct RunInfo {
    name: String,
    spacing: Option<f64>,
    diameter: Option<f64>,
    velocity: Option<f64>,
    summary: Option<Value>,
}

impl RunInfo {
    fn read(dir: &Path) -> Self {
        let scene = std::fs::read_to_string(dir.join("scene.ron")).unwrap_or_default();
        let summary = std::fs::read_to_string(dir.join("summary.json"))
            .ok()
            .and_then(|text| serde_json::from_str::<Value>(&text).ok());
        let name = ron_value(&scene, "name")
            .map(|v| v.trim_matches('"').to_owned())
            .or_else(|| dir.file_name().map(|n| n.to_string_lossy().into_owned()))
            .unwrap_or_default();
        let number = |key| ron_value(&scene, key).and_then(|v| v.parse::<f64>().ok()).filter(|v| *v > 0.0);
        RunInfo {
            name,
            spacing: number("spacing"),
            diameter: number("diameter"),
            velocity: number("velocity"),
            summary,
        }
    }

    /// A number from `summary.json`'s `metrics`.
    fn metric(&self, key: &str) -> Option<f64> {
        self.summary.as_ref()?.get("metrics")?.get(key)?.as_f64()
    }
}

/// The value of the first `key: value,` line of a RON document (the first occurrence in document order,
/// which for the scene's `velocity` and `diameter` is the cylinder's). A light scan, not a RON parser.
fn ron_value<'a>(text: &'a str, key: &str) -> Option<&'a str> {
    text.lines().find_map(|line| {
        let rest = line.trim_start().strip_prefix(key)?.strip_prefix(':')?;
        let value = rest.trim().trim_end_matches(',').trim();
        (!value.is_empty()).then_some(value)
    })
}

/// Runs `cargo xtask render`.
pub(crate) fn render(args: RenderArgs) -> Result<()> {
    register_fonts();
    let dir = &args.dir;
    if !dir.is_dir() {
        bail!("run folder {} does not exist: pass the --out folder of an mps-driver run", dir.display());
    }
    if args.width < 400 {
        bail!("--width {} is too small for legible labels: use at least 400 px", args.width);
    }
    let info = RunInfo::read(dir);
    let pvd = dir.join(&args.pvd);
    let entries = if pvd.is_file() {
        read_pvd(&pvd).with_context(|| format!("reading the frame collection {}", pvd.display()))?
    } else {
        Vec::new()
    };
    let forces_path = dir.join("forces.csv");
    let explicit = !args.what.is_empty();
    let mut wanted: Vec<Picture> = if explicit { args.what.clone() } else { Picture::ALL.to_vec() };
    wanted.sort();
    wanted.dedup();

    let no_frames = format!(
        "no frames in {} ({} {}): run with --set output.frames_every=50 to write frames, or pick another \
         collection with --pvd",
        dir.display(),
        pvd.display(),
        if pvd.is_file() { "lists no frame" } else { "does not exist" }
    );
    if entries.is_empty() && wanted.iter().any(|&p| p != Picture::Forces) {
        if explicit {
            bail!("{no_frames}");
        }
        eprintln!("render: {no_frames}; drawing the forces only");
        wanted.retain(|&p| p == Picture::Forces);
    }
    if wanted.contains(&Picture::Forces) && !forces_path.is_file() {
        let msg = format!(
            "no forces.csv in {}: only scenes with bodies (the cylinder) write the force series",
            dir.display()
        );
        if explicit {
            bail!("{msg}");
        }
        eprintln!("render: {msg}; no forces picture");
        wanted.retain(|&p| p != Picture::Forces);
    }
    if wanted.is_empty() {
        bail!("nothing to render in {}: no frames and no forces.csv", dir.display());
    }

    let out = args.out.clone().unwrap_or_else(|| dir.join("pictures"));
    std::fs::create_dir_all(&out)
        .with_context(|| format!("cannot create the output folder {}", out.display()))?;
    let forces = if forces_path.is_file() { Some(read_forces(&forces_path)?) } else { None };

    let needs_frame = wanted.iter().any(|&p| p != Picture::Forces);
    if needs_frame {
        let index = match args.frame {
            FrameChoice::Last => entries.len() - 1,
            FrameChoice::Index(i) if i < entries.len() => i,
            FrameChoice::Index(i) => bail!(
                "--frame {i} is out of range: {} lists {} frames (0 to {})",
                pvd.display(),
                entries.len(),
                entries.len() - 1
            ),
        };
        let (_, path) = &entries[index];
        let frame = read_vtp(path).with_context(|| format!("reading frame {index} ({})", path.display()))?;
        if frame.is_empty() {
            bail!("frame {} has no particles", path.display());
        }
        for name in ["kind", "body_id", "pressure"] {
            if frame.scalar(name).is_none() {
                bail!(
                    "frame {} has no `{name}` point array: it was not written by mps-driver",
                    path.display()
                );
            }
        }
        if wanted.contains(&Picture::Vorticity) && frame.scalar("vorticity").is_none() {
            let msg = format!(
                "frame {} has no `vorticity` point array (written by an older mps-driver): rerun with the \
                 current driver",
                path.display()
            );
            if explicit {
                bail!("{msg}, or leave vorticity out of --what");
            }
            eprintln!("render: {msg}; no vorticity picture");
            wanted.retain(|&p| p != Picture::Vorticity);
        }
        let spacing = info.spacing.unwrap_or_else(|| estimate_spacing(&frame));
        let ctx = FrameContext { frame: &frame, spacing, info: &info, index };
        for &picture in &wanted {
            let target = out.join(picture.file_name());
            match picture {
                Picture::Speed | Picture::Pressure | Picture::Vorticity => {
                    let window = args.window.unwrap_or_else(|| domain_window(&frame, spacing));
                    let spec = field_spec(picture, &ctx, forces.as_ref())?;
                    let body = find_body(&frame, spacing, info.diameter);
                    draw_field(&target, &frame, spacing, &window, &spec, body, args.width)?;
                }
                Picture::Streamlines => {
                    let first =
                        if args.mean { (index + 1).saturating_sub(args.mean_frames.max(1)) } else { index };
                    let mut frames = Vec::with_capacity(index + 1 - first);
                    for (k, (_, p)) in entries.iter().enumerate().take(index).skip(first) {
                        frames.push(
                            read_vtp(p).with_context(|| format!("reading frame {k} ({})", p.display()))?,
                        );
                    }
                    frames.push(frame.clone());
                    draw_streamline_picture(&target, &frames, &ctx, args.window, args.mean, args.width)?;
                }
                Picture::Forces => continue,
            }
            println!("{}", target.display());
        }
    }
    if wanted.contains(&Picture::Forces)
        && let Some(series) = &forces
    {
        let cutoff = choose_cutoff(args.cutoff, &info, series)?;
        let target = out.join(Picture::Forces.file_name());
        draw_forces(&target, series, &cutoff, &info, args.width)?;
        println!("{}", target.display());
    }
    Ok(())
}

/// The frame being drawn and what is known about its run.
struct FrameContext<'a> {
    frame: &'a Frame,
    spacing: f64,
    info: &'a RunInfo,
    index: usize,
}

/// Particle spacing guessed from the particle count and the bounding box, for runs without `scene.ron`.
fn estimate_spacing(frame: &Frame) -> f64 {
    let w = bounding_box(frame.position.iter().copied());
    (w.width() * w.height() / frame.len() as f64).sqrt().max(f64::MIN_POSITIVE)
}

fn bounding_box(points: impl Iterator<Item = DVec2>) -> Window {
    let mut w = Window { x0: f64::INFINITY, x1: f64::NEG_INFINITY, y0: f64::INFINITY, y1: f64::NEG_INFINITY };
    for p in points {
        w.x0 = w.x0.min(p.x);
        w.x1 = w.x1.max(p.x);
        w.y0 = w.y0.min(p.y);
        w.y1 = w.y1.max(p.y);
    }
    w
}

/// Every particle, with half a spacing around.
fn domain_window(frame: &Frame, spacing: f64) -> Window {
    bounding_box(frame.position.iter().copied()).grown(0.5 * spacing)
}

/// A body as a disc: the centroid of its particles and the largest distance of its wall particles plus
/// half a spacing.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Body {
    /// Centre (m).
    pub centre: DVec2,
    /// Radius (m).
    pub radius: f64,
}

/// The first body of the frame (the particles with the lowest `body_id` >= 4), if any, with the radius
/// `diameter / 2` if the scene's diameter is known.
fn find_body(frame: &Frame, spacing: f64, diameter: Option<f64>) -> Option<Body> {
    let body = frame.scalar("body_id")?;
    let kind = frame.scalar("kind")?;
    let id = body.iter().copied().filter(|&b| b >= FIRST_BODY).fold(f64::INFINITY, f64::min);
    if !id.is_finite() {
        return None;
    }
    let members: Vec<usize> = (0..frame.len()).filter(|&k| body[k] == id).collect();
    let centre = members.iter().map(|&k| frame.position[k]).sum::<DVec2>() / members.len() as f64;
    let radius = members
        .iter()
        .filter(|&&k| kind[k] == KIND_WALL)
        .map(|&k| frame.position[k].distance(centre))
        .fold(0.0, f64::max);
    Some(Body { centre, radius: diameter.map_or(radius + 0.5 * spacing, |d| 0.5 * d) })
}

// ---------------------------------------------------------------------------------------------------------
// Colour maps and ranges

/// A colour map: colours at evenly spaced stops, interpolated linearly in RGB.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum ColourMap {
    /// matplotlib's viridis (sequential, perceptually uniform).
    Viridis,
    /// ColorBrewer RdBu reversed: blue (low), white (0 of a symmetric range), red (high).
    Diverging,
    /// ColorBrewer Blues cut at mid blue: a light sequential map under black lines.
    LightBlues,
}

const VIRIDIS: [(u8, u8, u8); 11] = [
    (68, 1, 84),
    (72, 36, 117),
    (65, 68, 135),
    (53, 95, 141),
    (42, 120, 142),
    (33, 145, 140),
    (34, 168, 132),
    (68, 191, 112),
    (122, 209, 81),
    (189, 223, 38),
    (253, 231, 37),
];
const RD_BU_R: [(u8, u8, u8); 11] = [
    (5, 48, 97),
    (33, 102, 172),
    (67, 147, 195),
    (146, 197, 222),
    (209, 229, 240),
    (247, 247, 247),
    (253, 219, 199),
    (244, 165, 130),
    (214, 96, 77),
    (178, 24, 43),
    (103, 0, 31),
];
const LIGHT_BLUES: [(u8, u8, u8); 6] =
    [(255, 255, 255), (222, 235, 247), (198, 219, 239), (158, 202, 225), (107, 174, 214), (66, 146, 198)];

impl ColourMap {
    /// Colour at `t` in `[0, 1]` (clamped; NaN gives the low end).
    pub(crate) fn at(self, t: f64) -> RGBColor {
        let stops: &[(u8, u8, u8)] = match self {
            ColourMap::Viridis => &VIRIDIS,
            ColourMap::Diverging => &RD_BU_R,
            ColourMap::LightBlues => &LIGHT_BLUES,
        };
        let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
        let s = t * (stops.len() - 1) as f64;
        let i = (s.floor() as usize).min(stops.len() - 2);
        let f = s - i as f64;
        let mix = |a: u8, b: u8| (f64::from(a) + f * (f64::from(b) - f64::from(a))).round() as u8;
        let (a, b) = (stops[i], stops[i + 1]);
        RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
    }
}

/// The `q`-quantile (`q` in `[0, 1]`, nearest rank) of the finite `values`; `None` if there are none.
fn quantile(values: impl Iterator<Item = f64>, q: f64) -> Option<f64> {
    let mut v: Vec<f64> = values.filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    Some(v[((q * (v.len() - 1) as f64).round() as usize).min(v.len() - 1)])
}

/// `[-a, a]` with `a` the larger magnitude of the 2nd and 98th percentiles, so that a few extreme values
/// (MPS pressure noise, wall vorticity) do not wash out the picture.
fn symmetric_range(values: impl Iterator<Item = f64> + Clone) -> (f64, f64) {
    let lo = quantile(values.clone(), 0.02).unwrap_or(-1.0);
    let hi = quantile(values, 0.98).unwrap_or(1.0);
    let a = lo.abs().max(hi.abs());
    let a = if a > 0.0 { a } else { 1.0 };
    (-a, a)
}

/// `v` rounded to three significant digits.
fn significant(v: f64) -> f64 {
    if v == 0.0 || !v.is_finite() {
        return v;
    }
    let scale = 10f64.powi(2 - v.abs().log10().floor() as i32);
    (v * scale).round() / scale
}

/// A tick label: the value with at most six decimals and no trailing zeros (`2`, `0.5`, `-1.25`), so the
/// label shows exactly as many digits as the tick step plotters chose.
fn tick(v: &f64) -> String {
    let s = format!("{v:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".to_owned() } else { s.to_owned() }
}

/// Plotters' errors borrow the backend error type; turn them into anyhow errors that name the file.
fn plot_err<E: std::fmt::Display>(path: &Path) -> impl Fn(E) -> anyhow::Error + '_ {
    move |e| anyhow!("drawing {} failed: {e}", path.display())
}

// ---------------------------------------------------------------------------------------------------------
// Map pictures (particles, streamlines): layout, axes and colour bar

type MapChart<'a, 'b> = ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Where the plot of a map picture landed: image size and the pixel rectangle of the window.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct PlotGeometry {
    /// Image size (px).
    pub size: (u32, u32),
    /// The data window.
    pub window: Window,
    /// Pixel columns of the plot, `x0..x1` (left edge to right edge).
    pub px: (i32, i32),
    /// Pixel rows of the plot, `y0..y1` (top edge to bottom edge).
    pub py: (i32, i32),
}

impl PlotGeometry {
    /// Pixel (column, row) of the point `p` of the plane.
    #[cfg(test)]
    pub(crate) fn pixel(&self, p: DVec2) -> (u32, u32) {
        let w = &self.window;
        let fx = (p.x - w.x0) / w.width();
        let fy = (w.y1 - p.y) / w.height();
        let x = f64::from(self.px.0) + fx * f64::from(self.px.1 - self.px.0);
        let y = f64::from(self.py.0) + fy * f64::from(self.py.1 - self.py.0);
        (x.round().max(0.0) as u32, y.round().max(0.0) as u32)
    }
}

/// Image size of a map picture `width` pixels wide whose plot shows `window` at equal x and y scales.
pub(crate) fn map_size(width: u32, window: &Window) -> (u32, u32) {
    let plot_w = width.saturating_sub(LEFT + 2 * MARGIN + BAR_W).max(50);
    let plot_h = (f64::from(plot_w) * window.height() / window.width()).round().clamp(50.0, 20_000.0) as u32;
    (width, TITLE_H + plot_h + 2 * MARGIN + BOTTOM)
}

/// The colour bar of a map picture.
struct ColourBar<'a> {
    label: &'a str,
    range: (f64, f64),
    map: ColourMap,
}

/// Draws a map picture: title and subtitle, equal-scale axes in metres over `window`, `content` in data coordinates
/// and the colour bar; writes the PNG to `path`.
fn map_picture(
    path: &Path,
    window: &Window,
    width: u32,
    title: &str,
    subtitle: &str,
    bar: &ColourBar<'_>,
    content: &mut dyn FnMut(&mut MapChart<'_, '_>) -> Result<()>,
) -> Result<PlotGeometry> {
    let size = map_size(width, window);
    let e = plot_err(path);
    let root = BitMapBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE).map_err(&e)?;
    let (title_area, rest) = root.split_vertically(TITLE_H);
    draw_title(&title_area, title, subtitle, size.0).map_err(&e)?;
    let (main, bar_area) = rest.split_horizontally(size.0 - BAR_W);
    let mut chart = ChartBuilder::on(&main)
        .margin(MARGIN)
        .x_label_area_size(BOTTOM)
        .y_label_area_size(LEFT)
        .build_cartesian_2d(window.x0..window.x1, window.y0..window.y1)
        .map_err(&e)?;
    content(&mut chart)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("x (m)")
        .y_desc("y (m)")
        .axis_desc_style(("sans-serif", FONT_DESC))
        .label_style(("sans-serif", FONT_TICK))
        .x_labels(12)
        .y_labels(8)
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
        .draw()
        .map_err(&e)?;
    let (xr, yr) = chart.plotting_area().get_pixel_range();
    // A frame around the plot (the mesh draws the left and bottom axes only).
    root.draw(&Rectangle::new([(xr.start, yr.start), (xr.end - 1, yr.end - 1)], BLACK.stroke_width(1)))
        .map_err(&e)?;
    draw_colour_bar(&bar_area, bar).map_err(&e)?;
    root.present().map_err(&e)?;
    Ok(PlotGeometry { size, window: *window, px: (xr.start, xr.end), py: (yr.start, yr.end) })
}

/// Draws `title` and, smaller and grey, `subtitle` centred in the title strip `area`.
fn draw_title<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    subtitle: &str,
    width: u32,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let centre = Pos::new(HPos::Center, VPos::Center);
    let style = TextStyle::from(("sans-serif", FONT_TITLE).into_font()).pos(centre);
    area.draw_text(title, &style, (width as i32 / 2, 30))?;
    let grey = RGBColor(80, 80, 80);
    let style = TextStyle::from(("sans-serif", FONT_TICK).into_font()).color(&grey).pos(centre);
    area.draw_text(subtitle, &style, (width as i32 / 2, 64))
}

fn draw_colour_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    bar: &ColourBar<'_>,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let (lo, hi) = bar.range;
    let mut chart = ChartBuilder::on(area)
        .margin_top(MARGIN)
        .margin_bottom(MARGIN + BOTTOM)
        .margin_left(14)
        .margin_right(4)
        .set_label_area_size(LabelAreaPosition::Right, 92)
        .build_cartesian_2d(0.0..1.0, lo..hi)?;
    let n = 256;
    chart.draw_series((0..n).map(|k| {
        let a = lo + (hi - lo) * k as f64 / n as f64;
        let b = lo + (hi - lo) * (k + 1) as f64 / n as f64;
        Rectangle::new([(0.0, a), (1.0, b)], bar.map.at((k as f64 + 0.5) / n as f64).filled())
    }))?;
    chart
        .configure_mesh()
        .disable_x_axis()
        .disable_mesh()
        .y_desc(bar.label)
        .axis_desc_style(("sans-serif", FONT_DESC))
        .label_style(("sans-serif", FONT_TICK))
        .y_labels(8)
        .y_label_formatter(&tick)
        .draw()?;
    let (xr, yr) = chart.plotting_area().get_pixel_range();
    area.draw(&Rectangle::new(
        [
            (xr.start - area.get_base_pixel().0, yr.start - area.get_base_pixel().1),
            (xr.end - 1 - area.get_base_pixel().0, yr.end - 1 - area.get_base_pixel().1),
        ],
        BLACK.stroke_width(1),
    ))?;
    Ok(())
}

/// Colour of a wall or dummy particle: darker for bodies than for the tunnel walls.
fn boundary_colour(body_id: f64) -> RGBColor {
    if body_id >= FIRST_BODY { RGBColor(85, 85, 85) } else { RGBColor(165, 165, 165) }
}

// ---------------------------------------------------------------------------------------------------------
// Particle pictures

/// Side of the square drawn for a particle, in particle spacings: a little more than one, so that the
/// disordered fluid particles leave no white gaps between them.
const PARTICLE_SQUARE: f64 = 1.25;

/// One particle picture: per-particle values of the fluid, their colour range and map, the labels.
pub(crate) struct FieldSpec {
    /// Title of the picture.
    pub title: String,
    /// Subtitle: how the colours were chosen.
    pub subtitle: String,
    /// Label of the colour bar (quantity and unit).
    pub label: String,
    /// One value per particle (only the fluid particles' are used).
    pub values: Vec<f64>,
    /// Colour range; values outside get the end colours.
    pub range: (f64, f64),
    /// Colour map.
    pub map: ColourMap,
}

/// For every particle: whether it is fluid and farther than two spacings from every wall or dummy
/// particle of the tunnel walls (body ids 0-3). The colour ranges are taken over these particles, because
/// the MPS operators are one-sided next to the walls (spurious vorticity at a free-slip wall, say) and those
/// few layers would otherwise set the range.
fn interior_fluid(frame: &Frame, spacing: f64) -> Vec<bool> {
    let kind = frame.scalar("kind").unwrap_or_default();
    let body = frame.scalar("body_id").unwrap_or_default();
    let is_tunnel = |k: usize| kind[k] != KIND_FLUID && (0.0..FIRST_BODY).contains(&body[k]);
    let reach = 2.0 * spacing;
    let bbox = bounding_box(frame.position.iter().copied());
    let nx = (bbox.width() / reach) as usize + 1;
    let ny = (bbox.height() / reach) as usize + 1;
    let cell = |p: DVec2| {
        (((p.x - bbox.x0) / reach) as usize).min(nx - 1)
            + nx * (((p.y - bbox.y0) / reach) as usize).min(ny - 1)
    };
    let mut walls: Vec<Vec<DVec2>> = vec![Vec::new(); nx * ny];
    for k in
        (0..frame.len()).filter(|&k| kind.len() == frame.len() && body.len() == frame.len() && is_tunnel(k))
    {
        walls[cell(frame.position[k])].push(frame.position[k]);
    }
    (0..frame.len())
        .map(|k| {
            if kind.get(k) != Some(&KIND_FLUID) {
                return false;
            }
            let p = frame.position[k];
            let c = cell(p);
            let (ci, cj) = ((c % nx) as isize, (c / nx) as isize);
            !(-1..=1).any(|dj| {
                (-1..=1).any(|di| {
                    let (i, j) = (ci + di, cj + dj);
                    i >= 0
                        && j >= 0
                        && (i as usize) < nx
                        && (j as usize) < ny
                        && walls[j as usize * nx + i as usize].iter().any(|q| q.distance(p) < reach)
                })
            })
        })
        .collect()
}

/// The values, range and labels of a speed, pressure or vorticity picture.
fn field_spec(picture: Picture, ctx: &FrameContext<'_>, forces: Option<&ForceSeries>) -> Result<FieldSpec> {
    let frame = ctx.frame;
    let interior = interior_fluid(frame, ctx.spacing);
    let stats = |values: &[f64]| -> Vec<f64> {
        (0..frame.len()).filter(|&k| interior[k]).map(|k| values[k]).collect()
    };
    let time = format!("t = {:.2} s (frame {})", frame.time, ctx.index);
    let name = &ctx.info.name;
    let walls = "walls and dummies grey (bodies dark)";
    Ok(match picture {
        Picture::Speed => {
            let values: Vec<f64> = frame.velocity.iter().map(|v| v.length()).collect();
            let hi = quantile(stats(&values).into_iter(), 0.995).filter(|&h| h > 0.0).unwrap_or(1.0);
            FieldSpec {
                title: format!("{name}: speed |u|, {time}"),
                subtitle: format!("fluid particles coloured from 0 to the 99.5th percentile of |u|; {walls}"),
                label: "speed |u| (m/s)".into(),
                values,
                range: (0.0, hi),
                map: ColourMap::Viridis,
            }
        }
        Picture::Pressure => {
            let p = frame.scalar("pressure").context("frame has no `pressure` point array")?;
            let (reference, what) = match forces.and_then(|f| f.reference_pressure(frame.time)) {
                Some(r) => {
                    (r, format!("p_ref = {r:.0} Pa: free-stream probe of forces.csv, median of +-50 steps"))
                }
                None => {
                    let r = quantile(stats(p).into_iter(), 0.5).unwrap_or(0.0);
                    (
                        r,
                        format!(
                            "p_ref = {r:.0} Pa: median fluid pressure (no forces.csv probe at this time)"
                        ),
                    )
                }
            };
            let values: Vec<f64> = p.iter().map(|&x| x - reference).collect();
            let range = symmetric_range(stats(&values).into_iter());
            FieldSpec {
                title: format!("{name}: pressure p - p_ref, {time}"),
                subtitle: format!("{what}; colours symmetric, 2nd-98th percentile; {walls}"),
                label: "p - p_ref (Pa)".into(),
                values,
                range,
                map: ColourMap::Diverging,
            }
        }
        Picture::Vorticity => {
            let w = frame.scalar("vorticity").context(
                "frame has no `vorticity` point array: rerun with the current mps-driver, or leave vorticity \
                 out of --what",
            )?;
            let range = symmetric_range(stats(w).into_iter());
            FieldSpec {
                title: format!("{name}: vorticity ω = ∂v/∂x - ∂u/∂y, {time}"),
                subtitle: format!(
                    "colours symmetric, 2nd-98th percentile of the fluid away from the tunnel walls; {walls}"
                ),
                label: "vorticity ω (1/s)".into(),
                values: w.to_vec(),
                range,
                map: ColourMap::Diverging,
            }
        }
        Picture::Streamlines | Picture::Forces => bail!("{picture:?} is not a particle field"),
    })
}

/// Draws the particles of `frame` inside `window` as squares of side 1.25 `spacing`: fluid coloured by
/// `spec`, walls and dummies grey (bodies darker, over a filled disc of `body` that hides a hollow
/// interior). Writes the PNG to `path` (`width` px wide, the height from the window) and returns where the
/// plot is.
pub(crate) fn draw_field(
    path: &Path,
    frame: &Frame,
    spacing: f64,
    window: &Window,
    spec: &FieldSpec,
    body: Option<Body>,
    width: u32,
) -> Result<PlotGeometry> {
    let kind = frame.scalar("kind").context("frame has no `kind` point array")?;
    let body_id = frame.scalar("body_id").context("frame has no `body_id` point array")?;
    let shown = window.grown(spacing);
    let half = 0.5 * PARTICLE_SQUARE * spacing;
    let (lo, hi) = spec.range;
    let square = |p: DVec2, c: RGBColor| {
        Rectangle::new([(p.x - half, p.y + half), (p.x + half, p.y - half)], c.filled())
    };
    let bar = ColourBar { label: &spec.label, range: spec.range, map: spec.map };
    let e = plot_err(path);
    map_picture(path, window, width, &spec.title, &spec.subtitle, &bar, &mut |chart| {
        if let Some(b) = body {
            chart.draw_series(std::iter::once(disc(b, boundary_colour(FIRST_BODY)))).map_err(&e)?;
        }
        // Boundary particles first, so that fluid squares are drawn over them where they overlap.
        let boundary =
            (0..frame.len()).filter(|&k| kind[k] != KIND_FLUID && shown.contains(frame.position[k]));
        chart
            .draw_series(boundary.map(|k| square(frame.position[k], boundary_colour(body_id[k]))))
            .map_err(&e)?;
        let fluid = (0..frame.len()).filter(|&k| kind[k] == KIND_FLUID && shown.contains(frame.position[k]));
        chart
            .draw_series(
                fluid.map(|k| square(frame.position[k], spec.map.at((spec.values[k] - lo) / (hi - lo)))),
            )
            .map_err(&e)?;
        Ok(())
    })
}

/// A filled disc in data coordinates (120-gon).
fn disc(b: Body, colour: RGBColor) -> Polygon<(f64, f64)> {
    let points = (0..120)
        .map(|k| {
            let t = std::f64::consts::TAU * k as f64 / 120.0;
            (b.centre.x + b.radius * t.cos(), b.centre.y + b.radius * t.sin())
        })
        .collect::<Vec<_>>();
    Polygon::new(points, colour.filled())
}

// ---------------------------------------------------------------------------------------------------------
// Streamlines

/// A velocity field on a regular grid of nodes `origin + (i, j) h`, binned from particle velocities.
#[derive(Clone, Debug)]
pub(crate) struct VelocityGrid {
    origin: DVec2,
    h: f64,
    nx: usize,
    ny: usize,
    velocity: Vec<DVec2>,
    valid: Vec<bool>,
}

impl VelocityGrid {
    /// Bins the particle velocities of `frames` (averaged over them) onto nodes at spacing `h` covering
    /// `window`. Each node averages the fluid particles and the bodies' wall particles (no-slip) within
    /// `1.6 spacing`, weighted by `(1 - d / r)^2`; a node is valid where the fluid weight is at least 30 %
    /// of that of a node inside a full lattice of `spacing`, so nodes inside bodies and outside the fluid
    /// are invalid.
    pub(crate) fn from_frames(frames: &[Frame], window: &Window, h: f64, spacing: f64) -> Self {
        let nx = (window.width() / h).ceil() as usize + 1;
        let ny = (window.height() / h).ceil() as usize + 1;
        let origin = DVec2::new(window.x0, window.y0);
        let r = 1.6 * spacing;
        let weight = |d: f64| if d < r { (1.0 - d / r).powi(2) } else { 0.0 };
        let mut sum_v = vec![DVec2::ZERO; nx * ny];
        let mut sum_w = vec![0.0; nx * ny];
        let mut sum_fluid = vec![0.0; nx * ny];
        for frame in frames {
            let kind = frame.scalar("kind").unwrap_or_default();
            let body = frame.scalar("body_id").unwrap_or_default();
            for k in 0..frame.len() {
                let is_fluid = kind.get(k) == Some(&KIND_FLUID);
                let is_body_wall =
                    kind.get(k) == Some(&KIND_WALL) && body.get(k).is_some_and(|&b| b >= FIRST_BODY);
                if !(is_fluid || is_body_wall) {
                    continue;
                }
                let p = frame.position[k];
                let i0 = ((p.x - r - origin.x) / h).ceil().max(0.0) as usize;
                let i1 = (((p.x + r - origin.x) / h).floor().max(-1.0) + 1.0) as usize;
                let j0 = ((p.y - r - origin.y) / h).ceil().max(0.0) as usize;
                let j1 = (((p.y + r - origin.y) / h).floor().max(-1.0) + 1.0) as usize;
                for j in j0..j1.min(ny) {
                    for i in i0..i1.min(nx) {
                        let node = origin + DVec2::new(i as f64, j as f64) * h;
                        let w = weight(node.distance(p));
                        if w > 0.0 {
                            let n = j * nx + i;
                            sum_v[n] += w * frame.velocity[k];
                            sum_w[n] += w;
                            if is_fluid {
                                sum_fluid[n] += w;
                            }
                        }
                    }
                }
            }
        }
        // Weight of a node amid a full lattice of `spacing` (node midway between lattice points).
        let m = (r / spacing).ceil() as i32 + 1;
        let full: f64 = (-m..=m)
            .flat_map(|a| (-m..=m).map(move |b| (a, b)))
            .map(|(a, b)| weight(DVec2::new(f64::from(a) + 0.5, f64::from(b) + 0.5).length() * spacing))
            .sum();
        let count = frames.len().max(1) as f64;
        let valid: Vec<bool> = sum_fluid.iter().map(|&w| w / count >= 0.3 * full).collect();
        let velocity = sum_v
            .iter()
            .zip(&sum_w)
            .zip(&valid)
            .map(|((&v, &w), &ok)| if ok { v / w } else { DVec2::ZERO })
            .collect();
        VelocityGrid { origin, h, nx, ny, velocity, valid }
    }

    /// A grid of the analytic field `f` (every node valid), for tests.
    #[cfg(test)]
    pub(crate) fn from_fn(window: &Window, h: f64, f: impl Fn(DVec2) -> DVec2) -> Self {
        let nx = (window.width() / h).ceil() as usize + 1;
        let ny = (window.height() / h).ceil() as usize + 1;
        let origin = DVec2::new(window.x0, window.y0);
        let velocity =
            (0..nx * ny).map(|n| f(origin + DVec2::new((n % nx) as f64, (n / nx) as f64) * h)).collect();
        VelocityGrid { origin, h, nx, ny, velocity, valid: vec![true; nx * ny] }
    }

    fn node(&self, i: usize, j: usize) -> DVec2 {
        self.origin + DVec2::new(i as f64, j as f64) * self.h
    }

    /// Bilinear interpolation at `p`; `None` outside the grid or if a corner node is invalid.
    pub(crate) fn sample(&self, p: DVec2) -> Option<DVec2> {
        let s = (p - self.origin) / self.h;
        if !(s.x >= 0.0 && s.y >= 0.0) {
            return None;
        }
        let (i, j) = (s.x.floor() as usize, s.y.floor() as usize);
        let (i, j) = (i.min(self.nx.saturating_sub(2)), j.min(self.ny.saturating_sub(2)));
        if i + 1 >= self.nx || j + 1 >= self.ny || s.x > (self.nx - 1) as f64 || s.y > (self.ny - 1) as f64 {
            return None;
        }
        let (fx, fy) = (s.x - i as f64, s.y - j as f64);
        let n = |a: usize, b: usize| b * self.nx + a;
        let corners = [n(i, j), n(i + 1, j), n(i, j + 1), n(i + 1, j + 1)];
        if corners.iter().any(|&c| !self.valid[c]) {
            return None;
        }
        let v = corners.map(|c| self.velocity[c]);
        Some((v[0] * (1.0 - fx) + v[1] * fx) * (1.0 - fy) + (v[2] * (1.0 - fx) + v[3] * fx) * fy)
    }
}

/// One classical Runge-Kutta step of arc length `ds` (negative: upstream) along the unit direction of
/// `field`; `None` if the field is undefined or slower than `min_speed` at a stage.
fn rk4_step(p: DVec2, ds: f64, min_speed: f64, field: &dyn Fn(DVec2) -> Option<DVec2>) -> Option<DVec2> {
    let dir = |q: DVec2| field(q).filter(|v| v.length() > min_speed).map(DVec2::normalize);
    let k1 = dir(p)?;
    let k2 = dir(p + 0.5 * ds * k1)?;
    let k3 = dir(p + 0.5 * ds * k2)?;
    let k4 = dir(p + ds * k3)?;
    Some(p + ds / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4))
}

/// Traces the streamline of `field` through `seed` with RK4 steps of arc length `ds` (negative: against
/// the flow), for at most `max_steps` steps, stopping before a point where `stop` is true, the field is
/// undefined, or the speed is at most `min_speed`. Returns the points, `seed` first.
pub(crate) fn trace(
    seed: DVec2,
    ds: f64,
    max_steps: usize,
    min_speed: f64,
    field: &dyn Fn(DVec2) -> Option<DVec2>,
    stop: &mut dyn FnMut(DVec2, usize) -> bool,
) -> Vec<DVec2> {
    let mut line = vec![seed];
    let mut p = seed;
    for step in 1..=max_steps {
        let Some(q) = rk4_step(p, ds, min_speed, field) else { break };
        if stop(q, step) {
            break;
        }
        line.push(q);
        p = q;
    }
    line
}

/// Points of the accepted streamlines in cells of size `cell`, for the distance tests of
/// [`even_streamlines`].
struct Occupancy {
    origin: DVec2,
    cell: f64,
    nx: usize,
    ny: usize,
    /// Per cell: (point, line, index along the line).
    cells: Vec<Vec<(DVec2, usize, i64)>>,
}

impl Occupancy {
    fn new(window: &Window, cell: f64) -> Self {
        let nx = (window.width() / cell).ceil() as usize + 1;
        let ny = (window.height() / cell).ceil() as usize + 1;
        Occupancy { origin: DVec2::new(window.x0, window.y0), cell, nx, ny, cells: vec![Vec::new(); nx * ny] }
    }

    fn cell_of(&self, p: DVec2) -> (usize, usize) {
        let s = ((p - self.origin) / self.cell).floor();
        (s.x.clamp(0.0, (self.nx - 1) as f64) as usize, s.y.clamp(0.0, (self.ny - 1) as f64) as usize)
    }

    fn insert(&mut self, p: DVec2, line: usize, index: i64) {
        let (i, j) = self.cell_of(p);
        self.cells[j * self.nx + i].push((p, line, index));
    }

    /// Whether a point closer than `d` (at most `cell`) to `p` belongs to another line, or to `line`
    /// itself more than `skip` indices away from `index` (a line closing on itself).
    fn too_close(&self, p: DVec2, d: f64, line: usize, index: i64, skip: i64) -> bool {
        let (ci, cj) = self.cell_of(p);
        for j in cj.saturating_sub(1)..(cj + 2).min(self.ny) {
            for i in ci.saturating_sub(1)..(ci + 2).min(self.nx) {
                for &(q, l, k) in &self.cells[j * self.nx + i] {
                    if (l != line || (k - index).abs() > skip) && q.distance_squared(p) < d * d {
                        return true;
                    }
                }
            }
        }
        false
    }

    fn remove_line(&mut self, line: usize) {
        for c in &mut self.cells {
            c.retain(|&(_, l, _)| l != line);
        }
    }
}

/// A seed exactly `d_sep` from a line (the seeds placed beside lines) must pass the distance test despite
/// round-off.
const SEED_TOLERANCE: f64 = 1.0 - 1e-9;

/// Evenly spaced streamlines (after Jobard and Lefer 1997) of `field` in `window`: lines are started at
/// least `d_sep` from every accepted line, traced both ways with RK4 steps of arc length `ds` and stopped
/// `d_sep / 2` from other lines (or from themselves, which closes loops), at the window edge, where the
/// field is undefined or where the speed is at most `min_speed`. New seeds are taken `d_sep` to either
/// side of accepted lines, then from a lattice over the window. Lines shorter than `2 d_sep` are dropped.
pub(crate) fn even_streamlines(
    field: &dyn Fn(DVec2) -> Option<DVec2>,
    window: &Window,
    d_sep: f64,
    ds: f64,
    min_speed: f64,
) -> Vec<Vec<DVec2>> {
    let d_test = 0.5 * d_sep;
    let mut occupancy = Occupancy::new(window, d_sep);
    let skip = (2.0 * d_sep / ds).ceil() as i64;
    let max_steps = ((2.0 * (window.width() + window.height()) / ds) as usize).clamp(100, 50_000);
    let mut lines: Vec<Vec<DVec2>> = Vec::new();
    let mut queue: VecDeque<DVec2> = VecDeque::new();
    let lattice_n = ((window.width() / d_sep) as usize + 1, (window.height() / d_sep) as usize + 1);
    let lattice = (0..lattice_n.0 * lattice_n.1).map(|n| {
        let (i, j) = (n % lattice_n.0, n / lattice_n.0);
        DVec2::new(window.x0 + (i as f64 + 0.5) * d_sep, window.y0 + (j as f64 + 0.5) * d_sep)
    });
    let mut lattice = lattice.peekable();
    loop {
        let seed = match queue.pop_front() {
            Some(s) => s,
            None => match lattice.next() {
                Some(s) => s,
                None => break,
            },
        };
        let id = lines.len();
        let usable = |p: DVec2| field(p).is_some_and(|v| v.length() > min_speed);
        if !window.contains(seed)
            || !usable(seed)
            || occupancy.too_close(seed, SEED_TOLERANCE * d_sep, id, 0, i64::MAX)
        {
            continue;
        }
        occupancy.insert(seed, id, 0);
        let mut halves = Vec::with_capacity(2);
        for sign in [-1.0, 1.0] {
            let occ = &mut occupancy;
            let mut stop = |q: DVec2, step: usize| {
                let index = sign as i64 * step as i64;
                if !window.contains(q) || occ.too_close(q, d_test, id, index, skip) {
                    return true;
                }
                occ.insert(q, id, index);
                false
            };
            halves.push(trace(seed, sign * ds, max_steps, min_speed, field, &mut stop));
        }
        let forward = halves.pop().unwrap_or_default();
        let mut line = halves.pop().unwrap_or_default();
        line.reverse();
        line.extend_from_slice(&forward[1..]);
        let length: f64 = line.windows(2).map(|w| w[0].distance(w[1])).sum();
        if length < 2.0 * d_sep {
            occupancy.remove_line(id);
            continue;
        }
        // Seeds beside the new line, every `d_sep` of arc length.
        let every = ((d_sep / ds).round() as usize).max(1);
        for k in (every / 2..line.len().saturating_sub(1)).step_by(every) {
            let t = (line[k + 1] - line[k.saturating_sub(1)]).normalize_or_zero();
            let n = DVec2::new(-t.y, t.x);
            queue.push_back(line[k] + d_sep * n);
            queue.push_back(line[k] - d_sep * n);
        }
        lines.push(line);
    }
    lines
}

/// Draws `streamlines.png`: evenly spaced streamlines of the velocity of `frames` (the last one alone, or
/// their mean) over a light speed shading, the body as a filled disc.
fn draw_streamline_picture(
    path: &Path,
    frames: &[Frame],
    ctx: &FrameContext<'_>,
    window: Option<Window>,
    mean: bool,
    width: u32,
) -> Result<PlotGeometry> {
    let frame = ctx.frame;
    let spacing = ctx.spacing;
    let body = find_body(frame, spacing, ctx.info.diameter);
    let domain = domain_window(frame, spacing);
    let window = window.unwrap_or_else(|| match body {
        Some(b) => {
            let d = 2.0 * b.radius;
            Window {
                x0: b.centre.x - 2.0 * d,
                x1: b.centre.x + 8.0 * d,
                y0: b.centre.y - 3.0 * d,
                y1: b.centre.y + 3.0 * d,
            }
            .clipped_to(&domain)
        }
        None => domain,
    });
    let grid = VelocityGrid::from_frames(frames, &window, spacing, spacing);
    let speeds = grid.velocity.iter().zip(&grid.valid).filter(|(_, ok)| **ok).map(|(v, _)| v.length());
    let vmax = quantile(speeds, 0.99).filter(|&v| v > 0.0).unwrap_or(1.0);
    let field = |p: DVec2| grid.sample(p);
    let d_sep = window.height() / 36.0;
    let lines = even_streamlines(&field, &window, d_sep, 0.2 * d_sep.min(spacing), 1e-3 * vmax);
    let first = frames.first().map_or(frame.time, |f| f.time);
    let what = if mean && frames.len() > 1 {
        format!("mean velocity of {} frames, t = {first:.2} - {:.2} s", frames.len(), frame.time)
    } else {
        format!("velocity at t = {:.2} s (frame {})", frame.time, ctx.index)
    };
    let title = format!("{}: streamlines of the {what}", ctx.info.name);
    let subtitle = format!(
        "particle velocities binned onto a {spacing} m grid; evenly spaced streamlines (RK4), {} lines; shading: \
         speed",
        lines.len()
    );
    let bar = ColourBar { label: "speed |u| (m/s)", range: (0.0, vmax), map: ColourMap::LightBlues };
    let e = plot_err(path);
    let h = grid.h;
    map_picture(path, &window, width, &title, &subtitle, &bar, &mut |chart| {
        chart
            .draw_series((0..grid.nx * grid.ny).filter(|&n| grid.valid[n]).map(|n| {
                let c = grid.node(n % grid.nx, n / grid.nx);
                let colour = ColourMap::LightBlues.at(grid.velocity[n].length() / vmax);
                Rectangle::new(
                    [(c.x - 0.5 * h, c.y + 0.5 * h), (c.x + 0.5 * h, c.y - 0.5 * h)],
                    colour.filled(),
                )
            }))
            .map_err(&e)?;
        let ink = RGBColor(20, 20, 20);
        chart
            .draw_series(lines.iter().map(|l| {
                PathElement::new(l.iter().map(|p| (p.x, p.y)).collect::<Vec<_>>(), ink.stroke_width(2))
            }))
            .map_err(&e)?;
        // An arrow head on every line long enough to carry one, at a position along the line that varies
        // from line to line (golden-ratio sequence) so that the heads do not line up across the picture.
        let a = 0.3 * d_sep;
        chart
            .draw_series(lines.iter().enumerate().filter(|(_, l)| l.len() > 8).filter_map(|(id, l)| {
                let f = 0.3 + 0.4 * (id as f64 * 0.618_033_988_749_895).fract();
                let m = ((f * l.len() as f64) as usize).clamp(1, l.len() - 2);
                let t = (l[m + 1] - l[m - 1]).try_normalize()?;
                let n = DVec2::new(-t.y, t.x);
                let tip = l[m] + a * t;
                let (b1, b2) = (l[m] - a * t + 0.6 * a * n, l[m] - a * t - 0.6 * a * n);
                Some(Polygon::new(vec![(tip.x, tip.y), (b1.x, b1.y), (b2.x, b2.y)], ink.filled()))
            }))
            .map_err(&e)?;
        if let Some(b) = body {
            chart.draw_series(std::iter::once(disc(b, boundary_colour(FIRST_BODY)))).map_err(&e)?;
        }
        Ok(())
    })
}

// ---------------------------------------------------------------------------------------------------------
// Forces

/// The drag and lift coefficients of `forces.csv`, one sample per step, and the free-stream probe
/// pressure.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct ForceSeries {
    /// Times (s), increasing.
    pub time: Vec<f64>,
    /// Drag coefficient.
    pub cd: Vec<f64>,
    /// Lift coefficient.
    pub cl: Vec<f64>,
    /// Pressure of the free-stream probe (Pa); empty if the file has no `p_reference` column.
    pub p_reference: Vec<f64>,
}

impl ForceSeries {
    /// Median of the probe pressure over the 101 samples centred on the sample nearest `time`, if the
    /// series has the probe and a sample within a step of `time`.
    fn reference_pressure(&self, time: f64) -> Option<f64> {
        if self.p_reference.is_empty() || self.time.len() < 2 {
            return None;
        }
        let k = self.time.partition_point(|&t| t < time).min(self.time.len() - 1);
        let k =
            if k > 0 && (self.time[k - 1] - time).abs() < (self.time[k] - time).abs() { k - 1 } else { k };
        let step = (self.time[self.time.len() - 1] - self.time[0]) / (self.time.len() - 1) as f64;
        if (self.time[k] - time).abs() > 1.5 * step {
            return None;
        }
        let range = k.saturating_sub(50)..(k + 51).min(self.time.len());
        quantile(self.p_reference[range].iter().copied(), 0.5)
    }
}

/// Reads `forces.csv` (columns found by header name: `time`, `cd`, `cl`, optional `p_reference`). A last
/// line cut short by a running writer is skipped; any other unreadable line is an error naming it.
pub(crate) fn read_forces(path: &Path) -> Result<ForceSeries> {
    let text = std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let mut lines = text.lines().enumerate();
    let header: Vec<&str> =
        lines.next().map(|(_, l)| l.split(',').map(str::trim).collect()).unwrap_or_default();
    let column = |name: &str| header.iter().position(|&h| h == name);
    let (Some(it), Some(icd), Some(icl)) = (column("time"), column("cd"), column("cl")) else {
        bail!("{} has no time, cd and cl columns in its header line", path.display());
    };
    let ip = column("p_reference");
    let mut s = ForceSeries::default();
    let total = text.lines().count();
    for (n, line) in lines {
        if line.trim().is_empty() {
            continue;
        }
        let f: Vec<&str> = line.split(',').collect();
        let get = |i: usize| f.get(i).and_then(|v| v.trim().parse::<f64>().ok()).filter(|v| v.is_finite());
        match (get(it), get(icd), get(icl)) {
            (Some(t), Some(cd), Some(cl)) if s.time.last().is_none_or(|&last| t > last) => {
                s.time.push(t);
                s.cd.push(cd);
                s.cl.push(cl);
                if let Some(ip) = ip {
                    s.p_reference.push(get(ip).unwrap_or(f64::NAN));
                }
            }
            _ if n + 1 == total => {}
            _ => bail!(
                "{} line {}: expected numbers in the time, cd and cl columns and increasing times: {line:?}",
                path.display(),
                n + 1
            ),
        }
    }
    if s.time.len() < 4 {
        bail!("{} has only {} samples: let the run go on for a few steps", path.display(), s.time.len());
    }
    if s.p_reference.iter().any(|p| !p.is_finite()) {
        s.p_reference.clear();
    }
    Ok(s)
}

/// The filter cutoff of the forces picture and where it came from.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Cutoff {
    /// Cutoff frequency (Hz).
    pub hz: f64,
    /// Its origin, for the legend.
    pub source: &'static str,
}

/// `--cutoff`, else `metrics.lift_filter_cutoff_hz` of `summary.json`, else twice the shedding frequency
/// (from `metrics.strouhal`, or estimated from the lift after `metrics.analysis_start`), else the
/// `mps-analysis` default `U / D`; the last three need the scene's diameter and velocity. Errors: a
/// non-positive `--cutoff`, or none of these available.
fn choose_cutoff(flag: Option<f64>, info: &RunInfo, series: &ForceSeries) -> Result<Cutoff> {
    if let Some(hz) = flag {
        if !(hz.is_finite() && hz > 0.0) {
            bail!("--cutoff {hz} must be a positive frequency in Hz");
        }
        return Ok(Cutoff { hz, source: "--cutoff" });
    }
    if let Some(hz) = info.metric("lift_filter_cutoff_hz").filter(|&hz| hz > 0.0) {
        return Ok(Cutoff { hz, source: "summary.json" });
    }
    let (Some(d), Some(u)) = (info.diameter, info.velocity) else {
        bail!(
            "cannot choose a filter cutoff: summary.json has no metrics.lift_filter_cutoff_hz and scene.ron \
             gives no cylinder diameter and velocity; pass --cutoff HZ"
        );
    };
    if let Some(st) = info.metric("strouhal").filter(|&st| st > 0.0) {
        return Ok(Cutoff { hz: 2.0 * st * u / d, source: "2 x shedding frequency (summary.json)" });
    }
    let start = info.metric("analysis_start").unwrap_or(series.time[0]);
    let estimate = after_time(&series.time, &series.cl, start)
        .ok()
        .and_then(|(t, cl)| shedding(&t, &cl, &SheddingParams::new(d, u)).ok());
    Ok(match estimate {
        Some(Shedding::Periodic(r)) => {
            Cutoff { hz: 2.0 * r.frequency_hz, source: "2 x shedding frequency (from the lift)" }
        }
        _ => Cutoff { hz: u / d, source: "U / D, no shedding frequency found" },
    })
}

/// The zero-phase low-pass of `values(time)` at `cutoff_hz`, on the uniform grid of
/// [`resample_uniform`], as `(time, value)` points, without the `2.5 / cutoff_hz` seconds at each end that
/// the odd-reflection padding of [`lowpass_zero_phase`] pulls towards the raw end samples (the edge that
/// `mps_analysis::shedding` discards too; at most a quarter of the series at each end).
fn filtered(time: &[f64], values: &[f64], cutoff_hz: f64) -> Result<Vec<(f64, f64)>> {
    let (dt, uniform) = resample_uniform(time, values).map_err(|e| anyhow!("resampling the forces: {e}"))?;
    let smooth =
        lowpass_zero_phase(&uniform, dt, cutoff_hz).map_err(|e| anyhow!("filtering the forces: {e}"))?;
    let edge = ((2.5 / cutoff_hz / dt).ceil() as usize).min(smooth.len() / 4);
    Ok(smooth
        .iter()
        .enumerate()
        .skip(edge)
        .take(smooth.len() - 2 * edge)
        .map(|(k, &v)| (time[0] + k as f64 * dt, v))
        .collect())
}

/// The pieces of the polyline `points` inside the rectangle `[x0, x1] x [y0, y1]`, each segment clipped
/// exactly (Liang-Barsky), so that off-scale samples leave the plot as steep lines instead of being
/// clamped onto its edge.
fn clip_polyline(points: &[(f64, f64)], x0: f64, x1: f64, y0: f64, y1: f64) -> Vec<Vec<(f64, f64)>> {
    let mut pieces: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut current: Vec<(f64, f64)> = Vec::new();
    for w in points.windows(2) {
        let ((ax, ay), (bx, by)) = (w[0], w[1]);
        let (dx, dy) = (bx - ax, by - ay);
        let (mut t0, mut t1) = (0.0_f64, 1.0_f64);
        let mut inside = true;
        for (p, q) in [(-dx, ax - x0), (dx, x1 - ax), (-dy, ay - y0), (dy, y1 - ay)] {
            if p == 0.0 {
                if q < 0.0 {
                    inside = false;
                }
            } else {
                let r = q / p;
                if p < 0.0 {
                    t0 = t0.max(r);
                } else {
                    t1 = t1.min(r);
                }
            }
        }
        if !inside || t0 > t1 {
            if current.len() > 1 {
                pieces.push(std::mem::take(&mut current));
            }
            current.clear();
            continue;
        }
        let start = (ax + t0 * dx, ay + t0 * dy);
        let end = (ax + t1 * dx, ay + t1 * dy);
        if t0 > 0.0 || current.is_empty() {
            if current.len() > 1 {
                pieces.push(std::mem::take(&mut current));
            }
            current = vec![start];
        }
        current.push(end);
        if t1 < 1.0 {
            pieces.push(std::mem::take(&mut current));
        }
    }
    if current.len() > 1 {
        pieces.push(current);
    }
    pieces
}

/// Draws `forces.png`: drag (top) and lift (bottom) coefficients against time, the raw series thin grey
/// and the zero-phase low-passed one bold, with the start of the analysis window marked.
///
/// The vertical range of each panel is set by the filtered curve (padded by half its spread below and
/// 110 % above, where the legend goes), not by the raw samples: the MPS pressure noise in the raw forces is often ten times the
/// shedding amplitude, and a range that fitted it would flatten the filtered signal. Raw samples off the
/// scale are clipped at the panel edge.
fn draw_forces(path: &Path, s: &ForceSeries, cutoff: &Cutoff, info: &RunInfo, width: u32) -> Result<()> {
    let cd_f = filtered(&s.time, &s.cd, cutoff.hz)?;
    let cl_f = filtered(&s.time, &s.cl, cutoff.hz)?;
    let height = (f64::from(width) * 0.62).round() as u32;
    let e = plot_err(path);
    let root = BitMapBackend::new(path, (width, height)).into_drawing_area();
    root.fill(&WHITE).map_err(&e)?;
    let (title_area, rest) = root.split_vertically(TITLE_H);
    let metric = |key: &str| info.metric(key).map_or("n/a".to_owned(), |v| format!("{v:.3}"));
    let subtitle = format!(
        "summary.json: Cd mean {}, Cl rms {}, St {}; filter: 4th-order Butterworth, forward-backward (zero \
         phase), cutoff {} Hz ({})",
        metric("cd_mean"),
        metric("cl_rms"),
        metric("strouhal"),
        tick(&significant(cutoff.hz)),
        cutoff.source
    );
    draw_title(&title_area, &format!("{}: drag and lift coefficients", info.name), &subtitle, width)
        .map_err(&e)?;
    let (top, bottom) = rest.split_vertically((height - TITLE_H) / 2 - 16);
    let start = info.metric("analysis_start");
    let raw_grey = RGBColor(185, 185, 185);
    let (t0, t1) = (s.time[0], s.time[s.time.len() - 1]);
    let panels = [
        (&top, "drag coefficient Cd", &s.cd, &cd_f, RGBColor(200, 30, 30), false),
        (&bottom, "lift coefficient Cl", &s.cl, &cl_f, RGBColor(25, 80, 190), true),
    ];
    for (area, name, raw, smooth, colour, last) in panels {
        let lo = smooth.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
        let hi = smooth.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
        let (lo, hi) = if lo.is_finite() && hi.is_finite() { (lo, hi) } else { (-1.0, 1.0) };
        // Extra room at the top for the legend.
        let spread = (hi - lo).max(0.05);
        let (lo, hi) = (lo - 0.5 * spread, hi + 1.1 * spread);
        let mut chart = ChartBuilder::on(area)
            .margin_left(MARGIN)
            .margin_right(2 * MARGIN)
            .margin_top(10)
            .margin_bottom(if last { 8 } else { 0 })
            .x_label_area_size(if last { BOTTOM } else { 32 })
            .y_label_area_size(LEFT + 8)
            .build_cartesian_2d(t0..t1, lo..hi)
            .map_err(&e)?;
        let mut mesh = chart.configure_mesh();
        mesh.y_desc(name)
            .axis_desc_style(("sans-serif", FONT_DESC))
            .label_style(("sans-serif", FONT_TICK))
            .light_line_style(RGBColor(242, 242, 242))
            .bold_line_style(RGBColor(215, 215, 215))
            .x_labels(16)
            .y_labels(7)
            .x_label_formatter(&tick)
            .y_label_formatter(&tick);
        if last {
            mesh.x_desc("time t (s)");
        }
        mesh.draw().map_err(&e)?;
        let raw_points: Vec<(f64, f64)> = s.time.iter().copied().zip(raw.iter().copied()).collect();
        let pieces = clip_polyline(&raw_points, t0, t1, lo, hi);
        chart
            .draw_series(pieces.into_iter().map(|piece| PathElement::new(piece, raw_grey.stroke_width(1))))
            .map_err(&e)?
            .label("raw, every step")
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 26, y)], raw_grey.stroke_width(2)));
        let zero = RGBColor(110, 110, 110);
        if lo < 0.0 && hi > 0.0 {
            chart
                .draw_series(LineSeries::new(vec![(t0, 0.0), (t1, 0.0)], zero.stroke_width(1)))
                .map_err(&e)?;
        }
        chart
            .draw_series(LineSeries::new(smooth.iter().copied(), colour.stroke_width(3)))
            .map_err(&e)?
            .label(format!("low-pass {} Hz, zero phase", tick(&significant(cutoff.hz))))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 26, y)], colour.stroke_width(3)));
        if let Some(ta) = start.filter(|t| (t0..=t1).contains(t)) {
            let mark = RGBColor(30, 30, 30);
            chart
                .draw_series(DashedLineSeries::new(vec![(ta, lo), (ta, hi)], 9, 6, mark.stroke_width(2)))
                .map_err(&e)?
                .label(format!("analysis start, t = {} s", tick(&ta)))
                .legend(move |(x, y)| {
                    EmptyElement::at((x, y))
                        + PathElement::new(vec![(0, 0), (9, 0)], mark.stroke_width(2))
                        + PathElement::new(vec![(16, 0), (25, 0)], mark.stroke_width(2))
                });
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .label_font(("sans-serif", FONT_TICK))
            .background_style(WHITE.mix(0.92))
            .border_style(RGBColor(150, 150, 150))
            .margin(10)
            .draw()
            .map_err(&e)?;
    }
    root.present().map_err(&e)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;

    fn scratch_dir(test: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("xtask-render-{}-{test}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    /// Potential flow of speed `u` past a disc of radius `r` at the origin.
    fn potential_flow(p: DVec2, u: f64, r: f64) -> DVec2 {
        let r2 = p.length_squared();
        let a = r * r / (r2 * r2);
        DVec2::new(u * (1.0 - a * (p.x * p.x - p.y * p.y)), -u * a * 2.0 * p.x * p.y)
    }

    /// A lattice of spacing `dp` over `[-2, 6] x [-2, 2]`: potential flow (U = 1) past a disc of radius
    /// 0.5 at the origin whose outer ring is body wall and inside dummy, and wall rows at the top and
    /// bottom.
    fn synthetic_frame(dp: f64) -> Frame {
        let (mut position, mut velocity) = (Vec::new(), Vec::new());
        let (mut kind, mut body, mut pressure) = (Vec::new(), Vec::new(), Vec::new());
        let (nx, ny) = ((8.0 / dp) as i32, (4.0 / dp) as i32);
        for j in 0..ny {
            for i in 0..nx {
                let p = DVec2::new(-2.0 + (f64::from(i) + 0.5) * dp, -2.0 + (f64::from(j) + 0.5) * dp);
                let r = p.length();
                let (k, b, v) = if r < 0.5 - 2.0 * dp {
                    (2.0, 4.0, DVec2::ZERO)
                } else if r < 0.5 {
                    (1.0, 4.0, DVec2::ZERO)
                } else if j == 0 || j == ny - 1 {
                    (1.0, if j == 0 { 0.0 } else { 1.0 }, DVec2::ZERO)
                } else {
                    (0.0, -1.0, potential_flow(p, 1.0, 0.5))
                };
                position.push(p);
                velocity.push(v);
                kind.push(k);
                body.push(b);
                pressure.push(0.5 * (1.0 - v.length_squared()));
            }
        }
        let mut point_data = BTreeMap::new();
        point_data.insert("kind".to_owned(), kind);
        point_data.insert("body_id".to_owned(), body);
        point_data.insert("pressure".to_owned(), pressure);
        Frame { time: 1.25, position, velocity, point_data }
    }

    fn info() -> RunInfo {
        RunInfo { name: "synthetic".into(), spacing: Some(0.05), ..RunInfo::default() }
    }

    /// The speed picture of a synthetic frame is a PNG of the requested width and the computed height in
    /// which the fast fluid above the disc and the slow fluid ahead of it have different colours, and a
    /// body particle is grey.
    #[test]
    fn speed_picture_of_a_synthetic_frame() {
        let dir = scratch_dir("speed");
        let dp = 0.05;
        let frame = synthetic_frame(dp);
        let info = info();
        let ctx = FrameContext { frame: &frame, spacing: dp, info: &info, index: 0 };
        let spec = field_spec(Picture::Speed, &ctx, None).unwrap();
        let window = domain_window(&frame, dp);
        let path = dir.join("speed.png");
        register_fonts();
        let geometry =
            draw_field(&path, &frame, dp, &window, &spec, find_body(&frame, dp, None), 900).unwrap();
        let image = image::open(&path).unwrap().to_rgb8();
        assert_eq!(image.dimensions(), (900, map_size(900, &window).1));
        assert_eq!(image.dimensions(), geometry.size);
        let colour = |p: DVec2| {
            let (x, y) = geometry.pixel(p);
            image.get_pixel(x, y).0
        };
        let fast = colour(DVec2::new(0.0, 0.6)); // |u| ~ 1.7 U
        let slow = colour(DVec2::new(-0.6, 0.0)); // |u| ~ 0.3 U
        assert_ne!(fast, slow);
        assert_eq!(fast, {
            let v = potential_flow(DVec2::new(0.0, 0.625), 1.0, 0.5).length();
            let c = ColourMap::Viridis.at(v / spec.range.1);
            [c.0, c.1, c.2]
        });
        assert_eq!(colour(DVec2::new(0.0, 0.0)), [85, 85, 85], "dummy particle inside the disc");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// Pressure and streamline pictures of the synthetic frame are written with the expected sizes.
    #[test]
    fn pressure_and_streamline_pictures_are_written() {
        let dir = scratch_dir("others");
        let dp = 0.05;
        let frame = synthetic_frame(dp);
        let info = info();
        let ctx = FrameContext { frame: &frame, spacing: dp, info: &info, index: 3 };
        register_fonts();
        let spec = field_spec(Picture::Pressure, &ctx, None).unwrap();
        assert!(spec.range.0 < 0.0 && spec.range.1 == -spec.range.0);
        let window = domain_window(&frame, dp);
        draw_field(&dir.join("pressure.png"), &frame, dp, &window, &spec, None, 700).unwrap();
        assert_eq!(image::open(dir.join("pressure.png")).unwrap().width(), 700);
        let path = dir.join("streamlines.png");
        // A scene diameter of 0.5 (the body particles give the centre): the default window is
        // [-2D, 8D] x [-3D, 3D] around the centre, clipped to the domain [-2, 6] x [-2, 2].
        let info = RunInfo { diameter: Some(0.5), ..info.clone() };
        let ctx = FrameContext { info: &info, ..ctx };
        let g = draw_streamline_picture(&path, std::slice::from_ref(&frame), &ctx, None, false, 800).unwrap();
        let w = g.window;
        let close = |a: f64, b: f64| (a - b).abs() < 1e-9;
        assert!(close(w.x0, -1.0) && close(w.x1, 4.0) && close(w.y0, -1.5) && close(w.y1, 1.5), "{w:?}");
        let image = image::open(&path).unwrap().to_rgb8();
        assert_eq!(image.dimensions(), map_size(800, &w));
        let (x, y) = g.pixel(DVec2::ZERO);
        assert_eq!(image.get_pixel(x, y).0, [85, 85, 85], "the body disc");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// Uniform flow: every streamline is a horizontal straight line to round-off (every RK4 stage sees the
    /// same direction), the lines are at least `d_sep / 2` apart, and they cover the window's height.
    #[test]
    fn streamlines_of_uniform_flow_are_horizontal() {
        let window = Window { x0: 0.0, x1: 4.0, y0: -1.0, y1: 1.0 };
        let grid = VelocityGrid::from_fn(&window, 0.05, |_| DVec2::new(2.0, 0.0));
        let field = |p: DVec2| grid.sample(p);
        let d_sep = 0.1;
        let lines = even_streamlines(&field, &window, d_sep, 0.02, 1e-6);
        assert!(lines.len() >= 15, "{} lines", lines.len());
        let mut ys: Vec<f64> = Vec::new();
        for line in &lines {
            let y0 = line[0].y;
            assert!(line.iter().all(|p| (p.y - y0).abs() < 1e-12), "line not horizontal");
            assert!(line.windows(2).all(|w| w[1].x > w[0].x), "line goes against the flow");
            // Step of arc length ds: consecutive points 0.02 apart.
            assert!(line.windows(2).all(|w| (w[1].x - w[0].x - 0.02).abs() < 1e-12));
            ys.push(y0);
        }
        ys.sort_by(f64::total_cmp);
        assert!(ys.windows(2).all(|w| w[1] - w[0] >= 0.5 * d_sep - 1e-12), "{ys:?}");
        assert!(ys[0] < -1.0 + 2.0 * d_sep && ys[ys.len() - 1] > 1.0 - 2.0 * d_sep, "{ys:?}");
    }

    /// Solid-body rotation binned from synthetic particles onto the grid (bilinear interpolation of a
    /// linear field is exact, so only the integrator errs): a streamline traced once around returns to its
    /// start and keeps its radius to RK4's order, `|dr| <= C r (ds / r)^4` with a generous C.
    #[test]
    fn solid_body_rotation_streamlines_are_circles() {
        let window = Window { x0: -1.5, x1: 1.5, y0: -1.5, y1: 1.5 };
        let omega = 2.0;
        let dp = 0.05;
        let mut position = Vec::new();
        let n = (3.0 / dp) as i32;
        for j in 0..=n {
            for i in 0..=n {
                position.push(DVec2::new(-1.5 + f64::from(i) * dp, -1.5 + f64::from(j) * dp));
            }
        }
        let velocity = position.iter().map(|p| omega * DVec2::new(-p.y, p.x)).collect();
        let zeros = vec![0.0; position.len()];
        let mut point_data = BTreeMap::new();
        point_data.insert("kind".to_owned(), zeros.clone());
        point_data.insert("body_id".to_owned(), vec![-1.0; zeros.len()]);
        let frame = Frame { time: 0.0, position, velocity, point_data };
        let grid = VelocityGrid::from_frames(std::slice::from_ref(&frame), &window, dp, dp);
        let field = |p: DVec2| grid.sample(p);
        for (r0, ds) in [(0.5, 0.05), (1.0, 0.05), (1.0, 0.1)] {
            let seed = DVec2::new(r0, 0.0);
            let steps = (std::f64::consts::TAU * r0 / ds).ceil() as usize;
            let line = trace(seed, ds, steps, 1e-9, &field, &mut |_, _| false);
            assert_eq!(line.len(), steps + 1, "the trace stopped early at r0 = {r0}");
            let bound = 0.05 * r0 * (ds / r0).powi(4);
            let drift = line.iter().map(|p| (p.length() - r0).abs()).fold(0.0, f64::max);
            assert!(drift <= bound, "r0 = {r0}, ds = {ds}: radius drift {drift:e} above {bound:e}");
            // Counter-clockwise, and back at the start after one turn (within one step).
            assert!(line[1].y > 0.0);
            assert!(line[line.len() - 1].distance(seed) < ds);
        }
        // Evenly spaced lines of the rotation close on themselves as concentric rings.
        let lines =
            even_streamlines(&field, &Window { x0: -1.2, x1: 1.2, y0: -1.2, y1: 1.2 }, 0.15, 0.015, 1e-6);
        assert!(lines.len() >= 4, "{} lines", lines.len());
        for line in &lines {
            let r = line[0].length();
            if r < 1.05 {
                let spread = line.iter().map(|p| (p.length() - r).abs()).fold(0.0, f64::max);
                assert!(spread < 1e-6, "ring at r = {r} spreads by {spread}");
            }
        }
    }

    /// forces.csv is read by column name, a truncated last line is skipped, and the cutoff comes from the
    /// flag, the summary or the lift in that order.
    #[test]
    fn forces_are_read_and_a_cutoff_is_chosen() {
        let dir = scratch_dir("forces");
        let mut csv = String::from("time,fx,fy,cd,cl,p_reference\n");
        for k in 1..=4000 {
            let t = f64::from(k) * 0.005;
            let cl = 0.3 * (std::f64::consts::TAU * 0.6 * t).sin() + 0.2 * (k as f64 * 1.3).sin();
            csv.push_str(&format!("{t:.6},0,0,{},{cl},{}\n", 1.3 + 0.1 * (k as f64).cos(), 100.0 + t));
        }
        csv.push_str("20.005000,0,0,1.");
        let path = dir.join("forces.csv");
        std::fs::write(&path, csv).unwrap();
        let s = read_forces(&path).unwrap();
        assert_eq!(s.time.len(), 4000);
        assert_eq!(s.reference_pressure(10.0), Some(110.0));
        let mut info =
            RunInfo { name: "f".into(), diameter: Some(1.0), velocity: Some(3.0), ..RunInfo::default() };
        assert_eq!(choose_cutoff(Some(2.0), &info, &s).unwrap().hz, 2.0);
        let lift = choose_cutoff(None, &info, &s).unwrap();
        assert!((lift.hz - 1.2).abs() < 0.02, "{lift:?}");
        info.summary = Some(serde_json::json!({"metrics": {"strouhal": 0.2}}));
        assert!((choose_cutoff(None, &info, &s).unwrap().hz - 1.2).abs() < 1e-12);
        info.summary = Some(serde_json::json!({"metrics": {"lift_filter_cutoff_hz": 3.0}}));
        assert_eq!(choose_cutoff(None, &info, &s).unwrap(), Cutoff { hz: 3.0, source: "summary.json" });
        assert!(choose_cutoff(Some(-1.0), &info, &s).is_err());
        let bare = RunInfo::default();
        assert!(choose_cutoff(None, &bare, &s).unwrap_err().to_string().contains("--cutoff"));
        register_fonts();
        draw_forces(&dir.join("forces.png"), &s, &Cutoff { hz: 3.0, source: "test" }, &info, 1000).unwrap();
        assert_eq!(image::open(dir.join("forces.png")).unwrap().width(), 1000);
        std::fs::write(&path, "time,cd,cl\n0.1,1,0\nnot,a,row\n0.3,1,0\n").unwrap();
        let err = read_forces(&path).unwrap_err().to_string();
        assert!(err.contains("line 3"), "{err}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// The options parse, and a folder without frames or forces gives an error that says what to do.
    #[test]
    fn arguments_and_missing_data() {
        assert_eq!(parse_window("-2,8,-3,3").unwrap(), Window { x0: -2.0, x1: 8.0, y0: -3.0, y1: 3.0 });
        assert!(parse_window("1,0,0,1").is_err());
        assert!(parse_window("1,2,3").is_err());
        assert_eq!(parse_frame_choice("last").unwrap(), FrameChoice::Last);
        assert_eq!(parse_frame_choice("7").unwrap(), FrameChoice::Index(7));
        assert!(parse_frame_choice("first").is_err());
        assert_eq!(ron_value("(\n    name: \"cyl\",\n    spacing: 0.1,\n", "spacing"), Some("0.1"));

        let dir = scratch_dir("empty");
        let args = |what: Vec<Picture>| RenderArgs {
            dir: dir.clone(),
            frame: FrameChoice::Last,
            out: None,
            what,
            window: None,
            mean: false,
            mean_frames: 20,
            cutoff: None,
            pvd: "particles.pvd".into(),
            width: 800,
        };
        let err = render(args(vec![Picture::Speed])).unwrap_err().to_string();
        assert!(err.contains("no frames") && err.contains("output.frames_every"), "{err}");
        let err = render(args(vec![])).unwrap_err().to_string();
        assert!(err.contains("nothing to render"), "{err}");
        let err = render(args(vec![Picture::Forces])).unwrap_err().to_string();
        assert!(err.contains("no forces.csv"), "{err}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
