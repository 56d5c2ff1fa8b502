//! The fire plot, checked on the pixels: shapes drawn where they are, at equal aspect, in
//! their colours, with text drawn from the embedded font. The simulator's control plot: a
//! long series as its pixel columns' min–max and mean, labelled limits, no clipped tick label.

use std::f64::consts::TAU;

use firetrack_sim::fire::{Front, Ring};
use firetrack_sim::plot::sim::{self, Controls, NEUTRAL_COLOUR, Track, envelope};
use firetrack_sim::plot::{self, BACKGROUND, Error, Format, Options, colour};

fn circle(t_s: f64, (cx, cy): (f64, f64), r: f64) -> Front {
    let points = (0..256)
        .map(|k| {
            let a = TAU * f64::from(k) / 256.0;
            (cx + r * a.cos(), cy + r * a.sin())
        })
        .collect();
    Front { t_s, rings: vec![Ring::new(points)] }
}

/// The legend is never wider than this, px.
const LEGEND_MAX_PX: u32 = 250;

struct Image {
    width: u32,
    height: u32,
    rgb: Vec<u8>,
}

impl Image {
    fn decode(bytes: &[u8]) -> Self {
        let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
        let mut reader = decoder.read_info().unwrap();
        let mut rgb = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut rgb).unwrap();
        assert_eq!(info.color_type, png::ColorType::Rgb);
        rgb.truncate(info.buffer_size());
        Self { width: info.width, height: info.height, rgb }
    }

    fn pixel(&self, x: u32, y: u32) -> (u8, u8, u8) {
        let i = 3 * (y * self.width + x) as usize;
        (self.rgb[i], self.rgb[i + 1], self.rgb[i + 2])
    }

    /// Bounding box `(x0, y0, x1, y1)` of the pixels of exactly `c` on the map (left of the
    /// legend, which repeats each colour in a sample line), and their count.
    fn extent_of(&self, c: (u8, u8, u8)) -> Option<((u32, u32, u32, u32), usize)> {
        let mut found: Option<((u32, u32, u32, u32), usize)> = None;
        for y in 0..self.height {
            for x in 0..self.width - LEGEND_MAX_PX {
                if self.pixel(x, y) == c {
                    let ((x0, y0, x1, y1), n) = found.unwrap_or(((x, y, x, y), 0));
                    found = Some(((x0.min(x), y0.min(y), x1.max(x), y1.max(y)), n + 1));
                }
            }
        }
        found
    }
}

#[test]
fn circles_stay_round_and_in_their_colours() {
    // Two circles in a wide, short region: without equal aspect they would come out as ellipses.
    let fronts = [circle(100.0, (2000.0, 1000.0), 250.0), circle(200.0, (2000.0, 1000.0), 500.0)];
    let options = Options { size_px: (900, 500), ..Options::new("circles") };
    let image = Image::decode(&plot::fronts(&fronts, &options).unwrap());
    assert_eq!((image.width, image.height), (900, 500));

    let (inner, n_inner) = image.extent_of(colour(0, 2)).expect("first front drawn");
    let (outer, n_outer) = image.extent_of(colour(1, 2)).expect("second front drawn");
    let size = |(x0, y0, x1, y1): (u32, u32, u32, u32)| (f64::from(x1 - x0), f64::from(y1 - y0));
    let ((wi, hi), (wo, ho)) = (size(inner), size(outer));
    assert!((wo / ho - 1.0).abs() < 0.03, "outer circle {wo} × {ho} px");
    assert!((wi / hi - 1.0).abs() < 0.05, "inner circle {wi} × {hi} px");
    assert!((wo / wi - 2.0).abs() < 0.1, "radii 2 : 1, drawn {wo} : {wi}");
    assert!(n_outer > n_inner, "{n_outer} vs {n_inner} pixels");
    // Concentric: the centres coincide to within the line width.
    let centre =
        |(x0, y0, x1, y1): (u32, u32, u32, u32)| (f64::from(x0 + x1) / 2.0, f64::from(y0 + y1) / 2.0);
    let (ci, co) = (centre(inner), centre(outer));
    assert!((ci.0 - co.0).abs() <= 2.0 && (ci.1 - co.1).abs() <= 2.0, "{ci:?} vs {co:?}");
    // The middle of the circles is filled, lightly: neither background nor a line colour.
    let (cx, cy) = (ci.0 as u32, ci.1 as u32);
    let mid = image.pixel(cx, cy);
    assert_ne!(mid, BACKGROUND);
    assert!(mid.0 > 180 && mid.1 > 180 && mid.2 > 180, "light fill, got {mid:?}");
}

