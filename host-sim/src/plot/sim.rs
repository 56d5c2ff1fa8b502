//! Plots of a simulated flight, like the dissertation's figures: the UAVs' trajectories over the
//! fire in a time window (Figures 25, 28, 39–42), and each UAV's control variables over time
//! (Figures 26–27).
//!
//! Each UAV has its own colour, the same in every plot and in the MCAP log ([`super::colour`]
//! of its index); the true front at the window's end is drawn in red with a light fill, active
//! obstacles in black.

use ab_glyph::FontRef;
use plotters::coord::Shift;
use plotters::prelude::*;

use super::typeset::{Glyphs, Typeset};
use super::{
    AXIS_PX, BACKGROUND, Bounds, Error, FONT_FAMILY, Format, LEGEND_GAP_PX, LEGEND_LINE_PX, LEGEND_PAD_PX,
    LEGEND_PX, MARGIN_PX, MAX_SIDE_PX, MIN_SIDE_PX, Options, TICK_PX, X_LABEL_AREA_PX, Y_LABEL_AREA_PX,
    colour, draw_error, encode_png, equal_aspect_chart, format_time_s, legend_style, rgb,
};
use crate::fire::Front;

/// Colour of the true front.
pub const FRONT_COLOUR: (u8, u8, u8) = (200, 30, 20);

/// Colour of what belongs to no one UAV: the start and end markers' legend entries. A dark
/// grey, apart from every UAV colour and the light grid.
pub const NEUTRAL_COLOUR: (u8, u8, u8) = (90, 90, 90);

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

/// Acceleration and bank angle over time, in two panels, with the limits as grey lines.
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
        root.fill(&rgb(BACKGROUND)).map_err(draw_error)?;
        let body = root
            .titled(self.title, (FONT_FAMILY, super::TITLE_PX).into_font().color(&BLACK))
            .map_err(draw_error)?;
        let (_, h) = body.dim_in_pixel();
        let (top, bottom) = body.split_vertically(h / 2);
        let (amin, amax) = c.accel_limits;
        let bmax = c.bank_max_rad;
        let panels: [(&DrawingArea<_, Shift>, &str, f64, f64, usize); 2] =
            [(&top, "acceleration (m/s²)", amin, amax, 1), (&bottom, "bank angle (rad)", -bmax, bmax, 2)];
        for (area, desc, lo, hi, which) in panels {
            let pad = 0.15 * (hi - lo).max(1e-6);
            let mut chart = ChartBuilder::on(area)
                .margin(MARGIN_PX)
                .x_label_area_size(X_LABEL_AREA_PX)
                .y_label_area_size(Y_LABEL_AREA_PX)
                .build_cartesian_2d(t0..t1, (lo - pad)..(hi + pad))
                .map_err(draw_error)?;
            chart
                .configure_mesh()
                .x_desc("time since ignition (s)")
                .y_desc(desc)
                .x_label_formatter(&|v| format!("{v:.0}"))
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
            let limit = RGBColor(150, 150, 150).stroke_width(1);
            chart
                .draw_series([lo, hi].map(|v| PathElement::new(vec![(t0, v), (t1, v)], limit)))
                .map_err(draw_error)?;
            let points: Vec<(f64, f64)> =
                c.samples.iter().map(|&(t, a, b)| (t, if which == 1 { a } else { b })).collect();
            chart
                .draw_series(std::iter::once(PathElement::new(points, line.stroke_width(1))))
                .map_err(draw_error)?;
        }
        Ok(())
    }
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
}
