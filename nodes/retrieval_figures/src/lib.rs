//! The run's figures, drawn with `plotters`: every figure in the world frame
//! (REP-103, metres) over one extent shared by all figures of a run (the
//! table by default), at the same scale on both axes, with labelled axes, a
//! title, and a legend or a colour bar beside the plot, never over it. The
//! font (DejaVu Sans, its licence in `fonts/`) is compiled in, so a figure
//! renders the same on every machine.
//!
//! A figure is data: an optional raster layer (a colour for a world point,
//! sampled once per pixel of the plot), then shapes in world coordinates,
//! drawn in order. The nodes build it; nothing else of `plotters` leaks.

use std::path::Path;
use std::sync::Once;

use plotters::coord::ReverseCoordTranslate;
use plotters::prelude::*;
use plotters::style::colors::colormaps::ViridisRGB;

/// An RGB colour.
pub type Rgb = (u8, u8, u8);

const FONT: &[u8] = include_bytes!("../fonts/DejaVuSans.ttf");
const FAMILY: &str = "sans-serif";
/// Picture size, pixels.
const WIDTH: u32 = 860;
const HEIGHT: u32 = 700;
/// Width of the side panel (legend or colour bar), pixels.
const SIDE: u32 = 210;

fn font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // A compiled-in, valid TrueType file: this cannot fail, and if it
        // did the text would be missing, not the figure.
        let _ = plotters::style::register_font(FAMILY, FontStyle::Normal, FONT);
    });
}

/// The world rectangle a figure shows, metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Extent {
    /// Lower x.
    pub x0: f64,
    /// Lower y.
    pub y0: f64,
    /// Upper x.
    pub x1: f64,
    /// Upper y.
    pub y1: f64,
}

impl Extent {
    /// From `[x_min, y_min, x_max, y_max]`.
    pub fn from_corners(v: &[f64]) -> Result<Self, String> {
        match v {
            [x0, y0, x1, y1] if v.iter().all(|c| c.is_finite()) && x1 > x0 && y1 > y0 => Ok(Self {
                x0: *x0,
                y0: *y0,
                x1: *x1,
                y1: *y1,
            }),
            _ => Err(format!(
                "a figure extent is [x_min, y_min, x_max, y_max] with x_max > x_min and y_max > y_min, got {v:?}"
            )),
        }
    }

    /// This extent grown along its shorter side about its centre, so that
    /// it has the aspect `width / height` (the same scale on both axes).
    #[must_use]
    pub fn with_aspect(&self, width: f64, height: f64) -> Self {
        let (w, h) = (self.x1 - self.x0, self.y1 - self.y0);
        let (cx, cy) = (0.5 * (self.x0 + self.x1), 0.5 * (self.y0 + self.y1));
        let aspect = width / height;
        let (w, h) = if w / h < aspect {
            (h * aspect, h)
        } else {
            (w, w / aspect)
        };
        Self {
            x0: cx - 0.5 * w,
            y0: cy - 0.5 * h,
            x1: cx + 0.5 * w,
            y1: cy + 0.5 * h,
        }
    }
}

/// What is drawn over the raster, in world coordinates (metres).
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// A filled polygon, `alpha` in [0, 1].
    Fill {
        /// Corners.
        points: Vec<(f64, f64)>,
        /// Colour.
        colour: Rgb,
        /// Opacity.
        alpha: f64,
    },
    /// A polyline (closed: back to its first point), `width` pixels.
    Line {
        /// Points.
        points: Vec<(f64, f64)>,
        /// Colour.
        colour: Rgb,
        /// Width, pixels.
        width: u32,
        /// Closed.
        closed: bool,
    },
    /// An arrow from `from` to `to`, head at `to`.
    Arrow {
        /// Tail.
        from: (f64, f64),
        /// Head.
        to: (f64, f64),
        /// Colour.
        colour: Rgb,
    },
    /// A cross of `size` pixels.
    Cross {
        /// Centre.
        at: (f64, f64),
        /// Colour.
        colour: Rgb,
        /// Half size, pixels.
        size: i32,
    },
    /// Text centred on `at`, on a white box.
    Label {
        /// Centre.
        at: (f64, f64),
        /// Text.
        text: String,
        /// Colour.
        colour: Rgb,
    },
}

/// One legend entry.
#[derive(Debug, Clone, PartialEq)]
pub enum Key {
    /// A filled square.
    Fill(Rgb, String),
    /// A line.
    Line(Rgb, String),
    /// Text only (a heading or a note).
    Note(String),
}

