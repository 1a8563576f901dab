//! A compiled 2D raster canvas for armlab's figures.
//!
//! `armlab simulate --plot` writes its PNG figures without matplotlib: the Python side lays out
//! each figure (panels, ticks, labels, the projected arm) and this crate rasterises it. A
//! [`Canvas`] is an opaque white picture of `width` x `height` pixels on which one draws
//! rectangles, polylines (solid or dashed, broken at non-finite points), batches of coloured
//! segments, batches of filled polygons (a sorted triangle mesh) and text in one TrueType/OpenType
//! font, then writes an 8-bit RGB PNG.
//!
//! Conventions: coordinates are pixels, origin at the top-left corner, x right, y down; the
//! centre of pixel (i, j) is at (i + 0.5, j + 0.5). Colours are straight (not premultiplied)
//! RGBA in [0, 1]; widths are pixels. Everything is anti-aliased and blended "source over".
//! An optional clip rectangle (x0, y0, x1, y1) bounds each drawing call.
//!
//! Rasterisation is tiny-skia's; glyph outlines and metrics are ab_glyph's; PNG encoding is the
//! `png` crate with its fast deflate. Bad input is an [`Error`], never a panic.

mod draw;
mod scan;
mod text;

use std::path::Path;

use tiny_skia::{
    BlendMode, Color, FillRule, Mask, Paint, PathBuilder, Pixmap, Rect, Shader, Transform,
};

pub use text::VAlign;

/// Errors of the canvas: each names the argument at fault.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// An argument outside its domain (a non-finite coordinate, an unknown option, ...).
    #[error("{name}: {message}")]
    Argument {
        /// The argument's name, as the caller wrote it.
        name: String,
        /// What was expected and what was got.
        message: String,
    },
    /// Arrays whose lengths disagree (for example one colour per segment).
    #[error("{name}: expected {expected}, got {got}")]
    Shape {
        /// The argument's name.
        name: String,
        /// The expected shape, as text.
        expected: String,
        /// The shape that was given, as text.
        got: String,
    },
    /// Writing the PNG file failed.
    #[error("cannot write the PNG file {path}: {source}")]
    Io {
        /// The file's path, as given.
        path: String,
        /// The underlying failure.
        #[source]
        source: std::io::Error,
    },
}

impl Error {
    pub(crate) fn arg(name: &str, message: impl Into<String>) -> Self {
        Error::Argument {
            name: name.to_string(),
            message: message.into(),
        }
    }
}

/// This crate's result type.
pub type Result<T> = std::result::Result<T, Error>;

/// A straight-alpha colour (r, g, b, a), each in [0, 1].
pub type Rgba = [f64; 4];

/// A clip rectangle (x0, y0, x1, y1) in pixels, x0 <= x1 and y0 <= y1.
pub type Clip = [f64; 4];

/// The colours of a batch: one for all items or one per item.
#[derive(Debug, Clone, Copy)]
pub enum Colors<'a> {
    /// Every item in this colour.
    One(Rgba),
    /// Item i in colour i (as many colours as items).
    Each(&'a [Rgba]),
}

impl Colors<'_> {
    /// Checks the count (`items`) and every component; `name` is the argument's name.
    pub(crate) fn check(&self, name: &str, items: usize) -> Result<()> {
        match self {
            Colors::One(c) => color(name, *c).map(|_| ()),
            Colors::Each(cs) => {
                if cs.len() != items {
                    return Err(Error::Shape {
                        name: name.to_string(),
                        expected: format!("{items} colours (one per item) or one colour"),
                        got: format!("{} colours", cs.len()),
                    });
                }
                for (i, c) in cs.iter().enumerate() {
                    color(&format!("{name}[{i}]"), *c)?;
                }
                Ok(())
            }
        }
    }

    /// The colour of item `i` as f32 components (the count was checked).
    pub(crate) fn get4(&self, i: usize) -> [f32; 4] {
        let c = match self {
            Colors::One(c) => *c,
            Colors::Each(cs) => cs[i],
        };
        c.map(|v| v as f32)
    }

    /// The colour of item `i` (the count was checked).
    pub(crate) fn get(&self, i: usize) -> Color {
        let c = match self {
            Colors::One(c) => *c,
            Colors::Each(cs) => cs[i],
        };
        Color::from_rgba(c[0] as f32, c[1] as f32, c[2] as f32, c[3] as f32).unwrap_or(Color::BLACK)
    }
}

