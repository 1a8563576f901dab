//! Strokes and fills: polylines (solid or dashed, broken at non-finite points), batches of
//! segments and batches of polygons.
//!
//! Lines are clipped to the canvas grown by a margin wider than any cap or join before they are
//! stroked (tiny-skia), so a far-away point costs nothing and dashing walks only the visible
//! length. Polygons go through [`crate::scan`]: one small coverage buffer per polygon, no
//! per-polygon set-up of a raster pipeline.

use tiny_skia::{Color, LineJoin, Path, PathBuilder, PathSegment, Point, Stroke, Transform};

use crate::scan::{grown_convex, signed_area2, Scan};
use crate::{
    color, finite, paint, positive, Canvas, Cap, Clip, Colors, Error, Region, Result, Rgba,
};

/// The segments of one piece of a long opaque polyline (see `Canvas::stroke_chunked`).
const CHUNK: usize = 48;

/// The (on, off) pattern of a dashed line and where along it the pen is.
#[derive(Debug, Clone, Copy)]
struct Dash {
    pattern: [f64; 2],
    /// Whether the pen is in an "on" interval.
    on: bool,
    /// Pixels left in the current interval.
    rem: f64,
}

impl Dash {
    fn toggle(&mut self) {
        self.on = !self.on;
        self.rem = self.pattern[if self.on { 0 } else { 1 }];
    }

    /// Moves `d` pixels along the pattern without drawing.
    fn skip(&mut self, mut d: f64) {
        if d < self.rem {
            self.rem -= d;
            return;
        }
        d -= self.rem;
        self.toggle();
        d %= self.pattern[0] + self.pattern[1];
        // d < on + off: at most three interval ends are passed
        for _ in 0..3 {
            if d < self.rem {
                break;
            }
            d -= self.rem;
            self.toggle();
        }
        self.rem = (self.rem - d).max(0.0);
    }
}

/// Builds the visible part of a polyline into a path: the pen lifts at pieces' ends, at the
/// margin of the view and between dashes.
struct Walker<'a> {
    pb: &'a mut PathBuilder,
    dash: Option<Dash>,
    /// The view (x0, y0, x1, y1): the canvas grown by a margin.
    view: [f64; 4],
    /// Whether a subpath is open at the current point.
    pen_down: bool,
}

/// The part of the segment a -> b inside `view` (Liang-Barsky): its parameters (ta, tb) along
/// a -> b and its end points. An end point on the view's border gets the border's coordinate
/// exactly and the other from the line's slope, so that ends far away (1e300) still give the
/// visible points accurately.
fn clip_segment(
    a: [f64; 2],
    b: [f64; 2],
    view: [f64; 4],
) -> Option<(f64, f64, [f64; 2], [f64; 2])> {
    let d = [b[0] - a[0], b[1] - a[1]];
    // (t, axis, border coordinate) of the entry and of the exit
    let mut enter = (0.0f64, None::<(usize, f64)>);
    let mut leave = (1.0f64, None::<(usize, f64)>);
    for (axis, lo, hi) in [(0, view[0], view[2]), (1, view[1], view[3])] {
        let (p, q) = (a[axis], d[axis]);
        if q == 0.0 {
            if p < lo || p > hi {
                return None;
            }
            continue;
        }
        let (t_lo, t_hi) = ((lo - p) / q, (hi - p) / q);
        let ((t_in, c_in), (t_out, c_out)) = if q > 0.0 {
            ((t_lo, lo), (t_hi, hi))
        } else {
            ((t_hi, hi), (t_lo, lo))
        };
        if t_in > enter.0 {
            enter = (t_in, Some((axis, c_in)));
        }
        if t_out < leave.0 {
            leave = (t_out, Some((axis, c_out)));
        }
    }
    if enter.0 > leave.0 {
        return None;
    }
    let at = |end: [f64; 2], hit: Option<(usize, f64)>| -> [f64; 2] {
        match hit {
            None => end,
            Some((axis, c)) => {
                let other = 1 - axis;
                let mut p = [0.0; 2];
                p[axis] = c;
                p[other] = a[other] + (c - a[axis]) * (d[other] / d[axis]);
                p
            }
        }
    };
    Some((enter.0, leave.0, at(a, enter.1), at(b, leave.1)))
}