/// The side panel.
#[derive(Debug, Clone, PartialEq)]
pub enum Side {
    /// Entries from the top.
    Legend(Vec<Key>),
    /// A colour bar of the viridis map from 0 to `max`, labelled `label`,
    /// then the entries below it.
    ColourBar {
        /// Axis label (with its unit).
        label: String,
        /// Value at the top.
        max: f64,
        /// Entries under the bar.
        keys: Vec<Key>,
    },
}

/// The colour of `v` in [0, max] on the colour bar's map (viridis).
#[must_use]
pub fn viridis(v: f64, max: f64) -> Rgb {
    let c: RGBColor =
        ViridisRGB.get_color_normalized(v.clamp(0.0, max), 0.0, max.max(f64::MIN_POSITIVE));
    (c.0, c.1, c.2)
}

/// Scales a colour's brightness by `k` in [0, 1].
#[must_use]
#[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
pub fn shade(c: Rgb, k: f64) -> Rgb {
    let f = |v: u8| (f64::from(v) * k.clamp(0.0, 1.0)).round() as u8;
    (f(c.0), f(c.1), f(c.2))
}

/// A figure.
pub struct Figure<'a> {
    /// Title (scene, scan, attempt).
    pub title: String,
    /// World rectangle shown (grown to the plot's aspect).
    pub extent: Extent,
    /// Per world point (x, y): its colour, or none (background).
    pub raster: Option<&'a dyn Fn(f64, f64) -> Option<Rgb>>,
    /// Shapes over the raster, in order.
    pub shapes: Vec<Shape>,
    /// Legend or colour bar.
    pub side: Side,
}

impl std::fmt::Debug for Figure<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Figure")
            .field("title", &self.title)
            .field("extent", &self.extent)
            .field("raster", &self.raster.is_some())
            .field("shapes", &self.shapes.len())
            .finish_non_exhaustive()
    }
}

fn rgb(c: Rgb) -> RGBColor {
    RGBColor(c.0, c.1, c.2)
}

fn err(e: impl std::fmt::Display) -> String {
    e.to_string()
}

