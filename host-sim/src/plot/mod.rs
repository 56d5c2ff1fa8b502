//! Plots for people: fire fronts at chosen times drawn over each other, and line charts
//! ([`lines`]), as PNG or SVG.
//!
//! Each front is drawn in its own colour (the Okabe–Ito palette, which stays distinct for
//! colour-blind readers, while there are at most [`PALETTE`]`.len()` fronts; evenly spaced hues
//! beyond), with a light fill of the area it encloses, on axes in metres at equal aspect (a
//! metre is as long east as north), with a legend of the frame times and burned areas to the
//! right of the map.
//!
//! Text needs a font, and a fresh machine has none: text is set in Noto Sans Regular
//! (Apache-2.0), embedded in the binary from the `ttf-noto-sans` crate, and drawn into the PNG
//! by [`typeset`] with `ab_glyph`, so nothing is read from the system (no fontconfig, no
//! `/usr/share/fonts`). The SVG names the `sans-serif` family and leaves the glyphs to the
//! viewer; the embedded font measures its text for the layout.
//!
//! ```
//! use firetrack_sim::fire::{Front, Ring};
//! use firetrack_sim::plot::{self, Format, Options};
//!
//! let square = |t_s: f64, r: f64| Front {
//!     t_s,
//!     rings: vec![Ring::new(vec![(-r, -r), (r, -r), (r, r), (-r, r)])],
//! };
//! let options = Options { format: Format::Svg, ..Options::new("two squares") };
//! let svg = plot::fronts(&[square(100.0, 50.0), square(200.0, 90.0)], &options).unwrap();
//! let svg = String::from_utf8(svg).unwrap();
//! assert!(svg.contains("200 s"));
//! ```

pub mod lines;
pub mod sim;
pub mod typeset;

use std::fmt;
use std::path::Path;

use ab_glyph::FontRef;
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::fire::Front;
use typeset::{Glyphs, Typeset};

/// The font family the SVG names; the PNG, and the layout of both, use the embedded
/// [`ttf_noto_sans::REGULAR`].
pub const FONT_FAMILY: &str = "sans-serif";

// plotters font sizes are 1.24 em (see `typeset`): 16 px ticks are set at an em of 12.9 px.
const TITLE_PX: u32 = 24;
const TICK_PX: u32 = 16;
const AXIS_PX: u32 = 18;
const LEGEND_PX: u32 = 17;

/// Front colours, in order of time (Okabe & Ito 2008, without its yellow and black, which do
/// not show on white or against the axes).
pub const PALETTE: [(u8, u8, u8); 6] =
    [(0, 114, 178), (213, 94, 0), (0, 158, 115), (204, 121, 167), (230, 159, 0), (86, 180, 233)];

/// Background colour of the whole image.
pub const BACKGROUND: (u8, u8, u8) = (255, 255, 255);

/// Smallest image side accepted, px.
pub const MIN_SIDE_PX: u32 = 200;
/// Largest image side accepted, px: a 10 000 × 10 000 RGB buffer is already 300 MB.
pub const MAX_SIDE_PX: u32 = 10_000;

/// Legend layout, px: the sample line, the gap before its label, the space around the legend.
const LEGEND_LINE_PX: i32 = 28;
const LEGEND_GAP_PX: i32 = 8;
const LEGEND_PAD_PX: i32 = 14;
const LEGEND_HEADER: [&str; 2] = ["time since ignition,", "area burned"];
const MARGIN_PX: u32 = 12;
const X_LABEL_AREA_PX: u32 = 50;
const Y_LABEL_AREA_PX: u32 = 72;
/// Space left around the fronts when the extent is fitted to them, as a fraction of the larger
/// side of their bounding box.
const FIT_PADDING: f64 = 0.06;

/// The image format.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// 8-bit RGB PNG.
    Png,
    /// SVG 1.1 text.
    Svg,
}

