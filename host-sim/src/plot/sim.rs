//! Plots of a simulated flight, like the dissertation's figures: the UAVs' trajectories over the
//! fire in a time window (Figures 25, 28, 39–42), and each UAV's control variables over time
//! (Figures 26–27).
//!
//! Each UAV has its own colour, the same in every plot and in the MCAP log ([`super::colour`]
//! of its index); the true front at the window's end is drawn in red with a light fill, active
//! obstacles in black. A control plot draws each pixel column's samples as their min–max
//! ([`envelope`]) under a line through their means, and the limits dashed in [`NEUTRAL_COLOUR`].

use ab_glyph::FontRef;
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::typeset::{Glyphs, Typeset};
use super::{
    AXIS_PX, BACKGROUND, Bounds, Error, FONT_FAMILY, Format, LEGEND_GAP_PX, LEGEND_LINE_PX, LEGEND_PAD_PX,
    LEGEND_PX, MARGIN_PX, MAX_SIDE_PX, MIN_SIDE_PX, Options, TICK_PX, X_LABEL_AREA_PX, Y_LABEL_AREA_PX,
    colour, draw_error, encode_png, equal_aspect_chart, format_time_s, legend_style, rgb,
};
use crate::fire::Front;

/// Colour of the true front.
pub const FRONT_COLOUR: (u8, u8, u8) = (200, 30, 20);

/// Colour of what belongs to no one UAV: the control limits and their labels, the start and
/// end markers' legend entries. A dark grey, apart from every UAV colour and the light grid.
pub const NEUTRAL_COLOUR: (u8, u8, u8) = (90, 90, 90);

/// Opacity of a control plot's min–max band over the background: light enough that the mean
/// line reads on it.
const BAND_ALPHA: f64 = 0.35;
/// Dash and gap of the limit lines, px.
const DASH_PX: u32 = 8;
const DASH_GAP_PX: u32 = 5;
/// Radius of the start and end markers, px.
const MARKER_PX: u32 = 5;

/// One UAV's path, for a trajectory plot.
#[derive(Clone, Debug, PartialEq)]
pub struct Track {
    /// Legend label, e.g. `uav1 (firetrack)`.
    pub label: String,
    /// Positions in time order, m.
    pub points_m: Vec<(f64, f64)>,
}

/// One UAV's controls over time, for a control plot.
#[derive(Clone, Debug, PartialEq)]
pub struct Controls {
    /// Title of the plot.
    pub label: String,
    /// Its colour index and the team size ([`super::colour`]).
    pub colour: (usize, usize),
    /// `(t_s, acceleration m/s², bank rad)` in time order.
    pub samples: Vec<(f64, f64, f64)>,
    /// Acceleration limits, m/s².
    pub accel_limits: (f64, f64),
    /// Bank limit (symmetric), rad.
    pub bank_max_rad: f64,
}

/// The samples of a series that fall in one pixel column.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Column {
    /// The column, as the caller's `column` function numbers it.
    pub column: i32,
    /// Mean time of the samples: it falls in the column too.
    pub t_s: f64,
    /// Smallest value.
    pub min: f64,
    /// Mean value.
    pub mean: f64,
    /// Largest value.
    pub max: f64,
}

/// `samples` `(t, value)` grouped into runs of consecutive samples in the same `column(t)`.
///
/// A line through every sample is a solid block once many share a pixel; each column's
/// extremes and mean show the signal's shape at any run length, in one pass. For samples in
/// time order and a `column` that never decreases, each column is one run. Non-finite samples
/// are skipped.
pub fn envelope(samples: &[(f64, f64)], column: impl Fn(f64) -> i32) -> Vec<Column> {
    let mut out: Vec<Column> = Vec::new();
    let mut n = 0.0;
    let (mut sum_t, mut sum_v) = (0.0, 0.0);
    for &(t, v) in samples.iter().filter(|(t, v)| t.is_finite() && v.is_finite()) {
        let k = column(t);
        match out.last_mut() {
            Some(c) if c.column == k => {
                n += 1.0;
                sum_t += t;
                sum_v += v;
                *c = Column { t_s: sum_t / n, min: c.min.min(v), mean: sum_v / n, max: c.max.max(v), ..*c };
            }
            _ => {
                (n, sum_t, sum_v) = (1.0, t, v);
                out.push(Column { column: k, t_s: t, min: v, mean: v, max: v });
            }
        }
    }
    out
}

/// A limit as its label reads, e.g. `5`, `-1.05`: two decimals at most, no trailing zeros.
fn limit_value(v: f64) -> String {
    let s = format!("{v:.2}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".to_owned() } else { s.to_owned() }
}