/// Line ends of strokes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Cap {
    /// The line stops at its end point.
    Butt,
    /// A half disc of the line's width past the end point.
    Round,
    /// A half square of the line's width past the end point.
    Square,
}

impl Cap {
    /// Parses "butt", "round" or "square"; `name` is the argument's name in the error.
    pub fn parse(name: &str, s: &str) -> Result<Cap> {
        match s {
            "butt" => Ok(Cap::Butt),
            "round" => Ok(Cap::Round),
            "square" => Ok(Cap::Square),
            other => Err(Error::arg(
                name,
                format!("expected \"butt\", \"round\" or \"square\", got {other:?}"),
            )),
        }
    }

    pub(crate) fn skia(self) -> tiny_skia::LineCap {
        match self {
            Cap::Butt => tiny_skia::LineCap::Butt,
            Cap::Round => tiny_skia::LineCap::Round,
            Cap::Square => tiny_skia::LineCap::Square,
        }
    }
}

/// Checks a colour: four finite components in [0, 1].
pub(crate) fn color(name: &str, c: Rgba) -> Result<Color> {
    if c.iter().all(|v| (0.0..=1.0).contains(v)) {
        if let Some(col) = Color::from_rgba(c[0] as f32, c[1] as f32, c[2] as f32, c[3] as f32) {
            return Ok(col);
        }
    }
    Err(Error::arg(
        name,
        format!(
            "expected 4 numbers (r, g, b, a) in [0, 1], got ({}, {}, {}, {})",
            c[0], c[1], c[2], c[3]
        ),
    ))
}

/// Checks that `v` is finite.
pub(crate) fn finite(name: &str, v: f64) -> Result<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(Error::arg(
            name,
            format!("expected a finite number, got {v}"),
        ))
    }
}

/// Checks that `v` is finite and > 0.
pub(crate) fn positive(name: &str, v: f64) -> Result<f64> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(Error::arg(
            name,
            format!("expected a finite number > 0, got {v}"),
        ))
    }
}

pub(crate) fn paint(c: Color) -> Paint<'static> {
    Paint {
        shader: Shader::SolidColor(c),
        blend_mode: BlendMode::SourceOver,
        anti_alias: true,
        force_hq_pipeline: false,
    }
}

/// A picture being drawn: an RGBA raster and the font of its text.
pub struct Canvas {
    pixmap: Pixmap,
    font: ab_glyph::FontArc,
    /// The masks of the last clip rectangles used, the current one first (at most
    /// [`MASKS_KEPT`]), kept for later calls with the same clip.
    masks: Vec<([f32; 4], Mask)>,
    path: Option<PathBuilder>,
    /// The coverage buffer of batches of polygons.
    scan: scan::Scan,
}

/// What a drawing call may touch: everything, the clip mask kept in the canvas, or nothing (an
/// empty clip).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Region {
    All,
    Masked,
    Empty,
}

/// How many clip masks a canvas keeps (one per panel of a figure, typically).
const MASKS_KEPT: usize = 4;

/// The most pixels a side may have.
pub const MAX_SIDE: u32 = 16384;

