//! PNG figures: particle snapshots coloured by pressure and general x–y plots.
//!
//! Everything is drawn into an in-memory RGB buffer, encoded to PNG in memory and written
//! atomically, so an interrupted run never leaves half an image behind.

use std::io;
use std::path::Path;
use std::sync::OnceLock;

use glam::DVec2;
use image::ImageEncoder;
use image::codecs::png::PngEncoder;
use plotters::coord::Shift;
use plotters::coord::combinators::WithKeyPoints;
use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::Snapshot;
use super::atomic::write_bytes_atomic;
use crate::ecs::components::Kind;

/// The font, embedded so text renders without any system font configuration.
static FONT: &[u8] = include_bytes!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/assets/DejaVuSans.ttf"
));
/// The family name the font is registered under (plotters' default sans-serif family).
const FAMILY: &str = "sans-serif";

/// Width of every figure, px.
const WIDTH: u32 = 1200;
/// Height of the title band of a snapshot figure, px.
const TITLE_H: u32 = 50;
/// Blank margin around the snapshot's axes, px.
const MARGIN: u32 = 15;
/// Room for the y tick labels and axis label, px.
const Y_LABEL_W: u32 = 90;
/// Room for the x tick labels and axis label, px.
const X_LABEL_H: u32 = 60;
/// Width of the colour-bar column on the right, px.
const BAR_W: u32 = 160;
/// Bounds on the height of the snapshot's plotting area, px.
const PLOT_H_RANGE: (u32, u32) = (200, 1500);
/// Height of an x–y figure, px.
const XY_HEIGHT: u32 = 800;

/// Colour of wall particles.
const WALL: RGBColor = RGBColor(70, 70, 70);
/// Colour of ghost particles.
const GHOST: RGBColor = RGBColor(190, 190, 190);
/// Series colours of x–y plots (the "tab10" qualitative palette).
const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// Why a figure could not be made.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// Plotters failed to draw (message of its error).
    #[error("drawing failed: {0}")]
    Draw(String),
    /// The arguments cannot make a figure.
    #[error("invalid plot input: {0}")]
    Input(String),
    /// The PNG encoder failed.
    #[error("encoding PNG: {0}")]
    Encode(#[from] image::ImageError),
    /// Writing the file failed.
    #[error(transparent)]
    Io(#[from] io::Error),
}

// Plotters' errors are generic over the backend's error type; keep only their message.
impl<E: std::error::Error + Send + Sync> From<DrawingAreaErrorKind<E>> for PlotError {
    fn from(e: DrawingAreaErrorKind<E>) -> Self {
        PlotError::Draw(e.to_string())
    }
}

/// How the points of a [`Series`] are drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SeriesStyle {
    /// Joined by a line, in the given order.
    Line,
    /// One filled circle per point.
    Markers,
}

/// One labelled data set of an x–y plot.
#[derive(Clone, Copy, Debug)]
pub struct Series<'a> {
    /// Legend text.
    pub label: &'a str,
    /// The (x, y) points.
    pub points: &'a [(f64, f64)],
    /// Line or markers.
    pub style: SeriesStyle,
}

/// Registers the embedded font with plotters, once per process.
fn ensure_font() -> Result<(), PlotError> {
    static OK: OnceLock<bool> = OnceLock::new();
    let ok =
        *OK.get_or_init(|| plotters::style::register_font(FAMILY, FontStyle::Normal, FONT).is_ok());
    if ok {
        Ok(())
    } else {
        Err(PlotError::Draw(
            "the embedded font could not be loaded".into(),
        ))
    }
}