fn check_size(options: &Options) -> Result<(u32, u32), Error> {
    let (w, h) = options.size_px;
    let ok = |s: u32| (MIN_SIDE_PX..=MAX_SIDE_PX).contains(&s);
    if ok(w) && ok(h) { Ok((w, h)) } else { Err(Error::BadSize { width: w, height: h }) }
}

/// A plot that can draw itself on any backend.
trait Draw {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), Error>
    where
        DB::ErrorType: 'static;
}

/// Renders `plot` onto a PNG or SVG of `options`' size.
fn render<P: Draw>(options: &Options, plot: &P) -> Result<Vec<u8>, Error> {
    let (width, height) = check_size(options)?;
    let font = FontRef::try_from_slice(ttf_noto_sans::REGULAR).map_err(|_| Error::Font)?;
    match options.format {
        Format::Png => {
            let mut buf = vec![0u8; width as usize * height as usize * 3];
            {
                let bitmap = BitMapBackend::with_buffer(&mut buf, (width, height));
                let root = Typeset::new(bitmap, font, Glyphs::Draw).into_drawing_area();
                plot.draw(&root)?;
                root.present().map_err(draw_error)?;
            }
            encode_png(&buf, width, height)
        }
        Format::Svg => {
            let mut svg = String::new();
            {
                let backend = SVGBackend::with_string(&mut svg, (width, height));
                let root = Typeset::new(backend, font, Glyphs::Delegate).into_drawing_area();
                plot.draw(&root)?;
                root.present().map_err(draw_error)?;
            }
            Ok(svg.into_bytes())
        }
    }
}

struct TrajectoryPlot<'a> {
    front: &'a Front,
    tracks: &'a [Track],
    obstacles: &'a [Vec<(f64, f64)>],
    title: &'a str,
    extent: Bounds,
    legend: Vec<(String, (u8, u8, u8), Mark)>,
}

/// How a legend entry shows its colour.
#[derive(Clone, Copy)]
enum Mark {
    Line,
    OpenCircle,
    FilledCircle,
}

struct ControlsPlot<'a> {
    c: &'a Controls,
    title: &'a str,
    t0: f64,
    t1: f64,
}

/// The UAVs' trajectories over the true front at the window's end, with the obstacles.
///
/// `extent_m` in `options` fixes the region (e.g. the whole map, so that windows compare);
/// `None` fits the front and the tracks.
///
/// # Errors
/// [`Error`] for a bad size or extent, nothing to draw, or a drawing or encoding failure.
pub fn trajectories(
    front: &Front,
    tracks: &[Track],
    obstacles: &[Vec<(f64, f64)>],
    options: &Options,
) -> Result<Vec<u8>, Error> {
    let all = front
        .rings
        .iter()
        .flat_map(|r| r.points_m.iter())
        .chain(tracks.iter().flat_map(|t| t.points_m.iter()))
        .chain(obstacles.iter().flatten());
    if all.clone().any(|(x, y)| !x.is_finite() || !y.is_finite()) {
        return Err(Error::NotFinite { front: 0 });
    }
    let fitted = all.fold(None, |b: Option<Bounds>, &(x, y)| {
        Some(b.map_or(((x, y), (x, y)), |((x0, y0), (x1, y1))| {
            ((x0.min(x), y0.min(y)), (x1.max(x), y1.max(y)))
        }))
    });
    let extent = match options.extent_m {
        Some(e) => {
            let ((x0, y0), (x1, y1)) = e;
            if !([x0, y0, x1, y1].iter().all(|v| v.is_finite()) && x1 > x0 && y1 > y0) {
                return Err(Error::BadExtent);
            }
            e
        }
        None => super::padded(fitted.ok_or(Error::NothingToDraw)?),
    };
    let markers = tracks.iter().any(|t| !t.points_m.is_empty()).then_some([
        ("start".to_owned(), NEUTRAL_COLOUR, Mark::OpenCircle),
        ("end".to_owned(), NEUTRAL_COLOUR, Mark::FilledCircle),
    ]);
    let legend: Vec<(String, (u8, u8, u8), Mark)> = tracks
        .iter()
        .enumerate()
        .map(|(k, t)| (t.label.clone(), colour(k, tracks.len()), Mark::Line))
        .chain(std::iter::once((
            format!("true front at {} s", format_time_s(front.t_s)),
            FRONT_COLOUR,
            Mark::Line,
        )))
        .chain((!obstacles.is_empty()).then(|| ("obstacles".to_owned(), (0, 0, 0), Mark::Line)))
        .chain(markers.into_iter().flatten())
        .collect();
    render(options, &TrajectoryPlot { front, tracks, obstacles, title: &options.title, extent, legend })
}

