//! `armlab._core.Canvas`: the raster canvas of the CLI's figures (`armlab_raster::Canvas`) for
//! Python. Arrays and tuples in, checked here for shape; everything else is checked by the canvas;
//! its errors become `ArgumentError`, `ShapeError` or `OSError`, a panic `NumericalError`.

use armlab_raster::{Canvas, Cap, Colors, Error, Rgba, VAlign};
use numpy::{PyArray3, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::PyOSError;
use pyo3::prelude::*;
use pyo3::types::PyBytes;

use crate::errors::{caught, NumericalError};
use crate::{fast_f64_array, ArgumentError, ShapeError};

/// A canvas error as the matching Python exception.
fn to_py(err: Error) -> PyErr {
    match err {
        Error::Argument { .. } => ArgumentError::new_err(err.to_string()),
        Error::Shape { .. } => ShapeError::new_err(err.to_string()),
        Error::Io { path, source } => match source.raw_os_error() {
            Some(code) => PyOSError::new_err((
                code,
                format!("cannot write the PNG file {path}: {source}"),
                path,
            )),
            None => PyOSError::new_err(format!("cannot write the PNG file {path}: {source}")),
        },
    }
}

/// Runs `f`, a panic becoming `NumericalError` and a canvas error its Python class.
fn run<T>(f: impl FnOnce() -> armlab_raster::Result<T>) -> PyResult<T> {
    caught(f, to_py, "armlab's canvas")
}

/// A shape as Python prints it: "(5,)", "(5, 3)".
fn shape_text(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(|d| d.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// `obj` as float64 numbers: (shape, values in C order).
fn f64_array(
    py: Python<'_>,
    name: &str,
    obj: &Bound<'_, PyAny>,
) -> PyResult<(Vec<usize>, Vec<f64>)> {
    let arr = match fast_f64_array(py, obj) {
        Some(a) => a,
        None => {
            let np = py.import("numpy")?;
            let a = np
                .call_method1("ascontiguousarray", (obj, "float64"))
                .map_err(|e| {
                    ArgumentError::new_err(format!("{name}: expected an array of numbers: {e}"))
                })?;
            fast_f64_array(py, &a).ok_or_else(|| {
                ArgumentError::new_err(format!("{name}: expected an array of numbers"))
            })?
        }
    };
    let ro = arr.readonly();
    let shape = ro.shape().to_vec();
    let data = ro
        .as_slice()
        .map_err(|e| ArgumentError::new_err(format!("{name}: {e}")))?
        .to_vec();
    Ok((shape, data))
}

/// `obj` as an array of shape (N, tail...) where `tail` is fixed; `text` is the expected shape as
/// the error shows it. Returns N and the values.
fn rows(
    py: Python<'_>,
    name: &str,
    obj: &Bound<'_, PyAny>,
    tail: &[usize],
    text: &str,
) -> PyResult<(usize, Vec<f64>)> {
    let (shape, data) = f64_array(py, name, obj)?;
    if shape.len() != tail.len() + 1 || shape[1..] != *tail {
        return Err(ShapeError::new_err(format!(
            "{name}: expected an {text} array, got {}",
            shape_text(&shape)
        )));
    }
    Ok((shape[0], data))
}

/// One colour: a 4-sequence of numbers.
fn rgba_one(py: Python<'_>, name: &str, obj: &Bound<'_, PyAny>) -> PyResult<Rgba> {
    if let Ok(c) = obj.extract::<[f64; 4]>() {
        return Ok(c);
    }
    let (shape, data) = f64_array(py, name, obj)?;
    if shape != [4] {
        return Err(ShapeError::new_err(format!(
            "{name}: expected a colour (r, g, b, a) of 4 numbers in [0, 1], got shape {}",
            shape_text(&shape)
        )));
    }
    Ok([data[0], data[1], data[2], data[3]])
}

/// The colours of `m` items: a 4-tuple (all alike) or an (m, 4) array.
/// The colours of `m` items: one colour, or the (m, 4) values in C order.
fn rgba_many(
    py: Python<'_>,
    name: &str,
    obj: &Bound<'_, PyAny>,
    m: usize,
    items: &str,
) -> PyResult<Result<Rgba, Vec<f64>>> {
    if let Ok(c) = obj.extract::<[f64; 4]>() {
        return Ok(Ok(c));
    }
    let (shape, data) = f64_array(py, name, obj)?;
    if shape == [4] {
        return Ok(Ok([data[0], data[1], data[2], data[3]]));
    }
    if shape != [m, 4] {
        return Err(ShapeError::new_err(format!(
            "{name}: expected a 4-tuple or an (M, 4) array with M = {m} (one colour per {items}), \
             got {}",
            shape_text(&shape)
        )));
    }
    Ok(Err(data))
}

fn colors(c: &Result<Rgba, Vec<f64>>) -> Colors<'_> {
    match c {
        Ok(one) => Colors::One(*one),
        Err(each) => Colors::Each(groups::<4>(each)),
    }
}

fn clip_arg(clip: Option<&Bound<'_, PyAny>>) -> PyResult<Option<[f64; 4]>> {
    match clip {
        None => Ok(None),
        Some(c) if c.is_none() => Ok(None),
        Some(c) => c.extract::<[f64; 4]>().map(Some).map_err(|_| {
            ArgumentError::new_err(format!(
                "clip: expected None or a rectangle (x0, y0, x1, y1) of 4 numbers, got {}",
                c.repr().map(|r| r.to_string()).unwrap_or_default()
            ))
        }),
    }
}

/// Consecutive groups of `N` numbers of `v` (its length a multiple of N), without a copy.
fn groups<const N: usize>(v: &[f64]) -> &[[f64; N]] {
    debug_assert!(v.len() % N == 0);
    // SAFETY: [f64; N] has the size of N f64 and the alignment of f64, and the slice holds
    // v.len() / N whole groups inside v's memory, borrowed for v's lifetime.
    unsafe { std::slice::from_raw_parts(v.as_ptr().cast::<[f64; N]>(), v.len() / N) }
}

/// An RGBA raster picture drawn with anti-aliased lines, polygons and text in one font.
///
/// Coordinates are pixels, origin at the top-left corner, x right, y down (pixel (i, j) has its
/// centre at (i + 0.5, j + 0.5)); colours (r, g, b, a) straight alpha in [0, 1]; widths pixels;
/// all drawing blended source-over; clip = (x0, y0, x1, y1) bounds a call.
#[pyclass(module = "armlab._core", name = "Canvas")]
pub(crate) struct PyCanvas {
    canvas: Canvas,
}

#[pymethods]
impl PyCanvas {
    /// Canvas(width, height, font): an opaque white picture of width x height pixels (each
    /// 1..=16384); font: the bytes of a TrueType/OpenType file.
    #[new]
    fn new(width: i64, height: i64, font: &Bound<'_, PyBytes>) -> PyResult<Self> {
        let side = |name: &str, v: i64| -> PyResult<u32> {
            u32::try_from(v).map_err(|_| {
                ArgumentError::new_err(format!(
                    "{name}: expected a whole number of pixels in 1..=16384, got {v}"
                ))
            })
        };
        let (w, h) = (side("width", width)?, side("height", height)?);
        let bytes = font.as_bytes().to_vec();
        let canvas = run(|| Canvas::new(w, h, bytes))?;
        Ok(PyCanvas { canvas })
    }

    /// The picture's width in pixels.
    #[getter]
    fn width(&self) -> u32 {
        self.canvas.width()
    }

    /// The picture's height in pixels.
    #[getter]
    fn height(&self) -> u32 {
        self.canvas.height()
    }

    /// fill_rect(x0, y0, x1, y1, rgba, clip=None): fills the rectangle between the corners
    /// (x0, y0) and (x1, y1) (pixels) in rgba.
    #[pyo3(signature = (x0, y0, x1, y1, rgba, clip=None))]
    #[allow(clippy::too_many_arguments)]
    fn fill_rect(
        &mut self,
        py: Python<'_>,
        x0: f64,
        y0: f64,
        x1: f64,
        y1: f64,
        rgba: &Bound<'_, PyAny>,
        clip: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let c = rgba_one(py, "rgba", rgba)?;
        let clip = clip_arg(clip)?;
        run(|| self.canvas.fill_rect([x0, y0, x1, y1], c, clip))
    }

    /// polyline(xy, rgba, width, dash=None, cap="butt", clip=None): one stroked path through the
    /// points xy (N, 2) pixels, width pixels wide, round joins; a row with a non-finite
    /// coordinate lifts the pen; dash = (on, off) pixels; cap "butt", "round" or "square".
    #[pyo3(signature = (xy, rgba, width, dash=None, cap="butt", clip=None))]
    #[allow(clippy::too_many_arguments)]
    fn polyline(
        &mut self,
        py: Python<'_>,
        xy: &Bound<'_, PyAny>,
        rgba: &Bound<'_, PyAny>,
        width: f64,
        dash: Option<&Bound<'_, PyAny>>,
        cap: &str,
        clip: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let (_, v) = rows(py, "xy", xy, &[2], "(N, 2)")?;
        let c = rgba_one(py, "rgba", rgba)?;
        let dash = match dash {
            Some(d) if !d.is_none() => Some(d.extract::<[f64; 2]>().map_err(|_| {
                ArgumentError::new_err(format!(
                    "dash: expected None or (on, off), 2 numbers in pixels, got {}",
                    d.repr().map(|r| r.to_string()).unwrap_or_default()
                ))
            })?),
            _ => None,
        };
        let cap = run(|| Cap::parse("cap", cap))?;
        let clip = clip_arg(clip)?;
        let canvas = &mut self.canvas;
        py.detach(|| run(|| canvas.polyline(groups::<2>(&v), c, width, dash, cap, clip)))
    }

    /// segments(xy, rgba, width, cap="butt", clip=None): M separate straight segments, xy
    /// (M, 2, 2) pixels ([start, end] of each), rgba a 4-tuple or (M, 4) (one per segment).
    #[pyo3(signature = (xy, rgba, width, cap="butt", clip=None))]
    fn segments(
        &mut self,
        py: Python<'_>,
        xy: &Bound<'_, PyAny>,
        rgba: &Bound<'_, PyAny>,
        width: f64,
        cap: &str,
        clip: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let (m, v) = rows(py, "xy", xy, &[2, 2], "(M, 2, 2)")?;
        let cols = rgba_many(py, "rgba", rgba, m, "segment")?;
        let cap = run(|| Cap::parse("cap", cap))?;
        let clip = clip_arg(clip)?;
        let segs: Vec<[[f64; 2]; 2]> = groups::<4>(&v)
            .iter()
            .map(|c| [[c[0], c[1]], [c[2], c[3]]])
            .collect();
        let canvas = &mut self.canvas;
        py.detach(|| run(|| canvas.segments(&segs, colors(&cols), width, cap, clip)))
    }

    /// polygons(xy, rgba, edge_width=0.0, edge_rgba=None, clip=None): M closed polygons of K
    /// vertices, xy (M, K, 2) pixels, filled (non-zero rule) in order, rgba a 4-tuple or (M, 4);
    /// with edge_width > 0 pixels each outline also stroked in edge_rgba (4-tuple or (M, 4)) or,
    /// when None, in the fill colour (polygon and outline then blended once, as one shape).
    #[pyo3(signature = (xy, rgba, edge_width=0.0, edge_rgba=None, clip=None))]
    fn polygons(
        &mut self,
        py: Python<'_>,
        xy: &Bound<'_, PyAny>,
        rgba: &Bound<'_, PyAny>,
        edge_width: f64,
        edge_rgba: Option<&Bound<'_, PyAny>>,
        clip: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let (shape, v) = f64_array(py, "xy", xy)?;
        if shape.len() != 3 || shape[2] != 2 {
            return Err(ShapeError::new_err(format!(
                "xy: expected an (M, K, 2) array, got {}",
                shape_text(&shape)
            )));
        }
        let (m, k) = (shape[0], shape[1]);
        let cols = rgba_many(py, "rgba", rgba, m, "polygon")?;
        let edge = match edge_rgba {
            Some(e) if !e.is_none() => Some(rgba_many(py, "edge_rgba", e, m, "polygon")?),
            _ => None,
        };
        let clip = clip_arg(clip)?;
        let pts = groups::<2>(&v);
        let canvas = &mut self.canvas;
        py.detach(|| {
            run(|| {
                let edge = edge.as_ref().map(colors);
                if k == 0 {
                    // (M, 0, 2): nothing to draw, but the colours are still checked
                    return canvas.polygons(&[], 0, colors(&cols), edge_width, edge, clip);
                }
                canvas.polygons(pts, k, colors(&cols), edge_width, edge, clip)
            })
        })
    }

    /// text(s, x, y, size, rgba, ha=0.0, va="baseline", rotation=0.0, clip=None): the line s at
    /// size px per em anchored at (x, y) pixels; ha the fraction of the advance width left of the
    /// anchor; va "baseline", "top", "bottom" or "center"; rotation degrees counter-clockwise on
    /// the screen about the anchor.
    #[pyo3(signature = (s, x, y, size, rgba, ha=0.0, va="baseline", rotation=0.0, clip=None))]
    #[allow(clippy::too_many_arguments)]
    fn text(
        &mut self,
        py: Python<'_>,
        s: &str,
        x: f64,
        y: f64,
        size: f64,
        rgba: &Bound<'_, PyAny>,
        ha: f64,
        va: &str,
        rotation: f64,
        clip: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let c = rgba_one(py, "rgba", rgba)?;
        let va = run(|| VAlign::parse("va", va))?;
        let clip = clip_arg(clip)?;
        run(|| self.canvas.text(s, x, y, size, c, ha, va, rotation, clip))
    }

    /// text_extent(s, size) -> (advance width, ascent, descent) in pixels at size px per em
    /// (ascent and descent of the font, both >= 0), as text() lays s out.
    fn text_extent(&self, s: &str, size: f64) -> PyResult<(f64, f64, f64)> {
        run(|| self.canvas.text_extent(s, size))
    }

    /// png(path): writes the picture as an 8-bit RGB PNG file (fast deflate).
    fn png(&self, py: Python<'_>, path: std::path::PathBuf) -> PyResult<()> {
        let canvas = &self.canvas;
        py.detach(|| run(|| canvas.png(&path)))
    }

    /// pixels() -> (height, width, 4) uint8: the picture as straight (un-premultiplied) RGBA.
    fn pixels<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray3<u8>>> {
        let (w, h) = (self.canvas.width() as usize, self.canvas.height() as usize);
        let v = self.canvas.pixels();
        let a = numpy::ndarray::Array3::from_shape_vec((h, w, 4), v)
            .map_err(|e| NumericalError::new_err(format!("pixels: {e}")))?;
        Ok(PyArray3::from_owned_array(py, a))
    }
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyCanvas>()
}