#[test]
fn text_is_drawn_without_system_fonts() {
    // The title is centred at the top: dark, anti-aliased glyph pixels must be there.
    let fronts = [circle(60.0, (0.0, 0.0), 100.0)];
    let image = Image::decode(&plot::fronts(&fronts, &Options::new("A title in the embedded font")).unwrap());
    let mut dark = 0;
    let mut grey = 0;
    for y in 0..30 {
        for x in 300..700 {
            let (r, g, b) = image.pixel(x, y);
            let level = u32::from(r) + u32::from(g) + u32::from(b);
            if level < 150 {
                dark += 1;
            } else if level < 700 {
                grey += 1;
            }
        }
    }
    assert!(dark > 100, "title glyph cores: {dark} dark pixels");
    assert!(grey > 100, "anti-aliased glyph edges: {grey} grey pixels");
}

#[test]
fn svg_holds_the_legend_and_axes_as_text() {
    let fronts = [circle(1500.0, (0.0, 0.0), 100.0), circle(3000.5, (0.0, 0.0), 300.0)];
    let options = Options { format: Format::Svg, ..Options::new("an SVG plot") };
    let svg = String::from_utf8(plot::fronts(&fronts, &options).unwrap()).unwrap();
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    assert!(svg.contains(r#"width="1000" height="800""#));
    for text in ["an SVG plot", "x east (m)", "y north (m)", "1500 s", "3000.5 s", "km²"] {
        assert!(svg.contains(text), "no {text:?} in the SVG");
    }
    assert!(svg.contains("font-family=\"sans-serif\""));
}

#[test]
fn many_fronts_get_distinct_colours() {
    let fronts: Vec<Front> =
        (1..=9).map(|k| circle(f64::from(k) * 100.0, (0.0, 0.0), f64::from(k) * 50.0)).collect();
    let image = Image::decode(&plot::fronts(&fronts, &Options::new("nine")).unwrap());
    for i in 0..fronts.len() {
        assert!(image.extent_of(colour(i, fronts.len())).is_some(), "front {i} not drawn in its colour");
    }
}

#[test]
fn an_explicit_extent_is_kept() {
    // A small fire in a large map: the extent shows the map, the fire a small circle in it.
    let fronts = [circle(10.0, (3000.0, 3000.0), 300.0)];
    let options = Options {
        size_px: (800, 800),
        extent_m: Some(((0.0, 0.0), (6000.0, 6000.0))),
        ..Options::new("map")
    };
    let image = Image::decode(&plot::fronts(&fronts, &options).unwrap());
    let ((x0, _, x1, _), _) = image.extent_of(colour(0, 1)).unwrap();
    let fitted = Image::decode(&plot::fronts(&fronts, &Options { extent_m: None, ..options }).unwrap());
    let ((f0, _, f1, _), _) = fitted.extent_of(colour(0, 1)).unwrap();
    assert!((x1 - x0) * 5 < f1 - f0, "map extent {} px vs fitted {} px", x1 - x0, f1 - f0);
}

#[test]
fn bad_requests_are_errors() {
    let one = [circle(1.0, (0.0, 0.0), 10.0)];
    assert_eq!(plot::fronts(&[], &Options::new("")), Err(Error::NothingToDraw));
    let empty = [Front { t_s: 0.0, rings: vec![] }];
    assert_eq!(plot::fronts(&empty, &Options::new("")), Err(Error::NothingToDraw));
    let small = Options { size_px: (100, 800), ..Options::new("") };
    assert_eq!(plot::fronts(&one, &small), Err(Error::BadSize { width: 100, height: 800 }));
    let flat = Options { extent_m: Some(((0.0, 0.0), (10.0, 0.0))), ..Options::new("") };
    assert_eq!(plot::fronts(&one, &flat), Err(Error::BadExtent));
    let nan = [Front { t_s: f64::NAN, rings: one[0].rings.clone() }];
    assert_eq!(plot::fronts(&nan, &Options::new("")), Err(Error::NotFinite { front: 0 }));
}

#[test]
fn an_envelope_holds_each_columns_extremes_and_mean() {
    // A fast wobble on a slow wave, with non-finite samples among them, in columns of 7.3 s.
    let mut samples: Vec<(f64, f64)> = (0..10_000)
        .map(|k| {
            let t = 0.1 * f64::from(k);
            (t, (t / 50.0).sin() + 0.3 * f64::from(k % 7) - 0.9)
        })
        .collect();
    samples[17].1 = f64::NAN;
    samples[4000].0 = f64::INFINITY;
    samples[9000].1 = f64::NEG_INFINITY;
    let column = |t: f64| (t / 7.3).floor() as i32;
    let columns = envelope(&samples, column);
    let finite: Vec<(f64, f64)> =
        samples.iter().copied().filter(|(t, v)| t.is_finite() && v.is_finite()).collect();
    let last = column(finite.last().unwrap().0);
    assert_eq!(columns.len(), last as usize + 1, "one run per column");
    for (k, c) in columns.iter().enumerate() {
        assert_eq!(c.column, k as i32);
        let inside: Vec<(f64, f64)> =
            finite.iter().copied().filter(|&(t, _)| column(t) == c.column).collect();
        let min = inside.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
        let max = inside.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
        let mean = inside.iter().map(|p| p.1).sum::<f64>() / inside.len() as f64;
        assert_eq!((c.min, c.max), (min, max), "column {k}");
        assert!((c.mean - mean).abs() < 1e-9, "column {k}: mean {} vs {mean}", c.mean);
        assert_eq!(column(c.t_s), c.column, "column {k}: its time {} falls outside it", c.t_s);
    }
    assert!(envelope(&[(f64::NAN, 1.0)], column).is_empty());
}

/// A control series like a long run's: 17 701 ticks from 300 s to 18 000 s, the acceleration
/// switching between its limits every tick from 6000 s to 7000 s and a slow wave elsewhere.
fn long_controls(ticks_per_s: u32) -> Controls {
    let n = 17_700 * ticks_per_s;
    let samples = (0..=n)
        .map(|k| {
            let t = 300.0 + f64::from(k) / f64::from(ticks_per_s);
            let accel = if (6000.0..7000.0).contains(&t) {
                if k % 2 == 0 { 5.0 } else { -5.0 }
            } else {
                2.0 * (t / 500.0).sin()
            };
            (t, accel, 0.0)
        })
        .collect();
    Controls {
        label: "uav1".into(),
        colour: (0, 1),
        samples,
        accel_limits: (-5.0, 5.0),
        bank_max_rad: 60f64.to_radians(),
    }
}

#[test]
fn a_long_control_series_keeps_its_shape() {
    let c = long_controls(1);
    let options = Options { size_px: (1200, 700), ..Options::new("controls") };
    let png = sim::controls(&c, &options).unwrap();
    assert!(png.len() < 300_000, "{} bytes", png.len());
    let image = Image::decode(&png);
    let line = colour(0, 1);
    let top_half = image.height / 2;

    // The limit lines: the two rows of the top panel richest in the limit colour.
    let limit_count = |y: u32| (0..image.width).filter(|&x| image.pixel(x, y) == NEUTRAL_COLOUR).count();
    let mut rows: Vec<u32> = (0..top_half).collect();
    rows.sort_by_key(|&y| std::cmp::Reverse(limit_count(y)));
    let (y_hi, y_lo) = (rows[0].min(rows[1]), rows[0].max(rows[1]));
    assert!(y_lo - y_hi > 100, "limit rows {y_hi}, {y_lo}");
    let dashes: Vec<u32> = (0..image.width).filter(|&x| image.pixel(x, y_hi) == NEUTRAL_COLOUR).collect();
    let (left, right) = (dashes[0], *dashes.last().unwrap());
    // Dashed: gaps along the line.
    assert!(dashes.len() < (right - left) as usize * 3 / 4, "{} of {} px", dashes.len(), right - left);

    let x_at = |t: f64| left + ((t - 300.0) / 17_700.0 * f64::from(right - left)).round() as u32;
    // Switching between the limits: the band fills the column from limit to limit, and the
    // line of the column means stays near zero instead of filling it.
    let x = x_at(6500.0);
    let between = (y_hi + 2)..(y_lo - 1);
    assert!(between.clone().all(|y| image.pixel(x, y) != BACKGROUND), "band at x = {x} has gaps");
    let zero = (y_hi + y_lo) / 2;
    let on_line: Vec<u32> = between.clone().filter(|&y| image.pixel(x, y) == line).collect();
    assert!(!on_line.is_empty(), "no mean line at x = {x}");
    assert!(on_line.iter().all(|&y| y.abs_diff(zero) < 12), "mean line at rows {on_line:?}, zero at {zero}");
    // The slow wave: a thin line, background above and below it.
    let x = x_at(12_000.0);
    let drawn = between.filter(|&y| image.pixel(x, y) != BACKGROUND).count();
    assert!(drawn < 20, "{drawn} px drawn at x = {x}");

    // Every tick label inside the image: nothing drawn in the last columns.
    for x in image.width - 3..image.width {
        assert!((0..image.height).all(|y| image.pixel(x, y) == BACKGROUND), "column {x} is drawn on");
    }
}

#[test]
fn a_control_plot_grows_with_its_width_not_its_run() {
    let options = Options { format: Format::Svg, size_px: (1200, 700), ..Options::new("controls") };
    let svg = String::from_utf8(sim::controls(&long_controls(1), &options).unwrap()).unwrap();
    for text in
        ["limit 5 m/s²", "limit -5 m/s²", "limit 1.05 rad (60°)", "limit -1.05 rad (-60°)", "their mean"]
    {
        assert!(svg.contains(text), "no {text:?} in the SVG");
    }
    let ten_times = sim::controls(&long_controls(10), &options).unwrap();
    assert!(
        ten_times.len() < svg.len() * 11 / 10,
        "{} bytes for 10× the samples, {} for 1×",
        ten_times.len(),
        svg.len()
    );
}

#[test]
fn the_trajectory_legend_names_the_start_and_end_markers() {
    let front = circle(600.0, (0.0, 0.0), 200.0);
    let tracks = [Track { label: "uav1 (firetrack)".into(), points_m: vec![(-300.0, 0.0), (300.0, 100.0)] }];
    let options = Options { format: Format::Svg, ..Options::new("t") };
    let svg = String::from_utf8(sim::trajectories(&front, &tracks, &[], &options).unwrap()).unwrap();
    assert!(svg.contains("\nstart\n</text>") && svg.contains("\nend\n</text>"), "{svg}");
    let none = [Track { label: "uav1 (firetrack)".into(), points_m: Vec::new() }];
    let svg = String::from_utf8(sim::trajectories(&front, &none, &[], &options).unwrap()).unwrap();
    assert!(!svg.contains("\nstart\n</text>"), "markers listed without a track to mark");
}