impl Canvas {
    /// An opaque white canvas of `width` x `height` pixels (each in 1..=16384); `font` is the
    /// content of a TrueType/OpenType file, parsed once here.
    pub fn new(width: u32, height: u32, font: Vec<u8>) -> Result<Canvas> {
        for (name, v) in [("width", width), ("height", height)] {
            if !(1..=MAX_SIDE).contains(&v) {
                return Err(Error::arg(
                    name,
                    format!("expected a whole number of pixels in 1..={MAX_SIDE}, got {v}"),
                ));
            }
        }
        let font = ab_glyph::FontArc::try_from_vec(font).map_err(|e| {
            Error::arg(
                "font",
                format!("expected the bytes of a TrueType/OpenType file: {e}"),
            )
        })?;
        // opaque white, premultiplied: every byte 255 (one pass over the memory)
        let size = tiny_skia::IntSize::from_wh(width, height)
            .ok_or_else(|| Error::arg("width", "the picture is too large"))?;
        let data = vec![255u8; width as usize * height as usize * 4];
        let pixmap = Pixmap::from_vec(data, size)
            .ok_or_else(|| Error::arg("width", "the picture is too large"))?;
        Ok(Canvas {
            pixmap,
            font,
            masks: Vec::new(),
            path: Some(PathBuilder::new()),
            scan: scan::Scan::default(),
        })
    }

    /// The picture's width in pixels.
    pub fn width(&self) -> u32 {
        self.pixmap.width()
    }

    /// The picture's height in pixels.
    pub fn height(&self) -> u32 {
        self.pixmap.height()
    }

    /// Checks `clip` and makes (or reuses) its mask; returns what may be drawn.
    pub(crate) fn region(&mut self, clip: Option<Clip>) -> Result<Region> {
        let Some(c) = clip else {
            return Ok(Region::All);
        };
        let c = check_clip(c)?;
        let (w, h) = (self.width() as f64, self.height() as f64);
        if c[0] <= 0.0 && c[1] <= 0.0 && c[2] >= w && c[3] >= h {
            return Ok(Region::All);
        }
        let (x0, y0) = (c[0].max(-1.0), c[1].max(-1.0));
        let (x1, y1) = (c[2].min(w + 1.0), c[3].min(h + 1.0));
        if x1 <= x0 || y1 <= y0 {
            return Ok(Region::Empty);
        }
        let key = [x0 as f32, y0 as f32, x1 as f32, y1 as f32];
        if let Some(i) = self.masks.iter().position(|(k, _)| *k == key) {
            self.masks[..=i].rotate_right(1);
            return Ok(Region::Masked);
        }
        let rect = Rect::from_ltrb(key[0], key[1], key[2], key[3])
            .ok_or_else(|| Error::arg("clip", "the clip rectangle is empty"))?;
        let oldest = if self.masks.len() >= MASKS_KEPT {
            self.masks.pop()
        } else {
            None
        };
        let mut mask = match oldest {
            Some((_, mut m)) => {
                m.data_mut().fill(0);
                m
            }
            None => Mask::new(self.width(), self.height())
                .ok_or_else(|| Error::arg("clip", "cannot allocate the clip mask"))?,
        };
        let path = PathBuilder::from_rect(rect);
        mask.fill_path(&path, FillRule::Winding, true, Transform::identity());
        self.masks.insert(0, (key, mask));
        Ok(Region::Masked)
    }

    /// The pixmap to draw on and the mask of `region` (None: no mask).
    pub(crate) fn target(&mut self, region: Region) -> (&mut Pixmap, Option<&Mask>) {
        let mask = match region {
            Region::Masked => self.masks.first().map(|(_, m)| m),
            _ => None,
        };
        (&mut self.pixmap, mask)
    }

    /// Fills the rectangle between corners (x0, y0) and (x1, y1) (pixels, either order) in
    /// `rgba`, within `clip`.
    pub fn fill_rect(&mut self, rect: [f64; 4], rgba: Rgba, clip: Option<Clip>) -> Result<()> {
        for (name, v) in ["x0", "y0", "x1", "y1"].iter().zip(rect) {
            finite(name, v)?;
        }
        let col = color("rgba", rgba)?;
        let (w, h) = (self.width() as f64, self.height() as f64);
        let mut r = [
            rect[0].min(rect[2]).max(-1.0),
            rect[1].min(rect[3]).max(-1.0),
            rect[0].max(rect[2]).min(w + 1.0),
            rect[1].max(rect[3]).min(h + 1.0),
        ];
        if let Some(c) = clip {
            let c = check_clip(c)?;
            r = [
                r[0].max(c[0]),
                r[1].max(c[1]),
                r[2].min(c[2]),
                r[3].min(c[3]),
            ];
        }
        if r[2] <= r[0] || r[3] <= r[1] {
            return Ok(());
        }
        if let Some(rect) = Rect::from_ltrb(r[0] as f32, r[1] as f32, r[2] as f32, r[3] as f32) {
            self.pixmap
                .fill_rect(rect, &paint(col), Transform::identity(), None);
        }
        Ok(())
    }

