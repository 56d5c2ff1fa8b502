//! Line charts: several series of (x, y) points over a shared pair of axes, y linear or
//! logarithmic, with a legend inside the plotting area. Colours, fonts and output formats are
//! the ones the fire plots use.
//!
//! ```
//! use firetrack_sim::plot::lines::{self, LineOptions, Series};
//! use firetrack_sim::plot::Format;
//!
//! let series = [
//!     Series { label: "persistence".into(), points: vec![(600.0, 0.3), (700.0, 0.2), (800.0, 0.15)] },
//!     Series { label: "network".into(), points: vec![(600.0, 0.1), (700.0, 0.05), (800.0, 0.02)] },
//! ];
//! let options = LineOptions { format: Format::Svg, log_y: true, ..LineOptions::new("prediction error") };
//! let svg = String::from_utf8(lines::lines(&series, &options).unwrap()).unwrap();
//! assert!(svg.contains("persistence"));
//! ```

use ab_glyph::FontRef;
use plotters::coord::Shift;
use plotters::coord::ranged1d::{AsRangedCoord, Ranged, ValueFormatter};
use plotters::prelude::*;

use super::typeset::{Glyphs, Typeset};
use super::{
    AXIS_PX, BACKGROUND, Error, FONT_FAMILY, Format, MAX_SIDE_PX, MIN_SIDE_PX, TICK_PX, TITLE_PX, colour,
    draw_error, encode_png, rgb,
};

const LEGEND_TEXT_PX: u32 = 17;
const MARGIN_PX: u32 = 16;
const X_LABEL_AREA_PX: u32 = 50;
const Y_LABEL_AREA_PX: u32 = 80;
/// Radius of the point markers, px.
const MARKER_PX: i32 = 2;

/// One line: its legend label and its points in drawing order.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    /// Legend text.
    pub label: String,
    /// (x, y) points; non-finite ones (and, on a log axis, y ≤ 0) are skipped.
    pub points: Vec<(f64, f64)>,
}

/// How a line chart looks.
#[derive(Clone, Debug, PartialEq)]
pub struct LineOptions {
    /// Image format.
    pub format: Format,
    /// Width and height, px.
    pub size_px: (u32, u32),
    /// Title above the chart.
    pub title: String,
    /// Text under the x axis.
    pub x_label: String,
    /// Text beside the y axis.
    pub y_label: String,
    /// A logarithmic y axis.
    pub log_y: bool,
}

impl LineOptions {
    /// A 1000 × 600 px PNG with this title, linear axes, no axis labels.
    pub fn new(title: &str) -> Self {
        Self {
            format: Format::Png,
            size_px: (1000, 600),
            title: title.to_owned(),
            x_label: String::new(),
            y_label: String::new(),
            log_y: false,
        }
    }
}