impl Format {
    /// The format a file name asks for by its extension (`.png`, `.svg`, any case).
    pub fn from_path(path: &Path) -> Option<Self> {
        let ext = path.extension()?.to_str()?;
        if ext.eq_ignore_ascii_case("png") {
            Some(Self::Png)
        } else if ext.eq_ignore_ascii_case("svg") {
            Some(Self::Svg)
        } else {
            None
        }
    }
}

/// A rectangle of the local frame: `((x_min, y_min), (x_max, y_max))`, m.
pub type Bounds = ((f64, f64), (f64, f64));

/// How a plot looks.
#[derive(Clone, Debug, PartialEq)]
pub struct Options {
    /// Image format.
    pub format: Format,
    /// Width and height, px (for SVG, the user units of its view box).
    pub size_px: (u32, u32),
    /// Title above the map.
    pub title: String,
    /// Region to show, m; `None` fits the fronts. Either way it is widened on one axis to
    /// keep the aspect equal.
    pub extent_m: Option<Bounds>,
}

impl Options {
    /// A 1000 × 800 px PNG with this title, fitted to the fronts.
    pub fn new(title: &str) -> Self {
        Self { format: Format::Png, size_px: (1000, 800), title: title.to_owned(), extent_m: None }
    }
}

/// Why a plot could not be drawn.
#[derive(Clone, Debug, PartialEq)]
pub enum Error {
    /// No front holds a ring: there is nothing to draw.
    NothingToDraw,
    /// No series of a line chart holds a point that can be drawn.
    NoPoints,
    /// Width or height outside [`MIN_SIDE_PX`]`..=`[`MAX_SIDE_PX`].
    BadSize {
        /// Width asked for, px.
        width: u32,
        /// Height asked for, px.
        height: u32,
    },
    /// An extent that is not finite, or empty on an axis.
    BadExtent,
    /// A front time or point that is NaN or infinite.
    NotFinite {
        /// Index of the front.
        front: usize,
    },
    /// The embedded font was rejected (a build problem, not an input one).
    Font,
    /// The drawing library failed.
    Draw(String),
    /// PNG encoding failed.
    Encode(String),
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NothingToDraw => write!(f, "nothing to plot: no front has a ring"),
            Self::NoPoints => write!(f, "nothing to plot: no series has a finite point"),
            Self::BadSize { width, height } => write!(
                f,
                "image size {width} × {height} px: each side must be {MIN_SIDE_PX} to {MAX_SIDE_PX} px"
            ),
            Self::BadExtent => write!(f, "plot extent must be finite and non-empty on both axes"),
            Self::NotFinite { front } => write!(f, "front {front} holds a non-finite time or point"),
            Self::Font => write!(f, "the embedded font could not be loaded"),
            Self::Draw(e) => write!(f, "drawing failed: {e}"),
            Self::Encode(e) => write!(f, "PNG encoding failed: {e}"),
        }
    }
}

impl std::error::Error for Error {}

/// Colour of front `index` of `count`: the [`PALETTE`] while it lasts, evenly spaced hues
/// (at full saturation, 80 % value) beyond.
pub fn colour(index: usize, count: usize) -> (u8, u8, u8) {
    if count <= PALETTE.len() {
        return PALETTE.get(index).copied().unwrap_or((0, 0, 0));
    }
    let h = 6.0 * index as f64 / count as f64;
    let v = 0.8 * 255.0;
    let x = v * (1.0 - (h % 2.0 - 1.0).abs());
    let (r, g, b) = match h as u32 {
        0 => (v, x, 0.0),
        1 => (x, v, 0.0),
        2 => (0.0, v, x),
        3 => (0.0, x, v),
        4 => (x, 0.0, v),
        _ => (v, 0.0, x),
    };
    (r.round() as u8, g.round() as u8, b.round() as u8)
}

/// Legend text of a front: its time and the area its rings enclose.
pub fn legend_label(front: &Front) -> String {
    format!("{} s   {:.2} km²", format_time_s(front.t_s), front.area_m2() / 1e6)
}