fn lerp(a: [f64; 2], b: [f64; 2], t: f64) -> [f64; 2] {
    [a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t]
}

impl Walker<'_> {
    fn move_to(&mut self, p: [f64; 2]) {
        self.pb.move_to(p[0] as f32, p[1] as f32);
        self.pen_down = true;
    }

    fn line_to(&mut self, p: [f64; 2]) {
        self.pb.line_to(p[0] as f32, p[1] as f32);
    }

    fn skip(&mut self, d: f64) {
        if let Some(dash) = &mut self.dash {
            dash.skip(d);
        }
        self.pen_down = false;
    }

    /// Adds the segment a -> b (visible part only).
    fn segment(&mut self, a: [f64; 2], b: [f64; 2]) {
        let len = (b[0] - a[0]).hypot(b[1] - a[1]);
        if len == 0.0 {
            return;
        }
        let Some((ta, tb, p, q)) = clip_segment(a, b, self.view) else {
            self.skip(len);
            return;
        };
        if ta > 0.0 {
            self.skip(ta * len);
        }
        self.visible(p, q, (tb - ta) * len);
        if tb < 1.0 {
            self.skip((1.0 - tb) * len);
        }
    }

    /// Draws a -> b (of length `len`, inside the view), dashed or not.
    fn visible(&mut self, a: [f64; 2], b: [f64; 2], len: f64) {
        let Some(mut dash) = self.dash else {
            if !self.pen_down {
                self.move_to(a);
            }
            self.line_to(b);
            return;
        };
        let mut pos = 0.0;
        loop {
            if dash.on && !self.pen_down {
                self.move_to(lerp(a, b, pos / len));
            }
            if dash.rem > len - pos {
                dash.rem -= len - pos;
                if dash.on {
                    self.line_to(b);
                }
                break;
            }
            pos += dash.rem;
            if dash.on {
                self.line_to(lerp(a, b, pos / len));
                self.pen_down = false;
            }
            dash.toggle();
        }
        self.dash = Some(dash);
    }
}

fn stroke(width: f64, cap: Cap) -> Stroke {
    Stroke {
        width: width as f32,
        miter_limit: 4.0,
        line_cap: cap.skia(),
        line_join: LineJoin::Round,
        dash: None,
    }
}

fn check_dash(dash: Option<[f64; 2]>) -> Result<Option<Dash>> {
    let Some([on, off]) = dash else {
        return Ok(None);
    };
    if !(on.is_finite() && off.is_finite() && on >= 0.0 && off >= 0.0 && on + off >= 0.1) {
        return Err(Error::arg(
            "dash",
            format!(
                "expected (on, off) in pixels, both >= 0 with on + off >= 0.1, got ({on}, {off})"
            ),
        ));
    }
    Ok(Some(Dash {
        pattern: [on, off],
        on: true,
        rem: on,
    }))
}

impl Canvas {
    /// The canvas grown by `margin` pixels on each side.
    fn view(&self, margin: f64) -> [f64; 4] {
        [
            -margin,
            -margin,
            self.width() as f64 + margin,
            self.height() as f64 + margin,
        ]
    }