/// Draws a `w`×`h` figure with `draw`, encodes it as PNG and writes it atomically to `path`.
fn render_png(
    path: &Path,
    (w, h): (u32, u32),
    draw: impl FnOnce(&DrawingArea<BitMapBackend<'_>, Shift>) -> Result<(), PlotError>,
) -> Result<(), PlotError> {
    ensure_font()?;
    let mut rgb = vec![255u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        root.fill(&WHITE)?;
        draw(&root)?;
        root.present()?;
    }
    let mut png = Vec::new();
    PngEncoder::new(&mut png).write_image(&rgb, w, h, image::ColorType::Rgb8)?;
    write_bytes_atomic(path, &png)?;
    Ok(())
}

/// Maps `t` in [0, 1] to a jet-like colour: dark blue, blue, cyan, yellow, red, dark red.
fn colormap(t: f64) -> RGBColor {
    const STOPS: [(f64, [f64; 3]); 6] = [
        (0.0, [0.0, 0.0, 143.0]),
        (0.125, [0.0, 0.0, 255.0]),
        (0.375, [0.0, 255.0, 255.0]),
        (0.625, [255.0, 255.0, 0.0]),
        (0.875, [255.0, 0.0, 0.0]),
        (1.0, [128.0, 0.0, 0.0]),
    ];
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
    let i = STOPS
        .iter()
        .rposition(|s| s.0 <= t)
        .unwrap_or(0)
        .min(STOPS.len() - 2);
    let ((t0, c0), (t1, c1)) = (STOPS[i], STOPS[i + 1]);
    let f = (t - t0) / (t1 - t0);
    let mix = |k: usize| (c0[k] + f * (c1[k] - c0[k])).round() as u8;
    RGBColor(mix(0), mix(1), mix(2))
}

/// Pixel geometry of a snapshot figure with equal metres per pixel on both axes.
#[derive(Clone, Copy, Debug, PartialEq)]
struct SnapshotLayout {
    /// Data range actually shown (the requested one, widened to keep the aspect ratio).
    lo: DVec2,
    hi: DVec2,
    /// Plotting-area size, px.
    plot_w: u32,
    plot_h: u32,
    /// Whole image height, px (the width is [`WIDTH`]).
    height: u32,
}

impl SnapshotLayout {
    fn new(lo: DVec2, hi: DVec2) -> Self {
        let size = hi - lo;
        let plot_w = WIDTH - BAR_W - Y_LABEL_W - 2 * MARGIN;
        let plot_h = ((f64::from(plot_w) * size.y / size.x).round() as u32)
            .clamp(PLOT_H_RANGE.0, PLOT_H_RANGE.1);
        // Pixel sizes are whole numbers, and clamped: widen the data range to match them.
        let px = DVec2::new(f64::from(plot_w), f64::from(plot_h));
        let m_per_px = (size / px).max_element();
        let centre = (lo + hi) / 2.0;
        let half = px * m_per_px / 2.0;
        SnapshotLayout {
            lo: centre - half,
            hi: centre + half,
            plot_w,
            plot_h,
            height: TITLE_H + 2 * MARGIN + plot_h + X_LABEL_H,
        }
    }

    /// Pixels per metre (the same on both axes).
    fn px_per_m(&self) -> f64 {
        f64::from(self.plot_w) / (self.hi.x - self.lo.x)
    }
}

/// Plots the particles of `snap` in the box `lo`..`hi` as a PNG: fluid coloured by pressure
/// (scale from its 1st to 99th percentile), walls dark grey, ghosts light grey; `spacing` (m) is
/// the particle spacing, for marker size.
pub fn plot_snapshot(
    path: &Path,
    snap: &Snapshot,
    lo: DVec2,
    hi: DVec2,
    spacing: f64,
    title: &str,
) -> Result<(), PlotError> {
    if !(lo.is_finite() && hi.is_finite() && hi.x > lo.x && hi.y > lo.y) {
        return Err(PlotError::Input(format!("empty plot box {lo}..{hi}")));
    }
    if !(spacing.is_finite() && spacing > 0.0) {
        return Err(PlotError::Input(format!("particle spacing {spacing} m")));
    }
    let n = snap.len();
    if snap.kind.len() != n || snap.pressure.len() != n {
        return Err(PlotError::Input("snapshot arrays differ in length".into()));
    }

    let layout = SnapshotLayout::new(lo, hi);
    // Pressures outside this range get the end colours (`colormap` clamps).
    let (p_lo, p_hi) = pressure_range(snap);
    let spacing_px = spacing * layout.px_per_m();
    // Fluid circles just touch their neighbours; ghosts are drawn smaller to stay unobtrusive.
    let radius = |scale: f64| ((scale * spacing_px).round() as i32).max(1);

    render_png(path, (WIDTH, layout.height), |root| {
        let (title_area, body) = root.split_vertically(TITLE_H);
        let centre = (WIDTH as i32 / 2, TITLE_H as i32 / 2 + 5);
        let title_style = (FAMILY, 26)
            .into_text_style(&title_area)
            .pos(Pos::new(HPos::Center, VPos::Center));
        title_area.draw_text(title, &title_style, centre)?;

        let (plot_area, bar_area) = body.split_horizontally(WIDTH - BAR_W);
        let mut chart = ChartBuilder::on(&plot_area)
            .margin(MARGIN)
            .x_label_area_size(X_LABEL_H)
            .y_label_area_size(Y_LABEL_W)
            .build_cartesian_2d(layout.lo.x..layout.hi.x, layout.lo.y..layout.hi.y)?;
        debug_assert_eq!(
            chart.plotting_area().dim_in_pixel(),
            (layout.plot_w, layout.plot_h)
        );
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("x (m)")
            .y_desc("y (m)")
            .x_label_formatter(&linear_label)
            .y_label_formatter(&linear_label)
            .label_style((FAMILY, 18))
            .axis_desc_style((FAMILY, 20))
            .draw()?;

        // Ghosts first and fluid last, so the fluid is never hidden by the boundary.
        let visible = |p: DVec2| p.cmpge(layout.lo).all() && p.cmple(layout.hi).all();
        let layers = [(Kind::Ghost, 0.35), (Kind::Wall, 0.5), (Kind::Fluid, 0.5)];
        for (kind, scale) in layers {
            let r = radius(scale);
            let points = (0..n).filter(|&i| snap.kind[i] == kind && visible(snap.position[i]));
            chart.draw_series(points.map(|i| {
                let color = match kind {
                    Kind::Fluid => colormap((snap.pressure[i] - p_lo) / (p_hi - p_lo)),
                    Kind::Wall => WALL,
                    Kind::Ghost => GHOST,
                };
                let p = snap.position[i];
                Circle::new((p.x, p.y), r, color.filled())
            }))?;
        }

        draw_colour_bar(&bar_area, p_lo, p_hi)
    })
}

/// The colour scale of the fluid pressures: see [`robust_range`].
fn pressure_range(snap: &Snapshot) -> (f64, f64) {
    let fluid: Vec<f64> = snap
        .kind
        .iter()
        .zip(&snap.pressure)
        .filter(|&(&k, _)| k == Kind::Fluid)
        .map(|(_, &p)| p)
        .collect();
    robust_range(&fluid)
}

/// Lower and upper percentiles of the colour scale, in per cent.
const COLOUR_PERCENTILES: (f64, f64) = (1.0, 99.0);

/// The 1st to 99th percentile of the finite `values`, widened when empty or a single value.
pub(crate) fn robust_range(values: &[f64]) -> (f64, f64) {
    // Percentiles, not min/max: one pressure spike (a particle squeezed against a wall) would
    // otherwise stretch the scale and leave the rest of the field one colour.
    let mut finite: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
    if finite.is_empty() {
        return (0.0, 1.0);
    }
    finite.sort_unstable_by(f64::total_cmp);
    let lo = percentile(&finite, COLOUR_PERCENTILES.0);
    let hi = percentile(&finite, COLOUR_PERCENTILES.1);
    // A (nearly) uniform field still needs a non-empty scale for the colour map and bar.
    let pad = (lo.abs().max(hi.abs()) * 1e-3).max(1.0);
    if hi - lo < 1e-9 * pad {
        (lo - pad, hi + pad)
    } else {
        (lo, hi)
    }
}

/// The `q`-th percentile (0..=100) of non-empty ascending `sorted`, interpolated between ranks.
fn percentile(sorted: &[f64], q: f64) -> f64 {
    // q·(n − 1) first: whole-number ranks then come out exact, e.g. 99·1000/100 = 990.
    let rank = q * (sorted.len() - 1) as f64 / 100.0;
    let (i, f) = (rank.floor() as usize, rank.fract());
    match sorted.get(i + 1) {
        Some(&next) if f > 0.0 => sorted[i] + f * (next - sorted[i]),
        _ => sorted[i],
    }
}

/// A vertical colour bar for the pressure scale `p_lo`..`p_hi`, ticks in Pa, aligned with the plot.
fn draw_colour_bar(
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    p_lo: f64,
    p_hi: f64,
) -> Result<(), PlotError> {
    // Two label lines: the column is too narrow for the whole text on one.
    const LABEL_ROOM: u32 = 50;
    let left = Pos::new(HPos::Left, VPos::Center);
    let top = MARGIN as i32;
    let quantity = (FAMILY, 20).into_text_style(area).pos(left);
    area.draw_text("pressure, Pa", &quantity, (10, top + 12))?;
    // Say that the ends are percentiles, so a reader does not take them for the extremes.
    let (q_lo, q_hi) = COLOUR_PERCENTILES;
    let range = (FAMILY, 16).into_text_style(area).pos(left);
    area.draw_text(&format!("({q_lo}–{q_hi} % range)"), &range, (10, top + 36))?;

    let mut bar = ChartBuilder::on(area)
        .margin_top(MARGIN + LABEL_ROOM)
        .margin_bottom(MARGIN)
        .margin_left(10)
        .x_label_area_size(X_LABEL_H)
        .right_y_label_area_size(90)
        .build_cartesian_2d(0.0..1.0, p_lo..p_hi)?;
    bar.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_labels(6)
        .y_label_formatter(&linear_label)
        .label_style((FAMILY, 16))
        .draw()?;
    const BANDS: usize = 128;
    let dp = (p_hi - p_lo) / BANDS as f64;
    bar.draw_series((0..BANDS).map(|i| {
        let p0 = p_lo + dp * i as f64;
        let colour = colormap((i as f64 + 0.5) / BANDS as f64);
        Rectangle::new([(0.0, p0), (1.0, p0 + dp)], colour.filled())
    }))?;
    bar.draw_series(std::iter::once(Rectangle::new(
        [(0.0, p_lo), (1.0, p_hi)],
        BLACK.stroke_width(1),
    )))?;
    Ok(())
}

/// Axis labels and scales of an x–y plot.
struct Frame<'a> {
    title: &'a str,
    x_label: &'a str,
    y_label: &'a str,
    log_x: bool,
    log_y: bool,
}

