//! One line of text in the canvas's font: layout with the font's advances and kerning, glyph
//! outlines (ab_glyph) filled as one anti-aliased tiny-skia path, anchored and rotated.

use ab_glyph::{Font, GlyphId, OutlineCurve, Point};
use tiny_skia::{FillRule, PathBuilder, Transform};

use crate::{color, finite, paint, positive, Canvas, Clip, Error, Region, Result, Rgba};

/// Which line of the text sits at the anchor's y.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VAlign {
    /// The baseline.
    Baseline,
    /// The font's ascent line.
    Top,
    /// The font's descent line.
    Bottom,
    /// Halfway between the ascent and descent lines.
    Center,
}

impl VAlign {
    /// Parses "baseline", "top", "bottom" or "center"; `name` is the argument's name in the error.
    pub fn parse(name: &str, s: &str) -> Result<VAlign> {
        match s {
            "baseline" => Ok(VAlign::Baseline),
            "top" => Ok(VAlign::Top),
            "bottom" => Ok(VAlign::Bottom),
            "center" => Ok(VAlign::Center),
            other => Err(Error::arg(
                name,
                format!("expected \"baseline\", \"top\", \"bottom\" or \"center\", got {other:?}"),
            )),
        }
    }
}

/// The glyphs of a line: (glyph, pen x in font units), and the advance width in font units.
fn layout(font: &ab_glyph::FontArc, s: &str) -> (Vec<(GlyphId, f32)>, f32) {
    let mut glyphs = Vec::with_capacity(s.len());
    let mut pen = 0.0f32;
    let mut prev: Option<GlyphId> = None;
    for c in s.chars() {
        let id = font.glyph_id(c);
        if let Some(p) = prev {
            pen += font.kern_unscaled(p, id);
        }
        glyphs.push((id, pen));
        pen += font.h_advance_unscaled(id);
        prev = Some(id);
    }
    (glyphs, pen)
}

fn check_line(s: &str) -> Result<()> {
    if let Some(c) = s.chars().find(|c| matches!(c, '\n' | '\r')) {
        return Err(Error::arg(
            "s",
            format!(
                "a line break ({:?}) is not supported: draw one line per call, got {s:?}",
                c
            ),
        ));
    }
    Ok(())
}

impl Canvas {
    /// Pixels per font unit at `size` px per em.
    fn px_per_unit(&self, size: f64) -> f64 {
        size / self.font.units_per_em().unwrap_or(1000.0) as f64
    }

    /// (advance width, ascent, descent) in pixels of the line `s` at `size` px per em, as
    /// [`Canvas::text`] lays it out: the sum of the glyphs' advances and the kerning between
    /// them; the font's ascent and descent (both >= 0).
    pub fn text_extent(&self, s: &str, size: f64) -> Result<(f64, f64, f64)> {
        check_line(s)?;
        let size = positive("size", size)?;
        let f = self.px_per_unit(size);
        let (_, advance) = layout(&self.font, s);
        Ok((
            advance as f64 * f,
            self.font.ascent_unscaled() as f64 * f,
            -self.font.descent_unscaled() as f64 * f,
        ))
    }

    /// Draws the line `s` in `rgba` at `size` px per em, anchored at (x, y) pixels: `ha` is the
    /// fraction of the advance width left of the anchor (0 left, 0.5 centre, 1 right), `va` the
    /// line at y; turned `rotation` degrees counter-clockwise on the screen about the anchor.
    #[allow(clippy::too_many_arguments)]
    pub fn text(
        &mut self,
        s: &str,
        x: f64,
        y: f64,
        size: f64,
        rgba: Rgba,
        ha: f64,
        va: VAlign,
        rotation: f64,
        clip: Option<Clip>,
    ) -> Result<()> {
        check_line(s)?;
        let (x, y) = (finite("x", x)?, finite("y", y)?);
        let size = positive("size", size)?;
        let col = color("rgba", rgba)?;
        let ha = finite("ha", ha)?;
        let rotation = finite("rotation", rotation)?;
        let region = self.region(clip)?;
        if region == Region::Empty || s.is_empty() {
            return Ok(());
        }
        let f = self.px_per_unit(size);
        let (ascent, descent) = (
            self.font.ascent_unscaled() as f64 * f,
            -self.font.descent_unscaled() as f64 * f,
        );
        let (glyphs, advance) = layout(&self.font, s);
        let dy = match va {
            VAlign::Baseline => 0.0,
            VAlign::Top => ascent,
            VAlign::Bottom => -descent,
            VAlign::Center => 0.5 * (ascent - descent),
        };
        let dx = -ha * advance as f64 * f;
        let (sin, cos) = rotation.to_radians().sin_cos();
        // font units (u, v up) at pen p -> screen: local (lx, ly) = (dx + (p + u) f, dy - v f),
        // turned counter-clockwise on the screen (y down) and moved to the anchor.
        let map = |pen: f32, q: Point| -> (f32, f32) {
            let lx = dx + (pen + q.x) as f64 * f;
            let ly = dy - q.y as f64 * f;
            (
                (x + lx * cos + ly * sin) as f32,
                (y - lx * sin + ly * cos) as f32,
            )
        };
        let mut pb = self.builder();
        for (id, pen) in glyphs {
            if let Some(outline) = self.font.outline(id) {
                add_outline(&mut pb, &outline.curves, |q| map(pen, q));
            }
        }
        let (pixmap, mask) = self.target(region);
        let pb = match pb.finish() {
            Some(path) => {
                pixmap.fill_path(
                    &path,
                    &paint(col),
                    FillRule::Winding,
                    Transform::identity(),
                    mask,
                );
                path.clear()
            }
            None => PathBuilder::new(),
        };
        self.give_back(pb);
        Ok(())
    }
}

/// Adds a glyph's outline curves to `pb` through `map` (font units -> pixels), starting a new
/// closed contour wherever a curve does not begin where the last one ended.
fn add_outline(pb: &mut PathBuilder, curves: &[OutlineCurve], map: impl Fn(Point) -> (f32, f32)) {
    let mut last: Option<Point> = None;
    for c in curves {
        let start = match c {
            OutlineCurve::Line(a, _) | OutlineCurve::Quad(a, _, _) | OutlineCurve::Cubic(a, ..) => {
                *a
            }
        };
        if last != Some(start) {
            if last.is_some() {
                pb.close();
            }
            let (sx, sy) = map(start);
            pb.move_to(sx, sy);
        }
        last = Some(match c {
            OutlineCurve::Line(_, b) => {
                let (bx, by) = map(*b);
                pb.line_to(bx, by);
                *b
            }
            OutlineCurve::Quad(_, c1, b) => {
                let ((cx, cy), (bx, by)) = (map(*c1), map(*b));
                pb.quad_to(cx, cy, bx, by);
                *b
            }
            OutlineCurve::Cubic(_, c1, c2, b) => {
                let ((c1x, c1y), (c2x, c2y), (bx, by)) = (map(*c1), map(*c2), map(*b));
                pb.cubic_to(c1x, c1y, c2x, c2y, bx, by);
                *b
            }
        });
    }
    if last.is_some() {
        pb.close();
    }
}