/// Acceleration and bank angle over time, in two panels, with the limits as labelled dashed
/// lines.
///
/// # Errors
/// [`Error`] for a bad size, no samples, non-finite samples, or a drawing or encoding failure.
pub fn controls(c: &Controls, options: &Options) -> Result<Vec<u8>, Error> {
    let (Some(first), Some(last)) = (c.samples.first(), c.samples.last()) else {
        return Err(Error::NothingToDraw);
    };
    if c.samples.iter().any(|(t, a, b)| !(t.is_finite() && a.is_finite() && b.is_finite())) {
        return Err(Error::NotFinite { front: 0 });
    }
    let (t0, t1) = (first.0, last.0.max(first.0 + 1.0));
    render(options, &ControlsPlot { c, title: &options.title, t0, t1 })
}

impl Draw for TrajectoryPlot<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), Error>
    where
        DB::ErrorType: 'static,
    {
        let (front, tracks, obstacles, legend, extent) =
            (self.front, self.tracks, self.obstacles, &self.legend, self.extent);
        root.fill(&rgb(BACKGROUND)).map_err(draw_error)?;
        let body = root
            .titled(self.title, (FONT_FAMILY, super::TITLE_PX).into_font().color(&BLACK))
            .map_err(draw_error)?;
        let (body_w, _) = body.dim_in_pixel();
        let legend_w = legend_width(&body, legend)?;
        let (map_area, legend_area) = body.split_horizontally(body_w.saturating_sub(legend_w));
        let mut chart = equal_aspect_chart(&map_area, extent)?;
        chart
            .configure_mesh()
            .x_desc("x east (m)")
            .y_desc("y north (m)")
            .x_label_formatter(&|v| format!("{v:.0}"))
            .y_label_formatter(&|v| format!("{v:.0}"))
            .label_style((FONT_FAMILY, TICK_PX))
            .axis_desc_style((FONT_FAMILY, AXIS_PX))
            .max_light_lines(1)
            .light_line_style(RGBColor(240, 240, 240))
            .bold_line_style(RGBColor(215, 215, 215))
            .draw()
            .map_err(draw_error)?;
        let closed = |points: &[(f64, f64)]| -> Vec<(f64, f64)> {
            points.iter().chain(points.first()).copied().collect()
        };
        let fill = rgb(FRONT_COLOUR).mix(0.12).filled();
        chart
            .draw_series(front.rings.iter().map(|r| Polygon::new(r.points_m.clone(), fill)))
            .map_err(draw_error)?;
        let edge = rgb(FRONT_COLOUR).stroke_width(2);
        chart
            .draw_series(front.rings.iter().map(|r| PathElement::new(closed(&r.points_m), edge)))
            .map_err(draw_error)?;
        let ob = BLACK.stroke_width(2);
        chart.draw_series(obstacles.iter().map(|o| PathElement::new(closed(o), ob))).map_err(draw_error)?;
        for (k, t) in tracks.iter().enumerate() {
            let c = rgb(colour(k, tracks.len()));
            chart
                .draw_series(std::iter::once(PathElement::new(t.points_m.clone(), c.stroke_width(1))))
                .map_err(draw_error)?;
            // The start as an open circle, the end as a filled one.
            if let (Some(&a), Some(&b)) = (t.points_m.first(), t.points_m.last()) {
                chart
                    .draw_series([
                        Circle::new(a, MARKER_PX, c.stroke_width(2)),
                        Circle::new(b, MARKER_PX, c.filled()),
                    ])
                    .map_err(draw_error)?;
            }
        }
        draw_legend(&legend_area, legend)
    }
}