/// Plots `series` (lines or markers, one colour each, with a legend) as a PNG; log axes drop
/// points that are not positive.
pub fn plot_xy(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    log_x: bool,
    log_y: bool,
) -> Result<(), PlotError> {
    let usable = |&(x, y): &(f64, f64)| {
        x.is_finite() && y.is_finite() && (!log_x || x > 0.0) && (!log_y || y > 0.0)
    };
    let data: Vec<Vec<(f64, f64)>> = series
        .iter()
        .map(|s| s.points.iter().copied().filter(usable).collect())
        .collect();
    let xs = axis_range(data.iter().flatten().map(|p| p.0), log_x);
    let ys = axis_range(data.iter().flatten().map(|p| p.1), log_y);
    let frame = Frame {
        title,
        x_label,
        y_label,
        log_x,
        log_y,
    };

    // Log and linear axes are different types, hence one call per combination.
    render_png(path, (WIDTH, XY_HEIGHT), |root| {
        let (x, y) = (xs.0..xs.1, ys.0..ys.1);
        match (log_x, log_y) {
            (false, false) => draw_xy(root, &frame, x, y, series, &data),
            (true, false) => draw_xy(root, &frame, log_axis(xs), y, series, &data),
            (false, true) => draw_xy(root, &frame, x, log_axis(ys), series, &data),
            (true, true) => draw_xy(root, &frame, log_axis(xs), log_axis(ys), series, &data),
        }
    })
}