    /// Strokes one path through the points `xy` (pixels) in `rgba`, `width` pixels wide, with
    /// round joins and `cap` ends. A point with a non-finite coordinate lifts the pen (pieces of
    /// one point are skipped). `dash` = (on, off) in pixels, the pattern running on along the
    /// whole path (through the breaks too).
    pub fn polyline(
        &mut self,
        xy: &[[f64; 2]],
        rgba: Rgba,
        width: f64,
        dash: Option<[f64; 2]>,
        cap: Cap,
        clip: Option<Clip>,
    ) -> Result<()> {
        let col = color("rgba", rgba)?;
        let width = positive("width", width)?;
        let dash = check_dash(dash)?;
        let region = self.region(clip)?;
        if region == Region::Empty || xy.len() < 2 {
            return Ok(());
        }
        let mut pb = self.builder();
        let mut walker = Walker {
            pb: &mut pb,
            dash,
            view: self.view(width + 2.0),
            pen_down: false,
        };
        let mut last: Option<[f64; 2]> = None;
        for p in xy {
            if !(p[0].is_finite() && p[1].is_finite()) {
                last = None;
                walker.pen_down = false;
                continue;
            }
            if let Some(a) = last {
                walker.segment(a, *p);
            }
            last = Some(*p);
        }
        let stroke = stroke(width, cap);
        let pb = match pb.finish() {
            Some(path) => {
                self.stroke_chunked(&path, col, &stroke, region);
                path.clear()
            }
            None => PathBuilder::new(),
        };
        self.give_back(pb);
        Ok(())
    }

    /// Strokes a path of straight lines. An opaque line of many segments is stroked in pieces
    /// of [`CHUNK`] segments, each piece starting one segment back (so the joins between pieces
    /// are drawn as joins): a long busy line then costs time in proportion to its length, where
    /// one fill of its whole outline sorts and sweeps all its edges together. (A translucent
    /// line is stroked whole: overlapping pieces would show.)
    fn stroke_chunked(&mut self, path: &Path, col: Color, stroke: &Stroke, region: Region) {
        let pt = paint(col);
        let (pixmap, mask) = self.target(region);
        let id = Transform::identity();
        if !col.is_opaque() || path.len() <= CHUNK + 1 {
            pixmap.stroke_path(path, &pt, stroke, id, mask);
            return;
        }
        let mut piece = PathBuilder::with_capacity(CHUNK + 2, CHUNK + 2);
        let mut prev: Option<Point> = None;
        let mut count = 0;
        let flush = |piece: PathBuilder, pixmap: &mut tiny_skia::Pixmap| -> PathBuilder {
            match piece.finish() {
                Some(p) => {
                    pixmap.stroke_path(&p, &pt, stroke, id, mask);
                    p.clear()
                }
                None => PathBuilder::new(),
            }
        };
        for seg in path.segments() {
            match seg {
                PathSegment::MoveTo(p) => {
                    piece.move_to(p.x, p.y);
                    count = 0;
                    prev = Some(p);
                }
                PathSegment::LineTo(p) => {
                    if count == CHUNK {
                        piece = flush(piece, pixmap);
                        if let Some(q) = prev {
                            // start one segment back
                            piece.move_to(q.x, q.y);
                        }
                        count = 0;
                    }
                    piece.line_to(p.x, p.y);
                    count += 1;
                    prev = Some(p);
                }
                _ => {}
            }
        }
        flush(piece, pixmap);
    }

    /// Strokes separate straight segments `xy[i] = [start, end]` (pixels), segment i in colour
    /// `rgba.get(i)`, `width` pixels wide with `cap` ends, in order. A segment with a non-finite
    /// end is skipped.
    pub fn segments(
        &mut self,
        xy: &[[[f64; 2]; 2]],
        rgba: Colors<'_>,
        width: f64,
        cap: Cap,
        clip: Option<Clip>,
    ) -> Result<()> {
        rgba.check("rgba", xy.len())?;
        let width = positive("width", width)?;
        let region = self.region(clip)?;
        if region == Region::Empty {
            return Ok(());
        }
        let view = self.view(width + 2.0);
        let stroke = stroke(width, cap);
        let mut pb = self.builder();
        let (pixmap, mask) = self.target(region);
        for (i, [a, b]) in xy.iter().enumerate() {
            if !a.iter().chain(b).all(|v| v.is_finite()) {
                continue;
            }
            let Some((_, _, p, q)) = clip_segment(*a, *b, view) else {
                continue;
            };
            pb.move_to(p[0] as f32, p[1] as f32);
            pb.line_to(q[0] as f32, q[1] as f32);
            pb = match pb.finish() {
                Some(path) => {
                    let pt = paint(rgba.get(i));
                    pixmap.stroke_path(&path, &pt, &stroke, Transform::identity(), mask);
                    path.clear()
                }
                None => PathBuilder::new(),
            };
        }
        self.give_back(pb);
        Ok(())
    }