/// Draws `series` and returns the encoded image.
///
/// # Errors
/// [`Error::BadSize`], [`Error::NoPoints`] when no series has a point to draw, or a
/// drawing or encoding failure.
///
/// # Panics
/// Never.
pub fn lines(series: &[Series], options: &LineOptions) -> Result<Vec<u8>, Error> {
    let (width, height) = options.size_px;
    let side_ok = |s: u32| (MIN_SIDE_PX..=MAX_SIDE_PX).contains(&s);
    if !side_ok(width) || !side_ok(height) {
        return Err(Error::BadSize { width, height });
    }
    let log_y = options.log_y;
    let kept: Vec<Series> = series
        .iter()
        .map(|s| Series {
            label: s.label.clone(),
            points: s
                .points
                .iter()
                .copied()
                .filter(|(x, y)| x.is_finite() && y.is_finite() && (!log_y || *y > 0.0))
                .collect(),
        })
        .collect();
    let all = || kept.iter().flat_map(|s| &s.points);
    let (Some(x0), Some(x1)) = (all().map(|p| p.0).reduce(f64::min), all().map(|p| p.0).reduce(f64::max))
    else {
        return Err(Error::NoPoints);
    };
    let (y0, y1) = (
        all().map(|p| p.1).reduce(f64::min).unwrap_or(0.0),
        all().map(|p| p.1).reduce(f64::max).unwrap_or(1.0),
    );
    let (x0, x1) = if x1 > x0 { (x0, x1) } else { (x0 - 1.0, x1 + 1.0) };
    let font = FontRef::try_from_slice(ttf_noto_sans::REGULAR).map_err(|_| Error::Font)?;

    macro_rules! render {
        ($root:expr) => {{
            let root = $root;
            if log_y {
                // Whole decades around the data.
                let lo = 10f64.powf(y0.log10().floor());
                let hi = 10f64.powf(y1.log10().ceil()).max(lo * 10.0);
                draw(&root, &kept, options, x0..x1, (lo..hi).log_scale())?;
            } else {
                let pad = 0.05 * (y1 - y0).abs().max(1e-9);
                let lo = if y0 >= 0.0 { 0.0 } else { y0 - pad };
                draw(&root, &kept, options, x0..x1, lo..y1 + pad)?;
            }
            root.present().map_err(draw_error)?;
        }};
    }
    match options.format {
        Format::Png => {
            let mut buf = vec![0u8; width as usize * height as usize * 3];
            {
                let bitmap = BitMapBackend::with_buffer(&mut buf, (width, height));
                render!(Typeset::new(bitmap, font, Glyphs::Draw).into_drawing_area());
            }
            encode_png(&buf, width, height)
        }
        Format::Svg => {
            let mut svg = String::new();
            {
                let backend = SVGBackend::with_string(&mut svg, (width, height));
                render!(Typeset::new(backend, font, Glyphs::Delegate).into_drawing_area());
            }
            Ok(svg.into_bytes())
        }
    }
}

fn draw<DB, Y>(
    root: &DrawingArea<DB, Shift>,
    series: &[Series],
    options: &LineOptions,
    x: std::ops::Range<f64>,
    y: Y,
) -> Result<(), Error>
where
    DB: DrawingBackend,
    DB::ErrorType: 'static,
    Y: AsRangedCoord<Value = f64>,
    Y::CoordDescType: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    root.fill(&rgb(BACKGROUND)).map_err(draw_error)?;
    let mut chart = ChartBuilder::on(root)
        .caption(&options.title, (FONT_FAMILY, TITLE_PX).into_font().color(&BLACK))
        .margin(MARGIN_PX)
        .margin_right(3 * MARGIN_PX)
        .x_label_area_size(X_LABEL_AREA_PX)
        .y_label_area_size(Y_LABEL_AREA_PX)
        .build_cartesian_2d(x, y)
        .map_err(draw_error)?;
    let y_tick = |v: &f64| {
        let a = v.abs();
        if a == 0.0 {
            "0".to_owned()
        } else if !(1e-3..1e4).contains(&a) {
            format!("{v:.0e}")
        } else {
            let decimals = (-a.log10().floor()).max(0.0) as usize;
            format!("{v:.decimals$}")
        }
    };
    chart
        .configure_mesh()
        .x_desc(&options.x_label)
        .y_desc(&options.y_label)
        .x_label_formatter(&|v: &f64| format!("{v:.0}"))
        .y_label_formatter(&y_tick)
        .label_style((FONT_FAMILY, TICK_PX))
        .axis_desc_style((FONT_FAMILY, AXIS_PX))
        .max_light_lines(1)
        .light_line_style(RGBColor(240, 240, 240))
        .bold_line_style(RGBColor(215, 215, 215))
        .draw()
        .map_err(draw_error)?;
    let n = series.len();
    for (i, s) in series.iter().enumerate() {
        let c = rgb(colour(i, n));
        let style = c.stroke_width(2);
        chart
            .draw_series(std::iter::once(PathElement::new(s.points.clone(), style)))
            .map_err(draw_error)?
            .label(s.label.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], c.stroke_width(3)));
        chart
            .draw_series(s.points.iter().map(|&p| Circle::new(p, MARKER_PX, c.filled())))
            .map_err(draw_error)?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .label_font((FONT_FAMILY, LEGEND_TEXT_PX).into_font().color(&BLACK))
        .background_style(rgb(BACKGROUND).mix(0.9))
        .border_style(RGBColor(180, 180, 180))
        .draw()
        .map_err(draw_error)?;
    Ok(())
}