/// A log axis over `lo..hi` with our own ticks: plotters' own ones skip everything below the
/// first power of ten in range and can repeat a label.
fn log_axis((lo, hi): (f64, f64)) -> WithKeyPoints<LogCoord<f64>> {
    let (bold, light) = log_ticks(lo, hi);
    (lo..hi)
        .log_scale()
        .with_key_points(bold)
        .with_light_points(light)
}

/// Labelled and grid-only ticks of a log axis over `lo..hi` (0 < lo < hi).
fn log_ticks(lo: f64, hi: f64) -> (Vec<f64>, Vec<f64>) {
    // m·10^k parsed from decimal text, so the tick is the exact nearest f64 of a round number.
    let tick = |m: u32, k: i32| format!("{m}e{k}").parse::<f64>().unwrap_or(f64::NAN);
    let in_range = |v: &f64| (lo..=hi).contains(v);
    let (k0, k1) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
    let decades = (hi / lo).log10();
    let mantissas: &[u32] = match decades {
        d if d < 0.7 => &[1, 2, 3, 4, 5, 6, 7, 8, 9],
        d if d < 1.5 => &[1, 2, 3, 5],
        d if d < 3.0 => &[1, 2, 5],
        _ => &[1],
    };
    // Beyond about eight decades, label every n-th power of ten only.
    let every = ((decades / 8.0).ceil() as i32).max(1);
    let mut bold: Vec<f64> = (k0..=k1)
        .filter(|k| k.rem_euclid(every) == 0)
        .flat_map(|k| mantissas.iter().map(move |&m| tick(m, k)))
        .filter(in_range)
        .collect();
    if bold.len() < 2 {
        // A narrow range inside one decade: evenly spaced in log, rounded to two digits.
        bold = (0..5)
            .map(|i| lo * (hi / lo).powf(f64::from(i) / 4.0))
            .map(|v| format!("{v:.1e}").parse().unwrap_or(v))
            .filter(in_range)
            .collect();
        bold.dedup();
    }
    let light = if decades <= 8.0 {
        (k0..=k1)
            .flat_map(|k| (1..10).map(move |m| tick(m, k)))
            .filter(in_range)
            .collect()
    } else {
        bold.clone()
    };
    (bold, light)
}