/// A time in seconds as a person writes it: whole seconds without decimals, else to 0.1 s.
pub fn format_time_s(t_s: f64) -> String {
    let tenths = (t_s * 10.0).round() / 10.0;
    if tenths.fract() == 0.0 { format!("{tenths:.0}") } else { format!("{tenths:.1}") }
}

/// `bounds` widened on one axis, about its centre, so that the region fills `pixels` with
/// square pixels: the same metres per pixel on both axes.
pub fn equal_aspect(bounds: Bounds, pixels: (u32, u32)) -> Bounds {
    let ((x0, y0), (x1, y1)) = bounds;
    let (w, h) = (f64::from(pixels.0.max(1)), f64::from(pixels.1.max(1)));
    let m_per_px = ((x1 - x0) / w).max((y1 - y0) / h);
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    let (hx, hy) = (0.5 * m_per_px * w, 0.5 * m_per_px * h);
    ((cx - hx, cy - hy), (cx + hx, cy + hy))
}

/// Bounding box of every ring point of `fronts`, or `None` if there is none.
pub fn fronts_bounds(fronts: &[Front]) -> Option<Bounds> {
    fronts
        .iter()
        .flat_map(|f| &f.rings)
        .filter_map(|r| r.bounds_m())
        .reduce(|a, b| ((a.0.0.min(b.0.0), a.0.1.min(b.0.1)), (a.1.0.max(b.1.0), a.1.1.max(b.1.1))))
}

/// Draws `fronts` over each other, earliest first, and returns the encoded image.
///
/// # Errors
/// [`Error`] for nothing to draw, a bad size or extent, non-finite input, or a drawing or
/// encoding failure.
///
/// # Panics
/// Never.
pub fn fronts(fronts: &[Front], options: &Options) -> Result<Vec<u8>, Error> {
    let (width, height) = options.size_px;
    let side_ok = |s: u32| (MIN_SIDE_PX..=MAX_SIDE_PX).contains(&s);
    if !side_ok(width) || !side_ok(height) {
        return Err(Error::BadSize { width, height });
    }
    for (i, front) in fronts.iter().enumerate() {
        let finite = front.t_s.is_finite()
            && front.rings.iter().flat_map(|r| &r.points_m).all(|(x, y)| x.is_finite() && y.is_finite());
        if !finite {
            return Err(Error::NotFinite { front: i });
        }
    }
    let extent = match options.extent_m {
        Some(e) => {
            let ((x0, y0), (x1, y1)) = e;
            if !([x0, y0, x1, y1].iter().all(|v| v.is_finite()) && x1 > x0 && y1 > y0) {
                return Err(Error::BadExtent);
            }
            e
        }
        None => padded(fronts_bounds(fronts).ok_or(Error::NothingToDraw)?),
    };
    let font = FontRef::try_from_slice(ttf_noto_sans::REGULAR).map_err(|_| Error::Font)?;
    match options.format {
        Format::Png => {
            let mut rgb = vec![0u8; width as usize * height as usize * 3];
            {
                let bitmap = BitMapBackend::with_buffer(&mut rgb, (width, height));
                let root = Typeset::new(bitmap, font, Glyphs::Draw).into_drawing_area();
                draw(&root, fronts, &options.title, extent)?;
                root.present().map_err(draw_error)?;
            }
            encode_png(&rgb, width, height)
        }
        Format::Svg => {
            let mut svg = String::new();
            {
                let svg_backend = SVGBackend::with_string(&mut svg, (width, height));
                let root = Typeset::new(svg_backend, font, Glyphs::Delegate).into_drawing_area();
                draw(&root, fronts, &options.title, extent)?;
                root.present().map_err(draw_error)?;
            }
            Ok(svg.into_bytes())
        }
    }
}