    /// Fills `xy.len() / k` closed polygons of `k` vertices each (polygon i is
    /// `xy[i * k..(i + 1) * k]`, pixels) in order, non-zero rule, polygon i in `rgba.get(i)`.
    /// With `edge_width` > 0 each outline is also stroked that wide (round joins), in `edge`'s
    /// colour i over the fill or, when `edge` is None, in the fill colour: the polygon and its
    /// stroke are then one shape (the polygon grown by edge_width / 2, round corners) blended
    /// once, so a translucent polygon gets no darker rim. A polygon with a non-finite vertex is
    /// skipped. Coverage is the exact area of each pixel covered (8-bit rounded).
    pub fn polygons(
        &mut self,
        xy: &[[f64; 2]],
        k: usize,
        rgba: Colors<'_>,
        edge_width: f64,
        edge: Option<Colors<'_>>,
        clip: Option<Clip>,
    ) -> Result<()> {
        let m = check_polygons(xy, k, &rgba, edge_width, &edge)?;
        let region = self.region(clip)?;
        if region == Region::Empty || m == 0 {
            return Ok(());
        }
        let (w, h) = (self.width() as i64, self.height() as i64);
        let mut lim = [0, 0, w, h];
        if let (Some(c), Region::Masked) = (clip, region) {
            lim = clip_limits(c, w, h);
        }
        let r = edge_width / 2.0;
        let disc = disc(r);
        let mask = match region {
            Region::Masked => self.masks.first().map(|(_, m)| m.data()),
            _ => None,
        };
        let data = self.pixmap.data_mut();
        let scan = &mut self.scan;
        let mut grown = Vec::new();
        for (i, poly) in xy.chunks_exact(k).enumerate() {
            let Some(b) = bounds(poly, r, lim) else {
                continue;
            };
            let fill = rgba.get4(i);
            let sign = if signed_area2(poly) < 0.0 { -1.0 } else { 1.0 };
            scan.start(b[0], b[1], b[2], b[3]);
            match edge {
                None => {
                    // the polygon and its outline in one colour: the polygon grown by r (one
                    // contour when it is convex)
                    if r > 0.0 && grown_convex(poly, r, sign, &mut grown) {
                        scan.contour(&grown, 1.0);
                    } else {
                        scan.contour(poly, sign as f32);
                        if r > 0.0 {
                            band(scan, poly, r, &disc);
                        }
                    }
                    scan.blend(data, w as usize, fill, mask);
                }
                Some(e) => {
                    scan.contour(poly, sign as f32);
                    scan.blend(data, w as usize, fill, mask);
                    if r > 0.0 {
                        scan.start(b[0], b[1], b[2], b[3]);
                        band(scan, poly, r, &disc);
                        scan.blend(data, w as usize, e.get4(i), mask);
                    }
                }
            }
        }
        Ok(())
    }
}

/// The pixels [x0, x1) x [y0, y1) of the canvas (w x h) that the clip rectangle `c` touches.
fn clip_limits(c: Clip, w: i64, h: i64) -> [i64; 4] {
    let clamp = |v: f64| v.clamp(-1e9, 1e9) as i64;
    [
        clamp(c[0].floor()).max(0),
        clamp(c[1].floor()).max(0),
        clamp(c[2].ceil()).min(w),
        clamp(c[3].ceil()).min(h),
    ]
}