/// The body of [`plot_xy`] for given axis types; `data` holds the usable points of `series`.
fn draw_xy<X, Y>(
    root: &DrawingArea<BitMapBackend<'_>, Shift>,
    frame: &Frame,
    x: X,
    y: Y,
    series: &[Series],
    data: &[Vec<(f64, f64)>],
) -> Result<(), PlotError>
where
    X: AsRangedCoord<Value = f64>,
    Y: AsRangedCoord<Value = f64>,
    X::CoordDescType: ValueFormatter<f64>,
    Y::CoordDescType: ValueFormatter<f64>,
{
    let mut chart = ChartBuilder::on(root)
        .caption(frame.title, (FAMILY, 28))
        .margin(20)
        .x_label_area_size(70)
        .y_label_area_size(100)
        .build_cartesian_2d(x, y)?;
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(frame.x_label)
        .y_desc(frame.y_label)
        .label_style((FAMILY, 18))
        .axis_desc_style((FAMILY, 20))
        .light_line_style(RGBColor(235, 235, 235))
        .bold_line_style(RGBColor(200, 200, 200));
    // Log axes' default labels print raw f64 (e.g. 0.30000000000000004).
    mesh.x_label_formatter(if frame.log_x {
        &tick_label
    } else {
        &linear_label
    })
    .y_label_formatter(if frame.log_y {
        &tick_label
    } else {
        &linear_label
    })
    .draw()?;

    for (i, (s, points)) in series.iter().zip(data).enumerate() {
        let colour = PALETTE[i % PALETTE.len()];
        match s.style {
            SeriesStyle::Line => chart
                .draw_series(LineSeries::new(
                    points.iter().copied(),
                    colour.stroke_width(2),
                ))?
                .label(s.label)
                .legend(move |(x, y)| {
                    PathElement::new([(x, y), (x + 24, y)], colour.stroke_width(2))
                }),
            SeriesStyle::Markers => chart
                .draw_series(points.iter().map(|&p| Circle::new(p, 5, colour.filled())))?
                .label(s.label)
                .legend(move |(x, y)| Circle::new((x + 12, y), 5, colour.filled())),
        };
    }
    if !series.is_empty() {
        chart
            .configure_series_labels()
            .label_font((FAMILY, 18))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()?;
    }
    Ok(())
}

/// The data range of `values` with a 5 % margin (in decades for a log axis), never empty.
fn axis_range(values: impl Iterator<Item = f64>, log: bool) -> (f64, f64) {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    if lo > hi {
        return if log { (1.0, 10.0) } else { (0.0, 1.0) };
    }
    if log {
        let (a, b) = pad_range(lo.log10(), hi.log10());
        (10f64.powf(a), 10f64.powf(b))
    } else {
        pad_range(lo, hi)
    }
}