    /// The picture as straight (un-premultiplied) RGBA bytes, row after row from the top:
    /// `height * width * 4` bytes.
    pub fn pixels(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(self.pixmap.data().len());
        for p in self.pixmap.pixels() {
            let c = p.demultiply();
            out.extend_from_slice(&[c.red(), c.green(), c.blue(), c.alpha()]);
        }
        out
    }

    /// The picture as opaque RGB bytes (`height * width * 3`), composited over white where a
    /// pixel is not opaque (never, for pictures drawn with source-over on the white start).
    pub fn rgb(&self) -> Vec<u8> {
        let data = self.pixmap.data();
        let mut out = vec![0u8; data.len() / 4 * 3];
        for (o, p) in out.chunks_exact_mut(3).zip(data.chunks_exact(4)) {
            // premultiplied over white: c + (255 - a)
            let white = 255 - p[3];
            o[0] = p[0].saturating_add(white);
            o[1] = p[1].saturating_add(white);
            o[2] = p[2].saturating_add(white);
        }
        out
    }

    /// The picture encoded as an 8-bit RGB PNG, with fast deflate.
    pub fn encode_png(&self) -> Result<Vec<u8>> {
        let mut out = Vec::new();
        self.write_png_to(&mut out, "<memory>")?;
        Ok(out)
    }

    /// Writes the picture to the file `path` as an 8-bit RGB PNG (fast deflate).
    pub fn png(&self, path: &Path) -> Result<()> {
        let name = path.display().to_string();
        let io = |e: std::io::Error| Error::Io {
            path: name.clone(),
            source: e,
        };
        let file = std::fs::File::create(path).map_err(io)?;
        let mut w = std::io::BufWriter::with_capacity(1 << 20, file);
        self.write_png_to(&mut w, &name)?;
        use std::io::Write;
        w.flush().map_err(io)
    }

    fn write_png_to<W: std::io::Write>(&self, w: W, name: &str) -> Result<()> {
        let io = |e: png::EncodingError| Error::Io {
            path: name.to_string(),
            source: match e {
                png::EncodingError::IoError(e) => e,
                other => std::io::Error::other(other.to_string()),
            },
        };
        let mut enc = png::Encoder::new(w, self.width(), self.height());
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_compression(png::Compression::Fast);
        enc.set_filter(png::FilterType::Up);
        enc.set_adaptive_filter(png::AdaptiveFilterType::NonAdaptive);
        let mut writer = enc.write_header().map_err(io)?;
        writer.write_image_data(&self.rgb()).map_err(io)?;
        writer.finish().map_err(io)
    }

    /// Takes the reusable path builder (cleared).
    pub(crate) fn builder(&mut self) -> PathBuilder {
        self.path.take().unwrap_or_default()
    }

    /// Gives a path builder back for reuse.
    pub(crate) fn give_back(&mut self, mut pb: PathBuilder) {
        pb.clear();
        self.path = Some(pb);
    }
}

/// Checks a clip rectangle: finite, x0 <= x1, y0 <= y1.
fn check_clip(c: Clip) -> Result<Clip> {
    if c.iter().any(|v| !v.is_finite()) || c[2] < c[0] || c[3] < c[1] {
        return Err(Error::arg(
            "clip",
            format!(
                "expected (x0, y0, x1, y1), finite, with x0 <= x1 and y0 <= y1, got ({}, {}, {}, {})",
                c[0], c[1], c[2], c[3]
            ),
        ));
    }
    Ok(c)
}