impl Draw for ControlsPlot<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), Error>
    where
        DB::ErrorType: 'static,
    {
        let (c, t0, t1) = (self.c, self.t0, self.t1);
        let line = rgb(colour(c.colour.0, c.colour.1));
        let limit = rgb(NEUTRAL_COLOUR);
        root.fill(&rgb(BACKGROUND)).map_err(draw_error)?;
        let body = root
            .titled(self.title, (FONT_FAMILY, super::TITLE_PX).into_font().color(&BLACK))
            .map_err(draw_error)?;
        let x_tick = |v: &f64| format!("{v:.0}");
        // The last tick label is centred on its tick, at most at t1: half of it must fit
        // right of the plotting area.
        let tick_font = (FONT_FAMILY, TICK_PX).into_text_style(&body);
        let (last_w, _) = body.estimate_text_size(&x_tick(&t1), &tick_font).map_err(draw_error)?;
        let margin_right = MARGIN_PX.max(last_w / 2 + 6);
        let (_, h) = body.dim_in_pixel();
        let (top, bottom) = body.split_vertically(h / 2);
        let (amin, amax) = c.accel_limits;
        let bmax = c.bank_max_rad;
        let bank_label = |v: f64| format!("limit {} rad ({:.0}°)", limit_value(v), v.to_degrees());
        let accel_label = |v: f64| format!("limit {} m/s²", limit_value(v));
        let panels: [(&DrawingArea<_, Shift>, &str, f64, f64, usize); 2] =
            [(&top, "acceleration (m/s²)", amin, amax, 1), (&bottom, "bank angle (rad)", -bmax, bmax, 2)];
        for (area, desc, lo, hi, which) in panels {
            // Room above and below the limits for their labels (and, on top, the key).
            let pad = 0.2 * (hi - lo).max(1e-6);
            let mut chart = ChartBuilder::on(area)
                .margin(MARGIN_PX)
                .margin_right(margin_right)
                .x_label_area_size(X_LABEL_AREA_PX)
                .y_label_area_size(Y_LABEL_AREA_PX)
                .build_cartesian_2d(t0..t1, (lo - pad)..(hi + pad))
                .map_err(draw_error)?;
            chart
                .configure_mesh()
                .x_desc("time since ignition (s)")
                .y_desc(desc)
                .x_label_formatter(&x_tick)
                .y_label_formatter(&|v| {
                    let s = format!("{v:.2}");
                    if s == "-0.00" { "0.00".to_owned() } else { s }
                })
                .label_style((FONT_FAMILY, TICK_PX))
                .axis_desc_style((FONT_FAMILY, AXIS_PX))
                .max_light_lines(1)
                .light_line_style(RGBColor(240, 240, 240))
                .bold_line_style(RGBColor(215, 215, 215))
                .draw()
                .map_err(draw_error)?;
            let points: Vec<(f64, f64)> =
                c.samples.iter().map(|&(t, a, b)| (t, if which == 1 { a } else { b })).collect();
            let columns = envelope(&points, |t| chart.backend_coord(&(t, 0.0)).0);
            let band = line.mix(BAND_ALPHA).stroke_width(1);
            chart
                .draw_series(
                    columns.iter().map(|k| PathElement::new(vec![(k.t_s, k.min), (k.t_s, k.max)], band)),
                )
                .map_err(draw_error)?;
            let means: Vec<(f64, f64)> = columns.iter().map(|k| (k.t_s, k.mean)).collect();
            chart
                .draw_series(std::iter::once(PathElement::new(means, line.stroke_width(1))))
                .map_err(draw_error)?;
            // Limits last, over the data, with their values just outside them.
            chart
                .draw_series([lo, hi].map(|v| {
                    DashedPathElement::new(
                        vec![(t0, v), (t1, v)],
                        DASH_PX,
                        DASH_GAP_PX,
                        limit.stroke_width(1),
                    )
                }))
                .map_err(draw_error)?;
            let label = |v: f64| if which == 1 { accel_label(v) } else { bank_label(v) };
            let text = (FONT_FAMILY, TICK_PX).into_font().color(&limit);
            for (v, v_pos, dy) in [(hi, VPos::Bottom, -3), (lo, VPos::Top, 3)] {
                let style = text.clone().pos(Pos::new(HPos::Right, v_pos));
                chart
                    .draw_series(std::iter::once(
                        EmptyElement::at((t1, v)) + Text::new(label(v), (-6, dy), style),
                    ))
                    .map_err(draw_error)?;
            }
            if which == 1 {
                draw_key(&chart, (t0, hi, hi + pad), line)?;
            }
        }
        Ok(())
    }
}

/// What the band and the line of a control plot are, between the upper limit `hi` and the top
/// of the plot `top`, where no sample within the limits is drawn.
fn draw_key<DB: DrawingBackend>(
    chart: &ChartContext<'_, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    (t0, hi, top): (f64, f64, f64),
    line: RGBColor,
) -> Result<(), Error>
where
    DB::ErrorType: 'static,
{
    let style = (FONT_FAMILY, TICK_PX).into_font().color(&BLACK).pos(Pos::new(HPos::Left, VPos::Center));
    let area = chart.plotting_area();
    let band_text = "min–max of the samples in each pixel column";
    let (band_w, _) = area.estimate_text_size(band_text, &style).map_err(draw_error)?;
    let y = -(chart.backend_coord(&(t0, hi)).1 - chart.backend_coord(&(t0, top)).1) / 2;
    let x = LEGEND_GAP_PX;
    let line_x = x + LEGEND_LINE_PX + LEGEND_GAP_PX + band_w as i32 + 3 * LEGEND_GAP_PX;
    let key = EmptyElement::at((t0, hi))
        + Rectangle::new([(x, y - 6), (x + LEGEND_LINE_PX, y + 6)], line.mix(BAND_ALPHA).filled())
        + Text::new(band_text, (x + LEGEND_LINE_PX + LEGEND_GAP_PX, y), style.clone())
        + PathElement::new(vec![(line_x, y), (line_x + LEGEND_LINE_PX, y)], line.stroke_width(2))
        + Text::new("their mean", (line_x + LEGEND_LINE_PX + LEGEND_GAP_PX, y), style);
    area.draw(&key).map_err(draw_error)
}