/// Checks the arguments of [`Canvas::polygons`]; returns the number of polygons.
fn check_polygons(
    xy: &[[f64; 2]],
    k: usize,
    rgba: &Colors<'_>,
    edge_width: f64,
    edge: &Option<Colors<'_>>,
) -> Result<usize> {
    if k > 0 && xy.len() % k != 0 {
        return Err(Error::Shape {
            name: "xy".into(),
            expected: format!("a whole number of polygons of {k} vertices"),
            got: format!("{} vertices", xy.len()),
        });
    }
    let m = xy.len().checked_div(k).unwrap_or(0);
    rgba.check("rgba", m)?;
    finite("edge_width", edge_width)?;
    if edge_width < 0.0 {
        return Err(Error::arg(
            "edge_width",
            format!("expected a width >= 0 pixels, got {edge_width}"),
        ));
    }
    if let Some(e) = edge {
        e.check("edge_rgba", m)?;
    }
    Ok(m)
}

/// The pixels [x0, x1) x [y0, y1) that polygon `poly` grown by `r` may touch within `lim`, or
/// None when a vertex is not finite or nothing is touched.
fn bounds(poly: &[[f64; 2]], r: f64, lim: [i64; 4]) -> Option<[i64; 4]> {
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    for p in poly {
        if !(p[0].is_finite() && p[1].is_finite()) {
            return None;
        }
        lo = [lo[0].min(p[0]), lo[1].min(p[1])];
        hi = [hi[0].max(p[0]), hi[1].max(p[1])];
    }
    let clamp = |v: f64| v.clamp(-1e9, 1e9) as i64;
    let b = [
        clamp((lo[0] - r).floor()).max(lim[0]),
        clamp((lo[1] - r).floor()).max(lim[1]),
        clamp((hi[0] + r).ceil()).min(lim[2]),
        clamp((hi[1] + r).ceil()).min(lim[3]),
    ];
    (b[2] > b[0] && b[3] > b[1]).then_some(b)
}

/// A regular polygon of radius `r` about the origin, positively oriented (as `signed_area2`).
fn disc(r: f64) -> Vec<[f64; 2]> {
    if r <= 0.0 {
        return Vec::new();
    }
    let n = (r * 8.0 + 8.0).ceil().clamp(8.0, 64.0) as usize;
    let mut pts: Vec<[f64; 2]> = (0..n)
        .map(|j| {
            let a = std::f64::consts::TAU * j as f64 / n as f64;
            [r * a.cos(), r * a.sin()]
        })
        .collect();
    if signed_area2(&pts) < 0.0 {
        pts.reverse();
    }
    pts
}

/// Adds the outline of `poly`, stroked `2 r` wide with round joins, to `scan`: a rectangle along
/// each edge and a disc at each vertex, all positively oriented.
fn band(scan: &mut Scan, poly: &[[f64; 2]], r: f64, disc: &[[f64; 2]]) {
    for (i, p) in poly.iter().enumerate() {
        let q = poly[(i + 1) % poly.len()];
        let d = [q[0] - p[0], q[1] - p[1]];
        let len = (d[0] * d[0] + d[1] * d[1]).sqrt();
        if len > 0.0 {
            let nrm = [-d[1] / len * r, d[0] / len * r];
            let quad = [
                [p[0] + nrm[0], p[1] + nrm[1]],
                [q[0] + nrm[0], q[1] + nrm[1]],
                [q[0] - nrm[0], q[1] - nrm[1]],
                [p[0] - nrm[0], p[1] - nrm[1]],
            ];
            let sign = if signed_area2(&quad) < 0.0 { -1.0 } else { 1.0 };
            scan.contour(&quad, sign);
        }
        for (j, a) in disc.iter().enumerate() {
            let b = disc[(j + 1) % disc.len()];
            scan.edge([p[0] + a[0], p[1] + a[1]], [p[0] + b[0], p[1] + b[1]], 1.0);
        }
    }
}
