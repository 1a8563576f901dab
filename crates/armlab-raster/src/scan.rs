//! Exact-area scan conversion of small polygons, for batches of thousands of them (a mesh's
//! triangles), where a tiny-skia fill per polygon would spend most of its time setting up.
//!
//! Each edge adds, to the cells of a small buffer over the polygon's pixels, the signed area it
//! sweeps; the running sum along a row is then the covered fraction of each pixel (exact for a
//! simple polygon; overlapping pieces of one shape add up, clamped to 1, which is the usual
//! approximation of the non-zero rule at anti-aliased pixels). The coverage is blended
//! source-over straight into the premultiplied RGBA8 pixels.

/// A reusable accumulation buffer over a rectangle of pixels.
#[derive(Default)]
pub(crate) struct Scan {
    acc: Vec<f32>,
    /// The first pixel column and row of the buffer.
    ox: i64,
    oy: i64,
    /// Width and height in pixels; a row holds `w + 2` cells.
    w: usize,
    h: usize,
    /// Per row, the first and one past the last cell touched.
    lo: Vec<usize>,
    hi: Vec<usize>,
}

/// Twice the signed area of a closed polygon (shoelace), y down.
pub(crate) fn signed_area2(pts: &[[f64; 2]]) -> f64 {
    let mut s = 0.0;
    for (i, p) in pts.iter().enumerate() {
        let q = pts[(i + 1) % pts.len()];
        s += p[0] * q[1] - q[0] * p[1];
    }
    s
}

/// The convex polygon `poly` (orientation `sign`, +1 or -1 as `signed_area2`) grown by `r` > 0
/// with round corners, into `out` as one positively oriented contour: its edges moved out by r,
/// joined by arcs about the vertices. Returns false (and `out` is not to be used) when `poly` is
/// not convex or has fewer than 3 distinct vertices.
pub(crate) fn grown_convex(poly: &[[f64; 2]], r: f64, sign: f64, out: &mut Vec<[f64; 2]>) -> bool {
    out.clear();
    let n = poly.len();
    if n < 3 {
        return false;
    }
    // the arc step: at most 90 degrees, and the chord within 0.05 px of the circle
    let step = if r > 0.1 {
        2.0 * (1.0 - 0.05 / r).acos()
    } else {
        1.0
    };
    // (at least 1/64 radian: a wider outline is no smoother on screen)
    let step = step.clamp(1.0 / 64.0, std::f64::consts::FRAC_PI_2);
    let normal = |a: [f64; 2], b: [f64; 2]| -> Option<[f64; 2]> {
        let d = [b[0] - a[0], b[1] - a[1]];
        let len = (d[0] * d[0] + d[1] * d[1]).sqrt();
        (len > 1e-12).then(|| [d[1] / len, -d[0] / len])
    };
    // the vertices in positive order
    let at = |i: usize| {
        if sign > 0.0 {
            poly[i % n]
        } else {
            poly[(n - 1) - (i % n)]
        }
    };
    // the outward normal of edge i -> i + 1
    let normal = |i: usize| normal(at(i), at(i + 1));
    let Some(mut n_prev) = normal(n - 1) else {
        return false;
    };
    for i in 0..n {
        let p = at(i);
        let Some(n_next) = normal(i) else {
            return false;
        };
        let cross = n_prev[0] * n_next[1] - n_prev[1] * n_next[0];
        let dot = n_prev[0] * n_next[0] + n_prev[1] * n_next[1];
        let turn = cross.atan2(dot);
        if turn < -1e-9 {
            return false; // a reflex vertex: not convex
        }
        let steps = (turn / step).ceil().clamp(1.0, 512.0) as usize;
        let (sin, cos) = (turn / steps as f64).sin_cos();
        let mut v = n_prev;
        out.push([p[0] + r * v[0], p[1] + r * v[1]]);
        for _ in 1..steps {
            v = [v[0] * cos - v[1] * sin, v[0] * sin + v[1] * cos];
            out.push([p[0] + r * v[0], p[1] + r * v[1]]);
        }
        out.push([p[0] + r * n_next[0], p[1] + r * n_next[1]]);
        n_prev = n_next;
    }
    signed_area2(out) > 0.0
}

impl Scan {
    /// Starts a shape over the pixels [x0, x1) x [y0, y1) (non-empty, inside the canvas).
    pub(crate) fn start(&mut self, x0: i64, y0: i64, x1: i64, y1: i64) {
        self.ox = x0;
        self.oy = y0;
        self.w = (x1 - x0) as usize;
        self.h = (y1 - y0) as usize;
        let n = (self.w + 2) * self.h;
        if self.acc.len() < n {
            self.acc.resize(n, 0.0);
        }
        self.lo.clear();
        self.lo.resize(self.h, usize::MAX);
        self.hi.clear();
        self.hi.resize(self.h, 0);
    }

    /// Adds the closed contour `pts` (pixels), its edges' areas times `sign` (+1 or -1).
    pub(crate) fn contour(&mut self, pts: &[[f64; 2]], sign: f32) {
        for (i, p) in pts.iter().enumerate() {
            let q = pts[(i + 1) % pts.len()];
            self.edge(*p, q, sign);
        }
    }