fn legend_width<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    items: &[(String, (u8, u8, u8), Mark)],
) -> Result<u32, Error>
where
    DB::ErrorType: 'static,
{
    let style = legend_style(LEGEND_PX);
    let mut widest = 0;
    for (label, _, _) in items {
        let (w, _) = area.estimate_text_size(label, &style).map_err(draw_error)?;
        widest = widest.max(w + (LEGEND_LINE_PX + LEGEND_GAP_PX) as u32);
    }
    Ok(widest + widest / 10 + 2 * LEGEND_PAD_PX as u32)
}

fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    items: &[(String, (u8, u8, u8), Mark)],
) -> Result<(), Error>
where
    DB::ErrorType: 'static,
{
    let style = legend_style(LEGEND_PX);
    let (x, mut y) = (LEGEND_PAD_PX, MARGIN_PX as i32 + 18);
    for (label, c, mark) in items {
        let c = rgb(*c);
        let centre = (x + LEGEND_LINE_PX / 2, y);
        match mark {
            Mark::Line => {
                area.draw(&PathElement::new(vec![(x, y), (x + LEGEND_LINE_PX, y)], c.stroke_width(3)))
            }
            Mark::OpenCircle => area.draw(&Circle::new(centre, MARKER_PX, c.stroke_width(2))),
            Mark::FilledCircle => area.draw(&Circle::new(centre, MARKER_PX, c.filled())),
        }
        .map_err(draw_error)?;
        area.draw(&Text::new(label.as_str(), (x + LEGEND_LINE_PX + LEGEND_GAP_PX, y), style.clone()))
            .map_err(draw_error)?;
        y += 24;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fire::Ring;

    #[test]
    fn a_trajectory_and_controls_render() {
        let front =
            Front { t_s: 2400.0, rings: vec![Ring::new(vec![(0.0, 0.0), (500.0, 0.0), (250.0, 400.0)])] };
        let tracks = vec![
            Track { label: "uav1 (firetrack)".into(), points_m: vec![(-100.0, -100.0), (600.0, 500.0)] },
            Track { label: "uav2 (greedy)".into(), points_m: vec![(700.0, 0.0), (0.0, 600.0)] },
        ];
        let obstacles = vec![vec![(100.0, 100.0), (150.0, 100.0), (125.0, 150.0)]];
        let svg =
            trajectories(&front, &tracks, &obstacles, &Options { format: Format::Svg, ..Options::new("t") })
                .unwrap();
        let svg = String::from_utf8(svg).unwrap();
        assert!(svg.contains("uav2 (greedy)") && svg.contains("true front at 2400 s"), "{svg}");
        let png = trajectories(&front, &tracks, &[], &Options::new("t")).unwrap();
        assert!(png.starts_with(b"\x89PNG"));
        let c = Controls {
            label: "uav1".into(),
            colour: (0, 2),
            samples: (0..100).map(|t| (300.0 + t as f64, (t as f64 * 0.1).sin() * 5.0, 0.1)).collect(),
            accel_limits: (-5.0, 5.0),
            bank_max_rad: 0.26,
        };
        let svg =
            controls(&c, &Options { format: Format::Svg, size_px: (900, 600), ..Options::new("c") }).unwrap();
        assert!(String::from_utf8(svg).unwrap().contains("bank angle (rad)"));
        let none = Controls { samples: Vec::new(), ..c };
        assert_eq!(controls(&none, &Options::new("c")), Err(Error::NothingToDraw));
    }

    #[test]
    fn limits_read_as_written() {
        assert_eq!(limit_value(5.0), "5");
        assert_eq!(limit_value(-2.5), "-2.5");
        assert_eq!(limit_value(60f64.to_radians()), "1.05");
        assert_eq!(limit_value(-0.001), "0");
        assert_eq!(limit_value(10.0), "10");
    }
}