/// Widens `lo..hi` by 5 % each side, or around the value when it is (nearly) a single one.
fn pad_range(lo: f64, hi: f64) -> (f64, f64) {
    let scale = lo.abs().max(hi.abs());
    if hi - lo <= 1e-12 * scale || hi == lo {
        let d = if scale == 0.0 { 1.0 } else { 0.1 * scale };
        (lo - d, hi + d)
    } else {
        let d = 0.05 * (hi - lo);
        (lo - d, hi + d)
    }
}

/// A linear-axis tick label: plotters' own, without a trailing ".0" on whole numbers.
fn linear_label(v: &f64) -> String {
    let s = RangedCoordf64::format(v);
    s.strip_suffix(".0").map(str::to_owned).unwrap_or(s)
}

/// A short tick label: three significant digits, scientific notation outside 1e-3..1e5.
fn tick_label(v: &f64) -> String {
    let rounded: f64 = format!("{v:.2e}").parse().unwrap_or(*v);
    let a = rounded.abs();
    if a == 0.0 || (1e-3..1e5).contains(&a) {
        return format!("{rounded}");
    }
    // `{:e}` prints the shortest mantissa, e.g. 1e-5 or 2.5e6.
    format!("{rounded:e}")
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashSet;

    /// Decodes the PNG at `path`: (width, height, number of distinct colours).
    fn inspect(path: &Path) -> (u32, u32, usize) {
        let bytes = std::fs::read(path).unwrap();
        let img = image::load_from_memory(&bytes).unwrap().to_rgb8();
        let colours: HashSet<[u8; 3]> = img.pixels().map(|p| p.0).collect();
        (img.width(), img.height(), colours.len())
    }

    /// A small dam: a fluid column with pressure rising with depth, a floor and a left wall.
    fn dam() -> Snapshot {
        let dx = 0.02;
        let mut s = Snapshot::default();
        let mut push = |p: DVec2, kind: Kind, pressure: f64| {
            s.position.push(p);
            s.velocity.push(DVec2::ZERO);
            s.density.push(1000.0);
            s.pressure.push(pressure);
            s.kind.push(kind);
            s.free_surface.push(false);
        };
        for i in 0..20 {
            for j in 0..40 {
                let y = (j as f64 + 0.5) * dx;
                push(
                    DVec2::new((i as f64 + 0.5) * dx, y),
                    Kind::Fluid,
                    9810.0 * (0.8 - y),
                );
            }
        }
        for i in -2..100 {
            push(DVec2::new(i as f64 * dx, 0.0), Kind::Wall, 0.0);
            push(DVec2::new(i as f64 * dx, -dx), Kind::Ghost, 0.0);
        }
        for j in 1..60 {
            push(DVec2::new(0.0, j as f64 * dx), Kind::Wall, 0.0);
            push(DVec2::new(-dx, j as f64 * dx), Kind::Ghost, 0.0);
        }
        s
    }

    #[test]
    fn snapshot_png_has_expected_size_and_colours() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("snap.png");
        let (lo, hi) = (DVec2::new(-0.05, -0.05), DVec2::new(2.0, 1.2));
        plot_snapshot(&path, &dam(), lo, hi, 0.02, "dam break, t·√(g/H) = 0.50").unwrap();
        let (w, h, colours) = inspect(&path);
        assert_eq!(w, WIDTH);
        assert_eq!(h, SnapshotLayout::new(lo, hi).height);
        // White, greys, a colour ramp and anti-aliased text.
        assert!(colours > 50, "only {colours} colours");
        // Atomic write: nothing but the PNG in the folder.
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn snapshot_with_uniform_or_no_fluid_pressure_still_plots() {
        let dir = tempfile::tempdir().unwrap();
        let mut snap = dam();
        snap.pressure.iter_mut().for_each(|p| *p = 5.0);
        let (lo, hi) = (DVec2::splat(-0.1), DVec2::new(2.0, 1.2));
        plot_snapshot(&dir.path().join("a.png"), &snap, lo, hi, 0.02, "uniform").unwrap();
        plot_snapshot(
            &dir.path().join("b.png"),
            &Snapshot::default(),
            lo,
            hi,
            0.02,
            "empty",
        )
        .unwrap();
        assert_eq!(inspect(&dir.path().join("b.png")).0, WIDTH);
    }

    #[test]
    fn robust_range_ignores_one_huge_outlier() {
        let mut values: Vec<f64> = (0..=1000).map(f64::from).collect();
        let clean = robust_range(&values);
        // Percentiles of 0..=1000 interpolated between ranks: exactly 10 and 990.
        assert_eq!(clean, (10.0, 990.0));
        // A spike beyond the 99th percentile, high or low, leaves the range as it was; min/max
        // would give 1e12 (or -1e12).
        values[1000] = 1e12;
        assert_eq!(robust_range(&values), clean);
        values[1000] = 1000.0;
        values[0] = -1e12;
        assert_eq!(robust_range(&values), clean);
    }

    #[test]
    fn robust_range_survives_degenerate_input() {
        assert_eq!(robust_range(&[]), (0.0, 1.0));
        assert_eq!(robust_range(&[f64::NAN, f64::INFINITY]), (0.0, 1.0));
        let (lo, hi) = robust_range(&[5.0; 7]);
        assert!(lo < 5.0 && hi > 5.0, "{lo}..{hi}");
        let (lo, hi) = robust_range(&[2.0]);
        assert!(lo < 2.0 && hi > 2.0, "{lo}..{hi}");
        // Non-finite values are left out, not sorted to one end of the scale.
        let (lo, hi) = robust_range(&[f64::NEG_INFINITY, 0.0, 100.0, f64::NAN, f64::INFINITY]);
        assert!(
            (lo - 1.0).abs() < 1e-12 && (hi - 99.0).abs() < 1e-12,
            "{lo}..{hi}"
        );
    }

    #[test]
    fn pressure_range_uses_fluid_only() {
        let mut snap = dam();
        let fluid = pressure_range(&snap);
        // A spike on a wall particle and on one fluid particle.
        let wall = snap.kind.iter().position(|&k| k == Kind::Wall).unwrap();
        snap.pressure[wall] = 1e9;
        snap.pressure[0] = 1e9;
        let (lo, hi) = pressure_range(&snap);
        assert_eq!(lo, fluid.0);
        assert!(hi <= 9810.0 * 0.8, "{hi}");
        let dir = tempfile::tempdir().unwrap();
        let (a, b) = (DVec2::splat(-0.1), DVec2::new(2.0, 1.2));
        plot_snapshot(&dir.path().join("spike.png"), &snap, a, b, 0.02, "spike").unwrap();
    }

    #[test]
    fn snapshot_rejects_bad_box() {
        let dir = tempfile::tempdir().unwrap();
        let err = plot_snapshot(
            &dir.path().join("x.png"),
            &dam(),
            DVec2::ONE,
            DVec2::ZERO,
            0.02,
            "",
        )
        .unwrap_err();
        assert!(matches!(err, PlotError::Input(_)));
    }

    #[test]
    fn layout_keeps_equal_scale() {
        for (lo, hi) in [
            (DVec2::ZERO, DVec2::new(3.22, 1.8)),
            (DVec2::ZERO, DVec2::new(1.0, 10.0)), // tall: height clamped
            (DVec2::ZERO, DVec2::new(10.0, 0.1)), // flat: height clamped
        ] {
            let l = SnapshotLayout::new(lo, hi);
            let sx = (l.hi.x - l.lo.x) / f64::from(l.plot_w);
            let sy = (l.hi.y - l.lo.y) / f64::from(l.plot_h);
            assert!((sx / sy - 1.0).abs() < 1e-12, "{sx} vs {sy}");
            // The requested box is always inside the shown one.
            assert!(l.lo.cmple(lo).all() && l.hi.cmpge(hi).all());
        }
    }

    #[test]
    fn colormap_runs_blue_to_red() {
        let RGBColor(r0, _, b0) = colormap(0.0);
        let RGBColor(r1, _, b1) = colormap(1.0);
        assert!(b0 > 100 && r0 == 0);
        assert!(r1 > 100 && b1 == 0);
        assert_eq!(colormap(-1.0), colormap(0.0));
        assert_eq!(colormap(2.0), colormap(1.0));
        assert_eq!(colormap(f64::NAN), colormap(0.0));
    }

    #[test]
    fn xy_plots_linear_and_log() {
        let dir = tempfile::tempdir().unwrap();
        let sim: Vec<(f64, f64)> = (0..50)
            .map(|i| (i as f64 * 0.06, 1.0 + 0.5 * (i as f64 * 0.06).powi(2)))
            .collect();
        let exp = [(0.0, 1.0), (0.4, 1.1), (1.0, 1.4), (2.0, 3.0), (-1.0, -1.0)];
        let series = [
            Series {
                label: "simulation",
                points: &sim,
                style: SeriesStyle::Line,
            },
            Series {
                label: "Martin & Moyce",
                points: &exp,
                style: SeriesStyle::Markers,
            },
        ];
        for (log_x, log_y) in [(false, false), (true, false), (false, true), (true, true)] {
            let path = dir.path().join(format!("xy_{log_x}_{log_y}.png"));
            plot_xy(
                &path,
                "surge front",
                "T = t·√(g/L)",
                "Z = x/L",
                &series,
                log_x,
                log_y,
            )
            .unwrap();
            let (w, h, colours) = inspect(&path);
            assert_eq!((w, h), (WIDTH, XY_HEIGHT));
            assert!(colours > 10, "only {colours} colours");
        }
    }

    #[test]
    fn xy_handles_empty_and_degenerate_data() {
        let dir = tempfile::tempdir().unwrap();
        let one = [(2.0, 3.0)];
        let negative = [(-1.0, -2.0)];
        let series = [
            Series {
                label: "one point",
                points: &one,
                style: SeriesStyle::Markers,
            },
            Series {
                label: "dropped on log axes",
                points: &negative,
                style: SeriesStyle::Line,
            },
        ];
        plot_xy(
            &dir.path().join("a.png"),
            "one",
            "x",
            "y",
            &series,
            true,
            true,
        )
        .unwrap();
        plot_xy(
            &dir.path().join("b.png"),
            "none",
            "x",
            "y",
            &[],
            false,
            false,
        )
        .unwrap();
        plot_xy(
            &dir.path().join("c.png"),
            "none",
            "x",
            "y",
            &series[1..],
            true,
            true,
        )
        .unwrap();
    }

    #[test]
    fn ranges_are_padded_and_never_empty() {
        assert_eq!(axis_range([].into_iter(), false), (0.0, 1.0));
        assert_eq!(axis_range([].into_iter(), true), (1.0, 10.0));
        let (lo, hi) = axis_range([0.0, 10.0].into_iter(), false);
        assert!((lo + 0.5).abs() < 1e-12 && (hi - 10.5).abs() < 1e-12);
        let (lo, hi) = axis_range([5.0, 5.0].into_iter(), false);
        assert!(lo < 5.0 && hi > 5.0);
        let (lo, hi) = axis_range([0.0].into_iter(), false);
        assert!(lo < 0.0 && hi > 0.0);
        let (lo, hi) = axis_range([1e-3, 1e3].into_iter(), true);
        assert!(lo < 1e-3 && lo > 0.0 && hi > 1e3);
    }

    #[test]
    fn log_ticks_are_round_and_cover_the_range() {
        let (bold, light) = log_ticks(0.018, 0.33);
        assert_eq!(bold, [0.02, 0.03, 0.05, 0.1, 0.2, 0.3]);
        assert!(light.contains(&0.04) && light.contains(&0.09));
        let (bold, _) = log_ticks(0.8, 45.0);
        assert_eq!(bold, [1.0, 2.0, 5.0, 10.0, 20.0]);
        let (bold, light) = log_ticks(1e-20, 1e20);
        assert!(bold.len() >= 2 && bold.len() <= 12, "{bold:?}");
        assert_eq!(bold, light);
        let (bold, _) = log_ticks(2.1, 2.9);
        assert!(
            bold.len() >= 2 && bold.windows(2).all(|w| w[0] < w[1]),
            "{bold:?}"
        );
    }

    #[test]
    fn linear_labels_drop_trailing_zero() {
        assert_eq!(linear_label(&5000.0), "5000");
        assert_eq!(linear_label(&0.25), "0.25");
    }

    #[test]
    fn tick_labels_are_short() {
        assert_eq!(tick_label(&0.30000000000000004), "0.3");
        assert_eq!(tick_label(&100.0), "100");
        assert_eq!(tick_label(&1e-5), "1e-5");
        assert_eq!(tick_label(&2.5e6), "2.5e6");
        assert_eq!(tick_label(&0.0), "0");
    }
}