    /// Adds the edge a -> b (pixels): parts left of the buffer count as if on its left side,
    /// parts right of it as if on its right side, parts above or below not at all.
    pub(crate) fn edge(&mut self, a: [f64; 2], b: [f64; 2], sign: f32) {
        let (w, h) = (self.w as f64, self.h as f64);
        let (ax, ay) = (a[0] - self.ox as f64, a[1] - self.oy as f64);
        let (bx, by) = (b[0] - self.ox as f64, b[1] - self.oy as f64);
        if ay == by || (ay <= 0.0 && by <= 0.0) || (ay >= h && by >= h) {
            return;
        }
        // split where the edge crosses x = 0 or x = w; the pieces outside become vertical
        let mut ts = [0.0, 1.0, 1.0, 1.0];
        let mut n = 1;
        for border in [0.0, w] {
            if (ax - border) * (bx - border) < 0.0 {
                ts[n] = (border - ax) / (bx - ax);
                n += 1;
            }
        }
        ts[1..n].sort_by(f64::total_cmp);
        ts[n] = 1.0;
        let at = |t: f64| [(ax + (bx - ax) * t).clamp(0.0, w), ay + (by - ay) * t];
        for i in 0..n {
            let (p, q) = (at(ts[i]), at(ts[i + 1]));
            let (p, q) = if i == 0 {
                ([ax.clamp(0.0, w), ay], q)
            } else {
                (p, q)
            };
            let q = if i + 1 == n {
                [bx.clamp(0.0, w), by]
            } else {
                q
            };
            self.local(p, q, sign);
        }
    }

    /// Adds an edge in buffer coordinates with 0 <= x <= w (y is clipped to the rows here).
    fn local(&mut self, a: [f64; 2], b: [f64; 2], sign: f32) {
        let (dir, (xa, ya), (xb, yb)) = if a[1] < b[1] {
            (sign, (a[0], a[1]), (b[0], b[1]))
        } else if a[1] > b[1] {
            (-sign, (b[0], b[1]), (a[0], a[1]))
        } else {
            return;
        };
        let h = self.h as f64;
        let dxdy = (xb - xa) / (yb - ya);
        let (y_top, y_bot) = (ya.max(0.0), yb.min(h));
        if y_top >= y_bot {
            return;
        }
        let mut x = xa + (y_top - ya) * dxdy;
        let mut row = y_top as usize; // y_top >= 0: truncation is floor
        let mut y = y_top;
        while y < y_bot && row < self.h {
            let y_next = ((row + 1) as f64).min(y_bot);
            let x_next = x + (y_next - y) * dxdy;
            self.span(row, x, x_next, ((y_next - y) as f32) * dir);
            x = x_next;
            y = y_next;
            row += 1;
        }
    }

    /// Adds, in row `row`, a piece of edge from x = xa to xb sweeping the signed height `dh`.
    fn span(&mut self, row: usize, xa: f64, xb: f64, dh: f32) {
        let stride = self.w + 2;
        let base = row * stride;
        let max_cell = self.w as f64;
        let (l, r) = if xa <= xb { (xa, xb) } else { (xb, xa) };
        let (l, r) = (l.clamp(0.0, max_cell), r.clamp(0.0, max_cell));
        let first = (l as usize) as f64; // l >= 0: truncation is floor
        self.lo[row] = self.lo[row].min(first as usize);
        self.hi[row] = self.hi[row].max(r as usize + 2);
        if r - first <= 1.0 || r - l < 1e-9 {
            let m = (0.5 * (l + r) - first) as f32;
            let i = base + first as usize;
            self.acc[i] += dh * (1.0 - m);
            self.acc[i + 1] += dh * m;
            return;
        }
        let per_x = dh as f64 / (r - l);
        let mut xs = l;
        let mut cell = first;
        while xs < r {
            let xe = (cell + 1.0).min(r);
            let part = ((xe - xs) * per_x) as f32;
            let m = (0.5 * (xs + xe) - cell) as f32;
            let i = base + cell as usize;
            self.acc[i] += part * (1.0 - m);
            self.acc[i + 1] += part * m;
            xs = xe;
            cell += 1.0;
        }
    }

    /// Blends the shape in the straight colour `rgba` into `data` (premultiplied RGBA8 of a
    /// picture `width` pixels wide), each pixel's coverage times `mask` (one byte per pixel of
    /// the picture) when given, and clears the buffer.
    pub(crate) fn blend(
        &mut self,
        data: &mut [u8],
        width: usize,
        rgba: [f32; 4],
        mask: Option<&[u8]>,
    ) {
        let stride = self.w + 2;
        let a = rgba[3];
        let src = [
            rgba[0] * a * 255.0,
            rgba[1] * a * 255.0,
            rgba[2] * a * 255.0,
            a * 255.0,
        ];
        let solid = src.map(|v| (v + 0.5) as u8);
        for row in 0..self.h {
            let (lo, hi) = (self.lo[row], self.hi[row].min(stride));
            if lo >= hi {
                continue;
            }
            // cells before lo and from hi on hold 0, and a row's cells sum to 0
            let cells = &mut self.acc[row * stride + lo..row * stride + hi];
            let end = hi.min(self.w);
            let start = (self.oy as usize + row) * width + self.ox as usize;
            let out = &mut data[4 * (start + lo)..4 * (start + end.max(lo))];
            let mrow = mask.map(|m| &m[start + lo..start + end.max(lo)]);
            let mut s = 0.0f32;
            for (col, p) in out.chunks_exact_mut(4).enumerate() {
                s += cells[col];
                let mut cov = s.abs().min(1.0);
                if cov < 1.0 / 512.0 {
                    continue;
                }
                if let Some(m) = mrow {
                    cov *= m[col] as f32 * (1.0 / 255.0);
                }
                if cov > 1.0 - 1.0 / 512.0 && a == 1.0 {
                    p.copy_from_slice(&solid);
                    continue;
                }
                let keep = 1.0 - a * cov;
                for c in 0..4 {
                    p[c] = (src[c] * cov + p[c] as f32 * keep + 0.5) as u8;
                }
            }
            cells.fill(0.0);
        }
    }
}