/// Writes `fig` to `path` as PNG.
pub fn write_png(path: &Path, fig: &Figure<'_>) -> Result<(), String> {
    font();
    let root = BitMapBackend::new(path, (WIDTH, HEIGHT)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let (plot, side) = root.split_horizontally(WIDTH - SIDE);
    let build = |ex: Extent| {
        ChartBuilder::on(&plot)
            .caption(&fig.title, (FAMILY, 17))
            .margin(14)
            .x_label_area_size(44)
            .y_label_area_size(60)
            .build_cartesian_2d(ex.x0..ex.x1, ex.y0..ex.y1)
    };
    // The plotting area's size fixes the aspect that gives both axes one scale.
    let (px, py) = build(fig.extent)
        .map_err(err)?
        .plotting_area()
        .get_pixel_range();
    let extent = fig
        .extent
        .with_aspect(f64::from(px.end - px.start), f64::from(py.end - py.start));
    let mut chart = build(extent).map_err(err)?;
    if let Some(raster) = fig.raster {
        let (px, py) = chart.plotting_area().get_pixel_range();
        let spec = chart.as_coord_spec().clone();
        for y in py {
            for x in px.clone() {
                if let Some(c) = spec
                    .reverse_translate((x, y))
                    .and_then(|(wx, wy)| raster(wx, wy))
                {
                    root.draw_pixel((x, y), &rgb(c)).map_err(err)?;
                }
            }
        }
    }
    chart
        .configure_mesh()
        .x_desc("x (m, world frame)")
        .y_desc("y (m, world frame)")
        .x_label_formatter(&|v| tick(*v))
        .y_label_formatter(&|v| tick(*v))
        .label_style((FAMILY, 13))
        .axis_desc_style((FAMILY, 14))
        .bold_line_style(BLACK.mix(0.12))
        .light_line_style(BLACK.mix(0.04))
        .draw()
        .map_err(err)?;
    for s in &fig.shapes {
        draw_shape(&mut chart, s)?;
    }
    match &fig.side {
        Side::Legend(keys) => draw_keys(&side, keys, 40)?,
        Side::ColourBar { label, max, keys } => {
            let bottom = colour_bar(&side, label, *max)?;
            draw_keys(&side, keys, bottom + 16)?;
        }
    }
    root.present().map_err(err)
}

/// A tick label in metres (no "-0.00").
fn tick(v: f64) -> String {
    if v.abs() < 5e-4 {
        "0.00".into()
    } else {
        format!("{v:.2}")
    }
}

type Chart<'a, 'b> = ChartContext<
    'a,
    BitMapBackend<'b>,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

fn draw_shape(chart: &mut Chart<'_, '_>, s: &Shape) -> Result<(), String> {
    match s {
        Shape::Fill {
            points,
            colour,
            alpha,
        } => chart
            .draw_series(std::iter::once(Polygon::new(
                points.clone(),
                rgb(*colour).mix(*alpha).filled(),
            )))
            .map(|_| ())
            .map_err(err),
        Shape::Line {
            points,
            colour,
            width,
            closed,
        } => {
            let mut pts = points.clone();
            if *closed && let Some(&first) = points.first() {
                pts.push(first);
            }
            chart
                .draw_series(std::iter::once(PathElement::new(
                    pts,
                    rgb(*colour).stroke_width(*width),
                )))
                .map(|_| ())
                .map_err(err)
        }
        Shape::Arrow { from, to, colour } => {
            let (dx, dy) = (to.0 - from.0, to.1 - from.1);
            let len = dx.hypot(dy).max(1e-9);
            let (ux, uy) = (dx / len, dy / len);
            let head = (0.25 * len).min(0.012);
            let wing = |s: f64| {
                (
                    to.0 - head * ux - s * 0.5 * head * uy,
                    to.1 - head * uy + s * 0.5 * head * ux,
                )
            };
            let style = rgb(*colour).stroke_width(3);
            chart
                .draw_series([
                    PathElement::new(vec![*from, *to], style),
                    PathElement::new(vec![wing(1.0), *to, wing(-1.0)], style),
                ])
                .map(|_| ())
                .map_err(err)
        }
        Shape::Cross { at, colour, size } => {
            let style = rgb(*colour).stroke_width(2);
            let size = *size;
            chart
                .draw_series(std::iter::once(
                    EmptyElement::at(*at) + Cross::new((0, 0), size, style),
                ))
                .map(|_| ())
                .map_err(err)
        }
        Shape::Label { at, text, colour } => {
            let colour = rgb(*colour);
            let style = TextStyle::from((FAMILY, 13).into_font())
                .color(&colour)
                .pos(plotters::style::text_anchor::Pos::new(
                    plotters::style::text_anchor::HPos::Center,
                    plotters::style::text_anchor::VPos::Center,
                ));
            let (w, h) = chart
                .plotting_area()
                .estimate_text_size(text, &style)
                .map_err(err)?;
            let (w, h) = (
                i32::try_from(w).unwrap_or(0) / 2 + 3,
                i32::try_from(h).unwrap_or(0) / 2 + 2,
            );
            chart
                .draw_series(std::iter::once(
                    EmptyElement::at(*at)
                        + Rectangle::new([(-w, -h), (w, h)], WHITE.mix(0.85).filled())
                        + Text::new(text.clone(), (0, 0), style.clone()),
                ))
                .map(|_| ())
                .map_err(err)
        }
    }
}

type Area<'b> = DrawingArea<BitMapBackend<'b>, plotters::coord::Shift>;

/// Legend entries from pixel row `top` of the side panel.
fn draw_keys(side: &Area<'_>, keys: &[Key], top: i32) -> Result<(), String> {
    let text = (FAMILY, 13).into_font();
    for (k, key) in keys.iter().enumerate() {
        let y = top + 22 * i32::try_from(k).unwrap_or(0);
        let (label, x) = match key {
            Key::Fill(c, label) => {
                side.draw(&Rectangle::new([(8, y - 6), (24, y + 6)], rgb(*c).filled()))
                    .map_err(err)?;
                (label, 32)
            }
            Key::Line(c, label) => {
                side.draw(&PathElement::new(
                    vec![(6, y), (26, y)],
                    rgb(*c).stroke_width(3),
                ))
                .map_err(err)?;
                (label, 32)
            }
            Key::Note(label) => (label, 6),
        };
        side.draw(&Text::new(label.clone(), (x, y - 7), text.clone()))
            .map_err(err)?;
    }
    Ok(())
}

/// A vertical colour bar in the side panel; returns the pixel row below it.
fn colour_bar(side: &Area<'_>, label: &str, max: f64) -> Result<i32, String> {
    let (w, h) = side.dim_in_pixel();
    let bar_h = i32::try_from(h).unwrap_or(0) / 2;
    let area = side.margin(40, 0, 8, i32::try_from(w).unwrap_or(0) - 120);
    let (area, _) = area.split_vertically(bar_h + 30);
    let mut chart = ChartBuilder::on(&area)
        .margin(6)
        .y_label_area_size(48)
        .build_cartesian_2d(0.0..1.0, 0.0..max)
        .map_err(err)?;
    chart
        .configure_mesh()
        .disable_x_axis()
        .disable_x_mesh()
        .disable_y_mesh()
        .y_desc(label)
        .y_label_formatter(&|v| format!("{v:.0}"))
        .label_style((FAMILY, 12))
        .axis_desc_style((FAMILY, 13))
        .draw()
        .map_err(err)?;
    let steps = 100;
    chart
        .draw_series((0..steps).map(|i| {
            let (a, b) = (
                max * f64::from(i) / f64::from(steps),
                max * f64::from(i + 1) / f64::from(steps),
            );
            Rectangle::new(
                [(0.0, a), (1.0, b)],
                rgb(viridis(0.5 * (a + b), max)).filled(),
            )
        }))
        .map_err(err)?;
    Ok(40 + bar_h + 30)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn extent_grows_along_its_shorter_side_to_the_aspect() {
        let e = Extent::from_corners(&[-0.3, -0.3, 0.3, 0.3]).expect("valid");
        let g = e.with_aspect(600.0, 300.0);
        assert!((g.x1 - g.x0 - 1.2).abs() < 1e-12 && (g.y1 - g.y0 - 0.6).abs() < 1e-12);
        assert!((g.x0 + g.x1).abs() < 1e-12 && (g.y0 + g.y1).abs() < 1e-12);
        let g = e.with_aspect(300.0, 600.0);
        assert!((g.x1 - g.x0 - 0.6).abs() < 1e-12 && (g.y1 - g.y0 - 1.2).abs() < 1e-12);
        assert!(Extent::from_corners(&[0.0, 0.0, 0.0, 1.0]).is_err());
        assert!(Extent::from_corners(&[0.0, 0.0, 1.0]).is_err());
    }

    #[test]
    fn a_figure_is_written_with_its_raster_where_the_world_says() {
        let dir = std::env::temp_dir().join(format!("retrieval_figures_{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        let path = dir.join("f.png");
        let raster = |x: f64, y: f64| (x > 0.0 && y > 0.0).then_some((200, 0, 0));
        let fig = Figure {
            title: "test".into(),
            extent: Extent::from_corners(&[-0.3, -0.3, 0.3, 0.3]).expect("valid"),
            raster: Some(&raster),
            shapes: vec![Shape::Label {
                at: (-0.15, -0.15),
                text: "#1".into(),
                colour: (0, 0, 0),
            }],
            side: Side::ColourBar {
                label: "height (mm)".into(),
                max: 170.0,
                keys: vec![Key::Fill((90, 90, 90), "no return".into())],
            },
        };
        write_png(&path, &fig).expect("written");
        let decoder = png::Decoder::new(std::io::BufReader::new(
            std::fs::File::open(&path).expect("read back"),
        ));
        let mut reader = decoder.read_info().expect("a PNG");
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).expect("one frame");
        assert_eq!((info.width, info.height), (WIDTH, HEIGHT));
        let px = |x: u32, y: u32| {
            let o = ((y * info.width + x) * 3) as usize;
            (buf[o], buf[o + 1], buf[o + 2])
        };
        // The raster's quadrant (x > 0, y > 0: right and up) is red, the
        // others are not; red pixels lie only in the plot, never the panel.
        let red: Vec<(u32, u32)> = (0..info.height)
            .flat_map(|y| (0..info.width).map(move |x| (x, y)))
            .filter(|&(x, y)| px(x, y) == (200, 0, 0))
            .collect();
        assert!(red.len() > 10_000, "{} red pixels", red.len());
        let (cx, cy) = red.iter().fold((0u64, 0u64), |a, p| {
            (a.0 + u64::from(p.0), a.1 + u64::from(p.1))
        });
        let n = red.len() as u64;
        let plot_mid = u64::from(WIDTH - SIDE) / 2;
        assert!(
            cx / n > plot_mid && cy / n < u64::from(HEIGHT) / 2,
            "red centred at {:?}",
            (cx / n, cy / n)
        );
        assert!(red.iter().all(|p| p.0 < WIDTH - SIDE));
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn viridis_runs_dark_to_bright() {
        let lum = |c: Rgb| u32::from(c.0) + u32::from(c.1) + u32::from(c.2);
        assert!(lum(viridis(0.0, 1.0)) < lum(viridis(1.0, 1.0)));
        assert_eq!(viridis(-1.0, 1.0), viridis(0.0, 1.0));
    }
}