/// A box around `bounds` with [`FIT_PADDING`] on every side (at least 50 m, so a single
/// ignition point still gets a readable scale).
fn padded(bounds: Bounds) -> Bounds {
    let ((x0, y0), (x1, y1)) = bounds;
    let pad = (FIT_PADDING * (x1 - x0).max(y1 - y0)).max(50.0);
    ((x0 - pad, y0 - pad), (x1 + pad, y1 + pad))
}

fn draw_error<E: std::error::Error + Send + Sync>(e: DrawingAreaErrorKind<E>) -> Error {
    Error::Draw(e.to_string())
}

fn rgb((r, g, b): (u8, u8, u8)) -> RGBColor {
    RGBColor(r, g, b)
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    fronts: &[Front],
    title: &str,
    extent: Bounds,
) -> Result<(), Error>
where
    DB::ErrorType: 'static,
{
    root.fill(&rgb(BACKGROUND)).map_err(draw_error)?;
    let body = root.titled(title, (FONT_FAMILY, TITLE_PX).into_font().color(&BLACK)).map_err(draw_error)?;
    let (body_w, _) = body.dim_in_pixel();
    let legend_w = legend_width(&body, fronts)?;
    let (map_area, legend_area) = body.split_horizontally(body_w.saturating_sub(legend_w));

    let mut chart = equal_aspect_chart(&map_area, extent)?;
    let (x, y) = (chart.x_range(), chart.y_range());
    let decimals = if (x.end - x.start).max(y.end - y.start) >= 100.0 { 0 } else { 1 };
    let tick = |v: &f64| format!("{v:.decimals$}");
    chart
        .configure_mesh()
        .x_desc("x east (m)")
        .y_desc("y north (m)")
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
        .label_style((FONT_FAMILY, TICK_PX))
        .axis_desc_style((FONT_FAMILY, AXIS_PX))
        .max_light_lines(1)
        .light_line_style(RGBColor(240, 240, 240))
        .bold_line_style(RGBColor(215, 215, 215))
        .draw()
        .map_err(draw_error)?;

    let n = fronts.len();
    let closed =
        |points: &[(f64, f64)]| -> Vec<(f64, f64)> { points.iter().chain(points.first()).copied().collect() };
    // Fills latest (largest) first, so every earlier one shows through on top of it.
    for (i, front) in fronts.iter().enumerate().rev() {
        let fill = rgb(colour(i, n)).mix(0.10).filled();
        chart
            .draw_series(front.rings.iter().map(|r| Polygon::new(r.points_m.clone(), fill)))
            .map_err(draw_error)?;
    }
    for (i, front) in fronts.iter().enumerate() {
        let line = rgb(colour(i, n)).stroke_width(2);
        chart
            .draw_series(front.rings.iter().map(|r| PathElement::new(closed(&r.points_m), line)))
            .map_err(draw_error)?;
    }

    draw_legend(&legend_area, fronts)
}

/// A map chart on `area` showing `extent` widened to equal aspect.
fn equal_aspect_chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    extent: Bounds,
) -> Result<ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>, Error>
where
    DB::ErrorType: 'static,
{
    // The plotting area's size is known only once the chart is laid out: lay it out once to
    // measure it (nothing is drawn without a caption), then again at equal aspect.
    let layout = |((x0, y0), (x1, y1)): Bounds| {
        ChartBuilder::on(area)
            .margin(MARGIN_PX)
            .x_label_area_size(X_LABEL_AREA_PX)
            .y_label_area_size(Y_LABEL_AREA_PX)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(draw_error)
    };
    let pixels = layout(extent)?.plotting_area().dim_in_pixel();
    layout(equal_aspect(extent, pixels))
}

fn legend_style(size: u32) -> TextStyle<'static> {
    (FONT_FAMILY, size).into_font().color(&BLACK).pos(Pos::new(HPos::Left, VPos::Center))
}

