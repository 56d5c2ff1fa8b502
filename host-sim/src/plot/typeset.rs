//! Text from an embedded font, for any plotters backend.
//!
//! plotters finds fonts on the system (its `ttf` feature, through fontconfig) or, with its
//! `ab_glyph` feature, places each glyph at a whole pixel without its side bearing, which
//! makes letters dance. [`Typeset`] wraps a backend and takes the text over: it measures every
//! string with the embedded font (so the layout of labels and legend is right for both PNG and
//! SVG) and, on a raster backend, draws the glyphs itself, anti-aliased, at their exact
//! positions on a common baseline. Everything else goes to the wrapped backend unchanged.
//!
//! A plotters font size is [`PLOTTERS_SIZE_PER_EM`] ems (its SVG backend writes `size / 1.24`
//! as the CSS `font-size`); the glyphs drawn here take the same em, so a PNG and an SVG of the
//! same plot set their text at the same size.

use ab_glyph::{Font, FontRef, PxScale, ScaleFont, point};
use plotters_backend::text_anchor::{HPos, VPos};
use plotters_backend::{
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingBackend, DrawingErrorKind,
};

/// A plotters font size per em, px: the factor plotters' SVG backend divides by.
pub const PLOTTERS_SIZE_PER_EM: f32 = 1.24;

/// Whether [`Typeset`] draws the glyphs or leaves them to the backend.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Glyphs {
    /// Rasterise the glyphs (bitmap backends, which have no font of their own).
    Draw,
    /// Only measure; the backend writes the text (SVG, whose viewer renders it).
    Delegate,
}

/// A backend whose text is measured, and optionally drawn, with `font`.
pub struct Typeset<B> {
    inner: B,
    font: FontRef<'static>,
    glyphs: Glyphs,
}

/// A string laid out on one line: each glyph's id and pen position (baseline at `ascent`).
struct Line {
    glyphs: Vec<(ab_glyph::GlyphId, f32)>,
    width: f32,
    height: f32,
    ascent: f32,
    scale: PxScale,
}

impl<B: DrawingBackend> Typeset<B> {
    /// Wraps `inner`.
    pub fn new(inner: B, font: FontRef<'static>, glyphs: Glyphs) -> Self {
        Self { inner, font, glyphs }
    }

    fn layout(&self, text: &str, size_px: f64) -> Line {
        // PxScale is the height from descender to ascender, of which an em is a fraction.
        let units_per_em = self.font.units_per_em().unwrap_or(1000.0);
        let em_px = size_px as f32 / PLOTTERS_SIZE_PER_EM;
        let scale = PxScale::from(em_px * self.font.height_unscaled() / units_per_em);
        let font = self.font.as_scaled(scale);
        let mut glyphs = Vec::with_capacity(text.len());
        let mut pen = 0.0f32;
        let mut previous = None;
        for c in text.chars() {
            let id = font.glyph_id(c);
            if let Some(p) = previous {
                pen += font.kern(p, id);
            }
            glyphs.push((id, pen));
            pen += font.h_advance(id);
            previous = Some(id);
        }
        Line { glyphs, width: pen, height: font.height(), ascent: font.ascent(), scale }
    }
}

impl<B: DrawingBackend> DrawingBackend for Typeset<B> {
    type ErrorType = B::ErrorType;

    fn get_size(&self) -> (u32, u32) {
        self.inner.get_size()
    }

    fn ensure_prepared(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.ensure_prepared()
    }

    fn present(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.present()
    }

    fn draw_pixel(
        &mut self,
        point: BackendCoord,
        color: BackendColor,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_pixel(point, color)
    }

    fn draw_line<S: BackendStyle>(
        &mut self,
        from: BackendCoord,
        to: BackendCoord,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_line(from, to, style)
    }

    fn draw_rect<S: BackendStyle>(
        &mut self,
        upper_left: BackendCoord,
        bottom_right: BackendCoord,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_rect(upper_left, bottom_right, style, fill)
    }

    fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_path(path, style)
    }

    fn draw_circle<S: BackendStyle>(
        &mut self,
        center: BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_circle(center, radius, style, fill)
    }

    fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        vert: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.fill_polygon(vert, style)
    }

    fn blit_bitmap(
        &mut self,
        pos: BackendCoord,
        size: (u32, u32),
        src: &[u8],
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.blit_bitmap(pos, size, src)
    }

    fn estimate_text_size<S: BackendTextStyle>(
        &self,
        text: &str,
        style: &S,
    ) -> Result<(u32, u32), DrawingErrorKind<Self::ErrorType>> {
        let line = self.layout(text, style.size());
        Ok((line.width.ceil() as u32, line.height.ceil() as u32))
    }

    fn draw_text<S: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &S,
        pos: BackendCoord,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        if self.glyphs == Glyphs::Delegate {
            return self.inner.draw_text(text, style, pos);
        }
        let color = style.color();
        if color.alpha == 0.0 {
            return Ok(());
        }
        let line = self.layout(text, style.size());
        // Offset of the text box's top-left corner from `pos`, before rotation.
        let dx = match style.anchor().h_pos {
            HPos::Left => 0.0,
            HPos::Center => -0.5 * line.width,
            HPos::Right => -line.width,
        };
        let dy = match style.anchor().v_pos {
            VPos::Top => 0.0,
            VPos::Center => -0.5 * line.height,
            VPos::Bottom => -line.height,
        };
        let transform = style.transform();
        let (w, h) = self.inner.get_size();
        let font = self.font.as_scaled(line.scale);
        for &(id, pen) in &line.glyphs {
            let glyph = id.with_scale_and_position(line.scale, point(dx + pen, dy + line.ascent));
            let Some(outline) = font.outline_glyph(glyph) else { continue };
            let bounds = outline.px_bounds();
            let mut pixels = Vec::new();
            outline.draw(|gx, gy, coverage| {
                if coverage > 0.0 {
                    pixels.push((bounds.min.x as i32 + gx as i32, bounds.min.y as i32 + gy as i32, coverage));
                }
            });
            for (x, y, coverage) in pixels {
                let (x, y) = transform.transform(x, y);
                let (x, y) = (pos.0 + x, pos.1 + y);
                if x >= 0 && y >= 0 && (x as u32) < w && (y as u32) < h {
                    let alpha = color.alpha * f64::from(coverage.min(1.0));
                    self.inner.draw_pixel((x, y), BackendColor { alpha, rgb: color.rgb })?;
                }
            }
        }
        Ok(())
    }
}