/// Width the legend needs for its widest line, px.
fn legend_width<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, fronts: &[Front]) -> Result<u32, Error>
where
    DB::ErrorType: 'static,
{
    let style = legend_style(LEGEND_PX);
    let mut widest = 0;
    for header in LEGEND_HEADER {
        widest = widest.max(area.estimate_text_size(header, &style).map_err(draw_error)?.0);
    }
    for front in fronts {
        let (w, _) = area.estimate_text_size(&legend_label(front), &style).map_err(draw_error)?;
        widest = widest.max(w + (LEGEND_LINE_PX + LEGEND_GAP_PX) as u32);
    }
    // A tenth more for SVG viewers, whose sans-serif may be wider than the embedded font.
    Ok(widest + widest / 10 + 2 * LEGEND_PAD_PX as u32)
}

fn draw_legend<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, fronts: &[Front]) -> Result<(), Error>
where
    DB::ErrorType: 'static,
{
    let style = legend_style(LEGEND_PX);
    let (x, mut y) = (LEGEND_PAD_PX, MARGIN_PX as i32 + 10);
    for header in LEGEND_HEADER {
        area.draw(&Text::new(header, (x, y), style.clone())).map_err(draw_error)?;
        y += 20;
    }
    y += 8;
    let n = fronts.len();
    for (i, front) in fronts.iter().enumerate() {
        let line = rgb(colour(i, n)).stroke_width(3);
        area.draw(&PathElement::new(vec![(x, y), (x + LEGEND_LINE_PX, y)], line)).map_err(draw_error)?;
        let label_x = x + LEGEND_LINE_PX + LEGEND_GAP_PX;
        area.draw(&Text::new(legend_label(front), (label_x, y), style.clone())).map_err(draw_error)?;
        y += 24;
    }
    Ok(())
}

fn encode_png(rgb: &[u8], width: u32, height: u32) -> Result<Vec<u8>, Error> {
    let mut out = Vec::new();
    let mut encoder = png::Encoder::new(&mut out, width, height);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header().map_err(|e| Error::Encode(e.to_string()))?;
    writer.write_image_data(rgb).map_err(|e| Error::Encode(e.to_string()))?;
    writer.finish().map_err(|e| Error::Encode(e.to_string()))?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equal_aspect_widens_the_short_axis() {
        // 1000 m × 500 m into 400 × 400 px: 2.5 m/px, so y widens to 1000 m about its centre.
        let b = equal_aspect(((0.0, 0.0), (1000.0, 500.0)), (400, 400));
        assert_eq!(b, ((0.0, -250.0), (1000.0, 750.0)));
        // Into 800 × 200 px: 1.25 m/px by x, 2.5 m/px by y, so x widens to 2000 m.
        let b = equal_aspect(((0.0, 0.0), (1000.0, 500.0)), (800, 200));
        assert_eq!(b, ((-500.0, 0.0), (1500.0, 500.0)));
    }

    #[test]
    fn colours_are_distinct() {
        for n in [1, 4, 6, 7, 12] {
            let colours: Vec<_> = (0..n).map(|i| colour(i, n)).collect();
            for (i, a) in colours.iter().enumerate() {
                assert!(colours.iter().skip(i + 1).all(|b| b != a), "{n} colours: {colours:?}");
                assert_ne!(*a, BACKGROUND);
            }
        }
    }

    #[test]
    fn times_read_as_written() {
        assert_eq!(format_time_s(6000.0), "6000");
        assert_eq!(format_time_s(17_999.96), "18000");
        assert_eq!(format_time_s(12.34), "12.3");
    }

    #[test]
    fn formats_by_extension() {
        assert_eq!(Format::from_path(Path::new("a/fire.PNG")), Some(Format::Png));
        assert_eq!(Format::from_path(Path::new("fire.svg")), Some(Format::Svg));
        assert_eq!(Format::from_path(Path::new("fire.jpg")), None);
        assert_eq!(Format::from_path(Path::new("fire")), None);
    }
}
